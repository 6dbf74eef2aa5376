"""Roller contact events (:mod:`cpva_mbs.analysis.contact_events`) on synthetic signals whose
answers are known in closed form: a train of half-sine end-cap impacts (count, approach
speeds, peak forces, impulses = the half sine's integral within the trapezoidal rule's error),
a lift-off followed by a landing on a parabolic flight, sliding intervals of known length,
missing signals, window clipping, a run without events; the timeline figure draws headless
and the summary round-trips through strict JSON."""
from __future__ import annotations

import json
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cpva_mbs.analysis.contact_events import (CAP_OUT_OF_REACH, ContactEvents, contact_events,  # noqa: E402
                                              contact_events_from_arrays, roller_names)
from cpva_mbs.run.results import Result  # noqa: E402

R = "roller_slot[0].0.A"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# -- synthetic signals -------------------------------------------------------------------------
# A train of end-cap impacts: free approach at v (linear gap), a penalty contact of stiffness
# K that is a half sine of the penetration, pen = v/w sin(w (t - t0)) on [t0, t0 + pi/w], and
# free rebound at -v. The force K pen peaks at F0 = K v / w and integrates to 2 K v / w^2.
H_CAP = 2e-5  # s
W = 2.0 * math.pi * 250.0  # rad/s: a 2 ms contact, 100 samples
K = 2e5  # N/m
ONSETS = (0.1003, 0.40071, 0.70017)  # s, off the grid
SPEEDS = (0.05, 0.12, 0.2)  # m/s
STATIC_FORCE = 10.0  # N on the outer edge throughout


def _cap_train():
    t = np.arange(50001) * H_CAP
    gap = np.full(t.shape, CAP_OUT_OF_REACH)
    rate = np.zeros(t.shape)
    for t0, v in zip(ONSETS, SPEEDS):
        t1 = t0 + math.pi / W
        before = (t >= t0 - 0.02) & (t < t0)
        during = (t >= t0) & (t <= t1)
        after = (t > t1) & (t <= t1 + 0.02)
        gap[before], rate[before] = v * (t[before] - t0), v
        gap[during], rate[during] = v / W * np.sin(W * (t[during] - t0)), v * np.cos(W * (t[during] - t0))
        gap[after], rate[after] = -v * (t[after] - t1), -v
    signals = {
        f"{R}.cap_penetration": gap,
        f"{R}.cap_penetration_rate": rate,
        f"{R}.cap_force": K * np.maximum(gap, 0.0),
        f"{R}.penetration": np.full(t.shape, 1e-6),
        f"{R}.penetration_rate": np.zeros(t.shape),
        f"{R}.normal_force": np.full(t.shape, STATIC_FORCE),
        f"{R}.slip_velocity": np.zeros(t.shape),
        f"{R}.contact_state": np.where(gap > 0, 3.0, 0.0),
    }
    return t, signals


def _trapezoid_bound(f0: float, h: float) -> float:
    """Trapezoidal-rule error bound for a half sine f0 sin(W s) on [0, pi/W] sampled at step h,
    integrated between the zero samples around it: the curvature (|f''| <= f0 W^2) over the
    interval, plus the two segments across the kinks at onset and separation (slope f0 W:
    at most f0 W h^2 / 8 each)."""
    return f0 * W**2 * (math.pi / W + 2 * h) * h**2 / 12 + 2 * f0 * W * h**2 / 8


# A lift-off and a landing: the outer penetration DELTA (static deflection), then a parabolic
# flight pen = DELTA - A (t - TL)(TR - t) on [TL, TR], rate A (2 t - TL - TR); it leaves the
# edge at MID - S and lands at MID + S, S = sqrt(D^2 - DELTA / A).
H = 1e-4  # s
DELTA, A, TL, TR = 1e-6, 4e-3, 0.3, 0.6
MID, D = 0.5 * (TL + TR), 0.5 * (TR - TL)
S = math.sqrt(D**2 - DELTA / A)
KN = 1e7  # N/m: 10 N static


