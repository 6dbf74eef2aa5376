"""Slot synthesis for the constructive roller-in-slot CPVA (CS-CPVA): geometry, contact, export.

Pure NumPy/SciPy geometry; no Exudyn, no physics. SI units inside (m, rad); the SVG and DXF
exports are in mm.

Background (docs/physics.md §4, paper §2.2)
------------------------------------
Each link of the trapezoidal four-bar (:mod:`cpva_mbs.design.trapezoidal`) is replaced by a
roller whose centre is joined to the pendulum at A (or B). The roller rolls in a kidney-shaped
slot cut in the rotor whose load-bearing edge makes the roller centre follow the joint's path:
for the four-bar a circle of radius ``l'`` about A0 (or B0). The code is written for *any*
smooth centre path (:class:`CentrePath`), so epicycloidal or tautochronic paths can be added
later; :class:`CircularPath` is the exact, analytic case the four-bar needs.

Slot convention
---------------
With ``n(s)`` the unit path normal pointing to the load-bearing side, ``r`` the roller radius
and ``c >= 0`` the clearance:

* **outer (load-bearing) edge** ``p(s) + r n(s)``: the link was in tension under centrifugal
  load, so the roller presses away from the centre of curvature of its path (away from A0).
  A roller whose centre is on the path touches it with zero penetration;
* **inner edge** ``p(s) − (r + c) n(s)``: a roller on the path clears it by ``c``;
* **end caps**: semicircles of radius ``R_c = r + c/2`` centred on the slot's mid-line
  ``m(s) = p(s) − (c/2) n(s)`` at the end parameters ``s_min``, ``s_max``. The slot is then
  exactly the tube of radius ``R_c`` about the mid-line segment — the shape an end mill of
  diameter ``2r + c`` cuts — with a tangent-continuous outline, so the contact normal turns
  continuously from the edges onto the caps. A roller whose centre is on the path (pressed on
  the outer edge) or touching the inner edge touches the cap exactly when its centre reaches
  the end parameter; past it, the cap penetration grows (as ``t²/c`` for a tangential overshoot
  ``t << c``, then linearly): the ends stop the roller centre at ``s_min``/``s_max`` to within
  ``c/2`` along the path.

Contact quantities (``penetration > 0`` means overlap) follow from the tube picture: the roller
centre ``q`` is free inside the tube of radius ``c/2`` about the mid-line, and the penetration
is ``dist(q, mid-line segment) − c/2`` (:meth:`Slot.contact`). For a circular path of radius
``l'`` about A0 and ``ρ = |q − A0|`` this is ``δ_outer = (ρ + r) − (l' + r) = ρ − l'`` and
``δ_inner = (l' − r − c) − (ρ − r) = l' − c − ρ`` (:func:`circular_slot_gap`).
"""
from __future__ import annotations

import math
import os
import tempfile
from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import Any, Callable, Iterable, NamedTuple, Sequence
from xml.sax.saxutils import escape

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cpva_mbs.design.trapezoidal import TrapezoidGeometry, pose, swing_limits

__all__ = [
    "CentrePath",
    "CircularPath",
    "ParametricPath",
    "Slot",
    "SlotPair",
    "SlotFeature",
    "SlotContact",
    "EdgeGap",
    "CapGap",
    "synthesize_slot",
    "circular_slot_gap",
    "circular_cap_gap",
    "path_gap",
    "slots_for_trapezoid",
    "export_svg",
    "export_dxf",
    "plot_slots",
]

_FloatArray = NDArray[np.float64]
_EPS = np.finfo(float).eps


