"""Run every case of a study (and the baselines it needs) on local processes or a Dask cluster.

Work flows in three kinds of task, all plain functions of picklable arguments, so one code
path serves :class:`concurrent.futures.ProcessPoolExecutor` and Dask's
``Client.get_executor()``:

1. ``_simulate_task``: one simulation (a case, or a baseline shared by several cases),
   written atomically to ``<cache>/<key>.npz``; the key hashes the model's content, the
   step, the solver and the code version (:func:`cpva_mbs.cache.cache_key`), so a rerun
   finds it and skips the work;
2. ``_analyse_task``: once a case and its baseline are on disk, the attenuation, swing and
   contact summary, written atomically to ``<out>/cases/<name>.json`` with the curves the
   report plots (``<name>_curves.npz``, decimated);
3. the report (:mod:`cpva_mbs.studies.report`), in the calling process from those files.

A failed case (solver divergence, roller out of its slot, invalid parameters, a worker
process that dies) is recorded with its error and does not stop the others. Baselines are
submitted first (:func:`run_order`): a baseline shared by many cases (a Monte-Carlo study's
one, a map's one per speed and load) then holds back no case, and each case is analysed and
reported as soon as its own simulation ends, so an interrupt keeps every case finished so far.
After the baselines, simulations go longest first (estimated from steps x coordinates x
solver), so two long cases do not end up last on the same worker.

Local workers (:class:`LocalPool`) each run one task at a time, so when one dies (killed,
out of memory, a crash in the solver) the pool knows which case it ran: that case is failed
with "worker died", a fresh worker takes its place and the other workers' cases go on.
Workers exit when the process that runs the study dies (``PR_SET_PDEATHSIG`` on Linux, a
pipe watched by a thread elsewhere), and ignore Ctrl-C: an interrupt (SIGINT, or SIGTERM,
which :func:`run_study` treats alike) stops the workers at once and keeps every finished
file, so a rerun resumes.

Every reused file is checked whole before it is trusted: cached results by
:meth:`ResultCache.check` (a full load, which verifies the zip's CRC-32 of every array) and
the case's curves file by reading every array; a damaged file is simulated (or analysed)
again and the case's summary names it under ``"repairs"``; a case file (``cases/<name>.json``)
is trusted only when it passes the checks every written one passes (strict JSON without NaN,
the case's name, status and key, numbers under the keys with a unit). A result written into
the cache by another checkout or install is named once with where it came from
(:func:`cpva_mbs.cache.origin_note`), and under the case summary's ``"case_cache_origin"``.
A run removes the temporary files that writers killed mid-write left in its cases and cache
folders (never one a live process still writes), and when a case finishes, its outdated
files (the curves of a case that now fails, the partial ``_failed.npz`` of one that now
completes).

With Dask, the output and cache folders must be on a file system the workers share.
"""
from __future__ import annotations

import collections
import concurrent.futures as cf
import json
import logging
import multiprocessing as mp
import multiprocessing.connection as mp_connection
import os
import signal
import sys
import threading
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator


from cpva_mbs.errors import CpvaError, ModelError
from cpva_mbs.fileio import sweep_stale_tmp, write_json
from cpva_mbs.model.spec import Model
from cpva_mbs.studies.spec import SATURATING_CONDITIONS, Study, StudyCase, check_case_names, slug

logger = logging.getLogger(__name__)

MAX_WORKERS = 256
"""Most worker processes a study may ask for (``--workers``); more is refused as bad input.
Whatever is asked, a local run uses at most one worker per CPU and per task."""

# -- tasks (run in workers) ------------------------------------------------------------------
def _simulate_task(kind: str, model: Model, cache_dir: str, key: str, analysis: str = "attenuation",
                   full_history: bool = False) -> dict:
    """Simulate the case ``model`` (``kind="case"``) or its baseline (``"baseline"``) unless
    ``key`` is cached (compact unless ``full_history``); return a small status dict (never
    raises for a failed simulation)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from cpva_mbs.errors import SimulationError
    from cpva_mbs.simulate import simulate_baseline
    from cpva_mbs.studies.analyses import ANALYSES
    from cpva_mbs.cache import ResultCache, origin_note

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


def _analyse_task(name: str, model: Model, cache_dir: str, case_key: str, baseline_key: str | None,
                  cases_dir: str, extra: dict, analysis: str = "attenuation", options: dict | None = None) -> dict:
    """Summarise the finished case ``name`` of ``model`` (:mod:`cpva_mbs.studies.analyses`);
    writes the case's JSON and curves files atomically and returns the summary."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from cpva_mbs.studies.analyses import ANALYSES
    from cpva_mbs.cache import ResultCache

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
    model: Model
    """The case's model (the baseline task derives the baseline from it)."""
    cost: float
    dependents: list[str] = field(default_factory=list)


