"""End-cap impacts of the contact-event roller-slot model (``contact_model = "events"``) run
through the engine (cpva_mbs.run.exudyn.solve, RK44), against independent references:

1. the restitution, peak force, duration and maximum penetration of one roller striking its
   end cap, against the one-degree-of-freedom impact on the same contact law
   (cpva_mbs.contact.impact.impact_response) with the effective mass along the cap normal;
2. the energy balance of a friction-free pendulum on a free rotor that strikes its caps: the
   mechanical energy written here from the points' absolute velocities and the contact laws'
   potentials, against the work of the contact damping integrated from the stored run.

Contact law: the paper's stiffness (k = 4.17e8 N/m^1.08, m1 = 1.08) with Hunt-Crossley damping
(m2 = 1, m3 = m1: F = k d^m1 (1 + (c/k) d')), c = 6e9 N s/m^2.08, which gives a restitution of
0.84 at 0.02 m/s (the paper's damping, m3 = 2, gives e > 0.999 there: nothing to measure), and
no friction (mu_s = mu_d = 0: the rollers' spins decouple, no tangential force acts).

Geometry facts the tests rely on (cs_conv_order1, the event model's parameter vector): each slot
is the band l' - clearance <= rho <= l' about its centre A0 or B0 between its end angles, closed
by semicircular caps for the roller centre of radius clearance / 2 centred on the mid-line
(radius l' - clearance / 2) at the end angles. The outer and inner edge laws act at every angle
(also beyond the end angles), the cap law beyond the end angles only.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.contact import roller_events as ev
from cpva_mbs.contact.impact import impact_response
from cpva_mbs.contact.normal import ContactParameters
from cpva_mbs.run.exudyn import solve
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.components.rotors import RigidRotor

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

K, M1 = 4.17e8, 1.08
HUNT_CROSSLEY = ContactParameters(stiffness=K, exponent=M1, damping=6e9, damping_exponent=1.0, indentation_exponent=M1)


def _group(models_dir):
    """The paper's convergent CS order-1 group on the event model, Hunt-Crossley law, no friction."""
    (group,) = cm.load_model(models_dir / "cirelli_morphologies" / "cs_conv_order1.toml").absorbers
    return dataclasses.replace(group, contact_model="events", contact=HUNT_CROSSLEY,
                               friction=dataclasses.replace(group.friction, static=0.0, dynamic=0.0))


def _tree(group, inertia: float, rpm: float):
    """The tree of ``group`` on a free rigid rotor (no excitation), its links by name, its event body."""
    model = Model(RigidRotor(inertia, rpm), Excitation(), (group,), SimulationSpec(end_time=1.0),
                  AnalysisSpec(steady_from=0.0), Meta(title="event impacts"))
    tree = build_tree(model)
    (body,) = tree.event_bodies
    assert tree.links[0].name == "rotor" and body.carrier == ((0, 1.0),)
    return tree, {link.name: link for link in tree.links}, body


def _rot(gamma, v):
    c, s = np.cos(gamma), np.sin(gamma)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _perp(v):
    return np.array([-v[1], v[0]])


