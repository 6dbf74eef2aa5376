"""Constructive roller-in-slot pendulum (CS-CPVA), paper §2.2 and docs/theory.md §4.

Each link of the trapezoidal four-bar is replaced by a roller (radius r, mass m_r, inertia
I_r) joined to the pendulum body at A (or B) by an ideal revolute joint, rolling in a kidney
slot of the rotor whose centre path is the joint's circle (radius l' about A0 or B0). Rollers
bear on the slot's outer edge (radius l' + r); the inner edge (l' - r - clearance) and the
end caps (semicircles of radius r + clearance/2 on the slot's mid-line at the end angles,
:func:`cpva_mbs.design.slots.synthesize_slot`) bound the travel. Only contact and friction
hold the pendulum.

Formulation (docs/dev/roller-slot-study.md, measured against the alternatives): per pendulum
two polar chains in the rotor's kinematic tree --

* rotor -> revolute at A0 (phi_A) -> prismatic along the link (rho_A = |c_A - A0|) ->
  {roller A (spin psi_A), body (rotation b, centre of mass at G)};
* rotor -> revolute at B0 (phi_B) -> prismatic (rho_B) -> roller B (spin psi_B);
* an ideal pin (``ObjectJointGeneric``, x and y) joins the body's point B to roller B's centre
  (the loop of the four-bar), so the model needs the implicit generalized-alpha solver.

Every contact quantity is then a single coordinate: outer penetration rho - l', inner
penetration (l' - clearance) - rho, slip at the outer contact v = rho phi' + r (phi' + psi'),
and the generalised forces Q_rho = -F_n, Q_phi = (rho + r) F_t, Q_psi = r F_t (virtual power
of the contact force at the contact point; the reaction on the rotor is internal to the
relative coordinates). Normal force: Choi law (:func:`cpva_mbs.contact.normal_force`);
outer-edge friction: the stick-slip law of :func:`cpva_mbs.contact.friction_force`, whose
creep is a play operator on the slip coordinate sigma = l' phi + r (phi + psi) (exact for
rho = l'; the ~1 um penetration makes it 4e-5 off) updated once per step; inner edge:
regularised Coulomb (mu_d); end caps: normal force only.

The rollers are pinned to the pendulum body (the paper's model); rolling in a second slot of
the pendulum (the real bifilar construction) is not modelled.

Identical pendula with identical initial states move identically (the rotor is their only
coupling), so by default a group is simulated as ONE representative pendulum whose masses,
inertias and contact forces are scaled by ``count``: exact for that synchronous motion and
``count`` times cheaper. ``simulate_each = true`` simulates every pendulum.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping

import numpy as np

from cpva_mbs.contact.curved_slot import cap_penetration
from cpva_mbs.contact.friction import FrictionParameters, coulomb_force, friction_force
from cpva_mbs.contact.normal import ContactParameters, normal_force
from cpva_mbs.contact.states import IMPACT, LIFTED, ROLLING, SLIDING
from cpva_mbs.design.trapezoidal import TrapezoidGeometry, pose, swing_limits
from cpva_mbs.core.errors import ModelError
from cpva_mbs.mechanics import (Channel, DiscreteState, InertiaPolynomials, Link, MomentPolynomials, PinJoint,
                                PoseBody, TreeSystem)
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign
from cpva_mbs.model.linear import LinearBody
from cpva_mbs.model.reader import Section
from cpva_mbs.model.labels import pendulum_label
from cpva_mbs.components.morphologies.base import AbsorberGroup, DesignSummary
from cpva_mbs.mechanics.shapes import Shape
from cpva_mbs.components.morphologies.slot_contact import (
    SLOT_CLEARANCE,
    RollingThenPenalty,
    check_contact_friction,
    contact_friction_tables,
    carrier_speed,
    first_rolling_violation,
    read_contact_friction,
    rolling_roller_signals,
)
from cpva_mbs.components.morphologies.trapezoidal import (
    FIT_FRACTION,
    FIT_LIMIT,
    TrapezoidalGroup,
    check_trapezoid_angles,
    stored_geometry,
    trapezoid_fields,
)
from cpva_mbs.core.options import CONTACT_MODELS

MAX_TUNING_ORDER = 20.0
"""Largest ``tuning_order`` a roller-slot group accepts."""



@dataclass(frozen=True)
class RollerSlotGroup(RollingThenPenalty, AbsorberGroup):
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
        Link rotation at which the slot ends (caps), rad; default 0.3 (within 0.8 x the
        four-bar's toggle limits).
    max_penetration : float
        A penetration beyond this fails the run (roller through an edge), m.
    simulate_each : bool
        Simulate every pendulum instead of one representative (see module docstring).
    angle_offset, initial_swing : float
        rad.
    contact_model : str
        ``"auto"`` (default), ``"rolling"``, ``"events"`` or ``"penalty"`` (:attr:`CONTACT_MODELS`).
    tuning_order : float or None
        The order the slot radius l' (``geometry.link_length``) was solved for with the rollers
        (a model file's ``tuning_order``); it also sets the target order of
        :meth:`design_for` and of the penalty model's step. None: l' as given.
    event_model : str
        The model ``"auto"`` hands over to while rolling fails: ``"events"`` (default) or the
        reference ``"penalty"``.
    """

    morphology: ClassVar[str] = "roller_slot"
    short_name: ClassVar[str | None] = "CS"
    limit_kind: ClassVar[str] = "slot_end"
    limit_name: ClassVar[str] = "slot end"
    linear_coordinate: ClassVar[str] = "rotation of the rollers' centre path (link A0A)"

    count: int
    geometry: TrapezoidGeometry
    roller_radius: float
    roller_mass: float
    roller_inertia: float
    slot_clearance: float = SLOT_CLEARANCE
    contact: ContactParameters = field(default_factory=ContactParameters.paper)
    friction: FrictionParameters = field(default_factory=FrictionParameters.paper)
    max_swing: float | None = None
    max_penetration: float = 1e-4
    simulate_each: bool = False
    angle_offset: float = 0.0
    initial_swing: float = 0.0
    contact_model: str = "auto"
    tuning_order: float | None = None
    event_model: str = "events"
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)

    EVENT_MODELS: ClassVar[tuple[str, ...]] = ("events", "penalty")
    """What ``"auto"`` may hand over to."""

    DERIVING_FIELDS: ClassVar[frozenset[str]] = frozenset({"tuning_order"})
    """Attributes that set others when a model file gives them (``tuning_order`` solves the
    slot radius): :func:`cpva_mbs.model.replace_path` changes them as the file would."""

    CONTACT_MODELS: ClassVar[tuple[str, ...]] = CONTACT_MODELS
    """``"rolling"``: ideal rolling, one coordinate per pendulum, contact forces recovered from
    the motion (:mod:`cpva_mbs.contact.rolling`); ``"events"``: the Choi normal contact with
    rollers switched between rolling, sliding and lifted at events (:mod:`cpva_mbs.contact.roller_events`,
    explicit RK44); ``"penalty"``: rollers held by penalty contact and stick-slip friction
    (three coordinates per roller, generalized-alpha; the reference); ``"auto"`` (default):
    rolling, handed over mid-run to :attr:`event_model` while a roller lifts off, slides or
    meets a slot end, and back (:mod:`cpva_mbs.run.handover`)."""

    def __post_init__(self) -> None:
        # the reader's checks, in its order and words (fields as the model file names them) ...
        assign(self, "count", checks.integer(self.count, "count", minimum=1))
        check_trapezoid_angles(self.geometry)
        radius = checks.number(self.roller_radius, "roller_radius", positive=True, unit="m")
        assign(self, "roller_radius", radius)
        assign(self, "roller_mass", checks.number(self.roller_mass, "roller_mass", positive=True, unit="kg"))
        assign(self, "roller_inertia", checks.number(self.roller_inertia, "roller_inertia", positive=True,
                                                     unit="kg m^2"))
        assign(self, "tuning_order", checks.optional_number(self.tuning_order, "tuning_order", positive=True,
                                                            maximum=MAX_TUNING_ORDER))
        checks.string(self.contact_model, "contact_model", choices=self.CONTACT_MODELS)
        checks.string(self.event_model, "event_model", choices=self.EVENT_MODELS)
        assign(self, "slot_clearance", checks.number(self.slot_clearance, "slot_clearance", nonnegative=True,
                                                     unit="m"))
        check_contact_friction(self.contact, self.friction)
        assign(self, "max_swing", checks.optional_number(self.max_swing, "max_swing", positive=True, unit="rad"))
        assign(self, "max_penetration", checks.number(self.max_penetration, "max_penetration", positive=True,
                                                      unit="m"))
        checks.boolean(self.simulate_each, "simulate_each")
        assign(self, "angle_offset", checks.number(self.angle_offset, "angle_offset_deg", unit="deg"))
        assign(self, "initial_swing", checks.number(self.initial_swing, "initial_swing", unit="rad"))
        # ... and the group's own (reported for the whole table, as the reader always has)
        g = self.geometry
        if not radius < g.link_length:
            raise ModelError(f"roller_radius: expected 0 < r < link_length = {g.link_length} m, got {radius}")
        if not self.slot_clearance < radius:
            raise ModelError(f"slot_clearance: expected 0 <= clearance < roller radius, got {self.slot_clearance}")

    # -- model file ----------------------------------------------------------------------
    @classmethod
    def from_section(cls, sec: Section) -> "RollerSlotGroup":
        # The body and four-bar fields are the trapezoidal ones: read them with its reader on
        # a copy without the roller fields, then the rest here.
        roller_keys = {
            "roller_radius", "roller_mass", "roller_inertia", "slot_clearance", "contact", "friction",
            "max_swing", "max_penetration", "simulate_each", "contact_model", "tuning_order", "event_model",
        }
        body_data = {k: v for k, v in sec.data.items() if k not in roller_keys | {"initial_swing"}}
        radius = sec.number("roller_radius", positive=True, unit="m")
        mass = sec.number("roller_mass", positive=True, unit="kg")
        inertia = sec.number("roller_inertia", 0.5 * mass * radius**2, positive=True, unit="kg m^2")
        target = sec.number("tuning_order", None, positive=True, maximum=MAX_TUNING_ORDER)
        if target is not None:
            # The slots are sized with their rollers: l' solves the complete pendulum's order
            # for the target, every other trapezoid field as given (mass_offset required).
            if sec.has("link_length"):
                raise sec.error("tuning_order", "give exactly one of 'link_length' (m) or 'tuning_order'")
            if not sec.has("mass_offset"):
                raise sec.error("mass_offset", "a roller_slot group with 'tuning_order' needs 'mass_offset' (m): "
                                               "only the slot path radius l' is solved for")
            body_data["tuning_order"] = target
        body = Section(body_data, sec.path, sec.source)
        t_group = TrapezoidalGroup.from_section(body)
        geometry = t_group.geometry
        if target is not None:
            from cpva_mbs.design.roller_tuning import link_length_for_order

            try:
                geometry = dataclasses.replace(geometry, link_length=link_length_for_order(target, geometry, radius, mass, inertia))
            except ValueError as exc:
                raise sec.error("tuning_order", str(exc)) from None
        contact_model = sec.string("contact_model", "auto", choices=cls.CONTACT_MODELS)
        event_model = sec.string("event_model", "events", choices=cls.EVENT_MODELS)
        clearance = sec.number("slot_clearance", SLOT_CLEARANCE, nonnegative=True, unit="m")
        contact, friction = read_contact_friction(sec)
        max_swing = sec.number("max_swing", None, positive=True, unit="rad")
        max_pen = sec.number("max_penetration", 1e-4, positive=True, unit="m")
        each = sec.boolean("simulate_each", False)
        swing0 = sec.number("initial_swing", 0.0, unit="rad")
        for key in body._used:
            sec._used.add(key)
        sec.done(extra_allowed=("morphology",))
        return sec.construct(cls, t_group.count, geometry, radius, mass, inertia, clearance, contact, friction,
                             max_swing, max_pen, each, t_group.angle_offset, swing0, contact_model, target,
                             event_model)

    # -- derived geometry ------------------------------------------------------------------
    DEFAULT_MAX_SWING = 0.3
    """Default slot travel, +-rad of link rotation: three times the paper cases' swing (about
    0.1 rad); the full four-bar range would make the two kidney slots of the convergent
    order-1 row cut into each other (design.slots)."""

    def swing_range(self) -> tuple[float, float]:
        """Link rotation range (rad) of the slots: +-max_swing (default
        :attr:`DEFAULT_MAX_SWING`), within 0.8 x the four-bar's toggle limits."""
        lo, hi = swing_limits(self.geometry)
        swing = self.max_swing if self.max_swing is not None else self.DEFAULT_MAX_SWING
        return max(-swing, 0.8 * lo), min(swing, 0.8 * hi)

    def swing_limit(self) -> float:
        """Link rotation at the nearer slot end, rad (:meth:`swing_range`): the end caps stop
        the rollers there."""
        lo, hi = self.swing_range()
        return min(-lo, hi)

    def swing_stops(self) -> tuple[float, float]:
        """The slot ends ``(lower, upper)``, rad of link rotation (:meth:`swing_range`): where
        roller A's centre reaches the centre of an end cap, the stops of the travel."""
        return self.swing_range()

    def central_pose(self):
        p = pose(self.geometry, 0.0)
        return p.A, p.B, p.G

    def ideal_rolling_inertia(self) -> InertiaPolynomials:
        """A, B, C of the equivalent one-degree-of-freedom mechanism: the T body plus rollers
        rolling without slip (translation of m_r at A and B, spin -(l'/r) x each link's rate;
        :func:`cpva_mbs.design.roller_tuning.rolling_inertia_functions`), fitted over the T
        pendulum's range (linear analysis, locked inertia)."""
        if "ideal" not in self._cache:
            lo, hi = swing_limits(self.geometry)
            self._cache["ideal"] = InertiaPolynomials.fit(
                self._rolling_functions(), max(FIT_FRACTION * lo, -FIT_LIMIT), min(FIT_FRACTION * hi, FIT_LIMIT))
        return self._cache["ideal"]

    def _rolling_functions(self):
        from cpva_mbs.design.roller_tuning import rolling_inertia_functions

        return rolling_inertia_functions(self.geometry, self.roller_radius, self.roller_mass, self.roller_inertia)

    ROLLING_MARGIN = 0.05
    """rad beyond the slot ends covered by the rolling model's fit, so that a swing reaching a
    slot end is reported as that (and handed over) rather than as leaving the fit."""

    def rolling_range(self) -> tuple[float, float]:
        """Swing range (rad of link A) of the rolling model's inertia fit: the slot ends plus
        :attr:`ROLLING_MARGIN`, within 0.85 x the four-bar's toggle limits."""
        lo, hi = self.swing_range()
        t_lo, t_hi = swing_limits(self.geometry)
        return max(lo - self.ROLLING_MARGIN, 0.85 * t_lo), min(hi + self.ROLLING_MARGIN, 0.85 * t_hi)

    def rolling_inertia(self) -> InertiaPolynomials:
        """A, B, C of the rolling pendulum over :meth:`rolling_range` (the simulated model)."""
        if "rolling" not in self._cache:
            self._cache["rolling"] = InertiaPolynomials.fit(self._rolling_functions(), *self.rolling_range())
        return self._cache["rolling"]

    def rolling_kinematics(self, beta):
        """Positions of G, A, B, the body rotation and link B's rotation with their first and
        second derivatives at swing ``beta`` (rad, array): a
        :class:`cpva_mbs.contact.rolling.RollingKinematics` (Chebyshev fits of the four-bar
        pose over :meth:`rolling_range`, error < 1e-11 m)."""
        from numpy.polynomial import Chebyshev

        from cpva_mbs.contact.rolling import RollingKinematics

        if "kinematics" not in self._cache:
            lo, hi = self.rolling_range()
            grid = np.cos(np.pi * (np.arange(61) + 0.5) / 61) * 0.5 * (hi - lo) + 0.5 * (hi + lo)
            p = pose(self.geometry, grid, strict=False)
            rows = [p.G[:, 0], p.G[:, 1], p.A[:, 0], p.A[:, 1], p.B[:, 0], p.B[:, 1], p.coupler_rotation, p.link_b_rotation]
            fits = [Chebyshev.fit(grid, row, 60, domain=[lo, hi]) for row in rows]
            self._cache["kinematics"] = [(f, f.deriv(), f.deriv(2)) for f in fits]
        fits = self._cache["kinematics"]
        beta = np.asarray(beta, float)
        vals = [tuple(f(beta) for f in triple) for triple in fits]

        def vec(k):
            return tuple(np.stack([vals[k][i], vals[k + 1][i]], axis=-1) for i in range(3))

        g = self.geometry
        return RollingKinematics(vec(0), vec(2), vec(4), vals[6], vals[7],
                                 np.array([-g.half_chord, g.chord_distance]), np.array([g.half_chord, g.chord_distance]))

    @classmethod
    def legend_order(cls, table: Mapping[str, Any]) -> float | None:
        """:meth:`predicted_linear_order` (rollers included) of the stored table: the model
        file's fields (``chord_angle_deg``, ...) or the older flat ``geometry.<field>`` keys with
        ``roller_radius``, ``roller_mass`` and ``roller_inertia``."""
        if "chord_angle_deg" in table:
            return float(cls.from_table(table).predicted_linear_order())
        geometry = stored_geometry(table)
        if geometry is None:
            return None
        from cpva_mbs.design.roller_tuning import rolling_linear_order

        return rolling_linear_order(geometry, float(table["roller_radius"]), float(table["roller_mass"]),
                                    float(table["roller_inertia"]))

    def four_bar_geometry(self) -> TrapezoidGeometry:
        return self.geometry

    def predicted_linear_order(self) -> float:
        """Linear order with rolling rollers (kinetic energy of roller translation and spin,
        centrifugal potential of the roller masses): sqrt(-A''(0)/(2 C(0)))
        (:func:`cpva_mbs.design.roller_tuning.rolling_linear_order`)."""
        if "order" not in self._cache:
            from cpva_mbs.design.roller_tuning import rolling_linear_order

            self._cache["order"] = rolling_linear_order(self.geometry, self.roller_radius, self.roller_mass,
                                                        self.roller_inertia)
        return self._cache["order"]

    @property
    def moving_mass(self) -> float:
        """Body and both rollers, kg (one pendulum)."""
        return self.geometry.mass + 2.0 * self.roller_mass

    def static_loads(self, speed: float) -> tuple[float, float]:
        """Static penetration (m) and normal force per roller (N) of a pendulum at rest in its
        central pose at rotor speed ``speed`` (rad/s): the two outer contacts, along the link
        directions, carry the centrifugal load of body and rollers (symmetric: equal forces)."""
        A, B, G = self.central_pose()
        g = self.geometry
        a0 = np.array([-g.half_chord, g.chord_distance])
        n_y = (A[1] - a0[1]) / g.link_length
        load_y = speed**2 * (g.mass * G[1] + self.roller_mass * (A[1] + B[1]))
        force = load_y / (2.0 * n_y)
        p = self.contact
        return float((force / p.stiffness) ** (1.0 / p.exponent)), float(force)

    # -- building ------------------------------------------------------------------------
    def build(self, tree: TreeSystem, mount: int, label: str) -> None:
        if self.contact_model == "auto":  # its first attempt; simulate() hands over if needed
            self.attempts()[0].build(tree, mount, label)
            return
        angles = self.pendulum_angles()
        if not self.simulate_each:
            angles = angles[:1]
            scale = float(self.count)
        else:
            scale = 1.0
        if self.contact_model == "rolling":
            for k, angle in enumerate(angles):
                self._build_rolling(tree, mount, pendulum_label(label, k), scale, angle)
            return
        delta0, _ = self.static_loads(carrier_speed(tree, mount))
        if self.contact_model == "events":
            for k, _angle in enumerate(angles):
                self.build_event_pendulum(tree, mount, pendulum_label(label, k), scale, delta0)
            return
        for k, angle in enumerate(angles):
            self._build_one(tree, mount, pendulum_label(label, k), angle, scale, delta0)

    # -- the contact-event model (cpva_mbs.contact.roller_events) ---------------------------

    def event_start(self, name: str, delta0: float) -> dict:
        """The penalty model's links of pendulum ``name`` at the start (both rollers pressed in
        by the static deflection ``delta0`` (m), at rest in the pose of ``initial_swing``): where
        the event model starts too."""
        p0 = pose(self.geometry, self.initial_swing)
        lk = self.geometry.link_length
        return {f"{name}.phiA": (float(self.initial_swing), 0.0), f"{name}.rhoA": (lk + delta0, 0.0),
                f"{name}.rollerA": (0.0, 0.0), f"{name}.body": (float(p0.coupler_rotation) - self.initial_swing, 0.0),
                f"{name}.phiB": (float(p0.link_b_rotation), 0.0), f"{name}.rhoB": (lk + delta0, 0.0),
                f"{name}.rollerB": (0.0, 0.0)}

    def outer_penetration(self, xm, j: int, x, y):
        """Roller ``j``'s (0: A, 1: B) penetration into its outer edge (m) with its centre at
        ``(x, y)`` (pendulum frame)."""
        cx, cy = self.slot_centres()[j]
        return xm.sqrt((x - cx) ** 2 + (y - cy) ** 2) - self.geometry.link_length

    def slip_coordinate(self, phi, psi):
        """A roller's slip coordinate l' phi + r (phi + psi) (m) at chain angle ``phi`` and spin
        ``psi`` relative to its link (rad): its rate is the slip while the roller rolls."""
        return self.geometry.link_length * phi + self.roller_radius * (phi + psi)

    def event_travel_bounds(self) -> tuple[float, float]:
        """The travel of link A's angle phi_A (rad): :meth:`swing_range`."""
        return self.swing_range()

    def event_swing_scale(self) -> float:
        """The swing per metre of roller A's centre along its slot at the central pose: 1/l' (rad/m)."""
        return 1.0 / self.geometry.link_length

    def event_parameters(self):
        """:func:`cpva_mbs.contact.roller_events.pendulum_parameters` of one pendulum."""
        from cpva_mbs.contact.roller_events import pendulum_parameters

        a0, b0, A, B, th_a, th_b = self._chain_geometry()
        _, _, G = self.central_pose()
        (lo, hi), (lo_b, hi_b) = self.slot_ranges()
        g = self.geometry
        return pendulum_parameters(
            body_mass=g.mass, body_inertia=g.inertia, roller_mass=self.roller_mass, roller_inertia=self.roller_inertia,
            roller_radius=self.roller_radius, link_length=g.link_length, clearance=self.slot_clearance, a0=a0, b0=b0,
            arm_b=B - A, arm_g=G - A, contact=self.contact, friction=self.friction,
            cap_angles_a=(th_a + lo, th_a + hi), cap_angles_b=(th_b + lo_b, th_b + hi_b),
            baumgarte=self.BAUMGARTE_RATE)

    EVENT_KIND = 0
    """Circular slots (:data:`cpva_mbs.contact.roller_events.CIRCULAR`)."""

    def _build_rolling(self, tree: TreeSystem, mount: int, name: str, scale: float, angle: float = 0.0) -> None:
        """One rolling pendulum (or a representative of ``scale`` synchronous ones) at angle
        ``angle`` (rad, rotor frame): a :class:`PoseBody` with the rolling inertia functions and
        its first mass moment ``S = m_G G + m_r (A + B)`` in the rotor frame (kg m: body and
        rollers at the poses of the inertia functions, what gravity acts through), its contact
        forces recovered from the motion after the run."""
        if "moment" not in self._cache:  # the pendulum frame's S(beta), fitted once per group
            g, m_r = self.geometry, self.roller_mass

            def moment(beta):
                p = pose(g, beta, strict=False)
                return np.moveaxis(g.mass * p.G + m_r * (p.A + p.B), -1, 0)

            self._cache["moment"] = MomentPolynomials.fit(moment, *self.rolling_range())
        local = self._cache["moment"]
        ca, sa = math.cos(angle), math.sin(angle)
        width = max(len(row) for row in local.coefficients)
        sx, sy = (np.pad(np.asarray(row, float), (0, width - len(row))) for row in local.coefficients)
        first_moment = MomentPolynomials(local.lo, local.hi, (tuple((scale * (ca * sx - sa * sy)).tolist()),
                                                              tuple((scale * (sa * sx + ca * sy)).tolist())),
                                         local.max_error)
        base = self.rolling_inertia()
        inertia = InertiaPolynomials(base.lo, base.hi, tuple(tuple(scale * c for c in row) for row in base.coefficients),
                                     base.max_error)
        index = tree.add_link(Link(name=name, parent=mount, joint="revolute_z", joint_position=(0.0, 0.0), mass=0.0,
                                   com=(0.0, 0.0), inertia=0.0, q0=self.initial_swing))
        carrier = tree.channels["rotor"].terms
        beyond = {"kind": "rolling", "pendulum": name, "roller": "A", "condition": "slot_travel",
                  "message": (f"{name}: roller A passes its slot end (swing {{value:.4g}} rad beyond the slot's "
                              f"+-{self.swing_range()[1]:.4g} rad) at t = {{time:.6g}} s: ideal rolling does not hold "
                              "(contact_model = 'auto', 'events' or 'penalty' simulates it)")}
        tree.add_body(PoseBody(name, carrier, index, inertia, (base.lo, base.hi), beyond, first_moment=first_moment))
        tree.add_channel(name, Channel(((index, 1.0),)), role="swing")
        _RollingContact(self, name, index, carrier, angle, tree.gravity).register(tree)

    def _build_one(self, tree: TreeSystem, mount: int, name: str, angle: float, scale: float, delta0: float) -> None:
        g = self.geometry
        A, B, G = self.central_pose()
        a0 = np.array([-g.half_chord, g.chord_distance])
        b0 = np.array([g.half_chord, g.chord_distance])
        theta_a = math.atan2(*(A - a0)[::-1])
        theta_b = math.atan2(*(B - b0)[::-1])
        ca, sa = math.cos(angle), math.sin(angle)

        def rot(v):
            return (ca * v[0] - sa * v[1], sa * v[0] + ca * v[1])

        # initial pose on the four-bar path at link rotation initial_swing
        p0 = pose(g, self.initial_swing)
        phi_a0 = float(self.initial_swing)
        phi_b0 = float(p0.link_b_rotation)
        body0 = float(p0.coupler_rotation) - phi_a0
        rho0 = g.link_length + delta0
        s = scale
        ipa = tree.add_link(Link(f"{name}.phiA", mount, "revolute_z", rot(a0), 0.0, (0.0, 0.0), 0.0,
                                 q0=phi_a0, joint_rotation=angle + theta_a))
        ira = tree.add_link(Link(f"{name}.rhoA", ipa, "prismatic_x", (0.0, 0.0), 0.0, (0.0, 0.0), 0.0, q0=rho0))
        isa = tree.add_link(Link(f"{name}.rollerA", ira, "revolute_z", (0.0, 0.0), s * self.roller_mass, (0.0, 0.0),
                                 s * self.roller_inertia))
        ib = tree.add_link(Link(f"{name}.body", ira, "revolute_z", (0.0, 0.0), s * g.mass, tuple(G - A), s * g.inertia,
                                q0=body0, joint_rotation=-theta_a))
        ipb = tree.add_link(Link(f"{name}.phiB", mount, "revolute_z", rot(b0), 0.0, (0.0, 0.0), 0.0,
                                 q0=phi_b0, joint_rotation=angle + theta_b))
        irb = tree.add_link(Link(f"{name}.rhoB", ipb, "prismatic_x", (0.0, 0.0), 0.0, (0.0, 0.0), 0.0, q0=rho0))
        isb = tree.add_link(Link(f"{name}.rollerB", irb, "revolute_z", (0.0, 0.0), s * self.roller_mass, (0.0, 0.0),
                                 s * self.roller_inertia))
        tree.pins.append(PinJoint(ib, tuple(B - A), irb, (0.0, 0.0)))
        (lo, hi), (lo_b, hi_b) = self.slot_ranges()
        contacts = [
            _RollerContact(self, f"{name}.A", ipa, ira, isa, scale, lo, hi),
            _RollerContact(self, f"{name}.B", ipb, irb, isb, scale, lo_b, hi_b),
        ]
        for contact in contacts:
            contact.register(tree)
        # the swing: rotation of link A0A (the trapezoidal pendulum's swing coordinate)
        tree.add_channel(name, Channel(((ipa, 1.0),)), role="swing")

    # -- hand-over between the rolling and the penalty model (contact_model = "auto") -------
    def _chain_geometry(self):
        """Slot centres A0, B0, the central-pose points A, B and the polar chains' joint
        rotations theta_A, theta_B (pendulum frame, m and rad), as :meth:`_build_one` uses them."""
        if "chains" not in self._cache:  # the hand-back monitor asks for it every few steps
            g = self.geometry
            A, B, _ = self.central_pose()
            a0 = np.array([-g.half_chord, g.chord_distance])
            b0 = np.array([g.half_chord, g.chord_distance])
            self._cache["chains"] = (a0, b0, A, B, math.atan2(*(A - a0)[::-1]), math.atan2(*(B - b0)[::-1]))
        return self._cache["chains"]

    def close_loop(self, phi_a: float, rho_a: float, rho_b: float, phi_a_t: float = 0.0, rho_a_t: float = 0.0,
                   rho_b_t: float = 0.0) -> tuple[float, float, float, float]:
        """The penalty chains' body rotation b and link-B angle phi_B (rad) that close the pin
        at B exactly for link-A angle ``phi_a`` (rad) and roller-centre radii ``rho_a``,
        ``rho_b`` (m), and their rates (rad/s) from the given rates: ``(b, phi_b, b_t,
        phi_b_t)``. Newton from the rigid four-bar's pose (residual < 1e-14 m)."""
        a0, b0, A, B, th_a, th_b = self._chain_geometry()
        arm = B - A

        def turn(v):
            return np.array([-v[1], v[0]])

        def rot(a, v):
            c, s_ = math.cos(a), math.sin(a)
            return np.array([c * v[0] - s_ * v[1], s_ * v[0] + c * v[1]])

        p = pose(self.geometry, phi_a, strict=False)
        b, phi_b = float(p.coupler_rotation) - phi_a, float(p.link_b_rotation)
        u_a = np.array([math.cos(th_a + phi_a), math.sin(th_a + phi_a)])
        for _ in range(20):
            u_b = np.array([math.cos(th_b + phi_b), math.sin(th_b + phi_b)])
            arm_now = rot(phi_a + b, arm)
            residual = a0 + rho_a * u_a + arm_now - b0 - rho_b * u_b
            jac = np.column_stack([turn(arm_now), -rho_b * turn(u_b)])
            db, dphi = np.linalg.solve(jac, -residual)
            b, phi_b = b + db, phi_b + dphi
            if abs(db) + abs(dphi) < 1e-15:
                break
        u_b = np.array([math.cos(th_b + phi_b), math.sin(th_b + phi_b)])
        arm_now = rot(phi_a + b, arm)
        jac = np.column_stack([turn(arm_now), -rho_b * turn(u_b)])
        rhs = -(rho_a_t * u_a + rho_a * phi_a_t * turn(u_a) + phi_a_t * turn(arm_now) - rho_b_t * u_b)
        b_t, phi_b_t = np.linalg.solve(jac, rhs)
        return float(b), float(phi_b), float(b_t), float(phi_b_t)

    def to_penalty_state(self, name: str, swing: float, swing_rate: float, signals: dict, memo: dict):
        """State of the penalty model of pendulum ``name`` continuing a rolling one at swing
        ``swing`` (rad) and ``swing_rate`` (rad/s): each roller pressed into its outer edge by
        the static deflection of its recovered normal force ``signals["<name>.X.normal_force"]``
        (N), rolling (zero slip), its stiction creep set so that the friction law carries the
        recovered tangential force, the pin at B closed exactly (:meth:`close_loop`).
        ``memo["<name>.X.sigma"]`` (m) is each roller's slip coordinate (default 0).
        Returns ``({link name: (q, v)}, {state name: value})``."""
        p, r = self.contact, self.roller_radius
        rho = {}
        for x in "AB":
            force = max(float(signals[f"{name}.{x}.normal_force"]), 0.0)
            rho[x] = self.geometry.link_length + (force / p.stiffness) ** (1.0 / p.exponent)
        b, phi_b, b_t, phi_b_t = self.close_loop(swing, rho["A"], rho["B"], swing_rate)
        links, states = {}, {}
        for x, phi, phi_t in (("A", swing, swing_rate), ("B", phi_b, phi_b_t)):
            sigma = float(memo.get(f"{name}.{x}.sigma", 0.0))
            lk = self.geometry.link_length
            links[f"{name}.phi{x}"] = (phi, phi_t)
            links[f"{name}.rho{x}"] = (rho[x], 0.0)
            links[f"{name}.roller{x}"] = ((sigma - lk * phi) / r - phi, -(rho[x] + r) * phi_t / r)
            states[f"{name}.{x}.stiction_anchor"] = sigma - self.creep_for(signals[f"{name}.{x}.tangential_force"],
                                                                            signals[f"{name}.{x}.normal_force"])
        links[f"{name}.body"] = (b, b_t)
        return links, states

    def to_rolling_state(self, name: str, links: dict, states: dict):
        """State of the rolling model of pendulum ``name`` continuing a penalty one
        (``links``: every penalty link's ``(q, v)``): the swing and its rate are link A's.
        Returns ``({link name: (q, v)}, memo)``; ``memo`` keeps each roller's slip coordinate
        for :meth:`expand_rolling` and the next :meth:`to_penalty_state`."""
        r, lk = self.roller_radius, self.geometry.link_length
        memo = {}
        for x in "AB":
            phi, psi = links[f"{name}.phi{x}"][0], links[f"{name}.roller{x}"][0]
            memo[f"{name}.{x}.sigma"] = lk * phi + r * (phi + psi)
        return {name: links[f"{name}.phiA"]}, memo

    def expand_rolling(self, name: str, swing, swing_t, swing_tt, signals: dict, memo: dict):
        """The penalty model's coordinates (and stiction anchors) along a rolling history of
        pendulum ``name`` (arrays: swing rad, rad/s, rad/s^2; ``signals``: the recovered
        forces), for one result in the penalty model's layout: link B and the body on the
        rigid four-bar, each roller at the static deflection of its force, rolling, its
        anchor carrying the recovered friction force. Returns
        ``({link name: (q, q_t, q_tt)}, {state name: array})``."""
        p, r, lk = self.contact, self.roller_radius, self.geometry.link_length
        kin = self.rolling_kinematics(swing)
        coupler, d_coupler, dd_coupler = kin.body_rotation
        phb, d_phb, dd_phb = kin.link_b_rotation
        zero = np.zeros_like(swing)
        rates = {"A": (swing, swing_t, swing_tt),
                 "B": (phb, d_phb * swing_t, dd_phb * swing_t**2 + d_phb * swing_tt)}
        links, states = {}, {}
        for x in "AB":
            phi, phi_t, phi_tt = rates[x]
            force = np.maximum(np.asarray(signals[f"{name}.{x}.normal_force"], float), 0.0)
            rho = lk + (force / p.stiffness) ** (1.0 / p.exponent)
            sigma = float(memo.get(f"{name}.{x}.sigma", 0.0))
            links[f"{name}.phi{x}"] = (phi, phi_t, phi_tt)
            links[f"{name}.rho{x}"] = (rho, zero, zero)
            links[f"{name}.roller{x}"] = ((sigma - lk * phi) / r - phi, -(rho + r) * phi_t / r, -(rho + r) * phi_tt / r)
            creep = np.array([self.creep_for(ft, fn) for ft, fn in zip(signals[f"{name}.{x}.tangential_force"], force)])
            states[f"{name}.{x}.stiction_anchor"] = sigma - creep
        links[f"{name}.body"] = (coupler - swing, (d_coupler - 1.0) * swing_t,
                                 dd_coupler * swing_t**2 + (d_coupler - 1.0) * swing_tt)
        return links, states

    def hertz_contact(self, roller_length: float, speed: float, *, E: float = 210e9, nu: float = 0.3):
        """Contact law fitted to Hertz line contact (paper §2.2.2): the roller (diameter 2r)
        in the slot's outer edge (a groove of diameter 2(l' + r)), contact length
        ``roller_length`` (m), same material (E Pa, nu), fitted at twice the static load at
        rotor speed ``speed`` (rad/s). Returns ``(ContactParameters, HertzFit)``; the damping
        terms are kept from this group's contact law."""
        from cpva_mbs.contact.hertz import fit_hertz_contact

        _, load = self.static_loads(speed)
        fit = fit_hertz_contact(2.0 * (self.geometry.link_length + self.roller_radius), 2.0 * self.roller_radius,
                                roller_length, E, nu, static_load=load)
        p = self.contact
        return fit.contact_parameters(p.damping, p.damping_exponent, p.indentation_exponent), fit

    def slot_ranges(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """End angles (rad, rotation of each link from the central pose) of slots A and B:
        A from :meth:`swing_range`, B where link B is when link A is at those ends."""
        lo, hi = self.swing_range()
        ends_b = pose(self.geometry, np.array([lo, hi]), strict=False).link_b_rotation
        return (lo, hi), (float(np.nanmin(ends_b)), float(np.nanmax(ends_b)))

    def cut_slots(self):
        """The slots cut into the carrier (:meth:`slots`)."""
        return self.slots()

    def slots(self):
        """The two slots (pendulum frame) as :class:`cpva_mbs.design.slots.Slot`, with exactly
        the end angles the simulation uses; for export (CSV/SVG/DXF) and plots."""
        from cpva_mbs.design.slots import CircularPath, synthesize_slot

        g = self.geometry
        A, B, _ = self.central_pose()
        out = []
        for tag, centre, point, (lo, hi) in zip("AB", ((-g.half_chord, g.chord_distance), (g.half_chord, g.chord_distance)),
                                               (A, B), self.slot_ranges()):
            angle0 = math.atan2(point[1] - centre[1], point[0] - centre[0])
            path = CircularPath(centre, g.link_length, angle0, (lo - 0.1, hi + 0.1))
            out.append(synthesize_slot(path, self.roller_radius, self.slot_clearance, lo, hi, name=f"slot {tag}"))
        return tuple(out)

    def slot_shapes(self) -> list[Shape]:
        """The fixed part of one pendulum's drawing in its own frame (radial line +y, m): each
        slot's outline (edges and end caps, :meth:`slots`, tag ``"slot A"``/``"slot B"``), its
        roller-centre path (the joint circle about A0 or B0 between the end angles) and its end
        caps as the stops of the travel (computed once per group)."""
        if "slot_shapes" not in self._cache:
            self._cache["slot_shapes"] = self.slot_outline_shapes(self.slots())
        return self._cache["slot_shapes"]

    def roller_centres(self, swing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Roller centres A, B and the body's centre of mass G (m, pendulum frame) at swing
        ``swing`` (rad, link A's rotation): the rolling model's kinematics
        (:meth:`rolling_kinematics`) over its :meth:`rolling_range`, the exact four-bar pose
        (:func:`cpva_mbs.design.trapezoidal.pose`) beyond it.

        Raises
        ------
        ValueError
            ``swing`` beyond the four-bar's range (its first toggles,
            :func:`cpva_mbs.design.trapezoidal.swing_limits`).
        """
        lo, hi = self.rolling_range()
        if lo <= swing <= hi:
            kin = self.rolling_kinematics(float(swing))
            return kin.A[0], kin.B[0], kin.G[0]
        lo, hi = swing_limits(self.geometry)
        if not lo <= swing <= hi:
            raise ValueError(f"swing: expected a link rotation within the four-bar's range [{lo:.6g}, {hi:.6g}] rad "
                             f"(its first toggles), got {swing!r}")
        p = pose(self.geometry, float(swing))
        return p.A, p.B, p.G

    def mechanism_shapes(self, swing: float, pendulum: int, label: str) -> list[Shape]:
        """Pendulum ``pendulum`` at swing ``swing`` (rad, link A's rotation) placed at its angular
        position (rotor frame, m): the two kidney slots with their end caps (stops) and centre
        paths (:meth:`slot_shapes`), the rollers (tags ``f"{label}.{pendulum}.A"``, ``".B"``,
        the prefix of their signals) centred on the paths (:meth:`roller_centres`), the body (a
        plate on the pins A, B with centroid G) and its pins."""
        beta = self.check_pose(swing, pendulum)
        a, b, g = self.roller_centres(beta)
        return self.roller_pendulum_shapes(a, b, g, pendulum_label(label, pendulum), pendulum)

    # -- interface -------------------------------------------------------------------------
    def t_group(self) -> TrapezoidalGroup:
        return TrapezoidalGroup(self.count, self.geometry, 0.0, 0.0, self.angle_offset, 0.0)

    def solved_length(self) -> tuple[str, float]:
        """The links' ``link_length`` (m) that ``tuning_order`` gives."""
        return "link_length", float(self.geometry.link_length)

    def locked_inertia(self) -> float:
        a, _, _ = self.ideal_rolling_inertia().values(0.0)
        return self.count * a

    def linear_model(self):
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
                "contact_model": self.contact_model,
                "tuning_order": self.tuning_order,
                "roller_radius": self.roller_radius,
                "roller_mass": self.roller_mass,
                "roller_inertia": self.roller_inertia,
                "slot_swing_range_rad": list(self.swing_range()),
            },
        )

    def design_for(self, excitation_orders=()) -> DesignSummary:
        """:meth:`design` plus, when a target order is known (``tuning_order``, else the
        excitation order nearest to the linear order): ``target_order``, ``order_error``
        (n/target - 1) and ``link_length_for_target``, the slot path radius l' (m) that gives
        the complete pendulum, rollers included, the target order."""
        out = self.design()
        target = self.target_order(excitation_orders)
        if target is None:
            return out
        from cpva_mbs.design.roller_tuning import link_length_for_order

        extra = dict(out.extra, target_order=target, order_error=out.linear_order / target - 1.0)
        try:
            extra["link_length_for_target"] = link_length_for_order(target, self.geometry, self.roller_radius,
                                                                    self.roller_mass, self.roller_inertia)
        except ValueError as exc:
            extra["link_length_for_target"] = None
            extra["link_length_for_target_error"] = str(exc)
        return dataclasses.replace(out, extra=extra)

    def highest_frequency_order(self) -> float:
        return self.predicted_linear_order()

    def to_dict(self) -> dict:
        """The group's ``[[absorbers]]`` table: the trapezoid's fields (angles in degrees), with
        ``tuning_order`` instead of ``link_length`` when the slot radius is solved for it."""
        body = trapezoid_fields(self.geometry)
        if self.tuning_order is not None:
            del body["link_length"]
            body["tuning_order"] = self.tuning_order
        out = {"morphology": self.morphology, "count": self.count, **body,
               "roller_radius": self.roller_radius, "roller_mass": self.roller_mass,
               "roller_inertia": self.roller_inertia, "slot_clearance": self.slot_clearance,
               **contact_friction_tables(self.contact, self.friction),
               "max_swing": self.max_swing, "max_penetration": self.max_penetration,
               "simulate_each": self.simulate_each, "angle_offset_deg": checks.to_degrees(self.angle_offset),
               "initial_swing": self.initial_swing, "contact_model": self.contact_model}
        if self.event_model != "events":  # only when not the default: other files and hashes stay as they were
            out["event_model"] = self.event_model
        return {k: v for k, v in out.items() if v is not None}



class _RollerContact:
    """One roller in its slot, in the polar chain's coordinates (phi, rho, psi)."""

    def __init__(self, group: RollerSlotGroup, name: str, i_phi: int, i_rho: int, i_psi: int, scale: float,
                 phi_lo: float, phi_hi: float):
        self.group, self.name = group, name
        self.i_phi, self.i_rho, self.i_psi = i_phi, i_rho, i_psi
        self.scale = scale
        self.lk = group.geometry.link_length
        self.phi_lo, self.phi_hi = phi_lo, phi_hi
        self.anchor = None

    def sigma(self, phi, psi):
        """Slip coordinate of the outer contact, m."""
        return self.lk * phi + self.group.roller_radius * (phi + psi)

    def register(self, tree: TreeSystem) -> None:
        width = self.group.friction.max_stiction_deformation
        i_phi, i_psi = self.i_phi, self.i_psi

        def update(q, q_t, anchor):
            value = self.sigma(q[i_phi], q[i_psi])
            return min(max(anchor, value - width), value + width)

        initial = float(self.sigma(tree.links[i_phi].q0, tree.links[i_psi].q0))
        self.anchor = tree.add_state(DiscreteState(f"{self.name}.stiction_anchor", initial, update))
        tree.add_force(self.forces)
        # (q, q_t, signals) of the last evaluation, of the kinematic signals and of all: every
        # signal of one evaluation from one computation, the forces only when asked for
        last: list = [None, None]

        def signal(xm, t, q, q_t, key):
            tier = 0 if key in self.KINEMATIC else 1
            memo = last[tier]
            if memo is None or memo[0] is not q or memo[1] is not q_t:
                kin = last[0][2] if tier and last[0] is not None and last[0][0] is q and last[0][1] is q_t else None
                memo = last[tier] = (q, q_t, self.kinematics(xm, q, q_t) if tier == 0 else
                                     self.quantities(xm, q, q_t, kin))
                if tier:
                    last[0] = memo  # all signals hold the kinematic ones
            return memo[2][key]

        for key in self.DIAGNOSTICS:
            tree.diagnostics[f"{self.name}.{key}"] = lambda xm, t, q, q_t, key=key: signal(xm, t, q, q_t, key)
        tree.groups.setdefault("rollers", []).append(self.name)
        tree.handback.setdefault(self.name.rsplit(".", 1)[0], []).append(
            lambda xm, t, q, q_t: self.rolling_margin(xm, q, q_t))
        bound = self.group.max_penetration
        for key, what in (("penetration", "outer edge"), ("inner_penetration", "inner edge"), ("cap_penetration", "slot end")):
            tree.checks.append((
                f"{self.name}: penetration {{value:.3g}} m beyond max_penetration = {bound:g} m into the {what} "
                f"at t = {{time:.6g}} s (roller leaving its slot, or contact too soft)",
                lambda xm, t, q, q_t, key=key: self.penetration(xm, q, key) - bound,
            ))

    def _cap(self, xm, rho, phi, rho_t=None, phi_t=None):
        """:func:`cpva_mbs.contact.curved_slot.cap_penetration` of this slot: the caps'
        centres on the slot's mid-line (radius l' - clearance/2) at the end angles."""
        radius = self.lk - 0.5 * self.group.slot_clearance
        return cap_penetration(xm, rho, phi, ((self.phi_lo, radius), (self.phi_hi, radius)),
                               0.5 * self.group.slot_clearance, rho_t, phi_t)

    def penetration(self, xm, q, key: str):
        """One of the penetrations of :meth:`quantities` (m), without the rest: the engine's
        run-time checks evaluate it in Python every 10th step."""
        rho = q[self.i_rho]
        if key == "penetration":
            return rho - self.lk
        if key == "inner_penetration":
            return (self.lk - self.group.slot_clearance) - rho
        return self._cap(xm, rho, q[self.i_phi])[0]

    def outer(self, xm, q, q_t):
        """Outer-edge penetration (m), its rate (m/s) and the slip at the contact (m/s)."""
        rho, rho_t, phi_t = q[self.i_rho], q_t[self.i_rho], q_t[self.i_phi]
        return rho - self.lk, rho_t, rho * phi_t + self.group.roller_radius * (phi_t + q_t[self.i_psi])

    def inner(self, xm, q, q_t):
        """Inner-edge penetration, m."""
        return (self.lk - self.group.slot_clearance) - q[self.i_rho]

    def cap(self, xm, q, q_t):
        """End-cap penetration (m) and its rate (m/s)."""
        pen, _, _, rate = self._cap(xm, q[self.i_rho], q[self.i_phi], q_t[self.i_rho], q_t[self.i_phi])
        return pen, rate

    def on_edge(self, xm, q, value):
        """``value`` (an edge's force) within the travel, 0 beyond a slot end: there the end
        cap, which meets the edges tangentially at the end angle, is the boundary alone (both
        acting would double the normal force the moment a pressed roller passes the end)."""
        phi, zero = q[self.i_phi], xm.real(0.0)
        lo, hi = self.travel_bounds
        return xm.where(phi > hi, zero, xm.where(phi < lo, zero, value))

    @property
    def travel_bounds(self) -> tuple[float, float]:
        """The end angles of the travel (the chain's polar coordinate phi), rad."""
        return self.phi_lo, self.phi_hi

    def travel(self, xm, q):
        """Fraction of the way from the central pose to the nearer slot end (1 = at its end)."""
        phi = q[self.i_phi]
        return xm.where(phi >= 0.0, phi / self.phi_hi, phi / self.phi_lo)

    DIAGNOSTICS = ("penetration", "penetration_rate", "inner_penetration", "cap_penetration", "cap_penetration_rate",
                   "normal_force", "cap_force", "tangential_force", "friction_use", "slip_velocity", "slot_travel",
                   "stick", "contact_state")
    """The per-roller signals of :meth:`quantities`, stored as ``<roller>.<key>``."""

    KINEMATIC = ("penetration", "penetration_rate", "inner_penetration", "slip_velocity", "slot_travel", "stick")
    """The signals of :meth:`kinematics`: those of :data:`DIAGNOSTICS` that need no force."""

    def kinematics(self, xm, q, q_t):
        """The :data:`KINEMATIC` signals of :meth:`quantities` alone: outer and inner
        penetrations (m), the outer one's rate (m/s), outer slip (m/s), travel toward the
        nearer slot end (1 = at its end) and ``stick`` (1 while |slip| is below the friction
        law's transition velocity)."""
        pen, pen_rate, slip = self.outer(xm, q, q_t)
        stick = xm.abs(slip) < self.group.friction.transition_velocity
        return {"penetration": pen, "penetration_rate": pen_rate, "inner_penetration": self.inner(xm, q, q_t),
                "slip_velocity": slip, "slot_travel": self.travel(xm, q),
                "stick": xm.where(stick, xm.real(1.0), xm.real(0.0))}

    def quantities(self, xm, q, q_t, kinematic: dict | None = None):
        """Per real roller: penetrations (m) and their rates (m/s), outer and end-cap normal
        forces and the outer friction force (N), friction use |F_t|/(mu_s F_n), outer slip
        (m/s), travel toward the nearer slot end (1 = at its end), ``stick`` (1 while |slip|
        is below the friction law's transition velocity, where stiction acts) and
        ``contact_state`` (:data:`cpva_mbs.contact.states.CONTACT_STATES` codes: rolling,
        sliding, lifted off the outer edge, impact = in an end cap). ``kinematic``: this
        state's :meth:`kinematics`, when already computed."""
        g = self.group
        kin = self.kinematics(xm, q, q_t) if kinematic is None else kinematic
        pen, pen_rate, slip = kin["penetration"], kin["penetration_rate"], kin["slip_velocity"]
        fo = self.on_edge(xm, q, normal_force(xm, pen, pen_rate, g.contact))
        width = g.friction.max_stiction_deformation
        creep = xm.minimum(xm.maximum(self.sigma(q[self.i_phi], q[self.i_psi]) - self.anchor.current,
                                      xm.real(-width)), xm.real(width))
        ft = friction_force(xm, slip, creep, fo, g.friction)
        cap, cap_rate = self.cap(xm, q, q_t)
        fc = normal_force(xm, cap, cap_rate, g.contact)
        stick = xm.abs(slip) < g.friction.transition_velocity
        state = xm.where(cap > 0.0, xm.real(float(IMPACT)),
                         xm.where(pen <= 0.0, xm.real(float(LIFTED)), xm.where(stick, xm.real(float(ROLLING)),
                                                                               xm.real(float(SLIDING)))))
        return {
            **kin,
            "cap_penetration": cap,
            "cap_penetration_rate": cap_rate,
            "normal_force": fo,
            "cap_force": fc,
            "tangential_force": ft,
            "friction_use": xm.where(fo > 0.0, xm.abs(ft) / (g.friction.static * xm.maximum(fo, xm.real(1e-300))),
                                     xm.real(math.inf)),
            "contact_state": state,
        }

    def rolling_margin(self, xm, q, q_t) -> float:
        """> 0 when ideal rolling would hold for this roller with margin (on its outer edge,
        sticking at under half the transition velocity, friction use below
        ``HANDBACK_FRICTION_USE``, off the inner edge and clear of the end caps within
        ``HANDBACK_TRAVEL`` of the travel), else -1 (plain Python floats)."""
        g = self.group
        v = self.quantities(xm, q, q_t)
        ok = (v["penetration"] > 0.0 and v["inner_penetration"] < 0.0 and v["cap_penetration"] < 0.0
              and abs(v["slot_travel"]) < g.HANDBACK_TRAVEL and v["friction_use"] < g.HANDBACK_FRICTION_USE
              and abs(v["slip_velocity"]) < 0.5 * g.friction.transition_velocity)
        return 1.0 if ok else -1.0

    def forces(self, xm, t, q, q_t):
        g = self.group
        r, clr, s = g.roller_radius, g.slot_clearance, self.scale
        rho, phi, psi = q[self.i_rho], q[self.i_phi], q[self.i_psi]
        rho_t, phi_t = q_t[self.i_rho], q_t[self.i_phi]
        omega = phi_t + q_t[self.i_psi]
        # outer edge: normal force toward the slot centre, stick-slip friction
        fo = self.on_edge(xm, q, normal_force(xm, rho - self.lk, rho_t, g.contact))
        width = g.friction.max_stiction_deformation
        creep = xm.minimum(xm.maximum(self.sigma(phi, psi) - self.anchor.current, xm.real(-width)), xm.real(width))
        ft = friction_force(xm, rho * phi_t + r * omega, creep, fo, g.friction)
        # inner edge: normal force away from the centre, regularised Coulomb friction
        inner = (self.lk - clr) - rho
        fi = self.on_edge(xm, q, normal_force(xm, inner, -rho_t, g.contact))
        # Out of contact fi = 0 and so is the friction: where() skips evaluating it in the
        # recorded expression (Exudyn's IfThenElse is lazy; no subexpression sharing, so each
        # use costs a full evaluation). Same value (up to the sign of a zero) on every backend.
        fti = xm.where(fi > 0.0, coulomb_force(xm, rho * phi_t - r * omega, fi, g.friction.dynamic,
                                               g.friction.transition_velocity), xm.real(0.0))
        # end caps: pushed back toward the cap centre (only inside a cap: elsewhere fc = 0),
        # with the contact law's damping on the penetration rate (what makes an impact lose energy)
        cap, ur, up, cap_rate = self._cap(xm, rho, phi, rho_t, phi_t)
        fc = normal_force(xm, cap, cap_rate, g.contact)
        in_cap = cap > 0.0
        q_rho = -fo + fi - xm.where(in_cap, fc * ur, xm.real(0.0))
        q_phi = (rho + r) * ft + (rho - r) * fti - xm.where(in_cap, fc * up * rho, xm.real(0.0))
        q_psi = r * ft - r * fti
        return [(self.i_rho, s * q_rho), (self.i_phi, s * q_phi), (self.i_psi, s * q_psi)]


class _RollingContact:
    """The two rollers of one rolling pendulum: contact forces recovered from the motion
    (:func:`cpva_mbs.contact.rolling.rolling_contact_forces`, per real pendulum, with the
    field ``gravity`` (m/s^2, ground frame, or None) turned into the frame of the pendulum at
    ``angle`` (rad) on the carrier, :func:`cpva_mbs.contact.rolling.pendulum_frame_gravity`)
    and the conditions under which rolling holds."""

    CONDITIONS = (
        ("normal_force", "lifts off its slot edge (normal force {value:.4g} N <= 0)"),
        ("friction_use", "would slide (friction use |F_t|/(mu_s F_n) = {value:.4g} >= 1)"),
        ("slot_travel", "reaches its slot end (travel {value:.4g} of the way to the end cap)"),
    )

    def __init__(self, group: RollerSlotGroup, name: str, index: int, carrier, angle: float = 0.0,
                 gravity: tuple[float, float] | None = None):
        self.group, self.name, self.index, self.carrier = group, name, index, carrier
        self.angle, self.gravity = float(angle), gravity
        (self.lo_a, self.hi_a), (self.lo_b, self.hi_b) = group.slot_ranges()

    def register(self, tree: TreeSystem) -> None:
        tree.recoveries.append(self.recover)
        tree.motion_checks.append(self.check)
        for roller in "AB":
            tree.groups.setdefault("rollers", []).append(f"{self.name}.{roller}")

    @staticmethod
    def _travel(phi, lo, hi):
        """Fraction of the way from the central pose to the nearer slot end (1 = at the end)."""
        return np.where(phi >= 0.0, phi / hi, phi / lo)

    def recover(self, t, q, q_t, q_tt) -> dict:
        from cpva_mbs.contact.rolling import pendulum_frame_gravity, rolling_contact_forces

        g = self.group
        w = sum(c * q_t[i] for i, c in self.carrier)
        w_t = sum(c * q_tt[i] for i, c in self.carrier)
        beta, b_t, b_tt = q[self.index], q_t[self.index], q_tt[self.index]
        field = None
        if self.gravity is not None:
            field = pendulum_frame_gravity(self.gravity, sum(c * np.asarray(q[i], float) for i, c in self.carrier),
                                           self.angle)
        kin = g.rolling_kinematics(beta)
        geom = g.geometry
        f = rolling_contact_forces(kin, w, w_t, b_t, b_tt, body_mass=geom.mass, body_inertia=geom.inertia,
                                   roller_mass=g.roller_mass, roller_inertia=g.roller_inertia,
                                   roller_radius=g.roller_radius, link_length=geom.link_length, gravity=field)
        p, mu = g.contact, g.friction.static
        out = {f"{self.name}.moment_residual": f["moment_residual"]}
        travel = {"A": self._travel(beta, self.lo_a, self.hi_a), "B": self._travel(kin.link_b_rotation[0], self.lo_b, self.hi_b)}
        for roller in "AB":
            out.update(rolling_roller_signals(f"{self.name}.{roller}", f[f"normal_{roller}"],
                                              f[f"tangential_{roller}"], travel[roller], p, mu))
        return out

    def check(self, t, signals):
        return first_rolling_violation(self.name, t, signals, self.CONDITIONS)
