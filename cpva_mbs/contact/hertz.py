r"""Hertz line contact of a roller in a cylindrical groove, and its power-law fit.

Formulas (Young & Budynas, *Roark's Formulas for Stress and Strain*, 7th ed., Table 14.1,
case 2: cylinders with parallel axes; paper eqs 6-7), both bodies of the same material
(``E``, ``ν``), roller diameter ``D2`` in a groove of diameter ``D1 > D2``, contact length ``L``,
load ``F`` (so ``p = F/L`` per unit length):

.. math::

    K_D &= \frac{D_1 D_2}{D_1 - D_2}, \qquad C_E = \frac{2(1-ν^2)}{E},\\
    b &= 1.60\sqrt{p\,K_D\,C_E} = \sqrt{\frac{16 F}{π L}\,\frac{1-ν^2}{E}\,K_D}
        \quad\text{(full width of the contact band)},\\
    δ(F) &= \frac{2F(1-ν^2)}{π E L}\left(\frac{2}{3} + \ln\frac{2D_1}{b}
           + \ln\frac{2D_2}{b}\right) \quad\text{(approach, paper eq. 6)}.

``b`` agrees with the classical half-width ``a = sqrt(4 p R* / (π E*))`` (Johnson,
*Contact Mechanics* §4.2; ``1/R* = 1/R2 - 1/R1``, ``1/E* = C_E``) as ``b = 2a``. The paper's
eq. 7 prints ``8F/(πL)`` instead of ``16F/(πL)``, i.e. a width smaller by ``√2`` -- what Roark's
``1.60 sqrt(p K_D C_E)`` gives if ``C_E`` is taken as ``(1-ν^2)/E`` for one body only. We use the
consistent Roark/Johnson width by default (``convention="roark"``); ``convention="paper"``
reproduces eq. 7 literally. ``b`` enters only through logarithms: the two conventions differ by
``ln 2`` in the bracket, about 5-8 % in the approach.

Caveats: the approach of a line contact is defined only relative to reference points (2D
elasticity has no absolute indentation); Roark's formula measures it between the cylinders'
axes for two solid cylinders, and applying it to a groove in a large body (the rotor slot) is
the paper's engineering approximation. Hertz needs ``b << D2`` and ``b << D1 - D2``.

Power-law fit (:func:`fit_power_law`, :func:`fit_hertz_contact`): ``F = k δ^m1`` fitted by
linear least squares of ``ln F`` on ``ln δ`` over log-spaced loads in
``[span[0], span[1]] * load``; the paper fits at twice the static load, so
:func:`fit_hertz_contact` uses ``load = 2 * static_load`` and the default span ``(0.1, 1.0)``,
i.e. loads from ``0.2`` to ``2`` times the static load. The fit reports its maximum relative force
error on the fit grid. The local exponent ``d ln F / d ln δ = λ/(λ - 1)`` (``λ`` the bracket of
eq. 6) drifts slowly with load, so the fit holds only over the range it was made for.

With ``exponent`` given, the fit keeps ``m1`` fixed and only ``ln k`` is fitted (the mean of
``ln F_i - m1 ln δ_i``): the best power law of that exponent, in the same least-squares sense.

Sizing (:func:`contact_length_for_stiffness`): the inverse problem, the contact length ``L`` for
which the fit gives a prescribed law ``F = k_t δ^m_t`` (e.g. the paper's ``k_t = 2.4e5
N/mm^1.08``). ``L`` enters ``δ`` as ``(1/L) λ`` with ``dλ/d ln L = +1``, so the fitted stiffness
grows almost in proportion to ``L`` (``d ln k / d ln L = m1 (1 - <1/λ>)``, about 1.0 here).

Units: SI throughout (N, m, Pa). Defaults: steel, ``E = 210 GPa``, ``ν = 0.3``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from cpva_mbs.contact.normal import MM_PER_M, ContactParameters

__all__ = [
    "STEEL_E",
    "STEEL_NU",
    "HertzFit",
    "line_contact_width",
    "line_contact_approach",
    "local_exponent",
    "fit_power_law",
    "fit_hertz_contact",
    "contact_length_for_stiffness",
]

STEEL_E = 210e9
"""Young's modulus of steel, Pa."""
STEEL_NU = 0.3
"""Poisson's ratio of steel."""

