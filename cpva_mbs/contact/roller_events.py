"""Roller-in-slot pendulum with contact events: compliant normal contact, rigid tangential
contact (pure NumPy scalar kernels; Numba compiles them in the Exudyn adapter).

The penalty model (``contact_model = "penalty"``) holds each roller by the Choi normal law
*and* a stick-slip law whose stiction is a stiff, damped tangential spring: its relaxation
rate (~2e6 1/s) forces an implicit solver, whose Newton iterations and Jacobians then follow
every contact switch. Here the normal direction keeps the Choi law (impacts, lift-off,
landings and the normal contact modes stay compliant, as in the penalty model), but the
tangential direction is rigid and switched per roller (*modes*):

* ``ROLLING``: the slip at the outer contact is held at zero by a constraint; its force (the
  Lagrange multiplier) is the friction the contact must carry;
* ``SLIDING``: Coulomb friction ``-mu_d F_n sgn(slip)``, the roller spinning freely;
* ``LIFTED``: off the outer edge (no normal force, no friction).

Mode changes are events located at the step (:func:`next_modes`): rolling -> sliding when the
friction needed exceeds ``mu_s F_n``; sliding -> rolling when friction stops the slip within a
step (a tangential impulse within ``mu_d F_n h``: the slip's Coulomb dynamics are sub-step
at the rollers' milligram spin inertia); lift-off and landing when the outer edge's normal
force vanishes and returns. The edges act within the travel and the end caps beyond it (they
meet the edges tangentially at the end angles), so the boundary's force is continuous there. Without the stiction spring the equations are only as stiff as the normal contact
modes (the body on its rollers, ~4.5 kHz at 875 rpm, rocking ~12 kHz), so an explicit
integrator steps through them.

Coordinates of one pendulum (pendulum frame, rotating with its carrier): ``u = (X, Y, gamma,
psi_A, psi_B)``: roller A's centre (m), the body's rotation from the central pose (rad) and
each roller's spin relative to the carrier (rad). Roller B's centre is ``c_A + R(gamma) b``
and the body's centre of mass ``c_A + R(gamma) g`` (``b = B - A``, ``g = G - A`` of the
central pose). The inner edge carries the normal law with Coulomb friction at ``mu_d``; the end
caps (semicircles on the slot's mid-line at the slot ends) the normal law alone, damped on the
penetration rate. Equations per real pendulum, in rotor-frame components, with the carrier's
rate ``w`` and acceleration ``w'``::

    C u'' + b w' + A^T lambda = f,     A u'' = e      (rolling rows)
    a w' + b . u''            = f_w                   (the pendulum's share of the carrier)

solved as ``u'' = u0 - u1 w'`` (two right-hand sides of one small KKT system), so that the
carrier sees ``D = a - b . u1`` and ``H = f_w - b . u0`` (:func:`loaded_pendulum_terms`).

Gravity: the parameters carry the field ``g`` (ground frame, m/s^2) turned by minus the
pendulum's angular position (:func:`with_gravity`); at the carrier's absolute angle ``theta``
the pendulum frame sees ``g_p = R(-theta) g`` (:func:`frame_gravity`), and the weight of the
body and both rollers, the potential ``V = -sum m_i g_p . p_i``, adds ``sum m_i J_i^T g_p`` to
``f`` and ``sum m_i (J p_i) . g_p = -dV/dtheta`` to ``f_w`` (the points' convective
accelerations less ``g_p``). External generalised forces on ``u`` (``q_ext``: the tree's force
kernels on these coordinates) add to ``f``. A zero field and zero forces leave every float as
in a weightless pendulum. SI units.

The step hook's work (:func:`step_modes`: a pendulum's terms at the step's start, its rollers'
next modes and the projection of a roller that starts to roll) runs for every pendulum of a
tree in one compiled call (:func:`step_all_bodies`, on the pendula's arrays packed as rows), the
same operations per pendulum as :func:`step_modes`.
"""
from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

ROLLING, SLIDING_POSITIVE, SLIDING_NEGATIVE, LIFTED = 0, 1, -1, 2
"""Mode codes of a roller's tangential contact (``SLIDING_*``: the sign of the slip)."""
CIRCULAR, CURVED = 0, 1
"""Slot kinds of an event pendulum: circular (roller_slot, :func:`pendulum_terms`) or curved
polar edges (roller_path, :func:`path_pendulum_terms`)."""

# parameter vector of one pendulum (:func:`pendulum_parameters`)
(P_MG, P_IG, P_MR, P_IR, P_R, P_LK, P_CLR, P_A0X, P_A0Y, P_B0X, P_B0Y, P_BX, P_BY, P_GX, P_GY, P_K, P_M1, P_C,
 P_M2, P_M3, P_MUS, P_MUD, P_CAPA_LO, P_CAPA_HI, P_CAPB_LO, P_CAPB_HI, P_BAUMGARTE, P_GRAVITY_X, P_GRAVITY_Y) = range(29)
N_PARAMETERS = 29
AUX = 11
"""Per roller, what :func:`pendulum_terms` writes into ``aux``: outer penetration (m), its
rate (m/s), normal force (N), slip (m/s), friction force (N, along the edge's tangent; for a
rolling roller at w' = 0, see the next two), ``lambda0``, ``lambda1`` (a rolling roller's
friction is ``-(lambda0 - lambda1 w')``), the slip's effective mass (kg: the tangential
impulse per unit slip, the other roller free), cap penetration (m), cap force (N), cap
penetration rate (m/s)."""

# Scratch of one pendulum's terms: a WORK_ROWS x 5 array, each small vector or matrix of the
# terms a block of its rows (first row below), indexed in place. The compiled kernels evaluate
# the terms several times per solver stage, where allocating these arrays, or even taking
# views of a buffer (a reference count each, in and out of every call), costs about as much
# as the arithmetic.
W_C, W_B, W_F = 0, 5, 6  # C (5 rows), b, f: consecutive, zeroed together
W_SLIP = 7  # both rollers' slip rows (2 rows)
W_ROWS, W_RHS_E = 9, 11  # rolling rows (2 rows) and their right-hand sides (columns 0, 1)
W_LOW = 12  # _solve: Cholesky factor of C (5 rows)
W_ZB, W_ZF, W_CINV, W_Y = 17, 18, 19, 21  # _solve: C^-1 times b, f, the slip rows (2 rows) and the
# rolling rows (2 rows): rows b to the rolling rows solved in one pass
W_U, W_DU, W_QE = 23, 24, 25  # the inputs u, du and q_ext
W_U0, W_U1 = 26, 27  # the outputs u0 and u1
WORK_ROWS = 28
"""Rows (of 5 floats) of scratch that one pendulum's terms need (:func:`_terms`,
:func:`_path_terms`)."""


def pendulum_parameters(*, body_mass, body_inertia, roller_mass, roller_inertia, roller_radius, link_length,
                        clearance, a0, b0, arm_b, arm_g, contact, friction, cap_angles_a, cap_angles_b,
                        baumgarte: float, gravity=(0.0, 0.0)) -> np.ndarray:
    """The parameter vector of one pendulum (SI; angles of the cap centres as polar angles about
    the slot centres, rad; ``baumgarte`` 1/s, the rate at which a rolling roller's slip drift is
    pulled back; ``gravity`` m/s^2, the gravitational acceleration in the pendulum frame when
    the carrier's absolute angle is zero, :func:`pendulum_gravity`)."""
    p = np.zeros(N_PARAMETERS)
    p[P_MG], p[P_IG], p[P_MR], p[P_IR] = body_mass, body_inertia, roller_mass, roller_inertia
    p[P_R], p[P_LK], p[P_CLR] = roller_radius, link_length, clearance
    p[P_A0X], p[P_A0Y] = a0
    p[P_B0X], p[P_B0Y] = b0
    p[P_BX], p[P_BY] = arm_b
    p[P_GX], p[P_GY] = arm_g
    p[P_K], p[P_M1], p[P_C] = contact.stiffness, contact.exponent, contact.damping
    p[P_M2], p[P_M3] = contact.damping_exponent, contact.indentation_exponent
    p[P_MUS], p[P_MUD] = friction.static, friction.dynamic
    p[P_CAPA_LO], p[P_CAPA_HI] = cap_angles_a
    p[P_CAPB_LO], p[P_CAPB_HI] = cap_angles_b
    p[P_BAUMGARTE] = baumgarte
    p[P_GRAVITY_X], p[P_GRAVITY_Y] = gravity
    return p


