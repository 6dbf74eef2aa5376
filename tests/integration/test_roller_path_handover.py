"""The roller_path morphology's rolling model with recovered contact forces, and its hand-over to
the penalty model (contact_model = "auto"): the forces recovered by Newton-Euler from the
rolling motion (cpva_mbs.contact.rolling_path) against the penalty model's contact law, an
independent formulation (three coordinates per roller, Choi law on the penetration); the
static load in closed form; the state mappings rolling -> penalty -> rolling (identity, the pin
closed, checked by an independent forward kinematics of the built tree); and an "auto" run
driven into its slot ends that hands over mid-run."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.core.errors import SimulationError
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.components.rotors import RigidRotor
from cpva_mbs.core.xmath import PYMATH

RPM = 875.0
OMEGA = RPM * math.pi / 30
NAME = "roller_path[0].0"


def _model(models_dir, shape):
    return cm.load_model(models_dir / "robust_design" / f"rp_{shape}_order1.toml")


def _group(models_dir, shape):
    (group,) = _model(models_dir, shape).absorbers
    return group


def _with(model, contact_model, **fields):
    return replace(model, absorbers=tuple(replace(g.with_contact_model(contact_model), **fields) for g in model.absorbers))


def _rolling_tree(group):
    model = Model(RigidRotor(1e9, RPM), Excitation(), (group.with_contact_model("rolling"),),
                  SimulationSpec(end_time=0.1), AnalysisSpec(steady_from=0.0), Meta(title="roller_path handover test"))
    return build_tree(model)


# -- the recovered forces -------------------------------------------------------------------
@pytest.mark.parametrize("shape", ["circle", "tautochrone"])
def test_static_recovery_is_half_the_centrifugal_load_and_normals_are_the_edges(models_dir, shape):
    """At rest in the central pose at constant speed both normals are radial: each roller
    carries half the centrifugal load Omega^2 (m_G (R0 - d) + 2 m_r R0)/2 of the rigid
    pendulum, with no friction force (rounding: 1e-12). Swinging, the recovery's contact
    normal (the exact path's) is the penalty model's polar edge normal (e_rho - g e_phi)/N at
    the chain angle phi(s) over the whole travel, to the edge fit's accuracy: R(phi) is fitted to
    4e-11 m, its derivative R' (hence g = R'/R) only to ~1e-8 (measured 1.4e-8 on the
    tautochrone, asserted 1e-7; exact on the circle)."""
    group = _group(models_dir, shape)
    tree = _rolling_tree(group)
    (recover,) = tree.recoveries
    n = 5
    cols = [np.zeros(n) for _ in tree.links]
    cols_t = [np.zeros(n) for _ in tree.links]
    cols_tt = [np.zeros(n) for _ in tree.links]
    cols_t[0][:] = OMEGA
    out = recover(np.zeros(n), cols, cols_t, cols_tt)
    r0, d = group.vertex_radius_value, group.mass_offset
    closed = 0.5 * OMEGA ** 2 * (group.mass * (r0 - d) + 2.0 * group.roller_mass * r0)
    for roller in "AB":
        np.testing.assert_allclose(out[f"{NAME}.{roller}.normal_force"], closed, rtol=1e-12)
        np.testing.assert_allclose(out[f"{NAME}.{roller}.tangential_force"], 0.0, atol=1e-12)
        assert np.all(out[f"{NAME}.{roller}.contact_state"] == 0.0)
    np.testing.assert_allclose(out[f"{NAME}.tangential_residual"], 0.0, atol=1e-9)
    # the normals
    from cpva_mbs.components.morphologies.roller_path import _PathRollingContact

    penalty = group.with_contact_model("penalty")
    edge = penalty.polar_edge()
    s = np.linspace(-group.max_travel, group.max_travel, 61)
    phi, _, _ = penalty.path_angle(s)
    g = edge.ratio_at(phi)
    e_rho = np.stack([-np.sin(phi), np.cos(phi)], -1)
    e_phi = np.stack([-np.cos(phi), -np.sin(phi)], -1)
    polar = (e_rho - g[:, None] * e_phi) * edge.inverse_norm_at(phi)[:, None]
    kin = _PathRollingContact(group, NAME, 1, ((0, 1.0),)).kinematics(s)
    assert np.abs(kin.normal - polar).max() < (1e-7 if shape == "tautochrone" else 1e-12)


@pytest.fixture(scope="module", params=["circle", "tautochrone"])
def forced(request):
    """(shape, rolling run, penalty run) of the shipped file driven at 3 x its torque after a
    0.05 s ramp for 0.25 s (a 17 mm swing: 0.57 of the travel, where the tautochrone's normal
    turns by 0.4 rad), both from the central pose at rest, where the penalty model starts in
    its static equilibrium (no contact ringing); the rolling model at the penalty model's step,
    so that both share one time grid."""
    from pathlib import Path

    models_dir = Path(__file__).resolve().parents[2] / "models"
    model = _model(models_dir, request.param)
    exc = model.excitation
    model = replace(model, excitation=replace(exc, amplitudes=(3.0 * exc.amplitudes[0],), ramp_time=0.05))
    model = replace(model.with_end_time(0.25), analysis=replace(model.analysis, steady_from=0.0))
    penalty = cm.simulate(_with(model, "penalty"), progress=False)
    rolling = cm.simulate(_with(model, "rolling"), progress=False, step=penalty.meta["step"])
    return request.param, rolling, penalty


def test_recovered_forces_match_the_penalty_model(forced):
    """The rolling model's normal forces come from Newton-Euler on the recorded motion, the
    penalty model's from the contact law on its penetration. Over 0.1-0.25 s (two swing
    periods after the ramp) their mean and peak-to-peak agree within 1 % (the test_rolling
    bound for roller_slot; measured 1.2e-5 and 1.6e-4), and sample by sample within 1e-3 of
    the peak-to-peak (measured 2.4e-4 on the circle, 2.6e-4 on the tautochrone: the
    penalty's ~1 um compliance shifts the swing's phase, its generalized-alpha step adds its
    1e-6 period error). The tangential (friction) forces, ~0.3 N against ~100 N, agree within
    2 % of their range (measured 0.5-0.7 %: the stiction's creep dynamics), and the two
    rollers' loads differ by as much in both models (a split of ~0.35 N that the body's moment
    equation gives: within 5 % of it, measured 1.5-1.9 %). The equation of motion left over by
    the recovery is ~0 (1e-6 N against ~100 N; measured 9e-8 on the circle, 2e-10 on the
    tautochrone: the inertia fit)."""
    shape, rolling, penalty = forced
    assert len(rolling.time) == len(penalty.time) and rolling.time[-1] == pytest.approx(0.25)
    window = rolling.time >= 0.1
    assert np.abs(rolling.swing[window]).max() > 0.015, "it really swings (a 17 mm swing)"
    for roller in "AB":
        key = f"{NAME}.{roller}.normal_force"
        fr, fp = rolling.extra[key][window], penalty.extra[key][window]
        assert fr.mean() == pytest.approx(fp.mean(), rel=0.01), (shape, roller)
        assert np.ptp(fr) == pytest.approx(np.ptp(fp), rel=0.01), (shape, roller)
        assert np.abs(fr - fp).max() < 1e-3 * np.ptp(fp), (shape, roller, np.abs(fr - fp).max() / np.ptp(fp))
        assert fr.min() > 0.0
        key = f"{NAME}.{roller}.tangential_force"
        tr, tp = rolling.extra[key][window], penalty.extra[key][window]
        assert np.abs(tr - tp).max() < 0.02 * np.ptp(tp), (shape, roller, np.abs(tr - tp).max() / np.ptp(tp))
        use = rolling.extra[f"{NAME}.{roller}.friction_use"]
        assert 0.0 < use.max() < 0.05, use.max()
        travel = rolling.extra[f"{NAME}.{roller}.slot_travel"]
        np.testing.assert_allclose(travel, np.abs(rolling.swing[:, 0]) / 0.03, rtol=1e-12)
    split_r = rolling.extra[f"{NAME}.A.normal_force"][window] - rolling.extra[f"{NAME}.B.normal_force"][window]
    split_p = penalty.extra[f"{NAME}.A.normal_force"][window] - penalty.extra[f"{NAME}.B.normal_force"][window]
    assert np.abs(split_r).max() > 0.1  # N: the split is real (0.35 N) ...
    assert np.abs(split_r - split_p).max() < 0.05 * np.abs(split_p).max(), (shape, split_r, split_p)
    residual = rolling.extra[f"{NAME}.tangential_residual"][1:]  # the first sample has no acceleration
    assert np.abs(residual).max() < 1e-6, np.abs(residual).max()
    from cpva_mbs.analysis.contact import contact_summary

    summary = contact_summary(rolling, 0.05)
    assert summary["model_used"] == "rolling" and set(summary["rollers"]) == {f"{NAME}.A", f"{NAME}.B"}
    assert 0 < summary["max_slot_travel"] < 1


@pytest.mark.parametrize("signal, value, words", [
    ("normal_force", -1.0, "lifts off"),
    ("friction_use", 1.5, "would slide"),
])
def test_each_rolling_condition_names_roller_condition_and_time(models_dir, signal, value, words):
    """The rolling model's validity check on recovered signals, as roller_slot's: the first
    sample where a normal force is <= 0 or a friction use >= 1 stops rolling, the message names
    pendulum, roller, condition and time; the slot ends keep their message (both rollers)."""
    from cpva_mbs.components.morphologies.roller_path import _PathRollingContact

    group = _group(models_dir, "circle")
    contact = _PathRollingContact(group, NAME, 1, ((0, 1.0),))
    contact.register(TreeSystem())
    t = np.linspace(0.0, 1.0, 11)
    signals = {f"{NAME}.{r}.{k}": np.full(11, v) for r in "AB"
               for k, v in (("normal_force", 100.0), ("friction_use", 0.01), ("slot_travel", 0.3))}
    signals[f"{NAME}.slot_travel"] = np.full(11, 0.3)
    assert contact.check(t, signals) is None
    signals[f"{NAME}.B.{signal}"][7:] = value
    signals[f"{NAME}.slot_travel"][8:] = 1.01  # later: the lift-off or slide comes first
    index, details = contact.check(t, signals)
    assert index == 7 and details["roller"] == "B" and details["condition"] == signal
    assert words in details["message"] and "roller B" in details["message"] and "t = 0.7 s" in details["message"]
    signals[f"{NAME}.slot_travel"][6:] = 1.01
    index, details = contact.check(t, signals)
    assert index == 6 and details["roller"] == "both" and details["condition"] == "slot_travel"
    assert "reach their slot ends" in details["message"] and "t = 0.6 s" in details["message"]


# -- the state mappings --------------------------------------------------------------------
def _frames(tree, q):
    """Independent forward kinematics of ``tree`` at coordinates ``q``: each link's frame
    ``(origin, rotation)`` in the ground frame (joint at the parent's ``joint_position``, turned
    by ``joint_rotation``, then the joint's own motion)."""
    frames = []
    for i, link in enumerate(tree.links):
        if link.parent < 0:
            origin, angle = np.zeros(2), 0.0
        else:
            origin, angle = frames[link.parent]
        c, s = math.cos(angle), math.sin(angle)
        origin = origin + np.array([c * link.joint_position[0] - s * link.joint_position[1],
                                    s * link.joint_position[0] + c * link.joint_position[1]])
        angle = angle + link.joint_rotation
        if link.joint == "revolute_z":
            angle = angle + q[i]
        elif link.joint == "prismatic_x":
            origin = origin + q[i] * np.array([math.cos(angle), math.sin(angle)])
        else:
            origin = origin + q[i] * np.array([-math.sin(angle), math.cos(angle)])
        frames.append((origin, angle))
    return frames


def _pin_gap(tree, q):
    """Ground-frame vector from roller B's centre to the body's pin point (m)."""
    (pin,) = tree.pins
    frames = _frames(tree, q)
    (oa, aa), (ob, ab) = frames[pin.link_a], frames[pin.link_b]

    def point(origin, angle, p):
        c, s = math.cos(angle), math.sin(angle)
        return origin + np.array([c * p[0] - s * p[1], s * p[0] + c * p[1]])

    return point(oa, aa, pin.point_a) - point(ob, ab, pin.point_b)


@pytest.mark.parametrize("shape", ["circle", "tautochrone"])
def test_rolling_penalty_rolling_is_the_identity_and_closes_the_pin(models_dir, shape):
    """to_penalty_state then to_rolling_state gives back the arc length, its rate and each
    roller's slip coordinate to rounding (1e-12; measured < 1e-16), over the travel and with
    unequal roller loads (so that the pin must be closed, not just translated). The penalty
    state closes the pin exactly: an independent forward kinematics of the built penalty tree
    puts the body's pin point on roller B's centre within 1e-12 m (the Newton's residual,
    ~1e-17; measured 3e-17), and moving along the mapped rates keeps it there (central
    difference of the gap over +-1e-6 s, asserted 1e-8 m/s against ~1 m/s: its O(eps^2) error
    and rounding, measured 1.4e-11). The penalty model's own contact kernels then read back the forces the
    state was built for (normal 1e-9 relative, tangential 1e-9 N), zero slip and penetration
    rate, and its hand-back test (rolling_margin) holds; expand_rolling maps the same sample
    to the same state."""
    group = _group(models_dir, shape).with_contact_model("penalty")
    model = Model(RigidRotor(1e9, RPM), Excitation(), (group,), SimulationSpec(end_time=0.1),
                  AnalysisSpec(steady_from=0.0), Meta(title="roller_path handover test"))
    tree = build_tree(model)
    index = {link.name: i for i, link in enumerate(tree.links)}
    kernels = tree.handback[NAME]
    assert len(kernels) == 2
    cases = [(-0.027, 0.9, 130.0, 95.0, 0.3), (-0.012, -1.3, 110.0, 111.0, -0.1), (0.0, 0.4, 123.0, 124.0, 0.0),
             (0.0173, -0.83, 140.0, 90.0, 0.2), (0.026, 1.7, 60.0, 75.0, -0.25), (0.029, 0.2, 100.0, 100.0, 0.0)]
    for s, s_t, fa, fb, ft in cases:
        signals = {f"{NAME}.A.normal_force": fa, f"{NAME}.B.normal_force": fb,
                   f"{NAME}.A.tangential_force": ft, f"{NAME}.B.tangential_force": ft}
        memo = {f"{NAME}.A.sigma": 0.0123, f"{NAME}.B.sigma": -0.004}
        links, states = group.to_penalty_state(NAME, s, s_t, signals, memo)
        assert set(links) == {f"{NAME}.{k}" for k in ("phiA", "rhoA", "rollerA", "body", "phiB", "rhoB", "rollerB")}
        assert set(states) == {f"{NAME}.A.stiction_anchor", f"{NAME}.B.stiction_anchor"}
        back, new_memo = group.to_rolling_state(NAME, links, states)
        assert abs(back[NAME][0] - s) < 1e-12 and abs(back[NAME][1] - s_t) < 1e-12 * max(1.0, abs(s_t))
        for key, value in memo.items():
            assert abs(new_memo[key] - value) < 1e-12, key
        # the state in the tree
        q = [link.q0 for link in tree.links]
        v = [link.v0 for link in tree.links]
        for key, (value, rate) in links.items():
            q[index[key]], v[index[key]] = value, rate
        q[0], v[0] = 0.3, OMEGA  # any rotor angle
        assert np.linalg.norm(_pin_gap(tree, q)) < 1e-12, (s, np.linalg.norm(_pin_gap(tree, q)))
        eps = 1e-6
        ahead = [x + eps * y for x, y in zip(q, v)]
        behind = [x - eps * y for x, y in zip(q, v)]
        gap_rate = (_pin_gap(tree, ahead) - _pin_gap(tree, behind)) / (2 * eps)
        assert np.linalg.norm(gap_rate) < 1e-8, (s, gap_rate)
        for state in tree.states:
            state.current = states[state.name]
        for roller, fn in (("A", fa), ("B", fb)):
            key = f"{NAME}.{roller}"
            value = {k: tree.diagnostics[f"{key}.{k}"](PYMATH, 0.0, q, v) for k in
                     ("normal_force", "tangential_force", "slip_velocity", "penetration_rate", "cap_penetration")}
            assert value["normal_force"] == pytest.approx(fn, rel=1e-9), (s, roller, value)
            assert value["tangential_force"] == pytest.approx(ft, abs=1e-9), (s, roller, value)
            assert abs(value["slip_velocity"]) < 1e-12 and abs(value["penetration_rate"]) < 1e-12, value
            assert value["cap_penetration"] < 0.0
        # clear of the caps within HANDBACK_TRAVEL (0.95 of the way): rolling would hold again
        ok = abs(s) < group.HANDBACK_TRAVEL * group.max_travel - 1e-4
        assert all((k(PYMATH, 0.0, q, v) > 0.0) == ok for k in kernels), (s, [k(PYMATH, 0.0, q, v) for k in kernels])
        # the same sample expanded
        arrays = {k: np.array([x]) for k, x in signals.items()}
        expanded, anchors = group.expand_rolling(NAME, np.array([s]), np.array([s_t]), np.array([0.0]), arrays, memo)
        for key, (value, rate) in links.items():
            assert abs(expanded[key][0][0] - value) < 1e-12 and abs(expanded[key][1][0] - rate) < 1e-9, key
        for key, value in states.items():
            assert abs(anchors[key][0] - value) < 1e-15, key
    # a roller lifted off its edge (rho below R): rolling would not hold
    q[index[f"{NAME}.rhoA"]] -= 1e-5
    assert kernels[0](PYMATH, 0.0, q, v) < 0.0


# -- the hand-over ---------------------------------------------------------------------------
def _overloaded(models_dir, shape):
    """The shipped order-1 pendulum at 100 rpm under 30 N m (ramp 0.05 s): its swing reaches
    the slot ends at ~0.09 s, where ideal rolling cannot hold; the run ends 0.1 s (~14 ms of
    penalty contact, ~3 s of wall time at its ~2e-5 s step)."""
    model = _model(models_dir, shape)
    model = replace(model, rotor=replace(model.rotor, speed_rpm=100.0),
                    excitation=replace(model.excitation, amplitudes=(30.0,), ramp_time=0.05))
    return replace(model.with_end_time(0.1), analysis=replace(model.analysis, steady_from=0.0))


@pytest.mark.parametrize("shape", ["circle", "tautochrone"])
def test_auto_hands_over_mid_run_at_the_slot_end(models_dir, shape, tmp_path):
    """Rolling alone fails at the slot end (condition "slot_travel"); "auto" hands over to the
    penalty model at the last rolling sample before it and runs to the end without error. Up
    to the hand-over the result is the rolling run's: on the circle its swing channel (rho0
    phi_A, exact there) to rounding (1e-12 m), on the tautochrone the exact arc length
    S(phi_A) (the penalty layout's diagnostic; the edge fit's 1e-10 m, asserted 1e-9) and the
    recovered normal forces (the penalty law at their deflections, read back as rho - R(phi):
    ~0.04 m numbers resolving deflections down to ~1e-8 m at 100 rpm, ~1e-9 relative; asserted
    1e-7). The
    penalty model continues smoothly (its first samples' normal forces within 1 % of the
    last rolling one's, measured 0.2 %: the state carries the recovered forces) and its
    rollers then hit the end caps."""
    step = 2e-3  # s: the rolling model's samples near the slot end (the default 0.025 s at 100 rpm)
    model = _overloaded(models_dir, shape)
    with pytest.raises(SimulationError) as info:
        cm.simulate(_with(model, "rolling"), progress=False, step=step)
    assert info.value.violation["condition"] == "slot_travel"
    rolling_only = info.value.partial
    run = cm.simulate(_with(model, "auto", event_model="penalty"), progress=False, step=step)
    assert run.meta["contact_models"] == ["rolling+penalty"]
    first = run.meta["handovers"][0]
    assert first["condition"] == "slot_travel" and first["pendulum"] == NAME
    assert first["from"] == "rolling" and first["to"] == "penalty"
    assert first["time_s"] == pytest.approx(rolling_only.time[-1])
    assert 0.05 < first["time_s"] < 0.099, first  # mid-run
    assert run.time[-1] == pytest.approx(0.1)
    segments = run.meta["segments"]
    assert segments[0]["models"] == {"roller_path[0]": "rolling"} and segments[0]["end_s"] == first["time_s"]
    assert segments[1]["models"] == {"roller_path[0]": "penalty"} and segments[1]["start_s"] == first["time_s"]
    before = run.time <= first["time_s"] + 1e-12
    assert before.sum() == len(rolling_only.time)
    reference = rolling_only.swing[:, 0]
    if shape == "circle":
        np.testing.assert_allclose(run.swing[before, 0], reference, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.extra[f"{NAME}.arc_length"][before], reference, rtol=0, atol=1e-9)
    for roller in "AB":
        key = f"{NAME}.{roller}.normal_force"
        np.testing.assert_allclose(run.extra[key][before], rolling_only.extra[key], rtol=1e-7)
        i = int(before.sum())
        after = run.extra[key][i:i + 5]
        assert np.abs(after / rolling_only.extra[key][-1] - 1.0).max() < 0.01, (roller, after)
    assert run.extra[f"{NAME}.A.cap_penetration"].max() > 0.0, "the penalty rollers reach the end caps"


def test_penalty_hands_back_to_rolling_once_rolling_holds(models_dir, monkeypatch):
    """A hand-over forced at 0.1 s on a clean rolling state (the rolling check patched to report
    a slide once): the penalty model starts rolling, every roller meets its rolling conditions
    at once, so after the 5 ms dwell the group hands back (to_rolling_state) and rolling runs to
    the end. The swing then follows the plain rolling run's within 2e-5 m of a 15.6 mm swing
    (the 5 ms of ~1 um compliance: measured 5.9e-6 m with the anchors' values)."""
    from cpva_mbs.components.morphologies import roller_path

    model = _model(models_dir, "tautochrone")
    exc = model.excitation
    model = replace(model, excitation=replace(exc, amplitudes=(3.0 * exc.amplitudes[0],), ramp_time=0.05))
    model = replace(model.with_end_time(0.2), analysis=replace(model.analysis, steady_from=0.0))
    plain = cm.simulate(model, progress=False, step=1e-3)
    check, fired = roller_path._PathRollingContact.check, []

    def forced(self, t, signals):
        found = check(self, t, signals)
        i = int(np.searchsorted(t, 0.1 - 1e-9))
        if found is None and not fired and i < len(t):
            fired.append(float(t[i]))
            return (i, {"kind": "rolling", "pendulum": self.name, "roller": "A", "condition": "friction_use",
                        "message": f"{self.name}: roller A forced hand-over at t = {t[i]:.6g} s"})
        return found

    monkeypatch.setattr(roller_path._PathRollingContact, "check", forced)
    run = cm.simulate(_with(model, "auto", event_model="penalty"), progress=False, step=1e-3)
    moves = [(h["from"], h["to"]) for h in run.meta["handovers"]]
    assert moves[:2] == [("rolling", "penalty"), ("penalty", "rolling")], run.meta["handovers"]
    back = run.meta["handovers"][1]["time_s"]
    assert 0.104 - 1e-9 <= back < 0.11, back
    assert run.time[-1] == pytest.approx(0.2, abs=2e-3)
    swing = np.interp(plain.time, run.time, run.extra[f"{NAME}.arc_length"])
    assert np.abs(swing - plain.swing[:, 0]).max() < 2e-5
