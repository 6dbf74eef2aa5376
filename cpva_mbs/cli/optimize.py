"""``cpva-mbs optimize MODEL --vary PATH=LO:HI ...``: search model fields within bounds for the
best worst-case %Att over a speed x load grid (:func:`cpva_mbs.workflows.studies.optimize.optimize_design`),
print the start and best designs, write ``optimization.json`` (every evaluated design) and
``optimization.png`` (objective per evaluation) atomically. With ``--tolerances STUDY
--min-yield F`` a design must also keep a fraction F of its Monte-Carlo production units (the
study's ``[monte_carlo]`` distributions, seed and target) at the target %Att at its worst grid
point. Exits 3 when no feasible design was found (every evaluation saturated, failed, swung
beyond the margin or missed the yield).

Every grid run's evaluation is cached in ``OUT/results``, so the same command run again reuses
it. ``optimization.json`` is rewritten (``"partial": true``) after each design while the search
runs. SIGINT (Ctrl-C) and SIGTERM stop the workers at once, write the designs evaluated so far
(``optimization.json`` with ``"partial": true``) and exit 130; the workers also die with this
process when it is killed."""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from cpva_mbs.cli.common import NO_LIMITS_HELP, RAMP_WINDOW_HELP, check_positive_seconds, default_out_dir, parse_set
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.fileio import write_json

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
    p.add_argument("--workers", type=int, default=1,
                   help="processes running a design's grid runs (default 1; at most one per CPU and per run is "
                        "started; above 256 is refused)")
    p.add_argument("--allow-ramp-window", action="store_true", help=RAMP_WINDOW_HELP)
    p.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)
    p.add_argument("--tolerances", type=Path, default=None, metavar="STUDY",
                   help="a tolerance study file whose [monte_carlo] gives the units of the yield constraint")
    p.add_argument("--min-yield", type=float, default=None, metavar="F",
                   help="fraction of units that must reach the study's target_percent (needs --tolerances)")
    p.add_argument("--yield-samples", type=int, default=None, metavar="N",
                   help="units per design (default: the study's samples)")
    p.add_argument("--yield-at", default=None, metavar="RPM,LOAD",
                   help="operating point of the units' runs (default: each design's worst grid point)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: results/<model>_optimize, or results/<model> when the model "
                        "file's name already ends in _optimize)")
    return p


def _bounds(items: list[str]) -> dict[str, tuple[float, float]]:
    """``--vary PATH=LO:HI`` options -> ``{path: (low, high)}``; a field given twice (also
    spelt differently: ``absorbers[0].mass``, ``absorbers.0.mass``) is refused."""
    from cpva_mbs.modelfile.paths import split_path

    out: dict[str, tuple[float, float]] = {}
    fields: dict[tuple, str] = {}
    for item in items:
        path, _, span = item.partition("=")
        lo, _, hi = span.partition(":")
        try:
            low, high = float(lo), float(hi)
        except ValueError:
            raise ModelError(f"expected PATH=LO:HI, got {item!r}", field="--vary") from None
        if not (path and math.isfinite(low) and math.isfinite(high) and low < high):
            raise ModelError(f"expected a field path and LO < HI, got {item!r}", field="--vary")
        try:
            parts = tuple(split_path(path))
        except ModelError as exc:
            raise ModelError(exc.reason, field="--vary") from None
        if parts in fields:
            raise ModelError(f"{path!r} is given twice (also as {fields[parts]!r}): give each field once",
                             field="--vary")
        fields[parts] = item
        out[path] = (low, high)
    return out


def _speeds(text: str) -> list[float]:
    parts = text.split(":")
    try:
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except (ValueError, IndexError):
        raise ModelError(f"expected A:B:N (rpm, rpm, count), got {text!r}", field="--speeds") from None
    if (len(parts) != 3 or not (0 < a <= b and n >= 1 and math.isfinite(b)) or (n == 1 and a != b)
            or (n > 1 and a == b)):
        raise ModelError(f"expected 0 < A <= B and N >= 1 (A = B for N = 1, A < B for N > 1: N distinct speeds), "
                         f"got {text!r}", field="--speeds")
    from cpva_mbs.run.guards import MAX_GRID_POINTS, check_count
    from cpva_mbs.workflows.studies.spec import check_grid_axis

    check_count(n, MAX_GRID_POINTS, what="speeds (every design runs each)", field="--speeds")  # before building them
    speeds = [a] if n == 1 else [a + (b - a) * k / (n - 1) for k in range(n)]
    return list(check_grid_axis(speeds, field="--speeds", unit="rpm"))


