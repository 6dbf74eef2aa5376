"""``cpva-mbs design`` (:mod:`cpva_mbs.cli.design`; no Exudyn): the printed and JSON design
quantities of the paper's point masses against their closed form, the files ``--out`` writes
for groups without slots, a model without absorbers, bad input (exit 2, one line naming the
file and field), and the order-vs-amplitude data of roller-path groups
(:class:`~cpva_mbs.cli.design.PathOrderCurves`) on hand-made values."""
from __future__ import annotations

import json
import math
import re

import pytest

import cpva_mbs as cm
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.design import TRAVEL_FRACTIONS, PathOrderCurves, path_order_curves
from cpva_mbs.cli.exit_codes import ExitCode

from .conftest import MODELS, PM1, one_error_line

T1 = MODELS / "cirelli_morphologies" / "t_conv_order1.toml"
RP_CIRCLE = MODELS / "robust_design" / "rp_circle_order1.toml"
PNG = b"\x89PNG\r\n\x1a\n"


def test_parser_defaults_and_options(tmp_path):
    args = _parser().parse_args(["design", "m.toml"])
    assert (args.model, args.json, args.out) == ("m.toml", False, None)
    args = _parser().parse_args(["design", "m.toml", "--json", "--out", str(tmp_path)])
    assert args.json and args.out == tmp_path


def test_point_masses_print_their_closed_form_order_and_equivalent_pendulum(run_cli):
    """Two point masses of 1.435 kg with r = rho = 36.21 mm: linear order sqrt(r / rho) = 1."""
    group = cm.load_model(PM1).absorbers[0]
    order = math.sqrt(group.pivot_radius / group.length)
    code, stdout, stderr = run_cli("design", PM1)
    assert code == ExitCode.OK and stderr == ""
    title, line = stdout.splitlines()
    assert title == "PM-CPVA, order 1"
    match = re.fullmatch(r"\[0\] point_mass(?: \((.+)\))? x2: linear order ([0-9.]+) \(point mass ([0-9.]+)\); "
                         r"equivalent r' = ([0-9.]+) mm, rho = ([0-9.]+) mm, m = ([0-9.]+) kg", line)
    assert match, line
    assert match.group(1) in (None, group.display_name())
    assert [float(v) for v in match.groups()[1:]] == [round(order, 5), round(order, 5), 36.21, 36.21, 1.435]

    code, stdout, _ = run_cli("design", PM1, "--json")
    data = json.loads(stdout)
    assert data["model"] == str(PM1) and data["speed_rpm"] == 875.0 and "files" not in data
    (row,) = data["absorbers"]
    assert row["morphology"] == "point_mass" and row["count"] == 2
    assert row["linear_order"] == pytest.approx(order, rel=1e-12)
    assert row["linear_order_point_mass"] == pytest.approx(order, rel=1e-12)
    assert (row["equivalent_pivot_radius"], row["equivalent_length"], row["equivalent_mass"]) == pytest.approx(
        (0.03621, 0.03621, 1.435), rel=1e-12)


def test_out_writes_the_mechanism_for_a_point_mass_and_names_every_file(run_cli, tmp_path):
    out = tmp_path / "d"
    code, stdout, _ = run_cli("design", PM1, "--out", out)
    assert code == ExitCode.OK
    path = out / "pm_order1_mechanism.png"
    assert re.findall(r"^written: (.+)$", stdout, flags=re.M) == [str(path)]
    assert [p.name for p in out.iterdir()] == [path.name] and path.read_bytes()[:8] == PNG
    code, stdout, _ = run_cli("design", PM1, "--out", out, "--json")
    assert json.loads(stdout)["files"] == {"mechanism_figure": str(path)}


def test_out_writes_the_order_figure_of_a_four_bar_group(run_cli, tmp_path):
    code, stdout, _ = run_cli("design", T1, "--out", tmp_path, "--json")
    assert code == ExitCode.OK
    files = json.loads(stdout)["files"]
    assert files == {"order_vs_amplitude_figure": str(tmp_path / "t_conv_order1_order_vs_amplitude.png"),
                     "mechanism_figure": str(tmp_path / "t_conv_order1_mechanism.png")}
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.split("/")[-1] for p in files.values())
    assert all(open(p, "rb").read(8) == PNG for p in files.values())


