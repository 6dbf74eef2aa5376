"""DMF speed: the nonlinear DMF + point-mass CPVA case over 40 s, and a 50-speed Campbell sweep.

Targets: the 40 s nonlinear case in <= 2 s wall on one core; the Campbell sweep in
<= 2 s. Step convergence of %Att is shown as for the other morphologies.

    python benchmarks/bench_dmf.py [--quick]
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
from _common import MODELS, parser, pin_one_core, timed

import cpva_mbs as cm
from cpva_mbs.analysis.linear.whole_model import model_campbell


def main() -> int:
    args = parser(__doc__).parse_args()
    pin_one_core()
    end = 12.0 if args.quick else 40.0
    print(f"DMF benchmark, {end:g} s simulated, one core")
    print(f"{'case':<28} {'step [s]':>9} {'wall [s]':>9} {'%Att':>8} {'order-wise [%]':>15}")
    # The seed DMF-CPVA file is a linear-analysis case: at its 40 N m the order-2 pendulum would
    # have to swing ~6 rad to cancel the torque, so it is not simulated here.
    for name in ("zeng_dmf_startup/dmf_plan1_cpva",):
        model = cm.load_model(MODELS / f"{name}.toml").with_end_time(end)
        model = replace(model, analysis=replace(model.analysis, steady_from=end / 2))
        h = cm.default_step(model)
        results, walls = [], []
        for step in (h, h / 2):
            try:
                run, wall = timed(cm.simulate, model, step=step, progress=False, repeat=1 if args.quick else 2)
            except cm.SimulationError as exc:
                print(f"{name:<28} {step:9.2e} failed: {exc}")
                break
            base = cm.simulate_baseline(model, cache=False, step=step, progress=False)
            att = cm.attenuation(run, base)
            results.append(att.percent)
            walls.append(wall)
            orders = " ".join(f"{o.percent:.2f}" for o in att.orders)
            print(f"{name:<28} {step:9.2e} {wall:9.3f} {att.percent:8.3f} {orders:>15}")
        if len(results) == 2:
            print(f"{'':<28} step halved: %Att changes by {abs(results[0] - results[1]):.4f} points")
            print(f"{'':<28} wall ratio (step / half step): {walls[0] / walls[1]:.3f} (ideal 0.5)")
    model = cm.load_model(MODELS / "mall_dmf_cpva" / "seed_dmf_cpva_order2.toml")
    speeds = np.linspace(0.0, 3000.0, 50)
    camp, wall = timed(model_campbell, model, speeds, repeat=3)
    veer = camp.veering()
    print(f"Campbell sweep, 50 speeds: wall {wall:.4f} s (target <= 2 s); veering at "
          + ", ".join(f"{v.speed_rpm:.1f} rpm (gap {v.gap_hz:.3f} Hz)" for v in veer))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
