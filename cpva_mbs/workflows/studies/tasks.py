"""The work a study's worker processes do: one simulation, or one case's summary.

Both are plain functions of picklable arguments, so one code path serves
:class:`~cpva_mbs.workflows.studies.pool.LocalPool` and a Dask executor. Neither raises for a failed
case: a simulation answers with a small status dict, an analysis with the summary it wrote.

1. :func:`simulate_task`: one simulation (a case, or a baseline shared by several cases),
   written atomically to ``<cache>/<key>.npz``; the key hashes the model's content, the
   step, the solver and the code version (:func:`cpva_mbs.run.cache.cache_key`), so a rerun
   finds it and skips the work; a damaged cached file is simulated again;
2. :func:`analyse_task`: once a case and its baseline are on disk, the case's summary
   (:meth:`~cpva_mbs.workflows.studies.analyses.CaseAnalysis.summarise`), written atomically to
   ``<out>/cases/<name>.json`` with the curves the report plots (``<name>_curves.npz``).
"""
from __future__ import annotations

import os
import time
import traceback
from pathlib import Path
from typing import Any

from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.fileio import write_json
from cpva_mbs.model.spec import Model
from cpva_mbs.workflows.studies.spec import slug


def simulate_task(kind: str, model: Model, cache_dir: str, key: str, analysis: str = "attenuation",
                  full_history: bool = False) -> dict:
    """Simulate the case ``model`` (``kind="case"``) or its baseline (``"baseline"``) unless
    ``key`` is cached (compact unless ``full_history``); return a small status dict (never
    raises for a failed simulation)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from cpva_mbs.core.errors import SimulationError
    from cpva_mbs.run.simulate import simulate_baseline
    from cpva_mbs.workflows.studies.analyses import ANALYSES
    from cpva_mbs.run.cache import ResultCache, origin_note

    store = ResultCache(cache_dir)
    started = time.perf_counter()
    repairs: list[str] = []
    try:
        hit, reason = store.load(key)  # a full load: a damaged file is simulated again
        state = "ok" if hit is not None else ("damaged" if reason is not None else "missing")
        if state == "ok":
            return {"key": key, "status": "complete", "cached": True, "wall_time_s": 0.0, "sim_wall_time_s": None,
                    "origin": origin_note(hit.meta, cache_dir)}
        if state == "damaged":
            store.discard(key)
            repairs.append(f"{'baseline ' if kind == 'baseline' else ''}re-simulated: cache file damaged "
                           f"({store.path(key)}: {reason})")
        if kind == "baseline":
            result = simulate_baseline(model, cache=store, progress=False, full_history=full_history)
        else:
            result = ANALYSES[analysis].simulate(model, Path(cache_dir) / f"{key}_failed.npz", full_history=full_history)
            store.put(key, result)
        return {"key": key, "status": "complete", "cached": False, "wall_time_s": time.perf_counter() - started,
                "sim_wall_time_s": result.wall_time, "repairs": repairs}
    except SimulationError as exc:
        out = {"key": key, "status": "failed", "error": str(exc), "failed_at_s": exc.time, "violation": exc.violation,
               "wall_time_s": time.perf_counter() - started, "repairs": repairs}
        swing = getattr(exc.partial, "swing", None)
        if swing is not None and getattr(swing, "size", 0):
            import numpy as np

            out["max_swing_rad"] = float(np.abs(swing).max())  # up to the stop (a saturated map point's swing)
        return out
    except ModelError as exc:
        return {"key": key, "status": "invalid", "error": str(exc), "wall_time_s": time.perf_counter() - started,
                "repairs": repairs}
    except Exception as exc:  # keep the study going; the traceback goes to the case file
        return {"key": key, "status": "error", "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(), "wall_time_s": time.perf_counter() - started, "repairs": repairs}


def analyse_task(name: str, model: Model, cache_dir: str, case_key: str, baseline_key: str | None,
                 cases_dir: str, extra: dict, analysis: str = "attenuation", options: dict | None = None) -> dict:
    """Summarise the finished case ``name`` of ``model`` (:mod:`cpva_mbs.workflows.studies.analyses`);
    writes the case's JSON and curves files atomically and returns the summary."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from cpva_mbs.workflows.studies.analyses import ANALYSES
    from cpva_mbs.run.cache import ResultCache

    store = ResultCache(cache_dir)
    summary: dict[str, Any] = {"name": name, "case_key": case_key, "baseline_key": baseline_key, **extra}
    try:
        result, damaged = store.load(case_key)
        if result is None:
            raise RuntimeError(f"the case's result {store.path(case_key)} is "
                               + (f"damaged ({damaged})" if damaged else "missing from the cache"))
        baseline = None
        if baseline_key:
            baseline, damaged = store.load(baseline_key)
            if baseline is None:
                raise RuntimeError(f"the baseline {store.path(baseline_key)} is "
                                   + (f"damaged ({damaged})" if damaged else "missing from the cache"))
        summary.update(ANALYSES[analysis].summarise(model, result, baseline, Path(cases_dir) / f"{slug(name)}_curves.npz",
                                                    options))
    except Exception as exc:
        summary.update({"status": "error", "error": f"analysis: {type(exc).__name__}: {exc}",
                        "traceback": traceback.format_exc()})
    write_json(Path(cases_dir) / f"{slug(name)}.json", summary)
    return summary
