"""Cylinder torques of a four-stroke engine: reciprocating inertia and gas pressure.

Conventions (angles in rad):

* crank angle theta of a cylinder's own crank throw, 0 at its top dead centre (TDC);
* the 720 deg cycle angle psi of a cylinder, 0 at its firing TDC, wrapped to (-2 pi, 2 pi]
  without any branch: ``psi = 2 atan2(sin(phi/2), cos(phi/2))`` with phi the crank angle
  since that cylinder's firing TDC. Intake stroke (-2 pi, -pi], compression (-pi, 0),
  expansion (0, pi), exhaust [pi, 2 pi].
* Slider-crank: crank radius r = stroke/2, rod ratio lambda = r/l, piston travel from TDC
  ``x = r (1 - cos theta) + l (1 - sqrt(1 - lambda^2 sin^2 theta))``.

Cylinder pressure (no measured trace is given by the start-up paper; a documented physical
model instead):

* gas exchange: intake pressure p_in during the intake stroke, exhaust pressure p_ex during
  the exhaust stroke; intake closes and exhaust opens at bottom dead centre;
* closed cycle: reversible polytropic compression and expansion of the trapped charge,
  ``p = p_in (V_bdc / V)^n``; with p_in = p_ex the motored (unfired) cylinder does zero net
  work per cycle (tests);
* combustion (once the engine fires): heat Q u released with a Wiebe function
  ``x_b = 1 - exp(-a z^(m+1))``, ``z = max(psi - psi_soc, 0) / delta``, added as the
  pressure rise it produces at the clearance volume and expanded polytropically:
  ``dp = x_b (n - 1) Q u / V_c (V_c / V)^n`` (superposition approximation of the single-zone
  solution ``p V^n = const + (n-1) int V^(n-1) dQ``, exact for heat released at TDC; it
  overestimates late heat by at most (V/V_c)^(n-1), about 13 % at 30 deg after TDC for
  compression ratio 10, which the calibration of Q absorbs).

Gas torque on the crank: ``T_g = (p - p_amb) A dx/dtheta`` (crankcase at ambient pressure).

Reciprocating inertia (piston, rings, pin, the rod's translating share, mass m): the kinetic
energy ``1/2 m x'(theta)^2 omega^2`` gives the velocity torque ``T_rm = -m x' x'' omega^2`` on
the crank (exact kinematics); its variable-inertia part ``m x'^2 theta''`` is represented by its
mean, which the crank inertias I3..I6 are taken to contain. Summed over the four cylinders of
a 4-cylinder engine at constant speed this is the start-up paper's eq. (4) up to O(lambda^4)
(:func:`reciprocating_torque_eq4`, tests).

Defaults: a 2.0 L petrol four-cylinder (bore 86 mm, stroke 86 mm, rod 143.5 mm, compression
ratio 10.5, 0.6 kg reciprocating mass per cylinder), firing order 1-3-4-2, polytropic
exponent 1.3, intake 0.6 bar (throttled idle), exhaust and crankcase at 1 bar; Wiebe a = 5, m = 2 over 50 deg from 5 deg before
TDC; fires once the crank has turned 1.25 revolutions (crank/cam synchronisation: the ECU
needs the reference gap of the crank wheel and a cam edge; with the default starter this puts
the first firing at about 0.41 s, the end of the start-up paper's phase A, 0-0.4 s) and its
speed exceeds 200 rpm; 1200 J of heat per cylinder and cycle at full
start fuel (about 28 mg of petrol, slightly rich for the 0.35 g of air a 0.5 L cylinder traps
at 0.6 bar: start enrichment). Intake pressures of 0.8 bar and more lock the run-up in the
DMF resonance (the secondary hammers the end stop; measured), 0.6 bar passes it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cpva_mbs.core.units import rpm_to_rad_s
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign

MIN_COMPRESSION_RATIO = 1.0001
"""Smallest compression ratio accepted (a ratio of 1 has no clearance volume to compress)."""
MIN_POLYTROPIC_EXPONENT = 1.0001
"""Smallest polytropic exponent accepted (n = 1 would make the pressure rise zero)."""
MAX_START_OF_COMBUSTION_DEG = 179.0
"""Largest |start of combustion| accepted, deg of cycle angle from firing TDC."""


@dataclass(frozen=True)
class CrankGeometry:
    """Slider-crank geometry of one cylinder (m).

    Parameters
    ----------
    bore, stroke, conrod_length : float
        m.
    compression_ratio : float
        (V_swept + V_clearance) / V_clearance, > 1.
    """

    bore: float = 0.086
    stroke: float = 0.086
    conrod_length: float = 0.1435
    compression_ratio: float = 10.5

    def __post_init__(self) -> None:
        # the model file reader's checks and words (fields of the [rotor.engine] table)
        for name in ("bore", "stroke", "conrod_length"):
            assign(self, name, checks.number(getattr(self, name), name, positive=True, unit="m"))
        assign(self, "compression_ratio", checks.number(self.compression_ratio, "compression_ratio",
                                                        minimum=MIN_COMPRESSION_RATIO))
        if not self.conrod_length > 0.5 * self.stroke:
            raise ModelError("engine.conrod_length: must exceed the crank radius (stroke / 2)")

    def to_dict(self) -> dict:
        """The geometry's fields of the ``[rotor.engine]`` table."""
        return {"bore": self.bore, "stroke": self.stroke, "conrod_length": self.conrod_length,
                "compression_ratio": self.compression_ratio}

    @property
    def crank_radius(self) -> float:
        """r, m."""
        return 0.5 * self.stroke

    @property
    def rod_ratio(self) -> float:
        """lambda = r / l."""
        return self.crank_radius / self.conrod_length

    @property
    def piston_area(self) -> float:
        """m^2."""
        return 0.25 * math.pi * self.bore**2

    @property
    def swept_volume(self) -> float:
        """Per cylinder, m^3."""
        return self.piston_area * self.stroke

    @property
    def clearance_volume(self) -> float:
        """m^3."""
        return self.swept_volume / (self.compression_ratio - 1.0)

    def piston_travel(self, xm, theta):
        """x(theta): distance of the piston from TDC, m."""
        r, lam = self.crank_radius, self.rod_ratio
        s = xm.sin(theta)
        return r * (1.0 - xm.cos(theta)) + (r / lam) * (1.0 - xm.sqrt(1.0 - lam * lam * s * s))

    def travel_derivatives(self, xm, theta):
        """(x', x''): dx/dtheta (m/rad) and d2x/dtheta2 (m/rad^2)."""
        r, lam = self.crank_radius, self.rod_ratio
        s, c = xm.sin(theta), xm.cos(theta)
        root = xm.sqrt(1.0 - lam * lam * s * s)
        d1 = r * (s + lam * s * c / root)
        d2 = r * (c + lam * ((c * c - s * s) / root + lam * lam * s * s * c * c / (root * root * root)))
        return d1, d2

    def volume(self, xm, theta):
        """Cylinder volume V(theta), m^3."""
        return self.clearance_volume + self.piston_area * self.piston_travel(xm, theta)


