"""The curved-slot contact geometry (cpva_mbs.contact.curved_slot) against independent
references: the circle (the roller-slot model's formulas), an off-centre ellipse (brute-force
nearest-point distance, quadrature arc length), a Denman path (its closed form) and the virtual
power of a contact force computed with vectors."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

from cpva_mbs.contact.curved_slot import (
    cap_penetration,
    edge_generalised_forces,
    edge_kinematics,
    fit_polar_edge,
)
from cpva_mbs.design.slots.denman import DenmanPath
from cpva_mbs.core.xmath import NUMPY as xm

A_ELL, B_ELL = 0.05, 0.03          # m, ellipse semi-axes (curvature 12 to 25 1/m on the arc used)
U_LO, U_HI = 0.5 * math.pi - 0.8, 0.5 * math.pi + 0.8
CENTRE = np.array([0.004, -0.002])  # off-centre: R(phi) has no parity


def _ellipse(u):
    u = np.asarray(u, float)
    return np.stack([A_ELL * np.cos(u), B_ELL * np.sin(u)], axis=-1)


def _ellipse_d(u):
    u = np.asarray(u, float)
    return np.stack([-A_ELL * np.sin(u), B_ELL * np.cos(u)], axis=-1)


@pytest.fixture(scope="module")
def ellipse_edge():
    # polar axis +y; phi (counter-clockwise) increases with u on the upper arc; S = 0 at u = pi/2
    return fit_polar_edge(_ellipse, _ellipse_d, U_LO, U_HI, CENTRE, (0.0, 1.0), u_ref=0.5 * math.pi)


def _frame(phi):
    """e_rho, e_phi of the polar frame with phi = 0 along +y (counter-clockwise)."""
    return np.array([-math.sin(phi), math.cos(phi)]), np.array([-math.cos(phi), -math.sin(phi)])


def _ray_parameter(phi: float) -> float:
    """Ellipse parameter where the ray from CENTRE at polar angle phi meets the curve."""
    e_rho, _ = _frame(phi)
    from scipy.optimize import brentq

    def cross(u):
        v = _ellipse(u) - CENTRE
        return float(e_rho[0] * v[1] - e_rho[1] * v[0])

    return brentq(cross, U_LO - 0.1, U_HI + 0.1, xtol=1e-15)


def test_circle_reduces_to_the_roller_slot_formulas():
    """A circle of radius l' about its centre: R = l', S = l' phi, g = 0, 1/N = 1 (fit to
    1e-12 m); the kernels give roller_slot's pen = rho - l', slip = rho phi_t + r omega,
    Q = (-F_n, (rho + r) F_t, r F_t) outside and (F_n, (rho - r) F_t, -r F_t) inside, exactly."""
    lk, r = 0.025, 0.005
    edge = fit_polar_edge(lambda u: lk * np.stack([np.cos(u), np.sin(u)], -1),
                          lambda u: lk * np.stack([-np.sin(u), np.cos(u)], -1), -1.0, 1.0, (0.0, 0.0), (1.0, 0.0))
    phi = np.linspace(-0.99, 0.99, 37)
    np.testing.assert_allclose(edge.radius_at(phi), lk, atol=1e-12, err_msg="R of a circle")
    np.testing.assert_allclose(edge.arc_length_at(phi), lk * phi, atol=1e-12, err_msg="S of a circle")
    np.testing.assert_allclose(edge.ratio_at(phi), 0.0, atol=1e-10, err_msg="g of a circle")
    rho, rho_t, phi_t, omega = lk + 1.3e-6, 2e-4, 3.1, -15.0
    pen, rate, slip, g, w = edge_kinematics(xm, rho, rho_t, phi_t, omega, lk, 0.0, r)
    assert (pen, rate, slip, g, w) == pytest.approx((rho - lk, rho_t, rho * phi_t + r * omega, 0.0, 1.0),
                                                    rel=1e-15, abs=1e-18), "outer kernel on a circle"
    inner = edge_kinematics(xm, rho, rho_t, phi_t, omega, lk, 0.0, r, -1.0)
    assert inner[:3] == pytest.approx((lk - rho, -rho_t, rho * phi_t - r * omega), rel=1e-15), "inner kernel"
    fn, ft = 120.0, -7.0
    assert edge_generalised_forces(rho, 0.0, 1.0, fn, ft, r) == pytest.approx((-fn, (rho + r) * ft, r * ft),
                                                                             rel=1e-15), "outer Q"
    assert edge_generalised_forces(rho, 0.0, 1.0, fn, ft, r, -1.0) == pytest.approx(
        (fn, (rho - r) * ft, -r * ft), rel=1e-15), "inner Q"


def test_ellipse_gap_matches_the_nearest_point_distance(ellipse_edge):
    """A roller centre 1e-5 m outside an off-centre ellipse, radially at angle phi: the kernel's
    normal gap (rho - R) cos(delta) equals the brute-force distance to the curve (bounded
    minimisation over the parameter) to < 1e-3 relative (the expected error is
    ~pen*kappa/2 ~ 1e-4), and its tangent t is the curve's tangent where the ray meets it, to
    1e-6 rad (the fitted R' carries ~degree^2 x the 1e-10 m fit error per half-range, ~2e-8 m
    near the range ends, i.e. ~1e-6 in R'/R)."""
    edge = ellipse_edge
    assert edge.max_error < 1e-10, edge.max_error
    for phi in np.linspace(edge.lo + 0.02, edge.hi - 0.02, 9):
        big_r, slope = float(edge.radius_at(phi)), float(edge.slope_at(phi))
        dr = 1e-5
        e_rho, e_phi = _frame(phi)
        x = CENTRE + (big_r + dr) * e_rho
        # brute force: nearest point of the ellipse
        res = minimize_scalar(lambda u: float(np.hypot(*(_ellipse(u) - x))), bounds=(U_LO - 0.1, U_HI + 0.1),
                              method="bounded", options={"xatol": 1e-13})
        distance = res.fun
        pen, _, _, g, w = edge_kinematics(xm, big_r + dr, 0.0, 0.0, 0.0, big_r, slope, 0.005)
        assert pen == pytest.approx(distance, rel=1e-3), (phi, pen, distance)
        tangent = (e_phi + g * e_rho) * w
        true_t = _ellipse_d(_ray_parameter(phi))
        true_t = true_t / np.hypot(*true_t)
        assert abs(tangent[0] * true_t[1] - tangent[1] * true_t[0]) < 1e-6, (phi, tangent, true_t)
        # the fitted g and 1/N series agree with R'/R of the fitted R
        assert float(edge.ratio_at(phi)) == pytest.approx(slope / big_r, abs=1e-9), "g series"
        assert float(edge.inverse_norm_at(phi)) == pytest.approx(1 / math.sqrt(1 + (slope / big_r) ** 2),
                                                                 abs=1e-9), "1/N series"


def test_ellipse_arc_length_matches_quadrature(ellipse_edge):
    """S(phi) from u = pi/2 against scipy.quad of the ellipse's speed, to 1e-10 m."""
    edge = ellipse_edge
    for phi in (edge.lo + 0.01, -0.3, 0.0, 0.4, edge.hi - 0.01):
        arc, _ = quad(lambda u: math.hypot(A_ELL * math.sin(u), B_ELL * math.cos(u)), 0.5 * math.pi,
                      _ray_parameter(phi),
                      epsabs=1e-15)
        assert float(edge.arc_length_at(phi)) == pytest.approx(arc, abs=1e-10), (phi, edge.arc_length_at(phi), arc)


def test_denman_path_polar_form_and_travel_angle():
    """A tautochrone-like Denman path about its vertex centre of curvature: R(phi(s)) = |p(s) - c0|
    and S(phi(s)) = s from the closed form, to 1e-10 m; R is even (vertex symmetry) and
    angle_at_arc_length inverts S."""
    path = DenmanPath(0.04, math.sqrt(0.5), 0.033, vertex_radius=0.0804)
    c0 = np.array([0.0, 0.0804 - 0.04])
    edge = fit_polar_edge(path.point, path.derivative, -0.033, 0.033, c0, (0.0, 1.0))
    assert edge.parities[0] == 0 and edge.parities[4] == 1, edge.parities
    s = np.linspace(-0.033, 0.033, 23)
    v = path.point(s) - c0
    phi = np.arctan2(-v[:, 0], v[:, 1])
    np.testing.assert_allclose(edge.radius_at(phi), np.hypot(v[:, 0], v[:, 1]), atol=1e-10, err_msg="R(phi(s))")
    np.testing.assert_allclose(edge.arc_length_at(phi), s, atol=1e-10, err_msg="S(phi(s))")
    v_end = path.point(0.03) - c0
    assert edge.angle_at_arc_length(0.03) == pytest.approx(math.atan2(-v_end[0], v_end[1]), abs=1e-9), \
        "travel end angle"


def test_generalised_forces_are_the_virtual_power_of_the_contact_force(ellipse_edge):
    """For random states and forces, Q . (rho', phi', psi') equals F . v of the roller's
    material point at the contact (vectors: F = -side f_n n + f_t t at c + side r n)."""
    rng = np.random.default_rng(3)
    edge, r = ellipse_edge, 0.005
    for side in (1.0, -1.0):
        for _ in range(5):
            phi = rng.uniform(edge.lo, edge.hi)
            big_r, slope = float(edge.radius_at(phi)), float(edge.slope_at(phi))
            rho = big_r + side * 1e-6
            rho_t, phi_t, psi_t = rng.normal(size=3) * (1e-3, 3.0, 20.0)
            fn, ft = rng.uniform(10.0, 200.0), rng.normal() * 20.0
            _, _, slip, g, w = edge_kinematics(xm, rho, rho_t, phi_t, phi_t + psi_t, big_r, slope, r, side)
            q = edge_generalised_forces(rho, g, w, fn, ft, r, side)
            e_rho, e_phi = _frame(phi)
            n, t = (e_rho - g * e_phi) * w, (e_phi + g * e_rho) * w
            v_centre = rho_t * e_rho + rho * phi_t * e_phi
            omega = phi_t + psi_t
            arm = side * r * n
            v_point = v_centre + omega * np.array([-arm[1], arm[0]])
            force = -side * fn * n + ft * t
            power = float(force @ v_point)
            assert q[0] * rho_t + q[1] * phi_t + q[2] * psi_t == pytest.approx(power, rel=1e-12), (side, phi)
            assert slip == pytest.approx(float(t @ v_point), rel=1e-12, abs=1e-15), "slip is v . t at the contact"


def test_cap_penetration_and_single_valuedness():
    """A roller centre 3 um beyond a cap's circle (radius 1e-5 about its centre at phi_hi): the
    cap penetration is 3e-6 m and the unit vector points from the cap centre to the roller;
    inside the travel it is minus the arc to the nearer end, closing at the travel speed. A
    curve that turns back about the centre is refused."""
    ends = ((-0.5, 0.03), (0.6, 0.03))
    phi = 0.6 + 1e-4
    e_rho_end = np.array([math.cos(0.6), math.sin(0.6)])
    e_rho, e_phi = np.array([math.cos(phi), math.sin(phi)]), np.array([-math.sin(phi), math.cos(phi)])
    # pick the roller centre on the ray phi at distance 1e-5 + 3e-6 from the cap centre
    cap_c = 0.03 * e_rho_end
    target = 1.3e-5
    proj = float(cap_c @ e_rho)
    perp = float(np.hypot(*(cap_c - proj * e_rho)))
    rho = proj + math.sqrt(target ** 2 - perp ** 2)
    pen, ur, up, _ = cap_penetration(xm, rho, phi, ends, 1e-5)
    assert float(pen) == pytest.approx(3e-6, rel=1e-9), pen
    u = (rho * e_rho - cap_c) / target
    assert (float(ur), float(up)) == pytest.approx((float(u @ e_rho), float(u @ e_phi)), rel=1e-9), "unit vector"
    # inside the travel: the arc rho (phi - phi_hi) to the upper end (phi = 0.1 is nearer it
    # than the mid-travel 0.05), its rate rho phi' + rho' (phi - phi_hi)
    gap, _, _, rate = cap_penetration(xm, 0.03, 0.1, ends, 1e-5, 0.002, 3.0)
    assert float(gap) == pytest.approx(0.03 * (0.1 - 0.6), rel=1e-12), "inside the travel"
    assert float(rate) == pytest.approx(0.03 * 3.0 + 0.002 * (0.1 - 0.6), rel=1e-12)
    assert float(cap_penetration(xm, 0.03, 0.0, ends, 1e-5)[0]) == pytest.approx(-0.03 * 0.5), "nearer the lower end"
    with pytest.raises(ValueError, match="single-valued"):
        # a circle about a point outside it: the polar angle rises, then falls
        fit_polar_edge(lambda u: 0.01 * np.stack([np.cos(u), np.sin(u)], -1) + np.array([0.05, 0.0]),
                       lambda u: 0.01 * np.stack([-np.sin(u), np.cos(u)], -1), 0.0, 3.0, (0.0, 0.0), (1.0, 0.0))
