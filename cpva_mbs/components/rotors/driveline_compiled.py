"""The start-up driveline's force kernel (:class:`~cpva_mbs.components.rotors.driveline_tree.DrivelineForces`)
as one pure scalar function for Numba, :func:`driveline_forces`, on the kernel's data packed
into one float array (:func:`pack`). SI units throughout.

The compiled right-hand side of the eliminated ODE
(:class:`cpva_mbs.run.exudyn.reduced.CompiledAccelerations`) calls it once per solver stage
instead of the Python kernel: the shaft couplings, the DMF's arc spring (stages, hysteresis
with its anchor, viscous part, end stop), the starter, every cylinder (slider-crank
kinematics, the polytropic pressure with the Wiebe heat release, gas exchange, reciprocating
torque), the governor's fuel command and the rates of its virtual coordinates (integrator with
anti-windup, the clock since the first firing, a run-up's speed filter), the key-off gating,
and the fuel law (the constant idle feed-forward, or a run-up's reference and feed-forward).
The discrete states (hysteresis anchor, starter engagement, ignition) change once per step:
their ``current`` values come in as an array at each call, in the order of :func:`pack`'s
states. The function repeats the Python kernel's expressions operation for operation and adds
its torques into ``out`` in the same order, so the two agree to the last bit wherever the math
library's sin, cos, atan2, exp and pow do (tests: 1e-12 relative).

Packed layout: the header (the slot constants below; a state's slot holds its index in the
states array, -1 when absent), then the couplings (a, b, k, c each), the stage stiffnesses
(n), the stage limits (n-1), the hysteresis levels (n), the levels' blend bounds (n-1 lower,
n-1 upper, rad) and the cylinders (crank body, firing angle in rad, each).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba.extending import register_jitable

if TYPE_CHECKING:  # annotations only
    from cpva_mbs.components.rotors.driveline_tree import DrivelineForces

# -- header slots of the packed parameters ------------------------------------------------------
N_COUPLINGS, SECONDARY, PRIMARY, RING = 0, 1, 2, 3
KEY_OFF, KEY_OFF_TIME = 4, 5  # flag (0/1), s
STARTER, STALL, INV_NO_LOAD, ENGAGED = 6, 7, 8, 9  # flag, N m, s/rad, state slot
STAGES, DAMPING, LEVELS, INV_WIDTH, STOP, MAX_ANGLE, STOP_STIFFNESS, ANCHOR = 10, 11, 12, 13, 14, 15, 16, 17
CYLINDERS, IGNITION = 18, 19  # count, state slot
R, LAM, LAM2, R_LAM, V_C, AREA, V_BDC, EXPONENT, RISE, SOC, DURATION = 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30
INTAKE, EXHAUST, AMBIENT, FIRES, WIEBE_A, WIEBE_M, RECIP_MASS = 31, 32, 33, 34, 35, 36, 37
GOVERNOR, IDLE, INV_IDLE, KP, KI, RAMP, INV_RAMP, START_SPEED = 38, 39, 40, 41, 42, 43, 44, 45
INTEGRAL, CLOCK, FILTERED, INV_FILTER_TIME = 46, 47, 48, 49  # coordinates (-1 absent), 1/s
FUEL_LAW, FEEDFORWARD = 50, 51  # 0 idle (constant feed-forward), 1 run-up
RU_W0, RU_RATE, RU_HOLD, RU_DURATION, RU_END, RU_TAU, RU_BASE, RU_PER_SPEED, RU_PER_RATE = (
    52, 53, 54, 55, 56, 57, 58, 59, 60)
HEADER = 61


def pack(forces: "DrivelineForces") -> tuple[np.ndarray, tuple]:
    """``(params, states)``: the kernel's data as one float array (module docstring) and the
    discrete states whose ``current`` values :func:`driveline_forces` reads, in order."""
    from cpva_mbs.components.rotors.dmf import HYSTERESIS_BLEND
    from cpva_mbs.components.rotors.driveline_tree import RunUpFuel

    states: list = []

    def slot(state) -> float:
        if state is None:
            return -1.0
        states.append(state)
        return float(len(states) - 1)

    head = np.zeros(HEADER)
    head[N_COUPLINGS], head[SECONDARY], head[PRIMARY], head[RING] = (
        len(forces.couplings), forces.secondary, forces.primary, forces.ring)
    if forces.key_off is not None:
        head[KEY_OFF], head[KEY_OFF_TIME] = 1.0, forces.key_off
    if forces.starter is not None:
        head[STARTER], head[STALL] = 1.0, forces.starter.ring_stall_torque
        head[INV_NO_LOAD], head[ENGAGED] = 1.0 / forces.starter.crank_no_load_speed, slot(forces.engaged)
    spring = forces.spring
    stages = len(spring.stiffness)
    head[STAGES], head[DAMPING] = stages, spring.damping
    levels = spring.levels
    if any(levels):
        head[LEVELS], head[INV_WIDTH], head[ANCHOR] = 1.0, 1.0 / spring.hysteresis_width, slot(forces.anchor)
    else:
        head[ANCHOR] = slot(forces.anchor)
    if spring.max_angle is not None:
        head[STOP], head[MAX_ANGLE], head[STOP_STIFFNESS] = 1.0, spring.max_angle, spring.end_stiffness
    head[CYLINDERS] = len(forces.cylinders)
    head[IGNITION] = slot(forces.ignition)
    engine = forces.engine
    if forces.cylinders:
        head[R:DURATION + 1] = engine._constants()
        head[INTAKE], head[EXHAUST], head[AMBIENT] = (engine.intake_pressure, engine.exhaust_pressure,
                                                      engine.ambient_pressure)
        head[FIRES] = 1.0 if engine.heat_per_cycle > 0 else 0.0
        head[WIEBE_A], head[WIEBE_M], head[RECIP_MASS] = engine.wiebe_a, engine.wiebe_m, engine.reciprocating_mass
    governor = forces.governor
    if governor is not None and forces.integral is not None:
        head[GOVERNOR], head[IDLE], head[INV_IDLE] = 1.0, governor.idle_speed, 1.0 / governor.idle_speed
        head[KP], head[KI], head[RAMP] = governor.proportional_gain, governor.integral_gain, governor.run_up_time
        if governor.run_up_time > 0:
            from cpva_mbs.core.units import rpm_to_rad_s

            head[INV_RAMP], head[START_SPEED] = 1.0 / governor.run_up_time, rpm_to_rad_s(governor.start_speed_rpm)
    for name, index in ((INTEGRAL, forces.integral), (CLOCK, forces.clock), (FILTERED, forces.filtered)):
        head[name] = -1.0 if index is None else index
    if forces.filtered is not None:
        head[INV_FILTER_TIME] = 1.0 / forces.filter_time
    fuel = forces.fuel
    if isinstance(fuel, RunUpFuel):
        run_up = fuel.run_up
        w0, _, rate = run_up._rates()
        head[FUEL_LAW] = 1.0
        head[RU_W0], head[RU_RATE], head[RU_HOLD], head[RU_DURATION] = w0, rate, run_up.hold, run_up.duration
        head[RU_END], head[RU_TAU] = run_up.end_time, float(fuel.filter_time)
        head[RU_BASE], head[RU_PER_SPEED], head[RU_PER_RATE] = fuel.base, fuel.per_speed, fuel.per_rate
    else:
        head[FEEDFORWARD] = fuel.feedforward
    x0 = [limit - HYSTERESIS_BLEND for limit in spring.stage_limits]
    x1 = [limit + HYSTERESIS_BLEND for limit in spring.stage_limits]
    body = [float(v) for c in forces.couplings for v in c]
    body += [*spring.stiffness, *spring.stage_limits, *levels, *x0, *x1]
    body += [float(v) for c in forces.cylinders for v in c]
    if len(levels) != stages or len(spring.stage_limits) != stages - 1:
        raise ValueError(f"arc spring: {stages} stages need {stages} levels and {stages - 1} limits")
    return np.concatenate([head, np.array(body, float)]), tuple(states)


@register_jitable
def _cylinder_torque(p, theta, speed, fuel):  # pragma: no cover (compiled)
    """Gas plus reciprocating torque of one cylinder (N m) at crank angle ``theta`` since its
    firing TDC (rad), crank speed ``speed`` (rad/s) and fuel command ``fuel``: the expressions
    of :meth:`cpva_mbs.powertrain.engine_torque.Engine.cylinder_torque`."""
    r, lam, lam2, r_lam, v_c, area = p[R], p[LAM], p[LAM2], p[R_LAM], p[V_C], p[AREA]
    sh, ch = math.sin(0.5 * theta), math.cos(0.5 * theta)
    psi = 2.0 * math.atan2(sh, ch)
    s, c = 2.0 * sh * ch, ch * ch - sh * sh
    s2 = s * s
    root = math.sqrt(1.0 - lam2 * s2)
    d1 = r * s * (1.0 + lam * c / root)
    d2 = r * (c + lam * ((c * c - s2) / root + lam2 * s2 * c * c / (root * root * root)))
    if abs(psi) < math.pi:  # closed cycle
        volume = v_c + area * (r * (1.0 - c) + r_lam * (1.0 - root))
        charge = p[INTAKE]
        if p[FIRES] > 0.5:
            z = max(psi - p[SOC], 0.0) * (1.0 / p[DURATION])
            charge = charge + fuel * p[RISE] * (1.0 - math.exp(-p[WIEBE_A] * z ** (p[WIEBE_M] + 1.0)))
        pressure = charge * (p[V_BDC] / volume) ** p[EXPONENT]
    elif psi > 0.0:
        pressure = p[EXHAUST]
    else:
        pressure = p[INTAKE]
    gas = (pressure - p[AMBIENT]) * area
    return d1 * (gas - p[RECIP_MASS] * d2 * speed * speed)


@register_jitable
def _sign(x):  # pragma: no cover (compiled)
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@register_jitable
def _dmf_torque(p, x, x_t, anchor):  # pragma: no cover (compiled)
    """The arc springs' torque on the relative coordinate (N m) at twist ``x`` (rad), its rate
    (rad/s) and the hysteresis anchor (rad): :meth:`cpva_mbs.components.rotors.dmf.ArcSpring.torque`."""
    stages = int(p[STAGES])
    k0 = HEADER + 4 * int(p[N_COUPLINGS])
    lim0 = k0 + stages
    lev0 = lim0 + stages - 1
    lo0 = lev0 + stages
    hi0 = lo0 + stages - 1
    ax = abs(x)
    torque = p[k0] * ax
    for i in range(stages - 1):
        torque = torque + (p[k0 + i + 1] - p[k0 + i]) * max(ax - p[lim0 + i], 0.0)
    sign = _sign(x)
    total = -sign * torque - p[DAMPING] * x_t
    if p[LEVELS] > 0.5:
        level = p[lev0]
        for i in range(stages - 1):
            x0, x1 = p[lo0 + i], p[hi0 + i]
            zc = min(max((ax - x0) / (x1 - x0), 0.0), 1.0)
            level = level + (p[lev0 + i + 1] - p[lev0 + i]) * zc * zc * (3.0 - 2.0 * zc)
        z = min(max((x - anchor) * p[INV_WIDTH], -1.0), 1.0)
        total = total + -level * z
    if p[STOP] > 0.5:
        total = total + -sign * p[STOP_STIFFNESS] * max(ax - p[MAX_ANGLE], 0.0)
    return total


@register_jitable
def _governor(p, t, v):  # pragma: no cover (compiled)
    """(error rad/s, unclamped command) of the governor at time ``t`` (s): its set-point or a
    run-up's filtered reference, the measured speed and the integrator (rates ``v``)."""
    filtered = int(p[FILTERED])
    speed = v[filtered] if filtered >= 0 else v[int(p[RING])]
    if p[FUEL_LAW] > 0.5:  # a run-up: the reference through the filter, the feed-forward of time
        w0, rate, hold, end = p[RU_W0], p[RU_RATE], p[RU_HOLD], p[RU_END]
        tc = min(max(t - hold, 0.0), p[RU_DURATION])
        on = (1.0 if t < end else 0.0) if t > hold else 0.0
        feedforward = p[RU_BASE] + p[RU_PER_SPEED] * (w0 + rate * tc) + p[RU_PER_RATE] * (rate * on)
        tau = p[RU_TAU]
        if tau <= 0:
            target = w0 + rate * tc
        else:
            r1 = max(t - hold, 0.0)
            r2 = max(t - end, 0.0)
            target = w0 + rate * ((r1 - tau * (1.0 - math.exp(-r1 * (1.0 / tau))))
                                  - (r2 - tau * (1.0 - math.exp(-r2 * (1.0 / tau)))))
    else:
        feedforward = p[FEEDFORWARD]
        clock = int(p[CLOCK])
        if clock < 0 or p[RAMP] <= 0:
            target = p[IDLE]
        else:
            remaining = max(1.0 - v[clock] * p[INV_RAMP], 0.0)
            target = p[IDLE] - (p[IDLE] - p[START_SPEED]) * remaining
    error = target - speed
    inv = p[INV_IDLE]
    raw = feedforward + p[KP] * error * inv + p[KI] * v[int(p[INTEGRAL])] * inv
    return error, raw


