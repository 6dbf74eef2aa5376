"""One run: a :class:`cpva_mbs.mechanics.TreeSystem` built (:mod:`~cpva_mbs.run.exudyn.assembly`),
integrated headless with its pre-step function (:mod:`~cpva_mbs.run.exudyn.pre_step`), and
returned as plain NumPy arrays (:class:`~cpva_mbs.run.exudyn.solution.RawSolution`), cut
where the state stops being valid or a check fails."""
from __future__ import annotations

import time
from typing import Callable

import exudyn

from cpva_mbs.run.exudyn import compiled_rk
from cpva_mbs.run.exudyn.assembly import build_system
from cpva_mbs.run.exudyn.diagnostics import evaluate_run
from cpva_mbs.run.exudyn.pre_step import PreStep
from cpva_mbs.run.exudyn.solution import RawSolution, cut_at_limits, cut_non_finite, read_samples, state_history
from cpva_mbs.run.exudyn.solvers import EXPLICIT, SOLVERS, check_solver, run_settings
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.core.options import SPECTRAL_RADIUS

__all__ = ["solve"]


def solve(
    tree: TreeSystem,
    *,
    end_time: float,
    step: float,
    solver: str = "rk67",
    output_step: float | None = None,
    progress: Callable[[float], None] | None = None,
    progress_interval: float = 0.5,
    spectral_radius: float = SPECTRAL_RADIUS,
    newton_tolerance: float = 1e-6,
    split: bool = True,
    eliminate: bool = True,
    start_time: float = 0.0,
    monitor: Callable[[float, list, list], str | None] | None = None,
    monitor_period: float | None = None,
    compiled_loop: bool = True,
) -> RawSolution:
    """Integrate ``tree`` from ``start_time`` (s, default 0; the links' ``q0``/``v0`` and the
    states' ``initial`` are the state there) to ``end_time`` (s) with a fixed ``step`` (s).

    ``progress(t)`` is called about every ``progress_interval`` simulated seconds (s).
    A solver failure does not raise here: the returned :class:`RawSolution` has ``ok=False``
    and the samples up to the failure.

    ``split``: with the implicit solver, build trees of
    :data:`~cpva_mbs.run.exudyn.assembly.SYMBOLIC_MAX_SIZE` or more coordinates as several
    smaller trees with symbolic force functions (same equations, about 2x faster for the
    roller-slot model; :func:`~cpva_mbs.run.exudyn.assembly.build_system`); ``False``
    keeps one tree with a Python force function.

    ``eliminate``: with an explicit solver, run a tree of axial links and pose bodies as one
    ODE solved for its accelerations (:mod:`cpva_mbs.run.exudyn.reduced`: no Python mass-matrix
    call per stage; a recorded symbolic right-hand side below
    :data:`~cpva_mbs.run.exudyn.assembly.SYMBOLIC_MAX_SIZE` coordinates, a compiled one from
    there on); ``False`` keeps the kinematic tree with the Python mass matrix.

    ``monitor(t, q, q_t)`` (plain lists of the tree's coordinates) is called at the start of
    a step about every ``monitor_period`` (s; default every step); when it returns a reason
    (a string) the run stops there: ``ok`` stays True, the
    samples end at that time and ``info["monitor_stop"]`` holds ``{"time", "reason"}``
    (how a contact model hands back to a cheaper one mid-run).

    ``compiled_loop``: run the contact-event model (the eliminated ODE with event pendula,
    RK44) by the compiled step of :mod:`~cpva_mbs.run.exudyn.compiled_rk` (the same steps,
    stages, hook calls and rounding as Exudyn's RK44, 2.4x faster: 4.0 against 9.6 s wall per
    simulated second of the start-up with 8 CS pendula on the event model throughout, minimum
    of two runs of 0.2 s each, 2026-12-24); ``False`` keeps Exudyn's solver.
    """
    check_solver(solver)
    # Trees of 8+ coordinates are split for symbolic force functions; the trunk copies are
    # constraints, which only the implicit solver takes.
    container, mbs, handles = build_system(tree, split=split and solver == "generalized_alpha",
                                           eliminate=eliminate and solver in EXPLICIT)
    if tree.pins and solver != "generalized_alpha":
        raise ValueError(f"this model has pin constraints: it needs solver 'generalized_alpha', not {solver!r}")
    steps = int(round((end_time - start_time) / step))
    settings = run_settings(solver, start_time=start_time, step=step, steps=steps, output_step=output_step,
                            spectral_radius=spectral_radius, newton_tolerance=newton_tolerance)
    end = settings.timeIntegration.endTime
    if compiled_loop and compiled_rk.runs_compiled(handles, solver):  # the contact-event model: one compiled call a step
        state = compiled_rk.system_state(tree)
        hook = PreStep(tree, state, handles, step=step, start_time=start_time, progress=progress,
                       progress_interval=progress_interval, monitor=monitor, monitor_period=monitor_period)
        samples, ok, message, interrupted, wall = compiled_rk.integrate(
            tree, handles, hook, state, start_time=start_time, step=step, steps=steps, output_step=output_step)
    else:
        hook = PreStep(tree, mbs.systemData, handles, step=step, start_time=start_time, progress=progress,
                       progress_interval=progress_interval, monitor=monitor, monitor_period=monitor_period)
        if hook.active:
            mbs.SetPreStepUserFunction(hook.__call__)
        first = _start_accelerations(tree, handles, start_time) if solver in EXPLICIT else None
        ok, message, interrupted, wall = _integrate(mbs, settings, solver)
        samples = read_samples(mbs, handles, tree.size)
        if first is not None and len(samples[0]) and samples[0][0] == start_time:
            samples[3][0] = first
    samples, ok, message = _valid_samples(samples, ok, message, hook, end, 0.5 * (output_step or step), interrupted)
    violation: dict = {}
    samples, left = cut_at_limits(tree.bodies, samples, violation)
    if left is not None:
        ok, message = False, left
    diagnostics, (t, q, q_t, q_tt, history, ok, message) = _evaluate(tree, hook, samples, ok, message, violation)
    info = _info(handles, hook, ok=ok, interrupted=interrupted, violation=violation, solver=solver, step=step,
                 steps=steps, output_step=output_step or step)
    del container  # release the C++ system before returning plain arrays
    return RawSolution(t, q, q_t, q_tt, ok, message, wall, info, history, diagnostics)


