"""The 20-case start/stop rattle study (models/zeng_dmf_startup/study_start_stop_rattle.toml:
idle speed x pendulum count x gravity on or off, the CS absorber on the DMF secondary through
start, idle, key-off and run-down, 6 s each) from an empty cache, on every core of this machine.

Target: <= 5 min wall on this 2-core machine. Prints each case's wall and its impacts, the
study's wall, the serial reference (the sum of the case walls, i.e. the same work on one
worker), the speed-up serial / wall and the parallel efficiency = serial / (wall x workers).

    python benchmarks/bench_rattle_study.py [--quick] [--workers N]
"""
from __future__ import annotations

import dataclasses
import os
import tempfile
import time

from _common import MODELS, load_avg, parser

from cpva_mbs.workflows.studies import load_study, run_study

TARGET_S = 300.0


def main() -> int:
    p = parser(__doc__)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = p.parse_args()
    # --quick: the first two cases, 0.8 s (cranking and a key-off at 0.6 s)
    overrides = ({"simulation.end_time": 0.8, "rotor.stop.key_off_time": 0.6, "analysis.phases": [0.2, 0.4]}
                 if args.quick else {})
    study = load_study(MODELS / "zeng_dmf_startup" / "study_start_stop_rattle.toml", overrides=overrides)
    if args.quick:
        study = dataclasses.replace(study, cases=study.cases[:2], options={**study.options, "phases": [0.2, 0.4]})
    print(f"start/stop rattle study{' (quick: 2 cases, 0.8 s simulated)' if args.quick else ''}, {len(study.cases)} cases, "
          f"{args.workers} worker(s), {os.cpu_count()} CPU(s), empty cache, load {load_avg()}")
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        run = run_study(study, out, workers=args.workers, progress=False)
        wall = time.perf_counter() - start
    print(f"{'case':<62} {'wall [s]':>9} {'impacts':>8} {'v max [m/s]':>12}")
    for name, s in run.summaries.items():
        if s.get("status") != "complete":
            print(f"{name:<62} {s.get('status')}: {s.get('error')}")
            continue
        flat = s.get("values_out") or {}
        impacts = sum(v for k, v in flat.items() if k.startswith("impacts_") and not k.startswith("impacts_per_s")
                      and v is not None)
        fastest = max((v for k, v in flat.items() if k.startswith("max_impact_velocity_") and v is not None),
                      default=float("nan"))
        print(f"{name:<62} {s['case_wall_time_s']:9.2f} {impacts:8.0f} {fastest:12.3f}")
    serial = run.cpu_time_s
    print(f"serial reference (sum of case walls): {serial:.1f} s")
    print(f"study wall: {wall:.1f} s  speed-up {serial / wall:.2f}x  parallel efficiency "
          f"{100 * serial / (wall * args.workers):.0f} %")
    if not args.quick:
        verdict = "met" if wall <= TARGET_S else "NOT met"
        print(f"target <= {TARGET_S:.0f} s wall on 2 cores: {verdict}")
    print(f"load at the end {load_avg()}")
    return 0 if not run.failed else 1


if __name__ == "__main__":
    raise SystemExit(main())
