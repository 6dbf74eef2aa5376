"""The README's Python API example runs as written (only file paths and the plot backend
adapted), so the documentation cannot drift from the code."""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib

ROOT = Path(__file__).resolve().parents[2]


def test_readme_api_block_runs(tmp_path, monkeypatch):
    matplotlib.use("Agg")
    text = (ROOT / "README.md").read_text()
    block = text.split("## Python API", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    block = block.replace('"run.npz"', repr(str(tmp_path / "run.npz")))
    block = block.replace('"results/sweep"', repr(str(tmp_path / "sweep")))
    monkeypatch.chdir(ROOT)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    assert namespace["att"].percent > 90.0
    assert os.path.exists(tmp_path / "run.npz")
    assert namespace["done"].failed == [] and (tmp_path / "sweep" / "report.html").exists()
