"""Run a model: build its tree, integrate with Exudyn, return a :class:`Result`."""
from __future__ import annotations

import datetime as _dt
import json
import logging
import math
import os
import sys
import warnings
from pathlib import Path
import numpy as np

from cpva_mbs.core.version import __version__
from cpva_mbs.run.assembly import build_tree
from cpva_mbs.run.cache import ResultCache, cache_key
from cpva_mbs.core.errors import SimulationError, SimulationInterrupted
from cpva_mbs.run.guards import check_run
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.model.spec import Model
from cpva_mbs.core.options import BASELINES
from cpva_mbs.run.results import Result
from cpva_mbs.run.stepping import (DEFAULT_SOLVER, STEPS_PER_PERIOD, default_band_max_order,  # noqa: F401 (public)
                               default_step, model_solver)

logger = logging.getLogger(__name__)


def history_key(model: Model, full_history: bool = False) -> str | None:
    """The part of a stored result's cache key that says how it was sampled: ``None`` for a
    full history (the key it always had), else the compact form with the window start (s)
    and band it was compacted for (a compact result is exact for that window and band only,
    which the model's physics hash does not cover)."""
    if full_history:
        return None
    from cpva_mbs.run.results import SAMPLES_PER_TOP_ORDER

    # an excitation that follows the rotor's angle keeps its window raw ("compact-2")
    return (f"compact-{2 if model.follows_angle else 1}:{model.steady_from()!r}:{default_band_max_order(model)!r}:"
            f"{SAMPLES_PER_TOP_ORDER}")


def simulate(
    model: Model,
    *,
    end_time: float | None = None,
    step: float | None = None,
    solver: str | None = None,
    progress: bool | None = None,
    failed_result_path: str | Path | None = None,
    limits: bool | None = None,
    full_history: bool = True,
) -> Result:
    """Simulate ``model`` and return its :class:`Result`.

    Parameters
    ----------
    end_time, step : float, optional
        Override the model's simulated time and fixed step, s.
    solver : str, optional
        Override the solver (``"rk67"``, ``"rk44"``, ``"dopri5"``, ``"generalized_alpha"``).
    progress : bool, optional
        Show a progress bar on stderr; ``None`` shows it when stderr is a terminal.
    failed_result_path : path, optional
        Where to save the partial result if the simulation fails or is interrupted.
    limits : bool, optional
        Refuse a run beyond the documented size and resolution limits before building it
        (:func:`cpva_mbs.run.guards.check_run`: steps, coordinates, result memory, steps per
        period); ``False`` lifts them; default: on unless ``$CPVA_MBS_NO_LIMITS`` is set.
    full_history : bool
        ``True`` (default): every output step of every coordinate. ``False``: the compact
        result (:meth:`Result.compact`, what the command line and studies store: exact %Att,
        amplitudes, swing and contact extremes), also for a failure's partial result.

    Absorber groups with more than one model (:meth:`AbsorberGroup.attempts`, e.g. a roller
    slot with ``contact_model = "auto"``) run with their first; if that run reports that the
    model's assumption broke (a roller lifting off, sliding or reaching its slot end), the
    whole run is repeated with the next. ``meta["contact_models"]`` says which ran and
    ``meta["handover"]`` why and when the first stopped (None without a hand-over).
    ``meta["numerical_detuning"]`` holds each group's relative period error from the step.

    Raises
    ------
    SimulationError
        When the solver fails, the state becomes non-finite or a model's validity is violated
        with no model left to hand over to; ``.partial`` holds the
        result up to the failure (also saved to ``failed_result_path`` when given).
    LimitError
        Before anything is built, when the run would exceed a limit (see ``limits``).
    SimulationInterrupted
        On Ctrl-C (SIGINT) during the solve (a :class:`KeyboardInterrupt`); ``.partial`` and
        ``failed_result_path`` as for a failure.
    """
    check_run(model, step=step, end_time=end_time, solver=solver, limits=limits, step_flag="step")
    if any(group.contact_model in ("auto", "events") for group in model.absorbers):
        result, raw = _simulate_once(model, end_time=end_time, step=step, solver=solver, progress=progress,
                                     hybrid=True)
    else:
        result, raw = _simulate_once(model, end_time=end_time, step=step, solver=solver, progress=progress)
        result.meta["contact_models"] = [g.contact_model for g in model.absorbers]
        result.meta["handover"] = None
        result.meta["handovers"] = []
    if not full_history:
        result = result.compact()
        logger.debug("%s: compact result, %d of %d samples", model.meta.title, len(result.time), len(raw.time))
    if not raw.ok:
        if failed_result_path is not None:
            result.save(failed_result_path)
        where = f" (partial result saved to {failed_result_path})" if failed_result_path else ""
        if raw.info.get("interrupted"):
            reached = float(raw.time[-1]) if len(raw.time) else 0.0
            raise SimulationInterrupted(f"{model.meta.title}: {raw.message}{where}", partial=result, time=reached,
                                        path=str(failed_result_path) if failed_result_path is not None else None)
        raise SimulationError(f"{model.meta.title}: {raw.message}{where}", partial=result,
                              time=raw.time[-1] if len(raw.time) else 0.0, violation=raw.info.get("violation"))
    return result


