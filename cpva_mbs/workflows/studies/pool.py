"""The processes a study runs on: a local pool that survives its workers, or a Dask cluster.

:class:`LocalPool` runs each task on one worker process at a time, so when a worker dies
(killed, out of memory, a crash in native code) only its task fails, with
:class:`WorkerDied`, and a fresh worker takes its place. Its workers die with the process
that started them and ignore Ctrl-C; :func:`sigterm_as_interrupt` makes SIGTERM stop a run
like Ctrl-C. :func:`make_executor` builds the executor a study (or the design optimiser)
submits to: a :class:`LocalPool`, or Dask's ``Client.get_executor()`` on a cluster (a
``LocalCluster`` when no scheduler is given). The worker counts a run may ask for and starts
are :func:`check_workers` and :func:`effective_workers`.
"""
from __future__ import annotations

import collections
import concurrent.futures as cf
import multiprocessing as mp
import multiprocessing.connection as mp_connection
import os
import signal
import sys
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Iterator

from cpva_mbs.core.errors import CpvaError, ModelError

MAX_WORKERS = 256
"""Most worker processes a study may ask for (``--workers``); more is refused as bad input.
Whatever is asked, a local run uses at most one worker per CPU and per task."""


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
    (:func:`~cpva_mbs.workflows.studies.runner.run_study` calls :meth:`replenish` at least every second).
    With ``spawn`` or ``forkserver`` the pool's thread replaces it at once.

    Chosen over loky and Dask (2 cores): starts in 0.02 s vs 1.9/2.0 s, 9-case study 0.4 vs 2.5/6.5 s; a dead loky worker fails all.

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


def is_worker_death(exc: BaseException) -> bool:
    """A local worker that died, or a Dask worker lost (``KilledWorker`` after Dask's retries)."""
    return isinstance(exc, WorkerDied) or type(exc).__name__ in ("KilledWorker", "BrokenProcessPool")


def worker_error(exc: BaseException) -> str:
    """The one-line error a task whose future raised ``exc`` is recorded with."""
    if isinstance(exc, WorkerDied):
        return str(exc)
    if is_worker_death(exc):
        return f"worker died ({type(exc).__name__}: {exc})"
    return f"worker: {type(exc).__name__}: {exc}"
