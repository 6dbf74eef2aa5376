"""Every model class checks itself when built in code, in the words of the model file reader:
for each bad value the constructor's message equals the reader's, and the reader's field is
the object's table path plus the constructor's field."""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.design.trapezoidal import TrapezoidGeometry
from cpva_mbs.core.errors import ModelError
from cpva_mbs.modelfile.paths import split_path
from cpva_mbs.modelfile.registry import dumps

MODELS = Path(__file__).resolve().parents[3] / "models"
PM, T, CS = "cirelli_morphologies/pm_order1.toml", "cirelli_morphologies/t_conv_order1.toml", \
    "cirelli_morphologies/cs_conv_order1.toml"
DMF, DRIVE = "mall_dmf_cpva/seed_dmf_cpva.toml", "zeng_dmf_startup/startup_baseline.toml"


def group(m, **changes):
    return replace(m.absorbers[0], **changes)


def geometry(m, **changes):
    return replace(m.absorbers[0], geometry=replace(m.absorbers[0].geometry, **changes))


def rotor(m, **changes):
    return replace(m.rotor, **changes)


def part(name):
    def build(m, **changes):
        return replace(getattr(m.rotor, name), **changes)
    return build


def spring(m, **changes):
    return replace(m.rotor.arc_spring, **changes)


def crank(m, **changes):
    return replace(m.rotor.engine, geometry=replace(m.rotor.engine.geometry, **changes))


def table(name):
    def build(m, **changes):
        return replace(getattr(m, name), **changes)
    return build


def shaft(values, k, value):
    out = list(values)
    out[k] = value
    return tuple(out)


