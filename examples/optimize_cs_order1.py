"""Design search for the paper's order-1 convergent roller-in-slot absorber (CONV-CS, 8 pendula)
beside the paper's own design (docs/results.md "Optimised design").

The range is the full-load row of the operating map (models/operating_range/
study_map_order1.toml: 4 x the paper's 5.698 N m) from 1200 to 3000 rpm, where the paper's
design works but its swing nears the slot ends at the low-speed end. The search varies the
tuning (``tuning_order``: the complete pendulum's linear order, rollers included, which sizes
the slot radius l') and the roller radius, for the best worst-case %Att over the range, under

* the swing limit: a steady swing beyond 0.9 of the slots' +-0.3 rad, or a run reaching a slot
  end, makes a design infeasible;
* a yield constraint: at the design's worst speed, at least 90 % of 16 production units (every
  pendulum with its own slot radius, roller wear, mass, inertia and angular position, drawn as in
  models/robust_design/study_mc_cs_conv_order1.toml, the same draws for every design) reach 85 %.

Runs are 10 s (2 s ramp, window 5-10 s, rolling rollers), as the map's. Prints the paper's
design, the start (tuned exactly to order 1) and the optimum side by side, and writes
OUT/optimize_cs_order1.json and OUT/optimize_cs_order1.png (%Att against speed of the three,
and the objective per evaluation).

    python examples/optimize_cs_order1.py [--out DIR] [--quick] [--workers N] [--budget N]
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import cpva_mbs as cm  # noqa: E402
from cpva_mbs.modelfile.paths import replace_paths  # noqa: E402
from cpva_mbs.workflows.studies.monte_carlo import load_tolerances  # noqa: E402
from cpva_mbs.workflows.studies.optimize import evaluate_design, optimize_design  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "models" / "cirelli_morphologies" / "cs_conv_order1.toml"
START = ROOT / "models" / "cirelli_morphologies" / "cs_conv_order1_tuned.toml"
TOLERANCES = ROOT / "models" / "robust_design" / "study_mc_cs_conv_order1.toml"
RUN = {"excitation.amplitudes": [22.792],  # N m at full load (4 x 5.698), as the operating map
       "excitation.ramp_time": 2.0, "absorbers.0.contact_model": "rolling"}
BOUNDS = {"absorbers.0.tuning_order": (0.99, 1.05), "absorbers.0.roller_radius": (0.004, 0.006)}
MIN_YIELD = 0.9


def describe(model, evaluation) -> dict:
    """Design fields and results of one evaluated design (SI, %Att, yield fraction)."""
    group = model.absorbers[0]
    return {"tuning_order_with_rollers": group.predicted_linear_order(),
            "link_length_m": group.geometry.link_length, "roller_radius_m": group.roller_radius,
            "percent": {f"{p.speed_rpm:g}": p.percent for p in evaluation.points},
            "status": {f"{p.speed_rpm:g}": p.status for p in evaluation.points},
            "swing_ratio": {f"{p.speed_rpm:g}": p.swing_ratio for p in evaluation.points},
            # over the whole range: None when a speed did not finish (saturated)
            "worst_percent": (evaluation.worst_percent if all(p.status == "complete" for p in evaluation.points)
                              else None),
            "objective": evaluation.objective,
            "yield": evaluation.yield_fraction, "yield_point_rpm": (evaluation.yield_point or (None,))[0],
            "feasible": evaluation.feasible}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("results") / "optimize_cs_order1")
    parser.add_argument("--quick", action="store_true",
                        help="one speed, 2 s runs, 1 unit, 2 designs (used by the tests)")
    parser.add_argument("--workers", type=int, default=2, help="processes running a design's runs")
    parser.add_argument("--budget", type=int, default=None, help="most designs evaluated (default 16)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    speeds = [1200.0] if args.quick else [1200.0, 1600.0, 2000.0, 2400.0, 3000.0]
    end = 2.0 if args.quick else 10.0
    budget = args.budget if args.budget is not None else (2 if args.quick else 16)
    tolerances = load_tolerances(TOLERANCES)
    tolerances = dataclasses.replace(tolerances, samples=1 if args.quick else 16)
    run = {**RUN, "simulation.end_time": end, "analysis.steady_from": end / 2}
    if args.quick:
        run["excitation.ramp_time"] = 0.5
    grid = [(s, 1.0) for s in speeds]
    constraint = dict(tolerances=tolerances, min_yield=MIN_YIELD)

    t0 = time.perf_counter()
    paper = replace_paths(cm.load_model(PAPER), run)
    with cf.ProcessPoolExecutor(args.workers) as pool:
        paper_eval = evaluate_design(paper, grid, pool=pool, cache=False, **constraint)
    found = optimize_design(cm.load_model(START), BOUNDS, speeds, [1.0], end_time=end, steady_from=end / 2,
                            overrides={k: v for k, v in run.items() if not k.startswith(("simulation", "analysis"))},
                            max_evaluations=budget, workers=args.workers, cache=False, **constraint)
    wall = time.perf_counter() - t0
    start_model = replace_paths(cm.load_model(START), {**run, **found.start.values})
    best_model = replace_paths(cm.load_model(START), {**run, **found.best.values})
    rows = {"paper": describe(paper, paper_eval), "start": describe(start_model, found.start),
            "optimum": describe(best_model, found.best)}

    print(found.summary())
    print(f"\nfull load {RUN['excitation.amplitudes'][0]:g} N m; yield: >= {100 * MIN_YIELD:g} % of "
          f"{tolerances.samples} units at >= {tolerances.target_percent:g} %Att at the design's worst speed")
    header = "design   | order (rollers) | l' [mm] | r [mm] | " + " | ".join(f"{s:g} rpm" for s in speeds) \
        + " | worst %Att | yield | feasible"
    print(header)
    for name, row in rows.items():
        cells = " | ".join(f"{row['percent'][f'{s:g}']:7.2f}" if row["status"][f"{s:g}"] == "complete"
                           else f"{row['status'][f'{s:g}']:>7}" for s in speeds)
        y = "n/a" if row["yield"] is None else f"{100 * row['yield']:.0f} %"
        worst = "-" if row["worst_percent"] is None else f"{row['worst_percent']:.2f}"
        print(f"{name:8} | {row['tuning_order_with_rollers']:15.4f} | {1e3 * row['link_length_m']:7.3f} | "
              f"{1e3 * row['roller_radius_m']:6.2f} | {cells} | {worst:>10} | {y:>5} | "
              f"{row['feasible']}")
    print(f"{len(found.history)} designs evaluated in {wall:.0f} s (workers {args.workers})")

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained")
    for name, row, style in (("paper", rows["paper"], "s-"), ("start (n = 1)", rows["start"], "o--"),
                             ("optimum", rows["optimum"], "^-")):
        ax.plot(speeds, [row["percent"][f"{s:g}"] for s in speeds], style,
                label=f"{name}: n = {row['tuning_order_with_rollers']:.4f}, r = {1e3 * row['roller_radius_m']:.2f} mm")
    ax.axhline(tolerances.target_percent, color="0.5", ls=":", lw=0.8, label="yield target")
    ax.set_xlabel("mean speed [rpm]")
    ax.set_ylabel("%Att (full load)")
    ax.set_title("CONV-CS order 1: paper vs optimised design")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    found.plot(ax=ax2)
    fig.savefig(args.out / "optimize_cs_order1.png", dpi=120)
    plt.close(fig)
    (args.out / "optimize_cs_order1.json").write_text(json.dumps(
        {"speeds_rpm": speeds, "load": 1.0, "end_time_s": end, "bounds": BOUNDS, "min_yield": MIN_YIELD,
         "target_percent": tolerances.target_percent, "units": tolerances.samples, "designs": rows,
         "evaluations": len(found.history), "wall_s": wall, "message": found.message}, indent=2))
    print(f"written to {args.out}/ (optimize_cs_order1.json, optimize_cs_order1.png)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
