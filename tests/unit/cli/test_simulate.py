"""``cpva-mbs simulate`` (:mod:`cpva_mbs.cli.simulate`) without Exudyn: the two runs are
replaced by synthetic results (:func:`~tests.unit.cli.conftest.synthetic_result`) whose rotor
acceleration is one order-1 line of a chosen amplitude, so %Att is ``100 (1 - with/without)``.
Checked: the options and what reaches the runs, the files and the JSON, each documented bad
input (exit 2, one line naming the flag or file, nothing run or written) and the failed and
interrupted runs (exit 3 and 130)."""
from __future__ import annotations

import json
import os

import numpy as np
import pytest

import cpva_mbs as cm
import cpva_mbs.workflows.pipeline as pipeline
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import SimulationError, SimulationInterrupted
from cpva_mbs.run.guards import NO_LIMITS_ENV
from cpva_mbs.run.results import load_result

from .conftest import PM1, one_error_line, parse_error_line, synthetic_result

WITH, WITHOUT, SWING = 1.0, 4.0, 0.01
"""Order-1 rotor acceleration with and without absorbers (rad/s^2) and the pendula's swing (rad)."""


@pytest.fixture
def runs(monkeypatch):
    """Replace both runs of :func:`cpva_mbs.workflows.pipeline.run_case` by synthetic results;
    ``runs.calls`` lists ``(which, model, keyword arguments)`` of every call."""

    class Runs:
        calls: list = []
        swing = SWING
        environ: list = []

        def simulate(self, model, **kwargs):
            self.calls.append(("run", model, kwargs))
            self.environ.append(os.environ.get(NO_LIMITS_ENV))
            return synthetic_result(model, acceleration=WITH, swing=self.swing)

        def simulate_baseline(self, model, **kwargs):
            self.calls.append(("baseline", model, kwargs))
            return synthetic_result(model, acceleration=WITHOUT, swing=0.0)

    stub = Runs()
    stub.calls, stub.environ = [], []
    monkeypatch.setattr(pipeline, "simulate", stub.simulate)
    monkeypatch.setattr(pipeline, "simulate_baseline", stub.simulate_baseline)
    return stub


def test_parser_defaults():
    args = _parser().parse_args(["simulate", "m.toml"])
    assert args.command == "simulate" and args.model == "m.toml"
    assert (args.out, args.baseline, args.end_time, args.step, args.steady_from, args.cache) == (None,) * 6
    assert not any((args.json, args.no_cache, args.no_plots, args.quiet, args.full_history, args.no_limits,
                    args.allow_ramp_window))


def test_parser_reads_every_option(tmp_path):
    args = _parser().parse_args(["simulate", "m.toml", "--out", str(tmp_path), "--json", "--baseline", "locked",
                                 "--end-time", "12", "--step", "0.001", "--steady-from", "8", "--cache",
                                 str(tmp_path / "c"), "--no-cache", "--no-plots", "--quiet", "--full-history",
                                 "--no-limits", "--allow-ramp-window"])
    assert (args.out, args.baseline, args.end_time, args.step, args.steady_from, args.cache) == (
        tmp_path, "locked", 12.0, 0.001, 8.0, tmp_path / "c")
    assert all((args.json, args.no_cache, args.no_plots, args.quiet, args.full_history, args.no_limits,
                args.allow_ramp_window))


