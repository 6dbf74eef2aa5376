"""The model description: plain frozen dataclasses in SI units.

A :class:`Model` is what a model file says (see docs/model-files.md); it knows nothing about
Exudyn. Build one in code or with :func:`cpva_mbs.load_model`. Every class checks its own
values on construction and raises :class:`~cpva_mbs.core.errors.ModelError` in the words the model
file reader uses; ``ModelError.field`` is then the field's name as a model file spells it,
relative to the object (the reader adds the file and the table's path).
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field, fields, is_dataclass, replace
from typing import TYPE_CHECKING, Any

from cpva_mbs.core.errors import ModelError
from cpva_mbs.model import checks, labels
from cpva_mbs.model.amplitudes import AmplitudeTable
from cpva_mbs.model.drive import Drive, drive_problem
from cpva_mbs.model.gravity import Gravity
from cpva_mbs.model.run_up import RunUp, run_up_problem
from cpva_mbs.model.transient import TransientTorque, transient_problem
from cpva_mbs.core.options import BASELINES, BINS, EXCITATION_REFERENCES, ROTOR_CLASSES, SOLVERS
from cpva_mbs.core.units import rad_s_to_rpm
from cpva_mbs.core.xmath import cubic_step

if TYPE_CHECKING:  # annotations only: the plug-in packages build on this module, not the reverse
    from cpva_mbs.components.morphologies.base import AbsorberGroup
    from cpva_mbs.components.rotors.base import Rotor

DEFAULT_RAMP_TIME = 5.0
"""Excitation ramp time of a model without an ``[excitation]`` table, s."""


_set = checks.assign


@dataclass(frozen=True)
class Meta:
    """Title and citation of a model."""

    title: str = "untitled"
    source: str | None = None
    description: str | None = None

    def __post_init__(self) -> None:
        checks.string(self.title, "title")
        checks.optional_string(self.source, "source")
        checks.optional_string(self.description, "description")

    def to_dict(self) -> dict[str, Any]:
        """The ``[meta]`` table (absent fields left out)."""
        return _without_none({"title": self.title, "source": self.source, "description": self.description})


@dataclass(frozen=True)
class Excitation:
    """Engine torque on the rotor: ``T(t) = ramp(t) * sum_i T_i sin(n_i * Omega0 * t + p_i)``, or
    in the rotor's angle with ``reference = "angle"``.

    ``Omega0`` is the rotor's nominal speed (rad/s); the excitation frequencies stay fixed
    while the free rotor's speed may drift. ``ramp`` is the cubic step from 0 at t = 0 to 1 at
    ``ramp_time`` (docs/theory.md §5). No orders: no engine torque (the ramp time still sets
    the default steady window).

    The amplitudes T_i depend on the operating point: without a ``table``, ``amplitudes`` are
    the full-load values and ``T_i = load * amplitudes_i`` (the gas-pressure harmonics, which
    dominate an engine's order torques at low and mid speed, grow about linearly with the
    indicated mean torque, i.e. with the load); with a ``table`` (:class:`AmplitudeTable`),
    ``T_i = table(speed, load)``, interpolated bilinearly over mean speed and load (for an
    inertia torque that does not scale with the load, or measured values). The speed is the
    rotor's nominal speed, or a run-up's reference speed as it sweeps.

    A ``transient`` (:class:`~cpva_mbs.model.transient.TransientTorque`) adds a
    piecewise-linear torque T_tr(t) on the same body, neither ramped nor scaled by ``load``
    (a tip-in, a torque step or reversal): the torque on the excited body is
    ``T(t) + T_tr(t)``.

    Parameters
    ----------
    orders : tuple of float
        Engine orders n_i (multiples of the rotor speed), > 0.
    amplitudes : tuple of float
        Full-load torque amplitudes, N m, one per order; empty with a ``table``.
    phases : tuple of float
        Phases p_i, rad, one per order (empty: all 0).
    ramp_time : float
        s; 0 applies the full amplitude from t = 0.
    reference : {"time", "angle"}
        ``"time"`` (default, the paper's): ``sin(n_i Omega0 t + p_i)``. ``"angle"``:
        ``sin(n_i theta + p_i)`` in the excited rotor's angle theta (rad, 0 at t = 0), as a
        crankshaft delivers the torque; its frequency follows the rotor's actual speed.
    load : float
        Fraction of full load, > 0 (default 1): scales ``amplitudes``, or picks the table's
        load.
    table : AmplitudeTable or None
        T_i over speed x load, one entry of its first axis per order (default None: the
        ``amplitudes`` scaled by ``load`` at every speed).
    transient : TransientTorque or None
        ``[excitation.transient]``: a piecewise-linear torque over time on the excited body
        (default None: none). A ``driveline`` rotor refuses it (its engine is its own).
    """

    orders: tuple[float, ...] = ()
    amplitudes: tuple[float, ...] = ()
    phases: tuple[float, ...] = ()
    ramp_time: float = DEFAULT_RAMP_TIME
    reference: str = "time"
    load: float = 1.0
    table: AmplitudeTable | None = None
    transient: TransientTorque | None = None  # the last field: positional construction stays as it was

    def __post_init__(self) -> None:
        orders = checks.numbers(self.orders, "orders", positive=True, nonempty=False)
        _set(self, "orders", orders)
        if self.table is not None:
            checks.instance(self.table, AmplitudeTable, "table")
            amplitudes = checks.numbers(self.amplitudes, "amplitudes", nonempty=False, unit="N m")
            if amplitudes:
                raise ModelError("give either amplitudes (the full-load values, scaled by load) or an amplitude "
                                 "table [excitation.table], not both", field="amplitudes")
            if self.table.order_count != len(orders):
                raise ModelError(f"expected one entry per order ({len(orders)} orders), got "
                                 f"{self.table.order_count}", field="table.amplitudes")
            _set(self, "amplitudes", ())
        else:
            _set(self, "amplitudes", checks.numbers(self.amplitudes, "amplitudes", length=len(orders),
                                                    nonempty=False, unit="N m"))
        phases = checks.numbers(self.phases, "phases", nonempty=False, unit="rad")
        if not phases:
            phases = tuple(0.0 for _ in orders)
        _set(self, "phases", checks.numbers(phases, "phases", length=len(orders), nonempty=False, unit="rad"))
        _set(self, "ramp_time", checks.number(self.ramp_time, "ramp_time", nonnegative=True, unit="s"))
        _set(self, "reference", checks.string(self.reference, "reference", choices=EXCITATION_REFERENCES))
        _set(self, "load", checks.number(self.load, "load", positive=True, unit="(fraction of full load)"))
        if self.transient is not None:
            checks.instance(self.transient, TransientTorque, "transient")

    @property
    def settle_time(self) -> float:
        """When the excitation has its final form, s: the end of the ramp, or the transient's
        last time when that is later (the default steady window starts from it)."""
        if self.transient is None:
            return self.ramp_time
        return max(self.ramp_time, self.transient.end_time)

    def amplitudes_at(self, speed_rpm: float) -> tuple[float, ...]:
        """Effective amplitudes T_i at mean speed ``speed_rpm`` (rpm) and this ``load``, N m.

        Raises
        ------
        ValueError
            With a table, for a speed or load outside its axes.
        """
        if self.table is None:
            return tuple(self.load * a for a in self.amplitudes)
        return self.table.at(speed_rpm, self.load)

    def torque(self, xm, t, speed: float, angle=None, speed_now=None):
        """Torque kernel (N m) at time ``t`` (s) for nominal speed ``speed`` (rad/s); with
        ``reference = "angle"`` in the excited rotor's ``angle`` (rad) instead. With a table
        and ``speed_now`` (rad/s, an ``xm`` expression such as a run-up's reference speed)
        the amplitudes follow ``speed_now``; otherwise they are those at ``speed``."""
        if self.reference == "angle":
            if angle is None:
                raise ValueError("an angle-referenced excitation needs the rotor angle")
            base = angle
        else:
            base = speed * t
        if self.table is not None and speed_now is not None:
            amplitudes = self.table.speed_kernel(xm, speed_now, self.load)
        else:
            amplitudes = self.amplitudes_at(rad_s_to_rpm(speed))
        total = xm.real(0.0)
        for order, amplitude, phase in zip(self.orders, amplitudes, self.phases):
            total = total + amplitude * xm.sin(order * base + phase)
        if self.ramp_time > 0:
            total = cubic_step(xm, t, 0.0, xm.real(0.0), self.ramp_time, xm.real(1.0)) * total
        return total

    def to_dict(self) -> dict[str, Any]:
        """The ``[excitation]`` table (``orders = []`` with ``amplitudes = []``: no torque)."""
        table: dict[str, Any] = {"orders": list(self.orders)}
        if self.table is None:
            table["amplitudes"] = list(self.amplitudes)
        table.update({"phases": list(self.phases), "ramp_time": self.ramp_time})
        # written only when not the default, so that a file without the field reads and hashes the same
        if self.reference != "time":
            table["reference"] = self.reference
        if self.load != 1.0:
            table["load"] = self.load
        if self.table is not None:
            table["table"] = self.table.to_dict()
        if self.transient is not None:  # only when present: every other model's dict and hash stay as they were
            table["transient"] = self.transient.to_dict()
        return table


@dataclass(frozen=True)
class SimulationSpec:
    """Solver settings. ``None`` means: the default chosen from the model's frequencies.

    Parameters
    ----------
    end_time : float
        Simulated time, s.
    step : float or None
        Fixed integration step, s (smaller than ``end_time``).
    solver : str or None
        ``"rk67"`` (explicit 6th-order Runge-Kutta, fixed step; default), ``"rk44"``
        (classical Runge-Kutta 4), ``"dopri5"`` (adaptive explicit), ``"generalized_alpha"``
        (implicit, fixed step).
    output_step : float or None
        Sampling interval of the stored result, s (default = step); a model file (and
        :meth:`Model.validate`) wants a whole multiple of ``step``.
    """

    end_time: float = 40.0
    step: float | None = None
    solver: str | None = None
    output_step: float | None = None

    def __post_init__(self) -> None:
        end_time = checks.number(self.end_time, "end_time", positive=True, unit="s")
        step = checks.optional_number(self.step, "step", positive=True, unit="s")
        checks.optional_string(self.solver, "solver", choices=SOLVERS)
        output_step = checks.optional_number(self.output_step, "output_step", positive=True, unit="s")
        if step is not None and step >= end_time:
            raise ModelError(f"expected a step smaller than end_time = {end_time} s, got {step}", field="step")
        # output_step a whole multiple of step: Model.validate (the engine samples any interval)
        _set(self, "end_time", end_time)
        _set(self, "step", step)
        _set(self, "output_step", output_step)

    def to_dict(self) -> dict[str, Any]:
        """The ``[simulation]`` table (defaults chosen from the model left out)."""
        return _without_none({"end_time": self.end_time, "step": self.step, "solver": self.solver,
                              "output_step": self.output_step})


@dataclass(frozen=True)
class AnalysisSpec:
    """How results are judged (see :mod:`cpva_mbs.analysis`).

    Parameters
    ----------
    steady_from : float or None
        Start of the steady window, s (default: the later of ramp_time + 5 s and half the end
        time; for runs shorter than that, midway between the ramp's end and the run's end; with
        an ``excitation.transient`` whose last time is later than the ramp's end, that time
        stands for the ramp's end). The window is then trimmed to an integer number of base
        periods ending at the end time.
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

    def __post_init__(self) -> None:
        _set(self, "steady_from", checks.optional_number(self.steady_from, "steady_from", nonnegative=True, unit="s"))
        _set(self, "band_max_order", checks.optional_number(self.band_max_order, "band_max_order", positive=True))
        checks.string(self.bins, "bins", choices=BINS)
        checks.string(self.baseline, "baseline", choices=BASELINES)
        if self.phases is not None:
            if not isinstance(self.phases, (list, tuple)) or len(self.phases) != 2:
                raise ModelError("expected [A_END, C_START]: the two times (s) where phase A ends and phase C "
                                 f"starts, got {self.phases!r}", field="phases")
            _set(self, "phases", checks.numbers(self.phases, "phases", positive=True, unit="s"))

    def to_dict(self) -> dict[str, Any]:
        """The ``[analysis]`` table (defaults chosen from the model left out)."""
        return _without_none({"steady_from": self.steady_from, "band_max_order": self.band_max_order,
                              "bins": self.bins, "baseline": self.baseline,
                              "phases": list(self.phases) if self.phases is not None else None})


def _without_none(table: dict[str, Any]) -> dict[str, Any]:
    """``table`` without its None values (a model file has no null: absent means default)."""
    return {k: v for k, v in table.items() if v is not None}


@dataclass(frozen=True)
class Model:
    """A complete model: rotor, excitation, absorber groups, simulation and analysis settings.

    Each part checks itself when it is built. The checks that relate parts (the steady window
    against the end time and the excitation period, a start-up's phases against the rotor
    type) are :meth:`validate`, which the file reader and :func:`cpva_mbs.model.replace_path`
    apply; a model built in code may pass through states that fail them on the way (e.g.
    ``replace(model.with_end_time(7.0), analysis=...)``), so they are not run on every copy.

    Parameters
    ----------
    rotor : Rotor
    excitation : Excitation
    absorbers : tuple of AbsorberGroup
    simulation : SimulationSpec
    analysis : AnalysisSpec
    meta : Meta
    path : str or None
        The file the model was read from (not part of the model: two models that differ only
        in it are equal).
    run_up : RunUp or None
        ``[run_up]``: the mean speed driven through a range (:mod:`cpva_mbs.model.run_up`);
        needs ``excitation.reference = "angle"`` and a rigid or DMF rotor. None (default): the
        free rotor of the paper.
    drive : Drive or None
        ``[drive]``: a mean drive torque on the excited body and a speed-proportional load on
        the output body (:mod:`cpva_mbs.model.drive`); rigid and DMF rotors. With a
        ``run_up`` the coupling carries the difference. None (default): neither.
    gravity : Gravity or None
        ``[gravity]``: a uniform field in the ground frame acting on every body
        (:mod:`cpva_mbs.model.gravity`, :mod:`cpva_mbs.mechanics.gravity`); with it every
        group simulates each pendulum (``with_every_pendulum()``: a group's ``simulate_each``
        reads True). None (default): weightless.
    """

    rotor: Rotor
    excitation: Excitation = field(default_factory=Excitation)
    absorbers: tuple[AbsorberGroup, ...] = ()
    simulation: SimulationSpec = field(default_factory=SimulationSpec)
    analysis: AnalysisSpec = field(default_factory=AnalysisSpec)
    meta: Meta = field(default_factory=Meta)
    path: str | None = field(default=None, compare=False)
    run_up: RunUp | None = None
    drive: Drive | None = None
    gravity: Gravity | None = None  # the last field: positional construction stays as it was

    def __post_init__(self) -> None:
        if not isinstance(self.absorbers, (list, tuple)):
            raise ModelError(f"expected a tuple of absorber groups, got {self.absorbers!r}", field="absorbers")
        _set(self, "absorbers", tuple(self.absorbers))
        checks.instance(self.excitation, Excitation, "excitation")
        checks.instance(self.simulation, SimulationSpec, "simulation")
        checks.instance(self.analysis, AnalysisSpec, "analysis")
        checks.instance(self.meta, Meta, "meta")
        if self.run_up is not None:
            checks.instance(self.run_up, RunUp, "run_up")
        if self.drive is not None:
            checks.instance(self.drive, Drive, "drive")
        if self.gravity is not None:
            checks.instance(self.gravity, Gravity, "gravity")
            # the field makes pendula at different angles move differently: none may stand for
            # the others, so every group simulates each pendulum (its trees, the hand-over's
            # bookkeeping and the results then agree on the pendula)
            _set(self, "absorbers", tuple(group.with_every_pendulum() for group in self.absorbers))

    def validate(self) -> "Model":
        """Check the relations between the parts; return ``self``.

        Raises
        ------
        ModelError
            With the model file reader's message and the field's dotted path
            (``"simulation.output_step"``, ``"analysis.steady_from"``, ``"analysis.phases"``):
            a sampling interval that is not a whole multiple of the step; a steady window that
            starts at or after the end time or holds less than one base excitation period;
            start-up phase bounds on a rotor that is not a ``driveline``, or not within the run;
            with an amplitude table (``excitation.table``), a rotor speed, run-up end speed or
            load outside its axes (``"rotor.speed_rpm"``, ``"run_up.end_rpm"``,
            ``"excitation.load"``); a ``[drive]`` on a rotor other than rigid or DMF
            (``"drive"``); a transient torque on a driveline (``"excitation.transient"``); a
            group whose path the solver's series fits cannot resolve
            (``"absorbers[i].max_travel"``: a group's ``simulation_problem()``, e.g.
            :meth:`cpva_mbs.components.morphologies.roller_path.RollerPathGroup.simulation_problem`).
        """
        step, output_step = self.simulation.step, self.simulation.output_step
        if output_step is not None and step is not None:
            ratio = output_step / step
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise ModelError(f"expected a whole multiple of step = {step} s, got {output_step}",
                                 field="simulation.output_step")
        end_time = self.simulation.end_time
        steady_from = self.analysis.steady_from
        if steady_from is not None and steady_from >= end_time:
            raise ModelError(f"expected a time before simulation.end_time = {end_time} s, got {steady_from}",
                             field="analysis.steady_from")
        phases = self.analysis.phases
        if phases is not None:
            problem = phases_problem(self.rotor)
            if problem is not None:
                raise ModelError(problem, field="analysis.phases")
            if not phases[0] < phases[1] < end_time:
                raise ModelError(f"expected 0 < A_END < C_START < simulation.end_time = {end_time:g} s, "
                                 f"got {list(phases)}", field="analysis.phases")
        problem = self.window_problem()
        if problem is not None:
            raise ModelError(problem, field="analysis.steady_from")
        if self.run_up is not None:
            found = run_up_problem(self.run_up, self.rotor, self.excitation.reference, self.excitation.orders,
                                   end_time, sum(group.locked_inertia() for group in self.absorbers))
            if found is not None:
                raise ModelError(found[1], field=found[0])
        found = self._table_problem()
        if found is not None:
            raise ModelError(found[1], field=found[0])
        if self.drive is not None:
            found = drive_problem(self.drive, self.rotor)
            if found is not None:
                raise ModelError(found[1], field=found[0])
        found = transient_problem(self.excitation.transient, self.rotor)
        if found is not None:
            raise ModelError(found[1], field=found[0])
        for i, group in enumerate(self.absorbers):  # what the solver's fits of a group cannot resolve
            found = group.simulation_problem()
            if found is not None:
                raise ModelError(found[1], field=f"absorbers[{i}].{found[0]}")
        return self

    def _table_problem(self) -> tuple[str, str] | None:
        """(field, message) when the operating point leaves the excitation's amplitude table:
        the rotor speed, a run-up's end speed or the load outside its axes; else None."""
        table = self.excitation.table
        if table is None:
            return None
        low, high = table.speed_rpm[0], table.speed_rpm[-1]
        speeds = [("rotor.speed_rpm", self.rotor.speed_rpm)]
        if self.run_up is not None:  # the amplitudes follow the reference speed from start_rpm to end_rpm
            start = self.run_up.start_rpm
            speeds = [("rotor.speed_rpm" if start == self.rotor.speed_rpm else "run_up.start_rpm", start),
                      ("run_up.end_rpm", self.run_up.end_rpm)]
        for name, value in speeds:
            try:
                table.at(value, table.load[0])
            except ValueError:
                return (name, f"expected a speed within the excitation's amplitude table, "
                              f"excitation.table.speed_rpm = [{low:g}, {high:g}] rpm, got {value:g}")
        try:
            table.at(low, self.excitation.load)
        except ValueError:
            span = (f"[{table.load[0]:g}, {table.load[-1]:g}]" if len(table.load) > 1
                    else f"{table.load[0]:g} (its only load)")
            return ("excitation.load", f"expected a load within the excitation's amplitude table, "
                                       f"excitation.table.load = {span}, got {self.excitation.load:g}")
        return None

    def window_problem(self) -> str | None:
        """Why the steady window cannot hold one base period of the excitation, or None."""
        if not self.excitation.orders:
            return None
        length = self.simulation.end_time - self.steady_from()
        period = 2.0 * math.pi / (self.speed * min(self.excitation.orders))
        if length < period:
            return (f"the steady window ({length:.4g} s) is shorter than one excitation period ({period:.4g} s): "
                    "lengthen simulation.end_time or move analysis.steady_from earlier")
        return None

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
        try:
            simulation = replace(self.simulation, end_time=end_time)
        except ModelError as exc:
            raise checks.within(exc, "simulation") from None
        return replace(self, simulation=simulation)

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
        # the ramp's end, or a transient's last time when later (without one: the ramp time itself)
        ramp, end = self.excitation.settle_time, self.simulation.end_time
        start = max(ramp + 5.0, 0.5 * end)
        if start >= end:  # a short run: the second half, or after the ramp if that is later
            start = max(0.5 * end, 0.5 * (ramp + end)) if ramp < end else 0.5 * end
        return start

    # -- identity -------------------------------------------------------------------------

    def group_label(self, g: int) -> str:
        """The label absorber group ``g`` is built with: its swing channels and links are named
        ``<label>.<k>...`` (``"roller_slot[0]"``; :mod:`cpva_mbs.model.labels`)."""
        return labels.group_label(self.absorbers[g].morphology, g)

    @property
    def follows_angle(self) -> bool:
        """Whether the excitation follows the excited rotor's angle (``[excitation] reference =
        "angle"``, or a rotor that fires its own engine, ``Rotor.own_engine``: a driveline)
        rather than the time at the nominal speed."""
        return self.excitation.reference == "angle" or self.rotor.own_engine

    def to_dict(self) -> dict[str, Any]:
        """The model as the content of a model file (docs/model-files.md): the tables as dicts,
        lists for lists, field names and units as a file spells them (``angle_offset_deg``),
        absent for a default chosen from the model (None). JSON- and TOML-serialisable;
        :func:`cpva_mbs.model_from_dict` turns it back into an equal model, and
        :func:`cpva_mbs.save_model` writes it. The ``excitation`` table is always present
        (with empty lists for a model without engine torque: its ramp time is still part of
        the model)."""
        table = {
            "meta": self.meta.to_dict(),
            "rotor": self.rotor.to_dict(),
            "excitation": self.excitation.to_dict(),
            "absorbers": [group.to_dict() for group in self.absorbers],
            "simulation": self.simulation.to_dict(),
            "analysis": self.analysis.to_dict(),
        }
        if self.run_up is not None:  # only when present: every other model's dict and hash stay as they were
            table["run_up"] = self.run_up.to_dict()
        if self.drive is not None:  # likewise
            table["drive"] = self.drive.to_dict()
        if self.gravity is not None:  # likewise
            table["gravity"] = self.gravity.to_dict()
        return table

    def content_hash(self, *, include_analysis: bool = False) -> str:
        """SHA-256 of the physics and solver settings (title, source and path excluded)."""
        data = self.to_dict()
        data.pop("meta")
        if not include_analysis:
            data.pop("analysis")
        text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=repr)
        return hashlib.sha256(text.encode()).hexdigest()


def phases_problem(rotor: Rotor) -> str | None:
    """Why ``rotor`` takes no start-up phase bounds (``[analysis] phases``), or None: only a
    rotor type that simulates a start-up (``Rotor.start_up``) does."""
    if rotor.start_up:
        return None
    types = " or ".join(f'"{name}"' for name, cls in ROTOR_CLASSES.items() if cls.start_up)
    return f"phase bounds belong to a start-up ([rotor] type = {types}), not a {rotor.type!r} rotor"


ANGLE_FIELDS = frozenset({"angle_offset", "chord_angle", "link_angle"})
"""Fields held in rad that a model file gives in degrees: the one conversion that may not be
exact (:func:`cpva_mbs.model.checks.to_degrees`), so :func:`first_difference` allows them two
units in the last place."""


def first_difference(a: Any, b: Any, path: str = "") -> str | None:
    """Dotted path and values of the first field where two models (or parts) differ, or None.

    Fields that do not take part in equality (``compare=False``: caches, the file path) are
    skipped; floats are compared exactly except :data:`ANGLE_FIELDS`.
    """
    if is_dataclass(a) and is_dataclass(b) and not isinstance(a, type):
        if type(a) is not type(b):
            return f"{path or 'model'}: {type(a).__name__} != {type(b).__name__}"
        for f in fields(a):
            if f.compare:
                found = first_difference(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}" if path else f.name)
                if found is not None:
                    return found
        return None
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        if len(a) != len(b):
            return f"{path}: {len(a)} entries != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            found = first_difference(x, y, f"{path}[{i}]")
            if found is not None:
                return found
        return None
    if path.rsplit(".", 1)[-1] in ANGLE_FIELDS and checks.is_number(a) and checks.is_number(b):
        if a == b or abs(a - b) <= 2.0 * math.ulp(max(abs(a), abs(b))):
            return None
    if a == b:
        return None
    return f"{path}: {a!r} != {b!r}"
