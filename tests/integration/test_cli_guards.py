"""The command line refuses before running what it cannot do well: runs beyond the size
limits, steps above the Nyquist limit, unwritable --out/--cache, windows inside the excitation
ramp; it exits 130 on Ctrl-C naming the partial result, flags
a whirling pendulum and never writes NaN into JSON. Every error is one line, no traceback."""
from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

PM1 = "cirelli_morphologies/pm_order1.toml"


def run_cli(*args, cwd=None, timeout=300):
    env = {k: v for k, v in os.environ.items() if k != "CPVA_MBS_NO_LIMITS"}
    return subprocess.run([sys.executable, "-m", "cpva_mbs", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env=env)


def one_error_line(proc) -> str:
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip() and not line.startswith("cpva-mbs: note:")]
    assert len(lines) == 1, proc.stderr
    return lines[0]


def strict_json(text: str):
    def refuse(constant):
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def edited(models_dir, tmp_path, old, new, name="m.toml", source=PM1):
    text = (models_dir / source).read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


# -- item 3: bounded before running ----------------------------------------------------------
@pytest.mark.parametrize("old, new, words", [
    ("count = 2 ", "count = 1000000000 ", "absorbers[0].count: 1e+09 pendula"),
    ("length = 0.03621 ", "tuning_order = 1e6 ", "integration steps"),
    ("speed_rpm = 875.0", "speed_rpm = 1e7", "1e+07 rpm"),
    ("end_time = 40.0", "end_time = 40.0\nstep = 1e-12", "simulation.step: 4e+13 integration steps"),
])
def test_size_guard_refuses_before_simulating(models_dir, tmp_path, old, new, words):
    model = edited(models_dir, tmp_path, old, new)
    out = tmp_path / "out"
    started = time.perf_counter()
    proc = run_cli("simulate", model, "--out", out, "--no-cache", "--quiet")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert str(model) in line and words in line and "--no-limits" in line
    assert not out.exists()  # refused before anything was simulated or written
    assert time.perf_counter() - started < 60  # (the runs themselves took minutes or exhausted memory)


def test_linear_speeds_guard(models_dir):
    proc = run_cli("linear", models_dir / PM1, "--speeds", "0:1000:100000000", "--no-plots")
    assert proc.returncode == 2
    assert "--speeds: 1e+08 speeds exceed the limit" in one_error_line(proc)


def test_step_above_nyquist_refused_before_simulating(models_dir, tmp_path):
    """Order 4 (the band's top) at 875 rpm needs a sample interval below pi/(4 Omega) = 8.57 ms."""
    out = tmp_path / "out"
    proc = run_cli("simulate", models_dir / PM1, "--out", out, "--end-time", "12", "--step", "0.01", "--no-cache",
                   "--quiet")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert "--step" in line and "Nyquist" in line and f"{math.pi / (4 * 875 * math.pi / 30):.3g} s" in line
    assert "RuntimeWarning" not in proc.stderr and not out.exists()


def test_coarse_step_refused_then_run_with_no_limits(models_dir, tmp_path):
    """8.6 steps per period of order 1 (< 10): refused; --no-limits runs it, with a one-line
    warning instead of Python's raw RuntimeWarning."""
    args = ("simulate", models_dir / PM1, "--out", tmp_path / "out", "--end-time", "12", "--step", "0.008",
            "--no-cache", "--quiet", "--no-plots")
    proc = run_cli(*args)
    assert proc.returncode == 2 and "steps per period" in one_error_line(proc)
    assert not (tmp_path / "out").exists()
    proc = run_cli(*args, "--no-limits")
    assert proc.returncode == 0, proc.stderr
    assert "RuntimeWarning" not in proc.stderr and "cpva_mbs/" not in proc.stderr
    assert "cpva-mbs: warning:" in proc.stderr and "steps per period" in proc.stderr


