"""Generalised gravity forces of a :class:`~cpva_mbs.mechanics.TreeSystem` in a uniform field.

The field ``g = (g_x, g_y)`` (m/s^2, ground frame; :attr:`TreeSystem.gravity`) has the
potential ``V = -sum_k m_k g . r_k`` over the tree's links (``r_k``: a link's centre of mass in
the ground frame) and ``V = -g . R(theta_c) S(s)`` for a :class:`~cpva_mbs.mechanics.PoseBody`
(``S``: its first mass moment in the carrier frame, :class:`~cpva_mbs.mechanics.MomentPolynomials`;
``theta_c = sum c_i q_i`` the carrier's absolute angle). The generalised forces
``Q_j = -dV/dq_j`` (docs/theory.md §13) are

* link k on a revolute joint j among its ancestors (or its own): ``Q_j = m_k (g_y d_x - g_x d_y)``
  with ``d = r_k - o_j`` (``o_j``: the joint's origin in the ground frame), the moment of the
  weight about the joint, N m;
* link k on a prismatic joint j: ``Q_j = m_k g . u_j`` (``u_j``: the joint's axis in the
  ground frame), N;
* pose body: ``Q_s = g . R(theta_c) S'(s)`` and, on each carrier term, ``Q_i = c_i (g_y X - g_x Y)``
  with ``(X, Y) = R(theta_c) S(s)``.

Each massive link and each pose body gets its own kernel (:data:`~cpva_mbs.mechanics.tree.ForceKernel`,
written against the :mod:`cpva_mbs.core.xmath` backends; a pose body's is a :class:`BodyWeight`,
data that a solver adapter may evaluate in compiled code), so that a split tree
(:mod:`cpva_mbs.run.exudyn.partition`) can still place every kernel in one part. A link whose
centre of mass stays on the axis of the revolute joints that carry it (a rotor) has no
gravity force and gets none. Contact-event pendula (:class:`~cpva_mbs.mechanics.EventBody`)
add their own weight. Units: N m on revolute, N on prismatic coordinates, J for :func:`potential`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from cpva_mbs.core.errors import ModelError
from cpva_mbs.mechanics.tree import ForceKernel, Link, PoseBody, TreeSystem, horner


def _chain(links: Sequence[Link], k: int) -> list[int]:
    """Indices of link ``k``'s ancestors and itself, the ground's child first."""
    chain = []
    while k >= 0:
        chain.append(k)
        k = links[k].parent
    return chain[::-1]


def _on_axis(links: Sequence[Link], chain: list[int], com: tuple[float, float]) -> bool:
    """Whether the centre of mass stays on the rotor axis for every coordinate value: every
    joint of the chain revolute at its parent's origin and the centre of mass at the origin."""
    return tuple(com) == (0.0, 0.0) and all(
        links[j].joint == "revolute_z" and tuple(links[j].joint_position) == (0.0, 0.0) for j in chain)


def _add(a, b):
    """``a + b`` with an exact float 0 left out (keeps recorded expressions small)."""
    if isinstance(a, float) and a == 0.0:
        return b
    if isinstance(b, float) and b == 0.0:
        return a
    return a + b


def _mul(c: float, a):
    """``c * a`` for a float ``c``, without the multiplication by 1 or 0."""
    if c == 1.0:
        return a
    if c == 0.0:
        return 0.0
    return c * a


