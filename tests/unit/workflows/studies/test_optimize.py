"""Pure parts of the design search: the penalty logic, variable scaling and the budget (the
simulations are replaced by a closed-form stand-in, so no Exudyn is needed)."""
from __future__ import annotations

import math

import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.workflows.studies import optimize as opt
from cpva_mbs.workflows.studies.optimize import (INFEASIBLE_SCORE, PointEvaluation, Variable, design_objective,
                                       optimize_design, point_score)

MODEL = "models/robust_design/rp_circle_order1.toml"


def _pt(percent: float, swing: float = 0.0, limit: float | None = 0.03, status: str = "complete") -> PointEvaluation:
    return PointEvaluation(875.0, 1.0, percent, swing, limit, status)


def test_feasible_points_give_worst_percent():
    points = [_pt(80.0, 0.01), _pt(55.0, 0.02), _pt(91.0, 0.0)]
    value, feasible = design_objective(points, swing_margin=0.9)
    assert value == 55.0 and feasible, (value, feasible)


def test_swing_above_margin_is_penalised_linearly():
    # swing ratio 0.0285 / 0.03 = 0.95: 0.05 above a 0.9 margin costs 0.05 x penalty
    p = _pt(70.0, 0.0285)
    score, ok = point_score(p, swing_margin=0.9, swing_penalty=200.0)
    assert not ok
    assert score == pytest.approx(70.0 - 200.0 * (0.95 - 0.9), abs=1e-9)
    # exactly at the margin is still feasible and unpenalised
    score_at, ok_at = point_score(_pt(70.0, 0.027), swing_margin=0.9, swing_penalty=200.0)
    assert ok_at and score_at == 70.0, (score_at, ok_at)


def test_saturated_failed_or_invalid_point_dominates_the_worst_case():
    for status in ("saturated", "failed", "invalid"):
        value, feasible = design_objective([_pt(95.0, 0.01), _pt(float("nan"), float("nan"), status=status)])
        assert value == INFEASIBLE_SCORE and not feasible, (status, value)
    # a huge penalty never goes below the infeasible floor (a saturated design is the worst kind)
    score, _ = point_score(_pt(10.0, 3.0), swing_margin=0.9)
    assert score == INFEASIBLE_SCORE


def test_unbounded_swing_has_no_penalty():
    value, feasible = design_objective([_pt(40.0, 5.0, limit=None)])
    assert value == 40.0 and feasible


def test_variable_scaling_round_trip_and_clipping():
    v = Variable("absorbers.0.tuning_order", 0.9, 1.2)
    for x in (0.9, 1.0, 1.2, 1.05):
        assert v.from_unit(v.to_unit(x)) == pytest.approx(x, abs=1e-12), x
    assert v.to_unit(1.05) == pytest.approx((1.05 - 0.9) / 0.3, abs=1e-12)
    assert v.to_unit(2.0) == 1.0 and v.to_unit(0.0) == 0.0
    assert v.from_unit(-0.5) == 0.9 and v.from_unit(1.7) == 1.2


@pytest.mark.parametrize("low, high", [(1.0, 1.0), (1.2, 0.9), (float("nan"), 1.0)])
def test_bad_bounds_refused(low, high):
    with pytest.raises(ModelError, match="absorbers.0.mass"):
        Variable("absorbers.0.mass", low, high)


def _stand_in(monkeypatch, calls: list):
    """Replace the grid-point run by %Att = 90 - 4000 (n - 1.04)^2 - 1e5 (r - 0.004)^2 (peak at
    n = 1.04, r = 4 mm), with a swing that reaches the margin for n < 0.98."""
    def fake(design, speed_rpm, load, cache):
        g = design.absorbers[0]
        calls.append((g.tuning_order, g.roller_radius))
        n, r = g.tuning_order, g.roller_radius
        percent = 90.0 - 4000.0 * (n - 1.04) ** 2 - 1e5 * (r - 0.004) ** 2 - 0.001 * speed_rpm
        swing = 0.03 * (0.9 + max(0.0, 0.98 - n))
        return PointEvaluation(speed_rpm, load, percent, swing, 0.03)
    monkeypatch.setattr(opt, "_evaluate_point", fake)


