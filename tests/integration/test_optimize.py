"""Design search on the circular bifilar roller pendulum: short runs on a 2 speed x 1 load grid,
a budget of 10 designs (tuning order and roller radius)."""
from __future__ import annotations

from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.workflows.studies.optimize import design_objective, optimize_design
from cpva_mbs.modelfile.paths import replace_paths
from cpva_mbs.workflows.studies import optimize as opt

pytestmark = pytest.mark.exudyn

MODEL = "models/robust_design/rp_circle_order1.toml"
PM_MODEL = "models/cirelli_morphologies/pm_order1.toml"
BOUNDS = {"absorbers.0.tuning_order": (0.95, 1.15), "absorbers.0.roller_radius": (0.003, 0.008)}
SPEEDS = [700.0, 1400.0]
# 4 x the paper's torque (as study_map_tautochrone.toml) so that the low-speed swing nears the slot end
RUN = {"excitation.ramp_time": 0.5, "excitation.amplitudes": [22.792]}


def test_search_improves_keeps_bounds_and_is_deterministic():
    model = cm.load_model(MODEL)
    res = optimize_design(model, BOUNDS, SPEEDS, [1.0], end_time=2.0, overrides=RUN, max_evaluations=10,
                          cache=False)
    assert 2 <= len(res.history) <= 10, len(res.history)
    assert res.objective >= res.start_objective, res.summary()
    for e in res.history:
        for path, (lo, hi) in BOUNDS.items():
            assert lo <= e.values[path] <= hi, (path, e.values[path])
        assert len(e.points) == 2
    # the start design's own objective, recomputed from its points' %Att and swing
    assert res.start.objective == design_objective(res.start.points, swing_margin=0.9)[0]
    # a fresh run of the best design gives the same objective (the runs are deterministic)
    fresh_model = replace_paths(cm.load_model(MODEL), {**RUN, "simulation.end_time": 2.0,
                                                       "analysis.steady_from": 1.0, **res.best_values})
    points = [opt._evaluate_point(fresh_model, s, 1.0, False) for s in SPEEDS]
    fresh, _ = design_objective(points, swing_margin=0.9)
    assert fresh == pytest.approx(res.objective, abs=1e-9), (fresh, res.objective)


def test_cli_optimize_writes_the_search_and_refuses_bad_bounds(tmp_path, capsys):
    """The command runs the same search as optimize_design (its JSON's best equals the
    function's best for the same arguments) and refuses reversed bounds without a traceback."""
    import json

    from cpva_mbs.cli import main
    from cpva_mbs.cli.exit_codes import ExitCode
    from cpva_mbs.workflows.studies.optimize import optimize_design

    model_file = Path(__file__).resolve().parents[2] / "models" / "robust_design" / "rp_circle_order1.toml"
    args = ["optimize", str(model_file), "--vary", "absorbers.0.tuning_order=0.95:1.15", "--speeds", "700:1400:2",
            "--end-time", "2", "--set", "excitation.ramp_time=0.5", "--budget", "4", "--out", str(tmp_path)]
    code = main(args)
    written = json.loads((tmp_path / "optimization.json").read_text())
    direct = optimize_design(cm.load_model(model_file), {"absorbers.0.tuning_order": (0.95, 1.15)}, [700.0, 1400.0],
                             end_time=2.0, overrides={"excitation.ramp_time": 0.5}, max_evaluations=4)
    assert written["best"]["objective"] == pytest.approx(direct.objective, abs=1e-9)
    assert code == (ExitCode.OK if direct.best.feasible else ExitCode.SIMULATION_FAILED)
    assert (tmp_path / "optimization.png").read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()
    assert main(["optimize", str(model_file), "--vary", "absorbers.0.tuning_order=1.2:1.0", "--speeds", "700:1400:2"]) \
        == ExitCode.BAD_INPUT
    err = capsys.readouterr().err
    assert "--vary" in err and "Traceback" not in err


def _zero_tolerance(target: float):
    """Two production units with no deviation: each is the design with its pendula split
    (every pendulum simulated on its own), so its %Att is the design's own %Att at that point."""
    from cpva_mbs.workflows.studies.monte_carlo import MonteCarloSpec, Tolerance

    return MonteCarloSpec("(test)", 2, 7, (Tolerance("mass", "normal", 0.0, 0.0, None, True),), target)


def test_yield_constraint_is_met_by_the_best_design_and_penalises_the_rest():
    """The paper's point-mass pair (fast runs), started overtuned (length 30 mm: order 1.099),
    must reach a target %Att 5 points above the start's own, so the start's yield is 0 and it is
    infeasible; the search must find a feasible design (yield 1). The independent reference of
    each yield: with zero tolerances a unit is the design with its 2 pendula simulated
    separately, so it reaches the target exactly when the grid run of the design (one pendulum
    standing for both) does, up to the split model's difference from the representative one
    (pendula in unison: < 1e-3 points, far below the 0.05-point margin kept from the target)."""
    model = cm.load_model(PM_MODEL)
    bounds = {"absorbers.0.length": (0.025, 0.04)}
    kwargs = dict(end_time=2.0, overrides={"excitation.ramp_time": 0.5, "absorbers.0.length": 0.03}, cache=False)
    start = optimize_design(model, bounds, [875.0], [1.0], max_evaluations=1, **kwargs).start
    target = start.worst_percent + 5.0
    res = optimize_design(model, bounds, [875.0], [1.0], max_evaluations=12, tolerances=_zero_tolerance(target),
                          min_yield=1.0, **kwargs)
    assert res.start.yield_fraction == 0.0 and not res.start.feasible, res.summary()
    assert res.start.objective == pytest.approx(res.start.worst_percent - opt.DEFAULT_YIELD_PENALTY, abs=1e-9), \
        "an infeasible yield costs yield_penalty per unit of yield missing"
    assert res.best.feasible and res.best.yield_fraction == 1.0, res.summary()
    assert res.objective > res.start_objective and res.best.worst_percent >= target, res.summary()
    for e in res.history:
        assert e.yield_point == (875.0, 1.0), e.yield_point
        if abs(e.worst_percent - target) > 0.05:  # away from the target: the split model agrees
            assert e.yield_fraction == float(e.worst_percent >= target), (e.values, e.worst_percent, target)
        for unit in e.samples:
            assert unit.percent == pytest.approx(e.worst_percent, abs=1e-3), \
                "a zero-tolerance unit is the design itself (pendula in unison)"
        assert e.feasible == (e.yield_fraction >= 1.0), (e.values, e.yield_fraction, e.feasible)


