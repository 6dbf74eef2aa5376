"""Linear analysis of a rotor (rigid, dual-mass flywheel or a torsional chain of inertias)
carrying pendula, about steady rotation. Pure numpy/scipy (no Exudyn); SI units, ``_hz`` in
Hz, ``_rpm`` in rev/min.

One module per question:

* :mod:`cpva_mbs.model.linear`: the building blocks and the matrices M, C, K
  (:class:`LinearPendulum`, :class:`LinearBody`, :class:`LinearRotor`, :class:`LinearChain`,
  :func:`linear_matrices`; re-exported here);
* :mod:`.modes`: natural frequencies and mode shapes;
* :mod:`.campbell_diagram`: natural frequencies over speed, resonance crossings, veerings;
* :mod:`.response`: forced (harmonic) response, anti-resonances, two inertias in closed form;
* :mod:`.comparison`: pendulum tunings and absorber set-ups compared on a DMF.
* :mod:`.whole_model`: a whole model's linear system (from the plug-ins' linear models), its
  Campbell diagram and forced response, cross-checked against Exudyn's linearisation.

The seed paper's studies at its own parameters are in :mod:`cpva_mbs.workflows.studies.seed_linear`;
the figures in :mod:`cpva_mbs.plots.linear`.
"""
from cpva_mbs.analysis.linear.campbell_diagram import Campbell, Crossing, Veering, campbell
from cpva_mbs.analysis.linear.comparison import (ConfigurationComparison, TuningStudy, compare_configurations,
                                                 compare_tunings)
from cpva_mbs.analysis.linear.modes import Modes, natural_frequencies
from cpva_mbs.analysis.linear.response import (FrequencyResponse, TwoInertiaResponse, antiresonances, forced_response,
                                               order_response, two_inertia_response)
from cpva_mbs.model.linear import LinearBody, LinearChain, LinearPendulum, LinearRotor, LinearSystem, linear_matrices

__all__ = [
    "LinearPendulum",
    "LinearBody",
    "LinearRotor",
    "LinearChain",
    "LinearSystem",
    "Modes",
    "Campbell",
    "Veering",
    "Crossing",
    "FrequencyResponse",
    "TwoInertiaResponse",
    "TuningStudy",
    "ConfigurationComparison",
    "linear_matrices",
    "natural_frequencies",
    "campbell",
    "forced_response",
    "order_response",
    "antiresonances",
    "two_inertia_response",
    "compare_tunings",
    "compare_configurations",
]
