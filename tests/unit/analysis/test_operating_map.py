"""OperatingMap: rows onto the speed x load grid, drop-below speeds against the closed-form
crossing of an analytic attenuation, saturation speeds of a built saturated region, the CSV
and row round trips, duplicates and missing points. Synthetic rows, no simulation."""
from __future__ import annotations

import csv
import math
import random

import numpy as np
import pytest

from cpva_mbs.analysis.operating_map import STATUSES, OperatingMap

SPEEDS = np.arange(400.0, 1201.0, 50.0)  # rpm, step H
H = 50.0
LOADS = np.array([0.05, 0.25, 0.5, 0.75, 1.0, 3.0])
LIMIT = 0.6  # rad, the CONV-CS design's swing limit


def pm_percent(speed, load):
    """%Att of the synthetic "PM" design: 100 - 30 L (700/rpm)^2 (concave, increasing in speed)."""
    return 100.0 - 30.0 * load * (700.0 / speed) ** 2


def cs_percent(speed, load):
    return 100.0 - 20.0 * load * (600.0 / speed) ** 2


def swing(speed, load):
    """Largest swing, rad: 0.5 L (700/rpm)^2 (torque over centrifugal stiffness ~ L / speed^2)."""
    return 0.5 * load * (700.0 / speed) ** 2


def rows(shuffle=True, stop_at_limit=True):
    """PM (no limit) and CONV-CS (limit 0.6 rad): a run that reaches the limit is "saturated" and,
    with ``stop_at_limit``, reports the limit as its largest swing (it stopped there)."""
    out = []
    for s in SPEEDS:
        for load in LOADS:
            p = pm_percent(s, load)
            out.append({"group": "PM", "speed_rpm": s, "load": load, "percent": p,
                        "orderwise_percent": {"1": p - 5.0, "2": p + 1.0}, "max_swing": swing(s, load),
                        "swing_limit": None, "status": "complete"})
            sw = swing(s, load)
            sat = sw >= LIMIT
            out.append({"group": "CONV-CS", "speed_rpm": s, "load": load, "percent": cs_percent(s, load),
                        "orderwise_percent": {"1": cs_percent(s, load) - 2.0, "2": cs_percent(s, load)},
                        "max_swing": min(sw, LIMIT) if stop_at_limit else sw, "swing_limit": LIMIT,
                        "status": "saturated" if sat and stop_at_limit else "complete",
                        "max_friction_use": 0.1 * load, "min_normal_force_n": 50.0 / (1 + load)})
    if shuffle:
        # PM first appears first: the design order is the order given, not alphabetical
        first, rest = out[0], out[1:]
        random.Random(3).shuffle(rest)
        out = [first, *rest]
    return out


def interpolation_tolerance(a, bracket_lo, bracket_hi):
    """Upper bound of (linear-interpolated crossing - true crossing) for f = 100 - a / s^2.

    On [s_j, s_j+h] the chord p of f differs from f by at most h^2/8 max|f''| = h^2/8 * 6a/s_j^4;
    since f is increasing, the crossing of p is off by at most that over min f' = 2a/s_{j+1}^3.
    (f is concave, so the chord lies under f and the interpolated crossing is never early.)"""
    h = bracket_hi - bracket_lo
    return (h ** 2 / 8 * 6 * a / bracket_lo ** 4) / (2 * a / bracket_hi ** 3)