CASES = [
    # (model file, file field path, file value, the object's table, build it in code with the same value)
    (PM, "absorbers.0.count", 0, "absorbers[0]", lambda m: group(m, count=0)),
    (PM, "absorbers.0.count", 2.0, "absorbers[0]", lambda m: group(m, count=2.0)),
    (PM, "absorbers.0.mass", -1.0, "absorbers[0]", lambda m: group(m, mass=-1.0)),
    (PM, "absorbers.0.mass", math.nan, "absorbers[0]", lambda m: group(m, mass=math.nan)),
    (PM, "absorbers.0.mass", "heavy", "absorbers[0]", lambda m: group(m, mass="heavy")),
    (PM, "absorbers.0.length", 0.0, "absorbers[0]", lambda m: group(m, length=0.0)),
    (PM, "absorbers.0.bearing_damping", -1.0, "absorbers[0]", lambda m: group(m, bearing_damping=-1.0)),
    (PM, "absorbers.0.initial_swing", 2.0, "absorbers[0]", lambda m: group(m, initial_swing=2.0)),
    (PM, "absorbers.0.angle_offset_deg", math.inf, "absorbers[0]", lambda m: group(m, angle_offset=math.inf)),
    (T, "absorbers.0.count", 0, "absorbers[0]", lambda m: group(m, count=0)),
    (T, "absorbers.0.bearing_damping", -1.0, "absorbers[0]", lambda m: group(m, bearing_damping=-1.0)),
    (T, "absorbers.0.link_mass", -0.1, "absorbers[0]", lambda m: group(m, link_mass=-0.1)),
    (T, "absorbers.0.initial_swing", 5.0, "absorbers[0]", lambda m: group(m, initial_swing=5.0)),
    (T, "absorbers.0.simulate_each", 1, "absorbers[0]", lambda m: group(m, simulate_each=1)),
    (T, "absorbers.0.link_angle_deg", -85.0, "absorbers[0]", lambda m: geometry(m, link_angle=math.radians(-85.0))),
    (T, "absorbers.0.chord_angle_deg", 179.5, "absorbers[0]", lambda m: geometry(m, chord_angle=math.radians(179.5))),
    (CS, "absorbers.0.roller_radius", 0.03, "absorbers[0]", lambda m: group(m, roller_radius=0.03)),
    (CS, "absorbers.0.roller_mass", 0.0, "absorbers[0]", lambda m: group(m, roller_mass=0.0)),
    (CS, "absorbers.0.roller_inertia", -1.0, "absorbers[0]", lambda m: group(m, roller_inertia=-1.0)),
    (CS, "absorbers.0.slot_clearance", -1e-5, "absorbers[0]", lambda m: group(m, slot_clearance=-1e-5)),
    (CS, "absorbers.0.slot_clearance", 0.01, "absorbers[0]", lambda m: group(m, slot_clearance=0.01)),
    (CS, "absorbers.0.max_penetration", 0.0, "absorbers[0]", lambda m: group(m, max_penetration=0.0)),
    (CS, "absorbers.0.max_swing", 0.0, "absorbers[0]", lambda m: group(m, max_swing=0.0)),
    (CS, "absorbers.0.contact_model", "rollin", "absorbers[0]", lambda m: group(m, contact_model="rollin")),
    (CS, "absorbers.0.tuning_order", 25.0, "absorbers[0]", lambda m: group(m, tuning_order=25.0)),
    (CS, "absorbers.0.initial_swing", "x", "absorbers[0]", lambda m: group(m, initial_swing="x")),
    (CS, "absorbers.0.contact.damping_exponent", 0.0, "absorbers[0]",
     lambda m: group(m, contact=replace(m.absorbers[0].contact, damping_exponent=0.0))),
    (PM, "rotor.inertia", math.inf, "rotor", lambda m: rotor(m, inertia=math.inf)),
    (PM, "rotor.speed_rpm", 0.0, "rotor", lambda m: rotor(m, speed_rpm=0.0)),
    (PM, "rotor.damping", -1.0, "rotor", lambda m: rotor(m, damping=-1.0)),
    (DMF, "rotor.primary_inertia", 0.0, "rotor", lambda m: rotor(m, primary_inertia=0.0)),
    (DMF, "rotor.secondary_damping", -1.0, "rotor", lambda m: rotor(m, secondary_damping=-1.0)),
    (DRIVE, "rotor.arc_spring.stage_limits", [0.1], "rotor.arc_spring", lambda m: spring(m, stage_limits=(0.1,))),
    (DRIVE, "rotor.arc_spring.stage_limits", [0.5, 0.4, 0.6, 0.9], "rotor.arc_spring",
     lambda m: spring(m, stage_limits=(0.5, 0.4, 0.6, 0.9))),
    (DRIVE, "rotor.arc_spring.stiffness.1", -1.0, "rotor.arc_spring",
     lambda m: spring(m, stiffness=shaft(m.rotor.arc_spring.stiffness, 1, -1.0))),
    (DRIVE, "rotor.arc_spring.hysteresis_torque", [1.0, 2.0], "rotor.arc_spring",
     lambda m: spring(m, hysteresis_torque=(1.0, 2.0))),
    (DRIVE, "rotor.arc_spring.hysteresis_width", 0.0, "rotor.arc_spring", lambda m: spring(m, hysteresis_width=0.0)),
    (DRIVE, "rotor.arc_spring.max_angle", 0.5, "rotor.arc_spring", lambda m: spring(m, max_angle=0.5)),
    (DRIVE, "rotor.initial_speed_rpm", -1.0, "rotor", lambda m: rotor(m, initial_speed_rpm=-1.0)),
    (DRIVE, "rotor.ring_gear", 20, "rotor", lambda m: rotor(m, ring_gear=20)),
    (DRIVE, "rotor.ring_gear", 0, "rotor", lambda m: rotor(m, ring_gear=0)),
    (DRIVE, "rotor.shaft_damping.6", 1.0, "rotor",
     lambda m: rotor(m, shaft_damping=shaft(m.rotor.shaft_damping, 6, 1.0))),
    (DRIVE, "rotor.ground_damping", [0.1], "rotor", lambda m: rotor(m, ground_damping=(0.1,))),
    (DRIVE, "rotor.shaft_stiffness.2", -5.0, "rotor",
     lambda m: rotor(m, shaft_stiffness=shaft(m.rotor.shaft_stiffness, 2, -5.0))),
    (DRIVE, "rotor.engine.cylinder_inertias", [3, 4, 5], "rotor", lambda m: rotor(m, cylinder_inertias=(3, 4, 5))),
    (DRIVE, "rotor.starter.gear_ratio", 0.0, "rotor.starter", lambda m: part("starter")(m, gear_ratio=0.0)),
    (DRIVE, "rotor.engine.compression_ratio", 1.0, "rotor.engine", lambda m: crank(m, compression_ratio=1.0)),
    (DRIVE, "rotor.engine.bore", -0.08, "rotor.engine", lambda m: crank(m, bore=-0.08)),
    (DRIVE, "rotor.engine.firing_order", [1, 3, 3, 2], "rotor.engine",
     lambda m: part("engine")(m, firing_order=(1, 3, 3, 2))),
    (DRIVE, "rotor.engine.start_of_combustion_deg", -179.5, "rotor.engine",
     lambda m: part("engine")(m, start_of_combustion_deg=-179.5)),
    (DRIVE, "rotor.engine.polytropic_exponent", 1.0, "rotor.engine",
     lambda m: part("engine")(m, polytropic_exponent=1.0)),
    (DRIVE, "rotor.engine.heat_per_cycle", -1.0, "rotor.engine", lambda m: part("engine")(m, heat_per_cycle=-1.0)),
    (DRIVE, "rotor.governor.feedforward", 1.5, "rotor.governor", lambda m: part("governor")(m, feedforward=1.5)),
    (DRIVE, "rotor.governor.run_up_time", -1.0, "rotor.governor", lambda m: part("governor")(m, run_up_time=-1.0)),
    (DRIVE, "rotor.governor.integral_gain", -1.0, "rotor.governor",
     lambda m: part("governor")(m, integral_gain=-1.0)),
    (PM, "excitation.amplitudes", [5.0, 1.0], "excitation", lambda m: table("excitation")(m, amplitudes=(5.0, 1.0))),
    (PM, "excitation.orders", [0.0], "excitation", lambda m: table("excitation")(m, orders=(0.0,))),
    (PM, "excitation.phases", [0.1, 0.2], "excitation", lambda m: table("excitation")(m, phases=(0.1, 0.2))),
    (PM, "excitation.ramp_time", -1.0, "excitation", lambda m: table("excitation")(m, ramp_time=-1.0)),
    (PM, "simulation.end_time", -1.0, "simulation", lambda m: table("simulation")(m, end_time=-1.0)),
    (PM, "simulation.step", 50.0, "simulation", lambda m: table("simulation")(m, step=50.0)),
    (PM, "simulation.solver", "rk45", "simulation", lambda m: table("simulation")(m, solver="rk45")),
    (PM, "simulation.output_step", 0.0, "simulation", lambda m: table("simulation")(m, output_step=0.0)),
    (PM, "analysis.bins", "some", "analysis", lambda m: table("analysis")(m, bins="some")),
    (PM, "analysis.baseline", "fixed", "analysis", lambda m: table("analysis")(m, baseline="fixed")),
    (PM, "analysis.band_max_order", 0.0, "analysis", lambda m: table("analysis")(m, band_max_order=0.0)),
    (PM, "analysis.steady_from", -1.0, "analysis", lambda m: table("analysis")(m, steady_from=-1.0)),
    (PM, "meta.title", 1, "meta", lambda m: table("meta")(m, title=1)),
]