class _Pendulum:
    """The pendulum's data from the kernel's parameter vector (its documented layout) and its
    points from the five event coordinates, written here; arrays of samples or single states."""

    def __init__(self, p):
        self.p = p
        self.centres = (np.array([p[ev.P_A0X], p[ev.P_A0Y]]), np.array([p[ev.P_B0X], p[ev.P_B0Y]]))
        self.ends = ((p[ev.P_CAPA_LO], p[ev.P_CAPA_HI]), (p[ev.P_CAPB_LO], p[ev.P_CAPB_HI]))
        self.arm_b = np.array([p[ev.P_BX], p[ev.P_BY]])
        self.arm_g = np.array([p[ev.P_GX], p[ev.P_GY]])
        self.lk, self.clr = p[ev.P_LK], p[ev.P_CLR]
        self.mid, self.half = self.lk - 0.5 * self.clr, 0.5 * self.clr

    def points(self, u, du):
        """[(mass, position, velocity relative to the carrier)] of roller A, roller B, the body's
        centre of mass (pendulum frame; u, du: (5,) or (5, n))."""
        p = self.p
        ca, va = np.array([u[0], u[1]]), np.array([du[0], du[1]])
        rb, rg = _rot(u[2], self.arm_b), _rot(u[2], self.arm_g)
        return [(p[ev.P_MR], ca, va), (p[ev.P_MR], ca + rb, va + du[2] * _perp(rb)),
                (p[ev.P_MG], ca + rg, va + du[2] * _perp(rg))]

    def edges(self, j, c, v):
        """Roller j at c with velocity v: outer and inner edge penetrations (m), the outer rate
        (m/s), polar angle (rad) about its slot centre."""
        d = c - self.centres[j].reshape((2,) + (1,) * (np.ndim(c) - 1))
        rho = np.hypot(d[0], d[1])
        return rho - self.lk, (self.lk - self.clr) - rho, (d[0] * v[0] + d[1] * v[1]) / rho, np.arctan2(d[1], d[0])

    def caps(self, j, c, v):
        """Roller j's end-cap penetration (m; -1 inside the travel, where no cap acts) and its
        rate (m/s): distance from the nearer cap's centre minus half the clearance."""
        phi = self.edges(j, c, v)[3]
        pen, rate = np.full(np.shape(phi), -1.0), np.zeros(np.shape(phi))
        for end, beyond in ((self.ends[j][0], phi < self.ends[j][0]), (self.ends[j][1], phi > self.ends[j][1])):
            centre = self.centres[j] + self.mid * np.array([math.cos(end), math.sin(end)])
            e = c - centre.reshape((2,) + (1,) * (np.ndim(c) - 1))
            dist = np.hypot(e[0], e[1])
            pen = np.where(beyond, dist - self.half, pen)
            rate = np.where(beyond, (e[0] * v[0] + e[1] * v[1]) / dist, rate)
        return pen, rate


def _choi(d, rate):
    """The contact law written out (N): k d^m1 + c d' d^m3 for d > 0."""
    dd = np.maximum(d, 0.0)
    return np.where(d > 0.0, K * dd**M1 + HUNT_CROSSLEY.damping * rate * dd**M1, 0.0)


# -- 1. one roller on one end cap ---------------------------------------------------------------
SPEED = 0.02  # m/s, approach speed along the cap normal
GAP = 1e-6  # m, roller A's initial distance to its cap
STEP = 1e-6  # s


def _impact_state(pend, p, offset_deg):
    """Pose and rates for roller A striking its lower cap: the body translating (gamma' = 0)
    at SPEED along n, n the unit vector from the cap's centre to roller A's centre, GAP short of
    the cap. ``offset_deg = 0``: n along the line from A through the centre of mass of the
    rigid assembly (body and both rollers' masses; the spins are decoupled), the eigenvector of
    the smaller eigenvalue of A's mobility (C^-1)[:2, :2]: a central impact, the impulse turns
    nothing and A moves along n throughout, so the 1-DOF reference is exact. Otherwise n is
    turned by ``offset_deg`` from there (an eccentric impact). Roller B is put on its mid-line
    (10 um from both its edges). Returns (u, du, n, cap centre)."""
    lo = pend.ends[0][0]
    centre = pend.centres[0] + pend.mid * np.array([math.cos(lo), math.sin(lo)])
    outward = np.array([math.sin(lo), -math.cos(lo)])  # -e_phi at the lower end: out of the travel
    gamma = 0.0
    for _ in range(8):  # n depends on gamma, gamma on where A is
        mobility = np.linalg.inv(ev.mass_matrix(np.array([0.0, 0.0, gamma, 0.0, 0.0]), p))[:2, :2]
        n = np.linalg.eigh(mobility)[1][:, 0]
        n = _rot(math.radians(offset_deg), n if n @ outward > 0 else -n)
        a = centre + (pend.half - GAP) * n
        for _ in range(30):  # B on its mid-line: |A + R(gamma) b - B0| = l' - clearance/2
            rb = _rot(gamma, pend.arm_b)
            d = a + rb - pend.centres[1]
            gamma -= (np.hypot(*d) - pend.mid) / (d @ _perp(rb) / np.hypot(*d))
    u = np.array([a[0], a[1], gamma, 0.0, 0.0])
    du = np.array([SPEED * n[0], SPEED * n[1], 0.0, 0.0, 0.0])
    return u, du, n, centre