# -- item 4: errors as one line --------------------------------------------------------------
@pytest.mark.parametrize("where", ["out_file", "out_under_file", "cache_file", "cache_under_file"])
def test_unwritable_out_and_cache_are_one_line_before_simulating(models_dir, tmp_path, where):
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    flag, path = {"out_file": ("--out", a_file), "out_under_file": ("--out", a_file / "sub"),
                  "cache_file": ("--cache", a_file), "cache_under_file": ("--cache", a_file / "sub")}[where]
    out = tmp_path / "out" if flag == "--cache" else path
    proc = run_cli("simulate", models_dir / PM1, "--out", out, "--cache", tmp_path / "cache" if flag == "--out" else path,
                   "--quiet", "--no-plots")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert flag in line and str(path) in line and "is a file" in line
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())  # nothing simulated


# The command line with writes into one folder refused by the OS: EACCES from os.open (a file
# created there) and os.mkdir (a folder created there), what a read-only folder gives a normal
# user. CI runs as root, which writes through the mode bits of a chmod 555 folder, so the
# refusal is injected at the OS-call level instead; the code under test is unchanged.
_READ_ONLY_CLI = """
import errno, os, runpy, sys
read_only = os.path.realpath(sys.argv.pop(1))

def _inside(path):
    return os.path.realpath(os.path.dirname(os.path.abspath(os.fsdecode(path)))) == read_only

def _refuse(path):
    raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), os.fsdecode(path))

_open, _mkdir = os.open, os.mkdir
WRITE = os.O_WRONLY | os.O_RDWR | os.O_CREAT

def guarded_open(path, flags, *args, **kwargs):
    if flags & WRITE and _inside(path):
        _refuse(path)
    return _open(path, flags, *args, **kwargs)

def guarded_mkdir(path, *args, **kwargs):
    if _inside(path):
        _refuse(path)
    return _mkdir(path, *args, **kwargs)

os.open, os.mkdir = guarded_open, guarded_mkdir
sys.argv[0] = "cpva-mbs"
runpy.run_module("cpva_mbs", run_name="__main__", alter_sys=True)
"""


@pytest.mark.parametrize("below", [False, True], ids=["out_read_only", "out_under_read_only"])
def test_read_only_out_is_one_line_before_simulating(models_dir, tmp_path, below):
    """--out in (or below) a folder where writing is refused: exit 2, one line naming --out,
    the path and the OS's reason, nothing simulated or written."""
    read_only = tmp_path / "ro"
    read_only.mkdir()
    out = read_only / "sub" if below else read_only
    env = {k: v for k, v in os.environ.items() if k != "CPVA_MBS_NO_LIMITS"}
    proc = subprocess.run([sys.executable, "-c", _READ_ONLY_CLI, str(read_only), "simulate", str(models_dir / PM1),
                           "--out", str(out), "--no-cache", "--quiet"],
                          capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 2, proc.stderr
    line = one_error_line(proc)
    assert line.startswith("cpva-mbs: error: --out") and str(out) in line and "Permission denied" in line
    assert ("cannot create the folder" if below else "cannot write in the folder") in line
    assert not list(read_only.iterdir())
    if below:
        return
    # the same wrapper with a writable --out runs: the refusal above is the folder's, not the wrapper's
    ok = subprocess.run([sys.executable, "-c", _READ_ONLY_CLI, str(read_only), "simulate", str(models_dir / PM1),
                         "--out", str(tmp_path / "rw"), "--no-cache", "--quiet", "--no-plots", "--end-time", "12"],
                        capture_output=True, text=True, timeout=300, env=env)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "rw" / "pm_order1_summary.json").exists()


