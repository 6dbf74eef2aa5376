"""Rattle metrics (:mod:`cpva_mbs.analysis.rattle`) on built signals whose impacts are known in
closed form.

The record (1 s, 20 us samples, rotor speed 100 - 50 t rad/s) holds:

* stop pendulum ``point_mass[0].0``: two one-degree-of-freedom half-sine impacts on its end stop
  (mass m, approach speed v, restitution e, contact time T): F0 = m w v (1+e)/2 with w = pi/T,
  the rate from the momentum balance m x'' = -F. Closed forms: impulse m v (1+e), energy lost
  1/2 m v^2 (1 - e^2), peak F0;
* stop pendulum ``trapezoidal[1].0``: a Hertz-like pulse F0 sin(w t)^(3/2) (its integral
  F0 T/pi * sqrt(pi) Gamma(5/4)/Gamma(7/4)), the rate from the momentum balance;
* stop pendulum ``point_mass[0].1``: in contact with its stop at the record's first sample
  (no impact) and never again;
* roller pendulum ``roller_slot[2].0``: rollers A and B on their edges from the start (no
  impact), sliding in overlapping intervals; A lifts off and lands (a plastic landing pulse
  while its carried load ramps up), the landing lasting to the record's end;
* ``point_mass[0].2``: a stored swing without contact signals (unmonitored).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.special import gamma

from cpva_mbs.analysis.rattle import normalise_phases, pendulum_of, rattle
from cpva_mbs.core.units import RAD_S_TO_RPM
from cpva_mbs.run.results import Result

DT = 2e-5
T_END = 1.0
W0, ALPHA = 100.0, -50.0  # rotor speed W0 + ALPHA t, rad/s
STOP = "point_mass[0].0"
HERTZ = "trapezoidal[1].0"
STUCK = "point_mass[0].1"
ROLLER = "roller_slot[2].0"
FREE = "point_mass[0].2"
IMPACTS = [  # (onset of the contact law's zero t0 s, m kg, v m/s, e, T s)
    (0.2, 0.5, 0.3, 0.6, 2e-3),
    (0.8, 0.5, 0.5, 0.4, 1.5e-3),
]
HERTZ_IMPACT = (0.45, 0.2, 0.4, 1.6e-3, 150.0)  # t0 s, m kg, v m/s, T s, F0 N (restitution about 0.67)
LANDING = (0.3, 0.32, 0.01, 0.02, 1e-3, 3.0)  # lift-off s, touch-down t0 s, m kg, v m/s, T s, carried load N
SLIDE_A, SLIDE_B = (0.1, 0.15), (0.12, 0.2)


def _time() -> np.ndarray:
    return np.arange(int(round(T_END / DT)) + 1) * DT


def _sine_impact(t: np.ndarray, t0: float, m: float, v: float, e: float, T: float):
    """Penetration, rate and force of a 1-DOF half-sine impact whose contact-law zero is t0:
    free approach at v before, the half-sine pulse on [t0, t0 + T], free recession at -e v after."""
    w = math.pi / T
    f0 = m * w * v * (1 + e) / 2
    tau = t - snap(t0)
    inside = (tau > 0) & (tau < T)
    force = np.where(inside, f0 * np.sin(w * np.clip(tau, 0, T)), 0.0)
    x_pulse = (v - f0 / (m * w)) * tau + f0 / (m * w * w) * np.sin(w * tau)
    rate_pulse = v - f0 / (m * w) * (1 - np.cos(w * tau))
    x_end = (v - f0 / (m * w)) * T
    x = np.where(tau <= 0, v * tau, np.where(tau < T, x_pulse, x_end - e * v * (tau - T)))
    rate = np.where(tau <= 0, v, np.where(tau < T, rate_pulse, -e * v))
    return x, rate, force, f0


def _near(t: np.ndarray, t0: float, span: float) -> np.ndarray:
    return (t > t0 - span) & (t < t0 + span)


def _stop_signals(t: np.ndarray) -> dict[str, np.ndarray]:
    x = np.full_like(t, -1e-3)
    rate = np.zeros_like(t)
    force = np.zeros_like(t)
    for t0, m, v, e, T in IMPACTS:
        xi, ri, fi, _ = _sine_impact(t, t0, m, v, e, T)
        window = _near(t, t0, 0.02)
        x[window], rate[window], force[window] = xi[window], ri[window], fi[window]
    return {f"{STOP}.stop.cap_penetration": x, f"{STOP}.stop.cap_penetration_rate": rate,
            f"{STOP}.stop.cap_force": force, f"{STOP}.stop.contact_state": np.where(x > 0, 3.0, 0.0)}


def _hertz_signals(t: np.ndarray) -> dict[str, np.ndarray]:
    t0, m, v, T, f0 = HERTZ_IMPACT
    w = math.pi / T
    tau = t - snap(t0)
    inside = (tau > 0) & (tau < T)
    force = np.where(inside, f0 * np.sin(w * np.clip(tau, 0, T)) ** 1.5, 0.0)
    # momentum balance m x'' = -F: the rate integrated on a grid 50 x finer than the samples
    fine = np.linspace(0.0, T, 50 * int(round(T / DT)) + 1)
    pulse = f0 * np.sin(w * fine) ** 1.5
    lost = np.r_[0.0, np.cumsum(0.5 * (pulse[1:] + pulse[:-1]) * np.diff(fine))] / m
    rate = np.where(tau <= 0, v, v - np.interp(tau, fine, lost))
    return {f"{HERTZ}.stop.cap_force": force, f"{HERTZ}.stop.cap_penetration_rate": rate,
            f"{HERTZ}.stop.contact_state": np.where(force > 0, 3.0, 0.0)}


def _stuck_signals(t: np.ndarray) -> dict[str, np.ndarray]:
    x = np.where(t < 0.05, 1e-5 * (1 - t / 0.05), -1e-4)
    return {f"{STUCK}.stop.cap_penetration": x, f"{STUCK}.stop.cap_penetration_rate": np.gradient(x, t),
            f"{STUCK}.stop.cap_force": np.maximum(x, 0.0) * 1e6, f"{STUCK}.stop.contact_state": np.where(x > 0, 3.0, 0.0)}


def _landing_force(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roller A's edge force and rate around the landing: a plastic 1-DOF pulse (e = 0:
    F0 = m w v / 2) and the carried load ramping up over the pulse, F_c (1 - cos w tau) / 2."""
    _, t_land, m, v, T, load = LANDING
    w = math.pi / T
    f0 = m * w * v / 2
    tau = t - snap(t_land)
    inside = (tau > 0) & (tau < T)
    c = np.cos(w * np.clip(tau, 0, T))
    force = np.where(inside, f0 * np.sin(w * np.clip(tau, 0, T)) + load * (1 - c) / 2, np.where(tau >= T, load, 0.0))
    rate = np.where(tau <= 0, v, np.where(inside, v * (1 + c) / 2, 0.0))
    return force, rate


