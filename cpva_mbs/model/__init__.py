"""The model: frozen dataclasses in SI units, checked on construction (data only; model files
are read and written by :mod:`cpva_mbs.modelfile`).

* :mod:`~cpva_mbs.model.spec` -- :class:`Model`, :class:`Excitation`, :class:`SimulationSpec`,
  :class:`AnalysisSpec`, :class:`Meta` (the rotor and absorber classes are in
  :mod:`cpva_mbs.components.rotors` and :mod:`cpva_mbs.components.morphologies`);
* :mod:`~cpva_mbs.model.amplitudes` -- :class:`AmplitudeTable`, order torques over speed x load;
* :mod:`~cpva_mbs.model.drive` -- :class:`Drive`, a mean drive torque and a speed-proportional load;
* :mod:`~cpva_mbs.model.gravity` -- :class:`Gravity`, a uniform field in the ground frame (m/s^2);
* :mod:`~cpva_mbs.model.transient` -- :class:`TransientTorque`, a piecewise-linear torque over time;
* :mod:`~cpva_mbs.model.checks` -- the value checks the constructors and the reader share;
* :mod:`~cpva_mbs.model.labels` -- the names groups and pendula are built and stored under, and
  their lookup in a model (:class:`~cpva_mbs.model.labels.Pendulum`);
* :mod:`~cpva_mbs.model.reader` -- :class:`Section`, typed access to one TOML table;
"""
from cpva_mbs.model.amplitudes import AmplitudeTable
from cpva_mbs.model.drive import Drive
from cpva_mbs.model.gravity import Gravity
from cpva_mbs.model.run_up import RunUp
from cpva_mbs.model.transient import TransientTorque
from cpva_mbs.model.spec import AnalysisSpec, Excitation, Meta, Model, SimulationSpec

__all__ = ["AmplitudeTable", "AnalysisSpec", "Drive", "Excitation", "Gravity", "Meta", "Model", "RunUp",
           "SimulationSpec", "TransientTorque"]
