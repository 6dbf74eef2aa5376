"""Roller-in-slot CPVA: contact physics against independent references (static balance,
energy, the rolling pendulum's order from the independent kinematics of
tests/reference/four_bar.py, Hertz line contact written out here), rolling without slip,
failure handling and the paper's convergent order-1 case."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.contact import FrictionParameters
from cpva_mbs.run.exudyn import solve
from cpva_mbs.core.errors import SimulationError
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.components.rotors import RigidRotor
from tests.conftest import with_contact_model
from tests.reference.four_bar import FourBar, Pendulum

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

OMEGA = 875 * math.pi / 30


@pytest.fixture
def cs_model(models_dir):
    # the penalty model (the tests below check its contact physics)
    return with_contact_model(cm.load_model(models_dir / "cirelli_morphologies" / "cs_conv_order1.toml"), "penalty")


def _bar(g) -> FourBar:
    """The independent central pose (tests/reference/four_bar.py) of a geometry's fields."""
    return FourBar.from_fields(g.chord_angle, g.link_angle, g.mass_offset, g.link_length, g.chord_distance)


def _free(group, *, inertia=1e6, end=0.05, excitation=Excitation()):
    return Model(RigidRotor(inertia, 875.0), excitation, (group,), SimulationSpec(end_time=end),
                 AnalysisSpec(steady_from=0.0), Meta(title="cs test"))


def test_pendulum_at_rest_carries_the_centrifugal_load(cs_model):
    """At constant speed (rotor 1e6 kg m^2) and at rest, the rollers' normal forces balance
    the centrifugal load of body and rollers: F_A n_A + F_B n_B = Omega^2 (m G + m_r (A + B)),
    solved here from the geometry. 1 %: the rollers settle within the run's first steps."""
    (group,) = cs_model.absorbers
    run = cm.simulate(_free(group), progress=False)
    g = group.geometry
    p = _bar(g)
    a0, b0 = p.A0, p.B0
    n_a, n_b = (p.A - a0) / g.link_length, (p.B - b0) / g.link_length
    load = OMEGA**2 * (g.mass * p.G + group.roller_mass * (p.A + p.B))
    f_a, f_b = np.linalg.solve(np.column_stack([n_a, n_b]), load)
    label = run.pendulum_labels[0]
    for roller, expected in (("A", f_a), ("B", f_b)):
        force = run.extra[f"{label}.{roller}.normal_force"]
        assert force.mean() == pytest.approx(expected, rel=0.01)
    assert f_a == pytest.approx(f_b, rel=1e-9)  # the mechanism is symmetric


