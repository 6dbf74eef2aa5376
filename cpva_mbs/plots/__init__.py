"""All figures of the package, built from result and analysis objects (never recomputing
physics). The objects' ``.plot()`` methods hand off to these functions.

* :mod:`.common`: the shared helpers (:func:`new_figure`, :func:`new_axes`, envelopes, the
  engine-order axis with Hz on top, pendulum names, titles);
* :mod:`.results`: pendulum swing of a run;
* :mod:`.spectrum`, :mod:`.attenuation`: spectra and the attenuation figure;
* :mod:`.startup`: order tracks and the start-up figures;
* :mod:`.linear`: modes, Campbell diagram, forced responses, tuning and set-up comparisons;
* :mod:`.design`: the design tools' charts and slot drawings;
* :mod:`.mechanism`: the mechanism drawn in a pose (rotor, pendula, rollers, slots, paths, stops).
"""
from cpva_mbs.plots.attenuation import plot_attenuation
from cpva_mbs.plots.common import (Envelope, PendulumTrace, add_hz_axis, envelope, model_title, new_axes, new_figure,
                                   pendulum_traces, plot_envelope)
from cpva_mbs.plots.linear import (plot_campbell, plot_configuration_comparison, plot_frequency_response, plot_modes,
                                   plot_tuning_study, plot_two_inertia_response)
from cpva_mbs.plots.mechanism import plot_mechanism
from cpva_mbs.plots.results import plot_swing
from cpva_mbs.plots.spectrum import plot_spectrum
from cpva_mbs.plots.startup import plot_order_track, plot_startup

__all__ = ["Envelope", "PendulumTrace", "add_hz_axis", "envelope", "model_title", "new_axes", "new_figure",
           "pendulum_traces", "plot_attenuation", "plot_campbell", "plot_configuration_comparison", "plot_envelope",
           "plot_frequency_response", "plot_mechanism", "plot_modes", "plot_order_track", "plot_spectrum", "plot_startup", "plot_swing",
           "plot_tuning_study", "plot_two_inertia_response"]
