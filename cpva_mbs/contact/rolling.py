"""Contact forces of a roller-in-slot pendulum whose rollers roll without slip (pure NumPy).

In the ideal-rolling model the pendulum is a one-degree-of-freedom mechanism: the body and
both roller centres follow their paths exactly and each roller turns relative to the rotor at
``-(l'/r)`` times its link's rotation rate. The contact forces are then not state variables
but reactions, recovered from Newton-Euler on the three bodies once the motion (rotor rate
and acceleration, swing and its rates) is known:

* roller spin, about its centre: ``I_r alpha_r = r T`` (only the tangential force turns it);
* the body plus both rollers, translation: ``m_G a_G + m_r (a_A + a_B) = F_A + F_B`` with the
  contact force on roller X ``F_X = -N_X n_X + T_X t_X`` (``n_X`` from the slot-path centre to
  the roller centre, ``t_X`` = ``n_X`` turned +90 deg): two equations for ``N_A, N_B``;
* the body's moment about its centre of mass is then the one equation left over; it holds
  when the motion satisfies the equation of motion, so its residual checks the recovery.

In a gravitational field every point's acceleration enters these equations less the field
``g_p`` in the same frame (the weight of each body acts at its centre of mass, so it adds no
moment about it): for a pendulum at angular position ``alpha`` on a carrier at absolute angle
``theta`` in the ground-frame field ``g``, ``g_p = R(-(theta + alpha)) g``
(:func:`pendulum_frame_gravity`).

Accelerations are absolute, written in rotor-frame components: for a point ``p(beta)`` of the
rotor frame, ``a = p'' b'^2 + p' b'' + 2 w J p' b' + w' J p - w^2 p`` (``J`` turns by +90 deg).
SI units: m, kg, kg m^2, rad, s, N.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _turn(v):
    """``J v``: v turned by +90 deg (last axis holds x, y)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def point_acceleration(p, dp, ddp, w, w_t, b_t, b_tt):
    """Absolute acceleration (rotor-frame components, m/s^2) of a point at ``p(beta)`` with
    ``dp = p'``, ``ddp = p''`` (m, m/rad, m/rad^2; shape (..., 2)), rotor rate ``w`` and
    acceleration ``w_t`` (rad/s, rad/s^2), swing rate ``b_t`` and acceleration ``b_tt``."""
    w, w_t, b_t, b_tt = (np.asarray(x, float)[..., None] for x in (w, w_t, b_t, b_tt))
    return ddp * b_t**2 + dp * b_tt + 2.0 * w * _turn(dp) * b_t + w_t * _turn(p) - w**2 * p


def pendulum_frame_gravity(gravity, theta, angle: float = 0.0):
    """The field in the frame of a pendulum at angular position ``angle`` (rad) on a carrier at
    absolute angle ``theta`` (rad, array): ``R(-(theta + angle)) g`` (m/s^2, shape
    ``theta.shape + (2,)``) for the ground-frame field ``gravity`` ``(g_x, g_y)`` (m/s^2), or
    None for None or a zero field."""
    if gravity is None:
        return None
    gx, gy = float(gravity[0]), float(gravity[1])
    if gx == 0.0 and gy == 0.0:
        return None
    phi = np.asarray(theta, float) + float(angle)
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([c * gx + s * gy, -s * gx + c * gy], axis=-1)


def _less_gravity(acceleration, gravity):
    """``a - g_p`` (m/s^2): the acceleration the contact and joint forces supply."""
    return acceleration if gravity is None else acceleration - np.asarray(gravity, float)


@dataclass(frozen=True)
class RollingKinematics:
    """Positions in the rotor frame as functions of the swing coordinate, sampled at the run's
    samples: each entry is ``(value, d/dbeta, d2/dbeta2)``.

    Attributes
    ----------
    G, A, B : tuple of arrays (..., 2)
        Body centre of mass and the two roller centres, m (and m/rad, m/rad^2).
    body_rotation : tuple of arrays
        Body rotation relative to the rotor, rad (and its derivatives).
    link_b_rotation : tuple of arrays
        Rotation of link B (roller B's path angle), rad (link A's is beta itself).
    pivot_a, pivot_b : array (2,)
        Centres of the two slot paths, m.
    """

    G: tuple
    A: tuple
    B: tuple
    body_rotation: tuple
    link_b_rotation: tuple
    pivot_a: np.ndarray
    pivot_b: np.ndarray


