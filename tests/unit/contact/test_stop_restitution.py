"""The elastomer stop's restitution (cpva_mbs.contact.stops.elastomer_contact) over the whole
range of a rubber or polyurethane bumper.

References:

* the one-degree-of-freedom impact integrated numerically (cpva_mbs.contact.impact.
  impact_response, DOP853 at rtol 1e-10: its restitution is accurate to ~1e-10), for the
  restitution at the reference speed;
* the Hunt-Crossley impact's first integral, solved here for e at any speed: for
  ``m d'' = -k d^n (1 + chi d')`` the quantity ``m (u/chi - ln(1 + chi u)/chi^2) + k d^(n+1)/(n+1)``
  (u = d') is constant, so a strike at v restitutes the e with
  ``chi v - ln(1 + chi v) = -chi v e - ln(1 - chi v e)``, whatever k, n and m;
* through the engine (marked exudyn): one strike of a point-mass pendulum on a held rotor
  against its effective mass's impact (tests/validation/test_stops_impact.py derives it).

The others are pure: no Exudyn.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import cpva_mbs as cm
from cpva_mbs.analysis.contact_events import contact_events_from_arrays
from cpva_mbs.contact import impact_response
from cpva_mbs.contact.stops import elastomer_contact, elastomer_damping_factor, read_stops
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model.reader import Section

TOLERANCE = 1e-8
"""Allowed |e(v_ref) - e|: the numerical impact's accuracy (~1e-10) with margin."""


def _first_integral_restitution(a: float) -> float:
    """e of a strike with damping factor ``a = chi v`` (dimensionless) from the first integral,
    solved for ``w = -ln(1 - a e)`` in (0, a + 1): ``a - ln(1 + a) + (1 - exp(-w)) - w = 0``
    (decreasing in w, > 0 at w = 0, < 0 at a + 1), then ``e = (1 - exp(-w)) / a``."""
    def gap(w: float) -> float:
        return a - math.log1p(a) - math.expm1(-w) - w

    w = brentq(gap, 0.0, a + 1.0, xtol=1e-300, rtol=1e-15)
    return -math.expm1(-w) / a


@pytest.mark.parametrize("exponent", [1.0, 1.5])
@pytest.mark.parametrize("restitution", [0.3, 0.5, 0.7, 0.9])
def test_a_strike_at_the_reference_speed_restitutes_the_given_e(restitution, exponent):
    # a polyurethane pad's stiffness, a 0.3 kg bob; v_ref not 1 so the speed's scale counts
    stiffness, mass, v_ref = 5.7e5, 0.3, 1.7
    law = elastomer_contact(stiffness, exponent, restitution, v_ref)
    assert (law.stiffness, law.exponent, law.damping_exponent, law.indentation_exponent) == (stiffness, exponent,
                                                                                              1.0, exponent)
    strike = impact_response(v_ref, mass, law)
    assert strike.restitution == pytest.approx(restitution, abs=TOLERANCE)
    # the same law struck by a 100 times heavier body at v_ref: e does not depend on the mass
    assert impact_response(v_ref, 100.0 * mass, law).restitution == pytest.approx(restitution, abs=TOLERANCE)


@pytest.mark.parametrize("restitution", [0.2, 0.3, 0.5, 0.7, 0.9, 0.99])
def test_restitution_at_other_speeds_follows_the_first_integral(restitution):
    """e falls with the impact speed: the law's e(v) is the first integral's at chi v."""
    v_ref = 1.0
    law = elastomer_contact(2.0e6, 1.5, restitution, v_ref)
    chi = law.damping / law.stiffness
    got = {}
    for factor in (0.25, 1.0, 2.0):
        v = factor * v_ref
        got[factor] = impact_response(v, 0.5, law).restitution
        assert got[factor] == pytest.approx(_first_integral_restitution(chi * v), abs=TOLERANCE)
    assert got[0.25] > restitution > got[2.0]
    assert got[1.0] == pytest.approx(restitution, abs=TOLERANCE)


