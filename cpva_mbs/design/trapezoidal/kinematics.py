"""Where is the mechanism at swing β? Exact loop closure of the four-bar, its swing range
(toggles) and the analytic derivatives of the pose with respect to ``β``.

Conventions in :mod:`cpva_mbs.design.trapezoidal`. SI units (m, rad).
"""
from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from cpva_mbs.design.trapezoidal.geometry import TrapezoidGeometry

__all__ = ["TrapezoidPose", "pose", "pose_derivatives", "swing_limits"]

_FloatArray = NDArray[np.float64]


class TrapezoidPose(NamedTuple):
    """Pose of the mechanism for an array of swing coordinates ``β``.

    Points have shape ``β.shape + (2,)`` (x, y in m, rotor frame). Where the loop cannot close
    (``valid`` False) every entry is NaN.
    """

    beta: _FloatArray
    """Swing coordinate (rad)."""
    A: _FloatArray
    """Joint A (m)."""
    B: _FloatArray
    """Joint B (m)."""
    G: _FloatArray
    """Centre of mass (m)."""
    coupler_rotation: _FloatArray
    """``γ``, CCW rotation of the body from the central pose (rad)."""
    link_b_rotation: _FloatArray
    """CCW rotation of link B0B from its central pose (rad)."""
    valid: NDArray[np.bool_]
    """False where the loop cannot close."""


def _rel_angle(v: _FloatArray, ref: _FloatArray) -> _FloatArray:
    """Signed angle from the fixed vector ``ref`` to ``v`` (rad, in (−π, π]).

    Measuring from the central direction keeps the branch cut of atan2 half a turn away.
    """
    cross = ref[0] * v[..., 1] - ref[1] * v[..., 0]
    dot = ref[0] * v[..., 0] + ref[1] * v[..., 1]
    return np.arctan2(cross, dot)


def _solve_pose(geom: TrapezoidGeometry, beta: _FloatArray) -> dict[str, _FloatArray]:
    """Exact loop closure (circle–circle intersection) on the branch of the central pose."""
    a, lk, c, al = geom.half_chord, geom.link_length, geom.coupler_length, geom.link_angle
    r, d = geom.chord_distance, geom.mass_offset
    A0 = np.array([-a, r])
    B0 = np.array([a, r])
    phi_a = 0.5 * np.pi - al + beta
    A = A0 + lk * np.stack([np.cos(phi_a), np.sin(phi_a)], axis=-1)
    w = B0 - A  # from A to B0
    dist = np.hypot(w[..., 0], w[..., 1])
    cos_chi = (c * c + dist * dist - lk * lk) / (2.0 * c * dist)
    valid = np.abs(cos_chi) <= 1.0 + 1e-14  # rounding slack at an exact toggle
    chi = np.arccos(np.clip(cos_chi, -1.0, 1.0))
    # Central pose: w0 points below the coupler direction +x, and B lies on the +chi side.
    w0 = np.array([2.0 * a - lk * math.sin(al), -lk * math.cos(al)])
    theta_c = math.atan2(w0[1], w0[0]) + _rel_angle(w, w0) + chi
    theta_c = np.where(valid, theta_c, np.nan)
    ec = np.stack([np.cos(theta_c), np.sin(theta_c)], axis=-1)
    ecp = np.stack([-np.sin(theta_c), np.cos(theta_c)], axis=-1)
    B = A + c * ec
    G = A + 0.5 * c * ec - d * ecp
    phi_b = 0.5 * np.pi + al + _rel_angle(B - B0, np.array([-math.sin(al), math.cos(al)]))
    return {"A": A, "B": B, "G": G, "phi_a": phi_a, "phi_b": phi_b, "theta_c": theta_c,
            "valid": valid}


def pose(geom: TrapezoidGeometry, beta: ArrayLike, *, strict: bool = True) -> TrapezoidPose:
    """Exact pose of the mechanism as a function of the swing coordinate.

    Parameters
    ----------
    geom : TrapezoidGeometry
    beta : array_like
        ``β``, CCW rotation of link A0A from its central pose (rad).
    strict : bool
        If True (default) raise ``ValueError`` where the loop cannot close; otherwise return NaN
        there and flag it in ``valid``.

    Returns
    -------
    TrapezoidPose
    """
    b = np.asarray(beta, dtype=float)
    s = _solve_pose(geom, b)
    if strict and not np.all(s["valid"]):
        lo, hi = swing_limits(geom)
        bad = b[~s["valid"]] if b.ndim else b
        raise ValueError(
            f"the loop of the T-CPVA cannot close at beta = {np.ravel(bad)[:3]} rad; "
            f"the swing range is [{lo:.6g}, {hi:.6g}] rad")
    nan = ~s["valid"]
    A = np.where(nan[..., None], np.nan, s["A"])
    return TrapezoidPose(
        beta=b,
        A=A,
        B=s["B"],
        G=s["G"],
        coupler_rotation=s["theta_c"],
        link_b_rotation=s["phi_b"] - (0.5 * np.pi + geom.link_angle),
        valid=s["valid"],
    )


