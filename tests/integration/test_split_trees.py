"""Trees of 8+ coordinates under generalized-alpha are split into several kinematic trees with
symbolic force functions, the rotor copied into each and tied to it by coordinate
constraints (cpva_mbs.run.exudyn.partition). The split changes how the equations are assembled,
not the equations: the motion equals the single-tree run (Python force function) to Newton
tolerance and an independent SciPy integration of the point-mass equations to the
integrator's error."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.run.exudyn.partition import kernel_coordinates, partition
from cpva_mbs.run.exudyn import SYMBOLIC_MAX_SIZE, solve
from cpva_mbs.mechanics import Link, TreeSystem
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.components.morphologies import PointMassGroup
from cpva_mbs.components.rotors import RigidRotor
from tests.conftest import with_contact_model
from tests.reference.pm_ode import Pendulum, simulate_reference
import pytest

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

J, RPM = 0.06, 875.0
OMEGA = RPM * math.pi / 30
# four groups of two pendula, all different (tuning, size, initial swing): no synchrony
GROUPS = [PointMassGroup(2, 0.2 + 0.05 * k, 0.06, 0.06 / (1.0 + 0.1 * k) ** 2, 0.0, 0.3 * k, 0.05 * (k - 1.5))
          for k in range(4)]


def _pm_model(end):
    return Model(RigidRotor(J, RPM), Excitation((1.0, 2.0), (5.0, 2.0), (), 0.05), tuple(GROUPS),
                 SimulationSpec(end_time=end), AnalysisSpec(steady_from=0.0), Meta(title="split test"))


def test_partition_of_the_roller_slot_trees(models_dir):
    """Each part has at most 7 coordinates, the rotor is the trunk, every link is stored once,
    and every force kernel reads and writes coordinates of its own part only."""
    for name, parts in (("cs_conv_order1", 2), ("cs_conv_orders12", 4)):
        tree = build_tree(with_contact_model(cm.load_model(models_dir / "cirelli_morphologies" / f"{name}.toml"), "penalty"))
        layout = partition(tree, SYMBOLIC_MAX_SIZE - 1)
        assert layout is not None and layout.trunk == [0] and len(layout.parts) == parts
        assert all(len(p.members) <= SYMBOLIC_MAX_SIZE - 1 for p in layout.parts)
        homes = [layout.home(i) for i in range(tree.size)]
        assert len(set(homes)) == tree.size
        assert sum(len(p.kernels) for p in layout.parts) == len(tree.forces)
        for part in layout.parts:
            for kernel in part.kernels:
                assert kernel_coordinates(tree, kernel) <= set(part.members)
            for i in part.members:  # parents are in the same part, before their children
                parent = tree.links[i].parent
                assert parent < 0 or part.local[parent] < part.local[i]


def test_partition_keeps_coupled_branches_together_or_gives_up():
    """A kernel that couples two branches puts them into one part; one that couples more
    coordinates than a part holds makes the split impossible (single tree)."""
    tree = TreeSystem()
    tree.add_link(Link("rotor", -1, "revolute_z", (0.0, 0.0), 1.0, (0.0, 0.0), 1.0))
    for k in range(8):
        tree.add_link(Link(f"p{k}", 0, "revolute_z", (0.1, 0.0), 0.1, (0.01, 0.0), 1e-4))
    tree.add_force(lambda xm, t, q, q_t: [(1, q[5] - q[1]), (5, q[1] - q[5])])
    layout = partition(tree, 7)
    (home,) = [p for p in layout.parts if 1 in p.members]
    assert 5 in home.members and len(layout.parts) == 2
    tree.add_force(lambda xm, t, q, q_t: [(k, q_t[k] * 0.0 + q[(k % 8) + 1]) for k in range(1, 9)])
    assert partition(tree, 7) is None


def test_split_trees_match_the_single_tree_and_an_independent_reference():
    """Nine coordinates (rotor and eight different point-mass pendula), generalized-alpha:
    split (symbolic forces in two trees) and single tree (Python forces) agree to Newton
    tolerance; both agree with SciPy's DOP853 on the equations of motion written from the
    Lagrangian (tests/reference/pm_ode.py) to generalized-alpha's step error."""
    end, step = 0.3, 1e-4
    tree = build_tree(_pm_model(end))
    assert tree.size == 9
    runs = [solve(tree, end_time=end, step=step, solver="generalized_alpha", split=s, newton_tolerance=1e-10)
            for s in (True, False)]
    split, single = runs
    assert split.ok and single.ok
    scale = np.abs(single.q_tt[:, 0]).max()
    assert np.abs(split.q_tt[:, 0] - single.q_tt[:, 0]).max() < 1e-8 * scale
    assert np.abs(split.q[:, 1:] - single.q[:, 1:]).max() < 1e-10
    pendula = [Pendulum(g.mass, g.pivot_radius, g.length, phi0=g.initial_swing) for g in GROUPS for _ in range(g.count)]
    t, theta, _, acc, phi = simulate_reference(J, OMEGA, pendula, (1.0, 2.0), (5.0, 2.0), 0.05, end, step)
    np.testing.assert_allclose(split.time, t, atol=1e-9)
    swing = np.ptp(phi, axis=0).min()
    assert swing > 0.02  # they do swing
    # generalized-alpha's error at 1e-4 s is ~1e-4 of the swing; a wrong coupling is O(1)
    assert np.abs(split.q[:, 1:] - phi).max() < 1e-3 * swing
    assert np.abs(split.q_tt[:, 0] - acc).max() < 1e-3 * np.abs(acc).max()