def test_the_lankarani_nikravesh_damping_falls_short_at_low_restitution():
    """The first-order damping c = 3 k (1 - e^2) / (4 v_ref) restitutes at least the e of
    chi v = 3/4 (0.663, from the first integral) whatever e it is given."""
    floor = _first_integral_restitution(0.75)
    assert floor == pytest.approx(0.663, abs=5e-4)
    for e in (0.0, 0.3, 0.5):
        assert _first_integral_restitution(0.75 * (1.0 - e * e)) >= floor
    # the law's own damping factor is larger below e ~ 1 and grows without bound as e -> 0
    factors = [elastomer_damping_factor(e) for e in (0.9, 0.5, 0.2, 0.05)]
    assert all(f > 0.75 * (1.0 - e * e) for f, e in zip(factors, (0.9, 0.5, 0.2, 0.05)))
    assert factors == sorted(factors) and factors[-1] > 19.0  # -> 1/e


def test_limits_of_the_damping_factor():
    assert elastomer_damping_factor(1.0) == 0.0
    # very low restitution: a -> 1/e, and the first integral gives e back
    for e in (0.05, 0.01):
        assert _first_integral_restitution(elastomer_damping_factor(e)) == pytest.approx(e, rel=1e-6)
    for bad in (0.0, -0.1, 1.2, math.nan):
        with pytest.raises(ValueError, match=r"restitution must be in \(0, 1\], got"):
            elastomer_damping_factor(bad)


def test_a_file_restitution_of_zero_is_refused_naming_the_field():
    table = {"angles_deg": [-10, 10], "law": "elastomer", "stiffness": 1e6, "restitution": 0.0}
    with pytest.raises(ModelError) as info:
        read_stops(Section({"stops": table}, "absorbers[0]", "m.toml"), None, 0.04)
    assert str(info.value) == "m.toml: absorbers[0].stops.restitution: expected a number > 0, got 0.0"


@pytest.mark.exudyn
@pytest.mark.parametrize("exponent, stiffness", [(1.0, 2.0e6), (1.5, 5.0e7)])
@pytest.mark.parametrize("restitution", [0.3, 0.5, 0.7])
def test_a_pendulum_strike_through_the_engine_restitutes_the_given_e(restitution, exponent, stiffness):
    """The paper's order-1 point mass (1.435 kg at 36.21 mm) on a held rotor (1e6 kg m^2 at
    rest) strikes a stop at 30 deg at 1 m/s (= v_ref), RK67 at the group's step. Its exit
    speed (the stored rate at the separation sample, free flight after it) over the approach
    speed meets e within 1e-3 (measured within 2.2e-4 for 0.2 <= e <= 0.9)."""
    from cpva_mbs.run.assembly import build_tree
    from cpva_mbs.run.exudyn import solve

    mass, length, stop_deg = 1.435, 0.03621, 30.0
    stops = {"angles_deg": [-stop_deg, stop_deg], "law": "elastomer", "stiffness": stiffness, "exponent": exponent,
             "restitution": restitution}
    model = cm.model_from_dict({"meta": {"title": "stop"}, "rotor": {"type": "rigid", "inertia": 1e6, "speed_rpm": 875.0},
                                "absorbers": [{"morphology": "point_mass", "count": 1, "mass": mass, "pivot_radius": length,
                                               "length": length, "stops": stops}],
                                "simulation": {"end_time": 1.0}})
    group = model.absorbers[0]
    tree = build_tree(model)
    tree.links[0].v0 = 0.0
    tree.links[1].q0, tree.links[1].v0 = math.radians(stop_deg) - 2e-3, 1.0 / length
    raw = solve(tree, end_time=0.03, step=group.max_step(0.0), solver="rk67")
    assert raw.ok, raw.message
    name = "point_mass[0].0.stop"
    (impact,) = contact_events_from_arrays(raw.time, raw.diagnostics).rollers[name].impacts
    assert impact.velocity_m_s == pytest.approx(1.0, rel=1e-6)  # free approach at the start's rate
    k1 = int(np.searchsorted(raw.time, impact.end_s))
    exit_speed = -float(raw.diagnostics[f"{name}.cap_penetration_rate"][k1])
    assert exit_speed / impact.velocity_m_s == pytest.approx(restitution, abs=1e-3)
    # the effective mass I / r_c^2 = m: the reference strike restitutes e as well
    assert impact_response(impact.velocity_m_s, mass, group.stops.contact).restitution == pytest.approx(
        restitution, abs=TOLERANCE)