@pytest.mark.parametrize("method", ["Nelder-Mead", "Powell", "differential_evolution"])
def test_search_respects_bounds_and_budget_and_improves(monkeypatch, method):
    calls: list = []
    _stand_in(monkeypatch, calls)
    model = cm.load_model(MODEL)
    bounds = {"absorbers.0.tuning_order": (0.95, 1.1), "absorbers.0.roller_radius": (0.003, 0.008)}
    res = optimize_design(model, bounds, [700.0, 1400.0], [1.0], method=method, max_evaluations=25, seed=1)
    # the budget is a hard cap on distinct designs (a method that overruns it fails here)
    assert 1 <= len(res.history) <= 25, f"{len(res.history)} designs evaluated with a budget of 25"
    # each distinct design runs each grid point once; the best design runs them twice more
    # (window halved, step halved) for the objective's noise
    assert len(calls) == 2 * len(res.history) + 2 * 2, "each distinct design runs each grid point once"
    for e in res.history:
        for path, (lo, hi) in bounds.items():
            assert lo <= e.values[path] <= hi, (path, e.values[path])
    assert res.start.values == {"absorbers.0.tuning_order": 1.0, "absorbers.0.roller_radius": 0.005}
    # closed form of the stand-in at the start (worst point is 1400 rpm)
    assert res.start_objective == pytest.approx(90.0 - 4000.0 * 0.04 ** 2 - 1e5 * 0.001 ** 2 - 1.4, abs=1e-9)
    assert res.objective >= res.start_objective
    assert res.objective == max(res.objectives())
    # the stand-in's optimum (88.6 % at n = 1.04, r = 4 mm) is within 2 % after 25 evaluations
    assert res.objective > 88.6 - 2.0, res.summary()


def test_budget_of_one_returns_the_start(monkeypatch):
    _stand_in(monkeypatch, [])
    res = optimize_design(cm.load_model(MODEL), {"absorbers.0.tuning_order": (0.95, 1.1)}, [875.0],
                          max_evaluations=1)
    assert len(res.history) == 1 and res.best is res.start
    assert res.message, "the stop reason is reported"


def test_bad_inputs_refused(monkeypatch):
    _stand_in(monkeypatch, [])
    model = cm.load_model(MODEL)
    with pytest.raises(ModelError, match="method"):
        optimize_design(model, {"absorbers.0.tuning_order": (0.95, 1.1)}, [875.0], method="BFGS")
    with pytest.raises(ModelError, match="swing_margin"):
        optimize_design(model, {"absorbers.0.tuning_order": (0.95, 1.1)}, [875.0], swing_margin=1.5)
    with pytest.raises(ModelError, match="absorbers.0.lam"):  # no such field: the file's name is lambda
        optimize_design(model, {"absorbers.0.lam": (0.0, 0.5)}, [875.0])


def test_plot_draws_every_evaluation(monkeypatch):
    _stand_in(monkeypatch, [])
    res = optimize_design(cm.load_model(MODEL), {"absorbers.0.tuning_order": (0.9, 1.1)}, [875.0],
                          max_evaluations=6)
    fig = res.plot()
    ax = fig.axes[0]
    drawn = sum(len(line.get_xdata()) for line in ax.lines if line.get_gid() in ("evaluations", "infeasible"))
    assert drawn == len(res.history)
    best = [line for line in ax.lines if line.get_gid() == "best-so-far"][0]
    assert math.isclose(best.get_ydata()[-1], res.objective)


def test_the_path_shape_is_a_search_variable():
    """A roller_path's lambda starts from its named shape's value (0 for the circle) and is set
    in place of the shape (cpva_mbs.modelfile.paths ALTERNATIVES)."""
    from pathlib import Path

    import cpva_mbs as cm
    from cpva_mbs.workflows.studies.optimize import _read_path

    circle = cm.load_model(Path(__file__).resolve().parents[4] / "models" / "robust_design" / "rp_circle_order1.toml")
    assert _read_path(circle, "absorbers.0.lambda") == 0.0
    moved = cm.replace_path(circle, "absorbers.0.lambda", 0.35)
    assert _read_path(moved, "absorbers.0.lambda") == 0.35 and moved.absorbers[0].shape is None


