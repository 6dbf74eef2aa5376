"""The ideal-rolling roller-in-slot model against independent references: its free-vibration
order against the order of the independent kinematics (tests/reference/four_bar.py) and the
design function, energy conservation, its recovered contact forces against the
penalty-contact model, the hand-over to penalty contact, and slots tuned with rollers."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.design.roller_tuning import rolling_linear_order
from cpva_mbs.core.errors import SimulationError
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.components.rotors import RigidRotor
from tests.conftest import with_contact_model
from tests.reference.four_bar import Pendulum

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

RPM = 875.0
OMEGA = RPM * math.pi / 30
CASES = ("cs_conv_order1", "cs_conv_order2", "cs_dive_order1", "cs_dive_order2")


def _load(models_dir, name):
    return cm.load_model(models_dir / "cirelli_morphologies" / f"{name}.toml")


def _free(group, *, inertia=1e9, end=1.0, swing=1e-3, step=None):
    """One pendulum group on a rotor so heavy that its speed is constant, no excitation."""
    group = replace(group.with_contact_model("rolling"), initial_swing=swing)
    return Model(RigidRotor(inertia, RPM), Excitation(), (group,), SimulationSpec(end_time=end, step=step),
                 AnalysisSpec(steady_from=0.0), Meta(title="rolling test"))


def _reference_order(group) -> float:
    """Linear order of the complete CS pendulum (body, roller translation and spin) from the
    independent kinematics of tests/reference/four_bar.py (accurate to ~1e-10)."""
    g = group.geometry
    return Pendulum.from_fields(g.chord_angle, g.link_angle, g.mass_offset, g.link_length, g.chord_distance,
                                g.mass, g.inertia, group.roller_radius, group.roller_mass,
                                group.roller_inertia).linear_order()


def _order_from_zero_crossings(t, x):
    """Swing frequency / rotor frequency from linearly interpolated upward zero crossings."""
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    times = t[up] - x[up] * (t[up + 1] - t[up]) / (x[up + 1] - x[up])
    period = (times[-1] - times[0]) / (len(times) - 1)
    return 2.0 * math.pi / period / OMEGA


@pytest.mark.parametrize("name", CASES)
def test_free_vibration_order_is_the_design_order(models_dir, name):
    """At 1 mrad the amplitude correction to the order is ~(1e-3)^2/16 = 6e-8, and zero
    crossings over ~100 periods at RK67's default step locate the period to ~1e-8, so the
    simulated order must equal the independent linear order (reference, ~1e-10) within 1e-5
    (README); the design function's -A''(0)/(2C(0)) agrees with the reference to 1e-9."""
    (group,) = _load(models_dir, name).absorbers
    n = _reference_order(group)
    assert rolling_linear_order(group.geometry, group.roller_radius, group.roller_mass,
                                group.roller_inertia) == pytest.approx(n, abs=1e-9)
    end = 100 * 2 * math.pi / (n * OMEGA)
    run = cm.simulate(_free(group, end=end), progress=False)
    assert run.meta["formulation"] == "eliminated_ode" and run.meta["contact_models"] == ["rolling"]
    measured = _order_from_zero_crossings(run.time, run.swing[:, 0])
    assert measured == pytest.approx(n, abs=1e-5)


def test_energy_is_conserved_without_friction_and_damping(models_dir):
    """Free rotor (J = 0.06 kg m^2) and pendula, no torque: the kinetic energy
    1/2 J w^2 + count (1/2 A w^2 + B w b' + 1/2 C b'^2), with A, B, C of the independent
    kinematics (tests/reference/four_bar.py, exact loop closure, first differences ~1e-12; not
    the simulation's fit), is constant; RK67 at the default step keeps it to ~1e-10 over 2 s
    of 0.2 rad swings (bound 1e-7 allows the fit's 1e-10 relative error)."""
    (group,) = _load(models_dir, "cs_conv_order1").absorbers
    model = replace(_free(group, inertia=0.06, end=2.0, swing=0.2))
    run = cm.simulate(model, progress=False)
    w, b, b_t = run.q_t[:, 0], run.q[:, 1], run.q_t[:, 1]
    g = group.geometry
    a_, b_, c_ = Pendulum.from_fields(g.chord_angle, g.link_angle, g.mass_offset, g.link_length, g.chord_distance,
                                      g.mass, g.inertia, group.roller_radius, group.roller_mass,
                                      group.roller_inertia).coefficients(b)
    energy = 0.5 * 0.06 * w**2 + group.count * (0.5 * a_ * w**2 + b_ * w * b_t + 0.5 * c_ * b_t**2)
    assert np.ptp(b) > 0.3  # it really swings
    assert np.ptp(energy) / energy[0] < 1e-7


def test_recovered_normal_forces_match_the_penalty_model(models_dir):
    """The rolling model's normal forces come from Newton-Euler on the recorded motion; the
    penalty model's from the contact law on its penetration. On the paper's convergent
    order-1 case (8 s, window 6-8 s) their mean and amplitude agree within 1 % (measured
    0.01 % and 0.1 %), and the body's moment equation left over by the recovery is ~0."""
    model = _load(models_dir, "cs_conv_order1").with_end_time(8.0)
    rolling = cm.simulate(with_contact_model(model, "rolling"), progress=False)
    penalty = cm.simulate(with_contact_model(model, "penalty"), step=5e-4, progress=False)
    for run in (rolling, penalty):
        assert run.time[-1] == pytest.approx(8.0)
    for roller in "AB":
        key = f"roller_slot[0].0.{roller}.normal_force"
        fr = rolling.extra[key][rolling.time >= 6.0]
        fp = penalty.extra[key][penalty.time >= 6.0]
        assert fr.mean() == pytest.approx(fp.mean(), rel=0.01)
        assert np.ptp(fr) == pytest.approx(np.ptp(fp), rel=0.01)
        assert fr.min() > 0  # the rollers stay loaded
    residual = rolling.extra["roller_slot[0].0.moment_residual"]
    assert np.abs(residual).max() < 1e-6  # N m, against moments of ~1 N m
    from cpva_mbs.analysis.contact import contact_summary

    summary = contact_summary(rolling, model.excitation.ramp_time)
    assert summary["model_used"] == "rolling"
    for roller in summary["rollers"].values():
        assert 0 < roller["min_normal_force_n"] < roller["max_normal_force_n"]
        assert 0 < roller["max_friction_use"] < 0.01
        assert 0 < roller["max_slot_travel"] < 1


