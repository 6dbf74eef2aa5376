"""The contact-event model's fixed-step RK44 run as compiled code.

The contact-event model (a tree of axial links and event pendula, one eliminated ODE whose
right-hand side is :class:`~cpva_mbs.run.exudyn.reduced.CompiledAccelerations`) runs at the
step of the contacts' normal modes (~1e-5 s, ~100,000 steps per simulated second). Through
Exudyn's explicit solver, each of RK44's four stages is a call from C++ into Python and on into
Numba, plus the step hook's call; most of a step's time goes to the calls rather than to the
equations. Here the same classical RK44 (Butcher tableau c = (0, 1/2, 1/2, 1), b = (1/6,
1/3, 1/3, 1/6)) on ``q'' = f(t, q, q')`` runs as one compiled call per step: the stages, the
compiled force kernels (the driveline's) and the end-of-step accelerations that are stored
and serve as the next step's first stage. Between steps the run does what Exudyn's pre-step
hook does, with the same :class:`~cpva_mbs.run.exudyn.pre_step.PreStep` (the pendula's modes
and rate projections, the discrete states, the checks, the monitor, the progress report), on
the run's own arrays.

The run follows Exudyn's solver so that both take the same decisions (a roller's mode at a
tie follows the last bit of the state): the hook gets the time at the step's end (Exudyn's
pre-step time, accumulated step by step, the last step shortened so as not to pass the start
time plus the steps times the step) with the state at its start, and zero accelerations
before the first step; the vector updates round as Exudyn's do (fused multiply-adds in
blocks of four elements, :func:`_make_sums`). Where the step hook changes a
mode, a rate or a discrete state, the first stage is evaluated afresh at the step's start
(so the step sees the state the hook left); otherwise it is the previous step's end-of-step
accelerations, the same values. Samples are stored every ``output_step`` (every step
without one), the first at the start with its accelerations.

The run is used for the eliminated ODE with event pendula and RK44 whenever every force
kernel of the tree has a compiled evaluation (:func:`runs_compiled`); otherwise Exudyn's
solver runs it. The two agree to 1e-15 of each coordinate's range over 10 ms of the
driveline's start with 8 CS pendula, mode history identical
(tests/unit/run/exudyn/test_compiled_rk.py).
"""
from __future__ import annotations

import time

import numpy as np

from cpva_mbs.core.collection import paused_collection

__all__ = ["integrate", "runs_compiled"]

SOLVER = "rk44"
"""The one explicit solver this loop runs (the contact-event model's)."""


def runs_compiled(handles: dict, solver: str) -> bool:
    """Whether the run of the assembled system ``handles`` with ``solver`` runs here: the
    eliminated ODE with event pendula, RK44, the original coordinate order and every force
    kernel compiled."""
    from cpva_mbs.run.exudyn.reduced import CompiledAccelerations

    rhs = handles.get("user_function")
    if solver != SOLVER or not handles.get("eliminated") or not isinstance(rhs, CompiledAccelerations):
        return False
    if not rhs.events or handles["ode2_index"] != list(range(len(handles["ode2_index"]))):
        return False
    return all(function is not None for function, *_ in rhs.force_steps())


class _SystemState:
    """The run's coordinates, rates and accelerations, read and set by the step hook as it
    reads and sets Exudyn's system data (the same four calls; the arrays themselves, which
    the hook only reads, except the rates it sets)."""

    __slots__ = ("q", "v", "a", "rates_set")

    def __init__(self, q: np.ndarray, v: np.ndarray, a: np.ndarray):
        self.q, self.v, self.a = q, v, a
        self.rates_set = False

    def GetODE2Coordinates(self) -> np.ndarray:  # noqa: N802 (the step hook's Exudyn names)
        return self.q

    def GetODE2Coordinates_t(self) -> np.ndarray:  # noqa: N802
        return self.v

    def GetODE2Coordinates_tt(self) -> np.ndarray:  # noqa: N802
        return self.a

    def SetODE2Coordinates_t(self, v) -> None:  # noqa: N802
        if v is not self.v:
            self.v[:] = v
        self.rates_set = True


def system_state(tree) -> _SystemState:
    """The arrays of a compiled run of ``tree``, at its links' initial values (rad, m and
    their rates; accelerations zero until the run starts), for the step hook."""
    q = np.array([float(link.q0) for link in tree.links])
    v = np.array([float(link.v0) for link in tree.links])
    return _SystemState(q, v, np.zeros(len(q)))


