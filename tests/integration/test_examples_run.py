"""Every example script runs (quickly, in a fresh interpreter as a user runs it), and what it
prints and draws is checked against references written here: each example has a checker
below, which parses its printed numbers and reads the data of every figure it saves.

The checkers' references are closed forms and NumPy eigen/linear solves of docs/theory.md
§6's matrices, written from the model file and the seed paper's values, not taken from
cpva_mbs.
"""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

# the examples run Exudyn (linear studies of built models) in a child process
pytestmark = pytest.mark.exudyn

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))

# Runs the example as __main__ with Figure.savefig recording each saved figure's labels and
# line data into a JSON file (argv[1]); the PNGs are still written.
_RECORDING = """
import json, runpy, sys
from pathlib import Path
import matplotlib
matplotlib.use("Agg")
from matplotlib.figure import Figure
record, script = sys.argv[1], sys.argv[2]
sys.argv = sys.argv[2:]
saved, original = {}, Figure.savefig

def savefig(fig, path, *args, **kwargs):
    ax = fig.axes[0]
    saved[Path(path).name] = {
        "title": ax.get_title(), "xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(),
        "lines": [{"label": l.get_label(), "style": l.get_linestyle(), "marker": str(l.get_marker()),
                   "x": [float(v) for v in l.get_xdata()], "y": [float(v) for v in l.get_ydata()]}
                  for l in ax.lines]}
    return original(fig, path, *args, **kwargs)

Figure.savefig = savefig
try:
    runpy.run_path(script, run_name="__main__")
finally:
    Path(record).write_text(json.dumps(saved))
"""

NUMBER = r"([-+]?\d+(?:\.\d+)?)"


def _run(script: Path, tmp_path: Path) -> tuple[str, dict]:
    record = tmp_path / "figures.json"
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-c", _RECORDING, str(record), str(script), "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    figures = json.loads(record.read_text())
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs and pngs == sorted(figures)  # every figure written is a recorded one
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return proc.stdout, figures


def _line(figure: dict, label: str) -> tuple[np.ndarray, np.ndarray]:
    (found,) = [line for line in figure["lines"] if line["label"] == label]
    return np.array(found["x"]), np.array(found["y"])


# -- docs/theory.md §6, written here: primary, secondary, point-mass pendulum on the secondary
def _matrices(j1, j2, k, m, r, length, speed):
    """M, K of the DMF with a point-mass pendulum (rho_g = 0) on its secondary at ``speed`` rad/s."""
    c = m * (length**2 + r * length)
    mass = np.array([[j1, 0.0, 0.0], [0.0, j2 + m * (r + length) ** 2, c], [0.0, c, m * length**2]])
    stiff = np.array([[k, -k, 0.0], [-k, k, 0.0], [0.0, 0.0, m * r * length * speed**2]])
    return mass, stiff


def _natural_hz(mass, stiff) -> np.ndarray:
    lam = np.linalg.eigvals(np.linalg.solve(mass, stiff)).real
    return np.sort(np.sqrt(np.clip(lam, 0.0, None))) / (2 * math.pi)


def _response(mass, stiff, w: float, torque: float, dof: int, at: int = 0) -> float:
    """|X_dof| for the torque amplitude on coordinate ``at`` at w rad/s (undamped)."""
    force = np.zeros(len(mass))
    force[at] = torque
    return float(abs(np.linalg.solve(stiff - w**2 * mass, force)[dof]))


