"""Tuning of the roller-in-slot (CS) pendulum with its rollers: the slot path radius l'.

Pure NumPy/SciPy; no Exudyn. SI units throughout (m, kg, kg m^2, rad).

A CS pendulum is a trapezoidal four-bar (:class:`~cpva_mbs.design.trapezoidal.TrapezoidGeometry`)
whose two links are replaced by rollers (radius ``r_r``, mass ``m_r``, inertia ``I_r`` about
their axes) rolling without slip on the outer edge of slots whose centre paths are the links'
circles (radius ``l'`` about A0 and B0). Rolling adds

* the rollers' translation: a point mass ``m_r`` at each joint A and B;
* their spin relative to the rotor, ``-(l'/r_r)`` times the rotation rate of each link
  (rolling inside the outer edge of radius ``l' + r_r``).

At rotor rate ``w`` and swing coordinate ``beta`` (rotation of link A0A, see
:mod:`cpva_mbs.design.trapezoidal`) the kinetic energy of the complete pendulum is
``T = 1/2 A(beta) w^2 + B(beta) w beta' + 1/2 C(beta) beta'^2`` with

* ``A = m_G |OG|^2 + I_G + sum_P (m_r |OP|^2 + I_r)``,
* ``B = m_G (G x G') + I_G gamma' + sum_P (m_r (P x P') + I_r s_P)``,
* ``C = m_G |G'|^2 + I_G gamma'^2 + sum_P (m_r |P'|^2 + I_r s_P^2)``,

``P`` = A, B, ``s_P = -(l'/r_r) phi_P'`` the roller spin per unit ``beta'`` (``phi_A' = 1``),
primes ``d/dbeta``. At constant rotor speed the potential is ``-1/2 A w^2``, so the small-swing
tuning order is ``n^2 = -A''(0) / (2 C(0))`` (independent of ``w``).

The paper's CS slots reuse the T geometry (Table 2), so the rollers detune them;
:func:`link_length_for_order` solves for the ``l'`` that gives the target order with the
rollers, keeping every other field of the geometry.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Callable

import numpy as np
from numpy.polynomial import chebyshev as _cheb
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from cpva_mbs.design.trapezoidal import TrapezoidGeometry, pose, pose_derivatives, swing_limits

__all__ = [
    "rolling_inertia_functions",
    "rolling_linear_order",
    "link_length_for_order",
    "tune_roller_slot_geometry",
]

_FloatArray = NDArray[np.float64]

_FIT_DEGREE = 16
"""Degree of the local Chebyshev fit of A(beta) in :func:`rolling_linear_order`."""
_FIT_NODES = 65
"""Chebyshev points it is fitted to (least squares: averages the rounding noise of A)."""
_FIT_HALF_WIDTH = 0.1
"""Half-width of its interval, rad (reduced to a quarter of the nearer swing limit if smaller)."""


def _check_rollers(roller_radius: float, roller_mass: float, roller_inertia: float) -> None:
    for name, value in (("roller_radius", roller_radius), ("roller_mass", roller_mass),
                        ("roller_inertia", roller_inertia)):
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise ValueError(f"{name}: expected a finite number, got {value!r}")
    if not roller_radius > 0.0:
        raise ValueError(f"roller_radius: expected > 0 m, got {roller_radius!r}")
    if not roller_mass >= 0.0:
        raise ValueError(f"roller_mass: expected >= 0 kg, got {roller_mass!r}")
    if not roller_inertia >= 0.0:
        raise ValueError(f"roller_inertia: expected >= 0 kg m^2, got {roller_inertia!r}")


def rolling_inertia_functions(
    geom: TrapezoidGeometry,
    roller_radius: float,
    roller_mass: float,
    roller_inertia: float,
) -> Callable[[ArrayLike], _FloatArray]:
    """Inertia functions A, B, C of a CS pendulum whose rollers roll without slip.

    Parameters
    ----------
    geom : TrapezoidGeometry
        Body (``m_G`` kg, ``I_G`` kg m^2) and the four-bar whose joint circles (radius
        ``l'`` m about A0 and B0) are the slots' centre paths.
    roller_radius : float
        ``r_r``, m, > 0.
    roller_mass : float
        ``m_r`` of each roller, kg, >= 0.
    roller_inertia : float
        ``I_r`` of each roller about its axis, kg m^2, >= 0.

    Returns
    -------
    callable
        ``f(beta) -> ndarray`` of shape ``(3,) + beta.shape``: A, B, C (kg m^2; B and C per
        rad and rad^2 of ``beta``) at the swing coordinates ``beta`` (rad), vectorised. NaN
        where the four-bar's loop cannot close.

    Notes
    -----
    The body terms are those of :func:`cpva_mbs.components.morphologies.trapezoidal.inertia_functions`
    (massless links); joint A moves on its circle at rate 1, joint B's velocity follows from
    the coupler, ``B' = A' + c gamma' e_perp(gamma)``, and link B's rate is the component of
    ``B'`` normal to ``B - B0`` over ``l'``. Each roller adds ``m_r |P|^2 + I_r`` to A,
    ``m_r (P x P') + I_r s`` to B and ``m_r |P'|^2 + I_r s^2`` to C with the spin
    ``s = -(l'/r_r) x`` (the link's rate).
    """
    _check_rollers(roller_radius, roller_mass, roller_inertia)
    g = geom
    m, inertia = g.mass, g.inertia
    m_r, i_r = roller_mass, roller_inertia
    lk = g.link_length
    ratio = lk / roller_radius
    b0 = np.array([g.half_chord, g.chord_distance])

    def f(beta: ArrayLike) -> _FloatArray:
        beta = np.asarray(beta, float)
        d = pose_derivatives(g, beta)
        gg, dg, gam = d["G"], d["dG"], d["dgamma"]
        # the body (as cpva_mbs.components.morphologies.trapezoidal.inertia_functions, massless links)
        a = m * (gg**2).sum(-1) + inertia
        b = m * (gg[..., 0] * dg[..., 1] - gg[..., 1] * dg[..., 0]) + inertia * gam
        c = m * (dg**2).sum(-1) + inertia * gam**2
        p = pose(g, beta, strict=False)
        # joint velocities per unit beta: A on its circle (rate 1), B from the coupler
        phi_a = 0.5 * np.pi - g.link_angle + beta
        dA = lk * np.stack([-np.sin(phi_a), np.cos(phi_a)], -1)
        th = d["gamma"]
        dB = dA + g.coupler_length * gam[..., None] * np.stack([-np.sin(th), np.cos(th)], -1)
        armb = p.B - b0
        rate_b = (dB * np.stack([-armb[..., 1], armb[..., 0]], -1)).sum(-1) / lk**2
        for point, dpoint, rate in ((p.A, dA, np.ones_like(beta)), (p.B, dB, rate_b)):
            spin = -ratio * rate  # rolling on the outer edge: spin rel. rotor = -(l'/r) link rate
            a = a + m_r * (point**2).sum(-1) + i_r
            b = b + m_r * (point[..., 0] * dpoint[..., 1] - point[..., 1] * dpoint[..., 0]) + i_r * spin
            c = c + m_r * (dpoint**2).sum(-1) + i_r * spin**2
        return np.stack([a, b, c])

    return f


def _order_squared(geom: TrapezoidGeometry, roller_radius: float, roller_mass: float,
                   roller_inertia: float) -> float:
    """``-A''(0) / (2 C(0))`` from a local Chebyshev fit of A (see
    :func:`rolling_linear_order`); NaN where the central pose has no neighbourhood."""
    f = rolling_inertia_functions(geom, roller_radius, roller_mass, roller_inertia)
    lo, hi = swing_limits(geom)
    h = min(_FIT_HALF_WIDTH, 0.25 * min(-lo, hi))
    if not h > 0.0:
        return math.nan
    nodes = np.cos(np.pi * (np.arange(_FIT_NODES) + 0.5) / _FIT_NODES)
    values = f(h * nodes)[0]
    if not np.all(np.isfinite(values)):
        return math.nan
    # fitting A(beta) - A(0), O(beta^2), keeps the large constant out of the least squares
    coef = _cheb.chebfit(nodes, values - float(f(0.0)[0]), _FIT_DEGREE)
    a2 = float(_cheb.chebval(0.0, _cheb.chebder(coef, 2))) / h**2
    c0 = float(f(0.0)[2])
    return -a2 / (2.0 * c0)


def rolling_linear_order(
    geom: TrapezoidGeometry,
    roller_radius: float,
    roller_mass: float,
    roller_inertia: float,
) -> float:
    """Small-swing tuning order of the complete CS pendulum (body, roller translation and spin).

    Parameters
    ----------
    geom : TrapezoidGeometry
    roller_radius : float
        ``r_r``, m, > 0.
    roller_mass : float
        ``m_r`` of each roller, kg, >= 0.
    roller_inertia : float
        ``I_r`` of each roller about its axis, kg m^2, >= 0.

    Returns
    -------
    float
        ``n = sqrt(-A''(0) / (2 C(0)))`` (dimensionless), A and C of
        :func:`rolling_inertia_functions`.

    Raises
    ------
    ValueError
        If the central pose is not a stable equilibrium (``n^2 <= 0``) or the loop cannot close
        around it.

    Notes
    -----
    ``A''(0)`` is the second derivative at 0 of a degree-16 Chebyshev least-squares fit of
    ``A(beta) - A(0)`` at 65 Chebyshev points of ``|beta| <= 0.1`` rad (or a quarter of the
    nearer swing limit, if smaller). A is analytic well beyond that interval, so the truncation
    error is below rounding; what remains is the rounding noise of A amplified by the second
    derivative: for the paper's four rows and ``m_r = I_r = 0`` the result matches the
    analytic :func:`cpva_mbs.design.trapezoidal.linear_order` to < 1e-11 (measured 2e-12 to
    6e-12), and it changes by < 1e-11 when the degree (12-24) or the interval (0.05-0.2 rad)
    change. With ``m_r = I_r = 0`` it is the T pendulum's order (without link mass).
    """
    n2 = _order_squared(geom, roller_radius, roller_mass, roller_inertia)
    if not n2 > 0.0:
        raise ValueError(
            f"the central pose of the CS pendulum is not a stable equilibrium "
            f"(order^2 = {n2:.6g}) for l' = {geom.link_length:.6g} m")
    return math.sqrt(n2)


def link_length_for_order(
    target_order: float,
    geom: TrapezoidGeometry,
    roller_radius: float,
    roller_mass: float,
    roller_inertia: float,
) -> float:
    """Slot path radius ``l'`` (m) that gives the complete CS pendulum the target order.

    Every other field of ``geom`` (``Psi``, ``alpha``, ``d``, ``r``, ``m_G``, ``I_G``) is kept;
    ``geom.link_length`` is the starting point of the search.

    Parameters
    ----------
    target_order : float
        Target linear order (dimensionless), > 0.
    geom : TrapezoidGeometry
    roller_radius : float
        ``r_r``, m, > 0; the result satisfies ``l' > r_r``.
    roller_mass : float
        ``m_r`` of each roller, kg, >= 0.
    roller_inertia : float
        ``I_r`` of each roller about its axis, kg m^2, >= 0.

    Returns
    -------
    float
        ``l'`` (m) with ``|rolling_linear_order - target_order| < 1e-9``.

    Raises
    ------
    ValueError
        Naming the target and the range of ``l'`` searched (with the orders found there) when
        no root exists, or when reaching the target would need ``l' <= r_r``.

    Notes
    -----
    ``n(l') - target`` is evaluated at ``l'_0 q`` and ``l'_0 / q``, ``q = 1 + 0.01 2^j``
    (j = 0 ... 13), moving out from ``l'_0 = geom.link_length`` on both sides (up to 83 l'_0,
    down to just above ``r_r``), each side stopped where the geometry becomes invalid or the
    central pose unstable (that edge located by bisection and included); the sign change
    nearest to ``l'_0`` is refined with ``brentq`` (``xtol = 1e-14 l'_0``). The order falls
    with ``l'`` (``n^2 ~ r'/rho``), so the root is unique in practice. If ``l'_0`` itself is
    invalid the search still moves outwards until it finds valid geometries.
    """
    if not (isinstance(target_order, (int, float)) and math.isfinite(target_order) and target_order > 0.0):
        raise ValueError(f"target_order: expected a positive finite number, got {target_order!r}")
    _check_rollers(roller_radius, roller_mass, roller_inertia)
    l0 = geom.link_length

    def order_at(lk: float) -> float:
        if not lk > roller_radius:
            return math.nan
        try:
            g = dataclasses.replace(geom, link_length=lk)
        except ValueError:
            return math.nan
        n2 = _order_squared(g, roller_radius, roller_mass, roller_inertia)
        return math.sqrt(n2) if n2 > 0.0 else math.nan

    def residual(lk: float) -> float:
        return order_at(lk) - target_order

    f0 = residual(l0)
    if f0 == 0.0:
        return float(l0)
    floor = roller_radius * (1.0 + 1e-9)
    seen: list[tuple[float, float]] = [] if math.isnan(f0) else [(l0, f0 + target_order)]
    bracket = None
    hit_floor = False
    sides = {+1: (l0, f0), -1: (l0, f0)}
    open_ = {+1: True, -1: True}
    for j in range(14):  # q up to 1 + 0.01 * 2^13 = 82.9: l' from l0/83 to 83 l0
        q = 1.0 + 0.01 * 2.0**j
        for side in (+1, -1):
            if not open_[side]:
                continue
            prev_l, prev_f = sides[side]
            lk = l0 * q if side > 0 else l0 / q
            if side < 0 and lk <= floor:
                lk, open_[side], hit_floor = floor, False, True
            fk = residual(lk)
            if math.isnan(fk) and math.isnan(prev_f):
                sides[side] = (lk, fk)  # no valid geometry yet (invalid start): keep looking
                continue
            if math.isnan(fk):
                # the geometry ends between prev_l and lk: walk up to its edge by bisection
                open_[side] = False
                good, bad = prev_l, lk
                for _ in range(40):
                    mid = 0.5 * (good + bad)
                    if math.isnan(residual(mid)):
                        bad = mid
                    else:
                        good = mid
                if good == prev_l:
                    continue
                lk, fk = good, residual(good)
            seen.append((lk, fk + target_order))
            if not math.isnan(prev_f) and (prev_f < 0.0) != (fk < 0.0):
                bracket = (min(prev_l, lk), max(prev_l, lk))
                break
            sides[side] = (lk, fk)
        if bracket is not None or not any(open_.values()):
            break
    if bracket is None:
        if seen:
            ls = [s[0] for s in seen]
            ns = [s[1] for s in seen]
            span = (f"l' in [{min(ls):.6g}, {max(ls):.6g}] m gives orders "
                    f"[{min(ns):.6g}, {max(ns):.6g}]")
        else:
            span = f"no valid geometry near l' = {l0:.6g} m"
        need_smaller = seen and target_order > max(s[1] for s in seen) and hit_floor
        why = (f"; reaching it would need l' <= roller radius r_r = {roller_radius:.6g} m"
               if need_smaller else "")
        raise ValueError(
            f"no slot path radius l' gives the rolling order {target_order:g} "
            f"(searched from l' = {l0:.6g} m: {span}){why}")
    root = brentq(residual, bracket[0], bracket[1], xtol=1e-14 * l0, rtol=4 * np.finfo(float).eps,
                  maxiter=200)
    error = residual(root)
    if not abs(error) < 1e-9:  # pragma: no cover - guards the accuracy promise
        raise ValueError(f"the rolling order at l' = {root:.12g} m misses {target_order:g} by {error:.3g}")
    return float(root)


def tune_roller_slot_geometry(
    target_order: float,
    geom: TrapezoidGeometry,
    roller_radius: float,
    roller_mass: float,
    roller_inertia: float,
) -> TrapezoidGeometry:
    """``geom`` with the slot path radius ``l'`` of :func:`link_length_for_order`.

    Parameters
    ----------
    target_order : float
        Target linear order (dimensionless) of the complete CS pendulum.
    geom : TrapezoidGeometry
        Every field but ``link_length`` is kept; its ``link_length`` starts the search.
    roller_radius, roller_mass, roller_inertia : float
        ``r_r`` (m), ``m_r`` (kg) and ``I_r`` (kg m^2) of each roller.

    Returns
    -------
    TrapezoidGeometry
        ``dataclasses.replace(geom, link_length=l')``.
    """
    lk = link_length_for_order(target_order, geom, roller_radius, roller_mass, roller_inertia)
    return dataclasses.replace(geom, link_length=lk)
