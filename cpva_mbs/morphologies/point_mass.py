"""Point-mass pendulum (PM-CPVA): a mass on a massless rod hinged to the rotor.

Pivot at radius r' (``pivot_radius``), mass m at distance rho (``length``) from the pivot,
swing angle phi relative to the rotor. Equation of motion (docs/physics.md §2):
``rho (theta'' + phi'') + r' theta'' cos(phi) + r' theta'^2 sin(phi) = -c phi' / (m rho)``.
Linear tuning order ``n = sqrt(r'/rho)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from cpva_mbs.design.tuning import point_mass_length_for_order
from cpva_mbs.mechanics import Channel, Link, TreeSystem
from cpva_mbs.model.reader import Section
from cpva_mbs.morphologies.base import AbsorberGroup, DesignSummary


@dataclass(frozen=True)
class PointMassGroup(AbsorberGroup):
    """``count`` identical point-mass pendula.

    Parameters
    ----------
    count : int
        Pendula in the group, spaced evenly around the rotor.
    mass : float
        Mass of EACH pendulum, kg.
    pivot_radius : float
        r', distance from the rotor axis to the pivot, m.
    length : float
        rho, distance from the pivot to the mass, m.
    bearing_damping : float
        Viscous damping on the swing, N m s/rad.
    angle_offset : float
        Angular position of the first pendulum in the rotor frame, rad.
    initial_swing : float
        Swing angle of every pendulum at t = 0, rad (free-vibration studies).
    """

    morphology: ClassVar[str] = "point_mass"

    count: int
    mass: float
    pivot_radius: float
    length: float
    bearing_damping: float = 0.0
    angle_offset: float = 0.0
    initial_swing: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mass", "pivot_radius", "length"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"point_mass: {name} must be a finite number > 0, got {value!r}")
        if self.count < 1:
            raise ValueError(f"point_mass: count must be >= 1, got {self.count}")
        if not (math.isfinite(self.bearing_damping) and self.bearing_damping >= 0):
            raise ValueError(f"point_mass: bearing_damping must be >= 0, got {self.bearing_damping!r}")

    @classmethod
    def from_section(cls, sec: Section) -> "PointMassGroup":
        count = sec.integer("count", minimum=1)
        mass = sec.number("mass", positive=True, unit="kg")
        pivot_radius = sec.number("pivot_radius", positive=True, unit="m")
        has_length, has_order = sec.has("length"), sec.has("tuning_order")
        if has_length == has_order:
            raise sec.error("length", "give exactly one of 'length' (m) or 'tuning_order' (rho = r'/n^2)")
        if has_length:
            length = sec.number("length", positive=True, unit="m")
        else:
            order = sec.number("tuning_order", positive=True)
            length = point_mass_length_for_order(pivot_radius, order)
        damping = sec.number("bearing_damping", 0.0, nonnegative=True, unit="N m s/rad")
        offset_deg = sec.number("angle_offset_deg", 0.0, unit="deg")
        swing0 = sec.number("initial_swing", 0.0, minimum=-math.pi / 2, maximum=math.pi / 2, unit="rad")
        sec.done(extra_allowed=("morphology",))
        return cls(count, mass, pivot_radius, length, damping, math.radians(offset_deg), swing0)

    @property
    def linear_order(self) -> float:
        """sqrt(r'/rho)."""
        return math.sqrt(self.pivot_radius / self.length)

    def build(self, tree: TreeSystem, mount: int, label: str) -> None:
        for k, angle in enumerate(self.pendulum_angles()):
            # Radial unit vector of this pendulum in the rotor frame; y is the symmetry line
            # of the first pendulum (docs/physics.md §1).
            ex, ey = -math.sin(angle), math.cos(angle)
            index = tree.add_link(
                Link(
                    name=f"{label}.{k}",
                    parent=mount,
                    joint="revolute_z",
                    joint_position=(self.pivot_radius * ex, self.pivot_radius * ey),
                    mass=self.mass,
                    com=(self.length * ex, self.length * ey),
                    inertia=0.0,
                    damping=self.bearing_damping,
                    q0=self.initial_swing,
                )
            )
            tree.add_channel(f"{label}.{k}", Channel(((index, 1.0),)), role="swing")

    def linear_model(self):
        from cpva_mbs.analysis.linear import LinearPendulum

        return LinearPendulum(self.mass, self.pivot_radius, self.length, 0.0, self.bearing_damping, self.count)

    def locked_inertia(self) -> float:
        return self.count * self.mass * (self.pivot_radius + self.length) ** 2

    def design(self) -> DesignSummary:
        n = self.linear_order
        return DesignSummary(
            morphology=self.morphology,
            count=self.count,
            linear_order=n,
            linear_order_point_mass=n,
            equivalent_pivot_radius=self.pivot_radius,
            equivalent_length=self.length,
            equivalent_mass=self.mass,
        )
