"""Exudyn adapter: a :class:`cpva_mbs.mechanics.TreeSystem` -> one ``ObjectKinematicTree``
(or, from :data:`SYMBOLIC_MAX_SIZE` coordinates on with the implicit solver, several tied
together: :mod:`cpva_mbs.exudyn_adapter.partition`), solved headless; returns plain NumPy arrays.
Exudyn's API stays in this package.
"""
from __future__ import annotations

import functools
import math
import operator
import time
from dataclasses import dataclass, field
from typing import Callable

import exudyn
import numpy as np
from exudyn import itemInterface as eii

from cpva_mbs.exudyn_adapter.symbolic import SYMBOLIC, record_vector_function
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.xmath import NUMPY, PYMATH
from cpva_mbs.options import EXPLICIT_SOLVERS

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

_SOLVERS = {
    "rk67": exudyn.DynamicSolverType.RK67,
    "rk44": exudyn.DynamicSolverType.RK44,
    "dopri5": exudyn.DynamicSolverType.DOPRI5,
    "generalized_alpha": exudyn.DynamicSolverType.GeneralizedAlpha,
}
EXPLICIT = set(EXPLICIT_SOLVERS)  # a set: callers test membership


@dataclass
class RawSolution:
    """What the solver produced: samples of all tree coordinates.

    ``ok`` is False when the solver stopped early or the state became non-finite; then the
    arrays hold the samples up to the last finite one and ``message`` says what happened.
    """

    time: np.ndarray
    q: np.ndarray
    q_t: np.ndarray
    q_tt: np.ndarray
    ok: bool
    message: str
    wall_time: float
    info: dict = field(default_factory=dict)
    states: dict = field(default_factory=dict)
    """History of each discrete state at the sample times (value in force at that time)."""
    diagnostics: dict = field(default_factory=dict)
    """Diagnostic signals at the sample times (see ``TreeSystem.diagnostics``)."""


