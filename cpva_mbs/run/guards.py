"""Bounds checked before anything runs: the size of a run, its time resolution, the analysis
window, the output folders, and JSON without NaN.

Every function here is pure in the sense that matters: it reads the :class:`Model` and
builds nothing heavy (no Exudyn system; for the coordinate count the solver-neutral tree of a
small model, or one-pendulum trees of the groups of a large one, never a group of ``count``
pendula), so a mistyped ``count = 1e9`` or ``tuning_order = 1e6`` is refused in milliseconds
instead of running for minutes or exhausting memory.

Limits (documented in docs/model-files.md, "Limits"; ``--no-limits``, ``limits=False`` or the
environment variable ``CPVA_MBS_NO_LIMITS=1`` lift them, the last also for a study's worker
processes):

========================  ==============================================================
:data:`MAX_STEPS`         integration steps of one run (end time / step)
:data:`MAX_COORDINATES`   coordinates of one run (or of the linearised model)
:data:`MAX_WORK`          steps x coordinates (x 5 for the implicit solver): about an
                          hour of solver time at the measured 4 us per step and coordinate
:data:`MAX_RESULT_BYTES`  memory of the full-resolution history the solver records
                          (time, q, q_t, q_tt, diagnostics)
:data:`MIN_STEPS_PER_PERIOD` fixed steps per period of the highest order of motion
:data:`MAX_SPEEDS`        speeds of a Campbell sweep (``linear --speeds``)
:data:`MAX_CASES`         cases of a study (``[[cases]]``, ``[sweep]``, ``[map]``, the
                          samples of ``[monte_carlo]``), and units of an optimisation's
                          yield constraint (``optimize --yield-samples``)
:data:`MAX_GRID_POINTS`   speeds x loads of an optimisation's grid (``optimize --speeds``,
                          ``--loads``): every design runs each point
:data:`MAX_DRAWS`         samples x pendula of one Monte-Carlo draw (each field's array)
:data:`MAX_TEXT_CHARS`    characters of a text field (names, titles, sources, notes)
========================  ==============================================================

A run-up is checked at the highest speed it reaches (``run_up.end_rpm`` above the start):
the steps per period and the default step follow that speed.

Not liftable, because no result could come out: a sample interval above the Nyquist limit of
the analysis band's top order, and a steady window shorter than one base period. A steady
window that starts inside the excitation ramp is refused by the command line unless
``--allow-ramp-window`` is given; the result is then marked (``window_inside_ramp``).
"""
from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cpva_mbs.core.errors import LimitError, ModelError
from cpva_mbs.core.fileio import json_safe  # noqa: F401 (public here too)
from cpva_mbs.model.checks import check_text  # noqa: F401 (public here too)
from cpva_mbs.core.options import MAX_TEXT_CHARS, NO_LIMITS_ENV, limits_enabled  # noqa: F401 (public here too)
from cpva_mbs.core.signals import base_order
from cpva_mbs.run.assembly import build_tree
from cpva_mbs.run.stepping import default_band_max_order, default_step, model_solver
from cpva_mbs.core.units import rpm_to_rad_s

