"""The package version, read from the installed distribution's metadata.

pyproject.toml holds the number (``[project] version``); an installed package (also an
editable one) reports it through :func:`importlib.metadata.version`. A source tree imported
without being installed reads it from the pyproject.toml beside the package.
"""
from __future__ import annotations

import tomllib
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

DISTRIBUTION = "cpva_mbs"
"""The distribution name in pyproject.toml (``[project] name``)."""

UNKNOWN_VERSION = "0+unknown"
"""The version reported when neither the metadata nor a pyproject.toml gives one."""


def _source_tree_version() -> str:
    """``[project] version`` of the pyproject.toml beside the package, or
    :data:`UNKNOWN_VERSION` when there is none (or it names another project)."""
    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
    try:
        project = tomllib.loads(pyproject.read_text(encoding="utf-8")).get("project", {})
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return UNKNOWN_VERSION
    if project.get("name") != DISTRIBUTION or not isinstance(project.get("version"), str):
        return UNKNOWN_VERSION
    return project["version"]


def _read_version() -> str:
    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return _source_tree_version()


__version__: str = _read_version()
"""The package version, e.g. ``"0.1.0"``."""
