"""``cpva-mbs optimize`` (:mod:`cpva_mbs.cli.optimize`) without a search: the options, every
documented bad input (exit 2, one line naming the flag, before anything runs), and what the
command writes and returns for a given search result (a stub of
:func:`~cpva_mbs.workflows.studies.optimize.optimize_design` returning hand-made evaluations):
``optimization.json`` while the search runs and at its end, ``optimization.png``, exit 3
without a feasible design, exit 130 on an interrupt, and errors of the search naming the flag."""
from __future__ import annotations

import json
import math

import pytest

import cpva_mbs.workflows.studies.optimize as optimize_workflow
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.cli.optimize import _bounds, _loads, _speeds, _yield_point
from cpva_mbs.core.errors import ModelError
from cpva_mbs.workflows.studies.optimize import (DesignEvaluation, OptimizationInterrupted, OptimizationResult,
                                                 PointEvaluation, Variable)

from .conftest import PM1, one_error_line, parse_error_line

FIELD = "absorbers.0.length"
VARY = ["--vary", f"{FIELD}=0.03:0.04", "--speeds", "700:1400:2"]


def _design(length: float, percents: tuple[float, float], *, status: str = "complete", cached: int = 0,
            feasible: bool = True) -> DesignEvaluation:
    """A design evaluated at 700 and 1400 rpm, full load, its first ``cached`` runs read from the cache."""
    points = tuple(PointEvaluation(speed, 1.0, p if status == "complete" else math.nan, 0.1, None,
                                   status if k == 0 else "complete", "diverged" if status != "complete" else None,
                                   cached=k < cached)
                   for k, (speed, p) in enumerate(zip((700.0, 1400.0), percents)))
    return DesignEvaluation({FIELD: length}, points, min(percents), feasible)


START = _design(0.03621, (80.0, 90.0))
BETTER = _design(0.035, (85.0, 95.0), cached=1)


def _found(*history: DesignEvaluation, best: DesignEvaluation | None = None) -> OptimizationResult:
    return OptimizationResult((Variable(FIELD, 0.03, 0.04),), best or max(history, key=lambda e: e.objective),
                              history[0], tuple(history), "Nelder-Mead", 0.9)


@pytest.fixture
def search(monkeypatch, tmp_path):
    """``optimize_design`` replaced: it reports the start design as a partial result, then
    returns ``search.result`` (or raises ``search.error``); ``search.calls`` holds its arguments
    and ``search.partial`` the ``optimization.json`` written in between."""

    class Search:
        calls: list = []
        partial: list = []
        result = _found(START, BETTER)
        error = None

    stub = Search()
    stub.calls, stub.partial = [], []

    def optimize_design(model, variables, speeds, loads, **kwargs):
        stub.calls.append((model, variables, speeds, loads, kwargs))
        kwargs["progress"](_found(START))
        stub.partial.append(json.loads((kwargs["cache"].parent / "optimization.json").read_text()))
        if stub.error is not None:
            raise stub.error
        return stub.result

    monkeypatch.setattr(optimize_workflow, "optimize_design", optimize_design)
    return stub


def test_parser_defaults():
    args = _parser().parse_args(["optimize", "m.toml", *VARY])
    assert (args.vary, args.speeds, args.loads, args.end_time, args.set) == ([f"{FIELD}=0.03:0.04"], "700:1400:2",
                                                                           "1.0", None, [])
    assert (args.swing_margin, args.method, args.budget, args.seed, args.workers) == (0.9, "nelder-mead", 30, 0, 1)
    assert (args.tolerances, args.min_yield, args.yield_samples, args.yield_at, args.out) == (None,) * 5
    assert not (args.allow_ramp_window or args.no_limits)


@pytest.mark.parametrize("missing, flag", [(["--speeds", "700:700:1"], "--vary"), (["--vary", "a=1:2"], "--speeds")])
def test_vary_and_speeds_are_required(run_cli, missing, flag):
    code, stdout, stderr = run_cli("optimize", PM1, *missing)
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert parse_error_line(stderr) == f"cpva-mbs: error: the following arguments are required: {flag}"


