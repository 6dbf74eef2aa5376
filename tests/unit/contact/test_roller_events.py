"""The contact-event roller-in-slot pendulum (cpva_mbs.contact.roller_events) against an
independent Lagrangian model written here from its definition.

Reference model: generalised coordinates q = (theta, X, Y, gamma, psi_A, psi_B) (the carrier, a
rigid rotor of inertia J, and the pendulum's coordinates u of the module docstring). The kinetic
energy T(q, q') is written from the bodies' definitions (absolute velocity of a point p of the
rotating frame: R(theta) (p' + theta' J p)); its mass matrix comes from polarisation (T is
exactly quadratic in q') and the convective terms from complex-step derivatives (exact to
rounding: no finite-difference truncation error). Contact forces are formed from the Choi law
(cpva_mbs.contact.normal.normal_force) with penetrations and their rates computed from the
geometry (rates by complex step), and enter through the virtual power of a force at the roller's
material contact point relative to the carrier's point there. Rolling is an ideal constraint
slip = t . v_contact = 0, enforced (with the documented Baumgarte pull-back slip' = -beta slip)
by a Lagrange multiplier in the full 6-coordinate KKT system solved with numpy.

The kernel is called as plain Python (its functions are Numba ``register_jitable``).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs import load_model
from cpva_mbs.contact import roller_events as ev
from cpva_mbs.contact.normal import ContactParameters, normal_force
from cpva_mbs.core.xmath import NUMPY, PYMATH
from tests.helpers.event_pendulum import (H_CS, _along, _perp, _rot, centre_jacobian, kinetic_energy, mass,
                                  positions, rolling_accelerations, velocities)

MODEL = Path(__file__).resolve().parents[3] / "models" / "cirelli_morphologies" / "cs_conv_order1.toml"
SPEED = 875.0 * math.pi / 30.0  # rad/s, the model's carrier speed

ROLL, SPOS, SNEG, LIFT = ev.ROLLING, ev.SLIDING_POSITIVE, ev.SLIDING_NEGATIVE, ev.LIFTED


# -- the reference model -------------------------------------------------------------------------
class Geo:
    """The pendulum's data, read from the kernel's parameter vector by the documented layout."""

    def __init__(self, p: np.ndarray, rotor_inertia: float):
        self.p = p
        self.J = rotor_inertia
        self.mg, self.ig, self.mr, self.ir = p[ev.P_MG], p[ev.P_IG], p[ev.P_MR], p[ev.P_IR]
        self.r, self.lk, self.clr = p[ev.P_R], p[ev.P_LK], p[ev.P_CLR]
        self.centres = (np.array([p[ev.P_A0X], p[ev.P_A0Y]]), np.array([p[ev.P_B0X], p[ev.P_B0Y]]))
        self.b = np.array([p[ev.P_BX], p[ev.P_BY]])
        self.g = np.array([p[ev.P_GX], p[ev.P_GY]])
        self.caps = ((p[ev.P_CAPA_LO], p[ev.P_CAPA_HI]), (p[ev.P_CAPB_LO], p[ev.P_CAPB_HI]))
        self.contact = ContactParameters(p[ev.P_K], p[ev.P_M1], p[ev.P_C], p[ev.P_M2], p[ev.P_M3])
        self.mu_s, self.mu_d, self.beta = p[ev.P_MUS], p[ev.P_MUD], p[ev.P_BAUMGARTE]


def roller_frame(geo, q, j):
    c = positions(geo, q)[j]
    d = c - geo.centres[j]
    rho = np.sqrt(d[0] * d[0] + d[1] * d[1])
    n = d / rho
    return c, rho, n, _perp(n)


def slip(geo, q, qd, j, side=1.0):
    """Tangential velocity of roller j's material point at its outer (side=1) or inner (side=-1)
    contact, relative to the carrier: t . (c' + psi' J (side r n))."""
    _, _, n, t = roller_frame(geo, q, j)
    v = velocities(geo, q, qd)[j] + qd[4 + j] * _perp(side * geo.r * n)
    return t[0] * v[0] + t[1] * v[1]


def slip_rows(geo, q, j):
    """d slip / d q' (6), with the hand Jacobian."""
    _, _, n, t = roller_frame(geo, q, j)
    row = t @ centre_jacobian(geo, q, j)
    row[4 + j] += geo.r
    return row


def outer_penetration(geo, q, j):
    return roller_frame(geo, q, j)[1] - geo.lk


def inner_penetration(geo, q, j):
    return geo.lk - geo.clr - roller_frame(geo, q, j)[1]


def cap_centre(geo, q, j):
    """The cap centre (semicircle of radius clr/2 on the mid-line) at the end roller j is past,
    or None inside the travel."""
    c, _, _, _ = roller_frame(geo, np.real(q), j)
    d = c - geo.centres[j]
    phi = math.atan2(d[1], d[0])
    lo, hi = geo.caps[j]
    if lo <= phi <= hi:
        return None
    end = hi if phi > hi else lo
    return geo.centres[j] + (geo.lk - 0.5 * geo.clr) * np.array([math.cos(end), math.sin(end)])


def cap_penetration(geo, q, j, centre):
    d = positions(geo, q)[j] - centre
    return np.sqrt(d[0] * d[0] + d[1] * d[1]) - 0.5 * geo.clr