def plan_study(study: Study, cache_dir: Path, full_history: bool = False) -> tuple[list[_Plan], dict[str, _Sim]]:
    """Cache keys, baselines (deduplicated) and cost estimates of every case (the keys of
    compact and full-history results differ)."""
    from cpva_mbs.simulate import baseline_plan
    from cpva_mbs.studies.analyses import ANALYSES
    from cpva_mbs.cache import cache_key

    analysis = ANALYSES[study.analysis]
    plans: list[_Plan] = []
    sims: dict[str, _Sim] = {}
    for case in study.cases:
        plan = _Plan(case)
        plans.append(plan)
        try:
            model = case.model()
            analysis.check(model)
            from cpva_mbs.guards import check_run

            check_run(model)  # refuse an oversized case before its tree is built for the estimate
            plan.key = cache_key(model, analysis=study.analysis if study.analysis != "attenuation" else None,
                                 history=analysis.history_key(model, full_history))
            plan.cost = analysis.estimate(model)
            if analysis.needs_baseline:
                base, base_step, plan.baseline_key = baseline_plan(model, full_history=full_history)
                base_cost = ANALYSES["attenuation"].estimate(base.with_end_time(model.simulation.end_time))
        except CpvaError as exc:
            plan.error = str(exc)
            continue
        sims.setdefault(plan.key, _Sim(plan.key, "case", model, plan.cost)).dependents.append(case.name)
        if plan.baseline_key is None:
            continue
        if plan.baseline_key not in sims:
            sims[plan.baseline_key] = _Sim(plan.baseline_key, "baseline", model, base_cost)
        sims[plan.baseline_key].dependents.append(case.name)
    return plans, sims


def run_order(sims) -> list[_Sim]:
    """The order simulations are submitted in: baselines first (the cases wait for them), then
    cases; longest first (``cost``) within each, the planning order on a tie."""
    return sorted(sims, key=lambda s: (s.kind != "baseline", -s.cost))


def check_study(study: Study, *, out: str | Path | None = None, cache: str | Path | None = None,
                limits: bool | None = None, allow_ramp_window: bool = False) -> None:
    """Before a study runs: every case through its kind's checks
    (:meth:`~cpva_mbs.studies.analyses.CaseAnalysis.preflight`: the size limits, and for an
    attenuation case the steady window, valid and after the ramp unless ``allow_ramp_window``,
    and the samples fine enough for the band), and the output folder ``out`` and the cache
    ``cache`` (default ``out/results``) writable.

    Raises
    ------
    ModelError
        (or :class:`~cpva_mbs.errors.LimitError`) naming the case, its model file and the field.
    """
    from cpva_mbs.guards import writable_dir
    from cpva_mbs.studies.analyses import ANALYSES

    analysis = ANALYSES[study.analysis]
    for case in study.cases:
        model = case.model()
        try:
            analysis.preflight(model, limits=limits, allow_ramp_window=allow_ramp_window)
        except ModelError as exc:
            raise type(exc)(f"case {case.name!r}: {exc.reason}", source=exc.source, field=exc.field) from None
    if out is not None:
        writable_dir(out, "--out")
        writable_dir(cache if cache is not None else Path(out) / "results", "--cache" if cache is not None else "--out")


# -- executors -------------------------------------------------------------------------------
class WorkerDied(CpvaError):
    """The worker process that ran a task died before it answered (killed, out of memory, a
    crash in native code). The message names the process and how it ended."""


def _describe_exit(code: int | None) -> str:
    if code is None:
        return "no exit status"
    if code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


WORKER_PROCESS_NAME = "cpva-mbs-worker"
"""The name a local worker process shows in ``ps``/``top`` on Linux (at most 15 bytes)."""


