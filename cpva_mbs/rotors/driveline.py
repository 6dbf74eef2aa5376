"""Engine driveline for start-up: a chain of inertias with a DMF, starter and cylinders.

The start-up paper's eq. (7) (docs/theory.md §7): inertias I1..In on one axis, neighbours joined by
shafts (stiffness K_i, relative damping), each inertia damped to ground, and one neighbour
pair joined by the DMF element of :mod:`cpva_mbs.rotors.dmf_elements` (multistage arc
springs, stick-slip hysteresis, end stop) instead of a shaft. A shaft of infinite stiffness
(``"rigid"``, the paper's K8 with the clutch open) lumps its two inertias into one body.

Coordinates: every lumped body is a root joint of the tree whose coordinate is its absolute
angle (rad); the mass matrix is diagonal, damping to ground is the joints' own viscous
damping, and every coupling (shafts, DMF) is a force kernel. Absorbers ride on the DMF
secondary, the ``"rotor"`` channel.

Excitation is the driveline's own (no ``[excitation]`` table is needed):

* the starter (:class:`~cpva_mbs.powertrain.starter.Starter`) on the ring-gear inertia (the
  DMF primary, I7) until the crank speed first reaches its disengage speed (a latched
  per-step state ``starter_engaged``);
* the cylinders (:class:`~cpva_mbs.powertrain.engine_torque.Engine`) on the crank inertias
  (I3..I6): gas torque from the cylinder-pressure model plus the reciprocating velocity
  torque; combustion starts once the crank speed first reaches the firing speed (latched
  state ``ignition``); the fuel command comes from
* the idle governor (:class:`~cpva_mbs.powertrain.governor.IdleGovernor`), PI on the
  ring-gear speed, whose integrator is the rate of a virtual uncoupled coordinate
  ``governor_integral`` (unit inertia; its rate is the integral in rad), towards the
  after-start set-point, which needs the time since the first firing: the rate of a second
  virtual coordinate ``since_firing`` (unit inertia, unit force once fired; s).

A run-up (``[run_up]``, :mod:`cpva_mbs.model.run_up`, docs/theory.md §5) drives the same
chain as a test bed would: the engine already fires at ``start_rpm`` (every body at that speed,
ignition on and the starter released at t = 0, the chain in its quasi-static state: each shaft
and the DMF twisted by the mean torque it carries, :meth:`DrivelineRotor.quasi_static_angles`),
the governor's set-point is the reference speed Omega_ref(t), and a feed-forward gives the fuel
whose mean gas torque supplies the drag at Omega_ref and the ramp's inertia torque
(:meth:`DrivelineRotor.run_up_fuel`), so the integrator starts at zero with nothing to trim
and the firing orders grow with the load the ramp asks for.

The chain's highest natural frequencies (crankshaft modes, ~2.6 kHz for the paper's chain)
bound the explicit step: :meth:`DrivelineRotor.stable_step`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from cpva_mbs.errors import ModelError
from cpva_mbs.mechanics import Channel, DiscreteState, Link, TreeSystem
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign
from cpva_mbs.model.linear import LinearChain
from cpva_mbs.model.reader import Section
from cpva_mbs.powertrain.engine_torque import (
    MAX_START_OF_COMBUSTION_DEG,
    MIN_COMPRESSION_RATIO,
    MIN_POLYTROPIC_EXPONENT,
    CrankGeometry,
    Engine,
)
from cpva_mbs.powertrain.governor import IdleGovernor
from cpva_mbs.powertrain.starter import Starter
from cpva_mbs.rotors.base import Rotor, RotorMount
from cpva_mbs.rotors.dmf import ArcSpring, dmf_shapes, read_arc_spring
from cpva_mbs.rotors.dmf_elements import play_update
from cpva_mbs.shapes import Shape
from cpva_mbs.units import RPM_TO_RAD_S, rad_s_to_rpm, rpm_to_rad_s
from cpva_mbs.xmath import NUMPY

if TYPE_CHECKING:  # annotations only: the run-up is read by the model layer
    from cpva_mbs.model.run_up import RunUp

RK_STABILITY = {"rk44": 2.0 * math.sqrt(2.0), "rk67": 1.3}
"""Stable omega*h on the imaginary axis of the explicit fixed-step solvers for the lightly
damped chain: RK44's bound is 2 sqrt(2) = 2.83; Exudyn's RK67, measured on the paper's
chain, diverges at omega h = 1.63 and runs at 1.31, so RK44 is the cheaper choice here."""
STEP_SAFETY = 0.9
"""Fraction of the stability bound used by :meth:`DrivelineRotor.stable_step`."""
RUN_UP_SPEED_FILTER_REVOLUTIONS = 1.0
"""In a run-up the governor reads the ring-gear speed through a first-order low-pass whose time
constant tau is this many crank revolutions at the start speed, as an engine control measures
speed from crank-wheel segment times instead of the instantaneous speed, and compares it with
the reference through the same filter (:meth:`cpva_mbs.model.run_up.RunUp.filtered_speed`;
against the raw reference the filter's lag a tau on a ramp would put the speed 7 rpm ahead at
100 rpm/s). An order n of the speed is attenuated 1/|1 + i 2 pi n| at the start speed (8 %
for order 2), less as the speed rises. Left unfiltered, the proportional path modulates the
fuel by +-10 % at the firing order, in step with the cylinder pressure it scales, which moves
the mean gas torque 2.3 N m off the mean model's at 850 rpm on the start-up driveline
(measured; 0.45 N m with the filter) and changes the order-2 torque itself. On that driveline
the loop's slow pole stays at -2.4 rad/s; the filter's and the proportional path's combine into
-7.4 +- 10.2i rad/s (damping ratio 0.6)."""


@dataclass(frozen=True)
class DMFOperatingPoint:
    """The DMF's static state at the driveline's operating point (SI).

    Attributes
    ----------
    torque : float
        Mean torque through the DMF, N m (positive: the primary drives the secondary).
    angle : float
        Static twist |x| that carries it, rad (the secondary lags by it when the torque is
        positive).
    stage : int
        1-based stage of the arc-spring characteristic at that twist.
    label : str
        ``"stage k"`` or ``"end stop"``.
    stiffness : float
        Slope of the characteristic there (the linear model's DMF stiffness), N m/rad.
    """

    torque: float
    angle: float
    stage: int
    label: str
    stiffness: float


@dataclass(frozen=True)
class DrivelineRotor(Rotor):
    """Start-up driveline (SI; see the module docstring).

    Parameters
    ----------
    inertias : tuple of float
        I1..In, kg m^2.
    shaft_stiffness : tuple of float
        n-1 stiffnesses between neighbours, N m/rad; ``math.inf`` = rigid joint (lumped);
        the DMF pair's entry is ignored (0.0).
    dmf_pair : int
        The DMF joins inertia ``dmf_pair`` (primary, 1-based) and ``dmf_pair + 1``.
    arc_spring : ArcSpring
        The DMF element.
    speed_rpm : float
        Nominal speed: the governor's idle target, rpm. The run starts at
        ``initial_speed_rpm``.
    shaft_damping : tuple of float
        n-1 relative viscous dampings of the shafts, N m s/rad (the DMF pair's: 0; the DMF's
        own damping is ``arc_spring.damping``).
    ground_damping : tuple of float
        n viscous dampings to ground, N m s/rad.
    cylinder_inertias : tuple of int
        1-based inertia carrying cylinder k's crank throw (k = 1..cylinders).
    ring_gear : int or None
        1-based inertia with the starter ring gear (default: the DMF primary).
    starter, engine, governor : optional
        None switches that excitation off (a free driveline).
    initial_speed_rpm : float
        Speed of every inertia at t = 0, rpm.
    initial_crank_angle_deg : float
        Crank angle at t = 0 (0 = cylinder 1 at its firing TDC), deg.
    """

    type: ClassVar[str] = "driveline"
    takes_run_up: ClassVar[bool] = True
    own_engine: ClassVar[bool] = True
    governs_run_up: ClassVar[bool] = True
    start_up: ClassVar[bool] = True
    own_initial_speed: ClassVar[bool] = True
    run_up_samples_per_revolution: ClassVar[int] = 256
    """Angle resolution of a run-up's order tracking on a driveline: its crank-train modes ring
    far above the firing orders and alias into them at the default 64 samples per revolution
    (by up to 2 % in order 2, measured)."""

    inertias: tuple[float, ...]
    shaft_stiffness: tuple[float, ...]
    dmf_pair: int
    arc_spring: ArcSpring
    speed_rpm: float = 850.0
    shaft_damping: tuple[float, ...] = ()
    ground_damping: tuple[float, ...] = ()
    cylinder_inertias: tuple[int, ...] = (3, 4, 5, 6)
    ring_gear: int | None = None
    starter: Starter | None = field(default_factory=Starter)
    engine: Engine | None = field(default_factory=Engine)
    governor: IdleGovernor | None = field(default_factory=IdleGovernor)
    initial_speed_rpm: float = 0.0
    initial_crank_angle_deg: float = 0.0

    def __post_init__(self) -> None:
        # the reader's checks, in its order and words (fields as the model file names them),
        # and the chain's own rules (reported for the whole table, as the reader always has)
        inertias = checks.numbers(self.inertias, "inertias", positive=True, unit="kg m^2")
        n = len(inertias)
        if n < 2:
            raise ModelError(f"driveline: inertias: expected at least two numbers > 0 kg m^2, got {list(inertias)}")
        assign(self, "inertias", inertias)
        if not isinstance(self.shaft_stiffness, (list, tuple)) or len(self.shaft_stiffness) != n - 1:
            raise ModelError(f"expected a list of {n - 1} entries (one per neighbour pair of the {n} inertias)",
                             field="shaft_stiffness")
        if isinstance(self.dmf_pair, bool) or not isinstance(self.dmf_pair, int) or not 1 <= self.dmf_pair <= n - 1:
            raise ModelError(f"driveline: dmf_pair: expected an inertia number 1..{n - 1}, got {self.dmf_pair}")
        shafts = []
        for k, entry in enumerate(self.shaft_stiffness):
            if k == self.dmf_pair - 1:  # the DMF's own stiffness is arc_spring's
                shafts.append(float(entry) if checks.is_number(entry) else 0.0)
            elif checks.is_number(entry) and entry > 0 and not math.isnan(entry):
                shafts.append(float(entry))  # math.inf: rigid
            else:
                raise ModelError(f'position {k}: expected a stiffness > 0 N m/rad, "rigid" or "dmf", got {entry!r}',
                                 field="shaft_stiffness")
        assign(self, "shaft_stiffness", tuple(shafts))
        assign(self, "speed_rpm", checks.number(self.speed_rpm, "speed_rpm", positive=True, unit="rpm"))
        for name, length in (("shaft_damping", n - 1), ("ground_damping", n)):
            value = getattr(self, name)
            assign(self, name, (0.0,) * length if not value else
                   checks.numbers(value, name, nonnegative=True, length=length, unit="N m s/rad"))
        if self.shaft_damping[self.dmf_pair - 1] != 0.0:
            raise ModelError(f"the DMF pair's entry (position {self.dmf_pair}) must be 0: "
                             "the DMF's damping is arc_spring.damping", field="shaft_damping")
        assign(self, "initial_speed_rpm", checks.number(self.initial_speed_rpm, "initial_speed_rpm", nonnegative=True,
                                                        unit="rpm"))
        assign(self, "initial_crank_angle_deg", checks.number(self.initial_crank_angle_deg, "initial_crank_angle_deg",
                                                              unit="deg"))
        ring = self.ring_gear if self.ring_gear is not None else self.dmf_pair
        ring = checks.integer(ring, "ring_gear", minimum=1)
        if ring > n:
            raise ModelError(f"expected an inertia number 1..{n}, got {ring}", field="ring_gear")
        assign(self, "ring_gear", ring)
        checks.instance(self.arc_spring, ArcSpring, "arc_spring")
        if self.starter is not None:
            checks.instance(self.starter, Starter, "starter")
        if self.engine is not None:
            checks.instance(self.engine, Engine, "engine")
            raw = self.cylinder_inertias
            if not (isinstance(raw, (list, tuple)) and len(raw) == self.engine.cylinders
                    and all(isinstance(c, int) and not isinstance(c, bool) and 1 <= c <= n for c in raw)):
                shown = list(raw) if isinstance(raw, (list, tuple)) else raw
                raise ModelError(f"expected {self.engine.cylinders} inertia numbers 1..{n} (one per cylinder), "
                                 f"got {shown!r}", field="engine.cylinder_inertias")
        assign(self, "cylinder_inertias", tuple(self.cylinder_inertias))
        if self.governor is not None:
            checks.instance(self.governor, IdleGovernor, "governor")
            if self.governor.idle_speed_rpm != self.speed_rpm:
                # the rotor's nominal speed is the governor's target (one number in the model file)
                assign(self, "governor", replace(self.governor, idle_speed_rpm=self.speed_rpm))
        groups = self.groups()
        if groups.index(self._group_of(self.dmf_pair - 1)) == groups.index(self._group_of(self.dmf_pair)):
            raise ModelError("driveline: the DMF pair cannot be rigid")

    # -- structure -----------------------------------------------------------------------
    def groups(self) -> list[tuple[int, ...]]:
        """Rigidly joined inertias (0-based indices), in chain order: one body each."""
        out: list[list[int]] = [[0]]
        for k, stiffness in enumerate(self.shaft_stiffness):
            if math.isinf(stiffness) and k != self.dmf_pair - 1:
                out[-1].append(k + 1)
            else:
                out.append([k + 1])
        return [tuple(g) for g in out]

    def _group_of(self, inertia: int) -> tuple[int, ...]:
        return next(g for g in self.groups() if inertia in g)

    def body_of(self, inertia: int) -> int:
        """Body (coordinate) index of the 1-based inertia number ``inertia``."""
        return next(b for b, g in enumerate(self.groups()) if inertia - 1 in g)

    def body_names(self) -> list[str]:
        return ["+".join(f"I{i + 1}" for i in g) for g in self.groups()]

    def chain_matrices(self, dmf_stiffness: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) of the lumped chain in the bodies' absolute angles, SI (kg m^2,
        N m s/rad, N m/rad); the DMF with ``dmf_stiffness`` (N m/rad; default its first stage,
        i.e. at zero twist) and its viscous damping; hysteresis and end stop left out."""
        groups = self.groups()
        m = len(groups)
        mass = np.diag([sum(self.inertias[i] for i in g) for g in groups])
        damp = np.diag([sum(self.ground_damping[i] for i in g) for g in groups])
        stiff = np.zeros((m, m))
        k_dmf = self.arc_spring.stiffness[0] if dmf_stiffness is None else float(dmf_stiffness)
        for k, (a, b, stiffness, c) in enumerate(self._couplings()):
            if k == self._dmf_coupling():
                stiffness, c = k_dmf, self.arc_spring.damping
            for mat, value in ((stiff, stiffness), (damp, c)):
                mat[a, a] += value
                mat[b, b] += value
                mat[a, b] -= value
                mat[b, a] -= value
        return mass, damp, stiff

    def _couplings(self) -> list[tuple[int, int, float, float]]:
        """(body a, body b, stiffness, relative damping) of every non-rigid neighbour pair."""
        out = []
        for k, stiffness in enumerate(self.shaft_stiffness):
            a, b = self.body_of(k + 1), self.body_of(k + 2)
            if a != b:
                out.append((a, b, stiffness, self.shaft_damping[k]))
        return out

    def _dmf_coupling(self) -> int:
        a = self.body_of(self.dmf_pair)
        return next(k for k, c in enumerate(self._couplings()) if c[0] == a)

    def natural_frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies of :meth:`chain_matrices`, Hz (ascending; the first
        is the rigid-body zero)."""
        mass, _, stiff = self.chain_matrices()
        inv = 1.0 / np.sqrt(np.diag(mass))
        values = np.linalg.eigvalsh(stiff * inv[:, None] * inv[None, :])
        return np.sqrt(np.clip(values, 0.0, None)) / (2.0 * math.pi)

    def stable_step(self, solver: str = "rk44") -> float:
        """Fixed step (s) for an explicit solver: ``STEP_SAFETY`` x the stability bound
        omega_max h of :data:`RK_STABILITY` at the highest natural frequency with the DMF at its
        stiffest (its stiffest stage, or beyond ``max_angle`` the last stage plus the end stop),
        so that the bound holds at any twist; rounded down to 2 significant digits."""
        if solver not in RK_STABILITY:
            raise ValueError(f"no stability bound for solver {solver!r}; expected one of {sorted(RK_STABILITY)}")
        spring = self.arc_spring
        k_max = max(spring.stiffness)
        if spring.max_angle is not None:
            k_max = max(k_max, spring.stiffness[-1] + spring.end_stiffness)
        stiffest = replace(self, arc_spring=replace(spring, stiffness=(k_max,), stage_limits=(),
                                                    hysteresis_torque=(0.0,), max_angle=None))
        omega = 2.0 * math.pi * float(stiffest.natural_frequencies_hz()[-1])
        raw = STEP_SAFETY * RK_STABILITY[solver] / omega
        exponent = math.floor(math.log10(raw)) - 1
        return math.floor(raw / 10.0**exponent) * 10.0**exponent

    # -- Rotor interface -----------------------------------------------------------------
    @classmethod
    def from_section(cls, sec: Section) -> "DrivelineRotor":
        inertias = sec.numbers("inertias", positive=True, unit="kg m^2")
        n = len(inertias)
        if n < 2:  # a DMF needs its primary and secondary
            raise sec.error("inertias", f"expected at least two numbers > 0 kg m^2, got {list(inertias)}")
        stiffness, dmf_pair = _read_shafts(sec, n)
        speed = sec.number("speed_rpm", 850.0, positive=True, unit="rpm")
        shaft_damping = sec.numbers("shaft_damping", (0.0,) * (n - 1), nonnegative=True, length=n - 1, unit="N m s/rad")
        ground_damping = sec.numbers("ground_damping", (0.0,) * n, nonnegative=True, length=n, unit="N m s/rad")
        if shaft_damping[dmf_pair - 1] != 0.0:
            raise sec.error("shaft_damping", f"the DMF pair's entry (position {dmf_pair - 1}) must be 0: "
                            "the DMF's damping is arc_spring.damping")
        initial_speed = sec.number("initial_speed_rpm", 0.0, nonnegative=True, unit="rpm")
        initial_angle = sec.number("initial_crank_angle_deg", 0.0, unit="deg")
        ring = _inertia_number(sec, "ring_gear", dmf_pair, n)
        spring = read_arc_spring(sec.section("arc_spring"))
        starter = _read_starter(sec.section("starter", required=False))
        engine_sec = sec.section("engine", required=False)
        engine = _read_engine(engine_sec, sec)
        cylinders = (3, 4, 5, 6)
        if engine_sec is not None:
            cylinders = _cylinder_inertias(engine_sec, engine, n)
            engine_sec.done()
        governor = _read_governor(sec.section("governor", required=False), engine is not None)
        sec.done(extra_allowed=("type",))
        return sec.construct(cls, inertias, stiffness, dmf_pair, spring, speed, shaft_damping, ground_damping,
                             cylinders, ring, starter, engine, governor, initial_speed, initial_angle)

    def build(self, tree: TreeSystem, run_up: "RunUp | None" = None, carried_inertia: float = 0.0) -> RotorMount:
        """Add the chain, its couplings, starter, cylinders and governor to ``tree``.

        Parameters
        ----------
        tree : TreeSystem
        run_up : RunUp or None
            Drive a run-up (module docstring): the engine fires from t = 0 at ``start_rpm``
            (= ``initial_speed_rpm``), the governor follows Omega_ref with the run-up's
            feed-forward; no starter torque, no after-start set-point.
        carried_inertia : float
            The absorbers' locked inertia on the DMF secondary, kg m^2: part of the ramp's
            inertia torque in a run-up (feed-forward and quasi-static twist).
        """
        groups = self.groups()
        names = self.body_names()
        omega0 = self.initial_speed_rpm * RPM_TO_RAD_S
        angle0 = math.radians(self.initial_crank_angle_deg)
        offsets = np.zeros(len(groups))
        twist0 = 0.0
        if run_up is not None:
            found = self.run_up_problem(run_up, carried_inertia)
            if found is not None:
                raise ModelError(found[1], field=found[0])
            # the quasi-static chain at the start (the ramp's acceleration if it starts at once),
            # the engine side on its periodic firing ripple at the initial crank angle
            start_rate = run_up.ramp_rate if run_up.hold == 0.0 else 0.0
            offsets, _ = self.quasi_static_angles(omega0, start_rate, carried_inertia)
            ripple_speed, ripple_angle = self.firing_ripple(
                omega0, self.run_up_fuel(omega0, start_rate, carried_inertia), angle0)
            engine_side = np.arange(len(groups)) < self.body_of(self.dmf_pair + 1)
            speeds = np.where(engine_side, omega0 + ripple_speed, omega0)
            offsets = np.where(engine_side, offsets, offsets - ripple_angle)
            twist0 = float(offsets[self.body_of(self.dmf_pair + 1)] - offsets[self.body_of(self.dmf_pair)])
        else:
            speeds = np.full(len(groups), omega0)
        bodies = []
        for g, name, offset, speed in zip(groups, names, offsets, speeds):
            bodies.append(tree.add_link(Link(
                name, -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), sum(self.inertias[i] for i in g),
                q0=angle0 + float(offset), v0=float(speed), damping=sum(self.ground_damping[i] for i in g),
            )))
        for k in range(len(self.inertias)):
            tree.add_channel(f"I{k + 1}", Channel(((bodies[self.body_of(k + 1)], 1.0),)))
        primary, secondary = bodies[self.body_of(self.dmf_pair)], bodies[self.body_of(self.dmf_pair + 1)]
        ring = bodies[self.body_of(self.ring_gear)]
        tree.add_channel("rotor", Channel(((secondary, 1.0),)))
        tree.add_channel("primary", Channel(((primary, 1.0),)))
        tree.add_channel("dmf_angle", Channel(((secondary, 1.0), (primary, -1.0))))
        couplings = [(bodies[a], bodies[b], k, c) for j, (a, b, k, c) in enumerate(self._couplings())
                     if j != self._dmf_coupling()]
        spring = self.arc_spring
        width = spring.hysteresis_width
        anchor = None
        if any(spring.levels):
            # a run-up starts on the twist's mean, the friction neutral (it slips both ways
            # under the firing ripple, so it carries no mean torque)
            anchor = tree.add_state(DiscreteState(
                "dmf_hysteresis_anchor", twist0, lambda q, q_t, a: play_update(q[secondary] - q[primary], a, width)))
        starter, engine, governor = self.starter, self.engine, self.governor
        engaged = ignition = None
        if starter is not None:
            engaged = tree.add_state(DiscreteState(
                "starter_engaged", 0.0 if run_up is not None else 1.0,
                lambda q, q_t, v: starter.engaged_update(q_t[ring], v)))
        cylinders = []
        feedforward = 1.0
        integral = clock = filtered = None
        filter_time = 0.0
        if engine is not None:
            firing, synced = engine.firing_speed, angle0 + 2.0 * math.pi * engine.sync_revolutions

            def fires(q, q_t, v):
                return 1.0 if (v > 0.5 or (q_t[ring] >= firing and q[ring] >= synced)) else 0.0

            ignition = tree.add_state(DiscreteState("ignition", 1.0 if run_up is not None else 0.0, fires))
            cylinders = [(bodies[self.body_of(c)], a) for c, a in zip(self.cylinder_inertias, engine.firing_angles())]
            if governor is not None:
                feedforward = self.governor_feedforward()
                # the integrator starts at 0 in a run-up too: the feed-forward carries the mean fuel
                integral = tree.add_link(Link("governor_integral", -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 1.0))
                tree.add_channel("governor_integral", Channel(((integral, 1.0),), unit="rad s", kind="state"))
                if governor.run_up_time > 0 and run_up is None:
                    clock = tree.add_link(Link("since_firing", -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0), 1.0))
                    tree.add_channel("since_firing", Channel(((clock, 1.0),), unit="s^2", kind="state"))
                if run_up is not None and RUN_UP_SPEED_FILTER_REVOLUTIONS > 0:
                    # the measured speed: the rate of a virtual unit inertia driven by (w - w_f) / tau
                    filter_time = RUN_UP_SPEED_FILTER_REVOLUTIONS * 2.0 * math.pi / omega0
                    filtered = tree.add_link(Link("governor_speed", -1, "revolute_z", (0.0, 0.0), 0.0, (0.0, 0.0),
                                                  1.0, v0=omega0))
                    tree.add_channel("governor_speed", Channel(((filtered, 1.0),), kind="state"))

        def since_firing(q_t):
            return q_t[clock] if clock is not None else None

        def measured(q_t):
            return q_t[filtered] if filtered is not None else q_t[ring]

        if run_up is not None:
            base, per_speed, per_rate = self.run_up_fuel_coefficients(carried_inertia)

            def target(xm, t):  # the reference as the filtered measurement reads it (no filter lag a tau)
                return run_up.filtered_speed(xm, t, filter_time)

            def fuel_feedforward(xm, t):
                return base + per_speed * run_up.speed(xm, t) + per_rate * run_up.acceleration(xm, t)

            tree.diagnostics["speed_reference"] = lambda xm, t, q, q_t: run_up.speed(xm, t)
            tree.diagnostics["fuel_feedforward"] = lambda xm, t, q, q_t: fuel_feedforward(xm, t)
        else:
            def target(xm, t):
                return None

            def fuel_feedforward(xm, t):
                return feedforward

        def fuel_command(xm, t, q_t):
            if governor is None:
                return ignition.current
            return ignition.current * governor.command(xm, measured(q_t), q_t[integral], fuel_feedforward(xm, t),
                                                       since_firing(q_t), target(xm, t))

        def forces(xm, t, q, q_t):
            out = []
            for a, b, k, c in couplings:
                torque = k * (q[b] - q[a]) + c * (q_t[b] - q_t[a])
                out.append((a, torque))
                out.append((b, -torque))
            x = q[secondary] - q[primary]
            torque = spring.torque(xm, x, q_t[secondary] - q_t[primary], anchor.current if anchor is not None else 0.0)
            out.append((secondary, torque))
            out.append((primary, -torque))
            if starter is not None:
                out.append((ring, starter.torque(xm, q_t[ring], engaged.current)))
            if cylinders:
                fuel = fuel_command(xm, t, q_t)
                for body, angle in cylinders:
                    out.append((body, engine.cylinder_torque(xm, q[body] - angle, q_t[body], fuel)))
                if integral is not None:
                    rate = governor.integrator_rate(xm, measured(q_t), q_t[integral], fuel_feedforward(xm, t),
                                                    since_firing(q_t), target(xm, t))
                    out.append((integral, ignition.current * rate))
                if filtered is not None:
                    out.append((filtered, (q_t[ring] - q_t[filtered]) * (1.0 / filter_time)))
                if clock is not None:
                    out.append((clock, ignition.current))  # unit inertia: its rate is the time since firing
            return out

        tree.add_force(forces)
        tree.diagnostics["dmf_torque"] = lambda xm, t, q, q_t: spring.torque(
            xm, q[secondary] - q[primary], q_t[secondary] - q_t[primary], anchor.current if anchor is not None else 0.0)
        if starter is not None:
            tree.diagnostics["starter_torque"] = lambda xm, t, q, q_t: starter.torque(xm, q_t[ring], engaged.current)
        if cylinders:
            tree.diagnostics["fuel_command"] = lambda xm, t, q, q_t: fuel_command(xm, t, q_t)

            def engine_torque(xm, t, q, q_t):
                fuel = fuel_command(xm, t, q_t)
                total = 0.0
                for body, angle in cylinders:
                    total = total + engine.cylinder_torque(xm, q[body] - angle, q_t[body], fuel)
                return total

            tree.diagnostics["engine_torque"] = engine_torque
        return RotorMount(excited=primary, mount=secondary)

    def governor_feedforward(self) -> float:
        """The fuel command whose cycle-mean gas torque balances the drag to ground at idle
        speed (the governor's feed-forward, unless given), clamped to [0, 1]."""
        if self.governor is not None and self.governor.feedforward is not None:
            return self.governor.feedforward
        if self.engine is None:
            return 0.0
        drag = sum(self.ground_damping) * self.speed
        motored, per_fuel = self.fuel_authority()
        if per_fuel <= 0:
            return 1.0
        return min(max((drag - motored) / per_fuel, 0.0), 1.0)

    def fuel_authority(self) -> tuple[float, float]:
        """(motored, per_fuel): the engine's cycle-mean gas torque at zero fuel and its rise per
        unit of fuel command, N m (the mean gas torque is linear in the fuel command and, the
        pressure being a function of crank angle, independent of speed). (0, 0) without an
        engine."""
        if self.engine is None:
            return 0.0, 0.0
        cached = self.__dict__.get("_fuel_authority")
        if cached is None:
            motored = self.engine.mean_gas_torque(0.0)
            cached = (motored, self.engine.mean_gas_torque(1.0) - motored)
            object.__setattr__(self, "_fuel_authority", cached)
        return cached

    def run_up_fuel_coefficients(self, carried_inertia: float = 0.0) -> tuple[float, float, float]:
        """(u_0, per_speed, per_rate) of a run-up's feed-forward
        ``u_ff = u_0 + per_speed * Omega + per_rate * Omega'`` (per_speed in 1/(rad/s), per_rate
        in 1/(rad/s^2)): the idle feed-forward (:meth:`governor_feedforward`) plus the fuel of
        the drag to ground C (Omega - omega_idle) and of the inertia torque J Omega', J the
        chain's total inertia plus ``carried_inertia`` (kg m^2, the absorbers locked), through
        the engine's torque per fuel (:meth:`fuel_authority`). Unclamped (the governor clamps
        the command)."""
        _, per_fuel = self.fuel_authority()
        if per_fuel <= 0:
            raise ValueError("the engine's fuel command does not change its torque (heat_per_cycle = 0)")
        drag = sum(self.ground_damping)
        inertia = sum(self.inertias) + carried_inertia
        base = self.governor_feedforward() - drag * self.speed / per_fuel
        return base, drag / per_fuel, inertia / per_fuel

    def run_up_fuel(self, speed: float, rate: float = 0.0, carried_inertia: float = 0.0) -> float:
        """Mean fuel command (unclamped) that holds ``speed`` (rad/s) while accelerating at
        ``rate`` (rad/s^2): the run-up's feed-forward (:meth:`run_up_fuel_coefficients`)."""
        base, per_speed, per_rate = self.run_up_fuel_coefficients(carried_inertia)
        return base + per_speed * speed + per_rate * rate

    def quasi_static_angles(self, speed: float, rate: float = 0.0,
                            carried_inertia: float = 0.0) -> tuple[np.ndarray, DMFOperatingPoint]:
        """The chain's quasi-static state at ``speed`` (rad/s) under a uniform acceleration
        ``rate`` (rad/s^2): each body's angle relative to cylinder 1's crank body (rad, body
        order) and the DMF's state.

        Every body needs J_b rate + c_b speed (its inertia, the absorbers' ``carried_inertia``
        on the DMF secondary, and its damping to ground); the engine supplies the sum, shared
        equally by the crank throws (the ring gear without an engine). Each coupling carries
        the net need of the bodies beyond it: a shaft twists by torque / K, the DMF by its
        stage characteristic (:meth:`dmf_static_state`; hysteresis left out), the driven side
        lagging.
        """
        groups = self.groups()
        inertia = np.array([sum(self.inertias[i] for i in g) for g in groups])
        inertia[self.body_of(self.dmf_pair + 1)] += carried_inertia
        damping = np.array([sum(self.ground_damping[i] for i in g) for g in groups])
        need = inertia * rate + damping * speed
        supply = np.zeros(len(groups))
        drivers = ([self.body_of(c) for c in self.cylinder_inertias] if self.engine is not None
                   else [self.body_of(self.ring_gear)])
        for body in drivers:
            supply[body] += need.sum() / len(drivers)
        net = need - supply
        angles = np.zeros(len(groups))
        point = self.dmf_static_state(0.0)
        dmf = self._dmf_coupling()
        for k, (a, b, stiffness, _) in enumerate(self._couplings()):
            torque = float(net[b:].sum())  # what the coupling delivers to the bodies from b on
            if k == dmf:
                point = self.dmf_static_state(torque)
                angles[b] = angles[a] - math.copysign(point.angle, torque)
            else:
                angles[b] = angles[a] - torque / stiffness
        return angles - angles[drivers[0]], point

    def firing_ripple(self, speed: float, fuel: float, crank_angle: float = 0.0,
                      points: int = 7200) -> tuple[float, float]:
        """The engine side's periodic firing ripple at ``crank_angle`` (rad, cylinder 1's):
        (speed ripple, rad/s; angle ripple, rad) about the mean rotation at ``speed`` (rad/s)
        with fuel command ``fuel``.

        The bodies up to the DMF primary move as one inertia J_e at the firing orders (the
        crank modes lie an order of magnitude above them, the DMF mode far below, so the
        secondary barely follows): J_e speed d(dw)/dtheta = T(theta) - mean, T the cylinders'
        gas and reciprocating torque at constant speed; dw and its angle integral have zero
        mean over the 720 deg cycle. A run-up starts on this ripple, so the engine is already
        in its firing cycle at t = 0 (the DMF, the drag and the secondary's own ripple, a few
        per cent of it, are left out). (0, 0) without an engine."""
        engine = self.engine
        if engine is None:
            return 0.0, 0.0
        secondary = self.body_of(self.dmf_pair + 1)
        inertia = sum(self.inertias[i] for b, g in enumerate(self.groups()) if b < secondary for i in g)
        theta = np.linspace(0.0, 4.0 * math.pi, points, endpoint=False)
        torque = sum(engine.cylinder_torque(NUMPY, theta - a, speed, fuel) for a in engine.firing_angles())
        step = theta[1] - theta[0]
        rate = np.concatenate(([0.0], np.cumsum(0.5 * (torque[1:] + torque[:-1]) - torque.mean()) * step))
        rate = rate / (inertia * speed)
        rate -= rate.mean()
        angle = np.concatenate(([0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1])) * step)) / speed
        angle -= angle.mean()
        at = crank_angle % (4.0 * math.pi)
        return (float(np.interp(at, theta, rate, period=4.0 * math.pi)),
                float(np.interp(at, theta, angle, period=4.0 * math.pi)))

    def dmf_static_state(self, torque: float) -> DMFOperatingPoint:
        """The DMF's static state carrying the mean ``torque`` (N m): the twist where the arc
        springs' stage characteristic carries |torque| (the end stop beyond ``max_angle``),
        and its slope there. Hysteresis left out (the friction slips both ways under an
        oscillating twist and carries no mean torque)."""
        spring = self.arc_spring
        magnitude = abs(torque)
        stiffness, limits = spring.stiffness, spring.stage_limits
        angle, carried, stage = 0.0, 0.0, 0
        for k, limit in enumerate(limits):
            at_limit = carried + stiffness[k] * (limit - angle)
            if magnitude <= at_limit:
                break
            angle, carried, stage = limit, at_limit, k + 1
        slope = stiffness[stage]
        twist = angle + (magnitude - carried) / slope
        label = f"stage {stage + 1}"
        if spring.max_angle is not None and twist > spring.max_angle:
            carried += slope * (spring.max_angle - angle)
            slope = slope + spring.end_stiffness
            twist = spring.max_angle + (magnitude - carried) / slope
            label = "end stop"
        return DMFOperatingPoint(torque, twist, stage + 1, label, slope)

    def run_up_problem(self, run_up: "RunUp", carried_inertia: float = 0.0) -> tuple[str, str] | None:
        """(field, message) of the first rule a run-up of this driveline breaks, or None: the
        engine and governor present and the fuel able to change the torque; ``start_rpm`` =
        ``initial_speed_rpm`` (the run starts firing at that speed); both ends at or above the
        firing speed; and the mean fuel command the reference needs (:meth:`run_up_fuel`, the
        ramp's inertia torque with ``carried_inertia``, kg m^2) within [0, 1] over the range."""
        if self.engine is None:
            return ("rotor.engine", "a driveline run-up is driven by the driveline's own engine: add a "
                                    "[rotor.engine] table")
        if self.governor is None:
            return ("rotor.governor", "a driveline run-up is driven through the idle governor (its set-point "
                                      "follows the run-up): add a [rotor.governor] table")
        if self.fuel_authority()[1] <= 0:
            return ("rotor.engine.heat_per_cycle", f"expected > 0 J: a run-up sets the torque through the fuel "
                                                   f"command, got {self.engine.heat_per_cycle:g}")
        if not math.isclose(self.initial_speed_rpm, run_up.start_rpm, rel_tol=1e-12):
            return ("run_up.start_rpm", f"expected the driveline's initial speed, rotor.initial_speed_rpm = "
                                        f"{self.initial_speed_rpm:g} rpm (a run-up starts with the engine firing "
                                        f"at start_rpm), got {run_up.start_rpm:g}")
        firing = self.engine.firing_speed_rpm
        for name in ("start_rpm", "end_rpm"):
            value = getattr(run_up, name)
            if value < firing:
                return (f"run_up.{name}", f"expected at least the engine's firing speed, "
                                          f"rotor.engine.firing_speed_rpm = {firing:g} rpm (the engine fires "
                                          f"throughout a run-up), got {value:g}")
        drag = sum(self.ground_damping)
        for name in ("start_rpm", "end_rpm"):
            rpm = getattr(run_up, name)
            for rate in (0.0, run_up.ramp_rate):
                fuel = self.run_up_fuel(rpm_to_rad_s(rpm), rate, carried_inertia)
                if fuel > 1.0:
                    top = self._full_fuel_speed(rate, carried_inertia)
                    limit = ""
                    if top is not None and top > 0:
                        what = " and the ramp's inertia torque" if rate else ""
                        limit = (f"; at full fuel its mean gas torque balances the drag to ground "
                                 f"({drag:g} N m s/rad){what} up to {rad_s_to_rpm(top):.0f} rpm")
                    return (f"run_up.{name}", f"the engine cannot drive {rpm:g} rpm: the mean fuel command it "
                                              f"needs is {fuel:.3g}, more than full fuel (1){limit}")
                if fuel < 0.0:
                    return ("run_up.duration", f"the run-down decelerates faster than the engine's drag and "
                                               f"pumping brake the chain: the mean fuel command it needs at {rpm:g} "
                                               f"rpm is {fuel:.3g} < 0; expected a longer duration than "
                                               f"{run_up.duration:g} s")
        return None

    def _full_fuel_speed(self, rate: float, carried_inertia: float) -> float | None:
        """Speed (rad/s) the engine holds at full fuel while accelerating at ``rate``, or None
        without drag to ground."""
        base, per_speed, per_rate = self.run_up_fuel_coefficients(carried_inertia)
        if per_speed <= 0:
            return None
        return (1.0 - base - per_rate * rate) / per_speed

    def body_roles(self) -> list[str]:
        """What each lumped body is, from its place in the chain: ``"crank k"`` (carries
        cylinder k's throw), ``"DMF primary"``, ``"DMF secondary"``, ``"front end"`` (before
        the first crank), ``"crankshaft rear"`` (between the last crank and the DMF primary),
        ``"output side"`` (beyond the DMF secondary)."""
        groups = self.groups()
        n = len(self.inertias)
        primary, secondary = self.body_of(self.dmf_pair), self.body_of(self.dmf_pair + 1)
        cranks: dict[int, list[int]] = {}
        for cylinder, inertia in enumerate(self.cylinder_inertias, start=1):
            if 1 <= inertia <= n:
                cranks.setdefault(self.body_of(inertia), []).append(cylinder)
        first_crank = min(cranks) if cranks else primary
        roles = []
        for body in range(len(groups)):
            if body == primary:
                roles.append("DMF primary")
            elif body == secondary:
                roles.append("DMF secondary")
            elif body in cranks:
                numbers = cranks[body]
                roles.append(("crank " if len(numbers) == 1 else "cranks ") + ",".join(str(c) for c in numbers))
            elif body < first_crank:
                roles.append("front end")
            elif body < primary:
                roles.append("crankshaft rear")
            else:
                roles.append("output side")
        return roles

    def dmf_operating_point(self) -> "DMFOperatingPoint":
        """The DMF's static state at steady rotation at the idle speed ``speed_rpm``.

        The mean torque through the DMF is the drag to ground of every body beyond it,
        ``Omega * sum(ground_damping)`` of the secondary side (N m; nothing else loads the
        secondary: the clutch is open); the static twist is where the arc springs' stage
        characteristic carries that torque, and its slope there is the stage stiffness the
        linear model uses (:meth:`dmf_static_state`). At zero mean torque that is the first
        stage at zero twist.
        """
        return self.dmf_static_state(self.speed * sum(self.ground_damping[self.dmf_pair:]))

    def mechanism_shapes(self, outer_radius: float | None = None) -> list[Shape]:
        """The DMF of the driveline, whose secondary carries the absorbers (rotor frame, m;
        :func:`cpva_mbs.rotors.dmf.dmf_shapes`); the other inertias are not drawn."""
        return dmf_shapes(outer_radius)

    def linear_model(self):
        """The whole lumped chain (:meth:`chain_matrices`, one coordinate per body) as a
        :class:`cpva_mbs.model.linear.LinearChain`, with the DMF at the stage stiffness
        of its operating twist (:meth:`dmf_operating_point`). The engine torque is shared
        equally by the crank bodies (the main orders of a four-stroke, multiples of half the
        cylinder count, act in phase on every crank); without an engine it enters at the
        ring gear. Governor, starter and cylinder-pressure dynamics are not in the matrices."""
        point = self.dmf_operating_point()
        mass, damp, stiff = self.chain_matrices(point.stiffness)
        groups, roles = self.groups(), self.body_roles()
        primary, secondary = self.body_of(self.dmf_pair), self.body_of(self.dmf_pair + 1)
        ring = self.body_of(self.ring_gear)
        names, descriptions = [], []
        for body, (group, name, role) in enumerate(zip(groups, self.body_names(), roles)):
            names.append(f"{name} {role}")
            inertia = sum(self.inertias[i] for i in group)
            what = "rigidly joined inertias " if len(group) > 1 else "inertia "
            text = (f"{name} {role}: absolute angle of {what}{name} ({inertia:.4g} kg m^2) about the mean rotation, "
                    "rad")
            extra = []
            if role.startswith("crank") and self.engine is not None:
                extra.append("takes its cylinder's gas and reciprocating torque")
            if body == ring and self.starter is not None:
                extra.append("carries the starter ring gear")
            if body == secondary:
                extra.append("absorbers ride on it")
            descriptions.append(text + "".join(f"; {e}" for e in extra))
        descriptions[primary] += f"; the DMF relative angle is {names[secondary]} minus this angle"
        descriptions[secondary] += f"; minus {names[primary]} it is the DMF relative angle"
        excitation = np.zeros(len(groups))
        crank_bodies = [self.body_of(c) for c in self.cylinder_inertias if 1 <= c <= len(self.inertias)]
        if self.engine is not None and crank_bodies:
            for body in crank_bodies:
                excitation[body] += 1.0 / len(crank_bodies)
        else:
            excitation[ring] = 1.0
        notes = (
            f"DMF at {point.label} ({point.stiffness:.4g} N m/rad): static twist {point.angle:.4g} rad under the "
            f"mean torque {point.torque:.4g} N m it carries at {self.speed_rpm:g} rpm (the drag to ground beyond it)",
            "not in the linear model: the DMF's hysteresis (friction) and end stop, the governor, the starter, "
            "the cylinder pressure (the engine torque is the input)",
        )
        return LinearChain(mass, damp, stiff, tuple(names), tuple(descriptions), secondary, primary, excitation,
                           (primary, secondary), notes)

    def linear_channels(self) -> tuple[str, ...]:
        """One channel per lumped body (its first inertia's), in body order."""
        return tuple(f"I{group[0] + 1}" for group in self.groups())

    def total_inertia(self) -> float:
        """Sum of ``inertias``, kg m^2."""
        return float(sum(self.inertias))

    def at_speed(self, speed: float) -> "DrivelineRotor":
        """The driveline with ``speed_rpm`` and ``initial_speed_rpm`` both at ``speed`` (rad/s)."""
        return replace(self, speed_rpm=speed / RPM_TO_RAD_S, initial_speed_rpm=speed / RPM_TO_RAD_S)

    def engine_orders(self) -> tuple[float, ...] | None:
        """The engine's main orders, half the cylinder count and its double (2 and 4 for four
        cylinders: a four-stroke fires n / 2 times per revolution); None without an engine."""
        if self.engine is None:
            return None
        return (self.engine.cylinders / 2.0, float(self.engine.cylinders))

    def with_added_inertia(self, inertia: float) -> "DrivelineRotor":
        values = list(self.inertias)
        values[self.dmf_pair] += inertia
        return replace(self, inertias=tuple(values))

    def to_dict(self) -> dict:
        """The ``[rotor]`` table: ``"dmf"`` and ``"rigid"`` in ``shaft_stiffness``, the starter,
        engine (with ``cylinder_inertias``) and governor tables when present."""
        shafts = ["dmf" if k == self.dmf_pair - 1 else ("rigid" if math.isinf(v) else v)
                  for k, v in enumerate(self.shaft_stiffness)]
        out = {"type": self.type, "inertias": list(self.inertias), "shaft_stiffness": shafts,
               "speed_rpm": self.speed_rpm, "shaft_damping": list(self.shaft_damping),
               "ground_damping": list(self.ground_damping), "initial_speed_rpm": self.initial_speed_rpm,
               "initial_crank_angle_deg": self.initial_crank_angle_deg, "ring_gear": self.ring_gear,
               "arc_spring": self.arc_spring.to_dict()}
        if self.starter is not None:
            out["starter"] = self.starter.to_dict()
        if self.engine is not None:
            out["engine"] = {"cylinder_inertias": list(self.cylinder_inertias), **self.engine.to_dict()}
        if self.governor is not None:
            out["governor"] = self.governor.to_dict()
        return out