def integrate(tree, handles: dict, hook, state: _SystemState, *, start_time: float, step: float, steps: int,
              output_step: float | None) -> tuple:
    """Run ``steps`` RK44 steps of ``step`` (s) from ``start_time`` (s) on the state ``state``
    (:func:`system_state`, which ``hook``, the run's :class:`~cpva_mbs.run.exudyn.pre_step.PreStep`,
    reads and sets). Returns ``(samples, ok, message, interrupted, wall)``: the samples ``(t,
    q, q_t, q_tt)`` (s; samples x coordinates) every ``output_step`` (s; every step for
    None), the first at the start; ``ok`` False when the state became non-finite (the samples
    keep that state, which the caller cuts); a stop by the hook (a failed check, the monitor)
    leaves ``ok`` True, and the caller tells from the hook and the samples' end what stopped it; the wall time, s. Ctrl-C stops the
    run with ``interrupted`` True and the samples so far."""
    rhs = handles["user_function"]
    n = tree.size
    q, v, a = state.q, state.v, state.a
    every = 1 if output_step is None else max(1, int(round(output_step / step)))
    stored = steps // every + 1
    t_out = np.empty(stored)
    out = np.empty((3, stored, n))
    kernel, args = rhs.kernel_and_arguments()
    functions, data, currents, owners = rhs.compiled_force_arguments()
    advance = _advance(kernel, functions)
    forces, work = np.zeros(n), np.zeros((9, n))
    stepper = hook.stepper
    dirty = [True]
    # the pendula's signals, stored at each sample from the terms the end-of-step evaluation leaves
    store = stepper.signal_store(stored) if stepper is not None else None
    if store is not None:
        store, signals = store
        aux, modes, carrier = stepper.aux, stepper.modes, stepper.carrier

    def forget():  # a mode or a rate changed in the step hook: the first stage afresh
        dirty[0] = True
        rhs.forget()

    if stepper is not None:
        stepper.forget = forget
    ok, message, interrupted = True, "", False
    count = 0
    active = hook.active
    start = time.perf_counter()
    with paused_collection():  # the hook's small objects would wake the collector every few steps
        try:
            _refresh(currents, owners)
            advance(float(start_time), 0.0, q, v, a, True, args, data, currents, forces, work)  # a at the start
            if stepper is not None:  # that evaluation left the pendula's terms at this state
                stepper.aux_fresh = True
            t_out[0], out[0, 0], out[1, 0], out[2, 0] = start_time, q, v, a
            if store is not None:
                store(aux, modes, carrier, a, signals[0])
            count = 1
            a[:] = 0.0  # what Exudyn's solver shows the hook before its first step
            dirty[0] = True
            t = float(start_time)
            last = float(start_time) + steps * step  # Exudyn's end time, which its last step does not pass
            for k in range(steps):
                h = step if k < steps - 1 else min(step, last - t)
                end = t + h  # accumulated, as Exudyn's solver does
                state.rates_set = False
                # Exudyn's pre-step time is the step's end while the state is at its start
                if active and not hook(None, end):  # a failed check or the monitor: the caller tells
                    break
                fresh = dirty[0] or state.rates_set or _refresh(currents, owners)
                dirty[0] = False
                finite = advance(t, h, q, v, a, fresh, args, data, currents, forces, work)
                if stepper is not None:  # the end-of-step evaluation left the pendula's terms there
                    stepper.aux_fresh = finite
                t = end
                if (k + 1) % every == 0 or not finite:
                    t_out[count], out[0, count], out[1, count], out[2, count] = t, q, v, a
                    if store is not None:
                        store(aux, modes, carrier, a, signals[count])
                    count += 1
                if not finite:
                    ok = False
                    break
        except KeyboardInterrupt:
            ok, interrupted = False, True
    wall = time.perf_counter() - start
    rhs.forget()
    # the samples as views of the loop's buffer (each block's leading rows are contiguous):
    # copying half a gigabyte of a long run costs more than its diagnostics; a run that
    # stopped early (a hand-back, a failure) keeps only what it filled
    if 2 * count < stored:
        samples = (t_out[:count].copy(), out[0, :count].copy(), out[1, :count].copy(), out[2, :count].copy())
    else:
        samples = (t_out[:count], out[0, :count], out[1, :count], out[2, :count])
    if store is not None:
        stepper.keep_signals(samples[0].copy(), signals[:count])
    return samples, ok, message, interrupted, wall


def _refresh(currents: tuple, owners: tuple) -> bool:
    """Copy the discrete states' values into the compiled force kernels' buffers; True when
    one changed."""
    changed = False
    for buffer, states in zip(currents, owners):
        for k, s in enumerate(states):
            value = s.current
            if buffer[k] != value:
                buffer[k] = value
                changed = True
    return changed


_ADVANCE: dict = {}