def _walk(xm, links: Sequence[Link], chain: list[int], com: tuple[float, float], q):
    """Forward kinematics of one chain: ``(joints, (r_x, r_y))`` with ``joints`` a list of
    ``(j, "revolute", o_x, o_y)`` or ``(j, "prismatic", u_x, u_y)`` and ``r`` the centre of
    mass ``com`` (m, in the last link's frame) in the ground frame, m. Constant parts stay
    Python floats, so a chain that starts on the axis records no terms for them."""
    x: object = 0.0
    y: object = 0.0
    angle: object = 0.0  # absolute angle of the current frame (float while constant)
    c: object = 1.0
    s: object = 0.0
    joints = []
    for j in chain:
        link = links[j]
        px, py = (float(v) for v in link.joint_position)
        ox = _add(x, _add(_mul(px, c), _mul(-py, s)))
        oy = _add(y, _add(_mul(px, s), _mul(py, c)))
        if link.joint_rotation:
            angle = _add(angle, float(link.joint_rotation))
        if link.joint == "revolute_z":
            joints.append((j, "revolute", ox, oy))
            angle = _add(angle, q[j])
            c, s = (xm.cos(angle), xm.sin(angle)) if not isinstance(angle, float) else _cos_sin(angle)
            x, y = ox, oy
        else:
            if link.joint_rotation:
                c, s = (xm.cos(angle), xm.sin(angle)) if not isinstance(angle, float) else _cos_sin(angle)
            ux, uy = (c, s) if link.joint == "prismatic_x" else (_mul(-1.0, s), c)
            joints.append((j, "prismatic", ux, uy))
            x, y = _add(ox, ux * q[j]), _add(oy, uy * q[j])
    cx, cy = (float(v) for v in com)
    return joints, (_add(x, _add(_mul(cx, c), _mul(-cy, s))), _add(y, _add(_mul(cx, s), _mul(cy, c))))


def _cos_sin(angle: float) -> tuple[float, float]:
    return math.cos(angle), math.sin(angle)


def link_kernel(tree: TreeSystem, k: int, g: tuple[float, float]) -> ForceKernel:
    """The gravity force kernel of link ``k`` (mass m_k) in the field ``g`` (m/s^2): its weight's
    generalised force on every joint of its chain (module docstring)."""
    links = tree.links
    chain = _chain(links, k)
    link = links[k]
    gx, gy = float(g[0]), float(g[1])
    wx, wy = link.mass * gx, link.mass * gy  # the weight, N

    def kernel(xm, t, q, q_t):
        joints, (rx, ry) = _walk(xm, links, chain, link.com, q)
        out = []
        for j, kind, a, b in joints:
            if kind == "revolute":
                dx, dy = _add(rx, _mul(-1.0, a)), _add(ry, _mul(-1.0, b))
                value = _add(_mul(wy, dx), _mul(-wx, dy))
            else:
                value = _add(_mul(wx, a), _mul(wy, b))
            if not (isinstance(value, float) and value == 0.0):
                out.append((j, value))
        return out

    return kernel


@dataclass(frozen=True)
class BodyWeight:
    """The gravity force kernel of one pose body (:data:`~cpva_mbs.mechanics.tree.ForceKernel`)
    that is also data, as :class:`~cpva_mbs.mechanics.SineTorque` is: a solver adapter may
    evaluate it in compiled code from these fields instead of calling it.

    ``V = -g . R(theta_c) S(s)``; ``Q_s = g . R(theta_c) S'(s)``, ``Q_i = c_i (g_y X - g_x Y)``
    with ``(X, Y) = R(theta_c) S(s)`` (module docstring).

    Parameters
    ----------
    coordinate : int
        The body's coordinate s.
    carrier : tuple of (int, float)
        The carrier's absolute angle ``theta_c = sum c_i q_i``.
    moment : tuple of two tuples of float
        ``S(s) = (S_x, S_y)`` as power series in s (lowest order first), kg m (per unit of s^k).
    g : (float, float)
        The field in the ground frame, m/s^2.
    """

    coordinate: int
    carrier: tuple[tuple[int, float], ...]
    moment: tuple[tuple[float, ...], tuple[float, ...]]
    g: tuple[float, float]

    def __post_init__(self) -> None:  # S' as power series too, once (lowest order first)
        slopes = tuple(tuple([k * a for k, a in enumerate(row)][1:] or [0.0]) for row in self.moment)
        object.__setattr__(self, "_series", tuple(list(row) for row in self.moment) + tuple(list(r) for r in slopes))

    def __call__(self, xm, t, q, q_t):
        gx, gy = self.g
        theta = None
        for i, ci in self.carrier:
            term = _mul(ci, q[i])
            theta = term if theta is None else theta + term
        c, s = xm.cos(theta), xm.sin(theta)
        u = q[self.coordinate]
        series = self._series  # type: ignore[attr-defined]
        sx, sy, dx, dy = (horner(row, u) for row in series)
        x, y = c * sx - s * sy, s * sx + c * sy  # the first moment in the ground frame, kg m
        q_s = gx * (c * dx - s * dy) + gy * (s * dx + c * dy)
        q_theta = gy * x - gx * y
        return [(self.coordinate, q_s)] + [(i, _mul(ci, q_theta)) for i, ci in self.carrier]


