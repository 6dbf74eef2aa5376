"""Gravity and external forces in the contact-event pendulum's kernels
(cpva_mbs.contact.roller_events), against an independent potential.

Reference: the weight's potential of the pendulum at carrier angle theta and pendulum angle phi,
``V(theta, u) = -sum_i m_i g . R(theta + phi) p_i(u)`` over roller A, roller B and the body's
centre of mass, with the points written here from the coordinates' definition (roller A's
centre ``(X, Y)``; B and G at ``A + R(gamma) (B0 - A0)``, ``A + R(gamma) (G0 - A0)`` of the
group's central pose, circular slots; for curved slots the same arms from the parameter
layout's documented entries). Its generalised forces ``-dV/du`` and carrier torque
``-dV/dtheta`` are central differences (step 1e-6: truncation ~1e-12 relative, rounding
~1e-10 relative of forces of ~3.5 N: tolerance 1e-7 N). The kernel's own generalised forces
are read back through its outputs: with both rollers lifted (no rolling rows)
``u'' = u0 = C^-1 f``, so the weight's share of ``f`` is ``C du0`` and that of the carrier's
``f_w`` is ``dH + b . du0`` (``C`` and the coupling ``b`` from an independent kinetic energy,
by polarisation). Kernels run as plain Python (Numba ``register_jitable``).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs import load_model
from cpva_mbs.contact import roller_events as ev

ROOT = Path(__file__).resolve().parents[3]
CIRCULAR_MODEL = ROOT / "models" / "contact_events" / "slip.toml"
CURVED_MODEL = ROOT / "models" / "robust_design" / "rp_tautochrone_order1.toml"
G = (3.0, -9.81)  # m/s^2, ground frame: oblique, so that both components matter
ANGLE = 2.2  # rad, the pendulum's angular position on its carrier


def _rot(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def _setup(path):
    group = load_model(path).absorbers[0]
    p = ev.with_gravity(group.event_parameters(), G, ANGLE)
    return group, p


def points(p, u):
    """Roller A, roller B and the body's centre of mass (pendulum frame, m) at ``u``."""
    a = np.array([u[0], u[1]])
    arm_b = np.array([p[ev.P_BX], p[ev.P_BY]])
    arm_g = np.array([p[ev.P_GX], p[ev.P_GY]])
    r = _rot(u[2])
    return a, a + r @ arm_b, a + r @ arm_g


def potential(p, theta, u):
    """The weight's potential (J) in the ground-frame field ``G``."""
    masses = (p[ev.P_MR], p[ev.P_MR], p[ev.P_MG])
    rot = _rot(theta + ANGLE)
    return -sum(m * float(np.dot(G, rot @ x)) for m, x in zip(masses, points(p, u)))


def kinetic(p, w, u, du):
    """The pendulum's kinetic energy (J) at carrier rate ``w`` (rad/s) and rates ``du``."""
    h = 1e-7  # the rates of the points by a linear map (exact: the points' velocities are linear in du)
    total = 0.5 * p[ev.P_IG] * (w + du[2]) ** 2 + 0.5 * p[ev.P_IR] * ((w + du[3]) ** 2 + (w + du[4]) ** 2)
    base = points(p, u)
    moved = points(p, np.asarray(u) + h * np.asarray(du))
    back = points(p, np.asarray(u) - h * np.asarray(du))
    for m, x, xp, xm in zip((p[ev.P_MR], p[ev.P_MR], p[ev.P_MG]), base, moved, back):
        v = (xp - xm) / (2 * h) + w * np.array([-x[1], x[0]])
        total += 0.5 * m * float(v @ v)
    return total


def coupling(p, u):
    """``C`` (5 x 5) and ``b`` (5): T = 1/2 a w^2 + w b . u' + 1/2 u' C u', by polarisation."""
    e = np.eye(5)
    z = np.zeros(5)
    c = np.array([[kinetic(p, 0.0, u, e[r] + e[s]) - kinetic(p, 0.0, u, e[r]) - kinetic(p, 0.0, u, e[s])
                   for s in range(5)] for r in range(5)])
    b = np.array([kinetic(p, 1.0, u, e[r]) - kinetic(p, 1.0, u, z) - kinetic(p, 0.0, u, e[r]) for r in range(5)])
    return c, b


