"""The contact-event pendulum in curved slots (cpva_mbs.contact.roller_events, curved slots) on the shipped
tautochrone roller_path group, against an independent Lagrangian model written here.

Reference model (as tests/unit/contact/test_roller_events.py for the circular slots):
generalised coordinates q = (theta, X, Y, gamma, psi_A, psi_B); the kinetic energy from the
bodies' definitions, its mass matrix by polarisation, the convective terms by complex steps.
The slot geometry is built here from the edge as a CURVE: the roller-centre curve
C(phi) = c_j + R(phi) e_rho(theta_j + phi) with R the polar edge's series (numpy polyval), its
unit tangent from dC/dphi (numpy's polynomial derivative of R), the normal the tangent turned
a quarter back; the polar angle from an arctan (complex-analytic), the penetration
(rho - R) (n . e_rho) and every rate and time derivative (penetration rates, the rolling row's
dA/dt) by complex steps along q'. Forces act at the roller's material contact point, rolling is
the constraint slip = t . c' + r psi' = 0 with the Baumgarte pull-back, solved in the full
6-coordinate KKT system. The kernel is called as plain Python (register_jitable), and once
compiled through Numba.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs import load_model
from cpva_mbs.contact import roller_events as ev
from cpva_mbs.contact import roller_events as pe  # the curved-slot kernels' names
from cpva_mbs.contact.normal import ContactParameters, normal_force
from cpva_mbs.core.xmath import PYMATH
from tests.helpers.event_pendulum import (_along, _perp, centre_jacobian, kinetic_energy, mass, positions,
                                  rolling_accelerations, velocities)

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "models" / "robust_design" / "rp_tautochrone_order1.toml"
CIRCLE_MODEL = ROOT / "models" / "cirelli_morphologies" / "cs_conv_order1.toml"
SPEED = 875.0 * math.pi / 30.0
ROLL, SPOS, SNEG, LIFT = ev.ROLLING, ev.SLIDING_POSITIVE, ev.SLIDING_NEGATIVE, ev.LIFTED


# -- the reference model -------------------------------------------------------------------------
class Geo:
    def __init__(self, p: np.ndarray, rotor_inertia: float):
        self.p = p
        self.J = rotor_inertia
        self.mg, self.ig, self.mr, self.ir = p[ev.P_MG], p[ev.P_IG], p[ev.P_MR], p[ev.P_IR]
        self.r, self.clr = p[ev.P_R], p[ev.P_CLR]
        self.centres = (np.array([p[ev.P_A0X], p[ev.P_A0Y]]), np.array([p[ev.P_B0X], p[ev.P_B0Y]]))
        self.axes = (p[pe.P_AXIS_A], p[pe.P_AXIS_B])
        self.b = np.array([p[ev.P_BX], p[ev.P_BY]])
        self.g = np.array([p[ev.P_GX], p[ev.P_GY]])
        self.caps = ((p[ev.P_CAPA_LO], p[ev.P_CAPA_HI]), (p[ev.P_CAPB_LO], p[ev.P_CAPB_HI]))
        self.cap_radii = ((p[pe.P_CAPR_A_LO], p[pe.P_CAPR_A_HI]), (p[pe.P_CAPR_B_LO], p[pe.P_CAPR_B_HI]))
        n = int(p[pe.P_NCOEF])
        self.series = np.array(p[pe.P_COEF:pe.P_COEF + n])
        self.dseries = np.polynomial.polynomial.polyder(self.series)
        self.contact = ContactParameters(p[ev.P_K], p[ev.P_M1], p[ev.P_C], p[ev.P_M2], p[ev.P_M3])
        self.mu_s, self.mu_d, self.beta = p[ev.P_MUS], p[ev.P_MUD], p[ev.P_BAUMGARTE]

    def radius(self, phi):
        return np.polynomial.polynomial.polyval(phi, self.series)

    def slope(self, phi):
        return np.polynomial.polynomial.polyval(phi, self.dseries)


def _unit(angle):
    return np.array([np.cos(angle), np.sin(angle)])


def polar(geo, q, j):
    """Roller j's (rho, phi) about its centre, phi from its axis (|phi| < pi/2 here)."""
    d = positions(geo, q)[j] - geo.centres[j]
    ax = _unit(geo.axes[j])
    x, y = d @ ax, d @ _perp(ax)
    return np.sqrt(x * x + y * y), np.arctan(y / x)


