"""The pose bodies' weights in the compiled eliminated ODE
(:class:`cpva_mbs.run.exudyn.reduced.CompiledAccelerations`): the right-hand side with the
:class:`~cpva_mbs.mechanics.gravity.BodyWeight` kernels evaluated in the Numba loop equals the
same right-hand side with those kernels called from Python (wrapped, so that the adapter
cannot see that they are data), at states off rest, on a rigid rotor (carrier angle one
coordinate) and on a DMF's secondary (two). Both evaluate the same expressions in the same
order, with the libm's sine and cosine; only the place where the viscous damping is
subtracted may differ, so they agree to round-off (tolerance 4e-16 of the largest entry,
measured 0: the same floats). The weight's share is checked to be there (the zero field
changes the accelerations at order one), so a kernel that dropped it would fail.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.mechanics.gravity import BodyWeight
from cpva_mbs.run.assembly import build_tree

MODELS = Path(__file__).resolve().parents[4] / "models"


def _model(dmf: bool, g: float):
    cs = cm.load_model(MODELS / "cirelli_morphologies" / "cs_conv_order2.toml").to_dict()
    d = cm.load_model(MODELS / "mall_dmf_cpva" / "seed_dmf_cpva.toml").to_dict() if dmf else cs
    d["absorbers"] = cs["absorbers"]
    d["absorbers"][0].update(count=8, contact_model="rolling", angle_offset_deg=7.0)
    d["gravity"] = {"acceleration": g, "direction_deg": -60.0}
    return cm.model_from_dict(d)


def _wrapped(tree):
    tree.forces = [(lambda k: (lambda xm, t, q, q_t: k(xm, t, q, q_t)))(k) for k in tree.forces]
    return tree


@pytest.mark.parametrize("dmf", [False, True])
def test_compiled_weights_equal_the_python_kernels(dmf):
    from cpva_mbs.run.exudyn.reduced import CompiledAccelerations

    model = _model(dmf, 9.80665)
    tree = build_tree(model)
    assert sum(isinstance(k, BodyWeight) for k in tree.forces) == 8
    assert len(tree.channels["rotor"].terms) == (2 if dmf else 1)
    compiled = CompiledAccelerations(tree)
    assert not any(isinstance(k, BodyWeight) for k in compiled._kernels)  # evaluated in the kernel
    python = CompiledAccelerations(_wrapped(build_tree(model)))
    weightless = CompiledAccelerations(build_tree(_model(dmf, 0.0)))
    rng = np.random.default_rng(5)
    speed = model.rotor.speed
    for t in (0.013, 0.4, 2.7):
        q = rng.uniform(-0.3, 0.3, tree.size)
        q[0] = rng.uniform(-7.0, 7.0)  # the carrier at any angle
        v = rng.uniform(-20.0, 20.0, tree.size)
        v[0] = speed + rng.uniform(-5.0, 5.0)
        got, want = compiled(t, q, v), python(t, q, v)
        scale = np.abs(want).max()
        assert np.max(np.abs(got - want)) <= 4e-16 * scale, (got - want, want)
        off = np.abs(weightless(t, q, v) - want)
        swings = [b.coordinate for b in tree.bodies]
        assert np.min(off[swings]) > 1e-3 * np.abs(want[swings]).max()  # each body feels its weight
