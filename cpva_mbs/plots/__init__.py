"""Figures built from result objects (never recomputing physics)."""
from cpva_mbs.plots.results import plot_swing

__all__ = ["plot_swing"]