def edge_frame(geo, q, j):
    """e_rho, and the edge curve's unit tangent t and outward normal n at the roller's angle."""
    _, phi = polar(geo, q, j)
    th = geo.axes[j]
    e_rho, e_phi = _unit(th + phi), _perp(_unit(th + phi))
    tangent = geo.slope(phi) * e_rho + geo.radius(phi) * e_phi  # dC/dphi
    t = tangent / np.sqrt(tangent[0] ** 2 + tangent[1] ** 2)
    n = np.array([t[1], -t[0]])
    return e_rho, t, n


def outer_penetration(geo, q, j):
    rho, phi = polar(geo, q, j)
    e_rho, _, n = edge_frame(geo, q, j)
    return (rho - geo.radius(phi)) * (n @ e_rho)


def inner_penetration(geo, q, j):
    return -outer_penetration(geo, q, j) - geo.clr


def slip(geo, q, qd, j, side=1.0):
    _, t, _ = edge_frame(geo, q, j)
    v = velocities(geo, q, qd)[j]
    return t @ v + side * geo.r * qd[4 + j]


def slip_rows(geo, q, j):
    _, t, _ = edge_frame(geo, q, j)
    row = t @ centre_jacobian(geo, q, j)
    row[4 + j] += geo.r
    return row


def cap_centre(geo, q, j):
    _, phi = polar(geo, np.real(q), j)
    lo, hi = geo.caps[j]
    if lo <= phi <= hi:
        return None
    end, radius = (hi, geo.cap_radii[j][1]) if phi > hi else (lo, geo.cap_radii[j][0])
    return geo.centres[j] + radius * _unit(geo.axes[j] + end)


def cap_penetration(geo, q, j, centre):
    d = positions(geo, q)[j] - centre
    return np.sqrt(d[0] * d[0] + d[1] * d[1]) - 0.5 * geo.clr


def choi(geo, delta, rate):
    return float(normal_force(PYMATH, delta, rate, geo.contact))


def contact_forces(geo, q, qd, modes):
    q_force = np.zeros(6)
    info = []
    for j in range(2):
        _, t, n = edge_frame(geo, q, j)
        jc = centre_jacobian(geo, q, j)

        def apply(force, offset):
            q_force[:] += jc.T @ force
            q_force[4 + j] += offset[0] * force[1] - offset[1] * force[0]

        centre = cap_centre(geo, q, j)
        on_edge = centre is None
        delta = outer_penetration(geo, q, j)
        rate = _along(lambda z: outer_penetration(geo, z, j), q, qd)
        fn = choi(geo, delta, rate) if on_edge else 0.0
        s = slip(geo, q, qd, j)
        ft = {SPOS: -geo.mu_d * fn, SNEG: geo.mu_d * fn}.get(int(modes[j]), 0.0)
        apply(-fn * n + ft * t, geo.r * n)
        inner = inner_penetration(geo, q, j)
        fi = choi(geo, inner, _along(lambda z: inner_penetration(geo, z, j), q, qd)) if on_edge else 0.0
        fti = -geo.mu_d * fi * np.sign(slip(geo, q, qd, j, side=-1.0))
        apply(fi * n + fti * t, -geo.r * n)
        cap, fc = -1.0, 0.0
        if centre is not None:
            cap = cap_penetration(geo, q, j, centre)
            fc = choi(geo, cap, _along(lambda z: cap_penetration(geo, z, j, centre), q, qd))
            towards = centre - positions(geo, q)[j]
            towards = towards / np.linalg.norm(towards)
            apply(fc * towards, -geo.r * towards)
        info.append((delta, rate, fn, s, cap, fc, fi))
    return q_force, info


