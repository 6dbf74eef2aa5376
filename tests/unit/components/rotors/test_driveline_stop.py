"""Engine stop of the start-up driveline (``[rotor.stop] key_off_time``): the table read and
checked in the reader's words, and the built force kernel before and after the key-off,
against the engine's own cylinder model evaluated here (motored: fuel 0) and against the same
driveline without a key-off. NumPy backend: nothing here needs Exudyn."""
from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from cpva_mbs.components.rotors.base import BuildContext
from cpva_mbs.components.rotors.driveline import DrivelineRotor
from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.xmath import NUMPY
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.modelfile.loader import model_from_dict
from tests.conftest import MODELS

BASELINE = MODELS / "zeng_dmf_startup" / "startup_baseline.toml"
RAW = tomllib.loads(BASELINE.read_text())
SOURCE = "edited_startup_baseline.toml"
RPM = math.pi / 30.0


def _data(stop: dict | None) -> dict:
    data = copy.deepcopy(RAW)
    data["rotor"].pop("stop", None)
    if stop is not None:
        data["rotor"]["stop"] = stop
    return data


def _rotor(stop: dict | None) -> DrivelineRotor:
    return model_from_dict(_data(stop), source=SOURCE).rotor


def _built(rotor: DrivelineRotor):
    tree = TreeSystem()
    rotor.build(tree, BuildContext())
    return tree, {link.name: i for i, link in enumerate(tree.links)}, {s.name: s for s in tree.states}


def test_the_shipped_stop_files_are_the_start_ups_with_a_key_off_after_idle():
    for name in ("baseline", "cpva"):
        start = tomllib.loads((BASELINE.parent / f"startup_{name}.toml").read_text())
        raw = tomllib.loads((BASELINE.parent / f"startup_stop_{name}.toml").read_text())
        rotor = model_from_dict(raw, source=name).rotor
        assert rotor.key_off_time == raw["rotor"]["stop"]["key_off_time"]
        assert model_from_dict(start, source=name).rotor == replace(rotor, key_off_time=None)
        # the same absorbers; the stop file's pendula have the end stops of a real absorber
        assert [{k: v for k, v in g.items() if k != "stops"} for g in raw.get("absorbers", [])] == \
            start.get("absorbers", [])
        assert raw["analysis"] == start["analysis"]
        # the paper's phases end before the key-off, which comes before the end of the run
        assert raw["analysis"]["phases"][1] < rotor.key_off_time < raw["simulation"]["end_time"]


def test_key_off_is_read_written_back_and_absent_by_default():
    assert _rotor(None).key_off_time is None and "stop" not in _rotor(None).to_dict()
    rotor = _rotor({"key_off_time": 4.25})
    assert rotor.key_off_time == 4.25
    assert rotor.to_dict()["stop"] == {"key_off_time": 4.25}
    data = _data(None)
    data["rotor"] = rotor.to_dict()
    assert model_from_dict(data, source=SOURCE).rotor == rotor  # round trip


@pytest.mark.parametrize("stop, field, words", [
    ({"key_off_time": -1.0}, "rotor.stop.key_off_time", ">= 0"),
    ({"key_off_time": "5 s"}, "rotor.stop.key_off_time", "number"),
    ({}, "rotor.stop.key_off_time", "key_off_time"),
    ({"key_off_time": 5.0, "key_off_rpm": 800}, "rotor.stop.key_off_rpm", "key_off_rpm"),
])
def test_bad_stop_table_names_file_and_field(stop, field, words):
    with pytest.raises(ModelError) as info:
        _rotor(stop)
    message = str(info.value)
    assert info.value.field == field and SOURCE in message and words in message
    assert "\n" not in message


def test_constructor_checks_the_key_off_like_the_reader():
    with pytest.raises(ModelError) as info:
        replace(_rotor(None), key_off_time=-0.5)
    assert info.value.field == "stop.key_off_time"


def _state(rotor: DrivelineRotor, index: dict, speed_rpm: float, angle: float, integral: float = 0.3):
    """A state vector: the chain at ``speed_rpm`` and crank angle ``angle`` (rad) with a small
    twist on each body, the governor integrator at ``integral`` (rad), the clock at 0.5 s."""
    n = len(index)
    q, q_t = np.zeros(n), np.zeros(n)
    for k, name in enumerate(rotor.body_names()):
        q[index[name]] = angle + 1e-3 * k
        q_t[index[name]] = speed_rpm * RPM * (1.0 + 0.01 * k)
    q_t[index["governor_integral"]] = integral
    q_t[index["since_firing"]] = 0.5
    return q, q_t


