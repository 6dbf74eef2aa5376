"""Engine stop (key-off) of the start-up driveline: the run-down against an energy balance
integrated here with SciPy, the rest position against the motored cylinders' static
equilibrium, the stop's metrics against counts made here on the crank angle, and the
driveline without a key-off unchanged.

Energy balance of the run-down (no fuel, governor and starter off). The chain's mean speed
W (its angular momentum over the total inertia J = sum I_i) follows, cycle-averaged,

    d/dt (1/2 J W^2) = -C W^2 + T_m W,

with C the sum of the dampings to ground (the shafts' and the DMF's relative dampings act on
the ripple only) and T_m the motored cylinders' cycle-mean gas torque, the engine's own
:meth:`~cpva_mbs.powertrain.engine_torque.Engine.mean_gas_torque` at fuel 0: the pumping
loss (p_in - p_ex) V_swept per cylinder and cycle, zero for an engine with p_in = p_ex (its
closed cycle is reversible). The run starts at a top dead centre, where the cylinders' gas
energy U(theta) = -int (T_gas - T_m) dtheta and the reciprocating masses' kinetic energy
1/2 m sum(x'^2) omega^2 differ from their cycle means (the crank inertias carry the mean of the
latter): the ODE starts from the cycle-mean energy, those offsets included.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, solve_ivp

import cpva_mbs as cm
from cpva_mbs.analysis.startup import stop_metrics
from cpva_mbs.core.xmath import NUMPY
from cpva_mbs.workflows.startup import startup_settings
from tests.conftest import MODELS

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODEL = MODELS / "zeng_dmf_startup" / "startup_baseline.toml"
RPM = math.pi / 30.0
KEY_OFF_RPM = 850.0  # the idle speed


def _key_off_at_zero(engine_edits: dict | None = None, end_time: float = 0.45):
    """The baseline driveline keyed off at t = 0 from 850 rpm (every body at that speed,
    cylinder 1 at its firing TDC), simulated for ``end_time`` s as `cpva-mbs startup` would."""
    model = cm.load_model(MODEL)
    engine = replace(model.rotor.engine, **(engine_edits or {}))
    rotor = replace(model.rotor, initial_speed_rpm=KEY_OFF_RPM, key_off_time=0.0, engine=engine)
    model = replace(model, rotor=rotor)
    step, solver = startup_settings(model)
    return rotor, cm.simulate(model, end_time=end_time, step=step, solver=solver, progress=False)


def _cycle_mean_start_speed(rotor, omega0: float) -> float:
    """The cycle-mean speed with the energy of the chain at ``omega0`` (rad/s) at cylinder 1's
    firing TDC: the gas and reciprocating energies' offsets from their cycle means included."""
    engine = rotor.engine
    theta = np.linspace(0.0, 4.0 * math.pi, 28801)
    gas = sum(engine.gas_torque(NUMPY, theta - a, 0.0) for a in engine.firing_angles())
    potential = -cumulative_trapezoid(gas - engine.mean_gas_torque(0.0), theta, initial=0.0)
    x2 = sum(engine.geometry.travel_derivatives(NUMPY, theta - a)[0] ** 2 for a in engine.firing_angles())
    energy = (0.5 * rotor.total_inertia() * omega0**2 + (potential[0] - potential[:-1].mean())
              + 0.5 * engine.reciprocating_mass * (x2[0] - x2[:-1].mean()) * omega0**2)
    return math.sqrt(2.0 * energy / rotor.total_inertia())


