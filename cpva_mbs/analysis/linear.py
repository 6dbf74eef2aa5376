r"""Linear analysis of a rotor (rigid, dual-mass flywheel or a torsional chain of inertias)
carrying point-mass pendula.

Pure numpy/scipy (no Exudyn). SI units throughout: kg m^2, kg, m, N m/rad, N m s/rad,
rad, rad/s; names ending in ``_hz`` are in Hz, ``_rpm`` in rev/min.

Coordinates
-----------
DMF: ``h1`` (primary) and ``h2`` (secondary, the pendulum carrier), the oscillating parts
of the flywheel angles ``alpha = Omega t + h1``, ``beta = Omega t + h2``; rigid rotor: ``h``
(the carrier itself); chain (:class:`LinearChain`, e.g. a start-up driveline): the
oscillating part of every lumped body's absolute angle, one of which carries the pendula.
One swing angle ``phi_i`` per pendulum, measured relative to the carrier. Pendulum i: mass
``m_i``, pivot at radius ``R_i`` on the carrier, centre of mass at ``L_i`` from the pivot,
radius of gyration ``rho_i`` about its centre of mass, bearing damping ``c_i``.

The coordinates carry human names (:attr:`LinearSystem.dof_names`) and one-line
explanations (:attr:`LinearSystem.dof_descriptions`): ``"rotor"`` (h), ``"DMF primary"``
(h1), ``"DMF secondary"`` (h2), a chain's body names (e.g. ``"I3 crank 1"``), and
``"pendulum k swing"`` for phi_k, numbered over all groups.

Linearisation (re-derived from docs/physics.md §2's kinetic energy plus the pendulum's own inertia)
---------------------------------------------------------------------------------------
Kinetic energy, with ``J_c`` the carrier inertia (``J2`` or ``J``)::

    T = 1/2 J1 alpha'^2 + 1/2 J_c beta'^2
        + sum_i 1/2 m_i [R_i^2 beta'^2 + (L_i^2 + rho_i^2)(beta' + phi_i')^2
                         + 2 R_i L_i beta' (beta' + phi_i') cos(phi_i)]

(the centre of mass moves on ``R e_r(beta) + L e_r(beta + phi)``; the body spins at
``beta' + phi'``). Lagrange's equation for ``phi_i`` is exactly::

    m_i [(L_i^2 + rho_i^2)(beta'' + phi_i'') + R_i L_i (beta'' cos phi_i + beta'^2 sin phi_i)]
        + c_i phi_i' = 0 .

With ``beta' = Omega + h2'`` and ``|phi| << 1``, the products ``h2' phi``, ``phi' sin phi``
(the carrier equation's Coriolis term ``-m R L (2 beta' + phi') phi' sin phi``) are of second
order and drop out; ``beta'^2 sin phi -> Omega^2 phi``. The result is
``M q'' + C q' + K q = e T(t)`` with, for every pendulum i (DOF index i, carrier index c)::

    M[c, c] = J_c + sum_i m_i ((R_i + L_i)^2 + rho_i^2)
    M[c, i] = M[i, c] = m_i (L_i^2 + rho_i^2 + R_i L_i)
    M[i, i] = m_i (L_i^2 + rho_i^2)
    K[i, i] = m_i R_i L_i Omega^2            (centrifugal stiffness)
    C[i, i] = c_i                            (bearing damping; no carrier entry)

and, for a DMF (DOFs 0 = primary, 1 = secondary)::

    M[0, 0] = J1
    K[0:2, 0:2] = k [[1, -1], [-1, 1]]
    C[0:2, 0:2] = c [[1, -1], [-1, 1]] + diag(c1, c2)   (DMF damping, damping to ground)

or, for a rigid rotor (DOF 0), ``C[0, 0] = c_ground`` and no spring. The engine torque acts
on the primary (DMF) or the rotor (rigid): ``e = [1, 0, ...]``. A chain gives its own rotor
block (M, C, K of its bodies) and torque input vector; the pendula add to its carrier body as
above. Pendula are coupled only to the carrier. For one pendulum on a DMF this is exactly
docs/physics.md §6's M and K.

Notes on the derivation:

* The bearing torque ``-c_i phi_i'`` acts between pendulum and carrier; its virtual work is
  ``-c_i phi_i' delta phi_i`` because ``phi_i`` is already the relative angle, so it has no
  generalised force on ``h2``. The seed paper's ``Q_beta = c_p phi' cos(phi) - c_b beta'``
  (and the ``- c_p phi'`` in its eq. 5) double-counts the reaction and would make C
  non-symmetric; it is not used.
* Damping to ground ``c_a (Omega + h1')`` has a constant part ``c_a Omega`` that the mean
  torque ``T0`` balances; only ``c_a h1'`` remains in the oscillation equations.
* Tuned order on a non-moving carrier: ``n_i^2 = K_ii / (M_ii Omega^2) = R_i L_i /
  (L_i^2 + rho_i^2)`` (``sqrt(R/L)`` for a point mass, docs/physics.md §2).
* ``M`` is positive definite whenever ``J_c > 0`` (the Schur complement of the pendulum
  block is ``J_c + sum m_i R_i^2 rho_i^2 / (L_i^2 + rho_i^2)``). ``K`` has exactly one
  zero eigenvalue for ``Omega > 0``: the free-free rigid-body rotation.
* ``count`` identical pendula are kept as ``count`` separate DOFs. Their symmetric
  combination acts on the carrier like one pendulum of ``count`` times the mass; the
  ``count - 1`` antisymmetric combinations (``sum_j phi_j = 0``) leave the carrier at rest and
  vibrate at exactly ``n Omega``.

Harmonic response: ``T(t) = Re(T e^{i w t})``, ``q = Re(X e^{i w t})``,
``(K - w^2 M + i w C) X = e T``. For ``T sin(w t)`` the amplitudes are the same ``|X|``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import scipy.linalg
from scipy.optimize import minimize_scalar

__all__ = [
    "LinearPendulum",
    "LinearRotor",
    "LinearChain",
    "LinearSystem",
    "Modes",
    "Campbell",
    "Veering",
    "Crossing",
    "FrequencyResponse",
    "TwoInertiaResponse",
    "TuningStudy",
    "ConfigurationComparison",
    "linear_matrices",
    "natural_frequencies",
    "campbell",
    "forced_response",
    "order_response",
    "antiresonances",
    "two_inertia_response",
    "tuning_study",
    "configuration_comparison",
    "seed_dmf",
    "seed_pendulum",
    "SEED_STIFFNESS",
    "SEED_TORQUE",
    "SEED_SPEED_RPM",
    "SEED_ORDER",
]

RPM = math.pi / 30.0  # rad/s per rpm

# Seed paper ("dmf-cpva-linear-analysis", docs/physics.md §6), SI.
SEED_STIFFNESS = 20.0 * 180.0 / math.pi  # 20 N m/deg in N m/rad
SEED_TORQUE = 40.0  # N m
SEED_SPEED_RPM = 300.0  # rpm
SEED_ORDER = 2.0  # 4-cylinder 4-stroke


def _check(name: str, value: float, *, positive: bool = True) -> float:
    """Validate a finite (> 0 or >= 0) float parameter; returns it as float."""
    v = float(value)
    if not math.isfinite(v) or (v <= 0 if positive else v < 0):
        raise ValueError(f"{name} must be a finite number {'> 0' if positive else '>= 0'}, got {value!r}")
    return v


# --------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class LinearPendulum:
    """Point-mass-like pendulum (with optional own inertia) on the carrier.

    Parameters
    ----------
    mass : float
        Mass of EACH pendulum, kg.
    pivot_radius : float
        R, distance from the rotor axis to the pivot, m.
    length : float
        L, distance from the pivot to the centre of mass, m.
    radius_of_gyration : float
        rho_g, radius of gyration about the centre of mass, m (0: point mass).
    damping : float
        Bearing viscous damping on the swing angle, N m s/rad (each pendulum).
    count : int
        Number of identical pendula; each is a separate DOF.
    """

    mass: float
    pivot_radius: float
    length: float
    radius_of_gyration: float = 0.0
    damping: float = 0.0
    count: int = 1

    def __post_init__(self) -> None:
        for name in ("mass", "pivot_radius", "length"):
            _check(f"LinearPendulum.{name}", getattr(self, name))
        _check("LinearPendulum.radius_of_gyration", self.radius_of_gyration, positive=False)
        _check("LinearPendulum.damping", self.damping, positive=False)
        if int(self.count) != self.count or self.count < 1:
            raise ValueError(f"LinearPendulum.count must be an integer >= 1, got {self.count!r}")

    @property
    def tuned_order(self) -> float:
        """Linear order on a non-moving carrier, ``sqrt(R L / (L^2 + rho_g^2))`` (-)."""
        L, g = self.length, self.radius_of_gyration
        return math.sqrt(self.pivot_radius * L / (L * L + g * g))

    @property
    def locked_inertia(self) -> float:
        """Inertia about the axis of ALL ``count`` pendula locked at phi = 0,
        ``count m ((R + L)^2 + rho_g^2)``, kg m^2."""
        return self.count * self.mass * ((self.pivot_radius + self.length) ** 2 + self.radius_of_gyration**2)

    def linear_terms(self) -> tuple[float, float, float, float]:
        """(M_cc, M_cs, M_ss, kappa) of ONE pendulum: carrier inertia, coupling, own inertia
        (kg m^2) and centrifugal stiffness per Omega^2, K_ss = kappa Omega^2 (kg m^2)."""
        m, R, L, rg = self.mass, self.pivot_radius, self.length, self.radius_of_gyration
        return m * ((R + L) ** 2 + rg**2), m * (L * L + rg * rg + R * L), m * (L * L + rg * rg), m * R * L

    def lumped(self) -> "LinearPendulum":
        """The group as one pendulum of ``count`` times the mass and damping."""
        return LinearPendulum(self.mass * self.count, self.pivot_radius, self.length,
                              self.radius_of_gyration, self.damping * self.count)

    def with_order(self, order: float) -> "LinearPendulum":
        """Same mass, pivot and gyration radius, length L (m) re-chosen so that
        ``tuned_order == order``: the larger root of ``n^2 L^2 - R L + n^2 rho_g^2 = 0``."""
        n2 = _check("order", order) ** 2
        R, g = self.pivot_radius, self.radius_of_gyration
        disc = R * R - 4.0 * n2 * n2 * g * g
        if disc < 0:
            raise ValueError(f"order {order} is unreachable with R = {R} m, rho_g = {g} m")
        length = (R + math.sqrt(disc)) / (2.0 * n2)
        return LinearPendulum(self.mass, R, length, g, self.damping, self.count)


@dataclass(frozen=True)
class LinearBody:
    """Any one-coordinate pendulum body, linearised: kinetic energy
    ``1/2 a0 w^2 + b0 w s' + 1/2 c0 s'^2`` and centrifugal stiffness ``kappa Omega^2`` on its
    coordinate s (e.g. a trapezoidal pendulum: a0 = A(0), b0 = B(0), c0 = C(0),
    kappa = -A''(0)/2). A point-mass pendulum is the special case a0 = m(R+L)^2,
    b0 = m(L^2 + RL), c0 = m L^2, kappa = m R L.

    Parameters
    ----------
    a0, b0, c0 : float
        kg m^2 (per pendulum).
    kappa : float
        kg m^2 (per pendulum), > 0.
    damping : float
        Viscous damping on s, N m s/rad.
    count : int
    """

    a0: float
    b0: float
    c0: float
    kappa: float
    damping: float = 0.0
    count: int = 1

    def __post_init__(self) -> None:
        for name in ("a0", "c0", "kappa"):
            _check(f"LinearBody.{name}", getattr(self, name))
        _check("LinearBody.damping", self.damping, positive=False)
        if int(self.count) != self.count or self.count < 1:
            raise ValueError(f"LinearBody.count must be an integer >= 1, got {self.count!r}")

    @property
    def tuned_order(self) -> float:
        """sqrt(kappa / c0): linear order on a non-moving carrier (-)."""
        return math.sqrt(self.kappa / self.c0)

    @property
    def locked_inertia(self) -> float:
        """count * a0, kg m^2."""
        return self.count * self.a0

    def linear_terms(self) -> tuple[float, float, float, float]:
        return self.a0, self.b0, self.c0, self.kappa

    def lumped(self) -> "LinearBody":
        n = self.count
        return LinearBody(self.a0 * n, self.b0 * n, self.c0 * n, self.kappa * n, self.damping * n)


@dataclass(frozen=True)
class LinearRotor:
    """The pendulum carrier's rotor: rigid (one inertia) or a dual-mass flywheel.

    Build with :meth:`rigid` or :meth:`dmf` (or the keyword fields directly: give either
    ``inertia`` or all of ``primary_inertia``, ``secondary_inertia``, ``stiffness``).

    Parameters
    ----------
    inertia : float or None
        Rigid rotor inertia, kg m^2.
    damping_to_ground : float
        Rigid rotor viscous damping to ground, N m s/rad.
    primary_inertia, secondary_inertia : float or None
        DMF primary J1 (engine side, torque input) and secondary J2 (pendulum carrier), kg m^2.
    stiffness : float or None
        DMF spring k between primary and secondary, N m/rad.
    damping : float
        DMF viscous damping between primary and secondary, N m s/rad.
    primary_damping, secondary_damping : float
        Damping of primary / secondary to ground, N m s/rad.
    """

    inertia: float | None = None
    damping_to_ground: float = 0.0
    primary_inertia: float | None = None
    secondary_inertia: float | None = None
    stiffness: float | None = None
    damping: float = 0.0
    primary_damping: float = 0.0
    secondary_damping: float = 0.0

    def __post_init__(self) -> None:
        dmf_fields = (self.primary_inertia, self.secondary_inertia, self.stiffness)
        if self.inertia is not None:
            if any(v is not None for v in dmf_fields):
                raise ValueError("LinearRotor: give either inertia (rigid) or the DMF fields, not both")
            _check("LinearRotor.inertia", self.inertia)
        elif all(v is not None for v in dmf_fields):
            for name in ("primary_inertia", "secondary_inertia", "stiffness"):
                _check(f"LinearRotor.{name}", getattr(self, name))
        else:
            raise ValueError("LinearRotor: give inertia (rigid) or primary_inertia, secondary_inertia and stiffness (DMF)")
        for name in ("damping_to_ground", "damping", "primary_damping", "secondary_damping"):
            _check(f"LinearRotor.{name}", getattr(self, name), positive=False)

    @classmethod
    def rigid(cls, inertia: float, damping_to_ground: float = 0.0) -> "LinearRotor":
        """Rigid rotor of inertia ``inertia`` (kg m^2), damping to ground (N m s/rad)."""
        return cls(inertia=inertia, damping_to_ground=damping_to_ground)

    @classmethod
    def dmf(
        cls,
        primary_inertia: float,
        secondary_inertia: float,
        stiffness: float,
        damping: float = 0.0,
        primary_damping: float = 0.0,
        secondary_damping: float = 0.0,
    ) -> "LinearRotor":
        """Dual-mass flywheel (kg m^2, N m/rad, N m s/rad); see the class parameters."""
        return cls(
            primary_inertia=primary_inertia,
            secondary_inertia=secondary_inertia,
            stiffness=stiffness,
            damping=damping,
            primary_damping=primary_damping,
            secondary_damping=secondary_damping,
        )

    @property
    def is_dmf(self) -> bool:
        """True for a dual-mass flywheel."""
        return self.inertia is None

    @property
    def total_inertia(self) -> float:
        """Rotor inertia without pendula, kg m^2."""
        return float(self.inertia) if not self.is_dmf else float(self.primary_inertia + self.secondary_inertia)

    @property
    def carrier_inertia(self) -> float:
        """Inertia of the pendulum carrier (secondary or rigid rotor), kg m^2."""
        return float(self.secondary_inertia if self.is_dmf else self.inertia)

    @property
    def omega0(self) -> float:
        """DMF natural frequency without pendula ``sqrt(k (J1 + J2) / (J1 J2))``, rad/s
        (NaN for a rigid rotor)."""
        if not self.is_dmf:
            return float("nan")
        J1, J2 = self.primary_inertia, self.secondary_inertia
        return math.sqrt(self.stiffness * (J1 + J2) / (J1 * J2))


@dataclass(frozen=True, eq=False)
class LinearChain:
    """A torsional chain of lumped rotor bodies, linearised: the rotor block of a
    :class:`LinearSystem` given by its matrices (e.g. a start-up driveline,
    :meth:`cpva_mbs.rotors.driveline.DrivelineRotor.linear_model`).

    Coordinates are the oscillating parts of the bodies' absolute angles about the mean
    rotation ``Omega t`` (rad); the pendula ride on body ``carrier_index``.

    Parameters
    ----------
    mass : ndarray, shape (n, n)
        Inertia matrix, kg m^2 (symmetric, positive definite; diagonal for absolute angles).
    damping : ndarray, shape (n, n)
        Viscous damping matrix (shafts, DMF, to ground), N m s/rad, symmetric.
    stiffness : ndarray, shape (n, n)
        Stiffness matrix (shafts, the DMF at its operating stage), N m/rad, symmetric.
    names : tuple of str
        Human name of each body coordinate (e.g. ``"I3 crank 1"``).
    descriptions : tuple of str
        One line per coordinate: what it is.
    carrier_index : int
        Body carrying the pendula (a DMF secondary).
    input_index : int
        The engine side's reference body (the DMF primary): the ``"primary"`` alias.
    excitation : ndarray, shape (n,)
        Where a unit engine torque enters (entries sum to 1), -.
    dmf_pair : tuple of int or None
        (primary, secondary) body indices of a DMF in the chain.
    notes : tuple of str
        What the linearisation assumed (operating stage, what is left out), for the output.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    names: tuple[str, ...]
    descriptions: tuple[str, ...]
    carrier_index: int
    input_index: int
    excitation: np.ndarray
    dmf_pair: tuple[int, int] | None = None
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        mats = [np.array(getattr(self, name), dtype=float) for name in ("mass", "damping", "stiffness")]
        n = mats[0].shape[0] if mats[0].ndim == 2 else -1
        for name, mat in zip(("mass", "damping", "stiffness"), mats):
            if mat.shape != (n, n) or not np.all(np.isfinite(mat)) or not np.allclose(mat, mat.T, rtol=1e-12, atol=0.0):
                raise ValueError(f"LinearChain.{name}: expected a finite symmetric (n, n) matrix")
            object.__setattr__(self, name, mat)
        if np.linalg.eigvalsh(mats[0]).min() <= 0:
            raise ValueError("LinearChain.mass: expected a positive definite inertia matrix")
        e = np.array(self.excitation, dtype=float)
        if e.shape != (n,):
            raise ValueError(f"LinearChain.excitation: expected {n} entries")
        object.__setattr__(self, "excitation", e)
        if len(self.names) != n or len(self.descriptions) != n or len(set(self.names)) != n:
            raise ValueError(f"LinearChain: expected {n} distinct names and {n} descriptions")
        for name in ("carrier_index", "input_index"):
            if not 0 <= getattr(self, name) < n:
                raise ValueError(f"LinearChain.{name}: expected a body index 0..{n - 1}")

    @property
    def is_dmf(self) -> bool:
        """False: a chain is not the two-inertia DMF of the seed studies (they refuse it)."""
        return False

    @property
    def n_bodies(self) -> int:
        """Number of rotor coordinates."""
        return self.mass.shape[0]

    @property
    def total_inertia(self) -> float:
        """Inertia of the whole chain without pendula (rigid-body mode), kg m^2."""
        return float(self.mass.sum())

    @property
    def carrier_inertia(self) -> float:
        """Inertia of the carrier body, kg m^2."""
        return float(self.mass[self.carrier_index, self.carrier_index])

    @property
    def omega0(self) -> float:
        """NaN: a chain has no single reference frequency (rad/s)."""
        return float("nan")


