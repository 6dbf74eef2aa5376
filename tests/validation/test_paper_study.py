"""The paper's 15-case comparison (Cirelli et al. §4-5, Figs 13-18) run as one study.

The study runs once (module fixture, 2 workers); every test reads its summaries and curves.

References, each independent of the code under test:

* the paper's %Att (docs/theory.md §5), with a tolerance from its precision and the window
  and band it does not state;
* docs/theory.md §2's linear formula at the pendula's amplitude-dependent order (the
  closed-form circular-path softening for the point masses), written out below;
* the rigid bare rotor, T_nu / J, and the rollers' static centrifugal load;
* the README's own range and ratio claims, tested as stated.

Where only the code's output exists (the digits of the README's tables), the values are
regression records: tests/regression/cirelli_15_cases.toml and cirelli_roller_mass.toml.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.special import ellipk

import cpva_mbs as cm
from cpva_mbs.workflows.studies import load_study, run_study, write_report
from cpva_mbs.workflows.studies.spec import slug
from tests.conftest import MODELS
from tests.reference.four_bar import Pendulum
from tests.regression import load

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

STUDY = "cirelli_morphologies/study_15_cases.toml"
PAPER_DIR = MODELS / "cirelli_morphologies"
J = 0.06  # kg m^2, the rotor (docs/theory.md §5)
OMEGA = 875.0 * math.pi / 30  # rad/s

# The paper's %Att (its §5 text, docs/theory.md §5); none for the combined cases.
PAPER = {
    "pm_order1": 96.0, "t_conv_order1": 92.0, "cs_conv_order1": 92.0, "t_dive_order1": 93.0, "cs_dive_order1": 86.0,
    "pm_order2": 96.0, "t_conv_order2": 85.0, "cs_conv_order2": 85.0, "t_dive_order2": 90.0, "cs_dive_order2": 62.0,
}
CS_CASES = ["cs_conv_order1", "cs_dive_order1", "cs_conv_order2", "cs_dive_order2", "cs_conv_orders12",
            "cs_dive_orders12"]

REG = load("cirelli_15_cases")


@pytest.fixture(scope="module")
def study_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("study15")
    run = run_study(load_study(MODELS / STUDY), out, workers=2, progress=False)
    return run, write_report(run)


def _s(study_run, name: str) -> dict:
    return study_run[0].summaries[name]


def _ow(study_run, name: str, order: str) -> float:
    return _s(study_run, name)["orderwise_percent"][order]


def _curves(study_run, name: str):
    """The case's stored curves (decimated time histories: 250-500 samples per second)."""
    return np.load(study_run[0].out / "cases" / f"{slug(name)}_curves.npz")


def _amplitudes(time, signal, orders):
    """Least-squares amplitudes of ``signal`` at the given orders of OMEGA (with a mean). Over
    a whole number of base periods this is the DFT's line amplitude at each order."""
    cols = [np.ones_like(time)]
    for o in orders:
        cols += [np.cos(o * OMEGA * time), np.sin(o * OMEGA * time)]
    c = np.linalg.lstsq(np.column_stack(cols), signal, rcond=None)[0]
    return [math.hypot(c[1 + 2 * i], c[2 + 2 * i]) for i in range(len(orders))]


def test_every_case_completes(study_run, record_property):
    run, _ = study_run
    assert run.failed == []
    assert len(run.summaries) == 15
    for name, s in run.summaries.items():
        record_property(name, round(s["attenuation_percent"], 2))


# --------------------------------------------------------------------------------------------
# Regression: the README's tables (code-only digits)
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["pm_order1", "t_conv_order1", "cs_conv_order1", "t_dive_order1", "cs_dive_order1",
                                  "pm_order2", "t_conv_order2", "cs_conv_order2", "t_dive_order2", "cs_dive_order2",
                                  "pm_orders12", "t_conv_orders12", "cs_conv_orders12", "t_dive_orders12",
                                  "cs_dive_orders12"])