def _set(data, path, value):
    parts = split_path(path)
    node = data
    for key in parts[:-1]:
        node = node[key]
    node[parts[-1]] = value


@pytest.mark.parametrize("model_file, path, value, where, build", CASES,
                         ids=[f"{c[0].split('/')[1][:-5]}:{c[1]}={c[2]!r}" for c in CASES])
def test_constructor_refuses_in_the_readers_words(tmp_path, model_file, path, value, where, build):
    model = cm.load_model(MODELS / model_file)
    data = model.to_dict()
    _set(data, path, value)
    bad = tmp_path / "bad.toml"
    bad.write_text(dumps(data))
    with pytest.raises(ModelError) as read:
        cm.load_model(bad)
    with pytest.raises(ModelError) as built:
        build(model)
    assert built.value.reason == read.value.reason
    expected = f"{where}.{built.value.field}" if built.value.field else where
    assert read.value.field == expected
    assert str(bad) in str(read.value) and built.value.source is None


def test_a_bad_group_built_in_code_is_refused():
    """``TrapezoidalGroup(count=0, bearing_damping=-1, initial_swing=5.0)`` is refused in code as in a
    file."""
    geom = cm.load_model(MODELS / T).absorbers[0].geometry
    assert isinstance(geom, TrapezoidGeometry)
    with pytest.raises(ModelError, match=r"^count: expected an integer >= 1, got 0$"):
        cm.TrapezoidalGroup(count=0, geometry=geom)
    with pytest.raises(ModelError, match=r"^bearing_damping: expected a number >= 0 N m s/rad, got -1\.0$"):
        cm.TrapezoidalGroup(count=2, geometry=geom, bearing_damping=-1)
    with pytest.raises(ModelError, match=r"^initial_swing: expected a value inside the swing range \(.*\) rad$"):
        cm.TrapezoidalGroup(count=2, geometry=geom, initial_swing=5.0)
    with pytest.raises(ValueError):  # a ModelError is a ValueError
        cm.PointMassGroup(count=2, mass=-1.0, pivot_radius=0.04, length=0.01)


