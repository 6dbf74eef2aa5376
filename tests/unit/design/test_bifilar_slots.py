"""bifilar_slots: the two slots of a bifilar roller pendulum whose rollers' mid-point follows one
centre path, checked against translated circles (exact), an independent nearest-point search,
mirror symmetry, and bad input."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from cpva_mbs.design.slots import (CircularPath, DenmanPath, bifilar_slots, slot_separation,
                                   synthesize_slot, translated_path)

R0, RHO0, H, R, C = 0.08, 0.04, 0.03, 0.005, 2e-5  # m: vertex radius, rho0, half spacing, roller, clearance
TRAVEL = 0.02  # m of arc length


def _denman(lam: float) -> DenmanPath:
    return DenmanPath(RHO0, lam, 1.1 * TRAVEL, vertex_radius=R0)


def test_circle_slots_equal_translated_circular_paths():
    # A circle of radius rho0 about (0, R0 - rho0), parametrised by the polar angle: slot A
    # follows the circle about (-H, R0 - rho0) (e_t = (-1, 0), the vertex tangent), B about (+H, ...)
    span = TRAVEL / RHO0
    circle = CircularPath((0.0, R0 - RHO0), RHO0, math.pi / 2, (-1.1 * span, 1.1 * span))
    a, b = bifilar_slots(circle, H, R, C, -span, span)
    for slot, cx in ((a, -H), (b, H)):
        ref = synthesize_slot(CircularPath((cx, R0 - RHO0), RHO0, math.pi / 2, (-1.1 * span, 1.1 * span)),
                              R, C, -span, span)
        # same formulas on translated inputs: equal to rounding of 0.1 m coordinates (~1e-17 m)
        for edge in ("outer_edge", "inner_edge", "cap_min", "cap_max"):
            err = np.max(np.abs(getattr(slot, edge) - getattr(ref, edge)))
            assert err < 1e-15, f"{slot.name} {edge} differs from the translated circle's slot by {err:g} m"
    assert (a.name, b.name) == ("slot A", "slot B"), f"names {a.name!r}, {b.name!r}"


@pytest.mark.parametrize("lam", [0.0, 0.7, 1.0])
def test_outer_edge_is_roller_radius_from_the_roller_centre_path(lam):
    path = _denman(lam)
    a, b = bifilar_slots(path, H, R, C, -TRAVEL, TRAVEL)
    for slot, sign in ((a, 1.0), (b, -1.0)):
        shift = sign * H * np.array([-1.0, 0.0])
        for q in slot.outer_edge[5:-5:20]:  # interior points: the nearest path point is inside
            res = minimize_scalar(lambda s: float(np.sum((path.point(s) + shift - q) ** 2)),
                                  bounds=(-1.1 * TRAVEL, 1.1 * TRAVEL), method="bounded",
                                  options={"xatol": 1e-12})
            dist = math.sqrt(res.fun)
            # bounded Brent to 1e-12 m in s; the distance is stationary there: error << 1e-10 m
            assert dist == pytest.approx(R, abs=1e-10), f"{slot.name} outer edge {dist:.12g} m from its path"
            # and on the outer (away from the axis) side: farther from the axis than the path point
            assert np.hypot(*q) > np.hypot(*(path.point(res.x) + shift)), f"{slot.name} edge on the inner side"
        for q in slot.inner_edge[5:-5:40]:
            res = minimize_scalar(lambda s: float(np.sum((path.point(s) + shift - q) ** 2)),
                                  bounds=(-1.1 * TRAVEL, 1.1 * TRAVEL), method="bounded",
                                  options={"xatol": 1e-12})
            assert math.sqrt(res.fun) == pytest.approx(R + C, abs=1e-10), f"{slot.name} inner edge distance"


def test_slots_are_mirror_images_for_a_symmetric_path():
    a, b = bifilar_slots(_denman(0.7), H, R, C, -TRAVEL, TRAVEL)
    mirrored = b.outline() * np.array([-1.0, 1.0])
    # mirror of B's polygon has the same vertex set as A's (ordering reversed by the reflection)
    d = np.min(np.hypot(*(a.outline()[:, None, :] - mirrored[None, :, :]).transpose(2, 0, 1)), axis=1)
    # the path is symmetric to rounding: x(-s) = -x(s) in closed form (~1e-17 m)
    assert np.max(d) < 1e-14, f"slot A is not the mirror image of slot B (max {np.max(d):g} m)"
    assert a.signed_area() == pytest.approx(b.signed_area(), rel=1e-12), "mirror slots have equal areas"


def test_translated_path_keeps_derivatives_and_load_side():
    path = _denman(0.7)
    moved = translated_path(path, (0.01, -0.02))
    s = np.linspace(-TRAVEL, TRAVEL, 7)
    assert np.allclose(moved.point(s) - path.point(s), [0.01, -0.02], atol=1e-17), "shift"
    assert np.array_equal(moved.curvature(s), path.curvature(s)), "curvature of a translate"
    assert np.array_equal(moved.normal(s), path.normal(s)), "load-bearing normal of a translate"


def test_overlap_is_reported_and_separation_measured():
    path = _denman(0.7)
    with pytest.raises(ValueError, match="half_spacing"):
        bifilar_slots(path, 0.012, R, C, -TRAVEL, TRAVEL)
    a, b = bifilar_slots(path, 0.012, R, C, -TRAVEL, TRAVEL, allow_overlap=True)
    assert slot_separation(a, b) < 0.0, "overlapping slots have a negative separation"
    # short slots about the vertex: the nearest mid-line points are the inner ends, A's at s = -e
    # and B's at s = +e, at equal height; the path points are 2H - 2e apart in x (to e^3/rho0^2
    # ~ 1e-18 m) and the mid-line, c/2 inward along the normal tilted by e/rho0, adds c e/rho0
    e = 1e-6
    a, b = bifilar_slots(path, H, R, C, -e, e)
    expected = 2 * H - 2 * e + C * e / RHO0 - 2 * (R + C / 2)
    assert slot_separation(a, b) == pytest.approx(expected, abs=1e-13), "gap at the vertex"


@pytest.mark.parametrize("kwargs, word", [
    ({"half_spacing": 0.0}, "half_spacing"),
    ({"half_spacing": -0.01}, "half_spacing"),
    ({"clearance": R}, "clearance"),
    ({"clearance": -1e-6}, "clearance"),
    ({"roller_radius": 0.0}, "roller_radius"),
    ({"half_spacing": float("nan")}, "half_spacing"),
])
def test_bad_input_names_the_argument(kwargs, word):
    args = {"half_spacing": H, "roller_radius": R, "clearance": C}
    args.update(kwargs)
    with pytest.raises(ValueError, match=word):
        bifilar_slots(_denman(0.7), args["half_spacing"], args["roller_radius"], args["clearance"],
                      -TRAVEL, TRAVEL)


@pytest.mark.parametrize("spacing_deg", [30.0, 45.0, 10.0])
def test_neighbour_separation_of_arc_slots_on_the_rotor_circle(spacing_deg):
    """A slot whose roller-centre path is an arc of the circle R about the rotor axis (the
    pendulum frame's origin), 20 deg long, and its neighbour turned by the pendula's spacing.
    The slot is the tube of radius r + c/2 about its mid-line, the path moved c/2 toward the
    inner edge (radius R - c/2). Apart, the nearest points are the facing ends of the
    mid-lines, a chord 2 (R - c/2) sin((spacing - 20 deg)/2) apart, less both tubes' radii;
    overlapping (spacing below the arc), the mid-lines meet and the gap is minus both radii."""
    from cpva_mbs.design.slots import neighbour_separation, synthesize_slot

    radius, r, c = 0.09, 0.005, 2e-5
    half = math.radians(10.0)
    path = CircularPath((0.0, 0.0), radius, math.pi / 2, (-half - 0.1, half + 0.1))
    slot = synthesize_slot(path, r, c, -half, half, name="arc")
    spacing = math.radians(spacing_deg)
    tubes = 2.0 * slot.cap_radius
    expected = (2.0 * (radius - 0.5 * c) * math.sin((spacing - 2.0 * half) / 2.0) - tubes if spacing > 2.0 * half
                else -tubes)
    assert neighbour_separation([slot], spacing) == pytest.approx(expected, abs=1e-12)