def pendulum_gravity(gravity, angle: float) -> tuple[float, float]:
    """The gravitational acceleration (m/s^2) in the frame of a pendulum at angular position
    ``angle`` (rad, counter-clockwise on its carrier) when the carrier's absolute angle is zero:
    the ground-frame ``gravity`` ``(g_x, g_y)`` turned by ``-angle`` (``(0, 0)`` for None). The
    kernels turn it by minus the carrier's absolute angle (:func:`frame_gravity`)."""
    if gravity is None:
        return 0.0, 0.0
    gx, gy = float(gravity[0]), float(gravity[1])
    if gx == 0.0 and gy == 0.0:
        return 0.0, 0.0
    c, s = math.cos(angle), math.sin(angle)
    return c * gx + s * gy, -s * gx + c * gy


def with_gravity(p, gravity, angle: float) -> np.ndarray:
    """A copy of the parameter vector ``p`` (circular or curved slots) with the weight of a
    pendulum at angular position ``angle`` (rad) in the ground-frame field ``gravity``
    (m/s^2, or None: weightless) (:func:`pendulum_gravity`)."""
    out = np.array(p, float)
    out[P_GRAVITY_X], out[P_GRAVITY_Y] = pendulum_gravity(gravity, angle)
    return out


@register_jitable
def frame_gravity(p, theta):
    """``(g_x, g_y)`` (m/s^2): the gravitational acceleration in the pendulum frame at the
    carrier's absolute angle ``theta`` (rad), ``R(-theta)`` times the parameters' vector."""
    gx, gy = p[P_GRAVITY_X], p[P_GRAVITY_Y]
    if gx == 0.0 and gy == 0.0:
        return 0.0, 0.0
    c, s = math.cos(theta), math.sin(theta)
    return c * gx + s * gy, -s * gx + c * gy


@register_jitable
def choi(delta, rate, k, m1, c, m2, m3):
    """The Choi normal force (N) at penetration ``delta`` (m) and its rate (m/s): 0 out of
    contact, never pulling (:func:`cpva_mbs.contact.normal.normal_force`)."""
    if delta <= 0.0:
        return 0.0
    force = k * delta**m1
    if c != 0.0:
        r = rate if m2 == 1.0 else math.copysign(abs(rate) ** m2, rate)
        force += c * r * delta**m3
    return force if force > 0.0 else 0.0


@register_jitable
def _cap(rho, rho_t, phi, phi_t, lo, hi, radius, half_width):
    """Penetration into the nearer end cap, its rate, and the unit vector from the cap centre to
    the roller centre in (e_rho, e_phi) components; inside the travel minus the arc to the
    nearer end and its closing speed (:func:`cpva_mbs.contact.curved_slot.cap_penetration`)."""
    if phi > hi:
        end = hi
    elif phi < lo:
        end = lo
    elif phi >= 0.5 * (lo + hi):
        return rho * (phi - hi), rho_t * (phi - hi) + rho * phi_t, 0.0, 0.0
    else:
        return rho * (lo - phi), rho_t * (lo - phi) - rho * phi_t, 0.0, 0.0
    d = phi - end
    sd, cd = math.sin(d), math.cos(d)
    er = rho - radius * cd
    ep = radius * sd
    dist = math.sqrt(er * er + ep * ep + 1e-30)
    rate = (er * (rho_t + radius * sd * phi_t) + ep * radius * cd * phi_t) / dist
    return dist - half_width, rate, er / dist, ep / dist


@register_jitable
def _inertia(w, gx, gy, p, work):
    """The pendulum's inertia in its coordinates ``u`` (rates ``du``; the rows :data:`W_U` and
    :data:`W_DU` of the scratch ``work``, :data:`WORK_ROWS` x 5) on a carrier turning at ``w``,
    in the gravitational field ``(gx, gy)`` (m/s^2, pendulum frame): the relative mass matrix
    ``C``, the coupling ``b`` and the convective and gravity forces ``f`` on ``u`` into the
    rows :data:`W_C`, :data:`W_B` and :data:`W_F` of ``work``. Returns the carrier's inertia
    ``a``, its convective and gravity torque ``f_w`` and, per point (roller A, roller B, the
    body's centre of mass), the x and y components of their positions (pendulum frame),
    relative velocities, Jacobian columns for gamma and relative convective accelerations
    (tuples of 3). Gravity enters as a uniform acceleration of the frame: each point's absolute
    convective acceleration less ``g``, so that ``f += sum m J_i^T g`` and
    ``f_w += sum m (J p_i) . g``, the derivatives of minus the potential ``-sum m g . p_i``."""
    x, y, gam = work[W_U, 0], work[W_U, 1], work[W_U, 2]
    dx, dy, dgam = work[W_DU, 0], work[W_DU, 1], work[W_DU, 2]
    cg, sg = math.cos(gam), math.sin(gam)
    rbx, rby = cg * p[P_BX] - sg * p[P_BY], sg * p[P_BX] + cg * p[P_BY]
    rgx, rgy = cg * p[P_GX] - sg * p[P_GY], sg * p[P_GX] + cg * p[P_GY]
    # points (pendulum frame: roller A, roller B, body's centre of mass), their relative
    # velocities, Jacobian columns for gamma, and the relative convective accelerations
    pts_x, pts_y = (x, x + rbx, x + rgx), (y, y + rby, y + rgy)
    jg_x, jg_y = (0.0, -rby, -rgy), (0.0, rbx, rgx)  # d point / d gamma
    vel_x = (dx + dgam * jg_x[0], dx + dgam * jg_x[1], dx + dgam * jg_x[2])
    vel_y = (dy + dgam * jg_y[0], dy + dgam * jg_y[1], dy + dgam * jg_y[2])
    kap_x = (0.0, -dgam * dgam * rbx, -dgam * dgam * rgx)
    kap_y = (0.0, -dgam * dgam * rby, -dgam * dgam * rgy)
    masses = (p[P_MR], p[P_MR], p[P_MG])
    for r in range(W_C, W_F + 1):  # C, b and f accumulate
        for s in range(5):
            work[r, s] = 0.0
    a = 0.0
    f_w = 0.0
    weighed = gx != 0.0 or gy != 0.0
    for i in range(3):
        m = masses[i]
        px, py = pts_x[i], pts_y[i]
        jpx, jpy = -py, px  # J p: the point's velocity per unit carrier rate
        # absolute convective acceleration: kappa + 2 w J v - w^2 p
        hx = kap_x[i] - 2.0 * w * vel_y[i] - w * w * px
        hy = kap_y[i] + 2.0 * w * vel_x[i] - w * w * py
        if weighed:  # a uniform field: the frame accelerating at -g
            hx -= gx
            hy -= gy
        a += m * (px * px + py * py)
        cols_x = (1.0, 0.0, jg_x[i])
        cols_y = (0.0, 1.0, jg_y[i])
        for r in range(3):
            work[W_B, r] += m * (cols_x[r] * jpx + cols_y[r] * jpy)
            work[W_F, r] -= m * (cols_x[r] * hx + cols_y[r] * hy)
            for s in range(3):
                work[W_C + r, s] += m * (cols_x[r] * cols_x[s] + cols_y[r] * cols_y[s])
        f_w -= m * (jpx * hx + jpy * hy)
    a += p[P_IG] + 2.0 * p[P_IR]
    work[W_B, 2] += p[P_IG]
    work[W_B, 3] += p[P_IR]
    work[W_B, 4] += p[P_IR]
    work[W_C + 2, 2] += p[P_IG]
    work[W_C + 3, 3] += p[P_IR]
    work[W_C + 4, 4] += p[P_IR]
    return a, f_w, pts_x, pts_y, vel_x, vel_y, jg_x, jg_y, kap_x, kap_y


