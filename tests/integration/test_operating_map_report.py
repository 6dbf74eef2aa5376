"""What a map study prints and writes never hides a failure: a saturated point's
``max_swing_rad`` in ``map.csv`` is the largest swing of its run up to the stop (the partial
result of the same run), and a map without excitation prints and reports its %Att as
undefined with the reason, never as a bare ``nan`` or as "never below 80 %"."""
from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.cli import main
from cpva_mbs.core.errors import SimulationError
from cpva_mbs.modelfile.paths import replace_paths
from tests.integration.test_operating_map_study import _map_file

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

PAPER = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies"
SHORT = {"simulation.end_time": 3.0, "analysis.steady_from": 1.5, "excitation.ramp_time": 0.5}


def _study(tmp_path, design, label, speeds, loads, amplitude) -> Path:
    return _map_file(tmp_path, speeds, loads, designs=((design, label),), amplitude=amplitude)


def _rows(path: Path) -> dict:
    with open(path, encoding="utf-8", newline="") as fh:
        return {(float(r["speed_rpm"]), float(r["load"])): r for r in csv.DictReader(fh)}


def test_a_saturated_point_holds_the_swing_of_its_run_up_to_the_stop(tmp_path, capsys):
    assert main(["study", str(_study(tmp_path, "cs_conv_order1", "CONV-CS", [700.0], [1.0], 22.792)),
                 "--out", str(tmp_path / "out"), "--workers", "1", "--no-plots"]) == 0
    row = _rows(tmp_path / "out" / "map.csv")[(700.0, 1.0)]
    assert row["status"] == "saturated" and row["saturated"] == "true"
    # the same point run on its own: the slot end stops it, its partial result holds the swing
    model = cm.load_model(PAPER / "cs_conv_order1.toml")
    model = replace_paths(model, {**SHORT, "excitation.amplitudes": [22.792], "rotor.speed_rpm": 700.0,
                                  "excitation.load": 1.0, "absorbers.0.contact_model": "rolling"})
    with pytest.raises(SimulationError) as stopped:
        cm.simulate(model, progress=False)
    expected = float(np.abs(stopped.value.partial.swing).max())
    assert float(row["max_swing_rad"]) == pytest.approx(expected, rel=1e-12)
    limit = float(row["swing_limit_rad"])
    assert 0.5 * limit < expected < limit  # stopped on its way to the slot end (sampled before it)
    assert float(row["swing_ratio"]) == pytest.approx(expected / limit, rel=1e-12)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "1 saturated point(s) not included: no %Att" in report


def test_a_map_without_excitation_is_undefined_with_its_reason(tmp_path, capsys):
    assert main(["study", str(_study(tmp_path, "pm_order1", "PM", [900.0, 2000.0], [0.5], 0.0)),
                 "--out", str(tmp_path / "out"), "--workers", "1", "--no-plots"]) == 0
    printed = capsys.readouterr().out
    (line,) = [ln for ln in printed.splitlines() if ln.startswith("PM ")]
    assert line.split()[2:] == ["undef", "undef"] and "nan" not in printed
    assert re.search(r"^undef: %Att undefined at 2 point\(s\), counted as below any level: .*divides by zero",
                     printed, flags=re.M), printed
    rows = _rows(tmp_path / "out" / "map.csv")
    for row in rows.values():
        assert row["status"] == "complete" and row["percent"] == "" and "divides by zero" in row["percent_reason"]
    report = (tmp_path / "out" / "report.md").read_text()
    (table_row,) = [ln for ln in report.splitlines() if ln.startswith("| PM | 50 % |")]
    cells = [c.strip() for c in table_row.strip("|").split("|")]
    assert cells[2] == "undefined [1]" and cells[3] == "undefined [1]", cells  # %Att and order 1: not "never"
    assert cells[5].startswith("undefined (2 undefined point(s) [1])"), cells
    note = re.search(r"Undefined values: \[1\] (.+?)\.\n", report)
    assert note and "divides by zero" in note.group(1)
