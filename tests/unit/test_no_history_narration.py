"""Code, tests and docs state what is: no issue numbers, no tracker references and no
"what it was before" in any shipped text file (the package, tests, benchmarks, examples,
model files, docs, README)."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCANNED = ("cpva_mbs", "tests", "benchmarks", "examples", "models", "docs")
SUFFIXES = {".py", ".md", ".toml", ".txt", ".cfg", ".cff", ".j2", ".html"}

NARRATION = re.compile(
    r"\bissues?\s*#?\s*\d+"                      # "issue 12", "issue #3"
    r"|\bthe issue'?s?\b"                        # "the criterion"
    r"|\([\w -]+ issue\)"                        # "(DMF issue)"
    r"|\bissue:"                                 # "Targets (issue: ...)"
    r"|since the first release|older files|before compaction|earlier versions"
    r"|before (?:the |these |three |two )?changes?\b|\bused to (?:be|give|take|run)\b"
    r"|\bformerly\b|\bpreviously\b|\bno longer\s+(?:uses|does|solves|computes|needs|gives)\b",
    re.IGNORECASE)


def _files():
    yield ROOT / "README.md"
    for top in SCANNED:
        for path in sorted((ROOT / top).rglob("*")):
            if path.is_file() and path.suffix in SUFFIXES and "__pycache__" not in path.parts:
                yield path


def test_no_history_narration_in_shipped_text():
    me = Path(__file__).resolve()
    hits = []
    for path in _files():
        if path.resolve() == me:
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if NARRATION.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()[:100]}")
    assert not hits, "history narration (say what is, not what was):\n" + "\n".join(hits)


def test_the_pattern_catches_narration():
    """The scan's pattern matches the kinds of narration it exists for, and not plain physics."""
    for text in ("see issue 12", "the issue's criterion", "Target (DMF issue): 2 s", "older files stay",
                 "Earlier versions of the models", "took 400 s before three changes", "it previously gave"):
        assert NARRATION.search(text), text
    for text in ("the approach is no longer increasing", "a torque issued by the engine", "the tissue",
                 "before the first strike"):
        assert not NARRATION.search(text), text
