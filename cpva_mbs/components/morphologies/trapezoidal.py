"""Trapezoidal bifilar pendulum (T-CPVA): a body carried by two links (a four-bar linkage).

Geometry and design live in :mod:`cpva_mbs.design.trapezoidal` (docs/theory.md §3). In the simulation
the body is exact: its pose is the closed-loop four-bar solution as a function of the swing
coordinate beta (rotation of link A0A from the central pose), and its kinetic energy
``1/2 A w^2 + B w beta' + 1/2 C beta'^2`` (w: rotor rate) enters Lagrange's equations through
Chebyshev fits of A, B, C over the mechanism's swing range (relative error < 1e-10). The links
are massless (ideal) unless ``link_mass`` is given: then each is a uniform rod of that mass.
Optional elastic end stops on beta (:mod:`cpva_mbs.contact.stops`, the ``[absorbers.stops]``
table).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping

import numpy as np

from cpva_mbs.design.trapezoidal import (
    TrapezoidGeometry,
    design_trapezoid,
    equivalent_point_mass,
    pose,
    pose_derivatives,
    swing_limits,
)
from cpva_mbs.contact.stops import EndStops, contact_step, read_stops
from cpva_mbs.core.errors import ModelError
from cpva_mbs.mechanics import Channel, InertiaPolynomials, Link, MomentPolynomials, PoseBody, TreeSystem
from cpva_mbs.model import checks
from cpva_mbs.model.labels import pendulum_label
from cpva_mbs.model.checks import assign
from cpva_mbs.model.linear import LinearBody
from cpva_mbs.model.reader import Section
from cpva_mbs.components.morphologies.base import PIVOT_RADIUS, AbsorberGroup, DesignSummary
from cpva_mbs.components.morphologies.point_mass import add_stops
from cpva_mbs.mechanics.shapes import Shape, circle, place, plate, polyline

FIT_FRACTION = 0.6
"""Fraction of the swing range (towards each toggle) covered by the inertia fit. Near a toggle
the coupler's angular rate diverges, which would need ever higher polynomial degrees (56 at
0.9 for the paper's rows, 22 at 0.6); no pendulum is designed to swing there."""
FIT_LIMIT = 0.8
"""|beta| bound of the fit, rad (the paper's cases swing by about 0.1 rad)."""
STOP_FRACTION = 0.95
"""Default end stops: at this fraction of :meth:`TrapezoidalGroup.swing_range` each way, so
that a strike's penetration stays inside the fitted range (the run fails beyond it)."""


def inertia_functions(geom: TrapezoidGeometry, link_mass: float = 0.0):
    """``f(beta) -> (A, B, C)`` of one T pendulum (kg m^2), vectorised over beta (rad).

    A = m|OG|^2 + I_G, B = m (G x G') + I_G gamma', C = m|G'|^2 + I_G gamma'^2, plus the two
    links as uniform rods of ``link_mass`` (kg) when it is > 0.
    """
    m, inertia = geom.mass, geom.inertia
    lk = geom.link_length
    a0 = np.array([-geom.half_chord, geom.chord_distance])
    b0 = np.array([geom.half_chord, geom.chord_distance])

    def f(beta):
        beta = np.asarray(beta, float)
        d = pose_derivatives(geom, beta)
        g, dg, gam = d["G"], d["dG"], d["dgamma"]
        a = m * (g**2).sum(-1) + inertia
        b = m * (g[..., 0] * dg[..., 1] - g[..., 1] * dg[..., 0]) + inertia * gam
        c = m * (dg**2).sum(-1) + inertia * gam**2
        if link_mass > 0:
            p = pose(geom, beta, strict=False)
            rod = link_mass * lk**2 / 12.0
            # link A: rotates about A0 at rate beta'; link B about B0 at rate phi_B'.
            phi_b_rate = _link_b_rate(geom, p, gam)
            for pivot, tip, rate in ((a0, p.A, np.ones_like(beta)), (b0, p.B, phi_b_rate)):
                com = 0.5 * (pivot + tip)
                arm = tip - pivot  # length l', direction of the link
                dcom = 0.5 * rate[..., None] * np.stack([-arm[..., 1], arm[..., 0]], axis=-1)
                a = a + link_mass * (com**2).sum(-1) + rod
                b = b + link_mass * (com[..., 0] * dcom[..., 1] - com[..., 1] * dcom[..., 0]) + rod * rate
                c = c + link_mass * (dcom**2).sum(-1) + rod * rate**2
        return np.stack([a, b, c])

    return f