def choi(geo, delta, rate, xm=PYMATH):
    return float(normal_force(xm, delta, rate, geo.contact))


def contact_forces(geo, q, qd, modes):
    """Generalised contact forces Q (6) and per roller (delta, rate, F_n, slip, cap penetration,
    cap force): each force F acts on the roller at its material contact point (offset o from the
    centre); its reaction on the carrier at the same place, so Q = Jc^T F on (X, Y, gamma),
    o x F on the roller's spin, and nothing on theta."""
    q_force = np.zeros(6)
    info = []
    for j in range(2):
        _, rho, n, t = roller_frame(geo, q, j)
        jc = centre_jacobian(geo, q, j)
        assert np.all(jc[:, 0] == 0.0)

        def apply(force, offset):
            q_force[:] += jc.T @ force
            q_force[4 + j] += offset[0] * force[1] - offset[1] * force[0]

        centre = cap_centre(geo, q, j)
        # the edges bound the travel only: beyond an end angle the cap alone is the boundary
        on_edge = centre is None
        delta = outer_penetration(geo, q, j)
        rate = _along(lambda z: outer_penetration(geo, z, j), q, qd)
        fn = choi(geo, delta, rate) if on_edge else 0.0
        s = slip(geo, q, qd, j)
        ft = {SPOS: -geo.mu_d * fn, SNEG: geo.mu_d * fn}.get(int(modes[j]), 0.0)
        apply(-fn * n + ft * t, geo.r * n)
        inner = inner_penetration(geo, q, j)
        fi = choi(geo, inner, _along(lambda z: inner_penetration(geo, z, j), q, qd)) if on_edge else 0.0
        s_in = slip(geo, q, qd, j, side=-1.0)
        fti = -geo.mu_d * fi * np.sign(s_in)
        apply(fi * n + fti * t, -geo.r * n)
        cap, fc = -1.0, 0.0
        if centre is not None:
            cap = cap_penetration(geo, q, j, centre)
            fc = choi(geo, cap, _along(lambda z: cap_penetration(geo, z, j, centre), q, qd))
            towards = centre - positions(geo, q)[j]
            apply(fc * towards / np.linalg.norm(towards), geo.r * -towards / np.linalg.norm(towards))
        info.append((delta, rate, fn, s, cap, fc, fi))
    return q_force, info


def reference_accelerations(geo, q, qd, modes):
    """The rolling rows' KKT solve (:func:`tests.helpers.event_pendulum.rolling_accelerations`) with this
    slot geometry's contact forces and slip."""
    return rolling_accelerations(geo, q, qd, modes, contact_forces, slip, slip_rows, ROLL)


def kernel_accelerations(geo, q, qd, modes):
    """The kernel's u'' and w' on the free rigid rotor J: (J + D) w' = H, u'' = u0 - u1 w'."""
    u0, u1, aux = np.empty(5), np.empty(5), np.empty(2 * ev.AUX)
    d, h = ev.pendulum_terms(np.array(q[1:], float), np.array(qd[1:], float), float(qd[0]), geo.p,
                             np.asarray(modes, np.int64), u0, u1, aux)
    w_t = h / (geo.J + d)
    return np.concatenate([[w_t], u0 - u1 * w_t]), aux, u0, u1


def metric_error(m, a, b):
    """sqrt((a-b)^T M (a-b)) / sqrt(b^T M b): the acceleration error in the kinetic metric (the
    coordinates mix m, rad, and 5 decades of inertia; this weighs each by its inertia)."""
    d = a - b
    return math.sqrt(abs(d @ m @ d) / abs(b @ m @ b))


# -- states ---------------------------------------------------------------------------------------
def pose(geo, phi_a, rho_a, rho_b, gamma0=0.0):
    """q (theta = 0) with roller A at polar angle phi_a, radius rho_a about A0 and roller B at
    radius rho_b about B0 (Newton on gamma from gamma0)."""
    ca = geo.centres[0] + rho_a * np.array([math.cos(phi_a), math.sin(phi_a)])
    gam = gamma0
    for _ in range(50):
        d = ca + _rot(gam, geo.b) - geo.centres[1]
        f = d @ d - rho_b**2
        step = f / (2.0 * d @ _perp(_rot(gam, geo.b)))
        gam -= step
        if abs(step) < 1e-16:
            break
    q = np.array([0.0, ca[0], ca[1], gam, 0.0, 0.0])
    assert abs(roller_frame(geo, q, 1)[1] - rho_b) < 1e-15
    return q


def rolling_rates(geo, q, w, v_a, gamma_t):
    """q' with roller A moving at v_a (2) and the body turning at gamma_t, the spins zeroing
    both slips."""
    qd = np.array([w, v_a[0], v_a[1], gamma_t, 0.0, 0.0])
    for j in range(2):
        qd[4 + j] = -slip(geo, q, qd, j) / geo.r
    return qd


@pytest.fixture(scope="module")
def model():
    m = load_model(MODEL)
    group = m.absorbers[0]
    p = np.array(group.event_parameters(), float)
    geo = Geo(p, m.rotor.inertia / group.count)  # one pendulum's share of the rotor
    delta0, force0 = group.static_loads(SPEED)
    return group, geo, delta0, force0


