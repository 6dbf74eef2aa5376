"""Engine-order excitation referred to the rotor's angle (``excitation.reference = "angle"``):
T = ramp(t) sum_i T_i sin(n_i theta + p_i), as a crankshaft delivers it.

References: the bare rotor's equation of motion J theta'' = T(theta), checked on the recorded
motion; and the closed-form linear attenuation of a detuned point-mass absorber
(docs/theory.md §2), which the angle reference must reproduce at small amplitude at every
speed (the orders scale with the speed)."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.core.xmath import NUMPY, cubic_step

pytestmark = pytest.mark.exudyn  # simulates with Exudyn


def _bare(reference: str, *, inertia=2e-3, speed_rpm=300.0, torque=0.6, end=2.0):
    """A bare rotor whose speed fluctuates strongly: T/(J w^2) = 0.3 rad of angle ripple at
    order 1, so sin(theta) and sin(Omega0 t) differ by far more than the integration error."""
    return cm.Model(cm.RigidRotor(inertia=inertia, speed_rpm=speed_rpm),
                    cm.Excitation(orders=(1.0,), amplitudes=(torque,), ramp_time=0.2, reference=reference),
                    (), cm.SimulationSpec(end_time=end, step=2.5e-4), cm.AnalysisSpec(steady_from=1.0))


def test_bare_rotor_obeys_j_theta_dd_equals_t_of_theta():
    """J theta'' = ramp(t) T sin(theta) on the recorded angle to 1e-6 of T (RK67 at 2.5e-4 s,
    w h = 8e-3: local error ~(w h)^7, far below); the time-referenced torque would miss by the
    angle ripple, 0.3 rad: > 10 % of T (so the check tells the two apart)."""
    model = _bare("angle")
    run = cm.simulate(model, full_history=True, progress=False)
    t, theta, acc = run.time, run.channel("rotor"), run.channel("rotor", 2)
    ramp = cubic_step(NUMPY, t, 0.0, 0.0, model.excitation.ramp_time, 1.0)
    torque = model.excitation.amplitudes[0]
    np.testing.assert_allclose(model.rotor.inertia * acc, ramp * torque * np.sin(theta), rtol=0, atol=1e-6 * torque)
    by_time = ramp * torque * np.sin(model.rotor.speed * t)
    assert np.abs(model.rotor.inertia * acc - by_time).max() > 0.1 * torque


def test_time_reference_is_the_default_and_unchanged():
    model = _bare("time")
    assert cm.Excitation(orders=(1.0,), amplitudes=(1.0,)).reference == "time"
    run = cm.simulate(model, full_history=True, progress=False)
    t, acc = run.time, run.channel("rotor", 2)
    ramp = cubic_step(NUMPY, t, 0.0, 0.0, model.excitation.ramp_time, 1.0)
    np.testing.assert_allclose(model.rotor.inertia * acc, ramp * 0.6 * np.sin(model.rotor.speed * t), rtol=0, atol=1e-6)


@pytest.mark.parametrize("speed_rpm", [1000.0, 2000.0, 3000.0])
def test_detuned_point_mass_follows_the_linear_formula_at_every_speed(speed_rpm, record_property):
    """Two point masses tuned to n = 1.1 (L = R/n^2) under a small order-1 angle torque: the
    order-1 attenuation equals 100 (1 - J/|J + J_a n^2/(n^2 - 1)|), J_a = N m (R + L)^2, at
    every speed. Tolerance 0.3 points: the swing stays below 0.01 rad (nonlinear detuning
    ~Phi^2/16 < 1e-5) and the angle's ripple (T/(J w^2) < 1e-4 rad) modulates the torque by
    less than 1e-4 of itself; the light damping (zeta ~ 1e-3) shifts the formula by < 0.1
    point. A 1 % error in the tuning would move the prediction by ~3 points."""
    J, R, n, m, count = 0.06, 0.04, 1.1, 0.5, 2
    L = R / n**2
    ja = count * m * (R + L) ** 2
    expected = 100.0 * (1.0 - J / abs(J + ja * n * n / (n * n - 1.0)))
    omega = speed_rpm * math.pi / 30
    # damping ratio 1e-3 on the pendulum's own coordinate: c = 2 zeta m L^2 n Omega
    damping = 2e-3 * m * L * L * n * omega
    group = cm.PointMassGroup(count=count, mass=m, pivot_radius=R, length=L, bearing_damping=damping)
    model = cm.Model(cm.RigidRotor(inertia=J, speed_rpm=speed_rpm),
                     cm.Excitation(orders=(1.0,), amplitudes=(0.5,), ramp_time=0.5, reference="angle"), (group,),
                     cm.SimulationSpec(end_time=6.0), cm.AnalysisSpec(steady_from=4.0))
    att = cm.attenuation(cm.simulate(model, progress=False), cm.simulate_baseline(model, progress=False))
    assert att.orders[0].percent == pytest.approx(expected, abs=0.3), (att.orders[0].percent, expected)
    # the same model with the time reference gives the same at this small amplitude
    timed = replace(model, excitation=replace(model.excitation, reference="time"))
    att_t = cm.attenuation(cm.simulate(timed, progress=False), cm.simulate_baseline(timed, progress=False))
    assert att.orders[0].percent == pytest.approx(att_t.orders[0].percent, abs=0.05)
    record_property("orderwise_percent", (round(att.orders[0].percent, 3), round(expected, 3)))


def test_model_file_field_and_its_error(tmp_path, models_dir):
    text = (models_dir / "cirelli_morphologies" / "pm_order1.toml").read_text()
    path = tmp_path / "angle.toml"
    path.write_text(text.replace("[excitation]\n", '[excitation]\nreference = "angle"\n'))
    model = cm.load_model(path)
    assert model.excitation.reference == "angle"
    assert cm.model_from_dict(model.to_dict()) == model
    path.write_text(text.replace("[excitation]\n", '[excitation]\nreference = "crank"\n'))
    with pytest.raises(cm.ModelError) as info:
        cm.load_model(path)
    assert info.value.field == "excitation.reference" and "'time', 'angle'" in str(info.value)
