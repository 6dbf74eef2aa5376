"""Starter motor: a DC motor's linear torque-speed line through the pinion/ring-gear ratio.

A series/permanent-magnet DC starter delivers pinion torque
``T_p = T_stall (1 - omega_p / omega_0)`` (stall torque at rest, zero at the no-load speed).
The pinion meshes with the flywheel ring gear (ratio i = ring teeth / pinion teeth), so on the
ring gear ``T = i T_stall (1 - i omega / omega_0)`` with omega the ring-gear (crank) speed.
The pinion drives through an overrunning clutch: the torque never turns negative. The starter
is disengaged (torque 0 from then on) once the engine runs, i.e. the crank speed first exceeds
``disengage_speed_rpm`` (a per-step latched state in the driveline).

Defaults: a 1.0 kW class passenger-car reduction starter (pinion stall torque 11 N m, pinion
no-load speed 3300 rpm, maximum power T_stall omega_0 / 4 = 0.95 kW) on a 135/10 ring gear:
148.5 N m at the ring gear at rest, no-load crank speed 244 rpm; against the paper's crank
dampings and the compression of the default engine it cranks at about 190 rpm (petrol
engines crank at 150-250 rpm). Calibrated (docs/dev/startup-calibration.md): the stall torque
sets the engagement jerk, a_A1max ~ T_ring / I7 = 1.1e3 rad/s^2 (the paper: 850-890), and the
DMF's phase-A twist (0.081 pi, the paper 0.092 pi); the previous 20 N m gave 1.9e3 rad/s^2.
"""
from __future__ import annotations

from dataclasses import dataclass

from cpva_mbs.core.units import rpm_to_rad_s
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign


@dataclass(frozen=True)
class Starter:
    """Starter motor and pinion (SI inside; field names say non-SI units).

    Parameters
    ----------
    pinion_stall_torque : float
        Pinion torque at rest, N m.
    pinion_no_load_speed_rpm : float
        Pinion speed where the torque line reaches zero, rpm.
    gear_ratio : float
        Ring-gear teeth / pinion teeth (> 1).
    disengage_speed_rpm : float
        Crank speed at which the starter is released (engine runs), rpm.
    """

    pinion_stall_torque: float = 11.0
    pinion_no_load_speed_rpm: float = 3300.0
    gear_ratio: float = 13.5
    disengage_speed_rpm: float = 500.0

    def __post_init__(self) -> None:
        # the model file reader's checks and words (fields of the [rotor.starter] table)
        for name, unit in (("pinion_stall_torque", "N m"), ("pinion_no_load_speed_rpm", "rpm"), ("gear_ratio", ""),
                           ("disengage_speed_rpm", "rpm")):
            assign(self, name, checks.number(getattr(self, name), name, positive=True, unit=unit))

    def to_dict(self) -> dict:
        """The ``[rotor.starter]`` table."""
        return {"pinion_stall_torque": self.pinion_stall_torque,
                "pinion_no_load_speed_rpm": self.pinion_no_load_speed_rpm, "gear_ratio": self.gear_ratio,
                "disengage_speed_rpm": self.disengage_speed_rpm}

    @property
    def ring_stall_torque(self) -> float:
        """Torque on the ring gear at rest, N m."""
        return self.gear_ratio * self.pinion_stall_torque

    @property
    def crank_no_load_speed(self) -> float:
        """Crank speed at which the torque line reaches zero, rad/s."""
        return rpm_to_rad_s(self.pinion_no_load_speed_rpm) / self.gear_ratio

    @property
    def disengage_speed(self) -> float:
        """rad/s."""
        return rpm_to_rad_s(self.disengage_speed_rpm)

    def torque(self, xm, crank_speed, engaged=1.0):
        """Torque on the ring gear (N m) at crank speed ``crank_speed`` (rad/s); ``engaged``
        is 1 while the pinion is in mesh, 0 after disengagement. Never negative (overrunning
        clutch)."""
        line = self.ring_stall_torque * (1.0 - crank_speed * (1.0 / self.crank_no_load_speed))
        return engaged * xm.maximum(line, xm.real(0.0))

    def engaged_update(self, crank_speed: float, engaged: float) -> float:
        """Latched engagement state after a step at ``crank_speed`` (rad/s): 1 until the
        speed first reaches the disengage speed, then 0 for good."""
        return 0.0 if (engaged < 0.5 or crank_speed >= self.disengage_speed) else 1.0
