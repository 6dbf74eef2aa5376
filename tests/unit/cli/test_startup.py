"""``cpva-mbs startup`` (:mod:`cpva_mbs.cli.startup`): the options and what reaches
:func:`~cpva_mbs.workflows.startup.simulate_startup` (a stub), ``--phases`` parsing, bad input
(exit 2, one line naming the flag), a failed run (exit 3), and one real 0.6 s start-up whose
printed and written metrics are checked against the stored result's own channels."""
from __future__ import annotations

import json

import numpy as np
from pathlib import Path

import pytest

import cpva_mbs.workflows.startup as startup_workflow
from cpva_mbs.analysis.startup import Phases
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.cli.startup import _phases
from cpva_mbs.core.errors import SimulationError
from cpva_mbs.run.results import load_result

from .conftest import MODELS, one_error_line

BASELINE = MODELS / "zeng_dmf_startup" / "startup_baseline.toml"
"""The start-up paper's DMF driveline without absorbers (rest to idle)."""
PHASES_TEXT = "--phases: expected A_END:C_START in s with 0 < A_END < C_START < end time, or 'detect'"


@pytest.fixture
def calls(monkeypatch):
    """``simulate_startup`` replaced by a stub that records its keyword arguments and fails
    like a diverged run."""
    seen = []

    def fail(model, **kwargs):
        seen.append((model, kwargs))
        raise SimulationError("the driveline diverged at t = 0.1 s", time=0.1)

    monkeypatch.setattr(startup_workflow, "simulate_startup", fail)
    return seen


def test_parser_defaults_and_options(tmp_path):
    args = _parser().parse_args(["startup", "m.toml"])
    assert (args.model, args.out, args.json, args.end_time, args.step, args.phases) == (
        "m.toml", None, False, None, None, None)
    assert not (args.no_plots or args.quiet)
    args = _parser().parse_args(["startup", "m.toml", "--out", str(tmp_path), "--json", "--end-time", "2", "--step",
                                 "1e-5", "--phases", "0.4:1", "--no-plots", "--quiet"])
    assert (args.out, args.json, args.end_time, args.step, args.phases) == (tmp_path, True, 2.0, 1e-5, "0.4:1")
    assert args.no_plots and args.quiet


def test_phases_option():
    assert _phases(None, 5.0) is None
    assert _phases("detect", 5.0) == _phases(" Detect ", 5.0) == startup_workflow.DETECT
    assert _phases("0.4:3", 5.0) == Phases(0.4, 3.0, 5.0, detected=False)


@pytest.mark.parametrize("text", ["0.4", "a:b", "3:0.4", "0.4:5", "0:3", "0.4:3:4"])
def test_bad_phases_are_refused_naming_the_flag(text):
    with pytest.raises(ValueError) as info:
        _phases(text, 5.0)
    assert str(info.value).startswith(PHASES_TEXT)


@pytest.mark.parametrize("flags, kwargs", [
    ([], {"end_time": None, "step": None, "phases": None, "progress": None}),
    (["--quiet", "--phases", "detect"], {"end_time": None, "step": None, "phases": "detect", "progress": False}),
    (["--json", "--end-time", "2", "--step", "1e-5", "--phases", "0.4:1"],
     {"end_time": 2.0, "step": 1e-5, "phases": Phases(0.4, 1.0, 2.0, detected=False), "progress": False}),
])
def test_options_reach_the_start_up_and_a_failed_run_exits_3(calls, run_cli, tmp_path, flags, kwargs):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("startup", BASELINE, "--out", out, *flags)
    assert code == ExitCode.SIMULATION_FAILED and stdout == ""
    assert one_error_line(stderr) == "cpva-mbs: simulation failed: the driveline diverged at t = 0.1 s"
    ((model, got),) = calls
    # the run up to a failure or Ctrl-C is kept beside the outputs, as simulate keeps it
    assert got.pop("failed_result_path") == out / f"{Path(BASELINE).stem}_failed.npz"
    assert got == kwargs and model.rotor.type == "driveline"
    assert out.is_dir() and not (out / "result.npz").exists()  # the folder is checked before the run


