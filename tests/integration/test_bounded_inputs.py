"""Inputs refused before anything runs, and stops that still leave their files.

* size limits (:mod:`cpva_mbs.run.guards`): Monte-Carlo samples, map and sweep cases, optimisation
  grids and yield units, text fields; a run-up's step checked at its end speed. Each is one
  line with exit code 2 naming the file, the field or flag and the limit, lifted by
  ``--no-limits`` (or ``CPVA_MBS_NO_LIMITS=1``);
* roller paths the solver's series fit cannot resolve (a cycloid, lambda near 1 with a long
  travel, a huge rho0) refused at validation with the range the fit allows, and every
  documented shape at that range resolved;
* a run-up that stops inside the excitation ramp writes its events and partial result;
  windows no run-up could fill are refused naming ``--revolutions`` or ``excitation.ramp_time``;
* empty ``--out`` and ``--cache`` refused; long case names give short, distinct file names;
* a study's case file holding NaN is repaired and listed; a cached result another checkout
  wrote is named with where it came from.
"""
from __future__ import annotations

import copy
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.run import guards
from cpva_mbs.core.errors import LimitError, ModelError, SimulationError
from tests.integration.test_cli_guards import strict_json

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "models"
PM1 = MODELS / "cirelli_morphologies" / "pm_order1.toml"
CS1 = MODELS / "cirelli_morphologies" / "cs_conv_order1.toml"
MC = MODELS / "robust_design" / "study_mc_cs_conv_order1.toml"
MAP = MODELS / "operating_range" / "study_map_order1.toml"
PM_RUN_UP = MODELS / "operating_range" / "pm_order1_run_up.toml"
CS_RUN_UP = MODELS / "operating_range" / "cs_conv_order1_run_up.toml"
RP = MODELS / "robust_design" / "rp_tautochrone_order1.toml"


def run_cli(*args, cwd=None, env_extra=None, timeout=120):
    env = {k: v for k, v in os.environ.items() if k != guards.NO_LIMITS_ENV}
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "cpva_mbs", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env=env)


def one_error_line(proc) -> str:
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip() and not line.startswith("usage:")
             and not line.startswith(" ")]
    assert len(lines) == 1, proc.stderr
    return lines[0]




def edited(source: Path, tmp_path: Path, changes, name="m.toml") -> Path:
    """``source`` with each ``(old, new)`` replaced once and its relative model paths made
    absolute (the copy lives in ``tmp_path``)."""
    text = source.read_text()
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new, 1)
    text = re.sub(r'model = "(\.\./[^"]+)"', lambda m: f'model = "{(source.parent / m.group(1)).resolve()}"', text)
    path = tmp_path / name
    path.write_text(text)
    return path


# -- size limits: refused in one line, exit 2, before anything runs ----------------------------
def test_monte_carlo_samples_refused_naming_the_field_and_the_limit(tmp_path):
    study = edited(MC, tmp_path, [("samples = 200", "samples = 1000000000")], "mc.toml")
    out = tmp_path / "out"
    proc = run_cli("study", study, "--out", out)
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert f"{study}: monte_carlo.samples: 1,000,000,000 Monte-Carlo samples" in line
    assert f"limit of {guards.MAX_CASES:,}" in line and "--no-limits" in line
    assert not out.exists()


def test_a_map_of_200000_speeds_is_refused_before_its_cases_are_built(tmp_path):
    speeds = ", ".join(f"{5000.0 + 0.01 * k:.2f}" for k in range(200_000))  # above the file's 700-3000 rpm
    study = edited(MAP, tmp_path, [("speed_rpm = [700.0", f"speed_rpm = [{speeds}, 700.0")], "map.toml")
    proc = run_cli("study", study, "--out", tmp_path / "out")
    assert proc.returncode == 2
    line = one_error_line(proc)
    # 5 designs x (200,000 + the file's 12) speeds x 4 loads
    cases = 5 * (200_000 + 12) * 4
    assert f"{study}: map.speed_rpm: {cases:,} map cases (5 designs x 200,012 speeds x 4 loads)" in line
    assert f"limit of {guards.MAX_CASES:,}" in line


