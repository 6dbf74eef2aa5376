"""Rotor types behind one interface (:class:`Rotor`).

The model file's names of the rotor types (``ROTORS``, ``register_rotor``) are in
:mod:`cpva_mbs.modelfile.registry`, the one registry of the file format (this package sits below it).
"""
from __future__ import annotations

from cpva_mbs.components.rotors.base import BuildContext, Rotor, RotorMount
from cpva_mbs.components.rotors.dmf import ArcSpring, DMFRotor
from cpva_mbs.components.rotors.driveline import DrivelineRotor
from cpva_mbs.components.rotors.rigid import RigidRotor

__all__ = ["Rotor", "RotorMount", "BuildContext", "RigidRotor", "DMFRotor", "DrivelineRotor", "ArcSpring"]
