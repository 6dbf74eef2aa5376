"""Stop strikes reported as roller end-cap strikes: ``cpva-mbs contact`` on a point-mass model
with stops driven into them, its events file, and the stored samples' resolution of a strike;
a bad ``stops`` field through the CLI (exit code 2, one line naming the field).

The drive: the paper's order-1 point-mass pair at 875 rpm under ten times its order-1 torque
(60 N m, ramped in 0.1 s) swings past 30 deg, so both pendula strike their stops. Each strike
is checked against what a strike is: an approach speed > 0 at its onset, a force > 0, an
impulse that reverses the approach (about (1 + e) m v, the bob striking), and every strike
resolved by its samples.
"""
from __future__ import annotations

import json

import pytest

from cpva_mbs.cli.app import main
from cpva_mbs.cli.exit_codes import ExitCode

pytestmark = pytest.mark.exudyn

MODEL = """\
[meta]
title = "PM with stops"
[rotor]
type = "rigid"
inertia = 0.06
speed_rpm = 875.0
[excitation]
ramp_time = 0.1
orders = [1.0]
amplitudes = [60.0]
[[absorbers]]
morphology = "point_mass"
count = 2
mass = 1.435
pivot_radius = 0.03621
length = 0.03621
[absorbers.stops]
angles_deg = [-30, 30]
{extra}
[simulation]
end_time = 0.25
"""


def test_contact_command_reports_the_stop_strikes(tmp_path, capsys):
    path = tmp_path / "pm_stops.toml"
    path.write_text(MODEL.format(extra=""))
    code = main(["contact", str(path), "--out", str(tmp_path / "out"), "--no-plots", "--quiet"])
    assert code == ExitCode.OK
    table = capsys.readouterr().out
    assert "point_mass[0].0.stop" in table and "point_mass[0].1.stop" in table
    events = json.loads((tmp_path / "out" / "pm_stops_events.json").read_text())["events"]
    assert set(events["rollers"]) == {"point_mass[0].0.stop", "point_mass[0].1.stop"}
    import cpva_mbs as cm

    step = cm.load_model(path).absorbers[0].max_step(0.0)  # the run's step: the group's is the smallest
    for name, roller in events["rollers"].items():
        assert roller["impact_count"] >= 2, name
        for impact in roller["impacts"]:
            assert impact["velocity_m_s"] > 0.1 and impact["peak_force_n"] > 0.0
            m_v = 1.435 * impact["velocity_m_s"]
            # a reversal: (1 + e) m v, e ~ 1 for steel; the centrifugal load (~840 N at the bob)
            # adds its impulse over the ~0.3 ms strike, < 10 %
            assert m_v < impact["impulse_n_s"] < 2.2 * m_v
            # the default output step is the step: >= 12 samples per strike
            assert impact["end_s"] - impact["start_s"] > 12 * step


def test_bad_stops_field_exits_2_with_one_line(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(MODEL.format(extra='law = "rubber"'))
    code = main(["contact", str(path), "--out", str(tmp_path / "out"), "--no-plots", "--quiet"])
    assert code == ExitCode.BAD_INPUT == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    assert "absorbers[0].stops.law: expected one of 'choi', 'elastomer', got 'rubber'" in err[0]
    assert str(path) in err[0]
