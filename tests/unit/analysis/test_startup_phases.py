"""A start-up model file's phase bounds (``[analysis] phases``): read and validated with one
clear error naming the file and field, used by default, and checked against the run's end
before anything is simulated. (That the default run then prints the README's Table 2 is
checked on the simulated baseline in tests/integration/test_startup.py.)"""
from __future__ import annotations

import time
from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.cli import main as cli_main
from cpva_mbs.core.errors import ModelError

FOLDER = Path(__file__).resolve().parents[3] / "models"
MODEL = FOLDER / "zeng_dmf_startup" / "startup_baseline.toml"
LINE = "phases = [0.4, 3.0]"


def test_the_papers_model_files_carry_the_papers_phases():
    # the start-up paper, section 4.1: A "about 0-0.4 s", B "0.4-3 s", C "after 3 s"
    for name in ("startup_baseline.toml", "startup_cpva.toml"):
        assert cm.load_model(FOLDER / "zeng_dmf_startup" / name).analysis.phases == (0.4, 3.0)


@pytest.mark.parametrize("value, words", [
    ("[3.0, 0.4]", "0 < A_END < C_START"),
    ("[0.4, 6.0]", "simulation.end_time = 5 s"),
    ("[0.4]", "[A_END, C_START]"),
    ("0.4", "[A_END, C_START]"),
    ('["0.4", 3.0]', "number"),
    ("[-0.1, 3.0]", "> 0"),
])
def test_bad_phases_name_file_and_field(tmp_path, value, words):
    text = MODEL.read_text()
    assert LINE in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(LINE, f"phases = {value}"))
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert info.value.field == "analysis.phases" and str(path) in str(info.value)
    assert words in str(info.value)


def test_phases_belong_to_a_driveline(tmp_path):
    path = tmp_path / "rigid.toml"
    path.write_text((FOLDER / "cirelli_morphologies" / "pm_order1.toml").read_text().replace(
        "[analysis]\n", "[analysis]\nphases = [0.4, 3.0]\n"))
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert info.value.field == "analysis.phases" and "driveline" in str(info.value)


def test_a_run_that_ends_before_phase_c_is_refused_before_simulating(capsys):
    start = time.perf_counter()
    assert cli_main(["startup", str(MODEL), "--end-time", "2", "--no-plots", "--quiet"]) == 2
    assert time.perf_counter() - start < 3.0  # a 2 s start-up takes longer than this to simulate
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "analysis.phases" in err and "3 s" in err and "--phases" in err


@pytest.mark.exudyn  # simulates with Exudyn
def test_detect_overrides_the_model_files_phases():
    """``phases="detect"`` ignores the file's bounds (which would not fit this 0.3 s run) and
    detects them: in 0.3 s the starter is still engaged, which detection reports."""
    from cpva_mbs.workflows.startup import simulate_startup

    with pytest.raises(ModelError, match="analysis.phases"):
        simulate_startup(cm.load_model(MODEL), end_time=0.3, progress=False)
    with pytest.raises(ValueError, match="starter never disengaged"):
        simulate_startup(cm.load_model(MODEL), end_time=0.3, phases="detect", progress=False)