def test_json_run_prints_one_object_and_writes_the_results_and_summary(runs, run_cli, tmp_path):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("simulate", PM1, "--out", out, "--json", "--quiet", "--no-cache", "--no-plots",
                                   "--end-time", "12")
    assert code == ExitCode.OK, stderr
    # --end-time 12 is before the file's steady_from = 20 s: the default window rule (docs/model-files.md:
    # the later of ramp_time + 5 s and half the end time) gives max(5 + 5, 6) = 10 s
    assert one_error_line(stderr) == "cpva-mbs: note: steady window now starts at 10 s"
    (run, model, kwargs), (base, base_model, base_kwargs) = runs.calls
    assert (run, base) == ("run", "baseline") and base_model is model
    assert model.simulation.end_time == 12.0 and model.analysis.steady_from is None and model.steady_from() == 10.0
    assert kwargs == {"step": None, "progress": False, "failed_result_path": out / "pm_order1_failed.npz",
                      "limits": True, "full_history": False}
    assert base_kwargs == {"cache": False, "step": None, "progress": False, "full_history": False}
    data = json.loads(stdout)  # exactly one JSON object
    assert data["attenuation_percent"] == pytest.approx(100.0 * (1.0 - WITH / WITHOUT), abs=1e-9)
    line = data["order_amplitudes"]["1"]
    assert line["with"] == pytest.approx(WITH, rel=1e-12) and line["without"] == pytest.approx(WITHOUT, rel=1e-12)
    assert data["max_swing_rad"] == pytest.approx(SWING, rel=1e-12)
    assert data["model"] == str(PM1) and data["solver"] == "synthetic" and data["baseline_kind"] == "removed"
    assert data["window_inside_ramp"] is False and data["swing_warning"] is None
    assert data["files"] == {"result": str(out / "pm_order1.npz"), "baseline": str(out / "pm_order1_baseline.npz")}
    assert json.loads((out / "pm_order1_summary.json").read_text()) == data
    assert sorted(p.name for p in out.iterdir()) == ["pm_order1.npz", "pm_order1_baseline.npz",
                                                     "pm_order1_summary.json"]  # atomic writes: no temp file
    stored = load_result(out / "pm_order1.npz")
    expected = synthetic_result(model, acceleration=WITH, swing=SWING)
    np.testing.assert_array_equal(stored.time, expected.time)
    np.testing.assert_array_equal(stored.rotor_acceleration, expected.rotor_acceleration)
    base_stored = load_result(out / "pm_order1_baseline.npz")
    assert np.abs(base_stored.rotor_acceleration).max() == pytest.approx(WITHOUT, rel=1e-12)


def test_options_reach_the_runs(runs, run_cli, tmp_path, monkeypatch):
    monkeypatch.delenv(NO_LIMITS_ENV, raising=False)
    out, cache = tmp_path / "out", tmp_path / "cache"
    code, stdout, stderr = run_cli("simulate", PM1, "--out", out, "--json", "--no-plots", "--end-time", "12",
                                   "--steady-from", "8", "--step", "0.001", "--full-history", "--no-limits",
                                   "--baseline", "locked", "--cache", cache)
    assert code == ExitCode.OK, stderr
    assert stderr == ""  # an explicit window inside the run: no note
    (_, model, kwargs), (_, _, base_kwargs) = runs.calls
    assert model.analysis.steady_from == 8.0 and model.analysis.baseline == "locked"
    assert kwargs == {"step": 0.001, "progress": None, "failed_result_path": out / "pm_order1_failed.npz",
                      "limits": False, "full_history": True}
    assert base_kwargs == {"cache": cache, "step": 0.001, "progress": None, "full_history": True}
    assert runs.environ == ["1"] and NO_LIMITS_ENV not in os.environ  # set for the command only
    assert cache.is_dir()  # made writable before the run
    data = json.loads(stdout)
    assert data["baseline_kind"] == "locked" and data["window_s"][1] == pytest.approx(12.0)
    assert data["window_s"][0] >= 8.0


