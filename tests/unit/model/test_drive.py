"""``[drive]``: a mean drive torque and a speed-proportional load (cpva_mbs.model.drive).

References: the balance speed load T / c and the cubic ramp 3z^2 - 2z^3 written out here; the
generalised forces of a torque on a DMF secondary by virtual work (its absolute angle is
primary + twist, so a torque on it acts on both coordinates); the model file reader and
replace_path's definition (set the field in the file's dict and read it again)."""
from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model.drive import Drive, ramp_factor
from cpva_mbs.model.spec import first_difference
from cpva_mbs.core.xmath import NUMPY
from tests.helpers.model_edits import assert_edit_refused

MODELS = Path(__file__).resolve().parents[3] / "models"
PM = MODELS / "cirelli_morphologies" / "pm_order1.toml"
RUN_UP = MODELS / "operating_range" / "pm_order1_run_up.toml"
DMF = MODELS / "mall_dmf_cpva" / "seed_dmf_cpva.toml"
DRIVELINE = MODELS / "zeng_dmf_startup" / "startup_baseline.toml"
DRIVE_TABLE = "\n[drive]\nmean_torque = 20.0   # N m\ndrag = 0.2           # N m s/rad\n"


def _with_drive(path: Path, tmp_path: Path, table: str = DRIVE_TABLE) -> Path:
    """A copy of the shipped ``path`` with a ``[drive]`` table appended."""
    out = tmp_path / f"{path.stem}_drive.toml"
    out.write_text(path.read_text() + table)
    return out


# -- the class -------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, field, words", [
    ({"drag": -0.1}, "drag", "expected a number >= 0 N m s/rad, got -0.1"),
    ({"drag": math.inf}, "drag", "expected a finite number N m s/rad"),
    ({"drag": "0.2"}, "drag", "expected a number N m s/rad"),
    ({"mean_torque": math.nan}, "mean_torque", "expected a finite number N m"),
    ({"mean_torque": True}, "mean_torque", "expected a number N m"),
])
def test_drive_refuses_bad_values_naming_the_field(kwargs, field, words):
    with pytest.raises(ModelError) as info:
        Drive(**kwargs)
    assert info.value.field == field and words in info.value.reason, (info.value.field, info.value.reason)


def test_drive_holds_floats_and_a_negative_torque_brakes():
    drive = Drive(mean_torque=-5, drag=1)
    assert isinstance(drive.mean_torque, float) and isinstance(drive.drag, float)
    assert drive.balance_speed() == -5.0


def test_balance_speed_and_time_constant():
    drive = Drive(mean_torque=20.0, drag=0.2)
    # load * T / c: at half load the balance speed halves (the mean torque scales with the load)
    assert drive.balance_speed() == pytest.approx(100.0, rel=1e-15)
    assert drive.balance_speed(0.5) == pytest.approx(50.0, rel=1e-15)
    assert drive.time_constant(0.06) == pytest.approx(0.3, rel=1e-15)  # J / c
    # no drag: no balance, the net torque's sign says where the speed runs off; none at all: any speed
    assert Drive(mean_torque=3.0).balance_speed() == math.inf
    assert Drive(mean_torque=-3.0).balance_speed() == -math.inf
    assert math.isnan(Drive().balance_speed())
    assert Drive(mean_torque=3.0).time_constant(0.06) == math.inf


def test_kernels_ramp_in_with_the_excitations_cubic_step():
    drive = Drive(mean_torque=20.0, drag=0.2)
    t = np.linspace(-0.5, 3.0, 36)
    z = np.clip(t / 2.0, 0.0, 1.0)
    ramp = z * z * (3.0 - 2.0 * z)  # docs/theory.md §5
    np.testing.assert_allclose(ramp_factor(NUMPY, t, 2.0), ramp, rtol=0, atol=1e-15)
    np.testing.assert_allclose(drive.torque(NUMPY, t, 2.0, 0.5), 0.5 * 20.0 * ramp, rtol=0, atol=1e-13)
    rate = 80.0 + t
    np.testing.assert_allclose(drive.drag_torque(NUMPY, t, rate, 2.0), -0.2 * rate * ramp, rtol=0, atol=1e-13)
    # without a ramp both act in full from t = 0
    assert drive.torque(NUMPY, 0.0, 0.0, 1.0) == 20.0
    assert drive.drag_torque(NUMPY, 0.0, 50.0, 0.0) == -10.0


