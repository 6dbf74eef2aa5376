"""Rotor types behind one interface (:class:`Rotor`)."""
from cpva_mbs.rotors.base import Rotor, RotorMount
from cpva_mbs.rotors.dmf import ArcSpring, DMFRotor
from cpva_mbs.rotors.driveline import DrivelineRotor
from cpva_mbs.rotors.rigid import RigidRotor

ROTORS: dict[str, type[Rotor]] = {"rigid": RigidRotor, "dmf": DMFRotor, "driveline": DrivelineRotor}


def register_rotor(cls: type[Rotor]) -> type[Rotor]:
    """Make ``cls`` available to model files under ``[rotor] type = cls.type``."""
    ROTORS[cls.type] = cls
    return cls


__all__ = ["Rotor", "RotorMount", "RigidRotor", "DMFRotor", "DrivelineRotor", "ArcSpring", "ROTORS", "register_rotor"]
