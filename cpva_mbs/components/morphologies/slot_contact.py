"""The ``[absorbers.contact]`` and ``[absorbers.friction]`` tables that the roller morphologies
(``roller_slot``, ``roller_path``) share: their checks, their reading from a model file and their
writing back, so that both groups accept the same keys with the same defaults (the paper's law),
and their ``"auto"`` contact model (:class:`RollingThenPenalty`).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from cpva_mbs.contact.friction import FrictionParameters
from cpva_mbs.contact.normal import ContactParameters
from cpva_mbs.model import checks
from cpva_mbs.model.reader import Section
from cpva_mbs.model.labels import pendulum_label
from cpva_mbs.core.options import GA_PERIOD_ERROR_FACTOR
from cpva_mbs.mechanics.shapes import circle, place, plate, polygon, polyline
from cpva_mbs.contact.states import ROLLING as CONTACT_ROLLING

SLOT_CLEARANCE = 2e-5
"""m: the default slot width minus roller diameter of both roller groups (the roller's play
between the outer and the inner edge)."""


def check_contact_friction(contact: ContactParameters, friction: FrictionParameters) -> None:
    """Raise a :class:`~cpva_mbs.core.errors.ModelError` naming the field when a contact or friction
    parameter is of the wrong type or sign (stiffness in N/m^exponent, velocities in m/s,
    deformations in m)."""
    c = checks.instance(contact, ContactParameters, "contact")
    checks.number(c.stiffness, "contact.stiffness", positive=True, unit="N/m^exponent")
    checks.number(c.exponent, "contact.exponent", positive=True)
    checks.number(c.damping, "contact.damping", nonnegative=True)
    checks.number(c.damping_exponent, "contact.damping_exponent", positive=True)
    checks.number(c.indentation_exponent, "contact.indentation_exponent", nonnegative=True)
    f = checks.instance(friction, FrictionParameters, "friction")
    checks.number(f.static, "friction.static", nonnegative=True)
    checks.number(f.dynamic, "friction.dynamic", nonnegative=True)
    checks.number(f.transition_velocity, "friction.transition_velocity", positive=True, unit="m/s")
    checks.number(f.max_stiction_deformation, "friction.max_stiction_deformation", positive=True, unit="m")


def read_contact_friction(sec: Section) -> tuple[ContactParameters, FrictionParameters]:
    """The group's optional ``contact`` and ``friction`` sub-tables; a missing table or key keeps
    the paper's value (:meth:`ContactParameters.paper`, :meth:`FrictionParameters.paper`)."""
    contact = ContactParameters.paper()
    c_sec = sec.section("contact", required=False)
    if c_sec is not None:
        contact = ContactParameters(
            stiffness=c_sec.number("stiffness", contact.stiffness, positive=True, unit="N/m^exponent"),
            exponent=c_sec.number("exponent", contact.exponent, positive=True),
            damping=c_sec.number("damping", contact.damping, nonnegative=True),
            damping_exponent=c_sec.number("damping_exponent", contact.damping_exponent, positive=True),
            indentation_exponent=c_sec.number("indentation_exponent", contact.indentation_exponent,
                                              nonnegative=True),
        )
        c_sec.done()
    friction = FrictionParameters.paper()
    f_sec = sec.section("friction", required=False)
    if f_sec is not None:
        friction = FrictionParameters(
            static=f_sec.number("static", friction.static, nonnegative=True),
            dynamic=f_sec.number("dynamic", friction.dynamic, nonnegative=True),
            transition_velocity=f_sec.number("transition_velocity", friction.transition_velocity, positive=True,
                                             unit="m/s"),
            max_stiction_deformation=f_sec.number("max_stiction_deformation", friction.max_stiction_deformation,
                                                  positive=True, unit="m"),
        )
        f_sec.done()
    return contact, friction


def contact_friction_tables(contact: ContactParameters, friction: FrictionParameters) -> dict:
    """The ``contact`` and ``friction`` sub-tables of a group's ``to_dict`` (model-file keys, SI)."""
    c, f = contact, friction
    return {"contact": {"stiffness": c.stiffness, "exponent": c.exponent, "damping": c.damping,
                        "damping_exponent": c.damping_exponent, "indentation_exponent": c.indentation_exponent},
            "friction": {"static": f.static, "dynamic": f.dynamic, "transition_velocity": f.transition_velocity,
                         "max_stiction_deformation": f.max_stiction_deformation}}


