"""Trapezoidal (T) CPVA on a rigid rotor: the Exudyn model against independent references.

References: the paper's Table 2 orders, the independent four-bar kinematics and energy of
tests/reference/four_bar.py (linear order, energy-integral order vs amplitude, the inertia
functions' Taylor coefficients; nothing from cpva_mbs), the closed-form linear frequency
response (derived below from the T's own Lagrangian, and docs/theory.md §2's with the
Euler–Savary equivalent point mass), a redundant constrained Exudyn model
(tests/reference/t_constraint_model.py: open chain + distance constraint, generalized-α), and
conservation of energy and angular momentum.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import cpva_mbs as cm
from cpva_mbs.design.trapezoidal import design_trapezoid
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.components.morphologies import TrapezoidalGroup
from cpva_mbs.components.rotors import RigidRotor
from tests.conftest import MODELS
from tests.reference.four_bar import Pendulum
from tests.reference.t_constraint_model import (
    TPendulum,
    energy_and_momentum,
    loop_residual,
    simulate_constraint_model,
)

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

J = 0.06
SPEED_RPM = 875.0
OMEGA = SPEED_RPM * math.pi / 30
PAPER = MODELS / "cirelli_morphologies"

TABLE2_ORDERS = {  # linear orders of the paper's Table 2 rows with I_G (docs/theory.md §3)
    "t_conv_order1": 0.9987,
    "t_conv_order2": 1.9980,
    "t_dive_order1": 0.9980,
    "t_dive_order2": 1.9977,
}


def _model(groups, orders=(), amplitudes=(), *, inertia=J, ramp=5.0, end=40.0, steady=20.0):
    return Model(
        rotor=RigidRotor(inertia, SPEED_RPM),
        excitation=Excitation(tuple(orders), tuple(amplitudes), (), ramp),
        absorbers=tuple(groups),
        simulation=SimulationSpec(end_time=end),
        analysis=AnalysisSpec(steady_from=steady),
        meta=Meta(title="test"),
    )


def _paper_group(name: str) -> TrapezoidalGroup:
    return cm.load_model(PAPER / f"{name}.toml").absorbers[0]


def _reference(geom) -> Pendulum:
    """The independent pendulum (tests/reference/four_bar.py) of a geometry's fields."""
    return Pendulum.from_fields(geom.chord_angle, geom.link_angle, geom.mass_offset, geom.link_length,
                                geom.chord_distance, geom.mass, geom.inertia)


def _reference_coefficients(geom):
    """A(0), B(0), C(0) and A''(0) of one T pendulum (kg m^2, per rad, per rad^2) from the
    independent kinematics (finite differences of its loop closure, ~1e-10)."""
    ref = _reference(geom)
    a0, b0, c0 = (float(x) for x in ref.coefficients(np.zeros(())))
    return a0, b0, c0, ref.a2()


def _measured_order(time, swing, speed):
    """Order of a free oscillation: mean spacing of its upward zero crossings (roots of a cubic
    spline through the samples, fitted by least squares against their index) vs the rotor
    speed. A periodic motion crosses any level exactly once per period in each direction, so
    the asymmetry of beta(t) (beta_min != -beta_max) does not bias it."""
    spline = CubicSpline(time, swing)
    roots = spline.roots(extrapolate=False)
    up = roots[spline(roots, 1) > 0]
    period = np.polyfit(np.arange(len(up)), up, 1)[0]
    return 2 * math.pi / (period * speed), len(up)


