"""Typed results: a Result carries the Model it was simulated from (``Result.model``), which a
loaded file rebuilds from its record (``meta["model"]``, read by the loader alone); group and
pendulum labels are made by one function (:mod:`cpva_mbs.model.labels`) and looked up in the
model, never read back with a regular expression; a driveline's main orders are the rotor's
own answer (``Rotor.engine_orders``)."""
from __future__ import annotations

import ast
import dataclasses
import json
import logging
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.model.labels import group_index, group_label, groups, pendula, pendulum_label
from cpva_mbs.run.assembly import build_tree
from cpva_mbs.run.results import Result

ROOT = Path(__file__).resolve().parents[3]
PACKAGE = ROOT / "cpva_mbs"
MODELS = ROOT / "models"

READER = "cpva_mbs/run/results/result_io.py"
"""The one module that reads a result's ``meta["model"]``: the file reader rebuilding Result.model."""


# -- meta["model"] is read by the loader alone ---------------------------------------------------
def _is_meta(node: ast.AST) -> bool:
    """``meta``, ``<anything>.meta`` or ``<anything>["meta"]`` (a file header's)."""
    if isinstance(node, ast.Subscript):
        return isinstance(node.slice, ast.Constant) and node.slice.value == "meta"
    if isinstance(node, ast.Attribute):
        return node.attr == "meta"
    return isinstance(node, ast.Name) and node.id == "meta"


