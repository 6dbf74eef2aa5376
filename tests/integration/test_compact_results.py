"""Compact results against full ones on short runs of a PM, a T and a CS model (rolling and
penalty contact): %Att, the order-wise amplitudes, every harmonic, the largest swings and the
roller contact summary computed from the compact result equal the full result's within 1e-6
relative; the compact files round-trip; the command line and a study store compact results by
default and full ones with ``--full-history`` / ``full_history=True``, with equal figures."""
from __future__ import annotations

import json
import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.analysis.contact import contact_summary
from cpva_mbs.cli import main

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODELS = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies"
END, RAMP, STEADY = 3.0, 0.5, 1.5  # s: a short run whose window starts after the ramp
REL = 1e-6


def quick(name: str, **group) -> cm.Model:
    """A model file shortened to END s (ramp RAMP s, window from STEADY s); ``group`` replaces
    fields of its first absorber group."""
    model = cm.load_model(MODELS / f"{name}.toml").with_end_time(END)
    model = replace(model, excitation=replace(model.excitation, ramp_time=RAMP),
                    analysis=replace(model.analysis, steady_from=STEADY))
    if group:
        model = replace(model, absorbers=(replace(model.absorbers[0], **group), *model.absorbers[1:]))
    return model


UNISON_REL = 1e-4
"""Per-pendulum amplitudes and phases from a compact result against the full history."""


def compare(full, compact, path: str = "", *, floor: float = 0.0) -> float:
    """Assert that two JSON-like figures agree: floats within REL relative (spectral lines
    within REL or ``floor``, 1e-12 of the spectrum's largest line: round-off of lines that are
    zero in theory), everything else equal. Returns the largest relative difference of the
    values the relative tolerance binds (not of round-off lines)."""
    if isinstance(full, dict):
        assert set(full) == set(compact), path
        return max([compare(full[k], compact[k], f"{path}.{k}", floor=floor) for k in full] or [0.0])
    if isinstance(full, (list, tuple)):
        assert len(full) == len(compact), path
        return max([compare(a, b, f"{path}[{i}]", floor=floor) for i, (a, b) in enumerate(zip(full, compact))] or [0.0])
    if isinstance(full, float):
        if math.isnan(full):
            assert math.isnan(compact), path
            return 0.0
        floor = floor if ".harmonics." in path else 0.0  # round-off of lines that vanish in theory
        rel = REL
        if ".unison." in path:
            # the compact swing is kept on the analysis axis and resampled for the pendula's
            # lines: 1e-5 relative (measured); the spread between pendula in unison is a
            # round-off zero (1e-14), a real one >= 1e-6 and flagged at 5 % / 5 deg
            rel, floor = UNISON_REL, 1e-9
        assert math.isclose(full, compact, rel_tol=rel, abs_tol=floor), f"{path}: full {full!r}, compact {compact!r}"
        return abs(full - compact) / abs(full) if abs(full) * REL > floor else 0.0  # lines at round-off level not counted
    assert full == compact, f"{path}: full {full!r}, compact {compact!r}"
    return 0.0


CASES = {
    # name: (model, step): which path of Result.compact each takes is asserted below
    "pm_fine_step": (lambda: quick("pm_order1"), 2.5e-4),  # band-limited window (275 raw samples per period)
    "pm": (lambda: quick("pm_order1"), None),  # RK67 default step: raw window
    "t_conv": (lambda: quick("t_conv_order1"), None),
    "cs_rolling": (lambda: quick("cs_conv_order1"), None),
    "cs_penalty": (lambda: quick("cs_conv_order1", contact_model="penalty"), 2.5e-4),  # band-limited
}
SAMPLING = {"pm_fine_step": "band-limited", "pm": "raw", "t_conv": "raw", "cs_rolling": "raw",
            "cs_penalty": "band-limited"}


@pytest.fixture(scope="module")
def runs():
    """name -> (model, full run, full baseline)."""
    out = {}
    for name, (make, step) in CASES.items():
        model = make()
        run = cm.simulate(model, step=step, progress=False)
        base = cm.simulate_baseline(model, step=step, cache=False, progress=False, full_history=True)
        assert not run.is_compact and not base.is_compact
        out[name] = (model, run, base)
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_compact_figures_equal_full(runs, name, tmp_path):
    model, run, base = runs[name]
    small, small_base = run.compact(), base.compact()
    assert small.history["window_sampling"] == SAMPLING[name]
    assert small_base.history["window_sampling"] == SAMPLING[name]
    full_att, compact_att = cm.attenuation(run, base), cm.attenuation(small, small_base)
    floor = 1e-12 * float(full_att.spectrum_without.amplitude.max())
    worst = compare(full_att.to_dict(), compact_att.to_dict(), floor=floor)
    assert compact_att.percent == pytest.approx(full_att.percent, rel=REL)
    assert compact_att.max_swing_rad == full_att.max_swing_rad  # the raw extreme itself
    assert compact_att.max_swing_total_rad == full_att.max_swing_total_rad
    contact = contact_summary(run, model.excitation.ramp_time)
    if name.startswith("cs"):
        assert contact is not None and contact["model_used"] == name.split("_")[1]
        worst = max(worst, compare(contact, contact_summary(small, model.excitation.ramp_time)))
    else:
        assert contact is None and contact_summary(small, model.excitation.ramp_time) is None
    print(f"{name}: {len(run.time)} -> {len(small.time)} samples, largest relative difference {worst:.1e}")
    # the stored file: smaller, and read back it gives the same figures bit for bit
    path_full, path_small = run.save(tmp_path / "full.npz"), small.save(tmp_path / "small.npz")
    assert path_small.stat().st_size < path_full.stat().st_size
    back = cm.load_result(path_small)
    assert back.is_compact
    assert cm.attenuation(back, cm.load_result(small_base.save(tmp_path / "b.npz"))).to_dict() == compact_att.to_dict()
    if contact is not None:
        assert contact_summary(back, model.excitation.ramp_time) == contact_summary(small, model.excitation.ramp_time)