def test_from_rows_places_every_row_on_the_sorted_grid():
    m = OperatingMap.from_rows(rows(), title="synthetic")
    assert m.groups == ("PM", "CONV-CS"), "designs keep the order given"
    np.testing.assert_array_equal(m.speed_rpm, SPEEDS)
    np.testing.assert_array_equal(m.load, LOADS)
    S, L = np.meshgrid(SPEEDS, LOADS)  # (n_load, n_speed), as the map's [load, speed]
    assert m.percent.shape == (2, len(LOADS), len(SPEEDS))
    np.testing.assert_allclose(m.percent[0], pm_percent(S, L), rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.percent[1], cs_percent(S, L), rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.orderwise["1"][0], pm_percent(S, L) - 5.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.orderwise["2"][1], cs_percent(S, L), rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.quantity("order:1.0"), m.orderwise["1"], rtol=0, atol=0)
    assert np.isnan(m.swing_limit[0]) and m.swing_limit[1] == LIMIT
    # rows without rollers give NaN friction and normal force
    assert np.isnan(m.max_friction_use[0]).all() and np.isnan(m.min_normal_force[0]).all()
    np.testing.assert_allclose(m.max_friction_use[1], 0.1 * L, rtol=0, atol=1e-15)
    np.testing.assert_allclose(m.min_normal_force[1], 50.0 / (1 + L), rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.quantity("max_swing_deg"), np.degrees(m.max_swing), rtol=1e-15)
    with pytest.raises(KeyError, match="orders"):
        m.quantity("order:7")
    with pytest.raises(KeyError, match="unknown"):
        m.quantity("torque")


def test_drop_below_matches_the_closed_form_crossing():
    m = OperatingMap.from_rows(rows())
    # PM: 100 - 30 L (700/s)^2 = 80 at s* = 700 sqrt(1.5 L); its order 1 (5 points lower)
    # reaches 80 where 30 L (700/s)^2 = 15, s* = 700 sqrt(2 L)
    for quantity, gap, coeff in (("percent", 20.0, 30.0), ("order:1", 15.0, 30.0)):
        got = m.drop_below("PM", 80.0, quantity)
        exact = 700.0 * np.sqrt(coeff / gap * LOADS)
        for i, load in enumerate(LOADS):
            if exact[i] < SPEEDS[0]:
                assert np.isnan(got[i]), f"{quantity} load {load}: never under 80 on the grid -> NaN, got {got[i]}"
            elif exact[i] > SPEEDS[-1]:
                assert got[i] == math.inf, f"{quantity} load {load}: under 80 at the top speed -> +inf, got {got[i]}"
            else:
                j = int(np.searchsorted(SPEEDS, exact[i])) - 1  # bracket [SPEEDS[j], SPEEDS[j+1]]
                tol = interpolation_tolerance(coeff * load * 700.0 ** 2, SPEEDS[j], SPEEDS[j + 1])
                assert tol < 4.0, "the grid is fine enough for the bound to mean something"
                assert -1e-9 <= got[i] - exact[i] <= tol, (
                    f"{quantity} load {load}: drop-below {got[i]:.4f} rpm vs exact {exact[i]:.4f} rpm "
                    f"(interpolation bound {tol:.3f} rpm)")
    # the three conventions appear on this grid: 0.05 never drops, 3.0 is under 80 at 1200 rpm
    assert np.isnan(m.drop_below("PM")[0]) and m.drop_below("PM")[-1] == math.inf


def test_drop_below_counts_saturated_and_missing_points_as_below():
    base = rows(shuffle=False)
    # PM at load 0.25 crosses 80 between 400 and 450 rpm; a failed run at 1000 rpm (no value)
    # is below the level, and no value there means the crossing is the next grid speed
    for r in base:
        if r["group"] == "PM" and r["load"] == 0.25 and r["speed_rpm"] == 1000.0:
            r["percent"], r["status"] = None, "failed"
    m = OperatingMap.from_rows(base)
    assert m.drop_below("PM")[1] == 1050.0, m.drop_below("PM")
    # CONV-CS at full load: saturated up to 600 rpm (swing 0.5 (700/600)^2 = 0.68 >= 0.6) but its
    # %Att 100 - 20 (600/s)^2 stays at or above 80 there: saturation alone puts 600 rpm below
    assert cs_percent(600.0, 1.0) >= 80.0
    assert m.drop_below("CONV-CS")[4] == 650.0, m.drop_below("CONV-CS")


