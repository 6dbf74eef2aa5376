r"""Forced response: the steady harmonic response ``(K - w^2 M + i w C) X = e T`` of a
:class:`~cpva_mbs.model.linear.LinearSystem` to an engine torque ``T e^{i w t}`` (by frequency
at one speed, or by engine order), its anti-resonances, and the closed-form response of two
inertias on a spring. Frequencies in rad/s (``frequency_hz`` in Hz), amplitudes in rad.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from cpva_mbs.model.linear import (LinearChain, LinearPendulum, LinearRotor, LinearSystem, check_parameter,
                                   dof_index, linear_matrices)
from cpva_mbs.core.units import RPM_TO_RAD_S

__all__ = [
    "FrequencyResponse",
    "TwoInertiaResponse",
    "antiresonances",
    "forced_response",
    "order_response",
    "solve_harmonic",
    "two_inertia_response",
]


@dataclass
class FrequencyResponse:
    """Steady harmonic response to an engine torque ``T e^{i w t}`` on the primary / rotor.

    Attributes
    ----------
    omega : ndarray, shape (f,)
        Excitation frequencies, rad/s.
    X : ndarray, shape (f, n_dof), complex
        Complex amplitudes of every DOF, rad (per ``torque`` N m).
    dof_names : list of str
    torque : float
        Torque amplitude, N m (1: per unit torque).
    omega0 : float
        Reference frequency of ``sigma`` (rad/s): the DMF's ``sqrt(k (J1+J2)/(J1 J2))``,
        NaN for a rigid rotor.
    input_index, carrier_index : int
        DOF of the torque input and of the carrier (secondary / rigid rotor).
    pendulum_index : ndarray
        DOF indices of the pendula.
    speed : float or ndarray
        Mean speed(s), rad/s (an array when the speed varies along the sweep).
    orders : ndarray or None
        Excitation orders ``omega / speed`` when the sweep is by order.
    system : LinearSystem or None
        The system (fixed speed only), used to refine anti-resonances.
    label : str
    """

    omega: np.ndarray
    X: np.ndarray
    dof_names: list[str]
    torque: float = 1.0
    omega0: float = float("nan")
    input_index: int = 0
    carrier_index: int = 0
    pendulum_index: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    speed: float | np.ndarray = 0.0
    orders: np.ndarray | None = None
    system: LinearSystem | None = field(default=None, repr=False)
    label: str = ""

    @property
    def sigma(self) -> np.ndarray:
        """Frequency ratio ``omega / omega0`` (-)."""
        return self.omega / self.omega0

    @property
    def frequency_hz(self) -> np.ndarray:
        """Excitation frequencies, Hz."""
        return self.omega / (2.0 * math.pi)

    def index(self, dof: int | str) -> int:
        """DOF index from an index, name or alias (:func:`cpva_mbs.model.linear.dof_index`)."""
        return dof_index(dof, self.dof_names, self.input_index, self.carrier_index)

    def amplitude(self, dof: int | str) -> np.ndarray:
        """|X| of one DOF, rad."""
        return np.abs(self.X[:, self.index(dof)])

    @property
    def primary(self) -> np.ndarray:
        """Amplitude of the primary (DMF) / rotor (rigid), rad."""
        return np.abs(self.X[:, self.input_index])

    @property
    def secondary(self) -> np.ndarray:
        """Amplitude of the carrier: the DMF secondary, or the rigid rotor itself, rad."""
        return np.abs(self.X[:, self.carrier_index])

    @property
    def pendula(self) -> np.ndarray:
        """Swing amplitudes, shape (f, n_pendula), rad."""
        return np.abs(self.X[:, self.pendulum_index])

    @property
    def carrier_acceleration(self) -> np.ndarray:
        """Amplitude of the carrier's angular acceleration ``omega^2 |X_carrier|``, rad/s^2."""
        return self.omega**2 * self.secondary

    def plot(self, ax: Any = None, *, dofs: Sequence[int | str] = ("primary", "secondary"),
             x: str = "auto", logy: bool = True) -> Any:
        """Amplitude (rad) of ``dofs`` vs ``x`` (``"sigma"``, ``"hz"``, ``"omega"``, ``"order"`` or
        ``"auto"``; :func:`~cpva_mbs.plots.linear.plot_frequency_response`); returns the Axes."""
        from cpva_mbs.plots.linear import plot_frequency_response  # lazy: plots/ sits above analysis/

        return plot_frequency_response(self, ax, dofs=dofs, x=x, logy=logy)


