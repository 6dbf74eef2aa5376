"""Study files: many cases (model files and/or a parameter sweep) run and reported together.

A study file (TOML, docs/model-files.md "Study files") has a ``[study]`` table, any number of
``[[cases]]`` (one model file each) and optionally one ``[sweep]`` over fields of a model
file. Every case becomes a :class:`StudyCase` holding the *content* of its model (the parsed
TOML with the study's overrides applied), so a case can be hashed, sent to a worker process
or a Dask cluster and validated there without reading files.
"""
from __future__ import annotations

import copy
import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cpva_mbs.errors import ModelError
from cpva_mbs.model.loader import model_from_dict
from cpva_mbs.model.reader import Section
from cpva_mbs.model.spec import Model

_SLUG = re.compile(r"[^A-Za-z0-9_.-]+")


def slug(text: str) -> str:
    """A file-name-safe form of ``text``: every run of characters other than letters, digits,
    ``_``, ``.`` and ``-`` becomes ``_``, and leading or trailing ``_`` and ``.`` are dropped,
    so the result is one plain path component (never ``.``, ``..`` or a hidden file)."""
    return _SLUG.sub("_", text).strip("_.") or "case"


def check_name(name: str, *, source: str | None = None, field: str | None = None, what: str = "name") -> str:
    """``name`` if it can name files inside an output folder, else a :class:`ModelError`.

    A name is turned into one path component by :func:`slug`; a name that reads as a path
    (a ``/`` or ``\\``, or ``.``/``..``) is refused rather than silently renamed, so the
    files never land outside the output root."""
    if not name.strip():
        raise ModelError(f"expected a non-empty {what}", source=source, field=field)
    if "/" in name or "\\" in name or "\0" in name or name.strip() in (".", ".."):
        raise ModelError(f"expected a {what}, not a path (no '/', '\\', '.' or '..'), got {name!r}"
                         + ("; choose the output folder with --out" if what == "study name" else ""),
                         source=source, field=field)
    return name


def check_case_names(cases: list["StudyCase"], *, source: str | None = None) -> None:
    """Refuse duplicate case names and names whose files would collide.

    Two cases collide when :func:`slug` maps their names to the same file stem (``"a b"`` and
    ``"a_b"`` both write ``cases/a_b.json``), compared without case so that a
    case-insensitive file system (macOS, Windows) cannot merge them either.

    Raises
    ------
    ModelError
        Naming both cases and the file they would share.
    """
    by_name: dict[str, int] = {}
    by_stem: dict[str, int] = {}
    for i, case in enumerate(cases):
        field_name = f"cases[{i}].name"
        check_name(case.name, source=source, field=field_name, what="case name")
        if case.name in by_name:
            raise ModelError(f"duplicate case name {case.name!r} (also case {by_name[case.name]}); give each a "
                             "unique 'name'", source=source, field=field_name)
        stem = slug(case.name)
        other = by_stem.get(stem.casefold())
        if other is not None:
            shared = slug(cases[other].name)
            raise ModelError(f"case names {cases[other].name!r} (case {other}) and {case.name!r} (case {i}) would "
                             f"share the files cases/{shared}.json and cases/{shared}_curves.npz; give names that "
                             "differ in letters, digits, '.', '-' or '_' (not only in case or in other characters)",
                             source=source, field=field_name)
        by_name[case.name] = i
        by_stem[stem.casefold()] = i


@dataclass(frozen=True)
class PaperValue:
    """A value the source paper reports for a case, for the report's comparison.

    Attributes
    ----------
    percent : float or None
        The paper's %Att, %.
    note : str or None
        Why our value may differ (window, band, parameters the paper does not give).
    values : dict
        Other named values the paper gives (e.g. a start-up's ``a_A1max``), in the units of
        the case summary's same-named values.
    """

    percent: float | None = None
    note: str | None = None
    values: dict = field(default_factory=dict)


@dataclass(frozen=True)
class StudyCase:
    """One case of a study.

    Attributes
    ----------
    name : str
        Unique within the study; also the stem of the case's files.
    data : dict
        The model file's content with the study's overrides and sweep values applied.
    source : str
        The model file (for messages), with the overrides named.
    label : str
        Short legend label (e.g. ``"PM"``).
    figures : tuple of str
        Comparison figures this case appears in (e.g. ``"Fig. 13: order 1, convergent"``).
    paper : PaperValue
    values : dict
        Swept field -> value for sweep cases (empty otherwise).
    """

    name: str
    data: dict
    source: str
    label: str = ""
    figures: tuple[str, ...] = ()
    paper: PaperValue = PaperValue()
    values: dict = field(default_factory=dict)

    def model(self) -> Model:
        """The validated :class:`Model` (raises :class:`ModelError` naming the file and field)."""
        return model_from_dict(copy.deepcopy(self.data), source=self.source)