# ----------------------------------------------------------------------------------------------
# Small vector helpers (points are arrays of shape (..., 2))
# ----------------------------------------------------------------------------------------------
def _rot90(v: _FloatArray) -> _FloatArray:
    """``v`` turned +90° (the left normal of a direction)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _dot(u: _FloatArray, v: _FloatArray) -> _FloatArray:
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1]


def _cross(u: _FloatArray, v: _FloatArray) -> _FloatArray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _norm(v: _FloatArray) -> _FloatArray:
    return np.hypot(v[..., 0], v[..., 1])


def _unit(v: _FloatArray) -> _FloatArray:
    return v / _norm(v)[..., None]


def _wrap(x: ArrayLike) -> _FloatArray:
    """Angle wrapped into [−π, π) (rad)."""
    return (np.asarray(x, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def _as_points(value: Any, s: _FloatArray) -> _FloatArray:
    """User callable output -> array of shape ``s.shape + (2,)``.

    Accepts a pair ``(x, y)`` (tuple/list) or an array shaped ``s.shape + (2,)`` or
    ``(2,) + s.shape``; the shape of ``s`` disambiguates the two array layouts.
    """
    if isinstance(value, (tuple, list)) and len(value) == 2:
        x, y = (np.broadcast_to(np.asarray(v, dtype=float), s.shape) for v in value)
        return np.stack([x, y], axis=-1)
    arr = np.asarray(value, dtype=float)
    if arr.shape == s.shape + (2,):
        return arr
    if arr.shape == (2,) + s.shape:
        return np.moveaxis(arr, 0, -1)
    raise ValueError(
        f"path callable must return (x, y) or an array of shape {s.shape + (2,)}, "
        f"got shape {arr.shape}")


def _finite(name: str, value: float, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number ({unit}), got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number ({unit}), got {value!r}")
    return v


# ----------------------------------------------------------------------------------------------
# Centre paths
# ----------------------------------------------------------------------------------------------
class CentrePath(ABC):
    """A smooth planar path of the roller centre, ``p(s)`` in the rotor frame (m).

    Subclasses give the point and its first two derivatives with respect to the parameter
    ``s`` (whose meaning and unit each subclass documents), the parameter range, and the
    load-bearing side through :attr:`load_side_sign`. Everything else — unit tangent, normal,
    signed curvature, offsets, nearest-point projection, arc length — is derived here and may
    be overridden with exact formulas.

    Conventions
    -----------
    * ``tangent(s)``: unit vector along increasing ``s``.
    * ``normal(s)``: unit vector perpendicular to the tangent, pointing to the load-bearing side
      (where the roller presses: away from the centre of curvature for a CPVA path).
    * ``curvature(s)`` (1/m): ``κ = −(dT/dσ)·n`` with ``σ`` the arc length, i.e. ``κ > 0`` when
      the centre of curvature lies on the inner (non-load-bearing) side at distance ``1/κ``.
      Then ``d(p + h n)/dσ = (1 + κ h) T``: the offset at signed distance ``h`` along ``n`` is
      regular while ``1 + κ h > 0``.
    """

    #: ``(s_lo, s_hi)``, the parameter range on which the path is defined (unit of ``s``).
    s_range: tuple[float, float]
    #: +1 if the load-bearing normal is the left normal of the tangent (tangent turned +90°),
    #: −1 if it is the right normal.
    load_side_sign: float

    @abstractmethod
    def point(self, s: ArrayLike) -> _FloatArray:
        """``p(s)``, shape ``s.shape + (2,)`` (m)."""

    @abstractmethod
    def derivative(self, s: ArrayLike) -> _FloatArray:
        """``dp/ds``, shape ``s.shape + (2,)`` (m per unit of ``s``)."""

    @abstractmethod
    def second_derivative(self, s: ArrayLike) -> _FloatArray:
        """``d²p/ds²``, shape ``s.shape + (2,)`` (m per unit of ``s`` squared)."""

    def tangent(self, s: ArrayLike) -> _FloatArray:
        """Unit tangent along increasing ``s`` (dimensionless), shape ``s.shape + (2,)``."""
        return _unit(self.derivative(s))

    def normal(self, s: ArrayLike) -> _FloatArray:
        """Unit normal toward the load-bearing side (dimensionless), shape ``s.shape + (2,)``."""
        return self.load_side_sign * _rot90(self.tangent(s))

    def curvature(self, s: ArrayLike) -> _FloatArray:
        """Signed curvature ``κ`` (1/m); > 0 when the centre of curvature is on the inner side."""
        d1, d2 = self.derivative(s), self.second_derivative(s)
        kappa_left = _cross(d1, d2) / _norm(d1) ** 3  # > 0 when turning left
        return -self.load_side_sign * kappa_left

    def offset(self, s: ArrayLike, distance: float) -> _FloatArray:
        """``p(s) + distance·n(s)`` (m): the parallel curve at a signed distance (m)."""
        return self.point(s) + distance * self.normal(s)

    def speed(self, s: ArrayLike) -> _FloatArray:
        """``|dp/ds|`` (m per unit of ``s``)."""
        return _norm(self.derivative(s))

    def length(self, s0: float, s1: float, *, nodes: int = 64) -> float:
        """Arc length between ``s0`` and ``s1`` (m), Gauss–Legendre with ``nodes`` nodes."""
        x, w = np.polynomial.legendre.leggauss(nodes)
        half = 0.5 * (s1 - s0)
        return float(half * np.sum(w * self.speed(s0 + half * (x + 1.0))))

    def project(self, q: ArrayLike, *, bounds: tuple[float, float] | None = None,
                samples: int = 257, maxiter: int = 60) -> _FloatArray:
        """Parameter of the point of the path nearest to ``q`` (unit of ``s``).

        Parameters
        ----------
        q : array_like, shape (..., 2)
            Points (m).
        bounds : (float, float), optional
            Search only ``s`` in ``[lo, hi]`` (default :attr:`s_range`); points whose nearest
            point lies beyond an end return that end.
        samples : int
            Seed grid over ``bounds``; it must resolve the path's features (the nearest grid
            point must lie in the basin of the true nearest point).
        maxiter : int
            Newton iterations at most.

        Returns
        -------
        ndarray, shape (...)

        Notes
        -----
        Newton on ``f(s) = (p(s) − q)·p'(s) = 0`` with ``f' = |p'|² + (p − q)·p''``, seeded from
        the nearest grid point, each step limited to one grid spacing and clipped to the bounds
        (a gradient step where ``f' <= 0``); it stops when no step exceeds
        ``8 eps max(|lo|, |hi|, hi − lo)``.
        """
        lo, hi = self.s_range if bounds is None else (float(bounds[0]), float(bounds[1]))
        qa = np.asarray(q, dtype=float)
        shape = qa.shape[:-1]
        Q = qa.reshape(-1, 2)
        grid = np.linspace(lo, hi, samples)
        P = self.point(grid)
        idx = np.empty(len(Q), dtype=int)
        for k in range(0, len(Q), 2048):  # chunks bound the (points x samples) memory
            d2 = np.sum((Q[k:k + 2048, None, :] - P[None, :, :]) ** 2, axis=-1)
            idx[k:k + 2048] = np.argmin(d2, axis=1)
        s = grid[idx]
        h = (hi - lo) / (samples - 1)
        tol = 8.0 * _EPS * max(abs(lo), abs(hi), hi - lo)
        for _ in range(maxiter):
            r = self.point(s) - Q
            d1 = self.derivative(s)
            g = _dot(r, d1)
            H = _dot(d1, d1) + _dot(r, self.second_derivative(s))
            step = np.where(H > 0.0, -g / np.where(H > 0.0, H, 1.0), -np.sign(g) * h)
            s_new = np.clip(s + np.clip(step, -h, h), lo, hi)
            moved = np.max(np.abs(s_new - s), initial=0.0)
            s = s_new
            if moved <= tol:
                break
        return s.reshape(shape)


class CircularPath(CentrePath):
    """Circle of radius ``radius`` about ``centre``: the joint path of a four-bar link (exact).

    Parameters
    ----------
    centre : (float, float)
        Centre (m), e.g. the fixed pivot A0.
    radius : float
        Radius (m), e.g. the link length ``l'``; > 0.
    angle0 : float
        Polar angle of the point ``s = 0`` about the centre, CCW from +x (rad). For a
        four-bar link: its direction in the central pose, so that ``s`` is the link rotation.
    angle_range : (float, float)
        ``(s_lo, s_hi)``, parameter range (rad), ``0 < s_hi − s_lo <= 2π``.

    Notes
    -----
    The parameter ``s`` is the CCW rotation about the centre from ``angle0`` (rad); arc length
    is ``radius·s``. The load-bearing normal points away from the centre (outward), so
    ``curvature = +1/radius``.
    """

    def __init__(self, centre: Sequence[float], radius: float, angle0: float = 0.0,
                 angle_range: tuple[float, float] = (-math.pi, math.pi)) -> None:
        cx, cy = (_finite("centre", v, "m") for v in centre)
        self.centre = np.array([cx, cy])
        self.radius = _finite("radius", radius, "m")
        if not self.radius > 0.0:
            raise ValueError(f"radius must be > 0 m, got {radius!r}")
        self.angle0 = _finite("angle0", angle0, "rad")
        lo, hi = (_finite("angle_range", v, "rad") for v in angle_range)
        if not (lo < hi and hi - lo <= 2.0 * math.pi * (1.0 + 4.0 * _EPS)):
            raise ValueError(
                f"angle_range must satisfy s_lo < s_hi <= s_lo + 2π rad, got {angle_range!r}")
        self.s_range = (lo, hi)
        self.load_side_sign = -1.0  # CCW travel: the left normal points to the centre

    def __repr__(self) -> str:
        return (f"CircularPath(centre=({self.centre[0]!r}, {self.centre[1]!r}), "
                f"radius={self.radius!r}, angle0={self.angle0!r}, angle_range={self.s_range!r})")

    def polar_angle(self, s: ArrayLike) -> _FloatArray:
        """Polar angle ``angle0 + s`` about the centre, CCW from +x (rad)."""
        return self.angle0 + np.asarray(s, dtype=float)

    def _e(self, s: ArrayLike) -> _FloatArray:
        a = self.polar_angle(s)
        return np.stack([np.cos(a), np.sin(a)], axis=-1)

    def point(self, s: ArrayLike) -> _FloatArray:
        """``centre + radius (cos φ, sin φ)``, ``φ = angle0 + s`` (m)."""
        return self.centre + self.radius * self._e(s)

    def derivative(self, s: ArrayLike) -> _FloatArray:
        """``radius (−sin φ, cos φ)`` (m/rad)."""
        return self.radius * _rot90(self._e(s))

    def second_derivative(self, s: ArrayLike) -> _FloatArray:
        """``−radius (cos φ, sin φ)`` (m/rad²)."""
        return -self.radius * self._e(s)

    def tangent(self, s: ArrayLike) -> _FloatArray:
        """``(−sin φ, cos φ)`` (dimensionless)."""
        return _rot90(self._e(s))

    def normal(self, s: ArrayLike) -> _FloatArray:
        """``(cos φ, sin φ)``: outward, away from the centre (dimensionless)."""
        return self._e(s)

    def curvature(self, s: ArrayLike) -> _FloatArray:
        """``1/radius`` (1/m)."""
        return np.full(np.shape(s), 1.0 / self.radius)

    def length(self, s0: float, s1: float, *, nodes: int = 64) -> float:
        """``radius (s1 − s0)`` (m)."""
        return self.radius * (s1 - s0)

    def project(self, q: ArrayLike, *, bounds: tuple[float, float] | None = None,
                samples: int = 257, maxiter: int = 60) -> _FloatArray:
        """Exact nearest-point parameter (rad): the polar angle of ``q`` relative to ``angle0``.

        The angle is taken on the branch within ±π of the middle of ``bounds`` (default
        :attr:`s_range`) and clipped to them; on a circle that clip returns the angularly nearer
        end, which is the nearer point. ``samples`` and ``maxiter`` are ignored. The centre
        itself projects to polar angle 0.
        """
        lo, hi = self.s_range if bounds is None else (float(bounds[0]), float(bounds[1]))
        v = np.asarray(q, dtype=float) - self.centre
        mid = 0.5 * (lo + hi)
        s = mid + _wrap(np.arctan2(v[..., 1], v[..., 0]) - self.angle0 - mid)
        return np.clip(s, lo, hi)


class ParametricPath(CentrePath):
    """A path from user callables, with numerical fallbacks for missing derivatives.

    Parameters
    ----------
    fn : callable
        ``fn(s) -> (x, y)`` (m), vectorised over an array ``s`` (a pair of arrays, or an array of
        shape ``s.shape + (2,)``).
    dfn, ddfn : callable, optional
        ``dp/ds`` and ``d²p/ds²`` in the same form. Missing ones come from 5-point central
        differences of the next lower callable (error ``O(h⁴)``), so ``fn`` (and ``dfn``)
        must be defined ``2h`` beyond ``s_range``.
    s_range : (float, float)
        ``(s_lo, s_hi)``, parameter range (unit of ``s``: whatever ``fn`` takes — arc length in
        m, an angle in rad, ...). Required.
    load_side : {"convex", "left", "right"}
        Load-bearing side: ``"convex"`` (default) away from the centre of curvature, which
        requires a curvature of one sign over ``s_range`` (checked on 257 samples); or the
        left/right normal of the tangent along increasing ``s``.
    step : float, optional
        Difference step ``h`` (unit of ``s``); default ``1e-3 (s_hi − s_lo)``, near the optimum
        of truncation ``h⁴`` against rounding ``eps/h²`` for paths that vary on the scale of
        the range.
    """

    def __init__(self, fn: Callable[[Any], Any], dfn: Callable[[Any], Any] | None = None,
                 ddfn: Callable[[Any], Any] | None = None,
                 s_range: tuple[float, float] | None = None, *, load_side: str = "convex",
                 step: float | None = None) -> None:
        if s_range is None:
            raise ValueError("s_range=(s_lo, s_hi) is required for a ParametricPath")
        lo, hi = (_finite("s_range", v, "unit of s") for v in s_range)
        if not lo < hi:
            raise ValueError(f"s_range must have s_lo < s_hi, got {s_range!r}")
        self.s_range = (lo, hi)
        self._fn, self._dfn, self._ddfn = fn, dfn, ddfn
        self.step = 1e-3 * (hi - lo) if step is None else _finite("step", step, "unit of s")
        if not self.step > 0.0:
            raise ValueError(f"step must be > 0, got {step!r}")
        if load_side == "left":
            self.load_side_sign = 1.0
        elif load_side == "right":
            self.load_side_sign = -1.0
        elif load_side == "convex":
            grid = np.linspace(lo, hi, 257)
            kl = _cross(self.derivative(grid), self.second_derivative(grid))
            if not np.all(np.isfinite(kl)) or not (np.all(kl > 0.0) or np.all(kl < 0.0)):
                raise ValueError(
                    "load_side='convex' needs a path curved to one side over s_range (its "
                    "curvature vanishes or changes sign); give load_side='left' or 'right'")
            # the centre of curvature is on the left when turning left: load on the right
            self.load_side_sign = -1.0 if kl[0] > 0.0 else 1.0
        else:
            raise ValueError(f"load_side must be 'convex', 'left' or 'right', got {load_side!r}")
        self.load_side = load_side

    def __repr__(self) -> str:
        return f"ParametricPath(s_range={self.s_range!r}, load_side={self.load_side!r})"

    @staticmethod
    def _diff(f: Callable[[_FloatArray], _FloatArray], s: _FloatArray, h: float) -> _FloatArray:
        """5-point central difference of ``f`` at ``s``."""
        return (f(s - 2 * h) - 8.0 * f(s - h) + 8.0 * f(s + h) - f(s + 2 * h)) / (12.0 * h)

    def point(self, s: ArrayLike) -> _FloatArray:
        """``fn(s)`` (m)."""
        sa = np.asarray(s, dtype=float)
        return _as_points(self._fn(sa), sa)

    def derivative(self, s: ArrayLike) -> _FloatArray:
        """``dfn(s)``, else the 5-point difference of ``fn`` (m per unit of ``s``)."""
        sa = np.asarray(s, dtype=float)
        if self._dfn is not None:
            return _as_points(self._dfn(sa), sa)
        return self._diff(self.point, sa, self.step)

    def second_derivative(self, s: ArrayLike) -> _FloatArray:
        """``ddfn(s)``, else a 5-point difference of ``dfn`` or, without it, the 5-point second
        difference of ``fn`` (m per unit of ``s`` squared)."""
        sa = np.asarray(s, dtype=float)
        if self._ddfn is not None:
            return _as_points(self._ddfn(sa), sa)
        h = self.step
        if self._dfn is not None:
            return self._diff(self.derivative, sa, h)
        f = self.point
        return (-f(sa - 2 * h) + 16.0 * f(sa - h) - 30.0 * f(sa) + 16.0 * f(sa + h)
                - f(sa + 2 * h)) / (12.0 * h * h)


# ----------------------------------------------------------------------------------------------
# Contact results
# ----------------------------------------------------------------------------------------------
class SlotFeature(IntEnum):
    """Which part of the slot outline a roller meets (values of :attr:`SlotContact.feature`)."""

    OUTER = 0
    INNER = 1
    CAP_MIN = 2
    CAP_MAX = 3


class SlotContact(NamedTuple):
    """Contact of a roller with its whole slot (edges and caps), see :meth:`Slot.contact`.

    The slot pushes the roller along ``−normal`` with a force that depends on ``penetration``.
    """

    penetration: _FloatArray
    """Signed penetration (m): > 0 overlap; a roller centred on the path reads 0 (outer edge)."""
    normal: _FloatArray
    """Unit vector, shape (..., 2), from the nearest point of the slot's mid-line to the roller
    centre: the direction in which the roller penetrates (dimensionless)."""
    point: _FloatArray
    """Nearest point of the slot outline along ``normal`` (m), shape (..., 2)."""
    feature: NDArray[np.int_]
    """:class:`SlotFeature` code of that point."""
    parameter: _FloatArray
    """Path parameter of the roller centre's projection, clipped to ``[s_min, s_max]``."""


class EdgeGap(NamedTuple):
    """Penetrations of a roller into both edges of a slot, treated as unbounded offset curves.

    The outer edge pushes the roller along ``−normal``, the inner edge along ``+normal``.
    """

    outer_penetration: _FloatArray
    """Into the outer (load-bearing) edge (m), > 0 overlap; 0 for a centre on the path."""
    inner_penetration: _FloatArray
    """Into the inner edge (m), > 0 overlap; ``−clearance`` for a centre on the path."""
    normal: _FloatArray
    """Load-bearing unit normal at the projection, shape (..., 2); for a circle the unit vector
    from its centre to the roller centre (dimensionless)."""
    outer_point: _FloatArray
    """Contact point on the outer edge (m), shape (..., 2)."""
    inner_point: _FloatArray
    """Contact point on the inner edge (m), shape (..., 2)."""
    parameter: _FloatArray
    """Parameter of the projection on the path; for :func:`circular_slot_gap` the polar angle of
    the roller centre about the circle's centre, CCW from +x, in (−π, π] (rad)."""


class CapGap(NamedTuple):
    """Penetrations of a roller into the two end caps; last-but-one axis: (min end, max end)."""

    penetration: _FloatArray
    """Shape (..., 2) (m). Where ``active``: ``|q − m_end| − c/2`` (> 0 overlap, with ``m_end``
    the cap centre); elsewhere ``−`` the distance of the roller centre inside the end line
    (<= 0), so a penalty law ``max(δ, 0)`` needs no mask."""
    active: NDArray[np.bool_]
    """Shape (..., 2): the roller centre is beyond that end's line, the cap bounds it there."""
    normal: _FloatArray
    """Shape (..., 2, 2): unit vector from the cap centre to the roller centre (the cap pushes
    the roller along its negative) (dimensionless)."""
    point: _FloatArray
    """Shape (..., 2, 2): point of the cap circle along ``normal`` (m)."""


def circular_slot_gap(centre: ArrayLike, path_radius: float, roller_radius: float,
                      clearance: float, roller_centre: ArrayLike) -> EdgeGap:
    """Edge penetrations of a roller in a slot about a circular centre path (exact).

    Parameters
    ----------
    centre : array_like, shape (2,)
        Centre of the path, e.g. A0 (m).
    path_radius : float
        ``l'``, radius of the roller-centre path (m).
    roller_radius : float
        ``r`` (m).
    clearance : float
        ``c`` (m).
    roller_centre : array_like, shape (..., 2)
        Roller centre(s) ``q`` (m).

    Returns
    -------
    EdgeGap
        With ``ρ = |q − centre|`` and ``e = (q − centre)/ρ``: the outer edge (radius ``l' + r``)
        gives ``δ_outer = (ρ + r) − (l' + r) = ρ − l'``, the inner edge (radius ``l' − r − c``)
        gives ``δ_inner = (l' − r − c) − (ρ − r) = l' − c − ρ``; ``normal = e``, contact points
        ``centre + (l' + r) e`` and ``centre + (l' − r − c) e``. Edges are full circles here:
        combine with :func:`circular_cap_gap` (or use :meth:`Slot.contact`) for the ends.
    """
    c0 = np.asarray(centre, dtype=float)
    v = np.asarray(roller_centre, dtype=float) - c0
    rho = _norm(v)
    with np.errstate(invalid="ignore", divide="ignore"):
        e = np.where((rho > 0.0)[..., None], v / rho[..., None], np.array([1.0, 0.0]))
    return EdgeGap(
        outer_penetration=rho - path_radius,
        inner_penetration=path_radius - clearance - rho,
        normal=e,
        outer_point=c0 + (path_radius + roller_radius) * e,
        inner_point=c0 + (path_radius - roller_radius - clearance) * e,
        parameter=np.arctan2(v[..., 1], v[..., 0]),
    )


def circular_cap_gap(centre: ArrayLike, path_radius: float, roller_radius: float,
                     clearance: float, angle_min: float, angle_max: float,
                     roller_centre: ArrayLike) -> CapGap:
    """End-cap penetrations of a roller in a slot about a circular path.

    Parameters
    ----------
    centre, path_radius, roller_radius, clearance, roller_centre
        As :func:`circular_slot_gap` (m).
    angle_min, angle_max : float
        Polar angles of the slot ends about ``centre``, CCW from +x (rad),
        ``0 < angle_max − angle_min < 2π``.

    Returns
    -------
    CapGap

    Notes
    -----
    The caps have radius ``R_c = r + c/2`` and centres ``m = centre + (l' − c/2) e(angle_end)``
    on the slot's mid-line, so the roller penetrates a cap by ``|q − m| + r − R_c =
    |q − m| − c/2``. A cap is active where the roller centre's polar angle ``θ``, taken within
    ±π of the slot's middle angle, is beyond the end angle; inside, the penetration reported is
    ``−ρ sin(min(Δ, π/2))``, minus the distance to the end line (``Δ`` the angle inside).
    """
    c0 = np.asarray(centre, dtype=float)
    q = np.asarray(roller_centre, dtype=float)
    v = q - c0
    rho = _norm(v)
    mid = 0.5 * (angle_min + angle_max)
    th = _wrap(np.arctan2(v[..., 1], v[..., 0]) - mid)  # relative to the middle
    ends = np.array([angle_min, angle_max]) - mid
    beyond = np.stack([th < ends[0], th > ends[1]], axis=-1)
    inside = np.stack([th - ends[0], ends[1] - th], axis=-1)  # >= 0 where not beyond
    ea = np.array([[math.cos(a), math.sin(a)] for a in (angle_min, angle_max)])
    m = c0 + (path_radius - 0.5 * clearance) * ea  # (2, 2) cap centres
    w = q[..., None, :] - m
    d = _norm(w)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where((d > 0.0)[..., None], w / d[..., None], ea)
    pen = np.where(beyond, d - 0.5 * clearance,
                   -rho[..., None] * np.sin(np.minimum(np.abs(inside), 0.5 * np.pi)))
    return CapGap(pen, beyond, u, m + (roller_radius + 0.5 * clearance) * u)


def path_gap(path: CentrePath, roller_radius: float, clearance: float, roller_centre: ArrayLike,
             *, bounds: tuple[float, float] | None = None) -> EdgeGap:
    """Edge penetrations for any :class:`CentrePath`, by nearest-point projection.

    ``s* = path.project(q, bounds=bounds)`` (exact for a circle, Newton otherwise); with the
    signed offset ``h = (q − p(s*))·n(s*)`` (m): ``δ_outer = h``, ``δ_inner = −h − c``, contact
    points ``p + r n`` and ``p − (r + c) n`` at ``s*``. Exact while ``q`` lies within the offset
    curves' reach (``|h| < 1/κ``) and its projection is inside ``bounds``; ``parameter`` is ``s*``
    (unit of ``s``), so the caller can see a clamped projection.
    """
    q = np.asarray(roller_centre, dtype=float)
    s = path.project(q, bounds=bounds)
    p, n = path.point(s), path.normal(s)
    h = _dot(q - p, n)
    return EdgeGap(h, -h - clearance, n, p + roller_radius * n,
                   p - (roller_radius + clearance) * n, s)


# ----------------------------------------------------------------------------------------------
# The slot
# ----------------------------------------------------------------------------------------------
def _atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same directory + os.replace."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                               dir=target.parent if str(target.parent) else ".")
    try:
        from cpva_mbs.fileio import current_umask

        try:  # the permissions of a plain open (0o666 less the umask), not mkstemp's 0o600
            os.fchmod(fd, 0o666 & ~current_umask())
        except OSError:
            pass
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return target


@dataclass(frozen=True, eq=False)
class Slot:
    """A kidney-shaped slot in the rotor, built by :func:`synthesize_slot` (see module notes).

    Attributes
    ----------
    path : CentrePath
        Path of the roller centre.
    roller_radius : float
        ``r`` (m).
    clearance : float
        ``c`` (m): slot width is ``2r + c``.
    s_min, s_max : float
        End parameters (unit of the path's ``s``; rad of link rotation for the four-bar).
    outer_edge : ndarray, shape (N, 2)
        Load-bearing edge ``p + r n`` from ``s_min`` to ``s_max`` (m).
    inner_edge : ndarray, shape (N, 2)
        ``p − (r + c) n`` from ``s_min`` to ``s_max`` (m).
    cap_min : ndarray, shape (M, 2)
        Semicircle of radius ``r + c/2`` at ``s_min``, from the inner edge's end to the outer
        edge's start (m).
    cap_max : ndarray, shape (M, 2)
        Semicircle at ``s_max``, from the outer edge's end to the inner edge's end (m).
    name : str
        Label (``"A"``, ``"B"`` for the four-bar slots).
    """

    path: CentrePath
    roller_radius: float
    clearance: float
    s_min: float
    s_max: float
    outer_edge: _FloatArray
    inner_edge: _FloatArray
    cap_min: _FloatArray
    cap_max: _FloatArray
    name: str = ""

    # Geometry -----------------------------------------------------------------------------------
    @property
    def width(self) -> float:
        """``2r + c`` (m)."""
        return 2.0 * self.roller_radius + self.clearance

    @property
    def cap_radius(self) -> float:
        """``R_c = r + c/2`` (m)."""
        return self.roller_radius + 0.5 * self.clearance

    @property
    def path_length(self) -> float:
        """Arc length of the roller-centre path between the ends (m)."""
        return self.path.length(self.s_min, self.s_max)

    def _circle(self) -> CircularPath:
        if not isinstance(self.path, CircularPath):
            raise ValueError(f"slot {self.name!r} does not follow a CircularPath")
        return self.path

    @property
    def outer_radius(self) -> float:
        """Outer-edge radius ``l' + r`` about the path centre (m); circular paths only."""
        return self._circle().radius + self.roller_radius

    @property
    def inner_radius(self) -> float:
        """Inner-edge radius ``l' − r − c`` about the path centre (m); circular paths only."""
        return self._circle().radius - self.roller_radius - self.clearance

    @property
    def angle_range(self) -> tuple[float, float]:
        """Polar angles of the ends about the path centre, CCW from +x (rad); circular only."""
        c = self._circle()
        return (c.angle0 + self.s_min, c.angle0 + self.s_max)

    def roller_centre(self, s: ArrayLike) -> _FloatArray:
        """Roller centre on the path at parameter ``s`` (m)."""
        return self.path.point(s)

    def mid_line(self, s: ArrayLike) -> _FloatArray:
        """Slot mid-line ``p − (c/2) n`` (m)."""
        return self.path.offset(s, -0.5 * self.clearance)

    def outline(self) -> _FloatArray:
        """The whole kidney as one closed counter-clockwise polygon (m), shape (K, 2).

        Outer edge, cap at ``s_max``, inner edge backwards, cap at ``s_min``; the first point is
        repeated at the end. Reversed if the path's load side makes that order clockwise.
        """
        poly = np.concatenate([self.outer_edge, self.cap_max[1:-1], self.inner_edge[::-1],
                               self.cap_min[1:-1], self.outer_edge[:1]])
        return poly if _signed_area(poly) > 0.0 else poly[::-1].copy()

    def signed_area(self) -> float:
        """Shoelace area of :meth:`outline` (m²), > 0 (counter-clockwise)."""
        return _signed_area(self.outline())

    # Contact ------------------------------------------------------------------------------------
    def contact(self, roller_centre: ArrayLike) -> SlotContact:
        """Penetration of a roller (radius :attr:`roller_radius`) centred at ``roller_centre``.

        Parameters
        ----------
        roller_centre : array_like, shape (..., 2)
            Roller centre(s) ``q`` in the rotor frame (m).

        Returns
        -------
        SlotContact

        Notes
        -----
        The slot is the tube of radius ``R_c = r + c/2`` about the mid-line segment ``m(s)``,
        ``s ∈ [s_min, s_max]``, so the roller penetrates by ``dist(q, m) − c/2``. With the
        projection ``s*`` of ``q`` on the path clipped to the ends and ``h = (q − p(s*))·n(s*)``:
        inside the span ``δ = h`` (outer edge, ``h >= −c/2``) or ``−h − c`` (inner edge); beyond
        an end ``δ = |q − m(s_end)| − c/2`` (cap). ``δ`` is continuous across the ends. Valid
        while ``q`` stays within the path's offset reach, i.e. in or near the slot.
        """
        q = np.asarray(roller_centre, dtype=float)
        path, c, r = self.path, self.clearance, self.roller_radius
        s = path.project(q, bounds=(self.s_min, self.s_max))
        p, n = path.point(s), path.normal(s)
        h = _dot(q - p, n)
        outer = h >= -0.5 * c
        pen = np.where(outer, h, -h - c)
        nrm = np.where(outer[..., None], n, -n)
        feat = np.where(outer, int(SlotFeature.OUTER), int(SlotFeature.INNER))
        at_min, at_max = s <= self.s_min, s >= self.s_max
        at_end = at_min | at_max
        if np.any(at_end):
            w = q - (p - 0.5 * c * n)
            d = _norm(w)
            # "beyond" only if q is past the end line (beyond rounding): on it the edge and cap
            # formulas give the same value, and the edge's feature code is kept
            t = path.tangent(s)
            tol = 64.0 * _EPS * (_norm(q) + r + c)
            past = at_end & (np.where(at_min, -1.0, 1.0) * _dot(w, t) > tol)
            with np.errstate(invalid="ignore", divide="ignore"):
                u = np.where((d > 0.0)[..., None], w / d[..., None], n)
            pen = np.where(past, d - 0.5 * c, pen)
            nrm = np.where(past[..., None], u, nrm)
            feat = np.where(past, np.where(at_min, int(SlotFeature.CAP_MIN),
                                           int(SlotFeature.CAP_MAX)), feat)
        point = p - 0.5 * c * n + (r + 0.5 * c) * nrm
        return SlotContact(pen, nrm, point, feat, s)

    # Export -------------------------------------------------------------------------------------
    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`outline` (closed, first point repeated) as CSV ``x_m,y_m`` (m).

        Written atomically (temporary file + ``os.replace``); returns the path.
        """
        lines = ["x_m,y_m"] + [f"{x:.17g},{y:.17g}" for x, y in self.outline()]
        return _atomic_write_text(path, "\n".join(lines) + "\n")

    def to_svg(self, path: str | os.PathLike[str], **kwargs: Any) -> Path:
        """Write this slot alone as SVG (mm); keyword arguments as :func:`export_svg`."""
        return export_svg([self], path, **kwargs)

    def to_dxf(self, path: str | os.PathLike[str], **kwargs: Any) -> Path:
        """Write this slot alone as ASCII DXF R12 (mm); keyword arguments as :func:`export_dxf`."""
        return export_dxf([self], path, **kwargs)


def _signed_area(poly: _FloatArray) -> float:
    """Shoelace signed area (m²) of a polygon (closing point optional); > 0 counter-clockwise."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def synthesize_slot(path: CentrePath, roller_radius: float, clearance: float, s_min: float,
                    s_max: float, *, points: int = 361, cap_points: int = 61,
                    name: str = "") -> Slot:
    """Build the slot whose load-bearing edge keeps a roller's centre on ``path``.

    Parameters
    ----------
    path : CentrePath
        Roller-centre path.
    roller_radius : float
        ``r`` (m), > 0.
    clearance : float
        ``c`` (m), >= 0: the inner edge is ``r + c`` from the path (slot width ``2r + c``).
    s_min, s_max : float
        End parameters (unit of the path's ``s``), ``s_min < s_max``, inside ``path.s_range``.
        Caps of radius ``r + c/2`` centred on the mid-line there stop the roller centre at them.
    points : int
        Samples of each edge, uniform in ``s`` (>= 2).
    cap_points : int
        Samples of each semicircular cap, endpoints included (>= 3).
    name : str
        Label.

    Returns
    -------
    Slot

    Raises
    ------
    ValueError
        Bad numbers; ``roller_radius + clearance`` not below the path's radius of curvature on
        the inner side (the inner edge, an offset curve, would cusp and self-intersect) — or
        ``roller_radius`` not below it on the load-bearing side where the path bends that way;
        a slot so long that its ends would overlap.

    Notes
    -----
    Curvature is checked at the ``points`` edge samples (exactly constant for a circle).
    Overlap of the ends: mid-line samples more than ``π R_c`` apart along it must be more than
    ``2 R_c`` apart in the plane (for a path curved less than ``1/R_c`` nearby samples cannot
    overlap, by the chord–arc comparison ``chord >= 2ρ sin(σ/2ρ)``).
    """
    r = _finite("roller_radius", roller_radius, "m")
    c = _finite("clearance", clearance, "m")
    s0 = _finite("s_min", s_min, "unit of s")
    s1 = _finite("s_max", s_max, "unit of s")
    if not r > 0.0:
        raise ValueError(f"roller_radius must be > 0 m, got {roller_radius!r}")
    if not c >= 0.0:
        raise ValueError(f"clearance must be >= 0 m, got {clearance!r}")
    if not s0 < s1:
        raise ValueError(f"need s_min < s_max, got s_min = {s0!r}, s_max = {s1!r}")
    lo, hi = path.s_range
    slack = 8.0 * _EPS * max(abs(lo), abs(hi), hi - lo)
    if s0 < lo - slack or s1 > hi + slack:
        raise ValueError(f"[s_min, s_max] = [{s0!r}, {s1!r}] leaves the path's s_range "
                         f"[{lo!r}, {hi!r}]")
    if int(points) != points or points < 2:
        raise ValueError(f"points must be an integer >= 2, got {points!r}")
    if int(cap_points) != cap_points or cap_points < 3:
        raise ValueError(f"cap_points must be an integer >= 3, got {cap_points!r}")

    s = np.linspace(s0, s1, int(points))
    kappa = np.asarray(path.curvature(s), dtype=float)
    if not np.all(np.isfinite(kappa)):
        raise ValueError("the path's curvature is not finite on [s_min, s_max]")
    k_in, k_out = float(np.max(kappa)), float(np.min(kappa))
    if k_in > 0.0 and (r + c) * k_in >= 1.0:
        i = int(np.argmax(kappa))
        raise ValueError(
            f"roller_radius + clearance = {r + c:.6g} m must be smaller than the path's radius "
            f"of curvature on the inner side, {1.0 / k_in:.6g} m (at s = {s[i]:.6g}): the inner "
            "edge would self-intersect")
    if k_out < 0.0 and r * -k_out >= 1.0:
        i = int(np.argmin(kappa))
        raise ValueError(
            f"roller_radius = {r:.6g} m must be smaller than the path's radius of curvature on "
            f"the load-bearing side, {-1.0 / k_out:.6g} m (at s = {s[i]:.6g}): the outer edge "
            "would self-intersect")

    p, n = path.point(s), path.normal(s)
    rc = r + 0.5 * c
    mid = p - 0.5 * c * n
    _check_no_overlap(mid, rc)

    phi = np.linspace(0.0, np.pi, int(cap_points))[:, None]
    t0, t1 = path.tangent(s0), path.tangent(s1)
    # cap_max runs n -> t -> -n (outer end to inner end), cap_min -n -> -t -> n
    cap_max = mid[-1] + rc * (np.cos(phi) * n[-1] + np.sin(phi) * t1)
    cap_min = mid[0] + rc * (-np.cos(phi) * n[0] - np.sin(phi) * t0)
    return Slot(path=path, roller_radius=r, clearance=c, s_min=s0, s_max=s1,
                outer_edge=p + r * n, inner_edge=p - (r + c) * n, cap_min=cap_min,
                cap_max=cap_max, name=name)


