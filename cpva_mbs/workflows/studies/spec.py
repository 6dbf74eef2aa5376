"""Study files: many cases (model files and/or a parameter sweep) run and reported together.

A study file (TOML, docs/model-files.md "Study files") has a ``[study]`` table, any number of
``[[cases]]`` (one model file each) and optionally one ``[sweep]`` over fields of a model
file. Each model file is read once; every case becomes a :class:`StudyCase` holding its
:class:`~cpva_mbs.model.Model`, the file's model varied along the study's field paths
(:func:`cpva_mbs.model.replace_path`: ``[study.replace]`` tables, then the overrides and sweep
values) and validated, so a case can be hashed and sent to a worker process or a Dask cluster
(models pickle) without reading files there.
"""
from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from cpva_mbs.core.errors import ModelError
from cpva_mbs.run.guards import MAX_CASES, check_count
from cpva_mbs.modelfile.loader import model_from_dict
from cpva_mbs.modelfile.paths import replace_paths, split_path
from cpva_mbs.model.reader import TOO_DEEP, Section, read_toml
from cpva_mbs.model.spec import Model

_SLUG = re.compile(r"[^A-Za-z0-9_.-]+")
MAX_STEM_CHARS = 100
"""Longest file stem :func:`slug` gives: with the longest suffix a case writes
(``_curves.npz``) and a temporary file's name around it, it stays far below the 255 bytes a
file name may have."""


