"""The unison analysis on synthetic swings whose amplitude and phase spread are known
(docs/theory.md §11): ratios and phase differences are recovered exactly (to round-off, since
every excitation order falls on a spectral line of the whole-period window), the flag follows
the documented thresholds and pendula are grouped by design."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.analysis.unison import AMPLITUDE_TOLERANCE, PHASE_TOLERANCE_DEG, complex_lines, unison, unison_if_any
from cpva_mbs.components.morphologies import PointMassGroup
from cpva_mbs.run.results import Result
from cpva_mbs.core.signals import line_spectrum
from tests.helpers.group_models import group_model

SPEED = 2 * math.pi * 10.0  # rad/s: 10 rev/s


def _table(length=0.03, offset=0.0, swing0=0.0):
    return {"morphology": "point_mass", "count": 1, "mass": 0.5, "pivot_radius": 0.03, "length": length,
            "bearing_damping": 0.0, "angle_offset_deg": offset, "initial_swing": swing0}


def _result(swings, tables, orders=(1.0,), t_end=4.0, dt=1e-3, steady_from=2.0):
    """A result whose channel ``point_mass[g].0`` is ``swings[g](t)``, g = group index, of a
    model whose group g is read from ``tables[g]``."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    q = np.column_stack([np.zeros_like(t)] + [f(t) for f in swings])
    names = ["rotor"] + [f"point_mass[{g}].0" for g in range(len(swings))]
    channels = {n: {"terms": [[k, 1.0]], "unit": "rad"} for k, n in enumerate(names)}
    meta = {"speed": SPEED, "excitation_orders": list(orders), "steady_from": steady_from, "title": "synthetic",
            "status": "complete"}
    model = group_model(*(PointMassGroup.from_table(table) for table in tables), orders=orders)
    return Result(t, q, np.zeros_like(q), np.zeros_like(q), names, channels, {"swing": names[1:]}, meta, model=model)


def _wave(amplitude, phase, order=1.0, extra=0.0):
    return lambda t: amplitude * np.cos(order * SPEED * t + phase) + extra * np.cos(2 * order * SPEED * t)


def test_known_amplitude_and_phase_spread_recovered():
    amps = np.array([0.30, 0.33, 0.27, 0.30])
    phases = np.radians([0.0, 4.0, -2.0, 10.0])
    r = _result([_wave(a, p, extra=0.05) for a, p in zip(amps, phases)],
                [_table(offset=90.0 * k, swing0=0.01 * k) for k in range(4)])
    u = unison(r)
    mean = np.mean(amps * np.exp(1j * phases))  # the reference written here: mean complex amplitude
    assert u.sets == [[f"point_mass[{k}].0" for k in range(4)]], "placement fields do not change the design"
    assert np.allclose(u.amplitude[0], amps * np.exp(1j * phases), atol=1e-12), "complex amplitudes"
    assert np.allclose(u.ratio[0], amps / abs(mean), atol=1e-12)
    assert np.allclose(u.phase_deg[0], np.degrees(np.angle(np.exp(1j * phases) / (mean / abs(mean)))), atol=1e-9)
    assert u.amplitude_spread == pytest.approx(np.max(np.abs(amps / abs(mean) - 1)), abs=1e-12)
    assert u.phase_spread_deg > PHASE_TOLERANCE_DEG and not u.in_unison
    # the window is whole periods ending at the last sample: same as the spectrum's
    f, o, a, window, count = line_spectrum(r.time, r.channel("point_mass[1].0"), speed=SPEED, base=1.0,
                                           steady_from=2.0)
    assert u.window == pytest.approx(window) and abs(u.amplitude[0, 1]) == pytest.approx(a[count], abs=1e-12)
    d = u.to_dict()
    assert d["in_unison"] is False and d["pendula"]["point_mass[3].0"]["1"]["phase_deg"] == pytest.approx(
        u.phase_deg[0, 3])


def test_identical_pendula_are_in_unison_and_small_spread_within_tolerance():
    same = unison(_result([_wave(0.2, 0.7)] * 3, [_table(offset=120.0 * k) for k in range(3)]))
    assert same.in_unison and same.amplitude_spread < 1e-12 and same.phase_spread_deg < 1e-9
    # 2 % amplitude and 1 deg phase differences: inside the 5 % / 5 deg tolerances
    near = unison(_result([_wave(0.2, 0.0), _wave(0.204, math.radians(1.0))], [_table(), _table(offset=180.0)]))
    mean = abs(0.2 + 0.204 * np.exp(1j * math.radians(1.0))) / 2
    assert near.in_unison and near.amplitude_spread == pytest.approx(max(0.204 / mean - 1, 1 - 0.2 / mean), abs=1e-12)
    assert AMPLITUDE_TOLERANCE == 0.05 and PHASE_TOLERANCE_DEG == 5.0


def test_pendula_of_different_designs_are_compared_within_their_set():
    # two designs, each in unison with itself, with very different amplitudes from each other
    tables = [_table(0.03), _table(0.03, 180.0), _table(0.02), _table(0.02, 180.0)]
    r = _result([_wave(0.3, 0.0), _wave(0.3, 0.0), _wave(0.1, 1.0), _wave(0.1, 1.0)], tables)
    by_design = unison(r)
    assert len(by_design.sets) == 2 and by_design.in_unison
    by_morphology = unison(r, by="morphology")
    assert len(by_morphology.sets) == 1 and not by_morphology.in_unison


def test_cancelling_pendula_and_nothing_to_compare():
    # two pendula in anti-phase: the mean is zero, no reference phase: flagged, ratio infinite
    u = unison(_result([_wave(0.2, 0.0), _wave(0.2, math.pi)], [_table(), _table(offset=180.0)]))
    assert not u.in_unison and np.isinf(u.ratio).all()
    assert u.to_dict()["amplitude_spread"] is None and u.to_dict()["pendula"]["point_mass[0].0"]["1"]["ratio"] is None
    lone = _result([_wave(0.2, 0.0)], [_table()])
    assert unison_if_any(lone) is None
    with pytest.raises(ValueError, match="no two pendula"):
        unison(lone)


def test_phase_refers_to_time_zero_and_orders_must_be_lines():
    t = np.arange(0.0, 3.0, 1e-3)
    x = 0.4 * np.cos(2.0 * SPEED * t - 0.3)
    lines, window, count = complex_lines(t, x[:, None], speed=SPEED, base=1.0, steady_from=1.0, orders=[2.0])
    assert lines[0, 0] == pytest.approx(0.4 * np.exp(-0.3j), abs=1e-12)
    with pytest.raises(ValueError, match="not a multiple"):
        complex_lines(t, x[:, None], speed=SPEED, base=1.0, steady_from=1.0, orders=[1.5])


def test_plot(tmp_path):
    u = unison(_result([_wave(0.3, 0.0), _wave(0.25, 0.2)], [_table(), _table(offset=180.0)]))
    fig = u.plot()
    fig.savefig(tmp_path / "u.png")
    assert (tmp_path / "u.png").stat().st_size > 0 and len(fig.axes) == 3
