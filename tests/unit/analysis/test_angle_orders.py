"""Orders in the rotor's angle: the leakage bound, the angle-referenced line spectrum and the
run-up resampling, on synthetic signals whose order content is known exactly."""
from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs.analysis import run_up_orders
from cpva_mbs.core.signals import angle_line_spectrum, leakage_bound, line_spectrum, window_speed
from cpva_mbs.core.units import RAD_S_TO_RPM

from tests.helpers.chirp import Chirp

MODELS = Path(__file__).resolve().parents[3] / "models" / "operating_range"


def _drifting(eps: float, drift: float = 0.0, *, speed=100.0, dt=2e-4, end=4.0):
    """A rotor turning at (1 + eps) speed (rad/s) on average, its speed changing linearly by
    ``drift`` (relative) over the run: ``(t, theta, w)``."""
    t = np.arange(0.0, end + dt / 2, dt)
    a = drift * speed / end
    w0 = speed * (1.0 + eps) - 0.5 * a * end
    return t, w0 * t + 0.5 * a * t * t, w0 + a * t


def test_the_leakage_bound_is_the_sinc_gain_of_the_offset_line():
    """A sine of order n in the angle of a rotor at (1 + eps) Omega0, read at the nominal
    line over N revolutions: at eps = bound the line is low by the tolerance (1e-3; the
    sinc's next term makes it 1e-3 (1 - (pi delta)^2 / 20) = 0.99997e-3), at half the bound
    by a quarter of it. The bound's promise is one-sided: the loss never exceeds it. The sinc
    neglects the line's negative-frequency image and the sampled window, which take 3.0 % and
    4.4 % off the loss here (measured), so the loss is demanded within 5 % below the sinc's."""
    speed, n, start = 100.0, 4.0, 1.0
    t, theta, _ = _drifting(0.0)
    *_, revolutions = line_spectrum(t, np.sin(n * theta), speed=speed, base=1.0, steady_from=start)
    bound = leakage_bound(n, revolutions)
    assert bound == pytest.approx(math.sqrt(6e-3) / (math.pi * n * revolutions))
    for fraction, loss in ((1.0, 1e-3), (0.5, 0.25e-3)):
        t, theta, _ = _drifting(fraction * bound)
        _, order, amp, _, periods = line_spectrum(t, np.sin(n * theta), speed=speed, base=1.0, steady_from=start)
        assert periods == revolutions
        measured = 1.0 - amp[int(round(n * periods))]
        assert 0.95 * loss <= measured <= loss, (fraction, measured, loss)


def test_all_lines_bound_covers_the_side_lobes():
    """Summing every line of the band also sums the off-line component's side lobes: at the
    ``bins = "all"`` bound the band's sum is within the tolerance of the amplitude (4e-4: the
    bound's ln(lines) + 1 overstates the side lobes' sum a little), where the harmonics-only
    bound, 120 times larger, lets it exceed it (by 13 %)."""
    speed, n, start = 100.0, 2.0, 1.0
    band = 4.0
    t, theta, _ = _drifting(0.0)
    _, order, amp, _, periods = line_spectrum(t, np.sin(n * theta), speed=speed, base=1.0, steady_from=start)
    lines = int(np.count_nonzero((order > 0) & (order <= band + 1e-9)))
    for bound, within in ((leakage_bound(band, periods, lines=lines), True), (leakage_bound(band, periods), False)):
        t, theta, _ = _drifting(bound)
        _, order, amp, _, _ = line_spectrum(t, np.sin(n * theta), speed=speed, base=1.0, steady_from=start)
        total = amp[(order > 0) & (order <= band + 1e-9)].sum()
        assert bool(abs(total - 1.0) <= 1e-3) is within, total