def reference_accelerations(geo, q, qd, modes):
    """The rolling rows' KKT solve (:func:`tests.helpers.event_pendulum.rolling_accelerations`) with this
    slot geometry's contact forces and slip."""
    return rolling_accelerations(geo, q, qd, modes, contact_forces, slip, slip_rows, ROLL)


def kernel_accelerations(geo, q, qd, modes, terms=pe.path_pendulum_terms):
    u0, u1, aux = np.empty(5), np.empty(5), np.empty(2 * ev.AUX)
    d, h = terms(np.array(q[1:], float), np.array(qd[1:], float), float(qd[0]), geo.p,
                 np.asarray(modes, np.int64), u0, u1, aux)
    w_t = h / (geo.J + d)
    return np.concatenate([[w_t], u0 - u1 * w_t]), aux, u0, u1


def metric_error(m, a, b):
    d = a - b
    return math.sqrt(abs(d @ m @ d) / abs(b @ m @ b))


# -- states ---------------------------------------------------------------------------------------
def pose(geo, phi_a, gap_a, gap_b):
    """q (theta = 0): roller A at angle phi_a, radius R(phi_a) + gap_a about its centre; the body
    turned (secant on gamma) so that roller B is at radius R(phi_B) + gap_b."""
    rho_a = geo.radius(phi_a) + gap_a
    ca = geo.centres[0] + rho_a * _unit(geo.axes[0] + phi_a)

    def miss(gam):
        q = np.array([0.0, ca[0], ca[1], gam, 0.0, 0.0])
        rho, phi = polar(geo, q, 1)
        return rho - geo.radius(phi) - gap_b

    g0, g1 = 0.0, 1e-4
    f0, f1 = miss(g0), miss(g1)
    for _ in range(60):
        if f1 == f0:
            break
        g0, g1, f0 = g1, g1 - f1 * (g1 - g0) / (f1 - f0), f1
        f1 = miss(g1)
        if abs(f1) < 1e-18:
            break
    q = np.array([0.0, ca[0], ca[1], g1, 0.0, 0.0])
    assert abs(miss(g1)) < 1e-15
    return q


def rolling_rates(geo, q, w, v_a, gamma_t):
    qd = np.array([w, v_a[0], v_a[1], gamma_t, 0.0, 0.0])
    for j in range(2):
        qd[4 + j] = -slip(geo, q, qd, j) / geo.r
    return qd


@pytest.fixture(scope="module")
def model():
    m = load_model(MODEL)
    group = m.absorbers[0]
    p = np.array(group.event_parameters(), float)
    geo = Geo(p, m.rotor.inertia / group.count)
    delta0, force0 = group.static_loads(SPEED)
    return group, geo, delta0, force0