def _start_accelerations(tree: TreeSystem, handles: dict, start_time: float):
    """The accelerations at the run's start (rad/s^2 or m/s^2 per coordinate), from the
    initial state, for a tree run as one eliminated ODE; None otherwise. Exudyn's explicit
    solvers store zero accelerations at the first sample (they compute accelerations at the
    end of each step), and what is recovered from the motion there (rolling contact forces,
    the checks on them) needs the true ones: a run that starts mid-motion (a hand-over)
    would otherwise see its carrier's acceleration as zero at that instant."""
    if not handles.get("eliminated"):
        return None
    import numpy as np

    from cpva_mbs.core.xmath import NUMPY
    from cpva_mbs.run.exudyn.reduced import CompiledAccelerations, accelerations

    q0 = np.array([link.q0 for link in tree.links], float)
    v0 = np.array([link.v0 for link in tree.links], float)
    rhs = handles["user_function"]
    if isinstance(rhs, CompiledAccelerations):
        out = np.array(rhs(start_time, q0, v0), float)
        rhs.forget()
        return out
    return np.array([float(value) for value in accelerations(NUMPY, tree, start_time, q0, v0)], float)


def _integrate(mbs, settings, solver: str) -> tuple[bool, str, bool, float]:
    """Run Exudyn's solver on the assembled ``mbs``: ``(ok, message, interrupted, wall time
    in s)``; a failure or Ctrl-C does not raise (the stored samples are kept)."""
    ok, message, interrupted = True, "", False
    start = time.perf_counter()
    # Exudyn prints hints and performance warnings to stdout; stdout belongs to the caller
    # (``cpva-mbs simulate --json`` prints exactly one JSON object there).
    exudyn.config.suppressWarnings = True
    exudyn.config.printToConsole = False
    try:
        success = mbs.SolveDynamic(settings, solverType=SOLVERS[solver], showHints=False)
        if success is False:
            ok, message = False, "the solver reported failure (no convergence)"
    except KeyboardInterrupt:  # Ctrl-C: keep what was computed, the caller reports it
        ok, interrupted = False, True
    except Exception as exc:  # Exudyn raises its own error types; keep what was computed.
        # Ctrl-C inside a Python callback reaches here wrapped ("returned a result with an
        # exception set"), the KeyboardInterrupt as its cause
        interrupted = isinstance(exc.__cause__, KeyboardInterrupt) or isinstance(exc.__context__, KeyboardInterrupt)
        ok, message = False, "" if interrupted else f"the solver stopped: {exc}"
    finally:
        exudyn.config.printToConsole = True
    return ok, message, interrupted, time.perf_counter() - start