def _loads(text: str) -> list[float]:
    try:
        loads = [float(x) for x in text.split(",")]
    except ValueError:
        raise ModelError(f"expected comma-separated numbers, got {text!r}", field="--loads") from None
    if not loads or not all(math.isfinite(x) and x > 0 for x in loads):
        raise ModelError(f"expected load fractions > 0, got {text!r}", field="--loads")
    from cpva_mbs.workflows.studies.spec import check_grid_axis

    return list(check_grid_axis(loads, field="--loads"))  # as a map's [map] load


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    import cpva_mbs as cm
    from cpva_mbs.run.guards import writable_dir
    from cpva_mbs.workflows.studies.optimize import OptimizationInterrupted, optimize_design
    from cpva_mbs.workflows.studies.pool import check_workers, sigterm_as_interrupt

    from cpva_mbs.run.guards import MAX_GRID_POINTS, check_count, check_monte_carlo

    variables, speeds, loads = _bounds(args.vary), _speeds(args.speeds), _loads(args.loads)
    check_count(len(speeds) * len(loads), MAX_GRID_POINTS, field="--speeds x --loads",
                what=f"grid points ({len(speeds):,} speeds x {len(loads):,} loads, every design runs each)")
    if args.budget < 1:
        raise ModelError(f"expected a budget >= 1, got {args.budget}", field="--budget")
    check_workers(args.workers, field="--workers")  # as study: 1 to 256, capped at one per CPU
    check_positive_seconds("--end-time", args.end_time)
    if args.seed < 0 or args.seed >= 2 ** 32:
        raise ModelError(f"expected a seed from 0 to 2**32 - 1 (4294967295), got {args.seed}", field="--seed")
    model = cm.load_model(args.model)
    tolerances = _tolerances(args)
    if tolerances is not None:  # the units are drawn per design: refuse too many before the start design runs
        check_monte_carlo(tolerances.samples, sum(g.count for g in model.absorbers),
                          field="--yield-samples" if args.yield_samples is not None else "monte_carlo.samples",
                          source=None if args.yield_samples is not None else str(args.tolerances))
    out = writable_dir(args.out if args.out is not None else default_out_dir(args.model, "optimize"), "--out")
    cache = out / "results"

    def log(line: str) -> None:
        print(f"  {line}", file=sys.stderr)

    try:
        with sigterm_as_interrupt():  # SIGTERM stops like Ctrl-C: workers stopped, the history written
            found = optimize_design(model, variables, speeds, loads, end_time=args.end_time,
                                    overrides=parse_set(args.set) or None, swing_margin=args.swing_margin,
                                    method=METHODS[args.method], max_evaluations=args.budget, seed=args.seed,
                                    workers=args.workers, cache=cache, tolerances=tolerances,
                                    min_yield=args.min_yield if tolerances is not None else None,
                                    yield_point=_yield_point(args.yield_at), allow_ramp_window=args.allow_ramp_window,
                                    log=log, progress=lambda so_far: _write(out, args, so_far, speeds, loads, variables,
                                                                            partial=True, figure=False))
    except OptimizationInterrupted as exc:
        if exc.result is None:
            print(f"cpva-mbs: interrupted before the start design finished; its finished runs are cached in "
                  f"{cache}: run the same command again to reuse them", file=sys.stderr)
        else:
            _write(out, args, exc.result, speeds, loads, variables, partial=True)
            print(f"cpva-mbs: interrupted: {len(exc.result.history)} design evaluation(s) written to "
                  f"{out / 'optimization.json'} (partial); their runs are cached in {cache}: run the same command "
                  "again to reuse them", file=sys.stderr)
        return ExitCode.INTERRUPTED
    except ModelError as exc:
        raise _named(exc, args, variables) from None
    print(found.summary())
    _write(out, args, found, speeds, loads, variables, partial=False)
    print(f"written to {out}/ (optimization.json, optimization.png)")
    if not found.best.feasible:
        print(f"cpva-mbs: {args.model}: no feasible design among the {len(found.history)} evaluated; the best one: "
              f"{_infeasible(found.best, found.swing_margin, found.min_yield)}", file=sys.stderr)
        return ExitCode.SIMULATION_FAILED
    return ExitCode.OK