MAX_STEPS = 20_000_000
"""Integration steps of one run. The shipped models take at most 3.3e4 (a 5 s start-up), 3.2e6
in a roller slot's penalty hand-over plan."""
MAX_COORDINATES = 2_000
"""Coordinates of one run, and of a linearised model (a dense eigen-solve of 2000 x 2000 takes
seconds). The shipped models have at most 15."""
MAX_WORK = 1e9
"""Steps x coordinates (x :data:`IMPLICIT_COST` for generalized-alpha): about an hour of solver
time at the measured ~4 us per step and coordinate of RK67 (~20 us implicit). The shipped
models take at most 4e5 (a start-up); a penalty hand-over plan up to 2.4e8
(``cs_conv_orders12_tuned``: 3.2e6 steps x 15 coordinates x 5)."""
IMPLICIT_COST = 5.0
"""Cost factor of the implicit solver per step and coordinate (Newton iterations)."""
MAX_RESULT_BYTES = 2 * 1024**3
"""Memory of the full-resolution history the solver records (time, q, q_t, q_tt and the
diagnostics at every output step), bytes; the stored result may be compacted afterwards."""
MIN_STEPS_PER_PERIOD = 10.0
"""Fixed steps per period of the highest order of motion (excitation or pendulum): below it an
explicit Runge-Kutta is inaccurate or diverges (the default step takes 24)."""
MAX_SPEEDS = 100_000
"""Speeds of a Campbell sweep (~0.2 ms each for the paper's models)."""
MAX_CASES = 10_000
"""Cases of a study, and units per design of an optimisation's yield constraint. Preparing a
case (its model varied and validated) takes 0.1-5 ms (5 ms: a Monte-Carlo sample of 8 pendula)
and running one seconds; the shipped studies have at most 240 (``study_map_order1``)."""
MAX_GRID_POINTS = 1_000
"""Speeds x loads of an optimisation's grid: every evaluated design runs each point (the
shipped example takes 3 x 1)."""
MAX_DRAWS = 1_000_000
"""Samples x pendula of a Monte-Carlo draw: one array of this many deviations per field
(8 MB), drawn before any case is built."""
RECOVERY_CHANNELS = 12
"""Diagnostic channels assumed per recovery function of a tree (a rolling roller slot's
contact forces) in the memory estimate."""


# -- size of a run ---------------------------------------------------------------------------
@dataclass(frozen=True)
class RunEstimate:
    """What a run of a model will cost, from the model alone.

    Attributes
    ----------
    steps : int
        Integration steps (end time / step).
    step : float
        Fixed step, s.
    step_source : str
        Where the step comes from: ``"argument"`` (``--step``, ``step=``), ``"simulation.step"``
        or ``"default"`` (:func:`cpva_mbs.run.simulate.default_step`).
    end_time : float
        s.
    solver : str
    coordinates : int
        Coordinates of the tree as simulated (a representative group counts once).
    diagnostics : int
        Diagnostic channels stored beside the coordinates (contact quantities).
    output_samples : int
        Stored samples.
    result_bytes : float
        Memory of the stored result, bytes.
    work : float
        steps x coordinates (x :data:`IMPLICIT_COST` implicit).
    highest_order : float
        Highest order of motion the step must resolve.
    steps_per_period : float
        Steps per period of ``highest_order`` at the highest speed of the run
        (:func:`top_speed`: a run-up's end speed).
    """

    steps: int
    step: float
    step_source: str
    end_time: float
    solver: str
    coordinates: int
    diagnostics: int
    output_samples: int
    result_bytes: float
    work: float
    highest_order: float
    steps_per_period: float


def _tree_counts(model) -> tuple[int, int]:
    """(coordinates, diagnostic channels) of ``model``'s tree (built: call with small models only)."""
    tree = build_tree(model)
    return tree.size, len(tree.diagnostics) + RECOVERY_CHANNELS * len(tree.recoveries)


def _each(group) -> bool:
    """Whether a group runs every pendulum on its own coordinates (else one representative)."""
    return bool(group.simulate_each)


