"""A uniform gravitational field in the ground frame: ``[gravity]``.

The field ``g`` has the magnitude ``acceleration`` (m/s^2) and points along ``direction_deg``
(degrees from the ground frame's +x axis, counter-clockwise: the default -90 is
``g = -g y-hat``, the rotor axis horizontal). It acts on every body of the model in the
ground frame while the rotor turns (:mod:`cpva_mbs.mechanics.gravity`, docs/theory.md §13).
A model without ``[gravity]`` is weightless.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from cpva_mbs.model import checks

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity, m/s^2 (the default ``acceleration``)."""

DEFAULT_DIRECTION_DEG = -90.0
"""Default direction of g, degrees from the ground frame's +x axis: straight down (-y)."""

_QUARTER_TURNS = {0: (1.0, 0.0), 1: (0.0, 1.0), 2: (-1.0, 0.0), 3: (0.0, -1.0)}
"""``(cos, sin)`` of whole quarter turns, exactly (no 6e-17 component across the field)."""


@dataclass(frozen=True)
class Gravity:
    """``[gravity]``: a uniform field ``g = acceleration (cos d, sin d)`` in the ground frame.

    Parameters
    ----------
    acceleration : float
        Magnitude of g, m/s^2, >= 0 (default :data:`STANDARD_GRAVITY`).
    direction_deg : float
        Direction of g, degrees counter-clockwise from the ground frame's +x axis (default -90:
        along -y, the axis horizontal).
    """

    acceleration: float = STANDARD_GRAVITY
    direction_deg: float = DEFAULT_DIRECTION_DEG

    def __post_init__(self) -> None:
        checks.assign(self, "acceleration", checks.number(self.acceleration, "acceleration", nonnegative=True,
                                                          unit="m/s^2"))
        checks.assign(self, "direction_deg", checks.number(self.direction_deg, "direction_deg", unit="deg"))

    @property
    def vector(self) -> tuple[float, float]:
        """``(g_x, g_y)`` in the ground frame, m/s^2 (exact components at whole quarter turns)."""
        turns = self.direction_deg / 90.0
        if turns == math.floor(turns):
            c, s = _QUARTER_TURNS[int(turns) % 4]
        else:
            angle = math.radians(self.direction_deg)
            c, s = math.cos(angle), math.sin(angle)
        return self.acceleration * c + 0.0, self.acceleration * s + 0.0

    def to_dict(self) -> dict[str, Any]:
        """The ``[gravity]`` table."""
        return {"acceleration": self.acceleration, "direction_deg": self.direction_deg}
