"""Figure of a Monte-Carlo tolerance study (:class:`cpva_mbs.analysis.tolerance.ToleranceStudy`):
the histogram of %Att with the target and the nominal value as vertical lines, the histogram of
the largest swing, and the fields' importance for %Att (root of the summed squared standardised
regression coefficients) as bars, largest first, with their bootstrap intervals; the title says
whether the ranking is significant (grey bars when it is not). Draws the study's own numbers.

Artists carry gids: ``"percent-histogram"``, ``"target"``, ``"nominal"``, ``"swing-histogram"``,
``"sensitivity"``, ``"sensitivity-interval"``.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cpva_mbs.analysis.tolerance import CONFIDENCE, format_p
from cpva_mbs.plots.common import new_figure

if TYPE_CHECKING:
    from cpva_mbs.analysis.tolerance import ToleranceStudy

__all__ = ["plot_tolerance"]


def _bins(values: np.ndarray) -> int:
    return max(5, min(30, int(np.sqrt(values.size)) + 1))


def plot_tolerance(study: "ToleranceStudy", target_percent: float | None = None) -> Any:
    """Three panels: %Att histogram (target and nominal lines), max swing histogram (deg),
    the fields' importance for %Att. Returns the figure."""
    fig = new_figure((13.0, 4.0), layout="constrained")
    ax_p, ax_s, ax_r = fig.subplots(1, 3)
    percent = study.values("percent")
    if percent.size:
        _, _, patches = ax_p.hist(percent, bins=_bins(percent), color="tab:blue", alpha=0.8)
        for patch in patches:
            patch.set_gid("percent-histogram")
    if target_percent is not None:
        ax_p.axvline(target_percent, color="tab:red", ls="--", gid="target",
                     label=f"target {target_percent:g} % (yield {100 * study.yield_fraction(target_percent):.0f} %)")
    if study.nominal.get("percent") is not None:
        ax_p.axvline(study.nominal["percent"], color="k", lw=1, gid="nominal", label="nominal")
    ax_p.set_xlabel("%Att [%]")
    ax_p.set_ylabel("samples")
    if ax_p.get_legend_handles_labels()[0]:
        ax_p.legend(fontsize=8)
    swing = study.values("max_swing_deg")
    if swing.size:
        _, _, patches = ax_s.hist(swing, bins=_bins(swing), color="tab:green", alpha=0.8)
        for patch in patches:
            patch.set_gid("swing-histogram")
    if study.nominal.get("max_swing_deg") is not None:
        ax_s.axvline(study.nominal["max_swing_deg"], color="k", lw=1, label="nominal")
        ax_s.legend(fontsize=8)
    ax_s.set_xlabel("largest swing [deg]")
    ax_s.set_ylabel("samples")
    try:
        sens = study.sensitivity("percent")
    except ValueError:  # too few samples for a regression
        sens = None
    if sens is not None and sens.ranking:
        fields = sens.fields[::-1]
        names = [f.field for f in fields]
        values = np.array([f.importance for f in fields])
        colour = "tab:orange" if sens.significant else "0.6"
        ax_r.barh(names, values, color=colour, gid="sensitivity")
        if sens.resamples:
            low = np.array([f.interval[0] for f in fields])
            high = np.array([f.interval[1] for f in fields])
            bars = ax_r.errorbar(values, names, xerr=np.vstack([np.clip(values - low, 0.0, None),
                                                               np.clip(high - values, 0.0, None)]),
                                 fmt="none", ecolor="k", capsize=3, lw=1)
            for artist in bars.get_children():
                artist.set_gid("sensitivity-interval")
        verdict = "significant" if sens.significant else "NOT significant"
        ax_r.set_title(f"{verdict}: R^2 {sens.r_squared:.2f}, adjusted {sens.adjusted_r_squared:.2f}, "
                       f"F-test p {format_p(sens.p_value)}", fontsize=9)
    ax_r.set_xlabel(f"importance for %Att: sqrt(sum SRC^2) ({100 * CONFIDENCE:g} % interval)", fontsize=9)
    if study.title:
        fig.suptitle(study.title)
    return fig
