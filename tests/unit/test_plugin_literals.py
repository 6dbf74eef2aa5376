"""A morphology or rotor is a plug-in: its name is written only in its own module and in the
registry (cpva_mbs/modelfile/registry.py), and everything other layers ask it is declared on the
AbsorberGroup and Rotor base classes (docs/extending.md).

The scan reads every module of the package with :mod:`ast` and lists each string constant of
code (docstrings excluded) that is a shipped kind's name or quotes one (``'type = "dmf"'``);
the check is shown to fail on a source that branches on a name. A toy morphology defined here,
outside the package, joins through one registry line and its declared properties reach the
model reader, the figures, the run-up events and the linear model."""
from __future__ import annotations

import ast
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "cpva_mbs"

KINDS = ("point_mass", "trapezoidal", "roller_slot", "roller_path", "rigid", "dmf", "driveline")
"""The names of the shipped morphologies and rotor types."""

OWN_PLACES = ("cpva_mbs/components/morphologies/", "cpva_mbs/components/rotors/", "cpva_mbs/modelfile/registry.py")
"""Where the names belong: the morphologies' and rotors' own modules (with their bases) and
the registry."""

KNOWN = {
    ("cpva_mbs/modelfile/loader.py", "rigid"): 1,  # DEFAULT_ROTOR_TYPE: [rotor] type when a table gives none
}
"""(file, constant) -> how often it is written: the constants that equal a kind's name but are
no branch on a kind."""

