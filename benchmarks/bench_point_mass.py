"""Point-mass CPVA speed and step convergence on the paper's cases.

Targets: the order-1 PM case, 40 s simulated, in <= 1 s wall on
one core, >= 50x faster than SciPy solve_ivp (DOP853, rtol 1e-9) of the same equations timed
in this script; halving the step changes %Att by < 0.3 points.

    python benchmarks/bench_point_mass.py [--quick]
"""
from __future__ import annotations


from _common import MODELS, parser, pin_one_core, timed

import cpva_mbs as cm
from tests.reference.pm_ode import Pendulum, simulate_reference


def main() -> int:
    args = parser(__doc__).parse_args()
    pin_one_core()
    end = 12.0 if args.quick else 40.0
    steady = 6.0 if args.quick else 20.0
    print(f"point-mass benchmark, {end:g} s simulated, one core")
    print(f"{'case':<22} {'step [s]':>9} {'wall [s]':>9} {'%Att':>8} {'order-wise [%]':>16}")
    rows = {}
    for name in ("pm_order1", "pm_order2", "pm_orders12"):
        model = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml").with_end_time(end)
        from dataclasses import replace

        model = replace(model, analysis=replace(model.analysis, steady_from=steady))
        h = cm.default_step(model)
        for step in (h, h / 2):
            run, wall = timed(cm.simulate, model, step=step, progress=False, repeat=1 if args.quick else 3)
            att = cm.attenuation(run, cm.simulate_baseline(model, cache=False, step=step, progress=False))
            orders = " ".join(f"{o.percent:.2f}" for o in att.orders)
            print(f"{name:<22} {step:9.2e} {wall:9.3f} {att.percent:8.3f} {orders:>16}")
            rows[(name, step)] = (wall, att.percent)
        delta = abs(rows[(name, h)][1] - rows[(name, h / 2)][1])
        print(f"{'':<22} step halved: %Att changes by {delta:.4f} points (target < 0.3)")

    # Reference: the same equations in SciPy, timed in this process.
    model = cm.load_model(MODELS / "cirelli_morphologies" / "pm_order1.toml").with_end_time(end)
    g = model.absorbers[0]
    pendula = [Pendulum(g.mass, g.pivot_radius, g.length)] * g.count
    speed = model.speed
    h = cm.default_step(model)
    # Only the integration is timed (output on the same grid as Exudyn's), not post-processing.
    _, wall_ref = timed(
        simulate_reference, model.rotor.inertia, speed, pendula, [1.0], [5.698], 5.0, end, h, rtol=1e-9,
        accelerations=False,
    )
    wall_exu = rows[("pm_order1", h)][0]
    print(f"solve_ivp DOP853 rtol 1e-9, pm_order1: {wall_ref:.3f} s; Exudyn {wall_exu:.3f} s; "
          f"ratio {wall_ref / wall_exu:.1f}x (target >= 50x)")
    if not args.quick:
        print(f"target: pm_order1 wall {wall_exu:.3f} s <= 1 s: {'met' if wall_exu <= 1.0 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