class RollingThenPenalty:
    """Mixin of the roller groups (dataclasses with ``contact_model`` and ``tuning_order``
    fields, :meth:`predicted_linear_order` and :meth:`highest_frequency_order`): the ``"auto"``
    model (rolling first, then penalty: ``simulate`` hands over), the penalty model's solver
    and its step."""

    NUMERICAL_DETUNING_FRACTION = 0.1
    """The penalty model's step keeps generalized-alpha's numerical detuning below this
    fraction of the design's own mistuning |n/n_target - 1| ..."""
    NUMERICAL_DETUNING_MAX = 2e-6
    """... and never above this. Measured on the paper's six CS cases (40 s,
    docs/dev/roller-slot-study.md §7): at 7e-6 (order-2 groups at 5e-5 s) the divergent
    order-2 case's %Att was 0.56 points from its step-extrapolated value (~8e4 points per unit
    detuning; the order-1 cases ~2e3-6e3), beyond the 0.2-point requirement; 2e-6 gives
    order-2 groups 2.5e-5 s (1.75e-6) and order-1 groups 5e-5 s (1.8e-6) ..."""
    NUMERICAL_DETUNING_MIN = 1e-6
    """... nor below this (a floor, so that a perfectly tuned design keeps a finite step)."""

    event_model = "penalty"
    """The model ``"auto"`` hands over to (a group with an ``event_model`` field sets its own)."""

    HANDBACK_FRICTION_USE = 0.8
    """The penalty model hands a pendulum back to rolling only while every roller's friction
    use |F_t|/(mu_s F_n) stays below this (and the other conditions of its contact's
    ``rolling_margin``: on the outer edge, sticking, clear of the caps) ..."""
    HANDBACK_TRAVEL = 0.95
    """... and its travel below this fraction of the way to the slot ends, so that the rolling
    model does not meet its own limits (friction use 1, travel 1) straight away."""

    def neighbour_slot_gap(self) -> float | None:
        """Smallest distance (m) between this group's slots and those of the neighbouring
        pendulum on the carrier (:func:`cpva_mbs.design.slots.neighbour_separation` at the
        pendula's spacing 2 pi / count); <= 0 when they overlap; None for a single pendulum."""
        from cpva_mbs.design.slots import neighbour_separation

        if self.count < 2:
            return None
        return neighbour_separation(self.cut_slots(), 2.0 * math.pi / self.count)

    @staticmethod
    def slot_outline_shapes(slots) -> list:
        """Each slot's outline (edges and end caps, tag: the slot's name), its roller-centre path
        and its end caps as the stops of the travel (pendulum frame, m)."""
        shapes = []
        for slot in slots:
            shapes.append(polygon(slot.outline(), "slot", slot.name))
            shapes.append(polyline(slot.path.point(np.linspace(slot.s_min, slot.s_max, 121)), "path", slot.name))
            shapes.append(polyline(slot.cap_min, "stop", slot.name))
            shapes.append(polyline(slot.cap_max, "stop", slot.name))
        return shapes

    def roller_pendulum_shapes(self, a, b, g, name: str, pendulum: int) -> list:
        """The drawing of one roller pendulum (rotor frame, m) from its roller centres ``a``,
        ``b`` and centroid ``g`` (m) in the group's central frame: its slots
        (``slot_shapes()``), the body (a plate on the roller centres), the rollers (tags
        ``f"{name}.A"``, ``".B"``, the prefix of their signals) and their pins, placed at the
        pendulum's angular position."""
        pin = 0.25 * self.roller_radius
        shapes = list(self.slot_shapes()) + [
            plate(a, b, g, "body", name),
            circle(a, self.roller_radius, "roller", f"{name}.A"),
            circle(b, self.roller_radius, "roller", f"{name}.B"),
            circle(a, pin, "pivot"),
            circle(b, pin, "pivot"),
        ]
        return place(shapes, self.pendulum_angles()[int(pendulum)])

    CONTACT_STEPS_PER_PERIOD = 16
    """Steps per period of the pendulum's normal contact mode (the body on its two rollers'
    edge stiffness, linearised at the static load) that the detailed models take while they
    simulate contact events mid-run (:meth:`event_step`): impacts, lift-off and landings are
    that mode's motion. Measured on the first end-cap strike of the saturation scenario
    (models/contact_events, the ramp cut to 0.05 s): roller A's peak force is 803.4 N at 16,
    802.7 N at 32 and 803.2 N at 48 steps (0.1 %), but 788.9 N at 12 (1.8 % low)."""

    def event_step(self, speed: float) -> float:
        """Step (s) of the penalty model's stretches within an ``"auto"`` run at rotor speed
        ``speed`` (rad/s): the normal contact mode's period 2 pi sqrt((m_G + 2 m_r) /
        (2 k_lin)) over :attr:`CONTACT_STEPS_PER_PERIOD`, k_lin = dF/d(delta) at the static
        load (at least 1 % of the load at 1000 rpm, so that a slow rotor keeps a finite step),
        and never above :meth:`max_step` (its period-error budget)."""
        from cpva_mbs.contact.normal import linearized_stiffness

        _, force = self.static_loads(max(speed, 0.1 * 1000.0 * math.pi / 30.0))
        k_lin = linearized_stiffness(force, self.contact)
        period = 2.0 * math.pi * math.sqrt(self.moving_mass / (2.0 * k_lin))
        step = period / self.CONTACT_STEPS_PER_PERIOD
        budget = self.with_contact_model("penalty").max_step(speed)
        return min(step, budget) if budget is not None else step

    def creep_for(self, tangential_force: float, normal_force: float) -> float:
        """Stiction creep (m) at which the friction law at zero slip carries
        ``tangential_force`` (N) under ``normal_force`` (N): F_t = -mu_s F_n S(creep/Delta_max)
        with S(x) = sin(3 asin(x/2)), so creep = 2 Delta_max sin(asin(y)/3), y = -F_t/(mu_s F_n)
        (clipped to the law's capacity; 0 without load or friction). The hand-over's stiction
        anchors (``to_penalty_state``, ``expand_rolling``) carry the recovered friction force
        with it."""
        f = self.friction
        if not normal_force > 0.0 or f.static <= 0.0:
            return 0.0
        y = min(max(-float(tangential_force) / (f.static * float(normal_force)), -1.0), 1.0)
        return 2.0 * f.max_stiction_deformation * math.sin(math.asin(y) / 3.0)

    # -- the contact-event model, shared by the roller groups ------------------------------
    EVENT_LINKS = ("X", "Y", "gamma", "spinA", "spinB")
    """Suffixes of the event model's coordinates: roller A's centre (m), the body's rotation
    and each roller's spin relative to the rotor (rad)."""
    BAUMGARTE_RATE = 2000.0
    """1/s: a rolling roller's slip drift decays at this rate (the constraint is held on the
    accelerations; ~20 explicit steps)."""

    def build_event_pendulum(self, tree, mount: int, name: str, scale: float, delta0: float,
                             angle: float | None = None) -> None:
        """One contact-event pendulum (:class:`cpva_mbs.mechanics.EventBody`): five massless
        coordinates on the carrier, started where the penalty model starts
        (:meth:`event_start`), the group's ``event_parameters`` and ``EVENT_KIND``; a
        penetration beyond ``max_penetration`` into an outer edge fails the run; the swing
        channel is link A's travel linearised about the central pose (exact in the results of
        ``simulate``, which keep the penalty model's layout).

        With ``tree.gravity`` (m/s^2, ground frame) the parameters carry the pendulum's weight
        at its angular position ``angle`` (rad; None: that of the pendulum the name's index
        ``"<group>.<k>"`` gives, :meth:`pendulum_angles`), through
        :func:`cpva_mbs.contact.roller_events.with_gravity`. A pendulum that stands for others
        (``scale`` != 1) cannot: each feels its weight at its own angle, so gravity needs
        ``simulate_each = true`` (a :class:`~cpva_mbs.core.errors.ModelError` otherwise)."""
        from cpva_mbs.contact.roller_events import with_gravity
        from cpva_mbs.mechanics import Channel, EventBody, Link

        parameters = self.event_parameters()
        gravity = tree.gravity
        if gravity is not None and (gravity[0] != 0.0 or gravity[1] != 0.0):
            if scale != 1.0:
                from cpva_mbs.core.errors import ModelError

                raise ModelError(f"expected true with gravity and contact_model = 'events' (each of the "
                                 f"{self.count} pendula feels its weight at its own angle), got false",
                                 field=f"{name.rpartition('.')[0] or name}.simulate_each")
            if angle is None:
                angle = self.pendulum_angles()[int(name.rpartition(".")[2])]
            parameters = with_gravity(parameters, gravity, angle)
        start = self.penalty_to_events(name, self.event_start(name, delta0))
        index = []
        for suffix in self.EVENT_LINKS:
            q0, v0 = start[f"{name}.{suffix}"]
            index.append(tree.add_link(Link(f"{name}.{suffix}", mount, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 0.0,
                                            q0=q0, v0=v0)))
        body = EventBody(name, tree.channels["rotor"].terms, tuple(index), parameters, scale,
                         np.zeros(2, np.int64), kind=self.EVENT_KIND)
        tree.event_bodies.append(body)
        for roller in "AB":
            tree.groups.setdefault("rollers", []).append(f"{name}.{roller}")
        _, _, _, _, th_a, _ = self._chain_geometry()
        t_a = np.array([-math.sin(th_a), math.cos(th_a)]) * self.event_swing_scale()
        tree.add_channel(name, Channel(((index[0], float(t_a[0])), (index[1], float(t_a[1])))), role="swing")
        bound = self.max_penetration
        ix, iy, ig = index[0], index[1], index[2]
        _, _, A, B, _, _ = self._chain_geometry()
        arm = (float(B[0] - A[0]), float(B[1] - A[1]))  # plain floats: the checks run in Python every 10th step

        def centre(xm, q, j):
            if j == 0:
                return q[ix], q[iy]
            c, s_ = xm.cos(q[ig]), xm.sin(q[ig])
            return q[ix] + c * arm[0] - s_ * arm[1], q[iy] + s_ * arm[0] + c * arm[1]

        for j, tag in enumerate("AB"):
            def outer(xm, t, q, q_t, j=j):
                return self.outer_penetration(xm, j, *centre(xm, q, j)) - bound

            tree.checks.append((f"{name}.{tag}: penetration {{value:.3g}} m beyond max_penetration = {bound:g} m into "
                                f"the outer edge at t = {{time:.6g}} s (roller leaving its slot, or contact too soft)",
                                outer))
        frame = self._rolling_margin_frame()
        tree.handback[name] = [lambda xm, t, q, q_t, body=body: self.events_rolling_margin(body, q, frame)]

    def slot_centres(self) -> tuple:
        """The centres (m, pendulum frame) of roller A's and roller B's slot chains, as plain
        floats ``((x_A, y_A), (x_B, y_B))`` (computed once per group)."""
        if "slot_centres" not in self._cache:
            a0, b0, *_ = self._chain_geometry()
            self._cache["slot_centres"] = ((float(a0[0]), float(a0[1])), (float(b0[0]), float(b0[1])))
        return self._cache["slot_centres"]

    def _rolling_margin_frame(self) -> tuple:
        """Link A's pivot (m), its angle at the central pose (rad), the travel bounds (rad) of
        :meth:`events_rolling_margin` and the event model's ``AUX`` and ``ROLLING``, computed
        once per pendulum."""
        from cpva_mbs.contact.roller_events import AUX, ROLLING

        a0, _, _, _, th_a, _ = self._chain_geometry()
        lo, hi = self.event_travel_bounds()
        return float(a0[0]), float(a0[1]), float(th_a), float(lo), float(hi), AUX, ROLLING

    def events_rolling_margin(self, body, q, frame: tuple | None = None) -> float:
        """> 0 when ideal rolling would hold again for the event pendulum ``body`` (its state
        at the start of the current step, ``body.aux``/``body.modes``): both rollers rolling on
        their outer edges (a normal force, clear of the caps and off the inner edges), friction
        use below :attr:`HANDBACK_FRICTION_USE`, link A within :attr:`HANDBACK_TRAVEL` of its
        travel; else -1."""
        ax, ay, th_a, lo, hi, width, rolling = frame if frame is not None else self._rolling_margin_frame()
        # plain lists: reading numpy elements one by one costs more than the test
        aux, modes, mu, clr = body.aux.tolist(), body.modes.tolist(), self.friction.static, self.slot_clearance
        for j in range(2):
            b = j * width
            if modes[j] != rolling or aux[b + 2] <= 0.0 or aux[b + 8] > 0.0 or aux[b] < -clr + 1e-12:
                return -1.0
            if abs(aux[b + 4]) >= self.HANDBACK_FRICTION_USE * mu * aux[b + 2]:
                return -1.0
        x, y = q[body.coordinates[0]], q[body.coordinates[1]]
        phi = math.atan2(y - ay, x - ax) - th_a
        travel = phi / hi if phi >= 0.0 else phi / lo
        return 1.0 if travel < self.HANDBACK_TRAVEL else -1.0


    def penalty_to_events(self, name: str, links: dict) -> dict:
        """The event model's state of pendulum ``name`` from the penalty model's
        (``{link name: (q, v)}`` both): the same positions and rates in the other coordinates."""
        a0, _, _, _, th_a, _ = self._chain_geometry()
        phi, phi_t = links[f"{name}.phiA"]
        rho, rho_t = links[f"{name}.rhoA"]
        b, b_t = links[f"{name}.body"]
        psi_a, psi_a_t = links[f"{name}.rollerA"]
        phi_b, phi_b_t = links[f"{name}.phiB"]
        psi_b, psi_b_t = links[f"{name}.rollerB"]
        ang = th_a + phi
        u, un = np.array([math.cos(ang), math.sin(ang)]), np.array([-math.sin(ang), math.cos(ang)])
        c = a0 + rho * u
        c_t = rho_t * u + rho * phi_t * un
        return {f"{name}.X": (float(c[0]), float(c_t[0])), f"{name}.Y": (float(c[1]), float(c_t[1])),
                f"{name}.gamma": (phi + b, phi_t + b_t), f"{name}.spinA": (phi + psi_a, phi_t + psi_a_t),
                f"{name}.spinB": (phi_b + psi_b, phi_b_t + psi_b_t)}

    def events_to_penalty(self, name: str, columns: dict) -> dict:
        """The penalty model's coordinates of pendulum ``name`` (``{link name: (q, q_t, q_tt)}``,
        arrays or floats) from the event model's, the inverse of :meth:`penalty_to_events`
        (with the accelerations)."""
        a0, b0, A, B, th_a, th_b = self._chain_geometry()
        arm = B - A
        x, y, gam, sa, sb = (columns[f"{name}.{k}"] for k in self.EVENT_LINKS)
        cg, sg = np.cos(gam[0]), np.sin(gam[0])
        rb = (cg * arm[0] - sg * arm[1], sg * arm[0] + cg * arm[1])
        jrb = (-rb[1], rb[0])
        # roller centres relative to their slot centres, with rates and accelerations
        da = (x[0] - a0[0], y[0] - a0[1]), (x[1], y[1]), (x[2], y[2])
        db = ((x[0] + rb[0] - b0[0], y[0] + rb[1] - b0[1]),
              (x[1] + gam[1] * jrb[0], y[1] + gam[1] * jrb[1]),
              (x[2] + gam[2] * jrb[0] - gam[1] ** 2 * rb[0], y[2] + gam[2] * jrb[1] - gam[1] ** 2 * rb[1]))

        def polar(d, theta):
            (px, py), (vx, vy), (ax, ay) = d
            rho = np.sqrt(px * px + py * py)
            rho_t = (px * vx + py * vy) / rho
            phi_t = (px * vy - py * vx) / rho**2
            rho_tt = (px * ax + py * ay) / rho + (vx * vx + vy * vy - rho_t**2) / rho
            phi_tt = (px * ay - py * ax) / rho**2 - 2.0 * rho_t * phi_t / rho
            return (np.arctan2(py, px) - theta, phi_t, phi_tt), (rho, rho_t, rho_tt)

        phi_a, rho_a = polar(da, th_a)
        phi_b, rho_b = polar(db, th_b)

        def minus(a, b):
            return tuple(ai - bi for ai, bi in zip(a, b))

        return {f"{name}.phiA": phi_a, f"{name}.rhoA": rho_a, f"{name}.rollerA": minus(sa, phi_a),
                f"{name}.body": minus(gam, phi_a), f"{name}.phiB": phi_b, f"{name}.rhoB": rho_b,
                f"{name}.rollerB": minus(sb, phi_b)}

    def pendulum_names(self, label: str) -> list[str]:
        """Names of the simulated pendula (their swing channels) of this group built as
        ``label``: one representative, or each with ``simulate_each``."""
        return [pendulum_label(label, k) for k in range(self.count if self.simulate_each else 1)]

    def attempts(self) -> tuple:
        """``"auto"``: the rolling model, then the penalty model; otherwise this group."""
        if self.contact_model == "auto":
            return (self.with_contact_model("rolling"), self.with_contact_model("penalty"))
        return (self,)

    def with_contact_model(self, contact_model: str):
        """This group with another contact model (``"rolling"``, ``"penalty"`` or ``"auto"``)."""
        return dataclasses.replace(self, contact_model=contact_model)

    @property
    def preferred_solver(self) -> str | None:
        """Penalty contact needs the implicit generalized-alpha solver (the pins to the rollers
        close kinematic loops); the rolling model runs on the explicit default."""
        return "generalized_alpha" if self.contact_model == "penalty" else None

    def target_order(self, excitation_orders=()) -> float | None:
        """The order this group is tuned to: ``tuning_order`` when given, else the excitation
        order nearest to its linear order (None without either)."""
        if self.tuning_order is not None:
            return float(self.tuning_order)
        return super().target_order(excitation_orders)  # type: ignore[misc]  # AbsorberGroup's

    def numerical_detuning_budget(self, excitation_orders=()) -> float:
        """Largest relative period error (omega h)^2/12 the penalty model's step may cause:
        :attr:`NUMERICAL_DETUNING_FRACTION` x the mistuning, within
        [:attr:`NUMERICAL_DETUNING_MIN`, :attr:`NUMERICAL_DETUNING_MAX`]."""
        target = self.target_order(excitation_orders)
        mistuning = abs(self.predicted_linear_order() / target - 1.0) if target else math.inf
        return min(max(self.NUMERICAL_DETUNING_FRACTION * mistuning, self.NUMERICAL_DETUNING_MIN),
                   self.NUMERICAL_DETUNING_MAX)

    def max_step(self, speed: float, excitation_orders=()) -> float | None:
        """Penalty model: the step (s) whose numerical detuning (n Omega h)^2/12, n the
        :meth:`highest_frequency_order` at the rotor speed ``speed`` (rad/s), equals
        :meth:`numerical_detuning_budget`. Rolling model, or a rotor at rest (no swing
        frequency to resolve): None."""
        if self.contact_model != "penalty" or speed <= 0.0:
            return None
        budget = self.numerical_detuning_budget(excitation_orders)
        # generalized-alpha at its default spectral radius: period error GA_PERIOD_ERROR_FACTOR (omega h)^2/12
        return math.sqrt(12.0 * budget / GA_PERIOD_ERROR_FACTOR) / (self.highest_frequency_order() * speed)


