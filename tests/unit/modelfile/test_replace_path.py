"""replace_path: a model varied along a study file's field path, exactly as the file would be."""
from __future__ import annotations

import copy
import itertools
import math
import tomllib
from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.modelfile import replace_path, replace_paths, split_path
from cpva_mbs.workflows.studies import load_study

MODELS = Path(__file__).resolve().parents[3] / "models"
CIRELLI, ZENG = MODELS / "cirelli_morphologies", MODELS / "zeng_dmf_startup"


def _via_dict(model, path, value):
    """The definition: set the field in the model's file content and read it again."""
    data = copy.deepcopy(model.to_dict())
    parts = split_path(path)
    node = data
    for key in parts[:-1]:
        node = node[key]
    node[parts[-1]] = value
    return cm.model_from_dict(data)


PATHS = [
    (CIRELLI / "pm_order1.toml", "absorbers.0.mass", 2.87),
    (CIRELLI / "pm_order1.toml", "absorbers[0].mass", 0.7175),
    (CIRELLI / "pm_order1.toml", "rotor.speed_rpm", 1050.0),
    (CIRELLI / "pm_order1.toml", "rotor.speed_rpm", 700),  # a TOML integer
    (CIRELLI / "pm_order1.toml", "simulation.end_time", 30.0),
    (CIRELLI / "pm_order1.toml", "analysis.steady_from", 12.0),
    (CIRELLI / "pm_order1.toml", "excitation.ramp_time", 2.0),
    (CIRELLI / "pm_order1.toml", "excitation.amplitudes.0", 4.0),
    (CIRELLI / "pm_orders12.toml", "absorbers[1].angle_offset_deg", 45.0),
    (CIRELLI / "t_conv_order1.toml", "absorbers.0.mass", 0.5),
    (CIRELLI / "t_conv_order1.toml", "absorbers.0.link_angle_deg", 12.0),
    (CIRELLI / "cs_conv_order1.toml", "absorbers.0.contact_model", "penalty"),
    (CIRELLI / "cs_conv_order1.toml", "absorbers.0.max_penetration", 2e-4),
    (CIRELLI / "cs_conv_order1.toml", "absorbers.0.friction.static", 0.25),
    (CIRELLI / "cs_conv_order1_tuned.toml", "absorbers.0.roller_mass", 0.004),  # slot radius solved again
    (CIRELLI / "cs_conv_order1_tuned.toml", "absorbers.0.tuning_order", 1.02),
    (ZENG / "startup_baseline.toml", "rotor.arc_spring.hysteresis_torque", [1.5, 7.5, 12.5, 35.0, 45.0]),
    (ZENG / "startup_baseline.toml", "rotor.arc_spring.stiffness", [63.0, 224.9, 399.7, 1227.8, 2644.4]),
    (ZENG / "startup_baseline.toml", "rotor.inertias.6", 0.063023),
    (ZENG / "startup_baseline.toml", "rotor.shaft_stiffness.7", 5000.0),
    (ZENG / "startup_baseline.toml", "rotor.engine.bore", 0.09),
    (ZENG / "startup_baseline.toml", "analysis.phases", [0.5, 3.0]),
    (MODELS / "operating_range" / "pm_order1_run_up.toml", "run_up.end_rpm", 1500.0),
    (MODELS / "operating_range" / "pm_order1_run_up.toml", "run_up.hold", 2.0),
    (MODELS / "operating_range" / "four_cylinder_dmf_run_up.toml", "excitation.load", 0.5),
    (MODELS / "operating_range" / "four_cylinder_dmf_run_up.toml", "excitation.table.amplitudes.0.0.3", 230.0),
]


def test_a_run_up_path_on_a_model_without_one_needs_the_whole_table():
    model = cm.load_model(CIRELLI / "pm_order1.toml")
    with pytest.raises(ModelError) as info:
        replace_path(model, "run_up.end_rpm", 1500.0)
    assert info.value.field == "run_up.end_rpm" and "whole table" in str(info.value)
    swept = replace_paths(model, {"excitation.reference": "angle", "simulation.end_time": 28.0,
                                  "run_up": {"start_rpm": 875.0, "end_rpm": 1500.0, "duration": 25.0, "hold": 3.0}})
    assert swept.run_up.end_rpm == 1500.0 and cm.model_from_dict(swept.to_dict()) == swept
    # the relation start_rpm = rotor.speed_rpm is checked once all changes are made
    ru = cm.load_model(MODELS / "operating_range" / "pm_order1_run_up.toml")
    moved = replace_paths(ru, {"run_up.start_rpm": 700.0, "rotor.speed_rpm": 700.0})
    assert moved.run_up.start_rpm == moved.rotor.speed_rpm == 700.0


@pytest.mark.parametrize("path, field, value", PATHS, ids=[f"{p.stem}:{f}" for p, f, _ in PATHS])
def test_replace_path_is_the_file_field_set_and_read_again(path, field, value):
    model = cm.load_model(path)
    varied = replace_path(model, field, value)
    assert varied == _via_dict(model, field, value)
    assert varied != model
    assert cm.model_from_dict(varied.to_dict()) == varied  # still a model file can say