def test_saturation_speed_of_a_built_saturated_region():
    # the swing reaches the 0.6 rad limit where 0.5 L (700/s)^2 >= 0.6, i.e. s <= 700 sqrt(L / 1.2)
    bound = 700.0 * np.sqrt(LOADS / 1.2)
    expected = np.array([SPEEDS[SPEEDS <= b].max() if (SPEEDS <= b).any() else np.nan for b in bound])
    S, L = np.meshgrid(SPEEDS, LOADS)
    region = swing(S, L) >= LIMIT
    assert region.any() and not region.all(), "the grid must straddle the boundary"
    for stop in (True, False):  # "saturated" status (run stopped) or swing_ratio >= 1 (run went on)
        m = OperatingMap.from_rows(rows(stop_at_limit=stop))
        np.testing.assert_array_equal(m.saturated[1], region, err_msg=f"stop_at_limit={stop}")
        np.testing.assert_array_equal(m.saturation_speed("CONV-CS"), expected)
        ratio = m.swing_ratio[1]
        np.testing.assert_allclose(ratio, np.minimum(swing(S, L), LIMIT if stop else np.inf) / LIMIT, rtol=1e-14)
    # the point mass has no limit: no ratio, never saturated, however large its swing
    assert np.isnan(m.swing_ratio[0]).all() and not m.saturated[0].any()
    assert swing(S, L).max() > LIMIT
    assert np.isnan(m.saturation_speed("PM")).all()
    with pytest.raises(KeyError, match="CONV-CS"):
        m.saturation_speed("DIV-T")


def _cell(text):
    return float(text) if text != "" else math.nan


def test_csv_and_row_round_trip(tmp_path):
    base = [r for r in rows() if not (r["group"] == "CONV-CS" and r["speed_rpm"] == 700.0 and r["load"] == 0.5)]
    for r in base:  # the speed a complete run kept, and where its orders were read
        if r["status"] == "complete":
            r.update(mean_speed_rpm=r["speed_rpm"] * (1.0 - 0.01 * r["load"]), speed_departure=0.01 * r["load"],
                     orders_in="angle" if r["group"] == "PM" else "time")
    m = OperatingMap.from_rows(base)
    path = m.to_csv(tmp_path / "map.csv")
    with open(path, newline="", encoding="utf-8") as fh:
        read = list(csv.DictReader(fh))
    assert len(read) == 2 * len(LOADS) * len(SPEEDS), "one row per (group, load, speed)"
    assert list(read[0]) == ["group", "speed_rpm", "load", "status", "saturated", "percent", "order_1_percent",
                             "order_2_percent", "max_swing_rad", "swing_limit_rad", "swing_ratio",
                             "max_friction_use", "min_normal_force_n", "percent_reason", "mean_speed_rpm",
                             "speed_departure", "orders_in"]
    by_key = {(r["group"], float(r["speed_rpm"]), float(r["load"])): r for r in read}
    for g, group in enumerate(m.groups):
        for i, load in enumerate(LOADS):
            for j, s in enumerate(SPEEDS):
                r = by_key[(group, s, load)]
                for column, array in (("percent", m.percent), ("order_1_percent", m.orderwise["1"]),
                                      ("max_swing_rad", m.max_swing), ("swing_ratio", m.swing_ratio),
                                      ("min_normal_force_n", m.min_normal_force)):
                    np.testing.assert_equal(_cell(r[column]), array[g, i, j], err_msg=f"{column} {group} {s} {load}")
                assert r["status"] == m.status[g, i, j]
                assert (r["saturated"] == "true") == bool(m.saturated[g, i, j])
                np.testing.assert_equal(_cell(r["swing_limit_rad"]), m.swing_limit[g])
                given = [b for b in base if (b["group"], b["speed_rpm"], b["load"]) == (group, s, load)]
                done = bool(given) and given[0]["status"] == "complete"
                np.testing.assert_equal(_cell(r["mean_speed_rpm"]), s * (1.0 - 0.01 * load) if done else np.nan)
                np.testing.assert_equal(_cell(r["speed_departure"]), 0.01 * load if done else np.nan)
                assert r["orders_in"] == (("angle" if group == "PM" else "time") if done else "")
    missing = by_key[("CONV-CS", 700.0, 0.5)]
    assert missing["status"] == "missing" and missing["percent"] == "", "a missing point is an empty cell"
    for back in (OperatingMap.from_csv(path), OperatingMap.from_rows(m.to_rows())):
        assert back.groups == m.groups
        for name in ("speed_rpm", "load", "percent", "max_swing", "swing_limit", "max_friction_use",
                     "min_normal_force", "status", "mean_speed_rpm", "speed_departure", "orders_in"):
            np.testing.assert_array_equal(getattr(back, name), getattr(m, name), err_msg=name)
        for label in m.orderwise:
            np.testing.assert_array_equal(back.orderwise[label], m.orderwise[label])


