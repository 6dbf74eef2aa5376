"""A study survives its workers, and its names and files are safe.

Every run here is a point-mass (or one short roller-slot) case of a few simulated seconds;
the runs that must be caught in flight use one 300 s point-mass case (about 2 s of work),
started through the command line so that its worker processes can be killed from outside.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.fileio import atomic_open
from cpva_mbs.workflows.studies import ResultCache, load_study, run_study, write_report
from cpva_mbs.workflows.studies.spec import Study, slug
from tests.helpers.worker_processes import REPORTING_WORKERS, Process, wait_gone

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODELS = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies"
QUICK = '{ "simulation.end_time" = 3.0, "analysis.steady_from" = 1.5, "excitation.ramp_time" = 0.5 }'


def _write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    return path


def _quick_study(tmp_path: Path, *cases: tuple[str, str], name: str = "robust", extra: str = "") -> Path:
    """A study of ``(case name, model file)`` pairs, 3 s runs."""
    body = "".join(f'\n[[cases]]\nmodel = "{MODELS / model}"\nname = "{case}"\nfigures = ["order 1"]\n'
                   for case, model in cases)
    return _write(tmp_path / f"{name}.toml", f'[study]\nname = "{name}"\noverrides = {QUICK}\n' + body + extra)


def _slow_study(tmp_path: Path, name: str = "slow") -> Path:
    """One case long enough (300 s simulated, ~2 s of work) to be caught in flight, one quick."""
    return _write(tmp_path / f"{name}.toml", f"""
        [study]
        name = "{name}"
        overrides = {{ "analysis.steady_from" = 1.5, "excitation.ramp_time" = 0.5 }}
        [[cases]]
        model = "{MODELS / 'pm_order1.toml'}"
        name = "slow"
        overrides = {{ "simulation.end_time" = 300.0 }}
        [[cases]]
        model = "{MODELS / 'pm_order2.toml'}"
        name = "fast"
        overrides = {{ "simulation.end_time" = 3.0 }}
    """)


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cpva_mbs", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


class _Study:
    """The study command running in the background; ``workers`` are its pool's pids."""

    def __init__(self, tmp_path: Path, *args: str):
        self.report = tmp_path / "worker_pids.txt"
        self.report.write_text("")
        self.proc = subprocess.Popen([sys.executable, "-c", REPORTING_WORKERS, str(self.report), *args],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    def first_worker(self, timeout: float = 30.0) -> "Process":
        """The first worker process the study's pool starts (watched from then on)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            assert self.proc.poll() is None, f"the study ended early: {self.proc.stderr.read()}"
            pids = self.report.read_text().split()
            if pids:
                return Process(int(pids[0]))
            time.sleep(0.02)
        raise AssertionError("no worker process appeared")


def test_worker_count_is_bounded_and_capped(tmp_path):
    """``--workers 100000``: one line and exit 2 before anything starts (no process forked); the
    API refuses it too; a large request is cut to the CPUs and tasks."""
    path = _quick_study(tmp_path, ("pm1", "pm_order1.toml"))
    proc = _cli("study", str(path), "--out", str(tmp_path / "never"), "--workers", "100000")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "--workers" in proc.stderr and "at most 256" in proc.stderr and "100000" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "never").exists()
    with pytest.raises(ModelError, match="at most 256"):
        run_study(load_study(path), tmp_path / "api", workers=257, progress=False)
    run = run_study(load_study(path), tmp_path / "api", workers=200, progress=False)
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert run.failed == [] and run.simulated == 2  # the case and its baseline
    assert run.workers == min(cpus, 2)  # never more workers than CPUs or simulations to run


def test_a_killed_worker_fails_only_its_case(tmp_path):
    """kill -9 of the worker running a case: that case fails with "worker died", a fresh
    worker runs the rest, the report is written, exit 3 (no BrokenProcessPool traceback)."""
    out = tmp_path / "out"
    study = _Study(tmp_path, "study", str(_slow_study(tmp_path)), "--out", str(out), "--workers", "1", "--quiet")
    proc, worker = study.proc, study.first_worker()  # one worker, longest task first: it runs "slow"
    time.sleep(0.3)
    os.kill(worker.pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 3, err
    assert "Traceback" not in err and "slow" in err
    slow = json.loads((out / "cases" / "slow.json").read_text())
    assert slow["status"] == "failed"
    assert "worker died" in slow["error"] and f"pid {worker.pid}" in slow["error"] and "SIGKILL" in slow["error"]
    fast = json.loads((out / "cases" / "fast.json").read_text())
    assert fast["status"] == "complete" and 0.0 < fast["attenuation_percent"] <= 100.0
    report = (out / "report.md").read_text()
    assert "Failed cases" in report and "worker died" in report
    assert not wait_gone([worker], 1.0)
    assert len(study.report.read_text().split()) == 2  # a fresh worker ran "fast"


def test_workers_exit_when_the_study_process_is_killed(tmp_path):
    """SIGKILL of the study's own process: its workers exit with it (else they would idle, ~170 MB
    each)."""
    study = _Study(tmp_path, "study", str(_slow_study(tmp_path)), "--out", str(tmp_path / "out"), "--workers", "1",
                   "--quiet")
    proc, worker = study.proc, study.first_worker()
    time.sleep(0.3)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    assert not wait_gone([worker], 5.0), "the worker outlived the study's process"


def test_sigterm_stops_like_ctrl_c_and_keeps_the_cache(tmp_path):
    """SIGTERM of the study's process: the workers stop at once, exit 130 with one line saying
    where the finished work is, and what was finished before is intact and reused."""
    out = tmp_path / "out"
    first = _cli("study", str(_quick_study(tmp_path, ("fast", "pm_order2.toml"), name="slow")), "--out", str(out),
                 "--quiet", "--no-plots")
    assert first.returncode == 0, first.stderr
    done = json.loads((out / "cases" / "fast.json").read_text())
    study = _Study(tmp_path, "study", str(_slow_study(tmp_path)), "--out", str(out), "--workers", "1", "--quiet",
                   "--no-plots")
    proc, worker = study.proc, study.first_worker()
    time.sleep(0.3)
    started = time.monotonic()
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert time.monotonic() - started < 10.0  # not after the 300 s case had finished
    assert "Traceback" not in err and "interrupted" in err and str(out / "results") in err
    assert not wait_gone([worker], 3.0), "a worker outlived the interrupt"
    store = ResultCache(out / "results")
    for key in (done["case_key"], done["baseline_key"]):
        assert store.check(key) == ("ok", None)
    again = run_study(load_study(_quick_study(tmp_path, ("fast", "pm_order2.toml"), name="slow")), out,
                      workers=1, progress=False)
    assert again.simulated == 0 and again.summaries["fast"]["reused"]
    assert not list(out.rglob("*.tmp"))  # whatever the stopped worker was writing is swept


# -- item 2: names -----------------------------------------------------------------------------
def test_case_names_that_share_a_file_are_refused_naming_both(tmp_path):
    for first, second in (("a b", "a_b"), ("Case", "case"), ("x/y", "x_y")):
        path = _quick_study(tmp_path, (first, "pm_order1.toml"), (second, "pm_order2.toml"))
        with pytest.raises(ModelError) as info:
            load_study(path)
        message = str(info.value)
        if "/" in first:  # a path is refused as such, before any collision
            assert repr(first) in message and "not a path" in message
            continue
        assert repr(first) in message and repr(second) in message and f"cases/{slug(first)}.json" in message
    # Built in code, the runner refuses them too, before running anything.
    ok = load_study(_quick_study(tmp_path, ("a b", "pm_order1.toml"), ("c", "pm_order2.toml")))
    clash = Study("clash", "clash", [ok.cases[0], type(ok.cases[1])("a_b", ok.cases[1].spec, ok.cases[1].source)])
    with pytest.raises(ModelError, match="'a b'.*'a_b'"):
        run_study(clash, tmp_path / "clash", workers=1, progress=False)
    assert not (tmp_path / "clash").exists()


def test_study_and_case_names_stay_inside_the_output_root(tmp_path):
    """A study or case name such as ``"../../escape"`` cannot write outside results/."""
    for bad in ("../../escape", "/tmp/abs", "..", "a\\b"):
        text = f'[study]\nname = {json.dumps(bad)}\noverrides = {QUICK}\n[[cases]]\nmodel = "{MODELS / "pm_order1.toml"}"\n'
        path = _write(tmp_path / "bad.toml", text)
        with pytest.raises(ModelError) as info:
            load_study(path)
        assert "study.name" in str(info.value) and "not a path" in str(info.value)
    root = (tmp_path / "root").resolve()
    for name in ("..", ".", "../x", "a/../../b", ".hidden", "C:\\x", "~", "*", "é ü", "", "-"):
        stem = slug(name)
        assert stem not in ("", ".", "..") and not stem.startswith(".")
        assert (root / stem).resolve().parent == root, name
    # Without --out the folder is results/<slug(name)>, under the working directory.
    work = tmp_path / "work"
    (work / "sub").mkdir(parents=True)
    path = _write(work / "sub" / "s.toml",
                  f'[study]\nname = "my study: v1"\noverrides = {QUICK}\n[[cases]]\nmodel = "{MODELS / "pm_order1.toml"}"\n')
    proc = _cli("study", str(path), "--quiet", "--no-plots", "--workers", "1", cwd=work)
    assert proc.returncode == 0, proc.stderr
    assert (work / "results" / "my_study_v1" / "report.md").exists()
    assert sorted(p.name for p in work.iterdir()) == ["results", "sub"]


# -- item 2: files -----------------------------------------------------------------------------
def _flip_byte(path: Path, where: float = 0.5) -> None:
    data = bytearray(path.read_bytes())
    data[int(len(data) * where)] ^= 0xFF
    path.write_bytes(bytes(data))


def test_a_damaged_cache_file_is_simulated_again_and_named(tmp_path):
    """A cache file with a corrupt body fails the content check (not only the header's): it is
    simulated again and named, and the rerun does not fail with "missing from the cache"."""
    path = _quick_study(tmp_path, ("pm1", "pm_order1.toml"))
    out = tmp_path / "out"
    first = run_study(load_study(path), out, workers=1, progress=False)
    assert first.failed == []
    summary = first.summaries["pm1"]
    store = ResultCache(out / "results")
    case_file, base_file = store.path(summary["case_key"]), store.path(summary["baseline_key"])
    _flip_byte(case_file)  # inside the arrays: the header still reads
    base_file.write_bytes(base_file.read_bytes()[: base_file.stat().st_size // 2])  # truncated
    assert store.check(summary["case_key"])[0] == "damaged" and store.check(summary["baseline_key"])[0] == "damaged"
    (out / "cases" / "pm1.json").unlink()  # the case must be analysed again
    lines: list[str] = []
    second = run_study(load_study(path), out, workers=1, progress=False, log=lines.append)
    assert second.failed == [] and second.simulated == 2
    again = second.summaries["pm1"]
    assert again["attenuation_percent"] == pytest.approx(summary["attenuation_percent"], rel=1e-12)
    repairs = again["repairs"]
    assert any(r.startswith("re-simulated: cache file damaged") and str(case_file) in r for r in repairs)
    assert any(r.startswith("baseline re-simulated: cache file damaged") and str(base_file) in r for r in repairs)
    assert any("cache file damaged" in line for line in lines)
    assert store.check(summary["case_key"]) == ("ok", None) and store.check(summary["baseline_key"]) == ("ok", None)
    report = write_report(second, figures=False)["markdown"].read_text()
    assert "Repaired files" in report and str(case_file) in report
    third = run_study(load_study(path), out, workers=1, progress=False)
    assert third.simulated == 0 and "repairs" not in third.summaries["pm1"]


def test_a_truncated_curves_file_is_regenerated(tmp_path):
    """A truncated ``cases/<name>_curves.npz`` is regenerated: ``write_report`` does not crash
    (BadZipFile) on the rerun."""
    path = _quick_study(tmp_path, ("pm1", "pm_order1.toml"), ("pm2", "pm_order2.toml"))
    out = tmp_path / "out"
    run_study(load_study(path), out, workers=1, progress=False)
    curves = out / "cases" / "pm1_curves.npz"
    with np.load(curves) as c:
        original = {k: c[k] for k in c.files}
    curves.write_bytes(curves.read_bytes()[: curves.stat().st_size // 3])
    proc = _cli("study", str(path), "--out", str(out), "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "re-analysed: curves file damaged" in proc.stderr
    with np.load(curves) as c:
        assert sorted(c.files) == sorted(original)
        for k, v in original.items():
            np.testing.assert_array_equal(c[k], v)
    report = (out / "report.md").read_text()
    assert "Repaired files" in report and str(curves) in report
    assert (out / "figures" / "order_1.png").stat().st_size > 10_000
    # An unreadable case file is healed the same way.
    (out / "cases" / "pm2.json").write_text('{"name": "pm2", "status": "comp')
    run = run_study(load_study(path), out, workers=1, progress=False)
    assert run.failed == [] and run.simulated == 0
    assert any(r.startswith("re-analysed: case file damaged") for r in run.summaries["pm2"]["repairs"])
    assert json.loads((out / "cases" / "pm2.json").read_text())["status"] == "complete"


def test_stale_tmp_and_outdated_files_are_removed(tmp_path):
    """A case that failed, then succeeds, then fails again: a SIGKILLed writer's .tmp files and
    the outdated partial result go when it succeeds, its old curves when it fails; the
    temporary file of a writer still alive is kept."""
    cs = MODELS / "cs_conv_order1.toml"
    strict = '{ "absorbers.0.max_penetration" = 1e-9, "absorbers.0.contact_model" = "penalty" }'

    def study(overrides: str) -> Path:
        return _write(tmp_path / "cs.toml", f"""
            [study]
            name = "cs"
            overrides = {QUICK}
            [[cases]]
            model = "{cs}"
            name = "x"
            overrides = {overrides}
        """)

    out = tmp_path / "out"
    cases, results = out / "cases", out / "results"
    failing = run_study(load_study(study(strict)), out, workers=1, progress=False)
    assert failing.failed == ["x"] and "penetration" in failing.summaries["x"]["error"]
    failed_key = failing.summaries["x"]["case_key"]
    partial = results / f"{failed_key}_failed.npz"
    assert partial.exists()
    # A writer killed mid-write (SIGKILL) leaves temporary files beside a case file and a cache file.
    base_key = failing.summaries["x"]["baseline_key"]
    killer = textwrap.dedent(f"""
        import os, signal
        from cpva_mbs.core.fileio import atomic_open
        a = atomic_open({str(cases / 'x_curves.npz')!r}, "wb"); a.__enter__().write(b"half")
        b = atomic_open({str(results / f'{base_key}.npz')!r}, "wb"); b.__enter__().write(b"half")
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    subprocess.run([sys.executable, "-c", killer], check=False, timeout=60)
    dead = sorted(cases.glob(".x_curves.npz.*.tmp")) + sorted(results.glob(f".{base_key}.npz.*.tmp"))
    assert len(dead) == 2
    untagged = cases / ".x.json.oldformat.tmp"  # from a version before the writer's tag, hours old
    untagged.write_text("half")
    os.utime(untagged, (time.time() - 7200, time.time() - 7200))
    with pytest.raises(RuntimeError, match="writer still busy"):
        with atomic_open(cases / "x.json") as fh:  # a live writer: this very process
            fh.write("partial")
            live = [p for p in cases.glob(".x.json.*.tmp") if p != untagged]
            working = run_study(load_study(study("{}")), out, workers=1, progress=False)
            assert live and all(p.exists() for p in live)
            raise RuntimeError("writer still busy")
    assert working.failed == [], working.summaries["x"].get("error")
    assert not partial.exists()  # the failed content's partial result
    assert not any(p.exists() for p in dead) and not untagged.exists()
    assert (cases / "x_curves.npz").exists()
    failing_again = run_study(load_study(study(strict)), out, workers=1, progress=False)
    assert failing_again.failed == ["x"]
    assert not (cases / "x_curves.npz").exists()  # the earlier success's curves are outdated
    assert json.loads((cases / "x.json").read_text())["status"] == "failed"
    assert partial.exists()  # this failure's partial result
