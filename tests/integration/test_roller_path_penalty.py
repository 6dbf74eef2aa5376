"""The roller_path morphology's penalty-contact model (polar roller chains on the Denman slot
edges, cpva_mbs.contact.curved_slot) against its rolling model, an independent formulation
(one coordinate, fitted inertia functions A, B, C of the arc length): a free swing at 2/3 of
the travel on the tautochrone and on the circle, and the static normal force per roller at
constant speed against the closed-form centrifugal load."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError, SimulationError
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.modelfile import model_from_dict
from cpva_mbs.components.rotors import RigidRotor

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

RPM = 875.0
OMEGA = RPM * math.pi / 30
SWING = 0.02    # m of arc, 2/3 of the 30 mm travel: the tautochrone's shape matters there
END = 0.15      # s, ~2.2 swing periods at order 1 (two upward zero crossings)


def _load(models_dir, shape):
    (group,) = cm.load_model(models_dir / "robust_design" / f"rp_{shape}_order1.toml").absorbers
    return group


def _free(group, swing, end):
    """One group on a rotor so heavy that its speed is constant, no excitation."""
    return Model(RigidRotor(1e9, RPM), Excitation(), (replace(group, initial_swing=swing),),
                 SimulationSpec(end_time=end), AnalysisSpec(steady_from=0.0), Meta(title="roller_path penalty test"))


def _up_crossings(t, x):
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    return t[up] - x[up] * (t[up + 1] - t[up]) / (x[up + 1] - x[up])


@pytest.fixture(params=["tautochrone", "circle"])
def swings(request, models_dir):
    """(shape, rolling run, penalty run) of the free swing; the rolling model on RK67 at the
    penalty model's step so that both share one time grid."""
    group = _load(models_dir, request.param)
    penalty = cm.simulate(_free(group.with_contact_model("penalty"), SWING, END), progress=False)
    rolling = cm.simulate(_free(group, SWING, END), progress=False, step=penalty.meta["step"])
    return request.param, rolling, penalty


def test_penalty_swing_matches_the_rolling_model(swings):
    """The penalty model's exact arc length S(phi_A) follows the rolling model's swing within
    1.5e-3 of the amplitude over ~2 periods, and its period is within 1e-4 of the rolling
    one's. The difference is the contact compliance (~1.2 um, the rollers pressed outward):
    an outward offset delta of the path changes n^2 = (M/C)(R_eff/rho0 - 1) by
    ~ -delta (R_eff - rho0)/rho0^2 ~ -3e-5, i.e. the period by ~+1.5e-5; measured +3.2e-5
    on both shapes (tenfold stiffness: +3.3e-6, so it is the compliance, not the kinematics),
    which over 2 periods shifts the phase by ~4e-4 rad (measured max difference 4.1e-4 of the
    amplitude on the tautochrone, 3.6e-4 on the circle; 1.1e-3 of the swing after a 1 s forced
    run of the shipped file). Generalized-alpha's period error at the chosen step is the 1e-6
    budget, negligible."""
    shape, rolling, penalty = swings
    label = "roller_path[0].0"
    s_pen = np.asarray(penalty.extra[f"{label}.arc_length"])
    s_roll = rolling.swing[:, 0]
    assert len(s_pen) == len(s_roll), (len(s_pen), len(s_roll))
    diff = np.abs(s_pen - s_roll).max() / SWING
    assert diff < 1.5e-3, f"{shape}: max |S_penalty - s_rolling| = {diff:.3g} of the amplitude"
    t_pen, t_roll = _up_crossings(penalty.time, s_pen), _up_crossings(rolling.time, s_roll)
    assert len(t_pen) == len(t_roll) >= 2, (t_pen, t_roll)
    period_pen, period_roll = np.diff(t_pen).mean(), np.diff(t_roll).mean()
    assert abs(period_pen / period_roll - 1.0) < 1e-4, f"{shape}: periods {period_pen} vs {period_roll} s"
    # the swing channel is the linearised arc length rho0 phi_A: S - rho0 phi = O(phi^5),
    # ~3e-4 of the amplitude here on the tautochrone, exact on the circle
    lin = np.abs(penalty.swing[:, 0] - s_pen).max() / SWING
    assert lin < (1e-3 if shape == "tautochrone" else 1e-12), f"{shape}: linearised swing off by {lin:.3g}"
    # the rollers roll: the outer contacts stick, the slip stays far below the friction law's
    # transition velocity (0.01 m/s) and both rollers carry the same load (translation)
    for roller in "AB":
        key = f"{label}.{roller}"
        assert np.all(np.asarray(penalty.extra[f"{key}.stick"]) == 1.0), f"{shape}: roller {roller} slid"
        slip = np.abs(np.asarray(penalty.extra[f"{key}.slip_velocity"])).max()
        assert slip < 1e-3, f"{shape}: roller {roller} slip {slip:.3g} m/s"
    fa, fb = (np.asarray(penalty.extra[f"{label}.{r}.normal_force"]) for r in "AB")
    assert np.abs(fa - fb).max() < 1e-4 * fa.max(), f"{shape}: roller loads differ by {np.abs(fa - fb).max():.3g} N"


