"""Figure of an operating map (:class:`cpva_mbs.analysis.operating_map.OperatingMap`): one panel
per design, in a grid of at most :data:`COLUMNS` panels a row (readable at A4 width), filled
contours of a quantity over rotor speed (rpm) and load (% of full) on a shared colour scale
(an attenuation's scale ends at 100 %), every point with a value drawn as a dot of its own
colour (so a valid point stays visible where the contours leave a cell blank, e.g. next to a
saturated one), the threshold contour labelled (e.g. 80 %), the saturation boundary,
saturated runs marked with a red x, undefined values (a complete run whose value is not a
number) with a grey square. A map of one load or one speed is drawn as lines. Draws the
map's own arrays; nothing is recomputed.

Artists carry gids naming the design, for tests and callers: ``"map:<group>"`` (the filled
contours, or the line), ``"values:<group>"`` (the points with a value, coloured),
``"threshold:<group>"``, ``"saturation-boundary:<group>"``, ``"saturated:<group>"``,
``"grid:<group>"``, and ``"failed:<group>"`` / ``"missing:<group>"`` /
``"undefined:<group>"`` when such points exist.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from cpva_mbs.analysis.operating_map import is_percent, quantity_label
from cpva_mbs.plots.common import new_figure

if TYPE_CHECKING:
    from cpva_mbs.analysis.operating_map import OperatingMap

__all__ = ["COLUMNS", "PERCENT_TOP", "plot_operating_map", "saturation_field", "SATURATION_LEVEL"]

COLUMNS = 2
"""Panels per row of a new figure: two 3.3 in panels and the colour bar make 8.2 in, the width
of an A4 page, so a figure placed at page width shows its labels at their size."""

PERCENT_TOP = 100.0
"""Top of an attenuation's colour scale, %: no attenuation exceeds it."""

SATURATION_LEVEL = float(np.nextafter(1.0, 0.0))
"""Contour level of the swing_ratio = 1 boundary: just under 1, so that saturated runs stopped
exactly at the limit (a plateau of ratio 1) count as inside the saturated region."""


def saturation_field(op_map: OperatingMap, g: int) -> tuple[np.ndarray, float, str]:
    """The field whose contour is the saturation boundary of design ``g``, its level and kind.

    With a swing limit and known swings: the swing ratio (largest swing / limit), raised to at
    least 1 at saturated points (a run stopped at the limit reports no larger swing), contoured
    at :data:`SATURATION_LEVEL` (kind ``"swing_ratio"``). Otherwise: 1 at saturated points, 0
    elsewhere, NaN where missing, contoured at 0.5 (kind ``"cells"``: the line runs midway
    between saturated and unsaturated grid points).

    Returns
    -------
    field : ndarray, shape (n_load, n_speed)
    level : float
    kind : str
    """
    saturated = op_map.saturated[g]
    ratio = op_map.swing_ratio[g]
    if math.isfinite(op_map.swing_limit[g]) and np.isfinite(ratio).any():
        return np.where(saturated, np.fmax(ratio, 1.0), ratio), SATURATION_LEVEL, "swing_ratio"
    cells = saturated.astype(float)
    cells[(op_map.status[g] == "missing") & ~saturated] = np.nan
    return cells, 0.5, "cells"


def _crossings(x: np.ndarray, values: np.ndarray, level: float) -> list[float]:
    """Where the piecewise-linear ``values`` over ``x`` cross ``level`` (finite neighbours only)."""
    out = []
    for k in range(len(x) - 1):
        a, b = values[k], values[k + 1]
        if np.isfinite(a) and np.isfinite(b) and (a - level) * (b - level) < 0:
            out.append(float(x[k] + (level - a) / (b - a) * (x[k + 1] - x[k])))
    return out