def test_table_output_and_figures(runs, run_cli, tmp_path):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("simulate", PM1, "--out", out, "--quiet", "--no-cache", "--end-time", "12")
    assert code == ExitCode.OK, stderr
    assert "%Att (eq. 9) = 75.00 %" in stdout  # 100 (1 - 1/4)
    assert "solver synthetic step" in stdout and "wall time 0.250 s (baseline 0.250 s)" in stdout
    assert stdout.rstrip().endswith(f"written to {out}/")
    for name in ("pm_order1_attenuation.png", "pm_order1_swing.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    files = json.loads((out / "pm_order1_summary.json").read_text())["files"]
    assert files["attenuation_figure"] == str(out / "pm_order1_attenuation.png")
    assert files["swing_figure"] == str(out / "pm_order1_swing.png")


def test_a_swing_warning_goes_to_stderr_with_json(runs, run_cli, tmp_path):
    runs.swing = 2.0  # rad: beyond the analysis's 90 deg (pi / 2), short of turning over (pi)
    code, stdout, stderr = run_cli("simulate", PM1, "--out", tmp_path, "--json", "--quiet", "--no-cache",
                                   "--no-plots", "--end-time", "12")
    assert code == ExitCode.OK
    data = json.loads(stdout)
    assert data["turns_over_pivot"] == 0 and data["max_swing_rad"] == pytest.approx(2.0, rel=1e-12)
    warning = [line for line in stderr.splitlines() if "warning" in line]
    assert warning == [f"cpva-mbs: warning: {data['swing_warning']}"]
    assert "swung to 2 rad at t = " in data["swing_warning"] and "(90 deg)" in data["swing_warning"]


@pytest.mark.parametrize("extra, line", [
    (["--end-time", "0"], "cpva-mbs: error: --end-time: expected a positive number of seconds, got 0.0"),
    (["--end-time", "inf"], "cpva-mbs: error: --end-time: expected a positive number of seconds, got inf"),
    (["--step", "-1"], "cpva-mbs: error: --step: expected a positive number of seconds, got -1.0"),
    (["--step", "nan"], "cpva-mbs: error: --step: expected a positive number of seconds, got nan"),
    (["--steady-from", "-1"], "cpva-mbs: error: --steady-from: expected a time >= 0 s, got -1.0"),
    (["--steady-from", "nan"], "cpva-mbs: error: --steady-from: expected a time >= 0 s, got nan"),
    (["--steady-from", "12", "--end-time", "12"],
     "cpva-mbs: error: --steady-from 12.0 s is not before --end-time 12.0 s"),
])
def test_bad_options_exit_2_in_one_line_before_anything_runs(runs, run_cli, tmp_path, extra, line):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("simulate", PM1, "--out", out, "--quiet", *extra)
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr) == line and stdout == ""
    assert runs.calls == [] and not out.exists()


@pytest.mark.parametrize("text, words", [
    (None, "model file not found"),
    ('[rotor]\ntype = "rigid"\ninertia = 0.06\nspeed_rpm = 875\n[excitation]\norders = [1.0]\namplitudes = [1.0]\n',
     "the model has no [[absorbers]]: nothing to compare against its baseline"),
    ('[rotor]\ntype = "rigid"\ninertia = 0.06\nspeed_rpm = 875\n[[absorbers]]\nmorphology = "point_mass"\n'
     "count = 2\nmass = 1.0\npivot_radius = 0.03\nlength = 0.03\n", "the model has no [excitation]: attenuation is "
     "undefined"),
])
def test_a_bad_model_file_exits_2_naming_it(runs, run_cli, tmp_path, text, words):
    path = tmp_path / "m.toml"
    if text is not None:
        path.write_text(text)
    code, stdout, stderr = run_cli("simulate", path, "--out", tmp_path / "out", "--quiet")
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == f"cpva-mbs: error: {path}: {words}"
    assert runs.calls == [] and not (tmp_path / "out").exists()


@pytest.mark.parametrize("extra, words", [
    (["--baseline", "bogus"], "argument --baseline: invalid choice: 'bogus' (choose from 'removed', 'locked')"),
    (["--end-time", "abc"], "argument --end-time: invalid float value: 'abc'"),
    (["--out", ""], "argument --out: expected a path, got '' (for the current folder give '.')"),
    (["--cache", " "], "argument --cache: expected a path, got ' ' (for the current folder give '.')"),
])
def test_arguments_the_parser_refuses_exit_2(runs, run_cli, extra, words):
    code, stdout, stderr = run_cli("simulate", PM1, *extra)
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert parse_error_line(stderr) == f"cpva-mbs: error: {words}"
    assert runs.calls == []


def _stale(out):
    out.mkdir()
    for name in ("pm_order1.npz", "pm_order1_baseline.npz", "pm_order1_summary.json", "pm_order1_failed.npz"):
        (out / name).write_bytes(b"an earlier run")


def test_a_failed_run_exits_3_and_removes_the_earlier_complete_results(monkeypatch, run_cli, tmp_path):
    out = tmp_path / "out"
    _stale(out)

    def fail(model, **kwargs):
        partial = synthetic_result(model, acceleration=WITH, swing=SWING, end_time=3.0, status="failed")
        partial.save(kwargs["failed_result_path"])  # as simulate does with the path it is given
        raise SimulationError(f"diverged at t = 3 s (partial result saved to {kwargs['failed_result_path']})",
                              partial=partial, time=3.0)

    monkeypatch.setattr(pipeline, "simulate", fail)
    code, stdout, stderr = run_cli("simulate", PM1, "--out", out, "--quiet", "--no-cache", "--end-time", "12")
    assert code == ExitCode.SIMULATION_FAILED and stdout == ""
    assert one_error_line(stderr.replace("cpva-mbs: note: steady window now starts at 10 s\n", "")) == (
        f"cpva-mbs: simulation failed: diverged at t = 3 s (partial result saved to {out / 'pm_order1_failed.npz'})")
    assert sorted(p.name for p in out.iterdir()) == ["pm_order1_failed.npz"]
    assert load_result(out / "pm_order1_failed.npz").time[-1] == pytest.approx(3.0, abs=0.01)


