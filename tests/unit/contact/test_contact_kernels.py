"""Unit tests of the contact kernels (normal force, stick-slip friction, Hertz line contact).

Each test compares against a reference computed independently of the implementation: formulas
written out by hand here, the paper's numbers, classical Hertz results (Johnson) or a time
integration with scipy of a mass on a rough surface.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from cpva_mbs.contact import (
    ContactParameters,
    FrictionParameters,
    HertzFit,
    coulomb_force,
    creep_rate,
    fit_hertz_contact,
    fit_power_law,
    friction_force,
    line_contact_approach,
    line_contact_width,
    local_exponent,
    normal_force,
    static_penetration,
)
from cpva_mbs.core.xmath import NUMPY as xm


def _S(x: float) -> float:
    """Regularised sign written out by hand: step(x, -1, -1, 1, 1)."""
    if x <= -1.0:
        return -1.0
    if x >= 1.0:
        return 1.0
    return 0.5 * x * (3.0 - x * x)


# --------------------------------------------------------------------------- normal force


def test_normal_force_matches_hand_formula_with_all_exponents():
    # Distinct, non-integer exponents so that a swapped exponent cannot pass.
    p = ContactParameters(stiffness=3.0e8, exponent=1.13, damping=2.0e7, damping_exponent=1.4,
                          indentation_exponent=1.7)
    for delta, rate in [(2e-6, 0.03), (5e-6, -0.01), (1e-5, 0.0), (3e-6, 0.2)]:
        expected = (3.0e8 * math.pow(delta, 1.13)
                    + 2.0e7 * math.copysign(1.0, rate) * math.pow(abs(rate), 1.4)
                    * math.pow(delta, 1.7) * (rate != 0.0))
        expected = max(expected, 0.0)
        assert float(normal_force(xm, delta, rate, p)) == pytest.approx(expected, rel=1e-12)


def test_normal_force_paper_law_linear_damping_branch():
    p = ContactParameters.paper()  # m2 = 1 takes the shortcut sgn(x)|x| = x
    delta, rate = 4e-6, -0.02
    expected = 4.170722e8 * delta**1.08 + 1e9 * rate * delta**2
    assert float(normal_force(xm, delta, rate, p)) == pytest.approx(expected, rel=1e-6)


def test_paper_values_in_si():
    p = ContactParameters.paper()
    assert p.stiffness == pytest.approx(4.17e8, rel=1e-3)  # docs/theory.md §1
    assert p.stiffness == pytest.approx(2.4e5 * 1000.0**1.08, rel=1e-12)
    assert p.damping == pytest.approx(1e9, rel=1e-12)  # 1 N s/mm^3 -> N s/m^3
    assert (p.exponent, p.damping_exponent, p.indentation_exponent) == (1.08, 1.0, 2.0)
    assert p.to_paper_units() == pytest.approx((2.4e5, 1.0))


def test_from_paper_units_gives_the_same_force_as_the_mm_law():
    # Evaluate the law once in mm (force in N) and once in SI: the forces must agree.
    k_mm, m1, c_mm, m2, m3 = 1.5e5, 1.2, 0.7, 1.3, 1.6
    p = ContactParameters.from_paper_units(k_mm, m1, c_mm, m2, m3)
    delta_m, rate_m = 7e-6, 0.004
    delta_mm, rate_mm = delta_m * 1e3, rate_m * 1e3
    force_mm_law = k_mm * delta_mm**m1 + c_mm * rate_mm**m2 * delta_mm**m3
    assert float(normal_force(xm, delta_m, rate_m, p)) == pytest.approx(force_mm_law, rel=1e-12)


def test_normal_force_zero_when_separated():
    p = ContactParameters.paper()
    deltas = np.array([-1e-3, -1e-6, -1e-12, 0.0])
    for rate in (-1.0, 0.0, 1.0):
        assert np.all(normal_force(xm, deltas, rate, p) == 0.0)


def test_normal_force_never_pulls():
    p = ContactParameters(stiffness=4e8, exponent=1.08, damping=1e12, damping_exponent=1.0,
                          indentation_exponent=1.0)
    delta, rate = 1e-6, -5.0
    unclamped = 4e8 * delta**1.08 + 1e12 * rate * delta
    assert unclamped < 0.0  # the test bites: the raw law would pull here
    assert float(normal_force(xm, delta, rate, p)) == 0.0
    grid_d, grid_r = np.meshgrid(np.linspace(-1e-5, 1e-5, 81), np.linspace(-10, 10, 81))
    assert np.all(normal_force(xm, grid_d, grid_r, p) >= 0.0)


def test_static_penetration_inverts_the_elastic_law():
    p = ContactParameters.paper()
    delta = static_penetration(900.0, p)
    assert 1e-6 < delta < 2e-5  # docs/theory.md §4: ~5 µm at ~0.9 kN
    assert float(normal_force(xm, delta, 0.0, p)) == pytest.approx(900.0, rel=1e-12)


@pytest.mark.parametrize("kwargs", [
    dict(stiffness=0.0, exponent=1.0), dict(stiffness=1.0, exponent=0.0),
    dict(stiffness=1.0, exponent=1.0, damping=-1.0), dict(stiffness=float("nan"), exponent=1.0),
    dict(stiffness=1.0, exponent=1.0, damping_exponent=-0.5),
])
def test_contact_parameters_validate(kwargs):
    with pytest.raises(ValueError):
        ContactParameters(**kwargs)


# --------------------------------------------------------------------------- friction

P_FRICTION = FrictionParameters.paper()


def test_friction_paper_values_in_si():
    p = P_FRICTION
    assert (p.static, p.dynamic) == (0.3, 0.2)
    assert p.transition_velocity == pytest.approx(0.01)
    assert p.max_stiction_deformation == pytest.approx(1e-4)
    assert p.stiction_time == pytest.approx(1e-4 / 0.01)


@pytest.mark.parametrize("kwargs", [
    dict(static=-0.1, dynamic=0.2, transition_velocity=0.01, max_stiction_deformation=1e-4),
    dict(static=0.3, dynamic=0.2, transition_velocity=0.0, max_stiction_deformation=1e-4),
    dict(static=0.3, dynamic=0.2, transition_velocity=0.01, max_stiction_deformation=0.0),
    dict(static=0.3, dynamic=0.2, transition_velocity=0.01, max_stiction_deformation=1e-4,
         saturation_onset=1.0),
    dict(static=0.3, dynamic=0.2, transition_velocity=0.01, max_stiction_deformation=1e-4,
         stiction_damping_time=-1.0),
])
def test_friction_parameters_validate(kwargs):
    with pytest.raises(ValueError):
        FrictionParameters(**kwargs)


def test_sliding_force_is_exactly_dynamic_coulomb():
    p, fn = P_FRICTION, 850.0
    v = np.concatenate([np.linspace(p.transition_velocity, 5.0, 200), -np.linspace(p.transition_velocity, 5.0, 200)])
    for creep in (-2e-4, -1e-4, -3e-5, 0.0, 6e-5, 1e-4):
        force = friction_force(xm, v, creep, fn, p)
        np.testing.assert_allclose(force, -0.2 * fn * np.sign(v), rtol=1e-14, atol=0.0)


def test_stiction_force_at_rest_is_the_creep_spring():
    p, fn = P_FRICTION, 100.0
    for creep in np.linspace(-2e-4, 2e-4, 41):
        expected = -0.3 * fn * _S(creep / 1e-4)
        assert float(friction_force(xm, 0.0, creep, fn, p)) == pytest.approx(expected, abs=1e-12)
    assert float(friction_force(xm, 0.0, 1e-4, fn, p)) == pytest.approx(-0.3 * fn)
    assert float(friction_force(xm, 0.0, -1e-4, fn, p)) == pytest.approx(0.3 * fn)


def test_friction_is_continuous_and_bounded():
    fn = 1.0
    for p in (P_FRICTION, FrictionParameters(0.15, 0.25, 0.02, 5e-5)):  # also μd > μs
        v = np.linspace(-3 * p.transition_velocity, 3 * p.transition_velocity, 1201)
        creep = np.linspace(-1.5 * p.max_stiction_deformation, 1.5 * p.max_stiction_deformation, 1201)
        V, D = np.meshgrid(v, creep, indexing="ij")
        F = friction_force(xm, V, D, fn, p)
        assert np.all(np.isfinite(F))
        assert np.max(np.abs(F)) <= p.mu_max * fn * (1 + 1e-12)
        # Lipschitz bounds of the C1 law: no jumps anywhere, in particular at v = 0, ±v_t, ±Δmax.
        dv, dd = v[1] - v[0], creep[1] - creep[0]
        slope_v = 1.5 * fn * (p.dynamic + p.static + p.static * p.stiction_time / p.max_stiction_deformation * p.transition_velocity) / p.transition_velocity
        slope_d = 1.5 * fn * p.static / p.max_stiction_deformation
        assert np.max(np.abs(np.diff(F, axis=0))) <= 2.0 * slope_v * dv
        assert np.max(np.abs(np.diff(F, axis=1))) <= 2.0 * slope_d * dd
        # a jump would not shrink with the sampling step: the largest step halves with it
        for creep_value in (-p.max_stiction_deformation, -0.3 * p.max_stiction_deformation, 0.0, 0.95 * p.max_stiction_deformation):
            jumps = [np.max(np.abs(np.diff(friction_force(
                xm, np.linspace(-2 * p.transition_velocity, 2 * p.transition_velocity, n), creep_value, fn, p)))) for n in (2001, 4001)]
            assert jumps[1] == pytest.approx(0.5 * jumps[0], rel=0.05)


def test_friction_opposes_slip_and_creep():
    p = P_FRICTION
    assert float(friction_force(xm, 0.5 * p.transition_velocity, 0.0, 10.0, p)) < 0.0
    assert float(friction_force(xm, -0.5 * p.transition_velocity, 0.0, 10.0, p)) > 0.0
    assert float(friction_force(xm, 0.0, 0.5 * p.max_stiction_deformation, 10.0, p)) < 0.0
    assert float(friction_force(xm, 0.0, 0.0, 10.0, p)) == 0.0
    assert float(friction_force(xm, 1.0, 0.0, -10.0, p)) == 0.0  # negative F_n: no contact


def test_creep_rate_follows_slip_and_saturates():
    p = P_FRICTION
    d = p.max_stiction_deformation
    for v in (-3e-2, -1e-3, 1e-3, 2e-2):
        for creep in np.linspace(-0.9 * d, 0.9 * d, 7):  # elastic range r <= r0
            assert float(creep_rate(xm, v, creep, p)) == pytest.approx(v, rel=1e-14)
        # unloading (slip against the stored creep): one-to-one, however large the creep
        assert float(creep_rate(xm, v, -math.copysign(d, v), p)) == pytest.approx(v, rel=1e-14)
        # saturated in the slip direction: no further growth; overshoot is pulled back
        assert float(creep_rate(xm, v, math.copysign(d, v), p)) == pytest.approx(0.0, abs=1e-18)
        overshoot_rate = float(creep_rate(xm, v, math.copysign(1.1 * d, v), p))
        assert overshoot_rate * v < 0.0
    assert float(creep_rate(xm, 0.0, 0.5 * d, p)) == 0.0


def _integrate_creep(v_of_t, t_end, p, n=4001):
    sol = solve_ivp(lambda t, y: [float(creep_rate(xm, v_of_t(t), y[0], p))], (0.0, t_end), [0.0],
                    method="LSODA", rtol=1e-10, atol=1e-14, max_step=t_end / 2000,
                    t_eval=np.linspace(0.0, t_end, n))
    assert sol.success
    return sol.t, sol.y[0]


def test_creep_stays_bounded_and_force_continuous_through_reversals():
    p, fn = P_FRICTION, 500.0
    # Oscillating slip: amplitude ~3 v_t, reversals every ~25 ms, slip ~5 Δmax per half period.

    def v_of_t(t):
        return 3 * p.transition_velocity * math.sin(2 * math.pi * 20.0 * t) + 0.5 * p.transition_velocity * math.sin(2 * math.pi * 53.0 * t)

    max_steps = []
    for n in (4001, 8001):
        t, creep = _integrate_creep(v_of_t, 0.2, p, n=n)
        assert np.max(np.abs(creep)) <= p.max_stiction_deformation * (1 + 1e-6)
        assert np.max(np.abs(creep)) > 0.99 * p.max_stiction_deformation  # it did saturate
        v = np.array([v_of_t(ti) for ti in t])
        force = friction_force(xm, v, creep, fn, p)
        assert np.max(np.abs(force)) <= p.mu_max * fn * (1 + 1e-12)
        assert np.max(np.abs(force)) > 0.99 * p.static * fn  # stiction peaks at reversals
        max_steps.append(np.max(np.abs(np.diff(force))))
    # continuous in time: the largest sample-to-sample change halves with the sampling step
    assert max_steps[1] == pytest.approx(0.5 * max_steps[0], rel=0.05)


def test_creep_unloads_one_to_one_after_reversal():
    p = P_FRICTION
    speed = 2 * p.transition_velocity
    t_rev = 20 * p.max_stiction_deformation / speed  # long enough to saturate

    def v_of_t(t):
        return speed if t < t_rev else -speed

    t, creep = _integrate_creep(v_of_t, t_rev + 1.5 * p.max_stiction_deformation / speed, p)
    at_rev = np.interp(t_rev, t, creep)
    assert at_rev == pytest.approx(p.max_stiction_deformation, rel=2e-3)
    # one Δmax of back-slip later the creep has crossed zero; it is linear in between
    later = np.interp(t_rev + p.max_stiction_deformation / speed, t, creep)
    assert later == pytest.approx(at_rev - p.max_stiction_deformation, abs=1e-3 * p.max_stiction_deformation)


def test_coulomb_force():
    v_t = 0.01
    v = np.linspace(-0.05, 0.05, 2001)
    f = coulomb_force(xm, v, 100.0, 0.25, v_t)
    outside = np.abs(v) >= v_t
    np.testing.assert_allclose(f[outside], -25.0 * np.sign(v[outside]), rtol=1e-14)
    np.testing.assert_allclose(f, -f[::-1], atol=1e-12)  # odd
    assert float(coulomb_force(xm, 0.0, 100.0, 0.25, v_t)) == 0.0
    assert float(coulomb_force(xm, 0.5 * v_t, 100.0, 0.25, v_t)) == pytest.approx(-25.0 * _S(0.5))
    assert np.max(np.abs(np.diff(f))) < 0.01 * 25.0


# --- a block on a rough surface, pulled tangentially (scipy integration of the kernels)

BLOCK_MASS, BLOCK_FN = 1.0, 10.0  # kg, N


def _pull_block(load, t_end, ramp=0.0):
    """Integrate x, v, Δ of a block pulled by ``load`` (N), ramped in over ``ramp`` s."""
    p = P_FRICTION

    def pull(t):
        if ramp <= 0.0 or t >= ramp:
            return load
        z = t / ramp
        return load * z * z * (3 - 2 * z)

    def rhs(t, y):
        x, v, creep = y
        f_t = float(friction_force(xm, v, creep, BLOCK_FN, p))
        return [v, (pull(t) + f_t) / BLOCK_MASS, float(creep_rate(xm, v, creep, p))]

    sol = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0, 0.0], method="LSODA", rtol=1e-8,
                    atol=[1e-12, 1e-10, 1e-12], max_step=1e-3)
    assert sol.success
    return sol


def test_block_sticks_under_a_step_load_below_static_friction():
    p = P_FRICTION
    load = 0.8 * p.static * BLOCK_FN
    sol = _pull_block(load, 0.5)
    x, v, creep = sol.y
    assert np.max(x) <= p.max_stiction_deformation  # stuck: presliding only
    assert abs(v[-1]) < 1e-6
    # equilibrium: μs F_n S(Δ/Δmax) = load, solved by hand-written S; creep == displacement
    r_eq = brentq(lambda r: p.static * BLOCK_FN * _S(r) - load, 0.0, 1.0)
    assert creep[-1] == pytest.approx(r_eq * p.max_stiction_deformation, rel=1e-4)
    assert x[-1] == pytest.approx(creep[-1], rel=1e-6)
    assert float(friction_force(xm, v[-1], creep[-1], BLOCK_FN, p)) == pytest.approx(-load, rel=1e-4)


def test_block_sticks_under_a_ramped_load_close_to_static_friction():
    p = P_FRICTION
    load = 0.95 * p.static * BLOCK_FN
    sol = _pull_block(load, 0.4, ramp=0.1)
    x, v, creep = sol.y
    assert np.max(np.abs(creep)) <= p.max_stiction_deformation
    assert np.max(x) <= p.max_stiction_deformation
    assert abs(v[-1]) < 1e-6
    r_eq = brentq(lambda r: p.static * BLOCK_FN * _S(r) - load, 0.0, 1.0)
    assert creep[-1] == pytest.approx(r_eq * p.max_stiction_deformation, rel=1e-4)


def test_block_slides_above_static_friction_at_dynamic_friction():
    p = P_FRICTION
    load = 1.2 * p.static * BLOCK_FN
    sol = _pull_block(load, 0.5)
    t, (x, v, creep) = sol.t, sol.y
    assert x[-1] > 100 * p.max_stiction_deformation
    late = t > 0.25
    assert np.all(v[late] > p.transition_velocity)
    friction = friction_force(xm, v[late], creep[late], BLOCK_FN, p)
    np.testing.assert_allclose(friction, -p.dynamic * BLOCK_FN, rtol=1e-12)
    # the motion itself shows it: constant acceleration (load - μd F_n)/m
    accel = np.polyfit(t[late], v[late], 1)[0]
    assert accel == pytest.approx((load - p.dynamic * BLOCK_FN) / BLOCK_MASS, rel=1e-5)
    assert np.max(np.abs(creep)) <= p.max_stiction_deformation * (1 + 1e-9)


# --------------------------------------------------------------------------- Hertz

STEEL = dict(E=210e9, nu=0.3)
ROLLER = dict(D1=12e-3, D2=10e-3, L=10e-3)


def test_line_contact_approach_hand_computation():
    F, D1, D2, L, E, nu = 2000.0, 0.012, 0.010, 0.010, 210e9, 0.3
    K_D = 0.012 * 0.010 / 0.002  # 0.06 m
    b = math.sqrt(16.0 * 2000.0 * K_D * (1 - 0.09) / (math.pi * 210e9 * 0.010))
    delta = 2 * 2000.0 * 0.91 / (math.pi * 210e9 * 0.010) * (
        2.0 / 3.0 + math.log(2 * 0.012 / b) + math.log(2 * 0.010 / b))
    assert line_contact_width(F, D1, D2, L, E, nu) == pytest.approx(b, rel=1e-12)
    assert line_contact_approach(F, D1, D2, L, E, nu) == pytest.approx(delta, rel=1e-12)
    assert 3e-6 < delta < 6e-6  # a few µm at 2 kN on 10 mm


def test_contact_width_matches_classical_hertz_and_roark():
    F, L = 1500.0, ROLLER["L"]
    R1, R2 = ROLLER["D1"] / 2, ROLLER["D2"] / 2
    R_star = R1 * R2 / (R1 - R2)  # concave-convex contact
    E_star = 210e9 / (2 * (1 - 0.3**2))
    a = math.sqrt(4 * (F / L) * R_star / (math.pi * E_star))  # Johnson, half-width
    b = line_contact_width(F, **ROLLER, **STEEL)
    assert b == pytest.approx(2 * a, rel=1e-12)
    C_E = 2 * (1 - 0.3**2) / 210e9
    K_D = ROLLER["D1"] * ROLLER["D2"] / (ROLLER["D1"] - ROLLER["D2"])
    assert b == pytest.approx(1.60 * math.sqrt(F / L * K_D * C_E), rel=3e-3)  # Roark's 1.60
    b_paper = line_contact_width(F, **ROLLER, **STEEL, convention="paper")
    assert b_paper == pytest.approx(b / math.sqrt(2), rel=1e-12)  # paper eq. 7 as printed


def test_approach_array_zero_load_and_monotone():
    F = np.linspace(0.0, 4000.0, 101)
    delta = line_contact_approach(F, **ROLLER, **STEEL)
    assert delta[0] == 0.0
    assert np.all(np.diff(delta) > 0.0)
    assert delta[50] == pytest.approx(line_contact_approach(float(F[50]), **ROLLER, **STEEL))
    with pytest.raises(ValueError):
        line_contact_approach(100.0, D1=10e-3, D2=12e-3, L=10e-3)


def test_local_exponent_matches_finite_difference():
    F = 1000.0
    h = 1e-4
    d_plus = line_contact_approach(F * math.exp(h), **ROLLER, **STEEL)
    d_minus = line_contact_approach(F * math.exp(-h), **ROLLER, **STEEL)
    slope = 2 * h / (math.log(d_plus) - math.log(d_minus))
    assert local_exponent(F, **ROLLER, **STEEL) == pytest.approx(slope, rel=1e-7)


def test_power_law_fit_of_example_roller():
    fit = fit_hertz_contact(**ROLLER, **STEEL, static_load=1000.0)  # fit load 2 kN
    assert isinstance(fit, HertzFit)
    assert (fit.load_min, fit.load_max, fit.fit_load) == pytest.approx((200.0, 2000.0, 2000.0))
    # real range check: line contact is between linear (1) and the ~1.1 of Hertz's log law
    assert fit.exponent > 1.0 and fit.exponent < 1.2
    # the fitted exponent lies between the local exponents at the ends of the range
    lo, hi = local_exponent(np.array([fit.load_min, fit.load_max]), **ROLLER, **STEEL)
    assert lo < fit.exponent < hi
    # it reproduces the Hertz curve within the reported error, on a denser grid
    F = np.geomspace(fit.load_min, fit.load_max, 2000)
    delta = line_contact_approach(F, **ROLLER, **STEEL)
    rel = np.abs(fit.force(delta) / F - 1.0)
    assert np.max(rel) <= fit.max_relative_error * 1.01 + 1e-9
    assert fit.max_relative_error < 0.02
    # units: N/mm^m1 = N/m^m1 / 1000^m1
    assert fit.stiffness_mm == pytest.approx(fit.stiffness / 1000.0**fit.exponent)
    # the fit plugs into the normal-force kernel
    p = fit.contact_parameters(damping=0.0)
    d_static = line_contact_approach(1000.0, **ROLLER, **STEEL)
    assert float(normal_force(xm, d_static, 0.0, p)) == pytest.approx(
        1000.0, rel=fit.max_relative_error * 1.01)


def test_fit_power_law_arguments():
    fit = fit_power_law(**ROLLER, **STEEL, load=500.0, span=(0.5, 1.0), points=50)
    assert (fit.load_min, fit.load_max) == pytest.approx((250.0, 500.0))
    with pytest.raises(ValueError):
        fit_power_law(**ROLLER, load=500.0, span=(1.0, 0.5))
    with pytest.raises(ValueError):
        fit_hertz_contact(**ROLLER, static_load=0.0)


def _hand_approach(F, D1, D2, L, E=210e9, nu=0.3):
    """Paper eq. 6 (Roark) written out, with Johnson's half-width: a = sqrt(4 p R*/(pi E*)),
    b = 2a, delta = p/(pi E*) (2/3 + ln(2 D1/b) + ln(2 D2/b)); p = F/L, 1/R* = 2/D2 - 2/D1,
    1/E* = 2(1 - nu^2)/E."""
    p = np.asarray(F, float) / L
    e_star = E / (2 * (1 - nu**2))
    a = np.sqrt(4 * p / (2 / D2 - 2 / D1) / (math.pi * e_star))
    return p / (math.pi * e_star) * (2 / 3 + np.log(D1 / a) + np.log(D2 / a))


def test_paper_stiffness_is_that_of_the_sized_order1_roller():
    """The convergent order-1 roller of docs/roller-sizing.md (r = 5 mm, L = 5.2 mm, in the
    slot's outer edge of radius l' + r = 25.41 + 5 mm; static load 113.42 N at 875 rpm, the
    table's value; tests/validation/test_design_numbers.py derives it from the statics).

    * The free fit at twice the static load gives the Hertz penetration at the static load
      within its own force error over m1 (a force error e is a penetration error e/m1).
    * With m1 fixed at 1.08 (the sizing's criterion), the fit is the least squares written
      here (1e-12) and k is the paper's 2.4e5 N/mm^1.08 within the band the sizing promises
      for order 1 (-3.1 ... +2.0 %, plus half a unit of that 0.1 %); this row: +2.0 %.
    * The paper's law then gives the Hertz penetration at the static load within that band
      over m1 plus the fixed fit's error (~3 %).
    """
    D2, L, load = 10e-3, 5.2e-3, 113.42
    D1 = 2 * (25.41e-3 + 5e-3)
    delta = float(_hand_approach(load, D1, D2, L))
    assert line_contact_approach(load, D1, D2, L, **STEEL) == pytest.approx(delta, rel=1e-12)
    assert 0.5e-6 < delta < 1.5e-6  # sub-micrometre at ~100 N on 5 mm (measured 0.82 um)

    free = fit_hertz_contact(D1, D2, L, **STEEL, static_load=load)
    d_free = static_penetration(load, free.contact_parameters())
    assert abs(math.log(d_free / delta)) <= math.log1p(free.max_relative_error) / free.exponent + 1e-12
    assert free.max_relative_error < 3e-3

    fixed = fit_hertz_contact(D1, D2, L, **STEEL, static_load=load, exponent=1.08)
    forces = np.geomspace(0.2 * load, 2 * load, 200)
    k_hand = math.exp(np.mean(np.log(forces) - 1.08 * np.log(_hand_approach(forces, D1, D2, L))))
    assert fixed.stiffness == pytest.approx(k_hand, rel=1e-12)
    deviation = 100 * (fixed.stiffness_mm / 2.4e5 - 1)
    assert -3.15 <= deviation <= 2.05
    assert deviation == pytest.approx(2.0, abs=0.05)  # docs/roller-sizing.md's row

    paper = ContactParameters.paper()
    d_paper = static_penetration(load, paper)
    bound = (math.log(1.0315) + fixed.max_relative_error) / 1.08
    assert abs(math.log(d_paper / delta)) <= bound


# --------------------------------------------------------------------------- symbolic backend


@pytest.mark.exudyn  # simulates with Exudyn
def test_kernels_record_as_exudyn_symbolic_expressions():
    from cpva_mbs.run.exudyn import symbolic  # exudyn is a hard dependency: no skip
    esym = symbolic.esym
    xs = symbolic.SYMBOLIC
    pn, pf = ContactParameters.paper(), P_FRICTION
    was = esym.GetRecording()
    esym.SetRecording(True)
    try:
        a, b, c = esym.Real("a", 0.0), esym.Real("b", 0.0), esym.Real("c", 0.0)
        exprs = {
            "normal": (normal_force(xs, a, b, pn), lambda x, y, z: normal_force(xm, x, y, pn)),
            "friction": (friction_force(xs, a, b, c, pf),
                         lambda x, y, z: friction_force(xm, x, y, z, pf)),
            "creep": (creep_rate(xs, a, b, pf), lambda x, y, z: creep_rate(xm, x, y, pf)),
            "coulomb": (coulomb_force(xs, a, c, 0.2, 0.01),
                        lambda x, y, z: coulomb_force(xm, x, z, 0.2, 0.01)),
        }
        rng = np.random.default_rng(1)
        samples = {
            "normal": [(d, r, 0.0) for d, r in zip(rng.uniform(-5e-6, 2e-5, 30), rng.uniform(-1, 1, 30))],
            "friction": [(v, d, fn) for v, d, fn in zip(rng.uniform(-0.03, 0.03, 30),
                                                        rng.uniform(-1.5e-4, 1.5e-4, 30),
                                                        rng.uniform(-10, 1000, 30))],
            "creep": [(v, d, 0.0) for v, d in zip(rng.uniform(-0.03, 0.03, 30),
                                                  rng.uniform(-1.2e-4, 1.2e-4, 30))],
            "coulomb": [(v, 0.0, fn) for v, fn in zip(rng.uniform(-0.03, 0.03, 30),
                                                      rng.uniform(0, 1000, 30))],
        }
        for name, (expr, reference) in exprs.items():
            for x, y, z in samples[name]:
                a.SetValue(float(x))
                b.SetValue(float(y))
                c.SetValue(float(z))
                expected = float(reference(x, y, z))
                assert expr.Evaluate() == pytest.approx(expected, rel=1e-12, abs=1e-12 * (1 + abs(expected))), name
    finally:
        esym.SetRecording(was)
