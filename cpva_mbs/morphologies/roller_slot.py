"""Constructive roller-in-slot pendulum (CS-CPVA), paper §2.2 and DOMAIN §4.

WORK IN PROGRESS -- not registered as a morphology (model files cannot select it yet).
Status, measured on the paper's convergent order-1 row with one representative pendulum:
static equilibrium (0.84 um penetration, 115 N per roller) holds and is stable at an explicit
step of 1e-5 s, but the run costs 2 ms per step: the contact kernel is one symbolic force
function whose shared subexpressions Exudyn re-evaluates at every reference, and the body's
rocking on two stiff contacts needs steps of ~2e-5 s. 40 s would take over an hour. See
docs/dev/roller-slot-study.md for the measured alternatives (native connectors, polar trees).

Each link of the trapezoidal four-bar is replaced by a roller: the roller (radius r, mass m_r,
inertia I_r) is joined to the pendulum body at A (or B) by an ideal revolute joint and rolls in
a kidney slot of the rotor whose centre path is the joint's circle (radius l' about A0 or B0).
Rollers bear on the slot's outer edge (radius l' + r about A0); the inner edge
(l' - r - clearance) and the end caps bound the travel. Nothing holds the pendulum but contact
and friction.

Bodies (in the rotor frame of the pendulum, y along its symmetry line; a kinematic tree):
rotor -> prismatic x -> prismatic y -> body (revolute, origin at G) -> roller A, roller B
(revolute, origin at the roller centre). Forces, per roller, on the roller at its contact
points (the reaction on the rotor is internal to the relative coordinates):

* outer edge: penetration d - l' (d = |c - A0|), Choi normal force along -n (n from A0 to the
  roller centre c), stick-slip friction (:mod:`cpva_mbs.contact.friction`) along the tangent at
  P = c + r n with slip velocity v = c'.t + r (gamma' + psi');
* inner edge: penetration (l' - clearance) - d, normal force along +n, regularised Coulomb
  friction (mu_d) at P = c - r n;
* end caps: semicircles of radius r + clearance/2 centred on the slot's mid-line at the end
  angles (:func:`cpva_mbs.design.slots.synthesize_slot`); normal force only.

The stiction creep of each outer contact is a play operator on the slip coordinate
sigma = l' phi + r (gamma + psi) (phi: polar angle of c about A0; exact for d = l', the
penetration of ~5 um makes it 2e-4 off), updated once per step; within a step the creep is
clamp(sigma - anchor, +-Delta_max).

Identical pendula with identical initial states move identically (the rotor is their only
coupling), so by default a group is simulated as ONE representative pendulum whose masses,
inertias and contact forces are scaled by ``count``: exact for that synchronous motion and
``count`` times cheaper. ``simulate_each = true`` simulates every pendulum.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from scipy.optimize import brentq

from cpva_mbs.contact.friction import FrictionParameters, coulomb_force, friction_force
from cpva_mbs.contact.normal import ContactParameters, normal_force
from cpva_mbs.design.trapezoidal import TrapezoidGeometry, _derivatives, pose, swing_limits
from cpva_mbs.mechanics import Channel, DiscreteState, InertiaPolynomials, Link, TreeSystem
from cpva_mbs.model.reader import Section
from cpva_mbs.morphologies.base import AbsorberGroup, DesignSummary
from cpva_mbs.morphologies.trapezoidal import FIT_FRACTION, FIT_LIMIT, TrapezoidalGroup, inertia_functions

STEEL_DENSITY = 7850.0  # kg/m^3, for roller masses in docs and defaults


@dataclass(frozen=True)
class RollerSlotGroup(AbsorberGroup):
    """``count`` roller-in-slot pendula built on a trapezoidal geometry (SI units).

    Parameters
    ----------
    count : int
    geometry : TrapezoidGeometry
        Body (m_G kg and I_G kg m^2 each) and the four-bar whose joint circles are the slots.
    roller_radius : float
        m.
    roller_mass : float
        Each roller, kg.
    roller_inertia : float
        Each roller about its axis, kg m^2 (default solid disc 1/2 m r^2).
    slot_clearance : float
        Slot width minus roller diameter, m.
    contact : ContactParameters
    friction : FrictionParameters
    max_swing : float or None
        Link rotation at which the slot ends (caps), rad; default 0.8 x the four-bar's limit.
    max_penetration : float
        A penetration beyond this fails the run (roller through an edge), m.
    simulate_each : bool
        Simulate every pendulum instead of one representative (see module docstring).
    angle_offset, initial_swing : float
        rad.
    """

    morphology: ClassVar[str] = "roller_slot"

    count: int
    geometry: TrapezoidGeometry
    roller_radius: float
    roller_mass: float
    roller_inertia: float
    slot_clearance: float = 2e-5
    contact: ContactParameters = field(default_factory=ContactParameters.paper)
    friction: FrictionParameters = field(default_factory=FrictionParameters.paper)
    max_swing: float | None = None
    max_penetration: float = 1e-4
    simulate_each: bool = False
    angle_offset: float = 0.0
    initial_swing: float = 0.0
    _cache: dict = field(default_factory=dict, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        g = self.geometry
        if not (0 < self.roller_radius < g.link_length):
            raise ValueError(f"roller_radius: expected 0 < r < link_length = {g.link_length} m, got {self.roller_radius}")
        if not self.roller_mass > 0:
            raise ValueError(f"roller_mass: expected > 0 kg, got {self.roller_mass}")
        if not self.roller_inertia > 0:
            raise ValueError(f"roller_inertia: expected > 0 kg m^2, got {self.roller_inertia}")
        if not 0 <= self.slot_clearance < self.roller_radius:
            raise ValueError(f"slot_clearance: expected 0 <= clearance < roller radius, got {self.slot_clearance}")
        if not self.max_penetration > 0:
            raise ValueError("max_penetration: expected > 0 m")

    # -- model file ----------------------------------------------------------------------
    @classmethod
    def from_section(cls, sec: Section) -> "RollerSlotGroup":
        # The body and four-bar fields are the trapezoidal ones: read them with its reader on
        # a copy without the roller fields, then the rest here.
        roller_keys = {
            "roller_radius", "roller_mass", "roller_inertia", "slot_clearance", "contact", "friction",
            "max_swing", "max_penetration", "simulate_each",
        }
        body = Section({k: v for k, v in sec.data.items() if k not in roller_keys | {"initial_swing"}}, sec.path, sec.source)
        t_group = TrapezoidalGroup.from_section(body)
        radius = sec.number("roller_radius", positive=True, unit="m")
        mass = sec.number("roller_mass", positive=True, unit="kg")
        inertia = sec.number("roller_inertia", 0.5 * mass * radius**2, positive=True, unit="kg m^2")
        clearance = sec.number("slot_clearance", 2e-5, nonnegative=True, unit="m")
        contact = ContactParameters.paper()
        c_sec = sec.section("contact", required=False)
        if c_sec is not None:
            contact = ContactParameters(
                stiffness=c_sec.number("stiffness", contact.stiffness, positive=True, unit="N/m^exponent"),
                exponent=c_sec.number("exponent", contact.exponent, positive=True),
                damping=c_sec.number("damping", contact.damping, nonnegative=True),
                damping_exponent=c_sec.number("damping_exponent", contact.damping_exponent, positive=True),
                indentation_exponent=c_sec.number("indentation_exponent", contact.indentation_exponent, nonnegative=True),
            )
            c_sec.done()
        friction = FrictionParameters.paper()
        f_sec = sec.section("friction", required=False)
        if f_sec is not None:
            friction = FrictionParameters(
                static=f_sec.number("static", friction.static, nonnegative=True),
                dynamic=f_sec.number("dynamic", friction.dynamic, nonnegative=True),
                transition_velocity=f_sec.number("transition_velocity", friction.transition_velocity, positive=True, unit="m/s"),
                max_stiction_deformation=f_sec.number(
                    "max_stiction_deformation", friction.max_stiction_deformation, positive=True, unit="m"
                ),
            )
            f_sec.done()
        max_swing = sec.number("max_swing", None, positive=True, unit="rad")
        max_pen = sec.number("max_penetration", 1e-4, positive=True, unit="m")
        each = sec.boolean("simulate_each", False)
        swing0 = sec.number("initial_swing", 0.0, unit="rad")
        for key in body._used:
            sec._used.add(key)
        sec.done(extra_allowed=("morphology",))
        try:
            return cls(
                t_group.count, t_group.geometry, radius, mass, inertia, clearance, contact, friction, max_swing,
                max_pen, each, t_group.angle_offset, swing0,
            )
        except ValueError as exc:
            raise sec.error(None, str(exc)) from None

    # -- derived geometry ------------------------------------------------------------------
    def swing_range(self) -> tuple[float, float]:
        """Link rotation range (rad) of the slots: +-max_swing, or 0.8 x the four-bar's."""
        lo, hi = swing_limits(self.geometry)
        if self.max_swing is not None:
            return max(-self.max_swing, lo), min(self.max_swing, hi)
        return 0.8 * max(lo, -1.0), 0.8 * min(hi, 1.0)

    def central_pose(self):
        p = pose(self.geometry, 0.0)
        return p.A, p.B, p.G

    def ideal_rolling_inertia(self) -> InertiaPolynomials:
        """A, B, C of the equivalent one-degree-of-freedom mechanism: the T body plus rollers
        rolling without slip (translation of m_r at A and B, spin (l'/r) x each link's rate).
        Gives the analytic prediction of the CS linear order (DOMAIN §4)."""
        if "ideal" not in self._cache:
            g = self.geometry
            base = inertia_functions(g)
            m_r, i_r, ratio = self.roller_mass, self.roller_inertia, g.link_length / self.roller_radius

            def f(beta):
                beta = np.asarray(beta, float)
                a, b, c = base(beta)
                p = pose(g, beta, strict=False)
                d = _derivatives(g, beta)
                lk = g.link_length
                a0 = np.array([-g.half_chord, g.chord_distance])
                b0 = np.array([g.half_chord, g.chord_distance])
                # joint velocities per unit beta: A on its circle (rate 1), B from the coupler
                phi_a = 0.5 * np.pi - g.link_angle + beta
                dA = lk * np.stack([-np.sin(phi_a), np.cos(phi_a)], -1)
                th = d["gamma"]
                dB = dA + g.coupler_length * d["dgamma"][..., None] * np.stack([-np.sin(th), np.cos(th)], -1)
                armb = p.B - b0
                rate_b = (dB * np.stack([-armb[..., 1], armb[..., 0]], -1)).sum(-1) / lk**2
                for point, dpoint, rate in ((p.A, dA, np.ones_like(beta)), (p.B, dB, rate_b)):
                    spin = -ratio * rate  # rolling on the outer edge: spin rel. rotor = -(l'/r) link rate
                    a = a + m_r * (point**2).sum(-1) + i_r
                    b = b + m_r * (point[..., 0] * dpoint[..., 1] - point[..., 1] * dpoint[..., 0]) + i_r * spin
                    c = c + m_r * (dpoint**2).sum(-1) + i_r * spin**2
                return np.stack([a, b, c])

            lo, hi = swing_limits(g)
            self._cache["ideal"] = InertiaPolynomials.fit(f, max(FIT_FRACTION * lo, -FIT_LIMIT), min(FIT_FRACTION * hi, FIT_LIMIT))
        return self._cache["ideal"]

    def predicted_linear_order(self) -> float:
        """Linear order with rolling rollers (kinetic energy of roller translation and spin,
        centrifugal potential of the roller masses): sqrt(-A''(0)/(2 C(0)))."""
        return math.sqrt(self.ideal_rolling_inertia().linear_order_squared())

    def static_loads(self, speed: float) -> tuple[float, float]:
        """Body offset y0 (m, along the symmetry line) at which the outer contacts carry the
        centrifugal load at rotor speed ``speed`` (rad/s), and the normal force per roller (N)."""
        A, B, G = self.central_pose()
        g = self.geometry
        a0 = np.array([-g.half_chord, g.chord_distance])
        m, m_r, lk = g.mass, self.roller_mass, g.link_length
        load_y = speed**2 * (m * G[1] + m_r * (A[1] + B[1]))
        p = self.contact

        def residual(y):
            c = A + np.array([0.0, y])
            dvec = c - a0
            dist = np.hypot(*dvec)
            force = p.stiffness * max(dist - lk, 0.0) ** p.exponent
            return 2.0 * force * dvec[1] / dist - load_y

        y0 = brentq(residual, 0.0, 1e-2 * lk)
        c = A + np.array([0.0, y0])
        force = p.stiffness * (np.hypot(*(c - a0)) - lk) ** p.exponent
        return float(y0), float(force)

    def max_step(self, speed: float) -> float:
        """Largest stable fixed step (s) for the explicit solver: the contact and stick
        frequencies at the static load must stay within RK67's stability range (omega h < 2,
        with margin)."""
        _, force = self.static_loads(speed)
        p, fp = self.contact, self.friction
        delta = (force / p.stiffness) ** (1.0 / p.exponent)
        k_normal = p.exponent * force / delta
        m_eff = self.roller_mass + 0.5 * self.geometry.mass
        k_stick = 1.5 * fp.static * force / fp.max_stiction_deformation
        m_spin = self.roller_inertia / self.roller_radius**2
        omega = max(math.sqrt(k_normal / m_eff), math.sqrt(k_stick / m_spin))
        c_stick = k_stick * fp.stiction_time
        rate = c_stick / m_spin  # the stiction damping's eigenvalue
        return min(2.0 / omega, 2.0 / rate) if rate > 0 else 2.0 / omega

    # -- building ------------------------------------------------------------------------
    def build(self, tree: TreeSystem, mount: int, label: str) -> None:
        angles = self.pendulum_angles()
        if not self.simulate_each:
            angles = angles[:1]
            scale = float(self.count)
        else:
            scale = 1.0
        speed = _carrier_speed(tree, mount)
        y_static, _ = self.static_loads(speed)
        # initial pose: on the four-bar path at link rotation initial_swing, pressed onto the
        # outer edges by the static penetration
        p = pose(self.geometry, self.initial_swing)
        _, _, G = self.central_pose()
        start = (float(p.G[0] - G[0]), float(p.G[1] - G[1] + y_static), float(p.coupler_rotation))
        for k, angle in enumerate(angles):
            self._build_one(tree, mount, f"{label}.{k}", angle, scale, start)

    def _build_one(self, tree: TreeSystem, mount: int, name: str, angle: float, scale: float, start) -> None:
        g = self.geometry
        A, B, G = self.central_pose()
        ca, sa = math.cos(angle), math.sin(angle)
        tiny = 0.0
        ix = tree.add_link(Link(f"{name}.x", mount, "prismatic_x", (ca * G[0] - sa * G[1], sa * G[0] + ca * G[1]),
                                tiny, (0.0, 0.0), 0.0, q0=start[0], joint_rotation=angle))
        iy = tree.add_link(Link(f"{name}.y", ix, "prismatic_y", (0.0, 0.0), tiny, (0.0, 0.0), 0.0, q0=start[1]))
        ib = tree.add_link(Link(f"{name}.body", iy, "revolute_z", (0.0, 0.0), scale * g.mass, (0.0, 0.0),
                                scale * g.inertia, q0=start[2]))
        roller_links = []
        for tag, point in (("A", A), ("B", B)):
            roller_links.append(tree.add_link(Link(f"{name}.roller{tag}", ib, "revolute_z", tuple(point - G),
                                                   scale * self.roller_mass, (0.0, 0.0), scale * self.roller_inertia)))
        a0 = (-g.half_chord, g.chord_distance)
        b0 = (g.half_chord, g.chord_distance)
        lo, hi = self.swing_range()
        contacts = [
            _RollerContact(self, f"{name}.A", (ix, iy, ib, roller_links[0]), tuple(A - G), tuple(G), a0, tuple(A), lo, hi, scale),
            _RollerContact(self, f"{name}.B", (ix, iy, ib, roller_links[1]), tuple(B - G), tuple(G), b0, tuple(B), -hi, -lo, scale),
        ]
        for contact in contacts:
            contact.register(tree)
        # the pendulum's swing: rotation of link A0A, i.e. the polar angle of roller A about A0
        tree.add_channel(f"{name}", Channel(((ib, 1.0),), unit="rad", kind="angle"), role="body_rotation")
        swing = contacts[0]
        tree.diagnostics[f"{name}.swing"] = swing.polar_angle_kernel
        tree.groups.setdefault("swing_diagnostic", []).append(f"{name}.swing")

    # -- interface -------------------------------------------------------------------------
    def t_group(self) -> TrapezoidalGroup:
        return TrapezoidalGroup(self.count, self.geometry, 0.0, 0.0, self.angle_offset, 0.0)

    def locked_inertia(self) -> float:
        a, _, _ = self.ideal_rolling_inertia().values(0.0)
        return self.count * a

    def linear_model(self):
        from cpva_mbs.analysis.linear import LinearBody

        p = self.ideal_rolling_inertia()
        a0, b0, c0 = p.values(0.0)
        return LinearBody(a0, b0, c0, -p.coefficients[0][2], 0.0, self.count)

    def design(self) -> DesignSummary:
        base = self.t_group().design()
        return DesignSummary(
            morphology=self.morphology,
            count=self.count,
            linear_order=self.predicted_linear_order(),
            linear_order_point_mass=base.linear_order_point_mass,
            equivalent_pivot_radius=base.equivalent_pivot_radius,
            equivalent_length=base.equivalent_length,
            equivalent_mass=base.equivalent_mass,
            extra={
                **base.extra,
                "linear_order_without_rollers": base.linear_order,
                "roller_radius": self.roller_radius,
                "roller_mass": self.roller_mass,
                "roller_inertia": self.roller_inertia,
                "slot_swing_range_rad": list(self.swing_range()),
            },
        )

    def highest_frequency_order(self) -> float:
        return self.predicted_linear_order()

    def to_dict(self) -> dict:
        import dataclasses

        out = {"morphology": self.morphology, "count": self.count}
        out.update({f"geometry.{k}": v for k, v in dataclasses.asdict(self.geometry).items()})
        out.update(
            roller_radius=self.roller_radius, roller_mass=self.roller_mass, roller_inertia=self.roller_inertia,
            slot_clearance=self.slot_clearance, contact=dataclasses.asdict(self.contact),
            friction=dataclasses.asdict(self.friction), max_swing=self.max_swing,
            max_penetration=self.max_penetration, simulate_each=self.simulate_each,
            angle_offset=self.angle_offset, initial_swing=self.initial_swing,
        )
        return out