def _add_kinematic_tree(mbs, links, parents, copies=()):
    """One ``NodeGenericODE2`` and ``ObjectKinematicTree`` for ``links`` (local ``parents``);
    the links in ``copies`` are trunk copies of a split tree: no mass, inertia or damping."""
    n = len(links)
    node = mbs.AddNode(
        eii.NodeGenericODE2(
            referenceCoordinates=[0.0] * n,
            initialCoordinates=[link.q0 for link in links],
            initialCoordinates_t=[link.v0 for link in links],
            numberOfODE2Coordinates=n,
        )
    )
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
    damping = [0.0 if j in copies else link.damping for j, link in enumerate(links)]
    # A massless END link (the coordinate of a PoseBody) makes the kinematic tree's dynamics
    # NaN in Exudyn 1.13.6 (measured; a massless middle link with a massive child runs);
    # 1e-12 kg on the link's origin is invisible (on the rotor axis for PoseBody placeholders).
    masses = [0.0 if j in copies else (link.mass if (link.mass > 0 or parent < 0) else 1e-12)
              for j, (link, parent) in enumerate(zip(links, parents))]
    kt = mbs.AddObject(
        eii.ObjectKinematicTree(
            nodeNumber=node,
            jointTypes=[_JOINTS[link.joint] for link in links],
            linkParents=list(parents),
            jointTransformations=transforms,
            jointOffsets=offsets,
            linkInertiasCOM=inertias,
            linkCOMs=coms,
            linkMasses=masses,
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


class _LocalView:
    """Original-index access ``v[i]`` to a split tree's local coordinate vector."""

    __slots__ = ("vector", "local")

    def __init__(self, vector, local):
        self.vector, self.local = vector, local

    def __getitem__(self, i):
        return self.vector[self.local[i]]


def _add_eliminated_ode(mbs, tree: TreeSystem, python: bool = False):
    """One ``NodeGenericODE2`` + ``ObjectGenericODE2`` with identity mass matrix whose force
    is the accelerations of :func:`cpva_mbs.exudyn_adapter.reduced.accelerations`: recorded
    as a symbolic expression, or with ``python`` (trees of :data:`SYMBOLIC_MAX_SIZE`
    coordinates or more) a Python function, :class:`~cpva_mbs.exudyn_adapter.reduced.CompiledAccelerations`."""
    from cpva_mbs.exudyn_adapter.reduced import CompiledAccelerations, accelerations

    n = tree.size
    node = mbs.AddNode(
        eii.NodeGenericODE2(
            referenceCoordinates=[0.0] * n,
            initialCoordinates=[link.q0 for link in tree.links],
            initialCoordinates_t=[link.v0 for link in tree.links],
            numberOfODE2Coordinates=n,
        )
    )
    zeros = np.zeros((n, n))
    obj = mbs.AddObject(
        eii.ObjectGenericODE2(
            nodeNumbers=[node],
            massMatrix=np.eye(n),
            stiffnessMatrix=zeros,
            dampingMatrix=zeros,
            forceVector=[0.0] * n,
            visualization={"show": False, "color": [-1.0] * 4, "triangleMesh": [], "showNodes": False,
                           "graphicsDataUserFunction": 0},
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


def build_system(tree: TreeSystem, *, split: bool = False, eliminate: bool = False):
    """Create the Exudyn ``SystemContainer`` and ``MainSystem`` for ``tree``.

    With ``split`` and at least :data:`SYMBOLIC_MAX_SIZE` coordinates, the tree is built as
    several kinematic trees of fewer coordinates (:mod:`cpva_mbs.exudyn_adapter.partition`), each
    with a symbolic force function, the trunk copies tied to the trunk by coordinate
    constraints (implicit solver only); otherwise as one tree, with a Python force function
    from :data:`SYMBOLIC_MAX_SIZE` coordinates on.

    Returns ``(system_container, mbs, handles)``; ``handles`` keeps the symbolic user function
    and the sensor indices alive; ``handles["layout"][i] = (node, local index)`` locates
    original coordinate ``i``.
    """
    container = exudyn.SystemContainer()
    mbs = container.AddSystem()
    n = tree.size
    links = tree.links
    layout = None
    if split and n >= SYMBOLIC_MAX_SIZE:
        from cpva_mbs.exudyn_adapter.partition import partition

        layout = partition(tree, SYMBOLIC_MAX_SIZE - 1)
    handles: dict = {"partition": layout}
    # event bodies have no recorded form: their trees always take the compiled right-hand side
    python_forces = (n >= SYMBOLIC_MAX_SIZE or bool(tree.event_bodies)) and layout is None
    handles["python_forces"] = python_forces
    # Discrete states are named symbolic variables: the recorded expressions read them, the
    # pre-step function sets them (with Python forces: plain floats read at call time).
    symbols = {}
    if not python_forces:
        was_recording = exudyn.symbolic.GetRecording()
        exudyn.symbolic.SetRecording(True)
        for state in tree.states:
            symbols[state.name] = exudyn.symbolic.Real(f"state_{state.name}", float(state.initial))
            state.current = symbols[state.name]
        exudyn.symbolic.SetRecording(was_recording)
    else:
        for state in tree.states:
            state.current = float(state.initial)
    handles["state_symbols"] = symbols
    handles["eliminated"] = False
    if eliminate and layout is None:
        from cpva_mbs.exudyn_adapter.reduced import eligible

        # no symbolic form from SYMBOLIC_MAX_SIZE coordinates on: the NumPy right-hand side
        eliminate = eligible(tree, None if python_forces else SYMBOLIC_MAX_SIZE)
    else:
        eliminate = False
    if tree.event_bodies and not eliminate:
        raise ValueError("a model with contact-event pendula (contact_model = 'events') runs as one explicit ODE: "
                         "it needs an explicit solver (rk44, rk67) and a rigid or DMF rotor")
    if eliminate:
        node, obj, recorded = _add_eliminated_ode(mbs, tree, python=python_forces)
        handles.update(node=node, object=obj, user_function=recorded, eliminated=True)
        nodes, objects = [node], [obj]
        where = [(0, i) for i in range(n)]
    elif layout is None:
        node, kt = _add_kinematic_tree(mbs, links, [link.parent for link in links])
        handles["node"], handles["object"] = node, kt
        nodes, objects = [node], [kt]
        where = [(0, i) for i in range(n)]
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
    else:
        nodes, objects, recorded_functions, pose_objects = [], [], [], []
        trunk = set(layout.trunk)
        for p, part in enumerate(layout.parts):
            part_links = [links[i] for i in part.members]
            parents = [part.local[links[i].parent] if links[i].parent >= 0 else -1 for i in part.members]
            copies = {part.local[i] for i in trunk} if p > 0 else set()
            node, kt = _add_kinematic_tree(mbs, part_links, parents, copies)
            nodes.append(node)
            objects.append(kt)
            size = len(part.members)
            if part.kernels or part.bodies:

                def part_forces(t, q, q_t, part=part, size=size):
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
                recorded_functions.append(recorded)
            if part.bodies:
                pose_objects.append(_add_pose_bodies(mbs, node, part.bodies, size, part.local))
            if p > 0:  # the trunk copies follow the trunk: q_copy - q_trunk = 0
                for i in layout.trunk:
                    markers = [mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nd, coordinate=j))
                               for nd, j in ((nodes[0], layout.parts[0].local[i]), (node, part.local[i]))]
                    mbs.AddObject(eii.ObjectConnectorCoordinate(
                        markerNumbers=markers, visualization={"show": False, "drawSize": -1.0, "color": [-1.0] * 4}))
        handles["node"], handles["object"] = nodes[0], objects[0]
        handles["user_function"] = recorded_functions
        handles["pose_bodies"] = pose_objects
        where = [layout.home(i) for i in range(n)]
    handles["nodes"], handles["objects"], handles["layout"] = nodes, objects, where
    for pin in tree.pins:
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
    handles["sensors"] = [
        [
            mbs.AddSensor(eii.SensorNode(nodeNumber=node, outputVariableType=kind, storeInternal=True))
            for kind in (
                exudyn.OutputVariableType.Coordinates,
                exudyn.OutputVariableType.Coordinates_t,
                exudyn.OutputVariableType.Coordinates_tt,
            )
        ]
        for node in nodes
    ]
    mbs.Assemble()
    # Position of every original coordinate in the system's ODE2 vector (pre-step function).
    handles["ode2_index"] = [mbs.GetNodeODE2Index(nodes[p]) + j for p, j in where]
    return container, mbs, handles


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
            visualization={"show": False, "color": [-1.0] * 4, "triangleMesh": [], "showNodes": False,
                           "graphicsDataUserFunction": 0},
        )
    )


