"""Start-up excitation kernels against closed forms and conservation laws."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from cpva_mbs.powertrain import CrankGeometry, Engine, IdleGovernor, Starter, reciprocating_torque_eq4
from cpva_mbs.powertrain.engine_torque import cycle_angle, wiebe_fraction
from cpva_mbs.core.xmath import NUMPY, PYMATH

CYCLE = np.linspace(-2.0 * math.pi, 2.0 * math.pi, 20001)[1:]


def _engine_sum(engine: Engine, theta, speed, fuel=0.0):
    return sum(engine.cylinder_torque(NUMPY, theta - a, speed, fuel) for a in engine.firing_angles())


def test_slider_crank_derivatives_match_finite_differences():
    g = CrankGeometry()
    theta = np.linspace(-3.0, 3.0, 601)
    h = 1e-5
    x = lambda th: g.piston_travel(NUMPY, th)  # noqa: E731
    d1, d2 = g.travel_derivatives(NUMPY, theta)
    np.testing.assert_allclose(d1, (x(theta + h) - x(theta - h)) / (2 * h), atol=1e-9)
    np.testing.assert_allclose(d2, (x(theta + h) - 2 * x(theta) + x(theta - h)) / h**2, atol=2e-5)
    # closed form end points: x(pi) = stroke, V(0) = V_c, V(pi) = V_c + V_s
    assert float(g.piston_travel(NUMPY, math.pi)) == pytest.approx(g.stroke, rel=1e-12)
    assert float(g.volume(NUMPY, math.pi) / g.volume(NUMPY, 0.0)) == pytest.approx(g.compression_ratio, rel=1e-12)


def test_cycle_angle_wraps_to_one_four_stroke_cycle():
    phi = np.linspace(-30.0, 30.0, 2001)
    psi = cycle_angle(NUMPY, phi)
    assert psi.min() > -2 * math.pi - 1e-12 and psi.max() <= 2 * math.pi + 1e-12
    k = np.round((phi - psi) / (4 * math.pi))
    np.testing.assert_allclose(phi - psi, 4 * math.pi * k, atol=1e-9)


def test_reciprocating_torque_of_four_cylinders_is_eq4_up_to_lambda4():
    """Exact kinematics summed over cylinders 1-3-4-2 vs the paper's eq. (4): eq. (4) drops
    O(lambda^4) terms, so the difference must shrink ~16x when lambda halves."""
    speed, t = 90.0, np.linspace(0.0, 0.15, 3001)
    diffs = []
    for rod in (0.1435, 0.287):
        engine = replace(Engine(), geometry=replace(CrankGeometry(), conrod_length=rod), heat_per_cycle=0.0,
                         intake_pressure=1e5, exhaust_pressure=1e5)
        theta = speed * t
        exact = sum(engine.reciprocating_torque(NUMPY, theta - a, speed) for a in engine.firing_angles())
        g = engine.geometry
        paper = reciprocating_torque_eq4(engine.reciprocating_mass, g.crank_radius, g.rod_ratio, speed, t)
        scale = 4 * engine.reciprocating_mass * g.crank_radius**2 * speed**2
        diffs.append(np.abs(exact - paper).max() / scale)
    assert diffs[0] < 2e-3  # lambda = 0.3: the dropped terms are ~lambda^4/8
    assert diffs[0] / diffs[1] > 12.0


def test_reciprocating_torque_is_minus_the_rate_of_kinetic_energy_at_constant_speed():
    """T = -dE/dtheta with E = 1/2 m x'^2 omega^2 (energy of the piston at constant speed)."""
    engine = Engine()
    g, speed, h = engine.geometry, 80.0, 1e-6
    theta = np.linspace(0.0, 2 * math.pi, 400)
    energy = lambda th: 0.5 * engine.reciprocating_mass * g.travel_derivatives(NUMPY, th)[0] ** 2 * speed**2  # noqa: E731
    np.testing.assert_allclose(engine.reciprocating_torque(NUMPY, theta, speed),
                               -(energy(theta + h) - energy(theta - h)) / (2 * h), atol=1e-5)


def test_motored_gas_torque_averages_to_zero_over_a_cycle():
    """Reversible polytropic compression and expansion, intake = exhaust pressure: no net work."""
    engine = replace(Engine(), intake_pressure=0.8e5, exhaust_pressure=0.8e5)
    torque = engine.gas_torque(NUMPY, CYCLE, 0.0)
    assert abs(torque.mean()) < 1e-9 * np.abs(torque).max()
    # and it is not trivially zero: compression resists, expansion drives
    assert torque[(CYCLE > -1.0) & (CYCLE < 0.0)].max() < 0 < torque[(CYCLE > 0.0) & (CYCLE < 1.0)].min()
    # peak compression pressure at TDC = p_in * CR^n
    assert float(engine.pressure(NUMPY, 0.0, 0.0)) == pytest.approx(0.8e5 * 10.5**1.3, rel=1e-12)


