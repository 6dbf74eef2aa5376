"""Run an engine start-up (a ``driveline`` model) and analyse it in one call.

:func:`simulate_startup` is the whole chain (``cpva-mbs startup``): :func:`check_startup_model`
-> :func:`startup_settings` -> :func:`~cpva_mbs.run.simulate.simulate` -> :func:`startup_report`,
which adds the rattle metrics of the pendula per phase (start, idle, stop) to a run with end
stops or roller contacts (:class:`StartupRunReport`).
A start-up study (:mod:`cpva_mbs.workflows.studies.analyses`) runs the same stages, the simulation in one
worker task and the report in another.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from cpva_mbs.analysis.rattle import RattleReport
from cpva_mbs.analysis.startup import Phases, StartupReport, analyse_startup
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model.spec import Model
from cpva_mbs.run.results import Result

NOT_MONITORED = "no end stops or roller contacts: impacts not monitored"
"""The rattle note of a run whose pendula have no contact diagnostics."""
COMPACT_RESULT = "the result is compact and keeps no impacts: rattle not known (simulate with the full history)"
"""The rattle note of a compact result with contact diagnostics."""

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
) -> tuple[Result, StartupRunReport]:
    """Simulate a start-up and compute its phase metrics and rattle metrics (:func:`startup_report`).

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


