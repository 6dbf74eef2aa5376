"""What the CLI unit tests share: the shipped model files they read, a synthetic
:class:`~cpva_mbs.run.results.Result` whose spectrum is known in closed form (to stand in for a
simulation), and the check that an error is one line on stderr without a traceback."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs.cli import main
from cpva_mbs.run.results import Result
from cpva_mbs.run.stepping import default_band_max_order

ROOT = Path(__file__).resolve().parents[3]
MODELS = ROOT / "models"
PM1 = MODELS / "cirelli_morphologies" / "pm_order1.toml"
"""Rigid rotor 0.06 kg m^2 at 875 rpm, two point masses (1.435 kg, r = rho = 36.21 mm), order 1."""


def synthetic_result(model, *, acceleration: float, swing: float, samples_per_period: int = 40,
                     end_time: float | None = None, status: str = "complete", wall_time_s: float = 0.25,
                     extra: dict | None = None, **meta) -> Result:
    """A result of ``model`` without a simulation: the rotor turns at the nominal speed Omega
    with an order-1 acceleration ``acceleration cos(Omega t)`` (rad/s^2) and every pendulum
    swings ``swing sin(Omega t)`` (rad), sampled ``samples_per_period`` times per revolution from
    0 to ``end_time`` (default the model's, s). The angle, rate and acceleration are the exact
    integrals of each other, so the order-1 line of the rotor acceleration is ``acceleration``
    and every other line is zero. ``extra`` (arrays on the same samples, e.g. roller
    diagnostics) and ``meta`` entries are stored as given."""
    omega = float(model.speed)
    end = float(model.simulation.end_time if end_time is None else end_time)
    period = 2.0 * math.pi / omega
    t = np.arange(0.0, end + 1e-9 * period, period / samples_per_period)
    phase = omega * t
    labels = [f"{g.morphology}[{i}].{k}" for i, g in enumerate(model.absorbers) for k in range(g.count)]
    q = [omega * t - acceleration / omega ** 2 * np.cos(phase)] + [swing * np.sin(phase)] * len(labels)
    q_t = [omega + acceleration / omega * np.sin(phase)] + [swing * omega * np.cos(phase)] * len(labels)
    q_tt = [acceleration * np.cos(phase)] + [-swing * omega ** 2 * np.sin(phase)] * len(labels)
    names = ["rotor", *labels]
    channels = {name: {"unit": "rad", "kind": "angle", "terms": [[i, 1.0]]} for i, name in enumerate(names)}
    info = {"status": status, "message": "", "speed": omega, "excitation_orders": list(model.excitation.orders),
            "steady_from": model.steady_from(), "band_max_order": default_band_max_order(model),
            "bins": model.analysis.bins, "title": model.meta.title, "model": model.to_dict(),
            "model_path": model.path, "step": period / samples_per_period, "solver": "synthetic",
            "wall_time_s": wall_time_s, "formulation": "kinematic_tree", "numerical_detuning": [0.0],
            "swing_limits": {f"{g.morphology}[{i}]": None for i, g in enumerate(model.absorbers)},
            "handovers": [], "contact_models": [None] * len(model.absorbers), **meta}
    fields = dict(time=t, q=np.column_stack(q), q_t=np.column_stack(q_t), q_tt=np.column_stack(q_tt),
                  coordinate_names=names, channels=channels, roles={"swing": labels}, meta=info,
                  extra=dict(extra or {}))
    if "model" in {f.name for f in dataclasses.fields(Result)}:  # the model it came from, as a run's result has
        fields["model"] = model
    return Result(**fields)


def one_error_line(err: str) -> str:
    """The only line on stderr (asserting there is one, and no traceback)."""
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


def parse_error_line(err: str) -> str:
    """The error line of an argument the parser refused: after its usage lines, the last one."""
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines[0].startswith("usage: cpva-mbs"), err
    assert sum(line.startswith("cpva-mbs: error:") for line in lines) == 1, err
    return lines[-1]


@pytest.fixture
def run_cli(capsys):
    """``run_cli(*argv) -> (exit code, stdout, stderr)`` of :func:`cpva_mbs.cli.main` in this process."""

    def call(*argv) -> tuple[int, str, str]:
        capsys.readouterr()
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse refusing an argument
            code = exc.code
        captured = capsys.readouterr()
        return code, captured.out, captured.err

    return call
