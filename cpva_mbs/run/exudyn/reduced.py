"""Models of axial bodies and one-coordinate pose bodies as ONE explicit ODE, no mass matrix.

Exudyn 1.13.6 has no symbolic mass-matrix user function, and a Python one costs about 5 us a
call through pybind (measured: 1.2 s of callback overhead alone for the 40 s trapezoidal
order-2 case at RK67's eight stages a step). When every link of a tree either turns about the
rotor axis (an *axial* link: revolute joint on the axis, under the ground or another axial
link) or is the coordinate of a :class:`~cpva_mbs.mechanics.PoseBody`, the equations can be
solved for the accelerations in closed form: the axial links have a constant mass matrix
``M_c`` and each pose body adds a rank-one, configuration-dependent term on its carrier. With
the body's equation solved for its own acceleration (:class:`~cpva_mbs.mechanics.EliminatedBody`)
and Sherman-Morrison on the carrier block,

    g     = Q_axial + c * sum_k h_k                 (h_k: the body's force on its carrier)
    q''_R = M_c^-1 g - u D (u . g) / (1 + kappa D)  (u = M_c^-1 c, kappa = c . u, D = sum D_k)
    w'    = (u . g) / (1 + kappa D)                 (the carrier's acceleration)
    s''_k = R1 w^2 + R2 s'^2 + G Q_s - beta w'

Exudyn then integrates ``I q'' = f(t, q, q')`` with ``f`` recorded as a symbolic expression
(an ``ObjectGenericODE2`` with identity mass matrix): the same equations as the kinematic tree
with the Python mass matrix, without any Python call per stage. From 8 coordinates on, where
Exudyn's symbolic vectors abort, ``f`` is :class:`CompiledAccelerations` instead: one Python call
per stage into a Numba-compiled loop. All bodies must share one
carrier (the rotor, or a DMF's secondary). Pure description-to-Exudyn glue: the mechanics
live in :mod:`cpva_mbs.mechanics`.
"""
from __future__ import annotations

import numpy as np

from cpva_mbs.mechanics import NO_SINE_TORQUE, SineTorque, TreeSystem
from cpva_mbs.mechanics.gravity import BodyWeight


def _body_coordinates(tree: TreeSystem) -> set[int]:
    """Coordinates of the pose bodies and of the event bodies."""
    return {b.coordinate for b in tree.bodies} | {i for e in tree.event_bodies for i in e.coordinates}


def _axial(tree: TreeSystem) -> list[int] | None:
    """Indices of the axial links, or None when a link is neither axial nor a body coordinate."""
    bodies = _body_coordinates(tree)
    axial: list[int] = []
    for i, link in enumerate(tree.links):
        if i in bodies:
            if link.parent in bodies or link.mass != 0.0 or link.inertia != 0.0:
                return None
            continue
        if link.joint != "revolute_z" or tuple(link.joint_position) != (0.0, 0.0):
            return None
        if link.parent >= 0 and link.parent not in axial:
            return None
        axial.append(i)
    return axial


def eligible(tree: TreeSystem, max_size: int | None) -> bool:
    """True when ``tree`` can run as one eliminated ODE (see the module docstring): pose
    bodies on one common carrier, every other link axial, no pins, fewer than ``max_size``
    coordinates (the symbolic-vector limit; None: any size, for :class:`CompiledAccelerations`)."""
    if not (tree.bodies or tree.event_bodies) or tree.pins or (max_size is not None and tree.size >= max_size):
        return False
    if tree.event_bodies and max_size is not None:  # their equations have no recorded (symbolic) form
        return False
    if _axial(tree) is None:
        return False
    carriers = {tuple(sorted(b.carrier)) for b in list(tree.bodies) + list(tree.event_bodies)}
    return len(carriers) == 1


def constant_mass_matrix(tree: TreeSystem) -> np.ndarray:
    """Mass matrix of the axial links (kg m^2), n x n: each link's inertia about the axis on
    the sum of the joint angles down to it."""
    n = tree.size
    out = np.zeros((n, n))
    bodies = _body_coordinates(tree)
    for i, link in enumerate(tree.links):
        if i in bodies:
            continue
        a = np.zeros(n)
        k = i
        while k >= 0:
            a[k] = 1.0
            k = tree.links[k].parent
        out += (link.inertia + link.mass * (link.com[0] ** 2 + link.com[1] ** 2)) * np.outer(a, a)
    return out


