"""``[gravity]`` (cpva_mbs.model.gravity): the field's components, its checks in the words of the
model file reader, its round trip through the model record, and what it changes in the built
tree (and that a model without it builds exactly the tree it builds without the feature).

References: g = a (cos d, sin d) written out; the reader's message format (file: field: what
was expected); the tree built from the same model without ``[gravity]``."""
from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.mechanics.gravity import gravity_kernels
from cpva_mbs.model.gravity import Gravity
from cpva_mbs.modelfile.loader import model_to_toml
from cpva_mbs.run.assembly import build_tree

MODELS = Path(__file__).resolve().parents[3] / "models"
PM = MODELS / "cirelli_morphologies" / "pm_order1.toml"
CS = MODELS / "cirelli_morphologies" / "cs_conv_order1.toml"


@pytest.mark.parametrize("direction, unit", [(-90.0, (0.0, -1.0)), (0.0, (1.0, 0.0)), (90.0, (0.0, 1.0)),
                                             (180.0, (-1.0, 0.0)), (270.0, (0.0, -1.0)), (-450.0, (0.0, -1.0))])
def test_quarter_turns_are_exact(direction, unit):
    g = Gravity(9.81, direction)
    assert g.vector == (9.81 * unit[0], 9.81 * unit[1])


def test_defaults_and_a_general_direction():
    assert Gravity().vector == (0.0, -9.80665)
    gx, gy = Gravity(3.0, 30.0).vector
    assert gx == pytest.approx(3.0 * math.cos(math.pi / 6), rel=1e-15)
    assert gy == pytest.approx(1.5, rel=1e-15)


@pytest.mark.parametrize("kwargs, field, reason", [
    ({"acceleration": -1.0}, "acceleration", "expected a number >= 0 m/s^2, got -1.0"),
    ({"acceleration": math.inf}, "acceleration", "expected a finite number m/s^2, got inf"),
    ({"direction_deg": "down"}, "direction_deg", "expected a number deg, got 'down' (str)"),
])
def test_constructor_refuses_bad_values(kwargs, field, reason):
    with pytest.raises(ModelError) as caught:
        Gravity(**kwargs)
    assert (caught.value.field, caught.value.reason) == (field, reason)


def _with_gravity(tmp_path: Path, table: str, source: Path = PM) -> Path:
    out = tmp_path / "model.toml"
    out.write_text(source.read_text() + "\n[gravity]\n" + table)
    return out


@pytest.mark.parametrize("table, message", [
    ("acceleration = -2.0\n", "gravity.acceleration: expected a number >= 0 m/s^2, got -2.0"),
    ("direction = -90.0\n", "gravity.direction: unknown field; did you mean 'direction_deg'? "
                            "(known fields here: acceleration, direction_deg)"),
    ("direction_deg = true\n", "gravity.direction_deg: expected a number deg, got True (bool)"),
])
def test_reader_names_file_and_field(tmp_path, table, message):
    path = _with_gravity(tmp_path, table)
    with pytest.raises(ModelError) as caught:
        cm.load_model(path)
    assert str(caught.value) == f"{path}: {message}"


def test_reader_defaults_and_round_trip(tmp_path):
    model = cm.load_model(_with_gravity(tmp_path, ""))
    assert model.gravity == Gravity(9.80665, -90.0)
    model = cm.load_model(_with_gravity(tmp_path, "acceleration = 1.62\ndirection_deg = -75.5\n"))
    assert model.gravity == Gravity(1.62, -75.5)
    assert cm.model_from_dict(model.to_dict()) == model
    assert cm.model_from_dict(tomllib.loads(model_to_toml(model))) == model
    back = cm.load_model(cm.save_model(model, tmp_path / "saved.toml"))
    assert back == model and back.gravity == Gravity(1.62, -75.5)
    # a stored result's model is read without the cross-checks; the field survives that too
    assert cm.model_from_dict(model.to_dict(), validate=False).gravity == model.gravity


def test_absent_section_is_weightless_and_leaves_the_record_alone():
    model = cm.load_model(PM)
    assert model.gravity is None
    assert "gravity" not in model.to_dict()  # so the content hash of every existing model stays
    with_g = replace(model, gravity=Gravity())
    assert with_g.content_hash() != model.content_hash()
    with pytest.raises(ModelError) as caught:
        replace(model, gravity=(0.0, -9.81))
    assert caught.value.field == "gravity"


def _kernel_names(tree):
    return [getattr(k, "__qualname__", type(k).__name__) for k in tree.forces]


def test_tree_without_gravity_has_none_of_it():
    model = cm.load_model(PM)
    tree = build_tree(model)
    heavy = build_tree(replace(model, gravity=Gravity()))
    assert tree.gravity is None and heavy.gravity == (0.0, -9.80665)
    added = gravity_kernels(heavy)
    assert len(added) == model.absorbers[0].count  # one per bob; the rotor's centre is on the axis
    assert len(heavy.forces) == len(tree.forces) + len(added)
    assert heavy.forces[:len(tree.forces)] != [] and _kernel_names(heavy)[:len(tree.forces)] == _kernel_names(tree)
    assert not any("gravity" in getattr(k, "__module__", "") for k in tree.forces)


def test_gravity_builds_every_pendulum():
    """A roller group that runs synchronous pendula as one representative builds each with
    gravity (their weights act at different angles), each with its weight's kernel."""
    model = cm.load_model(CS)
    group = model.absorbers[0]
    assert not group.simulate_each and group.count > 1
    plain = build_tree(model)
    heavy_model = replace(model, gravity=Gravity())
    # the model itself says so (what the hand-over and the results read), and it round-trips
    assert heavy_model.absorbers[0] == group.with_every_pendulum() and heavy_model.absorbers[0].simulate_each
    assert cm.model_from_dict(heavy_model.to_dict()) == heavy_model
    heavy = build_tree(heavy_model)
    assert len(plain.groups["swing"]) == 1
    assert len(heavy.groups["swing"]) == group.count
    assert len(gravity_kernels(heavy)) == len(heavy.bodies) == group.count