def first_moment_function(geom: TrapezoidGeometry, link_mass: float = 0.0):
    """``f(beta) -> (Sx, Sy)``: the first mass moment ``m_G G + m_l (mid A0A + mid B0B)`` of one
    T pendulum in its own frame (radial line +y, origin on the rotor axis), kg m, vectorised
    over beta (rad); the body and the links at the poses of :func:`inertia_functions`."""
    a0 = np.array([-geom.half_chord, geom.chord_distance])
    b0 = np.array([geom.half_chord, geom.chord_distance])

    def f(beta):
        p = pose(geom, np.asarray(beta, float), strict=False)
        total = geom.mass * p.G
        if link_mass > 0:
            total = total + link_mass * 0.5 * ((a0 + p.A) + (b0 + p.B))
        return np.moveaxis(total, -1, 0)

    return f


def _link_b_rate(geom: TrapezoidGeometry, p, coupler_rate):
    """d(phi_B)/d(beta): velocity of B from the coupler, projected on link B's normal."""
    lk, c = geom.link_length, geom.coupler_length
    phi_a = 0.5 * math.pi - geom.link_angle + p.beta
    vb = lk * np.stack([-np.sin(phi_a), np.cos(phi_a)], -1) + c * coupler_rate[..., None] * np.stack(
        [-np.sin(p.coupler_rotation), np.cos(p.coupler_rotation)], -1
    )
    arm = p.B - np.array([geom.half_chord, geom.chord_distance])
    normal = np.stack([-arm[..., 1], arm[..., 0]], -1) / lk
    return (vb * normal).sum(-1) / lk