def _die_with_parent(lifeline) -> None:
    """Make this worker exit when the process that started the pool dies.

    On Linux the kernel kills it (``prctl(PR_SET_PDEATHSIG, SIGKILL)``: immediate, even while
    the solver holds the GIL). Everywhere a daemon thread waits on ``lifeline``, a pipe whose
    other end only the main process holds: it reads end-of-file when that process is gone."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            pr_set_pdeathsig, pr_set_name = 1, 15
            libc.prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0)
            libc.prctl(pr_set_name, ctypes.c_char_p(WORKER_PROCESS_NAME.encode()), 0, 0, 0)  # what ps/top show
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the thread below remains
            pass

    def watch() -> None:
        try:
            lifeline.poll(None)
        except (OSError, EOFError, ValueError):
            pass
        os._exit(1)

    threading.Thread(target=watch, name="cpva-mbs-parent-watch", daemon=True).start()


def _worker_main(conn, lifeline, inherited: tuple[int, ...] = ()) -> None:
    """A :class:`LocalPool` worker: say ``("ready", pid)`` once started, then run
    ``(fn, args, kwargs)`` messages one at a time and answer each with ``("ok", value)`` or
    ``("error", exception)``; ``None`` stops it.

    ``inherited``: descriptors of the pool's other pipes that a forked worker got from its
    parent; closed first, so that only the main process keeps this worker's lifeline open."""
    for fd in inherited:
        try:
            os.close(fd)
        except OSError:
            pass
    _die_with_parent(lifeline)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C goes to the whole process group: the main decides
    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # never the parent's "SIGTERM is an interrupt"
    os.environ.setdefault("MPLBACKEND", "Agg")
    conn.send(("ready", os.getpid()))
    while True:
        try:
            call = conn.recv()
        except (EOFError, OSError):
            return
        if call is None:
            return
        try:
            fn, args, kwargs = call
            answer: tuple[str, Any] = ("ok", fn(*args, **kwargs))
        except BaseException as exc:  # noqa: B902 - every failure goes back to the caller
            answer = ("error", exc)
        try:
            conn.send(answer)
        except Exception as exc:  # an answer that does not pickle
            conn.send(("error", RuntimeError(f"the task's answer cannot be sent back: {type(exc).__name__}: {exc}")))


@dataclass
class _Worker:
    process: Any
    conn: Any
    lifeline: Any
    future: cf.Future | None = None
    ready: bool = False
    gone: bool = False


STARTUP_FAILURES = 3
"""Workers in a row that die before they are ready (e.g. the package fails to import), after
which the pool gives up; a worker that dies running a task does not count."""


