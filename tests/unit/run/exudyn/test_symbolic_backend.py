"""The symbolic backend records the same numbers the NumPy backend computes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.run.exudyn import build_system
from cpva_mbs.run.exudyn.symbolic import SYMBOLIC, record_vector_function
from cpva_mbs.mechanics import Link, TreeSystem
from cpva_mbs.model import Excitation
from cpva_mbs.core.xmath import NUMPY, cubic_step

pytestmark = pytest.mark.exudyn  # simulates with Exudyn


def kernel(xm, t, q, q_t):
    exc = Excitation((1.0, 2.0), (5.698, 1.695), (0.1, -0.4), 5.0)
    return [
        exc.torque(xm, t, 91.6),
        cubic_step(xm, q[0], -0.5, xm.real(-2.0), 0.5, xm.real(3.0)),
        xm.where(q_t[1] > 0.2, xm.sqrt(xm.abs(q[1])), xm.minimum(q[0], q_t[1])),
        xm.atan2(q[1], q[0]),
        xm.maximum(xm.sign(q_t[0]) * xm.exp(-q[1] ** 2), xm.log(1.0 + q[0] ** 2)),
    ]


@pytest.mark.parametrize("t", [0.0, 1.3, 4.99, 7.0])
@pytest.mark.parametrize("q0, q1", [(0.3, -0.7), (-0.9, 0.25), (0.0, 1.0), (-1.0, 0.0), (-2.0, -1e-3)])
def test_symbolic_equals_numpy(t, q0, q1):
    tree = TreeSystem()
    for k in range(5):  # five coordinates, as many as the kernel returns
        tree.add_link(Link(f"l{k}", k - 1, "revolute_z", (0.0, 0.1 * k), 1.0, (0.0, 0.1), 0.01))
    container, mbs, handles = build_system(tree)
    q = [q0, q1, 0.0, 0.0, 0.0]
    q_t = [q1 * 0.5, -q0, 0.0, 0.0, 0.0]
    recorded = record_vector_function(mbs, handles["object"], "forceUserFunction", lambda tt, qq, vv: kernel(SYMBOLIC, tt, qq, vv), 5)
    got = np.array(recorded.function.Evaluate(mbs, t, 0, q, q_t))
    want = np.array([float(v) for v in kernel(NUMPY, t, np.array(q), np.array(q_t))])
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-14)


def test_cubic_step_values():
    assert cubic_step(NUMPY, -1.0, 0.0, 0.0, 2.0, 1.0) == 0.0
    assert cubic_step(NUMPY, 3.0, 0.0, 0.0, 2.0, 1.0) == 1.0
    assert cubic_step(NUMPY, 1.0, 0.0, 0.0, 2.0, 1.0) == pytest.approx(0.5)
    z = 0.3 / 2.0
    assert cubic_step(NUMPY, 0.3, 0.0, 0.0, 2.0, 1.0) == pytest.approx(z * z * (3 - 2 * z))
    with pytest.raises(ValueError):
        cubic_step(NUMPY, 0.3, 1.0, 0.0, 1.0, 1.0)
    assert math.isfinite(cubic_step(NUMPY, np.inf, 0.0, 0.0, 1.0, 1.0))
