"""``cpva-mbs study`` (:mod:`cpva_mbs.cli.study`) without running a case: the runner and the
report writer are replaced by stubs that return hand-made case summaries, so the options that
reach them, the printed table and JSON, exit 3 when a case failed, exit 130 on an interrupt,
``--animate`` reading a case from the cache, and each documented bad input (exit 2, one line
naming the flag or file, nothing run) are checked."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

import cpva_mbs as cm
import cpva_mbs.plots.animation as animation
import cpva_mbs.workflows.studies.report as report
import cpva_mbs.workflows.studies.runner as runner
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.workflows.studies.runner import StudyRun

from .conftest import PM1, one_error_line, parse_error_line, synthetic_result

CASES = {
    "pm_a": {"status": "complete", "attenuation_percent": 95.123, "paper_percent": 96.0,
             "orderwise_percent": {"1": 95.5}, "window_inside_ramp": False},
    "pm_b": {"status": "complete", "attenuation_percent": None, "paper_percent": None, "orderwise_percent": {},
             "window_inside_ramp": True},
}


@pytest.fixture
def study_file(tmp_path) -> Path:
    """Two cases of the paper's order-1 point masses, ``pm_a`` and ``pm_b``."""
    path = tmp_path / "tiny.toml"
    path.write_text(f'[study]\nname = "tiny"\n\n[[cases]]\nname = "pm_a"\nmodel = "{PM1}"\npaper_percent = 96.0\n\n'
                    f'[[cases]]\nname = "pm_b"\nmodel = "{PM1}"\n')
    return path


@pytest.fixture
def stubs(monkeypatch):
    """``run_study`` returns the summaries in ``stubs.summaries`` (or raises ``stubs.error``);
    ``write_report`` writes nothing; their arguments are in ``stubs.runs`` and ``stubs.reports``."""

    class Stubs:
        runs: list = []
        reports: list = []
        summaries = CASES
        error = None

    stub = Stubs()
    stub.runs, stub.reports = [], []

    def run_study(study, out, **kwargs):
        stub.runs.append((study, out, kwargs))
        if stub.error is not None:
            raise stub.error
        return StudyRun(study, Path(out), dict(stub.summaries), wall_time_s=2.0, simulated=3, cpu_time_s=3.0,
                        workers=2)

    def write_report(run, *, figures=True):
        stub.reports.append((run, figures))
        return {"markdown": run.out / "report.md", "html": run.out / "report.html"}

    monkeypatch.setattr(runner, "run_study", run_study)
    monkeypatch.setattr(report, "write_report", write_report)
    return stub


def test_parser_defaults(tmp_path):
    args = _parser().parse_args(["study", "s.toml"])
    assert (args.study, args.out, args.workers, args.executor, args.scheduler, args.cache, args.set, args.end_time) == (
        "s.toml", None, None, "local", None, None, [], None)
    assert not any((args.json, args.no_plots, args.no_limits, args.allow_ramp_window, args.quiet, args.full_history))
    assert (args.animate, args.start, args.end, args.speed, args.fps, args.frame, args.dpi, args.animation_out) == (
        None, None, None, 1.0, 25.0, "rotor", 80.0, None)


def test_the_options_reach_the_runner_and_the_table_is_printed(stubs, run_cli, study_file, tmp_path):
    out, cache = tmp_path / "out", tmp_path / "cache"
    code, stdout, stderr = run_cli("study", study_file, "--out", out, "--workers", "1", "--cache", cache, "--set",
                                   "absorbers.0.mass=1.2", "--end-time", "12", "--full-history", "--no-plots")
    assert code == ExitCode.OK, stderr
    ((study, got_out, kwargs),) = stubs.runs
    assert got_out == out and stderr == ""
    assert {k: v for k, v in kwargs.items() if k != "log"} == {
        "workers": 1, "executor": "local", "scheduler": None, "cache_dir": cache, "progress": None,
        "full_history": True}
    assert callable(kwargs["log"])  # per-case lines unless --quiet
    # --set in every case; --end-time 12 ends the run at 12 s and starts the window at half of it
    for case in study.cases:
        model = case.model()
        assert model.absorbers[0].mass == 1.2
        assert model.simulation.end_time == 12.0 and model.steady_from() == 6.0
    assert stubs.reports[0][1] is False  # --no-plots
    lines = stdout.splitlines()
    assert lines[0].split() == ["case", "%Att", "paper", "order-wise"]
    assert lines[1].split() == ["pm_a", "95.12", "96.0", "o1:", "95.50"]
    assert lines[2].split()[:2] == ["pm_b", "undef."] and lines[2].endswith("(window inside the ramp)")
    # parallel efficiency: 3 s of simulation in 2 s wall on 2 workers
    assert lines[3] == "2 cases in 2.0 s wall on 2 worker(s) (3 simulations run, parallel efficiency 75 %)"
    assert lines[4] == f"report: {out / 'report.md'} and {out / 'report.html'}"


