"""The start-up driveline (:class:`~cpva_mbs.components.rotors.driveline.DrivelineRotor`) built into a
solver-neutral tree: one root link per lumped body (its absolute angle, rad), the channels,
the per-step states (DMF hysteresis anchor, starter engagement, ignition), the governor's
virtual coordinates and one force kernel, :class:`DrivelineForces`, for the shafts, the DMF,
the starter, the cylinders and the governor (the module docstring of
:mod:`cpva_mbs.components.rotors.driveline` describes each). SI units throughout.

Engine stop (the rotor's ``key_off_time``): the kernel multiplies the fuel command, the
starter torque and the governor integrator's rate by ``running(t)``, 1 before the key-off
and 0 from it on (an expression of the time, exact at every solver stage). After the key-off
the cylinders are motored: compression and expansion of the trapped charge and the gas
exchange at the intake and exhaust pressures, as functions of the crank angle alone
(:mod:`cpva_mbs.powertrain.engine_torque`), so a crank that swings back on its last
compression re-expands the same charge along the same curve; the reciprocating inertia's
torque holds for either direction of rotation. Without a key-off the kernel is the same
expressions as an engine that runs to the end.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from cpva_mbs.core.errors import ModelError
from cpva_mbs.mechanics import Channel, DiscreteState, Link, TreeSystem
from cpva_mbs.model.build_context import BuildContext
from cpva_mbs.components.rotors.base import RotorMount
from cpva_mbs.components.rotors.dmf_elements import play_update
from cpva_mbs.core.units import RPM_TO_RAD_S

if TYPE_CHECKING:  # annotations only
    from cpva_mbs.model.run_up import RunUp
    from cpva_mbs.powertrain.starter import Starter
    from cpva_mbs.components.rotors.driveline import DrivelineRotor

RUN_UP_SPEED_FILTER_REVOLUTIONS = 1.0
"""In a run-up the governor reads the ring-gear speed through a first-order low-pass whose time
constant tau is this many crank revolutions at the start speed, as an engine control measures
speed from crank-wheel segment times instead of the instantaneous speed, and compares it with
the reference through the same filter (:meth:`cpva_mbs.model.run_up.RunUp.filtered_speed`;
against the raw reference the filter's lag a tau on a ramp would put the speed 7 rpm ahead at
100 rpm/s). An order n of the speed is attenuated 1/|1 + i 2 pi n| at the start speed (8 %
for order 2), less as the speed rises. Left unfiltered, the proportional path modulates the
fuel by +-10 % at the firing order, in step with the cylinder pressure it scales, which moves
the mean gas torque 2.3 N m off the mean model's at 850 rpm on the start-up driveline
(measured; 0.45 N m with the filter) and changes the order-2 torque itself. On that driveline
the loop's slow pole stays at -2.4 rad/s; the filter's and the proportional path's combine into
-7.4 +- 10.2i rad/s (damping ratio 0.6)."""


# -- the state at t = 0 ------------------------------------------------------------------------
@dataclass(frozen=True)
class StartState:
    """The bodies' state at t = 0.

    Attributes
    ----------
    angle : float
        Crank angle, rad (0 = cylinder 1 at its firing TDC).
    speed : float
        Initial mean speed, rad/s.
    offsets : ndarray
        Each body's angle relative to ``angle``, rad (body order).
    speeds : ndarray
        Each body's speed, rad/s (body order).
    twist : float
        The DMF's twist, rad: where its hysteresis anchor starts.
    """

    angle: float
    speed: float
    offsets: np.ndarray
    speeds: np.ndarray
    twist: float


def start_state(rotor: "DrivelineRotor", context: BuildContext) -> StartState:
    """Every body at ``initial_speed_rpm`` and the crank angle, untwisted; in a run-up (the
    context's ``run_up``) the chain in its quasi-static state with the engine side on its
    firing ripple (:func:`run_up_start`)."""
    speed = rotor.initial_speed_rpm * RPM_TO_RAD_S
    angle = math.radians(rotor.initial_crank_angle_deg)
    if context.run_up is not None:
        return run_up_start(rotor, context, angle, speed)
    bodies = len(rotor.groups())
    return StartState(angle, speed, np.zeros(bodies), np.full(bodies, speed), 0.0)


def run_up_start(rotor: "DrivelineRotor", context: BuildContext, angle: float, speed: float) -> StartState:
    """The state a run-up starts in at crank angle ``angle`` (rad) and speed ``speed``
    (rad/s): the quasi-static chain under the ramp's acceleration if it starts at once
    (:meth:`~cpva_mbs.components.rotors.driveline.DrivelineRotor.quasi_static_angles`), the engine side
    on its periodic firing ripple (:meth:`~cpva_mbs.components.rotors.driveline.DrivelineRotor.firing_ripple`).

    Raises
    ------
    ModelError
        The run-up breaks a rule of the driveline's (its ``run_up_problem``).
    """
    run_up, carried = context.run_up, context.carried_inertia
    found = rotor.run_up_problem(run_up, carried)
    if found is not None:
        raise ModelError(found[1], field=found[0])
    start_rate = run_up.ramp_rate if run_up.hold == 0.0 else 0.0
    offsets, _ = rotor.quasi_static_angles(speed, start_rate, carried)
    ripple_speed, ripple_angle = rotor.firing_ripple(speed, rotor.run_up_fuel(speed, start_rate, carried), angle)
    secondary, primary = rotor.body_of(rotor.dmf_pair + 1), rotor.body_of(rotor.dmf_pair)
    engine_side = np.arange(len(offsets)) < secondary
    speeds = np.where(engine_side, speed + ripple_speed, speed)
    offsets = np.where(engine_side, offsets, offsets - ripple_angle)
    return StartState(angle, speed, offsets, speeds, float(offsets[secondary] - offsets[primary]))


# -- the fuel law --------------------------------------------------------------------------------
class IdleFuel:
    """The governor's start-up law: its own set-points (``target`` None) and a constant
    feed-forward fuel command ``feedforward``."""

    def __init__(self, feedforward: float) -> None:
        self.feedforward = feedforward

    def target(self, xm, t):
        """None: the governor follows its idle and after-start set-points."""
        return None

    def fuel_feedforward(self, xm, t):
        """The constant feed-forward fuel command."""
        return self.feedforward


class RunUpFuel:
    """A run-up's law: the governor follows the reference speed as the filtered measurement
    reads it (time constant ``filter_time``, s), with the feed-forward
    ``u_0 + per_speed * Omega_ref + per_rate * Omega_ref'``
    (:meth:`~cpva_mbs.components.rotors.driveline.DrivelineRotor.run_up_fuel_coefficients`)."""

    def __init__(self, rotor: "DrivelineRotor", run_up: "RunUp", carried_inertia: float, filter_time: float) -> None:
        self.run_up, self.filter_time = run_up, filter_time
        self.base, self.per_speed, self.per_rate = rotor.run_up_fuel_coefficients(carried_inertia)

    def target(self, xm, t):
        """The reference, rad/s, through the measurement's filter (no filter lag a tau)."""
        return self.run_up.filtered_speed(xm, t, self.filter_time)

    def fuel_feedforward(self, xm, t):
        """The feed-forward fuel command at time ``t`` (s)."""
        return self.base + self.per_speed * self.run_up.speed(xm, t) + self.per_rate * self.run_up.acceleration(xm, t)

    def speed_reference(self, xm, t, q, q_t):
        """Diagnostic: the reference speed, rad/s."""
        return self.run_up.speed(xm, t)

    def feedforward_diagnostic(self, xm, t, q, q_t):
        """Diagnostic: the feed-forward fuel command."""
        return self.fuel_feedforward(xm, t)


# -- the force kernel ------------------------------------------------------------------------------
class DrivelineForces:
    """The driveline's force kernel ``(xm, t, q, q_t) -> [(coordinate, torque)]`` and its
    diagnostics. The builder (:func:`build_driveline`) sets the states and the governor's
    virtual coordinates it adds; each stays None when absent."""

    def __init__(self, rotor: "DrivelineRotor", bodies: list[int]) -> None:
        self.primary, self.secondary = bodies[rotor.body_of(rotor.dmf_pair)], bodies[rotor.body_of(rotor.dmf_pair + 1)]
        self.ring = bodies[rotor.body_of(rotor.ring_gear)]
        dmf = rotor.dmf_coupling()
        self.couplings = [(bodies[a], bodies[b], k, c) for j, (a, b, k, c) in enumerate(rotor.couplings()) if j != dmf]
        self.spring, self.starter, self.engine, self.governor = rotor.arc_spring, rotor.starter, rotor.engine, rotor.governor
        self.anchor = self.engaged = self.ignition = None
        self.cylinders: list[tuple[int, float]] = []
        self.integral = self.clock = self.filtered = None
        self.filter_time = 0.0
        self.fuel: IdleFuel | RunUpFuel = IdleFuel(1.0)
        self.key_off = rotor.key_off_time

    def running(self, xm, t):
        """1 before the key-off (s) and 0 from it on; None without a key-off (the engine runs)."""
        if self.key_off is None:
            return None
        return xm.where(t < self.key_off, xm.real(1.0), xm.real(0.0))

    def _gated(self, xm, t, value):
        """``value`` times :meth:`running` (``value`` itself without a key-off)."""
        running = self.running(xm, t)
        return value if running is None else running * value

    # what the governor reads
    def since_firing(self, q_t):
        """Time since the first firing, s (the clock's rate), or None without a clock."""
        return q_t[self.clock] if self.clock is not None else None

    def measured(self, q_t):
        """The speed the governor reads, rad/s: the filtered ring-gear speed, or the raw one."""
        return q_t[self.filtered] if self.filtered is not None else q_t[self.ring]

    def fuel_command(self, xm, t, q_t):
        """The fuel command: the governor's, zero until ignition (ignition alone without one)."""
        if self.governor is None:
            return self._gated(xm, t, self.ignition.current)
        return self._gated(xm, t, self.ignition.current * self.governor.command(
            xm, self.measured(q_t), q_t[self.integral], self.fuel.fuel_feedforward(xm, t), self.since_firing(q_t),
            self.fuel.target(xm, t)))

    # the torques
    def dmf_torque(self, xm, t, q, q_t):
        """The arc springs' torque on the secondary, N m (diagnostic too)."""
        return self.spring.torque(xm, q[self.secondary] - q[self.primary], q_t[self.secondary] - q_t[self.primary],
                                  self.anchor.current if self.anchor is not None else 0.0)

    def starter_torque(self, xm, t, q, q_t):
        """The starter's torque on the ring gear, N m (diagnostic too)."""
        return self._gated(xm, t, self.starter.torque(xm, q_t[self.ring], self.engaged.current))

    def fuel_diagnostic(self, xm, t, q, q_t):
        """Diagnostic: the fuel command."""
        return self.fuel_command(xm, t, q_t)

    def engine_torque(self, xm, t, q, q_t):
        """Diagnostic: the cylinders' torque summed over the cranks, N m."""
        fuel = self.fuel_command(xm, t, q_t)
        total = 0.0
        for body, angle in self.cylinders:
            total = total + self.engine.cylinder_torque(xm, q[body] - angle, q_t[body], fuel)
        return total

    def __call__(self, xm, t, q, q_t):
        out = []
        for a, b, k, c in self.couplings:
            torque = k * (q[b] - q[a]) + c * (q_t[b] - q_t[a])
            out.append((a, torque))
            out.append((b, -torque))
        torque = self.dmf_torque(xm, t, q, q_t)
        out.append((self.secondary, torque))
        out.append((self.primary, -torque))
        if self.starter is not None:
            out.append((self.ring, self.starter_torque(xm, t, q, q_t)))
        if self.cylinders:
            self._engine_forces(xm, t, q, q_t, out)
        return out

    def _engine_forces(self, xm, t, q, q_t, out: list) -> None:
        """Append the cylinders' torques and the rates of the governor's virtual coordinates."""
        fuel = self.fuel_command(xm, t, q_t)
        for body, angle in self.cylinders:
            out.append((body, self.engine.cylinder_torque(xm, q[body] - angle, q_t[body], fuel)))
        if self.integral is not None:
            rate = self.governor.integrator_rate(xm, self.measured(q_t), q_t[self.integral],
                                                 self.fuel.fuel_feedforward(xm, t), self.since_firing(q_t),
                                                 self.fuel.target(xm, t))
            out.append((self.integral, self._gated(xm, t, self.ignition.current * rate)))
        if self.filtered is not None:
            out.append((self.filtered, (q_t[self.ring] - q_t[self.filtered]) * (1.0 / self.filter_time)))
        if self.clock is not None:
            out.append((self.clock, self.ignition.current))  # unit inertia: its rate is the time since firing

    # the same kernel as data, for compiled code
    def packed(self) -> tuple[np.ndarray, tuple]:
        """``(params, states)``: the kernel's data as one float array and the discrete states
        whose ``current`` values it reads, in order
        (:func:`cpva_mbs.components.rotors.driveline_compiled.pack`)."""
        from cpva_mbs.components.rotors.driveline_compiled import pack

        return pack(self)

    def coordinates(self) -> tuple[int, ...]:
        """The coordinates the kernel writes, ascending: the bodies, the governor's virtual ones."""
        out = {i for a, b, _, _ in self.couplings for i in (a, b)} | {self.secondary, self.primary}
        if self.starter is not None:
            out.add(self.ring)
        if self.cylinders:
            out |= {body for body, _ in self.cylinders}
            out |= {i for i in (self.integral, self.filtered, self.clock) if i is not None}
        return tuple(sorted(out))

    def compiled(self) -> tuple:
        """``(function, params, states)``: the pure function
        :func:`~cpva_mbs.components.rotors.driveline_compiled.driveline_forces`
        ``(t, q, q_t, params, current, out)``, for Numba, that adds the same generalised forces
        into ``out``, with :meth:`packed` (``current``: the states' current values)."""
        from cpva_mbs.components.rotors.driveline_compiled import driveline_forces

        return (driveline_forces, *self.packed())


# -- the per-step state updates ------------------------------------------------------------------
def _anchor_update(secondary: int, primary: int, width: float, q, q_t, anchor):
    """The DMF hysteresis anchor after a step (the play operator on the twist)."""
    return play_update(q[secondary] - q[primary], anchor, width)


def _engaged_update(starter: "Starter", ring: int, q, q_t, engaged):
    """The starter's engagement after a step (released for good at its disengage speed)."""
    return starter.engaged_update(q_t[ring], engaged)


def _ignition_update(ring: int, firing: float, synced: float, q, q_t, fired):
    """1 once the ring gear turns at least at the firing speed ``firing`` (rad/s) past the
    synchronisation angle ``synced`` (rad), latched."""
    return 1.0 if (fired > 0.5 or (q_t[ring] >= firing and q[ring] >= synced)) else 0.0


# -- building --------------------------------------------------------------------------------------
def _virtual_link(tree: TreeSystem, name: str, speed: float = 0.0) -> int:
    """A root link of unit inertia (a virtual coordinate) named ``name`` at rate ``speed``."""
    return tree.add_link(Link(name, -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 1.0, v0=speed))


def _add_bodies(rotor: "DrivelineRotor", tree: TreeSystem, start: StartState) -> list[int]:
    """One root link per lumped body; the channels ``I1..In``, ``rotor`` (the DMF secondary),
    ``primary`` and ``dmf_angle``. Returns the bodies' link indices."""
    bodies = []
    for name, inertia, damping, offset, speed in zip(rotor.body_names(), rotor.body_inertias(),
                                                     rotor.body_ground_damping(), start.offsets, start.speeds):
        bodies.append(tree.add_link(Link(name, -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), inertia,
                                         q0=start.angle + float(offset), v0=float(speed), damping=damping)))
    for k in range(len(rotor.inertias)):
        tree.add_channel(f"I{k + 1}", Channel(((bodies[rotor.body_of(k + 1)], 1.0),)))
    primary, secondary = bodies[rotor.body_of(rotor.dmf_pair)], bodies[rotor.body_of(rotor.dmf_pair + 1)]
    tree.add_channel("rotor", Channel(((secondary, 1.0),)))
    tree.add_channel("primary", Channel(((primary, 1.0),)))
    tree.add_channel("dmf_angle", Channel(((secondary, 1.0), (primary, -1.0))))
    return bodies


