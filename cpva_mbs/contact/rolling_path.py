"""Contact forces of a bifilar roller pendulum on a centre path whose rollers roll without slip
(the ``roller_path`` morphology's rolling model; pure NumPy).

In the ideal-rolling model the pendulum is a one-degree-of-freedom mechanism in its arc length
``s``: both roller centres follow translated copies of one path (``p_A = p + h e_t``,
``p_B = p - h e_t``), the body translates with them (it never rotates relative to the rotor,
so its absolute angular acceleration is the rotor's ``w_t``) and each roller turns relative to
the rotor by ``-1/r`` per unit ``s`` (a roller rolling on a fixed curve turns, in that curve's
frame, by its centre's arc length over its radius). The contact forces are reactions,
recovered from Newton-Euler on the three bodies once the motion (rotor rate and acceleration,
``s`` and its rates) is known. The contact force on roller X is ``F_X = -N_X n + T_X t``, at the
contact point ``p_X + r n``, with ``n`` the edge's outward unit normal at the roller and
``t = J n`` its tangent (``J`` turns by +90 deg; ``t`` points along increasing ``s``, i.e.
increasing polar angle of the penalty model's chains: the sign convention of
:func:`cpva_mbs.contact.curved_slot.edge_generalised_forces`):

* roller spin, about its centre: ``I_r alpha_r = r T_X`` (``(r n) x F_X = r T_X``), with the
  absolute spin acceleration ``alpha_r = w_t - s_tt / r``: the two tangential forces, equal;
* the body plus both rollers, translation along ``n``:
  ``(m_G a_G + m_r (a_A + a_B) - (T_A + T_B) t) . n = -(N_A + N_B)``;
* the body's moment about its centre of mass G (the rollers act on it at their centres, through
  ideal revolute joints, with their contact force less what their own translation takes):
  ``I_G w_t = sum_X (p_X - G) x (F_X - m_r a_X)``, which with the line above gives ``N_A`` and
  ``N_B`` (a 2 x 2 solve per sample).

Both contacts share one normal (the rollers sit at the same point of translated copies of one
edge), so the translation alone gives only the sum ``N_A + N_B``: the moment equation is what
splits it. The one equation left over is the translation along ``t``, which with the spins is
the equation of motion itself (the rolling contacts do no work): its residual,
``(m_G a_G + m_r (a_A + a_B)) . t - T_A - T_B + c s_t`` with ``c`` the model's viscous damping
on ``s``, vanishes for a motion that satisfies the equation of motion and checks the recovery.

Accelerations are absolute, written in rotor-frame components
(:func:`cpva_mbs.contact.rolling.point_acceleration`, here with ``beta = s``). In a
gravitational field each enters less the field ``g_p`` in the pendulum frame
(:func:`cpva_mbs.contact.rolling.pendulum_frame_gravity`; the weights act at the centres of
mass). SI units: m, kg, kg m^2, rad, s, N.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cpva_mbs.contact.rolling import _cross, _less_gravity, _turn, point_acceleration

__all__ = ["PathRollingKinematics", "path_rolling_contact_forces"]


@dataclass(frozen=True)
class PathRollingKinematics:
    """Positions in the rotor frame as functions of the arc length ``s``, sampled at the run's
    samples.

    Attributes
    ----------
    G, A, B : tuple of arrays (..., 2)
        Body centre of mass and the two roller centres, each ``(value, d/ds, d2/ds2)`` (m,
        dimensionless, 1/m).
    normal : array (..., 2)
        Outward unit normal of the load-bearing edges at the rollers (the same for both: the
        rollers sit at the same point of translated copies of one edge).
    """

    G: tuple
    A: tuple
    B: tuple
    normal: np.ndarray


def path_rolling_contact_forces(kin: PathRollingKinematics, w, w_t, s_t, s_tt, *, body_mass: float,
                                body_inertia: float, roller_mass: float, roller_inertia: float,
                                roller_radius: float, damping: float = 0.0, gravity=None) -> dict:
    """Contact forces on each roller of one pendulum (see the module docstring).

    Parameters
    ----------
    kin : PathRollingKinematics
    w, w_t : array
        Rotor rate (rad/s) and acceleration (rad/s^2) at the samples.
    s_t, s_tt : array
        Arc-length rate (m/s) and acceleration (m/s^2).
    body_mass, body_inertia, roller_mass, roller_inertia, roller_radius : float
        One real pendulum's ``m_G`` (kg), ``I_G`` about G (kg m^2), and each roller's ``m_r``
        (kg), ``I_r`` (kg m^2) and ``r`` (m).
    damping : float
        The rolling model's viscous damping on ``s`` (N s/m, one pendulum): a generalised
        force of the model, not a contact force, that enters the residual.
    gravity : array (..., 2) or None
        The field in the pendulum frame at the samples, m/s^2
        (:func:`cpva_mbs.contact.rolling.pendulum_frame_gravity`); None: weightless.

    Returns
    -------
    dict
        ``normal_A, normal_B`` (N, > 0 pressing on the outer edge), ``tangential_A,
        tangential_B`` (N, along ``t``), ``tangential_residual`` (N: the translation along
        ``t`` left over, ~0 for a motion that satisfies the equation of motion).
    """
    g, a, b = kin.G, kin.A, kin.B
    n = np.asarray(kin.normal, float)
    t = _turn(n)
    a_g = _less_gravity(point_acceleration(*g, w, w_t, s_t, s_tt), gravity)
    a_a = _less_gravity(point_acceleration(*a, w, w_t, s_t, s_tt), gravity)
    a_b = _less_gravity(point_acceleration(*b, w, w_t, s_t, s_tt), gravity)
    # roller spin: absolute rate w - s_t / r for both rollers
    alpha = np.asarray(w_t, float) - np.asarray(s_tt, float) / roller_radius
    tangential = roller_inertia * alpha / roller_radius
    t_a = t_b = tangential
    v = body_mass * a_g + roller_mass * (a_a + a_b) - (t_a + t_b)[..., None] * t
    total = -(v * n).sum(-1)  # N_A + N_B
    residual = (v * t).sum(-1) + damping * np.asarray(s_t, float)
    # body moment about G: N_A c_A + N_B c_B = k
    arm_a, arm_b = a[0] - g[0], b[0] - g[0]
    c_a, c_b = _cross(arm_a, n), _cross(arm_b, n)
    k = (_cross(arm_a, t_a[..., None] * t - roller_mass * a_a) + _cross(arm_b, t_b[..., None] * t - roller_mass * a_b)
         - body_inertia * np.asarray(w_t, float))
    det = c_a - c_b
    normal_a = (k - c_b * total) / det
    normal_b = (c_a * total - k) / det
    return {"normal_A": normal_a, "normal_B": normal_b, "tangential_A": np.array(t_a, float),
            "tangential_B": np.array(t_b, float), "tangential_residual": residual}