@pytest.mark.parametrize("edits", [None, {"intake_pressure": 1.0e5}], ids=["pumping", "zero_net_work"])
def test_run_down_follows_the_energy_balance(edits):
    """The cycle-averaged mean speed of the simulated run-down against the energy balance
    (module docstring), over each half revolution (one compression pulse) from TDC to TDC
    while the ODE's mean speed is at least 600 rpm.

    Tolerance 1 %: the balance is cycle-averaged, the simulation carries the compression
    pulses' speed ripple (its time average over a pulse differs from the energy's mean speed
    in second order of the ripple, ~(Delta U / (J_e omega^2))^2 with the engine side's
    J_e = 0.18 kg m^2 and a gas-energy swing Delta U of 60-140 J: below 1 % at 600 rpm and
    above) and the DMF mode the key-off's torque step rings (its crank-speed share changes the
    drag C omega on the cranks, ~0.4 %). Measured: within 0.16 % (pumping) and 0.44 % (zero
    net work). A loss 10 % off (C or T_m) moves the third pulse's speed by more than 2 %."""
    rotor, result = _key_off_at_zero(edits)
    engine = rotor.engine
    motored = engine.mean_gas_torque(0.0)
    if edits:
        assert abs(motored) < 1e-9  # p_in = p_ex: the motored cycle does no net work
    else:
        swept = engine.geometry.swept_volume * engine.cylinders
        assert motored == pytest.approx((engine.intake_pressure - engine.exhaust_pressure) * swept / (4 * math.pi),
                                        rel=1e-3)
    assert np.all(result.extra["fuel_command"] == 0.0) and np.all(result.extra["starter_torque"] == 0.0)
    inertia, drag = rotor.total_inertia(), sum(rotor.ground_damping)
    start = _cycle_mean_start_speed(rotor, KEY_OFF_RPM * RPM)

    def balance(t, y, c):
        return [y[1], (-c * y[1] + motored) / inertia]

    time = result.time
    crank = result.channel(f"I{rotor.cylinder_inertias[0]}")  # cylinder 1's crank: 0 at its firing TDC
    assert np.all(np.diff(crank) > 0.0)  # no rock-back yet in this stretch
    mean_speed = sum(i * result.channel(f"I{k + 1}", 1) for k, i in enumerate(rotor.inertias)) / inertia
    tdc = np.interp(np.arange(0, int(crank[-1] / math.pi) + 1) * math.pi, crank, time)
    integral = np.interp(tdc, time, cumulative_trapezoid(mean_speed, time, initial=0.0))
    simulated = np.diff(integral) / np.diff(tdc)

    def ode_means(c):
        ode = solve_ivp(balance, (0.0, time[-1]), [0.0, start], args=(c,), rtol=1e-10, atol=1e-10, dense_output=True)
        return np.diff(ode.sol(tdc)[0]) / np.diff(tdc)

    expected = ode_means(drag)
    fast = expected >= 600.0 * RPM
    assert fast.sum() >= 3 and tdc[fast.sum()] > 0.12  # three pulses, over 0.12 s of run-down
    error = simulated[fast] / expected[fast] - 1.0
    assert np.abs(error).max() < 0.01, error
    # the comparison tells a 10 % error in the losses
    assert np.abs(simulated[fast] / ode_means(1.1 * drag)[fast] - 1.0).max() > 0.02


@pytest.fixture(scope="module")
def run_to_rest():
    return _key_off_at_zero(end_time=3.0)


def test_run_down_rocks_back_and_rests_where_the_cylinders_balance(run_to_rest):
    """The crank comes to rest where the motored cylinders' gas torques balance (the secondary
    carries no load, so at rest the DMF and every shaft carry no torque): the stable zero of
    the summed gas torque, found here on the engine's own cylinder model, 79.5 deg after a TDC
    for the shipped engine. The mean crank angle over the last second, with the decaying
    rocking of a few degrees about it, lies within 1 deg of it."""
    rotor, result = run_to_rest
    engine = rotor.engine
    theta = np.linspace(0.0, math.pi, 18001)
    gas = sum(engine.gas_torque(NUMPY, theta - a, 0.0) for a in engine.firing_angles())
    stable = theta[np.flatnonzero((gas[:-1] > 0.0) & (gas[1:] <= 0.0))]
    assert len(stable) == 1  # one well between two TDCs
    crank = result.channel(f"I{rotor.cylinder_inertias[0]}")
    late = result.time >= result.time[-1] - 1.0
    rest = math.degrees(float(np.mean(crank[late])) % math.pi)
    assert rest == pytest.approx(math.degrees(stable[0]), abs=1.0)
    speed = result.channel(f"I{rotor.cylinder_inertias[0]}", 1)
    assert speed.min() < -20.0 * RPM  # it swings back on its last compression