def solve_harmonic(system: LinearSystem, omega: np.ndarray, torque: float) -> np.ndarray:
    """Complex amplitudes ``X = (K - w^2 M + i w C)^-1 e T`` at each frequency.

    Parameters
    ----------
    system : LinearSystem
    omega : ndarray, shape (f,)
        Excitation frequencies, rad/s.
    torque : float
        Torque amplitude, N m.

    Returns
    -------
    ndarray, shape (f, n_dof), complex
        Amplitudes, rad.
    """
    F = system.excitation_vector * torque
    return np.array([np.linalg.solve(system.K - w * w * system.M + 1j * w * system.C, F) for w in omega])


def forced_response(
    system: LinearSystem,
    frequencies_rad_s: Sequence[float] | np.ndarray,
    torque: float = 1.0,
    *,
    label: str = "",
) -> FrequencyResponse:
    """Steady response to ``torque * e^{i w t}`` on the primary / rotor at each ``w``.

    Solves ``(K - w^2 M + i w C) X = e T`` directly. The matrix is singular at w = 0 (free
    rigid-body mode) and, undamped, at the natural frequencies: avoid those exact values.

    Parameters
    ----------
    system : LinearSystem
    frequencies_rad_s : array_like
        Excitation frequencies, rad/s.
    torque : float
        Torque amplitude, N m.
    label : str
        Plot title.

    Returns
    -------
    FrequencyResponse
    """
    w = np.atleast_1d(np.asarray(frequencies_rad_s, dtype=float))
    X = solve_harmonic(system, w, float(torque))
    return FrequencyResponse(w, X, list(system.dof_names), float(torque), system.omega0, system.input_index,
                             system.carrier_index, system.pendulum_indices, system.speed, None, system, label)


def order_response(
    rotor: "LinearRotor | LinearChain",
    pendula: LinearPendulum | Iterable[LinearPendulum] | None,
    speed: float,
    orders: Sequence[float] | np.ndarray,
    torque: float = 1.0,
) -> FrequencyResponse:
    """Response to engine orders at one mean speed: ``w = order * speed``.

    Parameters
    ----------
    rotor, pendula :
        As for :func:`linear_matrices`.
    speed : float
        Mean speed, rad/s.
    orders : array_like
        Excitation orders, -.
    torque : float
        Torque amplitude of each order, N m.

    Returns
    -------
    FrequencyResponse
        With ``orders`` set.
    """
    system = linear_matrices(rotor, pendula, speed)
    o = np.atleast_1d(np.asarray(orders, dtype=float))
    r = forced_response(system, o * float(speed), torque, label=f"orders at {speed / RPM_TO_RAD_S:.0f} rpm")
    r.orders = o
    return r


def antiresonances(response: FrequencyResponse, dof: int | str) -> np.ndarray:
    """Anti-resonance frequencies of one DOF: interior local minima of ``|X_dof|``.

    When the response was computed at one fixed speed (``response.system`` set), each
    sampled minimum is refined by a bounded scalar minimisation of ``|X_dof(w)|`` between
    its neighbours; otherwise the sampled frequency is returned. Undamped, a true
    anti-resonance is a zero of ``X_dof``; a transfer response can also have a non-zero
    minimum between two resonances, which is reported too (check ``|X|`` there). Round-off
    ripple on a stretch where ``|X|`` is identically zero is ignored.

    Parameters
    ----------
    response : FrequencyResponse
    dof : int or str
        DOF index, name or alias (``"primary"``, ``"secondary"``, ...).

    Returns
    -------
    ndarray
        Anti-resonance frequencies, rad/s, ascending.
    """
    k = response.index(dof)
    w = response.omega
    a = np.abs(response.X[:, k])
    tiny = 1e-12 * float(np.max(np.abs(response.X))) if a.size else 0.0
    out = []
    for i in range(1, len(w) - 1):
        if not (a[i] < a[i - 1] and a[i] <= a[i + 1]):
            continue
        if max(a[i - 1], a[i + 1]) <= tiny:
            continue  # round-off ripple on an identically-zero stretch (e.g. exact tuning)
        x = float(w[i])
        if response.system is not None:
            sysm = response.system

            def amp(om: float) -> float:
                return float(abs(solve_harmonic(sysm, np.array([om]), 1.0)[0, k]))

            res = minimize_scalar(amp, bounds=(w[i - 1], w[i + 1]), method="bounded",
                                  options={"xatol": 1e-12 * abs(w[i + 1])})
            if res.fun <= amp(x):
                x = float(res.x)
        out.append(x)
    return np.array(out)