def _states(geo, rng, delta0):
    clr = geo.clr
    lo, hi = geo.caps[0]
    out = []

    def swing():
        return rng.uniform(0.8 * lo, 0.8 * hi)  # the tautochrone's curvature varies ~x2 over it

    def pressed():
        return delta0 * rng.uniform(0.5, 2.0)

    def free():
        return -clr * rng.uniform(0.1, 0.9)

    rates = [0.05, 0.05, 3.0, 20.0, 20.0]
    for k in range(3):
        w = SPEED * (1.0 + 0.2 * rng.uniform(-1, 1))
        q = pose(geo, swing(), free(), free())
        out.append((f"lifted{k}", q, np.concatenate([[w], rng.normal(size=5) * rates]), (LIFT, LIFT)))
        q = pose(geo, swing(), pressed(), pressed())
        qd = rolling_rates(geo, q, w, rng.normal(size=2) * 0.05, rng.normal() * 3.0)
        qd[4:] += rng.normal(size=2) * 1e-3
        out.append((f"rolling{k}", q, qd, (ROLL, ROLL)))
        q = pose(geo, swing(), pressed(), pressed())
        qd = np.concatenate([[w], rng.normal(size=5) * rates])
        out.append((f"sliding{k}", q, qd, tuple(SPOS if slip(geo, q, qd, j) > 0 else SNEG for j in range(2))))
        qd = rolling_rates(geo, q, w, rng.normal(size=2) * 0.05, rng.normal() * 3.0)
        qd[5] += rng.normal() * 30.0
        out.append((f"mixed{k}", q, qd, (ROLL, SPOS if slip(geo, q, qd, 1) > 0 else SNEG)))
    # roller A past its upper end into the cap (on the mid-line), B toward its inner edge
    r_hi = geo.cap_radii[0][1]
    phi_cap = hi + (0.5 * clr + 6e-7) / r_hi
    q = pose(geo, phi_cap, r_hi - geo.radius(phi_cap), -clr - 7e-7)
    out.append(("cap_and_inner", q, np.concatenate([[SPEED], rng.normal(size=5) * rates]), (LIFT, LIFT)))
    q = pose(geo, swing(), pressed(), -clr - 7e-7)
    qd = np.concatenate([[SPEED], rng.normal(size=5) * rates])
    out.append(("inner", q, qd, (SPOS if slip(geo, q, qd, 0) > 0 else SNEG, LIFT)))
    return out


@pytest.fixture(scope="module")
def states(model):
    _, geo, delta0, _ = model
    return _states(geo, np.random.default_rng(20261224), delta0)


# -- tests ------------------------------------------------------------------------------------------
def test_parameters_describe_the_group(model):
    """The vector's geometry is the group's: both rollers' centres on the edge R(phi) at the
    central pose (phi = 0, R(0) = rho0), B = A + 2h e_x, G = A + (h, -d), caps at the
    group's cap centres, and the series the group's polar edge."""
    group, geo, _, _ = model
    q = pose(geo, 0.0, 0.0, 0.0)
    assert abs(q[3]) < 1e-14
    for j in range(2):
        rho, phi = polar(geo, q, j)
        assert abs(phi) < 1e-14 and rho == pytest.approx(group.rho0, rel=1e-12)
    a = positions(geo, q)[0]
    np.testing.assert_allclose(a, (-group.half_spacing, group.vertex_radius_value), rtol=1e-14)
    np.testing.assert_allclose(geo.g, (group.half_spacing, -group.mass_offset), atol=1e-15)
    (lo, r_lo), (hi, r_hi) = group.cap_centres()
    assert geo.caps[0] == geo.caps[1] == (lo, hi) and geo.cap_radii[0] == (r_lo, r_hi)
    np.testing.assert_array_equal(geo.series, group.polar_edge().radius)


