"""The gravity force kernels (cpva_mbs.mechanics.gravity) against the potential they derive from.

References, written out here independently of the module: the forward kinematics of a small
tree (revolute, prismatic along a rotated axis, revolute with offsets) and the potential
``V = -sum m g . r``, differentiated by central differences; the potential of a pose body
``V = -g . R(theta) S(s)`` with a first moment given in closed form. Plus what the kernels
leave out (massless links, bodies on the axis) and the error for a body without a first moment.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.xmath import NUMPY, PYMATH
from cpva_mbs.mechanics import InertiaPolynomials, Link, MomentPolynomials, PoseBody, TreeSystem
from cpva_mbs.mechanics.gravity import add_gravity, gravity_kernels, potential

G = (1.7, -9.3)  # m/s^2, a direction with both components

# a chain: revolute on the ground (off the origin) -> prismatic along an axis turned by 0.4 rad
# -> revolute with its own joint rotation; masses, centres of mass and offsets all non-zero
P0, C0, M0 = (0.02, -0.01), (0.1, 0.03), 0.7
P1, RHO1, C1, M1 = (0.05, 0.02), 0.4, (0.01, -0.02), 0.3
P2, RHO2, C2, M2 = (0.0, 0.03), -0.2, (0.04, 0.0), 0.2


def _chain_tree(slide: str = "prismatic_x") -> TreeSystem:
    tree = TreeSystem()
    tree.add_link(Link("a", -1, "revolute_z", P0, M0, C0, 1e-3))
    tree.add_link(Link("b", 0, slide, P1, M1, C1, 1e-3, joint_rotation=RHO1))
    tree.add_link(Link("c", 1, "revolute_z", P2, M2, C2, 1e-3, joint_rotation=RHO2))
    return tree


def _rot(angle, v):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _chain_potential(q, slide: str = "prismatic_x") -> float:
    """V of the chain from its kinematics written out (J)."""
    th0 = q[0]
    r0 = np.array(P0) + _rot(th0, C0)
    travel = (q[1], 0.0) if slide == "prismatic_x" else (0.0, q[1])
    o1 = np.array(P0) + _rot(th0, P1) + _rot(th0 + RHO1, travel)
    th1 = th0 + RHO1
    r1 = o1 + _rot(th1, C1)
    o2 = o1 + _rot(th1, P2)
    th2 = th1 + RHO2 + q[2]
    r2 = o2 + _rot(th2, C2)
    g = np.array(G)
    return -float(M0 * g @ r0 + M1 * g @ r1 + M2 * g @ r2)


def _forces(kernels, xm, q, size):
    total = np.zeros(size)
    for kernel in kernels:
        for i, value in kernel(xm, 0.0, q, [0.0] * size):
            total[i] += float(value)
    return total


def _central_difference(f, q, h=1e-6):
    out = []
    for i in range(len(q)):
        up, down = list(q), list(q)
        up[i] += h
        down[i] -= h
        out.append(-(f(up) - f(down)) / (2 * h))
    return np.array(out)


@pytest.mark.parametrize("slide", ["prismatic_x", "prismatic_y"])
@pytest.mark.parametrize("q", [[0.0, 0.0, 0.0], [0.7, 0.013, -1.1], [-2.5, -0.04, 2.9]])
def test_chain_forces_are_minus_the_gradient_of_the_potential(q, slide):
    tree = _chain_tree(slide)
    tree.gravity = G
    kernels = gravity_kernels(tree)
    expected = _central_difference(lambda x: _chain_potential(x, slide), q)
    # central differences of a smooth O(1 J) potential with h = 1e-6: truncation ~ h^2 V''' ~ 1e-12,
    # rounding ~ 1e-16 / h ~ 1e-10
    assert np.allclose(_forces(kernels, PYMATH, q, 3), expected, rtol=0, atol=1e-8)
    assert np.allclose(_forces(kernels, NUMPY, q, 3), expected, rtol=0, atol=1e-8)
    assert potential(PYMATH, tree, q) == pytest.approx(_chain_potential(q, slide), abs=1e-14)


def test_kernels_evaluate_on_arrays():
    """The NumPy backend on arrays of states gives each state's forces (vectorised)."""
    tree = _chain_tree()
    tree.gravity = G
    states = np.array([[0.7, 0.013, -1.1], [-2.5, -0.04, 2.9]])
    columns = [states[:, i] for i in range(3)]
    totals = np.zeros((2, 3))
    for kernel in gravity_kernels(tree):
        for i, value in kernel(NUMPY, 0.0, columns, [np.zeros(2)] * 3):
            totals[:, i] += value
    for row, q in zip(totals, states):
        assert np.allclose(row, _forces(gravity_kernels(tree), PYMATH, list(q), 3), rtol=0, atol=1e-14)


