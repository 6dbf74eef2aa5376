"""Figures of a run-up: order-tracked amplitudes (:class:`cpva_mbs.analysis.orders.OrderTrack`)
and the start-up report (:class:`cpva_mbs.analysis.startup.StartupReport`) in the style of the
start-up paper's Figs 7-17, phases A/B/C (and the stop after a key-off) shaded and their
boundaries labelled; a report with rattle metrics (its ``rattle``, a
:class:`~cpva_mbs.analysis.rattle.RattleReport`) adds the impacts against time and rpm and
the swing with the stops (:mod:`cpva_mbs.plots.rattle`). Draws the report's own histories;
nothing is recomputed.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cpva_mbs.plots.common import headroom, new_axes, new_figure, unit_label

if TYPE_CHECKING:
    from cpva_mbs.analysis.orders import OrderTrack
    from cpva_mbs.analysis.startup import StartupReport

__all__ = ["plot_order_track", "plot_startup"]


def plot_order_track(track: OrderTrack, ax: Any = None, *, against: str = "time", order: float | None = None) -> Any:
    """Order amplitude vs time or speed, one curve per tracked order (or only ``order``).

    Parameters
    ----------
    track : OrderTrack
    ax : matplotlib Axes or None
        Where to draw (default: a new 7 x 3.5 in figure).
    against : str
        ``"time"`` (window centres, s) or ``"speed"`` (window mean speeds, rpm).
    order : float or None
        The one order to draw, -.

    Returns
    -------
    matplotlib Axes
    """
    ax = new_axes(ax, (7, 3.5))
    x = track.time if against == "time" else track.speed_rpm
    for o in ([order] if order is not None else track.orders):
        ax.plot(x, track.order(o), label=f"{track.label} order {o:g}".strip())
    ax.set_xlabel("time [s]" if against == "time" else "speed [rpm]")
    ax.set_ylabel(f"amplitude [{unit_label(track.unit)}]" if track.unit else "amplitude")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return ax


def plot_startup(report: StartupReport, out_dir: str | Path | None = None, *, title: str | None = None) -> list:
    """The start-up figures: speeds, DMF angle, order amplitude vs time (phases A/B/C shaded
    and lettered, their boundaries labelled; on the speed and DMF-angle figures the stop after
    a key-off too), and the order amplitude vs speed (the phase boundaries marked on each
    curve). A report whose ``rattle`` holds rattle metrics adds ``startup_impacts`` (impacts
    against time and rotor speed, :func:`cpva_mbs.plots.rattle.plot_impacts`) and
    ``startup_swing_stops`` (each pendulum's swing with its stops,
    :func:`cpva_mbs.plots.rattle.plot_swing_stops`).

    Parameters
    ----------
    report : StartupReport
    out_dir : str, Path or None
        Folder to save them in as ``startup_*.png`` (120 dpi), each written atomically.
    title : str or None
        Title prefix (default: the model's, ``report.title``, else ``"start-up"``).

    Returns
    -------
    list of matplotlib Figure
        Each labelled with its file's stem (``fig.get_label()``, e.g. ``"startup_speed"``).
    """
    name = title if title is not None else (report.title or "start-up")
    o = f"{report.order:g}"
    figures = []
    fig = new_figure((8, 4.4), layout="constrained")
    ax = fig.subplots()
    for side, values in report.speed_rpm.items():
        ax.plot(report.time, values, lw=0.6, label=side)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("speed [rpm]")
    ax.set_title(f"{name}: speeds of the DMF primary and secondary", fontsize=10)
    figures.append(("startup_speed", fig, ax))
    fig = new_figure((8, 4.4), layout="constrained")
    ax = fig.subplots()
    ax.plot(report.time, report.dmf_angle / math.pi, lw=0.6, label="secondary - primary")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("DMF relative angle [pi rad]")
    ax.set_title(f"{name}: DMF relative angle", fontsize=10)
    figures.append(("startup_dmf_angle", fig, ax))
    fig = new_figure((8, 4.4), layout="constrained")
    ax = fig.subplots()
    for track in report.tracks.values():
        plot_order_track(track, ax, order=report.order)
    ax.set_title(f"{name}: order-{o} amplitude of the angular acceleration vs time", fontsize=10)
    figures.append((f"startup_order{o}_time", fig, ax))
    fig = new_figure((8, 4.4), layout="constrained")
    ax = fig.subplots()
    for track in report.tracks.values():
        line = plot_order_track(track, ax, against="speed", order=report.order).lines[-1]
        for t, marker, text in ((report.phases.a_end, "s", "A|B"), (report.phases.c_start, "D", "B|C")):
            k = int(np.argmin(np.abs(track.time - t)))
            ax.plot(track.speed_rpm[k], track.order(report.order)[k], marker, color=line.get_color(), ms=6,
                    mfc="none")
            ax.annotate(text, (track.speed_rpm[k], track.order(report.order)[k]), textcoords="offset points",
                        xytext=(5, 5), fontsize=8, color=line.get_color())
    ax.set_title(f"{name}: order-{o} amplitude vs speed (markers: phase boundaries)", fontsize=10)
    figures.append((f"startup_order{o}_speed", fig, ax))
    how = "detected" if report.phases.detected else "given"
    for fname, fig, ax in figures:
        ax.grid(True, alpha=0.3)
        if fname != f"startup_order{o}_speed":
            headroom(ax, 0.12)
            _mark_phases(report, ax, how, stop=fname in ("startup_speed", "startup_dmf_angle"))
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=8)
        else:
            ax.legend(loc="best", fontsize=8)
    rattle = getattr(report, "rattle", None)
    if rattle is not None:
        from cpva_mbs.plots.rattle import plot_impacts, plot_swing_stops

        figures.append(("startup_impacts", plot_impacts(rattle), None))
        figures.append(("startup_swing_stops", plot_swing_stops(rattle), None))
    for fname, fig, _ in figures:
        fig.set_label(fname)
    if out_dir is not None:
        from cpva_mbs.core.fileio import atomic_open

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        for fname, fig, _ in figures:
            with atomic_open(out / f"{fname}.png", "wb") as fh:
                fig.savefig(fh, format="png", dpi=120)
    return [fig for _, fig, _ in figures]


def _mark_phases(report: StartupReport, ax: Any, how: str, *, stop: bool = False) -> None:
    """Shade phases A/B/C on a time axis, letter them, and label the two boundary lines
    (``how``: ``"detected"`` or ``"given"``); with ``stop`` and a key-off, the stop phase
    too (shaded, named ``"stop"``, the key-off line labelled). Spans carry gids
    ``"phase:<name>"`` (``A``, ``B``, ``C``, ``stop``)."""
    from matplotlib.transforms import blended_transform_factory

    top = blended_transform_factory(ax.transData, ax.transAxes)
    names = {"A": "A: starter", "B": "B: run-up", "C": "C: idle", "stop": "stop"}
    colours = {"A": "C2", "B": "C1", "C": "C0", "stop": "C3"}
    key_off = report.phases.key_off
    for phase in ("A", "B", "C", "stop") if stop and key_off is not None else "ABC":
        lo, hi = report.phases.bounds(phase)
        span = ax.axvspan(lo, hi, color=colours[phase], alpha=0.06, lw=0)
        span.set_gid(f"phase:{phase}")
        ax.text(0.5 * (lo + hi), 0.97, names[phase], transform=top, ha="center", va="top", fontsize=8,
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.7", "alpha": 0.8})
    if stop and key_off is not None:
        ax.axvline(key_off, color="C3", ls="-.", lw=0.9, label=f"key-off at {key_off:.3f} s (fuel cut, governor off)")
    detected = how == "detected"
    ax.axvline(report.phases.a_end, color="k", ls=":", lw=0.9,
               label=f"A|B at {report.phases.a_end:.3f} s ({'starter disengaged' if detected else 'given'})")
    ax.axvline(report.phases.c_start, color="k", ls="--", lw=0.9,
               label=f"B|C at {report.phases.c_start:.3f} s ({'idle speed settled' if detected else 'given'})")
