"""``cpva-mbs simulate MODEL``: run a model and its baseline (:func:`cpva_mbs.workflows.pipeline.run_case`),
print the attenuation and write the results, the summary and the figures."""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from cpva_mbs.cli.common import (FULL_HISTORY_HELP, NO_LIMITS_HELP, RAMP_WINDOW_HELP, check_positive_seconds,
                                 strict_json)
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import ModelError, SimulationError, SimulationInterrupted
from cpva_mbs.core.fileio import write_json
from cpva_mbs.core.options import BASELINES

if TYPE_CHECKING:
    from cpva_mbs.model.spec import Model
    from cpva_mbs.run.results import Result

NAME = "simulate"


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``simulate`` subcommand to an argparse subparser collection."""
    sim = subparsers.add_parser(NAME, help="run a model and its baseline; print the attenuation")
    sim.add_argument("model", help="model file (TOML)")
    sim.add_argument("--out", type=Path, default=None, help="output folder (default: results/<model name>)")
    sim.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the table")
    sim.add_argument("--baseline", choices=BASELINES, default=None,
                     help="reference run: absorbers removed (default) or pendula locked (same inertia)")
    sim.add_argument("--end-time", type=float, default=None, help="override simulation.end_time, s")
    sim.add_argument("--step", type=float, default=None, help="override the fixed time step, s")
    sim.add_argument("--steady-from", type=float, default=None, help="override analysis.steady_from, s")
    sim.add_argument("--cache", type=Path, default=None, help="baseline cache folder (default: ~/.cache/cpva_mbs)")
    sim.add_argument("--no-cache", action="store_true", help="always rerun the baseline")
    sim.add_argument("--no-plots", action="store_true", help="skip the figures")
    sim.add_argument("--quiet", action="store_true", help="no progress bar")
    sim.add_argument("--full-history", action="store_true", help=FULL_HISTORY_HELP)
    sim.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)
    sim.add_argument("--allow-ramp-window", action="store_true", help=RAMP_WINDOW_HELP)
    return sim


def _model(args: argparse.Namespace) -> Model:
    """The model file with the command's overrides (baseline kind, window start, end time)."""
    import cpva_mbs as cm
    from cpva_mbs.workflows.pipeline import check_model

    check_positive_seconds("--end-time", args.end_time)
    check_positive_seconds("--step", args.step)
    model = cm.load_model(args.model)
    if args.baseline:
        model = replace(model, analysis=replace(model.analysis, baseline=args.baseline))
    check_model(model, source=args.model)  # before the window options, which need an excitation
    if args.steady_from is not None:
        if not (math.isfinite(args.steady_from) and args.steady_from >= 0):
            raise ModelError(f"expected a time >= 0 s, got {args.steady_from!r}", field="--steady-from")
        model = replace(model, analysis=replace(model.analysis, steady_from=args.steady_from))
    if args.end_time is not None:
        model = model.with_end_time(args.end_time)
        if model.steady_from() >= args.end_time:
            if args.steady_from is not None:
                raise ModelError(f"--steady-from {args.steady_from} s is not before --end-time {args.end_time} s")
            # A shortened run keeps the default window rule rather than an explicit start
            # that now lies past its end.
            model = replace(model, analysis=replace(model.analysis, steady_from=None))
            print(f"cpva-mbs: note: steady window now starts at {model.steady_from():g} s", file=sys.stderr)
    return model


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    from cpva_mbs.run.cache import default_cache_dir
    from cpva_mbs.run.guards import writable_dir
    from cpva_mbs.workflows.pipeline import run_case

    model = _model(args)
    stem = Path(args.model).stem
    out = args.out if args.out is not None else Path("results") / stem
    cache = False if args.no_cache else (args.cache if args.cache is not None else default_cache_dir())
    run_path = out / f"{stem}.npz"
    failed_path = out / f"{stem}_failed.npz"
    ran: list[Result] = []  # the run with absorbers, once saved: a later failure is the baseline's

    def folders() -> None:  # only once every check has passed: a refused run leaves nothing behind
        writable_dir(out, "--out")
        if cache is not False:
            writable_dir(cache, "--cache" if args.cache is not None
                         else "cache folder (--cache, $CPVA_MBS_CACHE or --no-cache)")

    def save(result: Result) -> None:
        failed_path.unlink(missing_ok=True)  # an older failure of this model is outdated now
        result.save(run_path)
        ran.append(result)

    progress = False if args.quiet else None
    try:
        case = run_case(model, step=args.step, cache=cache, progress=progress, failed_result_path=failed_path,
                        limits=not args.no_limits, full_history=args.full_history,
                        allow_ramp_window=args.allow_ramp_window, before_run=folders, on_run=save)
    except (SimulationError, SimulationInterrupted) as exc:
        if not ran:
            # the earlier complete result of this model no longer belongs to this run's output
            for stale in (run_path, out / f"{stem}_baseline.npz", out / f"{stem}_summary.json"):
                stale.unlink(missing_ok=True)
            raise
        if not isinstance(exc, SimulationInterrupted):
            raise
        partial = out / f"{stem}_baseline_failed.npz"
        if exc.partial is not None:
            exc.partial.save(partial)
        raise SimulationInterrupted(
            f"{exc}; the run with absorbers is complete in {run_path}"
            + (f", the baseline up to the interrupt in {partial}" if exc.partial is not None else ""),
            time=exc.time, path=str(partial)) from None
    result, baseline, att, contact = case.result, case.baseline, case.attenuation, case.contact
    base_path = baseline.save(out / f"{stem}_baseline.npz")
    files = {"result": str(run_path), "baseline": str(base_path)}
    if not args.no_plots:
        files.update(_figures(att, result, out, stem))
    summary = {
        "model": str(args.model),
        "title": model.meta.title,
        **att.to_dict(),
        "wall_time_s": result.wall_time,
        "baseline_wall_time_s": baseline.wall_time,
        "baseline_cached": bool(baseline.meta.get("cached")),
        "baseline_cache_origin": _cache_origin(baseline, cache),
        "baseline_kind": model.analysis.baseline,
        "step_s": result.meta["step"],
        "solver": result.meta["solver"],
        "end_time_s": float(result.time[-1]),
        "formulation": result.meta.get("formulation"),
        "numerical_detuning": result.meta.get("numerical_detuning"),
        "files": files,
    }
    if contact is not None:
        summary["contact_summary"] = contact
    if case.unison is not None:
        summary["unison"] = case.unison.to_dict()
    summary = strict_json(summary)  # strict JSON: no NaN; say why a value is null
    write_json(out / f"{stem}_summary.json", summary)
    if args.json:  # the table prints them itself
        for warning in (att.swing_warning, att.speed_warning):
            if warning:
                print(f"cpva-mbs: warning: {warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(summary, indent=None, allow_nan=False))
        return ExitCode.OK
    print(att.table())
    if contact is not None:
        print(_contact_line(contact))
        if contact.get("handover"):
            print(f"hand-over to the {contact['handover'].get('to', 'penalty')} model: {contact['handover']['reason']}")
    if case.unison is not None:
        print(case.unison.line())
    print(
        f"solver {summary['solver']} step {summary['step_s']:g} s (numerical detuning "
        f"{', '.join(f'{d:.2g}' for d in summary['numerical_detuning'] or [])}); wall time {result.wall_time:.3f} s "
        f"(baseline {baseline.wall_time:.3f} s{', cached' if summary['baseline_cached'] else ''})"
    )
    if summary["baseline_cache_origin"]:
        print(f"baseline {summary['baseline_cache_origin']}")
    print(f"written to {out}/")
    return ExitCode.OK


def _cache_origin(baseline: Result, cache) -> str | None:
    """For a baseline reused from the cache that another checkout wrote, where it came from
    (:func:`cpva_mbs.run.cache.origin_note`), else None."""
    from cpva_mbs.run.cache import origin_note

    if cache is False or not baseline.meta.get("cached"):
        return None
    return origin_note(baseline.meta, cache)


def _contact_line(contact: dict) -> str:
    """The roller contact summary as one line (forces N, penetration um, slip m/s)."""
    used = contact.get("model_used")
    line = (f"contact ({', '.join(used) if isinstance(used, list) else used} model): "
            f"normal force {contact['min_normal_force_n']:.4g} N min, max penetration "
            f"{contact['max_penetration_m'] * 1e6:.3f} um, max slip {contact['max_slip_velocity_m_s']:.3g} m/s, "
            f"lift-off: {'yes' if contact['lift_off'] else 'no'}")
    if "max_friction_use" in contact:
        line += (f", friction use {contact['max_friction_use']:.3g}, "
                 f"slot travel {contact['max_slot_travel']:.3g}")
    return line


def _figures(att, result, out: Path, stem: str) -> dict[str, str]:
    """The attenuation and swing figures (PNG) in ``out``; returns their paths by name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cpva_mbs.plots import plot_swing

    files = {}
    fig = att.plot()
    path = out / f"{stem}_attenuation.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    files["attenuation_figure"] = str(path)
    fig = plot_swing(result, window=att.spectrum_with.window)
    path = out / f"{stem}_swing.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    files["swing_figure"] = str(path)
    return files
