"""Comparisons on a dual-mass flywheel: how the secondary's amplitude depends on the pendulum's
tuning, and how four absorber set-ups of equal total inertia compare (torsional absorber, DMF,
CPVA, DMF + CPVA), along a frequency sweep at one speed or an engine-order sweep.

Generic in the rotor, pendulum, sweep and torque; the seed paper's parameters and defaults are
in :mod:`cpva_mbs.workflows.studies.seed_linear`. Frequencies in rad/s, speeds in rpm, amplitudes in rad.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cpva_mbs.analysis.linear.response import FrequencyResponse, antiresonances, solve_harmonic
from cpva_mbs.model.linear import LinearPendulum, LinearRotor, linear_matrices
from cpva_mbs.core.units import RPM_TO_RAD_S

__all__ = ["ConfigurationComparison", "TuningStudy", "compare_configurations", "compare_tunings", "sweep_response"]


def sweep_response(
    rotor: LinearRotor,
    pendula: list[LinearPendulum],
    omega: np.ndarray,
    *,
    sweep: str,
    speed: float,
    order: float,
    torque: float,
) -> np.ndarray:
    """Complex amplitudes along a sweep.

    Parameters
    ----------
    rotor : LinearRotor
    pendula : list of LinearPendulum
    omega : ndarray, shape (f,)
        Excitation frequencies, rad/s.
    sweep : str
        ``"frequency"``: fixed speed, w varies; ``"speed"``: w = order * Omega, so the speed
        Omega = w / order (and the pendulum stiffness) varies with w.
    speed : float
        Mean speed of the ``"frequency"`` sweep, rad/s.
    order : float
        Excitation order of the ``"speed"`` sweep, -.
    torque : float
        Torque amplitude, N m.

    Returns
    -------
    ndarray, shape (f, n_dof), complex
        Amplitudes of every coordinate, rad.
    """
    if sweep == "frequency":
        return solve_harmonic(linear_matrices(rotor, pendula, speed), omega, torque)
    if sweep == "speed":
        return np.array([solve_harmonic(linear_matrices(rotor, pendula, w / order), np.array([w]), torque)[0]
                         for w in omega])
    raise ValueError(f"sweep must be 'frequency' or 'speed', got {sweep!r}")


@dataclass
class TuningStudy:
    """Secondary amplitude vs sigma for several pendulum tunings (the seed paper's Fig. 3).

    Attributes
    ----------
    sigma : ndarray, shape (f,)
        ``omega / omega0``, -.
    omega : ndarray, shape (f,)
        Excitation frequency, rad/s.
    omega0 : float
        ``sqrt(k (J1+J2)/(J1 J2))`` of the DMF alone, rad/s.
    tuned_orders : ndarray, shape (t,)
        Tuned order of each pendulum variant, -.
    lengths : ndarray, shape (t,)
        Pendulum length L of each variant, m.
    secondary : ndarray, shape (t, f)
        Secondary amplitude with the pendulum, rad.
    without_cpva : ndarray, shape (f,)
        Secondary amplitude of the DMF alone, rad.
    antiresonance_sigma : list of ndarray
        Interior local minima of each curve (sampled; refined when ``sweep == "frequency"``), -.
    sweep : str
        ``"frequency"``: fixed speed, w varies; ``"speed"``: w = order * Omega, Omega varies.
    speed_rpm : float
        Fixed speed (``"frequency"`` sweep), rpm.
    order : float
        Excitation order (``"speed"`` sweep), -.
    torque : float
        Torque amplitude, N m.
    """

    sigma: np.ndarray
    omega: np.ndarray
    omega0: float
    tuned_orders: np.ndarray
    lengths: np.ndarray
    secondary: np.ndarray
    without_cpva: np.ndarray
    antiresonance_sigma: list[np.ndarray]
    sweep: str
    speed_rpm: float
    order: float
    torque: float

    def plot(self, ax: Any = None) -> Any:
        """Secondary amplitude (rad, log) vs sigma per tuning
        (:func:`~cpva_mbs.plots.linear.plot_tuning_study`); returns the Axes."""
        from cpva_mbs.plots.linear import plot_tuning_study  # lazy: plots/ sits above analysis/

        return plot_tuning_study(self, ax)


def compare_tunings(
    rotor: LinearRotor,
    pendulum: LinearPendulum,
    tuned_orders: Sequence[float],
    sigma: Sequence[float] | np.ndarray,
    *,
    speed_rpm: float,
    order: float,
    torque: float = 1.0,
    sweep: str = "frequency",
) -> TuningStudy:
    """Secondary amplitude of a DMF with one pendulum group, for several tunings of it.

    Each variant keeps the pendulum's mass, pivot radius and gyration radius and re-chooses
    its length L for the tuned order (``LinearPendulum.with_order``; point mass: L = R/n^2).

    Parameters
    ----------
    rotor : LinearRotor
        The DMF (its ``omega0`` is the reference of sigma).
    pendulum : LinearPendulum
        Template pendulum.
    tuned_orders : sequence of float
        Pendulum tunings, -.
    sigma : array_like
        ``omega / omega0`` values, -.
    speed_rpm : float
        Fixed mean speed for ``sweep="frequency"``, rpm.
    order : float
        Excitation order for ``sweep="speed"``, -.
    torque : float
        Torque amplitude on the primary, N m.
    sweep : str
        ``"frequency"`` (fixed speed, w = sigma omega0 varies: the anti-resonance sits at
        w = n_tuned Omega) or ``"speed"`` (w = order Omega with Omega = sigma omega0 / order,
        the engine-order reading).

    Returns
    -------
    TuningStudy
    """
    if not rotor.is_dmf:
        raise ValueError("compare_tunings needs a DMF rotor (sigma is omega / omega0 of the DMF)")
    s = np.asarray(sigma, dtype=float)
    w0 = rotor.omega0
    w = s * w0
    speed = speed_rpm * RPM_TO_RAD_S
    variants = [pendulum.with_order(n) for n in tuned_orders]
    kw = dict(sweep=sweep, speed=speed, order=order, torque=torque)
    base = np.abs(sweep_response(rotor, [], w, **kw)[:, 1])
    curves, anti = [], []
    for p in variants:
        X = sweep_response(rotor, [p], w, **kw)
        sysm = linear_matrices(rotor, [p], speed)
        fixed = sweep == "frequency"
        r = FrequencyResponse(w, X, list(sysm.dof_names), torque, w0, 0, 1, sysm.pendulum_indices,
                              speed if fixed else w / order, None, sysm if fixed else None)
        curves.append(r.secondary)
        anti.append(antiresonances(r, "secondary") / w0)
    return TuningStudy(s, w, w0, np.array([p.tuned_order for p in variants]), np.array([p.length for p in variants]),
                       np.array(curves), base, anti, sweep, float(speed_rpm), float(order), float(torque))


@dataclass
class ConfigurationComparison:
    """Output amplitude of four absorber set-ups at equal total inertia (the seed paper's Fig. 5).

    Attributes
    ----------
    omega : ndarray, shape (f,)
        Excitation frequency, rad/s.
    amplitudes : dict[str, ndarray]
        Output amplitude per configuration, rad: ``"torsional absorber"`` (rotor),
        ``"DMF"`` (secondary), ``"CPVA"`` (rotor), ``"DMF + CPVA"`` (secondary).
    systems : dict[str, tuple[LinearRotor, list[LinearPendulum], str]]
        Rotor, pendula and output DOF alias of each configuration.
    total_inertia : float
        Common locked (rigid-body) inertia of every configuration, kg m^2.
    absorber_inertia : float
        Locked inertia of the pendula, also the torsional absorber's inertia, kg m^2.
    absorber_tuning : float
        Natural frequency of the torsional absorber on a fixed rotor, rad/s.
    sweep : str
        ``"speed"`` (w = order Omega) or ``"frequency"`` (fixed speed).
    speed_rpm, order, torque : float
        Fixed speed (rpm, frequency sweep), order (-), torque amplitude (N m).
    """

    omega: np.ndarray
    amplitudes: dict[str, np.ndarray]
    systems: dict[str, tuple[LinearRotor, list[LinearPendulum], str]]
    total_inertia: float
    absorber_inertia: float
    absorber_tuning: float
    sweep: str
    speed_rpm: float
    order: float
    torque: float

    @property
    def frequency_hz(self) -> np.ndarray:
        """Excitation frequency, Hz."""
        return self.omega / (2 * math.pi)

    def plot(self, ax: Any = None) -> Any:
        """Output amplitude (rad, log) vs excitation frequency (Hz)
        (:func:`~cpva_mbs.plots.linear.plot_configuration_comparison`); returns the Axes."""
        from cpva_mbs.plots.linear import plot_configuration_comparison  # lazy: plots/ sits above analysis/

        return plot_configuration_comparison(self, ax)


def compare_configurations(
    rotor: LinearRotor,
    pendulum: LinearPendulum,
    frequencies_rad_s: Sequence[float] | np.ndarray,
    *,
    speed_rpm: float,
    order: float,
    torque: float = 1.0,
    sweep: str = "speed",
) -> ConfigurationComparison:
    """Four set-ups with the same total (locked, rigid-body) inertia ``J = J1 + J2``.

    With ``J_a = count m ((R + L)^2 + rho_g^2)`` the locked inertia of the pendula:

    * ``"torsional absorber"``: rotor ``J - J_a`` (torque input and output) with an inertia
      ``J_a`` on a spring ``k_a = J_a (n_t Omega_ref)^2``, ``n_t`` the pendulum's tuned order
      and ``Omega_ref`` = ``speed_rpm``: same inertia and, at the reference speed, the same
      tuning frequency as the pendula (modelled as a DMF whose primary is the output);
    * ``"DMF"``: the DMF as given (J1, J2, k), output = secondary;
    * ``"CPVA"``: rigid rotor ``J - J_a`` plus the pendula, output = rotor;
    * ``"DMF + CPVA"``: J1, ``J2 - J_a``, k, plus the pendula on the secondary, output =
      secondary.

    At a fixed speed a point-mass CPVA on a rigid rotor is exactly this torsional absorber
    (both add ``J_a w_a^2 / (w_a^2 - w^2)`` to the rotor), so with ``sweep="frequency"`` the
    two curves coincide; the CPVA's advantage shows in the ``"speed"`` sweep, where its
    tuning follows the speed.

    Parameters
    ----------
    rotor : LinearRotor
        The DMF; its damping fields are kept.
    pendulum : LinearPendulum
        The pendula (exactly tuned pendula give zero output at every speed of the
        ``"speed"`` sweep).
    frequencies_rad_s : array_like
        Excitation frequencies, rad/s.
    speed_rpm : float
        Reference speed: absorber tuning and, for ``sweep="frequency"``, the fixed speed, rpm.
    order : float
        Excitation order, -.
    torque : float
        Torque amplitude, N m.
    sweep : str
        ``"speed"``: engine-order excitation, w = order Omega with the speed varying (the
        pendulum stiffness follows Omega^2); ``"frequency"``: fixed speed, w varies.

    Returns
    -------
    ConfigurationComparison
    """
    if not rotor.is_dmf:
        raise ValueError("compare_configurations needs a DMF rotor")
    pend = pendulum
    J1, J2, k = rotor.primary_inertia, rotor.secondary_inertia, rotor.stiffness
    J, Ja = J1 + J2, pend.locked_inertia
    if Ja >= J2:
        raise ValueError(f"pendulum locked inertia {Ja} kg m^2 must be below the secondary's {J2} kg m^2")
    w = np.asarray(frequencies_rad_s, dtype=float)
    wa = pend.tuned_order * speed_rpm * RPM_TO_RAD_S
    configs: dict[str, tuple[LinearRotor, list[LinearPendulum], str]] = {
        "torsional absorber": (LinearRotor.dmf(J - Ja, Ja, Ja * wa**2), [], "primary"),
        "DMF": (rotor, [], "secondary"),
        "CPVA": (LinearRotor.rigid(J - Ja, rotor.primary_damping + rotor.secondary_damping), [pend], "rotor"),
        "DMF + CPVA": (LinearRotor.dmf(J1, J2 - Ja, k, rotor.damping, rotor.primary_damping,
                                       rotor.secondary_damping), [pend], "secondary"),
    }
    amps = {}
    for name, (rt, pl, out) in configs.items():
        X = sweep_response(rt, pl, w, sweep=sweep, speed=speed_rpm * RPM_TO_RAD_S, order=order, torque=torque)
        col = 0 if (out == "primary" or not rt.is_dmf) else 1
        amps[name] = np.abs(X[:, col])
    return ConfigurationComparison(w, amps, configs, J, Ja, wa, sweep, float(speed_rpm), float(order), float(torque))
