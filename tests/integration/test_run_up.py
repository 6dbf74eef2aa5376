"""Run-ups (``[run_up]``): the mean speed driven through a range by the PD coupling of
:mod:`cpva_mbs.model.run_up`, order-tracked by :func:`cpva_mbs.analysis.run_up_orders`.

References: steady constant-speed runs of the same model (free rotor, angle-referenced
torque) at three speeds of the range; the reference speed Omega_ref(t) and the closed-form
angle lag of a critically damped PD coupling on a ramp, a / w_c^2."""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.analysis import run_up_events, run_up_orders
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model.run_up import RunUp
from cpva_mbs.core.units import RAD_S_TO_RPM
from cpva_mbs.core.xmath import NUMPY
from tests.helpers.model_edits import assert_edit_refused

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

ROOT = Path(__file__).resolve().parents[2]
RUN_UP_FILE = ROOT / "models" / "operating_range" / "pm_order1_run_up.toml"
SPEEDS = (700.0, 900.0, 1100.0)


@pytest.fixture(scope="module")
def run_up():
    """The shipped run-up: the paper's PM order-1 pair, 600 -> 1200 rpm over 25 s (~1 s)."""
    model = cm.load_model(RUN_UP_FILE)
    return model, cm.simulate(model, full_history=True, progress=False)


def _steady(model: cm.Model, speed_rpm: float) -> np.ndarray:
    """Order 1 and 2 amplitudes (rad/s^2) of a free steady run at ``speed_rpm``, tracked the
    same way over [5, 8] s (3 s after the 2 s excitation ramp)."""
    steady = replace(model, rotor=replace(model.rotor, speed_rpm=speed_rpm), run_up=None,
                     simulation=cm.SimulationSpec(end_time=8.0, step=model.simulation.step))
    tracked = run_up_orders(cm.simulate(steady, full_history=True, progress=False), (1.0, 2.0), start=5.0)
    return tracked.amplitude.mean(axis=0)


def test_slow_run_up_agrees_with_steady_runs(run_up, record_property):
    """Order 2 within 2 %: it comes from the rotor's forced response far from the coupled
    mode (response time a few revolutions, ~0.02 s), over which the amplitude changes by
    d ln A/dt x 0.02 s ~ 0.06/s x 0.02 s ~ 0.1 %; an 8-revolution window (<= 0.8 s) averages a
    change of <= 5 % whose curvature error is < 0.1 %; the coupling's damping shifts the
    rotor's order-2 response by < 1 % (2 w_c / w <= 0.05 in quadrature).

    Order 1 is the residual of an exactly tuned, undamped pendulum: ~1 % of the bare rotor's
    T/J. Its response time is the beat between the order and the amplitude-detuned pendulum
    (tens of seconds), not short against the 25 s sweep, so the residual lags the steady one
    by an amount proportional to the sweep rate (0.17 rad/s^2 at 24 rpm/s, 0.04 at 12 rpm/s).
    It is compared as attenuation, in points of T/J: within 0.5 points."""
    model, result = run_up
    tracked = run_up_orders(result, (1.0, 2.0))
    bare = model.excitation.amplitudes[0] / (model.rotor.inertia + sum(g.locked_inertia() for g in model.absorbers))
    rows = []
    for rpm in SPEEDS:
        steady = _steady(model, rpm)
        swept = np.array([tracked.at_speed(1.0, rpm), tracked.at_speed(2.0, rpm)])
        rows.append((rpm, *np.round(swept, 4), *np.round(steady, 4)))
        assert swept[1] == pytest.approx(steady[1], rel=0.02), (rpm, swept, steady)
        assert abs(swept[0] - steady[0]) / bare < 0.005, (rpm, swept, steady, bare)
    record_property("run_up_vs_steady", rows)


def test_mean_speed_follows_the_reference(run_up):
    """The mean speed over each 8-revolution window is within 0.5 rpm of Omega_ref (measured
    0.18 rpm, at the ramp's start where the reference kinks: a critically damped PD settles
    there with a speed error <= a / (e w_c) = 1.4 rpm instantaneous, averaged down over the
    window). On the ramp the angle lags theta_ref by a / w_c^2 (a: the ramp's acceleration),
    the PD's steady error on a ramp, to 2 %."""
    model, result = run_up
    tracked = run_up_orders(result, (1.0,))
    reference = model.run_up.speed(NUMPY, tracked.time) * RAD_S_TO_RPM
    assert np.abs(tracked.speed_rpm - reference).max() < 0.5
    assert tracked.speed_rpm[-1] > 1150.0 and tracked.speed_rpm[0] < 620.0
    ramp = (model.run_up.end_rpm - model.run_up.start_rpm) / RAD_S_TO_RPM / model.run_up.duration
    wc = 0.1 * min(model.excitation.orders) * model.rotor.speed
    end = result.time > model.run_up.hold + 0.5 * model.run_up.duration
    lag = model.run_up.angle(NUMPY, result.time[end]) - result.channel("rotor")[end]
    assert lag.mean() == pytest.approx(ramp / wc**2, rel=0.02)