def _phi_a_mid(geo):
    return 0.5 * sum(geo.caps[0])


def test_parameters_describe_the_central_pose(model):
    """The parameter vector's geometry is the group's central pose: both rollers on their
    centre paths, B = A + arm_b, G = A + arm_g, the cap angles the slot ranges about the
    rollers' central polar angles (rounding of ~0.1 m coordinates: 1e-15 m, 1e-12 relative)."""
    group, geo, _, _ = model
    a, b, g = group.central_pose()
    assert np.linalg.norm(a - geo.centres[0]) == pytest.approx(geo.lk, rel=1e-12)
    assert np.linalg.norm(b - geo.centres[1]) == pytest.approx(geo.lk, rel=1e-12)
    np.testing.assert_allclose(a + geo.b, b, atol=1e-15)
    np.testing.assert_allclose(a + geo.g, g, atol=1e-15)
    q = pose(geo, _phi_a_mid(geo), geo.lk, geo.lk)
    assert abs(q[3]) < 1e-12  # the central pose has gamma = 0
    # the caps bound the slots' travel about the central polar angles
    for j, (point, ranges) in enumerate(zip((a, b), group.slot_ranges())):
        d = point - geo.centres[j]
        central = math.atan2(d[1], d[0])
        np.testing.assert_allclose(geo.caps[j], (central + ranges[0], central + ranges[1]), rtol=1e-14)
        assert geo.caps[j][0] < central < geo.caps[j][1]


def _states(geo, rng, delta0):
    """Named (q, q', modes) test states, random within physical ranges."""
    lk, clr = geo.lk, geo.clr
    mid = _phi_a_mid(geo)
    out = []

    def swing():
        return mid + rng.uniform(-0.25, 0.25)

    def pressed():
        return lk + delta0 * rng.uniform(0.5, 2.0)

    def free():
        return lk - clr * rng.uniform(0.1, 0.9)

    for k in range(3):
        w = SPEED * (1.0 + 0.2 * rng.uniform(-1, 1))
        # free flight inside the clearance (lk - clr < rho < lk), inside the travel
        q = pose(geo, swing(), free(), free())
        qd = np.concatenate([[w], rng.normal(size=5) * [0.05, 0.05, 3.0, 20.0, 20.0]])
        out.append((f"lifted{k}", q, qd, (LIFT, LIFT)))
        # rolling on the outer edges, pressed in by ~the static deflection, with a small slip drift
        q = pose(geo, swing(), pressed(), pressed())
        qd = rolling_rates(geo, q, w, rng.normal(size=2) * 0.05, rng.normal() * 3.0)
        qd[4:] += rng.normal(size=2) * 1e-3  # slip ~ 5e-6 m/s: the Baumgarte term acts
        out.append((f"rolling{k}", q, qd, (ROLL, ROLL)))
        # sliding both, in the direction of their slips
        q = pose(geo, swing(), pressed(), pressed())
        qd = np.concatenate([[w], rng.normal(size=5) * [0.05, 0.05, 3.0, 20.0, 20.0]])
        modes = tuple(SPOS if slip(geo, q, qd, j) > 0 else SNEG for j in range(2))
        out.append((f"sliding{k}", q, qd, modes))
        # A rolling, B sliding
        qd = rolling_rates(geo, q, w, rng.normal(size=2) * 0.05, rng.normal() * 3.0)
        qd[5] += rng.normal() * 30.0
        out.append((f"mixed{k}", q, qd, (ROLL, SPOS if slip(geo, q, qd, 1) > 0 else SNEG)))
    # roller A past the upper end cap (on the slot's mid-line), roller B toward its inner edge
    # (past its own end as well here: the edges act within the travel only)
    hi = geo.caps[0][1]
    radius = lk - 0.5 * clr
    q = pose(geo, hi + (0.5 * clr + 6e-7) / radius, radius, lk - clr - 7e-7)
    qd = np.concatenate([[SPEED], rng.normal(size=5) * [0.05, 0.05, 3.0, 20.0, 20.0]])
    out.append(("cap_and_inner", q, qd, (LIFT, LIFT)))
    # within the travel: roller A pressed on its outer edge and sliding, roller B on its inner edge
    q = pose(geo, swing(), pressed(), lk - clr - 7e-7)
    qd = np.concatenate([[SPEED], rng.normal(size=5) * [0.05, 0.05, 3.0, 20.0, 20.0]])
    out.append(("inner", q, qd, (SPOS if slip(geo, q, qd, 0) > 0 else SNEG, LIFT)))
    return out


@pytest.fixture(scope="module")
def states(model):
    _, geo, delta0, _ = model
    return _states(geo, np.random.default_rng(20240611), delta0)