def test_throttling_loss_is_the_pumping_work():
    """p_in < p_ex: the gas-exchange strokes cost (p_ex - p_in) V_s per cylinder and cycle."""
    engine = replace(Engine(), intake_pressure=0.5e5, exhaust_pressure=1.0e5)
    work = engine.mean_gas_torque(0.0) * 4 * math.pi
    assert work == pytest.approx(-engine.cylinders * 0.5e5 * engine.geometry.swept_volume, rel=1e-4)


def test_fired_cycle_work_grows_with_fuel_and_the_heat_release_follows_wiebe():
    engine = replace(Engine(), intake_pressure=1e5, exhaust_pressure=1e5)
    w0, w1, w2 = (engine.mean_gas_torque(u) for u in (0.0, 0.5, 1.0))
    assert w0 == pytest.approx(0.0, abs=1e-9)
    assert w2 == pytest.approx(2 * w1, rel=1e-9)  # the pressure rise is linear in the heat
    # efficiency below the Otto cycle's 1 - CR^(1-n) (heat released after TDC)
    heat = engine.cylinders * engine.heat_per_cycle
    assert 0.2 < w2 * 4 * math.pi / heat < 1 - 10.5 ** (1 - 1.3)
    x = wiebe_fraction(NUMPY, np.array([-1.0, -0.0873, 0.0, 1.0, 3.0]), -0.0873, 0.8727, 5.0, 2.0)
    assert x[0] == 0.0 and x[1] == 0.0 and 0 < x[2] < x[3] < x[4]
    assert x[4] == pytest.approx(1 - math.exp(-5.0 * (3.0873 / 0.8727) ** 3), rel=1e-12)


def test_kernels_agree_between_python_and_numpy_backends():
    engine = Engine()
    for theta in (-5.0, -0.3, 0.2, 2.5, 9.0):
        assert engine.cylinder_torque(PYMATH, theta, 70.0, 0.6) == pytest.approx(
            float(engine.cylinder_torque(NUMPY, np.float64(theta), 70.0, 0.6)), rel=1e-12, abs=1e-9)


def test_starter_line_and_latch():
    s = Starter()
    assert s.torque(PYMATH, 0.0) == pytest.approx(13.5 * 11.0)
    no_load = 3300.0 * math.pi / 30 / 13.5
    assert s.torque(PYMATH, 0.5 * no_load) == pytest.approx(0.5 * 148.5)
    assert s.torque(PYMATH, 2 * no_load) == 0.0  # overrunning clutch
    assert s.torque(PYMATH, 10.0, 0.0) == 0.0
    assert s.engaged_update(10.0, 1.0) == 1.0
    assert s.engaged_update(s.disengage_speed, 1.0) == 0.0
    assert s.engaged_update(1.0, 0.0) == 0.0  # stays released


def test_governor_pi_and_anti_windup():
    g = IdleGovernor(850.0, 2.0, 5.0)
    w = g.idle_speed
    assert g.command(PYMATH, w, 0.0, 0.4) == pytest.approx(0.4)
    assert g.command(PYMATH, 0.9 * w, 0.0, 0.4) == pytest.approx(0.6)
    assert g.command(PYMATH, 0.1 * w, 0.0, 0.4) == 1.0
    # saturated high and still too slow: the integrator holds; recovering: it integrates
    assert g.integrator_rate(PYMATH, 0.1 * w, 0.0, 0.4) == 0.0
    assert g.integrator_rate(PYMATH, 0.9 * w, 0.0, 0.4) == pytest.approx(0.1 * w)
    assert g.integrator_rate(PYMATH, 2.0 * w, 0.0, 0.4) == 0.0  # saturated low
    with pytest.raises(ValueError, match="feedforward"):
        IdleGovernor(feedforward=1.5)


def test_governor_after_start_set_point_falls_linearly_to_idle():
    g = IdleGovernor(850.0, 2.0, 5.0, run_up_time=2.5, start_speed_rpm=1100.0)
    rpm = 30.0 / math.pi
    assert g.setpoint(PYMATH, 0.0) * rpm == pytest.approx(1100.0)
    assert g.setpoint(PYMATH, 1.0) * rpm == pytest.approx(1100.0 - 250.0 * 1.0 / 2.5)
    assert g.setpoint(PYMATH, 2.5) * rpm == pytest.approx(850.0)
    assert g.setpoint(PYMATH, 9.0) * rpm == pytest.approx(850.0)  # stays at idle
    assert g.setpoint(PYMATH, None) == g.idle_speed
    # at the set-point the command is the feed-forward plus the integral term alone
    w = g.setpoint(PYMATH, 1.0)
    assert g.command(PYMATH, w, 0.0, 0.4, 1.0) == pytest.approx(0.4)
    assert g.integrator_rate(PYMATH, w, 0.0, 0.4, 1.0) == pytest.approx(0.0, abs=1e-12)
    assert IdleGovernor(850.0, run_up_time=0.0).setpoint(PYMATH, 0.3) == IdleGovernor(850.0).idle_speed
    with pytest.raises(ValueError, match="run_up_time"):
        IdleGovernor(run_up_time=-1.0)
