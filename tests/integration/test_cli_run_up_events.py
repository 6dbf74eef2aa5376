"""``cpva-mbs run-up`` never hides a pendulum that leaves its working range: the paper's point
mass under 21 x its torque (120 N m) whirls over its pivot, and one under 30 N m swings past
90 deg; the printed events and ``events.json`` say so, with the number of turns the result's
own swing gives. The default output folder of a model named ``*_run_up`` is not suffixed
twice."""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.cli import main
from cpva_mbs.cli.common import default_out_dir

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

PM = Path(__file__).resolve().parents[2] / "models" / "operating_range" / "pm_order1_run_up.toml"


def _model(tmp_path: Path, amplitude: float) -> Path:
    text = PM.read_text()
    for old, new in (("amplitudes = [5.698]", f"amplitudes = [{amplitude}]"), ("end_rpm = 1200.0", "end_rpm = 800.0"),
                     ("duration = 25.0 ", "duration = 6.0 ")):
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / f"pm_whirl_{amplitude:g}_run_up.toml"
    path.write_text(text)
    return path


def test_a_whirling_point_mass_is_an_event_and_the_folder_is_not_doubled(tmp_path, capsys, monkeypatch):
    model = _model(tmp_path, 120.0)
    monkeypatch.chdir(tmp_path)
    assert main(["run-up", str(model), "--no-baseline", "--quiet"]) == 0
    stdout = capsys.readouterr().out
    out = tmp_path / "results" / "pm_whirl_120_run_up"
    assert out.is_dir() and not (tmp_path / "results" / "pm_whirl_120_run_up_run_up").exists()
    assert "events: none" not in stdout
    events = json.loads((out / "events.json").read_text())["events"]
    kinds = [e["kind"] for e in events]
    assert "turn_over" in kinds and "past_90_deg" in kinds, kinds
    (turn,) = [e for e in events if e["kind"] == "turn_over"]
    # the run itself: its largest |swing| and the first sample past pi
    result = cm.simulate(cm.load_model(model), full_history=True, progress=False)
    swing = np.abs(result.swing[:, 0])
    turns = math.floor((swing.max() + math.pi) / (2.0 * math.pi))
    assert turns > 10 and turn["value"] == turns
    assert turn["time"] == pytest.approx(float(result.time[np.flatnonzero(swing > math.pi)[0]]), abs=1e-12)
    assert "turn_over" in stdout and f"{turns} time(s) in the run" in stdout


def test_a_swing_past_90_deg_is_an_event(tmp_path, capsys):
    model = _model(tmp_path, 30.0)
    assert main(["run-up", str(model), "--no-baseline", "--quiet", "--out", str(tmp_path / "o")]) == 0
    stdout = capsys.readouterr().out
    events = json.loads((tmp_path / "o" / "events.json").read_text())["events"]
    past = [e for e in events if e["kind"] == "past_90_deg"]
    assert len(past) == 1 and past[0]["value"] > math.pi / 2 and "past_90_deg" in stdout
    assert not [e for e in events if e["kind"] == "turn_over"]


def test_default_out_dir_adds_the_suffix_once():
    assert default_out_dir("models/x/cs_run_up.toml", "run_up") == Path("results") / "cs_run_up"
    assert default_out_dir("cs.toml", "run_up") == Path("results") / "cs_run_up"
    assert default_out_dir("a/startup_cpva.toml", "startup") == Path("results") / "startup_cpva_startup"
    assert os.fspath(default_out_dir("m_linear.toml", "linear")) == os.path.join("results", "m_linear")
