"""Roller-in-slot (CS) CPVA: speed, step convergence, the paper's six CS cases and the
sensitivity of the attenuation to roller mass (the paper gives no roller sizes).

Targets (roller-slot issue): the convergent order-1 case, 40 s with friction, in <= 10 s wall
on one core, step-converged (halving the step changes %Att by < 0.5 points).

    python benchmarks/bench_roller_slot.py [--quick]
"""
from __future__ import annotations

from dataclasses import replace

from _common import MODELS, parser, pin_one_core, timed

import cpva_mbs as cm
from cpva_mbs.cli import contact_summary

CASES = ["cs_conv_order1", "cs_conv_order2", "cs_dive_order1", "cs_dive_order2", "cs_conv_orders12", "cs_dive_orders12"]
PAPER = {"cs_conv_order1": 92, "cs_conv_order2": 85, "cs_dive_order1": 86, "cs_dive_order2": 62}


def run(model, step=None):
    result, wall = timed(cm.simulate, model, step=step, progress=False)
    base = cm.simulate_baseline(model, cache=False, step=step, progress=False)
    return result, cm.attenuation(result, base), wall


def main() -> int:
    args = parser(__doc__).parse_args()
    pin_one_core()
    end = 8.0 if args.quick else 40.0
    steady = 6.0 if args.quick else 20.0
    cases = CASES[:1] if args.quick else CASES

    def load(name):
        model = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml").with_end_time(end)
        return replace(model, analysis=replace(model.analysis, steady_from=steady))

    print(f"roller-in-slot benchmark, {end:g} s simulated, one core (generalized-alpha)")
    print(f"{'case':<18} {'step [s]':>9} {'wall [s]':>9} {'%Att':>8} {'paper':>6} {'order-wise [%]':>15} "
          f"{'max pen [um]':>12} {'max slip [m/s]':>14} {'lift-off':>8}")
    for name in cases:
        model = load(name)
        result, att, wall = run(model)
        c = contact_summary(result, model.excitation.ramp_time)
        orders = " ".join(f"{o.percent:.1f}" for o in att.orders)
        print(f"{name:<18} {result.meta['step']:9.1e} {wall:9.2f} {att.percent:8.2f} {PAPER.get(name, '-'):>6} {orders:>15} "
              f"{c['max_penetration_m'] * 1e6:12.3f} {c['max_slip_velocity_m_s']:14.2e} {str(c['lift_off']):>8}")
        if name == "cs_conv_order1":
            half, att_half, wall_half = run(model, step=result.meta["step"] / 2)
            print(f"{'':<18} {half.meta['step']:9.1e} {wall_half:9.2f} {att_half.percent:8.2f}   step halved: "
                  f"%Att changes by {abs(att.percent - att_half.percent):.3f} points (target < 0.5)")
            if not args.quick:
                print(f"target: cs_conv_order1 wall {wall:.2f} s <= 10 s: {'met' if wall <= 10 else 'NOT met'}")
    print("roller-mass sensitivity (mass and inertia scaled together):")
    # Twice the roller mass detunes the divergent order-2 pendulum to order 1.970: it swings
    # into its slot ends and the end-stop impacts make the run ~20x slower (measured 173 s for
    # 8 s simulated), so that point is left out.
    sweeps = {"cs_conv_order1": (0.25, 0.5, 1.0, 2.0), "cs_dive_order2": (0.25, 0.5, 1.0)}
    for name in (["cs_conv_order1"] if args.quick else list(sweeps)):
        model = load(name)
        (group,) = model.absorbers
        for factor in ((1.0,) if args.quick else sweeps[name]):
            g = replace(group, roller_mass=group.roller_mass * factor, roller_inertia=group.roller_inertia * factor, _cache={})
            result, att, wall = run(replace(model, absorbers=(g,)))
            print(f"  {name:<16} roller mass x{factor:<5g} ({g.roller_mass * 1e3:.2f} g): predicted order "
                  f"{g.predicted_linear_order():.4f}, %Att {att.percent:7.2f}, order-wise {att.orders[0].percent:7.2f} %, wall {wall:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
