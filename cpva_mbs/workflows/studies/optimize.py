"""Design search: the absorber design with the best worst-case attenuation over an operating range.

:func:`optimize_design` varies some model fields (e.g. ``absorbers.0.tuning_order``,
``absorbers.0.roller_radius``, ``absorbers.0.lambda``) inside bounds and runs each candidate at
every point of a speed x load grid (the same fields an operating map sets:
``rotor.speed_rpm`` and ``excitation.load``). A design's objective is its worst %Att over the
grid (the paper's eq. 9, higher is better), penalised where it is not usable:

* a point whose run stops because the swing reached the absorber's end (slot end, four-bar
  range: a *saturated* point, as in an operating map), or that fails or is refused, scores
  :data:`INFEASIBLE_SCORE`;
* a point whose largest steady swing exceeds ``swing_margin`` x the group's swing limit
  scores its %Att minus ``swing_penalty`` per unit of swing ratio above the margin.

With ``tolerances`` (a :class:`~cpva_mbs.workflows.studies.monte_carlo.MonteCarloSpec`, e.g. a tolerance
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

A gain is only worth what the objective can resolve. After the search, the best design's grid
objective is evaluated twice more: with the steady window halved (its later half) and with the
integration step halved. The larger change is the objective's *noise* (:class:`ObjectiveNoise`,
%Att points); a best design whose gain over the start is not larger than it is flagged
*within noise* (:attr:`OptimizationResult.within_noise`): the search has not shown that it
beats the start.

Layering: this module sits in :mod:`cpva_mbs.workflows.studies`, above :mod:`cpva_mbs.workflows.pipeline`.
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from cpva_mbs.core.errors import ModelError, SimulationError
from cpva_mbs.modelfile.paths import read_path, replace_paths
from cpva_mbs.model.spec import Model
from cpva_mbs.workflows.pipeline import check_model, evaluate_case, preflight
from cpva_mbs.run.simulate import simulate, simulate_baseline
from cpva_mbs.workflows.studies.spec import MAP_LOAD_FIELD, MAP_SPEED_FIELD, SATURATING_CONDITIONS

__all__ = [
    "INFEASIBLE_SCORE",
    "METHODS",
    "DesignEvaluation",
    "ObjectiveNoise",
    "OptimizationInterrupted",
    "OptimizationResult",
    "PointEvaluation",
    "Variable",
    "design_objective",
    "evaluate_design",
    "objective_noise",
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


class OptimizationInterrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM stopped :func:`optimize_design`.

    A :class:`KeyboardInterrupt`, so code that lets interrupts through still stops. ``result``
    is the :class:`OptimizationResult` of the designs evaluated before the interrupt (None when
    the start design had not finished); every finished grid run is in the cache, so the same
    search run again reuses them.
    """

    def __init__(self, message: str, *, result: "OptimizationResult | None" = None):
        self.result = result
        super().__init__(message)


