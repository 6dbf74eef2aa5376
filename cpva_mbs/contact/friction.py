r"""Stick-slip friction of the roller-slot contact (paper eqs 2-5, after Pennestrì et al. 2015).

The paper's Table 1 is garbled in the source text; this module implements the following
reading of it, chosen so that it is continuous, bounded and holds a stuck contact.

Notation
--------
``v`` slip velocity (m/s), ``Δ`` creep = tangential stiction deformation (m), ``F_n >= 0``
normal force (N), ``μs, μd`` static and dynamic coefficients, ``v_t`` transition velocity (m/s),
``Δmax`` maximum stiction deformation (m), ``step`` the cubic step of paper eq. 5
(:func:`cpva_mbs.xmath.cubic_step`) and the regularised sign

.. math::  S(x) = \mathrm{step}(x, -1, -1, 1, 1) = x\,(3 - x^2)/2 \ (|x|\le 1), \quad
           S(x) = \mathrm{sgn}(x) \ (|x| \ge 1),

odd, C1, ``S'(0) = 3/2``.

Friction force (kernel :func:`friction_force`)
----------------------------------------------
.. math::

    s_v &= S(v/v_t), \qquad \beta = |s_v| = \mathrm{step}(|v|, -v_t, -1, v_t, 1)
          \quad\text{(Table 1, row β)}, \qquad s_Δ = S(Δ/Δ_{max}),\\
    F_{sliding} &= -μ_d F_n s_v, \qquad F_{stiction} = -(1-β)\,μ_s F_n s_Δ,\\
    F_t &= F_{stiction} + F_{sliding} = -F_n\,[\,β\,μ_d\,\mathrm{sgn}(v) + (1-β)\,μ_s\,s_Δ\,].

The last form (``s_v = β sgn(v)`` because ``S`` is odd) shows the force is a convex blend, with
weight ``β``, of the sliding law ``-μd F_n sgn(v)`` and the stiction law ``-μs F_n s_Δ``, hence

* ``|v| >= v_t``: ``β = 1`` and ``F_t = -μd F_n sgn(v)`` exactly, whatever ``Δ``;
* ``v = 0``: ``F_t = -μs F_n S(Δ/Δmax)``, a saturating spring of initial stiffness
  ``1.5 μs F_n/Δmax`` that reaches its capacity ``μs F_n`` at ``|Δ| = Δmax``;
* ``|F_t| <= F_n (β μd + (1-β) μs) <= max(μs, μd) F_n`` everywhere;
* continuous in ``v`` and ``Δ`` (C1 except a corner of ``β`` at ``v = 0``, slope ``1.5/v_t``).

Near ``v = 0`` the sliding term acts as a viscous damper ``c = 1.5 μd F_n / v_t``: it damps
the stick oscillation (good) and makes the equations stiff -- an explicit integrator needs
``h < 2 m_eff / c`` for the slip coordinate's effective mass (see
:meth:`FrictionParameters.slip_damping`).

Creep evolution (kernel :func:`creep_rate`)
-------------------------------------------
.. math::

    r = \mathrm{sgn}(v)\,Δ/Δ_{max}, \qquad
    h(r) = \mathrm{step}(r, r_0, 0, 1, 1) + \max(r - 1, 0), \qquad
    \dot Δ = v\,(1 - h(r)),

with ``r0 = saturation_onset`` (default 0.8). ``r`` is the creep measured in the direction of
slip (> 0: slip loads the creep further, < 0: slip unloads it).

* Stick / elastic range: while ``|Δ| <= r0 Δmax``, or whenever slip unloads the creep,
  ``dΔ/dt = v`` exactly -- the creep is the tangential displacement since the contact last
  saturated, i.e. an elastic spring with no drift. Loads up to ``μs F_n S(r0)`` (0.944 μs F_n
  for r0 = 0.8) are held with slip displacement = creep; loads up to ``μs F_n`` are held with
  ``|Δ| < Δmax`` (between ``r0 Δmax`` and ``Δmax`` the creep lags the displacement: micro-slip).
* Saturation: ``h = 1`` at ``|Δ| = Δmax`` stops the growth, so ``|Δ(0)| <= Δmax`` implies
  ``|Δ(t)| <= Δmax`` for all t. The ``max(r-1, 0)`` term pulls a numerically overshot creep
  back (no effect on exact solutions).
* Sliding: ``Δ -> Δmax sgn(v)`` (algebraically, ``1 - r ≈ (1-r0)^2 Δmax / (3 x)`` after a slip
  ``x``). It does **not** relax to zero: when a slide ends the stored creep makes the friction
  rise smoothly from ``μd F_n`` to ``μs F_n`` as ``|v|`` falls below ``v_t``, and the contact
  holds at once -- a relaxation ``-β Δ/τ`` would instead end each slide with no stiction force
  and a spurious re-creep of up to ``Δmax``, and would need an extra time constant ``τ``.
* Reversal: when ``v`` changes sign, ``r`` changes sign, ``h = 0`` and the creep unloads
  one-to-one with the back-slip (the stiction force retraces its loading curve), crosses zero
  after a back-slip of ``Δmax`` and saturates on the other side after ``≈ 2 Δmax``. The force
  at ``v = 0`` is still ``≈ -μs F_n sgn(v_before)`` and swings to ``-μd F_n sgn(v_after)`` as
  ``|v|`` passes ``v_t``: continuous in time, a friction lag of order ``Δmax`` (the presliding
  hysteresis of Dahl/LuGre models) when the reversal is slow.

``Δ`` has no dynamics of its own (``dΔ/dt`` is bounded by ``|v|``), so the creep ODE is not stiff.
Its state belongs to the simulator (one ODE1 coordinate per contact, ``Δ(0) = 0``).

Units: SI (m, m/s, N). All kernels run on any :mod:`cpva_mbs.xmath` backend.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cpva_mbs.xmath import cubic_step

__all__ = [
    "FrictionParameters",
    "friction_force",
    "creep_rate",
    "coulomb_force",
    "regularized_sign",
]


@dataclass(frozen=True)
class FrictionParameters:
    """Stick-slip friction parameters (SI), see the module docstring for the law.

    Parameters
    ----------
    static : float
        ``μs``, static (stiction) coefficient, dimensionless, >= 0.
    dynamic : float
        ``μd``, dynamic (sliding) coefficient, dimensionless, >= 0.
    transition_velocity : float
        ``v_t``, m/s, > 0: slip speed above which the contact slides fully.
    max_stiction_deformation : float
        ``Δmax``, m, > 0: creep at which the stiction force reaches ``μs F_n``.
    saturation_onset : float
        ``r0`` in [0, 1): fraction of ``Δmax`` beyond which the creep starts to saturate
        (below it the creep follows the slip exactly). Not a paper parameter; default 0.8.

    Notes
    -----
    Aliases ``mu_s``, ``mu_d``, ``v_t``, ``delta_max`` are read-only properties.
    """

    static: float
    dynamic: float
    transition_velocity: float
    max_stiction_deformation: float
    saturation_onset: float = 0.8

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> "FrictionParameters":
        """Check ranges; return ``self``.

        Raises
        ------
        ValueError
            If a value is not finite or out of range.
        """
        for name in ("static", "dynamic", "transition_velocity", "max_stiction_deformation",
                     "saturation_onset"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"FrictionParameters.{name} must be a finite number, got {value!r}")
        if self.static < 0.0 or self.dynamic < 0.0:
            raise ValueError(
                f"friction coefficients must be >= 0, got μs={self.static}, μd={self.dynamic}"
            )
        if self.transition_velocity <= 0.0:
            raise ValueError(
                f"FrictionParameters.transition_velocity must be > 0 m/s, got {self.transition_velocity}"
            )
        if self.max_stiction_deformation <= 0.0:
            raise ValueError(
                "FrictionParameters.max_stiction_deformation must be > 0 m, "
                f"got {self.max_stiction_deformation}"
            )
        if not 0.0 <= self.saturation_onset < 1.0:
            raise ValueError(
                f"FrictionParameters.saturation_onset must be in [0, 1), got {self.saturation_onset}"
            )
        return self

    @classmethod
    def paper(cls) -> "FrictionParameters":
        """Paper Table 3 in SI: μs = 0.3, μd = 0.2, v_t = 10 mm/s = 0.01 m/s,
        Δmax = 0.1 mm = 1e-4 m."""
        return cls(static=0.3, dynamic=0.2, transition_velocity=0.01, max_stiction_deformation=1e-4)

    # Short aliases (read-only) for formula-like code.
    @property
    def mu_s(self) -> float:
        return self.static

    @property
    def mu_d(self) -> float:
        return self.dynamic

    @property
    def v_t(self) -> float:
        return self.transition_velocity

    @property
    def delta_max(self) -> float:
        return self.max_stiction_deformation

    @property
    def mu_max(self) -> float:
        """``max(μs, μd)``: bound of ``|F_t| / F_n``."""
        return max(self.static, self.dynamic)

    def stick_stiffness(self, normal_force: float) -> float:
        """Tangential stiffness of the stuck contact at zero creep, N/m: ``1.5 μs F_n / Δmax``.

        Parameters
        ----------
        normal_force : float
            N.
        """
        return 1.5 * self.static * normal_force / self.max_stiction_deformation

    def slip_damping(self, normal_force: float) -> float:
        """Equivalent viscous damping of the regularised sliding term at ``v = 0``, N s/m:
        ``1.5 μd F_n / v_t`` (bounds the step of explicit integrators).

        Parameters
        ----------
        normal_force : float
            N.
        """
        return 1.5 * self.dynamic * normal_force / self.transition_velocity


def regularized_sign(xm, x, width: float):
    """``step(x, -width, -1, width, 1)``: C1 sign, exact for ``|x| >= width`` (units of ``x``).

    Parameters
    ----------
    xm : namespace
        Math backend.
    x : float or expression
    width : float
        > 0, same unit as ``x``.
    """
    return cubic_step(xm, x, -width, -1.0, width, 1.0)


def friction_force(xm, v, creep, F_n, p: FrictionParameters):
    """Tangential stick-slip force, N (kernel).

    Parameters
    ----------
    xm : namespace
        Math backend.
    v : float or expression
        Slip velocity, m/s (velocity of this body's contact point relative to the other's).
    creep : float or expression
        Creep ``Δ``, m (state integrated with :func:`creep_rate`).
    F_n : float or expression
        Normal force, N; negative values are treated as 0.
    p : FrictionParameters

    Returns
    -------
    float or expression
        ``F_t = -F_n [β μd sgn(v) + (1-β) μs S(Δ/Δmax)]`` with ``β = |S(v/v_t)|``; acts on the
        body whose slip is ``v`` (opposes ``v`` and ``Δ``), N. ``|F_t| <= max(μs, μd) F_n``.
    """
    fn = xm.maximum(F_n, xm.real(0.0))
    s_v = regularized_sign(xm, v, p.transition_velocity)
    beta = xm.abs(s_v)  # = step(|v|, -v_t, -1, v_t, 1): 0 at rest, 1 from v_t on
    s_creep = regularized_sign(xm, creep, p.max_stiction_deformation)
    sliding = -p.dynamic * fn * s_v
    stiction = -(1.0 - beta) * p.static * fn * s_creep
    return stiction + sliding


def creep_rate(xm, v, creep, p: FrictionParameters):
    """Right-hand side ``dΔ/dt`` of the creep ODE, m/s (kernel).

    Parameters
    ----------
    xm : namespace
        Math backend.
    v : float or expression
        Slip velocity, m/s.
    creep : float or expression
        Current creep ``Δ``, m.
    p : FrictionParameters

    Returns
    -------
    float or expression
        ``v (1 - h(r))``, ``r = sgn(v) Δ/Δmax``, ``h = step(r, r0, 0, 1, 1) + max(r-1, 0)``;
        ``= v`` while the creep is elastic or unloading, ``0`` at saturation, m/s.
    """
    r = xm.sign(v) * creep / p.max_stiction_deformation
    saturation = cubic_step(xm, r, p.saturation_onset, 0.0, 1.0, 1.0)
    overshoot = xm.maximum(r - 1.0, xm.real(0.0))
    return v * (1.0 - saturation - overshoot)


def coulomb_force(xm, v, F_n, mu: float, v_t: float):
    """Regularised Coulomb friction, N (kernel): ``-mu F_n step(v, -v_t, -1, v_t, 1)``.

    Parameters
    ----------
    xm : namespace
        Math backend.
    v : float or expression
        Slip velocity, m/s.
    F_n : float or expression
        Normal force, N (negative treated as 0).
    mu : float
        Friction coefficient, dimensionless.
    v_t : float
        Regularisation half-width, m/s (> 0); exact Coulomb for ``|v| >= v_t``.
    """
    fn = xm.maximum(F_n, xm.real(0.0))
    return -mu * fn * regularized_sign(xm, v, v_t)
