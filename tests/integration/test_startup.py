"""Start-up driveline: natural frequencies of the simulated chain vs an eigen-solve written
here, the shipped baseline start-up, and the start-up command."""
from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import cpva_mbs as cm
from cpva_mbs.cli import main as cli_main
from cpva_mbs.engine import solve
from cpva_mbs.errors import ModelError
from cpva_mbs.rotors.dmf import ArcSpring

MODEL = Path(__file__).resolve().parents[2] / "models" / "zeng_dmf_startup" / "startup_baseline.toml"
PAPER_I = [0.00515, 0.00978, 0.0072, 0.0075, 0.0081, 0.009, 0.133, 0.062 + 0.0781]  # I8 + I9 lumped
PAPER_K = [19519.0, 252.7e3, 583.7e3, 581.2e3, 592.6e3, 710.3e3, 44.1]  # K1..K6, DMF stage 1


def _paper_frequencies_hz():
    """Undamped chain of eq. (7) with K8 infinite, solved here with SciPy."""
    n = len(PAPER_I)
    k = np.zeros((n, n))
    for i, ki in enumerate(PAPER_K):
        k[i:i + 2, i:i + 2] += ki * np.array([[1.0, -1.0], [-1.0, 1.0]])
    w2 = scipy.linalg.eigh(k, np.diag(PAPER_I), eigvals_only=True)
    return np.sqrt(np.clip(w2, 0, None)) / (2 * math.pi)


def _free_chain():
    model = cm.load_model(MODEL)
    rotor = replace(model.rotor, starter=None, engine=None, governor=None, ground_damping=(),
                    shaft_damping=(), arc_spring=ArcSpring((44.1,)))
    return replace(model, rotor=rotor)


def _spectrum_peak(signal, dt, f0):
    window = np.hanning(len(signal))
    spec = np.abs(np.fft.rfft((signal - signal.mean()) * window))
    freqs = np.fft.rfftfreq(len(signal), dt)
    band = np.flatnonzero(np.abs(freqs - f0) < 0.04 * f0)
    i = band[np.argmax(spec[band])]
    a, b, c = np.log(spec[i - 1:i + 2])
    return freqs[i] + 0.5 * (a - c) / (a - 2 * b + c) * (freqs[1] - freqs[0]), spec[i] / np.median(spec[band])


def test_simulated_chain_rings_at_the_eigenfrequencies():
    expected = _paper_frequencies_hz()
    model = _free_chain()
    np.testing.assert_allclose(model.rotor.natural_frequencies_hz(), expected, rtol=1e-10, atol=1e-4)
    tree = model.build_tree()
    for link, v in zip(tree.links, (3.0, -2.0, 1.0, -1.5, 2.0, -1.0, 0.5, 0.0)):
        link.v0 = v  # a kick that excites every mode
    dt = 2.5e-5
    raw = solve(tree, end_time=1.0, step=dt, solver="rk44")
    assert raw.ok
    twist = np.diff(raw.q, axis=1)  # shaft twists: every elastic mode shows in some of them
    for f0 in expected[2:]:
        peaks = [_spectrum_peak(twist[:, j], dt, f0) for j in range(twist.shape[1])]
        f, prominence = max(peaks, key=lambda p: p[1])
        assert prominence > 20, f"no clear peak near {f0:.1f} Hz"
        assert f == pytest.approx(f0, rel=2e-3)  # 1 Hz bins, interpolated
    # the DMF mode (3.77 Hz): period from the zero crossings of the DMF angle
    tree = model.build_tree()
    for link in tree.links:
        link.v0 = 1.0 if link.name != "I8+I9" else -1.0
    raw = solve(tree, end_time=3.0, step=1.5e-4, solver="rk44")
    angle = raw.q[:, -1] - raw.q[:, -2]
    up = np.flatnonzero((angle[:-1] < 0) & (angle[1:] >= 0))
    crossings = raw.time[up] - angle[up] * (raw.time[up + 1] - raw.time[up]) / (angle[up + 1] - angle[up])
    frequency = 1.0 / np.diff(crossings).mean()
    assert frequency == pytest.approx(expected[1], rel=1e-3)


@pytest.fixture(scope="module")
def baseline_run():
    from cpva_mbs.startup import simulate_startup

    model = cm.load_model(MODEL)
    return simulate_startup(model, end_time=3.5, progress=False)