def _levels(data: np.ndarray, levels: Any, percent: bool = False) -> np.ndarray | None:
    """Shared contour levels: the given sequence, or ``levels`` (int, default 10) nice steps over
    the finite range of ``data``; None when nothing is finite. For an attenuation
    (``percent``) the steps end at :data:`PERCENT_TOP` (100 %): the nice step above the
    largest value would promise more than any absorber can give."""
    if levels is not None and not np.isscalar(levels):
        lev = np.asarray(levels, float)
        if lev.ndim != 1 or len(lev) < 2 or np.any(np.diff(lev) <= 0):
            raise ValueError(f"plot_operating_map: levels must increase, got {levels!r}")
        return lev
    finite = data[np.isfinite(data)]
    if not finite.size:
        return None
    lo, hi = float(finite.min()), float(finite.max())
    if percent:
        hi = min(hi, PERCENT_TOP)
        lo = min(lo, hi)
    if lo == hi:
        pad = 0.05 * abs(lo) or 1.0
        lo, hi = lo - pad, hi + pad
        if percent and hi > PERCENT_TOP:
            lo, hi = lo - (hi - PERCENT_TOP), PERCENT_TOP
    from matplotlib.ticker import MaxNLocator

    lev = MaxNLocator(nbins=int(levels or 10)).tick_values(lo, hi)
    if percent and lev[-1] > PERCENT_TOP:
        lev = np.append(lev[lev < PERCENT_TOP], PERCENT_TOP)
    return lev


def _axes(axes: Any, n: int, one_d: bool) -> tuple[Any, np.ndarray, bool]:
    """The panels: ``axes`` as given, or a new figure of ``n`` panels in rows of at most
    :data:`COLUMNS` (the grid's unused cells removed), every panel with its own tick labels."""
    if axes is None:
        cols = min(n, COLUMNS)
        rows = -(-n // cols)
        fig = new_figure((3.3 * cols + (0.6 if one_d else 1.6), 3.1 * rows + 0.9), layout="constrained")
        grid = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False)
        for ax in grid.ravel()[n:]:
            fig.delaxes(ax)
        axs = grid.ravel()[:n]
        for ax in axs:
            ax.tick_params(labelbottom=True, labelleft=True)
        return fig, axs, True
    axs = np.ravel(np.asarray(axes, dtype=object))
    if len(axs) != n:
        raise ValueError(f"plot_operating_map: {n} designs need {n} axes, got {len(axs)}")
    return axs[0].figure, axs, False


def _band_colours(values: np.ndarray, levels: np.ndarray, cmap: Any, norm: Any) -> np.ndarray:
    """RGBA of each value: the colour the filled contours give its band (the colormap at the
    band's middle), the first or last band for a value outside the levels."""
    import matplotlib

    colormap = matplotlib.colormaps[cmap] if isinstance(cmap, str) else cmap
    band = np.clip(np.searchsorted(levels, values, side="right") - 1, 0, len(levels) - 2)
    return colormap(norm(0.5 * (levels[band] + levels[band + 1])))


def _mark_points(ax: Any, op_map: OperatingMap, g: int, x: np.ndarray, y: np.ndarray, quantity: str = "percent",
                 values: Any = None) -> None:
    """Grid points (dots), the points with a value (``values``: a dict with ``data``,
    ``levels``, ``cmap``, ``norm``: dots in their band's colour), saturated runs (x),
    undefined values of ``quantity`` (grey square), failed (+) and missing (o) points at (x, y)."""
    group, status, saturated = op_map.groups[g], op_map.status[g], op_map.saturated[g]
    have = status != "missing"
    ax.plot(x[have], y[have], ls="none", marker=".", ms=3, color="k", gid=f"grid:{group}")
    if values is not None:
        data = values["data"][g]
        valid = np.isfinite(data) & ~saturated
        dots = ax.scatter(x[valid], y[valid], c=_band_colours(data[valid], values["levels"], values["cmap"],
                                                               values["norm"]),
                          s=22, edgecolors="k", linewidths=0.4, zorder=3)
        dots.set_gid(f"values:{group}")
    undefined = op_map.undefined(quantity)[g]
    if undefined.any():
        ax.plot(x[undefined], y[undefined], ls="none", marker="s", ms=6, mfc="0.85", mec="0.3",
                gid=f"undefined:{group}")
    ax.plot(x[saturated], y[saturated], ls="none", marker="x", ms=7, mew=1.5, color="red", gid=f"saturated:{group}")
    failed = status == "failed"
    if failed.any():
        ax.plot(x[failed], y[failed], ls="none", marker="+", ms=7, color="0.35", gid=f"failed:{group}")
    if (~have).any():
        ax.plot(x[~have], y[~have], ls="none", marker="o", ms=4, mfc="none", color="0.5", gid=f"missing:{group}")


