"""Solver-neutral description of a planar multibody system in minimal coordinates.

Rotors and absorber morphologies describe what they add to a model as a :class:`TreeSystem`:
links of a kinematic tree (every body rotates about the rotor axis or hangs on a parent body
by a revolute/prismatic joint), viscous joint damping, generalised forces written as kernels
against a math backend (:mod:`cpva_mbs.xmath`), and named output channels. The Exudyn adapter
(:mod:`cpva_mbs.engine`) turns it into one ``ObjectKinematicTree``; nothing here imports Exudyn.

Minimal coordinates matter for speed: they allow explicit integrators with large steps
(EXUDYN_NOTES: RK44 at 2e-3 s runs the 40 s point-mass case in 0.2 s).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Literal, Sequence

JointType = Literal["revolute_z", "prismatic_x", "prismatic_y"]

ForceKernel = Callable[..., Sequence[tuple[int, object]]]
"""``kernel(xm, t, q, q_t) -> [(coordinate index, generalised force expression), ...]``.

``q`` and ``q_t`` are indexable (``q[i]``) coordinate and velocity vectors of the whole tree;
``xm`` is the math backend. Units: N m for revolute, N for prismatic coordinates.
"""


@dataclass
class Link:
    """One body of the kinematic tree and the joint that carries it.

    Parameters
    ----------
    name : str
        Unique, human-readable name (``"rotor"``, ``"pm[0].1"``).
    parent : int
        Index of the parent link, -1 for the ground (the frame fixed in space).
    joint : {"revolute_z", "prismatic_x", "prismatic_y"}
        Joint between parent and this link; its coordinate is the link's coordinate.
    joint_position : (float, float)
        Joint origin in the parent link's frame, m.
    mass : float
        kg.
    com : (float, float)
        Centre of mass in this link's frame, m.
    inertia : float
        Moment of inertia about the centre of mass, axis z, kg m^2.
    q0, v0 : float
        Initial joint coordinate (rad or m) and rate (rad/s or m/s).
    damping : float
        Viscous damping on the joint coordinate, N m s/rad (or N s/m).
    """

    name: str
    parent: int
    joint: JointType
    joint_position: tuple[float, float]
    mass: float
    com: tuple[float, float]
    inertia: float
    q0: float = 0.0
    v0: float = 0.0
    damping: float = 0.0


@dataclass
class Channel:
    """A named output: a linear combination ``sum(c_i * q_i)`` of tree coordinates.

    An absolute angle of a body that sits on relative joints is the sum of the joint angles
    down the tree; its rate and acceleration follow with the same coefficients.
    """

    terms: tuple[tuple[int, float], ...]
    unit: str = "rad"
    kind: str = "angle"


@dataclass
class TreeSystem:
    """A model in minimal coordinates, assembled by a rotor and its absorbers."""

    links: list[Link] = field(default_factory=list)
    forces: list[ForceKernel] = field(default_factory=list)
    channels: dict[str, Channel] = field(default_factory=dict)
    groups: dict[str, list[str]] = field(default_factory=dict)
    """Channel names collected under a role, e.g. ``{"swing": ["pm[0].0", ...]}``."""

    def add_link(self, link: Link) -> int:
        """Append a link and return its coordinate index."""
        if link.parent >= len(self.links) or link.parent < -1:
            raise ValueError(f"link {link.name!r}: parent {link.parent} does not exist yet")
        if any(existing.name == link.name for existing in self.links):
            raise ValueError(f"duplicate link name {link.name!r}")
        self.links.append(link)
        return len(self.links) - 1

    def add_force(self, kernel: ForceKernel) -> None:
        """Add a generalised-force kernel (see :data:`ForceKernel`)."""
        self.forces.append(kernel)

    def add_channel(self, name: str, channel: Channel, role: str | None = None) -> None:
        if name in self.channels:
            raise ValueError(f"duplicate channel {name!r}")
        self.channels[name] = channel
        if role:
            self.groups.setdefault(role, []).append(name)

    @property
    def size(self) -> int:
        """Number of coordinates (= links)."""
        return len(self.links)

    def generalised_forces(self, xm, t, q, q_t) -> list:
        """Sum of all force kernels as a list of length :attr:`size` (backend expressions)."""
        total: list = [xm.real(0.0)] * self.size
        for kernel in self.forces:
            for index, value in kernel(xm, t, q, q_t):
                total[index] = total[index] + value
        return total