def test_baseline_start_up_reaches_idle_through_the_resonance(baseline_run):
    result, report = baseline_run
    speed = result.channel("primary", 1) * 30 / math.pi
    late = result.time > 3.1
    assert abs(speed[late].mean() - 850.0) < 10.0  # the governor holds idle
    # the after-start flare: the governor follows its set-point (1100 rpm falling to idle)
    clock = result.channel("since_firing", 1)
    flare = (clock > 1.0) & (clock < 1.5)
    target = 1100.0 - 250.0 * clock[flare] / 2.5
    assert abs((speed[flare] - target).mean()) < 15.0
    # the metrics use the model file's phases (the paper's); detection runs too
    assert report.extra["phases_source"] == "model file"
    assert (report.phases.a_end, report.phases.c_start, report.phases.detected) == (0.4, 3.0, False)
    detected = report.extra["detected_phases"]
    assert 2.5 < detected["c_start"] < 3.2  # idle settles near the paper's 3 s
    assert result.extra["state:starter_engaged"][-1] == 0.0 and result.extra["state:ignition"][-1] == 1.0
    a, b, c = (report.metrics[k] for k in "ABC")
    assert 0.1 < detected["a_end"] < 0.6
    released = result.time[np.flatnonzero(result.extra["state:starter_engaged"] < 0.5)[0]]
    assert detected["a_end"] == released  # A ends when the starter lets go
    # B passes the DMF resonance: the largest relative angle and the least attenuation
    assert b.max_dmf_angle > a.max_dmf_angle > c.max_dmf_angle
    assert b.max_dmf_angle < result.meta["model"]["rotor"]["arc_spring"]["max_angle"]
    assert c.gamma > 0.9 and b.gamma < c.gamma
    # the DMF torque diagnostic is the spring + hysteresis torque the kernel applied
    torque = result.extra["dmf_torque"]
    assert np.isfinite(torque).all() and np.abs(torque).max() > 50.0


# The paper's Table 2 (test values), phases A 0-0.4 s, B 0.4-3 s, C after 3 s; speed
# fluctuation of the secondary (gearbox input), peak to valley per revolution.
TABLE2_ANGLE_PI = {"A": 0.0917, "B": 0.2361, "C": 0.0131}
TABLE2_SPEED_RPM = {"A": 124.3, "B": 203.7, "C": 9.0}


def test_calibrated_baseline_lands_near_the_papers_table_2(baseline_run):
    """The calibration of docs/dev/startup-calibration.md: DMF angles within a factor 1.5 of
    the measurement in every phase, the idle fluctuation within 1.5; the A and B speed
    fluctuations are the documented misses (factor < 2: the first window from rest in A, the
    first firings' non-linear run-up in B; see the next test and the calibration notes)."""
    from cpva_mbs.analysis.startup import Phases, analyse_startup

    result, default = baseline_run
    report = analyse_startup(result, phases=Phases(0.4, 3.0, float(result.time[-1]), detected=False))
    # the default start-up (no phases given) is this Table 2: the model file carries the phases
    assert {k: vars(m) for k, m in default.metrics.items()} == {k: vars(m) for k, m in report.metrics.items()}
    for name, paper in TABLE2_ANGLE_PI.items():
        ours = report.metrics[name].max_dmf_angle / math.pi
        assert abs(math.log(ours / paper)) < math.log(1.5), (name, ours)  # within a factor 1.5
    for name, factor in (("A", 2.0), ("B", 2.0), ("C", 1.5)):
        ours = report.metrics[name].speed_fluctuation_rpm[1]
        assert abs(math.log(ours / TABLE2_SPEED_RPM[name])) < math.log(factor), (name, ours)
    # the engine side at idle: the paper's ~130 rpm, inhibited to ~9 rpm on the secondary
    assert 80.0 < report.metrics["C"].speed_fluctuation_rpm[0] < 160.0


