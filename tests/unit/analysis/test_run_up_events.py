"""Run-up events (:func:`cpva_mbs.analysis.run_up.run_up_events` and its pure detectors), the
per-group swing and the order map (:func:`cpva_mbs.analysis.run_up.run_up_order_map`) on
synthetic data whose answer is known by construction: a jump put in at a known window, a
swing law crossing its limit at a closed-form speed, diagnostics crossing their thresholds at
closed-form times, a chirp with known order content."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.analysis.run_up import (RunUpEvent, jump_events, limit_events, mean_speed_at, run_up_events,
                                      run_up_order_map, run_up_orders, stop_event, threshold_events)
from cpva_mbs.core.units import RAD_S_TO_RPM
from cpva_mbs.model.labels import groups as groups_of

from tests.helpers.chirp import Chirp
from tests.helpers.group_models import group_model


def _sweep(n=60, lo=600.0, hi=1200.0):
    """Window centres (s) and mean speeds (rpm) of a linear sweep: consecutive windows are
    600/59 = 10.2 rpm apart, 0.8-1.7 % of the speed (inside the default 5 % step)."""
    speed = np.linspace(lo, hi, n)
    return np.linspace(3.0, 28.0, n), speed


# -- jumps ------------------------------------------------------------------------------------
def test_a_jump_put_in_at_a_known_window_is_found_at_its_speed():
    time, speed = _sweep()
    smooth = 5.0 * (speed / 600.0) ** -2  # a tuned pendulum's swing law: smooth, x0.25 over the sweep
    amplitude = smooth.copy()
    amplitude[31:] *= 2.0  # the jump: from window 31 on the level doubles
    events = jump_events(time, speed, {"order 1": amplitude})
    assert len(events) == 1, events
    (event,) = events
    assert event.kind == "jump" and event.quantity == "order 1"
    assert event.speed_rpm == speed[31] and event.time == time[31]
    # the ratio across the step: the doubling times the smooth law's change over one window
    assert event.value == pytest.approx(2.0 * (speed[30] / speed[31]) ** 2, rel=1e-12)
    assert "jumps up" in event.message and f"{speed[31]:.0f} rpm" in event.message


def test_a_smooth_sweep_gives_no_jump():
    """w^-2 and w^+2 change by < 1.018^2 = 1.04 per window here, far below 1.3."""
    time, speed = _sweep()
    series = {"order 1": 5.0 * (speed / 600.0) ** -2, "order 2": 0.3 * (speed / 600.0) ** 2,
              "swing point_mass[0]": 0.2 * (600.0 / speed) ** 2}
    assert jump_events(time, speed, series) == []


def test_a_jump_inside_a_window_is_one_event_with_the_total_ratio():
    """A level change half-way through window 20 gives that window the mean of both levels:
    two steps (1 -> 2, 2 -> 3 here) in the same direction, reported once at window 20."""
    time, speed = _sweep()
    values = np.ones_like(speed)
    values[20] = 2.0
    values[21:] = 3.0
    (event,) = jump_events(time, speed, {"swing roller_slot[0]": values},
                           groups={"swing roller_slot[0]": "roller_slot[0]"})
    assert event.speed_rpm == speed[20] and event.value == pytest.approx(3.0) and event.group == "roller_slot[0]"


def test_a_fall_is_a_jump_down_and_ratios_below_the_threshold_are_not():
    time, speed = _sweep()
    values = np.ones_like(speed)
    values[40:] = 1.0 / 1.5
    (event,) = jump_events(time, speed, {"swing": values})
    assert event.value == pytest.approx(1.0 / 1.5) and "jumps down by x1.5" in event.message
    values[40:] = 1.0 / 1.25  # a 25 % change: under the default 1.3
    assert jump_events(time, speed, {"swing": values}) == []
    assert len(jump_events(time, speed, {"swing": values}, jump_ratio=1.2)) == 1


def test_a_change_over_a_large_speed_step_is_not_a_jump():
    """Windows 10 % apart in speed (a fast sweep): a x1.5 change is not judged by default."""
    speed = 600.0 * 1.1 ** np.arange(8)
    time = np.arange(8.0)
    values = np.ones(8)
    values[4:] = 1.5
    assert jump_events(time, speed, {"order 1": values}) == []
    assert [e.speed_rpm for e in jump_events(time, speed, {"order 1": values}, speed_step=0.2)] == [speed[4]]


def test_small_values_do_not_jump_and_early_windows_are_skipped():
    time, speed = _sweep()
    residual = np.full_like(speed, 0.01)
    residual[30:] = 0.04  # x4, but far below 5 % of a bare amplitude of 10
    assert jump_events(time, speed, {"order 1": residual}, reference={"order 1": 10.0}) == []
    assert len(jump_events(time, speed, {"order 1": residual}, reference={"order 1": 0.1})) == 1
    assert jump_events(time, speed, {"order 1": residual}, start=time[31]) == []  # the pair straddles start


# -- limits -----------------------------------------------------------------------------------
def test_the_swing_reaches_its_limit_at_the_closed_form_speed():
    """A run-down 1000 -> 600 rpm with the swing of a fixed torque, 0.1 (1000/w)^2 rad: it
    reaches 0.2 rad at w = 1000/sqrt(2) = 707.1 rpm; the event is the first window at or
    below that speed."""
    time = np.linspace(3.0, 30.0, 80)
    speed = np.linspace(1000.0, 600.0, 80)
    swing = 0.1 * (1000.0 / speed) ** 2
    first = int(np.flatnonzero(speed <= 1000.0 / math.sqrt(2.0))[0])
    groups = {"roller_slot[0]": swing, "trapezoidal[1]": 0.5 * swing, "point_mass[2]": 3.0 * swing}
    limits = {"roller_slot[0]": 0.2, "trapezoidal[1]": 0.1, "point_mass[2]": None}
    absorbers = groups_of(group_model("roller_slot", "trapezoidal", "point_mass"))
    events = limit_events(time, speed, groups, limits, absorbers)
    assert [(e.kind, e.group) for e in events] == [("slot_end", "roller_slot[0]"), ("swing_limit", "trapezoidal[1]")]
    for e in events:
        assert e.speed_rpm == speed[first] and e.time == time[first] and e.value == pytest.approx(swing[first] * (
            1.0 if e.group == "roller_slot[0]" else 0.5))
    assert limit_events(time, speed, {"roller_slot[0]": swing}, {"roller_slot[0]": 0.5}) == []  # never reached


def test_a_roller_path_reaching_its_travel_is_reported_in_metres_of_arc():
    """A roller path's swing is the arc length s (m) and its limit ``max_travel`` (m): the
    travel 1 mm per window reaches 6 mm in window 6, reported in m; a slot end in rad."""
    time, speed = np.linspace(1.0, 10.0, 10), np.linspace(600.0, 1500.0, 10)
    travel = 1e-3 * np.arange(10)
    (path, slot) = limit_events(time, speed, {"roller_path[0]": travel, "roller_slot[1]": 50.0 * travel},
                                {"roller_path[0]": 0.006, "roller_slot[1]": 0.3},
                                groups_of(group_model("roller_path", "roller_slot")))
    assert (path.kind, path.group, path.time, path.value) == ("swing_limit", "roller_path[0]", time[6], travel[6])
    assert path.message == ("roller_path[0] reaches its swing limit (max |swing| 0.006 m >= 0.006 m) at 1200 rpm, "
                            "t = 7.000 s")
    assert slot.kind == "slot_end" and "(max |swing| 0.3 rad >= 0.3 rad)" in slot.message


# -- lift-off, slide ----------------------------------------------------------------------------
def test_lift_off_and_slide_start_where_the_diagnostics_cross_their_thresholds():
    """Normal force 50 - 10 t N: <= 0 from t = 5 s; friction use 0.125 t: >= 1 from t = 8 s;
    the mean speed is 600 + 20 t rpm, so the events sit at 700 and 760 rpm (to the 1 ms
    sampling: 0.02 rpm)."""
    t = np.arange(0.0, 10.0, 1e-3)
    speed_time, speed = t, 600.0 + 20.0 * t
    absorbers = groups_of(group_model("roller_slot"))
    (lift,) = threshold_events("lift_off", t, {"roller_slot[0].0.A": 50.0 - 10.0 * t}, below=0.0,
                               speed_time=speed_time, speed_rpm=speed, absorbers=absorbers)
    assert lift.time == pytest.approx(5.0, abs=1e-3) and lift.speed_rpm == pytest.approx(700.0, abs=0.02)
    assert lift.value == pytest.approx(50.0 - 10.0 * t[-1]) and lift.group == "roller_slot[0]"
    assert lift.pendulum == "roller_slot[0].0.A"
    # the group is the model's whose label starts the roller's name: none without the model's groups
    assert threshold_events("lift_off", t, {"roller_slot[0].0.A": 50.0 - 10.0 * t}, below=0.0,
                            speed_time=speed_time, speed_rpm=speed)[0].group is None
    (slide,) = threshold_events("slide", t, {"roller_slot[0].0.B": 0.125 * t}, above=1.0,
                                speed_time=speed_time, speed_rpm=speed)
    assert slide.time == pytest.approx(8.0, abs=1e-3) and slide.speed_rpm == pytest.approx(760.0, abs=0.02)
    # after the ramp only, and separate stretches further apart than merge_gap are two events
    force = np.where((t > 1.0) & (t < 2.0) | (t > 6.0) & (t < 6.5) | (t > 6.7) & (t < 7.0), -1.0, 10.0)
    found = threshold_events("lift_off", t, {"r": force}, below=0.0, start=1.5, speed_time=speed_time,
                             speed_rpm=speed, merge_gap=0.5)
    assert [round(e.time, 3) for e in found] == [1.501, 6.001]
    with pytest.raises(ValueError):
        threshold_events("slide", t, {"r": t}, speed_time=t, speed_rpm=speed)


def test_the_stop_of_a_run_is_an_event_of_its_kind():
    rolling = {"kind": "rolling", "pendulum": "roller_slot[0].0", "roller": "A", "condition": "slot_travel",
               "message": "roller A reaches its slot end"}
    absorbers = groups_of(group_model("roller_slot", "trapezoidal"))
    stop = stop_event(rolling, 5.9, 812.0, {"roller_slot[0]": 0.12}, absorbers)
    assert (stop.kind, stop.group, stop.value, stop.stopped_run) == ("slot_end", "roller_slot[0]", 0.12, True)
    four_bar = {"kind": "limit", "pendulum": "trapezoidal[1].0", "condition": "swing_limit", "message": "range"}
    assert (stop_event(four_bar, 1.0, 900.0, absorbers=absorbers).kind, stop.kind) == ("swing_limit", "slot_end")
    # a roller group's swing limit is its slot end, by the class of the model's group of that label
    slot_at_limit = {**rolling, "condition": "swing_limit"}
    assert stop_event(slot_at_limit, 1.0, 900.0, absorbers=absorbers).kind == "slot_end"
    assert stop_event(slot_at_limit, 1.0, 900.0).kind == "swing_limit"  # no groups given: the base class's
    lift = stop_event({**rolling, "condition": "normal_force", "roller": "B"}, 2.0, 700.0)
    assert (lift.kind, lift.pendulum) == ("lift_off", "roller_slot[0].0.B")
    assert stop_event({**rolling, "condition": "friction_use"}, 2.0, 700.0).kind == "slide"
    assert stop_event(None, 1.0, 700.0) is None and stop_event({"condition": "other"}, 1.0, 700.0) is None
    with pytest.raises(ValueError):
        RunUpEvent("overspeed", 0.0, 0.0, None, None, 0.0, "")


# -- a Result-like run-up ---------------------------------------------------------------------


def test_the_swing_per_group_and_its_limit():
    """Each group's window maximum is its own law's largest |swing| in the window, reached
    near the window's start (0.1 w0/w at the slowest point, within the one-cycle sampling)."""
    chirp = Chirp()
    out = run_up_orders(chirp, revolutions=8.0)
    assert set(out.group_swing_max) == {"roller_slot[0]", "point_mass[1]"}
    assert out.swing_limits == {"roller_slot[0]": 0.3, "point_mass[1]": None}
    w = out.speed_rpm / RAD_S_TO_RPM
    roller, mass = out.group_swing_max["roller_slot[0]"], out.group_swing_max["point_mass[1]"]
    # the window spans 8 revolutions: the speed changes by < 8 %, so the peak lies between the
    # laws at the window's mean speed and 10 % slower
    assert np.all(roller <= 0.1 * chirp.w0 / (0.9 * w)) and np.all(roller >= 0.1 * chirp.w0 / w * 0.99)
    np.testing.assert_allclose(mass, 0.5 * roller, rtol=1e-12)
    np.testing.assert_allclose(out.swing_max, roller, rtol=1e-12)


