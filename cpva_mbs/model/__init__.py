"""Model description: dataclasses, TOML loading, validation."""
from cpva_mbs.model.loader import load_model, model_from_dict
from cpva_mbs.model.spec import AnalysisSpec, Excitation, Meta, Model, SimulationSpec

__all__ = ["AnalysisSpec", "Excitation", "Meta", "Model", "SimulationSpec", "load_model", "model_from_dict"]