def _crossing(t, gap, rate, i):
    """Time and rate where ``gap`` crosses zero between samples i and i + 1 (linear)."""
    f = -gap[i] / (gap[i + 1] - gap[i])
    return t[i] + f * (t[i + 1] - t[i]), rate[i] + f * (rate[i + 1] - rate[i])


@pytest.mark.parametrize("offset_deg", [0.0, 1.0], ids=["central", "eccentric_1deg"])
def test_cap_impact_matches_the_one_dof_impact(models_dir, record_property, offset_deg):
    """Roller A of a pendulum at rest speed (rotor at 0 rpm, held by 1e6 kg m^2: no centrifugal
    load, the carrier takes no part) strikes its lower cap at 0.02 m/s along the cap normal n,
    both rollers clear of both edges (A 12.7 um inside its outer edge, B on its mid-line), so only
    that cap acts. Reference: impact_response(v_in, m_eff, law), m_eff = 1 / (J_n C^-1 J_n^T),
    J_n = n . d c_A / d u = (n_x, n_y, 0, 0, 0), C = roller_events.mass_matrix at the onset.

    Central impact (n through the assembly's centre of mass): the normal stays fixed (measured
    0 rad), so the reference is exact and the tolerances are numerical: 2e-4 on the restitution
    and the duration (crossings interpolated linearly between samples where the free-flight rate is
    constant and the force ~ d^1.08 ~ 0; RK44 at omega h = pi h / T = 0.02 on the contact
    oscillation; measured 1.6e-5), and on the sampled peak force / penetration their sampling
    bound: near a peak f(t) = f_max - kappa (t - t_p)^2 / 2 the nearest sample is within h/2, so
    f_max (pi h / T)^2 / 8 for the force (~ half-sine of duration T, 4.6e-5 here) and
    F_max h^2 / (8 m_eff) for the penetration (d'' = -F/m_eff), plus 2e-4.

    Eccentric impact (n 1 deg off that line): the impulse turns the body and gives A a velocity
    v_t across n (the mobility across n is ~15 x the one along it), so A slides round the cap,
    a circle of only clearance / 2 = 1e-5 m for its centre: n turns by 2.3 deg (measured)
    during the contact. The 1-DOF reference then misses the normal acceleration
    |v_t|^2 / d of the sliding (d = distance from the cap centre) and the change of m_eff along
    the turning normal; the tolerances add S = int |v_t|^2 / d dt / v_in (from the run, 0.6 %;
    2 S on the peak force, F_peak ~ v^(2 m1/(m1+1))) and, but for the restitution (independent of
    the mass for this law), the relative change of m_eff between onset and separation
    (F_peak ~ m^(m1/(m1+1)), T ~ m^(1/(m1+1)); 0.7 % here).
    Measured: restitution -0.40 %, peak force +0.08 %, duration +0.3 %."""
    group = _group(models_dir)
    tree, links, body = _tree(group, inertia=1e6, rpm=1.0)  # speed_rpm must be > 0: stopped below
    p, name = body.parameters, body.name
    pend = _Pendulum(p)
    u0, du0, _, centre = _impact_state(pend, p, offset_deg)
    links["rotor"].v0 = 0.0  # rotor at rest: no centrifugal or Coriolis load
    for k, suffix in enumerate(group.EVENT_LINKS):
        links[f"{name}.{suffix}"].q0, links[f"{name}.{suffix}"].v0 = float(u0[k]), float(du0[k])
    raw = solve(tree, end_time=3e-4, step=STEP, solver="rk44")
    assert raw.ok, raw.message
    t, d = raw.time, raw.diagnostics
    u, du = raw.q[:, 1:6].T, raw.q_t[:, 1:6].T
    # the carrier took no part; no edge contact, no friction, roller B never in its cap
    assert np.abs(raw.q_t[:, 0]).max() < 1e-7
    for tag in "AB":
        pen = d[f"{name}.{tag}.penetration"]
        assert pen.max() < -1e-6 and pen.min() > -pend.clr + 1e-6  # off the outer and the inner edge
        assert not d[f"{name}.{tag}.normal_force"].any() and not d[f"{name}.{tag}.tangential_force"].any()
        assert (d[f"{name}.{tag}.mode"] == ev.LIFTED).all()
    assert d[f"{name}.B.cap_penetration"].max() < -1e-6 and not d[f"{name}.B.cap_force"].any()
    # roller A's cap: the stored penetration is the distance from the cap centre minus clearance/2
    (_, c_a, v_a), _, _ = pend.points(u, du)
    e = c_a - centre[:, None]
    dist = np.hypot(e[0], e[1])
    normal = e / dist
    gap, rate = dist - pend.half, (normal * v_a).sum(axis=0)
    np.testing.assert_allclose(d[f"{name}.A.cap_penetration"], gap, rtol=0.0, atol=1e-13)
    force = d[f"{name}.A.cap_force"]
    np.testing.assert_allclose(force, _choi(gap, rate), rtol=1e-9, atol=1e-9)
    inside = np.flatnonzero(gap > 0.0)
    i0, i1 = inside[0], inside[-1]
    assert (np.diff(inside) == 1).all() and i0 > 5 and i1 < len(t) - 5  # one contact, run past it
    t_on, v_in = _crossing(t, gap, rate, i0 - 1)
    t_off, v_out = _crossing(t, gap, rate, i1)
    v_out = -v_out
    assert v_in == pytest.approx(SPEED, rel=1e-9)  # free flight up to the cap
    np.testing.assert_allclose(rate[:i0], SPEED, rtol=1e-9)
    # the reference at the onset
    n_on, n_off = normal[:, i0], normal[:, i1]
    m_on, m_off = (1.0 / (n @ np.linalg.inv(ev.mass_matrix(u[:, i], p))[:2, :2] @ n)  # 1 / (J_n C^-1 J_n^T)
                   for n, i in ((n_on, i0), (n_off, i1)))
    ref = impact_response(v_in, m_on, HUNT_CROSSLEY)
    turn = math.acos(min(1.0, float(n_on @ n_off)))
    v_t = v_a - rate * normal
    sliding = float(np.trapezoid(((v_t * v_t).sum(axis=0) / dist)[i0 - 1:i1 + 2], t[i0 - 1:i1 + 2])) / v_in
    mass_change = abs(m_off / m_on - 1.0)
    e_sim = v_out / v_in
    peak = float(force.max())
    sampling_force = (math.pi * STEP / ref.duration) ** 2 / 8.0
    sampling_depth = ref.peak_force * STEP**2 / (8.0 * m_on * ref.max_penetration)
    for key, value in (("restitution_simulated", e_sim), ("restitution_reference", ref.restitution),
                       ("peak_force_simulated_N", peak), ("peak_force_reference_N", ref.peak_force),
                       ("duration_simulated_s", t_off - t_on), ("duration_reference_s", ref.duration),
                       ("effective_mass_kg", m_on), ("normal_turn_rad", turn), ("sliding_term", sliding)):
        record_property(key, value)
    if offset_deg == 0.0:
        total = p[ev.P_MG] + 2.0 * p[ev.P_MR]
        assert m_on == pytest.approx(total, rel=1e-12)  # the impulse through the centre of mass
        assert turn < 1e-6 and sliding < 1e-9
    else:
        assert 0.01 < turn < 0.1  # it did turn, a few degrees
    assert e_sim == pytest.approx(ref.restitution, rel=2e-4 + sliding)
    assert 0.75 < e_sim < 0.9
    assert peak == pytest.approx(ref.peak_force, rel=2e-4 + sampling_force + mass_change + 2.0 * sliding)
    assert t_off - t_on == pytest.approx(ref.duration, rel=2e-4 + mass_change + sliding)
    assert gap.max() == pytest.approx(ref.max_penetration, rel=2e-4 + sampling_depth + mass_change + sliding)