def test_cli_yield_options_are_checked(tmp_path, capsys):
    from cpva_mbs.cli import main
    from cpva_mbs.cli.exit_codes import ExitCode

    model_file = Path(__file__).resolve().parents[2] / "models" / "robust_design" / "rp_circle_order1.toml"
    study = Path(__file__).resolve().parents[2] / "models" / "robust_design" / "study_mc_cs_conv_order1.toml"
    base = ["optimize", str(model_file), "--vary", "absorbers.0.tuning_order=0.95:1.15", "--speeds", "700:700:1",
            "--out", str(tmp_path)]
    for extra, field in ((["--min-yield", "0.9"], "--tolerances"), (["--tolerances", str(study)], "--min-yield"),
                         (["--tolerances", str(study), "--min-yield", "1.5"], "--min-yield"),
                         (["--tolerances", str(study), "--min-yield", "0.9", "--yield-at", "700"], "--yield-at")):
        capsys.readouterr()
        assert main(base + extra) == ExitCode.BAD_INPUT, extra
        err = capsys.readouterr().err
        assert field in err and "Traceback" not in err, (extra, err)


def test_a_gain_below_the_measured_noise_is_flagged(tmp_path, capsys):
    """Bounds 0.5 um wide on the point masses' length give a gain of a few 1e-3 points; a 1-s
    window right after the ramp moves the objective by ~1e-2 when halved. The command flags
    the gain as within noise in its text and JSON, and the noise equals the objective's changes
    recomputed here from runs of the best design with the window and the step halved."""
    import json

    from cpva_mbs.cli import main
    from cpva_mbs.run.stepping import default_step

    model_file = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies" / "pm_order1.toml"
    args = ["optimize", str(model_file), "--vary", "absorbers.0.length=0.0345:0.0345005", "--speeds", "875:875:1",
            "--end-time", "2", "--set", "excitation.ramp_time=0.5", "--set", "absorbers.0.length=0.0345",
            "--budget", "4", "--out", str(tmp_path)]
    main(args)
    out = capsys.readouterr().out
    written = json.loads((tmp_path / "optimization.json").read_text())
    assert written["within_noise"] is True and "WITHIN NOISE" in out, out
    gain = written["best"]["objective"] - written["start"]["objective"]
    assert written["gain"] == pytest.approx(gain, abs=1e-12) and 0.0 <= gain < written["noise"]["noise"]
    best = replace_paths(cm.load_model(model_file), {"excitation.ramp_time": 0.5, "simulation.end_time": 2.0,
                                                     "analysis.steady_from": 1.0, **written["best"]["values"]})
    step = default_step(best)
    assert written["noise"]["step_s"] == step and written["noise"]["window_s"] == [1.0, 2.0]

    def objective(changes):
        return design_objective([opt._evaluate_point(replace_paths(best, changes), 875.0, 1.0, False)])[0]

    reference = objective({})
    assert written["noise"]["objective"] == pytest.approx(reference, abs=1e-9)
    changes = {"half_window": objective({"analysis.steady_from": 1.5}) - reference,
               "half_step": objective({"simulation.step": step / 2}) - reference}
    assert written["noise"]["changes"] == pytest.approx(changes, abs=1e-9)
    assert written["noise"]["noise"] == pytest.approx(max(abs(v) for v in changes.values()), abs=1e-9)


@pytest.mark.slow
def test_the_readme_optimize_command_gives_the_readme_numbers(tmp_path, capsys):
    """The optimiser line of the README's command tour, run as written, finds the README's
    path (lambda = 0.32) and worst %Att (68.00 %), and a gain above its noise (~11 s)."""
    import json
    import re
    import shlex

    from cpva_mbs.cli import main

    root = Path(__file__).resolve().parents[2]
    readme = (root / "README.md").read_text()
    (line,) = [ln.split("#", 1)[0] for ln in readme.splitlines() if ln.startswith("cpva-mbs optimize ")]
    words = shlex.split(line)
    words[2] = str(root / words[2])
    main(words[1:] + ["--out", str(tmp_path)])
    capsys.readouterr()
    written = json.loads((tmp_path / "optimization.json").read_text())
    summary = readme.split("*Path shape.*", 1)[1].split("\n  - ", 1)[0]
    lam = re.search(r"λ = (\d\.\d+)", summary).group(1)
    percent = re.search(r"gives (\d+\.\d+) %", summary).group(1)
    assert f"{written['best']['values']['absorbers.0.lambda']:.{len(lam) - 2}f}" == lam
    assert f"{written['best']['worst_percent']:.2f}" == percent
    assert written["within_noise"] is False and written["gain"] > 100 * written["noise"]["noise"]
