"""The Python API examples of the README and of docs/api.md run as written (only file paths and
the plot backend adapted), so the documentation cannot drift from the code."""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

ROOT = Path(__file__).resolve().parents[2]


def _python_block(name: str, heading: str) -> str:
    text = (ROOT / name).read_text()
    return text.split(heading + "\n", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]


def _run(block: str) -> dict:
    namespace: dict = {}
    exec(compile(block, "example", "exec"), namespace)
    return namespace


def test_readme_api_block_runs(monkeypatch, tmp_path):
    """The README builds the model in code, saves it, then loads it from its file: all are
    the same model and give the same %Att. Run in a scratch folder (the block writes a file);
    the shipped model's path made absolute."""
    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    block = _python_block("README.md", "### Python API").replace('"models/', f'"{ROOT}/models/')
    namespace = _run(block)
    model, same = namespace["model"], namespace["same"]
    assert namespace["cm"].load_model(tmp_path / "my_model.toml") == model  # save_model round-trips
    assert (same.rotor, same.excitation, same.absorbers) == (model.rotor, model.excitation, model.absorbers)
    assert namespace["att"].percent > 90.0
    same_att = namespace["cm"].attenuation(namespace["cm"].simulate(same), namespace["cm"].simulate_baseline(same))
    assert same_att.percent == pytest.approx(namespace["att"].percent, abs=1e-9)
    assert f"{same_att.percent:.2f}" == "94.70"  # the value the README prints after the block


def test_api_doc_block_runs(tmp_path, monkeypatch):
    matplotlib.use("Agg")
    block = _python_block("docs/api.md", "# Python API")
    block = block.replace('"run.npz"', repr(str(tmp_path / "run.npz")))
    block = block.replace('"results/sweep"', repr(str(tmp_path / "sweep")))
    monkeypatch.chdir(ROOT)
    namespace = _run(block)
    assert namespace["att"].percent > 90.0
    assert os.path.exists(tmp_path / "run.npz")
    assert namespace["done"].failed == [] and (tmp_path / "sweep" / "report.html").exists()


def test_api_doc_operating_range_block_runs(tmp_path, monkeypatch):
    matplotlib.use("Agg")
    block = _python_block("docs/api.md", "## Operating range").replace('"results/map"', repr(str(tmp_path / "map")))
    monkeypatch.chdir(ROOT)
    namespace = _run(block)
    assert namespace["events"] == []  # the CS rollers stay inside their slots (docs/results.md)
    omap = namespace["omap"]
    # at full load CONV-CS reaches its slot end at 700 rpm, not at 3000 rpm (docs/results.md table)
    assert list(omap.saturation_speed("CONV-CS")) == [700.0]
    assert namespace["half"].excitation.amplitudes_at(1500.0)[0] < namespace["engine"].excitation.amplitudes_at(1500.0)[0]


def test_api_doc_contact_events_block_runs(monkeypatch):
    """The slip scenario's hand-over and back, the slide of roller B (about 0.6 ms) and the
    paper law's restitution at 0.2 m/s on 0.36 kg (docs/results.md, contact.impact)."""
    matplotlib.use("Agg")
    block = _python_block("docs/api.md", "## Contact events")
    monkeypatch.chdir(ROOT)
    namespace = _run(block)
    assert [(h["from"], h["to"]) for h in namespace["run"].meta["handovers"]] == [("rolling", "events"),
                                                                                ("events", "rolling")]
    assert 3e-4 < namespace["sliding"] < 1e-3
    assert [(h["from"], h["to"]) for h in namespace["reference"].meta["handovers"]][0] == ("rolling", "penalty")