@register_jitable
def _cholesky(work):
    """The lower Cholesky factor of the symmetric positive definite 5 x 5 ``C`` (rows
    :data:`W_C` of ``work``) into the rows :data:`W_LOW`."""
    for i in range(5):
        for j in range(i + 1):
            acc = work[W_C + i, j]
            for k in range(j):
                acc -= work[W_LOW + i, k] * work[W_LOW + j, k]
            if i == j:
                work[W_LOW + i, i] = math.sqrt(acc)
            else:
                work[W_LOW + i, j] = acc / work[W_LOW + j, j]
        for j in range(i + 1, 5):
            work[W_LOW + i, j] = 0.0


@register_jitable
def _cholesky_solve(work, rhs, out, count):
    """Rows ``out`` to ``out + count - 1`` of ``work`` = C^-1 times its rows ``rhs`` to
    ``rhs + count - 1``, for C = L L^T with L in the rows :data:`W_LOW` (forward, then back
    substitution). The right-hand sides are interleaved, so that their chains of divisions
    overlap; each one's operations are those of a solve on its own."""
    for i in range(5):
        for c in range(count):
            acc = work[rhs + c, i]
            for k in range(i):
                acc -= work[W_LOW + i, k] * work[out + c, k]
            work[out + c, i] = acc / work[W_LOW + i, i]
    for i in range(4, -1, -1):
        for c in range(count):
            acc = work[out + c, i]
            for k in range(i + 1, 5):
                acc -= work[W_LOW + k, i] * work[out + c, k]
            work[out + c, i] = acc / work[W_LOW + i, i]


@register_jitable
def _solve(a, f_w, active_0, active_1, n_rows, aux, work):
    """The KKT system [C A^T; A 0] [u; l] = [r; e] of a pendulum with ``n_rows`` rolling rows
    (their rollers ``active_0``, ``active_1``) for the two right-hand sides (f, e) and (b, 0),
    through the Schur complement of the (positive definite) mass matrix C:
    S l = A C^-1 r - e with S = A C^-1 A^T, u = C^-1 (r - A^T l). ``C``, ``b``, ``f``, the
    rolling rows ``A``, their right-hand sides ``e`` and both rollers' slip rows are the rows
    :data:`W_C` to :data:`W_RHS_E` of the scratch ``work``, which also holds the factor and
    solves. Writes ``u0`` and ``u1`` into its rows :data:`W_U0` and :data:`W_U1`, each rolling
    roller's multipliers and both rollers' slip masses 1 / (A_j C^-1 A_j^T) into ``aux``;
    returns ``(D, H)``."""
    _cholesky(work)
    _cholesky_solve(work, W_B, W_ZB, 4 + n_rows)  # b, f, the slip rows and the rolling rows (C^-1 A^T)
    # S (n_rows x n_rows, at most 2) and the multipliers of both right-hand sides
    s00 = s01 = s11 = 0.0
    g0f = g1f = g0b = g1b = 0.0
    for r in range(5):
        if n_rows > 0:
            s00 += work[W_ROWS, r] * work[W_Y, r]
            g0f += work[W_ROWS, r] * work[W_ZF, r]
            g0b += work[W_ROWS, r] * work[W_ZB, r]
        if n_rows > 1:
            s01 += work[W_ROWS, r] * work[W_Y + 1, r]
            s11 += work[W_ROWS + 1, r] * work[W_Y + 1, r]
            g1f += work[W_ROWS + 1, r] * work[W_ZF, r]
            g1b += work[W_ROWS + 1, r] * work[W_ZB, r]
    l0f = l1f = l0b = l1b = 0.0
    if n_rows == 1:
        l0f = (g0f - work[W_RHS_E, 0]) / s00
        l0b = g0b / s00
    elif n_rows == 2:
        det = s00 * s11 - s01 * s01
        e0, e1 = g0f - work[W_RHS_E, 0], g1f - work[W_RHS_E, 1]
        l0f, l1f = (s11 * e0 - s01 * e1) / det, (s00 * e1 - s01 * e0) / det
        l0b, l1b = (s11 * g0b - s01 * g1b) / det, (s00 * g1b - s01 * g0b) / det
    for r in range(5):
        u0r, u1r = work[W_ZF, r], work[W_ZB, r]
        if n_rows > 0:
            u0r -= work[W_Y, r] * l0f
            u1r -= work[W_Y, r] * l0b
        if n_rows > 1:
            u0r -= work[W_Y + 1, r] * l1f
            u1r -= work[W_Y + 1, r] * l1b
        work[W_U0, r] = u0r
        work[W_U1, r] = u1r
    for q in range(n_rows):
        base = (active_0 if q == 0 else active_1) * AUX
        lam_f, lam_b = (l0f, l0b) if q == 0 else (l1f, l1b)
        aux[base + 5] = lam_f
        aux[base + 6] = lam_b
        aux[base + 4] = -lam_f  # the friction at w' = 0; the full one: -(l0 - l1 w')
    # effective mass of each roller's slip, the other roller free
    for j in range(2):
        acc = 0.0
        for r in range(5):
            acc += work[W_SLIP + j, r] * work[W_CINV + j, r]
        aux[j * AUX + 7] = 1.0 / acc
    d = a
    h = f_w
    for r in range(5):
        d -= work[W_B, r] * work[W_U1, r]
        h -= work[W_B, r] * work[W_U0, r]
    return d, h


@register_jitable
def _store_roller(aux, j, delta, rate, fn, slip, ft, cap, fc, cap_rate):
    """Roller ``j``'s block of ``aux`` (:data:`AUX` values) at the step's state: penetration,
    its rate, normal force, slip, tangential force, the multipliers and slip mass (zero until
    :func:`_solve` sets them), cap penetration, cap force and the cap penetration's rate."""
    base = j * AUX
    aux[base + 0] = delta
    aux[base + 1] = rate
    aux[base + 2] = fn
    aux[base + 3] = slip
    aux[base + 4] = ft
    aux[base + 5] = 0.0
    aux[base + 6] = 0.0
    aux[base + 7] = 0.0
    aux[base + 8] = cap
    aux[base + 9] = fc
    aux[base + 10] = cap_rate


@register_jitable
def pendulum_terms(u, du, w, p, modes, out_u0, out_u1, aux):
    """One weightless pendulum's share of the equations (module docstring), without external
    forces on its coordinates: :func:`loaded_pendulum_terms` at ``theta = 0`` with zero
    parameter gravity and no ``q_ext``."""
    return loaded_pendulum_terms(u, du, w, 0.0, np.zeros(5), p, modes, out_u0, out_u1, aux)


@register_jitable
def _loaded_inertia(w, theta, p, work):
    """:func:`_inertia` in the parameters' gravity turned by the carrier's angle ``theta`` (rad)
    into the pendulum frame, with the external forces ``q_ext`` added to ``f``."""
    gx, gy = frame_gravity(p, theta)
    out = _inertia(w, gx, gy, p, work)
    _add_external(work)
    return out


@register_jitable
def _add_external(work):
    """``f += q_ext`` (the rows :data:`W_F` and :data:`W_QE` of ``work``; entries that are zero
    are skipped, so that a pendulum without external forces keeps the very same floats)."""
    for r in range(5):
        if work[W_QE, r] != 0.0:
            work[W_F, r] += work[W_QE, r]


@register_jitable
def _load(work, u, du, q_ext):
    """The rows :data:`W_U`, :data:`W_DU` and :data:`W_QE` of ``work``: ``u``, ``du``, ``q_ext``."""
    for r in range(5):
        work[W_U, r] = u[r]
        work[W_DU, r] = du[r]
        work[W_QE, r] = q_ext[r]


@register_jitable
def _unload(work, out_u0, out_u1):
    """``out_u0``, ``out_u1``: the rows :data:`W_U0` and :data:`W_U1` of ``work``."""
    for r in range(5):
        out_u0[r] = work[W_U0, r]
        out_u1[r] = work[W_U1, r]


