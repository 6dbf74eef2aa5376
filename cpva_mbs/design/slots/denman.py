"""Which roller-centre paths besides the circle? Denman's one-parameter path family (circle,
cycloid, epicycloid/tautochrone and everything between, :class:`DenmanPath`) and any smooth path
through user points (:func:`points_path`), both usable by
:func:`~cpva_mbs.design.slots.synthesis.synthesize_slot`.

SI units (m, rad); the parameter ``s`` of a :class:`DenmanPath` is the arc length from the
vertex (m).

Path family
-----------
The family is given by its intrinsic (Cesàro) equation: the radius of curvature ``ρ`` at arc
length ``s`` from the vertex is

    ``ρ(s)² = ρ0² − λ² s²``

with ``ρ0`` the vertex radius of curvature and ``λ >= 0`` the shape parameter: ``λ = 0`` the
circle of radius ``ρ0``, ``λ = 1`` the cycloid (``ρ0 = 4a`` for the generating circle of
radius ``a``), ``0 < λ < 1`` an epicycloid. With the tangent angle ``ψ`` (``dψ/ds = 1/ρ``) the
family integrates in closed form: ``s = (ρ0/λ) sin(λψ)``, ``ρ = ρ0 cos(λψ)`` and, with the
vertex at the origin of a local frame whose ``x`` axis is the vertex tangent and whose ``y`` axis
points to the centre of curvature,

    ``x = (ρ0/2) [sin((1+λ)ψ)/(1+λ) + sin((1−λ)ψ)/(1−λ)]``
    ``y = (ρ0/2) [(1 − cos((1+λ)ψ))/(1+λ) + (1 − cos((1−λ)ψ))/(1−λ)]``

(the ``1 − λ`` terms read ``ψ`` and 0 at ``λ = 1``). In the rotor frame the vertex sits at the
distance ``R0`` from the axis on the pendulum's radial line and the centre of curvature lies
toward the axis.

Tuning. A point mass on the path (docs/theory.md §2; equally a bifilar body in curvilinear
translation, whose centre of mass follows a translated copy) at constant rotor speed ``Ω`` obeys
``s̈ = ½ Ω² d(R²)/ds`` with ``R`` its distance from the axis, so its linear order is
``n² = R0/ρ0 − 1`` whatever ``λ``. The path is *tautochronic* (order independent of amplitude)
when ``R² = R0² − n² s²`` exactly. Writing the pedal distance ``p² = R² − (R dR/ds)²
= R0² − n²(1 + n²) s²`` and ``ρ = R dR/dp`` gives ``ρ = p/(1 + n²)``, i.e. the family member

    ``λ_t² = n²/(1 + n²)``,

which is also the epicycloid rolled about the rotor axis (fixed circle ``a = λ_t R0``, rolling
circle ``b = (R0 − a)/2``): for a point mass "epicycloid" and "tautochrone" coincide (H. H.
Denman, J. Sound Vib. 1992; the Shaw group's path family). Paths with ``λ < λ_t`` soften with
amplitude (the circle most), ``λ > λ_t`` (the cycloid) harden
(:mod:`cpva_mbs.design.path_order` computes the order against amplitude).
"""
from __future__ import annotations

import math
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from cpva_mbs.design.slots._vectors import _EPS, _finite, _rot90
from cpva_mbs.design.slots.paths import CentrePath, ParametricPath

__all__ = ["DENMAN_SHAPES", "DenmanPath", "denman_lambda", "denman_path", "points_path"]

_FloatArray = NDArray[np.float64]

#: Named members of the family accepted by :func:`denman_lambda` and :func:`denman_path`.
DENMAN_SHAPES = ("circle", "cycloid", "epicycloid", "tautochrone")