def test_reduces_to_roller_events_on_a_circle():
    """On a circular edge (R = l', axis angle 0, cap radii l' - clr/2) the curved-slot kernel is
    roller_events' on the roller_slot model: the same u0, u1, D, H and aux to rounding
    (measured: bit-identical)."""
    group = load_model(CIRCLE_MODEL).absorbers[0]
    pc = np.array(group.event_parameters(), float)
    lk, clr = pc[ev.P_LK], pc[ev.P_CLR]
    radius = lk - 0.5 * clr
    pp = pe.path_pendulum_parameters(
        radius_series=(lk,), axis_angles=(0.0, 0.0),
        cap_ends_a=((pc[ev.P_CAPA_LO], radius), (pc[ev.P_CAPA_HI], radius)),
        cap_ends_b=((pc[ev.P_CAPB_LO], radius), (pc[ev.P_CAPB_HI], radius)),
        body_mass=pc[ev.P_MG], body_inertia=pc[ev.P_IG], roller_mass=pc[ev.P_MR], roller_inertia=pc[ev.P_IR],
        roller_radius=pc[ev.P_R], clearance=clr, a0=pc[ev.P_A0X:ev.P_A0Y + 1], b0=pc[ev.P_B0X:ev.P_B0Y + 1],
        arm_b=pc[ev.P_BX:ev.P_BY + 1], arm_g=pc[ev.P_GX:ev.P_GY + 1], contact=group.contact,
        friction=group.friction, baumgarte=pc[ev.P_BAUMGARTE])
    np.testing.assert_array_equal(pp[:ev.N_PARAMETERS], pc)
    rng = np.random.default_rng(5)
    a, _, _ = group.central_pose()
    checked = 0
    for modes in ((ROLL, ROLL), (SPOS, SNEG), (LIFT, LIFT), (ROLL, SPOS)):
        for _ in range(3):
            u = np.array([a[0], a[1], 0.0, 0.0, 0.0]) + rng.normal(size=5) * [1e-6, 1e-6, 1e-5, 0.0, 0.0]
            du = rng.normal(size=5) * [0.05, 0.05, 3.0, 20.0, 20.0]
            ref = [np.empty(5), np.empty(5), np.empty(2 * ev.AUX)]
            got = [np.empty(5), np.empty(5), np.empty(2 * ev.AUX)]
            dh_ref = ev.pendulum_terms(u, du, SPEED, pc, np.array(modes, np.int64), *ref)
            dh = pe.path_pendulum_terms(u, du, SPEED, pp, np.array(modes, np.int64), *got)
            np.testing.assert_allclose(dh, dh_ref, rtol=1e-13, atol=1e-15)
            for x, y in zip(got, ref):
                np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12 * np.abs(y).max())
            for j in range(2):
                np.testing.assert_allclose(pe.path_slip_row(u, pp, j), ev.slip_row(u, pc, j), rtol=1e-14, atol=1e-16)
            checked += 1
    assert checked == 12


def test_accelerations_match_the_lagrangian(model, states):
    """u'' = u0 - u1 w' with (J + D) w' = H equals the reference's q'' on a free rigid rotor:
    lifted, rolling (constraint rows, Baumgarte term), sliding, mixed, end cap + inner edge
    and inner edge, with the contact diagnostics (penetration along the edge's normal and its
    exact rate, normal force, slip along its tangent, cap penetration and force, friction
    multipliers). Both solve the same small linear systems exactly (complex-step derivatives),
    so they agree to rounding times the KKT system's conditioning (spin inertia 4e-8 kg m^2
    beside 0.36 kg): the tolerances of the circular case's test."""
    _, geo, _, _ = model
    seen = set()
    for name, q, qd, modes in states:
        ref, lam, m = reference_accelerations(geo, q, qd, modes)
        got, aux, _, _ = kernel_accelerations(geo, q, qd, modes)
        err = metric_error(m, got, ref)
        assert err < 1e-9, (name, err)
        w_scale = np.abs(m[0, 1:]) @ np.abs(ref[1:]) / m[0, 0]
        assert abs(got[0] - ref[0]) <= 1e-9 * (abs(ref[0]) + w_scale), (name, got[0], ref[0])
        np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-9 * np.abs(ref).max(), err_msg=name)
        _, info = contact_forces(geo, q, qd, modes)
        for j in range(2):
            delta, rate, fn, s, cap, fc, fi = info[j]
            b = j * ev.AUX
            assert aux[b + 0] == pytest.approx(delta, abs=1e-15), name
            assert aux[b + 1] == pytest.approx(rate, rel=1e-9, abs=1e-15), name
            assert aux[b + 2] == pytest.approx(fn, rel=1e-9, abs=1e-9), name
            assert aux[b + 3] == pytest.approx(s, rel=1e-9, abs=1e-15), name
            if cap > 0.0:
                seen.add("cap")
                assert aux[b + 8] == pytest.approx(cap, rel=1e-9, abs=1e-15)
                assert aux[b + 9] == pytest.approx(fc, rel=1e-9)
            else:
                assert aux[b + 8] <= 0.0 and aux[b + 9] == 0.0
            if fi > 0.0:
                seen.add("inner")
            if modes[j] == ROLL:
                seen.add("rolling")
                lam_kernel = aux[b + 5] - aux[b + 6] * got[0]
                assert lam_kernel == pytest.approx(lam[j], rel=1e-8, abs=1e-9 * fn), (name, j)
                assert aux[b + 4] == -aux[b + 5]
            elif modes[j] in (SPOS, SNEG):
                seen.add("sliding")
                # the reference's F_n: the same penetration by other arithmetic, ~1e-11 apart
                assert aux[b + 4] == pytest.approx(-modes[j] * geo.mu_d * fn, rel=1e-10)
    assert seen == {"cap", "inner", "rolling", "sliding"}