# -- in a model ------------------------------------------------------------------------------
def _dmf_model(drive: Drive | None, load: float = 1.0) -> cm.Model:
    rotor = cm.DMFRotor(primary_inertia=0.2, secondary_inertia=0.08, speed_rpm=900.0,
                        arc_spring=cm.ArcSpring((300.0,), damping=0.5))
    return cm.Model(rotor, cm.Excitation(orders=(), amplitudes=(), ramp_time=2.0, load=load), drive=drive)


def test_drive_forces_on_a_dmf_follow_from_virtual_work():
    """Drive T_d on the primary (coordinate q0 = theta_1), load -c theta_2' on the secondary
    (theta_2 = q0 + q1): the virtual work T_d dq0 - c theta_2' (dq0 + dq1) gives
    Q0 = T_d - c theta_2', Q1 = -c theta_2' (times the ramp, and T_d = load x mean_torque)."""
    drive = Drive(mean_torque=20.0, drag=0.2)
    with_drive, without = build_tree(_dmf_model(drive, load=0.7)), build_tree(_dmf_model(None))
    q, q_t = [0.3, 0.02], [95.0, -1.5]
    for t in (0.0, 0.5, 1.0, 2.5):
        z = min(t / 2.0, 1.0)
        ramp = z * z * (3.0 - 2.0 * z)
        rate_2 = q_t[0] + q_t[1]
        expected = np.array([ramp * (0.7 * 20.0 - 0.2 * rate_2), -ramp * 0.2 * rate_2])
        got = (np.array(with_drive.generalised_forces(NUMPY, t, q, q_t))
               - np.array(without.generalised_forces(NUMPY, t, q, q_t)))
        np.testing.assert_allclose(got, expected, rtol=1e-14, atol=1e-14, err_msg=f"t = {t}")


def test_drive_forces_on_a_rigid_rotor_with_absorbers_act_on_the_rotor_only():
    model = cm.load_model(PM)
    tree, plain = build_tree(replace(model, drive=Drive(20.0, 0.2))), build_tree(model)
    q, q_t = [0.1] * tree.size, [91.0] + [0.5] * (tree.size - 1)
    t = 7.0  # after the 5 s ramp
    got = np.array(tree.generalised_forces(NUMPY, t, q, q_t)) - np.array(plain.generalised_forces(NUMPY, t, q, q_t))
    expected = np.zeros(tree.size)
    expected[0] = 20.0 - 0.2 * 91.0
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=1e-13)


def test_a_driveline_refuses_a_drive_and_a_run_up_takes_one(tmp_path):
    driveline = cm.load_model(DRIVELINE)
    with pytest.raises(ModelError) as info:
        replace(driveline, drive=Drive(20.0, 0.2)).validate()
    assert info.value.field == "drive" and "own engine" in info.value.reason, info.value
    with pytest.raises(ModelError) as info:
        build_tree(replace(driveline, drive=Drive(20.0, 0.2)))
    assert info.value.field == "drive", info.value
    with pytest.raises(ModelError) as info:
        cm.load_model(_with_drive(DRIVELINE, tmp_path))
    assert info.value.field == "drive" and str(tmp_path) in str(info.value), str(info.value)
    # a run-up with a drive: the coupling carries the difference
    run_up = cm.load_model(_with_drive(RUN_UP, tmp_path))
    assert run_up.drive == Drive(20.0, 0.2) and run_up.run_up is not None
    with pytest.raises(ModelError) as info:
        cm.Model(cm.RigidRotor(inertia=0.06, speed_rpm=875.0), drive={"drag": 0.2})
    assert info.value.field == "drive", info.value


@pytest.mark.parametrize("old, new, field, words", [
    ("drag = 0.2", "drag = -0.2", "drive.drag", "expected a number >= 0 N m s/rad, got -0.2"),
    ("drag = 0.2", "drag = nan", "drive.drag", "finite"),
    ("mean_torque = 20.0", 'mean_torque = "20"', "drive.mean_torque", "expected a number N m"),
    ("drag = 0.2", "dragg = 0.2", "drive.dragg", "unknown field"),
    ("drag = 0.2", "drag = 0.2\nspeed_rpm = 875.0", "drive.speed_rpm", "unknown field"),
])
def test_model_file_errors_name_the_file_and_field(tmp_path, old, new, field, words):
    error = assert_edit_refused(_with_drive(PM, tmp_path), tmp_path, old, new, field, words)
    assert str(tmp_path / "bad.toml") in str(error), str(error)


