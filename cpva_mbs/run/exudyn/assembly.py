"""A :class:`cpva_mbs.mechanics.TreeSystem` as Exudyn items: one ``ObjectKinematicTree`` (or,
from :data:`SYMBOLIC_MAX_SIZE` coordinates on with the implicit solver, several tied together:
:mod:`cpva_mbs.run.exudyn.partition`), or one ODE solved for its accelerations
(:mod:`cpva_mbs.run.exudyn.reduced`), with its force functions, pin joints and sensors.
"""
from __future__ import annotations

import math

import exudyn
import numpy as np
from exudyn import itemInterface as eii

from cpva_mbs.run.exudyn.symbolic import SYMBOLIC, record_vector_function
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.core.xmath import PYMATH

__all__ = ["SYMBOLIC_MAX_SIZE", "build_system"]

_JOINTS = {
    "revolute_z": exudyn.JointType.RevoluteZ,
    "prismatic_x": exudyn.JointType.PrismaticX,
    "prismatic_y": exudyn.JointType.PrismaticY,
}

SYMBOLIC_MAX_SIZE = 8
"""In Exudyn 1.13.6 any operation on a symbolic vector of 8 or more entries aborts the process
(``free(): invalid pointer``, measured), so a tree of this many coordinates either is split
into trees of fewer (implicit solver: :func:`build_system` with ``split``; symbolic force
functions) or gets a Python force function (same kernels, plain-Python backend; explicit
solvers, which refuse the split's constraints)."""

_HIDDEN = {"show": False, "color": [-1.0] * 4, "triangleMesh": [], "showNodes": False, "graphicsDataUserFunction": 0}
"""Visualization of an ``ObjectGenericODE2`` that is never drawn."""


def build_system(tree: TreeSystem, *, split: bool = False, eliminate: bool = False):
    """Create the Exudyn ``SystemContainer`` and ``MainSystem`` for ``tree``.

    With ``split`` and at least :data:`SYMBOLIC_MAX_SIZE` coordinates, the tree is built as
    several kinematic trees of fewer coordinates (:mod:`cpva_mbs.run.exudyn.partition`), each
    with a symbolic force function, the trunk copies tied to the trunk by coordinate
    constraints (implicit solver only); otherwise as one tree, with a Python force function
    from :data:`SYMBOLIC_MAX_SIZE` coordinates on. With ``eliminate`` and an eligible tree
    (:func:`cpva_mbs.run.exudyn.reduced.eligible`), as one ODE solved for its
    accelerations.

    Returns ``(system_container, mbs, handles)``; ``handles`` keeps the symbolic user function
    and the sensor indices alive; ``handles["layout"][i] = (node, local index)`` locates
    original coordinate ``i``.
    """
    container = exudyn.SystemContainer()
    mbs = container.AddSystem()
    layout = _partition(tree) if split else None
    # event bodies have no recorded form: their trees always take the compiled right-hand side
    python_forces = (tree.size >= SYMBOLIC_MAX_SIZE or bool(tree.event_bodies)) and layout is None
    handles: dict = {"partition": layout, "python_forces": python_forces,
                     "state_symbols": _bind_states(tree, python_forces), "eliminated": False}
    if _eliminates(tree, eliminate and layout is None, python_forces):
        nodes, objects, where = _build_eliminated(mbs, tree, python_forces, handles)
    elif tree.event_bodies:
        raise ValueError("a model with contact-event pendula (contact_model = 'events') runs as one explicit ODE: "
                         "it needs an explicit solver (rk44, rk67) and a rigid or DMF rotor")
    elif layout is None:
        nodes, objects, where = _build_tree(mbs, tree, python_forces, handles)
    else:
        nodes, objects, where = _build_split(mbs, tree, layout, handles)
    handles["nodes"], handles["objects"], handles["layout"] = nodes, objects, where
    _add_pins(mbs, tree.pins, objects, where)
    handles["sensors"] = [_add_sensors(mbs, node) for node in nodes]
    mbs.Assemble()
    # Position of every original coordinate in the system's ODE2 vector (pre-step function).
    handles["ode2_index"] = [mbs.GetNodeODE2Index(nodes[p]) + j for p, j in where]
    return container, mbs, handles


def _partition(tree: TreeSystem):
    """``tree`` partitioned into kinematic trees of fewer than :data:`SYMBOLIC_MAX_SIZE`
    coordinates, or ``None`` when it has fewer already."""
    if tree.size < SYMBOLIC_MAX_SIZE:
        return None
    from cpva_mbs.run.exudyn.partition import partition

    return partition(tree, SYMBOLIC_MAX_SIZE - 1)


