"""Start-up driveline: natural frequencies of the simulated chain vs an eigen-solve written
here, the explicit step vs RK44's stability bound, the shipped baseline start-up (the README's
Table 2 and timing: code-only regression values in tests/regression/startup_baseline.toml,
compared with the paper's Table 2 where the README claims agreement), its step convergence,
the start-up command's printed table, and the order-2 CPVA variant."""
from __future__ import annotations

import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.cli import main as cli_main
from cpva_mbs.run.exudyn import solve
from cpva_mbs.core.errors import ModelError
from cpva_mbs.components.rotors.dmf import ArcSpring
from tests.regression import load

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

BASELINE = load("startup_baseline")
CPVA = load("startup_cpva")

MODEL = Path(__file__).resolve().parents[2] / "models" / "zeng_dmf_startup" / "startup_baseline.toml"
PAPER_I = [0.00515, 0.00978, 0.0072, 0.0075, 0.0081, 0.009, 0.133, 0.062 + 0.0781]  # I8 + I9 lumped
PAPER_K = [19519.0, 252.7e3, 583.7e3, 581.2e3, 592.6e3, 710.3e3, 44.1]  # K1..K6, DMF stage 1


def _paper_frequencies_hz(dmf_stiffness: float = PAPER_K[-1]):
    """Undamped chain of eq. (7) with K8 infinite, solved here with SciPy; the DMF (K7) at
    ``dmf_stiffness`` (N m/rad, default stage 1)."""
    n = len(PAPER_I)
    k = np.zeros((n, n))
    for i, ki in enumerate(PAPER_K[:-1] + [dmf_stiffness]):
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


# README: "`cpva-mbs linear ...` gives the chain's 8 modes" (DMF at stage 1), Hz
README_MODES_HZ = (0.0, 3.77, 279.4, 470.1, 972.6, 1562.0, 2171.0, 2598.0)


def test_simulated_chain_rings_at_the_eigenfrequencies():
    expected = _paper_frequencies_hz()
    # the README's list is the eigen-solve at its printed precision (half a unit of the last digit)
    for printed, f in zip(README_MODES_HZ, expected):
        decimals = {3.77: 2, 1562.0: 0, 2171.0: 0, 2598.0: 0}.get(printed, 1)
        assert abs(f - printed) <= 0.5 * 10.0**-decimals, (printed, f)
    model = _free_chain()
    np.testing.assert_allclose(model.rotor.natural_frequencies_hz(), expected, rtol=1e-10, atol=1e-4)
    tree = build_tree(model)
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
    tree = build_tree(model)
    for link in tree.links:
        link.v0 = 1.0 if link.name != "I8+I9" else -1.0
    raw = solve(tree, end_time=3.0, step=1.5e-4, solver="rk44")
    angle = raw.q[:, -1] - raw.q[:, -2]
    up = np.flatnonzero((angle[:-1] < 0) & (angle[1:] >= 0))
    crossings = raw.time[up] - angle[up] * (raw.time[up + 1] - raw.time[up]) / (angle[up + 1] - angle[up])
    frequency = 1.0 / np.diff(crossings).mean()
    assert frequency == pytest.approx(expected[1], rel=1e-3)


def test_default_step_is_rk44s_stability_bound_on_the_stiffest_chain():
    """README: "RK44 at the chain's explicit stability step 1.5e-4 s (the crank shafts ring at
    up to 2.6 kHz)". Classical RK4's amplification R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 has
    |R(i y)| = 1 at y = 2 sqrt(2) on the imaginary axis (undamped modes); the chain's highest
    mode (DMF on its stiffest stage, eigen-solve above) with the 0.9 safety factor, rounded
    down to two digits, gives the step."""
    y = 2.0 * math.sqrt(2.0)
    z = 1j * y
    assert abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) == pytest.approx(1.0, abs=1e-12)
    assert abs(1 + 1.01 * z + (1.01 * z) ** 2 / 2 + (1.01 * z) ** 3 / 6 + (1.01 * z) ** 4 / 24) > 1.0  # the edge
    f_max = _paper_frequencies_hz(2644.4)[-1]  # stage 5 of plan 1
    assert 2.5e3 < f_max < 2.7e3  # "up to 2.6 kHz"
    raw = 0.9 * y / (2 * math.pi * f_max)
    expected = math.floor(raw / 1e-5) * 1e-5  # two significant digits, rounded down
    assert expected == pytest.approx(1.5e-4, rel=1e-12)
    model = cm.load_model(MODEL)
    assert model.rotor.stable_step("rk44") == pytest.approx(expected, rel=1e-12)


