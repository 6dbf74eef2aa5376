"""Orders read in the rotor's angle: a damped free rotor under an angle-referenced torque
slows down, and the nominal speed's lines leak; the analysis reads the orders in the rotor's
angle instead (cpva_mbs.analysis.attenuation, docs/theory.md "Orders in the rotor's angle").

References: an independent solver of the same equations of motion integrated in the rotor's
angle, with its own order tracking (tests/reference/angle_rotor.py), and the fixed-time line
spectrum (cpva_mbs.core.signals.line_spectrum) for a time-referenced run at constant speed."""
from __future__ import annotations

import json

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.core.signals import base_order, line_spectrum
from cpva_mbs.core.units import RAD_S_TO_RPM
from tests.reference.angle_rotor import angle_orders

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

J, C0, SPEED_RPM, TORQUE = 0.06, 1e-3, 1400.0, 1.695     # kg m^2, N m s/rad, rpm, N m
MASS, R, TUNING, ZETA = 0.2085, 0.06557, 2.1, 0.015      # kg, m, order, damping ratio
L = R / TUNING**2                                        # m: a point mass tuned to order 2.1
OMEGA = SPEED_RPM / RAD_S_TO_RPM
DAMPING = 2.0 * ZETA * MASS * L * L * TUNING * OMEGA     # N m s/rad on each swing
RAMP, END, STEADY = 0.5, 3.0, 1.5                        # s


def _model(reference: str = "angle", rotor_damping: float = C0) -> cm.Model:
    group = cm.PointMassGroup(count=2, mass=MASS, pivot_radius=R, length=L, bearing_damping=DAMPING)
    return cm.Model(cm.RigidRotor(inertia=J, speed_rpm=SPEED_RPM, damping=rotor_damping),
                    cm.Excitation(orders=(2.0,), amplitudes=(TORQUE,), ramp_time=RAMP, reference=reference),
                    (group,), cm.SimulationSpec(end_time=END), cm.AnalysisSpec(steady_from=STEADY))


@pytest.fixture(scope="module")
def leaky():
    model = _model()
    run, base = cm.simulate(model, progress=False), cm.simulate_baseline(model, progress=False, cache=False)
    return model, run, base, cm.attenuation(run, base)


@pytest.fixture(scope="module")
def reference(leaky):
    """The independent solver's order amplitudes (with absorbers, bare rotor) over the same
    number of whole base periods of the angle, ending at the same time."""
    _, _, _, att = leaky
    harmonics = [float(o) for o in att.harmonic_orders]
    pendula = [(MASS, R, L, DAMPING)] * 2
    args = dict(orders=(2.0,), amplitudes=(TORQUE,), ramp_time=RAMP, end_time=END, track_orders=harmonics,
                steady_from=STEADY, base_order=2.0)
    _, _, periods_with = angle_orders(J, C0, OMEGA, pendula, **args)
    _, _, periods_without = angle_orders(J, C0, OMEGA, [], **args)
    periods = min(periods_with, periods_without)
    with_, mean_with, _ = angle_orders(J, C0, OMEGA, pendula, **args, base_periods=periods)
    without, mean_without, _ = angle_orders(J, C0, OMEGA, [], **args, base_periods=periods)
    return with_, without, mean_with, mean_without, periods


def test_damped_free_rotor_is_analysed_in_its_angle_as_the_independent_solver(leaky, reference):
    """The rotor damping slows the rotor by 3.5 % over the window (and 2.3 % within it): far
    beyond the leakage bound (9e-5 for the band's order 8 over 33.5 revolutions), so the lines
    are read in the angle; there they agree with the independent solver's to 1e-4 of the
    order-2 line (both solve the same equations; the product's error is its cubic resampling
    at the RK step of 5e-4 s and the solver tolerance), and %Att to 0.01 point."""
    _, _, _, att = leaky
    with_, without, mean_with, mean_without, periods = reference
    assert att.reference == "angle" and att.speed_departure > att.leakage_bound
    assert att.spectrum_with.periods == periods
    scale = with_[2.0]
    np.testing.assert_allclose(att.harmonic_with, [with_[o] for o in att.harmonic_orders], rtol=0, atol=1e-4 * scale)
    np.testing.assert_allclose(att.harmonic_without, [without[o] for o in att.harmonic_orders], rtol=0,
                               atol=1e-4 * scale)
    expected = 100.0 * (1.0 - sum(with_.values()) / sum(without.values()))
    assert att.percent == pytest.approx(expected, abs=0.01)
    assert att.mean_speed_rpm == pytest.approx(mean_with * RAD_S_TO_RPM, rel=1e-6)
    assert att.baseline_mean_speed_rpm == pytest.approx(mean_without * RAD_S_TO_RPM, rel=1e-6)