@dataclass(frozen=True)
class TrapezoidalGroup(AbsorberGroup):
    """``count`` identical T pendula.

    Parameters
    ----------
    count : int
    geometry : TrapezoidGeometry
        Psi, alpha, d, l', r (SI), m_G (kg, each), I_G (kg m^2, about G).
    bearing_damping : float
        Viscous damping on the swing coordinate beta, N m s/rad.
    link_mass : float
        Mass of each link (uniform rod), kg; 0 = ideal massless links.
    angle_offset : float
        Angular position of the group's first pendulum in the rotor frame, rad.
    initial_swing : float
        beta of every pendulum at t = 0, rad.
    simulate_each : bool
        Simulate every pendulum. By default the group is ONE representative pendulum whose
        inertia functions are ``count`` times one pendulum's: identical pendula started
        alike move alike (the rotor is their only coupling), so this is exact for that
        synchronous motion and keeps the eliminated ODE small (run/exudyn/reduced.py).
    stops : EndStops or None
        Elastic end stops on beta (:class:`cpva_mbs.contact.stops.EndStops`), strictly inside
        :meth:`swing_range`; None: none (leaving the range fails the run).
    """

    morphology: ClassVar[str] = "trapezoidal"
    short_name: ClassVar[str | None] = "T"
    linear_coordinate: ClassVar[str] = "rotation of link A0A"

    count: int
    geometry: TrapezoidGeometry
    bearing_damping: float = 0.0
    link_mass: float = 0.0
    angle_offset: float = 0.0
    initial_swing: float = 0.0
    simulate_each: bool = False
    stops: EndStops | None = None
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        # the reader's checks, in its order and words (fields as the model file names them)
        assign(self, "count", checks.integer(self.count, "count", minimum=1))
        check_trapezoid_angles(self.geometry)
        assign(self, "bearing_damping", checks.number(self.bearing_damping, "bearing_damping", nonnegative=True,
                                                      unit="N m s/rad"))
        assign(self, "link_mass", checks.number(self.link_mass, "link_mass", nonnegative=True, unit="kg"))
        assign(self, "angle_offset", checks.number(self.angle_offset, "angle_offset_deg", unit="deg"))
        swing0 = checks.number(self.initial_swing, "initial_swing", unit="rad")
        assign(self, "initial_swing", swing0)
        checks.boolean(self.simulate_each, "simulate_each")
        lo, hi = self.swing_range()
        if not lo < swing0 < hi:
            raise ModelError(f"expected a value inside the swing range ({lo:.4g}, {hi:.4g}) rad", field="initial_swing")
        if self.stops is not None:
            stops = checks.instance(self.stops, EndStops, "stops")
            if not (lo < stops.lower and stops.upper < hi):
                raise ModelError(f"expected stops inside the four-bar's usable range ({math.degrees(lo):.6g}, "
                                 f"{math.degrees(hi):.6g}) deg, got [{math.degrees(stops.lower):.6g}, "
                                 f"{math.degrees(stops.upper):.6g}] deg", field="stops.angles_deg")
            if not stops.lower < swing0 < stops.upper:
                raise ModelError(f"expected a swing between the stops ({stops.lower:.6g}, {stops.upper:.6g}) rad, got "
                                 f"{swing0!r}", field="initial_swing")

    @classmethod
    def from_section(cls, sec: Section) -> "TrapezoidalGroup":
        count = sec.integer("count", minimum=1)
        psi = math.radians(sec.number("chord_angle_deg", positive=True, maximum=MAX_CHORD_ANGLE_DEG, unit="deg"))
        alpha = math.radians(sec.number("link_angle_deg", minimum=-MAX_LINK_ANGLE_DEG, maximum=MAX_LINK_ANGLE_DEG,
                                        unit="deg"))
        r = sec.number("chord_distance", positive=True, unit="m")
        mass = sec.number("mass", positive=True, unit="kg")
        inertia = sec.number("inertia", nonnegative=True, unit="kg m^2")
        has_l, has_n = sec.has("link_length"), sec.has("tuning_order")
        if has_l == has_n:
            raise sec.error("link_length", "give exactly one of 'link_length' (m) or 'tuning_order'")
        try:
            if has_l:
                geometry = TrapezoidGeometry(
                    psi, alpha, sec.number("mass_offset", unit="m"), sec.number("link_length", positive=True, unit="m"),
                    r, mass, inertia,
                )
            else:
                order = sec.number("tuning_order", positive=True)
                offset = sec.number("mass_offset", None, unit="m")
                geometry = design_trapezoid(order, psi, alpha, r, mass, inertia, mass_offset=offset)
        except ModelError as exc:
            raise sec.error(exc.field or None, exc.reason) from None
        except ValueError as exc:
            raise sec.error(None, str(exc)) from None
        damping = sec.number("bearing_damping", 0.0, nonnegative=True, unit="N m s/rad")
        link_mass = sec.number("link_mass", 0.0, nonnegative=True, unit="kg")
        offset_deg = sec.number("angle_offset_deg", 0.0, unit="deg")
        swing0 = sec.number("initial_swing", 0.0, unit="rad")
        each = sec.boolean("simulate_each", False)
        stops = None
        if sec.has("stops"):  # default stops at STOP_FRACTION of the range, struck by joint A
            lo, hi = default_swing_range(geometry)
            stops = read_stops(sec, (STOP_FRACTION * lo, STOP_FRACTION * hi), geometry.link_length)
        sec.done(extra_allowed=("morphology",))
        return sec.construct(cls, count, geometry, damping, link_mass, math.radians(offset_deg), swing0, each, stops)

    @classmethod
    def legend_order(cls, table: Mapping[str, Any]) -> float | None:
        """The four-bar's linear order of the stored table (None with link mass): the model
        file's fields (``chord_angle_deg``, ...) or the older flat ``geometry.<field>`` keys."""
        from cpva_mbs.design.trapezoidal import linear_order

        if "chord_angle_deg" in table:
            group = cls.from_table(table)
            return linear_order(group.geometry) if not group.link_mass else None
        geometry = stored_geometry(table)
        if geometry is None:
            return None
        return linear_order(geometry) if not table.get("link_mass") else None

    def four_bar_geometry(self) -> TrapezoidGeometry:
        return self.geometry

    # -- physics ---------------------------------------------------------------------------
    def swing_range(self) -> tuple[float, float]:
        """Range of beta (rad) over which the simulation is valid (fitted)."""
        if "swing_range" not in self._cache:  # a root search; the constructor's check needs it too
            self._cache["swing_range"] = default_swing_range(self.geometry)
        return self._cache["swing_range"]

    def swing_limit(self) -> float:
        """The smaller end of :meth:`swing_range`, rad: beyond it the four-bar nears a toggle
        (the simulated model stops there); with stops the nearer stop's |beta|."""
        if self.stops is not None:
            return min(-self.stops.lower, self.stops.upper)
        lo, hi = self.swing_range()
        return min(-lo, hi)

    def swing_stops(self) -> tuple[float, float] | None:
        """The stops' positions ``(lower, upper)`` on beta, rad, or None without stops."""
        return (self.stops.lower, self.stops.upper) if self.stops is not None else None

    @property
    def contact_model(self) -> str | None:
        """``"stops"`` with end stops (their strikes are contacts that ``cpva-mbs contact``
        reports), else None."""
        return "stops" if self.stops is not None else None

    def max_step(self, speed: float, excitation_orders=()) -> float | None:
        """With stops the step that resolves a strike (:func:`cpva_mbs.contact.stops.contact_step`
        for one pendulum's inertia on beta at the stops, the smaller C(beta)), s; else None."""
        if self.stops is None:
            return None
        p = self.inertia_polynomials()
        inertia = min(p.values(self.stops.lower)[2], p.values(self.stops.upper)[2])
        return contact_step(inertia, self.stops)

    def moment_polynomials(self) -> MomentPolynomials:
        """Chebyshev fit of one pendulum's first mass moment (:func:`first_moment_function`) in
        its own frame over :meth:`swing_range`, kg m (computed once per group)."""
        if "moment" not in self._cache:
            from cpva_mbs.core.xmath import power_series_fit

            lo, hi = self.swing_range()
            function = first_moment_function(self.geometry, self.link_mass)
            # one fixed scale for every evaluation (the largest |S| on a grid), so that the fit's
            # nodes and its check points are measured alike; the error is relative to it
            scale = float(np.abs(function(np.linspace(lo, hi, 201))).max())
            series, error = power_series_fit(lambda beta: function(beta) / scale, lo, hi, 1e-10, 40,
                                             "first mass moment", check_points=801)
            self._cache["moment"] = MomentPolynomials(lo, hi, tuple(tuple(c * scale for c in row) for row in series),
                                                      error)
        return self._cache["moment"]

    def first_moment(self, angle: float, scale: float = 1.0) -> MomentPolynomials:
        """The first mass moment (kg m) of a pendulum at angular position ``angle`` (rad) in the
        rotor frame: :meth:`moment_polynomials` rotated by ``angle``, times ``scale`` (the
        pendula a representative stands for, all at that position)."""
        local = self.moment_polynomials()
        ca, sa = math.cos(angle), math.sin(angle)
        width = max(len(row) for row in local.coefficients)
        sx, sy = (np.pad(np.asarray(row, float), (0, width - len(row))) for row in local.coefficients)
        return MomentPolynomials(local.lo, local.hi, (tuple((scale * (ca * sx - sa * sy)).tolist()),
                                                      tuple((scale * (sa * sx + ca * sy)).tolist())),
                                 local.max_error)

    def inertia_polynomials(self) -> InertiaPolynomials:
        """Chebyshev fit of A, B, C over :meth:`swing_range` (computed once per group)."""
        if "poly" not in self._cache:
            lo, hi = self.swing_range()
            self._cache["poly"] = InertiaPolynomials.fit(inertia_functions(self.geometry, self.link_mass), lo, hi)
        return self._cache["poly"]

    def build(self, tree: TreeSystem, mount: int, label: str) -> None:
        polys = self.inertia_polynomials()
        carrier = tree.channels["rotor"].terms
        lo, hi = self.swing_range()
        angles = self.pendulum_angles()
        if not self.simulate_each:  # one representative of the synchronous pendula
            angles = angles[:1]
            polys = InertiaPolynomials(polys.lo, polys.hi, tuple(tuple(self.count * c for c in row)
                                                                 for row in polys.coefficients), polys.max_error)
        scale = 1 if self.simulate_each else self.count
        damping = self.bearing_damping * scale
        for k, angle in enumerate(angles):
            # The inertia functions are invariant under the pendulum's angular position, so the
            # placeholder joint sits on the axis; positions for plots come from design.pose().
            name = pendulum_label(label, k)
            index = tree.add_link(
                Link(
                    name=name,
                    parent=mount,
                    joint="revolute_z",
                    joint_position=(0.0, 0.0),
                    mass=0.0,
                    com=(0.0, 0.0),
                    inertia=0.0,
                    q0=self.initial_swing,
                    damping=damping,
                )
            )
            # leaving the range is the absorber saturating (kind "limit": no other model to hand over to)
            through = " through its end stop (too soft to stop it)" if self.stops is not None else ""
            limit = {"kind": "limit", "pendulum": name, "condition": "swing_limit",
                     "message": (f"{name}: the swing reaches the four-bar's usable range{through} ({{value:.4g}} rad, "
                                 f"range {lo:.4g} to {hi:.4g} rad) at t = {{time:.6g}} s: the absorber saturates")}
            tree.add_body(PoseBody(name, carrier, index, polys, (lo, hi), limit,
                                   first_moment=self.first_moment(angle, scale)))
            tree.add_channel(name, Channel(((index, 1.0),)), role="swing")
            if self.stops is not None:
                add_stops(tree, name, index, self.stops, scale)

    def mechanism_shapes(self, swing: float, pendulum: int, label: str) -> list[Shape]:
        """Pendulum ``pendulum`` at swing ``swing`` (beta, rad: link A0A's rotation), placed at
        its angular position (rotor frame, m): the fixed pivots A0, B0 = (-+a, r), the links
        A0A and B0B and the body (a plate on the joints A, B whose centroid is G), from the
        exact four-bar pose of :func:`cpva_mbs.design.trapezoidal.pose` (what :meth:`build`'s
        inertia functions are fitted from).

        Raises
        ------
        ValueError
            ``swing`` beyond the four-bar's range (its first toggles,
            :func:`cpva_mbs.design.trapezoidal.swing_limits`).
        """
        return place(trapezoid_shapes(self.geometry, self.check_pose(swing, pendulum), pendulum_label(label, pendulum)),
                     self.pendulum_angles()[int(pendulum)])

    def linear_order_from_inertia(self) -> float:
        """Small-swing order from the simulated inertia functions (links' mass included)."""
        return math.sqrt(self.inertia_polynomials().linear_order_squared())

    def linear_model(self):
        """LinearBody with A(0), B(0), C(0) and kappa = -A''(0)/2 of the exact inertia fit."""
        p = self.inertia_polynomials()
        a0, b0, c0 = p.values(0.0)
        kappa = -p.coefficients[0][2]  # A = a0 + a1 s + a2 s^2 ...: -A''(0)/2 = -a2
        return LinearBody(a0, b0, c0, kappa, self.bearing_damping, self.count)

    def solved_length(self) -> tuple[str, float]:
        """The links' ``link_length`` (m) that ``tuning_order`` gives."""
        return "link_length", float(self.geometry.link_length)

    def locked_inertia(self) -> float:
        a, _, _ = self.inertia_polynomials().values(0.0)
        return self.count * a

    def design(self) -> DesignSummary:
        eq = equivalent_point_mass(self.geometry)
        order = eq.linear_order if self.link_mass == 0 else self.linear_order_from_inertia()
        g = self.geometry
        return DesignSummary(
            morphology=self.morphology,
            count=self.count,
            linear_order=order,
            linear_order_point_mass=eq.linear_order_point_mass,
            equivalent_pivot_radius=eq.pivot_radius,
            equivalent_length=eq.length,
            equivalent_mass=eq.mass,
            extra={
                "configuration": "convergent" if g.link_angle > 0 else ("divergent" if g.link_angle < 0 else "parallel"),
                "link_length": g.link_length,
                "mass_offset": g.mass_offset,
                "coupler_length": g.coupler_length,
                "swing_range_rad": list(self.swing_range()),
                "instant_centre_distance": eq.ig_distance,
            },
        )

    def to_dict(self) -> dict:
        """The group's ``[[absorbers]]`` table (the geometry's fields, angles in degrees; a
        ``stops`` table only with stops)."""
        out = {"morphology": self.morphology, "count": self.count, **trapezoid_fields(self.geometry),
               "bearing_damping": self.bearing_damping, "link_mass": self.link_mass,
               "angle_offset_deg": checks.to_degrees(self.angle_offset), "initial_swing": self.initial_swing,
               "simulate_each": self.simulate_each}
        if self.stops is not None:
            out["stops"] = self.stops.to_dict(checks.to_degrees)
        return out


