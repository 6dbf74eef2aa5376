"""Rigid rotor (single-mass flywheel) running free about a fixed axis."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

from cpva_mbs.mechanics import Channel, Link, TreeSystem
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign
from cpva_mbs.model.linear import LinearRotor
from cpva_mbs.model.reader import Section
from cpva_mbs.components.rotors.base import BuildContext, Rotor, RotorMount, rotor_outline
from cpva_mbs.mechanics.shapes import Shape


@dataclass(frozen=True)
class RigidRotor(Rotor):
    """A rigid rotor of moment of inertia ``inertia`` (kg m^2) starting at ``speed_rpm`` (rpm)
    and then running free (no speed control). ``damping`` (N m s/rad) is viscous, to ground."""

    type: ClassVar[str] = "rigid"
    takes_drive: ClassVar[bool] = True
    takes_run_up: ClassVar[bool] = True
    contact_events: ClassVar[bool] = True

    inertia: float
    speed_rpm: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        # the reader's checks, in its order and words
        assign(self, "inertia", checks.number(self.inertia, "inertia", positive=True, unit="kg m^2"))
        assign(self, "speed_rpm", checks.number(self.speed_rpm, "speed_rpm", positive=True, unit="rpm"))
        assign(self, "damping", checks.number(self.damping, "damping", nonnegative=True, unit="N m s/rad"))

    @classmethod
    def from_section(cls, sec: Section) -> "RigidRotor":
        inertia = sec.number("inertia", positive=True, unit="kg m^2")
        speed = sec.number("speed_rpm", positive=True, unit="rpm")
        damping = sec.number("damping", 0.0, nonnegative=True, unit="N m s/rad")
        sec.done(extra_allowed=("type",))
        return sec.construct(cls, inertia, speed, damping)

    def to_dict(self) -> dict:
        """The ``[rotor]`` table."""
        return {"type": self.type, "inertia": self.inertia, "speed_rpm": self.speed_rpm, "damping": self.damping}

    def build(self, tree: TreeSystem, context: BuildContext = BuildContext()) -> RotorMount:
        """Add the flywheel to an empty ``tree``. ``context`` is unused: a run-up drives this
        rotor through the model's coupling."""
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

    def mechanism_shapes(self, outer_radius: float | None = None) -> list[Shape]:
        """The flywheel's outline of ``outer_radius`` (m) with its reference mark and the axis
        (rotor frame; :func:`cpva_mbs.components.rotors.base.rotor_outline`)."""
        return rotor_outline(outer_radius, "rotor")

    def linear_model(self):
        return LinearRotor.rigid(self.inertia, self.damping)

    def total_inertia(self) -> float:
        """``inertia``, kg m^2."""
        return float(self.inertia)

    def with_added_inertia(self, inertia: float) -> "RigidRotor":
        return replace(self, inertia=self.inertia + inertia)