def _advance(kernel, functions: tuple):
    """The compiled RK44 step for the right-hand side ``kernel`` (the compiled event kernel)
    and the compiled force kernels ``functions``, made once per process and combination
    (Numba compiles it at the first call, about a second; the kernels it calls come from
    their caches)."""
    key = (kernel, functions)
    if key not in _ADVANCE:
        _ADVANCE[key] = _make_advance(kernel, _make_forces(functions))
    return _ADVANCE[key]


def _make_forces(functions: tuple):
    """A compiled ``forces(t, q, v, data, currents, out)``: zero, then each of ``functions``
    (``f(t, q, v, data[i], currents[i], out)``, adding) in order."""
    import numba

    @numba.njit(cache=False)
    def none(t, q, v, data, currents, out):  # pragma: no cover (compiled)
        out[:] = 0.0

    chain = none
    for i, function in enumerate(functions):
        chain = _link(chain, function, i)
    return chain


def _link(previous, function, i: int):
    import numba

    @numba.njit(cache=False)
    def forces(t, q, v, data, currents, out):  # pragma: no cover (compiled)
        previous(t, q, v, data, currents, out)
        function(t, q, v, data[i], currents[i], out)

    return forces


def _make_sums():
    """The RK44 vector updates over elements ``[start, stop)``: a stage's state ``out = x +
    c k`` and the step's ``x += b1 k1 + b2 k2 + b2 k3 + b1 k4`` (``b1 = h/6``, ``b2 = h/3``,
    summed stage by stage), once with each product-and-add fused (one rounding, as vector
    instructions do) and once plain. Exudyn's solver updates its vectors in blocks of four
    elements by fused instructions and the rest plainly; the loop does the same so that both
    round alike (a contact's mode decision at a tie follows the last bit of the state)."""
    import numba

    def stage(start, stop, out, x, c, k):  # pragma: no cover (compiled)
        for i in range(start, stop):
            out[i] = x[i] + c * k[i]

    def total(start, stop, x, k1, k2, k3, k4, b1, b2):  # pragma: no cover (compiled)
        for i in range(start, stop):
            x[i] = (((x[i] + b1 * k1[i]) + b2 * k2[i]) + b2 * k3[i]) + b1 * k4[i]

    fused, plain = numba.njit(cache=False, fastmath={"contract"}), numba.njit(cache=False)
    return fused(stage), plain(stage), fused(total), plain(total)


def _make_advance(kernel, forces):
    import numba

    fused_stage, plain_stage, fused_total, plain_total = _make_sums()

    @numba.njit(cache=False)
    def rate(t, q, v, args, data, currents, ext, out):  # pragma: no cover (compiled)
        forces(t, q, v, data, currents, ext)
        kernel(t, q, v, ext, *args, out)

    @numba.njit(cache=False)
    def combine(n, out, x, c, k):  # pragma: no cover (compiled)
        blocks = n - n % 4
        fused_stage(0, blocks, out, x, c, k)
        plain_stage(blocks, n, out, x, c, k)

    @numba.njit(cache=False)
    def advance(t, h, q, v, a, fresh, args, data, currents, ext, work):  # pragma: no cover (compiled)
        """One classical RK44 step of ``h`` (s) from ``t`` on ``q'' = f``, in place; ``a``:
        in, f at the start (unless ``fresh``: evaluated here); out, f at the end. ``h = 0``
        only evaluates ``a``. False when the end state is not finite."""
        n = q.shape[0]
        if fresh:
            rate(t, q, v, args, data, currents, ext, a)
        if h == 0.0:
            return True
        qs, k2, k3, k4, v2, v3, v4 = work[0], work[2], work[3], work[4], work[5], work[6], work[7]
        half = 0.5 * h
        combine(n, qs, q, half, v)
        combine(n, v2, v, half, a)
        rate(t + half, qs, v2, args, data, currents, ext, k2)
        combine(n, qs, q, half, v2)
        combine(n, v3, v, half, k2)
        rate(t + half, qs, v3, args, data, currents, ext, k3)
        combine(n, qs, q, h, v3)
        combine(n, v4, v, h, k3)
        rate(t + h, qs, v4, args, data, currents, ext, k4)
        blocks = n - n % 4
        b1, b2 = h * (1.0 / 6.0), h * (1.0 / 3.0)
        fused_total(0, blocks, q, v, v2, v3, v4, b1, b2)
        plain_total(blocks, n, q, v, v2, v3, v4, b1, b2)
        fused_total(0, blocks, v, a, k2, k3, k4, b1, b2)
        plain_total(blocks, n, v, a, k2, k3, k4, b1, b2)
        finite = True
        for i in range(n):
            if not (np.isfinite(q[i]) and np.isfinite(v[i])):
                finite = False
        if finite:
            rate(t + h, q, v, args, data, currents, ext, a)
        return finite

    return advance
