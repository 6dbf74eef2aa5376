"""The model: frozen dataclasses in SI units, checked on construction; model files (TOML) are
one way to build them.

* :mod:`~cpva_mbs.model.spec` -- :class:`Model`, :class:`Excitation`, :class:`SimulationSpec`,
  :class:`AnalysisSpec`, :class:`Meta` (the rotor and absorber classes are in
  :mod:`cpva_mbs.rotors` and :mod:`cpva_mbs.morphologies`);
* :mod:`~cpva_mbs.model.amplitudes` -- :class:`AmplitudeTable`, order torques over speed x load;
* :mod:`~cpva_mbs.model.drive` -- :class:`Drive`, a mean drive torque and a speed-proportional load;
* :mod:`~cpva_mbs.model.transient` -- :class:`TransientTorque`, a piecewise-linear torque over time;
* :mod:`~cpva_mbs.model.checks` -- the value checks the constructors and the reader share;
* :mod:`~cpva_mbs.model.reader` -- :class:`Section`, typed access to one TOML table;
* :mod:`~cpva_mbs.model.toml` -- the registries of rotor types and morphologies, the TOML writer;
* :mod:`~cpva_mbs.model.loader` -- :func:`load_model`, :func:`model_from_dict`, :func:`save_model`;
* :mod:`~cpva_mbs.model.paths` -- :func:`replace_path`, a model varied along a field path.
"""
from cpva_mbs.model.amplitudes import AmplitudeTable
from cpva_mbs.model.drive import Drive
from cpva_mbs.model.run_up import RunUp
from cpva_mbs.model.transient import TransientTorque
from cpva_mbs.model.spec import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.model.loader import load_model, model_from_dict, save_model
from cpva_mbs.model.paths import replace_path, replace_paths, split_path

__all__ = ["AmplitudeTable", "AnalysisSpec", "Drive", "Excitation", "Meta", "Model", "RunUp", "SimulationSpec",
           "TransientTorque", "load_model", "model_from_dict", "save_model", "replace_path", "replace_paths",
           "split_path"]
