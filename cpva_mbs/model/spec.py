"""The model description: plain frozen dataclasses in SI units.

A :class:`Model` is what a model file says (see docs/model-files.md); it knows nothing about
Exudyn. Build one in code or with :func:`cpva_mbs.load_model`.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field, replace
from typing import Any

from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.morphologies.base import AbsorberGroup
from cpva_mbs.rotors.base import Rotor
from cpva_mbs.xmath import cubic_step


@dataclass(frozen=True)
class Meta:
    """Title and citation of a model."""

    title: str = "untitled"
    source: str | None = None
    description: str | None = None


@dataclass(frozen=True)
class Excitation:
    """Engine torque on the rotor: ``T(t) = ramp(t) * sum_i T_i sin(n_i * Omega0 * t + p_i)``.

    ``Omega0`` is the rotor's nominal speed (rad/s); the excitation frequencies stay fixed
    while the free rotor's speed may drift. ``ramp`` is the cubic step from 0 at t = 0 to 1 at
    ``ramp_time`` (docs/physics.md §5).

    Parameters
    ----------
    orders : tuple of float
        Engine orders n_i (multiples of the rotor speed).
    amplitudes : tuple of float
        Torque amplitudes T_i, N m.
    phases : tuple of float
        Phases p_i, rad.
    ramp_time : float
        s; 0 applies the full amplitude from t = 0.
    """

    orders: tuple[float, ...] = ()
    amplitudes: tuple[float, ...] = ()
    phases: tuple[float, ...] = ()
    ramp_time: float = 5.0

    def __post_init__(self) -> None:
        if not self.phases:
            object.__setattr__(self, "phases", tuple(0.0 for _ in self.orders))
        if not (len(self.orders) == len(self.amplitudes) == len(self.phases)):
            raise ValueError("excitation: orders, amplitudes and phases must have the same length")
        if any(not (math.isfinite(o) and o > 0) for o in self.orders):
            raise ValueError(f"excitation: orders must be > 0, got {self.orders}")
        if self.ramp_time < 0:
            raise ValueError(f"excitation: ramp_time must be >= 0, got {self.ramp_time}")

    def torque(self, xm, t, speed: float):
        """Torque kernel (N m) at time ``t`` (s) for nominal speed ``speed`` (rad/s)."""
        total = xm.real(0.0)
        for order, amplitude, phase in zip(self.orders, self.amplitudes, self.phases):
            total = total + amplitude * xm.sin(order * speed * t + phase)
        if self.ramp_time > 0:
            total = cubic_step(xm, t, 0.0, xm.real(0.0), self.ramp_time, xm.real(1.0)) * total
        return total


@dataclass(frozen=True)
class SimulationSpec:
    """Solver settings. ``None`` means: the default chosen from the model's frequencies.

    Parameters
    ----------
    end_time : float
        Simulated time, s.
    step : float or None
        Fixed integration step, s.
    solver : str or None
        ``"rk67"`` (explicit 6th-order Runge-Kutta, fixed step; default), ``"rk44"``
        (classical Runge-Kutta 4), ``"dopri5"`` (adaptive explicit), ``"generalized_alpha"``
        (implicit, fixed step).
    output_step : float or None
        Sampling interval of the stored result, s (a multiple of ``step``; default = step).
    """

    end_time: float = 40.0
    step: float | None = None
    solver: str | None = None
    output_step: float | None = None


@dataclass(frozen=True)
class AnalysisSpec:
    """How results are judged (see :mod:`cpva_mbs.analysis`).

    Parameters
    ----------
    steady_from : float or None
        Start of the steady window, s (default: the later of ramp_time + 5 s and half the end
        time; for runs shorter than that, midway between the ramp's end and the run's end). The window is then trimmed to an integer number of base periods ending at the
        end time.
    band_max_order : float or None
        Highest order included in the attenuation index (default: 4 x the highest excitation
        order, which covers the 2nd/4th-order harmonics that circular pendula generate).
    bins : str
        ``"harmonics"`` (default): the index sums the amplitudes at the multiples of the base
        order in the band; ``"all"``: every spectral line in the band.
    baseline : str
        ``"removed"`` (default): the reference is the same rotor with the absorbers removed;
        ``"locked"``: with the pendula locked in their central pose (same total inertia).
    phases : tuple of float or None
        A start-up's phase bounds ``(a_end, c_start)``, s: phase A is [0, a_end), B
        [a_end, c_start), C from c_start to the end (``driveline`` models only; default: the
        phases are detected from the run).
    """

    steady_from: float | None = None
    band_max_order: float | None = None
    bins: str = "harmonics"
    baseline: str = "removed"
    phases: tuple[float, float] | None = None


@dataclass(frozen=True)
class Model:
    """A complete model: rotor, excitation, absorber groups, simulation and analysis settings."""

    rotor: Rotor
    excitation: Excitation = field(default_factory=Excitation)
    absorbers: tuple[AbsorberGroup, ...] = ()
    simulation: SimulationSpec = field(default_factory=SimulationSpec)
    analysis: AnalysisSpec = field(default_factory=AnalysisSpec)
    meta: Meta = field(default_factory=Meta)
    path: str | None = None

    # -- derived models ------------------------------------------------------------------
    def without_absorbers(self) -> "Model":
        """The same rotor and excitation with every absorber removed (the baseline)."""
        title = f"{self.meta.title} (without absorbers)"
        return replace(self, absorbers=(), meta=replace(self.meta, title=title))

    def with_locked_absorbers(self) -> "Model":
        """The absorbers replaced by their locked inertia added to the rotor's carrier."""
        added = sum(group.locked_inertia() for group in self.absorbers)
        title = f"{self.meta.title} (pendula locked)"
        return replace(
            self, rotor=self.rotor.with_added_inertia(added), absorbers=(), meta=replace(self.meta, title=title)
        )

    def baseline(self) -> "Model":
        """The reference model chosen by ``analysis.baseline``."""
        return self.with_locked_absorbers() if self.analysis.baseline == "locked" else self.without_absorbers()

    def with_end_time(self, end_time: float) -> "Model":
        """A copy simulated for ``end_time`` seconds (s)."""
        return replace(self, simulation=replace(self.simulation, end_time=end_time))

    # -- defaults derived from the physics ------------------------------------------------
    @property
    def speed(self) -> float:
        """Nominal rotor speed, rad/s."""
        return self.rotor.speed

    def highest_order(self) -> float:
        """Highest order of motion the step must resolve (excitation and absorber orders)."""
        orders = list(self.excitation.orders) + [g.highest_frequency_order() for g in self.absorbers]
        return max(orders) if orders else 1.0

    def steady_from(self) -> float:
        """Start of the steady window, s."""
        if self.analysis.steady_from is not None:
            return self.analysis.steady_from
        ramp, end = self.excitation.ramp_time, self.simulation.end_time
        start = max(ramp + 5.0, 0.5 * end)
        if start >= end:  # a short run: the second half, or after the ramp if that is later
            start = max(0.5 * end, 0.5 * (ramp + end)) if ramp < end else 0.5 * end
        return start

    # -- building and identity ------------------------------------------------------------
    def build_tree(self) -> TreeSystem:
        """The solver-neutral tree of this model (rotor, excitation, absorbers)."""
        tree = TreeSystem()
        mount = self.rotor.build(tree)
        speed = self.rotor.speed
        excitation = self.excitation
        excited = mount.excited
        if excitation.orders:
            tree.add_force(lambda xm, t, q, q_t: [(excited, excitation.torque(xm, t, speed))])
        for g, group in enumerate(self.absorbers):
            group.build(tree, mount.mount, label=f"{group.morphology}[{g}]")
        return tree

    def to_dict(self) -> dict[str, Any]:
        """Everything that determines the physics and the analysis, SI, JSON-serialisable."""
        return {
            "meta": dataclasses.asdict(self.meta),
            "rotor": self.rotor.to_dict(),
            "excitation": dataclasses.asdict(self.excitation),
            "absorbers": [group.to_dict() for group in self.absorbers],
            "simulation": dataclasses.asdict(self.simulation),
            "analysis": dataclasses.asdict(self.analysis),
        }

    def content_hash(self, *, include_analysis: bool = False) -> str:
        """SHA-256 of the physics and solver settings (title, source and path excluded)."""
        data = self.to_dict()
        data.pop("meta")
        if not include_analysis:
            data.pop("analysis")
        text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=repr)
        return hashlib.sha256(text.encode()).hexdigest()
