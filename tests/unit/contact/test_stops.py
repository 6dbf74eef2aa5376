"""Unit tests of the end-stop kernels (cpva_mbs.contact.stops).

References: the Choi law and the Hunt-Crossley law typed out here by hand, the geometry of a
stop (penetration = r_c x the swing beyond it), the linear oscillator's period for the step,
and the first-order Hunt-Crossley damping (Lankarani-Nikravesh) of the elastomer near e = 1. Pure: no Exudyn.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.contact import ContactParameters, impact_response
from cpva_mbs.contact.states import IMPACT
from cpva_mbs.contact.stops import (
    SIGNALS,
    STEPS_PER_CONTACT_PERIOD,
    EndStops,
    contact_step,
    effective_mass,
    elastomer_contact,
    read_stops,
    stop_kernels,
    stop_quantities,
)
from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.xmath import NUMPY, PYMATH
from cpva_mbs.model.reader import Section

PAPER = ContactParameters.paper()
LOWER, UPPER, RADIUS = -0.5, 0.7, 0.03  # rad, rad, m


def _stops(contact: ContactParameters = PAPER, **kw) -> EndStops:
    return EndStops(LOWER, UPPER, RADIUS, contact, **kw)


def _choi(d: float, rate: float, p: ContactParameters) -> float:
    """The Choi law by hand: k d^m1 + c sgn(d') |d'|^m2 d^m3 for d > 0, clamped at 0."""
    if d <= 0.0:
        return 0.0
    f = p.stiffness * d**p.exponent + p.damping * math.copysign(abs(rate) ** p.damping_exponent, rate) \
        * d**p.indentation_exponent
    return max(f, 0.0)


@pytest.mark.parametrize("swing, rate", [(0.7 + 1e-4, 2.0), (0.7 + 3e-4, -1.5), (-0.5 - 2e-4, -3.0),
                                         (-0.5 - 1e-4, 0.5)])
def test_force_and_signals_beyond_either_stop(swing, rate):
    q = stop_quantities(PYMATH, swing, rate, _stops())
    upper = swing > 0.0
    depth = RADIUS * (swing - UPPER if upper else LOWER - swing)
    depth_rate = RADIUS * (rate if upper else -rate)
    assert q["cap_penetration"] == pytest.approx(depth, rel=1e-12)
    assert q["cap_penetration_rate"] == pytest.approx(depth_rate, rel=1e-12)
    assert q["cap_force"] == pytest.approx(_choi(depth, depth_rate, PAPER), rel=1e-12)
    # the stop pushes the swing back toward the middle: -r F above, +r F below
    assert q["torque"] == pytest.approx((-1.0 if upper else 1.0) * RADIUS * q["cap_force"], rel=1e-12)
    assert q["contact_state"] == float(IMPACT)


def test_between_the_stops_no_force_and_the_gap_to_the_nearer_stop():
    swings = np.array([-0.49, -0.2, 0.0, 0.09, 0.11, 0.69])
    q = stop_quantities(NUMPY, swings, np.full_like(swings, 5.0), _stops())
    gap = RADIUS * np.minimum(UPPER - swings, swings - LOWER)
    np.testing.assert_allclose(q["cap_penetration"], -gap, rtol=1e-12)
    assert np.all(q["cap_force"] == 0.0) and np.all(q["torque"] == 0.0) and np.all(q["contact_state"] == 0.0)
    # the rate is toward the nearer stop: + for the upper one (middle 0.1 rad), - for the lower
    np.testing.assert_allclose(q["cap_penetration_rate"], np.where(swings > 0.1, 5.0, -5.0) * RADIUS)


def test_backends_agree_and_the_kernels_read_their_coordinate():
    stops = _stops()
    swings = np.array([-0.5003, -0.1, 0.7002, 0.70001])
    rates = np.array([-2.0, 1.0, 0.3, -4.0])
    arrays = stop_quantities(NUMPY, swings, rates, stops)
    force, signals, check = stop_kernels(stops, coordinate=1, scale=3.0)
    assert set(signals) == set(SIGNALS)
    for k, (s, v) in enumerate(zip(swings, rates)):
        q, q_t = [9.0, float(s)], [9.0, float(v)]
        (index, value), = force(PYMATH, 0.0, q, q_t)
        assert index == 1 and value == pytest.approx(3.0 * arrays["torque"][k], rel=1e-13)  # scaled on the body
        for key in SIGNALS:  # the signals are per real pendulum (unscaled)
            assert signals[key](PYMATH, 0.0, q, q_t) == pytest.approx(arrays[key][k], rel=1e-13, abs=1e-300)
        assert check(PYMATH, 0.0, q, q_t) == pytest.approx(arrays["cap_penetration"][k] - stops.max_penetration)


def test_elastomer_is_hunt_crossley_and_meets_its_restitution():
    k, n, e, v = 2.0e6, 1.5, 0.98, 1.2
    p = elastomer_contact(k, n, e, v)
    d, rate = 1e-3, 0.4
    chi = p.damping / k  # s/m
    assert (p.exponent, p.damping_exponent, p.indentation_exponent) == (n, 1.0, n)
    assert _choi(d, rate, p) == pytest.approx(k * d**n * (1.0 + chi * rate), rel=1e-12)
    # near e = 1 the damping factor is Lankarani-Nikravesh's chi v = 3 (1 - e^2)/4 to leading
    # order (relative error 1.5 (1 - e) + ...), and 3 (1 - e^2) / (2 (1 + e^3)) from the
    # restitution's expansion to third order in chi v (relative error O((1 - e)^2): measured
    # 0.87 (1 - e)^2 here)
    assert chi * v == pytest.approx(0.75 * (1.0 - e * e), rel=2.0 * (1.0 - e))
    assert chi * v == pytest.approx(1.5 * (1.0 - e * e) / (1.0 + e**3), rel=2.0 * (1.0 - e) ** 2)
    # and the strike at v_ref restitutes e (test_stop_restitution.py: the whole range)
    assert impact_response(v, 0.5, p).restitution == pytest.approx(e, abs=1e-8)
    assert elastomer_contact(k, n, 1.0, v).damping == 0.0


def test_contact_step_is_the_linear_contact_period_over_the_steps():
    linear = ContactParameters(3.0e7, 1.0, 0.0)
    stops = _stops(linear)
    inertia = 2.0e-4  # kg m^2
    mass = effective_mass(inertia, stops)
    assert mass == pytest.approx(inertia / RADIUS**2)
    period = 2.0 * math.pi * math.sqrt(mass / linear.stiffness)
    assert contact_step(inertia, stops, steps=16) == pytest.approx(period / 16, rel=1e-12)
    assert contact_step(inertia, stops, steps=16, speed=7.0) == pytest.approx(period / 16, rel=1e-12)  # linear
    # a hardening law: the tangent stiffness m1 k d^(m1-1) at the undamped strike's depth
    depth = (2.08 * mass * 1.0 / (2.0 * PAPER.stiffness)) ** (1.0 / 2.08)
    k_lin = 1.08 * PAPER.stiffness * depth**0.08
    assert contact_step(inertia, _stops()) == pytest.approx(2 * math.pi * math.sqrt(mass / k_lin) / STEPS_PER_CONTACT_PERIOD,
                                                            rel=1e-12)


def _read(table: dict, default_angles=None, radius=0.04):
    return read_stops(Section({"stops": table}, "absorbers[0]", "m.toml"), default_angles, radius, "no limit")


def test_read_defaults_and_round_trip():
    stops = _read({"angles_deg": [-30, 45]})
    assert (stops.lower, stops.upper) == (math.radians(-30), math.radians(45))
    assert stops.contact == PAPER and stops.law == "choi" and stops.contact_radius == 0.04
    assert stops.max_penetration == pytest.approx(0.1 * 0.04)
    assert _read(stops.to_dict()) == stops
    defaulted = _read({}, default_angles=(-0.2, 0.3))
    assert (defaulted.lower, defaulted.upper) == (-0.2, 0.3)
    rubber = _read({"angles_deg": [-20, 20], "law": "elastomer", "stiffness": 1e6, "restitution": 0.6,
                    "contact_radius": 0.05})
    assert rubber.contact == elastomer_contact(1e6, 1.0, 0.6, 1.0)
    assert _read(rubber.to_dict()) == rubber
    assert read_stops(Section({}, "absorbers[0]", None), None, 0.04) is None


@pytest.mark.parametrize("table, field, words", [
    ({}, "absorbers[0].stops.angles_deg", "missing required field: give the stops as [lower, upper] swing angles "
                                          "in deg (no limit)"),
    ({"angles_deg": [10, 40]}, "absorbers[0].stops.angles_deg", "expected [lower, upper] with lower < 0 < upper deg"),
    ({"angles_deg": [-10]}, "absorbers[0].stops.angles_deg", "expected 2 value(s)"),
    ({"angles_deg": [-10, 10], "law": "rubber"}, "absorbers[0].stops.law", "expected one of 'choi', 'elastomer'"),
    ({"angles_deg": [-10, 10], "contact_radius": 0}, "absorbers[0].stops.contact_radius", "expected a number > 0 m"),
    ({"angles_deg": [-10, 10], "law": "elastomer", "restitution": 0.5}, "absorbers[0].stops.stiffness",
     "missing required field"),
    ({"angles_deg": [-10, 10], "law": "elastomer", "stiffness": 1e6, "restitution": 1.5},
     "absorbers[0].stops.restitution", "expected a number <= 1.0"),
    ({"angles_deg": [-10, 10], "law": "elastomer", "stiffness": 1e6, "restitution": 0.5, "damping": 3.0},
     "absorbers[0].stops.damping", "unknown field"),
    ({"angles_deg": [-10, 10], "stifness": 1e6}, "absorbers[0].stops.stifness", "unknown field; did you mean 'stiffness'"),
])
def test_bad_fields_are_named(table, field, words):
    with pytest.raises(ModelError) as info:
        _read(table)
    assert info.value.field == field
    assert words in str(info.value)
    assert str(info.value).startswith(f"m.toml: {field}: ")


def test_constructor_checks_in_the_files_words():
    with pytest.raises(ModelError, match="lower < 0 < upper") as info:
        EndStops(0.1, 0.5, RADIUS, PAPER)
    assert info.value.field == "angles_deg"
    with pytest.raises(ModelError) as info:
        EndStops(-0.1, 0.5, -1.0, PAPER)
    assert info.value.field == "contact_radius"
    with pytest.raises(ModelError) as info:
        EndStops(-0.1, 0.5, RADIUS, PAPER, law="steel")
    assert info.value.field == "law"
