"""The rolling roller models' contact-force recovery in a gravitational field, at static
equilibrium, against the statics of the pendulum written here from its geometry alone.

At rest (carrier rate and acceleration zero, swing at the weight's equilibrium, no swing rate
or acceleration) the rollers carry exactly the pendulum's weight ``M g_p`` (``M = m_G + 2 m_r``;
``g_p = R(-(theta + alpha)) g``: the field in the frame of the pendulum at angular position
``alpha`` on a carrier at absolute angle ``theta``, rotated here with an explicit matrix) and no
tangential force (the rollers' spin does not change). References:

* roller_slot (the paper's convergent CS, circular slots): the slot-path normals
  ``n_X = (X - X0)/l'`` at the exact four-bar pose
  (:func:`cpva_mbs.design.trapezoidal.pose`) at the swing where the weight's potential
  ``V = -g_p . (m_G G + m_r (A + B))`` is stationary (a root of its central difference);
  the two normal forces from ``N_A n_A + N_B n_B = M g_p`` (a 2 x 2 solve);
* roller_path (circle centre path): the arc length where the path's tangent (a central
  difference of its points) is square to ``g_p``; there the normal is ``g_p``'s direction,
  ``N_A + N_B = M |g_p|``, and the whole pendulum's moment about roller A's centre splits it:
  ``N_B ((B - A) x n) = (G - A) x m_G g_p + (B - A) x m_r g_p`` with the points of the module's
  definition ``G = p - d e_r``, ``A, B = p +- h e_t``.

The recovery uses Chebyshev fits of the four-bar pose (error < 1e-11 m of ~0.03 m) and the
reference a root found to 1e-12 rad: relative tolerance 1e-7 on forces of ~1.8 N. Weightless
recovery gives 0 N here, so every check fails without the field.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import cpva_mbs as cm
from cpva_mbs.contact.rolling import pendulum_frame_gravity
from cpva_mbs.design.trapezoidal.kinematics import pose
from cpva_mbs.run.assembly import build_tree

ROOT = Path(__file__).resolve().parents[3]
SLOT_MODEL = ROOT / "models" / "contact_events" / "slip.toml"
PATH_MODEL = ROOT / "models" / "robust_design" / "rp_circle_order1.toml"
G = (3.0, -9.81)  # m/s^2, ground frame: oblique, so that both components matter
TILTS = (-0.12, 0.0, 0.2)  # rad: g_p's direction from the pendulum frame's +y (hanging), per sample


def _rot(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def _model(path, count=3, offset_deg=25.0):
    d = cm.load_model(path).to_dict()
    d["rotor"].update(speed_rpm=1e-6)
    d["excitation"] = {"orders": [], "amplitudes": [], "phases": [], "ramp_time": 0.0}
    d["absorbers"][0].update(count=count, contact_model="rolling", angle_offset_deg=offset_deg)
    d["gravity"] = {"acceleration": math.hypot(*G), "direction_deg": math.degrees(math.atan2(G[1], G[0]))}
    return cm.model_from_dict(d)


def _carrier_angles(alpha):
    """Carrier angles (rad) that put ``g_p`` at each of :data:`TILTS` from +y for a pendulum at
    ``alpha``: ``R(-(theta + alpha)) g`` has the direction ``atan2(g) - theta - alpha``."""
    return np.array([math.atan2(G[1], G[0]) - (0.5 * math.pi + tilt) - alpha for tilt in TILTS])


def _cross(u, v):
    return float(u[0] * v[1] - u[1] * v[0])


def _field(theta, alpha):
    return np.array([_rot(-(t + alpha)) @ np.array(G) for t in theta])


def _recover_at_rest(model, pendulum, theta, swing):
    """The pendulum's recovery on columns where the rotor sits at ``theta`` (rad), the swing
    at ``swing`` and every rate and acceleration is zero."""
    tree = build_tree(model)
    recover = next(r for r in tree.recoveries if r.__self__.name == pendulum)
    rotor = tree.channels["rotor"].terms
    assert rotor == ((0, 1.0),)  # the rigid rotor's coordinate is its absolute angle
    index = recover.__self__.index
    q = [np.zeros(len(theta)) for _ in range(tree.size)]
    q[0], q[index] = np.asarray(theta, float), np.asarray(swing, float)
    zero = [np.zeros(len(theta)) for _ in range(tree.size)]
    return recover(np.zeros(len(theta)), q, zero, zero), recover.__self__


def test_pendulum_frame_gravity_turns_the_field_by_carrier_and_pendulum_angle():
    theta = np.array([0.0, 0.7, -2.5])
    got = pendulum_frame_gravity(G, theta, 1.1)
    assert got == pytest.approx(_field(theta, 1.1), abs=1e-14)
    assert pendulum_frame_gravity(None, theta, 1.1) is None
    assert pendulum_frame_gravity((0.0, 0.0), theta, 1.1) is None


@pytest.mark.parametrize("k", [0, 2])
def test_roller_slot_normal_forces_carry_the_weight_at_rest(k):
    model = _model(SLOT_MODEL)
    group = model.absorbers[0]
    geo = group.geometry
    alpha = group.pendulum_angles()[k]
    theta = _carrier_angles(alpha)
    g_p = _field(theta, alpha)
    a0 = np.array([-geo.half_chord, geo.chord_distance])
    b0 = np.array([geo.half_chord, geo.chord_distance])
    mass = geo.mass + 2.0 * group.roller_mass

    def potential(beta, gp):
        p = pose(geo, beta, strict=False)
        return -float(np.dot(gp, geo.mass * p.G + group.roller_mass * (p.A + p.B)))

    def slope(beta, gp, h=1e-5):
        return (potential(beta + h, gp) - potential(beta - h, gp)) / (2 * h)

    swing = np.array([brentq(slope, -0.3, 0.3, args=(gp,), xtol=1e-13) for gp in g_p])
    assert np.ptp(swing) > 0.05  # the tilts move the equilibrium: the field's direction matters
    out, _ = _recover_at_rest(model, f"roller_slot[0].{k}", theta, swing)
    name = f"roller_slot[0].{k}"
    for i, (beta, gp) in enumerate(zip(swing, g_p)):
        p = pose(geo, beta)
        n_a, n_b = (p.A - a0) / geo.link_length, (p.B - b0) / geo.link_length
        n_ref = np.linalg.solve(np.column_stack([n_a, n_b]), mass * gp)
        got = np.array([out[f"{name}.A.normal_force"][i], out[f"{name}.B.normal_force"][i]])
        assert got == pytest.approx(n_ref, rel=1e-7), (i, got, n_ref)
        along = (got[0] * n_a + got[1] * n_b) @ gp / np.linalg.norm(gp)  # components along g
        assert along == pytest.approx(mass * math.hypot(*G), rel=1e-7)
        assert abs(out[f"{name}.A.tangential_force"][i]) < 1e-12
        assert abs(out[f"{name}.B.tangential_force"][i]) < 1e-12
    # the body's moment equation closes at the equilibrium (scale m g l' ~ 0.09 N m)
    assert np.max(np.abs(out[f"{name}.moment_residual"])) < 1e-8


@pytest.mark.parametrize("k", [0, 1])
def test_roller_path_normal_forces_carry_the_weight_at_rest(k):
    model = _model(PATH_MODEL)
    group = model.absorbers[0]
    alpha = group.pendulum_angles()[k]
    theta = _carrier_angles(alpha)
    g_p = _field(theta, alpha)
    path = group.path()
    h, d, m_g, m_r = group.half_spacing, group.mass_offset, group.mass, group.roller_mass
    e_r, e_t = np.array([0.0, 1.0]), np.array([-1.0, 0.0])

    def tangent(s, step=1e-6):
        return (np.asarray(path.point(s + step)) - np.asarray(path.point(s - step))) / (2 * step)

    arc = np.array([brentq(lambda s, gp=gp: float(tangent(s) @ gp), -0.025, 0.025, xtol=1e-13) for gp in g_p])
    assert np.ptp(arc) > 5e-3
    out, _ = _recover_at_rest(model, f"roller_path[0].{k}", theta, arc)
    name = f"roller_path[0].{k}"
    for i, (s, gp) in enumerate(zip(arc, g_p)):
        p = np.asarray(path.point(s))
        G_, A, B = p - d * e_r, p + h * e_t, p - h * e_t
        n = gp / np.linalg.norm(gp)
        total = (m_g + 2 * m_r) * np.linalg.norm(gp)
        n_b = (_cross(G_ - A, m_g * gp) + _cross(B - A, m_r * gp)) / _cross(B - A, n)
        got = np.array([out[f"{name}.A.normal_force"][i], out[f"{name}.B.normal_force"][i]])
        assert got == pytest.approx([total - n_b, n_b], rel=1e-7), (i, got)
        assert got.sum() == pytest.approx(total, rel=1e-9)
        assert abs(out[f"{name}.A.tangential_force"][i]) < 1e-12
    assert np.max(np.abs(out[f"{name}.tangential_residual"])) < 1e-8  # N, of a ~3.6 N weight