def test_15_case_table_regression(study_run, name):
    """%Att, order-wise (o1 / o2) and max swing of the README's 15-case table (and the swing in
    rad of its PM/T table), as recorded in tests/regression/cirelli_15_cases.toml."""
    s = _s(study_run, name)
    meta = (s["solver"], s["step_s"])
    assert meta[0] == "rk67" and meta[1] in (2.5e-3, 1.25e-3)  # what the records' provenance states
    REG.check(f"{name}.attenuation_percent", s["attenuation_percent"])
    for order in s["orderwise_percent"]:
        REG.check(f"{name}.orderwise_{order}_percent", s["orderwise_percent"][order])
    REG.check(f"{name}.max_swing_deg", math.degrees(s["max_swing_rad"]))
    if f"{name}.max_swing_rad" in REG.values:
        REG.check(f"{name}.max_swing_rad", s["max_swing_rad"])


@pytest.mark.parametrize("name", CS_CASES)
def test_cs_table_contact_regression(study_run, name):
    """The CS table's normal force per roller (min-max), max friction use and slot travel."""
    c = _s(study_run, name)["contact_summary"]
    rollers = c["rollers"].values()
    REG.check(f"{name}.normal_force_min_n", min(r["min_normal_force_n"] for r in rollers))
    REG.check(f"{name}.normal_force_max_n", max(r["max_normal_force_n"] for r in rollers))
    REG.check(f"{name}.max_friction_use", c["max_friction_use"])
    REG.check(f"{name}.max_slot_travel", c["max_slot_travel"])


def test_bare_rotor_is_torque_over_inertia(study_run):
    """The PM/T table's bare rotor, 94.97 rad/s^2 at order 1 and 28.25 at order 2: the rigid
    rotor without absorbers accelerates as T_nu / J exactly after the ramp. Tolerance 1e-4
    relative: the spectrum's cubic-spline resampling (measured 4e-6); the README's digits
    within half a unit of the last."""
    for name in ("pm_order1", "pm_order2", "pm_orders12", "cs_dive_orders12"):
        model = cm.load_model(PAPER_DIR / f"{name}.toml")
        for order, torque in zip(model.excitation.orders, model.excitation.amplitudes):
            without = _s(study_run, name)["order_amplitudes"][f"{order:g}"]["without"]
            assert without == pytest.approx(torque / J, rel=1e-4)
    assert abs(5.698 / J - 94.97) <= 0.005 and abs(1.695 / J - 28.25) <= 0.005


# --------------------------------------------------------------------------------------------
# The paper (independent reference)
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(set(PAPER) - {"cs_dive_order2"}))
def test_attenuation_matches_the_paper(study_run, name):
    """Our %Att against the paper's within 2 points. Where the 2 points come from:

    * the paper rounds to 1 %: +-0.5;
    * our band (0, 4 nu] against any band that keeps the pendula's 2nd harmonic (measured on
      these curves: (0, 2 nu] moves %Att by 0.2-0.5 points) and the window, which the paper
      does not state (window start 10-35 s: <= 0.1 point, 0.4 for DIV-CS order 2): +-0.5;
    * the paper's Adams spectra (method and amplitude reading unstated): +-1. The point-mass
      rows, the same physics in both, are 1.3 and 1.9 points below the paper (the largest
      deviations), so this part is not smaller than ~1.

    The CS rows also depend on our assumed rollers (the paper gives none). DIV-CS order 2 is
    the documented departure, tested below.
    """
    ours = _s(study_run, name)["attenuation_percent"]
    assert abs(ours - PAPER[name]) <= 2.0, f"{name}: {ours:.2f} % vs the paper's {PAPER[name]:.0f} %"


@pytest.mark.parametrize("name", ["pm_order1", "pm_order2"])
def test_paper_point_mass_value_lies_between_our_band_limits(study_run, name):
    """For any band that contains the excitation order nu, %Att lies between our full-band
    value (harmonics up to 4 nu; beyond, the amplitudes are < 1e-3 rad/s^2) and the
    order-wise value (the bare rotor has content only at nu). The paper's PM value (same
    physics, its band unstated), +-0.5 for its rounding, must fall in that interval."""
    s = _s(study_run, name)
    order = next(iter(s["orderwise_percent"]))
    low, high = s["attenuation_percent"], s["orderwise_percent"][order]
    assert low - 0.5 <= PAPER[name] <= high + 0.5


