"""The contact-event pendula's work at the start of every step: their rollers' next modes and
the rates after a roller starts to roll (:class:`EventStepper`), and their contact signals on
the stored samples."""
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
    side's memo of its last call when a mode or a rate changes."""

    def __init__(self, tree: TreeSystem, step: float, forget: Callable[[], None]):
        from cpva_mbs.contact import roller_events as ev
        from cpva_mbs.run.exudyn.reduced import event_kernels

        self.ev = ev
        self.step_modes, self.sample_signals = event_kernels()
        self.bodies = tree.event_bodies
        self.step = step
        carrier = np.zeros(tree.size)
        for i, c in self.bodies[0].carrier:
            carrier[i] += c
        self.carrier = carrier
        self.coords = [np.array(b.coordinates, np.int64) for b in self.bodies]
        self.work = tuple(np.empty(5) for _ in range(4)) + (np.empty(2, np.int64),)
        self.history: list = []  # (t, [modes of every body]) in force from t on
        self.forget = forget  # the right-hand side's memo of its last call, dropped on a change

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> dict | None:
        """``{coordinate: new rate}`` for the coordinates whose rates change now, or None
        (``q``, ``v``, ``a``: the tree's coordinates, rates and accelerations, float arrays)."""
        changes = None
        changed = not self.history
        for body, idx in zip(self.bodies, self.coords):
            p = body.parameters
            flags = self.step_modes(q, v, a, self.carrier, idx, p, body.kind, self.step, body.modes, body.aux,
                                    *self.work)
            if flags:
                self.forget()
            changed = changed or flags & 4
            if flags & 3:  # the projected rates
                changes = changes or {}
                for i, value in zip(idx.tolist(), self.work[1].tolist()):
                    changes[i] = value
        if changed:
            self.history.append((float(t), [tuple(int(m) for m in body.modes) for body in self.bodies]))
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
        friction_use (-), cap_penetration (m), cap_force (N), contact_state (0 rolling,
        1 sliding, 2 apart, 3 on the end cap) and mode (0 rolling, +-1 sliding with the slip's sign,
        2 lifted)."""
        modes = self.modes_at(t)
        w = q_t @ self.carrier
        w_t = q_tt @ self.carrier
        out = {}
        for k, body in enumerate(self.bodies):
            idx = list(body.coordinates)
            values = np.empty((len(t), 2, 7))
            p = body.parameters
            self.sample_signals(np.ascontiguousarray(q[:, idx]), np.ascontiguousarray(q_t[:, idx]),
                                np.ascontiguousarray(w, float), np.ascontiguousarray(w_t, float),
                                np.ascontiguousarray(modes[:, k]), p, body.kind, values)
            for j, tag in enumerate("AB"):
                name = f"{body.name}.{tag}"
                pen, rate, fn, slip, ft, cap, fc = (values[:, j, c] for c in range(7))
                mode_j = modes[:, k, j]
                state = np.where(cap > 0.0, 3.0, np.where((pen <= 0.0) | (mode_j == self.ev.LIFTED), 2.0,
                                                           np.where(mode_j == self.ev.ROLLING, 0.0, 1.0)))
                mu_s = p[self.ev.P_MUS]
                with np.errstate(divide="ignore", invalid="ignore"):
                    use = np.where(fn > 0.0, np.abs(ft) / (mu_s * np.maximum(fn, 1e-300)), np.inf)
                out.update({f"{name}.penetration": pen, f"{name}.penetration_rate": rate, f"{name}.normal_force": fn,
                            f"{name}.slip_velocity": slip, f"{name}.tangential_force": ft,
                            f"{name}.friction_use": use, f"{name}.cap_penetration": cap, f"{name}.cap_force": fc,
                            f"{name}.contact_state": state, f"{name}.mode": mode_j.astype(float)})
        return out