def _roller_signals(t: np.ndarray) -> dict[str, np.ndarray]:
    lift, t_land = LANDING[:2]
    state_a = np.zeros_like(t)
    state_a[(t >= SLIDE_A[0] - 1e-9) & (t < SLIDE_A[1] - 1e-9)] = 1
    lifted = (t >= lift - 1e-9) & (t <= t_land + 1e-9)
    state_a[lifted] = 2
    force_a, rate_a = _landing_force(t)
    force_a = np.where(t < lift - 1e-9, LANDING[5], force_a)
    rate_a = np.where(t < lift - 1e-9, 0.0, rate_a)
    state_b = np.zeros_like(t)
    state_b[(t >= SLIDE_B[0] - 1e-9) & (t < SLIDE_B[1] - 1e-9)] = 1
    a, b = f"{ROLLER}.A", f"{ROLLER}.B"
    return {f"{a}.penetration": np.where(lifted, -1e-6, 1e-6), f"{a}.penetration_rate": rate_a,
            f"{a}.normal_force": force_a, f"{a}.contact_state": state_a,
            f"{b}.penetration": np.full_like(t, 1e-6), f"{b}.penetration_rate": np.zeros_like(t),
            f"{b}.normal_force": np.full_like(t, LANDING[5]), f"{b}.contact_state": state_b}


def built_result(t: np.ndarray | None = None, extra: dict | None = None, *, rotor: bool = True) -> Result:
    """A Result of the built record: rotor (speed W0 + ALPHA t) and five swing channels."""
    t = _time() if t is None else t
    if extra is None:
        extra = {**_stop_signals(t), **_hertz_signals(t), **_stuck_signals(t), **_roller_signals(t)}
    names = (["rotor"] if rotor else []) + [STOP, STUCK, FREE, HERTZ, ROLLER]
    q = [W0 * t + ALPHA * t ** 2 / 2] if rotor else []
    q_t = [W0 + ALPHA * t] if rotor else []
    q_tt = [np.full_like(t, ALPHA)] if rotor else []
    for k in range(5):
        q.append(0.1 * np.sin(20 * t + k))
        q_t.append(2.0 * np.cos(20 * t + k))
        q_tt.append(-40.0 * np.sin(20 * t + k))
    channels = {n: {"unit": "rad", "terms": [[i, 1.0]]} for i, n in enumerate(names)}
    return Result(time=t, q=np.column_stack(q), q_t=np.column_stack(q_t), q_tt=np.column_stack(q_tt),
                  coordinate_names=names, channels=channels, roles={"swing": names[1 if rotor else 0:]},
                  meta={"status": "complete", "title": "built"}, extra=extra)


