r"""Linear model of a rotor (rigid, dual-mass flywheel or a torsional chain of inertias)
carrying pendula: the parameters and the matrices M, C, K about steady rotation.

The building blocks the rotors and absorber groups return from ``linear_model()``; the analyses
of these matrices (modes, Campbell diagram, forced response, comparisons) are in
:mod:`cpva_mbs.analysis.linear`.

Pure numpy (no scipy, no Exudyn, nothing above :mod:`cpva_mbs.model`). SI units throughout:
kg m^2, kg, m, N m/rad, N m s/rad, rad, rad/s; names ending in ``_hz`` are in Hz, ``_rpm`` in
rev/min.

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

Linearisation (re-derived from docs/theory.md §2's kinetic energy plus the pendulum's own inertia)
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
docs/theory.md §6's M and K.

Notes on the derivation:

* The bearing torque ``-c_i phi_i'`` acts between pendulum and carrier; its virtual work is
  ``-c_i phi_i' delta phi_i`` because ``phi_i`` is already the relative angle, so it has no
  generalised force on ``h2``. The seed paper's ``Q_beta = c_p phi' cos(phi) - c_b beta'``
  (and the ``- c_p phi'`` in its eq. 5) double-counts the reaction and would make C
  non-symmetric; it is not used.
* Damping to ground ``c_a (Omega + h1')`` has a constant part ``c_a Omega`` that the mean
  torque ``T0`` balances; only ``c_a h1'`` remains in the oscillation equations.
* Tuned order on a non-moving carrier: ``n_i^2 = K_ii / (M_ii Omega^2) = R_i L_i /
  (L_i^2 + rho_i^2)`` (``sqrt(R/L)`` for a point mass, docs/theory.md §2).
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
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "LinearPendulum",
    "LinearBody",
    "LinearRotor",
    "LinearChain",
    "LinearSystem",
    "as_pendulum_list",
    "check_parameter",
    "dof_index",
    "linear_matrices",
]

def check_parameter(name: str, value: float, *, positive: bool = True) -> float:
    """Validate a finite (> 0, or >= 0 with ``positive=False``) float parameter.

    Parameters
    ----------
    name : str
        Name for the message (e.g. ``"LinearPendulum.mass"``).
    value : float
        The value, in its own unit.
    positive : bool
        True: must be > 0; False: must be >= 0.

    Returns
    -------
    float
        ``value`` as a float.
    """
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
            check_parameter(f"LinearPendulum.{name}", getattr(self, name))
        check_parameter("LinearPendulum.radius_of_gyration", self.radius_of_gyration, positive=False)
        check_parameter("LinearPendulum.damping", self.damping, positive=False)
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
        n2 = check_parameter("order", order) ** 2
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
            check_parameter(f"LinearBody.{name}", getattr(self, name))
        check_parameter("LinearBody.damping", self.damping, positive=False)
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
            check_parameter("LinearRotor.inertia", self.inertia)
        elif all(v is not None for v in dmf_fields):
            for name in ("primary_inertia", "secondary_inertia", "stiffness"):
                check_parameter(f"LinearRotor.{name}", getattr(self, name))
        else:
            raise ValueError("LinearRotor: give inertia (rigid) or primary_inertia, secondary_inertia and stiffness (DMF)")
        for name in ("damping_to_ground", "damping", "primary_damping", "secondary_damping"):
            check_parameter(f"LinearRotor.{name}", getattr(self, name), positive=False)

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
    :meth:`cpva_mbs.components.rotors.driveline.DrivelineRotor.linear_model`).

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


def as_pendulum_list(
    pendula: LinearPendulum | LinearBody | Iterable[LinearPendulum | LinearBody] | None,
) -> list[LinearPendulum | LinearBody]:
    """The ``pendula`` argument of :func:`linear_matrices` (one group, several or None) as a list."""
    if pendula is None:
        return []
    if isinstance(pendula, (LinearPendulum, LinearBody)):
        return [pendula]
    out = list(pendula)
    for p in out:
        if not isinstance(p, (LinearPendulum, LinearBody)):
            raise TypeError(f"pendula must be LinearPendulum or LinearBody instances, got {type(p).__name__}")
    return out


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
        """DOF index from an index, a DOF name or an alias (:func:`dof_index`)."""
        return dof_index(dof, self.dof_names, self.input_index, self.carrier_index)


def dof_index(dof: int | str, dof_names, input_index: int, carrier_index: int) -> int:
    """DOF index from an index, a DOF name or an alias: ``"primary"``/``"input"`` (the DOF the
    torque acts on), ``"secondary"``/``"carrier"``/``"rotor"`` (the one the pendula hang on).
    Raises KeyError for an unknown name."""
    if isinstance(dof, (int, np.integer)):
        return int(dof)
    alias = {"primary": input_index, "input": input_index, "secondary": carrier_index,
             "carrier": carrier_index, "rotor": carrier_index}
    if dof in alias:
        return alias[dof]
    if dof in dof_names:
        return list(dof_names).index(dof)
    raise KeyError(f"unknown DOF {dof!r}; have {list(dof_names)}")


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
    groups = as_pendulum_list(pendula)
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
    for g, p in enumerate(groups):  # groups counted from 0, as in the model file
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
