"""The names a model's absorber groups and pendula are built and stored under.

A group's label is ``"<morphology>[<g>]"`` (``g``: its index in ``Model.absorbers``), a
pendulum's ``"<group label>.<k>"`` (``k``: 0-based in its group): the name of its swing
channel and link, and the prefix of its other signals (a roller's ``"<pendulum label>.A"``).
:func:`group_label` and :func:`pendulum_label` are the one place these names are made;
:func:`groups`, :func:`pendula` and :func:`group_index` look a name up in the model it came
from, so nothing reads a group or a pendulum back out of a name.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only: the plug-in packages build on this layer, not the reverse
    from cpva_mbs.components.morphologies.base import AbsorberGroup
    from cpva_mbs.model.spec import Model

__all__ = ["Group", "Pendulum", "group_index", "group_label", "group_labels", "groups", "pendula", "pendulum_label"]


def group_label(morphology: str, g: int) -> str:
    """The label of absorber group ``g`` (0-based) of morphology ``morphology``:
    ``"roller_slot[0]"``."""
    return f"{morphology}[{int(g)}]"


def pendulum_label(group: str, k: int) -> str:
    """The label of pendulum ``k`` (0-based) of the group labelled ``group``:
    ``"roller_slot[0].1"``."""
    return f"{group}.{int(k)}"


@dataclass(frozen=True)
class Group:
    """One absorber group of a model, under its label.

    Attributes
    ----------
    label : str
        ``"<morphology>[<index>]"`` (:func:`group_label`).
    index : int
        Its index in ``Model.absorbers`` (0-based).
    absorber : AbsorberGroup
        The group.
    """

    label: str
    index: int
    absorber: AbsorberGroup


@dataclass(frozen=True)
class Pendulum:
    """One pendulum of a model, under its label.

    Attributes
    ----------
    label : str
        ``"<morphology>[<group>].<index>"`` (:func:`pendulum_label`).
    group : int
        Its group's index in ``Model.absorbers`` (0-based).
    index : int
        Its index in the group (0-based).
    absorber : AbsorberGroup
        Its group.
    group_label : str
        Its group's label (:func:`group_label`).
    """

    label: str
    group: int
    index: int
    absorber: AbsorberGroup
    group_label: str


def group_labels(model: Model) -> list[str]:
    """The label of every absorber group of ``model``, in model order."""
    return [group_label(group.morphology, g) for g, group in enumerate(model.absorbers)]


def groups(model: Model) -> dict[str, Group]:
    """Every absorber group of ``model`` by label, in model order."""
    return {label: Group(label, g, group) for g, (group, label) in enumerate(zip(model.absorbers, group_labels(model)))}


def pendula(model: Model) -> dict[str, Pendulum]:
    """Every pendulum of every group of ``model`` (``count`` per group), by label, in model
    order. A group that simulates one representative stores the swing of its pendulum 0 only;
    its other pendula are listed all the same."""
    out: dict[str, Pendulum] = {}
    for g, (group, label) in enumerate(zip(model.absorbers, group_labels(model))):
        for k in range(group.count):
            name = pendulum_label(label, k)
            out[name] = Pendulum(name, g, k, group, label)
    return out


def group_index(model: Model, name: str) -> int | None:
    """The index of the group of ``model`` that ``name`` belongs to: its label, or a name it
    prefixes (a pendulum's ``"roller_slot[0].1"``, a roller's signal
    ``"roller_slot[0].1.A.normal_force"``); None for any other name."""
    text = str(name)
    for g, label in enumerate(group_labels(model)):
        if text == label or text.startswith(label + "."):
            return g
    return None
