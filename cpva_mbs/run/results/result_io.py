"""A result's file: the ``.npz`` layout :meth:`cpva_mbs.run.results.Result.save` writes
(atomically, :func:`cpva_mbs.core.fileio.atomic_savez`) and :meth:`~cpva_mbs.run.results.Result.load`
reads.

The file holds ``time`` (s), ``q``, ``q_t``, ``q_tt`` (a compact result writes only the stored
derivative columns, ``stored_columns``), ``extra_time`` when the diagnostics have their own
axis, every diagnostic as ``extra__<name>``, a compact result's history arrays (contact-state
changes, track values) and a JSON ``header`` with everything else: ``meta["model"]`` is the
file's record of the model simulated, which :func:`stored_model` rebuilds on reading (the one
reader of it).
"""
from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from cpva_mbs.core.fileio import atomic_savez, json_default

if TYPE_CHECKING:
    from cpva_mbs.model.spec import Model
    from cpva_mbs.run.results.result import Result

logger = logging.getLogger(__name__)

FORMAT_VERSION = 2
"""2: compact histories (``meta["history"]``), an optional ``extra_time``; version-1 files
(full histories only) load too."""

READABLE_VERSIONS = (1, 2)


def write_result(result: Result, path: str | Path) -> Path:
    """Write ``result`` to ``path`` (``.npz``) atomically: a crash never leaves a half-written
    file. Returns the path written."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    stored = {"q_t": list(range(result.q_t.shape[1])), "q_tt": list(range(result.q_tt.shape[1]))}
    if result.is_compact:  # columns of derivatives a compact result does not store are NaN: not written
        for key, d in (("q_t", 1), ("q_tt", 2)):
            stored[key] = [int(spec["terms"][0][0]) for spec in result.channels.values()
                           if d in spec.get("derivatives", (0, 1, 2))]
    meta, state_arrays = _history_arrays_out(result.meta)
    header = {
        "format_version": FORMAT_VERSION,
        "coordinate_names": result.coordinate_names,
        "channels": result.channels,
        "roles": result.roles,
        "meta": meta,
        "extra": sorted(result.extra),
        "stored_columns": stored,
        "extra_time": result.extra_time is not None,
    }
    arrays = {"time": result.time, "q": result.q, "q_t": result.q_t[:, stored["q_t"]], "q_tt": result.q_tt[:, stored["q_tt"]]}
    if result.extra_time is not None:
        arrays["extra_time"] = result.extra_time
    arrays.update({f"extra__{k}": v for k, v in result.extra.items()})
    arrays.update(state_arrays)
    return atomic_savez(path, header=np.array(json.dumps(header, default=json_default)), **arrays)


def read_result(path: str | Path) -> dict[str, Any]:
    """The fields of the result written to ``path`` by :func:`write_result`, as keyword
    arguments of :class:`~cpva_mbs.run.results.Result` (arrays in SI units).

    Raises
    ------
    ValueError
        When the file's format version is not one of :data:`READABLE_VERSIONS`.
    """
    with np.load(Path(path), allow_pickle=False) as data:
        header = json.loads(str(data["header"]))
        if header.get("format_version") not in READABLE_VERSIONS:
            raise ValueError(f"{path}: unsupported result format {header.get('format_version')!r}")
        extra = {k: np.array(data[f"extra__{k}"]) for k in header["extra"]}
        q = np.array(data["q"])
        rates = {}
        for key in ("q_t", "q_tt"):
            stored = np.array(data[key])
            columns = (header.get("stored_columns") or {}).get(key)
            if columns is None or len(columns) == q.shape[1]:
                rates[key] = stored
            else:
                rates[key] = np.full(q.shape, np.nan)
                rates[key][:, columns] = stored
        return dict(
            time=np.array(data["time"]),
            q=q,
            q_t=rates["q_t"],
            q_tt=rates["q_tt"],
            coordinate_names=list(header["coordinate_names"]),
            channels=header["channels"],
            roles=header["roles"],
            meta=_history_arrays_in(header["meta"], data),
            extra=extra,
            extra_time=np.array(data["extra_time"]) if header.get("extra_time") else None,
        )


def stored_model(meta: Mapping[str, Any], path: str | Path) -> Model | None:
    """The model a result file records (``meta["model"]``: the model's fields as
    :meth:`~cpva_mbs.model.Model.to_dict` gives them), rebuilt by
    :func:`cpva_mbs.modelfile.model_from_dict` (its ``path``: ``meta["model_path"]``), each
    part checked on its own but not against the others (``validate=False``: a model built in
    code may run without meeting :meth:`~cpva_mbs.model.Model.validate`).

    None when the file records no model, or one this version does not read (a table in an
    older form): the histories and ``meta`` load all the same, and a warning names the file
    (``path``) and the reason.
    """
    table = meta.get("model")
    if not table:
        return None
    from cpva_mbs.modelfile.loader import model_from_dict

    source = meta.get("model_path")
    try:
        return model_from_dict(table, source=str(source) if source else None, validate=False)
    except (ValueError, TypeError, KeyError) as exc:  # ModelError is a ValueError
        logger.warning("%s: the model it records (meta['model']) does not load, Result.model is None: %s", path, exc)
        return None


def _history_arrays_out(meta: dict) -> tuple[dict, dict]:
    """``meta`` for the file's JSON header and the arrays stored beside it for a compact
    result's history: its contact-state changes (replaced in the header by their roller names;
    ``states__<i>__time``, s, and ``states__<i>__code``, int8, for the i-th name) and its track's
    values (``track__values``, float32: a pose needs no more; the header keeps the rest)."""
    history = dict(meta.get("history") or {})
    arrays = {}
    changes = history.get("contact_state_changes")
    if isinstance(changes, dict):
        names = sorted(changes)
        for i, name in enumerate(names):
            times, codes = changes[name]
            arrays[f"states__{i}__time"] = np.asarray(times, float)
            arrays[f"states__{i}__code"] = np.asarray(codes, np.int8)
        history["contact_state_changes"] = names
    track = history.get("track")
    if isinstance(track, dict) and "values" in track:
        arrays["track__values"] = np.asarray(track["values"], np.float32)  # poses: 7 digits are plenty
        history["track"] = {k: v for k, v in track.items() if k != "values"}
    if not arrays:
        return meta, {}
    return {**meta, "history": history}, arrays


def _history_arrays_in(meta: dict, data) -> dict:
    """The inverse of :func:`_history_arrays_out` for a file being read."""
    history = meta.get("history") or {}
    names = history.get("contact_state_changes")
    if isinstance(names, list):
        history["contact_state_changes"] = {
            name: [data[f"states__{i}__time"].tolist(), data[f"states__{i}__code"].astype(int).tolist()]
            for i, name in enumerate(names)}
    track = history.get("track")
    if isinstance(track, dict) and "track__values" in data:
        history["track"] = {**track, "values": data["track__values"].astype(float).tolist()}
    return meta