def _simulate_once(model: Model, *, end_time, step, solver, progress, hybrid: bool = False):
    """One run of ``model``: ``(Result, RawSolution)``. With ``hybrid``, its ``"auto"`` groups
    hand over between their contact models mid-run (:mod:`cpva_mbs.run.handover`)."""
    from cpva_mbs.run.exudyn import solve  # the Exudyn adapter, imported only when simulating

    sim = model.simulation
    end_time = end_time if end_time is not None else sim.end_time
    step = step if step is not None else (sim.step or default_step(model))
    solver = solver or model_solver(model)
    output_step = sim.output_step
    if output_step is not None and output_step < step:
        output_step = None
    resolve = 2.0 * math.pi / (model.speed * model.highest_order()) / step
    if resolve < 10:
        warnings.warn(
            f"{model.meta.title}: step {step:g} s gives only {resolve:.1f} steps per period of order "
            f"{model.highest_order():g}; results will be inaccurate or diverge (default: {STEPS_PER_PERIOD})",
            RuntimeWarning,
            stacklevel=3,
        )
    where = f" ({model.path})" if model.path else ""
    if hybrid:
        logger.info("%s%s: simulating to %g s, contact models handing over (step and solver per segment)",
                    model.meta.title, where, end_time)
    else:
        logger.info("%s%s: simulating to %g s, step %g s, solver %s", model.meta.title, where, end_time, step, solver)
        logger.debug("%s: %.1f steps per period of order %g, output step %s", model.meta.title, resolve,
                     model.highest_order(), "every step" if output_step is None else f"{output_step:g} s")
    bar = None
    show = progress if progress is not None else sys.stderr.isatty()
    if show:
        from tqdm import tqdm

        bar = tqdm(total=round(end_time, 6), unit="s sim", desc=model.meta.title[:40], file=sys.stderr, leave=False)

        def report(t: float) -> None:
            bar.n = round(min(t, end_time), 6)
            bar.refresh()

    log = None
    if hybrid:
        from cpva_mbs.run.handover import run_hybrid

        ran, tree, raw, log = run_hybrid(model, end_time=end_time, step=sim.step if step is None else step,
                                         progress=report if bar else None)
    else:
        ran, tree = model, build_tree(model)
        raw = solve(
            tree,
            end_time=end_time,
            step=step,
            solver=solver,
            output_step=output_step,
            progress=report if bar else None,
        )
    if bar is not None:
        bar.n = bar.total
        bar.close()
    result = _to_result(ran, tree, raw)
    from cpva_mbs.run.exudyn import period_error

    # each group's swing period error from the fixed step (measured on the test oscillator)
    # the largest swing each group can reach (slot end, four-bar range; None: unbounded), by
    # the label its swing channels start with
    result.meta["swing_limits"] = {model.group_label(g): group.swing_limit() for g, group in enumerate(model.absorbers)}
    result.meta["numerical_detuning"] = [
        period_error(solver, step * model.speed * g.highest_frequency_order()) for g in model.absorbers
    ]
    if log is not None:
        _hybrid_meta(result, model, ran, log)
    logger.info("%s: %s at %g s after %.3f s wall time, %d output samples", model.meta.title,
                "complete" if raw.ok else f"failed ({raw.message})", float(raw.time[-1]) if len(raw.time) else 0.0,
                result.wall_time, len(raw.time))
    return result, raw


def _hybrid_meta(result: Result, model: Model, ran: Model, log: dict) -> None:
    """What a hand-over run records: each group's contact model(s), every switch, every
    segment, and each group's period error at the step it ran with."""
    from cpva_mbs.run.exudyn import period_error

    handovers = log["handovers"]
    result.meta["handovers"] = handovers
    result.meta["handover"] = handovers[0] if handovers else None
    result.meta["segments"] = log["segments"]
    models, detuning = [], []
    for g, group in enumerate(model.absorbers):
        label = model.group_label(g)
        used = []
        for seg in log["segments"]:
            m = seg["models"].get(label)
            if m is not None and m not in used:
                used.append(m)
        models.append("+".join(used) if used else group.contact_model)
        worst = 0.0
        for seg in log["segments"]:
            worst = max(worst, period_error(seg["solver"], seg["step_s"] * model.speed * group.highest_frequency_order()))
        detuning.append(worst)
    result.meta["contact_models"] = models
    result.meta["numerical_detuning"] = detuning
    result.meta["wall_time_s"] = sum(seg["wall_time_s"] for seg in log["segments"])