def _bind_states(tree: TreeSystem, python_forces: bool) -> dict:
    """Set each discrete state's ``current`` to what the force functions read: a named
    symbolic variable (recorded expressions; the pre-step function sets it), or with
    ``python_forces`` a plain float read at call time. Returns ``{name: symbol}`` (empty
    with ``python_forces``)."""
    symbols = {}
    if python_forces:
        for state in tree.states:
            state.current = float(state.initial)
        return symbols
    was_recording = exudyn.symbolic.GetRecording()
    exudyn.symbolic.SetRecording(True)
    for state in tree.states:
        symbols[state.name] = exudyn.symbolic.Real(f"state_{state.name}", float(state.initial))
        state.current = symbols[state.name]
    exudyn.symbolic.SetRecording(was_recording)
    return symbols


def _eliminates(tree: TreeSystem, eliminate: bool, python_forces: bool) -> bool:
    """Whether ``tree`` is built as one ODE solved for its accelerations."""
    if not eliminate:
        return False
    from cpva_mbs.run.exudyn.reduced import eligible

    # no symbolic form from SYMBOLIC_MAX_SIZE coordinates on: the NumPy right-hand side
    return eligible(tree, None if python_forces else SYMBOLIC_MAX_SIZE)


def _new_node(mbs, links) -> int:
    """A ``NodeGenericODE2`` for ``links`` at their initial coordinates and rates."""
    n = len(links)
    return mbs.AddNode(
        eii.NodeGenericODE2(
            referenceCoordinates=[0.0] * n,
            initialCoordinates=[link.q0 for link in links],
            initialCoordinates_t=[link.v0 for link in links],
            numberOfODE2Coordinates=n,
        )
    )


def _build_eliminated(mbs, tree: TreeSystem, python_forces: bool, handles: dict):
    """``tree`` as one ODE; ``(nodes, objects, layout)``."""
    node, obj, recorded = _add_eliminated_ode(mbs, tree, python=python_forces)
    handles.update(node=node, object=obj, user_function=recorded, eliminated=True)
    return [node], [obj], [(0, i) for i in range(tree.size)]


def _build_tree(mbs, tree: TreeSystem, python_forces: bool, handles: dict):
    """``tree`` as one kinematic tree with its force function and pose bodies;
    ``(nodes, objects, layout)``."""
    n, links = tree.size, tree.links
    node, kt = _add_kinematic_tree(mbs, links, [link.parent for link in links])
    handles["node"], handles["object"] = node, kt
    if (tree.forces or tree.bodies) and python_forces:

        def python_force(mbs_, t, item_number, q, q_t):
            return tree.generalised_forces(PYMATH, t, q, q_t)

        mbs.SetObjectParameter(kt, "forceUserFunction", python_force)
        handles["user_function"] = python_force
    elif tree.forces or tree.bodies:
        recorded = record_vector_function(
            mbs, kt, "forceUserFunction", lambda t, q, q_t: tree.generalised_forces(SYMBOLIC, t, q, q_t), n
        )
        mbs.SetObjectParameter(kt, "forceUserFunction", recorded.function)
        handles["user_function"] = recorded
    if tree.bodies:
        handles["pose_bodies"] = _add_pose_bodies(mbs, node, tree.bodies, n, {i: i for i in range(n)})
    return [node], [kt], [(0, i) for i in range(n)]


def _build_split(mbs, tree: TreeSystem, layout, handles: dict):
    """``tree`` as the kinematic trees of ``layout`` (:func:`cpva_mbs.run.exudyn.partition.partition`),
    each with its symbolic force function and pose bodies, the trunk copies tied to the trunk;
    ``(nodes, objects, layout)``."""
    nodes, objects, recorded_functions, pose_objects = [], [], [], []
    trunk = set(layout.trunk)
    for p, part in enumerate(layout.parts):
        node, kt = _add_part_tree(mbs, tree.links, part, trunk if p > 0 else ())
        nodes.append(node)
        objects.append(kt)
        size = len(part.members)
        if part.kernels or part.bodies:
            recorded_functions.append(_add_part_forces(mbs, kt, part, size))
        if part.bodies:
            pose_objects.append(_add_pose_bodies(mbs, node, part.bodies, size, part.local))
        if p > 0:
            _tie_trunk_copies(mbs, layout, part, nodes[0], node)
    handles["node"], handles["object"] = nodes[0], objects[0]
    handles["user_function"] = recorded_functions
    handles["pose_bodies"] = pose_objects
    return nodes, objects, [layout.home(i) for i in range(tree.size)]


def _add_part_tree(mbs, links, part, trunk):
    """The kinematic tree of one part of a split tree (its members in local coordinates); the
    ``trunk`` links in it are copies (no mass, inertia or damping)."""
    part_links = [links[i] for i in part.members]
    parents = [part.local[links[i].parent] if links[i].parent >= 0 else -1 for i in part.members]
    return _add_kinematic_tree(mbs, part_links, parents, {part.local[i] for i in trunk})