def test_the_options_reach_the_search_and_the_results_are_written(search, run_cli, tmp_path):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("optimize", PM1, *VARY, "--loads", "0.5,1", "--end-time", "12", "--set",
                                   "excitation.ramp_time=0.5", "--swing-margin", "0.8", "--method", "de", "--budget",
                                   "7", "--seed", "3", "--workers", "1", "--allow-ramp-window", "--out", out)
    assert code == ExitCode.OK, stderr
    ((model, variables, speeds, loads, kwargs),) = search.calls
    assert model.path == str(PM1) and variables == {FIELD: (0.03, 0.04)}
    assert speeds == [700.0, 1400.0] and loads == [0.5, 1.0]
    assert {k: kwargs[k] for k in ("end_time", "overrides", "swing_margin", "method", "max_evaluations", "seed",
                                   "workers", "cache", "tolerances", "min_yield", "yield_point",
                                   "allow_ramp_window")} == {
        "end_time": 12.0, "overrides": {"excitation.ramp_time": 0.5}, "swing_margin": 0.8,
        "method": "differential_evolution", "max_evaluations": 7, "seed": 3, "workers": 1, "cache": out / "results",
        "tolerances": None, "min_yield": None, "yield_point": None, "allow_ramp_window": True}
    (partial,) = search.partial  # written after the start design, while the search ran
    assert partial["partial"] is True and len(partial["history"]) == 1
    data = json.loads((out / "optimization.json").read_text())
    assert data["partial"] is False and data["model"] == str(PM1)
    assert data["speeds_rpm"] == [700.0, 1400.0] and data["loads"] == [0.5, 1.0]
    assert data["variables"] == {FIELD: [0.03, 0.04]} and data["method"] == "Nelder-Mead"
    assert [e["values"] for e in data["history"]] == [{FIELD: 0.03621}, {FIELD: 0.035}]
    assert data["start"] == data["history"][0] and data["best"] == data["history"][1]
    best = data["best"]  # the worst point of 85 and 95 %, two runs of which one cached
    assert (best["objective"], best["worst_percent"], best["feasible"], best["runs"], best["cached_runs"]) == (
        85.0, 85.0, True, 2, 1)
    assert data["gain"] == pytest.approx(85.0 - 80.0) and data["within_noise"] is None and data["noise"] is None
    assert (out / "optimization.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in out.iterdir()) == ["optimization.json", "optimization.png"]  # no temp files
    assert stdout.startswith("design search (Nelder-Mead, 2 evaluations, swing margin 0.9)")
    assert f"  {FIELD}: 0.03621 -> 0.035 (bounds [0.03, 0.04])" in stdout
    assert stdout.splitlines()[-1] == f"written to {out}/ (optimization.json, optimization.png)"


def test_the_default_folder_and_loads(search, run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, stderr = run_cli("optimize", PM1, *VARY)
    assert code == ExitCode.OK, stderr
    ((_, _, _, loads, kwargs),) = search.calls
    assert loads == [1.0] and kwargs["overrides"] is None and kwargs["method"] == "Nelder-Mead"
    assert (tmp_path / "results" / "pm_order1_optimize" / "optimization.json").is_file()


def test_no_feasible_design_exits_3_naming_why(search, run_cli, tmp_path):
    failed = _design(0.035, (85.0, 95.0), status="failed", feasible=False)
    search.result = _found(_design(0.03621, (80.0, 90.0), feasible=False), failed, best=failed)
    code, stdout, stderr = run_cli("optimize", PM1, *VARY, "--out", tmp_path)
    assert code == ExitCode.SIMULATION_FAILED
    assert one_error_line(stderr) == (f"cpva-mbs: {PM1}: no feasible design among the 2 evaluated; the best one: "
                                      "failed at 700 rpm, load 1: diverged")
    assert json.loads((tmp_path / "optimization.json").read_text())["best"]["feasible"] is False
    assert "(infeasible)" in stdout


def test_an_interrupt_writes_the_designs_so_far_and_exits_130(search, run_cli, tmp_path):
    search.error = OptimizationInterrupted("interrupted", result=_found(START, BETTER))
    code, _, stderr = run_cli("optimize", PM1, *VARY, "--out", tmp_path)
    assert code == ExitCode.INTERRUPTED
    assert one_error_line(stderr) == (f"cpva-mbs: interrupted: 2 design evaluation(s) written to "
                                      f"{tmp_path / 'optimization.json'} (partial); their runs are cached in "
                                      f"{tmp_path / 'results'}: run the same command again to reuse them")
    data = json.loads((tmp_path / "optimization.json").read_text())
    assert data["partial"] is True and len(data["history"]) == 2
    assert (tmp_path / "optimization.png").is_file()


def test_an_interrupt_before_the_start_design_finished_exits_130(search, run_cli, tmp_path):
    search.error = OptimizationInterrupted("interrupted", result=None)
    code, _, stderr = run_cli("optimize", PM1, *VARY, "--out", tmp_path)
    assert code == ExitCode.INTERRUPTED
    assert one_error_line(stderr) == (f"cpva-mbs: interrupted before the start design finished; its finished runs "
                                      f"are cached in {tmp_path / 'results'}: run the same command again to reuse them")


@pytest.mark.parametrize("error, line", [
    (ModelError("expected a number > 0, got -1", field=FIELD),
     f"{PM1}: --vary: {FIELD}: expected a number > 0, got -1"),
    (ModelError("expected an integer", field="seed"), f"{PM1}: --seed: expected an integer"),
    (ModelError("expected at least 1", field="max_evaluations"), f"{PM1}: --budget: expected at least 1"),
    (ModelError("the window is empty", field="analysis.steady_from"),
     f"{PM1}: analysis.steady_from: the window is empty (--end-time 4 sets simulation.end_time = 4 s and "
     "analysis.steady_from = 2 s)"),
])
def test_errors_of_the_search_name_the_flag_and_the_model(search, run_cli, tmp_path, error, line):
    search.error = error
    code, _, stderr = run_cli("optimize", PM1, *VARY, "--end-time", "4", "--out", tmp_path)
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr) == f"cpva-mbs: error: {line}"


@pytest.mark.parametrize("extra, line", [
    (["--vary", f"{FIELD}=0.04:0.03"], f"--vary: expected a field path and LO < HI, got '{FIELD}=0.04:0.03'"),
    (["--vary", f"{FIELD}=a:1"], f"--vary: expected PATH=LO:HI, got '{FIELD}=a:1'"),
    (["--vary", f"{FIELD}=0:inf"], f"--vary: expected a field path and LO < HI, got '{FIELD}=0:inf'"),
    (["--vary", "=0:1"], "--vary: expected a field path and LO < HI, got '=0:1'"),
    (["--vary", "absorbers[0].length=0.03:0.04"],
     f"--vary: 'absorbers[0].length' is given twice (also as '{FIELD}=0.03:0.04'): give each field once"),
    (["--speeds", "875:875:3"], "--speeds: expected 0 < A <= B and N >= 1 (A = B for N = 1, A < B for N > 1: N "
                                "distinct speeds), got '875:875:3'"),
    (["--speeds", "0:875:2"], "--speeds: expected 0 < A <= B and N >= 1 (A = B for N = 1, A < B for N > 1: N "
                              "distinct speeds), got '0:875:2'"),
    (["--speeds", "700:1400"], "--speeds: expected A:B:N (rpm, rpm, count), got '700:1400'"),
    (["--loads", "1,1"], "--loads: expected distinct values, got 1 more than once in [1, 1]"),
    (["--loads", "1,-1"], "--loads: expected load fractions > 0, got '1,-1'"),
    (["--loads", "full"], "--loads: expected comma-separated numbers, got 'full'"),
    (["--budget", "0"], "--budget: expected a budget >= 1, got 0"),
    (["--seed", "-1"], "--seed: expected a seed from 0 to 2**32 - 1 (4294967295), got -1"),
    (["--seed", str(2 ** 32)], f"--seed: expected a seed from 0 to 2**32 - 1 (4294967295), got {2 ** 32}"),
    (["--workers", "0"], "--workers: expected at least 1 worker, got 0"),
    (["--end-time", "0"], "--end-time: expected a positive number of seconds, got 0.0"),
    (["--yield-at", "700,1"], "--tolerances: --yield-at needs --tolerances STUDY (the yield constraint's units)"),
    (["--min-yield", "0.9", "--yield-samples", "4"],
     "--tolerances: --min-yield and --yield-samples need --tolerances STUDY (the yield constraint's units)"),
])
def test_bad_inputs_exit_2_in_one_line_before_the_search(search, run_cli, tmp_path, extra, line):
    code, stdout, stderr = run_cli("optimize", PM1, *VARY, *extra, "--out", tmp_path / "out")
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == f"cpva-mbs: error: {line}"
    assert search.calls == [] and not (tmp_path / "out").exists()


def test_too_many_workers_and_grid_points_exit_2(search, run_cli, tmp_path):
    code, _, stderr = run_cli("optimize", PM1, *VARY, "--workers", "257", "--out", tmp_path / "out")
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr).startswith("cpva-mbs: error: --workers: expected at most 256 workers, got 257")
    code, _, stderr = run_cli("optimize", PM1, "--vary", f"{FIELD}=0.03:0.04", "--speeds", "1:1000:1000", "--loads",
                              "0.5,1", "--out", tmp_path / "out")
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr).startswith("cpva-mbs: error: --speeds x --loads: 2,000 grid points (1,000 speeds "
                                             "x 2 loads, every design runs each) exceed the limit of 1,000")
    assert search.calls == [] and not (tmp_path / "out").exists()