def test_split_roller_slot_run_equals_the_single_tree(models_dir):
    """The roller-slot tree (8 coordinates, pin between the two polar chains): the split run
    equals the single-tree run to Newton tolerance."""
    model = with_contact_model(cm.load_model(models_dir / "cirelli_morphologies" / "cs_conv_order1.toml"), "penalty")
    (group,) = model.absorbers
    model = replace(model, absorbers=(replace(group, initial_swing=0.05),))
    tree = build_tree(model)
    runs = [solve(tree, end_time=0.05, step=2.5e-4, solver="generalized_alpha", split=s, newton_tolerance=1e-10)
            for s in (True, False)]
    assert all(r.ok for r in runs)
    split, single = runs
    assert np.ptp(single.q[:, 1]) > 0.01  # the pendulum swings
    np.testing.assert_allclose(split.q, single.q, rtol=0, atol=1e-9)
    assert np.abs(split.q_tt[:, 0] - single.q_tt[:, 0]).max() < 1e-5 * np.abs(single.q_tt[:, 0]).max()


def test_split_into_four_trees_equals_the_single_tree_for_two_groups(models_dir):
    """Two roller-slot groups under penalty contact (15 coordinates: the rotor and two
    7-coordinate pendula, each with its pin between two polar chains) split into four trees,
    the rotor copied into each: the motion equals the single tree's (Python force function).
    Different initial swings so the groups move differently."""
    from cpva_mbs.run.exudyn import build_system

    model = with_contact_model(cm.load_model(models_dir / "cirelli_morphologies" / "cs_conv_orders12.toml"), "penalty")
    model = replace(model, absorbers=tuple(replace(g, initial_swing=0.05 * (k + 1))
                                           for k, g in enumerate(model.absorbers)))
    tree = build_tree(model)
    assert tree.size == 15
    _, _, handles = build_system(tree, split=True)
    assert len(handles["partition"].parts) == 4 and not handles["python_forces"]
    assert build_system(tree, split=False)[2]["python_forces"]
    split, single = (solve(tree, end_time=0.05, step=2.5e-4, solver="generalized_alpha", split=s,
                           newton_tolerance=1e-10) for s in (True, False))
    assert split.ok and single.ok
    swing = [i for i, link in enumerate(tree.links) if link.name.endswith(".phiA")]
    assert len(swing) == 2 and min(np.ptp(single.q[:, i]) for i in swing) > 0.05  # both pendula swing
    # Newton tolerance 1e-10: round-off is left in the coordinates (measured 4e-13; 1e-9 as
    # for the two-tree case above) and, through the stiff contact, in the accelerations
    # (measured 1.5e-8 of the rotor's: 1e-5 as above)
    np.testing.assert_allclose(split.q, single.q, rtol=0, atol=1e-9)
    assert np.abs(split.q_tt[:, 0] - single.q_tt[:, 0]).max() < 1e-5 * np.abs(single.q_tt[:, 0]).max()
