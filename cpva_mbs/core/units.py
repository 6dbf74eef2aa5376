"""Unit conversions at the package's edges (inside, everything is SI: rad, rad/s, s, m, kg).

One constant per conversion, named by direction, so that a factor can never be read the wrong
way round (``speed_rpm * RPM_TO_RAD_S`` is a speed in rad/s).
"""
from __future__ import annotations

import math

RPM_TO_RAD_S = math.pi / 30.0
"""rad/s per rpm."""

RAD_S_TO_RPM = 30.0 / math.pi
"""rpm per rad/s."""

DEG_TO_RAD = math.pi / 180.0
"""rad per degree."""

RAD_TO_DEG = 180.0 / math.pi
"""degrees per rad."""

MM_TO_M = 1e-3
"""m per mm."""


def rpm_to_rad_s(speed_rpm: float) -> float:
    """Speed in rad/s of ``speed_rpm`` (rpm)."""
    return speed_rpm * math.pi / 30.0  # this order of operations: stored results depend on it to the bit


def rad_s_to_rpm(speed: float) -> float:
    """Speed in rpm of ``speed`` (rad/s)."""
    return speed * 30.0 / math.pi