def _sum(terms):
    total = None
    for term in terms:
        total = term if total is None else total + term
    return total


def accelerations(xm, tree: TreeSystem, t, q, q_t) -> list:
    """The accelerations of every coordinate (rad/s^2, m/s^2) as backend expressions (module
    docstring); ``xm`` is any :mod:`cpva_mbs.core.xmath` backend, so the same function is checked
    against NumPy in the tests."""
    n = tree.size
    axial = _axial(tree)
    if axial is None:
        raise ValueError("tree is not eligible for the eliminated ODE")
    q_ext: list = [None] * n
    for kernel in tree.forces:
        for index, value in kernel(xm, t, q, q_t):
            q_ext[index] = value if q_ext[index] is None else q_ext[index] + value
    for i, link in enumerate(tree.links):
        if link.damping:
            term = -link.damping * q_t[i]
            q_ext[i] = term if q_ext[i] is None else q_ext[i] + term
    carrier = tree.bodies[0].carrier
    c = np.zeros(n)
    for i, ci in carrier:
        c[i] += ci
    m_c = constant_mass_matrix(tree)[np.ix_(axial, axial)]
    m_inv = np.linalg.inv(m_c)
    cr = c[axial]
    u = m_inv @ cr
    kappa = float(cr @ u)
    w = _sum(ci * q_t[i] for i, ci in carrier)
    h_terms, d_terms = [], []
    for body in tree.bodies:
        e = body.inertia.eliminated()
        s, v = q[body.coordinate], q_t[body.coordinate]
        h = e("P1", s, xm) * (v * v) + e("P2", s, xm) * (w * v) + e("P3", s, xm) * (w * w)
        if q_ext[body.coordinate] is not None:
            h = h - e("beta", s, xm) * q_ext[body.coordinate]
        h_terms.append(h)
        d_terms.append(e("D", s, xm))
    big_d = _sum(d_terms)
    g = []
    for j, i in enumerate(axial):
        gi = q_ext[i] if q_ext[i] is not None else None
        if cr[j]:
            term = cr[j] * _sum(h_terms)
            gi = term if gi is None else gi + term
        g.append(gi if gi is not None else xm.real(0.0))
    out: list = [xm.real(0.0)] * n
    if len(axial) == 1:
        # one carrier coordinate: (M_c + c^2 D) q'' = g, no Sherman-Morrison needed
        out[axial[0]] = g[0] / (m_c[0, 0] + cr[0] * cr[0] * big_d)
        w_t = cr[0] * out[axial[0]]
    else:
        ug = _sum(u[j] * g[j] for j in range(len(axial)) if u[j])
        denominator = 1.0 + kappa * big_d
        for j, i in enumerate(axial):
            mg = _sum(m_inv[j, jj] * g[jj] for jj in range(len(axial)) if m_inv[j, jj])
            correction = u[j] * big_d * ug / denominator if u[j] else None
            if mg is None:
                mg = xm.real(0.0)
            out[i] = mg - correction if correction is not None else mg
        w_t = ug / denominator
    for body in tree.bodies:
        e = body.inertia.eliminated()
        s, v = q[body.coordinate], q_t[body.coordinate]
        acc = e("R1", s, xm) * (w * w) + e("R2", s, xm) * (v * v) - e("beta", s, xm) * w_t
        if q_ext[body.coordinate] is not None:
            acc = acc + e("G", s, xm) * q_ext[body.coordinate]
        out[body.coordinate] = acc
    return out