@register_jitable
def loaded_pendulum_terms(u, du, w, theta, q_ext, p, modes, out_u0, out_u1, aux):
    """One pendulum's share of the equations (module docstring): writes ``u0``, ``u1`` (5 each:
    ``u'' = u0 - u1 w'``) and ``aux`` (2 x :data:`AUX`, per roller A, B) and returns
    ``(D, H)`` (kg m^2 and N m), the carrier's extra inertia and the pendulum's convective
    and gravity torque on it. ``modes``: the two rollers' tangential modes; ``theta`` (rad):
    the carrier's absolute angle, which turns the parameters' gravity into the pendulum frame
    (:func:`frame_gravity`); ``q_ext`` (5; N, N, N m, N m, N m): external generalised forces
    on ``u`` (of one real pendulum), added to ``f``."""
    return _kind_terms(CIRCULAR, u, du, w, theta, q_ext, p, modes, out_u0, out_u1, aux, np.empty((WORK_ROWS, 5)))


@register_jitable
def _terms(w, theta, p, modes, aux, work):
    """:func:`loaded_pendulum_terms` on the scratch ``work`` (:data:`WORK_ROWS` x 5), which holds
    ``u``, ``du`` and ``q_ext`` (:func:`_load`) and receives ``u0`` and ``u1``
    (:func:`_unload`); its other rows are overwritten."""
    a, f_w, pts_x, pts_y, vel_x, vel_y, jg_x, jg_y, kap_x, kap_y = _loaded_inertia(w, theta, p, work)
    # contacts of the two rollers
    r_roll, lk, clr = p[P_R], p[P_LK], p[P_CLR]
    k, m1, c, m2, m3 = p[P_K], p[P_M1], p[P_C], p[P_M2], p[P_M3]
    for r in range(W_ROWS, W_RHS_E + 1):  # rolling rows and their right-hand sides
        for s in range(5):
            work[r, s] = 0.0
    active_0 = active_1 = 0
    n_rows = 0
    for j in range(2):
        i = j  # point index of roller j
        cx, cy = p[P_A0X + 2 * j], p[P_A0Y + 2 * j]
        dxr, dyr = pts_x[i] - cx, pts_y[i] - cy
        rho = math.sqrt(dxr * dxr + dyr * dyr)
        nx, ny = dxr / rho, dyr / rho
        tx, ty = -ny, nx
        vx, vy = vel_x[i], vel_y[i]
        vn = nx * vx + ny * vy
        vt = tx * vx + ty * vy
        spin = work[W_DU, 3 + j]
        # the polar angle on the branch of the slot's caps (their angles may pass +-pi)
        lo, hi = p[P_CAPA_LO + 2 * j], p[P_CAPA_HI + 2 * j]
        mid = 0.5 * (lo + hi)
        phi = math.atan2(dyr, dxr)
        phi = phi - 2.0 * math.pi * math.floor((phi - mid) / (2.0 * math.pi) + 0.5)
        phi_t = vt / rho
        # the edges bound the travel, the end caps (tangent to them at the end angles) beyond it
        on_edge = lo <= phi <= hi
        delta = rho - lk
        fn = choi(delta, vn, k, m1, c, m2, m3) if on_edge else 0.0
        slip = vt + r_roll * spin
        # inner edge, Coulomb friction on its own slip
        inner = (lk - clr) - rho
        fi = choi(inner, -vn, k, m1, c, m2, m3) if on_edge else 0.0
        slip_in = vt - r_roll * spin
        fti = 0.0
        if fi > 0.0 and slip_in != 0.0:
            fti = -p[P_MUD] * fi * (1.0 if slip_in > 0.0 else -1.0)
        cap, cap_rate, ur, up = _cap(rho, vn, phi, phi_t, lo, hi, lk - 0.5 * clr, 0.5 * clr)
        fc = choi(cap, cap_rate, k, m1, c, m2, m3)
        mode = modes[j]
        ft = 0.0
        if mode == SLIDING_POSITIVE:
            ft = -p[P_MUD] * fn
        elif mode == SLIDING_NEGATIVE:
            ft = p[P_MUD] * fn
        # force on the roller's centre (rotor-frame components) and moment about it
        fx = (-fn + fi - fc * ur) * nx + (ft + fti - fc * up) * tx
        fy = (-fn + fi - fc * ur) * ny + (ft + fti - fc * up) * ty
        moment = r_roll * (ft - fti)
        cols_x = (1.0, 0.0, jg_x[i])
        cols_y = (0.0, 1.0, jg_y[i])
        for r in range(3):
            work[W_F, r] += cols_x[r] * fx + cols_y[r] * fy
        work[W_F, 3 + j] += moment
        if mode == ROLLING:
            # slip = t . v + r spin = 0; d/dt: t . (P u'' + kappa) + t' . v + r spin'' = 0
            ndx, ndy = (vx - vn * nx) / rho, (vy - vn * ny) / rho
            tdx, tdy = -ndy, ndx
            _rolling_row(work, n_rows, j, tx, ty, cols_x, cols_y, r_roll,
                         -(tdx * vx + tdy * vy + tx * kap_x[i] + ty * kap_y[i]) - p[P_BAUMGARTE] * slip)
            if n_rows == 0:
                active_0 = j
            else:
                active_1 = j
            n_rows += 1
        _store_roller(aux, j, delta, vn, fn, slip, ft, cap, fc, cap_rate)
    _slip_row(p, 0, work, W_SLIP)
    _slip_row(p, 1, work, W_SLIP + 1)
    return _solve(a, f_w, active_0, active_1, n_rows, aux, work)


@register_jitable
def _roller_point(p, j, work):
    """Roller ``j``'s (0: A, 1: B) centre (m, pendulum frame) and its Jacobian column for gamma
    (m/rad) at the pose of the row :data:`W_U` of ``work``."""
    x, y, gam = work[W_U, 0], work[W_U, 1], work[W_U, 2]
    if j == 0:
        return x, y, 0.0, 0.0
    cg, sg = math.cos(gam), math.sin(gam)
    rbx, rby = cg * p[P_BX] - sg * p[P_BY], sg * p[P_BX] + cg * p[P_BY]
    return x + rbx, y + rby, -rby, rbx


@register_jitable
def _rolling_row(work, n_rows, j, tx, ty, cols_x, cols_y, r_roll, rhs):
    """Roller ``j``'s rolling constraint (its slip's rate, ``t . (P u'') + r_roll psi_j'' = rhs``)
    as the row ``n_rows`` of the rolling rows of ``work``."""
    for r in range(3):
        work[W_ROWS + n_rows, r] = tx * cols_x[r] + ty * cols_y[r]
    work[W_ROWS + n_rows, 3 + j] = r_roll
    work[W_RHS_E, n_rows] = rhs


@register_jitable
def _slip_row_at(kind, u, p, j):
    """:func:`slip_row` (``kind`` :data:`CIRCULAR`) or :func:`path_slip_row` (:data:`CURVED`)."""
    work = np.empty((WORK_ROWS, 5))
    for r in range(3):  # the pose (X, Y in m, gamma in rad)
        work[W_U, r] = u[r]
    if kind == CURVED:
        _path_slip_row(p, j, work, W_SLIP)
    else:
        _slip_row(p, j, work, W_SLIP)
    return work[W_SLIP].copy()


@register_jitable
def _write_slip_row(work, k, j, tx, ty, jgx, jgy, radius):
    """Roller ``j``'s slip row into the row ``k`` of ``work``: its centre's velocity along the
    unit tangent ``(tx, ty)`` (Jacobian column for gamma ``(jgx, jgy)``) plus ``radius psi_j'``."""
    for r in range(5):
        work[k, r] = 0.0
    work[k, 0], work[k, 1], work[k, 2] = tx, ty, tx * jgx + ty * jgy
    work[k, 3 + j] = radius


@register_jitable
def slip_row(u, p, j):
    """The slip row ``A`` (5) of roller ``j`` (0: A, 1: B) at pose ``u``: slip = A . u'."""
    return _slip_row_at(CIRCULAR, u, p, j)


