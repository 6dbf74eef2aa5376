"""The package version: one number (pyproject.toml's), reported by ``cpva_mbs.__version__``
through the installed metadata or, for an uninstalled source tree, from pyproject.toml; the
citation file states the same number."""
from __future__ import annotations

import importlib.metadata
import re
import tomllib
from pathlib import Path

import cpva_mbs
from cpva_mbs.core import version as version_module

ROOT = Path(__file__).resolve().parents[3]


def _pyproject_version() -> str:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["version"]


def test_package_version_is_pyprojects():
    assert cpva_mbs.__version__ == _pyproject_version()


def test_citation_file_states_the_package_version_and_license():
    text = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    versions = re.findall(r'^version:\s*"?([^"\s]+)"?\s*$', text, flags=re.MULTILINE)
    assert versions == [_pyproject_version()]
    assert re.findall(r"^license:\s*(\S+)\s*$", text, flags=re.MULTILINE) == ["MIT"]
    assert re.findall(r"^cff-version:\s*(\S+)\s*$", text, flags=re.MULTILINE) == ["1.2.0"]


def test_license_file_is_pyprojects_mit():
    license_text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["license"] == {"text": "MIT"}
    assert license_text.startswith("MIT License\n")
    assert "Copyright (c) 2026 The cpva_mbs developers" in license_text


def test_an_uninstalled_source_tree_reads_pyproject(monkeypatch):
    def not_installed(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(version_module, "version", not_installed)
    assert version_module._read_version() == _pyproject_version()


def test_no_pyproject_beside_the_package_gives_the_unknown_version(monkeypatch, tmp_path):
    package = tmp_path / "cpva_mbs" / "core"
    package.mkdir(parents=True)
    monkeypatch.setattr(version_module, "__file__", str(package / "version.py"))
    assert version_module._source_tree_version() == version_module.UNKNOWN_VERSION
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "other"\nversion = "9.9"\n')
    assert version_module._source_tree_version() == version_module.UNKNOWN_VERSION  # another project's
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "cpva_mbs"\nversion = "9.9"\n')
    assert version_module._source_tree_version() == "9.9"
