"""Run an engine start-up (a ``driveline`` model) and analyse it in one call."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from cpva_mbs.analysis.startup import Phases, StartupReport, analyse_startup
from cpva_mbs.errors import ModelError
from cpva_mbs.model.spec import Model
from cpva_mbs.results import Result

STARTUP_SOLVER = "rk44"
"""Explicit solver of a start-up: the chain's crankshaft modes (~2.6 kHz) bound the step, and
RK44's stability interval per stage is wider than Exudyn RK67's
(:data:`cpva_mbs.rotors.driveline.RK_STABILITY`)."""


def startup_step(model: Model, solver: str) -> float:
    """The model's fixed step, or the driveline's stable explicit step (s)."""
    if model.simulation.step is not None:
        return model.simulation.step
    return model.rotor.stable_step(solver)


def simulate_startup(
    model: Model,
    *,
    end_time: float | None = None,
    step: float | None = None,
    phases: Phases | None = None,
    progress: bool | None = None,
) -> tuple[Result, StartupReport]:
    """Simulate a start-up and compute its phase metrics.

    Parameters
    ----------
    model : Model
        With a ``driveline`` rotor.
    end_time, step : float, optional
        Override simulated time and step, s.
    phases : Phases, optional
        Given phase boundaries (default: detected).

    Raises
    ------
    ModelError
        If the rotor is not a driveline.
    SimulationError
        If the integration fails.
    """
    from cpva_mbs.rotors.driveline import DrivelineRotor
    from cpva_mbs.simulate import simulate

    if not isinstance(model.rotor, DrivelineRotor):
        raise ModelError(f"a start-up needs [rotor] type = \"driveline\", got {model.rotor.type!r}",
                         source=model.path, field="rotor.type")
    solver = model.simulation.solver or STARTUP_SOLVER
    step = step if step is not None else startup_step(model, solver)
    result = simulate(model, end_time=end_time, step=step, solver=solver, progress=progress)
    report = analyse_startup(result, phases=phases)
    report.extra["absorbers"] = absorber_summary(result, report.phases)
    report.extra["wall_time_s"] = result.wall_time
    return result, report


def absorber_summary(result: Result, phases: Phases) -> dict[str, Any]:
    """What the pendula do per phase.

    Returns
    -------
    dict
        Empty without pendula; else ``pendula`` (labels), per phase ``"A"``, ``"B"``, ``"C"``:
        ``max_swing_rad`` -- max |swing| of each pendulum with the swing wrapped to
        (-pi, pi] (rad; a pendulum without swing limits may turn over its pivot while the
        rotor is slow and its centrifugal stiffness small), ``turns_over_pivot`` -- how many
        times each pendulum passed its upside-down position (swing through +-pi);
        ``max_swing_deg`` -- the largest wrapped swing of the run, deg; ``contact_max`` --
        the largest |value| of every diagnostic that reports contact or an end stop
        (``end``, ``stop``, ``penetration``, ``normal`` in its name), absent when the
        morphology has none.
    """
    labels = result.pendulum_labels
    if not labels:
        return {}
    swing = np.asarray(result.swing, float)
    wrapped = np.angle(np.exp(1j * swing))
    over = np.abs(np.diff(wrapped, axis=0)) > math.pi  # a wrap: the swing passed +-pi
    out: dict[str, Any] = {"pendula": labels, "max_swing_rad": {}, "turns_over_pivot": {}}
    for name in "ABC":
        lo, hi = phases.bounds(name)
        sel = (result.time >= lo) & (result.time <= hi)
        out["max_swing_rad"][name] = [float(np.abs(wrapped[sel, k]).max()) for k in range(swing.shape[1])]
        step = sel[1:] & sel[:-1]
        out["turns_over_pivot"][name] = [int(over[step, k].sum()) for k in range(swing.shape[1])]
    contact = {k: float(np.nanmax(np.abs(v))) for k, v in result.extra.items()
               if not k.startswith("state:") and any(w in k for w in ("end", "stop", "penetration", "normal"))}
    if contact:
        out["contact_max"] = contact
    out["max_swing_deg"] = math.degrees(max(max(v) for v in out["max_swing_rad"].values()))
    return out
