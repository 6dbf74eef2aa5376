"""Value checks shared by the model file reader and the model classes' constructors.

Each check returns the value in its canonical type (float, int, tuple) or raises
:class:`~cpva_mbs.core.errors.ModelError` whose ``field`` is the name of the field in its table
(as a model file spells it) and whose message is the one the file reader gives: a model built
in code and one read from a file are refused in the same words. The reader
(:class:`cpva_mbs.model.reader.Section`) adds the file and the table's path.
"""
from __future__ import annotations

import difflib
import math
import numbers as _abc_numbers
from typing import Any, Sequence

import numpy as np

from cpva_mbs.core.errors import LimitError, ModelError
from cpva_mbs.core.options import MAX_TEXT_CHARS, NO_LIMITS_ENV, limits_enabled


def is_number(value: Any) -> bool:
    """True for a real number that is not a bool (int, float, NumPy scalars)."""
    return isinstance(value, _abc_numbers.Real) and not isinstance(value, bool)


def number(
    value: Any,
    field: str | None,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
    unit: str = "",
    what: str = "",
) -> float:
    """``value`` as a finite float within the bounds; ``unit`` and ``what`` (e.g.
    ``" at position 2"``) only word the message."""
    u = f" {unit}" if unit else ""
    if not is_number(value):
        raise ModelError(f"expected a number{u}{what}, got {value!r} ({type(value).__name__})", field=field)
    value = float(value)
    if not math.isfinite(value):
        raise ModelError(f"expected a finite number{u}{what}, got {value!r}", field=field)
    if positive and not value > 0:
        raise ModelError(f"expected a number > 0{u}{what}, got {value!r}", field=field)
    if nonnegative and value < 0:
        raise ModelError(f"expected a number >= 0{u}{what}, got {value!r}", field=field)
    if minimum is not None and value < minimum:
        raise ModelError(f"expected a number >= {minimum}{u}{what}, got {value!r}", field=field)
    if maximum is not None and value > maximum:
        raise ModelError(f"expected a number <= {maximum}{u}{what}, got {value!r}", field=field)
    return value


def optional_number(value: Any, field: str | None, **bounds: Any) -> float | None:
    """:func:`number`, or None for None."""
    return None if value is None else number(value, field, **bounds)


def integer(value: Any, field: str | None, *, minimum: int | None = None) -> int:
    """An int (a float such as 2.0 is refused: in a model file it is almost always a typo)."""
    if isinstance(value, bool) or not isinstance(value, _abc_numbers.Integral):
        raise ModelError(f"expected an integer, got {value!r} ({type(value).__name__})", field=field)
    if minimum is not None and value < minimum:
        raise ModelError(f"expected an integer >= {minimum}, got {value!r}", field=field)
    return int(value)


def numbers(
    value: Any,
    field: str | None,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    length: int | None = None,
    nonempty: bool = True,
    unit: str = "",
) -> tuple[float, ...]:
    """A list or tuple of finite numbers as a tuple of floats, optionally of a given length."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        raise ModelError(f"expected a list of numbers, got {value!r} ({type(value).__name__})", field=field)
    if nonempty and not value:
        raise ModelError("expected a non-empty list of numbers", field=field)
    if length is not None and len(value) != length:
        raise ModelError(f"expected {length} value(s) (one per entry of the related list), got {len(value)}",
                         field=field)
    return tuple(number(v, field, positive=positive, nonnegative=nonnegative, unit=unit, what=f" at position {i}")
                 for i, v in enumerate(value))


def string(value: Any, field: str | None, *, choices: Sequence[str] | None = None) -> str:
    """A string, optionally one of ``choices`` (a close match is suggested), at most
    :data:`cpva_mbs.core.options.MAX_TEXT_CHARS` characters long while the limits apply."""
    if not isinstance(value, str):
        raise ModelError(f"expected a string, got {value!r} ({type(value).__name__})", field=field)
    if len(value) > MAX_TEXT_CHARS:
        check_text(value, field)
    if choices is not None and value not in choices:
        hint = difflib.get_close_matches(value, choices, n=1)
        tip = f" (did you mean {hint[0]!r}?)" if hint else ""
        raise ModelError(f"expected one of {', '.join(repr(c) for c in choices)}, got {value!r}{tip}", field=field)
    return value


def optional_string(value: Any, field: str | None, *, choices: Sequence[str] | None = None) -> str | None:
    """:func:`string`, or None for None."""
    return None if value is None else string(value, field, choices=choices)


def boolean(value: Any, field: str | None) -> bool:
    """True or False (not 0 or 1)."""
    if not isinstance(value, bool):
        raise ModelError(f"expected true or false, got {value!r}", field=field)
    return value


def instance(value: Any, cls: type | tuple[type, ...], field: str | None) -> Any:
    """``value`` if it is a ``cls``; a table built in code from the wrong object is refused."""
    if not isinstance(value, cls):
        names = " or ".join(c.__name__ for c in (cls if isinstance(cls, tuple) else (cls,)))
        raise ModelError(f"expected a {names}, got {value!r} ({type(value).__name__})", field=field)
    return value


def assign(obj: Any, name: str, value: Any) -> None:
    """Store a checked (canonical) value on a frozen dataclass, from its ``__post_init__``."""
    object.__setattr__(obj, name, value)


def within(error: ModelError, prefix: str) -> ModelError:
    """``error`` with its field placed inside the table or object at ``prefix``
    (``"count"`` inside ``"absorbers[0]"`` is ``"absorbers[0].count"``)."""
    field = f"{prefix}.{error.field}" if error.field else prefix
    return type(error)(error.reason, source=error.source, field=field or None)


def to_degrees(angle: float) -> float:
    """The degree value (float) that ``math.radians`` turns back into exactly ``angle`` (rad).

    A model stores angles in rad and a model file in degrees; the plain ``math.degrees`` does
    not always invert ``math.radians`` (30 deg comes back as 29.999999999999996). Among the
    floats within a few units in the last place of ``math.degrees(angle)`` that map back
    exactly, the one with the shortest decimal form is returned (``45.0``, not
    ``45.00000000000001``); when none does (an angle that no degree value reaches, possible
    only for an angle not computed from degrees), ``math.degrees(angle)``, one unit in the
    last place off.
    """
    angle = float(angle)
    first = math.degrees(angle)
    if not math.isfinite(first):
        return first
    candidates = [first]
    up = down = first
    for _ in range(4):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    exact = [d for d in candidates if math.radians(d) == angle]
    if not exact:
        return first
    return min(exact, key=lambda d: (len(repr(d)), abs(d - first)))


def check_text(value: str, field: str | None, *, source: str | None = None, limits: bool | None = None) -> str:
    """``value`` unless it is longer than :data:`~cpva_mbs.core.options.MAX_TEXT_CHARS` (a text
    field: a name, a title, a note), when limits apply; returns it.

    Raises
    ------
    LimitError
        Naming ``field``, the length and the limit.
    """
    if len(value) > MAX_TEXT_CHARS and limits_enabled(limits):
        raise LimitError(f"a text of {len(value):,} characters exceeds the limit of {MAX_TEXT_CHARS:,} for a "
                         f"text field (names, titles, notes); --no-limits (or {NO_LIMITS_ENV}=1) runs it anyway",
                         source=source, field=field)
    return value