class _PtyReader:
    """Drains a pseudo-terminal in a thread (a full pty buffer would block the child's progress
    bar) and collects its text."""

    def __init__(self, fd: int):
        import threading

        self.fd, self.text, self._lock = fd, "", threading.Lock()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            try:
                chunk = os.read(self.fd, 4096)
            except OSError:  # the child closed its side
                return
            if not chunk:
                return
            with self._lock:
                self.text += chunk.decode(errors="replace")

    def wait_for(self, pattern: re.Pattern, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self._lock:
                if pattern.search(self.text):
                    return True
            time.sleep(0.05)
        return False

    def finish(self, timeout: float = 10.0) -> str:
        self._thread.join(timeout)
        with self._lock:
            return self.text


def test_sigint_during_simulate_exits_130_and_names_the_partial_result(models_dir, tmp_path):
    """Ctrl-C while the solver runs: exit 130 (not 3, not an Exudyn message), the result up to
    the interrupt saved and named. stderr is a pseudo-terminal so the progress bar shows when
    the solver has started."""
    import fcntl
    import pty
    import struct
    import termios

    model = edited(models_dir, tmp_path, "end_time = 40.0", "end_time = 4000.0", name="pm_long.toml")
    out = tmp_path / "out"
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))  # tqdm draws nothing 0 wide
    proc = subprocess.Popen([sys.executable, "-m", "cpva_mbs", "simulate", str(model), "--out", str(out),
                             "--no-cache", "--no-plots"], stdout=subprocess.PIPE, stderr=slave, text=True,
                            env={k: v for k, v in os.environ.items() if k != "CPVA_MBS_NO_LIMITS"},
                            # a background job of a non-interactive shell (CI) inherits SIGINT
                            # ignored; a terminal's Ctrl-C reaches a process that has it default
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    os.close(slave)
    reader = _PtyReader(master)
    try:
        # the bar's count of simulated seconds has passed 1 s: the solver is running
        running = reader.wait_for(re.compile(r"\|\s*[1-9]\d*(?:\.\d+)?/4000"), timeout=120)
        assert running and proc.poll() is None, reader.text
        proc.send_signal(signal.SIGINT)
        stdout, _ = proc.communicate(timeout=120)
        err = reader.finish()
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "PyCapsule" not in err and "SolveSystem" not in err
    partial = out / "pm_long_failed.npz"
    reached = re.search(r"cpva-mbs: interrupted: .*interrupted \(Ctrl-C\) at t = ([0-9.]+) s of 4000 s", err)
    assert reached, err
    assert f"partial result saved to {partial}" in err
    run = cm.load_result(partial)
    assert run.meta["status"] == "failed" and 1.0 <= run.time[-1] < 4000
    assert run.time[-1] == pytest.approx(float(reached.group(1)), rel=1e-5)
    assert stdout == ""


def test_misspelt_required_key_is_named(models_dir, tmp_path):
    model = edited(models_dir, tmp_path, "length = 0.03621 ", "lenght = 0.03621 ")
    proc = run_cli("simulate", model, "--quiet")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert f"{model}: absorbers[0].lenght: unknown field; did you mean 'length'?" in line


def test_whirling_pendulum_is_flagged(models_dir, tmp_path):
    """50 N m on the order-1 point masses turns them over their pivots: rc 0 (the run is
    valid), a warning line, and swing_warning / turns_over_pivot in the JSON, consistent with
    the swing stored in the result file."""
    model = edited(models_dir, tmp_path, "amplitudes = [5.698]", "amplitudes = [50.0]")
    out = tmp_path / "out"
    proc = run_cli("simulate", model, "--out", out, "--end-time", "12", "--json", "--no-cache", "--quiet",
                   "--no-plots")
    assert proc.returncode == 0, proc.stderr
    data = strict_json(proc.stdout)
    swing = np.abs(cm.load_result(data["files"]["result"]).swing).max()
    assert swing > math.pi  # independent of the flag: the stored swing passed the top
    assert data["turns_over_pivot"] == int((swing + math.pi) // (2 * math.pi)) >= 1
    assert "turned over its pivot" in data["swing_warning"]
    assert "cpva-mbs: warning: pendulum point_mass[0]" in proc.stderr
    proc = run_cli("simulate", model, "--out", out, "--end-time", "12", "--no-cache", "--quiet", "--no-plots")
    assert proc.returncode == 0 and "warning: pendulum" in proc.stdout  # the table says it too


def test_json_is_strict_with_zero_excitation(models_dir, tmp_path):
    model = edited(models_dir, tmp_path, "amplitudes = [5.698]", "amplitudes = [0.0]")
    out = tmp_path / "out"
    proc = run_cli("simulate", model, "--out", out, "--end-time", "12", "--json", "--no-cache", "--quiet",
                   "--no-plots")
    assert proc.returncode == 0, proc.stderr
    for data in (strict_json(proc.stdout), strict_json((out / "m_summary.json").read_text())):
        assert data["attenuation_percent"] is None and "divides by zero" in data["attenuation_percent_reason"]
        assert data["order_amplitudes"]["1"]["attenuation_percent"] is None
        assert data["swing_warning"] is None and data["turns_over_pivot"] == 0


# -- item 6: quick runs are honest -----------------------------------------------------------
def test_quick_run_inside_the_ramp_is_refused_then_marked(models_dir, tmp_path):
    model = models_dir / "cirelli_morphologies" / "pm_order2.toml"
    out = tmp_path / "out"
    proc = run_cli("simulate", model, "--out", out, "--end-time", "4", "--no-cache", "--quiet", "--no-plots")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert "inside the excitation ramp (0-5 s)" in line and "--allow-ramp-window" in line
    assert not out.exists()
    proc = run_cli("simulate", model, "--out", out, "--end-time", "4", "--no-cache", "--quiet", "--no-plots",
                   "--allow-ramp-window", "--json")
    assert proc.returncode == 0, proc.stderr
    data = strict_json(proc.stdout)
    assert data["window_inside_ramp"] is True and data["window_s"][0] < 5.0 and data["ramp_time_s"] == 5.0
    proc = run_cli("simulate", model, "--out", out, "--end-time", "4", "--no-cache", "--quiet", "--no-plots",
                   "--allow-ramp-window")
    assert re.search(r"%Att \(eq\. 9\) = -?[0-9.]+ % \(window inside the ramp\)", proc.stdout), proc.stdout
    # a window after the ramp is not marked
    proc = run_cli("simulate", model, "--out", out, "--end-time", "10", "--json", "--no-cache", "--quiet",
                   "--no-plots")
    assert proc.returncode == 0 and strict_json(proc.stdout)["window_inside_ramp"] is False


def test_study_quick_run_inside_the_ramp(models_dir, tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(f'[study]\nname = "quick"\n[[cases]]\nmodel = "{models_dir / PM1}"\npaper_percent = 96.0\n')
    out = tmp_path / "out"
    proc = run_cli("study", study, "--out", out, "--end-time", "4", "--quiet", "--no-plots", "--workers", "1")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert "case 'pm_order1'" in line and "inside the excitation ramp" in line and not out.exists()
    proc = run_cli("study", study, "--out", out, "--end-time", "4", "--quiet", "--no-plots", "--workers", "1",
                   "--allow-ramp-window")
    assert proc.returncode == 0, proc.stderr
    case = strict_json((out / "cases" / "pm_order1.json").read_text())
    assert case["window_inside_ramp"] is True
    report = (out / "report.md").read_text()
    row = next(r for r in report.splitlines() if r.startswith("| pm_order1"))
    assert "(window inside the ramp)" in row and "96" in row  # never beside the paper's without the mark
    assert "(window inside the ramp)" in proc.stdout


def test_outdated_result_files_are_removed(tmp_path):
    """A failed run leaves no older complete result beside its _failed.npz, and a complete run
    no older _failed.npz (the folder always shows what the last run produced)."""
    src = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies" / "cs_conv_order1.toml"
    model = tmp_path / "cs.toml"
    text = src.read_text()
    model.write_text(text)
    out = tmp_path / "out"
    out.mkdir()
    (out / "cs_failed.npz").write_bytes(b"old failure")
    args = [sys.executable, "-m", "cpva_mbs", "simulate", str(model), "--out", str(out), "--end-time", "10",
            "--no-plots", "--quiet", "--no-cache"]
    ok = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert (out / "cs.npz").exists() and (out / "cs_summary.json").exists()
    assert not (out / "cs_failed.npz").exists()
    # the same model made to fail at once: penalty contact with an impossible penetration bound
    model.write_text(text.replace('morphology = "roller_slot"',
                                  'morphology = "roller_slot"\ncontact_model = "penalty"\nmax_penetration = 1e-9', 1))
    bad = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert bad.returncode == 3, bad.stderr
    assert "max_penetration" in bad.stderr and (out / "cs_failed.npz").exists()
    assert not (out / "cs.npz").exists() and not (out / "cs_summary.json").exists()
