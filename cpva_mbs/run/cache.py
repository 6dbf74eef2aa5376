"""A content-addressed cache of results: a rerun of the same physics reuses the file.

Below :mod:`cpva_mbs.run.simulate` (which caches baselines here) and :mod:`cpva_mbs.workflows.studies`
(which caches every case here), so that neither imports the other for it.

The default folder (:func:`default_cache_dir`) is one per user, shared by every checkout and
install of the package. The key hashes the model's content, the solver settings, the package
version and :data:`CACHE_SCHEMA`, so a file found there is the same physics from the same
version; each file records who wrote it (:meth:`ResultCache.put`: the package folder, the
version, the time), and :func:`origin_note` says so when a result this checkout reuses was
written by another one.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
from pathlib import Path

from cpva_mbs.core.version import __version__
from cpva_mbs.model.spec import Model
from cpva_mbs.run.results import Result

CACHE_SCHEMA = 1
"""Bump when a code change alters results for the same model content."""
PACKAGE_DIR = str(Path(__file__).resolve().parent)
"""The folder this package runs from: which checkout or install wrote a cached file."""


def _shown(path: Path) -> str:
    """``path`` with the home folder written ``~``."""
    home = os.path.expanduser("~")
    text = str(path)
    return "~" + text[len(home):] if home and (text == home or text.startswith(home + os.sep)) else text


def origin_note(meta: dict, directory: str | Path) -> str | None:
    """Where a result reused from the cache folder ``directory`` came from, when this
    checkout did not write it: ``"cached in ~/.cache/cpva_mbs by cpva_mbs 0.1.0 at
    2026-12-24T07:00:00+00:00 (from /other/checkout/cpva_mbs)"``; None for a file this
    checkout wrote (``meta``: the loaded result's, with :meth:`ResultCache.put`'s
    ``"cache_origin"``; a file without it is named by the version and time it was simulated)."""
    origin = meta.get("cache_origin") or {}
    if origin.get("package_dir") == PACKAGE_DIR:
        return None
    version = origin.get("version") or meta.get("cpva_mbs_version") or "an unknown version"
    when = origin.get("written") or meta.get("created") or "an unknown time"
    source = origin.get("package_dir")
    return (f"cached in {_shown(Path(directory))} by cpva_mbs {version} at {when}"
            + (f" (from {source})" if source else " (by a checkout that did not record itself)"))


def default_cache_dir() -> Path:
    """``$CPVA_MBS_CACHE``, else ``$XDG_CACHE_HOME/cpva_mbs``, else ``~/.cache/cpva_mbs``."""
    if os.environ.get("CPVA_MBS_CACHE"):
        return Path(os.environ["CPVA_MBS_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "cpva_mbs"


def cache_key(model: Model, **overrides) -> str:
    """Hash of the model's physics, the solver overrides and the code version."""
    payload = {
        "model": model.content_hash(),
        "overrides": {k: v for k, v in sorted(overrides.items()) if v is not None},
        "version": __version__,
        "schema": CACHE_SCHEMA,
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:32]


class ResultCache:
    """Results stored as ``<dir>/<key>.npz`` (written atomically by :meth:`Result.save`).

    A file is checked whole before it is reused (:meth:`check`): every array is read, so the
    CRC-32 checksum that the ``.npz`` (zip) format keeps for each member is verified over the
    whole payload. A truncated, corrupt or foreign file is a miss, which a study re-simulates
    and names in its report."""

    def __init__(self, directory: str | Path | None = None):
        self.directory = Path(directory) if directory is not None else default_cache_dir()

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.npz"

    def load(self, key: str) -> tuple[Result | None, str | None]:
        """``(result, None)``, ``(None, None)`` when nothing is stored under ``key``, or
        ``(None, reason)`` when the stored file is damaged (truncated, a bad checksum, not a
        result file); ``reason`` is one line."""
        path = self.path(key)
        if not path.exists():
            return None, None
        try:
            result = Result.load(path)
        except Exception as exc:  # BadZipFile (bad CRC-32, truncated), KeyError, ValueError, OSError, ...
            return None, f"{type(exc).__name__}: {exc}"
        if result.time.ndim != 1 or len(result.time) == 0 or result.q.shape[:1] != result.time.shape:
            return None, f"inconsistent arrays (time {result.time.shape}, q {result.q.shape})"
        return result, None

    def check(self, key: str) -> tuple[str, str | None]:
        """``("ok", None)``, ``("missing", None)`` or ``("damaged", reason)`` for the file of ``key``
        (a full load, see the class docstring)."""
        result, reason = self.load(key)
        if result is not None:
            return "ok", None
        return ("damaged", reason) if reason is not None else ("missing", None)

    def get(self, key: str) -> Result | None:
        """The cached result, or None (also for a damaged file, which is then ignored)."""
        return self.load(key)[0]

    def has(self, key: str) -> bool:
        """Whether a whole, readable result is stored under ``key`` (a full load)."""
        return self.check(key)[0] == "ok"

    def discard(self, key: str) -> None:
        """Delete the file of ``key`` (a damaged one, before it is simulated again)."""
        try:
            self.path(key).unlink()
        except FileNotFoundError:
            pass

    def put(self, key: str, result: Result) -> Path:
        """Store ``result`` under ``key`` (atomically), stamped ``meta["cache_origin"]``: this
        package's folder (:data:`PACKAGE_DIR`), version and the time (UTC), which
        :func:`origin_note` reads back."""
        result.meta["cache_origin"] = {"package_dir": PACKAGE_DIR, "version": __version__,
                                       "written": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
        return result.save(self.path(key))
