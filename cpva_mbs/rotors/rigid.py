"""Rigid rotor (single-mass flywheel) running free about a fixed axis."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import ClassVar

from cpva_mbs.mechanics import Channel, Link, TreeSystem
from cpva_mbs.model.reader import Section
from cpva_mbs.rotors.base import Rotor, RotorMount


@dataclass(frozen=True)
class RigidRotor(Rotor):
    """A rigid rotor of moment of inertia ``inertia`` (kg m^2) starting at ``speed_rpm`` (rpm)
    and then running free (no speed control). ``damping`` (N m s/rad) is viscous, to ground."""

    type: ClassVar[str] = "rigid"

    inertia: float
    speed_rpm: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.inertia) and self.inertia > 0):
            raise ValueError(f"rigid rotor: inertia must be > 0, got {self.inertia!r}")
        if not (math.isfinite(self.speed_rpm) and self.speed_rpm > 0):
            raise ValueError(f"rigid rotor: speed_rpm must be > 0, got {self.speed_rpm!r}")

    @classmethod
    def from_section(cls, sec: Section) -> "RigidRotor":
        inertia = sec.number("inertia", positive=True, unit="kg m^2")
        speed = sec.number("speed_rpm", positive=True, unit="rpm")
        damping = sec.number("damping", 0.0, nonnegative=True, unit="N m s/rad")
        sec.done(extra_allowed=("type",))
        return cls(inertia, speed, damping)

    def build(self, tree: TreeSystem) -> RotorMount:
        index = tree.add_link(
            Link(
                name="rotor",
                parent=-1,
                joint="revolute_z",
                joint_position=(0.0, 0.0),
                mass=0.0,
                com=(0.0, 0.0),
                inertia=self.inertia,
                v0=self.speed,
                damping=self.damping,
            )
        )
        tree.add_channel("rotor", Channel(((index, 1.0),)))
        return RotorMount(excited=index, mount=index)

    def linear_model(self):
        from cpva_mbs.analysis.linear import LinearRotor

        return LinearRotor.rigid(self.inertia, self.damping)

    def with_added_inertia(self, inertia: float) -> "RigidRotor":
        return replace(self, inertia=self.inertia + inertia)