def _eliminated_kernel(q, v, forces, damping, w_coords, w_index, w_coef, w_count, w_series, w_g,
                       coords, table, carrier, axial, cr, m_inv, u, kappa, out):  # pragma: no cover
    """The eliminated ODE's accelerations (see :class:`CompiledAccelerations`) into ``out``;
    scalar loops, compiled by Numba (coverage cannot see inside).

    The generalised forces are ``forces`` (the Python kernels', N m and N), plus the pose
    bodies' weights, less the links' viscous ``damping * v``. Weight ``j``
    (:class:`~cpva_mbs.mechanics.gravity.BodyWeight`, in its order of operations) acts on
    coordinate ``w_coords[j]`` and on the carrier terms ``w_coef[j, t] * q[w_index[j, t]]``,
    ``t < w_count[j]``, whose sum is the carrier's absolute angle; ``w_series[j, 0:4]`` are
    ``S_x, S_y, S_x', S_y'`` (kg m, lowest power first, zero-padded) and ``w_g[j]`` the field
    (m/s^2, ground frame)."""
    external = forces.copy()
    top = w_series.shape[2] - 1
    for j in range(w_coords.shape[0]):
        theta = 0.0
        for t in range(w_count[j]):
            ci = w_coef[j, t]
            term = q[w_index[j, t]] if ci == 1.0 else (0.0 if ci == 0.0 else ci * q[w_index[j, t]])
            theta = term if t == 0 else theta + term
        cos_t, sin_t = np.cos(theta), np.sin(theta)
        s = q[w_coords[j]]
        sx, sy, dx, dy = w_series[j, 0, top], w_series[j, 1, top], w_series[j, 2, top], w_series[j, 3, top]
        for p in range(top - 1, -1, -1):  # Horner, highest power first
            sx = sx * s + w_series[j, 0, p]
            sy = sy * s + w_series[j, 1, p]
            dx = dx * s + w_series[j, 2, p]
            dy = dy * s + w_series[j, 3, p]
        gx, gy = w_g[j, 0], w_g[j, 1]
        x, y = cos_t * sx - sin_t * sy, sin_t * sx + cos_t * sy  # the first moment in the ground frame, kg m
        external[w_coords[j]] += gx * (cos_t * dx - sin_t * dy) + gy * (sin_t * dx + cos_t * dy)
        q_theta = gy * x - gx * y
        for t in range(w_count[j]):
            ci = w_coef[j, t]
            if ci != 0.0:
                external[w_index[j, t]] += q_theta if ci == 1.0 else ci * q_theta
    for i in range(external.shape[0]):
        external[i] -= damping[i] * v[i]
    n_bodies, degree = coords.shape[0], table.shape[1]
    w = 0.0
    for i in range(q.shape[0]):
        w += carrier[i] * v[i]
    h_sum = 0.0
    d_sum = 0.0
    keep = np.empty((n_bodies, 4))
    for j in range(n_bodies):
        k = coords[j]
        s, sv = q[k], v[k]
        a = b = c = da = db = dc = 0.0
        for p in range(degree - 1, -1, -1):  # Horner, highest power first
            a = a * s + table[0, p, j]
            b = b * s + table[1, p, j]
            c = c * s + table[2, p, j]
            da = da * s + table[3, p, j]
            db = db * s + table[4, p, j]
            dc = dc * s + table[5, p, j]
        beta = b / c
        h_sum += (0.5 * beta * dc - db) * sv * sv - da * w * sv - 0.5 * beta * da * w * w - beta * external[k]
        d_sum += a - b * beta
        keep[j, 0], keep[j, 1], keep[j, 2], keep[j, 3] = c, beta, da, dc
    m = axial.shape[0]
    g = np.empty(m)
    ug = 0.0
    for jj in range(m):
        g[jj] = external[axial[jj]] + cr[jj] * h_sum
        ug += u[jj] * g[jj]
    w_t = ug / (1.0 + kappa * d_sum)  # Sherman-Morrison on the carrier block
    for jj in range(m):
        acc = -u[jj] * d_sum * w_t
        for kk in range(m):
            acc += m_inv[jj, kk] * g[kk]
        out[axial[jj]] = acc
    for j in range(n_bodies):
        k = coords[j]
        c, beta, da, dc = keep[j, 0], keep[j, 1], keep[j, 2], keep[j, 3]
        out[k] = (0.5 * da * w * w - 0.5 * dc * v[k] * v[k] + external[k]) / c - beta * w_t


