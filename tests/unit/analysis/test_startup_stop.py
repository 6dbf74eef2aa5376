"""The start-up analysis's engine stop: the phases with a key-off as data, the stop's metrics on
a built crank-angle history whose pulses, rock-back and rest are known in closed form, and the
bad phase bounds refused before a run."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.analysis.startup import REST_SPEED_RPM, Phases, startup_phases, stop_metrics
from cpva_mbs.cli import main as cli_main
from cpva_mbs.core.errors import ModelError
from tests.conftest import MODELS

STOP_MODEL = MODELS / "zeng_dmf_startup" / "startup_stop_baseline.toml"
RPM = math.pi / 30.0


def test_phases_with_a_key_off():
    phases = Phases(0.4, 3.0, 7.5, detected=False)
    assert phases.as_list() == [("start", 0.0, 3.0), ("idle", 3.0, 7.5)]
    stopping = phases.with_key_off(5.0)
    assert stopping.key_off == 5.0 and stopping.c_end == 5.0
    assert stopping.bounds("C") == (3.0, 5.0) and stopping.bounds("stop") == (5.0, 7.5)
    assert stopping.as_list() == [("start", 0.0, 3.0), ("idle", 3.0, 5.0), ("stop", 5.0, 7.5)]
    assert phases.with_key_off(7.5) == phases and phases.with_key_off(None) == phases  # no stop in the run
    with pytest.raises(KeyError):
        phases.bounds("stop")
    with pytest.raises(ValueError, match="c_start < key_off < end"):
        phases.with_key_off(2.0)


def _result(time, key_off, bounds):
    """What :func:`startup_phases` reads of a result: its time, and its model's key-off and
    ``[analysis] phases``."""
    model = SimpleNamespace(rotor=SimpleNamespace(key_off=lambda: key_off), analysis=SimpleNamespace(phases=bounds))
    return SimpleNamespace(time=np.asarray(time), model=model, meta={}, extra={})


def test_startup_phases_of_a_result():
    time = np.linspace(0.0, 7.5, 76)
    assert startup_phases(_result(time, 5.0, (0.4, 3.0))) == [("start", 0.0, 3.0), ("idle", 3.0, 5.0),
                                                             ("stop", 5.0, 7.5)]
    assert startup_phases(_result(time, None, (0.4, 3.0))) == [("start", 0.0, 3.0), ("idle", 3.0, 7.5)]
    assert startup_phases(_result(time[:51], 5.0, (0.4, 3.0))) == [("start", 0.0, 3.0), ("idle", 3.0, 5.0)]
    given = Phases(0.5, 2.5, 7.5, detected=False)
    assert startup_phases(_result(time, 5.0, (0.4, 3.0)), given)[:2] == [("start", 0.0, 2.5), ("idle", 2.5, 5.0)]


def test_stop_metrics_on_a_built_run_down():
    """A crank decelerating uniformly from 0.2 rad to rest at 3.3 pi (t = T), swinging back by
    B and forward again over P (theta = 3.3 pi - B (1 - cos(2 pi s / P)) / 2), then at rest: it
    passes the TDCs at pi, 2 pi and 3 pi (3 pulses, four cylinders: one every pi), rocks back B,
    rests 0.3 pi after a TDC, and its speed last exceeds the rest speed w_r at
    s = P (1 - asin(c) / (2 pi)), c = w_r P / (pi B)."""
    dt, T, P, B = 1e-4, 0.8, 0.5, math.radians(40.0)
    t = np.arange(0.0, 2.0 + dt / 2, dt)
    top = 3.3 * math.pi
    start = 0.2
    angle, speed = np.empty_like(t), np.empty_like(t)
    run = t <= T
    angle[run] = start + (top - start) * (1.0 - (1.0 - t[run] / T) ** 2)
    speed[run] = 2.0 * (top - start) * (1.0 - t[run] / T) / T
    s = t[~run] - T
    swing = s <= P
    angle[~run] = np.where(swing, top - 0.5 * B * (1.0 - np.cos(2.0 * math.pi * s / P)), top)
    speed[~run] = np.where(swing, -B * math.pi / P * np.sin(2.0 * math.pi * s / P), 0.0)
    dmf = 0.05 * np.sin(7.0 * t)
    m = stop_metrics(t, angle, speed, 0.9 * speed, dmf, 0.0, cylinders=4)
    assert m.compression_pulses == 3
    assert m.rocks_back and m.rock_back_deg == pytest.approx(40.0, abs=1e-4)
    assert m.rest_angle_deg == pytest.approx(0.3 * 180.0, abs=1e-9)
    c = REST_SPEED_RPM * RPM * P / (math.pi * B)
    assert m.time_to_rest_s == pytest.approx(T + P * (1.0 - math.asin(c) / (2.0 * math.pi)), abs=2 * dt)
    assert m.max_dmf_angle == pytest.approx(np.abs(dmf).max())
    assert all(math.isfinite(v) and v > 0 for v in m.speed_fluctuation_rpm)  # 1.5 forward revolutions
    # from a key-off at 1.0 s on, 0.2 s into the swing back: no TDC left, the rest of the swing
    # back from there, B (1 + cos(2 pi 0.2 / P)) / 2
    later = stop_metrics(t, angle, speed, speed, dmf, 1.0)
    rest_of_swing = math.degrees(0.5 * B * (1.0 + math.cos(2.0 * math.pi * 0.2 / P)))
    assert later.compression_pulses == 0 and later.rock_back_deg == pytest.approx(rest_of_swing, abs=1e-4)
    assert math.isnan(later.speed_fluctuation_rpm[0])  # less than one forward revolution
    # a run that ends still moving has no time to rest
    early = t <= 0.6  # still at (top - start) / (2 T) = 6.4 rad/s (61 rpm)
    moving = stop_metrics(t[early], angle[early], speed[early], speed[early], dmf[early], 0.0)
    assert math.isnan(moving.time_to_rest_s) and not moving.rocks_back and moving.rock_back_deg == 0.0
    with pytest.raises(ValueError, match="fewer than two samples"):
        stop_metrics(t, angle, speed, speed, dmf, 5.0)


def test_phase_c_after_the_key_off_is_refused_before_the_run(tmp_path, capsys):
    from cpva_mbs.workflows.startup import simulate_startup

    assert cli_main(["startup", str(STOP_MODEL), "--phases", "0.4:5.5", "--out", str(tmp_path / "o"),
                     "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "--phases: phase C starts at 5.5 s, not before the key-off (rotor.stop.key_off_time = 5 s)" in err
    assert not (tmp_path / "o").exists()
    path = tmp_path / "late_c.toml"
    path.write_text(STOP_MODEL.read_text().replace("phases = [0.4, 3.0]", "phases = [0.4, 6.0]"))
    with pytest.raises(ModelError) as info:
        simulate_startup(cm.load_model(path), progress=False)
    assert info.value.field == "analysis.phases" and str(path) in str(info.value)
    assert "not before the key-off" in str(info.value)
