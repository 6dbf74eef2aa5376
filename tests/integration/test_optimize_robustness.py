"""``cpva-mbs optimize`` under signals: SIGINT and SIGTERM exit 130 and write the designs
evaluated so far (``optimization.json``, ``"partial": true``), no pool worker outlives the
optimiser (also when it is killed with SIGKILL), and the same search run again reuses every
cached grid run.

The runs caught in flight are point-mass runs of 100 s simulated (under 1 s of work each) on
a 2-speed grid with 2 workers, started through the command line so that the optimiser's
process can be signalled from outside as a user would.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.workflows.studies.optimize import optimize_design
from tests.helpers.worker_processes import REPORTING_WORKERS, Process, wait_gone

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODEL = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies" / "pm_order1.toml"
VARY = ("absorbers.0.length", 0.03, 0.04)
SPEEDS = (800.0, 900.0)
END_TIME = 100.0

def _start(tmp_path: Path, out: Path) -> tuple[subprocess.Popen, Path]:
    report = tmp_path / "worker_pids.txt"
    report.write_text("")
    path, low, high = VARY
    proc = subprocess.Popen([sys.executable, "-c", REPORTING_WORKERS, str(report), "optimize", str(MODEL),
                             "--vary", f"{path}={low}:{high}", "--speeds", f"{SPEEDS[0]:g}:{SPEEDS[1]:g}:2",
                             "--end-time", f"{END_TIME:g}", "--budget", "20", "--workers", "2", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            # SIGINT at its default, as from a terminal: a parent that ignores it (a
                            # test worker after some library set it so, nohup) passes SIG_IGN on, and
                            # Python then never raises KeyboardInterrupt
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    return proc, report


def _workers(proc: subprocess.Popen, report: Path, count: int = 2, timeout: float = 30.0) -> list[Process]:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert proc.poll() is None, f"the optimiser ended early: {proc.stderr.read()}"
        pids = report.read_text().split()
        if len(pids) >= count:
            return [Process(int(pid)) for pid in pids[:count]]
        time.sleep(0.02)
    raise AssertionError("the pool's workers did not appear")


def _wait_for_points(proc: subprocess.Popen, cache: Path, count: int, timeout: float = 60.0) -> None:
    """Until ``count`` grid runs are cached (a worker writes each before the search records it)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert proc.poll() is None, f"the optimiser ended early: {proc.stderr.read()}"
        if len(list(cache.glob("*.point.json"))) >= count:
            return
        time.sleep(0.02)
    raise AssertionError(f"fewer than {count} grid runs were cached")


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_an_interrupt_writes_the_partial_history_stops_the_workers_and_a_rerun_reuses_it(tmp_path, signum):
    """SIGTERM and SIGINT both exit 130 with one line naming the partial file, the workers are
    gone, and the same search run again finds every grid run of the designs already evaluated
    in the cache (none is simulated again)."""
    out = tmp_path / "out"
    proc, report = _start(tmp_path, out)
    workers = _workers(proc, report)
    # a run of the second design is cached: the start design is in the history, the search goes on
    _wait_for_points(proc, out / "results", len(SPEEDS) + 1)
    os.kill(proc.pid, signum)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err and str(out / "optimization.json") in err
    assert not wait_gone(workers, 3.0), "a worker outlived the optimiser"
    written = json.loads((out / "optimization.json").read_text())
    assert written["partial"] is True
    history = written["history"]
    assert len(history) >= 1 and written["start"] == history[0]
    assert all(e["runs"] == len(SPEEDS) and e["cached_runs"] == 0 for e in history)
    assert written["best"]["objective"] == max(e["objective"] for e in history)
    if signum != signal.SIGTERM:
        return
    # the same search (the command's arguments), its first evaluations: every run from the cache
    path, low, high = VARY
    again = optimize_design(cm.load_model(MODEL), {path: (low, high)}, list(SPEEDS), [1.0], end_time=END_TIME,
                            max_evaluations=len(history), cache=out / "results", measure_noise=False)
    assert [e.values for e in again.history] == [e["values"] for e in history]
    assert all(p.cached for e in again.history for p in e.points), "a rerun simulated a cached grid run again"
    assert [e.objective for e in again.history] == pytest.approx([e["objective"] for e in history], abs=1e-9)


def test_the_workers_die_with_a_killed_optimiser_and_its_finished_designs_stay_written(tmp_path):
    """SIGKILL of the optimiser's process: both pool workers exit with it (else, reparented to
    PID 1, they would hold the caller's pipes open), and optimization.json, rewritten after each
    design, holds the designs finished before the kill."""
    out = tmp_path / "out"
    proc, report = _start(tmp_path, out)
    workers = _workers(proc, report)
    _wait_for_points(proc, out / "results", len(SPEEDS) + 1)  # the start design is finished
    end = time.monotonic() + 10.0
    while not (out / "optimization.json").exists() and time.monotonic() < end:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    assert not wait_gone(workers, 5.0), "a worker outlived the killed optimiser"
    written = json.loads((out / "optimization.json").read_text())
    assert written["partial"] is True and len(written["history"]) >= 1
    assert written["start"] == written["history"][0] and written["start"]["runs"] == len(SPEEDS)