def test_phase_a_excess_is_the_window_that_starts_at_rest(baseline_run):
    """docs/dev/startup-calibration.md, attempts: phase A's 224 rpm is the one-revolution
    window that begins at rest (the run-up from 0 rpm is not a straight line, so the chord
    leaves it in); every later cranking window lies near the paper's 124.3 rpm."""
    from cpva_mbs.analysis.orders import resample_to_angle
    from cpva_mbs.analysis.startup import RPM, speed_fluctuation

    result, _ = baseline_run
    theta, t_grid, (secondary,) = resample_to_angle(result.time, result.channel("primary"),
                                                    [result.channel("rotor", 1)], 256)
    starts, length, pp = speed_fluctuation(theta, secondary, 256)
    centre = t_grid[starts + length // 2]
    in_a = centre <= 0.4
    first, cranking = pp[in_a][0] * RPM, pp[in_a][1:] * RPM
    assert t_grid[starts[0]] == 0.0 and first > 1.5 * TABLE2_SPEED_RPM["A"]
    assert abs(math.log(cranking.max() / TABLE2_SPEED_RPM["A"])) < math.log(1.2), cranking.max()


def test_startup_command_writes_metrics_and_figures(tmp_path, capsys):
    code = cli_main(["startup", str(MODEL), "--end-time", "1.5", "--phases", "0.4:1.0", "--out", str(tmp_path), "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["paper_metrics"]) >= {"a_A1max", "a_B2max_O2", "a_C1ave_O2", "gamma_C"}
    assert len(out["figures"]) == 4 and all(Path(f).exists() for f in out["figures"])
    assert (tmp_path / "startup.json").exists()


def test_startup_command_bad_input_is_one_line(tmp_path, capsys):
    rigid = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies" / "pm_order1.toml"
    assert cli_main(["startup", str(rigid), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "driveline" in err
    assert cli_main(["startup", str(MODEL), "--phases", "2:1", "--out", str(tmp_path)]) == 2


@pytest.mark.parametrize("patch, field", [
    ('shaft_stiffness = [19519.0, 252.7e3, 583.7e3, 581.2e3, 592.6e3, 710.3e3, "dmf", "dmf"]', "rotor.shaft_stiffness"),
    ("firing_order = [1, 3, 3, 2]", "rotor.engine.firing_order"),
    ("bore_mm = 86", "rotor.engine.bore_mm"),
])
def test_driveline_model_file_errors_name_the_field(tmp_path, patch, field):
    text = MODEL.read_text()
    if patch.startswith("shaft_stiffness"):
        text = "\n".join(patch if line.startswith("shaft_stiffness") else line for line in text.splitlines())
    else:
        text = text.replace("[rotor.engine]\n", f"[rotor.engine]\n{patch}\n")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert info.value.field == field and str(path) in str(info.value)


CPVA_MODEL = MODEL.with_name("startup_cpva.toml")


def test_order2_cpva_on_the_secondary_through_the_start_up(baseline_run, capsys):
    """The same start-up with a tuned order-2 CPVA on the secondary: at idle the absorber
    cancels the order-2 torque reaching the secondary, so its 2nd-order acceleration drops;
    the pendulum summary is what the result's swing history says."""
    from cpva_mbs.analysis.startup import Phases, analyse_startup
    from cpva_mbs.startup import absorber_summary, simulate_startup

    base, _ = baseline_run
    end = float(base.time[-1])
    phases = Phases(0.4, 3.0, end, detected=False)
    result, report = simulate_startup(cm.load_model(CPVA_MODEL), end_time=end, phases=phases, progress=False)
    without = analyse_startup(base, phases=phases)
    assert report.metrics["C"].secondary < 0.8 * without.metrics["C"].secondary
    # the engine side hardly changes (the DMF isolates it from the absorber)
    assert report.metrics["C"].primary == pytest.approx(without.metrics["C"].primary, rel=0.05)
    summary = report.extra["absorbers"]
    assert summary == absorber_summary(result, phases)
    swing = result.swing
    assert swing.shape[1] == 2 and np.allclose(swing[:, 0], swing[:, 1])  # identical pendula, synchronous
    wrapped = np.mod(swing[:, 0] + math.pi, 2 * math.pi) - math.pi  # independent of the summary's wrap
    for name in "ABC":
        lo, hi = phases.bounds(name)
        sel = (result.time >= lo) & (result.time <= hi)
        assert summary["max_swing_rad"][name][0] == pytest.approx(np.abs(wrapped[sel]).max(), abs=1e-9)
        turns = np.abs(np.floor(swing[sel, 0] / (2 * math.pi) + 0.5))  # nearest whole turn
        assert summary["turns_over_pivot"][name][0] >= int(np.ptp(turns))
    # at rest the pendula have no centrifugal stiffness: the starter jerk turns them over
    # their pivots during cranking; at idle they swing small, near the tuned-absorber amplitude
    assert summary["turns_over_pivot"]["A"][0] >= 1
    assert summary["turns_over_pivot"]["C"][0] == 0 and summary["max_swing_rad"]["C"][0] < 0.4
    assert "contact_max" not in summary  # a point mass has no end stop
