"""The rattle metrics in ``cpva-mbs startup`` (:mod:`cpva_mbs.cli.startup`) and in the study
table (:mod:`cpva_mbs.cli.study`) without a simulation: a start-up report built from synthetic
arrays (:func:`~cpva_mbs.analysis.startup.startup_metrics`) carries rattle metrics built from
end-stop signals with two known impacts (:func:`~cpva_mbs.analysis.rattle.rattle_from_arrays`);
the printed table, the JSON and the figures must show those impacts, a report without contacts
gets the one-line note and no rattle, the speed figure shades the stop, and the study table's
rattle columns are the sums and maxima of hand-made case summaries."""
from __future__ import annotations

import json
import math
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.patches import Rectangle

import cpva_mbs as cm
import cpva_mbs.workflows.startup as startup_workflow
from cpva_mbs.analysis.rattle import rattle_from_arrays
from cpva_mbs.analysis.startup import Phases, startup_metrics
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.cli.study import _table, rattle_headline
from cpva_mbs.workflows.startup import NOT_MONITORED, StartupRunReport

from .conftest import MODELS, PM1, synthetic_result

BASELINE = MODELS / "zeng_dmf_startup" / "startup_baseline.toml"
PENDULUM = "point_mass[0].0"
STOP = f"{PENDULUM}.stop"
PHASES = Phases(0.5, 1.5, 3.0, detected=False, key_off=2.5)
"""A 0-0.5 s, B 0.5-1.5 s, C 1.5-2.5 s, stop 2.5-3 s: rattle phases start 0-1.5, idle 1.5-2.5, stop 2.5-3 s."""
IMPACTS = ((0.20005, 0.5), (2.70005, 1.2))
"""(onset s, approach speed m/s) of the built impacts: one in the start, one in the stop."""
STIFFNESS = 1.0e5  # N/m, the built stop's linear force law
DURATION = 2.0e-3  # s, contact time of each built impact


def _stop_signals(t: np.ndarray) -> dict[str, np.ndarray]:
    """An end stop struck at each of :data:`IMPACTS`: the penetration rises at the approach
    speed v, falls back at -v after :data:`DURATION`, and rests at -10 mm between; force
    ``STIFFNESS * penetration`` in contact; state 3 in contact, 0 out."""
    pen = np.full_like(t, -0.01)
    for t0, v in IMPACTS:
        pen = np.maximum(pen, v * (0.5 * DURATION - np.abs(t - t0 - 0.5 * DURATION)))
    inside = pen > 0
    return {f"{STOP}.cap_penetration": pen, f"{STOP}.cap_force": STIFFNESS * np.where(inside, pen, 0.0),
            f"{STOP}.contact_state": np.where(inside, 3.0, 0.0)}


def _report(*, contacts: bool = True) -> StartupRunReport:
    """A start-up report of synthetic arrays (speed 40 + 30 t rad/s, order-2 accelerations)
    with :data:`PHASES`; with ``contacts`` the rattle of :func:`_stop_signals`, else the note."""
    rate = 4000.0
    t = np.arange(0.0, 3.0 + 0.5 / rate, 1.0 / rate)
    speed = 40.0 + 30.0 * t  # rad/s
    angle = 40.0 * t + 15.0 * t ** 2
    base = startup_metrics(t, angle, (speed, 300.0 * np.cos(2 * angle)), (speed, 60.0 * np.cos(2 * angle + 0.5)),
                           0.01 * np.sin(angle), PHASES)
    report = StartupRunReport(**{k: getattr(base, k) for k in base.__dataclass_fields__})
    report.title = "synthetic driveline"
    if contacts:
        report.rattle = rattle_from_arrays(t, _stop_signals(t), phases=PHASES.as_list(), speed_time=t, speed=speed,
                                           swing_labels=[PENDULUM], title=report.title)
    else:
        report.rattle_note = NOT_MONITORED
    return report


@pytest.fixture
def stub_run(monkeypatch):
    """``simulate_startup`` returns ``stub_run.report`` and a synthetic result, simulating nothing."""
    holder = SimpleNamespace(report=None)

    def run(model, **kwargs):
        return synthetic_result(cm.load_model(PM1), acceleration=1.0, swing=0.1, end_time=0.05), holder.report

    monkeypatch.setattr(startup_workflow, "simulate_startup", run)
    return holder


