"""``Result.to_pandas()``: the result's own arrays in a DataFrame indexed by time; pandas is
optional and its absence is named with the install command."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm

MODELS = Path(__file__).resolve().parents[3] / "models"


@pytest.fixture(scope="module")
def cs_run():
    """A short full-history run of the paper's convergent CS order-1 model (rollers: diagnostics)."""
    return cm.simulate(cm.load_model(MODELS / "cirelli_morphologies" / "cs_conv_order1.toml"), end_time=0.3,
                       progress=False)


@pytest.mark.exudyn  # simulates with Exudyn
@pytest.mark.requires("pandas")
def test_full_result_columns_are_its_arrays(cs_run):
    frame = cs_run.to_pandas()
    assert frame.index.name == "time_s"
    np.testing.assert_array_equal(frame.index.to_numpy(), cs_run.time)
    np.testing.assert_array_equal(frame["rotor_angle_rad"].to_numpy(), cs_run.rotor_angle)
    np.testing.assert_array_equal(frame["rotor_speed_rad_s"].to_numpy(), cs_run.rotor_speed)
    np.testing.assert_array_equal(frame["rotor_acceleration_rad_s2"].to_numpy(), cs_run.rotor_acceleration)
    labels = cs_run.pendulum_labels
    assert labels
    for k, label in enumerate(labels):
        np.testing.assert_array_equal(frame[f"{label}.swing_rad"].to_numpy(), cs_run.swing[:, k])
        np.testing.assert_array_equal(frame[f"{label}.swing_rate_rad_s"].to_numpy(), cs_run.swing_rate[:, k])
    assert cs_run.extra and cs_run.extra_time is None
    for name, values in cs_run.extra.items():
        np.testing.assert_array_equal(frame[name].to_numpy(), values)
    assert frame.shape == (len(cs_run.time), 3 + 2 * len(labels) + len(cs_run.extra))


@pytest.mark.exudyn  # simulates with Exudyn
@pytest.mark.requires("pandas")
def test_the_frame_is_a_copy(cs_run):
    frame = cs_run.to_pandas()
    before = cs_run.rotor_speed.copy()
    frame["rotor_speed_rad_s"] *= 2.0
    first = next(iter(cs_run.extra))
    kept = cs_run.extra[first].copy()
    frame[first] += 1.0
    np.testing.assert_array_equal(cs_run.rotor_speed, before)
    np.testing.assert_array_equal(cs_run.extra[first], kept)


@pytest.mark.exudyn  # simulates with Exudyn
@pytest.mark.requires("pandas")
def test_compact_result_has_what_it_stores(cs_run):
    small = cs_run.compact()
    assert small.is_compact and small.extra_time is not None
    frame = small.to_pandas()
    np.testing.assert_array_equal(frame.index.to_numpy(), small.time)
    np.testing.assert_array_equal(frame["rotor_acceleration_rad_s2"].to_numpy(), small.rotor_acceleration)
    expected = ["rotor_angle_rad", "rotor_speed_rad_s", "rotor_acceleration_rad_s2"]
    expected += [f"{label}.swing_rad" for label in small.pendulum_labels]  # no rates, no diagnostics (own axis)
    assert list(frame.columns) == expected
    for k, label in enumerate(small.pendulum_labels):
        np.testing.assert_array_equal(frame[f"{label}.swing_rad"].to_numpy(), small.swing[:, k])


@pytest.mark.exudyn  # simulates with Exudyn
def test_without_pandas_the_error_names_the_install(cs_run, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas raises ImportError
    with pytest.raises(ImportError, match=r"Result\.to_pandas\(\) needs pandas.*pip install pandas"):
        cs_run.to_pandas()
