"""Figures of a study report: %Att per case beside the paper, %Att over swept fields, the
paper-style comparison of cases (Figs 13-18) and start-ups compared. They draw what the study
runner computed and stored (summaries, curves files); nothing is recomputed."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cpva_mbs.analysis.attenuation import marked_percent
from cpva_mbs.plots.common import (ZOOM_PERIODS, add_hz_axis, mark_window, order_axis_label, plot_envelope, plot_zoom,
                                   zoom_start)
from cpva_mbs.core.signals import base_order

_COLORS = {"PM": "C0", "CONV-T": "C1", "DIV-T": "C1", "CONV-CS": "C2", "DIV-CS": "C2", "CONV-CS tuned": "C3",
           "DIV-CS tuned": "C3"}


def plot_study_attenuation(table, title: str | None = None):
    """Bar chart of %Att per case of a :class:`~cpva_mbs.workflows.studies.table.StudyTable`, ours
    beside the paper's where it gives one; ``title`` names the study."""
    import matplotlib.pyplot as plt

    done = [r for r in table.rows if r["status"] == "complete"]
    fig, ax = plt.subplots(figsize=(max(6.0, 0.55 * len(done) + 2), 4.2))
    x = np.arange(len(done))
    ax.bar(x - 0.2, [r["percent"] if r["percent"] is not None else np.nan for r in done], 0.4, label="cpva_mbs",
           color="C0")
    paper = [r["paper_percent"] if r["paper_percent"] is not None else np.nan for r in done]
    ax.bar(x + 0.2, paper, 0.4, label="paper", color="0.6")
    ax.set_xticks(x, [r["name"] + (" (window inside the ramp)" if r.get("window_inside_ramp") else "")
                      for r in done], rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("%Att [%]")
    low = min([0.0] + [r["percent"] for r in done if r["percent"] is not None])
    ax.set_ylim(min(low, 0.0), 100)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{title + ': ' if title else ''}%Att (eq. 9) per case", fontsize=10)
    fig.tight_layout()
    return fig


def plot_study_sweep(table, title: str | None = None):
    """%Att over the swept fields of a :class:`~cpva_mbs.workflows.studies.table.StudyTable`: a line
    per excitation order over one field, a heat map over two. ``None`` for other sweeps."""
    import matplotlib.pyplot as plt

    rows = [r for r in table.rows if r["values"] and r["status"] == "complete"]
    if not rows or len(table.swept_fields) not in (1, 2):
        return None
    if len(table.swept_fields) == 1:
        f = table.swept_fields[0]
        rows.sort(key=lambda r: r["values"][f])
        x = [r["values"][f] for r in rows]
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        ax.plot(x, [r["percent"] for r in rows], "o-", label="%Att (eq. 9)")
        for o in table.orders:
            ax.plot(x, [r["orderwise"].get(o, np.nan) for r in rows], "s--", ms=4, label=f"order {o}")
        ax.set_xlabel(f)
        ax.set_ylabel("attenuation [%]")
        ax.set_title(f"{title + ': ' if title else ''}attenuation over {f}", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        return fig
    fx, fy = table.swept_fields
    xs = sorted({r["values"][fx] for r in rows})
    ys = sorted({r["values"][fy] for r in rows})
    grid = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        grid[ys.index(r["values"][fy]), xs.index(r["values"][fx])] = r["percent"]
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, float) else str(v) for v in xs])
    ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, float) else str(v) for v in ys])
    for (i, j), v in np.ndenumerate(grid):
        if np.isfinite(v):
            ax.text(j, i, f"{v:.1f}", ha="center", va="center", fontsize=7, color="w")
    ax.set_xlabel(fx)
    ax.set_ylabel(fy)
    ax.set_title(f"{title + ': ' if title else ''}%Att over {fx} and {fy}", fontsize=10)
    fig.colorbar(im, ax=ax, label="%Att [%]")
    fig.tight_layout()
    return fig


