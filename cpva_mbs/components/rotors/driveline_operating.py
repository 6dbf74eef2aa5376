"""The start-up driveline's mean state (:class:`~cpva_mbs.components.rotors.driveline.DrivelineRotor`):
the DMF's static twist under a mean torque, the fuel the governor's feed-forward gives, the
quasi-static chain and the engine's firing ripple a run-up starts on, and the rules a run-up
of the driveline keeps (docs/theory.md §5, §7). SI units throughout.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cpva_mbs.core.units import rad_s_to_rpm, rpm_to_rad_s
from cpva_mbs.core.xmath import NUMPY

if TYPE_CHECKING:  # annotations only
    from cpva_mbs.model.run_up import RunUp
    from cpva_mbs.powertrain.engine_torque import Engine
    from cpva_mbs.components.rotors.dmf import ArcSpring
    from cpva_mbs.components.rotors.driveline import DrivelineRotor


@dataclass(frozen=True)
class DMFOperatingPoint:
    """The DMF's static state at the driveline's operating point (SI).

    Attributes
    ----------
    torque : float
        Mean torque through the DMF, N m (positive: the primary drives the secondary).
    angle : float
        Static twist |x| that carries it, rad (the secondary lags by it when the torque is
        positive).
    stage : int
        1-based stage of the arc-spring characteristic at that twist.
    label : str
        ``"stage k"`` or ``"end stop"``.
    stiffness : float
        Slope of the characteristic there (the linear model's DMF stiffness), N m/rad.
    """

    torque: float
    angle: float
    stage: int
    label: str
    stiffness: float


# -- the DMF ---------------------------------------------------------------------------------
def dmf_static_state(spring: "ArcSpring", torque: float) -> DMFOperatingPoint:
    """The static state of the DMF ``spring`` carrying the mean ``torque`` (N m): the twist
    (rad) where the arc springs' stage characteristic carries |torque| (the end stop beyond
    ``max_angle``), and its slope there (N m/rad). Hysteresis left out (the friction slips both
    ways under an oscillating twist and carries no mean torque)."""
    magnitude = abs(torque)
    stiffness, limits = spring.stiffness, spring.stage_limits
    angle, carried, stage = 0.0, 0.0, 0
    for k, limit in enumerate(limits):
        at_limit = carried + stiffness[k] * (limit - angle)
        if magnitude <= at_limit:
            break
        angle, carried, stage = limit, at_limit, k + 1
    slope = stiffness[stage]
    twist = angle + (magnitude - carried) / slope
    label = f"stage {stage + 1}"
    if spring.max_angle is not None and twist > spring.max_angle:
        carried += slope * (spring.max_angle - angle)
        slope = slope + spring.end_stiffness
        twist = spring.max_angle + (magnitude - carried) / slope
        label = "end stop"
    return DMFOperatingPoint(torque, twist, stage + 1, label, slope)


# -- the fuel --------------------------------------------------------------------------------
def fuel_authority(engine: "Engine") -> tuple[float, float]:
    """(motored, per_fuel): ``engine``'s cycle-mean gas torque at zero fuel and its rise per
    unit of fuel command, N m (the mean gas torque is linear in the fuel command and, the
    pressure being a function of crank angle, independent of speed)."""
    motored = engine.mean_gas_torque(0.0)
    return motored, engine.mean_gas_torque(1.0) - motored


def governor_feedforward(rotor: "DrivelineRotor") -> float:
    """The fuel command whose cycle-mean gas torque balances the drag to ground at the idle
    speed (the governor's feed-forward, unless given), clamped to [0, 1]."""
    if rotor.governor is not None and rotor.governor.feedforward is not None:
        return rotor.governor.feedforward
    if rotor.engine is None:
        return 0.0
    drag = sum(rotor.ground_damping) * rotor.speed
    motored, per_fuel = rotor.fuel_authority()
    if per_fuel <= 0:
        return 1.0
    return min(max((drag - motored) / per_fuel, 0.0), 1.0)


def run_up_fuel_coefficients(rotor: "DrivelineRotor", carried_inertia: float = 0.0) -> tuple[float, float, float]:
    """(u_0, per_speed, per_rate) of a run-up's feed-forward
    ``u_ff = u_0 + per_speed * Omega + per_rate * Omega'`` (per_speed in 1/(rad/s), per_rate
    in 1/(rad/s^2)): the idle feed-forward (:func:`governor_feedforward`) plus the fuel of the
    drag to ground C (Omega - omega_idle) and of the inertia torque J Omega', J the chain's
    total inertia plus ``carried_inertia`` (kg m^2, the absorbers locked), through the engine's
    torque per fuel (:func:`fuel_authority`). Unclamped (the governor clamps the command).

    Raises
    ------
    ValueError
        The fuel command does not change the engine's torque.
    """
    _, per_fuel = rotor.fuel_authority()
    if per_fuel <= 0:
        raise ValueError("the engine's fuel command does not change its torque (heat_per_cycle = 0)")
    drag = sum(rotor.ground_damping)
    inertia = sum(rotor.inertias) + carried_inertia
    base = rotor.governor_feedforward() - drag * rotor.speed / per_fuel
    return base, drag / per_fuel, inertia / per_fuel


def run_up_fuel(rotor: "DrivelineRotor", speed: float, rate: float = 0.0, carried_inertia: float = 0.0) -> float:
    """Mean fuel command (unclamped) that holds ``speed`` (rad/s) while accelerating at
    ``rate`` (rad/s^2): the run-up's feed-forward (:func:`run_up_fuel_coefficients`)."""
    base, per_speed, per_rate = rotor.run_up_fuel_coefficients(carried_inertia)
    return base + per_speed * speed + per_rate * rate


def _full_fuel_speed(rotor: "DrivelineRotor", rate: float, carried_inertia: float) -> float | None:
    """Speed (rad/s) the engine holds at full fuel while accelerating at ``rate`` (rad/s^2),
    or None without drag to ground."""
    base, per_speed, per_rate = rotor.run_up_fuel_coefficients(carried_inertia)
    if per_speed <= 0:
        return None
    return (1.0 - base - per_rate * rate) / per_speed


# -- the quasi-static chain and the firing ripple ----------------------------------------------
def _drivers(rotor: "DrivelineRotor") -> list[int]:
    """Bodies the engine torque enters: the crank throws' (the ring gear's without an engine)."""
    if rotor.engine is not None:
        return [rotor.body_of(c) for c in rotor.cylinder_inertias]
    return [rotor.body_of(rotor.ring_gear)]


def quasi_static_angles(rotor: "DrivelineRotor", speed: float, rate: float = 0.0,
                        carried_inertia: float = 0.0) -> tuple[np.ndarray, DMFOperatingPoint]:
    """The chain's quasi-static state at ``speed`` (rad/s) under a uniform acceleration
    ``rate`` (rad/s^2): each body's angle relative to cylinder 1's crank body (rad, body
    order) and the DMF's state.

    Every body needs J_b rate + c_b speed (its inertia, the absorbers' ``carried_inertia``
    (kg m^2) on the DMF secondary, and its damping to ground); the engine supplies the sum,
    shared equally by the crank throws (the ring gear without an engine). Each coupling
    carries the net need of the bodies beyond it: a shaft twists by torque / K, the DMF by
    its stage characteristic (:func:`dmf_static_state`; hysteresis left out), the driven side
    lagging.
    """
    inertia = np.array(rotor.body_inertias())
    inertia[rotor.body_of(rotor.dmf_pair + 1)] += carried_inertia
    damping = np.array(rotor.body_ground_damping())
    need = inertia * rate + damping * speed
    supply = np.zeros(len(need))
    drivers = _drivers(rotor)
    for body in drivers:
        supply[body] += need.sum() / len(drivers)
    angles, point = _twists(rotor, need - supply)
    return angles - angles[drivers[0]], point


def _twists(rotor: "DrivelineRotor", net: np.ndarray) -> tuple[np.ndarray, DMFOperatingPoint]:
    """Each body's angle (rad) relative to the first body's when every coupling carries the
    ``net`` need (N m, body order) of the bodies beyond it, and the DMF's state."""
    angles = np.zeros(len(net))
    point = rotor.dmf_static_state(0.0)
    dmf = rotor.dmf_coupling()
    for k, (a, b, stiffness, _) in enumerate(rotor.couplings()):
        torque = float(net[b:].sum())  # what the coupling delivers to the bodies from b on
        if k == dmf:
            point = rotor.dmf_static_state(torque)
            angles[b] = angles[a] - math.copysign(point.angle, torque)
        else:
            angles[b] = angles[a] - torque / stiffness
    return angles, point


def firing_ripple(rotor: "DrivelineRotor", speed: float, fuel: float, crank_angle: float = 0.0,
                  points: int = 7200) -> tuple[float, float]:
    """The engine side's periodic firing ripple at ``crank_angle`` (rad, cylinder 1's):
    (speed ripple, rad/s; angle ripple, rad) about the mean rotation at ``speed`` (rad/s)
    with fuel command ``fuel``.

    The bodies up to the DMF primary move as one inertia J_e at the firing orders (the crank
    modes lie an order of magnitude above them, the DMF mode far below, so the secondary
    barely follows): J_e speed d(dw)/dtheta = T(theta) - mean, T the cylinders' gas and
    reciprocating torque at constant speed; dw and its angle integral have zero mean over the
    720 deg cycle. A run-up starts on this ripple, so the engine is already in its firing
    cycle at t = 0 (the DMF, the drag and the secondary's own ripple, a few per cent of it,
    are left out). (0, 0) without an engine."""
    engine = rotor.engine
    if engine is None:
        return 0.0, 0.0
    secondary = rotor.body_of(rotor.dmf_pair + 1)
    inertia = sum(rotor.inertias[i] for b, g in enumerate(rotor.groups()) if b < secondary for i in g)
    theta = np.linspace(0.0, 4.0 * math.pi, points, endpoint=False)
    torque = sum(engine.cylinder_torque(NUMPY, theta - a, speed, fuel) for a in engine.firing_angles())
    step = theta[1] - theta[0]
    rate = np.concatenate(([0.0], np.cumsum(0.5 * (torque[1:] + torque[:-1]) - torque.mean()) * step))
    rate = rate / (inertia * speed)
    rate -= rate.mean()
    angle = np.concatenate(([0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1])) * step)) / speed
    angle -= angle.mean()
    at = crank_angle % (4.0 * math.pi)
    return (float(np.interp(at, theta, rate, period=4.0 * math.pi)),
            float(np.interp(at, theta, angle, period=4.0 * math.pi)))


