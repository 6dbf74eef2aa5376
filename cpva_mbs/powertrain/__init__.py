"""Engine start-up excitation: pure kernels for cylinder pressure, gas and reciprocating
torque (:mod:`.engine_torque`), the starter motor (:mod:`.starter`) and the idle governor
(:mod:`.governor`). Every kernel is written against a math backend ``xm``
(:mod:`cpva_mbs.core.xmath`) so it runs on NumPy arrays, plain floats or inside Exudyn.
"""
from cpva_mbs.powertrain.engine_torque import CrankGeometry, Engine, reciprocating_torque_eq4
from cpva_mbs.powertrain.governor import IdleGovernor
from cpva_mbs.powertrain.starter import Starter

__all__ = ["CrankGeometry", "Engine", "IdleGovernor", "Starter", "reciprocating_torque_eq4"]
