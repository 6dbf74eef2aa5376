"""Solver-neutral description of a planar multibody system in minimal coordinates.

Rotors and absorber morphologies describe what they add to a model as a :class:`TreeSystem`:
links of a kinematic tree (every body rotates about the rotor axis or hangs on a parent body
by a revolute/prismatic joint), viscous joint damping, generalised forces written as kernels
against a math backend (:mod:`cpva_mbs.core.xmath`), and named output channels. The Exudyn adapter
(:mod:`cpva_mbs.run.exudyn`) turns it into one ``ObjectKinematicTree``; nothing here imports Exudyn.

Minimal coordinates matter for speed: they allow explicit integrators with large steps
(measured: RK44 at 2e-3 s runs the 40 s point-mass case in 0.2 s).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Literal, Sequence

from cpva_mbs.core.xmath import cubic_step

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
    joint_rotation : float
        Constant rotation of the joint frame relative to the parent's frame, rad (sets the
        direction of a prismatic joint; this link's frame and its children follow it).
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
    joint_rotation: float = 0.0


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
class InertiaPolynomials:
    """The inertia functions of a one-coordinate body as power series in its coordinate s.

    A body whose pose is a known function of one coordinate s has the kinetic energy
    ``T = 1/2 A(s) w^2 + B(s) w s' + 1/2 C(s) s'^2`` (w: carrier rate), with
    ``A = sum m|p|^2 + I``, ``B = sum m (p x p') + I g'``, ``C = sum m|p'|^2 + I g'^2`` over
    its rigid elements. ``coefficients[k]`` holds the power-series coefficients of A, B, C
    (k = 0, 1, 2) in s itself (lowest order first, s in rad or m), valid on [lo, hi].
    Derivatives come from the same polynomials, so the mass matrix and the velocity forces
    derive from one Lagrangian; the mass matrix is read from a fine table of them
    (:meth:`table_values`, < 1e-8), so energy is conserved to that level. Plain powers of s
    keep the recorded symbolic expressions small (Exudyn's expression trees do not share
    subexpressions).
    """

    lo: float
    hi: float
    coefficients: tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]
    max_error: float = 0.0

    TABLE_POINTS = 8192
    """Intervals of the uniform table used by :meth:`table_values`: linear interpolation
    between exact polynomial values has a relative error ~ (range/8192)^2/8 |f''/f| < 1e-8."""

    @classmethod
    def fit(cls, function, lo: float, hi: float, *, tolerance: float = 1e-10, max_degree: int = 40):
        """Chebyshev interpolation of ``function(s) -> (A, B, C)`` (vectorised over s) on
        [lo, hi], converted to powers of s; the degree is raised until the relative error of
        the power series on a 4x finer grid is below ``tolerance``."""
        from cpva_mbs.core.xmath import power_series_fit

        if not (hi > lo and max(abs(lo), abs(hi)) <= 1.5):
            raise ValueError(f"fit interval must be inside [-1.5, 1.5] (powers of s), got [{lo}, {hi}]")
        coefficients, error = power_series_fit(function, lo, hi, tolerance, max_degree, "inertia functions",
                                               relative=True, check_points=801)
        return cls(lo, hi, coefficients, error)  # type: ignore[arg-type]

    def __post_init__(self) -> None:
        # Highest order first, zipped, for a single Horner loop over A, B, C.
        length = max(len(c) for c in self.coefficients)
        padded = [tuple(c) + (0.0,) * (length - len(c)) for c in self.coefficients]
        object.__setattr__(self, "_horner", tuple(zip(*(reversed(c) for c in padded))))
        object.__setattr__(self, "_table", None)

    def values(self, s: float) -> tuple[float, float, float]:
        """(A, B, C) at s (plain floats; kg m^2)."""
        u = float(s)
        a = b = c = 0.0
        for ka, kb, kc in self._horner:  # type: ignore[attr-defined]
            a = a * u + ka
            b = b * u + kb
            c = c * u + kc
        return a, b, c

    def table_values(self, s: float) -> tuple[float, float, float]:
        """(A, B, C) at s by linear interpolation in a fine table of the polynomials: ~4x
        cheaper than :meth:`values` for the Python mass-matrix function that Exudyn calls at
        every solver stage. Outside [lo, hi] the end intervals extend."""
        table = self._table  # type: ignore[attr-defined]
        if table is None:
            import numpy as np

            # numpy's polyval is the same Horner recurrence as values(), so the same floats
            x = np.linspace(self.lo, self.hi, self.TABLE_POINTS + 1)
            columns = [np.polynomial.polynomial.polyval(x, np.asarray(c, float)).tolist() for c in self.coefficients]
            table = list(zip(*columns))
            object.__setattr__(self, "_table", table)
        x = (float(s) - self.lo) * (self.TABLE_POINTS / (self.hi - self.lo))
        i = min(max(int(x), 0), self.TABLE_POINTS - 1)
        f = x - i
        a0, b0, c0 = table[i]
        a1, b1, c1 = table[i + 1]
        return a0 + (a1 - a0) * f, b0 + (b1 - b0) * f, c0 + (c1 - c0) * f

    def derivatives(self, xm, s):
        """(A', B', C') at s, backend expressions (d/ds), Horner in s."""
        rows = getattr(self, "_derivative_rows", None)
        if rows is None:  # the derivative's coefficients, highest first: once, not per call
            rows = tuple(tuple(reversed([k * a for k, a in enumerate(c)][1:] or [0.0])) for c in self.coefficients)
            object.__setattr__(self, "_derivative_rows", rows)
        out = []
        for d in rows:
            acc = d[0]
            for a in d[1:]:
                acc = acc * s + a
            out.append(acc)
        return out[0], out[1], out[2]

    def eliminated(self, *, tolerance: float = 1e-10, max_degree: int = 60) -> "EliminatedBody":
        """The body's equations solved for its own acceleration (:class:`EliminatedBody`),
        fitted once per process for equal polynomials (a hand-over rebuilds its trees)."""
        cached = getattr(self, "_eliminated", None)
        if cached is None:
            key = (self.lo, self.hi, self.coefficients, tolerance, max_degree)
            cached = _ELIMINATED.get(key)
            if cached is None:
                cached = EliminatedBody.fit(self, tolerance=tolerance, max_degree=max_degree)
                if len(_ELIMINATED) >= 256:  # a bound for long sweeps in one process
                    _ELIMINATED.clear()
                _ELIMINATED[key] = cached
            object.__setattr__(self, "_eliminated", cached)
        return cached

    def linear_order_squared(self) -> float:
        """``-A''(0) / (2 C(0))``: the small-swing order^2 of the body at constant carrier
        speed (potential -1/2 A w^2), valid when s = 0 is the central pose."""
        a2 = 2.0 * self.coefficients[0][2]
        return -a2 / (2.0 * self.coefficients[2][0])


@dataclass(frozen=True)
class MomentPolynomials:
    """The first mass moment of a one-coordinate body in its carrier's frame as power series
    in its coordinate s: ``S(s) = sum m p(s)`` over its rigid elements (p: an element's
    centre of mass in the carrier frame, measured from the rotor axis), kg m.
    ``coefficients = (x series, y series)``, lowest order first, valid on [lo, hi]. Gravity
    needs it: the body's potential in a uniform field g (ground frame) is ``-g . R(theta) S(s)``
    with theta the carrier's absolute angle (:mod:`cpva_mbs.mechanics.gravity`)."""

    lo: float
    hi: float
    coefficients: tuple[tuple[float, ...], tuple[float, ...]]
    max_error: float = 0.0

    @classmethod
    def fit(cls, function, lo: float, hi: float, *, tolerance: float = 1e-10,
            max_degree: int = 40) -> "MomentPolynomials":
        """Chebyshev interpolation of ``function(s) -> (Sx, Sy)`` (kg m, vectorised over s) on
        [lo, hi], converted to powers of s; the error is relative to the largest |S| there."""
        import numpy as np

        from cpva_mbs.core.xmath import power_series_fit

        if not (hi > lo and max(abs(lo), abs(hi)) <= 1.5):
            raise ValueError(f"fit interval must be inside [-1.5, 1.5] (powers of s), got [{lo}, {hi}]")

        grid = np.linspace(lo, hi, 201)
        scale = max(float(np.abs(np.asarray(function(grid), float)).max()), 1e-300)

        def both(s):  # one fixed common scale: a component that is identically zero fits as zero
            return np.asarray(function(s), float) / scale

        series, error = power_series_fit(both, lo, hi, tolerance, max_degree, "first mass moment",
                                         check_points=801)
        return cls(lo, hi, tuple(tuple(c * scale for c in row) for row in series), error)  # type: ignore[arg-type]

    def values(self, xm, s):
        """``(Sx, Sy)`` at s (float, array or backend expression), kg m."""
        return horner(list(self.coefficients[0]), s), horner(list(self.coefficients[1]), s)

    def derivatives(self, xm, s):
        """``(dSx/ds, dSy/ds)`` at s, kg m per unit of s."""
        out = []
        for row in self.coefficients:
            d = [k * c for k, c in enumerate(row)][1:] or [0.0]
            out.append(horner(d, s))
        return out[0], out[1]


_ELIMINATED: dict = {}
"""The fitted :class:`EliminatedBody` of each body's polynomials (and the fit's settings)."""


def horner(coefficients, s):
    """Power series ``sum c_k s^k`` (lowest order first) by Horner's rule; works on floats,
    arrays and symbolic expressions."""
    acc = coefficients[-1]
    for c in reversed(coefficients[:-1]):
        acc = acc * s + c
    return acc


@dataclass(frozen=True)
class EliminatedBody:
    """A one-coordinate body's Lagrange equation solved for its own acceleration.

    With the kinetic energy of :class:`InertiaPolynomials` (carrier rate w, coordinate s), the
    body's equation ``B w' + C s'' = 1/2 A' w^2 - 1/2 C' s'^2 + Q_s`` gives

    ``s'' = R1 w^2 + R2 s'^2 + G Q_s - beta w'``,

    and its effect on the carrier's equations, once s'' is substituted, is an added inertia
    ``D`` (on w') and the force ``h = P1 s'^2 + P2 w s' + P3 w^2 - beta Q_s``, with

    ``D = A - B^2/C``, ``beta = B/C``, ``G = 1/C``, ``R1 = A'/(2C)``, ``R2 = -C'/(2C)``,
    ``P1 = -B' + beta C'/2``, ``P2 = -A'``, ``P3 = -beta A'/2``.

    Each is a piecewise power series in s on :attr:`PIECES` equal intervals of the body's
    range (fitted to ``tolerance`` relative to the function's largest magnitude), so that an
    explicit integrator needs no mass matrix: the engine evaluates them in its recorded
    (symbolic) right-hand side, where a piece is picked by nested ``where`` (lazy in Exudyn)
    and low-degree pieces cost ~3x less than one high-degree series over the whole range.
    Units: kg m^2 (D, P1, P2), 1 (beta), 1/(kg m^2) (G), 1/rad (R1, R2), kg m^2 (P3).
    """

    lo: float
    hi: float
    pieces: tuple
    """``(lower bound, {name: coefficients})`` per interval, lowest first."""
    max_error: float

    NAMES = ("D", "beta", "G", "R1", "R2", "P1", "P2", "P3")
    PIECES = 8

    @classmethod
    def fit(cls, inertia: "InertiaPolynomials", *, tolerance: float = 1e-10, max_degree: int = 60,
            pieces: int | None = None) -> "EliminatedBody":
        import numpy as np

        from cpva_mbs.core.xmath import power_series_fit

        coefs = [np.asarray(c, float) for c in inertia.coefficients]
        ders = [np.polynomial.polynomial.polyder(c) if len(c) > 1 else np.zeros(1) for c in coefs]

        def values(s):
            a, b, c = (np.polynomial.polynomial.polyval(s, k) for k in coefs)
            da, db, dc = (np.polynomial.polynomial.polyval(s, k) for k in ders)
            beta = b / c
            return np.stack([a - b * b / c, beta, 1.0 / c, 0.5 * da / c, -0.5 * dc / c,
                             -db + 0.5 * beta * dc, -da, -0.5 * beta * da])

        count = pieces or cls.PIECES
        edges = np.linspace(inertia.lo, inertia.hi, count + 1)
        # the error is measured against each function's magnitude over the WHOLE range
        scale = np.abs(values(np.linspace(inertia.lo, inertia.hi, 2001))).max(axis=1)
        scale = np.where(scale > 0, scale, 1.0)  # an identically zero row (a constant C: C' = 0) fits as zero
        out, worst = [], 0.0

        def scaled(s, a=None):
            return values(s) / scale[:, None]

        for k in range(count):
            series, error = power_series_fit(scaled, float(edges[k]), float(edges[k + 1]), tolerance, max_degree,
                                             ", ".join(cls.NAMES))
            out.append((float(edges[k]), {n: tuple(x * sc for x in c) for n, c, sc in zip(cls.NAMES, series, scale)}))
            worst = max(worst, error)
        return cls(inertia.lo, inertia.hi, tuple(out), worst)

    def __call__(self, name: str, s, xm=None):
        """Value of one of :attr:`NAMES` at s (float, array or expression): the piece is
        chosen by a balanced tree of ``xm.where`` (``xm`` None: NumPy/Python semantics by
        comparison, for plain floats only)."""
        pieces = self.pieces

        def pick(first: int, last: int):
            if first == last:
                return horner(pieces[first][1][name], s)
            middle = (first + last + 1) // 2
            if xm is None:
                return pick(first, middle - 1) if s < pieces[middle][0] else pick(middle, last)
            return xm.where(s < pieces[middle][0], pick(first, middle - 1), pick(middle, last))

        return pick(0, len(pieces) - 1)


@dataclass
class PoseBody:
    """A rigid body (or set of rigid elements) moving in its carrier's frame along a path
    fixed by ONE coordinate, e.g. the trapezoidal four-bar pendulum.

    Closed-loop mechanisms have no joint that a kinematic tree can carry, but their exact
    kinematics is known in closed form; the body's inertia is then fully described by
    :class:`InertiaPolynomials`. Its coordinate is a tree link that the morphology adds as a
    massless revolute joint on the carrier (``mass = inertia = 0``); the engine adds the
    body's mass matrix and velocity forces (Lagrange's equations):

    * mass: ``M[c_i, c_j] += c_i c_j A``, ``M[c_i, s] += c_i B``, ``M[s, s] += C``;
    * force: carrier ``Q_t = -B' s'^2 - A' w s'`` (times c_i), body ``Q_s = 1/2 A' w^2 - 1/2 C' s'^2``.

    Parameters
    ----------
    name : str
    carrier : tuple of (int, float)
        Absolute carrier angle as ``sum(c_i q_i)`` (the ``"rotor"`` channel's terms).
    coordinate : int
        The body's coordinate s.
    inertia : InertiaPolynomials
    limits : (float, float)
        Range of s where the kinematics (and the fit) is valid; leaving it fails the run.
    """

    name: str
    carrier: tuple[tuple[int, float], ...]
    coordinate: int
    inertia: InertiaPolynomials
    limits: tuple[float, float]
    limit_violation: dict | None = None
    """When set, leaving :attr:`limits` is reported as this violation of the body model's
    validity (``kind``, ``message`` with ``{time}`` and ``{value}``, ...; see
    :attr:`TreeSystem.motion_checks`), e.g. a rolling roller past its slot end."""
    first_moment: "MomentPolynomials | None" = None
    """The body's first mass moment in the carrier frame (:class:`MomentPolynomials`), which
    gravity acts through; None for a body that has not described it (a model with gravity
    refuses it)."""

    def forces(self, xm, t, q, q_t):
        """Velocity-dependent generalised forces (see class docstring)."""
        a_d, b_d, c_d = self.inertia.derivatives(xm, q[self.coordinate])
        sd = q_t[self.coordinate]
        w = None
        for index, coefficient in self.carrier:
            term = coefficient * q_t[index]
            w = term if w is None else w + term
        q_carrier = -b_d * sd * sd - a_d * w * sd
        out = [(self.coordinate, 0.5 * a_d * w * w - 0.5 * c_d * sd * sd)]
        out += [(i, c * q_carrier) for i, c in self.carrier]
        return out

    def mass_entries(self, s: float):
        """Mass-matrix entries ``[((i, j), value), ...]`` (floats) at coordinate value s."""
        a, b, c = self.inertia.table_values(s)
        k = self.coordinate
        out = [((k, k), c)]
        for i, ci in self.carrier:
            out.append(((i, k), ci * b))
            out.append(((k, i), ci * b))
            for j, cj in self.carrier:
                out.append(((i, j), ci * cj * a))
        return out


@dataclass
class EventBody:
    """A pendulum whose rollers switch between contact modes (rolling, sliding, lifted) at
    events, on a carrier: the equations of :mod:`cpva_mbs.contact.roller_events` (compliant
    normal contact, rigid tangential contact). Its five coordinates ``(X, Y, gamma, psi_A,
    psi_B)`` are massless tree links on the carrier; the engine integrates them with the
    carrier in one explicit ODE, updates :attr:`modes` at the start of every step
    (:func:`cpva_mbs.contact.roller_events.next_modes`, zeroing the slip of a roller that
    starts to roll) and keeps :attr:`aux` (the kernel's per-roller quantities there).

    Parameters
    ----------
    name : str
        The pendulum (its rollers are ``name + ".A"``, ``".B"``).
    carrier : tuple of (int, float)
        Absolute carrier angle as ``sum(c_i q_i)``.
    coordinates : tuple of 5 int
    parameters : numpy.ndarray
        :func:`cpva_mbs.contact.roller_events.pendulum_parameters` of one real pendulum.
    scale : float
        Real pendula this one stands for (their inertia and torques on the carrier).
    modes : numpy.ndarray
        The two rollers' current modes (int64, mutable).
    """

    name: str
    carrier: tuple[tuple[int, float], ...]
    coordinates: tuple[int, ...]
    parameters: object
    scale: float
    modes: object
    aux: object = None
    initial_modes: tuple[int, int] = (0, 0)
    kind: int = 0
    """The slots: :data:`cpva_mbs.contact.roller_events.CIRCULAR` (0) or ``CURVED`` (1)."""


@dataclass
class DiscreteState:
    """A state updated once per time step from the end-of-step coordinates (a play operator
    for hysteresis or stiction, say), constant within a step.

    Force kernels read it through :attr:`current`, which the engine sets to a symbolic
    variable while recording and to the stored history when evaluating results.

    Parameters
    ----------
    name : str
    initial : float
    update : callable
        ``update(q, q_t, value) -> new value`` with Python floats (lists q, q_t).
    """

    name: str
    initial: float
    update: Callable[[list, list, float], float]
    current: object = None

    def __post_init__(self) -> None:
        if self.current is None:
            self.current = self.initial


@dataclass(frozen=True)
class SineTorque:
    """A force kernel (:data:`ForceKernel`) that is also data: the ramped sum of sines
    T(t) = S(t) sum_i T_i sin(n_i x + phi_i) (N m) on ``coordinate``, with x = ``speed`` t
    (rad/s times s) or, with ``angle``, the coordinate itself (rad), and S the cubic step from
    0 at t = 0 to 1 at ``ramp_time`` (s; none when 0). A solver adapter may evaluate it in
    compiled code from these fields (:meth:`packed`) instead of calling it."""

    coordinate: int
    orders: tuple[float, ...]
    amplitudes: tuple[float, ...]  # N m
    phases: tuple[float, ...]  # rad
    speed: float  # rad/s
    ramp_time: float  # s
    angle: bool = False

    def __call__(self, xm, t, q, q_t):
        base = q[self.coordinate] if self.angle else self.speed * t
        total = xm.real(0.0)
        for order, amplitude, phase in zip(self.orders, self.amplitudes, self.phases):
            total = total + amplitude * xm.sin(order * base + phase)
        if self.ramp_time > 0:
            total = cubic_step(xm, t, 0.0, xm.real(0.0), self.ramp_time, xm.real(1.0)) * total
        return [(self.coordinate, total)]

    def packed(self):
        """The fields as one float array: [coordinate, angle (0/1), speed, ramp_time, count,
        orders..., amplitudes..., phases...]."""
        import numpy as np

        return np.array([self.coordinate, float(self.angle), self.speed, self.ramp_time, len(self.orders),
                         *self.orders, *self.amplitudes, *self.phases], float)


NO_SINE_TORQUE = (-1.0,)
"""The :meth:`SineTorque.packed` of no torque (a negative coordinate)."""


@dataclass
class PinJoint:
    """An ideal planar revolute joint closing a loop of the tree: point ``point_a`` of link
    ``link_a`` coincides with point ``point_b`` of link ``link_b`` (link frames, m). A
    constraint: the model then needs the implicit solver."""

    link_a: int
    point_a: tuple[float, float]
    link_b: int
    point_b: tuple[float, float]


@dataclass
class TreeSystem:
    """A model in minimal coordinates, assembled by a rotor and its absorbers."""

    links: list[Link] = field(default_factory=list)
    forces: list[ForceKernel] = field(default_factory=list)
    bodies: list[PoseBody] = field(default_factory=list)
    states: list[DiscreteState] = field(default_factory=list)
    pins: list[PinJoint] = field(default_factory=list)
    diagnostics: dict = field(default_factory=dict)
    """``name -> kernel(xm, t, q, q_t)``: quantities evaluated on the stored result with NumPy
    (contact forces, penetrations...), saved in ``Result.extra``."""
    checks: list = field(default_factory=list)
    """``(message, kernel)``: the run has failed from the first sample where
    ``kernel(xm, t, q, q_t) > 0``; ``message`` may use ``{time}`` and ``{value}``."""
    recoveries: list = field(default_factory=list)
    """``recover(t, q, q_t, q_tt) -> {name: array}``: quantities that need the accelerations
    (reactions recovered from the motion, e.g. rolling contact forces), evaluated on the stored
    run with NumPy (columns ``q[i]``) and saved in ``Result.extra`` like :attr:`diagnostics`."""
    motion_checks: list = field(default_factory=list)
    """``check(t, signals) -> (first sample index, details dict) or None``, run after
    :attr:`recoveries` on the stored run (``signals``: every diagnostic by name); the run has
    failed from the first violating sample, ``details["message"]`` says why."""
    event_bodies: list[EventBody] = field(default_factory=list)
    """Pendula with contact events (:class:`EventBody`): explicit solvers only."""
    handback: dict = field(default_factory=dict)
    """``pendulum name -> [kernel(xm, t, q, q_t), ...]``: a detailed contact model's test that a
    simpler one would hold again (> 0 when it would), per pendulum; see
    :mod:`cpva_mbs.run.handover`."""
    gravity: tuple[float, float] | None = None
    """The uniform gravitational acceleration in the ground frame ``(g_x, g_y)``, m/s^2, or None
    (weightless). The model's assembly sets it before the rotor and the absorbers build, so
    that a component whose bodies are not tree links or pose bodies (the contact-event
    pendula) can add its own weight; :mod:`cpva_mbs.mechanics.gravity` adds the rest."""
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

    def add_body(self, body: PoseBody) -> None:
        """Add a one-coordinate body (:class:`PoseBody`) on a massless placeholder link."""
        link = self.links[body.coordinate]
        if link.mass != 0.0 or link.inertia != 0.0:
            raise ValueError(f"body {body.name!r}: its coordinate link must be massless")
        self.bodies.append(body)

    def add_state(self, state: DiscreteState) -> DiscreteState:
        """Add a per-step discrete state; kernels read ``state.current``."""
        if any(existing.name == state.name for existing in self.states):
            raise ValueError(f"duplicate state name {state.name!r}")
        self.states.append(state)
        return state

    def coordinate_limits(self) -> list[tuple[int, float, float, str]]:
        """``(coordinate, lo, hi, body name)`` for every coordinate with a validity range."""
        return [(b.coordinate, b.limits[0], b.limits[1], b.name) for b in self.bodies]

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
        for body in self.bodies:
            for index, value in body.forces(xm, t, q, q_t):
                total[index] = total[index] + value
        return total