def _add_dmf_and_starter(tree: TreeSystem, forces: DrivelineForces, start: StartState, run_up: bool) -> None:
    """The DMF hysteresis anchor (with friction; a run-up starts it on the twist's mean, the
    friction neutral: it slips both ways under the firing ripple, so it carries no mean
    torque) and the starter's engagement (released at t = 0 in a run-up)."""
    spring = forces.spring
    if any(spring.levels):
        forces.anchor = tree.add_state(DiscreteState(
            "dmf_hysteresis_anchor", start.twist,
            partial(_anchor_update, forces.secondary, forces.primary, spring.hysteresis_width)))
    if forces.starter is not None:
        forces.engaged = tree.add_state(DiscreteState(
            "starter_engaged", 0.0 if run_up else 1.0, partial(_engaged_update, forces.starter, forces.ring)))


def _add_engine(rotor: "DrivelineRotor", tree: TreeSystem, forces: DrivelineForces, bodies: list[int],
                start: StartState, run_up: bool) -> None:
    """The ignition state (on at t = 0 in a run-up), the cylinders on their crank bodies and
    the governor's virtual coordinates."""
    engine = rotor.engine
    synced = start.angle + 2.0 * math.pi * engine.sync_revolutions
    forces.ignition = tree.add_state(DiscreteState(
        "ignition", 1.0 if run_up else 0.0, partial(_ignition_update, forces.ring, engine.firing_speed, synced)))
    forces.cylinders = [(bodies[rotor.body_of(c)], a) for c, a in zip(rotor.cylinder_inertias, engine.firing_angles())]
    if rotor.governor is not None:
        _add_governor(rotor, tree, forces, start, run_up)


