"""Rattle in studies: a case's rattle metrics equal :func:`cpva_mbs.analysis.rattle.rattle` of its
full history, also where the study stores the result compact; the report's Rattle table and
summary.csv carry them (n/a where a case has no contact diagnostics); a small operating map
with at_limit = "simulate" writes each point's rattle to map.csv and draws the rattle map."""
from __future__ import annotations

import csv
import textwrap
from pathlib import Path

import pytest

from cpva_mbs.analysis.rattle import rattle
from cpva_mbs.run.cache import ResultCache
from cpva_mbs.run.simulate import simulate
from cpva_mbs.workflows.studies import load_study, run_study, write_report

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODELS = Path(__file__).resolve().parents[2] / "models"
END, STEADY = 0.5, 0.3  # s: the saturation model's strikes start at about 0.28 s


def _study(tmp_path: Path) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(textwrap.dedent(f"""
        [study]
        name = "rattle_cases"
        [study.overrides]
        "simulation.end_time" = {END}
        "analysis.steady_from" = {STEADY}
        "excitation.ramp_time" = 0.2
        [[cases]]
        model = "{MODELS / 'contact_events' / 'saturation.toml'}"
        name = "caps"
        [[cases]]
        model = "{MODELS / 'cirelli_morphologies' / 'pm_order1.toml'}"
        name = "pm"
    """))
    return path


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rattle_study")
    study = load_study(_study(tmp))
    full = run_study(study, tmp / "full", workers=2, progress=False, full_history=True)
    compact = run_study(study, tmp / "compact", workers=2, progress=False)
    write_report(compact, figures=False)
    return full, compact, tmp


def test_the_summary_is_rattle_of_the_stored_full_result(runs):
    full, _, tmp = runs
    s = full.summaries["caps"]
    stored, _ = ResultCache(tmp / "full" / "results").load(s["case_key"])
    assert not stored.is_compact
    t0, t1 = float(stored.diagnostics_time[0]), float(stored.diagnostics_time[-1])
    report = rattle(stored, phases=[("all", t0, t1), ("window", STEADY, t1)])
    assert report.impacts, "the caps case strikes its slot ends"
    for pendulum in report.pendula:
        for phase in ("all", "window"):
            assert s["rattle"]["pendula"][pendulum][phase] == report.row(pendulum, phase).to_dict()
    window = [i for i in report.impacts if i.start_s >= STEADY]
    totals = s["rattle"]["totals"]["window"]
    assert totals["impacts"] == len(window) == s["values_out"]["impacts_window"]
    assert totals["max_impact_velocity_m_s"] == max(i.velocity_m_s for i in window)
    assert s["values_out"]["peak_force_all_n"] == max(i.peak_force_n for i in report.impacts)
    assert "rattle" not in full.summaries["pm"] and "values_out" not in full.summaries["pm"]


def test_a_compact_study_keeps_the_metrics_of_its_full_run(runs):
    full, compact, tmp = runs
    s = compact.summaries["caps"]
    stored, _ = ResultCache(tmp / "compact" / "results").load(s["case_key"])
    assert stored.is_compact
    with pytest.raises(ValueError, match="full-history"):
        rattle(stored)  # the compact history holds no impacts ...
    # ... the worker computed them before compacting: the same run's metrics
    assert s["rattle"] == stored.meta["rattle"] == full.summaries["caps"]["rattle"]
    assert s["values_out"] == full.summaries["caps"]["values_out"]


def test_the_report_and_summary_csv_carry_the_rattle(runs):
    _, compact, tmp = runs
    text = (tmp / "compact" / "report.md").read_text()
    section = text[text.index("## Rattle"):]
    totals = compact.summaries["caps"]["rattle"]["totals"]
    line = next(x for x in section.splitlines() if x.startswith("| caps | window |"))
    assert f"| {totals['window']['impacts']} |" in line
    assert "| pm | n/a | n/a |" in section, "a case without contact diagnostics says n/a, never 0"
    with open(tmp / "compact" / "summary.csv", newline="") as fh:
        rows = {r["name"]: r for r in csv.DictReader(fh)}
    assert int(rows["caps"]["impacts_window"]) == totals["window"]["impacts"]
    assert float(rows["caps"]["max_impact_velocity_all_m_s"]) == pytest.approx(
        totals["all"]["max_impact_velocity_m_s"], rel=1e-5)
    assert rows["pm"]["impacts_window"] == "" and rows["pm"]["peak_force_window_n"] == ""


