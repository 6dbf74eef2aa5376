"""Result files: save/reload round trip, atomic writes, failure keeps the partial result."""
from __future__ import annotations

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.errors import SimulationError
from cpva_mbs.model import AnalysisSpec, Excitation, Model, SimulationSpec
from cpva_mbs.morphologies import PointMassGroup
from cpva_mbs.rotors import RigidRotor


def small_model(**sim):
    return Model(
        rotor=RigidRotor(0.06, 875.0),
        excitation=Excitation((1.0,), (5.698,), (), 0.5),
        absorbers=(PointMassGroup(2, 1.435, 0.03621, 0.03621),),
        simulation=SimulationSpec(end_time=sim.get("end_time", 2.0), step=sim.get("step")),
        analysis=AnalysisSpec(steady_from=1.0),
    )


def test_round_trip(tmp_path):
    res = cm.simulate(small_model())
    path = res.save(tmp_path / "sub" / "r.npz")
    back = cm.load_result(path)
    for name in ("time", "q", "q_t", "q_tt"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    np.testing.assert_array_equal(back.swing, res.swing)
    np.testing.assert_array_equal(back.rotor_acceleration, res.rotor_acceleration)
    assert back.meta == res.meta
    assert back.pendulum_labels == ["point_mass[0].0", "point_mass[0].1"]
    assert not [p for p in path.parent.iterdir() if p.suffix == ".tmp"]  # no temp file left


def test_save_is_atomic(tmp_path, monkeypatch):
    """A crash while writing leaves the previous file intact and no temp file behind."""
    res = cm.simulate(small_model())
    path = res.save(tmp_path / "r.npz")
    before = path.read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", boom)
    monkeypatch.setattr(np, "savez", boom)
    with pytest.raises(OSError):
        res.save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.npz"]


def test_divergence_raises_and_keeps_partial(tmp_path):
    """A step far beyond RK4's stability limit (omega h = 9 >> 2.8) diverges: a clear error, and
    the finite part of the run is kept in memory and on disk."""
    model = small_model(end_time=2.0, step=0.1)
    target = tmp_path / "failed.npz"
    with pytest.raises(SimulationError, match="non-finite|solver") as info, pytest.warns(RuntimeWarning, match="steps per period"):
        cm.simulate(model, failed_result_path=target)
    partial = info.value.partial
    assert partial is not None and partial.meta["status"] == "failed"
    assert np.isfinite(partial.q).all()
    assert len(partial.time) < 21
    assert cm.load_result(target).meta["status"] == "failed"