def test_divergent_cs_order2_is_the_documented_departure(study_run):
    """README: DIV-CS order 2 gives 43 % against the paper's 62 % (assumed roller mass; with half
    of it, 70 %: test_roller_mass_*), and it is the worst order-2 case. The departure is real
    (more than 10 points below the paper, unlike every other case, within 2), and it is the
    row the rollers detune most (order 1.9858, the largest |n - nu| / nu of the CS rows)."""
    s = _s(study_run, "cs_dive_order2")
    assert s["attenuation_percent"] < PAPER["cs_dive_order2"] - 10.0
    detuning = {n: max(abs(d["linear_order"] - d["target_order"]) for d in _s(study_run, n)["absorber_design"])
                for n in CS_CASES[:4]}
    assert max(detuning, key=detuning.get) == "cs_dive_order2"


# --------------------------------------------------------------------------------------------
# The README's ranking and range claims
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name, order", [("pm_order1", "1"), ("pm_order2", "2")])
def test_point_mass_orderwise_at_least_95(study_run, name, order):
    """README: PM order-wise >= 95 % (only the amplitude detuning Phi^2/16 ~ 5e-4 at 0.09 rad
    leaves a residual; its size is checked by test_linear_formula_predicts_the_orderwise_values)."""
    assert _ow(study_run, name, order) >= 95.0


@pytest.mark.parametrize("config", ["conv", "dive"])
@pytest.mark.parametrize("order", ["1", "2"])
def test_trapezoidal_orderwise_at_least_90(study_run, config, order):
    """README: T order-wise >= 90 % in the single-order cases (Table 2 tunes them 0.10-0.13 %
    low; the linear formula predicts 90.8-98.5 %, tests/integration/test_trapezoidal_sim.py)."""
    assert _ow(study_run, f"t_{config}_order{order}", order) >= 90.0


@pytest.mark.parametrize("excitation", ["order1", "order2", "orders12"])
def test_trapezoidal_below_point_mass(study_run, excitation):
    """README: "T attenuation is below PM's" (T rows tuned low, convergent paths soften), in
    %Att and in every order-wise value; and the PM 1+2 case is the best combined case."""
    pm = _s(study_run, f"pm_{excitation}")
    for config in ("conv", "dive"):
        t = _s(study_run, f"t_{config}_{excitation}")
        assert t["attenuation_percent"] < pm["attenuation_percent"]
        for order, value in t["orderwise_percent"].items():
            assert value < pm["orderwise_percent"][order]
    if excitation == "orders12":
        combined = {n: v["attenuation_percent"] for n, v in study_run[0].summaries.items() if n.endswith("_orders12")}
        assert max(combined, key=combined.get) == "pm_orders12"


@pytest.mark.parametrize("excitation", ["order1", "order2", "orders12"])
def test_convergent_cs_at_least_as_good_as_divergent(study_run, excitation):
    """The paper's ranking (§5): convergent CS >= divergent CS for every excitation."""
    assert (_s(study_run, f"cs_conv_{excitation}")["attenuation_percent"]
            >= _s(study_run, f"cs_dive_{excitation}")["attenuation_percent"])


def test_divergent_cs_is_the_worst_order2_case(study_run):
    """The paper's ranking (§5): the divergent CS is the worst order-2 case."""
    order2 = {n: v["attenuation_percent"] for n, v in study_run[0].summaries.items() if n.endswith("_order2")}
    assert len(order2) == 5
    assert min(order2, key=order2.get) == "cs_dive_order2"


def _pm_order(n: float, phi: float) -> float:
    """docs/theory.md §2: a circular path's order at swing amplitude Phi,
    n(Phi) = n pi / (2 K(sin(Phi/2))) (K of modulus k; SciPy's ellipk takes m = k^2)."""
    return n * math.pi / (2.0 * ellipk(math.sin(phi / 2.0) ** 2))


