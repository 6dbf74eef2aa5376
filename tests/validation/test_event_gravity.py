"""Gravity on the contact-event roller pendula (contact_model = "events"), validated against
references written here from the geometry alone.

The pendulum is the paper's convergent CS design (models/contact_events/slip.toml) with a
friction coefficient of 5 (its rollers never slide: rolling, an ideal workless constraint) and,
for the conservation tests, an undamped contact law. References:

* energy: kinetic energy of the rotor, the body and both rollers (their absolute velocities
  ``R(theta + phi) (p' + w J p)`` and spins ``w + gamma'``, ``w + psi'``), the weight's potential
  ``-sum m g . R(theta + phi) p`` and the outer edges' elastic energy
  ``k delta^(m + 1) / (m + 1)`` (the Choi law without damping), all from the coordinates and
  the group's geometry, never from the kernel;
* small swing at rest: ``omega^2 = V''(beta*) / C(beta*)`` of the rolling model's own one-
  coordinate equation (``C`` of :meth:`RollerSlotGroup.rolling_inertia`, the weight's potential
  ``V(beta) = -g_p . S(beta)`` with ``S = m_G G + m_r (A + B)`` at the rigid four-bar pose of
  :func:`cpva_mbs.design.trapezoidal.pose`);
* statics: the swing ``beta*`` at which ``V'(beta) = 0``, a root of the same potential.

The carrier is "held" by an inertia of 1e6 kg m^2 at 1e-6 rpm (the model needs a positive
speed): its rate changes by ~1e-8 rad/s under the pendulum's torque. At rest the rollers start
pressed in by the weight's static deflection, so that the normal contact mode starts small and
never lifts a roller (a landing would zero the slip by an impulse, which is not conservative).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import cpva_mbs as cm
from cpva_mbs.design.trapezoidal import pose
from cpva_mbs.run.assembly import build_tree
from cpva_mbs.run.exudyn.run import solve

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODEL = Path(__file__).resolve().parents[2] / "models" / "contact_events" / "slip.toml"
G = 9.81  # m/s^2
AT_REST_RPM = 1e-6


def _model(*, speed_rpm=AT_REST_RPM, rotor_inertia=1e6, count=1, offset_deg=180.0, direction_deg=-90.0,
           contact_damping=0.0, swing=0.05):
    d = cm.load_model(MODEL).to_dict()
    d["rotor"].update(inertia=rotor_inertia, speed_rpm=speed_rpm)
    d["excitation"] = {"orders": [], "amplitudes": [], "phases": [], "ramp_time": 0.0}
    a = d["absorbers"][0]
    a.update(count=count, contact_model="events", initial_swing=swing, angle_offset_deg=offset_deg)
    a["contact"]["damping"] = contact_damping
    a["friction"].update(static=5.0, dynamic=5.0)
    d["gravity"] = {"acceleration": G, "direction_deg": direction_deg}
    return cm.model_from_dict(d)


def _geometry(group):
    geo = group.geometry
    a0 = np.array([-geo.half_chord, geo.chord_distance])
    b0 = np.array([geo.half_chord, geo.chord_distance])
    central = pose(geo, 0.0)
    return geo, a0, b0, central


def _pressed_by_weight(tree, group, load_factor=1.0):
    """Start each event pendulum with both rollers pressed in by the deflection under
    ``load_factor`` x its weight shared by its two outer contacts (the build presses them by
    the centrifugal load, ~0 at rest)."""
    geo, a0, _, central = _geometry(group)
    n_y = (central.A[1] - a0[1]) / geo.link_length
    force = load_factor * G * (geo.mass + 2 * group.roller_mass) / (2 * n_y)
    delta = (force / group.contact.stiffness) ** (1.0 / group.contact.exponent)
    links = {link.name: link for link in tree.links}
    for body in tree.event_bodies:
        for key, (q0, v0) in group.penalty_to_events(body.name, group.event_start(body.name, delta)).items():
            links[key].q0, links[key].v0 = q0, v0


def _points(group, q):
    """Roller A, roller B and G (samples x 2, pendulum frame) from the event coordinates
    (samples x 5): A = (X, Y), B and G on the body's arms of the central pose turned by gamma."""
    _, _, _, central = _geometry(group)
    a = q[:, 0:2]
    c, s = np.cos(q[:, 2]), np.sin(q[:, 2])

    def arm(v):
        return np.stack([c * v[0] - s * v[1], s * v[0] + c * v[1]], axis=1)

    return a, a + arm(central.B - central.A), a + arm(central.G - central.A)