def test_the_angle_spectrum_of_a_constant_speed_is_the_time_spectrum():
    """With theta = Omega0 t exactly, the angle grid is the time grid: the lines agree with
    :func:`line_spectrum` to 1e-9 of the largest."""
    speed = 2.0 * math.pi * 10.0
    t = np.arange(0.0, 3.0, 3e-4)
    theta = speed * t
    signal = 3.0 * np.sin(2.0 * theta + 0.4) + 0.2 * np.cos(4.0 * theta) + 0.05 * np.sin(1.0 * theta)
    kw = {"speed": speed, "base": 1.0, "steady_from": 1.0}
    f_t, o_t, a_t, w_t, p_t = line_spectrum(t, signal, **kw)
    f_a, o_a, a_a, w_a, p_a = angle_line_spectrum(t, theta, signal, **kw)
    assert p_a == p_t and w_a == pytest.approx(w_t, abs=1e-9)
    np.testing.assert_allclose(o_a, o_t, rtol=1e-12)
    np.testing.assert_allclose(f_a, f_t, rtol=1e-9)
    np.testing.assert_allclose(a_a, a_t, rtol=0, atol=1e-9 * a_t.max())


def test_the_angle_spectrum_reads_a_drifting_rotor_exactly():
    """A signal periodic in the angle of a rotor 2 % slow and slowing by 3 % over the run:
    the angle spectrum reads its orders to 1e-6; the nominal lines miss them by far more."""
    speed = 100.0
    t, theta, w = _drifting(-0.02, drift=-0.03, speed=speed)
    signal = 2.0 * np.sin(2.0 * theta + 0.3) + 0.5 * np.sin(3.0 * theta)
    kw = {"speed": speed, "base": 1.0, "steady_from": 1.0}
    _, order, amp, (t0, t1), periods = angle_line_spectrum(t, theta, signal, **kw)
    assert theta[-1] - np.interp(t0, t, theta) == pytest.approx(2 * math.pi * periods)
    for o, a in ((2.0, 2.0), (3.0, 0.5)):
        assert amp[int(round(o * periods))] == pytest.approx(a, abs=1e-6)
    _, order_t, amp_t, _, periods_t = line_spectrum(t, signal, **kw)
    assert abs(amp_t[int(round(2.0 * periods_t))] - 2.0) > 0.1


def test_window_speed_gives_the_mean_and_the_change_of_a_linear_sweep():
    """The mean speed over [t0, t1] is the angle turned over the time; for a linear sweep the
    drift is the speed's change (exact), a ripple of whole periods in each half cancels."""
    t, theta, w = _drifting(0.01, drift=0.04)
    ripple = 1e-4 * np.sin(2.0 * math.pi * 50.0 * t)  # 50 Hz: whole periods in each half of [1, 3]
    mean, drift = window_speed(t, theta + ripple, 1.0, 3.0)
    assert mean == pytest.approx(np.interp(2.0, t, w), rel=1e-9)
    assert drift == pytest.approx(np.interp(3.0, t, w) - np.interp(1.0, t, w), rel=1e-6)


def _shipped_steps():
    """(model file, step s, top speed rad/s, order) of the shipped run-ups with a step: their
    highest excitation order, and order 2 on the order-1 point-mass run-up whose step is set to
    resolve it."""
    cases = []
    for name in ("cs_conv_order1_run_up", "pm_order1_run_up", "four_cylinder_dmf_run_up"):
        data = tomllib.loads((MODELS / f"{name}.toml").read_text())
        step = float(data["simulation"]["step"])
        top = max(data["run_up"]["start_rpm"], data["run_up"]["end_rpm"]) / RAD_S_TO_RPM
        orders = [float(o) for o in data["excitation"]["orders"]]
        cases.append((name, step, top, max(orders)))
        if name == "pm_order1_run_up":
            cases.append((name, step, top, 2.0))
    return cases


@pytest.mark.parametrize("name, step, top, order", _shipped_steps())
def test_run_up_order_amplitude_is_unbiased_at_the_shipped_steps(name, step, top, order):
    """A chirp up to the run-up's top speed, sampled at its step, holding order n with unit
    amplitude: every tracked amplitude is within 1e-5 of 1 (cubic resampling; linear
    interpolation reads (n Omega h)^2 / 12 low, 3.3e-4 to 5.3e-3 here)."""
    assert (order * top * step) ** 2 / 12 > 1e-4  # a linear resampling would fail the case
    chirp = Chirp(lambda theta, w: np.sin(order * theta + 0.3), w0=0.6 * top, w1=top, duration=6.0, dt=step,
                  orders=(order,))
    out = run_up_orders(chirp, (order,), start=0.0)
    np.testing.assert_allclose(out.order(order), 1.0, rtol=0, atol=1e-5)
