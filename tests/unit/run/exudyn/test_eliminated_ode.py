"""The eliminated ODE (run/exudyn/reduced.py) against the plain mass-matrix solve: for trees of
axial links and pose bodies, the accelerations from the closed-form elimination equal
``np.linalg.solve(M(q), F(q, q'))`` with M assembled entry by entry from the bodies' A, B, C
(written here, not taken from the module), at random states."""
from __future__ import annotations

import math

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.mechanics import InertiaPolynomials, Link, PoseBody, TreeSystem, horner
from cpva_mbs.core.xmath import NUMPY

pytestmark = pytest.mark.exudyn  # simulates with Exudyn


def _poly_body(rng, scale):
    """A made-up one-coordinate body: A, B, C smooth and C > 0, B small enough for M > 0."""
    a = scale * np.array([1.0, 0.05, -0.3, 0.02])
    b = scale * np.array([0.2, 0.03, -0.01])
    c = scale * np.array([0.4, 0.01, 0.05])

    def f(s):
        s = np.asarray(s, float)
        return np.stack([np.polynomial.polynomial.polyval(s, k) for k in (a, b, c)])

    return InertiaPolynomials.fit(f, -0.5, 0.5)


def _tree(dmf: bool, bodies: int):
    rng = np.random.default_rng(1)
    tree = TreeSystem()
    root = tree.add_link(Link("primary", -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 0.2, damping=0.3))
    mount = root
    carrier = ((root, 1.0),)
    if dmf:
        mount = tree.add_link(Link("secondary", root, "revolute_z", (0.0, 0.0), 1.5, (0.01, 0.02), 0.05, damping=0.1))
        carrier = ((root, 1.0), (mount, 1.0))
        tree.add_force(lambda xm, t, q, q_t: [(mount, -40.0 * q[mount]), (root, 2.0 * xm.sin(3.0 * t))])
    else:
        tree.add_force(lambda xm, t, q, q_t: [(root, 2.0 * xm.sin(3.0 * t))])
    for k in range(bodies):
        i = tree.add_link(Link(f"p{k}", mount, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 0.0, damping=0.01 * k))
        tree.add_body(PoseBody(f"p{k}", carrier, i, _poly_body(rng, 0.01 * (k + 1)), (-0.5, 0.5)))
    return tree


def _reference(tree, t, q, v):
    n = tree.size
    # axial links: the primary (0.2 kg m^2) on its own angle; the secondary's inertia about
    # the axis, 0.05 + 1.5 (0.01^2 + 0.02^2), on the absolute angle primary + secondary
    m = np.zeros((n, n))
    m[0, 0] = 0.2
    if tree.links[1].name == "secondary":
        m[:2, :2] += (0.05 + 1.5 * (0.01**2 + 0.02**2)) * np.ones((2, 2))
    f = np.array([float(x) for x in tree.generalised_forces(NUMPY, t, q, v)])
    f -= np.array([link.damping for link in tree.links]) * v
    for body in tree.bodies:
        a, b, c = (horner(cf, q[body.coordinate]) for cf in body.inertia.coefficients)
        k = body.coordinate
        cvec = np.zeros(n)
        for i, ci in body.carrier:
            cvec[i] += ci
        m += a * np.outer(cvec, cvec)
        m[k, :] += b * cvec
        m[:, k] += b * cvec
        m[k, k] += c
    return np.linalg.solve(m, f)


@pytest.mark.parametrize("dmf, bodies", [(False, 1), (False, 3), (True, 1), (True, 2)])
def test_eliminated_accelerations_equal_the_mass_matrix_solve(dmf, bodies):
    from cpva_mbs.run.exudyn.reduced import accelerations, eligible

    tree = _tree(dmf, bodies)
    assert eligible(tree, 8)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-0.4, 0.4, tree.size)
        v = rng.uniform(-50.0, 50.0, tree.size)
        t = float(rng.uniform(0, 1))
        got = np.array([float(x) for x in accelerations(NUMPY, tree, t, list(q), list(v))])
        want = _reference(tree, t, list(q), list(v))
        # the eliminated functions are fitted to 1e-10 of their magnitude
        assert got == pytest.approx(want, rel=1e-7, abs=1e-7 * np.abs(want).max())


@pytest.mark.parametrize("dmf, bodies", [(False, 1), (False, 8), (True, 3), (True, 9)])
def test_compiled_accelerations_equal_the_mass_matrix_solve(dmf, bodies):
    """The compiled right-hand side (trees of 8+ coordinates, no symbolic form) against the same
    solve; it evaluates the bodies' power series exactly, so only round-off separates them."""
    from cpva_mbs.run.exudyn.reduced import CompiledAccelerations

    tree = _tree(dmf, bodies)
    rhs = CompiledAccelerations(tree)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = rng.uniform(-0.4, 0.4, tree.size)
        v = rng.uniform(-50.0, 50.0, tree.size)
        t = float(rng.uniform(0, 1))
        want = _reference(tree, t, list(q), list(v))
        got = rhs(t, q, v)
        assert got == pytest.approx(want, rel=1e-10, abs=1e-10 * np.abs(want).max()), (got - want, want)


def test_trees_with_off_axis_links_or_pins_are_not_eliminated():
    from cpva_mbs.run.exudyn.reduced import eligible

    tree = _tree(False, 1)
    tree.add_link(Link("pm", 0, "revolute_z", (0.05, 0.0), 0.1, (0.02, 0.0), 0.0))
    assert not eligible(tree, 8)
    assert not eligible(_tree(False, 0), 8)  # nothing to eliminate: the tree path is as fast


def test_engine_runs_t_and_rolling_models_as_the_eliminated_ode(models_dir):
    for name in ("t_conv_order2", "cs_dive_orders12"):
        model = cm.load_model(models_dir / "cirelli_morphologies" / f"{name}.toml").with_end_time(0.05)
        run = cm.simulate(model, progress=False)
        assert run.meta["formulation"] == "eliminated_ode"
        assert math.isfinite(run.q_tt[-1, 0])
