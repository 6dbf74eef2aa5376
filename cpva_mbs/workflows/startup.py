"""Run an engine start-up (a ``driveline`` model) and analyse it in one call.

:func:`simulate_startup` is the whole chain (``cpva-mbs startup``): :func:`check_startup_model`
-> :func:`startup_settings` -> :func:`~cpva_mbs.run.simulate.simulate` -> :func:`startup_report`.
A start-up study (:mod:`cpva_mbs.workflows.studies.analyses`) runs the same stages, the simulation in one
worker task and the report in another.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from cpva_mbs.analysis.startup import Phases, StartupReport, analyse_startup
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model.spec import Model
from cpva_mbs.run.results import Result

STARTUP_SOLVER = "rk44"
"""Explicit solver of a start-up: the chain's crankshaft modes (~2.6 kHz) bound the step, and
RK44's stability interval per stage is wider than Exudyn RK67's
(:data:`cpva_mbs.components.rotors.driveline.RK_STABILITY`)."""


def startup_step(model: Model, solver: str) -> float:
    """The model's fixed step, or the driveline's stable explicit step (s)."""
    if model.simulation.step is not None:
        return model.simulation.step
    return model.rotor.stable_step(solver)


def startup_settings(model: Model) -> tuple[float, str]:
    """The fixed step (s) and solver of a start-up run: ``simulation.solver``, else
    :data:`STARTUP_SOLVER`, and :func:`startup_step` for that solver."""
    solver = model.simulation.solver or STARTUP_SOLVER
    return startup_step(model, solver), solver


def check_startup_model(model: Model, *, what: str = "a start-up") -> None:
    """Refuse a model whose rotor simulates no start-up (``Rotor.start_up``: a ``driveline``).

    Parameters
    ----------
    what : str
        What needs the driveline, as the message says it (e.g. ``"a start-up study"``).

    Raises
    ------
    ModelError
        Naming the model file and ``rotor.type``.
    """
    from cpva_mbs.modelfile.registry import ROTORS

    if not model.rotor.start_up:
        types = " or ".join(f'"{name}"' for name, cls in ROTORS.items() if cls.start_up)
        raise ModelError(f"{what} needs [rotor] type = {types}, got {model.rotor.type!r}",
                         source=model.path, field="rotor.type")


DETECT = "detect"
"""``phases=DETECT``: detect the phases even when the model file gives them."""


def model_phases(model: Model, end_time: float | None = None) -> tuple[float, float] | None:
    """The model file's phase bounds ``(a_end, c_start)`` (s, ``[analysis] phases``), checked
    against the run's end time (s; default the model's).

    Raises
    ------
    ModelError
        If phase C would start at or after the end of the run.
    """
    bounds = model.analysis.phases
    if bounds is None:
        return None
    end = model.simulation.end_time if end_time is None else end_time
    if not bounds[1] < end:
        raise ModelError(f"phase C starts at {bounds[1]:g} s, not before the end of the run ({end:g} s): "
                         "simulate longer, or give --phases A_END:C_START (or --phases detect)",
                         source=model.path, field="analysis.phases")
    key_off = model.rotor.key_off()
    if key_off is not None and key_off < end and not bounds[1] < key_off:
        raise ModelError(f"phase C starts at {bounds[1]:g} s, not before the key-off (rotor.stop.key_off_time = "
                         f"{key_off:g} s): give a later key-off, or --phases A_END:C_START (or --phases detect)",
                         source=model.path, field="analysis.phases")
    return bounds


def simulate_startup(
    model: Model,
    *,
    end_time: float | None = None,
    step: float | None = None,
    phases: Phases | str | None = None,
    progress: bool | None = None,
    failed_result_path: str | Path | None = None,
) -> tuple[Result, StartupReport]:
    """Simulate a start-up and compute its phase metrics.

    Parameters
    ----------
    model : Model
        With a ``driveline`` rotor.
    end_time, step : float, optional
        Override simulated time and step, s.
    phases : Phases or ``"detect"``, optional
        Given phase boundaries; default: the model file's ``[analysis] phases`` if it has
        them, else detected; ``"detect"``: detected in any case. The report's
        ``extra["phases_source"]`` says which (``"given"``, ``"model file"``, ``"detected"``)
        and ``extra["detected_phases"]`` holds the detected bounds (``a_end``, ``c_start``, s)
        or the reason detection failed (``error``), whichever bounds the metrics use.
    failed_result_path : path, optional
        Where the run up to a failure or an interrupt is saved (:func:`cpva_mbs.simulate`).

    Raises
    ------
    ModelError
        If the rotor is not a driveline, or the model's phases do not fit in the run (phase C
        must start before the end of the run and before a key-off).
    ValueError
        Given phases whose C starts at or after the key-off.
    SimulationError
        If the integration fails.
    """
    from cpva_mbs.run.simulate import simulate

    check_startup_model(model)
    if isinstance(phases, str) and phases != DETECT:
        raise ValueError(f"phases: expected a Phases, {DETECT!r} or None, got {phases!r}")
    if phases is None:
        model_phases(model, end_time)  # refused before the run, not after it
    elif isinstance(phases, Phases):
        key_off = model.rotor.key_off()
        end = model.simulation.end_time if end_time is None else end_time
        if key_off is not None and key_off < end and not phases.c_start < key_off:
            raise ValueError(f"phases: phase C starts at {phases.c_start:g} s, not before the key-off "
                             f"(rotor.stop.key_off_time = {key_off:g} s)")
    default_step, solver = startup_settings(model)
    result = simulate(model, end_time=end_time, step=step if step is not None else default_step, solver=solver,
                      progress=progress, failed_result_path=failed_result_path)
    return result, startup_report(model, result, phases=phases)


def startup_report(model: Model, result: Result, *, phases: Phases | str | None = None) -> StartupReport:
    """The phase metrics of a start-up run of ``model``.

    Parameters
    ----------
    phases : Phases or ``"detect"``, optional
        As for :func:`simulate_startup`: given bounds, else the model file's ``[analysis]
        phases``, else (or with ``"detect"``) detected from the starter's disengagement and
        the idle settling.

    Returns
    -------
    StartupReport
        With ``extra`` holding ``phases_source``, ``detected_phases``, ``absorbers``
        (:func:`absorber_summary`) and ``wall_time_s`` (the run's, s).

    Raises
    ------
    ValueError
        When the phases are to be detected and detection fails.

    A driveline with a key-off (``[rotor.stop] key_off_time``) gets the stop phase from the
    key-off to the end of the run: the report's ``stop`` (:class:`~cpva_mbs.analysis.startup.StopMetrics`),
    with phase C ending at the key-off.
    """
    from cpva_mbs.analysis.startup import detect_result_phases

    try:
        detected = detect_result_phases(result)
        found: dict[str, Any] = {"a_end": detected.a_end, "c_start": detected.c_start}
    except ValueError as exc:
        detected, found = None, {"error": str(exc)}
    bounds = model.analysis.phases if phases is None else None
    if isinstance(phases, Phases):
        used, source = phases, "given"
    elif bounds is not None:
        used, source = Phases(float(bounds[0]), float(bounds[1]), float(result.time[-1]), detected=False), "model file"
    else:
        if detected is None:
            raise ValueError(found["error"])
        used, source = detected, "detected"
    report = analyse_startup(result, phases=used)
    report.extra["phases_source"] = source
    report.extra["detected_phases"] = found
    report.extra["absorbers"] = absorber_summary(result, report.phases)
    report.extra["wall_time_s"] = result.wall_time
    return report


def absorber_summary(result: Result, phases: Phases) -> dict[str, Any]:
    """What the pendula do per phase.

    Returns
    -------
    dict
        Empty without pendula; else ``pendula`` (labels), per phase ``"A"``, ``"B"``, ``"C"``
        (and ``"stop"`` after a key-off):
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
    names = ("A", "B", "C") + (("stop",) if phases.key_off is not None else ())
    for name in names:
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
