"""The start-up driveline's lumped chain as a linear system
(:class:`~cpva_mbs.components.rotors.driveline.DrivelineRotor`): its matrices, natural frequencies, the
explicit step they bound, what each body is, and the analytic linear model
(:class:`cpva_mbs.model.linear.LinearChain`). SI units throughout.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from cpva_mbs.model.linear import LinearChain

if TYPE_CHECKING:  # annotations only
    from cpva_mbs.components.rotors.driveline import DrivelineRotor
    from cpva_mbs.components.rotors.driveline_operating import DMFOperatingPoint

RK_STABILITY = {"rk44": 2.0 * math.sqrt(2.0), "rk67": 1.3}
"""Stable omega*h on the imaginary axis of the explicit fixed-step solvers for the lightly
damped chain: RK44's bound is 2 sqrt(2) = 2.83; Exudyn's RK67, measured on the paper's
chain, diverges at omega h = 1.63 and runs at 1.31, so RK44 is the cheaper choice here."""
STEP_SAFETY = 0.9
"""Fraction of the stability bound used by :func:`stable_step`."""


# -- matrices and modes ----------------------------------------------------------------------
def chain_matrices(rotor: "DrivelineRotor",
                   dmf_stiffness: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, C, K) of the lumped chain in the bodies' absolute angles, SI (kg m^2, N m s/rad,
    N m/rad); the DMF with ``dmf_stiffness`` (N m/rad; default its first stage, i.e. at zero
    twist) and its viscous damping; hysteresis and end stop left out."""
    mass = np.diag(rotor.body_inertias())
    damp = np.diag(rotor.body_ground_damping())
    stiff = np.zeros(mass.shape)
    k_dmf = rotor.arc_spring.stiffness[0] if dmf_stiffness is None else float(dmf_stiffness)
    dmf = rotor.dmf_coupling()
    for k, (a, b, stiffness, c) in enumerate(rotor.couplings()):
        if k == dmf:
            stiffness, c = k_dmf, rotor.arc_spring.damping
        for mat, value in ((stiff, stiffness), (damp, c)):
            mat[a, a] += value
            mat[b, b] += value
            mat[a, b] -= value
            mat[b, a] -= value
    return mass, damp, stiff


def natural_frequencies_hz(rotor: "DrivelineRotor") -> np.ndarray:
    """Undamped natural frequencies of :func:`chain_matrices`, Hz (ascending; the first is the
    rigid-body zero)."""
    mass, _, stiff = rotor.chain_matrices()
    inv = 1.0 / np.sqrt(np.diag(mass))
    values = np.linalg.eigvalsh(stiff * inv[:, None] * inv[None, :])
    return np.sqrt(np.clip(values, 0.0, None)) / (2.0 * math.pi)


def stable_step(rotor: "DrivelineRotor", solver: str = "rk44") -> float:
    """Fixed step (s) for an explicit solver: ``STEP_SAFETY`` x the stability bound
    omega_max h of :data:`RK_STABILITY` at the highest natural frequency with the DMF at its
    stiffest (its stiffest stage, or beyond ``max_angle`` the last stage plus the end stop),
    so that the bound holds at any twist; rounded down to 2 significant digits.

    Raises
    ------
    ValueError
        ``solver`` has no stability bound here.
    """
    if solver not in RK_STABILITY:
        raise ValueError(f"no stability bound for solver {solver!r}; expected one of {sorted(RK_STABILITY)}")
    spring = rotor.arc_spring
    k_max = max(spring.stiffness)
    if spring.max_angle is not None:
        k_max = max(k_max, spring.stiffness[-1] + spring.end_stiffness)
    stiffest = replace(rotor, arc_spring=replace(spring, stiffness=(k_max,), stage_limits=(),
                                                 hysteresis_torque=(0.0,), max_angle=None))
    omega = 2.0 * math.pi * float(stiffest.natural_frequencies_hz()[-1])
    raw = STEP_SAFETY * RK_STABILITY[solver] / omega
    exponent = math.floor(math.log10(raw)) - 1
    return math.floor(raw / 10.0**exponent) * 10.0**exponent


# -- what each body is -------------------------------------------------------------------------
def _crank_cylinders(rotor: "DrivelineRotor") -> dict[int, list[int]]:
    """Body -> the cylinders (1-based) whose crank throws it carries."""
    cranks: dict[int, list[int]] = {}
    for cylinder, inertia in enumerate(rotor.cylinder_inertias, start=1):
        if 1 <= inertia <= len(rotor.inertias):
            cranks.setdefault(rotor.body_of(inertia), []).append(cylinder)
    return cranks