def rpm(t: float) -> float:
    return (W0 + ALPHA * t) * RAD_S_TO_RPM


def snap(t0: float) -> float:
    """The sample time nearest ``t0``: a contact law's zero lies on a sample (out of contact)."""
    return float(_time()[int(round(t0 / DT))])


def onset(t0: float) -> float:
    """The first sample after a contact law's zero at (the sample nearest) t0: the onset."""
    return float(_time()[int(round(t0 / DT)) + 1])


@pytest.fixture(scope="module")
def report():
    return rattle(built_result())


@pytest.fixture(scope="module")
def phased():
    return rattle(built_result(), phases=[("start", 0.0, 0.5), ("stop", 0.5, T_END)])


# -- one impact: closed forms --------------------------------------------------------------
@pytest.mark.parametrize("k", [0, 1])
def test_half_sine_impact_matches_the_closed_forms(report, k):
    t0, m, v, e, T = IMPACTS[k]
    mine = report.impacts_of(STOP)
    assert len(mine) == 2
    i = mine[k]
    f0 = m * (math.pi / T) * v * (1 + e) / 2
    assert i.kind == "stop" and i.contact == f"{STOP}.stop"
    assert i.start_s == pytest.approx(onset(t0), abs=1e-12)
    assert i.velocity_m_s == pytest.approx(v, rel=1e-12)
    assert i.impulse_n_s == pytest.approx(m * v * (1 + e), rel=2e-4)
    assert i.energy_j == pytest.approx(0.5 * m * v ** 2 * (1 - e ** 2), rel=2e-4)
    assert i.peak_force_n == pytest.approx(f0, rel=1e-5)
    assert i.speed_rpm == pytest.approx(rpm(onset(t0)), rel=1e-12)
    # the 1-DOF identity: energy lost = J (v_in + v_out) / 2 with the signed exit rate -e v
    assert i.energy_j == pytest.approx(0.5 * i.impulse_n_s * (v - e * v), rel=5e-4)


def test_hertz_like_pulse_impulse_and_energy(report):
    t0, m, v, T, f0 = HERTZ_IMPACT
    (i,) = report.impacts_of(HERTZ)
    impulse = f0 * T / math.pi * math.sqrt(math.pi) * gamma(1.25) / gamma(1.75)
    assert i.start_s == pytest.approx(onset(t0), abs=1e-12)
    assert i.velocity_m_s == pytest.approx(v, rel=1e-12)
    assert i.impulse_n_s == pytest.approx(impulse, rel=1e-3)
    v_out = v - impulse / m
    assert 0 < -v_out < v  # it rebounds, and loses energy
    assert i.energy_j == pytest.approx(0.5 * m * (v ** 2 - v_out ** 2), rel=2e-3)
    assert i.peak_force_n == pytest.approx(f0, rel=1e-4)


def test_a_contact_at_the_first_sample_is_no_impact(report):
    row = report.row(STUCK)
    assert row.impact_count == 0
    for value in (row.max_impact_velocity_m_s, row.rms_impact_velocity_m_s, row.max_impulse_n_s,
                  row.peak_force_n, *row.speed_band_rpm):
        assert math.isnan(value)
    assert row.total_impulse_n_s == 0.0 and row.energy_lost_j == 0.0
    # stops only: no rolling contact to lift off or slide
    assert math.isnan(row.lifted_time_s) and math.isnan(row.sliding_time_s)