# -- 1. equations of motion -------------------------------------------------------------------
def test_accelerations_match_the_lagrangian(model, states):
    """u'' = u0 - u1 w' with (J + D) w' = H equals the Lagrangian model's q'' (free rigid
    rotor): lifted (no force at all), rolling (constraint rows, Baumgarte drift term), sliding
    (Coulomb at mu_d F_n), mixed, and an end cap + inner edge. Both are exact solutions of
    the same small linear systems (the reference's derivatives are complex steps, exact to
    rounding), so they agree to rounding times the conditioning of the KKT system (roller
    spin inertia 4e-8 kg m^2 beside 0.36 kg and a 7.5e-3 kg m^2 rotor, spin accelerations
    up to 5e6 rad/s^2 beside 1e2 m/s^2): 1e-9 in the kinetic metric, and componentwise 1e-8
    relative or 1e-9 of the largest component (free flight has w' = gamma'' = psi'' = 0, which
    the reference only reaches to its rounding, ~1e-10 of its largest component). Measured:
    metric 5e-13, componentwise 1e-10 (relative 5e-11 where not at zero), friction
    multipliers 3e-12, penetration rates 5e-14, cap penetration and force 1e-12."""
    _, geo, _, _ = model
    seen = set()
    for name, q, qd, modes in states:
        ref, lam, m = reference_accelerations(geo, q, qd, modes)
        got, aux, _, _ = kernel_accelerations(geo, q, qd, modes)
        err = metric_error(m, got, ref)
        assert err < 1e-9, (name, err)
        # the carrier's acceleration alone; its scale: what the pendulum's accelerations would
        # drive through the coupling row without the cancellations of free flight (w' = 0)
        w_scale = np.abs(m[0, 1:]) @ np.abs(ref[1:]) / m[0, 0]
        assert abs(got[0] - ref[0]) <= 1e-9 * (abs(ref[0]) + w_scale), (name, got[0], ref[0])
        np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-9 * np.abs(ref).max(), err_msg=name)
        # the kernel's contact diagnostics against the reference's geometry and Choi law
        _, info = contact_forces(geo, q, qd, modes)
        for j in range(2):
            delta, rate, fn, s, cap, fc, _ = info[j]
            b = j * ev.AUX
            # lengths: rounding of rho ~ 0.025 m is ~4e-18 m, rates of ~0.1 m/s terms 1e-17 m/s;
            # forces follow delta^1.08 (relative error ~1e-11 at delta ~1e-6 m)
            assert aux[b + 0] == pytest.approx(delta, abs=1e-15)
            assert aux[b + 1] == pytest.approx(rate, rel=1e-9, abs=1e-15)
            assert aux[b + 2] == pytest.approx(fn, rel=1e-9, abs=1e-9)
            assert aux[b + 3] == pytest.approx(s, rel=1e-9, abs=1e-15)
            if cap > 0.0:
                seen.add("cap")
                # |c - C| - clr/2 ~ 6e-7 m from coordinates ~0.1 m: ~1e-17 m of rounding
                assert aux[b + 8] == pytest.approx(cap, rel=1e-9, abs=1e-15)
                assert aux[b + 9] == pytest.approx(fc, rel=1e-9)
            else:
                assert aux[b + 8] <= 0.0 and aux[b + 9] == 0.0
            if info[j][6] > 0.0:
                seen.add("inner")
            # the friction multiplier: rolling friction = -(lambda0 - lambda1 w') = -lambda
            if modes[j] == ROLL:
                seen.add("rolling")
                lam_kernel = aux[b + 5] - aux[b + 6] * got[0]
                # ~1 N from equations ~100 N: rounding ~1e-13 N; 1e-9 of F_n is the margin
                assert lam_kernel == pytest.approx(lam[j], rel=1e-8, abs=1e-9 * fn), (name, j)
                assert aux[b + 4] == -aux[b + 5]
            elif modes[j] in (SPOS, SNEG):
                seen.add("sliding")
                assert aux[b + 4] == pytest.approx(-modes[j] * geo.mu_d * fn, rel=1e-12)
    assert seen == {"cap", "inner", "rolling", "sliding"}


def test_lifted_free_flight_has_no_forces(model, states):
    """Inside the clearance nothing touches: no normal, friction or cap force, and the
    accelerations are those of the force-free Lagrangian (checked above); here the zero
    forces themselves and the carrier's zero share."""
    _, geo, _, _ = model
    for name, q, qd, modes in states:
        if not name.startswith("lifted"):
            continue
        u0, u1, aux = np.empty(5), np.empty(5), np.empty(2 * ev.AUX)
        d, h = ev.pendulum_terms(q[1:], qd[1:], qd[0], geo.p, np.array(modes, np.int64), u0, u1, aux)
        # the carrier feels nothing of a free body: D = 0 and H = 0 to the rounding of terms
        # ~a = 2e-3 kg m^2 and ~a w^2 = 16 N m
        a = mass(geo, q)[0, 0] - geo.J
        assert abs(d) < 1e-13 * a and abs(h) < 1e-13 * a * qd[0] ** 2, (name, d, h)
        for j in range(2):
            b = j * ev.AUX
            assert -geo.clr < aux[b + 0] < 0.0
            assert aux[b + 2] == 0.0 and aux[b + 4] == 0.0 and aux[b + 9] == 0.0


