"""The contact-event pendula's work at the start of every step: their rollers' next modes and
the rates after a roller starts to roll (:class:`EventStepper`), and their contact signals on
the stored samples.

The step hook runs every step (~70,000 per simulated second at the event model's step), so its
per-step cost is kept small: all event bodies are stepped by one compiled call
(:func:`cpva_mbs.contact.roller_events.step_all_bodies`, the same operations as one
:func:`~cpva_mbs.contact.roller_events.step_modes` per body) on 2-D arrays packed once at
construction (coordinates, parameters, kinds, work arrays; the modes and ``aux`` are the
right-hand side's own 2-D arrays, whose rows the bodies hold), the right-hand side's memo is
dropped once per step at most, and the modes' history stores one copy of the modes array per
change. Where the bodies' modes are not rows of one array, one compiled call per body does the
same work."""
from __future__ import annotations

from typing import Callable

import numpy as np

from cpva_mbs.mechanics import TreeSystem

__all__ = ["EventStepper"]


class EventStepper:
    """The start-of-step work of a tree's event bodies (:class:`~cpva_mbs.mechanics.EventBody`):
    their kernel at the step's start state (``aux``), the rollers' next modes, and the velocity
    projection that zeroes the slip of a roller that starts to roll (a tangential impulse on
    the pendulum's own coordinates; the carrier, ~1e6 times the rollers' spin inertia, is
    held). Keeps the modes' history for the stored run; ``forget`` drops the right-hand
    side's memo of its last call when a mode or a rate changes.

    The bodies' weight (their parameters' gravity, :func:`cpva_mbs.contact.roller_events.with_gravity`)
    acts at the carrier's absolute angle here as in the right-hand side. The tree's force
    kernels that act on an event body's coordinates (found once, from the indices each kernel
    returns at the initial state) are evaluated here too, at every step's start and on the
    stored samples, so that the modes and the recovered contact forces see the same external
    forces as the equations of motion.

    Each step is one compiled call for all bodies
    (:func:`cpva_mbs.contact.roller_events.step_all_bodies`) when the bodies' ``modes`` and
    ``aux`` are consecutive rows of one array each (as
    :class:`~cpva_mbs.run.exudyn.reduced.CompiledAccelerations` binds them; ``all_bodies``),
    else one :func:`~cpva_mbs.contact.roller_events.step_modes` call per body: the same
    modes, rates and ``aux``."""

    def __init__(self, tree: TreeSystem, step: float, forget: Callable[[], None]):
        from cpva_mbs.contact import roller_events as ev
        from cpva_mbs.run.exudyn.reduced import event_kernels

        self.ev = ev
        self.step_modes, self.sample_signals = event_kernels()
        self.bodies = bodies = tree.event_bodies
        self.step = step
        carrier = np.zeros(tree.size)
        for i, c in bodies[0].carrier:
            carrier[i] += c
        self.carrier = carrier
        self.coords = [np.array(b.coordinates, np.int64) for b in bodies]
        self.work = tuple(np.empty(5) for _ in range(4)) + (np.empty(2, np.int64),)
        self.kernels = _kernels_on(tree, {i for b in bodies for i in b.coordinates})
        self.no_forces = np.zeros(5)
        self.size = tree.size
        self.history: list = []  # (t, modes of every body: bodies x 2 int64 array) in force from t on
        self.forget = forget  # the right-hand side's memo of its last call, dropped on a change
        # every body at once: one compiled call per step on 2-D arrays packed here
        n = len(bodies)
        self.modes, self.aux = _shared_rows([b.modes for b in bodies]), _shared_rows([b.aux for b in bodies])
        self.all_bodies = self.modes is not None and self.aux is not None
        if self.all_bodies:
            width = max(len(b.parameters) for b in bodies)
            self.params = np.zeros((n, width))
            for k, b in enumerate(bodies):
                self.params[k, :len(b.parameters)] = b.parameters
            self.coords_2d = np.array([b.coordinates for b in bodies], np.int64).reshape(n, 5)
            self.kinds = np.array([b.kind for b in bodies], np.int64)
            self.flags = np.zeros(n, np.int64)
            self.q_ext = np.zeros((n, 5))
            self.work_2d = tuple(np.empty((n, 5)) for _ in range(4)) + (np.empty((n, 2), np.int64),)
            self.step_all = _step_all_kernel()
            # the arguments before and after ``q_ext``, bound once
            self.head = (self.carrier, self.coords_2d, self.params, self.kinds, float(step), self.modes, self.aux)
            self.tail = self.work_2d + (self.flags,)
        # The terms at a step's start are those the right-hand side's end-of-step evaluation
        # left in ``aux`` (the same floats: same state, modes and external forces), when no
        # force kernel or damping acts on the bodies' coordinates; a solver loop that made that
        # evaluation sets ``aux_fresh`` before each step.
        damped = any(tree.links[i].damping != 0.0 for b in bodies for i in b.coordinates)
        self.reuse_terms = self.all_bodies and not self.kernels and not damped
        self.aux_fresh = False
        self.stored: tuple | None = None  # (t, signals) stored by the solver loop: :meth:`keep_signals`

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> dict | None:
        """``{coordinate: new rate}`` for the coordinates whose rates change now, or None
        (``q``, ``v``, ``a``: the tree's coordinates, rates and accelerations, float arrays)."""
        if not self.all_bodies:
            return self._call_per_body(t, q, v, a)
        q_ext = self.q_ext
        if self.kernels:
            q_ext[:] = self._forces(t, q, v)[self.coords_2d]
        fresh, self.aux_fresh = self.aux_fresh and self.reuse_terms, False
        flags = self.step_all(q, v, a, *self.head, q_ext, *self.tail, fresh)
        if not flags:
            if not self.history:
                self.history.append((float(t), self.modes.copy()))
            return None
        self.forget()
        changes = None
        if flags & 3:  # the projected rates
            changes = {}
            rates = self.work_2d[1]
            for k in np.flatnonzero(self.flags & 3).tolist():
                for i, value in zip(self.coords[k].tolist(), rates[k].tolist()):
                    changes[i] = value
        if flags & 4 or not self.history:
            self.history.append((float(t), self.modes.copy()))
        return changes

    def _call_per_body(self, t: float, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> dict | None:
        """:meth:`__call__` by one compiled :func:`~cpva_mbs.contact.roller_events.step_modes`
        call per body (bodies whose modes are not rows of one array)."""
        changes = None
        changed = not self.history
        external = self._forces(t, q, v) if self.kernels else None
        for body, idx in zip(self.bodies, self.coords):
            p = body.parameters
            q_ext = self.no_forces if external is None else np.ascontiguousarray(external[idx])
            flags = self.step_modes(q, v, a, self.carrier, idx, p, body.kind, self.step, body.modes, body.aux,
                                    *self.work, q_ext)
            if flags:
                self.forget()
            changed = changed or flags & 4
            if flags & 3:  # the projected rates
                changes = changes or {}
                for i, value in zip(idx.tolist(), self.work[1].tolist()):
                    changes[i] = value
        if changed:
            self.history.append((float(t), np.array([body.modes for body in self.bodies], np.int64)))
        return changes

    def modes_at(self, times: np.ndarray) -> np.ndarray:
        """Modes (samples x bodies x 2) in force at ``times`` (s)."""
        starts = np.array([h[0] for h in self.history]) if self.history else np.zeros(1)
        table = (np.array([h[1] for h in self.history], np.int64) if self.history
                 else np.array([[b.initial_modes for b in self.bodies]], np.int64))
        index = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(starts) - 1)
        return table[index]

    def diagnostics(self, t, q, q_t, q_tt) -> dict:
        """Per roller of every event body, on the stored samples (``t``, s; ``q``, ``q_t``,
        ``q_tt``: the tree's coordinates and their rates, samples x coordinates):
        ``{"<body>.<A|B>.<signal>": array}`` with the signals penetration (m),
        penetration_rate (m/s), normal_force (N), slip_velocity (m/s), tangential_force (N),
        friction_use (-), cap_penetration (m), cap_penetration_rate (m/s), cap_force (N),
        contact_state (0 rolling, 1 sliding, 2 apart, 3 on the end cap) and mode (0 rolling, +-1
        sliding with the slip's sign, 2 lifted)."""
        modes = self.modes_at(t)
        stored = self._stored_for(t)
        # the first sample's terms were those of the modes before the first step's decision:
        # evaluated afresh with the modes in force there, as every sample without stored signals
        fresh = slice(None) if stored is None else slice(0, 1)
        q, q_t, q_tt, t_fresh = q[fresh], q_t[fresh], q_tt[fresh], t[fresh]
        theta = np.ascontiguousarray(q @ self.carrier, float)
        w = np.ascontiguousarray(q_t @ self.carrier, float)
        w_t = np.ascontiguousarray(q_tt @ self.carrier, float)
        external = self._sample_forces(t_fresh, q, q_t)
        out = {}
        for k, body in enumerate(self.bodies):
            idx = list(body.coordinates)
            values = np.empty((len(t), 2, 8)) if stored is None else stored[:, k]
            p = body.parameters
            self.sample_signals(np.ascontiguousarray(q[:, idx]), np.ascontiguousarray(q_t[:, idx]), theta, w, w_t,
                                np.ascontiguousarray(modes[fresh, k]), np.ascontiguousarray(external[:, idx]), p,
                                body.kind, values[fresh])
            for j, tag in enumerate("AB"):
                name = f"{body.name}.{tag}"
                pen, rate, fn, slip, ft, cap, fc, cap_rate = (values[:, j, c] for c in range(8))
                mode_j = modes[:, k, j]
                state = np.where(cap > 0.0, 3.0, np.where((pen <= 0.0) | (mode_j == self.ev.LIFTED), 2.0,
                                                           np.where(mode_j == self.ev.ROLLING, 0.0, 1.0)))
                mu_s = p[self.ev.P_MUS]
                with np.errstate(divide="ignore", invalid="ignore"):
                    use = np.where(fn > 0.0, np.abs(ft) / (mu_s * np.maximum(fn, 1e-300)), np.inf)
                out.update({f"{name}.penetration": pen, f"{name}.penetration_rate": rate, f"{name}.normal_force": fn,
                            f"{name}.slip_velocity": slip, f"{name}.tangential_force": ft,
                            f"{name}.friction_use": use, f"{name}.cap_penetration": cap,
                            f"{name}.cap_penetration_rate": cap_rate, f"{name}.cap_force": fc,
                            f"{name}.contact_state": state, f"{name}.mode": mode_j.astype(float)})
        return out

    def signal_store(self, stored: int) -> tuple | None:
        """For a solver loop that stores the pendula's signals as it goes, from the terms its
        end-of-step evaluations leave (:attr:`reuse_terms`; else None): ``(store, out)``, the
        compiled :func:`~cpva_mbs.contact.roller_events.store_signals` and room for ``stored``
        samples; the loop calls ``store(self.aux, self.modes, self.carrier, a, out[k])`` at
        sample ``k`` and hands ``out`` back by :meth:`keep_signals`."""
        if not self.reuse_terms:
            return None
        from cpva_mbs.run.exudyn.reduced import store_signals_kernel

        return store_signals_kernel(), np.empty((stored, len(self.bodies), 2, 8))

    def keep_signals(self, t: np.ndarray, signals: np.ndarray) -> None:
        """The signals a solver loop stored at its samples ``t`` (s), which :meth:`diagnostics`
        then reads instead of evaluating them again."""
        self.stored = (t, signals)

    def _stored_for(self, t: np.ndarray) -> np.ndarray | None:
        """The stored signals of the samples ``t`` (a leading part of the stored ones), or None."""
        stored = self.stored
        if stored is None or len(stored[0]) < len(t) or not np.array_equal(stored[0][:len(t)], t):
            return None
        return stored[1][:len(t)]

    def _forces(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The generalised forces (N, N m) of the kernels on the event coordinates at one state
        (plain-Python backend, the right-hand side's)."""
        from cpva_mbs.core.xmath import PYMATH

        out = np.zeros(self.size)
        ql, vl = q.tolist(), v.tolist()
        for kernel in self.kernels:
            for index, value in kernel(PYMATH, t, ql, vl):
                out[index] += value
        return out

    def _sample_forces(self, t, q, q_t) -> np.ndarray:
        """The same on the stored samples (samples x coordinates; NumPy backend on columns)."""
        out = np.zeros((len(t), self.size))
        if not self.kernels:
            return out
        from cpva_mbs.core.xmath import NUMPY

        cols, cols_t = [q[:, i] for i in range(q.shape[1])], [q_t[:, i] for i in range(q_t.shape[1])]
        with np.errstate(all="ignore"):
            for kernel in self.kernels:
                for index, value in kernel(NUMPY, t, cols, cols_t):
                    out[:, index] += np.broadcast_to(np.asarray(value, float), (len(t),))
        return out


_STEP_ALL: list = []


def _step_all_kernel():
    """:func:`cpva_mbs.contact.roller_events.step_all_bodies` compiled by Numba once per process
    (cached on disk beside its module)."""
    if not _STEP_ALL:
        from cpva_mbs.contact.roller_events import step_all_bodies
        from cpva_mbs.run.exudyn.reduced import _njit

        _STEP_ALL.append(_njit(step_all_bodies))
    return _STEP_ALL[0]


def _shared_rows(rows: list) -> np.ndarray | None:
    """The 2-D array whose consecutive rows ``rows`` (1-D arrays) are, or None when they are not
    (the bodies' ``modes`` and ``aux``: the right-hand side's arrays,
    :class:`~cpva_mbs.run.exudyn.reduced.CompiledAccelerations`)."""
    base = rows[0].base if isinstance(rows[0], np.ndarray) else None
    if not isinstance(base, np.ndarray) or base.ndim != 2 or base.shape[0] != len(rows) or not base.flags.c_contiguous:
        return None
    for k, row in enumerate(rows):
        if (not isinstance(row, np.ndarray) or row.shape != base.shape[1:] or row.dtype != base.dtype
                or row.ctypes.data != base[k].ctypes.data):
            return None
    return base


def _kernels_on(tree: TreeSystem, coordinates: set) -> list:
    """The tree's force kernels that return a generalised force on one of ``coordinates``
    (probed once at the initial state with the plain-Python backend)."""
    from cpva_mbs.core.xmath import PYMATH

    q0 = [float(link.q0) for link in tree.links]
    v0 = [float(link.v0) for link in tree.links]
    found = []
    for kernel in tree.forces:
        if any(index in coordinates for index, _ in kernel(PYMATH, 0.0, q0, v0)):
            found.append(kernel)
    return found