@functools.lru_cache(maxsize=4096)  # pure in an immutable geometry; a model asks ~4x per pendulum
def swing_limits(geom: TrapezoidGeometry) -> tuple[float, float]:
    """Swing range ``(β_min, β_max)`` (rad) of the central branch: the first toggle each way.

    A toggle is a position with the coupler aligned with a link (transmission angle 0 or π):

    * coupler ∥ link B0B: ``β`` itself cannot go further (the loop stops closing). The
      distance ``D`` from A to B0 is then ``c + l'`` or ``|c − l'|`` and, since
      ``D² = 4a² + l'² − 4 a l' cos φ_A``, these positions are found in closed form;
    * coupler ∥ link A0A (the mirror image of the first kind): link B0B reverses. ``β`` still
      parameterises the loop there, but beyond it the pose mirrors one past a B-toggle, so the
      symmetric swing ends here too. Found as a sign change of ``sin(θ_c − φ_A)`` on a
      2048-interval grid refined by ``brentq`` (``xtol = 1e-14`` rad).

    At the limits ``dγ/dβ`` or ``dβ_B/dβ`` vanishes or diverges. If no toggle exists on a side
    (double crank) that side is capped at ``±π``, far beyond any pendulum swing; the energy
    barrier then bounds the swing (see :func:`~cpva_mbs.design.trapezoidal.order_vs_amplitude`). By the mirror symmetry
    the poses at the two limits are mirror images whenever both are toggles.
    """
    a, lk, c = geom.half_chord, geom.link_length, geom.coupler_length
    phi0 = 0.5 * math.pi - geom.link_angle
    cos_up = (4 * a * a - c * c - 2 * c * lk) / (4 * a * lk)  # D = c + l'
    cos_lo = (4 * a * a - c * c + 2 * c * lk) / (4 * a * lk)  # D = |c - l'|
    # beta > 0: phi_A grows from phi0 toward pi (D grows), then past pi (D shrinks again).
    if cos_up >= -1.0:
        hi = math.acos(min(cos_up, 1.0)) - phi0
    elif cos_lo <= 1.0:
        hi = 2 * math.pi - math.acos(max(cos_lo, -1.0)) - phi0
    else:
        hi = math.pi
    # beta < 0: phi_A falls from phi0 toward 0 (D shrinks), then below 0 (D grows).
    if cos_lo <= 1.0:
        lo = math.acos(max(cos_lo, -1.0)) - phi0
    elif cos_up >= -1.0:
        lo = -math.acos(min(cos_up, 1.0)) - phi0
    else:
        lo = -math.pi
    lo, hi = max(lo, -math.pi), min(hi, math.pi)
    return _a_toggle(geom, lo), _a_toggle(geom, hi)


def _a_toggle(geom: TrapezoidGeometry, end: float) -> float:
    """First zero of ``sin(θ_c − φ_A)`` (coupler ∥ link A) between 0 and ``end``, else ``end``."""

    def s(b):
        p = _solve_pose(geom, np.asarray(b, dtype=float))
        return np.sin(p["theta_c"] - p["phi_a"])

    grid = np.linspace(0.0, end, 2049)[1:]
    vals = s(grid)
    s0 = -math.cos(geom.link_angle)  # value at the central pose, < 0
    hit = np.flatnonzero(~(vals * s0 > 0.0))
    if hit.size == 0:
        return end
    i = int(hit[0])
    left = grid[i - 1] if i > 0 else 0.0
    if not np.isfinite(vals[i]) or vals[i] == 0.0:
        return float(grid[i])
    return float(brentq(lambda b: float(s(b)), left, grid[i], xtol=1e-14,
                        rtol=4 * np.finfo(float).eps))


def pose_derivatives(geom: TrapezoidGeometry, beta: _FloatArray) -> dict[str, _FloatArray]:
    """Pose and analytic first/second derivatives with respect to ``β``.

    Returns a dict: ``G`` (m, shape ``β.shape + (2,)``), ``dG`` (m/rad), ``d2G`` (m/rad^2),
    ``gamma`` (``γ = θ_c``, the coupler's direction from +x, 0 in the central pose, rad),
    ``dgamma`` (dimensionless), ``d2gamma`` (1/rad) and ``valid`` (False where the loop cannot
    close; the other entries are NaN there).

    Velocity and acceleration loop closure of ``A0 + l' e(φ_A) + c e(θ_c) − l' e(φ_B) = B0``
    (``e(x) = (cos x, sin x)``, ``e⊥(x) = (−sin x, cos x)``); the 2x2 systems are solved by
    crossing with ``e⊥(φ_B)``, whose determinant ``c sin(φ_B − θ_c)`` vanishes at the toggles.
    """
    s = _solve_pose(geom, beta)
    lk, c, d = geom.link_length, geom.coupler_length, geom.mass_offset
    pa, pb, th = s["phi_a"], s["phi_b"], s["theta_c"]
    den = np.sin(pb - th)
    dth = -lk * np.sin(pb - pa) / (c * den)
    dpb = np.sin(th - pa) / np.sin(th - pb)
    # R = -l' e(φ_A) - c θ'^2 e(θ_c) + l' φ_B'^2 e(φ_B); c θ'' sin(φ_B-θ_c) = -R × e⊥(φ_B)
    r_cross = -lk * np.cos(pa - pb) - c * dth**2 * np.cos(th - pb) + lk * dpb**2
    d2th = -r_cross / (c * den)

    def e(x):
        return np.stack([np.cos(x), np.sin(x)], axis=-1)

    def ep(x):
        return np.stack([-np.sin(x), np.cos(x)], axis=-1)

    arm_t = 0.5 * c * ep(th) + d * e(th)  # d/dθ of the G offset in the coupler
    arm_n = -0.5 * c * e(th) + d * ep(th)  # d²/dθ² of it
    dG = lk * ep(pa) + dth[..., None] * arm_t
    d2G = -lk * e(pa) + d2th[..., None] * arm_t + (dth**2)[..., None] * arm_n
    return {"G": s["G"], "dG": dG, "d2G": d2G, "gamma": th, "dgamma": dth, "d2gamma": d2th,
            "valid": s["valid"]}