# -- 2. the rolling constraint -------------------------------------------------------------------
def test_rolling_constraint_holds(model):
    """From a state with zero slip, the kernel's u'' (for any w') keeps the slip stationary:
    slip_row . u0 = e (the reference's -(dA/dt) q', complex step) and slip_row . u1 = 0, and
    along the Taylor trajectory u + u' t + u'' t^2/2 the slip is O(t^2): halving t quarters it,
    and its rate at t = 0 (central differences at t = 1e-6 s and t/2, Richardson-extrapolated:
    the off-balance contact forces give the slip a third derivative ~1e8 m/s^4, which would
    leave ~2e-5 m/s^2 in a plain central difference) is < 1e-6 of the convective term
    (~0.03 m/s^2) the constraint's right-hand side has to cancel: any missing term of e
    would show at O(1) of it; rounding of slips ~1e-9 m/s from terms ~0.1 m/s leaves
    ~1e-11 m/s^2 (measured < 1e-8 of it)."""
    _, geo, delta0, _ = model
    rng = np.random.default_rng(7)
    for k in range(4):
        q = pose(geo, _phi_a_mid(geo) + rng.uniform(-0.25, 0.25), geo.lk + delta0, geo.lk + 1.3 * delta0)
        qd = rolling_rates(geo, q, SPEED, rng.normal(size=2) * 0.1, rng.normal() * 5.0)
        for j in range(2):
            assert abs(slip(geo, q, qd, j)) < 1e-15
        for w_t in (0.0, None):
            acc, aux, u0, u1 = kernel_accelerations(geo, q, qd, (ROLL, ROLL))
            if w_t is not None:
                acc = np.concatenate([[w_t], u0 - u1 * w_t])
            u, du, udd = q[1:], qd[1:], acc[1:]
            for j in range(2):
                row = ev.slip_row(u, geo.p, j)
                convective_part = _along(lambda z: slip(geo, z, qd, j), q, qd)
                e = -convective_part  # zero slip: no Baumgarte term
                assert row @ u0 == pytest.approx(e, rel=1e-9, abs=1e-12)
                assert abs(row @ u1) < 1e-12 * np.abs(row * u1).max()

                def slip_at(t):
                    qt = np.concatenate([[0.0], u + du * t + 0.5 * udd * t * t])
                    qdt = np.concatenate([[qd[0]], du + udd * t])
                    return slip(geo, qt, qdt, j)

                dt = 1e-6
                s1, s2 = slip_at(dt), slip_at(0.5 * dt)
                central = [(slip_at(t) - slip_at(-t)) / (2 * t) for t in (dt, 0.5 * dt)]
                rate = (4.0 * central[1] - central[0]) / 3.0  # Richardson: the O(t^2) term out
                assert abs(rate) < 1e-6 * abs(convective_part), (k, j, rate, central)
                # quadratic: the even part (the odd one is the cubic term, ~2 % here) quarters
                # with t (the ratio is 4 + O(t^2)); a linear slip would make s1 / s2 = 2
                even = [0.5 * (slip_at(t) + slip_at(-t)) for t in (dt, 0.5 * dt)]
                assert even[0] / even[1] == pytest.approx(4.0, rel=1e-3), (k, j, even)
                assert 3.8 < s1 / s2 < 4.2


# -- 3. energy and angular momentum ------------------------------------------------------------
def _accelerations(geo, y, modes):
    q, qd = y[:6], y[6:]
    acc, _, _, _ = kernel_accelerations(geo, q, qd, modes)
    return np.concatenate([qd, acc])


def _energy(geo, y):
    q, qd = y[:6], y[6:]
    m1, k = geo.contact.exponent, geo.contact.stiffness
    potential = 0.0
    for j in range(2):
        for pen in (outer_penetration(geo, q, j), inner_penetration(geo, q, j)):
            potential += k * max(pen, 0.0) ** (m1 + 1.0) / (m1 + 1.0)
    return kinetic_energy(geo, q, qd), potential, (mass(geo, q) @ qd)[0]


