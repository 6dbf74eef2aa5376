"""The roller groups' ``swing_stops()``: their slot ends on their own swing coordinate (rad of
link rotation for roller_slot, m of arc length for roller_path), checked against the model
file's fields, the four-bar's toggle limits (:func:`cpva_mbs.design.trapezoidal.swing_limits`)
and the arc length of the roller_path slot's edge at the end caps' angles. No Exudyn.
"""
from __future__ import annotations

import tomllib

import pytest

import cpva_mbs as cm
from cpva_mbs.design.trapezoidal import swing_limits
from tests.helpers.group_models import SHIPPED


def _group(morphology: str, **fields):
    """The first group of the shipped model of ``morphology``, its table's ``fields`` replaced."""
    path = SHIPPED[morphology]
    data = tomllib.loads(path.read_text())
    data["absorbers"][0].update(fields)
    return cm.model_from_dict(data, source=str(path)).absorbers[0]


def test_roller_slot_stops_are_its_slot_ends_in_rad():
    group = _group("roller_slot")
    assert group.swing_unit == "rad"
    assert group.swing_stops() == (-group.DEFAULT_MAX_SWING, group.DEFAULT_MAX_SWING)  # no max_swing in the file
    assert _group("roller_slot", max_swing=0.2).swing_stops() == (-0.2, 0.2)


def test_roller_slot_stops_within_the_four_bar_s_toggle_limits():
    group = _group("roller_slot", max_swing=1.5)
    lo, hi = swing_limits(group.geometry)  # the four-bar's toggle poses, rad
    assert group.swing_stops() == pytest.approx((0.8 * lo, 0.8 * hi), rel=1e-15)
    stop_lo, stop_hi = group.swing_stops()
    assert stop_lo != -stop_hi  # the convergent four-bar's range is not symmetric
    assert group.swing_limit() == min(-stop_lo, stop_hi)  # the nearer slot end


def test_roller_path_stops_are_its_slot_ends_in_m_of_arc_length():
    group = _group("roller_path")
    travel = tomllib.loads(SHIPPED["roller_path"].read_text())["absorbers"][0]["max_travel"]
    assert group.swing_unit == "m"
    assert group.swing_stops() == (-travel, travel)
    # the end caps sit where the slot edge's arc length from the vertex is -+max_travel
    edge = group.polar_edge()
    ends = [float(edge.arc_length_at(phi)) for phi in group.travel_angles()]
    assert ends == pytest.approx(list(group.swing_stops()), abs=1e-12)
    shorter = _group("roller_path", max_travel=0.02)
    assert shorter.swing_stops() == (-0.02, 0.02) and shorter.swing_limit() == 0.02



def test_the_rattle_swing_figure_draws_the_slot_ends():
    """:func:`cpva_mbs.plots.rattle.swing_stops` takes the roller groups' slot ends for every
    pendulum of the group, each in its group's swing unit."""
    from types import SimpleNamespace

    from cpva_mbs.plots.rattle import swing_stops
    from tests.helpers.group_models import group_model

    model = group_model("roller_slot", "roller_path")
    slot, path = model.absorbers
    drawn = swing_stops(SimpleNamespace(result=SimpleNamespace(model=model)))
    travel = tomllib.loads(SHIPPED["roller_path"].read_text())["absorbers"][0]["max_travel"]
    want = {**{f"roller_slot[0].{k}": (-slot.DEFAULT_MAX_SWING, slot.DEFAULT_MAX_SWING) for k in range(slot.count)},
            **{f"roller_path[1].{k}": (-travel, travel) for k in range(path.count)}}
    assert drawn == want
