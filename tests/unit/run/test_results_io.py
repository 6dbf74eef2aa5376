"""Result files: save/reload round trip, atomic writes (with the umask's permissions),
failure keeps the partial result; compact results on synthetic histories."""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.analysis.contact import contact_summary
from cpva_mbs.analysis.spectrum import spectrum
from cpva_mbs.core.errors import SimulationError
from cpva_mbs.core.fileio import atomic_savez, write_json, write_text
from cpva_mbs.model import AnalysisSpec, Excitation, Model, SimulationSpec
from cpva_mbs.components.morphologies import PointMassGroup
from cpva_mbs.run.results import Result
from cpva_mbs.components.rotors import RigidRotor
from tests.helpers.group_models import group_model


def small_model(**sim):
    return Model(
        rotor=RigidRotor(0.06, 875.0),
        excitation=Excitation((1.0,), (5.698,), (), 0.5),
        absorbers=(PointMassGroup(2, 1.435, 0.03621, 0.03621),),
        simulation=SimulationSpec(end_time=sim.get("end_time", 2.0), step=sim.get("step")),
        analysis=AnalysisSpec(steady_from=1.0),
    )


@pytest.mark.exudyn  # simulates with Exudyn
def test_round_trip(tmp_path):
    res = cm.simulate(small_model())
    path = res.save(tmp_path / "sub" / "r.npz")
    back = cm.load_result(path)
    for name in ("time", "q", "q_t", "q_tt"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    np.testing.assert_array_equal(back.swing, res.swing)
    np.testing.assert_array_equal(back.rotor_acceleration, res.rotor_acceleration)
    assert back.meta == res.meta
    assert back.pendulum_labels == ["point_mass[0].0", "point_mass[0].1"]
    assert not [p for p in path.parent.iterdir() if p.suffix == ".tmp"]  # no temp file left


@pytest.mark.exudyn  # simulates with Exudyn
def test_save_is_atomic(tmp_path, monkeypatch):
    """A crash while writing leaves the previous file intact and no temp file behind."""
    res = cm.simulate(small_model())
    path = res.save(tmp_path / "r.npz")
    before = path.read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", boom)
    monkeypatch.setattr(np, "savez", boom)
    with pytest.raises(OSError):
        res.save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.npz"]


@pytest.mark.exudyn  # simulates with Exudyn
def test_divergence_raises_and_keeps_partial(tmp_path):
    """A step far beyond RK4's stability limit (omega h = 9 >> 2.8) diverges: a clear error, and
    the finite part of the run is kept in memory and on disk."""
    model = small_model(end_time=2.0, step=0.1)
    target = tmp_path / "failed.npz"
    with pytest.raises(cm.LimitError, match="steps per period"):  # refused before running by default
        cm.simulate(model, failed_result_path=target)
    assert not target.exists()
    with pytest.raises(SimulationError, match="non-finite|solver") as info, pytest.warns(RuntimeWarning, match="steps per period"):
        cm.simulate(model, failed_result_path=target, limits=False)
    partial = info.value.partial
    assert partial is not None and partial.meta["status"] == "failed"
    assert np.isfinite(partial.q).all()
    assert len(partial.time) < 21
    assert cm.load_result(target).meta["status"] == "failed"


# -- compact results on synthetic histories (no simulation: every value is known) -------------
SPEED = 875.0 * math.pi / 30.0  # rad/s
PERIOD = 2.0 * math.pi / SPEED  # s, base order 1
RAMP = 1.0  # s
ROLLER = "roller_slot[0].0.A"


def synthetic(step: float, *, end: float = 6.0, steady_from: float = 3.0, absorbers: bool = True) -> Result:
    """A rotor whose acceleration holds orders 1-4 (known amplitudes) and a non-harmonic
    order-37.3 ripple, a pendulum swing with three spikes of known value, and roller
    diagnostics with a known largest value, a known smallest value at the ramp's end and a
    known smallest value after it."""
    t = np.arange(int(round(end / step)) + 1) * step
    ramp = np.minimum(t / RAMP, 1.0)
    w = SPEED * t
    if absorbers:
        acc = ramp * (5.0 * np.sin(w) + 2.0 * np.sin(2 * w + 0.3) + 0.4 * np.sin(3 * w + 1.0) + 0.05 * np.sin(4 * w))
    else:
        acc = ramp * 95.0 * np.sin(w)
    acc = acc + 0.01 * np.sin(37.3 * w)
    acc[np.searchsorted(t, 0.7)] += 50.0  # a spike in the transient
    speed = SPEED - ramp * 5.0 / SPEED * np.cos(w)
    angle = w - ramp * 5.0 / SPEED**2 * np.sin(w)
    columns = [angle], [speed], [acc]
    channels = {"rotor": {"terms": [[0, 1.0]], "unit": "rad", "kind": "angle"}}
    roles: dict = {}
    extra = {}
    if absorbers:
        swing = 0.1 * ramp * np.sin(w + 0.2)
        swing[np.searchsorted(t, 1.7)] = 0.5  # the run's largest swing, before the window
        if end > 5.5:
            swing[np.searchsorted(t, 4.1)] = 0.3  # the window's largest
            swing[np.searchsorted(t, 5.3)] = -0.35  # the window's smallest
        for c, v in zip(columns, (swing, np.gradient(swing, t), np.zeros_like(t))):
            c.append(v)
        channels["point_mass[0].0"] = {"terms": [[1, 1.0]], "unit": "rad", "kind": "angle"}
        roles = {"swing": ["point_mass[0].0"]}
        pen = 1e-6 * (1.0 + 0.2 * np.sin(w))
        pen[np.searchsorted(t, 0.5)] = 5e-6  # largest of the run, during the ramp
        pen[np.searchsorted(t, RAMP)] = 1e-8  # smallest of the run, at the ramp's end (not "after" it)
        pen[np.searchsorted(t, RAMP, side="right")] = 1e-7  # smallest after the ramp: the next sample
        extra = {f"{ROLLER}.penetration": pen, f"{ROLLER}.normal_force": 100.0 + 10.0 * np.sin(w),
                 f"{ROLLER}.slip_velocity": 1e-6 * np.sin(7.0 * w), "state:clock": t.copy()}
    model = group_model(*([("point_mass", 1)] if absorbers else []), orders=(1.0,), ramp_time=RAMP)
    meta = {"status": "complete", "title": "synthetic", "speed": SPEED, "excitation_orders": [1.0],
            "steady_from": steady_from, "band_max_order": 4.0, "bins": "harmonics",
            "model": json.loads(json.dumps(model.to_dict()))}
    return Result(time=t, q=np.column_stack(columns[0]), q_t=np.column_stack(columns[1]),
                  q_tt=np.column_stack(columns[2]), coordinate_names=list(channels), channels=channels,
                  roles=roles, meta=meta, extra=extra, model=model)


FINE, COARSE = 2.5e-4, 2.5e-3  # s: 274 and 27 raw samples per base period


def test_compact_band_limited_spectrum_is_the_full_one():
    full = synthetic(FINE)
    small = full.compact()
    assert small.is_compact and small.history["window_sampling"] == "band-limited"
    assert small.history["samples_per_base_period"] == 32 and len(small.time) < len(full.time) / 5
    ref, mine = spectrum(full), spectrum(small)
    assert mine.window == ref.window and mine.periods == ref.periods
    # the test signal's known amplitudes (the spline resampling of 274 samples per period)
    for order, amplitude in ((1, 5.0), (2, 2.0), (3, 0.4), (4, 0.05)):
        assert ref.amplitude_at_order(order) == pytest.approx(amplitude, rel=1e-5)
    lines = len(mine.amplitude) - 1  # every line below the compact Nyquist line
    np.testing.assert_allclose(mine.amplitude[:lines], ref.amplitude[:lines], rtol=0,
                               atol=1e-12 * ref.amplitude.max())


def test_compact_keeps_raw_window_when_the_step_is_coarse():
    full = synthetic(COARSE)
    small = full.compact()
    assert small.history["window_sampling"] == "raw"
    t0 = spectrum(full).window[0]
    np.testing.assert_array_equal(small.time[small.time >= t0], full.time[full.time >= t0])
    np.testing.assert_array_equal(spectrum(small).amplitude, spectrum(full).amplitude)
    assert len(small.time) < 0.7 * len(full.time)  # the transient is decimated 4x


@pytest.mark.parametrize("step", [FINE, COARSE])
def test_compact_keeps_every_extreme_of_swing_and_rotor(step):
    full = synthetic(step)
    small = full.compact()
    t0 = spectrum(full).window[0]
    swing, time = small.swing[:, 0], small.time
    assert swing.max() == 0.5 and swing[time >= t0].max() == 0.3 and swing[time >= t0].min() == -0.35
    acc_full = full.rotor_acceleration
    acc = small.rotor_acceleration
    assert acc[time < t0].max() == acc_full[full.time < t0].max()  # the transient spike
    # %Att, the amplitudes and both largest swings as eq. 9 reads them, against the full result
    base = synthetic(step, absorbers=False)
    ref, mine = cm.attenuation(full, base).to_dict(), cm.attenuation(small, base.compact()).to_dict()
    assert mine["max_swing_rad"] == ref["max_swing_rad"] == 0.35  # |-0.35|
    assert mine["max_swing_total_rad"] == ref["max_swing_total_rad"] == 0.5
    assert mine["attenuation_percent"] == pytest.approx(ref["attenuation_percent"], rel=1e-12)
    for order, row in ref["harmonics"].items():
        for side in ("with", "without"):
            assert mine["harmonics"][order][side] == pytest.approx(row[side], rel=1e-9, abs=1e-12 * 95.0)


def test_compact_diagnostics_keep_block_extremes_in_time_order():
    full = synthetic(FINE)
    small = full.compact()
    times, pen = small.extra_time, small.extra[f"{ROLLER}.penetration"]
    assert len(times) == len(pen) and len(times) < len(full.time) / 100
    assert small.diagnostics_time is times
    assert pen.max() == 5e-6 and pen.min() == 1e-8
    assert pen[times > RAMP].min() == 1e-7  # the block at the ramp's end is cut there
    # a diagnostic equal to the time: each block gives its first and last sample, in order
    np.testing.assert_array_equal(small.extra["state:clock"], times)
    assert np.all(np.diff(times) >= 0)
    assert contact_summary(small, RAMP) == contact_summary(full, RAMP)
    assert contact_summary(full, RAMP)["rollers"][ROLLER]["min_penetration_m"] == 1e-7


def test_compact_round_trip_and_missing_derivatives(tmp_path):
    full = synthetic(FINE)
    small = full.compact()
    path_full, path_small = full.save(tmp_path / "full.npz"), small.save(tmp_path / "small.npz")
    back = cm.load_result(path_small)
    assert back.is_compact and back.meta == json.loads(json.dumps(small.meta))
    for name in ("time", "q", "q_t", "q_tt", "extra_time"):
        np.testing.assert_array_equal(getattr(back, name), getattr(small, name))
    for name, values in small.extra.items():
        np.testing.assert_array_equal(back.extra[name], values)
    assert back.channels == small.channels and back.roles == small.roles
    np.testing.assert_array_equal(spectrum(back).amplitude, spectrum(small).amplitude)
    assert path_small.stat().st_size < path_full.stat().st_size / 5
    with pytest.raises(ValueError, match="not stored in this compact result.*full_history"):
        back.swing_rate
    np.testing.assert_array_equal(back.rotor_speed, small.rotor_speed)  # the rotor keeps all three
    assert back.compact() is back


def test_format_1_files_load(tmp_path):
    """A format-1 file (full arrays, no stored columns) loads."""
    full = synthetic(COARSE)
    header = {"format_version": 1, "coordinate_names": full.coordinate_names, "channels": full.channels,
              "roles": full.roles, "meta": full.meta, "extra": sorted(full.extra)}
    arrays = {"time": full.time, "q": full.q, "q_t": full.q_t, "q_tt": full.q_tt}
    arrays.update({f"extra__{k}": v for k, v in full.extra.items()})
    np.savez(tmp_path / "old.npz", header=np.array(json.dumps(header)), **arrays)
    back = cm.load_result(tmp_path / "old.npz")
    assert not back.is_compact and back.extra_time is None
    np.testing.assert_array_equal(back.q_tt, full.q_tt)
    np.testing.assert_array_equal(back.diagnostics_time, full.time)


def test_compact_run_without_window_keeps_its_end_raw():
    """A run that stopped before its steady window (a failure): decimated, its last base
    period kept at the raw rate."""
    full = synthetic(FINE, end=2.0, steady_from=3.0)
    small = full.compact()
    assert small.history["window_s"] is None and small.history["window_sampling"] == "raw"
    tail = full.time >= full.time[-1] - PERIOD
    np.testing.assert_array_equal(small.time[-tail.sum():], full.time[tail])
    assert small.swing.max() == 0.5 and len(small.time) < len(full.time) / 4


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o077, 0o002])
def test_files_follow_the_umask(tmp_path, mask):
    """Atomic writes give a file the permissions a plain open() would (0o666 less the umask),
    not the temporary file's 0o600: JSON, text (the study's report.html), .npz, results and
    the slot exports."""
    from cpva_mbs.design.slots import export_svg

    group = cm.load_model(Path(__file__).resolve().parents[3] / "models" / "cirelli_morphologies"
                          / "cs_conv_order1.toml").absorbers[0]
    old = os.umask(mask)
    try:
        files = [write_json(tmp_path / "a.json", {"x": 1}), write_text(tmp_path / "report.html", "<p>"),
                 atomic_savez(tmp_path / "c.npz", x=np.zeros(3)), synthetic(COARSE).compact().save(tmp_path / "d.npz"),
                 Path(export_svg(group.slots(), tmp_path / "slots.svg"))]
        plain = tmp_path / "plain.txt"
        plain.write_text("reference")  # what the umask gives an ordinary file
    finally:
        os.umask(old)
    expected = plain.stat().st_mode & 0o777
    assert expected == 0o666 & ~mask
    for path in files:
        assert path.stat().st_mode & 0o777 == expected, path
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".tmp"]