def test_rolling_pendulum_order_is_the_predicted_roller_inertia_shift(cs_model):
    """Free small oscillation at constant speed (penalty contact): the measured order equals
    the independent prediction with rolling rollers (roller translation at A and B, spin
    (l'/r) x link rate, roller centrifugal potential; tests/reference/four_bar.py) within
    0.5 % (the penalty model adds the contacts' compliance), and
    differs from the trapezoidal order without rollers by more than that (the effect is
    real)."""
    (group,) = cs_model.absorbers
    group = replace(group, initial_swing=0.01)
    model = _free(group, end=1.0)
    run = cm.simulate(model, step=2.5e-4, progress=False)  # (omega h)^2/12 < 1e-4 period error
    beta = run.swing[:, 0]
    t = run.time
    beta = beta - beta[len(beta) // 2:].mean()
    up = np.flatnonzero((beta[:-1] < 0) & (beta[1:] >= 0))
    crossings = t[up] - beta[up] * (t[up + 1] - t[up]) / (beta[up + 1] - beta[up])
    period = np.diff(crossings[1:]).mean()
    order = 2 * math.pi / period / OMEGA
    g = group.geometry
    ref = Pendulum.from_fields(g.chord_angle, g.link_angle, g.mass_offset, g.link_length, g.chord_distance,
                               g.mass, g.inertia, group.roller_radius, group.roller_mass, group.roller_inertia)
    predicted = ref.linear_order()
    assert order == pytest.approx(predicted, rel=0.005)
    without_rollers = Pendulum(ref.bar, ref.mass, ref.inertia).linear_order()
    assert abs(predicted - without_rollers) / without_rollers > 0.005


def test_frictionless_undamped_energy_is_conserved(cs_model):
    """No friction, no contact damping, free rotor: kinetic energy of rotor, body and rollers
    plus the contact potential k delta^(m1+1)/(m1+1), all computed here from the coordinates
    of the polar chains, stays constant to generalized-alpha's second-order error: relative to
    the energy the swing exchanges, below (omega h)^2 = 1e-4 at h = 1e-4 s, and 4x smaller at
    half the step. (A spectral radius of 1 is not used: it is unstable for the index-3 pin
    constraint, measured: a drift of 1 % of the swing energy.)"""
    (group,) = cs_model.absorbers
    contact = replace(group.contact, damping=0.0)
    friction = FrictionParameters(0.0, 0.0, 0.01, 1e-4)
    group = replace(group, contact=contact, friction=friction, initial_swing=0.1)
    model = _free(group, inertia=0.06, end=0.3)
    drift = [_energy_drift(group, model, step) for step in (1e-4, 5e-5)]
    assert drift[0] < 1e-4
    assert drift[1] < 0.35 * drift[0]  # second order: ideally 0.25


def _energy_drift(group, model, step):
    """Peak-to-peak of the total energy over the swing energy exchanged."""
    tree = build_tree(model)
    raw = solve(tree, end_time=0.3, step=step, solver="generalized_alpha")
    assert raw.ok, raw.message
    q, v = raw.q, raw.q_t
    g, s = group.geometry, group.count
    p0 = _bar(g)
    a0, b0 = p0.A0, p0.B0
    th_a, th_b = math.atan2(*(p0.A - a0)[::-1]), math.atan2(*(p0.B - b0)[::-1])
    arm = p0.G - p0.A
    w = v[:, 0]
    phia, rhoa, psia, b, phib, rhob, psib = (q[:, i] for i in range(1, 8))
    phia_t, rhoa_t, psia_t, b_t, phib_t, rhob_t, psib_t = (v[:, i] for i in range(1, 8))

    def e(x):
        return np.stack([np.cos(x), np.sin(x)], -1)

    def perp(u):
        return np.stack([-u[:, 1], u[:, 0]], -1)

    ca = a0 + rhoa[:, None] * e(th_a + phia)
    va = rhoa_t[:, None] * e(th_a + phia) + (rhoa * phia_t)[:, None] * perp(e(th_a + phia))
    cb = b0 + rhob[:, None] * e(th_b + phib)
    vb = rhob_t[:, None] * e(th_b + phib) + (rhob * phib_t)[:, None] * perp(e(th_b + phib))
    ang = phia + b
    rarm = np.stack([np.cos(ang) * arm[0] - np.sin(ang) * arm[1], np.sin(ang) * arm[0] + np.cos(ang) * arm[1]], -1)
    G = ca + rarm
    vg = va + (phia_t + b_t)[:, None] * perp(rarm)

    def absolute(vrel, pos):  # add the carrier rotation: v + w z x p
        return vrel + w[:, None] * perp(pos)

    ke = 0.5 * 0.06 * w**2 + s * (
        0.5 * group.roller_mass * ((absolute(va, ca) ** 2).sum(1) + (absolute(vb, cb) ** 2).sum(1))
        + 0.5 * group.roller_inertia * ((w + phia_t + psia_t) ** 2 + (w + phib_t + psib_t) ** 2)
        + 0.5 * g.mass * (absolute(vg, G) ** 2).sum(1)
        + 0.5 * g.inertia * (w + phia_t + b_t) ** 2
    )
    k, m1, lk = group.contact.stiffness, group.contact.exponent, g.link_length
    pe = s * sum(k * np.maximum(r - lk, 0) ** (m1 + 1) / (m1 + 1) for r in (rhoa, rhob))
    energy = ke + pe
    swing_energy = np.ptp(ke - 0.5 * 0.06 * w**2)  # the part that moves; the total is mostly the rotor's
    assert np.ptp(phia) > 0.1  # it did swing
    return float(np.ptp(energy) / swing_energy)


def test_rollers_roll_without_slip_in_the_paper_case(cs_model):
    """Convergent order-1 paper case, after the ramp: the outer contacts stick (rolling);
    slip stays below 1 % of the transition velocity v_t."""
    model = replace(cs_model.with_end_time(7.0), analysis=replace(cs_model.analysis, steady_from=5.5))
    run = cm.simulate(model, step=2.5e-4, progress=False)  # the rolling contacts do not need the converged step
    after = run.time > 5.0
    v_t = cs_model.absorbers[0].friction.transition_velocity
    for roller in ("A", "B"):
        slip = run.extra[f"{run.pendulum_labels[0]}.{roller}.slip_velocity"][after]
        assert np.abs(slip).max() < 0.01 * v_t
        pen = run.extra[f"{run.pendulum_labels[0]}.{roller}.penetration"][after]
        assert pen.min() > 0  # no lift-off


def test_penetration_beyond_the_bound_fails_clearly_and_keeps_the_result(cs_model, tmp_path):
    """A bound just above the static penetration (0.84 um) and a large torque: the roller
    presses in beyond max_penetration; the run stops with an error naming pendulum, roller
    and time, and the result up to there is kept in memory and on disk."""
    (group,) = cs_model.absorbers
    static = group.static_loads(OMEGA)[0]
    tight = replace(group, max_penetration=1.02 * static)
    model = _free(tight, inertia=0.06, end=0.3, excitation=Excitation((1.0,), (30.0,), (), 0.05))
    with pytest.raises(SimulationError, match=r"roller_slot\[0\]\.0\.[AB]: penetration .* at t = ") as info:
        cm.simulate(model, failed_result_path=tmp_path / "failed.npz", progress=False)
    partial = info.value.partial
    assert partial is not None and 1 < len(partial.time) < 500
    assert cm.load_result(tmp_path / "failed.npz").meta["status"] == "failed"


def test_paper_convergent_order1_attenuates_order1(cs_model, record_property):
    """The design criterion: order-1 rotor acceleration attenuated >= 85 %. The penalty model
    at 5e-4 s (10x its converged default; the order-wise value moves < 0.2 points between the
    two, docs/dev/roller-slot-study.md §7): the step convergence itself is the validation
    test's (tests/validation/test_rolling_vs_penalty.py)."""
    run = cm.simulate(cs_model, step=5e-4, progress=False)
    att = cm.attenuation(run, cm.simulate_baseline(cs_model, step=5e-4))
    record_property("att_percent", att.percent)
    assert att.orders[0].percent >= 85.0


E_STEEL, NU_STEEL = 210e9, 0.3  # Pa, -; the sizing's steel (docs/roller-sizing.md)
ROLLER_LENGTH = 5.2e-3  # m, the order-1 roller's length (README, docs/roller-sizing.md)


def _hertz_width_and_approach(force, d1, d2, length):
    """Full contact width b (m) and approach (m) of a roller (diameter d2) in a groove (d1)
    under ``force`` (N) over ``length`` (m), written out here: b = 2a with Johnson's half-width
    a = sqrt(4 p R*/(pi E*)) of conforming cylinders (1/R* = 2/d2 - 2/d1, 1/E* = 2(1-nu^2)/E,
    p = F/L), and the approach of paper eq. 6 (Roark Table 14.1 case 2),
    delta = p/(pi E*) (2/3 + ln(2 d1/b) + ln(2 d2/b))."""
    p = force / length
    r_star = 1.0 / (2.0 / d2 - 2.0 / d1)
    e_star = E_STEEL / (2.0 * (1.0 - NU_STEEL**2))
    b = 2.0 * math.sqrt(4.0 * p * r_star / (math.pi * e_star))
    return b, p / (math.pi * e_star) * (2.0 / 3.0 + math.log(2.0 * d1 / b) + math.log(2.0 * d2 / b))


def test_hertz_fit_for_the_paper_roller(cs_model):
    """The order-1 roller (r = 5 mm, 5.2 mm long) in the slot's outer edge: the project's Hertz
    curve is the closed form written here (1e-12), the law fitted at twice the static load
    reproduces it at the static load within the fit's own reported error (< 0.3 %,
    docs/roller-sizing.md: 0.22-0.26 %), and the paper's law (k = 2.4e5 N/mm^1.08, what the
    simulation uses) gives the Hertz penetration within what the sizing promises: the
    fixed-exponent k within -3.1 ... +2.0 % of the paper's (plus half a unit of that 0.1 %)
    shifts the penetration by that over m1 = 1.08, plus the fixed fit's own error."""
    from cpva_mbs.contact.hertz import fit_hertz_contact, line_contact_approach, line_contact_width

    (group,) = cs_model.absorbers
    d1, d2 = 2 * (group.geometry.link_length + group.roller_radius), 2 * group.roller_radius
    _, load = group.static_loads(OMEGA)
    b, delta = _hertz_width_and_approach(load, d1, d2, ROLLER_LENGTH)
    assert line_contact_width(load, d1, d2, ROLLER_LENGTH) == pytest.approx(b, rel=1e-12)
    assert line_contact_approach(load, d1, d2, ROLLER_LENGTH) == pytest.approx(delta, rel=1e-12)
    assert b < 0.01 * d2  # Hertz's small-contact assumption holds (b = 76 um against d2 = 10 mm)

    params, fit = group.hertz_contact(ROLLER_LENGTH, OMEGA)
    assert fit.max_relative_error < 3e-3
    assert params.stiffness * delta**params.exponent == pytest.approx(load, rel=fit.max_relative_error + 1e-9)
    # Hertz line contact is slightly stiffer than linear, and its log-log slope d ln F / d ln delta
    # rises with the load (the bracket lambda grows as ln(1/b)). A power law fitted over the
    # span [load_min, load_max] therefore has an exponent between the closed form's local
    # slopes at the span's ends (here 1.070 and 1.084; fitted 1.0766).
    def local_exponent(force, h=1e-4):
        up = _hertz_width_and_approach(force * (1 + h), d1, d2, ROLLER_LENGTH)[1]
        down = _hertz_width_and_approach(force * (1 - h), d1, d2, ROLLER_LENGTH)[1]
        return math.log((1 + h) / (1 - h)) / math.log(up / down)

    low, high = local_exponent(fit.load_min), local_exponent(fit.load_max)
    assert 1.0 < low < params.exponent < high, ("the fitted exponent lies outside the closed form's local slopes "
                                                "at the span's ends", low, params.exponent, high)

    paper = cs_model.absorbers[0].contact
    assert paper.stiffness == pytest.approx(2.4e5 * 1000.0**1.08, rel=1e-12) and paper.exponent == 1.08
    fixed = fit_hertz_contact(d1, d2, ROLLER_LENGTH, E_STEEL, NU_STEEL, static_load=load, exponent=1.08)
    delta_paper = (load / paper.stiffness) ** (1 / paper.exponent)
    bound = (math.log(1.0 + 0.0315) + fixed.max_relative_error) / 1.08
    assert abs(math.log(delta_paper / delta)) <= bound  # ~3 %; it was a 25x window