def _add_part_forces(mbs, kt: int, part, size: int):
    """The recorded symbolic force function of one part of a split tree (its kernels and pose
    bodies, in the part's local coordinates) on its kinematic tree ``kt``."""

    def part_forces(t, q, q_t):
        qv, vv = _LocalView(q, part.local), _LocalView(q_t, part.local)
        total: list = [SYMBOLIC.real(0.0)] * size
        for kernel in part.kernels:
            for index, value in kernel(SYMBOLIC, t, qv, vv):
                total[part.local[index]] = total[part.local[index]] + value
        for body in part.bodies:
            for index, value in body.forces(SYMBOLIC, t, qv, vv):
                total[part.local[index]] = total[part.local[index]] + value
        return total

    recorded = record_vector_function(mbs, kt, "forceUserFunction", part_forces, size)
    mbs.SetObjectParameter(kt, "forceUserFunction", recorded.function)
    return recorded


def _tie_trunk_copies(mbs, layout, part, trunk_node: int, node: int) -> None:
    """The trunk copies of ``part`` (on ``node``) follow the trunk: q_copy - q_trunk = 0."""
    for i in layout.trunk:
        markers = [mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nd, coordinate=j))
                   for nd, j in ((trunk_node, layout.parts[0].local[i]), (node, part.local[i]))]
        mbs.AddObject(eii.ObjectConnectorCoordinate(
            markerNumbers=markers, visualization={"show": False, "drawSize": -1.0, "color": [-1.0] * 4}))


def _add_pins(mbs, pins, objects: list, where: list) -> None:
    """One in-plane ``ObjectJointGeneric`` per pin between its two links' points."""
    for pin in pins:
        markers = [
            mbs.AddMarker(eii.MarkerKinematicTreeRigid(objectNumber=objects[where[link][0]], linkNumber=where[link][1],
                                                       localPosition=[p[0], p[1], 0.0]))
            for link, p in ((pin.link_a, pin.point_a), (pin.link_b, pin.point_b))
        ]
        # Only in-plane x and y: the other axes hold identically in a planar tree and
        # would make the constraint jacobian singular.
        mbs.AddObject(
            eii.ObjectJointGeneric(
                markerNumbers=markers,
                constrainedAxes=[1, 1, 0, 0, 0, 0],
                visualization={"show": False, "axesRadius": 0.001, "axesLength": 0.002, "color": [-1.0] * 4},
            )
        )


def _add_sensors(mbs, node: int) -> list:
    """Sensors storing ``node``'s coordinates, rates and accelerations at every output step."""
    return [
        mbs.AddSensor(eii.SensorNode(nodeNumber=node, outputVariableType=kind, storeInternal=True))
        for kind in (
            exudyn.OutputVariableType.Coordinates,
            exudyn.OutputVariableType.Coordinates_t,
            exudyn.OutputVariableType.Coordinates_tt,
        )
    ]


def _add_kinematic_tree(mbs, links, parents, copies=()):
    """One ``NodeGenericODE2`` and ``ObjectKinematicTree`` for ``links`` (local ``parents``);
    the links in ``copies`` are trunk copies of a split tree: no mass, inertia or damping."""
    n = len(links)
    node = _new_node(mbs, links)
    inertias, transforms, offsets, coms = _link_frames(links, copies)
    damping = [0.0 if j in copies else link.damping for j, link in enumerate(links)]
    kt = mbs.AddObject(
        eii.ObjectKinematicTree(
            nodeNumber=node,
            jointTypes=[_JOINTS[link.joint] for link in links],
            linkParents=list(parents),
            jointTransformations=transforms,
            jointOffsets=offsets,
            linkInertiasCOM=inertias,
            linkCOMs=coms,
            linkMasses=_link_masses(links, parents, copies),
            baseOffset=[0.0, 0.0, 0.0],
            gravity=[0.0, 0.0, 0.0],
            jointPControlVector=[0.0] * n,
            jointDControlVector=damping,
            jointPositionOffsetVector=[0.0] * n,
            jointVelocityOffsetVector=[0.0] * n,
            visualization={"show": False, "showLinks": False, "showJoints": False, "color": [-1.0] * 4, "graphicsDataList": []},
        )
    )
    return node, kt