def check_seed_dmf_linear_studies(stdout: str, figures: dict) -> None:
    """The seed DMF-CPVA's linear studies (docs/theory.md §6)."""
    model = tomllib.loads((ROOT / "models" / "mall_dmf_cpva" / "seed_dmf_cpva_order2.toml").read_text())
    rot, (pend,) = model["rotor"], model["absorbers"]
    j1, j2, k = rot["primary_inertia"], rot["secondary_inertia"], rot["arc_spring"]["stiffness"]
    m, r, length = pend["mass"], pend["pivot_radius"], pend["length"]
    rpm = math.pi / 30

    def at_rpm(speed_rpm):
        return _matrices(j1, j2, k, m, r, length, speed_rpm * rpm)

    # omega0 of the DMF alone, printed with 3 decimals (half a unit: 5e-4)
    w0 = math.sqrt(k * (j1 + j2) / (j1 * j2))
    got = re.search(rf"omega0 = .* = {NUMBER} rad/s = {NUMBER} Hz", stdout)
    assert float(got.group(1)) == pytest.approx(w0, abs=5e-4)
    assert float(got.group(2)) == pytest.approx(w0 / (2 * math.pi), abs=5e-4)

    # veering: the minimum over speed of the gap between the two elastic branches, found here
    # by a bounded minimisation of our own eigen-solve (printed 0.1 rpm / 1e-3 Hz: half units)
    (veer,) = re.findall(rf"veering at {NUMBER} rpm: gap {NUMBER} Hz around {NUMBER} Hz", stdout)
    speed, gap, centre = map(float, veer)

    def branch_gap(s):
        f = _natural_hz(*at_rpm(s))
        return f[2] - f[1]

    best = minimize_scalar(branch_gap, bounds=(speed - 50, speed + 50), method="bounded", options={"xatol": 1e-6})
    assert speed == pytest.approx(best.x, abs=0.05 + 1e-3)
    assert gap == pytest.approx(best.fun, abs=5e-4)
    assert centre == pytest.approx(_natural_hz(*at_rpm(best.x))[1:].mean(), abs=5e-4)

    # the order-2 resonance: where an elastic branch meets 2 Omega. The example interpolates
    # linearly between its 60 samples (--quick: 0-3000 rpm); done here on our own eigen-solve
    # at the same speeds it gives the printed speed to its 0.1 rpm; the exact root (brentq on
    # det(K - (2 Omega)^2 M)) lies in the same sample interval; the frequency is on the
    # order-2 line to the printed digits
    (res,) = re.findall(rf"order-2 resonance at {NUMBER} rpm \({NUMBER} Hz\)", stdout)
    speed, freq = map(float, res)
    grid = np.linspace(0.0, 3000.0, 60)
    miss = np.array([[f - 2 * s / 60 for f in _natural_hz(*at_rpm(s))[1:]] for s in grid])
    miss[np.abs(miss) < 1e-9] = np.nan  # at 0 rpm the pendulum branch and the line both start at 0 Hz
    roots = []
    for j in range(miss.shape[1]):
        for a in np.flatnonzero(np.sign(miss[:-1, j]) * np.sign(miss[1:, j]) < 0):
            roots.append((grid[a] - miss[a, j] * (grid[a + 1] - grid[a]) / (miss[a + 1, j] - miss[a, j]), a))
    ((interpolated, a),) = roots
    assert speed == pytest.approx(interpolated, abs=0.05 + 1e-9)
    exact = brentq(lambda s: np.linalg.det(at_rpm(s)[1] - (2 * s * rpm) ** 2 * at_rpm(s)[0]), grid[a], grid[a + 1])
    assert grid[a] < exact < grid[a + 1]
    assert freq == pytest.approx(2 * speed / 60, abs=5e-4 + 2 * 0.05 / 60)

    camp = figures["campbell.png"]
    assert (camp["xlabel"], camp["ylabel"]) == ("mean speed [rpm]", "natural frequency [Hz]")
    modes = [line for line in camp["lines"] if line["label"].startswith("mode ")]
    assert [line["label"].split(" (")[0] for line in modes] == ["mode 1", "mode 2"]
    speeds = np.array(modes[0]["x"])
    assert np.allclose(speeds, np.linspace(0.0, 3000.0, 60), rtol=0, atol=1e-9)  # --quick: 60 speeds
    expected = np.array([_natural_hz(*at_rpm(s))[1:] for s in speeds])
    for j, line in enumerate(modes):
        assert np.allclose(line["y"], expected[:, j], rtol=1e-9, atol=1e-9)
    (order_line,) = [line for line in camp["lines"] if line["style"] == "--"]
    assert np.allclose(order_line["y"], 2 * np.array(order_line["x"]) / 60, rtol=1e-12)

    # tuning study (seed values, 300 rpm, 40 N m on the primary): the secondary's first
    # minimum is its zero at w = n Omega (the pendulum's anti-resonance), the second the
    # minimum between the two resonances, found here by our own minimisation (4 decimals)
    seed_k, seed_speed, torque = 20.0 * 180 / math.pi, 300 * rpm, 40.0
    seed_w0 = math.sqrt(seed_k * (0.2 + 0.08) / (0.2 * 0.08))
    rows = re.findall(rf"tuned to order {NUMBER}: secondary minima at sigma = {NUMBER}, {NUMBER}", stdout)
    assert [float(n) for n, *_ in rows] == [1.8, 1.9, 2.0, 2.1, 2.2]
    tuning = figures["tuning.png"]
    assert tuning["xlabel"] == "σ = ω/ω0 [-]" and tuning["ylabel"] == "secondary amplitude [rad], T = 40 N m"
    for n, first, second in rows:
        n, first, second = float(n), float(first), float(second)
        mats = _matrices(0.2, 0.08, seed_k, 0.5, 0.1, 0.1 / n**2, seed_speed)
        assert first == pytest.approx(n * seed_speed / seed_w0, abs=5e-5)
        local = minimize_scalar(lambda s: _response(*mats, s * seed_w0, torque, 1),
                                bounds=(second - 0.01, second + 0.01), method="bounded", options={"xatol": 1e-9})
        assert second == pytest.approx(local.x, abs=5e-5 + 1e-6)
        sigma, amplitude = _line(tuning, f"tuned order {n:.3g}")
        expected = [_response(*mats, s * seed_w0, torque, 1) for s in sigma]
        assert np.allclose(amplitude, expected, rtol=1e-9, atol=1e-12 * max(expected))
    sigma, alone = _line(tuning, "DMF without CPVA")
    dmf_m, dmf_k = np.diag([0.2, 0.08]), np.array([[seed_k, -seed_k], [-seed_k, seed_k]])
    assert np.allclose(alone, [_response(dmf_m, dmf_k, s * seed_w0, torque, 1) for s in sigma], rtol=1e-9)

    # equal total inertia J1 + J2 (seed values; pendulum tuned to 2.1, order-2 excitation with
    # the speed varying: w = 2 Omega): the four set-ups written from the figure's definitions
    comp = figures["comparison.png"]
    assert comp["xlabel"] == "excitation frequency [Hz]" and comp["ylabel"] == "output amplitude [rad], T = 40 N m"
    total, pl = 0.28, 0.1 / 2.1**2
    ja = 0.5 * (0.1 + pl) ** 2  # locked inertia of the pendulum
    assert "Equal total inertia 0.28 kg m²" in comp["title"]
    c = 0.5 * (pl**2 + 0.1 * pl)

    def expected(name, w):
        speed = w / 2.0
        if name == "DMF":
            return _response(dmf_m, dmf_k, w, torque, 1)
        if name == "DMF + CPVA":
            return _response(*_matrices(0.2, 0.08 - ja, seed_k, 0.5, 0.1, pl, speed), w, torque, 1)
        if name == "CPVA":  # rigid rotor J - J_a with the pendulum
            mass = np.array([[total - ja + 0.5 * (0.1 + pl) ** 2, c], [c, 0.5 * pl**2]])
            return _response(mass, np.diag([0.0, 0.5 * 0.1 * pl * speed**2]), w, torque, 0)
        ka = ja * (2.1 * seed_speed) ** 2  # torsional absorber tuned like the pendulum at 300 rpm
        return _response(np.diag([total - ja, ja]), np.array([[ka, -ka], [-ka, ka]]), w, torque, 0)

    for name in ("torsional absorber", "DMF", "CPVA", "DMF + CPVA"):
        hz, amplitude = _line(comp, name)
        want = np.array([expected(name, 2 * math.pi * f) for f in hz])
        shown = np.isfinite(amplitude)  # zeros are not drawn on the log axis
        assert shown.mean() > 0.9
        assert np.allclose(amplitude[shown], want[shown], rtol=1e-8, atol=1e-12 * want.max()), name
    assert "figures written to" in stdout