# -- the run-up's rules ------------------------------------------------------------------------
def run_up_problem(rotor: "DrivelineRotor", run_up: "RunUp", carried_inertia: float = 0.0) -> tuple[str, str] | None:
    """(field, message) of the first rule a run-up of the driveline ``rotor`` breaks, or
    None: the engine and governor present and the fuel able to change the torque;
    ``start_rpm`` = ``initial_speed_rpm`` (the run starts firing at that speed); both ends at
    or above the firing speed; and the mean fuel command the reference needs
    (:func:`run_up_fuel`, the ramp's inertia torque with ``carried_inertia``, kg m^2) within
    [0, 1] over the range."""
    return _parts_problem(rotor) or _speed_problem(rotor, run_up) or _fuel_problem(rotor, run_up, carried_inertia)


def _parts_problem(rotor: "DrivelineRotor") -> tuple[str, str] | None:
    """The engine, the governor and a fuel command that changes the torque, or what lacks."""
    if rotor.engine is None:
        return ("rotor.engine", "a driveline run-up is driven by the driveline's own engine: add a "
                                "[rotor.engine] table")
    if rotor.governor is None:
        return ("rotor.governor", "a driveline run-up is driven through the idle governor (its set-point "
                                  "follows the run-up): add a [rotor.governor] table")
    if rotor.fuel_authority()[1] <= 0:
        return ("rotor.engine.heat_per_cycle", f"expected > 0 J: a run-up sets the torque through the fuel "
                                               f"command, got {rotor.engine.heat_per_cycle:g}")
    return None