WidthConvention = Literal["roark", "paper"]
_WIDTH_FACTOR = {"roark": 16.0, "paper": 8.0}


def _check_geometry(D1: float, D2: float, L: float, E: float, nu: float) -> None:
    if not (D2 > 0.0 and D1 > D2):
        raise ValueError(f"need groove diameter D1 > roller diameter D2 > 0 m, got D1={D1}, D2={D2}")
    if not L > 0.0:
        raise ValueError(f"contact length L must be > 0 m, got {L}")
    if not E > 0.0:
        raise ValueError(f"Young's modulus E must be > 0 Pa, got {E}")
    if not 0.0 <= nu < 0.5:
        raise ValueError(f"Poisson's ratio must be in [0, 0.5), got {nu}")


def line_contact_width(
    F,
    D1: float,
    D2: float,
    L: float,
    E: float = STEEL_E,
    nu: float = STEEL_NU,
    convention: WidthConvention = "roark",
):
    """Full width ``b`` of the contact band, m (module docstring, eq. 7).

    Parameters
    ----------
    F : float or array
        Load, N (>= 0).
    D1, D2 : float
        Groove (slot) and roller diameters, m, ``D1 > D2``.
    L : float
        Contact length, m.
    E : float
        Young's modulus, Pa (both bodies).
    nu : float
        Poisson's ratio (both bodies).
    convention : {"roark", "paper"}
        ``16F/(πL)`` (Roark 1.60 sqrt(p K_D C_E), default) or ``8F/(πL)`` (paper eq. 7 as printed).
    """
    _check_geometry(D1, D2, L, E, nu)
    if convention not in _WIDTH_FACTOR:
        raise ValueError(f"convention must be 'roark' or 'paper', got {convention!r}")
    F = np.asarray(F, dtype=float)
    if np.any(F < 0.0):
        raise ValueError("load F must be >= 0 N")
    k_d = D1 * D2 / (D1 - D2)
    b = np.sqrt(_WIDTH_FACTOR[convention] * F / (math.pi * L) * (1.0 - nu**2) / E * k_d)
    return b if b.ndim else float(b)


def _bracket(F, D1, D2, L, E, nu, convention):
    """``λ = 2/3 + ln(2 D1/b) + ln(2 D2/b)`` for F > 0 (array)."""
    b = np.asarray(line_contact_width(F, D1, D2, L, E, nu, convention), dtype=float)
    return 2.0 / 3.0 + np.log(2.0 * D1 / b) + np.log(2.0 * D2 / b)


def line_contact_approach(
    F,
    D1: float,
    D2: float,
    L: float,
    E: float = STEEL_E,
    nu: float = STEEL_NU,
    convention: WidthConvention = "roark",
):
    """Approach ``δ(F)`` of roller and groove, m (paper eq. 6, Roark Table 14.1 case 2).

    Parameters
    ----------
    F : float or array
        Load, N (>= 0); ``δ(0) = 0``.
    D1, D2, L, E, nu, convention
        As in :func:`line_contact_width` (m, m, m, Pa, -).

    Returns
    -------
    float or array
        ``2F(1-ν^2)/(π E L) (2/3 + ln(2D1/b) + ln(2D2/b))``, m.

    Raises
    ------
    ValueError
        If the bracket ``λ <= 1`` (then ``δ(F)`` is no longer increasing; the load is far outside
        the validity of Hertz theory, ``b`` comparable to the diameters).
    """
    F_arr = np.asarray(F, dtype=float)
    positive = F_arr > 0.0
    safe = np.where(positive, F_arr, 1.0)  # F = 0: b = 0, ln(1/b) -> inf, but F ln(1/F) -> 0
    lam = _bracket(safe, D1, D2, L, E, nu, convention)
    if np.any(positive & (lam <= 1.0)):
        raise ValueError("load too large for Hertz line contact (approach no longer increasing)")
    delta = np.where(positive, 2.0 * safe * (1.0 - nu**2) / (math.pi * E * L) * lam, 0.0)
    return delta if delta.ndim else float(delta)