def plot_comparison(title: str, members: list[tuple[str, dict, Path]]):
    """A figure in the style of the paper's Figs 13-18: per case (titled with its model) the
    per-period envelope of the rotor acceleration over the whole run over the bare rotor's
    (grey; steady window shaded) and the actual curves over the last excitation periods, and
    all spectra below against engine order (Hz on top).

    ``members``: ``(label, summary, curves file)`` of the cases in the figure (the
    ``_curves.npz`` files the study runner wrote; a missing file is left out).
    """
    import matplotlib.pyplot as plt

    curves = []
    for label, summary, path in members:
        if path.exists():
            with np.load(path) as c:
                curves.append((label, summary, {k: c[k] for k in c.files}))

    n = max(1, len(curves))
    fig = plt.figure(figsize=(10.0, 2.1 * n + 4.0), layout="constrained")
    grid = fig.add_gridspec(n + 1, 2, height_ratios=[1.0] * n + [1.7], width_ratios=[2.6, 1.0])
    ax_f = fig.add_subplot(grid[n, :])
    first_e = first_z = None
    speed = None
    for k, (label, summary, c) in enumerate(curves):
        ax_e = fig.add_subplot(grid[k, 0], sharex=first_e, sharey=first_e)
        ax_z = fig.add_subplot(grid[k, 1], sharex=first_z, sharey=first_e or ax_e)
        first_e, first_z = first_e or ax_e, first_z or ax_z
        color = _COLORS.get(label, f"C{k}")
        hz_per_order = float(c["spectrum_frequency"][-1] / c["spectrum_order"][-1])
        speed = 2.0 * math.pi * hz_per_order
        orders = [float(o) for o in (summary.get("order_amplitudes") or {"1": None})]
        period = 1.0 / (hz_per_order * base_order(orders))
        start = zoom_start(c["time"], period, ZOOM_PERIODS)
        plot_envelope(ax_e, c["time_without"], c["acceleration_without"], period, color="0.6", label="without CPVA")
        plot_envelope(ax_e, c["time"], c["acceleration"], period, color=color,
                      label=f"{label}: %Att {marked_percent(summary.get('attenuation_percent'), summary.get('window_inside_ramp'), digits=1)}")
        mark_window(ax_e, c["window"], label="steady window")
        plot_zoom(ax_z, c["time_without"], c["acceleration_without"], start, color="0.6", lw=0.9)
        plot_zoom(ax_z, c["time"], c["acceleration"], start, color=color, lw=0.9)
        ax_e.set_title(f"{summary.get('title') or label}: per-period max/min", fontsize=8, loc="left")
        ax_z.set_title(f"last {ZOOM_PERIODS} excitation periods", fontsize=8)
        ax_e.set_ylabel("[rad/s$^2$]", fontsize=8)
        for ax in (ax_e, ax_z):
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=8)
            if k < n - 1:
                ax.tick_params(labelbottom=False)
            else:
                ax.set_xlabel("time [s]", fontsize=8)
        ax_z.tick_params(labelleft=False)
        ax_e.legend(fontsize=7, loc="upper left", ncol=3)
        if k == 0:
            ax_f.plot(c["spectrum_order_without"], c["spectrum_amplitude_without"], lw=1.0, color="0.6",
                      label="without CPVA")
            window = c["window"]
            ax_f.set_title(f"rotor acceleration spectra over the steady window {window[0]:.2f}-{window[1]:.2f} s",
                           fontsize=9)
        ax_f.plot(c["spectrum_order"], c["spectrum_amplitude"], lw=0.9, color=color,
                  ls="--" if label.startswith("DIV") else "-", label=label)
    if first_e is not None:
        lo, hi = first_e.get_ylim()
        first_e.set_ylim(lo, hi + 0.3 * (hi - lo))  # room for the legends
    if speed is not None:
        ax_f.set_xlabel(order_axis_label(speed))
        add_hz_axis(ax_f, speed)
    else:
        ax_f.set_xlabel("engine order [-]")
    ax_f.set_ylabel("amplitude [rad/s$^2$]")
    ax_f.set_yscale("log")
    ax_f.set_ylim(bottom=1e-3)
    ax_f.set_xlim(left=0.0)
    ax_f.grid(True, alpha=0.3)
    ax_f.legend(fontsize=8, loc="upper right")
    fig.suptitle(f"{title}: rotor angular acceleration", fontsize=11)
    return fig