def test_slip_row_mass_and_carrier_inertia(model, states):
    """path_slip_row is the reference's d slip/du', aux's slip mass 1/(A C^-1 A^T) and D the
    carrier's extra inertia a - b . u1 (reference M and rows); D = 0 without a rolling roller
    (a free body to the carrier's rotation)."""
    _, geo, _, _ = model
    for name, q, qd, modes in states:
        m = mass(geo, q)
        np.testing.assert_allclose(pe.mass_matrix(q[1:], geo.p), m[1:, 1:], rtol=1e-12, atol=1e-12 * m.max())
        u0, u1, aux = np.empty(5), np.empty(5), np.empty(2 * ev.AUX)
        d, _ = pe.path_pendulum_terms(q[1:], qd[1:], qd[0], geo.p, np.array(modes, np.int64), u0, u1, aux)
        rows = [slip_rows(geo, q, j)[1:] for j in range(2) if modes[j] == ROLL]
        kkt = np.zeros((5 + len(rows), 5 + len(rows)))
        kkt[:5, :5] = m[1:, 1:]
        for i, row in enumerate(rows):
            kkt[5 + i, :5] = kkt[:5, 5 + i] = row
        u1_ref = np.linalg.solve(kkt, np.concatenate([m[1:, 0], np.zeros(len(rows))]))[:5]
        a = m[0, 0] - geo.J
        assert d == pytest.approx(a - m[0, 1:] @ u1_ref, rel=1e-9, abs=1e-13 * a), name
        if ROLL not in modes:
            assert abs(d) < 1e-13 * a, (name, d)
        for j in range(2):
            row, ref = pe.path_slip_row(q[1:], geo.p, j), slip_rows(geo, q, j)
            np.testing.assert_allclose(row, ref[1:], rtol=1e-12, atol=1e-15, err_msg=name)
            inv = ref[1:] @ np.linalg.solve(m[1:, 1:], ref[1:])
            assert aux[j * ev.AUX + 7] == pytest.approx(1.0 / inv, rel=1e-10)


def test_rolling_constraint_holds(model):
    """From zero slip, slip_row . u0 = -(dA/dt) u' (reference, complex step) and slip_row . u1 = 0:
    the curved edge's turning tangent (dt/dphi) is in the rolling row's right-hand side."""
    _, geo, delta0, _ = model
    rng = np.random.default_rng(7)
    lo, hi = geo.caps[0]
    for _ in range(4):
        q = pose(geo, rng.uniform(0.8 * lo, 0.8 * hi), delta0, 1.3 * delta0)
        qd = rolling_rates(geo, q, SPEED, rng.normal(size=2) * 0.1, rng.normal() * 5.0)
        _, _, u0, u1 = kernel_accelerations(geo, q, qd, (ROLL, ROLL))
        for j in range(2):
            assert abs(slip(geo, q, qd, j)) < 1e-15
            row = pe.path_slip_row(q[1:], geo.p, j)
            e = -_along(lambda z: slip(geo, z, qd, j), q, qd)
            assert row @ u0 == pytest.approx(e, rel=1e-9, abs=1e-12)
            assert abs(row @ u1) < 1e-12 * np.abs(row * u1).max()