@pytest.mark.parametrize("modes", [(SPOS, SNEG), (ROLL, ROLL)], ids=["frictionless_sliding", "rolling"])
def test_energy_and_momentum_conserved(model, modes):
    """A pendulum on a free rigid rotor (no torque, c = 0, mu = 0), rollers pressed in by the
    static deflection at 875 rpm and swinging at ~2 rad/s, integrated 2 ms (~9 periods of the
    4.5 kHz contact mode, 25 of the rocking one) by RK4 at 5e-7 s with the kernel's
    accelerations. Conserved: T + sum k delta^(m1+1)/(m1+1) and the axial angular momentum
    dT/dtheta' (internal forces; the rolling constraint is workless). RK4 loses
    (omega h)^6 / 72 of a mode's energy per step, 5e-11 at omega h = 0.04 for the stiffest
    (rocking) mode, whose energy is below the ~6e-6 J traded with the contacts: < 1.5e-12 J
    over 4000 steps, about the rounding of the ~40 J total. The test demands 1e-8 of the
    total (the brief) and, to be sensitive to the contact and coupling terms, 1e-5 of the
    energy traded with the contacts (their potential's range, 6.4e-6 J; 40 times the RK4
    bound); the momentum (~0.87 N m s) to 1e-11, ~1e3 times its accumulated rounding.
    Measured: energy error 1.3e-13 J sliding, 2.0e-13 J rolling (3e-15 / 5e-15 of the total,
    2e-8 / 3e-8 of the trade), momentum 1.4e-15 / 2.4e-15 relative."""
    _, geo0, delta0, _ = model
    p = geo0.p.copy()
    p[ev.P_C] = 0.0
    p[ev.P_MUS] = p[ev.P_MUD] = 0.0
    geo = Geo(p, geo0.J)
    q = pose(geo, _phi_a_mid(geo), geo.lk + delta0, geo.lk + delta0)
    # roller A along its slot at 0.05 m/s, the body turning so that B stays on its circle
    _, _, _, t_a = roller_frame(geo, q, 0)
    _, _, n_b, _ = roller_frame(geo, q, 1)
    v_a = 0.05 * t_a
    arm = _perp(_rot(q[3], geo.b))
    qd = rolling_rates(geo, q, SPEED, v_a, -(n_b @ v_a) / (n_b @ arm))
    if modes != (ROLL, ROLL):
        qd[4:] += (3.0, -2.0)  # free spins, nonzero slips
    y = np.concatenate([q, qd])
    h, n = 5e-7, 4000
    t0, v0, l0 = _energy(geo, y)
    e0 = t0 + v0
    potentials, e_err, l_err = [v0], 0.0, 0.0
    for i in range(n):
        k1 = _accelerations(geo, y, modes)
        k2 = _accelerations(geo, y + 0.5 * h * k1, modes)
        k3 = _accelerations(geo, y + 0.5 * h * k2, modes)
        k4 = _accelerations(geo, y + h * k3, modes)
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if i % 20 == 19:
            t, v, l = _energy(geo, y)
            potentials.append(v)
            e_err = max(e_err, abs(t + v - e0))
            l_err = max(l_err, abs(l - l0))
    traded = max(potentials) - min(potentials)
    # the contacts stayed closed and worked (the trade is not negligible)
    for j in range(2):
        assert outer_penetration(geo, y[:6], j) > 0.0
    assert traded > 1e-6, traded
    assert e_err < 1e-8 * e0, (e_err, e0)
    assert e_err < 1e-5 * traded, (e_err, traded)
    assert l_err < 1e-11 * abs(l0), (l_err, l0)
    if modes == (ROLL, ROLL):  # the constraint held through the run
        for j in range(2):
            assert abs(slip(geo, y[:6], y[6:], j)) < 1e-9


# -- 4. next_modes ---------------------------------------------------------------------------------
def _aux(rollers):
    """aux from per-roller dicts of its named entries."""
    aux = np.zeros(2 * ev.AUX)
    fields = {"delta": 0, "rate": 1, "fn": 2, "slip": 3, "ft": 4, "l0": 5, "l1": 6, "m_slip": 7, "cap": 8, "fc": 9}
    for j, entries in enumerate(rollers):
        for key, value in entries.items():
            aux[j * ev.AUX + fields[key]] = value
    return aux


def _next(modes, aux, w_t=0.0, step=1e-6, mu_s=0.3, mu_d=0.2):
    out = np.empty(2, np.int64)
    project = ev.next_modes(np.array(modes, np.int64), aux, w_t, step, mu_s, mu_d, out)
    return tuple(int(x) for x in out), int(project)


CONTACT = {"delta": 1e-6, "fn": 100.0, "m_slip": 1e-3}  # m, N, kg


def test_next_modes_rolling_to_sliding():
    # needed friction -(l0 - l1 w'): 20 N < mu_s F_n = 30 N keeps rolling
    assert _next((ROLL, ROLL), _aux([{**CONTACT, "l0": -20.0}, {**CONTACT, "l0": 20.0}])) == ((ROLL, ROLL), 0)
    # 40 N > 30 N: slides; friction needed along +t means the slip would go negative, and
    # SLIDING_NEGATIVE's Coulomb force (+mu_d F_n) keeps the friction's direction
    assert _next((ROLL, ROLL), _aux([{**CONTACT, "l0": -40.0}, {**CONTACT, "l0": 40.0}])) == ((SNEG, SPOS), 0)
    # the carrier's acceleration enters: l0 = -20, l1 = 1, w' = 15 -> needed 35 N
    aux = _aux([{**CONTACT, "l0": -20.0, "l1": 1.0}, {**CONTACT, "l0": -20.0, "l1": -1.0}])
    assert _next((ROLL, ROLL), aux, w_t=15.0) == ((SNEG, ROLL), 0)
    assert _next((ROLL, ROLL), aux, w_t=-15.0) == ((ROLL, SNEG), 0)
    # exactly at the limit still rolls (|needed| > mu_s F_n slides)
    assert _next((ROLL, ROLL), _aux([{**CONTACT, "l0": -25.0}, CONTACT]), mu_s=0.25) == ((ROLL, ROLL), 0)


def _slips(slip_a, slip_b):
    return _aux([{**CONTACT, "slip": slip_a}, {**CONTACT, "slip": slip_b}])


