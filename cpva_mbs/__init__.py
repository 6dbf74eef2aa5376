"""cpva_mbs: multibody simulation of centrifugal pendulum vibration absorbers (CPVAs).

Typical use::

    import cpva_mbs as cm
    model = cm.load_model("models/cirelli_morphologies/pm_order1.toml")
    run = cm.simulate(model)
    base = cm.simulate_baseline(model)
    att = cm.attenuation(run, base)
    print(att.percent); att.plot()
"""
__version__ = "0.1.0"

from cpva_mbs.errors import CpvaError, LimitError, ModelError, SimulationError, SimulationInterrupted  # noqa: E402
from cpva_mbs.model import Model, load_model, model_from_dict  # noqa: E402
from cpva_mbs.results import Result, load_result  # noqa: E402
from cpva_mbs.simulate import default_step, simulate, simulate_baseline  # noqa: E402
from cpva_mbs.analysis import attenuation, spectrum  # noqa: E402
from cpva_mbs.studies import load_study, run_study, write_report  # noqa: E402

__all__ = [
    "CpvaError",
    "ModelError",
    "SimulationError",
    "LimitError",
    "SimulationInterrupted",
    "Model",
    "load_model",
    "model_from_dict",
    "Result",
    "load_result",
    "simulate",
    "simulate_baseline",
    "attenuation",
    "spectrum",
    "default_step",
    "load_study",
    "run_study",
    "write_report",
]
