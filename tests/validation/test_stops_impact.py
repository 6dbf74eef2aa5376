"""End stops of point-mass and trapezoidal pendula through the engine, against independent
references.

* One strike of a pendulum on a held rotor (inertia 1e6 kg m^2 at rest, so the pendulum is
  the only thing that moves): restitution, peak force and contact duration against the
  one-degree-of-freedom impact (cpva_mbs.contact.impact.impact_response) of the effective
  mass the stop sees, I / r_c^2 (derived below), read from the stored signals by the
  contact-events analysis exactly as a roller's end-cap strike;
* the same strike at half the step: restitution and peak force move by < 1 %;
* energy bookkeeping on a free rotor without excitation or damping: the kinetic energy lost
  in a strike equals the work the contact law took, int F d' dt over the stored signals; with
  no damping in the law the energy is conserved;
* no turn over: a swing that turns a pendulum without stops over its pivot stays within the
  stops.

Effective mass: with the rotor held (theta' = 0) the kinetic energy is 1/2 I s'^2, I = m rho^2
for the point mass (s = phi) and C(beta) for the trapezoidal body (its kinetic energy's third
coefficient, tests/reference/four_bar.py). The striking point at r_c moves at d' = r_c s', and
the stop's force F gives the torque r_c F, so I s'' = -r_c F reads m_eff d'' = -F with
m_eff = I / r_c^2 (exact for the point mass; C(beta) grows by 0.6 % over the trapezoidal
strike's 5e-3 rad of penetration, which the test bounds).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.analysis.contact_events import contact_events_from_arrays
from cpva_mbs.contact import ContactParameters, impact_response
from cpva_mbs.run.assembly import build_tree
from tests.reference.four_bar import Pendulum as FourBarPendulum

pytestmark = pytest.mark.exudyn

MASS, PIVOT, LENGTH = 1.435, 0.03621, 0.03621  # kg, m, m: the paper's order-1 point mass
STOP_DEG = 30.0
SPEED = 1.0  # m/s at the contact point


def _pm_model(stops: dict | None, inertia: float = 1e6, count: int = 1):
    group = {"morphology": "point_mass", "count": count, "mass": MASS, "pivot_radius": PIVOT, "length": LENGTH}
    if stops is not None:
        group["stops"] = stops
    return cm.model_from_dict({"meta": {"title": "stop"}, "rotor": {"type": "rigid", "inertia": inertia,
                                                                    "speed_rpm": 875.0},
                               "absorbers": [group], "simulation": {"end_time": 1.0}})


def _run(model, start: dict[int, tuple[float, float]], end_time: float, step: float):
    """Solve ``model``'s tree with the rotor at rest and the coordinates ``start`` (index ->
    (q0, v0)); the raw solution."""
    from cpva_mbs.run.exudyn import solve

    tree = build_tree(model)
    tree.links[0].v0 = 0.0
    for index, (q0, v0) in start.items():
        tree.links[index].q0, tree.links[index].v0 = q0, v0
    raw = solve(tree, end_time=end_time, step=step, solver="rk67")
    assert raw.ok, raw.message
    return raw


def _strike(raw, name: str):
    """(impact, exit speed m/s, duration s) of the one strike of stop ``name``: the analysis's
    impact; the exit speed from the rate at the separation sample (free flight after it); the
    duration between the penetration's zero crossings, interpolated linearly (d ~ v t there)."""
    events = contact_events_from_arrays(raw.time, raw.diagnostics).rollers[name]
    assert events.impact_count == 1
    impact = events.impacts[0]
    t, d = raw.time, raw.diagnostics[f"{name}.cap_penetration"]
    k0 = int(np.searchsorted(t, impact.start_s))
    k1 = int(np.searchsorted(t, impact.end_s))
    t_in = t[k0 - 1] + (t[k0] - t[k0 - 1]) * (-d[k0 - 1]) / (d[k0] - d[k0 - 1])
    t_out = t[k1 - 1] + (t[k1] - t[k1 - 1]) * d[k1 - 1] / (d[k1 - 1] - d[k1])
    exit_speed = -float(raw.diagnostics[f"{name}.cap_penetration_rate"][k1])
    return impact, exit_speed, t_out - t_in


