"""Every swing limit shown is the group's own: ``simulate --json`` reports a trapezoidal
group's four-bar range (the design module's ``swing_limits`` of its geometry) and a roller-slot
group's slot end as ``swing_limit_rad``, the text table gives the margin to it, and the swing
figure draws it at +-limit, as the run-up figure does; a point mass has none (null, with the
reason) and no line."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import cpva_mbs as cm  # noqa: E402
from cpva_mbs.cli import main  # noqa: E402
from cpva_mbs.design.trapezoidal import swing_limits  # noqa: E402
from cpva_mbs.components.morphologies.trapezoidal import FIT_FRACTION, FIT_LIMIT  # noqa: E402
from cpva_mbs.plots import plot_swing  # noqa: E402
from cpva_mbs.run.results import Result  # noqa: E402

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

PAPER = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies"
SHORT = ["--end-time", "2", "--steady-from", "1", "--allow-ramp-window", "--quiet"]


def _run(tmp_path, name, capsys, *extra):
    out = tmp_path / name
    assert main(["simulate", str(PAPER / f"{name}.toml"), "--out", str(out), *SHORT, *extra]) == 0
    return out, capsys.readouterr().out


@pytest.mark.parametrize("name, label", [("t_conv_order1", "trapezoidal[0]"), ("cs_conv_order1", "roller_slot[0]")])
def test_the_json_text_and_figure_give_the_groups_own_limit(tmp_path, capsys, name, label):
    group = cm.load_model(PAPER / f"{name}.toml").absorbers[0]
    if name.startswith("t_"):
        # the design module's four-bar range, shrunk to the simulated (fitted) part of it
        lo, hi = swing_limits(group.geometry)
        expected = min(-max(FIT_FRACTION * lo, -FIT_LIMIT), min(FIT_FRACTION * hi, FIT_LIMIT))
        assert expected == pytest.approx(0.4289, abs=1e-4)
    else:
        expected = 0.3  # the slot end (roller_slot max_swing default)
    out, _ = _run(tmp_path, name, capsys, "--json", "--no-plots")
    summary = json.loads((out / f"{name}_summary.json").read_text())
    assert summary["swing_limit_rad"] == pytest.approx(expected, rel=1e-12)
    assert summary["swing_limits_rad"] == {label: pytest.approx(expected, rel=1e-12)}
    assert summary["swing_warning_level_rad"] == pytest.approx(math.pi / 2)
    _, text = _run(tmp_path, name, capsys, "--no-plots")
    margin = re.search(r"max swing \(steady\) = ([0-9.]+) rad \(swing limit ([0-9.]+) rad: (\d+) % of it\)", text)
    assert margin, text
    assert float(margin.group(2)) == pytest.approx(expected, abs=5e-5)
    assert int(margin.group(3)) == round(100 * float(margin.group(1)) / expected)
    fig = plot_swing(Result.load(out / f"{name}.npz"))
    lines = [line for line in fig.axes[0].lines if line.get_gid() == f"limit:{label}"]
    assert sorted(float(line.get_ydata()[0]) for line in lines) == pytest.approx([-expected, expected], rel=1e-12)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any(f"±{expected:.4g} rad" in t for t in legend), legend


def test_a_point_mass_has_no_limit_and_says_why(tmp_path, capsys):
    out, _ = _run(tmp_path, "pm_order1", capsys, "--json", "--no-plots")
    summary = json.loads((out / "pm_order1_summary.json").read_text())
    assert summary["swing_limit_rad"] is None and "no end stop" in summary["swing_limit_reason"]
    fig = plot_swing(Result.load(out / "pm_order1.npz"))
    assert not [line for line in fig.axes[0].lines if str(line.get_gid()).startswith("limit:")]
    assert np.isfinite(summary["max_swing_rad"])


def test_a_study_report_gives_each_cases_own_limit(tmp_path):
    from cpva_mbs.workflows.studies import load_study, run_study, write_report

    study = tmp_path / "limits.toml"
    study.write_text(
        '[study]\nname = "limits"\n[study.overrides]\n"simulation.end_time" = 3.0\n'
        '"analysis.steady_from" = 1.5\n"excitation.ramp_time" = 0.5\n'
        + "".join(f'[[cases]]\nmodel = "{PAPER / f"{n}.toml"}"\nname = "{n}"\n' for n in ("t_conv_order1", "pm_order1")))
    run = run_study(load_study(study), tmp_path / "out", workers=1, progress=False)
    assert run.failed == []
    write_report(run, figures=False)
    report = (tmp_path / "out" / "report.md").read_text()
    header = next(line for line in report.splitlines() if line.startswith("| case |"))
    column = [c.strip() for c in header.strip("|").split("|")].index("swing limit [deg]")
    cells = {}
    for line in report.splitlines():
        parts = [c.strip() for c in line.strip("|").split("|")]
        if parts[0] in ("t_conv_order1", "pm_order1"):
            cells[parts[0]] = parts[column]
    limit = cm.load_model(PAPER / "t_conv_order1.toml").absorbers[0].swing_limit()
    assert cells == {"t_conv_order1": f"{math.degrees(limit):.2f}", "pm_order1": "none"}, cells
