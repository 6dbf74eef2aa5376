"""Point-mass CPVA on a rigid rotor: the Exudyn model against independent references."""
from __future__ import annotations

import math

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.analysis import spectrum_of
from cpva_mbs.model import Excitation, Meta, Model, SimulationSpec, AnalysisSpec
from cpva_mbs.components.morphologies import PointMassGroup
from cpva_mbs.components.rotors import RigidRotor
from tests.reference.pm_ode import Pendulum, angular_momentum, kinetic_energy, simulate_reference

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

J = 0.06
SPEED_RPM = 875.0
OMEGA = SPEED_RPM * math.pi / 30


def _model(groups, orders, amplitudes, *, ramp=5.0, end=40.0, steady=20.0, step=None):
    return Model(
        rotor=RigidRotor(J, SPEED_RPM),
        excitation=Excitation(tuple(orders), tuple(amplitudes), (), ramp),
        absorbers=tuple(groups),
        simulation=SimulationSpec(end_time=end, step=step),
        analysis=AnalysisSpec(steady_from=steady),
        meta=Meta(title="test"),
    )


def test_linear_regime_matches_closed_form():
    """Small torque, detuned and damped pendula: steady rotor acceleration at the excitation
    order equals docs/theory.md §2's closed form T/|J + J_a (n^2 + 2i z n v)/(n^2 - v^2 + 2i z n v)|.

    1 % tolerance: the residual nonlinearity at a 2e-3 rad swing is ~1e-6, the
    free transient has decayed by exp(-zeta n Omega t) < 1e-20 by the window, and RK4's
    amplitude error at ~60 steps per period is < 1e-5.
    """
    n, zeta, nu, N, m, r = 1.25, 0.05, 1.0, 2, 0.5, 0.05
    rho = r / n**2
    c = 2 * zeta * m * rho**2 * n * OMEGA  # bearing damping giving damping ratio zeta
    torque = 0.05
    group = PointMassGroup(count=N, mass=m, pivot_radius=r, length=rho, bearing_damping=c)
    model = _model([group], [nu], [torque], ramp=2.0, end=20.0, steady=10.0)
    res = cm.simulate(model)
    acc = cm.spectrum(res).amplitude_at_order(nu)
    ja = N * m * (r + rho) ** 2
    expected = torque / abs(J + ja * (n**2 + 2j * zeta * n * nu) / (n**2 - nu**2 + 2j * zeta * n * nu))
    assert acc == pytest.approx(expected, rel=0.01)
    # The same closed form without absorbers (J alone) is far away: the test can fail.
    assert abs(acc - torque / J) / acc > 0.05
    # Swing amplitude: phi = (1 + n^2) v^2 psi / D with psi = -acc/(v Omega)^2.
    swing = cm.spectrum(res, channel=res.pendulum_labels[0], derivative=0).amplitude_at_order(nu)
    psi = expected / (nu * OMEGA) ** 2
    phi = (1 + n**2) * nu**2 * psi / abs(n**2 - nu**2 + 2j * zeta * n * nu)
    assert swing == pytest.approx(phi, rel=0.01)


def _compare_with_reference(groups, orders, amplitudes, ramp, end, steady, rel):
    model = _model(groups, orders, amplitudes, ramp=ramp, end=end, steady=steady)
    res = cm.simulate(model)
    dt = res.meta["output_step"]
    pendula = [
        Pendulum(g.mass, g.pivot_radius, g.length, g.bearing_damping) for g in groups for _ in range(g.count)
    ]
    t, _, _, acc_ref, phi_ref = simulate_reference(J, OMEGA, pendula, orders, amplitudes, ramp, end, dt)
    np.testing.assert_allclose(res.time, t, atol=1e-9)
    kw = dict(speed=OMEGA, base=1.0, steady_from=steady)
    s_exu = spectrum_of(res.time, res.rotor_acceleration, **kw)
    s_ref = spectrum_of(t, acc_ref, **kw)
    checked = 0
    for order in (1, 2, 3, 4):
        ref = s_ref.amplitude_at_order(order)
        if ref < 1e-3:  # lines at the numerical noise floor carry no physics
            continue
        assert s_exu.amplitude_at_order(order) == pytest.approx(ref, rel=rel), f"order {order}"
        checked += 1
    assert checked >= 2
    # Swing histories agree sample by sample too.
    assert np.max(np.abs(res.swing - phi_ref)) < rel * np.max(np.abs(phi_ref))
    return res


def test_nonlinear_paper_order1_matches_solve_ivp():
    """Paper order-1 PM case (swing ~0.09 rad, nonlinear harmonics at orders 2 and 3):
    order amplitudes within 1 % of DOP853 at rtol 1e-10."""
    group = PointMassGroup(count=2, mass=1.435, pivot_radius=0.03621, length=0.03621)
    _compare_with_reference([group], [1.0], [5.698], ramp=2.0, end=12.0, steady=6.0, rel=0.01)


def test_nonlinear_two_groups_with_damping_matches_solve_ivp():
    """Two groups tuned to different orders (mistuned 1.05 and 2.1), bearing damping, both
    orders excited hard (swing > 0.2 rad): order amplitudes within 1 %."""
    g1 = PointMassGroup(count=2, mass=1.0, pivot_radius=0.04, length=0.04 / 1.05**2, bearing_damping=2e-4)
    g2 = PointMassGroup(count=3, mass=0.3, pivot_radius=0.06, length=0.06 / 2.1**2, bearing_damping=5e-5, angle_offset=0.3)
    res = _compare_with_reference([g1, g2], [1.0, 2.0], [18.0, 8.0], ramp=2.0, end=12.0, steady=6.0, rel=0.01)
    assert np.abs(res.swing).max() > 0.2  # genuinely nonlinear


def test_energy_and_momentum_conserved_without_torque_or_damping():
    """Free motion from a 0.5 rad initial swing: kinetic energy and angular momentum (computed
    in the test from docs/theory.md §2's T) stay constant. Tolerance 1e-7 relative: RK4's error per
    period at 64 steps/period is ~1e-9 of the oscillation energy, itself ~2 % of the total."""
    groups = [
        PointMassGroup(count=2, mass=1.435, pivot_radius=0.03621, length=0.03621, initial_swing=0.5),
        PointMassGroup(count=2, mass=0.2085, pivot_radius=0.06557, length=0.01639, initial_swing=-0.3, angle_offset=1.0),
    ]
    model = _model(groups, [], [], end=5.0, steady=0.0)
    res = cm.simulate(model)
    pendula = [Pendulum(g.mass, g.pivot_radius, g.length) for g in groups for _ in range(g.count)]
    e = kinetic_energy(J, pendula, res.rotor_speed, res.swing, res.swing_rate)
    h = angular_momentum(J, pendula, res.rotor_speed, res.swing, res.swing_rate)
    assert np.ptp(e) / e[0] < 1e-7
    assert np.ptp(h) / h[0] < 1e-7
    # The motion is not trivial: the pendula swing and exchange energy with the rotor.
    assert np.ptp(res.rotor_speed) / OMEGA > 1e-3
