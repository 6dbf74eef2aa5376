"""``cpva-mbs study STUDY``: run a study file's cases in parallel and write its report."""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

from cpva_mbs.cli.animate import add_animation_options
from cpva_mbs.cli.common import FULL_HISTORY_HELP, NO_LIMITS_HELP, RAMP_WINDOW_HELP, check_positive_seconds, parse_set
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import ModelError

NAME = "study"


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``study`` subcommand to an argparse subparser collection."""
    from cpva_mbs.workflows.studies.pool import MAX_WORKERS

    p = subparsers.add_parser(NAME, help="run every case of a study file (in parallel) and write its report")
    p.add_argument("study", help="study file (TOML)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: results/<study name>)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: all CPUs; at most one per CPU and per simulation is started; "
                        f"above {MAX_WORKERS} is refused)")
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="local processes (default) or a Dask cluster")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler, e.g. tcp://host:8786 (without it, --executor dask starts a local cluster)")
    p.add_argument("--cache", type=Path, default=None, help="simulation cache folder (default: OUT/results)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a model field in every case, e.g. simulation.end_time=4 (TOML value)")
    p.add_argument("--end-time", type=float, default=None,
                   help="override simulation.end_time, s (the steady window then starts at half of it)")
    p.add_argument("--json", action="store_true", help="print the case summaries as one JSON object")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)
    p.add_argument("--allow-ramp-window", action="store_true", help=RAMP_WINDOW_HELP)
    p.add_argument("--quiet", action="store_true", help="no progress bar, no per-case lines")
    p.add_argument("--full-history", action="store_true", help=FULL_HISTORY_HELP)
    p.add_argument("--animate", metavar="CASE", default=None,
                   help="render an animation of one case from the study's cache (run the study first); "
                        "the options below shape it")
    add_animation_options(p, out_flag="--animation-out")
    return p




def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    from cpva_mbs.core.fileio import json_safe
    from cpva_mbs.workflows.studies.report import write_report
    from cpva_mbs.workflows.studies.plan import check_study
    from cpva_mbs.workflows.studies.pool import check_workers, sigterm_as_interrupt
    from cpva_mbs.workflows.studies.runner import run_study
    from cpva_mbs.workflows.studies.spec import load_study, slug

    overrides = parse_set(args.set)
    if args.end_time is not None:
        check_positive_seconds("--end-time", args.end_time)
        overrides.setdefault("simulation.end_time", args.end_time)
        overrides.setdefault("analysis.steady_from", 0.5 * args.end_time)
    check_workers(args.workers, field="--workers")
    if args.scheduler and args.executor != "dask":
        raise ModelError("needs --executor dask", field="--scheduler")
    study = load_study(args.study, overrides=overrides)
    out = args.out if args.out is not None else Path("results") / slug(study.name)
    quiet = args.quiet or args.json
    if args.animate is not None:
        return _animate_case(args, study, out)
    given = [flag for flag, value, default in (("--start", args.start, None), ("--end", args.end, None),
                                               ("--speed", args.speed, 1.0), ("--fps", args.fps, 25.0),
                                               ("--frame", args.frame, "rotor"), ("--dpi", args.dpi, 80.0),
                                               ("--animation-out", args.animation_out, None)) if value != default]
    if given:
        what = "is an animation option" if len(given) == 1 else "are animation options"
        raise ModelError(f"{', '.join(given)} {what}: give --animate CASE too (the end of the simulated time is "
                         "--end-time)")
    # every case's size, window and step, and the folders, before anything runs
    check_study(study, out=out, cache=args.cache, limits=not args.no_limits, allow_ramp_window=args.allow_ramp_window)

    def log(line: str) -> None:
        print(f"  {line}", file=sys.stderr)

    try:
        with sigterm_as_interrupt():  # SIGTERM stops like Ctrl-C: workers stopped, finished files kept
            run_ = run_study(study, out, workers=args.workers, executor=args.executor, scheduler=args.scheduler,
                             cache_dir=args.cache, progress=False if quiet else None, log=None if quiet else log,
                             full_history=args.full_history)
            files = write_report(run_, figures=not args.no_plots)
    except KeyboardInterrupt:
        cache = args.cache if args.cache is not None else out / "results"
        print(f"cpva-mbs: interrupted: the finished cases are kept in {out / 'cases'} and their simulations in "
              f"{cache}; run the same command again to resume", file=sys.stderr)
        return ExitCode.INTERRUPTED
    if args.json:
        print(json.dumps(json_safe({"study": study.name, "wall_time_s": run_.wall_time_s, "workers": run_.workers,
                                    "parallel_efficiency": run_.parallel_efficiency, "cases": run_.summaries,
                                    "files": {k: str(v) for k, v in files.items()}}), default=str, allow_nan=False))
    else:
        print(_table(run_))
        if run_.simulated:
            how = (f"on {run_.workers} worker(s) ({run_.simulated} simulations run, parallel efficiency "
                   f"{100 * run_.parallel_efficiency:.0f} %)")
        elif not run_.failed:
            how = "(all from the cache)"
        else:
            how = f"(no simulation completed; {len(run_.failed)} case(s) failed)"
        print(f"{len(run_.summaries)} cases in {run_.wall_time_s:.1f} s wall {how}")
        if run_.saturated:
            print(f"{len(run_.saturated)} map point(s) saturated: the swing reached the design's slot end or "
                  "four-bar range there (docs/theory.md §10)")
        print(f"report: {files['markdown']} and {files['html']}")
    if run_.failed:
        print(f"cpva-mbs: {len(run_.failed)} case(s) failed: {', '.join(run_.failed)} (see the report)", file=sys.stderr)
        return ExitCode.SIMULATION_FAILED
    return ExitCode.OK


def _animate_case(args: argparse.Namespace, study, out: Path) -> int:
    """``--animate CASE``: the case's stored (compact) result from the study's cache, animated
    to ``--animation-out`` (default ``OUT/cases/<case>.gif``); nothing is simulated."""
    from cpva_mbs.run.cache import ResultCache
    from cpva_mbs.cli.animate import check_output, render
    from cpva_mbs.workflows.studies.analyses import ANALYSES
    from cpva_mbs.workflows.studies.spec import slug

    cases = {case.name: case for case in study.cases}
    if args.animate not in cases:
        shown = ", ".join(list(cases)[:10]) + (f", ... ({len(cases)} cases)" if len(cases) > 10 else "")
        raise ModelError(f"no case {args.animate!r} in the study; its cases: {shown}", field="--animate",
                         source=str(args.study))
    model = cases[args.animate].model()
    key = ANALYSES[study.analysis].cache_key(model, args.full_history)
    store = ResultCache(args.cache if args.cache is not None else out / "results")
    result, damaged = store.load(key)
    if result is None:
        state = f"damaged ({damaged})" if damaged else "not in the cache"
        raise ModelError(f"case {args.animate!r}: its result {store.path(key)} is {state}; run the study first "
                         f"(cpva-mbs study {args.study}, with the same options)", field="--animate")
    path = args.animation_out if args.animation_out is not None else out / "cases" / f"{slug(args.animate)}.gif"
    check_output(path, "--animation-out")
    render(args, result, model, path)
    print(f"written {path}")
    return ExitCode.OK


def _map_table(run_) -> str:
    """%Att of an operating map: a line per design and load, a column per speed ('sat': the
    swing reached the design's limit; 'undef': the run completed but its %Att is undefined,
    its reason in a line below the table; '-': failed or missing), and a line on the points
    whose speed warning fired (:func:`~cpva_mbs.workflows.studies.speed_warnings.speed_warning_text`)."""
    from cpva_mbs.analysis.operating_map import OperatingMap
    from cpva_mbs.workflows.studies.map_report import map_rows
    from cpva_mbs.workflows.studies.speed_warnings import speed_warning_text, speed_warnings

    grid = run_.study.operating_map
    omap = OperatingMap.from_rows(map_rows(run_), groups=tuple(dict.fromkeys(c.group for c in run_.study.cases)),
                                  speed_rpm=grid.speed_rpm, load=grid.load)
    lines = ["%Att by speed [rpm]", f"{'design':<10} {'load':>5} " + " ".join(f"{v:>6.0f}" for v in omap.speed_rpm)]
    undefined = omap.undefined()
    for g, group in enumerate(omap.groups):
        for j, load in enumerate(omap.load):
            cells = ["   sat" if st == "saturated" else " undef" if nan else (f"{p:6.1f}" if st == "complete" else "     -")
                     for p, st, nan in zip(omap.percent[g, j], omap.status[g, j], undefined[g, j])]
            lines.append(f"{group:<10} {100 * load:4.0f}% " + " ".join(cells))
    if undefined.any():
        reasons = sorted({str(r) for r in omap.percent_reason[undefined] if str(r)}) or ["the value is not a number"]
        lines.append(f"undef: %Att undefined at {int(undefined.sum())} point(s), counted as below any level: "
                     + "; ".join(reasons))
    lines.append(speed_warning_text(speed_warnings([(c.name, run_.summaries.get(c.name)) for c in run_.study.cases]),
                                    "points"))
    return "\n".join(lines)


_IMPACTS = re.compile(r"^impacts_(?!per_s_)(.+)$")
"""A case's flat impact count of one phase (``impacts_<phase>``,
:data:`cpva_mbs.workflows.studies.rattle_report.FLAT_KEYS`)."""


def rattle_headline(summary: dict) -> tuple[int | None, float | None] | None:
    """A case's rattle headline: its impact count and largest impact velocity (m/s) over its
    phases, from the summary's ``"rattle"`` totals, else its ``values_out``
    (``impacts_<phase>``, ``max_impact_velocity_<phase>_m_s``).

    The count is the sum over the phases, the velocity the largest; a case whose phases
    include ``"all"`` (the whole run, which the other phases overlap) takes that phase's.
    None for a case without rattle metrics (no contact diagnostics); ``(None, None)`` for
    undefined ones; a velocity None when no impact has a known velocity.
    """
    rattle = summary.get("rattle")
    if rattle is not None:
        totals = rattle.get("totals") if isinstance(rattle, dict) else None
        if not totals:
            return None, None
        phases = {name: (t.get("impacts"), t.get("max_impact_velocity_m_s")) for name, t in totals.items()}
    else:
        out = summary.get("values_out") or {}
        phases = {m[1]: (out[key], out.get(f"max_impact_velocity_{m[1]}_m_s"))
                  for key in out if (m := _IMPACTS.match(key))}
        if not phases:
            return None
    if "all" in phases:
        phases = {"all": phases["all"]}
    counts = [c for c, _ in phases.values()]
    speeds = [v for _, v in phases.values() if isinstance(v, (int, float)) and math.isfinite(v)]
    count = None if any(not isinstance(c, (int, float)) or not math.isfinite(c) for c in counts) else int(sum(counts))
    return count, (max(speeds) if speeds else None)


def _rattle_cells(summary: dict) -> str:
    """The two rattle columns of a case (``n/a``: undefined or not monitored)."""
    head = rattle_headline(summary) or (None, None)
    count, speed = head
    return f"{count if count is not None else 'n/a':>7} {format(speed, '.4g') if speed is not None else 'n/a':>13}"


def _table(run_) -> str:
    """The case table printed after a study: %Att and order-wise values, the start-up metrics,
    or a Monte-Carlo study's yield, quantiles and ranking. When some complete case has rattle
    metrics, every case gets their headline (:func:`rattle_headline`): impacts and the largest
    impact velocity (m/s), ``n/a`` where undefined."""
    if run_.study.operating_map is not None:
        return _map_table(run_)
    if getattr(run_.study, "monte_carlo", None) is not None:  # the yield, quantiles and ranking, not every sample
        from cpva_mbs.workflows.studies.monte_carlo_report import monte_carlo_text

        return monte_carlo_text(run_)
    rattle = any(s.get("status") == "complete" and rattle_headline(s) is not None for s in run_.summaries.values())
    rattle_head = f" {'impacts':>7} {'v max [m/s]':>13}" if rattle else ""
    if run_.study.analysis == "startup":
        keys = ("a_A1max", "a_A2max", "a_B1max_O2", "a_B2max_O2", "a_C1ave_O2", "a_C2ave_O2",
                "max_dmf_angle_B_pi", "speed_pp_primary_C_rpm")
        lines = [f"{'case':<28} " + " ".join(f"{k:>18}" for k in keys) + rattle_head]
        for name, s in run_.summaries.items():
            if s.get("status") != "complete":
                lines.append(f"{name:<28} {s.get('status', '?')}: {s.get('error', '')}")
                continue
            out = s.get("values_out", {})
            lines.append(f"{name:<28} " + " ".join(f"{_number(out.get(k)):>18}" for k in keys)
                         + (f" {_rattle_cells(s)}" if rattle else ""))
        return "\n".join(lines)
    lines = [f"{'case':<28} {'%Att':>7} {'paper':>6}{rattle_head}  order-wise"]
    for name, s in run_.summaries.items():
        if s.get("status") != "complete":
            lines.append(f"{name:<28} {s.get('status', '?'):>7}  {s.get('error', '')}")
            continue
        paper = s.get("paper_percent")
        ow = ", ".join(f"o{o}: {v:.2f}" for o, v in (s.get("orderwise_percent") or {}).items())
        mark = "  (window inside the ramp)" if s.get("window_inside_ramp") else ""
        if s.get("swing_warning"):
            mark += f"  (warning: {'pendulum turned over' if s.get('turns_over_pivot') else 'swing beyond 90 deg'})"
        if s.get("speed_warning"):
            mark += f"  (warning: mean speed {s.get('mean_speed_rpm', float('nan')):.2f} rpm off the nominal)"
        value = s.get("attenuation_percent")
        shown = f"{value:7.2f}" if isinstance(value, (int, float)) else f"{'undef.':>7}"
        cells = f" {_rattle_cells(s)}" if rattle else ""
        lines.append(f"{name:<28} {shown} {paper if paper is not None else '':>6}{cells}  {ow}{mark}")
    return "\n".join(lines)


def _number(value) -> str:
    """A start-up table cell: 4 significant digits, ``n/a`` when missing or undefined."""
    if isinstance(value, (int, float)) and math.isfinite(value):
        return format(value, ".4g")
    return "n/a"