class _EventStepper:
    """The start-of-step work of a tree's event bodies (:class:`~cpva_mbs.mechanics.EventBody`):
    their kernel at the step's start state (``aux``), the rollers' next modes, and the velocity
    projection that zeroes the slip of a roller that starts to roll (a tangential impulse on
    the pendulum's own coordinates; the carrier, ~1e6 times the rollers' spin inertia, is
    held). Keeps the modes' history for the stored run; ``forget`` drops the right-hand
    side's memo of its last call when a mode or a rate changes."""

    def __init__(self, tree: TreeSystem, step: float, forget: Callable[[], None]):
        from cpva_mbs.contact import roller_events as ev
        from cpva_mbs.exudyn_adapter.reduced import event_kernels

        self.ev = ev
        self.step_modes, self.sample_signals = event_kernels()
        self.bodies = tree.event_bodies
        self.step = step
        carrier = np.zeros(tree.size)
        for i, c in self.bodies[0].carrier:
            carrier[i] += c
        self.carrier = carrier
        self.coords = [np.array(b.coordinates, np.int64) for b in self.bodies]
        self.work = tuple(np.empty(5) for _ in range(4)) + (np.empty(2, np.int64),)
        self.history: list = []  # (t, [modes of every body]) in force from t on
        self.forget = forget  # the right-hand side's memo of its last call, dropped on a change

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> dict | None:
        """``{coordinate: new rate}`` for the coordinates whose rates change now, or None
        (``q``, ``v``, ``a``: the tree's coordinates, rates and accelerations, float arrays)."""
        changes = None
        changed = not self.history
        for body, idx in zip(self.bodies, self.coords):
            p = body.parameters
            flags = self.step_modes(q, v, a, self.carrier, idx, p, body.kind, self.step, body.modes, body.aux,
                                    *self.work)
            if flags:
                self.forget()
            changed = changed or flags & 4
            if flags & 3:  # the projected rates
                changes = changes or {}
                for i, value in zip(idx.tolist(), self.work[1].tolist()):
                    changes[i] = value
        if changed:
            self.history.append((float(t), [tuple(int(m) for m in body.modes) for body in self.bodies]))
        return changes

    def modes_at(self, times: np.ndarray) -> np.ndarray:
        """Modes (samples x bodies x 2) in force at ``times`` (s)."""
        starts = np.array([h[0] for h in self.history]) if self.history else np.zeros(1)
        table = (np.array([h[1] for h in self.history], np.int64) if self.history
                 else np.array([[b.initial_modes for b in self.bodies]], np.int64))
        index = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(starts) - 1)
        return table[index]

    def diagnostics(self, t, q, q_t, q_tt) -> dict:
        """Per roller of every event body, on the stored samples: ``{name: array}`` of
        :data:`EVENT_SIGNALS`."""
        modes = self.modes_at(t)
        w = q_t @ self.carrier
        w_t = q_tt @ self.carrier
        out = {}
        for k, body in enumerate(self.bodies):
            idx = list(body.coordinates)
            values = np.empty((len(t), 2, 7))
            p = body.parameters
            self.sample_signals(np.ascontiguousarray(q[:, idx]), np.ascontiguousarray(q_t[:, idx]),
                                np.ascontiguousarray(w, float), np.ascontiguousarray(w_t, float),
                                np.ascontiguousarray(modes[:, k]), p, body.kind, values)
            for j, tag in enumerate("AB"):
                name = f"{body.name}.{tag}"
                pen, rate, fn, slip, ft, cap, fc = (values[:, j, c] for c in range(7))
                mode_j = modes[:, k, j]
                state = np.where(cap > 0.0, 3.0, np.where((pen <= 0.0) | (mode_j == self.ev.LIFTED), 2.0,
                                                           np.where(mode_j == self.ev.ROLLING, 0.0, 1.0)))
                mu_s = p[self.ev.P_MUS]
                with np.errstate(divide="ignore", invalid="ignore"):
                    use = np.where(fn > 0.0, np.abs(ft) / (mu_s * np.maximum(fn, 1e-300)), np.inf)
                out.update({f"{name}.penetration": pen, f"{name}.penetration_rate": rate, f"{name}.normal_force": fn,
                            f"{name}.slip_velocity": slip, f"{name}.tangential_force": ft,
                            f"{name}.friction_use": use, f"{name}.cap_penetration": cap, f"{name}.cap_force": fc,
                            f"{name}.contact_state": state, f"{name}.mode": mode_j.astype(float)})
        return out