def rolling_roller_signals(key: str, normal, tangential, travel, contact, mu_s: float) -> dict:
    """The signals of roller ``key`` recovered from the rolling model (arrays over the samples):
    its normal and tangential force (N), friction use |F_t| / (mu_s F_n) (inf without load),
    slot travel (1 = at its end), the contact law's deflection under that force (m; the rolling
    model itself is rigid), zero slip and the rolling state (the model's assumption)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(normal > 0.0, np.abs(tangential) / (mu_s * np.maximum(normal, 1e-300)), np.inf)
    return {f"{key}.normal_force": normal, f"{key}.tangential_force": tangential, f"{key}.friction_use": use,
            f"{key}.slot_travel": travel,
            f"{key}.penetration": (np.maximum(normal, 0.0) / contact.stiffness) ** (1.0 / contact.exponent),
            f"{key}.slip_velocity": np.zeros_like(normal),
            f"{key}.contact_state": np.full_like(normal, float(CONTACT_ROLLING))}


def first_rolling_violation(pendulum: str, t, signals, conditions):
    """The first sample at which a rolling pendulum's roller breaks one of ``conditions``
    (``(signal, text)``: ``normal_force`` <= 0, any other signal >= 1), as a motion check
    returns it (:attr:`cpva_mbs.mechanics.TreeSystem.motion_checks`): ``(index, details)`` or
    None; ``signals["<pendulum>.<roller>.<signal>"]`` for rollers A and B."""
    first = None
    for roller in "AB":
        key = f"{pendulum}.{roller}"
        for signal, text in conditions:
            values = signals[f"{key}.{signal}"]
            bad = np.flatnonzero(values <= 0.0) if signal == "normal_force" else np.flatnonzero(values >= 1.0)
            if bad.size and (first is None or bad[0] < first[0]):
                i = int(bad[0])
                condition = text.format(value=float(values[i]))
                first = (i, {
                    "kind": "rolling",
                    "pendulum": pendulum,
                    "roller": roller,
                    "condition": signal,
                    "message": (f"{pendulum}: roller {roller} {condition} at t = {t[i]:.6g} s: ideal rolling does "
                                "not hold (contact_model = 'auto', 'events' or 'penalty' simulates it)"),
                })
    return first


def carrier_speed(tree, mount: int) -> float:
    """Initial absolute speed (rad/s) of link ``mount`` of ``tree`` (a
    :class:`~cpva_mbs.mechanics.TreeSystem`): the sum of the initial joint rates down to it,
    the speed at which the roller groups size their static contact loads."""
    speed, index = 0.0, mount
    while index >= 0:
        speed += tree.links[index].v0
        index = tree.links[index].parent
    return speed
