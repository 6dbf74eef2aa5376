"""Every code block of the README and of docs/cli.md is exercised (the Python API blocks of
README.md and docs/api.md by test_readme_api.py): the quick start names a shipped model and
the test command CI runs, the model-file example loads and is the paper's order-1 point-mass
design, every command of the CLI tour names shipped files and flags the command accepts, and
every flag of the CLI synopsis (docs/cli.md) is one the command accepts. The README's results
summary must be the digits of docs/results.md, where the tests pin them."""
from __future__ import annotations

import re
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

import cpva_mbs as cm

ROOT = Path(__file__).resolve().parents[2]
TEXT = (ROOT / "README.md").read_text()
CLI_DOC = (ROOT / "docs" / "cli.md").read_text()
RESULTS = (ROOT / "docs" / "results.md").read_text()

# Fenced-block languages each file may hold, and the test that exercises them.
EXERCISED = {
    "README.md": {"bash": "quick start", "toml": "model file", "python": "test_readme_api",
                  "sh": "CLI tour", "": "layout map"},
    "docs/cli.md": {"": "synopsis"},
    "docs/model-files.md": {"toml": "test_model_files_doc_examples_load"},
}


def _section(text: str, heading: str) -> str:
    """The body of the Markdown section whose heading line is ``heading`` (up to the next heading
    of the same or a higher level)."""
    level = len(heading) - len(heading.lstrip("#"))
    body = text.split(heading + "\n", 1)[1]
    match = re.search(rf"^#{{1,{level}}} ", body, flags=re.M)
    return body[: match.start()] if match else body


def _blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", text, flags=re.S | re.M)


def test_every_code_block_is_one_these_tests_exercise():
    for name, allowed in EXERCISED.items():
        text = (ROOT / name).read_text()
        languages = re.findall(r"^```(\w*)\n.*?^```", text, flags=re.S | re.M)
        unknown = sorted(set(languages) - set(allowed))
        assert not unknown, f"{name}: code blocks no test exercises: {unknown}"
    assert len(_blocks(TEXT, "python")) == 1  # the one test_readme_api.py runs


def test_quick_start_runs_a_shipped_model_and_the_ci_test_command():
    (block,) = _blocks(_section(TEXT, "## Quick start (fresh machine, Python ≥ 3.11)"), "bash")
    assert _blocks(TEXT, "bash") == [block]
    lines = [line for line in block.splitlines() if line.strip()]
    assert len(lines) == 2  # exactly two commands for a fresh machine
    model = re.search(r"cpva-mbs simulate (\S+)", lines[0]).group(1)
    assert (ROOT / model).is_file()
    test_command = lines[1].split("&&")[-1].strip()
    assert test_command in (ROOT / ".ci" / "run").read_text()


def test_model_file_example_loads_as_the_paper_pm_design(tmp_path):
    (block,) = _blocks(TEXT, "toml")
    assert block in _section(TEXT, "### Model file")
    path = tmp_path / "example.toml"
    path.write_text(block)
    model = cm.load_model(path)
    (group,) = model.absorbers
    # tuning_order 1 with r' = 36.21 mm: rho = r'/n^2 = r' (docs/theory.md §2: the paper's order-1 PM row)
    assert group.design().linear_order == pytest.approx(1.0, abs=1e-12)
    assert group.design().equivalent_length == pytest.approx(0.03621, rel=1e-12)
    assert model.rotor.inertia == 0.06 and model.excitation.amplitudes == (5.698,)


@cache
def _help(command: str) -> str:
    return subprocess.run([sys.executable, "-m", "cpva_mbs", command, "--help"], capture_output=True,
                          text=True, timeout=120, cwd=ROOT).stdout


def _synopsis() -> dict[str, set[str]]:
    block = _blocks(_section(CLI_DOC, "## Synopsis"), "")[0]
    commands: dict[str, set[str]] = {}
    current = None
    for line in block.splitlines():
        match = re.match(r"cpva-mbs ([\w-]+)", line.strip())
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
    missing = sorted(f for f in flags if f not in _help(command))
    assert not missing, f"{command}: docs/cli.md flags not accepted: {missing}"


def _tour() -> list[str]:
    (block,) = _blocks(_section(TEXT, "### Command line"), "sh")
    return [line.split("#", 1)[0].strip() for line in block.splitlines() if line.strip()]


