"""Design search: the absorber design with the best worst-case attenuation over an operating range.

:func:`optimize_design` varies some model fields (e.g. ``absorbers.0.tuning_order``,
``absorbers.0.roller_radius``, ``absorbers.0.lam``) inside bounds and runs each candidate at
every point of a speed x load grid (the same fields an operating map sets:
``rotor.speed_rpm`` and ``excitation.load``). A design's objective is its worst %Att over the
grid (the paper's eq. 9, higher is better), penalised where it is not usable:

* a point whose run stops because the swing reached the absorber's end (slot end, four-bar
  range: a *saturated* point, as in an operating map), or that fails or is refused, scores
  :data:`INFEASIBLE_SCORE`;
* a point whose largest steady swing exceeds ``swing_margin`` x the group's swing limit
  scores its %Att minus ``swing_penalty`` per unit of swing ratio above the margin.

With ``tolerances`` (a :class:`~cpva_mbs.studies.monte_carlo.MonteCarloSpec`, e.g. a tolerance
study's ``[monte_carlo]``) and ``min_yield``, a design must also be robust: at its worst grid
point, ``tolerances.samples`` production units (every pendulum with its own deviations, drawn
from ``tolerances.seed``, the same draws for every design: common random numbers, so that the
yield changes with the design and not with the draws) are run, and the *yield* is the fraction
of them reaching ``tolerances.target_percent``. A design whose yield falls short of
``min_yield`` is infeasible and loses ``yield_penalty`` %Att per unit of yield missing.

The search runs in unit coordinates (each variable mapped linearly from ``[low, high]`` to
``[0, 1]``) with :func:`scipy.optimize.minimize` (Nelder-Mead or Powell, bounded) or
:func:`scipy.optimize.differential_evolution`, under a hard budget of design evaluations. The
start design (the model's own values, clipped into the bounds) is always evaluated first, so
the best design found is never worse than the start.

Layering: this module sits in :mod:`cpva_mbs.studies`, above :mod:`cpva_mbs.pipeline`.
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math
import os
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from cpva_mbs.errors import ModelError, SimulationError
from cpva_mbs.model.paths import replace_paths
from cpva_mbs.model.spec import Model
from cpva_mbs.pipeline import check_model, evaluate_case, preflight
from cpva_mbs.simulate import simulate, simulate_baseline
from cpva_mbs.studies.spec import MAP_LOAD_FIELD, MAP_SPEED_FIELD, SATURATING_CONDITIONS

__all__ = [
    "INFEASIBLE_SCORE",
    "METHODS",
    "DesignEvaluation",
    "OptimizationResult",
    "PointEvaluation",
    "Variable",
    "design_objective",
    "evaluate_design",
    "optimize_design",
]

INFEASIBLE_SCORE = -1000.0
"""Score (%Att) of a grid point that saturated, failed or was refused: far below any working
design (%Att = -1000 would be an 11-fold amplification), so the search leaves it."""

DEFAULT_YIELD_PENALTY = 100.0
"""%Att lost per unit of yield below ``min_yield``: each production unit in ten missing costs 10 %."""

DEFAULT_SWING_PENALTY = 1000.0
"""%Att lost per unit of swing ratio (swing / swing limit) above ``swing_margin``: 0.01 over
the margin costs 10 %, enough to dominate any attenuation gained by swinging further."""

METHODS = ("Nelder-Mead", "Powell", "differential_evolution")


class _BudgetExhausted(Exception):
    """Raised inside the objective once the evaluation budget is spent (stops scipy exactly)."""


@dataclass(frozen=True)
class Variable:
    """One varied model field and its bounds.

    Attributes
    ----------
    path : str
        Dotted model field (:func:`cpva_mbs.replace_path` syntax).
    low, high : float
        Bounds, in the field's own unit, ``low < high``.
    """

    path: str
    low: float
    high: float

    def __post_init__(self) -> None:
        for name in ("low", "high"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ModelError(f"expected a finite number for the {name} bound of {self.path!r}, got {v!r}",
                                 field=self.path)
        if not self.low < self.high:
            raise ModelError(f"expected low < high for {self.path!r}, got [{self.low!r}, {self.high!r}]",
                             field=self.path)

    def to_unit(self, value: float) -> float:
        """``value`` (field unit) -> unit coordinate, clipped into [0, 1]."""
        return float(np.clip((value - self.low) / (self.high - self.low), 0.0, 1.0))

    def from_unit(self, u: float) -> float:
        """Unit coordinate (clipped into [0, 1]) -> field value inside ``[low, high]``."""
        return float(self.low + float(np.clip(u, 0.0, 1.0)) * (self.high - self.low))


@dataclass(frozen=True)
class PointEvaluation:
    """One design at one grid point.

    Attributes
    ----------
    speed_rpm, load : float
        Grid point (rpm, fraction of full load).
    percent : float
        %Att (NaN when the run did not finish).
    swing : float
        Largest steady swing of any pendulum, in its swing coordinate (rad, or m of arc for
        roller paths); NaN when the run did not finish.
    swing_limit : float or None
        The smallest swing limit of the model's groups, same unit; None: unbounded.
    status : {"complete", "saturated", "failed", "invalid"}
    error : str or None
    """

    speed_rpm: float
    load: float
    percent: float
    swing: float
    swing_limit: float | None
    status: str = "complete"
    error: str | None = None

    @property
    def swing_ratio(self) -> float:
        """``swing / swing_limit`` (0 without a limit, NaN when the run did not finish)."""
        if self.swing_limit is None or not self.swing_limit > 0:
            return 0.0
        return self.swing / self.swing_limit


def point_score(point: PointEvaluation, *, swing_margin: float = 0.9,
                swing_penalty: float = DEFAULT_SWING_PENALTY) -> tuple[float, bool]:
    """Penalised %Att of one grid point and whether it is feasible (see the module doc)."""
    if point.status != "complete" or not math.isfinite(point.percent):
        return INFEASIBLE_SCORE, False
    ratio = point.swing_ratio
    if not math.isfinite(ratio):
        return INFEASIBLE_SCORE, False
    excess = ratio - swing_margin
    if excess > 0.0:
        return max(point.percent - swing_penalty * excess, INFEASIBLE_SCORE), False
    return point.percent, True


def design_objective(points: Sequence[PointEvaluation], *, swing_margin: float = 0.9,
                     swing_penalty: float = DEFAULT_SWING_PENALTY) -> tuple[float, bool]:
    """Worst penalised %Att over ``points`` (higher is better) and whether every point is feasible."""
    if not points:
        raise ValueError("design_objective: no grid points")
    scores = [point_score(p, swing_margin=swing_margin, swing_penalty=swing_penalty) for p in points]
    return min(s for s, _ in scores), all(ok for _, ok in scores)


@dataclass(frozen=True)
class DesignEvaluation:
    """One evaluated design: its field values, its grid points and its objective.

    ``yield_fraction`` (with a yield constraint): fraction of the Monte-Carlo units reaching
    the target %Att at ``yield_point`` (``(speed_rpm, load)``, the design's worst grid point);
    ``samples`` their evaluations. None without a constraint or when no grid point finished.
    """

    values: dict[str, float]
    points: tuple[PointEvaluation, ...]
    objective: float
    feasible: bool
    yield_fraction: float | None = None
    yield_point: tuple[float, float] | None = None
    samples: tuple[PointEvaluation, ...] = ()

    @property
    def worst_percent(self) -> float:
        """Unpenalised worst %Att over the points that finished (NaN if none did)."""
        finite = [p.percent for p in self.points if math.isfinite(p.percent)]
        return min(finite) if finite else float("nan")


@dataclass(frozen=True)
class OptimizationResult:
    """What :func:`optimize_design` found.

    Attributes
    ----------
    variables : tuple of Variable
    best : DesignEvaluation
        Highest objective of the history (the first such, the start design on a tie).
    start : DesignEvaluation
        The start design (the model's values clipped into the bounds); ``history[0]``.
    history : tuple of DesignEvaluation
        Every distinct design evaluated, in order.
    method : str
    swing_margin : float
    message : str
        The optimiser's stop reason (or that the budget was spent).
    min_yield : float or None
        The yield constraint (fraction of units reaching ``target_percent``), if any.
    target_percent : float or None
        %Att a Monte-Carlo unit must reach to count in the yield.
    """

    variables: tuple[Variable, ...]
    best: DesignEvaluation
    start: DesignEvaluation
    history: tuple[DesignEvaluation, ...]
    method: str
    swing_margin: float
    message: str = ""
    min_yield: float | None = None
    target_percent: float | None = None

    @property
    def best_values(self) -> dict[str, float]:
        return dict(self.best.values)

    @property
    def objective(self) -> float:
        """The best design's objective (penalised worst-case %Att)."""
        return self.best.objective

    @property
    def start_objective(self) -> float:
        return self.start.objective

    def objectives(self) -> np.ndarray:
        """Objective of each evaluation, in order."""
        return np.array([e.objective for e in self.history], dtype=float)

    def summary(self) -> str:
        lines = [f"design search ({self.method}, {len(self.history)} evaluations, swing margin {self.swing_margin:g})",
                 f"  start objective {self.start.objective:.4g} %  ->  best {self.best.objective:.4g} %"
                 f"{'' if self.best.feasible else ' (infeasible)'}"]
        for v in self.variables:
            lines.append(f"  {v.path}: {self.start.values[v.path]:.6g} -> {self.best.values[v.path]:.6g} "
                         f"(bounds [{v.low:g}, {v.high:g}])")
        lines.append(f"  worst %Att over the grid: {self.start.worst_percent:.4g} -> {self.best.worst_percent:.4g}")
        if self.min_yield is not None:
            def fmt(e: DesignEvaluation) -> str:
                if e.yield_fraction is None:
                    return "n/a"
                speed, load = e.yield_point
                return f"{100 * e.yield_fraction:.1f} % at {speed:g} rpm, load {load:g}"
            lines.append(f"  yield (units >= {self.target_percent:g} %Att; required {100 * self.min_yield:g} %): "
                         f"{fmt(self.start)} -> {fmt(self.best)}")
        if self.message:
            lines.append(f"  {self.message}")
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """Objective per evaluation and the best so far; see
        :func:`cpva_mbs.plots.optimize.plot_optimization`. Returns the Figure."""
        from cpva_mbs.plots.optimize import plot_optimization  # lazy: matplotlib only when plotting

        return plot_optimization(self.objectives(), [e.feasible for e in self.history],
                                 title=f"design search ({self.method})", ax=ax)


# -- evaluation ------------------------------------------------------------------------------
def _grid_model(design: Model, speed_rpm: float, load: float) -> Model:
    return replace_paths(design, {MAP_SPEED_FIELD: float(speed_rpm), MAP_LOAD_FIELD: float(load)})


def _swing_limit(model: Model) -> float | None:
    limits = [g.swing_limit() for g in model.absorbers]
    limits = [float(v) for v in limits if v is not None]
    return min(limits) if limits else None


def _evaluate_point(design: Model, speed_rpm: float, load: float, cache: Any, at_point: bool = False) -> PointEvaluation:
    """Run ``design`` and its baseline at one grid point (never raises for a bad design);
    ``at_point``: ``design`` is already set to that point (a Monte-Carlo unit)."""
    nan = float("nan")
    try:
        model = design if at_point else _grid_model(design, speed_rpm, load)
        check_model(model)
        preflight(model)
        limit = _swing_limit(model)
    except ModelError as exc:
        return PointEvaluation(speed_rpm, load, nan, nan, None, "invalid", str(exc))
    try:
        result = simulate(model, progress=False)
    except SimulationError as exc:
        saturated = (exc.violation or {}).get("condition") in SATURATING_CONDITIONS
        return PointEvaluation(speed_rpm, load, nan, nan, limit, "saturated" if saturated else "failed", str(exc))
    baseline = simulate_baseline(model, cache=cache, progress=False)
    att = evaluate_case(model, result, baseline).attenuation
    return PointEvaluation(speed_rpm, load, float(att.percent), float(att.max_swing_rad), limit)


def _design_model(model: Model, values: Mapping[str, float], fixed: Mapping[str, Any]) -> Model:
    return replace_paths(model, {**fixed, **values})


def evaluate_design(design: Model, grid: Sequence[tuple[float, float]], *, swing_margin: float = 0.9,
                    swing_penalty: float = DEFAULT_SWING_PENALTY, tolerances: Any = None,
                    min_yield: float | None = None, yield_penalty: float = DEFAULT_YIELD_PENALTY,
                    yield_point: tuple[float, float] | None = None, pool: Any = None,
                    cache: Any = None) -> DesignEvaluation:
    """One design at every ``(speed_rpm, load)`` of ``grid`` and, with ``tolerances`` and
    ``min_yield``, its yield (module doc): the objective :func:`optimize_design` maximises, for
    a design given as a model (e.g. a paper's, to set beside the optimum). ``yield_point``:
    ``(speed_rpm, load)`` of the units' runs (default: the design's worst grid point);
    ``pool``: an executor running the runs in parallel. ``values`` of the result is empty."""
    if pool is None:
        points = tuple(_evaluate_point(design, s, l, cache) for s, l in grid)
    else:
        points = tuple(pool.map(_evaluate_point, *zip(*[(design, s, l, cache) for s, l in grid])))
    objective, feasible = design_objective(points, swing_margin=swing_margin, swing_penalty=swing_penalty)
    if tolerances is None or min_yield is None:
        return DesignEvaluation({}, points, objective, feasible)
    if yield_point is None:
        finished = [p for p in points if p.status == "complete" and math.isfinite(p.percent)]
        if not finished:  # nothing to draw units around: already infeasible
            return DesignEvaluation({}, points, objective, False)
        worst = min(finished, key=lambda p: p.percent)
        yield_point = (worst.speed_rpm, worst.load)
    speed, load = float(yield_point[0]), float(yield_point[1])
    units = _units(_grid_model(design, speed, load), tolerances)
    if pool is None:
        samples = tuple(_evaluate_point(m, speed, load, cache, True) for m in units)
    else:
        n = len(units)
        samples = tuple(pool.map(_evaluate_point, units, [speed] * n, [load] * n, [cache] * n, [True] * n))
    good = sum(1 for p in samples if p.status == "complete" and p.percent >= tolerances.target_percent)
    fraction = good / len(samples)
    if fraction < min_yield:
        objective = max(objective - yield_penalty * (min_yield - fraction), INFEASIBLE_SCORE)
        feasible = False
    return DesignEvaluation({}, points, objective, feasible, fraction, (speed, load), samples)


def optimize_design(
    model: Model,
    variables: Mapping[str, tuple[float, float]],
    speeds_rpm: Sequence[float],
    loads: Sequence[float] = (1.0,),
    *,
    end_time: float | None = None,
    steady_from: float | None = None,
    overrides: Mapping[str, Any] | None = None,
    fixed: Mapping[str, Any] | None = None,
    swing_margin: float = 0.9,
    swing_penalty: float = DEFAULT_SWING_PENALTY,
    method: str = "Nelder-Mead",
    max_evaluations: int = 30,
    seed: int | None = 0,
    workers: int = 1,
    cache: Any = None,
    tolerances: Any = None,
    min_yield: float | None = None,
    yield_penalty: float = DEFAULT_YIELD_PENALTY,
    yield_point: tuple[float, float] | None = None,
) -> OptimizationResult:
    """Search ``variables`` for the design with the best worst-case %Att over ``speeds_rpm`` x ``loads``.

    Parameters
    ----------
    model : Model
        The start design (its values of ``variables`` are the start point, clipped into the bounds).
    variables : dict
        Field path -> ``(low, high)`` bounds in the field's unit.
    speeds_rpm, loads : sequence of float
        The grid: mean speeds (rpm) and load fractions (``excitation.load``).
    end_time, steady_from : float, optional
        Shorter runs, s (``simulation.end_time``, ``analysis.steady_from``); with only
        ``end_time``, the steady window is its second half.
    overrides : dict, optional
        Further field changes applied to every run (e.g. ``{"excitation.ramp_time": 0.5}``).
    fixed : dict, optional
        Field changes applied with every design's values (e.g. ``{"absorbers.0.shape": None}``
        when ``absorbers.0.lam`` is varied).
    swing_margin : float
        Largest usable fraction of the swing limit, in (0, 1].
    swing_penalty : float
        %Att lost per unit of swing ratio above the margin.
    method : {"Nelder-Mead", "Powell", "differential_evolution"}
    max_evaluations : int
        Hard budget of distinct design evaluations (the start design included), >= 1.
    seed : int, optional
        For differential evolution.
    workers : int
        Processes running one design's grid points in parallel (1: in this process).
    cache : ResultCache, path, False or None
        Baseline cache (:func:`cpva_mbs.simulate_baseline`).
    tolerances : MonteCarloSpec, optional
        The production deviations of the yield constraint (its ``samples``, ``seed``,
        ``target_percent`` and per-field distributions; its ``model`` is not used: the units
        are drawn around each design).
    min_yield : float, optional
        Fraction in (0, 1] of the units that must reach ``tolerances.target_percent`` at the
        design's worst grid point; needs ``tolerances``.
    yield_penalty : float
        %Att lost per unit of yield below ``min_yield``.
    yield_point : (float, float), optional
        ``(speed_rpm, load)`` where the units run (e.g. an end-of-line test point); default:
        each design's worst grid point.

    Returns
    -------
    OptimizationResult

    Raises
    ------
    ModelError
        For bad bounds, method, margin or budget, or a start model refused before anything runs.
    """
    if method not in METHODS:
        raise ModelError(f"expected a method among {list(METHODS)}, got {method!r}", field="method")
    if not (isinstance(swing_margin, (int, float)) and 0.0 < swing_margin <= 1.0):
        raise ModelError(f"expected a swing_margin in (0, 1], got {swing_margin!r}", field="swing_margin")
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int) or max_evaluations < 1:
        raise ModelError(f"expected an integer max_evaluations >= 1, got {max_evaluations!r}",
                         field="max_evaluations")
    if not variables:
        raise ModelError("expected at least one variable to vary", field="variables")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ModelError(f"expected an integer workers >= 1, got {workers!r}", field="workers")
    if yield_point is not None:
        pair = tuple(yield_point) if isinstance(yield_point, (tuple, list)) else ()
        if len(pair) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                                     and v > 0 for v in pair):
            raise ModelError(f"expected a yield_point (speed_rpm > 0, load > 0), got {yield_point!r}",
                             field="yield_point")
    if (tolerances is None) != (min_yield is None):
        raise ModelError("a yield constraint needs both tolerances (a [monte_carlo] spec) and min_yield",
                         field="min_yield")
    if min_yield is not None:
        if isinstance(min_yield, bool) or not isinstance(min_yield, (int, float)) or not 0.0 < min_yield <= 1.0:
            raise ModelError(f"expected a min_yield in (0, 1], got {min_yield!r}", field="min_yield")
        if getattr(tolerances, "target_percent", None) is None:
            raise ModelError("the yield constraint's tolerances need a target_percent (%Att a unit must reach)",
                             field="target_percent")
    vars_ = tuple(Variable(p, float(lo), float(hi)) for p, (lo, hi) in variables.items())
    grid = [(float(s), float(l)) for s in speeds_rpm for l in loads]
    if not grid:
        raise ModelError("expected at least one speed and one load", field="speeds_rpm")
    fixed = dict(fixed or {})
    changes = dict(overrides or {})
    if end_time is not None:
        changes["simulation.end_time"] = float(end_time)
        changes["analysis.steady_from"] = float(steady_from) if steady_from is not None else 0.5 * float(end_time)
    elif steady_from is not None:
        changes["analysis.steady_from"] = float(steady_from)
    base = replace_paths(model, changes) if changes else model
    start_values = {}
    for v in vars_:
        current = _read_path(_design_model(base, {}, fixed), v.path)
        start_values[v.path] = v.from_unit(v.to_unit(float(current)))
    check_model(_design_model(base, start_values, fixed))

    history: list[DesignEvaluation] = []
    seen: dict[tuple[float, ...], DesignEvaluation] = {}
    pool = cf.ProcessPoolExecutor(max_workers=min(workers, len(grid))) if workers > 1 else None

    def evaluate(values: dict[str, float]) -> DesignEvaluation:
        try:
            design = _design_model(base, values, fixed)
        except ModelError as exc:
            points = tuple(PointEvaluation(s, l, math.nan, math.nan, None, "invalid", str(exc)) for s, l in grid)
            objective, feasible = design_objective(points, swing_margin=swing_margin, swing_penalty=swing_penalty)
            return DesignEvaluation(dict(values), points, objective, feasible)
        found = evaluate_design(design, grid, swing_margin=swing_margin, swing_penalty=swing_penalty,
                                tolerances=tolerances, min_yield=min_yield, yield_penalty=yield_penalty,
                                yield_point=yield_point, pool=pool, cache=cache)
        return dataclasses.replace(found, values=dict(values))

    def loss(u: np.ndarray) -> float:
        values = {v.path: v.from_unit(x) for v, x in zip(vars_, np.atleast_1d(u))}
        key = tuple(values[v.path] for v in vars_)
        if key not in seen:
            if len(history) >= max_evaluations:
                raise _BudgetExhausted
            seen[key] = evaluate(values)
            history.append(seen[key])
        return -seen[key].objective

    u0 = np.array([v.to_unit(start_values[v.path]) for v in vars_])
    message = ""
    try:
        os.environ.setdefault("MPLBACKEND", "Agg")
        loss(u0)
        message = _run_optimiser(loss, u0, method, max_evaluations, seed)
    except _BudgetExhausted:
        message = f"evaluation budget ({max_evaluations}) spent"
    finally:
        if pool is not None:
            pool.shutdown()
    best = max(history, key=lambda e: e.objective)  # max() keeps the first of equals: the start on a tie
    return OptimizationResult(vars_, best, history[0], tuple(history), method, float(swing_margin), message,
                              None if min_yield is None else float(min_yield),
                              None if tolerances is None else float(tolerances.target_percent))


