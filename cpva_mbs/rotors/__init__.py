"""Rotor types behind one interface (:class:`Rotor`).

The model file's names of the rotor types (``ROTORS``, ``register_rotor``) are in
:mod:`cpva_mbs.model.toml`, the one registry of the file format (this package sits below it).
"""
from __future__ import annotations

from cpva_mbs.rotors.base import BuildContext, Rotor, RotorMount
from cpva_mbs.rotors.dmf import ArcSpring, DMFRotor
from cpva_mbs.rotors.driveline import DrivelineRotor
from cpva_mbs.rotors.rigid import RigidRotor

__all__ = ["Rotor", "RotorMount", "BuildContext", "RigidRotor", "DMFRotor", "DrivelineRotor", "ArcSpring"]
