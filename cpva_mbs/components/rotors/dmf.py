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

import numpy as np

from cpva_mbs.core.errors import ModelError
from cpva_mbs.mechanics import Channel, DiscreteState, Link, TreeSystem
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign
from cpva_mbs.model.linear import LinearRotor
from cpva_mbs.model.reader import Section
from cpva_mbs.components.rotors.base import BuildContext, Rotor, RotorMount, rotor_outline
from cpva_mbs.components.rotors.dmf_elements import (
    end_stop_torque,
    hysteresis_torque,
    play_update,
    stage_level,
    stage_torque,
)
from cpva_mbs.mechanics.shapes import Shape, circle, polyline

PRIMARY_RING = (1.06, 1.2)
"""Inner and outer radius of the drawn primary ring, as fractions of the secondary's outline
radius (a drawing size)."""
ARC_SPRING_SPAN = 0.6 * math.pi
"""Angle each drawn arc spring spans, rad (a drawing size)."""

def dmf_shapes(outer_radius: float | None) -> list[Shape]:
    """A dual-mass flywheel drawn in the rotor frame (m): the secondary, the absorbers'
    carrier, as the rotor outline of ``outer_radius`` with its reference mark (tag
    ``"secondary"``); the primary as a ring around it (:data:`PRIMARY_RING` of
    ``outer_radius``, role ``"flywheel"``, tag ``"primary"``) holding two arc springs (zigzags along
    the ring, tag ``"arc spring"``). None: the axis alone."""
    shapes = rotor_outline(outer_radius, "secondary")
    if outer_radius is None:
        return shapes
    inner, outer = (f * float(outer_radius) for f in PRIMARY_RING)
    shapes += [circle((0.0, 0.0), inner, "flywheel", "primary"), circle((0.0, 0.0), outer, "flywheel", "primary")]
    mid, amp = 0.5 * (inner + outer), 0.3 * (outer - inner)
    u = np.linspace(0.0, 1.0, 49)
    for centre in (0.0, math.pi):  # two springs, centred on the +-x axis
        angle = centre + (u - 0.5) * ARC_SPRING_SPAN
        radius = mid + amp * np.where(np.arange(len(u)) % 2 == 0, 1.0, -1.0)
        radius[0] = radius[-1] = mid
        shapes.append(polyline(np.stack([radius * np.cos(angle), radius * np.sin(angle)], -1), "flywheel", "arc spring"))
    return shapes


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
        # the reader's checks, in its order and words (a single number stands for one stage)
        stiffness = checks.numbers(_as_tuple(self.stiffness), "stiffness", positive=True, unit="N m/rad")
        assign(self, "stiffness", stiffness)
        limits = checks.numbers(self.stage_limits, "stage_limits", positive=True, length=len(stiffness) - 1,
                                nonempty=False, unit="rad")
        assign(self, "stage_limits", limits)
        assign(self, "damping", checks.number(self.damping, "damping", nonnegative=True, unit="N m s/rad"))
        hysteresis = checks.numbers(_as_tuple(self.hysteresis_torque), "hysteresis_torque", nonnegative=True,
                                    unit="N m")
        if len(hysteresis) not in (1, len(stiffness)):
            raise ModelError(f"expected one value or one per stage ({len(stiffness)}), got {len(hysteresis)}",
                             field="hysteresis_torque")
        assign(self, "hysteresis_torque", hysteresis)
        assign(self, "hysteresis_width", checks.number(self.hysteresis_width, "hysteresis_width", positive=True,
                                                       unit="rad"))
        max_angle = checks.optional_number(self.max_angle, "max_angle", positive=True, unit="rad")
        assign(self, "max_angle", max_angle)
        assign(self, "stop_stiffness", checks.optional_number(self.stop_stiffness, "stop_stiffness", positive=True,
                                                              unit="N m/rad"))
        if limits and any(b <= a for a, b in zip(limits, limits[1:])):
            raise ModelError(f"expected increasing angles (rad), got {list(limits)}", field="stage_limits")
        if max_angle is not None and limits and max_angle <= limits[-1]:
            raise ModelError(f"expected an angle beyond the last stage limit {limits[-1]} rad, got {max_angle}",
                             field="max_angle")

    def to_dict(self) -> dict:
        """The ``arc_spring`` table (one hysteresis level for all stages as a single number)."""
        h = self.hysteresis_torque
        out = {"stiffness": list(self.stiffness), "stage_limits": list(self.stage_limits), "damping": self.damping,
               "hysteresis_torque": h[0] if len(h) == 1 else list(h), "hysteresis_width": self.hysteresis_width,
               "max_angle": self.max_angle, "stop_stiffness": self.stop_stiffness}
        return {k: v for k, v in out.items() if v is not None}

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
    takes_drive: ClassVar[bool] = True
    takes_run_up: ClassVar[bool] = True
    contact_events: ClassVar[bool] = True

    primary_inertia: float
    secondary_inertia: float
    speed_rpm: float
    arc_spring: ArcSpring = field(default_factory=lambda: ArcSpring((1.0,)))
    primary_damping: float = 0.0
    secondary_damping: float = 0.0

    def __post_init__(self) -> None:
        # the reader's checks, in its order and words
        for name, unit in (("primary_inertia", "kg m^2"), ("secondary_inertia", "kg m^2"), ("speed_rpm", "rpm")):
            assign(self, name, checks.number(getattr(self, name), name, positive=True, unit=unit))
        for name in ("primary_damping", "secondary_damping"):
            assign(self, name, checks.number(getattr(self, name), name, nonnegative=True, unit="N m s/rad"))
        checks.instance(self.arc_spring, ArcSpring, "arc_spring")

    @classmethod
    def from_section(cls, sec: Section) -> "DMFRotor":
        j1 = sec.number("primary_inertia", positive=True, unit="kg m^2")
        j2 = sec.number("secondary_inertia", positive=True, unit="kg m^2")
        speed = sec.number("speed_rpm", positive=True, unit="rpm")
        c1 = sec.number("primary_damping", 0.0, nonnegative=True, unit="N m s/rad")
        c2 = sec.number("secondary_damping", 0.0, nonnegative=True, unit="N m s/rad")
        spring = read_arc_spring(sec.section("arc_spring"))
        sec.done(extra_allowed=("type",))
        return sec.construct(cls, j1, j2, speed, spring, c1, c2)

    @property
    def omega0(self) -> float:
        """Natural frequency of the two flywheels on the first-stage spring, rad/s:
        sqrt(k (J1 + J2)/(J1 J2))."""
        j1, j2 = self.primary_inertia, self.secondary_inertia
        return math.sqrt(self.arc_spring.stiffness[0] * (j1 + j2) / (j1 * j2))

    def total_inertia(self) -> float:
        """``primary_inertia + secondary_inertia``, kg m^2."""
        return float(self.primary_inertia + self.secondary_inertia)

    def build(self, tree: TreeSystem, context: BuildContext = BuildContext()) -> RotorMount:
        """Add the primary and secondary to an empty ``tree``. ``context`` is unused: a run-up drives this
        rotor through the model's coupling."""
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

    def mechanism_shapes(self, outer_radius: float | None = None) -> list[Shape]:
        """The two halves (rotor frame, m; :func:`dmf_shapes`)."""
        return dmf_shapes(outer_radius)

    def linear_model(self):
        """First-stage stiffness and viscous damping; hysteresis and end stop are not linear."""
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
        """The ``[rotor]`` table with its ``arc_spring``."""
        return {"type": self.type, "primary_inertia": self.primary_inertia,
                "secondary_inertia": self.secondary_inertia, "speed_rpm": self.speed_rpm,
                "primary_damping": self.primary_damping, "secondary_damping": self.secondary_damping,
                "arc_spring": self.arc_spring.to_dict()}


def _as_tuple(value):
    """A single number as a one-entry tuple (a model file may give one number for one stage)."""
    return (value,) if checks.is_number(value) else value


def read_arc_spring(sec: Section) -> ArcSpring:
    """Read an ``arc_spring`` table (``[rotor.arc_spring]`` of a DMF or driveline rotor).

    Raises
    ------
    ModelError
        Naming the file and the field.
    """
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
    return sec.construct(ArcSpring, stiffness, limits, damping, hysteresis, width, max_angle, stop)