@pytest.fixture(scope="module")
def baseline_run():
    """The baseline start-up as `cpva-mbs startup` runs it: the model file's 5 s, its phases,
    RK44 at the stable step (the README's Table 2 is this run)."""
    from cpva_mbs.workflows.startup import simulate_startup

    model = cm.load_model(MODEL)
    return simulate_startup(model, progress=False)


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


# The start-up paper, Table 2 (test values), phases A 0-0.4 s, B 0.4-3 s, C after 3 s; speed
# fluctuation of the secondary (gearbox input), peak to valley. Phase C's test value is
# printed as "about 9 rpm".
TABLE2_ANGLE_PI = {"A": 0.0917, "B": 0.2361, "C": 0.0131}
TABLE2_SPEED_RPM = {"A": 124.3, "B": 203.7, "C": 9.0}


def test_baseline_is_table_2_and_lands_near_the_paper(baseline_run):
    """README Table 2, "ours" (regression values), and its comparison with the paper: "the
    angles are within 25 % and the idle fluctuation within 8 %; the A and B fluctuations are
    1.8x and 1.7x the paper's" (the paper gives no starter curve and no pressure trace, so
    this is the calibration's claim, docs/dev/startup-calibration.md, checked as stated)."""
    from cpva_mbs.analysis.startup import Phases, analyse_startup

    result, default = baseline_run
    report = analyse_startup(result, phases=Phases(0.4, 3.0, float(result.time[-1]), detected=False))
    # the default start-up (no phases given) is this Table 2: the model file carries the phases
    assert {k: vars(m) for k, m in default.metrics.items()} == {k: vars(m) for k, m in report.metrics.items()}
    for name in "ABC":
        m = report.metrics[name]
        BASELINE.check(f"{name}.max_dmf_angle_pi", m.max_dmf_angle / math.pi)
        BASELINE.check(f"{name}.speed_pp_secondary_rpm", m.speed_fluctuation_rpm[1])
    BASELINE.check("C.speed_pp_primary_rpm", report.metrics["C"].speed_fluctuation_rpm[0])  # engine side, idle
    BASELINE.check("C.a_C2ave_O2", report.paper_metrics()["a_C2ave_O2"])
    for name, paper in TABLE2_ANGLE_PI.items():
        ours = report.metrics[name].max_dmf_angle / math.pi
        assert abs(ours / paper - 1) < 0.25, (name, ours, paper)  # README: "within 25 %"
    idle = report.metrics["C"].speed_fluctuation_rpm[1]
    assert abs(idle / TABLE2_SPEED_RPM["C"] - 1) < 0.08, idle  # README: "within 8 %"
    for name, factor in (("A", 1.8), ("B", 1.7)):  # README prints one decimal
        ratio = report.metrics[name].speed_fluctuation_rpm[1] / TABLE2_SPEED_RPM[name]
        assert abs(ratio - factor) <= 0.05, (name, ratio)


