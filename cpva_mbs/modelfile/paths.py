"""Vary a :class:`~cpva_mbs.model.Model` along a field path: what studies and sweeps do.

A path names a field the way a study file does (docs/model-files.md, "Study files"): tables
and fields joined by dots, list entries by ``.k`` or ``[k]`` (0-based), field names as the
model file spells them, units included::

    replace_path(model, "rotor.speed_rpm", 900.0)
    replace_path(model, "absorbers[0].mass", 2.0)             # "absorbers.0.mass" alike
    replace_path(model, "absorbers.1.angle_offset_deg", 45.0)
    replace_path(model, "rotor.inertias.6", 0.063)
    replace_path(model, "rotor.arc_spring.hysteresis_torque", [1.5, 7.5, 12.5, 35.0, 45.0])
    replace_path(model, "gravity.acceleration", 0.0)           # with and without gravity

The value is what the file would hold there (a number, a list, a string, or a whole table as
a dict). The table that holds the field is written as its model file table
(:meth:`~cpva_mbs.model.Model.to_dict`), changed, and read again by the model file reader, so
a file field that the object stores in another form means what it means in a file (degrees,
a ``tuning_order`` that sets a length, ``"rigid"`` in a driveline's ``shaft_stiffness``), the
checks and messages are the reader's, and the result is exactly the model read from
``model.to_dict()`` with that field of the file set to ``value``. The other tables stay the same
objects; the model is rebuilt with :func:`dataclasses.replace` and checked with
:meth:`Model.validate`.

Rules beyond a plain assignment:

* a field that gives a quantity another way replaces the other way: ``tuning_order`` on a
  group given by ``length`` (point mass) or ``link_length`` (trapezoid, roller slot), and the
  reverse;
* defaults were resolved when the model was built: changing ``roller_mass`` keeps the
  ``roller_inertia`` the model holds, even where a file left it to default to 1/2 m r^2;
* an attribute of a rotor or absorber object that its file table spells differently may be
  named as the object does: ``absorbers[0].angle_offset`` (rad), ``absorbers[0].geometry.mass``
  (set with :func:`dataclasses.replace`, checked by the constructors);
* a field of ``[drive]`` or ``[gravity]`` in a model without that table creates it with the
  other fields at their defaults: ``gravity.acceleration`` on a weightless model gives it a
  field of that magnitude straight down (``direction_deg`` = -90), ``gravity.direction_deg``
  one of standard gravity (9.80665 m/s^2) along that direction, so that a sweep of
  ``gravity.acceleration`` over 0 and 9.80665 runs a model without and with its weight (an
  ``acceleration`` of 0 is weightless; each pendulum is then simulated on its own
  coordinates, as with any ``[gravity]``). A whole ``gravity`` table is a dict or a
  :class:`~cpva_mbs.model.gravity.Gravity`.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

from cpva_mbs.core.errors import ModelError
from cpva_mbs.model import checks
from cpva_mbs.modelfile.loader import (
    read_absorber,
    read_analysis,
    read_drive,
    read_excitation,
    read_gravity,
    read_meta,
    read_rotor,
    read_run_up,
    read_simulation,
)
from cpva_mbs.model.drive import Drive
from cpva_mbs.model.gravity import Gravity
from cpva_mbs.model.reader import Section
from cpva_mbs.model.run_up import RunUp
from cpva_mbs.model.spec import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.components.morphologies.base import AbsorberGroup
from cpva_mbs.components.rotors.base import Rotor

ALTERNATIVES = (("length", "tuning_order"), ("link_length", "tuning_order"), ("vertex_radius", "tuning_order"),
                ("shape", "lambda"))
"""Pairs of fields that give one quantity two ways; setting one drops the other (a
roller_path's named ``shape`` or its ``lambda``)."""


def split_path(path: str) -> list[str | int]:
    """``"absorbers.0.mass"`` or ``"absorbers[0].mass"`` -> ``["absorbers", 0, "mass"]``.

    A path is names and entry numbers joined by dots; an entry number may instead follow its
    list in brackets (``absorbers[0]``, ``rotor.inertias[6]``, ``a[0][1]``).

    Raises
    ------
    ModelError
        For an empty path or component, a ``[`` without its entry number and ``]``, a ``]``
        without its ``[``, or a bracket that is not followed by a dot, a bracket or the end.
    """
    text = str(path)
    parts: list[str | int] = []

    def bad(reason: str) -> ModelError:
        return ModelError(f"bad field path {text!r}: {reason} (expected names and entry numbers joined by dots, "
                          "e.g. absorbers.0.mass or absorbers[0].mass)", field=text or None)

    i, n = 0, len(text)
    if n == 0:
        raise ModelError(f"empty component in field path {text!r}", field=None)
    while i < n:
        if text[i] == "[":
            close = text.find("]", i)
            inner = text[i + 1:close] if close >= 0 else ""
            if not parts:
                raise bad("'[' before any name")
            if close < 0 or not (inner.isascii() and inner.isdigit()):
                raise bad(f"'[' at character {i + 1} needs an entry number and a closing ']'")
            parts.append(int(inner))
            i = close + 1
        elif text[i] == "]":
            raise bad(f"']' at character {i + 1} without its '['")
        else:
            end = i
            while end < n and text[end] not in ".[]":
                end += 1
            token = text[i:end]
            if token == "":
                raise ModelError(f"empty component in field path {text!r}", field=text)
            parts.append(int(token) if token.isascii() and token.isdigit() else token)
            i = end
        if i < n and text[i] == ".":
            i += 1
            if i == n or text[i] in ".[":
                raise ModelError(f"empty component in field path {text!r}", field=text)
        elif i < n and text[i] == "]":
            raise bad(f"']' at character {i + 1} without its '['")
        elif i < n and text[i] != "[":  # pragma: no cover - a name runs to the next separator
            raise bad(f"unexpected {text[i]!r} at character {i + 1}")
    return parts


TABLES = ("absorbers", "analysis", "drive", "excitation", "gravity", "meta", "rotor", "run_up", "simulation")
"""The model's tables, the first component of every field path."""


def read_path(model: Model, path: str) -> Any:
    """The value ``model`` holds at the field path ``path`` (the object's attribute, e.g. the
    ``tuning_order`` a point-mass group's ``length`` gives, or a roller path's ``lambda``
    derived from its named ``shape``).

    A model without ``[drive]`` reads the defaults of one (:class:`~cpva_mbs.model.drive.Drive`),
    as :func:`replace_path` sets a field of a missing ``[drive]`` on them. A model without
    ``[gravity]`` is weightless and has no value there to read (its defaults, 9.80665 m/s^2,
    are not what it holds): reading a path into it is refused.

    Raises
    ------
    ModelError
        For a path of bad syntax (:func:`split_path`), an entry number beyond its list or a
        name the table does not have, naming what the model has there; a path into
        ``[gravity]`` or ``[run_up]`` of a model without it; ``field`` is ``path``.
    """
    parts = split_path(path)
    obj: Any = model
    where = ""
    for depth, token in enumerate(parts):
        if depth == 0 and token not in TABLES:
            raise ModelError(f"no such table in the model (it has: {', '.join(TABLES)})", field=str(path))
        if isinstance(token, int):
            if not isinstance(obj, (tuple, list)):
                raise ModelError(f"{where} is not a list: expected a field name after it, got entry number {token}",
                                 field=str(path))
            if token >= len(obj):
                have = (f"{len(obj)} entries (0 to {len(obj) - 1})" if len(obj) > 1
                        else ("1 entry (entry 0)" if obj else "no entries"))
                raise ModelError(f"no entry {token}: {where} has {have}", field=str(path))
            obj = obj[token]
        else:
            if depth == 0 and token == "drive" and model.drive is None:
                obj = Drive()  # the defaults replace_path starts from
            elif depth == 0 and token == "run_up" and model.run_up is None:
                raise ModelError("the model has no [run_up]", field=str(path))
            elif depth == 0 and token == "gravity" and model.gravity is None:
                raise ModelError("the model has no [gravity] (it is weightless): no value to read there",
                                 field=str(path))
            else:
                derived = f"{token}_value"  # a file field the object holds derived (a roller path's lambda_value)
                if getattr(obj, token, None) is None and hasattr(obj, derived):
                    obj = getattr(obj, derived)
                elif token.startswith("_") or not hasattr(obj, token) or callable(getattr(obj, token)):
                    raise ModelError(f"no field {token!r} in {where or 'the model'} (it has: {_field_names(obj)})",
                                     field=str(path))
                else:
                    obj = getattr(obj, token)
        where = _join(where, [token])
    return obj


def _field_names(obj: Any) -> str:
    """The field names of a model object, as its file table spells them where it has one."""
    names: set[str] = set()
    try:
        names.update(obj.to_dict())
    except Exception:  # an object without a file table
        pass
    if dataclasses.is_dataclass(obj):
        names.update(f.name for f in dataclasses.fields(obj) if f.init and not f.name.startswith("_"))
    return ", ".join(sorted(names)) or "no fields"


def _replaced(model: Model, path: str, value: Any) -> Model:
    """``model`` with the field at ``path`` set to ``value`` (see the module docstring).

    Parameters
    ----------
    model : Model
    path : str
        Dotted field path as in a study file (``"rotor.speed_rpm"``, ``"absorbers[0].mass"``).
    value
        The field's new value as a model file gives it; a dict for a whole table, or a model
        object (``Rotor``, ``AbsorberGroup``, ``Excitation``, ...) for a whole table.

    Returns
    -------
    Model
        A new model (``model`` is unchanged), its tables' relations not yet checked:
        :func:`replace_path` and :func:`replace_paths` validate it.

    Raises
    ------
    ModelError
        For a path that names no field of the model, or a value the model file reader (or a
        constructor, or :meth:`Model.validate`) refuses; ``field`` is the dotted path.
    """
    parts = split_path(path)
    head, rest = parts[0], parts[1:]
    if head == "rotor":
        changes = {"rotor": _table(model.rotor, "rotor", rest, value, read_rotor, Rotor)}
    elif head == "absorbers":
        changes = {"absorbers": _absorbers(model.absorbers, rest, value)}
    elif head == "excitation":
        changes = {"excitation": _table(model.excitation, head, rest, value, read_excitation, Excitation)}
    elif head == "simulation":
        changes = {"simulation": _table(model.simulation, head, rest, value, read_simulation, SimulationSpec)}
    elif head == "analysis":
        def reader(sec: Section) -> AnalysisSpec:
            # the relations to the other tables (steady window and phases within the run) are
            # Model.validate()'s, checked once all changes are made
            return read_analysis(sec, model.rotor, math.inf)

        changes = {"analysis": _table(model.analysis, head, rest, value, reader, AnalysisSpec)}
    elif head == "meta":
        changes = {"meta": _table(model.meta, head, rest, value, read_meta, Meta)}
    elif head == "drive":  # a model without one gets the defaults with this field set
        changes = {"drive": _table(model.drive if model.drive is not None else Drive(), head, rest, value,
                                   read_drive, Drive)}
    elif head == "gravity":  # likewise: a weightless model gets the defaults with this field set
        changes = {"gravity": _table(model.gravity if model.gravity is not None else Gravity(), head, rest, value,
                                     read_gravity, Gravity)}
    elif head == "run_up":  # no defaults to start from: a model without one takes a whole table
        if model.run_up is None and rest:
            raise ModelError("the model has no [run_up]: set the whole table (start_rpm, end_rpm, duration, hold)",
                             field=str(path))
        changes = {"run_up": _table(model.run_up, head, rest, value, read_run_up, RunUp)}
    else:
        raise ModelError(f"no such table in the model (it has: {', '.join(TABLES)})", field=str(head))
    return dataclasses.replace(model, **changes)


def replace_path(model: Model, path: str, value: Any) -> Model:
    """``model`` with the field at ``path`` set to ``value``, validated (see :func:`_replaced`)."""
    return _replaced(model, path, value).validate()


def replace_paths(model: Model, changes: dict[str, Any], *, validate: bool = True) -> Model:
    """``model`` with every ``path: value`` of ``changes`` set, as if the model file said them
    all at once: each value is checked as it is set, the relations between the tables
    (:meth:`Model.validate`) once at the end (``validate=False`` leaves that to the caller),
    so the order of the changes does not matter."""
    for path, value in changes.items():
        model = _replaced(model, path, value)
    return model.validate() if validate else model


def _absorbers(groups: tuple[AbsorberGroup, ...], rest: list, value: Any) -> tuple[AbsorberGroup, ...]:
    if not rest:  # the whole list
        if not isinstance(value, (list, tuple)):
            raise ModelError(f"expected a list of absorber tables, got {value!r}", field="absorbers")
        return tuple(_whole(v, f"absorbers[{i}]", read_absorber, AbsorberGroup) for i, v in enumerate(value))
    index = rest[0]
    if not isinstance(index, int):
        raise ModelError(f"expected an entry number after 'absorbers', got {index!r}", field=f"absorbers.{index}")
    if index >= len(groups):
        raise ModelError(f"no entry {index} (the model has {len(groups)})", field=f"absorbers.{index}")
    new = _table(groups[index], f"absorbers[{index}]", rest[1:], value, read_absorber, AbsorberGroup)
    return groups[:index] + (new,) + groups[index + 1:]


def _table(obj: Any, where: str, rest: list, value: Any, reader: Callable[[Section], Any], kind: type) -> Any:
    """``obj`` (the object of the table at ``where``) with the field at ``rest`` set."""
    if not rest:
        return _whole(value, where, reader, kind)
    first = rest[0]
    data = obj.to_dict()
    if _attribute_route(obj, data, first, value):
        return _set_attribute(obj, where, rest, value)
    _set_in(data, where, rest, value)
    return reader(Section(data, where, None))


def _whole(value: Any, where: str, reader: Callable[[Section], Any], kind: type) -> Any:
    """A whole table: an object of the right kind, or a dict read as a model file table."""
    if isinstance(value, kind):
        return value
    if isinstance(value, dict):
        return reader(Section(value, where, None))
    raise ModelError(f"expected a table (dict) or a {kind.__name__}, got {value!r} ({type(value).__name__})",
                     field=where)


def _attribute_route(obj: Any, data: dict, first: str | int, value: Any) -> bool:
    """True when ``first`` names an attribute of a rotor or absorber object that its file
    table does not hold under that name (``angle_offset``, ``geometry``)."""
    if not isinstance(obj, (Rotor, AbsorberGroup)) or not isinstance(first, str) or first in data:
        return False
    if isinstance(value, dict) or first in getattr(obj, "DERIVING_FIELDS", ()):
        return False
    if any(first in pair and any(other in data for other in pair if other != first) for pair in ALTERNATIVES):
        return False  # a file field given instead of its alternative (shape for lambda): the table's route drops it
    return any(f.name == first and f.init for f in dataclasses.fields(obj))


def _set_in(data: dict, where: str, rest: list, value: Any) -> None:
    """Set ``rest`` in the table ``data`` in place (the tables on the way must exist; the last
    key may be new, then the reader checks it like any field)."""
    node: Any = data
    for depth, key in enumerate(rest[:-1]):
        here = _join(where, rest[: depth + 1])
        if isinstance(key, int):
            if not isinstance(node, list) or key >= len(node):
                size = len(node) if isinstance(node, list) else 0
                raise ModelError(f"no entry {key} (the model file has {size})", field=here)
        elif not isinstance(node, dict) or key not in node:
            have = ", ".join(sorted(node)) if isinstance(node, dict) else "none"
            raise ModelError(f"no such table in the model file (it has: {have})", field=here)
        node = node[key]
    last = rest[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            size = len(node) if isinstance(node, list) else 0
            raise ModelError(f"no entry {last} (the model file has {size})", field=_join(where, rest))
        node[last] = value
        return
    if not isinstance(node, dict):
        raise ModelError("the parent is not a table", field=_join(where, rest))
    if len(rest) == 1:
        for pair in ALTERNATIVES:
            if last in pair:
                for other in pair:
                    if other != last:
                        node.pop(other, None)
    node[last] = value


def _set_attribute(obj: Any, where: str, rest: list, value: Any) -> Any:
    """``obj`` with the attribute path ``rest`` set, by :func:`dataclasses.replace` on the way
    up (every constructor checks again)."""
    first, tail = rest[0], rest[1:]
    try:
        if isinstance(first, int):
            if not isinstance(obj, tuple) or first >= len(obj):
                raise ModelError(f"no entry {first}", field=_join(where, [first]))
            item = _set_attribute(obj[first], _join(where, [first]), tail, value) if tail else value
            return obj[:first] + (item,) + obj[first + 1:]
        if not dataclasses.is_dataclass(obj) or not any(f.name == first and f.init for f in dataclasses.fields(obj)):
            raise ModelError(f"no such field of {type(obj).__name__}", field=_join(where, [first]))
        inner = _set_attribute(getattr(obj, first), _join(where, [first]), tail, value) if tail else value
        return dataclasses.replace(obj, **{first: inner})
    except ModelError as exc:
        if exc.field is not None and exc.field.startswith(where) and where:
            raise
        raise checks.within(exc, where) from None


def _join(where: str, parts: list) -> str:
    out = where
    for p in parts:
        out = f"{out}[{p}]" if isinstance(p, int) else (f"{out}.{p}" if out else str(p))
    return out
