"""Every code block of the README is exercised (the Python API block by test_readme_api.py):
the quick start names a shipped model and the test command CI runs, the model-file example
loads and is the paper's order-1 point-mass design, and every flag of the CLI synopsis is one
the command accepts."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import cpva_mbs as cm

ROOT = Path(__file__).resolve().parents[2]
TEXT = (ROOT / "README.md").read_text()


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", TEXT, flags=re.S)


def test_quick_start_runs_a_shipped_model_and_the_ci_test_command():
    (block,) = _blocks("bash")
    lines = [line for line in block.splitlines() if line.strip()]
    assert len(lines) == 2  # exactly two commands for a fresh machine
    model = re.search(r"cpva-mbs simulate (\S+)", lines[0]).group(1)
    assert (ROOT / model).is_file()
    test_command = lines[1].split("&&")[-1].strip()
    assert test_command in (ROOT / ".ci" / "run").read_text()


def test_model_file_example_loads_as_the_paper_pm_design(tmp_path):
    (block,) = _blocks("toml")
    path = tmp_path / "example.toml"
    path.write_text(block)
    model = cm.load_model(path)
    (group,) = model.absorbers
    # tuning_order 1 with r' = 36.21 mm: rho = r'/n^2 = r' (docs/physics.md §2: the paper's order-1 PM row)
    assert group.design().linear_order == pytest.approx(1.0, abs=1e-12)
    assert group.design().equivalent_length == pytest.approx(0.03621, rel=1e-12)
    assert model.rotor.inertia == 0.06 and model.excitation.amplitudes == (5.698,)


def _synopsis() -> dict[str, set[str]]:
    block = TEXT.split("## Command line", 1)[1].split("```", 2)[1]
    commands: dict[str, set[str]] = {}
    current = None
    for line in block.splitlines():
        match = re.match(r"cpva-mbs (\w+)", line.strip())
        if match:
            current = match.group(1)
            commands[current] = set()
        if current:
            commands[current].update(re.findall(r"--[a-z][a-z-]*", line))
    return commands


@pytest.mark.parametrize("command", sorted(_synopsis()))
def test_every_synopsis_flag_exists(command):
    flags = _synopsis()[command]
    assert flags, command
    help_text = subprocess.run([sys.executable, "-m", "cpva_mbs", command, "--help"], capture_output=True,
                               text=True, timeout=120, cwd=ROOT).stdout
    missing = sorted(f for f in flags if f not in help_text)
    assert not missing, f"{command}: README flags not accepted: {missing}"
