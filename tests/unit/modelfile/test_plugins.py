"""Installed plug-ins join through the ``cpva_mbs.plugins`` entry points: the command line
loads them before it reads a model file, so that a file naming a plug-in's morphology runs from
a shell; a plug-in that fails to import is one line and exit 2."""
from __future__ import annotations

import importlib.metadata
import sys
from pathlib import Path

import pytest

from cpva_mbs.cli import main
from cpva_mbs.modelfile import registry

MODELS = Path(__file__).resolve().parents[3] / "models"


@pytest.fixture
def entry_points(monkeypatch):
    """Stand-in for the installed distributions' entry points: ``set(name=module, ...)``."""
    found: list = []

    def fake(group=None, **_):
        return [e for e in found if e.group == group]

    monkeypatch.setattr(importlib.metadata, "entry_points", fake)

    def set_(**modules):
        found[:] = [importlib.metadata.EntryPoint(n, v, registry.PLUGIN_GROUP) for n, v in modules.items()]
    yield set_
    registry.MORPHOLOGIES.pop("toy_entry", None)
    sys.modules.pop("tests.helpers.toy_plugin", None)


def _toy_file(tmp_path: Path) -> Path:
    text = (MODELS / "cirelli_morphologies" / "pm_order1.toml").read_text()
    assert 'morphology = "point_mass"' in text
    path = tmp_path / "toy.toml"
    path.write_text(text.replace('morphology = "point_mass"', 'morphology = "toy_entry"'))
    return path


def test_an_installed_plugin_is_loaded_before_the_model_file(entry_points, tmp_path, capsys):
    model = _toy_file(tmp_path)
    entry_points()
    assert main(["design", str(model)]) == 2  # not installed: the file's morphology is unknown
    assert "toy_entry" in capsys.readouterr().err
    entry_points(toy="tests.helpers.toy_plugin")
    assert registry.load_plugins() == ["toy"]
    assert main(["design", str(model)]) == 0
    out = capsys.readouterr().out
    assert "toy_entry (TOY)" in out  # the plug-in's class, by its declared legend name


def test_a_plugin_that_fails_to_import_is_one_line_and_exit_2(entry_points, tmp_path, capsys):
    entry_points(broken="tests.helpers.no_such_plugin_module")
    assert main(["design", str(_toy_file(tmp_path))]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "plug-in 'broken' (tests.helpers.no_such_plugin_module" in err and "ModuleNotFoundError" in err