def _add_governor(rotor: "DrivelineRotor", tree: TreeSystem, forces: DrivelineForces, start: StartState,
                  run_up: bool) -> None:
    """The governor's integrator (it starts at 0 in a run-up too: the feed-forward carries the
    mean fuel), its clock since the first firing (start-up with an after-start set-point) and,
    in a run-up, its filtered speed measurement (the rate of a virtual unit inertia driven by
    (w - w_f) / tau)."""
    forces.fuel = IdleFuel(rotor.governor_feedforward())
    forces.integral = _virtual_link(tree, "governor_integral")
    tree.add_channel("governor_integral", Channel(((forces.integral, 1.0),), unit="rad s", kind="state"))
    if rotor.governor.run_up_time > 0 and not run_up:
        forces.clock = _virtual_link(tree, "since_firing")
        tree.add_channel("since_firing", Channel(((forces.clock, 1.0),), unit="s^2", kind="state"))
    if run_up and RUN_UP_SPEED_FILTER_REVOLUTIONS > 0:
        forces.filter_time = RUN_UP_SPEED_FILTER_REVOLUTIONS * 2.0 * math.pi / start.speed
        forces.filtered = _virtual_link(tree, "governor_speed", start.speed)
        tree.add_channel("governor_speed", Channel(((forces.filtered, 1.0),), kind="state"))