def _infeasible(design, swing_margin: float, min_yield: float | None) -> str:
    """Why ``design`` (a :class:`~cpva_mbs.workflows.studies.optimize.DesignEvaluation`) is infeasible:
    its first grid run that did not finish, else its largest swing, else its yield."""
    for p in design.points:
        if p.status != "complete" or not math.isfinite(p.percent):
            return f"{p.status} at {p.speed_rpm:g} rpm, load {p.load:g}: {p.error}"
    swung = max(design.points, key=lambda p: p.swing_ratio)
    if swung.swing_ratio > swing_margin:
        return (f"swing {swung.swing_ratio:.3g} x its limit at {swung.speed_rpm:g} rpm, load {swung.load:g} "
                f"(above --swing-margin {swing_margin:g})")
    if min_yield is not None and design.yield_fraction is not None and design.yield_fraction < min_yield:
        return f"yield {design.yield_fraction:.3g} below --min-yield {min_yield:g}"
    return "infeasible"


_API_FLAGS = {"seed": "--seed", "workers": "--workers", "swing_margin": "--swing-margin", "method": "--method",
              "max_evaluations": "--budget", "min_yield": "--min-yield", "yield_point": "--yield-at"}
""":func:`~cpva_mbs.workflows.studies.optimize.optimize_design`'s argument -> the flag that sets it."""


def _named(exc: ModelError, args: argparse.Namespace, variables: dict) -> ModelError:
    """``exc`` of the search, naming the model file and the flag that set the field."""
    source = exc.source or str(args.model)
    if exc.field in variables:
        return type(exc)(f"{exc.field}: {exc.reason}", source=source, field="--vary")
    if exc.field in _API_FLAGS:
        return type(exc)(exc.reason, source=source, field=_API_FLAGS[exc.field])
    reason = exc.reason
    if args.end_time is not None and exc.field in ("simulation.end_time", "analysis.steady_from"):
        reason += (f" (--end-time {args.end_time:g} sets simulation.end_time = {args.end_time:g} s and "
                   f"analysis.steady_from = {0.5 * args.end_time:g} s)")
    return type(exc)(reason, source=source, field=exc.field)


def _write(out: Path, args: argparse.Namespace, found, speeds: list[float], loads: list[float], variables: dict,
           *, partial: bool, figure: bool = True) -> None:
    """``optimization.json`` (every evaluated design; ``"partial"``: the search is not finished:
    written after each design while it runs, and when it is interrupted) and, with ``figure``,
    ``optimization.png``, atomically."""
    history = [{"values": dict(e.values), "objective": e.objective, "feasible": e.feasible,
                "worst_percent": e.worst_percent, "yield": e.yield_fraction,
                "yield_point": None if e.yield_point is None else {"speed_rpm": e.yield_point[0],
                                                                   "load": e.yield_point[1]},
                "cached_runs": sum(p.cached for p in (*e.points, *e.samples)),
                "runs": len(e.points) + len(e.samples)}
               for e in found.history]
    write_json(out / "optimization.json", {"model": str(args.model), "speeds_rpm": speeds, "loads": loads,
                                           "variables": {k: list(v) for k, v in variables.items()},
                                           "method": found.method, "best": history[found.history.index(found.best)],
                                           "start": history[0], "history": history, "message": found.message,
                                           "partial": partial,
                                           "min_yield": found.min_yield, "target_percent": found.target_percent,
                                           "tolerances": None if args.tolerances is None else str(args.tolerances),
                                           "gain": found.gain, "within_noise": found.within_noise,
                                           "noise": None if found.noise is None else found.noise.to_dict()})
    if not figure:
        return
    import matplotlib

    matplotlib.use("Agg")
    fig = found.plot()
    from cpva_mbs.core.fileio import atomic_open

    with atomic_open(out / "optimization.png", "wb") as fh:
        fig.savefig(fh, format="png", dpi=120)


def _tolerances(args: argparse.Namespace):
    """The yield constraint's Monte-Carlo spec from ``--tolerances`` (None without it)."""
    import dataclasses

    if args.tolerances is None:
        given = [flag for flag, value in (("--min-yield", args.min_yield), ("--yield-samples", args.yield_samples),
                                          ("--yield-at", args.yield_at)) if value is not None]
        if given:
            raise ModelError(f"{' and '.join(given)} need{'s' if len(given) == 1 else ''} --tolerances STUDY "
                             "(the yield constraint's units)", field="--tolerances")
        return None
    if args.min_yield is None:
        raise ModelError("--tolerances needs --min-yield F (a fraction in (0, 1])", field="--min-yield")
    if not 0.0 < args.min_yield <= 1.0:
        raise ModelError(f"expected a fraction in (0, 1], got {args.min_yield}", field="--min-yield")
    from cpva_mbs.workflows.studies.monte_carlo import load_tolerances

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
