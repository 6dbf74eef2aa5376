"""Order tracking: signals resampled to crank angle, order amplitudes per crank-angle window.

A run-up sweeps the engine speed, so the fixed-time spectrum of :mod:`.spectrum` smears every
order over a band. Order tracking resamples the signal onto a uniform grid of the reference
(crank) angle instead; over a window of N whole revolutions an order k that is a multiple of
1/N is then exactly periodic, and its single-sided amplitude is
``A_k = |2/M sum_j s_j exp(-i k theta_j)|`` (M samples, window start excluded from the end).
No trend is removed: over whole revolutions a constant level is orthogonal to every order, but
a fitted linear trend is not (removing it would take 15 % off a sine of order 2); a slow trend
of the signal leaks into order k by about its change over the window / (pi k).
Time and speed of a window are those at its centre and its mean speed.

The resampling is by cubic splines (the time at each grid angle from the time over the angle,
each signal from its values over the time). Linear interpolation would read an order of
angular frequency w = n Omega sampled every h with the mean gain ``1 - (w h)^2 / 12``: 3.2e-3
low at order 1, 1500 rpm, h = 1.25 ms. The not-a-knot cubic spline's error is of fourth order
in w h; on a chirp at the shipped run-up steps (w h up to 0.25) the order amplitude is within
1e-5 of the signal's (tests/unit/analysis/test_angle_orders.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from cpva_mbs.core.units import RAD_S_TO_RPM


def resample_to_angle(time: np.ndarray, angle: np.ndarray, signals: Sequence[np.ndarray], samples_per_revolution: int):
    """Resample ``signals`` (sampled at ``time``, s) onto a uniform grid of the reference
    ``angle`` (rad, increasing where the engine turns forward).

    Only the part after the angle last fell below its starting value is used, and the angle
    is made non-decreasing (a crank rocking back at standstill is not a revolution).
    The time at each grid angle comes from a cubic spline of the time over the (strictly
    increasing) angle, or a monotone (PCHIP) one where the angle stood still so that the
    cubic would not be monotone; each signal from a cubic spline over the time (linear where
    the time does not increase strictly).

    Returns
    -------
    theta : ndarray
        Uniform angle grid, rad (spacing 2 pi / samples_per_revolution).
    t : ndarray
        Time at each grid angle, s.
    resampled : list of ndarray
    """
    time, angle = np.asarray(time, float), np.asarray(angle, float)
    if time.ndim != 1 or angle.shape != time.shape or len(time) < 2:
        raise ValueError("resample_to_angle: time and angle must be 1-D arrays of the same length >= 2")
    if samples_per_revolution < 4:
        raise ValueError("resample_to_angle: samples_per_revolution must be >= 4")
    monotone = np.maximum.accumulate(angle)
    spacing = 2.0 * math.pi / samples_per_revolution
    if monotone[-1] - monotone[0] < spacing:
        raise ValueError("resample_to_angle: the reference angle does not advance")
    theta = np.arange(monotone[0], monotone[-1], spacing)
    # strictly increasing support for the interpolation: drop the flat (rocking) stretches
    keep = np.concatenate(([True], np.diff(monotone) > 0))
    support, at = monotone[keep], time[keep]
    if len(support) >= 4:
        t = CubicSpline(support, at)(theta)
        if np.any(np.diff(t) < 0):
            t = PchipInterpolator(support, at)(theta)
    else:
        t = np.interp(theta, support, at)
    if len(time) >= 4 and np.all(np.diff(time) > 0):
        return theta, t, [CubicSpline(time, np.asarray(s, float), axis=0)(t) for s in signals]
    return theta, t, [np.interp(t, time, np.asarray(s, float)) for s in signals]


@dataclass
class OrderTrack:
    """Order amplitudes over crank-angle windows.

    Attributes
    ----------
    time : ndarray
        Window centre, s.
    speed_rpm : ndarray
        Mean speed of the reference over the window, rpm.
    orders : tuple of float
    amplitude : ndarray, shape (windows, orders)
        Single-sided amplitude of each order, signal units.
    window_revolutions : float
    label : str
    unit : str
    """

    time: np.ndarray
    speed_rpm: np.ndarray
    orders: tuple[float, ...]
    amplitude: np.ndarray
    window_revolutions: float
    label: str = ""
    unit: str = ""

    def order(self, order: float) -> np.ndarray:
        """Amplitude history of ``order``."""
        for k, o in enumerate(self.orders):
            if abs(o - order) < 1e-9:
                return self.amplitude[:, k]
        raise KeyError(f"order {order} was not tracked; tracked: {list(self.orders)}")

    def plot(self, ax: Any = None, *, against: str = "time", order: float | None = None) -> Any:
        """Amplitude vs ``"time"`` (s) or ``"speed"`` (rpm); all orders unless ``order``
        (:func:`cpva_mbs.plots.startup.plot_order_track`). Returns the Axes."""
        from cpva_mbs.plots.startup import plot_order_track  # lazy: plots/ sits above analysis/

        return plot_order_track(self, ax, against=against, order=order)


def window_starts(n_samples: int, samples_per_revolution: int, window_revolutions: float, hop_revolutions: float):
    """Start indices and the length (samples) of the crank-angle windows."""
    length = int(round(window_revolutions * samples_per_revolution))
    hop = max(1, int(round(hop_revolutions * samples_per_revolution)))
    if length < 4:
        raise ValueError("window too short: raise window_revolutions or samples_per_revolution")
    return np.arange(0, n_samples - length + 1, hop), length


def order_track(
    time: np.ndarray,
    angle: np.ndarray,
    signal: np.ndarray,
    orders: Sequence[float] = (2.0,),
    *,
    window_revolutions: float = 1.0,
    hop_revolutions: float = 0.125,
    samples_per_revolution: int = 256,
    label: str = "",
    unit: str = "",
) -> OrderTrack:
    """Track ``orders`` of ``signal`` against the reference ``angle`` (rad).

    Parameters
    ----------
    time : ndarray
        s.
    angle : ndarray
        Reference (crank) angle, rad.
    signal : ndarray
        Any signal sampled at ``time`` (e.g. angular acceleration, rad/s^2).
    orders : sequence of float
        Orders (cycles per revolution of the reference); exact (no leakage) for multiples of
        1 / window_revolutions.
    window_revolutions, hop_revolutions : float
        Window length and spacing in revolutions of the reference.
    samples_per_revolution : int
        Angle resolution of the resampling (>= 4 x the highest order).
    """
    orders = tuple(float(o) for o in orders)
    if any(o <= 0 for o in orders) or not orders:
        raise ValueError("order_track: orders must be > 0")
    if samples_per_revolution < 4 * max(orders):
        raise ValueError("order_track: samples_per_revolution must be >= 4 x the highest order")
    theta, t, (values,) = resample_to_angle(time, angle, [signal], samples_per_revolution)
    starts, length = window_starts(len(theta), samples_per_revolution, window_revolutions, hop_revolutions)
    if not len(starts):
        raise ValueError("order_track: the signal covers less than one window")
    index = starts[:, None] + np.arange(length)[None, :]
    block = values[index]
    phase = theta[index]
    amplitude = np.empty((len(starts), len(orders)))
    for k, order in enumerate(orders):
        amplitude[:, k] = 2.0 / length * np.abs((block * np.exp(-1j * order * phase)).sum(axis=1))
    centre_t = t[starts + length // 2]
    duration = t[starts + length - 1] - t[starts]
    speed = (theta[starts + length - 1] - theta[starts]) / np.maximum(duration, 1e-12) * RAD_S_TO_RPM
    return OrderTrack(centre_t, speed, orders, amplitude, window_revolutions, label, unit)
