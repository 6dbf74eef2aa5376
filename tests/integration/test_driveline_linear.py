"""Linear analysis of the start-up driveline: every mode of the 9-inertia chain (I8 + I9 rigidly
joined: 8 coordinates), the DMF at the stage of its operating twist, pendula on the secondary,
the Campbell sweep and the ``linear`` command, against M and K written here from the model
file's own numbers (read with tomllib, not through the package), an independent torsional
library's frequencies and Exudyn's linearisation of the built multibody model.

Tolerances: the package and the test solve the same 8 x 8 (10 x 10) symmetric problem with
LAPACK; the eigenvalue round-off is ~eps * lambda_max = 2e-16 * (2 pi 2598 Hz)^2 = 5e-8
(rad/s)^2, which is 1e-10 of the smallest elastic eigenvalue (2 pi 3.77 Hz)^2, so every
elastic frequency must agree to rtol 1e-9; the rigid-body mode is exactly 0 in the package
(clamped) and below 1e-3 Hz in the test's solve. The independent library's list is quoted to
3 significant digits (0, 3.77, 279, 470, 973, 1562, 2171, 2598 Hz): each of ours must round to
it, i.e. lie within half a unit of its last digit.
"""
from __future__ import annotations

import json
import math
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import cpva_mbs as cm
from cpva_mbs.analysis.linear.whole_model import exudyn_linearization, linear_system, model_campbell, model_modes
from cpva_mbs.cli import main as cli_main

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

FOLDER = Path(__file__).resolve().parents[2] / "models" / "zeng_dmf_startup"
BASELINE = FOLDER / "startup_baseline.toml"
CPVA = FOLDER / "startup_cpva.toml"
INDEPENDENT_HZ = [(0.0, 0.005), (3.77, 0.005), (279, 0.5), (470, 0.5), (973, 0.5), (1562, 0.5), (2171, 0.5),
                  (2598, 0.5)]
"""An independent torsional library's natural frequencies of the baseline chain,
each with half a unit of its last printed digit."""
README_HZ = ("0", "3.77", "279.4", "470.1", "972.6", "1562", "2171", "2598")
"""The README's printed modes of the baseline chain (section "DMF driveline start-up"), Hz."""
RPM = math.pi / 30.0


def _chain_from_file(path: Path, *, dmf_stiffness: float | None = None):
    """(M, K, body names, secondary body, DMF stiffness) of the lumped chain, written out here
    from the model file's [rotor] numbers: ``"rigid"`` lumps two neighbours into one body, the
    ``"dmf"`` pair gets the arc spring's first stage (the stage at zero twist) unless
    ``dmf_stiffness`` is given."""
    rotor = tomllib.loads(path.read_text())["rotor"]
    inertias, shafts = rotor["inertias"], rotor["shaft_stiffness"]
    bodies = [[0]]
    springs = []  # (body a, body b, stiffness)
    secondary = None
    for k, entry in enumerate(shafts):
        if entry == "rigid":
            bodies[-1].append(k + 1)
            continue
        bodies.append([k + 1])
        if entry == "dmf":
            stiffness = rotor["arc_spring"]["stiffness"][0] if dmf_stiffness is None else dmf_stiffness
            secondary = len(bodies) - 1
        else:
            stiffness = float(entry)
        springs.append((len(bodies) - 2, len(bodies) - 1, stiffness))
    n = len(bodies)
    M = np.diag([sum(inertias[i] for i in body) for body in bodies])
    K = np.zeros((n, n))
    for a, b, k in springs:
        K[a, a] += k
        K[b, b] += k
        K[a, b] -= k
        K[b, a] -= k
    names = ["+".join(f"I{i + 1}" for i in body) for body in bodies]
    return M, K, names, secondary


def _with_point_mass_pendula(path: Path, M, K, secondary: int):
    """Append the file's point-mass pendula on the secondary (docs/theory.md §2 / §6 terms, rod length
    from the tuning order, L = r'/n^2) at the file's idle speed."""
    data = tomllib.loads(path.read_text())
    omega = data["rotor"]["speed_rpm"] * RPM
    blocks = []
    for group in data.get("absorbers", []):
        assert group["morphology"] == "point_mass"
        m, R = group["mass"], group["pivot_radius"]
        L = group.get("length", R / group.get("tuning_order", 1.0) ** 2)
        blocks += [(m, R, L)] * group["count"]
    n0, n = M.shape[0], M.shape[0] + len(blocks)
    M2, K2 = np.zeros((n, n)), np.zeros((n, n))
    M2[:n0, :n0], K2[:n0, :n0] = M, K
    for j, (m, R, L) in enumerate(blocks):
        i = n0 + j
        M2[secondary, secondary] += m * (R + L) ** 2
        M2[secondary, i] = M2[i, secondary] = m * (L * L + R * L)
        M2[i, i] = m * L * L
        K2[i, i] = m * R * L * omega**2
    return M2, K2


def _hz(M, K):
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * math.pi)


