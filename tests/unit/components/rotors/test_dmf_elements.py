"""DMF arc-spring kernels: multistage torque, hysteresis play element, end stop, model fields."""
from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.components.rotors.dmf_elements import (
    end_stop_torque,
    hysteresis_torque,
    play_update,
    stage_level,
    stage_torque,
)
from cpva_mbs.core.xmath import NUMPY

PLAN1 = [44.1, 181.1, 366.4, 1473.3, 2644.4]
LIMITS = [math.pi / 240, 53 * math.pi / 1800, 59 * math.pi / 360, 467 * math.pi / 1800]


def test_stage_torque_is_continuous_odd_and_has_the_stage_slopes():
    eps = 1e-9
    for limit in LIMITS:
        below, above = stage_torque(NUMPY, limit - eps, PLAN1, LIMITS), stage_torque(NUMPY, limit + eps, PLAN1, LIMITS)
        assert abs(above - below) < 1e-5  # continuous: the jump is slope * 2 eps ~ 5e-6 N m
    # Torque from the integral of the stage stiffness, written out by hand.
    x = 0.6
    by_hand = (PLAN1[0] * LIMITS[0] + PLAN1[1] * (LIMITS[1] - LIMITS[0]) + PLAN1[2] * (LIMITS[2] - LIMITS[1])
               + PLAN1[3] * (x - LIMITS[2]))
    assert stage_torque(NUMPY, x, PLAN1, LIMITS) == pytest.approx(-by_hand, rel=1e-12)
    assert stage_torque(NUMPY, -x, PLAN1, LIMITS) == pytest.approx(by_hand, rel=1e-12)
    # local slope inside each stage
    mids = [LIMITS[0] / 2] + [(a + b) / 2 for a, b in zip(LIMITS, LIMITS[1:])] + [LIMITS[-1] + 0.05]
    for k, x in zip(PLAN1, mids):
        h = 1e-7
        slope = -(stage_torque(NUMPY, x + h, PLAN1, LIMITS) - stage_torque(NUMPY, x - h, PLAN1, LIMITS)) / (2 * h)
        assert slope == pytest.approx(k, rel=1e-6)


def test_stage_level_blends_between_stage_values():
    levels = [0.25, 5.0, 20.0, 50.0, 60.0]
    assert stage_level(NUMPY, 0.005, levels, LIMITS, 1e-3) == pytest.approx(0.25)
    assert stage_level(NUMPY, -0.3, levels, LIMITS, 1e-3) == pytest.approx(20.0)
    assert stage_level(NUMPY, LIMITS[1], levels, LIMITS, 1e-3) == pytest.approx(12.5)  # mid-blend
    x = np.linspace(0, 0.9, 200001)
    # no jumps: the steepest change is the cubic step's peak slope 1.5 dL/(2 blend)
    steepest = 1.5 * max(np.diff(levels)) / 2e-3 * (x[1] - x[0])
    assert np.abs(np.diff(stage_level(NUMPY, x, levels, LIMITS, 1e-3))).max() <= steepest * (1 + 1e-6)


def test_hysteresis_loop_dissipates_4_T_amplitude_per_cycle():
    """Slow sinusoidal relative rotation of amplitude X: the play element's loop encloses
    4 T_h (X - w) (parallelogram); with w = 1e-3 rad and X = 0.2 rad that is 4 T_h X within
    0.5 %, asserted to 1 %. The loop integral is computed independently here."""
    level, width, amplitude = 20.0, 1e-3, 0.2
    t = np.linspace(0.0, 3.0, 300001)  # three cycles, 1e5 samples per cycle
    x = amplitude * np.sin(2 * np.pi * t)
    anchor = np.empty_like(x)
    a = 0.0
    for i, xi in enumerate(x):
        a = play_update(xi, a, width)
        anchor[i] = a
    torque = hysteresis_torque(NUMPY, x, anchor, level, width)
    # work done by the element on the motion over the last two full cycles
    sl = slice(100000, None)
    dissipated = -np.sum(0.5 * (torque[sl][1:] + torque[sl][:-1]) * np.diff(x[sl])) / 2
    assert dissipated == pytest.approx(4 * level * (amplitude - width), rel=2e-3)
    assert dissipated == pytest.approx(4 * level * amplitude, rel=0.01)
    assert np.abs(torque).max() <= level + 1e-12
    # it really sticks at a reversal: the torque changes over 2w of travel, not instantly
    rev = np.argmax(x)  # first maximum
    after = (x[rev] - x[rev:rev + 20000]) < 2 * width
    assert np.ptp(torque[rev:rev + 20000][after]) == pytest.approx(2 * level, rel=1e-3)


def test_end_stop_only_beyond_max_angle():
    assert end_stop_torque(NUMPY, 0.5, 0.9, 1e5) == 0.0
    assert end_stop_torque(NUMPY, 0.91, 0.9, 1e5) == pytest.approx(-1e3)
    assert end_stop_torque(NUMPY, -0.91, 0.9, 1e5) == pytest.approx(1e3)


BASE = """
[rotor]
type = "dmf"
primary_inertia = 0.2
secondary_inertia = 0.08
speed_rpm = 300.0
[rotor.arc_spring]
stiffness = [44.1, 181.1]
stage_limits = [0.05]
hysteresis_torque = [1.0, 2.0]
"""


@pytest.mark.parametrize(
    "old, new, field, words",
    [
        ("stage_limits = [0.05]", "stage_limits = []", "rotor.arc_spring.stage_limits", "1 value"),
        ("stiffness = [44.1, 181.1]", "stiffness = [44.1, -181.1]", "rotor.arc_spring.stiffness", "> 0"),
        ("hysteresis_torque = [1.0, 2.0]", "hysteresis_torque = [1.0, 2.0, 3.0]", "rotor.arc_spring.hysteresis_torque", "one per stage"),
        ("primary_inertia = 0.2", "primary_inertia = 0", "rotor.primary_inertia", "> 0"),
        ("secondary_inertia = 0.08", "", "rotor.secondary_inertia", "missing"),
        ("stage_limits = [0.05]", "stage_limits = [0.05]\nmax_angle = 0.01", "rotor.arc_spring.max_angle", "beyond"),
        ("[rotor.arc_spring]", "[rotor.arcspring]", "rotor.arc", "arc_spring"),
        ("hysteresis_torque = [1.0, 2.0]", "hysteresis_torque = [1.0, 2.0]\nhysteresis_width = 0", "rotor.arc_spring.hysteresis_width", "> 0"),
    ],
)
def test_bad_dmf_fields(tmp_path, old, new, field, words):
    path = tmp_path / "m.toml"
    path.write_text(textwrap.dedent(BASE.replace(old, new)))
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert str(path) in str(info.value) and field in str(info.value) and words in str(info.value)


def test_good_dmf_file(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text(textwrap.dedent(BASE))
    rotor = cm.load_model(path).rotor
    assert rotor.type == "dmf" and rotor.arc_spring.levels == (1.0, 2.0)
    k, j1, j2 = 44.1, 0.2, 0.08
    assert rotor.omega0 == pytest.approx(math.sqrt(k * (j1 + j2) / (j1 * j2)), rel=1e-15)
