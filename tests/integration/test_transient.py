"""``[excitation.transient]`` in a run: a piecewise-linear torque T_tr(t) on the excited body
changes the rotor's angular momentum by its integral (cpva_mbs.model.transient).

References: Newton's law for a rotor about a fixed axis, J dOmega/dt = T_tr(t), and for the
two-mass DMF without damping to ground, d/dt (J1 Omega_1 + J2 Omega_2) = T_tr(t) (the arc
spring and its damping are internal); the integral of a piecewise-linear function in closed
form (trapezoids on the segments, the held end values beyond them)."""
from __future__ import annotations

import numpy as np
import pytest

import cpva_mbs as cm

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

TIMES = (0.5, 0.51, 0.8, 0.81)          # s: tip-in, hold, reversal
TORQUES = (0.0, 60.0, 60.0, -40.0)      # N m
STEP = 1e-3                             # s: every breakpoint is a whole number of steps
END = 1.2                               # s


def integral(t: np.ndarray, times, torques) -> np.ndarray:
    """int_0^t T_tr dt' in closed form: T_0 t before the first time, then the trapezoids of
    the segments up to t (on the segment that holds t: T_k (t - t_k) + s_k (t - t_k)^2 / 2),
    then T_last (t - t_last). Written independently of the kernel (no clamped ramps)."""
    t = np.asarray(t, float)
    out = torques[0] * np.minimum(t, times[0])
    for k in range(len(times) - 1):
        span = times[k + 1] - times[k]
        slope = (torques[k + 1] - torques[k]) / span
        d = np.clip(t - times[k], 0.0, span)
        out = out + torques[k] * d + 0.5 * slope * d * d
    return out + torques[-1] * np.maximum(t - times[-1], 0.0)


def test_the_closed_form_integral_is_right():
    """The reference itself: at the end of each segment, the trapezoid sums (0.3, 17.7,
    17.8 N m s), and at 1.2 s 17.8 - 40 x 0.39 = 2.2 N m s."""
    at = integral(np.array([0.5, 0.51, 0.8, 0.81, 1.2]), TIMES, TORQUES)
    np.testing.assert_allclose(at, [0.0, 0.3, 17.7, 17.8, 2.2], rtol=0, atol=1e-13)


def _excitation() -> cm.Excitation:
    """No orders; the default 5 s ramp and load 0.5, neither of which may touch the transient
    (a ramped one would have given ~1e-4 of the speed change by 1.2 s, a scaled one half)."""
    return cm.Excitation(load=0.5, transient=cm.TransientTorque(TIMES, TORQUES))


def _check(t: np.ndarray, change: np.ndarray, inertia: float) -> None:
    expected = integral(t, TIMES, TORQUES) / inertia
    scale = np.max(np.abs(expected))  # the largest speed change the torque makes, rad/s
    error = np.max(np.abs(change - expected)) / scale
    assert error < 1e-9, error
    assert t[0] == 0.0 and t[-1] == pytest.approx(END, abs=1e-12) and len(t) == round(END / STEP) + 1


def test_a_bare_rigid_rotor_integrates_the_torque():
    """J dOmega/dt = T_tr(t): Omega(t) - Omega(0) = int T_tr dt / J, to 1e-9 of the largest
    change (297 rad/s). Every breakpoint is a whole number of 1 ms steps, so within each
    step the torque is linear and RK67 (exact for polynomial quadrature far beyond degree 1)
    integrates it exactly; what is left is round-off, at most ~ N eps Omega_max = 1200 x
    2.2e-16 x 390 rad/s ~ 1e-10 rad/s, 3e-13 of the change (measured 2e-14). The test can
    fail: with the breakpoints 0.3 ms off the step grid a kink falls inside a step, whose
    quadrature error ~ h^2 |slope jump| / J then shows (measured 6e-6)."""
    inertia = 0.06
    model = cm.Model(cm.RigidRotor(inertia=inertia, speed_rpm=875.0), _excitation(),
                     simulation=cm.SimulationSpec(end_time=END, step=STEP))
    result = cm.simulate(model, progress=False)
    t, speed = result.time, result.rotor_speed
    assert speed[0] == pytest.approx(model.rotor.speed, rel=1e-15)
    _check(t, speed - speed[0], inertia)


def test_a_free_dmf_changes_its_angular_momentum_by_the_torques_integral():
    """The seed paper's DMF (J1 = 0.2, J2 = 0.08 kg m^2, k = 1145.9 N m/rad: w0 = 141.6 rad/s,
    with arc-spring damping), no damping to ground: J1 Omega_1 + J2 Omega_2 changes by
    int T_tr dt, whatever the twist rings at. The momentum is a linear invariant of the
    equations of motion (its rate is the generalised force on the primary's absolute angle,
    T_tr(t), independent of the state), which every Runge-Kutta method keeps exactly: the step
    adds h sum b_i T_tr(t + c_i h), exact for a torque linear within the step. To 1e-9 of the
    largest change (64 rad/s), as for the rigid rotor: the spring torque, ~T_tr, enters only
    through round-off (measured 6e-14)."""
    rotor = cm.DMFRotor(primary_inertia=0.2, secondary_inertia=0.08, speed_rpm=875.0,
                        arc_spring=cm.ArcSpring((1145.9156,), damping=0.5))
    model = cm.Model(rotor, _excitation(), simulation=cm.SimulationSpec(end_time=END, step=STEP))
    result = cm.simulate(model, progress=False)
    j1, j2 = rotor.primary_inertia, rotor.secondary_inertia
    momentum = j1 * result.channel("primary", 1) + j2 * result.rotor_speed
    _check(result.time, (momentum - momentum[0]) / (j1 + j2), j1 + j2)
    twist = result.channel("dmf_angle")
    # the primary is driven, the secondary follows through the spring: the twist is not trivial
    assert np.max(np.abs(twist)) > 0.5 * 60.0 * (j2 / (j1 + j2)) / 1145.9156, np.max(np.abs(twist))
