"""Roller-in-slot (CS) CPVA: speed against a reference run, step convergence, the paper's six
CS cases and the sensitivity of the attenuation to roller mass (the paper gives no roller
sizes).

Speed: every case runs twice, back to back on the same (possibly shared) machine: with the
engine as shipped, and as the *reference* in a child process with the engine as it was before
the speed-up (one kinematic tree with a Python force function, Exudyn's regular module:
``CPVA_MBS_EXUDYN=regular`` and ``solve(split=False)``). The ratio of the two wall times is
what to compare between machines; the absolute times vary with the load of the other core.
Both runs must give the same %Att (to solver tolerance: the difference is printed).

Targets: the six CS cases 3-4x faster than the reference; convergent order 1, 40 s, in <= 10
s wall on one core; step-converged (halving the step changes %Att by < 0.5 points).

    python benchmarks/bench_roller_slot.py [--quick] [--repeat N] [--no-reference]
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import replace

from _common import MODELS, parser, pin_one_core, timed

import cpva_mbs as cm
from cpva_mbs.analysis.contact import contact_summary

CASES = ["cs_conv_order1", "cs_conv_order2", "cs_dive_order1", "cs_dive_order2", "cs_conv_orders12", "cs_dive_orders12"]
PAPER = {"cs_conv_order1": 92, "cs_conv_order2": 85, "cs_dive_order1": 86, "cs_dive_order2": 62}

REFERENCE = """
import json, sys, time
from dataclasses import replace
import cpva_mbs as cm
import cpva_mbs.engine.tree as tree
tree.solve.__kwdefaults__["split"] = False  # one tree, Python force function
name, end, steady = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
model = cm.load_model(sys.argv[4]).with_end_time(end)
model = replace(model, analysis=replace(model.analysis, steady_from=steady))
start, cpu = time.perf_counter(), time.process_time()
result = cm.simulate(model, progress=False)
wall, cpu = time.perf_counter() - start, time.process_time() - cpu
att = cm.attenuation(result, cm.simulate_baseline(model, cache=False, progress=False))
print(json.dumps({"wall": wall, "cpu": cpu, "att": att.percent, "module": result.meta["exudyn_module"]}))
"""


def run(model, step=None):
    result, wall = timed(cm.simulate, model, step=step, progress=False)
    base = cm.simulate_baseline(model, cache=False, step=step, progress=False)
    return result, cm.attenuation(result, base), wall


def run_cpu(model):
    """As :func:`run`, also returning the process CPU time of the simulation (s): less
    sensitive than wall time to the other core's load."""
    cpu = time.process_time()
    result, wall = timed(cm.simulate, model, progress=False)
    cpu = time.process_time() - cpu
    base = cm.simulate_baseline(model, cache=False, progress=False)
    return result, cm.attenuation(result, base), wall, cpu


def reference(name, end, steady):
    """The reference run of ``name`` in a child process (pinned to this process's core)."""
    env = dict(os.environ, CPVA_MBS_EXUDYN="regular")
    env.pop("EXUDYN_MODULE", None)
    path = str(MODELS / "cirelli_morphologies" / f"{name}.toml")
    proc = subprocess.run([sys.executable, "-c", REFERENCE, name, str(end), str(steady), path],
                          capture_output=True, text=True, env=env, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    p = parser(__doc__)
    p.add_argument("--repeat", type=int, default=1, help="runs per case and engine; the best wall time counts")
    p.add_argument("--no-reference", action="store_true", help="skip the reference runs")
    p.add_argument("--no-sweep", action="store_true", help="skip the roller-mass sensitivity")
    args = p.parse_args()
    pin_one_core()
    end = 8.0 if args.quick else 40.0
    steady = 6.0 if args.quick else 20.0
    cases = CASES[:1] if args.quick else CASES

    def load(name):
        model = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml").with_end_time(end)
        return replace(model, analysis=replace(model.analysis, steady_from=steady))

    print(f"roller-in-slot benchmark, {end:g} s simulated, one core (generalized-alpha)")
    print(f"{'case':<18} {'step [s]':>9} {'wall [s]':>9} {'ref [s]':>8} {'ratio':>6} {'cpu ratio':>9} {'%Att':>8} {'ref-new':>8} "
          f"{'paper':>6} {'order-wise [%]':>15} {'max pen [um]':>12} {'max slip [m/s]':>14} {'lift-off':>8}")
    total = total_ref = total_cpu = total_ref_cpu = 0.0
    for name in cases:
        model = load(name)
        walls, cpus, refs = [], [], []
        for _ in range(max(args.repeat, 1)):  # alternate: both see the same machine load
            result, att, wall, cpu = run_cpu(model)
            walls.append(wall)
            cpus.append(cpu)
            if not args.no_reference:
                refs.append(reference(name, end, steady))
        wall, cpu = min(walls), min(cpus)
        c = contact_summary(result, model.excitation.ramp_time)
        orders = " ".join(f"{o.percent:.1f}" for o in att.orders)
        if refs:
            ref_wall, ref_cpu = min(r["wall"] for r in refs), min(r["cpu"] for r in refs)
            ref_cols = f"{ref_wall:8.2f} {ref_wall / wall:6.2f} {ref_cpu / cpu:9.2f}"
            diff = f"{refs[0]['att'] - att.percent:8.1e}"
            total += wall
            total_ref += ref_wall
            total_cpu += cpu
            total_ref_cpu += ref_cpu
        else:
            ref_cols, diff = f"{'-':>8} {'-':>6} {'-':>9}", f"{'-':>8}"
        print(f"{name:<18} {result.meta['step']:9.1e} {wall:9.2f} {ref_cols} {att.percent:8.2f} {diff} "
              f"{PAPER.get(name, '-'):>6} {orders:>15} {c['max_penetration_m'] * 1e6:12.3f} "
              f"{c['max_slip_velocity_m_s']:14.2e} {str(c['lift_off']):>8}")
        if name == "cs_conv_order1":
            half, att_half, wall_half = run(model, step=result.meta["step"] / 2)
            print(f"{'':<18} {half.meta['step']:9.1e} {wall_half:9.2f} {'':>25} {att_half.percent:8.2f}   step halved: "
                  f"%Att changes by {abs(att.percent - att_half.percent):.3f} points (target < 0.5)")
            if not args.quick:
                print(f"target: cs_conv_order1 wall {wall:.2f} s <= 10 s: {'met' if wall <= 10 else 'NOT met'}")
    if total_ref:
        print(f"all cases: wall {total:.1f} s, reference {total_ref:.1f} s, speed-up {total_ref / total:.2f}x "
              f"(CPU time: {total_cpu:.1f} s, reference {total_ref_cpu:.1f} s, {total_ref_cpu / total_cpu:.2f}x; "
              f"exudyn module: {result.meta['exudyn_module']}; reference: {refs[0]['module']})")
    if args.no_sweep:
        return 0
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
