"""A run-up: the rotor's mean speed driven through a range by a dynamometer-like coupling
(rigid and DMF rotors) or by the driveline's own engine and governor.

The reference speed is ``Omega_ref(t)``: ``start_rpm`` for ``hold`` s, then linear to
``end_rpm`` over ``duration`` s, then ``end_rpm``. A PD coupling on the excited body,
``T_c = k (theta_ref(t) - theta) + c (Omega_ref(t) - theta')`` with ``theta_ref`` the exact
integral of ``Omega_ref``, makes the mean speed follow it (docs/theory.md §5). The gains come
from the rotor's total inertia J (absorbers locked): natural frequency
``w_c = 0.1 n_min Omega_start`` (a tenth of the lowest excitation frequency at the start
speed) and damping ratio 1, ``k = J w_c^2``, ``c = 2 J w_c``. Far below the engine orders the
coupling holds the mean speed (and the ramp's inertia torque J Omega_ref') without cancelling
the torsional response at the orders: its impedance there is |k - J w^2 + i c w| / (J w^2)
~ 2 w_c / w <= 0.2 of the inertia's, mostly in quadrature, and it falls as the speed rises.

A ``driveline`` rotor has its own excitation, the engine: no coupling is added. Its idle
governor's set-point follows ``Omega_ref`` and a feed-forward supplies the fuel of the mean
torque the reference needs (drag and the ramp's inertia torque), so the gas torque, and with
it the firing orders, grows with the load as on a test bed; the run starts with the engine
already firing at ``start_rpm`` (:meth:`cpva_mbs.components.rotors.driveline.DrivelineRotor.build`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from cpva_mbs.model import checks
from cpva_mbs.core.options import ROTOR_CLASSES
from cpva_mbs.core.units import rpm_to_rad_s

COUPLING_FREQUENCY_RATIO = 0.1
"""Coupling natural frequency / lowest excitation frequency at the start speed."""
COUPLING_DAMPING_RATIO = 1.0
"""Damping ratio of the coupling on the rotor's total inertia (critically damped: no overshoot)."""