def solve(
    tree: TreeSystem,
    *,
    end_time: float,
    step: float,
    solver: str = "rk67",
    output_step: float | None = None,
    progress: Callable[[float], None] | None = None,
    progress_interval: float = 0.5,
    spectral_radius: float = 0.9,
    newton_tolerance: float = 1e-6,
    split: bool = True,
    eliminate: bool = True,
    start_time: float = 0.0,
    monitor: Callable[[float, list, list], str | None] | None = None,
    monitor_period: float | None = None,
) -> RawSolution:
    """Integrate ``tree`` from ``start_time`` (s, default 0; the links' ``q0``/``v0`` and the
    states' ``initial`` are the state there) to ``end_time`` (s) with a fixed ``step`` (s).

    ``progress(t)`` is called about every ``progress_interval`` simulated seconds (s).
    A solver failure does not raise here: the returned :class:`RawSolution` has ``ok=False``
    and the samples up to the failure.

    ``split``: with the implicit solver, build trees of :data:`SYMBOLIC_MAX_SIZE` or more
    coordinates as several smaller trees with symbolic force functions (same equations,
    about 2x faster for the roller-slot model; :func:`build_system`); ``False`` keeps one tree
    with a Python force function.

    ``eliminate``: with an explicit solver, run a tree of axial links and pose bodies as one
    ODE solved for its accelerations (:mod:`cpva_mbs.exudyn_adapter.reduced`: no Python mass-matrix
    call per stage; a recorded symbolic right-hand side below :data:`SYMBOLIC_MAX_SIZE`
    coordinates, a compiled one from there on); ``False`` keeps the kinematic tree with the
    Python mass matrix.

    ``monitor(t, q, q_t)`` (plain lists of the tree's coordinates) is called at the start of
    a step about every ``monitor_period`` (s; default every step); when it returns a reason
    (a string) the run stops there: ``ok`` stays True, the
    samples end at that time and ``info["monitor_stop"]`` holds ``{"time", "reason"}``
    (how a contact model hands back to a cheaper one mid-run).
    """
    if solver not in _SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; expected one of {sorted(_SOLVERS)}")
    # Trees of 8+ coordinates are split for symbolic force functions; the trunk copies are
    # constraints, which only the implicit solver takes.
    container, mbs, handles = build_system(tree, split=split and solver == "generalized_alpha",
                                           eliminate=eliminate and solver in EXPLICIT)
    steps = int(round((end_time - start_time) / step))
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
    if tree.pins and solver != "generalized_alpha":
        raise ValueError(f"this model has pin constraints: it needs solver 'generalized_alpha', not {solver!r}")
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
    states = tree.states
    symbols = handles["state_symbols"]
    values = {s.name: float(s.initial) for s in states}
    history: list = []  # (t, [state values]) in force from t on
    clock = {"next": 0.0, "count": 0}
    system_data = mbs.systemData
    checks = tree.checks
    ode2_index = handles["ode2_index"]
    get_q, get_v = system_data.GetODE2Coordinates, system_data.GetODE2Coordinates_t
    identity = ode2_index == list(range(len(ode2_index)))
    if identity:

        def coordinates():
            return get_q().tolist(), get_v().tolist()
    else:
        pick = operator.itemgetter(*ode2_index)  # original order from the split trees' vector

        def coordinates():
            return pick(get_q().tolist()), pick(get_v().tolist())

    period = step * max(1, int(round((monitor_period or step) / step)))
    stepper = _EventStepper(tree, step, handles["user_function"].forget) if tree.event_bodies else None
    if stepper is not None:
        get_a, set_v = system_data.GetODE2Coordinates_tt, system_data.SetODE2Coordinates_t
        where_v = {i: j for i, j in enumerate(ode2_index)}

    def pre_step(mbs_, t):
        if stepper is not None:
            if identity:
                changes = stepper(t, get_q(), get_v(), get_a())
            else:
                changes = stepper(t, get_q()[ode2_index], get_v()[ode2_index], get_a()[ode2_index])
            if changes:
                v_all = get_v()
                for i, value in changes.items():
                    v_all[where_v[i]] = value
                set_v(v_all)
        if monitor is not None:
            # by the time, not by counting calls (the pre-step's t is not always a step's start,
            # and generalized-alpha shortens steps where Newton fails)
            if t >= clock.setdefault("monitor_next", start_time + period) - 1e-6 * period:
                # the next whole multiple of the period after the start (a grid the caller chose)
                clock["monitor_next"] = start_time + (math.floor((t - start_time) / period + 1e-6) + 1) * period
                q_now, v_now = coordinates()
                for s in states:  # the plain-Python kernels read the states' values, not their symbols
                    s.current = values[s.name]
                reason = monitor(t, q_now, v_now)
                if symbols:
                    for s in states:
                        s.current = symbols[s.name]
                if reason:
                    clock["monitor_stop"] = {"time": float(t), "reason": reason}
                    return False
        if checks:
            # Stop early (every 10th step, plain-Python kernels) once a check fails: the stored
            # run is then evaluated and cut at the first violation as usual.
            clock["count"] += 1
            if clock["count"] % 10 == 0:
                q_now, v_now = coordinates()
                for s in states:
                    s.current = values[s.name]
                for template, kernel in checks:
                    value = kernel(PYMATH, t, q_now, v_now)
                    if value > 0:  # keep the reason: the stored samples may end before t
                        clock["stopped"] = template.format(time=t, value=value)
                        return False
                if symbols:
                    for s in states:
                        s.current = symbols[s.name]
        if states:
            q, q_t = coordinates()
            row = []
            for s in states:
                value = s.update(q, q_t, values[s.name])
                values[s.name] = value
                if symbols:
                    symbols[s.name].SetValue(value)
                else:
                    s.current = value
                row.append(value)
            history.append((t, row))
        if progress is not None and t >= clock["next"]:
            clock["next"] = t + progress_interval
            progress(t)
        return True

    if states or checks or progress is not None or monitor is not None or stepper is not None:
        mbs.SetPreStepUserFunction(pre_step)
    ok, message = True, ""
    start = time.perf_counter()
    # Exudyn prints hints and performance warnings to stdout; stdout belongs to the caller
    # (``cpva-mbs simulate --json`` prints exactly one JSON object there).
    exudyn.config.suppressWarnings = True
    exudyn.config.printToConsole = False
    interrupted = False
    try:
        success = mbs.SolveDynamic(settings, solverType=_SOLVERS[solver], showHints=False)
        if success is False:
            ok, message = False, "the solver reported failure (no convergence)"
    except KeyboardInterrupt:  # Ctrl-C: keep what was computed, the caller reports it
        ok, interrupted = False, True
    except Exception as exc:  # Exudyn raises its own error types; keep what was computed.
        # Ctrl-C inside a Python callback reaches here wrapped ("returned a result with an
        # exception set"), the KeyboardInterrupt as its cause
        interrupted = isinstance(exc.__cause__, KeyboardInterrupt) or isinstance(exc.__context__, KeyboardInterrupt)
        ok, message = False, "" if interrupted else f"the solver stopped: {exc}"
    finally:
        exudyn.config.printToConsole = True
    wall = time.perf_counter() - start
    stored = [[np.asarray(mbs.GetSensorStoredData(s)) for s in node_sensors] for node_sensors in handles["sensors"]]
    length = min(len(d) for node_data in stored for d in node_data)
    if length:
        stored = [[d[:length].reshape(length, -1) for d in node_data] for node_data in stored]
        t = stored[0][0][:, 0]
        if len(stored) == 1:
            q, q_t, q_tt = (d[:, 1:] for d in stored[0])
        else:  # columns of the original coordinates from the split trees
            q, q_t, q_tt = (np.column_stack([stored[p][k][:, 1 + j] for p, j in handles["layout"]]) for k in range(3))
    else:
        t = np.zeros(0)
        q = q_t = q_tt = np.zeros((0, tree.size))
    finite = np.isfinite(q).all(axis=1) & np.isfinite(q_t).all(axis=1) & np.isfinite(q_tt).all(axis=1)
    if not finite.all():
        first_bad = int(np.argmin(finite))
        ok = False
        message = message or f"the state became non-finite at t = {t[first_bad]:.6g} s (solver diverged)"
        t, q, q_t, q_tt = t[:first_bad], q[:first_bad], q_t[:first_bad], q_tt[:first_bad]
    elif ok and length and t[-1] < ti.endTime - 0.5 * (output_step or step) and "monitor_stop" not in clock:
        ok, message = False, clock.get("stopped") or (
            f"the solver stopped early at t = {t[-1]:.6g} s of {ti.endTime:.6g} s without reporting an error")
    if interrupted:
        message = f"interrupted (Ctrl-C) at t = {t[-1] if len(t) else 0.0:.6g} s of {ti.endTime:.6g} s"
    violation: dict = {}
    for body in tree.bodies:
        index, (lo, hi), name = body.coordinate, body.limits, body.name
        outside = np.flatnonzero((q[:, index] < lo) | (q[:, index] > hi)) if len(t) else []
        if len(outside):
            cut = int(outside[0])
            ok = False
            message = (
                f"{name} left the valid range of its coordinate [{lo:.4g}, {hi:.4g}] at t = {t[cut]:.6g} s "
                f"(value {q[cut, index]:.4g})"
            )
            violation.clear()
            if body.limit_violation is not None:  # leaving the range breaks the body model's assumption
                violation.update(body.limit_violation, time=float(t[cut]))
                message = body.limit_violation["message"].format(time=t[cut], value=q[cut, index])
                violation["message"] = message
            t, q, q_t, q_tt = t[:cut], q[:cut], q_t[:cut], q_tt[:cut]
    state_history = {}
    if states and len(t):
        times = np.array([h[0] for h in history]) if history else np.zeros(1)
        table = np.array([h[1] for h in history]) if history else np.array([[s.initial for s in states]])
        index = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
        state_history = {s.name: table[index, k] for k, s in enumerate(states)}
    diagnostics, (t, q, q_t, q_tt, state_history, ok, message) = _evaluate(
        tree, t, q, q_t, q_tt, state_history, ok, message, violation
    )
    if stepper is not None and len(t):
        diagnostics.update(stepper.diagnostics(t, q, q_t, q_tt))
    for s in states:
        s.current = s.initial  # leave the system description reusable
    info = {
        "solver": solver,
        "step": step,
        "steps": steps,
        "output_step": output_step or step,
        "exudyn_version": exudyn.__version__,
        "exudyn_module": getattr(exudyn, "_compiledModuleName", "exudynCPP"),
        "formulation": "eliminated_ode" if handles.get("eliminated") else "kinematic_tree",
    }
    if handles.get("eliminated"):  # recorded expression (< 8 coordinates) or compiled Numba loop
        info["right_hand_side"] = "compiled" if handles.get("python_forces") else "symbolic"
    if violation:
        info["violation"] = dict(violation)
    if "monitor_stop" in clock and ok:
        info["monitor_stop"] = clock["monitor_stop"]
    if interrupted:
        info["interrupted"] = True
    del container  # release the C++ system before returning plain arrays
    return RawSolution(t, q, q_t, q_tt, ok, message, wall, info, state_history, diagnostics)