def denman_lambda(shape: str, order: float | None = None) -> float:
    """Shape parameter ``λ`` of a named family member (dimensionless).

    Parameters
    ----------
    shape : {"circle", "cycloid", "epicycloid", "tautochrone"}
        ``"circle"`` 0, ``"cycloid"`` 1, ``"epicycloid"`` and ``"tautochrone"``
        ``n/√(1 + n²)`` (the same curve for a point mass, see module notes).
    order : float, optional
        Linear tuning order ``n`` (> 0), needed by the last two.
    """
    if shape == "circle":
        return 0.0
    if shape == "cycloid":
        return 1.0
    if shape in ("epicycloid", "tautochrone"):
        if order is None:
            raise ValueError(f"shape {shape!r} needs the tuning order (order=n > 0)")
        n = _finite("order", order, "dimensionless")
        if not n > 0.0:
            raise ValueError(f"order must be > 0, got {order!r}")
        return n / math.sqrt(1.0 + n * n)
    raise ValueError(f"shape must be one of {DENMAN_SHAPES}, got {shape!r}")


def _sin_over(a: float, psi: _FloatArray) -> _FloatArray:
    """``sin(aψ)/a`` (``ψ`` at ``a = 0``)."""
    return psi * np.sinc(a * psi / np.pi)


def _versin_over(a: float, psi: _FloatArray) -> _FloatArray:
    """``(1 − cos(aψ))/a = 2 sin²(aψ/2)/a`` (0 at ``a = 0``), free of cancellation."""
    return 0.5 * a * psi * psi * np.sinc(0.5 * a * psi / np.pi) ** 2