def _terms(kind, u, du, w, theta, q_ext, p):
    u0, u1, aux = np.empty(5), np.empty(5), np.empty(2 * ev.AUX)
    modes = np.array([ev.LIFTED, ev.LIFTED], np.int64)
    d, h = ev.kind_terms(kind, u, du, w, theta, q_ext, p, modes, u0, u1, aux)
    return u0, d, h


def _state(group, p):
    """A swung, moving pose near the central one: roller A 3 mm along its slot, the body turned."""
    start = group.penalty_to_events("x", group.event_start("x", 0.0))
    u = np.array([start[f"x.{k}"][0] for k in group.EVENT_LINKS])
    u += np.array([1.5e-3, -0.8e-3, 0.07, 0.3, -0.2])
    du = np.array([0.05, -0.02, 1.3, 4.0, -3.0])
    return u, du


@pytest.mark.parametrize("path, kind", [(CIRCULAR_MODEL, ev.CIRCULAR), (CURVED_MODEL, ev.CURVED)])
def test_weight_is_the_potential_gradient(path, kind):
    group, p = _setup(path)
    weightless = ev.with_gravity(p, None, ANGLE)
    u, du = _state(group, p)
    w, theta = 3.0, 0.9
    none = np.zeros(5)
    u0_g, d_g, h_g = _terms(kind, u, du, w, theta, none, p)
    u0_0, d_0, h_0 = _terms(kind, u, du, w, theta, none, weightless)
    c, b = coupling(p, u)
    force = c @ (u0_g - u0_0)
    torque = (h_g - h_0) + b @ (u0_g - u0_0)
    step = 1e-6
    ref = np.array([-(potential(p, theta, u + step * e) - potential(p, theta, u - step * e)) / (2 * step)
                    for e in np.eye(5)])
    ref_torque = -(potential(p, theta + step, u) - potential(p, theta - step, u)) / (2 * step)
    weight = 9.81 * (p[ev.P_MG] + 2 * p[ev.P_MR])
    assert abs(force[0]) > 0.1 * weight or abs(force[1]) > 0.1 * weight  # the weight is there
    np.testing.assert_allclose(force, ref, rtol=0, atol=1e-7)
    assert torque == pytest.approx(ref_torque, abs=1e-8)
    assert d_g == d_0  # weight adds no inertia


@pytest.mark.parametrize("path, kind", [(CIRCULAR_MODEL, ev.CIRCULAR), (CURVED_MODEL, ev.CURVED)])
def test_zero_field_and_no_external_force_keep_the_weightless_floats(path, kind):
    """Gravity (0, 0) at any carrier angle and zero external forces give the very floats of
    the weightless kernel (the run's results stay bit-identical without gravity)."""
    group, p = _setup(path)
    weightless = ev.with_gravity(p, (0.0, 0.0), ANGLE)
    assert weightless[ev.P_GRAVITY_X] == 0.0 and weightless[ev.P_GRAVITY_Y] == 0.0
    u, du = _state(group, p)
    for modes in ((ev.ROLLING, ev.ROLLING), (ev.SLIDING_POSITIVE, ev.LIFTED)):
        out = []
        for theta, terms in ((0.0, None), (1.7, None)):
            u0, u1, aux = np.empty(5), np.empty(5), np.empty(2 * ev.AUX)
            m = np.array(modes, np.int64)
            if terms is None and theta == 0.0:
                fn = ev.path_pendulum_terms if kind == ev.CURVED else ev.pendulum_terms
                dh = fn(u, du, 3.0, weightless[:len(p)], m, u0, u1, aux)
            else:
                dh = ev.kind_terms(kind, u, du, 3.0, theta, np.zeros(5), weightless, m, u0, u1, aux)
            out.append((dh, u0.copy(), u1.copy(), aux.copy()))
        (dh_a, *arr_a), (dh_b, *arr_b) = out
        assert dh_a == dh_b
        for x, y in zip(arr_a, arr_b):
            assert np.array_equal(x, y)


