"""Run every case of a study (and the baselines it needs) on local processes or a Dask cluster.

Work flows in three kinds of task, all plain functions of picklable arguments, so one code
path serves :class:`concurrent.futures.ProcessPoolExecutor` and Dask's
``Client.get_executor()``:

1. ``_simulate_task``: one simulation (a case, or a baseline shared by several cases),
   written atomically to ``<cache>/<key>.npz``; the key hashes the model's content, the
   step, the solver and the code version (:func:`cpva_mbs.studies.cache_key`), so a rerun
   finds it and skips the work;
2. ``_analyse_task``: once a case and its baseline are on disk, the attenuation, swing and
   contact summary, written atomically to ``<out>/cases/<name>.json`` with the curves the
   report plots (``<name>_curves.npz``, decimated);
3. the report (:mod:`cpva_mbs.studies.report`), in the calling process from those files.

A failed case (solver divergence, roller out of its slot, invalid parameters, a crashed
worker) is recorded with its error and does not stop the others. Simulations are submitted
longest first (estimated from steps x coordinates x solver), so two long cases do not end up
last on the same worker.

With Dask, the output and cache folders must be on a file system the workers share.
"""
from __future__ import annotations

import concurrent.futures as cf
import json
import os
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable


from cpva_mbs.errors import CpvaError, ModelError
from cpva_mbs.fileio import write_json
from cpva_mbs.studies.spec import Study, StudyCase, slug

# -- tasks (run in workers) ------------------------------------------------------------------
def _simulate_task(kind: str, data: dict, source: str, cache_dir: str, key: str, analysis: str = "attenuation") -> dict:
    """Simulate a case (``kind="case"``) or its baseline (``"baseline"``) unless ``key`` is
    cached; return a small status dict (never raises for a failed simulation)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from cpva_mbs.errors import SimulationError
    from cpva_mbs.model.loader import model_from_dict
    from cpva_mbs.simulate import simulate_baseline
    from cpva_mbs.studies.analyses import ANALYSES
    from cpva_mbs.studies.cache import ResultCache

    store = ResultCache(cache_dir)
    started = time.perf_counter()
    try:
        if store.has(key):
            return {"key": key, "status": "complete", "cached": True, "wall_time_s": 0.0, "sim_wall_time_s": None}
        model = model_from_dict(data, source=source)
        if kind == "baseline":
            result = simulate_baseline(model, cache=store, progress=False)
        else:
            result = ANALYSES[analysis].simulate(model, Path(cache_dir) / f"{key}_failed.npz")
            store.put(key, result)
        return {"key": key, "status": "complete", "cached": False, "wall_time_s": time.perf_counter() - started,
                "sim_wall_time_s": result.wall_time}
    except SimulationError as exc:
        return {"key": key, "status": "failed", "error": str(exc), "failed_at_s": exc.time,
                "wall_time_s": time.perf_counter() - started}
    except ModelError as exc:
        return {"key": key, "status": "invalid", "error": str(exc), "wall_time_s": time.perf_counter() - started}
    except Exception as exc:  # keep the study going; the traceback goes to the case file
        return {"key": key, "status": "error", "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(), "wall_time_s": time.perf_counter() - started}


def _analyse_task(name: str, data: dict, source: str, cache_dir: str, case_key: str, baseline_key: str | None,
                  cases_dir: str, extra: dict, analysis: str = "attenuation", options: dict | None = None) -> dict:
    """Summarise a finished case (:mod:`cpva_mbs.studies.analyses`); writes the case's JSON
    and curves files atomically and returns the summary."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from cpva_mbs.model.loader import model_from_dict
    from cpva_mbs.studies.analyses import ANALYSES
    from cpva_mbs.studies.cache import ResultCache

    store = ResultCache(cache_dir)
    summary: dict[str, Any] = {"name": name, "case_key": case_key, "baseline_key": baseline_key, **extra}
    try:
        model = model_from_dict(data, source=source)
        result = store.get(case_key)
        baseline = store.get(baseline_key) if baseline_key else None
        if result is None or (baseline_key and baseline is None):
            raise RuntimeError("result or baseline missing from the cache")
        summary.update(ANALYSES[analysis].summarise(model, result, baseline, Path(cases_dir) / f"{slug(name)}_curves.npz",
                                                    options))
    except Exception as exc:
        summary.update({"status": "error", "error": f"analysis: {type(exc).__name__}: {exc}",
                        "traceback": traceback.format_exc()})
    write_json(Path(cases_dir) / f"{slug(name)}.json", summary)
    return summary


