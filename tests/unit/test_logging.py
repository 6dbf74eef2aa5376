"""The package logger: silent by default (a NullHandler, the library convention), and the
records a user reads under ``-v``: a simulation's model, end time, step, solver and wall time,
every hand-over between contact models, a study's start and end."""
from __future__ import annotations

import logging
import textwrap
from pathlib import Path

import pytest

import cpva_mbs as cm

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "models"


def test_the_package_logger_has_a_null_handler_only():
    package = logging.getLogger("cpva_mbs")
    assert [type(h) for h in package.handlers] == [logging.NullHandler]
    assert package.level == logging.NOTSET  # the application decides what shows


def _messages(caplog, name: str) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == name and r.levelno == logging.INFO]


@pytest.mark.exudyn  # simulates with Exudyn
def test_simulate_logs_model_end_time_step_solver_and_wall_time(caplog):
    path = MODELS / "cirelli_morphologies" / "pm_order1.toml"
    model = cm.load_model(path)
    with caplog.at_level(logging.INFO, logger="cpva_mbs"):
        run = cm.simulate(model, end_time=0.5, progress=False)
    start, end = _messages(caplog, "cpva_mbs.run.simulate")
    assert start == (f"{model.meta.title} ({model.path}): simulating to 0.5 s, step {run.meta['step']:g} s, "
                     f"solver {run.meta['solver']}")
    assert end == (f"{model.meta.title}: complete at {run.time[-1]:g} s after {run.wall_time:.3f} s wall time, "
                   f"{len(run.time)} output samples")


@pytest.mark.exudyn  # simulates with Exudyn
def test_every_hand_over_is_logged_as_recorded(caplog):
    # a tip-in pulse at 150 rpm: roller B slides, the group hands over to the event model and back
    slip = cm.replace_path(cm.load_model(MODELS / "contact_events" / "slip.toml"), "analysis.steady_from", 0.06)
    with caplog.at_level(logging.INFO, logger="cpva_mbs"):
        run = cm.simulate(slip.with_end_time(0.07), progress=False)
    logged = _messages(caplog, "cpva_mbs.run.handover")
    recorded = run.meta["handovers"]
    assert len(recorded) >= 2 and len(logged) == len(recorded)
    for line, h in zip(logged, recorded):
        what = "hand-back" if h["to"] == "rolling" else "hand-over"
        assert line == f"{h['group']}: {what} at {h['time_s']:.6g} s from {h['from']} to {h['to']}: {h['reason']}"


@pytest.mark.exudyn  # simulates with Exudyn
def test_a_study_logs_its_start_and_end(tmp_path, caplog):
    study_file = tmp_path / "study.toml"
    study_file.write_text(textwrap.dedent(f"""
        [study]
        name = "quick"
        title = "quick study"
        overrides = {{ "simulation.end_time" = 1.0, "analysis.steady_from" = 0.5, "excitation.ramp_time" = 0.2 }}
        [[cases]]
        model = "{MODELS / 'cirelli_morphologies' / 'pm_order1.toml'}"
        label = "PM"
    """))
    study = cm.load_study(study_file)
    with caplog.at_level(logging.INFO, logger="cpva_mbs"):
        run = cm.run_study(study, tmp_path / "out", workers=1, progress=False)
    start, end = _messages(caplog, "cpva_mbs.workflows.studies.runner")
    assert start == f"study quick ({study.path}): 1 cases to {tmp_path / 'out'}, local executor"
    assert run.failed == [] and run.simulated == 2  # the case and its baseline
    assert end == (f"study quick: 1 cases, 0 failed, 0 saturated, 2 simulations on {run.workers} workers in "
                   f"{run.wall_time_s:.1f} s wall time")
