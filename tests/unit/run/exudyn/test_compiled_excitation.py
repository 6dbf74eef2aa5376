"""The excitation as data (:class:`cpva_mbs.mechanics.SineTorque`): its Python kernel equals the
excitation's own torque, and the compiled event right-hand side, which evaluates it inside
the Numba kernel, equals the same right-hand side with the torque called from Python."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.mechanics import SineTorque
from cpva_mbs.core.xmath import PYMATH


@pytest.mark.parametrize("reference", ["time", "angle"])
def test_sine_torque_equals_the_excitation_torque(reference):
    exc = cm.Excitation(orders=(1.0, 2.5), amplitudes=(5.0, -1.25), phases=(0.3, -1.1), ramp_time=0.4,
                        reference=reference, load=0.8)
    speed = 91.6  # rad/s
    kernel = SineTorque(3, exc.orders, exc.amplitudes_at(speed * 30.0 / np.pi), exc.phases, speed, exc.ramp_time,
                        angle=reference == "angle")
    for t in (0.0, 0.1, 0.399, 0.5, 2.0):
        q = [0.0, 0.0, 0.0, 7.3 + t]
        want = exc.torque(PYMATH, t, speed, q[3] if reference == "angle" else None)
        ((index, got),) = kernel(PYMATH, t, q, [0.0] * 4)
        assert index == 3
        assert got == pytest.approx(want, rel=1e-15, abs=1e-15)


@pytest.mark.parametrize("reference", ["time", "angle"])
def test_compiled_torque_equals_the_python_kernel(models_dir, reference):
    """The saturation scenario's event right-hand side at states off rest, at times inside and
    after the ramp: with the torque compiled into the kernel (the default) and with the same
    torque as a plain Python force kernel. Only round-off of sin separates the two."""
    from cpva_mbs.run.exudyn.reduced import CompiledAccelerations

    model = cm.load_model(models_dir / "contact_events" / "saturation.toml")
    model = replace(model, excitation=replace(model.excitation, reference=reference),
                    absorbers=tuple(replace(g, contact_model="events") for g in model.absorbers))
    tree = build_tree(model)
    assert any(isinstance(k, SineTorque) for k in tree.forces)
    compiled = CompiledAccelerations(tree)
    assert not any(isinstance(k, SineTorque) for k in compiled._kernels)  # evaluated in the kernel
    plain = build_tree(model)
    plain.forces = [(lambda k: (lambda xm, t, q, q_t: k(xm, t, q, q_t)))(k) for k in plain.forces]
    python = CompiledAccelerations(plain)
    rng = np.random.default_rng(3)
    q0 = np.array([link.q0 for link in tree.links], float)
    v0 = np.array([link.v0 for link in tree.links], float)
    for t in (0.05, 0.3, 0.9):
        q = q0 + rng.normal(0.0, 1e-7, tree.size)
        v = v0 + rng.normal(0.0, 1e-4, tree.size)
        got, want = compiled(t, q, v), python(t, q, v)
        assert np.abs(want[0]) > 1.0  # the torque is there
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