def _packed_weights(weights: list) -> tuple:
    """The :class:`~cpva_mbs.mechanics.gravity.BodyWeight` kernels as the arrays of
    :func:`_eliminated_kernel`: ``(w_coords, w_index, w_coef, w_count, w_series, w_g)``; the
    slopes ``S'`` with the kernel's own coefficients ``k a_k``."""
    n = len(weights)
    terms = max((len(w.carrier) for w in weights), default=1)
    rows = [list(w.moment) + [[k * a for k, a in enumerate(r)][1:] or [0.0] for r in w.moment] for w in weights]
    width = max((len(r) for row in rows for r in row), default=1)
    coords = np.array([w.coordinate for w in weights], np.int64)
    index = np.zeros((n, terms), np.int64)
    coef = np.zeros((n, terms))
    count = np.array([len(w.carrier) for w in weights], np.int64)
    series = np.zeros((n, 4, width))
    field = np.zeros((n, 2))
    for j, w in enumerate(weights):
        for t, (i, ci) in enumerate(w.carrier):
            index[j, t], coef[j, t] = i, ci
        for r, row in enumerate(rows[j]):
            series[j, r, :len(row)] = row
        field[j] = w.g
    return coords, index, coef, count, series, field


_COMPILED: list = []


def _compiled_kernel():
    """:func:`_eliminated_kernel` compiled by Numba once per process (cached on disk)."""
    if not _COMPILED:
        _COMPILED.append(_njit(_eliminated_kernel))
    return _COMPILED[0]


_EVENT_KERNELS: dict = {}


def _njit(function):
    import numba

    try:  # cached beside its module (Numba renews the cache when that file changes)
        return numba.njit(cache=True)(function)
    except RuntimeError:  # no writable cache location: compile in every process (~13 s)
        return numba.njit(cache=False)(function)


def _compiled_event_kernel():
    """:func:`cpva_mbs.contact.roller_events.carrier_accelerations` compiled by Numba."""
    if "accelerations" not in _EVENT_KERNELS:
        from cpva_mbs.contact import roller_events

        _EVENT_KERNELS["accelerations"] = _njit(roller_events.carrier_accelerations)
    return _EVENT_KERNELS["accelerations"]


def _compiled(function):
    """``function`` compiled by Numba once per process (cached on disk beside its module)."""
    if function not in _EVENT_KERNELS:
        _EVENT_KERNELS[function] = _njit(function)
    return _EVENT_KERNELS[function]


def _compiled_force_kernel(function):
    """A force kernel's pure function ``(t, q, q_t, params, current, out)`` compiled by Numba
    (cached), for :meth:`CompiledAccelerations._forces`."""
    return _compiled(function)


def event_kernels():
    """``(step_modes, sample_signals)``: :func:`cpva_mbs.contact.roller_events.step_modes` and
    :func:`~cpva_mbs.contact.roller_events.sample_signals` compiled by Numba (cached), for the
    step hook and the stored run's diagnostics."""
    from cpva_mbs.contact import roller_events

    return _compiled(roller_events.step_modes), _compiled(roller_events.sample_signals)


def store_signals_kernel():
    """:func:`cpva_mbs.contact.roller_events.store_signals` compiled by Numba (cached), for a
    solver loop that stores the event pendula's signals as it goes."""
    from cpva_mbs.contact import roller_events

    return _compiled(roller_events.store_signals)