def rolling_contact_forces(kin: RollingKinematics, w, w_t, b_t, b_tt, *, body_mass: float, body_inertia: float,
                           roller_mass: float, roller_inertia: float, roller_radius: float,
                           link_length: float, gravity=None) -> dict:
    """Contact forces on each roller of one pendulum (see the module docstring).

    Parameters
    ----------
    kin : RollingKinematics
    w, w_t : array
        Rotor rate (rad/s) and acceleration (rad/s^2) at the samples.
    b_t, b_tt : array
        Swing rate (rad/s) and acceleration (rad/s^2).
    body_mass, body_inertia, roller_mass, roller_inertia, roller_radius, link_length : float
        One real pendulum's ``m_G`` (kg), ``I_G`` about G (kg m^2), each roller's ``m_r`` (kg),
        ``I_r`` (kg m^2) and ``r`` (m), and the slot paths' radius ``l'`` (m).
    gravity : array (..., 2) or None
        The field in the pendulum frame at the samples, m/s^2
        (:func:`pendulum_frame_gravity`); None: weightless.

    Returns
    -------
    dict
        ``normal_A, normal_B`` (N, > 0 pressing on the slot's outer edge), ``tangential_A,
        tangential_B`` (N, along ``t_X``), ``moment_residual`` (N m: the body's moment
        equation left over; ~0 for a motion that satisfies the equation of motion).
    """
    ratio = link_length / roller_radius
    g, a, b = kin.G, kin.A, kin.B
    a_g = _less_gravity(point_acceleration(*g, w, w_t, b_t, b_tt), gravity)
    a_a = _less_gravity(point_acceleration(*a, w, w_t, b_t, b_tt), gravity)
    a_b = _less_gravity(point_acceleration(*b, w, w_t, b_t, b_tt), gravity)
    phb, dphb, ddphb = kin.link_b_rotation
    # roller spin: absolute rate w - (l'/r) * (its link's rate)
    alpha_a = w_t - ratio * b_tt
    alpha_b = w_t - ratio * (dphb * b_tt + ddphb * b_t**2)
    t_a = roller_inertia * alpha_a / roller_radius
    t_b = roller_inertia * alpha_b / roller_radius
    n_a = (a[0] - kin.pivot_a) / link_length
    n_b = (b[0] - kin.pivot_b) / link_length
    tan_a, tan_b = _turn(n_a), _turn(n_b)
    v = body_mass * a_g + roller_mass * (a_a + a_b) - t_a[..., None] * tan_a - t_b[..., None] * tan_b
    # -N_A n_A - N_B n_B = v  (2 x 2 per sample, Cramer's rule)
    det = _cross(n_a, n_b)
    normal_a = -_cross(v, n_b) / det
    normal_b = -_cross(n_a, v) / det
    f_a = -normal_a[..., None] * n_a + t_a[..., None] * tan_a
    f_b = -normal_b[..., None] * n_b + t_b[..., None] * tan_b
    # forces of the rollers on the body at its joints A and B: the contact force less what
    # the roller's own translation (and weight) takes
    r_a = f_a - roller_mass * a_a
    r_b = f_b - roller_mass * a_b
    rot, drot, ddrot = kin.body_rotation
    alpha_body = w_t + drot * b_tt + ddrot * b_t**2
    residual = body_inertia * alpha_body - (_cross(a[0] - g[0], r_a) + _cross(b[0] - g[0], r_b))
    return {"normal_A": normal_a, "normal_B": normal_b, "tangential_A": t_a, "tangential_B": t_b,
            "moment_residual": residual}