def test_next_modes_sliding_to_rolling():
    h = 1e-6  # mu_d F_n h = 2e-5 N s (_next's mu_d = 0.2, F_n = 100 N); stopping impulse |slip| m_slip
    # keeps sliding: |slip| m = 5e-4 > 2e-5
    assert _next((SPOS, SNEG), _slips(0.5, -0.5), step=h) == ((SPOS, SNEG), 0)
    # stops within the step: 1e-2 * 1e-3 = 1e-5 <= 2e-5 -> rolls, its slip projected (bit j)
    assert _next((SPOS, SNEG), _slips(0.5, -0.01), step=h) == ((SPOS, ROLL), 2)
    assert _next((SPOS, SNEG), _slips(0.01, -0.5), step=h) == ((ROLL, SNEG), 1)
    # the slip reversed during the last step (however large) -> rolls, projected
    assert _next((SPOS, SNEG), _slips(-0.5, 0.5), step=h) == ((ROLL, ROLL), 3)
    assert _next((SPOS, SNEG), _slips(0.0, 0.0), step=h) == ((ROLL, ROLL), 3)
    # the stopping impulse is mu_d F_n h (dynamic, not static friction): 2.5e-5 lies between
    # mu_d F_n h = 2e-5 and mu_s F_n h = 3e-5, so it keeps sliding
    assert _next((SPOS, SNEG), _slips(0.025, -0.025), step=h) == ((SPOS, SNEG), 0)
    assert _next((SPOS, SNEG), _slips(0.019, -0.019), step=h) == ((ROLL, ROLL), 3)
    # a longer step stops a faster slip: 0.5 * 1e-3 <= 0.2 * 100 * 3e-5
    assert _next((SPOS, SPOS), _slips(0.5, 0.5), step=3e-5) == ((ROLL, ROLL), 3)


def test_next_modes_lift_off_and_landing():
    for mode in (ROLL, SPOS, SNEG, LIFT):
        for delta in (0.0, -1e-7):
            off = {**CONTACT, "delta": delta, "fn": 0.0, "slip": 0.3, "l0": -50.0}
            assert _next((mode, mode), _aux([off, off])) == ((LIFT, LIFT), 0), (mode, delta)
    # landing: too fast to stop in a step -> slides in the slip's direction
    assert _next((LIFT, LIFT), _slips(0.5, -0.5)) == ((SPOS, SNEG), 0)
    # landing with a slip friction stops within the step -> rolls, projected
    assert _next((LIFT, LIFT), _slips(1e-3, 0.5)) == ((ROLL, SPOS), 1)
    # one roller lifts while the other keeps rolling (the edge's force gone)
    assert _next((ROLL, ROLL), _aux([{**CONTACT, "delta": -1e-8, "fn": 0.0}, CONTACT])) == ((LIFT, ROLL), 0)
    # past its slot end a roller pressed outward is in its cap: the edge carries nothing, lifted
    assert _next((ROLL, ROLL), _aux([{**CONTACT, "delta": 1e-7, "fn": 0.0}, CONTACT])) == ((LIFT, ROLL), 0)


def test_next_modes_slip_direction_is_physical(model):
    """On a real pendulum state: when a rolling roller is switched to sliding, the slip it
    then develops (d slip/dt of the kernel's sliding accelerations at the same w') has the
    sign of the chosen mode: friction falls from the needed value to mu_d F_n, so the slip
    grows the way the lost friction was resisting, at the lost friction over the slip's
    effective mass (1e-8: the slip rate is ~1e2..1e4 m/s^2 out of accelerations of the same
    size, rounding ~1e-12)."""
    _, geo, delta0, _ = model
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(6):
        q = pose(geo, _phi_a_mid(geo) + rng.uniform(-0.25, 0.25), geo.lk + delta0, geo.lk + delta0)
        qd = rolling_rates(geo, q, SPEED, rng.normal(size=2) * 0.3, rng.normal() * 10.0)
        acc, aux, _, _ = kernel_accelerations(geo, q, qd, (ROLL, ROLL))
        w_t = acc[0]
        needed = [-(aux[j * ev.AUX + 5] - aux[j * ev.AUX + 6] * w_t) for j in range(2)]
        fn = [aux[j * ev.AUX + 2] for j in range(2)]
        for j in range(2):
            mu_s = 0.5 * abs(needed[j]) / fn[j]
            new, project = _next((ROLL, ROLL), aux, w_t=w_t, mu_s=mu_s, mu_d=0.5 * mu_s)
            assert project == 0 and new[j] == (SNEG if needed[j] > 0 else SPOS)
            # roller j slides (friction mu_d F_n < |needed|), the other keeps rolling
            modes = [ROLL, ROLL]
            modes[j] = new[j]
            p = geo.p.copy()
            p[ev.P_MUD] = 0.5 * mu_s
            u0, u1, aux2 = np.empty(5), np.empty(5), np.empty(2 * ev.AUX)
            ev.pendulum_terms(q[1:], qd[1:], qd[0], p, np.array(modes, np.int64), u0, u1, aux2)
            assert aux2[j * ev.AUX + 4] == pytest.approx(-new[j] * 0.5 * mu_s * fn[j], rel=1e-12)
            udd = u0 - u1 * w_t
            slip_rate = ev.slip_row(q[1:], p, j) @ udd + _along(lambda z: slip(geo, z, qd, j), q, qd)
            assert np.sign(slip_rate) == new[j], (needed[j], slip_rate, new[j])
            # and its size: the friction lost over the slip's mass with the other roller held
            # (reference M and rows; the same w', so the change is linear in the friction)
            c_inv = np.linalg.inv(mass(geo, q)[1:, 1:])
            a_j, a_o = slip_rows(geo, q, j)[1:], slip_rows(geo, q, 1 - j)[1:]
            held = c_inv - np.outer(c_inv @ a_o, a_o @ c_inv) / (a_o @ c_inv @ a_o)
            lost = -new[j] * 0.5 * mu_s * fn[j] - needed[j]
            assert slip_rate == pytest.approx(lost * (a_j @ held @ a_j), rel=1e-8)
            checked += 1
    assert checked == 12


