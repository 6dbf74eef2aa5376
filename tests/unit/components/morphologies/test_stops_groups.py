"""End stops on the point-mass and trapezoidal groups: the ``[absorbers.stops]`` table, what a
group with stops tells the rest of the package (swing_stops, swing_limit, max_step,
contact_model), what its tree gets (and a group without stops does not), errors naming the
field, and the trapezoidal body's first mass moment against a direct computation from the
four-bar geometry (tests/reference/four_bar.py). No Exudyn.
"""
from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.components.morphologies.base import AbsorberGroup
from cpva_mbs.contact.normal import ContactParameters
from cpva_mbs.contact.stops import SIGNALS, contact_step
from cpva_mbs.core.errors import ModelError
from cpva_mbs.modelfile.loader import model_to_toml
from cpva_mbs.run.assembly import build_tree
from tests.reference.four_bar import FourBar

PM = {"morphology": "point_mass", "count": 2, "mass": 1.435, "pivot_radius": 0.03621, "length": 0.03621}
T = {"morphology": "trapezoidal", "count": 2, "chord_angle_deg": 40.0, "link_angle_deg": 10.0, "mass_offset": 0.02503,
     "link_length": 0.02541, "chord_distance": 0.07243, "mass": 1.435, "inertia": 8.7215e-05}


def _model(*groups: dict):
    return cm.model_from_dict({"meta": {"title": "stops"}, "rotor": {"type": "rigid", "inertia": 0.06,
                                                                     "speed_rpm": 875.0},
                               "absorbers": list(groups), "simulation": {"end_time": 1.0}}, source="m.toml")


def _error(*groups: dict) -> ModelError:
    with pytest.raises(ModelError) as info:
        _model(*groups)
    return info.value


def test_point_mass_stops_read_written_and_told():
    model = _model({**PM, "stops": {"angles_deg": [-40, 30], "contact_radius": 0.03}})
    group = model.absorbers[0]
    assert group.swing_stops() == (math.radians(-40), math.radians(30))
    assert group.swing_limit() == math.radians(30)  # the nearer stop
    assert group.contact_model == "stops"
    assert group.stops.contact == ContactParameters.paper()  # the roller end caps' steel law
    # the step resolves a strike of the pendulum's m rho^2 about its pivot
    assert group.max_step(91.6) == contact_step(1.435 * 0.03621**2, group.stops)
    # the table round-trips through the group's table and through the model's TOML text
    assert _model({**group.to_dict()}).absorbers[0] == group
    assert cm.model_from_dict(tomllib.loads(model_to_toml(model))).absorbers[0] == group


def test_without_stops_nothing_changes():
    plain = _model(dict(PM), dict(T))
    for group in plain.absorbers:
        assert "stops" not in group.to_dict()
        assert group.swing_stops() is None and group.contact_model is None and group.max_step(91.6) is None
    assert plain.absorbers[0].swing_limit() is None
    assert plain.absorbers[1].swing_limit() == min(-plain.absorbers[1].swing_range()[0], plain.absorbers[1].swing_range()[1])
    assert AbsorberGroup.swing_stops(plain.absorbers[0]) is None  # the base's default
    tree = build_tree(plain)
    assert not [k for k in tree.diagnostics if ".stop." in k] and not tree.checks
    stopped = build_tree(_model({**PM, "stops": {"angles_deg": [-40, 40]}}, {**T, "stops": {}}))
    # exactly one force kernel and one check per simulated pendulum more (two PM, one T representative)
    assert len(stopped.forces) == len(tree.forces) + 3 and len(stopped.checks) == 3
    names = {f"point_mass[0].{k}.stop.{s}" for k in range(2) for s in SIGNALS} | {f"trapezoidal[1].0.stop.{s}"
                                                                                  for s in SIGNALS}
    assert names == {k for k in stopped.diagnostics if ".stop." in k}


