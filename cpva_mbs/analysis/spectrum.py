"""Amplitude spectra of rotor signals over a leakage-free steady window."""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy.interpolate import CubicSpline

from cpva_mbs.results import Result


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
        ``Axes.plot``. Returns the axes."""
        import matplotlib.pyplot as plt

        from cpva_mbs.plots.common import add_hz_axis, order_axis_label, unit_label

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3.5))
        mask = slice(None)
        if max_order is not None:
            mask = self.order <= max_order
        ax.plot(self.order[mask], self.amplitude[mask], label=kwargs.pop("label", self.label), **kwargs)
        ax.set_xlabel(order_axis_label(self.speed))
        ax.set_ylabel(f"amplitude [{unit_label(self.unit)}]")
        ax.grid(True, alpha=0.3)
        if hz_axis:
            add_hz_axis(ax, self.speed)
        return ax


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
    period = 2.0 * math.pi / (speed * base)
    t0, t1, count = steady_window(time, steady_from, period)
    dt = float(np.median(np.diff(time)))
    per_period = int(math.ceil(period / dt - 1e-9))
    n = count * per_period
    grid = t0 + np.arange(n) * (t1 - t0) / n
    # Spline only over the window (plus a margin) to keep it cheap and local.
    i0 = max(int(np.searchsorted(time, t0)) - 4, 0)
    spline = CubicSpline(time[i0:], signal[i0:])
    values = spline(grid)
    values = values - values.mean()
    amplitude = 2.0 * np.abs(np.fft.rfft(values)) / n
    amplitude[0] = 0.0
    frequency = np.arange(len(amplitude)) / (t1 - t0)
    order = frequency * 2.0 * math.pi / speed
    return Spectrum(frequency, order, amplitude, (t0, t1), count, base, speed, label, unit)


def spectrum(
    result: Result,
    *,
    channel: str = "rotor",
    derivative: int = 2,
    steady_from: float | None = None,
    base: float | None = None,
    label: str | None = None,
) -> Spectrum:
    """Spectrum of a result's channel (default: rotor angular acceleration, rad/s^2) over the
    steady window of its model (see :func:`spectrum_of`)."""
    meta = result.meta
    start = steady_from if steady_from is not None else meta["steady_from"]
    b = base if base is not None else base_order(meta.get("excitation_orders", []))
    unit = {0: "rad", 1: "rad/s", 2: "rad/s^2"}[derivative]
    return spectrum_of(
        result.time,
        result.channel(channel, derivative),
        speed=meta["speed"],
        base=b,
        steady_from=start,
        label=label if label is not None else meta.get("title", ""),
        unit=unit,
    )