def _draw_maps(op_map: OperatingMap, data: np.ndarray, axs: np.ndarray, fig: Any, quantity: str, levels: Any,
               threshold: float | None, cmap: Any) -> None:
    from matplotlib.colors import Normalize

    x, y = op_map.speed_rpm, 100.0 * op_map.load
    grid_x, grid_y = np.meshgrid(x, y)
    lev = _levels(data, levels, is_percent(quantity))
    norm = Normalize(lev[0], lev[-1]) if lev is not None else None
    unit = " %" if is_percent(quantity) else ""
    mappable = None
    for g, (ax, group) in enumerate(zip(axs, op_map.groups)):
        z = np.ma.masked_invalid(data[g])
        if lev is not None and z.count():
            filled = ax.contourf(x, y, z, levels=lev, cmap=cmap, norm=norm,
                                 extend="neither" if levels is None or np.isscalar(levels) else "both")
            filled.set_gid(f"map:{group}")
            mappable = mappable if mappable is not None else filled
            if threshold is not None and z.min() < threshold < z.max():
                line = ax.contour(x, y, z, levels=[threshold], colors="k", linewidths=1.3)
                line.set_gid(f"threshold:{group}")
                ax.clabel(line, fmt=lambda v: f"{v:g}{unit}", fontsize=8)
        else:
            no_limit = quantity == "swing_ratio" and not math.isfinite(op_map.swing_limit[g])
            undefined = op_map.undefined(quantity)[g]
            why = ("no swing limit" if no_limit else
                   f"undefined at {int(undefined.sum())} point(s)\n(see the report)" if undefined.any() else "no data")
            ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center", va="center", color="0.4")
        field, level, _ = saturation_field(op_map, g)
        masked = np.ma.masked_invalid(field)
        if masked.count() and masked.min() < level < masked.max():
            boundary = ax.contour(x, y, masked, levels=[level], colors="red", linewidths=1.8, linestyles="--")
            boundary.set_gid(f"saturation-boundary:{group}")
        _mark_points(ax, op_map, g, grid_x, grid_y, quantity,
                     {"data": data, "levels": lev, "cmap": cmap, "norm": norm} if norm is not None else None)
        ax.set_title(group, fontsize=10)
        ax.set_xlabel("speed [rpm]")
        pad_x, pad_y = 0.02 * (x[-1] - x[0]), 0.03 * (y[-1] - y[0])
        ax.set_xlim(x[0] - pad_x, x[-1] + pad_x)
        ax.set_ylim(y[0] - pad_y, y[-1] + pad_y)
    for ax in axs:
        if ax.get_subplotspec() is None or ax.get_subplotspec().is_first_col():
            ax.set_ylabel("load [% of full]")
    if mappable is not None:
        fig.colorbar(mappable, ax=list(axs), label=quantity_label(quantity), shrink=0.9)


def _draw_lines(op_map: OperatingMap, data: np.ndarray, axs: np.ndarray, quantity: str,
                threshold: float | None) -> None:
    """A map of one load (or one speed): the quantity as a line over speed (or load)."""
    over_speed = len(op_map.load) == 1
    pick = (lambda a: a[:, 0, :]) if over_speed else (lambda a: a[:, :, 0])
    x = op_map.speed_rpm if over_speed else 100.0 * op_map.load
    fixed = f"load {100 * op_map.load[0]:g} %" if over_speed else f"{op_map.speed_rpm[0]:g} rpm"
    unit = " %" if is_percent(quantity) else ""
    values, saturated = pick(data), pick(op_map.saturated)
    status = pick(op_map.status)
    for g, (ax, group) in enumerate(zip(axs, op_map.groups)):
        ax.plot(x, values[g], "o-", ms=3, color="C0", gid=f"map:{group}")
        if threshold is not None:
            ax.axhline(threshold, color="k", lw=1.0, ls=":", gid=f"threshold:{group}")
            ax.annotate(f"{threshold:g}{unit}", (1.0, threshold), xycoords=("axes fraction", "data"),
                        ha="right", va="bottom", fontsize=8)
        # saturated runs along the bottom edge: their value may be NaN (the run stopped)
        sat = saturated[g]
        ax.plot(x[sat], np.full(int(sat.sum()), 0.04), ls="none", marker="x", ms=7, mew=1.5, color="red",
                transform=ax.get_xaxis_transform(), gid=f"saturated:{group}")
        undefined = pick(op_map.undefined(quantity))[g]
        if undefined.any():
            ax.plot(x[undefined], np.full(int(undefined.sum()), 0.04), ls="none", marker="s", ms=6, mfc="0.85",
                    mec="0.3", transform=ax.get_xaxis_transform(), gid=f"undefined:{group}")
        missing = status[g] == "missing"
        if missing.any():
            ax.plot(x[missing], np.full(int(missing.sum()), 0.04), ls="none", marker="o", mfc="none", ms=4,
                    color="0.5", transform=ax.get_xaxis_transform(), gid=f"missing:{group}")
        field, level, _ = saturation_field(op_map, g)
        for at in _crossings(x, pick(field[None])[0], level):
            ax.axvline(at, color="red", ls="--", lw=1.5, gid=f"saturation-boundary:{group}")
        ax.set_title(f"{group} ({fixed})", fontsize=10)
        ax.set_xlabel("speed [rpm]" if over_speed else "load [% of full]")
        ax.grid(True, alpha=0.3)
    for ax in axs:
        if ax.get_subplotspec() is None or ax.get_subplotspec().is_first_col():
            ax.set_ylabel(quantity_label(quantity))


