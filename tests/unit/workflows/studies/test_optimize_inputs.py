"""``optimize`` input checks shared with ``study``: field paths (syntax, entries beyond a list,
missing fields, a missing ``[drive]``), grid axes, workers, the yield flags, the seed, the run
window and size, deeply nested TOML; the cached grid runs' checks; an interrupt keeps the
designs evaluated so far. Nothing here simulates: the grid-point run is replaced by a stand-in
that fails the test if a refused input ever reaches it (or by a closed form)."""
from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.cli import main
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model.drive import Drive
from cpva_mbs.modelfile.paths import read_path, split_path
from cpva_mbs.model.reader import read_toml
from cpva_mbs.workflows.studies import load_study
from cpva_mbs.workflows.studies import optimize as opt
from cpva_mbs.workflows.studies.optimize import OptimizationInterrupted, PointEvaluation, optimize_design
from cpva_mbs.workflows.studies.spec import check_grid_axis
from tests.conftest import MODELS

PM = MODELS / "cirelli_morphologies" / "pm_order1.toml"  # one point-mass group, order [1.0], no [drive]
RP = MODELS / "robust_design" / "rp_circle_order1.toml"
DEEP = 1000


@pytest.mark.parametrize("path, parts", [
    ("absorbers.0.mass", ["absorbers", 0, "mass"]),
    ("absorbers[0].mass", ["absorbers", 0, "mass"]),
    ("rotor.inertias[6]", ["rotor", "inertias", 6]),
    ("a[0][12].b", ["a", 0, 12, "b"]),
])
def test_field_paths_split_into_names_and_entry_numbers(path, parts):
    assert split_path(path) == parts


@pytest.mark.parametrize("path, reason", [
    ("absorbers[0.mass", "'[' at character 10 needs an entry number and a closing ']'"),
    ("absorbers[x].mass", "'[' at character 10 needs an entry number"),
    ("absorbers[].mass", "'[' at character 10 needs an entry number"),
    ("absorbers]0.mass", "']' at character 10 without its '['"),
    ("absorbers[0]mass", "unexpected 'm' at character 13"),
    ("[0].mass", "'[' before any name"),
    ("absorbers..mass", "empty component"),
    ("absorbers.0.", "empty component"),
])
def test_bad_field_path_syntax_is_refused(path, reason):
    """A path with bad syntax (e.g. ``absorbers[0.mass``, not read as ``absorbers.0.mass``) is refused
    naming the path and what is wrong."""
    with pytest.raises(ModelError) as info:
        split_path(path)
    assert reason in str(info.value) and repr(path) in str(info.value)


def test_read_path_names_what_the_model_has():
    model = cm.load_model(PM)
    for path, said in (("absorbers.3.length", "no entry 3: absorbers has 1 entry (entry 0)"),
                       ("absorbers[99].mass", "no entry 99: absorbers has 1 entry (entry 0)"),
                       ("excitation.orders.5", "no entry 5: excitation.orders has 1 entry (entry 0)"),
                       ("absorbers.0.mass.1", "absorbers[0].mass is not a list"),
                       ("rotors.inertia", "no such table in the model (it has: absorbers, analysis, drive"),
                       ("run_up.end_rpm", "the model has no [run_up]")):
        with pytest.raises(ModelError) as info:
            read_path(model, path)
        assert said in info.value.reason and info.value.field == path, (path, str(info.value))
    with pytest.raises(ModelError) as info:
        read_path(model, "absorbers.0.masss")
    assert "no field 'masss' in absorbers[0]" in str(info.value)
    assert all(name in str(info.value) for name in ("count", "length", "mass", "pivot_radius"))
    assert read_path(model, "absorbers[0].mass") == model.absorbers[0].mass == 1.435
    assert read_path(model, "excitation.orders.0") == 1.0


def test_a_missing_drive_reads_as_study_set_writes_it():
    """``study --set drive.drag=X`` on a model without [drive] sets X on the default [drive];
    ``optimize --vary drive.drag`` starts from that default (it said "no field")."""
    model = cm.load_model(PM)
    assert model.drive is None
    assert read_path(model, "drive.drag") == Drive().drag == 0.0
    assert read_path(model, "drive.mean_torque") == Drive().mean_torque
    assert cm.replace_path(model, "drive.drag", 0.25).drive == Drive(drag=0.25)


