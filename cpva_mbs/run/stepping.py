"""How a model is stepped, from the model alone: the solver it runs with, its default fixed
step and the top of its analysis band. Below :mod:`cpva_mbs.run.simulate` and
:mod:`cpva_mbs.run.guards`, which both need these before anything runs."""
from __future__ import annotations

import math

from cpva_mbs.model.spec import Model
from cpva_mbs.core.units import rpm_to_rad_s

DEFAULT_SOLVER = "rk67"
STEPS_PER_PERIOD = 24
"""Default resolution: fixed steps of the 6th-order Runge-Kutta RK67 per period of the highest
order of motion. Measured on the paper's order-1 PM case (40 s) against DOP853 at rtol 1e-11:
the tiny order-1 residual (0.1268 rad/s^2 of 95) is within 0.1 % at 2.5e-3 s (0.22 s wall),
where RK44 needs 1e-3 s (0.47 %, 0.36 s); %Att moves by < 0.01 points when the step is halved
(benchmarks/bench_point_mass.py)."""

_NICE = (1.0, 1.25, 2.0, 2.5, 4.0, 5.0)


def default_step(model: Model) -> float:
    """Fixed step (s): the period of the model's highest order divided by
    :data:`STEPS_PER_PERIOD`, bounded by every absorber group's ``max_step``, by a transient
    torque's shortest segment (:meth:`TransientTorque.max_step`) and by a stiff
    rotor's explicit stability limit (``rotor.stable_step(solver)``, e.g. a driveline's crank
    shafts), rounded down to 1, 1.25, 2, 2.5, 4 or 5 x 10^k s. A run-up is resolved at the
    highest speed it reaches."""
    speed = model.speed
    if getattr(model, "run_up", None) is not None:
        speed = rpm_to_rad_s(max(model.run_up.start_rpm, model.run_up.end_rpm))
    period = 2.0 * math.pi / (speed * model.highest_order())
    raw = period / STEPS_PER_PERIOD
    for group in model.absorbers:
        bound = group.max_step(speed, tuple(model.excitation.orders))
        if bound is not None:
            raw = min(raw, bound)
    transient = model.excitation.transient
    if transient is not None and transient.max_step() is not None:  # resolve a torque step or pulse
        raw = min(raw, transient.max_step())
    stable = model.rotor.stable_step(model_solver(model))  # stiff rotors (a driveline's crank shafts)
    if stable is not None:
        raw = min(raw, stable)
    exponent = math.floor(math.log10(raw))
    best = 10.0**exponent
    for mantissa in _NICE:
        candidate = mantissa * 10.0**exponent
        if candidate <= raw * (1 + 1e-12):
            best = candidate
    return best


def model_solver(model: Model) -> str:
    """The solver a model runs with: ``simulation.solver``, else its absorbers' preferred
    solver, else :data:`DEFAULT_SOLVER`."""
    preferred = [g.preferred_solver for g in model.absorbers if g.preferred_solver]
    return model.simulation.solver or (preferred[0] if preferred else DEFAULT_SOLVER)


def default_band_max_order(model: Model) -> float:
    """Highest order in the attenuation index: ``analysis.band_max_order`` or 4 x the highest
    excitation order (covers the 2nd/4th-order harmonics circular pendula generate)."""
    if model.analysis.band_max_order is not None:
        return model.analysis.band_max_order
    return 4.0 * max(model.excitation.orders, default=1.0)
