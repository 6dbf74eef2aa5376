"""Point-mass pendulum (PM-CPVA): a mass on a massless rod hinged to the rotor.

Pivot at radius r' (``pivot_radius``), mass m at distance rho (``length``) from the pivot,
swing angle phi relative to the rotor. Equation of motion (docs/theory.md §2):
``rho (theta'' + phi'') + r' theta'' cos(phi) + r' theta'^2 sin(phi) = -c phi' / (m rho)``.
Linear tuning order ``n = sqrt(r'/rho)``. Optional elastic end stops on phi
(:mod:`cpva_mbs.contact.stops`, the ``[absorbers.stops]`` table).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

import numpy as np

from cpva_mbs.contact.stops import EndStops, contact_step, read_stops, stop_kernels
from cpva_mbs.core.errors import ModelError
from cpva_mbs.design.tuning import point_mass_length_for_order
from cpva_mbs.mechanics import Channel, Link, TreeSystem
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign
from cpva_mbs.model.labels import pendulum_label
from cpva_mbs.model.linear import LinearPendulum
from cpva_mbs.model.reader import Section
from cpva_mbs.components.morphologies.base import BOB_RADIUS, PIVOT_RADIUS, AbsorberGroup, DesignSummary
from cpva_mbs.mechanics.shapes import Shape, circle, place, polyline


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
    stops : EndStops or None
        Elastic end stops on the swing angle (:class:`cpva_mbs.contact.stops.EndStops`, stop
        angles within (-pi, pi) rad), or None: the swing is unbounded (the pendulum may turn
        over its pivot).
    """

    morphology: ClassVar[str] = "point_mass"
    short_name: ClassVar[str | None] = "PM"
    linear_coordinate: ClassVar[str] = "rod angle"

    count: int
    mass: float
    pivot_radius: float
    length: float
    bearing_damping: float = 0.0
    angle_offset: float = 0.0
    initial_swing: float = 0.0
    stops: EndStops | None = None

    def __post_init__(self) -> None:
        # the reader's checks, in its order and words (fields as the model file names them)
        assign(self, "count", checks.integer(self.count, "count", minimum=1))
        assign(self, "mass", checks.number(self.mass, "mass", positive=True, unit="kg"))
        assign(self, "pivot_radius", checks.number(self.pivot_radius, "pivot_radius", positive=True, unit="m"))
        assign(self, "length", checks.number(self.length, "length", positive=True, unit="m"))
        assign(self, "bearing_damping", checks.number(self.bearing_damping, "bearing_damping", nonnegative=True,
                                                      unit="N m s/rad"))
        assign(self, "angle_offset", checks.number(self.angle_offset, "angle_offset_deg", unit="deg"))
        assign(self, "initial_swing", checks.number(self.initial_swing, "initial_swing", minimum=-math.pi / 2,
                                                    maximum=math.pi / 2, unit="rad"))
        if self.stops is not None:
            stops = checks.instance(self.stops, EndStops, "stops")
            if not (-math.pi < stops.lower and stops.upper < math.pi):
                raise ModelError(f"expected stops within (-180, 180) deg (one at the upside-down pose or past it "
                                 f"cannot keep the pendulum from turning over), got [{math.degrees(stops.lower):.6g}, "
                                 f"{math.degrees(stops.upper):.6g}] deg", field="stops.angles_deg")
            if not stops.lower < self.initial_swing < stops.upper:
                raise ModelError(f"expected a swing between the stops ({stops.lower:.6g}, {stops.upper:.6g}) rad, got "
                                 f"{self.initial_swing!r}", field="initial_swing")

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
        stops = read_stops(sec, None, length, "a point-mass pendulum has no swing limit of its own")
        sec.done(extra_allowed=("morphology",))
        return sec.construct(cls, count, mass, pivot_radius, length, damping, math.radians(offset_deg), swing0, stops)

    @classmethod
    def legend_order(cls, table: Mapping[str, Any]) -> float:
        """``sqrt(pivot_radius / length)`` of the stored table."""
        return math.sqrt(float(table["pivot_radius"]) / float(table["length"]))

    def to_dict(self) -> dict:
        """The group's ``[[absorbers]]`` table (``length``, not a ``tuning_order``; a ``stops``
        table only with stops)."""
        out = {"morphology": self.morphology, "count": self.count, "mass": self.mass,
               "pivot_radius": self.pivot_radius, "length": self.length, "bearing_damping": self.bearing_damping,
               "angle_offset_deg": checks.to_degrees(self.angle_offset), "initial_swing": self.initial_swing}
        if self.stops is not None:
            out["stops"] = self.stops.to_dict(checks.to_degrees)
        return out

    @property
    def contact_model(self) -> str | None:
        """``"stops"`` with end stops (their strikes are contacts that ``cpva-mbs contact``
        reports), else None."""
        return "stops" if self.stops is not None else None

    def swing_limit(self) -> float | None:
        """With stops the nearer stop's |angle| (rad), else None (nothing stops the swing)."""
        return min(-self.stops.lower, self.stops.upper) if self.stops is not None else None

    def swing_stops(self) -> tuple[float, float] | None:
        """The stops' angles ``(lower, upper)``, rad, or None without stops."""
        return (self.stops.lower, self.stops.upper) if self.stops is not None else None

    def max_step(self, speed: float, excitation_orders=()) -> float | None:
        """With stops the step that resolves a strike (:func:`cpva_mbs.contact.stops.contact_step`
        for the pendulum's inertia m rho^2 about its pivot), s; else None."""
        if self.stops is None:
            return None
        return contact_step(self.mass * self.length**2, self.stops)

    @property
    def linear_order(self) -> float:
        """sqrt(r'/rho)."""
        return math.sqrt(self.pivot_radius / self.length)

    def build(self, tree: TreeSystem, mount: int, label: str) -> None:
        for k, angle in enumerate(self.pendulum_angles()):
            # Radial unit vector of this pendulum in the rotor frame; y is the symmetry line
            # of the first pendulum (docs/theory.md §1).
            ex, ey = -math.sin(angle), math.cos(angle)
            index = tree.add_link(
                Link(
                    name=pendulum_label(label, k),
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
            tree.add_channel(pendulum_label(label, k), Channel(((index, 1.0),)), role="swing")
            if self.stops is not None:
                add_stops(tree, pendulum_label(label, k), index, self.stops)

    def mechanism_shapes(self, swing: float, pendulum: int, label: str) -> list[Shape]:
        """Pendulum ``pendulum`` at swing angle ``swing`` (rad, the rod's angle relative to the
        rotor): its pivot at ``pivot_radius`` on its radial line, the rod and the bob at
        ``length`` from the pivot (the point of :meth:`build`'s link), in the rotor frame (m).
        The bob's drawn radius is :data:`~cpva_mbs.components.morphologies.base.BOB_RADIUS` of the length."""
        phi = self.check_pose(swing, pendulum)
        pivot = np.array([0.0, self.pivot_radius])
        bob = pivot + self.length * np.array([-math.sin(phi), math.cos(phi)])
        shapes = [polyline([pivot, bob], "link", pendulum_label(label, pendulum)),
                  circle(bob, BOB_RADIUS * self.length, "body", pendulum_label(label, pendulum)),
                  circle(pivot, PIVOT_RADIUS * self.length, "pivot")]
        return place(shapes, self.pendulum_angles()[int(pendulum)])

    def linear_model(self):
        return LinearPendulum(self.mass, self.pivot_radius, self.length, 0.0, self.bearing_damping, self.count)

    def solved_length(self) -> tuple[str, float]:
        """The rod ``length`` (m) that ``tuning_order`` gives."""
        return "length", float(self.length)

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


def add_stops(tree: TreeSystem, name: str, coordinate: int, stops: EndStops, scale: float = 1.0) -> None:
    """The end stops of pendulum ``name`` on its swing coordinate ``coordinate``: their force
    (times ``scale``, the real pendula it stands for), their signals ``<name>.stop.<signal>``
    (:data:`cpva_mbs.contact.stops.SIGNALS`, per real pendulum: what the contact-events
    analysis reads as an end cap's) and a check that fails the run at a penetration beyond
    ``max_penetration``."""
    force, signals, check = stop_kernels(stops, coordinate, scale)
    tree.add_force(force)
    for key, kernel in signals.items():
        tree.diagnostics[f"{name}.stop.{key}"] = kernel
    tree.checks.append((f"{name}.stop: penetration {{value:.3g}} m beyond max_penetration = {stops.max_penetration:g} m "
                        f"at t = {{time:.6g}} s (the stop is too soft to stop the pendulum)", check))
