"""``cpva-mbs linear`` (:mod:`cpva_mbs.cli.linear`; no Exudyn): the natural frequencies, mode
shapes and Campbell sweep of the paper's order-1 point masses against an independent
linearisation (the generalised eigenproblem of the rotor and two point masses, written out
here), the figures and their default folder, and bad ``--speeds`` and model files (exit 2,
one line naming the flag or file)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.linalg import eigh

import cpva_mbs as cm
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.exit_codes import ExitCode

from .conftest import PM1, one_error_line

PNG = b"\x89PNG\r\n\x1a\n"


def _frequencies_hz(model, speed_rpm: float) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies (Hz, ascending) and mode shapes of a rigid rotor J carrying N point
    masses m on pivots at r' and rods of length rho, linearised about steady rotation at
    Omega: coordinates (rotor angle, swing of each pendulum relative to the rotor). Kinetic
    energy: J th'^2 / 2 + sum m |d/dt (r' e(th) + rho e(th + phi))|^2 / 2, so M = [[J + N m
    (r' + rho)^2, m rho (r' + rho) ...], [m rho (r' + rho), m rho^2], ...]; the centrifugal
    field gives each swing the stiffness m r' rho Omega^2."""
    (group,) = model.absorbers
    inertia, n, m, r, rho = model.rotor.inertia, group.count, group.mass, group.pivot_radius, group.length
    omega = speed_rpm * 2.0 * math.pi / 60.0
    mass, stiff = np.zeros((n + 1, n + 1)), np.zeros((n + 1, n + 1))
    mass[0, 0] = inertia + n * m * (r + rho) ** 2
    for k in range(1, n + 1):
        mass[0, k] = mass[k, 0] = m * rho * (r + rho)
        mass[k, k] = m * rho ** 2
        stiff[k, k] = m * r * rho * omega ** 2
    values, vectors = eigh(stiff, mass)
    return np.sqrt(np.clip(values, 0.0, None)) / (2.0 * math.pi), vectors


def test_parser_defaults_and_options(tmp_path):
    args = _parser().parse_args(["linear", "m.toml"])
    assert (args.model, args.speeds, args.out, args.json, args.no_plots, args.no_limits) == (
        "m.toml", None, None, False, False, False)
    args = _parser().parse_args(["linear", "m.toml", "--speeds", "0:3000:50", "--out", str(tmp_path), "--json",
                                 "--no-plots", "--no-limits"])
    assert (args.speeds, args.out, args.json, args.no_plots, args.no_limits) == (
        "0:3000:50", tmp_path, True, True, True)


def test_frequencies_and_mode_shapes_are_those_of_the_independent_linearisation(run_cli):
    model = cm.load_model(PM1)
    expected, vectors = _frequencies_hz(model, 875.0)
    code, stdout, stderr = run_cli("linear", PM1, "--json", "--no-plots")
    assert code == ExitCode.OK and stderr == ""
    data = json.loads(stdout)
    assert data["speed_rpm"] == 875.0 and data["model"] == str(PM1)
    np.testing.assert_allclose(data["natural_frequencies_hz"], expected, rtol=1e-10, atol=1e-12)
    assert data["natural_frequencies_hz"][0] == 0.0 and data["dominant_coordinates"][0] == "rigid-body rotation"
    # the antisymmetric mode is the pendula alone at the tuned order: order 1 x 875 rpm
    assert data["natural_frequencies_hz"][1] == pytest.approx(875.0 / 60.0, rel=1e-12)
    assert data["dof_names"] == ["rotor", "pendulum 1 swing", "pendulum 2 swing"]
    assert len(data["dof_descriptions"]) == 3 and "files" not in data
    assert not {"dmf_relative_angle", "dmf_omega0_hz", "dmf_operating_point", "campbell"} & set(data)
    # the in-phase mode: the rotor turns against the pendula by the ratio of the eigenvector
    shape = np.array(data["mode_shapes"][2])
    ratio = vectors[0, 2] / vectors[1, 2]
    assert shape[1] == pytest.approx(shape[2], rel=1e-12) and shape[0] / shape[1] == pytest.approx(ratio, rel=1e-9)