def test_an_empty_drive_table_is_the_defaults(tmp_path):
    model = cm.load_model(_with_drive(PM, tmp_path, "\n[drive]\n"))
    assert model.drive == Drive(0.0, 0.0)
    assert model.content_hash() != cm.load_model(PM).content_hash()  # present, even if it does nothing


@pytest.mark.parametrize("path", [PM, DMF, RUN_UP], ids=lambda p: p.stem)
def test_drive_round_trips_through_dict_and_file(path, tmp_path):
    model = cm.load_model(_with_drive(path, tmp_path))
    assert model.drive == Drive(20.0, 0.2)
    data = model.to_dict()
    assert data["drive"] == {"mean_torque": 20.0, "drag": 0.2}
    back = cm.model_from_dict(data)
    assert first_difference(model, back) is None and back == model
    again = cm.load_model(cm.save_model(model, tmp_path / "saved.toml"))
    assert again == model and tomllib.loads((tmp_path / "saved.toml").read_text())["drive"] == data["drive"]
    plain = cm.load_model(path)
    assert "drive" not in plain.to_dict(), "a model without [drive] writes none (its hash stays as it was)"
    assert plain.content_hash() != model.content_hash()
    assert replace(model, drive=None) == plain and replace(model, drive=None).content_hash() == plain.content_hash()


def test_positional_construction_is_unchanged():
    """``drive`` is the last field: the loader's (and older code's) positional call still
    puts every part where it was."""
    model = cm.load_model(RUN_UP)
    args = (model.rotor, model.excitation, model.absorbers, model.simulation, model.analysis, model.meta,
            model.path, model.run_up)
    assert cm.Model(*args) == model and cm.Model(*args).drive is None
    assert cm.Model(*args, Drive(1.0, 0.1)).drive == Drive(1.0, 0.1)


def _via_dict(model, path, value):
    """replace_path's definition: set the field in the model's file content and read it again."""
    data = copy.deepcopy(model.to_dict())
    *tables, last = path.split(".")
    node = data
    for key in tables:
        node = node.setdefault(key, {})
    node[last] = value
    return cm.model_from_dict(data)


def test_replace_path_sets_drive_fields(tmp_path):
    model = cm.load_model(_with_drive(PM, tmp_path))
    varied = cm.replace_path(model, "drive.drag", 0.3)
    assert varied.drive == Drive(20.0, 0.3) and varied == _via_dict(model, "drive.drag", 0.3)
    assert varied.absorbers is model.absorbers  # the other tables stay the same objects
    assert cm.replace_path(model, "drive.mean_torque", -4) == _via_dict(model, "drive.mean_torque", -4)
    assert cm.replace_path(model, "drive", {"drag": 0.1}).drive == Drive(0.0, 0.1)
    assert cm.replace_path(model, "drive", Drive(1.0, 0.5)).drive == Drive(1.0, 0.5)
    # a model without [drive] gets one with the defaults and the field set, as a file would
    plain = cm.load_model(PM)
    added = cm.replace_path(plain, "drive.drag", 0.3)
    assert added.drive == Drive(0.0, 0.3) and added == _via_dict(plain, "drive.drag", 0.3)


@pytest.mark.parametrize("field, value, where, words", [
    ("drive.drag", -1.0, "drive.drag", ">= 0"),
    ("drive.mean_torque", "strong", "drive.mean_torque", "expected a number N m"),
    ("drive.dragg", 1.0, "drive.dragg", "unknown field; did you mean 'drag'"),
])
def test_replace_path_refuses_bad_drive_values(field, value, where, words):
    model = cm.load_model(PM)
    with pytest.raises(ModelError) as info:
        cm.replace_path(model, field, value)
    assert info.value.field == where and words in info.value.reason, (info.value.field, info.value.reason)


def test_replace_path_refuses_a_drive_on_a_driveline():
    with pytest.raises(ModelError) as info:
        cm.replace_path(cm.load_model(DRIVELINE), "drive.drag", 0.3)
    assert info.value.field == "drive" and "driveline" in info.value.reason, (info.value.field, info.value.reason)
