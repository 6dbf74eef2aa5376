"""The paper's 15-case study (models/cirelli_morphologies/study_15_cases.toml), baselines
included, from an empty cache, on every core of this machine.

Target: <= 20 s wall on this 2-core machine (default contact_model "auto"). Prints each case's solver time, the
study's wall time, the serial reference (the sum of the simulation times, i.e. the same work
on one worker) and the parallel efficiency = serial / (wall x workers).

    python benchmarks/bench_study.py [--quick] [--workers N]
"""
from __future__ import annotations

import os
import tempfile
import time

from _common import MODELS, parser

from cpva_mbs.workflows.studies import load_study, run_study

TARGET_S = 20.0


def main() -> int:
    p = parser(__doc__)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = p.parse_args()
    overrides = {"simulation.end_time": 2.0, "analysis.steady_from": 1.0} if args.quick else {}
    study = load_study(MODELS / "cirelli_morphologies" / "study_15_cases.toml", overrides=overrides)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        run = run_study(study, out, workers=args.workers, progress=False)
        wall = time.perf_counter() - start
    print(f"15-case study{' (quick: 2 s simulated)' if args.quick else ''}, {args.workers} worker(s), "
          f"{os.cpu_count()} CPU(s), empty cache")
    print(f"{'case':<20} {'solver':<18} {'step [s]':>9} {'coords':>6} {'wall [s]':>9} {'%Att':>7}")
    for name, s in run.summaries.items():
        if s.get("status") != "complete":
            print(f"{name:<20} {s.get('status')}: {s.get('error')}")
            continue
        print(f"{name:<20} {s['solver']:<18} {s['step_s']:9.2e} {s['coordinates']:6d} "
              f"{s['case_wall_time_s']:9.2f} {s['attenuation_percent']:7.2f}")
    serial = run.cpu_time_s
    print(f"simulations run: {run.simulated} (15 cases + their distinct baselines)")
    print(f"serial reference (sum of simulation wall times): {serial:.1f} s")
    print(f"study wall: {wall:.1f} s  speed-up {serial / wall:.2f}x  parallel efficiency "
          f"{100 * serial / (wall * args.workers):.0f} %")
    if not args.quick:
        verdict = "met" if wall <= TARGET_S else "NOT met"
        print(f"target <= {TARGET_S:.0f} s wall on 2 cores: {verdict}")
    return 0 if not run.failed else 1


if __name__ == "__main__":
    raise SystemExit(main())