@dataclass(frozen=True)
class Study:
    """A named set of cases.

    Attributes
    ----------
    name : str
    title : str
    source : str or None
        Citation of the study the cases reproduce.
    description : str or None
    cases : list of StudyCase
    swept_fields : tuple of str
        The sweep's fields (dotted paths), empty without a sweep.
    path : str or None
        The study file.
    analysis : str
        What each case computes (:data:`cpva_mbs.studies.analyses.ANALYSES`):
        ``"attenuation"`` (default) or ``"startup"``.
    options : dict
        ``[study.options]``, read by the analysis (e.g. a start-up's fixed ``phases``).
    """

    name: str
    title: str
    cases: list[StudyCase]
    source: str | None = None
    description: str | None = None
    swept_fields: tuple[str, ...] = ()
    path: str | None = None
    analysis: str = "attenuation"
    options: dict = field(default_factory=dict)

    def models(self) -> list[Model]:
        """Every case's model, validated (the first invalid case raises)."""
        return [case.model() for case in self.cases]


# -- field paths -----------------------------------------------------------------------------
def _split_path(path: str) -> list[str | int]:
    """``"absorbers.0.mass"`` or ``"absorbers[0].mass"`` -> ``["absorbers", 0, "mass"]``."""
    parts: list[str | int] = []
    for token in path.replace("[", ".").replace("]", "").split("."):
        if token == "":
            raise ValueError(f"empty component in field path {path!r}")
        parts.append(int(token) if token.isdigit() else token)
    return parts