def _pm_strike(step_fraction: float = 1.0):
    model = _pm_model({"angles_deg": [-STOP_DEG, STOP_DEG]})
    group = model.absorbers[0]
    step = group.max_step(0.0) * step_fraction
    stop = math.radians(STOP_DEG)
    # start 2e-3 rad short of the stop at SPEED / r_c: the strike comes at ~7e-5 s
    raw = _run(model, {1: (stop - 2e-3, SPEED / LENGTH)}, 1.5e-3, step)
    return _strike(raw, "point_mass[0].0.stop")


def test_point_mass_strike_matches_the_impact_of_its_effective_mass():
    ref = impact_response(SPEED, MASS * LENGTH**2 / LENGTH**2, ContactParameters.paper())
    impact, exit_speed, duration = _pm_strike()
    # Free approach at constant rate: the stored rate before contact is the start's to ~1e-9.
    assert impact.velocity_m_s == pytest.approx(SPEED, rel=1e-6)
    # Restitution: the steel law keeps 1 - e = 1.8e-4. At the group's step (32 per contact
    # period) RK67 meets it within 5.6e-4 over the phases of the step grid against the strike
    # (measured; the law's d^1.08 is not twice differentiable at first contact, which costs
    # the step of the onset its order), 1e-3 allowed.
    assert exit_speed / SPEED == pytest.approx(ref.restitution, abs=1e-3)
    # Peak force: the analysis's parabola through the largest sample and its neighbours;
    # measured within 0.03 % over the step phases, 0.1 % allowed.
    assert impact.peak_force_n == pytest.approx(ref.peak_force, rel=1e-3)
    # Duration between the interpolated zero crossings (measured 1e-5), 1e-3 allowed.
    assert duration == pytest.approx(ref.duration, rel=1e-3)


def test_point_mass_strike_converges_with_the_step():
    coarse, e_coarse, _ = _pm_strike(1.0)
    fine, e_fine, _ = _pm_strike(0.5)
    # the requirement: < 1 % when the step is halved; measured 6e-4 and 3e-4
    assert e_coarse == pytest.approx(e_fine, rel=1e-2)
    assert coarse.peak_force_n == pytest.approx(fine.peak_force_n, rel=1e-2)
    assert abs(e_coarse / e_fine - 1.0) < 1e-3 and abs(coarse.peak_force_n / fine.peak_force_n - 1.0) < 1e-3


def _kinetic_energy(q, q_t, inertia: float) -> np.ndarray:
    """Kinetic energy (J) of the rigid rotor and one point-mass pendulum from docs/theory.md §2's
    Lagrangian: 1/2 J th'^2 + 1/2 m [r'^2 th'^2 + rho^2 (th' + ph')^2 + 2 r' rho th' (th' + ph') cos ph]."""
    th_t, ph, ph_t = q_t[:, 0], q[:, 1], q_t[:, 1]
    return 0.5 * inertia * th_t**2 + 0.5 * MASS * (PIVOT**2 * th_t**2 + LENGTH**2 * (th_t + ph_t) ** 2
                                                   + 2.0 * PIVOT * LENGTH * th_t * (th_t + ph_t) * np.cos(ph))


@pytest.mark.parametrize("law", [{"law": "elastomer", "stiffness": 2.0e6, "restitution": 0.5},
                                 {"damping": 0.0}])
