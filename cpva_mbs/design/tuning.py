"""Point-mass tuning rules (docs/theory.md §2). Pure functions, SI units."""
from __future__ import annotations

import math

from cpva_mbs.core.units import rad_s_to_rpm, rpm_to_rad_s  # noqa: F401 (re-exported: design API)


def point_mass_length_for_order(pivot_radius: float, order: float) -> float:
    """Pendulum length rho (m) that tunes a point mass on pivot radius r' (m) to ``order``:
    ``rho = r'/n^2``."""
    if not (pivot_radius > 0 and order > 0):
        raise ValueError(f"pivot_radius and order must be > 0, got {pivot_radius!r}, {order!r}")
    return pivot_radius / order**2


def point_mass_order(pivot_radius: float, length: float) -> float:
    """Linear tuning order ``n = sqrt(r'/rho)`` (r', rho in m)."""
    return math.sqrt(pivot_radius / length)


def cancelling_amplitude(
    torque_amplitude: float, count: int, mass: float, pivot_radius: float, length: float, speed: float
) -> float:
    """Undamped swing amplitude (rad) at which ``count`` pendula tuned to the excitation order
    cancel a torque of amplitude ``torque_amplitude`` (N m) at rotor speed ``speed`` (rad/s):
    ``Phi = T / (N m r' (r'+rho) Omega^2)`` (docs/theory.md §2, linear theory)."""
    return torque_amplitude / (count * mass * pivot_radius * (pivot_radius + length) * speed**2)
