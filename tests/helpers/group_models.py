"""Models whose absorber groups are shipped groups of given morphologies, in a given order: what
a synthetic result's ``Result.model`` needs so that its labels (``"roller_slot[0]"``,
``"point_mass[1].0"``) are its model's groups and pendula."""
from __future__ import annotations

import dataclasses
from functools import lru_cache
from pathlib import Path

import cpva_mbs as cm

MODELS = Path(__file__).resolve().parents[2] / "models"

SHIPPED = {
    "point_mass": MODELS / "cirelli_morphologies" / "pm_order1.toml",
    "trapezoidal": MODELS / "cirelli_morphologies" / "t_conv_order1.toml",
    "roller_slot": MODELS / "cirelli_morphologies" / "cs_conv_order1.toml",
    "roller_path": MODELS / "robust_design" / "rp_circle_order1.toml",
}
"""A shipped model file per morphology; its first group is the one used."""


@lru_cache(maxsize=None)
def shipped_group(morphology: str):
    """The first absorber group of the shipped model of ``morphology``."""
    return cm.load_model(SHIPPED[morphology]).absorbers[0]


def group_model(*groups, orders=(1.0,), ramp_time=0.0, speed_rpm=875.0) -> cm.Model:
    """A rigid-rotor model (0.06 kg m^2 at ``speed_rpm``) whose group ``g`` is ``groups[g]``:
    a morphology name (its shipped group), a ``(morphology, count)`` pair (that group with
    ``count`` pendula) or an :class:`AbsorberGroup`; excitation ``orders`` (amplitude 1 each)
    ramped over ``ramp_time`` s."""
    absorbers = []
    for group in groups:
        if isinstance(group, str):
            group = shipped_group(group)
        elif isinstance(group, tuple):
            group = dataclasses.replace(shipped_group(group[0]), count=group[1])
        absorbers.append(group)
    excitation = cm.Excitation(tuple(orders), (1.0,) * len(orders), (), ramp_time)
    return cm.Model(cm.RigidRotor(0.06, speed_rpm), excitation, tuple(absorbers))