def test_a_model_without_absorbers_is_designed_as_empty(run_cli, tmp_path):
    path = tmp_path / "rotor_only.toml"
    path.write_text('[meta]\ntitle = "bare rotor"\n[rotor]\ntype = "rigid"\ninertia = 0.06\nspeed_rpm = 875\n')
    code, stdout, _ = run_cli("design", path)
    assert code == ExitCode.OK and stdout == "bare rotor\n(no absorber groups)\n"
    code, stdout, _ = run_cli("design", path, "--json")
    assert code == ExitCode.OK and json.loads(stdout) == {"model": str(path), "speed_rpm": 875.0, "absorbers": []}


def test_a_bad_model_file_exits_2_naming_the_file_and_field(run_cli, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(PM1.read_text().replace("mass = 1.435", "mass = -1.435", 1))
    code, stdout, stderr = run_cli("design", path, "--out", tmp_path / "d")
    assert code == ExitCode.BAD_INPUT and stdout == ""
    line = one_error_line(stderr)
    assert line.startswith(f"cpva-mbs: error: {path}: absorbers[0].mass: ") and "-1.435" in line
    assert not (tmp_path / "d").exists()
    missing = tmp_path / "none.toml"
    code, _, stderr = run_cli("design", missing)
    assert code == ExitCode.BAD_INPUT and one_error_line(stderr) == f"cpva-mbs: error: {missing}: model file not found"


def test_an_out_path_under_a_file_exits_2_naming_it(run_cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a folder")
    code, stdout, stderr = run_cli("design", PM1, "--out", blocker / "d")
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr).startswith(f"cpva-mbs: error: {blocker / 'd'}: ")


def _curves(points: int = 41) -> PathOrderCurves:
    """Orders that are their own sample index (own path) and minus it (a comparison)."""
    amplitude = tuple(0.03 * k / (points - 1) for k in range(points))
    return PathOrderCurves(amplitude, {"own": tuple(float(k) for k in range(points)),
                                       "other": tuple(-float(k) for k in range(points))},
                           {"own": "this", "other": "tautochrone"}, 1.0, 0.03, "circle", 0.0, 0.08)


def test_at_fractions_reads_the_grid_at_25_50_75_100_percent_of_the_travel():
    assert TRAVEL_FRACTIONS == (0.25, 0.5, 0.75, 1.0)
    curves = _curves()
    assert curves.at_fractions("own") == [10.0, 20.0, 30.0, 40.0]
    assert curves.at_fractions("other") == [-10.0, -20.0, -30.0, -40.0]
    assert [curves.amplitude[int(v)] for v in curves.at_fractions("own")] == pytest.approx(
        [0.03 * f for f in TRAVEL_FRACTIONS], rel=1e-12)


def test_summary_lines_name_the_path_and_the_comparisons():
    own, other = _curves().summary_lines()
    assert own == ("path circle (lambda 0.00000), vertex radius 80.000 mm, linear order 1.00000; order at "
                   "25/50/75/100 % of max_travel 30.000 mm: 10.00000 20.00000 30.00000 40.00000")
    assert other == "same rho0 and tuning: tautochrone -10.00000 -20.00000 -30.00000 -40.00000"


def test_a_comparison_path_equal_to_the_group_s_own_is_left_out():
    """A circle group is compared with the tautochrone only; every curve starts at the linear order."""
    group = cm.load_model(RP_CIRCLE).absorbers[0]
    curves = path_order_curves(group)
    assert list(curves.shapes.values()) == ["this", "tautochrone"]
    assert curves.shape == "circle" and curves.lambda_value == 0.0 and curves.max_travel == group.max_travel
    assert curves.amplitude[0] == 0.0 and curves.amplitude[-1] == pytest.approx(group.max_travel, rel=1e-15)
    for orders in curves.orders.values():
        assert len(orders) == len(curves.amplitude) == 41
        # the same tuning for every path: equal to 1e-8 (measured: 2e-9 between circle and tautochrone)
        assert orders[0] == pytest.approx(curves.linear_order, rel=1e-8)
