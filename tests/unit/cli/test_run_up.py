"""``cpva-mbs run-up`` (:mod:`cpva_mbs.cli.run_up`) without Exudyn: the run and its baseline
are replaced by synthetic results at the start speed (600 rpm, 10 revolutions per second)
with one order-1 line of a chosen amplitude, so the windows, their speed and the order
amplitudes are known. Checked: the options and what reaches the runs, the files (names, no
temporary files), the windows no run could fill (exit 2 before the run, with the revolutions
computed here from ``[run_up]``), and the stopped runs (exit 3) before and after the first
window."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.cli.run_up import FILES, check_windows
from cpva_mbs.core.errors import ModelError, SimulationError
from cpva_mbs.run.results import load_result

from .conftest import MODELS, one_error_line, synthetic_result

PM_RUN_UP = MODELS / "operating_range" / "pm_order1_run_up.toml"
"""600 -> 1200 rpm over 25 s after a 3 s hold at 600 rpm; excitation ramp 2 s; end 28 s."""
CS_RUN_UP = MODELS / "operating_range" / "cs_conv_order1_run_up.toml"
WITH, WITHOUT, SWING, END = 3.0, 12.0, 0.02, 12.0
"""Order-1 amplitude with and without absorbers (rad/s^2), swing (rad), end of the synthetic runs (s)."""
FIGURES = ("orders.png", "order_map.png", "swing.png")


@pytest.fixture
def runs(monkeypatch):
    """``cm.simulate`` and ``cm.simulate_baseline`` replaced; ``runs.calls`` lists ``(which, kwargs)``."""

    class Runs:
        calls: list = []
        stop = None  # an exception the run raises instead of returning

        def simulate(self, model, **kwargs):
            self.calls.append(("run", kwargs))
            if self.stop is not None:
                raise self.stop(model)
            return synthetic_result(model, acceleration=WITH, swing=SWING, samples_per_period=64, end_time=END)

        def simulate_baseline(self, model, **kwargs):
            self.calls.append(("baseline", kwargs))
            return synthetic_result(model, acceleration=WITHOUT, swing=0.0, samples_per_period=64, end_time=END)

    stub = Runs()
    stub.calls = []
    monkeypatch.setattr(cm, "simulate", stub.simulate)
    monkeypatch.setattr(cm, "simulate_baseline", stub.simulate_baseline)
    return stub


def _csv(path):
    with path.open() as fh:
        rows = list(csv.reader(fh))
    return rows[0], {name: np.array([float(r[k]) for r in rows[1:]]) for k, name in enumerate(rows[0])}


def _windows(start: float, end: float, revolutions: float = 8.0, per_second: float = 10.0) -> np.ndarray:
    """Centres (s) of consecutive windows of ``revolutions`` at a constant ``per_second`` from ``start``."""
    length = revolutions / per_second
    count = int(np.floor((end - start) / length + 1e-9))
    return start + length * (np.arange(count) + 0.5)


def test_parser_defaults_and_options(tmp_path):
    args = _parser().parse_args(["run-up", "m.toml"])
    assert (args.model, args.out, args.no_baseline, args.revolutions, args.quiet, args.no_limits) == (
        "m.toml", None, False, None, False, False)
    args = _parser().parse_args(["run-up", "m.toml", "--out", str(tmp_path), "--no-baseline", "--revolutions", "4",
                                 "--quiet", "--no-limits"])
    assert (args.out, args.no_baseline, args.revolutions, args.quiet, args.no_limits) == (
        tmp_path, True, 4.0, True, True)


def test_the_orders_of_the_run_and_its_baseline_per_window(runs, run_cli, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / FILES["partial"]).write_bytes(b"the stop of an earlier run")
    code, stdout, stderr = run_cli("run-up", PM_RUN_UP, "--out", out, "--quiet")
    assert code == ExitCode.OK, stderr
    # the run up to a stop, a failure or Ctrl-C would be kept as the partial result
    assert runs.calls == [("run", {"full_history": True, "progress": False,
                                   "failed_result_path": out / FILES["partial"]}),
                          ("baseline", {"cache": False, "full_history": True, "progress": False})]
    assert sorted(p.name for p in out.iterdir()) == sorted(["run_up_orders.csv", "events.json", *FIGURES])
    header, table = _csv(out / "run_up_orders.csv")
    assert header == ["time_s", "speed_rpm", "order_1_rad_s2", "order_1_without_absorbers_rad_s2",
                      "swing_max_point_mass[0]_rad"]
    # 8-revolution windows at 600 rpm from the end of the excitation ramp (2 s) to the run's end
    np.testing.assert_allclose(table["time_s"], _windows(2.0, END), atol=1e-9)
    np.testing.assert_allclose(table["speed_rpm"], 600.0, rtol=1e-6)
    # read in the rotor's angle, which the acceleration itself ripples by A / Omega^2 (3e-3 rad at
    # 12 rad/s^2): a line changed at second order in that ripple, 1e-5
    np.testing.assert_allclose(table["order_1_rad_s2"], WITH, rtol=1e-5)
    np.testing.assert_allclose(table["order_1_without_absorbers_rad_s2"], WITHOUT, rtol=1e-5)
    np.testing.assert_allclose(table["swing_max_point_mass[0]_rad"], SWING, rtol=1e-6)
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    events = json.loads((out / "events.json").read_text())
    assert (events["model"], events["complete"], events["analysed"], events["stopped"]) == (
        str(PM_RUN_UP), True, True, None)
    assert events["revolutions"] == 8.0 and events["orders"] == [1.0] and events["events"] == []
    assert events["speed_range_rpm"] == pytest.approx([600.0, 600.0], rel=1e-6)
    assert events["partial_result"] is None and events["swing_limits_rad"] == {"point_mass[0]": None}
    lines = stdout.splitlines()
    assert lines[0] == "PM-CPVA, order 1: run-up 600-1200 rpm" and "events: none" in lines
    assert lines[-1] == (f"wall time 0.25 s (baseline 0.25 s); written to {out}/ (run_up_orders.csv, events.json, "
                         "orders.png, order_map.png, swing.png)")


def test_no_baseline_and_revolutions(runs, run_cli, tmp_path):
    code, _, stderr = run_cli("run-up", PM_RUN_UP, "--out", tmp_path, "--no-baseline", "--revolutions", "4")
    assert code == ExitCode.OK, stderr
    assert runs.calls == [("run", {"full_history": True, "progress": None,
                                   "failed_result_path": tmp_path / FILES["partial"]})]
    header, table = _csv(tmp_path / "run_up_orders.csv")
    assert "order_1_without_absorbers_rad_s2" not in header
    np.testing.assert_allclose(table["time_s"], _windows(2.0, END, revolutions=4.0), atol=1e-9)
    assert json.loads((tmp_path / "events.json").read_text())["revolutions"] == 4.0


def test_the_default_folder_adds_run_up_once(runs, run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, stderr = run_cli("run-up", PM_RUN_UP, "--no-baseline", "--quiet")
    assert code == ExitCode.OK, stderr
    assert (tmp_path / "results" / "pm_order1_run_up" / "events.json").is_file()


@pytest.mark.parametrize("value", ["0", "-8", "nan", "inf"])
def test_revolutions_not_above_zero_exit_2(runs, run_cli, tmp_path, value):
    code, stdout, stderr = run_cli("run-up", PM_RUN_UP, "--out", tmp_path / "o", f"--revolutions={value}")
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == (f"cpva-mbs: error: --revolutions: expected a number of revolutions > 0, got "
                                      f"{float(value)!r}")
    assert runs.calls == [] and not (tmp_path / "o").exists()


def test_a_window_needs_four_angle_samples():
    """Order 1: 64 angle samples per revolution (docs/cli.md: 4 / 64 revolutions at least)."""
    model = cm.load_model(PM_RUN_UP)
    check_windows(model, 4 / 64, flag_given=True)
    with pytest.raises(ModelError) as info:
        check_windows(model, 0.05, flag_given=True)
    assert info.value.field == "--revolutions" and info.value.source == model.path
    assert info.value.reason == ("a window of 0.05 revolutions holds 3.2 angle samples (64 per revolution), fewer than "
                                 "4: use --revolutions >= 0.0625 (default 8)")


def test_a_run_shorter_than_one_window_after_the_ramp_exits_2_naming_the_ramp(runs, run_cli, tmp_path):
    """An excitation ramp to 27.7 s leaves 0.3 s of the sweep, 600 + 600 (t - 3) / 25 rpm, to
    its end at 28 s: fewer revolutions than one window of 8."""
    path = tmp_path / "late_ramp_run_up.toml"
    path.write_text(PM_RUN_UP.read_text().replace("ramp_time = 2.0 ", "ramp_time = 27.7 ", 1))
    assert cm.load_model(path).excitation.ramp_time == 27.7

    def rpm(t):
        return 600.0 + 600.0 * (t - 3.0) / 25.0

    covered = (28.0 - 27.7) * 0.5 * (rpm(27.7) + rpm(28.0)) / 60.0
    code, stdout, stderr = run_cli("run-up", path, "--out", tmp_path / "o", "--quiet")
    assert code == ExitCode.BAD_INPUT and stdout == "" and runs.calls == [] and not (tmp_path / "o").exists()
    assert one_error_line(stderr) == (
        f"cpva-mbs: error: {path}: excitation.ramp_time: the analysis from the end of the excitation ramp "
        f"(excitation.ramp_time = 27.7 s) to the end of the run (28 s) covers {covered:.3g} rotor revolutions at the "
        "reference speed, less than one window of 8 revolutions (--revolutions): lower --revolutions or "
        "excitation.ramp_time, or lengthen the run (run_up.hold, run_up.duration, simulation.end_time)")
    # 600 rpm for 1 s after the ramp and 25 s rising to 1200 rpm: 10 + 375 = 385 revolutions in all
    code, _, stderr = run_cli("run-up", PM_RUN_UP, "--out", tmp_path / "o", "--revolutions", "400")
    assert code == ExitCode.BAD_INPUT and runs.calls == []
    line = one_error_line(stderr)
    assert line.startswith(f"cpva-mbs: error: {PM_RUN_UP}: --revolutions: the analysis from the end of the "
                           "excitation ramp") and " covers 385 rotor revolutions " in line


def _stopped_at(at: float, **violation):
    def stop(model):
        partial = synthetic_result(model, acceleration=WITH, swing=SWING, samples_per_period=64, end_time=at,
                                   status="failed")
        return SimulationError("the run stopped", partial=partial, time=at, violation=violation or None)

    return stop


def test_a_run_that_stops_after_its_first_windows_is_analysed_up_to_there(runs, run_cli, tmp_path):
    runs.stop = _stopped_at(6.0)
    code, stdout, stderr = run_cli("run-up", PM_RUN_UP, "--out", tmp_path, "--quiet", "--no-baseline")
    assert code == ExitCode.SIMULATION_FAILED
    assert one_error_line(stderr) == (f"cpva-mbs: simulation stopped at t = 6 s: the run stopped; analysed up to "
                                      f"there, results written to {tmp_path}/")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["run_up_orders.csv", "events.json", *FIGURES,
                                                                  "run_up_partial.npz"])
    _, table = _csv(tmp_path / "run_up_orders.csv")
    np.testing.assert_allclose(table["time_s"], _windows(2.0, 6.0), atol=1e-9)
    events = json.loads((tmp_path / "events.json").read_text())
    assert events["complete"] is False and events["analysed"] is True
    assert events["stopped"] == {"time_s": 6.0, "speed_rpm": None, "message": "the run stopped"}
    assert events["partial_result"] == str(tmp_path / "run_up_partial.npz")
    assert load_result(tmp_path / "run_up_partial.npz").time[-1] == pytest.approx(6.0, abs=0.01)
    assert "run_up_partial.npz" in stdout.splitlines()[-1]


def test_a_stop_inside_the_ramp_writes_the_stop_and_the_partial_result_only(runs, run_cli, tmp_path):
    """A roller at its slot end at 1 s, inside the 2 s excitation ramp: no window to analyse, no
    baseline simulated, the earlier run's CSV and figures removed."""
    for name in ("run_up_orders.csv", *FIGURES):
        (tmp_path / name).write_bytes(b"an earlier run")
    runs.stop = _stopped_at(1.0, condition="slot_travel", pendulum="roller_slot[0].0", message="slot end reached",
                            time=1.0)
    code, stdout, stderr = run_cli("run-up", CS_RUN_UP, "--out", tmp_path, "--quiet")
    assert code == ExitCode.SIMULATION_FAILED and stdout == ""
    line = one_error_line(stderr)
    assert line.startswith("cpva-mbs: simulation failed: the run stopped (too early to analyse: ")
    assert line.endswith(f"the stop event and the partial result are written to {tmp_path}/ (events.json, "
                         "run_up_partial.npz)")
    assert [c[0] for c in runs.calls] == ["run"]  # no baseline
    assert sorted(p.name for p in tmp_path.iterdir()) == ["events.json", "run_up_partial.npz"]
    events = json.loads((tmp_path / "events.json").read_text())
    assert (events["complete"], events["analysed"], events["revolutions"], events["orders"]) == (False, False, None, [])
    assert events["not_analysed"].startswith("too early to analyse: ")
    # the mean speed over the last revolution of a rotor at 700 rpm is 700 rpm
    assert events["stopped"]["time_s"] == 1.0 and events["stopped"]["speed_rpm"] == pytest.approx(700.0, rel=1e-9)
    (stop,) = events["events"]
    assert (stop["kind"], stop["time"], stop["pendulum"], stop["stopped_run"]) == (
        "slot_end", 1.0, "roller_slot[0].0", True)
    assert stop["message"] == "the run stopped at 700 rpm: slot end reached"


def test_a_failure_without_a_partial_result_exits_3(runs, run_cli, tmp_path):
    runs.stop = lambda model: SimulationError("the solver diverged at t = 4 s", time=4.0)
    code, _, stderr = run_cli("run-up", PM_RUN_UP, "--out", tmp_path, "--quiet")
    assert code == ExitCode.SIMULATION_FAILED
    assert one_error_line(stderr) == "cpva-mbs: simulation failed: the solver diverged at t = 4 s"
    assert list(tmp_path.iterdir()) == []


def test_a_failed_baseline_exits_3_naming_it(runs, run_cli, tmp_path, monkeypatch):
    def fail(model, **kwargs):
        raise SimulationError("diverged at t = 3 s", time=3.0)

    monkeypatch.setattr(cm, "simulate_baseline", fail)
    code, _, stderr = run_cli("run-up", PM_RUN_UP, "--out", tmp_path, "--quiet")
    assert code == ExitCode.SIMULATION_FAILED
    assert one_error_line(stderr) == ("cpva-mbs: simulation failed: the run without absorbers failed: diverged at "
                                      "t = 3 s")
