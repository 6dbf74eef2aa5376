"""Exudyn's linearisation of a built tree: ``ComputeLinearizedSystem`` about the tree's initial
state, in the tree's own (joint) coordinates.

The model side (which speed, every pendulum on its own coordinate, the map to the analytic
coordinates) is in :mod:`cpva_mbs.analysis.linear.whole_model`; only the Exudyn calls are here.
"""
from __future__ import annotations

import exudyn
import numpy as np
from exudyn.solver import ComputeLinearizedSystem

from cpva_mbs.run.exudyn.assembly import build_system
from cpva_mbs.mechanics import TreeSystem

__all__ = ["linearize_tree"]


def linearize_tree(tree: TreeSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linearise the equations of motion of ``tree`` about its initial state.

    Exudyn differentiates the assembled equations numerically (forces, including the symbolic
    user functions, and the mass matrix) about the initial coordinates and velocities.

    Parameters
    ----------
    tree : TreeSystem
        The system, built as one kinematic tree (no split, no elimination).

    Returns
    -------
    M, K, D : ndarray, shape (n, n)
        Mass (kg m^2, kg), stiffness (N m/rad, N/m) and damping (N m s/rad, N s/m) matrices
        in the tree's coordinates.
    """
    container, mbs, _handles = build_system(tree)
    exudyn.config.printToConsole = False  # it prints its progress; our stdout belongs to the caller
    try:
        m_tree, k_tree, d_tree = ComputeLinearizedSystem(mbs, exudyn.SimulationSettings())
    finally:
        exudyn.config.printToConsole = True
    del container
    return np.asarray(m_tree), np.asarray(k_tree), np.asarray(d_tree)
