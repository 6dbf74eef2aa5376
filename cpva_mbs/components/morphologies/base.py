"""The interface every absorber morphology implements.

The rotor, the simulation and the analysis only talk to :class:`AbsorberGroup`; nothing outside
a morphology's own module knows what kind of pendulum it is.
"""
from __future__ import annotations

import dataclasses
import math
import operator
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Mapping

from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.model.reader import Section
from cpva_mbs.mechanics.shapes import Shape, circle, place, polyline

if TYPE_CHECKING:
    from cpva_mbs.design.trapezoidal import TrapezoidGeometry


@dataclass(frozen=True)
class DesignSummary:
    """Design quantities of one absorber group (SI units).

    Attributes
    ----------
    morphology : str
    count : int
        Pendula in the group.
    linear_order : float
        Small-amplitude tuning order including every inertia the morphology has.
    linear_order_point_mass : float
        Order of the equivalent point mass alone, ``sqrt(r'/rho)``.
    equivalent_pivot_radius : float
        r' of the equivalent point-mass pendulum, m.
    equivalent_length : float
        rho of the equivalent point-mass pendulum, m.
    equivalent_mass : float
        Mass of ONE equivalent point-mass pendulum, kg.
    extra : dict
        Morphology-specific quantities (documented by the morphology).
    """

    morphology: str
    count: int
    linear_order: float
    linear_order_point_mass: float
    equivalent_pivot_radius: float
    equivalent_length: float
    equivalent_mass: float
    extra: dict = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out.update(out.pop("extra"))
        return out


BOB_RADIUS = 0.25
"""Radius of a drawn point-mass bob, as a fraction of the pendulum's length (a drawing size)."""
PIVOT_RADIUS = 0.06
"""Radius of a drawn joint, as a fraction of the pendulum's length (a drawing size)."""