def test_the_rattle_table_and_json_show_the_built_impacts(stub_run, run_cli, tmp_path):
    stub_run.report = _report()
    code, stdout, stderr = run_cli("startup", BASELINE, "--out", tmp_path, "--no-plots", "--quiet")
    assert code == ExitCode.OK, stderr
    lines = stdout.splitlines()
    k = lines.index("rattle per pendulum and phase (end stops and roller contacts; n/a: undefined):")
    assert lines[k + 1].split()[:3] == ["pendulum", "phase", "impacts"]
    rows = {line.split()[1]: line.split() for line in lines[k + 2:k + 5]}
    assert all(r[0] == PENDULUM for r in rows.values()) and list(rows) == ["start", "idle", "stop"]
    # counts; largest velocity = the built approach speed; peak force = k * v * DURATION / 2
    for phase, (count, speed) in {"start": (1, 0.5), "idle": (0, None), "stop": (1, 1.2)}.items():
        row = rows[phase]
        assert int(row[2]) == count
        if speed is None:
            assert row[3] == row[4] == row[7] == "n/a" and row[-1] == "n/a"
            assert float(row[5]) == float(row[6]) == 0.0  # sums over no impact
        else:
            assert float(row[3]) == pytest.approx(speed, rel=1e-3) and float(row[4]) == pytest.approx(speed, rel=1e-3)
            # a triangular pulse: peak force k v D/2 (sampled within dt/2 of the apex: 10 %),
            # impulse k v D^2/4, and the elastic law returns what it stores (E lost ~ 0)
            assert float(row[7]) == pytest.approx(STIFFNESS * speed * DURATION / 2, rel=0.1)
            assert float(row[5]) == pytest.approx(STIFFNESS * speed * DURATION ** 2 / 4, rel=0.1)
            assert abs(float(row[6])) < 0.05 * 0.5 * STIFFNESS * (speed * DURATION / 2) ** 2
            onset = IMPACTS[0][0] if phase == "start" else IMPACTS[1][0]
            rpm = (40.0 + 30.0 * onset) * 30.0 / math.pi  # the speed at onset (one sample late at most)
            lo, hi = (float(v) for v in row[-1].split("-"))
            assert lo == hi and abs(lo - rpm) < 1.0
        assert row[8] == row[9] == "n/a"  # a stop only: no rolling contact to lift or slide
    written = json.loads((tmp_path / "startup.json").read_text())
    phases = written["rattle"]["pendula"][PENDULUM]["phases"]
    assert [p["name"] for p in written["rattle"]["phases"]] == ["start", "idle", "stop"]
    assert [phases[p]["impact_count"] for p in ("start", "idle", "stop")] == [1, 0, 1]
    assert phases["idle"]["max_impact_velocity_m_s"] is None and phases["idle"]["peak_force_n"] is None
    onsets = [i["start_s"] for i in written["rattle"]["impacts"]]
    assert onsets == pytest.approx([t0 for t0, _ in IMPACTS], abs=2.5e-4)  # the first sample in contact
    assert "rattle_note" not in written


def test_a_run_without_contacts_gets_the_note_and_no_rattle(stub_run, run_cli, tmp_path):
    stub_run.report = _report(contacts=False)
    code, stdout, stderr = run_cli("startup", BASELINE, "--out", tmp_path, "--json", "--quiet")
    assert code == ExitCode.OK, stderr
    data = json.loads(stdout)
    assert "rattle" not in data and data["rattle_note"] == "no end stops or roller contacts: impacts not monitored"
    assert [f.rsplit("/", 1)[1] for f in data["figures"]] == [
        "startup_dmf_angle.png", "startup_order2_speed.png", "startup_order2_time.png", "startup_speed.png"]
    code, stdout, _ = run_cli("startup", BASELINE, "--out", tmp_path, "--no-plots", "--quiet")
    assert code == ExitCode.OK
    assert [line for line in stdout.splitlines() if "rattle" in line] == [
        "rattle: no end stops or roller contacts: impacts not monitored"]


def test_the_figures_gain_the_impacts_and_the_swing_with_stops(stub_run, run_cli, tmp_path):
    stub_run.report = _report()
    code, stdout, stderr = run_cli("startup", BASELINE, "--out", tmp_path, "--json", "--quiet")
    assert code == ExitCode.OK, stderr
    names = ["startup_dmf_angle", "startup_impacts", "startup_order2_speed", "startup_order2_time", "startup_speed",
             "startup_swing_stops"]
    assert json.loads(stdout)["figures"] == [str(tmp_path / f"{n}.png") for n in names]
    assert all((tmp_path / f"{n}.png").stat().st_size > 0 for n in names)
    assert not list(tmp_path.glob("*.tmp*"))  # atomic writes leave no temporary file
    figures = {fig.get_label(): fig for fig in _report().plot()}
    raster = figures["startup_impacts"]
    onsets = [c for ax in raster.axes for c in ax.collections if c.get_gid() == f"impacts:time:{PENDULUM}"]
    assert sorted(onsets[0].get_offsets()[:, 0]) == pytest.approx([t0 for t0, _ in IMPACTS], abs=2.5e-4)