@pytest.mark.parametrize("name", ["pm_order1", "pm_order2", "pm_orders12", "t_conv_orders12", "t_dive_orders12"])
def test_linear_formula_predicts_the_orderwise_values(study_run, name, record_property):
    """docs/theory.md §2's undamped linear formula at the pendula's amplitude-dependent order,

        A_with / A_without = J / |J + sum_g R_g + sum_g J_a,g n_g^2 / (n_g^2 - nu^2)|,

    predicts the order-wise attenuation at every excited order nu within 1 point (the
    README's claim for the T rows). Point mass: J_a,g = N m (R + L)^2, R_g = 0. T pendulum,
    from the one-DOF linearisation (A0 psi'' + B0 s'' on the rotor, B0 psi'' + C0 s'' + k s on
    the pendulum, coefficients of the independent four-bar reference tests/reference/four_bar.py):
    J_a,g = N B0^2/C0 and R_g = N (A0 - B0^2/C0). n_g the group's order at Phi_g, the
    fundamental amplitude of its swing over the window (T: its equivalent circular swing): for
    point masses the closed form above, for T pendula the reference's period integral.

    Tolerance 1 point: the residual is itself of order Phi^2 (J Phi^2 / (8 J_a) for a tuned
    point mass), like the terms the formula leaves out: the reaction torque's cubic terms and
    the harmonics the pendula generate (in the combined cases the order-1 pendula's 2nd
    harmonic, 4.69 rad/s^2 alone, acts at order 2). Measured: 0.09-0.37 point for T, 0.17-0.28
    for PM, 0.87 for the order-2 pair of PM 1+2. A 1 %-strong absorber or a row detuned by
    0.5 % would miss by > 3 points.
    """
    model = cm.load_model(PAPER_DIR / f"{name}.toml")
    curves = _curves(study_run, name)
    t = curves["time"]
    window = (t >= curves["window"][0] - 1e-9) & (t <= curves["window"][1] + 1e-9)
    t, swing = t[window], curves["swing"][window]
    column, groups = 0, []
    for g in model.absorbers:
        if g.morphology == "point_mass":  # every pendulum simulated on its own coordinate
            x, width = swing[:, column], g.count
            n0 = math.sqrt(g.pivot_radius / g.length)
            ja = g.count * g.mass * (g.pivot_radius + g.length) ** 2
            rigid = 0.0
        else:  # trapezoidal (one representative per group unless simulate_each): the
            # independent four-bar reference, linear coefficients A0, B0, C0 of one pendulum
            x, width = swing[:, column], (g.count if g.simulate_each else 1)
            geo = g.geometry
            ref = Pendulum.from_fields(geo.chord_angle, geo.link_angle, geo.mass_offset, geo.link_length,
                                       geo.chord_distance, geo.mass, geo.inertia)
            a0, b0, c0 = (float(v) for v in ref.coefficients(np.zeros(())))
            x = ref.equivalent_angle(x)  # the equivalent circular swing
            n0 = ref.linear_order()
            ja = g.count * b0 * b0 / c0  # the tuned part; the rest of A0 rides rigidly
            rigid = g.count * (a0 - b0 * b0 / c0)
        column += width
        target = min(model.excitation.orders, key=lambda o: abs(o - n0))
        phi = _amplitudes(t, x, [target])[0]
        if g.morphology == "point_mass":
            n = _pm_order(n0, phi)
        else:
            n = ref.amplitude_order(ref.beta_at_equivalent_angle(phi))
        groups.append((ja, n, rigid))
    assert column == swing.shape[1]
    for nu in model.excitation.orders:
        inertia = J + sum(r for _, _, r in groups)
        predicted = 100.0 * (1.0 - J / abs(inertia + sum(ja * n * n / (n * n - nu * nu) for ja, n, _ in groups)))
        simulated = _ow(study_run, name, f"{nu:g}")
        record_property(f"order_{nu:g}", f"{simulated:.2f} vs {predicted:.2f}")
        assert simulated == pytest.approx(predicted, abs=1.0), f"order {nu:g}: {simulated:.2f} % vs {predicted:.2f} %"