def _refuse_runs(monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("a refused input reached a grid run")
    monkeypatch.setattr(opt, "_evaluate_point", never)


def _deep_toml(tmp_path: Path) -> Path:
    path = tmp_path / "deep.toml"
    path.write_text(PM.read_text().replace("[meta]", "[meta]\nnote = " + "[" * DEEP + "]" * DEEP, 1))
    return path


CASES = [  # extra argv, the texts the one-line message holds
    (["--vary", "absorbers.3.length=0.01:0.02"], ["--vary", "absorbers.3.length", "absorbers has 1 entry", str(PM)]),
    (["--vary", "absorbers[99].mass=0.1:0.2"], ["--vary", "absorbers[99].mass", "no entry 99", str(PM)]),
    (["--vary", "excitation.orders.5=1:2"], ["--vary", "excitation.orders.5", "excitation.orders has 1 entry"]),
    (["--vary", "absorbers[0.mass=0.1:0.2"], ["--vary", "bad field path 'absorbers[0.mass'"]),
    (["--vary", "absorbers.0.nosuch=0:1"], ["--vary", "no field 'nosuch' in absorbers[0]", "pivot_radius"]),
    (["--vary", "absorbers.0=0:1"], ["--vary", "expected a number at 'absorbers.0'", "got a PointMassGroup"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--vary", "absorbers[0].length=0.02:0.05"],
     ["--vary", "'absorbers[0].length' is given twice"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--loads", "1,1"], ["--loads", "expected distinct values", "1 more"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--speeds", "875:875:3"], ["--speeds", "A < B for N > 1"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--workers", "100000"], ["--workers", "at most 256", "100000"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--workers", "0"], ["--workers", "at least 1"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--yield-at", "875,1"], ["--yield-at needs --tolerances"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--method", "de", "--seed", "-1"], ["--seed", "got -1"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--end-time", "1e9"],
     [str(PM), "the start design at 875 rpm, load 1", "1e+09 s simulated", "limit"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--end-time", "4"],
     [str(PM), "analysis.steady_from", "starts inside the excitation ramp", "--allow-ramp-window",
      "--end-time 4 sets simulation.end_time = 4 s"]),
    (["--vary", "absorbers.0.length=0.03:0.04", "--set", "meta.title=" + "[" * DEEP + "]" * DEEP],
     ["--set", "meta.title", "nested too deeply"]),
]


@pytest.mark.parametrize("extra, said", CASES, ids=[" ".join(c[0])[-40:] for c in CASES])
def test_cli_refuses_bad_input_in_one_line_before_anything_runs(tmp_path, capsys, monkeypatch, extra, said):
    _refuse_runs(monkeypatch)
    out = tmp_path / "out"
    code = main(["optimize", str(PM), "--speeds", "875:875:1", "--out", str(out), *extra])
    err = capsys.readouterr().err
    assert code == ExitCode.BAD_INPUT, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    for text in said:
        assert text in err, (text, err)
    assert not (out / "optimization.json").exists()


def test_a_deeply_nested_toml_is_refused_naming_the_file(tmp_path, capsys, monkeypatch):
    """A TOML file nested too deeply for tomllib (its RecursionError) is refused in one line naming
    the file, without a traceback."""
    deep = _deep_toml(tmp_path)
    with pytest.raises(ModelError, match="nested too deeply") as info:
        read_toml(deep)
    assert info.value.source == str(deep)
    _refuse_runs(monkeypatch)
    assert main(["optimize", str(deep), "--vary", "absorbers.0.length=0.03:0.04", "--speeds", "875:875:1"]) \
        == ExitCode.BAD_INPUT
    err = capsys.readouterr().err
    assert str(deep) in err and "nested too deeply" in err and len(err.strip().splitlines()) == 1
    study = tmp_path / "study.toml"  # a study's model file is read on its own path
    study.write_text(f'[study]\nname = "s"\n[[cases]]\nmodel = "{deep}"\n')
    with pytest.raises(ModelError, match="nested too deeply") as info:
        load_study(study)
    assert str(deep) in str(info.value)


def test_maps_and_optimize_refuse_a_repeated_grid_value_alike(tmp_path, capsys, monkeypatch):
    with pytest.raises(ModelError) as info:
        check_grid_axis([1.0, 0.5, 1.0], field="--loads")
    reason = info.value.reason
    assert reason == "expected distinct values, got 1 more than once in [1, 0.5, 1]"
    assert check_grid_axis([900.0, 700.0], field="x", unit="rpm") == (700.0, 900.0)
    study = tmp_path / "map.toml"
    study.write_text(textwrap.dedent(f"""
        [study]
        name = "m"
        [[cases]]
        model = "{PM}"
        [map]
        speed_rpm = [875.0]
        load = [1.0, 0.5, 1.0]
    """))
    with pytest.raises(ModelError) as info:
        load_study(study)
    assert info.value.field == "map.load" and info.value.reason == reason
    _refuse_runs(monkeypatch)
    assert main(["optimize", str(PM), "--vary", "absorbers.0.length=0.03:0.04", "--speeds", "875:875:1",
                 "--loads", "1,0.5,1"]) == ExitCode.BAD_INPUT
    assert capsys.readouterr().err.strip() == f"cpva-mbs: error: --loads: {reason}"


def _closed_form(calls: list, stop_at: int | None = None):
    """%Att = 90 - 4000 (n - 1.04)^2 - 0.001 rpm for tuning order n; a KeyboardInterrupt (as
    Ctrl-C raises it) at grid run number ``stop_at``."""
    def fake(design, speed_rpm, load, cache, *args, **kwargs):
        calls.append(design.absorbers[0].tuning_order)
        if stop_at is not None and len(calls) >= stop_at:
            raise KeyboardInterrupt
        n = design.absorbers[0].tuning_order
        return PointEvaluation(speed_rpm, load, 90.0 - 4000.0 * (n - 1.04) ** 2 - 0.001 * speed_rpm, 0.0, 0.03)
    return fake


def test_workers_are_checked_and_capped_as_a_study_does(monkeypatch):
    calls: list = []
    monkeypatch.setattr(opt, "_evaluate_point", _closed_form(calls))
    model = cm.load_model(RP)
    bounds = {"absorbers.0.tuning_order": (0.95, 1.1)}
    with pytest.raises(ModelError, match="at most 256 workers") as info:
        optimize_design(model, bounds, [875.0], workers=257, max_evaluations=1, measure_noise=False)
    assert info.value.field == "workers"
    lines: list[str] = []
    res = optimize_design(model, bounds, [875.0], workers=200, max_evaluations=2, measure_noise=False,
                          log=lines.append)
    # one grid run per design: one process, the one running the search (the stand-in ran here)
    assert lines == ["--workers 200: using 1 (at most one per CPU and per simulation to run)"]
    assert len(calls) == len(res.history) == 2


def test_an_interrupt_keeps_the_designs_evaluated_so_far(tmp_path, capsys, monkeypatch):
    """Ctrl-C during the second design (grid run 3 of a 2-speed grid): the API raises
    OptimizationInterrupted with the first design, the command writes it marked partial and
    exits 130."""
    model = cm.load_model(RP)
    bounds = {"absorbers.0.tuning_order": (0.95, 1.1)}
    calls: list = []
    monkeypatch.setattr(opt, "_evaluate_point", _closed_form(calls, stop_at=3))
    with pytest.raises(OptimizationInterrupted) as info:
        optimize_design(model, bounds, [700.0, 1400.0], max_evaluations=10, measure_noise=False, cache=False)
    partial = info.value.result
    assert len(partial.history) == 1 and partial.best is partial.start
    n = model.absorbers[0].tuning_order
    assert partial.start.objective == pytest.approx(90.0 - 4000.0 * (n - 1.04) ** 2 - 1.4, abs=1e-9)
    assert isinstance(info.value, KeyboardInterrupt)

    calls.clear()
    out = tmp_path / "out"
    code = main(["optimize", str(RP), "--vary", "absorbers.0.tuning_order=0.95:1.1", "--speeds", "700:1400:2",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == ExitCode.INTERRUPTED and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("cpva-mbs: interrupted: 1 design evaluation(s) written to")
    written = json.loads((out / "optimization.json").read_text())
    assert written["partial"] is True and len(written["history"]) == 1
    assert written["best"]["objective"] == pytest.approx(partial.start.objective, abs=1e-9)
    assert (out / "optimization.png").read_bytes()[:4] == b"\x89PNG"


def test_a_cached_grid_run_is_reused_only_when_it_passes_a_fresh_runs_checks(tmp_path):
    path = tmp_path / "k.point.json"
    point = PointEvaluation(875.0, 1.0, 91.5, 0.012, 0.03)
    opt._store_point(path, point)
    back = opt._load_point(path, 875.0, 1.0)
    assert back == PointEvaluation(875.0, 1.0, 91.5, 0.012, 0.03, cached=True)
    saturated = PointEvaluation(875.0, 1.0, math.nan, math.nan, 0.03, "saturated", "slot end at 3.1 s")
    opt._store_point(path, saturated)
    back = opt._load_point(path, 875.0, 1.0)
    assert back.status == "saturated" and math.isnan(back.percent) and back.error == "slot end at 3.1 s"
    good = json.loads(json.dumps({"status": "complete", "percent": 91.5, "swing": 0.012, "swing_limit": 0.03,
                                  "error": None}))
    for damage in ({"percent": None}, {"swing": None}, {"status": "invalid"}, {"status": "done"},
                   {"swing_limit": -1.0}, {"percent": "91.5x"}):
        path.write_text(json.dumps({**good, **damage}))
        assert opt._load_point(path, 875.0, 1.0) is None, damage
    path.write_text(json.dumps(good)[:-5])  # truncated
    assert opt._load_point(path, 875.0, 1.0) is None
    path.unlink()
    assert opt._load_point(path, 875.0, 1.0) is None


def test_no_feasible_design_says_why_naming_the_model(tmp_path, capsys, monkeypatch):
    """When every run saturates, the command names the model file and the best design's reason
    (not a bare "infeasible", "nan -> nan")."""
    def saturated(design, speed_rpm, load, cache, *args, **kwargs):
        return PointEvaluation(speed_rpm, load, math.nan, math.nan, 0.03, "saturated",
                               "absorbers[0]: the roller reached its slot end at 1.25 s")
    monkeypatch.setattr(opt, "_evaluate_point", saturated)
    code = main(["optimize", str(RP), "--vary", "absorbers.0.tuning_order=0.95:1.1", "--speeds", "700:1400:2",
                 "--budget", "2", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == ExitCode.SIMULATION_FAILED
    assert err[-1] == (f"cpva-mbs: {RP}: no feasible design among the 2 evaluated; the best one: saturated at "
                       "700 rpm, load 1: absorbers[0]: the roller reached its slot end at 1.25 s")


def test_optimize_design_refuses_an_oversized_grid_before_anything_runs(monkeypatch):
    """From Python as from the command line: a grid of more than MAX_GRID_POINTS speeds x loads
    is refused naming the arguments and the limit; lifting the limits lets it through to the
    next check (here the worker count, checked after the grid), so the refusal is the limit's."""
    from cpva_mbs.run import guards
    from cpva_mbs.core.errors import LimitError

    model = cm.load_model(MODELS / "cirelli_morphologies" / "pm_order1.toml")
    speeds = [700.0 + i for i in range(guards.MAX_GRID_POINTS // 2 + 1)]
    with pytest.raises(LimitError) as err:
        optimize_design(model, {"absorbers.0.length": (0.03, 0.04)}, speeds, loads=(0.5, 1.0))
    assert err.value.field == "speeds_rpm x loads" and f"{guards.MAX_GRID_POINTS:,}" in str(err.value)
    monkeypatch.setenv(guards.NO_LIMITS_ENV, "1")
    with pytest.raises(ModelError, match="workers") as err:
        optimize_design(model, {"absorbers.0.length": (0.03, 0.04)}, speeds, loads=(0.5, 1.0), workers=100000)
    assert not isinstance(err.value, LimitError)