# --------------------------------------------------------------------------------------------
# 1. Free vibration at constant rotor speed
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(TABLE2_ORDERS))
def test_free_vibration_order_matches_table2(name, record_property):
    """One pendulum on a rotor of 1e6 kg m^2 (speed constant to ~1e-11, asserted < 1e-8),
    released at beta = 2e-3 rad, 40 periods, step = half the default (48 per period).

    Tolerances:
    * Table 2 (4 digits): 0.05 %, a unit of the table's last digit (0.01 % at 0.9987, 0.05 % at
      1.998).
    * vs the exact order at this amplitude (the independent period integral of
      tests/reference/four_bar.py between beta0 and the turning point of equal energy, ~1e-11):
      3e-8. Measured residual 1e-9 to 8e-9: halving the step again moves the result by
      < 1.5e-9 (RK67), the rest is the mass matrix's table interpolation (relative error
      < 1e-8, InertiaPolynomials.TABLE_POINTS) and the spline's zero crossings.
    * vs the linear order (the reference's, small-amplitude limit): the amplitude correction
      n(Phi) = n (1 - k Phi^2) with k from the reference's period integral at Phi = 0.1 rad
      (0.31, 0.09, 0.012, 0.032 for conv 1, conv 2, div 1, div 2; a circle has 1/16) and Phi0
      the equivalent amplitude of beta0 = 2e-3 (1.7e-3 to 2.3e-3 rad): k Phi0^2 <= 9e-7;
      tolerance 1.5 k Phi0^2 (k varies by < 1 % between Phi0 and 0.1) plus the 3e-8 above.
    """
    group = replace(_paper_group(name), count=1, initial_swing=2e-3)
    ref = _reference(group.geometry)
    n_lin = ref.linear_order()
    assert group.design().linear_order == pytest.approx(n_lin, abs=1e-9)
    end = 40 * 2 * math.pi / (n_lin * OMEGA)
    model = _model([group], inertia=1e6, end=end, steady=0.0)
    res = cm.simulate(model, step=cm.default_step(model) / 2)
    speed = float(np.mean(res.rotor_speed))
    assert np.ptp(res.rotor_speed) / speed < 1e-8
    order, crossings = _measured_order(res.time, res.swing[:, 0], speed)
    assert crossings >= 39
    record_property("order", order)

    assert order == pytest.approx(TABLE2_ORDERS[name], rel=5e-4)

    phi0 = abs(float(ref.equivalent_angle(group.initial_swing)))
    exact = ref.amplitude_order(group.initial_swing)
    assert order == pytest.approx(exact, rel=3e-8)

    at_01 = ref.amplitude_order(ref.beta_at_equivalent_angle(0.1), ref.beta_at_equivalent_angle(-0.1))
    k = (1 - at_01 / n_lin) / 0.1**2
    assert 0 < k < 1
    assert order == pytest.approx(n_lin, rel=1.5 * k * phi0**2 + 3e-8)
    # The amplitude correction is resolved: the simulated order sits below the linear one by
    # k Phi0^2 to within 10 % for the strongly softening convergent order-1 row.
    if k * phi0**2 > 5e-7:
        # fails if the measured order drifts from the amplitude correction (a real check)
        softening = 1 - order / n_lin
        assert softening == pytest.approx(k * phi0**2, rel=0.1)


# --------------------------------------------------------------------------------------------
# 2. Small-amplitude forced response vs linear theory
# --------------------------------------------------------------------------------------------
def _linear_t_response(a0, b0, c0, a2, count, torque, omega, damping, inertia=J):
    """Rotor acceleration amplitude and swing amplitude of N T pendula, linear theory.

    From T = 1/2 J w^2 + sum [1/2 A(s) w^2 + B(s) w s' + 1/2 C(s) s'^2], w = Omega + psi',
    A = A0 + 1/2 A'' s^2 + ..., (A'(0) = 0: G moves tangentially at the central pose),
    B = B0 + ..., C = C0 + ..., viscous damping c s' on each s, torque T e^{i w t}:
      rotor:    (J + N A0) psi'' + N B0 s'' = T
      pendulum: B0 psi'' + C0 s'' + c s' + k_s s = 0,  k_s = -1/2 A''(0) Omega^2
    (the B' s' w terms cancel; A' w^2 is linear in s only through A'' s Omega^2). At frequency
    w: s = -B0 psi'' / (k_s - w^2 C0 + i w c), s'' = -w^2 s, hence
      |psi''| = T / |J + N A0 + N B0^2 w^2 / (k_s - w^2 C0 + i w c)|,
      |s| = |B0| |psi''| / |k_s - w^2 C0 + i w c|.
    """
    ks = -0.5 * a2 * OMEGA**2
    den = ks - omega**2 * c0 + 1j * omega * damping
    acc = torque / abs(inertia + count * a0 + count * b0**2 * omega**2 / den)
    return acc, abs(b0) * acc / abs(den), ks


