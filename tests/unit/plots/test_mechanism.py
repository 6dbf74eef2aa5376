"""Mechanism drawings (cpva_mbs.plots.mechanism): every shipped model draws, the drawn artists are
the morphologies' shapes at true scale in mm, the ground frame turns them by the rotor angle,
rollers take the colours of their contact states, a stored result's pose is its swing channels,
and ``design --out`` draws the central pose and both swing limits. References written here
(closed-form poses, rotations), not taken from the drawing code."""
from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

import cpva_mbs as cm  # noqa: E402
from cpva_mbs.contact.states import IMPACT, LIFTED, ROLLING, SLIDING  # noqa: E402
from cpva_mbs.plots.mechanism import (STATE_COLOURS, mechanism_artists, model_shapes, plot_mechanism,  # noqa: E402
                                      pose_from_result, setup_mechanism_axes)
from cpva_mbs.run.results import Result  # noqa: E402
from tests.conftest import MODELS, ROOT  # noqa: E402

CS = MODELS / "cirelli_morphologies" / "cs_conv_order1.toml"
PM = MODELS / "cirelli_morphologies" / "pm_order1.toml"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _shipped_models() -> list[Path]:
    """Every model file under models/ (study files, with a [study] table, are not models)."""
    return sorted(p for p in MODELS.glob("**/*.toml") if "study" not in tomllib.loads(p.read_text()))


def _rollers(ax) -> list[Circle]:
    return [p for p in ax.patches if isinstance(p, Circle) and p.get_zorder() == 6]


def test_every_shipped_model_draws_in_every_frame_and_at_its_swing_limits():
    models = _shipped_models()
    assert len(models) >= 30
    for path in models:
        model = cm.load_model(path)
        fig = plot_mechanism(model, contact_states={})
        ax = fig.axes[0]
        assert len(ax.patches) + len(ax.lines) == len(model_shapes(model)), path
        assert ax.get_xlabel() == "x (mm)" and ax.get_aspect() == 1.0
        limits = {i: [g.swing_limit()] for i, g in enumerate(model.absorbers) if g.swing_limit() is not None}
        plot_mechanism(model, limits, frame="ground", rotor_angle=1.0)
        plt.close("all")


def test_point_mass_bobs_are_drawn_in_mm_at_the_pose():
    model = cm.load_model(PM)
    table = tomllib.loads(PM.read_text())["absorbers"][0]
    r, swings = table["pivot_radius"], [0.4, -0.9]
    rho = table["length"] if "length" in table else r / table["tuning_order"] ** 2
    ax = plot_mechanism(model, {0: swings}).axes[0]
    bobs = [p for p in ax.patches if isinstance(p, Circle) and p.get_zorder() == 4]
    assert len(bobs) == 2
    for k, (bob, phi) in enumerate(zip(bobs, swings)):
        ang = math.pi * k  # two pendula, opposite
        pivot = r * np.array([-math.sin(ang), math.cos(ang)])
        expected = pivot + rho * np.array([-math.sin(ang + phi), math.cos(ang + phi)])
        assert np.allclose(bob.center, 1e3 * expected, atol=1e-12)


def test_ground_frame_turns_every_shape_by_the_rotor_angle():
    model = cm.load_model(CS)
    state = {0: [0.1]}
    fig, (a, b) = plt.subplots(1, 2)
    rotor = mechanism_artists(a, model, state, frame="rotor", rotor_angle=0.7)  # ignored in the rotor frame
    ground = mechanism_artists(b, model, state, frame="ground", rotor_angle=0.7)
    assert len(rotor) == len(ground) == len(model_shapes(model, state))
    c, s = math.cos(0.7), math.sin(0.7)
    turn = np.array([[c, -s], [s, c]])
    for x, y in zip(rotor, ground):
        if isinstance(x, Circle):
            assert np.allclose(turn @ np.array(x.center), y.center, atol=1e-9)
        elif hasattr(x, "get_xy"):
            assert np.allclose(x.get_xy() @ turn.T, y.get_xy(), atol=1e-9)
        else:
            assert np.allclose(np.column_stack([x.get_xdata(), x.get_ydata()]) @ turn.T,
                               np.column_stack([y.get_xdata(), y.get_ydata()]), atol=1e-9)