def test_without_run_up_the_model_dict_is_unchanged_and_round_trips(tmp_path):
    model = cm.load_model(RUN_UP_FILE)
    assert model.simulation.end_time == pytest.approx(model.run_up.hold + model.run_up.duration)
    assert model.to_dict()["run_up"] == {"start_rpm": 600.0, "end_rpm": 1200.0, "duration": 25.0, "hold": 3.0}
    assert cm.load_model(cm.save_model(model, tmp_path / "m.toml")) == model
    plain = replace(model, run_up=None)
    assert "run_up" not in plain.to_dict()
    assert plain.content_hash() != model.content_hash()



BAD = [
    # (replace this, with that, field named, words in the message)
    ('reference = "angle"', 'reference = "time"', "excitation.reference", 'reference = "angle"'),
    ("duration = 25.0", "duration = -1.0", "run_up.duration", "> 0"),
    ("hold = 3.0", "hold = -3.0", "run_up.hold", ">= 0"),
    ("start_rpm = 600.0", "start_rpm = 650.0", "run_up.start_rpm", "speed_rpm"),
    ("end_rpm = 1200.0", "end_rpm = 'fast'", "run_up.end_rpm", "number"),
    ("duration = 25.0", "duration = 25.0\nrate = 3.0", "run_up.rate", "unknown"),
    ("step = 0.0005", "step = 0.0005\nend_time = 10.0", "simulation.end_time", "hold + run_up.duration"),
]


@pytest.mark.parametrize("old, new, field, words", BAD)
def test_model_file_errors_name_the_field(tmp_path, old, new, field, words):
    assert_edit_refused(RUN_UP_FILE, tmp_path, old, new, field, words)


def test_a_driveline_or_time_reference_is_refused_in_code():
    model = cm.load_model(RUN_UP_FILE)
    timed = replace(model, excitation=replace(model.excitation, reference="time"))
    with pytest.raises(ModelError) as info:
        timed.validate()
    assert info.value.field == "excitation.reference"
    with pytest.raises(ModelError):
        build_tree(timed)
    with pytest.raises(ModelError) as info:
        RunUp(600.0, 1200.0, 0.0)
    assert info.value.field == "duration"
    assert not math.isnan(RunUp(600.0, 1200.0, 1.0).end_time)


def test_cs_run_up_order1_residual_agrees_with_steady_runs():
    """The shipped CONV-CS run-up (700 -> 1500 rpm in 27 s, rolling rollers) against steady
    runs of the same model at 1000 and 1300 rpm, tracked the same way. Compared as the
    order-1 residual with / without absorbers, so the coupling's own 1/(1 + (w_c/w)^2) on the
    bare rotor (0.6 % here) cancels. The residual is ~5 % of T/J: a beat of the undamped start
    transient of ~0.1 % of T/J (the PM case above) is 2 % of it, and over an 8-revolution
    window the sweep moves 14-21 rpm, along which the steady residual changes by <= 0.07 %/rpm
    (1.4 % per window, first order cancelling in the window's mean): within 2 %."""
    model = cm.load_model(ROOT / "models" / "operating_range" / "cs_conv_order1_run_up.toml")
    result = cm.simulate(model, full_history=True, progress=False)
    baseline = cm.simulate_baseline(model, full_history=True, cache=False)
    tracked = run_up_orders(result, (1.0,), baseline=baseline)
    for rpm in (1000.0, 1300.0):
        steady = replace(model, rotor=replace(model.rotor, speed_rpm=rpm), run_up=None,
                         simulation=cm.SimulationSpec(end_time=10.0, step=model.simulation.step))
        with_ = run_up_orders(cm.simulate(steady, full_history=True, progress=False), (1.0,), start=5.0)
        without = run_up_orders(cm.simulate_baseline(steady, full_history=True, cache=False), (1.0,), start=5.0)
        steady_residual = with_.amplitude.mean() / without.amplitude.mean()
        swept_residual = tracked.at_speed(1.0, rpm) / tracked.baseline.at_speed(1.0, rpm)
        assert swept_residual == pytest.approx(steady_residual, rel=0.02), (rpm, swept_residual, steady_residual)
    # inside the slots all the way (docs/results.md: no events), and step-converged: half the
    # step moves the tracked order 1 by < 1 % of its largest value (the model file's claim)
    limit = model.absorbers[0].swing_limit()
    assert tracked.swing_max.max() < limit and run_up_events(tracked, result) == []
    half = replace(model, simulation=replace(model.simulation, step=0.5 * model.simulation.step))
    fine = run_up_orders(cm.simulate(half, full_history=True, progress=False), (1.0,))
    assert len(fine.speed_rpm) == len(tracked.speed_rpm)
    change = np.abs(fine.order(1.0) - tracked.order(1.0)).max() / tracked.order(1.0).max()
    assert change < 0.01, change
