"""Figure of a design search (:class:`cpva_mbs.workflows.studies.optimize.OptimizationResult`): the
objective (penalised worst-case %Att) of each evaluated design in order, feasible designs filled
and infeasible ones hollow, with the best so far as a step line and the start design's value as
a horizontal line. Draws the search's own numbers.

Artists carry gids: ``"evaluations"``, ``"infeasible"``, ``"best-so-far"``, ``"start"``.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from cpva_mbs.plots.common import new_axes

__all__ = ["plot_optimization"]


def plot_optimization(objectives: Sequence[float], feasible: Sequence[bool], *, title: str | None = None,
                      ax: Any = None) -> Any:
    """Objective (%) against evaluation number, the best so far and the start's value.

    Parameters
    ----------
    objectives : sequence of float
        Objective of each evaluation in order (the first is the start design).
    feasible : sequence of bool
        Whether each evaluation met the swing and saturation constraints.
    ax : matplotlib Axes, optional
        Draw into it (default: a new figure).

    Returns
    -------
    matplotlib Figure
    """
    values = np.asarray(objectives, dtype=float)
    ok = np.asarray(feasible, dtype=bool)
    if values.shape != ok.shape:
        raise ValueError(f"plot_optimization: {values.size} objectives but {ok.size} feasibility flags")
    ax = new_axes(ax)
    n = np.arange(1, values.size + 1)
    if ok.any():
        ax.plot(n[ok], values[ok], "o", color="tab:blue", label="feasible", gid="evaluations")
    if (~ok).any():
        ax.plot(n[~ok], values[~ok], "o", mfc="none", color="tab:red", label="infeasible (penalised)",
                gid="infeasible")
    if values.size:
        ax.step(n, np.maximum.accumulate(values), where="post", color="k", lw=1.2, label="best so far",
                gid="best-so-far")
        ax.axhline(values[0], color="tab:gray", ls="--", lw=1, label="start design", gid="start")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("worst-case %Att (penalised) [%]")
    if title:
        ax.set_title(title)
    ax.legend(fontsize=8)
    return ax.figure