def _units(model: Model, tolerances: Any) -> list[Model]:
    """The Monte-Carlo production units of ``model`` (every pendulum on its own, its deviations
    from ``tolerances``' seed): the models of :func:`cpva_mbs.studies.monte_carlo.monte_carlo_cases`
    without the nominal one."""
    from cpva_mbs.studies.monte_carlo import monte_carlo_cases

    cases = monte_carlo_cases(model, tolerances, {}, "optimize (yield constraint)")
    return [case.spec for case in cases[1:]]


def _run_optimiser(loss, u0: np.ndarray, method: str, budget: int, seed: int | None) -> str:
    from scipy import optimize  # lazy: scipy only when searching

    n = u0.size
    bounds = [(0.0, 1.0)] * n
    if method == "differential_evolution":
        popsize = 5  # x n designs per generation: a small population for an expensive objective
        maxiter = max(1, budget // (popsize * n))
        res = optimize.differential_evolution(loss, bounds, x0=u0, popsize=popsize, maxiter=maxiter, seed=seed,
                                              polish=False, init="sobol" if n > 1 else "latinhypercube", tol=0.0)
        return str(res.message)
    if method == "Nelder-Mead":
        # an initial simplex a quarter of each range wide (scipy's default, 5 % of x0, is tiny
        # in unit coordinates and zero-width at x0 = 0), stepping inward from a bound
        simplex = [u0.copy()]
        for i in range(n):
            p = u0.copy()
            p[i] = p[i] + 0.25 if p[i] + 0.25 <= 1.0 else p[i] - 0.25
            simplex.append(p)
        res = optimize.minimize(loss, u0, method="Nelder-Mead", bounds=bounds,
                                options={"initial_simplex": np.array(simplex), "maxfev": budget,
                                         "xatol": 1e-3, "fatol": 1e-3})
        return str(res.message)
    res = optimize.minimize(loss, u0, method="Powell", bounds=bounds, options={"maxfev": budget, "xtol": 1e-3})
    return str(res.message)


def _read_path(model: Model, path: str) -> Any:
    """The value at dotted ``path`` of ``model`` (``absorbers.0.mass`` or ``absorbers[0].mass``)."""
    obj: Any = model
    for token in path.replace("[", ".").replace("]", "").split("."):
        if token.isdigit():
            obj = obj[int(token)]
        else:
            # a file field that the object holds derived when the file gives its alternative
            # (a roller_path's lambda for a named shape: ``lambda_value``)
            derived = f"{token}_value"
            if getattr(obj, token, None) is None and hasattr(obj, derived):
                obj = getattr(obj, derived)
                continue
            if not hasattr(obj, token):
                raise ModelError(f"the model has no field {path!r}", field=path)
            obj = getattr(obj, token)
    if obj is None or isinstance(obj, bool) or not isinstance(obj, (int, float)):
        raise ModelError(f"expected a number at {path!r} to start the search from, got {obj!r}", field=path)
    return obj
