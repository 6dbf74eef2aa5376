"""The start-up driveline's force kernel in compiled code
(:mod:`cpva_mbs.components.rotors.driveline_compiled`) against the Python kernel it packs
(:class:`~cpva_mbs.components.rotors.driveline_tree.DrivelineForces` on the plain-Python
backend): the same generalised forces at random states (twists over every arc-spring stage and
the end stop, hysteresis anchors, speeds of either sign, times before and after the key-off,
starter, ignition and governor states), for the shipped start/stop rotors, a run-up's (fuel law
of time, filtered speed) and rotors without governor and starter or without engine; then the
compiled accelerations of the eliminated ODE with and without it, and a short run of the CS
start-up on the contact-event model both ways."""
from __future__ import annotations

import copy
import tomllib
from dataclasses import replace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.components.rotors.driveline_tree import DrivelineForces
from cpva_mbs.core.xmath import PYMATH
from cpva_mbs.modelfile.loader import model_from_dict
from cpva_mbs.run.assembly import build_tree
from tests.conftest import MODELS

STARTUP = MODELS / "zeng_dmf_startup"
RUN_UP = MODELS / "operating_range" / "driveline_run_up.toml"


def _edited(name: str, drop: tuple[str, ...] = (), spring: dict | None = None):
    """The model file ``name`` of the start-up folder with the rotor tables ``drop`` removed and
    the arc-spring fields ``spring`` replaced (None values removed)."""
    data = copy.deepcopy(tomllib.loads((STARTUP / name).read_text()))
    for table in drop:
        data["rotor"].pop(table, None)
    for key, value in (spring or {}).items():
        if value is None:
            data["rotor"]["arc_spring"].pop(key, None)
        else:
            data["rotor"]["arc_spring"][key] = value
    data["rotor"]["initial_speed_rpm"] = 300.0
    return model_from_dict(data, source=f"edited_{name}")


MODELS_UNDER_TEST = {
    "baseline": lambda: cm.load_model(STARTUP / "startup_stop_baseline.toml"),
    "cpva": lambda: cm.load_model(STARTUP / "startup_stop_cpva.toml"),
    "run_up": lambda: cm.load_model(RUN_UP),
    "no_governor_no_starter": lambda: _edited("startup_stop_baseline.toml", ("governor", "starter")),
    "no_engine_no_hysteresis_no_stop": lambda: _edited(
        "startup_stop_baseline.toml", ("governor", "starter", "engine", "stop"),
        {"hysteresis_torque": 0.0, "max_angle": None}),
}


def _kernel(tree) -> DrivelineForces:
    (kernel,) = [k for k in tree.forces if isinstance(k, DrivelineForces)]
    return kernel


def _python(kernel, t, q, v, n) -> np.ndarray:
    out = np.zeros(n)
    for index, value in kernel(PYMATH, t, q.tolist(), v.tolist()):
        out[index] += value
    return out


def _random_state(rng, tree, kernel, key_off):
    """(t, q, v) with the chain at any angle, its shafts twisted by a few mrad, the DMF's twist
    over its stages and end stop, the states set at random."""
    n = tree.size
    spring = kernel.spring
    reach = 1.15 * (spring.max_angle or 2.0 * spring.stage_limits[-1])
    q = rng.uniform(-30.0, 30.0) + rng.normal(0.0, 2e-3, n)  # shafts twisted by mrad, any crank angle
    q[kernel.secondary] = q[kernel.primary] + rng.uniform(-reach, reach)
    v = rng.uniform(-40.0, 160.0, n)
    for index in (kernel.integral, kernel.clock):
        if index is not None:  # the integrator (rad) and the time since the first firing (s)
            v[index] = rng.uniform(-3.0, 3.0) if index == kernel.integral else rng.uniform(0.0, 4.0)
    if kernel.filtered is not None:
        v[kernel.filtered] = v[kernel.ring] + rng.uniform(-5.0, 5.0)
    twist = q[kernel.secondary] - q[kernel.primary]
    for state in (kernel.anchor, kernel.engaged, kernel.ignition):
        if state is not None:
            state.current = (twist + rng.uniform(-2.0, 2.0) * spring.hysteresis_width if state is kernel.anchor
                             else float(rng.integers(0, 2)))
    t = rng.uniform(0.0, 2.0 * key_off) if key_off else rng.uniform(0.0, 10.0)
    return t, q, v


