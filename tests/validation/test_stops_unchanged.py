"""A model without stops runs as before, and stops out of reach change no bit.

* The shipped order-1 point-mass model (models/cirelli_morphologies/pm_order1.toml), cut to
  3 s, against the same model with stops at +-170 deg that its ~0.1 rad swing never reaches:
  the stop kernel returns an exact 0 out of contact, so every sample and %Att are equal to the
  last bit. The model without stops adds no kernel, signal or check (tests/unit/components/
  morphologies/test_stops_groups.py) and keeps its table, so its cache key and step are those
  of the file as shipped.
* Its %Att over the paper's 40 s against the regression record made before stops existed
  (tests/regression/cirelli_point_mass.toml, 94.7026 % at 0.005 points).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.run.stepping import default_step
from tests.conftest import MODELS
from tests.regression import load

pytestmark = pytest.mark.exudyn

SHIPPED = MODELS / "cirelli_morphologies" / "pm_order1.toml"


def _short(model, end_time: float = 3.0):
    return dataclasses.replace(model.with_end_time(end_time), analysis=dataclasses.replace(model.analysis,
                                                                                           steady_from=1.0))


def test_stops_out_of_reach_change_no_bit():
    plain = cm.load_model(SHIPPED)
    assert "stops" not in plain.absorbers[0].to_dict()
    stopped = dataclasses.replace(plain, absorbers=(cm.model_from_dict({
        "meta": {"title": "x"}, "rotor": {"type": "rigid", "inertia": 0.06, "speed_rpm": 875.0},
        "absorbers": [{**plain.absorbers[0].to_dict(), "stops": {"angles_deg": [-170.0, 170.0]}}]}).absorbers[0],))
    step = default_step(plain)
    # 2 pi / (91.63 rad/s x order 1) / 24 steps = 2.86e-3 s, rounded down to 2.5e-3 s: the swing's
    # step, untouched by a group without stops (a group with stops bounds it by its strike's)
    assert step == 2.5e-3
    assert default_step(stopped) < 2e-5
    a = cm.simulate(_short(plain), step=step, progress=False)
    b = cm.simulate(_short(stopped), step=step, progress=False)
    assert np.array_equal(a.swing, b.swing) and np.array_equal(a.rotor_angle, b.rotor_angle)
    assert not np.any(b.extra["point_mass[0].0.stop.cap_force"])
    base = cm.simulate_baseline(_short(plain), step=step, progress=False)
    att_a = cm.attenuation(a, base).percent
    att_b = cm.attenuation(b, base).percent
    assert att_a == att_b and np.isfinite(att_a)


def test_shipped_point_mass_keeps_its_record():
    model = cm.load_model(SHIPPED)
    att = cm.attenuation(cm.simulate(model, progress=False), cm.simulate_baseline(model, progress=False))
    load("cirelli_point_mass").check("pm_order1.attenuation_percent", att.percent)
