"""``cpva-mbs animate RESULT_OR_MODEL``: an animation (GIF, or MP4 with imageio-ffmpeg) of a
stored result, or of a model file simulated first (through the result cache, compact, as a
study stores its cases): :func:`cpva_mbs.plots.animation.animate`."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from types import SimpleNamespace

from cpva_mbs.cli.common import NO_LIMITS_HELP, check_positive_seconds
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import ModelError

NAME = "animate"

FLAGS = {"start": "--start", "end": "--end", "speed": "--speed", "fps": "--fps", "frame": "--frame",
         "dpi": "--dpi", "no_limits": "--no-limits"}
"""How the animation's error messages name its parameters on the command line."""


def add_animation_options(p: argparse.ArgumentParser, *, out_flag: str = "--out") -> None:
    """The options an animation takes (shared with ``study --animate``)."""
    p.add_argument("--start", type=float, default=None, help="start of the animated window, s (default: the run's)")
    p.add_argument("--end", type=float, default=None, help="end of the animated window, s (default: the run's)")
    p.add_argument("--speed", type=float, default=1.0,
                   help="simulated seconds per second of video (default 1; 0.1 is ten times slower)")
    p.add_argument("--fps", type=float, default=25.0, help="frames per second (default 25)")
    p.add_argument("--frame", default="rotor", metavar="{rotor,ground}",
                   help="draw in the rotor's frame (default: the swing moves) or the ground's (the rotor turns too)")
    p.add_argument("--dpi", type=float, default=80.0, help="pixels per inch of the 6.4 x 8 in frame (default 80)")
    p.add_argument(out_flag, dest="animation_out" if out_flag != "--out" else "out", type=Path, default=None,
                   help="output file, .gif or .mp4 (MP4 needs imageio-ffmpeg)")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``animate`` subcommand to an argparse subparser collection."""
    p = subparsers.add_parser(NAME, help="animate a stored result or a model (GIF, MP4): mechanism, contact states, strip")
    p.add_argument("source", metavar="RESULT_OR_MODEL", help="result file (.npz) or model file (TOML, simulated first)")
    add_animation_options(p)
    p.add_argument("--end-time", type=float, default=None, help="a model's simulation.end_time override, s")
    p.add_argument("--cache", type=Path, default=None, help="result cache folder (default: ~/.cache/cpva_mbs)")
    p.add_argument("--no-cache", action="store_true", help="simulate a model even if its result is cached")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)
    return p


def check_window_flags(args: argparse.Namespace, end_time: float, start_time: float = 0.0) -> None:
    """Refuse ``--start``/``--end``/``--speed``/``--fps`` before a model is simulated (the run
    covers ``start_time`` to ``end_time``, s)."""
    import numpy as np

    from cpva_mbs.plots.animation import frame_times

    frame_times(SimpleNamespace(time=np.array([start_time, end_time])), start=args.start, end=args.end,
                speed=args.speed, fps=args.fps, limits=not args.no_limits, flags=FLAGS)


def render(args: argparse.Namespace, result, model, path: Path) -> Path:
    """The animation of ``result`` to ``path`` with the command's options."""
    from cpva_mbs.plots.animation import animate

    return animate(result, model, path, start=args.start, end=args.end, speed=args.speed, fps=args.fps,
                   frame=args.frame, dpi=args.dpi, limits=not args.no_limits, flags=FLAGS)


def check_output(path: Path, flag: str = "--out") -> None:
    """Refuse an output file of another format, or in a folder that cannot be written, before
    anything is simulated or rendered."""
    from cpva_mbs.run.guards import writable_dir
    from cpva_mbs.plots.animation import check_format

    try:
        check_format(path)
    except ModelError as exc:
        raise ModelError(exc.reason, field=flag) from None
    writable_dir(path.parent, flag)


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    import cpva_mbs as cm
    from cpva_mbs.plots.animation import FRAMES, check_dpi

    source = Path(args.source)
    if args.frame not in FRAMES:
        raise ModelError(f"expected one of {', '.join(FRAMES)}, got {args.frame!r}", field="--frame")
    check_dpi(args.dpi, "--dpi")  # before a model file is simulated
    if not source.exists():
        raise ModelError(f"{source}: no such file (expected a result .npz or a model .toml)", field="RESULT_OR_MODEL")
    if source.suffix.lower() not in (".npz", ".toml"):
        raise ModelError(f"{source}: expected a result file (.npz) or a model file (.toml)", field="RESULT_OR_MODEL")
    if source.suffix.lower() == ".npz":
        try:
            result = cm.load_result(source)
        except Exception as exc:  # a damaged or foreign file
            raise ModelError(f"{source}: not a readable result file ({type(exc).__name__}: {exc})") from None
        model = None
        out = args.out if args.out is not None else source.with_name(f"{source.stem}_animation.gif")
        check_output(out)
    else:
        check_positive_seconds("--end-time", args.end_time)
        model = cm.load_model(source)
        if args.end_time is not None:
            model = model.with_end_time(args.end_time)
        out = args.out if args.out is not None else Path("results") / source.stem / f"{source.stem}_animation.gif"
        check_output(out)
        check_window_flags(args, float(model.simulation.end_time))
        result = _simulated(model, args)
    path = render(args, result, model, out)
    print(f"written {path}")
    return ExitCode.OK


def _simulated(model, args: argparse.Namespace):
    """``model``'s compact result from the cache (the key a study's case has), else simulated and
    cached."""
    import cpva_mbs as cm
    from cpva_mbs.run.cache import ResultCache, cache_key, default_cache_dir
    from cpva_mbs.run.guards import writable_dir
    from cpva_mbs.run.simulate import history_key

    store = None
    if not args.no_cache:
        folder = args.cache if args.cache is not None else default_cache_dir()
        writable_dir(folder, "--cache" if args.cache is not None else "cache folder (--cache, $CPVA_MBS_CACHE or --no-cache)")
        store = ResultCache(folder)
    key = cache_key(model, history=history_key(model, False))
    if store is not None:
        hit = store.get(key)
        if hit is not None:
            print(f"cpva-mbs: note: result from the cache {store.path(key)}", file=sys.stderr)
            return hit
    result = cm.simulate(model, progress=False if args.quiet else None, limits=not args.no_limits, full_history=False)
    if store is not None:
        store.put(key, result)
    return result
