"""The contact-event model (``contact_model = "events"``, and ``"auto"`` handing over to it)
against the models it stands between: the rolling model where the rollers roll, and the
penalty model (the reference, ``event_model = "penalty"``) through slip, lift-off and
end-cap impacts, on short runs of the scenario files in models/contact_events."""
from __future__ import annotations

import dataclasses
from dataclasses import replace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.analysis.contact_events import contact_events

pytestmark = pytest.mark.exudyn

NAME = "roller_slot[0].0"


def _groups(model, **fields):
    return replace(model, absorbers=tuple(dataclasses.replace(g, **fields) for g in model.absorbers))


def _scenario(models_dir, name, end_time):
    model = cm.load_model(models_dir / "contact_events" / f"{name}.toml").with_end_time(end_time)
    return replace(model, analysis=replace(model.analysis, steady_from=0.5 * end_time))


def test_events_equal_rolling_where_the_rollers_roll(models_dir):
    """The paper's CONV-CS order-1 case (no contact event: the rollers roll throughout), 1 s
    with a 0.2 s ramp: the event model gives the rolling model's %Att within 0.05 points
    (measured 0.004; what is left is the contact's compliance, ~1 um under 114 N, and the
    normal mode's ringing from the start) and its swing within 1 % of the amplitude
    (measured 0.27 %); the normal forces' means within 0.2 % (measured 0.05 %)."""
    model = cm.load_model(models_dir / "cirelli_morphologies" / "cs_conv_order1.toml")
    model = replace(model.with_end_time(1.0), excitation=replace(model.excitation, ramp_time=0.2),
                    analysis=replace(model.analysis, steady_from=0.5))
    events = cm.simulate(_groups(model, contact_model="events"), progress=False)
    rolling = cm.simulate(_groups(model, contact_model="rolling"), progress=False)
    assert events.meta["contact_models"] == ["events"]
    base = cm.simulate_baseline(model, cache=False)
    assert cm.attenuation(events, base).percent == pytest.approx(cm.attenuation(rolling, base).percent, abs=0.05)
    swing = np.interp(rolling.time, events.time, events.swing[:, 0])
    amplitude = np.abs(rolling.swing[:, 0]).max()
    assert np.abs(swing - rolling.swing[:, 0]).max() < 0.01 * amplitude
    for roller in "AB":
        key = f"{NAME}.{roller}.normal_force"
        steady_e, steady_r = events.extra[key][events.time > 0.5], rolling.extra[key][rolling.time > 0.5]
        assert steady_e.mean() == pytest.approx(steady_r.mean(), rel=2e-3)
        # rolling throughout: every sample in state 0, no slip
        assert np.all(events.extra[f"{NAME}.{roller}.contact_state"] == 0.0)
        assert np.abs(events.extra[f"{NAME}.{roller}.slip_velocity"]).max() < 1e-8


def _first_caps(result):
    events = contact_events(result)
    return {roller.rsplit(".", 1)[-1]: next(i for i in r.impacts if i.kind == "cap")
            for roller, r in events.rollers.items()}


def test_first_end_cap_strikes_and_attenuation_match_the_penalty_model(models_dir):
    """Saturation (700 rpm, 4 x the paper's torque, the ramp cut to 0.05 s so that the slot ends
    are reached at 0.08 s), run to 0.1 s: the first strike of each roller on its end cap, from
    ``auto`` (rolling, then the event model) against the penalty model run on its own from
    t = 0 at half the event model's step. The approach speed (the travel speed into the cap)
    within 2 % (measured 0.01 %), and the peak cap force within 2 % (measured 0.44 % and 0.51 %
    for rollers A and B against the reference at half the step; 0.95 % and 2.2 % at the same
    step, 0.32 % and 0.06 % at a quarter). The strikes start within one output step of each
    other. %Att over the last period (0.014-0.1 s, through both strikes) within 0.3 points
    (measured 2.884 against 2.849; the reference at a quarter of the step gives 2.887, the
    event model at twice its steps per contact period 2.816). Past 0.1 s the chatter that
    follows the strikes decides the swing and neither model is converged to 0.3 points: to
    0.11 s the reference gives -24.70 at half and -28.19 at a quarter of the step."""
    end = 0.1
    model = cm.load_model(models_dir / "contact_events" / "saturation.toml").with_end_time(end)
    period = 60.0 / model.rotor.speed_rpm  # the excitation's order 1
    model = replace(model, excitation=replace(model.excitation, ramp_time=0.05),
                    analysis=replace(model.analysis, steady_from=end - period - 1e-9))
    new = cm.simulate(model, progress=False)
    # the reference at half the step of the event model's stretch: its own default (the
    # period-error budget, 6.6e-5 s at 700 rpm) leaves the 0.15 ms strike to 2-3 steps, and
    # generalized-alpha's numerical damping still takes 1-1.5 % off the peak at the event step
    step = new.meta["segments"][-1]["step_s"]
    reference = cm.simulate(_groups(model, contact_model="penalty"), progress=False, step=0.5 * step)
    assert new.meta["handover"]["condition"] == "slot_travel" and new.meta["handover"]["to"] == "events"
    mine, theirs = _first_caps(new), _first_caps(reference)
    grid = new.meta["segments"][0]["step_s"]
    for roller in "AB":
        a, b = mine[roller], theirs[roller]
        assert abs(a.start_s - b.start_s) <= grid
        assert a.velocity_m_s == pytest.approx(b.velocity_m_s, rel=0.02)
        assert a.peak_force_n == pytest.approx(b.peak_force_n, rel=0.02)
        assert a.peak_force_n > 5.0 * new.extra[f"{NAME}.{roller}.normal_force"][0]  # a real strike
    base = cm.simulate_baseline(model, cache=False)
    assert cm.attenuation(new, base).percent == pytest.approx(cm.attenuation(reference, base).percent, abs=0.3)