def _check_no_overlap(mid: _FloatArray, rc: float) -> None:
    """Raise if the tube of radius ``rc`` (m) about the polyline ``mid`` (m) meets itself."""
    step = max(1, len(mid) // 400)
    m = np.concatenate([mid[::step], mid[-1:]])
    sigma = np.concatenate([[0.0], np.cumsum(_norm(np.diff(m, axis=0)))])
    far = np.abs(sigma[:, None] - sigma[None, :]) > np.pi * rc
    dist = _norm(m[:, None, :] - m[None, :, :])
    bad = far & (dist < 2.0 * rc * (1.0 - 1e-9))
    if np.any(bad):
        i, j = np.argwhere(bad)[0]
        raise ValueError(
            f"the slot would overlap itself: mid-line points {dist[i, j]:.6g} m apart are "
            f"{abs(sigma[i] - sigma[j]):.6g} m apart along it, closer than the slot width "
            f"{2 * rc:.6g} m; shorten [s_min, s_max]")


# ----------------------------------------------------------------------------------------------
# Slots of a trapezoidal four-bar
# ----------------------------------------------------------------------------------------------
class SlotPair(NamedTuple):
    """The two slots of one T-CPVA-equivalent pendulum, in the rotor frame."""

    a: Slot
    """Slot of roller A: centre path the circle of radius ``l'`` about A0, ``s`` = link-A
    rotation ``β`` (rad)."""
    b: Slot
    """Slot of roller B: circle about B0, ``s`` = link-B rotation (``TrapezoidPose
    .link_b_rotation``, rad)."""


def slots_for_trapezoid(geom: TrapezoidGeometry, roller_radius: float, clearance: float, *,
                        max_swing: float | None = None, swing_margin: float = 0.05,
                        min_web: float = 0.0, rotor_radius: float | None = None,
                        points: int = 361, cap_points: int = 61) -> SlotPair:
    """The slots of the roller-in-slot CPVA equivalent to a trapezoidal four-bar.

    Parameters
    ----------
    geom : TrapezoidGeometry
        The four-bar (docs/physics.md §3): A0, B0 = (∓a, r), links of length ``l'``.
    roller_radius : float
        ``r`` (m).
    clearance : float
        ``c`` (m).
    max_swing : float, optional
        Link rotation amplitude the slots must allow (rad), > 0: each link may turn ±max_swing
        from its central pose. For an equivalent swing amplitude ``Φ`` use
        ``max(|beta_min|, |beta_max|)`` of :func:`~cpva_mbs.design.trapezoidal.
        order_amplitude_curve` (the mechanism is symmetric in ``Φ``, not in ``β``).
        Default: the longest travel the mechanism and the rotor allow (see Notes).
    swing_margin : float
        ``m`` (rad of link rotation), >= 0: the stops lie ``m`` beyond ``±max_swing`` and at
        least ``m`` before a toggle (dead point) of :func:`~cpva_mbs.design.trapezoidal.
        swing_limits`, where the four-bar would bifurcate.
    min_web : float
        Least material (m), >= 0, left between slot A and slot B and, with ``rotor_radius``,
        between the slots and the rotor rim. The default 0 only rules out slots that merge;
        a real rotor needs a positive web.
    rotor_radius : float, optional
        Rotor outer radius (m): the slots must stay ``min_web`` inside it.
    points, cap_points : int
        Discretisation, as :func:`synthesize_slot`.

    Returns
    -------
    SlotPair

    Raises
    ------
    ValueError
        Bad numbers; an explicit ``max_swing`` whose slots would overlap each other (or cross
        the rim) — the message gives the largest one that fits; no travel fits at all.

    Notes
    -----
    Slot A: ``CircularPath(A0, l', angle0 = π/2 − α)``, so ``s`` is the rotation ``β`` of link
    A0A and ``pose(geom, β).A`` lies on it. With ``(β_lo, β_hi) = swing_limits(geom)`` shrunk by
    ``m`` at each toggle to ``[u_lo, u_hi]``, its ends are ``[max(u_lo, −t), min(u_hi, t)]``
    with ``t = max_swing + m``. Without ``max_swing``, ``t`` is the largest value (at most
    ``max(−u_lo, u_hi)``, found by bisection to 1e-9 rad) for which the slots keep ``min_web``
    apart and inside the rim; a side without a toggle (double crank, limit ±π) then needs
    that bound to exist, else ``max_swing`` is required. Slot B is the mirror image of slot A
    about the y axis: ``CircularPath(B0, l', angle0 = π/2 + α)`` with ends ``[−s_max, −s_min]``
    of A; its ``s`` is the rotation of link B0B. The mirror symmetry of the mechanism maps the
    pose at link-A rotation β to one at link-B rotation −β, and ``swing_limits`` is consistent
    with it (the poses at the two limits are mirror images), so the pair is symmetric. A
    pendulum's travel ends when either roller reaches its cap.

    The overlap check measures the distance from 1001 samples of A's mid-line to B's mid-line
    arc (exact projection), minus the slot width ``2r + c``; the rim check uses the farthest
    of the same samples plus ``r + c/2``.
    """
    m = _finite("swing_margin", swing_margin, "rad")
    if not m >= 0.0:
        raise ValueError(f"swing_margin must be >= 0 rad, got {swing_margin!r}")
    web = _finite("min_web", min_web, "m")
    if not web >= 0.0:
        raise ValueError(f"min_web must be >= 0 m, got {min_web!r}")
    rim = None if rotor_radius is None else _finite("rotor_radius", rotor_radius, "m")
    r_, c_ = _finite("roller_radius", roller_radius, "m"), _finite("clearance", clearance, "m")
    if not r_ > 0.0:
        raise ValueError(f"roller_radius must be > 0 m, got {roller_radius!r}")
    if not c_ >= 0.0:
        raise ValueError(f"clearance must be >= 0 m, got {clearance!r}")
    lo, hi = swing_limits(geom)
    # a side capped at ±π has no toggle (double crank): nothing to keep away from there
    lo_t, hi_t = lo > -math.pi, hi < math.pi
    u_lo, u_hi = (lo + m if lo_t else lo), (hi - m if hi_t else hi)
    if not u_lo < 0.0 < u_hi:
        raise ValueError(
            f"swing_margin = {m:.6g} rad leaves no travel inside the swing limits "
            f"[{lo:.6g}, {hi:.6g}] rad")
    a, lk, al, r = geom.half_chord, geom.link_length, geom.link_angle, geom.chord_distance
    path_a = CircularPath((-a, r), lk, 0.5 * math.pi - al)
    path_b = CircularPath((a, r), lk, 0.5 * math.pi + al)
    rc = r_ + 0.5 * c_

    def ends(t: float) -> tuple[float, float]:
        return max(u_lo, -t), min(u_hi, t)

    def fits(t: float) -> tuple[bool, float, float]:
        """(fits, web between the slots (m), rim web (m)) for the travel bound t (rad)."""
        s0, s1 = ends(t)
        s = np.linspace(s0, s1, 1001)
        ma = path_a.offset(s, -0.5 * c_)
        sb = path_b.project(ma, bounds=(-s1, -s0))
        gap = float(np.min(_norm(ma - path_b.offset(sb, -0.5 * c_)))) - 2.0 * rc
        rim_gap = math.inf if rim is None else rim - (float(np.max(_norm(ma))) + rc)
        return (gap >= web and rim_gap >= web), gap, rim_gap

    if max_swing is not None:
        ms = _finite("max_swing", max_swing, "rad")
        if not ms > 0.0:
            raise ValueError(f"max_swing must be > 0 rad, got {max_swing!r}")
        t = ms + m
    else:
        t = max(-u_lo, u_hi)
    ok, gap, rim_gap = fits(t)
    if not ok:
        ok0, gap0, rim0 = fits(1e-9)
        if not ok0:
            raise ValueError(
                f"no travel fits: at the central pose the slots are {gap0:.6g} m apart and "
                f"{rim0:.6g} m inside the rim, less than min_web = {web:.6g} m")
        t_ok, t_bad = 1e-9, t
        while t_bad - t_ok > 1e-9:
            t_mid = 0.5 * (t_ok + t_bad)
            t_ok, t_bad = (t_mid, t_bad) if fits(t_mid)[0] else (t_ok, t_mid)
        if max_swing is not None:
            raise ValueError(
                f"max_swing = {max_swing:.6g} rad makes slots A and B {gap:.6g} m apart and "
                f"{rim_gap:.6g} m inside the rim (min_web = {web:.6g} m): the largest "
                f"max_swing that fits is {t_ok - m:.6g} rad (with swing_margin = {m:.6g} rad)")
        t = t_ok
    elif max_swing is None and not (lo_t and hi_t):
        raise ValueError(
            f"this {geom.morphology} four-bar has no toggle on "
            f"{'either side' if not (lo_t or hi_t) else 'one side'} (swing limits "
            f"[{lo:.6g}, {hi:.6g}] rad) and its slots do not limit the travel: give max_swing "
            "(rad of link rotation)")
    s_lo, s_hi = ends(t)
    kw = dict(points=points, cap_points=cap_points)
    return SlotPair(
        synthesize_slot(path_a, roller_radius, clearance, s_lo, s_hi, name="A", **kw),
        synthesize_slot(path_b, roller_radius, clearance, -s_hi, -s_lo, name="B", **kw),
    )


# ----------------------------------------------------------------------------------------------
# Export
# ----------------------------------------------------------------------------------------------
def _copies(slots: Iterable[Slot], copies: int) -> list[tuple[str, _FloatArray, _FloatArray]]:
    """(label, outline, centre path) of each slot, rotated into ``copies`` evenly spaced seats."""
    if int(copies) != copies or copies < 1:
        raise ValueError(f"copies must be an integer >= 1, got {copies!r}")
    out = []
    for k in range(int(copies)):
        ang = 2.0 * math.pi * k / copies
        rot = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
        for i, sl in enumerate(slots):
            centre = sl.path.point(np.linspace(sl.s_min, sl.s_max, len(sl.outer_edge)))
            label = f"{sl.name or i}-{k}" if copies > 1 else f"{sl.name or i}"
            out.append((label, sl.outline() @ rot.T, centre @ rot.T))
    return out


def export_svg(slots: Iterable[Slot], path: str | os.PathLike[str], *,
               rotor_radius: float | None = None, scale: float = 1.0, copies: int = 1,
               show_paths: bool = True, margin: float = 0.005) -> Path:
    """Write a standalone SVG of the rotor disc and the slots (drawing units mm).

    Parameters
    ----------
    slots : iterable of Slot
        E.g. a :class:`SlotPair`.
    path : path-like
        Output file, written atomically (temporary file + ``os.replace``).
    rotor_radius : float, optional
        Rotor outline radius (m), drawn as a circle about the origin (the rotor axis).
    scale : float
        Print scale: ``width``/``height`` are ``scale`` times the true size in mm (1 = 1:1).
    copies : int
        Pendulum seats evenly spaced about the axis (e.g. 2 for a symmetric pair); each gets a
        rotated copy of ``slots``.
    show_paths : bool
        Also draw the roller-centre paths (dashed polylines).
    margin : float
        Border around the drawing (m).

    Returns
    -------
    Path

    Notes
    -----
    ``viewBox`` is in mm with SVG's y axis down, so ``y_svg = −y_mm``. Each slot is a
    ``<polygon id="slot-…">`` whose points are :meth:`Slot.outline` without the repeated
    closing point (a polygon closes itself).
    """
    if not (scale > 0 and math.isfinite(scale)):
        raise ValueError(f"scale must be > 0, got {scale!r}")
    items = _copies(list(slots), copies)
    pts = [o for _, o, _ in items]
    if rotor_radius is not None:
        R = _finite("rotor_radius", rotor_radius, "m")
        pts.append(np.array([[-R, -R], [R, R]]))
    if not pts:
        raise ValueError("nothing to draw: no slots and no rotor_radius")
    allp = np.concatenate(pts) * 1e3
    x0, y0 = allp.min(axis=0) - margin * 1e3
    x1, y1 = allp.max(axis=0) + margin * 1e3
    w, h = x1 - x0, y1 - y0

    def fmt(a: _FloatArray) -> str:
        return " ".join(f"{x * 1e3:.6f},{-y * 1e3:.6f}" for x, y in a)

    body = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{w * scale:.6f}mm" '
        f'height="{h * scale:.6f}mm" viewBox="{x0:.6f} {-y1:.6f} {w:.6f} {h:.6f}">',
        "<title>CS-CPVA rotor slots (mm, rotor frame, y up)</title>",
        '<g fill="none" stroke="black" stroke-width="0.1">',
    ]
    if rotor_radius is not None:
        body.append(f'<circle id="rotor" cx="0" cy="0" r="{rotor_radius * 1e3:.6f}"/>')
    body.append('<path id="axis" d="M -2 0 L 2 0 M 0 -2 L 0 2" stroke="gray"/>')
    for label, outline, centre in items:
        lab = escape(label, {'"': "&quot;"})
        body.append(f'<polygon id="slot-{lab}" points="{fmt(outline[:-1])}"/>')
        if show_paths:
            body.append(f'<polyline id="path-{lab}" stroke="blue" stroke-dasharray="1 0.5" '
                        f'stroke-width="0.05" points="{fmt(centre)}"/>')
    body += ["</g>", "</svg>"]
    return _atomic_write_text(path, "\n".join(body) + "\n")


