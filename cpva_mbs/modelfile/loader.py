"""Read and write model files (TOML, see docs/model-files.md).

A model file is one way to build a :class:`~cpva_mbs.model.Model`: each table is read into
its class (the rotor and absorber classes through the registries of
:mod:`cpva_mbs.modelfile.registry`), whose constructor checks the values; the reader checks the
file's own rules on top (required and unknown fields, misspellings, types) and names the file
and the field's dotted path in every message. :func:`save_model` writes a model back.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Mapping

from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.fileio import write_text
from cpva_mbs.model.amplitudes import AmplitudeTable
from cpva_mbs.model.drive import Drive, drive_problem
from cpva_mbs.model.gravity import DEFAULT_DIRECTION_DEG, STANDARD_GRAVITY, Gravity
from cpva_mbs.model.reader import Section, read_toml
from cpva_mbs.model.run_up import RunUp, run_up_problem
from cpva_mbs.model.spec import (
    DEFAULT_RAMP_TIME,
    AnalysisSpec,
    Excitation,
    Meta,
    Model,
    SimulationSpec,
    first_difference,
    phases_problem,
)
from cpva_mbs.modelfile.registry import MORPHOLOGIES, ROTORS, dumps
from cpva_mbs.model.transient import TransientTorque, transient_problem
from cpva_mbs.components.morphologies.base import AbsorberGroup
from cpva_mbs.core.options import BASELINES, BINS, EXCITATION_REFERENCES, SOLVERS
from cpva_mbs.components.rotors.base import Rotor

__all__ = ["SOLVERS", "load_model", "model_from_dict", "save_model", "read_rotor", "read_absorber", "read_meta",
           "read_excitation", "read_transient", "read_simulation", "read_analysis", "read_drive", "read_gravity",
           "model_to_toml",
           "DEFAULT_ROTOR_TYPE", "rotor_class", "morphology_class"]

DEFAULT_ROTOR_TYPE = "rigid"
"""``[rotor] type`` of a table that gives none."""


def rotor_class(table: Mapping[str, Any] | None) -> type[Rotor] | None:
    """The class registered for a stored ``[rotor]`` table's ``type`` (default
    :data:`DEFAULT_ROTOR_TYPE`; e.g. a model file's ``[rotor]``), or None when no class
    is registered under it."""
    return ROTORS.get((table or {}).get("type", DEFAULT_ROTOR_TYPE))


def morphology_class(name: str | None) -> type[AbsorberGroup] | None:
    """The class registered for a morphology name, or for a group or pendulum label that
    starts with one (``"roller_path[0]"``, ``"roller_path[0].1"``: the part before ``[``); None
    when no class is registered under it."""
    return MORPHOLOGIES.get(str(name).partition("[")[0]) if name is not None else None


def load_model(path: str | Path) -> Model:
    """Load a model file.

    Raises
    ------
    ModelError
        For a missing file, a TOML syntax error (with its line) or any invalid field; the
        message names the file, the field and what was expected.
    """
    data = read_toml(path, "model file")
    return model_from_dict(data, source=str(path))


def model_from_dict(data: dict, *, source: str | None = None, validate: bool = True) -> Model:
    """Build a :class:`Model` from the content of a model file (parsed TOML, or
    :meth:`Model.to_dict`). ``source`` names the file in messages and becomes ``Model.path``.

    ``validate=False`` checks each part on its own (every table's fields, as the constructors
    do) but not the parts against each other (:meth:`Model.validate`, the steady window, a
    run-up's, a drive's and a transient's rotor): what a stored result's model needs, which
    may have been built in code and run without them (:func:`cpva_mbs.run.results.load_result`).
    """
    root = Section(data, "", source)

    meta_sec = root.section("meta", required=False)
    meta = read_meta(meta_sec) if meta_sec is not None else Meta()
    rotor = read_rotor(root.section("rotor"))
    exc_sec = root.section("excitation", required=False)
    excitation = read_excitation(exc_sec) if exc_sec is not None else Excitation(ramp_time=DEFAULT_RAMP_TIME)
    found = transient_problem(excitation.transient, rotor) if validate else None
    if found is not None:
        raise ModelError(found[1], source=source, field=found[0])
    absorbers = tuple(read_absorber(sec) for sec in root.sections("absorbers"))
    run_sec = root.section("run_up", required=False)
    run_up = read_run_up(run_sec) if run_sec is not None else None
    drive_sec = root.section("drive", required=False)
    drive = read_drive(drive_sec) if drive_sec is not None else None
    if drive is not None and validate:
        found = drive_problem(drive, rotor)
        if found is not None:
            raise drive_sec.error(None, found[1])
    gravity_sec = root.section("gravity", required=False)
    gravity = read_gravity(gravity_sec) if gravity_sec is not None else None
    # a run-up's end time defaults to the end of its ramp (hold + duration)
    default_end = run_up.end_time if run_up is not None else 40.0
    sim_sec = root.section("simulation", required=False)
    simulation = (read_simulation(sim_sec, default_end) if sim_sec is not None
                  else SimulationSpec(end_time=default_end))
    ana_sec = root.section("analysis", required=False)
    within = simulation.end_time if validate else math.inf  # the window and phases against the run's end
    analysis = read_analysis(ana_sec, rotor, within) if ana_sec is not None else AnalysisSpec()

    root.done()
    model = Model(rotor, excitation, absorbers, simulation, analysis, meta, source, run_up, drive, gravity)
    if not validate:
        return model
    if run_up is not None:
        found = run_up_problem(run_up, rotor, excitation.reference, excitation.orders, simulation.end_time,
                               sum(group.locked_inertia() for group in absorbers))
        if found is not None:
            raise ModelError(found[1], source=source, field=found[0])
    problem = model.window_problem()
    if problem is not None:
        raise (ana_sec or root).error("steady_from", problem)
    try:
        return model.validate()
    except ModelError as exc:  # the checks above run first, in the reader's order; this is the net
        raise ModelError(exc.reason, source=source, field=exc.field) from None


# -- one table each ----------------------------------------------------------------------------
def read_meta(sec: Section) -> Meta:
    """``[meta]``."""
    meta = Meta(title=sec.string("title", "untitled"), source=sec.string("source", None),
                description=sec.string("description", None))
    sec.done()
    return meta


def read_rotor(sec: Section) -> Rotor:
    """``[rotor]``: the class registered for its ``type`` (default :data:`DEFAULT_ROTOR_TYPE`)
    reads it."""
    name = sec.string("type", DEFAULT_ROTOR_TYPE, choices=sorted(ROTORS))
    return _construct(sec, ROTORS[name].from_section)


def read_absorber(sec: Section) -> AbsorberGroup:
    """One ``[[absorbers]]`` table: the class registered for its ``morphology`` reads it."""
    name = sec.string("morphology", choices=sorted(MORPHOLOGIES))
    return _construct(sec, MORPHOLOGIES[name].from_section)


def read_excitation(sec: Section) -> Excitation:
    """``[excitation]``; ``orders = []`` together with ``amplitudes = []`` is no engine torque
    (how :meth:`Model.to_dict` writes a model without one). With an ``[excitation.table]``
    (:class:`~cpva_mbs.model.amplitudes.AmplitudeTable`) the amplitudes come from it and
    ``amplitudes`` is left out (or empty). With an ``[excitation.transient]``
    (:func:`read_transient`) the orders may be left out altogether: a transient torque alone."""
    has_table = sec.has("table")
    # a transient alone: no orders, amplitudes or phases given (an [excitation.transient] table by itself)
    bare = sec.has("transient") and not has_table and not any(sec.has(k) for k in ("orders", "amplitudes", "phases"))
    none = bare or (not has_table and sec.data.get("orders") == [] and sec.data.get("amplitudes") == [])
    orders = sec.numbers("orders", (), nonempty=False) if bare else sec.numbers("orders", positive=True,
                                                                               nonempty=not none)
    if has_table:
        amplitudes = sec.numbers("amplitudes", (), nonempty=False, unit="N m")
        if amplitudes:
            raise sec.error("amplitudes", "give either amplitudes (the full-load values, scaled by load) or an "
                                          "amplitude table [excitation.table], not both")
        tab = sec.section("table")
        speeds = tab.numbers("speed_rpm", positive=True, unit="rpm")
        loads = tab.numbers("load", positive=True)
        grid = tab.raw("amplitudes")  # its shape and values are AmplitudeTable's checks (field amplitudes[i][j])
        tab.done()
        table = tab.construct(AmplitudeTable, speeds, loads, grid)
    elif bare:
        amplitudes, table = (), None
    else:
        amplitudes = sec.numbers("amplitudes", length=len(orders), nonempty=not none, unit="N m")
        table = None
    phases = sec.numbers("phases", None, length=len(orders), nonempty=not none, unit="rad")
    ramp = sec.number("ramp_time", DEFAULT_RAMP_TIME, nonnegative=True, unit="s")
    reference = sec.string("reference", "time", choices=EXCITATION_REFERENCES)
    load = sec.number("load", 1.0, positive=True, unit="(fraction of full load)")
    transient_sec = sec.section("transient", required=False)
    transient = read_transient(transient_sec) if transient_sec is not None else None
    sec.done()
    return sec.construct(Excitation, orders, amplitudes, phases or (), ramp, reference, load, table, transient)


def read_transient(sec: Section) -> TransientTorque:
    """``[excitation.transient]`` (:class:`cpva_mbs.model.transient.TransientTorque`): ``times``
    (s, strictly increasing, >= 0) and one torque (N m) per time."""
    times = sec.numbers("times", nonnegative=True, unit="s")
    torques = sec.numbers("torques", length=len(times), unit="N m")
    sec.done()
    return sec.construct(TransientTorque, times, torques)


def read_simulation(sec: Section, default_end_time: float = 40.0) -> SimulationSpec:
    """``[simulation]``; ``end_time`` defaults to ``default_end_time`` (s)."""
    end_time = sec.number("end_time", default_end_time, positive=True, unit="s")
    step = sec.number("step", None, positive=True, unit="s")
    solver = sec.string("solver", None, choices=SOLVERS)
    output_step = sec.number("output_step", None, positive=True, unit="s")
    if step is not None and step >= end_time:
        raise sec.error("step", f"expected a step smaller than end_time = {end_time} s, got {step}")
    if output_step is not None and step is not None:
        ratio = output_step / step
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise sec.error("output_step", f"expected a whole multiple of step = {step} s, got {output_step}")
    sec.done()
    return sec.construct(SimulationSpec, end_time, step, solver, output_step)


def read_run_up(sec: Section) -> RunUp:
    """``[run_up]`` (:class:`cpva_mbs.model.run_up.RunUp`)."""
    start = sec.number("start_rpm", positive=True, unit="rpm")
    end = sec.number("end_rpm", positive=True, unit="rpm")
    duration = sec.number("duration", positive=True, unit="s")
    hold = sec.number("hold", 0.0, nonnegative=True, unit="s")
    sec.done()
    return sec.construct(RunUp, start, end, duration, hold)


def read_drive(sec: Section) -> Drive:
    """``[drive]`` (:class:`cpva_mbs.model.drive.Drive`)."""
    mean_torque = sec.number("mean_torque", 0.0, unit="N m")
    drag = sec.number("drag", 0.0, nonnegative=True, unit="N m s/rad")
    sec.done()
    return sec.construct(Drive, mean_torque, drag)


def read_gravity(sec: Section) -> Gravity:
    """``[gravity]`` (:class:`cpva_mbs.model.gravity.Gravity`): ``acceleration`` (m/s^2, >= 0,
    default 9.80665) and ``direction_deg`` (degrees from the ground frame's +x axis, default
    -90: straight down)."""
    acceleration = sec.number("acceleration", STANDARD_GRAVITY, nonnegative=True, unit="m/s^2")
    direction = sec.number("direction_deg", DEFAULT_DIRECTION_DEG, unit="deg")
    sec.done()
    return sec.construct(Gravity, acceleration, direction)


def read_analysis(sec: Section, rotor: Rotor, end_time: float) -> AnalysisSpec:
    """``[analysis]`` of a model with this rotor simulated for ``end_time`` (s)."""
    steady_from = sec.number("steady_from", None, nonnegative=True, unit="s")
    band = sec.number("band_max_order", None, positive=True)
    bins = sec.string("bins", "harmonics", choices=BINS)
    baseline = sec.string("baseline", "removed", choices=BASELINES)
    phases = _startup_phases(sec, rotor, end_time)
    sec.done()
    if steady_from is not None and steady_from >= end_time:
        raise sec.error("steady_from", f"expected a time before simulation.end_time = {end_time} s, got {steady_from}")
    return sec.construct(AnalysisSpec, steady_from, band, bins, baseline, phases)


def _startup_phases(sec: Section, rotor: Rotor, end_time: float) -> tuple[float, float] | None:
    """``[analysis] phases = [a_end, c_start]`` (s) of a start-up: 0 < a_end < c_start < end_time."""
    raw = sec.raw("phases", None)
    if raw is None:
        return None
    problem = phases_problem(rotor)
    if problem is not None:
        raise sec.error("phases", problem)
    if not isinstance(raw, list) or len(raw) != 2:
        raise sec.error("phases", "expected [A_END, C_START]: the two times (s) where phase A ends and phase C "
                                  f"starts, got {raw!r}")
    a_end, c_start = sec.numbers("phases", positive=True, unit="s")
    if not a_end < c_start < end_time:
        raise sec.error("phases", f"expected 0 < A_END < C_START < simulation.end_time = {end_time:g} s, "
                                  f"got {list(raw)}")
    return (a_end, c_start)


def _construct(sec: Section, factory):
    """Run a plug-in's ``from_section``; a ValueError that is no ModelError (a plug-in's own
    check) is reported for the table."""
    try:
        return factory(sec)
    except ModelError:
        raise
    except ValueError as exc:
        raise sec.error(None, str(exc)) from None


# -- writing -----------------------------------------------------------------------------------
def model_to_toml(model: Model) -> str:
    """The model file text of ``model`` (:meth:`Model.to_dict` as TOML)."""
    title = model.meta.title
    header = f"{title}\nWritten by cpva_mbs.save_model: every quantity SI unless the field name says otherwise."
    return dumps(model.to_dict(), header=header)


def save_model(model: Model, path: str | Path) -> Path:
    """Write ``model`` as a model file at ``path`` (atomically: the previous file or the new
    one, never a half-written one); returns the path.

    The file is read back before it is written: ``load_model(save_model(model, p)) == model``.
    An angle that no degree value gives back exactly (only possible for an angle not computed
    from degrees) is written to within one unit in the last place.

    Raises
    ------
    ModelError
        If the model holds something a model file cannot say (e.g. an engine without a
        governor, a roller-slot ``tuning_order`` with a slot radius that does not meet it),
        naming the first field that would change; nothing is written then.
    """
    path = Path(path)
    text = model_to_toml(model)
    back = model_from_dict(tomllib.loads(text), source=str(path))
    difference = first_difference(model, back)
    if difference is not None:
        raise ModelError(f"cannot be written as a model file without changing it: {difference} (read back)",
                         source=str(path))
    return write_text(path, text)
