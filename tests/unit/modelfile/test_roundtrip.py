"""A model round-trips through its dict and its model file exactly, for every shipped model."""
from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model.checks import to_degrees
from cpva_mbs.model.spec import first_difference
from cpva_mbs.modelfile.registry import dumps

MODELS = Path(__file__).resolve().parents[3] / "models"


def _shipped_models() -> list[Path]:
    """Every model file under models/ that is a model (not a study or a sweep)."""
    out = []
    for path in sorted(MODELS.rglob("*.toml")):
        data = tomllib.loads(path.read_text())
        if not ("study" in data or "sweep" in data or "cases" in data):
            out.append(path)
    return out


SHIPPED = _shipped_models()


def test_every_shipped_model_is_covered():
    assert len(SHIPPED) >= 26
    assert {p.parent.name for p in SHIPPED} == {"cirelli_morphologies", "contact_events", "mall_dmf_cpva",
                                                 "operating_range", "robust_design", "zeng_dmf_startup"}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_model_round_trips_through_its_dict_and_its_file(path, tmp_path):
    model = cm.load_model(path)
    data = model.to_dict()
    back = cm.model_from_dict(data)
    assert first_difference(model, back) is None
    assert back == model
    # the dict is what the written file parses to, and plain JSON
    assert json.loads(json.dumps(data, allow_nan=False)) == data
    assert tomllib.loads(dumps(data)) == data
    saved = cm.save_model(model, tmp_path / "saved.toml")
    assert saved == tmp_path / "saved.toml"
    again = cm.load_model(saved)
    assert again == model and again.path == str(saved)
    assert again.to_dict() == data
    assert [p.name for p in tmp_path.iterdir()] == ["saved.toml"]  # no temporary file left


def test_file_gives_angles_in_degrees():
    model = cm.load_model(MODELS / "cirelli_morphologies" / "pm_orders12.toml")
    second = model.to_dict()["absorbers"][1]
    assert second["angle_offset_deg"] == 90.0 and "angle_offset" not in second
    t = cm.load_model(MODELS / "cirelli_morphologies" / "t_conv_order1.toml").to_dict()["absorbers"][0]
    assert t["chord_angle_deg"] == 40.0 and "geometry.chord_angle" not in t


@pytest.mark.parametrize("deg", [0.0, 30.0, 45.0, 90.0, -12.5, 40.0, 179.0, 1e-3, 123.456789])
def test_to_degrees_inverts_radians(deg):
    assert to_degrees(math.radians(deg)) == deg


def test_to_degrees_of_any_angle_is_within_one_ulp():
    for k in range(1, 400):
        angle = 0.0137 * k
        assert abs(math.radians(to_degrees(angle)) - angle) <= math.ulp(angle)


def test_model_built_in_code_round_trips(tmp_path):
    model = cm.Model(cm.RigidRotor(inertia=0.06, speed_rpm=875),
                     cm.Excitation(orders=[1.0, 2.0], amplitudes=[5.0, 1.0]),
                     [cm.PointMassGroup(count=3, mass=1.0, pivot_radius=0.04, length=0.01, angle_offset=0.3)],
                     cm.SimulationSpec(end_time=20.0, step=1e-3, solver="rk44", output_step=2e-3),
                     cm.AnalysisSpec(steady_from=10.0, bins="all"), cm.Meta(title='a "quoted" title\nline 2'))
    assert model.absorbers[0].count == 3 and model.excitation.orders == (1.0, 2.0)  # canonical types
    assert cm.load_model(cm.save_model(model, tmp_path / "m.toml")) == model
    no_torque = dataclasses.replace(model, excitation=cm.Excitation(ramp_time=2.0))
    assert cm.model_from_dict(no_torque.to_dict()) == no_torque


def test_save_refuses_what_a_file_cannot_say(tmp_path):
    model = cm.load_model(MODELS / "zeng_dmf_startup" / "startup_baseline.toml")
    assert model.rotor.engine is not None and model.rotor.governor is not None
    ungoverned = dataclasses.replace(model, rotor=dataclasses.replace(model.rotor, governor=None))
    target = tmp_path / "m.toml"
    target.write_text("previous")
    with pytest.raises(ModelError, match=r"rotor\.governor: None != IdleGovernor") as info:
        cm.save_model(ungoverned, target)
    assert str(target) in str(info.value)
    assert target.read_text() == "previous"  # nothing written
    assert [p.name for p in tmp_path.iterdir()] == ["m.toml"]


def test_path_is_not_part_of_the_model():
    a = cm.load_model(MODELS / "cirelli_morphologies" / "pm_order1.toml")
    assert dataclasses.replace(a, path="elsewhere.toml") == a