def _landing(*, start_lifted: bool = False):
    t = np.arange(10001) * H
    flight = (t >= TL) & (t <= TR)
    pen = np.full(t.shape, DELTA)
    rate = np.zeros(t.shape)
    pen[flight] = DELTA - A * (t[flight] - TL) * (TR - t[flight])
    rate[flight] = A * (2 * t[flight] - TL - TR)
    if start_lifted:  # off the edge for the first 0.05 s, at 1 mm/s toward it
        early = t < 0.05
        pen[early], rate[early] = 1e-3 * (t[early] - 0.05), 1e-3
    signals = {
        f"{R}.penetration": pen,
        f"{R}.penetration_rate": rate,
        f"{R}.normal_force": KN * np.maximum(pen, 0.0),
        f"{R}.slip_velocity": np.zeros(t.shape),
        f"{R}.contact_state": np.where(pen <= 0, 2.0, 0.0),
    }
    return t, signals


def _sliding():
    """Rolling, sliding on samples [2000, 5000) and [7000, 7500), lifted on [8000, 8100)."""
    t = np.arange(10001) * H
    state = np.zeros(t.shape)
    state[2000:5000] = 1.0
    state[7000:7500] = 1.0
    state[8000:8100] = 2.0
    return t, {f"{R}.contact_state": state, f"{R}.slip_velocity": np.where(state == 1, 0.01, 0.0),
               f"{R}.normal_force": np.full(t.shape, STATIC_FORCE)}


def _states(events: ContactEvents, roller: str = R) -> list[tuple[str, float, float]]:
    return list(events.rollers[roller].states)


# -- cap impacts -------------------------------------------------------------------------------
def test_a_half_sine_cap_impact_train_gives_each_impact_its_speed_peak_and_impulse():
    t, signals = _cap_train()
    events = contact_events_from_arrays(t, signals)
    roller = events.rollers[R]
    assert roller.impact_count == 3 and [i.kind for i in roller.impacts] == ["cap"] * 3
    for impact, t0, v in zip(roller.impacts, ONSETS, SPEEDS):
        f0 = K * v / W
        t1 = t0 + math.pi / W
        assert impact.velocity_m_s == v  # the stored rate at the last free sample: the approach speed
        assert t0 < impact.start_s <= t0 + H_CAP + 1e-12
        assert t1 <= impact.end_s <= t1 + H_CAP + 1e-12 and not impact.clipped
        # a sample lies within h/2 of the crest
        assert f0 * (1 - (W * H_CAP) ** 2 / 8) <= impact.peak_force_n <= f0 * (1 + 1e-12)
        assert abs(impact.impulse_n_s - 2 * K * v / W**2) <= _trapezoid_bound(f0, H_CAP)
    assert roller.max_impact_velocity_m_s == max(SPEEDS)
    assert roller.peak_force_n == pytest.approx(K * max(SPEEDS) / W, rel=(W * H_CAP) ** 2 / 8)
    impacts = [s for s in roller.states if s[0] == "impact"]
    assert [(s, e) for _, s, e in impacts] == [(i.start_s, i.end_s) for i in roller.impacts]
    assert roller.lifted_time_s == 0.0 and roller.sliding_time_s == 0.0


def test_without_a_stored_rate_the_approach_speed_is_the_gradient_of_the_gap():
    """Central differences at the last free sample span one contact sample: the error is
    below v (W h)^2 / 12, ~1e-4 relative."""
    t, signals = _cap_train()
    del signals[f"{R}.cap_penetration_rate"]
    roller = contact_events_from_arrays(t, signals).rollers[R]
    assert [i.velocity_m_s for i in roller.impacts] == pytest.approx(SPEEDS, rel=1e-3)


def test_a_cap_gap_jumping_from_out_of_reach_gives_no_speed_instead_of_a_spike():
    t = np.arange(1001) * H
    gap = np.full(t.shape, CAP_OUT_OF_REACH)
    gap[500:520] = 1e-6  # straight from "no cap in reach" into contact
    (impact,) = contact_events_from_arrays(t, {f"{R}.cap_penetration": gap}).rollers[R].impacts
    assert impact.kind == "cap" and math.isnan(impact.velocity_m_s)
    assert math.isnan(impact.peak_force_n) and math.isnan(impact.impulse_n_s)  # no cap force stored


