"""A roller in a curved slot, in the polar coordinates of a roller chain (SI units).

A roller whose centre is carried by a revolute joint at a fixed point ``c`` of the slot's frame
(angle ``phi``), a prismatic joint along the radius (``rho``) and its own spin ``psi`` touches
a slot edge whose roller-centre curve (the edge offset by the roller radius) is given in polar
form about ``c``: ``R(phi)``, single-valued over the travel. This module holds the pure
geometry (no morphology, no path class: plain callables and arrays in, numbers or backend
expressions out):

* :func:`fit_polar_edge`: ``R(phi)`` and the curve's arc length ``S(phi)`` as power series in
  ``phi`` (:class:`PolarEdge`), evaluated by Horner's rule (:func:`series`) so that they
  record into Exudyn symbolic expressions;
* :func:`edge_kinematics`: normal penetration, its rate and the slip at the contact point;
* :func:`edge_generalised_forces`: the generalised forces on ``(rho, phi, psi)`` of a contact
  force at the contact point;
* :func:`cap_penetration`: the circular end caps.

Geometry. With ``g = R'/R`` (``R' = dR/dphi``) and ``N = sqrt(1 + g^2)`` the curve's unit
tangent and outward normal at angle ``phi`` are ``t = (e_phi + g e_rho)/N`` and
``n = (e_rho - g e_phi)/N`` (``tan(delta) = g``, ``delta`` the angle between ``n`` and the radius).
On a circle (``g = 0``) every formula reduces to the roller-slot model's
(:mod:`cpva_mbs.components.morphologies.roller_slot`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from cpva_mbs.core.xmath import power_series_fit


__all__ = ["PolarEdge", "fit_polar_edge", "series", "edge_kinematics", "edge_generalised_forces", "cap_penetration"]


def horner(coefficients, x):
    """``sum c_k x^k`` (lowest order first) by Horner's rule on floats, arrays or backend
    expressions (as :func:`cpva_mbs.mechanics.horner`, which this layer does not import)."""
    acc = coefficients[-1]
    for c in reversed(coefficients[:-1]):
        acc = acc * x + c
    return acc


def _derivative_coefficients(c: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(k * c[k] for k in range(1, len(c))) or (0.0,)


def _parity(c: tuple[float, ...], lo: float, hi: float, tolerance: float) -> tuple[int, tuple[float, ...]]:
    """``(0, c)`` with the odd terms zeroed if they sum to less than ``tolerance`` on [lo, hi]
    (an even series), ``(1, c)`` with the even terms zeroed if those do, else ``(-1, c)``: a
    symmetric path's series lose their rounding-level wrong-parity terms."""
    reach = max(abs(lo), abs(hi))
    size = [sum(abs(x) * reach ** k for k, x in enumerate(c) if k % 2 == p) for p in (0, 1)]
    for parity in (0, 1):
        if size[1 - parity] < tolerance:
            return parity, tuple(x if k % 2 == parity else 0.0 for k, x in enumerate(c))
    return -1, tuple(c)


def series(c: tuple[float, ...], x, parity: int = -1):
    """``sum c_k x^k`` by Horner's rule; with ``parity`` 0 (1) only the even (odd) terms, in
    ``x^2``: half the operations in a recorded expression (Exudyn's trees share no
    subexpressions, so each operation is paid at every use)."""
    if parity == 0:
        return horner(c[0::2], x * x)
    if parity == 1:
        return x * horner(c[1::2] or (0.0,), x * x)
    return horner(c, x)