def test_landing_after_lift_off(report):
    lift, t_land, m, v, T, load = LANDING
    (i,) = report.impacts_of(ROLLER)  # the rollers' contacts at the first sample are no impacts
    assert (i.kind, i.contact, i.clipped) == ("landing", f"{ROLLER}.A", True)
    assert i.start_s == pytest.approx(onset(t_land), abs=1e-12)
    assert i.velocity_m_s == pytest.approx(v, rel=1e-12)
    w = math.pi / T
    # plastic pulse m v, plus the load: ramp F_c T/2, then F_c to the record's end
    assert i.impulse_n_s == pytest.approx(m * v + load * T / 2 + load * (T_END - t_land - T), rel=1e-6)
    # the pulse's 1/2 m v^2, plus the ramping load over the rate v (1 + cos)/2: F_c v T / 8
    assert i.energy_j == pytest.approx(0.5 * m * v ** 2 + load * v * T / 8, rel=2e-4)
    # largest of a sin + b (1 - cos) (a = F0, b = F_c / 2): b + sqrt(a^2 + b^2), above the load
    a, b = m * w * v / 2, load / 2
    assert i.peak_force_n == pytest.approx(b + math.hypot(a, b), rel=1e-6)
    row = report.row(ROLLER)
    assert row.lifted_time_s == pytest.approx(onset(t_land) - lift, abs=1e-9)
    # union of A's and B's sliding: [0.1, 0.2), not the sum 0.05 + 0.08
    assert row.sliding_time_s == pytest.approx(SLIDE_B[1] - SLIDE_A[0], abs=1e-9)


# -- per pendulum and phase ------------------------------------------------------------------
def test_pendulum_statistics_over_the_whole_record(report):
    row = report.row(STOP, "all")
    (t1, m1, v1, e1, T1), (t2, m2, v2, e2, T2) = IMPACTS
    assert row.impact_count == 2
    assert row.max_impact_velocity_m_s == pytest.approx(max(v1, v2))
    assert row.rms_impact_velocity_m_s == pytest.approx(math.sqrt((v1 ** 2 + v2 ** 2) / 2))
    j1, j2 = m1 * v1 * (1 + e1), m2 * v2 * (1 + e2)
    assert row.total_impulse_n_s == pytest.approx(j1 + j2, rel=2e-4)
    assert row.max_impulse_n_s == pytest.approx(max(j1, j2), rel=2e-4)
    energy = 0.5 * m1 * v1 ** 2 * (1 - e1 ** 2) + 0.5 * m2 * v2 ** 2 * (1 - e2 ** 2)
    assert row.energy_lost_j == pytest.approx(energy, rel=2e-4)
    f1, f2 = (m * math.pi / T * v * (1 + e) / 2 for _, m, v, e, T in IMPACTS)
    assert row.peak_force_n == pytest.approx(max(f1, f2), rel=1e-5)
    # the speed falls: the later impact is the slower end of the band
    assert row.speed_band_rpm == pytest.approx((rpm(onset(t2)), rpm(onset(t1))), rel=1e-12)
    assert report.pendula == (STOP, STUCK, HERTZ, ROLLER)  # model (swing) order
    assert report.unmonitored == (FREE,)
    assert [i.start_s for i in report.impacts] == sorted(i.start_s for i in report.impacts)


def test_phase_split(phased):
    (t1, m1, v1, e1, _), (t2, m2, v2, e2, _) = IMPACTS
    start, stop = phased.row(STOP, "start"), phased.row(STOP, "stop")
    assert (start.impact_count, stop.impact_count) == (1, 1)
    assert start.max_impact_velocity_m_s == pytest.approx(v1) and stop.max_impact_velocity_m_s == pytest.approx(v2)
    assert start.rms_impact_velocity_m_s == pytest.approx(v1)
    assert start.speed_band_rpm == pytest.approx((rpm(onset(t1)),) * 2)
    assert stop.speed_band_rpm == pytest.approx((rpm(onset(t2)),) * 2)
    assert stop.energy_lost_j == pytest.approx(0.5 * m2 * v2 ** 2 * (1 - e2 ** 2), rel=2e-4)
    # the roller's landing, lift-off and sliding are all in "start"
    r_start, r_stop = phased.row(ROLLER, "start"), phased.row(ROLLER, "stop")
    assert (r_start.impact_count, r_stop.impact_count) == (1, 0)
    assert r_stop.lifted_time_s == 0.0 and r_stop.sliding_time_s == 0.0
    assert r_start.lifted_time_s == pytest.approx(onset(LANDING[1]) - LANDING[0], abs=1e-9)
    assert phased.row(HERTZ, "start").impact_count == 1 and phased.row(HERTZ, "stop").impact_count == 0


def test_phase_boundary_at_an_onset_belongs_to_the_later_phase():
    on = onset(IMPACTS[0][0])
    rep = rattle(built_result(), phases=[("before", 0.0, on), ("after", on, T_END)])
    assert rep.row(STOP, "before").impact_count == 0
    assert rep.row(STOP, "after").impact_count == 2
    assert len(rep.impacts_of(STOP, "after")) == 2