# -- model-file reading ----------------------------------------------------------------------
def _read_shafts(sec: Section, n: int) -> tuple[tuple[float, ...], int]:
    """``shaft_stiffness``: n-1 entries, numbers > 0 (N m/rad), ``"rigid"`` or one ``"dmf"``."""
    raw = sec.raw("shaft_stiffness")
    if not isinstance(raw, list) or len(raw) != n - 1:
        raise sec.error("shaft_stiffness", f"expected a list of {n - 1} entries (one per neighbour pair of the {n} inertias)")
    values, dmf = [], []
    for k, entry in enumerate(raw):
        if entry == "dmf":
            dmf.append(k + 1)
            values.append(0.0)
        elif entry == "rigid":
            values.append(math.inf)
        elif isinstance(entry, (int, float)) and not isinstance(entry, bool) and math.isfinite(entry) and entry > 0:
            values.append(float(entry))
        else:
            raise sec.error("shaft_stiffness", f"position {k}: expected a stiffness > 0 N m/rad, \"rigid\" or \"dmf\", got {entry!r}")
    if len(dmf) != 1:
        raise sec.error("shaft_stiffness", f"expected exactly one \"dmf\" entry (the DMF between primary and secondary), got {len(dmf)}")
    return tuple(values), dmf[0]