@pytest.mark.parametrize("flags, line", [
    (["--end-time", "0"], "--end-time: expected a number > 0, got 0.0"),
    (["--end-time", "nan"], "--end-time: expected a number > 0, got nan"),
    (["--step=-1e-5"], "--step: expected a number > 0, got -1e-05"),
    (["--phases", "0.4"], PHASES_TEXT),
    (["--end-time", "2", "--phases", "0.4:3"], PHASES_TEXT),  # C after the end of the run
])
def test_bad_options_exit_2_in_one_line_before_the_run(calls, run_cli, tmp_path, flags, line):
    code, stdout, stderr = run_cli("startup", BASELINE, "--out", tmp_path / "out", *flags)
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr).startswith(f"cpva-mbs: error: {line}")
    assert calls == [] and not (tmp_path / "out").exists()


def test_an_unwritable_out_exits_2_before_the_run(calls, run_cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a folder")
    code, _, stderr = run_cli("startup", BASELINE, "--out", blocker)
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr).startswith("cpva-mbs: error: --out: ") and calls == []


@pytest.mark.exudyn  # simulates 0.6 s of the start-up with Exudyn
def test_a_short_start_up_writes_the_result_metrics_and_figures(run_cli, tmp_path):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("startup", BASELINE, "--end-time", "0.6", "--phases", "0.2:0.4", "--out", out,
                                   "--json")
    assert code == ExitCode.OK, stderr
    data = json.loads(stdout)
    names = ("startup_dmf_angle.png", "startup_order2_speed.png", "startup_order2_time.png", "startup_speed.png")
    assert data["out"] == str(out) and data["figures"] == [str(out / n) for n in names]
    assert sorted(p.name for p in out.iterdir()) == sorted(["result.npz", "startup.json", *names])
    assert data["phases"] == {"a_end": 0.2, "c_start": 0.4, "end": 0.6, "detected": False}
    assert data["phases_source"] == "given"
    written = json.loads((out / "startup.json").read_text())
    assert written["metrics"] == data["metrics"] and written["paper_metrics"] == data["paper_metrics"]

    run = load_result(out / "result.npz")
    assert run.ok and run.time[-1] == pytest.approx(0.6, abs=1e-9)
    for name, (a, b) in (("A", (0.0, 0.2)), ("B", (0.2, 0.4)), ("C", (0.4, 0.6))):
        metric = data["metrics"][name]
        inside = (run.time >= a) & (run.time <= b)
        assert metric["max_dmf_angle"] == pytest.approx(np.abs(run.channel("dmf_angle")[inside]).max(), rel=1e-12)
        assert metric["gamma"] == pytest.approx(1.0 - metric["secondary"] / metric["primary"], rel=1e-12)
    a = data["metrics"]["A"]  # phase A: the largest |acceleration| of primary and secondary
    phase_a = run.time <= 0.2
    assert a["primary"] == pytest.approx(np.abs(run.channel("primary", 2)[phase_a]).max(), rel=1e-12)
    assert a["secondary"] == pytest.approx(np.abs(run.channel("rotor", 2)[phase_a]).max(), rel=1e-12)
    assert data["paper_metrics"]["a_A1max"] == a["primary"] and data["paper_metrics"]["gamma_A"] == a["gamma"]

    code, stdout, _ = run_cli("startup", BASELINE, "--end-time", "0.6", "--phases", "0.2:0.4", "--out", out,
                              "--no-plots", "--quiet")
    lines = stdout.splitlines()
    assert code == ExitCode.OK and lines[0] == "DMF driveline start-up (baseline)"
    assert lines[1].startswith("phases (from --phases): A 0-0.2 s, B 0.2-0.4 s, C 0.4-0.6 s")
    assert f"a_A1max = {a['primary']:.4g}" in stdout and lines[-1] == f"written to {out}/"