def set_field(data: dict, path: str, value: Any) -> None:
    """Set the field at dotted ``path`` of a parsed model file in place.

    The tables on the way must exist (a misspelt table is an error); the last key may be new,
    then the model loader validates it like any other field.

    Raises
    ------
    KeyError
        With a message naming the missing component.
    """
    parts = _split_path(path)
    node: Any = data
    for depth, key in enumerate(parts[:-1]):
        where = ".".join(str(p) for p in parts[: depth + 1])
        if isinstance(key, int):
            if not isinstance(node, list) or key >= len(node):
                size = len(node) if isinstance(node, list) else 0
                raise KeyError(f"{where}: no entry {key} (the model file has {size})")
        elif not isinstance(node, dict) or key not in node:
            have = ", ".join(sorted(node)) if isinstance(node, dict) else "none"
            raise KeyError(f"{where}: no such table in the model file (it has: {have})")
        node = node[key]
    last = parts[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise KeyError(f"{path}: no entry {last}")
        node[last] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise KeyError(f"{path}: the parent is not a table")


# -- loading ---------------------------------------------------------------------------------
def _read_model_file(path: Path, study_source: str, field_name: str) -> dict:
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise ModelError(f"model file {str(path)!r} not found", source=study_source, field=field_name) from None
    except IsADirectoryError:
        raise ModelError(f"{str(path)!r} is a folder, not a model file", source=study_source, field=field_name) from None
    except OSError as exc:
        raise ModelError(f"cannot read the model file {str(path)!r} ({exc.strerror})", source=study_source,
                         field=field_name) from None
    try:
        return tomllib.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ModelError(f"TOML syntax error: {exc}", source=str(path)) from None


def _apply(data: dict, changes: dict, study_source: str, field_name: str) -> dict:
    out = copy.deepcopy(data)
    for key, value in changes.items():
        try:
            set_field(out, key, value)
        except (KeyError, ValueError) as exc:
            msg = exc.args[0] if exc.args else str(exc)
            raise ModelError(f"cannot set {key!r}: {msg}", source=study_source, field=field_name) from None
    return out


def _flat_overrides(sec: Section, key: str) -> dict:
    raw = sec.data.get(key, {})
    sec._get(key, {})  # mark as used
    if not isinstance(raw, dict):
        raise sec.error(key, "expected a table of 'dotted.field' = value")
    return _flatten(raw)


def _flatten(table: dict, prefix: str = "") -> dict:
    """Nested TOML tables to dotted keys (``{"simulation": {"end_time": 2}}`` and
    ``{"simulation.end_time": 2}`` mean the same)."""
    out = {}
    for key, value in table.items():
        full = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            out.update(_flatten(value, full))
        else:
            out[full] = value
    return out


def load_study(path: str | Path, *, overrides: dict | None = None) -> Study:
    """Read a study file; model paths are relative to it.

    Parameters
    ----------
    overrides : dict, optional
        ``"dotted.field" -> value`` applied to every case after the file's own overrides
        (e.g. ``{"simulation.end_time": 4.0}`` for a quick run).

    Raises
    ------
    ModelError
        Naming the study file (or the model file) and the field, for any invalid entry or an
        invalid case model.
    """
    path = Path(path)
    source = str(path)
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise ModelError("study file not found", source=source) from None
    except OSError as exc:
        raise ModelError(f"cannot read study file ({exc.strerror})", source=source) from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ModelError(f"TOML syntax error: {exc}", source=source) from None
    root = Section(data, "", source)
    head = root.section("study")
    name = check_name(head.string("name"), source=source, field="study.name", what="study name")
    title = head.string("title", name)
    cite = head.string("source", None)
    description = head.string("description", None)
    from cpva_mbs.studies.analyses import ANALYSES

    analysis = head.string("analysis", "attenuation", choices=sorted(ANALYSES))
    opt_sec = head.section("options", required=False)
    options: dict = {}
    if opt_sec is not None:
        known = ANALYSES[analysis].options
        for key in list(opt_sec.data):
            if key not in known:
                raise opt_sec.error(key, f"unknown option for analysis {analysis!r} (known: {', '.join(known) or 'none'})")
        if "phases" in opt_sec.data:
            phases = opt_sec.numbers("phases", length=2, nonnegative=True, unit="s")
            if not phases[0] < phases[1]:
                raise opt_sec.error("phases", f"expected [a_end, c_start] with a_end < c_start, got {list(phases)}")
            options["phases"] = list(phases)
        opt_sec.done()
    common = _flat_overrides(head, "overrides")
    replace = head.section("replace", required=False)
    tables = dict(replace.data) if replace is not None else {}
    if replace is not None:
        replace._used.update(tables)
        for key, value in tables.items():
            if not isinstance(value, dict):
                raise replace.error(key, "expected a table that replaces the model's whole table of this name")
    head.done()
    common.update(overrides or {})

    cases: list[StudyCase] = []
    for sec in root.sections("cases"):
        model_rel = sec.string("model")
        model_path = (path.parent / model_rel).resolve()
        raw = {**_read_model_file(model_path, source, sec.field("model")), **copy.deepcopy(tables)}
        case_changes = {**_flat_overrides(sec, "overrides"), **common}
        case_data = _apply(raw, case_changes, source, sec.field("overrides"))
        name_ = sec.string("name", model_path.stem)
        label = sec.string("label", name_)
        figures = _strings(sec, "figures")
        paper_sec = sec.section("paper", required=False)
        paper_values = {}
        if paper_sec is not None:
            paper_values = {k: paper_sec.number(k) for k in list(paper_sec.data)}
            paper_sec.done()
        paper = PaperValue(sec.number("paper_percent", None, minimum=-1e9, maximum=100.0, unit="%"),
                           sec.string("paper_note", None), paper_values)
        sec.done()
        cases.append(StudyCase(name_, case_data, _described(model_path, case_changes), label, figures, paper))

    swept: tuple[str, ...] = ()
    sweep = root.section("sweep", required=False)
    if sweep is not None:
        sweep_cases, swept = _sweep_cases(sweep, path, source, common, tables)
        cases.extend(sweep_cases)
    root.done()
    if not cases:
        raise ModelError("no [[cases]] and no [sweep]: nothing to run", source=source)
    check_case_names(cases, source=source)
    study = Study(name, title, cases, cite, description, swept, source, analysis, options)
    for case in study.cases:  # validate now: a typo fails before hours of computing
        case.model()
    return study


def _strings(sec: Section, key: str) -> tuple[str, ...]:
    value = sec._get(key, [])
    if isinstance(value, str):
        return (value,)
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise sec.error(key, f"expected a string or a list of strings, got {value!r}")
    return tuple(value)


def _described(model_path: Path, changes: dict) -> str:
    if not changes:
        return str(model_path)
    shown = ", ".join(f"{k}={v!r}" for k, v in changes.items())
    return f"{model_path} (with {shown})"


def _sweep_cases(sec: Section, path: Path, source: str, common: dict,
                 tables: dict) -> tuple[list[StudyCase], tuple[str, ...]]:
    model_rel = sec.string("model")
    model_path = (path.parent / model_rel).resolve()
    raw = {**_read_model_file(model_path, source, sec.field("model")), **copy.deepcopy(tables)}
    mode = sec.string("mode", "grid", choices=("grid", "zip"))
    prefix = sec.string("name", model_path.stem)
    fields_sec = sec.section("fields")
    values = _flatten(fields_sec.data)
    fields_sec._used.update(fields_sec.data)
    if not values:
        raise fields_sec.error(None, "expected at least one 'dotted.field' = [values]")
    for key, vals in values.items():
        if not isinstance(vals, list) or not vals:
            raise ModelError(f"expected a non-empty list of values, got {vals!r}", source=source, field=f"sweep.fields.{key}")
    names = tuple(values)
    if mode == "zip":
        lengths = {len(v) for v in values.values()}
        if len(lengths) != 1:
            raise ModelError(f"mode 'zip' needs lists of equal length, got lengths {sorted(lengths)}", source=source,
                             field="sweep.fields")
        combos = list(zip(*values.values()))
    else:
        combos = list(itertools.product(*values.values()))
    sec.done()
    cases = []
    for combo in combos:
        assignment = dict(zip(names, combo))
        data = _apply(raw, {**assignment, **common}, source, "sweep.fields")
        label = ", ".join(f"{_short(k)}={_fmt(v)}" for k, v in assignment.items())
        cases.append(StudyCase(slug(f"{prefix}__{label}"), data, _described(model_path, {**assignment, **common}),
                               label, (), PaperValue(), assignment))
    return cases, names


def _short(path: str) -> str:
    return path.rsplit(".", 1)[-1]


def _fmt(value: Any) -> str:
    """A sweep value in a case name: 6 significant digits when they give the value back
    exactly, else every digit (1.4350001 and 1.4350002 must not share a name)."""
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        short = f"{value:g}"
        return short if float(short) == value else repr(value)
    return str(value)
