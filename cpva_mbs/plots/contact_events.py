"""Timeline of roller contact events (:class:`cpva_mbs.analysis.contact_events.ContactEvents`):
one row per roller, its state intervals as coloured bars (rolling, sliding, lifted, impact;
``contact`` and ``unknown`` for derived or missing states), its impact onsets marked. Draws the
analysis's own intervals and onsets; nothing is recomputed.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cpva_mbs.plots.common import new_axes

if TYPE_CHECKING:
    from cpva_mbs.analysis.contact_events import ContactEvents

__all__ = ["IMPACT_MARKERS", "STATE_COLORS", "plot_contact_events"]

STATE_COLORS = {"rolling": "C2", "sliding": "C1", "lifted": "C0", "impact": "C3", "contact": "0.65",
                "unknown": "0.9"}
"""Bar colour of every state name (:data:`cpva_mbs.analysis.contact_events.STATES`)."""

IMPACT_MARKERS = {"cap": ("v", "end-cap impact onset"), "landing": ("^", "landing onset")}
"""Marker and legend entry of each impact kind."""

_BAR = 0.7  # bar height, rows are 1 apart


def plot_contact_events(events: ContactEvents, ax: Any = None) -> Any:
    """Contact-state timeline: one row per roller (the first on top), a bar per state
    interval, a marker above the bar at every impact onset.

    Artists carry gids: ``"states:<state>:<roller>"`` (the collection of that state's
    bars, as ``Axes.broken_barh`` returns it) and ``"impacts:<kind>:<roller>"`` (a Line2D of
    the onsets, x in s).

    Parameters
    ----------
    events : ContactEvents
    ax : matplotlib Axes or None
        Where to draw (default: a new figure, 8 in wide, 0.4 in per roller).

    Returns
    -------
    matplotlib Figure
    """
    names = list(events.rollers)
    ax = new_axes(ax, (8.0, 1.6 + 0.4 * max(len(names), 1)), layout="constrained")
    labelled: set[str] = set()

    def label(entry: str) -> dict[str, str]:
        if entry in labelled:
            return {}
        labelled.add(entry)
        return {"label": entry}

    for row, name in enumerate(names):
        roller = events.rollers[name]
        y = len(names) - 1 - row
        spans: dict[str, list[tuple[float, float]]] = {}
        for state, start, end in roller.states:
            spans.setdefault(state, []).append((start, end - start))
        for state, bars in spans.items():
            artist = ax.broken_barh(bars, (y - _BAR / 2, _BAR), facecolors=STATE_COLORS.get(state, "0.9"),
                                    edgecolor="none", **label(state))
            artist.set_gid(f"states:{state}:{name}")
        for kind, (marker, entry) in IMPACT_MARKERS.items():
            onsets = [i.start_s for i in roller.impacts if i.kind == kind]
            if onsets:
                (line,) = ax.plot(onsets, np.full(len(onsets), y + _BAR / 2 + 0.08), ls="none", marker=marker,
                                  color="k", ms=5, **label(entry))
                line.set_gid(f"impacts:{kind}:{name}")
    if names:
        ax.set_yticks(range(len(names)))
        ax.set_yticklabels(names[::-1], fontsize=8)
        handles, entries = ax.get_legend_handles_labels()
        order = [*STATE_COLORS, *(entry for _, entry in IMPACT_MARKERS.values())]  # states, then onsets
        ranked = sorted(zip(handles, entries), key=lambda pair: order.index(pair[1]))
        ax.legend(*zip(*ranked), loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    else:
        ax.set_yticks([])
        ax.text(0.5, 0.5, "no rollers", transform=ax.transAxes, ha="center", va="center")
    ax.set_ylim(-0.7, max(len(names), 1) - 0.1)
    ax.set_xlim(*events.window)
    ax.set_xlabel("time [s]")
    ax.grid(True, axis="x", alpha=0.3)
    title = f"{events.title}: " if events.title else ""
    ax.set_title(f"{title}roller contact states, {events.impact_count} impact(s)", fontsize=9)
    return ax.figure
