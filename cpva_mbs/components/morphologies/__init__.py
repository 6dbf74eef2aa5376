"""Absorber morphologies behind one interface (:class:`AbsorberGroup`).

The model file's names of the morphologies (``MORPHOLOGIES``, ``register_morphology``) are in
:mod:`cpva_mbs.modelfile.registry`, the one registry of the file format (this package sits below it).
"""
from __future__ import annotations

from cpva_mbs.components.morphologies.base import AbsorberGroup, DesignSummary
from cpva_mbs.components.morphologies.point_mass import PointMassGroup
from cpva_mbs.components.morphologies.roller_path import RollerPathGroup
from cpva_mbs.components.morphologies.roller_slot import RollerSlotGroup
from cpva_mbs.components.morphologies.trapezoidal import TrapezoidalGroup

__all__ = ["AbsorberGroup", "DesignSummary", "PointMassGroup", "TrapezoidalGroup", "RollerSlotGroup", "RollerPathGroup"]