@dataclass
class _RotorBlock:
    """The rotor's part of a :class:`LinearSystem`."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    names: list[str]
    descriptions: list[str]
    input_index: int
    carrier_index: int
    excitation: np.ndarray
    dmf_pair: tuple[int, int] | None
    notes: tuple[str, ...]


def _rotor_block(rotor: "LinearRotor | LinearChain") -> _RotorBlock:
    """Rotor matrices, coordinate names and descriptions, indices and torque input."""
    if isinstance(rotor, LinearChain):
        return _RotorBlock(rotor.mass.copy(), rotor.damping.copy(), rotor.stiffness.copy(), list(rotor.names),
                           list(rotor.descriptions), rotor.input_index, rotor.carrier_index, rotor.excitation.copy(),
                           rotor.dmf_pair, rotor.notes)
    if rotor.is_dmf:
        M = np.diag([float(rotor.primary_inertia), float(rotor.secondary_inertia)])
        K = rotor.stiffness * np.array([[1.0, -1.0], [-1.0, 1.0]])
        C = rotor.damping * np.array([[1.0, -1.0], [-1.0, 1.0]]) + np.diag([rotor.primary_damping,
                                                                          rotor.secondary_damping])
        names = ["DMF primary", "DMF secondary"]
        descriptions = [
            f"DMF primary: absolute angle of the engine-side flywheel (J1 = {rotor.primary_inertia:.4g} kg m^2) "
            "about the mean rotation, rad; takes the engine torque",
            f"DMF secondary: absolute angle of the output-side flywheel (J2 = {rotor.secondary_inertia:.4g} kg m^2) "
            "about the mean rotation, rad; absorbers ride on it; minus DMF primary it is the DMF relative angle",
        ]
        return _RotorBlock(M, C, K, names, descriptions, 0, 1, np.array([1.0, 0.0]), (0, 1),
                           (f"DMF spring {rotor.stiffness:.4g} N m/rad (a multistage spring at its first stage: "
                            "zero twist)",))
    M = np.array([[float(rotor.inertia)]])
    C = np.array([[float(rotor.damping_to_ground)]])
    descriptions = [f"rotor: absolute angle of the rigid rotor (J = {rotor.inertia:.4g} kg m^2) about the mean "
                    "rotation, rad; takes the engine torque, absorbers ride on it"]
    return _RotorBlock(M, C, np.zeros((1, 1)), ["rotor"], descriptions, 0, 0, np.array([1.0]), None, ())


def _pendula(pendula: LinearPendulum | Iterable[LinearPendulum] | None) -> list[LinearPendulum]:
    """Normalise the ``pendula`` argument to a list."""
    if pendula is None:
        return []
    if isinstance(pendula, (LinearPendulum, LinearBody)):
        return [pendula]
    out = list(pendula)
    for p in out:
        if not isinstance(p, (LinearPendulum, LinearBody)):
            raise TypeError(f"pendula must be LinearPendulum or LinearBody instances, got {type(p).__name__}")
    return out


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


# --------------------------------------------------------------------------- matrices
@dataclass
class LinearSystem:
    """Linear equations ``M q'' + C q' + K q = excitation_vector * T(t)``.

    Attributes
    ----------
    M, C, K : ndarray, shape (n, n)
        Mass (kg m^2), damping (N m s/rad) and stiffness (N m/rad) matrices, symmetric.
    dof_names : list of str
        Human names of the coordinates: ``"rotor"`` (rigid), ``"DMF primary"``,
        ``"DMF secondary"`` (DMF) or a chain's body names (``"I3 crank 1"``, ...), then
        ``"pendulum k swing"`` per pendulum (k = 1, 2, ... over all groups).
    excitation_vector : ndarray, shape (n,)
        Where a unit engine torque enters (1 on the primary / rotor; a driveline shares it
        among its cranks), -.
    speed : float
        Mean speed Omega, rad/s.
    input_index, carrier_index : int
        DOF of the engine side's reference (the torque input; a chain's DMF primary) and of
        the pendulum carrier.
    pendulum_groups : list of ndarray
        DOF indices of each :class:`LinearPendulum` (``count`` each).
    omega0 : float
        DMF natural frequency without pendula (rad/s), NaN for a rigid rotor or a chain.
    dof_descriptions : list of str
        One line per coordinate: what it is (body and inertia, or pendulum and group), unit.
    dmf_pair : tuple of int or None
        (primary, secondary) DOF indices of a DMF: its relative angle is
        ``q[secondary] - q[primary]``.
    notes : tuple of str
        Assumptions of the linearisation (e.g. a driveline's DMF stage).
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    dof_names: list[str]
    excitation_vector: np.ndarray
    speed: float = 0.0
    input_index: int = 0
    carrier_index: int = 0
    pendulum_groups: list[np.ndarray] = field(default_factory=list)
    omega0: float = float("nan")
    dof_descriptions: list[str] = field(default_factory=list)
    dmf_pair: tuple[int, int] | None = None
    notes: tuple[str, ...] = ()

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom."""
        return len(self.dof_names)

    @property
    def pendulum_indices(self) -> np.ndarray:
        """DOF indices of all pendula."""
        return np.concatenate(self.pendulum_groups) if self.pendulum_groups else np.zeros(0, int)

    @property
    def is_damped(self) -> bool:
        """True if any damping coefficient is non-zero."""
        return bool(np.any(self.C != 0.0))

    def index(self, dof: int | str) -> int:
        """DOF index from an index, a DOF name or an alias: ``"primary"``/``"input"``,
        ``"secondary"``/``"carrier"``/``"rotor"``."""
        if isinstance(dof, (int, np.integer)):
            return int(dof)
        alias = {"primary": self.input_index, "input": self.input_index, "secondary": self.carrier_index,
                 "carrier": self.carrier_index, "rotor": self.carrier_index}
        if dof in alias:
            return alias[dof]
        if dof in self.dof_names:
            return self.dof_names.index(dof)
        raise KeyError(f"unknown DOF {dof!r}; have {self.dof_names}")


def linear_matrices(
    rotor: LinearRotor,
    pendula: LinearPendulum | Iterable[LinearPendulum] | None,
    speed: float,
) -> LinearSystem:
    """Linearised M, C, K about the mean speed (module docstring gives the formulas).

    Parameters
    ----------
    rotor : LinearRotor or LinearChain
        Rigid rotor, DMF or chain; the pendula sit on the rigid rotor / the DMF secondary /
        the chain's carrier body.
    pendula : LinearPendulum, sequence of them, or None
        Pendulum groups; each group contributes ``count`` DOFs.
    speed : float
        Mean speed Omega, rad/s (sets the centrifugal stiffness m R L Omega^2).

    Returns
    -------
    LinearSystem
    """
    groups = _pendula(pendula)
    speed = float(speed)
    if not math.isfinite(speed):
        raise ValueError(f"speed must be finite, got {speed!r}")
    block = _rotor_block(rotor)
    names, descriptions = list(block.names), list(block.descriptions)
    r = len(names)
    c = block.carrier_index
    n_p = sum(int(p.count) for p in groups)
    n = r + n_p
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    M[:r, :r], C[:r, :r], K[:r, :r] = block.M, block.C, block.K
    idx_groups: list[np.ndarray] = []
    i = r
    for g, p in enumerate(groups, start=1):
        m_cc, m_cs, m_ss, kappa = p.linear_terms()
        idx = []
        for j in range(1, int(p.count) + 1):
            M[c, c] += m_cc
            M[c, i] = M[i, c] = m_cs
            M[i, i] = m_ss
            K[i, i] = kappa * speed**2
            C[i, i] = p.damping
            names.append(f"pendulum {i - r + 1} swing")
            descriptions.append(f"pendulum {i - r + 1} swing: pendulum {j} of {int(p.count)} in group {g}, its swing "
                                f"angle relative to the carrier ({block.names[c]}), rad (tuned order "
                                f"{p.tuned_order:.4g})")
            idx.append(i)
            i += 1
        idx_groups.append(np.array(idx, dtype=int))
    e = np.zeros(n)
    e[:r] = block.excitation
    return LinearSystem(M, C, K, names, e, speed, block.input_index, c, idx_groups, rotor.omega0, descriptions,
                        block.dmf_pair, block.notes)


# --------------------------------------------------------------------------- modes
@dataclass
class Modes:
    """Modal data of a :class:`LinearSystem`.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (n,)
        Undamped natural frequencies, ascending, Hz; the rigid-body mode is exactly 0.
    shapes : ndarray, shape (n_dof, n)
        Mode shapes (columns), scaled to max |entry| = 1 with the largest entry positive.
    mass_normalised : ndarray, shape (n_dof, n)
        The same shapes scaled to ``phi^T M phi = 1`` (kg^-1/2 m^-1), same signs.
    dof_names : list of str
    speed : float
        Mean speed, rad/s.
    damped_eigenvalues : ndarray or None
        When C != 0: eigenvalues s (1/s) of ``(s^2 M + s C + K) x = 0``, one per
        oscillatory conjugate pair (Im s > 0) plus the real ones, sorted by |s|; else None.
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    mass_normalised: np.ndarray
    dof_names: list[str]
    speed: float
    damped_eigenvalues: np.ndarray | None = None

    @property
    def omegas(self) -> np.ndarray:
        """Undamped natural frequencies, rad/s."""
        return 2.0 * math.pi * self.frequencies_hz

    @property
    def damped_frequencies_hz(self) -> np.ndarray | None:
        """Damped natural frequencies ``Im(s) / 2 pi`` (Hz) of the damped eigenvalues."""
        return None if self.damped_eigenvalues is None else self.damped_eigenvalues.imag / (2.0 * math.pi)

    @property
    def damping_ratios(self) -> np.ndarray | None:
        """Modal damping ratios ``-Re(s)/|s|`` (-) of the damped eigenvalues (NaN for s = 0)."""
        if self.damped_eigenvalues is None:
            return None
        s = self.damped_eigenvalues
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(np.abs(s) > 0, -s.real / np.abs(s), np.nan)

    def plot(self, ax: Any = None) -> Any:
        """Mode shapes as grouped bars, one group per DOF; returns the Axes."""
        ax = _axes(ax, (7, 3.5))
        n_dof, n_modes = self.shapes.shape
        width = 0.8 / max(n_modes, 1)
        x = np.arange(n_dof)
        for k in range(n_modes):
            ax.bar(x + (k - (n_modes - 1) / 2) * width, self.shapes[:, k], width,
                   label=f"{self.frequencies_hz[k]:.3g} Hz")
        ax.set_xticks(x, self.dof_names, rotation=30, ha="right", fontsize=8)
        ax.set_ylabel("mode shape (max |.| = 1)")
        ax.set_title(f"modes at {self.speed / RPM:.0f} rpm", fontsize=10)
        ax.axhline(0, color="0.3", lw=0.6)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        return ax


_ZERO_TOL = 1e-9  # relative threshold (on omega^2) below which an eigenvalue is a rigid mode


def _undamped_eigen(M: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues omega^2 (ascending, rigid modes clamped to exactly 0) and M-normalised
    eigenvectors of ``K x = omega^2 M x``."""
    lam, vec = scipy.linalg.eigh(K, M)
    scale = max(float(np.max(np.abs(lam))), 0.0)
    lam = np.where(np.abs(lam) <= _ZERO_TOL * scale, 0.0, lam)
    if np.any(lam < 0):
        raise ValueError(f"negative eigenvalue {lam.min():.3g} (rad/s)^2: K is not positive semi-definite")
    return lam, vec


def _eigvals_hz(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Undamped natural frequencies (Hz, ascending, rigid modes exactly 0)."""
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    scale = float(np.max(np.abs(lam))) if lam.size else 0.0
    lam = np.where(np.abs(lam) <= _ZERO_TOL * scale, 0.0, lam)
    return np.sqrt(np.maximum(lam, 0.0)) / (2.0 * math.pi)


def natural_frequencies(system: LinearSystem) -> Modes:
    """Undamped modal analysis (``scipy.linalg.eigh`` on the symmetric M, K) plus the damped
    complex eigenvalues when C != 0.

    Parameters
    ----------
    system : LinearSystem

    Returns
    -------
    Modes
        Frequencies in Hz, ascending, the free-free rigid-body mode exactly 0.
    """
    lam, vec = _undamped_eigen(system.M, system.K)
    freqs = np.sqrt(lam) / (2.0 * math.pi)
    shapes = np.empty_like(vec)
    massn = np.empty_like(vec)
    for k in range(vec.shape[1]):
        v = vec[:, k]
        big = np.flatnonzero(np.abs(v) >= (1.0 - 1e-9) * np.max(np.abs(v)))[0]  # first largest entry
        sign = 1.0 if v[big] > 0 else -1.0
        massn[:, k] = sign * v
        shapes[:, k] = sign * v / abs(v[big])
    damped = None
    if system.is_damped:
        damped = _damped_eigenvalues(system.M, system.C, system.K)
    return Modes(freqs, shapes, massn, list(system.dof_names), system.speed, damped)


def _damped_eigenvalues(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """State-space eigenvalues of ``M q'' + C q' + K q = 0``: one per conjugate pair
    (Im s > 0) and the real ones, sorted by |s|; values below 1e-7 max|s| set to 0."""
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    s = scipy.linalg.eig(A, B, right=False)
    s = s[np.isfinite(s)]
    scale = float(np.max(np.abs(s))) if s.size else 0.0
    tiny = 1e-7 * scale
    s = np.where(np.abs(s.real) < tiny, 1j * s.imag, s)
    s = np.where(np.abs(s.imag) < tiny, s.real + 0j, s)
    s = s[s.imag >= 0]
    return s[np.lexsort((s.imag, np.abs(s)))]


# --------------------------------------------------------------------------- Campbell
@dataclass(frozen=True)
class Veering:
    """Closest approach of two adjacent (sorted) frequency branches.

    Attributes
    ----------
    lower_mode : int
        Column index of the lower branch (the upper one is ``lower_mode + 1``).
    speed_rpm : float
        Speed of the minimum gap, rpm (refined by a bounded scalar minimisation).
    gap_hz : float
        Minimum gap between the two branches, Hz.
    frequency_hz : float
        Mean of the two branch frequencies there, Hz.
    """

    lower_mode: int
    speed_rpm: float
    gap_hz: float
    frequency_hz: float


@dataclass(frozen=True)
class Crossing:
    """Intersection of a frequency branch with an order line (a resonance speed).

    Attributes
    ----------
    mode : int
        Branch (column) index.
    order : float
        Excitation order.
    speed_rpm : float
        Speed of the crossing (linear interpolation between samples), rpm.
    frequency_hz : float
        Frequency there, ``order * speed_rpm / 60``, Hz.
    """

    mode: int
    order: float
    speed_rpm: float
    frequency_hz: float


@dataclass
class Campbell:
    """Natural frequencies vs mean speed.

    Attributes
    ----------
    speeds_rpm : ndarray, shape (s,)
        Mean speeds, rpm.
    frequencies_hz : ndarray, shape (s, n_dof)
        All undamped natural frequencies per speed, ascending (column 0: the rigid-body
        mode, 0), Hz.
    coupled_hz : ndarray, shape (s, n_rotor + n_groups)
        The branches that involve the rotor, ascending (column 0: rigid-body mode), Hz: those
        of the system with each group of ``count`` identical pendula lumped into one of
        ``count`` times the mass (the groups' symmetric motion).
    pendulum_hz : ndarray, shape (s, sum(count - 1))
        The decoupled branches: each group's ``count - 1`` antisymmetric modes at exactly
        ``n_i Omega`` (the rotor does not move, so the engine torque cannot excite them), Hz.
    orders : tuple of float
        Excitation orders drawn as lines ``order * speed_rpm / 60`` Hz.
    rotor, pendula :
        The inputs (kept to refine veering speeds); ``rotor`` a :class:`LinearRotor` or a
        :class:`LinearChain` (every chain mode is a branch).
    """

    speeds_rpm: np.ndarray
    frequencies_hz: np.ndarray
    coupled_hz: np.ndarray
    pendulum_hz: np.ndarray
    orders: tuple[float, ...]
    rotor: "LinearRotor | LinearChain"
    pendula: list[LinearPendulum]

    def order_line_hz(self, order: float) -> np.ndarray:
        """Excitation frequency of ``order`` at each speed, Hz."""
        return order * self.speeds_rpm / 60.0

    def _freqs_at(self, speed_rpm: float) -> np.ndarray:
        """Coupled branches (Hz) at one speed (rpm)."""
        return _eigvals_hz(*_mk(self.rotor, _lumped(self.pendula), speed_rpm * RPM))

    def veering(self, rel_tol: float = 1e-6) -> list[Veering]:
        """Local minima (inside the sweep) of the gap between adjacent sorted coupled branches
        (``coupled_hz``; the decoupled antisymmetric pendulum branches cross them freely).

        Parameters
        ----------
        rel_tol : float
            Minima whose refined gap is below ``rel_tol`` times the local frequency are true
            crossings of uncoupled branches (e.g. the antisymmetric pendulum modes at exactly
            n Omega, or identical repeated branches) and are not reported, -.

        Returns
        -------
        list of Veering
            Sorted by speed.
        """
        f = self.coupled_hz
        sp = self.speeds_rpm
        out: list[Veering] = []
        for j in range(1, f.shape[1] - 1):  # column 0 is the rigid-body mode
            gap = f[:, j + 1] - f[:, j]
            # branches that do not depend on the speed (a chain's shaft modes) have a gap that
            # varies by round-off only: no minimum there
            noise = 1e-9 * float(np.max(np.abs(f[:, j + 1])))
            for i in range(1, len(sp) - 1):
                if not (gap[i] < gap[i - 1] - noise and gap[i] <= gap[i + 1] + noise):
                    continue

                def g(x: float, j: int = j) -> float:
                    fr = self._freqs_at(x)
                    return fr[j + 1] - fr[j]

                res = minimize_scalar(g, bounds=(sp[i - 1], sp[i + 1]), method="bounded",
                                      options={"xatol": 1e-9 * max(abs(sp[i + 1]), 1.0)})
                x, gmin = (float(res.x), float(res.fun)) if res.fun <= gap[i] else (float(sp[i]), float(gap[i]))
                fr = self._freqs_at(x)
                fm = 0.5 * (fr[j] + fr[j + 1])
                if gmin <= rel_tol * max(fm, 1e-300):
                    continue
                out.append(Veering(j, x, gmin, fm))
        return sorted(out, key=lambda v: v.speed_rpm)

    def crossings(self, order: float) -> list[Crossing]:
        """Resonance speeds: where a non-rigid coupled branch (``coupled_hz``) crosses the
        line ``order * speed / 60`` (Hz), linearly interpolated between samples; a branch that
        coincides with the line over several samples is not a crossing. Crossings with the
        decoupled pendulum branches are not resonances and are not reported.

        Parameters
        ----------
        order : float
            Excitation order, -.

        Returns
        -------
        list of Crossing
            Sorted by speed.
        """
        line = self.order_line_hz(order)
        f = self.coupled_hz
        tol = 1e-9 * max(float(np.max(np.abs(f))), float(np.max(np.abs(line))), 1e-300)
        out: list[Crossing] = []
        for j in range(f.shape[1]):
            if np.all(f[:, j] == 0.0):
                continue  # rigid-body mode
            d = f[:, j] - line
            d = np.where(np.abs(d) <= tol, 0.0, d)
            nz = np.flatnonzero(d)
            for a, b in zip(nz[:-1], nz[1:]):
                if np.sign(d[a]) == np.sign(d[b]):
                    continue
                if b == a + 1:
                    x = self.speeds_rpm[a] - d[a] * (self.speeds_rpm[b] - self.speeds_rpm[a]) / (d[b] - d[a])
                elif b == a + 2:
                    x = self.speeds_rpm[a + 1]  # exact hit on a sample
                else:
                    continue  # coincident with the order line over an interval
                out.append(Crossing(j, float(order), float(x), float(order * x / 60.0)))
        return sorted(out, key=lambda c: c.speed_rpm)

    def plot(self, ax: Any = None, *, show_rigid: bool = False, log: bool | None = None) -> Any:
        """Mode lines (solid), order lines (dashed), crossings (circles) and veerings
        (crosses) vs speed; frequencies in Hz, speeds in rpm. ``log`` (default: when the
        modes span more than two decades, as a driveline's 4 Hz DMF mode and 2.6 kHz crank
        modes do) draws the frequency axis logarithmic so every mode shows. Returns the Axes."""
        fmax = float(np.max(self.frequencies_hz)) * 1.1 if self.frequencies_hz.size else 1.0
        positive = self.coupled_hz[self.coupled_hz > 0]
        fmin = float(positive.min()) if positive.size else fmax / 10.0
        if log is None:
            log = fmax / max(fmin, 1e-300) > 100.0
        ax = _axes(ax, (9, 4.5) if log else (7, 4.5))
        first = 0 if show_rigid else 1
        for j in range(first, self.coupled_hz.shape[1]):
            lo, hi = float(self.coupled_hz[:, j].min()), float(self.coupled_hz[:, j].max())
            span = f"{lo:.4g} Hz" if hi - lo <= 1e-6 * max(hi, 1e-300) else f"{lo:.3g}–{hi:.3g} Hz"
            ax.plot(self.speeds_rpm, self.coupled_hz[:, j], lw=1.4, label=f"mode {j} ({span})")
        for j in range(self.pendulum_hz.shape[1]):
            ax.plot(self.speeds_rpm, self.pendulum_hz[:, j], lw=1.0, ls=":", color="C7",
                    label="antisymmetric pendulum modes" if j == 0 else None)
        for o in self.orders:
            ax.plot(self.speeds_rpm, self.order_line_hz(o), ls="--", lw=0.9, color="0.4")
            x_end = min(self.speeds_rpm[-1], 60.0 * fmax / o) if o > 0 else self.speeds_rpm[-1]
            ax.annotate(f"{o:g}Ω", (x_end, o * x_end / 60.0), fontsize=8, color="0.3", ha="right", va="bottom")
            cr = self.crossings(o)
            if cr:
                ax.plot([c.speed_rpm for c in cr], [c.frequency_hz for c in cr], "o", mfc="none",
                        color="k", ms=6)
        for v in self.veering():
            ax.plot([v.speed_rpm], [v.frequency_hz], "x", color="r", ms=8)
        if log:
            ax.set_yscale("log")
            ax.set_ylim(0.5 * fmin, fmax)
        else:
            ax.set_ylim(0, fmax)
        ax.set_xlim(self.speeds_rpm[0], self.speeds_rpm[-1])
        ax.set_xlabel("mean speed [rpm]")
        ax.set_ylabel("natural frequency [Hz]")
        ax.set_title("Campbell diagram (o: resonance, x: veering)", fontsize=10)
        ax.grid(True, alpha=0.3, which="both" if log else "major")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0) if log else None)
        if log:
            ax.figure.tight_layout()
        return ax


def campbell(
    rotor: "LinearRotor | LinearChain",
    pendula: LinearPendulum | Iterable[LinearPendulum] | None,
    speeds_rpm: Sequence[float] | np.ndarray,
    orders: Sequence[float] = (1.0, 2.0, 4.0),
) -> Campbell:
    """Undamped natural frequencies over a speed sweep.

    Parameters
    ----------
    rotor : LinearRotor
    pendula : LinearPendulum, sequence of them, or None
    speeds_rpm : array_like
        Mean speeds, rpm, increasing.
    orders : sequence of float
        Excitation orders for the order lines, -.

    Returns
    -------
    Campbell
    """
    groups = _pendula(pendula)
    sp = np.asarray(speeds_rpm, dtype=float)
    if sp.ndim != 1 or sp.size < 2 or np.any(np.diff(sp) <= 0):
        raise ValueError("speeds_rpm must be a 1-D increasing array with at least 2 speeds")
    f = np.array([_eigvals_hz(*_mk(rotor, groups, s * RPM)) for s in sp])
    lumped = _lumped(groups)
    fc = np.array([_eigvals_hz(*_mk(rotor, lumped, s * RPM)) for s in sp])
    fp = np.array([[p.tuned_order * s / 60.0 for p in groups for _ in range(int(p.count) - 1)]
                   for s in sp]).reshape(len(sp), -1)
    return Campbell(sp, f, fc, fp, tuple(float(o) for o in orders), rotor, groups)


def _lumped(groups: list[LinearPendulum]) -> list[LinearPendulum]:
    """Each group of ``count`` identical pendula as one pendulum of ``count`` times the mass
    and damping: exactly the groups' symmetric (rotor-coupled) motion."""
    return [p.lumped() for p in groups]


def _mk(rotor: LinearRotor, groups: list[LinearPendulum], speed: float) -> tuple[np.ndarray, np.ndarray]:
    s = linear_matrices(rotor, groups, speed)
    return s.M, s.K


# --------------------------------------------------------------------------- forced response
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
        """DOF index from an index, name or alias (see :meth:`LinearSystem.index`)."""
        if isinstance(dof, (int, np.integer)):
            return int(dof)
        alias = {"primary": self.input_index, "input": self.input_index, "secondary": self.carrier_index,
                 "carrier": self.carrier_index, "rotor": self.carrier_index}
        if dof in alias:
            return alias[dof]
        return self.dof_names.index(dof)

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
        """Amplitude (rad) of ``dofs`` vs ``x``: ``"sigma"``, ``"hz"``, ``"omega"``,
        ``"order"`` or ``"auto"`` (sigma if omega0 is finite). Returns the Axes."""
        ax = _axes(ax, (7, 3.8))
        if x == "auto":
            x = "order" if self.orders is not None else ("sigma" if math.isfinite(self.omega0) else "hz")
        xs, xl = {"sigma": (self.sigma, "σ = ω/ω0 [-]"), "hz": (self.frequency_hz, "frequency [Hz]"),
                  "omega": (self.omega, "ω [rad/s]"),
                  "order": (self.orders if self.orders is not None else self.omega / np.asarray(self.speed),
                            "order [-]")}[x]
        seen = set()
        for d in dofs:
            k = self.index(d)
            if k in seen:
                continue
            seen.add(k)
            y = self.amplitude(k)
            (ax.semilogy if logy else ax.plot)(xs, y, label=f"{self.dof_names[k]} ({d})" if isinstance(d, str) else self.dof_names[k])
        ax.set_xlabel(xl)
        ax.set_ylabel(f"amplitude [rad per {self.torque:g} N m]")
        if self.label:
            ax.set_title(self.label, fontsize=10)
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(fontsize=8)
        return ax


def _solve(system: LinearSystem, omega: np.ndarray, torque: float) -> np.ndarray:
    """Complex amplitudes ``(K - w^2 M + i w C)^-1 e T`` per frequency, shape (f, n)."""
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
    X = _solve(system, w, float(torque))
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
    r = forced_response(system, o * float(speed), torque, label=f"orders at {speed / RPM:.0f} rpm")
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
                return float(abs(_solve(sysm, np.array([om]), 1.0)[0, k]))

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
        """|primary| and |secondary| (rad) vs frequency (Hz), log scale; returns the Axes."""
        ax = _axes(ax, (7, 3.8))
        f = self.omega / (2 * math.pi)
        ax.semilogy(f, np.abs(self.primary), label="primary")
        ax.semilogy(f, np.abs(self.secondary), label="secondary")
        for wn in self.natural_frequencies[self.natural_frequencies > 0]:
            ax.axvline(wn / (2 * math.pi), color="0.5", ls=":", lw=0.8)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"amplitude [rad per {self.torque:g} N m]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        return ax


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
    J1, J2, k = _check("J1", J1), _check("J2", J2), _check("k", k)
    c = _check("damping", damping, positive=False)
    ks = _check("secondary_stiffness", secondary_stiffness, positive=False)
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


# --------------------------------------------------------------------------- seed studies
def _sweep_response(
    rotor: LinearRotor,
    pendula: list[LinearPendulum],
    omega: np.ndarray,
    *,
    sweep: str,
    speed: float,
    order: float,
    torque: float,
) -> np.ndarray:
    """Complex amplitudes (f, n_dof) along a sweep: ``"frequency"`` (fixed speed, w varies)
    or ``"speed"`` (w = order * Omega, Omega = w / order varies with w)."""
    if sweep == "frequency":
        return _solve(linear_matrices(rotor, pendula, speed), omega, torque)
    if sweep == "speed":
        return np.array([_solve(linear_matrices(rotor, pendula, w / order), np.array([w]), torque)[0]
                         for w in omega])
    raise ValueError(f"sweep must be 'frequency' or 'speed', got {sweep!r}")


@dataclass
class TuningStudy:
    """Seed paper Fig. 3 style: secondary amplitude vs sigma for several pendulum tunings.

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
        """Secondary amplitude (rad, log) vs sigma per tuning; returns the Axes."""
        ax = _axes(ax, (7, 4))
        ax.semilogy(self.sigma, self.without_cpva, color="0.5", ls="--", label="DMF without CPVA")
        for n, y in zip(self.tuned_orders, self.secondary):
            ax.semilogy(self.sigma, y, label=f"tuned order {n:.3g}")
        ax.set_xlabel("σ = ω/ω0 [-]")
        ax.set_ylabel(f"secondary amplitude [rad], T = {self.torque:g} N m")
        how = f"Ω = {self.speed_rpm:g} rpm" if self.sweep == "frequency" else f"order {self.order:g}, Ω varies"
        ax.set_title(f"Secondary amplitude vs σ ({how})", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        return ax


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
    """Seed paper Fig. 3 style study at the paper's parameters.

    Each variant keeps the pendulum's mass, pivot radius and gyration radius and re-chooses
    its length L for the tuned order (``LinearPendulum.with_order``; point mass: L = R/n^2).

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
        ``"frequency"`` (fixed speed, w = sigma omega0 varies: the anti-resonance sits at
        w = n_tuned Omega) or ``"speed"`` (w = order Omega with Omega = sigma omega0 / order,
        the engine-order reading).

    Returns
    -------
    TuningStudy
    """
    rotor = seed_dmf() if rotor is None else rotor
    if not rotor.is_dmf:
        raise ValueError("tuning_study needs a DMF rotor")
    template = seed_pendulum() if pendulum is None else pendulum
    s = np.linspace(0.02, 2.5, 1000) if sigma is None else np.asarray(sigma, dtype=float)
    w0 = rotor.omega0
    w = s * w0
    speed = speed_rpm * RPM
    variants = [template.with_order(n) for n in tuned_orders]
    kw = dict(sweep=sweep, speed=speed, order=order, torque=torque)
    base = np.abs(_sweep_response(rotor, [], w, **kw)[:, 1])
    curves, anti = [], []
    for p in variants:
        X = _sweep_response(rotor, [p], w, **kw)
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
    """Seed paper Fig. 5 style: output amplitude of four absorber set-ups at equal total inertia.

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
        """Output amplitude (rad, log) vs excitation frequency (Hz); returns the Axes."""
        ax = _axes(ax, (7, 4))
        for name, y in self.amplitudes.items():
            ax.semilogy(self.frequency_hz, np.where(y > 0, y, np.nan), label=name)
        ax.set_xlabel("excitation frequency [Hz]")
        ax.set_ylabel(f"output amplitude [rad], T = {self.torque:g} N m")
        how = f"order {self.order:g}, speed varies" if self.sweep == "speed" else f"Ω = {self.speed_rpm:g} rpm"
        ax.set_title(f"Equal total inertia {self.total_inertia:g} kg m² ({how})", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        return ax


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
        ``"speed"``: engine-order excitation, w = order Omega with the speed varying (the
        pendulum stiffness follows Omega^2); ``"frequency"``: fixed speed, w varies.

    Returns
    -------
    ConfigurationComparison
    """
    rotor = seed_dmf() if rotor is None else rotor
    if not rotor.is_dmf:
        raise ValueError("configuration_comparison needs the DMF rotor")
    pend = seed_pendulum(1.05 * order) if pendulum is None else pendulum
    J1, J2, k = rotor.primary_inertia, rotor.secondary_inertia, rotor.stiffness
    J, Ja = J1 + J2, pend.locked_inertia
    if Ja >= J2:
        raise ValueError(f"pendulum locked inertia {Ja} kg m^2 must be below the secondary's {J2} kg m^2")
    w = (np.linspace(1.0, 2.5 * rotor.omega0, 800) if frequencies_rad_s is None
         else np.asarray(frequencies_rad_s, dtype=float))
    wa = pend.tuned_order * speed_rpm * RPM
    configs: dict[str, tuple[LinearRotor, list[LinearPendulum], str]] = {
        "torsional absorber": (LinearRotor.dmf(J - Ja, Ja, Ja * wa**2), [], "primary"),
        "DMF": (rotor, [], "secondary"),
        "CPVA": (LinearRotor.rigid(J - Ja, rotor.primary_damping + rotor.secondary_damping), [pend], "rotor"),
        "DMF + CPVA": (LinearRotor.dmf(J1, J2 - Ja, k, rotor.damping, rotor.primary_damping,
                                       rotor.secondary_damping), [pend], "secondary"),
    }
    amps = {}
    for name, (rt, pl, out) in configs.items():
        X = _sweep_response(rt, pl, w, sweep=sweep, speed=speed_rpm * RPM, order=order, torque=torque)
        col = 0 if (out == "primary" or not rt.is_dmf) else 1
        amps[name] = np.abs(X[:, col])
    return ConfigurationComparison(w, amps, configs, J, Ja, wa, sweep, float(speed_rpm), float(order), float(torque))


# --------------------------------------------------------------------------- helpers
def _axes(ax: Any, figsize: tuple[float, float] = (7, 4)) -> Any:
    """The given Axes, or a new figure's."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=figsize)
    return ax
