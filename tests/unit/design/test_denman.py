"""Denman's path family, user-point paths and the point-mass order on a general centre path.

References are independent of the code under test: closed-form circle, cycloid and epicycloid
curves written here, the elliptic-integral period of the circular pendulum (docs/theory.md §2),
finite differences of the generated points, and a direct time integration with scipy.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from cpva_mbs.design.path_order import (
    path_linear_order,
    path_order_vs_amplitude,
    path_vertex,
)
from cpva_mbs.design.slots import (
    SlotFeature,
    denman_lambda,
    denman_path,
    points_path,
    synthesize_slot,
)

RHO0 = 0.02  # m, vertex radius of curvature
N = 2.0  # tuning order: R0 = rho0 (1 + n^2) = 0.1 m


def _circle_order(n: float, phi: np.ndarray) -> np.ndarray:
    """Circular point-mass path: n pi / (2 K(k)), k = sin(Phi/2); scipy takes m = k^2."""
    return n * np.pi / (2.0 * ellipk(np.sin(0.5 * phi) ** 2))


def test_lambda_zero_is_the_circle() -> None:
    path = denman_path(RHO0, "circle", 0.9 * math.pi * RHO0, order=N, angle=0.3)
    s = np.linspace(-path.s_max, path.s_max, 101)
    er = np.array([-math.sin(0.3), math.cos(0.3)])
    centre = (path.vertex_radius - RHO0) * er  # centre of curvature, toward the axis
    dist = np.hypot(*(path.point(s) - centre).T)
    # closed-form trig of magnitude R0 = 0.1 m: rounding ~1e-17 m
    assert np.max(np.abs(dist - RHO0)) < 1e-12 * RHO0, "lambda = 0 must be a circle of rho0"
    # arc length: the polar angle about the centre is s/rho0
    v = path.point(s) - centre
    ang = np.unwrap(np.arctan2(v[:, 1], v[:, 0]) - math.atan2(er[1], er[0]))
    assert np.max(np.abs(ang - s / RHO0)) < 1e-12


def test_lambda_one_is_the_cycloid_closed_form() -> None:
    a = RHO0 / 4.0  # generating-circle radius: rho0 = 4a at the vertex
    t = np.linspace(-2.5, 2.5, 41)  # roll angle, inside the cusps at +-pi
    x, y = a * (t + np.sin(t)), a * (1.0 - np.cos(t))  # vertex frame, y to the centre
    s = 4.0 * a * np.sin(0.5 * t)  # arc length from the vertex
    path = denman_path(RHO0, "cycloid", 0.999 * RHO0, order=N)
    assert path.lambda_ == 1.0
    expect = np.stack([-x, path.vertex_radius - y], axis=-1)  # angle 0: t = -x, radial = +y
    assert np.max(np.abs(path.point(s) - expect)) < 1e-14, "lambda = 1 is not the cycloid"
    # Cesaro form of the cycloid: rho^2 + s^2 = (4a)^2, rho = 4a cos(t/2)
    assert np.allclose(path.radius_of_curvature(s), 4.0 * a * np.cos(0.5 * t), rtol=1e-13)


@pytest.mark.parametrize("lam", [0.0, 0.35, "tautochrone", 1.0, 1.4])
def test_curvature_radius_follows_the_family(lam: float | str) -> None:
    """Finite differences of the generated points reproduce rho = sqrt(rho0^2 - lam^2 s^2)."""
    lv = denman_lambda(lam, N) if isinstance(lam, str) else lam
    s_max = 0.8 * RHO0 / max(lv, 0.5)
    path = denman_path(RHO0, lam, s_max, order=N)
    s = np.linspace(-0.9 * s_max, 0.9 * s_max, 23)
    h = 2e-3 * RHO0
    P = [path.point(s + k * h) for k in (-2, -1, 0, 1, 2)]
    d1 = (P[0] - 8 * P[1] + 8 * P[3] - P[4]) / (12 * h)
    d2 = (-P[0] + 16 * P[1] - 30 * P[2] + 16 * P[3] - P[4]) / (12 * h * h)
    rho_fd = np.hypot(*d1.T) ** 3 / np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    rho_ref = np.sqrt(RHO0 ** 2 - (lv * s) ** 2)
    # 5-point stencils: truncation ~(h/rho)^4 ~ 1e-10 (rho >= 0.28 rho0 here), rounding
    # eps R0/h^2 * rho ~ 3e-10; 1e-8 leaves margin
    assert np.max(np.abs(rho_fd / rho_ref - 1.0)) < 1e-8
    # |dp/ds| = 1: s is the arc length
    assert np.max(np.abs(np.hypot(*d1.T) - 1.0)) < 1e-9


def test_tautochrone_is_the_epicycloid_about_the_axis() -> None:
    """lambda_t^2 = n^2/(1+n^2) gives R^2 = R0^2 - n^2 s^2 and is the rolling epicycloid."""
    path = denman_path(RHO0, "tautochrone", 0.95 * RHO0, order=N)
    s = np.linspace(-path.s_max, path.s_max, 51)
    r2 = np.sum(path.point(s) ** 2, axis=-1)
    assert np.max(np.abs(r2 - (path.vertex_radius ** 2 - N * N * s * s))) < 1e-15, \
        "R^2 must fall exactly as n^2 s^2 on the tautochrone"
    assert denman_lambda("epicycloid", N) == denman_lambda("tautochrone", N)
    R0 = path.vertex_radius
    a = path.lambda_ * R0  # fixed circle about the axis
    b = 0.5 * (R0 - a)  # rolling circle: vertex at a + 2b = R0
    th = np.linspace(-0.6, 0.6, 31) * np.pi * b / a  # the cusps are at +-pi b/a
    k = (a + b) / b
    epi = (a + b) * np.stack([-np.sin(th), np.cos(th)], -1) \
        + b * np.stack([-np.sin(k * th), np.cos(k * th)], -1)
    s_near = path.project(epi)
    assert np.all(np.abs(s_near) < path.s_max), "the samples must project inside the path"
    gap = np.hypot(*(path.point(s_near) - epi).T)
    assert np.max(gap) < 1e-12 * R0, "the tautochrone must lie on the epicycloid"


def test_linear_order_from_vertex_and_curvature() -> None:
    for lam in (0.0, 0.5, 1.0):
        path = denman_path(RHO0, lam, 0.9 * RHO0, order=N, angle=-0.7)
        assert abs(path_vertex(path)) < 1e-12 * RHO0
        assert abs(path_linear_order(path) - N) < 1e-12, "n^2 = R0/rho0 - 1 for every lambda"
    # bifilar body: the centre of mass follows the path shifted by com_offset toward the axis
    path = denman_path(RHO0, 0.5, 0.9 * RHO0, order=N)
    d = -0.01  # m along +y
    n_ref = math.sqrt((path.vertex_radius + d) / RHO0 - 1.0)
    assert abs(path_linear_order(path, com_offset=(0.0, d)) - n_ref) < 1e-12


def test_circle_order_vs_amplitude_is_the_elliptic_integral() -> None:
    path = denman_path(RHO0, "circle", 0.97 * math.pi * RHO0, order=N)
    phi = np.array([1e-3, 0.05, 0.3, 0.8, 1.5, 2.5])
    got = path_order_vs_amplitude(path, phi * RHO0)
    # smooth integrand after the sin substitution: spectral; measured ~2e-16
    assert np.max(np.abs(got / _circle_order(N, phi) - 1.0)) < 1e-12


def test_tautochrone_order_is_constant() -> None:
    path = denman_path(RHO0, "tautochrone", 0.99 * RHO0 / denman_lambda("tautochrone", N),
                       order=N)
    amps = np.linspace(1e-4, 0.98, 12) * path.s_max
    got = path_order_vs_amplitude(path, amps)
    # the integrand is exactly constant (1/n) in theta; only rounding of the closed-form path
    # (~1e-16) and of the brentq turning points (xtol 1e-15 relative) remain
    assert np.max(np.abs(got - N)) < 1e-10, got


def test_family_trend_between_circle_and_tautochrone() -> None:
    """lambda < lambda_t softens less than the circle; the cycloid (lambda > lambda_t) hardens."""
    lam_t = denman_lambda("tautochrone", N)
    amps = np.array([0.1, 0.3, 0.6]) * RHO0
    orders = {lam: path_order_vs_amplitude(denman_path(RHO0, lam, 0.95 * RHO0, order=N), amps)
              for lam in (0.0, 0.5 * lam_t, lam_t, 1.0)}
    circ, mid, taut, cyc = orders[0.0], orders[0.5 * lam_t], orders[lam_t], orders[1.0]
    assert np.all(circ < mid) and np.all(mid < taut), (circ, mid, taut)
    assert np.all(np.diff(mid) < 0.0), "an intermediate path still softens"
    assert np.all(cyc > N) and np.all(np.diff(cyc) > 0.0), "the cycloid hardens"


def test_period_matches_direct_time_integration() -> None:
    """Independent check on a non-circular path: integrate s'' = (1/2) d(R^2)/ds (Omega = 1)."""
    path = denman_path(RHO0, 1.0, 0.95 * RHO0, order=N)
    sa = 0.6 * RHO0

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        p, t = path.point(np.asarray(y[0])), path.derivative(np.asarray(y[0]))
        return [y[1], float(p @ t)]  # (1/2) d|p|^2/ds = p . dp/ds

    def back(_t: float, y: np.ndarray) -> float:
        return y[1]
    back.direction = 1.0  # velocity crosses zero upward at the far turning point

    sol = solve_ivp(rhs, (0.0, 20.0), [sa, 0.0], events=back, rtol=1e-12, atol=1e-15,
                    method="DOP853")
    half = sol.t_events[0][0]  # half period
    ref = np.pi / half
    got = float(path_order_vs_amplitude(path, [sa])[0])
    # rtol 1e-12 over half a period: event time error ~1e-10 relative
    assert abs(got / ref - 1.0) < 1e-8, (got, ref)


def test_points_path_of_a_circle() -> None:
    rho, rp = 0.02, 0.08  # m; n = sqrt(rp/rho) = 2
    a = np.linspace(-1.2, 1.2, 201)
    xy = np.stack([-rho * np.sin(a), rp + rho * np.cos(a)], axis=-1)
    path = points_path(xy)
    # spline curvature error O(h^2): h/rho = 0.012, (h/rho)^2 = 1.4e-4; measured 7.5e-6
    assert abs(path_linear_order(path) / 2.0 - 1.0) < 1e-4
    phi = np.array([0.1, 0.5, 1.0])
    got = path_order_vs_amplitude(path, phi * rho)
    # the period integral averages the curvature error; measured <= 2e-8
    assert np.max(np.abs(got / _circle_order(2.0, phi) - 1.0)) < 1e-6
    with pytest.raises(ValueError, match="shape"):
        points_path(xy[:3])


@pytest.mark.parametrize("lam", ["circle", "tautochrone", "cycloid"])
def test_slot_on_a_denman_path_keeps_the_roller_on_it(lam: str) -> None:
    path = denman_path(RHO0, lam, 0.9 * RHO0, order=N)
    r, c = 0.004, 0.0004  # m
    slot = synthesize_slot(path, r, c, -0.85 * RHO0, 0.85 * RHO0, name=lam)
    s = np.linspace(slot.s_min, slot.s_max, 97)[1:-1]
    con = slot.contact(path.point(s))
    # Newton projection to ~1e-16 m; penetration is a difference of O(0.1 m) coordinates
    assert np.max(np.abs(con.penetration)) < 1e-12, "a roller on the path touches the edge"
    assert np.all(con.feature == int(SlotFeature.OUTER))
    # outer edge at distance r from the path, along the outward normal
    d = slot.outer_edge - path.point(np.linspace(slot.s_min, slot.s_max, len(slot.outer_edge)))
    assert np.allclose(np.hypot(*d.T), r, rtol=0, atol=1e-15)
    assert slot.signed_area() > 0.0


def test_bad_input() -> None:
    with pytest.raises(ValueError, match="cusp"):
        denman_path(RHO0, 1.0, 1.01 * RHO0, order=N)
    with pytest.raises(ValueError, match="order"):
        denman_lambda("tautochrone")
    with pytest.raises(ValueError, match="disagrees"):
        denman_path(RHO0, 0.0, RHO0, order=N, vertex_radius=0.2)
    path = denman_path(RHO0, 0.0, RHO0, order=N)
    with pytest.raises(ValueError, match="exceeds"):
        path_order_vs_amplitude(path, [1.5 * RHO0])