def test_trapezoidal_default_stops_and_limits():
    group = _model({**T, "stops": {}}).absorbers[0]
    lo, hi = group.swing_range()
    assert group.swing_stops() == pytest.approx((0.95 * lo, 0.95 * hi), rel=1e-15)
    assert group.swing_limit() == pytest.approx(min(-0.95 * lo, 0.95 * hi), rel=1e-15)
    assert group.stops.contact_radius == T["link_length"]
    c = group.inertia_polynomials()
    assert group.max_step(91.6) == contact_step(min(c.values(0.95 * lo)[2], c.values(0.95 * hi)[2]), group.stops)
    assert _model({**T, "stops": group.stops.to_dict()}).absorbers[0] == group


@pytest.mark.parametrize("group, field, words", [
    ({**PM, "stops": {}}, "absorbers[0].stops.angles_deg",
     "missing required field: give the stops as [lower, upper] swing angles in deg (a point-mass pendulum has no "
     "swing limit of its own)"),
    ({**PM, "stops": {"angles_deg": [-190, 40]}}, "absorbers[0].stops.angles_deg",
     "expected stops within (-180, 180) deg"),
    ({**PM, "stops": {"angles_deg": [-40, 190]}}, "absorbers[0].stops.angles_deg",
     "expected stops within (-180, 180) deg"),
    ({**PM, "initial_swing": 0.6, "stops": {"angles_deg": [-30, 30]}}, "absorbers[0].initial_swing",
     "expected a swing between the stops"),
    ({**PM, "stops": [1, 2]}, "absorbers[0].stops", "expected a table [absorbers[0].stops]"),
    ({**T, "stops": {"angles_deg": [-10, 30]}}, "absorbers[0].stops.angles_deg",
     "expected stops inside the four-bar's usable range"),
    ({**T, "initial_swing": -0.2, "stops": {"angles_deg": [-10, 10]}}, "absorbers[0].initial_swing",
     "expected a swing between the stops"),
    ({**T, "stops": {"law": "elastomer", "stiffness": 1e6}}, "absorbers[0].stops.restitution",
     "missing required field"),
])
def test_bad_stops_name_the_field(group, field, words):
    error = _error(group)
    assert error.field == field
    assert words in str(error)
    assert str(error).startswith(f"m.toml: {field}: ")


@pytest.mark.parametrize("each, count, offset_deg, link_mass", [(True, 3, 30.0, 0.05), (False, 2, 15.0, 0.0)])
def test_trapezoidal_first_moment_matches_the_four_bar(each, count, offset_deg, link_mass):
    group = _model({**T, "count": count, "simulate_each": each, "angle_offset_deg": offset_deg,
                    "link_mass": link_mass}).absorbers[0]
    tree = build_tree(_model({**T, "count": count, "simulate_each": each, "angle_offset_deg": offset_deg,
                              "link_mass": link_mass}))
    bar = FourBar.from_fields(math.radians(40.0), math.radians(10.0), T["mass_offset"], T["link_length"],
                              T["chord_distance"])
    lo, hi = group.swing_range()
    beta = np.linspace(lo, hi, 41)
    p = bar.pose(beta)
    # m_G G + m_l (midpoints of A0A and B0B), in the pendulum's own frame (radial line +y)
    local = T["mass"] * p["G"] + link_mass * 0.5 * ((bar.A0 + p["A"]) + (bar.B0 + p["B"]))
    assert len(tree.bodies) == (count if each else 1)
    for k, body in enumerate(tree.bodies):
        angle = math.radians(offset_deg) + 2.0 * math.pi * k / count
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        scale = 1.0 if each else count  # a representative: all its pendula at the first one's place
        want = scale * local @ rot.T
        sx, sy = body.first_moment.values(None, beta)
        # the fit's tolerance 1e-10 of the largest |S|, and the reference's loop closure (exact)
        np.testing.assert_allclose(np.stack([sx, sy], -1), want, rtol=0, atol=1e-9 * np.abs(want).max())
        dsx, dsy = body.first_moment.derivatives(None, beta[1:-1])
        h = beta[1] - beta[0]
        np.testing.assert_allclose(np.stack([dsx, dsy], -1), (want[2:] - want[:-2]) / (2 * h), rtol=0,
                                   atol=1e-3 * np.abs(want).max())  # central differences, O(h^2) ~ 7e-4