def test_nominal_lines_leak_and_the_speed_is_reported(leaky, reference):
    """The nominal speed's lines read the same runs 8 points low: the leakage the angle
    analysis removes. The mean speed, its drift and a warning naming [drive] are reported."""
    _, run, base, att = leaky
    with_, without, *_ = reference
    expected = 100.0 * (1.0 - sum(with_.values()) / sum(without.values()))
    timed = cm.attenuation(run, base, reference="time")
    assert abs(timed.percent - expected) > 5.0
    # the speed falls: J dOmega/dt = -c0 Omega, so the drift over the window is about
    # -c0 / J_total Omega_mean T (J_total: rotor plus the pendula's m (R + L)^2)
    t0, t1 = att.spectrum_with.window
    j_total = J + 2 * MASS * (R + L) ** 2
    assert att.speed_drift_rpm == pytest.approx(-C0 / j_total * att.mean_speed_rpm * (t1 - t0), rel=0.02)
    assert att.speed_nominal_rpm == pytest.approx(SPEED_RPM)
    assert att.speed_warning is not None and "[drive]" in att.speed_warning and "rotor's angle" in att.speed_warning
    data = att.to_dict()
    assert data["analysis_reference"] == "angle"
    assert data["mean_speed_rpm"] == pytest.approx(att.mean_speed_rpm)
    assert data["speed_drift_rpm"] == pytest.approx(att.speed_drift_rpm)
    table = att.table()
    assert f"mean speed {att.mean_speed_rpm:.2f} rpm" in table and "order tracking" in table


def test_a_held_speed_keeps_the_nominal_lines():
    """The same rotor held at 1400 rpm ([run_up] with start_rpm = end_rpm, as the warning
    suggests): the mean speed stays at the nominal one to 1e-6, inside the leakage bound, so
    the nominal lines are read and nothing is warned."""
    model = _model()
    held = cm.Model(model.rotor, model.excitation, model.absorbers, model.simulation, model.analysis,
                    run_up=cm.RunUp(start_rpm=SPEED_RPM, end_rpm=SPEED_RPM, duration=END))
    att = cm.attenuation(cm.simulate(held, progress=False), cm.simulate_baseline(held, progress=False, cache=False))
    assert att.reference == "time" and att.speed_warning is None
    assert att.speed_departure < att.leakage_bound
    assert att.mean_speed_rpm == pytest.approx(SPEED_RPM, rel=1e-6)
    assert att.baseline_mean_speed_rpm == pytest.approx(SPEED_RPM, rel=1e-6)


def test_time_referenced_constant_speed_run_keeps_the_nominal_lines():
    """A time-referenced run of an undamped rotor (constant mean speed) is read at the nominal
    lines: the same numbers as the fixed-time line spectrum of the full histories of both
    runs, to 1e-9 (of the largest line; %Att relative)."""
    model = _model("time", rotor_damping=0.0)
    run = cm.simulate(model, progress=False, full_history=True)
    base = cm.simulate_baseline(model, progress=False, cache=False, full_history=True)
    att = cm.attenuation(run, base)
    assert att.reference == "time" and att.speed_warning is None
    kw = {"speed": OMEGA, "base": base_order([2.0]), "steady_from": STEADY}
    _, order, amp_with, *_ = line_spectrum(run.time, run.channel("rotor", 2), **kw)
    _, _, amp_without, *_ = line_spectrum(base.time, base.channel("rotor", 2), **kw)
    lines = [int(np.argmin(np.abs(order - o))) for o in att.harmonic_orders]
    scale = amp_without[lines].max()
    np.testing.assert_allclose(att.harmonic_with, amp_with[lines], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(att.harmonic_without, amp_without[lines], rtol=0, atol=1e-9 * scale)
    expected = 100.0 * (1.0 - amp_with[lines].sum() / amp_without[lines].sum())
    assert att.percent == pytest.approx(expected, rel=1e-9, abs=0)
    assert abs(att.mean_speed_rpm / SPEED_RPM - 1.0) < 1e-3


def test_simulate_json_reports_the_speed_and_warns(tmp_path, capsys):
    """``cpva-mbs simulate --json`` carries the mean speed, its drift and the reference, and
    prints the speed warning on stderr."""
    from cpva_mbs.cli import main

    path = tmp_path / "leaky.toml"
    path.write_text(_toml())
    code = main(["simulate", str(path), "--json", "--no-plots", "--out", str(tmp_path / "out"), "--no-cache"])
    out, err = capsys.readouterr()
    assert code == 0, err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["analysis_reference"] == "angle"
    assert summary["mean_speed_rpm"] < 0.97 * SPEED_RPM and summary["speed_drift_rpm"] < 0
    assert summary["speed_nominal_rpm"] == pytest.approx(SPEED_RPM)
    assert "warning: the mean speed over the window departs" in err


def _toml() -> str:
    return f"""
[rotor]
type = "rigid"
inertia = {J}
speed_rpm = {SPEED_RPM}
damping = {C0}

[excitation]
ramp_time = {RAMP}
orders = [2.0]
amplitudes = [{TORQUE}]
reference = "angle"

[[absorbers]]
morphology = "point_mass"
count = 2
mass = {MASS}
pivot_radius = {R}
length = {L!r}
bearing_damping = {DAMPING!r}

[simulation]
end_time = {END}

[analysis]
steady_from = {STEADY}
"""