def evaluate_diagnostics(tree: TreeSystem, t, q, q_t, q_tt, history: dict) -> dict:
    """``tree``'s diagnostics and recoveries (NumPy backend) on a stored history (arrays
    ``(samples, coordinates)``; ``history``: each discrete state's value per sample), without
    its checks: ``{name: array}``."""
    if not len(t):
        return {}
    for s in tree.states:
        s.current = history.get(s.name, np.full(len(t), s.initial))
    cols, cols_t, cols_tt = ([x[:, i] for i in range(x.shape[1])] for x in (q, q_t, q_tt))
    try:
        with np.errstate(all="ignore"):
            out = {name: np.broadcast_to(np.asarray(kernel(NUMPY, t, cols, cols_t), float), t.shape).copy()
                   for name, kernel in tree.diagnostics.items()}
            for recover in tree.recoveries:
                for name, value in recover(t, cols, cols_t, cols_tt).items():
                    out[name] = np.broadcast_to(np.asarray(value, float), t.shape).copy()
    finally:
        for s in tree.states:
            s.current = s.initial
    return out


def _evaluate(tree: TreeSystem, t, q, q_t, q_tt, history, ok, message, violation=None):
    """Diagnostics and checks of a stored run with the NumPy backend (the same kernels the
    solver used); a failed check truncates the run at its first violation (a motion check
    also fills ``violation`` with its details)."""
    if violation is None:
        violation = {}
    if not (tree.diagnostics or tree.checks or tree.recoveries) or not len(t):
        return {}, (t, q, q_t, q_tt, history, ok, message)
    for s in tree.states:
        s.current = history.get(s.name, np.full(len(t), s.initial))
    cols, cols_t = [q[:, i] for i in range(q.shape[1])], [q_t[:, i] for i in range(q_t.shape[1])]
    with np.errstate(all="ignore"):
        diagnostics = {
            name: np.broadcast_to(np.asarray(kernel(NUMPY, t, cols, cols_t), float), t.shape).copy()
            for name, kernel in tree.diagnostics.items()
        }
        cols_tt = [q_tt[:, i] for i in range(q_tt.shape[1])]
        for recover in tree.recoveries:
            for name, value in recover(t, cols, cols_t, cols_tt).items():
                diagnostics[name] = np.broadcast_to(np.asarray(value, float), t.shape).copy()
        cut = len(t)
        for check in tree.motion_checks:
            found = check(t, diagnostics)
            if found is not None and found[0] < cut:
                cut = int(found[0])
                ok, message = False, found[1]["message"]
                violation.clear()
                violation.update(found[1], time=float(t[cut]))
        for template, kernel in tree.checks:
            values = np.broadcast_to(np.asarray(kernel(NUMPY, t, cols, cols_t), float), t.shape)
            bad = np.flatnonzero(values > 0)
            if bad.size and bad[0] < cut:
                cut = int(bad[0])
                ok, message = False, template.format(time=t[cut], value=values[cut])
                violation.clear()
    if cut < len(t):
        t, q, q_t, q_tt = t[:cut], q[:cut], q_t[:cut], q_tt[:cut]
        history = {k: v[:cut] for k, v in history.items()}
        diagnostics = {k: v[:cut] for k, v in diagnostics.items()}
    return diagnostics, (t, q, q_t, q_tt, history, ok, message)