def body_kernel(body: PoseBody, g: tuple[float, float]) -> BodyWeight:
    """The gravity force kernel (:class:`BodyWeight`) of a pose body through its first mass
    moment, in the field ``g`` (m/s^2).

    Raises
    ------
    ModelError
        When the body has no :attr:`~cpva_mbs.mechanics.PoseBody.first_moment`.
    """
    moment = body.first_moment
    if moment is None:
        raise ModelError(f"body {body.name!r} has no first mass moment (PoseBody.first_moment), which gravity "
                         "acts through: its morphology does not support gravity", field="gravity")
    rows = tuple(tuple(float(a) for a in row) for row in moment.coefficients)
    return BodyWeight(body.coordinate, tuple(body.carrier), rows, (float(g[0]), float(g[1])))  # type: ignore[arg-type]


def gravity_kernels(tree: TreeSystem, g: tuple[float, float] | None = None) -> list[ForceKernel]:
    """Every gravity kernel of ``tree`` in the field ``g`` (m/s^2; default ``tree.gravity``):
    one per massive link whose centre of mass leaves the axis, one per pose body. Empty
    without a field."""
    g = tree.gravity if g is None else g
    if g is None:
        return []
    kernels = []
    for k, link in enumerate(tree.links):
        if link.mass == 0.0 or _on_axis(tree.links, _chain(tree.links, k), link.com):
            continue
        kernels.append(link_kernel(tree, k, g))
    for body in tree.bodies:
        kernels.append(body_kernel(body, g))
    return kernels


def add_gravity(tree: TreeSystem) -> int:
    """Add :func:`gravity_kernels` of ``tree.gravity`` to the tree's forces (none without a
    field: the tree is left exactly as it was). Returns the number of kernels added."""
    kernels = gravity_kernels(tree)
    for kernel in kernels:
        tree.add_force(kernel)
    return len(kernels)


def potential(xm, tree: TreeSystem, q, g: tuple[float, float] | None = None):
    """Gravitational potential energy of the links and pose bodies at coordinates ``q``, J
    (``V = -sum m g . r - sum g . R S``; 0 without a field). For checks of the kernels and
    energy bookkeeping."""
    g = tree.gravity if g is None else g
    if g is None:
        return 0.0
    gx, gy = float(g[0]), float(g[1])
    total: object = 0.0
    for k, link in enumerate(tree.links):
        if link.mass == 0.0:
            continue
        _, (rx, ry) = _walk(xm, tree.links, _chain(tree.links, k), link.com, q)
        total = total - link.mass * (gx * rx + gy * ry)
    for body in tree.bodies:
        if body.first_moment is None:
            raise ModelError(f"body {body.name!r} has no first mass moment (PoseBody.first_moment)", field="gravity")
        theta = sum(ci * q[i] for i, ci in body.carrier)
        c, s = xm.cos(theta), xm.sin(theta)
        sx, sy = body.first_moment.values(xm, q[body.coordinate])
        total = total - (gx * (c * sx - s * sy) + gy * (s * sx + c * sy))
    return total
