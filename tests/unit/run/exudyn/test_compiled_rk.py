"""The contact-event model's compiled RK44 loop (:mod:`cpva_mbs.run.exudyn.compiled_rk`)
against Exudyn's RK44 on the same assembled system (``solve(..., compiled_loop=False)``): the
same classical tableau at the same fixed step, the same step hook at the same times.

* 10 ms of the start-up driveline with 8 CS pendula on the DMF secondary, gravity, on the
  event model from the start (starter, DMF hysteresis and ignition as discrete states, rollers
  changing modes 435 times): every stored coordinate, rate and acceleration agrees to 1e-9
  of its largest value (measured: 8.5e-17). The loop rounds its vector updates as Exudyn's
  solver does; what remains is the order in which the force kernels' torques are summed
  (~1e-16). A roller's mode decision at a tie follows the last bit of the state, and one
  flipped decision changes the contact forces that follow by ~1e-3 of their size, so the
  bound tells round-off from a different step, stage, hook time or mode sequence (with the
  vector updates rounded plainly the modes part after 4.3 ms and the rollers' coordinates
  differ by 5e-2 at 10 ms).
* The modes' history of the run is the same, entry by entry and at the same times.
* The contact signals the loop stores as it goes are those evaluated on the stored samples.
* A non-finite state stops the loop with ``ok`` False and keeps the samples up to it.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.run.assembly import build_tree
from cpva_mbs.run.exudyn import compiled_rk, solve
from cpva_mbs.run.exudyn import events_stepper

MODELS = Path(__file__).resolve().parents[4] / "models"


def _events_model(end: float):
    """models/zeng_dmf_startup/startup_stop_cs.toml on the contact-event model throughout,
    no key-off, ``end`` s."""
    model = cm.load_model(MODELS / "zeng_dmf_startup" / "startup_stop_cs.toml")
    model = dataclasses.replace(model, rotor=dataclasses.replace(model.rotor, key_off_time=None),
                                absorbers=tuple(g.with_contact_model("events") for g in model.absorbers))
    return model.with_end_time(end)


def _solve(model, compiled: bool, monkeypatch, end: float = 0.01):
    histories = []
    original = events_stepper.EventStepper.diagnostics

    def diagnostics(self, *args):
        histories.append([(t, np.asarray(m).tolist()) for t, m in self.history])
        return original(self, *args)

    with monkeypatch.context() as m:
        m.setattr(events_stepper.EventStepper, "diagnostics", diagnostics)
        step = model.absorbers[0].event_step(model.speed)
        raw = solve(build_tree(model), end_time=end, step=step, solver="rk44", compiled_loop=compiled)
    return raw, histories


@pytest.fixture(scope="module")
def model():
    return _events_model(0.01)


def test_compiled_loop_equals_exudyns_rk44(model, monkeypatch):
    raw, history = _solve(model, True, monkeypatch)
    reference, reference_history = _solve(model, False, monkeypatch)
    assert raw.ok and reference.ok, (raw.message, reference.message)
    assert raw.info["formulation"] == reference.info["formulation"] == "eliminated_ode"
    assert len(raw.time) == len(reference.time) > 900
    np.testing.assert_allclose(raw.time, reference.time, rtol=0, atol=1e-12)
    for name in ("q", "q_t", "q_tt"):
        x, y = getattr(raw, name), getattr(reference, name)
        scale = np.max(np.abs(y), axis=0) + 1e-300
        assert np.max(np.abs(x - y) / scale) < 1e-9, name
    assert history == reference_history and sum(len(h) for h in history) > 1  # the modes changed
    for key in ("roller_slot[0].0.A.normal_force", "roller_slot[0].3.B.tangential_force"):
        y = reference.diagnostics[key]
        assert np.max(np.abs(raw.diagnostics[key] - y)) < 1e-9 * np.max(np.abs(y)), key


def test_signals_stored_by_the_loop_equal_those_evaluated_on_the_samples(model, monkeypatch):
    """The loop stores the pendula's contact signals at each sample from the terms its
    end-of-step evaluation left there; evaluated afresh on the stored samples (the Exudyn
    loop's way) they are the same floats, every signal, every sample."""
    seen = []
    original = events_stepper.EventStepper.diagnostics

    def diagnostics(self, *args):
        seen.append((self, args))
        return original(self, *args)

    monkeypatch.setattr(events_stepper.EventStepper, "diagnostics", diagnostics)
    raw = solve(build_tree(model), end_time=0.01, step=model.absorbers[0].event_step(model.speed), solver="rk44",
                compiled_loop=True)
    (stepper, args), = seen
    assert stepper.stored is not None and len(stepper.stored[0]) == len(raw.time) > 900
    stepper.stored = None  # evaluate every sample again
    evaluated = original(stepper, *args)
    assert set(evaluated) <= set(raw.diagnostics) and len(evaluated) == 8 * 2 * 11
    for key, value in evaluated.items():
        np.testing.assert_array_equal(raw.diagnostics[key], value, err_msg=key)


def test_compiled_loop_runs_the_event_model_only(model):
    from cpva_mbs.run.exudyn.assembly import build_system

    tree = build_tree(model)
    _, _, handles = build_system(tree, split=False, eliminate=True)
    assert compiled_rk.runs_compiled(handles, "rk44")
    assert not compiled_rk.runs_compiled(handles, "rk67")  # the tableau is RK44's


def test_non_finite_state_stops_the_loop_and_keeps_the_samples(model):
    from cpva_mbs.run.exudyn.assembly import build_system

    tree = build_tree(model)
    step = model.absorbers[0].event_step(model.speed)
    _, _, handles = build_system(tree, split=False, eliminate=True)
    state = compiled_rk.system_state(tree)

    class Hook:  # turns the crank's rate NaN in the step that ends at or after 1 ms (a blow-up)
        active = True
        stepper = None

        def __call__(self, mbs_, t):  # t: the step's end, as Exudyn's pre-step hook gets it
            if t >= 0.001:
                state.v[0] = np.nan
            return True

    samples, ok, _, interrupted, _ = compiled_rk.integrate(
        tree, handles, Hook(), state, start_time=0.0, step=step, steps=int(round(0.002 / step)), output_step=None)
    assert not ok and not interrupted
    t, q = samples[0], samples[1]
    assert 0.001 <= t[-1] < 0.001 + step  # the sample at the end of the step that went non-finite
    assert np.all(np.isfinite(q[:-1])) and not np.all(np.isfinite(q[-1]))
