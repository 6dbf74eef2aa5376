"""Run every case of a study (and the baselines it needs) on local processes or a Dask cluster.

The parts, each in its own module:

1. planning (:mod:`cpva_mbs.workflows.studies.plan`): each case's cache key, baseline (one shared by
   several cases runs once) and cost;
2. the work a worker does (:mod:`cpva_mbs.workflows.studies.tasks`): a simulation, written atomically
   to ``<cache>/<key>.npz``, and, once a case and its baseline are on disk, its summary,
   written atomically to ``<out>/cases/<name>.json`` with the curves the report plots;
3. the executor (:mod:`cpva_mbs.workflows.studies.pool`): a :class:`~cpva_mbs.workflows.studies.pool.LocalPool`
   that survives its workers, or a Dask cluster;
4. this module's run loop (:class:`_StudyPass`), in the calling process, and the report
   (:mod:`cpva_mbs.workflows.studies.report`) from the files written.

A failed case (solver divergence, roller out of its slot, invalid parameters, a worker
process that dies) is recorded with its error and does not stop the others. Baselines are
submitted first (:func:`~cpva_mbs.workflows.studies.plan.run_order`): a baseline shared by many cases
(a Monte-Carlo study's one, a map's one per speed and load) then holds back no case, and each
case is analysed and reported as soon as its own simulation ends, so an interrupt keeps every
case finished so far. After the baselines, simulations go longest first (estimated from
steps x coordinates x solver), so two long cases do not end up last on the same worker. At
most one simulation per worker is in flight, so an analysis runs next instead of queueing
behind every remaining simulation.

A local worker that dies (killed, out of memory, a crash in the solver) fails only the case
it ran, with "worker died", and a fresh worker goes on. Workers exit when the process that
runs the study dies and ignore Ctrl-C: an interrupt (SIGINT, or SIGTERM, which
:func:`run_study` treats alike) stops the workers at once and keeps every finished file, so
a rerun resumes.

Every reused file is checked whole before it is trusted: cached results by
:meth:`ResultCache.check` (a full load, which verifies the zip's CRC-32 of every array) and
the case's curves file by reading every array; a damaged file is simulated (or analysed)
again and the case's summary names it under ``"repairs"``; a case file (``cases/<name>.json``)
is trusted only when it passes the checks every written one passes
(:func:`~cpva_mbs.workflows.studies.case_files.read_summary`). A result written into the cache by
another checkout or install is named once with where it came from
(:func:`cpva_mbs.run.cache.origin_note`), and under the case summary's ``"case_cache_origin"``.
A run removes the temporary files that writers killed mid-write left in its cases and cache
folders (never one a live process still writes), and when a case finishes, its outdated
files (:func:`~cpva_mbs.workflows.studies.case_files.tidy`).

With Dask, the output and cache folders must be on a file system the workers share.
"""
from __future__ import annotations

import concurrent.futures as cf
import logging
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from cpva_mbs.core.fileio import sweep_stale_tmp, write_json
from cpva_mbs.workflows.studies.case_files import case_info, check_curves, failure_summary, read_summary, tidy
from cpva_mbs.workflows.studies.plan import CasePlan, SimulationPlan, plan_study, run_order
from cpva_mbs.workflows.studies.pool import (LocalPool, capped_workers_note, check_workers, default_workers,
                                   effective_workers, is_worker_death, make_executor, sigterm_as_interrupt,
                                   worker_error)
from cpva_mbs.workflows.studies.spec import Study, check_case_names, slug
from cpva_mbs.workflows.studies.tasks import analyse_task, simulate_task

