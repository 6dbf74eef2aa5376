"""Figures built from result objects (never recomputing physics)."""
from cpva_mbs.plots.common import (Envelope, PendulumTrace, add_hz_axis, envelope, model_title,
                                   pendulum_traces, plot_envelope)
from cpva_mbs.plots.results import plot_swing

__all__ = ["Envelope", "PendulumTrace", "add_hz_axis", "envelope", "model_title", "pendulum_traces",
           "plot_envelope", "plot_swing"]