def startup_report(model: Model, result: Result, *, phases: Phases | str | None = None,
                   rattle: bool = True) -> StartupRunReport:
    """The phase metrics of a start-up run of ``model``.

    Parameters
    ----------
    phases : Phases or ``"detect"``, optional
        As for :func:`simulate_startup`: given bounds, else the model file's ``[analysis]
        phases``, else (or with ``"detect"``) detected from the starter's disengagement and
        the idle settling.
    rattle : bool
        Compute the rattle metrics (:func:`startup_rattle`); False leaves ``rattle`` None and
        ``rattle_note`` empty.

    Returns
    -------
    StartupRunReport
        With ``extra`` holding ``phases_source``, ``detected_phases``, ``absorbers``
        (:func:`absorber_summary`) and ``wall_time_s`` (the run's, s), and the rattle metrics
        per pendulum and phase (``rattle``, or the ``rattle_note`` saying why there are none).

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
    base = analyse_startup(result, phases=used)
    report = StartupRunReport(**{f.name: getattr(base, f.name) for f in fields(StartupReport)})
    report.extra["phases_source"] = source
    report.extra["detected_phases"] = found
    report.extra["absorbers"] = absorber_summary(result, report.phases)
    report.extra["wall_time_s"] = result.wall_time
    if rattle:
        report.rattle, report.rattle_note = startup_rattle(result, report.phases)
    return report


def startup_rattle(result: Result, phases: Phases) -> tuple[RattleReport | None, str]:
    """The rattle metrics of a start-up run per pendulum and phase, and a note.

    Parameters
    ----------
    result : Result
        A start-up run (full history).
    phases : Phases
        Its phase bounds (s); the rattle phases are ``"start"``, ``"idle"`` and, after a
        key-off, ``"stop"`` (:func:`cpva_mbs.analysis.startup.startup_phases`).

    Returns
    -------
    (RattleReport or None, str)
        :func:`cpva_mbs.analysis.rattle.rattle` over those phases when the run stores contact
        diagnostics (end stops or roller contacts), with an empty note; else None and the
        reason (:data:`NOT_MONITORED` for a run with pendula; :data:`COMPACT_RESULT` for a
        compact result, empty when it carries a study's rattle summary in ``meta["rattle"]``,
        :mod:`cpva_mbs.workflows.studies.rattle_report`; empty without pendula).
    """
    from cpva_mbs.analysis.contact_events import roller_names
    from cpva_mbs.analysis.rattle import rattle
    from cpva_mbs.analysis.startup import startup_phases

    if not roller_names(result.extra):
        return None, NOT_MONITORED if result.pendulum_labels else ""
    if result.is_compact:
        return None, "" if result.meta.get("rattle") is not None else COMPACT_RESULT
    return rattle(result, startup_phases(result, phases)), ""


@dataclass
class StartupRunReport(StartupReport):
    """A start-up report (:class:`~cpva_mbs.analysis.startup.StartupReport`) with the
    pendula's rattle metrics per phase.

    Attributes
    ----------
    rattle : RattleReport or None
        Per pendulum and phase (``"start"``, ``"idle"``, ``"stop"``) the impact count, impact
        velocities (m/s), impulses (N s), energy lost (J), peak force (N), lifted and sliding
        time (s) and speed band (rpm) of :func:`cpva_mbs.analysis.rattle.rattle`; None for a
        run without contact diagnostics (impacts not monitored: no values, never zeros).
    rattle_note : str
        Why ``rattle`` is None (empty when it is not, or when the run has no pendula).
    """

    rattle: RattleReport | None = None
    rattle_note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The start-up report's dict with ``"rattle"`` (:meth:`RattleReport.to_dict`, every
        impact included) when the metrics exist, else ``"rattle_note"`` when it says why not."""
        out = super().to_dict()
        if self.rattle is not None:
            out["rattle"] = self.rattle.to_dict()
        elif self.rattle_note:
            out["rattle_note"] = self.rattle_note
        return out

    def rattle_table(self) -> str:
        """A compact text table of the rattle metrics, one row per pendulum and phase
        (``n/a``: undefined), with a note for the pendula whose impacts are not monitored;
        the note alone without metrics; empty without pendula."""
        r = self.rattle
        if r is None:
            return f"rattle: {self.rattle_note}" if self.rattle_note else ""
        width = max([len("pendulum")] + [len(p) for p in r.pendula])
        cols = (("impacts", 7), ("v max [m/s]", 11), ("v rms [m/s]", 11), ("impulse [N s]", 13),
                ("E lost [J]", 10), ("F peak [N]", 10), ("lifted [s]", 10), ("sliding [s]", 11),
                ("speed band [rpm]", 16))
        lines = ["rattle per pendulum and phase (end stops and roller contacts; n/a: undefined):",
                 f"{'pendulum':<{width}} {'phase':<5} " + " ".join(f"{name:>{w}}" for name, w in cols)]
        for p in r.pendula:
            for name, _, _ in r.phases:
                m = r.rows[(p, name)]
                lo, hi = m.speed_band_rpm
                band = f"{lo:.0f}-{hi:.0f}" if math.isfinite(lo) and math.isfinite(hi) else "n/a"
                cells = (str(m.impact_count), _cell(m.max_impact_velocity_m_s), _cell(m.rms_impact_velocity_m_s),
                         _cell(m.total_impulse_n_s), _cell(m.energy_lost_j), _cell(m.peak_force_n),
                         _cell(m.lifted_time_s), _cell(m.sliding_time_s), band)
                lines.append(f"{p:<{width}} {name:<5} " + " ".join(f"{c:>{w}}" for c, (_, w) in zip(cells, cols)))
        if r.unmonitored:
            lines.append(f"rattle: {', '.join(r.unmonitored)}: {NOT_MONITORED}")
        return "\n".join(lines)


def _cell(value: float) -> str:
    """A table cell of 4 significant digits, ``n/a`` when undefined."""
    return format(value, ".4g") if math.isfinite(value) else "n/a"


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
        the largest value of every diagnostic that reports contact or an end stop
        (``end``, ``stop``, ``penetration``, ``normal`` in its name): of a penetration the
        deepest one (m, 0 when never in contact: its negative values are gaps), of the others
        the largest |value|; absent when the morphology has none.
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
    contact = {k: _largest(k, v) for k, v in result.extra.items()
               if not k.startswith("state:") and any(w in k for w in ("end", "stop", "penetration", "normal"))}
    if contact:
        out["contact_max"] = contact
    out["max_swing_deg"] = math.degrees(max(max(v) for v in out["max_swing_rad"].values()))
    return out


def _largest(name: str, values) -> float:
    """The summary value of diagnostic ``name``: the deepest penetration (m, >= 0; a
    penetration's negative values are gaps, not depths), else the largest |value|."""
    values = np.asarray(values, float)
    if name.endswith("penetration"):
        return float(max(np.nanmax(values), 0.0))
    return float(np.nanmax(np.abs(values)))