# -- 2. energy balance of a friction-free run with cap impacts ------------------------------------
ROTOR_INERTIA = 0.06  # kg m^2, the paper's rotor
RPM = 300.0
SWING_RATE = 12.0  # rad/s of link A at the central pose: swings into the upper slot ends
END, H = 0.05, 2e-6  # s


def _energy(pend, p, scale, w, u, du):
    """Kinetic energy (J) of the rotor and ``scale`` pendula from the points' absolute velocities
    (rotor-frame components: v + w J p) and the turning rates of body and rollers."""
    t = 0.5 * ROTOR_INERTIA * w**2
    tp = 0.0
    for m, c, v in pend.points(u, du):
        va = v + w * _perp(c)
        tp = tp + 0.5 * m * (va[0] ** 2 + va[1] ** 2)
    tp = tp + 0.5 * p[ev.P_IG] * (w + du[2]) ** 2 + 0.5 * p[ev.P_IR] * ((w + du[3]) ** 2 + (w + du[4]) ** 2)
    return t + scale * tp


def _potential(d):
    """k d^(m1+1) / (m1+1) of a contact at penetration d (0 out of contact), J."""
    return np.where(d > 0.0, K * np.maximum(d, 0.0) ** (M1 + 1.0) / (M1 + 1.0), 0.0)