def test_json_prints_one_object_and_quiet_hides_progress(stubs, run_cli, study_file, tmp_path):
    code, stdout, stderr = run_cli("study", study_file, "--out", tmp_path, "--json", "--executor", "dask",
                                   "--scheduler", "tcp://host:8786")
    assert code == ExitCode.OK and stderr == ""
    ((_, _, kwargs),) = stubs.runs
    assert (kwargs["executor"], kwargs["scheduler"], kwargs["progress"], kwargs["log"]) == (
        "dask", "tcp://host:8786", False, None)
    data = json.loads(stdout)
    assert (data["study"], data["wall_time_s"], data["workers"]) == ("tiny", 2.0, 2)
    assert data["parallel_efficiency"] == pytest.approx(0.75)
    assert data["cases"] == CASES
    assert data["files"] == {"markdown": str(tmp_path / "report.md"), "html": str(tmp_path / "report.html")}
    assert stubs.reports[0][1] is True


def test_the_default_folder_is_results_and_the_study_name(stubs, run_cli, study_file, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, stderr = run_cli("study", study_file, "--quiet")
    assert code == ExitCode.OK, stderr
    assert stubs.runs[0][1] == Path("results") / "tiny"


def test_a_failed_case_exits_3_and_is_named(stubs, run_cli, study_file, tmp_path):
    stubs.summaries = {**CASES, "pm_b": {"status": "failed", "error": "diverged at t = 3 s"}}
    code, stdout, stderr = run_cli("study", study_file, "--out", tmp_path, "--quiet")
    assert code == ExitCode.SIMULATION_FAILED
    assert one_error_line(stderr) == "cpva-mbs: 1 case(s) failed: pm_b (see the report)"
    assert [line.split() for line in stdout.splitlines() if line.startswith("pm_b")] == [
        ["pm_b", "failed", "diverged", "at", "t", "=", "3", "s"]]
    assert f"report: {tmp_path / 'report.md'}" in stdout  # written all the same


def test_an_interrupt_exits_130_and_says_what_is_kept(stubs, run_cli, study_file, tmp_path):
    stubs.error = KeyboardInterrupt()
    code, stdout, stderr = run_cli("study", study_file, "--out", tmp_path, "--quiet")
    assert code == ExitCode.INTERRUPTED and stdout == ""
    assert one_error_line(stderr) == (f"cpva-mbs: interrupted: the finished cases are kept in {tmp_path / 'cases'} "
                                      f"and their simulations in {tmp_path / 'results'}; run the same command again "
                                      "to resume")
    assert stubs.reports == []


@pytest.mark.parametrize("extra, line", [
    (["--scheduler", "tcp://host:8786"], "--scheduler: needs --executor dask"),
    (["--workers", "0"], "--workers: expected at least 1 worker, got 0"),
    (["--end-time", "0"], "--end-time: expected a positive number of seconds, got 0.0"),
    (["--set", "absorbers.0.mass"], "--set: expected FIELD=VALUE, got 'absorbers.0.mass'"),
    (["--fps", "10"], "--fps is an animation option: give --animate CASE too (the end of the simulated time is "
                      "--end-time)"),
    (["--start", "1", "--frame", "ground"], "--start, --frame are animation options: give --animate CASE too (the "
                                            "end of the simulated time is --end-time)"),
])
def test_bad_options_exit_2_in_one_line_before_anything_runs(stubs, run_cli, study_file, tmp_path, extra, line):
    code, stdout, stderr = run_cli("study", study_file, "--out", tmp_path / "out", *extra)
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == f"cpva-mbs: error: {line}"
    assert stubs.runs == [] and not (tmp_path / "out").exists()


def test_too_many_workers_and_a_bad_executor_exit_2(stubs, run_cli, study_file, tmp_path):
    code, _, stderr = run_cli("study", study_file, "--out", tmp_path / "out", "--workers", "257")
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr).startswith("cpva-mbs: error: --workers: expected at most 256 workers, got 257")
    code, _, stderr = run_cli("study", study_file, "--executor", "threads")
    assert code == ExitCode.BAD_INPUT
    assert parse_error_line(stderr) == ("cpva-mbs: error: argument --executor: invalid choice: 'threads' (choose "
                                        "from 'local', 'dask')")
    assert stubs.runs == []