# --------------------------------------------------------------------------- two inertias
@dataclass
class TwoInertiaResponse:
    """Closed-form harmonic response of two inertias on a spring (start-up paper eqs. 1-3).

    Attributes
    ----------
    omega : ndarray
        Excitation frequencies, rad/s.
    primary, secondary : ndarray, complex
        Complex amplitudes of primary and secondary, rad (real and signed when undamped:
        positive = in phase with the torque).
    ratio : ndarray, complex
        secondary / primary, ``(k + i w c) / (k + i w c + k_s - J2 w^2)`` (-).
    natural_frequencies : ndarray
        Undamped natural frequencies, rad/s, ascending (0 and ``sqrt(k (J1+J2)/(J1 J2))``
        when ``k_s = 0``).
    torque : float
        Torque amplitude, N m.
    """

    omega: np.ndarray
    primary: np.ndarray
    secondary: np.ndarray
    ratio: np.ndarray
    natural_frequencies: np.ndarray
    torque: float

    def plot(self, ax: Any = None) -> Any:
        """|primary| and |secondary| (rad) vs frequency (Hz), log scale
        (:func:`~cpva_mbs.plots.linear.plot_two_inertia_response`); returns the Axes."""
        from cpva_mbs.plots.linear import plot_two_inertia_response  # lazy: plots/ sits above analysis/

        return plot_two_inertia_response(self, ax)


def two_inertia_response(
    J1: float,
    J2: float,
    k: float,
    torque: float,
    omega: float | Sequence[float] | np.ndarray,
    *,
    damping: float = 0.0,
    secondary_stiffness: float = 0.0,
) -> TwoInertiaResponse:
    """Two inertias on a spring, harmonic torque on the primary (start-up paper eq. 3, re-derived).

    ``(k + i w c - J1 w^2) X1 - (k + i w c) X2 = T`` and
    ``-(k + i w c) X1 + (k + i w c + k_s - J2 w^2) X2 = 0`` give, with ``z = k + i w c``,
    ``D = z (k_s - (J1 + J2) w^2) - J1 w^2 (k_s - J2 w^2)``::

        X1 = T (z + k_s - J2 w^2) / D,   X2 = T z / D,   X2/X1 = z / (z + k_s - J2 w^2).

    Undamped, ``k_s = 0``: ``D = w^2 (J1 J2 w^2 - k (J1 + J2))``, natural frequencies 0 and
    ``sqrt(k (J1 + J2)/(J1 J2))``, ratio ``k / (k - J2 w^2)`` (the paper's eq. 2 is this
    formula; its eq. 3 is |X2|).

    Parameters
    ----------
    J1, J2 : float
        Primary and secondary inertias, kg m^2.
    k : float
        Spring stiffness, N m/rad.
    torque : float
        Torque amplitude on the primary, N m.
    omega : float or array_like
        Excitation frequency, rad/s.
    damping : float
        Viscous damping c between the inertias, N m s/rad.
    secondary_stiffness : float
        k_s, stiffness from the secondary to ground (the paper's K_s), N m/rad.

    Returns
    -------
    TwoInertiaResponse
    """
    J1, J2, k = check_parameter("J1", J1), check_parameter("J2", J2), check_parameter("k", k)
    c = check_parameter("damping", damping, positive=False)
    ks = check_parameter("secondary_stiffness", secondary_stiffness, positive=False)
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    z = k + 1j * w * c
    D = z * (ks - (J1 + J2) * w**2) - J1 * w**2 * (ks - J2 * w**2)
    X1 = torque * (z + ks - J2 * w**2) / D
    X2 = torque * z / D
    # Natural frequencies: J1 J2 w^4 - (k (J1 + J2) + ks J1) w^2 + k ks = 0.
    b = k * (J1 + J2) + ks * J1
    disc = math.sqrt(max(b * b - 4.0 * J1 * J2 * k * ks, 0.0))
    lam = np.array([(b - disc) / (2 * J1 * J2), (b + disc) / (2 * J1 * J2)])
    if ks == 0.0:
        lam[0] = 0.0
    if c == 0.0:
        X1, X2 = X1.real + 0j, X2.real + 0j
    return TwoInertiaResponse(w, X1, X2, z / (z + ks - J2 * w**2), np.sqrt(np.maximum(lam, 0.0)), float(torque))
