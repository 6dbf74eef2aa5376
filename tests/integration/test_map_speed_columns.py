"""Operating maps record each point's mean speed, its departure from the grid speed and where
its orders were read (``map.csv``: ``mean_speed_rpm``, ``speed_departure``, ``orders_in``), and
the report and the printed map say how many points warned about their speed.

References: each case's own JSON file (``cases/<name>.json``, read here apart from the map
code), the attenuation analysis's rule for the reference (angle when the torque follows the
angle and the departure exceeds the leakage bound), and for a time-referenced run the
rotor's angular momentum (docs/theory.md "Orders in the rotor's angle")."""
from __future__ import annotations

import csv
import json
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs.cli.study import _table
from cpva_mbs.workflows.studies import load_study, run_study, write_report
from cpva_mbs.workflows.studies.spec import MAP_SPEED_FIELD, slug

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

PAPER = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies"
SPEEDS, LOAD = (900.0, 2000.0), 0.25                    # rpm, load fraction [-]


def _run(tmp_path: Path, reference: str, extra: str = ""):
    """A 2-point map of the paper's PM-CPVA (short runs as tests/integration/
    test_operating_map_study.py's), its report written; (run, map.csv rows by speed, case
    JSON by speed)."""
    text = textwrap.dedent(f"""
        [study]
        name = "speed_map"
        [study.overrides]
        "excitation.amplitudes" = [22.792]
        "simulation.end_time" = 3.0
        "analysis.steady_from" = 1.5
        "excitation.ramp_time" = 0.5
        "excitation.reference" = "{reference}"
        {extra}
        [map]
        speed_rpm = {list(SPEEDS)}
        load = [{LOAD}]
        [[cases]]
        model = "{PAPER / 'pm_order1.toml'}"
        name = "pm"
        label = "PM"
    """)
    path = tmp_path / "map.toml"
    path.write_text(text)
    run = run_study(load_study(path), tmp_path / "out", workers=2, progress=False)
    assert run.failed == []
    write_report(run, figures=False)
    rows = {float(r["speed_rpm"]): r for r in csv.DictReader(open(tmp_path / "out" / "map.csv", encoding="utf-8"))}
    cases = {float(c.values[MAP_SPEED_FIELD]): json.loads((tmp_path / "out" / "cases" / f"{slug(c.name)}.json")
                                                          .read_text()) for c in run.study.cases}
    return run, rows, cases


def _columns_are_the_cases(rows: dict, cases: dict) -> None:
    assert sorted(rows) == sorted(cases) == list(SPEEDS)
    for speed, case in cases.items():
        row = rows[speed]
        assert float(row["mean_speed_rpm"]) == case["mean_speed_rpm"]  # written in round-trip form
        assert float(row["speed_departure"]) == case["speed_departure"]
        assert row["orders_in"] == case["analysis_reference"]
        assert case["speed_nominal_rpm"] == speed


def test_an_angle_referenced_map_reads_its_orders_in_the_angle_and_lists_the_speed_warnings(tmp_path):
    """A damped free rotor (1e-3 N m s/rad, the rotor damping of test_angle_leakage.py) under an
    angle-referenced torque slows by some 3 % over the window: both points depart beyond the
    leakage bound, so their orders are read in the angle, and beyond 0.1 %, so both warn."""
    run, rows, cases = _run(tmp_path, "angle", '"rotor.damping" = 1e-3')
    _columns_are_the_cases(rows, cases)
    for speed, case in cases.items():
        assert case["speed_departure"] > case["leakage_bound"] and rows[speed]["orders_in"] == "angle"
        assert case["speed_warning"] and float(rows[speed]["mean_speed_rpm"]) < 0.99 * speed
    worst = max(cases.values(), key=lambda c: c["speed_departure"])
    said = (f"speed warnings: 2 of 2 complete points ran with a mean speed more than 0.1 % off the nominal; "
            f"the worst departure {100 * worst['speed_departure']:.3g} % of either run")
    report = (tmp_path / "out" / "report.md").read_text()
    assert "### Speed warnings" in report and "S" + said[1:] in report
    assert f"{worst['mean_speed_rpm']:.2f} rpm with absorbers, nominal {worst['speed_nominal_rpm']:.2f} rpm" in report
    assert said in _table(run)