class LocalPool(cf.Executor):
    """Local worker processes, each running one task at a time.

    Unlike :class:`concurrent.futures.ProcessPoolExecutor`, which breaks as a whole when one
    of its processes dies, this pool knows which task each worker runs: when a worker dies
    only its task fails (with :class:`WorkerDied`), a fresh worker takes its place and the
    queue goes on. Workers die with the process that started them (:func:`_die_with_parent`),
    ignore SIGINT, and :meth:`terminate` stops them at once.

    Workers are started with the platform's default method (``fork`` on Linux, so they
    inherit the imported package and a script needs no ``__main__`` guard there). A forked
    worker is only started from the thread that uses the pool, in :meth:`submit`,
    :meth:`replenish` and :meth:`shutdown`, never from the pool's own thread (forking a
    process while another of its threads may hold a lock can deadlock the child, which is
    why :class:`~concurrent.futures.ProcessPoolExecutor` refuses ``max_tasks_per_child``
    with ``fork``): so with ``fork`` a dead worker is replaced at the next of those calls
    (:func:`run_study` calls :meth:`replenish` at least every second). With ``spawn`` or
    ``forkserver`` the pool's thread replaces it at once.

    Parameters
    ----------
    workers : int
        Number of worker processes (1 to :data:`MAX_WORKERS`).
    """

    def __init__(self, workers: int):
        if not 1 <= int(workers) <= MAX_WORKERS:
            raise ValueError(f"expected 1 to {MAX_WORKERS} workers, got {workers}")
        self._ctx = mp.get_context()
        self._fork = self._ctx.get_start_method() == "fork"
        self._size = int(workers)
        self._lock = threading.Lock()
        self._queue: collections.deque = collections.deque()
        self._shutdown = False
        self._broken: str | None = None
        self._startup_failures = 0
        self._wake_r, self._wake_w = mp.Pipe(duplex=False)
        self.deaths: list[str] = []
        """One line per worker that died (pid, how), in order."""
        self._workers: list[_Worker] = []
        self._respawn = False
        self.replenish()
        self._thread = threading.Thread(target=self._manage, name="cpva-mbs-pool", daemon=True)
        self._thread.start()

    # -- Executor interface --------------------------------------------------------------
    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        future: cf.Future = cf.Future()
        with self._lock:
            if self._shutdown:
                raise RuntimeError("cannot submit to a pool that is shut down")
            if self._broken:
                future.set_exception(WorkerDied(self._broken))
                return future
            self._queue.append((future, (fn, args, kwargs)))
        self.replenish()
        self._wake()
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        with self._lock:
            self._shutdown = True
            if cancel_futures:
                self._drop_queue(None)
        self._wake()
        if wait:
            while self._thread.is_alive():  # a worker lost meanwhile is replaced, so queued tasks still run
                self.replenish()
                self._thread.join(0.5)

    def terminate(self) -> None:
        """Stop now: cancel what is queued, kill the workers (their running tasks fail with
        :class:`WorkerDied`), wait for them."""
        with self._lock:
            self._shutdown = True
            self._drop_queue(None)
            workers = list(self._workers)
        for w in workers:
            if w.process.is_alive():
                w.process.terminate()
        for w in workers:
            w.process.join(2.0)
            if w.process.is_alive():  # pragma: no cover - workers do not catch SIGTERM
                w.process.kill()
                w.process.join(2.0)
        self._wake()
        self._thread.join(5.0)

    def replenish(self) -> None:
        """Start workers up to the pool's size (after deaths); a no-op once shut down with
        nothing queued, or when workers keep dying on start."""
        while True:
            with self._lock:
                live = sum(1 for w in self._workers if not w.gone)
                if self._broken or live >= self._size or (self._shutdown and not self._queue):
                    return
                inherited = self._parent_fds() if self._fork else ()
            worker = self._start(inherited)
            with self._lock:
                self._workers.append(worker)
            self._wake()

    @property
    def pids(self) -> list[int]:
        """Process ids of the current workers."""
        with self._lock:
            return [w.process.pid for w in self._workers if not w.gone]

    # -- internals -----------------------------------------------------------------------
    def _parent_fds(self) -> tuple[int, ...]:
        """This process's ends of the pool's pipes (under the lock)."""
        fds = [self._wake_r.fileno(), self._wake_w.fileno()]
        for w in self._workers:
            if not w.gone:
                fds += [w.conn.fileno(), w.lifeline.fileno()]
        return tuple(fds)

    def _start(self, inherited: tuple[int, ...]) -> _Worker:
        parent, child = self._ctx.Pipe(duplex=True)
        life_r, life_w = self._ctx.Pipe(duplex=False)
        inherited = inherited + ((parent.fileno(), life_w.fileno()) if self._fork else ())
        process = self._ctx.Process(target=_worker_main, args=(child, life_r, inherited), name="cpva-mbs-worker",
                                    daemon=True)
        process.start()
        child.close()
        life_r.close()
        return _Worker(process, parent, life_w)

    def _drop_queue(self, reason: str | None) -> None:
        """Empty the queue (under the lock): cancel each task, or fail it with
        :class:`WorkerDied` (``reason``), as one already handed to a worker once must be."""
        while self._queue:
            future, _ = self._queue.popleft()
            if reason is None and future.cancel():
                continue
            if future.running() or future.set_running_or_notify_cancel():
                future.set_exception(WorkerDied(reason or "the pool was stopped before the task ran"))

    def _wake(self) -> None:
        try:
            self._wake_w.send_bytes(b"w")
        except OSError:  # pragma: no cover - closed at the very end
            pass

    def _assign(self) -> None:
        """Give queued tasks to idle workers (under the lock)."""
        for w in self._workers:
            while not w.gone and w.future is None and self._queue:
                future, call = self._queue.popleft()
                if not future.running() and not future.set_running_or_notify_cancel():
                    continue  # cancelled while queued
                try:
                    w.conn.send(call)
                except OSError:  # this worker is gone (its sentinel follows): the task waits for another
                    self._queue.appendleft((future, call))
                    break
                except Exception as exc:  # arguments that do not pickle
                    future.set_exception(exc)
                    continue
                w.future = future

    def _died(self, w: _Worker) -> None:
        """Worker ``w`` is gone: fail its task (under the lock); :meth:`replenish` replaces it."""
        w.process.join(1.0)
        how = f"worker died (pid {w.process.pid}, {_describe_exit(w.process.exitcode)})"
        self.deaths.append(how)
        if w.future is not None:
            w.future.set_exception(WorkerDied(how))
            w.future = None
        w.gone = True
        for c in (w.conn, w.lifeline):
            c.close()
        self._startup_failures = 0 if w.ready else self._startup_failures + 1
        self._respawn = True
        if self._startup_failures >= STARTUP_FAILURES and not self._broken:
            self._broken = f"{STARTUP_FAILURES} workers in a row died while starting (last: {how})"
            self._drop_queue(self._broken)

    def _manage(self) -> None:
        while True:
            with self._lock:
                self._workers = [w for w in self._workers if not w.gone]
                self._assign()
                busy = any(w.future is not None for w in self._workers)
                if self._shutdown and not busy and not self._queue:
                    break
                waits = [self._wake_r]
                for w in self._workers:
                    waits += [w.conn, w.process.sentinel]
            ready = set(mp_connection.wait(waits, timeout=1.0))
            if self._wake_r in ready:
                while self._wake_r.poll():
                    self._wake_r.recv_bytes()
            with self._lock:
                for w in self._workers:
                    if w.gone:
                        continue
                    if w.conn in ready:
                        try:
                            kind, value = w.conn.recv()
                        except (EOFError, OSError):  # the worker is gone
                            self._died(w)
                            continue
                        if kind == "ready":
                            w.ready = True
                            self._startup_failures = 0
                            continue
                        future, w.future = w.future, None
                        if future is not None and kind == "ok":
                            future.set_result(value)
                        elif future is not None:
                            future.set_exception(value)
                    if w.process.sentinel in ready and not w.process.is_alive():
                        self._died(w)
                respawn, self._respawn = self._respawn and not self._fork, False
            if respawn:  # spawn/forkserver: safe from this thread (a fork is not)
                self.replenish()
        with self._lock:
            workers = [w for w in self._workers if not w.gone]
        for w in workers:  # idle and shut down: stop them
            try:
                w.conn.send(None)
            except OSError:
                pass
        for w in workers:
            w.process.join(5.0)
            if w.process.is_alive():  # pragma: no cover
                w.process.kill()
                w.process.join(1.0)
            w.conn.close()
            w.lifeline.close()


