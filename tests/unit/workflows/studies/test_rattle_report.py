"""Rattle in a study (cpva_mbs.workflows.studies.rattle_report): a case's rattle summary on a
built record of end-stop impacts with known approach speeds and contact stiffness, the report's
Rattle table (undefined values n/a, never 0), which result gives the metrics, and the
operating map's rattle columns and figure. No simulation runs here."""
from __future__ import annotations

import csv
import math
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest

from cpva_mbs.analysis.operating_map import OperatingMap
from cpva_mbs.analysis.rattle import rattle
from cpva_mbs.run.results import Result
from cpva_mbs.workflows.studies.rattle_report import (FLAT_KEYS, NO_CONTACT, NOT_STORED, RATTLE_HEADER, case_rattle,
                                                      compute_rattle, plot_rattle_map, rattle_rows, rattle_summary,
                                                      rattle_values)
from cpva_mbs.workflows.studies.table import StudyTable

matplotlib.use("Agg")

DT = 1e-5            # s, sample step
T_END = 1.0          # s
MASS = 0.5           # kg, the striking mass of every impact
CONTACT_TIME = 2e-3  # s: an elastic stop k = m (pi / T)^2 holds an impact for T = pi sqrt(m / k)
W = math.pi / CONTACT_TIME
STIFFNESS = MASS * W ** 2  # N/m
IMPACTS = {"p.0": [(0.2, 0.3), (0.7, 0.5)], "p.1": [(0.4, 0.2)]}  # pendulum -> (contact-law zero s, v m/s)
PHASES = [("start", 0.0, 0.5), ("stop", 0.5, T_END)]


def _stop_signals(t: np.ndarray, impacts: list[tuple[float, float]]) -> dict[str, np.ndarray]:
    """One pendulum's end-stop signals: approach at v, an elastic half-sine contact
    (x = v/w sin(w tau), F = k x) of duration T, recession at v; 1 mm clear elsewhere."""
    x = np.full_like(t, -1e-3)
    rate = np.zeros_like(t)
    for t0, v in impacts:
        tau = t - t0
        near = np.abs(tau - CONTACT_TIME / 2) < 0.01
        inside = (tau > 0) & (tau < CONTACT_TIME)
        x[near] = np.where(tau[near] <= 0, v * tau[near],
                           np.where(inside[near], v / W * np.sin(W * tau[near]), -v * (tau[near] - CONTACT_TIME)))
        rate[near] = np.where(tau[near] <= 0, v, np.where(inside[near], v * np.cos(W * tau[near]), -v))
    force = STIFFNESS * np.maximum(x, 0.0)
    return {"cap_penetration": x, "cap_penetration_rate": rate, "cap_force": force,
            "contact_state": np.where(x > 0, 3.0, 0.0)}


def built_result() -> Result:
    """A Result with a rotor at 100 rad/s and three swing channels: pendula p.0 and p.1 with
    end stops (:data:`IMPACTS`), p.2 without contact diagnostics."""
    t = np.arange(int(round(T_END / DT)) + 1) * DT
    extra = {f"{p}.stop.{name}": values for p, impacts in IMPACTS.items()
             for name, values in _stop_signals(t, impacts).items()}
    names = ["rotor", "p.0", "p.1", "p.2"]
    q = np.column_stack([100.0 * t, *[0.1 * np.sin(20 * t + k) for k in range(3)]])
    q_t = np.column_stack([np.full_like(t, 100.0), *[2.0 * np.cos(20 * t + k) for k in range(3)]])
    channels = {n: {"unit": "rad", "terms": [[i, 1.0]]} for i, n in enumerate(names)}
    return Result(time=t, q=q, q_t=q_t, q_tt=np.zeros_like(q), coordinate_names=names, channels=channels,
                  roles={"swing": names[1:]}, meta={"status": "complete", "title": "built"}, extra=extra)


@pytest.fixture(scope="module")
def summary():
    return compute_rattle(built_result(), PHASES)


