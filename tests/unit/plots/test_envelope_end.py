"""The per-period envelope (:func:`cpva_mbs.plots.common.envelope`) of a signal with a known
constant amplitude holds that amplitude in every bin up to the run's end: the incomplete last
period joins the bin before it, so no bin is shorter than a period."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.plots.common import envelope

PERIOD = 0.05  # s
SAMPLES = 200  # per period


@pytest.mark.parametrize("tail", [0.0, 0.3, 0.5, 0.7, 0.99])
@pytest.mark.parametrize("phase", [0.0, 1.1, 2.5, 4.0])
def test_a_constant_amplitude_stays_constant_to_the_last_bin(tail, phase):
    """A sine of amplitude 2 sampled 200 times per period: each bin that spans a whole
    period holds a sample within half a step of each crest, i.e. at least 2 cos(pi / 200);
    the runs end a fraction ``tail`` of a period after a whole number of periods."""
    amplitude, dt = 2.0, PERIOD / SAMPLES
    n = int(round((20 + tail) * SAMPLES))
    t = np.arange(n + 1) * dt
    signal = amplitude * np.sin(2.0 * math.pi * t / PERIOD + phase)
    env = envelope(t, signal, PERIOD)
    floor = amplitude * math.cos(math.pi / SAMPLES)
    assert np.all(env.upper >= floor - 1e-12) and np.all(env.lower <= -floor + 1e-12), (env.upper[-2:], env.lower[-2:])
    assert np.all(env.upper <= amplitude) and np.all(env.lower >= -amplitude)
    width = env.right - env.left
    assert np.all(width >= PERIOD * (1 - 1e-9)) and width[-1] < 2.0 * PERIOD
    assert env.right[-1] == t[-1] and len(env.left) == 20  # 20 whole periods, the tail inside the last


def test_every_sample_is_inside_its_bin_and_a_short_record_is_one_bin():
    t = np.linspace(0.0, 0.7 * PERIOD, 50)
    signal = np.cos(2.0 * math.pi * t / PERIOD)
    env = envelope(t, signal, PERIOD)
    assert len(env.left) == 1 and env.upper[0] == signal.max() and env.lower[0] == signal.min()
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0.0, 7.4 * PERIOD, 500))
    signal = rng.normal(size=500)
    env = envelope(t, signal, PERIOD)
    k = np.clip(np.searchsorted(env.left, t, side="right") - 1, 0, len(env.left) - 1)
    assert np.all(env.lower[k] <= signal) and np.all(signal <= env.upper[k])
    for j in range(len(env.left)):
        assert signal[k == j].max() == env.upper[j] and signal[k == j].min() == env.lower[j]