# -- lift-off and landing ----------------------------------------------------------------------
def test_a_lift_off_then_a_landing_is_one_impact_at_the_approach_rate():
    t, signals = _landing()
    roller = contact_events_from_arrays(t, signals).rollers[R]
    (landing,) = roller.impacts  # the contact at t = 0 follows no separation: not an impact
    k0 = int(np.searchsorted(t, landing.start_s))
    assert landing.kind == "landing"
    assert MID + S < landing.start_s <= MID + S + H + 1e-12
    assert landing.velocity_m_s == pytest.approx(A * (2 * t[k0 - 1] - TL - TR), rel=1e-12)
    assert abs(landing.velocity_m_s - 2 * A * S) <= 2 * A * H  # the crossing speed, within one step
    assert roller.max_impact_velocity_m_s == landing.velocity_m_s
    # the contact lasts to the record's end; its impulse carries the static load meanwhile
    assert landing.clipped and landing.end_s == t[-1]
    exact = KN * DELTA * (t[-1] - (MID + S)) - KN * A * (D**2 * (D - S) - (D**3 - S**3) / 3)
    assert landing.impulse_n_s == pytest.approx(exact, abs=1e-4)
    assert landing.peak_force_n == pytest.approx(KN * DELTA)
    assert roller.lifted_time_s == pytest.approx(2 * S, abs=2 * H)
    assert [s[0] for s in roller.states] == ["rolling", "lifted", "rolling"]
    assert roller.states[1][2] == landing.start_s  # the lifted interval ends where the landing starts


def test_a_roller_that_starts_off_its_edge_lands_once_more():
    t, signals = _landing(start_lifted=True)
    roller = contact_events_from_arrays(t, signals).rollers[R]
    assert [i.kind for i in roller.impacts] == ["landing", "landing"]
    assert roller.impacts[0].velocity_m_s == pytest.approx(1e-3)
    assert roller.impacts[0].end_s == pytest.approx(MID - S, abs=H)  # it ends at the lift-off


# -- states ------------------------------------------------------------------------------------
def test_sliding_and_lifted_times_are_the_lengths_of_their_intervals():
    t, signals = _sliding()
    events = contact_events_from_arrays(t, signals)
    roller = events.rollers[R]
    assert roller.sliding_time_s == pytest.approx(0.35, abs=1e-12)
    assert roller.lifted_time_s == pytest.approx(0.01, abs=1e-12)
    expected = [("rolling", 0.0, 0.2), ("sliding", 0.2, 0.5), ("rolling", 0.5, 0.7), ("sliding", 0.7, 0.75),
                ("rolling", 0.75, 0.8), ("lifted", 0.8, 0.81), ("rolling", 0.81, 1.0)]
    assert [s[0] for s in roller.states] == [e[0] for e in expected]
    assert [x for s in roller.states for x in s[1:]] == pytest.approx([x for e in expected for x in e[1:]], abs=1e-12)
    assert roller.impact_count == 0 and not roller.states_derived
    assert roller.peak_force_n == STATIC_FORCE