@pytest.mark.parametrize("path, words", [
    ("absorbers.5.length", "absorbers.5.length: no entry 5: absorbers has 1 entry (entry 0)"),
    ("absorbers.0.lenght", "absorbers.0.lenght: no field 'lenght' in absorbers[0] (it has: "),
])
def test_a_path_the_model_does_not_have_exits_2_before_anything_runs(run_cli, tmp_path, path, words):
    """Checked by the search itself before its start design runs (no stub: nothing is simulated)."""
    code, _, stderr = run_cli("optimize", PM1, "--vary", f"{path}=0.03:0.04", "--speeds", "875:875:1", "--out",
                              tmp_path)
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr).startswith(f"cpva-mbs: error: {PM1}: --vary: {words}")
    assert not (tmp_path / "optimization.json").exists()


def test_parsers_of_the_grid_and_bounds():
    assert _speeds("700:1400:3") == [700.0, 1050.0, 1400.0] and _speeds("875:875:1") == [875.0]
    assert _loads("0.25,1") == [0.25, 1.0]
    assert _bounds([f"{FIELD}=0.03:0.04", "absorbers.0.mass=1:2"]) == {FIELD: (0.03, 0.04),
                                                                      "absorbers.0.mass": (1.0, 2.0)}
    assert _yield_point(None) is None and _yield_point("875,0.5") == (875.0, 0.5)
    for text in ("875", "875,0.5,1", "a,b"):
        with pytest.raises(ModelError, match=r"^--yield-at: expected RPM,LOAD \(two numbers\)"):
            _yield_point(text)
    for text in ("0,1", "875,-1", "nan,1"):
        with pytest.raises(ModelError, match=r"^--yield-at: expected a speed > 0 rpm and a load > 0"):
            _yield_point(text)