def _speed_problem(rotor: "DrivelineRotor", run_up: "RunUp") -> tuple[str, str] | None:
    """The run-up's start at the initial speed and both ends at or above the firing speed."""
    if not math.isclose(rotor.initial_speed_rpm, run_up.start_rpm, rel_tol=1e-12):
        return ("run_up.start_rpm", f"expected the driveline's initial speed, rotor.initial_speed_rpm = "
                                    f"{rotor.initial_speed_rpm:g} rpm (a run-up starts with the engine firing "
                                    f"at start_rpm), got {run_up.start_rpm:g}")
    firing = rotor.engine.firing_speed_rpm
    for name in ("start_rpm", "end_rpm"):
        value = getattr(run_up, name)
        if value < firing:
            return (f"run_up.{name}", f"expected at least the engine's firing speed, "
                                      f"rotor.engine.firing_speed_rpm = {firing:g} rpm (the engine fires "
                                      f"throughout a run-up), got {value:g}")
    return None


def _fuel_problem(rotor: "DrivelineRotor", run_up: "RunUp", carried_inertia: float) -> tuple[str, str] | None:
    """The mean fuel command at both ends, held and on the ramp, within [0, 1]."""
    for name in ("start_rpm", "end_rpm"):
        rpm = getattr(run_up, name)
        for rate in (0.0, run_up.ramp_rate):
            fuel = rotor.run_up_fuel(rpm_to_rad_s(rpm), rate, carried_inertia)
            if fuel > 1.0:
                return (f"run_up.{name}", f"the engine cannot drive {rpm:g} rpm: the mean fuel command it "
                                          f"needs is {fuel:.3g}, more than full fuel (1)"
                                          f"{_full_fuel_limit(rotor, rate, carried_inertia)}")
            if fuel < 0.0:
                return ("run_up.duration", f"the run-down decelerates faster than the engine's drag and "
                                           f"pumping brake the chain: the mean fuel command it needs at {rpm:g} "
                                           f"rpm is {fuel:.3g} < 0; expected a longer duration than "
                                           f"{run_up.duration:g} s")
    return None


def _full_fuel_limit(rotor: "DrivelineRotor", rate: float, carried_inertia: float) -> str:
    """The clause naming the speed the engine holds at full fuel while accelerating at ``rate``
    (rad/s^2), or "" when it holds none."""
    top = _full_fuel_speed(rotor, rate, carried_inertia)
    if top is None or not top > 0:
        return ""
    what = " and the ramp's inertia torque" if rate else ""
    return (f"; at full fuel its mean gas torque balances the drag to ground "
            f"({sum(rotor.ground_damping):g} N m s/rad){what} up to {rad_s_to_rpm(top):.0f} rpm")
