"""The report's table of paper-faithful CS cases beside their variants with slots sized with
the rollers, built from synthetic case summaries (no simulation)."""
from __future__ import annotations

import pytest

from cpva_mbs.workflows.studies.paper_tables import tuning_pairs
from cpva_mbs.workflows.studies.report import write_report
from cpva_mbs.workflows.studies.runner import StudyRun
from cpva_mbs.workflows.studies.spec import Study


def _summary(name, percent, design, status="complete"):
    s = {"name": name, "status": status, "label": name, "figures": [], "absorber_design": design}
    if status == "complete":
        s.update(attenuation_percent=percent, orderwise_percent={"1": percent}, window_s=[20.0, 40.0],
                 band_orders=[0.0, 8.0], bins="harmonics")
    return s


def _cs(order, target):
    return {"morphology": "roller_slot", "count": 8, "linear_order": order, "target_order": target}


SUMMARIES = {
    "t_conv_order1": _summary("t_conv_order1", 91.0, [
        {"morphology": "trapezoidal", "count": 8, "linear_order": 0.9987, "target_order": 1.0}]),
    "cs_conv_order1": _summary("cs_conv_order1", 85.0, [_cs(1.0078, 1.0)]),
    "cs_dive_orders12": _summary("cs_dive_orders12", 60.0, [_cs(0.9909, 1.0), _cs(1.9858, 2.0)]),
    "cs_conv_order1_tuned": _summary("cs_conv_order1_tuned", 90.5, [_cs(1.0 + 2e-12, 1.0)]),
    "cs_dive_orders12_tuned": _summary("cs_dive_orders12_tuned", None, [_cs(1.0, 1.0), _cs(2.0, 2.0)],
                                       status="failed"),
    "cs_dive_order2": _summary("cs_dive_order2", 30.0, [_cs(1.9858, 2.0)]),  # no tuned variant
}


def test_pairs_hold_the_orders_and_errors_of_the_summaries():
    pairs = tuning_pairs(SUMMARIES)
    assert [p["case"] for p in pairs] == ["cs_conv_order1", "cs_dive_orders12"]
    conv, dive = pairs
    assert conv["paper"]["name"] == "cs_conv_order1" and conv["tuned"]["name"] == "cs_conv_order1_tuned"
    assert conv["paper"]["percent"] == 85.0 and conv["tuned"]["percent"] == 90.5
    (g,) = conv["paper"]["groups"]
    assert g["linear_order"] == 1.0078 and g["target_order"] == 1.0
    assert g["error"] == pytest.approx(0.0078, abs=1e-15)
    assert conv["tuned"]["groups"][0]["error"] == pytest.approx(2e-12, abs=1e-15)
    assert [x["error"] for x in dive["paper"]["groups"]] == pytest.approx([0.9909 - 1.0, 1.9858 - 2.0], abs=1e-15)
    assert dive["tuned"]["status"] == "failed" and dive["tuned"]["percent"] is None
    assert [x["error"] for x in dive["tuned"]["groups"]] == [0.0, 0.0]


def test_report_shows_the_pairs_side_by_side(tmp_path):
    study = Study("s", "synthetic study", [])
    run = StudyRun(study, tmp_path, SUMMARIES, wall_time_s=1.0, simulated=0, cpu_time_s=0.0, workers=1)
    files = write_report(run, figures=False)
    md = files["markdown"].read_text()
    assert "## Slots sized with the rollers" in md
    assert ("| cs_conv_order1 | 1.0078 | +0.0078 | 85.00 | 1.0000 | +0.0000 | 90.50 | +5.5 |") in md
    assert ("| cs_dive_orders12 | 0.9909, 1.9858 | -0.0091, -0.0142 | 60.00 | 1.0000, 2.0000 | +0.0000, +0.0000 "
            "| failed |  |") in md
    assert "cs_dive_order2 |" not in md.split("## Slots sized with the rollers")[1].split("\n\n")[1]
    html = files["html"].read_text()
    assert "<h2>Slots sized with the rollers</h2>" in html
    assert "<td>-0.0091, -0.0142</td>" in html


def test_no_table_without_pairs(tmp_path):
    summaries = {k: v for k, v in SUMMARIES.items() if not k.endswith("_tuned")}
    assert tuning_pairs(summaries) == []
    run = StudyRun(Study("s", "synthetic", []), tmp_path, summaries, 1.0, 0, 0.0, 1)
    assert "Slots sized with the rollers" not in write_report(run, figures=False)["markdown"].read_text()


def test_design_summary_of_the_shipped_cs_models():
    """The summary's orders come from the model alone; the tuned files hit their targets."""
    import cpva_mbs as cm
    from cpva_mbs.workflows.studies.analyses import design_summary
    from tests.conftest import MODELS

    folder = MODELS / "cirelli_morphologies"
    paper = design_summary(cm.load_model(folder / "cs_dive_orders12.toml"))
    tuned = design_summary(cm.load_model(folder / "cs_dive_orders12_tuned.toml"))
    assert [d["target_order"] for d in paper] == [1.0, 2.0] == [d["target_order"] for d in tuned]
    assert all(d["morphology"] == "roller_slot" and d["count"] in (8, 2) for d in paper + tuned)
    assert all(abs(d["linear_order"] - d["target_order"]) > 1e-3 for d in paper)
    assert all(abs(d["linear_order"] - d["target_order"]) < 1e-8 for d in tuned)