def test_totals_are_the_built_impacts(summary):
    totals = summary["totals"]
    for phase, start, end in PHASES:
        struck = [(p, v) for p, impacts in IMPACTS.items() for t0, v in impacts if start <= t0 < end]
        top = max(v for _, v in struck)
        assert totals[phase]["impacts"] == len(struck)
        assert totals[phase]["impacts_per_s"] == pytest.approx(len(struck) / (end - start), rel=1e-12)
        # the approach speed before the contact is v exactly
        assert totals[phase]["max_impact_velocity_m_s"] == pytest.approx(top, rel=1e-9)
        # elastic contact: peak force k * v / w = m w v (sampled within 0.1 %)
        assert totals[phase]["peak_force_n"] == pytest.approx(MASS * W * top, rel=1e-3)
        # impulse of an elastic impact: 2 m v each
        assert totals[phase]["total_impulse_n_s"] == pytest.approx(sum(2 * MASS * v for _, v in struck), rel=2e-3)
        # nearly nothing is lost by an elastic stop: well under 1 % of the kinetic energy
        assert abs(totals[phase]["energy_lost_j"]) < 0.01 * sum(0.5 * MASS * v ** 2 for _, v in struck)
    assert summary["unmonitored"] == ["p.2"], "a pendulum without contact diagnostics is listed, not counted"
    assert set(summary["pendula"]) == {"p.0", "p.1"}
    assert summary["pendula"]["p.0"]["stop"]["impact_count"] == 1
    assert summary["pendula"]["p.0"]["stop"]["max_impact_velocity_m_s"] == pytest.approx(0.5, rel=1e-9)


def test_the_summary_is_rattle_of_the_result_and_flat_values_name_each_phase(summary):
    report = rattle(built_result(), phases=PHASES)
    assert summary == rattle_summary(report)
    flat = rattle_values(summary)
    assert set(flat) == {name.format(phase=p) for p, _, _ in PHASES for _, name in FLAT_KEYS}
    assert flat["impacts_start"] == 2 and flat["impacts_stop"] == 1
    assert flat["max_impact_velocity_stop_m_s"] == summary["totals"]["stop"]["max_impact_velocity_m_s"]
    assert flat["peak_force_start_n"] == report.row("p.0", "start").peak_force_n  # p.0 strikes harder than p.1
    assert rattle_values(None) == {} and rattle_values({"undefined": "why"}) == {}


def test_a_phase_without_impacts_has_count_zero_and_undefined_maxima():
    quiet = compute_rattle(built_result(), [("early", 0.0, 0.1)])["totals"]["early"]
    assert quiet["impacts"] == 0 and quiet["impacts_per_s"] == 0.0
    assert quiet["max_impact_velocity_m_s"] is None and quiet["peak_force_n"] is None


def test_which_result_gives_the_metrics():
    def never():
        raise AssertionError("the phases are asked for only to compute the metrics")

    full = built_result()
    assert case_rattle(full, lambda: PHASES) == compute_rattle(full, PHASES)
    stored = {"totals": {"all": {"impacts": 3}}}
    compact = SimpleNamespace(meta={"rattle": stored}, extra=full.extra, is_compact=True)
    assert case_rattle(compact, never) is stored, "a compact result's metrics are those the worker stored with it"
    without = SimpleNamespace(meta={}, extra={"p.0.stop.cap_force": np.zeros(3)}, is_compact=True)
    assert case_rattle(without, never) == {"undefined": NOT_STORED}, "a compact history gives no impacts: n/a"
    none = SimpleNamespace(meta={}, extra={"rotor.torque": np.zeros(3)}, is_compact=False)
    assert case_rattle(none, never) is None and compute_rattle(none, PHASES) is None


def test_a_record_too_short_for_the_metrics_gives_its_reason_not_a_failure():
    t = np.array([0.0])
    names = ["rotor", "p.0"]
    short = Result(time=t, q=np.zeros((1, 2)), q_t=np.zeros((1, 2)), q_tt=np.zeros((1, 2)), coordinate_names=names,
                   channels={n: {"unit": "rad", "terms": [[i, 1.0]]} for i, n in enumerate(names)},
                   roles={"swing": ["p.0"]}, meta={"status": "complete"},
                   extra={f"p.0.stop.{k}": np.zeros(1) for k in ("cap_force", "cap_penetration", "contact_state")})
    assert compute_rattle(short, [("all", 0.0, 1.0)]) == {
        "undefined": "rattle metrics: the record needs at least two samples, got 1"}
    assert rattle_values(compute_rattle(short, [("all", 0.0, 1.0)])) == {}