def test_a_small_rattle_map(tmp_path):
    """2 speeds x 1 load of the CONV-CS design: it strikes at 150 rpm, not at 600 rpm."""
    path = tmp_path / "map.toml"
    path.write_text(textwrap.dedent(f"""
        [study]
        name = "rattle_map"
        [study.overrides]
        "simulation.end_time" = 1.0
        "analysis.steady_from" = 0.6
        "excitation.ramp_time" = 0.3
        [map]
        speed_rpm = [150.0, 600.0]
        load = [0.25]
        at_limit = "simulate"
        [[cases]]
        model = "{MODELS / 'cirelli_morphologies' / 'cs_conv_order1.toml'}"
        name = "cs"
        label = "CONV-CS"
    """))
    study = load_study(path)
    run = run_study(study, tmp_path / "out", workers=2, progress=False)
    files = write_report(run)
    assert files["map_rattle"].is_file() and files["map_rattle"].stat().st_size > 0
    with open(files["map_csv"], newline="") as fh:
        rows = {float(r["speed_rpm"]): r for r in csv.DictReader(fh)}
    slow = next(c for c in study.cases if c.values["rotor.speed_rpm"] == 150.0)
    reference = simulate(slow.spec, progress=False)  # the point's own full run
    end = float(reference.diagnostics_time[-1])
    expected = [i for i in rattle(reference, phases=[("window", 0.6, end)]).impacts if i.start_s >= 0.6]
    assert expected, "the slow point strikes its slot ends"
    assert float(rows[150.0]["impacts"]) == len(expected)
    assert float(rows[150.0]["impacts_per_s"]) == pytest.approx(len(expected) / (end - 0.6), rel=1e-12)
    assert float(rows[150.0]["max_impact_velocity_m_s"]) == max(i.velocity_m_s for i in expected)
    assert rows[600.0]["impacts"] == "0.0" and rows[600.0]["max_impact_velocity_m_s"] == "", \
        "no impact at 600 rpm: count 0, no velocity"
    assert "map_rattle.png" in (tmp_path / "out" / "report.md").read_text()


def test_a_startup_case_gives_the_rattle_of_its_start_idle_and_stop(tmp_path):
    """The start-up with elastomer end stops, cut to 1.2 s with the key-off at 1 s: the
    metrics per phase of :func:`cpva_mbs.analysis.startup.startup_phases`."""
    from cpva_mbs.analysis.startup import startup_phases

    path = tmp_path / "startup.toml"
    path.write_text(textwrap.dedent(f"""
        [study]
        name = "rattle_startup"
        analysis = "startup"
        [study.overrides]
        "simulation.end_time" = 1.2
        "analysis.phases" = [0.4, 0.8]
        "rotor.stop.key_off_time" = 1.0
        [[cases]]
        model = "{MODELS / 'zeng_dmf_startup' / 'startup_stop_cpva.toml'}"
        name = "stops"
    """))
    run = run_study(load_study(path), tmp_path / "out", workers=1, progress=False)
    write_report(run, figures=False)
    s = run.summaries["stops"]
    stored, _ = ResultCache(tmp_path / "out" / "results").load(s["case_key"])
    phases = startup_phases(stored)
    assert [p[0] for p in phases] == ["start", "idle", "stop"]
    assert [(p["name"], p["start_s"], p["end_s"]) for p in s["rattle"]["phases"]] == phases
    report = rattle(stored, phases=phases)
    assert report.impacts, "the starter's kick drives the pendula into their stops"
    for pendulum in report.pendula:
        for name, _, _ in phases:
            assert s["rattle"]["pendula"][pendulum][name] == report.row(pendulum, name).to_dict()
    for name, start, end in phases:
        inside = [i for i in report.impacts if start <= i.start_s < end or (end == phases[-1][2] and i.start_s == end)]
        assert s["values_out"][f"impacts_{name}"] == len(inside)
    assert "| stops | start |" in (tmp_path / "out" / "report.md").read_text()


def test_the_shipped_rattle_map_simulates_the_strikes_at_low_speed():
    study = load_study(MODELS / "operating_range" / "study_rattle_map_cs.toml")
    grid = study.operating_map
    # two designs (weightless, and with gravity) on 8 speeds x 4 loads
    assert grid.at_limit == "simulate" and max(grid.speed_rpm) <= 600.0 and len(study.cases) == 64
    weights = {case.spec.gravity is not None for case in study.cases}
    assert weights == {True, False}
    assert {case.spec.gravity.acceleration for case in study.cases if case.spec.gravity is not None} == {9.80665}
    for case in study.cases:
        # at_limit = "simulate": the slots keep "auto", so a slot end hands over to the event model
        assert [g.contact_model for g in case.spec.absorbers] == ["auto"]
        assert case.spec.simulation.end_time == 2.0 and case.spec.rotor.inertia == 0.3
