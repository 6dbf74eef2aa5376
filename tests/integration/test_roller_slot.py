"""Roller-in-slot CPVA: contact physics against independent references (static balance,
energy, the rolling pendulum's analytic order), rolling without slip, failure handling and
the paper's convergent order-1 case."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.contact import FrictionParameters
from cpva_mbs.design.trapezoidal import pose
from cpva_mbs.engine.tree import solve
from cpva_mbs.errors import SimulationError
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.rotors import RigidRotor
from tests.conftest import with_contact_model

OMEGA = 875 * math.pi / 30


@pytest.fixture
def cs_model(models_dir):
    # the penalty model (the tests below check its contact physics)
    return with_contact_model(cm.load_model(models_dir / "cirelli_morphologies" / "cs_conv_order1.toml"), "penalty")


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
    p = pose(g, 0.0)
    a0, b0 = np.array([-g.half_chord, g.chord_distance]), np.array([g.half_chord, g.chord_distance])
    n_a, n_b = (p.A - a0) / g.link_length, (p.B - b0) / g.link_length
    load = OMEGA**2 * (g.mass * p.G + group.roller_mass * (p.A + p.B))
    f_a, f_b = np.linalg.solve(np.column_stack([n_a, n_b]), load)
    label = run.pendulum_labels[0]
    for roller, expected in (("A", f_a), ("B", f_b)):
        force = run.extra[f"{label}.{roller}.normal_force"]
        assert force.mean() == pytest.approx(expected, rel=0.01)
    assert f_a == pytest.approx(f_b, rel=1e-9)  # the mechanism is symmetric


def test_rolling_pendulum_order_is_the_predicted_roller_inertia_shift(cs_model):
    """Free small oscillation at constant speed: the measured order equals the analytic
    prediction with rolling rollers (roller translation at A and B, spin (l'/r) x link rate,
    roller centrifugal potential) within 0.5 % (the issue's criterion), and differs from the
    trapezoidal order without rollers by more than that (the effect is real)."""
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
    predicted = group.predicted_linear_order()
    assert order == pytest.approx(predicted, rel=0.005)
    without_rollers = group.t_group().design().linear_order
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
    tree = model.build_tree()
    raw = solve(tree, end_time=0.3, step=step, solver="generalized_alpha")
    assert raw.ok, raw.message
    q, v = raw.q, raw.q_t
    g, s = group.geometry, group.count
    p0 = pose(g, 0.0)
    a0, b0 = np.array([-g.half_chord, g.chord_distance]), np.array([g.half_chord, g.chord_distance])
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
    """The issue's criterion: order-1 rotor acceleration attenuated >= 85 %. The penalty model
    at 5e-4 s (10x its converged default; the order-wise value moves < 0.2 points between the
    two, docs/dev/roller-slot-study.md §7): the step convergence itself is the validation
    test's (tests/validation/test_rolling_vs_penalty.py)."""
    run = cm.simulate(cs_model, step=5e-4, progress=False)
    att = cm.attenuation(run, cm.simulate_baseline(cs_model, step=5e-4))
    record_property("att_percent", att.percent)
    assert att.orders[0].percent >= 85.0


def test_hertz_fit_for_the_paper_roller(cs_model):
    """The contact law fitted to Hertz line contact at twice the static load reproduces the
    Hertz approach at the static load within the fit's own reported error, and is of the
    paper's order (k = 2.4e5 N/mm^1.08 for its unstated roller)."""
    from cpva_mbs.contact.hertz import line_contact_approach

    (group,) = cs_model.absorbers
    params, fit = group.hertz_contact(0.008, OMEGA)
    _, load = group.static_loads(OMEGA)
    delta = line_contact_approach(load, 2 * (group.geometry.link_length + group.roller_radius), 2 * group.roller_radius, 0.008)
    assert params.stiffness * delta**params.exponent == pytest.approx(load, rel=fit.max_relative_error + 1e-9)
    # A real check (it fails for a point or flat contact): Hertz line contact is slightly
    # stiffer than linear, local exponent 1/(1 - 1/lambda) with lambda ~ 10-20 here.
    assert params.exponent > 1.0 and params.exponent < 1.2
    paper = cs_model.absorbers[0].contact
    delta_paper = (load / paper.stiffness) ** (1 / paper.exponent)
    assert 0.2 < delta / delta_paper < 5