def coordinate_count(model, *, every_pendulum: bool = False) -> tuple[int, int]:
    """``(coordinates, diagnostic channels)`` of ``model`` without building its groups whole.

    The rotor's tree is built alone, and each absorber group's with ONE pendulum; a group
    adds that pendulum's coordinates once when it runs as a representative
    (``simulate_each = false``), else ``count`` times. ``every_pendulum=True`` counts every
    pendulum as the linearisation builds them. A model of at most :data:`MAX_COORDINATES`
    pendula is simply built whole (exact, and the groups' fits are then cached for the run).
    """
    groups = tuple(g.with_every_pendulum() for g in model.absorbers) if every_pendulum else tuple(model.absorbers)
    if sum(g.count if _each(g) else 1 for g in groups) <= MAX_COORDINATES:
        return _tree_counts(dataclasses.replace(model, absorbers=groups))
    bare = dataclasses.replace(model, absorbers=())
    coords, diags = _tree_counts(bare)
    for group in model.absorbers:
        times = group.count if (every_pendulum or _each(group)) else 1
        try:
            one = dataclasses.replace(group, count=1)
            n, d = _tree_counts(dataclasses.replace(model, absorbers=(one,)))
            per, per_d = n - coords, d - diags
        except (TypeError, ValueError, ArithmeticError):  # a group that cannot stand alone
            per, per_d = 1, 0
        coords += max(per, 1) * times
        diags += per_d * times
    return coords, diags


def _attempt_models(model) -> list:
    """The models :func:`cpva_mbs.run.simulate.simulate` may run in turn (hand-over plans)."""
    plans = [group.attempts() for group in model.absorbers]
    depth = max((len(p) for p in plans), default=1)
    return [dataclasses.replace(model, absorbers=tuple(p[min(k, len(p) - 1)] for p in plans)) for k in range(depth)]


def estimate_run(model, *, step: float | None = None, end_time: float | None = None,
                 solver: str | None = None, plan: int | None = 0) -> RunEstimate:
    """The cost of simulating ``model``, from the model alone. ``step``, ``end_time`` (s) and
    ``solver`` override the model's as in :func:`cpva_mbs.run.simulate.simulate`.

    ``plan``: which of the model's hand-over plans (a roller slot's ``contact_model = "auto"``
    runs rolling first, then penalty contact if rolling breaks): 0 the first (default),
    ``None`` the costliest."""
    end = float(end_time if end_time is not None else model.simulation.end_time)
    best: RunEstimate | None = None
    plans = _attempt_models(model)
    if plan is not None:
        plans = plans[min(plan, len(plans) - 1):][:1]
    for current in plans:
        if step is not None:
            h, source = float(step), "argument"
        elif model.simulation.step is not None:
            h, source = float(model.simulation.step), "simulation.step"
        else:
            h, source = default_step(current), "default"
        how = solver or model_solver(current)
        steps = int(math.ceil(end / h - 1e-9)) if h > 0 else 0
        coords, diags = coordinate_count(current)
        output = model.simulation.output_step
        dt = output if output is not None and output >= h else h
        samples = int(end / dt) + 1
        highest = current.highest_order()
        period = 2.0 * math.pi / (top_speed(current)[0] * highest)
        estimate = RunEstimate(
            steps=steps, step=h, step_source=source, end_time=end, solver=how, coordinates=coords,
            diagnostics=diags, output_samples=samples, result_bytes=8.0 * samples * (1 + 3 * coords + diags),
            work=float(steps) * coords * (IMPLICIT_COST if how == "generalized_alpha" else 1.0),
            highest_order=highest, steps_per_period=period / h,
        )
        if best is None or (estimate.work, estimate.result_bytes) > (best.work, best.result_bytes):
            best = estimate
    assert best is not None
    return best


def _step_field(source: str, flag: str = "--step") -> str:
    return {"argument": flag, "simulation.step": "simulation.step"}.get(source, "simulation.step")


def _order_cause(model) -> str:
    """Which part of the model sets its highest order of motion (for messages)."""
    highest = model.highest_order()
    for i, group in enumerate(model.absorbers):
        try:
            if math.isclose(group.highest_frequency_order(), highest, rel_tol=1e-12):
                return f"the swing order {highest:.4g} of absorbers[{i}]"
        except (ValueError, ArithmeticError):
            continue
    return f"excitation order {highest:.4g}"


_OVERRIDE = f"--no-limits (or {NO_LIMITS_ENV}=1) runs it anyway"