def test_a_window_clips_the_states_exactly_and_keeps_the_impacts_with_onsets_inside():
    t, signals = _sliding()
    events = contact_events_from_arrays(t, signals, start=0.25005, end=0.72)
    assert events.window == (0.25005, 0.72)
    roller = events.rollers[R]
    assert roller.sliding_time_s == pytest.approx((0.5 - 0.25005) + (0.72 - 0.7), abs=1e-12)
    assert roller.lifted_time_s == 0.0
    assert roller.states[0] == ("sliding", 0.25005, pytest.approx(0.5)) and roller.states[-1][1:] == (
        pytest.approx(0.7), 0.72)
    assert contact_events_from_arrays(t, signals, start=-1.0, end=5.0).window == (0.0, float(t[-1]))

    t, signals = _cap_train()
    end = 0.701  # inside the third contact (0.70017-0.70217 s)
    roller = contact_events_from_arrays(t, signals, start=0.3, end=end).rollers[R]
    second, third = roller.impacts  # the first, before the window, is left out
    assert second.start_s == pytest.approx(ONSETS[1], abs=H_CAP) and not second.clipped
    assert third.clipped and third.end_s == end
    f0 = K * SPEEDS[2] / W
    last = t[t <= end][-1]  # the impulse runs up to the window's last sample
    assert third.impulse_n_s == pytest.approx(f0 / W * (1 - math.cos(W * (last - ONSETS[2]))), abs=f0 * H_CAP)
    assert third.peak_force_n == pytest.approx(f0 * math.sin(W * (last - ONSETS[2])), rel=1e-9)
    assert roller.states[-1] == ("impact", third.start_s, end)


# -- missing signals ---------------------------------------------------------------------------
def test_penetration_alone_gives_the_landing_and_derived_states():
    """No rates, forces or states: np.gradient of the parabola is exact at the last free
    sample (central differences of a quadratic), no force -> NaN peak and impulse, rolling
    and sliding not told apart -> NaN sliding time."""
    t, full = _landing()
    roller = contact_events_from_arrays(t, {f"{R}.penetration": full[f"{R}.penetration"]}).rollers[R]
    (landing,) = roller.impacts
    k0 = int(np.searchsorted(t, landing.start_s))
    assert landing.velocity_m_s == pytest.approx(A * (2 * t[k0 - 1] - TL - TR), rel=1e-9)
    assert math.isnan(landing.peak_force_n) and math.isnan(landing.impulse_n_s) and math.isnan(roller.peak_force_n)
    assert roller.states_derived and [s[0] for s in roller.states] == ["contact", "lifted", "contact"]
    assert math.isnan(roller.sliding_time_s)
    assert roller.lifted_time_s == contact_events_from_arrays(t, full).rollers[R].lifted_time_s


def test_states_alone_give_no_impacts_and_an_undefined_impact_speed():
    t, signals = _sliding()
    del signals[f"{R}.normal_force"]
    roller = contact_events_from_arrays(t, signals).rollers[R]
    assert roller.impact_count == 0 and roller.impacts == ()
    assert math.isnan(roller.max_impact_velocity_m_s) and math.isnan(roller.peak_force_n)
    assert roller.sliding_time_s == pytest.approx(0.35, abs=1e-12)


def test_a_cap_force_without_a_cap_gap_still_times_and_integrates_the_impact():
    t, signals = _cap_train()
    for key in ("cap_penetration", "cap_penetration_rate"):
        del signals[f"{R}.{key}"]
    roller = contact_events_from_arrays(t, signals).rollers[R]
    assert roller.impact_count == 3 and all(math.isnan(i.velocity_m_s) for i in roller.impacts)
    for impact, v in zip(roller.impacts, SPEEDS):
        assert abs(impact.impulse_n_s - 2 * K * v / W**2) <= _trapezoid_bound(K * v / W, H_CAP)
    assert math.isnan(roller.max_impact_velocity_m_s)


def test_a_roller_with_only_a_slip_signal_has_unknown_states():
    t = np.arange(101) * H
    roller = contact_events_from_arrays(t, {f"{R}.slip_velocity": np.zeros(t.shape)}).rollers[R]
    assert roller.states == (("unknown", 0.0, float(t[-1])),)
    assert math.isnan(roller.sliding_time_s) and math.isnan(roller.lifted_time_s) and roller.impact_count == 0


