"""The model file format's two registries and its writer.

* :data:`ROTORS` maps ``[rotor] type`` and :data:`MORPHOLOGIES` maps ``[[absorbers]]
  morphology`` to the classes that read those tables (``from_section``) and write them
  (``to_dict``); a plug-in joins with :func:`register_rotor` / :func:`register_morphology`,
  and an installed one through the ``cpva_mbs.plugins`` entry points (:func:`load_plugins`).
* :func:`dumps` writes the content of a model file (:meth:`cpva_mbs.model.Model.to_dict`) as
  TOML text with :mod:`tomli_w`, exactly: every float in its shortest form that reads back to
  the same float.

Reading is :mod:`cpva_mbs.modelfile.loader` (``load_model``, ``model_from_dict``, ``save_model``).
"""
from __future__ import annotations

from typing import Any, TypeVar

import tomli_w

from cpva_mbs.core.errors import CpvaError
from cpva_mbs.core.options import ROTOR_CLASSES
from cpva_mbs.components.morphologies.base import AbsorberGroup
from cpva_mbs.components.morphologies.point_mass import PointMassGroup
from cpva_mbs.components.morphologies.roller_path import RollerPathGroup
from cpva_mbs.components.morphologies.roller_slot import RollerSlotGroup
from cpva_mbs.components.morphologies.trapezoidal import TrapezoidalGroup
from cpva_mbs.components.rotors.base import Rotor
from cpva_mbs.components.rotors.dmf import DMFRotor
from cpva_mbs.components.rotors.driveline import DrivelineRotor
from cpva_mbs.components.rotors.rigid import RigidRotor

_G = TypeVar("_G", bound=type[AbsorberGroup])
_R = TypeVar("_R", bound=type[Rotor])

MORPHOLOGIES: dict[str, type[AbsorberGroup]] = {}
"""``morphology`` name -> absorber group class."""
ROTORS: dict[str, type[Rotor]] = ROTOR_CLASSES
"""``[rotor] type`` name -> rotor class (the dict :data:`cpva_mbs.core.options.ROTOR_CLASSES`, which
the layers below this registry read)."""


def register_morphology(cls: _G) -> _G:
    """Make ``cls`` available to model files under ``morphology = cls.morphology``."""
    MORPHOLOGIES[cls.morphology] = cls
    return cls


def register_rotor(cls: _R) -> _R:
    """Make ``cls`` available to model files under ``[rotor] type = cls.type``."""
    ROTORS[cls.type] = cls
    return cls


for _cls in (PointMassGroup, TrapezoidalGroup, RollerSlotGroup, RollerPathGroup):
    register_morphology(_cls)
for _cls in (RigidRotor, DMFRotor, DrivelineRotor):
    register_rotor(_cls)

PLUGIN_GROUP = "cpva_mbs.plugins"
"""Entry-point group of installed plug-ins: each entry names a module that registers its
morphologies or rotor types when imported (in the plug-in's ``pyproject.toml``:
``[project.entry-points."cpva_mbs.plugins"] my_absorber = "my_package.my_absorber"``)."""


def load_plugins() -> list[str]:
    """Import the module of every :data:`PLUGIN_GROUP` entry point of the installed
    distributions (each registers its classes on import), in the order of their names; returns
    those names. The command line calls it before it reads a model file; a script registers
    its own classes directly.

    Raises
    ------
    CpvaError
        Naming the entry point whose module fails to import, and why.
    """
    from importlib.metadata import entry_points

    loaded = []
    for entry in sorted(entry_points(group=PLUGIN_GROUP), key=lambda e: e.name):
        try:
            entry.load()
        except Exception as exc:  # any failure of a third-party import is reported the same way
            raise CpvaError(f"plug-in {entry.name!r} ({entry.value}, entry points {PLUGIN_GROUP!r}) failed to load: "
                            f"{type(exc).__name__}: {exc}") from exc
        loaded.append(entry.name)
    return loaded


# -- writing -----------------------------------------------------------------------------------
def dumps(data: dict[str, Any], *, header: str | None = None) -> str:
    """TOML text of ``data`` (str, bool, int, float, lists of those, nested dicts, lists of
    dicts as arrays of tables), written by :func:`tomli_w.dumps`; None values are left out (TOML
    has no null: absent = default).

    ``header`` is written first as comment lines. ``tomllib.loads(dumps(d))`` equals ``d``
    without its None values, float for float.

    Raises
    ------
    TypeError
        For a value TOML cannot hold (None inside a list, a non-string key, an object).
    """
    comments = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines()) + "\n" if header else ""
    return (comments + tomli_w.dumps(_without_none(data))).strip("\n") + "\n"


def _without_none(value: Any) -> Any:
    """``value`` with every None value of its tables left out, recursively (a None in a list
    stays, for :func:`tomli_w.dumps` to refuse)."""
    if isinstance(value, dict):
        return {key: _without_none(v) for key, v in value.items() if v is not None}
    if isinstance(value, (list, tuple)):
        return [_without_none(v) for v in value]
    return value
