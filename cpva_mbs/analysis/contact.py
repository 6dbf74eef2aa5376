"""Roller contact diagnostics of a stored run."""
from __future__ import annotations

import numpy as np


def _finite_max(values) -> float:
    values = np.asarray(values, float)
    return float(np.max(values)) if values.size else float("nan")


def contact_summary(result, ramp_time: float) -> dict | None:
    """Roller contact diagnostics of a run (None without rollers), per roller and overall.

    Every run: the largest penetration (m; for the rolling model the contact law's deflection
    under the recovered force), lift-off (an outer contact unloaded after the ramp), the
    largest slip speed after the ramp (m/s; 0 by construction when rolling), min/max normal
    force (N). When the run recovered them (rolling model): the largest friction use
    ``max |F_t| / (mu_s F_n)`` and the largest travel toward a slot end (1 = at the end cap).
    ``model_used`` says which contact model ran (``"rolling"``, ``"penalty"``; a list when
    groups differ) and ``handover`` why and when a rolling run was handed over (or None).
    """
    rollers = sorted({k.rsplit(".", 1)[0] for k in result.extra if k.endswith(".slip_velocity")})
    if not rollers:
        return None
    after = result.diagnostics_time > ramp_time  # extra's own axis in a compact result
    per = {}
    for name in rollers:
        pen = result.extra[f"{name}.penetration"]
        slip = result.extra[f"{name}.slip_velocity"]
        force = result.extra[f"{name}.normal_force"]
        row = {
            "max_penetration_m": float(np.max(pen)),
            "min_penetration_m": float(np.min(pen[after])) if after.any() else float("nan"),
            "min_normal_force_n": float(np.min(force)),
            "max_normal_force_n": float(np.max(force)),
            "lift_off": bool(after.any() and np.min(force[after]) <= 0.0),
            "max_slip_velocity_m_s": float(np.max(np.abs(slip[after]))) if after.any() else float("nan"),
        }
        if f"{name}.friction_use" in result.extra:
            row["max_friction_use"] = _finite_max(result.extra[f"{name}.friction_use"])
            row["max_slot_travel"] = _finite_max(np.abs(result.extra[f"{name}.slot_travel"]))
        per[name] = row
    models = [m for m in (result.meta.get("contact_models") or []) if m]
    used = models[0] if len(set(models)) == 1 else (models or None)
    out = {
        "model_used": used,
        "handover": result.meta.get("handover"),
        "max_penetration_m": max(r["max_penetration_m"] for r in per.values()),
        "lift_off": any(r["lift_off"] for r in per.values()),
        "max_slip_velocity_m_s": max(r["max_slip_velocity_m_s"] for r in per.values()),
        "min_normal_force_n": min(r["min_normal_force_n"] for r in per.values()),
        "rollers": per,
    }
    if any("max_friction_use" in r for r in per.values()):
        out["max_friction_use"] = max(r.get("max_friction_use", 0.0) for r in per.values())
        out["max_slot_travel"] = max(r.get("max_slot_travel", 0.0) for r in per.values())
    return out