def test_phases_accept_mappings_and_objects_and_refuse_bad_ones():
    class P:
        def __init__(self, name, start, end):
            self.name, self.start, self.end = name, start, end

    assert normalise_phases({"a": (0, 1)}, (0, 2)) == [("a", 0.0, 1.0)]
    assert normalise_phases([P("idle", 1, 2)], (0, 2)) == [("idle", 1.0, 2.0)]
    assert normalise_phases(None, (0.5, 2)) == [("all", 0.5, 2.0)]
    for bad, message in (([("a", 1, 1)], "phase 'a': expected finite start < end"),
                         ([("a", 0, 1), ("a", 1, 2)], "phase 'a': given twice"),
                         ([("", 0, 1)], "phase 0: expected a non-empty name"),
                         ([("a", 0)], "phase 0: expected (name, start s, end s)"),
                         ([], "phases: expected at least one")):
        with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
            normalise_phases(bad, (0, 2))


# -- undefined values ------------------------------------------------------------------------
def test_missing_signals_give_nan_not_a_pass():
    """A stop with a force only: the impact is counted, its impulse and peak known, its
    velocity and energy NaN (n/a, null) -- and the maxima over it NaN, not 0."""
    t = _time()
    _, _, force, f0 = _sine_impact(t, *IMPACTS[0])
    rep = rattle(built_result(t, {f"{STOP}.stop.cap_force": force}, rotor=False))
    (i,) = rep.impacts
    assert math.isnan(i.velocity_m_s) and math.isnan(i.energy_j) and math.isnan(i.speed_rpm)
    t0, m, v, e, T = IMPACTS[0]
    assert i.impulse_n_s == pytest.approx(m * v * (1 + e), rel=2e-4)
    row = rep.row(STOP)
    assert row.impact_count == 1
    assert math.isnan(row.max_impact_velocity_m_s) and math.isnan(row.rms_impact_velocity_m_s)
    assert math.isnan(row.energy_lost_j) and all(math.isnan(x) for x in row.speed_band_rpm)
    assert not rep.speed_known
    data = json.loads(json.dumps(rep.to_dict(), allow_nan=False))
    phase = data["pendula"][STOP]["phases"]["all"]
    assert phase["max_impact_velocity_m_s"] is None and phase["energy_lost_j"] is None
    assert phase["speed_band_rpm"] == [None, None]
    assert data["impacts"][0]["velocity_m_s"] is None
    line = next(x for x in rep.table().splitlines() if x.startswith(STOP))
    assert line.split()[1:4] == ["1", "n/a", "n/a"]
    assert "no rotor channel" in rep.table()


def test_without_a_stored_rate_the_penetration_gradient_serves():
    t = _time()
    x, _, force, _ = _sine_impact(t, *IMPACTS[0])
    rep = rattle(built_result(t, {f"{STOP}.stop.cap_force": force, f"{STOP}.stop.cap_penetration": x}))
    (i,) = rep.impacts
    t0, m, v, e, T = IMPACTS[0]
    assert i.velocity_m_s == pytest.approx(v, rel=1e-3)
    assert i.energy_j == pytest.approx(0.5 * m * v ** 2 * (1 - e ** 2), rel=5e-3)


def test_text_and_json_report(report):
    data = json.loads(json.dumps(report.to_dict(), allow_nan=False))
    assert data["impact_count"] == len(report.impacts) == 4
    assert data["unmonitored"] == [FREE]
    assert data["pendula"][STOP]["contacts"] == [f"{STOP}.stop"]
    assert data["pendula"][STOP]["phases"]["all"]["impact_count"] == 2
    assert data["pendula"][STUCK]["phases"]["all"]["max_impact_velocity_m_s"] is None
    assert "impacts" not in report.to_dict(impacts=False)
    table = report.table()
    stuck = next(x for x in table.splitlines() if x.startswith(STUCK))
    assert stuck.split()[1] == "0" and stuck.split()[2] == "n/a"
    assert f"no contact diagnostics (no roller, no stop) for {FREE}" in table


def test_compact_results_are_refused():
    result = built_result()
    result.meta["history"] = {"kind": "compact"}
    with pytest.raises(ValueError, match="need a full-history result"):
        rattle(result)


def test_pendulum_of_a_contact():
    assert pendulum_of("roller_slot[0].3.A") == "roller_slot[0].3"
    assert pendulum_of("point_mass[1].0.stop") == "point_mass[1].0"