def test_sweep_grid_refused_by_its_product(tmp_path):
    text = (f'[study]\nname = "s"\n[sweep]\nmodel = "{PM1}"\n[sweep.fields]\n'
            f'"absorbers.0.mass" = [{", ".join(str(1.0 + k * 1e-3) for k in range(200))}]\n'
            f'"rotor.speed_rpm" = [{", ".join(str(800.0 + k) for k in range(51))}]\n')
    study = tmp_path / "sweep.toml"
    study.write_text(text)
    proc = run_cli("study", study, "--out", tmp_path / "out")
    assert proc.returncode == 2
    assert f"sweep.fields: 10,200 sweep cases (200 x 51 values) exceed the limit of {guards.MAX_CASES:,}" in \
        one_error_line(proc)


@pytest.mark.parametrize("args, words", [
    (("--speeds", "700:900:1000000000"), f"--speeds: 1,000,000,000 speeds (every design runs each) exceed the "
                                         f"limit of {guards.MAX_GRID_POINTS:,}"),
    (("--speeds", "700:900:101", "--loads", ",".join(str(0.1 * k) for k in range(1, 11))),
     "--speeds x --loads: 1,010 grid points (101 speeds x 10 loads"),
    (("--speeds", "875:875:1", "--tolerances", MC, "--min-yield", "0.9", "--yield-samples", "1000000000"),
     f"--yield-samples: 1,000,000,000 Monte-Carlo samples (each a run) exceed the limit of {guards.MAX_CASES:,}"),
    (("--speeds", "875:875:1", "--tolerances", MC, "--min-yield", "0.9", "--yield-samples", "200000"),
     "--yield-samples: 200,000 Monte-Carlo samples"),
])
def test_optimize_grid_and_yield_units_refused_before_the_start_design(tmp_path, args, words):
    out = tmp_path / "out"
    proc = run_cli("optimize", CS1, "--vary", "absorbers.0.roller_radius=0.004:0.006", "--budget", "1",
                   "--out", out, *args)
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert words in line and "--no-limits" in line
    assert not out.exists()


