"""A content-addressed cache of results: a rerun of the same physics reuses the file."""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from cpva_mbs import __version__
from cpva_mbs.model.spec import Model
from cpva_mbs.results import Result

CACHE_SCHEMA = 1
"""Bump when a code change alters results for the same model content."""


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
    """Results stored as ``<dir>/<key>.npz`` (written atomically by :meth:`Result.save`)."""

    def __init__(self, directory: str | Path | None = None):
        self.directory = Path(directory) if directory is not None else default_cache_dir()

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.npz"

    def get(self, key: str) -> Result | None:
        """The cached result, or None (also for an unreadable file, which is then ignored)."""
        path = self.path(key)
        if not path.exists():
            return None
        try:
            return Result.load(path)
        except Exception:  # a foreign or corrupt file is a miss, never an error
            return None

    def has(self, key: str) -> bool:
        """Whether a readable result is stored under ``key`` (reads only the file's header)."""
        import numpy as np

        path = self.path(key)
        if not path.exists():
            return False
        try:
            with np.load(path, allow_pickle=False) as data:
                json.loads(str(data["header"]))
            return True
        except Exception:  # truncated or foreign: a miss, rewritten by the next run
            return False

    def put(self, key: str, result: Result) -> Path:
        return result.save(self.path(key))