def _inertia_number(sec: Section, key: str, default: int, n: int) -> int:
    value = sec.integer(key, default, minimum=1)
    if value > n:
        raise sec.error(key, f"expected an inertia number 1..{n}, got {value}")
    return value


def _read_starter(sec: Section | None) -> Starter | None:
    if sec is None:
        return None
    d = Starter()
    values = (
        sec.number("pinion_stall_torque", d.pinion_stall_torque, positive=True, unit="N m"),
        sec.number("pinion_no_load_speed_rpm", d.pinion_no_load_speed_rpm, positive=True, unit="rpm"),
        sec.number("gear_ratio", d.gear_ratio, positive=True),
        sec.number("disengage_speed_rpm", d.disengage_speed_rpm, positive=True, unit="rpm"),
    )
    sec.done()
    return sec.construct(Starter, *values)


def _read_engine(sec: Section | None, rotor: Section) -> Engine | None:
    if sec is None:
        return None
    g, d = CrankGeometry(), Engine()
    values = (
        sec.number("bore", g.bore, positive=True, unit="m"),
        sec.number("stroke", g.stroke, positive=True, unit="m"),
        sec.number("conrod_length", g.conrod_length, positive=True, unit="m"),
        sec.number("compression_ratio", g.compression_ratio, minimum=MIN_COMPRESSION_RATIO),
    )
    try:
        geometry = CrankGeometry(*values)
    except ModelError as exc:
        # a field's own check belongs to this table; the slider-crank's rule (rod longer than
        # the crank radius) has always been reported for the rotor table
        raise (sec.error(exc.field, exc.reason) if exc.field else rotor.error(None, exc.reason)) from None
    order = sec.raw("firing_order", list(d.firing_order))
    if not (isinstance(order, list) and all(isinstance(c, int) and not isinstance(c, bool) for c in order)
            and sorted(order) == list(range(1, len(order) + 1))):
        raise sec.error("firing_order", f"expected each cylinder number 1..n exactly once, got {order!r}")
    return sec.construct(
        Engine,
        geometry,
        tuple(order),
        sec.number("reciprocating_mass", d.reciprocating_mass, nonnegative=True, unit="kg"),
        sec.number("intake_pressure", d.intake_pressure, positive=True, unit="Pa"),
        sec.number("exhaust_pressure", d.exhaust_pressure, positive=True, unit="Pa"),
        sec.number("ambient_pressure", d.ambient_pressure, positive=True, unit="Pa"),
        sec.number("polytropic_exponent", d.polytropic_exponent, minimum=MIN_POLYTROPIC_EXPONENT),
        sec.number("heat_per_cycle", d.heat_per_cycle, nonnegative=True, unit="J"),
        sec.number("start_of_combustion_deg", d.start_of_combustion_deg, minimum=-MAX_START_OF_COMBUSTION_DEG,
                   maximum=MAX_START_OF_COMBUSTION_DEG, unit="deg"),
        sec.number("combustion_duration_deg", d.combustion_duration_deg, positive=True, unit="deg"),
        sec.number("wiebe_a", d.wiebe_a, positive=True),
        sec.number("wiebe_m", d.wiebe_m, nonnegative=True),
        sec.number("firing_speed_rpm", d.firing_speed_rpm, positive=True, unit="rpm"),
        sec.number("sync_revolutions", d.sync_revolutions, nonnegative=True, unit="revolutions"),
    )


