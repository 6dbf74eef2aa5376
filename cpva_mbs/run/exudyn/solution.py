"""What a run produced: the sensors' samples of every tree coordinate (:class:`RawSolution`),
cut where the state stops being valid (non-finite, or a body outside its coordinate's range),
and the discrete states' history at the sample times."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["RawSolution", "cut_at_limits", "cut_non_finite", "read_samples", "state_history"]


@dataclass
class RawSolution:
    """What the solver produced: samples of all tree coordinates.

    ``ok`` is False when the solver stopped early or the state became non-finite; then the
    arrays hold the samples up to the last finite one and ``message`` says what happened.
    """

    time: np.ndarray
    q: np.ndarray
    q_t: np.ndarray
    q_tt: np.ndarray
    ok: bool
    message: str
    wall_time: float
    info: dict = field(default_factory=dict)
    states: dict = field(default_factory=dict)
    """History of each discrete state at the sample times (value in force at that time)."""
    diagnostics: dict = field(default_factory=dict)
    """Diagnostic signals at the sample times (see ``TreeSystem.diagnostics``)."""


def read_samples(mbs, handles: dict, size: int) -> tuple:
    """``(t, q, q_t, q_tt)`` stored by the sensors of :func:`~cpva_mbs.run.exudyn.assembly.build_system`
    (s; samples x ``size`` original coordinates, in their units and rates), up to the
    shortest sensor's length."""
    stored = [[np.asarray(mbs.GetSensorStoredData(s)) for s in node_sensors] for node_sensors in handles["sensors"]]
    length = min(len(d) for node_data in stored for d in node_data)
    if not length:
        empty = np.zeros((0, size))
        return np.zeros(0), empty, empty, empty
    stored = [[d[:length].reshape(length, -1) for d in node_data] for node_data in stored]
    t = stored[0][0][:, 0]
    if len(stored) == 1:
        q, q_t, q_tt = (d[:, 1:] for d in stored[0])
    else:
        q, q_t, q_tt = _original_columns(stored, handles["layout"])
    return t, q, q_t, q_tt


def _original_columns(stored: list, layout: list) -> tuple:
    """The original coordinates, rates and accelerations (samples x coordinates) from the
    split trees' sensor data ``stored[node][kind]`` (column 0 the time);
    ``layout[i] = (node, local index)``."""
    return tuple(np.column_stack([stored[p][k][:, 1 + j] for p, j in layout]) for k in range(3))


def cut_non_finite(samples: tuple) -> tuple[tuple, float | None]:
    """``samples`` ``(t, q, q_t, q_tt)`` up to the first one with a non-finite entry, and its
    time (s; ``None``: all finite)."""
    t, q, q_t, q_tt = samples
    finite = np.isfinite(q).all(axis=1) & np.isfinite(q_t).all(axis=1) & np.isfinite(q_tt).all(axis=1)
    if finite.all():
        return samples, None
    first_bad = int(np.argmin(finite))
    return (t[:first_bad], q[:first_bad], q_t[:first_bad], q_tt[:first_bad]), t[first_bad]


def cut_at_limits(bodies, samples: tuple, violation: dict) -> tuple[tuple, str | None]:
    """``samples`` ``(t, q, q_t, q_tt)`` up to the first one where a body's coordinate leaves
    its valid range (``body.limits``), and the message (``None``: every body stayed inside).
    A body with a ``limit_violation`` (leaving the range breaks its model's assumption) fills
    ``violation`` with it and the time; without one ``violation`` is emptied."""
    message = None
    for body in bodies:
        t, q = samples[0], samples[1]
        index, (lo, hi), name = body.coordinate, body.limits, body.name
        outside = np.flatnonzero((q[:, index] < lo) | (q[:, index] > hi)) if len(t) else []
        if not len(outside):
            continue
        cut = int(outside[0])
        message = (
            f"{name} left the valid range of its coordinate [{lo:.4g}, {hi:.4g}] at t = {t[cut]:.6g} s "
            f"(value {q[cut, index]:.4g})"
        )
        violation.clear()
        if body.limit_violation is not None:
            violation.update(body.limit_violation, time=float(t[cut]))
            message = body.limit_violation["message"].format(time=t[cut], value=q[cut, index])
            violation["message"] = message
        samples = tuple(x[:cut] for x in samples)
    return samples, message


def state_history(states, history: list, t: np.ndarray) -> dict:
    """Each discrete state's value in force at the sample times ``t`` (s), from ``history``
    (``(time, [values])`` rows, each in force from its time on; none: the initial values)."""
    if not states or not len(t):
        return {}
    times = np.array([h[0] for h in history]) if history else np.zeros(1)
    table = np.array([h[1] for h in history]) if history else np.array([[s.initial for s in states]])
    index = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
    return {s.name: table[index, k] for k, s in enumerate(states)}