def local_exponent(
    F,
    D1: float,
    D2: float,
    L: float,
    E: float = STEEL_E,
    nu: float = STEEL_NU,
    convention: WidthConvention = "roark",
):
    """Local power-law exponent ``d ln F / d ln δ = λ/(λ - 1)`` of the Hertz curve (-).

    ``δ ∝ F λ(F)`` and ``dλ/d ln F = -1`` (two logarithms of ``b ∝ F^(1/2)``), so
    ``d ln δ / d ln F = 1 - 1/λ``.

    Parameters
    ----------
    F : float or array
        Load, N (> 0).
    D1, D2, L, E, nu, convention
        As in :func:`line_contact_width`.
    """
    lam = _bracket(F, D1, D2, L, E, nu, convention)
    out = lam / (lam - 1.0)
    return out if np.ndim(out) else float(out)


@dataclass(frozen=True)
class HertzFit:
    """Power law ``F = k δ^m1`` fitted to the Hertz curve.

    Attributes
    ----------
    stiffness : float
        ``k``, N/m^m1.
    exponent : float
        ``m1``, dimensionless.
    load_min, load_max : float
        Load range of the fit, N.
    max_relative_error : float
        ``max |k δ_i^m1 / F_i - 1|`` over the fit grid, dimensionless.
    fit_load : float
        The load the range was scaled from (``2 * static_load`` in :func:`fit_hertz_contact`), N.
    """

    stiffness: float
    exponent: float
    load_min: float
    load_max: float
    max_relative_error: float
    fit_load: float

    @property
    def stiffness_mm(self) -> float:
        """``k`` in N/mm^m1 (the paper's unit)."""
        return self.stiffness / MM_PER_M**self.exponent

    def force(self, delta):
        """Fitted force ``k δ^m1``, N, for penetration ``δ`` in m (float or array, >= 0)."""
        return self.stiffness * np.asarray(delta, dtype=float) ** self.exponent

    def contact_parameters(
        self, damping: float = 0.0, damping_exponent: float = 1.0, indentation_exponent: float = 2.0
    ) -> ContactParameters:
        """A :class:`ContactParameters` with the fitted ``k, m1`` and the given damping (SI)."""
        return ContactParameters(
            stiffness=self.stiffness,
            exponent=self.exponent,
            damping=damping,
            damping_exponent=damping_exponent,
            indentation_exponent=indentation_exponent,
        )


def fit_power_law(
    D1: float,
    D2: float,
    L: float,
    E: float = STEEL_E,
    nu: float = STEEL_NU,
    *,
    load: float,
    span: tuple[float, float] = (0.1, 1.0),
    points: int = 200,
    convention: WidthConvention = "roark",
    exponent: float | None = None,
) -> HertzFit:
    """Fit ``F = k δ^m1`` to the Hertz curve over loads ``[span[0], span[1]] * load``.

    Method: ``points`` log-spaced loads, ``δ_i`` from :func:`line_contact_approach`, linear least
    squares of ``ln F_i = ln k + m1 ln δ_i`` (equal weight per decade, ~ relative error). With
    ``exponent`` given, ``m1`` is fixed to it and ``ln k = mean(ln F_i - m1 ln δ_i)`` (the same
    least squares with one unknown).

    Parameters
    ----------
    D1, D2, L : float
        Groove diameter, roller diameter, contact length, m.
    E, nu : float
        Young's modulus (Pa), Poisson's ratio.
    load : float
        Reference load, N (> 0).
    span : (float, float)
        Fit range as fractions of ``load``, ``0 < span[0] < span[1]``.
    points : int
        Number of fit loads (>= 3).
    convention : {"roark", "paper"}
        Contact-width convention (module docstring).
    exponent : float or None
        Fixed ``m1`` (> 0), or None (default) to fit it.

    Returns
    -------
    HertzFit
    """
    lo, hi = span
    if not (load > 0.0 and 0.0 < lo < hi):
        raise ValueError(f"need load > 0 N and 0 < span[0] < span[1], got load={load}, span={span}")
    if points < 3:
        raise ValueError(f"need at least 3 fit points, got {points}")
    forces = np.geomspace(lo * load, hi * load, points)
    deltas = np.asarray(line_contact_approach(forces, D1, D2, L, E, nu, convention))
    if exponent is None:
        m1, ln_k = np.polyfit(np.log(deltas), np.log(forces), 1)
    else:
        if not exponent > 0.0:
            raise ValueError(f"exponent must be > 0, got {exponent}")
        m1 = float(exponent)
        ln_k = float(np.mean(np.log(forces) - m1 * np.log(deltas)))
    k = math.exp(ln_k)
    error = float(np.max(np.abs(k * deltas**m1 / forces - 1.0)))
    return HertzFit(
        stiffness=k,
        exponent=float(m1),
        load_min=float(forces[0]),
        load_max=float(forces[-1]),
        max_relative_error=error,
        fit_load=float(load),
    )


