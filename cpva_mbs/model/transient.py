"""A transient torque on the excited body: ``[excitation.transient]`` (a tip-in, a torque step,
a torque reversal).

``T_tr(t)`` is the piecewise-linear interpolation of the points ``(times[k], torques[k])``,
held at the first torque before the first time and at the last torque after the last time
(:func:`numpy.interp`). It acts on the excited body (the rigid rotor, a DMF's primary), the
body the engine orders act on, and adds to them; unlike the orders and ``[drive]`` it is not
scaled by the excitation's ramp nor by its ``load``: the times and torques are what acts.

The simulation needs it as a kernel of the :mod:`cpva_mbs.core.xmath` namespace (symbolic Exudyn
expressions included), so it is written as a sum of clamped ramps built from
``minimum``/``maximum`` alone::

    T_tr(t) = T_0 + sum_k s_k clip(t - t_k, 0, t_k+1 - t_k),   s_k = (T_k+1 - T_k) / (t_k+1 - t_k)

A step is a short ramp (two times close together): a fixed-step integrator sees a torque that
is linear within every step when the times are whole multiples of the step.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from cpva_mbs.core.errors import ModelError
from cpva_mbs.model import checks

@dataclass(frozen=True)
class TransientTorque:
    """``[excitation.transient]``: a piecewise-linear torque T_tr(t) on the excited body, N m.

    Parameters
    ----------
    times : tuple of float
        Breakpoints, s: strictly increasing, >= 0, at least one.
    torques : tuple of float
        Torque at each breakpoint, N m (any sign), one per time. Before the first time the
        torque is ``torques[0]``, after the last ``torques[-1]``.
    """

    times: tuple[float, ...]
    torques: tuple[float, ...]

    def __post_init__(self) -> None:
        times = checks.numbers(self.times, "times", nonnegative=True, unit="s")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ModelError(f"expected strictly increasing times (s), got {list(times)}", field="times")
        checks.assign(self, "times", times)
        checks.assign(self, "torques", checks.numbers(self.torques, "torques", length=len(times), unit="N m"))

    @property
    def end_time(self) -> float:
        """The last breakpoint, s: the torque is constant from there on."""
        return self.times[-1]

    TIME_STEPS_PER_SEGMENT = 4
    """Fixed steps a simulation's default step puts into the shortest segment between two
    ``times`` (:meth:`max_step`), so that a step or a short pulse is resolved."""

    def max_step(self) -> float | None:
        """Largest default step (s) that resolves the torque's shortest segment with
        :attr:`TIME_STEPS_PER_SEGMENT` steps (None for a single point: a constant torque)."""
        if len(self.times) < 2:
            return None
        return min(b - a for a, b in zip(self.times, self.times[1:])) / self.TIME_STEPS_PER_SEGMENT

    def torque(self, xm, t):
        """T_tr at time ``t`` (s; a number, an array or an ``xm`` expression), N m: the sum of
        clamped ramps of the module docstring, :func:`numpy.interp` of (times, torques)."""
        times, torques = self.times, self.torques
        total = xm.real(torques[0])
        for k in range(len(times) - 1):
            rise = torques[k + 1] - torques[k]
            if rise == 0.0:  # a flat segment adds nothing: keep the expression short
                continue
            span = times[k + 1] - times[k]
            clipped = xm.minimum(xm.maximum(t - times[k], xm.real(0.0)), xm.real(span))
            total = total + (rise / span) * clipped
        return total

    def to_dict(self) -> dict[str, Any]:
        """The ``[excitation.transient]`` table."""
        return {"times": list(self.times), "torques": list(self.torques)}


def transient_problem(transient: TransientTorque | None, rotor: Any) -> tuple[str, str] | None:
    """(field, message) when ``rotor`` cannot take the transient torque, or None: a rotor
    with its own engine (``Rotor.own_engine``: a driveline's starter, cylinders and governor)
    refuses it; every other rotor takes it on the body the engine orders act on."""
    if transient is None or not rotor.own_engine:
        return None
    return ("excitation.transient", f"a {rotor.type} rotor has its own engine ([rotor.engine], starter, governor): "
                                    "remove [excitation.transient]")