def test_baseline_timing(baseline_run):
    """README timing line: "cranking at ~190 rpm, first firing 0.41 s, starter release 0.50 s,
    resonance (300-600 rpm) crossed at 0.45-0.6 s, idle settled (within 1 %) from 2.97 s"."""
    result, report = baseline_run
    t = result.time
    fired = float(t[np.flatnonzero(result.extra["state:ignition"] > 0.5)[0]])
    released = float(t[np.flatnonzero(result.extra["state:starter_engaged"] < 0.5)[0]])
    BASELINE.check("timing.first_firing_s", fired)
    BASELINE.check("timing.starter_release_s", released)
    BASELINE.check("timing.idle_settled_s", report.extra["detected_phases"]["c_start"])
    # cranking speed: the crank's mean speed over the whole half revolution from pi to 2 pi
    # (the four cylinders reach TDC every pi: one compression pulse), the last one cranked
    # before the first firing (at 2.5 pi, after the engine's 1.25 synchronising revolutions)
    angle = result.channel("primary")
    assert 2 * math.pi < np.interp(fired, t, angle) < 3 * math.pi
    t_pi, t_2pi = np.interp([math.pi, 2 * math.pi], angle, t)  # the crank does not rock back here
    assert np.all(np.diff(angle[(t >= t_pi) & (t <= t_2pi)]) > 0)
    BASELINE.check("timing.cranking_rpm", math.pi / (t_2pi - t_pi) * 30 / math.pi)
    rpm = result.channel("primary", 1) * 30 / math.pi
    t300, t600 = (float(t[np.flatnonzero(rpm >= v)[0]]) for v in (300.0, 600.0))
    assert 0.45 <= t300 < t600 <= 0.6, (t300, t600)


