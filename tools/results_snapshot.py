"""Snapshot of what every shipped model computes, to show that a refactor changes nothing.

    python tools/results_snapshot.py --out before.json             # all shipped models
    python tools/results_snapshot.py --compare before.json         # again, and compare

Rigid-rotor and DMF models: %Att, the order-wise attenuation and the largest and final swing
(the model's own defaults: end time, step, solver, baseline); a run-up or a transient-only
model (no periodic excitation): the swings and the final speed. Driveline start-ups: the
phase metrics (max DMF angle, speed fluctuations, order accelerations, gamma). Study and
sweep files are skipped (they vary these models). ``--compare`` exits 1 if any value differs
by more than ``--tol`` (relative to max(1, |value|); default 1e-9).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
import tomllib
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def shipped_models(root: Path = ROOT / "models") -> list[Path]:
    """Every model file under ``models/`` that is not a study or a sweep."""
    out = []
    for path in sorted(root.rglob("*.toml")):
        with path.open("rb") as f:
            data = tomllib.load(f)
        if "study" in data or "sweep" in data or "cases" in data:
            continue
        out.append(path)
    return out


def snapshot(path: Path, end_time: float | None = None) -> dict[str, float]:
    """The numbers ``path`` gives (flat dict of floats)."""
    import cpva_mbs as cm

    model = cm.load_model(path)
    if end_time is not None:  # a quick check: the last quarter of the shortened run is the window
        model = model.with_end_time(end_time)
        model = replace(model, analysis=replace(model.analysis, steady_from=0.75 * end_time))
    from cpva_mbs.components.rotors import DrivelineRotor

    if isinstance(model.rotor, DrivelineRotor) and model.run_up is None:  # a start-up
        from cpva_mbs.workflows.startup import simulate_startup

        _, report = simulate_startup(model, progress=False)
        values = {}
        for phase, m in report.metrics.items():
            values[f"{phase}.max_dmf_angle"] = float(m.max_dmf_angle)
        for key, value in report.paper_metrics().items():
            values[f"paper.{key}"] = float(value)
        return values
    run = cm.simulate(model, progress=False)
    values = {"max_swing_rad": float(abs(run.swing).max()), "final_swing_rad": float(run.swing[-1].sum())}
    if not run.meta.get("excitation_orders") or model.run_up is not None:
        # a transient only (a tip-in, a reversal) has no %Att; a run-up's mean speed moves
        values["final_speed_rad_s"] = float(run.rotor_speed[-1])
        return values
    att = cm.attenuation(run, cm.simulate_baseline(model, progress=False))
    values["attenuation_percent"] = float(att.percent)
    for o in att.orders:
        values[f"orderwise_{o.order:g}_percent"] = float(o.percent)
    return values


def compare(before: dict, after: dict, tol: float) -> list[str]:
    """Lines describing every value that changed by more than ``tol`` (relative to max(1, |v|))."""
    problems = []
    for name in sorted(set(before) | set(after)):
        if name not in before or name not in after:
            problems.append(f"{name}: only in {'after' if name in after else 'before'}")
            continue
        for key in sorted(set(before[name]) | set(after[name])):
            a, b = before[name].get(key), after[name].get(key)
            if a is None or b is None:
                problems.append(f"{name}.{key}: {a} -> {b}")
            elif not (abs(a - b) <= tol * max(1.0, abs(a)) or (math.isnan(a) and math.isnan(b))):
                problems.append(f"{name}.{key}: {a!r} -> {b!r} (diff {b - a:.3e})")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, help="write the snapshot here (JSON)")
    parser.add_argument("--compare", type=Path, help="compare with this earlier snapshot")
    parser.add_argument("--tol", type=float, default=1e-9)
    parser.add_argument("--models", nargs="*", type=Path, help="only these model files")
    parser.add_argument("--end-time", type=float, help="shorten every run (s); for quick checks")
    args = parser.parse_args(argv)
    paths = args.models or shipped_models()
    result: dict[str, dict[str, float]] = {}
    start = time.perf_counter()
    for path in paths:
        name = str(path.resolve().relative_to(ROOT)) if path.resolve().is_relative_to(ROOT) else str(path)
        t0 = time.perf_counter()
        result[name] = snapshot(path, args.end_time)
        print(f"{name}: {len(result[name])} values in {time.perf_counter() - t0:.1f} s", flush=True)
    print(f"{len(result)} models in {time.perf_counter() - start:.1f} s wall")
    if args.out:
        tmp = args.out.with_suffix(args.out.suffix + ".tmp")
        tmp.write_text(json.dumps(result, indent=1, sort_keys=True))
        tmp.replace(args.out)
    if args.compare:
        before = json.loads(args.compare.read_text())
        problems = compare({k: v for k, v in before.items() if k in result}, result, args.tol)
        for line in problems:
            print(line)
        print(f"{'CHANGED' if problems else 'unchanged'}: {len(problems)} of "
              f"{sum(len(v) for v in result.values())} values differ by more than {args.tol:g}")
        return 1 if problems else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