def driveline_forces(t, q, v, p, states, out):  # pragma: no cover (compiled)
    """Add the driveline's generalised forces (N m; the governor's rates) at time ``t`` (s),
    coordinates ``q`` (rad) and rates ``v`` (rad/s) into ``out``, in the Python kernel's
    order; ``p`` from :func:`pack`, ``states`` the current values of its states."""
    running = 1.0
    if p[KEY_OFF] > 0.5:
        running = 1.0 if t < p[KEY_OFF_TIME] else 0.0
    gated = p[KEY_OFF] > 0.5
    for j in range(int(p[N_COUPLINGS])):
        base = HEADER + 4 * j
        a, b, k, c = int(p[base]), int(p[base + 1]), p[base + 2], p[base + 3]
        torque = k * (q[b] - q[a]) + c * (v[b] - v[a])
        out[a] += torque
        out[b] += -torque
    secondary, primary, ring = int(p[SECONDARY]), int(p[PRIMARY]), int(p[RING])
    anchor = states[int(p[ANCHOR])] if p[ANCHOR] >= 0 else 0.0
    torque = _dmf_torque(p, q[secondary] - q[primary], v[secondary] - v[primary], anchor)
    out[secondary] += torque
    out[primary] += -torque
    if p[STARTER] > 0.5:
        line = p[STALL] * (1.0 - v[ring] * p[INV_NO_LOAD])
        torque = states[int(p[ENGAGED])] * max(line, 0.0)
        out[ring] += running * torque if gated else torque
    cylinders = int(p[CYLINDERS])
    if cylinders == 0:
        return
    ignition = states[int(p[IGNITION])]
    governed = p[GOVERNOR] > 0.5
    error = raw = 0.0
    if governed:
        error, raw = _governor(p, t, v)
        fuel = ignition * min(max(raw, 0.0), 1.0)
    else:
        fuel = ignition
    if gated:
        fuel = running * fuel
    c0 = HEADER + 4 * int(p[N_COUPLINGS]) + 5 * int(p[STAGES]) - 3
    for j in range(cylinders):
        body, angle = int(p[c0 + 2 * j]), p[c0 + 2 * j + 1]
        out[body] += _cylinder_torque(p, q[body] - angle, v[body], fuel)
    if governed:
        high = (0.0 if error > 0.0 else 1.0) if raw > 1.0 else 1.0
        low = (0.0 if error < 0.0 else 1.0) if raw < 0.0 else 1.0
        rate = ignition * (error * high * low)
        out[int(p[INTEGRAL])] += running * rate if gated else rate
    filtered = int(p[FILTERED])
    if filtered >= 0:
        out[filtered] += (v[ring] - v[filtered]) * p[INV_FILTER_TIME]
    clock = int(p[CLOCK])
    if clock >= 0:
        out[clock] += ignition