# -- planning (in the calling process) -------------------------------------------------------
@dataclass
class _Plan:
    case: StudyCase
    key: str | None = None
    baseline_key: str | None = None
    cost: float = 1.0
    error: str | None = None


@dataclass
class _Sim:
    key: str
    kind: str
    data: dict
    source: str
    cost: float
    dependents: list[str] = field(default_factory=list)


def plan_study(study: Study, cache_dir: Path) -> tuple[list[_Plan], dict[str, _Sim]]:
    """Cache keys, baselines (deduplicated) and cost estimates of every case."""
    from cpva_mbs.simulate import baseline_plan
    from cpva_mbs.studies.analyses import ANALYSES
    from cpva_mbs.studies.cache import cache_key

    analysis = ANALYSES[study.analysis]
    plans: list[_Plan] = []
    sims: dict[str, _Sim] = {}
    for case in study.cases:
        plan = _Plan(case)
        plans.append(plan)
        try:
            model = case.model()
            analysis.check(model)
            plan.key = cache_key(model, analysis=study.analysis if study.analysis != "attenuation" else None)
            plan.cost = analysis.estimate(model)
            if analysis.needs_baseline:
                base, base_step, plan.baseline_key = baseline_plan(model)
                base_cost = ANALYSES["attenuation"].estimate(base.with_end_time(model.simulation.end_time))
        except CpvaError as exc:
            plan.error = str(exc)
            continue
        sims.setdefault(plan.key, _Sim(plan.key, "case", case.data, case.source, plan.cost)).dependents.append(case.name)
        if plan.baseline_key is None:
            continue
        if plan.baseline_key not in sims:
            sims[plan.baseline_key] = _Sim(plan.baseline_key, "baseline", case.data, case.source, base_cost)
        sims[plan.baseline_key].dependents.append(case.name)
    return plans, sims


DASK_CONNECT_TIMEOUT_S = 20.0
"""How long to wait for a Dask scheduler before giving up, s."""


# -- executors -------------------------------------------------------------------------------
def make_executor(kind: str = "local", *, workers: int | None = None, scheduler: str | None = None):
    """``(executor, close, capacity)``: a local process pool of ``workers`` (default: CPU count) or a
    Dask executor on the cluster at ``scheduler`` (``"tcp://host:8786"``; ``None`` starts a
    ``LocalCluster`` of ``workers`` single-threaded processes)."""
    if kind == "local":
        n = workers or os.cpu_count() or 1
        pool = cf.ProcessPoolExecutor(max_workers=n)
        return pool, lambda: pool.shutdown(wait=True, cancel_futures=True), n
    if kind == "dask":
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - depends on the environment
            raise CpvaError("the Dask executor needs the 'distributed' package: pip install 'cpva_mbs[dask]'") from None
        cluster = None
        if scheduler:
            try:
                client = Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError) as exc:
                raise CpvaError(f"cannot connect to the Dask scheduler at {scheduler!r} "
                                f"(within {DASK_CONNECT_TIMEOUT_S:g} s): {exc}") from None
        else:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                   processes=True, dashboard_address=None)
            client = Client(cluster)

        def close() -> None:
            client.close()
            if cluster is not None:
                cluster.close()

        capacity = sum(client.nthreads().values()) or 1
        return client.get_executor(pure=False), close, capacity
    raise ValueError(f"unknown executor {kind!r}; expected 'local' or 'dask'")