def _equivalent_point_mass(geom, count):
    """Linear order and J_a = N m'(r' + rho)^2 (kg m^2) of the equivalent point masses, from
    the reference (tests/reference/four_bar.py)."""
    ref = _reference(geom)
    rp, rho = ref.equivalent_point_mass()
    return ref.linear_order(), count * geom.mass * (rp + rho) ** 2


def test_small_amplitude_forced_response_matches_linear_theory(record_property):
    """A convergent T pair designed to order 1.25 (the chord and body of Table 2's order-1
    row, m_G and I_G shared by the pair as in the model files), excited at order 1 with
    0.05 N m, damped to zeta = 0.05 on beta; 20 s, window 10-20 s.

    Tolerance 1 %: the swing is ~2e-4 rad, so the nonlinear terms are ~1e-7
    relative; the free transient decays as exp(-zeta n Omega t) < 1e-19 by the window; RK67
    at 48 steps per excitation period is far below 1e-4 (measured agreement with the T's own
    linearisation: 1.3e-6).
    """
    N, zeta, nu, torque = 2, 0.05, 1.0, 0.05
    geom = design_trapezoid(1.25, math.radians(40.0), math.radians(10.0), 0.07243, 1.435, 87.215e-6)
    # A0, B0, C0, A''(0) from the independent kinematics (not the model's own fit)
    a0, b0, c0, a2 = _reference_coefficients(geom)
    ks = -0.5 * a2 * OMEGA**2
    c = 2 * zeta * math.sqrt(ks * c0)  # damping ratio zeta of the pendulum at constant speed
    group = TrapezoidalGroup(N, geom, bearing_damping=c)
    res = cm.simulate(_model([group], [nu], [torque], ramp=2.0, end=20.0, steady=10.0))
    acc = cm.spectrum(res).amplitude_at_order(nu)
    swing = cm.spectrum(res, channel=res.pendulum_labels[0], derivative=0).amplitude_at_order(nu)

    expected, swing_expected, _ = _linear_t_response(a0, b0, c0, a2, N, torque, nu * OMEGA, c)
    record_property("acc_sim", acc)
    record_property("acc_linear_T", expected)
    assert acc == pytest.approx(expected, rel=0.01)
    assert swing == pytest.approx(swing_expected, rel=0.01)
    assert abs(acc - torque / J) / acc > 0.05  # the bare rotor is far away: the test can fail

    # docs/theory.md §2's closed form with the Euler–Savary equivalent point mass (the
    # reference's centre of curvature of G's path; m' = m_G since r' + rho = |OG|).
    n, ja = _equivalent_point_mass(geom, N)
    pm = torque / abs(J + ja * (n**2 + 2j * zeta * n * nu) / (n**2 - nu**2 + 2j * zeta * n * nu))
    record_property("acc_equivalent_pm", pm)
    assert acc == pytest.approx(pm, rel=0.01)
    # Why the two linear predictions differ (0.26 % here): the point mass carries no rotary
    # inertia, while the T's A0 and B0 contain I_G and I_G gamma'(0). With I_G = 0 the two
    # closed forms coincide (pure arithmetic, no simulation).
    geom0 = replace(geom, inertia=0.0)
    a00, b00, c00, a20 = _reference_coefficients(geom0)
    c_0 = 2 * zeta * math.sqrt(-0.5 * a20 * OMEGA**2 * c00)
    lin0, _, _ = _linear_t_response(a00, b00, c00, a20, N, torque, nu * OMEGA, c_0)
    n0, ja0 = _equivalent_point_mass(geom0, N)
    pm0 = torque / abs(J + ja0 * (n0**2 + 2j * zeta * n0 * nu) / (n0**2 - nu**2 + 2j * zeta * n0 * nu))
    assert lin0 == pytest.approx(pm0, rel=1e-6)


