"""Attenuation of the rotor's angular acceleration by the absorbers (the paper's eq. 9)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cpva_mbs.analysis.spectrum import Spectrum, order_key, spectrum
from cpva_mbs.results import Result


@dataclass
class OrderAttenuation:
    """Rotor acceleration amplitude at one excitation order with and without absorbers
    (rad/s^2) and the order-wise attenuation ``100 (1 - with/without)`` (%)."""

    order: float
    with_absorbers: float
    without_absorbers: float

    @property
    def percent(self) -> float:
        if self.without_absorbers == 0:
            return float("nan")
        return 100.0 * (1.0 - self.with_absorbers / self.without_absorbers)


@dataclass
class Attenuation:
    """How much the absorbers reduce the rotor's angular acceleration.

    Attributes
    ----------
    percent : float
        The paper's index %Att = (sum A_without - sum A_with) / sum A_without * 100 over the
        band, %.
    band : (float, float)
        Orders included: (0, band_max_order].
    bins : str
        ``"harmonics"``: only the multiples of the base order; ``"all"``: every line.
    orders : list of OrderAttenuation
        One entry per excitation order.
    harmonic_orders, harmonic_with, harmonic_without : ndarray
        All multiples of the base order in the band and their amplitudes (rad/s^2).
    spectrum_with, spectrum_without : Spectrum
    time, acceleration_with, acceleration_without : ndarray
        Rotor acceleration histories (s, rad/s^2), kept for the time-history plot.
    max_swing_rad : float
        Largest |swing| of any pendulum over the steady window, rad.
    max_swing_total_rad : float
        Largest |swing| over the whole run (ramp included), rad.
    """

    percent: float
    band: tuple[float, float]
    bins: str
    orders: list[OrderAttenuation]
    harmonic_orders: np.ndarray
    harmonic_with: np.ndarray
    harmonic_without: np.ndarray
    spectrum_with: Spectrum
    spectrum_without: Spectrum
    time: np.ndarray = field(repr=False)
    acceleration_with: np.ndarray = field(repr=False)
    time_without: np.ndarray = field(repr=False)
    acceleration_without: np.ndarray = field(repr=False)
    max_swing_rad: float = float("nan")
    max_swing_total_rad: float = float("nan")
    title: str = ""

    def order_amplitudes(self) -> dict[str, dict[str, float]]:
        """``{"1": {"with": .., "without": .., "attenuation_percent": ..}, ...}`` (rad/s^2, %)."""
        return {
            order_key(o.order): {
                "with": o.with_absorbers,
                "without": o.without_absorbers,
                "attenuation_percent": o.percent,
            }
            for o in self.orders
        }

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        t0, t1 = self.spectrum_with.window
        return {
            "attenuation_percent": self.percent,
            "order_amplitudes": self.order_amplitudes(),
            "band_orders": list(self.band),
            "bins": self.bins,
            "window_s": [t0, t1],
            "window_periods": self.spectrum_with.periods,
            "harmonics": {
                order_key(o): {"with": float(w), "without": float(wo)}
                for o, w, wo in zip(self.harmonic_orders, self.harmonic_with, self.harmonic_without)
            },
            "max_swing_rad": self.max_swing_rad,
            "max_swing_total_rad": self.max_swing_total_rad,
        }

    def table(self) -> str:
        """A readable text table."""
        t0, t1 = self.spectrum_with.window
        lines = [
            f"{self.title}",
            f"steady window {t0:.3f}-{t1:.3f} s ({self.spectrum_with.periods} base periods), "
            f"band orders (0, {self.band[1]:g}], bins: {self.bins}",
            f"{'order':>7} {'without [rad/s^2]':>18} {'with [rad/s^2]':>15} {'attenuation':>12}",
        ]
        for o in self.orders:
            lines.append(f"{order_key(o.order):>7} {o.without_absorbers:18.4f} {o.with_absorbers:15.4f} {o.percent:11.2f}%")
        for o, w, wo in zip(self.harmonic_orders, self.harmonic_with, self.harmonic_without):
            if any(abs(o - x.order) < 1e-9 for x in self.orders):
                continue
            if max(w, wo) > 1e-3 * max(self.harmonic_without.max(initial=0), 1e-300):
                lines.append(f"{order_key(o):>7} {wo:18.4f} {w:15.4f}   (harmonic)")
        lines.append(f"%Att (eq. 9) = {self.percent:.2f} %   max swing (steady) = {self.max_swing_rad:.4f} rad")
        return "\n".join(lines)

    def plot(self, *, max_order: float | None = None):
        """Figure in the style of the paper's Figs 13-18: rotor acceleration vs time and its
        spectrum, with and without absorbers. Returns the matplotlib figure."""
        import matplotlib.pyplot as plt

        fig, (ax_t, ax_f) = plt.subplots(2, 1, figsize=(8, 6.5))
        ax_t.plot(self.time_without, self.acceleration_without, lw=0.6, color="0.55", label="without absorbers")
        ax_t.plot(self.time, self.acceleration_with, lw=0.6, color="C0", label="with absorbers")
        ax_t.set_xlabel("time [s]")
        ax_t.set_ylabel("rotor acceleration [rad/s$^2$]")
        ax_t.grid(True, alpha=0.3)
        ax_t.legend(loc="upper right", fontsize=8)
        top = max_order if max_order is not None else self.band[1] * 1.1
        self.spectrum_without.plot(ax_f, max_order=top, color="0.55", label="without absorbers")
        self.spectrum_with.plot(ax_f, max_order=top, color="C0", label="with absorbers")
        ax_f.set_title(f"steady window {self.spectrum_with.window[0]:.2f}-{self.spectrum_with.window[1]:.2f} s", fontsize=9)
        ax_f.legend(loc="upper right", fontsize=8)
        fig.suptitle(f"{self.title}: %Att = {self.percent:.1f} %", fontsize=11)
        fig.tight_layout()
        return fig


def attenuation(
    with_absorbers: Result,
    without_absorbers: Result,
    *,
    steady_from: float | None = None,
    band_max_order: float | None = None,
    bins: str | None = None,
) -> Attenuation:
    """Compare the rotor acceleration of a run with absorbers against its baseline.

    Both results must come from the same excitation; the window (``steady_from``, s), band
    and bins default to the with-absorbers model's analysis settings.
    """
    meta = with_absorbers.meta
    if [float(o) for o in meta.get("excitation_orders", [])] != [
        float(o) for o in without_absorbers.meta.get("excitation_orders", [])
    ]:
        raise ValueError("the two results have different excitation orders; they cannot be compared")
    orders = [float(o) for o in meta.get("excitation_orders", [])]
    if not orders:
        raise ValueError("the model has no excitation: attenuation is undefined")
    start = steady_from if steady_from is not None else meta["steady_from"]
    band = band_max_order if band_max_order is not None else meta["band_max_order"]
    bins = bins or meta.get("bins", "harmonics")
    if bins not in ("harmonics", "all"):
        raise ValueError(f"bins must be 'harmonics' or 'all', got {bins!r}")
    s_with = spectrum(with_absorbers, steady_from=start, label="with absorbers")
    s_without = spectrum(without_absorbers, steady_from=start, label="without absorbers")
    if s_with.periods != s_without.periods or not np.isclose(s_with.window[1], s_without.window[1]):
        raise ValueError("the two results have different end times; simulate both for the same time")
    h_orders, h_with = s_with.harmonics(band)
    _, h_without = s_without.harmonics(band)
    if bins == "harmonics":
        total_with, total_without = h_with.sum(), h_without.sum()
    else:
        mask = (s_with.order > 0) & (s_with.order <= band + 1e-9)
        total_with, total_without = s_with.amplitude[mask].sum(), s_without.amplitude[mask].sum()
    percent = 100.0 * (total_without - total_with) / total_without
    per_order = [
        OrderAttenuation(o, s_with.amplitude_at_order(o), s_without.amplitude_at_order(o)) for o in orders
    ]
    swing = with_absorbers.swing
    steady = with_absorbers.time >= s_with.window[0]
    max_swing = float(np.abs(swing[steady]).max()) if swing.size else 0.0
    max_total = float(np.abs(swing).max()) if swing.size else 0.0
    return Attenuation(
        percent=float(percent),
        band=(0.0, float(band)),
        bins=bins,
        orders=per_order,
        harmonic_orders=h_orders,
        harmonic_with=h_with,
        harmonic_without=h_without,
        spectrum_with=s_with,
        spectrum_without=s_without,
        time=with_absorbers.time,
        acceleration_with=with_absorbers.rotor_acceleration,
        time_without=without_absorbers.time,
        acceleration_without=without_absorbers.rotor_acceleration,
        max_swing_rad=max_swing,
        max_swing_total_rad=max_total,
        title=meta.get("title", ""),
    )