logger = logging.getLogger(__name__)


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
        """Cases that did not finish (a saturated map point is a result, not a failure)."""
        return [n for n, s in self.summaries.items() if s.get("status") not in ("complete", "saturated")]

    @property
    def saturated(self) -> list[str]:
        """Map points whose swing reached the design's limit (the run stopped there)."""
        return [n for n, s in self.summaries.items() if s.get("status") == "saturated"]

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
    full_history: bool = False,
) -> StudyRun:
    """Run every case of ``study`` not already finished in ``out`` and return the summaries.

    Parameters
    ----------
    out : path
        Output folder: ``cases/<name>.json`` and ``cases/<name>_curves.npz`` per case; the
        simulations go to ``cache_dir`` (default ``out/results``).
    workers : int, optional
        Worker processes (default: CPU count), 1 to :data:`~cpva_mbs.workflows.studies.pool.MAX_WORKERS`; a local run starts
        at most one per CPU and one per simulation to run.
    executor : {"local", "dask"}
    scheduler : str, optional
        Dask scheduler address; without it ``executor="dask"`` starts a local cluster.
    progress : bool, optional
        Progress bar with ETA on stderr; ``None`` shows it when stderr is a terminal.
    log : callable, optional
        Receives one line per finished or failed case, per repaired file and per dead worker.
    full_history : bool
        Store every simulation in full instead of compact (:meth:`cpva_mbs.run.results.Result.compact`).

    A worker that dies fails the case it ran ("worker died"); the others go on. In the main
    thread SIGTERM is handled like Ctrl-C: the workers are stopped at once, every finished
    file is kept and :class:`KeyboardInterrupt` propagates.

    Raises
    ------
    ModelError
        For a worker count outside 1 to :data:`~cpva_mbs.workflows.studies.pool.MAX_WORKERS`, or case names whose files would
        collide.
    """
    check_workers(workers)
    check_case_names(study.cases, source=study.path)
    logger.info("study %s%s: %d cases to %s, %s executor", study.name, f" ({study.path})" if study.path else "",
                len(study.cases), out, executor)
    with sigterm_as_interrupt():
        run = _run_study(study, Path(out), workers, executor, scheduler, cache_dir, progress, log, full_history)
    logger.info("study %s: %d cases, %d failed, %d saturated, %d simulations on %d workers in %.1f s wall time",
                study.name, len(run.summaries), len(run.failed), len(run.saturated), run.simulated, run.workers,
                run.wall_time_s)
    return run


def _run_study(study: Study, out: Path, workers: int | None, executor: str, scheduler: str | None,
               cache_dir: str | Path | None, progress: bool | None, log: Callable[[str], None] | None,
               full_history: bool = False) -> StudyRun:
    started = time.perf_counter()
    run = _StudyPass(study, out, cache_dir, log, full_history)
    run.sweep()  # what writers killed mid-write (SIGKILL) left: never a live writer's
    plans, sims = plan_study(study, run.cache, full_history)
    for plan in plans:
        run.sort_case(plan)
    run.tell_repairs()
    needed = run.needed()
    todo = run_order(s for k, s in sims.items() if k in needed)
    n_workers = _workers_to_start(workers, executor, scheduler, len(todo) or len(run.pending), run.say)
    bar = _Progress.start(progress, study.name, todo, len(run.pending))
    if run.pending:
        n_workers = run.execute(todo, executor, n_workers, scheduler, bar)
    run.sweep()  # e.g. a worker that died in this run while writing
    ordered = {plan.case.name: run.summaries[plan.case.name] for plan in plans if plan.case.name in run.summaries}
    return StudyRun(study, out, ordered, time.perf_counter() - started, run.simulated, run.cpu_time, n_workers)


def _workers_to_start(workers: int | None, executor: str, scheduler: str | None, tasks: int,
                      say: Callable[[str], None]) -> int:
    """Workers the executor is asked for: on this machine (local processes or a Dask
    ``LocalCluster``) at most one per CPU and per task, told when fewer than ``workers``."""
    if executor != "local" and scheduler is not None:
        return workers or default_workers()
    used = effective_workers(workers, tasks)
    note = capped_workers_note(workers, used)
    if note:
        say(note)
    return used


def _silent(line: str) -> None:
    """A log that drops every line."""


def _seconds_or_cached(value: float | None) -> str:
    """``"12.3 s"``, or ``"cached"`` for a case whose simulation came from the cache."""
    return "cached" if value is None else f"{value:.1f} s"