def export_dxf(slots: Iterable[Slot], path: str | os.PathLike[str], *,
               rotor_radius: float | None = None, copies: int = 1) -> Path:
    """Write the slots (and rotor circle) as a minimal ASCII DXF R12 file, in mm.

    Each slot outline is a closed ``POLYLINE`` (flag 70 = 1) of ``VERTEX`` entities followed by
    ``SEQEND`` on layer ``SLOTS`` — R12 has no ``LWPOLYLINE`` (R14+), and every DXF reader
    takes this form. The rotor is a ``CIRCLE`` on layer ``ROTOR``. Written atomically. DXF R12
    carries no unit: the numbers are mm. ``copies`` as :func:`export_svg`.
    """
    rows: list[str] = ["0", "SECTION", "2", "HEADER", "9", "$ACADVER", "1", "AC1009",
                       "0", "ENDSEC", "0", "SECTION", "2", "ENTITIES"]
    for _, outline, _ in _copies(list(slots), copies):
        rows += ["0", "POLYLINE", "8", "SLOTS", "66", "1", "70", "1",
                 "10", "0.0", "20", "0.0", "30", "0.0"]
        for x, y in outline[:-1] * 1e3:
            rows += ["0", "VERTEX", "8", "SLOTS", "10", f"{x:.6f}", "20", f"{y:.6f}",
                     "30", "0.0"]
        rows += ["0", "SEQEND", "8", "SLOTS"]
    if rotor_radius is not None:
        R = _finite("rotor_radius", rotor_radius, "m")
        rows += ["0", "CIRCLE", "8", "ROTOR", "10", "0.0", "20", "0.0", "30", "0.0",
                 "40", f"{R * 1e3:.6f}"]
    rows += ["0", "ENDSEC", "0", "EOF"]
    return _atomic_write_text(path, "\n".join(rows) + "\n")