def _energy(model, tree, raw, gravity=True):
    """Total energy (J) per sample: rotor and pendula kinetic, weight's potential, outer edges'
    elastic energy; and the largest inner-edge or cap engagement (m, must be <= 0)."""
    group = model.absorbers[0]
    geo, a0, b0, _ = _geometry(group)
    gvec = np.array(model.gravity.vector)
    theta, w = raw.q[:, 0], raw.q_t[:, 0]
    energy = 0.5 * model.rotor.inertia * w**2
    k, m = group.contact.stiffness, group.contact.exponent
    angles = group.with_every_pendulum().pendulum_angles()
    engaged = -np.inf
    for n, body in enumerate(tree.event_bodies):
        idx = list(body.coordinates)
        q, q_t = raw.q[:, idx], raw.q_t[:, idx]
        h = 1e-7
        pts = _points(group, q)
        ahead, behind = _points(group, q + h * q_t), _points(group, q - h * q_t)  # exact: linear in the rates
        absolute = theta + angles[n]
        for mass, p, pa, pb in zip((group.roller_mass, group.roller_mass, geo.mass), pts, ahead, behind):
            v = (pa - pb) / (2 * h) + w[:, None] * np.stack([-p[:, 1], p[:, 0]], axis=1)
            energy = energy + 0.5 * mass * np.sum(v * v, axis=1)
            ground = np.stack([np.cos(absolute) * p[:, 0] - np.sin(absolute) * p[:, 1],
                               np.sin(absolute) * p[:, 0] + np.cos(absolute) * p[:, 1]], axis=1)
            if gravity:
                energy = energy - mass * ground @ gvec
        energy = energy + 0.5 * geo.inertia * (w + q_t[:, 2]) ** 2
        energy = energy + 0.5 * group.roller_inertia * ((w + q_t[:, 3]) ** 2 + (w + q_t[:, 4]) ** 2)
        for centre, p in ((a0, pts[0]), (b0, pts[1])):
            delta = np.hypot(p[:, 0] - centre[0], p[:, 1] - centre[1]) - geo.link_length
            energy = energy + k * np.maximum(delta, 0.0) ** (m + 1) / (m + 1)
            engaged = max(engaged, float(np.max(-delta - group.slot_clearance)))  # the inner edge
        for tag in "AB":
            engaged = max(engaged, float(np.max(raw.diagnostics[f"{body.name}.{tag}.cap_penetration"])))
            assert np.all(raw.diagnostics[f"{body.name}.{tag}.mode"] == 0.0)  # rolling throughout
    return energy, engaged


def _swing(group, q):
    """Link A's angle from its central direction (rad): roller A's centre about its slot centre."""
    _, a0, _, central = _geometry(group)
    th = math.atan2(central.A[1] - a0[1], central.A[0] - a0[0])
    return np.arctan2(q[:, 1] - a0[1], q[:, 0] - a0[0]) - th


def _potential(group, g_pendulum, beta):
    """The weight's potential (J) of the rigid rolling pendulum at swing ``beta`` (rad)."""
    p = pose(group.geometry, beta, strict=False)
    moment = group.geometry.mass * p.G + group.roller_mass * (p.A + p.B)
    return -float(np.dot(g_pendulum, moment))


def _run(model, tree, end, output_step=2e-4, speed=1.0):
    """The run with RK44 at the group's event step at ``speed`` (rad/s; at rest that of
    1 rad/s: the step has a floor of the contact mode at 100 rpm's load)."""
    group = model.absorbers[0]
    raw = solve(tree, end_time=end, step=group.event_step(speed), solver="rk44", output_step=output_step)
    assert raw.ok, raw.message
    return raw


