"""A case's files in a study's output folder: which may be trusted, what a summary holds, and
which are outdated once the case finishes.

``<out>/cases/<name>.json`` is the case's summary (:func:`read_summary` trusts one only when
it passes the checks every written one passes), ``<name>_curves.npz`` the curves the report
plots (:func:`check_curves` reads every array), and :func:`tidy` removes a finished case's
outdated files.
"""
from __future__ import annotations

import json
from pathlib import Path

from cpva_mbs.workflows.studies.plan import CasePlan
from cpva_mbs.workflows.studies.spec import slug


def check_curves(path: Path) -> str | None:
    """``None`` if the curves file at ``path`` reads whole (every array: the zip's CRC-32
    verified), else why not: ``"missing (path)"`` or ``"damaged (path: reason)"``."""
    import numpy as np

    if not path.exists():
        return f"missing ({path})"
    try:
        with np.load(path, allow_pickle=False) as data:
            for name in data.files:
                data[name]
    except Exception as exc:  # BadZipFile (truncated, bad CRC-32), ValueError, OSError, ...
        return f"damaged ({path}: {type(exc).__name__}: {exc})"
    return None


def _unlink(path: Path) -> None:
    """Delete ``path`` if it is there and may be deleted."""
    try:
        path.unlink()
    except FileNotFoundError:
        pass
    except OSError:  # not ours to delete (permissions): left as it is
        pass


def tidy(name: str, plan: CasePlan, complete: bool, cases_dir: Path, cache: Path, previous_key: str | None) -> None:
    """Remove a finished case's outdated files: for a complete case, the partial
    ``<key>_failed.npz`` of an earlier failed run of the same content or of the content the
    case had before; for a case that did not complete, the curves file of an earlier
    successful run (its summary is replaced). Stale temporary files are swept by the run
    (:func:`cpva_mbs.core.fileio.sweep_stale_tmp`)."""
    stem = slug(name)
    if complete:
        for key in {plan.key, previous_key} - {None}:
            _unlink(cache / f"{key}_failed.npz")
    else:
        _unlink(cases_dir / f"{stem}_curves.npz")


def case_info(plan: CasePlan) -> dict:
    """What the study file says of a case, carried into its summary."""
    case = plan.case
    return {"label": case.label, "group": case.group, "figures": list(case.figures), "values": case.values, "source": case.source,
            "paper_percent": case.paper.percent, "paper_note": case.paper.note, "paper_values": case.paper.values}


def failure_summary(plan: CasePlan, status: str, error: str, details: dict | None = None) -> dict:
    """The summary of a case that did not complete (``status`` of :data:`CASE_STATUSES`),
    with where and why a failed simulation stopped from its task's answer ``details``."""
    out = {"name": plan.case.name, "status": status, "error": error, "case_key": plan.key,
           "baseline_key": plan.baseline_key, **case_info(plan)}
    if details:
        for k in ("failed_at_s", "violation", "traceback", "max_swing_rad"):
            if k in details:
                out[k] = details[k]
    return out


CASE_STATUSES = ("complete", "saturated", "failed", "invalid", "error")
"""The statuses a case summary is written with."""
_UNIT_SUFFIXES = ("_s", "_rad", "_percent", "_rpm", "_m", "_n", "_hz")
"""Endings of the case summary's keys that hold a number (or null) in a written file."""


def _reject_constant(name: str):
    raise ValueError(f"{name} (a written case file holds strict JSON: an undefined value is null)")


def read_summary(path: Path, name: str | None = None) -> tuple[dict | None, str | None]:
    """``(summary, None)``, ``(None, None)`` without a file, ``(None, reason)`` for a file that
    fails the checks every written summary passes: strict JSON (no NaN or infinity, which
    :func:`~cpva_mbs.core.fileio.write_json` writes as null), an object naming the case ``name``
    with a ``status`` of :data:`CASE_STATUSES` and a ``case_key``, and a number or null under
    every key that ends in a unit (``_s``, ``_rad``, ``_percent``, ...)."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None, None
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"{type(exc).__name__}: {exc}"
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except ValueError as exc:
        return None, f"not JSON: {exc}" if isinstance(exc, json.JSONDecodeError) else f"not strict JSON: {exc}"
    if not isinstance(data, dict):
        return None, "not a JSON object"
    if name is not None and data.get("name") != name:
        return None, f"names the case {data.get('name')!r}, not {name!r}"
    if data.get("status") not in CASE_STATUSES or not isinstance(data.get("case_key"), str):
        return None, f"no case status and key (status {data.get('status')!r})"
    for key, value in data.items():
        if key.endswith(_UNIT_SUFFIXES) and not (value is None or (isinstance(value, (int, float, list, dict))
                                                                    and not isinstance(value, bool))):
            return None, f"{key}: expected a number or null, got {value!r}"
    return data, None