def _overloaded(models_dir):
    """The convergent order-1 pendulum at 100 rpm under 30 N m: its swing runs past the slot
    ends within 0.2 s, where ideal rolling cannot hold."""
    model = _load(models_dir, "cs_conv_order1")
    model = replace(model, rotor=replace(model.rotor, speed_rpm=100.0),
                    excitation=replace(model.excitation, amplitudes=(30.0,), ramp_time=0.05))
    return replace(model.with_end_time(0.3), analysis=replace(model.analysis, steady_from=0.1))


def test_auto_hands_over_mid_run_and_rolling_fails_clearly(models_dir, tmp_path):
    model = _overloaded(models_dir)
    with pytest.raises(SimulationError) as info:
        cm.simulate(with_contact_model(model, "rolling"), progress=False, failed_result_path=tmp_path / "f.npz")
    text = str(info.value)
    assert "roller_slot[0].0" in text and "roller A" in text and "slot end" in text and "t = " in text
    assert info.value.partial is not None and len(info.value.partial.time) > 2
    assert (tmp_path / "f.npz").exists()
    run = cm.simulate(model, progress=False)  # contact_model = "auto" (the default)
    assert run.meta["contact_models"][0].startswith("rolling+events")
    first = run.meta["handover"]
    assert first["condition"] == "slot_travel" and first["pendulum"] == "roller_slot[0].0"
    assert first["from"] == "rolling" and first["to"] == "events"
    # mid-run: the rolling model's samples up to the hand-over are kept, the penalty model
    # continues from the last of them (a rolling sample before the violation)
    rolling_only = info.value.partial
    assert first["time_s"] == pytest.approx(rolling_only.time[-1])
    before = run.time <= first["time_s"]
    swing = run.swing[:, 0] if run.swing.ndim == 2 else run.swing
    np.testing.assert_allclose(swing[before], rolling_only.swing.reshape(len(rolling_only.time), -1)[:, 0], atol=1e-12)
    segments = run.meta["segments"]
    assert segments[0]["models"] == {"roller_slot[0]": "rolling"} and segments[0]["end_s"] == first["time_s"]
    assert segments[1]["models"] == {"roller_slot[0]": "events"} and segments[1]["start_s"] == first["time_s"]
    assert run.time[-1] == pytest.approx(0.3)
    # the penalty rollers did hit the slot end caps
    cap = run.extra["roller_slot[0].0.A.cap_penetration"]
    assert cap.max() > 0


@pytest.mark.parametrize("name", ["cs_conv_order1_tuned", "cs_conv_order2_tuned", "cs_dive_order1_tuned",
                                  "cs_dive_order2_tuned"])
def test_tuned_group_swings_at_its_target_order(models_dir, name):
    """A slot sized with its rollers (all four rows; the orders12 files combine the same
    groups): the simulated free-vibration order (1 mrad, ~100 periods) is the target within
    0.05 % (README), and the independent order of the solved slot is the target to 1e-8
    (reference ~1e-10, solver 1e-9), so the swing is at the reference's order within the
    1e-5 of the test above."""
    (group,) = _load(models_dir, name).absorbers
    target = group.tuning_order
    n = _reference_order(group)
    assert n == pytest.approx(target, abs=1e-8)
    run = cm.simulate(_free(group, end=100 * 2 * math.pi / (target * OMEGA)), progress=False)
    measured = _order_from_zero_crossings(run.time, run.swing[:, 0])
    assert measured == pytest.approx(target, rel=5e-4)
    assert measured == pytest.approx(n, abs=1e-5)


@pytest.mark.parametrize("signal, value, words", [
    ("normal_force", -1.0, "lifts off"),
    ("friction_use", 1.5, "would slide"),
    ("slot_travel", 1.01, "reaches its slot end"),
])
def test_each_rolling_condition_names_roller_condition_and_time(models_dir, signal, value, words):
    """The rolling model's validity check on recovered signals: the first sample where a
    normal force is <= 0, a friction use >= 1 or the travel reaches a slot end stops rolling,
    and the message names pendulum, roller, condition and time."""
    from cpva_mbs.mechanics import TreeSystem
    from cpva_mbs.components.morphologies.roller_slot import _RollingContact

    (group,) = _load(models_dir, "cs_conv_order1").absorbers
    contact = _RollingContact(group.with_contact_model("rolling"), "roller_slot[0].0", 1, ((0, 1.0),))
    contact.register(TreeSystem())
    t = np.linspace(0.0, 1.0, 11)
    signals = {f"roller_slot[0].0.{r}.{k}": np.full(11, v) for r in "AB"
               for k, v in (("normal_force", 100.0), ("friction_use", 0.01), ("slot_travel", 0.3))}
    assert contact.check(t, signals) is None
    signals[f"roller_slot[0].0.B.{signal}"][7:] = value
    index, details = contact.check(t, signals)
    assert index == 7 and details["roller"] == "B" and details["condition"] == signal
    assert words in details["message"] and "roller B" in details["message"] and "t = 0.7 s" in details["message"]
