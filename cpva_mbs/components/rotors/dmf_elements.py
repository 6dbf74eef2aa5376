"""Arc-spring elements of a dual-mass flywheel (pure kernels; docs/theory.md §6-7).

All functions act on the DMF's relative angle x = theta_secondary - theta_primary (rad) and
return the torque on the relative coordinate (N m; positive x is resisted by negative torque).
Characteristics are odd: T(-x) = -T(x).

* :func:`stage_torque` -- multistage stiffness, continuous piecewise-linear.
* :func:`stage_level` -- a per-stage value (hysteresis torque), blended smoothly over
  +-``blend`` around each stage limit so the torque never jumps.
* Hysteresis as an elastic-plastic (play) element: a stick spring of width ``w`` in series
  with a slider of level T_h. Its anchor a moves only when |x - a| would exceed w
  (:func:`play_update`, once per time step); the torque is -T_h clamp((x - a)/w, -1, 1)
  (:func:`hysteresis_torque`). At a reversal the element sticks (torque changes over 2w of
  travel at stiffness T_h/w), then slips at T_h: the loop of a sinusoid of amplitude X encloses
  4 T_h (X - w).
* :func:`end_stop_torque` -- a stiff penalty beyond ``max_angle``.
"""
from __future__ import annotations

from typing import Sequence

from cpva_mbs.core.xmath import cubic_step


def _check(values: Sequence[float], limits: Sequence[float]) -> None:
    if len(values) != len(limits) + 1:
        raise ValueError(f"{len(values)} stage values need {len(values) - 1} stage limits, got {len(limits)}")
    if any(b <= a for a, b in zip(limits, limits[1:])) or (limits and limits[0] <= 0):
        raise ValueError(f"stage limits must be positive and increasing, got {list(limits)}")


def stage_torque(xm, x, stiffnesses: Sequence[float], limits: Sequence[float]):
    """Spring torque (N m) of stage stiffnesses k_i (N m/rad) switching at |x| = limits (rad):
    continuous, piecewise linear, odd."""
    _check(stiffnesses, limits)
    ax = xm.abs(x)
    torque = stiffnesses[0] * ax
    for k_prev, k_next, limit in zip(stiffnesses, stiffnesses[1:], limits):
        torque = torque + (k_next - k_prev) * xm.maximum(ax - limit, xm.real(0.0))
    return -xm.sign(x) * torque


def stage_level(xm, x, levels: Sequence[float], limits: Sequence[float], blend: float):
    """Per-stage value (e.g. hysteresis torque, N m) at |x|, blended by a cubic step over
    |x| in [limit - blend, limit + blend] (rad)."""
    _check(levels, limits)
    ax = xm.abs(x)
    value = xm.real(levels[0]) if len(levels) > 1 else levels[0]
    for lo, hi, limit in zip(levels, levels[1:], limits):
        value = value + cubic_step(xm, ax, limit - blend, xm.real(0.0), limit + blend, xm.real(hi - lo))
    return value


def play_update(x: float, anchor: float, width: float) -> float:
    """New anchor of the play operator after the relative angle reached x (rad)."""
    return min(max(anchor, x - width), x + width)


def hysteresis_torque(xm, x, anchor, level, width: float):
    """Torque (N m) of the stick-slip hysteresis element: -level * clamp((x - anchor)/width)."""
    z = xm.minimum(xm.maximum((x - anchor) * (1.0 / width), xm.real(-1.0)), xm.real(1.0))
    return -level * z


def end_stop_torque(xm, x, max_angle: float, stiffness: float):
    """Penalty torque (N m) resisting |x| > max_angle (rad) with ``stiffness`` (N m/rad)."""
    return -xm.sign(x) * stiffness * xm.maximum(xm.abs(x) - max_angle, xm.real(0.0))
