"""Engine driveline for start-up: a chain of inertias with a DMF, starter and cylinders.

The start-up paper's eq. (7) (docs/theory.md §7): inertias I1..In on one axis, neighbours joined by
shafts (stiffness K_i, relative damping), each inertia damped to ground, and one neighbour
pair joined by the DMF element of :mod:`cpva_mbs.components.rotors.dmf_elements` (multistage arc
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

This module holds the rotor type: its fields and their checks, the chain's structure (which
inertias lump into one body, which bodies a coupling joins) and the :class:`Rotor` interface.
The rest has a module each: reading the ``[rotor]`` table (:mod:`.driveline_reader`), building
the tree and its force kernel (:mod:`.driveline_tree`), the linear chain, its modes and stable
step (:mod:`.driveline_linear`), and the mean state a run-up starts on and its rules
(:mod:`.driveline_operating`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from cpva_mbs.core.errors import ModelError
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.model import checks
from cpva_mbs.model.checks import assign
from cpva_mbs.model.linear import LinearChain
from cpva_mbs.model.reader import Section
from cpva_mbs.powertrain.engine_torque import Engine
from cpva_mbs.powertrain.governor import IdleGovernor
from cpva_mbs.powertrain.starter import Starter
from cpva_mbs.components.rotors import driveline_linear, driveline_operating
from cpva_mbs.components.rotors.base import BuildContext, Rotor, RotorMount
from cpva_mbs.components.rotors.dmf import ArcSpring, dmf_shapes
from cpva_mbs.components.rotors.driveline_linear import RK_STABILITY, STEP_SAFETY
from cpva_mbs.components.rotors.driveline_operating import DMFOperatingPoint
from cpva_mbs.components.rotors.driveline_reader import DEFAULT_CYLINDER_INERTIAS, read_driveline
from cpva_mbs.components.rotors.driveline_tree import RUN_UP_SPEED_FILTER_REVOLUTIONS, build_driveline
from cpva_mbs.mechanics.shapes import Shape
from cpva_mbs.core.units import RPM_TO_RAD_S

if TYPE_CHECKING:  # annotations only: the run-up is read by the model layer
    from cpva_mbs.model.run_up import RunUp

__all__ = ["DrivelineRotor", "DMFOperatingPoint", "RK_STABILITY", "STEP_SAFETY", "RUN_UP_SPEED_FILTER_REVOLUTIONS"]


def _shaft_entry(k: int, entry: object, dmf_pair: int) -> float:
    """``shaft_stiffness`` entry ``k`` as a stiffness, N m/rad: a number > 0 (``math.inf``
    rigid); the DMF pair's entry is ignored (0.0 unless a number)."""
    if k == dmf_pair - 1:  # the DMF's own stiffness is arc_spring's
        return float(entry) if checks.is_number(entry) else 0.0
    if checks.is_number(entry) and entry > 0 and not math.isnan(entry):
        return float(entry)  # math.inf: rigid
    raise ModelError(f'position {k}: expected a stiffness > 0 N m/rad, "rigid" or "dmf", got {entry!r}',
                     field="shaft_stiffness")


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
    key_off_time : float or None
        Engine stop (the ``[rotor.stop]`` table): from this time on (s) the fuel is cut, the
        governor is off (its integrator frozen) and the starter stays out of mesh; the
        cylinders keep compressing and expanding (motored) and the chain runs down to rest.
        None: the engine runs to the end.
    """

    type: ClassVar[str] = "driveline"
    takes_run_up: ClassVar[bool] = True
    own_engine: ClassVar[bool] = True
    governs_run_up: ClassVar[bool] = True
    start_up: ClassVar[bool] = True
    own_initial_speed: ClassVar[bool] = True
    contact_events: ClassVar[bool] = True
    """Every link of the built chain is a root joint on the axis (the bodies and the governor's
    virtual coordinates), and the absorbers ride on one carrier, the DMF secondary: the
    roller groups' contact-event model runs on it (the eliminated ODE of
    :mod:`cpva_mbs.run.exudyn`)."""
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
    cylinder_inertias: tuple[int, ...] = DEFAULT_CYLINDER_INERTIAS
    ring_gear: int | None = None
    starter: Starter | None = field(default_factory=Starter)
    engine: Engine | None = field(default_factory=Engine)
    governor: IdleGovernor | None = field(default_factory=IdleGovernor)
    initial_speed_rpm: float = 0.0
    initial_crank_angle_deg: float = 0.0
    key_off_time: float | None = None

    def __post_init__(self) -> None:
        # the reader's checks, in its order and words (fields as the model file names them),
        # and the chain's own rules (reported for the whole table, as the reader always has)
        n = self._check_chain()
        self._check_numbers(n)
        self._check_ring_gear(n)
        self._check_parts(n)
        groups = self.groups()
        if groups.index(self._group_of(self.dmf_pair - 1)) == groups.index(self._group_of(self.dmf_pair)):
            raise ModelError("driveline: the DMF pair cannot be rigid")

    def _check_chain(self) -> int:
        """Check ``inertias``, ``shaft_stiffness`` and ``dmf_pair``; the number of inertias."""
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
        assign(self, "shaft_stiffness",
               tuple(_shaft_entry(k, entry, self.dmf_pair) for k, entry in enumerate(self.shaft_stiffness)))
        return n

    def _check_numbers(self, n: int) -> None:
        """Check the speeds, the dampings of the ``n`` inertias and the crank angle."""
        assign(self, "speed_rpm", checks.number(self.speed_rpm, "speed_rpm", positive=True, unit="rpm"))
        for name, length in (("shaft_damping", n - 1), ("ground_damping", n)):
            value = getattr(self, name)
            assign(self, name, (0.0,) * length if not value else
                   checks.numbers(value, name, nonnegative=True, length=length, unit="N m s/rad"))
        if self.shaft_damping[self.dmf_pair - 1] != 0.0:
            raise ModelError(f"the DMF pair's entry (position {self.dmf_pair - 1}) must be 0: "
                             "the DMF's damping is arc_spring.damping", field="shaft_damping")
        assign(self, "initial_speed_rpm", checks.number(self.initial_speed_rpm, "initial_speed_rpm", nonnegative=True,
                                                        unit="rpm"))
        assign(self, "initial_crank_angle_deg", checks.number(self.initial_crank_angle_deg, "initial_crank_angle_deg",
                                                              unit="deg"))
        assign(self, "key_off_time", checks.optional_number(self.key_off_time, "stop.key_off_time", minimum=0.0,
                                                            unit="s"))

    def _check_ring_gear(self, n: int) -> None:
        """Check ``ring_gear`` (default: the DMF primary) is an inertia number 1..n."""
        ring = self.ring_gear if self.ring_gear is not None else self.dmf_pair
        ring = checks.integer(ring, "ring_gear", minimum=1)
        if ring > n:
            raise ModelError(f"expected an inertia number 1..{n}, got {ring}", field="ring_gear")
        assign(self, "ring_gear", ring)

    def _check_parts(self, n: int) -> None:
        """Check the arc spring, starter, engine (with its ``cylinder_inertias``) and governor;
        the governor's idle speed is ``speed_rpm``."""
        checks.instance(self.arc_spring, ArcSpring, "arc_spring")
        if self.starter is not None:
            checks.instance(self.starter, Starter, "starter")
        if self.engine is not None:
            checks.instance(self.engine, Engine, "engine")
            self._check_cylinders(n)
        assign(self, "cylinder_inertias", tuple(self.cylinder_inertias))
        if self.governor is not None:
            checks.instance(self.governor, IdleGovernor, "governor")
            if self.governor.idle_speed_rpm != self.speed_rpm:
                # the rotor's nominal speed is the governor's target (one number in the model file)
                assign(self, "governor", replace(self.governor, idle_speed_rpm=self.speed_rpm))

    def _check_cylinders(self, n: int) -> None:
        """Check ``cylinder_inertias``: one inertia number 1..n per cylinder of the engine."""
        raw = self.cylinder_inertias
        if not (isinstance(raw, (list, tuple)) and len(raw) == self.engine.cylinders
                and all(isinstance(c, int) and not isinstance(c, bool) and 1 <= c <= n for c in raw)):
            shown = list(raw) if isinstance(raw, (list, tuple)) else raw
            raise ModelError(f"expected {self.engine.cylinders} inertia numbers 1..{n} (one per cylinder), "
                             f"got {shown!r}", field="engine.cylinder_inertias")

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
        """Each body's name: its inertias joined by ``+`` (``"I8+I9"``)."""
        return ["+".join(f"I{i + 1}" for i in g) for g in self.groups()]

    def body_inertias(self) -> list[float]:
        """Each body's inertia, the sum of its inertias, kg m^2 (body order)."""
        return [sum(self.inertias[i] for i in g) for g in self.groups()]

    def body_ground_damping(self) -> list[float]:
        """Each body's damping to ground, the sum of its inertias', N m s/rad (body order)."""
        return [sum(self.ground_damping[i] for i in g) for g in self.groups()]

    def couplings(self) -> list[tuple[int, int, float, float]]:
        """(body a, body b, stiffness N m/rad, relative damping N m s/rad) of every non-rigid
        neighbour pair, the DMF's (:meth:`dmf_coupling`) with its ``shaft_stiffness`` and
        ``shaft_damping`` entries (0)."""
        out = []
        for k, stiffness in enumerate(self.shaft_stiffness):
            a, b = self.body_of(k + 1), self.body_of(k + 2)
            if a != b:
                out.append((a, b, stiffness, self.shaft_damping[k]))
        return out

    def dmf_coupling(self) -> int:
        """Index of the DMF in :meth:`couplings`."""
        a = self.body_of(self.dmf_pair)
        return next(k for k, c in enumerate(self.couplings()) if c[0] == a)

    def body_roles(self) -> list[str]:
        """What each lumped body is (:func:`cpva_mbs.components.rotors.driveline_linear.body_roles`)."""
        return driveline_linear.body_roles(self)

    # -- the linear chain (driveline_linear) ------------------------------------------------
    def chain_matrices(self, dmf_stiffness: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) of the lumped chain, SI, the DMF with ``dmf_stiffness`` (N m/rad; default
        its first stage): :func:`cpva_mbs.components.rotors.driveline_linear.chain_matrices`."""
        return driveline_linear.chain_matrices(self, dmf_stiffness)

    def natural_frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies of :meth:`chain_matrices`, Hz (ascending; the first
        is the rigid-body zero)."""
        return driveline_linear.natural_frequencies_hz(self)

    def stable_step(self, solver: str = "rk44") -> float:
        """Fixed step (s) an explicit ``solver`` stays stable at on the chain's stiffest mode:
        :func:`cpva_mbs.components.rotors.driveline_linear.stable_step`."""
        return driveline_linear.stable_step(self, solver)

    def linear_model(self) -> LinearChain:
        """The whole lumped chain as a :class:`cpva_mbs.model.linear.LinearChain`, the DMF at
        the stage stiffness of its operating twist:
        :func:`cpva_mbs.components.rotors.driveline_linear.linear_chain`."""
        return driveline_linear.linear_chain(self)

    def linear_channels(self) -> tuple[str, ...]:
        """One channel per lumped body (its first inertia's), in body order."""
        return tuple(f"I{group[0] + 1}" for group in self.groups())

    # -- the mean state and the run-up (driveline_operating) ----------------------------------
    def governor_feedforward(self) -> float:
        """The fuel command whose cycle-mean gas torque balances the drag to ground at idle
        speed, clamped to [0, 1]: :func:`cpva_mbs.components.rotors.driveline_operating.governor_feedforward`."""
        return driveline_operating.governor_feedforward(self)

    def fuel_authority(self) -> tuple[float, float]:
        """(motored, per_fuel): the engine's cycle-mean gas torque at zero fuel and its rise per
        unit of fuel command, N m (:func:`cpva_mbs.components.rotors.driveline_operating.fuel_authority`,
        computed once per rotor); (0, 0) without an engine."""
        if self.engine is None:
            return 0.0, 0.0
        cached = self.__dict__.get("_fuel_authority")
        if cached is None:
            cached = driveline_operating.fuel_authority(self.engine)
            object.__setattr__(self, "_fuel_authority", cached)
        return cached

    def run_up_fuel_coefficients(self, carried_inertia: float = 0.0) -> tuple[float, float, float]:
        """(u_0, per_speed 1/(rad/s), per_rate 1/(rad/s^2)) of a run-up's feed-forward with the
        absorbers' ``carried_inertia`` (kg m^2):
        :func:`cpva_mbs.components.rotors.driveline_operating.run_up_fuel_coefficients`."""
        return driveline_operating.run_up_fuel_coefficients(self, carried_inertia)

    def run_up_fuel(self, speed: float, rate: float = 0.0, carried_inertia: float = 0.0) -> float:
        """Mean fuel command (unclamped) that holds ``speed`` (rad/s) while accelerating at
        ``rate`` (rad/s^2): the run-up's feed-forward (:meth:`run_up_fuel_coefficients`)."""
        return driveline_operating.run_up_fuel(self, speed, rate, carried_inertia)

    def quasi_static_angles(self, speed: float, rate: float = 0.0,
                            carried_inertia: float = 0.0) -> tuple[np.ndarray, DMFOperatingPoint]:
        """Each body's angle relative to cylinder 1's crank body (rad, body order) and the DMF's
        state at ``speed`` (rad/s) under a uniform acceleration ``rate`` (rad/s^2):
        :func:`cpva_mbs.components.rotors.driveline_operating.quasi_static_angles`."""
        return driveline_operating.quasi_static_angles(self, speed, rate, carried_inertia)

    def firing_ripple(self, speed: float, fuel: float, crank_angle: float = 0.0,
                      points: int = 7200) -> tuple[float, float]:
        """(speed ripple rad/s, angle ripple rad) of the engine side at ``crank_angle`` (rad)
        about the mean rotation at ``speed`` (rad/s) with fuel command ``fuel``:
        :func:`cpva_mbs.components.rotors.driveline_operating.firing_ripple`."""
        return driveline_operating.firing_ripple(self, speed, fuel, crank_angle, points)

    def dmf_static_state(self, torque: float) -> DMFOperatingPoint:
        """The DMF's static state carrying the mean ``torque`` (N m):
        :func:`cpva_mbs.components.rotors.driveline_operating.dmf_static_state`."""
        return driveline_operating.dmf_static_state(self.arc_spring, torque)

    def dmf_operating_point(self) -> DMFOperatingPoint:
        """The DMF's static state at steady rotation at the idle speed ``speed_rpm``.

        The mean torque through the DMF is the drag to ground of every body beyond it,
        ``Omega * sum(ground_damping)`` of the secondary side (N m; nothing else loads the
        secondary: the clutch is open); the static twist is where the arc springs' stage
        characteristic carries that torque, and its slope there is the stage stiffness the
        linear model uses (:meth:`dmf_static_state`). At zero mean torque that is the first
        stage at zero twist.
        """
        return self.dmf_static_state(self.speed * sum(self.ground_damping[self.dmf_pair:]))

    def run_up_problem(self, run_up: "RunUp", carried_inertia: float = 0.0) -> tuple[str, str] | None:
        """(field, message) of the first rule a run-up of this driveline breaks, or None (the
        absorbers' ``carried_inertia``, kg m^2, in the ramp's inertia torque):
        :func:`cpva_mbs.components.rotors.driveline_operating.run_up_problem`."""
        return driveline_operating.run_up_problem(self, run_up, carried_inertia)

    # -- Rotor interface -----------------------------------------------------------------
    @classmethod
    def from_section(cls, sec: Section) -> "DrivelineRotor":
        """Read the ``[rotor]`` table: :func:`cpva_mbs.components.rotors.driveline_reader.read_driveline`."""
        return read_driveline(cls, sec)

    def build(self, tree: TreeSystem, context: BuildContext = BuildContext()) -> RotorMount:
        """Add the chain, its couplings, starter, cylinders and governor to ``tree``
        (:func:`cpva_mbs.components.rotors.driveline_tree.build_driveline`).

        Parameters
        ----------
        tree : TreeSystem
        context : BuildContext
            ``run_up``: drive a run-up (module docstring): the engine fires from t = 0 at
            ``start_rpm`` (= ``initial_speed_rpm``), the governor follows Omega_ref with the
            run-up's feed-forward; no starter torque, no after-start set-point.
            ``carried_inertia``: the absorbers' locked inertia on the DMF secondary, kg m^2:
            part of the ramp's inertia torque in a run-up (feed-forward and quasi-static twist).

        Raises
        ------
        ModelError
            The run-up breaks one of :meth:`run_up_problem`'s rules.
        """
        return build_driveline(self, tree, context)

    def mechanism_shapes(self, outer_radius: float | None = None) -> list[Shape]:
        """The DMF of the driveline, whose secondary carries the absorbers (rotor frame, m;
        :func:`cpva_mbs.components.rotors.dmf.dmf_shapes`); the other inertias are not drawn."""
        return dmf_shapes(outer_radius)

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

    def key_off(self) -> float | None:
        """``key_off_time`` (s; ``[rotor.stop]``), or None."""
        return self.key_off_time

    def engine_cylinders(self) -> int | None:
        """The engine's cylinder count, or None without ``[rotor.engine]``."""
        return self.engine.cylinders if self.engine is not None else None

    def with_added_inertia(self, inertia: float) -> "DrivelineRotor":
        """The same driveline with ``inertia`` (kg m^2) added to the DMF secondary."""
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
        if self.key_off_time is not None:
            out["stop"] = {"key_off_time": self.key_off_time}
        return out
