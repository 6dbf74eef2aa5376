"""The ``[rotor] type = "driveline"`` table read into a
:class:`~cpva_mbs.components.rotors.driveline.DrivelineRotor` (docs/model-files.md): the chain's lists,
the arc spring, and the optional ``starter``, ``engine``, ``governor`` and ``stop`` tables, each
value checked in the reader's words (field, expected, got).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from cpva_mbs.core.errors import ModelError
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
from cpva_mbs.components.rotors.dmf import read_arc_spring

if TYPE_CHECKING:  # annotations only
    from cpva_mbs.components.rotors.driveline import DrivelineRotor

DEFAULT_CYLINDER_INERTIAS = (3, 4, 5, 6)
"""1-based inertias carrying cylinders 1..4's crank throws when the file names none."""


def read_driveline(cls: type["DrivelineRotor"], sec: Section) -> "DrivelineRotor":
    """The driveline ``cls`` of the ``[rotor]`` table ``sec`` (unknown keys refused).

    Raises
    ------
    ModelError
        A value breaks its rule; the message names the file, the field and what was expected.
    """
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
    engine, cylinders = _read_engine_table(sec, n)
    governor = _read_governor(sec.section("governor", required=False), engine is not None)
    key_off = _read_stop(sec.section("stop", required=False))
    sec.done(extra_allowed=("type",))
    return sec.construct(cls, inertias, stiffness, dmf_pair, spring, speed, shaft_damping, ground_damping,
                         cylinders, ring, starter, engine, governor, initial_speed, initial_angle, key_off)


def _read_shafts(sec: Section, n: int) -> tuple[tuple[float, ...], int]:
    """``shaft_stiffness``: n-1 entries, numbers > 0 (N m/rad), ``"rigid"`` or one ``"dmf"``;
    the stiffnesses (``math.inf`` rigid, 0 the DMF's) and the DMF pair (1-based)."""
    raw = sec.raw("shaft_stiffness")
    if not isinstance(raw, list) or len(raw) != n - 1:
        raise sec.error("shaft_stiffness", f"expected a list of {n - 1} entries (one per neighbour pair of the {n} inertias)")
    values = tuple(_shaft_value(sec, k, entry) for k, entry in enumerate(raw))
    dmf = [k + 1 for k, entry in enumerate(raw) if entry == "dmf"]
    if len(dmf) != 1:
        raise sec.error("shaft_stiffness", f"expected exactly one \"dmf\" entry (the DMF between primary and secondary), got {len(dmf)}")
    return values, dmf[0]


def _shaft_value(sec: Section, k: int, entry: object) -> float:
    """Stiffness (N m/rad) of ``shaft_stiffness`` entry ``k``: 0 for ``"dmf"``, ``math.inf``
    for ``"rigid"``, else a finite number > 0."""
    if entry == "dmf":
        return 0.0
    if entry == "rigid":
        return math.inf
    if isinstance(entry, (int, float)) and not isinstance(entry, bool) and math.isfinite(entry) and entry > 0:
        return float(entry)
    raise sec.error("shaft_stiffness", f"position {k}: expected a stiffness > 0 N m/rad, \"rigid\" or \"dmf\", got {entry!r}")


def _inertia_number(sec: Section, key: str, default: int, n: int) -> int:
    """A 1-based inertia number 1..n."""
    value = sec.integer(key, default, minimum=1)
    if value > n:
        raise sec.error(key, f"expected an inertia number 1..{n}, got {value}")
    return value


def _read_starter(sec: Section | None) -> Starter | None:
    """The ``[rotor.starter]`` table, or None without one (no starter)."""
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


def _read_engine_table(rotor: Section, n: int) -> tuple[Engine | None, tuple[int, ...]]:
    """The ``[rotor.engine]`` table (None without one: no cylinders) and its
    ``cylinder_inertias`` (:data:`DEFAULT_CYLINDER_INERTIAS` without the table)."""
    sec = rotor.section("engine", required=False)
    engine = _read_engine(sec, rotor)
    if sec is None:
        return engine, DEFAULT_CYLINDER_INERTIAS
    cylinders = _cylinder_inertias(sec, engine, n)
    sec.done()
    return engine, cylinders


def _read_geometry(sec: Section, rotor: Section) -> CrankGeometry:
    """The engine's slider crank; a field's own check is reported for the engine table, the
    rod longer than the crank radius for the rotor table."""
    g = CrankGeometry()
    values = (
        sec.number("bore", g.bore, positive=True, unit="m"),
        sec.number("stroke", g.stroke, positive=True, unit="m"),
        sec.number("conrod_length", g.conrod_length, positive=True, unit="m"),
        sec.number("compression_ratio", g.compression_ratio, minimum=MIN_COMPRESSION_RATIO),
    )
    try:
        return CrankGeometry(*values)
    except ModelError as exc:
        raise (sec.error(exc.field, exc.reason) if exc.field else rotor.error(None, exc.reason)) from None


def _read_firing_order(sec: Section, default: tuple[int, ...]) -> tuple[int, ...]:
    """``firing_order``: each cylinder number 1..n exactly once."""
    order = sec.raw("firing_order", list(default))
    if not (isinstance(order, list) and all(isinstance(c, int) and not isinstance(c, bool) for c in order)
            and sorted(order) == list(range(1, len(order) + 1))):
        raise sec.error("firing_order", f"expected each cylinder number 1..n exactly once, got {order!r}")
    return tuple(order)


def _read_engine(sec: Section | None, rotor: Section) -> Engine | None:
    """The ``[rotor.engine]`` table's engine (``cylinder_inertias`` aside), or None."""
    if sec is None:
        return None
    d = Engine()
    geometry = _read_geometry(sec, rotor)
    order = _read_firing_order(sec, d.firing_order)
    return sec.construct(
        Engine,
        geometry,
        order,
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
    """``cylinder_inertias``: one 1-based inertia number 1..n per cylinder of ``engine``."""
    raw = sec.raw("cylinder_inertias", list(DEFAULT_CYLINDER_INERTIAS))
    if not (isinstance(raw, list) and len(raw) == engine.cylinders
            and all(isinstance(c, int) and not isinstance(c, bool) and 1 <= c <= n for c in raw)):
        raise sec.error("cylinder_inertias", f"expected {engine.cylinders} inertia numbers 1..{n} (one per cylinder), got {raw!r}")
    return tuple(raw)


def _read_governor(sec: Section | None, has_engine: bool) -> IdleGovernor | None:
    """The ``[rotor.governor]`` table; without one the default governor with an engine, None
    without."""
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


def _read_stop(sec: Section | None) -> float | None:
    """The ``[rotor.stop]`` table's ``key_off_time`` (s, >= 0, required in the table), or
    None without the table (the engine runs to the end)."""
    if sec is None:
        return None
    key_off = sec.number("key_off_time", nonnegative=True, unit="s")
    sec.done()
    return key_off