MAX_PERIOD_STEPS = 200_000
"""Steps :func:`period_error` integrates at most (a few tenths of a second)."""
_ORDER = {"generalized_alpha": 2, "rk44": 4, "rk67": 6, "dopri5": 5}


@functools.lru_cache(maxsize=256)
def period_error(solver: str, omega_h: float, spectral_radius: float = 0.9, periods: int = 200) -> float:
    """Relative period error of ``solver`` at fixed step on the undamped oscillator
    ``x'' = -omega^2 x`` with ``omega h = omega_h``: ``T_numerical / T - 1`` (> 0: the
    numerical swing is slower, i.e. a pendulum is detuned toward a lower order).

    Measured, not assumed: Exudyn integrates the oscillator for ``periods`` periods (with
    the settings :func:`solve` uses) and the phase of the final state gives the frequency.
    For generalized-alpha the result is close to ``(omega h)^2/12``; for RK67 it is of
    order ``(omega h)^6`` and often below round-off (then 0 within ~1e-14).
    """
    if not omega_h > 0:
        raise ValueError(f"omega_h must be > 0, got {omega_h!r}")
    if 2.0 * math.pi * periods / omega_h > MAX_PERIOD_STEPS:
        # a very fine step (a slow rotor, a short torque pulse): measure at the finest step the
        # budget allows and scale by the method's order (the error falls as (omega h)^order)
        coarsest = 2.0 * math.pi * periods / MAX_PERIOD_STEPS
        return period_error(solver, coarsest, spectral_radius, periods) * (omega_h / coarsest) ** _ORDER.get(solver, 2)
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
        mbs.SolveDynamic(settings, solverType=_SOLVERS[solver], showHints=False)
    finally:
        exudyn.config.printToConsole = True
    x = mbs.systemData.GetODE2Coordinates()[0]
    v = mbs.systemData.GetODE2Coordinates_t()[0]
    phase = math.atan2(-v, x)  # numerical phase omega_num t, wrapped
    exact = ti.endTime
    drift = (phase - exact + math.pi) % (2.0 * math.pi) - math.pi  # omega_num t - omega t
    del container
    return -drift / (exact + drift)