# -- the run ---------------------------------------------------------------------------------
@dataclass
class StudyRun:
    """What :func:`run_study` did.

    Attributes
    ----------
    study : Study
    out : Path
        Output folder (cases/, figures, report).
    summaries : dict
        Case name -> summary dict (status ``"complete"``, ``"failed"``, ``"invalid"`` or
        ``"error"`` with ``"error"``).
    wall_time_s : float
        Wall time of the whole run, s.
    simulated : int
        Simulations actually run (not found in the cache).
    cpu_time_s : float
        Sum of the wall times of the simulations run, s (parallel efficiency =
        cpu_time_s / (wall_time_s x workers)).
    workers : int
    """

    study: Study
    out: Path
    summaries: dict[str, dict]
    wall_time_s: float
    simulated: int
    cpu_time_s: float
    workers: int

    @property
    def failed(self) -> list[str]:
        return [n for n, s in self.summaries.items() if s.get("status") != "complete"]

    @property
    def parallel_efficiency(self) -> float:
        if self.wall_time_s <= 0 or self.workers <= 0:
            return float("nan")
        return self.cpu_time_s / (self.wall_time_s * self.workers)


def run_study(
    study: Study,
    out: str | Path,
    *,
    workers: int | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    cache_dir: str | Path | None = None,
    progress: bool | None = None,
    log: Callable[[str], None] | None = None,
) -> StudyRun:
    """Run every case of ``study`` not already finished in ``out`` and return the summaries.

    Parameters
    ----------
    out : path
        Output folder: ``cases/<name>.json`` and ``cases/<name>_curves.npz`` per case; the
        simulations go to ``cache_dir`` (default ``out/results``).
    workers : int, optional
        Worker processes (default: CPU count).
    executor : {"local", "dask"}
    scheduler : str, optional
        Dask scheduler address; without it ``executor="dask"`` starts a local cluster.
    progress : bool, optional
        Progress bar with ETA on stderr; ``None`` shows it when stderr is a terminal.
    log : callable, optional
        Receives one line per finished or failed case.
    """
    out = Path(out)
    cases_dir = out / "cases"
    cache = Path(cache_dir) if cache_dir is not None else out / "results"
    cases_dir.mkdir(parents=True, exist_ok=True)
    cache.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    plans, sims = plan_study(study, cache)
    summaries: dict[str, dict] = {}
    say = log or (lambda line: None)

    pending: dict[str, _Plan] = {}
    for plan in plans:
        name = plan.case.name
        if plan.error is not None:
            summaries[name] = _failure(plan, "invalid", plan.error)
            write_json(cases_dir / f"{slug(name)}.json", summaries[name])
            say(f"{name}: invalid: {plan.error}")
            continue
        previous = _read_summary(cases_dir / f"{slug(name)}.json")
        if (previous and previous.get("status") == "complete" and previous.get("case_key") == plan.key
                and previous.get("options", {}) == study.options
                and previous.get("baseline_key") == plan.baseline_key
                and (cases_dir / f"{slug(name)}_curves.npz").exists()):
            previous["reused"] = True
            if study.analysis == "attenuation" and "absorber_design" not in previous:
                # a summary written before it held the groups' design orders: add them (model only)
                from cpva_mbs.studies.analyses import design_summary

                try:
                    previous["absorber_design"] = design_summary(plan.case.model())
                except Exception:  # the report then leaves the orders blank
                    pass
            summaries[name] = previous
            continue
        pending[name] = plan
    needed = {p.key for p in pending.values()} | {p.baseline_key for p in pending.values() if p.baseline_key}
    todo = sorted((s for k, s in sims.items() if k in needed), key=lambda s: -s.cost)
    n_workers = workers or os.cpu_count() or 1
    simulated, cpu_time = 0, 0.0
    sim_status: dict[str, dict] = {}

    bar = None
    show = progress if progress is not None else sys.stderr.isatty()
    if show and todo:
        from tqdm import tqdm

        bar = tqdm(total=sum(s.cost for s in todo) + len(pending), unit="", desc=study.name[:30], file=sys.stderr,
                   bar_format="{l_bar}{bar}| {percentage:3.0f}% [{elapsed}<{remaining}] {postfix}")
        bar.set_postfix_str(f"0/{len(pending)} cases")

    if pending:
        pool, close, capacity = make_executor(executor, workers=n_workers, scheduler=scheduler)
        n_workers = capacity
        try:
            futures: dict[Any, tuple[str, Any]] = {}
            queue = list(todo)

            def feed() -> None:
                # At most one simulation per worker in flight: an analysis submitted meanwhile
                # runs next instead of queueing behind every remaining simulation.
                while queue and sum(1 for w, _ in futures.values() if w == "sim") < capacity:
                    sim = queue.pop(0)
                    fut = pool.submit(_simulate_task, sim.kind, sim.data, sim.source, str(cache), sim.key,
                                      study.analysis)
                    futures[fut] = ("sim", sim)

            feed()
            analysed: set[str] = set()
            finished_cases = [0]

            def done(name: str) -> None:
                """One line and a progress tick per finished case (complete or not)."""
                finished_cases[0] += 1
                s = summaries[name]
                if s.get("status") == "complete":
                    head = f"%Att {s['attenuation_percent']:.2f} %" if "attenuation_percent" in s else "complete"
                    say(f"{name}: {head} ({_fmt_s(s.get('case_wall_time_s'))})")
                else:
                    say(f"{name}: {s.get('status')}: {s.get('error')}")
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"{finished_cases[0]}/{len(pending)} cases")

            while futures:
                finished, _ = cf.wait(list(futures), return_when=cf.FIRST_COMPLETED)
                for fut in finished:
                    what, item = futures.pop(fut)
                    if what == "sim":
                        status = _outcome(fut, item.key)
                        sim_status[item.key] = status
                        if not status.get("cached") and status.get("status") == "complete":
                            simulated += 1
                            cpu_time += status.get("wall_time_s", 0.0)
                        if bar is not None:
                            bar.update(item.cost)
                        for name in item.dependents:
                            plan = pending.get(name)
                            if plan is None or name in analysed:
                                continue
                            states = [sim_status.get(plan.key)]
                            if plan.baseline_key is not None:
                                states.append(sim_status.get(plan.baseline_key))
                            bad = [(which, s) for which, s in zip(("simulation", "baseline"), states)
                                   if s is not None and s.get("status") != "complete"]
                            if bad:
                                which, status = bad[0]
                                summaries[name] = _failure(plan, status["status"], f"{which}: {status.get('error')}",
                                                           status)
                                write_json(cases_dir / f"{slug(name)}.json", summaries[name])
                                analysed.add(name)
                                done(name)
                            elif all(s is not None for s in states):
                                analysed.add(name)
                                extra = {**_case_info(plan), "options": study.options,
                                         "case_wall_time_s": sim_status[plan.key].get("sim_wall_time_s"),
                                         "case_cached": bool(sim_status[plan.key].get("cached"))}
                                afut = pool.submit(_analyse_task, name, plan.case.data, plan.case.source, str(cache),
                                                   plan.key, plan.baseline_key, str(cases_dir), extra, study.analysis,
                                                   study.options)
                                futures[afut] = ("analysis", plan)
                    else:
                        plan = item
                        name = plan.case.name
                        try:
                            summaries[name] = fut.result()
                        except Exception as exc:  # a crashed worker
                            summaries[name] = _failure(plan, "error", f"analysis worker: {type(exc).__name__}: {exc}")
                            write_json(cases_dir / f"{slug(name)}.json", summaries[name])
                        done(name)
                feed()
        finally:
            close()
            if bar is not None:
                bar.close()
    ordered = {plan.case.name: summaries[plan.case.name] for plan in plans if plan.case.name in summaries}
    return StudyRun(study, out, ordered, time.perf_counter() - started, simulated, cpu_time, n_workers)


def _fmt_s(value) -> str:
    return "cached" if value is None else f"{value:.1f} s"


def _outcome(fut, key: str) -> dict:
    try:
        return fut.result()
    except Exception as exc:  # the worker died (BrokenProcessPool, a Dask worker lost, ...)
        return {"key": key, "status": "error", "error": f"worker: {type(exc).__name__}: {exc}"}


def _case_info(plan: _Plan) -> dict:
    """What the study file says of a case, carried into its summary."""
    case = plan.case
    return {"label": case.label, "figures": list(case.figures), "values": case.values, "source": case.source,
            "paper_percent": case.paper.percent, "paper_note": case.paper.note, "paper_values": case.paper.values}


def _failure(plan: _Plan, status: str, error: str, details: dict | None = None) -> dict:
    out = {"name": plan.case.name, "status": status, "error": error, "case_key": plan.key,
           "baseline_key": plan.baseline_key, **_case_info(plan)}
    if details:
        for k in ("failed_at_s", "traceback"):
            if k in details:
                out[k] = details[k]
    return out


def _read_summary(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None