# --------------------------------------------------------------------------------------------
# 3. Nonlinear dynamics vs an independent constrained formulation
# --------------------------------------------------------------------------------------------
def test_large_swing_matches_constraint_model_and_conserves_energy():
    """Two convergent order-1 T pendula (Table 2), on opposite sides (0.3 and 0.3 + pi rad),
    released at beta = 0.3 and 0.15 rad on the free rotor (J = 0.06): 2 s, no torque. The
    rotor speed swings by ~4 % as rotor and pendula exchange momentum.

    Reference: tests/reference/t_constraint_model.py with generalized-alpha, spectral radius
    1, at h = 2.5e-4, 1.25e-4, 6.25e-5 s. It converges as h^2 (differences fall 4x per
    halving), so the Richardson value R2 = (4 x(h/4) - x(h/2))/3 is O(h^4) and its error is
    bounded by |R1 - R2| (R1 from h, h/2; ~16x R2's error). cpva_mbs (RK67, default step)
    carries its own error, bounded by the change when its step is halved (6th order). The
    samples must agree within twice the sum of the two estimates: ~1.5e-5 rad in beta (5e-5
    of the swing) and ~1e-4 rad/s in rotor speed (3e-5 of its 3.9 rad/s swing); measured
    4e-6 rad and 2e-5 rad/s. A model that dropped I_G would shift the order by 0.6 % and the
    phase by ~1 rad over this run.
    """
    base = _paper_group("t_conv_order1")
    groups = [
        replace(base, count=1, angle_offset=0.3, initial_swing=0.3),
        replace(base, count=1, angle_offset=0.3 + math.pi, initial_swing=0.15),
    ]
    end = 2.0
    model = _model(groups, end=end, steady=0.0)
    res = cm.simulate(model)
    h = res.meta["step"]
    fine = cm.simulate(model, step=h / 2)
    pendula = [TPendulum.from_geometry(g.geometry, angle=g.angle_offset, beta0=g.initial_swing) for g in groups]
    refs = [simulate_constraint_model(J, OMEGA, pendula, end_time=end, step=s, output_step=h)
            for s in (2.5e-4, 1.25e-4, 6.25e-5)]
    assert all(r.ok for r in refs)
    np.testing.assert_allclose(refs[-1].time, res.time, atol=1e-9)

    for key, cp, cp_fine in (("beta", res.swing, fine.swing[::2]),
                             ("rotor_speed", res.rotor_speed, fine.rotor_speed[::2])):
        x1, x2, x3 = (getattr(r, key) for r in refs)
        r1, r2 = (4 * x2 - x1) / 3, (4 * x3 - x2) / 3
        e_ref = np.abs(r1 - r2).max()
        e_cpva = np.abs(cp - cp_fine).max()
        assert np.abs(x2 - x3).max() < 0.35 * np.abs(x1 - x2).max()  # second-order convergence
        assert np.abs(cp - r2).max() < 2 * (e_ref + e_cpva), key
    assert np.ptp(res.rotor_speed) / OMEGA > 0.03  # rotor and pendula really exchange momentum
    assert np.abs(res.swing).max() > 0.29  # large, nonlinear swing
    assert max(loop_residual(p, refs[-1].beta[:, k], refs[-1].gamma[:, k]) for k, p in enumerate(pendula)) < 1e-10
    e_ref, h_ref = energy_and_momentum(J, pendula, refs[-1])
    assert np.ptp(e_ref) / e_ref[0] < 1e-6  # the reference is itself conservative (6e-8)

    # Energy and angular momentum of the cpva_mbs run, from the reference's inertia functions
    # (exact loop closure, first differences ~1e-12; tests/reference/four_bar.py):
    # E = 1/2 (J + sum A) w^2 + sum B w s' + 1/2 sum C s'^2, H = (J + sum A) w + sum B s'.
    # Tolerance 1e-7: the mass matrix comes from a table of the fitted A, B, C with relative
    # error < 1e-8 (the integrated system conserves its own energy, which differs from the
    # exact one by that much); RK67 adds < 1e-9 (measured: E 2e-8, H 6e-9).
    w = res.rotor_speed
    energy, momentum = 0.5 * J * w**2, J * w
    for k, g in enumerate(groups):
        a, b, c = _reference(g.geometry).coefficients(res.swing[:, k])
        sd = res.swing_rate[:, k]
        energy = energy + 0.5 * a * w**2 + b * w * sd + 0.5 * c * sd**2
        momentum = momentum + a * w + b * sd
    assert np.ptp(energy) / energy[0] < 1e-7
    assert np.ptp(momentum) / momentum[0] < 1e-7
    # Same physical energy as the constraint model (independent bodies, same initial state).
    assert energy[0] == pytest.approx(e_ref[0], rel=1e-12)
    assert momentum[0] == pytest.approx(h_ref[0], rel=1e-12)