def test_run_up_events_reads_limits_diagnostics_and_the_stop():
    """The slot end put at 0.9 of the first window's swing is reached there; a roller whose
    normal force falls as 40 - 4 t N lifts off at t = 10 s, where the sweep (60 + 3.5 t rad/s)
    runs at 95 rad/s = 907 rpm; a stop record adds its event at the stop time, not twice."""
    chirp = Chirp()
    chirp.meta["swing_limits"]["roller_slot[0]"] = 0.09
    chirp.extra = {"roller_slot[0].0.A.normal_force": 40.0 - 4.0 * chirp.time,
                   "roller_slot[0].0.A.friction_use": np.full_like(chirp.time, 0.2)}
    orders = run_up_orders(chirp)
    events = run_up_events(orders, chirp)
    assert [e.kind for e in events] == ["slot_end", "lift_off"], events
    assert events[0].time == orders.time[0]
    assert events[1].time == pytest.approx(10.0, abs=2e-4)
    # the mean over the revolution about t = 10 s: a linear sweep's speed there to (a T / w)^2 ~ 1e-5,
    # and the first sample (2e-4 s) moves it by 7e-6
    assert events[1].speed_rpm == pytest.approx(95.0 * RAD_S_TO_RPM, rel=1e-4)
    chirp.meta["violation"] = {"condition": "slot_travel", "pendulum": "roller_slot[0].1", "message": "end",
                               "time": 15.0}
    assert [e.kind for e in run_up_events(orders, chirp, stopped_at=15.0)] == ["slot_end", "lift_off"]
    chirp.meta["violation"]["condition"] = "friction_use"
    last = run_up_events(orders, chirp, stopped_at=15.0)[-1]
    assert (last.kind, last.time, last.stopped_run) == ("slide", 15.0, True)