def _docstrings(tree: ast.AST) -> set[int]:
    """ids of the docstring constants: a module's, class's or function's first statement and
    every bare string statement (an attribute's docstring)."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            found.add(id(node.value))
    return found


def kind_literals(source: str) -> list[tuple[int, str]]:
    """(line, text) of each string constant of code in ``source`` that is a kind's name or
    quotes one."""
    tree = ast.parse(source)
    docs = _docstrings(tree)
    hits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            text = node.value
            if text in KINDS or any(f'"{k}"' in text or f"'{k}'" in text for k in KINDS):
                hits.append((node.lineno, text))
    return sorted(hits)


@functools.lru_cache(maxsize=1)
def _package_literals() -> dict[str, list[tuple[int, str]]]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith(OWN_PLACES):
            continue
        hits = kind_literals(path.read_text(encoding="utf-8"))
        if hits:
            out[rel] = hits
    return out


def test_no_kind_name_outside_its_module_and_the_registry():
    found = _package_literals()
    counts: dict[tuple[str, str], int] = {}
    stray = []
    for rel, hits in found.items():
        for line, text in hits:
            if (rel, text) in KNOWN:
                counts[rel, text] = counts.get((rel, text), 0) + 1
            else:
                stray.append(f"{rel}:{line}: {text!r}")
    assert not stray, "kind names outside their modules and the registry:\n" + "\n".join(stray)
    assert counts == KNOWN


def test_the_scan_finds_a_branch_on_a_name_and_skips_docstrings():
    source = '''"""Module text naming "roller_slot" for the reader."""
LIMIT = 0.3
"""A slot end of a "roller_slot" group (an attribute docstring)."""


def kind(group):
    """Docstring: ``"roller_path"``."""
    if group.morphology == "roller_slot":  # a comment "point_mass"
        return 'needs [rotor] type = "driveline"'
    return f"{group.morphology}: other"
'''
    assert kind_literals(source) == [(8, "roller_slot"), (9, 'needs [rotor] type = "driveline"')]


# -- a toy morphology from outside the package ---------------------------------------------------
from cpva_mbs.modelfile.registry import MORPHOLOGIES, register_morphology  # noqa: E402
from cpva_mbs.components.morphologies import PointMassGroup  # noqa: E402

TOY = "toy_pendulum"
TOY_LIMIT = 0.5  # rad: the toy's declared stop


@dataclass(frozen=True)
class ToyPendulumGroup(PointMassGroup):
    """A point-mass pendulum under another name, with every declared property of its own."""

    morphology: ClassVar[str] = TOY
    short_name: ClassVar[str | None] = "TOY"
    limit_kind: ClassVar[str] = "slot_end"
    limit_name: ClassVar[str] = "toy stop"
    linear_coordinate: ClassVar[str] = "toy rod angle"

    def swing_limit(self) -> float:
        return TOY_LIMIT


@pytest.fixture
def toy():
    """The toy registered under its name, and unregistered afterwards."""
    assert TOY not in MORPHOLOGIES
    register_morphology(ToyPendulumGroup)
    yield ToyPendulumGroup
    MORPHOLOGIES.pop(TOY)


PIVOT, LENGTH = 0.03621, 0.02  # m: a point mass of order sqrt(r'/rho) = 1.3455


def _toy_model_dict(count: int = 2) -> dict:
    return {"meta": {"title": "toy"},
            "rotor": {"type": "rigid", "inertia": 0.06, "speed_rpm": 875.0},
            "excitation": {"orders": [1.5], "amplitudes": [5.0]},
            "absorbers": [{"morphology": TOY, "count": count, "mass": 0.5, "pivot_radius": PIVOT, "length": LENGTH}],
            "simulation": {"end_time": 3.0}}


def test_a_toy_morphology_loads_from_a_model_dict_and_round_trips(toy):
    from cpva_mbs.modelfile import model_from_dict

    model = model_from_dict(_toy_model_dict())
    (group,) = model.absorbers
    assert type(group) is toy and group.count == 2 and group.length == LENGTH
    assert model.group_label(0) == "toy_pendulum[0]"
    assert model.to_dict()["absorbers"][0]["morphology"] == TOY
    assert model_from_dict(model.to_dict()) == model
    assert group.design().linear_order == pytest.approx(math.sqrt(PIVOT / LENGTH), rel=1e-12)


def test_the_toys_declared_properties_reach_the_figures_events_and_linear_model(toy):
    from cpva_mbs.analysis.linear.whole_model import linear_system
    from cpva_mbs.analysis.run_up import RunUpOrders, limit_events
    from cpva_mbs.model.labels import groups
    from cpva_mbs.modelfile import model_from_dict
    from cpva_mbs.plots.common import limit_name, pendulum_traces, short_name
    from cpva_mbs.plots.run_up import plot_run_up_swing

    model = model_from_dict(_toy_model_dict())
    assert short_name("toy_pendulum[0]") == "TOY" and limit_name(TOY) == "toy stop"
    # the legend's name and tuning order (the point mass's sqrt(r'/rho), inherited)
    swing = np.column_stack([np.sin(np.linspace(0, 6, 50)), 2.0 * np.sin(np.linspace(0, 6, 50))])
    traces = pendulum_traces(["toy_pendulum[0].0", "toy_pendulum[0].1"], swing, model)
    assert [t.label for t in traces] == [f"pendulum {k} (TOY, order {math.sqrt(PIVOT / LENGTH):.4g})" for k in (1, 2)]
    # a run-up event of the toy's declared kind, in its words
    time, speed = np.linspace(1.0, 10.0, 10), np.linspace(600.0, 1500.0, 10)
    (event,) = limit_events(time, speed, {"toy_pendulum[0]": 0.1 * np.arange(10)}, {"toy_pendulum[0]": TOY_LIMIT},
                            groups(model))
    assert event.kind == "slot_end" and event.time == time[5]
    assert event.message.startswith("toy_pendulum[0] reaches its toy stop (max |swing| 0.5 rad >= 0.5 rad)")
    # the run-up figure's limit line
    orders = RunUpOrders(speed, time, (1.5,), np.ones((10, 1)), 0.1 * np.arange(10), 8.0, "toy", None,
                         {"toy_pendulum[0]": 0.1 * np.arange(10)}, {"toy_pendulum[0]": TOY_LIMIT}, groups(model))
    ax = plot_run_up_swing(orders)
    assert "TOY group 0: toy stop 0.5 rad" in [t.get_text() for t in ax.get_legend().get_texts()]
    # the linear model's coordinate descriptions
    system = linear_system(model)
    described = [d for d in system.dof_descriptions if "toy_pendulum group 0" in d]
    assert len(described) == 2 and all("toy rod angle relative to the carrier" in d and ", rad (" in d
                                       for d in described)


@pytest.mark.exudyn
def test_the_toy_simulates_and_its_swing_figure_draws_its_stop(toy):
    import cpva_mbs as cm
    from cpva_mbs.plots.results import plot_swing

    model = cm.model_from_dict(_toy_model_dict(count=1))
    run = cm.simulate(model)
    assert run.ok and run.pendulum_labels == ["toy_pendulum[0].0"]
    assert run.meta["swing_limits"] == {"toy_pendulum[0]": TOY_LIMIT}
    fig = plot_swing(run)
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert "TOY group 0: toy stop ±0.5 rad" in labels
    lines = [line for ax in fig.axes for line in ax.lines if line.get_gid() == "limit:toy_pendulum[0]"]
    assert sorted(float(line.get_ydata()[0]) for line in lines) == [-TOY_LIMIT, TOY_LIMIT]


@pytest.mark.exudyn
def test_the_example_of_docs_extending_md_is_the_toy_and_runs(capsys):
    """docs/extending.md's one Python block defines this file's toy (same declared properties),
    registers it, loads, simulates and draws a model of it."""
    import re

    import matplotlib.pyplot as plt

    text = (ROOT / "docs" / "extending.md").read_text(encoding="utf-8")
    (block,) = re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)
    assert TOY not in MORPHOLOGIES
    namespace: dict = {"__name__": "docs_extending_example"}
    try:
        exec(compile(block, "docs/extending.md", "exec", dont_inherit=True), namespace)  # a script of its own
        example = MORPHOLOGIES[TOY]
    finally:
        MORPHOLOGIES.pop(TOY, None)
        plt.close("all")
    assert example is namespace["ToyPendulumGroup"] and issubclass(example, PointMassGroup)
    declared = ("morphology", "short_name", "swing_unit", "limit_kind", "limit_name", "linear_coordinate")
    assert [getattr(example, a) for a in declared] == [getattr(ToyPendulumGroup, a) for a in declared]
    assert namespace["model"].absorbers[0].swing_limit() == TOY_LIMIT and namespace["run"].ok
    assert capsys.readouterr().out == f"toy_pendulum[0] {round(math.sqrt(PIVOT / LENGTH), 4)}\n"