def top_speed(model) -> tuple[float, float, str]:
    """The highest mean speed a run of ``model`` reaches: ``(rad/s, rpm, field)``, where
    ``field`` names what sets it (``"run_up.end_rpm"`` for a run-up that rises above its start,
    ``"run_up.start_rpm"`` for one that falls, else ``"rotor.speed_rpm"``)."""
    run_up = getattr(model, "run_up", None)
    if run_up is not None and max(run_up.start_rpm, run_up.end_rpm) > model.rotor.speed_rpm:
        rpm, field = ((run_up.end_rpm, "run_up.end_rpm") if run_up.end_rpm >= run_up.start_rpm
                      else (run_up.start_rpm, "run_up.start_rpm"))
        return rpm_to_rad_s(rpm), float(rpm), field
    return float(model.speed), float(model.rotor.speed_rpm), "rotor.speed_rpm"


def check_count(count: float, limit: float, *, what: str, field: str | None, source: str | None = None,
                limits: bool | None = None) -> None:
    """Refuse ``count`` (of ``what``: "Monte-Carlo samples", "map cases", ...) above ``limit``,
    before anything is built; lifted like every limit here.

    Raises
    ------
    LimitError
        Naming ``source`` and ``field``, the count and the limit.
    """
    if limits_enabled(limits) and count > limit:
        raise LimitError(f"{count:,.0f} {what} exceed the limit of {limit:,.0f}; {_OVERRIDE}",
                         source=source, field=field)


def check_monte_carlo(samples: int, pendula: int, *, field: str, source: str | None = None,
                      limits: bool | None = None) -> None:
    """Refuse a Monte-Carlo draw of ``samples`` units of ``pendula`` pendula each beyond
    :data:`MAX_CASES` units or :data:`MAX_DRAWS` deviations per field, before any is drawn.

    Raises
    ------
    LimitError
        Naming ``source`` and ``field`` (``monte_carlo.samples``, ``--yield-samples``).
    """
    check_count(samples, MAX_CASES, what="Monte-Carlo samples (each a run)", field=field, source=source,
                limits=limits)
    check_count(samples * max(pendula, 1), MAX_DRAWS, field=field, source=source, limits=limits,
                what=f"deviations per field ({samples:,} samples x {pendula:,} pendula)")


