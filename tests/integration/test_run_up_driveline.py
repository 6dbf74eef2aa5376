"""A run-up of a start-up driveline (``[run_up]`` on ``type = "driveline"``): the engine fires
from t = 0 at ``start_rpm`` and its governor follows the reference with a feed-forward of the
mean torque (drag and the ramp's inertia torque), docs/theory.md §5.

References: the window-mean of the closed-form reference speed over the same whole revolutions,
and the PI loop's closed-form lag on a ramp without the feed-forward, C a / K_i (linear control
theory on the chain's total inertia); constant-speed runs of the same model (``end_rpm =
start_rpm``, the DMF carrying the ramp's mean torque) for the order-2 amplitude, with the
pendula's first-order lag over the sweep as the tolerance; a SciPy integration of the engine's
firing cycle and the DMF's stage characteristic for the start state. The order is tracked on
the ``"rotor"`` channel, the DMF secondary (with the clutch cover: the transmission input
side), with :func:`cpva_mbs.analysis.orders.order_track`.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.analysis.orders import order_track
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model.run_up import RunUp
from cpva_mbs.core.units import RAD_S_TO_RPM, rpm_to_rad_s
from cpva_mbs.core.xmath import NUMPY
from tests.helpers.model_edits import assert_edit_refused

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODEL_FILE = Path(__file__).resolve().parents[2] / "models" / "operating_range" / "driveline_run_up.toml"
WINDOW_REVOLUTIONS = 8
# a 100 rpm stretch of the shipped range at half its rate (25 rpm/s): the order-2 comparison's
# lag tolerance scales with the rate; the hold lets the pendula build up their swing
STRETCH = RunUp(start_rpm=950.0, end_rpm=1050.0, duration=4.0, hold=1.0)
HELD_SPEEDS = (975.0, 1025.0)
HELD_TIME = 2.5  # s: from 2 s on a held run's order 2 is within 0.3 % of its value at 5 s (the pendula's beat has decayed)


def _driven(model: cm.Model, run_up: RunUp) -> cm.Model:
    """The model driven along ``run_up`` from its start speed (the driveline starts there)."""
    return replace(model, rotor=replace(model.rotor, initial_speed_rpm=run_up.start_rpm), run_up=run_up,
                   simulation=replace(model.simulation, end_time=run_up.end_time))


def _order2(result, start: float = 0.0):
    """(window time, mean rpm, order-2 amplitude of the secondary's acceleration in rad/s^2).

    256 samples per revolution: the secondary's acceleration carries the crank modes' ringing
    (280-2600 Hz, orders 16-150 here), which a coarser angle grid aliases into order 2 by up to
    2 % depending on where the windows start (measured at 64 per revolution)."""
    keep = result.time >= start
    track = order_track(result.time[keep], result.channel("rotor")[keep], result.channel("rotor", 2)[keep], (2.0,),
                        window_revolutions=WINDOW_REVOLUTIONS, hop_revolutions=WINDOW_REVOLUTIONS,
                        samples_per_revolution=256)
    return track.time, track.speed_rpm, track.amplitude[:, 0]


@pytest.fixture(scope="module")
def model():
    return cm.load_model(MODEL_FILE)


@pytest.fixture(scope="module")
def stretch(model):
    driven = _driven(model, STRETCH)
    return driven, cm.simulate(driven, full_history=True, progress=False)


def _gas_torque_mean(engine, fuel: float) -> float:
    """Cycle-mean gas torque of all cylinders at ``fuel``, N m: the mean over 720 deg of one
    cylinder's gas torque (periodic, so the uniform-grid mean converges fast) x the cylinders."""
    theta = np.linspace(-2.0 * math.pi, 2.0 * math.pi, 7200, endpoint=False)
    return engine.cylinders * float(np.mean(engine.gas_torque(NUMPY, theta, fuel)))


def _loop(model: cm.Model):
    """The governor loop linearised on the whole chain: (C, K_p, K_i, J) in N m s/rad, N m s/rad,
    N m/rad, kg m^2 -- drag to ground, proportional and integral torque gains (fuel gains x the
    engine's torque per fuel, over the idle speed the governor normalises by), total inertia."""
    rotor = model.rotor
    engine = rotor.engine
    per_fuel = _gas_torque_mean(engine, 1.0) - _gas_torque_mean(engine, 0.0)
    idle = rpm_to_rad_s(rotor.speed_rpm)
    gains = rotor.governor
    inertia = sum(rotor.inertias) + sum(g.locked_inertia() for g in model.absorbers)
    return (sum(rotor.ground_damping), per_fuel * gains.proportional_gain / idle, per_fuel * gains.integral_gain / idle,
            inertia)


def test_mean_speed_follows_the_reference(stretch, record_property):
    """Mean speed over each window of 8 whole revolutions of the secondary against the window-mean
    of Omega_ref over the same times.

    The governor loop on the chain, J e' = -(C + K_p) e - K_i int e + dT, has a slow pole
    1/tau_s (tau_s = 0.43 s here). Without the feed-forward a ramp of rate a leaves the PI loop
    the steady error C a / K_i (2.9 rpm at 25 rpm/s; measured 2.885 with the feed-forward
    switched off). With it only what its mean model leaves out, dT (the in-cycle correlation of
    the residual fuel ripple with the cylinder pressure, the DMF's friction; measured 0.45 N m,
    0.5 % of the drag), moves the speed: at the start a peak error <= dT / (C + K_p), bounded
    with dT <= 1 % of the drag C Omega_0 (2.1 rpm; measured 0.94), which the integrator removes
    within a few tau_s; on the ramp dT changes slowly, so after 3 tau_s the error stays below
    5 % of C a / K_i (0.14 rpm; measured <= 0.04)."""
    model, result = stretch
    drag, k_p, k_i, inertia = _loop(model)
    tau_s = 2.0 * inertia / ((drag + k_p) - math.sqrt((drag + k_p) ** 2 - 4.0 * inertia * k_i))
    run_up = model.run_up
    theta = result.channel("rotor")
    window = 2.0 * math.pi * WINDOW_REVOLUTIONS
    levels = theta[0] + window * np.arange(int((theta[-1] - theta[0]) // window) + 1)
    edges = np.interp(levels, theta, result.time)  # the secondary's angle rises monotonically
    span = np.diff(edges)
    mean = window / span
    reference = np.diff(run_up.angle(NUMPY, edges)) / span
    error = (mean - reference) * RAD_S_TO_RPM
    omega0 = rpm_to_rad_s(run_up.start_rpm)
    start_bound = 0.01 * drag * omega0 / (drag + k_p) * RAD_S_TO_RPM
    ramp_lag = drag * run_up.ramp_rate / k_i * RAD_S_TO_RPM
    record_property("speed_error_rpm", np.round(error, 3).tolist())
    assert tau_s == pytest.approx(0.43, abs=0.02), tau_s  # the loop the tolerances below are written for
    assert np.abs(error).max() < start_bound, (error, start_bound)
    settled = edges[:-1] > 3.0 * tau_s
    assert np.abs(error[settled]).max() < 0.05 * ramp_lag, (error[settled], ramp_lag)
    assert mean[-1] * RAD_S_TO_RPM > run_up.end_rpm - 15.0, mean[-1] * RAD_S_TO_RPM  # it ran through the range


def _held(model: cm.Model, speed_rpm: float, rate: float) -> cm.Model:
    """The model held at ``speed_rpm`` with the DMF carrying what it carries on a ramp of
    ``rate`` (rad/s^2): the secondary side's inertia torque J_2 rate (I8, I9 and the pendula
    locked), put on as a viscous drag J_2 rate / Omega on the clutch cover I9 (its effect at
    the orders, c / (J_2 2 Omega) ~ 1e-4, is nil; the feed-forward supplies its fuel)."""
    rotor = model.rotor
    carried = sum(g.locked_inertia() for g in model.absorbers)
    secondary_side = sum(rotor.inertias[rotor.dmf_pair:]) + carried
    drag = list(rotor.ground_damping)
    drag[-1] += secondary_side * rate / rpm_to_rad_s(speed_rpm)
    held = replace(model, rotor=replace(rotor, ground_damping=tuple(drag)))
    return _driven(held, RunUp(speed_rpm, speed_rpm, HELD_TIME))


def test_order_2_of_the_run_up_agrees_with_held_speeds(model, stretch, record_property):
    """Order 2 of the secondary at 975 and 1025 rpm: the run-up against runs held at each speed
    with the DMF carrying the same mean torque.

    With the clutch open nothing but inertia loads the secondary, so on the ramp the DMF carries
    J_2 a and at a held speed nothing; that mean torque sets where on its stage characteristic
    the firing ripple swings the DMF (stage 1 ends at 0.58 N m), and with it how much order 2
    passes: 12 % more at 1100 rpm under the 0.77 N m of the shipped 50 rpm/s (measured, no
    absorbers, with the run-up matched to 0.7 %). The held runs therefore carry it too
    (:func:`_held`). What remains is the sweep: the pendula's swing follows a change of its
    steady value with their decay time tau_p = 2 m L^2 / c (c their bearing damping; 0.4 s),
    over which the sweep moves r tau_p = 10 rpm (r = 25 rpm/s), so the run-up may differ by
    r tau_p |d ln A / d rpm| (slope between the two held runs, 0.23 %/rpm: 2.3 %); plus 0.5 %
    for the held runs' settling (measured <= 0.3 %) and 0.5 % for the engine side's inertia
    torque J_e a, which the run-up's fuel adds to the gas torque (+0.4 %). Measured: -1.3 % at
    975 rpm, -1.7 % at 1025 rpm (at 50 rpm/s about twice that: -3.0 % at 975, -2.9 % at
    1100). The amplitude changes by 12 % between the two speeds, 3.5 times the tolerance."""
    driven, result = stretch
    group = model.absorbers[0]
    tau_p = 2.0 * group.mass * group.length**2 / group.bearing_damping
    rate = STRETCH.ramp_rate
    held = []
    for speed in HELD_SPEEDS:
        _, _, amplitude = _order2(cm.simulate(_held(model, speed, rate), full_history=True, progress=False),
                                  start=HELD_TIME - 1.0)
        held.append(amplitude[-1])  # the last full window before 2.5 s
    slope = abs(math.log(held[1] / held[0])) / (HELD_SPEEDS[1] - HELD_SPEEDS[0])
    sweep = (STRETCH.end_rpm - STRETCH.start_rpm) / STRETCH.duration
    tolerance = sweep * tau_p * slope + 0.005 + 0.005
    _, speed_rpm, amplitude = _order2(result, start=STRETCH.hold)
    swept = np.interp(HELD_SPEEDS, speed_rpm, amplitude)
    record_property("order2_run_up_vs_held", [(s, round(float(a), 3), round(float(h), 3))
                                              for s, a, h in zip(HELD_SPEEDS, swept, held)])
    assert tau_p == pytest.approx(0.4), tau_p
    assert abs(math.log(held[1] / held[0])) > 3.0 * tolerance, (held, tolerance)
    for speed, a, h in zip(HELD_SPEEDS, swept, held):
        assert a == pytest.approx(h, rel=tolerance), (speed, a, h, tolerance)


def test_the_run_starts_on_the_engines_steady_state(model):
    """The start state a run-up builds from the engine model, against references written here.

    Firing ripple: the engine side (the bodies up to the DMF primary, rigid at the firing
    orders) integrated with SciPy over two 720 deg cycles from the speed ripple the driveline
    starts it on keeps the mean speed it was started at, to 5 % of that ripple (the ripple is
    zero-mean in crank angle, the mean speed is a time mean: they differ at second order,
    <dw^2> / Omega_0 = 0.13 rad/s here; measured 0.08 rad/s, 1.6 %); started without it (every
    body at Omega_0) the mean speed is off by about the whole ripple, 5.2 rad/s at 850 rpm and
    cylinder 1's firing TDC (measured 4.9). DMF twist: on a ramp with nothing but
    the secondary's inertia (the clutch cover's and the pendula's included) behind it, the DMF
    carries J_2 a, which the five-stage characteristic holds in stage 2:
    x = x_1 + (J_2 a - k_1 x_1) / k_2."""
    rotor = model.rotor
    engine = rotor.engine
    omega0 = rpm_to_rad_s(850.0)
    fuel = rotor.run_up_fuel(omega0)
    ripple, _ = rotor.firing_ripple(omega0, fuel, 0.0)
    engine_inertia = sum(rotor.inertias[:rotor.dmf_pair])  # I1..I7, the primary's side
    mean = _gas_torque_mean(engine, fuel)  # the reciprocating torque has zero cycle mean

    def rhs(_, y):
        theta, speed = y
        torque = sum(engine.cylinder_torque(NUMPY, theta - a, speed, fuel) for a in engine.firing_angles())
        return [speed, (torque - mean) / engine_inertia]

    cycles = 2
    for start, tolerance in ((omega0 + ripple, 0.05 * abs(ripple)), (omega0, None)):
        done = solve_ivp(rhs, (0.0, 2.0 * cycles * 4.0 * math.pi / omega0), [0.0, start], rtol=1e-8, atol=1e-8,
                         max_step=5e-4, events=lambda _, y: y[0] - cycles * 4.0 * math.pi)
        reached = done.t_events[0][0]
        drift = cycles * 4.0 * math.pi / reached - omega0
        if tolerance is not None:
            assert abs(drift) < tolerance, (drift, ripple)
        else:
            assert drift == pytest.approx(-ripple, rel=0.1), (drift, ripple)  # what the ripple start removes
    assert ripple == pytest.approx(-5.2, abs=0.1), ripple

    rate = rpm_to_rad_s(400.0) / 8.0
    carried = sum(g.locked_inertia() for g in model.absorbers)
    angles, point = rotor.quasi_static_angles(omega0, rate, carried)
    spring = rotor.arc_spring
    k1, k2, x1 = spring.stiffness[0], spring.stiffness[1], spring.stage_limits[0]
    torque = (rotor.inertias[7] + rotor.inertias[8] + carried) * rate  # I8 + I9 and the pendula, no drag there
    assert k1 * x1 < torque < k1 * x1 + k2 * (spring.stage_limits[1] - x1)  # stage 2
    twist = angles[rotor.body_of(rotor.dmf_pair + 1)] - angles[rotor.body_of(rotor.dmf_pair)]
    assert twist == pytest.approx(-(x1 + (torque - k1 * x1) / k2), rel=1e-12), twist  # the secondary lags
    assert point.stage == 2 and point.torque == pytest.approx(torque, rel=1e-12)


# (replace this, with that, field named, words in the message)
BAD = [
    ("initial_speed_rpm = 850.0", "initial_speed_rpm = 800.0", "run_up.start_rpm", "initial_speed_rpm = 800"),
    ("end_rpm = 1250.0", "end_rpm = 2000.0", "run_up.end_rpm", "full fuel"),
    ("end_rpm = 1250.0", "end_rpm = 150.0", "run_up.end_rpm", "firing_speed_rpm = 200"),
    ("hold = 2.0 ", "hold = -1.0 ", "run_up.hold", ">= 0"),
    ("[rotor.engine]\n", "[rotor.engine]\nheat_per_cycle = 0.0\n", "rotor.engine.heat_per_cycle", "> 0"),
    ("[rotor.engine]\n", "", "rotor.engine", "[rotor.engine]"),
    ('solver = "rk44" ', 'solver = "rk44"\nend_time = 5.0 ', "simulation.end_time", "hold + run_up.duration"),
    ("\n[run_up]\n", '\n[excitation]\norders = [2.0]\namplitudes = [10.0]\n\n[run_up]\n', "excitation.reference",
     'reference = "angle"'),
]


@pytest.mark.parametrize("old, new, field, words", BAD)
def test_model_file_errors_name_the_field(tmp_path, old, new, field, words):
    assert_edit_refused(MODEL_FILE, tmp_path, old, new, field, words)


def test_run_up_relations_are_checked_in_code(model):
    """What the engine allows, from its mean model: at full fuel its cycle-mean gas torque
    balances the drag C Omega plus the ramp's inertia torque J a; a run-down cannot brake
    faster than drag and pumping; the engine fires throughout."""
    drag, _, _, inertia = _loop(model)
    engine = model.rotor.engine
    full = _gas_torque_mean(engine, 1.0)
    top_rpm = full / drag * RAD_S_TO_RPM  # steady, at full fuel
    fine = _driven(model, RunUp(850.0, 0.98 * top_rpm, 40.0))
    assert fine.validate() is fine
    with pytest.raises(ModelError) as info:
        _driven(model, RunUp(850.0, 1.01 * top_rpm, 1000.0)).validate()
    assert info.value.field == "run_up.end_rpm" and f"{top_rpm:.0f} rpm" in str(info.value), str(info.value)
    # a run-down from 1250 rpm: the fuel it needs at 850 rpm, (C Omega + J a - T_motored) / T_per_fuel,
    # turns negative where J |a| exceeds C Omega - T_motored (~95 N m): about 0.14 s for 400 rpm
    motored = _gas_torque_mean(engine, 0.0)
    shortest = inertia * rpm_to_rad_s(400.0) / (drag * rpm_to_rad_s(850.0) - motored)
    assert _driven(model, RunUp(1250.0, 850.0, 1.05 * shortest)).validate()
    with pytest.raises(ModelError) as info:
        _driven(model, RunUp(1250.0, 850.0, 0.95 * shortest)).validate()
    assert info.value.field == "run_up.duration", str(info.value)
    with pytest.raises(ModelError) as info:
        _driven(model, RunUp(850.0, 0.9 * engine.firing_speed_rpm, 10.0)).validate()
    assert info.value.field == "run_up.end_rpm" and "firing_speed_rpm" in str(info.value), str(info.value)
    with pytest.raises(ModelError) as info:
        build_tree(replace(model, rotor=replace(model.rotor, governor=None)))
    assert info.value.field == "rotor.governor", str(info.value)
