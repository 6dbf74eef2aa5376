"""Plots of raw results."""
from __future__ import annotations

from cpva_mbs.results import Result


def plot_swing(result: Result, ax=None):
    """Swing angle of every pendulum vs time (rad). Returns the figure."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 3.5))
    else:
        fig = ax.figure
    for label, column in zip(result.pendulum_labels, result.swing.T):
        ax.plot(result.time, column, lw=0.6, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("swing angle [rad]")
    ax.set_title(result.meta.get("title", ""), fontsize=10)
    ax.grid(True, alpha=0.3)
    if result.pendulum_labels:
        ax.legend(fontsize=7, ncol=4, loc="upper right")
    fig.tight_layout()
    return fig
