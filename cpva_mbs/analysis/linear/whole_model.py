"""Linear analysis of a whole model: analytic matrices from the plug-ins' linear models, and
Exudyn's linearisation of the built multibody system, cross-checked against each other.

Coordinates of the analytic system (:mod:`cpva_mbs.model.linear`): absolute angles of the
rotor bodies (``"rotor"``; ``"DMF primary"``, ``"DMF secondary"``; a driveline's every lumped
body, e.g. ``"I3 crank 1"``, ``"I8+I9 DMF secondary"``) then one swing coordinate per
pendulum (``"pendulum k swing"``); :attr:`LinearSystem.dof_descriptions` explains each. The
simulated tree uses relative joint angles (a DMF's secondary is the relative angle); the map
between them is linear and built from the rotor's channels.

The Exudyn calls themselves are in :mod:`cpva_mbs.run.exudyn.linearize`; this module prepares the
model and maps the result (pure numpy).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from cpva_mbs.analysis.linear.campbell_diagram import Campbell, campbell
from cpva_mbs.analysis.linear.modes import Modes, natural_frequencies
from cpva_mbs.analysis.linear.response import FrequencyResponse, forced_response
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.model.linear import LinearSystem, linear_matrices
from cpva_mbs.model.spec import Model
from cpva_mbs.run.assembly import build_tree


def _parts(model: Model):
    return model.rotor.linear_model(), [group.linear_model() for group in model.absorbers]


def linear_system(model: Model, speed: float | None = None) -> LinearSystem:
    """Analytic M, C, K of ``model`` about steady rotation at ``speed`` (rad/s; default the
    model's speed), with the coordinates named and described per morphology (its
    ``linear_coordinate`` and ``swing_unit``: the tree's ``swing`` channels)."""
    rotor, pendula = _parts(model)
    system = linear_matrices(rotor, pendula, model.speed if speed is None else speed)
    carrier = system.dof_names[system.carrier_index]
    for g, (group, indices) in enumerate(zip(model.absorbers, system.pendulum_groups)):  # from 0, as absorbers.<g>
        what, unit = group.linear_coordinate, group.swing_unit
        for j, i in enumerate(indices, start=1):
            system.dof_descriptions[i] = (
                f"{system.dof_names[i]}: {group.morphology} group {g}, pendulum {j} of {len(indices)}: {what} "
                f"relative to the carrier ({carrier}), {unit} (linear order {pendula[g].tuned_order:.4g})")
    return system


def default_orders(model: Model) -> tuple[float, ...]:
    """Order lines of a Campbell diagram: the excitation's orders, else the main orders of the
    rotor's own engine (``Rotor.engine_orders``: a driveline's half cylinder count and its
    double, 2 and 4 for four cylinders), else 1 and 2."""
    if model.excitation.orders:
        return tuple(model.excitation.orders)
    orders = model.rotor.engine_orders()
    if orders is not None:
        return tuple(orders)
    return (1.0, 2.0)


def model_modes(model: Model, speed: float | None = None) -> Modes:
    """Natural frequencies (Hz, ascending, rigid-body mode 0) and mode shapes."""
    return natural_frequencies(linear_system(model, speed))


def model_campbell(model: Model, speeds_rpm, orders=None) -> Campbell:
    """Natural frequencies over ``speeds_rpm`` with the excitation's order lines."""
    rotor, pendula = _parts(model)
    orders = tuple(orders) if orders is not None else default_orders(model)
    return campbell(rotor, pendula, speeds_rpm, orders=orders)


def model_forced_response(model: Model, frequencies_rad_s, *, speed: float | None = None, torque: float = 1.0) -> FrequencyResponse:
    """Complex response per ``torque`` (N m) on the excited inertia at fixed speed."""
    return forced_response(linear_system(model, speed), np.asarray(frequencies_rad_s, float), torque=torque)


@dataclass
class ExudynLinearization:
    """Exudyn's ``ComputeLinearizedSystem`` of the built model at steady rotation, in the
    tree's coordinates (``M_tree``...) and mapped to the analytic coordinates (``M``...)."""

    M_tree: np.ndarray
    K_tree: np.ndarray
    D_tree: np.ndarray
    transform: np.ndarray
    """P with analytic = P @ tree coordinates."""
    M: np.ndarray
    K: np.ndarray
    D: np.ndarray
    dof_names: list


def linearization_model(model: Model, speed: float | None = None) -> Model:
    """The model as it is linearised: at rotor speed ``speed`` (rad/s; default the model's,
    and a rotor with an initial speed of its own, a driveline, also starts from it) with every
    pendulum on its own coordinate, as the analytic model has them."""
    if speed is not None or model.rotor.own_initial_speed:
        model = replace(model, rotor=model.rotor.at_speed(model.speed if speed is None else speed))
    return replace(model, absorbers=tuple(g.with_every_pendulum() for g in model.absorbers))


def coordinate_map(model: Model, tree: TreeSystem) -> tuple[list, np.ndarray]:
    """Names of the analytic coordinates and the matrix P with analytic = P @ tree coordinates,
    from the rotor's channels and the tree's ``swing`` channels (each channel is a linear
    combination of tree coordinates)."""
    rotor_channels = model.rotor.linear_channels()
    names = list(rotor_channels) + list(tree.groups.get("swing", []))
    n = tree.size
    if len(names) != n:
        raise ValueError(f"cannot map {n} tree coordinates to {len(names)} analytic ones (virtual coordinates, "
                         "e.g. a driveline governor's integrator, are not in the linear model: linearise without them)")
    transform = np.zeros((len(names), n))
    for row, name in enumerate(names):
        for index, coefficient in tree.channels[name].terms:
            transform[row, index] += coefficient
    return names, transform


def exudyn_linearization(model: Model, speed: float | None = None) -> ExudynLinearization:
    """Linearise the Exudyn model at zero swing and rotor speed ``speed`` (rad/s).

    Exudyn differentiates the assembled equations numerically (forces, including the
    symbolic user functions, and the mass matrix) about the initial state
    (:func:`cpva_mbs.run.exudyn.linearize.linearize_tree`); the matrices are then mapped to the
    analytic coordinates, ``M = P^-T M_tree P^-1`` (same for K, D).
    """
    # lazy, as simulate.run does: the Exudyn adapter loads only when a model is linearised by it,
    # not for the analytic analyses above (the CLI's ``linear`` command)
    from cpva_mbs.run.exudyn.linearize import linearize_tree

    model = linearization_model(model, speed)
    tree = build_tree(model)
    names, transform = coordinate_map(model, tree)
    m_tree, k_tree, d_tree = linearize_tree(tree)
    inverse = np.linalg.inv(transform)
    mapped = [inverse.T @ a @ inverse for a in (m_tree, k_tree, d_tree)]
    return ExudynLinearization(m_tree, k_tree, d_tree, transform, *mapped, names)