POINT_FILE_SUFFIX = ".point.json"
"""A grid run's evaluation in the cache folder: ``<key>.point.json`` (key: the run's model
with its analysis settings, and the code version)."""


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
    cached : bool
        Read from the cache folder (a run of the same model before), not simulated.
    """

    speed_rpm: float
    load: float
    percent: float
    swing: float
    swing_limit: float | None
    status: str = "complete"
    error: str | None = None
    cached: bool = False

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
class ObjectiveNoise:
    """How much a design's grid objective moves with the run's numerical settings.

    Attributes
    ----------
    objective : float
        The design's grid objective (penalised worst %Att over the grid, %) at the search's
        settings: step ``step_s``, window ``window_s``.
    half_window : float or None
        The same with the steady window halved (its later half: from the middle of
        ``window_s``); None when that window is refused or a run does not finish.
    half_step : float or None
        The same with the step halved, ``step_s / 2``; None when refused or unfinished.
    step_s : float
        Integration step of the search, s.
    window_s : tuple of float
        Steady window of the search, ``(start, end)``, s.
    notes : tuple of str
        Why a variant is missing.
    """

    objective: float
    half_window: float | None
    half_step: float | None
    step_s: float
    window_s: tuple[float, float]
    notes: tuple[str, ...] = ()

    @property
    def changes(self) -> dict[str, float]:
        """Variant -> its objective minus ``objective`` (%Att points), the variants that ran."""
        out = {}
        for name in ("half_window", "half_step"):
            value = getattr(self, name)
            if value is not None:
                out[name] = float(value - self.objective)
        return out

    @property
    def noise(self) -> float | None:
        """The largest ``|change|``, %Att points (None when no variant ran)."""
        changes = self.changes
        return max(abs(v) for v in changes.values()) if changes else None

    def to_dict(self) -> dict[str, Any]:
        """Plain values (JSON): every attribute, ``changes`` and ``noise``."""
        return {"objective": self.objective, "half_window": self.half_window, "half_step": self.half_step,
                "step_s": self.step_s, "window_s": list(self.window_s), "changes": self.changes,
                "noise": self.noise, "notes": list(self.notes)}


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
    noise : ObjectiveNoise or None
        The objective's noise at the best design (None when not measured).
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
    noise: ObjectiveNoise | None = None

    @property
    def gain(self) -> float:
        """The best design's objective minus the start's, %Att points (>= 0)."""
        return float(self.best.objective - self.start.objective)

    @property
    def within_noise(self) -> bool | None:
        """The gain is not larger than the objective's measured noise (None: not measured)."""
        if self.noise is None or self.noise.noise is None:
            return None
        return bool(self.gain <= self.noise.noise)

    def noise_text(self) -> str:
        """One line on the gain against the objective's noise (empty when not measured)."""
        if self.noise is None:
            return ""
        n = self.noise
        if n.noise is None:
            return "objective noise not measured: " + "; ".join(n.notes)
        parts = ", ".join(f"{label} {n.objective + n.changes[key]:.4g} %" for key, label in
                          (("half_window", "window halved"), ("half_step", "step halved")) if key in n.changes)
        verdict = (f"WITHIN NOISE: the gain {self.gain:.3g} over the start is not larger than the noise, so the "
                   "search has not shown a better design than the start" if self.within_noise else
                   f"the gain {self.gain:.3g} over the start is {self.gain / n.noise:.3g} x the noise"
                   if n.noise > 0 else f"the gain {self.gain:.3g} over the start is above the noise")
        return (f"objective noise at the best design: {n.noise:.3g} %Att ({n.objective:.4g} % at step "
                f"{n.step_s:g} s, window {n.window_s[0]:g}-{n.window_s[1]:g} s; {parts}); {verdict}")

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
        if self.noise is not None:
            lines.append(f"  {self.noise_text()}")
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """Objective per evaluation and the best so far; see
        :func:`cpva_mbs.plots.optimize.plot_optimization`. The title says when the gain is
        within the objective's noise. Returns the Figure."""
        from cpva_mbs.plots.optimize import plot_optimization  # lazy: matplotlib only when plotting

        title = f"design search ({self.method})"
        if self.within_noise is not None:
            title += (f": gain {self.gain:.3g} WITHIN NOISE ({self.noise.noise:.3g})" if self.within_noise
                      else f": gain {self.gain:.3g}, noise {self.noise.noise:.3g}")
        return plot_optimization(self.objectives(), [e.feasible for e in self.history], title=title, ax=ax)


# -- evaluation ------------------------------------------------------------------------------
def _grid_model(design: Model, speed_rpm: float, load: float) -> Model:
    return replace_paths(design, {MAP_SPEED_FIELD: float(speed_rpm), MAP_LOAD_FIELD: float(load)})


def _swing_limit(model: Model) -> float | None:
    limits = [g.swing_limit() for g in model.absorbers]
    limits = [float(v) for v in limits if v is not None]
    return min(limits) if limits else None