def _add_diagnostics(tree: TreeSystem, forces: DrivelineForces) -> None:
    """The DMF's, starter's and engine's torques and the fuel command as diagnostics."""
    tree.diagnostics["dmf_torque"] = forces.dmf_torque
    if forces.starter is not None:
        tree.diagnostics["starter_torque"] = forces.starter_torque
    if forces.cylinders:
        tree.diagnostics["fuel_command"] = forces.fuel_diagnostic
        tree.diagnostics["engine_torque"] = forces.engine_torque


def build_driveline(rotor: "DrivelineRotor", tree: TreeSystem, context: BuildContext) -> RotorMount:
    """Add the chain of ``rotor``, its couplings, starter, cylinders and governor to ``tree``;
    with the context's ``run_up`` the engine fires from t = 0 at ``start_rpm`` and the governor
    follows the reference with the run-up's feed-forward (:class:`RunUpFuel`, the context's
    ``carried_inertia`` in kg m^2 part of the ramp's inertia torque). Returns the mount: the
    DMF primary excited, the absorbers on the secondary."""
    run_up = context.run_up
    start = start_state(rotor, context)
    bodies = _add_bodies(rotor, tree, start)
    forces = DrivelineForces(rotor, bodies)
    _add_dmf_and_starter(tree, forces, start, run_up is not None)
    if rotor.engine is not None:
        _add_engine(rotor, tree, forces, bodies, start, run_up is not None)
    if run_up is not None:
        forces.fuel = RunUpFuel(rotor, run_up, context.carried_inertia, forces.filter_time)
        tree.diagnostics["speed_reference"] = forces.fuel.speed_reference
        tree.diagnostics["fuel_feedforward"] = forces.fuel.feedforward_diagnostic
    tree.add_force(forces)
    _add_diagnostics(tree, forces)
    return RotorMount(excited=forces.primary, mount=forces.secondary)
