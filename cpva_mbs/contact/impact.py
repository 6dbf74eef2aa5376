"""One-degree-of-freedom impact of a body on the normal contact law (:mod:`.normal`).

A body of effective mass ``m`` strikes the contact with normal speed ``v_in`` and obeys
``m d'' = -F_n(d, d')`` from ``d = 0, d' = v_in`` until the force returns to zero. This is the
independent reference for the coefficient of restitution, peak force and contact duration of a
roller striking a slot end cap. SI units throughout (m, s, kg, N).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cpva_mbs.contact.normal import ContactParameters, normal_force
from cpva_mbs.core.xmath import PYMATH

__all__ = ["ImpactResponse", "impact_response", "undamped_impact"]


@dataclass(frozen=True)
class ImpactResponse:
    """Outcome of one impact (SI units).

    Attributes
    ----------
    impact_velocity : float
        Normal approach speed at first contact, m/s (> 0).
    effective_mass : float
        kg.
    exit_velocity : float
        Separation speed when the force returns to zero, m/s (>= 0).
    restitution : float
        ``exit_velocity / impact_velocity``, dimensionless.
    peak_force : float
        N.
    max_penetration : float
        m.
    duration : float
        From first contact to separation (force back to zero), s.
    impulse : float
        Integral of the contact force over the contact, N s.
    energy_lost : float
        ``m (v_in^2 - v_out^2) / 2``, J.
    """

    impact_velocity: float
    effective_mass: float
    exit_velocity: float
    restitution: float
    peak_force: float
    max_penetration: float
    duration: float
    impulse: float
    energy_lost: float


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def undamped_impact(impact_velocity: float, effective_mass: float,
                    contact: ContactParameters) -> tuple[float, float, float]:
    """Closed-form impact on the elastic part ``k d^m1`` alone (damping ignored).

    Parameters
    ----------
    impact_velocity : float
        m/s, > 0.
    effective_mass : float
        kg, > 0.
    contact : ContactParameters
        Only ``stiffness`` (N/m^m1) and ``exponent`` (m1) are used.

    Returns
    -------
    tuple of float
        ``(max_penetration [m], peak_force [N], duration [s])``. With ``n = m1 + 1``, energy
        gives ``m v^2/2 = k d_max^n / n`` and the substitution ``s = (d/d_max)^n`` turns
        ``2 int_0^d_max dd / d'`` into ``T = 2 d_max B(1/n, 1/2) / (n v)``.
    """
    from scipy.special import beta

    v = _check_positive("impact_velocity", impact_velocity)
    m = _check_positive("effective_mass", effective_mass)
    k, n = contact.stiffness, contact.exponent + 1.0
    d_max = (n * m * v * v / (2.0 * k)) ** (1.0 / n)
    return d_max, k * d_max**contact.exponent, 2.0 * d_max * float(beta(1.0 / n, 0.5)) / (n * v)


def impact_response(impact_velocity: float, effective_mass: float, contact: ContactParameters,
                    *, rtol: float = 1e-10) -> ImpactResponse:
    """Integrate ``m d'' = -F_n(d, d')`` from ``d = 0, d' = v_in`` until separation.

    Parameters
    ----------
    impact_velocity : float
        Normal approach speed at first contact, m/s, > 0.
    effective_mass : float
        kg, > 0.
    contact : ContactParameters
        SI contact law.
    rtol : float
        Relative tolerance of the DOP853 integration (the state is scaled to O(1), so the
        absolute tolerance is ``rtol`` too).

    Returns
    -------
    ImpactResponse

    Notes
    -----
    Separation is the first instant the force returns to zero: at ``d = 0``, or earlier at
    ``d > 0`` where the damping term cancels the elastic one during restitution (the contact
    cannot pull). The exit velocity is ``-d'`` at that instant, evaluated through the energy
    balance ``m v_out^2/2 = m v_in^2/2 - W - k d_end^(m1+1)/(m1+1)`` with the dissipated work
    ``W`` integrated as a state: the same value, but ``1 - e`` (often below 1e-4) keeps the
    relative accuracy of ``W``. The peak force is refined on the dense output.
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import minimize_scalar

    v_in = _check_positive("impact_velocity", impact_velocity)
    m = _check_positive("effective_mass", effective_mass)
    if not (math.isfinite(rtol) and 0.0 < rtol < 1e-2):
        raise ValueError(f"rtol must be in (0, 1e-2), got {rtol!r}")
    p = contact
    # Scale by the undamped impact: x = d/d_ref, u = d'/v_in, tau = t v_in/d_ref, j = J/(m v_in),
    # w = W/(m v_in^2), so all states are O(1) and one tolerance fits every mass, speed, law.
    d_ref, _, _ = undamped_impact(v_in, m, p)
    t_ref = d_ref / v_in
    f_scale = d_ref / (m * v_in * v_in)  # force -> du/dtau

    def force(y) -> float:
        return normal_force(PYMATH, d_ref * y[0], v_in * y[1], p)

    def elastic(y) -> float:  # k d^m1, the same float operations as in normal_force
        return p.stiffness * max(d_ref * y[0], 0.0) ** p.exponent

    def rhs(_tau, y):
        f = force(y)
        a = f * f_scale
        # w: dissipated work = (force - elastic part) x rate; also right where F is clamped
        return [y[1], -a, a, (f - elastic(y)) * f_scale * y[1]]

    def at_rest(_tau, y):  # d' = 0: maximum penetration
        return y[1]

    def back_at_zero(_tau, y):  # separation at the undeformed position
        return y[0]

    def pulls(_tau, y):
        # Unclamped force divided by d^s, s = min(m1, m3): changes sign where the damping term
        # cancels the elastic one, and stays finite (> 0 while approaching) near d = 0.
        d, rate = max(d_ref * y[0], 0.0), v_in * y[1]
        s = min(p.exponent, p.indentation_exponent)
        damper = math.copysign(abs(rate) ** p.damping_exponent, rate) if rate else 0.0
        return (p.stiffness * d ** (p.exponent - s)
                + p.damping * damper * d ** (p.indentation_exponent - s))

    for event in (at_rest, back_at_zero, pulls):
        event.direction = -1.0
    back_at_zero.terminal = pulls.terminal = True
    events = [at_rest, back_at_zero] + ([pulls] if p.damping > 0.0 else [])
    sol = solve_ivp(rhs, (0.0, 1e4), [0.0, 1.0, 0.0, 0.0], method="DOP853", rtol=rtol, atol=rtol,
                    events=events, dense_output=True)
    if sol.status != 1:
        raise RuntimeError(f"impact integration did not reach separation: {sol.message}")
    tau_end = next(t[0] for t in sol.t_events[1:] if len(t))
    # Redo the last step up to the separation instead of interpolating it: the force has a kink
    # there (F ~ d^m1 or the clamp), which spoils the dense output inside the step (errors in
    # j up to ~1e-7 seen at rtol 1e-10); a step that ends on the kink is error-controlled.
    y_end = solve_ivp(rhs, (sol.t[-2], tau_end), sol.y[:, -2], method="DOP853", rtol=rtol,
                      atol=rtol).y[:, -1]
    x_max = sol.y_events[0][0][0] if len(sol.t_events[0]) else max(sol.y[0])
    # Peak force: the largest force at the solver's steps, refined on the dense output (the
    # force is flat at its maximum, so a bracketed scalar search is accurate).
    f_steps = [force(y) for y in sol.y.T]
    i = max(range(len(f_steps)), key=f_steps.__getitem__)
    lo, hi = sol.t[max(i - 1, 0)], sol.t[min(i + 1, len(sol.t) - 1)]
    best = minimize_scalar(lambda tau: -force(sol.sol(tau)), bounds=(lo, hi), method="bounded",
                           options={"xatol": 1e-12 * (hi - lo + 1.0)})
    peak = max(f_steps[i], -best.fun)
    # Exit speed from the energy balance, not from -d' (see Notes): the error of d' (~rtol)
    # would swamp 1 - e, that of W is relative to W itself.
    lost = (m * v_in * v_in * float(y_end[3])
            + elastic(y_end) * d_ref * float(y_end[0]) / (p.exponent + 1.0))
    restitution = math.sqrt(max(1.0 - 2.0 * lost / (m * v_in * v_in), 0.0))
    return ImpactResponse(
        impact_velocity=v_in, effective_mass=m, exit_velocity=restitution * v_in,
        restitution=restitution, peak_force=float(peak), max_penetration=d_ref * float(x_max),
        duration=t_ref * float(tau_end), impulse=m * v_in * float(y_end[2]), energy_lost=lost,
    )