def test_energy_balance_with_cap_impacts(models_dir, record_property):
    """A friction-free pendulum group (8 pendula, one simulated) on the paper's free rotor
    (0.06 kg m^2, 300 rpm, no torque), the rollers pressed on their outer edges by the static
    deflection and link A swinging through the central pose at 12 rad/s: it reaches the upper
    slot ends at t = 34 ms, where roller B strikes its cap (~860 N) and A enters its own
    (~220 N), both lift off and land again. Balance: the mechanical energy (rotor and pendula
    from the points' absolute velocities, plus k d^(m1+1)/(m1+1) of every outer-edge,
    inner-edge and cap contact, from the geometry written here) at the end equals the start
    minus the work of the contact damping, c |d'| ^(m2+1) d^m3 per contact (outer edges from
    the stored penetration and its rate; caps from the geometry, the run stores no cap rate)
    integrated by the trapezoidal rule on the samples.

    The edges bound the travel and the caps the rest (they meet the outer edge tangentially at
    the end angles, so a roller pressed on its edge passes from the edge's force to the cap's
    without a jump, and the contact potential with it). The balance must close to 1e-4 of the
    damping's work (~1.2e-6 J): the trapezoidal rule's error, estimated from the samples
    (W_h - W_2h)/3 (6e-7 J, pessimistic across the contact onsets' kinks), and RK44's error
    across the non-smooth contact onsets. Measured: 2.8e-8 J, 2.4e-6 of the damping's work."""
    group = _group(models_dir)
    tree, links, body = _tree(group, inertia=ROTOR_INERTIA, rpm=RPM)
    p, name, scale = body.parameters, body.name, body.scale
    pend = _Pendulum(p)
    # the built state (both rollers pressed in by the static deflection at 300 rpm, central pose),
    # link A turning: the penalty model's state with the pin at B closed, mapped to the event model
    rho = math.hypot(links[f"{name}.X"].q0 - pend.centres[0][0], links[f"{name}.Y"].q0 - pend.centres[0][1])
    assert 0.0 < rho - pend.lk < 1e-6
    b, phi_b, b_t, phi_b_t = group.close_loop(0.0, rho, rho, SWING_RATE)
    r = group.roller_radius
    start = group.penalty_to_events(name, {
        f"{name}.phiA": (0.0, SWING_RATE), f"{name}.rhoA": (rho, 0.0),
        f"{name}.rollerA": (0.0, -(rho + r) * SWING_RATE / r),
        f"{name}.body": (b, b_t), f"{name}.phiB": (phi_b, phi_b_t), f"{name}.rhoB": (rho, 0.0),
        f"{name}.rollerB": (0.0, -(rho + r) * phi_b_t / r)})
    for key, (q0, v0) in start.items():
        links[key].q0, links[key].v0 = q0, v0
    raw = solve(tree, end_time=END, step=H, solver="rk44")
    assert raw.ok, raw.message
    t, d = raw.time, raw.diagnostics
    w, u, du = raw.q_t[:, 0], raw.q[:, 1:6].T, raw.q_t[:, 1:6].T
    energy = _energy(pend, p, scale, w, u, du)
    power = np.zeros_like(t)
    c = HUNT_CROSSLEY.damping
    for j, (_, centre, velocity) in enumerate(pend.points(u, du)[:2]):
        tag = "AB"[j]
        outer, inner, outer_rate, phi = pend.edges(j, centre, velocity)
        cap, cap_rate = pend.caps(j, centre, velocity)
        # the edges act within the travel only (beyond an end the cap is the boundary)
        within = (phi >= pend.ends[j][0]) & (phi <= pend.ends[j][1])
        outer_on, inner_on = np.where(within, outer, -1.0), np.where(within, inner, -1.0)
        # the geometry here is the run's
        np.testing.assert_allclose(d[f"{name}.{tag}.penetration"], outer, rtol=0.0, atol=1e-13)
        np.testing.assert_allclose(d[f"{name}.{tag}.penetration_rate"], outer_rate, rtol=0.0, atol=1e-12)
        stored_cap = d[f"{name}.{tag}.cap_penetration"]
        np.testing.assert_allclose(np.where(cap > -1.0, stored_cap, cap), cap, rtol=0.0, atol=1e-13)
        np.testing.assert_allclose(d[f"{name}.{tag}.cap_force"], _choi(cap, cap_rate), rtol=1e-9, atol=1e-7)
        assert inner.max() < 0.0  # the inner edges never touched
        assert d[f"{name}.{tag}.cap_force"].max() > 100.0  # both rollers struck their caps
        lifted = d[f"{name}.{tag}.penetration"] <= 0.0
        assert 0.001 < lifted.mean() < 0.1  # pressed on the edge but for the impacts' lift-offs
        for pen, rate in ((outer_on, d[f"{name}.{tag}.penetration_rate"]), (cap, cap_rate)):
            contact = pen > 0.0
            assert (1.0 + (c / K) * rate[contact] > 0.0).all()  # the law never clamps: F = k d^m1 + c d' d^m1
            power += scale * np.where(contact, c * np.abs(rate) ** 2 * np.maximum(pen, 0.0) ** M1, 0.0)
        energy += scale * (_potential(outer_on) + _potential(inner_on) + _potential(cap))
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    work_2h = float(np.trapezoid(power[::2], t[::2])) if len(t) % 2 else float(np.trapezoid(power[:-1:2], t[:-1:2]))
    work_h = float(work[-1]) if len(t) % 2 else float(work[-2])
    quadrature = abs(work_h - work_2h) / 3.0
    balance = energy[-1] - energy[0] + work[-1]
    for key, value in (("energy_start_J", energy[0]), ("energy_change_J", energy[-1] - energy[0]),
                       ("damping_work_J", work[-1]), ("balance_J", balance), ("quadrature_estimate_J", quadrature)):
        record_property(key, value)
    assert work[-1] > 5e-3  # the impacts dissipated (~1.2e-2 J, mostly B's cap)
    assert quadrature < 1e-4 * work[-1]  # the quadrature's error estimate within the tolerance
    assert abs(balance) < 1e-4 * work[-1], (balance, work[-1])