def _valid_samples(samples: tuple, ok: bool, message: str, hook: PreStep, end: float, margin: float,
                   interrupted: bool):
    """``(samples, ok, message)``: the samples up to the first non-finite one; or, when they
    end more than ``margin`` (s) before the run's ``end`` (s) without an error or a monitor
    stop, ``ok`` False with the failed check's message or the early stop's time; after
    Ctrl-C (``interrupted``), the message says where the run was interrupted."""
    samples, bad_time = cut_non_finite(samples)
    t = samples[0]
    if bad_time is not None:
        ok, message = False, message or f"the state became non-finite at t = {bad_time:.6g} s (solver diverged)"
    elif ok and len(t) and t[-1] < end - margin and hook.monitor_stop is None:
        ok, message = False, hook.stopped or (
            f"the solver stopped early at t = {t[-1]:.6g} s of {end:.6g} s without reporting an error")
    if interrupted:
        message = f"interrupted (Ctrl-C) at t = {t[-1] if len(t) else 0.0:.6g} s of {end:.6g} s"
    return samples, ok, message


def _evaluate(tree: TreeSystem, hook: PreStep, samples: tuple, ok: bool, message: str, violation: dict):
    """The discrete states' history, the diagnostics and checks on ``samples`` (which a failed
    check cuts: :func:`~cpva_mbs.run.exudyn.diagnostics.evaluate_run`) and the event
    pendula's signals; the states' ``current`` back at their initial values.
    Returns ``(diagnostics, (t, q, q_t, q_tt, history, ok, message))``."""
    history = state_history(tree.states, hook.history, samples[0])
    diagnostics, run = evaluate_run(tree, *samples, history, ok, message, violation)
    t, q, q_t, q_tt = run[:4]
    if hook.stepper is not None and len(t):
        diagnostics.update(hook.stepper.diagnostics(t, q, q_t, q_tt))
    for s in tree.states:
        s.current = s.initial  # leave the system description reusable
    return diagnostics, run


def _info(handles: dict, hook: PreStep, *, ok: bool, interrupted: bool, violation: dict, **run) -> dict:
    """What ran: the run's settings ``run``, Exudyn's version and module, the formulation, and
    how the run ended (a violation, a monitor stop, Ctrl-C)."""
    info = dict(run)
    info.update(exudyn_version=exudyn.__version__, exudyn_module=getattr(exudyn, "_compiledModuleName", "exudynCPP"),
                formulation="eliminated_ode" if handles.get("eliminated") else "kinematic_tree")
    if handles.get("eliminated"):  # recorded expression (< 8 coordinates) or compiled Numba loop
        info["right_hand_side"] = "compiled" if handles.get("python_forces") else "symbolic"
    if violation:
        info["violation"] = dict(violation)
    if hook.monitor_stop is not None and ok:
        info["monitor_stop"] = hook.monitor_stop
    if interrupted:
        info["interrupted"] = True
    return info