class AbsorberGroup(ABC):
    """A group of identical pendula spaced evenly around the rotor.

    Subclasses are frozen dataclasses with at least ``count`` and ``angle_offset`` (rad, the
    angular position of the group's first pendulum in the rotor frame). Their constructor checks
    every value in the words of the model file reader (:mod:`cpva_mbs.model.checks`; a
    :class:`~cpva_mbs.core.errors.ModelError` whose ``field`` is the file's name of the field), and
    :meth:`to_dict` writes the ``[[absorbers]]`` table that :meth:`from_section` reads back into
    an equal group.

    What the rest of the package asks a morphology is declared here, with the defaults a new
    morphology gets: the class attributes below (set by a subclass as ``ClassVar``) and every
    method that is not abstract (docs/extending.md lists them). Nothing outside a morphology's
    own module branches on its name.
    """

    morphology: ClassVar[str]
    """The ``[[absorbers]] morphology`` name the registry files the class under; the groups'
    labels start with it (``"<morphology>[<g>]"``)."""

    short_name: ClassVar[str | None] = None
    """Short name in figure legends (``"PM"``, ``"T"``, ``"CS"`` as in the paper); None: the
    morphology name (:meth:`display_name`)."""
    swing_unit: ClassVar[str] = "rad"
    """Unit of the swing coordinate (``Result.swing``, the ``"swing"`` channels, the linear
    model's coordinate, :meth:`swing_limit`): ``"rad"`` for an angle, ``"m"`` for an arc length."""
    limit_kind: ClassVar[str] = "swing_limit"
    """What reaching :meth:`swing_limit` is, as a run-up event's kind: ``"swing_limit"`` or
    ``"slot_end"`` (:data:`cpva_mbs.analysis.run_up.EVENT_KINDS`)."""
    limit_name: ClassVar[str] = "swing limit"
    """The same in words, for labels and messages (``"swing limit"``, ``"slot end"``)."""
    linear_coordinate: ClassVar[str] = "swing coordinate"
    """What the swing coordinate is, in the linear model's coordinate descriptions (``"rod
    angle"``)."""
    path_design: ClassVar[bool] = False
    """The design command compares its path's order vs arc-length amplitude with the circle
    and the tautochrone of the same tuning and cuts its two bifilar slots (a group with
    ``max_travel``, ``shape``, ``lambda_value``, ``path()``, ``half_spacing``, ``roller_radius``,
    ``slot_clearance``, ``order_vs_amplitude``; :mod:`cpva_mbs.cli.design`)."""
    simulate_each: bool = True
    """Every pendulum simulated on its own coordinate (True); a group whose synchronous pendula
    may run as one representative has it as a field (default False there)."""
    contact_model: str | None = None
    """How the group's contacts are modelled (the roller groups' field: ``"rolling"``,
    ``"penalty"``, ``"auto"``, ``"events"``); None for a group without contacts."""

    count: int
    angle_offset: float

    @classmethod
    @abstractmethod
    def from_section(cls, sec: Section) -> "AbsorberGroup":
        """Read and validate the group from its ``[[absorbers]]`` table."""

    @abstractmethod
    def build(self, tree: TreeSystem, mount: int, label: str) -> None:
        """Add the group's bodies, forces and channels to ``tree`` on link ``mount``.

        Each pendulum adds a channel with role ``"swing"`` named ``f"{label}.{k}"``.
        """

    @abstractmethod
    def locked_inertia(self) -> float:
        """Moment of inertia of all the group's pendula locked in their central pose, about
        the rotor axis, kg m^2 (the 'locked pendula' baseline)."""

    @abstractmethod
    def design(self) -> DesignSummary:
        """Design quantities (pure computation, no simulation)."""

    def with_every_pendulum(self) -> "AbsorberGroup":
        """This group with each pendulum simulated on its own coordinate (a morphology that
        runs synchronous pendula as one representative returns a copy that does not)."""
        if self.simulate_each:
            return self
        return dataclasses.replace(self, simulate_each=True)  # type: ignore[type-var]

    def solved_length(self) -> tuple[str, float] | None:
        """``(file field, value in m)`` of the length that the group's ``tuning_order`` solved
        for (a point mass's ``length``, a four-bar's ``link_length``), or None: a tolerance
        study shifts that length itself (:func:`cpva_mbs.workflows.studies.monte_carlo.split_groups`)."""
        return None

    def design_for(self, excitation_orders=()) -> DesignSummary:
        """:meth:`design` in the context of a model's excitation orders (a morphology may add
        what needs a target order, e.g. the slot radius that would meet it)."""
        return self.design()

    def target_order(self, excitation_orders=()) -> float | None:
        """The order this group is tuned to: the excitation order nearest to its linear order
        (None without excitation orders; a morphology with a ``tuning_order`` field returns
        that)."""
        if not excitation_orders:
            return None
        n = self.design().linear_order
        return float(min(excitation_orders, key=lambda o: abs(o - n)))

    @abstractmethod
    def linear_model(self):
        """The group linearised about its central pose: a
        :class:`cpva_mbs.model.linear.LinearPendulum` or ``LinearBody`` (with ``count``)."""

    def pendulum_angles(self) -> list[float]:
        """Angular positions of the pendula in the rotor frame, rad."""
        return [self.angle_offset + 2.0 * math.pi * k / self.count for k in range(self.count)]

    def highest_frequency_order(self) -> float:
        """Highest order (multiple of rotor speed) of motion this group must resolve; sets
        the default time step."""
        return self.design().linear_order

    def swing_limit(self) -> float | None:
        """Largest |swing| (rad, the group's swing coordinate as in ``Result.swing``) the
        absorber can reach: a slot end, a four-bar's usable range; None when nothing stops
        the swing (a point-mass pendulum without stops). A swing that reaches it saturates
        the absorber (docs/theory.md §10)."""
        return None

    def swing_stops(self) -> tuple[float, float] | None:
        """``(lower, upper)`` positions of the group's end stops on its swing coordinate (the
        unit of :attr:`swing_unit`, as in ``Result.swing``), for figures and reports that draw
        or name them; None when nothing stops the swing elastically (this default). A point-mass
        or trapezoidal group with a ``stops`` table returns its stop angles (rad); the roller
        groups return their slot ends (roller_slot: rad of link rotation; roller_path: m of arc
        length, ``-+max_travel``)."""
        return None

    preferred_solver: ClassVar[str | None] = None
    """Solver this morphology needs by default (None: the global default)."""

    def max_step(self, speed: float, excitation_orders=()) -> float | None:
        """Largest fixed step (s) the group's fast dynamics (contact) or its integrator's
        period error allow at rotor speed ``speed`` (rad/s), given the model's excitation
        orders; None when only the swing frequency matters."""
        return None

    def attempts(self) -> tuple["AbsorberGroup", ...]:
        """The models of this group to simulate in turn (default: itself only). A run that
        reports a violation of its model's validity (``violation["kind"] == "rolling"``, see
        :attr:`cpva_mbs.mechanics.TreeSystem.motion_checks`) is repeated with the next."""
        return (self,)

    def check_pose(self, swing: float, pendulum: int) -> float:
        """``swing`` as a float after checking the arguments of :meth:`mechanism_shapes`.

        Raises
        ------
        ValueError
            ``pendulum`` not an index ``0 .. count - 1`` of the group, or ``swing`` not a finite
            number.
        """
        try:
            index = operator.index(pendulum)
        except TypeError:
            index = None
        if isinstance(pendulum, bool) or index is None or not 0 <= index < self.count:
            raise ValueError(f"pendulum: expected an index 0 .. {self.count - 1} of the group's {self.count} "
                             f"pendula, got {pendulum!r}")
        try:
            value = float(swing)
        except (TypeError, ValueError):
            raise ValueError(f"swing: expected a number (the group's swing coordinate), got {swing!r}") from None
        if not math.isfinite(value):
            raise ValueError(f"swing: expected a finite number (the group's swing coordinate), got {swing!r}")
        return value

    def mechanism_shapes(self, swing: float, pendulum: int, label: str) -> list[Shape]:
        """What pendulum ``pendulum`` (0-based in the group) looks like at swing ``swing`` (the
        group's swing coordinate, as its ``"swing"`` channel stores it), placed at its angular
        position on the rotor: a list of :class:`cpva_mbs.mechanics.shapes.Shape` (m, rotor frame).
        ``label`` is the group's label (:meth:`cpva_mbs.model.Model.group_label`): rollers are
        tagged ``f"{label}.{pendulum}.<roller>"``, the prefix of their signals.

        This default draws the equivalent point-mass pendulum of :meth:`design` (pivot at
        ``equivalent_pivot_radius``, a bob at ``equivalent_length``), ``swing`` taken as its
        swing angle (rad); each morphology here draws its own mechanism instead.
        """
        phi = self.check_pose(swing, pendulum)
        d = self.design()
        pivot = (0.0, d.equivalent_pivot_radius)
        length = d.equivalent_length
        bob = (pivot[0] - length * math.sin(phi), pivot[1] + length * math.cos(phi))
        shapes = [polyline([pivot, bob], "link"), circle(bob, BOB_RADIUS * length, "body"),
                  circle(pivot, PIVOT_RADIUS * length, "pivot")]
        return place(shapes, self.pendulum_angles()[int(pendulum)])

    @classmethod
    def display_name(cls) -> str:
        """:attr:`short_name`, else the morphology name."""
        return cls.short_name or cls.morphology

    @classmethod
    def legend_order(cls, table: Mapping[str, Any]) -> float | None:
        """Small-swing tuning order that figure legends give for a group stored as ``table``
        (its ``[[absorbers]]`` table, :meth:`to_dict`, or a morphology's older stored
        form), or None when it cannot be computed (this default)."""
        return None

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> "AbsorberGroup":
        """The group of a stored ``[[absorbers]]`` table of this morphology (:meth:`from_section`
        on it, its ``morphology`` key allowed).

        Raises
        ------
        ModelError
            An invalid table, in the reader's words (field path ``absorber.<field>``).
        """
        sec = Section(dict(table), "absorber", None)
        sec.string("morphology", cls.morphology, choices=(cls.morphology,))
        return cls.from_section(sec)

    def simulation_problem(self) -> tuple[str, str] | None:
        """(field, message) of what the solver cannot resolve in this group (a field of its
        table), or None (this default)."""
        return None

    def neighbour_slot_gap(self) -> float | None:
        """Smallest distance (m) between this group's slots and those of the neighbouring
        pendulum on the carrier, <= 0 when they overlap; None for a group without slots (this
        default) or a single pendulum."""
        return None

    def four_bar_geometry(self) -> "TrapezoidGeometry | None":
        """The four-bar (:class:`cpva_mbs.design.trapezoidal.TrapezoidGeometry`) the pendulum's
        path comes from, for the design command's order vs amplitude comparison; None without
        one (this default)."""
        return None

    def slots(self) -> Any:
        """The slot outlines a pendulum of this group is cut with
        (:class:`cpva_mbs.design.slots.Slot`, m, pendulum frame), or None without slots (this
        default)."""
        return None

    def to_dict(self) -> dict[str, Any]:
        """The group's ``[[absorbers]]`` table, with its ``morphology``: what :meth:`from_section`
        reads back into an equal group (for saving and hashing). This default (the dataclass
        fields as they are) suits a plug-in whose file fields are its attributes."""
        out = {"morphology": self.morphology}
        out.update(dataclasses.asdict(self))  # type: ignore[arg-type]
        return out