def test_free_rotor_energy_lost_is_the_work_of_the_contact_law(law):
    inertia = 0.06  # kg m^2: the paper's rotor, free, no excitation, no bearing damping
    model = _pm_model({"angles_deg": [-STOP_DEG, STOP_DEG], **law}, inertia=inertia)
    step = model.absorbers[0].max_step(0.0) / 4  # fine samples for the quadrature of F d'
    stop = math.radians(STOP_DEG)
    raw = _run(model, {1: (stop - 2e-3, SPEED / LENGTH)}, 3e-3, step)
    name = "point_mass[0].0.stop"
    events = contact_events_from_arrays(raw.time, raw.diagnostics).rollers[name]
    assert events.impact_count == 1 and not events.impacts[0].clipped
    energy = _kinetic_energy(raw.q, raw.q_t, inertia)
    force = raw.diagnostics[f"{name}.cap_force"]
    rate = raw.diagnostics[f"{name}.cap_penetration_rate"]
    free = force == 0.0
    before, after = energy[free & (raw.time < events.impacts[0].start_s)], energy[free & (raw.time > events.impacts[0].end_s)]
    # out of contact the energy is constant (no potential at all): the integrator's drift
    assert np.ptp(before) < 1e-9 * before[0] and np.ptp(after) < 1e-9 * before[0]
    work = float(np.trapezoid(force * rate, raw.time))  # int F d' dt: the law's net work taken
    lost = before[-1] - after[0]
    if law.get("damping") == 0.0:
        # elastic stop: the energy is conserved through the strike, to the integrator's error
        # (measured 2.6e-5 of the energy at this step, 1.3e-4 at the group's: the onset's
        # kink, see test_point_mass_strike_matches_the_impact_of_its_effective_mass); the
        # quadrature of the elastic work in and out (each ~ the energy) to ~(pi/64)^2 / 12
        assert abs(lost) < 1e-4 * before[0]
        assert abs(work) < 1e-3 * before[0]
    else:
        # e = 0.5 at 1 m/s on the pendulum's own mass: 43 % of the energy (the rotor's recoil
        # keeps the rest of it in motion) dissipated; the trapezoidal rule on ~64 samples per
        # strike integrates the work to ~(pi/64)^2 / 12 ~ 2e-4 (measured 5e-4 of it)
        assert lost > 0.3 * before[0]
        assert work == pytest.approx(lost, rel=2e-3)


def test_stops_keep_a_pendulum_from_turning_over():
    fast = 20.0 * SPEED / LENGTH  # rad/s: on a held rotor nothing brings it back
    free = _run(_pm_model(None), {1: (0.0, fast)}, 0.05, 2.5e-5)
    assert free.q[:, 1].max() > 2.0 * math.pi  # without stops: round and round
    held = _run(_pm_model({"angles_deg": [-STOP_DEG, STOP_DEG]}), {1: (0.0, fast)}, 0.05, 2.5e-5)
    stops = _pm_model({"angles_deg": [-STOP_DEG, STOP_DEG]}).absorbers[0].stops
    assert np.abs(held.q[:, 1]).max() < stops.upper + stops.max_penetration / LENGTH
    # it rattles between the stops instead (20 m/s, 0.038 m of travel: one strike per ~2 ms)
    assert contact_events_from_arrays(held.time, held.diagnostics).rollers["point_mass[0].0.stop"].impact_count > 5


T_FIELDS = {"morphology": "trapezoidal", "chord_angle_deg": 40.0, "link_angle_deg": 10.0, "mass_offset": 0.02503,
            "link_length": 0.02541, "chord_distance": 0.07243, "mass": 1.435, "inertia": 8.7215e-05}
"""The paper's convergent order-1 T pendulum (models/cirelli_morphologies/t_conv_order1.toml)."""


def _t_reference(beta: float) -> float:
    """C(beta) of one T pendulum, kg m^2 (tests/reference/four_bar.py, independent)."""
    f = T_FIELDS
    p = FourBarPendulum.from_fields(math.radians(f["chord_angle_deg"]), math.radians(f["link_angle_deg"]),
                                    f["mass_offset"], f["link_length"], f["chord_distance"], f["mass"], f["inertia"])
    return float(p.coefficients(np.array(beta))[2])