@register_jitable
def _slip_row(p, j, work, k):
    """:func:`slip_row` at the pose ``u`` of the row :data:`W_U` of ``work``, into its row ``k``."""
    px, py, jgx, jgy = _roller_point(p, j, work)
    dxr, dyr = px - p[P_A0X + 2 * j], py - p[P_A0Y + 2 * j]
    rho = math.sqrt(dxr * dxr + dyr * dyr)
    tx, ty = -dyr / rho, dxr / rho
    _write_slip_row(work, k, j, tx, ty, jgx, jgy, p[P_R])


@register_jitable
def mass_matrix(u, p):
    """The pendulum's relative mass matrix ``C`` (5 x 5, kg and kg m^2) at pose ``u``."""
    gam = u[2]
    cg, sg = math.cos(gam), math.sin(gam)
    rbx, rby = cg * p[P_BX] - sg * p[P_BY], sg * p[P_BX] + cg * p[P_BY]
    rgx, rgy = cg * p[P_GX] - sg * p[P_GY], sg * p[P_GX] + cg * p[P_GY]
    out = np.zeros((5, 5))
    for m, jx, jy in ((p[P_MR], 0.0, 0.0), (p[P_MR], -rby, rbx), (p[P_MG], -rgy, rgx)):
        cols_x = (1.0, 0.0, jx)
        cols_y = (0.0, 1.0, jy)
        for r in range(3):
            for s in range(3):
                out[r, s] += m * (cols_x[r] * cols_x[s] + cols_y[r] * cols_y[s])
    out[2, 2] += p[P_IG]
    out[3, 3] += p[P_IR]
    out[4, 4] += p[P_IR]
    return out


@register_jitable
def next_modes(modes, aux, w_t, step, mu_s, mu_d, out):
    """The rollers' modes for the next step (module docstring) from the state at its start
    (``aux`` of :func:`pendulum_terms` there, the carrier's acceleration ``w_t``, the step
    ``step`` s); writes them into ``out`` and returns a bit mask of the rollers whose slip must
    be projected to zero now (bit 0: A, bit 1: B)."""
    project = 0
    for j in range(2):
        base = j * AUX
        fn, slip, m_slip = aux[base + 2], aux[base + 3], aux[base + 7]
        mode = modes[j]
        if fn <= 0.0:  # off the outer edge (or past the slot end, in its cap)
            out[j] = LIFTED
            continue
        if mode == ROLLING:
            needed = -(aux[base + 5] - aux[base + 6] * w_t)
            if abs(needed) > mu_s * fn:
                out[j] = SLIDING_NEGATIVE if needed > 0.0 else SLIDING_POSITIVE
            else:
                out[j] = ROLLING
            continue
        # sliding or landing: roll once friction can stop the slip within this step
        stops = m_slip > 0.0 and abs(slip) * m_slip <= mu_d * fn * step
        reversed_ = (mode == SLIDING_POSITIVE and slip <= 0.0) or (mode == SLIDING_NEGATIVE and slip >= 0.0)
        if stops or reversed_:
            out[j] = ROLLING
            project |= 1 << j
        else:
            out[j] = SLIDING_POSITIVE if slip > 0.0 else SLIDING_NEGATIVE
    return project


# -- curved slots (the roller_path morphology) -------------------------------------------------
# Roller pendulum in CURVED slots with contact events: :mod:`cpva_mbs.contact.roller_events`
# (compliant normal contact, rigid switched tangential contact) with each roller's outer edge a
# polar curve ``R(phi)`` about the roller's own centre instead of a circle (SI units).
#
# Same coordinates ``u = (X, Y, gamma, psi_A, psi_B)``, the same equations, modes, ``aux`` layout
# and contract as :func:`cpva_mbs.contact.roller_events.pendulum_terms`: only the slot geometry
# differs, that of :mod:`cpva_mbs.contact.curved_slot` (the roller_path morphology's penalty
# model). For roller ``j`` about its centre ``c_j`` with polar angle ``phi`` measured
# counter-clockwise from the axis angle ``theta_j`` (``e_rho``, ``e_phi`` the polar unit vectors
# in the pendulum frame), ``R(phi)`` a power series, ``g = R'/R``, ``w = 1/sqrt(1 + g^2)``
# (``cos(delta)``):
#
# * outward normal ``n = w (e_rho - g e_phi)``, tangent ``t = w (e_phi + g e_rho)`` (``n x t = 1``,
#   ``J n = t``);
# * outer penetration ``(rho - R(phi)) w`` (:func:`~cpva_mbs.contact.curved_slot.edge_kinematics`)
#   and its exact time derivative ``(rho' - R' phi') w + (rho - R) (dw/dphi) phi'`` (the penalty
#   model drops the last term, ``O(penetration x curvature)``: ~1e-5 relative);
# * inner edge ``slot_clearance`` inside the outer one along ``n``: penetration
#   ``-(rho - R) w - clearance``;
# * slip at the outer contact ``t . c_j' + r psi_j'``; the outer normal force ``-F_n n``, friction
#   along ``t``; the rolling row's time derivative uses ``dt/dphi``;
# * end caps: circles of radius ``clearance/2`` about the slot mid-line points at the travel's end
#   angles (``(phi, radius)`` each, :meth:`cpva_mbs.components.morphologies.roller_path.RollerPathGroup.cap_centres`),
#   the geometry of :func:`~cpva_mbs.contact.curved_slot.cap_penetration`; edges act within the
#   travel only.
#
# On a circle (``R = l'``, axis angle 0, cap radii ``l' - clearance/2``) every term is
# roller_events' (tests/integration/test_roller_path_events.py checks this to rounding).
#
# Parameter vector: roller_events' :data:`~cpva_mbs.contact.roller_events.N_PARAMETERS` entries
# (``P_LK`` unused; the cap angles are polar angles relative to the axis angles) followed by
# :data:`P_AXIS_A`, :data:`P_AXIS_B`, the four cap radii, the number of series coefficients and
# the coefficients of ``R(phi)`` (lowest order first; one series for both rollers: translated
# copies about translated centres). :func:`path_pendulum_parameters` builds it
# (:meth:`cpva_mbs.components.morphologies.roller_path.RollerPathGroup.event_parameters` for a group).

P_AXIS_A, P_AXIS_B = N_PARAMETERS, N_PARAMETERS + 1
"""Axis angle (rad, pendulum frame) of ``phi = 0`` for roller A's and B's polar edge."""
P_CAPR_A_LO, P_CAPR_A_HI, P_CAPR_B_LO, P_CAPR_B_HI = range(N_PARAMETERS + 2, N_PARAMETERS + 6)
"""Radii (m) of the cap centres about each roller's centre, at the low and the high end."""
P_NCOEF = N_PARAMETERS + 6
"""Number of coefficients of ``R(phi)``; they follow from :data:`P_COEF` on."""
P_COEF = N_PARAMETERS + 7


def path_pendulum_parameters(*, radius_series, axis_angles, cap_ends_a, cap_ends_b, **kwargs) -> np.ndarray:
    """The parameter vector of one pendulum in curved slots (module docstring).

    Parameters
    ----------
    radius_series : sequence of float
        Coefficients of ``R(phi)`` (m), lowest order first
        (:attr:`cpva_mbs.contact.curved_slot.PolarEdge.radius`).
    axis_angles : (float, float)
        Direction (rad, pendulum frame) of ``phi = 0`` about roller A's and B's centre.
    cap_ends_a, cap_ends_b : ((phi_lo, radius_lo), (phi_hi, radius_hi))
        Each roller's cap centres: polar angle (rad, relative to its axis) and radius (m).
    **kwargs
        :func:`cpva_mbs.contact.roller_events.pendulum_parameters`'s arguments except the cap
        angles (taken from the ends) and ``link_length`` (unused; default the series' constant).
    """
    coefficients = np.asarray(radius_series, float)
    kwargs.setdefault("link_length", float(coefficients[0]))
    (lo_a, r_lo_a), (hi_a, r_hi_a) = cap_ends_a
    (lo_b, r_lo_b), (hi_b, r_hi_b) = cap_ends_b
    base = pendulum_parameters(cap_angles_a=(lo_a, hi_a), cap_angles_b=(lo_b, hi_b), **kwargs)
    extra = np.array([axis_angles[0], axis_angles[1], r_lo_a, r_hi_a, r_lo_b, r_hi_b, float(len(coefficients))])
    return np.concatenate([base, extra, coefficients])