def test_divergent_cs_combined_residual_about_three_times_convergent(study_run, record_property):
    """README: "the residual of our DIV-CS 1+2 is 2.8x CONV-CS's: 21.2 vs 7.6 % of the bare
    rotor's harmonic sum; the paper: around three times higher" (its Figs 17-18 plot the rotor
    acceleration against time). Both the harmonic-sum ratio and the ratio of the acceleration
    peaks over the window must be "around three": 2.5-3.5 (a reading of the paper's figures
    to the nearest half; "two and a half" or "three and a half" would read otherwise)."""
    div = 100.0 - _s(study_run, "cs_dive_orders12")["attenuation_percent"]
    conv = 100.0 - _s(study_run, "cs_conv_orders12")["attenuation_percent"]
    REG.check("cs_dive_orders12.residual_percent", div)
    REG.check("cs_conv_orders12.residual_percent", conv)
    REG.check("cs_dive_orders12.residual_ratio", div / conv)
    peaks = []
    for name in ("cs_dive_orders12", "cs_conv_orders12"):
        c = _curves(study_run, name)
        peaks.append(np.abs(c["acceleration"][c["time"] >= c["window"][0]]).max())
    record_property("peak_ratio", round(peaks[0] / peaks[1], 3))
    assert 2.5 <= div / conv <= 3.5
    assert 2.5 <= peaks[0] / peaks[1] <= 3.5


@pytest.mark.parametrize("name", CS_CASES)
def test_no_roller_lifts_off_slides_or_reaches_a_slot_end(study_run, name):
    """README: "No roller lifts off, slides (friction use <= 0.5 % of mu_s) or reaches a slot
    end, so ideal rolling holds and no case was handed over"; "the rolling model ran in every
    CS case".

    Independent check of the recovered forces: each roller's static load, the body's
    centrifugal force m_G Omega^2 |OG| (|OG| = r + l' cos(alpha) - d, docs/theory.md §3)
    shared by the two rollers along their links (2 N cos(alpha)), plus the roller's own
    centrifugal force along its link, must be the middle of the force range within Phi_max^2
    (relative): the swing shifts the mean force only at second order (measured 0.5-1.4 %
    against Phi^2 = 1.0-2.1 %).
    """
    s = _s(study_run, name)
    c = s["contact_summary"]
    assert c["model_used"] == "rolling" and c["handover"] is None
    assert not c["lift_off"]
    assert c["max_friction_use"] <= 0.005  # sticking with a 200x margin: no sliding
    assert c["max_slot_travel"] < 1.0  # 1 = at an end cap
    model = cm.load_model(PAPER_DIR / f"{name}.toml")
    phi2 = s["max_swing_rad"] ** 2
    for i, g in enumerate(model.absorbers):
        geo = g.geometry
        a = geo.link_angle
        og = geo.chord_distance + geo.link_length * math.cos(a) - geo.mass_offset
        ax = -geo.chord_distance * math.tan(geo.chord_angle / 2) + geo.link_length * math.sin(a)
        ay = geo.chord_distance + geo.link_length * math.cos(a)
        roller_along_link = g.roller_mass * OMEGA**2 * (ax * math.sin(a) + ay * math.cos(a))
        static = geo.mass * OMEGA**2 * og / (2 * math.cos(a)) + roller_along_link
        rollers = [r for k, r in c["rollers"].items() if k.startswith(f"roller_slot[{i}].")]
        assert len(rollers) == 2
        low = min(r["min_normal_force_n"] for r in rollers)
        high = max(r["max_normal_force_n"] for r in rollers)
        assert low > 0.0
        assert (low + high) / 2 == pytest.approx(static, rel=phi2)