def _compare(ours, reference):
    ours, reference = np.asarray(ours), np.asarray(reference)
    assert ours.shape == reference.shape
    assert ours[0] == 0.0 and reference[0] < 1e-3
    np.testing.assert_allclose(ours[1:], reference[1:], rtol=1e-9)


def test_every_chain_mode_against_an_eigen_solve_and_the_independent_library():
    M, K, names, secondary = _chain_from_file(BASELINE)
    assert len(names) == 8 and names[-1] == "I8+I9"  # 9 inertias, K8 rigid
    reference = _hz(M, K)
    model = cm.load_model(BASELINE)
    system = linear_system(model)
    assert system.n_dof == 8
    ours = model_modes(model).frequencies_hz
    _compare(ours, reference)
    for f, (quoted, half_unit) in zip(ours, INDEPENDENT_HZ):
        assert abs(f - quoted) <= half_unit, (f, quoted)
    # the coordinates: one human name per body, each explained
    assert system.dof_names == ["I1 front end", "I2 front end", "I3 crank 1", "I4 crank 2", "I5 crank 3",
                                "I6 crank 4", "I7 DMF primary", "I8+I9 DMF secondary"]
    assert all(d.startswith(n + ":") and "rad" in d for n, d in zip(system.dof_names, system.dof_descriptions))
    assert system.carrier_index == secondary and system.dmf_pair == (secondary - 1, secondary)
    # the engine's main-order torque shared by the four cranks
    np.testing.assert_allclose(system.excitation_vector, [0, 0, 0.25, 0.25, 0.25, 0.25, 0, 0])


