"""Signal windows and line spectra on plain arrays: the low-level part of the spectral analysis
(orders, the leakage-free steady window, the amplitude at each spectral line). Pure NumPy/SciPy;
:mod:`cpva_mbs.analysis.spectrum` wraps these into :class:`~cpva_mbs.analysis.spectrum.Spectrum`
objects, and results/guards/plots use them without importing the analysis layer."""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from scipy.interpolate import CubicSpline


def order_key(order: float) -> str:
    """An order as written in model files, without a trailing ".0": 1.0 -> "1", 1.5 -> "1.5"."""
    return f"{order:g}"


def base_order(orders) -> float:
    """Largest order of which every excitation order is a whole multiple (orders 1, 2 -> 1;
    1.5, 3 -> 1.5; 0.5, 1 -> 0.5). 1 when there are no orders."""
    fractions = [Fraction(o).limit_denominator(64) for o in orders]
    if not fractions:
        return 1.0
    # gcd of fractions: bring them to the common denominator lcm, take the gcd of numerators.
    lcm = 1
    for fr in fractions:
        lcm = lcm * fr.denominator // math.gcd(lcm, fr.denominator)
    g = 0
    for fr in fractions:
        g = math.gcd(g, fr.numerator * (lcm // fr.denominator))
    return g / lcm


def steady_window(time: np.ndarray, start: float, period: float) -> tuple[float, float, int]:
    """The window ``[t1 - K*period, t1]`` ending at the last sample ``t1`` with the largest
    whole number ``K`` of periods that starts at or after ``start`` (all times in s)."""
    t1 = float(time[-1])
    count = int(math.floor((t1 - start) / period + 1e-9))
    if count < 1:
        raise ValueError(
            f"the steady window from {start:.4g} s to {t1:.4g} s is shorter than one base period ({period:.4g} s)"
        )
    return t1 - count * period, t1, count


def window_samples(time: np.ndarray, signal: np.ndarray, *, speed: float, base: float, steady_from: float):
    """``signal`` (1-D, or 2-D with time on axis 0) resampled over the steady window of whole
    base periods (:func:`steady_window`) by a cubic spline onto a uniform grid of at least the
    original density, mean removed: ``(values, (t0, t1), periods)``; the window starts at t0 (s).
    The grid is what :func:`line_spectrum` transforms, so every multiple of the base order
    falls on a line."""
    period = 2.0 * math.pi / (speed * base)
    t0, t1, count = steady_window(time, steady_from, period)
    dt = float(np.median(np.diff(time)))
    per_period = int(math.ceil(period / dt - 1e-9))
    n = count * per_period
    grid = t0 + np.arange(n) * (t1 - t0) / n
    # Spline only over the window (plus a margin) to keep it cheap and local.
    i0 = max(int(np.searchsorted(time, t0)) - 4, 0)
    values = CubicSpline(time[i0:], signal[i0:], axis=0)(grid)
    return values - values.mean(axis=0), (t0, t1), count


def line_spectrum(time: np.ndarray, signal: np.ndarray, *, speed: float, base: float, steady_from: float):
    """Single-sided amplitude spectrum of ``signal`` sampled at ``time`` (s) over the steady window.

    The window is trimmed to whole periods of the base order at the nominal speed ``speed``
    (rad/s), the signal is resampled there by a cubic spline onto a uniform grid of at least
    the original density, its mean is removed and the single-sided amplitude ``2|X_k|/N`` is
    returned: every multiple of the base order falls exactly on a spectral line.

    Returns
    -------
    frequency (Hz), order (multiples of the speed), amplitude (the signal's unit) : ndarray
    window : (float, float)
        Start and end of the window, s.
    periods : int
        Whole base periods in the window.
    """
    values, (t0, t1), count = window_samples(time, signal, speed=speed, base=base, steady_from=steady_from)
    n = len(values)
    amplitude = 2.0 * np.abs(np.fft.rfft(values)) / n
    amplitude[0] = 0.0
    frequency = np.arange(len(amplitude)) / (t1 - t0)
    order = frequency * 2.0 * math.pi / speed
    return frequency, order, amplitude, (t0, t1), count


# -- analysis in the rotor's angle --------------------------------------------------------------
LEAKAGE_TOLERANCE = 1e-3
"""Largest relative error of a spectral line's amplitude (and of the band sums of %Att) that
the fixed-time spectrum may carry from a mean speed off the nominal one before the analysis
reads the lines in the rotor's angle instead (:func:`leakage_bound`)."""

SPEED_WARNING_FRACTION = 1e-3
"""Relative departure of the window's mean speed from the nominal one (0.1 %) beyond which
the analysis warns: the run is then not at the operating point its model names."""


def leakage_bound(max_order: float, revolutions: float, *, lines: int | None = None,
                  tolerance: float = LEAKAGE_TOLERANCE) -> float:
    """Largest relative speed departure ``|eps|`` (dimensionless) for which the fixed-time
    spectrum at the nominal speed reads every line up to ``max_order`` within ``tolerance``.

    A component of order n follows the rotor's angle: at the mean speed (1 + eps) Omega0 it
    lies at n (1 + eps) N cycles of a window of N nominal revolutions, delta = n eps N bins
    off the line k = n N the analysis reads. The rectangular window's kernel reads it there
    with the gain ``|sin(pi delta) / (pi delta)| = 1 - (pi delta)^2 / 6 + O(delta^4)``, so the
    amplitude is within ``tolerance`` while ``delta <= sqrt(6 tolerance) / pi`` (0.0247 bin
    for 1e-3). Summing all ``lines`` lines of the band (``bins = "all"``) also collects the
    leaked side lobes, ``|sin(pi delta)| / (pi |j - delta|)`` at j lines away, which add up to
    about ``2 delta (ln lines + 1)``: to first order in delta, so that sum stays within
    ``tolerance`` only while ``delta <= tolerance / (2 (ln lines + 1))``.

    Parameters
    ----------
    max_order : float
        Highest order read (the band's top), cycles per revolution.
    revolutions : float
        Window length in nominal revolutions, N.
    lines : int, optional
        Lines summed over the band (``bins = "all"``); None: only the harmonics (their lines
        are a base period's worth of bins apart, where the side lobes are negligible).
    tolerance : float
        Relative amplitude error allowed.

    Returns
    -------
    float
        ``delta_max / (max_order N)``, dimensionless.
    """
    if lines is None:
        delta = math.sqrt(6.0 * tolerance) / math.pi
    else:
        delta = tolerance / (2.0 * (math.log(max(int(lines), 1)) + 1.0))
    return delta / (float(max_order) * float(revolutions))


def window_speed(time: np.ndarray, angle: np.ndarray, t0: float, t1: float) -> tuple[float, float]:
    """Mean speed of ``angle`` (rad, sampled at ``time``, s) over ``[t0, t1]`` and its drift
    (rad/s): the mean is the angle turned over the duration; the drift is the speed's change
    over the window from the slope between the mean speeds of its two halves (a linear trend
    gives its exact change; a periodic ripple of whole periods in each half cancels)."""
    tm = 0.5 * (t0 + t1)
    a0, am, a1 = (float(np.interp(x, time, angle)) for x in (t0, tm, t1))
    mean = (a1 - a0) / (t1 - t0)
    first, second = (am - a0) / (tm - t0), (a1 - am) / (t1 - tm)
    drift = (second - first) / (0.5 * (t1 - t0)) * (t1 - t0)
    return mean, drift


def angle_window_samples(time: np.ndarray, angle: np.ndarray, signal: np.ndarray, *, speed: float, base: float,
                         steady_from: float, periods: int | None = None):
    """``signal`` (1-D, or 2-D with time on axis 0) resampled onto a uniform grid of the
    reference ``angle`` (rad) over whole base periods in that angle: the last ``periods`` base
    periods (2 pi / base rad each) ending at the last sample, by default as many as start at
    or after ``steady_from`` (s). The density is that of :func:`window_samples` at the nominal
    ``speed`` (rad/s); the time at each grid angle comes from a cubic spline of the time over
    the angle, the values from a cubic spline of the signal over the time; mean removed.

    Returns
    -------
    values : ndarray
    window : (float, float)
        Times of the window's first and last angle, s.
    periods : int
    angles : (float, float)
        The window's first and last angle, rad.
    """
    time, angle = np.asarray(time, float), np.asarray(angle, float)
    span = 2.0 * math.pi / base
    a1 = float(angle[-1])
    a_start = float(np.interp(steady_from, time, angle))
    count = int(math.floor((a1 - a_start) / span + 1e-9)) if periods is None else int(periods)
    if count < 1:
        raise ValueError(f"the steady window from {steady_from:.4g} s to {time[-1]:.4g} s turns the rotor by less "
                         f"than one base period ({span:.4g} rad)")
    a0 = a1 - count * span
    # splines from 4 samples before the window's start on, as window_samples reads them
    i0 = max(int(np.searchsorted(time, min(steady_from, float(np.interp(a0, angle, time))))) - 4, 0)
    if a0 < angle[i0] or not np.all(np.diff(angle[i0:]) > 0):
        raise ValueError("the rotor's angle does not increase steadily over the steady window: its orders cannot "
                         "be read in its angle")
    dt = float(np.median(np.diff(time)))
    per_period = int(math.ceil(2.0 * math.pi / (speed * base) / dt - 1e-9))
    n = count * per_period
    grid = a0 + np.arange(n) * (a1 - a0) / n
    times = CubicSpline(angle[i0:], time[i0:])(np.append(grid, a1))
    values = CubicSpline(time[i0:], signal[i0:], axis=0)(times[:-1])
    return values - values.mean(axis=0), (float(times[0]), float(time[-1])), count, (a0, a1)


def angle_line_spectrum(time: np.ndarray, angle: np.ndarray, signal: np.ndarray, *, speed: float, base: float,
                        steady_from: float, periods: int | None = None):
    """Single-sided amplitude spectrum of ``signal`` over whole base periods of the reference
    ``angle`` (order tracking, :func:`angle_window_samples`): line k is order ``k base /
    periods`` of that angle, so every multiple of the base order falls exactly on a line
    whatever the speed did. Returns what :func:`line_spectrum` returns, the frequency at the
    window's mean speed (Hz), the orders in the reference angle."""
    values, (t0, t1), count, (a0, a1) = angle_window_samples(time, angle, signal, speed=speed, base=base,
                                                             steady_from=steady_from, periods=periods)
    n = len(values)
    amplitude = 2.0 * np.abs(np.fft.rfft(values)) / n
    amplitude[0] = 0.0
    order = np.arange(len(amplitude)) * base / count
    frequency = order * (a1 - a0) / (t1 - t0) / (2.0 * math.pi)
    return frequency, order, amplitude, (t0, t1), count


def reference_channel(channels) -> str:
    """The channel whose angle an angle-referenced excitation follows: the excited body's
    (``"primary"``: a DMF's or a driveline's), else the ``"rotor"``."""
    return "primary" if "primary" in channels else "rotor"