def test_central_pose_is_static(model):
    """At rest in the central pose at 875 rpm, both rollers pressed in by the group's static
    deflection and rolling: no acceleration (the static fixed point's residual, < 1e-8 of the
    centrifugal acceleration ~ 670 m/s^2), each roller's normal force the group's static
    load, no friction needed."""
    group, geo, delta0, force0 = model
    q = pose(geo, 0.0, delta0, delta0)
    qd = np.array([SPEED, 0.0, 0.0, 0.0, 0.0, 0.0])
    acc, aux, _, _ = kernel_accelerations(geo, q, qd, (ROLL, ROLL))
    scale = SPEED ** 2 * group.vertex_radius_value
    assert np.abs(acc[1:3]).max() < 1e-8 * scale, acc
    for j in range(2):
        assert aux[j * ev.AUX + 2] == pytest.approx(force0, rel=1e-9)
        assert abs(aux[j * ev.AUX + 5]) < 1e-9 * force0


def test_compiled_carrier_kernel_matches(model, states):
    """carrier_accelerations, compiled by Numba, with one curved-slot event pendulum on a rotor link
    (coordinate 0) and no pose bodies, gives the plain-Python kernel's accelerations (rotor
    inertia J, the pendulum scaled by 1)."""
    import numba

    _, geo, _, _ = model
    kernel = numba.njit(cache=False)(pe.carrier_accelerations)
    coords, table = np.zeros(0, np.int64), np.zeros((6, 1, 0))
    carrier = np.array([1.0, 0, 0, 0, 0, 0])
    axial = np.array([0], np.int64)
    cr, m_inv = np.array([1.0]), np.array([[1.0 / geo.J]])
    u = m_inv @ cr
    for name, q, qd, modes in states[:6]:
        out = np.empty(6)
        ev_aux = np.zeros((1, 2 * ev.AUX))
        kernel(0.0, q, qd, np.zeros(6), np.zeros(6), np.array([-1.0]), coords, table, carrier, axial, cr, m_inv, u, float(cr @ u),
               np.arange(1, 6, dtype=np.int64).reshape(1, 5), geo.p.reshape(1, -1), np.array([modes], np.int64),
               np.ones(1), ev_aux, np.array([pe.CURVED], np.int64), out)
        ref, aux, _, _ = kernel_accelerations(geo, q, qd, modes)
        np.testing.assert_allclose(out, ref, rtol=1e-9, atol=1e-10 * np.abs(ref).max(), err_msg=name)
        np.testing.assert_allclose(ev_aux[0], aux, rtol=1e-9, atol=1e-12)


