"""``cpva-mbs rattle MODEL_OR_RESULT``: rattle metrics of a stored full-history result (.npz)
or of a model file simulated first (full history): per pendulum and phase the impact count,
the largest and RMS impact velocity, impulse, energy lost, peak force, lifted and sliding time
and the speed band of the impacts (:func:`cpva_mbs.analysis.rattle.rattle`). Prints the table;
``--json`` writes the metrics and every impact, ``--plot`` the figures (impacts against time
and rpm; swing with the stops)."""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from cpva_mbs.cli.common import NO_LIMITS_HELP, check_positive_seconds, strict_json
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.fileio import atomic_open, write_json

NAME = "rattle"

PHASES_HELP = ("'auto' (default: the start-up phases start/idle/stop of a run with a starter, else one phase "
               "'all'), 'all', or NAME=START:END[,NAME=START:END...] in s, e.g. start=0:0.6,idle=0.6:3")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``rattle`` subcommand to an argparse subparser collection."""
    p = subparsers.add_parser(NAME, help="rattle metrics: how often and how hard each pendulum strikes, per phase")
    p.add_argument("source", metavar="MODEL_OR_RESULT",
                   help="result file (.npz, full history) or model file (.toml, simulated first)")
    p.add_argument("--json", dest="json_path", type=Path, default=None, metavar="PATH",
                   help="write the metrics and every impact as JSON")
    p.add_argument("--plot", dest="plot_path", type=Path, default=None, metavar="PATH",
                   help="write the impacts figure to PATH (.png, .pdf, .svg) and the swing figure to "
                        "PATH's name with '_swing'")
    p.add_argument("--phases", default="auto", help=PHASES_HELP)
    p.add_argument("--end-time", type=float, default=None, help="a model's simulation.end_time override, s")
    p.add_argument("--step", type=float, default=None, help="a model's output step override, s")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)
    return p


def parse_phases(text: str) -> list[tuple[str, float, float]] | str:
    """``--phases``: ``"auto"`` or ``"all"`` as such, else the ``NAME=START:END`` list as
    ``(name, start s, end s)`` triples.

    Raises
    ------
    ModelError
        Naming ``--phases`` and the item that is not ``NAME=START:END`` with finite START < END.
    """
    text = text.strip()
    if text in ("auto", "all"):
        return text
    out: list[tuple[str, float, float]] = []
    for item in text.split(","):
        name, eq, bounds = item.partition("=")
        start, colon, end = bounds.partition(":")
        try:
            a, b = float(start), float(end)
        except ValueError:
            a = b = math.nan
        if not (eq and colon and name.strip()) or not (math.isfinite(a) and math.isfinite(b) and a < b):
            raise ModelError(f"expected 'auto', 'all' or NAME=START:END[,...] in s with START < END, got {item!r}",
                             field="--phases")
        if any(name.strip() == o[0] for o in out):
            raise ModelError(f"phase {name.strip()!r} given twice", field="--phases")
        out.append((name.strip(), a, b))
    return out


def plot_paths(path: Path) -> tuple[Path, Path]:
    """The two figure files of ``--plot PATH``: PATH (impacts) and ``<stem>_swing<suffix>``."""
    return path, path.with_name(f"{path.stem}_swing{path.suffix}")


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    import cpva_mbs as cm
    from cpva_mbs.analysis.rattle import rattle
    from cpva_mbs.run.guards import writable_dir

    source = Path(args.source)
    phases = parse_phases(args.phases)
    check_positive_seconds("--end-time", args.end_time)
    check_positive_seconds("--step", args.step)
    if args.plot_path is not None:
        _check_figure_format(args.plot_path)
    if not source.exists():
        raise ModelError(f"{source}: no such file (expected a result .npz or a model .toml)", field="MODEL_OR_RESULT")
    suffix = source.suffix.lower()
    if suffix not in (".npz", ".toml"):
        raise ModelError(f"{source}: expected a result file (.npz) or a model file (.toml)", field="MODEL_OR_RESULT")
    if args.plot_path is not None:
        writable_dir(args.plot_path.parent, "--plot")
    if args.json_path is not None:
        writable_dir(args.json_path.parent, "--json")
    if suffix == ".npz":
        try:
            result = cm.load_result(source)
        except Exception as exc:  # a damaged or foreign file
            raise ModelError(f"{source}: not a readable result file ({type(exc).__name__}: {exc})") from None
    else:
        model = cm.load_model(source)
        if args.end_time is not None:
            model = model.with_end_time(args.end_time)
        result = cm.simulate(model, step=args.step, progress=False if args.quiet else None,
                             limits=not args.no_limits, full_history=True)
    if result.is_compact:
        raise ModelError("a compact result keeps only per-period extremes of the contact diagnostics, no impacts "
                         "(simulate with --full-history, or give the model file)", source=str(source))
    chosen = _phases(result, phases)
    try:
        report = rattle(result, phases=chosen)
    except ValueError as exc:
        raise ModelError(str(exc), source=str(source)) from None
    if not report.pendula:
        raise ModelError("the run stores no contact diagnostics (no roller group, no end stops): no impacts to report",
                         source=str(source))
    print(report.table())
    if args.json_path is not None:
        data = {"source": str(source), **report.to_dict()}
        write_json(args.json_path, strict_json(data))
        print(f"written {args.json_path}")
    if args.plot_path is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        for fig, path in zip(report.plot(), plot_paths(args.plot_path)):
            with atomic_open(path, "wb") as fh:
                fig.savefig(fh, format=path.suffix.lstrip(".").lower(), dpi=120)
            plt.close(fig)
            print(f"written {path}")
    return ExitCode.OK


def _phases(result, phases: list[tuple[str, float, float]] | str) -> list[tuple[str, float, float]] | None:
    """The phases to report: the given list, None for ``all``, and for ``auto`` the start-up
    phases (:func:`cpva_mbs.analysis.startup.startup_phases`) of a run with a starter or with
    the model file's ``[analysis] phases``, else None."""
    if phases == "all":
        return None
    if phases != "auto":
        return phases
    from cpva_mbs.analysis.startup import startup_phases

    given = result.model is not None and result.model.analysis.phases is not None
    if not ("state:starter_engaged" in result.extra or given):
        return None
    try:
        return list(startup_phases(result))
    except (KeyError, ValueError) as exc:
        print(f"cpva-mbs: note: no start-up phases ({exc}); one phase 'all'", file=sys.stderr)
        return None


def _check_figure_format(path: Path) -> None:
    """Refuse a ``--plot`` file whose suffix Matplotlib cannot write."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    supported = FigureCanvasAgg(Figure()).get_supported_filetypes()
    kind = path.suffix.lstrip(".").lower()
    if kind not in supported:
        raise ModelError(f"{path}: expected a figure file ending in one of {', '.join('.' + k for k in sorted(supported))}",
                         field="--plot")