def test_mean_speed_at_is_the_revolution_about_the_time():
    """Linear sweep theta = w0 t + a t^2 / 2: the revolution centred (in angle) at t runs from
    t- to t+ with theta(t+-) = theta(t) +- pi (quadratic formula), mean speed 2 pi / (t+ - t-);
    at the record's end the last revolution, ending there."""
    chirp = Chirp()
    w0, a = chirp.w0, chirp.a

    def when(theta):
        return (-w0 + np.sqrt(w0**2 + 2.0 * a * theta)) / a

    at = np.array([0.5, 7.0, 13.3])
    centre = w0 * at + 0.5 * a * at**2
    expected = 2.0 * math.pi / (when(centre + math.pi) - when(centre - math.pi)) * RAD_S_TO_RPM
    # linear interpolation of 2e-4 s samples: the times are exact to ~(w dt)^2 / 8 of a step
    np.testing.assert_allclose(mean_speed_at(chirp.time, chirp.theta, at), expected, rtol=1e-6)
    end = chirp.time[-1]
    last = 2.0 * math.pi / (end - when(chirp.theta[-1] - 2.0 * math.pi)) * RAD_S_TO_RPM
    assert mean_speed_at(chirp.time, chirp.theta, end) == pytest.approx(last, rel=1e-6)


