"""A plug-in module as an installed distribution would ship it: importing it registers a
morphology (a point mass under the name ``toy_entry``). tests/unit/modelfile/test_plugins.py
names it in a fake ``cpva_mbs.plugins`` entry point."""
from __future__ import annotations

from typing import ClassVar

from cpva_mbs.components.morphologies.point_mass import PointMassGroup
from cpva_mbs.modelfile.registry import register_morphology


@register_morphology
class ToyEntryGroup(PointMassGroup):
    """A point-mass group under another name and legend name."""

    morphology: ClassVar[str] = "toy_entry"
    short_name: ClassVar[str | None] = "TOY"
