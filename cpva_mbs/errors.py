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

    ``partial`` holds the :class:`cpva_mbs.results.Result` computed up to the failure (or
    ``None``), ``time`` the simulated time of the failure in s.
    """

    def __init__(self, message: str, *, partial: Any = None, time: float | None = None):
        self.partial = partial
        self.time = time
        super().__init__(message)