def test_stop_metrics_count_what_the_crank_does(run_to_rest):
    """The stop's metrics on the simulated run-down against counts made here: top dead
    centres passed forward (one every 180 deg of cylinder 1's crank), the largest backward
    swing from the foremost angle, the last time the crank moved faster than 10 rpm."""
    rotor, result = run_to_rest
    crank = result.channel(f"I{rotor.cylinder_inertias[0]}")
    speed = result.channel(f"I{rotor.cylinder_inertias[0]}", 1)
    metrics = stop_metrics(result.time, crank, speed, result.channel("rotor", 1), result.channel("dmf_angle"), 0.0)
    tdcs = int(math.floor(crank.max() / math.pi))  # from 0 (a TDC) forward to the foremost angle
    assert metrics.compression_pulses == tdcs
    back = max(crank[:k + 1].max() - crank[k] for k in range(0, len(crank), 7))
    assert metrics.rocks_back and metrics.rock_back_deg == pytest.approx(math.degrees(back), abs=0.05)
    moving = np.flatnonzero(np.abs(speed) > 10.0 * RPM)
    assert metrics.time_to_rest_s == pytest.approx(result.time[moving[-1] + 1])
    assert 0.5 < metrics.time_to_rest_s < result.time[-1]
    assert metrics.max_dmf_angle == pytest.approx(np.abs(result.channel("dmf_angle")).max())


def test_a_key_off_after_the_end_changes_nothing():
    """A driveline whose key-off lies beyond the run gives the run without one bit for bit (the
    kernel gates the fuel, the starter and the governor only from the key-off on)."""
    model = cm.load_model(MODEL)
    step, solver = startup_settings(model)
    runs = []
    for key_off in (None, 10.0):
        m = replace(model, rotor=replace(model.rotor, key_off_time=key_off))
        runs.append(cm.simulate(m, end_time=0.25, step=step, solver=solver, progress=False))
    a, b = runs
    np.testing.assert_array_equal(a.time, b.time)
    for name in ("primary", "rotor", "dmf_angle", "governor_integral"):
        for d in (0, 1):
            np.testing.assert_array_equal(a.channel(name, d), b.channel(name, d))
    for name in ("starter_torque", "engine_torque", "fuel_command", "state:starter_engaged"):
        np.testing.assert_array_equal(a.extra[name], b.extra[name])


@pytest.mark.slow  # two start-ups: 5 s and 7.5 s
def test_the_shipped_stop_scenario_keeps_the_start_up_and_adds_the_stop():
    """models/zeng_dmf_startup/startup_stop_baseline.toml: the baseline start-up, idle and a
    key-off at 5 s. Phases A, B and C (the paper's Table 2) are those of startup_baseline.toml's
    5 s run: the same fixed step and time grid, the run up to the key-off bit for bit that run
    (the key-off gates the kernel from 5 s on), phase C holding one more sample (the 5 s run's
    last is a step short of 5 s), so the metrics agree to 1e-4 relative; the stop phase follows,
    and the result's phases as data are start, idle and stop."""
    from cpva_mbs.analysis.startup import startup_phases
    from cpva_mbs.workflows.startup import simulate_startup

    stop_result, stop_report = simulate_startup(cm.load_model(MODEL.with_name("startup_stop_baseline.toml")),
                                                progress=False)
    _, report = simulate_startup(cm.load_model(MODEL), progress=False)
    key_off = stop_result.model.rotor.key_off_time
    assert startup_phases(stop_result) == [("start", 0.0, 3.0), ("idle", 3.0, key_off),
                                           ("stop", key_off, float(stop_result.time[-1]))]
    assert stop_report.phases.c_end == key_off
    step = float(np.diff(report.time[:2])[0])
    assert report.phases.end == pytest.approx(key_off, abs=step)  # the 5 s run ends within a step of it
    np.testing.assert_array_equal(stop_result.time[:len(report.time)], report.time)  # one time grid
    for name in "ABC":
        a, b = stop_report.metrics[name], report.metrics[name]
        assert a.start == b.start and a.end == pytest.approx(b.end, abs=step)
        for field in ("primary", "secondary", "gamma", "max_dmf_angle"):
            assert getattr(a, field) == pytest.approx(getattr(b, field), rel=1e-4), (name, field)
        assert a.speed_fluctuation_rpm == pytest.approx(b.speed_fluctuation_rpm, rel=1e-4)
    stop = stop_report.stop
    assert stop is not None and (stop.start, stop.end) == (key_off, float(stop_result.time[-1]))
    assert stop.time_to_rest_s < stop.end - stop.start and stop.compression_pulses >= 3 and stop.rocks_back
    fuel = stop_result.extra["fuel_command"]
    assert np.all(fuel[stop_result.time >= key_off + 1e-9] == 0.0) and fuel[stop_result.time < key_off].max() > 0.0
    assert stop_report.to_dict()["stop"]["compression_pulses"] == stop.compression_pulses