# -- order map --------------------------------------------------------------------------------
def test_order_map_of_a_chirp_recovers_the_orders_put_in():
    """Orders 0.5, 1, 1.375 and 2 with amplitude laws 2, 500/w, 1 and 0.001 w^2 rad/s^2 (on the
    1/8 grid: exact over 8 revolutions) and the ramp's constant acceleration; every other order
    of the grid is empty. Tolerance as for run_up_orders' chirp (0.3 %). An amplitude that
    changes linearly by dA over a window of N revolutions leaks dA / (2 pi N |k - j|) into
    order k (the integral of x exp(i (k - j) x) over whole periods); the empty orders stay
    below twice that (orders.py's dA / (pi N |k - j|)) summed over the four lines, plus
    1e-3 rad/s^2 for the resampling."""
    content = {0.5: lambda w: 2.0 + 0 * w, 1.0: lambda w: 500.0 / w, 1.375: lambda w: 1.0 + 0 * w,
               2.0: lambda w: 0.001 * w**2}
    chirp = Chirp(acc=lambda th, w: sum(f(w) * np.sin(o * th + 0.3 * o) for o, f in content.items()) + 3.5,
                   orders=(1.0,))
    out = run_up_order_map(chirp)
    np.testing.assert_allclose(out.orders, np.arange(1, 21) / 8.0)  # default top: 2.5 x order 1
    assert out.excitation_orders == (1.0,) and out.amplitude.shape == (len(out.time), 20)
    w = out.speed_rpm / RAD_S_TO_RPM
    for order, law in content.items():
        np.testing.assert_allclose(out.order(order), law(w), rtol=3e-3, err_msg=f"order {order}")
    half = 0.5 * chirp.a * 8.0 * 2.0 * math.pi / w  # speed change over half a window, rad/s
    for k, order in enumerate(out.orders):
        if any(abs(order - c) < 1e-9 for c in content):
            continue
        bound = sum(np.abs(law(w + half) - law(w - half)) / (math.pi * 8.0 * abs(order - c))
                    for c, law in content.items())
        assert np.all(out.amplitude[:, k] <= bound + 1e-3), (order, out.amplitude[:, k], bound)
    finer = run_up_order_map(chirp, revolutions=16.0, max_order=2.0)
    np.testing.assert_allclose(finer.orders, np.arange(1, 33) / 16.0)
    with pytest.raises(KeyError):
        out.order(0.3)