# -- 5. helpers ----------------------------------------------------------------------------------------
def test_mass_matrix_slip_row_and_slip_mass(model, states):
    """mass_matrix is the relative block of the reference M (d^2T/du'^2; to rounding of sums of
    ~1e-3 kg terms: 1e-12 relative), slip_row the reference's d slip/du' and aux's slip and slip
    mass 1/(A C^-1 A^T) (the tangential impulse per unit slip, carrier held), the carrier's
    extra inertia D; the reference's hand-written velocities and Jacobians equal complex-step
    derivatives of the positions. Rounding: ~1e-16 relative, taken to 1e-10..1e-13 after the
    solves (condition of C ~1e7 from the spin inertia)."""
    _, geo, _, _ = model
    for name, q, qd, modes in states:
        m = mass(geo, q)
        c = ev.mass_matrix(q[1:], geo.p)
        np.testing.assert_allclose(c, m[1:, 1:], rtol=1e-12, atol=1e-12 * np.abs(c).max(), err_msg=name)
        # the carrier's extra inertia D = a - b . u1: a and b are M's theta row (rotor J out),
        # u1 the KKT solve with b (reference rows); ~1e-3 kg m^2 from sums of the same size
        u0, u1, aux = np.empty(5), np.empty(5), np.empty(2 * ev.AUX)
        d, _ = ev.pendulum_terms(q[1:], qd[1:], qd[0], geo.p, np.array(modes, np.int64), u0, u1, aux)
        rows = [slip_rows(geo, q, j)[1:] for j in range(2) if modes[j] == ROLL]
        kkt = np.zeros((5 + len(rows), 5 + len(rows)))
        kkt[:5, :5] = m[1:, 1:]
        for i, row in enumerate(rows):
            kkt[5 + i, :5] = kkt[:5, 5 + i] = row
        u1_ref = np.linalg.solve(kkt, np.concatenate([m[1:, 0], np.zeros(len(rows))]))[:5]
        a = m[0, 0] - geo.J
        assert d == pytest.approx(a - m[0, 1:] @ u1_ref, rel=1e-9, abs=1e-13 * a), name
        if ROLL not in modes:
            # without a rolling constraint the pendulum is a free body to the carrier's
            # rotation (it acts through the contact forces in H alone): D = 0 to rounding
            assert abs(d) < 1e-13 * a, (name, d)
        else:  # the rolling rollers' spins ride with the carrier
            assert d > 1e-3 * a, (name, d)
        for j in range(2):
            row = ev.slip_row(q[1:], geo.p, j)
            ref = slip_rows(geo, q, j)
            assert ref[0] == 0.0
            np.testing.assert_allclose(row, ref[1:], rtol=1e-13, atol=1e-15, err_msg=name)
            assert row @ qd[1:] == pytest.approx(slip(geo, q, qd, j), rel=1e-12, abs=1e-15)
            inv = ref[1:] @ np.linalg.solve(m[1:, 1:], ref[1:])
            assert aux[j * ev.AUX + 7] == pytest.approx(1.0 / inv, rel=1e-10)
            # a tangential impulse P at the contact changes the slip by P / m_slip
            impulse = 1e-4
            dqd = np.concatenate([[0.0], np.linalg.solve(m[1:, 1:], ref[1:] * impulse)])
            change = slip(geo, q, qd + dqd, j) - slip(geo, q, qd, j)
            assert change == pytest.approx(impulse / aux[j * ev.AUX + 7], rel=1e-8)
        for j in range(3):
            jac = np.array([np.imag(positions(geo, q + 1j * H_CS * e)[j]) / H_CS for e in np.eye(6)]).T
            np.testing.assert_allclose(jac @ qd, velocities(geo, q, qd)[j], rtol=1e-13, atol=1e-16)
            if j < 2:
                np.testing.assert_allclose(jac, centre_jacobian(geo, q, j), rtol=1e-13, atol=1e-16)


def test_choi_backends_agree(model):
    """The reference's contact law: NumPy and plain-Python backends give the kernel's choi."""
    _, geo, delta0, _ = model
    cp = geo.contact
    for delta, rate in ((delta0, 0.0), (2 * delta0, 0.01), (delta0, -1e3), (-1e-7, 0.1), (0.0, 1.0)):
        ref = choi(geo, delta, rate)
        assert choi(geo, delta, rate, NUMPY) == pytest.approx(ref, rel=1e-14, abs=0.0)
        assert ev.choi(delta, rate, cp.stiffness, cp.exponent, cp.damping, cp.damping_exponent,
                       cp.indentation_exponent) == pytest.approx(ref, rel=1e-13, abs=0.0)
