"""Groups of 8+ pendula (Exudyn 1.13.6 aborts on symbolic vectors of 8 or more entries: a
Python force function, or for pose bodies the compiled eliminated ODE) give the same physics
as the symbolic path: identical pendula with
identical initial states move alike, so 8 pendula of mass m/4 load the rotor exactly as 2
of mass m (and inertia scaled alike)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.run.exudyn import SYMBOLIC_MAX_SIZE

pytestmark = pytest.mark.exudyn  # simulates with Exudyn


@pytest.mark.parametrize("name", ["pm_order1", "t_conv_order1"])
def test_eight_pendula_equal_two_of_four_times_the_mass(models_dir, name):
    model = cm.load_model(models_dir / "cirelli_morphologies" / f"{name}.toml").with_end_time(1.5)
    (group,) = model.absorbers
    if group.morphology == "point_mass":
        many = replace(group, count=8, mass=group.mass / 4)
    else:
        geom = replace(group.geometry, mass=group.geometry.mass / 4, inertia=group.geometry.inertia / 4)
        many = replace(group, count=8, geometry=geom, simulate_each=True)  # each on its own coordinate
    big = replace(model, absorbers=(many,))
    assert build_tree(big).size >= SYMBOLIC_MAX_SIZE, "the 8-pendulum tree must be beyond the symbolic limit"
    a, b = cm.simulate(model, progress=False), cm.simulate(big, progress=False)
    scale = np.abs(a.rotor_acceleration).max()
    # same equations; for the PM both runs are the same tree with a Python force function
    # (round-off only); for the T both run as the eliminated ODE, the two-pendulum model's
    # recorded from the fitted elimination functions (1e-10), the eight-pendulum one's compiled
    # from the exact power series: 1e-7 for that
    tol = 1e-9 if group.morphology == "point_mass" else 1e-7
    formulation = "kinematic_tree" if group.morphology == "point_mass" else "eliminated_ode"
    assert a.meta["formulation"] == b.meta["formulation"] == formulation, (a.meta["formulation"], b.meta["formulation"])
    if formulation == "eliminated_ode":
        rhs = (a.meta["right_hand_side"], b.meta["right_hand_side"])
        assert rhs == ("symbolic", "compiled"), f"2 pendula recorded, 8 compiled; got {rhs}"
    assert np.abs(a.rotor_acceleration - b.rotor_acceleration).max() < tol * scale
    assert np.abs(a.swing[:, 0] - b.swing[:, 0]).max() < 1e-9