def test_constructors_store_canonical_values():
    g = cm.PointMassGroup(count=2, mass=1, pivot_radius=0.04, length=0.01)
    assert isinstance(g.mass, float) and g.mass == 1.0
    e = cm.Excitation(orders=[1, 2], amplitudes=[3.0, 4.0])
    assert e.orders == (1.0, 2.0) and e.phases == (0.0, 0.0)
    s = cm.ArcSpring(44.1, hysteresis_torque=2.0)
    assert s.stiffness == (44.1,) and s.hysteresis_torque == (2.0,)
    assert cm.AnalysisSpec(phases=[0.4, 3.0]).phases == (0.4, 3.0)


CROSS = [
    # (model file, file field path, file value, the Model built in code with the same value)
    (PM, "analysis.steady_from", 50.0, lambda m: replace(m, analysis=replace(m.analysis, steady_from=50.0))),
    (PM, "analysis.steady_from", 39.999, lambda m: replace(m, analysis=replace(m.analysis, steady_from=39.999))),
    (PM, "analysis.phases", [0.4, 3.0], lambda m: replace(m, analysis=replace(m.analysis, phases=(0.4, 3.0)))),
    (DRIVE, "analysis.phases", [0.4, 9.0], lambda m: replace(m, analysis=replace(m.analysis, phases=(0.4, 9.0)))),
]


@pytest.mark.parametrize("model_file, path, value, build", CROSS, ids=[f"{c[1]}={c[2]!r}" for c in CROSS])
def test_validate_checks_the_parts_together_in_the_readers_words(tmp_path, model_file, path, value, build):
    model = cm.load_model(MODELS / model_file)
    data = model.to_dict()
    _set(data, path, value)
    bad = tmp_path / "bad.toml"
    bad.write_text(dumps(data))
    with pytest.raises(ModelError) as read:
        cm.load_model(bad)
    changed = build(model)  # building the parts is fine ...
    with pytest.raises(ModelError) as checked:
        changed.validate()  # ... checking them together is not
    assert (checked.value.reason, checked.value.field) == (read.value.reason, read.value.field)


def test_output_step_must_divide_in_a_file_but_not_in_code(tmp_path):
    model = cm.load_model(MODELS / PM)
    sampled = replace(model, simulation=cm.SimulationSpec(end_time=40.0, step=1e-3, output_step=2.5e-3))
    with pytest.raises(ModelError, match="whole multiple of step") as info:
        sampled.validate()
    assert info.value.field == "simulation.output_step"
