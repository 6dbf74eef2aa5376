"""Idle-speed governor: PI control of the fuel command with anti-windup.

The engine's fuel command u in [0, 1] scales the heat released per cycle (u = 1: the full
start quantity). The governor holds the idle speed omega_i:

    u = clamp(u_ff + k_p e / omega_i + k_i I / omega_i, 0, 1),   e = omega_i - omega,
    dI/dt = e, except while u is saturated and e would drive it further (anti-windup).

``u_ff`` is a model-based feed-forward (the command whose mean indicated torque balances the
driveline's drag at idle, computed by the driveline from its own engine and dampers), so the
integrator only trims the residual. The integrator state I (rad) is a continuous state: the
driveline carries it as the rate of a virtual, uncoupled coordinate of unit inertia whose
generalised force is dI/dt (no physical body; it keeps the controller time-continuous,
exactly integrated by the same Runge-Kutta steps).

Defaults: k_p = 2 (2 % fuel per 1 % speed error), k_i = 5 1/s -- a loop settling within about
a second on a 0.3 kg m^2 driveline, like an ECU idle controller (which acts on the cycle's
torque request).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cpva_mbs.design.tuning import rpm_to_rad_s


@dataclass(frozen=True)
class IdleGovernor:
    """PI idle governor (SI inside).

    Parameters
    ----------
    idle_speed_rpm : float
        Target idle speed, rpm.
    proportional_gain : float
        k_p, fuel command per relative speed error (dimensionless).
    integral_gain : float
        k_i, 1/s.
    feedforward : float or None
        u_ff in [0, 1]; None: computed by the driveline from the idle load.
    """

    idle_speed_rpm: float = 850.0
    proportional_gain: float = 2.0
    integral_gain: float = 5.0
    feedforward: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.idle_speed_rpm) and self.idle_speed_rpm > 0):
            raise ValueError(f"governor.idle_speed_rpm: expected a number > 0 rpm, got {self.idle_speed_rpm!r}")
        for name in ("proportional_gain", "integral_gain"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"governor.{name}: expected a number >= 0, got {value!r}")
        if self.feedforward is not None and not 0.0 <= self.feedforward <= 1.0:
            raise ValueError(f"governor.feedforward: expected a number in [0, 1], got {self.feedforward!r}")

    @property
    def idle_speed(self) -> float:
        """rad/s."""
        return rpm_to_rad_s(self.idle_speed_rpm)

    def unclamped(self, xm, speed, integral, feedforward: float):
        """u before saturation, from the speed (rad/s) and the integrator state (rad)."""
        inv = 1.0 / self.idle_speed
        return feedforward + self.proportional_gain * (self.idle_speed - speed) * inv + self.integral_gain * integral * inv

    def command(self, xm, speed, integral, feedforward: float):
        """Fuel command u in [0, 1]."""
        raw = self.unclamped(xm, speed, integral, feedforward)
        return xm.minimum(xm.maximum(raw, xm.real(0.0)), xm.real(1.0))

    def integrator_rate(self, xm, speed, integral, feedforward: float):
        """dI/dt (rad/s): the speed error, held at 0 while u is saturated and the error
        pushes it further into saturation."""
        error = self.idle_speed - speed
        raw = self.unclamped(xm, speed, integral, feedforward)
        high = xm.where(raw > 1.0, xm.where(error > 0.0, 0.0, 1.0), 1.0)
        low = xm.where(raw < 0.0, xm.where(error < 0.0, 0.0, 1.0), 1.0)
        return error * high * low