def _evaluate_point(design: Model, speed_rpm: float, load: float, cache: Any, at_point: bool = False,
                    allow_ramp_window: bool = False) -> PointEvaluation:
    """Run ``design`` and its baseline at one grid point (never raises for a bad design);
    ``at_point``: ``design`` is already set to that point (a Monte-Carlo unit). A run that
    finished, saturated or failed is stored in the cache folder of ``cache`` (False: none) and
    read from there when the same model runs again."""
    nan = float("nan")
    try:
        model = design if at_point else _grid_model(design, speed_rpm, load)
        check_model(model)
        preflight(model, allow_ramp_window=allow_ramp_window)
        limit = _swing_limit(model)
    except ModelError as exc:
        return PointEvaluation(speed_rpm, load, nan, nan, None, "invalid", str(exc))
    stored = _point_file(model, cache)
    found = _load_point(stored, speed_rpm, load) if stored is not None else None
    if found is not None:
        return found
    try:
        result = simulate(model, progress=False)
    except SimulationError as exc:
        saturated = (exc.violation or {}).get("condition") in SATURATING_CONDITIONS
        point = PointEvaluation(speed_rpm, load, nan, nan, limit, "saturated" if saturated else "failed", str(exc))
    else:
        baseline = simulate_baseline(model, cache=cache, progress=False)
        att = evaluate_case(model, result, baseline).attenuation
        point = PointEvaluation(speed_rpm, load, float(att.percent), float(att.max_swing_rad), limit)
    if stored is not None:
        _store_point(stored, point)
    return point


def _point_file(model: Model, cache: Any) -> Path | None:
    """Where the evaluation of the grid run ``model`` is cached (None: ``cache`` is False)."""
    if cache is False:
        return None
    from cpva_mbs.run.cache import ResultCache, cache_key

    store = cache if isinstance(cache, ResultCache) else ResultCache(cache)
    key = cache_key(model, evaluation="optimize grid point", analysis=model.content_hash(include_analysis=True))
    return store.directory / f"{key}{POINT_FILE_SUFFIX}"


