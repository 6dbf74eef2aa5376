"""The 15-case study's two variants: the pendula on a DMF secondary, and the CS slots sized with
their rollers (README "Slots sized with their rollers" and "DMF-mounted variant").

Each study runs once (module fixture, 2 workers). References, independent of the simulation:

* DMF: the linear three-body solve written below (primary, secondary and one swing coordinate
  per absorber group, docs/theory.md §6 with each pendulum's own kinetic energy), plus the
  second-order forcing of the order-1 pendula in the combined cases; the tiny swings on the
  DMF (<= 0.0066 rad) make this expansion nearly exact;
* tuned CS: the design function's order (no simulation) and the README's comparisons with
  the paper's slots and the T rows (whose values are pinned by test_paper_study.py).

The README's digits are regression records (tests/regression/cirelli_dmf.toml and
cirelli_tuned.toml).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.workflows.studies import load_study, run_study
from tests.conftest import MODELS
from tests.reference.four_bar import Pendulum
from tests.regression import load

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

OMEGA = 875.0 * math.pi / 30  # rad/s
CASES = ["pm_order1", "t_conv_order1", "cs_conv_order1", "t_dive_order1", "cs_dive_order1",
         "pm_order2", "t_conv_order2", "cs_conv_order2", "t_dive_order2", "cs_dive_order2",
         "pm_orders12", "t_conv_orders12", "cs_conv_orders12", "t_dive_orders12", "cs_dive_orders12"]
TUNED = ["cs_conv_order1", "cs_dive_order1", "cs_conv_order2", "cs_dive_order2", "cs_conv_orders12",
         "cs_dive_orders12"]


def _run(tmp_path_factory, study, tag):
    out = tmp_path_factory.mktemp(tag)
    run = run_study(study, out, workers=2, progress=False)
    assert run.failed == []
    return run


@pytest.fixture(scope="module")
def dmf_run(tmp_path_factory):
    study = load_study(MODELS / "cirelli_morphologies" / "study_15_cases_dmf.toml")
    return study, _run(tmp_path_factory, study, "study15_dmf")


@pytest.fixture(scope="module")
def tuned_run(tmp_path_factory):
    """Only the six tuned cases: the study's other 15 are test_paper_study.py's."""
    study = load_study(MODELS / "cirelli_morphologies" / "study_15_cases_tuned.toml")
    study = replace(study, cases=[c for c in study.cases if c.name.endswith("_tuned")])
    assert len(study.cases) == 6
    return _run(tmp_path_factory, study, "study15_tuned")


# --------------------------------------------------------------------------------------------
# DMF-mounted variant
# --------------------------------------------------------------------------------------------
def _expansion(group):
    """Per pendulum of ``group``: the coefficients of A, B, C in T = 1/2 A w^2 + B w s' + 1/2 C s'^2
    (w the carrier's speed, s the swing coordinate) as series in s: a0, a2, a3 (a1 = 0: the
    centre of mass moves tangentially at the central pose), b0, b1, c0, c1. Point mass
    (docs/theory.md §2): A = m (r'^2 + rho^2 + 2 r' rho cos s), B = m (rho^2 + r' rho cos s),
    C = m rho^2. T and CS: the independent four-bar reference tests/reference/four_bar.py (the
    CS with its rollers' translation and spin, ideal rolling); for them B and C have odd terms (the swing
    coordinate, link A's rotation, is not symmetric about the central pose)."""
    if group.morphology == "point_mass":
        m, r, rho = group.mass, group.pivot_radius, group.length
        return {"a0": m * (r + rho) ** 2, "a2": -m * r * rho, "a3": 0.0, "b0": m * rho * (r + rho), "b1": 0.0,
                "c0": m * rho**2, "c1": 0.0}
    geo = group.geometry
    rollers = {}
    if group.morphology == "roller_slot":
        rollers = {"roller_radius": group.roller_radius, "roller_mass": group.roller_mass,
                   "roller_inertia": group.roller_inertia}
    ref = Pendulum.from_fields(geo.chord_angle, geo.link_angle, geo.mass_offset, geo.link_length,
                               geo.chord_distance, geo.mass, geo.inertia, **rollers)
    # series coefficients by a degree-8 fit over +-0.05 rad of the exact coefficients
    # (truncation ~0.05^9 relative: the fit's a3 agrees with an independent expansion to 1e-9)
    s = np.linspace(-0.05, 0.05, 41)
    a, b, c = (np.polynomial.polynomial.polyfit(s, v, 8) for v in ref.coefficients(s))
    return {"a0": a[0], "a2": a[2], "a3": a[3], "b0": b[0], "b1": b[1], "c0": c[0], "c1": c[1]}


def _dmf_response(rotor, groups, w, torque_primary, torque_secondary=0.0, pendulum_forcing=None):
    """Complex amplitudes x (x(t) = Re(x e^{i w t})) of primary, secondary and each group's
    swing at frequency w, linearised about the steady rotation (docs/theory.md §6, one
    representative swing s_g per group of N_g synchronous pendula, k_s = -a2 Omega^2):
      primary:   -w^2 J1 x1 + k_c (x1 - x2) = T1
      secondary: -w^2 [(J2 + sum N a0) x2 + sum N b0 s_g] + k_c (x2 - x1) = T2
      pendulum:  -w^2 (b0 x2 + c0 s_g) + k_s s_g = f_g
    with k_c = k + i w c (the arc spring's stiffness and damping)."""
    k = rotor.arc_spring.stiffness[0]
    kc = k + 1j * w * rotor.arc_spring.damping
    size = 2 + len(groups)
    a = np.zeros((size, size), complex)
    a[0, 0], a[0, 1], a[1, 0] = kc - w * w * rotor.primary_inertia, -kc, -kc
    a[1, 1] = kc - w * w * (rotor.secondary_inertia + sum(g.count * _expansion(g)["a0"] for g in groups))
    for i, g in enumerate(groups):
        e = _expansion(g)
        a[1, 2 + i] = -w * w * g.count * e["b0"]
        a[2 + i, 1] = -w * w * e["b0"]
        a[2 + i, 2 + i] = -e["a2"] * OMEGA**2 - w * w * e["c0"]
    rhs = np.zeros(size, complex)
    rhs[0], rhs[1] = torque_primary, torque_secondary
    if pendulum_forcing is not None:
        rhs[2:] = pendulum_forcing
    return np.linalg.solve(a, rhs)


def _second_order_forcing(group, swing, w):
    """The 2w forcing that a group swinging as s = Re(S e^{i w t}) exerts at second order, with
    the carrier at constant speed Omega (on the DMF the secondary is nearly still at w):

    * on the carrier, -d/dt of the second-order angular momentum a2 Omega s^2 + b1 s s' of each
      pendulum: N S^2 w (b1 w - i a2 Omega);
    * on each pendulum's own equation (C s'' + 1/2 C' s'^2 - 1/2 A' Omega^2 = 0 expanded):
      the 2w part of -(c1 s s'' + c1 s'^2 / 2 - 3/2 a3 Omega^2 s^2), i.e.
      3/4 S^2 (c1 w^2 + a3 Omega^2).
    For a point mass only the first, a2 = -m r' rho, is nonzero (test_paper_point_mass.py)."""
    e = _expansion(group)
    carrier = group.count * swing**2 * w * (e["b1"] * w - 1j * e["a2"] * OMEGA)
    return carrier, 0.75 * swing**2 * (e["c1"] * w * w + e["a3"] * OMEGA**2)


def test_dmf_is_the_readme_s():
    """README: primary 0.133 kg m^2, secondary 0.06 kg m^2, one-stage 44.1 N m/rad spring,
    resonance 5.2 Hz (docs/theory.md §6: w0 = sqrt(k (J1 + J2) / (J1 J2))), well below the
    order-1 excitation at 875 rpm (14.58 Hz)."""
    study = load_study(MODELS / "cirelli_morphologies" / "study_15_cases_dmf.toml")
    for case in study.cases:
        rotor = case.model().rotor
        assert (rotor.primary_inertia, rotor.secondary_inertia, rotor.arc_spring.stiffness) == (0.133, 0.06, (44.1,))
    j1, j2, k = rotor.primary_inertia, rotor.secondary_inertia, rotor.arc_spring.stiffness[0]
    f0 = math.sqrt(k * (j1 + j2) / (j1 * j2)) / (2 * math.pi)
    assert abs(f0 - 5.2) <= 0.05
    assert f0 < OMEGA / (2 * math.pi) / 2.5


@pytest.mark.slow
@pytest.mark.parametrize("name", CASES)
def test_dmf_regression(dmf_run, name):
    """The README's DMF table (tests/regression/cirelli_dmf.toml; its CS columns were stale,
    see the file's note)."""
    reg = load("cirelli_dmf")
    s = dmf_run[1].summaries[name]
    assert s["solver"] == "rk67"
    reg.check(f"{name}.attenuation_percent", s["attenuation_percent"])
    for order, value in s["orderwise_percent"].items():
        reg.check(f"{name}.orderwise_{order}_percent", value)


@pytest.mark.slow
@pytest.mark.parametrize("name", CASES)
def test_dmf_matches_the_linear_three_body_solve(dmf_run, name, record_property):
    """Every case against the solve above: the bare secondary's amplitude, the order-wise
    attenuation at each excited order and the pendula's swing. The excitation
    T_nu sin(nu Omega t) has the complex amplitude -i T_nu.

    In the combined cases the order-2 line also carries the order-1 group's second-order
    forcing (_second_order_forcing, at the order-1 swing S of the solve, with its phase),
    which acts on the secondary directly while the excitation's order 2 reaches it through
    the spring, attenuated 43x: it moves the order-2 value by 0.006-0.92 point (linear part
    alone: off by up to 0.9 point, for DIV-CS).

    Why the expansion is nearly exact here: the swings are <= 0.0066 rad, so the amplitude
    detuning k Phi^2 (k <= 0.31, test_trapezoidal_sim) is <= 1.4e-5 of the order and moves a
    residual by <= 1 % of itself (<= 0.01 point); the next terms are another S^2 ~ 4e-5
    smaller; the DMF's damped mode (zeta 0.18) has died out by the window. Tolerances:

    * bare secondary: 1e-4 relative (spline resampling of the spectrum; measured 1e-5);
    * order-wise: 0.03 point (measured <= 0.007, 0.018 for DIV-CS 1+2's order 2);
    * swing: the largest simulated swing against the sum of the solve's per-order amplitudes
      of each group, 0.5 % relative (measured <= 0.15 %).
    """
    study, run = dmf_run
    s = run.summaries[name]
    model = next(c for c in study.cases if c.name == name).model()
    rotor, groups = model.rotor, list(model.absorbers)
    orders, torques = model.excitation.orders, model.excitation.amplitudes
    swing = np.zeros(len(groups))
    order1 = None
    for nu, torque in zip(orders, torques):
        w = nu * OMEGA
        bare = w * w * abs(_dmf_response(rotor, [], w, -1j * torque)[1])
        x = _dmf_response(rotor, groups, w, -1j * torque)
        swing += np.abs(x[2:])
        secondary = x[1]
        if nu == 1.0:
            order1 = x
        elif len(orders) == 2:  # order 2 of a combined case: add the order-1 group's 2nd order
            carrier, pendulum = _second_order_forcing(groups[0], order1[2], OMEGA)
            forcing = np.zeros(len(groups), complex)
            forcing[0] = pendulum
            secondary += _dmf_response(rotor, groups, w, 0.0, carrier, forcing)[1]
        predicted = 100.0 * (1.0 - w * w * abs(secondary) / bare)
        assert s["order_amplitudes"][f"{nu:g}"]["without"] == pytest.approx(bare, rel=1e-4)
        simulated = s["orderwise_percent"][f"{nu:g}"]
        record_property(f"order_{nu:g}", f"{simulated:.3f} vs {predicted:.3f}")
        assert simulated == pytest.approx(predicted, abs=0.03)
    assert s["max_swing_rad"] == pytest.approx(swing.max(), rel=5e-3)


@pytest.mark.slow
def test_dmf_swings_are_small_and_the_tuned_pm_makes_the_secondary_a_node(dmf_run):
    """README: "the pendula swing ~0.3 deg instead of ~6 deg, and the tuned absorber makes the
    secondary a node of the excitation order". The DMF passes only |k_c| / |w^2 J1 - k_c| of
    the excitation torque to the secondary (0.059 at order 1, 0.023 at order 2: the primary
    alone answers T, the secondary being still), so the pendula need that fraction of their
    rigid-rotor swing: 0.1-0.4 deg (rigid: 4.5-8.2 deg). The exactly tuned point mass
    (order 1.0000) leaves the secondary still at order 1: order-wise >= 99.99 % (the linear
    solve gives 100 %; the amplitude detuning Phi^2/16 = 1.8e-6 leaves < 1e-3 point)."""
    s = dmf_run[1].summaries
    rigid = load("cirelli_15_cases")
    for name in CASES:
        degrees = math.degrees(s[name]["max_swing_rad"])
        assert 0.1 <= degrees <= 0.4, f"{name}: {degrees:.3f} deg"
        assert degrees < 0.1 * rigid.values[f"{name}.max_swing_deg"]
    assert s["pm_order1"]["orderwise_percent"]["1"] >= 99.99
    assert s["pm_orders12"]["orderwise_percent"]["1"] >= 99.99


# --------------------------------------------------------------------------------------------
# CS slots sized with their rollers
# --------------------------------------------------------------------------------------------
def test_paper_slot_order_errors_and_tuned_slot_radii():
    """The README's order errors of the paper's slots with our rollers (+0.78, -0.91, -0.13,
    -0.71 %) and the tuned slot radii l' (design functions, no simulation; regression)."""
    reg = load("cirelli_tuned")
    for name in TUNED[:4]:
        (group,) = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml").absorbers
        target = round(group.design().linear_order)
        reg.check(f"{name}.order_error_percent", 100.0 * (group.design().linear_order / target - 1.0))
        (tuned,) = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}_tuned.toml").absorbers
        reg.check(f"{name}_tuned.link_length_mm", 1e3 * tuned.design().extra["link_length"])


@pytest.mark.slow
@pytest.mark.parametrize("name", TUNED)
def test_tuned_cs_case(tuned_run, name):
    """A tuned case: %Att (regression); its slots give the target order (the README's "order
    error 0": below its 0.005 % resolution); rolling holds (no lift-off, friction use <= 0.5 %
    of mu_s, no slot end, no handover), so the rolling model's result stands."""
    s = tuned_run.summaries[f"{name}_tuned"]
    load("cirelli_tuned").check(f"{name}_tuned.attenuation_percent", s["attenuation_percent"])
    for d in s["absorber_design"]:
        assert abs(d["linear_order"] / d["target_order"] - 1.0) < 5e-5
    c = s["contact_summary"]
    assert c["model_used"] == "rolling" and c["handover"] is None
    assert not c["lift_off"] and c["min_normal_force_n"] > 0.0
    assert c["max_friction_use"] <= 0.005 and c["max_slot_travel"] < 1.0


@pytest.mark.slow
@pytest.mark.parametrize("name", TUNED)
def test_tuned_cs_beats_the_paper_slots_and_matches_the_t_rows(tuned_run, name):
    """README: the tuned slots "attenuate far more" than the paper's: read as the residual
    100 - %Att cut by at least a fifth in every row (measured: by 23 % for convergent order 1,
    whose strongly softening path still detunes it at its swing, to 93 % for divergent order
    2); and "tuned with their rollers, the CS pendula attenuate as well as the T pendula ... or
    better". The paper-slot CS and the T values are the 15-case study's (pinned by
    test_paper_study.py in tests/regression/cirelli_15_cases.toml)."""
    rigid = load("cirelli_15_cases").values
    tuned = tuned_run.summaries[f"{name}_tuned"]["attenuation_percent"]
    assert 100.0 - tuned <= 0.8 * (100.0 - rigid[f"{name}.attenuation_percent"])
    assert tuned >= rigid[f"{name.replace('cs_', 't_')}.attenuation_percent"]