def check_run(model, *, step: float | None = None, end_time: float | None = None, solver: str | None = None,
              limits: bool | None = None, step_flag: str = "--step") -> RunEstimate:
    """Refuse a run beyond the documented limits, before anything is built.

    Parameters
    ----------
    step, end_time, solver
        As for :func:`cpva_mbs.run.simulate.simulate` (s).
    limits : bool, optional
        ``False`` skips the checks (the estimate is still returned); default
        :func:`limits_enabled`.
    step_flag : str
        How the caller names an explicit step in messages.

    Returns
    -------
    RunEstimate
        Of the model's first plan (a hand-over plan is checked when it is about to run).

    Raises
    ------
    LimitError
        Naming the model file and field, the estimate and the limit.
    """
    if limits_enabled(limits):  # a huge group is refused before its coordinates are even counted
        for i, group in enumerate(model.absorbers):
            if _each(group) and group.count > MAX_COORDINATES:
                raise LimitError(
                    f"{group.count:.4g} pendula, each simulated on its own coordinates, exceed the limit of "
                    f"{MAX_COORDINATES} coordinates per run (identical pendula run as one representative with "
                    f"simulate_each = false, where the morphology has it); {_OVERRIDE}",
                    source=model.path, field=f"absorbers[{i}].count")
    est = estimate_run(model, step=step, end_time=end_time, solver=solver)
    if not limits_enabled(limits):
        return est
    where = {"source": model.path}
    top, rpm, speed_field = top_speed(model)
    at = f"{rpm:.4g} rpm" + (f" ({speed_field})" if speed_field != "rotor.speed_rpm" else "")
    if est.step_source == "default":
        cause = (f"the default step {est.step:.3g} s resolves {_order_cause(model)} at {at} "
                 f"({est.steps_per_period:.3g} steps per period)")
        # the step follows from the orders and the speed: the text names them, a run-up's end speed as the field
        field = speed_field if speed_field != "rotor.speed_rpm" else None
    else:
        cause = f"step {est.step:.3g} s"
        field = _step_field(est.step_source, step_flag)
    if est.steps > MAX_STEPS:
        raise LimitError(f"{est.steps:.3g} integration steps ({est.end_time:g} s simulated; {cause}) exceed the "
                         f"limit of {MAX_STEPS:.3g}; check the step, the speed and the tuning order; {_OVERRIDE}",
                         field=field, **where)
    if est.coordinates > MAX_COORDINATES:
        raise LimitError(f"{est.coordinates} coordinates exceed the limit of {MAX_COORDINATES} per run; {_OVERRIDE}",
                         field="absorbers", **where)
    if est.work > MAX_WORK:
        raise LimitError(f"{est.steps:.3g} steps x {est.coordinates} coordinates ({est.solver}) = {est.work:.3g} exceed "
                         f"the limit of {MAX_WORK:.3g} (about an hour of solver time; {cause}); {_OVERRIDE}",
                         field=field, **where)
    if est.result_bytes > MAX_RESULT_BYTES:
        raise LimitError(f"the result would hold {est.output_samples:.3g} samples x {1 + 3 * est.coordinates + est.diagnostics} "
                         f"channels = {est.result_bytes / 1e9:.3g} GB, above the limit of "
                         f"{MAX_RESULT_BYTES / 1e9:.3g} GB; set simulation.output_step or shorten the run; {_OVERRIDE}",
                         field=field, **where)
    if est.steps_per_period < MIN_STEPS_PER_PERIOD:
        period = 2.0 * math.pi / (top * est.highest_order)
        raise LimitError(f"step {est.step:.3g} s gives only {est.steps_per_period:.3g} steps per period of "
                         f"{_order_cause(model)} at {at} (at least {MIN_STEPS_PER_PERIOD:g} needed, default 24): "
                         f"the run would be inaccurate or diverge; use a step <= {period / MIN_STEPS_PER_PERIOD:.3g} s; "
                         f"{_OVERRIDE}", field=field, **where)
    return est


def check_linear(model=None, n_speeds: int = 0, *, limits: bool | None = None) -> int:
    """Refuse a Campbell sweep of more than :data:`MAX_SPEEDS` speeds, and a linear analysis
    of ``model`` (if given) beyond :data:`MAX_COORDINATES` (the linearisation puts every
    pendulum on its own coordinate); returns the coordinate count (-1 when not counted)."""
    if not limits_enabled(limits):
        return -1
    if n_speeds > MAX_SPEEDS:
        raise LimitError(f"{n_speeds:.4g} speeds exceed the limit of {MAX_SPEEDS:.4g} for a Campbell sweep "
                         f"(~0.2 ms each); {_OVERRIDE}", field="--speeds")
    if model is None:
        return -1
    total = sum(g.count for g in model.absorbers)
    if total > MAX_COORDINATES:
        raise LimitError(f"{total:.4g} pendula, each a coordinate of the linearised model, exceed the limit of "
                         f"{MAX_COORDINATES} coordinates; {_OVERRIDE}", source=model.path, field="absorbers")
    coords, _ = coordinate_count(model, every_pendulum=True)
    if coords > MAX_COORDINATES:
        raise LimitError(f"{coords} coordinates exceed the limit of {MAX_COORDINATES} for a linear analysis; "
                         f"{_OVERRIDE}", source=model.path, field="absorbers")
    return coords


