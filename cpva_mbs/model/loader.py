"""Read and validate model files (TOML, see docs/model-files.md)."""
from __future__ import annotations

import math
import tomllib
from pathlib import Path

from cpva_mbs.errors import ModelError
from cpva_mbs.model.reader import Section
from cpva_mbs.model.spec import AnalysisSpec, Excitation, Meta, Model, SimulationSpec

SOLVERS = ("rk67", "rk44", "dopri5", "generalized_alpha")


def load_model(path: str | Path) -> Model:
    """Load a model file.

    Raises
    ------
    ModelError
        For a missing file, a TOML syntax error (with its line) or any invalid field; the
        message names the file, the field and what was expected.
    """
    path = Path(path)
    source = str(path)
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise ModelError("file not found", source=source) from None
    except IsADirectoryError:
        raise ModelError("is a folder, not a model file (give the path of a .toml file)", source=source) from None
    except OSError as exc:
        raise ModelError(f"cannot read file ({exc.strerror})", source=source) from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ModelError(f"not UTF-8 text ({exc})", source=source) from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"TOML syntax error: {exc}", source=source) from None
    return model_from_dict(data, source=source)


def model_from_dict(data: dict, *, source: str | None = None) -> Model:
    """Build a :class:`Model` from the parsed content of a model file."""
    # Late imports: the registries pull in every plug-in.
    from cpva_mbs.morphologies import MORPHOLOGIES
    from cpva_mbs.rotors import ROTORS

    root = Section(data, "", source)

    meta_sec = root.section("meta", required=False)
    meta = Meta()
    if meta_sec is not None:
        meta = Meta(
            title=meta_sec.string("title", "untitled"),
            source=meta_sec.string("source", None),
            description=meta_sec.string("description", None),
        )
        meta_sec.done()

    rotor_sec = root.section("rotor")
    rotor_type = rotor_sec.string("type", "rigid", choices=sorted(ROTORS))
    rotor = _construct(rotor_sec, ROTORS[rotor_type].from_section)

    exc_sec = root.section("excitation", required=False)
    excitation = Excitation(ramp_time=5.0)
    if exc_sec is not None:
        orders = exc_sec.numbers("orders", positive=True)
        amplitudes = exc_sec.numbers("amplitudes", length=len(orders), unit="N m")
        phases = exc_sec.numbers("phases", None, length=len(orders), unit="rad")
        ramp = exc_sec.number("ramp_time", 5.0, nonnegative=True, unit="s")
        exc_sec.done()
        excitation = Excitation(orders, amplitudes, phases or (), ramp)

    absorbers = []
    for sec in root.sections("absorbers"):
        name = sec.string("morphology", choices=sorted(MORPHOLOGIES))
        absorbers.append(_construct(sec, MORPHOLOGIES[name].from_section))

    sim_sec = root.section("simulation", required=False)
    simulation = SimulationSpec()
    if sim_sec is not None:
        end_time = sim_sec.number("end_time", 40.0, positive=True, unit="s")
        step = sim_sec.number("step", None, positive=True, unit="s")
        solver = sim_sec.string("solver", None, choices=SOLVERS)
        output_step = sim_sec.number("output_step", None, positive=True, unit="s")
        if step is not None and step >= end_time:
            raise sim_sec.error("step", f"expected a step smaller than end_time = {end_time} s, got {step}")
        if output_step is not None and step is not None:
            ratio = output_step / step
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise sim_sec.error("output_step", f"expected a whole multiple of step = {step} s, got {output_step}")
        sim_sec.done()
        simulation = SimulationSpec(end_time, step, solver, output_step)

    ana_sec = root.section("analysis", required=False)
    analysis = AnalysisSpec()
    if ana_sec is not None:
        steady_from = ana_sec.number("steady_from", None, nonnegative=True, unit="s")
        band = ana_sec.number("band_max_order", None, positive=True)
        bins = ana_sec.string("bins", "harmonics", choices=("harmonics", "all"))
        baseline = ana_sec.string("baseline", "removed", choices=("removed", "locked"))
        phases = _startup_phases(ana_sec, rotor, simulation.end_time)
        ana_sec.done()
        if steady_from is not None and steady_from >= simulation.end_time:
            raise ana_sec.error(
                "steady_from", f"expected a time before simulation.end_time = {simulation.end_time} s, got {steady_from}"
            )
        analysis = AnalysisSpec(steady_from, band, bins, baseline, phases)

    root.done()
    model = Model(rotor, excitation, tuple(absorbers), simulation, analysis, meta, source)
    _check_window(model, ana_sec or root)
    return model


def _startup_phases(sec: Section, rotor, end_time: float) -> tuple[float, float] | None:
    """``[analysis] phases = [a_end, c_start]`` (s) of a start-up: 0 < a_end < c_start < end_time."""
    raw = sec.raw("phases", None)
    if raw is None:
        return None
    if rotor.type != "driveline":
        raise sec.error("phases", 'phase bounds belong to a start-up ([rotor] type = "driveline"), '
                                  f"not a {rotor.type!r} rotor")
    if not isinstance(raw, list) or len(raw) != 2:
        raise sec.error("phases", "expected [A_END, C_START]: the two times (s) where phase A ends and phase C "
                                  f"starts, got {raw!r}")
    a_end, c_start = sec.numbers("phases", positive=True, unit="s")
    if not a_end < c_start < end_time:
        raise sec.error("phases", f"expected 0 < A_END < C_START < simulation.end_time = {end_time:g} s, "
                                  f"got {list(raw)}")
    return (a_end, c_start)


def _construct(sec: Section, factory):
    """Run a plug-in's ``from_section``; its own ValueErrors become ModelErrors for the table."""
    try:
        return factory(sec)
    except ModelError:
        raise
    except ValueError as exc:
        raise sec.error(None, str(exc)) from None


def _check_window(model: Model, sec: Section) -> None:
    """The steady window must hold at least one base period of the excitation."""
    if not model.excitation.orders:
        return
    length = model.simulation.end_time - model.steady_from()
    period = 2.0 * math.pi / (model.speed * min(model.excitation.orders))
    if length < period:
        raise sec.error(
            "steady_from",
            f"the steady window ({length:.4g} s) is shorter than one excitation period ({period:.4g} s): "
            "lengthen simulation.end_time or move analysis.steady_from earlier",
        )
