"""Absorber morphologies behind one interface (:class:`AbsorberGroup`).

A morphology registers its class under the name used in model files' ``morphology`` field.
"""
from __future__ import annotations

from cpva_mbs.morphologies.base import AbsorberGroup, DesignSummary
from cpva_mbs.morphologies.point_mass import PointMassGroup
from cpva_mbs.morphologies.roller_slot import RollerSlotGroup
from cpva_mbs.morphologies.trapezoidal import TrapezoidalGroup

MORPHOLOGIES: dict[str, type[AbsorberGroup]] = {}


def register_morphology(cls: type[AbsorberGroup]) -> type[AbsorberGroup]:
    """Make ``cls`` available to model files under ``cls.morphology``."""
    MORPHOLOGIES[cls.morphology] = cls
    return cls


register_morphology(PointMassGroup)
register_morphology(TrapezoidalGroup)
register_morphology(RollerSlotGroup)

__all__ = ["AbsorberGroup", "DesignSummary", "PointMassGroup", "TrapezoidalGroup", "RollerSlotGroup", "MORPHOLOGIES", "register_morphology"]
