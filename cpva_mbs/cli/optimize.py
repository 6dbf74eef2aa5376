"""``cpva-mbs optimize MODEL --vary PATH=LO:HI ...``: search model fields within bounds for the
best worst-case %Att over a speed x load grid (:func:`cpva_mbs.studies.optimize.optimize_design`),
print the start and best designs, write ``optimization.json`` (every evaluated design) and
``optimization.png`` (objective per evaluation) atomically. With ``--tolerances STUDY
--min-yield F`` a design must also keep a fraction F of its Monte-Carlo production units (the
study's ``[monte_carlo]`` distributions, seed and target) at the target %Att at its worst grid
point. Exits 3 when no feasible design was found (every evaluation saturated, failed, swung
beyond the margin or missed the yield)."""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from cpva_mbs.cli.common import parse_set
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.errors import ModelError
from cpva_mbs.fileio import write_json

NAME = "optimize"
METHODS = {"nelder-mead": "Nelder-Mead", "powell": "Powell", "de": "differential_evolution"}


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``optimize`` subcommand to an argparse subparser collection."""
    p = subparsers.add_parser(NAME, help="search fields within bounds for the best worst-case %%Att over speed x load")
    p.add_argument("model", help="model file (TOML)")
    p.add_argument("--vary", action="append", required=True, metavar="PATH=LO:HI",
                   help="a field and its bounds, e.g. absorbers.0.tuning_order=0.95:1.15 (repeatable)")
    p.add_argument("--speeds", required=True, metavar="A:B:N", help="N mean speeds from A to B rpm (N >= 1)")
    p.add_argument("--loads", default="1.0", metavar="L1,L2,...", help="load fractions (default 1.0)")
    p.add_argument("--end-time", type=float, default=None, help="s per run (default: the model's)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="set a model field in every run, e.g. excitation.ramp_time=0.5 (repeatable)")
    p.add_argument("--swing-margin", type=float, default=0.9, help="largest allowed swing / the design's limit")
    p.add_argument("--method", choices=sorted(METHODS), default="nelder-mead")
    p.add_argument("--budget", type=int, default=30, help="most designs evaluated")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1, help="processes per design's grid")
    p.add_argument("--tolerances", type=Path, default=None, metavar="STUDY",
                   help="a tolerance study file whose [monte_carlo] gives the units of the yield constraint")
    p.add_argument("--min-yield", type=float, default=None, metavar="F",
                   help="fraction of units that must reach the study's target_percent (needs --tolerances)")
    p.add_argument("--yield-samples", type=int, default=None, metavar="N",
                   help="units per design (default: the study's samples)")
    p.add_argument("--yield-at", default=None, metavar="RPM,LOAD",
                   help="operating point of the units' runs (default: each design's worst grid point)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: results/<model>_optimize)")
    return p


def _bounds(items: list[str]) -> dict[str, tuple[float, float]]:
    out = {}
    for item in items:
        path, _, span = item.partition("=")
        lo, _, hi = span.partition(":")
        try:
            low, high = float(lo), float(hi)
        except ValueError:
            raise ModelError(f"expected PATH=LO:HI, got {item!r}", field="--vary") from None
        if not (path and math.isfinite(low) and math.isfinite(high) and low < high):
            raise ModelError(f"expected a field path and LO < HI, got {item!r}", field="--vary")
        out[path] = (low, high)
    return out


def _speeds(text: str) -> list[float]:
    parts = text.split(":")
    try:
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except (ValueError, IndexError):
        raise ModelError(f"expected A:B:N (rpm, rpm, count), got {text!r}", field="--speeds") from None
    if len(parts) != 3 or not (0 < a <= b and n >= 1 and math.isfinite(b)) or (n == 1 and a != b):
        raise ModelError(f"expected 0 < A <= B and N >= 1 (A = B for N = 1), got {text!r}", field="--speeds")
    return [a] if n == 1 else [a + (b - a) * k / (n - 1) for k in range(n)]


def _loads(text: str) -> list[float]:
    try:
        loads = [float(x) for x in text.split(",")]
    except ValueError:
        raise ModelError(f"expected comma-separated numbers, got {text!r}", field="--loads") from None
    if not loads or not all(math.isfinite(x) and x > 0 for x in loads):
        raise ModelError(f"expected load fractions > 0, got {text!r}", field="--loads")
    return loads


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    import cpva_mbs as cm
    from cpva_mbs.guards import writable_dir
    from cpva_mbs.studies.optimize import optimize_design

    variables, speeds, loads = _bounds(args.vary), _speeds(args.speeds), _loads(args.loads)
    if args.budget < 1:
        raise ModelError(f"expected a budget >= 1, got {args.budget}", field="--budget")
    model = cm.load_model(args.model)
    tolerances = _tolerances(args)
    out = writable_dir(args.out if args.out is not None else Path("results") / f"{Path(args.model).stem}_optimize",
                       "--out")
    found = optimize_design(model, variables, speeds, loads, end_time=args.end_time, overrides=parse_set(args.set) or None,
                            swing_margin=args.swing_margin,
                            method=METHODS[args.method], max_evaluations=args.budget, seed=args.seed,
                            workers=args.workers, tolerances=tolerances,
                            min_yield=args.min_yield if tolerances is not None else None,
                            yield_point=_yield_point(args.yield_at))
    print(found.summary())
    history = [{"values": dict(e.values), "objective": e.objective, "feasible": e.feasible,
                "worst_percent": e.worst_percent, "yield": e.yield_fraction,
                "yield_point": None if e.yield_point is None else {"speed_rpm": e.yield_point[0],
                                                                   "load": e.yield_point[1]}}
               for e in found.history]
    write_json(out / "optimization.json", {"model": str(args.model), "speeds_rpm": speeds, "loads": loads,
                                           "variables": {k: list(v) for k, v in variables.items()},
                                           "method": found.method, "best": history[found.history.index(found.best)],
                                           "start": history[0], "history": history, "message": found.message,
                                           "min_yield": found.min_yield, "target_percent": found.target_percent,
                                           "tolerances": None if args.tolerances is None else str(args.tolerances)})
    import matplotlib

    matplotlib.use("Agg")
    fig = found.plot()
    from cpva_mbs.fileio import atomic_open

    with atomic_open(out / "optimization.png", "wb") as fh:
        fig.savefig(fh, format="png", dpi=120)
    print(f"written to {out}/ (optimization.json, optimization.png)")
    return ExitCode.OK if found.best.feasible else ExitCode.SIMULATION_FAILED


def _tolerances(args: argparse.Namespace):
    """The yield constraint's Monte-Carlo spec from ``--tolerances`` (None without it)."""
    import dataclasses

    if args.tolerances is None:
        if args.min_yield is not None or args.yield_samples is not None:
            raise ModelError("--min-yield and --yield-samples need --tolerances STUDY", field="--tolerances")
        return None
    if args.min_yield is None:
        raise ModelError("--tolerances needs --min-yield F (a fraction in (0, 1])", field="--min-yield")
    if not 0.0 < args.min_yield <= 1.0:
        raise ModelError(f"expected a fraction in (0, 1], got {args.min_yield}", field="--min-yield")
    from cpva_mbs.studies.monte_carlo import load_tolerances

    spec = load_tolerances(args.tolerances)
    if spec.target_percent is None:
        raise ModelError("expected a target_percent in [monte_carlo] (the %Att a unit must reach)",
                         source=str(args.tolerances), field="monte_carlo.target_percent")
    if args.yield_samples is not None:
        if args.yield_samples < 1:
            raise ModelError(f"expected --yield-samples >= 1, got {args.yield_samples}", field="--yield-samples")
        spec = dataclasses.replace(spec, samples=args.yield_samples)
    return spec


def _yield_point(text: str | None) -> tuple[float, float] | None:
    """``--yield-at RPM,LOAD`` -> ``(speed_rpm, load)``."""
    if text is None:
        return None
    parts = text.split(",")
    try:
        speed, load = (float(x) for x in parts)
    except ValueError:
        raise ModelError(f"expected RPM,LOAD (two numbers), got {text!r}", field="--yield-at") from None
    if not (math.isfinite(speed) and math.isfinite(load) and speed > 0 and load > 0):
        raise ModelError(f"expected a speed > 0 rpm and a load > 0, got {text!r}", field="--yield-at")
    return speed, load
