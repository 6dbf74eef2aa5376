"""How a number is written in a study report's table cell or CSV field.

Units are those of the value given (the report's columns name them); a missing or non-finite
value is an empty cell.
"""
from __future__ import annotations

import math


def _missing(value) -> bool:
    return value is None or (isinstance(value, float) and not math.isfinite(value))


def fixed(value, digits: int, sign: bool = False) -> str:
    """``value`` with ``digits`` decimals (a leading ``+`` or ``-`` with ``sign``); ``""`` for
    None, NaN or an infinity."""
    if _missing(value):
        return ""
    return f"{value:+.{digits}f}" if sign else f"{value:.{digits}f}"


def csv_number(value) -> str:
    """``value`` to 6 significant digits for a CSV field; ``""`` for None, NaN or an infinity."""
    return "" if _missing(value) else f"{value:.6g}"


def percent_of_one(value: float) -> str:
    """A fraction (-) as whole per cent (``"83 %"``); ``"n/a"`` when it is not finite."""
    return "n/a" if not math.isfinite(value) else f"{100 * value:.0f} %"