def default_swing_range(geometry: TrapezoidGeometry) -> tuple[float, float]:
    """The range of beta (rad) a group simulates: :data:`FIT_FRACTION` of the way to the
    four-bar's toggles (:func:`cpva_mbs.design.trapezoidal.swing_limits`), within
    +-:data:`FIT_LIMIT`."""
    lo, hi = swing_limits(geometry)
    return max(FIT_FRACTION * lo, -FIT_LIMIT), min(FIT_FRACTION * hi, FIT_LIMIT)


def stored_geometry(table: Mapping[str, Any]) -> TrapezoidGeometry | None:
    """The four-bar of an older stored table's flat ``geometry.<field>`` keys (SI), or None
    when it has none."""
    geometry = {k.split(".", 1)[1]: v for k, v in table.items() if k.startswith("geometry.")}
    return TrapezoidGeometry(**geometry) if geometry else None


def trapezoid_shapes(geometry: TrapezoidGeometry, beta: float, tag: str = "") -> list[Shape]:
    """The four-bar of a T pendulum at swing ``beta`` (rad) in its own frame (radial line +y,
    m): fixed pivots A0, B0, links A0A and B0B, the body plate on A, B with centroid G
    (:func:`cpva_mbs.mechanics.shapes.plate`) and its joints A, B (:func:`cpva_mbs.design.trapezoidal.pose`).
    ``tag`` names the body and the links."""
    g = geometry
    lo, hi = swing_limits(g)
    if not lo <= beta <= hi:
        raise ValueError(f"swing: expected beta within the four-bar's range [{lo:.6g}, {hi:.6g}] rad (its first "
                         f"toggles), got {beta!r}")
    p = pose(g, float(beta))
    a0 = np.array([-g.half_chord, g.chord_distance])
    b0 = np.array([g.half_chord, g.chord_distance])
    joint = PIVOT_RADIUS * g.link_length
    return [polyline([a0, p.A], "link", tag), polyline([b0, p.B], "link", tag), plate(p.A, p.B, p.G, "body", tag),
            circle(a0, joint, "pivot"), circle(b0, joint, "pivot"), circle(p.A, joint, "pivot"),
            circle(p.B, joint, "pivot")]