def test_rollers_take_the_colour_of_their_contact_state():
    model = cm.load_model(CS)
    group = model.absorbers[0]
    assert not group.simulate_each  # one representative: pendulum 0's states stand for every pendulum
    states = {"roller_slot[0].0.A": float(SLIDING), "roller_slot[0].0.B": float(IMPACT)}
    ax = plot_mechanism(model, contact_states=states).axes[0]
    rollers = _rollers(ax)
    assert len(rollers) == 2 * group.count
    for k in range(group.count):
        a, b = rollers[2 * k], rollers[2 * k + 1]
        assert a.get_facecolor() == to_rgba(STATE_COLOURS[SLIDING])
        assert b.get_facecolor() == to_rgba(STATE_COLOURS[IMPACT])
    # every pendulum its own: with simulate_each only the named roller is coloured
    each = cm.replace_path(model, "absorbers.0.simulate_each", True)
    ax = plot_mechanism(each, contact_states={"roller_slot[0].3.B": LIFTED, "roller_slot[0].0.A": ROLLING}).axes[0]
    faces = [r.get_facecolor() for r in _rollers(ax)]
    assert faces[7] == to_rgba(STATE_COLOURS[LIFTED]) and faces[0] == to_rgba(STATE_COLOURS[ROLLING])
    assert all(f == to_rgba("white") for i, f in enumerate(faces) if i not in (0, 7))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"roller rolling", "roller sliding", "roller lifted", "roller impact"} <= set(labels)
    with pytest.raises(ValueError, match=r"contact_states: expected codes \[0, 1, 2, 3\]"):
        plot_mechanism(model, contact_states={"roller_slot[0].0.A": 7})


@pytest.mark.parametrize("kwargs, message", [
    ({"state": {1: [0.0]}}, "state: expected group indices 0 .. 0 as keys, got 1"),
    ({"state": {0: [0.1, 0.2]}}, r"state: group 0 \(roller_slot, 8 pendula\): expected 8 swings \(or 1 for all\), got 2"),
    ({"frame": "inertial"}, "frame: expected one of rotor, ground, got 'inertial'"),
    ({"frame": "ground", "rotor_angle": math.inf}, "rotor_angle: expected a finite angle"),
])
def test_bad_arguments_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        plot_mechanism(cm.load_model(CS), **kwargs)


def _synthetic_result(names: list[str], q: np.ndarray, model=None) -> Result:
    channels = {n: {"terms": [[j, 1.0]], "unit": "rad"} for j, n in enumerate(names)}
    zeros = np.zeros_like(q)
    return Result(np.arange(len(q), dtype=float), q, zeros, zeros, list(names), channels, {"swing": list(names)}, {},
                  model=model)


def test_pose_of_a_representative_result_sets_every_pendulum():
    q = np.array([[0.0], [0.05], [-0.12]])
    model = cm.load_model(CS)
    result = _synthetic_result(["roller_slot[0].0"], q, model)
    assert pose_from_result(result, 2) == {0: [-0.12]}
    assert pose_from_result(result, -1) == {0: [-0.12]}
    shapes = model_shapes(model, pose_from_result(result, 2))
    expected = model_shapes(model, {0: [-0.12] * 8})
    rollers = [s.centre for s in shapes if s.role == "roller"]
    assert np.allclose(rollers, [s.centre for s in expected if s.role == "roller"], atol=0)
    for bad in (3, -4, 1.5, True):
        with pytest.raises(ValueError, match=r"index: expected a sample index -3 .. 2 of the result"):
            pose_from_result(result, bad)
    # a swing channel is a pendulum of the result's model, looked up, never read from its name
    with pytest.raises(ValueError, match=r"swing channel 'roller_slot\[1\]\.0' is no pendulum of the result's model"):
        pose_from_result(_synthetic_result(["roller_slot[1].0"], q, model), 0)
    with pytest.raises(ValueError, match=r"no pendulum of a result without a model"):
        pose_from_result(_synthetic_result(["roller_slot[0].0"], q), 0)