def test_the_rattle_table_shows_na_for_undefined_values(summary):
    quiet = compute_rattle(built_result(), [("early", 0.0, 0.1)])
    summaries = {"struck": {"status": "complete", "rattle": summary},
                 "quiet": {"status": "complete", "rattle": quiet},
                 "pm": {"status": "complete"},
                 "old": {"status": "complete", "rattle": {"undefined": NOT_STORED}},
                 "broken": {"status": "failed", "error": "diverged"}}
    table = StudyTable.from_summaries(summaries)
    rows, notes = rattle_rows(table, summaries)
    by = {(r[0], r[1]): r for r in rows}
    assert all(len(r) == len(RATTLE_HEADER) for r in rows)
    start = by[("struck", "start")]
    assert start[2] == "2" and float(start[3]) == 4.0
    assert float(start[4]) == pytest.approx(0.3, rel=1e-3)
    assert float(start[5]) == pytest.approx(MASS * W * 0.3, rel=2e-3)
    assert start[7] == "955-955"  # 100 rad/s at every onset
    assert by[("quiet", "early")][2:] == ["0", "0", "n/a", "n/a", "0", "n/a"], "no impact: maxima n/a, count 0"
    assert by[("pm", "n/a")][2:] == ["n/a"] * 6 and by[("old", "n/a")][2:] == ["n/a"] * 6
    assert by[("broken", "failed")][2:] == ["n/a"] * 6
    assert f"pm: {NO_CONTACT}." in notes and f"old: {NOT_STORED}." in notes
    assert any(n.startswith("struck: no contact diagnostics for p.2") for n in notes)


def _map(impacts, velocity, status=None):
    """A one-design map on 3 speeds x 2 loads with the given rattle (load-major lists)."""
    speeds, loads = [100.0, 200.0, 400.0], [0.5, 1.0]
    rows = []
    for i, load in enumerate(loads):
        for j, speed in enumerate(speeds):
            k = i * len(speeds) + j
            rows.append({"group": "CS", "speed_rpm": speed, "load": load, "percent": 50.0,
                         "status": (status or {}).get(k, "complete"), "max_swing": 1.0 if impacts[k] else 0.5,
                         "swing_limit": 1.0, "impacts": impacts[k],
                         "impacts_per_s": None if impacts[k] is None else impacts[k] / 2.0,
                         "max_impact_velocity_m_s": velocity[k]})
    return OperatingMap.from_rows(rows, "rattle map")


def test_the_map_writes_rattle_columns_when_known_and_reads_them_back(tmp_path):
    omap = _map([12, 4, 0, 30, 10, None], [0.4, 0.2, None, 0.6, 0.3, None])
    with open(omap.to_csv(tmp_path / "map.csv"), newline="") as fh:
        read = list(csv.DictReader(fh))
    assert list(read[0])[-3:] == ["impacts", "impacts_per_s", "max_impact_velocity_m_s"]
    cells = {(float(r["speed_rpm"]), float(r["load"])): r for r in read}
    assert cells[(100.0, 0.5)]["impacts"] == "12.0" and cells[(100.0, 0.5)]["impacts_per_s"] == "6.0"
    assert cells[(400.0, 0.5)]["impacts"] == "0.0" and cells[(400.0, 0.5)]["max_impact_velocity_m_s"] == ""
    assert cells[(400.0, 1.0)]["impacts"] == "", "unknown impacts: an empty cell, never 0"
    back = OperatingMap.from_csv(tmp_path / "map.csv")
    for name in ("impacts", "impacts_per_s", "max_impact_velocity_m_s"):
        np.testing.assert_array_equal(getattr(back, name), getattr(omap, name), err_msg=name)
    np.testing.assert_array_equal(omap.quantity("max_impact_velocity"), omap.max_impact_velocity_m_s)
    # undefined: the impacts are not known; a point without impacts is defined (nothing struck)
    np.testing.assert_array_equal(omap.undefined("max_impact_velocity")[0],
                                  [[False, False, False], [False, False, True]])
    # a map without any known rattle keeps its columns as before
    plain = _map([None] * 6, [None] * 6)
    assert not plain.has_rattle and "impacts" not in plain.csv_header()


def test_the_rattle_figure_marks_quiet_struck_and_undefined_points():
    omap = _map([12, 4, 0, 30, 10, None], [0.4, 0.2, None, 0.6, 0.3, None], status={3: "saturated"})
    fig = plot_rattle_map(omap)
    ax = fig.axes[0]
    by_gid = {a.get_gid(): a for a in [*ax.lines, *ax.collections] if a.get_gid()}
    quiet = by_gid["no-impacts:CS"].get_xydata()
    np.testing.assert_array_equal(quiet, [[400.0, 50.0]])
    assert by_gid["undefined:CS"].get_xydata().tolist() == [[400.0, 100.0]]
    # the points whose swing reached the limit keep their colour (a dot over the red x)
    struck = by_gid["struck:CS"].get_offsets()
    assert sorted(map(tuple, np.asarray(struck).tolist())) == [(100.0, 50.0), (200.0, 50.0), (200.0, 100.0)]
    import matplotlib.pyplot as plt

    plt.close(fig)
