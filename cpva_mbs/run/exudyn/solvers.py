"""Which Exudyn solver a run uses and how its time integration is set up."""
from __future__ import annotations

import exudyn

from cpva_mbs.core.options import EXPLICIT_SOLVERS

SOLVERS = {
    "rk67": exudyn.DynamicSolverType.RK67,
    "rk44": exudyn.DynamicSolverType.RK44,
    "dopri5": exudyn.DynamicSolverType.DOPRI5,
    "generalized_alpha": exudyn.DynamicSolverType.GeneralizedAlpha,
}
"""Exudyn's solver type for each solver name."""

EXPLICIT = set(EXPLICIT_SOLVERS)  # a set: callers test membership

ORDER = {"generalized_alpha": 2, "rk44": 4, "rk67": 6, "dopri5": 5}
"""Order of accuracy of each solver (its global error falls as ``step**order``)."""


def check_solver(solver: str) -> None:
    """Raise ``ValueError`` unless ``solver`` names one of :data:`SOLVERS`."""
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; expected one of {sorted(SOLVERS)}")


def run_settings(
    solver: str,
    *,
    start_time: float,
    step: float,
    steps: int,
    output_step: float | None,
    spectral_radius: float,
    newton_tolerance: float,
) -> exudyn.SimulationSettings:
    """Exudyn's settings for ``steps`` fixed steps of ``step`` (s) from ``start_time`` (s) with
    ``solver``, headless, every coordinate sampled by the sensors each ``output_step`` (s;
    ``None``: every step); ``dopri5`` adapts its step from ``step`` on (relative and absolute
    tolerance 1e-8), ``generalized_alpha`` takes ``spectral_radius`` (-) and the modified
    Newton method's relative tolerance ``newton_tolerance`` (-)."""
    settings = exudyn.SimulationSettings()
    ti = settings.timeIntegration
    ti.startTime = start_time
    ti.endTime = start_time + steps * step
    ti.numberOfSteps = steps
    ti.verboseMode = 0
    ti.stepInformation = 0
    if solver == "dopri5":
        ti.automaticStepSize = True
        ti.initialStepSize = step
        ti.minimumStepSize = step * 1e-4
        ti.relativeTolerance = 1e-8
        ti.absoluteTolerance = 1e-8
    if solver == "generalized_alpha":
        ti.generalizedAlpha.spectralRadius = spectral_radius  # < 1 damps unresolved contact modes
        ti.newton.useModifiedNewton = True
        # 1e-6 is enough for the roller-slot model (pin gap < 0.2 nm, same results as 1e-8;
        # docs/dev/roller-slot-study.md) and halves its cost.
        ti.newton.relativeTolerance = newton_tolerance
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = output_step or step
    settings.solution.sensors.active = True
    settings.show.computationTime = False
    settings.linearSolver.solverType = exudyn.LinearSolverType.EXUdense
    return settings
