r"""Stick-slip friction of the roller-slot contact (paper eqs 2-5, after Pennestrì et al. 2015).

The paper's Table 1 is garbled in the source text. This module implements the following law,
which keeps its structure (``F = F_stiction + F_sliding``, a velocity weight ``β``, a creep
``Δ`` bounded by ``Δmax``, cubic steps of eq. 5) and is continuous, bounded and able to stick.

Notation
--------
``v`` slip velocity (m/s), ``Δ`` creep = tangential stiction deformation (m), ``F_n >= 0``
normal force (N), ``μs, μd`` static and dynamic coefficients, ``v_t`` transition velocity (m/s),
``Δmax`` maximum stiction deformation (m), ``τ`` stiction damping time (s, default
``Δmax/v_t``), ``step`` the cubic step of paper eq. 5 (:func:`cpva_mbs.core.xmath.cubic_step`) and
the regularised sign

.. math::  S(x) = \mathrm{step}(x, -1, -1, 1, 1) = x\,(3 - x^2)/2 \ (|x|\le 1), \quad
           S(x) = \mathrm{sgn}(x) \ (|x| \ge 1)

(odd, C1, ``S'(0) = 3/2``, ``S' = 0`` at ``|x| = 1``).

Friction force (kernel :func:`friction_force`)
----------------------------------------------
.. math::

    β &= \mathrm{step}(|v|, 0, 0, v_t, 1), \qquad ξ = Δ/Δ_{max} + τ\,v/Δ_{max},\\
    F_{sliding} &= -μ_d F_n\,β\,\mathrm{sgn}(v), \qquad
    F_{stiction} = -(1-β)\,μ_s F_n\,S(ξ),\\
    F_t &= F_{stiction} + F_{sliding} = -F_n\,[\,β\,μ_d\,\mathrm{sgn}(v) + (1-β)\,μ_s\,S(ξ)\,].

``F_t`` is a convex blend, with weight ``β``, of the sliding law ``-μd F_n sgn(v)`` and a
saturating Kelvin-Voigt stiction element ``-μs F_n S(ξ)``, hence

* ``|v| >= v_t``: ``β = 1`` and ``F_t = -μd F_n sgn(v)`` exactly, whatever ``Δ``;
* ``v = 0``: ``F_t = -μs F_n S(Δ/Δmax)``, a spring of initial stiffness ``1.5 μs F_n/Δmax``
  that reaches its capacity ``μs F_n`` at ``|Δ| = Δmax``;
* ``|F_t| <= F_n (β μd + (1-β) μs) <= max(μs, μd) F_n`` everywhere;
* C1 in ``v`` and ``Δ`` (``β sgn(v)`` is C1 because ``β ~ 3 (v/v_t)^2``).

Two deliberate departures from a literal reading of Table 1, both needed for sticking:

1. Table 1 writes ``β = step(|v|, -v_t, -1, v_t, 1)``, which has a corner at ``v = 0`` with
   slope ``1.5/v_t``. With it the force at fixed creep *falls* with slip speed as soon as
   ``μs S(Δ/Δmax) > μd``, so a contact cannot build the creep for a load above ``μd F_n``
   without help from inertia (checked: a 10 g body on 10 N under a 0.1 s ramp to 0.8 μs F_n
   slides away). ``β = step(|v|, 0, 0, v_t, 1)`` starts flat. Its sliding part
   ``μd β sgn(v)`` is also a cubic-step regularisation of ``μd sgn(v)`` over ``|v| < v_t``.
2. The velocity term ``τ v`` inside ``S`` damps the stuck contact (damping
   ``1.5 μs F_n τ/Δmax`` at zero creep, ``= 1.5 μs F_n/v_t`` with the default ``τ``) and lets
   a small forward slip carry the load while the creep builds. Because it sits *inside* the
   saturation, it never raises the force above ``μs F_n``. ``τ = 0`` gives the undamped
   spring.

Sticking is therefore robust for slowly applied loads (relative to ``Δmax/v_t`` = 10 ms with
the paper's values) up to ``μs F_n``. A load step above about ``0.7 μs F_n`` on a light body
(``m v_t^2 << P Δmax``) breaks the contact loose, because at zero creep the stiction has
to build before ``|v|`` reaches ``v_t``. This is a limit of any regularised law with a
velocity window, not of the implementation.

Near ``v = 0`` the friction slope is of order ``μ F_n / v_t``, which makes the equations stiff.
An explicit integrator needs ``h < 2 m_eff / c`` (see :meth:`FrictionParameters.slip_damping`).

Creep evolution (kernel :func:`creep_rate`)
-------------------------------------------
.. math::

    r = \mathrm{sgn}(v)\,Δ/Δ_{max}, \qquad
    h(r) = \mathrm{step}(r, r_0, 0, 1, 1) + \max(r - 1, 0), \qquad
    \dot Δ = v\,(1 - h(r)),

with ``r0 = saturation_onset`` (default 0.9). ``r`` is the creep measured in the direction of
slip (> 0: slip loads the creep further, < 0: slip unloads it).

* Stick / elastic range: while ``|Δ| <= r0 Δmax``, or whenever slip unloads the creep,
  ``dΔ/dt = v`` exactly. The creep is the tangential displacement since the contact last
  saturated, i.e. an elastic spring with no drift. Loads up to ``μs F_n S(r0)`` (0.986 μs F_n
  for r0 = 0.9) are held with slip displacement = creep. Loads up to ``μs F_n`` are held with
  ``|Δ| < Δmax``; between ``r0 Δmax`` and ``Δmax`` the creep lags the displacement
  (micro-slip).
* Saturation: ``h = 1`` at ``|Δ| = Δmax`` stops the growth, so ``|Δ(0)| <= Δmax`` implies
  ``|Δ(t)| <= Δmax`` for all t. The ``max(r-1, 0)`` term pulls a numerically overshot creep
  back (no effect on exact solutions).
* Sliding: ``Δ -> Δmax sgn(v)`` (algebraically, ``1 - r ≈ (1-r0)^2 Δmax / (3 x)`` after a slip
  ``x``). It does **not** relax to zero. When a slide ends, the stored creep makes the friction
  rise smoothly from ``μd F_n`` to ``μs F_n`` as ``|v|`` falls below ``v_t``, and the contact
  holds at once. A relaxation ``-β Δ/τ`` would instead end each slide with no stiction force
  and a spurious re-creep of up to ``Δmax``.
* Reversal: when ``v`` changes sign, ``r`` changes sign and ``h = 0``. The creep then unloads
  one-to-one with the back-slip (the stiction force retraces its loading curve), crosses zero
  after a back-slip of ``Δmax`` and saturates on the other side after ``≈ 2 Δmax``. At
  ``v = 0`` the force is still ``≈ -μs F_n sgn(v_before)``, and it swings to
  ``-μd F_n sgn(v_after)`` as ``|v|`` passes ``v_t``. This is continuous in time, with a
  friction lag of order ``Δmax`` (the presliding hysteresis of Dahl/LuGre models) when the
  reversal is slow.

``Δ`` has no dynamics of its own (``|dΔ/dt| <= |v|``), so the creep ODE adds no stiffness.
Its state belongs to the simulator: one first-order coordinate per contact, ``Δ(0) = 0``.

Units: SI (m, m/s, s, N). All kernels run on any :mod:`cpva_mbs.core.xmath` backend.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cpva_mbs.core.xmath import cubic_step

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
        (below it the creep follows the slip exactly). Not a paper parameter; default 0.9.
    stiction_damping_time : float or None
        ``τ``, s, >= 0: weight of the slip velocity in the stiction argument
        ``ξ = (Δ + τ v)/Δmax``. Not a paper parameter; ``None`` (default) means ``Δmax/v_t``.

    """

    static: float
    dynamic: float
    transition_velocity: float
    max_stiction_deformation: float
    saturation_onset: float = 0.9
    stiction_damping_time: float | None = None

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
        tau = self.stiction_damping_time
        if tau is not None and (
            not isinstance(tau, (int, float)) or not math.isfinite(tau) or tau < 0.0
        ):
            raise ValueError(
                f"FrictionParameters.stiction_damping_time must be None or >= 0 s, got {tau!r}"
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

    @property
    def stiction_time(self) -> float:
        """Effective ``τ``, s: ``stiction_damping_time`` or, if ``None``, ``Δmax / v_t``."""
        if self.stiction_damping_time is None:
            return self.max_stiction_deformation / self.transition_velocity
        return float(self.stiction_damping_time)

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
        """Viscous damping of the stuck contact at zero creep, N s/m: ``1.5 μs F_n τ/Δmax``
        (``= 1.5 μs F_n / v_t`` with the default ``τ``; bounds explicit integrator steps).

        Parameters
        ----------
        normal_force : float
            N.
        """
        return 1.5 * self.static * normal_force * self.stiction_time / self.max_stiction_deformation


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
        ``F_t = -F_n [β μd sgn(v) + (1-β) μs S((Δ + τ v)/Δmax)]``, ``β = step(|v|, 0, 0, v_t,
        1)``; acts on the body whose slip is ``v`` (opposes ``v`` and ``Δ``), N.
        ``|F_t| <= max(μs, μd) F_n``.
    """
    fn = xm.maximum(F_n, xm.real(0.0))
    # Flat at v = 0 (not Table 1's |v| corner): the force must not fall with slip speed in stick.
    beta = cubic_step(xm, xm.abs(v), 0.0, 0.0, p.transition_velocity, 1.0)
    xi = (creep + p.stiction_time * v) / p.max_stiction_deformation
    sliding = p.dynamic * beta * xm.sign(v)  # continuous: beta = 0 where sign jumps
    stiction = (1.0 - beta) * p.static * regularized_sign(xm, xi, 1.0)
    # F_n factored out: a recorded expression evaluates every use of a subexpression again
    # (Exudyn has no sharing), and the normal force is the costly one.
    return -fn * (stiction + sliding)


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
