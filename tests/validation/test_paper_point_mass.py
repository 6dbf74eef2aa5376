"""The paper's point-mass cases (Cirelli et al., Table 2, 40 s, 875 rpm, window 20-40 s).

References, independent of the code:

* tests/reference/pm_ode.py (the point-mass equations of docs/theory.md §2 integrated with
  SciPy's DOP853), analysed here by a least-squares harmonic fit: the order-1 case, its %Att,
  order-wise value, 2nd harmonic and swing;
* the 2nd harmonic a circular pendulum feeds back to the rotor, from docs/theory.md §2's
  kinetic energy expanded to second order in the swing (derived in
  test_second_harmonic_matches_the_second_order_expansion);
* the rigid bare rotor, T_nu / J, and the design rule's cancelling swing (docs/theory.md §2).

The paper reports %Att = 96 % for both single orders (Adams; window and band unstated):
tests/validation/test_paper_study.py compares with it. The README's digits are regression
records (tests/regression/cirelli_point_mass.toml).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import cpva_mbs as cm
from tests.conftest import MODELS
from tests.reference.pm_ode import Pendulum, simulate_reference
from tests.regression import load

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

CASES = {"pm_order1": [1.0], "pm_order2": [2.0], "pm_orders12": [1.0, 2.0]}
OMEGA = 875.0 * math.pi / 30  # rad/s
REG = load("cirelli_point_mass")


@pytest.fixture(scope="module")
def pm_runs():
    """name -> (model, result, attenuation) of the three PM cases at the model defaults."""
    out = {}
    for name in CASES:
        model = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml")
        run = cm.simulate(model, progress=False)
        out[name] = (model, run, cm.attenuation(run, cm.simulate_baseline(model, progress=False)))
    return out


def _amplitudes(time, signal, orders):
    """Least-squares amplitudes at the given orders of OMEGA (with a mean); over a whole number
    of base periods this is the DFT line amplitude at each order."""
    cols = [np.ones_like(time)]
    for o in orders:
        cols += [np.cos(o * OMEGA * time), np.sin(o * OMEGA * time)]
    c = np.linalg.lstsq(np.column_stack(cols), signal, rcond=None)[0]
    return np.array([math.hypot(c[1 + 2 * i], c[2 + 2 * i]) for i in range(len(orders))])


def _window(base_order=1.0, end=40.0, start=20.0):
    """The README's window: the last whole number of base periods (of the lowest excited
    order) that fits in 20-40 s."""
    period = 2 * math.pi / (base_order * OMEGA)
    return end - math.floor((end - start) / period + 1e-9) * period, end


@pytest.mark.parametrize("name", CASES)
def test_paper_pm_case_regression_and_criteria(pm_runs, name, record_property):
    """%Att and order-wise values of the README's PM rows (regression); every excited order
    attenuated >= 95 % (only the amplitude detuning ~Phi^2/16 = 5e-4 at
    0.09 rad leaves a residual); the bare rotor T_nu / J (rigid body, exact after the ramp;
    1e-4 relative for the spectrum's spline resampling, measured 4e-6)."""
    model, run, att = pm_runs[name]
    assert run.meta["solver"] == "rk67"
    record_property("attenuation_percent", att.percent)
    assert [o.order for o in att.orders] == CASES[name]
    REG.check(f"{name}.attenuation_percent", att.percent)
    for o in att.orders:
        REG.check(f"{name}.orderwise_{o.order:g}_percent", o.percent)
        assert o.percent >= 95.0, f"order {o.order}: {o.percent:.2f} %"
    for o, amplitude in zip(att.orders, model.excitation.amplitudes):
        assert o.without_absorbers == pytest.approx(amplitude / model.rotor.inertia, rel=1e-4)
    assert att.spectrum_with.window == pytest.approx(_window(min(CASES[name])), abs=1e-9)


@pytest.mark.parametrize("name", ["pm_order1", "pm_order2"])
def test_second_harmonic_matches_the_second_order_expansion(pm_runs, name, record_property):
    """The harmonic at 2 nu that circular pendula add to the rotor (README: 4.69 rad/s^2 at
    order 2 in the order-1 case; the PM residual is mostly this harmonic).

    Derivation (docs/theory.md §2): a pendulum's angular momentum about the axis is
    H = dT/d(theta') = m [r'^2 theta' + rho^2 (theta' + phi') + r' rho (2 theta' + phi') cos phi].
    With theta' = Omega (the rotor's residual is < 2 %) and phi = Phi sin(w t), w = nu Omega,
    cos phi = 1 - phi^2/2 gives the second-order part -m r' rho Omega phi^2, whose oscillating
    part (m r' rho Omega Phi^2 / 2) cos(2 w t) exerts on the rotor -dH/dt: a torque of amplitude
    m r' rho nu Omega^2 Phi^2 at 2 nu per pendulum. The rotor and pendula answer it linearly,
    with the pendula's effective inertia at 2 nu, J_a n^2 / (n^2 - 4 nu^2) (= -J_a / 3 at
    n = nu; J_a = N m (r' + rho)^2):
        A_2nu = N m r' rho nu Omega^2 Phi^2 / |J + J_a n^2 / (n^2 - 4 nu^2)|.
    Phi: the fundamental amplitude of the simulated swing over the window, itself checked
    against the design rule Phi = T_nu / (N m r' (r' + rho) Omega^2), which holds up to the
    residual fraction r (the pendula carry T_nu / (1 - r) when tuned just below nu) plus 0.5 %
    for the O(Phi^2) terms.

    Tolerance 1 %: the neglected terms are O(Phi^2) relative (the 4th-order term of cos phi:
    Phi^2 / 12 = 7e-4; the design-rule-to-actual corrections ~1e-3); measured 0.16 % (order
    1) and 0.21 % (order 2).
    Without the pendula's effective inertia the order-1 case would be 9 % off.
    """
    model, run, att = pm_runs[name]
    (g,) = model.absorbers
    nu = model.excitation.orders[0]
    t0, t1 = att.spectrum_with.window
    steady = (run.time >= t0 - 1e-9) & (run.time <= t1 + 1e-9)
    phi = _amplitudes(run.time[steady], run.swing[steady, 0], [nu])[0]
    r, rho, m, count, j = g.pivot_radius, g.length, g.mass, g.count, model.rotor.inertia
    residual = 1.0 - att.orders[0].percent / 100.0
    design_phi = model.excitation.amplitudes[0] / (count * m * r * (r + rho) * OMEGA**2)
    assert phi == pytest.approx(design_phi, rel=residual + 0.005)

    n2 = r / rho
    ja = count * m * (r + rho) ** 2
    predicted = count * m * r * rho * nu * OMEGA**2 * phi**2 / abs(j + ja * n2 / (n2 - 4 * nu * nu))
    harmonics = dict(zip(att.harmonic_orders, att.harmonic_with))
    simulated = harmonics[2 * nu]
    record_property("second_harmonic", f"{simulated:.4f} vs {predicted:.4f}")
    assert simulated == pytest.approx(predicted, rel=0.01)
    # README: "the residual of the PM cases is mostly the 2nd (resp. 4th) order"
    assert simulated > 0.5 * sum(harmonics.values())
    if name == "pm_order1":
        REG.check("pm_order1.harmonic_2_rad_s2", simulated)


def test_order1_case_matches_the_scipy_reference(pm_runs, record_property):
    """pm_order1 against tests/reference/pm_ode.py (DOP853, rtol 1e-8: moving it to 1e-10
    changes these numbers by < 1e-6), sampled at the model's step, analysed over the same
    window by a least-squares fit of orders 1-4 (the README's band), the bare rotor being
    T_1 / J (rigid body).

    Tolerances: %Att and order-wise 0.005 points, the 2nd harmonic 0.005 rad/s^2 (the README's
    printed precision: an independent implementation must give its digits); measured 5e-4
    points and 3.5e-4 rad/s^2 (RK67 at 2.5e-3 s and the spline resampling of the code's
    spectrum against DOP853 and the direct fit). Swing amplitude 1e-3 relative (measured 1e-4).
    """
    model, run, att = pm_runs["pm_order1"]
    (g,) = model.absorbers
    pendula = [Pendulum(g.mass, g.pivot_radius, g.length) for _ in range(g.count)]
    step = run.meta["step"]
    t, _, _, acc, phi = simulate_reference(model.rotor.inertia, OMEGA, pendula, model.excitation.orders,
                                           model.excitation.amplitudes, model.excitation.ramp_time, 40.0, step,
                                           rtol=1e-8)
    t0, t1 = _window()
    steady = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    amps = _amplitudes(t[steady], acc[steady], [1.0, 2.0, 3.0, 4.0])
    bare = model.excitation.amplitudes[0] / model.rotor.inertia
    ref_percent = 100.0 * (1.0 - amps.sum() / bare)
    ref_orderwise = 100.0 * (1.0 - amps[0] / bare)
    record_property("reference", f"%Att {ref_percent:.4f}, order-wise {ref_orderwise:.4f}, A2 {amps[1]:.4f}")

    assert att.percent == pytest.approx(ref_percent, abs=0.005)
    assert att.orders[0].percent == pytest.approx(ref_orderwise, abs=0.005)
    assert dict(zip(att.harmonic_orders, att.harmonic_with))[2.0] == pytest.approx(amps[1], abs=0.005)
    steady_code = (run.time >= t0 - 1e-9) & (run.time <= t1 + 1e-9)
    assert (_amplitudes(run.time[steady_code], run.swing[steady_code, 0], [1.0])[0]
            == pytest.approx(_amplitudes(t[steady], phi[steady, 0], [1.0])[0], rel=1e-3))
    # the README's printed numbers from the reference alone, to their last digit
    assert abs(ref_percent - 94.70) <= 0.005
    assert abs(ref_orderwise - 99.87) <= 0.005
    assert abs(amps[1] - 4.69) <= 0.005
