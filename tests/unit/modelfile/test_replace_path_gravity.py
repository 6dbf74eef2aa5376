"""Field paths into ``[gravity]``: a study's "with and without gravity" sweep.

Reference: the model read from the file content with the ``[gravity]`` table written out
(``model.to_dict()`` plus the table, read by :func:`cpva_mbs.model_from_dict`), and the model
file's defaults for the fields the path does not set (9.80665 m/s^2, -90 deg).
"""
from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.modelfile import replace_path, replace_paths
from cpva_mbs.modelfile.paths import read_path

MODEL = Path(__file__).resolve().parents[3] / "models" / "cirelli_morphologies" / "pm_order1.toml"


@pytest.fixture(scope="module")
def weightless():
    model = cm.load_model(MODEL)
    assert model.gravity is None
    return model


def _with_table(model, table):
    data = copy.deepcopy(model.to_dict())
    data["gravity"] = table
    return cm.model_from_dict(data)


@pytest.mark.parametrize("path, value, table", [
    ("gravity.acceleration", 0.0, {"acceleration": 0.0, "direction_deg": -90.0}),
    ("gravity.acceleration", 9.80665, {"acceleration": 9.80665, "direction_deg": -90.0}),
    ("gravity.acceleration", 3, {"acceleration": 3.0, "direction_deg": -90.0}),  # a TOML integer
    ("gravity.direction_deg", 30.0, {"acceleration": 9.80665, "direction_deg": 30.0}),
    ("gravity", {"acceleration": 1.62}, {"acceleration": 1.62, "direction_deg": -90.0}),
])
def test_a_path_into_a_missing_gravity_table_creates_it_with_the_defaults(weightless, path, value, table):
    got = replace_path(weightless, path, value)
    assert got.to_dict() == _with_table(weightless, table).to_dict()
    assert got.gravity.to_dict() == table
    assert weightless.gravity is None  # the model itself is unchanged
    assert got.rotor is weightless.rotor and got.excitation is weightless.excitation


def test_a_path_into_an_existing_gravity_table_changes_only_that_field(weightless):
    model = _with_table(weightless, {"acceleration": 5.0, "direction_deg": 45.0})
    got = replace_path(model, "gravity.direction_deg", 180.0)
    assert got.gravity.to_dict() == {"acceleration": 5.0, "direction_deg": 180.0}
    assert got.gravity.vector == (-5.0, 0.0)
    assert read_path(got, "gravity.direction_deg") == 180.0
    assert read_path(got, "gravity.acceleration") == 5.0


def test_a_with_and_without_gravity_sweep(weightless):
    cases = [replace_paths(weightless, {"gravity.acceleration": g, "rotor.speed_rpm": 300.0}) for g in (0.0, 9.80665)]
    assert [c.gravity.vector for c in cases] == [(0.0, 0.0), (0.0, -9.80665)]


@pytest.mark.parametrize("path, value, message", [
    ("gravity.acceleration", -1.0, "gravity.acceleration: expected a number >= 0 m/s^2, got -1.0"),
    ("gravity.direction_deg", "down", "gravity.direction_deg: expected a number deg, got 'down' (str)"),
    ("gravity.g", 9.81, "gravity.g: unknown field (known fields here: acceleration, direction_deg)"),
    ("gravity", 9.81, "gravity: expected a table (dict) or a Gravity, got 9.81 (float)"),
])
def test_bad_gravity_values_name_the_field(weightless, path, value, message):
    with pytest.raises(ModelError) as info:
        replace_path(weightless, path, value)
    assert str(info.value) == message


def test_reading_gravity_of_a_weightless_model_is_refused(weightless):
    with pytest.raises(ModelError) as info:
        read_path(weightless, "gravity.acceleration")
    assert str(info.value) == ("gravity.acceleration: the model has no [gravity] (it is weightless): "
                               "no value to read there")


def test_an_unknown_table_lists_gravity(weightless):
    with pytest.raises(ModelError) as info:
        replace_path(weightless, "gravitation.acceleration", 1.0)
    assert "gravity" in str(info.value).split("it has: ")[1]


@pytest.mark.exudyn
def test_zero_acceleration_runs_as_the_weightless_model(weightless):
    """The "without" case of the sweep: an acceleration of 0 gives the weightless run's
    history to the last float; standard gravity does not (the order-1 pair is resonant with
    its weight: ~0.26 rad in 0.2 s against the excitation's 3e-4 rad)."""
    base = replace_paths(weightless, {"simulation.end_time": 0.2, "analysis.steady_from": 0.0})
    cases = [base] + [replace_path(base, "gravity.acceleration", g) for g in (0.0, 9.80665)]
    plain, zero, heavy = (cm.simulate(m, progress=False) for m in cases)
    assert np.array_equal(plain.swing, zero.swing) and np.array_equal(plain.rotor_speed, zero.rotor_speed)
    assert np.max(np.abs(heavy.swing - plain.swing)) > 100 * np.max(np.abs(plain.swing))
    assert math.isfinite(float(np.max(np.abs(heavy.swing))))


def test_gravity_is_exported_by_the_package_and_the_model_package():
    import cpva_mbs.model
    from cpva_mbs.model.gravity import Gravity

    assert cm.Gravity is Gravity and cpva_mbs.model.Gravity is Gravity
    assert "Gravity" in cm.__all__ and "Gravity" in cpva_mbs.model.__all__
    assert cm.Model(cm.load_model(MODEL).rotor, cm.load_model(MODEL).excitation,
                    gravity=cm.Gravity(acceleration=1.0)).gravity.vector == (0.0, -1.0)
