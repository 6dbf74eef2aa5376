"""Unit tests of the one-degree-of-freedom impact kernel (cpva_mbs.contact.impact).

References are independent of the implementation: textbook closed forms (linear oscillator,
Hertz), numerical quadrature of the contact-time integral, a fixed-step RK4 integration written
out here with the force law typed by hand, momentum and energy balances, and the first-order
Hunt-Crossley restitution e = 1 - (2/3) alpha v_in.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from cpva_mbs.contact import ContactParameters, impact_response, undamped_impact

PAPER = ContactParameters.paper()
ROLLER_MASS, CARRIER_MASS = 0.36, 2.87  # kg; a light roller and a heavy pendulum body


def _undamped(stiffness: float, exponent: float) -> ContactParameters:
    return ContactParameters(stiffness, exponent, damping=0.0)


# --- closed form ----------------------------------------------------------------------------


def test_undamped_closed_form_matches_textbook_and_quadrature():
    m, v, k = 0.36, 0.2, 4.17e8
    # Linear spring: half a period of sqrt(k/m), amplitude v sqrt(m/k), peak k * amplitude.
    d_max, f_max, t_c = undamped_impact(v, m, _undamped(k, 1.0))
    assert d_max == pytest.approx(v * math.sqrt(m / k), rel=1e-13)
    assert f_max == pytest.approx(k * v * math.sqrt(m / k), rel=1e-13)
    assert t_c == pytest.approx(math.pi * math.sqrt(m / k), rel=1e-13)
    # Hertz point contact: the classical contact time 2.9432 d_max / v (Johnson, Contact
    # Mechanics §11.4; the constant is quoted to 5 digits, hence 1e-4).
    d_max, _, t_c = undamped_impact(v, m, _undamped(k, 1.5))
    assert t_c == pytest.approx(2.9432 * d_max / v, rel=1e-4)
    # The paper's m1 = 1.08: the duration integral evaluated by quadrature (after s = d/d_max,
    # the 1/sqrt singularity at s = 1 is handled by quad's algebraic weight).
    n = PAPER.exponent + 1.0
    d_max, f_max, t_c = undamped_impact(v, m, PAPER)
    assert 0.5 * m * v * v == pytest.approx(PAPER.stiffness * d_max**n / n, rel=1e-13)
    assert f_max == pytest.approx(PAPER.stiffness * d_max**PAPER.exponent, rel=1e-13)
    # 1/sqrt(1 - s^n) = w(s) / sqrt(1 - s) with w = sqrt((1 - s)/(1 - s^n)), smooth on [0, 1).
    w = lambda s: math.sqrt((1.0 - s) / (1.0 - s**n)) if s < 1.0 else 1.0 / math.sqrt(n)
    integral, _ = quad(w, 0.0, 1.0, weight="alg", wvar=(0.0, -0.5), epsabs=0.0, epsrel=1e-13)
    assert t_c == pytest.approx(2.0 * d_max / v * integral, rel=1e-10)


# --- undamped impact --------------------------------------------------------------------------


@pytest.mark.parametrize("exponent", [1.0, 1.08, 1.5])
@pytest.mark.parametrize("mass,velocity", [(ROLLER_MASS, 0.05), (CARRIER_MASS, 0.5)])
def test_undamped_impact_is_elastic_and_matches_closed_form(exponent, mass, velocity):
    law = _undamped(PAPER.stiffness, exponent)
    r = impact_response(velocity, mass, law)
    d_max, f_max, t_c = undamped_impact(velocity, mass, law)
    # rtol = 1e-10 integration on O(1) scaled states: observed errors are ~1e-9 relative at
    # most (the dense-output event location), so 1e-8 leaves a margin of ten.
    assert r.restitution == pytest.approx(1.0, abs=1e-8)
    assert r.max_penetration == pytest.approx(d_max, rel=1e-8)
    assert r.peak_force == pytest.approx(f_max, rel=1e-8)
    assert r.duration == pytest.approx(t_c, rel=1e-8)
    # Momentum: the force reverses the velocity, J = 2 m v_in (the impulse is its own state).
    assert r.impulse == pytest.approx(2.0 * mass * velocity, rel=1e-8)
    assert r.energy_lost == pytest.approx(0.0, abs=1e-8 * 0.5 * mass * velocity**2)


# --- energy and momentum balance of the paper's law -----------------------------------------


def _rk4_dissipation(v_in: float, m: float, p: ContactParameters, steps: int) -> float:
    """Work dissipated by the damper, J: fixed-step RK4 of (d, d', D) with the force typed out.

    D' = c |d'|^m2 d^m3 |d'| (damper force times rate, >= 0). The clamp at F >= 0 is typed in
    too, and asserted never to act (so the damper term alone dissipates). The grid spans 1.5
    times the Hertz-like estimate of the duration from d_max alone; the crossing d = 0 in the
    last step is located by linear interpolation (D' ~ d^m3 is ~0 there).
    """
    k, m1, c, m2, m3 = (p.stiffness, p.exponent, p.damping, p.damping_exponent,
                        p.indentation_exponent)
    d_max = ((m1 + 1.0) * m * v_in**2 / (2.0 * k)) ** (1.0 / (m1 + 1.0))
    h = 1.5 * 4.0 * d_max / v_in / steps

    def f(y):
        d, v, _ = y
        if d <= 0.0:
            return np.array([v, 0.0, 0.0])
        damper = c * math.copysign(abs(v) ** m2, v) * d**m3
        force = k * d**m1 + damper
        assert force > 0.0, "the clamp acted: the damper-only dissipation would be wrong"
        return np.array([v, -force / m, damper * v])

    y = np.array([0.0, v_in, 0.0])
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y_new = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if y_new[0] <= 0.0 and y_new[1] < 0.0:
            frac = y[0] / (y[0] - y_new[0])
            return float(y[2] + frac * (y_new[2] - y[2]))
        y = y_new
    raise AssertionError("RK4 reference did not reach separation")


@pytest.mark.parametrize("mass,velocity", [(ROLLER_MASS, 0.2), (ROLLER_MASS, 1.0), (CARRIER_MASS, 0.5)])
def test_paper_law_energy_and_momentum_balance(mass, velocity):
    r = impact_response(velocity, mass, PAPER)
    dissipated = _rk4_dissipation(velocity, mass, PAPER, steps=20_000)
    # Check the reference's own convergence: RK4 at 20 000 vs 40 000 steps agree to ~2e-10
    # (the d^m1 kink at d = 0 costs RK4 its order only where d, hence D', is ~0), so 1e-6
    # is a statement about the kernel, not about the reference (observed: ~6e-10).
    assert dissipated == pytest.approx(_rk4_dissipation(velocity, mass, PAPER, 40_000), rel=1e-8)
    assert r.energy_lost == pytest.approx(dissipated, rel=1e-6)
    assert r.energy_lost == pytest.approx(0.5 * mass * (velocity**2 - r.exit_velocity**2),
                                          rel=1e-12)
    # Momentum: J = m (v_in + v_out). The impulse is an integrated state and v_out comes from
    # the energy balance, so this is a real cross-check. Worst mismatch observed over 200
    # speeds in 0.01-1 m/s: 2.3e-10; 2e-9 still catches an interpolated last step (6e-9 at
    # 1 m/s, 0.36 kg), which the kernel avoids by redoing that step.
    assert r.impulse == pytest.approx(mass * (velocity + r.exit_velocity), rel=2e-9)
    assert 0.0 < r.restitution < 1.0


def test_kelvin_voigt_separates_where_the_force_vanishes():
    """m1 = 1, m3 = 0 (linear Kelvin-Voigt) has a closed form that exercises the separation at
    d > 0: d(t) = (v/wd) exp(-zeta w t) sin(wd t) until k d + c d' = 0, i.e. until
    tan(wd t) = -2 zeta sqrt(1 - zeta^2) / (1 - 2 zeta^2), before d returns to 0."""
    m, v = ROLLER_MASS, 0.2
    k, zeta = 4.17e8, 0.08
    w = math.sqrt(k / m)
    wd = w * math.sqrt(1.0 - zeta**2)
    law = ContactParameters(k, 1.0, damping=2.0 * zeta * m * w, damping_exponent=1.0,
                            indentation_exponent=0.0)
    phase_end = math.pi - math.atan(2.0 * zeta * math.sqrt(1.0 - zeta**2) / (1.0 - 2.0 * zeta**2))
    phase_max = math.atan(math.sqrt(1.0 - zeta**2) / zeta)  # d' = 0
    decay = lambda phase: math.exp(-zeta * w * phase / wd)
    rate = lambda phase: v * decay(phase) * (math.cos(phase) - zeta * w / wd * math.sin(phase))
    r = impact_response(v, m, law)
    # The force jumps to c v_in at first contact (m3 = 0), a kink the step control absorbs;
    # observed errors stay below 1e-9, so the same 1e-8 as the undamped closed forms.
    assert r.duration == pytest.approx(phase_end / wd, rel=1e-8)
    assert r.exit_velocity == pytest.approx(-rate(phase_end), rel=1e-8)
    assert r.max_penetration == pytest.approx(v / wd * decay(phase_max) * math.sin(phase_max),
                                              rel=1e-8)
    # Separating on the force, not on d = 0, gives a larger e than the half-period value: the
    # cut-off damper would otherwise pull the body back. And momentum balances (the energy
    # balance behind v_out includes the elastic energy still stored at separation).
    assert r.restitution > math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta**2))
    assert r.impulse == pytest.approx(m * (v + r.exit_velocity), rel=1e-8)


# --- Hunt-Crossley limit ----------------------------------------------------------------------


@pytest.mark.parametrize("alpha_v", [0.01, 0.003, 0.001])
@pytest.mark.parametrize("velocity", [0.05, 0.5])
def test_hunt_crossley_first_order_restitution(alpha_v, velocity):
    # m3 = m1, c = alpha k: F = k d^m1 (1 + alpha d'). To first order the energy lost is
    # (4/3) alpha v_in of the impact energy for any m1, so e = 1 - (2/3) alpha v_in + O((alpha v)^2)
    # (the observed second-order coefficient is ~0.44; the bound 2 (alpha v)^2 has margin 4
    # while the first-order term itself is 1/(3 alpha v) >= 33 times larger than the bound).
    alpha = alpha_v / velocity
    law = ContactParameters(PAPER.stiffness, PAPER.exponent, damping=alpha * PAPER.stiffness,
                            damping_exponent=1.0, indentation_exponent=PAPER.exponent)
    r = impact_response(velocity, ROLLER_MASS, law)
    assert abs(r.restitution - (1.0 - 2.0 / 3.0 * alpha_v)) < 2.0 * alpha_v**2


# --- the paper's law over the operating range -------------------------------------------------


def test_paper_restitution_decreases_with_impact_velocity():
    velocities = np.geomspace(0.01, 1.0, 15)
    e = np.array([impact_response(v, ROLLER_MASS, PAPER).restitution for v in velocities])
    assert np.all((e > 0.0) & (e < 1.0))
    # 1 - e grows like v^1.9 (from ~2e-8 at 0.01 m/s), so neighbours differ by >= 1e-8 while
    # the kernel's error in 1 - e is ~1e-9 of 1 - e: strict monotonicity is resolvable.
    assert np.all(np.diff(e) < 0.0)


# --- bad inputs -------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [0.0, -0.1, math.nan, math.inf])
def test_bad_inputs_raise(bad):
    with pytest.raises(ValueError, match="impact_velocity"):
        impact_response(bad, ROLLER_MASS, PAPER)
    with pytest.raises(ValueError, match="effective_mass"):
        impact_response(0.1, bad, PAPER)
    with pytest.raises(ValueError, match="impact_velocity"):
        undamped_impact(bad, ROLLER_MASS, PAPER)
    with pytest.raises(ValueError, match="effective_mass"):
        undamped_impact(0.1, bad, PAPER)
    with pytest.raises(ValueError, match="rtol"):
        impact_response(0.1, ROLLER_MASS, PAPER, rtol=bad)