@register_jitable
def edge_shape(p, phi):
    """``(R, R', R'')`` (m, m/rad, m/rad^2) of the parameters' series at ``phi`` (Horner)."""
    n = int(p[P_NCOEF])
    r0 = r1 = r2 = 0.0
    for k in range(n - 1, -1, -1):
        c = p[P_COEF + k]
        r2 = r2 * phi + k * (k - 1) * c if k >= 2 else r2
        r1 = r1 * phi + k * c if k >= 1 else r1
        r0 = r0 * phi + c
    return r0, r1, r2


@register_jitable
def _frame(px, py, p, j):
    """Roller ``j``'s polar coordinates about its centre: ``(rho, phi, er_x, er_y)``, ``phi``
    relative to its axis on the branch of its caps (their mid-angle within pi)."""
    dxr, dyr = px - p[P_A0X + 2 * j], py - p[P_A0Y + 2 * j]
    rho = math.sqrt(dxr * dxr + dyr * dyr)
    lo, hi = p[P_CAPA_LO + 2 * j], p[P_CAPA_HI + 2 * j]
    mid = 0.5 * (lo + hi)
    phi = math.atan2(dyr, dxr) - p[P_AXIS_A + j]
    phi = phi - 2.0 * math.pi * math.floor((phi - mid) / (2.0 * math.pi) + 0.5)
    return rho, phi, dxr / rho, dyr / rho


@register_jitable
def _path_cap(rho, rho_t, phi, phi_t, lo, hi, r_lo, r_hi, half_width):
    """Penetration into the nearer end cap, its rate and the unit vector from the cap centre to
    the roller centre in (e_rho, e_phi) components (caps at ``(lo, r_lo)`` and ``(hi, r_hi)``);
    inside the travel minus the arc to the nearer end and its closing speed
    (:func:`cpva_mbs.contact.curved_slot.cap_penetration`)."""
    if phi > hi:
        end, radius = hi, r_hi
    elif phi < lo:
        end, radius = lo, r_lo
    elif phi >= 0.5 * (lo + hi):
        return rho * (phi - hi), rho_t * (phi - hi) + rho * phi_t, 0.0, 0.0
    else:
        return rho * (lo - phi), rho_t * (lo - phi) - rho * phi_t, 0.0, 0.0
    d = phi - end
    sd, cd = math.sin(d), math.cos(d)
    er = rho - radius * cd
    ep = radius * sd
    dist = math.sqrt(er * er + ep * ep + 1e-30)
    rate = (er * (rho_t + radius * sd * phi_t) + ep * radius * cd * phi_t) / dist
    return dist - half_width, rate, er / dist, ep / dist


@register_jitable
def path_pendulum_terms(u, du, w, p, modes, out_u0, out_u1, aux):
    """:func:`loaded_path_pendulum_terms` of a weightless pendulum without external forces
    (``theta = 0``, zero parameter gravity, no ``q_ext``)."""
    return loaded_path_pendulum_terms(u, du, w, 0.0, np.zeros(5), p, modes, out_u0, out_u1, aux)


@register_jitable
def loaded_path_pendulum_terms(u, du, w, theta, q_ext, p, modes, out_u0, out_u1, aux):
    """:func:`cpva_mbs.contact.roller_events.loaded_pendulum_terms` for curved slots (module
    docstring): writes ``u0``, ``u1`` (``u'' = u0 - u1 w'``) and ``aux`` (2 x :data:`AUX`; the
    penetration and its rate along the edge's normal, the slip and friction along its tangent)
    and returns ``(D, H)`` (kg m^2, N m); ``theta`` (rad) the carrier's absolute angle,
    ``q_ext`` the external generalised forces on ``u``."""
    return _kind_terms(CURVED, u, du, w, theta, q_ext, p, modes, out_u0, out_u1, aux, np.empty((WORK_ROWS, 5)))


@register_jitable
def _path_terms(w, theta, p, modes, aux, work):
    """:func:`loaded_path_pendulum_terms` on the scratch ``work`` (:data:`WORK_ROWS` x 5), as
    :func:`_terms`."""
    a, f_w, pts_x, pts_y, vel_x, vel_y, jg_x, jg_y, kap_x, kap_y = _loaded_inertia(w, theta, p, work)
    r_roll, clr = p[P_R], p[P_CLR]
    k, m1, c, m2, m3 = p[P_K], p[P_M1], p[P_C], p[P_M2], p[P_M3]
    for r in range(W_ROWS, W_RHS_E + 1):  # rolling rows and their right-hand sides
        for s in range(5):
            work[r, s] = 0.0
    active_0 = active_1 = 0
    n_rows = 0
    for j in range(2):
        i = j
        rho, phi, erx, ery = _frame(pts_x[i], pts_y[i], p, j)
        epx, epy = -ery, erx
        vx, vy = vel_x[i], vel_y[i]
        rho_t = erx * vx + ery * vy
        phi_t = (epx * vx + epy * vy) / rho
        big_r, slope, curv = edge_shape(p, phi)
        g = slope / big_r
        g_phi = curv / big_r - g * g
        wn = 1.0 / math.sqrt(1.0 + g * g)
        w_phi = -g * g_phi * wn * wn * wn
        nx, ny = wn * (erx - g * epx), wn * (ery - g * epy)
        tx, ty = -ny, nx  # = w (e_phi + g e_rho)
        vt = tx * vx + ty * vy
        spin = work[W_DU, 3 + j]
        lo, hi = p[P_CAPA_LO + 2 * j], p[P_CAPA_HI + 2 * j]
        on_edge = lo <= phi <= hi
        gap = rho - big_r
        delta = gap * wn
        rate = (rho_t - slope * phi_t) * wn + gap * w_phi * phi_t
        fn = choi(delta, rate, k, m1, c, m2, m3) if on_edge else 0.0
        slip = vt + r_roll * spin
        inner = -delta - clr
        fi = choi(inner, -rate, k, m1, c, m2, m3) if on_edge else 0.0
        slip_in = vt - r_roll * spin
        fti = 0.0
        if fi > 0.0 and slip_in != 0.0:
            fti = -p[P_MUD] * fi * (1.0 if slip_in > 0.0 else -1.0)
        cap, cap_rate, ur, up = _path_cap(rho, rho_t, phi, phi_t, lo, hi, p[P_CAPR_A_LO + 2 * j],
                                          p[P_CAPR_A_HI + 2 * j], 0.5 * clr)
        fc = choi(cap, cap_rate, k, m1, c, m2, m3)
        mode = modes[j]
        ft = 0.0
        if mode == SLIDING_POSITIVE:
            ft = -p[P_MUD] * fn
        elif mode == SLIDING_NEGATIVE:
            ft = p[P_MUD] * fn
        fx = (-fn + fi) * nx + (ft + fti) * tx - fc * (ur * erx + up * epx)
        fy = (-fn + fi) * ny + (ft + fti) * ty - fc * (ur * ery + up * epy)
        moment = r_roll * (ft - fti)
        cols_x = (1.0, 0.0, jg_x[i])
        cols_y = (0.0, 1.0, jg_y[i])
        for r in range(3):
            work[W_F, r] += cols_x[r] * fx + cols_y[r] * fy
        work[W_F, 3 + j] += moment
        if mode == ROLLING:
            # slip = t . v + r spin = 0; d/dt: t . (P u'' + kappa) + (dt/dphi) phi' . v + r spin'' = 0
            # dt/dphi = w' (e_phi + g e_rho) + w ((g' - 1) e_rho + g e_phi)
            dtx = w_phi * (epx + g * erx) + wn * ((g_phi - 1.0) * erx + g * epx)
            dty = w_phi * (epy + g * ery) + wn * ((g_phi - 1.0) * ery + g * epy)
            _rolling_row(work, n_rows, j, tx, ty, cols_x, cols_y, r_roll,
                         -(phi_t * (dtx * vx + dty * vy) + tx * kap_x[i] + ty * kap_y[i]) - p[P_BAUMGARTE] * slip)
            if n_rows == 0:
                active_0 = j
            else:
                active_1 = j
            n_rows += 1
        _store_roller(aux, j, delta, rate, fn, slip, ft, cap, fc, cap_rate)
    _path_slip_row(p, 0, work, W_SLIP)
    _path_slip_row(p, 1, work, W_SLIP + 1)
    return _solve(a, f_w, active_0, active_1, n_rows, aux, work)


