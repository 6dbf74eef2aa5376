"""The shipped operating map (models/operating_range/study_map_order1.toml): the paper's five
order-1 absorbers on 12 speeds x 4 loads = 240 steady cases, their 48 baselines shared, from
an empty cache, on every core of this machine.

Target: <= 180 s wall on this 2-core machine. Prints the study's wall
time, the serial reference (the sum of the simulation wall times, i.e. the same work on one
worker), the speed-up and parallel efficiency = serial / (wall x workers), and the map's
summary per design.

    python benchmarks/bench_map.py [--quick] [--workers N]
"""
from __future__ import annotations

import os
import tempfile
import time

from _common import MODELS, parser

from cpva_mbs.workflows.studies import load_study, run_study, write_report

TARGET_S = 180.0


def main() -> int:
    p = parser(__doc__)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = p.parse_args()
    overrides = {"simulation.end_time": 3.0, "analysis.steady_from": 2.0, "excitation.ramp_time": 1.0} if args.quick else {}
    study = load_study(MODELS / "operating_range" / "study_map_order1.toml", overrides=overrides)
    if args.quick:  # the grid's corners at full load: 10 cases
        grid = study.operating_map
        study = study.map_subset(speed_rpm=(grid.speed_rpm[0], grid.speed_rpm[-1]), load=(grid.load[-1],))
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        run = run_study(study, out, workers=args.workers, progress=False)
        wall = time.perf_counter() - start
        start = time.perf_counter()
        write_report(run)  # contour figures, map.csv, report.md / .html
        report_wall = time.perf_counter() - start
        text = open(os.path.join(out, "report.md"), encoding="utf-8").read()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"operating map{' (quick: 10 cases, 3 s simulated)' if args.quick else ''}: {len(study.cases)} cases, "
          f"{args.workers} worker(s), {os.cpu_count()} CPU(s), empty cache, load average {load:.2f}")
    statuses = [s.get("status") for s in run.summaries.values()]
    saturated = sum(1 for s in run.summaries.values() if (s.get("violation") or {}).get("condition"))
    print(f"complete {statuses.count('complete')}, stopped at a swing limit {saturated}, "
          f"other {len(statuses) - statuses.count('complete') - saturated}")
    serial = run.cpu_time_s
    print(f"simulations run: {run.simulated} (cases + their distinct baselines)")
    print(f"serial reference (sum of simulation wall times): {serial:.1f} s")
    print(f"study wall: {wall:.1f} s  speed-up {serial / wall:.2f}x  parallel efficiency "
          f"{100 * serial / (wall * args.workers):.0f} %")
    print(f"report (figures, map.csv): {report_wall:.1f} s; total {wall + report_wall:.1f} s")
    start = text.find("## Operating map")
    print(text[start:text.find("![", start)].strip())
    if not args.quick:
        verdict = "met" if wall + report_wall <= TARGET_S else "NOT met"
        print(f"target <= {TARGET_S:.0f} s wall on 2 cores: {verdict}")
    failed = [n for n, s in run.summaries.items()
              if s.get("status") != "complete" and not (s.get("violation") or {}).get("condition")]
    return 0 if not failed else 1


if __name__ == "__main__":
    raise SystemExit(main())
