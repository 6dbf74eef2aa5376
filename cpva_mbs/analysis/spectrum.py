"""Amplitude spectra of rotor signals over a leakage-free steady window: in time at the nominal
speed, or in the rotor's own angle (order tracking) when the excitation follows the angle and the
mean speed has left the nominal one (docs/theory.md, "Orders in the rotor's angle")."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cpva_mbs.run.results import Result
from cpva_mbs.core.signals import (angle_line_spectrum, base_order, line_spectrum, order_key,  # noqa: F401 (public here too)
                              reference_channel, steady_window, window_speed)


@dataclass
class Spectrum:
    """Single-sided amplitude spectrum of one signal.

    Attributes
    ----------
    frequency : ndarray
        Hz.
    order : ndarray
        Frequency in multiples of the nominal rotor speed.
    amplitude : ndarray
        Single-sided amplitude (mean removed), in the signal's unit.
    window : (float, float)
        Start and end of the analysed window, s.
    periods : int
        Whole base periods in the window (no leakage at multiples of ``base_order``).
    base_order : float
    speed : float
        Nominal rotor speed, rad/s.
    label, unit : str
    reference : {"time", "angle"}
        ``"time"``: the window is whole base periods at the nominal speed and ``order`` is the
        frequency over the nominal speed. ``"angle"``: the signal was resampled onto the
        rotor's angle (order tracking); the window is whole base periods of that angle and
        ``order`` is cycles per revolution, ``frequency`` at the window's mean speed.
    mean_speed, speed_drift : float
        The window's mean speed of the reference angle and its change over the window,
        rad/s (NaN when not measured).
    """

    frequency: np.ndarray
    order: np.ndarray
    amplitude: np.ndarray
    window: tuple[float, float]
    periods: int
    base_order: float
    speed: float
    label: str = ""
    unit: str = "rad/s^2"
    reference: str = "time"
    mean_speed: float = float("nan")
    speed_drift: float = float("nan")

    def index_of_order(self, order: float) -> int:
        """Spectral line of ``order``; it must be a whole multiple of the base order."""
        k = order / self.base_order * self.periods
        if abs(k - round(k)) > 1e-6:
            raise ValueError(f"order {order} is not a multiple of the base order {self.base_order}")
        k = int(round(k))
        if k >= len(self.amplitude):
            raise ValueError(f"order {order} is above the Nyquist order {self.order[-1]:.4g}")
        return k

    def amplitude_at_order(self, order: float) -> float:
        """Amplitude at ``order`` (exact spectral line, no interpolation)."""
        return float(self.amplitude[self.index_of_order(order)])

    def harmonics(self, max_order: float) -> tuple[np.ndarray, np.ndarray]:
        """Orders ``k * base_order`` (k = 1, 2, ...) up to ``max_order`` and their amplitudes."""
        kmax = int(math.floor(max_order / self.base_order + 1e-9))
        lines = [self.index_of_order(k * self.base_order) for k in range(1, kmax + 1)]
        return np.array([k * self.base_order for k in range(1, kmax + 1)]), self.amplitude[lines]

    def plot(self, ax=None, *, max_order: float | None = None, hz_axis: bool = True, **kwargs):
        """Plot amplitude vs engine order (x = ``order``; Hz on a secondary axis on top, at the
        nominal speed). ``max_order`` limits the lines drawn; other keywords go to
        ``Axes.plot``. Returns the axes (:func:`cpva_mbs.plots.spectrum.plot_spectrum`)."""
        from cpva_mbs.plots.spectrum import plot_spectrum  # lazy: plots/ sits above analysis/

        return plot_spectrum(self, ax, max_order=max_order, hz_axis=hz_axis, **kwargs)


def spectrum_of(
    time: np.ndarray,
    signal: np.ndarray,
    *,
    speed: float,
    base: float,
    steady_from: float,
    label: str = "",
    unit: str = "rad/s^2",
) -> Spectrum:
    """Spectrum of ``signal`` sampled at ``time`` (s) over the steady window.

    The window is trimmed to whole periods of the base order at the nominal speed ``speed``
    (rad/s), the signal is resampled there by a cubic spline onto a uniform grid of at least
    the original density, its mean is removed and the single-sided amplitude ``2|X_k|/N`` is
    returned: every multiple of the base order falls exactly on a spectral line.
    """
    frequency, order, amplitude, window, count = line_spectrum(time, signal, speed=speed, base=base,
                                                               steady_from=steady_from)
    return Spectrum(frequency, order, amplitude, window, count, base, speed, label, unit)


def spectrum(
    result: Result,
    *,
    channel: str = "rotor",
    derivative: int = 2,
    steady_from: float | None = None,
    base: float | None = None,
    label: str | None = None,
    reference: str = "time",
    periods: int | None = None,
) -> Spectrum:
    """Spectrum of a result's channel (default: rotor angular acceleration, rad/s^2) over the
    steady window of its model.

    Parameters
    ----------
    reference : {"time", "angle"}
        ``"time"``: whole base periods at the nominal speed (:func:`spectrum_of`).
        ``"angle"``: the channel resampled onto the angle of the body the excitation acts on
        (a DMF's primary, else the rotor: :func:`cpva_mbs.core.signals.reference_channel`), whole
        base periods of that angle (:func:`cpva_mbs.core.signals.angle_line_spectrum`).
    periods : int, optional
        With ``reference = "angle"``: the number of base periods (default: all that start at
        or after the window's start).

    The spectrum carries the window's mean speed of the reference angle and its drift
    (:func:`cpva_mbs.core.signals.window_speed`, rad/s).
    """
    meta = result.meta
    start = steady_from if steady_from is not None else meta["steady_from"]
    b = base if base is not None else base_order(meta.get("excitation_orders", []))
    unit = {0: "rad", 1: "rad/s", 2: "rad/s^2"}[derivative]
    name = label if label is not None else meta.get("title", "")
    speed = meta["speed"]
    angle = result.channel(reference_channel(result.channels), 0)
    signal = result.channel(channel, derivative)
    if reference == "time":
        out = spectrum_of(result.time, signal, speed=speed, base=b, steady_from=start, label=name, unit=unit)
    elif reference == "angle":
        frequency, order, amplitude, window, count = angle_line_spectrum(
            result.time, angle, signal, speed=speed, base=b, steady_from=start, periods=periods)
        out = Spectrum(frequency, order, amplitude, window, count, b, speed, name, unit, reference="angle")
    else:
        raise ValueError(f"reference must be 'time' or 'angle', got {reference!r}")
    out.mean_speed, out.speed_drift = window_speed(result.time, angle, *out.window)
    return out
