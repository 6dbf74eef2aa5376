"""Each morphology draws itself true to its model: the shapes of ``mechanism_shapes`` (m, rotor
frame) against the geometry written here from the model files and docs/theory.md's
conventions (four-bar §3: A0, B0 = (-+a, r), a = r tan(Psi/2), link A along pi/2 - alpha + beta;
the point mass §2; Denman's family rho^2 = rho0^2 - lambda^2 s^2 integrated here by quadrature),
not from the drawing code."""
from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from scipy.integrate import quad

import cpva_mbs as cm
from cpva_mbs.mechanics.shapes import Shape, circle, plate, polygon
from tests.conftest import MODELS


def _file(name: str) -> tuple[cm.Model, dict]:
    path = MODELS / name
    return cm.load_model(path), tomllib.loads(path.read_text())["absorbers"][0]


def _rot(angle: float, v) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    v = np.asarray(v, float)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _by(shapes, role: str, kind: str | None = None) -> list[Shape]:
    return [s for s in shapes if s.role == role and (kind is None or s.kind == kind)]


def _angle(table: dict, k: int) -> float:
    """Pendulum k's angular position (docs/theory.md §1): offset + 2 pi k / count."""
    return math.radians(table.get("angle_offset_deg", 0.0)) + 2.0 * math.pi * k / table["count"]


def _four_bar(table: dict, beta: float, k: int):
    """A0, B0 and joint A of pendulum k at swing beta, rotor frame (m), from the file's fields."""
    r, lk = table["chord_distance"], table["link_length"]
    a = r * math.tan(0.5 * math.radians(table["chord_angle_deg"]))
    phi_a = 0.5 * math.pi - math.radians(table["link_angle_deg"]) + beta
    a0, b0 = np.array([-a, r]), np.array([a, r])
    joint_a = a0 + lk * np.array([math.cos(phi_a), math.sin(phi_a)])
    ang = _angle(table, k)
    return _rot(ang, a0), _rot(ang, b0), _rot(ang, joint_a)


def test_point_mass_bob_is_at_pivot_plus_length_at_the_swing():
    model, table = _file("cirelli_morphologies/pm_order1.toml")
    group = model.absorbers[0]
    r = table["pivot_radius"]
    rho = table["length"] if "length" in table else r / table["tuning_order"] ** 2  # rho = r'/n^2
    for k, swing in ((0, 0.0), (1, 0.7), (1, -1.2)):
        shapes = group.mechanism_shapes(swing, k, "point_mass[0]")
        ang = _angle(table, k)
        pivot = _rot(ang, (0.0, r))
        bob = pivot + rho * np.array([-math.sin(ang + swing), math.cos(ang + swing)])
        (body,) = _by(shapes, "body", "circle")
        (rod,) = _by(shapes, "link")
        assert np.allclose(body.centre, bob, atol=1e-15, rtol=0)
        assert np.allclose(rod.points, [pivot, bob], atol=1e-15, rtol=0)
        assert any(np.allclose(s.centre, pivot, atol=1e-15) for s in _by(shapes, "pivot"))