def slug(text: str) -> str:
    """A file-name-safe form of ``text``: every run of characters other than letters, digits,
    ``_``, ``.`` and ``-`` becomes ``_``, and leading or trailing ``_`` and ``.`` are dropped,
    so the result is one plain path component (never ``.``, ``..`` or a hidden file). A result
    longer than :data:`MAX_STEM_CHARS` keeps its first characters and ends in ``-`` and 16 hex
    digits of the SHA-256 of ``text``, so distinct long names keep distinct files."""
    stem = _SLUG.sub("_", text).strip("_.") or "case"
    if len(stem) <= MAX_STEM_CHARS:
        return stem
    digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:16]
    return f"{stem[:MAX_STEM_CHARS - 17].rstrip('_.')}-{digest}"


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
    spec : Model
        The case's model: its model file's, with the study's ``[study.replace]`` tables,
        overrides and sweep values applied, validated; ``spec.path`` is :attr:`source`.
    source : str
        The model file (for messages), with the overrides named.
    label : str
        Short legend label (e.g. ``"PM"``).
    figures : tuple of str
        Comparison figures this case appears in (e.g. ``"Fig. 13: order 1, convergent"``).
    paper : PaperValue
    values : dict
        Swept field -> value for sweep and map cases (empty otherwise).
    group : str
        A map case's design (the label of its ``[[cases]]`` entry); empty otherwise.
    """

    name: str
    spec: Model
    source: str
    label: str = ""
    figures: tuple[str, ...] = ()
    paper: PaperValue = PaperValue()
    values: dict = field(default_factory=dict)
    group: str = ""

    def model(self) -> Model:
        """The case's validated :class:`Model` (:attr:`spec`)."""
        return self.spec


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
        What each case computes (:data:`cpva_mbs.workflows.studies.analyses.ANALYSES`):
        ``"attenuation"`` (default) or ``"startup"``.
    options : dict
        ``[study.options]``, read by the analysis (e.g. a start-up's fixed ``phases``).
    operating_map : OperatingMapSpec or None
        The ``[map]`` grid when the study is an operating map (every ``[[cases]]`` entry is
        one design run at every grid point), else None.
    monte_carlo : MonteCarloSpec or None
        The ``[monte_carlo]`` tolerance study (:mod:`cpva_mbs.workflows.studies.monte_carlo`): its
        cases are the nominal model and the samples, every pendulum split out; else None.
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
    operating_map: "OperatingMapSpec | None" = None
    monte_carlo: "MonteCarloSpec | None" = None  # noqa: F821 - cpva_mbs.workflows.studies.monte_carlo

    def models(self) -> list[Model]:
        """Every case's model, validated (the first invalid case raises)."""
        return [case.model() for case in self.cases]

    def map_subset(self, speed_rpm=None, load=None) -> "Study":
        """This operating map on part of its grid: only the given speeds (rpm) and loads
        (fractions), each a sequence of grid values (None: all). For a quick look or a test;
        the cases and their cache keys are the full map's.

        Raises
        ------
        ValueError
            For a study without ``[map]`` or a value not on its grid.
        """
        grid = self.operating_map
        if grid is None:
            raise ValueError(f"study {self.name!r} has no [map]")
        speeds = grid.speed_rpm if speed_rpm is None else tuple(sorted(float(v) for v in speed_rpm))
        loads = grid.load if load is None else tuple(sorted(float(v) for v in load))
        for name, values, axis in (("speed_rpm", speeds, grid.speed_rpm), ("load", loads, grid.load)):
            off = [v for v in values if v not in axis]
            if off or not values:
                raise ValueError(f"map_subset: {name} {off or list(values)} not on the map's grid {list(axis)}")
        cases = [c for c in self.cases if c.values[MAP_SPEED_FIELD] in speeds and c.values[MAP_LOAD_FIELD] in loads]
        return dataclasses.replace(self, cases=cases,
                                   operating_map=dataclasses.replace(grid, speed_rpm=speeds, load=loads))


MAP_SPEED_FIELD = "rotor.speed_rpm"
MAP_LOAD_FIELD = "excitation.load"
MAP_AT_LIMIT = ("stop", "simulate")
SATURATING_CONDITIONS = ("slot_travel", "swing_limit")
"""Validity checks whose stop means the swing reached the absorber's end: a map point that
stops on one is *saturated* (a result, not a failure)."""


@dataclass(frozen=True)
class OperatingMapSpec:
    """``[map]``: every design of the study run at steady speed on a speed x load grid.

    Attributes
    ----------
    speed_rpm : tuple of float
        Mean rotor speeds, rpm (each case's ``rotor.speed_rpm``).
    load : tuple of float
        Load fractions of full load (each case's ``excitation.load``: the torque amplitudes
        scale with it, or follow the excitation's amplitude table).
    at_limit : {"stop", "simulate"}
        ``"stop"`` (default): a swing that reaches a slot end or a four-bar's usable range ends
        the run there and the point is reported *saturated* (roller slots run with the rolling
        model only). ``"simulate"``: roller slots keep their contact model (``"auto"`` hands
        over mid-run to the contact-event model and simulates the end-cap strikes, about 4 s
        of wall per simulated second while they last).
    """

    speed_rpm: tuple[float, ...]
    load: tuple[float, ...]
    at_limit: str = "stop"


def _read_map(sec: Section) -> OperatingMapSpec:
    speeds = check_grid_axis(sec.numbers("speed_rpm", positive=True, unit="rpm"), field=sec.field("speed_rpm"),
                             source=sec.source, unit="rpm")
    loads = check_grid_axis(sec.numbers("load", positive=True), field=sec.field("load"), source=sec.source)
    at_limit = sec.string("at_limit", "stop", choices=MAP_AT_LIMIT)
    sec.done()
    return OperatingMapSpec(speeds, loads, at_limit)


def check_grid_axis(values: Sequence[float], *, field: str, source: str | None = None,
                    unit: str = "") -> tuple[float, ...]:
    """One axis of an operating grid (a map's ``speed_rpm`` or ``load``, ``optimize``'s
    ``--speeds`` or ``--loads``): at least one value, each finite and > 0 (in ``unit``: rpm,
    or a fraction of full load), none twice. Returns the values sorted.

    Raises
    ------
    ModelError
        Naming ``source`` and ``field``, and the repeated value.
    """
    out = [float(v) for v in values]
    if not out:
        raise ModelError("expected at least one value", source=source, field=field)
    bad = [v for v in out if not (math.isfinite(v) and v > 0)]
    if bad:
        raise ModelError(f"expected values > 0{' ' + unit if unit else ''}, got {bad[0]!r}", source=source,
                         field=field)
    ordered = sorted(out)
    twice = next((a for a, b in zip(ordered, ordered[1:]) if a == b), None)
    if twice is not None:
        among = f"[{', '.join(_fmt(v) for v in out)}]" if len(out) <= 12 else f"{len(out):,} values"
        raise ModelError(f"expected distinct values, got {_fmt(twice)}{' ' + unit if unit else ''} more than once "
                         f"in {among}", source=source, field=field)
    return tuple(ordered)


def _map_cases(cases: list[StudyCase], grid: OperatingMapSpec, source: str) -> list[StudyCase]:
    """Each design case at every grid point: named ``<case>__rpm=<speed>__load=<load>``."""
    out = []
    for case in cases:
        base = case.spec
        if base.run_up is not None:
            raise ModelError(f"case {case.name!r}: a map runs steady cases; its model has a [run_up]",
                             source=source, field="map")
        if grid.at_limit == "stop":  # stop at the slot end instead of handing over to the event model
            absorbers = tuple(dataclasses.replace(g, contact_model="rolling")
                              if g.contact_model == "auto" else g for g in base.absorbers)
            base = dataclasses.replace(base, absorbers=absorbers)
        for speed in grid.speed_rpm:
            for load in grid.load:
                values = {MAP_SPEED_FIELD: speed, MAP_LOAD_FIELD: load}
                described = f"{case.source} (map: {speed:g} rpm, load {load:g})"
                spec = _case_model(base, values, described, source, f"map (case {case.name!r})")
                label = f"rpm={_fmt(speed)}, load={_fmt(load)}"
                out.append(StudyCase(slug(f"{case.name}__{label}"), spec, described, case.label, case.figures,
                                     PaperValue(), values, case.label))
    return out


# -- field paths -----------------------------------------------------------------------------
def _names_a_field(data: dict, parts: list[str | int]) -> bool:
    """Whether the tables (and list entries) on the way to ``parts`` exist in ``data`` (a
    model's :meth:`~Model.to_dict`): if not, the study file misnames a table, else a refusal is
    about the value."""
    node: Any = data
    for key in parts[:-1]:
        if isinstance(key, int):
            if not isinstance(node, list) or key >= len(node):
                return False
        elif not isinstance(node, dict) or key not in node:
            return False
        node = node[key]
    last = parts[-1]
    if isinstance(node, list):
        return isinstance(last, int) and last < len(node)
    return isinstance(node, dict)


def vary(model: Model, changes: dict[str, Any], *, study_source: str, field_name: str,
         model_source: str) -> Model:
    """``model`` with every ``path: value`` of ``changes`` set (:func:`replace_path`).

    Each value is checked as it is set, the relations between the tables once at the end
    (:func:`~cpva_mbs.model.replace_paths`), so the order does not matter
    (``simulation.end_time`` lowered below the current ``analysis.steady_from`` before
    ``steady_from`` moves, as ``cpva-mbs study --end-time`` asks): the result is the same as
    setting all of them in the model file at once.

    Parameters
    ----------
    study_source, field_name : str
        The study file and its field holding the changes, for a path that names no field.
    model_source : str
        The model file with the changes named, for a value the model refuses.

    Raises
    ------
    ModelError
        For a path that names no table of the model (naming the study file and
        ``field_name``), or a value the model refuses in any order (naming ``model_source``
        and the model field).
    """
    for key, value in changes.items():
        try:
            model = replace_paths(model, {key: value}, validate=False)
        except ModelError as exc:
            try:
                structural = not _names_a_field(model.to_dict(), split_path(key))
            except ModelError:  # an empty path component
                structural = True
            if structural:
                said = exc.reason if exc.field in (None, key) else str(exc)
                raise ModelError(f"cannot set {key!r}: {said}", source=study_source, field=field_name) from None
            raise ModelError(exc.reason, source=model_source, field=exc.field) from None
    try:
        return model.validate()  # the tables' relations, once every change is made
    except ModelError as exc:
        raise ModelError(exc.reason, source=model_source, field=exc.field) from None


# -- loading ---------------------------------------------------------------------------------
def _read_model_file(path: Path, study_source: str, field_name: str) -> Model:
    """The model of the file at ``path`` (a missing or unreadable file named for the study
    file's ``field_name``, an invalid one by the model file)."""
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
        data = tomllib.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ModelError(f"TOML syntax error: {exc}", source=str(path)) from None
    except RecursionError:
        raise ModelError(TOO_DEEP, source=str(path)) from None
    return model_from_dict(data, source=str(path))


class _Models:
    """Each model file of a study read once, with the study's ``[study.replace]`` tables
    applied (a table replaces the model's whole table of that name)."""

    def __init__(self, study_source: str, tables: dict):
        self.study_source = study_source
        self.tables = tables
        self._loaded: dict[Path, Model] = {}

    def get(self, path: Path, field_name: str) -> Model:
        if path not in self._loaded:
            model = _read_model_file(path, self.study_source, field_name)
            for name, table in self.tables.items():
                model = vary(model, {name: copy.deepcopy(table)}, study_source=self.study_source,
                             field_name=f"study.replace.{name}", model_source=str(path))
            self._loaded[path] = model
        return self._loaded[path]


def _case_model(base: Model, changes: dict, source: str, study_source: str, field_name: str) -> Model:
    """``base`` with ``changes``; its ``path`` is ``source`` (the file with the changes named),
    which messages and result files give."""
    return dataclasses.replace(vary(base, changes, study_source=study_source, field_name=field_name,
                                    model_source=source), path=source)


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
    LimitError
        Before the cases are built, for more of them than :data:`cpva_mbs.run.guards.MAX_CASES`
        (``cases``, ``sweep.fields``, ``map.speed_rpm``, ``monte_carlo.samples``), unless the
        limits are lifted (``CPVA_MBS_NO_LIMITS=1``, which ``--no-limits`` sets).
    """
    path = Path(path)
    source = str(path)
    data = read_toml(path, "study file")
    root = Section(data, "", source)
    head = root.section("study")
    name = check_name(head.string("name"), source=source, field="study.name", what="study name")
    title = head.string("title", name)
    cite = head.string("source", None)
    description = head.string("description", None)
    from cpva_mbs.workflows.studies.analyses import ANALYSES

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

    models = _Models(source, tables)
    if "monte_carlo" in data and ({"map", "sweep", "cases"} & set(data) or analysis != "attenuation"):
        raise ModelError("a [monte_carlo] study has no [[cases]], [sweep] or [map] and uses the attenuation "
                         "analysis: its cases are the samples of its one model", source=source, field="monte_carlo")
    cases: list[StudyCase] = []
    case_sections = root.sections("cases")
    check_count(len(case_sections), MAX_CASES, what="[[cases]]", field="cases", source=source)
    for sec in case_sections:
        model_rel = sec.string("model")
        model_path = (path.parent / model_rel).resolve()
        base = models.get(model_path, sec.field("model"))
        case_changes = {**_flat_overrides(sec, "overrides"), **common}
        described = _described(model_path, case_changes)
        case_model = _case_model(base, case_changes, described, source, sec.field("overrides"))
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
        cases.append(StudyCase(name_, case_model, described, label, figures, paper))

    swept: tuple[str, ...] = ()
    if "map" in data and "sweep" in data:
        raise ModelError("a study has a [map] or a [sweep], not both", source=source, field="map")
    sweep = root.section("sweep", required=False)
    if sweep is not None:
        sweep_cases, swept = _sweep_cases(sweep, path, source, common, models)
        cases.extend(sweep_cases)
    grid = None
    map_sec = root.section("map", required=False)
    if map_sec is not None:
        if analysis != "attenuation":
            raise map_sec.error(None, f"a map needs the attenuation analysis, not {analysis!r}")
        if not cases:
            raise map_sec.error(None, "expected [[cases]]: the designs to run at every grid point")
        grid = _read_map(map_sec)
        check_count(len(cases) * len(grid.speed_rpm) * len(grid.load), MAX_CASES, source=source,
                    field="map.speed_rpm", what=f"map cases ({len(cases)} designs x {len(grid.speed_rpm):,} speeds x "
                    f"{len(grid.load):,} loads)")
        check_case_names(cases, source=source)
        cases = _map_cases(cases, grid, source)
        swept = (MAP_SPEED_FIELD, MAP_LOAD_FIELD)
    tolerances = None
    mc_sec = root.section("monte_carlo", required=False)
    if mc_sec is not None:
        from cpva_mbs.workflows.studies.monte_carlo import monte_carlo_cases, read_monte_carlo

        mc_path = (path.parent / mc_sec.string("model")).resolve()
        mc_base = models.get(mc_path, mc_sec.field("model"))
        tolerances = read_monte_carlo(mc_sec, str(mc_path))
        cases = monte_carlo_cases(mc_base, tolerances, common, source)
    root.done()
    if not cases:
        raise ModelError("no [[cases]] and no [sweep]: nothing to run", source=source)
    check_case_names(cases, source=source)
    # every case's model was validated as it was built: a typo fails before hours of computing
    return Study(name, title, cases, cite, description, swept, source, analysis, options, grid, tolerances)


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
                 models: _Models) -> tuple[list[StudyCase], tuple[str, ...]]:
    model_rel = sec.string("model")
    model_path = (path.parent / model_rel).resolve()
    base = models.get(model_path, sec.field("model"))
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
        check_count(lengths.pop(), MAX_CASES, what="sweep cases", field="sweep.fields", source=source)
        combos = list(zip(*values.values()))
    else:
        check_count(math.prod(len(v) for v in values.values()), MAX_CASES, source=source, field="sweep.fields",
                    what="sweep cases (" + " x ".join(f"{len(v):,}" for v in values.values()) + " values)")
        combos = list(itertools.product(*values.values()))
    sec.done()
    cases = []
    for combo in combos:
        assignment = dict(zip(names, combo))
        changes = {**assignment, **common}
        described = _described(model_path, changes)
        case_model = _case_model(base, changes, described, source, "sweep.fields")
        label = ", ".join(f"{_short(k)}={_fmt(v)}" for k, v in assignment.items())
        cases.append(StudyCase(slug(f"{prefix}__{label}"), case_model, described, label, (), PaperValue(),
                               assignment))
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
