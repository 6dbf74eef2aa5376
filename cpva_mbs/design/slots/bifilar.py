"""Which two slots carry a bifilar roller pendulum? The slots of a body in curvilinear
translation whose two rollers' mid-point follows one centre path (e.g. a
:class:`~cpva_mbs.design.slots.denman.DenmanPath`): :func:`bifilar_slots`.

The body never rotates, so each roller centre follows the mid-point path translated by a
constant vector, ``p(s) ± h e_t`` (``h`` the half spacing of the rollers, ``e_t`` the unit
direction of their spacing, fixed in the rotor frame). Each translated path is a
:class:`TranslatedPath` (a :class:`~cpva_mbs.design.slots.paths.ParametricPath`) with the same
derivatives, curvature and load-bearing side as ``p``, and each slot is :func:`~cpva_mbs.design.slots.synthesis.synthesize_slot`
of it: load-bearing (outer) edge ``r`` from the roller-centre path on the side of the path's
normal, inner edge ``r + c`` on the other side, end caps at ``s_min``/``s_max``.

SI units (m; ``s`` in the unit of the path's parameter, the arc length in m for a DenmanPath).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cpva_mbs.design.slots._vectors import _finite, _norm
from cpva_mbs.design.slots.paths import CentrePath, ParametricPath
from cpva_mbs.design.slots.synthesis import Slot, synthesize_slot

__all__ = ["TranslatedPath", "bifilar_slots", "slot_separation", "translated_path"]

_FloatArray = NDArray[np.float64]


class TranslatedPath(ParametricPath):
    """``p(s) + shift``: a :class:`ParametricPath` that hands every derived quantity (tangent,
    load-bearing normal, curvature, speed, arc length, projection) to the base path, so the
    exact formulas of e.g. a :class:`~cpva_mbs.design.slots.denman.DenmanPath` carry over (a
    translation changes none of them; the projection of ``q`` is that of ``q − shift``).

    Parameters
    ----------
    base : CentrePath
        The path ``p(s)``; the translate keeps its parameter, ``s_range`` and load side.
    shift : (float, float)
        Constant translation (m).
    """

    def __init__(self, base: CentrePath, shift: Sequence[float]) -> None:
        dx, dy = (_finite("shift", v, "m") for v in shift)
        self.base = base
        self.shift = np.array([dx, dy])
        side = "left" if base.load_side_sign > 0.0 else "right"
        super().__init__(self._shifted, base.derivative, base.second_derivative, s_range=base.s_range,
                         load_side=side)

    def __repr__(self) -> str:
        return f"TranslatedPath({self.base!r}, shift=({self.shift[0]!r}, {self.shift[1]!r}))"

    def _shifted(self, s: ArrayLike) -> _FloatArray:
        return self.base.point(s) + self.shift

    def tangent(self, s: ArrayLike) -> _FloatArray:
        """The base path's unit tangent (dimensionless)."""
        return self.base.tangent(s)

    def normal(self, s: ArrayLike) -> _FloatArray:
        """The base path's load-bearing normal (dimensionless)."""
        return self.base.normal(s)

    def curvature(self, s: ArrayLike) -> _FloatArray:
        """The base path's signed curvature (1/m)."""
        return self.base.curvature(s)

    def speed(self, s: ArrayLike) -> _FloatArray:
        """The base path's ``|dp/ds|`` (m per unit of ``s``)."""
        return self.base.speed(s)

    def length(self, s0: float, s1: float, *, nodes: int = 64) -> float:
        """The base path's arc length between ``s0`` and ``s1`` (m)."""
        return self.base.length(s0, s1, nodes=nodes)

    def project(self, q: ArrayLike, *, bounds: tuple[float, float] | None = None,
                samples: int = 257, maxiter: int = 60) -> _FloatArray:
        """The base path's projection of ``q − shift`` (unit of ``s``)."""
        return self.base.project(np.asarray(q, dtype=float) - self.shift, bounds=bounds,
                                 samples=samples, maxiter=maxiter)


def translated_path(path: CentrePath, shift: Sequence[float]) -> TranslatedPath:
    """``p(s) + shift`` (m) as a :class:`TranslatedPath` (a :class:`ParametricPath` with the
    exact derived quantities of ``path``)."""
    return TranslatedPath(path, shift)


def _spacing_direction(path: CentrePath, direction: Sequence[float] | None) -> _FloatArray:
    """Unit vector ``e_t`` of the roller spacing (dimensionless)."""
    if direction is None:
        lo, hi = path.s_range
        return np.asarray(path.tangent(0.5 * (lo + hi)), dtype=float)
    ex, ey = (_finite("direction", v, "dimensionless") for v in direction)
    length = float(np.hypot(ex, ey))
    if not length > 0.0:
        raise ValueError(f"direction must be a non-zero (x, y) vector, got {direction!r}")
    return np.array([ex, ey]) / length


