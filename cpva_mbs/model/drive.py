"""A mean drive torque and a speed-proportional load: ``[drive]``.

The engine's mean torque ``T_m = load * mean_torque`` acts on the excited body (the rigid
rotor, a DMF's primary), and a load torque ``-drag * Omega_out`` on the output body (the rigid
rotor, a DMF's secondary), with ``Omega_out`` that body's absolute rate. The mean speed then
obeys ``J dOmega/dt = T_m - drag * Omega`` (J: every inertia, the absorbers locked) and
settles at the balance speed ``Omega* = T_m / drag`` with the time constant ``J / drag``: a
torque-driven run-up (or run-down) when the rotor starts below (above) it, a held speed when
it starts there (docs/theory.md §10).

Both torques ramp in with the excitation's cubic step ``ramp(t)`` (0 at t = 0 to 1 at
``excitation.ramp_time``; 1 without a ramp). Scaling both by the same factor keeps
``ramp(t) (T_m - drag Omega*) = 0``: a rotor started at the balance speed stays there exactly
while the torques ramp in (the mean speed's equation becomes
``dOmega/dt = ramp(t) (drag / J) (Omega* - Omega)``, time merely runs slower at first), and a
DMF's spring takes up the mean torque quasi-statically instead of ringing at the twist
``T_m / k`` that a torque stepped in at t = 0 would leave. Ramping the drive alone would brake
a rotor started at ``Omega*`` by ``drag Omega* / J`` times the ramp's missing area
``ramp_time / 2`` before it recovered.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from cpva_mbs.model import checks
from cpva_mbs.core.options import ROTOR_CLASSES
from cpva_mbs.core.xmath import cubic_step


def ramp_factor(xm, t, ramp_time: float):
    """The excitation's ramp ``ramp(t)``: the cubic step from 0 at t = 0 to 1 at
    ``ramp_time`` (s; docs/theory.md §5), or 1 for ``ramp_time = 0``."""
    if ramp_time > 0:
        return cubic_step(xm, t, 0.0, xm.real(0.0), ramp_time, xm.real(1.0))
    return xm.real(1.0)


@dataclass(frozen=True)
class Drive:
    """``[drive]``: a mean drive torque on the excited body and a viscous load on the output.

    Parameters
    ----------
    mean_torque : float
        Mean engine torque at full load, N m (any sign: negative brakes); the torque applied is
        ``excitation.load * mean_torque``, scaled like the order amplitudes. Default 0.
    drag : float
        Load torque per unit output speed, N m s/rad (>= 0): ``-drag * Omega_out`` on the
        output body. Default 0.
    """

    mean_torque: float = 0.0
    drag: float = 0.0

    def __post_init__(self) -> None:
        checks.assign(self, "mean_torque", checks.number(self.mean_torque, "mean_torque", unit="N m"))
        checks.assign(self, "drag", checks.number(self.drag, "drag", nonnegative=True, unit="N m s/rad"))

    def balance_speed(self, load: float = 1.0) -> float:
        """Speed at which drive and load balance, rad/s: ``load * mean_torque / drag``.

        Without drag (``drag = 0``) there is none: ``+inf`` or ``-inf`` (the sign of the mean
        torque) when a net torque accelerates the rotor without bound, NaN when the mean torque
        is 0 too (every speed is held).
        """
        torque = float(load) * self.mean_torque
        if self.drag > 0:
            return torque / self.drag
        if torque == 0:
            return math.nan
        return math.copysign(math.inf, torque)

    def time_constant(self, inertia: float) -> float:
        """``inertia / drag``, s: how fast the mean speed of a rotor of total ``inertia``
        (kg m^2) settles at the balance speed (``inf`` without drag)."""
        return float(inertia) / self.drag if self.drag > 0 else math.inf

    def torque(self, xm, t, ramp_time: float, load: float):
        """Drive torque on the excited body at time ``t`` (s), N m:
        ``ramp(t) * load * mean_torque`` (:func:`ramp_factor` over ``ramp_time``, s)."""
        return (float(load) * self.mean_torque) * ramp_factor(xm, t, ramp_time)

    def drag_torque(self, xm, t, rate, ramp_time: float):
        """Load torque on the output body turning at ``rate`` (rad/s, its absolute rate) at
        time ``t`` (s), N m: ``-ramp(t) * drag * rate``."""
        return (-self.drag * rate) * ramp_factor(xm, t, ramp_time)

    def to_dict(self) -> dict[str, Any]:
        """The ``[drive]`` table."""
        return {"mean_torque": self.mean_torque, "drag": self.drag}


def drive_problem(drive: Drive, rotor: Any) -> tuple[str, str] | None:
    """(field, message) when ``rotor`` cannot take a ``[drive]``, or None: a rotor type that
    declares ``takes_drive`` can (rigid and DMF rotors; a driveline has its own engine, whose
    mean gas torque drives it, and its own drag to ground)."""
    if rotor.takes_drive:
        return None
    if rotor.own_engine:
        return ("drive", f"a {rotor.type} rotor has its own engine and drag to ground ([rotor.engine], "
                         "ground_damping): remove [drive]")
    types = " or ".join(repr(name) for name, cls in ROTOR_CLASSES.items() if cls.takes_drive)
    return ("drive", f"a [drive] acts on a {types} rotor, not a {rotor.type!r} one")
