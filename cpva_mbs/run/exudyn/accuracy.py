"""How accurate a solver is at a given step: the relative period error of an undamped
oscillator, measured with Exudyn (:func:`period_error`)."""
from __future__ import annotations

import functools
import math

import exudyn
import numpy as np
from exudyn import itemInterface as eii

from cpva_mbs.run.exudyn.solvers import ORDER, SOLVERS
from cpva_mbs.core.options import SPECTRAL_RADIUS

__all__ = ["MAX_PERIOD_STEPS", "period_error"]

MAX_PERIOD_STEPS = 200_000
"""Steps :func:`period_error` integrates at most (a few tenths of a second)."""


@functools.lru_cache(maxsize=256)
def period_error(solver: str, omega_h: float, spectral_radius: float = SPECTRAL_RADIUS, periods: int = 200) -> float:
    """Relative period error of ``solver`` at fixed step on the undamped oscillator
    ``x'' = -omega^2 x`` with ``omega h = omega_h``: ``T_numerical / T - 1`` (> 0: the
    numerical swing is slower, i.e. a pendulum is detuned toward a lower order).

    Measured, not assumed: Exudyn integrates the oscillator for ``periods`` periods (with
    the settings :func:`~cpva_mbs.run.exudyn.run.solve` uses) and the phase of the final
    state gives the frequency. For generalized-alpha the result is close to ``(omega h)^2/12``; for RK67 it is of
    order ``(omega h)^6`` and often below round-off (then 0 within ~1e-14).
    """
    if not omega_h > 0:
        raise ValueError(f"omega_h must be > 0, got {omega_h!r}")
    if 2.0 * math.pi * periods / omega_h > MAX_PERIOD_STEPS:
        # a very fine step (a slow rotor, a short torque pulse): measure at the finest step the
        # budget allows and scale by the method's order (the error falls as (omega h)^order)
        coarsest = 2.0 * math.pi * periods / MAX_PERIOD_STEPS
        return period_error(solver, coarsest, spectral_radius, periods) * (omega_h / coarsest) ** ORDER.get(solver, 2)
    container = exudyn.SystemContainer()
    mbs = container.AddSystem()
    node = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[1.0],
                                           initialCoordinates_t=[0.0], numberOfODE2Coordinates=1))
    mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[node], massMatrix=np.eye(1), stiffnessMatrix=np.eye(1),
                                        dampingMatrix=np.zeros((1, 1)), forceVector=[0.0],
                                        visualization={"show": False, "color": [-1.0] * 4, "triangleMesh": [],
                                                       "showNodes": False, "graphicsDataUserFunction": 0}))
    mbs.Assemble()
    # keep the expected phase drift below ~1 rad so that the wrapped phase is unambiguous
    guess = max(omega_h**2 / 12.0 if solver == "generalized_alpha" else omega_h**4, 1e-300)
    periods = int(min(periods, max(2, 0.15 / guess)))
    steps = int(math.ceil(periods * 2.0 * math.pi / omega_h))
    settings = exudyn.SimulationSettings()
    ti = settings.timeIntegration
    ti.numberOfSteps = steps
    ti.endTime = steps * omega_h  # omega = 1
    ti.verboseMode = 0
    ti.stepInformation = 0
    if solver == "generalized_alpha":
        ti.generalizedAlpha.spectralRadius = spectral_radius
        ti.newton.useModifiedNewton = True
    settings.solution.file.write = False
    settings.solution.sensors.active = False
    settings.linearSolver.solverType = exudyn.LinearSolverType.EXUdense
    exudyn.config.printToConsole = False
    try:
        mbs.SolveDynamic(settings, solverType=SOLVERS[solver], showHints=False)
    finally:
        exudyn.config.printToConsole = True
    x = mbs.systemData.GetODE2Coordinates()[0]
    v = mbs.systemData.GetODE2Coordinates_t()[0]
    phase = math.atan2(-v, x)  # numerical phase omega_num t, wrapped
    exact = ti.endTime
    drift = (phase - exact + math.pi) % (2.0 * math.pi) - math.pi  # omega_num t - omega t
    del container
    return -drift / (exact + drift)