def test_a_failed_baseline_exits_3_and_keeps_the_run(monkeypatch, run_cli, tmp_path):
    out = tmp_path / "out"
    _stale(out)
    monkeypatch.setattr(pipeline, "simulate", lambda model, **kw: synthetic_result(model, acceleration=WITH,
                                                                                      swing=SWING))

    def fail(model, **kwargs):
        raise SimulationError("baseline diverged", time=1.0)

    monkeypatch.setattr(pipeline, "simulate_baseline", fail)
    code, stdout, stderr = run_cli("simulate", PM1, "--out", out, "--quiet", "--no-cache", "--end-time", "12")
    assert code == ExitCode.SIMULATION_FAILED
    assert stderr.splitlines()[-1] == "cpva-mbs: simulation failed: baseline diverged" and "Traceback" not in stderr
    assert load_result(out / "pm_order1.npz").ok  # this run's, saved before the baseline started
    assert not (out / "pm_order1_failed.npz").exists()  # the earlier failure is outdated by it


def test_an_interrupted_baseline_exits_130_naming_both_files(monkeypatch, run_cli, tmp_path):
    out = tmp_path / "out"
    monkeypatch.setattr(pipeline, "simulate", lambda model, **kw: synthetic_result(model, acceleration=WITH,
                                                                                      swing=SWING))

    def interrupt(model, **kwargs):
        partial = synthetic_result(model, acceleration=WITHOUT, swing=0.0, end_time=2.0, status="failed")
        raise SimulationInterrupted("interrupted at t = 2 s", partial=partial, time=2.0)

    monkeypatch.setattr(pipeline, "simulate_baseline", interrupt)
    code, stdout, stderr = run_cli("simulate", PM1, "--out", out, "--quiet", "--no-cache", "--end-time", "12")
    assert code == ExitCode.INTERRUPTED
    assert stderr.splitlines()[-1] == (
        f"cpva-mbs: interrupted: interrupted at t = 2 s; the run with absorbers is complete in {out / 'pm_order1.npz'}"
        f", the baseline up to the interrupt in {out / 'pm_order1_baseline_failed.npz'}")
    assert load_result(out / "pm_order1.npz").ok
    assert load_result(out / "pm_order1_baseline_failed.npz").time[-1] == pytest.approx(2.0, abs=0.01)
    assert not (out / "pm_order1_summary.json").exists()


def test_an_interrupted_run_exits_130_and_removes_the_earlier_complete_results(monkeypatch, run_cli, tmp_path):
    out = tmp_path / "out"
    _stale(out)

    def interrupt(model, **kwargs):
        raise SimulationInterrupted(f"interrupted at t = 1 s; partial result in {kwargs['failed_result_path']}",
                                    time=1.0, path=str(kwargs["failed_result_path"]))

    monkeypatch.setattr(pipeline, "simulate", interrupt)
    code, stdout, stderr = run_cli("simulate", PM1, "--out", out, "--quiet", "--no-cache", "--end-time", "12")
    assert code == ExitCode.INTERRUPTED
    assert stderr.splitlines()[-1] == (f"cpva-mbs: interrupted: interrupted at t = 1 s; partial result in "
                                       f"{out / 'pm_order1_failed.npz'}")
    assert sorted(p.name for p in out.iterdir()) == ["pm_order1_failed.npz"]


def test_the_default_folder_is_results_and_the_model_name(runs, run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, stderr = run_cli("simulate", PM1, "--quiet", "--no-cache", "--no-plots", "--end-time", "12")
    assert code == ExitCode.OK, stderr
    assert (tmp_path / "results" / "pm_order1" / "pm_order1_summary.json").is_file()
    assert cm.load_result(tmp_path / "results" / "pm_order1" / "pm_order1.npz").ok