def check_optimize_cs_order1(stdout: str, figures: dict) -> None:
    """The optimisation example's table against its inputs: the paper's slot radius is the model
    file's, the start is tuned exactly to order 1 (its file's tuning_order), the optimum stays in
    the example's bounds, a design's worst %Att is the minimum of its speeds', a design is
    feasible exactly when every speed finished and its yield meets 90 %, and the drawn %Att are
    the printed ones."""
    paper = tomllib.loads((ROOT / "models" / "cirelli_morphologies" / "cs_conv_order1.toml").read_text())
    start = tomllib.loads((ROOT / "models" / "cirelli_morphologies" / "cs_conv_order1_tuned.toml").read_text())
    header = next(line for line in stdout.splitlines() if line.startswith("design   |"))
    speeds = [float(v) for v in re.findall(r"(\d+) rpm", header)]
    assert speeds, header
    rows = {}
    for line in stdout.splitlines():
        cells = [c.strip() for c in line.split("|")]
        if cells[0] in ("paper", "start", "optimum"):
            percent = [float(c) if re.fullmatch(NUMBER, c) else math.nan for c in cells[4:4 + len(speeds)]]
            worst, yield_cell, feasible = cells[4 + len(speeds):]
            rows[cells[0]] = dict(order=float(cells[1]), link_mm=float(cells[2]), radius_mm=float(cells[3]),
                                  percent=percent, worst=None if worst == "-" else float(worst),
                                  yield_=None if yield_cell == "n/a" else float(yield_cell.rstrip(" %")),
                                  feasible=feasible == "True")
    assert set(rows) == {"paper", "start", "optimum"}, stdout
    assert rows["paper"]["link_mm"] == pytest.approx(1e3 * paper["absorbers"][0]["link_length"], abs=5e-4), rows
    assert rows["start"]["order"] == pytest.approx(start["absorbers"][0]["tuning_order"], abs=5e-5), rows
    best = rows["optimum"]
    assert 0.99 - 5e-5 <= best["order"] <= 1.05 + 5e-5 and 4.0 - 5e-3 <= best["radius_mm"] <= 6.0 + 5e-3, best
    for name, row in rows.items():
        finished = all(np.isfinite(row["percent"]))
        if finished:
            assert row["worst"] == pytest.approx(min(row["percent"]), abs=5e-3), (name, row)
        else:
            assert row["worst"] is None, (name, row)
        assert row["feasible"] == (finished and row["yield_"] is not None and row["yield_"] >= 90.0), (name, row)
    (figure,) = [f for name, f in figures.items() if name == "optimize_cs_order1.png"]
    for name in rows:
        (line,) = [li for li in figure["lines"] if li["label"].startswith(("start" if name == "start" else name))]
        assert line["x"] == speeds, (name, line["x"])
        drawn = np.array(line["y"])
        assert np.allclose(drawn, rows[name]["percent"], atol=5e-3, equal_nan=True), (name, drawn, rows[name])
    assert re.search(r"(\d+) designs evaluated", stdout), stdout