class DenmanPath(CentrePath):
    """Member ``ρ² = ρ0² − λ² s²`` of Denman's family in the rotor frame (exact, closed form).

    Parameters
    ----------
    rho0 : float
        Radius of curvature at the vertex ``ρ0`` (m), > 0.
    lambda_ : float
        Shape parameter ``λ >= 0`` (dimensionless): 0 circle, 1 cycloid.
    s_max : float
        Half-range of the arc length (m): ``s_range = (−s_max, s_max)``; needs
        ``λ s_max < ρ0`` (the family reaches a cusp, ``ρ = 0``, at ``s = ρ0/λ``) and, for the
        circle, ``s_max <= π ρ0``.
    vertex_radius : float
        Distance ``R0`` of the vertex from the rotor axis (m), > ``ρ0`` for a positive order.
    angle : float
        Direction of the pendulum's radial line, CCW from the rotor frame's +y axis (rad), as a
        group's ``angle_offset`` (docs/theory.md §1): the vertex is ``R0 (−sin, cos)(angle)``.

    Notes
    -----
    ``s`` is the arc length from the vertex, increasing counter-clockwise about the axis; the
    load-bearing normal points away from the centre of curvature (outward), so
    ``curvature(s) = 1/√(ρ0² − λ² s²) > 0``.
    """

    def __init__(self, rho0: float, lambda_: float, s_max: float, *, vertex_radius: float,
                 angle: float = 0.0) -> None:
        self.rho0 = _finite("rho0", rho0, "m")
        self.lambda_ = _finite("lambda_", lambda_, "dimensionless")
        sm = _finite("s_max", s_max, "m")
        self.vertex_radius = _finite("vertex_radius", vertex_radius, "m")
        self.angle = _finite("angle", angle, "rad")
        if not self.rho0 > 0.0:
            raise ValueError(f"rho0 must be > 0 m, got {rho0!r}")
        if not self.lambda_ >= 0.0:
            raise ValueError(f"lambda must be >= 0, got {lambda_!r}")
        if not sm > 0.0:
            raise ValueError(f"s_max must be > 0 m, got {s_max!r}")
        if not self.lambda_ * sm < self.rho0:
            raise ValueError(
                f"s_max = {sm!r} m reaches the family's cusp at s = rho0/lambda = "
                f"{self.rho0 / self.lambda_:.6g} m; need lambda*s_max < rho0")
        if self.lambda_ == 0.0 and sm > math.pi * self.rho0 * (1.0 + 4.0 * _EPS):
            raise ValueError(f"s_max = {sm!r} m exceeds half the circle, pi*rho0")
        if not self.vertex_radius > 0.0:
            raise ValueError(f"vertex_radius must be > 0 m, got {vertex_radius!r}")
        self.s_range = (-sm, sm)
        self.s_max = sm
        # CCW travel with the centre of curvature toward the axis turns left: load on the right
        self.load_side_sign = -1.0
        self._er = np.array([-math.sin(self.angle), math.cos(self.angle)])  # radial, outward
        self._et = _rot90(self._er)  # vertex tangent, CCW about the axis

    def __repr__(self) -> str:
        return (f"DenmanPath(rho0={self.rho0!r}, lambda_={self.lambda_!r}, s_max={self.s_max!r}, "
                f"vertex_radius={self.vertex_radius!r}, angle={self.angle!r})")

    @property
    def linear_order(self) -> float:
        """Point-mass linear order ``√(R0/ρ0 − 1)`` (dimensionless; NaN if ``R0 < ρ0``)."""
        q = self.vertex_radius / self.rho0 - 1.0
        return math.sqrt(q) if q >= 0.0 else math.nan

    @property
    def vertex(self) -> _FloatArray:
        """Vertex ``R0 ê_r`` (m)."""
        return self.vertex_radius * self._er

    def radius_of_curvature(self, s: ArrayLike) -> _FloatArray:
        """``√(ρ0² − λ² s²)`` (m)."""
        sa = np.asarray(s, dtype=float)
        return np.sqrt(self.rho0 ** 2 - (self.lambda_ * sa) ** 2)

    def tangent_angle(self, s: ArrayLike) -> _FloatArray:
        """``ψ(s) = arcsin(λ s/ρ0)/λ`` (``s/ρ0`` at ``λ = 0``), from the vertex tangent (rad)."""
        sa = np.asarray(s, dtype=float)
        if self.lambda_ == 0.0:
            return sa / self.rho0
        return np.arcsin(self.lambda_ * sa / self.rho0) / self.lambda_

    def local_point(self, s: ArrayLike) -> _FloatArray:
        """``(x, y)`` in the vertex frame (x along the vertex tangent, y to the centre of
        curvature) (m), shape ``s.shape + (2,)``; closed form of the module notes."""
        psi = self.tangent_angle(s)
        lam, r0 = self.lambda_, self.rho0
        x = 0.5 * r0 * (_sin_over(1.0 + lam, psi) + _sin_over(1.0 - lam, psi))
        y = 0.5 * r0 * (_versin_over(1.0 + lam, psi) + _versin_over(1.0 - lam, psi))
        return np.stack([x, y], axis=-1)

    def _to_rotor(self, v: _FloatArray) -> _FloatArray:
        """Vertex-frame vector -> rotor-frame vector (y toward the axis is −ê_r)."""
        return v[..., :1] * self._et - v[..., 1:] * self._er

    def point(self, s: ArrayLike) -> _FloatArray:
        """``R0 ê_r + x ê_t − y ê_r`` (m)."""
        return self.vertex + self._to_rotor(self.local_point(s))

    def derivative(self, s: ArrayLike) -> _FloatArray:
        """Unit tangent ``cos ψ ê_t − sin ψ ê_r`` (dimensionless: ``s`` is arc length)."""
        psi = self.tangent_angle(s)
        return self._to_rotor(np.stack([np.cos(psi), np.sin(psi)], axis=-1))

    def second_derivative(self, s: ArrayLike) -> _FloatArray:
        """``(1/ρ)(−sin ψ ê_t − cos ψ ê_r)`` (1/m)."""
        psi = self.tangent_angle(s)
        k = 1.0 / self.radius_of_curvature(s)
        return self._to_rotor(np.stack([-np.sin(psi), np.cos(psi)], axis=-1) * k[..., None])

    def tangent(self, s: ArrayLike) -> _FloatArray:
        """Exact unit tangent (dimensionless)."""
        return self.derivative(s)

    def curvature(self, s: ArrayLike) -> _FloatArray:
        """``1/√(ρ0² − λ² s²)`` (1/m), > 0 (centre of curvature on the inner side)."""
        return 1.0 / self.radius_of_curvature(s)

    def speed(self, s: ArrayLike) -> _FloatArray:
        """1 (arc-length parameter)."""
        return np.ones(np.shape(s))

    def length(self, s0: float, s1: float, *, nodes: int = 64) -> float:
        """``s1 − s0`` (m)."""
        return float(s1 - s0)