def test_energy_balance_and_momentum(model):
    """A pendulum on a free rigid rotor (no torque, c = 0, mu = 0), both rollers rolling, pressed
    in by the static deflection at 875 rpm, roller A moving along its edge at 0.05 m/s from
    phi = 0.3 rad (where the tautochrone's curvature changes), integrated 1 ms by RK4 at 5e-7 s.
    The axial angular momentum dT/dtheta' is conserved (to 1e-12 relative; measured 7e-15
    over 2 ms). The energy T + sum k delta^(m1+1)/(m1+1) changes by exactly the work of the
    normal force's deviation from the penetration's gradient: the force is -F_n n (as the
    penalty model's :func:`~cpva_mbs.contact.curved_slot.edge_generalised_forces`), the
    gradient of (rho - R) w is n + (rho - R) (dw/dphi)/rho e_phi, off by O(penetration x
    d cos(delta)/dphi / rho) ~ 3e-6 of F_n. Measured over 2 ms: energy change 1.8375e-9 J, that
    work (central-difference gradient, trapezoid) 1.8373e-9 J, i.e. 4.5e-11 of the 41 J total
    and 1.1e-4 of the 1.6e-5 J traded with the contacts; the rest (2.5e-13 J) is the RK4 and
    quadrature error. Demanded: |dE - W| < 2e-12 J + 1e-3 |W|, and |dE| < 1e-3 of the trade."""
    group, geo0, delta0, _ = model
    p = geo0.p.copy()
    p[ev.P_C] = 0.0
    p[ev.P_MUS] = p[ev.P_MUD] = 0.0
    geo = Geo(p, geo0.J)
    k, m1 = geo.contact.stiffness, geo.contact.exponent

    def energy(y):
        q, qd = y[:6], y[6:]
        potential = sum(k * max(outer_penetration(geo, q, j), 0.0) ** (m1 + 1.0) / (m1 + 1.0) for j in range(2))
        return kinetic_energy(geo, q, qd) + potential, potential, (mass(geo, q) @ qd)[0]

    def deviation_power(y):
        q, qd = y[:6], y[6:]
        out = 0.0
        for j in range(2):
            pen = outer_penetration(geo, q, j)
            if pen <= 0.0:
                continue
            grad = np.zeros(2)
            for c in range(2):  # d pen / d (roller centre), by moving the body's X or Y
                dq = np.zeros(6)
                dq[1 + c] = 1e-7
                grad[c] = (outer_penetration(geo, q + dq, j) - outer_penetration(geo, q - dq, j)) / 2e-7
            n = edge_frame(geo, q, j)[2]
            out += k * pen ** m1 * (grad - n) @ velocities(geo, q, qd)[j]
        return out

    def rates(y):
        return np.concatenate([y[6:], kernel_accelerations(geo, y[:6], y[6:], (ROLL, ROLL))[0]])

    q = pose(geo, 0.3, delta0, delta0)
    qd = rolling_rates(geo, q, SPEED, 0.05 * edge_frame(geo, q, 0)[1], 0.0)
    y = np.concatenate([q, qd])
    e0, v0, l0 = energy(y)
    h, work, power = 5e-7, 0.0, deviation_power(y)
    potentials, l_err = [v0], 0.0
    for i in range(2000):
        k1 = rates(y)
        k2 = rates(y + 0.5 * h * k1)
        k3 = rates(y + 0.5 * h * k2)
        k4 = rates(y + h * k3)
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        new = deviation_power(y)
        work += 0.5 * h * (power + new)
        power = new
        e, v, l = energy(y)
        potentials.append(v)
        l_err = max(l_err, abs(l - l0))
    change = e - e0
    traded = max(potentials) - min(potentials)
    assert traded > 1e-6, traded
    for j in range(2):
        assert outer_penetration(geo, y[:6], j) > 0.0
        assert abs(slip(geo, y[:6], y[6:], j)) < 1e-9
    assert abs(change - work) < 2e-12 + 1e-3 * abs(work), (change, work)
    assert abs(change) < 1e-3 * traded, (change, traded)
    assert l_err < 1e-12 * abs(l0), (l_err, l0)


@pytest.mark.slow
def test_event_model_equals_rolling_and_penalty_on_the_shipped_paths(models_dir, shape="tautochrone"):
    """The shipped tautochronic bifilar roller path (2 s, the ramp cut to 0.3 s, window 1-2 s; the rollers
    roll throughout): the event model on the curved edges gives the penalty model's %Att within
    0.01 points (measured 0.0002 on the tautochrone) and the rolling model's within 0.05 (what
    is left is the contact's compliance, ~1 um), and their largest swing within 1 %."""
    from dataclasses import replace as _replace

    import cpva_mbs as cm

    model = cm.load_model(models_dir / "robust_design" / f"rp_{shape}_order1.toml")
    model = _replace(model.with_end_time(2.0), excitation=_replace(model.excitation, ramp_time=0.3),
                     analysis=_replace(model.analysis, steady_from=1.0))
    base = cm.simulate_baseline(model, cache=False)
    runs = {c: cm.simulate(_replace(model, absorbers=tuple(g.with_contact_model(c) for g in model.absorbers)),
                           progress=False) for c in ("events", "rolling", "penalty")}
    att = {c: cm.attenuation(r, base).percent for c, r in runs.items()}
    assert att["events"] == pytest.approx(att["penalty"], abs=0.01)
    assert att["events"] == pytest.approx(att["rolling"], abs=0.05)
    swing = {c: np.abs(r.swing[r.time > 1.0]).max() for c, r in runs.items()}
    assert swing["events"] == pytest.approx(swing["penalty"], rel=0.01)
    assert runs["events"].meta["contact_models"] == ["events"]