def _link_frames(links, copies):
    """Exudyn lists of the links' inertias (kg m^2), joint transformations, joint offsets (m)
    and centres of mass (m)."""
    inertias = exudyn.Matrix3DList()
    transforms = exudyn.Matrix3DList()
    offsets = exudyn.Vector3DList()
    coms = exudyn.Vector3DList()
    for j, link in enumerate(links):
        # Planar model: only I_zz acts for RevoluteZ joints; the other diagonal entries only
        # keep the 3D inertia tensor positive definite for the tree's internal algebra.
        izz = 0.0 if j in copies else link.inertia
        inertias.Append(np.diag([izz, izz, izz]))
        c, s_ = math.cos(link.joint_rotation), math.sin(link.joint_rotation)
        transforms.Append(np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]]))
        offsets.Append([link.joint_position[0], link.joint_position[1], 0.0])
        coms.Append([link.com[0], link.com[1], 0.0])
    return inertias, transforms, offsets, coms


def _link_masses(links, parents, copies) -> list:
    """The links' masses (kg); zero for trunk copies."""
    # A massless END link (the coordinate of a PoseBody) makes the kinematic tree's dynamics
    # NaN in Exudyn 1.13.6 (measured; a massless middle link with a massive child runs);
    # 1e-12 kg on the link's origin is invisible (on the rotor axis for PoseBody placeholders).
    return [0.0 if j in copies else (link.mass if (link.mass > 0 or parent < 0) else 1e-12)
            for j, (link, parent) in enumerate(zip(links, parents))]


class _LocalView:
    """Original-index access ``v[i]`` to a split tree's local coordinate vector."""

    __slots__ = ("vector", "local")

    def __init__(self, vector, local):
        self.vector, self.local = vector, local

    def __getitem__(self, i):
        return self.vector[self.local[i]]


def _add_eliminated_ode(mbs, tree: TreeSystem, python: bool = False):
    """One ``NodeGenericODE2`` + ``ObjectGenericODE2`` with identity mass matrix whose force
    is the accelerations of :func:`cpva_mbs.run.exudyn.reduced.accelerations`: recorded
    as a symbolic expression, or with ``python`` (trees of :data:`SYMBOLIC_MAX_SIZE`
    coordinates or more) a Python function, :class:`~cpva_mbs.run.exudyn.reduced.CompiledAccelerations`."""
    from cpva_mbs.run.exudyn.reduced import CompiledAccelerations, accelerations

    n = tree.size
    node = _new_node(mbs, tree.links)
    zeros = np.zeros((n, n))
    obj = mbs.AddObject(
        eii.ObjectGenericODE2(
            nodeNumbers=[node],
            massMatrix=np.eye(n),
            stiffnessMatrix=zeros,
            dampingMatrix=zeros,
            forceVector=[0.0] * n,
            visualization=dict(_HIDDEN),
        )
    )
    if python:
        rhs = CompiledAccelerations(tree)
        mbs.SetObjectParameter(obj, "forceUserFunction", rhs.exudyn_function())
        return node, obj, rhs
    recorded = record_vector_function(
        mbs, obj, "forceUserFunction", lambda t, q, q_t: accelerations(SYMBOLIC, tree, t, q, q_t), n
    )
    mbs.SetObjectParameter(obj, "forceUserFunction", recorded.function)
    return node, obj, recorded


def _add_pose_bodies(mbs, node, bodies, n, local):
    """Mass matrix of every :class:`~cpva_mbs.mechanics.PoseBody` as an ``ObjectGenericODE2``
    on the tree's node (its entries add to the tree's). Exudyn 1.13.6 has no symbolic mass
    matrix user function, so this one is Python: a few Horner polynomials per body per call.
    The bodies' velocity forces are in the tree's symbolic force function. ``local`` maps
    original coordinates to the node's (``n`` coordinates)."""
    # Per body: its coordinate, its polynomial table and the flat indices it writes (the
    # pattern of PoseBody.mass_entries), so each call only interpolates and fills.
    plan = []
    for body in bodies:
        entries = body.mass_entries(0.0)
        carrier = tuple((local[i], c) for i, c in body.carrier)
        plan.append((local[body.coordinate], body.inertia, [(local[i] * n + local[j]) for (i, j), _ in entries], carrier))
    flat = np.zeros(n * n)

    def mass_matrix(mbs_, t, item_number, q, q_t):
        flat.fill(0.0)
        for k, inertia, _indices, carrier in plan:
            a, b, c = inertia.table_values(q[k])
            flat[k * n + k] += c
            for i, ci in carrier:
                flat[i * n + k] += ci * b
                flat[k * n + i] += ci * b
                for j, cj in carrier:
                    flat[i * n + j] += ci * cj * a
        return flat.reshape(n, n)

    zeros = np.zeros((n, n))
    return mbs.AddObject(
        eii.ObjectGenericODE2(
            nodeNumbers=[node],
            massMatrix=zeros,
            stiffnessMatrix=zeros,
            dampingMatrix=zeros,
            forceVector=[0.0] * n,
            massMatrixUserFunction=mass_matrix,
            visualization=dict(_HIDDEN),
        )
    )
