"""Test helpers for the worker-pool robustness tests (study and optimize): a command run in a
process whose pool reports its workers' pids, and a watch on processes the test did not start."""
from __future__ import annotations

import os
import select
import time

# The command in a process whose pool reports its workers' pids (LocalPool.pids, the pool's own
# record) to a file, one line per new worker: the test finds the workers without /proc or ps.
REPORTING_WORKERS = """
import sys, threading, time
from cpva_mbs.workflows.studies import pool as worker_pool
report = open(sys.argv.pop(1), "a", buffering=1)
init = worker_pool.LocalPool.__init__

def watched(pool, *args, **kwargs):
    init(pool, *args, **kwargs)
    def watch():
        seen = set()
        while True:
            for pid in pool.pids:
                if pid not in seen:
                    seen.add(pid)
                    report.write(f"{pid}\\n")
            time.sleep(0.01)
    threading.Thread(target=watch, daemon=True).start()

worker_pool.LocalPool.__init__ = watched
from cpva_mbs.cli import main
sys.exit(main(sys.argv[1:]))
"""


class Process:
    """A process the test did not start, watched through a pidfd (Linux >= 5.3): readable once
    it has exited, whoever reaps it, so a reused pid cannot be mistaken for it."""

    def __init__(self, pid: int):
        self.pid = pid
        self._fd = os.pidfd_open(pid)

    def alive(self) -> bool:
        return not select.select([self._fd], [], [], 0)[0]

    def __del__(self):
        if hasattr(self, "_fd"):
            os.close(self._fd)


def wait_gone(processes: list[Process], timeout: float) -> list[int]:
    """pids of ``processes`` still running after ``timeout`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and any(p.alive() for p in processes):
        time.sleep(0.05)
    return [p.pid for p in processes if p.alive()]