@pytest.mark.parametrize("line", _tour())
def test_cli_tour_commands_name_shipped_files_and_accepted_flags(line):
    words = line.split()
    assert words[0] == "cpva-mbs" and words[1] in _synopsis(), line
    assert (ROOT / words[2]).is_file(), line
    flags = [w for w in words[3:] if w.startswith("--")]
    missing = sorted(f for f in flags if f not in _help(words[1]))
    assert not missing, f"{line}: flags not accepted: {missing}"


def _table_rows(text: str) -> dict[str, list[str]]:
    rows = {}
    for line in text.splitlines():
        if line.startswith("|") and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            rows.setdefault(cells[0], cells[1:])
    return rows


def test_results_summary_is_the_15_case_table_of_docs_results():
    """The README's summary (%Att, paper) equals docs/results.md's 15-case table, whose digits
    tests/validation/test_paper_study.py pins (so the summary is covered by the same tests)."""
    summary = _table_rows(_section(TEXT, "## Results"))
    study = _table_rows(_section(RESULTS, "## The paper's 15 cases as one study"))
    columns = {"order 1": "order 1", "order 2": "order 2", "orders 1+2": "1+2"}
    header = summary.pop("%Att")
    assert sorted(summary) == ["CONV-CS", "CONV-T", "DIV-CS", "DIV-T", "PM"]
    for morphology, cells in summary.items():
        for column, cell in zip(header, cells):
            ours, paper = study[f"{morphology} {columns[column]}"][:2]
            expected = ours if paper.startswith("–") else f"{ours} ({paper})"
            assert cell == expected, (morphology, column)


def test_results_summary_lines_quote_docs_results():
    """Each number of the start-up and seed-paper lines is printed in docs/results.md (the
    sections its tests pin: test_startup, test_seed_linear)."""
    summary = _section(TEXT, "## Results")
    for heading, label in (("## DMF driveline start-up (start-up paper)", "**DMF start-up**"),
                           ("## DMF with CPVA, linear (seed paper)", "**DMF with CPVA, linear**")):
        line = summary.split(label, 1)[1].split("\n- ", 1)[0].split("\n\n", 1)[0]
        numbers = re.findall(r"\d+\.\d+|\d+(?=π)", line)
        assert numbers, label
        source = _section(RESULTS, heading)
        assert all(n in source for n in numbers), (label, [n for n in numbers if n not in source])
    # the robust-design bullets (several lines) quote the robust-design section
    block = summary.split("**Robust design**", 1)[1].split("\n\n", 1)[0]
    numbers = re.findall(r"\d+\.\d+", block)
    assert len(numbers) > 10, block
    source = _section(RESULTS, "## Beyond the papers: robust design")
    assert all(n in source for n in numbers), [n for n in numbers if n not in source]
    # the tuned DIV-CS order 2 value quoted under the table
    assert "95.11" in summary and "| CS divergent order 2 | −0.71 % | 43.40 | 0 | 95.11 |" in RESULTS


def test_layout_map_is_current():
    """Every package of cpva_mbs is in the README's layout map and every path it names exists."""
    (block,) = _blocks(_section(TEXT, "## Layout"), "")
    named = set(re.findall(r"^(cpva_mbs/\w+)/", block, flags=re.M))
    packages = {f"cpva_mbs/{p.parent.name}" for p in (ROOT / "cpva_mbs").glob("*/__init__.py")}
    assert packages - named == set(), "packages missing from the layout map"
    assert named - packages == set(), "the layout map names packages that do not exist"
    for top in re.findall(r"^([a-z]+)/", block, flags=re.M):
        assert (ROOT / top).is_dir(), top
    docs = block.split("\ndocs/", 1)[1]
    for name in re.findall(r"([\w-]+\.md)", docs):
        assert (ROOT / "docs" / name).is_file(), name


def test_model_files_doc_examples_load(tmp_path):
    """docs/model-files.md's model examples load, and its study example (a sweep of
    pm_order1.toml) loads next to that model."""
    blocks = _blocks((ROOT / "docs" / "model-files.md").read_text(), "toml")
    models = [b for b in blocks if "[rotor]" in b]
    studies = [b for b in blocks if "[study]" in b]
    assert len(models) + len(studies) == len(blocks) and models and studies
    for i, block in enumerate(models):
        (tmp_path / f"model_{i}.toml").write_text(block)
        assert cm.load_model(tmp_path / f"model_{i}.toml").absorbers
    (tmp_path / "pm_order1.toml").write_text((ROOT / "models/cirelli_morphologies/pm_order1.toml").read_text())
    for i, block in enumerate(studies):
        (tmp_path / f"study_{i}.toml").write_text(block)
        assert len(cm.load_study(tmp_path / f"study_{i}.toml").cases) > 1