def test_static_normal_force_is_half_the_centrifugal_load(models_dir):
    """At rest in the central pose at 875 rpm, each roller's normal force equals half the
    centrifugal load of body and rollers, Omega^2 (m_G (R0 + delta - d) + 2 m_r (R0 + delta))/2
    (both contact normals radial; delta the static penetration, delta/R0 ~ 1e-5): the model
    starts in that equilibrium, so the force stays at it to the contact's rounding (1e-7;
    measured 3e-10), and the penetration is the contact law's at that force."""
    group = _load(models_dir, "tautochrone").with_contact_model("penalty")
    run = cm.simulate(_free(group, 0.0, 0.02), progress=False)
    r0 = group.vertex_radius_value
    delta, force = group.static_loads(OMEGA)
    closed = 0.5 * OMEGA ** 2 * (group.mass * (r0 + delta - group.mass_offset) + 2 * group.roller_mass * (r0 + delta))
    assert force == pytest.approx(closed, rel=1e-12), (force, closed)
    assert force == pytest.approx(123.18, rel=1e-4), force  # 0.5 x 91.6^2 x (0.35875 + 0.00642) x 0.0804
    for roller in "AB":
        key = f"roller_path[0].0.{roller}"
        fn = np.asarray(run.extra[f"{key}.normal_force"])
        assert np.abs(fn / force - 1.0).max() < 1e-7, f"roller {roller}: {fn.min()}..{fn.max()} N vs {force} N"
        pen = np.asarray(run.extra[f"{key}.penetration"])
        c = group.contact
        assert np.abs(pen / (force / c.stiffness) ** (1 / c.exponent) - 1.0).max() < 1e-7, roller
    assert np.abs(run.swing).max() < 1e-9, "the central pose is an equilibrium"


def test_soft_contact_fails_on_max_penetration(models_dir):
    """A contact 1e4 times softer presses the rollers ~5 mm into the edge, beyond
    max_penetration = 0.1 mm: the run fails and says so."""
    group = _load(models_dir, "circle").with_contact_model("penalty")
    soft = replace(group, contact=replace(group.contact, stiffness=group.contact.stiffness * 1e-4))
    with pytest.raises(SimulationError, match="max_penetration"):
        cm.simulate(_free(soft, 0.0, 0.005), progress=False)


def test_model_file_contact_tables_and_auto(models_dir):
    """The roller_slot vocabulary: contact_model, slot_clearance, max_penetration and the
    [absorbers.contact]/[absorbers.friction] sub-tables read, round-trip, and are checked
    (ModelError naming the field); "auto" runs rolling first, then penalty; the penalty model
    prefers generalized-alpha and limits the step to the period-error budget
    (1.012 (n Omega h)^2/12 = 1e-6 for a design tuned to its order)."""
    group = _load(models_dir, "tautochrone")
    table = dict(group.to_dict(), contact_model="penalty", slot_clearance=3e-5, max_penetration=2e-4,
                 contact={"stiffness": 5e8, "exponent": 1.1}, friction={"static": 0.25})
    data = {"rotor": {"type": "rigid", "inertia": 0.06, "speed_rpm": RPM}, "absorbers": [table]}
    (read,) = model_from_dict(data).absorbers
    assert (read.contact_model, read.slot_clearance, read.max_penetration) == ("penalty", 3e-5, 2e-4), read
    assert (read.contact.stiffness, read.contact.exponent, read.friction.static) == (5e8, 1.1, 0.25), read
    assert read.friction.dynamic == group.friction.dynamic, "unset friction keys keep the paper's defaults"
    (back,) = model_from_dict(dict(data, absorbers=[read.to_dict()])).absorbers
    assert back == read, "round trip"
    for change, field in (({"slot_clearance": 0.006}, "slot_clearance"),
                          ({"contact_model": "sliding"}, "contact_model"),
                          ({"contact": {"stiffness": -1.0}}, "stiffness"), ({"friction": {"oops": 1}}, "oops"),
                          ({"roller_mass": 0.0}, "roller_mass")):  # the penalty model's rollers are bodies
        with pytest.raises(ModelError) as err:
            model_from_dict(dict(data, absorbers=[dict(table, **change)]))
        assert field in str(err.value), str(err.value)
    auto = group.with_contact_model("auto")
    assert [g.contact_model for g in auto.attempts()] == ["rolling", "penalty"], auto.attempts()
    penalty = group.with_contact_model("penalty")
    assert penalty.preferred_solver == "generalized_alpha" and group.preferred_solver is None, "solvers"
    h = penalty.max_step(OMEGA, (1.0,))
    n = penalty.highest_frequency_order()
    # the documented step rule, inverted here: generalized-alpha's period error 1.012 (n Omega h)^2/12
    # equals the budget, which for this exactly tuned tautochrone is the floor NUMERICAL_DETUNING_MIN
    assert 1.012 * (n * OMEGA * h) ** 2 / 12 == pytest.approx(1e-6, rel=1e-12), (h, n)
    assert group.max_step(OMEGA, (1.0,)) is None, "the rolling model has no step limit of its own"