def test_the_table_prints_every_mode(run_cli):
    expected, _ = _frequencies_hz(cm.load_model(PM1), 875.0)
    code, stdout, _ = run_cli("linear", PM1, "--no-plots")
    assert code == ExitCode.OK
    lines = stdout.splitlines()
    assert lines[0] == "PM-CPVA, order 1: linearised at 875 rpm, 3 coordinates (angles about the steady rotation, rad):"
    rows = [line.split() for line in lines if line[:5].strip().isdigit()]
    assert [int(r[0]) for r in rows] == [0, 1, 2]
    assert [float(r[1]) for r in rows] == [round(f, 4) for f in expected]


def test_speeds_add_the_campbell_sweep_at_each_speed(run_cli):
    model = cm.load_model(PM1)
    code, stdout, _ = run_cli("linear", PM1, "--json", "--no-plots", "--speeds", "500:2000:4")
    assert code == ExitCode.OK
    camp = json.loads(stdout)["campbell"]
    assert camp["speeds_rpm"] == [500.0, 1000.0, 1500.0, 2000.0]
    assert camp["orders"] == [1.0]
    for speed, row in zip(camp["speeds_rpm"], camp["frequencies_hz"]):
        np.testing.assert_allclose(sorted(row), _frequencies_hz(model, speed)[0], rtol=1e-9, atol=1e-9)


def test_figures_go_to_out_and_by_default_to_results_model_linear(run_cli, tmp_path, monkeypatch):
    code, stdout, _ = run_cli("linear", PM1, "--json", "--speeds", "500:2000:4", "--out", tmp_path / "f")
    assert code == ExitCode.OK
    files = json.loads(stdout)["files"]
    assert files == {"forced_response_figure": str(tmp_path / "f" / "pm_order1_forced_response.png"),
                     "campbell_figure": str(tmp_path / "f" / "pm_order1_campbell.png")}
    assert all(open(p, "rb").read(8) == PNG for p in files.values())
    monkeypatch.chdir(tmp_path)
    code, stdout, _ = run_cli("linear", PM1)
    assert code == ExitCode.OK
    path = tmp_path / "results" / "pm_order1_linear" / "pm_order1_forced_response.png"
    assert path.read_bytes()[:8] == PNG
    assert stdout.splitlines()[-1] == "figures: results/pm_order1_linear/pm_order1_forced_response.png"


@pytest.mark.parametrize("speeds, expected", [
    ("0:3000", "A:B:N (rpm, rpm, count)"),
    ("a:b:c", "A:B:N (rpm, rpm, count)"),
    ("0:3000:2.5", "A:B:N (rpm, rpm, count)"),
    ("0:3000:50:1", "A:B:N (rpm, rpm, count)"),
    ("3000:0:5", "0 <= A < B and N >= 2"),
    ("0:3000:1", "0 <= A < B and N >= 2"),
    ("-1:5:3", "0 <= A < B and N >= 2"),
    ("0:inf:5", "0 <= A < B and N >= 2"),
    ("0:nan:5", "0 <= A < B and N >= 2"),
])
def test_bad_speeds_exit_2_in_one_line(run_cli, tmp_path, speeds, expected):
    code, stdout, stderr = run_cli("linear", PM1, f"--speeds={speeds}", "--out", tmp_path / "f")
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == f"cpva-mbs: error: --speeds: expected {expected}, got {speeds!r}"
    assert not (tmp_path / "f").exists()


def test_a_bad_model_file_exits_2_naming_it(run_cli, tmp_path):
    missing = tmp_path / "none.toml"
    code, _, stderr = run_cli("linear", missing)
    assert code == ExitCode.BAD_INPUT and one_error_line(stderr) == f"cpva-mbs: error: {missing}: model file not found"
    big = tmp_path / "big.toml"
    big.write_text(PM1.read_text().replace("count = 2 ", "count = 100000 ", 1))
    code, _, stderr = run_cli("linear", big, "--no-plots")
    assert code == ExitCode.BAD_INPUT
    line = one_error_line(stderr)
    assert line.startswith(f"cpva-mbs: error: {big}: absorbers: 1e+05 pendula") and "--no-limits" in line
