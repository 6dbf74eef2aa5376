"""The event pendulum written from its definition, for the tests of the contact-event kernels
(tests/unit/contact/test_roller_events.py, tests/integration/test_roller_path_events.py): the
points' positions and velocities, the kinetic energy, its mass matrix by polarisation and the
convective terms by complex steps. ``geo`` carries the rotor inertia ``J``, the masses and
inertias ``mg, ig, mr, ir`` and the arms ``b = B - A``, ``g = G - A``; coordinates
``q = (theta, X, Y, gamma, psi_A, psi_B)``. Nothing here comes from the kernels."""
from __future__ import annotations

import numpy as np

H_CS = 1e-20  # complex step (exact derivative to rounding for any tiny step)


def _rot(gam, v):
    c, s = np.cos(gam), np.sin(gam)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _perp(v):  # J v, the quarter turn
    return np.array([-v[1], v[0]])


def positions(geo, q):
    """Roller centres A, B and the body's centre of mass G (pendulum frame)."""
    ca = np.array([q[1], q[2]])
    return ca, ca + _rot(q[3], geo.b), ca + _rot(q[3], geo.g)


def velocities(geo, q, qd):
    """Their velocities relative to the rotating frame, differentiated by hand."""
    va = np.array([qd[1], qd[2]])
    return va, va + qd[3] * _perp(_rot(q[3], geo.b)), va + qd[3] * _perp(_rot(q[3], geo.g))


def centre_jacobian(geo, q, j):
    """d c_j / d q (2 x 6), by hand."""
    out = np.zeros((2, 6), dtype=np.result_type(q, float))
    out[0, 1] = out[1, 2] = 1.0
    if j == 1:
        out[:, 3] = _perp(_rot(q[3], geo.b))
    return out


def kinetic_energy(geo, q, qd):
    """T from the definition: rigid rotor, body (m_G at G, I_G turning at theta' + gamma') and
    rollers (m_r at A and B, I_r turning at theta' + psi'). Written without conjugation so that
    it is analytic for complex-step derivatives."""
    w = qd[0]
    t = 0.5 * geo.J * w * w
    for m, p, v in zip((geo.mr, geo.mr, geo.mg), positions(geo, q), velocities(geo, q, qd)):
        va = v + w * _perp(p)  # rotor-frame components of the absolute velocity
        t = t + 0.5 * m * (va[0] * va[0] + va[1] * va[1])
    t = t + 0.5 * geo.ig * (w + qd[3]) ** 2 + 0.5 * geo.ir * ((w + qd[4]) ** 2 + (w + qd[5]) ** 2)
    return t


def mass(geo, q):
    """d^2 T / dq'^2 by polarisation (exact: T is quadratic in q')."""
    e = np.eye(6)
    t1 = [kinetic_energy(geo, q, e[i]) for i in range(6)]
    m = np.zeros((6, 6), dtype=np.result_type(q, float))
    for i in range(6):
        m[i, i] = 2.0 * t1[i]
        for k in range(i + 1, 6):
            m[i, k] = m[k, i] = kinetic_energy(geo, q, e[i] + e[k]) - t1[i] - t1[k]
    return m


def convective(geo, q, qd):
    """c(q, q') of M q'' + c = Q: (dM/dq . q') q' - dT/dq, by complex steps."""
    dm = np.imag(mass(geo, q + 1j * H_CS * qd) @ qd) / H_CS
    dtdq = np.array([np.imag(kinetic_energy(geo, q + 1j * H_CS * e, qd)) / H_CS for e in np.eye(6)])
    return dm - dtdq


def _along(f, q, qd):
    """d f(q) / dt along q' (complex step)."""
    return np.imag(f(q + 1j * H_CS * qd)) / H_CS


def rolling_accelerations(geo, q, qd, modes, contact_forces, slip, slip_rows, rolling_mode):
    """Solve M q'' + c + A^T lambda = Q, A q'' = -(dA/dt) q' - beta slip for the rolling rows
    (rollers whose mode is ``rolling_mode``), with the slot geometry's own ``contact_forces``
    (generalised forces first), ``slip`` and ``slip_rows``: ``(q'', {roller: lambda}, M)``."""
    m = mass(geo, q)
    rhs = -convective(geo, q, qd) + contact_forces(geo, q, qd, modes)[0]
    rolling = [j for j in range(2) if modes[j] == rolling_mode]
    rows = [slip_rows(geo, q, j) for j in rolling]
    e = [-_along(lambda z: slip(geo, z, qd, j), q, qd) - geo.beta * slip(geo, q, qd, j) for j in rolling]
    k = len(rows)
    kkt = np.zeros((6 + k, 6 + k))
    kkt[:6, :6] = m
    for i, row in enumerate(rows):
        kkt[6 + i, :6] = kkt[:6, 6 + i] = row
    sol = np.linalg.solve(kkt, np.concatenate([rhs, e]))
    return sol[:6], dict(zip(rolling, sol[6:])), m