def cycle_angle(xm, phi):
    """The four-stroke cycle angle psi in (-2 pi, 2 pi] of a crank angle phi (rad) measured
    from the cylinder's firing TDC, without branches."""
    half = 0.5 * phi
    return 2.0 * xm.atan2(xm.sin(half), xm.cos(half))


def wiebe_fraction(xm, psi, start: float, duration: float, a: float, m: float):
    """Wiebe burned mass fraction at cycle angle psi (rad): 0 before ``start``,
    ``1 - exp(-a z^(m+1))`` with ``z = (psi - start) / duration`` after."""
    z = xm.maximum(psi - start, xm.real(0.0)) * (1.0 / duration)
    return 1.0 - xm.exp(-a * z ** (m + 1.0))


def reciprocating_torque_eq4(mass: float, crank_radius: float, rod_ratio: float, speed, t):
    """The start-up paper's eq. (4): total reciprocating torque of a 4-cylinder engine at
    constant crank speed ``speed`` (rad/s), N m:
    ``-4 m r^2 zeta^2 [sin(2 zeta t)/2 + sin(4 zeta t) (lambda/2)^2]`` (NumPy)."""
    angle = np.asarray(speed) * np.asarray(t)
    return -4.0 * mass * crank_radius**2 * np.asarray(speed) ** 2 * (
        0.5 * np.sin(2.0 * angle) + np.sin(4.0 * angle) * (0.5 * rod_ratio) ** 2
    )


