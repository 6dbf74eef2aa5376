"""Identical pendula started alike move alike (the rotor is their only coupling), so a group
can run as ONE representative whose masses, inertias and forces are x count (README: the T
and CS groups' default; ``simulate_each = true`` simulates every pendulum). The
representative is exact for that synchronous motion: %Att equals the all-pendula run's.

The reference is the all-pendula run itself, a different model of the same physics (count
bodies on their own coordinates; for the 8-pendulum CS group a kinematic tree instead of the
eliminated ODE). A point-mass group has no representative mode (every pendulum always has
its own coordinate), so for the PM case the representative is built by hand: one pendulum of
count x the mass.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODELS = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies"


def _short(name: str):
    """The paper case, 10 s: the 5 s ramp, then a steady window from 6 s."""
    model = cm.load_model(MODELS / f"{name}.toml").with_end_time(10.0)
    return replace(model, analysis=replace(model.analysis, steady_from=6.0))


def _percent(model) -> tuple[float, cm.Result]:
    run = cm.simulate(model, progress=False)
    base = cm.simulate_baseline(model, cache=False, step=run.meta["step"])
    return cm.attenuation(run, base).percent, run


@pytest.mark.parametrize("name", ["pm_order1", "t_conv_order1", "cs_conv_order1"])
def test_representative_gives_the_attenuation_of_all_pendula(name):
    model = _short(name)
    (group,) = model.absorbers
    if group.morphology == "point_mass":
        one = replace(model, absorbers=(replace(group, count=1, mass=group.count * group.mass),))
        each = model
    else:
        assert group.simulate_each is False  # the files' default: the representative
        one, each = model, replace(model, absorbers=(replace(group, simulate_each=True),))
    p_one, run_one = _percent(one)
    p_each, run_each = _percent(each)
    assert len(run_one.pendulum_labels) == 1 and len(run_each.pendulum_labels) == group.count
    # the premise: the pendula of the all-pendula run move alike (to round-off)
    swing = run_each.swing
    assert np.ptp(swing[:, 0]) > 0.05 and np.abs(swing - swing[:, :1]).max() < 1e-9
    # same physics, different assembly: round-off and, for the CS tree, the tabulated mass
    # matrix (< 1e-8 relative) are left; 1e-6 points bounds both
    assert p_one == pytest.approx(p_each, abs=1e-6)
    assert 80.0 < p_one < 100.0  # a real attenuation, not 0 = 0


def test_penalty_representative_moves_as_all_pendula(models_dir):
    """The penalty contact model scales the contact forces of its representative too: the
    divergent order-2 CS pair from a 0.05 rad swing, 0.1 s (4000 steps of generalized-alpha;
    a %Att needs a 40 s window, the motion shows the same): the representative's swing equals
    each pendulum's and the rotor acceleration the all-pendula run's."""
    model = cm.load_model(models_dir / "cirelli_morphologies" / "cs_dive_order2.toml").with_end_time(0.1)
    (group,) = model.absorbers
    group = replace(group, contact_model="penalty", initial_swing=0.05)
    one, each = (cm.simulate(replace(model, absorbers=(replace(group, simulate_each=e),)), progress=False)
                 for e in (False, True))
    assert each.swing.shape[1] == 2 and np.ptp(each.swing[:, 0]) > 0.05
    # Newton's relative tolerance (1e-6, the default) leaves ~1e-12 rad in the swing (1e-9
    # allowed) and shows at ~1e-6 in the stiff contact's accelerations (1e-5 allowed)
    np.testing.assert_allclose(each.swing, np.repeat(one.swing, 2, axis=1), rtol=0, atol=1e-9)
    scale = np.abs(each.rotor_acceleration).max()
    assert np.abs(one.rotor_acceleration - each.rotor_acceleration).max() < 1e-5 * scale
