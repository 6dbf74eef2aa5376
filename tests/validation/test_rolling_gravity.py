"""The rolling roller models with gravity: the recovered contact forces carry the weight, and
contact_model = "auto" keeps rolling where the contact-event model (whose kernels carry the
weight in their own equations) shows the rollers rolling.

References:

* at rest (carrier held by 1e6 kg m^2 at 1e-6 rpm), one pendulum hanging in its central pose
  (pendulum frame +y down): by symmetry each roller carries half the weight along its
  slot-path normal, ``N = M g / (2 n_y)`` with ``n_y`` the normal's component along the radial
  line at the exact four-bar pose (roller_slot), ``N = M g / 2`` on the path's vertex
  (roller_path, normal along the radial line); ``M = m_G + 2 m_r``;
* at 300 rpm (the centrifugal field ~10 g at the pendula), 8 pendula, a small order-8
  excitation, 40 ms: the event model (its own kernels, contact compliance and creep) runs with
  every roller rolling and pressed; the rolling model's recovered normal forces agree with its
  forces on average over 10-40 ms within 0.02 N per roller (measured <= 0.003 N; the event
  model's contact mode rings at ~2 kHz from the start, ~2 N, which averages to ~0.005 N over
  the window). A recovery without the weight is off by 0.1-5 N there (the weight's share of
  ~1.8 N per roller, by the pendulum's angle) and makes a CS roller "lift off" at 25 ms.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.contact.states import ROLLING
from cpva_mbs.design.trapezoidal.kinematics import pose

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

ROOT = Path(__file__).resolve().parents[2]
SLOT_MODEL = ROOT / "models" / "contact_events" / "slip.toml"
PATH_MODEL = ROOT / "models" / "robust_design" / "rp_circle_order1.toml"
G = 9.80665  # m/s^2


def _model(path, contact_model, *, speed_rpm, count, end_time, step=None, inertia=None, offset_deg=0.0,
           amplitude=0.0):
    d = cm.load_model(path).to_dict()
    d["rotor"]["speed_rpm"] = speed_rpm
    if inertia is not None:
        d["rotor"]["inertia"] = inertia
    orders = [8.0] if amplitude else []
    d["excitation"] = {"orders": orders, "amplitudes": [amplitude] * len(orders), "phases": [0.0] * len(orders),
                       "ramp_time": 0.0}
    d["absorbers"][0].update(count=count, contact_model=contact_model, angle_offset_deg=offset_deg)
    d["gravity"] = {"acceleration": G, "direction_deg": -90.0}
    d["simulation"] = {"end_time": end_time} | ({"step": step} if step else {})
    d["analysis"]["steady_from"] = 0.0
    return cm.model_from_dict(d)


def _at_rest(path):
    model = _model(path, "auto", speed_rpm=1e-6, count=1, end_time=0.02, step=5e-4, inertia=1e6, offset_deg=180.0)
    run = cm.simulate(model, progress=False)
    assert run.ok, run.meta["message"]
    assert run.meta["contact_models"] == ["rolling"] and run.meta["handovers"] == []
    return model.absorbers[0], run


def test_roller_slot_at_rest_rollers_carry_the_weight():
    group, run = _at_rest(SLOT_MODEL)
    geo = group.geometry
    a0 = np.array([-geo.half_chord, geo.chord_distance])
    central = pose(geo, 0.0)
    n_y = (central.A[1] - a0[1]) / geo.link_length
    expected = (geo.mass + 2 * group.roller_mass) * G / (2 * n_y)
    for roller in "AB":
        force = run.extra[f"roller_slot[0].0.{roller}.normal_force"]
        assert force == pytest.approx(np.full_like(force, expected), rel=1e-6), roller
    assert np.max(np.abs(run.swing)) < 1e-9  # it stays in its equilibrium


def test_roller_path_at_rest_rollers_carry_the_weight():
    group, run = _at_rest(PATH_MODEL)
    expected = group.moving_mass * G / 2
    for roller in "AB":
        force = run.extra[f"roller_path[0].0.{roller}.normal_force"]
        assert force == pytest.approx(np.full_like(force, expected), rel=1e-6), roller


@pytest.mark.parametrize("path, label", [(SLOT_MODEL, "roller_slot[0]"), (PATH_MODEL, "roller_path[0]")])
def test_auto_keeps_rolling_where_the_event_model_rolls(path, label):
    kw = dict(speed_rpm=300.0, count=8, end_time=0.04, amplitude=0.1)
    rolling = cm.simulate(_model(path, "auto", **kw), progress=False)
    events = cm.simulate(_model(path, "events", **kw), progress=False)
    assert rolling.ok and events.ok
    assert rolling.meta["handovers"] == [] and rolling.meta["contact_models"] == ["rolling"]
    te, tr = events.diagnostics_time, rolling.diagnostics_time
    window = te >= 0.01
    assert tr[-1] == pytest.approx(0.04)
    for k in range(8):
        for roller in "AB":
            key = f"{label}.{k}.{roller}"
            assert np.all(events.extra[f"{key}.contact_state"] == ROLLING), key
            assert np.min(events.extra[f"{key}.normal_force"]) > 1.0, key
            assert np.min(rolling.extra[f"{key}.normal_force"]) > 1.0, key
            recovered = np.interp(te, tr, rolling.extra[f"{key}.normal_force"])
            difference = float(np.mean(recovered[window] - events.extra[f"{key}.normal_force"][window]))
            assert abs(difference) < 0.02, (key, difference)
