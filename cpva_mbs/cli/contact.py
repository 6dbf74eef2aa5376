"""``cpva-mbs contact MODEL``: run a model with roller groups or end stops and report its
contact events per contact, a roller or a pendulum's end stops (impacts and landings, the
largest impact speed, peak force, sliding and lifted time), and every hand-over between
contact models; writes the result, ``events.json`` and a timeline. A model without engine
orders is fine here (a torque transient alone): no attenuation is computed."""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from cpva_mbs.cli.common import NO_LIMITS_HELP, check_positive_seconds, strict_json
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.fileio import write_json

NAME = "contact"


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``contact`` subcommand to an argparse subparser collection."""
    p = subparsers.add_parser(NAME, help="run a model with rollers or end stops; report its contact events and "
                                         "hand-overs")
    p.add_argument("model", help="model file (TOML) with roller_slot or roller_path groups or [absorbers.stops] "
                                 "end stops")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: results/<model name>)")
    p.add_argument("--end-time", type=float, default=None, help="override simulation.end_time, s")
    p.add_argument("--step", type=float, default=None, help="override the output step (the rolling model's), s")
    p.add_argument("--from", dest="start", type=float, default=0.0, help="start of the reported window, s")
    p.add_argument("--no-plots", action="store_true", help="skip the timeline figure")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)
    return p


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    import cpva_mbs as cm
    from cpva_mbs.analysis.contact_events import contact_events
    from cpva_mbs.run.guards import writable_dir

    check_positive_seconds("--end-time", args.end_time)
    check_positive_seconds("--step", args.step)
    if not (math.isfinite(args.start) and args.start >= 0.0):
        raise ModelError(f"expected a time >= 0 s, got {args.start!r}", field="--from")
    model = cm.load_model(args.model)
    if not any(g.contact_model is not None for g in model.absorbers):
        raise ModelError("the model has no roller group (roller_slot, roller_path) and no end stops "
                         "([absorbers.stops]): no contact to report",
                         source=str(args.model))
    if args.end_time is not None:
        model = model.with_end_time(args.end_time)
    if args.start >= model.simulation.end_time:
        raise ModelError(f"{args.start} s is not before the end time {model.simulation.end_time} s",
                         field="--from")
    stem = Path(args.model).stem
    out = args.out if args.out is not None else Path("results") / stem
    writable_dir(out, "--out")
    failed = out / f"{stem}_failed.npz"
    result = cm.simulate(model, step=args.step, progress=False if args.quiet else None, failed_result_path=failed,
                         limits=not args.no_limits)
    failed.unlink(missing_ok=True)
    result.save(out / f"{stem}.npz")
    events = contact_events(result, start=args.start)
    handovers = result.meta.get("handovers") or []
    summary = {"model": str(args.model), "title": model.meta.title, "contact_models": result.meta.get("contact_models"),
               "handovers": handovers, "segments": result.meta.get("segments"),
               "wall_time_s": result.meta.get("wall_time_s"), "events": events.to_dict() if events else None}
    write_json(out / f"{stem}_events.json", strict_json(summary))
    if events is not None:
        print(events.table())
    print(f"contact models: {', '.join(str(m) for m in result.meta.get('contact_models') or [])}; "
          f"{len(handovers)} hand-over(s)")
    for h in handovers[:20]:
        print(f"  {h['time_s']:.6g} s  {h['from']} -> {h['to']}  ({h['condition']})")
    if len(handovers) > 20:
        print(f"  ... {len(handovers) - 20} more in {stem}_events.json")
    if not args.no_plots and events is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = events.plot()
        fig.savefig(out / f"{stem}_events.png", dpi=120)
        plt.close(fig)
    print(f"wall time {result.meta.get('wall_time_s', float('nan')):.3f} s; written to {out}/", file=sys.stdout)
    return ExitCode.OK