def test_duplicates_raise_and_missing_points_are_nan():
    base = rows(shuffle=False)
    with pytest.raises(ValueError, match="both design 'PM' at 400 rpm, load 0.05"):
        OperatingMap.from_rows([*base, dict(base[0])])
    conflicting = [dict(r) for r in base]
    conflicting[1]["swing_limit"] = 0.5
    with pytest.raises(ValueError, match="different swing limits"):
        OperatingMap.from_rows(conflicting)
    with pytest.raises(ValueError, match="'load'"):
        OperatingMap.from_rows([{"group": "PM", "speed_rpm": 500.0}])
    # the 1200 rpm column only for PM, and one CONV-CS point dropped: NaN and "missing"
    kept = [r for r in base if not (r["group"] == "CONV-CS" and (r["speed_rpm"] == 1200.0 or
                                                                   (r["speed_rpm"] == 900.0 and r["load"] == 1.0)))]
    m = OperatingMap.from_rows(kept)
    np.testing.assert_array_equal(m.speed_rpm, SPEEDS)
    assert (m.status[1, :, -1] == "missing").all() and np.isnan(m.percent[1, :, -1]).all()
    assert m.status[1, 4, SPEEDS.tolist().index(900.0)] == "missing"
    assert int((m.status == "missing").sum()) == len(LOADS) + 1
    assert set(np.unique(m.status)) <= set(STATUSES)
    # a missing top speed counts as below the level: +inf on every row of CONV-CS with data
    assert (m.drop_below("CONV-CS") == math.inf).all()
    # a grid given explicitly keeps a design without rows, all missing
    m2 = OperatingMap.from_rows(kept, groups=["DIV-T", "PM", "CONV-CS"])
    assert m2.groups == ("DIV-T", "PM", "CONV-CS") and (m2.status[0] == "missing").all()
    assert np.isnan(m2.drop_below("DIV-T")).all(), "a row without any data has no drop-below speed"
    with pytest.raises(ValueError, match="not on the map"):
        OperatingMap.from_rows(kept, groups=["PM"])


def test_summary_table_reports_each_design_and_load():
    m = OperatingMap.from_rows(rows())
    table = m.summary_table(80.0)
    lines = [line for line in table.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert len(lines) == 2 * len(LOADS), table
    for g, group in enumerate(m.groups):
        drop, sat = m.drop_below(group), m.saturation_speed(group)
        for i, load in enumerate(LOADS):
            cells = [c.strip() for c in lines[g * len(LOADS) + i].strip("|").split("|")]
            assert cells[:2] == [group, f"{100 * load:g}"], cells
            if math.isnan(drop[i]):
                assert cells[2].startswith("never"), cells
            elif math.isinf(drop[i]):
                assert cells[2].startswith("> 1200"), cells
            else:
                assert abs(float(cells[2]) - drop[i]) <= 0.5, cells
            assert cells[3] == ("none" if math.isnan(sat[i]) else f"{sat[i]:g}"), cells
            counts = [int(c) for c in cells[4].split("/")]
            assert sum(counts) == len(SPEEDS) and counts[1] == int((m.status[g, i] == "saturated").sum()), cells


def test_an_unknown_orders_in_is_refused_naming_the_row():
    bad = [dict(rows(shuffle=False)[0], orders_in="frequency")]
    with pytest.raises(ValueError, match=r"row 0 'orders_in': expected 'time' or 'angle', got 'frequency'"):
        OperatingMap.from_rows(bad)
