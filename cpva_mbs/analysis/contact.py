"""Roller contact diagnostics of a stored run."""
from __future__ import annotations

import numpy as np


def contact_summary(result, ramp_time: float) -> dict | None:
    """Roller contact diagnostics of a run (None without rollers): the largest penetration
    (m), lift-off (an outer contact unloaded after the ramp), the largest slip speed after the
    ramp (m/s), per roller and overall."""
    rollers = sorted({k.rsplit(".", 1)[0] for k in result.extra if k.endswith(".slip_velocity")})
    if not rollers:
        return None
    after = result.time > ramp_time
    per = {}
    for name in rollers:
        pen = result.extra[f"{name}.penetration"]
        slip = result.extra[f"{name}.slip_velocity"]
        force = result.extra[f"{name}.normal_force"]
        per[name] = {
            "max_penetration_m": float(np.max(pen)),
            "min_penetration_m": float(np.min(pen[after])) if after.any() else float("nan"),
            "max_normal_force_n": float(np.max(force)),
            "lift_off": bool(after.any() and np.min(pen[after]) <= 0.0),
            "max_slip_velocity_m_s": float(np.max(np.abs(slip[after]))) if after.any() else float("nan"),
        }
    return {
        "max_penetration_m": max(r["max_penetration_m"] for r in per.values()),
        "lift_off": any(r["lift_off"] for r in per.values()),
        "max_slip_velocity_m_s": max(r["max_slip_velocity_m_s"] for r in per.values()),
        "rollers": per,
    }
