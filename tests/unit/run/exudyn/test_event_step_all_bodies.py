"""The start-of-step work of every contact-event pendulum in one compiled call
(:func:`cpva_mbs.contact.roller_events.step_all_bodies`, used by
:class:`cpva_mbs.run.exudyn.events_stepper.EventStepper`) against the reference: one compiled
:func:`~cpva_mbs.contact.roller_events.step_modes` call per body, with its own 1-D arrays.

* On random states of circular (roller_slot) and curved (roller_path) slots side by side in
  one call (each body's parameters zero-padded to the longest), in a gravity field, at a
  random carrier angle, rate and acceleration, from random modes: the same modes, ``aux``,
  flags and projected rates, bit for bit (the same operations in the same order). The states
  are built so that every decision occurs (stay rolling, start to slide, stop sliding with a
  projection, lift off): the test asserts each one was taken.
* A short contact-event run (10 ms of the start-up driveline with 8 CS pendula, gravity,
  handed over to the event model at once) through the step hook with all bodies in one call
  and with one call per body (the bodies' modes then taken as held apart): the same stored
  histories and the same modes' history, bit for bit.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.contact import roller_events as ev
from cpva_mbs.run.exudyn import events_stepper
from cpva_mbs.run.exudyn.reduced import event_kernels

MODELS = Path(__file__).resolve().parents[4] / "models"
CIRCULAR_MODEL = MODELS / "cirelli_morphologies" / "cs_conv_order1.toml"
CURVED_MODEL = MODELS / "robust_design" / "rp_tautochrone_order1.toml"
GRAVITY = (1.3, -9.81)  # m/s^2, ground frame
STEP = 8e-6  # s


def _parameters(path: Path, angle: float) -> np.ndarray:
    group = cm.load_model(path).absorbers[0]
    return ev.with_gravity(np.array(group.event_parameters(), float), GRAVITY, angle)


def _penetrations(u, du, p, kind) -> tuple[float, float]:
    """Both rollers' outer penetrations (m) at ``u`` (the kernel in plain Python)."""
    aux = np.zeros(2 * ev.AUX)
    ev.kind_terms(kind, u, du, 0.0, 0.0, np.zeros(5), p, np.zeros(2, np.int64), np.zeros(5), np.zeros(5), aux)
    return aux[0], aux[ev.AUX]


def _pose(p, kind, rng) -> np.ndarray:
    """Coordinates ``u``: roller A at a random travel angle and gap from its outer edge, the
    body turned (secant on gamma) so that roller B's gap is random too (gaps of either sign:
    pressed in or lifted)."""
    lo, hi = p[ev.P_CAPA_LO], p[ev.P_CAPA_HI]
    phi = 0.5 * (lo + hi) + 0.35 * (hi - lo) * rng.uniform(-1.0, 1.0)
    gap_a, gap_b = (rng.choice([-1.0, 1.0]) * rng.uniform(1e-7, 4e-6) for _ in range(2))
    if kind == ev.CURVED:
        radius = ev.edge_shape(p, phi)[0]
        direction = p[ev.P_AXIS_A] + phi
    else:
        radius, direction = p[ev.P_LK], phi
    rho = radius + gap_a
    u = np.array([p[ev.P_A0X] + rho * math.cos(direction), p[ev.P_A0Y] + rho * math.sin(direction), 0.0,
                  rng.uniform(-3, 3), rng.uniform(-3, 3)])
    zero = np.zeros(5)

    def miss(gam):
        u[2] = gam
        return _penetrations(u, zero, p, kind)[1] - gap_b

    g0, g1 = 0.0, 1e-3
    f0, f1 = miss(g0), miss(g1)
    for _ in range(40):
        if f1 == f0 or abs(f1) < 1e-13:
            break
        g0, g1, f0 = g1, g1 - f1 * (g1 - g0) / (f1 - f0), f1
        f1 = miss(g1)
    u[2] = g1
    return u


