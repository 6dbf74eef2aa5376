"""Model files (TOML): the registry of rotor types and morphologies, reading
(:func:`load_model`, :func:`model_from_dict`), writing (:func:`save_model`, :func:`dumps`) and
field paths (:func:`replace_path`)."""
from cpva_mbs.modelfile.registry import MORPHOLOGIES, ROTORS, register_morphology, register_rotor
from cpva_mbs.modelfile.loader import load_model, model_from_dict, save_model
from cpva_mbs.modelfile.paths import replace_path, replace_paths, split_path

__all__ = ["MORPHOLOGIES", "ROTORS", "register_morphology", "register_rotor", "load_model", "model_from_dict",
           "save_model", "replace_path", "replace_paths", "split_path"]