def test_phase_a_excess_is_the_window_that_starts_at_rest(baseline_run):
    """docs/dev/startup-calibration.md, attempts: phase A's 224 rpm is the one-revolution
    window that begins at rest (the run-up from 0 rpm is not a straight line, so the chord
    leaves it in); every later cranking window lies near the paper's 124.3 rpm."""
    from cpva_mbs.analysis.orders import resample_to_angle
    from cpva_mbs.analysis.startup import speed_fluctuation
    from cpva_mbs.core.units import RAD_S_TO_RPM as RPM

    result, _ = baseline_run
    theta, t_grid, (secondary,) = resample_to_angle(result.time, result.channel("primary"),
                                                    [result.channel("rotor", 1)], 256)
    starts, length, pp = speed_fluctuation(theta, secondary, 256)
    centre = t_grid[starts + length // 2]
    in_a = centre <= 0.4
    first, cranking = pp[in_a][0] * RPM, pp[in_a][1:] * RPM
    assert t_grid[starts[0]] == 0.0 and first > 1.5 * TABLE2_SPEED_RPM["A"]
    assert abs(math.log(cranking.max() / TABLE2_SPEED_RPM["A"])) < math.log(1.2), cranking.max()
    # README: "only the first window (0-0.34 s, from rest to 250 rpm) exceeds the paper;
    # every later cranking window gives 105-126 rpm (paper 124.3)"
    BASELINE.check("windows.A_first_end_s", t_grid[starts[0] + length])
    in_first = result.time <= t_grid[starts[0] + length]
    BASELINE.check("windows.A_first_peak_rpm", result.channel("rotor", 1)[in_first].max() * RPM)
    BASELINE.check("windows.A_cranking_min_rpm", cranking.min())
    BASELINE.check("windows.A_cranking_max_rpm", cranking.max())
    # README: "in B the windows holding the first firings and the flare (0.44-0.60 s) give
    # 250-341 rpm, the later ones < 150 rpm" (measured: the window centred at 0.606 s still
    # gives 225 rpm; from 0.62 s on they are below 150 rpm, docs/dev/startup-calibration.md)
    flare = pp[(centre >= 0.44) & (centre <= 0.60)] * RPM
    BASELINE.check("windows.B_flare_min_rpm", flare.min())
    BASELINE.check("windows.B_flare_max_rpm", flare.max())
    assert np.all(pp[(centre >= 0.62) & (centre <= 3.0)] * RPM < 150.0)


def test_startup_command_writes_metrics_and_figures(tmp_path, capsys):
    code = cli_main(["startup", str(MODEL), "--end-time", "1.5", "--phases", "0.4:1.0", "--out", str(tmp_path), "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["paper_metrics"]) >= {"a_A1max", "a_B2max_O2", "a_C1ave_O2", "gamma_C"}
    assert len(out["figures"]) == 4 and all(Path(f).exists() for f in out["figures"])
    assert (tmp_path / "startup.json").exists()


def test_startup_command_prints_table_2(baseline_run, monkeypatch, tmp_path, capsys):
    """README: "`cpva-mbs startup models/zeng_dmf_startup/startup_baseline.toml` ... the
    command above prints exactly these numbers". The command is run on the fixture's start-up
    (simulating it again would cost the suite another run): it must ask for exactly the
    fixture's run -- the model file as it is -- and print Table 2 from it."""
    import cpva_mbs.workflows.startup as startup

    calls = []

    def fixture_run(model, **kwargs):
        calls.append((Path(model.path), kwargs))
        return baseline_run

    monkeypatch.setattr(startup, "simulate_startup", fixture_run)
    assert cli_main(["startup", str(MODEL), "--out", str(tmp_path), "--no-plots", "--quiet"]) == 0
    assert calls == [(MODEL, {"end_time": None, "step": None, "phases": None, "progress": False,
                              "failed_result_path": tmp_path / f"{MODEL.stem}_failed.npz"})]
    out = capsys.readouterr().out
    assert "phases (from the model file's [analysis] phases): A 0-0.4 s, B 0.4-3 s, C 3-5 s" in out
    found = re.search(r"detected: starter released at ([\d.]+) s, idle settled within 1 % from ([\d.]+) s", out)
    BASELINE.check("timing.starter_release_s", float(found[1]))
    BASELINE.check("timing.idle_settled_s", float(found[2]))
    rows = {m[1]: m for m in re.finditer(r"^([ABC]) .*\(([\d.]+)pi\)\s+([\d.]+) / ([\d.]+)$", out, re.M)}
    assert sorted(rows) == ["A", "B", "C"], out
    for name, row in rows.items():
        BASELINE.check(f"{name}.max_dmf_angle_pi", float(row[2]))
        BASELINE.check(f"{name}.speed_pp_secondary_rpm", float(row[4]))
    BASELINE.check("C.speed_pp_primary_rpm", float(rows["C"][3]))


@pytest.mark.slow
def test_half_the_step_gives_the_same_dmf_angles(baseline_run):
    """README: "RK44 at the chain's explicit stability step 1.5e-4 s; half the step gives the
    same DMF angles to 1e-4 rad": Table 2's max DMF angle per phase at h and h/2 (measured:
    within 1e-5 rad). The DMF-angle history itself differs by up to 1.2e-4 rad (in B, at the
    flare, 0.60 s): the starter release, the ignition and the hysteresis anchor switch at step
    ends, an O(h) timing error; it is recorded as a regression value, not asserted at 1e-4 rad."""
    from cpva_mbs.workflows.startup import simulate_startup

    coarse, coarse_report = baseline_run
    h = float(np.diff(coarse.time[:2])[0])
    assert h == pytest.approx(1.5e-4, rel=1e-9)
    fine, fine_report = simulate_startup(cm.load_model(MODEL), step=h / 2, progress=False)
    np.testing.assert_allclose(fine.time[::2], coarse.time, atol=1e-9)
    for name in "ABC":
        a, b = coarse_report.metrics[name].max_dmf_angle, fine_report.metrics[name].max_dmf_angle
        assert abs(a - b) < 1e-4, (name, a, b)  # the README's 1e-4 rad
    # the history's largest change, a code-only number the README quotes (regression value)
    history = np.abs(fine.channel("dmf_angle")[::2] - coarse.channel("dmf_angle")).max()
    BASELINE.check("half_step.history_max_diff_rad", history)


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


def test_order2_cpva_on_the_secondary_through_the_start_up(baseline_run):
    """The same start-up with a tuned order-2 CPVA on the secondary: at idle the absorber
    cancels the order-2 torque reaching the secondary, so its 2nd-order acceleration drops;
    the pendulum summary is what the result's swing history says (counted here
    independently); the README's startup_cpva numbers are regression values."""
    from cpva_mbs.analysis.startup import Phases, analyse_startup
    from cpva_mbs.workflows.startup import simulate_startup

    base, _ = baseline_run
    end = float(base.time[-1])
    phases = Phases(0.4, 3.0, end, detected=False)  # the model file's, as `cpva-mbs startup` uses them
    result, report = simulate_startup(cm.load_model(CPVA_MODEL), end_time=end, phases=phases, progress=False)
    without = analyse_startup(base, phases=phases)
    assert report.metrics["C"].secondary < 0.8 * without.metrics["C"].secondary
    # the engine side hardly changes (the DMF isolates it from the absorber)
    assert report.metrics["C"].primary == pytest.approx(without.metrics["C"].primary, rel=0.05)
    summary = report.extra["absorbers"]
    swing = result.swing
    assert swing.shape[1] == 2 and np.allclose(swing[:, 0], swing[:, 1])  # identical pendula, synchronous
    assert summary["pendula"] == result.pendulum_labels
    wrapped = np.mod(swing[:, 0] + math.pi, 2 * math.pi) - math.pi  # independent of the summary's wrap
    # which 2 pi interval around 0 the swing is in: it changes when the swing passes an odd
    # multiple of pi, i.e. the pendulum goes over its pivot (upside down)
    interval = np.floor(swing[:, 0] / (2 * math.pi) + 0.5)
    assert np.abs(np.diff(swing[:, 0])).max() < math.pi  # every pass is seen as a change of interval
    for name in "ABC":
        lo, hi = phases.bounds(name)
        sel = (result.time >= lo) & (result.time <= hi)
        assert summary["max_swing_rad"][name] == pytest.approx([np.abs(wrapped[sel]).max()] * 2, abs=1e-9)
        both = sel[1:] & sel[:-1]
        passes = int(np.abs(np.diff(interval))[both].sum())
        assert summary["turns_over_pivot"][name] == [passes, passes], name
    assert summary["max_swing_deg"] == pytest.approx(math.degrees(np.abs(wrapped).max()), rel=1e-12)
    # at rest the pendula have no centrifugal stiffness: the starter jerk turns them over
    # their pivots during cranking; at idle they swing small, near the tuned-absorber amplitude
    assert summary["turns_over_pivot"]["C"][0] == 0 and summary["max_swing_rad"]["C"][0] < 0.4
    assert "contact_max" not in summary  # a point mass has no end stop
    # README: "turns each once over its pivot in phase A; they swing at most 1.80 rad in B and
    # 0.21 rad in C, and the secondary's idle order-2 acceleration falls from 64.5 to 38.4
    # rad/s^2 (-40 %), its idle fluctuation from 8.3 to 4.7 rpm"
    CPVA.check("turns_over_pivot_A", summary["turns_over_pivot"]["A"][0])
    CPVA.check("max_swing_B_rad", summary["max_swing_rad"]["B"][0])
    CPVA.check("max_swing_C_rad", summary["max_swing_rad"]["C"][0])
    with_cpva, without_cpva = report.metrics["C"].secondary, without.metrics["C"].secondary
    CPVA.check("a_C2ave_O2", with_cpva)
    BASELINE.check("C.a_C2ave_O2", without_cpva)
    CPVA.check("a_C2ave_O2_change_percent", 100.0 * (with_cpva / without_cpva - 1.0))
    CPVA.check("C.speed_pp_secondary_rpm", report.metrics["C"].speed_fluctuation_rpm[1])
    BASELINE.check("C.speed_pp_secondary_rpm", without.metrics["C"].speed_fluctuation_rpm[1])