def test_links_without_mass_or_off_axis_motion_get_no_kernel():
    tree = TreeSystem()
    tree.add_link(Link("rotor", -1, "revolute_z", (0.0, 0.0), 5.0, (0.0, 0.0), 1.0))  # on the axis
    tree.add_link(Link("hub", 0, "revolute_z", (0.0, 0.0), 1.0, (0.0, 0.0), 0.1))  # on the axis too
    tree.add_link(Link("joint", 1, "revolute_z", (0.03, 0.0), 0.0, (0.0, 0.0), 0.0))  # massless
    tree.gravity = G
    assert gravity_kernels(tree) == []
    tree.add_link(Link("bob", 2, "revolute_z", (0.0, 0.0), 0.2, (0.0, 0.01), 0.0))
    assert len(gravity_kernels(tree)) == 1
    tree.gravity = None
    assert gravity_kernels(tree) == []
    forces = list(tree.forces)
    assert add_gravity(tree) == 0 and tree.forces == forces


# a pose body: a point mass m on a circle of radius L about (0, R) in the carrier frame,
# s the angle along it: first moment (-m L sin s, m (R + L cos s)), kg m
M, R, L = 0.4, 0.08, 0.02


def _moment(s):
    s = np.asarray(s, float)
    return np.stack([-M * L * np.sin(s), M * (R + L * np.cos(s))])


def _body_tree(with_moment: bool = True) -> TreeSystem:
    tree = TreeSystem()
    tree.add_link(Link("rotor", -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 1.0))
    tree.add_link(Link("twist", 0, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 1.0))
    tree.add_link(Link("s", 1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 0.0))
    inertia = InertiaPolynomials.fit(lambda s: np.stack([np.ones_like(s), 0 * s, np.ones_like(s)]), -1.0, 1.0)
    moment = MomentPolynomials.fit(_moment, -1.0, 1.0) if with_moment else None
    # the carrier is a secondary's absolute angle: the sum of both rotor coordinates
    tree.add_body(PoseBody("body", ((0, 1.0), (1, 1.0)), 2, inertia, (-1.0, 1.0), first_moment=moment))
    return tree


def _body_potential(q) -> float:
    theta = q[0] + q[1]
    sx, sy = _moment(q[2])
    x, y = math.cos(theta) * sx - math.sin(theta) * sy, math.sin(theta) * sx + math.cos(theta) * sy
    return -(G[0] * x + G[1] * y)


@pytest.mark.parametrize("q", [[0.0, 0.0, 0.0], [0.3, -0.2, 0.6], [4.0, 0.1, -0.9]])
def test_pose_body_forces_are_minus_the_gradient_of_its_potential(q):
    tree = _body_tree()
    tree.gravity = G
    # the fit of S holds to ~1e-10 relative (MomentPolynomials.fit's tolerance): forces of a
    # ~0.3 J potential to 1e-8
    assert np.allclose(_forces(gravity_kernels(tree), PYMATH, q, 3), _central_difference(_body_potential, q),
                       rtol=0, atol=1e-8)


def test_pose_body_without_first_moment_is_refused():
    tree = _body_tree(with_moment=False)
    tree.gravity = G
    with pytest.raises(ModelError) as caught:
        gravity_kernels(tree)
    assert str(caught.value) == ("gravity: body 'body' has no first mass moment (PoseBody.first_moment), which "
                                 "gravity acts through: its morphology does not support gravity")
