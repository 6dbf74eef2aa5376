"""Roller-in-slot (CS) CPVA: the rolling contact model against the penalty model, and the
penalty model's step convergence, on the paper's six CS cases.

Per case, one after the other in this process (so that they see the same machine load):

* the ideal-rolling model (``contact_model = "rolling"``, explicit RK67 at its default step);
* the penalty model (``contact_model = "penalty"``, generalized-alpha) at its DEFAULT step h
  (:meth:`RollerSlotGroup.max_step` rounded by :func:`cpva_mbs.run.simulate.default_step`) and at
  h/2. Richardson extrapolation, second order: P_ext = P(h/2) + (P(h/2) - P(h)) / 3.

Each %Att is against a baseline at the same step (``simulate_baseline(step=..., cache=False)``).
Requirement: |P(h) - P_ext| <= 0.2 points on every case. The last column is the rolling %Att
minus the penalty's extrapolated one (what is left is the model difference, not the step).
The ratio penalty-wall / rolling-wall per case is printed after the table (both runs in this
process, back to back); the absolute walls vary with the other core's load, printed at the
start and end (``os.getloadavg``).

    python benchmarks/bench_roller_slot.py [--quick] [--cases a,b] [--no-half] [--json PATH]
"""
from __future__ import annotations

import json
import time
from dataclasses import replace

from _common import MODELS, load_avg, parser, pin_one_core

import cpva_mbs as cm
from cpva_mbs.core.errors import SimulationError
from cpva_mbs.components.morphologies.roller_slot import RollerSlotGroup

CASES = ["cs_conv_order1", "cs_conv_order2", "cs_dive_order1", "cs_dive_order2", "cs_conv_orders12", "cs_dive_orders12"]
REQUIREMENT = 0.2  # points: |P(h) - P_ext|



def with_contact_model(model, name):
    return replace(model, absorbers=tuple(g.with_contact_model(name) for g in model.absorbers))


def run(model, step=None):
    """Simulate ``model`` (and its baseline at the same step): dict of %Att, step, walls."""
    cpu, start = time.process_time(), time.perf_counter()
    result = cm.simulate(model, step=step, progress=False)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    base = cm.simulate_baseline(model, step=result.meta["step"], cache=False, progress=False)
    return {
        "att": cm.attenuation(result, base).percent,
        "step": result.meta["step"],
        "wall": wall,
        "cpu": cpu,
        "detuning": result.meta.get("numerical_detuning"),
        "contact_models": result.meta.get("contact_models"),
    }


def try_run(model, step=None):
    try:
        return run(model, step)
    except SimulationError as exc:
        print(f"  ! {model.meta.title}: {exc}", flush=True)
        return None


