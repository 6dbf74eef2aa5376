"""cpva_mbs: multibody simulation of centrifugal pendulum vibration absorbers (CPVAs).

Typical use::

    import cpva_mbs as cm
    model = cm.Model(cm.RigidRotor(inertia=0.06, speed_rpm=875.0),
                     cm.Excitation(orders=(1.0,), amplitudes=(5.698,)),
                     (cm.PointMassGroup(count=2, mass=1.435, pivot_radius=0.03621, length=0.03621),))
    model = cm.load_model("models/cirelli_morphologies/pm_order1.toml")   # or from a file
    run = cm.simulate(model)
    base = cm.simulate_baseline(model)
    att = cm.attenuation(run, base)
    print(att.percent); att.plot()

The package logs to ``logging.getLogger("cpva_mbs")`` (its modules to its children), with a
:class:`logging.NullHandler` only: an application shows the records by configuring logging
(``logging.basicConfig(level=logging.INFO)``), the command line by ``-v``.
"""
import logging as _logging

_logging.getLogger(__name__).addHandler(_logging.NullHandler())

from cpva_mbs.core.version import __version__  # noqa: E402,F401

from cpva_mbs.core import errors  # noqa: E402,F401  (cm.errors.ModelError)
from cpva_mbs.core.errors import CpvaError, LimitError, ModelError, SimulationError, SimulationInterrupted  # noqa: E402
from cpva_mbs.model import (  # noqa: E402
    AmplitudeTable,
    AnalysisSpec,
    Drive,
    Excitation,
    Gravity,
    Meta,
    Model,
    RunUp,
    SimulationSpec,
    TransientTorque,
)
from cpva_mbs.modelfile import load_model, model_from_dict, replace_path, save_model  # noqa: E402
from cpva_mbs.components.morphologies import PointMassGroup, RollerPathGroup, RollerSlotGroup, TrapezoidalGroup  # noqa: E402
from cpva_mbs.components.rotors import ArcSpring, DMFRotor, DrivelineRotor, RigidRotor  # noqa: E402
from cpva_mbs.run.results import Result, load_result  # noqa: E402
from cpva_mbs.run.simulate import default_step, simulate, simulate_baseline  # noqa: E402
from cpva_mbs.analysis import (  # noqa: E402
    OperatingMap,
    attenuation,
    run_up_events,
    run_up_order_map,
    run_up_orders,
    spectrum,
)
from cpva_mbs.workflows.studies import load_study, run_study, write_report  # noqa: E402

__all__ = [
    "CpvaError",
    "ModelError",
    "SimulationError",
    "LimitError",
    "SimulationInterrupted",
    "Model",
    "Excitation",
    "AmplitudeTable",
    "TransientTorque",
    "SimulationSpec",
    "AnalysisSpec",
    "RunUp",
    "Drive",
    "Gravity",
    "Meta",
    "RigidRotor",
    "DMFRotor",
    "ArcSpring",
    "DrivelineRotor",
    "PointMassGroup",
    "TrapezoidalGroup",
    "RollerSlotGroup",
    "RollerPathGroup",
    "load_model",
    "model_from_dict",
    "save_model",
    "replace_path",
    "Result",
    "load_result",
    "simulate",
    "simulate_baseline",
    "attenuation",
    "run_up_orders",
    "run_up_order_map",
    "run_up_events",
    "OperatingMap",
    "spectrum",
    "default_step",
    "load_study",
    "run_study",
    "write_report",
]