@dataclass(frozen=True)
class PolarEdge:
    """A roller-centre curve in polar form about a fixed centre (SI units).

    Attributes
    ----------
    radius : tuple of float
        Power-series coefficients of ``R(phi)`` (m), lowest order first, ``phi`` in rad.
    arc_length : tuple of float
        Power-series coefficients of ``S(phi)`` (m), the curve's arc length from its reference
        point.
    lo, hi : float
        Validity range of ``phi`` (rad).
    max_error : float
        Largest error of ``R`` and ``S`` on a fine check grid (m).
    ratio, inverse_norm : tuple of float
        Series of ``g = R'/R`` and ``1/N = 1/sqrt(1 + g^2)`` (dimensionless) of the fitted
        ``R``, each to 1e-10: fitted on their own so that a kernel evaluates one short series
        instead of the quotient and the square root.
    """

    radius: tuple[float, ...]
    arc_length: tuple[float, ...]
    lo: float
    hi: float
    max_error: float
    ratio: tuple[float, ...] = (0.0,)
    inverse_norm: tuple[float, ...] = (1.0,)
    parities: tuple[int, int, int, int, int] = (-1, -1, -1, -1, -1)
    """Parity (0 even, 1 odd, -1 neither) of R, R', g, 1/N and S: an even or odd series is
    evaluated in ``phi^2`` (:func:`series`)."""

    @property
    def slope_coefficients(self) -> tuple[float, ...]:
        """Power-series coefficients of ``R'(phi) = dR/dphi`` (m/rad)."""
        return _derivative_coefficients(self.radius)

    def radius_at(self, phi):
        """``R(phi)`` (m); floats, arrays or backend expressions."""
        return series(self.radius, phi, self.parities[0])

    def slope_at(self, phi):
        """``R'(phi)`` (m/rad)."""
        return series(self.slope_coefficients, phi, self.parities[1])

    def ratio_at(self, phi):
        """``g = R'/R`` (dimensionless)."""
        return series(self.ratio, phi, self.parities[2])

    def inverse_norm_at(self, phi):
        """``1/N = cos(delta)`` (dimensionless)."""
        return series(self.inverse_norm, phi, self.parities[3])

    def arc_length_at(self, phi):
        """``S(phi)`` (m)."""
        return series(self.arc_length, phi, self.parities[4])

    def angle_at_arc_length(self, s: float) -> float:
        """The ``phi`` (rad) where ``S(phi) = s`` (m), within [lo, hi] (Newton on the series;
        ``S`` increases with ``phi``)."""
        d_s = _derivative_coefficients(self.arc_length)
        grid = np.linspace(self.lo, self.hi, 401)
        phi = float(np.interp(s, horner(self.arc_length, grid), grid))
        for _ in range(50):
            step = (float(horner(self.arc_length, phi)) - s) / float(horner(d_s, phi))
            phi -= step
            if abs(step) < 1e-15:
                break
        if not self.lo - 1e-12 <= phi <= self.hi + 1e-12:
            raise ValueError(f"arc length {s!r} m is outside the edge's range "
                             f"[{float(horner(self.arc_length, self.lo)):.6g}, "
                             f"{float(horner(self.arc_length, self.hi)):.6g}] m")
        return phi


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def fit_polar_edge(point: Callable, derivative: Callable, u_lo: float, u_hi: float, centre, axis, *,
                   u_ref: float = 0.0, tolerance: float = 1e-10, max_degree: int = 40) -> PolarEdge:
    """Fit a parametric curve in polar form about ``centre``: ``R(phi)`` and ``S(phi)``.

    Parameters
    ----------
    point, derivative : callable
        ``point(u) -> (..., 2)`` (m) and ``d point/du`` of the curve, vectorised over ``u``.
    u_lo, u_hi : float
        Parameter range to cover.
    centre : (2,) array_like
        Polar centre (m).
    axis : (2,) array_like
        Direction of ``phi = 0`` (normalised here); ``phi`` is counter-clockwise from it.
    u_ref : float
        Parameter of the arc length's origin, ``S = 0`` there.
    tolerance : float
        Largest absolute error of ``R`` and ``S`` on a 1201-point check grid (m).
    max_degree : int

    Returns
    -------
    PolarEdge
        Over ``[phi(u_lo), phi(u_hi)]``.

    Raises
    ------
    ValueError
        If the curve is not single-valued in polar form about ``centre`` (``phi`` not strictly
        increasing with ``u``, or the curve passing through the centre), or the fit does not
        reach ``tolerance`` by ``max_degree``.
    """
    c = np.asarray(centre, float)
    ax = np.asarray(axis, float)
    ax = ax / math.hypot(*ax)
    perp = np.array([-ax[1], ax[0]])

    def polar(u):
        v = np.asarray(point(u), float) - c
        return np.hypot(v[..., 0], v[..., 1]), np.arctan2(v @ perp, v @ ax), v

    dense = np.linspace(u_lo, u_hi, 4001)
    rad, ang, v = polar(dense)
    rate = _cross(v, np.asarray(derivative(dense), float))  # r^2 dphi/du
    if not (np.all(rad > 0.0) and np.all(rate > 0.0) and np.all(np.diff(ang) > 0.0)):
        raise ValueError("the curve is not single-valued in polar form about the centre: its polar angle must "
                         "increase strictly along it (it turns back, or passes through the centre)")
    lo, hi = float(ang[0]), float(ang[-1])

    def invert(phi):
        u = np.interp(phi, ang, dense)
        for _ in range(60):
            r_u, a_u, v_u = polar(u)
            step = (a_u - phi) * r_u ** 2 / _cross(v_u, np.asarray(derivative(u), float))
            u = np.clip(u - step, u_lo, u_hi)
            if np.max(np.abs(step)) < 1e-14 * max(1.0, abs(u_hi - u_lo)):
                break
        return u

    gl_x, gl_w = np.polynomial.legendre.leggauss(40)

    def arc(u):
        # Gauss-Legendre on [u_ref, u]: a smooth speed, accurate to rounding
        mid, half = 0.5 * (u + u_ref), 0.5 * (u - u_ref)
        nodes = mid[..., None] + half[..., None] * gl_x
        d = np.asarray(derivative(nodes), float)
        return half * (np.hypot(d[..., 0], d[..., 1]) * gl_w).sum(-1)

    def values(phi):
        u = invert(phi)
        return np.stack([polar(u)[0], arc(u)])

    (radius, arc_length), error = power_series_fit(values, lo, hi, tolerance, max_degree, "R(phi), S(phi)")
    # wrong-parity terms of a symmetric curve are fit noise: dropped below a tenth of the tolerance
    p_r, radius = _parity(radius, lo, hi, 0.1 * tolerance)
    p_s, arc_length = _parity(arc_length, lo, hi, 0.1 * tolerance)
    p_d = 1 - p_r if p_r >= 0 else -1
    fitted = PolarEdge(radius, arc_length, lo, hi, error, parities=(p_r, p_d, -1, -1, p_s))

    def shape(phi):
        g = fitted.slope_at(phi) / fitted.radius_at(phi)
        return np.stack([g, 1.0 / np.sqrt(1.0 + g * g)])

    # g and 1/N only scale um-size penetrations and the contact forces: 1e-10 is ample
    (ratio, inverse_norm), _ = power_series_fit(shape, lo, hi, 1e-10, max_degree, "R'/R")
    if p_r == 0:  # an even R gives an exactly odd g and even 1/N: anything else is fit noise
        p_g, p_w = 1, 0
        ratio = tuple(x if k % 2 else 0.0 for k, x in enumerate(ratio))
        inverse_norm = tuple(0.0 if k % 2 else x for k, x in enumerate(inverse_norm))
    else:
        p_g, ratio = _parity(ratio, lo, hi, 1e-11)
        p_w, inverse_norm = _parity(inverse_norm, lo, hi, 1e-11)
    return PolarEdge(radius, arc_length, lo, hi, error, ratio, inverse_norm, (p_r, p_d, p_g, p_w, p_s))