def main() -> int:
    p = parser(__doc__)
    p.add_argument("--cases", help=f"comma-separated case names (default: all six: {','.join(CASES)})")
    p.add_argument("--no-half", action="store_true", help="skip the penalty run at h/2 (and so the extrapolation)")
    p.add_argument("--json", help="also write the per-case numbers to this JSON file")
    args = p.parse_args()
    pin_one_core()
    end = 1.5 if args.quick else 40.0  # --quick: a smoke run for the test that keeps this script alive
    steady = 0.75 if args.quick else 20.0
    if args.cases:
        cases = [c.strip() for c in args.cases.split(",") if c.strip()]
        unknown = [c for c in cases if not (MODELS / "cirelli_morphologies" / f"{c}.toml").exists()]
        if unknown:
            p.error(f"unknown case(s): {', '.join(unknown)}")
    else:
        cases = CASES[:1] if args.quick else CASES

    def load(name):
        model = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml").with_end_time(end)
        return replace(model, analysis=replace(model.analysis, steady_from=steady))

    budget = RollerSlotGroup
    print(f"roller-in-slot: rolling vs penalty and the penalty step convergence, {end:g} s simulated "
          f"(steady from {steady:g} s), one core", flush=True)
    print(f"numerical detuning budget: {budget.NUMERICAL_DETUNING_FRACTION:g} x mistuning in "
          f"[{budget.NUMERICAL_DETUNING_MIN:g}, {budget.NUMERICAL_DETUNING_MAX:g}]", flush=True)
    print(f"load average at start: {load_avg()}", flush=True)
    head = (f"{'case':<18} {'roll %Att':>9} {'roll wall':>9} {'pen h [s]':>9} {'P(h)':>8} {'P(h/2)':>8} {'P_ext':>8} "
            f"{'|P(h)-Pext|':>11} {'wall h':>8} {'wall h/2':>8} {'detuning h':>11} {'roll-Pext':>9}")
    print(head, flush=True)
    rows = []
    for name in cases:
        model = load(name)
        roll = try_run(with_contact_model(model, "rolling"))
        penalty = with_contact_model(model, "penalty")
        pen = try_run(penalty)
        half = try_run(penalty, step=pen["step"] / 2) if (pen and not args.no_half) else None
        row = {"case": name, "rolling": roll, "penalty_h": pen, "penalty_h2": half, "load_after": load_avg()}
        ext = err = diff = None
        if pen and half:
            ext = half["att"] + (half["att"] - pen["att"]) / 3.0
            err = abs(pen["att"] - ext)
        if roll and (ext is not None or pen):
            diff = roll["att"] - (ext if ext is not None else pen["att"])
        row.update(extrapolated=ext, error=err, rolling_minus_ext=diff)
        rows.append(row)

        def f(x, fmt, width):
            sign, fmt = ("+", fmt[1:]) if fmt.startswith("+") else ("", fmt)
            return f"{x:{sign}{width}{fmt}}" if x is not None else f"{'-':>{width}}"

        det = max(pen["detuning"]) if pen and pen["detuning"] else None
        print(f"{name:<18} {f(roll and roll['att'], '.2f', 9)} {f(roll and roll['wall'], '.2f', 9)} "
              f"{f(pen and pen['step'], '.3g', 9)} {f(pen and pen['att'], '.2f', 8)} {f(half and half['att'], '.2f', 8)} "
              f"{f(ext, '.2f', 8)} {f(err, '.3f', 11)} {f(pen and pen['wall'], '.1f', 8)} "
              f"{f(half and half['wall'], '.1f', 8)} {f(det, '.2e', 11)} {f(diff, '+.2f', 9)}", flush=True)

    print("penalty wall / rolling wall (same process, back to back; CPU-time ratio in brackets):")
    for row in rows:
        roll, pen, half = row["rolling"], row["penalty_h"], row["penalty_h2"]
        if not (roll and pen):
            continue
        text = f"  {row['case']:<18} at h: {pen['wall'] / roll['wall']:7.1f} ({pen['cpu'] / roll['cpu']:.1f})"
        if half:
            text += f"   at h/2: {half['wall'] / roll['wall']:7.1f} ({half['cpu'] / roll['cpu']:.1f})"
        print(text)
    checked = [r for r in rows if r["error"] is not None]
    if checked:
        worst = max(checked, key=lambda r: r["error"])
        failing = [r["case"] for r in checked if r["error"] > REQUIREMENT]
        print(f"requirement |P(h) - P_ext| <= {REQUIREMENT} points: "
              f"{'met' if not failing else 'NOT met by ' + ', '.join(failing)} "
              f"(worst {worst['error']:.3f} points, {worst['case']})")
    total = sum((r["rolling"] or {}).get("wall", 0.0) for r in rows)
    total_pen = sum((r["penalty_h"] or {}).get("wall", 0.0) for r in rows)
    print(f"total wall: rolling {total:.1f} s, penalty at the default step {total_pen:.1f} s")
    print(f"load average at end: {load_avg()}", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"end_time": end, "steady_from": steady, "rows": rows}, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