def test_file_names_with_units_mean_what_they_mean_in_a_file():
    model = cm.load_model(CIRELLI / "pm_orders12.toml")
    varied = replace_path(model, "absorbers.1.angle_offset_deg", 30.0)
    assert varied.absorbers[1].angle_offset == math.radians(30.0)
    assert replace_path(model, "absorbers[1].angle_offset", 0.5).absorbers[1].angle_offset == 0.5  # the object's rad
    assert replace_path(model, "rotor.speed_rpm", 900.0).rotor.speed == pytest.approx(900.0 * math.pi / 30.0)
    t = cm.load_model(CIRELLI / "t_conv_order1.toml")
    assert replace_path(t, "absorbers.0.mass", 0.5).absorbers[0].geometry.mass == 0.5
    assert replace_path(t, "absorbers[0].geometry.mass", 0.5) == replace_path(t, "absorbers.0.mass", 0.5)


def test_a_tuning_order_replaces_the_length_it_sets():
    model = cm.load_model(CIRELLI / "pm_order1.toml")
    (group,) = replace_path(model, "absorbers.0.tuning_order", 2.0).absorbers
    assert group.length == pytest.approx(group.pivot_radius / 4.0)
    tuned = cm.load_model(CIRELLI / "cs_conv_order1_tuned.toml")
    untuned = replace_path(tuned, "absorbers.0.link_length", 0.025)
    assert untuned.absorbers[0].tuning_order is None and untuned.absorbers[0].geometry.link_length == 0.025
    retuned = replace_path(tuned, "absorbers.0.roller_mass", 0.004).absorbers[0]
    assert retuned.design().linear_order == pytest.approx(1.0, rel=1e-9)


def test_whole_tables_and_objects():
    model = cm.load_model(CIRELLI / "pm_order1.toml")
    dmf = {"type": "dmf", "primary_inertia": 0.133, "secondary_inertia": 0.06, "speed_rpm": 875.0,
           "arc_spring": {"stiffness": 44.1, "damping": 0.5}}
    assert replace_path(model, "rotor", dmf).rotor.type == "dmf"
    rigid = cm.RigidRotor(inertia=0.1, speed_rpm=875.0)
    assert replace_path(model, "rotor", rigid).rotor is rigid
    two = replace_path(model, "absorbers", [model.absorbers[0], model.absorbers[0].to_dict()])
    assert two.absorbers == (model.absorbers[0], model.absorbers[0])
    assert replace_paths(model, {"rotor.speed_rpm": 900.0, "absorbers.0.mass": 1.0}) == \
        replace_path(replace_path(model, "rotor.speed_rpm", 900.0), "absorbers.0.mass", 1.0)


@pytest.mark.parametrize("field, value, where, words", [
    ("absorbers.0.count", 0, "absorbers[0].count", "expected an integer >= 1, got 0"),
    ("absorbers[0].mass", "heavy", "absorbers[0].mass", "expected a number kg"),
    ("absorbers.0.bearing_damping", -1.0, "absorbers[0].bearing_damping", ">= 0"),
    ("absorbers.0.masss", 1.0, "absorbers[0].masss", "unknown field; did you mean 'mass'"),
    ("absorbers.0.angle_offset", math.inf, "absorbers[0].angle_offset_deg", "finite"),
    ("absorbers.3.mass", 1.0, "absorbers.3", "no entry 3 (the model has 1)"),
    ("rotor.arc_spring.stiffness", 1.0, "rotor.arc_spring", "no such table"),
    ("rotor.speed_rpm", -1.0, "rotor.speed_rpm", "> 0"),
    ("simulation.end_time", 10.0, "analysis.steady_from", "before simulation.end_time"),
    ("simulation.step", 0.0, "simulation.step", "> 0"),
    ("engine.speed", 1.0, "engine", "no such table in the model"),
    ("analysis.phases", [0.4, 3.0], "analysis.phases", "driveline"),
    ("rotor..speed_rpm", 1.0, "rotor..speed_rpm", "empty component"),
])
def test_bad_values_are_refused_naming_the_field(field, value, where, words):
    model = cm.load_model(CIRELLI / "pm_order1.toml")
    with pytest.raises(ModelError) as info:
        replace_path(model, field, value)
    assert info.value.field == where and words in info.value.reason, (info.value.field, info.value.reason)


def _flatten(table, prefix=""):
    out = {}
    for key, value in table.items():
        full = f"{prefix}.{key}" if prefix else key
        out.update(_flatten(value, full) if isinstance(value, dict) else {full: value})
    return out