def _cylinder_inertias(sec: Section, engine: Engine, n: int) -> tuple[int, ...]:
    raw = sec.raw("cylinder_inertias", [3, 4, 5, 6])
    if not (isinstance(raw, list) and len(raw) == engine.cylinders
            and all(isinstance(c, int) and not isinstance(c, bool) and 1 <= c <= n for c in raw)):
        raise sec.error("cylinder_inertias", f"expected {engine.cylinders} inertia numbers 1..{n} (one per cylinder), got {raw!r}")
    return tuple(raw)


def _read_governor(sec: Section | None, has_engine: bool) -> IdleGovernor | None:
    if sec is None:
        return IdleGovernor() if has_engine else None
    d = IdleGovernor()
    values = (
        d.idle_speed_rpm,  # replaced by the rotor's speed_rpm
        sec.number("proportional_gain", d.proportional_gain, nonnegative=True),
        sec.number("integral_gain", d.integral_gain, nonnegative=True, unit="1/s"),
        sec.number("feedforward", None, minimum=0.0, maximum=1.0),
        sec.number("run_up_time", d.run_up_time, nonnegative=True, unit="s"),
        sec.number("start_speed_rpm", d.start_speed_rpm, positive=True, unit="rpm"),
    )
    sec.done()
    return sec.construct(IdleGovernor, *values)