class _Progress:
    """The progress bar on stderr (:mod:`tqdm`), or none: each simulation advances it by its
    cost, each finished case by one."""

    def __init__(self, bar: Any = None, cases: int = 0):
        self._bar = bar
        self._cases = cases

    @classmethod
    def start(cls, show: bool | None, title: str, todo: list[SimulationPlan], cases: int) -> "_Progress":
        """A bar over ``todo`` and ``cases`` when ``show`` (``None``: stderr is a terminal)
        and there is something to run, else none."""
        if not (show if show is not None else sys.stderr.isatty()) or not todo:
            return cls()
        from tqdm import tqdm

        bar = tqdm(total=sum(s.cost for s in todo) + cases, unit="", desc=title[:30], file=sys.stderr,
                   bar_format="{l_bar}{bar}| {percentage:3.0f}% [{elapsed}<{remaining}] {postfix}")
        bar.set_postfix_str(f"0/{cases} cases")
        return cls(bar, cases)

    def advance(self, cost: float) -> None:
        if self._bar is not None:
            self._bar.update(cost)

    def case_done(self, finished: int) -> None:
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix_str(f"{finished}/{self._cases} cases")

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


class _StudyPass:
    """One run of a study: which cases are reused and which pending, and, while the pending
    ones run, what is in flight and what each simulation answered.

    :meth:`sort_case` sorts every planned case (refused, reused from an earlier run, or
    pending); :meth:`execute` runs the pending ones: it submits simulations (:meth:`feed`),
    and, as each ends (:meth:`simulation_done`), fails or analyses the cases that wait for it
    (:meth:`advance_case`), recording each analysis as it ends (:meth:`analysis_done`).
    """

    def __init__(self, study: Study, out: Path, cache_dir: str | Path | None, log: Callable[[str], None] | None,
                 full_history: bool):
        from cpva_mbs.workflows.studies.analyses import ANALYSES

        self.study = study
        self.analysis = ANALYSES[study.analysis]
        self.cases_dir = out / "cases"
        self.cache = Path(cache_dir) if cache_dir is not None else out / "results"
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        self.cache.mkdir(parents=True, exist_ok=True)
        self.full_history = full_history
        self.say = log or _silent
        self.summaries: dict[str, dict] = {}
        """Case name -> its final summary."""
        self.repairs: dict[str, list[str]] = {}
        """Case name -> the damaged files found for it and replaced in this run."""
        self.previous_keys: dict[str, str | None] = {}
        """Case name -> the case key its summary of an earlier run names."""
        self.pending: dict[str, CasePlan] = {}
        """Cases to run, by name."""
        self.analysed: set[str] = set()
        """Pending cases analysed or failed: no simulation is run for them any more."""
        self.sim_status: dict[str, dict] = {}
        """Simulation key -> its task's answer."""
        self.origins: set[str] = set()
        """Cache origins told (one line each)."""
        self.simulated = 0
        """Simulations run (not found in the cache)."""
        self.cpu_time = 0.0
        """Sum of their wall times, s."""
        self.finished_cases = 0
        self.futures: dict[Any, tuple[str, Any]] = {}
        """Future -> ``("sim", SimulationPlan)`` or ``("analysis", CasePlan)``."""
        self.queue: list[SimulationPlan] = []
        self.deaths_told = 0
        self.pool: Any = None
        self.capacity = 1
        self.bar = _Progress()

    # -- before anything runs ------------------------------------------------------------
    def sweep(self) -> None:
        """Remove the temporary files writers killed mid-write left in the cases and cache
        folders (:func:`~cpva_mbs.core.fileio.sweep_stale_tmp`)."""
        for folder in (self.cases_dir, self.cache):
            sweep_stale_tmp(folder)

    def sort_case(self, plan: CasePlan) -> None:
        """Write a case refused at planning as invalid, reuse one finished in an earlier run
        with the same key, options and baseline whose files read whole, or make it pending."""
        name = plan.case.name
        if plan.error is not None:
            self.finish(name, plan, failure_summary(plan, "invalid", plan.error))
            self.say(f"{name}: invalid: {plan.error}")
            return
        summary_path = self.cases_dir / f"{slug(name)}.json"
        previous, damaged = read_summary(summary_path, name)
        self.previous_keys[name] = previous.get("case_key") if previous else None
        if damaged:
            self.repairs.setdefault(name, []).append(f"re-analysed: case file damaged ({summary_path}: {damaged})")
        if previous and self._finished_before(plan, previous):
            bad = check_curves(self.cases_dir / f"{slug(name)}_curves.npz")
            if bad is None:
                self._reuse(name, plan, previous)
                return
            self.repairs.setdefault(name, []).append(f"re-analysed: curves file {bad}")
        self.pending[name] = plan

    def _finished_before(self, plan: CasePlan, previous: dict) -> bool:
        """Whether ``previous`` is the complete summary of this very case and options."""
        return (previous.get("status") == "complete" and previous.get("case_key") == plan.key
                and previous.get("options", {}) == self.study.options
                and previous.get("baseline_key") == plan.baseline_key)

    def _reuse(self, name: str, plan: CasePlan, previous: dict) -> None:
        previous["reused"] = True
        previous.pop("repairs", None)  # repaired by an earlier run: this run's report names its own
        self.analysis.complete_reused(previous, plan.case)
        self.summaries[name] = previous
        tidy(name, plan, True, self.cases_dir, self.cache, None)

    def tell_repairs(self) -> None:
        """One line per damaged file found for a pending case."""
        for name in self.pending:
            for line in self.repairs.get(name, []):
                self.say(f"{name}: {line}")

    def needed(self) -> set[str]:
        """Keys of the simulations the pending cases need."""
        keys = {p.key for p in self.pending.values()}
        return keys | {p.baseline_key for p in self.pending.values() if p.baseline_key}

    # -- the run -------------------------------------------------------------------------
    def execute(self, todo: list[SimulationPlan], executor: str, workers: int, scheduler: str | None,
                bar: _Progress) -> int:
        """Run ``todo`` and the pending cases' analyses on a new executor; return its
        capacity (workers). An interrupt stops the workers at once."""
        self.pool, close, self.capacity = make_executor(executor, workers=workers, scheduler=scheduler)
        self.queue, self.bar = list(todo), bar
        aborted = True
        try:
            self.feed()
            while self.futures:
                self.wait()
            aborted = False
        finally:
            close(abort=aborted)
            bar.close()
        return self.capacity

    def feed(self) -> None:
        """Submit simulations while fewer than one per worker are in flight, skipping those
        no pending case waits for any more (every case that needs it has failed already)."""
        while self.queue and self._simulations_in_flight() < self.capacity:
            sim = self.queue.pop(0)
            if all(name in self.analysed for name in sim.dependents):
                self.bar.advance(sim.cost)
                continue
            fut = self.pool.submit(simulate_task, sim.kind, sim.model, str(self.cache), sim.key,
                                   self.study.analysis, self.full_history)
            self.futures[fut] = ("sim", sim)

    def _simulations_in_flight(self) -> int:
        return sum(1 for what, _ in self.futures.values() if what == "sim")

    def wait(self) -> None:
        """Wait up to 1 s for a task to end; replace dead local workers and tell their deaths;
        handle every ended task, then submit more."""
        finished, _ = cf.wait(list(self.futures), timeout=1.0, return_when=cf.FIRST_COMPLETED)
        if isinstance(self.pool, LocalPool):  # a LocalPool replaces dead workers here
            self.pool.replenish()
            for how in self.pool.deaths[self.deaths_told:]:
                self.say(f"{how}: its task fails, a fresh worker goes on")
            self.deaths_told = len(self.pool.deaths)
        for fut in finished:
            what, item = self.futures.pop(fut)
            if what == "sim":
                self.simulation_done(fut, item)
            else:
                self.analysis_done(fut, item)
        self.feed()

    def simulation_done(self, fut: Any, sim: SimulationPlan) -> None:
        """Record a simulation's answer and move on every pending case that waits for it."""
        status = _simulation_outcome(fut, sim.key)
        self.sim_status[sim.key] = status
        origin = status.get("origin")
        if origin and origin not in self.origins:  # another checkout wrote it
            self.origins.add(origin)
            self.say(f"reused {sim.kind} {sim.key} (and the results after it from the same place): {origin}")
        if not status.get("cached") and status.get("status") == "complete":
            self.simulated += 1
            self.cpu_time += status.get("wall_time_s", 0.0)
        self.bar.advance(sim.cost)
        for name in sim.dependents:
            self._add_repairs(name, status.get("repairs", []))
            plan = self.pending.get(name)
            if plan is not None and name not in self.analysed:
                self.advance_case(name, plan)

    def _add_repairs(self, name: str, lines: list[str]) -> None:
        for line in lines:
            if name in self.pending and line not in self.repairs.setdefault(name, []):
                self.repairs[name].append(line)
                self.say(f"{name}: {line}")

    def advance_case(self, name: str, plan: CasePlan) -> None:
        """Fail the case if its simulation or baseline did not complete; analyse it once both
        have; else it waits."""
        states = {"simulation": self.sim_status.get(plan.key)}
        if plan.baseline_key is not None:
            states["baseline"] = self.sim_status.get(plan.baseline_key)
        bad = [(which, s) for which, s in states.items() if s is not None and s.get("status") != "complete"]
        if bad:
            self._fail_case(name, plan, *bad[0])
        elif all(s is not None for s in states.values()):
            self._submit_analysis(name, plan)

    def _fail_case(self, name: str, plan: CasePlan, which: str, failure: dict) -> None:
        status = self.analysis.failure_status(failure, self.study) if which == "simulation" else failure["status"]
        self.finish(name, plan, failure_summary(plan, status, f"{which}: {failure.get('error')}", failure))
        self.analysed.add(name)
        self.case_done(name)

    def _submit_analysis(self, name: str, plan: CasePlan) -> None:
        self.analysed.add(name)
        sim = self.sim_status[plan.key]
        extra = {**case_info(plan), "options": self.study.options, "case_wall_time_s": sim.get("sim_wall_time_s"),
                 "case_cached": bool(sim.get("cached")), "case_cache_origin": sim.get("origin")}
        if self.repairs.get(name):
            extra["repairs"] = list(self.repairs[name])
        fut = self.pool.submit(analyse_task, name, plan.case.model(), str(self.cache), plan.key, plan.baseline_key,
                               str(self.cases_dir), extra, self.study.analysis, self.study.options)
        self.futures[fut] = ("analysis", plan)

    def analysis_done(self, fut: Any, plan: CasePlan) -> None:
        """Record a case's summary (written by its task), or its failure when the worker died
        or the task could not be sent."""
        name = plan.case.name
        try:
            summary = fut.result()
            self.summaries[name] = summary  # written by the task
            tidy(name, plan, summary.get("status") == "complete", self.cases_dir, self.cache,
                 self.previous_keys.get(name))
        except Exception as exc:  # the worker died, or the task could not be sent
            status = "failed" if is_worker_death(exc) else "error"
            self.finish(name, plan, failure_summary(plan, status, f"analysis: {worker_error(exc)}"))
        self.case_done(name)

    # -- a case's end --------------------------------------------------------------------
    def finish(self, name: str, plan: CasePlan, summary: dict) -> None:
        """Record a case's final summary, write it and tidy the case's files."""
        if self.repairs.get(name):
            summary["repairs"] = list(dict.fromkeys(summary.get("repairs", []) + self.repairs[name]))
        self.summaries[name] = summary
        write_json(self.cases_dir / f"{slug(name)}.json", summary)
        tidy(name, plan, summary.get("status") == "complete", self.cases_dir, self.cache, self.previous_keys.get(name))

    def case_done(self, name: str) -> None:
        """One line and a progress tick per finished case (complete or not)."""
        self.finished_cases += 1
        s = self.summaries[name]
        if s.get("status") == "complete":
            self.say(f"{name}: {self.analysis.headline(s)} ({_seconds_or_cached(s.get('case_wall_time_s'))})")
        else:
            self.say(f"{name}: {s.get('status')}: {s.get('error')}")
        self.bar.case_done(self.finished_cases)


def _simulation_outcome(fut: Any, key: str) -> dict:
    """A simulation task's answer, or the status of one whose worker died (killed, out of
    memory, a Dask worker lost, ...) or could not run it."""
    try:
        return fut.result()
    except Exception as exc:
        return {"key": key, "status": "failed" if is_worker_death(exc) else "error", "error": worker_error(exc)}