# ----------------------------------------------------------------------------------------------
# Plot
# ----------------------------------------------------------------------------------------------
def _axes(ax: Any) -> Any:
    """Given Axes, or new ones on a pyplot-free Figure (works without a display)."""
    if ax is not None:
        return ax
    from matplotlib.figure import Figure  # lazy: geometry must not need matplotlib

    return Figure(figsize=(6.4, 6.4)).add_subplot()


def plot_slots(slots: Iterable[Slot], *, geom: TrapezoidGeometry | None = None,
               rotor_radius: float | None = None,
               pendulum_pose_betas: Sequence[float] | None = None, ax: Any = None,
               show_paths: bool = True, title: str | None = None) -> Any:
    """Draw the rotor outline, slots, centre paths, rollers and (with ``geom``) the pendulum.

    Parameters
    ----------
    slots : iterable of Slot
    geom : TrapezoidGeometry, optional
        Draws the four-bar (pivots, links, coupler, G) and the rollers at A and B from
        :func:`~cpva_mbs.design.trapezoidal.pose` for each β; each roller takes the radius of
        the slot whose path it is nearest to.
    rotor_radius : float, optional
        Rotor outline radius (m).
    pendulum_pose_betas : sequence of float, optional
        Link-A rotations β (rad) to draw; poses that cannot close are skipped. Default: the
        ends and the middle ``0`` of the slot named ``"A"`` (else the first slot). Without
        ``geom``, each slot's roller is drawn at its ends and its middle instead.
    ax : matplotlib Axes, optional
        Drawn into; default new Axes on a pyplot-free Figure (Agg-safe).
    show_paths : bool
        Draw the roller-centre paths (dashed) over each slot's range.
    title : str, optional
        Axes title (default ``"CS-CPVA slots (rotor frame)"``); name the model here.

    Returns
    -------
    matplotlib Axes
        Axes in mm, equal aspect.
    """
    from matplotlib.patches import Circle, Polygon

    ax = _axes(ax)
    sl = list(slots)
    mm = 1e3
    if rotor_radius is not None:
        ax.add_patch(Circle((0.0, 0.0), rotor_radius * mm, fill=False, color="0.3", lw=1.2))
    ax.plot([0.0], [0.0], "+", color="0.3")
    for s in sl:
        ax.add_patch(Polygon(s.outline() * mm, closed=True, facecolor="0.92",
                             edgecolor="k", lw=1.0))
        if show_paths:
            c = s.path.point(np.linspace(s.s_min, s.s_max, 200)) * mm
            ax.plot(c[:, 0], c[:, 1], "--", color="tab:blue", lw=0.8)

    def add_roller(q: _FloatArray, radius: float, color: str) -> None:
        ax.add_patch(Circle(tuple(q * mm), radius * mm, fill=False, color=color, lw=0.9))
        ax.plot([q[0] * mm], [q[1] * mm], ".", color=color, ms=3)

    if geom is not None and sl:
        ref = next((s for s in sl if s.name == "A"), sl[0])
        betas = ((ref.s_min, 0.0, ref.s_max) if pendulum_pose_betas is None
                 else tuple(pendulum_pose_betas))
        a, r = geom.half_chord, geom.chord_distance
        A0, B0 = np.array([-a, r]), np.array([a, r])
        ax.plot([A0[0] * mm, B0[0] * mm], [A0[1] * mm, B0[1] * mm], "o", color="k", ms=4)
        colors = ("tab:red", "tab:green", "tab:orange", "tab:purple", "tab:brown")
        for k, beta in enumerate(betas):
            ps = pose(geom, float(beta), strict=False)
            if not bool(ps.valid):
                continue
            col = colors[k % len(colors)]
            A, B, G = ps.A, ps.B, ps.G
            for piv, q in ((A0, A), (B0, B)):
                ax.plot([piv[0] * mm, q[0] * mm], [piv[1] * mm, q[1] * mm], ":", color=col,
                        lw=0.8)
                dist = [float(np.abs(_norm(q - s.path.point(s.path.project(q))))) for s in sl]
                add_roller(q, sl[int(np.argmin(dist))].roller_radius, col)
            M = 0.5 * (A + B)
            ax.plot([A[0] * mm, B[0] * mm], [A[1] * mm, B[1] * mm], "-", color=col, lw=1.5,
                    label=f"pendulum at β = {float(beta):.3g} rad")
            ax.plot([M[0] * mm, G[0] * mm], [M[1] * mm, G[1] * mm], "-", color=col, lw=0.8)
            ax.plot([G[0] * mm], [G[1] * mm], "s", color=col, ms=4)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="center", fontsize="small")
    else:
        for s in sl:
            for par in (s.s_min, 0.5 * (s.s_min + s.s_max), s.s_max):
                add_roller(s.path.point(par), s.roller_radius, "tab:red")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title if title is not None else "CS-CPVA slots (rotor frame)", fontsize=10)
    ax.grid(True, alpha=0.3)
    return ax