@dataclass(frozen=True)
class RunUp:
    """``[run_up]``: the mean speed driven from ``start_rpm`` to ``end_rpm``.

    Parameters
    ----------
    start_rpm : float
        Reference speed during the hold and at the start of the ramp, rpm (> 0; equal to the
        rotor's initial speed: ``speed_rpm``, a driveline's ``initial_speed_rpm``).
    end_rpm : float
        Reference speed at the end of the ramp and after it, rpm (> 0; below ``start_rpm``:
        a run-down; equal: a constant speed held by the coupling).
    duration : float
        Ramp time, s (> 0).
    hold : float
        Time at ``start_rpm`` before the ramp, s (>= 0; lets the excitation ramp and the
        start transient settle).
    """

    start_rpm: float
    end_rpm: float
    duration: float
    hold: float = 0.0

    def __post_init__(self) -> None:
        checks.assign(self, "start_rpm", checks.number(self.start_rpm, "start_rpm", positive=True, unit="rpm"))
        checks.assign(self, "end_rpm", checks.number(self.end_rpm, "end_rpm", positive=True, unit="rpm"))
        checks.assign(self, "duration", checks.number(self.duration, "duration", positive=True, unit="s"))
        checks.assign(self, "hold", checks.number(self.hold, "hold", nonnegative=True, unit="s"))

    @property
    def end_time(self) -> float:
        """End of the ramp, s (``hold + duration``): the default simulated time."""
        return self.hold + self.duration

    def _rates(self) -> tuple[float, float, float]:
        w0, w1 = rpm_to_rad_s(self.start_rpm), rpm_to_rad_s(self.end_rpm)
        return w0, w1, (w1 - w0) / self.duration

    def speed(self, xm, t):
        """Reference speed Omega_ref(t), rad/s (``xm``: the math kernel, :mod:`cpva_mbs.core.xmath`)."""
        w0, _, a = self._rates()
        tc = xm.minimum(xm.maximum(t - self.hold, xm.real(0.0)), xm.real(self.duration))
        return w0 + a * tc

    @property
    def ramp_rate(self) -> float:
        """d Omega_ref / dt on the ramp, rad/s^2 (negative for a run-down)."""
        return self._rates()[2]

    def acceleration(self, xm, t):
        """d Omega_ref / dt at ``t``, rad/s^2: :attr:`ramp_rate` on the ramp, 0 before and
        after it."""
        on = xm.where(t > self.hold, xm.where(t < self.end_time, 1.0, 0.0), 0.0)
        return self.ramp_rate * on

    def filtered_speed(self, xm, t, time_constant: float):
        """Omega_ref(t) through a first-order low-pass of ``time_constant`` (s) that starts
        settled on ``start_rpm`` (closed form), rad/s: what a speed measured through the same
        filter reads when it follows the reference exactly (a ramp's ``a t`` becomes
        ``a (t - tau (1 - exp(-t / tau)))``, which lags it by ``a tau``)."""
        w0, _, a = self._rates()
        tau = float(time_constant)
        if tau <= 0:
            return self.speed(xm, t)

        def ramp(s):  # the low-passed unit ramp max(s, 0)
            r = xm.maximum(s, xm.real(0.0))
            return r - tau * (1.0 - xm.exp(-r * (1.0 / tau)))

        return w0 + a * (ramp(t - self.hold) - ramp(t - self.end_time))

    def angle(self, xm, t):
        """Reference angle theta_ref(t) = integral of Omega_ref from 0, rad (closed form)."""
        w0, w1, a = self._rates()
        s = xm.maximum(t - self.hold, xm.real(0.0))
        tc = xm.minimum(s, xm.real(self.duration))
        return w0 * t + 0.5 * a * tc * tc + (w1 - w0) * (s - tc)

    def gains(self, inertia: float, lowest_order: float) -> tuple[float, float]:
        """Coupling stiffness k (N m/rad) and damping c (N m s/rad) for a rotor of total
        ``inertia`` (kg m^2) excited at ``lowest_order`` and above (module docstring)."""
        wc = COUPLING_FREQUENCY_RATIO * lowest_order * rpm_to_rad_s(self.start_rpm)
        return inertia * wc * wc, 2.0 * COUPLING_DAMPING_RATIO * inertia * wc

    def coupling_torque(self, xm, t, theta, rate, k: float, c: float):
        """T_c = k (theta_ref - theta) + c (Omega_ref - theta'), N m."""
        return k * (self.angle(xm, t) - theta) + c * (self.speed(xm, t) - rate)

    def to_dict(self) -> dict[str, Any]:
        """The ``[run_up]`` table."""
        return {"start_rpm": self.start_rpm, "end_rpm": self.end_rpm, "duration": self.duration, "hold": self.hold}


def run_up_problem(run_up: RunUp, rotor: Any, reference: str, orders: tuple[float, ...],
                   end_time: float, carried_inertia: float = 0.0) -> tuple[str, str] | None:
    """(field, message) of the first relation a run-up model breaks, or None.

    Only a rotor type that declares ``takes_run_up`` takes one. A rotor with its own engine
    (``own_engine``: a driveline) brings its own excitation: it needs no excitation orders (an
    extra ``[excitation]`` on it must be angle-referenced). The rotor then checks its own
    relations (``rotor.run_up_problem``: the start speed its initial speed; a driveline's
    engine and governor present, firing at the start speed, fuel enough for the range, with
    ``carried_inertia``, kg m^2, the absorbers' locked inertia, adding to the ramp's inertia
    torque)."""
    if not rotor.takes_run_up:
        types = " or ".join(repr(name) for name, cls in ROTOR_CLASSES.items() if cls.takes_run_up)
        return ("run_up", f"a run-up drives a {types} rotor, not a {rotor.type!r} one")
    own_engine = rotor.own_engine
    if reference != "angle" and (orders or not own_engine):
        return ("excitation.reference", 'a run-up needs the engine orders in the rotor angle: set '
                                        '[excitation] reference = "angle" (a time-referenced torque keeps '
                                        'its frequency while the speed changes)')
    if not orders and not own_engine:
        return ("excitation.orders", "a run-up needs at least one excitation order (they set the coupling's gains)")
    found = rotor.run_up_problem(run_up, carried_inertia)
    if found is not None:
        return found
    if end_time < run_up.end_time * (1.0 - 1e-12):
        return ("simulation.end_time", f"expected at least run_up.hold + run_up.duration = {run_up.end_time:g} s "
                                       f"(or leave it out), got {end_time:g}")
    return None