@pytest.mark.parametrize("name", sorted(MODELS_UNDER_TEST))
def test_compiled_driveline_forces_equal_the_python_kernel(name):
    """400 random states: every entry equal to 1e-12 of the largest; the compiled kernel writes
    the coordinates :meth:`DrivelineForces.coordinates` names and no other."""
    from cpva_mbs.run.exudyn.reduced import _compiled_force_kernel

    tree = build_tree(MODELS_UNDER_TEST[name]())
    kernel = _kernel(tree)
    function, params, states = kernel.compiled()
    compiled = _compiled_force_kernel(function)
    n, rng = tree.size, np.random.default_rng(11)
    written = np.zeros(n, bool)
    seen = set()
    for trial in range(400):
        t, q, v = _random_state(rng, tree, kernel, kernel.key_off)
        if trial == 0 and kernel.key_off is not None:
            t = kernel.key_off  # the key-off instant itself (already off), engaged and fired,
            v[kernel.ring] = 10.0  # rad/s: below the starter's no-load speed, which would drive
            for state in (kernel.engaged, kernel.ignition):
                if state is not None:
                    state.current = 1.0
        want = _python(kernel, t, q, v, n)
        got = np.zeros(n)
        compiled(t, q, v, params, np.array([s.current for s in states] or [0.0]), got)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max(), err_msg=f"t = {t}")
        written |= got != 0.0
        twist = abs(q[kernel.secondary] - q[kernel.primary])
        seen.add(("stop", kernel.spring.max_angle is not None and twist > kernel.spring.max_angle))
        if kernel.key_off is not None:
            seen.add(("off", t >= kernel.key_off))
    assert sorted(np.flatnonzero(written)) == list(kernel.coordinates())
    if kernel.key_off is not None:
        assert {("off", True), ("off", False)} <= seen  # both sides of the key-off
    if kernel.spring.max_angle is not None:
        assert ("stop", True) in seen  # on the end stop


def test_the_fired_cylinders_and_the_key_off_reach_the_compiled_forces():
    """The comparison above can fail: ignition changes the compiled cylinder torques before the
    key-off (combustion) and not after it (motored), as the Python kernel's do."""
    from cpva_mbs.run.exudyn.reduced import _compiled_force_kernel

    tree = build_tree(MODELS_UNDER_TEST["no_governor_no_starter"]())
    kernel = _kernel(tree)
    function, params, states = kernel.compiled()
    compiled = _compiled_force_kernel(function)
    n = tree.size
    q = np.zeros(n)
    q[[body for body, _ in kernel.cylinders]] = [angle + 0.3 for _, angle in kernel.cylinders]  # 17 deg after TDC
    v = np.full(n, 100.0)

    def forces(t, ignition):
        current = np.zeros(len(states))
        current[states.index(kernel.ignition)] = ignition  # the others 0: starter out, anchor at 0
        out = np.zeros(n)
        compiled(t, q, v, params, current, out)
        return out

    body = kernel.cylinders[0][0]
    before, after = kernel.key_off - 0.1, kernel.key_off + 0.1
    assert forces(before, 1.0)[body] > forces(before, 0.0)[body] + 1.0  # N m: the heat release
    assert forces(after, 1.0)[body] == forces(after, 0.0)[body]  # fuel cut


def _cs_events_model(end_time: float):
    model = cm.load_model(STARTUP / "startup_stop_cs.toml")
    model = replace(model, absorbers=tuple(replace(g, contact_model="events") for g in model.absorbers),
                    analysis=replace(model.analysis, phases=None))
    return model.with_end_time(end_time)


@pytest.mark.exudyn
def test_compiled_accelerations_equal_with_the_python_driveline_kernel():
    """The event right-hand side (:class:`~cpva_mbs.run.exudyn.reduced.CompiledAccelerations`)
    of the CS start-up with the driveline's forces compiled and in Python (its flag)."""
    from cpva_mbs.run.exudyn.reduced import CompiledAccelerations

    tree = build_tree(_cs_events_model(0.05))
    assert tree.event_bodies
    compiled, python = CompiledAccelerations(tree), CompiledAccelerations(tree)
    python.compiled_forces = False
    kernel = _kernel(tree)
    rng = np.random.default_rng(5)
    q0 = np.array([link.q0 for link in tree.links], float)
    for _ in range(20):
        t, q, v = _random_state(rng, tree, kernel, kernel.key_off)
        pendula = [i for e in tree.event_bodies for i in e.coordinates]
        q[pendula], v[pendula] = q0[pendula], 0.0
        got, want = compiled(t, q, v), python(t, q, v)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    steps = compiled._force_steps
    assert [s[0] is not None for s in steps] == [isinstance(k, DrivelineForces) for k in compiled._kernels]
    assert all(s[0] is None for s in python._force_steps)


@pytest.mark.exudyn
def test_a_short_event_run_is_the_same_with_the_compiled_driveline_kernel(monkeypatch):
    """0.05 s of the CS start (its 4 pendula on the contact-event model from rest, the starter's
    kick): the stored histories with the driveline's forces compiled and in Python, both on
    Exudyn's RK44 (the compiled step loop needs the compiled forces; it is compared with
    Exudyn's loop in tests/unit/run/exudyn/test_compiled_rk.py)."""
    from cpva_mbs.run.exudyn import compiled_rk
    from cpva_mbs.run.exudyn.reduced import CompiledAccelerations

    monkeypatch.setattr(compiled_rk, "runs_compiled", lambda *args: False)
    model = _cs_events_model(0.05)
    compiled = cm.simulate(model, progress=False)
    monkeypatch.setattr(CompiledAccelerations, "compiled_forces", False)
    python = cm.simulate(model, progress=False)
    assert compiled.meta.get("right_hand_side") == python.meta.get("right_hand_side")
    np.testing.assert_array_equal(compiled.time, python.time)
    assert np.abs(python.q_t).max() > 1.0  # the starter turns the chain
    for got, want in ((compiled.q, python.q), (compiled.q_t, python.q_t), (compiled.q_tt, python.q_tt)):
        want = np.asarray(want)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
