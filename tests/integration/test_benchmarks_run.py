"""Every benchmark script runs (quickly, ``--quick``) and prints its ratio(s) against the
reference it measures in the same process: each ratio parses, and is finite and > 0 (a
division by a zero or failed reference run shows as 0, inf or nan). Timing itself is not
asserted: the machine's load decides it."""
from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

BENCHMARKS = sorted((Path(__file__).resolve().parents[2] / "benchmarks").glob("bench_*.py"))

_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?|nan|inf"
NUM = f"({_NUMBER})"  # captured
ANY = f"(?:{_NUMBER})"  # not captured


def _roller_sizing(out: str) -> list[float]:
    """k of the sized rollers / the paper's k, from the 'dev' column (k/k_paper - 1, in %)."""
    rows = re.findall(rf"^cs_\w+\s+\d\s+\d\s+.*?\s{NUM}\s+{NUM}%\s", out, flags=re.M)
    return [1.0 + float(dev) / 100.0 for _, dev in rows]


# Per script: a function of its stdout giving the ratios printed in --quick mode, and how many
# there are (a row that silently disappears fails too).
RATIOS = {
    # wall at 25 frames/s / wall at 12.5 frames/s, same excerpt
    "bench_animate": (lambda out: re.findall(rf"wall ratio \(full / half frame rate\): {NUM}", out), 1),
    # reference (penalty hand-over) wall / auto wall, and auto / rolling per simulated second:
    # three scenarios and the paper's CS case
    "bench_contact_events": (lambda out: re.findall(rf"ratio reference / auto {NUM}   auto / rolling per simulated s {NUM}",
                                                    out), 4),
    # wall at the default step / wall at half the step
    "bench_dmf": (lambda out: re.findall(rf"wall ratio \(step / half step\): {NUM}", out), 1),
    # solve_ivp's wall / Exudyn's, same equations and grid
    "bench_point_mass": (lambda out: re.findall(rf"ratio {NUM}x \(target", out), 1),
    # wall / the factor-1 reference's wall (last column), 2 cases x 2 factors
    "bench_roller_mass": (lambda out: re.findall(rf"^cs_\w+(?:\s+{ANY}){{5}}\s+{NUM}$", out, flags=re.M), 4),
    # k / paper k, 8 roller groups
    "bench_roller_sizing": (_roller_sizing, 8),
    # penalty / rolling wall and CPU time, at h and h/2
    "bench_roller_slot": (lambda out: re.findall(rf"at h: +{NUM} \({NUM}\) +at h/2: +{NUM} \({NUM}\)", out), 1),
    "bench_startup": (lambda out: re.findall(rf"wall ratio \(step / half step\): {NUM}", out), 1),
    # CS run-up wall / the same CS rotor at constant speed for the same time
    "bench_run_up": (lambda out: re.findall(rf"wall ratio \(run-up / constant speed\): {NUM}", out), 1),
    # serial work / map wall (speed-up), and the parallel efficiency
    "bench_map": (lambda out: re.findall(rf"speed-up {NUM}x +parallel efficiency {NUM} %", out), 1),
    # serial work / Monte-Carlo wall (speed-up), and the parallel efficiency
    "bench_monte_carlo": (lambda out: re.findall(rf"speed-up {NUM}x +parallel efficiency {NUM} %", out), 1),
    # serial work / study wall (speed-up), and the parallel efficiency
    "bench_rattle_study": (lambda out: re.findall(rf"speed-up {NUM}x +parallel efficiency {NUM} %", out), 1),
    "bench_study": (lambda out: re.findall(rf"speed-up {NUM}x +parallel efficiency {NUM} %", out), 1),
    # 8 CS pendula with contact events / the driveline without absorbers, start and stop
    "bench_start_stop": (lambda out: re.findall(rf"wall ratio \(8 CS pendula / no absorber\) {NUM}", out), 2),
    # python mass matrix / eliminated ODE (6 cases), constraint model / cpva_mbs (2 lines)
    "bench_trapezoidal": (lambda out: re.findall(rf"ratio {NUM}x", out), 8),
}


def _flat(found) -> list[float]:
    values = []
    for item in found:
        values.extend(float(v) for v in (item if isinstance(item, tuple) else (item,)))
    return values


# bench_trapezoidal: 11 s alone, 24 s measured beside other work on the 2 cores
SLOW = {"bench_trapezoidal"}


@pytest.mark.parametrize("script", [pytest.param(p, marks=pytest.mark.slow) if p.stem in SLOW else p
                                    for p in BENCHMARKS], ids=[p.stem for p in BENCHMARKS])
def test_benchmark_script_prints_finite_positive_ratios(script):
    assert script.stem in RATIOS, f"{script.name}: say in this test which ratio it prints"
    proc = subprocess.run([sys.executable, str(script), "--quick"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    parse, count = RATIOS[script.stem]
    found = parse(proc.stdout)
    assert len(found) == count, proc.stdout
    ratios = _flat(found)
    assert ratios and all(math.isfinite(r) and r > 0 for r in ratios), (ratios, proc.stdout)
    assert "wall" in proc.stdout


def test_there_are_benchmarks():
    assert BENCHMARKS