def edge_kinematics(xm, rho, rho_t, phi_t, omega, radius, slope, roller_radius: float, side: float = 1.0, *,
                    ratio=None, inverse_norm=None):
    """Penetration, its rate and the slip of a roller on a polar edge (kernel).

    Parameters
    ----------
    xm : namespace
        Math backend.
    rho, rho_t : float or expression
        Roller centre's distance from the polar centre (m) and its rate (m/s).
    phi_t : float or expression
        Polar angle rate (rad/s).
    omega : float or expression
        Roller's spin rate in the slot's frame (rad/s), ``phi_t + psi_t`` for the chain.
    radius, slope : float or expression
        ``R(phi)`` (m) and ``R'(phi)`` (m/rad) of the roller-centre curve at the roller's angle.
    roller_radius : float
        ``r`` (m).
    ratio, inverse_norm : float or expression, optional
        ``g = R'/R`` and ``1/N`` at the roller's angle when known (:meth:`PolarEdge.ratio_at`,
        cheaper in a recorded expression); default from ``radius`` and ``slope``.
    side : {1.0, -1.0}
        ``+1``: the edge bears outward (the roller touches it at ``c + r n``, penetration
        ``(rho - R) cos(delta)``); ``-1``: the inner edge (touch at ``c - r n``, penetration
        ``(R - rho) cos(delta)``, ``R`` then the inner roller-centre curve).

    Returns
    -------
    (penetration, penetration_rate, slip, g, w)
        m, m/s, m/s (velocity of the roller's material point at the contact along ``t``,
        ``v_c . t + side r omega``), ``g = R'/R`` and ``w = 1/N = 1/sqrt(1 + g^2)``.

    Notes
    -----
    The normal gap ``(rho - R)/N`` is the distance to the curve along its normal at the
    roller's angle up to ``O(pen^2 kappa)`` (``kappa`` its curvature): at um penetrations and
    ``kappa ~ 25 1/m`` that is ~1e-11 m, negligible. The rate drops ``d(1/N)/dt (rho - R)``,
    of the same order relative to the penetration.
    """
    g = slope / radius if ratio is None else ratio
    w = 1.0 / xm.sqrt(1.0 + g * g) if inverse_norm is None else inverse_norm
    pen = side * (rho - radius) * w
    pen_rate = side * (rho_t - slope * phi_t) * w
    slip = (rho_t * g + rho * phi_t) * w + side * roller_radius * omega
    return pen, pen_rate, slip, g, w