def test_readme_chain_modes_at_their_printed_precision(capsys):
    """The README's `cpva-mbs linear models/zeng_dmf_startup/startup_baseline.toml`: 8 modes
    0 / 3.77 / 279.4 / 470.1 / 972.6 / 1562 / 2171 / 2598 Hz. Each printed number is what the
    eigen-solve of M, K written here from the model file rounds to (half a unit of its last
    digit), and the command's JSON gives that eigen-solve (rtol 1e-9, see the module notes)."""
    M, K, _, _ = _chain_from_file(BASELINE)
    reference = _hz(M, K)
    assert len(reference) == len(README_HZ)
    for f, printed in zip(reference, README_HZ):
        decimals = len(printed.split(".")[1]) if "." in printed else 0
        assert abs(f - float(printed)) <= 0.5 * 10.0 ** (-decimals), (f, printed)
    assert cli_main(["linear", str(BASELINE), "--json", "--no-plots"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["speed_rpm"] == 850.0 and data["dmf_operating_point"]["stage"] == "stage 1"
    _compare(data["natural_frequencies_hz"], reference)


def test_pendula_on_the_secondary_add_their_modes():
    M, K, _, secondary = _chain_from_file(CPVA)
    M2, K2 = _with_point_mass_pendula(CPVA, M, K, secondary)
    model = cm.load_model(CPVA)
    system = linear_system(model)
    np.testing.assert_allclose(system.M, M2, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(system.K, K2, rtol=1e-12, atol=1e-9)
    ours = model_modes(model).frequencies_hz
    _compare(ours, _hz(M2, K2))
    assert system.dof_names[-2:] == ["pendulum 1 swing", "pendulum 2 swing"]
    assert "point_mass group 0, pendulum 2 of 2" in system.dof_descriptions[-1]
    # two identical pendula: their antisymmetric mode leaves the chain at rest and swings at
    # exactly the tuned order times the speed, 2 x 850 rpm = 28.33 Hz
    assert np.min(np.abs(ours - 2.0 * 850.0 / 60.0)) < 1e-9 * 28.3


def _with_secondary_drag(tmp_path: Path, c9: float) -> Path:
    """The baseline with viscous drag c9 (N m s/rad) of I9 to ground: the DMF then carries a
    mean torque at idle."""
    text = BASELINE.read_text()
    old = "ground_damping = [0.0, 0.0, 0.25, 0.25, 0.25, 0.25, 0.0, 0.0, 0.0]"
    assert old in text
    path = tmp_path / "dragged.toml"
    path.write_text(text.replace(old, f"ground_damping = [0.0, 0.0, 0.25, 0.25, 0.25, 0.25, 0.0, 0.0, {c9!r}]"))
    return path


def test_the_dmf_is_linearised_at_the_stage_of_its_operating_twist(tmp_path):
    """With a drag of 10 N m at idle beyond the DMF, the static twist lies in stage 2 (stage 1
    ends at pi/240 rad, 0.577 N m; stage 2 at 53 pi/1800 rad, 14.96 N m): the modes are the
    chain's with the stage-2 stiffness 181.1 N m/rad, and the twist is where the piecewise
    characteristic written here carries 10 N m."""
    torque = 10.0
    path = _with_secondary_drag(tmp_path, torque / (850.0 * RPM))
    spring = tomllib.loads(path.read_text())["rotor"]["arc_spring"]
    k1, k2 = spring["stiffness"][:2]
    l1 = spring["stage_limits"][0]
    assert k1 * l1 < torque < k1 * l1 + k2 * (spring["stage_limits"][1] - l1)
    twist = l1 + (torque - k1 * l1) / k2
    model = cm.load_model(path)
    point = model.rotor.dmf_operating_point()
    assert point.torque == pytest.approx(torque, rel=1e-12)
    assert (point.stage, point.stiffness) == (2, k2)
    assert point.angle == pytest.approx(twist, rel=1e-12)
    M, K, _, _ = _chain_from_file(path, dmf_stiffness=k2)
    _compare(model_modes(model).frequencies_hz, _hz(M, K))
    # the simulated spring kernel carries the mean torque at that twist
    from cpva_mbs.components.rotors.dmf_elements import stage_torque
    from cpva_mbs.core.xmath import NUMPY

    carried = -stage_torque(NUMPY, -point.angle, spring["stiffness"], spring["stage_limits"])
    assert carried == pytest.approx(-torque, rel=1e-9)  # the secondary lags: x < 0 pulls it forward
    # at zero mean torque (the shipped file): the first stage
    assert cm.load_model(BASELINE).rotor.dmf_operating_point().stage == 1


def test_exudyn_linearisation_of_the_built_chain_matches():
    """Exudyn's ComputeLinearizedSystem of the built tree (starter, cylinders and governor
    off: they are inputs, not in the linear model) at 850 rpm equals the analytic M, K, C
    within 1e-7 (its finite-difference Jacobian); about zero twist the hysteresis element
    sticks and adds its stick stiffness T_h1/w between primary and secondary."""
    model = cm.load_model(CPVA)
    model = replace(model, rotor=replace(model.rotor, starter=None, engine=None, governor=None))
    analytic = linear_system(model)
    exu = exudyn_linearization(model)
    spring = model.rotor.arc_spring
    p, s = analytic.dmf_pair
    expected_k = analytic.K.copy()
    stick = spring.levels[0] / spring.hysteresis_width
    expected_k[np.ix_([p, s], [p, s])] += stick * np.array([[1.0, -1.0], [-1.0, 1.0]])
    np.testing.assert_allclose(exu.M, analytic.M, rtol=0, atol=1e-7 * np.abs(analytic.M).max())
    np.testing.assert_allclose(exu.K, expected_k, rtol=0, atol=1e-7 * np.abs(expected_k).max())
    np.testing.assert_allclose(exu.D, analytic.C, rtol=0, atol=1e-7 * max(np.abs(analytic.C).max(), 1.0))


def test_campbell_sweep_holds_every_chain_mode():
    M, K, _, _ = _chain_from_file(BASELINE)
    reference = _hz(M, K)
    camp = model_campbell(cm.load_model(BASELINE), np.linspace(0.0, 3000.0, 31))
    assert camp.orders == (2.0, 4.0)  # the four-cylinder's main orders
    assert camp.frequencies_hz.shape == (31, 8)
    for row in camp.frequencies_hz:  # no pendula: the chain modes do not depend on the speed
        _compare(row, reference)
    # the order-2 line meets the DMF mode at 60 f1 / 2 rpm (a constant branch: exact)
    (crossing,) = camp.crossings(2.0)
    assert crossing.speed_rpm == pytest.approx(30.0 * reference[1], rel=1e-9)
    assert camp.veering() == []  # constant, well separated branches do not veer


def test_linear_command_on_the_driveline(tmp_path, capsys):
    M, K, _, secondary = _chain_from_file(CPVA)
    reference = _hz(*_with_point_mass_pendula(CPVA, M, K, secondary))
    assert cli_main(["linear", str(CPVA), "--json", "--speeds", "0:3000:20", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    _compare(data["natural_frequencies_hz"], reference)
    assert len(data["dof_names"]) == len(data["dof_descriptions"]) == 10
    assert "I3 crank 1" in data["dof_names"] and data["dof_names"][-1] == "pendulum 2 swing"
    assert data["dmf_operating_point"]["stage"] == "stage 1" and data["dmf_operating_point"]["mean_torque_n_m"] == 0
    assert len(data["campbell"]["frequencies_hz"][0]) == 10
    shapes = np.array(data["mode_shapes"]).T
    np.testing.assert_allclose(np.array(data["dmf_relative_angle"]),
                               np.where(np.abs(shapes[7] - shapes[6]) < 1e-9, 0.0, shapes[7] - shapes[6]))
    assert Path(data["files"]["campbell_figure"]).exists()
    # the text table names and explains the coordinates
    assert cli_main(["linear", str(BASELINE), "--no-plots"]) == 0
    text = capsys.readouterr().out
    assert "8 coordinates" in text and "I3 crank 1" in text and "DMF relative angle" in text
    assert "DMF at stage 1 (44.1 N m/rad)" in text
    assert len([line for line in text.splitlines() if line[:5].strip().isdigit()]) == 8  # one row per mode
