"""The interface every rotor type implements."""
from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.units import RPM_TO_RAD_S, rpm_to_rad_s
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.model.build_context import BuildContext
from cpva_mbs.model.reader import Section
from cpva_mbs.mechanics.shapes import Shape, circle, polyline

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

    What the rest of the package asks a rotor type is declared here, with the defaults a new
    rotor type gets: the class attributes below (set by a subclass as ``ClassVar``) and every
    method that is not abstract (docs/extending.md lists them). Nothing outside a rotor's own
    module branches on its ``type``.
    """

    type: ClassVar[str]
    """The ``[rotor] type`` name the registry files the class under."""
    speed_rpm: float

    takes_drive: ClassVar[bool] = False
    """A ``[drive]`` (mean torque on the excited body, load on the ``"rotor"`` channel's body)
    acts on it."""
    takes_run_up: ClassVar[bool] = False
    """A ``[run_up]`` drives it: the coupling of :mod:`cpva_mbs.model.run_up` on its excited body
    (gains from :meth:`total_inertia`), or its own governor (:attr:`governs_run_up`)."""
    contact_events: ClassVar[bool] = False
    """The roller groups' contact-event model runs on it: every link turns about the axis (the
    eliminated ODE of :mod:`cpva_mbs.run.exudyn`)."""
    own_engine: ClassVar[bool] = False
    """It carries its own engine: that engine excites it in its own crank angle from t = 0 (a
    result's excitation follows the angle; no excitation ramp to wait for), it needs no
    ``[excitation]`` orders, and it refuses a ``[drive]`` and an ``[excitation.transient]``."""
    governs_run_up: ClassVar[bool] = False
    """Its own governor drives a run-up: :meth:`build` builds the context's ``run_up`` (with its
    ``carried_inertia``) into the tree and no coupling is added; its :meth:`run_up_problem`
    checks the run-up."""
    start_up: ClassVar[bool] = False
    """It simulates an engine start (starter, firing, idle): start-up studies and the start-up
    phase bounds ``[analysis] phases`` belong to it."""
    own_initial_speed: ClassVar[bool] = False
    """It starts from an initial speed of its own (not ``speed_rpm``), which :meth:`at_speed`
    sets too."""
    run_up_samples_per_revolution: ClassVar[int] = 64
    """Least angle samples per revolution of a run-up's order tracking on it
    (:mod:`cpva_mbs.analysis.run_up`)."""

    @property
    def speed(self) -> float:
        """Initial (nominal) mean speed, rad/s; also sets the excitation frequency."""
        return rpm_to_rad_s(self.speed_rpm)

    @classmethod
    @abstractmethod
    def from_section(cls, sec: Section) -> "Rotor":
        """Read and validate from the ``[rotor]`` table."""

    @abstractmethod
    def build(self, tree: TreeSystem, context: BuildContext = BuildContext()) -> RotorMount:
        """Add the rotor's bodies (and internal forces) to an empty tree; ``context``
        (:class:`BuildContext`) holds the model's parts the rotor may use (a run-up, the
        absorbers' carried inertia, kg m^2); a rotor ignores what it does not use."""

    @abstractmethod
    def with_added_inertia(self, inertia: float) -> "Rotor":
        """The same rotor with ``inertia`` (kg m^2) rigidly added to the absorbers' carrier."""

    @abstractmethod
    def linear_model(self):
        """:class:`cpva_mbs.model.linear.LinearRotor` (stiffness linearised at zero
        relative angle)."""

    def total_inertia(self) -> float:
        """Sum of the rotor's inertias, kg m^2 (without the absorbers): a run-up coupling's
        gains come from it. This default raises: a rotor type that takes a run-up declares it.

        Raises
        ------
        ModelError
            The rotor type declares no total inertia (field ``run_up``).
        """
        raise ModelError(f"a {self.type!r} rotor declares no total inertia (Rotor.total_inertia), which a "
                         "run-up's coupling needs", field="run_up")

    def run_up_problem(self, run_up: Any, carried_inertia: float = 0.0) -> tuple[str, str] | None:
        """(field, message) of the first rule a run-up (:class:`cpva_mbs.model.RunUp`) of this
        rotor breaks, or None. This default: ``start_rpm`` equal to ``speed_rpm``, the speed it
        starts at. ``carried_inertia`` (kg m^2, the absorbers' locked inertia) is for a rotor
        whose own governor drives the run-up (:attr:`governs_run_up`)."""
        if not math.isclose(self.speed_rpm, run_up.start_rpm, rel_tol=1e-12):
            return ("run_up.start_rpm", f"expected the rotor's initial speed, rotor.speed_rpm = {self.speed_rpm:g} "
                                        f"rpm, got {run_up.start_rpm:g}")
        return None

    def at_speed(self, speed: float) -> "Rotor":
        """The same rotor started at mean speed ``speed`` (rad/s): ``speed_rpm`` set, and the
        initial speed of a rotor with :attr:`own_initial_speed` (which overrides this)."""
        return dataclasses.replace(self, speed_rpm=speed / RPM_TO_RAD_S)  # type: ignore[type-var]

    def stable_step(self, solver: str) -> float | None:
        """Largest fixed step (s) ``solver`` stays stable at on this rotor's stiffest mode, or
        None when only the excitation and the absorbers bound the step (this default)."""
        return None

    def engine_orders(self) -> tuple[float, ...] | None:
        """The main orders of the rotor's own engine (a four-stroke's: half the cylinder count
        and its double), or None without an engine of its own (this default)."""
        return None

    def key_off(self) -> float | None:
        """The time its own engine is switched off (s: fuel cut, governor off; the run-down
        follows), or None: no engine of its own, or one that runs to the end (this default)."""
        return None

    def engine_cylinders(self) -> int | None:
        """The cylinder count of its own engine, or None without one (this default)."""
        return None

    @property
    def omega0(self) -> float | None:
        """Natural frequency of the rotor's two flywheels on their spring, rad/s (a DMF's), or
        None when it declares none (this default)."""
        return None

    def dmf_operating_point(self) -> Any:
        """The static state of the rotor's DMF at steady rotation at ``speed_rpm`` (an object
        with ``torque`` N m, ``angle`` rad, ``label``, ``stiffness`` N m/rad), or None when it
        declares none (this default)."""
        return None

    def linear_channels(self) -> tuple[str, ...]:
        """Channels giving the absolute angles of the rotor inertias, in the order of the
        analytic linear model's rotor coordinates."""
        return ("rotor",)

    def mechanism_shapes(self, outer_radius: float | None = None) -> list[Shape]:
        """What the rotor looks like (rotor frame, m): a list of :class:`cpva_mbs.mechanics.shapes.Shape`.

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