def test_report_sets_ours_beside_the_paper(study_run):
    run, files = study_run
    md = files["markdown"].read_text()
    for name, s in run.summaries.items():
        line = next(row for row in md.splitlines() if row.startswith(f"| {name} |"))
        assert f"{s['attenuation_percent']:.2f}" in line
        if s["paper_percent"] is not None:
            assert s["paper_percent"] == PAPER[name]
            assert f"| {s['paper_percent']:.0f} |" in line
    html = files["html"].read_text()
    assert html.count("data:image/png;base64,") == 7  # the bar chart and Figs 13-18


# --------------------------------------------------------------------------------------------
# Roller-mass sensitivity (README table; benchmarks/bench_roller_mass.py)
# --------------------------------------------------------------------------------------------
ROLLER_ROWS = ("cs_conv_order1", "cs_dive_order2")
ROLLER_FACTORS = (0.25, 0.5, 1.0, 2.0)


@pytest.fixture(scope="module")
def roller_mass_table():
    """Per row and factor: (linear order, %Att, order-wise %), rolling model, 40 s, window
    20-40 s, roller mass and inertia scaled together (as the benchmark)."""
    table = {}
    for name in ROLLER_ROWS:
        model = cm.load_model(PAPER_DIR / f"{name}.toml")
        base = cm.simulate_baseline(model, progress=False)  # absorbers removed: one per row
        for factor in ROLLER_FACTORS:
            groups = tuple(replace(g, roller_mass=g.roller_mass * factor, roller_inertia=g.roller_inertia * factor,
                                   contact_model="rolling") for g in model.absorbers)
            m = replace(model, absorbers=groups)
            att = cm.attenuation(cm.simulate(m, progress=False), base)
            table[name, factor] = (groups[0].predicted_linear_order(), att.percent, att.orders[0].percent)
    return table


def _factor_key(factor: float) -> str:
    return f"mass_x{factor:g}".replace(".", "_")


@pytest.mark.parametrize("name", ROLLER_ROWS)
def test_roller_mass_table_regression(roller_mass_table, name):
    """The README's roller-mass table, row by row (tests/regression/cirelli_roller_mass.toml)."""
    reg = load("cirelli_roller_mass")
    for factor in ROLLER_FACTORS:
        order, percent, orderwise = roller_mass_table[name, factor]
        key = f"{name}.{_factor_key(factor)}"
        reg.check(f"{key}.order", order)
        reg.check(f"{key}.attenuation_percent", percent)
        reg.check(f"{key}.orderwise_percent", orderwise)


def test_roller_mass_trend_against_the_paper(roller_mass_table, study_run):
    """The paper (§5) attributes the weak divergent CS results to the rollers' inertia. The
    trend must follow: the divergent order-2 row loses attenuation monotonically as the rollers
    get heavier, its order falls (roller mass and spin both lower it) while the convergent
    order-1 row's rises (mass at the joints raises it); the paper's 62 % lies between our
    half-mass and full-mass values (README: "with half our roller mass ... 70 %"), and the
    twice-heavy rollers amplify the rotor's order 2 (order-wise < 0). The factor-1 runs are
    the study's cases (same model, rolling model): equal to 1e-6 points."""
    div = [roller_mass_table["cs_dive_order2", f] for f in ROLLER_FACTORS]
    conv = [roller_mass_table["cs_conv_order1", f] for f in ROLLER_FACTORS]
    assert all(a[1] > b[1] for a, b in zip(div, div[1:]))
    assert all(a[0] > b[0] for a, b in zip(div, div[1:]))
    assert all(a[0] < b[0] for a, b in zip(conv, conv[1:]))
    half, full = roller_mass_table["cs_dive_order2", 0.5][1], roller_mass_table["cs_dive_order2", 1.0][1]
    assert full < PAPER["cs_dive_order2"] < half
    assert roller_mass_table["cs_dive_order2", 2.0][2] < 0.0
    # the table's two rows: convergent above divergent at every mass
    assert all(c[1] > d[1] for c, d in zip(conv, div))
    for name in ROLLER_ROWS:
        assert roller_mass_table[name, 1.0][1] == pytest.approx(_s(study_run, name)["attenuation_percent"], abs=1e-6)
