"""``cpva-mbs contact``: the contact events and hand-overs of a roller model, its files, and
one-line errors with exit code 2."""
from __future__ import annotations

import json

import pytest

from cpva_mbs.cli import main

pytestmark = pytest.mark.exudyn  # simulates with Exudyn


def test_contact_reports_the_slip_and_the_hand_overs(models_dir, tmp_path, capsys):
    """The slip scenario cut to 70 ms: the roller that slides (B) is in the table with its
    sliding time, the hand-over to the event model and back are listed, and events.json holds
    the same numbers as the printed table (here: no impacts, so a null impact speed)."""
    model = models_dir / "contact_events" / "slip.toml"
    assert main(["contact", str(model), "--out", str(tmp_path), "--end-time", "0.07", "--no-plots", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "roller_slot[0].0.B" in out and "rolling -> events" in out and "events -> rolling" in out
    data = json.loads((tmp_path / "slip_events.json").read_text())
    moves = [(h["from"], h["to"]) for h in data["handovers"]]
    assert moves == [("rolling", "events"), ("events", "rolling")]
    rollers = data["events"]["rollers"]
    assert rollers["roller_slot[0].0.B"]["sliding_time_s"] > 1e-4  # a slide of about 0.6 ms
    assert rollers["roller_slot[0].0.B"]["impact_count"] == 0
    assert rollers["roller_slot[0].0.B"]["max_impact_velocity_m_s"] is None  # no impact: undefined, not 0
    assert (tmp_path / "slip.npz").exists() and not (tmp_path / "slip_failed.npz").exists()


def test_contact_refuses_a_model_without_rollers_and_a_window_past_the_end(models_dir, tmp_path, capsys):
    pm = models_dir / "cirelli_morphologies" / "pm_order1.toml"
    assert main(["contact", str(pm), "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no roller group" in err and "pm_order1.toml" in err
    slip = models_dir / "contact_events" / "slip.toml"
    assert main(["contact", str(slip), "--out", str(tmp_path), "--from", "5", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--from" in err