@dataclass(frozen=True)
class Engine:
    """A four-stroke in-line engine's cylinder model (SI; field names say non-SI units).

    Parameters
    ----------
    geometry : CrankGeometry
    firing_order : tuple of int
        Cylinder numbers (1-based, cylinder k on the k-th crank) in firing order; cylinder j
        of the order fires 720/n deg after the one before. Default 1-3-4-2.
    reciprocating_mass : float
        Translating mass per cylinder, kg.
    intake_pressure, exhaust_pressure, ambient_pressure : float
        Pa (absolute).
    polytropic_exponent : float
        n of compression and expansion.
    heat_per_cycle : float
        Heat released per cylinder and cycle at full fuel command (u = 1), J.
    start_of_combustion_deg, combustion_duration_deg : float
        Wiebe start (cycle angle, negative = before TDC) and duration, deg.
    wiebe_a, wiebe_m : float
        Wiebe efficiency and shape parameters.
    firing_speed_rpm : float
        Crank speed (rpm) from which the engine fires (latched: it keeps firing).
    sync_revolutions : float
        Crank revolutions from the start before the first firing (the engine control's
        crank/cam synchronisation), revolutions.
    """

    geometry: CrankGeometry = field(default_factory=CrankGeometry)
    firing_order: tuple[int, ...] = (1, 3, 4, 2)
    reciprocating_mass: float = 0.6
    intake_pressure: float = 0.6e5
    exhaust_pressure: float = 1.0e5
    ambient_pressure: float = 1.0e5
    polytropic_exponent: float = 1.3
    heat_per_cycle: float = 1200.0
    start_of_combustion_deg: float = -5.0
    combustion_duration_deg: float = 50.0
    wiebe_a: float = 5.0
    wiebe_m: float = 2.0
    firing_speed_rpm: float = 200.0
    sync_revolutions: float = 1.25

    def __post_init__(self) -> None:
        # the model file reader's checks, in its order and words (fields of [rotor.engine])
        checks.instance(self.geometry, CrankGeometry, "geometry")
        order = self.firing_order
        if not (isinstance(order, (list, tuple)) and all(isinstance(c, int) and not isinstance(c, bool) for c in order)
                and sorted(order) == list(range(1, len(order) + 1))):
            shown = list(order) if isinstance(order, (list, tuple)) else order
            raise ModelError(f"expected each cylinder number 1..n exactly once, got {shown!r}", field="firing_order")
        assign(self, "firing_order", tuple(order))
        for name, bounds in (
            ("reciprocating_mass", {"nonnegative": True, "unit": "kg"}),
            ("intake_pressure", {"positive": True, "unit": "Pa"}),
            ("exhaust_pressure", {"positive": True, "unit": "Pa"}),
            ("ambient_pressure", {"positive": True, "unit": "Pa"}),
            ("polytropic_exponent", {"minimum": MIN_POLYTROPIC_EXPONENT}),
            ("heat_per_cycle", {"nonnegative": True, "unit": "J"}),
            ("start_of_combustion_deg", {"minimum": -MAX_START_OF_COMBUSTION_DEG,
                                         "maximum": MAX_START_OF_COMBUSTION_DEG, "unit": "deg"}),
            ("combustion_duration_deg", {"positive": True, "unit": "deg"}),
            ("wiebe_a", {"positive": True}),
            ("wiebe_m", {"nonnegative": True}),
            ("firing_speed_rpm", {"positive": True, "unit": "rpm"}),
            ("sync_revolutions", {"nonnegative": True, "unit": "revolutions"}),
        ):
            assign(self, name, checks.number(getattr(self, name), name, **bounds))

    def to_dict(self) -> dict:
        """The ``[rotor.engine]`` table (without ``cylinder_inertias``, a driveline field)."""
        return {**self.geometry.to_dict(), "firing_order": list(self.firing_order),
                **{name: getattr(self, name) for name in (
                    "reciprocating_mass", "intake_pressure", "exhaust_pressure", "ambient_pressure",
                    "polytropic_exponent", "heat_per_cycle", "start_of_combustion_deg", "combustion_duration_deg",
                    "wiebe_a", "wiebe_m", "firing_speed_rpm", "sync_revolutions")}}

    @property
    def cylinders(self) -> int:
        return len(self.firing_order)

    @property
    def firing_speed(self) -> float:
        """rad/s."""
        return rpm_to_rad_s(self.firing_speed_rpm)

    def firing_angles(self) -> tuple[float, ...]:
        """Crank angle of each cylinder's firing TDC (cylinder k at index k-1), rad."""
        interval = 4.0 * math.pi / self.cylinders
        angles = [0.0] * self.cylinders
        for position, cylinder in enumerate(self.firing_order):
            angles[cylinder - 1] = position * interval
        return tuple(angles)

    def _constants(self) -> tuple:
        """Plain-float constants of the kernels, computed once (the kernels run at every
        solver stage, where property look-ups would dominate)."""
        cached = self.__dict__.get("_cached")
        if cached is None:
            g = self.geometry
            r, lam = g.crank_radius, g.rod_ratio
            n, v_c = self.polytropic_exponent, g.clearance_volume
            v_bdc = v_c + g.swept_volume
            # (n-1) Q / V_c (V_c/V)^n = (n-1) Q / V_c (V_c/V_bdc)^n (V_bdc/V)^n
            rise = (n - 1.0) * self.heat_per_cycle / v_c * (v_c / v_bdc) ** n
            cached = (r, lam, lam * lam, r / lam, v_c, g.piston_area, v_bdc, n, rise,
                      math.radians(self.start_of_combustion_deg), math.radians(self.combustion_duration_deg))
            object.__setattr__(self, "_cached", cached)
        return cached

    def _kinematics(self, xm, phi):
        """(psi, V, x', x'') at crank angle phi since firing TDC (rad): one sin/cos pair of
        phi/2 gives the cycle angle and (double angle) the slider-crank terms."""
        r, lam, lam2, r_lam, v_c, area = self._constants()[:6]
        sh, ch = xm.sin(0.5 * phi), xm.cos(0.5 * phi)
        psi = 2.0 * xm.atan2(sh, ch)
        s, c = 2.0 * sh * ch, ch * ch - sh * sh
        s2 = s * s
        root = xm.sqrt(1.0 - lam2 * s2)
        d1 = r * s * (1.0 + lam * c / root)
        d2 = r * (c + lam * ((c * c - s2) / root + lam2 * s2 * c * c / (root * root * root)))
        return psi, v_c + area * (r * (1.0 - c) + r_lam * (1.0 - root)), d1, d2

    def _pressure(self, xm, psi, volume, fuel):
        """Cylinder pressure (Pa) from the cycle angle (rad) and volume (m^3)."""
        v_bdc, n, rise, soc, duration = self._constants()[6:11]
        charge = self.intake_pressure
        if self.heat_per_cycle > 0:
            charge = charge + fuel * rise * wiebe_fraction(xm, psi, soc, duration, self.wiebe_a, self.wiebe_m)
        closed = charge * (v_bdc / volume) ** n
        exchange = xm.where(psi > 0.0, xm.real(self.exhaust_pressure), xm.real(self.intake_pressure))
        return xm.where(xm.abs(psi) < math.pi, closed, exchange)

    def pressure(self, xm, psi, fuel=0.0):
        """Cylinder pressure (Pa) at cycle angle psi in (-2 pi, 2 pi] (rad) with fuel command
        ``fuel`` (0: motored)."""
        psi, volume, _, _ = self._kinematics(xm, psi)
        return self._pressure(xm, psi, volume, fuel)

    def gas_torque(self, xm, psi, fuel=0.0):
        """Gas torque of one cylinder on its crank (N m) at cycle angle psi (rad)."""
        psi, volume, d1, _ = self._kinematics(xm, psi)
        return (self._pressure(xm, psi, volume, fuel) - self.ambient_pressure) * self.geometry.piston_area * d1

    def reciprocating_torque(self, xm, theta, speed):
        """Velocity torque of one cylinder's reciprocating mass (N m) at crank angle theta
        (rad) and crank speed ``speed`` (rad/s): ``-m x' x'' omega^2``."""
        _, _, d1, d2 = self._kinematics(xm, theta)
        return -self.reciprocating_mass * d1 * d2 * speed * speed

    def cylinder_torque(self, xm, theta, speed, fuel=0.0):
        """Gas plus reciprocating torque of one cylinder whose crank angle since its firing
        TDC is theta (rad), N m (the kinematics evaluated once)."""
        psi, volume, d1, d2 = self._kinematics(xm, theta)
        gas = (self._pressure(xm, psi, volume, fuel) - self.ambient_pressure) * self._constants()[5]
        return d1 * (gas - self.reciprocating_mass * d2 * speed * speed)

    def mean_gas_torque(self, fuel: float, points: int = 14400) -> float:
        """Cycle-mean gas torque of all cylinders at fuel command ``fuel`` (N m), by the
        trapezoidal rule over one 720 deg cycle (NumPy)."""
        from cpva_mbs.core.xmath import NUMPY

        psi = np.linspace(-2.0 * math.pi, 2.0 * math.pi, points + 1)[1:]
        torque = self.gas_torque(NUMPY, psi, fuel)
        return float(np.mean(torque)) * self.cylinders
