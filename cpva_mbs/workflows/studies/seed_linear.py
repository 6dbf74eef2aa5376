"""The seed paper's linear studies ("dmf-cpva-linear-analysis", docs/theory.md §6): its DMF
and point-mass pendulum, and its Fig. 3 (tuning) and Fig. 5 (equal total inertia) studies at
the paper's speed, order and torque.

The analyses themselves are generic, in :mod:`cpva_mbs.analysis.linear.comparison`; this
module only fixes the paper's parameters and default sweeps. SI units: kg m^2, kg, m, N m/rad,
N m, rad/s; ``_rpm`` in rev/min.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from cpva_mbs.analysis.linear.comparison import (ConfigurationComparison, TuningStudy, compare_configurations,
                                                 compare_tunings)
from cpva_mbs.model.linear import LinearPendulum, LinearRotor

__all__ = [
    "SEED_ORDER",
    "SEED_SPEED_RPM",
    "SEED_STIFFNESS",
    "SEED_TORQUE",
    "configuration_comparison",
    "seed_dmf",
    "seed_pendulum",
    "tuning_study",
]

SEED_STIFFNESS = 20.0 * 180.0 / math.pi  # 20 N m/deg in N m/rad
SEED_TORQUE = 40.0  # N m
SEED_SPEED_RPM = 300.0  # rpm
SEED_ORDER = 2.0  # 4-cylinder 4-stroke


def seed_dmf() -> LinearRotor:
    """The seed paper's undamped DMF: J1 = 0.2, J2 = 0.08 kg m^2, k = 20 N m/deg."""
    return LinearRotor.dmf(0.2, 0.08, SEED_STIFFNESS)


def seed_pendulum(tuned_order: float | None = None) -> LinearPendulum:
    """The seed paper's point-mass pendulum, m = 0.5 kg, R = 0.1 m.

    With ``tuned_order=None`` the paper's literal L = 0.25 m (order sqrt(0.4) = 0.632);
    otherwise L = R / n^2 (e.g. 0.025 m for order 2).
    """
    p = LinearPendulum(mass=0.5, pivot_radius=0.1, length=0.25)
    return p if tuned_order is None else p.with_order(tuned_order)


def tuning_study(
    tuned_orders: Sequence[float] = (1.8, 1.9, 2.0, 2.1, 2.2),
    sigma: Sequence[float] | np.ndarray | None = None,
    *,
    rotor: LinearRotor | None = None,
    pendulum: LinearPendulum | None = None,
    speed_rpm: float = SEED_SPEED_RPM,
    order: float = SEED_ORDER,
    torque: float = SEED_TORQUE,
    sweep: str = "frequency",
) -> TuningStudy:
    """Seed paper Fig. 3 style study at the paper's parameters
    (:func:`~cpva_mbs.analysis.linear.comparison.compare_tunings`).

    Parameters
    ----------
    tuned_orders : sequence of float
        Pendulum tunings, -.
    sigma : array_like or None
        ``omega / omega0`` values (default 0.02 ... 2.5, 1000 points), -.
    rotor : LinearRotor or None
        DMF (default :func:`seed_dmf`).
    pendulum : LinearPendulum or None
        Template pendulum (default :func:`seed_pendulum`: m = 0.5 kg, R = 0.1 m).
    speed_rpm : float
        Fixed mean speed for ``sweep="frequency"``, rpm.
    order : float
        Excitation order for ``sweep="speed"``, -.
    torque : float
        Torque amplitude on the primary, N m.
    sweep : str
        ``"frequency"`` (fixed speed, w = sigma omega0 varies) or ``"speed"`` (w = order
        Omega, the engine-order reading).

    Returns
    -------
    TuningStudy
    """
    rotor = seed_dmf() if rotor is None else rotor
    if not rotor.is_dmf:
        raise ValueError("tuning_study needs a DMF rotor")
    template = seed_pendulum() if pendulum is None else pendulum
    s = np.linspace(0.02, 2.5, 1000) if sigma is None else sigma
    return compare_tunings(rotor, template, tuned_orders, s, speed_rpm=speed_rpm, order=order, torque=torque,
                           sweep=sweep)


def configuration_comparison(
    frequencies_rad_s: Sequence[float] | np.ndarray | None = None,
    *,
    rotor: LinearRotor | None = None,
    pendulum: LinearPendulum | None = None,
    order: float = SEED_ORDER,
    speed_rpm: float = SEED_SPEED_RPM,
    torque: float = SEED_TORQUE,
    sweep: str = "speed",
) -> ConfigurationComparison:
    """Seed paper Fig. 5 style comparison at the paper's parameters: torsional absorber, DMF,
    CPVA and DMF + CPVA at equal total inertia
    (:func:`~cpva_mbs.analysis.linear.comparison.compare_configurations`).

    Parameters
    ----------
    frequencies_rad_s : array_like or None
        Excitation frequencies, rad/s (default 1 ... 2.5 omega0, 800 points).
    rotor : LinearRotor or None
        The DMF (default :func:`seed_dmf`); its damping fields are kept.
    pendulum : LinearPendulum or None
        Pendula (default the seed's m = 0.5 kg, R = 0.1 m, overtuned 5 % to 1.05 order so
        the speed sweep is finite; exactly tuned pendula give zero output at every speed).
    order : float
        Excitation order, -.
    speed_rpm : float
        Reference speed: absorber tuning and, for ``sweep="frequency"``, the fixed speed, rpm.
    torque : float
        Torque amplitude, N m.
    sweep : str
        ``"speed"`` (engine order, the speed varies) or ``"frequency"`` (fixed speed).

    Returns
    -------
    ConfigurationComparison
    """
    rotor = seed_dmf() if rotor is None else rotor
    if not rotor.is_dmf:
        raise ValueError("configuration_comparison needs the DMF rotor")
    pend = seed_pendulum(1.05 * order) if pendulum is None else pendulum
    w = np.linspace(1.0, 2.5 * rotor.omega0, 800) if frequencies_rad_s is None else frequencies_rad_s
    return compare_configurations(rotor, pend, w, speed_rpm=speed_rpm, order=order, torque=torque, sweep=sweep)
