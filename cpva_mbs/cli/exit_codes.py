"""Exit codes of the ``cpva-mbs`` command, defined once for every subcommand."""
from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    """What the command's exit status means.

    Errors are one line on stderr, never a traceback.
    """

    OK = 0
    """Success."""
    BAD_INPUT = 2
    """Bad input: a model or study file, an argument, a run beyond the size limits of
    :mod:`cpva_mbs.run.guards`, an output or cache folder that cannot be written."""
    SIMULATION_FAILED = 3
    """A simulation failed (its partial result is saved); for ``study``: at least one case
    failed (see the report)."""
    INTERRUPTED = 130
    """Interrupted (Ctrl-C, or SIGTERM for a study or a design search); the partial result is
    saved and named, a study keeps its finished cases, a design search writes the designs
    evaluated so far."""
