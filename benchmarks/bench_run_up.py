"""Run-up speed: the convergent CS order-1 absorber (rolling contact) driven 700 -> 1500 rpm,
30 s simulated (models/operating_range/cs_conv_order1_run_up.toml).

Target: the 30 s CS run-up in <= 10 s wall on one core. The
reference run in the same process is the same model at constant speed (``run_up`` removed,
the rotor free at the start speed) for the same time at the same step: their ratio is the
cost of the speed-driving coupling and of a step count that is the same by construction.
Both walls are the minimum of ``--repeat`` runs; the load average is printed at the start
and the end (the other core's load moves the absolute walls). The order tracking, order map
and events of the run (and the baseline the command line adds) are timed once.

    python benchmarks/bench_run_up.py [--quick] [--repeat N]
"""
from __future__ import annotations

from dataclasses import replace

from _common import MODELS, load_avg, parser, pin_one_core, timed

import cpva_mbs as cm
from cpva_mbs.analysis.run_up import run_up_events, run_up_order_map, run_up_orders

TARGET = 10.0  # s wall for the 30 s run-up



def main() -> int:
    p = parser(__doc__)
    p.add_argument("--repeat", type=int, default=3, help="runs per measurement (the minimum wall is kept)")
    args = p.parse_args()
    pin_one_core()
    model = cm.load_model(MODELS / "operating_range" / "cs_conv_order1_run_up.toml")
    if args.quick:  # a smoke run: 2 s hold (the excitation ramp) + 1 s of sweep at the full run's rate
        rate = (model.run_up.end_rpm - model.run_up.start_rpm) / model.run_up.duration
        model = replace(model, run_up=replace(model.run_up, hold=2.0, duration=1.0,
                                              end_rpm=model.run_up.start_rpm + rate)).with_end_time(3.0)
    repeat = 1 if args.quick else max(1, args.repeat)
    end = model.simulation.end_time
    step = model.simulation.step
    steady = replace(model, run_up=None)
    print(f"run-up benchmark: {model.meta.title}, {end:g} s simulated at step {step:g} s, one core "
          f"(target <= {TARGET:g} s wall for the 30 s run-up), min of {repeat}", flush=True)
    print(f"load average at start: {load_avg()}", flush=True)
    result, wall = timed(cm.simulate, model, progress=False, repeat=repeat)
    print(f"run-up {model.run_up.start_rpm:g} -> {model.run_up.end_rpm:g} rpm: wall {wall:.2f} s (solver, last "
          f"run {result.wall_time:.2f} s, {len(result.time)} samples)"
          + ("" if args.quick else f", target <= {TARGET:g} s: {'met' if wall <= TARGET else 'NOT met'}"), flush=True)
    reference, ref_wall = timed(cm.simulate, steady, step=step, progress=False, repeat=repeat)
    print(f"constant speed {steady.rotor.speed_rpm:g} rpm, same time and step: wall {ref_wall:.2f} s (solver, last "
          f"run {reference.wall_time:.2f} s)", flush=True)
    print(f"wall ratio (run-up / constant speed): {wall / ref_wall:.3f}")
    base, base_wall = timed(cm.simulate_baseline, model, cache=False, full_history=True, progress=False)

    def analyse():
        orders = run_up_orders(result, baseline=base)
        return orders, run_up_order_map(result), run_up_events(orders, result)

    (orders, order_map, events), analysis_wall = timed(analyse)
    print(f"baseline (without absorbers) wall {base_wall:.2f} s; analysis (orders, order map "
          f"{order_map.amplitude.shape[1]} orders x {len(orders.time)} windows, {len(events)} events) "
          f"wall {analysis_wall:.3f} s")
    print(f"load average at end: {load_avg()}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