def _noisy_stand_in(monkeypatch):
    """%Att = 90 - 4000 (n - 1.04)^2 + 0.01 (steady_from - 5 s) / s + 50 (step - 2 ms) / s: an
    objective that moves with the window and the step by known amounts."""
    def fake(design, speed_rpm, load, cache):
        n = design.absorbers[0].tuning_order
        percent = (90.0 - 4000.0 * (n - 1.04) ** 2 + 0.01 * (design.steady_from() - 5.0)
                   + 50.0 * (design.simulation.step - 0.002))
        return PointEvaluation(speed_rpm, load, percent, 0.0, 0.03)
    monkeypatch.setattr(opt, "_evaluate_point", fake)


def test_the_objective_noise_and_a_gain_within_it(monkeypatch):
    _noisy_stand_in(monkeypatch)
    kwargs = dict(end_time=10.0, steady_from=5.0, overrides={"simulation.step": 0.002}, max_evaluations=12)
    # window 5-10 s halved: from 7.5 s, +0.025; step 2 ms halved: 50 x -0.001 = -0.05
    wide = optimize_design(cm.load_model(MODEL), {"absorbers.0.tuning_order": (0.95, 1.1)}, [875.0], **kwargs)
    noise = wide.noise
    assert noise.step_s == 0.002 and noise.window_s == (5.0, 10.0)
    assert noise.objective == pytest.approx(wide.best.objective, abs=1e-12)
    assert noise.changes == pytest.approx({"half_window": 0.025, "half_step": -0.05}, abs=1e-9)
    assert noise.noise == pytest.approx(0.05, abs=1e-9)
    # start n = 1 (%Att 83.6) to near 1.04 (90): a gain far above the noise
    assert wide.gain > 1.0 and wide.within_noise is False, wide.summary()
    assert "WITHIN NOISE" not in wide.summary() and "x the noise" in wide.summary()
    # bounds 1e-4 wide around the peak: the gain is at most 4000 x 1e-4^2 = 4e-5, below 0.05
    narrow = optimize_design(cm.load_model(MODEL), {"absorbers.0.tuning_order": (1.0399, 1.0401)}, [875.0], **kwargs)
    assert 0.0 <= narrow.gain <= 4e-5 and narrow.within_noise is True, narrow.summary()
    assert "WITHIN NOISE" in narrow.summary()
    assert "WITHIN NOISE" in narrow.plot().axes[0].get_title() and "WITHIN" not in wide.plot().axes[0].get_title()
    assert narrow.noise.to_dict()["noise"] == pytest.approx(0.05, abs=1e-9)
    # not measured on request: no flag
    off = optimize_design(cm.load_model(MODEL), {"absorbers.0.tuning_order": (1.0399, 1.0401)}, [875.0],
                          measure_noise=False, **kwargs)
    assert off.noise is None and off.within_noise is None and "noise" not in off.summary()


def test_a_noise_variant_that_cannot_run_is_named(monkeypatch):
    _noisy_stand_in(monkeypatch)
    # a 1-s window at 875 rpm holds 14 periods; halving it still runs, so refuse the halved step
    # through the stand-in: a point that fails is left out and named
    real = opt._evaluate_point

    def failing_half_step(design, speed_rpm, load, cache):
        if design.simulation.step < 0.002:
            return PointEvaluation(speed_rpm, load, math.nan, math.nan, 0.03, "failed", "diverged")
        return real(design, speed_rpm, load, cache)
    monkeypatch.setattr(opt, "_evaluate_point", failing_half_step)
    res = optimize_design(cm.load_model(MODEL), {"absorbers.0.tuning_order": (0.95, 1.1)}, [875.0], end_time=10.0,
                          steady_from=5.0, overrides={"simulation.step": 0.002}, max_evaluations=3)
    assert res.noise.half_step is None and res.noise.changes == pytest.approx({"half_window": 0.025}, abs=1e-9)
    assert any("half step" in note and "diverged" in note for note in res.noise.notes), res.noise.notes
