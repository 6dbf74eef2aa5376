"""The ``cpva-mbs`` parser: the bare command prints the help, ``-v``/``-vv`` log to stderr."""
from __future__ import annotations

import logging
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from cpva_mbs.cli import main
from cpva_mbs.cli.app import COMMANDS, log_level
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.run.results import load_result

ROOT = Path(__file__).resolve().parents[3]
PM = ROOT / "models" / "cirelli_morphologies" / "pm_order1.toml"


def test_bare_command_prints_the_help_on_stdout_and_exits_0(capsys):
    assert main([]) == ExitCode.OK == 0
    bare = capsys.readouterr()
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    helped = capsys.readouterr()
    assert bare.out == helped.out
    assert bare.err == "" and bare.out.startswith("usage: cpva-mbs")


def test_python_m_cpva_mbs_without_a_subcommand_prints_the_help():
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-m", "cpva_mbs"], capture_output=True, text=True, cwd=ROOT, env=env,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout.startswith("usage: cpva-mbs")
    for name in COMMANDS:
        assert re.search(rf"^ +{re.escape(name)}\s", proc.stdout, flags=re.MULTILINE), name  # listed with its help
    assert "-v, --verbose" in proc.stdout


def test_log_level_per_count_of_v():
    assert log_level(0) is None
    assert log_level(1) == logging.INFO
    assert log_level(2) == log_level(3) == logging.DEBUG


def _simulate_args(tmp_path: Path, *flags: str) -> list[str]:
    return [*flags, "simulate", str(PM), "--end-time", "1.0", "--allow-ramp-window", "--no-plots", "--quiet",
            "--no-cache", "--out", str(tmp_path)]


def _log_lines(err: str, level: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith(f"cpva-mbs: {level} cpva_mbs.")]


@pytest.mark.exudyn  # simulates with Exudyn
def test_v_logs_the_run_on_stderr_and_restores_the_logger(tmp_path, capsys):
    package = logging.getLogger("cpva_mbs")
    handlers, level = list(package.handlers), package.level
    assert main(_simulate_args(tmp_path, "-v")) == ExitCode.OK
    err = capsys.readouterr().err
    run = load_result(tmp_path / "pm_order1.npz")
    info = _log_lines(err, "INFO")
    start = (f"cpva-mbs: INFO cpva_mbs.run.simulate: {run.meta['title']} ({PM}): simulating to 1 s, "
             f"step {run.meta['step']:g} s, solver {run.meta['solver']}")
    assert start in info  # the run with absorbers (the baseline logs its own line)
    ends = [line for line in info if ": complete at 1 s after " in line]
    assert len(ends) == 2  # with absorbers and the baseline
    assert _log_lines(err, "DEBUG") == []
    assert package.handlers == handlers and package.level == level  # nothing left behind for the next command


@pytest.mark.exudyn  # simulates with Exudyn
def test_vv_adds_debug_lines(tmp_path, capsys):
    assert main(_simulate_args(tmp_path, "-vv")) == ExitCode.OK
    err = capsys.readouterr().err
    assert _log_lines(err, "INFO") and _log_lines(err, "DEBUG")
    assert any("steps per period of order 1" in line for line in _log_lines(err, "DEBUG"))


@pytest.mark.exudyn  # simulates with Exudyn
def test_without_v_nothing_of_the_logger_shows(tmp_path, capsys):
    assert main(_simulate_args(tmp_path)) == ExitCode.OK
    err = capsys.readouterr().err
    assert "cpva_mbs.run.simulate" not in err and "INFO" not in err and "DEBUG" not in err