@pytest.mark.parametrize("name", ["cirelli_morphologies/t_conv_order1.toml", "cirelli_morphologies/t_dive_order1.toml"])
def test_trapezoidal_links_and_pivots_are_the_designs(name):
    model, table = _file(name)
    group = model.absorbers[0]
    lk, d = table["link_length"], table["mass_offset"]
    a = table["chord_distance"] * math.tan(0.5 * math.radians(table["chord_angle_deg"]))
    coupler = 2 * a - 2 * lk * math.sin(math.radians(table["link_angle_deg"]))  # |AB| of the trapezoid
    for k, beta in ((0, 0.0), (1, 0.21), (1, -0.3)):
        shapes = group.mechanism_shapes(beta, k, "trapezoidal[0]")
        a0, b0, joint_a = _four_bar(table, beta, k)
        link_a, link_b = _by(shapes, "link")
        assert np.allclose(link_a.points, [a0, joint_a], atol=1e-12, rtol=0)  # pivot A0 and the pose of A at beta
        assert np.allclose(link_b.points[0], b0, atol=1e-15, rtol=0)
        assert np.hypot(*(link_b.points[1] - b0)) == pytest.approx(lk, abs=1e-12)  # the loop closes
        ja, jb = link_a.points[1], link_b.points[1]
        assert np.hypot(*(jb - ja)) == pytest.approx(coupler, abs=1e-12)
        (body,) = _by(shapes, "body")
        assert np.allclose(body.points[:2], [ja, jb], atol=1e-15)  # the plate rides on the joints
        g = body.points.mean(axis=0)  # the rectangle's centroid: the centre of mass
        m = 0.5 * (ja + jb)
        assert np.hypot(*(g - m)) == pytest.approx(abs(d), abs=1e-12)
        assert abs(np.dot(g - m, jb - ja)) < 1e-15
        assert np.dot(g - m, m) < 0  # d measured toward the axis
        assert {tuple(np.round(s.centre, 12)) for s in _by(shapes, "pivot")} >= {tuple(np.round(a0, 12)),
                                                                                   tuple(np.round(b0, 12))}


def test_trapezoidal_beyond_a_toggle_is_refused():
    group = _file("cirelli_morphologies/t_conv_order1.toml")[0].absorbers[0]
    for beta in (3.0, 0.72):  # beyond the loop's closure; past the first toggle (0.7148 rad) on the mirrored branch
        with pytest.raises(ValueError, match=r"swing: expected beta within the four-bar's range \[-1.07645, 0.714833\]"):
            group.mechanism_shapes(beta, 0, "trapezoidal[0]")


@pytest.mark.parametrize("name", ["cirelli_morphologies/cs_conv_order1.toml", "cirelli_morphologies/cs_dive_order2.toml"])
def test_roller_slot_rollers_sit_on_the_slot_centre_paths_and_the_slot_is_the_designs(name):
    model, table = _file(name)
    group = model.absorbers[0]
    lk, r = table["link_length"], table["roller_radius"]
    clearance = table.get("slot_clearance", 2e-5)
    travel = table.get("max_swing", 0.3)
    for k, beta in ((0, 0.0), (3 % table["count"], 0.17), (1, -0.29)):
        shapes = group.mechanism_shapes(beta, k, "roller_slot[0]")
        a0, b0, joint_a = _four_bar(table, beta, k)
        roller_a, roller_b = _by(shapes, "roller")
        assert (roller_a.tag, roller_b.tag) == (f"roller_slot[0].{k}.A", f"roller_slot[0].{k}.B")
        assert roller_a.radius == roller_b.radius == r
        assert np.hypot(*(roller_a.centre - joint_a)) < 1e-9  # on slot A's centre path, at link A's angle beta
        assert abs(np.hypot(*(roller_b.centre - b0)) - lk) < 1e-9  # on slot B's centre path
        slot_a, slot_b = _by(shapes, "slot")
        for slot, centre in ((slot_a, a0), (slot_b, b0)):
            dist = np.hypot(*(slot.points - centre).T)
            # outer edge l' + r, inner edge l' - r - clearance (caps in between)
            assert dist.max() == pytest.approx(lk + r, abs=1e-12)
            assert dist.min() == pytest.approx(lk - r - clearance, abs=1e-12)
        # slot A's stops: semicircles of radius r + c/2 on the mid-line at link A's end angles +-travel
        stops = [s for s in _by(shapes, "stop") if s.tag == "slot A"]
        ends = []
        for sign in (-1.0, 1.0):
            e = _four_bar(table, sign * travel, k)[2] - a0
            ends.append(a0 + (lk - 0.5 * clearance) * e / lk)
        for stop in stops:
            dists = [np.abs(np.hypot(*(stop.points - end).T) - (r + 0.5 * clearance)).max() for end in ends]
            assert min(dists) < 1e-12
        assert len(stops) == 2