def fit_hertz_contact(
    D1: float,
    D2: float,
    L: float,
    E: float = STEEL_E,
    nu: float = STEEL_NU,
    *,
    static_load: float,
    span: tuple[float, float] = (0.1, 1.0),
    points: int = 200,
    convention: WidthConvention = "roark",
    exponent: float | None = None,
) -> HertzFit:
    """The paper's fit: power law over ``span * (2 * static_load)`` (default 0.2-2 x static).

    Twice the static load allows for dynamic amplification (paper §2.2.2). See
    :func:`fit_power_law` for the method and the parameters (SI; ``exponent`` fixes ``m1``).

    Parameters
    ----------
    static_load : float
        Static (centrifugal) load on the contact, N (> 0).
    """
    if not static_load > 0.0:
        raise ValueError(f"static_load must be > 0 N, got {static_load}")
    return fit_power_law(
        D1, D2, L, E, nu, load=2.0 * static_load, span=span, points=points, convention=convention,
        exponent=exponent,
    )


LengthCriterion = Literal["fixed_exponent", "fit_load"]


def contact_length_for_stiffness(
    target_stiffness: float,
    exponent: float,
    D_groove: float,
    D_roller: float,
    E: float = STEEL_E,
    nu: float = STEEL_NU,
    *,
    static_load: float,
    criterion: LengthCriterion = "fixed_exponent",
    span: tuple[float, float] = (0.1, 1.0),
    points: int = 200,
    convention: WidthConvention = "roark",
    rtol: float = 1e-12,
) -> float:
    """Contact length ``L`` (m) for which :func:`fit_hertz_contact` gives ``F = k_t δ^m_t``.

    The Hertz fit of a roller of given diameters is made, as in :func:`fit_hertz_contact`, over
    ``span * (2 * static_load)``; ``L`` is found by a bracketed root search (Brent) on ``ln L``.
    The fitted exponent of line contact depends on the geometry and the load (about 1.07-1.08
    for the CS rollers) and is in general not the target's ``m_t``, so "the fit gives the target
    stiffness" needs a definition; two are offered, both independent of the length unit
    (comparing a ``k`` in N/m^1.074 with one in N/m^1.08 is not: in N/mm the answer would change
    by ``1000^0.006``, 4 %):

    * ``"fixed_exponent"`` (default): the fit with its exponent fixed at ``m_t``
      (``fit_hertz_contact(..., exponent=m_t)``, same loads, same least squares) gives
      ``k = k_t``. The target law is then the best power law of its exponent for this roller
      over the fit range.
    * ``"fit_load"``: the free fit (``fit_hertz_contact(...)`` as is, ``m1`` fitted) carries the
      fit load ``2 * static_load`` at the penetration where the target law carries it,
      ``δ_t = (2 static_load / k_t)^(1/m_t)``; the two laws cross at the fit load.

    For the CS rollers the two lengths differ by less than 1 %.

    Parameters
    ----------
    target_stiffness : float
        ``k_t``, N/m^exponent (> 0). The paper's 2.4e5 N/mm^1.08 is ``2.4e5 * 1000**1.08``.
    exponent : float
        ``m_t``, dimensionless (> 0).
    D_groove, D_roller : float
        Groove (slot edge) and roller diameters, m, ``D_groove > D_roller > 0``.
    E, nu : float
        Young's modulus (Pa) and Poisson's ratio of both bodies (default steel).
    static_load : float
        Static load on the contact, N (> 0); the fit is made at twice this load.
    criterion : {"fixed_exponent", "fit_load"}
        Matching condition, see above.
    span, points, convention
        As in :func:`fit_power_law` (the fit range as fractions of the fit load, grid size,
        contact-width convention).
    rtol : float
        Relative tolerance on ``L``.

    Returns
    -------
    float
        Contact length ``L``, m. The caller checks that it is a sensible roller (e.g. ``L`` not
        far above the diameter, Hertz's ``b << D_roller``); nothing here limits it.

    Raises
    ------
    ValueError
        For invalid arguments, or if no length between 1e-9 m and 1e3 m matches.
    """
    if not (target_stiffness > 0.0 and exponent > 0.0):
        raise ValueError(f"need target_stiffness > 0 and exponent > 0, got {target_stiffness}, {exponent}")
    if criterion not in ("fixed_exponent", "fit_load"):
        raise ValueError(f"criterion must be 'fixed_exponent' or 'fit_load', got {criterion!r}")
    _check_geometry(D_groove, D_roller, 1.0, E, nu)
    if not static_load > 0.0:
        raise ValueError(f"static_load must be > 0 N, got {static_load}")
    fit_load = 2.0 * static_load
    ln_target = math.log(target_stiffness)
    ln_delta_t = (math.log(fit_load) - ln_target) / exponent  # target law's penetration at the fit load

    def residual(ln_L: float) -> float:
        """ln(fitted / target) in the chosen sense; increasing in ln L."""
        L = math.exp(ln_L)
        if criterion == "fixed_exponent":
            fit = fit_hertz_contact(D_groove, D_roller, L, E, nu, static_load=static_load, span=span,
                                    points=points, convention=convention, exponent=exponent)
            return math.log(fit.stiffness) - ln_target
        fit = fit_hertz_contact(D_groove, D_roller, L, E, nu, static_load=static_load, span=span,
                                points=points, convention=convention)
        return math.log(fit.stiffness) + fit.exponent * ln_delta_t - math.log(fit_load)

    # The residual is increasing in ln L with slope about 1 (module docstring): step from
    # L = D_roller by the residual itself (a Newton step), doubling the step until the sign
    # changes; where the fit fails (L so short that Hertz breaks down) step back by halves.
    lo_lim, hi_lim = math.log(1e-9), math.log(1e3)
    x_prev = math.log(D_roller)
    r_prev = _safe_residual(residual, x_prev)
    if r_prev is None:
        raise ValueError("the Hertz fit fails at L = D_roller (load far too large for line contact)")
    step = -r_prev
    while r_prev != 0.0:
        x = min(max(x_prev + step, lo_lim), hi_lim)
        if x == x_prev:
            raise ValueError("no contact length between 1e-9 m and 1e3 m gives the target stiffness")
        r = _safe_residual(residual, x)
        if r is None:  # too short for line contact: retreat toward the last valid length
            step *= 0.5
            if abs(step) < rtol:
                raise ValueError("the target stiffness needs a contact length too short for Hertz line contact")
            continue
        if (r > 0.0) != (r_prev > 0.0) or r == 0.0:
            from scipy.optimize import brentq

            a, b = sorted((x_prev, x))
            return math.exp(brentq(residual, a, b, xtol=rtol, rtol=4 * np.finfo(float).eps))
        x_prev, r_prev = x, r
        step *= 2.0
    return math.exp(x_prev)


def _safe_residual(fn, x: float):
    """``fn(x)``, or None where Hertz line contact breaks down (approach no longer increasing)."""
    try:
        return fn(x)
    except ValueError:
        return None
