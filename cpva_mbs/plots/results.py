"""Plots of raw results."""
from __future__ import annotations

from typing import Any

from cpva_mbs.model.labels import groups
from cpva_mbs.plots.common import (ZOOM_PERIODS, base_period, mark_window, model_title, new_figure, pendulum_traces,
                                   plot_envelope, plot_zoom, zoom_start)
from cpva_mbs.run.results import Result


def _base_period(meta: dict) -> float | None:
    """The excitation's base period at the nominal speed (s), ``None`` without excitation."""
    from cpva_mbs.core.signals import base_order

    orders = meta.get("excitation_orders") or []
    speed = meta.get("speed")
    if not orders or not speed:
        return None
    return base_period(float(speed), base_order(orders))


def plot_swing(result: Result, *, zoom_periods: int = ZOOM_PERIODS, window: tuple[float, float] | None = None) -> Any:
    """Swing angle of the pendula (rad): the per-period envelope (max/min over each excitation
    base period) over the whole run, and the actual curves over its last ``zoom_periods``
    periods. Pendula with identical motion (same group) are drawn once, a group simulated as
    one representative is named so (:func:`~cpva_mbs.plots.common.pendulum_traces`).
    ``window`` (s) shades the analysed steady window. Each group's own swing limit
    (``Result.meta["swing_limits"]``: a slot end, a four-bar's usable range) is drawn on the
    envelope panel as dashed lines at +-limit in the colour of the group's first curve, as the
    run-up's swing figure does (gid ``"limit:<group label>"``; none for a point mass, which
    has no stop; none for a roller-path group, whose swing is an arc length). Returns the
    figure.
    """
    fig = new_figure((8.5, 6.4), layout="constrained")
    ax_e, ax_z = fig.subplots(2, 1, gridspec_kw={"height_ratios": [1.25, 1.0]})
    title = model_title(result.meta)
    traces = pendulum_traces(result.pendulum_labels, result.swing, result.model)
    swing = result.swing
    time = result.time
    period = _base_period(result.meta)
    if period is None or len(time) < 2:
        period = float(time[-1] - time[0]) / 200.0 if len(time) > 1 and time[-1] > time[0] else 1.0
        what = f"{period * 1e3:.3g} ms bins"
    else:
        what = f"excitation period {period * 1e3:.4g} ms"
    start = zoom_start(time, period, zoom_periods)
    colors = {trace.label: f"C{k % 10}" for k, trace in enumerate(traces)}
    # the widest band first, so that narrower ones stay visible on top of it
    for trace in sorted(traces, key=lambda tr: -float(abs(swing[:, tr.columns[0]]).max(initial=0.0))):
        plot_envelope(ax_e, time, swing[:, trace.columns[0]], period, color=colors[trace.label], label=trace.legend)
    for trace in traces:
        plot_zoom(ax_z, time, swing[:, trace.columns[0]], start, color=colors[trace.label], lw=1.0, label=trace.label)
    _draw_limits(ax_e, result, traces, colors)
    if window is not None:
        mark_window(ax_e, window)
    ax_e.set_title(f"per-period max/min over the whole run ({what})", fontsize=9)
    ax_z.set_title(f"last {zoom_periods} excitation periods", fontsize=9)
    for ax in (ax_e, ax_z):
        ax.set_xlabel("time [s]")
        ax.set_ylabel("swing angle [rad]")
        ax.grid(True, alpha=0.3)
    if traces:
        handles, names = ax_e.get_legend_handles_labels()
        rank = {trace.legend: k for k, trace in enumerate(traces)}
        handles, names = zip(*sorted(zip(handles, names), key=lambda hn: rank.get(hn[1], len(rank))))
        fig.legend(handles, names, loc="outside lower center", fontsize=7, ncol=min(2, len(handles)))
    else:
        ax_e.text(0.5, 0.5, "no pendula", transform=ax_e.transAxes, ha="center", va="center")
    fig.suptitle(f"{title}: pendulum swing", fontsize=11)
    return fig



def _draw_limits(ax: Any, result: Result, traces: list, colors: dict[str, str]) -> None:
    """Dashed lines at +-each group's swing limit (rad) on ``ax``, labelled once per group
    (a group whose swing is no angle, a roller path's arc length in m, has none on this axis)."""
    limits = result.meta.get("swing_limits") or {}
    known = groups(result.model) if result.model is not None else {}
    for label, limit in limits.items():
        found = known.get(label)  # the model's group of that label
        if limit is None or found is None or found.absorber.swing_unit != "rad":
            continue
        g, cls = found.index, type(found.absorber)
        color = next((colors[t.label] for t in traces if t.group == g), "k")
        what = cls.limit_name
        name = f"{cls.display_name()} group {g}"
        for sign in (1.0, -1.0):
            line = ax.axhline(sign * float(limit), ls="--", lw=1.0, color=color,
                              label=f"{name}: {what} ±{float(limit):.4g} rad" if sign > 0 else None)
            line.set_gid(f"limit:{label}")
