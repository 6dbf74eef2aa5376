"""Imports flow one way: the layer and Exudyn contracts in pyproject.toml ([tool.importlinter])
hold. import-linter (a test dependency) builds the package's import graph, including imports
inside functions, and checks every contract; a violation names the importing module, the
imported one and the line."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

RUN = "import sys; from importlinter.cli import lint_imports; sys.exit(lint_imports(no_cache=True))"


def test_import_contracts_are_kept():
    proc = subprocess.run([sys.executable, "-c", RUN], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert "2 kept, 0 broken" in proc.stdout  # both contracts were read and checked


def test_a_violation_is_caught(tmp_path):
    """The check can fail: a copy of the package whose results package imports the CLI breaks
    the layers contract."""
    import shutil

    shutil.copytree(ROOT / "cpva_mbs", tmp_path / "cpva_mbs", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    results = tmp_path / "cpva_mbs" / "run" / "results" / "result.py"
    results.write_text(results.read_text() + "\n\ndef _bad():\n    from cpva_mbs.cli import main  # noqa\n")
    proc = subprocess.run([sys.executable, "-c", RUN], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"})
    assert proc.returncode != 0
    assert "cpva_mbs.run is not allowed to import cpva_mbs.cli" in proc.stdout