def plot_startup_comparison(members: list[tuple[str, dict, Path]], title: str | None = None):
    """Secondary speed, DMF relative angle and the 2nd-order amplitude of the secondary's
    acceleration vs time for several start-ups (from the runner's curves files), with the
    phase boundaries A|B (dotted) and B|C (dashed): once, with the phases shaded and lettered,
    when every case has the same, else per case in its colour; ``title`` names the study."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    fig, axes = plt.subplots(3, 1, figsize=(8.5, 9.0), sharex=True, layout="constrained")
    bounds: list[tuple[str, float, float]] = []  # (colour, A|B, B|C) per case, s
    for k, (label, summary, path) in enumerate(members):
        if not path.exists():
            continue
        with np.load(path) as c:
            speeds = [n for n in c.files if n.startswith("speed_rpm__")]
            tracks = [n for n in c.files if n.startswith("track_amplitude__")]
            color = f"C{k % 10}"
            if speeds:
                axes[0].plot(c["time"], c[speeds[-1]], lw=0.6, color=color, label=label)
            axes[1].plot(c["time"], c["dmf_angle"] / math.pi, lw=0.6, color=color)
            if tracks:
                name = tracks[-1].split("__", 1)[1]
                axes[2].plot(c[f"track_time__{name}"], c[tracks[-1]], lw=0.8, color=color)
            if "phases" in c.files:
                bounds.append((color, float(c["phases"][0]), float(c["phases"][1])))
    common = len({(a, b) for _, a, b in bounds}) == 1
    limits = axes[0].get_xlim()
    for color, a_end, c_start in bounds[:1] if common else bounds:
        for ax in axes:
            ax.axvline(a_end, color="k" if common else color, ls=":", lw=0.8)
            ax.axvline(c_start, color="k" if common else color, ls="--", lw=0.8)
    if common:  # one set of phases: shade and letter them
        from matplotlib.transforms import blended_transform_factory

        _, a_end, c_start = bounds[0]
        end = limits[1]
        for ax in axes:
            top = blended_transform_factory(ax.transData, ax.transAxes)
            for (lo, hi), name, shade in (((0.0, a_end), "A", "C2"), ((a_end, c_start), "B", "C1"),
                                          ((c_start, end), "C", "C0")):
                ax.axvspan(lo, hi, color=shade, alpha=0.06, lw=0)
                ax.text(0.5 * (lo + hi), 0.97, name, transform=top, ha="center", va="top", fontsize=8)
    axes[0].set_xlim(limits)
    axes[0].set_ylabel("secondary speed [rpm]")
    axes[1].set_ylabel("DMF angle [pi rad]")
    axes[2].set_ylabel("2nd-order accel. [rad/s$^2$]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    handles, names = axes[0].get_legend_handles_labels()
    if bounds:
        handles += [Line2D([], [], color="k", ls=":", lw=0.8), Line2D([], [], color="k", ls="--", lw=0.8)]
    if common:
        _, a_end, c_start = bounds[0]
        names += [f"A|B at {a_end:.3f} s: end of phase A (starter)", f"B|C at {c_start:.3f} s: start of phase C (idle)"]
    elif bounds:
        names += ["A|B: end of phase A (starter), in the case's colour", "B|C: start of phase C (idle)"]
    axes[0].legend(handles, names, fontsize=7, ncol=2)
    axes[0].set_title("secondary speed", fontsize=9)
    axes[1].set_title("DMF relative angle (secondary - primary)", fontsize=9)
    axes[2].set_title("2nd-order amplitude of the secondary's angular acceleration", fontsize=9)
    fig.suptitle(f"{title + ': ' if title else ''}start-ups compared", fontsize=11)
    return fig