def _rates(u, p, kind, modes, rng) -> np.ndarray:
    """Rates ``du``: random body rates, each roller's spin set so that its slip is small
    (rolling, or a slide that friction stops within a step) or large (a slide that goes on)."""
    du = np.concatenate([rng.normal(size=2) * 0.02, [rng.normal() * 2.0], [0.0, 0.0]])
    for j in range(2):
        row = ev.path_slip_row(u, p, j) if kind == ev.CURVED else ev.slip_row(u, p, j)
        target = rng.choice([0.0, 1e-9, 1e-5, 0.05]) * rng.choice([-1.0, 1.0])
        if modes[j] == ev.ROLLING:
            target *= 1e-3
        du[3 + j] = (target - row[:3] @ du[:3]) / row[3 + j]
    return du


def _scenario(rng, bodies):
    """One tree state: a carrier (two coordinates, as a DMF's secondary angle) and the bodies'
    five coordinates each; random modes; the kernels' inputs."""
    n = len(bodies)
    size = 2 + 5 * n + 1
    q, v, a = rng.normal(size=size), rng.normal(size=size), rng.normal(size=size) * 50.0
    carrier = np.zeros(size)
    carrier[0], carrier[1] = 1.0, 1.0
    q[0], q[1] = rng.uniform(-math.pi, math.pi), rng.normal() * 0.01
    v[0], v[1] = rng.uniform(5.0, 120.0), rng.normal()
    a[0], a[1] = rng.normal() * 3000.0, rng.normal() * 10.0
    coords = np.empty((n, 5), np.int64)
    modes = np.empty((n, 2), np.int64)
    order = rng.permutation(np.arange(2, 2 + 5 * n))  # bodies' coordinates scattered in the tree
    for e, (p, kind) in enumerate(bodies):
        coords[e] = order[5 * e:5 * e + 5]
        modes[e] = rng.choice([ev.ROLLING, ev.SLIDING_POSITIVE, ev.SLIDING_NEGATIVE, ev.LIFTED], size=2)
        u = _pose(p, kind, rng)
        q[coords[e]] = u
        v[coords[e]] = _rates(u, p, kind, modes[e], rng)
    q_ext = rng.normal(size=(n, 5)) * (rng.uniform() < 0.5)  # with and without external forces
    return q, v, a, carrier, coords, modes, q_ext


@pytest.fixture(scope="module")
def bodies():
    angles = 2.0 * math.pi * np.arange(4) / 4.0
    return ([(_parameters(CIRCULAR_MODEL, x), ev.CIRCULAR) for x in angles]
            + [(_parameters(CURVED_MODEL, x), ev.CURVED) for x in angles])


def test_all_bodies_equal_one_call_per_body(bodies):
    step_modes = event_kernels()[0]
    step_all = events_stepper._step_all_kernel()
    n = len(bodies)
    width = max(len(p) for p, _ in bodies)
    params = np.zeros((n, width))
    for e, (p, _) in enumerate(bodies):
        params[e, :len(p)] = p
    kinds = np.array([k for _, k in bodies], np.int64)
    rng = np.random.default_rng(20261224)
    seen = {"stays rolling": 0, "starts sliding": 0, "stops sliding (projected)": 0, "lifts off": 0,
            "keeps sliding": 0}
    for _ in range(60):
        q, v, a, carrier, coords, modes0, q_ext = _scenario(rng, bodies)
        # the reference: one call per body, the hook's shared work arrays
        ref_modes, ref_aux = modes0.copy(), np.zeros((n, 2 * ev.AUX))
        work = tuple(np.empty(5) for _ in range(4)) + (np.empty(2, np.int64),)
        ref_flags, ref_rates = np.zeros(n, np.int64), np.zeros((n, 5))
        for e, (p, kind) in enumerate(bodies):
            modes_e, aux_e = ref_modes[e].copy(), np.zeros(2 * ev.AUX)
            ref_flags[e] = step_modes(q, v, a, carrier, coords[e].copy(), p, kind, STEP, modes_e, aux_e, *work,
                                      q_ext[e].copy())
            ref_modes[e], ref_aux[e], ref_rates[e] = modes_e, aux_e, work[1]
        # every body in one call
        modes, aux, flags = modes0.copy(), np.zeros((n, 2 * ev.AUX)), np.zeros(n, np.int64)
        work_2d = tuple(np.empty((n, 5)) for _ in range(4)) + (np.empty((n, 2), np.int64),)
        total = step_all(q, v, a, carrier, coords, params, kinds, STEP, modes, aux, q_ext, *work_2d, flags, False)
        np.testing.assert_array_equal(flags, ref_flags)
        assert total == int(np.bitwise_or.reduce(ref_flags))
        np.testing.assert_array_equal(modes, ref_modes)
        np.testing.assert_array_equal(aux, ref_aux)
        projected = (ref_flags & 3) != 0
        np.testing.assert_array_equal(work_2d[1][projected], ref_rates[projected])
        for before, after, f in zip(modes0.ravel(), ref_modes.ravel(), np.repeat(ref_flags, 2)):
            if after == ev.LIFTED and before != ev.LIFTED:
                seen["lifts off"] += 1
            elif before == ev.ROLLING and after == ev.ROLLING:
                seen["stays rolling"] += 1
            elif before == ev.ROLLING and after in (ev.SLIDING_POSITIVE, ev.SLIDING_NEGATIVE):
                seen["starts sliding"] += 1
            elif before in (ev.SLIDING_POSITIVE, ev.SLIDING_NEGATIVE) and after == ev.ROLLING and f & 3:
                seen["stops sliding (projected)"] += 1
            elif before in (ev.SLIDING_POSITIVE, ev.SLIDING_NEGATIVE) and after == before:
                seen["keeps sliding"] += 1
    assert all(count > 0 for count in seen.values()), seen


