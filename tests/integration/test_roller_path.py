"""The roller_path morphology simulated: its free-vibration order against the design's linear
order and, at a large swing, against the exact period integral of the path
(:func:`path_order_vs_amplitude`, an independent quadrature); a swing past the slot ends stops
the run with condition "slot_travel"."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.design.path_order import path_order_vs_amplitude
from cpva_mbs.core.errors import SimulationError
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.components.rotors import RigidRotor

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

RPM = 875.0
OMEGA = RPM * math.pi / 30


def _load(models_dir, shape):
    (group,) = cm.load_model(models_dir / "robust_design" / f"rp_{shape}_order1.toml").absorbers
    return group


def _free(group, swing, periods=30):
    """One group on a rotor so heavy that its speed is constant, no excitation."""
    end = periods * 2 * math.pi / OMEGA
    return Model(RigidRotor(1e9, RPM), Excitation(), (replace(group, initial_swing=swing),),
                 SimulationSpec(end_time=end), AnalysisSpec(steady_from=0.0), Meta(title="roller_path test"))


def _order(run) -> float:
    """Swing frequency / rotor frequency from interpolated upward zero crossings."""
    t, x = run.time, run.swing[:, 0]
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    times = t[up] - x[up] * (t[up + 1] - t[up]) / (x[up + 1] - x[up])
    return 2.0 * math.pi * (len(times) - 1) / (times[-1] - times[0]) / OMEGA


@pytest.mark.parametrize("shape", ["circle", "tautochrone"])
def test_small_swing_order_is_the_linear_order(models_dir, shape):
    """At 0.1 mm of arc (s/rho0 = 3e-3) the circle's amplitude correction is ~(s/rho)^2/16 ~ 1e-6
    and zero crossings over 30 periods locate the period to ~1e-8: the simulated order equals
    the design's linear order within 1e-4."""
    group = _load(models_dir, shape)
    run = cm.simulate(_free(group, 1e-4), progress=False)
    assert _order(run) == pytest.approx(group.design().linear_order, abs=1e-4)


def test_large_swing_tautochrone_keeps_its_order_circle_softens(models_dir):
    """Released at 25 mm of arc (5/6 of the travel): the tautochrone's order stays within 0.5 %
    of its small-swing value (1.0), the circle's equals sqrt(M/C) x the exact period integral
    of the path at that amplitude (path_order_vs_amplitude, Gauss-Legendre) within 1 %; the
    circle's drop (~2.4 %) is outside that band. The release point is a turning point, so
    the amplitude on the positive side is exactly the initial swing."""
    amp = 0.025
    taut, circle = _load(models_dir, "tautochrone"), _load(models_dir, "circle")
    n_taut = _order(cm.simulate(_free(taut, amp), progress=False))
    assert n_taut == pytest.approx(1.0, rel=5e-3)
    m, c = circle.moving_mass, circle.path_inertia
    expected = math.sqrt(m / c) * float(path_order_vs_amplitude(circle.path(), [amp])[0])
    n_circle = _order(cm.simulate(_free(circle, amp), progress=False))
    assert n_circle == pytest.approx(expected, rel=1e-2)
    assert n_circle < 0.985, n_circle  # it really softened (2.4 %, beyond the 1 % band)


def test_swing_past_the_slot_end_stops_with_slot_travel(models_dir):
    """The paper's rotor driven at 4 x its torque at 700 rpm: the absorber swings beyond its
    5 mm travel (a short slot); the run fails with condition "slot_travel" and the partial result stays inside
    the slot."""
    model = cm.load_model(models_dir / "robust_design" / "rp_circle_order1.toml")
    exc = replace(model.excitation, amplitudes=(4 * 5.698,), ramp_time=1.0)
    (group,) = model.absorbers
    model = replace(model, absorbers=(replace(group, max_travel=0.005),),  # a short slot: 5 mm
                    rotor=replace(model.rotor, speed_rpm=700.0), excitation=exc,
                    simulation=replace(model.simulation, end_time=6.0))
    with pytest.raises(SimulationError) as stopped:
        cm.simulate(model, progress=False, full_history=True)
    assert stopped.value.violation["condition"] == "slot_travel"
    assert np.abs(stopped.value.partial.swing).max() < model.absorbers[0].max_travel
