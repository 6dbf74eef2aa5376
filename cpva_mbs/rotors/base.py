"""The interface every rotor type implements."""
from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

from cpva_mbs.units import rpm_to_rad_s
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.model.reader import Section
from cpva_mbs.shapes import Shape, circle, polyline

AXIS_RADIUS = 0.02
"""Radius of the drawn rotor axis, as a fraction of the outline radius (a drawing size)."""
MARK_LENGTH = 0.08
"""Length of the outline's radial reference mark, as a fraction of its radius (a drawing size)."""


def rotor_outline(outer_radius: float | None, tag: str = "") -> list[Shape]:
    """A rotor outline of ``outer_radius`` (m) with its reference mark on +y and the axis
    (role ``"rotor"``, tagged ``tag``); the axis alone (radius 1 mm) when ``outer_radius`` is None.

    Raises
    ------
    ValueError
        ``outer_radius`` not None and not a finite number > 0 (m).
    """
    if outer_radius is None:
        return [circle((0.0, 0.0), 1e-3, "pivot", "axis")]
    radius = float(outer_radius)
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"outer_radius: expected a rotor radius > 0 m, got {outer_radius!r}")
    return [circle((0.0, 0.0), radius, "rotor", tag),
            polyline([(0.0, (1.0 - MARK_LENGTH) * radius), (0.0, radius)], "rotor", tag),
            circle((0.0, 0.0), AXIS_RADIUS * radius, "pivot", "axis")]


@dataclass(frozen=True)
class RotorMount:
    """Where a built rotor takes its excitation and carries its absorbers.

    Attributes
    ----------
    excited : int
        Link index on which the engine torque acts.
    mount : int
        Link index on which every absorber group is mounted.
    """

    excited: int
    mount: int


class Rotor(ABC):
    """A rotor type. Subclasses are frozen dataclasses with at least ``speed_rpm``.

    Their constructor checks every value in the words of the model file reader
    (:mod:`cpva_mbs.model.checks`), and :meth:`to_dict` writes the ``[rotor]`` table that
    :meth:`from_section` reads back into an equal rotor.

    The built tree must define the channel ``"rotor"``: the absolute angle of the body whose
    acceleration the analysis judges (the absorbers' carrier).
    """

    type: ClassVar[str]
    speed_rpm: float

    @property
    def speed(self) -> float:
        """Initial (nominal) mean speed, rad/s; also sets the excitation frequency."""
        return rpm_to_rad_s(self.speed_rpm)

    @classmethod
    @abstractmethod
    def from_section(cls, sec: Section) -> "Rotor":
        """Read and validate from the ``[rotor]`` table."""

    @abstractmethod
    def build(self, tree: TreeSystem) -> RotorMount:
        """Add the rotor's bodies (and internal forces) to an empty tree."""

    @abstractmethod
    def with_added_inertia(self, inertia: float) -> "Rotor":
        """The same rotor with ``inertia`` (kg m^2) rigidly added to the absorbers' carrier."""

    @abstractmethod
    def linear_model(self):
        """:class:`cpva_mbs.model.linear.LinearRotor` (stiffness linearised at zero
        relative angle)."""

    def linear_channels(self) -> tuple[str, ...]:
        """Channels giving the absolute angles of the rotor inertias, in the order of the
        analytic linear model's rotor coordinates."""
        return ("rotor",)

    def mechanism_shapes(self, outer_radius: float | None = None) -> list[Shape]:
        """What the rotor looks like (rotor frame, m): a list of :class:`cpva_mbs.shapes.Shape`.

        No rotor here has a radius of its own, so the outline is drawn at ``outer_radius`` (m;
        :mod:`cpva_mbs.plots.mechanism` passes a margin beyond the absorbers' outermost point);
        None draws the axis alone. This default: the outline circle, a radial reference mark on
        the +y axis (the rotor's angle zero, which shows the rotation in the ground frame) and
        the axis.
        """
        return rotor_outline(outer_radius, "rotor")

    def to_dict(self) -> dict[str, Any]:
        """The ``[rotor]`` table, with its ``type``: what :meth:`from_section` reads back into an
        equal rotor. This default (the dataclass fields as they are) suits a plug-in whose file
        fields are its attributes."""
        out = {"type": self.type}
        out.update(dataclasses.asdict(self))  # type: ignore[arg-type]
        return out
