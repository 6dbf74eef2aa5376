"""``cpva-mbs run-up MODEL``: simulate a run-up (``[run_up]``) and its baseline, order-track
the rotor acceleration against mean speed (:func:`cpva_mbs.analysis.run_up.run_up_orders`,
the order map, the swing per group against its limit), find the events (slot end, swing
limit, a swing past 90 deg, a turn over the pivot, jumps, roller lift-off and sliding:
:func:`cpva_mbs.analysis.run_up.run_up_events`),
print a short table and write the CSV, the events and the figures.

A run that stops (a rolling roller passing its slot end, a four-bar leaving its range, a
roller lifting off or sliding) is analysed up to there; the stop is an event, the files are
written (with the partial result, ``run_up_partial.npz``) and the command exits with
:attr:`ExitCode.SIMULATION_FAILED`. A stop before the first analysis window ends (inside the
excitation ramp) still writes the events and the partial result, without the CSV and figures.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cpva_mbs.cli.common import NO_LIMITS_HELP, default_out_dir, strict_json
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import ModelError, SimulationError
from cpva_mbs.core.fileio import atomic_open, write_json, write_text

if TYPE_CHECKING:
    from cpva_mbs.analysis.run_up import RunUpEvent, RunUpOrders

NAME = "run-up"
TABLE_ROWS = 10
"""Speeds the printed table shows (spread evenly over the swept range)."""
FILES = {"csv": "run_up_orders.csv", "events": "events.json", "orders_figure": "orders.png",
         "order_map_figure": "order_map.png", "swing_figure": "swing.png", "partial": "run_up_partial.npz"}
"""The files a run-up writes in its output folder, by name (``partial``: only when the run
stopped; the CSV and figures only when a window could be analysed)."""
MIN_WINDOW_SAMPLES = 4
"""Fewest angle samples of one analysis window (:func:`cpva_mbs.analysis.orders.window_starts`)."""


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``run-up`` subcommand to an argparse subparser collection."""
    p = subparsers.add_parser(NAME, help="run-up of a model with [run_up]: order amplitudes, swing and events vs rpm")
    p.add_argument("model", help="model file (TOML) with a [run_up] section")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: results/<model name>_run_up; results/<model name> "
                        "when the name already ends in _run_up)")
    p.add_argument("--no-baseline", action="store_true", help="skip the run without absorbers")
    p.add_argument("--revolutions", type=float, default=None,
                   help="window length in rotor revolutions (default 8: orders on a 1/8 grid)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)
    return p


def _model(args: argparse.Namespace):
    import cpva_mbs as cm

    if args.revolutions is not None and not (math.isfinite(args.revolutions) and args.revolutions > 0):
        raise ModelError(f"expected a number of revolutions > 0, got {args.revolutions!r}", field="--revolutions")
    model = cm.load_model(args.model)
    if model.run_up is None:
        raise ModelError("expected a [run_up] section (start_rpm, end_rpm, duration, hold) that sweeps the mean "
                         "speed; `cpva-mbs simulate` runs a model at constant speed", source=str(args.model),
                         field="run_up")
    return model


def check_windows(model, revolutions: float, *, flag_given: bool = False) -> None:
    """Refuse, before the run, a window that no analysis could fill: fewer than
    :data:`MIN_WINDOW_SAMPLES` angle samples in ``revolutions`` (rotor revolutions per
    window), or a run that covers less than one window after the analysis start (the end of
    the excitation ramp; 0 s on a driveline) at the reference speed of ``[run_up]``.

    Raises
    ------
    ModelError
        Naming the model file and ``--revolutions`` (``flag_given``) or
        ``excitation.ramp_time``, with the revolutions the run covers.
    """
    from cpva_mbs.analysis.run_up import DEFAULT_REVOLUTIONS
    from cpva_mbs.analysis.run_up_tracking import default_samples_per_revolution, excitation_orders

    try:
        orders = excitation_orders(model, "run-up")
    except ValueError:
        return  # no orders: the analysis says so itself
    per_revolution = default_samples_per_revolution(model, max(orders))
    if int(round(revolutions * per_revolution)) < MIN_WINDOW_SAMPLES:
        raise ModelError(f"a window of {revolutions:g} revolutions holds {revolutions * per_revolution:.3g} angle "
                         f"samples ({per_revolution} per revolution), fewer than {MIN_WINDOW_SAMPLES}: use --revolutions "
                         f">= {MIN_WINDOW_SAMPLES / per_revolution:.3g} (default {DEFAULT_REVOLUTIONS:g})",
                         source=model.path, field="--revolutions")
    own_engine = model.rotor.own_engine  # its engine (a driveline's) fires from t = 0: no ramp to skip
    start = 0.0 if own_engine else float(model.excitation.ramp_time)
    end = float(model.simulation.end_time)
    ramp = model.run_up  # the reference speed is linear between these times: the trapezoid rule is exact
    t = np.unique(np.clip([start, ramp.hold, ramp.end_time, end], start, max(end, start)))
    w = np.asarray(ramp.speed(np, t), float)
    covered = float(np.sum(0.5 * (w[1:] + w[:-1]) * np.diff(t))) / (2.0 * math.pi)
    if covered < revolutions:
        since = (f"0 s (a {model.rotor.type})" if own_engine
                 else f"the end of the excitation ramp (excitation.ramp_time = {start:g} s)")
        raise ModelError(
            f"the analysis from {since} to the end of the run ({end:g} s) covers {covered:.3g} rotor revolutions at "
            f"the reference speed, less than one window of {revolutions:g} revolutions (--revolutions): lower "
            f"--revolutions{'' if own_engine else ' or excitation.ramp_time'}, or lengthen the run (run_up.hold, "
            "run_up.duration, simulation.end_time)", source=model.path,
            field="--revolutions" if flag_given or own_engine else "excitation.ramp_time")


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    import cpva_mbs as cm
    from cpva_mbs.analysis.run_up import DEFAULT_REVOLUTIONS, run_up_events, run_up_order_map, run_up_orders
    from cpva_mbs.run.guards import writable_dir

    model = _model(args)
    revolutions = args.revolutions if args.revolutions is not None else DEFAULT_REVOLUTIONS
    check_windows(model, revolutions, flag_given=args.revolutions is not None)
    out = writable_dir(args.out if args.out is not None else default_out_dir(args.model, "run_up"),
                       "--out")  # before the run: a refused folder costs no simulation
    progress = False if args.quiet else None
    stopped: SimulationError | None = None
    failed = out / FILES["partial"]  # the run up to a stop, a failure or Ctrl-C
    failed.unlink(missing_ok=True)
    try:
        result = cm.simulate(model, full_history=True, progress=progress, failed_result_path=failed)
    except SimulationError as exc:
        if exc.partial is None:
            raise
        stopped, result = exc, exc.partial
    def too_early(exc: ValueError) -> SimulationError:
        """The stopped run cannot be analysed: its stop event and partial result are written."""
        _write_early_stop(out, args, model, result, stopped, str(exc))
        return SimulationError(f"{stopped} (too early to analyse: {exc}); the stop event and the partial result are "
                               f"written to {out}/ ({FILES['events']}, {FILES['partial']})", partial=stopped.partial,
                               time=stopped.time)

    if stopped is not None:  # a run stopped before its first window needs no baseline
        try:
            run_up_orders(result, revolutions=revolutions)
        except ValueError as exc:
            raise too_early(exc) from None
    baseline = None
    if not args.no_baseline and model.absorbers:
        try:
            baseline = cm.simulate_baseline(model, cache=False, full_history=True, progress=progress)
        except SimulationError as exc:
            raise SimulationError(f"the run without absorbers failed: {exc}", partial=exc.partial,
                                  time=exc.time) from None
    try:
        orders = run_up_orders(result, revolutions=revolutions, baseline=baseline)
        order_map = run_up_order_map(result, revolutions=revolutions)
    except ValueError as exc:
        if stopped is None:
            raise ModelError(f"the run-up cannot be analysed with windows of --revolutions {revolutions:g} from the "
                             f"end of the excitation ramp (excitation.ramp_time): {exc}",
                             source=str(args.model)) from None
        raise too_early(exc) from None
    events = run_up_events(orders, result, stopped_at=None if stopped is None else stopped.time)
    files = _write(out, args, model, orders, order_map, events, stopped)
    if stopped is not None:
        files["partial"] = str(result.save(out / FILES["partial"]))
    else:
        (out / FILES["partial"]).unlink(missing_ok=True)  # a stop of an earlier run is outdated now
    print(model.meta.title)
    print(_table(orders))
    print(_events_text(events))
    if result.meta.get("handover"):
        print(f"hand-over to the {result.meta['handover'].get('to', 'penalty')} model: {result.meta['handover']['reason']}")
    print(f"wall time {result.wall_time:.2f} s" + (f" (baseline {baseline.wall_time:.2f} s)" if baseline else "")
          + f"; written to {out}/ ({', '.join(Path(f).name for f in files.values())})")
    if stopped is not None:
        at = next((e for e in events if e.stopped_run), None)
        where = f" ({at.speed_rpm:.0f} rpm)" if at is not None else ""
        print(f"cpva-mbs: simulation stopped at t = {stopped.time:.4g} s{where}: {stopped}; analysed up to there, "
              f"results written to {out}/", file=sys.stderr)
        return ExitCode.SIMULATION_FAILED
    return ExitCode.OK


def csv_columns(orders: RunUpOrders) -> dict[str, np.ndarray]:
    """The CSV's columns: window centre (s), mean speed (rpm), per order its amplitude with
    absorbers and, with a baseline, without (rad/s^2: the baseline's windows interpolated to
    this run's window centres, both runs following the same speed reference), the largest
    |swing| per group (rad)."""
    columns = {"time_s": orders.time, "speed_rpm": orders.speed_rpm}
    for k, order in enumerate(orders.orders):
        columns[f"order_{order:g}_rad_s2"] = orders.amplitude[:, k]
        if orders.baseline is not None:
            base = orders.baseline
            columns[f"order_{order:g}_without_absorbers_rad_s2"] = np.interp(orders.time, base.time, base.order(order))
    for group, peak in orders.group_swing_max.items():
        columns[f"swing_max_{group}_rad"] = peak
    return columns


def _write(out: Path, args, model, orders, order_map, events, stopped) -> dict[str, str]:
    """The CSV, the events and the figures in ``out`` (each atomically); their paths by name."""
    columns = csv_columns(orders)
    rows = [",".join(columns)]
    rows += [",".join(repr(float(v)) for v in row) for row in zip(*columns.values())]
    files = {"csv": str(write_text(out / FILES["csv"], "\n".join(rows) + "\n"))}
    stop = None
    if stopped is not None:
        at = next((e for e in events if e.stopped_run), None)
        stop = {"time_s": stopped.time, "speed_rpm": at.speed_rpm if at is not None else None, "message": str(stopped)}
    summary = {
        "model": str(args.model),
        "title": model.meta.title,
        "complete": stopped is None,
        "analysed": True,
        "stopped": stop,
        "revolutions": orders.revolutions,
        "orders": list(orders.orders),
        "speed_range_rpm": [float(np.min(orders.speed_rpm)), float(np.max(orders.speed_rpm))],
        "swing_limits_rad": orders.swing_limits,
        "events": [e.to_dict() for e in events],
        "partial_result": None if stopped is None else str(out / FILES["partial"]),
    }
    files["events"] = str(write_json(out / FILES["events"], strict_json(summary)))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for name, draw in (("orders_figure", orders.plot), ("order_map_figure", order_map.plot),
                       ("swing_figure", orders.plot_swing)):
        fig = draw().figure
        with atomic_open(out / FILES[name], "wb") as fh:
            fig.savefig(fh, format="png", dpi=120)
        plt.close(fig)
        files[name] = str(out / FILES[name])
    return files


def _write_early_stop(out: Path, args, model, result, stopped: SimulationError, reason: str) -> None:
    """For a run that stopped before one window could be analysed: ``events.json`` with the
    stop as its event and the partial result (each atomically); the CSV and figures of an
    earlier run in ``out`` are removed, as they do not belong to this one."""
    from cpva_mbs.analysis.run_up import mean_speed_at, stop_event
    from cpva_mbs.model.labels import groups

    time = np.asarray(result.time, float)
    at = float(stopped.time) if stopped.time is not None else (float(time[-1]) if len(time) else math.nan)
    if len(time) > 1:
        speed = float(mean_speed_at(time, result.channel("rotor"), at))
    else:
        speed = float(model.run_up.start_rpm)
    limits = dict(result.meta.get("swing_limits") or {})
    event = stop_event(stopped.violation or result.meta.get("violation"), at, speed, limits, groups(model))
    for name in ("csv", "orders_figure", "order_map_figure", "swing_figure"):
        (out / FILES[name]).unlink(missing_ok=True)
    partial = result.save(out / FILES["partial"])
    summary = {
        "model": str(args.model),
        "title": model.meta.title,
        "complete": False,
        "analysed": False,
        "stopped": {"time_s": at, "speed_rpm": speed, "message": str(stopped)},
        "not_analysed": f"too early to analyse: {reason}",
        "revolutions": None,
        "orders": [],
        "speed_range_rpm": None,
        "swing_limits_rad": limits,
        "events": [] if event is None else [event.to_dict()],
        "partial_result": str(partial),
    }
    write_json(out / FILES["events"], strict_json(summary))


def table_rows(orders: RunUpOrders, count: int = TABLE_ROWS) -> list[int]:
    """Window indices at ``count`` speeds spread evenly over the swept range (the window
    nearest each), in time order."""
    speed = np.asarray(orders.speed_rpm, float)
    if not len(speed):
        return []
    targets = np.linspace(speed.min(), speed.max(), count)
    return sorted({int(np.argmin(np.abs(speed - s))) for s in targets})


def _table(orders: RunUpOrders) -> str:
    head = [f"{'rpm':>7}", f"{'t [s]':>7}"]
    for order in orders.orders:
        head.append(f"{f'order {order:g}':>10}")
        if orders.baseline is not None:
            head.append(f"{'without':>10}")
    for group, limit in orders.swing_limits.items():
        head.append(f"{f'swing {group}':>{max(12, len(group) + 6)}}")
    lines = ["  ".join(head) + "   (order amplitudes in rad/s^2, max |swing| in rad)"]
    csv = csv_columns(orders)
    for i in table_rows(orders):
        cells = [f"{orders.speed_rpm[i]:7.0f}", f"{orders.time[i]:7.2f}"]
        for order in orders.orders:
            cells.append(f"{csv[f'order_{order:g}_rad_s2'][i]:10.4g}")
            if orders.baseline is not None:
                cells.append(f"{csv[f'order_{order:g}_without_absorbers_rad_s2'][i]:10.4g}")
        for group in orders.swing_limits:
            cells.append(f"{orders.group_swing_max[group][i]:>{max(12, len(group) + 6)}.4f}")
        lines.append("  ".join(cells))
    limits = ", ".join(f"{g} {v:.4g} rad" for g, v in orders.swing_limits.items() if v is not None)
    if limits:
        lines.append(f"swing limits: {limits}")
    return "\n".join(lines)


def _events_text(events: list[RunUpEvent]) -> str:
    if not events:
        return "events: none"
    return "events:\n" + "\n".join(f"  {e.kind:<11} {e.speed_rpm:6.0f} rpm  t = {e.time:7.3f} s  {e.message}"
                                   for e in events)