def _study_changes(path: Path):
    """(model file, whole tables, field changes) of every case of a study file, in order."""
    data = tomllib.loads(path.read_text())
    head = data["study"]
    tables = head.get("replace", {})
    common = _flatten(head.get("overrides", {}))
    out = []
    for case in data.get("cases", []):
        out.append((path.parent / case["model"], tables, {**_flatten(case.get("overrides", {})), **common}))
    grid = data.get("map")
    if grid:  # every design at every speed x load; at_limit = "stop" runs roller slots rolling only
        designs, out = out, []
        for model_file, tables_, fields in designs:
            rolling = {}
            if grid.get("at_limit", "stop") == "stop":
                groups = tomllib.loads(model_file.read_text()).get("absorbers", [])
                rolling = {f"absorbers.{i}.contact_model": "rolling" for i, g in enumerate(groups)
                           if g["morphology"] == "roller_slot" and g.get("contact_model", "auto") == "auto"}
            for speed in sorted(grid["speed_rpm"]):
                for load in sorted(grid["load"]):
                    out.append((model_file, tables_, {**rolling, **fields, "rotor.speed_rpm": speed,
                                                      "excitation.load": load}))
    sweep = data.get("sweep")
    if sweep:
        fields = _flatten(sweep["fields"])
        combos = (zip(*fields.values()) if sweep.get("mode") == "zip" else itertools.product(*fields.values()))
        for combo in combos:
            out.append((path.parent / sweep["model"], tables, {**dict(zip(fields, combo)), **common}))
    mc = data.get("monte_carlo")
    if mc:  # the nominal model, then every sample: each pendulum its own count-1 group, deviations drawn in order
        import numpy as np
        from statistics import NormalDist

        model_file = (path.parent / mc["model"]).resolve()
        model = cm.load_model(model_file)
        for name, table in tables.items():
            model = replace_path(model, name, table)
        model = replace_paths(model, common)
        pendula = []
        for group in model.absorbers:
            table = group.to_dict()
            for k in range(group.count):
                single = {**copy.deepcopy(table), "count": 1, "simulate_each": True,
                          "angle_offset_deg": math.degrees(group.angle_offset + 2.0 * math.pi * k / group.count)}
                pendula.append(single if "simulate_each" in table else {key: v for key, v in single.items()
                                                                        if key != "simulate_each"})
        rng = np.random.default_rng(mc["seed"])
        shape = (mc["samples"], len(pendula))
        draws = {}
        for name, f in mc["fields"].items():  # one generator call per field, in the file's order
            kind, low_high = f["distribution"], f.get("limits")
            if kind == "normal":
                draws[name] = rng.normal(f.get("mean", 0.0), f["sd"], shape)
            elif kind == "uniform":
                draws[name] = rng.uniform(*low_high, shape)
            else:  # truncated normal: the normal's inverse CDF over the limits' probability range
                u = rng.uniform(0.0, 1.0, shape)
                mean, sd, unit = f.get("mean", 0.0), f["sd"], NormalDist()
                a, b = (unit.cdf((x - mean) / sd) for x in low_high)
                z = np.vectorize(unit.inv_cdf, otypes=[float])(np.clip(a + u * (b - a), 1e-300, 1.0 - 1e-16))
                draws[name] = np.clip(mean + sd * z, *low_high)
        out.append((model_file, tables, {**common, "absorbers": pendula}))
        for k in range(mc["samples"]):
            sample = copy.deepcopy(pendula)
            for p, single in enumerate(sample):
                for name, f in mc["fields"].items():
                    d = float(draws[name][k, p])
                    single[name] = single[name] * (1.0 + d) if f.get("relative", False) else single[name] + d
            out.append((model_file, tables, {**common, "absorbers": sample}))
    return out


STUDIES = sorted(MODELS.rglob("study_*.toml"))


@pytest.mark.parametrize("study_file", STUDIES, ids=lambda p: p.stem)
def test_every_shipped_study_case_is_its_model_varied_along_its_paths(study_file):
    """The studies' paths, applied to the case's Model with replace_path, give the model the
    study reader builds from the edited file content."""
    assert STUDIES
    study = load_study(study_file)
    changes = _study_changes(study_file)
    assert len(changes) == len(study.cases)
    loaded = {}
    for case, (model_file, tables, fields) in zip(study.cases, changes):
        model = loaded.setdefault(model_file, cm.load_model(model_file))
        for name, table in tables.items():
            model = replace_path(model, name, table)
        model = replace_paths(model, fields)
        assert model == case.model(), case.name


def test_a_roller_paths_shape_and_lambda_replace_each_other():
    """Setting ``lambda`` drops the named ``shape`` and the reverse, as writing the other
    field in the file would (ALTERNATIVES): the circle with lambda = the tautochrone's value
    gives the tautochrone file's path, and naming the shape again gives its group exactly."""
    circle = cm.load_model(MODELS / "robust_design" / "rp_circle_order1.toml")
    tautochrone = cm.load_model(MODELS / "robust_design" / "rp_tautochrone_order1.toml").absorbers[0]
    by_value = replace_path(circle, "absorbers.0.lambda", tautochrone.lambda_value).absorbers[0]
    assert by_value.shape is None and by_value.lambda_ == tautochrone.lambda_value
    assert by_value.inertia_functions()(0.01) == pytest.approx(tautochrone.inertia_functions()(0.01), rel=1e-12)
    by_name = replace_path(replace_path(circle, "absorbers.0.lambda", 0.3), "absorbers.0.shape", "tautochrone")
    assert by_name.absorbers[0] == tautochrone
