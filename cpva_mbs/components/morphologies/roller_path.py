"""Bifilar roller pendulum on a general centre path (Denman's family), ideal rolling.

The body (mass ``m_G``, inertia ``I_G`` about its centre of mass G) rides on two rollers (radius
``r``, mass ``m_r``, inertia ``I_r`` each) that roll without slip on the outer (load-bearing)
edges of two rotor slots. Both roller centres follow the SAME centre path, a member of Denman's
family ``rho^2 = rho0^2 - lambda^2 s^2`` (:class:`cpva_mbs.design.slots.DenmanPath`), shifted
by ``+-half_spacing`` across the pendulum's radial line: the body is in curvilinear translation
(it never rotates) and its one coordinate ``s`` is the arc length of the path from the vertex
(m; the group's swing, ``Result.swing``, is in m of arc length, not rad).

Kinetic energy ``1/2 A w^2 + B w s' + 1/2 C s'^2`` (w the rotor rate, primes d/ds), with ``p``
the mid-point of the roller centres on the path, ``P = p - d e_r`` the centre of mass
(``d = mass_offset`` toward the axis), ``p_k = p +- h e_t`` the roller centres:

* ``A = m_G |P|^2 + I_G + sum_k (m_r |p_k|^2 + I_r)``,
* ``B = m_G (P x P') + sum_k (m_r p_k x p_k' + I_r w_k)``,
* ``C = m_G + 2 m_r + I_r sum_k w_k^2``,

with ``w_k = -1/r`` the roller spin relative to the rotor per unit ``s``: a roller rolling on a
fixed curve turns, in that curve's frame, by its centre's arc length over its radius, whatever
the curvature (the ``-(1 + kappa r)/r`` sometimes quoted is the spin relative to the path's
normal, which rotates by ``kappa`` per unit ``s``). On a circle of radius ``l'`` this is the
``-(l'/r)`` per unit link rotation of :func:`cpva_mbs.design.roller_tuning.rolling_inertia_functions`.

Because the rollers' offsets ``+-h e_t`` cancel in ``|p + h e_t|^2 + |p - h e_t|^2`` and ``C``
is constant, ``A = M |p - d_eff e_r|^2 + const`` with ``M = m_G + 2 m_r`` and
``d_eff = m_G d / M``: the pendulum is a point mass on the path of the "effective centre"
``p - d_eff e_r`` (a Denman path whose vertex is at ``R_eff = R0 - d_eff``) with time scaled by
``sqrt(M/C)``. Hence

* linear order ``n^2 = (M/C) (R_eff/rho0 - 1)``; ``tuning_order`` solves ``R0`` for it;
* ``shape = "tautochrone"`` (or ``"epicycloid"``) takes ``lambda^2 = nu^2/(1 + nu^2)`` with
  ``nu^2 = R_eff/rho0 - 1``: the complete pendulum, rollers included, is then exactly
  tautochronic (docs/theory.md §2, :mod:`cpva_mbs.design.slots.denman`);
* the order against amplitude is ``sqrt(M/C)`` times
  :func:`cpva_mbs.design.path_order.path_order_vs_amplitude` of the effective centre.

Contact models (``contact_model``, the vocabulary of :mod:`cpva_mbs.components.morphologies.roller_slot`):

* ``"rolling"`` (default): the one-coordinate body above (:class:`PoseBody` with the fitted
  A, B, C) on the explicit default solver. Per roller the normal and tangential contact forces
  are recovered from the motion after the run (Newton-Euler on body and rollers,
  :mod:`cpva_mbs.contact.rolling_path`; N per real roller, the penalty model's signs) and
  stored as ``<pendulum>.A.normal_force``, ``tangential_force``, ``friction_use``,
  ``slot_travel`` (``|s|/max_travel``), ``penetration`` (the contact law's deflection under
  the recovered force), ``slip_velocity`` and ``contact_state`` (rolling), with
  ``<pendulum>.tangential_residual`` (N, the equation of motion left over: ~0) and
  ``<pendulum>.slot_travel``. Rolling holds while every normal force is > 0, every friction
  use |F_t|/(mu_s F_n) < 1 and ``|s| < max_travel``; the first sample that breaks one fails the
  run with condition ``"normal_force"``, ``"friction_use"`` or ``"slot_travel"``.
* ``"penalty"``: per roller the polar chain of the roller-slot model -- a revolute ``phi`` about
  that roller's vertex centre of curvature (the mid-point path's, ``c0 = (R0 - rho0) e_r``,
  shifted by ``+-h e_t``), a prismatic ``rho`` along the radius and the roller's spin ``psi`` --
  with the body on a revolute at roller A's centre and an ideal pin to roller B's centre
  (generalized-alpha). Each roller centre's slot edge is its path in polar form about that
  centre, ``R(phi)`` (the same function for both rollers: translated copies about translated
  centres), fitted with its arc length ``S(phi)`` as power series
  (:func:`cpva_mbs.contact.curved_slot.fit_polar_edge`, checked single-valued). Outer edge:
  penetration ``(rho - R) cos(delta)``, ``tan(delta) = R'/R``, Choi normal force and the
  stick-slip law on the slip at the contact point, its stiction anchor on
  ``sigma = S(phi) + r (phi + psi)``; inner edge ``slot_clearance`` inside (regularised Coulomb);
  circular end caps on the slot's mid-line at ``max_travel`` (:mod:`cpva_mbs.contact.curved_slot`).
  On a circle every term is the roller-slot model's. The swing channel is the linearised arc
  length ``rho0 phi_A`` (m; ``S(phi) - rho0 phi = O(phi^5)``: 3e-4 of a 20 mm swing on the
  shipped tautochrone, exact on a circle); the exact ``S(phi_A)`` is the diagnostic
  ``<pendulum>.arc_length``. Per roller ``<pendulum>.A.penetration``, ``inner_penetration``,
  ``cap_penetration``, ``normal_force`` (N per real roller), ``slip_velocity`` and ``stick``
  as roller_slot's; a penetration beyond ``max_penetration`` fails the run. The default step
  keeps generalized-alpha's period error at roller_slot's budget (:meth:`RollerPathGroup.max_step`).
  Against the rolling model (tests/integration/test_roller_path_penalty.py) a free swing agrees
  to 4e-4 of the amplitude over 2 periods: the ~1 um contact compliance lengthens the period by
  3e-5.
* ``"auto"``: rolling while rolling holds, handing over mid-run to the penalty model when a
  roller would lift off, slide or reach its slot end, and back once every roller rolls again
  (:mod:`cpva_mbs.run.handover`; :meth:`RollerPathGroup.to_penalty_state`,
  :meth:`~RollerPathGroup.to_rolling_state`, :meth:`~RollerPathGroup.expand_rolling`). The
  penalty state continues the rolling one at its arc length ``s``: both chains at the path
  point's polar angle, each roller pressed in by the static deflection of its recovered
  normal force, rolling, its stiction anchor carrying the recovered friction force, the pin
  closed exactly (:meth:`RollerPathGroup.close_loop`); back, ``s`` is the arc length whose path
  point has roller A's chain angle, so rolling -> penalty -> rolling is the identity.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from cpva_mbs.contact.curved_slot import (
    PolarEdge,
    cap_penetration,
    edge_generalised_forces,
    edge_kinematics,
    fit_polar_edge,
)
from cpva_mbs.contact.friction import FrictionParameters, coulomb_force, friction_force
from cpva_mbs.contact.normal import ContactParameters, normal_force
from cpva_mbs.design.slots.denman import DENMAN_SHAPES, DenmanPath, denman_lambda
from cpva_mbs.core.errors import ModelError
from cpva_mbs.mechanics import Channel, InertiaPolynomials, Link, MomentPolynomials, PinJoint, PoseBody, TreeSystem
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign
from cpva_mbs.model.linear import LinearBody
from cpva_mbs.model.labels import pendulum_label
from cpva_mbs.model.reader import Section
from cpva_mbs.components.morphologies.base import AbsorberGroup, DesignSummary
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
from cpva_mbs.components.morphologies.roller_slot import _RollerContact
from cpva_mbs.mechanics.shapes import Shape
from cpva_mbs.core.options import CONTACT_MODELS

__all__ = ["RollerPathGroup"]

MAX_TUNING_ORDER = 20.0
"""Largest ``tuning_order`` a roller-path group accepts."""
FIT_SAFE_REACH = 0.7
"""Share of the distance to the path's cusp (``lambda x reach / rho0``, reach = the travel plus
:attr:`RollerPathGroup.ROLLING_MARGIN`) up to which the solver's series fits of the inertia
functions (:meth:`cpva_mbs.mechanics.InertiaPolynomials.eliminated`: 1e-10 by degree 60)
resolve every measured path (cycloid, lambda 0.3-1, rho0 0.02-0.08 m: they fail from 0.75-0.76).
Beyond it the fits are tried when the model is validated
(:meth:`RollerPathGroup.simulation_problem`) and a path they cannot resolve is refused."""
MIN_SWING_SHARE = 1e-6
"""Least share of the inertia A(0) by which the swing over the travel changes A: the inertia fit
holds A to a relative 1e-10, so the order (from A's curvature) keeps about 4 digits."""


@dataclass(frozen=True)
class RollerPathGroup(RollingThenPenalty, AbsorberGroup):
    """``count`` bifilar roller pendula whose roller centres follow a Denman path (SI units).

    Parameters
    ----------
    count : int
    mass, inertia : float
        Body of EACH pendulum: ``m_G`` (kg) and ``I_G`` about G (kg m^2).
    rho0 : float
        Vertex radius of curvature of the centre path (m).
    half_spacing : float
        ``h``: each roller centre is ``+-h`` across the radial line from the path's mid-point
        (m), > 0.
    roller_radius, roller_mass, roller_inertia : float
        Each roller: m, kg, kg m^2 (a model file's default is the solid disc 1/2 m r^2).
    max_travel : float
        Arc length from the vertex to either slot end (m): the rollers' travel.
    shape : str or None
        One of :data:`~cpva_mbs.design.slots.denman.DENMAN_SHAPES`; exactly one of ``shape``
        and ``lambda_`` (the file's ``lambda``; Python's keyword takes the underscore).
    lambda_ : float or None
        Shape parameter ``lambda >= 0`` (dimensionless).
    vertex_radius : float or None
        Distance of the path's vertex (the rollers' mid-point in the central pose) from the
        axis (m); exactly one of ``vertex_radius`` and ``tuning_order``.
    tuning_order : float or None
        Linear order of the complete pendulum (rollers included); solves ``vertex_radius``.
    mass_offset : float
        ``d``: G lies ``d`` toward the axis from the rollers' mid-point (m).
    simulate_each : bool
        Simulate every pendulum instead of one representative scaled by ``count``.
    angle_offset : float
        rad (file: ``angle_offset_deg``).
    initial_swing : float
        Arc length at t = 0 (m).
    damping : float
        Viscous damping on the arc-length coordinate ``s`` (N s/m), e.g. rolling resistance.
    contact_model : str
        ``"rolling"`` (default), ``"penalty"`` or ``"auto"`` (module notes).
    slot_clearance : float
        Slot width minus roller diameter (m), as roller_slot (default :data:`SLOT_CLEARANCE`).
    contact : ContactParameters
        Normal contact law of the penalty model (default the paper's, as roller_slot).
    friction : FrictionParameters
        Stick-slip friction of the penalty model (default the paper's).
    max_penetration : float
        A penetration beyond this fails a penalty run (m, default 1e-4).
    """

    morphology: ClassVar[str] = "roller_path"
    swing_unit: ClassVar[str] = "m"
    path_design: ClassVar[bool] = True

    count: int
    mass: float
    inertia: float
    rho0: float
    half_spacing: float
    roller_radius: float
    roller_mass: float
    roller_inertia: float
    max_travel: float
    shape: str | None = None
    lambda_: float | None = None
    vertex_radius: float | None = None
    tuning_order: float | None = None
    mass_offset: float = 0.0
    simulate_each: bool = False
    angle_offset: float = 0.0
    initial_swing: float = 0.0
    contact_model: str = "rolling"
    damping: float = 0.0
    slot_clearance: float = SLOT_CLEARANCE
    contact: ContactParameters = field(default_factory=ContactParameters.paper)
    friction: FrictionParameters = field(default_factory=FrictionParameters.paper)
    max_penetration: float = 1e-4
    event_model: str = "events"
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)

    CONTACT_MODELS: ClassVar[tuple[str, ...]] = CONTACT_MODELS
    """``"rolling"`` (the default): ideal rolling, one coordinate per pendulum, contact forces
    recovered from the motion (:mod:`cpva_mbs.contact.rolling_path`); ``"events"``: the
    contact-event model on the curved edges (:func:`cpva_mbs.contact.roller_events.path_pendulum_terms`);
    ``"penalty"``: rollers held by penalty contact and stick-slip friction (three coordinates
    per roller); ``"auto"``: rolling, handing over mid-run to :attr:`event_model` while a
    roller would lift off, slide or reach a slot end (:mod:`cpva_mbs.run.handover`)."""
    EVENT_MODELS: ClassVar[tuple[str, ...]] = ("events", "penalty")
    EVENT_KIND: ClassVar[int] = 1
    """Curved slots (:data:`cpva_mbs.contact.roller_events.CURVED`)."""

    ROLLING_MARGIN = 0.1
    """Fraction of ``max_travel`` beyond each slot end covered by the inertia fit, so that a
    swing reaching a slot end is reported as that rather than as leaving the fit."""

    def __post_init__(self) -> None:
        assign(self, "count", checks.integer(self.count, "count", minimum=1))
        checks.string(self.event_model, "event_model", choices=self.EVENT_MODELS)
        assign(self, "mass", checks.number(self.mass, "mass", positive=True, unit="kg"))
        assign(self, "inertia", checks.number(self.inertia, "inertia", nonnegative=True, unit="kg m^2"))
        assign(self, "rho0", checks.number(self.rho0, "rho0", positive=True, unit="m"))
        assign(self, "half_spacing", checks.number(self.half_spacing, "half_spacing", positive=True, unit="m"))
        assign(self, "roller_radius", checks.number(self.roller_radius, "roller_radius", positive=True, unit="m"))
        assign(self, "roller_mass", checks.number(self.roller_mass, "roller_mass", nonnegative=True, unit="kg"))
        assign(self, "roller_inertia", checks.number(self.roller_inertia, "roller_inertia", nonnegative=True,
                                                     unit="kg m^2"))
        assign(self, "max_travel", checks.number(self.max_travel, "max_travel", positive=True, unit="m"))
        if (self.shape is None) == (self.lambda_ is None):
            raise ModelError("give exactly one of 'shape' (one of " + ", ".join(DENMAN_SHAPES)
                             + ") or 'lambda' (>= 0)", field="shape")
        if self.shape is not None:
            checks.string(self.shape, "shape", choices=DENMAN_SHAPES)
        else:
            assign(self, "lambda_", checks.number(self.lambda_, "lambda", nonnegative=True))
        if (self.vertex_radius is None) == (self.tuning_order is None):
            raise ModelError("give exactly one of 'vertex_radius' (m) or 'tuning_order'", field="vertex_radius")
        assign(self, "vertex_radius", checks.optional_number(self.vertex_radius, "vertex_radius", positive=True,
                                                             unit="m"))
        assign(self, "tuning_order", checks.optional_number(self.tuning_order, "tuning_order", positive=True,
                                                            maximum=MAX_TUNING_ORDER))
        assign(self, "mass_offset", checks.number(self.mass_offset, "mass_offset", unit="m"))
        checks.boolean(self.simulate_each, "simulate_each")
        assign(self, "angle_offset", checks.number(self.angle_offset, "angle_offset_deg", unit="deg"))
        assign(self, "initial_swing", checks.number(self.initial_swing, "initial_swing", unit="m"))
        assign(self, "damping", checks.number(self.damping, "damping", nonnegative=True, unit="N s/m"))
        checks.string(self.contact_model, "contact_model", choices=self.CONTACT_MODELS)
        assign(self, "slot_clearance", checks.number(self.slot_clearance, "slot_clearance", nonnegative=True,
                                                     unit="m"))
        check_contact_friction(self.contact, self.friction)
        assign(self, "max_penetration", checks.number(self.max_penetration, "max_penetration", positive=True,
                                                      unit="m"))
        if not self.slot_clearance < self.roller_radius:
            raise ModelError(f"slot_clearance: expected 0 <= clearance < roller radius = {self.roller_radius} m, "
                             f"got {self.slot_clearance}", field="slot_clearance")
        # the group's own checks (they need the derived path)
        nu2 = self.effective_order_squared
        if not nu2 > 0.0:
            where = "vertex_radius" if self.tuning_order is None else "mass_offset"
            raise ModelError(f"the effective centre's vertex radius R0 - d_eff = {self.vertex_radius_value - self.d_eff:.6g}"
                             f" m must exceed rho0 = {self.rho0} m (a positive order)", field=where)
        lam = self.lambda_value
        reach = (1.0 + self.ROLLING_MARGIN) * self.max_travel
        if lam > 0.0 and not lam * reach < self.rho0:
            raise ModelError(f"the travel (plus {self.ROLLING_MARGIN:g} margin) reaches the path's cusp at "
                             f"s = rho0/lambda = {self.rho0 / lam:.6g} m; need max_travel < "
                             f"{self.rho0 / lam / (1.0 + self.ROLLING_MARGIN):.6g} m", field="max_travel")
        if lam == 0.0 and not reach <= 0.5 * math.pi * self.rho0:
            raise ModelError(f"the travel (plus margin) exceeds a quarter circle of rho0: need max_travel <= "
                             f"{0.5 * math.pi * self.rho0 / (1.0 + self.ROLLING_MARGIN):.6g} m", field="max_travel")
        if reach > 1.5:
            raise ModelError(f"max_travel: expected <= {1.5 / (1.0 + self.ROLLING_MARGIN):.6g} m", field="max_travel")
        rho_min = math.sqrt(self.rho0 ** 2 - (lam * self.max_travel) ** 2)
        if not self.roller_radius < rho_min:
            raise ModelError(f"roller_radius: expected < the path's smallest radius of curvature over the travel, "
                             f"{rho_min:.6g} m, got {self.roller_radius}", field="roller_radius")
        self._check_swing_share(reach)
        if abs(self.initial_swing) >= self.max_travel:
            raise ModelError(f"initial_swing: expected |s0| < max_travel = {self.max_travel} m, got "
                             f"{self.initial_swing}", field="initial_swing")
        if self.contact_model != "rolling":
            # the penalty model's roller coordinates (rho, psi) need the rollers' mass and inertia
            for key in ("roller_mass", "roller_inertia"):
                if not getattr(self, key) > 0.0:
                    raise ModelError(f"{key}: expected > 0 with contact_model = {self.contact_model!r} (the rollers "
                                     f"are bodies of the penalty model), got {getattr(self, key)}", field=key)
            self.polar_edge()  # the penalty model's slot edge must be single-valued in polar form

    def _check_swing_share(self, reach: float) -> None:
        """Refuse a swing that changes the inertia A by less than :data:`MIN_SWING_SHARE` of its
        value over the travel (a huge ``rho0``): no fit of A could hold the order."""
        f = self.inertia_functions()
        a0, a1 = (float(v) for v in f(np.array([0.0, reach]))[0])
        share = (a0 - a1) / abs(a0) if a0 != 0.0 else 0.0
        if not share >= MIN_SWING_SHARE:
            scale = math.sqrt(share / MIN_SWING_SHARE) if share > 0.0 else 0.0
            hint = f"about rho0 <= {self.rho0 * scale:.3g} m at this tuning" if scale > 0.0 else "a smaller rho0"
            raise ModelError(f"rho0 = {self.rho0:g} m: over the travel (+-{self.max_travel:g} m) the swing changes the "
                             f"inertia A by {share:.2g} of its value, below the {MIN_SWING_SHARE:g} the inertia fit "
                             f"resolves (to 1e-10), so the order would be lost in rounding: use {hint} (or a longer "
                             "max_travel)", field="rho0")

    def simulation_problem(self) -> tuple[str, str] | None:
        """``(field, message)`` when the simulated model's series fits of this path cannot be
        made, else None (:meth:`cpva_mbs.model.Model.validate` refuses the model with it).

        Up to :data:`FIT_SAFE_REACH` of the way to the cusp they always resolve; beyond it they
        are tried here (and kept for the run): the solver's fit
        (:meth:`~cpva_mbs.mechanics.InertiaPolynomials.eliminated`, 1e-10 by degree 60) fails
        on a cycloid or a lambda near 1 with a long travel. The message gives the travel (and
        for a given ``lambda`` the lambda) up to which the fit holds."""
        lam = self.lambda_value
        reach = self.fit_range()[1]
        if lam * reach <= FIT_SAFE_REACH * self.rho0:
            return None
        try:
            self.rolling_inertia().eliminated()
        except ValueError:
            self._cache.pop("rolling", None)
            travel = FIT_SAFE_REACH * self.rho0 / (lam * (1.0 + self.ROLLING_MARGIN))
            named = f"shape = {self.shape!r} (lambda = {lam:.4g})" if self.shape is not None else f"lambda = {lam:g}"
            return "max_travel", (
                f"{named} with max_travel = {self.max_travel:g} m reaches {lam * reach / self.rho0:.3g} of the way to "
                f"the path's cusp at s = rho0/lambda = {self.rho0 / lam:.4g} m (the travel plus "
                f"{self.ROLLING_MARGIN:g} margin), beyond the range the solver's series fit resolves to 1e-10 by "
                f"degree 60; the fit holds up to {FIT_SAFE_REACH:g} of the way: need max_travel <= {travel:.4g} m"
                + (f", or lambda <= {FIT_SAFE_REACH * self.rho0 / reach:.4g}" if self.shape is None else ""))
        return None

    # -- model file ----------------------------------------------------------------------
    @classmethod
    def from_section(cls, sec: Section) -> "RollerPathGroup":
        count = sec.integer("count", minimum=1)
        mass = sec.number("mass", positive=True, unit="kg")
        inertia = sec.number("inertia", nonnegative=True, unit="kg m^2")
        rho0 = sec.number("rho0", positive=True, unit="m")
        if sec.has("shape") == sec.has("lambda"):
            raise sec.error("shape", "give exactly one of 'shape' (" + ", ".join(DENMAN_SHAPES)
                            + ") or 'lambda' (>= 0)")
        shape = sec.string("shape", None, choices=DENMAN_SHAPES)
        lam = sec.number("lambda", None, nonnegative=True)
        if sec.has("vertex_radius") == sec.has("tuning_order"):
            raise sec.error("vertex_radius", "give exactly one of 'vertex_radius' (m) or 'tuning_order' "
                                             "(the complete pendulum's linear order)")
        vertex = sec.number("vertex_radius", None, positive=True, unit="m")
        order = sec.number("tuning_order", None, positive=True, maximum=MAX_TUNING_ORDER)
        spacing = sec.number("half_spacing", positive=True, unit="m")
        offset = sec.number("mass_offset", 0.0, unit="m")
        radius = sec.number("roller_radius", positive=True, unit="m")
        r_mass = sec.number("roller_mass", nonnegative=True, unit="kg")
        r_inertia = sec.number("roller_inertia", 0.5 * r_mass * radius ** 2, nonnegative=True, unit="kg m^2")
        travel = sec.number("max_travel", positive=True, unit="m")
        contact_model = sec.string("contact_model", "rolling", choices=cls.CONTACT_MODELS)
        event_model = sec.string("event_model", "events", choices=cls.EVENT_MODELS)
        clearance = sec.number("slot_clearance", SLOT_CLEARANCE, nonnegative=True, unit="m")
        contact, friction = read_contact_friction(sec)
        max_pen = sec.number("max_penetration", 1e-4, positive=True, unit="m")
        each = sec.boolean("simulate_each", False)
        offset_deg = sec.number("angle_offset_deg", 0.0, unit="deg")
        swing0 = sec.number("initial_swing", 0.0, unit="m")
        damping = sec.number("damping", 0.0, nonnegative=True, unit="N s/m")
        sec.done(extra_allowed=("morphology",))
        return sec.construct(cls, count, mass, inertia, rho0, spacing, radius, r_mass, r_inertia, travel,
                             shape=shape, lambda_=lam, vertex_radius=vertex, tuning_order=order, mass_offset=offset,
                             simulate_each=each, angle_offset=math.radians(offset_deg), initial_swing=swing0,
                             contact_model=contact_model, damping=damping, slot_clearance=clearance,
                             contact=contact, friction=friction, max_penetration=max_pen, event_model=event_model)

    def to_dict(self) -> dict:
        """The group's ``[[absorbers]]`` table (``tuning_order`` or ``vertex_radius`` as given)."""
        out = {"morphology": self.morphology, "count": self.count, "mass": self.mass, "inertia": self.inertia,
               "rho0": self.rho0, "shape": self.shape, "lambda": self.lambda_, "vertex_radius": self.vertex_radius,
               "tuning_order": self.tuning_order, "half_spacing": self.half_spacing,
               "mass_offset": self.mass_offset, "roller_radius": self.roller_radius,
               "roller_mass": self.roller_mass, "roller_inertia": self.roller_inertia,
               "max_travel": self.max_travel, "contact_model": self.contact_model,
               "simulate_each": self.simulate_each, "angle_offset_deg": checks.to_degrees(self.angle_offset),
               "initial_swing": self.initial_swing, "damping": self.damping,
               "slot_clearance": self.slot_clearance,
               **contact_friction_tables(self.contact, self.friction),
               "max_penetration": self.max_penetration}
        if self.event_model != "events":  # only when not the default
            out["event_model"] = self.event_model
        return {k: v for k, v in out.items() if v is not None}

    # -- derived quantities --------------------------------------------------------------
    @property
    def moving_mass(self) -> float:
        """``M = m_G + 2 m_r`` (kg)."""
        return self.mass + 2.0 * self.roller_mass

    @property
    def path_inertia(self) -> float:
        """``C = m_G + 2 m_r + 2 I_r / r^2`` (kg): the constant inertia on ``s``."""
        return self.moving_mass + 2.0 * self.roller_inertia / self.roller_radius ** 2

    @property
    def d_eff(self) -> float:
        """``m_G d / M`` (m): the effective centre's offset toward the axis."""
        return self.mass * self.mass_offset / self.moving_mass

    @property
    def vertex_radius_value(self) -> float:
        """``R0`` (m): as given, or solved from ``tuning_order``:
        ``R0 = rho0 (1 + n^2 C/M) + d_eff``."""
        if self.vertex_radius is not None:
            return self.vertex_radius
        n2 = float(self.tuning_order) ** 2
        return self.rho0 * (1.0 + n2 * self.path_inertia / self.moving_mass) + self.d_eff

    @property
    def effective_order_squared(self) -> float:
        """``nu^2 = (R0 - d_eff)/rho0 - 1``: point-mass order squared of the effective centre."""
        return (self.vertex_radius_value - self.d_eff) / self.rho0 - 1.0

    @property
    def lambda_value(self) -> float:
        """``lambda`` (dimensionless): given, or of the named shape (tautochrone/epicycloid from
        the effective centre's order ``nu``, exactly tautochronic with the rollers)."""
        if self.lambda_ is not None:
            return float(self.lambda_)
        nu2 = self.effective_order_squared
        return denman_lambda(self.shape, math.sqrt(nu2) if nu2 > 0.0 else None) if self.shape in (
            "tautochrone", "epicycloid") else denman_lambda(self.shape)

    def fit_range(self) -> tuple[float, float]:
        """Arc-length range of the inertia fit (m): the travel plus :attr:`ROLLING_MARGIN`."""
        reach = (1.0 + self.ROLLING_MARGIN) * self.max_travel
        return -reach, reach

    def path(self) -> DenmanPath:
        """Centre path of the rollers' mid-point, radial line along +y (rotor frame, m)."""
        return DenmanPath(self.rho0, self.lambda_value, self.fit_range()[1], vertex_radius=self.vertex_radius_value)

    def inertia_functions(self):
        """``f(s) -> ndarray (3,) + s.shape``: A (kg m^2), B (kg m), C (kg) at arc lengths ``s``
        (m), the formulas of the module docstring."""
        path = self.path()
        er, et = np.array([0.0, 1.0]), np.array([-1.0, 0.0])  # radial line +y; et = rot90(er)
        m, i_g, m_r, i_r = self.mass, self.inertia, self.roller_mass, self.roller_inertia
        spin = -1.0 / self.roller_radius  # roller spin relative to the rotor per unit s
        h, d = self.half_spacing, self.mass_offset

        def cross(a, b):
            return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

        def f(s):
            s = np.asarray(s, float)
            p, dp = path.point(s), path.derivative(s)
            big_p = p - d * er
            a = m * (big_p ** 2).sum(-1) + i_g
            b = m * cross(big_p, dp)
            c = m * (dp ** 2).sum(-1)
            for sign in (1.0, -1.0):
                pk = p + sign * h * et
                a = a + m_r * (pk ** 2).sum(-1) + i_r
                b = b + m_r * cross(pk, dp) + i_r * spin
                c = c + m_r * (dp ** 2).sum(-1) + i_r * spin ** 2
            return np.stack([a, b, c])

        return f

    def rolling_inertia(self) -> InertiaPolynomials:
        """A, B, C over :meth:`fit_range` (the simulated model)."""
        if "rolling" not in self._cache:
            fit = InertiaPolynomials.fit(self.inertia_functions(), *self.fit_range())
            # C is exactly constant in the arc-length coordinate: its fit would hold only
            # rounding noise, whose high-degree series the solver-side fit cannot resolve
            c_row = (self.path_inertia,)
            self._cache["rolling"] = InertiaPolynomials(fit.lo, fit.hi, (fit.coefficients[0], fit.coefficients[1],
                                                                         c_row), fit.max_error)
        return self._cache["rolling"]

    def predicted_linear_order(self) -> float:
        """``sqrt(-A''(0) / (2 C(0)))`` from the fitted inertia functions (dimensionless)."""
        p = self.rolling_inertia()
        return math.sqrt(-p.coefficients[0][2] / p.coefficients[2][0])

    def order_vs_amplitude(self, amplitudes) -> np.ndarray:
        """Free-swing order at arc-length amplitudes (m): ``sqrt(M/C)`` times the point-mass
        order of the effective centre (:func:`cpva_mbs.design.path_order.path_order_vs_amplitude`)."""
        from cpva_mbs.design.path_order import path_order_vs_amplitude

        orders = path_order_vs_amplitude(self.path(), amplitudes, com_offset=(0.0, -self.d_eff))
        return math.sqrt(self.moving_mass / self.path_inertia) * orders

    # -- interface -------------------------------------------------------------------------
    def swing_limit(self) -> float:
        """``max_travel`` (m of arc length: this group's swing coordinate is ``s``)."""
        return self.max_travel

    def swing_stops(self) -> tuple[float, float]:
        """The slot ends ``(-max_travel, max_travel)``, m of arc length ``s``: where the rollers'
        centres reach the centres of the end caps, the stops of the travel."""
        return -self.max_travel, self.max_travel

    def locked_inertia(self) -> float:
        return self.count * float(self.inertia_functions()(0.0)[0])

    def linear_model(self):
        p = self.rolling_inertia()
        a0, b0, c0 = p.values(0.0)
        return LinearBody(a0, b0, c0, -p.coefficients[0][2], self.damping, self.count)

    def design(self) -> DesignSummary:
        n = self.predicted_linear_order()
        nu = math.sqrt(self.effective_order_squared)
        r_eff = self.vertex_radius_value - self.d_eff
        fractions = (0.25, 0.5, 0.75, 1.0)
        orders = self.order_vs_amplitude([f * self.max_travel for f in fractions])
        return DesignSummary(
            morphology=self.morphology,
            count=self.count,
            linear_order=n,
            linear_order_point_mass=nu,
            equivalent_pivot_radius=r_eff - self.rho0,
            equivalent_length=self.rho0,
            equivalent_mass=self.moving_mass,
            extra={
                "shape": self.shape,
                "lambda": self.lambda_value,
                "rho0_m": self.rho0,
                "vertex_radius_m": self.vertex_radius_value,
                "tuning_order": self.tuning_order,
                "max_travel_m": self.max_travel,
                "contact_model": self.contact_model,
                "roller_radius": self.roller_radius,
                "roller_mass": self.roller_mass,
                "roller_inertia": self.roller_inertia,
                "order_vs_amplitude": {"travel_fraction": list(fractions), "order": [float(o) for o in orders]},
            },
        )

    def highest_frequency_order(self) -> float:
        """The larger of the linear order and the order at the slot end (a hardening path)."""
        return max(self.predicted_linear_order(), float(self.order_vs_amplitude([self.max_travel])[0]))

    # -- penalty contact -----------------------------------------------------------------
    def vertex_centre(self) -> np.ndarray:
        """Centre of curvature of the mid-point path's vertex, ``(R0 - rho0) e_r`` (m, pendulum
        frame, radial line +y); roller A's chain turns about it shifted by ``+h e_t`` (e_t = -x),
        roller B's by ``-h e_t``."""
        return np.array([0.0, self.vertex_radius_value - self.rho0])

    def polar_edge(self) -> PolarEdge:
        """The load-bearing edge for a roller centre in polar form about its vertex centre:
        ``R(phi)`` and the path's arc length ``S(phi)`` over :meth:`fit_range`
        (:func:`cpva_mbs.contact.curved_slot.fit_polar_edge`; the same for both rollers)."""
        if "edge" not in self._cache:
            path = self.path()
            try:
                self._cache["edge"] = fit_polar_edge(path.point, path.derivative, *self.fit_range(),
                                                     self.vertex_centre(), (0.0, 1.0))
            except ValueError as exc:
                raise ModelError(f"max_travel: the penalty model needs the roller-centre path single-valued in polar "
                                 f"form about its vertex centre of curvature over the travel (plus "
                                 f"{self.ROLLING_MARGIN:g} margin): {exc}", field="max_travel") from None
        return self._cache["edge"]

    def travel_angles(self) -> tuple[float, float]:
        """Polar angles (rad) of the slot ends, where ``S(phi) = -+max_travel``."""
        edge = self.polar_edge()
        return edge.angle_at_arc_length(-self.max_travel), edge.angle_at_arc_length(self.max_travel)

    def cap_centres(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``(phi, radius)`` (rad, m) of the end caps' centres about a roller's vertex centre:
        the slot's mid-line (``slot_clearance / 2`` inside the outer edge along its normal) at
        :meth:`travel_angles`."""
        edge, half = self.polar_edge(), 0.5 * self.slot_clearance
        out = []
        for phi in self.travel_angles():
            big_r, slope = float(edge.radius_at(phi)), float(edge.slope_at(phi))
            e_rho, e_phi = np.array([math.cos(phi), math.sin(phi)]), np.array([-math.sin(phi), math.cos(phi)])
            g = slope / big_r
            mid = big_r * e_rho - half * (e_rho - g * e_phi) / math.sqrt(1.0 + g * g)
            out.append((math.atan2(mid[1], mid[0]), math.hypot(*mid)))
        return out[0], out[1]

    def event_parameters(self) -> np.ndarray:
        """:func:`cpva_mbs.contact.roller_events.path_pendulum_parameters` of one pendulum, for the
        curved-slot contact-event kernel (``contact_model = "events"``). Pendulum frame: radial line +y; roller A's centre turns about
        the vertex centre shifted by ``+h e_t = (-h, 0)``, B's by ``(h, 0)``, both edges'
        ``phi = 0`` along +y; the central pose (``gamma = 0``) has the rollers at
        ``(-+h, R0)`` and G at ``(0, R0 - d)``; roller_slot's Baumgarte rate."""
        from cpva_mbs.contact.roller_events import path_pendulum_parameters
        from cpva_mbs.components.morphologies.roller_slot import RollerSlotGroup

        c0, h, r0 = self.vertex_centre(), self.half_spacing, self.vertex_radius_value
        a, b, g = np.array([-h, r0]), np.array([h, r0]), np.array([0.0, r0 - self.mass_offset])
        ends = self.cap_centres()
        return path_pendulum_parameters(
            radius_series=self.polar_edge().radius, axis_angles=(0.5 * math.pi, 0.5 * math.pi), cap_ends_a=ends,
            cap_ends_b=ends, body_mass=self.mass, body_inertia=self.inertia, roller_mass=self.roller_mass,
            roller_inertia=self.roller_inertia, roller_radius=self.roller_radius, clearance=self.slot_clearance,
            a0=c0 + np.array([-h, 0.0]), b0=c0 + np.array([h, 0.0]), arm_b=b - a, arm_g=g - a,
            contact=self.contact, friction=self.friction, baumgarte=RollerSlotGroup.BAUMGARTE_RATE)

    # -- the contact-event model's hooks (RollingThenPenalty.build_event_pendulum) ----------
    def _chain_geometry(self):
        """The penalty chains' centres (roller A's vertex centre shifted by ``(-h, 0)``, B's by
        ``(h, 0)``), the central pose's roller centres ``(-+h, R0)`` and the chains' joint
        rotations (pi/2: ``phi = 0`` along the radial line), pendulum frame, m and rad."""
        c0, h, r0 = self.vertex_centre(), self.half_spacing, self.vertex_radius_value
        return (c0 + np.array([-h, 0.0]), c0 + np.array([h, 0.0]), np.array([-h, r0]), np.array([h, r0]),
                0.5 * math.pi, 0.5 * math.pi)

    def event_start(self, name: str, delta0: float) -> dict:
        """The penalty model's links of pendulum ``name`` at the start (:meth:`_build_penalty`:
        on the path at arc length ``initial_swing``, both rollers pressed in by ``delta0`` m)."""
        edge = self.polar_edge()
        v0 = self.path().point(self.initial_swing) - self.vertex_centre()
        phi0 = math.atan2(-v0[0], v0[1])
        g0 = float(edge.slope_at(phi0)) / float(edge.radius_at(phi0))
        rho = float(edge.radius_at(phi0)) + delta0 * math.sqrt(1.0 + g0 * g0)
        return {f"{name}.phiA": (phi0, 0.0), f"{name}.rhoA": (rho, 0.0), f"{name}.rollerA": (0.0, 0.0),
                f"{name}.body": (-phi0, 0.0), f"{name}.phiB": (phi0, 0.0), f"{name}.rhoB": (rho, 0.0),
                f"{name}.rollerB": (0.0, 0.0)}

    def outer_penetration(self, xm, j: int, x, y):
        """Roller ``j``'s penetration into its curved outer edge (m) with its centre at ``(x, y)``:
        ``(rho - R(phi)) cos(delta)`` as the penalty model's."""
        cx, cy = self.slot_centres()[j]
        edge = self.polar_edge()
        phi = xm.atan2(y - cy, x - cx) - 0.5 * math.pi
        rho = xm.sqrt((x - cx) ** 2 + (y - cy) ** 2)
        return (rho - edge.radius_at(phi)) * edge.inverse_norm_at(phi)

    def slip_coordinate(self, phi, psi):
        """A roller's slip coordinate S(phi) + r (phi + psi) (m; S the edge's arc length)."""
        return self.polar_edge().arc_length_at(phi) + self.roller_radius * (phi + psi)

    def event_travel_bounds(self) -> tuple[float, float]:
        """The travel of roller A's chain angle (rad): the polar angles of the caps' centres."""
        (lo, _), (hi, _) = self.cap_centres()
        return lo, hi

    def event_swing_scale(self) -> float:
        """The swing per metre of roller A's centre along its path at the vertex: 1 (m of arc)."""
        return 1.0

    def static_loads(self, speed: float) -> tuple[float, float]:
        """Static penetration ``delta`` (m) and normal force per roller (N) of a pendulum at
        rest in its central pose at rotor speed ``speed`` (rad/s): both contact normals are the
        radial line there, so each roller carries half the centrifugal load
        ``speed^2 (m_G (R0 + delta - d) + 2 m_r (R0 + delta))`` (the rollers' tangential
        components, +-m_r speed^2 h, cancel through the body), with the pendulum pressed
        ``delta`` outward (fixed point; ``delta/R0 ~ 1e-5``)."""
        r0, p = self.vertex_radius_value, self.contact
        delta, force = 0.0, 0.0
        for _ in range(4):  # contracts by ~delta/R0 per pass
            force = 0.5 * speed ** 2 * (self.mass * (r0 + delta - self.mass_offset)
                                        + 2.0 * self.roller_mass * (r0 + delta))
            delta = (force / p.stiffness) ** (1.0 / p.exponent)
        return float(delta), float(force)

    def slots(self, *, allow_overlap: bool = False):
        """The two slot outlines (pendulum frame) as :class:`cpva_mbs.design.slots.Slot`
        ("slot A", "slot B") over the travel, with this group's clearance
        (:func:`cpva_mbs.design.slots.bifilar.bifilar_slots`; with ``allow_overlap`` also
        where they overlap)."""
        from cpva_mbs.design.slots.bifilar import bifilar_slots

        return bifilar_slots(self.path(), self.half_spacing, self.roller_radius, self.slot_clearance,
                             -self.max_travel, self.max_travel, allow_overlap=allow_overlap)

    # -- drawing -------------------------------------------------------------------------
    def slot_shapes(self) -> list[Shape]:
        """The fixed part of one pendulum's drawing in its own frame (radial line +y, m): the two
        slots over ``+-max_travel`` (:func:`cpva_mbs.design.slots.bifilar.bifilar_slots`, drawn
        even where they overlap; tags ``"slot A"``, ``"slot B"``), each roller centre's Denman
        path and the slots' end caps as the stops of the travel (computed once per group)."""
        if "slot_shapes" not in self._cache:
            self._cache["slot_shapes"] = self.slot_outline_shapes(self.cut_slots())
        return self._cache["slot_shapes"]

    def cut_slots(self):
        """The two slots cut into the carrier for the travel ``±max_travel`` (:meth:`slots`, also
        where they overlap)."""
        return self.slots(allow_overlap=True)

    def pose_points(self, swing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Roller centres A = p + h e_t, B = p - h e_t and the body's centre of mass G = p - d e_r
        (m, pendulum frame: e_r = +y, e_t = -x) at arc length ``swing`` (m), p the rollers'
        mid-point on the Denman path (:meth:`path`): the body translates.

        Raises
        ------
        ValueError
            ``|swing|`` beyond the simulated range (:meth:`fit_range`: the travel plus
            :attr:`ROLLING_MARGIN`).
        """
        reach = self.fit_range()[1]
        if not abs(swing) <= reach:
            raise ValueError(f"swing: expected an arc length within +-{reach:.6g} m (max_travel plus "
                             f"{self.ROLLING_MARGIN:g} margin), got {swing!r}")
        p = self.path().point(float(swing))
        offset = np.array([self.half_spacing, 0.0])
        return p - offset, p + offset, p - np.array([0.0, self.mass_offset])

    def mechanism_shapes(self, swing: float, pendulum: int, label: str) -> list[Shape]:
        """Pendulum ``pendulum`` at arc length ``swing`` (m) placed at its angular position (rotor
        frame, m): the two slots with their end caps (stops) and Denman paths
        (:meth:`slot_shapes`), the rollers (tags ``f"{label}.{pendulum}.A"``, ``".B"``) on the
        paths (:meth:`pose_points`), the body (a plate on the roller centres with centroid G)."""
        s = self.check_pose(swing, pendulum)
        a, b, g = self.pose_points(s)
        return self.roller_pendulum_shapes(a, b, g, pendulum_label(label, pendulum), pendulum)

    # -- building ------------------------------------------------------------------------
    def build(self, tree: TreeSystem, mount: int, label: str) -> None:
        if self.contact_model == "auto":  # its first attempt; simulate() hands over if needed
            self.attempts()[0].build(tree, mount, label)
            return
        angles = self.pendulum_angles()
        scale = 1.0 if self.simulate_each else float(self.count)
        if not self.simulate_each:
            angles = angles[:1]
        if self.contact_model in ("penalty", "events"):
            delta0, _ = self.static_loads(carrier_speed(tree, mount))
            for k, angle in enumerate(angles):
                if self.contact_model == "events":
                    self.build_event_pendulum(tree, mount, pendulum_label(label, k), scale, delta0)
                else:
                    self._build_penalty(tree, mount, pendulum_label(label, k), angle, scale, delta0)
            return
        base = self.rolling_inertia()
        inertia = InertiaPolynomials(base.lo, base.hi,
                                     tuple(tuple(scale * c for c in row) for row in base.coefficients),
                                     base.max_error)
        carrier = tree.channels["rotor"].terms
        # the first mass moment m_G (p - d e_r) + m_r (p + h e_t) + m_r (p - h e_t) = M p - m_G d e_r
        # (kg m, radial line +y, p the path point at arc length s; what gravity acts through),
        # rotated to each pendulum's angle
        if "moment" not in self._cache:
            path, big_m, offset = self.path(), self.moving_mass, self.mass * self.mass_offset
            self._cache["moment"] = MomentPolynomials.fit(
                lambda s: np.moveaxis(big_m * path.point(s) - np.array([0.0, offset]), -1, 0), base.lo, base.hi)
        local = self._cache["moment"]
        width = max(len(row) for row in local.coefficients)
        sx, sy = (np.pad(np.asarray(row, float), (0, width - len(row))) for row in local.coefficients)
        for k, angle in enumerate(angles):  # A, B, C do not depend on the pendulum's angle
            name = pendulum_label(label, k)
            ca, sa = math.cos(angle), math.sin(angle)
            first_moment = MomentPolynomials(local.lo, local.hi, (tuple((scale * (ca * sx - sa * sy)).tolist()),
                                                                  tuple((scale * (sa * sx + ca * sy)).tolist())),
                                             local.max_error)
            index = tree.add_link(Link(name=name, parent=mount, joint="revolute_z", joint_position=(0.0, 0.0),
                                       mass=0.0, com=(0.0, 0.0), inertia=0.0, q0=self.initial_swing,
                                       damping=scale * self.damping))
            beyond = {"kind": "rolling", "pendulum": name, "roller": "both", "condition": "slot_travel",
                      "message": (f"{name}: the rollers pass their slot ends (swing {{value:.4g}} m of arc beyond "
                                  f"the fit's +-{base.hi:.4g} m) at t = {{time:.6g}} s")}
            tree.add_body(PoseBody(name, carrier, index, inertia, (base.lo, base.hi), beyond,
                                   first_moment=first_moment))
            tree.add_channel(name, Channel(((index, 1.0),)), role="swing")
            _PathRollingContact(self, name, index, carrier, angle, tree.gravity).register(tree)

    def _build_penalty(self, tree: TreeSystem, mount: int, name: str, angle: float, scale: float,
                       delta0: float) -> None:
        """One penalty-contact pendulum (module notes): two polar roller chains about the
        rollers' vertex centres, the body on roller A, a pin to roller B."""
        edge = self.polar_edge()
        h, d, s = self.half_spacing, self.mass_offset, scale
        c0, e_t = self.vertex_centre(), np.array([-1.0, 0.0])
        ca, sa = math.cos(angle), math.sin(angle)

        def rot(v):
            return (ca * v[0] - sa * v[1], sa * v[0] + ca * v[1])

        # initial pose on the path at arc length initial_swing, statically pressed into the edge
        v0 = self.path().point(self.initial_swing) - c0
        phi0 = math.atan2(-v0[0], v0[1])  # CCW from the radial line (+y)
        g0 = float(edge.slope_at(phi0)) / float(edge.radius_at(phi0))
        rho_init = float(edge.radius_at(phi0)) + delta0 * math.sqrt(1.0 + g0 * g0)
        theta = 0.5 * math.pi  # the chains' radial axis at phi = 0 is the radial line
        # the group's viscous damping on s, on phi_A linearised: ds = rho0 dphi at the vertex
        damping = s * self.damping * self.rho0 ** 2
        links = {}
        for tag, sign in (("A", 1.0), ("B", -1.0)):
            centre = c0 + sign * h * e_t
            i_phi = tree.add_link(Link(f"{name}.phi{tag}", mount, "revolute_z", rot(centre), 0.0, (0.0, 0.0), 0.0,
                                       q0=phi0, joint_rotation=angle + theta,
                                       damping=damping if tag == "A" else 0.0))
            i_rho = tree.add_link(Link(f"{name}.rho{tag}", i_phi, "prismatic_x", (0.0, 0.0), 0.0, (0.0, 0.0), 0.0,
                                       q0=rho_init))
            i_psi = tree.add_link(Link(f"{name}.roller{tag}", i_rho, "revolute_z", (0.0, 0.0), s * self.roller_mass,
                                       (0.0, 0.0), s * self.roller_inertia))
            links[tag] = (i_phi, i_rho, i_psi)
            if tag == "A":  # the body, on roller A's centre, kept in translation by the pin to B
                i_body = tree.add_link(Link(f"{name}.body", i_rho, "revolute_z", (0.0, 0.0), s * self.mass, (h, -d),
                                            s * self.inertia, q0=-phi0, joint_rotation=-theta))
        tree.pins.append(PinJoint(i_body, (2.0 * h, 0.0), links["B"][1], (0.0, 0.0)))
        ends = self.cap_centres()
        for tag in "AB":
            _PathRollerContact(self, f"{name}.{tag}", *links[tag], scale, edge, ends).register(tree)
        i_phi_a = links["A"][0]
        # the swing: the linearised arc length rho0 phi_A (a channel is linear in the
        # coordinates); the exact S(phi_A) is a diagnostic
        tree.add_channel(name, Channel(((i_phi_a, self.rho0),)), role="swing")
        tree.diagnostics[f"{name}.arc_length"] = lambda xm, t, q, q_t: edge.arc_length_at(q[i_phi_a])

    # -- hand-over between the rolling and the penalty model (contact_model = "auto") -------
    def path_angle(self, s):
        """Polar angle ``phi`` (rad) about the vertex centre of the mid-point path's point at arc
        length ``s`` (m, float or array), counter-clockwise from the radial line, with
        ``d phi/ds`` (rad/m) and ``d2 phi/ds2`` (rad/m^2), from the exact path
        (:meth:`path`). Both rollers' chains have this angle while the rollers are on their
        edges (translated copies of the path about translated centres), rigid or pressed in
        along the normal."""
        path = self.path()
        s = np.asarray(s, float)
        v = path.point(s) - self.vertex_centre()
        d1, d2 = path.derivative(s), path.second_derivative(s)
        r2 = (v * v).sum(-1)
        c1 = v[..., 0] * d1[..., 1] - v[..., 1] * d1[..., 0]
        c2 = v[..., 0] * d2[..., 1] - v[..., 1] * d2[..., 0]
        phi = np.arctan2(-v[..., 0], v[..., 1])  # CCW from the radial line (+y), as _build_penalty
        return phi, c1 / r2, c2 / r2 - 2.0 * c1 * (v * d1).sum(-1) / r2 ** 2

    def arc_length_for_angle(self, phi):
        """The arc length ``s`` (m) whose path point has polar angle ``phi`` (rad, float or
        array): the inverse of :meth:`path_angle`, by Newton from the edge's fitted arc length
        ``S(phi)`` (within 1e-10 m of it) to rounding, so that ``s -> phi -> s`` is the
        identity to ~1e-17 m."""
        phi = np.asarray(phi, float)
        s = np.asarray(self.polar_edge().arc_length_at(phi), float)
        for _ in range(10):
            value, rate, _ = self.path_angle(s)
            step = (value - phi) / rate
            s = s - step
            if np.max(np.abs(step)) < 1e-15:
                break
        return s

    def close_loop(self, phi_a, rho_a, delta_b, phi_a_t=0.0, rho_a_t=0.0):
        """The penalty chains' body rotation ``b`` and roller B's chain angle ``phi_B`` (rad)
        and radius ``rho_B`` (m) that close the pin at roller B exactly, for roller A's chain
        at angle ``phi_a`` (rad) and radius ``rho_a`` (m) and roller B pressed ``delta_b`` (m)
        into its edge along the normal (``rho_B = R(phi_B) + delta_b / cos(delta)``), and their
        rates from the given ones, with ``rho_B`` following the edge (``rho_B_t = R'(phi_B)
        phi_B_t``, the contact's penetration rate 0): ``(b, phi_b, rho_b, b_t, phi_b_t,
        rho_b_t)``, floats or arrays as the arguments.

        The loop (pendulum frame, the chains' joint rotations pi/2 for both): roller A's centre
        ``c0 + h e_t + rho_a u(phi_a)`` plus the body's arm ``(2h, 0)`` turned by ``phi_a + b``
        is roller B's centre ``c0 - h e_t + rho_B u(phi_B)``, ``u(phi) = (-sin phi, cos phi)``.
        Newton from the rigid translation (``b = -phi_a``, ``phi_B = phi_a``: exact when both
        rollers are pressed in equally); the residual is at rounding (< 1e-16 m)."""
        edge, h = self.polar_edge(), self.half_spacing
        phi_a, rho_a, delta_b, phi_a_t, rho_a_t = np.broadcast_arrays(
            *(np.asarray(x, float) for x in (phi_a, rho_a, delta_b, phi_a_t, rho_a_t)))

        def unit(phi):
            return np.stack([-np.sin(phi), np.cos(phi)], axis=-1)

        def turn(v):
            return np.stack([-v[..., 1], v[..., 0]], axis=-1)

        def cross(u, v):
            return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

        def col(x):
            return np.asarray(x, float)[..., None]

        u_a = unit(phi_a)
        offset = np.array([2.0 * h, 0.0])  # roller B's chain centre less roller A's
        b, phi_b = -phi_a.copy(), phi_a.copy()
        for _ in range(30):
            theta = phi_a + b
            arm = 2.0 * h * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
            u_b = unit(phi_b)
            rho_b = edge.radius_at(phi_b) + delta_b / edge.inverse_norm_at(phi_b)
            residual = col(rho_a) * u_a + arm - offset - col(rho_b) * u_b
            j_b = turn(arm)
            j_phi = -(col(edge.slope_at(phi_b)) * u_b + col(rho_b) * turn(u_b))  # delta_b's slope dropped
            det = cross(j_b, j_phi)
            d_b, d_phi = cross(-residual, j_phi) / det, cross(j_b, -residual) / det
            b, phi_b = b + d_b, phi_b + d_phi
            if np.max(np.abs(d_b) + np.abs(d_phi)) < 1e-15:
                break
        theta = phi_a + b
        arm = 2.0 * h * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        u_b = unit(phi_b)
        rho_b = edge.radius_at(phi_b) + delta_b / edge.inverse_norm_at(phi_b)
        slope_b = edge.slope_at(phi_b)
        j_b = turn(arm)
        j_phi = -(col(slope_b) * u_b + col(rho_b) * turn(u_b))
        rhs = -(col(rho_a_t) * u_a + col(rho_a * phi_a_t) * turn(u_a) + col(phi_a_t) * j_b)
        det = cross(j_b, j_phi)
        b_t, phi_b_t = cross(rhs, j_phi) / det, cross(j_b, rhs) / det
        return b, phi_b, rho_b, b_t, phi_b_t, slope_b * phi_b_t

    def pin_gap(self, phi_a, rho_a, b, phi_b, rho_b):
        """Distance (m) between the body's point at roller B and roller B's centre in the
        penalty chains' coordinates (0 when :meth:`close_loop` closed the loop)."""
        h = self.half_spacing
        theta = np.asarray(phi_a, float) + np.asarray(b, float)
        gap_x = -rho_a * np.sin(phi_a) + 2.0 * h * np.cos(theta) - 2.0 * h + rho_b * np.sin(phi_b)
        gap_y = rho_a * np.cos(phi_a) + 2.0 * h * np.sin(theta) - rho_b * np.cos(phi_b)
        return np.hypot(gap_x, gap_y)

    def _pressed(self, phi, force):
        """Chain radius ``R(phi) + delta / cos(delta_n)`` (m) of a roller pressed into its edge
        along the normal by ``delta``, the contact law's static deflection under ``force`` (N,
        clipped at 0), and ``delta`` (m)."""
        p, edge = self.contact, self.polar_edge()
        delta = (np.maximum(np.asarray(force, float), 0.0) / p.stiffness) ** (1.0 / p.exponent)
        return edge.radius_at(phi) + delta / edge.inverse_norm_at(phi), delta

    def _spin(self, sigma, phi, rho, rho_t, phi_t):
        """Spin ``psi`` (rad) and rate (rad/s) of a rolling roller of the penalty chain: its
        slip coordinate ``S(phi) + r (phi + psi)`` at ``sigma`` (m) and its slip
        ``(rho_t g + rho phi_t) cos(delta) + r (phi_t + psi_t)`` zero
        (:func:`cpva_mbs.contact.curved_slot.edge_kinematics`)."""
        r, edge = self.roller_radius, self.polar_edge()
        psi = (sigma - edge.arc_length_at(phi)) / r - phi
        omega = -(rho_t * edge.ratio_at(phi) + rho * phi_t) * edge.inverse_norm_at(phi) / r
        return psi, omega - phi_t

    def to_penalty_state(self, name: str, swing: float, swing_rate: float, signals: dict, memo: dict):
        """State of the penalty model of pendulum ``name`` continuing a rolling one at arc
        length ``swing`` (m) and rate ``swing_rate`` (m/s): both chains at the path point's
        polar angle (:meth:`path_angle`), each roller pressed into its outer edge by the static
        deflection of its recovered normal force ``signals["<name>.X.normal_force"]`` (N),
        rho = R(phi) + delta / cos(delta_n) with tan(delta_n) = R'/R, following the edge
        (penetration rate 0) and rolling (zero slip), its stiction creep set so that the
        friction law carries the recovered tangential force (:meth:`creep_for`), the pin at
        roller B closed exactly (:meth:`close_loop`). ``memo["<name>.X.sigma"]`` (m) is each
        roller's slip coordinate (default 0). Returns ``({link name: (q, v)}, {state name:
        value})``."""
        edge = self.polar_edge()
        phi, dphi, _ = self.path_angle(float(swing))
        phi, phi_t = float(phi), float(dphi) * float(swing_rate)
        rho_a, _ = self._pressed(phi, signals[f"{name}.A.normal_force"])
        _, delta_b = self._pressed(phi, signals[f"{name}.B.normal_force"])
        rho_a_t = float(edge.slope_at(phi)) * phi_t
        b, phi_b, rho_b, b_t, phi_b_t, rho_b_t = (float(x) for x in self.close_loop(phi, rho_a, delta_b, phi_t,
                                                                                       rho_a_t))
        links, states = {}, {}
        for x, phi_x, phi_x_t, rho_x, rho_x_t in (("A", phi, phi_t, float(rho_a), rho_a_t),
                                                  ("B", phi_b, phi_b_t, rho_b, rho_b_t)):
            sigma = float(memo.get(f"{name}.{x}.sigma", 0.0))
            psi, psi_t = self._spin(sigma, phi_x, rho_x, rho_x_t, phi_x_t)
            links[f"{name}.phi{x}"] = (phi_x, phi_x_t)
            links[f"{name}.rho{x}"] = (rho_x, rho_x_t)
            links[f"{name}.roller{x}"] = (float(psi), float(psi_t))
            states[f"{name}.{x}.stiction_anchor"] = sigma - self.creep_for(signals[f"{name}.{x}.tangential_force"],
                                                                            signals[f"{name}.{x}.normal_force"])
        links[f"{name}.body"] = (b, b_t)
        return links, states

    def to_rolling_state(self, name: str, links: dict, states: dict):
        """State of the rolling model of pendulum ``name`` continuing a penalty one
        (``links``: every penalty link's ``(q, v)``): the arc length whose path point has roller
        A's chain angle (:meth:`arc_length_for_angle`) and its rate. Returns ``({link name:
        (q, v)}, memo)``; ``memo`` keeps each roller's slip coordinate ``S(phi) + r (phi +
        psi)`` for :meth:`expand_rolling` and the next :meth:`to_penalty_state` (with those,
        rolling -> penalty -> rolling is the identity to rounding)."""
        r, edge = self.roller_radius, self.polar_edge()
        phi, phi_t = (float(x) for x in links[f"{name}.phiA"])
        s = float(self.arc_length_for_angle(phi))
        _, dphi, _ = self.path_angle(s)
        memo = {}
        for x in "AB":
            phi_x, psi = float(links[f"{name}.phi{x}"][0]), float(links[f"{name}.roller{x}"][0])
            memo[f"{name}.{x}.sigma"] = float(edge.arc_length_at(phi_x)) + r * (phi_x + psi)
        return {name: (s, phi_t / float(dphi))}, memo

    def expand_rolling(self, name: str, swing, swing_t, swing_tt, signals: dict, memo: dict):
        """The penalty model's coordinates (and stiction anchors) along a rolling history of
        pendulum ``name`` (arrays: arc length m, m/s, m/s^2; ``signals``: the recovered
        forces), for one result in the penalty model's layout: the states of
        :meth:`to_penalty_state` at every sample (the pin closed exactly). Accelerations are the
        rigid translation's (``phi_B_tt = phi_A_tt``, ``b_tt = -phi_A_tt``, the spin's
        ``-s_tt/r - phi_tt``, ``rho_tt`` following the edge): they differ from the pressed-in
        chains' by the deflection's relative size, ~1e-5. Returns ``({link name: (q, q_t,
        q_tt)}, {state name: array})``."""
        edge, r = self.polar_edge(), self.roller_radius
        swing, swing_t, swing_tt = (np.asarray(x, float) for x in (swing, swing_t, swing_tt))
        phi, dphi, ddphi = self.path_angle(swing)
        phi_t = dphi * swing_t
        phi_tt = ddphi * swing_t ** 2 + dphi * swing_tt
        forces = {x: np.asarray(signals[f"{name}.{x}.normal_force"], float) for x in "AB"}
        rho_a, _ = self._pressed(phi, forces["A"])
        _, delta_b = self._pressed(phi, forces["B"])
        rho_a_t = edge.slope_at(phi) * phi_t
        b, phi_b, rho_b, b_t, phi_b_t, rho_b_t = self.close_loop(phi, rho_a, delta_b, phi_t, rho_a_t)
        curvature = np.polynomial.polynomial.polyder(np.asarray(edge.radius, float), 2)
        links, states = {}, {}
        for x, phi_x, phi_x_t, rho_x, rho_x_t in (("A", phi, phi_t, rho_a, rho_a_t),
                                                  ("B", phi_b, phi_b_t, rho_b, rho_b_t)):
            sigma = float(memo.get(f"{name}.{x}.sigma", 0.0))
            psi, psi_t = self._spin(sigma, phi_x, rho_x, rho_x_t, phi_x_t)
            rho_x_tt = np.polynomial.polynomial.polyval(phi_x, curvature) * phi_x_t ** 2 + edge.slope_at(phi_x) * phi_tt
            links[f"{name}.phi{x}"] = (phi_x, phi_x_t, phi_tt)
            links[f"{name}.rho{x}"] = (rho_x, rho_x_t, rho_x_tt)
            links[f"{name}.roller{x}"] = (psi, psi_t, -swing_tt / r - phi_tt)
            creep = np.array([self.creep_for(ft, fn) for ft, fn in zip(
                np.asarray(signals[f"{name}.{x}.tangential_force"], float), forces[x])])
            states[f"{name}.{x}.stiction_anchor"] = sigma - creep
        links[f"{name}.body"] = (b, b_t, -phi_tt)
        return links, states



class _PathRollerContact(_RollerContact):
    """One roller in its curved slot, in its polar chain's coordinates (phi, rho, psi): the
    roller-slot model's contact (:class:`cpva_mbs.components.morphologies.roller_slot._RollerContact`,
    whose registration of the stiction anchor, forces, diagnostics and checks it inherits)
    with the edge ``R(phi)`` of :mod:`cpva_mbs.contact.curved_slot` instead of a circle."""

    def __init__(self, group: RollerPathGroup, name: str, i_phi: int, i_rho: int, i_psi: int, scale: float,
                 edge: PolarEdge, ends):
        self.group, self.name = group, name
        self.i_phi, self.i_rho, self.i_psi = i_phi, i_rho, i_psi
        self.scale, self.edge, self.ends = scale, edge, ends
        self.anchor = None

    def sigma(self, phi, psi):
        """Slip coordinate of the outer contact, ``S(phi) + r (phi + psi)`` (m): its rate is the
        slip while rho = R(phi) (the penetration makes it ~1e-4 relative off, as on a circle)."""
        return self.edge.arc_length_at(phi) + self.group.roller_radius * (phi + psi)

    def _edge(self, xm, q, q_t, side: float):
        """:func:`edge_kinematics` of the outer (side 1) or inner (-1) edge; the inner edge is
        the outer one ``slot_clearance`` inside along its normal (to O(clearance^2 kappa),
        ~5e-9 m)."""
        phi, e = q[self.i_phi], self.edge
        out = edge_kinematics(xm, q[self.i_rho], q_t[self.i_rho], q_t[self.i_phi], q_t[self.i_phi] + q_t[self.i_psi],
                              e.radius_at(phi), e.slope_at(phi), self.group.roller_radius, side,
                              ratio=e.ratio_at(phi), inverse_norm=e.inverse_norm_at(phi))
        if side < 0.0:
            out = (out[0] - self.group.slot_clearance,) + out[1:]
        return out

    def penetration(self, xm, q, key: str):
        """One of the penetrations of :meth:`quantities` (m), without the rest: the engine's
        run-time checks evaluate it in Python every 10th step."""
        rho, phi = q[self.i_rho], q[self.i_phi]
        if key == "cap_penetration":
            return cap_penetration(xm, rho, phi, self.ends, 0.5 * self.group.slot_clearance)[0]
        outer = (rho - self.edge.radius_at(phi)) * self.edge.inverse_norm_at(phi)
        return outer if key == "penetration" else -outer - self.group.slot_clearance

    def outer(self, xm, q, q_t):
        """Outer-edge penetration (m), its rate (m/s) and the slip at the contact (m/s)."""
        pen, pen_rate, slip, _, _ = self._edge(xm, q, q_t, 1.0)
        return pen, pen_rate, slip

    def inner(self, xm, q, q_t):
        """Inner-edge penetration, m."""
        return self._edge(xm, q, q_t, -1.0)[0]

    def cap(self, xm, q, q_t):
        """End-cap penetration (m) and its rate (m/s)."""
        pen, _, _, rate = cap_penetration(xm, q[self.i_rho], q[self.i_phi], self.ends, 0.5 * self.group.slot_clearance,
                                          q_t[self.i_rho], q_t[self.i_phi])
        return pen, rate

    @property
    def travel_bounds(self) -> tuple[float, float]:
        """The polar angles of the caps' centres (the travel's ends), rad."""
        return self.ends[0][0], self.ends[1][0]

    def travel(self, xm, q):
        """Fraction of the way to the nearer slot end (1 = at ``max_travel``), by the polar angle
        of the caps' centres."""
        (lo, _), (hi, _) = self.ends
        phi = q[self.i_phi]
        return xm.where(phi >= 0.0, phi / hi, phi / lo)

    def forces(self, xm, t, q, q_t):
        g = self.group
        r, s = g.roller_radius, self.scale
        rho, phi, psi = q[self.i_rho], q[self.i_phi], q[self.i_psi]
        # outer edge: normal force -f_n n, stick-slip friction along t
        pen, pen_rate, slip, gg, n_len = self._edge(xm, q, q_t, 1.0)
        fo = self.on_edge(xm, q, normal_force(xm, pen, pen_rate, g.contact))
        width = g.friction.max_stiction_deformation
        creep = xm.minimum(xm.maximum(self.sigma(phi, psi) - self.anchor.current, xm.real(-width)), xm.real(width))
        ft = friction_force(xm, slip, creep, fo, g.friction)
        q_rho, q_phi, q_psi = edge_generalised_forces(rho, gg, n_len, fo, ft, r, 1.0)
        # inner edge: regularised Coulomb; out of contact where() skips it in the recorded
        # expression (Exudyn's IfThenElse is lazy, its trees share no subexpressions)
        inner, inner_rate, inner_slip, _, _ = self._edge(xm, q, q_t, -1.0)
        fi = self.on_edge(xm, q, normal_force(xm, inner, inner_rate, g.contact))
        fti = coulomb_force(xm, inner_slip, fi, g.friction.dynamic, g.friction.transition_velocity)
        i_rho, i_phi, i_psi = edge_generalised_forces(rho, gg, n_len, fi, fti, r, -1.0)
        touching = fi > 0.0
        zero = xm.real(0.0)
        q_rho = q_rho + xm.where(touching, i_rho, zero)
        q_phi = q_phi + xm.where(touching, i_phi, zero)
        q_psi = q_psi + xm.where(touching, i_psi, zero)
        # end caps: pushed back toward the cap centre (only inside a cap: elsewhere fc = 0),
        # damped by the contact law on the penetration rate (an impact loses energy)
        cap, ur, up, cap_rate = cap_penetration(xm, rho, phi, self.ends, 0.5 * g.slot_clearance, q_t[self.i_rho],
                                                q_t[self.i_phi])
        fc = normal_force(xm, cap, cap_rate, g.contact)
        in_cap = cap > 0.0
        q_rho = q_rho - xm.where(in_cap, fc * ur, zero)
        q_phi = q_phi - xm.where(in_cap, fc * up * rho, zero)
        return [(self.i_rho, s * q_rho), (self.i_phi, s * q_phi), (self.i_psi, s * q_psi)]


class _PathRollingContact:
    """The two rollers of one rolling pendulum: contact forces recovered from the motion
    (:func:`cpva_mbs.contact.rolling_path.path_rolling_contact_forces`, per real pendulum) and
    the conditions under which rolling holds, as roller_slot's rolling model: a roller lifting
    off (normal force <= 0), sliding (friction use >= 1), or the rollers reaching their slot
    ends (``|s| >= max_travel``; both at once, ``roller`` "both"). The field ``gravity`` (m/s^2,
    ground frame, or None) enters turned into the frame of the pendulum at ``angle`` (rad) on
    the carrier (:func:`cpva_mbs.contact.rolling.pendulum_frame_gravity`)."""

    CONDITIONS = (
        ("normal_force", "lifts off its slot edge (normal force {value:.4g} N <= 0)"),
        ("friction_use", "would slide (friction use |F_t|/(mu_s F_n) = {value:.4g} >= 1)"),
    )

    def __init__(self, group: RollerPathGroup, name: str, index: int, carrier, angle: float = 0.0,
                 gravity: tuple[float, float] | None = None):
        self.group, self.name, self.index, self.carrier = group, name, index, carrier
        self.angle, self.gravity = float(angle), gravity

    def register(self, tree: TreeSystem) -> None:
        tree.recoveries.append(self.recover)
        tree.motion_checks.append(self.check)
        for roller in "AB":
            tree.groups.setdefault("rollers", []).append(f"{self.name}.{roller}")

    def kinematics(self, s):
        """:class:`cpva_mbs.contact.rolling_path.PathRollingKinematics` at arc lengths ``s``
        (m, array): G and the roller centres on the exact path (pendulum frame, radial line
        +y) and the load-bearing edges' outward normal there (the path's normal,
        :meth:`cpva_mbs.design.slots.paths.CentrePath.normal`: the polar edges' ``(e_rho - g
        e_phi)/sqrt(1 + g^2)`` of the penalty model, to its fit's 1e-10)."""
        from cpva_mbs.contact.rolling_path import PathRollingKinematics

        g, path = self.group, self.group.path()
        s = np.asarray(s, float)
        p, dp, ddp = path.point(s), path.derivative(s), path.second_derivative(s)
        e_r, e_t = np.array([0.0, 1.0]), np.array([-1.0, 0.0])
        h, d = g.half_spacing, g.mass_offset
        return PathRollingKinematics((p - d * e_r, dp, ddp), (p + h * e_t, dp, ddp), (p - h * e_t, dp, ddp),
                                     path.normal(s))

    def recover(self, t, q, q_t, q_tt) -> dict:
        from cpva_mbs.contact.rolling import pendulum_frame_gravity
        from cpva_mbs.contact.rolling_path import path_rolling_contact_forces

        g = self.group
        w = sum(c * q_t[i] for i, c in self.carrier)
        w_t = sum(c * q_tt[i] for i, c in self.carrier)
        s, s_t, s_tt = (np.asarray(x[self.index], float) for x in (q, q_t, q_tt))
        field = None
        if self.gravity is not None:
            field = pendulum_frame_gravity(self.gravity, sum(c * np.asarray(q[i], float) for i, c in self.carrier),
                                           self.angle)
        f = path_rolling_contact_forces(self.kinematics(s), w, w_t, s_t, s_tt, body_mass=g.mass,
                                        body_inertia=g.inertia, roller_mass=g.roller_mass,
                                        roller_inertia=g.roller_inertia, roller_radius=g.roller_radius,
                                        damping=g.damping, gravity=field)
        p, mu = g.contact, g.friction.static
        travel = np.abs(s) / g.max_travel
        out = {f"{self.name}.tangential_residual": f["tangential_residual"], f"{self.name}.slot_travel": travel}
        for roller in "AB":
            out.update(rolling_roller_signals(f"{self.name}.{roller}", f[f"normal_{roller}"],
                                              f[f"tangential_{roller}"], travel, p, mu))
        return out

    def check(self, t, signals):
        first = first_rolling_violation(self.name, t, signals, self.CONDITIONS)
        values = signals[f"{self.name}.slot_travel"]
        bad = np.flatnonzero(values >= 1.0)
        if bad.size and (first is None or bad[0] < first[0]):
            i = int(bad[0])
            first = (i, {"kind": "rolling", "pendulum": self.name, "roller": "both", "condition": "slot_travel",
                         "message": (f"{self.name}: the rollers reach their slot ends (travel {float(values[i]):.4g} "
                                     f"of max_travel = {self.group.max_travel:g} m) at t = {t[i]:.6g} s")})
        return first