def meta_model_reads(source: str) -> list[int]:
    """Lines of ``source`` that read ``meta["model"]`` or ``meta.get("model")`` (a ``meta``
    name, a ``.meta`` attribute or a ``["meta"]`` item); a store (``meta["model"] = ...``) is no
    read."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if (isinstance(node, ast.Subscript) and _is_meta(node.value) and isinstance(node.slice, ast.Constant)
                and node.slice.value == "model" and isinstance(node.ctx, ast.Load)):
            lines.append(node.lineno)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "get"
              and _is_meta(node.func.value) and node.args and isinstance(node.args[0], ast.Constant)
              and node.args[0].value == "model"):
            lines.append(node.lineno)
    return sorted(lines)


_RE_FUNCTIONS = {"compile", "match", "fullmatch", "search", "sub", "subn", "findall", "finditer", "split"}


def label_regexes(source: str) -> list[int]:
    """Lines of ``source`` that call a :mod:`re` function with a pattern holding a bracketed
    number (``\\[`` then ``\\d``): the shape of a group label, ``"<morphology>[<g>]"``."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in _RE_FUNCTIONS
                and isinstance(node.func.value, ast.Name) and node.func.value.id == "re" and node.args
                and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            pattern = node.args[0].value
            at = pattern.find("\\[")
            if at >= 0 and "\\d" in pattern[at:]:
                lines.append(node.lineno)
    return sorted(lines)


def _scan(check) -> dict[str, list[int]]:
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        hits = check(path.read_text(encoding="utf-8"))
        if hits:
            found[path.relative_to(ROOT).as_posix()] = hits
    return found


def test_no_module_but_the_loader_reads_meta_model():
    found = _scan(meta_model_reads)
    assert set(found) == {READER}, found
    assert len(found[READER]) == 1  # stored_model, once


def test_no_module_parses_a_label_with_a_regular_expression():
    assert _scan(label_regexes) == {}


def test_the_scans_find_what_they_look_for():
    """Each scan finds a read of ``meta["model"]`` and a label regex in a source that has them,
    and leaves stores, other keys and other patterns alone."""
    source = '''import re
def f(result, meta):
    ramp = result.meta["model"]["excitation"]["ramp_time"]
    tables = (meta.get("model") or {}).get("absorbers")
    meta["model"] = {}
    other = meta["model_path"], result.meta.get("title")
    header = json.loads(text)["meta"].get("model")
    group = re.compile(r"^(?P<m>[A-Za-z_]+)\\[(?P<g>\\d+)\\]$")
    unit = re.sub(r"\\^(-?\\d+)", "", "rad/s^2")
    return re.match(r"^(?P<head>.+\\[(?P<group>\\d+)\\])\\.0$", "x")
'''
    assert meta_model_reads(source) == [3, 4, 7]
    assert label_regexes(source) == [8, 10]


# -- Result.model --------------------------------------------------------------------------------
def _small_model() -> cm.Model:
    model = cm.load_model(MODELS / "cirelli_morphologies" / "pm_orders12.toml").with_end_time(0.2)
    return dataclasses.replace(model, analysis=dataclasses.replace(model.analysis, steady_from=0.1))


@pytest.mark.exudyn  # simulates with Exudyn
def test_a_simulated_and_a_loaded_result_carry_an_equal_model(tmp_path):
    model = _small_model()
    run = cm.simulate(model, progress=False)
    assert run.model == model
    for result in (run, run.compact()):
        back = cm.load_result(result.save(tmp_path / "r.npz"))
        assert back.model == model and back.model is not model
        assert back.model.path == model.path  # the file it was read from (meta["model_path"])
        assert back.meta == json.loads(json.dumps(result.meta))  # the record stays in the file
    assert "model=" not in repr(run)
    # the model decides what the analyses read: the ramp from its excitation
    base = cm.simulate_baseline(model, progress=False, cache=False)
    assert cm.attenuation(back, base).ramp_time == model.excitation.ramp_time


def _synthetic(meta: dict, model=None) -> Result:
    t = np.linspace(0.0, 1.0, 5)
    q = np.column_stack([t, 0.1 * t])
    channels = {"rotor": {"terms": [[0, 1.0]], "unit": "rad"}, "point_mass[0].0": {"terms": [[1, 1.0]], "unit": "rad"}}
    return Result(t, q, np.zeros_like(q), np.zeros_like(q), list(channels), channels,
                  {"swing": ["point_mass[0].0"]}, meta, model=model)


def test_a_file_without_a_readable_model_loads_without_one(tmp_path, caplog):
    """A file that records no model loads with ``model=None``; one whose record this version
    does not read (here: a table without its rotor) too, with a warning naming the file; the
    histories and ``meta`` load all the same."""
    assert cm.load_result(_synthetic({"status": "complete"}).save(tmp_path / "none.npz")).model is None
    path = _synthetic({"status": "complete", "model": {"absorbers": []}}).save(tmp_path / "old.npz")
    with caplog.at_level(logging.WARNING, logger="cpva_mbs"):
        back = cm.load_result(path)
    assert back.model is None and back.meta["model"] == {"absorbers": []}
    np.testing.assert_array_equal(back.swing[:, 0], 0.1 * np.linspace(0.0, 1.0, 5))
    (record,) = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert str(path) in record.getMessage() and "rotor: missing required field" in record.getMessage()


def test_a_stored_model_that_fails_the_cross_checks_is_rebuilt(tmp_path):
    """A model built in code may run without meeting Model.validate (here: a steady window that
    starts after the end); its file's record still rebuilds it, with the same fields."""
    model = _small_model()
    model = dataclasses.replace(model, analysis=dataclasses.replace(model.analysis, steady_from=5.0))
    with pytest.raises(cm.ModelError, match="steady_from"):
        model.validate()
    path = _synthetic({"status": "complete", "model": model.to_dict()}, model).save(tmp_path / "r.npz")
    assert cm.load_result(path).model == model


def test_pendula_are_looked_up_in_the_model():
    model = _small_model()
    run = _synthetic({"status": "complete"}, model)
    found = run.pendulum("point_mass[1].1")
    assert (found.group, found.index, found.group_label) == (1, 1, "point_mass[1]")
    assert found.absorber is model.absorbers[1]
    assert list(run.pendula) == ["point_mass[0].0", "point_mass[0].1", "point_mass[1].0", "point_mass[1].1"]
    with pytest.raises(KeyError, match=r"no pendulum 'point_mass\[2\]\.0' in the result's model; its pendula: "
                                       r"point_mass\[0\]\.0, point_mass\[0\]\.1, point_mass\[1\]\.0"):
        run.pendulum("point_mass[2].0")
    with pytest.raises(KeyError, match=r"the result holds no model"):
        _synthetic({"status": "complete"}).pendulum("point_mass[0].0")
    assert _synthetic({}).pendula == {}


# -- labels: made once, looked up --------------------------------------------------------------
SHIPPED = ["cirelli_morphologies/pm_orders12.toml", "cirelli_morphologies/t_conv_orders12.toml",
           "cirelli_morphologies/cs_conv_orders12.toml", "robust_design/rp_unison_tuned.toml",
           "robust_design/pm_unison_tuned.toml", "mall_dmf_cpva/seed_dmf_cpva.toml"]


@pytest.mark.parametrize("name", SHIPPED)
def test_the_built_labels_are_the_label_functions_and_look_up_to_their_group(name):
    """Every swing channel a model builds (each morphology's own build) is named by
    ``pendulum_label(group_label(morphology, g), k)``, and the lookup gives back that group and
    pendulum; every other channel and link of a group starts with its label."""
    model = cm.load_model(MODELS / name)
    tree = build_tree(model)
    made = [pendulum_label(group_label(group.morphology, g), k)
            for g, group in enumerate(model.absorbers)
            for k in range(group.count if getattr(group, "simulate_each", True) else 1)]
    assert list(tree.groups["swing"]) == made
    known = pendula(model)
    for label in made:
        pendulum = known[label]
        assert pendulum.absorber is model.absorbers[pendulum.group]
        assert pendulum.label == label == pendulum_label(model.group_label(pendulum.group), pendulum.index)
        assert group_index(model, label) == pendulum.group
    assert list(groups(model)) == [model.group_label(g) for g in range(len(model.absorbers))]
    # every group's links (a roller's, a four-bar's) are found under their group's label
    assert {group_index(model, link.name) for link in tree.links} - {None} == set(range(len(model.absorbers)))
    assert group_index(model, "rotor") is None and group_index(model, f"{model.group_label(0)}x") is None


def test_a_group_index_of_ten_is_not_group_one():
    model = cm.Model(cm.RigidRotor(0.06, 875.0), cm.Excitation((1.0,), (1.0,)),
                     tuple(cm.PointMassGroup(1, 0.1, 0.03, 0.01, angle_offset=0.3 * g) for g in range(11)))
    assert group_index(model, "point_mass[10].0.x") == 10 and group_index(model, "point_mass[1].0") == 1


# -- a driveline's main orders: one computation, the rotor's -----------------------------------
def test_the_run_up_tracks_the_orders_the_driveline_declares():
    """A four-stroke fires n_cyl / 2 times per revolution: the run-up analysis tracks the
    orders the rotor declares (``Rotor.engine_orders``), n/2 and n for its n cylinders."""
    from cpva_mbs.analysis.run_up_tracking import excitation_orders

    model = cm.load_model(MODELS / "operating_range" / "driveline_run_up.toml")
    cylinders = len(model.rotor.engine.firing_order)
    assert cylinders == 4
    assert excitation_orders(model, "run-up") == model.rotor.engine_orders() == (2.0, 4.0)
    plain = cm.load_model(MODELS / "cirelli_morphologies" / "pm_orders12.toml")
    assert plain.rotor.engine_orders() is None and excitation_orders(plain, "run-up") == (1.0, 2.0)