@pytest.mark.parametrize("path, kind", [(CIRCULAR_MODEL, ev.CIRCULAR), (CURVED_MODEL, ev.CURVED)])
def test_external_forces_enter_the_pendulum_equations(path, kind):
    """Generalised forces on the five coordinates act as the weight's share of ``f`` does: the
    weight's independent generalised forces passed as ``q_ext`` to a weightless pendulum give
    its accelerations with gravity (in every mode, rolling rows included)."""
    group, p = _setup(path)
    weightless = ev.with_gravity(p, None, ANGLE)
    u, du = _state(group, p)
    theta = -0.4
    step = 1e-6
    q_ext = np.array([-(potential(p, theta, u + step * e) - potential(p, theta, u - step * e)) / (2 * step)
                      for e in np.eye(5)])
    for modes in ((ev.ROLLING, ev.ROLLING), (ev.ROLLING, ev.SLIDING_NEGATIVE), (ev.LIFTED, ev.LIFTED)):
        got, want = [], []
        for params, ext, out in ((p, np.zeros(5), want), (weightless, q_ext, got)):
            u0, u1, aux = np.empty(5), np.empty(5), np.empty(2 * ev.AUX)
            ev.kind_terms(kind, u, du, 2.0, theta, ext, params, np.array(modes, np.int64), u0, u1, aux)
            out.extend([u0, u1])
        # accelerations of ~100 m/s^2 and rad/s^2 scale: the differences' rounding ~1e-8 relative
        np.testing.assert_allclose(got[0], want[0], rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(got[1], want[1])


def test_pendulum_gravity_turns_the_field_into_the_pendulum_frame():
    """``R(-(theta + phi)) g``: at carrier angle theta the kernel's field equals the ground field
    turned by minus the pendulum's absolute angle."""
    p = ev.with_gravity(np.zeros(ev.N_PARAMETERS), G, ANGLE)
    for theta in (0.0, 0.3, -2.0):
        gx, gy = ev.frame_gravity(p, theta)
        np.testing.assert_allclose((gx, gy), _rot(-(theta + ANGLE)) @ np.array(G), rtol=0, atol=1e-14)
    assert ev.pendulum_gravity(None, 1.0) == (0.0, 0.0)


def test_a_representative_pendulum_refuses_gravity():
    """With gravity each event pendulum carries its weight at its own angle; one pendulum
    standing for the group's others (``scale`` != 1) is refused, naming the field."""
    from cpva_mbs.core.errors import ModelError
    from cpva_mbs.mechanics import Channel, Link, TreeSystem

    group = load_model(CIRCULAR_MODEL).absorbers[0].with_contact_model("events")
    tree = TreeSystem(gravity=(0.0, -9.81))
    mount = tree.add_link(Link("rotor", -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 0.06, v0=15.0))
    tree.add_channel("rotor", Channel(((mount, 1.0),)))
    with pytest.raises(ModelError, match=r"^roller_slot\[0\]\.simulate_each: expected true with gravity"):
        group.build_event_pendulum(tree, mount, "roller_slot[0].0", 8.0, 0.0)
    for k in (0, 3):  # each pendulum's weight at its own angle on the carrier
        group.build_event_pendulum(tree, mount, f"roller_slot[0].{k}", 1.0, 0.0)
        p = tree.event_bodies[-1].parameters
        angle = group.pendulum_angles()[k]
        np.testing.assert_allclose((p[ev.P_GRAVITY_X], p[ev.P_GRAVITY_Y]),
                                   _rot(-angle) @ np.array([0.0, -9.81]), rtol=0, atol=1e-14)