def check_draw_mechanism(stdout: str, figures: dict) -> None:
    """The README's still: the CS order-1 model's eight pendula at a swing of 0.2 rad. The printed
    roller centres of pendulum 0 are the four-bar's joints at that swing (docs/theory.md §3:
    A0, B0 = (-+a, r), a = r tan(Psi/2), link A along pi/2 - alpha + beta; B on its circle about
    B0), and each drawn roller-centre path (the dashed lines, mm) is an arc of radius l' about
    one of the 16 slot centres, every slot centre holding one."""
    table = tomllib.loads((ROOT / "models" / "cirelli_morphologies" / "cs_conv_order1.toml").read_text())
    pend = table["absorbers"][0]
    r, lk, count = pend["chord_distance"], pend["link_length"], pend["count"]
    a = r * math.tan(0.5 * math.radians(pend["chord_angle_deg"]))
    beta = 0.2
    phi = 0.5 * math.pi - math.radians(pend["link_angle_deg"]) + beta
    joint_a = 1e3 * (np.array([-a, r]) + lk * np.array([math.cos(phi), math.sin(phi)]))
    centres = {tag: np.array([float(x), float(y)]) for tag, x, y in
               re.findall(rf"roller roller_slot\[0\]\.0\.([AB]): centre \({NUMBER}, {NUMBER}\) mm", stdout)}
    assert sorted(centres) == ["A", "B"], stdout
    assert np.allclose(centres["A"], joint_a, atol=6e-5)  # printed to 1e-4 mm
    assert abs(np.hypot(*(centres["B"] - 1e3 * np.array([a, r]))) - 1e3 * lk) < 1e-4
    (figure,) = figures.values()
    assert "0.2 rad" in figure["title"] and (figure["xlabel"], figure["ylabel"]) == ("x (mm)", "y (mm)")
    slot_centres = []
    for k in range(count):
        c, s = math.cos(2 * math.pi * k / count), math.sin(2 * math.pi * k / count)
        slot_centres += [1e3 * np.array([c * x - s * r, s * x + c * r]) for x in (-a, a)]
    paths = [line for line in figure["lines"] if line["style"] == "--"]
    assert len(paths) == len(slot_centres) == 2 * count
    used = []
    for line in paths:
        xy = np.column_stack([line["x"], line["y"]])
        (j,) = [j for j, c in enumerate(slot_centres) if np.allclose(np.hypot(*(xy - c).T), 1e3 * lk, atol=1e-9)]
        used.append(j)
    assert sorted(used) == list(range(2 * count))


from tests.integration.test_unison import check_unison_threshold  # noqa: E402 (its physics lives there)

CHECKS = {"seed_dmf_linear_studies": check_seed_dmf_linear_studies, "unison_threshold": check_unison_threshold,
          "optimize_cs_order1": check_optimize_cs_order1, "draw_mechanism": check_draw_mechanism}


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs_and_prints_and_draws_its_analysis(script, tmp_path):
    assert script.stem in CHECKS, f"{script.name} has no content check in this file"
    stdout, figures = _run(script, tmp_path)
    CHECKS[script.stem](stdout, figures)


def test_there_are_examples():
    assert EXAMPLES