def test_yield_units_times_pendula_refused():
    """8 pendula x 200,000 units: 1.6e6 deviations per field, above MAX_DRAWS (and 200,000 units
    above MAX_CASES); 9,000 units of 200 pendula are 1.8e6 deviations."""
    with pytest.raises(LimitError, match=r"1,800,000 deviations per field \(9,000 samples x 200 pendula\)"):
        guards.check_monte_carlo(9_000, 200, field="--yield-samples")
    guards.check_monte_carlo(9_000, 200, field="--yield-samples", limits=False)
    guards.check_monte_carlo(guards.MAX_CASES, guards.MAX_DRAWS // guards.MAX_CASES, field="x")  # at the limits


def test_the_limits_are_lifted_by_the_environment(monkeypatch):
    """The study loader checks its cases against the limit; CPVA_MBS_NO_LIMITS=1 (what
    --no-limits sets for the command and its workers) lifts it. A limit of 100 refuses the
    shipped map's 240 cases."""
    from cpva_mbs.workflows.studies import spec

    monkeypatch.setattr(spec, "MAX_CASES", 100)
    monkeypatch.delenv(guards.NO_LIMITS_ENV, raising=False)
    with pytest.raises(LimitError, match=r"map.speed_rpm: 240 map cases \(5 designs x 12 speeds x 4 loads\) "
                                         r"exceed the limit of 100"):
        spec.load_study(MAP)
    monkeypatch.setenv(guards.NO_LIMITS_ENV, "1")
    assert len(spec.load_study(MAP).cases) == 240


def test_a_long_title_is_refused_by_the_text_limit(tmp_path, monkeypatch):
    model = edited(PM_RUN_UP, tmp_path, [('title = "PM-CPVA, order 1: run-up 600-1200 rpm"',
                                          'title = "' + "x" * 1_000_000 + '"')])
    proc = run_cli("run-up", model, "--out", tmp_path / "out", "--quiet")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert f"{model}: meta.title: a text of 1,000,000 characters exceeds the limit of {guards.MAX_TEXT_CHARS:,}" in line
    monkeypatch.setenv(guards.NO_LIMITS_ENV, "1")
    assert len(cm.load_model(model).meta.title) == 1_000_000
    monkeypatch.delenv(guards.NO_LIMITS_ENV)
    text = "y" * (guards.MAX_TEXT_CHARS + 1)
    with pytest.raises(LimitError, match="cases.name"):
        guards.check_text(text, "cases.name")
    assert guards.check_text(text[:-1], "cases.name") == text[:-1]


@pytest.mark.parametrize("end_rpm, step, words", [
    # 30000 rpm: order 1 has a period of 2 ms, 4 steps of 0.5 ms
    ("30000.0", True, "simulation.step: step 0.0005 s gives only 4 steps per period of the swing order 1 of "
                      "absorbers[0] at 3e+04 rpm (run_up.end_rpm)"),
    # 1e9 rpm, the default step: 24 steps per 60 ns period = 2.5 ns, over 28 s
    ("1e9", False, f"run_up.end_rpm: {28.0 / 2.5e-9:.3g} integration steps"),
])
def test_run_up_step_is_checked_at_its_end_speed(tmp_path, end_rpm, step, words):
    changes = [("end_rpm = 1200.0", f"end_rpm = {end_rpm}")]
    if not step:
        changes.append(("step = 0.0005 ", "# "))
    model = edited(PM_RUN_UP, tmp_path, changes)
    out = tmp_path / "out"
    proc = run_cli("run-up", model, "--out", out, "--quiet", "--no-baseline")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert f"{model}: {words}" in line and "--no-limits" in line
    assert not any(out.iterdir())


def test_run_up_windows_no_run_could_fill_are_refused(tmp_path):
    """The PM run-up from the end of its 2 s ramp to 28 s: 1 s of hold at 600 rpm (10
    revolutions) and the 25 s ramp 600 -> 1200 rpm (900 rpm on average: 375)."""
    proc = run_cli("run-up", PM_RUN_UP, "--out", tmp_path / "a", "--revolutions", "1000", "--quiet")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert "--revolutions: the analysis from the end of the excitation ramp (excitation.ramp_time = 2 s)" in line
    assert "covers 385 rotor revolutions" in line and "less than one window of 1000 revolutions" in line
    late = edited(PM_RUN_UP, tmp_path, [("ramp_time = 2.0 ", "ramp_time = 27.7 ")])
    proc = run_cli("run-up", late, "--out", tmp_path / "b", "--quiet")
    assert proc.returncode == 2
    # 0.3 s at the end of the ramp (1196.4-1200 rpm): 5.98 revolutions
    assert f"{late}: excitation.ramp_time:" in one_error_line(proc) and "covers 5.98 rotor revolutions" in proc.stderr
    proc = run_cli("run-up", PM_RUN_UP, "--out", tmp_path / "c", "--revolutions", "0.01", "--quiet")
    assert proc.returncode == 2
    # 64 samples per revolution (16 x order 1, at least 64): 4 / 64 revolutions at least
    assert "--revolutions: a window of 0.01 revolutions holds 0.64 angle samples" in one_error_line(proc)
    assert ">= 0.0625" in proc.stderr


# -- paths and names -------------------------------------------------------------------------
@pytest.mark.parametrize("command, flag", [("simulate", "--out"), ("simulate", "--cache"), ("study", "--out"),
                                           ("study", "--cache"), ("run-up", "--out"), ("optimize", "--out")])
def test_empty_out_and_cache_are_refused(tmp_path, command, flag):
    target = {"study": MC, "run-up": PM_RUN_UP}.get(command, PM1)
    extra = ("--vary", "absorbers.0.length=0.03:0.04", "--speeds", "875:875:1") if command == "optimize" else ()
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    proc = run_cli(command, target, flag, "", *extra, cwd=cwd)
    assert proc.returncode == 2
    assert f"argument {flag}: expected a path, got ''" in one_error_line(proc)
    assert not any(cwd.iterdir())


def test_slug_shortens_long_names_to_distinct_stems():
    from cpva_mbs.workflows.studies.spec import MAX_STEM_CHARS, slug

    assert slug("pm__rpm=875, load=0.25") == "pm__rpm_875_load_0.25"  # short names unchanged
    a, b = "p" * 300, "p" * 299 + "q"
    assert len(slug(a)) == MAX_STEM_CHARS == len(slug(b)) and slug(a) != slug(b)
    assert slug(a) == slug(a) and slug(a).startswith("p" * (MAX_STEM_CHARS - 17))
    assert re.fullmatch(r"p+-[0-9a-f]{16}", slug(a))


# -- roller paths the fit cannot resolve ------------------------------------------------------
def _rp(tmp_path, changes, name="rp.toml") -> Path:
    return edited(RP, tmp_path, [("end_time = 40.0", "end_time = 1.0"), ("steady_from = 20.0", "steady_from = 0.5"),
                                 ("ramp_time = 5.0 ", "ramp_time = 0.2 "), *changes], name)


@pytest.mark.parametrize("changes, words, bound", [
    ([('shape = "tautochrone"', 'shape = "cycloid"')], "shape = 'cycloid' (lambda = 1) with max_travel = 0.03 m "
                                                         "reaches 0.825 of the way", 0.7 * 0.04 / (1.0 * 1.1)),
    ([('shape = "tautochrone"', "lambda = 0.95")], "lambda = 0.95 with max_travel = 0.03 m reaches 0.784 of the way",
     0.7 * 0.04 / (0.95 * 1.1)),
])
def test_paths_beyond_the_fit_are_refused_at_validation_with_the_travel_it_allows(tmp_path, changes, words, bound):
    """The fit covers the travel plus 10 %; it holds up to 0.7 of the way to the cusp at
    rho0 / lambda (rho0 = 40 mm)."""
    path = _rp(tmp_path, changes)
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert info.value.source == str(path) and info.value.field == "absorbers[0].max_travel"
    assert words in info.value.reason and f"need max_travel <= {bound:.4g} m" in info.value.reason
    # the travel it names is accepted, and its solver-side fit resolves
    ok = cm.load_model(_rp(tmp_path, [*changes, ("max_travel = 0.03 ", f"max_travel = {bound:.4g} ")], "ok.toml"))
    ok.absorbers[0].rolling_inertia().eliminated()


@pytest.mark.parametrize("shape", ["circle", "cycloid", "epicycloid", "tautochrone"])
def test_every_documented_shape_resolves_within_the_stated_range(tmp_path, shape):
    """At 0.7 of the way to the cusp (the whole quarter circle's 0.9 for a circle, lambda = 0)
    every shape's solver fit resolves (what failed in simulate)."""
    from cpva_mbs.design.slots.denman import DENMAN_SHAPES
    from cpva_mbs.components.morphologies.roller_path import FIT_SAFE_REACH

    assert shape in DENMAN_SHAPES
    model = cm.load_model(_rp(tmp_path, [('shape = "tautochrone"', f'shape = "{shape}"'),
                                         ("max_travel = 0.03 ", "max_travel = 0.01 ")]))  # its lambda and rho0
    group = model.absorbers[0]
    lam = group.lambda_value
    travel = (FIT_SAFE_REACH * group.rho0 / lam if lam > 0 else 0.9 * 0.5 * math.pi * group.rho0) / 1.1
    edited_model = cm.load_model(_rp(tmp_path, [('shape = "tautochrone"', f'shape = "{shape}"'),
                                                ("max_travel = 0.03 ", f"max_travel = {travel * 0.999:.6g} ")],
                                     "e.toml"))
    fit = edited_model.absorbers[0].rolling_inertia().eliminated()
    assert fit.max_error < 1e-10


def test_a_path_the_fit_resolves_beyond_the_safe_share_is_accepted(tmp_path):
    """lambda = 0.9 over 0.03 m: 0.7425 of the way to the cusp, beyond 0.7, where the fit still
    holds: tried at validation, accepted (the refusal follows the fit, not the share alone)."""
    model = cm.load_model(_rp(tmp_path, [('shape = "tautochrone"', "lambda = 0.9")]))
    assert model.absorbers[0].lambda_value * 0.033 / 0.04 == pytest.approx(0.7425)
    assert "rolling" in model.absorbers[0]._cache  # fitted at validation, kept for the run


def test_a_huge_rho0_is_refused_naming_the_field(tmp_path):
    path = _rp(tmp_path, [("rho0 = 0.04 ", "rho0 = 1e6 ")])
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert info.value.field == "absorbers[0].rho0" and "below the 1e-06 the inertia fit resolves" in info.value.reason
    proc = run_cli("simulate", path, "--out", Path(path).parent / "out", "--no-cache")
    assert proc.returncode == 2 and f"{path}: absorbers[0].rho0: rho0 = 1e+06 m" in one_error_line(proc)


@pytest.mark.exudyn
def test_a_cycloid_at_the_stated_travel_simulates(tmp_path):
    bound = 0.7 * 0.04 / 1.1
    path = _rp(tmp_path, [('shape = "tautochrone"', 'shape = "cycloid"'), ("max_travel = 0.03 ",
                                                                           f"max_travel = {bound:.4g} ")])
    result = cm.simulate(cm.load_model(path), progress=False)
    assert result.meta["status"] == "complete" and np.isfinite(result.q).all()


# -- a run-up that stops inside the excitation ramp ------------------------------------------
@pytest.mark.exudyn
def test_a_run_up_stopped_inside_the_ramp_writes_its_events_and_partial_result(tmp_path):
    """Four times the CS run-up's torque swings the rollers to their slot ends at 0.96 s, inside
    the 2 s ramp and before the first analysis window: the stop is the event, the partial
    result is the run's up to there."""
    model = edited(CS_RUN_UP, tmp_path, [("amplitudes = [5.698]", "amplitudes = [22.792]")], "cs.toml")
    out = tmp_path / "out"
    proc = run_cli("run-up", model, "--out", out, "--quiet", "--no-baseline")
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr and "events.json, run_up_partial.npz" in proc.stderr
    with pytest.raises(SimulationError) as info:  # the reference: the same run directly
        cm.simulate(cm.load_model(model), full_history=True, progress=False)
    assert info.value.time < 2.0
    events = strict_json((out / "events.json").read_text())
    assert events["complete"] is False and events["analysed"] is False
    assert events["stopped"]["time_s"] == pytest.approx(info.value.time)
    (stop,) = events["events"]
    assert stop["kind"] == "slot_end" and stop["stopped_run"] and stop["group"] == "roller_slot[0]"
    assert stop["value"] == 0.3 and stop["time"] == pytest.approx(info.value.time)
    assert stop["speed_rpm"] == pytest.approx(700.0, abs=1.0)  # inside the 3 s hold at 700 rpm
    partial = cm.Result.load(out / "run_up_partial.npz")
    np.testing.assert_array_equal(partial.time, info.value.partial.time)
    np.testing.assert_array_equal(partial.q, info.value.partial.q)
    assert not (out / "run_up_orders.csv").exists() and not (out / "orders.png").exists()


@pytest.mark.exudyn
def test_a_run_up_stopped_before_its_first_window_runs_no_baseline(tmp_path, monkeypatch):
    """The same early stop without --no-baseline: nothing can be analysed, so the run without
    absorbers is not simulated (its cost would be a whole run-up), and the stop is written."""
    from cpva_mbs.cli import main

    model = edited(CS_RUN_UP, tmp_path, [("amplitudes = [5.698]", "amplitudes = [22.792]")], "cs.toml")
    calls = []
    monkeypatch.setattr(cm, "simulate_baseline", lambda *a, **k: calls.append(a) or pytest.fail("baseline ran"))
    out = tmp_path / "out"
    assert main(["run-up", str(model), "--out", str(out), "--quiet"]) == 3
    assert calls == [] and (out / "events.json").exists() and (out / "run_up_partial.npz").exists()


# -- the study cache -------------------------------------------------------------------------
def _quick_study(tmp_path) -> Path:
    text = (f'[study]\nname = "q"\n[study.overrides]\n"simulation.end_time" = 1.0\n"analysis.steady_from" = 0.5\n'
            f'"excitation.ramp_time" = 0.2\n[[cases]]\nmodel = "{PM1}"\nname = "{"p" * 300}"\nlabel = "PM"\n')
    path = tmp_path / "q.toml"
    path.write_text(text)
    return path


@pytest.mark.exudyn
def test_study_case_file_with_nan_is_repaired_and_a_foreign_cache_is_named(tmp_path):
    from cpva_mbs.run.results import Result

    from cpva_mbs.workflows.studies.spec import slug

    study, out, cache = _quick_study(tmp_path), tmp_path / "out", tmp_path / "cache"
    proc = run_cli("study", study, "--out", out, "--cache", cache, "--quiet")
    assert proc.returncode == 0, proc.stderr
    (case_file,) = (out / "cases").glob("*.json")
    first = strict_json(case_file.read_text())
    assert first["name"] == "p" * 300 and case_file.stem == slug("p" * 300)  # the name kept, a short file name
    assert len(case_file.stem) == 100 and (out / "cases" / f"{case_file.stem}_curves.npz").exists()
    case_file.write_text(re.sub(r'"attenuation_percent": [-0-9.e]+', '"attenuation_percent": NaN',
                                case_file.read_text(), count=1))
    proc = run_cli("study", study, "--out", out, "--cache", cache, "--quiet")
    assert proc.returncode == 0, proc.stderr
    report = (out / "report.md").read_text()
    assert "## Repaired files" in report and "not strict JSON: NaN" in report
    again = strict_json(case_file.read_text())
    assert again["attenuation_percent"] == first["attenuation_percent"]
    # the cache written by "another checkout": its results are reused and named with their origin
    for path in cache.glob("*.npz"):
        result = Result.load(path)
        assert result.meta["cache_origin"]["version"] == cm.__version__
        result.meta["cache_origin"]["package_dir"] = "/elsewhere/cpva_mbs"
        result.save(path)
    proc = run_cli("study", study, "--out", tmp_path / "fresh", "--cache", cache)
    assert proc.returncode == 0, proc.stderr
    assert f"cached in {cache} by cpva_mbs {cm.__version__} at " in proc.stderr
    assert "(from /elsewhere/cpva_mbs)" in proc.stderr
    (fresh,) = (tmp_path / "fresh" / "cases").glob("*.json")
    assert "(from /elsewhere/cpva_mbs)" in strict_json(fresh.read_text())["case_cache_origin"]


def test_case_file_checks_follow_what_a_written_file_passes(tmp_path):
    from cpva_mbs.workflows.studies.case_files import read_summary

    good = {"name": "a", "status": "complete", "case_key": "k", "attenuation_percent": 90.0, "window_s": [1, 2],
            "orderwise_percent": {"1": 90.0}, "speed_nominal_rpm": None}
    path = tmp_path / "a.json"

    def check(data, name="a"):
        path.write_text(json.dumps(data))
        return read_summary(path, name)

    assert check(good) == (good, None)
    path.write_text(json.dumps(good).replace("90.0,", "NaN,", 1))
    assert "not strict JSON: NaN" in read_summary(path, "a")[1]
    assert "names the case 'a', not 'b'" in check(good, "b")[1]
    assert "no case status and key" in check({**good, "status": "done"})[1]
    assert "attenuation_percent: expected a number or null" in check({**good, "attenuation_percent": "90"})[1]
    assert read_summary(tmp_path / "missing.json", "a") == (None, None)


def test_cache_origin_names_only_results_another_checkout_wrote(tmp_path):
    from cpva_mbs.run.cache import PACKAGE_DIR, origin_note

    own = {"cache_origin": {"package_dir": PACKAGE_DIR, "version": "0.1.0", "written": "2026-01-01T00:00:00+00:00"}}
    assert origin_note(own, tmp_path) is None
    other = copy.deepcopy(own)
    other["cache_origin"]["package_dir"] = "/x/cpva_mbs"
    assert origin_note(other, tmp_path) == (f"cached in {tmp_path} by cpva_mbs 0.1.0 at 2026-01-01T00:00:00+00:00 "
                                            "(from /x/cpva_mbs)")
    older = {"cpva_mbs_version": "0.1.0", "created": "2025-12-01T00:00:00+00:00"}  # a file written without the stamp
    assert origin_note(older, Path.home() / ".cache" / "cpva_mbs") == (
        "cached in ~/.cache/cpva_mbs by cpva_mbs 0.1.0 at 2025-12-01T00:00:00+00:00 (by a checkout that did not "
        "record itself)")