# -- a run without events ----------------------------------------------------------------------
def test_a_rolling_only_run_has_no_events_and_says_so():
    t = np.arange(2001) * H
    signals = {f"{R}.penetration": np.full(t.shape, DELTA), f"{R}.normal_force": np.full(t.shape, KN * DELTA),
               f"{R}.slip_velocity": np.zeros(t.shape), f"{R}.contact_state": np.zeros(t.shape)}
    events = contact_events_from_arrays(t, signals)
    roller = events.rollers[R]
    assert roller.impact_count == 0 and math.isnan(roller.max_impact_velocity_m_s)  # NaN, not 0
    assert roller.sliding_time_s == 0.0 and roller.lifted_time_s == 0.0
    assert roller.states == (("rolling", 0.0, float(t[-1])),)
    assert roller.peak_force_n == pytest.approx(KN * DELTA)
    out = events.to_dict()
    assert out["rollers"][R]["max_impact_velocity_m_s"] is None and out["impact_count"] == 0
    assert "n/a" in events.table()


# -- result entry point, names, validation -----------------------------------------------------
def _result(t, extra, meta=None, extra_time=None):
    n = len(t)
    return Result(time=t, q=np.zeros((n, 0)), q_t=np.zeros((n, 0)), q_tt=np.zeros((n, 0)), coordinate_names=[],
                  channels={}, roles={}, meta=meta or {}, extra=extra, extra_time=extra_time)


def test_contact_events_reads_a_result_on_its_diagnostics_time():
    t, signals = _cap_train()
    expected = contact_events_from_arrays(t, signals, start=0.2).to_dict()
    events = contact_events(_result(t, signals, {"title": "toy"}), start=0.2)
    assert events.to_dict() == expected and events.title == "toy"
    coarse = t[::10]  # the coordinates on another axis: extra_time is the one read
    assert contact_events(_result(coarse, signals, extra_time=t), start=0.2).to_dict() == expected


def test_a_run_without_rollers_gives_none_and_a_compact_run_is_refused():
    t = np.arange(11) * H
    assert contact_events(_result(t, {"dmf_torque": np.zeros(11)})) is None
    compact = _result(t, {f"{R}.normal_force": np.zeros(11)}, {"history": {"kind": "compact"}})
    with pytest.raises(ValueError, match="full-history"):
        contact_events(compact)


def test_roller_names_are_the_prefixes_of_the_known_signals():
    keys = [f"{R}.cap_penetration_rate", "roller_slot[0].0.B.penetration", f"{R}.stick", "dmf_torque",
            "roller_slot[0].1.A.contact_state"]
    assert roller_names(keys) == [R, "roller_slot[0].0.B", "roller_slot[0].1.A"]


def test_bad_inputs_are_refused():
    t = np.arange(11) * H
    with pytest.raises(ValueError, match="shape"):
        contact_events_from_arrays(t, {f"{R}.penetration": np.zeros(10)})
    with pytest.raises(ValueError, match="empty window"):
        contact_events_from_arrays(t, {}, start=0.5)
    with pytest.raises(ValueError, match="increasing"):
        contact_events_from_arrays(t[::-1], {})


# -- output ------------------------------------------------------------------------------------
def _two_rollers():
    t, cap = _cap_train()
    lands_at = np.full(t.shape, 1e-6)
    lands_at[20000:20500] = -1e-6  # lifted 10 ms from 0.4 s, then lands
    other = "roller_slot[0].0.B"
    signals = {**cap, f"{other}.penetration": lands_at, f"{other}.normal_force": KN * np.maximum(lands_at, 0.0),
               f"{other}.contact_state": np.where(lands_at <= 0, 2.0, 0.0)}
    return contact_events_from_arrays(t, signals, title="toy"), other


def test_to_dict_round_trips_through_strict_json():
    events, other = _two_rollers()
    out = events.to_dict()
    assert json.loads(json.dumps(out, allow_nan=False)) == out
    assert out["impact_count"] == 4 and out["rollers"][other]["impacts"][0]["kind"] == "landing"
    landing = out["rollers"][other]["impacts"][0]
    assert landing["velocity_m_s"] == pytest.approx(2e-6 / (2 * H_CAP))  # central difference: 2 um over 2 steps
    assert out["max_impact_velocity_m_s"] == max(SPEEDS)