# -- swings beyond 90 deg and over the pivot ---------------------------------------------------
def test_a_pendulum_that_whirls_is_reported_past_90_deg_and_turning_over():
    """The point mass of the chirp swings as 0.5 t rad (a whirl): beyond pi/2 at t = pi s, over
    its pivot (pi) at t = 2 pi s, and up to 0.5 x 20 = 10 rad, i.e. (10 + pi) // (2 pi) = 2 turns;
    the rollers (0.1 rad) give no such event."""
    from cpva_mbs.analysis.run_up import QUARTER_TURN_RAD

    chirp = Chirp()
    chirp.swing[:, 2] = 0.5 * chirp.time
    orders = run_up_orders(chirp)
    events = run_up_events(orders, chirp)
    swings = [e for e in events if e.kind in ("past_90_deg", "turn_over")]
    assert [e.kind for e in swings] == ["past_90_deg", "turn_over"], events
    past, turn = swings
    dt = chirp.time[1] - chirp.time[0]
    assert past.time == pytest.approx(2.0 * QUARTER_TURN_RAD, abs=dt) and turn.time == pytest.approx(2.0 * math.pi, abs=dt)
    assert past.group == turn.group == "point_mass[1]" and turn.pendulum == "point_mass[1].0"
    peak = 0.5 * chirp.time[-1]
    assert turn.value == 2.0 and past.value == pytest.approx(peak)
    # the mean speed of the linear sweep there (the revolution about the time; the sweep's w(t))
    assert turn.speed_rpm == pytest.approx((chirp.w0 + chirp.a * 2.0 * math.pi) * RAD_S_TO_RPM, rel=1e-4)
    assert "turns over its pivot" in turn.message and "2 time(s)" in turn.message
    assert {e.kind for e in run_up_events(orders, Chirp())}.isdisjoint({"past_90_deg", "turn_over"})


def test_swing_events_judge_every_angle_group_and_skip_arc_lengths():
    """A swing of 3.5 rad reaches past pi once (one turn); a roller-path group's swing is an arc
    length in m and is not judged; a swing at exactly pi/2 is not beyond it."""
    from cpva_mbs.analysis.run_up import QUARTER_TURN_RAD, swing_events

    t = np.linspace(0.0, 1.0, 1001)
    ramp = 3.5 * t
    swing = np.column_stack([ramp, -ramp, np.full_like(t, QUARTER_TURN_RAD), 5.0 * t])
    groups = {"trapezoidal[0]": [0], "roller_slot[1]": [1], "point_mass[2]": [2], "roller_path[3]": [3]}
    names = ["trapezoidal[0].0", "roller_slot[1].0", "point_mass[2].0", "roller_path[3].0"]
    absorbers = groups_of(group_model("trapezoidal", "roller_slot", "point_mass", "roller_path"))
    events = swing_events(t, swing, groups, names, speed_time=t, speed_rpm=600.0 + 100.0 * t, absorbers=absorbers)
    got = {(e.group, e.kind): e for e in events}
    assert set(got) == {(g, k) for g in ("trapezoidal[0]", "roller_slot[1]") for k in ("past_90_deg", "turn_over")}
    first = np.flatnonzero(ramp > math.pi)[0]
    assert got["roller_slot[1]", "turn_over"].time == t[first] and got["roller_slot[1]", "turn_over"].value == 1.0
    assert got["trapezoidal[0]", "past_90_deg"].speed_rpm == pytest.approx(600.0 + 100.0 * t[np.flatnonzero(ramp > QUARTER_TURN_RAD)[0]])