# --------------------------------------------------------------------------------------------
# 4. Paper cases
# --------------------------------------------------------------------------------------------
PAPER_CASES = ["t_conv_order1", "t_conv_order2", "t_dive_order1", "t_dive_order2",
               "t_conv_orders12", "t_dive_orders12"]


@pytest.mark.parametrize("name", PAPER_CASES)
def test_paper_case_attenuation(name, record_property):
    """The paper's T cases, 40 s, window 20-40 s: the order-wise attenuation equals the linear
    prediction at the amplitude-dependent order (below) and is >= 85 %; %Att recorded.

    Why 90 % should hold, and how close it is: Table 2's rows are tuned 0.10-0.13 % below the
    excitation order (0.9987, 1.9980, 0.9980, 1.9977 with I_G); at the steady swing the
    amplitude softening of test 1 detunes them further (conv order 2 at Phi = 0.10 rad:
    n = 1.9961). docs/theory.md §2's linear formula evaluated at that amplitude-dependent order,
    J / |J + sum J_a n^2/(n^2 - nu^2)|, predicts the residual: the order-1 pairs
    (J_a n^2 = 0.015 kg m^2) leave 1.5-3 %, but an order-2 pair (m_G shared by the pair as the
    model files say, J_a n^2 = 0.011 kg m^2 against J = 0.06) leaves 9 % (90.8 % predicted,
    91.1 % simulated for conv order 2); in the combined convergent case the order-1 pair's
    negative inertia at order 2 and the larger order-2 swing (Phi = 0.118 rad, n = 1.9954)
    give 89.2 % predicted, 89.3 % simulated: below the criterion (a physical result, step
    converged: halving the step moves it by 0.001 points). The paper's Adams values (order 1:
    92 % conv, 93 % div; order 2: 85 % conv, 90 % div) are of the same kind.
    """
    model = cm.load_model(PAPER / f"{name}.toml")
    run = cm.simulate(model)
    att = cm.attenuation(run, cm.simulate_baseline(model))
    record_property("att_percent", round(att.percent, 3))
    for o in att.orders:
        record_property(f"order_{o.order:g}_percent", round(o.percent, 3))
    assert len(att.orders) == len(model.excitation.orders)
    # The bare rotor: T/J at each order (the baseline is what the attenuation is against).
    for o, amp in zip(att.orders, model.excitation.amplitudes):
        assert o.without_absorbers == pytest.approx(amp / J, rel=2e-3)
    # Prediction: docs/theory.md §2's undamped linear formula with every group at its amplitude-
    # dependent order n_g(Phi_g) (the reference's energy integral, tests/reference/four_bar.py),
    # Phi_g the steady equivalent swing amplitude of the simulation. It neglects the harmonics
    # the pendula generate and I_G's 0.2 % effect on the coupling (test 2), so 1 point is allowed.
    steady = run.time >= att.spectrum_with.window[0]
    swing = run.swing[steady]
    columns = 0
    groups = []
    for group in model.absorbers:
        width = group.count if group.simulate_each else 1  # one representative per group
        beta = swing[:, columns:columns + width]
        columns += width
        ref = _reference(group.geometry)
        phi = float(np.abs(ref.equivalent_angle(beta)).max())
        n = ref.amplitude_order(ref.beta_at_equivalent_angle(phi), ref.beta_at_equivalent_angle(-phi))
        groups.append((_equivalent_point_mass(group.geometry, group.count)[1], n))
        if name == "t_conv_orders12" and ref.linear_order() > 1.5:
            # README: "order 1.9954 at the 0.12 rad swing of the combined case" (printed
            # precision; the swing is the simulation's, the order the reference's integral)
            assert phi == pytest.approx(0.12, abs=0.005) and n == pytest.approx(1.9954, abs=5e-5), (phi, n)
    for o in att.orders:
        nu = o.order
        predicted = 100 * (1 - J / abs(J + sum(ja * n * n / (n * n - nu * nu) for ja, n in groups)))
        assert o.percent == pytest.approx(predicted, abs=1.0), f"order {nu:g}: {o.percent:.2f} % vs {predicted:.2f} %"
        assert o.percent >= 85.0  # the paper's worst T case (conv order 2, 85 %)
