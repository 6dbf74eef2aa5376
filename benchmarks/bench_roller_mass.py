"""Roller-mass sensitivity of the CS pendulum (the paper gives no roller sizes).

Rollers' mass and inertia scaled together by 0.25 ... 2 on the convergent order-1 and the
divergent order-2 rows (the most and least sensitive), with the ideal-rolling model: per row
and factor the rolling linear order, %Att and order-wise attenuation of a 40 s run, and the
wall time beside the same run at factor 1 (the reference, same process). A run whose swing
reaches the slot ends, where ideal rolling does not hold, is reported as such (the penalty
model would take over in contact_model = "auto").

    python benchmarks/bench_roller_mass.py [--quick]
"""
from __future__ import annotations

import os
from dataclasses import replace

from _common import MODELS, parser, pin_one_core, timed

import cpva_mbs as cm
from cpva_mbs.core.errors import SimulationError

ROWS = ("cs_conv_order1", "cs_dive_order2")
FACTORS = (0.25, 0.5, 1.0, 2.0)


def _scaled(model, factor):
    groups = tuple(replace(g, roller_mass=g.roller_mass * factor, roller_inertia=g.roller_inertia * factor,
                           contact_model="rolling") for g in model.absorbers)
    return replace(model, absorbers=groups)


def main() -> int:
    args = parser(__doc__).parse_args()
    pin_one_core()
    end, steady = (6.0, 5.5) if args.quick else (40.0, 20.0)
    factors = (0.5, 1.0) if args.quick else FACTORS
    print(f"roller-mass sensitivity, rolling model, {end:g} s simulated, one core, load {os.getloadavg()[0]:.2f}")
    print(f"{'case':<16} {'mass x':>7} {'order':>8} {'%Att':>8} {'order-wise':>11} {'wall [s]':>9} {'/ ref':>6}")
    for name in ROWS:
        model = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml").with_end_time(end)
        model = replace(model, analysis=replace(model.analysis, steady_from=steady))
        ref_wall = None
        results = {}
        for factor in sorted(factors, key=lambda f: f != 1.0):  # the reference first
            m = _scaled(model, factor)
            order = m.absorbers[0].predicted_linear_order()
            try:
                run, wall = timed(cm.simulate, m, progress=False)
            except SimulationError as exc:
                results[factor] = (order, None, None, None, str(exc).split(": ", 1)[-1][:60])
                continue
            base = cm.simulate_baseline(m, step=run.meta["step"], cache=False, progress=False)
            att = cm.attenuation(run, base)
            ref_wall = wall if factor == 1.0 else ref_wall
            results[factor] = (order, att.percent, att.orders[0].percent, wall, None)
        for factor in factors:
            order, percent, orderwise, wall, error = results[factor]
            if error:
                print(f"{name:<16} {factor:7.2f} {order:8.4f}   {error}")
                continue
            ratio = wall / ref_wall if ref_wall else float("nan")
            print(f"{name:<16} {factor:7.2f} {order:8.4f} {percent:8.2f} {orderwise:11.2f} {wall:9.3f} {ratio:6.2f}")
    print(f"load average at the end {os.getloadavg()[0]:.2f}; wall = best of one run per row")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