@pytest.mark.exudyn
def test_pose_from_a_simulated_point_mass_run_is_its_swings():
    model = cm.replace_path(cm.load_model(PM), "absorbers.0.initial_swing", 0.3)
    model = cm.replace_path(model, "analysis.steady_from", 0.02).with_end_time(0.05)
    run = cm.simulate(model)
    assert run.swing.shape[1] == 2
    for index in (0, len(run.time) // 2, len(run.time) - 1):
        pose = pose_from_result(run, index)
        assert list(pose) == [0] and np.array_equal(pose[0], run.swing[index])
    assert abs(run.swing[-1, 0] - 0.3) > 1e-3  # the pendula moved: the pose is the sample's, not the start's
    for small in (run.compact(),):
        assert pose_from_result(small, len(small.time) - 1) == {0: list(small.swing[-1])}


def test_design_writes_the_mechanism_at_its_central_pose_and_both_limits(tmp_path, capsys, monkeypatch):
    """The figure holds each roller three times: at the central pose (opaque) and at both slot
    ends (faded), each on the path at link A's angle pi/2 - alpha +- travel (docs/theory.md §3)."""
    from matplotlib.figure import Figure

    from cpva_mbs.cli import main

    drawn = {}
    original = Figure.savefig

    def record(fig, path, *args, **kwargs):
        drawn[Path(path).name] = [(np.array(p.center), p.get_alpha()) for p in _rollers(fig.axes[0])]
        return original(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", record)
    assert main(["design", str(CS), "--out", str(tmp_path)]) == 0
    printed = re.findall(r"^written: (.+)$", capsys.readouterr().out, flags=re.M)
    figure = tmp_path / "cs_conv_order1_mechanism.png"
    assert str(figure) in printed and figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rollers = drawn[figure.name]
    table = tomllib.loads(CS.read_text())["absorbers"][0]
    count, travel = table["count"], table.get("max_swing", 0.3)
    assert len(rollers) == 3 * 2 * count
    r, lk = table["chord_distance"], table["link_length"]
    a = r * math.tan(0.5 * math.radians(table["chord_angle_deg"]))
    faded = [c for c, alpha in rollers if alpha < 1.0]
    for beta in (-travel, travel):
        phi = 0.5 * math.pi - math.radians(table["link_angle_deg"]) + beta
        joint = np.array([-a, r]) + lk * np.array([math.cos(phi), math.sin(phi)])
        for k in range(count):
            ang = 2 * math.pi * k / count
            want = 1e3 * np.array([math.cos(ang) * joint[0] - math.sin(ang) * joint[1],
                                   math.sin(ang) * joint[0] + math.cos(ang) * joint[1]])
            assert min(np.hypot(*(c - want)) for c in faded) < 1e-6, (beta, k)


def test_axes_hold_the_rotor_in_any_rotation():
    model = cm.load_model(MODELS / "mall_dmf_cpva" / "seed_dmf_cpva.toml")
    fig, ax = plt.subplots()
    setup_mechanism_axes(ax, model, frame="ground", contact_states=None)
    reach = max(s.extent() for s in model_shapes(model)) * 1e3
    assert ax.get_xlim() == ax.get_ylim() and -ax.get_xlim()[0] == ax.get_xlim()[1] > reach
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "DMF primary, arc springs" in labels and not any(t.startswith("roller ") for t in labels)


def test_api_doc_mechanism_block_runs(monkeypatch):
    """docs/api.md's mechanism example runs as written."""
    text = (ROOT / "docs" / "api.md").read_text()
    block = text.split("## Mechanism drawings\n", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(ROOT)
    namespace: dict = {}
    exec(compile(block, "api.md", "exec"), namespace)
    assert namespace["fig"].axes[0].get_xlabel() == "x (mm)"


def test_readme_shows_the_still_the_example_draws():
    """The README's tour shows docs/mechanism_cs_conv_order1.png, which examples/draw_mechanism.py
    writes (tests/integration/test_examples_run.py runs it and checks its drawing)."""
    readme = (ROOT / "README.md").read_text()
    assert "](docs/mechanism_cs_conv_order1.png)" in readme
    assert "python examples/draw_mechanism.py --out docs" in readme
    still = ROOT / "docs" / "mechanism_cs_conv_order1.png"
    assert still.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
