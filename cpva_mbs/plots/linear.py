"""Figures of the linear analysis (:mod:`cpva_mbs.analysis.linear`): mode shapes, the Campbell
diagram, forced and closed-form two-inertia responses, the tuning and configuration
comparisons. Each function draws one analysis object's own data (the ``.plot()`` of that
object hands off here); nothing is recomputed. Frequencies in Hz or rad/s as labelled, speeds
in rpm, amplitudes in rad.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from cpva_mbs.plots.common import new_axes
from cpva_mbs.core.units import RPM_TO_RAD_S

if TYPE_CHECKING:
    from cpva_mbs.analysis.linear import (Campbell, ConfigurationComparison, FrequencyResponse, Modes, TuningStudy,
                                          TwoInertiaResponse)

__all__ = [
    "plot_campbell",
    "plot_configuration_comparison",
    "plot_frequency_response",
    "plot_modes",
    "plot_tuning_study",
    "plot_two_inertia_response",
]


def plot_modes(modes: Modes, ax: Any = None) -> Any:
    """Mode shapes as grouped bars, one group per coordinate, one bar per mode.

    Parameters
    ----------
    modes : Modes
        Shapes (max |entry| = 1) and frequencies (Hz) to draw.
    ax : matplotlib Axes or None
        Where to draw (default: a new 7 x 3.5 in figure).

    Returns
    -------
    matplotlib Axes
    """
    ax = new_axes(ax, (7, 3.5))
    n_dof, n_modes = modes.shapes.shape
    width = 0.8 / max(n_modes, 1)
    x = np.arange(n_dof)
    for k in range(n_modes):
        ax.bar(x + (k - (n_modes - 1) / 2) * width, modes.shapes[:, k], width,
               label=f"{modes.frequencies_hz[k]:.3g} Hz")
    ax.set_xticks(x, modes.dof_names, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("mode shape (max |.| = 1)")
    ax.set_title(f"modes at {modes.speed / RPM_TO_RAD_S:.0f} rpm", fontsize=10)
    ax.axhline(0, color="0.3", lw=0.6)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return ax


def plot_campbell(campbell: Campbell, ax: Any = None, *, show_rigid: bool = False, log: bool | None = None) -> Any:
    """Mode lines (solid), order lines (dashed), crossings (circles) and veerings (crosses) vs
    speed; frequencies in Hz, speeds in rpm.

    Parameters
    ----------
    campbell : Campbell
        The sweep; its own :meth:`~cpva_mbs.analysis.linear.Campbell.crossings` and
        :meth:`~cpva_mbs.analysis.linear.Campbell.veering` give the markers.
    ax : matplotlib Axes or None
        Where to draw (default: a new figure, 9 x 4.5 in with a log axis, else 7 x 4.5 in).
    show_rigid : bool
        Also draw the rigid-body mode (0 Hz).
    log : bool or None
        Logarithmic frequency axis; default: when the modes span more than two decades (as a
        driveline's 4 Hz DMF mode and 2.6 kHz crank modes do), so every mode shows.

    Returns
    -------
    matplotlib Axes
    """
    fmax = float(np.max(campbell.frequencies_hz)) * 1.1 if campbell.frequencies_hz.size else 1.0
    positive = campbell.coupled_hz[campbell.coupled_hz > 0]
    fmin = float(positive.min()) if positive.size else fmax / 10.0
    if log is None:
        log = fmax / max(fmin, 1e-300) > 100.0
    ax = new_axes(ax, (9, 4.5) if log else (7, 4.5))
    first = 0 if show_rigid else 1
    for j in range(first, campbell.coupled_hz.shape[1]):
        lo, hi = float(campbell.coupled_hz[:, j].min()), float(campbell.coupled_hz[:, j].max())
        span = f"{lo:.4g} Hz" if hi - lo <= 1e-6 * max(hi, 1e-300) else f"{lo:.3g}–{hi:.3g} Hz"
        ax.plot(campbell.speeds_rpm, campbell.coupled_hz[:, j], lw=1.4, label=f"mode {j} ({span})")
    for j in range(campbell.pendulum_hz.shape[1]):
        ax.plot(campbell.speeds_rpm, campbell.pendulum_hz[:, j], lw=1.0, ls=":", color="C7",
                label="antisymmetric pendulum modes" if j == 0 else None)
    for o in campbell.orders:
        ax.plot(campbell.speeds_rpm, campbell.order_line_hz(o), ls="--", lw=0.9, color="0.4")
        x_end = min(campbell.speeds_rpm[-1], 60.0 * fmax / o) if o > 0 else campbell.speeds_rpm[-1]
        ax.annotate(f"{o:g}Ω", (x_end, o * x_end / 60.0), fontsize=8, color="0.3", ha="right", va="bottom")
        cr = campbell.crossings(o)
        if cr:
            ax.plot([c.speed_rpm for c in cr], [c.frequency_hz for c in cr], "o", mfc="none",
                    color="k", ms=6)
    for v in campbell.veering():
        ax.plot([v.speed_rpm], [v.frequency_hz], "x", color="r", ms=8)
    if log:
        ax.set_yscale("log")
        ax.set_ylim(0.5 * fmin, fmax)
    else:
        ax.set_ylim(0, fmax)
    ax.set_xlim(campbell.speeds_rpm[0], campbell.speeds_rpm[-1])
    ax.set_xlabel("mean speed [rpm]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_title("Campbell diagram (o: resonance, x: veering)", fontsize=10)
    ax.grid(True, alpha=0.3, which="both" if log else "major")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0) if log else None)
    if log:
        ax.figure.tight_layout()
    return ax


def plot_frequency_response(response: FrequencyResponse, ax: Any = None, *,
                            dofs: Sequence[int | str] = ("primary", "secondary"), x: str = "auto",
                            logy: bool = True) -> Any:
    """Amplitude (rad) of some coordinates vs frequency, sigma or order.

    Parameters
    ----------
    response : FrequencyResponse
    ax : matplotlib Axes or None
        Where to draw (default: a new 7 x 3.8 in figure).
    dofs : sequence of int or str
        Coordinates: indices, names or aliases (``"primary"``, ``"secondary"``, ...); one
        coordinate named twice is drawn once.
    x : str
        ``"sigma"`` (omega / omega0), ``"hz"``, ``"omega"`` (rad/s), ``"order"`` or ``"auto"``
        (order for an order response, else sigma if omega0 is finite, else Hz).
    logy : bool
        Logarithmic amplitude axis.

    Returns
    -------
    matplotlib Axes
    """
    ax = new_axes(ax, (7, 3.8))
    if x == "auto":
        x = "order" if response.orders is not None else ("sigma" if math.isfinite(response.omega0) else "hz")
    xs, xl = {"sigma": (response.sigma, "σ = ω/ω0 [-]"), "hz": (response.frequency_hz, "frequency [Hz]"),
              "omega": (response.omega, "ω [rad/s]"),
              "order": (response.orders if response.orders is not None
                        else response.omega / np.asarray(response.speed), "order [-]")}[x]
    seen = set()
    for d in dofs:
        k = response.index(d)
        if k in seen:
            continue
        seen.add(k)
        y = response.amplitude(k)
        label = f"{response.dof_names[k]} ({d})" if isinstance(d, str) else response.dof_names[k]
        (ax.semilogy if logy else ax.plot)(xs, y, label=label)
    ax.set_xlabel(xl)
    ax.set_ylabel(f"amplitude [rad per {response.torque:g} N m]")
    if response.label:
        ax.set_title(response.label, fontsize=10)
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return ax


def plot_two_inertia_response(response: TwoInertiaResponse, ax: Any = None) -> Any:
    """|primary| and |secondary| (rad, log) vs frequency (Hz), natural frequencies dotted.

    Parameters
    ----------
    response : TwoInertiaResponse
    ax : matplotlib Axes or None
        Where to draw (default: a new 7 x 3.8 in figure).

    Returns
    -------
    matplotlib Axes
    """
    ax = new_axes(ax, (7, 3.8))
    f = response.omega / (2 * math.pi)
    ax.semilogy(f, np.abs(response.primary), label="primary")
    ax.semilogy(f, np.abs(response.secondary), label="secondary")
    for wn in response.natural_frequencies[response.natural_frequencies > 0]:
        ax.axvline(wn / (2 * math.pi), color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"amplitude [rad per {response.torque:g} N m]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def plot_tuning_study(study: TuningStudy, ax: Any = None) -> Any:
    """Secondary amplitude (rad, log) vs sigma, one curve per tuning and the DMF alone dashed.

    Parameters
    ----------
    study : TuningStudy
    ax : matplotlib Axes or None
        Where to draw (default: a new 7 x 4 in figure).

    Returns
    -------
    matplotlib Axes
    """
    ax = new_axes(ax, (7, 4))
    ax.semilogy(study.sigma, study.without_cpva, color="0.5", ls="--", label="DMF without CPVA")
    for n, y in zip(study.tuned_orders, study.secondary):
        ax.semilogy(study.sigma, y, label=f"tuned order {n:.3g}")
    ax.set_xlabel("σ = ω/ω0 [-]")
    ax.set_ylabel(f"secondary amplitude [rad], T = {study.torque:g} N m")
    how = f"Ω = {study.speed_rpm:g} rpm" if study.sweep == "frequency" else f"order {study.order:g}, Ω varies"
    ax.set_title(f"Secondary amplitude vs σ ({how})", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def plot_configuration_comparison(comparison: ConfigurationComparison, ax: Any = None) -> Any:
    """Output amplitude (rad, log) vs excitation frequency (Hz), one curve per set-up (zero
    amplitudes left out of the log axis).

    Parameters
    ----------
    comparison : ConfigurationComparison
    ax : matplotlib Axes or None
        Where to draw (default: a new 7 x 4 in figure).

    Returns
    -------
    matplotlib Axes
    """
    ax = new_axes(ax, (7, 4))
    for name, y in comparison.amplitudes.items():
        ax.semilogy(comparison.frequency_hz, np.where(y > 0, y, np.nan), label=name)
    ax.set_xlabel("excitation frequency [Hz]")
    ax.set_ylabel(f"output amplitude [rad], T = {comparison.torque:g} N m")
    how = (f"order {comparison.order:g}, speed varies" if comparison.sweep == "speed"
           else f"Ω = {comparison.speed_rpm:g} rpm")
    ax.set_title(f"Equal total inertia {comparison.total_inertia:g} kg m² ({how})", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return ax
