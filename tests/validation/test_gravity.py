"""Gravity (``[gravity]``, cpva_mbs.mechanics.gravity) against closed forms.

References, independent of the code:

* a point-mass pendulum on a rotor held still (inertia 1e6 kg m^2 at ~0 rpm): the simple
  pendulum's period 2 pi sqrt(L/g) at small swing, 4 K(sin^2(phi0/2)) sqrt(L/g) at 120 deg
  (complete elliptic integral of the first kind, scipy.special.ellipk with m = k^2);
* N = 4 point-mass pendula on a rotor at a constant low speed (inertia 1e4 kg m^2): the
  linear gravity-forced swing of docs/theory.md §13,
  phi_k = (g/L) Im[exp(i(Omega t + alpha_k)) / ((n^2 - 1) Omega^2 + i gamma Omega)],
  resonant for order-1 pendula (damped by the bearing) and off resonance for order 1.5; its
  non-unison pattern (phase alpha_k, the sum over the pendula zero);
* a rolling roller pendulum (roller_slot, contact_model = "rolling") hanging at rest: the
  period of its own linearisation 2 pi sqrt(C(0) / V''(0)), with V = -g . S(beta) and the first
  moment S = m_G G + m_r (A + B) from the four-bar's exact pose (finite differences);
* every solver path (recorded symbolic ODE, compiled accelerations, kinematic tree with a
  Python mass matrix, symbolic or Python force functions, the split implicit trees) giving
  the same motion.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.special import ellipk

import cpva_mbs as cm
from cpva_mbs.design.roller_tuning import rolling_inertia_functions
from cpva_mbs.design.trapezoidal import pose
from cpva_mbs.model.gravity import Gravity
from cpva_mbs.run.assembly import build_tree
from tests.conftest import MODELS

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

G = 9.80665  # m/s^2
HELD = cm.RigidRotor(inertia=1e6, speed_rpm=1e-9)  # a rotor held still: gravity's torque turns it < 1e-6 rad
CS = MODELS / "cirelli_morphologies" / "cs_conv_order1.toml"
CS_ORDER2 = MODELS / "cirelli_morphologies" / "cs_conv_order2.toml"


def _period(time, x) -> tuple[float, int]:
    """Mean period (s) between the upward zero crossings of ``x`` (linear interpolation), and
    how many crossings there were."""
    i = np.nonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))[0]
    crossings = time[i] - x[i] * (time[i + 1] - time[i]) / (x[i + 1] - x[i])
    return (crossings[-1] - crossings[0]) / (len(crossings) - 1), len(crossings)


def _wrapped_deg(angle: float) -> float:
    return (angle + 180.0) % 360.0 - 180.0


@pytest.mark.parametrize("amplitude_deg, tolerance", [
    # 1 deg: the amplitude lengthens the period by phi0^2/16 = 1.9e-5 (the elliptic form's
    # first term), RK67 at 5e-4 s (~900 steps a period) adds < 1e-8
    (1.0, 4e-5),
    # 120 deg against the exact elliptic period: only the integrator and the crossings'
    # interpolation (measured 3e-8)
    (120.0, 1e-6),
])
def test_point_mass_pendulum_at_rest_has_the_simple_pendulum_period(amplitude_deg, tolerance):
    """The pendulum points along +y at the start (angle offset 0, swing 0); g is turned so that
    it hangs ``amplitude_deg`` away: it swings about phi_eq = d - 90 deg with that amplitude.
    The large swing also checks a general direction of the field."""
    length, radius = 0.05, 0.1
    direction = 90.0 - amplitude_deg if amplitude_deg > 10 else -90.0
    offset = 0.0 if amplitude_deg > 10 else 180.0  # the small swing hangs at the rotor's bottom
    swing0 = 0.0 if amplitude_deg > 10 else math.radians(amplitude_deg)
    group = cm.PointMassGroup(count=1, mass=0.5, pivot_radius=radius, length=length,
                              angle_offset=math.radians(offset), initial_swing=swing0)
    model = cm.Model(HELD, absorbers=(group,), gravity=Gravity(G, direction))
    run = cm.simulate(model, end_time=3.0, step=5e-4, progress=False)
    equilibrium = math.radians(_wrapped_deg(direction - 90.0 - offset))
    swing = run.swing[:, 0] - equilibrium
    assert np.abs(swing).max() == pytest.approx(math.radians(amplitude_deg), rel=1e-6)
    period, crossings = _period(run.time, swing)
    assert crossings >= 4
    k = math.sin(math.radians(amplitude_deg) / 2.0)
    if amplitude_deg > 10:
        expected = 4.0 * ellipk(k * k) * math.sqrt(length / G)
    else:
        expected = 2.0 * math.pi * math.sqrt(length / G)
    assert period / expected - 1.0 == pytest.approx(0.0, abs=tolerance)


@pytest.mark.parametrize("order, gamma, end_time, steady_from", [
    (1.0, 62.5, 2.0, 1.0),  # resonant: the bearing damping alone limits the swing
    (1.5, 20.0, 2.5, 1.5),  # off resonance, lightly damped
])
def test_gravity_forced_swing_at_low_steady_speed(order, gamma, end_time, steady_from):
    """N = 4 pendula at alpha_k = 10 deg + k 90 deg, 600 rpm, g along -y: each pendulum's
    first-order swing (least squares in the rotor's simulated angle, after the transient has
    decayed by exp(-gamma t0 / 2) < 1e-6 at the window's start t0) against the damped closed
    form of docs/theory.md; the phases follow alpha_k (non-unison) and the four swings sum to
    zero."""
    radius, mass, speed_rpm = 0.05, 0.5, 600.0
    omega = speed_rpm * math.pi / 30.0
    length = radius / order ** 2
    group = cm.PointMassGroup(count=4, mass=mass, pivot_radius=radius, length=length,
                              bearing_damping=gamma * mass * length ** 2, angle_offset=math.radians(10.0))
    model = cm.Model(cm.RigidRotor(inertia=1e4, speed_rpm=speed_rpm), absorbers=(group,), gravity=Gravity())
    run = cm.simulate(model, end_time=end_time, progress=False)
    window = run.time >= steady_from
    theta = run.q[window, 0]
    basis = np.column_stack([np.ones_like(theta), np.cos(theta), np.sin(theta), np.cos(2 * theta), np.sin(2 * theta)])
    response = 1.0 / ((order ** 2 - 1.0) * omega ** 2 + 1j * gamma * omega)
    amplitude = G / length * abs(response)
    # what the linear form neglects: the parametric term (g/L) phi cos(theta + alpha), eps =
    # g/(Omega^2 R) of the centrifugal stiffness n^2 Omega^2 (its first-order effect lands at
    # orders 0 and 2, at order 1 it acts as eps^2), and the swing's own nonlinearity, the
    # stiffness n^2 Omega^2 phi^2/8 against |(n^2-1) Omega^2 + i gamma Omega|
    # (measured: 1.5e-3 and 2.5e-3 of the amplitude against 2.8e-3 and 4.1e-3 estimated)
    eps = G / (radius * omega ** 2)
    neglected = eps ** 2 + order ** 2 * omega ** 2 * amplitude ** 2 / 8.0 * abs(response)
    fundamentals = []
    for k, alpha in enumerate(group.pendulum_angles()):
        c = np.linalg.lstsq(basis, run.swing[window, k], rcond=None)[0]
        measured = c[2] + 1j * c[1]  # phi = a cos + b sin = Im[exp(i theta) (b + i a)]
        expected = G / length * np.exp(1j * alpha) * response
        assert abs(measured - expected) < 2.0 * neglected * abs(expected)
        fundamentals.append(measured)
    # non-unison: pendulum k lags pendulum 0 by alpha_k - alpha_0 exactly, the sum of the
    # first-order swings vanishes (sum exp(i alpha_k) = 0)
    for k, alpha in enumerate(group.pendulum_angles()):
        lag = np.angle(fundamentals[k] / fundamentals[0])
        assert lag == pytest.approx(_wrapped_deg(math.degrees(alpha - group.angle_offset)) * math.pi / 180.0, abs=1e-6)
    assert abs(sum(fundamentals)) < 1e-6 * amplitude


def _rolling_at_rest(swing0: float):
    group = dataclasses.replace(cm.load_model(CS).absorbers[0], count=1, contact_model="rolling",
                                angle_offset=math.pi, initial_swing=swing0)
    return group, cm.Model(HELD, absorbers=(group,), gravity=Gravity())


def test_rolling_roller_pendulum_at_rest_has_its_linear_period():
    """The pendulum hangs at the rotor's bottom (angle offset 180 deg, g along -y): s = 0 is its
    lowest pose. The contact forces recovered from the motion have no gravity in them (a
    weightless body at rest presses on nothing), so the run's rolling checks are left out and
    the tree is solved as built."""
    from cpva_mbs.run.exudyn import solve

    group, model = _rolling_at_rest(0.003)
    tree = build_tree(model)
    tree.motion_checks.clear()
    tree.recoveries.clear()
    raw = solve(tree, end_time=2.0, step=5e-4)
    assert raw.ok, raw.message
    swing = raw.q[:, tree.channels[tree.groups["swing"][0]].terms[0][0]]
    period, crossings = _period(raw.time, swing)
    assert crossings >= 4

    geometry = group.geometry

    def first_moment(beta):  # kg m, pendulum frame (radial line +y)
        p = pose(geometry, beta)
        return geometry.mass * p.G + group.roller_mass * (p.A + p.B)

    g_pendulum = np.array([0.0, G])  # -y in the ground is +y in a pendulum frame turned by 180 deg
    h = 1e-3  # central second difference: error h^2/12 V'''' ~ 1e-7 relative
    stiffness = -float(g_pendulum @ (first_moment(h) - 2.0 * first_moment(0.0) + first_moment(-h))) / h ** 2
    c0 = float(rolling_inertia_functions(geometry, group.roller_radius, group.roller_mass,
                                         group.roller_inertia)(0.0)[2])
    expected = 2.0 * math.pi * math.sqrt(c0 / stiffness)
    # the 3 mrad amplitude lengthens the period by ~amplitude^2/16 ~ 6e-7 times the path's
    # nonlinearity factor; the fitted first moment holds to 1e-10
    assert period / expected - 1.0 == pytest.approx(0.0, abs=2e-5)


def _pendulum_run(group, count: int, speed_rpm: float, **solve_options):
    """Pendulum 0's swing (rad or m) over 0.3 s on a rotor of 1e9 kg m^2 at constant speed: its
    motion depends only on its own angle, not on how many pendula the rotor carries (their
    weights' unbalanced torque, < 1 N m, turns the rotor by < 1e-10 rad in 0.3 s)."""
    from cpva_mbs.run.exudyn import solve

    group = dataclasses.replace(group, count=count, initial_swing=0.02)
    model = cm.Model(cm.RigidRotor(inertia=1e9, speed_rpm=speed_rpm), absorbers=(group,), gravity=Gravity())
    tree = build_tree(model)
    tree.motion_checks.clear()  # the recovered contact forces do not include the weight
    tree.recoveries.clear()
    raw = solve(tree, end_time=0.3, step=2e-4, **solve_options)
    assert raw.ok, raw.message
    return raw.q[:, tree.channels[tree.groups["swing"][0]].terms[0][0]], tree.size


@pytest.mark.parametrize("morphology", ["point_mass", "roller_slot"])
def test_every_solver_path_gives_the_same_motion(morphology):
    """Point masses: 2 pendula (symbolic force function), 8 (Python force function) with RK67
    and with generalized-alpha split into trees of < 8 coordinates. Rolling rollers: 2
    pendula (recorded symbolic ODE), 8 (compiled accelerations) and the kinematic tree with
    its Python mass matrix. Gravity's forcing against the centrifugal stiffness, g/(Omega^2 R):
    0.8 for the point masses at 150 rpm, 0.25 for the rollers at 600 rpm."""
    if morphology == "point_mass":
        group = cm.PointMassGroup(count=2, mass=0.5, pivot_radius=0.05, length=0.05)
        reference, size = _pendulum_run(group, 2, 150.0)
        assert size < 8
        others = [_pendulum_run(group, 8, 150.0), _pendulum_run(group, 8, 150.0, solver="generalized_alpha")]
        # generalized-alpha (second order, with numerical damping) at 2e-4 s against RK67:
        # a period error ~ (omega h)^2 / 12 ~ 1e-5 over the 0.3 s (measured 4.6e-6)
        tolerances = [1e-9, 2e-5]
    else:
        # tuned to order 2: gravity's order-1 forcing is off resonance
        group = dataclasses.replace(cm.load_model(CS_ORDER2).absorbers[0], contact_model="rolling")
        reference, size = _pendulum_run(group, 2, 600.0)
        assert size < 8
        others = [_pendulum_run(group, 8, 600.0), _pendulum_run(group, 2, 600.0, eliminate=False)]
        # the eliminated ODE's piecewise fits and the tree's mass-matrix table: < 1e-8 relative
        tolerances = [1e-8, 1e-8]
    assert np.ptp(reference) > 0.02  # it swings
    for (swing, _), tolerance in zip(others, tolerances):
        assert np.abs(swing - reference).max() < tolerance * np.abs(reference).max()