def test_simulate_and_baseline_return_compact_on_request(runs, tmp_path):
    """``simulate(full_history=False)`` is the full run compacted; ``simulate_baseline`` caches
    compact results by default, full ones under a key of their own."""
    model, run, base = runs["pm_fine_step"]
    small = cm.simulate(model, step=2.5e-4, progress=False, full_history=False)
    assert small.is_compact
    np.testing.assert_array_equal(small.time, run.compact().time)
    np.testing.assert_array_equal(small.rotor_acceleration, run.compact().rotor_acceleration)
    cache = tmp_path / "cache"
    compact_base = cm.simulate_baseline(model, step=2.5e-4, cache=cache, progress=False)
    full_base = cm.simulate_baseline(model, step=2.5e-4, cache=cache, progress=False, full_history=True)
    assert compact_base.is_compact and not full_base.is_compact
    assert len(list(cache.glob("*.npz"))) == 2
    np.testing.assert_array_equal(full_base.rotor_acceleration, base.rotor_acceleration)
    again = cm.simulate_baseline(model, step=2.5e-4, cache=cache, progress=False)
    assert again.meta["cached"] and again.is_compact
    # a compact baseline holds the window it was compacted for: another window, another key
    other = replace(model, analysis=replace(model.analysis, steady_from=2.0))
    assert cm.simulate_baseline(other, step=2.5e-4, cache=cache, progress=False).meta["cached"] is False


def _model_file(tmp_path: Path) -> Path:
    text = (MODELS / "pm_order1.toml").read_text()
    for old, new in (("ramp_time = 5.0", f"ramp_time = {RAMP}"), ("end_time = 40.0", f"end_time = {END}"),
                     ("steady_from = 20.0", f"steady_from = {STEADY}")):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "pm_quick.toml"
    path.write_text(text)
    return path


def test_cli_stores_compact_results_and_full_history_on_request(tmp_path, capsys):
    model = _model_file(tmp_path)
    summaries, sizes = {}, {}
    old = os.umask(0o027)
    try:
        for flag in ("", "--full-history"):
            out = tmp_path / (flag or "compact")
            args = ["simulate", str(model), "--out", str(out), "--json", "--quiet", "--no-cache",
                    "--step", "2.5e-4"] + ([flag] if flag else [])
            assert main(args) == 0
            summaries[flag] = json.loads(capsys.readouterr().out)
            sizes[flag] = sum(p.stat().st_size for p in out.iterdir())
            for path in out.iterdir():  # every file with the umask's permissions, not 0600
                assert path.stat().st_mode & 0o777 == 0o640, path
            result = cm.load_result(out / "pm_quick.npz")
            assert result.is_compact == (not flag)
            assert cm.load_result(out / "pm_quick_baseline.npz").is_compact == (not flag)
    finally:
        os.umask(old)
    full, compact = summaries["--full-history"], summaries[""]
    for key in ("wall_time_s", "baseline_wall_time_s", "files"):
        full.pop(key), compact.pop(key)
    floor = 1e-12 * max(v["without"] for v in full["harmonics"].values())
    compare(full, compact, floor=floor)
    assert sizes[""] < sizes["--full-history"] / 3


def test_study_stores_compact_results_unless_full_history(tmp_path):
    from cpva_mbs.workflows.studies import load_study, run_study

    study_file = tmp_path / "study.toml"
    study_file.write_text(f"""
[study]
name = "compact"
overrides = {{ "simulation.end_time" = {END}, "analysis.steady_from" = {STEADY}, "excitation.ramp_time" = {RAMP}, "simulation.step" = 2.5e-4 }}
[[cases]]
model = "{MODELS / 'pm_order1.toml'}"
""")
    summaries = {}
    for full_history in (False, True):
        out = tmp_path / f"out_{full_history}"
        run = run_study(load_study(study_file), out, workers=1, progress=False, full_history=full_history)
        assert run.failed == [] and run.simulated == 2
        kinds = {cm.load_result(p).is_compact for p in (out / "results").glob("*.npz")}
        assert kinds == {not full_history}
        summaries[full_history] = run.summaries["pm_order1"]
    full, compact = summaries[True], summaries[False]
    assert full["case_key"] != compact["case_key"] and full["baseline_key"] != compact["baseline_key"]
    floor = 1e-12 * max(v["without"] for v in full["harmonics"].values())
    for key in ("attenuation_percent", "order_amplitudes", "harmonics", "max_swing_rad", "max_swing_total_rad",
                "window_s", "orderwise_percent", "coordinates"):
        compare(full[key], compact[key], f".{key}", floor=floor)