def test_a_time_referenced_map_reads_its_orders_in_time_at_a_small_departure(tmp_path):
    """A time-referenced torque on the undamped rigid rotor: the orders stay at the nominal
    frequencies whatever the speed does, even at 900 rpm where the departure exceeds the
    leakage bound (measured 3.3e-4 against 2.8e-4; 6.9e-6 against 1.2e-4 at 2000 rpm).

    The departure is not ~0: the pendula swing, and a swing phi moves each one's mass
    2 m R l (1 - cos phi) ~ m R l phi^2 closer to the axis; with the angular momentum kept
    (a time-referenced torque over whole periods adds only its ramp's part) the rotor turns
    faster by the inertia's relative drop, on average m' R l <phi^2> / I0 = m' R l phi_max^2
    / (2 I0) for a sinusoidal swing (3.5e-4 at 900 rpm, 8.6e-6 at 2000 rpm). The bound
    takes twice that, for the drift term of the departure and the free swing of the start,
    plus the ramp's impulse: the torque r(t) T sin(w t) (cubic step r over t_r) leaves the
    mean speed off by (T / (I w)) int_0^t_r r'(s) cos(w s) ds, integrated here by quadrature
    for either run's inertia (with absorbers I0, baseline J)."""
    run, rows, cases = _run(tmp_path, "time")
    _columns_are_the_cases(rows, cases)
    case = {float(c.values[MAP_SPEED_FIELD]): c.spec for c in run.study.cases}
    for speed, summary in cases.items():
        assert rows[speed]["orders_in"] == "time" and summary["speed_warning"] is None
        model = case[speed]
        group = model.absorbers[0]
        mass, r, length = group.count * group.mass, group.pivot_radius, group.length
        inertia = model.rotor.inertia + mass * (r + length) ** 2                  # kg m^2, pendula at rest
        omega0 = speed * np.pi / 30.0
        w = model.excitation.orders[0] * omega0                                   # rad/s
        torque = model.excitation.amplitudes_at(speed)[0]                         # N m
        ramp = model.excitation.ramp_time
        s = np.linspace(0.0, ramp, 200_001)
        x = s / ramp
        impulse = abs(np.trapezoid(6.0 * x * (1.0 - x) / ramp * np.cos(w * s), s)) * torque / w  # N m s
        ramp_part = impulse / (min(inertia, model.rotor.inertia) * omega0)
        swing = mass * r * length * summary["max_swing_rad"] ** 2 / inertia
        assert abs(summary["speed_departure"]) < swing + ramp_part, (speed, summary["speed_departure"], swing, ramp_part)
        # the departure as the analysis defines it, from the case's means and drifts of both runs
        n = summary["speed_nominal_rpm"]
        expected = max(abs(m / n - 1.0) + abs(d) / (2.0 * n) for m, d in (
            (summary["mean_speed_rpm"], summary["speed_drift_rpm"]),
            (summary["baseline_mean_speed_rpm"], summary["baseline_speed_drift_rpm"])))
        assert summary["speed_departure"] == pytest.approx(expected, rel=1e-12)
    assert cases[900.0]["speed_departure"] > cases[900.0]["leakage_bound"]  # the choice is the reference's
    largest = max(c["speed_departure"] for c in cases.values())
    assert f"no speed warnings (largest departure {100 * largest:.3g} %)" in _table(run)
    assert f"No speed warnings (largest departure {100 * largest:.3g} %)." in (tmp_path / "out" / "report.md").read_text()


MC_FIELDS = """
[monte_carlo.fields.length]
distribution = "uniform"
limits = [-0.02, 0.02]
relative = true
"""


@pytest.mark.parametrize("damping", [1e-3, 0.0])
def test_a_monte_carlo_report_says_how_many_samples_warned_about_their_speed(tmp_path, damping):
    """4 samples of the PM-CPVA at 900 rpm under an angle-referenced torque: on the damped
    rotor (as above) every sample and the nominal run slow by some 3 % and warn, and the line
    gives the largest of their case files' departures; on the undamped one none warns."""
    from cpva_mbs.workflows.studies.monte_carlo import SAMPLE_FIELD
    from cpva_mbs.workflows.studies.monte_carlo_report import monte_carlo_text

    text = textwrap.dedent(f"""
        [study]
        name = "mc_speed"
        [study.overrides]
        "simulation.end_time" = 3.0
        "analysis.steady_from" = 1.5
        "excitation.ramp_time" = 0.5
        "rotor.speed_rpm" = 900.0
        "excitation.reference" = "angle"
        "rotor.damping" = {damping}
        [monte_carlo]
        model = "{PAPER / 'pm_order1.toml'}"
        samples = 4
        seed = 5
    """) + textwrap.dedent(MC_FIELDS)
    path = tmp_path / "mc.toml"
    path.write_text(text)
    run = run_study(load_study(path), tmp_path / "out", workers=2, progress=False)
    assert run.failed == []
    files = write_report(run, figures=False)
    report = files["markdown"].read_text()
    cases = [json.loads(p.read_text()) for p in sorted((tmp_path / "out" / "cases").glob("*.json"))]
    samples = [c for c in cases if c["values"][SAMPLE_FIELD] >= 0]
    nominal = [c for c in cases if c["values"][SAMPLE_FIELD] < 0]
    assert len(samples) == 4 and len(nominal) == 1
    printed = monte_carlo_text(run)
    if damping:
        assert all(c["speed_warning"] for c in cases)
        worst = max(samples, key=lambda c: c["speed_departure"])
        said = (f"speed warnings: 4 of 4 complete samples ran with a mean speed more than 0.1 % off the nominal; "
                f"the worst departure {100 * worst['speed_departure']:.3g} % of either run, with absorbers or "
                f"baseline ({worst['name']}: {worst['mean_speed_rpm']:.2f} rpm with absorbers, nominal 900.00 rpm); "
                f"the nominal run warned too (departure {100 * nominal[0]['speed_departure']:.3g} %)")
    else:
        assert not any(c["speed_warning"] for c in cases)
        said = f"no speed warnings (largest departure {100 * max(c['speed_departure'] for c in samples):.3g} %)"
    assert said in printed, printed
    assert "\n" + said[:1].upper() + said[1:] + ".\n" in report, report