def _carrier_speed(tree: TreeSystem, mount: int) -> float:
    """Initial absolute speed of the carrier link (rad/s)."""
    speed, index = 0.0, mount
    while index >= 0:
        speed += tree.links[index].v0
        index = tree.links[index].parent
    return speed


class _RollerContact:
    """Contact of one roller with its slot: kernels for forces, slip coordinate, diagnostics."""

    def __init__(self, group: RollerSlotGroup, name, links, arm, g0, centre, a_central, phi_lo, phi_hi, scale):
        self.group, self.name = group, name
        self.ix, self.iy, self.ib, self.ir = links
        self.arm = arm  # roller centre relative to G in the body frame (central pose), m
        self.g0 = g0  # G in the pendulum frame, central pose, m
        self.centre = centre  # slot centre (A0 or B0), m
        self.lk = group.geometry.link_length
        e0 = (a_central[0] - centre[0], a_central[1] - centre[1])
        norm = math.hypot(*e0)
        self.e0 = (e0[0] / norm, e0[1] / norm)  # central direction from the slot centre
        self.phi_lo, self.phi_hi = phi_lo, phi_hi
        self.scale = scale
        self.anchor = None

    # geometry common to kernels (backend expressions)
    def _geometry(self, xm, q, q_t):
        x, y, gam = q[self.ix], q[self.iy], q[self.ib]
        xd, yd, gd = q_t[self.ix], q_t[self.iy], q_t[self.ib]
        cg, sg = xm.cos(gam), xm.sin(gam)
        ax, ay = self.arm
        rx, ry = cg * ax - sg * ay, sg * ax + cg * ay  # rotated arm
        cx, cy = self.g0[0] + x + rx, self.g0[1] + y + ry  # roller centre
        vx, vy = xd - gd * ry, yd + gd * rx  # its velocity
        dx, dy = cx - self.centre[0], cy - self.centre[1]
        dist = xm.sqrt(dx * dx + dy * dy)
        nx, ny = dx / dist, dy / dist
        omega = gd + q_t[self.ir]  # roller spin relative to the rotor
        return dict(x=x, y=y, gam=gam, cx=cx, cy=cy, vx=vx, vy=vy, dist=dist, nx=nx, ny=ny, omega=omega, rx=rx, ry=ry)

    def polar_angle(self, xm, geo):
        """Polar angle of the roller centre about the slot centre from the central direction."""
        e0x, e0y = self.e0
        return xm.atan2(e0x * geo["ny"] - e0y * geo["nx"], e0x * geo["nx"] + e0y * geo["ny"])

    def polar_angle_kernel(self, xm, t, q, q_t):
        return self.polar_angle(xm, self._geometry(xm, q, q_t))

    def register(self, tree: TreeSystem) -> None:
        group = self.group
        fp = group.friction
        width = fp.max_stiction_deformation
        r = group.roller_radius

        def sigma_float(q):
            x, y, gam, psi = q[self.ix], q[self.iy], q[self.ib], q[self.ir]
            cg, sg = math.cos(gam), math.sin(gam)
            ax, ay = self.arm
            cx = self.g0[0] + x + cg * ax - sg * ay - self.centre[0]
            cy = self.g0[1] + y + sg * ax + cg * ay - self.centre[1]
            e0x, e0y = self.e0
            phi = math.atan2(e0x * cy - e0y * cx, e0x * cx + e0y * cy)
            return self.lk * phi + r * (gam + psi)

        def update(q, q_t, anchor):
            s = sigma_float(q)
            return min(max(anchor, s - width), s + width)

        initial = sigma_float([link.q0 for link in tree.links])
        self.anchor = tree.add_state(DiscreteState(f"{self.name}.stiction_anchor", initial, update))
        tree.add_force(self.forces)
        for key in ("penetration", "inner_penetration", "cap_penetration", "normal_force", "slip_velocity"):
            tree.diagnostics[f"{self.name}.{key}"] = (lambda xm, t, q, q_t, key=key: self.quantities(xm, q, q_t)[key])
        tree.groups.setdefault("rollers", []).append(self.name)
        bound = group.max_penetration
        for key, what in (("penetration", "outer edge"), ("inner_penetration", "inner edge"), ("cap_penetration", "slot end")):
            tree.checks.append((
                f"{self.name}: penetration {{value:.3g}} m into the {what} beyond max_penetration = {bound:g} m "
                f"at t = {{time:.6g}} s (roller leaving its slot, or contact too soft)",
                (lambda xm, t, q, q_t, key=key: self.quantities(xm, q, q_t)[key] - bound),
            ))

    def quantities(self, xm, q, q_t):
        """Penetrations (m), outer normal force (N, per real roller), slip velocity (m/s)."""
        geo = self._geometry(xm, q, q_t)
        r, clr = self.group.roller_radius, self.group.slot_clearance
        pen = geo["dist"] - self.lk
        inner = (self.lk - clr) - geo["dist"]
        ddot = geo["nx"] * geo["vx"] + geo["ny"] * geo["vy"]
        tx, ty = -geo["ny"], geo["nx"]
        slip = geo["vx"] * tx + geo["vy"] * ty + r * geo["omega"]
        cap = self._cap(xm, geo)[0]
        return {
            "penetration": pen,
            "inner_penetration": inner,
            "cap_penetration": cap,
            "normal_force": normal_force(xm, pen, ddot, self.group.contact),
            "slip_velocity": slip,
        }

    def _cap(self, xm, geo):
        """Penetration into the nearer end cap (<= 0 when inside the travel) and its normal."""
        clr = self.group.slot_clearance
        phi = self.polar_angle(xm, geo)
        radius = self.lk - 0.5 * clr  # slot mid-line
        e0x, e0y = self.e0
        out = []
        for end in (self.phi_lo, self.phi_hi):
            ce, se = math.cos(end), math.sin(end)
            ux, uy = ce * e0x - se * e0y, se * e0x + ce * e0y
            kx, ky = self.centre[0] + radius * ux, self.centre[1] + radius * uy
            wx, wy = geo["cx"] - kx, geo["cy"] - ky
            dist = xm.sqrt(wx * wx + wy * wy + 1e-30)
            out.append((dist - 0.5 * clr, wx / dist, wy / dist))
        lo, hi = out
        beyond_lo = phi < self.phi_lo
        beyond_hi = phi > self.phi_hi
        pen = xm.where(beyond_hi, hi[0], xm.where(beyond_lo, lo[0], xm.real(-1.0)))
        nx = xm.where(beyond_hi, hi[1], lo[1])
        ny = xm.where(beyond_hi, hi[2], lo[2])
        return pen, nx, ny

    def forces(self, xm, t, q, q_t):
        group = self.group
        geo = self._geometry(xm, q, q_t)
        r, clr = group.roller_radius, group.slot_clearance
        nx, ny = geo["nx"], geo["ny"]
        tx, ty = -ny, nx
        vt = geo["vx"] * tx + geo["vy"] * ty
        ddot = nx * geo["vx"] + ny * geo["vy"]
        s = self.scale
        # outer edge: push toward the slot centre; stick-slip friction at P = c + r n
        fo = normal_force(xm, geo["dist"] - self.lk, ddot, group.contact)
        slip_o = vt + r * geo["omega"]
        phi = self.polar_angle(xm, geo)
        sigma = self.lk * phi + r * (geo["gam"] + q[self.ir])
        width = group.friction.max_stiction_deformation
        creep = xm.minimum(xm.maximum(sigma - self.anchor.current, xm.real(-width)), xm.real(width))
        ft_o = friction_force(xm, slip_o, creep, fo, group.friction)
        # inner edge: push away from the centre; regularised Coulomb friction at P = c - r n
        fi = normal_force(xm, (self.lk - clr) - geo["dist"], -ddot, group.contact)
        slip_i = vt - r * geo["omega"]
        ft_i = coulomb_force(xm, slip_i, fi, group.friction.dynamic, group.friction.transition_velocity)
        # end caps: along the cap normal, no friction
        cap_pen, cnx, cny = self._cap(xm, geo)
        fc = normal_force(xm, cap_pen, xm.real(0.0), group.contact)
        # resultant on the roller (through its centre) and its moment about the centre
        fx = -fo * nx + ft_o * tx + fi * nx + ft_i * tx - fc * cnx
        fy = -fo * ny + ft_o * ty + fi * ny + ft_i * ty - fc * cny
        moment_c = r * (ft_o - ft_i)  # (P - c) x F: +r n x t = +r, -r n x t = -r
        # generalised forces: prismatic x, y take the force, the body's revolute the moment about
        # G of the force at the roller centre plus the roller moment, the roller its moment
        mx = geo["rx"] * fy - geo["ry"] * fx + moment_c
        return [(self.ix, s * fx), (self.iy, s * fy), (self.ib, s * mx), (self.ir, s * moment_c)]