# -- the analysis ----------------------------------------------------------------------------
def check_nyquist(model, *, step: float | None = None, step_flag: str = "--step") -> None:
    """Refuse a sample interval at or above the Nyquist limit of the analysis band's top order
    (``analysis.band_max_order``, default 4 x the highest excitation order): the spectrum could
    not hold the orders eq. 9 sums. Not liftable by ``--no-limits``."""
    if not model.excitation.orders:
        return
    if step is not None:
        h, field = float(step), step_flag
    elif model.simulation.step is not None:
        h, field = float(model.simulation.step), "simulation.step"
    else:
        h, field = default_step(model), "simulation.step"
    output = model.simulation.output_step
    if output is not None and output >= h:
        h, field = float(output), "simulation.output_step"
    top = default_band_max_order(model)
    limit = math.pi / (model.speed * top)  # two samples per period of the top order
    if h >= limit * (1 - 1e-12):
        nyquist_order = math.pi / (model.speed * h)
        raise ModelError(
            f"sample interval {h:.3g} s is at or above the Nyquist limit {limit:.3g} s of the analysis band's top "
            f"order {top:g} at {model.rotor.speed_rpm:.4g} rpm (two samples per period): the spectrum ends at order "
            f"{nyquist_order:.3g}; use a step below {limit:.3g} s or set analysis.band_max_order below "
            f"{nyquist_order:.3g}", source=model.path, field=field)


def window_of(model) -> tuple[float, float, int]:
    """The steady window the analysis will use, ``(start, end, base periods)`` in s: from
    ``model.steady_from()`` to the end time, trimmed to whole base periods ending at the end
    (as :func:`cpva_mbs.analysis.spectrum.steady_window`)."""
    end = float(model.simulation.end_time)
    period = 2.0 * math.pi / (model.speed * base_order(model.excitation.orders))
    count = int(math.floor((end - model.steady_from()) / period + 1e-9))
    return end - count * period, end, count


def check_window(model, *, allow_ramp_window: bool = False, flag: str = "--allow-ramp-window") -> bool:
    """Refuse a steady window that is shorter than one base period, or (unless
    ``allow_ramp_window``) that starts inside the excitation ramp, where the response is still a
    transient and %Att is wrong (``pm_order2`` with a 4 s run: 86.8 % instead of 94.1 %).

    Returns
    -------
    bool
        True when the window starts inside the ramp (allowed by the flag): the result must
        then be marked.
    """
    if not model.excitation.orders:
        return False
    start, end, count = window_of(model)
    field = "analysis.steady_from"
    if count < 1:
        raise ModelError(f"the steady window from {model.steady_from():.4g} s to the end time {end:.4g} s is shorter "
                         "than one base period of the excitation: lengthen the run or start the window earlier",
                         source=model.path, field=field)
    ramp = float(model.excitation.ramp_time)
    inside = ramp > 0 and start < ramp - 1e-9
    if inside and not allow_ramp_window:
        raise ModelError(
            f"the steady window {start:.3f}-{end:.3f} s starts inside the excitation ramp (0-{ramp:g} s), where the "
            f"response is still a transient and %Att is wrong: simulate longer (an end time of {2 * ramp:g} s or more "
            f"puts the default window after the ramp) or start the window at or after {ramp:g} s, or pass {flag} to "
            "accept a result marked 'window inside the ramp'",
            source=model.path, field=field)
    return inside


# -- output folders --------------------------------------------------------------------------
def writable_dir(path: str | Path, what: str = "--out") -> Path:
    """Create ``path`` (with parents) and prove it writable by creating and removing a file
    there; any failure is a one-line :class:`ModelError` naming ``what``, the path and the
    problem (a file in the way, a read-only folder, a missing permission).

    Returns the path.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ModelError(f"{path} is a file, not a folder", field=what)
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ModelError(f"cannot create the folder {path}: {parent} is a file", field=what)
            break
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelError(f"cannot create the folder {path} ({exc.strerror or exc})", field=what) from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".cpva-mbs-write-test.", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ModelError(f"cannot write in the folder {path} ({exc.strerror or exc})", field=what) from None
    return path


# -- JSON ------------------------------------------------------------------------------------
