"""The shipped Monte-Carlo tolerance study (models/robust_design/study_mc_cs_conv_order1.toml):
200 samples of the paper's convergent CS absorber for order 1, all 8 pendula simulated, each with
its own slot radius, roller wear, mass, inertia and angular position; rolling contact model,
10 s runs. From an empty cache, on every core of this machine.

Target: <= 300 s wall on this 2-core machine for the 200 samples. Prints
the study's wall time, the serial reference (the sum of the simulation wall times, i.e. the same
work on one worker), the speed-up and parallel efficiency = serial / (wall x workers), and the
report's distribution, yield and sensitivity ranking.

    python benchmarks/bench_monte_carlo.py [--quick] [--workers N] [--samples N]
"""
from __future__ import annotations

import dataclasses
import os
import tempfile
import time

from _common import MODELS, parser

from cpva_mbs.workflows.studies import load_study, run_study, write_report

TARGET_S = 300.0
QUICK_SAMPLES = 6


def main() -> int:
    p = parser(__doc__)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--samples", type=int, default=None, help="run only the first N samples (and the nominal)")
    args = p.parse_args()
    overrides = {"simulation.end_time": 3.0, "analysis.steady_from": 1.5, "excitation.ramp_time": 0.5} if args.quick else {}
    study = load_study(MODELS / "robust_design" / "study_mc_cs_conv_order1.toml", overrides=overrides)
    samples = QUICK_SAMPLES if args.quick else args.samples
    if samples is not None:  # the nominal case and the first samples (their draws are the full study's)
        study = dataclasses.replace(study, cases=study.cases[: samples + 1])
    n = len(study.cases) - 1
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        run = run_study(study, out, workers=args.workers, progress=False)
        wall = time.perf_counter() - start
        start = time.perf_counter()
        write_report(run)  # histograms, monte_carlo.csv, report.md / .html
        report_wall = time.perf_counter() - start
        text = open(os.path.join(out, "report.md"), encoding="utf-8").read()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"monte carlo{' (quick: 3 s simulated)' if args.quick else ''}: {n} samples + the nominal, "
          f"{args.workers} worker(s), {os.cpu_count()} CPU(s), empty cache, load average {load:.2f}")
    statuses = [s.get("status") for s in run.summaries.values()]
    print(f"complete {statuses.count('complete')} of {len(statuses)}")
    serial = run.cpu_time_s
    print(f"simulations run: {run.simulated} (cases + their baseline)")
    print(f"serial reference (sum of simulation wall times): {serial:.1f} s")
    print(f"study wall: {wall:.1f} s  speed-up {serial / wall:.2f}x  parallel efficiency "
          f"{100 * serial / (wall * args.workers):.0f} %")
    print(f"report (figure, monte_carlo.csv): {report_wall:.1f} s; total {wall + report_wall:.1f} s")
    if not args.quick and n < 200:  # the per-sample wall, the nominal and baseline counted once
        per = (wall - 2 * serial / max(run.simulated, 1)) / max(n, 1)
        print(f"extrapolated to 200 samples: {2 * serial / max(run.simulated, 1) + 200 * per:.0f} s wall")
    start = text.find("## Tolerances by Monte-Carlo")
    print(text[start:text.find("A linear regression", start) if "A linear regression" in text else text.find("![", start)].strip())
    if not args.quick and n == 200:
        verdict = "met" if wall + report_wall <= TARGET_S else "NOT met"
        print(f"target <= {TARGET_S:.0f} s wall on 2 cores: {verdict}")
    return 0 if statuses.count("complete") == len(statuses) else 1


if __name__ == "__main__":
    raise SystemExit(main())
