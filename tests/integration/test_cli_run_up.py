"""``cpva-mbs run-up``: files written, the CSV's numbers are run_up_orders of the same run (and
its baseline), a model without [run_up] is refused in one line with exit code 2, and a run
that stops at a slot end is analysed up to there, reports the stop and exits 3.

Short versions of the shipped run-ups keep this fast: the PM run-up for 3 s of sweep, and
the CS run-up as a run-down 1000 -> 600 rpm over 6 s with slots of +-0.12 rad (the swing of
a fixed torque grows as the speed falls: 0.08 rad at 1000 rpm, 0.12 rad near 810 rpm)."""
from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.analysis.run_up import run_up_orders
from cpva_mbs.cli import main
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import SimulationError

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

ROOT = Path(__file__).resolve().parents[2]
PM = ROOT / "models" / "operating_range" / "pm_order1_run_up.toml"
CS = ROOT / "models" / "operating_range" / "cs_conv_order1_run_up.toml"
FIGURES = ("orders.png", "order_map.png", "swing.png")


def _edited(tmp_path: Path, source: Path, name: str, changes: list[tuple[str, str]]) -> Path:
    text = source.read_text()
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def _csv(path: Path) -> dict[str, np.ndarray]:
    with path.open() as fh:
        rows = list(csv.reader(fh))
    return {name: np.array([float(r[k]) for r in rows[1:]]) for k, name in enumerate(rows[0])}


def test_run_up_writes_the_orders_of_the_run_and_its_baseline(tmp_path, capsys):
    model_path = _edited(tmp_path, PM, "pm_short.toml", [("duration = 25.0", "duration = 3.0"),
                                                        ("end_rpm = 1200.0", "end_rpm = 672.0")])
    out = tmp_path / "out"
    assert main(["run-up", str(model_path), "--out", str(out), "--quiet"]) == ExitCode.OK
    printed = capsys.readouterr().out
    for name in ("run_up_orders.csv", "events.json", *FIGURES):
        assert (out / name).stat().st_size > 0, name
    assert "order 1" in printed and "events: none" in printed and str(out) in printed
    # the same run and baseline in this process: deterministic, so the numbers are the same
    model = cm.load_model(model_path)
    expected = run_up_orders(cm.simulate(model, progress=False),
                             baseline=cm.simulate_baseline(model, cache=False, full_history=True, progress=False))
    table = _csv(out / "run_up_orders.csv")
    assert list(table) == ["time_s", "speed_rpm", "order_1_rad_s2", "order_1_without_absorbers_rad_s2",
                           "swing_max_point_mass[0]_rad"]
    np.testing.assert_allclose(table["time_s"], expected.time, rtol=1e-12)
    np.testing.assert_allclose(table["speed_rpm"], expected.speed_rpm, rtol=1e-12)
    np.testing.assert_allclose(table["order_1_rad_s2"], expected.order(1.0), rtol=1e-12)
    np.testing.assert_allclose(table["swing_max_point_mass[0]_rad"], expected.group_swing_max["point_mass[0]"],
                               rtol=1e-12)
    base = expected.baseline
    np.testing.assert_allclose(table["order_1_without_absorbers_rad_s2"],
                               np.interp(expected.time, base.time, base.order(1.0)), rtol=1e-12)
    # the bare rotor's order 1 is T / J = 5.698 / 0.06 = 95 rad/s^2 less the coupling's share
    # (|k - J w^2 + i c w| / (J w^2) <= 0.2 in quadrature, module run_up: < 2 % in magnitude)
    assert np.all(np.abs(table["order_1_without_absorbers_rad_s2"] / (5.698 / 0.06) - 1.0) < 0.02)
    events = json.loads((out / "events.json").read_text())
    assert events["complete"] is True and events["stopped"] is None and events["events"] == []
    assert events["swing_limits_rad"] == {"point_mass[0]": None}


def test_a_model_without_run_up_is_refused_without_traceback(tmp_path):
    path = _edited(tmp_path, PM, "steady.toml", [("[run_up]", "[unused]")])
    text = path.read_text().split("[unused]")[0] + "[simulation]\nend_time = 5.0\n"
    path.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "cpva_mbs", "run-up", str(path), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == ExitCode.BAD_INPUT, proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and str(path) in lines[0] and "run_up" in lines[0], lines
    assert not (tmp_path / "o").exists()  # refused before the output folder is made
    assert main(["run-up", str(PM), "--revolutions", "0", "--out", str(tmp_path / "o")]) == ExitCode.BAD_INPUT


def test_a_run_that_stops_at_its_slot_end_is_analysed_up_to_there(tmp_path, capsys):
    path = _edited(tmp_path, CS, "cs_down.toml", [
        ('contact_model = "rolling"', 'contact_model = "rolling"\nmax_swing = 0.12'),
        ("speed_rpm = 700.0", "speed_rpm = 1000.0"), ("start_rpm = 700.0", "start_rpm = 1000.0"),
        ("end_rpm = 1500.0", "end_rpm = 600.0"), ("duration = 27.0", "duration = 6.0")])
    out = tmp_path / "out"
    assert main(["run-up", str(path), "--out", str(out), "--quiet", "--no-baseline"]) == ExitCode.SIMULATION_FAILED
    captured = capsys.readouterr()
    assert "simulation stopped at t =" in captured.err and "analysed up to there" in captured.err
    assert "slot_end" in captured.out
    for name in ("run_up_orders.csv", "events.json", *FIGURES):
        assert (out / name).exists(), name
    # the reference: the same run directly, which stops with the roller at its slot end
    with pytest.raises(SimulationError) as info:
        cm.simulate(cm.load_model(path), progress=False)
    partial = info.value.partial
    events = json.loads((out / "events.json").read_text())
    assert events["complete"] is False and events["stopped"]["time_s"] == pytest.approx(info.value.time)
    (stop,) = [e for e in events["events"] if e["stopped_run"]]
    assert stop["kind"] == "slot_end" and stop["group"] == "roller_slot[0]" and stop["value"] == 0.12
    assert stop["time"] == pytest.approx(info.value.time)
    # the swing was at the slot end there: the run stops at the first step beyond it, so the
    # last stored swing is below the end by at most one step's change, omega A h (A = 0.12
    # rad, omega = order 1 x the speed, h the step)
    step = partial.meta["step"]
    omega = stop["speed_rpm"] / 60.0 * 2.0 * np.pi
    assert 0.12 * (1.0 - omega * step) <= np.abs(partial.swing).max() < 0.12
    # the stop's speed is the mean over the last revolution, centred half a revolution before
    # the stop: there the reference run-down is 1000 - 400 (t - 3) / 6 rpm. The PD coupling's
    # start transient (<= a / (e w_c) = 2.3 rpm) has decayed by e^-29 at t = 5.9 s, and its
    # ramp error is an angle lag at the reference speed; the order-1 speed ripple (0.5 rpm)
    # averages out over the revolution: within 1 rpm
    t_mid = info.value.time - 0.5 * 60.0 / stop["speed_rpm"]
    assert stop["speed_rpm"] == pytest.approx(1000.0 - 400.0 * (t_mid - 3.0) / 6.0, abs=1.0)
    table = _csv(out / "run_up_orders.csv")
    assert table["time_s"][-1] < info.value.time and "order_1_without_absorbers_rad_s2" not in table
    np.testing.assert_allclose(table["order_1_rad_s2"], run_up_orders(partial).order(1.0), rtol=1e-12)
