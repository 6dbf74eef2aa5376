"""``cpva-mbs optimize`` without ``--out`` writes to ``results/<model>_optimize``, and to
``results/<model>`` when the model file's name already ends in ``_optimize``
(:func:`cpva_mbs.cli.common.default_out_dir`, as run-up, start-up and linear do). Nothing is
simulated: the run window is refused before the start design, after the folder is made."""
from __future__ import annotations

import pytest

from cpva_mbs.cli import main
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.workflows.studies import optimize as opt
from tests.conftest import MODELS

PM = MODELS / "cirelli_morphologies" / "pm_order1.toml"


@pytest.mark.parametrize("stem, folder", [("pm", "pm_optimize"), ("pm_optimize", "pm_optimize"),
                                          ("optimize", "optimize_optimize")])
def test_the_default_folder_carries_the_suffix_once(tmp_path, capsys, monkeypatch, stem, folder):
    def never(*args, **kwargs):
        raise AssertionError("a refused input reached a grid run")

    monkeypatch.setattr(opt, "_evaluate_point", never)
    monkeypatch.chdir(tmp_path)
    model = tmp_path / f"{stem}.toml"
    model.write_text(PM.read_text())
    # --end-time 4 leaves the model a steady window inside its 5 s ramp: refused after the
    # output folder is made and before any run
    code = main(["optimize", str(model), "--vary", "absorbers.0.length=0.03:0.04", "--speeds", "875:875:1",
                 "--end-time", "4"])
    err = capsys.readouterr().err
    assert code == ExitCode.BAD_INPUT and "starts inside the excitation ramp" in err, err
    assert [p.name for p in (tmp_path / "results").iterdir()] == [folder]
