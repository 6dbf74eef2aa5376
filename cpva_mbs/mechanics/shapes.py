"""Pure-data drawing primitives of the mechanism: what each morphology and rotor says it looks
like in a pose (:meth:`cpva_mbs.components.morphologies.AbsorberGroup.mechanism_shapes`,
:meth:`cpva_mbs.components.rotors.base.Rotor.mechanism_shapes`), drawn by :mod:`cpva_mbs.plots.mechanism`.

Every point is in metres in the ROTOR frame (origin on the rotor axis, the first pendulum of a
group with ``angle_offset = 0`` on the +y axis, docs/theory.md §1). No Matplotlib here: the
geometry is tested without drawing it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

__all__ = ["KINDS", "ROLES", "Shape", "circle", "place", "plate", "polygon", "polyline", "rotate_points"]

KINDS = ("polyline", "polygon", "circle")
"""``polyline``: an open chain of points; ``polygon``: a closed outline (first point not
repeated); ``circle``: one centre point and a radius."""

ROLES = ("rotor", "body", "link", "roller", "slot", "path", "stop", "pivot", "flywheel")
"""What a shape is: the rotor outline (and its reference mark), a pendulum body, a link of a
four-bar or a point-mass rod, a roller, a slot outline (edges and end caps), a roller-centre
path, a stop (a slot's end cap, where the travel ends), a joint (fixed or on a body), a part of
a dual-mass flywheel."""


@dataclass(frozen=True, eq=False)
class Shape:
    """One drawn element of the mechanism (SI units, rotor frame).

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    points : ndarray, shape (k, 2)
        m. A circle has one point, its centre; a polyline at least 2, a polygon at least 3.
    role : str
        One of :data:`ROLES`.
    tag : str
        A name: for a roller its signal prefix in ``Result.extra`` (``"roller_slot[0].0.A"``:
        ``<roller>.contact_state`` is its contact state), for a slot ``"slot A"``, for a DMF
        part ``"primary"``, ``"secondary"`` or ``"arc spring"``; may be empty.
    radius : float
        Circle radius, m (> 0 for a circle, 0 otherwise).
    """

    kind: str
    points: np.ndarray
    role: str
    tag: str = ""
    radius: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Shape.kind: expected one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.role not in ROLES:
            raise ValueError(f"Shape.role: expected one of {', '.join(ROLES)}, got {self.role!r}")
        pts = np.array(self.points, dtype=float)
        if pts.shape == (2,):
            pts = pts.reshape(1, 2)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"Shape.points: expected an array of shape (k, 2) (m), got shape {pts.shape}")
        least = {"circle": 1, "polyline": 2, "polygon": 3}[self.kind]
        if self.kind == "circle" and len(pts) != 1 or len(pts) < least:
            raise ValueError(f"Shape.points: a {self.kind} needs {'exactly' if self.kind == 'circle' else 'at least'} "
                             f"{least} point(s) (m), got {len(pts)}")
        if not np.all(np.isfinite(pts)):
            raise ValueError(f"Shape.points: expected finite coordinates (m) for the {self.role} {self.tag!r}")
        radius = float(self.radius)
        if self.kind == "circle" and not (math.isfinite(radius) and radius > 0.0):
            raise ValueError(f"Shape.radius: expected a circle radius > 0 m, got {self.radius!r}")
        if self.kind != "circle" and radius != 0.0:
            raise ValueError(f"Shape.radius: only a circle has a radius, got {self.radius!r} for a {self.kind}")
        pts.flags.writeable = False
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "radius", radius)

    @property
    def centre(self) -> np.ndarray:
        """A circle's centre (m), shape (2,)."""
        return self.points[0]

    def rotated(self, angle: float) -> "Shape":
        """This shape turned counter-clockwise about the rotor axis by ``angle`` (rad)."""
        return Shape(self.kind, rotate_points(self.points, angle), self.role, self.tag, self.radius)

    def extent(self) -> float:
        """Largest distance of the shape from the rotor axis, m."""
        return float(np.max(np.hypot(self.points[:, 0], self.points[:, 1]))) + self.radius


def rotate_points(points, angle: float) -> np.ndarray:
    """``points`` (m, shape (..., 2)) turned counter-clockwise about the origin by ``angle`` (rad)."""
    p = np.asarray(points, dtype=float)
    c, s = math.cos(angle), math.sin(angle)
    return np.stack([c * p[..., 0] - s * p[..., 1], s * p[..., 0] + c * p[..., 1]], axis=-1)


def place(shapes: Iterable[Shape], angle: float) -> list[Shape]:
    """Shapes drawn in a pendulum's own frame (radial line +y) placed at its angular position
    ``angle`` (rad, CCW from +y: :meth:`~cpva_mbs.components.morphologies.AbsorberGroup.pendulum_angles`)."""
    return [s.rotated(angle) for s in shapes]


def circle(centre: Sequence[float], radius: float, role: str, tag: str = "") -> Shape:
    """A circle of ``radius`` (m) about ``centre`` (m)."""
    return Shape("circle", np.asarray(centre, dtype=float).reshape(1, 2), role, tag, radius)


def polyline(points, role: str, tag: str = "") -> Shape:
    """An open chain through ``points`` (m, shape (k, 2))."""
    return Shape("polyline", points, role, tag)


def polygon(points, role: str, tag: str = "") -> Shape:
    """A closed outline through ``points`` (m, shape (k, 2); a repeated last point is dropped)."""
    p = np.asarray(points, dtype=float)
    if len(p) > 3 and np.array_equal(p[0], p[-1]):
        p = p[:-1]
    return Shape("polygon", p, role, tag)


PLATE_THICKNESS = 0.2
"""Thickness of a drawn pendulum plate whose centre of mass lies on its joint line, as a
fraction of the joints' distance (a drawing size, not a model quantity)."""


def plate(a: Sequence[float], b: Sequence[float], g: Sequence[float], role: str = "body", tag: str = "") -> Shape:
    """A pendulum body drawn as a plate (m): the rectangle with the edge ``a``-``b`` (its joints)
    whose centroid is the centre of mass ``g`` (``g`` on the perpendicular bisector of ``a``-``b``,
    as in every symmetric pendulum here). When ``g`` is on the edge itself the plate is
    :data:`PLATE_THICKNESS` of ``|ab|`` thick, centred on it."""
    a, b, g = (np.asarray(v, dtype=float) for v in (a, b, g))
    m = 0.5 * (a + b)
    half = g - m
    if np.hypot(*half) < 1e-9 * max(np.hypot(*(b - a)), 1e-300):
        u = (b - a) / np.hypot(*(b - a))
        n = 0.5 * PLATE_THICKNESS * np.hypot(*(b - a)) * np.array([-u[1], u[0]])
        return polygon([a - n, b - n, b + n, a + n], role, tag)
    return polygon([a, b, b + 2.0 * half, a + 2.0 * half], role, tag)
