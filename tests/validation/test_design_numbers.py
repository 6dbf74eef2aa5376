"""The README's design numbers of the trapezoidal (T) and roller-in-slot (CS) pendula, each
against an independent reference.

References: the four-bar kinematics and energy of tests/reference/four_bar.py (written from
docs/theory.md §3-§4, nothing from cpva_mbs), the paper's Table 2, the closed form of Hertz
line contact (paper eq. 6, Roark, with Johnson's contact half-width) and its power-law fit
written out below, and the statics of a pendulum at rest. No simulation: < 1 s.
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.contact import fit_hertz_contact
from tests.conftest import MODELS, ROOT
from tests.reference.four_bar import FourBar, Pendulum

PAPER = MODELS / "cirelli_morphologies"
OMEGA = 875.0 * math.pi / 30.0  # rad/s, the paper's speed (docs/theory.md §5)


def _group(name: str, index: int = 0):
    return cm.load_model(PAPER / f"{name}.toml").absorbers[index]


def _reference(group, *, rollers: bool = True, inertia: bool = True) -> Pendulum:
    """The independent pendulum of a model group, from its fields as plain numbers."""
    g = group.geometry
    p = Pendulum.from_fields(g.chord_angle, g.link_angle, g.mass_offset, g.link_length, g.chord_distance,
                             g.mass, g.inertia if inertia else 0.0)
    if rollers:
        p = Pendulum(p.bar, p.mass, p.inertia, group.roller_radius, group.roller_mass, group.roller_inertia)
    return p


def _half_unit(printed: str) -> float:
    """Half a unit of the last printed digit of ``printed`` (a decimal string)."""
    return 0.5 * 10.0 ** -len(printed.split(".")[1])


# --------------------------------------------------------------------------------------------
# T pendula: linear orders of Table 2 (README "T linear orders ...")
# --------------------------------------------------------------------------------------------
# README: "0.99869 / 1.9980 (convergent), 0.99795 / 1.9977 (divergent) ... Without I_G:
# 1.0000 / 2.0001". Without I_G the divergent order-2 row gives 1.9999, not 2.0001 (the
# README's pair is the convergent rows').
T_ORDERS = {  # model file: (with I_G, without I_G), as printed
    "t_conv_order1": ("0.99869", "1.0000"),
    "t_conv_order2": ("1.9980", "2.0001"),
    "t_dive_order1": ("0.99795", "1.0000"),
    "t_dive_order2": ("1.9977", "1.9999"),
}
# Table 2 of the paper (Psi deg, alpha deg, d mm, l' mm, r mm, m_G kg, I_G kg mm^2; the
# models share m_G and I_G between a pair, which leaves the order unchanged) and its orders.
TABLE2 = {
    "t_conv_order1": ((40.0, 10.0, 25.03, 25.41, 72.43, 2.87, 174.43), "0.9987"),
    "t_conv_order2": ((40.0, 10.0, 14.12, 14.34, 81.96, 0.417, 25.34), "1.9980"),
    "t_dive_order1": ((40.0, -10.0, 25.04, 50.85, 46.45, 2.94, 178.78), "0.9980"),
    "t_dive_order2": ((40.0, -10.0, 9.76, 19.83, 75.47, 0.385, 23.43), "1.9977"),
}


def _table2_order(row) -> float:
    psi, al, d, lk, r, m, i_g = row
    return Pendulum.from_fields(math.radians(psi), math.radians(al), d * 1e-3, lk * 1e-3, r * 1e-3, m,
                                i_g * 1e-6).linear_order()


@pytest.mark.parametrize("name", sorted(T_ORDERS))
def test_t_linear_orders_are_the_readme_values(name):
    """Independent energy linearisation (reference accuracy ~1e-10) against the README's
    printed orders, within half a unit of their last digit; the design function agrees
    with the reference to 1e-9 (both exact up to rounding)."""
    group = _group(name)
    with_i, without_i = T_ORDERS[name]
    n = _reference(group, rollers=False).linear_order()
    n0 = _reference(group, rollers=False, inertia=False).linear_order()
    assert abs(n - float(with_i)) <= _half_unit(with_i)
    assert abs(n0 - float(without_i)) <= _half_unit(without_i)
    assert group.design().linear_order == pytest.approx(n, abs=1e-9)


@pytest.mark.parametrize("name", sorted(TABLE2))
def test_t_linear_orders_are_the_paper_table2_orders(name):
    """The paper's orders (4 decimals) from its own printed geometry. Tolerance: half a unit
    of the order's 4th decimal, plus what the rounding of the geometry to Table 2's printed
    digits (half a unit of 0.01 mm, 0.01 kg mm^2, of m_G's last digit) can move the order,
    summed over the inputs (1.0e-4 to 6.2e-4, computed here): the paper evaluated its orders
    before rounding its geometry, which is 3-12x more sensitive than the orders' last digit."""
    row, printed = TABLE2[name]
    n = _table2_order(row)
    halves = (0.0, 0.0, 0.005, 0.005, 0.005, 0.005 if row[5] > 1 else 0.0005, 0.005)
    spread = 0.0
    for i, h in enumerate(halves):
        if h:
            bumped = list(row)
            bumped[i] += h
            spread += abs(_table2_order(bumped) - n)
    assert 5e-5 < spread < 1e-3  # the input rounding dominates the printed digit
    assert abs(n - float(printed)) <= _half_unit(printed) + spread
    # the model file holds the same row (l', d, r in m; m_G, I_G per pendulum of the pair)
    assert _reference(_group(name), rollers=False).linear_order() == pytest.approx(n, abs=1e-9)


def test_euler_savary_equivalents_are_the_paper_point_mass_rows():
    """README: 'The Euler–Savary equivalent point masses are the paper's PM rows (r' = rho =
    36.21 mm; 65.57 / 16.39 mm)'. Reference: the centre of curvature of G's exact path (first
    and second derivatives of the independent loop closure), r' its distance from the axis,
    rho from G; within half a unit of the printed 0.01 mm. Cross-check of the reference: a
    point mass at (r', rho) has the T's linear order without I_G, r'/rho = n0^2 (curvature
    and energy agree, 1e-8), and its radius r' + rho is |OG| (1e-12)."""
    for name, (rp_mm, rho_mm) in {"t_conv_order1": ("36.21", "36.21"), "t_conv_order2": ("65.57", "16.39")}.items():
        group = _group(name)
        p = _reference(group, rollers=False)
        rp, rho = p.equivalent_point_mass()
        assert abs(rp * 1e3 - float(rp_mm)) <= _half_unit(rp_mm)
        assert abs(rho * 1e3 - float(rho_mm)) <= _half_unit(rho_mm)
        n0 = _reference(group, rollers=False, inertia=False).linear_order()
        assert rp / rho == pytest.approx(n0**2, rel=1e-8)
        assert rp + rho == pytest.approx(float(np.hypot(*p.bar.G)), rel=1e-12)
        d = group.design()
        assert d.equivalent_pivot_radius == pytest.approx(rp, rel=1e-8)
        assert d.equivalent_length == pytest.approx(rho, rel=1e-8)


# --------------------------------------------------------------------------------------------
# CS pendula: orders with rollers and slots tuned with them
# --------------------------------------------------------------------------------------------
CS_ORDERS = {"cs_conv_order1": "1.0078", "cs_dive_order1": "0.9909", "cs_conv_order2": "1.9974",
             "cs_dive_order2": "1.9858"}  # README, CS table, "order with rollers"


@pytest.mark.parametrize("name", sorted(CS_ORDERS))
def test_cs_orders_with_rollers_are_the_readme_values(name):
    """Body, roller translation at A and B and roller spin -(l'/r) x link rate (docs/theory.md
    §4), linearised independently: the README's column within half a unit of its 4th
    decimal; the design function agrees with the reference to 1e-9; and the rollers move the
    order by at least twice that tolerance (5.3e-4 to 9.1e-3: the column does test them)."""
    group = _group(name)
    n = _reference(group).linear_order()
    assert abs(n - float(CS_ORDERS[name])) <= _half_unit(CS_ORDERS[name])
    assert group.predicted_linear_order() == pytest.approx(n, abs=1e-9)
    assert abs(n - _reference(group, rollers=False).linear_order()) > 1e-4


TUNED = {  # README: the tuned slot path radii, mm, and their target orders
    "cs_conv_order1_tuned": ("25.668", 1.0),
    "cs_conv_order2_tuned": ("14.305", 2.0),
    "cs_dive_order1_tuned": ("49.864", 1.0),
    "cs_dive_order2_tuned": ("19.547", 2.0),
}


@pytest.mark.parametrize("name", sorted(TUNED))
def test_tuned_slots_give_their_target_order(name):
    """README: l' 25.668 / 14.305 / 49.864 / 19.547 mm. (1) The slot radius the model solves
    rounds to the printed value (half a unit of 0.001 mm); (2) with it the independent
    reference gives the target order to 1e-8 (reference ~1e-10, solver 1e-9); (3) the printed
    l' itself gives the target within what its rounding allows, |dn/dl'| x 0.0005 mm (dn/dl'
    from the reference)."""
    printed, target = TUNED[name]
    group = _group(name)
    assert group.tuning_order == target
    lk = group.geometry.link_length
    assert abs(lk * 1e3 - float(printed)) <= _half_unit(printed)
    p = _reference(group)
    assert p.linear_order() == pytest.approx(target, abs=1e-8)

    def order_at(length):
        g = group.geometry
        bar = FourBar.from_fields(g.chord_angle, g.link_angle, g.mass_offset, length, g.chord_distance)
        return Pendulum(bar, p.mass, p.inertia, p.roller_radius, p.roller_mass, p.roller_inertia).linear_order()

    dl = 1e-6
    slope = (order_at(lk + dl) - order_at(lk - dl)) / (2 * dl)  # 1/m
    assert abs(order_at(float(printed) * 1e-3) - target) <= abs(slope) * _half_unit(printed) * 1e-3 + 1e-8
    # the paper's slots (the untuned file) are off the target: the tuning is not a no-op
    untuned = _group(name.removesuffix("_tuned"))
    assert abs(_reference(untuned).linear_order() - target) > 1e-3


# --------------------------------------------------------------------------------------------
# CS rollers: sizes, masses and the Hertz fit (README "rollers chosen by us ...")
# --------------------------------------------------------------------------------------------
STEEL_DENSITY, E, NU = 7850.0, 210e9, 0.3  # kg/m^3, Pa, - (docs/roller-sizing.md)
PAPER_K, PAPER_M = 2.4e5 * 1000.0**1.08, 1.08  # 240,000 N/mm^1.08 in N/m^1.08 (docs/theory.md §1)
ROLLERS = {  # order: radius, length (m), printed mass (g); README / docs/roller-sizing.md
    1: (5e-3, 5.2e-3, "3.21"),
    2: (4e-3, 4.9e-3, "1.93"),
}
# docs/roller-sizing.md, "k N/mm^1.08 ... dev": each row's fitted k against the paper's, %
# (one decimal printed), and the band the sizing promises per order.
K_DEVIATION = {"cs_conv_order1": (1, "2.0"), "cs_dive_order1": (1, "-3.1"),
               "cs_conv_order2": (2, "0.6"), "cs_dive_order2": (2, "-1.9")}
PROMISED = {1: (-3.1, 2.0), 2: (-1.9, 0.6)}


def _static_load(group) -> float:
    """Normal force per roller (N) of a pendulum at rest in its central pose at OMEGA: the two
    outer contacts act along the links (radially from the pivots through the roller
    centres) and balance the centrifugal load of body and rollers."""
    g = group.geometry
    bar = FourBar.from_fields(g.chord_angle, g.link_angle, g.mass_offset, g.link_length, g.chord_distance)
    n_a = (bar.A - bar.A0) / g.link_length
    n_b = (bar.B - bar.B0) / g.link_length
    load = OMEGA**2 * (g.mass * bar.G + group.roller_mass * (bar.A + bar.B))
    f_a, f_b = np.linalg.solve(np.column_stack([n_a, n_b]), load)
    assert f_a == pytest.approx(f_b, rel=1e-12)  # symmetric pendulum
    return float(f_a)


def hertz_approach(force, groove_diameter, roller_diameter, length):
    """Approach (m) of a roller in a groove under ``force`` (N) over ``length`` (m): paper eq. 6
    (Roark, Table 14.1 case 2), delta = p/(pi E*) (2/3 + ln(2 D1/b) + ln(2 D2/b)), with the
    contact width b = 2a from Johnson's half-width a = sqrt(4 p R*/(pi E*)) for conforming
    cylinders, 1/R* = 1/R2 - 1/R1, 1/E* = 2(1 - nu^2)/E (same material)."""
    p = np.asarray(force, float) / length
    r_star = 1.0 / (2.0 / roller_diameter - 2.0 / groove_diameter)
    e_star = E / (2.0 * (1.0 - NU**2))
    b = 2.0 * np.sqrt(4.0 * p * r_star / (math.pi * e_star))
    return p / (math.pi * e_star) * (2.0 / 3.0 + np.log(2.0 * groove_diameter / b) + np.log(2.0 * roller_diameter / b))


def fixed_exponent_stiffness(static_load, groove_diameter, roller_diameter, length, exponent=PAPER_M):
    """Least-squares ln k of F = k delta^m with m fixed, on 200 log-spaced loads from 0.2 to 2
    times the static load (the fit 'at twice the static load', docs/roller-sizing.md)."""
    forces = np.geomspace(0.2 * static_load, 2.0 * static_load, 200)
    delta = hertz_approach(forces, groove_diameter, roller_diameter, length)
    return math.exp(np.mean(np.log(forces) - exponent * np.log(delta)))


@pytest.mark.parametrize("order", sorted(ROLLERS))
def test_roller_masses_are_steel_cylinders_of_the_stated_size(order):
    """README: 'order 1 r = 5 mm x 5.2 mm, 3.21 g; order 2 r = 4 mm x 4.9 mm, 1.93 g; steel':
    rho_steel pi r^2 L within half a unit of the printed 0.01 g, the model files' masses are
    that value, and their inertia is the solid cylinder's 1/2 m r^2."""
    radius, length, printed = ROLLERS[order]
    mass = STEEL_DENSITY * math.pi * radius**2 * length
    assert abs(mass * 1e3 - float(printed)) <= _half_unit(printed)
    for name, (o, _) in K_DEVIATION.items():
        if o == order:
            group = _group(name)
            assert group.roller_radius == radius
            assert group.roller_mass * 1e3 == pytest.approx(float(printed), abs=1e-12)
            assert group.roller_inertia == pytest.approx(0.5 * group.roller_mass * radius**2, rel=1e-12)


@pytest.mark.parametrize("name", sorted(K_DEVIATION))
def test_hertz_fit_at_twice_the_static_load_gives_the_paper_stiffness(name):
    """README: the rollers are sized 'so that the project's own Hertz fit at twice the static
    load gives the paper's k = 240,000 N/mm^1.08'. Reference: the statics and the Hertz fit
    written out here (the sizing's criterion: exponent fixed at 1.08, docs/roller-sizing.md).
    One roller per order is shared by two rows, so k is the paper's within the band the
    sizing promises (order 1: -3.1 to +2.0 %, order 2: -1.9 to +0.6 %, plus half a unit of
    the printed 0.1 %), and each row's deviation is the one docs/roller-sizing.md prints
    (half a unit of 0.1 %). The project's fit and static load equal the hand ones to 1e-9."""
    order, printed = K_DEVIATION[name]
    group = _group(name)
    radius, length, _ = ROLLERS[order]
    load = _static_load(group)
    d1, d2 = 2.0 * (group.geometry.link_length + radius), 2.0 * radius
    k = fixed_exponent_stiffness(load, d1, d2, length)
    deviation = 100.0 * (k / PAPER_K - 1.0)
    lo, hi = PROMISED[order]
    assert lo - 0.05 <= deviation <= hi + 0.05
    assert abs(deviation - float(printed)) <= 0.05
    # the project's own route: its static load and its fit
    assert group.static_loads(OMEGA)[1] == pytest.approx(load, rel=1e-9)
    fit = fit_hertz_contact(d1, d2, length, E, NU, static_load=load, exponent=PAPER_M)
    assert fit.stiffness == pytest.approx(k, rel=1e-9)
    # a real check: with the earlier, longer rollers (8 / 6 mm, docs/roller-sizing.md) the
    # same fit is 16 % or more stiffer than the paper's law
    old = {1: 8e-3, 2: 6e-3}[order]
    assert fixed_exponent_stiffness(load, d1, d2, old) / PAPER_K > 1.16


def test_references_import_nothing_from_cpva_mbs():
    """The references above are independent only if they do not reach into the package."""
    code = ("import sys, tests.reference.four_bar, tests.reference.t_constraint_model; "
            "assert not [m for m in sys.modules if m.split('.')[0] == 'cpva_mbs'], 'cpva_mbs imported'")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
