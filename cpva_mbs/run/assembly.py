"""The solver-neutral tree of a model (:class:`cpva_mbs.mechanics.TreeSystem`): the rotor, the
excitation and its transient, the absorber groups, the run-up coupling and the drive, each
added by the component that owns it. The Exudyn adapter (:mod:`cpva_mbs.run.exudyn`) turns
the tree into a multibody system."""
from __future__ import annotations

from cpva_mbs.core.errors import ModelError
from cpva_mbs.core.units import rad_s_to_rpm
from cpva_mbs.mechanics import SineTorque, TreeSystem
from cpva_mbs.mechanics.gravity import add_gravity
from cpva_mbs.model.drive import drive_problem
from cpva_mbs.model.build_context import BuildContext
from cpva_mbs.model.run_up import run_up_problem
from cpva_mbs.model.spec import Model
from cpva_mbs.model.transient import transient_problem


def build_tree(model: Model) -> TreeSystem:
    """The solver-neutral tree of this model (rotor, excitation, absorbers, gravity).

    With ``[gravity]`` the field is set on the tree before anything builds (a component may
    add its own weight), every group simulates each pendulum on its own coordinates (the
    field makes pendula at different angles move differently: no representative), and the
    weight of every link and pose body is added last (:func:`cpva_mbs.mechanics.gravity.add_gravity`).
    Without it nothing of gravity enters the tree.
    """
    tree = TreeSystem()
    if model.gravity is not None:
        tree.gravity = model.gravity.vector
    context = BuildContext()
    if model.run_up is not None:  # a rotor whose own governor drives it builds it in (governs_run_up)
        context = BuildContext(model.run_up, sum(group.locked_inertia() for group in model.absorbers))
    mount = model.rotor.build(tree, context)
    speed = model.rotor.speed
    excitation = model.excitation
    excited = mount.excited
    run_up = model.run_up
    if excitation.orders:
        def speed_now(xm, t):  # a run-up's amplitudes follow its reference speed (an amplitude table)
            return run_up.speed(xm, t) if run_up is not None else None

        if excitation.table is None:  # constant amplitudes: a kernel the adapter may compile
            tree.add_force(SineTorque(excited, excitation.orders, excitation.amplitudes_at(rad_s_to_rpm(speed)),
                                      excitation.phases, speed, excitation.ramp_time,
                                      angle=excitation.reference == "angle"))
        elif excitation.reference == "angle":  # the excited body's coordinate is its absolute angle
            tree.add_force(lambda xm, t, q, q_t: [(excited, excitation.torque(xm, t, speed, q[excited],
                                                                              speed_now=speed_now(xm, t)))])
        else:
            tree.add_force(lambda xm, t, q, q_t: [(excited, excitation.torque(xm, t, speed,
                                                                              speed_now=speed_now(xm, t)))])
    if excitation.transient is not None:
        _add_transient(model, tree, excited)
    for g, group in enumerate(model.absorbers):
        if model.gravity is not None:
            group = group.with_every_pendulum()
        group.build(tree, mount.mount, label=model.group_label(g))
    if model.run_up is not None:
        _add_run_up_coupling(model, tree, excited)
    if model.drive is not None:
        _add_drive(model, tree, excited)
    if model.gravity is not None:
        add_gravity(tree)
    return tree


def _add_transient(model: Model, tree: TreeSystem, excited: int) -> None:
    """The ``[excitation.transient]`` torque T_tr(t) on the excited body (the rigid rotor, a
    DMF's primary: the body the orders act on, whose coordinate is its absolute angle),
    neither ramped nor scaled by the load (:mod:`cpva_mbs.model.transient`). The one place
    it enters the tree, for every rotor that takes the engine orders; a driveline refuses it."""
    transient = model.excitation.transient
    found = transient_problem(transient, model.rotor)
    if found is not None:
        raise ModelError(found[1], field=found[0])
    tree.add_force(lambda xm, t, q, q_t: [(excited, transient.torque(xm, t))])


def _add_drive(model: Model, tree: TreeSystem, excited: int) -> None:
    """The ``[drive]`` torques, both ramped in with the excitation (:mod:`cpva_mbs.model.drive`):
    the mean torque on the excited body (its coordinate is its absolute angle) and the load
    on the output body, whose absolute angle is the ``"rotor"`` channel ``sum c_i q_i``
    (a DMF secondary's: primary angle + twist). A torque T on that angle does the virtual
    work T sum c_i dq_i, so it enters every coordinate i of the channel as c_i T."""
    drive = model.drive
    found = drive_problem(drive, model.rotor)
    if found is not None:
        raise ModelError(found[1], field=found[0])
    if not drive.mean_torque and not drive.drag:  # nothing to add (an all-default [drive])
        return
    ramp_time, load = model.excitation.ramp_time, model.excitation.load
    terms = tree.channels["rotor"].terms

    def forces(xm, t, q, q_t):
        out = []
        if drive.mean_torque:
            out.append((excited, drive.torque(xm, t, ramp_time, load)))
        if drive.drag:
            rate = None
            for i, c in terms:
                rate = c * q_t[i] if rate is None else rate + c * q_t[i]
            load_torque = drive.drag_torque(xm, t, rate, ramp_time)
            out += [(i, c * load_torque) for i, c in terms]
        return out

    tree.add_force(forces)


def _add_run_up_coupling(model: Model, tree: TreeSystem, excited: int) -> None:
    """The run-up's PD coupling on the excited body (the excited body's coordinate is its
    absolute angle; gains from the total inertia with the absorbers locked). A driveline
    gets none: its own governor drives the run-up, set up when the rotor was built with
    ``run_up`` (:meth:`cpva_mbs.components.rotors.driveline.DrivelineRotor.build`)."""
    run_up = model.run_up
    carried = sum(group.locked_inertia() for group in model.absorbers)
    found = run_up_problem(run_up, model.rotor, model.excitation.reference, model.excitation.orders,
                           model.simulation.end_time, carried)
    if found is not None and found[0] != "simulation.end_time":
        raise ModelError(found[1], field=found[0])
    if model.rotor.governs_run_up:
        if "speed_reference" not in tree.diagnostics:  # built without its run-up: it would idle
            raise RuntimeError(f"a {model.rotor.type} run-up needs the rotor built with it: "
                               "rotor.build(tree, BuildContext(run_up, carried_inertia))")
        return
    inertia = model.rotor.total_inertia() + carried
    k, c = run_up.gains(inertia, min(model.excitation.orders))
    tree.add_force(lambda xm, t, q, q_t: [(excited, run_up.coupling_torque(xm, t, q[excited], q_t[excited], k, c))])