def test_shared_rows_finds_the_array_of_the_bodies_rows():
    table = np.zeros((3, 2), np.int64)
    assert events_stepper._shared_rows([table[0], table[1], table[2]]) is table
    assert events_stepper._shared_rows([table[0], table[2], table[1]]) is None  # not in order
    assert events_stepper._shared_rows([np.zeros(2, np.int64) for _ in range(3)]) is None
    assert events_stepper._shared_rows([table[0], table[1]]) is None  # a row left over


def _start(end: float):
    """The start-up driveline with 8 CS pendula on the DMF secondary, gravity, contact_model
    "auto" (it hands over to the event model at once): models/zeng_dmf_startup/startup_stop_cs.toml
    with its group as 8 pendula of the same absorber inertia (the file's own group when it has
    8), no key-off, ``end`` s."""
    model = cm.load_model(MODELS / "zeng_dmf_startup" / "startup_stop_cs.toml")
    group = model.absorbers[0]
    factor = group.count / 8
    geometry = dataclasses.replace(group.geometry, mass=group.geometry.mass * factor,
                                   inertia=group.geometry.inertia * factor)
    model = dataclasses.replace(model, absorbers=(dataclasses.replace(group, count=8, geometry=geometry),),
                                rotor=dataclasses.replace(model.rotor, key_off_time=None))
    model = dataclasses.replace(model, analysis=dataclasses.replace(model.analysis, phases=None))
    return model.with_end_time(end)


def _run(monkeypatch, per_body: bool):
    """10 ms of :func:`_start`: ``(result, modes' histories of its event stretches)``."""
    histories = []
    original = events_stepper.EventStepper.diagnostics

    def diagnostics(self, *args):
        assert self.all_bodies is not per_body and len(self.bodies) == 8
        histories.append([(t, np.asarray(m).tolist()) for t, m in self.history])
        return original(self, *args)

    with monkeypatch.context() as m:
        m.setattr(events_stepper.EventStepper, "diagnostics", diagnostics)
        if per_body:
            m.setattr(events_stepper, "_shared_rows", lambda rows: None)
        result = cm.simulate(_start(0.01), progress=False)
    return result, histories


def test_short_run_is_the_same_with_one_call_per_body(monkeypatch):
    result, history = _run(monkeypatch, per_body=False)
    reference, reference_history = _run(monkeypatch, per_body=True)
    assert history == reference_history and history
    assert sum(len(h) for h in history) > 10  # the modes changed during the run
    for name in ("time", "q", "q_t", "q_tt"):
        np.testing.assert_array_equal(getattr(result, name), getattr(reference, name))
    assert set(result.extra) == set(reference.extra) and result.extra
    for key, value in reference.extra.items():
        np.testing.assert_array_equal(result.extra[key], value)
    assert set(result.history) == set(reference.history)
    for key, value in reference.history.items():
        np.testing.assert_array_equal(result.history[key], value)