@register_jitable
def path_slip_row(u, p, j):
    """The slip row ``A`` (5) of roller ``j`` (0: A, 1: B) at pose ``u``: slip = A . u', the
    roller centre's velocity along its edge's tangent plus ``r psi_j'``."""
    return _slip_row_at(CURVED, u, p, j)


@register_jitable
def _path_slip_row(p, j, work, k):
    """:func:`path_slip_row` at the pose ``u`` of the row :data:`W_U` of ``work``, into its row ``k``."""
    px, py, jgx, jgy = _roller_point(p, j, work)
    rho, phi, erx, ery = _frame(px, py, p, j)
    big_r, slope, _ = edge_shape(p, phi)
    g = slope / big_r
    wn = 1.0 / math.sqrt(1.0 + g * g)
    tx, ty = wn * (-ery + g * erx), wn * (erx + g * ery)
    _write_slip_row(work, k, j, tx, ty, jgx, jgy, p[P_R])


@register_jitable
def kind_terms(kind, u, du, w, theta, q_ext, p, modes, out_u0, out_u1, aux):
    """:func:`loaded_path_pendulum_terms` for ``kind`` :data:`CURVED`, else
    :func:`loaded_pendulum_terms`."""
    return _kind_terms(kind, u, du, w, theta, q_ext, p, modes, out_u0, out_u1, aux, np.empty((WORK_ROWS, 5)))


@register_jitable
def _kind_terms(kind, u, du, w, theta, q_ext, p, modes, out_u0, out_u1, aux, work):
    """:func:`kind_terms` on the scratch ``work`` (:data:`WORK_ROWS` x 5, any contents)."""
    _load(work, u, du, q_ext)
    if kind == CURVED:
        d, h = _path_terms(w, theta, p, modes, aux, work)
    else:
        d, h = _terms(w, theta, p, modes, aux, work)
    _unload(work, out_u0, out_u1)
    return d, h


def step_modes(q, v, a, carrier, coords, p, kind, step, modes, aux, u, du, u0, u1, new, q_ext):  # pragma: no cover
    """The start-of-step update of one event pendulum (compiled by the adapter's step hook):
    its terms at the step's start state (the tree's coordinates ``q``, rates ``v`` and
    accelerations ``a``; its ``coords`` in them; ``carrier`` the carrier's row: its absolute
    angle ``carrier . q``, which gravity acts through, and rate ``carrier . v``; ``q_ext`` (5)
    the external generalised forces on its coordinates there) into ``aux``, and its rollers'
    next modes (:func:`next_modes`) into ``modes``. ``u``, ``du``,
    ``u0``, ``u1``, ``new``: work arrays (5, 5, 5, 5, 2). When a roller starts to roll, its
    slip is zeroed by the smallest impulse in the pendulum's kinetic metric (the carrier,
    ~1e6 times the rollers' spin inertia, held): du - C^-1 A^T (A C^-1 A^T)^-1 A du over the
    slip rows ``A`` of every rolling roller; ``du`` then holds those rates and ``aux`` the
    terms at them. Returns the projection mask of :func:`next_modes` plus 4 when a mode
    changed."""
    return _step_modes(q, v, a, carrier, coords, p, kind, step, modes, aux, u, du, u0, u1, new, q_ext,
                       np.empty((WORK_ROWS, 5)), False)


@register_jitable
def _step_modes(q, v, a, carrier, coords, p, kind, step, modes, aux, u, du, u0, u1, new, q_ext,
                work, fresh):  # pragma: no cover
    """:func:`step_modes` on the scratch ``work`` (:data:`WORK_ROWS` x 5, any contents);
    ``fresh``: ``aux`` already holds the terms at this state and these modes (the right-hand
    side's last evaluation was here), which are then not evaluated again."""
    w = 0.0
    w_t = 0.0
    theta = 0.0
    for i in range(q.shape[0]):
        w += carrier[i] * v[i]
        w_t += carrier[i] * a[i]
        theta += carrier[i] * q[i]
    for r in range(5):
        u[r] = q[coords[r]]
        du[r] = v[coords[r]]
    if not fresh:
        _kind_terms(kind, u, du, w, theta, q_ext, p, modes, u0, u1, aux, work)
    flags = next_modes(modes, aux, w_t, step, p[P_MUS], p[P_MUD], new)
    for j in range(2):
        if new[j] != modes[j]:
            flags |= 4
            modes[j] = new[j]
    if flags & 3:
        n_rows = 0
        for j in range(2):
            if modes[j] == ROLLING:
                n_rows += 1
        rows = np.empty((n_rows, 5))
        k = 0
        for j in range(2):
            if modes[j] == ROLLING:
                rows[k] = path_slip_row(u, p, j) if kind == CURVED else slip_row(u, p, j)
                k += 1
        cinv_at = np.linalg.solve(mass_matrix(u, p), np.ascontiguousarray(rows.T))
        lam = np.linalg.solve(rows @ cinv_at, rows @ du)
        du -= cinv_at @ lam
        _kind_terms(kind, u, du, w, theta, q_ext, p, modes, u0, u1, aux, work)
    return flags


register_jitable(step_modes)  # callable from compiled code too (the Python function is unchanged)


def step_all_bodies(q, v, a, carrier, coords, params, kinds, step, modes, aux, q_ext, u, du, u0, u1, new,
                    flags, fresh):  # pragma: no cover
    """:func:`step_modes` of every event pendulum of a tree in one compiled call (compiled by
    the adapter's step hook, :class:`cpva_mbs.run.exudyn.events_stepper.EventStepper`): body
    ``e`` in the order of the rows, with its row of every 2-D argument (``coords`` (n x 5,
    int64), ``params`` (n x width, each body's parameters zero-padded to the longest),
    ``kinds`` (n, int64: :data:`CIRCULAR` or :data:`CURVED`), ``modes`` (n x 2, int64),
    ``aux`` (n x 2 :data:`AUX`), ``q_ext`` (n x 5), the work arrays ``u``, ``du``, ``u0``,
    ``u1`` (n x 5) and ``new`` (n x 2, int64)); ``q``, ``v``, ``a``, ``carrier`` and ``step``
    (s) as there. Writes each body's flags into ``flags`` (n, int64) and returns their bitwise
    or; ``du[e]`` holds body ``e``'s projected rates when ``flags[e] & 3``. The same
    operations as one :func:`step_modes` call per body (the padding is never read), so the
    same floats and modes. ``fresh`` (bool): ``aux`` holds every body's terms at this state
    already (the right-hand side was last evaluated here, with ``q_ext`` its external forces
    and these modes), so that only the modes are decided."""
    total = 0
    work = np.empty((WORK_ROWS, 5))  # shared by the bodies, one after the other
    for e in range(coords.shape[0]):
        f = _step_modes(q, v, a, carrier, coords[e], params[e], kinds[e], step, modes[e], aux[e], u[e], du[e], u0[e],
                        u1[e], new[e], q_ext[e], work, fresh)
        flags[e] = f
        total |= f
    return total