@pytest.mark.parametrize("speed_rpm", [850.0, 120.0, -60.0])  # idle, the run-down, a rock-back
def test_after_the_key_off_the_cylinders_are_motored_and_the_controls_are_off(speed_rpm):
    key_off = 5.0
    rotor = _rotor({"key_off_time": key_off})
    tree, index, states = _built(rotor)
    states["ignition"].current = 1.0
    states["starter_engaged"].current = 1.0  # even an engaged starter drives no more
    q, q_t = _state(rotor, index, speed_rpm, angle=0.7)
    for t in (key_off, key_off + 1.0):
        assert tree.diagnostics["fuel_command"](NUMPY, t, q, q_t) == 0.0
        assert tree.diagnostics["starter_torque"](NUMPY, t, q, q_t) == 0.0
        forces = {}
        for kernel in tree.forces:
            for i, value in kernel(NUMPY, t, q, q_t):
                forces[i] = forces.get(i, 0.0) + value
        assert forces[index["governor_integral"]] == 0.0  # the integrator is frozen
        # each crank body carries its cylinders' motored torque (gas at fuel 0 plus the
        # reciprocating velocity torque), evaluated here from the engine's own functions
        engine = rotor.engine
        motored = 0.0
        for cylinder, firing in zip(rotor.cylinder_inertias, engine.firing_angles()):
            body = index[rotor.body_names()[rotor.body_of(cylinder)]]
            theta = q[body] - firing
            motored += engine.gas_torque(NUMPY, theta, 0.0) + engine.reciprocating_torque(NUMPY, theta, q_t[body])
        assert tree.diagnostics["engine_torque"](NUMPY, t, q, q_t) == pytest.approx(motored, rel=1e-12, abs=1e-9)


def test_before_the_key_off_the_kernel_is_the_running_engines():
    """Up to the key-off every force and diagnostic is bit for bit the driveline's without one
    (and so is the running engine at any time without a key-off)."""
    running = _rotor(None)
    stopping = _rotor({"key_off_time": 5.0})
    (tree_a, index, states_a), (tree_b, _, states_b) = _built(running), _built(stopping)
    for states in (states_a, states_b):
        states["ignition"].current = 1.0
        states["starter_engaged"].current = 1.0
    for speed, angle in ((150.0, 0.2), (850.0, 2.9)):
        q, q_t = _state(running, index, speed, angle)
        for t in (0.0, 1.0, 4.999999):
            a = [f for k in tree_a.forces for f in k(NUMPY, t, q, q_t)]
            b = [f for k in tree_b.forces for f in k(NUMPY, t, q, q_t)]
            assert [i for i, _ in a] == [i for i, _ in b]
            assert all(float(x) == float(y) for (_, x), (_, y) in zip(a, b))
            for name in ("fuel_command", "starter_torque", "engine_torque", "dmf_torque"):
                assert float(tree_a.diagnostics[name](NUMPY, t, q, q_t)) == float(tree_b.diagnostics[name](NUMPY, t, q, q_t))
        fuel = tree_a.diagnostics["fuel_command"](NUMPY, 100.0, q, q_t)
        assert fuel > 0.0  # without a key-off the engine keeps its fuel


def test_cylinder_torque_does_not_depend_on_the_direction_of_rotation():
    """Turning backwards (a rock-back) the cylinder's pressure is that of its crank angle and
    the reciprocating torque -m x' x'' omega^2 is even in the speed, so the motored torque at
    (theta, -omega) equals that at (theta, omega); over a closed cycle the motored work
    integrates to the engine's mean gas torque times 4 pi either way round."""
    engine = _rotor(None).engine
    theta = np.linspace(-2.0 * math.pi, 2.0 * math.pi, 7201)
    for omega in (5.0, 40.0):
        forward = engine.cylinder_torque(NUMPY, theta, omega, 0.0)
        backward = engine.cylinder_torque(NUMPY, theta, -omega, 0.0)
        np.testing.assert_array_equal(forward, backward)
    gas = engine.gas_torque(NUMPY, theta, 0.0)
    work = np.trapezoid(gas, theta)
    assert work == pytest.approx(engine.mean_gas_torque(0.0) * 4.0 * math.pi / engine.cylinders, rel=1e-3)
    # the pumping loop: (p_in - p_ex) V_swept per cycle (intake below exhaust: a loss forward)
    assert work == pytest.approx((engine.intake_pressure - engine.exhaust_pressure) * engine.geometry.swept_volume,
                                 rel=1e-3)