def _load_point(path: Path, speed_rpm: float, load: float) -> PointEvaluation | None:
    """The cached evaluation at ``path``; None when there is none or it fails the checks a
    fresh one passes (a known status; a finished run's %Att and swing finite)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        status = data["status"]
        values = [math.nan if data[k] is None else float(data[k]) for k in ("percent", "swing")]
        limit = None if data["swing_limit"] is None else float(data["swing_limit"])
        error = data.get("error")
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
        return None
    if status not in ("complete", "saturated", "failed") or not (error is None or isinstance(error, str)):
        return None
    if status == "complete" and not all(math.isfinite(v) for v in values):
        return None
    if limit is not None and not (math.isfinite(limit) and limit > 0):
        return None
    return PointEvaluation(float(speed_rpm), float(load), values[0], values[1], limit, status, error, True)


def _store_point(path: Path, point: PointEvaluation) -> None:
    """Write ``point`` to ``path`` atomically; a cache folder that cannot be written only costs
    the reuse."""
    from cpva_mbs.core.fileio import write_json

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json(path, {"status": point.status, "percent": point.percent, "swing": point.swing,
                          "swing_limit": point.swing_limit, "error": point.error,
                          "speed_rpm": point.speed_rpm, "load": point.load})
    except OSError:
        pass


def _map_points(pool: Any, calls: Sequence[tuple], options: Mapping[str, Any]) -> tuple[PointEvaluation, ...]:
    """``_evaluate_point(*call, **options)`` for every call, on the executor ``pool``; a
    worker that dies (killed, out of memory) fails its point, and a
    :class:`~cpva_mbs.workflows.studies.pool.LocalPool` replaces it."""
    futures = [pool.submit(_evaluate_point, *call, **options) for call in calls]
    replenish = getattr(pool, "replenish", lambda: None)
    waiting = set(futures)
    while waiting:
        _, waiting = cf.wait(waiting, timeout=1.0)
        replenish()
    out = []
    for call, future in zip(calls, futures):
        try:
            out.append(future.result())
        except Exception as exc:  # the worker died, or the task could not be sent
            from cpva_mbs.workflows.studies.pool import WorkerDied

            why = str(exc) if isinstance(exc, WorkerDied) else f"worker: {type(exc).__name__}: {exc}"
            out.append(PointEvaluation(float(call[1]), float(call[2]), math.nan, math.nan, None, "failed", why))
    return tuple(out)


def _design_model(model: Model, values: Mapping[str, float], fixed: Mapping[str, Any]) -> Model:
    return replace_paths(model, {**fixed, **values})


def evaluate_design(design: Model, grid: Sequence[tuple[float, float]], *, swing_margin: float = 0.9,
                    swing_penalty: float = DEFAULT_SWING_PENALTY, tolerances: Any = None,
                    min_yield: float | None = None, yield_penalty: float = DEFAULT_YIELD_PENALTY,
                    yield_point: tuple[float, float] | None = None, pool: Any = None,
                    cache: Any = None, allow_ramp_window: bool = False) -> DesignEvaluation:
    """One design at every ``(speed_rpm, load)`` of ``grid`` and, with ``tolerances`` and
    ``min_yield``, its yield (module doc): the objective :func:`optimize_design` maximises, for
    a design given as a model (e.g. a paper's, to set beside the optimum). ``yield_point``:
    ``(speed_rpm, load)`` of the units' runs (default: the design's worst grid point);
    ``pool``: an executor running the runs in parallel; ``allow_ramp_window``: accept a steady
    window inside the excitation ramp. ``values`` of the result is empty."""
    options = {"allow_ramp_window": True} if allow_ramp_window else {}
    if pool is None:
        points = tuple(_evaluate_point(design, s, l, cache, **options) for s, l in grid)
    else:
        points = _map_points(pool, [(design, s, l, cache) for s, l in grid], options)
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
        samples = tuple(_evaluate_point(m, speed, load, cache, True, **options) for m in units)
    else:
        samples = _map_points(pool, [(m, speed, load, cache, True) for m in units], options)
    good = sum(1 for p in samples if p.status == "complete" and p.percent >= tolerances.target_percent)
    fraction = good / len(samples)
    if fraction < min_yield:
        objective = max(objective - yield_penalty * (min_yield - fraction), INFEASIBLE_SCORE)
        feasible = False
    return DesignEvaluation({}, points, objective, feasible, fraction, (speed, load), samples)


def objective_noise(design: Model, grid: Sequence[tuple[float, float]], *, swing_margin: float = 0.9,
                    swing_penalty: float = DEFAULT_SWING_PENALTY, pool: Any = None, cache: Any = None,
                    points: Sequence[PointEvaluation] | None = None,
                    allow_ramp_window: bool = False) -> ObjectiveNoise:
    """The grid objective of ``design`` (:func:`design_objective`, no yield) at its own
    settings, with the steady window halved (from the middle of the window) and with the step
    halved (``simulation.step``, or the default step, / 2): the objective's numerical noise.

    ``points``: the design's grid points at its own settings, already run (not run again);
    ``allow_ramp_window``: as for :func:`evaluate_design`. A variant that is refused or whose runs do not all finish (a halved window that is too
    short, a halved step beyond the size limits) is left out and named in ``notes``."""
    from cpva_mbs.run.stepping import default_step

    step = float(design.simulation.step) if design.simulation.step is not None else default_step(design)
    start, end = float(design.steady_from()), float(design.simulation.end_time)

    def grid_objective(model: Model | None, ran: Sequence[PointEvaluation] | None = None
                       ) -> tuple[float | None, str | None]:
        if ran is None:
            ran = evaluate_design(model, grid, swing_margin=swing_margin, swing_penalty=swing_penalty, pool=pool,
                                  cache=cache, allow_ramp_window=allow_ramp_window).points
        bad = [p for p in ran if p.status != "complete"]
        if bad:
            return None, f"{bad[0].status} at {bad[0].speed_rpm:g} rpm, load {bad[0].load:g}: {bad[0].error}"
        return float(design_objective(ran, swing_margin=swing_margin, swing_penalty=swing_penalty)[0]), None

    objective, why = grid_objective(design, points)
    if objective is None:
        return ObjectiveNoise(float("nan"), None, None, step, (start, end), (f"the design itself: {why}",))
    values: dict[str, float | None] = {}
    notes = []
    for name, changes in (("half_window", {"analysis.steady_from": 0.5 * (start + end)}),
                          ("half_step", {"simulation.step": 0.5 * step})):
        try:
            variant = replace_paths(design, changes)
        except ModelError as exc:
            values[name], why = None, str(exc)
        else:
            values[name], why = grid_objective(variant)
        if values[name] is None:
            notes.append(f"{name.replace('_', ' ')}: {why}")
    return ObjectiveNoise(objective, values["half_window"], values["half_step"], step, (start, end), tuple(notes))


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
    workers: int | None = 1,
    cache: Any = None,
    tolerances: Any = None,
    min_yield: float | None = None,
    yield_penalty: float = DEFAULT_YIELD_PENALTY,
    yield_point: tuple[float, float] | None = None,
    measure_noise: bool = True,
    allow_ramp_window: bool = False,
    log: Callable[[str], None] | None = None,
    progress: Callable[["OptimizationResult"], None] | None = None,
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
        when ``absorbers.0.lambda`` is varied).
    swing_margin : float
        Largest usable fraction of the swing limit, in (0, 1].
    swing_penalty : float
        %Att lost per unit of swing ratio above the margin.
    method : {"Nelder-Mead", "Powell", "differential_evolution"}
    max_evaluations : int
        Hard budget of distinct design evaluations (the start design included), >= 1.
    seed : int, optional
        For differential evolution: 0 to 2**32 - 1, or None (fresh entropy).
    workers : int, optional
        Processes running one design's grid points in parallel (1: in this process; None: one
        per CPU), 1 to :data:`~cpva_mbs.workflows.studies.pool.MAX_WORKERS`; at most one per CPU and per
        run of a design is started (:func:`~cpva_mbs.workflows.studies.pool.effective_workers`, as a
        study does). They die with the calling process (:class:`~cpva_mbs.workflows.studies.pool.LocalPool`).
    cache : ResultCache, path, False or None
        Cache folder of the baselines (:func:`cpva_mbs.simulate_baseline`) and of every grid
        run's evaluation (``<key>.point.json``), which the same search run again reuses;
        ``None``: :func:`cpva_mbs.run.cache.default_cache_dir`; ``False``: none.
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
    measure_noise : bool
        After the search, measure the objective's noise at the best design
        (:func:`objective_noise`: the grid run again with the window and with the step halved)
        and flag a gain within it (:attr:`OptimizationResult.within_noise`).
    allow_ramp_window : bool
        Accept a steady window that starts inside the excitation ramp (a quick search).
    log : callable, optional
        Receives a line when fewer workers start than asked for, and per worker that died.
    progress : callable, optional
        Receives the search so far (an :class:`OptimizationResult` of the designs evaluated,
        its ``message`` saying how many) after each new design's evaluation, e.g. to write it
        out as it grows, so that a killed search keeps every finished design.

    Returns
    -------
    OptimizationResult

    Raises
    ------
    ModelError
        For bad bounds, method, margin, budget, seed or workers, a field path the model does
        not have (naming the model file, ``field``: the path), or a start design refused at a
        grid point before anything runs (its steady window, the size limits), naming the model
        file and the field; a :class:`~cpva_mbs.core.errors.LimitError` for a grid of more than
        :data:`~cpva_mbs.run.guards.MAX_GRID_POINTS` speeds x loads while the limits apply.
    OptimizationInterrupted
        On SIGINT, or SIGTERM in the main thread: the workers are stopped at once and the
        designs evaluated so far are in its ``result``.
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
    from cpva_mbs.run.guards import MAX_GRID_POINTS, check_count
    from cpva_mbs.workflows.studies.pool import check_workers

    check_count(len(speeds_rpm) * len(loads), MAX_GRID_POINTS, what="grid points (speeds x loads; every design "
                "runs each)", field="speeds_rpm x loads")

    check_workers(workers)
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))
                             or not 0 <= seed < 2 ** 32):
        raise ModelError(f"expected a seed from 0 to 2**32 - 1 (4294967295), got {seed!r}", field="seed")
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
    try:
        base = replace_paths(model, changes) if changes else model
        start_values = {}
        for v in vars_:
            current = _read_path(_design_model(base, {}, fixed), v.path)
            start_values[v.path] = v.from_unit(v.to_unit(float(current)))
        start = _design_model(base, start_values, fixed)
        check_model(start)
        for s, l in grid:  # the run settings (window, size limits) once, before anything runs
            try:
                preflight(_grid_model(start, s, l), allow_ramp_window=allow_ramp_window)
            except ModelError as exc:
                raise type(exc)(f"the start design at {s:g} rpm, load {l:g}: {exc.reason}", source=exc.source,
                                field=exc.field) from None
    except ModelError as exc:  # name the model file
        raise type(exc)(exc.reason, source=exc.source or model.path, field=exc.field) from None

    from cpva_mbs.workflows.studies.pool import LocalPool, capped_workers_note, effective_workers, sigterm_as_interrupt

    say = log or (lambda line: None)
    runs = max(len(grid), int(tolerances.samples) if tolerances is not None and min_yield is not None else 0)
    n_workers = effective_workers(workers, runs)
    note = capped_workers_note(workers, n_workers)
    if note:
        say(note)
    history: list[DesignEvaluation] = []
    seen: dict[tuple[float, ...], DesignEvaluation] = {}
    pool = LocalPool(n_workers) if n_workers > 1 else None

    told = [0]  # workers' deaths already logged

    def evaluate(values: dict[str, float]) -> DesignEvaluation:
        try:
            design = _design_model(base, values, fixed)
        except ModelError as exc:
            points = tuple(PointEvaluation(s, l, math.nan, math.nan, None, "invalid", str(exc)) for s, l in grid)
            objective, feasible = design_objective(points, swing_margin=swing_margin, swing_penalty=swing_penalty)
            return DesignEvaluation(dict(values), points, objective, feasible)
        found = evaluate_design(design, grid, swing_margin=swing_margin, swing_penalty=swing_penalty,
                                tolerances=tolerances, min_yield=min_yield, yield_penalty=yield_penalty,
                                yield_point=yield_point, pool=pool, cache=cache, allow_ramp_window=allow_ramp_window)
        for how in getattr(pool, "deaths", [])[told[0]:]:
            say(f"{how}: its grid run fails, a fresh worker goes on")
        told[0] = len(getattr(pool, "deaths", []))
        return dataclasses.replace(found, values=dict(values))

    def loss(u: np.ndarray) -> float:
        values = {v.path: v.from_unit(x) for v, x in zip(vars_, np.atleast_1d(u))}
        key = tuple(values[v.path] for v in vars_)
        if key not in seen:
            if len(history) >= max_evaluations:
                raise _BudgetExhausted
            seen[key] = evaluate(values)
            history.append(seen[key])
            if progress is not None:
                progress(result(f"{len(history)} design evaluation(s) so far"))
        return -seen[key].objective

    u0 = np.array([v.to_unit(start_values[v.path]) for v in vars_])
    message = ""
    noise = None

    def result(message: str, noise: ObjectiveNoise | None = None) -> OptimizationResult:
        best = max(history, key=lambda e: e.objective)  # max() keeps the first of equals: the start on a tie
        return OptimizationResult(vars_, best, history[0], tuple(history), method, float(swing_margin), message,
                                  None if min_yield is None else float(min_yield),
                                  None if tolerances is None else float(tolerances.target_percent), noise)

    aborted = True
    try:
        with sigterm_as_interrupt():  # SIGTERM stops like Ctrl-C: workers stopped, evaluations kept
            os.environ.setdefault("MPLBACKEND", "Agg")
            loss(u0)
            try:
                message = _run_optimiser(loss, u0, method, max_evaluations, seed)
            except _BudgetExhausted:
                message = f"evaluation budget ({max_evaluations}) spent"
            best = max(history, key=lambda e: e.objective)
            if measure_noise:
                noise = objective_noise(_design_model(base, best.values, fixed), grid, swing_margin=swing_margin,
                                        swing_penalty=swing_penalty, pool=pool, cache=cache, points=best.points,
                                        allow_ramp_window=allow_ramp_window)
            aborted = False
    except KeyboardInterrupt:
        pass
    finally:
        if pool is not None:
            if aborted:
                pool.terminate()
            else:
                pool.shutdown()
    if aborted:
        done = f"interrupted after {len(history)} design evaluation(s)"
        raise OptimizationInterrupted(done, result=result(done) if history else None)
    return result(message, noise)


def _units(model: Model, tolerances: Any) -> list[Model]:
    """The Monte-Carlo production units of ``model`` (every pendulum on its own, its deviations
    from ``tolerances``' seed): the models of :func:`cpva_mbs.workflows.studies.monte_carlo.monte_carlo_cases`
    without the nominal one."""
    from cpva_mbs.workflows.studies.monte_carlo import monte_carlo_cases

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
    """The number at field path ``path`` of ``model`` (:func:`cpva_mbs.modelfile.paths.read_path`:
    ``absorbers.0.mass`` or ``absorbers[0].mass``), the start value of a search variable."""
    obj = read_path(model, path)
    if obj is None or isinstance(obj, bool) or not isinstance(obj, (int, float)):
        shown = f"a {type(obj).__name__}" if dataclasses.is_dataclass(obj) or isinstance(obj, (dict, tuple, list)) \
            else repr(obj)
        raise ModelError(f"expected a number at {path!r} to start the search from, got {shown}", field=path)
    return obj
