"""Exceptions with messages a user can act on."""
from __future__ import annotations

from typing import Any


class CpvaError(Exception):
    """Base class of all cpva_mbs errors."""


class ModelError(CpvaError, ValueError):
    """A model file (or model built in code) is invalid.

    The message names the file, the field (as a dotted TOML path) and what was expected.
    """

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        self.source = source
        self.field = field
        self.reason = message
        where = []
        if source:
            where.append(str(source))
        if field:
            where.append(field)
        prefix = ": ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class SimulationError(CpvaError, RuntimeError):
    """A simulation failed (solver divergence, non-finite state, a body leaving its path, ...).

    ``partial`` holds the :class:`cpva_mbs.run.results.Result` computed up to the failure (or
    ``None``), ``time`` the simulated time of the failure in s, ``violation`` the details of a
    model-validity check that stopped the run (``kind``, ``pendulum``, ``condition`` such as
    ``"slot_travel"`` or ``"swing_limit"``, ``time``, ``message``), else ``None``.
    """

    def __init__(self, message: str, *, partial: Any = None, time: float | None = None,
                 violation: dict | None = None):
        self.partial = partial
        self.time = time
        self.violation = violation
        super().__init__(message)


class LimitError(ModelError):
    """A run would exceed a documented size or resolution limit (:mod:`cpva_mbs.run.guards`):
    too many integration steps or coordinates, too large a result, too coarse a step.

    Raised before anything is built; the message names the quantity, the limit and how to
    override it (``--no-limits``, ``limits=False`` or ``CPVA_MBS_NO_LIMITS=1``).
    """


class SimulationInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped a simulation.

    A :class:`KeyboardInterrupt`, so code that lets interrupts through (``except Exception``)
    still stops. ``partial`` holds the :class:`cpva_mbs.run.results.Result` up to the interrupt
    (or ``None``), ``time`` the simulated time reached in s, ``path`` where the partial result
    was saved (or ``None``).
    """

    def __init__(self, message: str, *, partial: Any = None, time: float | None = None, path: str | None = None):
        self.partial = partial
        self.time = time
        self.path = path
        super().__init__(message)

    def __reduce__(self):  # picklable across processes without the (large) partial result
        return (_rebuild_interrupted, (str(self), self.time, self.path))


def _rebuild_interrupted(message: str, time: float | None, path: str | None) -> SimulationInterrupted:
    return SimulationInterrupted(message, time=time, path=path)
