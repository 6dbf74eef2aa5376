"""The solver-neutral mechanical description: the tree of links, bodies, forces, states and
channels a model is assembled into (:mod:`.tree`), and the drawing primitives of mechanisms
(:mod:`.shapes`)."""
from cpva_mbs.mechanics.tree import (  # noqa: F401
    Channel,
    DiscreteState,
    EliminatedBody,
    EventBody,
    InertiaPolynomials,
    Link,
    NO_SINE_TORQUE,
    PinJoint,
    MomentPolynomials,
    PoseBody,
    SineTorque,
    TreeSystem,
    horner,
)
