"""Split a large :class:`~cpva_mbs.mechanics.TreeSystem` into kinematic trees of at most
``capacity`` coordinates, so that each gets a *symbolic* force function (Exudyn 1.13.6 aborts
on symbolic vectors of 8 or more entries, see :data:`cpva_mbs.run.exudyn.assembly.SYMBOLIC_MAX_SIZE`).

The trunk (the rotor links every absorber hangs on) is copied into every tree; the adapter ties
each copy to the original by a coordinate constraint ``q_copy = q_trunk`` (so the split needs
the implicit solver). A copy has no mass, inertia or damping: the original carries them, and
a generalised force on a copy acts on the trunk coordinate through the constraint. The
branches hanging off the trunk are packed into the trees so that every force kernel and every
:class:`~cpva_mbs.mechanics.PoseBody` reads and writes coordinates of ONE tree only; which
coordinates a kernel uses is found by evaluating it once (plain-Python backend, at the initial
state) on vectors that record the indices read.

Pure Python (no Exudyn): the adapter turns a :class:`Partition` into Exudyn items.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.core.xmath import PYMATH


@dataclass
class Part:
    """One kinematic tree of the split: ``members[j]`` is the original coordinate of local
    coordinate ``j`` (trunk first, then branch links in original order: parents precede
    children); ``local`` is the inverse map; ``kernels`` and ``bodies`` act on this tree."""

    members: list[int]
    local: dict[int, int]
    kernels: list = field(default_factory=list)
    bodies: list = field(default_factory=list)


@dataclass
class Partition:
    """``parts[0]`` holds the original trunk; the trunk links of the other parts are copies."""

    trunk: list[int]
    parts: list[Part]

    def home(self, index: int) -> tuple[int, int]:
        """``(part, local index)`` where original coordinate ``index`` is stored (the trunk:
        in part 0)."""
        for p, part in enumerate(self.parts):
            if index in part.local and (p == 0 or index not in self.trunk):
                return p, part.local[index]
        raise KeyError(index)


class _Recorder:
    """A coordinate vector that records which indices a kernel reads."""

    def __init__(self, values, seen: set):
        self.values, self.seen = values, seen

    def __getitem__(self, i):
        self.seen.add(i)
        return self.values[i]


def kernel_coordinates(tree: TreeSystem, kernel) -> set[int]:
    """Coordinates that ``kernel`` reads (``q[i]`` or ``q_t[i]``) or writes, found by one
    plain-Python evaluation at the initial state (kernels must not branch in Python on
    values; :mod:`cpva_mbs.core.xmath`)."""
    seen: set = set()
    q0 = [link.q0 for link in tree.links]
    v0 = [link.v0 for link in tree.links]
    saved = [s.current for s in tree.states]
    for s in tree.states:
        s.current = float(s.initial)
    try:
        written = kernel(PYMATH, 0.0, _Recorder(q0, seen), _Recorder(v0, seen))
        seen.update(i for i, _ in written)
    finally:
        for s, value in zip(tree.states, saved):
            s.current = value
    return seen


def _subtree_roots(tree: TreeSystem, trunk: set) -> dict[int, int]:
    """Map every non-trunk link to the root of its branch (its topmost non-trunk ancestor)."""
    root: dict[int, int] = {}
    for i, link in enumerate(tree.links):  # parents precede children
        if i in trunk:
            continue
        root[i] = i if link.parent in trunk or link.parent < 0 else root[link.parent]
    return root


def partition(tree: TreeSystem, capacity: int) -> Partition | None:
    """Split ``tree`` into parts of at most ``capacity`` coordinates, or ``None`` when that
    is impossible (a kernel couples more coordinates than fit, or the trunk is too large)."""
    n = tree.size
    trunk = {i for i, link in enumerate(tree.links) if link.parent < 0}
    # Grow the trunk down the largest branch until every branch fits beside it.
    while True:
        if len(trunk) >= capacity:
            return None
        root = _subtree_roots(tree, trunk)
        sizes: dict[int, int] = {}
        for r in root.values():
            sizes[r] = sizes.get(r, 0) + 1
        if not sizes:
            return None
        largest = max(sizes, key=lambda r: (sizes[r], -r))
        if len(trunk) + sizes[largest] <= capacity:
            break
        trunk.add(largest)
    # Branches coupled by a kernel or a body must share a tree: union-find over branch roots.
    parent = {r: r for r in sizes}

    def find(r):
        while parent[r] != r:
            parent[r] = parent[parent[r]]
            r = parent[r]
        return r

    users = []  # (kind, item, coordinates)
    for kernel in tree.forces:
        try:
            coords = kernel_coordinates(tree, kernel)
        except Exception:  # a kernel that cannot run in plain Python: keep the single tree
            return None
        users.append(("kernel", kernel, coords))
    for body in tree.bodies:
        coords = {body.coordinate} | {i for i, _ in body.carrier}
        users.append(("body", body, coords))
    for _, _, coords in users:
        if any(not 0 <= i < n for i in coords):
            return None
        roots = sorted({find(root[i]) for i in coords if i not in trunk})
        for r in roots[1:]:
            parent[find(r)] = find(roots[0])
    groups: dict[int, list[int]] = {}
    for r in sorted(sizes):
        groups.setdefault(find(r), []).append(r)
    group_size = {g: sum(sizes[r] for r in rs) for g, rs in groups.items()}
    room = capacity - len(trunk)
    if any(size > room for size in group_size.values()):
        return None
    # First-fit decreasing packing of the groups into parts (deterministic order).
    bins: list[list[int]] = []
    load: list[int] = []
    # A branch that carries a pin gets a tree of its own: a pin's markers cost in proportion
    # to the links of their tree (Exudyn recomputes the tree's kinematics for each marker;
    # measured: a pin on a 7-link tree costs 1.3x one on a 4-link tree).
    pinned = {find(root[i]) for pin in tree.pins for i in (pin.link_a, pin.link_b) if i not in trunk}
    for g in sorted(groups, key=lambda g: (-group_size[g], g)):
        for b in range(len(bins)):
            if g not in pinned and not (set(bins[b]) & pinned) and load[b] + group_size[g] <= room:
                bins[b].append(g)
                load[b] += group_size[g]
                break
        else:
            bins.append([g])
            load.append(group_size[g])
    trunk_list = sorted(trunk)
    parts = []
    branch_of = {i: find(root[i]) for i in root}
    for b in bins:
        members = trunk_list + [i for i in range(n) if i not in trunk and branch_of[i] in b]
        parts.append(Part(members, {i: j for j, i in enumerate(members)}))
    if not parts:
        return None
    group_part = {g: p for p, b in enumerate(bins) for g in b}
    for kind, item, coords in users:
        branch = [branch_of[i] for i in coords if i not in trunk]
        p = group_part[branch[0]] if branch else 0
        (parts[p].kernels if kind == "kernel" else parts[p].bodies).append(item)
    return Partition(trunk_list, parts)