def test_the_table_has_one_row_per_roller():
    events, other = _two_rollers()
    lines = events.table().splitlines()
    assert "max impact velocity [m/s]" in lines[1] and "peak force [N]" in lines[1]
    rows = {line.split()[0]: line.split()[1:] for line in lines[2:]}
    assert set(rows) == {R, other}
    assert rows[R][0] == "3" and float(rows[R][1]) == pytest.approx(max(SPEEDS)) and rows[other][0] == "1"
    assert float(rows[other][4]) == pytest.approx(0.01, abs=1e-9)  # lifted [s]


def test_the_timeline_draws_the_analysis_intervals_and_onsets_headless():
    events, other = _two_rollers()
    fig = events.plot()
    assert isinstance(fig, matplotlib.figure.Figure)
    (ax,) = fig.axes
    onsets = {line.get_gid(): list(line.get_xdata()) for line in ax.lines}
    assert onsets[f"impacts:cap:{R}"] == [i.start_s for i in events.rollers[R].impacts]
    assert onsets[f"impacts:landing:{other}"] == [events.rollers[other].impacts[0].start_s]
    gids = {c.get_gid() for c in ax.collections}
    assert {f"states:rolling:{R}", f"states:impact:{R}", f"states:lifted:{other}"} <= gids
    assert [tick.get_text() for tick in ax.get_yticklabels()] == [other, R]  # the first roller on top
    fig.canvas.draw()

    fig2, given = plt.subplots()
    assert events.plot(given) is fig2
    empty = contact_events_from_arrays(np.arange(3) * H, {})
    assert empty.rollers == {} and "(no contacts)" in empty.table()
    empty.plot().canvas.draw()


# -- end stops -----------------------------------------------------------------------------------
STOP = "point_mass[0].0.stop"


def _stop_and_roller():
    """The cap train as a pendulum's end stops store it (cap signals and contact_state, no
    outer edge), beside the lifting roller of :func:`_two_rollers`."""
    t, cap = _cap_train()
    stop = {f"{STOP}.{k}": cap[f"{R}.{k}"] for k in ("cap_force", "cap_penetration", "cap_penetration_rate")}
    stop[f"{STOP}.contact_state"] = np.where(cap[f"{R}.cap_penetration"] > 0, 3.0, 0.0)
    _, other = _two_rollers()
    lands_at = np.full(t.shape, 1e-6)
    lands_at[20000:20500] = -1e-6
    roller = {f"{other}.penetration": lands_at, f"{other}.normal_force": KN * np.maximum(lands_at, 0.0),
              f"{other}.contact_state": np.where(lands_at <= 0, 2.0, 0.0)}
    return contact_events_from_arrays(t, {**stop, **roller}, title="toy"), other


def test_an_end_stop_strikes_like_a_cap_and_has_no_sliding_or_lifted_time():
    events, other = _stop_and_roller()
    stop, cap = events.rollers[STOP], contact_events_from_arrays(*_cap_train()).rollers[R]
    assert [i.to_dict() for i in stop.impacts] == [i.to_dict() for i in cap.impacts]  # the same strikes
    assert math.isnan(stop.sliding_time_s) and math.isnan(stop.lifted_time_s)
    assert events.rollers[other].lifted_time_s == pytest.approx(0.01, abs=1e-9)  # a roller keeps its states
    out = json.loads(json.dumps(events.to_dict(), allow_nan=False))
    assert out["rollers"][STOP]["sliding_time_s"] is None and out["rollers"][STOP]["lifted_time_s"] is None
    assert out["rollers"][other]["sliding_time_s"] == 0.0


def test_the_table_says_contact_events_and_prints_n_a_for_a_stop():
    events, other = _stop_and_roller()
    lines = events.table().splitlines()
    assert lines[0] == f"toy: contact events, 0-{events.window[1]:.6g} s"
    assert lines[1].split()[:2] == ["contact", "impacts"]
    rows = {line.split()[0]: line.split()[1:] for line in lines[2:]}
    assert set(rows) == {STOP, other}
    assert rows[STOP][0] == "3" and rows[STOP][-2:] == ["n/a", "n/a"]  # sliding, lifted
    assert rows[other][-2:] == ["0", "0.01"]
