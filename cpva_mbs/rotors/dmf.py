"""Dual-mass flywheel (DMF): primary and secondary joined by arc springs with hysteresis.

The engine torque acts on the primary; every absorber group rides on the secondary, whose
absolute angle is the ``"rotor"`` channel that the analysis judges. In the tree the primary
is a root joint (absolute angle) and the secondary a child joint whose coordinate is the
DMF's relative angle x = theta_2 - theta_1, on which the arc-spring torque acts directly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

from cpva_mbs.mechanics import Channel, DiscreteState, Link, TreeSystem
from cpva_mbs.model.reader import Section
from cpva_mbs.rotors.base import Rotor, RotorMount
from cpva_mbs.rotors.dmf_elements import (
    end_stop_torque,
    hysteresis_torque,
    play_update,
    stage_level,
    stage_torque,
)

HYSTERESIS_BLEND = 1e-3
"""Half-width (rad) over which a per-stage hysteresis level blends into the next."""


@dataclass(frozen=True)
class ArcSpring:
    """The DMF's spring set (SI).

    Parameters
    ----------
    stiffness : tuple of float
        Stage stiffnesses, N m/rad (one value: linear spring).
    stage_limits : tuple of float
        |x| at which stage i+1 begins, rad (one fewer than stiffnesses).
    damping : float
        Viscous damping between primary and secondary, N m s/rad.
    hysteresis_torque : tuple of float
        Hysteresis (friction) torque level per stage, N m (one value: all stages).
    hysteresis_width : float
        Travel of the stick phase at a reversal, rad (stick stiffness = level/width).
    max_angle : float or None
        End stop: |x| beyond it meets ``stop_stiffness``, rad.
    stop_stiffness : float or None
        N m/rad; default 100 x the last stage stiffness.
    """

    stiffness: tuple[float, ...]
    stage_limits: tuple[float, ...] = ()
    damping: float = 0.0
    hysteresis_torque: tuple[float, ...] = (0.0,)
    hysteresis_width: float = 1e-3
    max_angle: float | None = None
    stop_stiffness: float | None = None

    def __post_init__(self) -> None:
        if not self.stiffness or any(not (math.isfinite(k) and k > 0) for k in self.stiffness):
            raise ValueError(f"arc_spring.stiffness: expected numbers > 0 N m/rad, got {self.stiffness}")
        if len(self.stage_limits) != len(self.stiffness) - 1:
            raise ValueError(
                f"arc_spring.stage_limits: {len(self.stiffness)} stages need {len(self.stiffness) - 1} limits, "
                f"got {len(self.stage_limits)}"
            )
        limits = self.stage_limits
        if any(b <= a for a, b in zip(limits, limits[1:])) or (limits and limits[0] <= 0):
            raise ValueError(f"arc_spring.stage_limits: expected positive, increasing angles (rad), got {list(limits)}")
        if len(self.hysteresis_torque) not in (1, len(self.stiffness)):
            raise ValueError(
                f"arc_spring.hysteresis_torque: expected one value or one per stage ({len(self.stiffness)}), "
                f"got {len(self.hysteresis_torque)}"
            )
        if any(h < 0 for h in self.hysteresis_torque):
            raise ValueError("arc_spring.hysteresis_torque: expected values >= 0 N m")
        if not self.hysteresis_width > 0:
            raise ValueError("arc_spring.hysteresis_width: expected a width > 0 rad")
        if self.max_angle is not None:
            if not self.max_angle > 0:
                raise ValueError("arc_spring.max_angle: expected an angle > 0 rad")
            if limits and self.max_angle <= limits[-1]:
                raise ValueError(
                    f"arc_spring.max_angle: expected an angle beyond the last stage limit {limits[-1]} rad"
                )

    @property
    def levels(self) -> tuple[float, ...]:
        """Hysteresis level per stage, N m."""
        h = self.hysteresis_torque
        return h * len(self.stiffness) if len(h) == 1 else h

    @property
    def end_stiffness(self) -> float:
        return self.stop_stiffness if self.stop_stiffness is not None else 100.0 * self.stiffness[-1]

    def torque(self, xm, x, x_t, anchor):
        """Torque on the relative coordinate (N m): springs, damping, hysteresis, end stop."""
        total = stage_torque(xm, x, self.stiffness, self.stage_limits) - self.damping * x_t
        if any(self.levels):
            level = stage_level(xm, x, self.levels, self.stage_limits, HYSTERESIS_BLEND)
            total = total + hysteresis_torque(xm, x, anchor, level, self.hysteresis_width)
        if self.max_angle is not None:
            total = total + end_stop_torque(xm, x, self.max_angle, self.end_stiffness)
        return total


@dataclass(frozen=True)
class DMFRotor(Rotor):
    """Dual-mass flywheel.

    Parameters
    ----------
    primary_inertia, secondary_inertia : float
        kg m^2.
    speed_rpm : float
        Initial speed of both flywheels, rpm; also sets the excitation frequencies.
    arc_spring : ArcSpring
    primary_damping, secondary_damping : float
        Viscous damping of each flywheel to ground, N m s/rad.
    """

    type: ClassVar[str] = "dmf"

    primary_inertia: float
    secondary_inertia: float
    speed_rpm: float
    arc_spring: ArcSpring = field(default_factory=lambda: ArcSpring((1.0,)))
    primary_damping: float = 0.0
    secondary_damping: float = 0.0

    def __post_init__(self) -> None:
        for name in ("primary_inertia", "secondary_inertia", "speed_rpm"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"dmf rotor: {name} must be > 0, got {value!r}")

    @classmethod
    def from_section(cls, sec: Section) -> "DMFRotor":
        j1 = sec.number("primary_inertia", positive=True, unit="kg m^2")
        j2 = sec.number("secondary_inertia", positive=True, unit="kg m^2")
        speed = sec.number("speed_rpm", positive=True, unit="rpm")
        c1 = sec.number("primary_damping", 0.0, nonnegative=True, unit="N m s/rad")
        c2 = sec.number("secondary_damping", 0.0, nonnegative=True, unit="N m s/rad")
        spring_sec = sec.section("arc_spring")
        spring = _arc_spring(spring_sec)
        sec.done(extra_allowed=("type",))
        return cls(j1, j2, speed, spring, c1, c2)

    @property
    def omega0(self) -> float:
        """Natural frequency of the two flywheels on the first-stage spring, rad/s:
        sqrt(k (J1 + J2)/(J1 J2))."""
        j1, j2 = self.primary_inertia, self.secondary_inertia
        return math.sqrt(self.arc_spring.stiffness[0] * (j1 + j2) / (j1 * j2))

    def build(self, tree: TreeSystem) -> RotorMount:
        primary = tree.add_link(
            Link("primary", -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), self.primary_inertia,
                 v0=self.speed, damping=self.primary_damping)
        )
        secondary = tree.add_link(
            Link("secondary", primary, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), self.secondary_inertia)
        )
        tree.add_channel("rotor", Channel(((primary, 1.0), (secondary, 1.0))))
        tree.add_channel("primary", Channel(((primary, 1.0),)))
        tree.add_channel("dmf_angle", Channel(((secondary, 1.0),)))
        spring = self.arc_spring
        anchor = None
        if any(spring.levels):
            width = spring.hysteresis_width
            anchor = tree.add_state(
                DiscreteState("dmf_hysteresis_anchor", 0.0, lambda q, q_t, a: play_update(q[secondary], a, width))
            )
        c2 = self.secondary_damping

        def forces(xm, t, q, q_t):
            x, x_t = q[secondary], q_t[secondary]
            out = [(secondary, spring.torque(xm, x, x_t, anchor.current if anchor is not None else 0.0))]
            if c2:
                # damping of the secondary to ground acts on its absolute rate q0' + x'
                drag = -c2 * (q_t[primary] + x_t)
                out += [(primary, drag), (secondary, drag)]
            return out

        tree.add_force(forces)
        return RotorMount(excited=primary, mount=secondary)

    def linear_model(self):
        """First-stage stiffness and viscous damping; hysteresis and end stop are not linear."""
        from cpva_mbs.analysis.linear import LinearRotor

        return LinearRotor.dmf(
            self.primary_inertia, self.secondary_inertia, self.arc_spring.stiffness[0],
            damping=self.arc_spring.damping, primary_damping=self.primary_damping,
            secondary_damping=self.secondary_damping,
        )

    def linear_channels(self) -> tuple[str, ...]:
        return ("primary", "rotor")

    def with_added_inertia(self, inertia: float) -> "DMFRotor":
        return replace(self, secondary_inertia=self.secondary_inertia + inertia)

    def to_dict(self) -> dict:
        import dataclasses

        out = {"type": self.type}
        out.update(dataclasses.asdict(self))
        return out


def _arc_spring(sec: Section) -> ArcSpring:
    """Read ``[rotor.arc_spring]``."""
    raw = sec.data.get("stiffness")
    if isinstance(raw, list):
        stiffness = sec.numbers("stiffness", positive=True, unit="N m/rad")
    else:
        stiffness = (sec.number("stiffness", positive=True, unit="N m/rad"),)
    limits = sec.numbers("stage_limits", (), positive=True, length=len(stiffness) - 1, nonempty=False, unit="rad")
    damping = sec.number("damping", 0.0, nonnegative=True, unit="N m s/rad")
    raw_h = sec.data.get("hysteresis_torque", 0.0)
    if isinstance(raw_h, list):
        hysteresis = sec.numbers("hysteresis_torque", nonnegative=True, unit="N m")
        if len(hysteresis) != len(stiffness):
            raise sec.error("hysteresis_torque", f"expected one value or one per stage ({len(stiffness)}), got {len(hysteresis)}")
    else:
        hysteresis = (sec.number("hysteresis_torque", 0.0, nonnegative=True, unit="N m"),)
    width = sec.number("hysteresis_width", 1e-3, positive=True, unit="rad")
    max_angle = sec.number("max_angle", None, positive=True, unit="rad")
    stop = sec.number("stop_stiffness", None, positive=True, unit="N m/rad")
    sec.done()
    if limits and any(b <= a for a, b in zip(limits, limits[1:])):
        raise sec.error("stage_limits", f"expected increasing angles (rad), got {list(limits)}")
    if max_angle is not None and limits and max_angle <= limits[-1]:
        raise sec.error("max_angle", f"expected an angle beyond the last stage limit {limits[-1]} rad, got {max_angle}")
    try:
        return ArcSpring(stiffness, limits, damping, hysteresis, width, max_angle, stop)
    except ValueError as exc:
        raise sec.error(None, str(exc)) from None
