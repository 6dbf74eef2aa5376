"""The ``cpva-mbs`` parser and dispatcher: each subcommand's module adds its options and runs
it; errors become one line on stderr and an :class:`~cpva_mbs.cli.exit_codes.ExitCode`."""
from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

from cpva_mbs.cli import animate, contact, design, linear, optimize, rattle, run_up, simulate, startup, study
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import CpvaError, ModelError, SimulationError, SimulationInterrupted

COMMANDS: dict[str, ModuleType] = {module.NAME: module for module in (simulate, linear, design, study, startup, run_up, optimize, contact, rattle, animate)}
"""Subcommand name -> its module (``add_parser(subparsers)``, ``run(args) -> int``), in the
order ``--help`` lists them."""


def _path(text: str) -> Path:
    """An option's path (``--out``, ``--cache``, ...): an empty or blank one is refused, since
    it would mean the current folder (files named by hashes written where the command runs)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"expected a path, got {text!r} (for the current folder give '.')")
    return Path(text)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.register("type", Path, _path)  # every type=Path option of every subcommand

    def error(self, message: str):  # argparse exits 2 with usage; keep it to one line + usage
        self.print_usage(sys.stderr)
        self.exit(ExitCode.BAD_INPUT, f"cpva-mbs: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cpva-mbs", description="Simulate and design centrifugal pendulum vibration absorbers.")
    parser.add_argument("--version", action="version", version=_version())
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="log what runs on stderr: -v the steps (model, step, solver, wall time, hand-overs, "
                             "study start and end), -vv also the details")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    for module in COMMANDS.values():
        module.add_parser(sub)
    return parser


def _version() -> str:
    from cpva_mbs.core.version import __version__

    return f"cpva-mbs {__version__}"


@contextlib.contextmanager
def _limits_env(lift: bool) -> Iterator[None]:
    """``--no-limits``: set ``$CPVA_MBS_NO_LIMITS`` for this command (and the worker processes
    it starts), then restore it."""
    from cpva_mbs.run.guards import NO_LIMITS_ENV

    before = os.environ.get(NO_LIMITS_ENV)
    if lift:
        os.environ[NO_LIMITS_ENV] = "1"
    try:
        yield
    finally:
        if lift:
            if before is None:
                os.environ.pop(NO_LIMITS_ENV, None)
            else:
                os.environ[NO_LIMITS_ENV] = before


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Python warnings (e.g. a coarse step under ``--no-limits``) as one line, no source."""
    print(f"cpva-mbs: warning: {message}", file=sys.stderr)


LOG_FORMAT = "cpva-mbs: %(levelname)s %(name)s: %(message)s"
"""The stderr line of one log record under ``-v``."""


def log_level(verbosity: int) -> int | None:
    """The level of the package logger for ``verbosity`` ``-v`` flags: None for none (the
    logger left as it is: nothing below a warning shows), :data:`logging.INFO` for one,
    :data:`logging.DEBUG` for two or more."""
    if verbosity <= 0:
        return None
    return logging.INFO if verbosity == 1 else logging.DEBUG


@contextlib.contextmanager
def _log_to_stderr(verbosity: int) -> Iterator[None]:
    """``-v``/``-vv``: the package logger (``"cpva_mbs"``) writes to stderr at
    :func:`log_level` for this command, then has its handler and level back."""
    level = log_level(verbosity)
    if level is None:
        yield
        return
    logger = logging.getLogger("cpva_mbs")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(LOG_FORMAT))
    before = logger.level
    logger.addHandler(handler)
    logger.setLevel(level)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(before)


def main(argv: list[str] | None = None) -> int:
    """Run ``cpva-mbs`` with ``argv`` (default: the process's arguments); returns the exit code.

    Without a subcommand it prints the help on stdout and returns 0."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stdout)
        return int(ExitCode.OK)
    with (_log_to_stderr(args.verbose), _limits_env(bool(getattr(args, "no_limits", False))),
          warnings.catch_warnings()):
        warnings.showwarning = _show_warning
        return int(_dispatch(args))


def _dispatch(args: argparse.Namespace) -> int:
    from cpva_mbs.modelfile.registry import load_plugins

    try:
        load_plugins()  # installed plug-ins register their morphologies and rotor types
        return COMMANDS[args.command].run(args)
    except ModelError as exc:
        print(f"cpva-mbs: error: {exc}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    except SimulationError as exc:
        print(f"cpva-mbs: simulation failed: {exc}", file=sys.stderr)
        return ExitCode.SIMULATION_FAILED
    except CpvaError as exc:
        print(f"cpva-mbs: error: {exc}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    except ValueError as exc:  # e.g. an analysis window that the options make impossible
        print(f"cpva-mbs: error: {exc}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    except OSError as exc:  # an output, cache or input path the system refused
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"cpva-mbs: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    except SimulationInterrupted as exc:
        print(f"cpva-mbs: interrupted: {exc}", file=sys.stderr)
        return ExitCode.INTERRUPTED
    except KeyboardInterrupt:
        print("cpva-mbs: interrupted", file=sys.stderr)
        return ExitCode.INTERRUPTED