def test_slip_is_handed_over_and_back_like_the_penalty_model(models_dir):
    """Slip (150 rpm, a 200 N m tip-in pulse of 0.5 ms): rolling breaks on friction use, the
    detailed model takes over, roller B slides for about 0.6 ms and both roll again, and the
    group hands back to rolling after the 5 ms dwell. The event model and the penalty model
    hand over and back at the same instants (the same samples), reach the same largest slip
    speed within 3 % (measured 1.5 %; the penalty model's stiction is a compliant spring of
    Delta_max = 0.1 mm, the event model's a rigid constraint) and leave the pendulum with the
    same swing within 0.2 % at the end (measured 0.05 %). Measured alike in both (the slip speed
    above the friction law's transition velocity: the penalty model's stiction creeps before it
    slides, the event model's mode switches at once), roller B slides over the same interval
    within one step at each end (measured 50.2000 / 50.1875 ms to 50.750 ms in both)."""
    model = _scenario(models_dir, "slip", 0.08)
    runs = {em: cm.simulate(_groups(model, event_model=em), progress=False) for em in ("events", "penalty")}
    moves = {em: [(h["from"], h["to"], h["time_s"]) for h in r.meta["handovers"]] for em, r in runs.items()}
    for em, seq in moves.items():
        assert [(a, b) for a, b, _ in seq] == [("rolling", em), (em, "rolling")], seq
    assert [t for *_, t in moves["events"]] == pytest.approx([t for *_, t in moves["penalty"]], abs=1e-12)
    slip = {em: np.abs(r.extra[f"{NAME}.B.slip_velocity"]).max() for em, r in runs.items()}
    assert slip["events"] > 0.02  # a real slide: twice the friction law's transition velocity
    assert slip["events"] == pytest.approx(slip["penalty"], rel=0.03)
    swing = {em: float(r.swing[-1, 0]) for em, r in runs.items()}
    assert swing["events"] == pytest.approx(swing["penalty"], rel=2e-3)
    assert runs["events"].time[-1] == pytest.approx(0.08)
    v_t = model.absorbers[0].friction.transition_velocity
    step = next(s["step_s"] for s in runs["events"].meta["segments"] if "events" in s["models"].values())
    spans = {}
    for em, r in runs.items():
        sliding = np.flatnonzero(np.abs(r.extra[f"{NAME}.B.slip_velocity"]) > v_t)
        assert sliding.size and np.all(np.diff(sliding) == 1), em  # one interval
        spans[em] = (r.time[sliding[0]], r.time[sliding[-1]])
    assert spans["events"] == pytest.approx(spans["penalty"], abs=1.01 * step)  # within one step


def test_lift_off_time_matches_the_penalty_model(models_dir):
    """Lift-off (20 rpm, +-10 N m for 0.5 ms each): the rollers leave their edges within one
    step of each other in both models and stay off for the same time within 2 % (measured 0.05 % and
    0.9 %): the normal contact, the same Choi law in both, decides it."""
    model = _scenario(models_dir, "lift_off", 0.08)
    runs = {em: cm.simulate(_groups(model, event_model=em), progress=False) for em in ("events", "penalty")}
    assert runs["events"].meta["handover"]["condition"] == "normal_force"
    lifted = {em: contact_events(r).rollers for em, r in runs.items()}
    step = runs["events"].meta["segments"][-1]["step_s"]
    for roller in "AB":
        key = f"{NAME}.{roller}"
        first = {em: r.time[np.flatnonzero(r.extra[f"{key}.contact_state"] == 2.0)[0]] for em, r in runs.items()}
        assert first["events"] == pytest.approx(first["penalty"], abs=1.01 * step)  # within one step
        assert lifted["events"][key].lifted_time_s == pytest.approx(lifted["penalty"][key].lifted_time_s, rel=0.02)
        assert lifted["events"][key].lifted_time_s > 0.01  # off the edge for most of the 30 ms after the reversal


def test_event_model_refuses_a_rotor_without_the_capability_by_name(models_dir):
    """The event model runs in one explicit ODE with the rotor: a rotor whose class does not
    declare ``contact_events`` (a plug-in's, here a rigid rotor that withholds it) is refused
    before anything runs, naming the file, the field to change and the alternative."""
    from typing import ClassVar

    from cpva_mbs.components.rotors.rigid import RigidRotor

    class WithoutEvents(RigidRotor):
        contact_events: ClassVar[bool] = False

    model = cm.load_model(models_dir / "contact_events" / "saturation.toml")
    model = replace(model, rotor=WithoutEvents(**{f.name: getattr(model.rotor, f.name)
                                                  for f in dataclasses.fields(model.rotor)}))
    with pytest.raises(cm.errors.ModelError) as info:
        cm.simulate(model.with_end_time(0.01), progress=False)
    assert info.value.field == "absorbers[0].event_model" and "saturation.toml" in str(info.value)
    assert "penalty" in str(info.value)