def default_workers() -> int:
    """CPUs this process may use (its affinity mask where the platform has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def check_workers(workers: int | None, *, field: str = "workers") -> None:
    """Refuse a worker count below 1 or above :data:`MAX_WORKERS` (:class:`ModelError`)."""
    if workers is None:
        return
    if isinstance(workers, bool) or not isinstance(workers, int):
        raise ModelError(f"expected a whole number of workers, got {workers!r}", field=field)
    if workers < 1:
        raise ModelError(f"expected at least 1 worker, got {workers}", field=field)
    if workers > MAX_WORKERS:
        raise ModelError(f"expected at most {MAX_WORKERS} workers, got {workers} (a local run uses at most one "
                         f"worker per CPU: {default_workers()} here)", field=field)


def effective_workers(workers: int | None, tasks: int) -> int:
    """Workers a local run starts: the request (default: every CPU), at most one per CPU and
    one per task, at least 1."""
    check_workers(workers)
    return max(1, min(workers or default_workers(), default_workers(), max(1, tasks)))


def capped_workers_note(workers: int | None, used: int) -> str | None:
    """The line a local run prints when it starts fewer workers than ``--workers`` asked for
    because of the CPUs (``used``: :func:`effective_workers`), else None."""
    if workers is not None and workers > used and workers > default_workers():
        return f"--workers {workers}: using {used} (at most one per CPU and per simulation to run)"
    return None


DASK_CONNECT_TIMEOUT_S = 20.0
"""How long to wait for a Dask scheduler before giving up, s."""


def make_executor(kind: str = "local", *, workers: int | None = None, scheduler: str | None = None):
    """``(executor, close, capacity)``: a :class:`LocalPool` of ``workers`` processes
    (default: CPU count; at most :data:`MAX_WORKERS`) or a Dask executor on the cluster at
    ``scheduler`` (``"tcp://host:8786"``; ``None`` starts a ``LocalCluster`` of ``workers``
    single-threaded processes). ``close(abort=False)`` waits for running tasks;
    ``close(abort=True)`` stops the workers at once (an interrupt)."""
    check_workers(workers)
    if kind == "local":
        n = workers or default_workers()
        pool = LocalPool(n)

        def close_local(abort: bool = False) -> None:
            if abort:
                pool.terminate()
            else:
                pool.shutdown(wait=True, cancel_futures=True)

        return pool, close_local, n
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
            cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1,
                                   processes=True, dashboard_address=None)
            client = Client(cluster)

        def close(abort: bool = False) -> None:
            client.close()
            if cluster is not None:
                cluster.close()

        capacity = sum(client.nthreads().values()) or 1
        return client.get_executor(pure=False), close, capacity
    raise ValueError(f"unknown executor {kind!r}; expected 'local' or 'dask'")


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`KeyboardInterrupt` like Ctrl-C (so a study
    stops its workers and keeps its files); only in the main thread and only while SIGTERM
    has its default action (a handler installed by the caller is left alone)."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt("SIGTERM")

    signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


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
        Worker processes (default: CPU count), 1 to :data:`MAX_WORKERS`; a local run starts
        at most one per CPU and one per simulation to run.
    executor : {"local", "dask"}
    scheduler : str, optional
        Dask scheduler address; without it ``executor="dask"`` starts a local cluster.
    progress : bool, optional
        Progress bar with ETA on stderr; ``None`` shows it when stderr is a terminal.
    log : callable, optional
        Receives one line per finished or failed case, per repaired file and per dead worker.
    full_history : bool
        Store every simulation in full instead of compact (:meth:`cpva_mbs.results.Result.compact`).

    A worker that dies fails the case it ran ("worker died"); the others go on. In the main
    thread SIGTERM is handled like Ctrl-C: the workers are stopped at once, every finished
    file is kept and :class:`KeyboardInterrupt` propagates.

    Raises
    ------
    ModelError
        For a worker count outside 1 to :data:`MAX_WORKERS`, or case names whose files would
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
    cases_dir = out / "cases"
    cache = Path(cache_dir) if cache_dir is not None else out / "results"
    cases_dir.mkdir(parents=True, exist_ok=True)
    cache.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    for folder in (cases_dir, cache):  # what writers killed mid-write (SIGKILL) left: never a live writer's
        sweep_stale_tmp(folder)
    plans, sims = plan_study(study, cache, full_history)
    summaries: dict[str, dict] = {}
    say = log or (lambda line: None)
    repairs: dict[str, list[str]] = {}
    previous_keys: dict[str, str | None] = {}

    def finish(name: str, plan: _Plan, summary: dict) -> None:
        """Record a case's final summary, write it and tidy the case's files."""
        if repairs.get(name):
            summary["repairs"] = list(dict.fromkeys(summary.get("repairs", []) + repairs[name]))
        summaries[name] = summary
        write_json(cases_dir / f"{slug(name)}.json", summary)
        _tidy(name, plan, summary.get("status") == "complete", cases_dir, cache, previous_keys.get(name))

    pending: dict[str, _Plan] = {}
    for plan in plans:
        name = plan.case.name
        if plan.error is not None:
            finish(name, plan, _failure(plan, "invalid", plan.error))
            say(f"{name}: invalid: {plan.error}")
            continue
        summary_path = cases_dir / f"{slug(name)}.json"
        previous, damaged = _read_summary(summary_path, name)
        previous_keys[name] = previous.get("case_key") if previous else None
        if damaged:
            repairs.setdefault(name, []).append(f"re-analysed: case file damaged ({summary_path}: {damaged})")
        if (previous and previous.get("status") == "complete" and previous.get("case_key") == plan.key
                and previous.get("options", {}) == study.options
                and previous.get("baseline_key") == plan.baseline_key):
            curves = cases_dir / f"{slug(name)}_curves.npz"
            bad = _check_curves(curves)
            if bad is None:
                previous["reused"] = True
                previous.pop("repairs", None)  # repaired by an earlier run: this run's report names its own
                if study.analysis == "attenuation" and "absorber_design" not in previous:
                    # a summary written before it held the groups' design orders: add them (model only)
                    from cpva_mbs.studies.analyses import design_summary

                    try:
                        previous["absorber_design"] = design_summary(plan.case.model())
                    except Exception:  # the report then leaves the orders blank
                        pass
                summaries[name] = previous
                _tidy(name, plan, True, cases_dir, cache, None)
                continue
            repairs.setdefault(name, []).append(f"re-analysed: curves file {bad}")
        pending[name] = plan
    for name in pending:
        for line in repairs.get(name, []):
            say(f"{name}: {line}")
    needed = {p.key for p in pending.values()} | {p.baseline_key for p in pending.values() if p.baseline_key}
    todo = run_order(s for k, s in sims.items() if k in needed)
    n_workers = workers or default_workers()
    if executor == "local" or scheduler is None:  # processes on this machine: at most one per CPU and per task
        n_workers = effective_workers(workers, len(todo) or len(pending))
        note = capped_workers_note(workers, n_workers)
        if note:
            say(note)
    simulated, cpu_time = 0, 0.0
    sim_status: dict[str, dict] = {}
    origins: set[str] = set()  # cache origins told (one line each)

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
        aborted = True
        try:
            futures: dict[Any, tuple[str, Any]] = {}
            queue = list(todo)

            def feed() -> None:
                # At most one simulation per worker in flight: an analysis submitted meanwhile
                # runs next instead of queueing behind every remaining simulation.
                while queue and sum(1 for w, _ in futures.values() if w == "sim") < capacity:
                    sim = queue.pop(0)
                    if all(name in analysed for name in sim.dependents):
                        if bar is not None:  # every case that needs it has failed already (e.g. its worker died)
                            bar.update(sim.cost)
                        continue
                    fut = pool.submit(_simulate_task, sim.kind, sim.model, str(cache), sim.key,
                                      study.analysis, full_history)
                    futures[fut] = ("sim", sim)

            analysed: set[str] = set()
            finished_cases = [0]
            feed()

            def done(name: str) -> None:
                """One line and a progress tick per finished case (complete or not)."""
                finished_cases[0] += 1
                s = summaries[name]
                if s.get("status") == "complete":
                    from cpva_mbs.analysis.attenuation import marked_percent

                    head = (f"%Att {marked_percent(s['attenuation_percent'], s.get('window_inside_ramp'))}"
                            if "attenuation_percent" in s else "complete")
                    say(f"{name}: {head} ({_fmt_s(s.get('case_wall_time_s'))})")
                else:
                    say(f"{name}: {s.get('status')}: {s.get('error')}")
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"{finished_cases[0]}/{len(pending)} cases")

            replenish = getattr(pool, "replenish", lambda: None)  # a LocalPool replaces dead workers here
            deaths: list[str] = getattr(pool, "deaths", [])
            told = 0
            while futures:
                finished, _ = cf.wait(list(futures), timeout=1.0, return_when=cf.FIRST_COMPLETED)
                replenish()
                for how in deaths[told:]:
                    say(f"{how}: its task fails, a fresh worker goes on")
                told = len(deaths)
                for fut in finished:
                    what, item = futures.pop(fut)
                    if what == "sim":
                        status = _outcome(fut, item.key)
                        sim_status[item.key] = status
                        if status.get("origin") and status["origin"] not in origins:  # another checkout wrote it
                            origins.add(status["origin"])
                            say(f"reused {item.kind} {item.key} (and the results after it from the same place): "
                                f"{status['origin']}")
                        if not status.get("cached") and status.get("status") == "complete":
                            simulated += 1
                            cpu_time += status.get("wall_time_s", 0.0)
                        if bar is not None:
                            bar.update(item.cost)
                        for name in item.dependents:
                            for line in status.get("repairs", []):
                                if name in pending and line not in repairs.setdefault(name, []):
                                    repairs[name].append(line)
                                    say(f"{name}: {line}")
                            plan = pending.get(name)
                            if plan is None or name in analysed:
                                continue
                            states = [sim_status.get(plan.key)]
                            if plan.baseline_key is not None:
                                states.append(sim_status.get(plan.baseline_key))
                            bad = [(which, s) for which, s in zip(("simulation", "baseline"), states)
                                   if s is not None and s.get("status") != "complete"]
                            if bad:
                                which, status_ = bad[0]
                                status = status_["status"]
                                if (study.operating_map is not None and which == "simulation"
                                        and (status_.get("violation") or {}).get("condition") in SATURATING_CONDITIONS):
                                    status = "saturated"  # the swing reached the design's end: a map result
                                finish(name, plan, _failure(plan, status, f"{which}: {status_.get('error')}", status_))
                                analysed.add(name)
                                done(name)
                            elif all(s is not None for s in states):
                                analysed.add(name)
                                extra = {**_case_info(plan), "options": study.options,
                                         "case_wall_time_s": sim_status[plan.key].get("sim_wall_time_s"),
                                         "case_cached": bool(sim_status[plan.key].get("cached")),
                                         "case_cache_origin": sim_status[plan.key].get("origin")}
                                if repairs.get(name):
                                    extra["repairs"] = list(repairs[name])
                                afut = pool.submit(_analyse_task, name, plan.case.model(), str(cache),
                                                   plan.key, plan.baseline_key, str(cases_dir), extra, study.analysis,
                                                   study.options)
                                futures[afut] = ("analysis", plan)
                    else:
                        plan = item
                        name = plan.case.name
                        try:
                            summary = fut.result()
                            summaries[name] = summary  # written by the task
                            _tidy(name, plan, summary.get("status") == "complete", cases_dir, cache,
                                  previous_keys.get(name))
                        except Exception as exc:  # the worker died, or the task could not be sent
                            died = _is_worker_death(exc)
                            finish(name, plan, _failure(plan, "failed" if died else "error",
                                                        f"analysis: {_worker_error(exc)}"))
                        done(name)
                feed()
            aborted = False
        finally:
            close(abort=aborted)
            if bar is not None:
                bar.close()
    for folder in (cases_dir, cache):  # e.g. a worker that died in this run while writing
        sweep_stale_tmp(folder)
    ordered = {plan.case.name: summaries[plan.case.name] for plan in plans if plan.case.name in summaries}
    return StudyRun(study, out, ordered, time.perf_counter() - started, simulated, cpu_time, n_workers)


def _fmt_s(value) -> str:
    return "cached" if value is None else f"{value:.1f} s"


def _is_worker_death(exc: BaseException) -> bool:
    """A local worker that died, or a Dask worker lost (``KilledWorker`` after Dask's retries)."""
    return isinstance(exc, WorkerDied) or type(exc).__name__ in ("KilledWorker", "BrokenProcessPool")


def _worker_error(exc: BaseException) -> str:
    if isinstance(exc, WorkerDied):
        return str(exc)
    if _is_worker_death(exc):
        return f"worker died ({type(exc).__name__}: {exc})"
    return f"worker: {type(exc).__name__}: {exc}"


def _outcome(fut, key: str) -> dict:
    try:
        return fut.result()
    except Exception as exc:  # the worker died (killed, out of memory, a Dask worker lost, ...)
        return {"key": key, "status": "failed" if _is_worker_death(exc) else "error", "error": _worker_error(exc)}


def _check_curves(path: Path) -> str | None:
    """``None`` if the curves file at ``path`` reads whole (every array: the zip's CRC-32
    verified), else why not: ``"missing (path)"`` or ``"damaged (path: reason)"``."""
    import numpy as np

    if not path.exists():
        return f"missing ({path})"
    try:
        with np.load(path, allow_pickle=False) as data:
            for name in data.files:
                data[name]
    except Exception as exc:  # BadZipFile (truncated, bad CRC-32), ValueError, OSError, ...
        return f"damaged ({path}: {type(exc).__name__}: {exc})"
    return None


def _unlink(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass
    except OSError:  # not ours to delete (permissions): left as it is
        pass


def _tidy(name: str, plan: _Plan, complete: bool, cases_dir: Path, cache: Path, previous_key: str | None) -> None:
    """Remove a finished case's outdated files: for a complete case, the partial
    ``<key>_failed.npz`` of an earlier failed run of the same content or of the content the
    case had before; for a case that did not complete, the curves file of an earlier
    successful run (its summary is replaced). Stale temporary files are swept by the run
    (:func:`cpva_mbs.fileio.sweep_stale_tmp`)."""
    stem = slug(name)
    if complete:
        for key in {plan.key, previous_key} - {None}:
            _unlink(cache / f"{key}_failed.npz")
    else:
        _unlink(cases_dir / f"{stem}_curves.npz")


def _case_info(plan: _Plan) -> dict:
    """What the study file says of a case, carried into its summary."""
    case = plan.case
    return {"label": case.label, "group": case.group, "figures": list(case.figures), "values": case.values, "source": case.source,
            "paper_percent": case.paper.percent, "paper_note": case.paper.note, "paper_values": case.paper.values}


def _failure(plan: _Plan, status: str, error: str, details: dict | None = None) -> dict:
    out = {"name": plan.case.name, "status": status, "error": error, "case_key": plan.key,
           "baseline_key": plan.baseline_key, **_case_info(plan)}
    if details:
        for k in ("failed_at_s", "violation", "traceback", "max_swing_rad"):
            if k in details:
                out[k] = details[k]
    return out


CASE_STATUSES = ("complete", "saturated", "failed", "invalid", "error")
"""The statuses a case summary is written with."""
_UNIT_SUFFIXES = ("_s", "_rad", "_percent", "_rpm", "_m", "_n", "_hz")
"""Endings of the case summary's keys that hold a number (or null) in a written file."""


def _reject_constant(name: str):
    raise ValueError(f"{name} (a written case file holds strict JSON: an undefined value is null)")


def _read_summary(path: Path, name: str | None = None) -> tuple[dict | None, str | None]:
    """``(summary, None)``, ``(None, None)`` without a file, ``(None, reason)`` for a file that
    fails the checks every written summary passes: strict JSON (no NaN or infinity, which
    :func:`~cpva_mbs.fileio.write_json` writes as null), an object naming the case ``name``
    with a ``status`` of :data:`CASE_STATUSES` and a ``case_key``, and a number or null under
    every key that ends in a unit (``_s``, ``_rad``, ``_percent``, ...)."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None, None
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"{type(exc).__name__}: {exc}"
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except ValueError as exc:
        return None, f"not JSON: {exc}" if isinstance(exc, json.JSONDecodeError) else f"not strict JSON: {exc}"
    if not isinstance(data, dict):
        return None, "not a JSON object"
    if name is not None and data.get("name") != name:
        return None, f"names the case {data.get('name')!r}, not {name!r}"
    if data.get("status") not in CASE_STATUSES or not isinstance(data.get("case_key"), str):
        return None, f"no case status and key (status {data.get('status')!r})"
    for key, value in data.items():
        if key.endswith(_UNIT_SUFFIXES) and not (value is None or (isinstance(value, (int, float, list, dict))
                                                                    and not isinstance(value, bool))):
            return None, f"{key}: expected a number or null, got {value!r}"
    return data, None
