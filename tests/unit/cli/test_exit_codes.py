""":mod:`cpva_mbs.cli.exit_codes`: the codes docs/cli.md documents, and the error each one
stands for, as the command reports it: one line on stderr, nothing on stdout, no traceback."""
from __future__ import annotations

import re

import pytest

import cpva_mbs.cli.simulate as simulate_cli
from cpva_mbs.cli import ExitCode
from cpva_mbs.core.errors import CpvaError, LimitError, ModelError, SimulationError, SimulationInterrupted

from .conftest import PM1, ROOT, one_error_line


def test_the_codes_are_those_of_the_docs():
    assert [(c.name, int(c)) for c in ExitCode] == [("OK", 0), ("BAD_INPUT", 2), ("SIMULATION_FAILED", 3),
                                                    ("INTERRUPTED", 130)]
    docs = " ".join((ROOT / "docs" / "cli.md").read_text(encoding="utf-8").split())
    assert re.search(r"Exit codes: 0 ok, 2 bad input \(one line on stderr, no traceback\), 3 simulation failed "
                     r"\(partial result saved as `<model>_failed\.npz`\), 130 interrupted", docs)


@pytest.mark.parametrize("error, code, line", [
    (ModelError("expected a number > 0, got -1", source="m.toml", field="rotor.inertia"), ExitCode.BAD_INPUT,
     "cpva-mbs: error: m.toml: rotor.inertia: expected a number > 0, got -1"),
    (LimitError("4e+13 integration steps exceed the limit", field="simulation.step"), ExitCode.BAD_INPUT,
     "cpva-mbs: error: simulation.step: 4e+13 integration steps exceed the limit"),
    (CpvaError("a cpva error"), ExitCode.BAD_INPUT, "cpva-mbs: error: a cpva error"),
    (ValueError("window impossible"), ExitCode.BAD_INPUT, "cpva-mbs: error: window impossible"),
    (PermissionError(13, "Permission denied", "/ro/out"), ExitCode.BAD_INPUT,
     "cpva-mbs: error: /ro/out: Permission denied"),
    (OSError("no file name"), ExitCode.BAD_INPUT, "cpva-mbs: error: no file name"),
    (SimulationError("diverged at t = 1.5 s", time=1.5), ExitCode.SIMULATION_FAILED,
     "cpva-mbs: simulation failed: diverged at t = 1.5 s"),
    (SimulationInterrupted("interrupted at t = 2 s; saved x_failed.npz", time=2.0, path="x_failed.npz"),
     ExitCode.INTERRUPTED, "cpva-mbs: interrupted: interrupted at t = 2 s; saved x_failed.npz"),
    (KeyboardInterrupt(), ExitCode.INTERRUPTED, "cpva-mbs: interrupted"),
])
def test_each_error_has_its_code_and_one_line(monkeypatch, run_cli, error, code, line):
    def fail(args):
        raise error

    monkeypatch.setattr(simulate_cli, "run", fail)
    got, out, err = run_cli("simulate", PM1)
    assert got == code and type(got) is int
    assert one_error_line(err) == line and out == ""


def test_the_command_returns_the_subcommand_s_code_as_an_int(monkeypatch, run_cli):
    monkeypatch.setattr(simulate_cli, "run", lambda args: ExitCode.SIMULATION_FAILED)
    got, out, err = run_cli("simulate", PM1)
    assert got == 3 and type(got) is int and out == err == ""