def plot_operating_map(op_map: OperatingMap, quantity: str = "percent", *, levels: Any = None,
                       threshold: float | None = 80.0, axes: Any = None, cmap: Any = "viridis") -> Any:
    """Contour maps of ``quantity`` over speed and load, one panel per design.

    Parameters
    ----------
    op_map : OperatingMap
    quantity : str
        A :meth:`OperatingMap.quantity` name: ``"percent"`` (%Att), ``"order:1"``,
        ``"swing_ratio"``, ``"max_swing"``, ...
    levels : int, sequence of float or None
        Filled-contour levels shared by every panel (one colour scale): a sequence, or a
        number of steps over the finite range of all designs (default 10).
    threshold : float or None
        Value whose contour is drawn and labelled (default 80, i.e. 80 % for attenuations);
        None for none. Drawn only on panels whose values straddle it.
    axes : sequence of Axes or None
        One Axes per design (default: a new figure, the panels in rows of :data:`COLUMNS`
        sharing both axes).
    cmap : colormap name or Colormap

    Returns
    -------
    matplotlib Figure

    Notes
    -----
    The saturation boundary is the contour of swing_ratio = 1 where the design has a swing
    limit, else the boundary of the saturated grid points (:func:`saturation_field`). With one
    load or one speed the map is drawn as lines, the threshold as a horizontal line and the
    boundary as vertical lines at the interpolated crossings. The contours leave a cell
    blank where a corner has no value; every point with a value is also drawn as a dot in its
    own colour (``"values:<group>"``), so it is never hidden. A colour scale of an attenuation
    ends at 100 % (:data:`PERCENT_TOP`).
    """
    data = op_map.quantity(quantity)
    one_d = len(op_map.load) < 2 or len(op_map.speed_rpm) < 2
    fig, axs, created = _axes(axes, len(op_map.groups), one_d)
    if one_d:
        _draw_lines(op_map, data, axs, quantity, threshold)
    else:
        _draw_maps(op_map, data, axs, fig, quantity, levels, threshold, cmap)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color="red", ls="--", lw=1.8, label="saturation boundary"),
               Line2D([], [], color="red", ls="none", marker="x", mew=1.5, label="saturated run")]
    if threshold is not None:
        unit = " %" if is_percent(quantity) else ""
        handles.insert(0, Line2D([], [], color="k", lw=1.3, ls=":" if one_d else "-",
                                 label=f"threshold {threshold:g}{unit}"))
    if not one_d:
        handles.append(Line2D([], [], color="k", ls="none", marker=".", label="grid point"))
    if op_map.undefined(quantity).any():
        handles.append(Line2D([], [], ls="none", marker="s", mfc="0.85", mec="0.3", label="undefined value"))
    if created:
        fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8, frameon=False)
        fig.suptitle(f"{op_map.title + ': ' if op_map.title else ''}{quantity_label(quantity)} over speed and load",
                     fontsize=10)
    else:
        axs[-1].legend(handles=handles, fontsize=7)
    return fig
