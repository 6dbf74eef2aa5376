"""Figures of the design tools (:mod:`cpva_mbs.design`): the T-CPVA design chart, order vs
swing amplitude against the circular path, order vs arc-length amplitude of centre paths
(roller-path groups), and the drawing of CS-CPVA slots with rollers and pendulum.

The design result objects keep a one-line ``.plot()`` that hands off to these functions. Nothing
here recomputes physics beyond the poses of the four-bar drawn in :func:`plot_slots`. Every
function draws into given Axes, or into new ones from :func:`cpva_mbs.plots.common.new_axes`
(the caller picks the backend, e.g. Agg for files), and returns them.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from cpva_mbs.design.trapezoidal import pose
from cpva_mbs.plots.common import new_axes

if TYPE_CHECKING:
    from cpva_mbs.design.slots import Slot
    from cpva_mbs.design.trapezoidal import (DesignChart, OrderAmplitudeComparison, OrderAmplitudeCurve,
                                             TrapezoidGeometry)

__all__ = ["plot_design_chart", "plot_order_amplitude_comparison", "plot_order_amplitude_curve",
           "plot_path_order_comparison", "plot_slots"]

_FloatArray = NDArray[np.float64]
_FIGSIZE = (6.4, 4.4)
"""Default figure size of the order charts (in)."""
_SLOTS_FIGSIZE = (6.4, 6.4)
"""Default figure size of the slot drawing (in; square, the drawing has equal aspect)."""


def _norm(v: _FloatArray) -> _FloatArray:
    """Euclidean length over the last axis of points of shape (..., 2) (m)."""
    return np.hypot(v[..., 0], v[..., 1])


def plot_design_chart(chart: DesignChart, ax: Any = None, *, target_orders: Sequence[float] = ()) -> Any:
    """Plot a T-CPVA design chart: linear order vs link length l' (mm), one line per link angle α,
    dashed lines at ``target_orders``; returns the Axes."""
    ax = new_axes(ax, _FIGSIZE)
    for al, row in zip(chart.link_angles, chart.orders):
        ax.plot(chart.link_lengths * 1e3, row, label=f"α = {math.degrees(al):g}°")
    for n in target_orders:
        ax.axhline(n, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel("link length l' (mm)")
    ax.set_ylabel("linear order n")
    ax.set_title("T-CPVA design chart")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return ax


def plot_order_amplitude_curve(curve: OrderAmplitudeCurve, ax: Any = None, *,
                               normalize: bool = False) -> Any:
    """Plot order (or order / linear order with ``normalize``) vs equivalent swing amplitude Φ
    (rad) of one T-CPVA; returns the Axes."""
    ax = new_axes(ax, _FIGSIZE)
    y = curve.order / curve.linear_order if normalize else curve.order
    ax.plot(curve.amplitude, y, label=curve.label or None)
    ax.set_xlabel("equivalent swing amplitude Φ (rad)")
    ax.set_ylabel("n(Φ)/n(0)" if normalize else "order n(Φ)")
    ax.grid(True, alpha=0.3)
    return ax


def plot_order_amplitude_comparison(comparison: OrderAmplitudeComparison, ax: Any = None, *,
                                    normalize: bool = True, title: str | None = None) -> Any:
    """Plot ``n(Φ)/n(0)`` (default) of each four-bar path and the circular path; returns the
    Axes. ``title`` names the figure (default: the four-bar paths of the curves, which are
    T-CPVAs or the slot paths of CS-CPVAs)."""
    ax = new_axes(ax, _FIGSIZE)
    first = True
    for key, curve in comparison.curves.items():
        scale = curve.linear_order if normalize else 1.0
        if normalize and first:
            ax.plot(comparison.amplitude, comparison.circular[key] / scale, "k--", label="circular (PM)")
        elif not normalize:
            ax.plot(comparison.amplitude, comparison.circular[key], "--", color="0.5",
                    label=f"circular, n = {curve.linear_order:.4g}")
        ax.plot(curve.amplitude, curve.order / scale, label=curve.label or key)
        first = False
    ax.set_xlabel("equivalent swing amplitude Φ (rad)")
    ax.set_ylabel("n(Φ)/n(0)" if normalize else "order n(Φ)")
    ax.set_title(title if title is not None else "Order vs amplitude: four-bar path vs circular path",
                 fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend()
    return ax


def plot_slots(slots: Iterable[Slot], *, geom: TrapezoidGeometry | None = None,
               rotor_radius: float | None = None,
               pendulum_pose_betas: Sequence[float] | None = None, ax: Any = None,
               show_paths: bool = True, title: str | None = None) -> Any:
    """Draw the rotor outline, slots, centre paths, rollers and (with ``geom``) the pendulum.

    Parameters
    ----------
    slots : iterable of Slot
    geom : TrapezoidGeometry, optional
        Draws the four-bar (pivots, links, coupler, G) and the rollers at A and B from
        :func:`~cpva_mbs.design.trapezoidal.pose` for each β; each roller takes the radius of
        the slot whose path it is nearest to.
    rotor_radius : float, optional
        Rotor outline radius (m).
    pendulum_pose_betas : sequence of float, optional
        Link-A rotations β (rad) to draw; poses that cannot close are skipped. Default: the
        ends and the middle ``0`` of the slot named ``"A"`` (else the first slot). Without
        ``geom``, each slot's roller is drawn at its ends and its middle instead.
    ax : matplotlib Axes, optional
        Drawn into; default new Axes (:func:`cpva_mbs.plots.common.new_axes`).
    show_paths : bool
        Draw the roller-centre paths (dashed) over each slot's range.
    title : str, optional
        Axes title (default ``"CS-CPVA slots (rotor frame)"``); name the model here.

    Returns
    -------
    matplotlib Axes
        Axes in mm, equal aspect.
    """
    from matplotlib.patches import Circle, Polygon

    ax = new_axes(ax, _SLOTS_FIGSIZE)
    sl = list(slots)
    mm = 1e3
    if rotor_radius is not None:
        ax.add_patch(Circle((0.0, 0.0), rotor_radius * mm, fill=False, color="0.3", lw=1.2))
    ax.plot([0.0], [0.0], "+", color="0.3")
    for s in sl:
        ax.add_patch(Polygon(s.outline() * mm, closed=True, facecolor="0.92",
                             edgecolor="k", lw=1.0))
        if show_paths:
            c = s.path.point(np.linspace(s.s_min, s.s_max, 200)) * mm
            ax.plot(c[:, 0], c[:, 1], "--", color="tab:blue", lw=0.8)

    def add_roller(q: _FloatArray, radius: float, color: str) -> None:
        ax.add_patch(Circle(tuple(q * mm), radius * mm, fill=False, color=color, lw=0.9))
        ax.plot([q[0] * mm], [q[1] * mm], ".", color=color, ms=3)

    if geom is not None and sl:
        ref = next((s for s in sl if s.name == "A"), sl[0])
        betas = ((ref.s_min, 0.0, ref.s_max) if pendulum_pose_betas is None
                 else tuple(pendulum_pose_betas))
        a, r = geom.half_chord, geom.chord_distance
        A0, B0 = np.array([-a, r]), np.array([a, r])
        ax.plot([A0[0] * mm, B0[0] * mm], [A0[1] * mm, B0[1] * mm], "o", color="k", ms=4)
        colors = ("tab:red", "tab:green", "tab:orange", "tab:purple", "tab:brown")
        for k, beta in enumerate(betas):
            ps = pose(geom, float(beta), strict=False)
            if not bool(ps.valid):
                continue
            col = colors[k % len(colors)]
            A, B, G = ps.A, ps.B, ps.G
            for piv, q in ((A0, A), (B0, B)):
                ax.plot([piv[0] * mm, q[0] * mm], [piv[1] * mm, q[1] * mm], ":", color=col,
                        lw=0.8)
                dist = [float(np.abs(_norm(q - s.path.point(s.path.project(q))))) for s in sl]
                add_roller(q, sl[int(np.argmin(dist))].roller_radius, col)
            M = 0.5 * (A + B)
            ax.plot([A[0] * mm, B[0] * mm], [A[1] * mm, B[1] * mm], "-", color=col, lw=1.5,
                    label=f"pendulum at β = {float(beta):.3g} rad")
            ax.plot([M[0] * mm, G[0] * mm], [M[1] * mm, G[1] * mm], "-", color=col, lw=0.8)
            ax.plot([G[0] * mm], [G[1] * mm], "s", color=col, ms=4)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="center", fontsize="small")
    else:
        for s in sl:
            for par in (s.s_min, 0.5 * (s.s_min + s.s_max), s.s_max):
                add_roller(s.path.point(par), s.roller_radius, "tab:red")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title if title is not None else "CS-CPVA slots (rotor frame)", fontsize=10)
    ax.grid(True, alpha=0.3)
    return ax


def plot_path_order_comparison(amplitude: Sequence[float], orders: Mapping[str, Sequence[float]],
                               ax: Any = None, *, linear_order: float | None = None,
                               title: str | None = None) -> Any:
    """Plot free-swing order vs arc-length amplitude of several centre paths; returns the Axes.

    Parameters
    ----------
    amplitude : sequence of float
        Arc-length amplitudes (m), drawn in mm.
    orders : mapping of str to sequence of float
        Label -> order at each amplitude (dimensionless), computed by the caller (e.g.
        :meth:`cpva_mbs.components.morphologies.roller_path.RollerPathGroup.order_vs_amplitude`). The
        first entry (the design's own path) is drawn solid and thick, the others dashed.
    ax : matplotlib Axes, optional
        Drawn into; default new Axes (:func:`cpva_mbs.plots.common.new_axes`).
    linear_order : float, optional
        Drawn as a thin horizontal line.
    title : str, optional
        Axes title (default ``"Order vs amplitude"``); name the model here.
    """
    ax = new_axes(ax, _FIGSIZE)
    x = np.asarray(amplitude, dtype=float) * 1e3
    if linear_order is not None:
        ax.axhline(linear_order, color="0.5", lw=0.8, ls=":",
                   label=f"linear order {linear_order:.4g}")
    for k, (label, y) in enumerate(orders.items()):
        if k == 0:
            ax.plot(x, np.asarray(y, dtype=float), "-", lw=2.0, label=label)
        else:
            ax.plot(x, np.asarray(y, dtype=float), "--", lw=1.2, label=label)
    ax.set_xlabel("arc-length amplitude (mm)")
    ax.set_ylabel("free-swing order n")
    ax.set_title(title if title is not None else "Order vs amplitude", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return ax
