"""Start-up speed: the paper's 9-inertia DMF driveline, 5 s from rest to idle.

Target: one 5 s start-up in <= 10 s wall on one core. The reference run in
the same process is the same model at half the step (the ratio shows the cost per step is
what it should be, and the metrics' change shows the step is converged).

    python benchmarks/bench_startup.py [--quick]
"""
from __future__ import annotations

from _common import MODELS, parser, pin_one_core, timed

import cpva_mbs as cm
from cpva_mbs.analysis.startup import Phases
from cpva_mbs.workflows.startup import simulate_startup, startup_step


def main() -> int:
    args = parser(__doc__).parse_args()
    pin_one_core()
    model = cm.load_model(MODELS / "zeng_dmf_startup" / "startup_baseline.toml")
    end = 1.5 if args.quick else model.simulation.end_time
    model = model.with_end_time(end)
    step = startup_step(model, model.simulation.solver or "rk44")
    # the paper's phase bounds (A 0-0.4 s, C from 3 s); --quick ends before idle settles
    phases = Phases(0.4, 1.0 if args.quick else 3.0, end, detected=False)
    print(f"start-up benchmark, {end:g} s simulated, one core (target <= 10 s wall for 5 s)")
    rows = []
    for h in (step, step / 2):
        (result, report), wall = timed(simulate_startup, model, step=h, phases=phases, progress=False)
        rows.append((h, wall, report))
        angle = max(m.max_dmf_angle for m in report.metrics.values())
        print(f"step {h:.3e} s: wall {wall:.2f} s (solver {result.wall_time:.2f} s), max DMF angle {angle:.4f} rad, "
              f"a_C1ave_O2 {report.metrics['C'].primary:.1f} rad/s^2")
    (h1, w1, r1), (h2, w2, r2) = rows
    print(f"wall ratio (step / half step): {w1 / w2:.3f} (ideal 0.5)")
    for name in "ABC":
        a, b = r1.metrics[name], r2.metrics[name]
        print(f"phase {name}: max DMF angle {a.max_dmf_angle:.4f} vs {b.max_dmf_angle:.4f} rad at half step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