def test_the_speed_figure_shades_and_labels_the_stop():
    figures = {fig.get_label(): fig for fig in _report().plot()}
    for name in ("startup_speed", "startup_dmf_angle"):
        ax = figures[name].axes[0]
        (span,) = [p for p in ax.patches if p.get_gid() == "phase:stop"]
        x = ([span.get_x(), span.get_x() + span.get_width()] if isinstance(span, Rectangle)
             else np.asarray(span.get_xy())[:, 0])  # a Rectangle or, in older Matplotlib, a Polygon
        assert (min(x), max(x)) == pytest.approx((2.5, 3.0))
        assert "stop" in {text.get_text() for text in ax.texts}
        (line,) = [ln for ln in ax.lines if ln.get_label().startswith("key-off")]
        assert line.get_label() == "key-off at 2.500 s (fuel cut, governor off)"
        assert list(line.get_xdata()) == [2.5, 2.5]
    ax = figures["startup_order2_time"].axes[0]  # the order tracks end at the key-off: no stop drawn
    assert not [p for p in ax.patches if p.get_gid() == "phase:stop"]


# -- the study table -----------------------------------------------------------------------
def _totals(**phases) -> dict:
    return {"totals": {name: {"impacts": n, "max_impact_velocity_m_s": v} for name, (n, v) in phases.items()}}


def test_the_rattle_headline_sums_the_impacts_and_takes_the_largest_velocity():
    assert rattle_headline({"rattle": _totals(start=(3, 0.8), idle=(0, None), stop=(2, 1.1))}) == (5, 1.1)
    # "all" covers the run, which the "window" overlaps: it alone counts
    assert rattle_headline({"rattle": _totals(all=(4, 0.9), window=(1, 0.2))}) == (4, 0.9)
    assert rattle_headline({"rattle": {"undefined": "compact"}}) == (None, None)
    assert rattle_headline({"values_out": {"impacts_start": 2, "impacts_per_s_start": 4.0, "impacts_stop": 1,
                                           "max_impact_velocity_start_m_s": 0.4,
                                           "max_impact_velocity_stop_m_s": 0.7}}) == (3, 0.7)
    assert rattle_headline({"values_out": {"a_A1max": 1.0}}) is None
    assert rattle_headline({"rattle": _totals(start=(0, None))}) == (0, None)


def _study(analysis: str, summaries: dict):
    return SimpleNamespace(study=SimpleNamespace(operating_map=None, monte_carlo=None, analysis=analysis),
                           summaries=summaries)


def test_the_start_up_study_table_shows_the_rattle_columns():
    values = {"a_A1max": 1000.0, "a_A2max": 600.0}
    summaries = {"with_stops": {"status": "complete", "values_out": values,
                                "rattle": _totals(start=(3, 0.8), idle=(0, None), stop=(2, 1.1))},
                 "no_stops": {"status": "complete", "values_out": values},
                 "compact": {"status": "complete", "values_out": values, "rattle": {"undefined": "compact"}},
                 "broke": {"status": "failed", "error": "diverged"}}
    lines = _table(_study("startup", summaries)).splitlines()
    assert lines[0].split()[-4:] == ["impacts", "v", "max", "[m/s]"]
    rows = {line.split()[0]: line.split() for line in lines[1:]}
    assert rows["with_stops"][1:3] == ["1000", "600"] and rows["with_stops"][-2:] == ["5", "1.1"]
    assert rows["no_stops"][-2:] == ["n/a", "n/a"] and rows["compact"][-2:] == ["n/a", "n/a"]
    assert rows["with_stops"][3] == "n/a"  # a metric the summary does not hold
    assert rows["broke"] == ["broke", "failed:", "diverged"]


def test_the_attenuation_table_gains_the_columns_only_when_a_case_has_rattle():
    case = {"status": "complete", "attenuation_percent": 95.123, "paper_percent": 96.0,
            "orderwise_percent": {"1": 95.5}}
    plain = _table(_study("attenuation", {"a": case})).splitlines()
    assert plain[0].split() == ["case", "%Att", "paper", "order-wise"] and plain[1].split() == [
        "a", "95.12", "96.0", "o1:", "95.50"]
    lines = _table(_study("attenuation", {"a": case, "b": {**case, "rattle": _totals(all=(7, 0.25), window=(2, 0.1))}}))
    lines = lines.splitlines()
    assert lines[0].split() == ["case", "%Att", "paper", "impacts", "v", "max", "[m/s]", "order-wise"]
    assert lines[1].split() == ["a", "95.12", "96.0", "n/a", "n/a", "o1:", "95.50"]
    assert lines[2].split() == ["b", "95.12", "96.0", "7", "0.25", "o1:", "95.50"]