def test_energy_is_conserved_at_rest():
    """Carrier held, one pendulum hanging (pendulum frame +y down) released at 0.05 rad:
    kinetic + weight + elastic energy stays within 1e-5 of the swing's energy (measured 2.5e-7). RK44 at the
    event step (~1.6e-5 s) has a per-period error far below it; the rolling constraint's
    Baumgarte pull-back works only on the slip drift (~1e-12 m/s)."""
    model = _model()
    tree = build_tree(model)
    _pressed_by_weight(tree, model.absorbers[0])
    raw = _run(model, tree, 0.4)
    energy, engaged = _energy(model, tree, raw)
    swing = _swing(model.absorbers[0], raw.q[:, 1:6])
    assert np.ptp(swing) > 0.08  # it swings through its equilibrium
    scale = (model.absorbers[0].geometry.mass) * G * model.absorbers[0].geometry.link_length * 0.05**2 / 2
    assert engaged <= 0.0
    assert np.ptp(energy) < 1e-5 * scale, (np.ptp(energy), scale)


@pytest.mark.parametrize("count", [1, 2])
def test_energy_is_conserved_on_a_free_rotor_at_low_speed(count):
    """Free rotor (0.06 kg m^2) at 150 rpm with one pendulum at 60 deg (its weight's torque
    turns the rotor) or two at 60 and 240 deg (each swings its own way: the second one's
    angle matters). Gravity is ~0.4 x the centrifugal field there and drives the order-1
    pendula at resonance: in 0.04 s they swing ~0.25 rad, short of their slot ends. The total
    energy stays within 1e-6 of the weight's potential exchange (measured 4e-9 and 4e-8), which an error of a
    pendulum's angle or of the carrier's gravity torque would break at order one; RK44's
    error at ~1.6e-5 s steps is far below."""
    model = _model(speed_rpm=150.0, rotor_inertia=0.06, count=count, offset_deg=60.0, swing=0.0)
    tree = build_tree(model)
    raw = _run(model, tree, 0.04, speed=150.0 * math.pi / 30.0)
    energy, engaged = _energy(model, tree, raw)
    weightless, _ = _energy(model, tree, raw, gravity=False)
    exchange = np.ptp(energy - weightless)  # the weight's potential over the run
    assert engaged <= 0.0
    assert exchange > 5e-3
    assert np.ptp(raw.q_t[:, 0]) > (1e-2 if count == 1 else 0.0)  # one pendulum's weight turns the rotor
    assert np.ptp(energy) < 1e-6 * exchange, (np.ptp(energy), exchange)


def _equilibrium(group, g_pendulum):
    h = 1e-5

    def slope(beta):
        return (_potential(group, g_pendulum, beta + h) - _potential(group, g_pendulum, beta - h)) / (2 * h)

    return brentq(slope, -0.5, 0.5, xtol=1e-12)


def test_small_swing_period_at_rest_matches_the_rolling_linearisation():
    """Hanging pendulum at rest, released at 0.02 rad: the swing period equals
    2 pi / sqrt(V''/C) of the rolling model's linearisation to 5e-4 (measured 5e-5). Differences: the
    amplitude (a^2/16 ~ 3e-5), the contact compliance (penetration / l' ~ 1e-6) and the period
    read from zero crossings of 2e-4 s samples (linear interpolation, < 1e-4 of 0.32 s)."""
    model = _model(swing=0.02)
    group = model.absorbers[0]
    tree = build_tree(model)
    _pressed_by_weight(tree, group)
    raw = _run(model, tree, 0.7)
    g_p = np.array([0.0, G])  # the hanging pendulum's frame: +y along the field
    beta0 = _equilibrium(group, g_p)
    h = 1e-4
    v2 = (_potential(group, g_p, beta0 + h) - 2 * _potential(group, g_p, beta0)
          + _potential(group, g_p, beta0 - h)) / h**2
    c = group.rolling_inertia().values(beta0)[2]
    period = 2 * math.pi / math.sqrt(v2 / c)
    x = _swing(group, raw.q[:, 1:6]) - beta0
    i = np.flatnonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))  # upward crossings
    crossings = raw.time[i] - x[i] * (raw.time[i + 1] - raw.time[i]) / (x[i + 1] - x[i])
    assert len(crossings) >= 2
    measured = float(np.mean(np.diff(crossings)))
    assert measured == pytest.approx(period, rel=5e-4), (measured, period)
    assert 0.3 < period < 0.5  # l' = 25 mm: 2 pi sqrt(l'/g) = 0.32 s, slower with the rollers' spin