def denman_path(rho0: float, lambda_: float | str, s_max: float, *, order: float | None = None,
                vertex_radius: float | None = None, angle: float = 0.0) -> DenmanPath:
    """Member of Denman's family ``ρ² = ρ0² − λ² s²`` placed in the rotor frame.

    Parameters
    ----------
    rho0 : float
        Vertex radius of curvature ``ρ0`` (m).
    lambda_ : float or str
        ``λ`` (>= 0), or a name from :data:`DENMAN_SHAPES` (:func:`denman_lambda`).
    s_max : float
        Arc-length half-range (m).
    order : float, optional
        Point-mass linear order ``n``; with ``vertex_radius`` omitted it places the vertex at
        ``R0 = ρ0 (1 + n²)``. Needed by "epicycloid"/"tautochrone".
    vertex_radius : float, optional
        ``R0`` (m); with ``order`` omitted, ``n = √(R0/ρ0 − 1)``. If both are given they must
        agree to 1e-9 relative.
    angle : float
        Radial line of the pendulum, CCW from +y (rad).

    Returns
    -------
    DenmanPath
    """
    r0 = _finite("rho0", rho0, "m")
    if order is None and vertex_radius is None:
        raise ValueError("give order=n or vertex_radius=R0 (m) to place the path")
    if vertex_radius is None:
        n = _finite("order", order, "dimensionless")  # type: ignore[arg-type]
        if not n > 0.0:
            raise ValueError(f"order must be > 0, got {order!r}")
        big_r = r0 * (1.0 + n * n)
    else:
        big_r = _finite("vertex_radius", vertex_radius, "m")
        if not big_r > r0 > 0.0:
            raise ValueError(f"vertex_radius must exceed rho0 = {rho0!r} m (a positive "
                             f"order), got {vertex_radius!r}")
        n_from_r = math.sqrt(big_r / r0 - 1.0)
        if order is not None and not math.isclose(float(order), n_from_r, rel_tol=1e-9):
            raise ValueError(f"order = {order!r} disagrees with vertex_radius/rho0: "
                             f"sqrt(R0/rho0 - 1) = {n_from_r!r}")
        n = n_from_r if order is None else float(order)
    lam_v = denman_lambda(lambda_, n) if isinstance(lambda_, str) else lambda_
    return DenmanPath(r0, lam_v, s_max, vertex_radius=big_r, angle=angle)


def points_path(xy: ArrayLike, *, load_side: str = "convex") -> ParametricPath:
    """Smooth path through user points: a C² cubic spline in the chord length (m).

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Roller-centre points in the rotor frame, in order along the path (m), N >= 4, distinct
        consecutive points.
    load_side : {"convex", "left", "right"}
        As :class:`~cpva_mbs.design.slots.paths.ParametricPath`.

    Returns
    -------
    ParametricPath
        Parameter: cumulative chord length from the first point (m; close to the arc length
        for well-sampled points), ``s_range = (0, total chord)``; derivatives from the spline
        ("not-a-knot" ends). Position error ``O(h⁴)``, curvature ``O(h²)`` for a spacing ``h``.
    """
    pts = np.asarray(xy, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 4:
        raise ValueError(f"xy must have shape (N, 2) with N >= 4, got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("xy must be finite (m)")
    chord = np.hypot(*np.diff(pts, axis=0).T)
    if not np.all(chord > 0.0):
        raise ValueError("xy has repeated consecutive points")
    u = np.concatenate([[0.0], np.cumsum(chord)])
    spl = CubicSpline(u, pts, axis=0, bc_type="not-a-knot")
    d1, d2 = spl.derivative(1), spl.derivative(2)
    return ParametricPath(lambda s: spl(s), lambda s: d1(s), lambda s: d2(s),
                          s_range=(0.0, float(u[-1])), load_side=load_side)