def simulate_baseline(
    model: Model,
    *,
    kind: str | None = None,
    cache: ResultCache | str | Path | None | bool = None,
    end_time: float | None = None,
    step: float | None = None,
    solver: str | None = None,
    progress: bool | None = None,
    full_history: bool = False,
) -> Result:
    """Simulate the reference ("without absorbers") run of ``model``, from the cache if present.

    Parameters
    ----------
    kind : {"removed", "locked"}, optional
        ``"removed"``: the rotor without its absorbers; ``"locked"``: the pendula's locked
        inertia added to the rotor. Default: the model's ``analysis.baseline``.
    cache : ResultCache, path, False or None
        Where baselines are cached; ``None`` uses :func:`cpva_mbs.run.cache.default_cache_dir`,
        ``False`` disables caching.
    end_time, step, solver, progress
        As for :func:`simulate`. The step defaults to the one the model with absorbers uses,
        so both runs share the same time grid.
    full_history : bool
        ``False`` (default): the baseline is cached and returned compact
        (:meth:`Result.compact`: its spectrum is the full run's); ``True``: in full, cached
        under a key of its own.

    The result's ``meta["cached"]`` says whether it came from the cache.
    """
    kind = kind or model.analysis.baseline
    base, step, key = baseline_plan(model, kind=kind, end_time=end_time, step=step, solver=solver,
                                    full_history=full_history)
    store = None
    if cache is not False:
        store = cache if isinstance(cache, ResultCache) else ResultCache(cache)
    if store is not None:
        hit = store.get(key)
        if hit is not None:
            hit = hit if full_history else hit.compact()  # a stored full history (format version 1)
            hit.meta["cached"] = True
            logger.info("%s: baseline (%s) from the cache %s", model.meta.title, kind, store.path(key))
            return hit
        logger.debug("%s: baseline (%s) not in the cache %s", model.meta.title, kind, store.path(key))
    result = simulate(base, end_time=end_time, step=step, solver=solver, progress=progress, full_history=full_history)
    result.meta["baseline_kind"] = kind
    if store is not None:
        store.put(key, result)
    result.meta["cached"] = False
    return result


def baseline_plan(
    model: Model,
    *,
    kind: str | None = None,
    end_time: float | None = None,
    step: float | None = None,
    solver: str | None = None,
    full_history: bool = False,
) -> tuple[Model, float, str]:
    """The baseline model of ``model``, its step (s) and its cache key, as
    :func:`simulate_baseline` uses them (a study runner dedups baselines by the key); a full
    history has a key of its own."""
    kind = kind or model.analysis.baseline
    if kind not in BASELINES:
        raise ValueError(f"baseline kind must be {' or '.join(map(repr, BASELINES))}, got {kind!r}")
    base = model.with_locked_absorbers() if kind == "locked" else model.without_absorbers()
    step = step if step is not None else (model.simulation.step or default_step(model))
    return base, step, cache_key(base, end_time=end_time, step=step, solver=solver,
                                 history=history_key(model, full_history))


def _to_result(model: Model, tree: TreeSystem, raw) -> Result:
    meta = {
        "status": "complete" if raw.ok else "failed",
        "message": raw.message,
        "wall_time_s": raw.wall_time,
        "title": model.meta.title,
        "source": model.meta.source,
        "model_path": model.path,
        "model": json.loads(json.dumps(model.to_dict())),  # JSON-normal, as after a reload
        "model_hash": model.content_hash(),
        "speed": model.speed,
        "excitation_orders": list(model.excitation.orders),
        "steady_from": model.steady_from(),
        "band_max_order": default_band_max_order(model),
        "bins": model.analysis.bins,
        "cpva_mbs_version": __version__,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "host_cpu_count": os.cpu_count(),
    }
    meta.update(raw.info)
    channels = {
        name: {"terms": [[i, c] for i, c in ch.terms], "unit": ch.unit, "kind": ch.kind}
        for name, ch in tree.channels.items()
    }
    return Result(
        time=raw.time,
        q=raw.q,
        q_t=raw.q_t,
        q_tt=raw.q_tt,
        coordinate_names=[link.name for link in tree.links],
        channels=channels,
        roles={k: list(v) for k, v in tree.groups.items()},
        meta=meta,
        extra={**{f"state:{name}": np.asarray(v) for name, v in raw.states.items()}, **raw.diagnostics},
        model=model,
    )