def test_a_missing_study_file_exits_2_naming_it(stubs, run_cli, tmp_path):
    path = tmp_path / "none.toml"
    code, _, stderr = run_cli("study", path, "--out", tmp_path / "out")
    assert code == ExitCode.BAD_INPUT
    line = one_error_line(stderr)
    assert line.startswith(f"cpva-mbs: error: {path}: ") and "not found" in line
    assert stubs.runs == []


@pytest.fixture
def renders(monkeypatch):
    """The renderer replaced; the list of its ``(result, model, path, kwargs)``."""
    seen = []

    def render(result, model, path, **kwargs):
        seen.append((result, model, path, kwargs))
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"GIF89a")
        return path

    monkeypatch.setattr(animation, "animate", render)
    return seen


def test_animate_reads_the_case_from_the_cache_and_simulates_nothing(stubs, renders, run_cli, study_file, tmp_path,
                                                                      monkeypatch):
    def no_simulation(*args, **kwargs):
        raise AssertionError("study --animate simulated")

    monkeypatch.setattr(cm, "simulate", no_simulation)
    out = tmp_path / "out"
    code, _, stderr = run_cli("study", study_file, "--out", out, "--animate", "pm_a", "--fps", "10")
    assert code == ExitCode.BAD_INPUT
    line = one_error_line(stderr)
    prefix = "cpva-mbs: error: --animate: case 'pm_a': its result "
    assert line.startswith(prefix) and line.endswith(
        f" is not in the cache; run the study first (cpva-mbs study {study_file}, with the same options)")
    cached = Path(line[len(prefix):].split(" is not in the cache")[0])
    assert cached.parent == out / "results"  # the study's cache folder

    model = cm.load_model(PM1)
    synthetic_result(model, acceleration=1.0, swing=0.01).save(cached)  # as the study stores it
    code, stdout, stderr = run_cli("study", study_file, "--out", out, "--animate", "pm_a", "--fps", "10", "--frame",
                                   "ground")
    assert code == ExitCode.OK, stderr
    ((result, case_model, path, kwargs),) = renders
    assert path == out / "cases" / "pm_a.gif" and stdout == f"written {path}\n"
    assert case_model.path == str(PM1) and result.time[-1] == pytest.approx(model.simulation.end_time, abs=0.01)
    assert (kwargs["fps"], kwargs["frame"], kwargs["speed"]) == (10.0, "ground", 1.0)
    assert stubs.runs == []

    cached.write_bytes(cached.read_bytes()[:300])  # damaged
    code, _, stderr = run_cli("study", study_file, "--out", out, "--animate", "pm_a")
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr).startswith(f"{prefix}{cached} is damaged (")


def test_animate_an_unknown_case_exits_2_listing_the_cases(stubs, renders, run_cli, study_file, tmp_path):
    code, _, stderr = run_cli("study", study_file, "--out", tmp_path, "--animate", "pm_c")
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr) == (f"cpva-mbs: error: {study_file}: --animate: no case 'pm_c' in the study; its "
                                      "cases: pm_a, pm_b")
    assert renders == [] and stubs.runs == []
