"""Idle-speed governor: PI control of the fuel command with anti-windup.

The engine's fuel command u in [0, 1] scales the heat released per cycle (u = 1: the full
start quantity). The governor holds the idle speed omega_i:

    u = clamp(u_ff + k_p e / omega_i + k_i I / omega_i, 0, 1),   e = omega_t(t) - omega,
    dI/dt = e, except while u is saturated and e would drive it further (anti-windup).

The set-point omega_t is the ECU's after-start speed trajectory: from ``start_speed_rpm`` at
the first firing it moves linearly to idle omega_i over ``run_up_time`` (s), then stays there
(``run_up_time = 0``: idle from the first firing). Production ECUs shape the run-up this way
(an after-start flare target decaying to idle) instead of jumping to the idle target: the
engine flares above idle and settles over a couple of seconds.

``u_ff`` is a model-based feed-forward (the command whose mean indicated torque balances the
driveline's drag at idle, computed by the driveline from its own engine and dampers), so the
integrator only trims the residual. The integrator state I (rad) is a continuous state: the
driveline carries it as the rate of a virtual, uncoupled coordinate of unit inertia whose
generalised force is dI/dt (no physical body; it keeps the controller time-continuous,
exactly integrated by the same Runge-Kutta steps).

In a run-up (``[run_up]``, docs/theory.md §5) the set-point is the run-up's reference speed
instead (``target``), and the feed-forward is an expression of time: the command whose mean
gas torque supplies the drag at Omega_ref and the ramp's inertia torque J Omega_ref'
(:meth:`cpva_mbs.components.rotors.driveline.DrivelineRotor.run_up_fuel`). Without it a PI loop on a
plant with viscous drag C follows a ramp of rate a with the steady speed error C a / K_i
(K_i = k_i T_u / omega_i, T_u the engine's torque per unit fuel: 2.9 rpm at 25 rpm/s on the
start-up driveline, measured 2.885); with it the integrator only trims what the mean model
leaves out. The driveline then feeds the governor a low-passed speed (and the reference through
the same filter), so the fuel does not follow the firing ripple within the cycle
(:data:`cpva_mbs.components.rotors.driveline.RUN_UP_SPEED_FILTER_REVOLUTIONS`).

Defaults: k_p = 2 (2 % fuel per 1 % speed error), k_i = 5 1/s -- a loop settling within about
a second on a 0.3 kg m^2 driveline, like an ECU idle controller (which acts on the cycle's
torque request); after-start set-point 1100 rpm at the first firing (a warm petrol engine's
start flare, 1000-1300 rpm), falling linearly to idle over 2.5 s, so idle is reached about
2.9 s after the key (the start-up paper's phase C begins at about 3 s). The flare target
keeps the fuel at its limit until the run-up has crossed the DMF resonance (300-600 rpm):
a set-point rising slowly through the resonance instead locks the hardening DMF on its
resonant branch (end-stop hammering up to idle; measured, docs/dev/startup-calibration.md).
"""
from __future__ import annotations

from dataclasses import dataclass

from cpva_mbs.core.units import rpm_to_rad_s
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign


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
    run_up_time : float
        Duration of the set-point ramp from ``start_speed_rpm`` to idle after the first
        firing, s (0: no ramp).
    start_speed_rpm : float
        Set-point at the first firing, rpm.

    In a run-up the set-point is the run-up's reference and ``run_up_time`` and
    ``start_speed_rpm`` are not used (the engine runs from t = 0).
    """

    idle_speed_rpm: float = 850.0
    proportional_gain: float = 2.0
    integral_gain: float = 5.0
    feedforward: float | None = None
    run_up_time: float = 2.5
    start_speed_rpm: float = 1100.0

    def __post_init__(self) -> None:
        # the model file reader's checks and words (fields of the [rotor.governor] table; the
        # idle speed is the rotor's speed_rpm)
        for name, bounds in (
            ("idle_speed_rpm", {"positive": True, "unit": "rpm"}),
            ("proportional_gain", {"nonnegative": True}),
            ("integral_gain", {"nonnegative": True, "unit": "1/s"}),
        ):
            assign(self, name, checks.number(getattr(self, name), name, **bounds))
        assign(self, "feedforward", checks.optional_number(self.feedforward, "feedforward", minimum=0.0, maximum=1.0))
        assign(self, "run_up_time", checks.number(self.run_up_time, "run_up_time", nonnegative=True, unit="s"))
        assign(self, "start_speed_rpm", checks.number(self.start_speed_rpm, "start_speed_rpm", positive=True,
                                                      unit="rpm"))

    def to_dict(self) -> dict:
        """The ``[rotor.governor]`` table (without the idle speed: the rotor's ``speed_rpm``)."""
        out = {"proportional_gain": self.proportional_gain, "integral_gain": self.integral_gain,
               "feedforward": self.feedforward, "run_up_time": self.run_up_time,
               "start_speed_rpm": self.start_speed_rpm}
        return {k: v for k, v in out.items() if v is not None}

    @property
    def idle_speed(self) -> float:
        """rad/s."""
        return rpm_to_rad_s(self.idle_speed_rpm)

    def setpoint(self, xm, since_firing=None):
        """Speed set-point omega_t (rad/s) at ``since_firing`` s after the first firing
        (None: idle)."""
        if since_firing is None or self.run_up_time <= 0:
            return self.idle_speed
        start = rpm_to_rad_s(self.start_speed_rpm)
        remaining = xm.maximum(1.0 - since_firing * (1.0 / self.run_up_time), xm.real(0.0))
        return self.idle_speed - (self.idle_speed - start) * remaining

    def _error(self, xm, speed, since_firing, target):
        return (self.setpoint(xm, since_firing) if target is None else target) - speed

    def unclamped(self, xm, speed, integral, feedforward, since_firing=None, target=None):
        """u before saturation, from the speed (rad/s), the integrator state (rad) and the
        time since the first firing (s; None: set-point = idle); ``target`` (rad/s, a number
        or an ``xm`` expression such as a run-up's reference speed) replaces the set-point
        trajectory, and ``feedforward`` may be an expression too."""
        inv = 1.0 / self.idle_speed
        error = self._error(xm, speed, since_firing, target)
        return feedforward + self.proportional_gain * error * inv + self.integral_gain * integral * inv

    def command(self, xm, speed, integral, feedforward, since_firing=None, target=None):
        """Fuel command u in [0, 1]."""
        raw = self.unclamped(xm, speed, integral, feedforward, since_firing, target)
        return xm.minimum(xm.maximum(raw, xm.real(0.0)), xm.real(1.0))

    def integrator_rate(self, xm, speed, integral, feedforward, since_firing=None, target=None):
        """dI/dt (rad/s): the speed error, held at 0 while u is saturated and the error
        pushes it further into saturation."""
        error = self._error(xm, speed, since_firing, target)
        raw = self.unclamped(xm, speed, integral, feedforward, since_firing, target)
        high = xm.where(raw > 1.0, xm.where(error > 0.0, 0.0, 1.0), 1.0)
        low = xm.where(raw < 0.0, xm.where(error < 0.0, 0.0, 1.0), 1.0)
        return error * high * low