def edge_generalised_forces(rho, g, w, f_n, f_t, roller_radius: float, side: float = 1.0):
    """Generalised forces ``(Q_rho, Q_phi, Q_psi)`` (N, N m, N m) of the contact force
    ``F = -side f_n n + f_t t`` on the roller at its contact point ``c + side r n``
    (virtual power; ``g``, ``w = 1/N`` from :func:`edge_kinematics`): ``Q_rho = F.e_rho``,
    ``Q_phi = rho F.e_phi + side r f_t``, ``Q_psi = side r f_t``. Backend-neutral (plain
    arithmetic)."""
    q_rho = (-side * f_n + f_t * g) * w
    q_phi = rho * (side * f_n * g + f_t) * w + side * roller_radius * f_t
    q_psi = side * roller_radius * f_t
    return q_rho, q_phi, q_psi


def cap_penetration(xm, rho, phi, ends, half_width: float, rho_t=None, phi_t=None):
    """Penetration into the nearer end cap (inside the travel: minus the arc to it), the unit
    vector from the cap's centre to the roller centre in the roller's ``(e_rho, e_phi)`` frame
    and, given the rates, the penetration rate (kernel).

    Parameters
    ----------
    rho, phi : float or expression
        Roller centre in polar coordinates (m, rad).
    ends : ((phi_lo, radius_lo), (phi_hi, radius_hi))
        Polar angle (rad) and radius (m) of each cap's centre (on the slot's mid-line at a
        travel end), ``phi_lo < phi_hi``.
    half_width : float
        The roller centre's room about a cap centre, half the clearance (m).
    rho_t, phi_t : float or expression, optional
        Their rates (m/s, rad/s), for the penetration rate.

    Returns
    -------
    (penetration, u_rho, u_phi, rate)
        m (> 0 only beyond an end; inside the travel minus the arc ``rho |phi - end|`` to the
        nearer end), the unit vector's components, and the penetration rate (m/s; None without
        the rates); the force ``f`` of a cap then gives ``Q_rho = -f u_rho``,
        ``Q_phi = -f u_phi rho``.
    """
    out = []
    for end, radius in ends:
        d = phi - end
        sd, cd = xm.sin(d), xm.cos(d)
        er = rho - radius * cd
        ep = radius * sd
        dist = xm.sqrt(er * er + ep * ep + 1e-30)
        # d|P - C|/dt of the roller centre P = rho e_rho(phi) from the cap centre C
        rate = None if rho_t is None else (er * (rho_t + radius * sd * phi_t) + ep * radius * cd * phi_t) / dist
        out.append((dist - half_width, er / dist, ep / dist, rate))
    (phi_lo, _), (phi_hi, _) = ends
    lo, hi = out
    above, below = phi > phi_hi, phi < phi_lo
    # inside the travel: minus the arc (at the roller centre's radius) still to go to the
    # nearer end, and its rate the speed toward that end, so that a roller running into a cap
    # has a gap closing at its travel speed
    upper = phi >= 0.5 * (phi_lo + phi_hi)
    gap = xm.where(upper, rho * (phi - phi_hi), rho * (phi_lo - phi))
    pen = xm.where(above, hi[0], xm.where(below, lo[0], gap))
    ur = xm.where(above, hi[1], lo[1])
    up = xm.where(above, hi[2], lo[2])
    rate = None
    if rho_t is not None:
        gap_rate = xm.where(upper, rho_t * (phi - phi_hi) + rho * phi_t, rho_t * (phi_lo - phi) - rho * phi_t)
        rate = xm.where(above, hi[3], xm.where(below, lo[3], gap_rate))
    return pen, ur, up, rate