def body_roles(rotor: "DrivelineRotor") -> list[str]:
    """What each lumped body is, from its place in the chain: ``"crank k"`` (carries cylinder
    k's throw), ``"DMF primary"``, ``"DMF secondary"``, ``"front end"`` (before the first
    crank), ``"crankshaft rear"`` (between the last crank and the DMF primary), ``"output
    side"`` (beyond the DMF secondary)."""
    primary, secondary = rotor.body_of(rotor.dmf_pair), rotor.body_of(rotor.dmf_pair + 1)
    cranks = _crank_cylinders(rotor)
    first_crank = min(cranks) if cranks else primary
    named = {primary: "DMF primary", secondary: "DMF secondary"}
    roles = []
    for body in range(len(rotor.groups())):
        if body in named:
            roles.append(named[body])
        elif body in cranks:
            numbers = cranks[body]
            roles.append(("crank " if len(numbers) == 1 else "cranks ") + ",".join(str(c) for c in numbers))
        else:
            roles.append("front end" if body < first_crank else "crankshaft rear" if body < primary else "output side")
    return roles


# -- the linear model --------------------------------------------------------------------------
def _body_description(rotor: "DrivelineRotor", body: int, name: str, role: str) -> str:
    """What body ``body`` (named ``name``, playing ``role``) of the linear model is."""
    group = rotor.groups()[body]
    inertia = sum(rotor.inertias[i] for i in group)
    what = "rigidly joined inertias " if len(group) > 1 else "inertia "
    text = f"{name} {role}: absolute angle of {what}{name} ({inertia:.4g} kg m^2) about the mean rotation, rad"
    extra = []
    if role.startswith("crank") and rotor.engine is not None:
        extra.append("takes its cylinder's gas and reciprocating torque")
    if body == rotor.body_of(rotor.ring_gear) and rotor.starter is not None:
        extra.append("carries the starter ring gear")
    if body == rotor.body_of(rotor.dmf_pair + 1):
        extra.append("absorbers ride on it")
    return text + "".join(f"; {e}" for e in extra)


def _excitation(rotor: "DrivelineRotor") -> np.ndarray:
    """Share of the engine torque on each body: equal on the crank bodies; all on the ring gear
    without an engine."""
    excitation = np.zeros(len(rotor.groups()))
    crank_bodies = [rotor.body_of(c) for c in rotor.cylinder_inertias if 1 <= c <= len(rotor.inertias)]
    if rotor.engine is not None and crank_bodies:
        for body in crank_bodies:
            excitation[body] += 1.0 / len(crank_bodies)
    else:
        excitation[rotor.body_of(rotor.ring_gear)] = 1.0
    return excitation


def _notes(rotor: "DrivelineRotor", point: "DMFOperatingPoint") -> tuple[str, str]:
    """The linear model's notes: the DMF's operating point and what the matrices leave out."""
    return (
        f"DMF at {point.label} ({point.stiffness:.4g} N m/rad): static twist {point.angle:.4g} rad under the "
        f"mean torque {point.torque:.4g} N m it carries at {rotor.speed_rpm:g} rpm (the drag to ground beyond it)",
        "not in the linear model: the DMF's hysteresis (friction) and end stop, the governor, the starter, "
        "the cylinder pressure (the engine torque is the input)",
    )


def linear_chain(rotor: "DrivelineRotor") -> LinearChain:
    """The whole lumped chain (:func:`chain_matrices`, one coordinate per body) as a
    :class:`cpva_mbs.model.linear.LinearChain`, with the DMF at the stage stiffness of its
    operating twist (:meth:`DrivelineRotor.dmf_operating_point`). The engine torque is shared
    equally by the crank bodies (the main orders of a four-stroke, multiples of half the
    cylinder count, act in phase on every crank); without an engine it enters at the ring
    gear. Governor, starter and cylinder-pressure dynamics are not in the matrices."""
    point = rotor.dmf_operating_point()
    mass, damp, stiff = rotor.chain_matrices(point.stiffness)
    primary, secondary = rotor.body_of(rotor.dmf_pair), rotor.body_of(rotor.dmf_pair + 1)
    body_names, roles = rotor.body_names(), rotor.body_roles()
    names = [f"{name} {role}" for name, role in zip(body_names, roles)]
    descriptions = [_body_description(rotor, body, name, role)
                    for body, (name, role) in enumerate(zip(body_names, roles))]
    descriptions[primary] += f"; the DMF relative angle is {names[secondary]} minus this angle"
    descriptions[secondary] += f"; minus {names[primary]} it is the DMF relative angle"
    return LinearChain(mass, damp, stiff, tuple(names), tuple(descriptions), secondary, primary, _excitation(rotor),
                       (primary, secondary), _notes(rotor, point))