def test_roller_slot_beyond_its_four_bar_is_refused():
    group = _file("cirelli_morphologies/cs_conv_order1.toml")[0].absorbers[0]
    with pytest.raises(ValueError, match="swing: expected a link rotation within the four-bar's range"):
        group.mechanism_shapes(2.0, 0, "roller_slot[0]")


def test_roller_slot_at_its_slot_end_touches_the_cap():
    model, table = _file("cirelli_morphologies/cs_conv_order1.toml")
    group = model.absorbers[0]
    lim = group.swing_limit()
    shapes = group.mechanism_shapes(lim, 0, "roller_slot[0]")
    (roller,) = [s for s in _by(shapes, "roller") if s.tag.endswith(".A")]
    cap = [s for s in _by(shapes, "stop") if s.tag == "slot A"]
    # at the end of the travel the roller touches its cap (the cap meets the outer edge there):
    # nearest cap point r from its centre; short of the end it would be farther, beyond it nearer
    gaps = [np.hypot(*(s.points - roller.centre).T).min() for s in cap]
    assert min(gaps) == pytest.approx(table["roller_radius"], abs=1e-9)
    inside = [s for s in _by(group.mechanism_shapes(0.9 * lim, 0, "roller_slot[0]"), "roller") if s.tag.endswith(".A")]
    assert min(np.hypot(*(s.points - inside[0].centre).T).min() for s in cap) > table["roller_radius"] + 3e-5


def _denman_point(s: float, rho0: float, lam: float, vertex_radius: float) -> np.ndarray:
    """Point at arc length s of rho^2 = rho0^2 - lam^2 s^2 from the vertex (0, R0), tangent -x
    (counter-clockwise about the axis), curving toward the axis: the tangent's turn is the
    integral of the curvature 1/rho."""
    def turn(u):
        return math.asin(lam * u / rho0) / lam if lam > 0 else u / rho0

    x = quad(lambda u: math.cos(turn(u)), 0.0, s, epsabs=1e-15, epsrel=1e-13)[0]
    y = quad(lambda u: math.sin(turn(u)), 0.0, s, epsabs=1e-15, epsrel=1e-13)[0]
    return np.array([-x, vertex_radius - y])


@pytest.mark.parametrize("name", ["robust_design/rp_tautochrone_order1.toml", "robust_design/rp_circle_order1.toml"])
def test_roller_path_rollers_ride_the_denman_path_and_the_body_translates(name):
    model, table = _file(name)
    group = model.absorbers[0]
    h, d, r = table["half_spacing"], table.get("mass_offset", 0.0), table["roller_radius"]
    for k, s in ((0, 0.0), (2, 0.021), (5, -0.03)):
        shapes = group.mechanism_shapes(s, k, "roller_path[0]")
        ang = _angle(table, k)
        roller_a, roller_b = _by(shapes, "roller")
        assert roller_a.radius == r and roller_a.tag == f"roller_path[0].{k}.A"
        a, b = _rot(-ang, roller_a.centre), _rot(-ang, roller_b.centre)  # back to the pendulum's own frame
        mid = _denman_point(s, table["rho0"], group.lambda_value, group.vertex_radius_value)
        assert np.allclose(0.5 * (a + b), mid, atol=1e-9, rtol=0)
        assert np.allclose(a - b, (-2.0 * h, 0.0), atol=1e-12, rtol=0)  # A = p + h e_t, e_t = -x: no rotation
        (body,) = _by(shapes, "body")
        g = _rot(-ang, body.points.mean(axis=0))
        assert np.allclose(g, mid - (0.0, d), atol=1e-9, rtol=0)
    with pytest.raises(ValueError, match="swing: expected an arc length within"):
        group.mechanism_shapes(2.0 * table["max_travel"], 0, "roller_path[0]")