@pytest.mark.parametrize("count, each, struck", [(2, False, 0), (8, True, 3)])
def test_trapezoidal_strike_matches_the_impact_of_its_effective_mass(count, each, struck):
    """The representative of two (the symbolic eliminated ODE: its force x 2 on an inertia x 2)
    and one of eight simulated each (the compiled eliminated ODE, Python-float kernels)."""
    model = cm.model_from_dict({"meta": {"title": "T stop"}, "rotor": {"type": "rigid", "inertia": 1e6,
                                                                       "speed_rpm": 875.0},
                                "absorbers": [{**T_FIELDS, "count": count, "simulate_each": each, "stops": {}}],
                                "simulation": {"end_time": 1.0}})
    group = model.absorbers[0]
    stops = group.stops
    radius = T_FIELDS["link_length"]
    assert stops.contact_radius == radius  # default: joint A on link A0A strikes
    assert stops.upper == pytest.approx(0.95 * group.swing_range()[1], rel=1e-15)
    tree = build_tree(model)
    index = next(i for i, link in enumerate(tree.links) if link.name == f"trapezoidal[0].{struck}")
    raw = _run(model, {index: (stops.upper - 2e-3, SPEED / radius)}, 1.5e-3, group.max_step(0.0))
    assert raw.info["formulation"] == "eliminated_ode"
    assert raw.info["right_hand_side"] == ("compiled" if each else "symbolic")
    impact, exit_speed, duration = _strike(raw, f"trapezoidal[0].{struck}.stop")
    # 1/2 C beta'^2 is conserved on the approach (the rotor held), where C varies over the
    # 2e-3 rad: the strike's speed follows from the reference's C; and is the reference's input
    # (at the last free sample, whose swing the analysis takes the rate of)
    beta0, last_free = stops.upper - 2e-3, raw.q[int(np.searchsorted(raw.time, impact.start_s)) - 1, index]
    assert impact.velocity_m_s == pytest.approx(SPEED * math.sqrt(_t_reference(beta0) / _t_reference(last_free)),
                                                rel=1e-6)
    ref = impact_response(impact.velocity_m_s, _t_reference(stops.upper) / radius**2, ContactParameters.paper())
    assert exit_speed / impact.velocity_m_s == pytest.approx(ref.restitution, abs=1e-3)
    assert impact.peak_force_n == pytest.approx(ref.peak_force, rel=1e-3)
    # C(beta) grows over the penetration (0.6 % here, from the reference): the mass the stop
    # sees grows with it and the strike lasts longer, by less than half that (duration ~ sqrt(m))
    growth = _t_reference(stops.upper + ref.max_penetration / radius) / _t_reference(stops.upper) - 1.0
    assert 0.0 < duration / ref.duration - 1.0 < 0.5 * growth + 1e-3


def test_a_stop_too_soft_fails_the_run_naming_it():
    """1 kN/m stops a 1.435 kg bob at 1 m/s only after v sqrt(m/k) = 38 mm of penetration:
    beyond max_penetration (0.1 r_c = 3.6 mm) the run fails from that sample."""
    from cpva_mbs.run.exudyn import solve

    model = _pm_model({"angles_deg": [-STOP_DEG, STOP_DEG], "law": "elastomer", "stiffness": 1e3, "restitution": 0.5})
    tree = build_tree(model)
    tree.links[0].v0 = 0.0
    tree.links[1].q0, tree.links[1].v0 = math.radians(STOP_DEG - 1.0), SPEED / LENGTH
    raw = solve(tree, end_time=0.05, step=1e-5, solver="rk67")
    assert not raw.ok
    assert raw.message.startswith("point_mass[0].0.stop: penetration ")
    assert "beyond max_penetration = 0.003621 m" in raw.message and "too soft to stop the pendulum" in raw.message
    depth = raw.diagnostics["point_mass[0].0.stop.cap_penetration"]
    assert depth.max() <= 0.1 * LENGTH < depth.max() + 1e-4  # cut at the first sample beyond it


@pytest.mark.parametrize("solver", ["rk44", "generalized_alpha"])
def test_point_mass_strike_on_the_other_solvers(solver):
    """Eight pendula (generalized-alpha splits the tree into symbolic parts), one struck, at
    the group's step: RK44 (measured: e 1.2e-3 high, peak 0.1 %) and generalized-alpha (its
    numerical damping: e 7e-4 low, peak 0.4 %) meet the reference within 2e-3 and 1 %."""
    from cpva_mbs.run.exudyn import solve

    model = _pm_model({"angles_deg": [-STOP_DEG, STOP_DEG]}, count=8)
    tree = build_tree(model)
    tree.links[0].v0 = 0.0
    tree.links[3].q0, tree.links[3].v0 = math.radians(STOP_DEG) - 2e-3, SPEED / LENGTH
    raw = solve(tree, end_time=1.5e-3, step=model.absorbers[0].max_step(0.0), solver=solver)
    assert raw.ok, raw.message
    impact, exit_speed, _ = _strike(raw, "point_mass[0].2.stop")
    ref = impact_response(SPEED, MASS, ContactParameters.paper())
    assert exit_speed / SPEED == pytest.approx(ref.restitution, abs=2e-3)
    assert impact.peak_force_n == pytest.approx(ref.peak_force, rel=1e-2)
    others = [k for k in raw.diagnostics if k.endswith(".stop.cap_force") and not k.startswith("point_mass[0].2.")]
    assert len(others) == 7 and not any(raw.diagnostics[k].any() for k in others)