MAX_CHORD_ANGLE_DEG = 179.0
"""Largest chord angle Psi a model file accepts, deg (the four-bar needs Psi < 180)."""
MAX_LINK_ANGLE_DEG = 80.0
"""Largest link tilt |alpha| a model file accepts, deg."""


def check_trapezoid_angles(geometry: TrapezoidGeometry) -> None:
    """The model file's bounds on a group's trapezoid (the geometry checks the rest itself):
    ``geometry`` is a :class:`TrapezoidGeometry`, 0 < Psi <= 179 deg, |alpha| <= 80 deg.

    Raises
    ------
    ModelError
        With the reader's message for ``chord_angle_deg`` or ``link_angle_deg``.
    """
    checks.instance(geometry, TrapezoidGeometry, "geometry")
    checks.number(checks.to_degrees(geometry.chord_angle), "chord_angle_deg", positive=True,
                  maximum=MAX_CHORD_ANGLE_DEG, unit="deg")
    checks.number(checks.to_degrees(geometry.link_angle), "link_angle_deg", minimum=-MAX_LINK_ANGLE_DEG,
                  maximum=MAX_LINK_ANGLE_DEG, unit="deg")


def trapezoid_fields(geometry: TrapezoidGeometry) -> dict:
    """A trapezoid's fields as a model file gives them (angles in degrees, the rest SI)."""
    g = geometry
    return {"chord_angle_deg": checks.to_degrees(g.chord_angle), "link_angle_deg": checks.to_degrees(g.link_angle),
            "mass_offset": g.mass_offset, "link_length": g.link_length, "chord_distance": g.chord_distance,
            "mass": g.mass, "inertia": g.inertia}
