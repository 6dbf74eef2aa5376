"""Independent reference: point-mass pendula on a rigid, damped rotor under an engine-order
torque referred to the rotor's own angle, integrated with SciPy in that angle, with its own
order tracking.

Written from the Lagrangian of docs/theory.md §2 with no code from cpva_mbs. Rotor angle theta
(0 at t = 0), swing angles phi_k relative to the rotor:

    rotor:    M00 th'' + sum M0k ph_k'' = T + sum m r rho (2 th' + ph_k') ph_k' sin ph_k - c0 th'
    pendulum: M0k th'' + Mkk ph_k''     = -m r rho th'^2 sin ph_k - c_k ph_k'
    M00 = J + sum m (r^2 + rho^2 + 2 r rho cos ph),  M0k = m (rho^2 + r rho cos ph),  Mkk = m rho^2
    T = s(t) sum_i T_i sin(n_i theta),  s = z^2 (3 - 2 z), z = clip(t / ramp_time, 0, 1)

The state (t, th', ph_k, ph_k') is integrated over theta (d/dtheta = (d/dt) / th'), so the
solution is sampled directly on a uniform angle grid: the order amplitudes come from a DFT in
theta, no resampling of a time history.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def _accelerations(J, c0, pendula, orders, amplitudes, ramp_time, t, theta, w, ph, ph_d):
    """(th'', ph'') at one state; ``pendula`` rows: (m, r, rho, c)."""
    m, r, rho, c = (np.array([p[i] for p in pendula], float) for i in range(4)) if pendula else (np.zeros(0),) * 4
    z = min(max(t / ramp_time, 0.0), 1.0)
    torque = z * z * (3.0 - 2.0 * z) * sum(a * math.sin(n * theta) for n, a in zip(orders, amplitudes))
    cos, sin = np.cos(ph), np.sin(ph)
    m00 = J + np.sum(m * (r**2 + rho**2 + 2 * r * rho * cos))
    m0k = m * (rho**2 + r * rho * cos)
    mkk = m * rho**2
    f0 = torque + np.sum(m * r * rho * (2 * w + ph_d) * ph_d * sin) - c0 * w
    fk = -m * r * rho * w**2 * sin - c * ph_d
    th_dd = (f0 - np.sum(m0k * fk / mkk)) / (m00 - np.sum(m0k**2 / mkk)) if len(m) else f0 / m00
    return th_dd, (fk - m0k * th_dd) / mkk if len(m) else np.zeros(0)


def angle_orders(J, c0, speed, pendula, orders, amplitudes, ramp_time, end_time, track_orders, steady_from,
                 base_order, base_periods=None, samples_per_period=64, rtol=1e-10):
    """Integrate from rest of the swings at ``speed`` (rad/s) until ``end_time`` (s) and track
    ``track_orders`` of the rotor acceleration over the last ``base_periods`` base periods
    (2 pi / base_order rad each) of the angle before it; by default as many as the angle turns
    through after ``steady_from`` (s). ``pendula``: rows (mass kg, pivot radius m, length m,
    damping N m s/rad).

    Returns
    -------
    amplitudes : dict
        ``{order: single-sided amplitude, rad/s^2}``.
    mean_speed : float
        Angle turned over the window's duration, rad/s.
    base_periods : int
    """
    n = len(pendula)

    def rhs(theta, y):
        t, w, ph, ph_d = y[0], y[1], y[2:2 + n], y[2 + n:]
        th_dd, ph_dd = _accelerations(J, c0, pendula, orders, amplitudes, ramp_time, t, theta, w, ph, ph_d)
        return np.concatenate(([1.0 / w, th_dd / w], ph_d / w, ph_dd / w))

    def reached_end(theta, y):
        return y[0] - end_time

    def reached_start(theta, y):
        return y[0] - steady_from

    reached_end.terminal = True
    y0 = np.concatenate(([0.0, speed], np.zeros(2 * n)))
    span = speed * end_time * 1.5 + 10.0
    sol = solve_ivp(rhs, (0.0, span), y0, method="DOP853", rtol=rtol, atol=rtol * 1e-3, dense_output=True,
                    events=(reached_end, reached_start))
    assert sol.status == 1, sol.message  # stopped at end_time
    theta_end, theta_start = float(sol.t_events[0][0]), float(sol.t_events[1][0])
    if base_periods is None:
        base_periods = int(math.floor((theta_end - theta_start) * base_order / (2.0 * math.pi)))
    width = base_periods * 2.0 * math.pi / base_order
    m_samples = base_periods * samples_per_period
    theta = theta_end - width + np.arange(m_samples) * width / m_samples
    states = sol.sol(theta)
    acc = np.array([_accelerations(J, c0, pendula, orders, amplitudes, ramp_time, y[0], th, y[1], y[2:2 + n],
                                   y[2 + n:])[0] for th, y in zip(theta, states.T)])
    out = {o: float(2.0 / m_samples * abs(np.sum(acc * np.exp(-1j * o * theta)))) for o in track_orders}
    t0 = float(sol.sol(theta_end - width)[0])
    return out, width / (end_time - t0), base_periods