class CompiledAccelerations:
    """The eliminated ODE's right-hand side as compiled code, every pose body at once: for
    trees of :data:`~cpva_mbs.run.exudyn.assembly.SYMBOLIC_MAX_SIZE` coordinates or more,
    where Exudyn's symbolic vectors fail and no recorded right-hand side is possible.

    One Python call per solver stage replaces the kinematic tree's two (force vector and
    Python mass matrix) and the engine's dense solve. The bodies' part runs in a
    Numba-compiled loop (:func:`_eliminated_kernel`): A, B, C and their derivatives come from
    the bodies' own power series (:class:`~cpva_mbs.mechanics.InertiaPolynomials`, Horner,
    exact), and the elimination's functions (D, beta, ...) are formed from them at every call,
    so there is no second fit. The pose bodies' weights
    (:class:`~cpva_mbs.mechanics.gravity.BodyWeight` kernels: first-moment power series, the
    carrier's absolute angle) are evaluated in the same compiled loop, in the kernel's own
    order of operations. The other force kernels (excitation, springs, damping) run on the
    plain-Python backend; with event pendula (whose kernel keeps every Python kernel), those on a pendulum's five coordinates enter
    its own equations, and the pendula's weight (their parameters' gravity) is formed in the
    compiled kernel at the carrier's absolute angle
    (:func:`cpva_mbs.contact.roller_events.carrier_accelerations`). Units as :func:`accelerations`.
    """

    def __init__(self, tree: TreeSystem):
        from cpva_mbs.core.xmath import PYMATH

        if not eligible(tree, None):
            raise ValueError("tree is not eligible for the eliminated ODE")
        self._xm = PYMATH
        self._n = n = tree.size
        self._kernels = tuple(tree.forces)
        self._exc = np.array(NO_SINE_TORQUE, float)
        self._no_forces = np.zeros(n)
        self._memo: list = [None]  # the last call of the engine's function: (t, q, q_t, result)
        self._no_forces.flags.writeable = False
        self._damping = np.array([link.damping for link in tree.links], float)
        axial = _axial(tree)
        assert axial is not None, "eligible() accepted a tree with a non-axial link"
        bodies = tree.bodies
        events = tree.event_bodies
        carrier = np.zeros(n)
        for i, ci in (bodies[0] if bodies else events[0]).carrier:
            carrier[i] += ci
        m_c = constant_mass_matrix(tree)[np.ix_(axial, axial)]
        m_inv = np.linalg.inv(m_c)
        cr = carrier[axial]
        u = m_inv @ cr
        # coefficients [row, power, body] of A, B, C, A', B', C' (lowest power first, zero-padded)
        degree = max((len(c) for b in bodies for c in b.inertia.coefficients), default=1)
        table = np.zeros((6, degree, len(bodies)))
        for j, body in enumerate(bodies):
            for r, c in enumerate(body.inertia.coefficients):
                c = np.asarray(c, float)
                table[r, : len(c), j] = c
                table[r + 3, : len(c) - 1, j] = c[1:] * np.arange(1, len(c))
        self.events = events
        width = max((len(e.parameters) for e in events), default=1)  # circular and curved slots, padded
        self.ev_params = np.zeros((len(events), width))
        for k, e in enumerate(events):
            self.ev_params[k, :len(e.parameters)] = e.parameters
        self.ev_modes = np.zeros((len(events), 2), np.int64)
        from cpva_mbs.contact.roller_events import AUX

        self.ev_aux = np.zeros((len(events), 2 * AUX))
        for k, e in enumerate(events):  # the bodies read and write the engine's own arrays
            self.ev_modes[k] = e.initial_modes
            e.modes, e.aux = self.ev_modes[k], self.ev_aux[k]
        self._args = (np.array([b.coordinate for b in bodies], np.int64), table, carrier,
                      np.array(axial, np.int64), cr, m_inv, u, float(cr @ u))
        if events:
            self._args += (np.array([e.coordinates for e in events], np.int64).reshape(len(events), 5),
                           self.ev_params, self.ev_modes, np.array([e.scale for e in events], float), self.ev_aux,
                           np.array([e.kind for e in events], np.int64))
            self._kernel = _compiled_event_kernel()
            sines = [k for k in self._kernels if isinstance(k, SineTorque)]
            if sines:  # the excitation is evaluated inside the compiled kernel
                self._exc = sines[0].packed()
                self._kernels = tuple(k for k in self._kernels if k is not sines[0])
            self._args = (self._damping, self._exc) + self._args
        else:
            weights = [k for k in self._kernels if isinstance(k, BodyWeight)]
            self._kernels = tuple(k for k in self._kernels if not isinstance(k, BodyWeight))
            self._args = (self._damping,) + _packed_weights(weights) + self._args
            self._kernel = _compiled_kernel()

    def __call__(self, t: float, q, q_t) -> np.ndarray:
        """Accelerations of every coordinate at time ``t`` (s), coordinates ``q`` and their
        rates ``q_t`` (sequences of floats)."""
        q = np.asarray(q, float)
        v = np.asarray(q_t, float)
        out = np.empty(self._n)
        if self.events:
            self._kernel(float(t), q, v, self._forces(t, q, v), *self._args, out)
            return out
        self._kernel(q, v, self._forces(t, q, v), *self._args, out)
        return out

    def exudyn_function(self):
        """:meth:`__call__` as Exudyn's ``forceUserFunction(mbs, t, item, q, q_t)`` (which
        passes lists of floats). With event pendula, a call at the last call's time and state
        returns its result: Exudyn's explicit solvers evaluate the end-of-step accelerations
        and then the next step's first stage at the same point (one call in five for RK44).
        The step hook calls :meth:`forget` when it changes a mode or a rate in between."""
        if not self.events:
            return lambda mbs, t, item_number, q, q_t: self(t, q, q_t)
        # the hot path (every solver stage) with its names bound locally
        kernel, args, n, memo = self._kernel, self._args, self._n, self._memo
        asarray, empty, forces, no_forces = np.asarray, np.empty, self._forces, not self._kernels
        zeros = self._no_forces

        def accelerations(mbs, t, item_number, q, q_t):
            last = memo[0]
            if last is not None and t == last[0] and q == last[1] and q_t == last[2]:
                return last[3]
            qa, va = asarray(q, float), asarray(q_t, float)
            out = empty(n)
            kernel(t, qa, va, zeros if no_forces else forces(t, qa, va), *args, out)
            memo[0] = (t, q, q_t, out)
            return out

        return accelerations

    def forget(self) -> None:
        """Drop the remembered last call (:meth:`exudyn_function`)."""
        self._memo[0] = None

    def kernel_and_arguments(self) -> tuple:
        """``(kernel, args)``: the compiled kernel and its bound arrays, called as ``kernel(t,
        q, v, forces, *args, out)`` with event pendula (``forces``: the force kernels'
        generalised forces), for a compiled integrator
        (:mod:`~cpva_mbs.run.exudyn.compiled_rk`)."""
        return self._kernel, self._args

    def force_steps(self) -> list:
        """Per force kernel ``(compiled function or None, its packed data or the kernel, its
        discrete states, their values' buffer)`` (:meth:`_forces`' plan)."""
        return self._force_steps or self._prepare_force_steps()

    def compiled_force_arguments(self) -> tuple:
        """``(functions, data, buffers, states)``, tuples over the force kernels, all of
        which have a compiled evaluation (:meth:`force_steps`): the compiled functions
        ``f(t, q, v, data, buffer, out)``, their packed data, the buffers of their discrete
        states' values and those states."""
        steps = self.force_steps()
        if any(function is None for function, *_ in steps):
            raise ValueError("a force kernel has no compiled evaluation")
        return (tuple(s[0] for s in steps), tuple(s[1] for s in steps), tuple(s[3] for s in steps),
                tuple(s[2] for s in steps))

    def _forces(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The force kernels' generalised forces (a shared zero vector when none): a kernel
        with a compiled evaluation (``kernel.compiled()`` -> ``(function, params, states)``,
        e.g. :meth:`~cpva_mbs.components.rotors.driveline_tree.DrivelineForces.compiled`) by
        its function compiled by Numba, the others on the plain-Python backend."""
        if not self._kernels:
            return self._no_forces
        external = np.zeros(self._n)
        ql = vl = None
        # -- compiled force kernels: those with a compiled evaluation (``kernel.compiled()``,
        # e.g. the driveline's) run in Numba, one call each, the others in plain Python; in
        # the kernels' order, so the sums are the same
        for function, data, states, current in self._force_steps or self._prepare_force_steps():
            if function is None:
                if ql is None:  # plain floats: the kernels' scalar arithmetic is cheaper
                    ql, vl = q.tolist(), v.tolist()
                for index, value in data(self._xm, t, ql, vl):
                    external[index] += value
                continue
            for k, state in enumerate(states):  # the discrete states change once per step
                current[k] = state.current
            function(float(t), q, v, data, current, external)
        return external

    compiled_forces = True
    """Evaluate the force kernels that offer a compiled evaluation in compiled code (False:
    every kernel in plain Python, the reference the tests compare with)."""
    _force_steps: list | None = None

    def _prepare_force_steps(self) -> list:
        """Per force kernel ``(compiled function or None, its packed data or the kernel, its
        discrete states, their values' buffer)``, made at the first call."""
        steps = []
        for kernel in self._kernels:
            offer = getattr(kernel, "compiled", None) if self.compiled_forces else None
            packed = offer() if offer is not None else None
            if packed is None:
                steps.append((None, kernel, (), None))
                continue
            function, params, states = packed
            steps.append((_compiled_force_kernel(function), np.asarray(params, float), tuple(states),
                          np.zeros(max(len(states), 1))))
        self._force_steps = steps
        return steps
    # -- end of the compiled force kernels
