"""Spectrum and attenuation index on synthetic signals with known content."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.analysis import base_order, order_key, spectrum_of, steady_window

SPEED = 875.0 * math.pi / 30


def test_base_order_and_keys():
    assert base_order([1.0, 2.0]) == 1.0
    assert base_order([2.0]) == 2.0
    assert base_order([1.5, 3.0]) == 1.5
    assert base_order([1.5, 2.0]) == 0.5
    assert order_key(1.0) == "1" and order_key(1.5) == "1.5" and order_key(2.0) == "2"


def test_window_is_whole_periods_ending_at_the_last_sample():
    t = np.arange(0, 10.0001, 1e-3)
    t0, t1, k = steady_window(t, 3.0, 0.7)
    assert t1 == pytest.approx(10.0) and k == 10 and t0 == pytest.approx(3.0)
    with pytest.raises(ValueError, match="shorter than one base period"):
        steady_window(t, 9.9, 0.7)


def test_known_amplitudes_are_recovered_without_leakage():
    """Tones at orders 1, 2 and 4.5 with a mean and a start transient: the amplitudes at the
    exact lines equal the synthesised ones within the cubic-spline resampling error,
    ~(omega dt)^4/384: 7e-8 at order 1, 3e-6 at order 2, 8e-5 at order 4.5."""
    dt = 1e-3
    t = np.arange(0, 20 + dt / 2, dt)
    w = SPEED
    y = 3.0 + 94.97 * np.sin(w * t + 0.3) + 4.7 * np.cos(2 * w * t) + 0.2 * np.sin(4.5 * w * t)
    y = y + 50 * np.exp(-2 * t)  # transient that has died out (1e-7) by the window
    s = spectrum_of(t, y, speed=w, base=0.5, steady_from=10.0)
    assert s.amplitude_at_order(1.0) == pytest.approx(94.97, rel=2e-7)
    assert s.amplitude_at_order(2.0) == pytest.approx(4.7, rel=6e-6)
    assert s.amplitude_at_order(4.5) == pytest.approx(0.2, rel=2e-4)
    # All other lines are empty: no leakage.
    mask = np.ones_like(s.amplitude, bool)
    for o in (1.0, 2.0, 4.5):
        mask[s.index_of_order(o)] = False
    assert s.amplitude[mask].max() < 1e-5
    assert s.frequency[s.index_of_order(1.0)] == pytest.approx(w / (2 * math.pi))
    with pytest.raises(ValueError, match="not a multiple"):
        s.amplitude_at_order(math.sqrt(2.0))  # never on a line of a whole-period window


def test_attenuation_index_of_eq9(tmp_path):
    """Eq. 9 on two synthetic results built from known amplitudes."""
    from cpva_mbs.analysis import attenuation
    from cpva_mbs.run.results import Result

    dt = 1e-3
    t = np.arange(0, 30 + dt / 2, dt)
    w = SPEED

    def result(a1, a2, title):
        acc = a1 * np.sin(w * t) + a2 * np.sin(2 * w * t)
        z = np.zeros((len(t), 1))
        meta = {"speed": w, "excitation_orders": [1.0], "steady_from": 15.0, "band_max_order": 4.0,
                "bins": "harmonics", "title": title, "status": "complete"}
        return Result(t, z, z, acc[:, None], ["rotor"], {"rotor": {"terms": [[0, 1.0]], "unit": "rad"}}, {}, meta)

    att = attenuation(result(0.5, 4.0, "with"), result(95.0, 0.0, "without"))
    assert att.orders[0].percent == pytest.approx(100 * (1 - 0.5 / 95), rel=1e-6)
    assert att.percent == pytest.approx(100 * (95 - 4.5) / 95, rel=1e-6)
    d = att.to_dict()
    assert set(d["order_amplitudes"]) == {"1"}
    fig = att.plot()
    fig.savefig(tmp_path / "a.png")