def test_the_default_draws_the_equivalent_point_mass():
    """A morphology without its own drawing gets the interface's: the equivalent point mass."""
    from cpva_mbs.components.morphologies.base import AbsorberGroup

    group = _file("cirelli_morphologies/t_conv_order1.toml")[0].absorbers[0]
    shapes = AbsorberGroup.mechanism_shapes(group, 0.2, 1, "trapezoidal[0]")
    d = group.design()
    ang = _angle({"count": group.count}, 1)
    (body,) = _by(shapes, "body")
    pivot = _rot(ang, (0.0, d.equivalent_pivot_radius))
    assert np.allclose(body.centre, pivot + d.equivalent_length * _rot(ang + 0.2, (0.0, 1.0)), atol=1e-15)


@pytest.mark.parametrize("pendulum, swing, message", [(2, 0.0, "pendulum: expected an index 0 .. 1"),
                                                      (-1, 0.0, "pendulum: expected an index"),
                                                      ("0", 0.0, "pendulum: expected an index"),
                                                      (0, math.nan, "swing: expected a finite number"),
                                                      (0, "x", "swing: expected a number")])
def test_bad_pose_arguments_are_named(pendulum, swing, message):
    group = _file("cirelli_morphologies/pm_order1.toml")[0].absorbers[0]
    with pytest.raises(ValueError, match=message):
        group.mechanism_shapes(swing, pendulum, "point_mass[0]")


def test_rotors_draw_their_outline_and_the_dmf_its_halves():
    rigid = cm.load_model(MODELS / "cirelli_morphologies/pm_order1.toml").rotor
    shapes = rigid.mechanism_shapes(0.1)
    (outline,) = [s for s in shapes if s.role == "rotor" and s.kind == "circle"]
    assert outline.radius == 0.1 and np.allclose(outline.centre, 0.0)
    assert [s.role for s in rigid.mechanism_shapes()] == ["pivot"]  # no radius: the axis alone
    with pytest.raises(ValueError, match="outer_radius: expected a rotor radius > 0 m"):
        rigid.mechanism_shapes(-1.0)
    for name in ("mall_dmf_cpva/seed_dmf_cpva.toml", "zeng_dmf_startup/startup_cpva.toml"):
        rotor = cm.load_model(MODELS / name).rotor
        shapes = rotor.mechanism_shapes(0.2)
        rings = sorted(s.radius for s in shapes if s.role == "flywheel" and s.kind == "circle")
        assert len(rings) == 2 and 0.2 < rings[0] < rings[1]  # the primary ring around the secondary
        assert [s.radius for s in shapes if s.role == "rotor" and s.kind == "circle"] == [0.2]
        springs = [s for s in shapes if s.tag == "arc spring"]
        assert len(springs) == 2
        for spring in springs:
            radius = np.hypot(*spring.points.T)
            assert rings[0] <= radius.min() and radius.max() <= rings[1]


def test_shape_checks_its_fields():
    with pytest.raises(ValueError, match="Shape.kind: expected one of polyline, polygon, circle"):
        Shape("spline", [[0, 0], [1, 1]], "path")
    with pytest.raises(ValueError, match="Shape.role: expected one of"):
        Shape("polyline", [[0, 0], [1, 1]], "wheel")
    with pytest.raises(ValueError, match="a circle needs exactly 1"):
        Shape("circle", [[0, 0], [1, 1]], "roller", radius=1.0)
    with pytest.raises(ValueError, match="Shape.radius: expected a circle radius > 0 m"):
        circle((0, 0), 0.0, "roller")
    with pytest.raises(ValueError, match="finite coordinates"):
        polygon([[0, 0], [1, math.inf], [0, 1]], "slot")
    turned = circle((1.0, 0.0), 0.5, "roller").rotated(0.5 * math.pi)
    assert np.allclose(turned.centre, (0.0, 1.0), atol=1e-16) and turned.radius == 0.5
    flat = plate((-1.0, 0.0), (1.0, 0.0), (0.0, 0.0))  # G on the joint line: a plate centred on it
    assert np.allclose(flat.points.mean(axis=0), 0.0, atol=1e-16)
