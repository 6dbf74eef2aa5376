"""Figures of the rattle metrics (:class:`cpva_mbs.analysis.rattle.RattleReport`): the impacts
against time and rotor speed (a raster, one row per pendulum, marker colour and size by impact
velocity), and each pendulum's swing with its stops drawn. Draws the report's own impacts and
the result's stored swing channels; nothing is recomputed.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from cpva_mbs.model.labels import pendula
from cpva_mbs.plots.common import new_figure, unit_label

if TYPE_CHECKING:
    from cpva_mbs.analysis.rattle import RattleReport

__all__ = ["KIND_MARKERS", "plot_impacts", "plot_rattle", "plot_swing_stops", "swing_stops"]

KIND_MARKERS = {"stop": "s", "cap": "v", "landing": "^"}
"""Marker of each impact kind (:class:`cpva_mbs.analysis.rattle.RattleImpact`)."""

_SIZE = (12.0, 90.0)  # marker area, points^2, of the slowest and the fastest impact
_UNKNOWN_COLOR = "0.6"  # impacts whose velocity is not known
_ONSET_STYLE = {"landing": (".", 3, "0.3"), "cap": ("v", 5, "C3"), "stop": ("s", 5, "C3")}  # marker, size, colour
_ROW_OFFSET = {"stop": 0.0, "cap": 0.15, "landing": -0.15}  # of each kind in its pendulum's row


def plot_rattle(report: RattleReport, *, stops: Mapping[str, tuple[float | None, float | None]] | None = None) -> list[Any]:
    """Both figures: ``[plot_impacts(report), plot_swing_stops(report, stops=stops)]``."""
    return [plot_impacts(report), plot_swing_stops(report, stops=stops)]


def plot_impacts(report: RattleReport) -> Any:
    """Impacts against time (left) and rotor speed at onset (right): one row per pendulum
    (the first on top), one marker per impact onset (shape and offset in the row by kind: caps
    above, landings below, stops on the line), colour and area by impact velocity (grey: not
    known; the fastest drawn on top); the phases shaded and named on the time axis.

    Artists carry gids: ``"impacts:time:<pendulum>"`` and ``"impacts:rpm:<pendulum>"`` (the
    PathCollection of that pendulum's onsets: x in s, or rpm), ``"phase:<name>"`` (the span).

    Returns
    -------
    matplotlib Figure
    """
    names = list(report.pendula)
    fig = new_figure((10.0, 1.8 + 0.45 * max(len(names), 1)), layout="constrained")
    ax_t, ax_n = fig.subplots(1, 2, sharey=True, gridspec_kw={"width_ratios": [3, 2]})
    velocities = np.array([i.velocity_m_s for i in report.impacts], float)
    finite = velocities[np.isfinite(velocities)]
    v_max = float(finite.max()) if finite.size else 1.0
    v_max = v_max if v_max > 0 else 1.0
    norm = _normalise(0.0, v_max)
    cmap = _cmap()
    for row, name in enumerate(names):
        y = len(names) - 1 - row
        mine = sorted(report.impacts_of(name), key=lambda i: np.nan_to_num(i.velocity_m_s, nan=-1.0))  # fastest on top
        for ax, axis in ((ax_t, "time"), (ax_n, "rpm")):
            x = np.array([i.start_s if axis == "time" else i.speed_rpm for i in mine], float)
            v = np.array([i.velocity_m_s for i in mine], float)
            known = np.isfinite(v)
            colors = [cmap(norm(value)) if ok else _UNKNOWN_COLOR for value, ok in zip(v, known)]
            sizes = np.where(known, _SIZE[0] + (_SIZE[1] - _SIZE[0]) * np.clip(np.nan_to_num(v) / v_max, 0, 1), _SIZE[0])
            markers = [KIND_MARKERS.get(i.kind, "o") for i in mine]
            for kind, marker in KIND_MARKERS.items():
                pick = [k for k, m in enumerate(markers) if m == marker]
                if not pick:
                    continue
                coll = ax.scatter(x[pick], np.full(len(pick), y + _ROW_OFFSET[kind]), s=sizes[pick], c=[colors[k] for k in pick],
                                  marker=marker, edgecolors="k", linewidths=0.3)
                coll.set_gid(f"impacts:{axis}:{name}")
    for k, (phase, a, b) in enumerate(report.phases):
        if len(report.phases) > 1 or phase != "all":
            span = ax_t.axvspan(a, b, color=f"C{k % 10}", alpha=0.08, lw=0)
            span.set_gid(f"phase:{phase}")
            ax_t.text(0.5 * (a + b), 1.0, phase, transform=ax_t.get_xaxis_transform(), ha="center", va="bottom",
                      fontsize=8)
    if names:
        ax_t.set_yticks(range(len(names)))
        ax_t.set_yticklabels(names[::-1], fontsize=8)
    else:
        ax_t.set_yticks([])
        ax_t.text(0.5, 0.5, "no pendulum with contact diagnostics", transform=ax_t.transAxes, ha="center",
                  va="center")
    ax_t.set_ylim(-0.7, max(len(names), 1) - 0.3)
    if all(math.isfinite(x) for x in report.record):
        ax_t.set_xlim(*report.record)
    ax_t.set_xlabel("time [s]")
    ax_n.set_xlabel("rotor speed at onset [rpm]")
    if not report.speed_known:
        ax_n.text(0.5, 0.5, "no rotor speed stored", transform=ax_n.transAxes, ha="center", va="center")
    for ax in (ax_t, ax_n):
        ax.grid(True, axis="x", alpha=0.3)
    if report.impacts:
        mappable = _scalar_mappable(cmap, norm)
        fig.colorbar(mappable, ax=[ax_t, ax_n], label="impact velocity [m/s]", fraction=0.04, pad=0.01)
        from matplotlib.lines import Line2D

        kinds = [k for k in KIND_MARKERS if any(i.kind == k for i in report.impacts)]
        handles = [Line2D([], [], ls="none", marker=KIND_MARKERS[k], mfc="w", mec="k", label=k) for k in kinds]
        ax_n.legend(handles=handles, loc="best", fontsize=7, frameon=False, title="kind", title_fontsize=7)
    title = f"{report.title}: " if report.title else ""
    fig.suptitle(f"{title}{len(report.impacts)} impact(s)", fontsize=9)
    return fig


def swing_stops(report: RattleReport,
                stops: Mapping[str, tuple[float | None, float | None]] | None = None) -> dict[str, tuple[float | None, float | None]]:
    """The stops drawn for each pendulum, in its swing channel's unit: ``stops`` where given
    (``{pendulum: (lo, hi)}``, either may be None), else its group's ``swing_stops()`` (the
    result's model, :func:`cpva_mbs.model.labels.pendula`): a ``(lo, hi)`` pair for every
    pendulum of the group, or one pair per pendulum; a group whose ``swing_stops()`` is None
    has no stops drawn."""
    out: dict[str, tuple[float | None, float | None]] = {}
    model = report.result.model if report.result is not None else None
    if model is not None:
        for label, p in pendula(model).items():
            value = p.absorber.swing_stops()
            pair = _pair(value)
            if pair is None and value is not None and len(value) == p.absorber.count:
                pair = _pair(value[p.index])
            if pair is not None:
                out[label] = pair
    for label, value in (stops or {}).items():
        pair = _pair(value)
        if pair is None:
            raise ValueError(f"stops[{label!r}]: expected (lo, hi), got {value!r}")
        out[str(label)] = pair
    return out


def plot_swing_stops(report: RattleReport, *,
                     stops: Mapping[str, tuple[float | None, float | None]] | None = None) -> Any:
    """Each pendulum's stored swing against time, one panel per pendulum (the monitored ones,
    then the unmonitored), its stops as horizontal dashed lines (:func:`swing_stops`), its
    impact onsets marked on the curve (the stored sample at or before each onset), the phases
    shaded.

    Artists carry gids: ``"swing:<pendulum>"`` (the curve), ``"stop:lo:<pendulum>"`` and
    ``"stop:hi:<pendulum>"`` (the lines), ``"onsets:<kind>:<pendulum>"`` (the markers of that
    kind's onsets: landings small and grey, caps and stops red).

    Returns
    -------
    matplotlib Figure
    """
    result = report.result
    channels = getattr(result, "channels", {}) or {}
    names = [p for p in (*report.pendula, *report.unmonitored) if p in channels]
    drawn = swing_stops(report, stops)
    fig = new_figure((8.0, 1.2 + 1.6 * max(len(names), 1)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(max(len(names), 1), 1, sharex=True, squeeze=False)[:, 0])
    if not names:
        axes[0].text(0.5, 0.5, "no swing stored", transform=axes[0].transAxes, ha="center", va="center")
    for ax, name in zip(axes, names):
        t = np.asarray(result.time, float)
        x = np.asarray(result.channel(name, 0), float)
        unit = str(channels[name].get("unit", ""))
        (line,) = ax.plot(t, x, lw=0.8, color="C0")
        line.set_gid(f"swing:{name}")
        lo, hi = drawn.get(name, (None, None))
        for side, value in (("lo", lo), ("hi", hi)):
            if value is not None and math.isfinite(value):
                stop = ax.axhline(value, color="C3", ls="--", lw=1.0, label="stop" if side == "lo" or lo is None else None)
                stop.set_gid(f"stop:{side}:{name}")
        mine = report.impacts_of(name)
        for kind, (marker, ms, color) in _ONSET_STYLE.items():
            onsets = np.array([i.start_s for i in mine if i.kind == kind], float)
            if onsets.size:
                k = np.clip(np.searchsorted(t, onsets, side="right") - 1, 0, len(t) - 1)
                (marks,) = ax.plot(t[k], x[k], ls="none", marker=marker, ms=ms, color=color, label=f"{kind} onset")
                marks.set_gid(f"onsets:{kind}:{name}")
        for j, (phase, a, b) in enumerate(report.phases):
            if len(report.phases) > 1 or phase != "all":
                ax.axvspan(a, b, color=f"C{j % 10}", alpha=0.08, lw=0)
        ax.set_ylabel(f"{name}\n[{unit_label(unit)}]" if unit else name, fontsize=8)
        ax.grid(True, alpha=0.3)
        if name in drawn or mine:
            ax.legend(loc="upper right", fontsize=7, frameon=False)
        if name not in drawn:
            ax.text(0.01, 0.95, "no stops known", transform=ax.transAxes, ha="left", va="top", fontsize=7)
    axes[-1].set_xlabel("time [s]")
    title = f"{report.title}: " if report.title else ""
    fig.suptitle(f"{title}swing and stops", fontsize=9)
    return fig


# -- helpers ---------------------------------------------------------------------------------
def _pair(value: Any) -> tuple[float | None, float | None] | None:
    """``value`` as a ``(lo, hi)`` pair of floats or None; None when it is not one."""
    try:
        lo, hi = value
    except (TypeError, ValueError):
        return None
    try:
        return (None if lo is None else float(lo), None if hi is None else float(hi))
    except (TypeError, ValueError):
        return None


def _cmap() -> Any:
    import matplotlib

    return matplotlib.colormaps["viridis"]


def _normalise(lo: float, hi: float) -> Any:
    from matplotlib.colors import Normalize

    return Normalize(vmin=lo, vmax=hi)


def _scalar_mappable(cmap: Any, norm: Any) -> Any:
    from matplotlib.cm import ScalarMappable

    mappable = ScalarMappable(norm=norm, cmap=cmap)
    mappable.set_array([])
    return mappable