def sample_signals(q, q_t, theta, w, w_t, modes, q_ext, p, kind, out):  # pragma: no cover
    """The per-roller contact signals of one event pendulum on stored samples (compiled by
    the adapter): ``q``, ``q_t`` its coordinates and rates (samples x 5), ``theta``, ``w``,
    ``w_t`` the carrier's absolute angle, rate and acceleration (rad, rad/s, rad/s^2; the angle
    turns gravity into the pendulum frame), ``modes`` (samples x 2) the modes in force,
    ``q_ext`` (samples x 5) the external generalised forces on its coordinates; into ``out``
    (samples x 2 x 8): penetration (m), its rate (m/s), normal force (N),
    slip velocity (m/s), tangential force (N; a rolling roller's the constraint's, at the
    carrier's acceleration), cap penetration (m), cap force (N) and the cap penetration's
    rate (m/s)."""
    u0, u1, aux = np.empty(5), np.empty(5), np.empty(2 * AUX)
    u, du = np.empty(5), np.empty(5)
    mode = np.empty(2, np.int64)
    work = np.empty((WORK_ROWS, 5))
    for i in range(q.shape[0]):
        for r in range(5):
            u[r], du[r] = q[i, r], q_t[i, r]
        mode[0], mode[1] = modes[i, 0], modes[i, 1]
        _kind_terms(kind, u, du, w[i], theta[i], q_ext[i], p, mode, u0, u1, aux, work)
        _signals_of(aux, mode, w_t[i], out[i])


def store_signals(aux, modes, carrier, a, out):  # pragma: no cover
    """:func:`sample_signals` of every event pendulum at one stored sample from the terms the
    right-hand side's last evaluation left there (compiled by the adapter's solver loop):
    ``aux`` (n x 2 :data:`AUX`) and ``modes`` (n x 2) the bodies' rows, ``carrier . a`` the
    carrier's acceleration (``a`` the tree's accelerations); into ``out`` (n x 2 x 8)."""
    w_t = 0.0
    for i in range(a.shape[0]):
        w_t += carrier[i] * a[i]
    for e in range(aux.shape[0]):
        _signals_of(aux[e], modes[e], w_t, out[e])


@register_jitable
def _signals_of(aux, modes, w_t, out):
    """One pendulum's rows of :func:`sample_signals` (``out``: 2 x 8) from its terms ``aux``
    (2 x :data:`AUX`), its modes and the carrier's acceleration ``w_t`` (rad/s^2)."""
    for j in range(2):
        b = j * AUX
        friction = -(aux[b + 5] - aux[b + 6] * w_t) if modes[j] == ROLLING else aux[b + 4]
        out[j, 0], out[j, 1], out[j, 2], out[j, 3] = aux[b], aux[b + 1], aux[b + 2], aux[b + 3]
        out[j, 4], out[j, 5], out[j, 6], out[j, 7] = friction, aux[b + 8], aux[b + 9], aux[b + 10]


@register_jitable
def sine_torque(t, q, exc):
    """The torque (N m) of a packed :class:`cpva_mbs.mechanics.SineTorque` (``exc``) at time
    ``t`` (s) and coordinates ``q``: the same operations as its ``__call__``."""
    count = int(exc[4])
    base = q[int(exc[0])] if exc[1] != 0.0 else exc[2] * t
    total = 0.0
    for i in range(count):
        total = total + exc[5 + count + i] * math.sin(exc[5 + i] * base + exc[5 + 2 * count + i])
    ramp = exc[3]
    if ramp > 0.0:
        z = min(max(t / ramp, 0.0), 1.0)
        total = (z * z * (3.0 - 2.0 * z)) * total
    return total


def carrier_accelerations(t, q, v, forces, damping, exc, coords, table, carrier, axial, cr, m_inv, u, kappa,
                          ev_coords, ev_params, ev_modes, ev_scale, ev_aux, ev_kind, out):  # pragma: no cover
    """The accelerations of a tree of axial links (the carrier), pose bodies and event
    pendula, into ``out``: :func:`cpva_mbs.run.exudyn.reduced._eliminated_kernel` (whose
    pose-body loops these are) with the event pendula (``ev_*``: coordinates, parameters, modes,
    scale, and their ``aux`` written here; ``ev_kind``: :data:`CIRCULAR` or :data:`CURVED`
    slots, each body's parameters padded to the longest) joining the carrier's elimination
    through :func:`loaded_pendulum_terms` or :func:`loaded_path_pendulum_terms` (their weight
    at the carrier's absolute angle ``carrier . q``); the generalised forces are ``forces``
    (the tree's Python force kernels), minus the links' viscous ``damping`` times the rates,
    plus ``exc``, a packed :class:`cpva_mbs.mechanics.SineTorque` at time ``t`` (s; none when
    ``exc[0] < 0``); those on an event pendulum's coordinates enter its own equations. It lives beside the pendulum's equations so that Numba's disk cache,
    which follows the file a compiled function is defined in, is renewed when they change."""
    n_bodies, degree = coords.shape[0], table.shape[1]
    n_events, m = ev_coords.shape[0], axial.shape[0]
    # two scratch arrays for the whole call, cut into views: allocating each small array on
    # every call (several per pendulum) would cost about as much as the arithmetic
    n = q.shape[0]
    flat = np.empty(n + m)
    external = flat[:n]
    g = flat[n:]
    blocks = np.empty((WORK_ROWS + n_bodies + 2 * n_events, 5))
    work = blocks[:WORK_ROWS]
    keep = blocks[WORK_ROWS:WORK_ROWS + n_bodies]  # columns 0 to 3
    at = WORK_ROWS + n_bodies
    ev_u0 = blocks[at:at + n_events]
    ev_u1 = blocks[at + n_events:at + 2 * n_events]
    for i in range(q.shape[0]):
        external[i] = forces[i] - damping[i] * v[i]
    if exc[0] >= 0.0:  # the excitation, compiled here rather than called from Python
        external[int(exc[0])] += sine_torque(t, q, exc)
    w = 0.0
    theta = 0.0
    for i in range(q.shape[0]):
        w += carrier[i] * v[i]
        theta += carrier[i] * q[i]
    h_sum = 0.0
    d_sum = 0.0
    for j in range(n_bodies):
        k = coords[j]
        s, sv = q[k], v[k]
        a = b = c = da = db = dc = 0.0
        for p in range(degree - 1, -1, -1):  # Horner, highest power first
            a = a * s + table[0, p, j]
            b = b * s + table[1, p, j]
            c = c * s + table[2, p, j]
            da = da * s + table[3, p, j]
            db = db * s + table[4, p, j]
            dc = dc * s + table[5, p, j]
        beta = b / c
        h_sum += (0.5 * beta * dc - db) * sv * sv - da * w * sv - 0.5 * beta * da * w * w - beta * external[k]
        d_sum += a - b * beta
        keep[j, 0], keep[j, 1], keep[j, 2], keep[j, 3] = c, beta, da, dc
    for e in range(n_events):
        for r in range(5):  # _load
            work[W_U, r] = q[ev_coords[e, r]]
            work[W_DU, r] = v[ev_coords[e, r]]
            work[W_QE, r] = external[ev_coords[e, r]]
        if ev_kind[e] == CURVED:
            d_e, h_e = _path_terms(w, theta, ev_params[e], ev_modes[e], ev_aux[e], work)
        else:
            d_e, h_e = _terms(w, theta, ev_params[e], ev_modes[e], ev_aux[e], work)
        for r in range(5):  # _unload
            ev_u0[e, r] = work[W_U0, r]
            ev_u1[e, r] = work[W_U1, r]
        d_sum += ev_scale[e] * d_e
        h_sum += ev_scale[e] * h_e
    ug = 0.0
    for jj in range(m):
        g[jj] = external[axial[jj]] + cr[jj] * h_sum
        ug += u[jj] * g[jj]
    w_t = ug / (1.0 + kappa * d_sum)  # Sherman-Morrison on the carrier block
    for jj in range(m):
        acc = -u[jj] * d_sum * w_t
        for kk in range(m):
            acc += m_inv[jj, kk] * g[kk]
        out[axial[jj]] = acc
    for j in range(n_bodies):
        k = coords[j]
        c, beta, da, dc = keep[j, 0], keep[j, 1], keep[j, 2], keep[j, 3]
        out[k] = (0.5 * da * w * w - 0.5 * dc * v[k] * v[k] + external[k]) / c - beta * w_t
    for e in range(n_events):
        for r in range(5):
            out[ev_coords[e, r]] = ev_u0[e, r] - ev_u1[e, r] * w_t