def test_released_off_centre_it_settles_at_the_gravity_equilibrium():
    """The pendulum frame tilted by 0.1 rad from the field (pendulum at 180 - 5.7 deg) with a
    viscous torque on the body's rotation (an external generalised force on gamma, which the
    event coordinates' equations take) and the damped contact law: released at -0.02 rad it
    settles where V'(beta) = 0 (beta* ~ 0.12 rad, inside the travel of +-0.3 rad) to 1e-4 rad
    (the contact's penetration under the weight, ~2e-8 m, moves the pose by ~1e-6 rad; the
    decay, ~4 1/s, leaves ~1e-5 rad after 1 s)."""
    tilt = 0.1
    model = _model(offset_deg=180.0 - math.degrees(tilt), swing=-0.02, contact_damping=1e9)
    group = model.absorbers[0]
    tree = build_tree(model)
    _pressed_by_weight(tree, group)
    gamma = tree.event_bodies[0].coordinates[2]
    tree.add_force(lambda xm, t, q, q_t: [(gamma, -0.15 * q_t[gamma])])  # N m s/rad
    raw = _run(model, tree, 1.0, output_step=1e-3)
    g_p = G * np.array([-math.sin(tilt), math.cos(tilt)])  # the field in the tilted pendulum frame
    beta_star = _equilibrium(group, g_p)
    swing = _swing(group, raw.q[:, 1:6])
    assert abs(beta_star) > 0.05  # the tilt moves the equilibrium off the central pose
    assert abs(swing[0] - beta_star) > 0.1  # released away from it
    assert swing[-1] == pytest.approx(beta_star, abs=1e-4)
    assert np.ptp(swing[-100:]) < 1e-4
    # at rest the stored contact forces carry the weight: normal forces from the penetrations,
    # the rolling rollers' friction recovered from the equations (gravity's share included);
    # residual accelerations ~1e-2 m/s^2 of 0.36 kg leave < 1e-2 N of the 3.6 N weight
    _, a0, b0, _ = _geometry(group)
    name = tree.event_bodies[0].name
    total = (group.geometry.mass + 2 * group.roller_mass) * g_p
    for tag, centre, p in zip("AB", (a0, b0), _points(group, raw.q[-1:, 1:6])):
        n = (p[0] - centre) / np.hypot(*(p[0] - centre))
        t = np.array([-n[1], n[0]])
        fn = raw.diagnostics[f"{name}.{tag}.normal_force"][-1]
        ft = raw.diagnostics[f"{name}.{tag}.tangential_force"][-1]
        total = total - fn * n + ft * t
    assert np.abs(total).max() < 1e-2, total
    # while it swings, a rolling roller's recovered friction (the constraint's force, with the
    # weight's and the damping torque's shares) is what spins it: I_r (w' + psi'') = r F_t
    for tag, k in zip("AB", (4, 5)):
        ft = raw.diagnostics[f"{name}.{tag}.tangential_force"][1:]  # (the first sample stores no accelerations)
        spin = group.roller_inertia * (raw.q_tt[1:, 0] + raw.q_tt[1:, k]) / group.roller_radius
        assert np.abs(ft).max() > 1e-4  # N
        np.testing.assert_allclose(ft, spin, rtol=0, atol=1e-3 * np.abs(ft).max())
