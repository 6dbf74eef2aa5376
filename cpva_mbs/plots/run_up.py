"""Figures of a run-up (:mod:`cpva_mbs.analysis.run_up`): order amplitude of the rotor
acceleration against mean speed, with absorbers (solid) and without (dashed, when the analysis
holds a baseline); the order map (every order against speed, colour the amplitude); the
largest swing per absorber group against speed with the group's limit. Each draws the
analysis's own values; nothing is recomputed.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cpva_mbs.components.morphologies.base import AbsorberGroup
from cpva_mbs.plots.common import new_axes

if TYPE_CHECKING:
    from cpva_mbs.analysis.run_up import RunUpOrderMap, RunUpOrders

__all__ = ["plot_run_up_order_map", "plot_run_up_orders", "plot_run_up_swing"]

SPEED_LABEL = "mean speed [rpm]"
AMPLITUDE_LABEL = "rotor acceleration amplitude [rad/s$^2$]"


def _title(ax: Any, title: str) -> None:
    if title:
        ax.set_title(title, fontsize=9)


def plot_run_up_orders(orders: RunUpOrders, ax: Any = None, *, log: bool = True) -> Any:
    """Amplitude (rad/s^2) vs mean speed (rpm), one line per tracked order.

    Parameters
    ----------
    orders : RunUpOrders
    ax : matplotlib Axes or None
        Where to draw (default: a new 7 x 4 in figure).
    log : bool
        Logarithmic amplitude axis (the baseline is often orders of magnitude above).

    Returns
    -------
    matplotlib Axes
    """
    ax = new_axes(ax, (7, 4))
    for k, order in enumerate(orders.orders):
        line, = ax.plot(orders.speed_rpm, orders.amplitude[:, k], label=f"order {order:g}")
        if orders.baseline is not None:
            ax.plot(orders.baseline.speed_rpm, orders.baseline.order(order), "--", color=line.get_color(),
                    label=f"order {order:g}, without absorbers")
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(SPEED_LABEL)
    ax.set_ylabel(AMPLITUDE_LABEL)
    _title(ax, orders.title)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return ax


def plot_run_up_order_map(order_map: RunUpOrderMap, ax: Any = None, *, dynamic_range: float = 1e4,
                          colorbar: bool = True) -> Any:
    """Order map: x mean speed (rpm), y order, colour the rotor acceleration amplitude
    (rad/s^2, logarithmic), one cell per window and order; the excitation orders are marked
    on the right.

    Parameters
    ----------
    order_map : RunUpOrderMap
    ax : matplotlib Axes or None
        Where to draw (default: a new 7 x 4.5 in figure).
    dynamic_range : float
        Colours span [largest / dynamic_range, largest]; smaller amplitudes take the lowest
        colour (a log scale cannot show zero).
    colorbar : bool
        Add a colour bar.

    Returns
    -------
    matplotlib Axes
        The cells are ``ax.collections[0]`` (a QuadMesh whose array is ``amplitude.T``).
    """
    from matplotlib.colors import LogNorm

    ax = new_axes(ax, (7, 4.5))
    amplitude = np.asarray(order_map.amplitude, float)
    top = float(np.nanmax(amplitude)) if amplitude.size else 1.0
    top = top if top > 0 else 1.0
    norm = LogNorm(vmin=top / dynamic_range, vmax=top, clip=True)
    # one cell per window and order, centred on its speed and order: the plotted array is the
    # map's own. Edges half-way between neighbours; a hold at constant speed gives (nearly)
    # zero-width cells that the sweep's draw over
    mesh = ax.pcolormesh(_edges(order_map.speed_rpm), _edges(order_map.orders), amplitude.T, shading="flat",
                         norm=norm, cmap="viridis")
    mesh.set_gid("order-map")
    if colorbar:
        ax.figure.colorbar(mesh, ax=ax, label=AMPLITUDE_LABEL)
    for order in order_map.excitation_orders:
        ax.annotate(f"{order:g}", xy=(1.0, order), xycoords=("axes fraction", "data"), xytext=(3, 0),
                    textcoords="offset points", va="center", fontsize=7, color="tab:red")
    ax.set_xlabel(SPEED_LABEL)
    ax.set_ylabel("order")
    _title(ax, order_map.title)
    return ax


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges half-way between consecutive centres, the ends half a spacing out."""
    c = np.asarray(centres, float)
    if len(c) == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate(([c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]))


def plot_run_up_swing(orders: RunUpOrders, ax: Any = None) -> Any:
    """Largest |swing| (rad) per absorber group and window vs mean speed (rpm), with each
    group's swing limit (slot end, four-bar range, a roller path's travel) as a dashed
    horizontal line of its colour, labelled in the group's swing unit (rad; m of arc for a
    roller path: ``AbsorberGroup.swing_unit``).

    Parameters
    ----------
    orders : RunUpOrders
    ax : matplotlib Axes or None
        Where to draw (default: a new 7 x 4 in figure).

    Returns
    -------
    matplotlib Axes
        Lines carry the gids ``"swing:<group>"`` and ``"limit:<group>"``.
    """
    ax = new_axes(ax, (7, 4))
    groups = orders.group_swing_max or ({"all pendula": orders.swing_max} if len(orders.swing_max) else {})
    for group, peak in groups.items():
        found = orders.groups.get(group)  # the model's group of that label (RunUpOrders.groups)
        cls = type(found.absorber) if found is not None else AbsorberGroup
        name = f"{cls.display_name()} group {found.index}" if found is not None and cls.short_name else group
        line, = ax.plot(orders.speed_rpm, peak, label=f"{name}: max |swing|")
        line.set_gid(f"swing:{group}")
        limit = orders.swing_limits.get(group)
        if limit is not None:
            ref = ax.axhline(limit, ls="--", color=line.get_color(), lw=1.0,
                             label=f"{name}: {cls.limit_name} {limit:.3g} {cls.swing_unit}")
            ref.set_gid(f"limit:{group}")
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel(SPEED_LABEL)
    ax.set_ylabel("max |swing| per window [rad]")
    _title(ax, orders.title)
    if groups:
        ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return ax