def bifilar_slots(path: CentrePath, half_spacing: float, roller_radius: float, clearance: float,
                  s_min: float, s_max: float, *, name_prefix: str = "slot",
                  direction: Sequence[float] | None = None, points: int = 361,
                  cap_points: int = 61, allow_overlap: bool = False) -> tuple[Slot, Slot]:
    """The two rotor slots of a bifilar pendulum whose rollers' mid-point follows ``path``.

    Parameters
    ----------
    path : CentrePath
        Path ``p(s)`` of the mid-point between the two roller centres (rotor frame, m), e.g.
        :meth:`cpva_mbs.components.morphologies.roller_path.RollerPathGroup.path`.
    half_spacing : float
        ``h`` (m), > 0: each roller centre is ``h`` from the mid-point along ``e_t``.
    roller_radius : float
        ``r`` (m), > 0.
    clearance : float
        ``c`` (m), ``0 <= c < r``: each slot is ``2r + c`` wide (the inner edge is ``r + c``
        from the roller-centre path).
    s_min, s_max : float
        End parameters of both slots (unit of the path's ``s``; for a roller-path group
        ``∓max_travel``, m of arc length), ``s_min < s_max`` inside ``path.s_range``: the
        rollers travel together, so both slots end at the same ``s``.
    name_prefix : str
        The slots are named ``f"{name_prefix} A"`` and ``f"{name_prefix} B"``.
    direction : (float, float), optional
        ``e_t``, the direction of the roller spacing in the rotor frame (normalised here).
        Default: the path's unit tangent at the middle of its ``s_range`` — for a
        :class:`~cpva_mbs.design.slots.denman.DenmanPath` the vertex tangent, counter-clockwise
        about the axis: ``(−1, 0)`` for the radial line ``+y``, the ``e_t`` of
        :mod:`cpva_mbs.components.morphologies.roller_path`.
    points, cap_points : int
        Samples of each edge and cap, as :func:`synthesize_slot`.
    allow_overlap : bool
        Return the slots even when they overlap (to draw a flawed design; the caller should
        then warn, e.g. with :func:`slot_separation`). Overlapping cut-outs merge into one, and
        the load-bearing edge of each slot is lost where the other slot cuts through it.

    Returns
    -------
    (Slot, Slot)
        Slot A, whose roller centre follows ``p(s) + h e_t``, and slot B, ``p(s) − h e_t``.
        For a DenmanPath with the default direction slot A is the one ahead counter-clockwise
        about the axis.

    Raises
    ------
    ValueError
        ``half_spacing <= 0``; ``clearance`` negative or not below ``roller_radius``; the two
        slots overlapping (``half_spacing`` too small for the slot width and travel), unless
        ``allow_overlap``; and everything
        :func:`synthesize_slot` rejects (curvature, ends, self-overlap).
    """
    h = _finite("half_spacing", half_spacing, "m")
    r = _finite("roller_radius", roller_radius, "m")
    c = _finite("clearance", clearance, "m")
    if not h > 0.0:
        raise ValueError(f"half_spacing must be > 0 m, got {half_spacing!r}")
    if not r > 0.0:
        raise ValueError(f"roller_radius must be > 0 m, got {roller_radius!r}")
    if not 0.0 <= c < r:
        raise ValueError(f"clearance must be >= 0 m and smaller than roller_radius = {r!r} m, "
                         f"got {clearance!r}")
    e_t = _spacing_direction(path, direction)
    slots = tuple(
        synthesize_slot(translated_path(path, sign * h * e_t), r, c, s_min, s_max, points=points,
                        cap_points=cap_points, name=f"{name_prefix} {tag}")
        for tag, sign in (("A", 1.0), ("B", -1.0)))
    gap = slot_separation(slots[0], slots[1])
    if not allow_overlap and not gap > 0.0:
        raise ValueError(
            f"half_spacing = {h:.6g} m is too small for this travel: the two slots overlap by "
            f"{-gap:.6g} m (their cut-outs meet; increase half_spacing or shorten "
            "[s_min, s_max])")
    return slots[0], slots[1]


def neighbour_separation(slots: Sequence[Slot], angle: float, *, samples: int = 401) -> float:
    """Smallest distance between the cut-outs of one pendulum's ``slots`` and those of its
    neighbour (m), the same slots turned by ``angle`` (rad) about the rotor axis, the origin of
    the pendulum frame; <= 0 when they overlap (the carrier would lose the load-bearing edges
    between them). Tubes about the mid-lines as in :func:`slot_separation`."""
    c, s = float(np.cos(angle)), float(np.sin(angle))
    turn = np.array([[c, -s], [s, c]])
    lines = [slot.mid_line(np.linspace(slot.s_min, slot.s_max, int(samples))) for slot in slots]
    best = np.inf
    for a, ma in zip(slots, lines):
        for b, mb in zip(slots, lines):
            dist = _norm(ma[:, None, :] - (mb @ turn.T)[None, :, :])
            best = min(best, float(np.min(dist)) - (a.cap_radius + b.cap_radius))
    return best


def slot_separation(a: Slot, b: Slot, *, samples: int = 401) -> float:
    """Smallest distance between the cut-outs of two slots (m); <= 0 when they overlap.

    Each slot is the tube of radius ``R_c = r + c/2`` about its mid-line segment, so the gap is
    ``min |m_a(s) − m_b(s')| − R_c,a − R_c,b`` over ``samples`` mid-line points of each,
    uniform in ``s`` (an overestimate by less than one sample spacing, far below the
    slot width: the nearest pair of samples is at most half a sample spacing along each
    mid-line from the true nearest points).
    """
    ma = a.mid_line(np.linspace(a.s_min, a.s_max, int(samples)))
    mb = b.mid_line(np.linspace(b.s_min, b.s_max, int(samples)))
    dist = _norm(ma[:, None, :] - mb[None, :, :])
    return float(np.min(dist)) - (a.cap_radius + b.cap_radius)
