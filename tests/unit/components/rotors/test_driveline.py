"""Start-up driveline (:mod:`cpva_mbs.components.rotors.driveline`): the ``[rotor] type = "driveline"``
table, the chain's derived quantities and the force kernels of the built tree.

Every test starts from the shipped ``models/zeng_dmf_startup/startup_baseline.toml`` (parsed
once, then one field edited at a time) and checks against a reference written here: the raw
TOML values, closed forms (slider crank, Wiebe, DC-motor line, PI law, two-inertia mode) or a
separate computation (SciPy's generalised eigen-solver and adaptive quadrature). The tree is
the solver-neutral :class:`~cpva_mbs.mechanics.TreeSystem` and its kernels are evaluated with
the NumPy backend, so nothing here needs Exudyn.
"""
from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from cpva_mbs.core.errors import ModelError
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.modelfile.loader import model_from_dict
from cpva_mbs.model.run_up import RunUp
from cpva_mbs.powertrain import Engine, IdleGovernor, Starter
from cpva_mbs.components.rotors.dmf_elements import end_stop_torque, stage_torque
from cpva_mbs.components.rotors.base import BuildContext
from cpva_mbs.components.rotors.driveline import RK_STABILITY, STEP_SAFETY, DrivelineRotor
from cpva_mbs.core.xmath import NUMPY, PYMATH
from tests.conftest import MODELS

BASELINE = MODELS / "zeng_dmf_startup" / "startup_baseline.toml"
RAW = tomllib.loads(BASELINE.read_text())
SOURCE = "edited_startup_baseline.toml"  # the name the errors must quote
DELETE = object()
RPM = math.pi / 30.0  # rad/s per rpm, written out here
N_CHAIN = 8  # bodies of the baseline chain: 9 inertias, I8 and I9 rigidly joined

# An engine table with every value away from the defaults, so the closed forms below use the
# file's numbers and not the code's defaults.
ENGINE = {"bore": 0.09, "stroke": 0.08, "conrod_length": 0.15, "compression_ratio": 10.0,
          "reciprocating_mass": 0.5, "intake_pressure": 0.7e5, "exhaust_pressure": 1.05e5,
          "ambient_pressure": 1.0e5, "polytropic_exponent": 1.32, "heat_per_cycle": 1000.0,
          "start_of_combustion_deg": -4.0, "combustion_duration_deg": 45.0, "wiebe_a": 5.0, "wiebe_m": 2.0}


def _data(edits: dict | None = None) -> dict:
    """The parsed baseline file with ``{"rotor.x.y": value}`` edits (``DELETE`` removes)."""
    data = copy.deepcopy(RAW)
    for path, value in (edits or {}).items():
        *head, last = path.split(".")
        table = data
        for key in head:
            table = table[key]
        if value is DELETE:
            del table[last]
        else:
            table[last] = value
    return data


def _rotor(edits: dict | None = None) -> DrivelineRotor:
    return model_from_dict(_data(edits), source=SOURCE).rotor


FREE = {"rotor.starter": DELETE, "rotor.engine": DELETE, "rotor.governor": DELETE}
"""A free driveline: no starter, no cylinders, no governor."""


def _built(rotor: DrivelineRotor, run_up: RunUp | None = None):
    tree = TreeSystem()
    mount = rotor.build(tree, BuildContext(run_up=run_up))
    index = {link.name: i for i, link in enumerate(tree.links)}
    return tree, mount, index, {s.name: s for s in tree.states}


def _incidence_matrices(rotor_table: dict, dmf_stiffness: float):
    """(M, C, K) of the lumped baseline chain built here from the raw TOML lists: a rigid pair
    merges its two inertias, every other pair is a branch of an incidence matrix B (K = B^T
    diag(k) B), the DMF branch with ``dmf_stiffness`` and ``arc_spring.damping``."""
    inertias, shafts = rotor_table["inertias"], rotor_table["shaft_stiffness"]
    body = [0]
    for entry in shafts:
        body.append(body[-1] + (0 if entry == "rigid" else 1))
    m = body[-1] + 1
    mass, ground = np.zeros(m), np.zeros(m)
    for i, (j, c) in enumerate(zip(inertias, rotor_table["ground_damping"])):
        mass[body[i]] += j
        ground[body[i]] += c
    rows, k, c = [], [], []
    for i, entry in enumerate(shafts):
        if entry == "rigid":
            continue
        row = np.zeros(m)
        row[body[i]], row[body[i + 1]] = -1.0, 1.0
        rows.append(row)
        k.append(dmf_stiffness if entry == "dmf" else entry)
        c.append(rotor_table["arc_spring"]["damping"] if entry == "dmf" else rotor_table["shaft_damping"][i])
    b = np.array(rows)
    return np.diag(mass), np.diag(ground) + b.T @ np.diag(c) @ b, b.T @ np.diag(k) @ b


# -- the slider crank and cylinder pressure, written out from docs/model-files.md ---------------
def _cylinder_torque(phi, speed, fuel, e=ENGINE):
    """One cylinder's gas plus reciprocating torque (N m) at crank angle ``phi`` since its firing
    TDC (rad), crank speed ``speed`` (rad/s) and fuel command ``fuel``: gas (p - p_amb) A x',
    velocity torque -m x' x'' omega^2, x'' by a central difference of x' (h = 1e-5 rad: error
    ~ h^2 x''''/6 ~ 1e-12 m/rad^2, far below the 1e-7 tolerance the tests use)."""
    r, rod = e["stroke"] / 2, e["conrod_length"]
    lam, area = r / rod, math.pi * e["bore"] ** 2 / 4
    v_c = area * e["stroke"] / (e["compression_ratio"] - 1)
    v_bdc = v_c + area * e["stroke"]
    n = e["polytropic_exponent"]

    def travel(th):
        root = np.sqrt(1 - (lam * np.sin(th)) ** 2)
        return r * (1 - np.cos(th)) + rod * (1 - root), r * np.sin(th) * (1 + lam * np.cos(th) / root)

    x, dx = travel(phi)
    ddx = (travel(phi + 1e-5)[1] - travel(phi - 1e-5)[1]) / 2e-5
    volume = v_c + area * x
    psi = np.mod(phi + 2 * math.pi, 4 * math.pi) - 2 * math.pi  # cycle angle in [-2 pi, 2 pi)
    z = np.maximum(psi - math.radians(e["start_of_combustion_deg"]), 0) / math.radians(e["combustion_duration_deg"])
    burned = 1 - np.exp(-e["wiebe_a"] * z ** (e["wiebe_m"] + 1))
    closed = (e["intake_pressure"] * (v_bdc / volume) ** n
              + burned * (n - 1) * e["heat_per_cycle"] * fuel / v_c * (v_c / volume) ** n)
    exchange = np.where(psi > 0, e["exhaust_pressure"], e["intake_pressure"])
    pressure = np.where(np.abs(psi) < math.pi, closed, exchange)
    return (pressure - e["ambient_pressure"]) * area * dx - e["reciprocating_mass"] * dx * ddx * speed**2


def _mean_gas_torque(engine: Engine, fuel: float) -> float:
    """Cycle-mean gas torque of all cylinders (N m) by SciPy's adaptive quadrature over one
    720 deg cycle, split at the strokes and the start of combustion (an integrator independent
    of :meth:`Engine.mean_gas_torque`'s fixed grid)."""
    soc = math.radians(engine.start_of_combustion_deg)
    edges = sorted({-2 * math.pi, -math.pi, soc, 0.0, math.pi, 2 * math.pi})
    total = sum(scipy.integrate.quad(lambda p: engine.gas_torque(PYMATH, p, fuel), a, b, epsabs=1e-10,
                                     epsrel=1e-12, limit=200)[0] for a, b in zip(edges, edges[1:]))
    return engine.cylinders * total / (4 * math.pi)


# -- reading the [rotor] table -----------------------------------------------------------------
def test_the_shipped_file_reads_into_the_chain_it_lists():
    table = RAW["rotor"]
    rotor = _rotor()
    assert rotor.type == "driveline"
    assert rotor.inertias == tuple(table["inertias"])
    dmf = table["shaft_stiffness"].index("dmf")
    assert rotor.dmf_pair == dmf + 1  # 1-based primary: I7
    for k, entry in enumerate(table["shaft_stiffness"]):
        expected = 0.0 if entry == "dmf" else math.inf if entry == "rigid" else float(entry)
        assert rotor.shaft_stiffness[k] == expected, k
    assert rotor.shaft_damping == tuple(table["shaft_damping"])
    assert rotor.ground_damping == tuple(table["ground_damping"])
    assert rotor.speed_rpm == table["speed_rpm"]
    assert rotor.ring_gear == rotor.dmf_pair  # default: the ring gear sits on the DMF primary
    assert (rotor.initial_speed_rpm, rotor.initial_crank_angle_deg) == (0.0, 0.0)
    assert rotor.cylinder_inertias == (3, 4, 5, 6)
    assert rotor.arc_spring.stiffness == tuple(table["arc_spring"]["stiffness"])
    assert rotor.arc_spring.levels == tuple(table["arc_spring"]["hysteresis_torque"])
    # the empty [rotor.starter], [rotor.engine], [rotor.governor] tables are the documented defaults
    assert rotor.starter == Starter() and rotor.engine == Engine()
    assert rotor.governor == IdleGovernor(idle_speed_rpm=table["speed_rpm"])
    # the CPVA variant carries the same chain, and the table the rotor writes reads back equal
    assert model_from_dict(tomllib.loads(BASELINE.with_name("startup_cpva.toml").read_text())).rotor == rotor
    assert model_from_dict({"rotor": rotor.to_dict()}).rotor == rotor


def test_absent_tables_switch_their_excitation_off_and_speed_rpm_is_the_idle_target():
    assert _rotor({"rotor.starter": DELETE}).starter is None
    free = _rotor(FREE)
    assert free.engine is None and free.governor is None and free.starter is None
    # an engine without a [rotor.governor] table gets the default governor
    assert _rotor({"rotor.governor": DELETE}).governor == IdleGovernor(idle_speed_rpm=850.0)
    # one number in the file: the rotor's speed_rpm is the governor's idle speed
    assert _rotor({"rotor.speed_rpm": 900.0}).governor.idle_speed_rpm == 900.0
    table = {**ENGINE, "cylinder_inertias": [2, 3, 4, 5], "firing_order": [1, 2, 4, 3]}
    engine = _rotor({"rotor.engine": table}).engine
    assert engine.geometry.bore == ENGINE["bore"] and engine.firing_order == (1, 2, 4, 3)
    assert _rotor({"rotor.engine": table}).cylinder_inertias == (2, 3, 4, 5)


SHAFTS = RAW["rotor"]["shaft_stiffness"]
BAD = [  # (edited field, value, field the error names, words of the message)
    ("rotor.inertias", [0.1, -1.0] + [0.1] * 7, "rotor.inertias", "> 0 kg m^2 at position 1"),
    ("rotor.inertias", "heavy", "rotor.inertias", "list of numbers"),
    ("rotor.shaft_stiffness", SHAFTS[:-1], "rotor.shaft_stiffness", "list of 8 entries"),
    ("rotor.shaft_stiffness", [SHAFTS[0], -1.0] + SHAFTS[2:], "rotor.shaft_stiffness", "position 1"),
    ("rotor.shaft_stiffness", [SHAFTS[0], "stiff"] + SHAFTS[2:], "rotor.shaft_stiffness", "'stiff'"),
    ("rotor.shaft_stiffness", [SHAFTS[0], math.inf] + SHAFTS[2:], "rotor.shaft_stiffness", '"rigid"'),
    ("rotor.shaft_stiffness", [SHAFTS[0], True] + SHAFTS[2:], "rotor.shaft_stiffness", "got True"),
    ("rotor.shaft_stiffness", SHAFTS[:6] + [1.0, "rigid"], "rotor.shaft_stiffness", 'exactly one "dmf"'),
    ("rotor.shaft_damping", [2.0] * 7, "rotor.shaft_damping", "expected 8 value(s)"),
    ("rotor.shaft_damping", [-2.0] + [0.0] * 7, "rotor.shaft_damping", ">= 0 N m s/rad"),
    ("rotor.shaft_damping", [2.0] + [0.0] * 5 + [1.0, 0.0], "rotor.shaft_damping", "arc_spring.damping"),
    ("rotor.ground_damping", [0.0] * 8, "rotor.ground_damping", "expected 9 value(s)"),
    ("rotor.ground_damping", [-1.0] + [0.0] * 8, "rotor.ground_damping", ">= 0 N m s/rad"),
    ("rotor.speed_rpm", 0.0, "rotor.speed_rpm", "> 0 rpm"),
    ("rotor.initial_speed_rpm", -1.0, "rotor.initial_speed_rpm", ">= 0 rpm"),
    ("rotor.initial_crank_angle_deg", "top", "rotor.initial_crank_angle_deg", "number deg"),
    ("rotor.ring_gear", 0, "rotor.ring_gear", ">= 1"),
    ("rotor.ring_gear", 10, "rotor.ring_gear", "1..9"),
    ("rotor.ring_gear", 7.0, "rotor.ring_gear", "integer"),
    ("rotor.arc_spring", DELETE, "rotor.arc_spring", "missing"),
    ("rotor.inertia", 1.0, "rotor.inertia", "did you mean 'inertias'"),
    ("rotor.starter.pinion_stall_torque", 0.0, "rotor.starter.pinion_stall_torque", "> 0 N m"),
    ("rotor.starter.pinion_no_load_speed_rpm", -1.0, "rotor.starter.pinion_no_load_speed_rpm", "> 0 rpm"),
    ("rotor.starter.gear_ratio", 0.0, "rotor.starter.gear_ratio", "> 0"),
    ("rotor.starter.disengage_speed_rpm", 0.0, "rotor.starter.disengage_speed_rpm", "> 0 rpm"),
    ("rotor.starter.ratio", 13.5, "rotor.starter.ratio", "unknown field"),
    ("rotor.engine.bore", 0.0, "rotor.engine.bore", "> 0 m"),
    ("rotor.engine.stroke", -0.08, "rotor.engine.stroke", "> 0 m"),
    ("rotor.engine.compression_ratio", 1.0, "rotor.engine.compression_ratio", ">= 1.0001"),
    ("rotor.engine.firing_order", [1, 2, 2, 4], "rotor.engine.firing_order", "exactly once"),
    ("rotor.engine.firing_order", [1.0, 3, 4, 2], "rotor.engine.firing_order", "exactly once"),
    ("rotor.engine.firing_order", [1, 5, 3, 6, 2, 4], "rotor.engine.cylinder_inertias", "expected 6 inertia numbers"),
    ("rotor.engine.cylinder_inertias", [3, 4, 5], "rotor.engine.cylinder_inertias", "expected 4 inertia numbers"),
    ("rotor.engine.cylinder_inertias", [3, 4, 5, 10], "rotor.engine.cylinder_inertias", "1..9"),
    ("rotor.engine.reciprocating_mass", -0.1, "rotor.engine.reciprocating_mass", ">= 0 kg"),
    ("rotor.engine.intake_pressure", 0.0, "rotor.engine.intake_pressure", "> 0 Pa"),
    ("rotor.engine.exhaust_pressure", 0.0, "rotor.engine.exhaust_pressure", "> 0 Pa"),
    ("rotor.engine.ambient_pressure", 0.0, "rotor.engine.ambient_pressure", "> 0 Pa"),
    ("rotor.engine.polytropic_exponent", 1.0, "rotor.engine.polytropic_exponent", ">= 1.0001"),
    ("rotor.engine.heat_per_cycle", -1.0, "rotor.engine.heat_per_cycle", ">= 0 J"),
    ("rotor.engine.start_of_combustion_deg", 180.0, "rotor.engine.start_of_combustion_deg", "<= 179.0 deg"),
    ("rotor.engine.combustion_duration_deg", 0.0, "rotor.engine.combustion_duration_deg", "> 0 deg"),
    ("rotor.engine.wiebe_a", 0.0, "rotor.engine.wiebe_a", "> 0"),
    ("rotor.engine.wiebe_m", -1.0, "rotor.engine.wiebe_m", ">= 0"),
    ("rotor.engine.firing_speed_rpm", 0.0, "rotor.engine.firing_speed_rpm", "> 0 rpm"),
    ("rotor.engine.sync_revolutions", -1.0, "rotor.engine.sync_revolutions", ">= 0 revolutions"),
    ("rotor.engine.bore_mm", 86.0, "rotor.engine.bore_mm", "did you mean 'bore'"),
    ("rotor.governor.proportional_gain", -1.0, "rotor.governor.proportional_gain", ">= 0"),
    ("rotor.governor.integral_gain", -1.0, "rotor.governor.integral_gain", ">= 0 1/s"),
    ("rotor.governor.feedforward", 1.5, "rotor.governor.feedforward", "<= 1.0"),
    ("rotor.governor.run_up_time", -1.0, "rotor.governor.run_up_time", ">= 0 s"),
    ("rotor.governor.start_speed_rpm", 0.0, "rotor.governor.start_speed_rpm", "> 0 rpm"),
]


@pytest.mark.parametrize("edited, value, field, words", BAD,
                         ids=[f"{b[0]}={'<deleted>' if b[1] is DELETE else repr(b[1])}"[:60] for b in BAD])
def test_each_bad_field_is_refused_naming_it(edited, value, field, words):
    with pytest.raises(ModelError) as info:
        _rotor({edited: value})
    message = str(info.value)
    assert info.value.field == field, message
    assert message.startswith(f"{SOURCE}: {field}: "), message  # the file, then the field
    assert words in message and "\n" not in message, message


def test_a_connecting_rod_shorter_than_the_crank_radius_is_refused_for_the_rotor_table():
    # the slider-crank rule spans two fields; it is reported for the rotor table, naming both
    with pytest.raises(ModelError) as info:
        _rotor({"rotor.engine.conrod_length": 0.04})  # < stroke / 2 = 0.043 m
    assert info.value.field == "rotor" and SOURCE in str(info.value)
    assert "engine.conrod_length" in str(info.value) and "crank radius" in str(info.value)


def test_the_constructor_refuses_in_the_readers_field_names():
    spring = _rotor().arc_spring
    good = dict(inertias=(0.1, 0.2, 0.3), shaft_stiffness=(0.0, math.inf), dmf_pair=1, arc_spring=spring,
                starter=None, engine=None, governor=None)
    assert DrivelineRotor(**good).groups() == [(0,), (1, 2)]
    for edit, field in ((dict(shaft_stiffness=(0.0, -1.0)), "shaft_stiffness"),
                        (dict(shaft_stiffness=(0.0,)), "shaft_stiffness"),
                        (dict(shaft_damping=(1.0, 0.0)), "shaft_damping"),
                        (dict(ground_damping=(0.0, 0.0)), "ground_damping"),
                        (dict(ring_gear=4), "ring_gear"),
                        (dict(speed_rpm=-1.0), "speed_rpm"),
                        (dict(engine=Engine(), cylinder_inertias=(1, 2, 3, 9)), "engine.cylinder_inertias")):
        with pytest.raises(ModelError) as info:
            DrivelineRotor(**{**good, **edit})
        assert info.value.field == field, (edit, str(info.value))


def test_a_single_inertia_is_refused_for_inertias():
    with pytest.raises(ModelError) as info:
        _rotor({"rotor.inertias": [0.1], "rotor.shaft_stiffness": [], "rotor.shaft_damping": DELETE,
                "rotor.ground_damping": DELETE})
    assert info.value.field == "rotor.inertias", str(info.value)


def test_the_dmf_entry_of_shaft_damping_is_quoted_in_the_lists_position_convention():
    with pytest.raises(ModelError) as negative:
        _rotor({"rotor.shaft_damping": [-2.0] + [0.0] * 7})
    assert "position 0" in str(negative.value)  # the first entry: positions count from 0
    damping = [0.0] * 8
    damping[RAW["rotor"]["shaft_stiffness"].index("dmf")] = 1.0  # index 6
    with pytest.raises(ModelError) as info:
        _rotor({"rotor.shaft_damping": damping})
    assert "position 6" in str(info.value), str(info.value)


# -- structure and derived quantities ----------------------------------------------------------
def test_rigid_pairs_lump_and_the_chain_matrices_are_the_shafts():
    rotor = _rotor()
    assert rotor.groups() == [(0,), (1,), (2,), (3,), (4,), (5,), (6,), (7, 8)]
    assert rotor.body_names()[-1] == "I8+I9" and rotor.body_of(9) == rotor.body_of(8) == 7
    assert rotor.body_roles() == ["front end", "front end", "crank 1", "crank 2", "crank 3", "crank 4",
                                  "DMF primary", "DMF secondary"]
    for stage in (None, 366.4):
        expected = _incidence_matrices(RAW["rotor"], 44.1 if stage is None else stage)  # 44.1: first stage
        for got, want in zip(rotor.chain_matrices(stage), expected):
            np.testing.assert_allclose(got, want, rtol=1e-15, atol=1e-9)  # same sums, other order
    # the absorbers' inertia joins the DMF secondary (I8), nothing else changes
    added = rotor.with_added_inertia(0.004)
    assert added.inertias[7] == pytest.approx(RAW["rotor"]["inertias"][7] + 0.004, rel=1e-15)
    assert added.inertias[:7] == rotor.inertias[:7] and added.inertias[8] == rotor.inertias[8]


def test_natural_frequencies_against_a_two_inertia_closed_form_and_scipy():
    spring = _rotor().arc_spring
    j1, j2, j3 = 0.133, 0.062, 0.0781
    # I2 and I3 rigidly joined: the DMF mode of J1 against J2 + J3
    chain = DrivelineRotor((j1, j2, j3), (0.0, math.inf), 1, spring, starter=None, engine=None, governor=None)
    k, j23 = spring.stiffness[0], j2 + j3
    f = chain.natural_frequencies_hz()
    assert f[0] == pytest.approx(0.0, abs=1e-6)  # the free chain's rigid-body mode
    assert f[1] == pytest.approx(math.sqrt(k * (j1 + j23) / (j1 * j23)) / (2 * math.pi), rel=1e-12)
    # the baseline chain against SciPy's generalised symmetric eigen-solver on the matrices built here
    mass, _, stiff = _incidence_matrices(RAW["rotor"], 44.1)
    reference = np.sqrt(np.clip(scipy.linalg.eigh(stiff, mass, eigvals_only=True), 0, None)) / (2 * math.pi)
    np.testing.assert_allclose(_rotor().natural_frequencies_hz(), reference, rtol=1e-9, atol=1e-5)


@pytest.mark.parametrize("solver", sorted(RK_STABILITY))
def test_stable_step_is_the_stiffest_stage_bound_rounded_down_to_two_digits(solver):
    rotor = _rotor()
    mass, _, stiff = _incidence_matrices(RAW["rotor"], max(RAW["rotor"]["arc_spring"]["stiffness"]))
    omega = math.sqrt(scipy.linalg.eigh(stiff, mass, eigvals_only=True).max())
    bound = {"rk44": 2 * math.sqrt(2), "rk67": 1.3}[solver]  # RK44's imaginary-axis bound; RK67 measured
    raw = STEP_SAFETY * bound / omega
    step = rotor.stable_step(solver)
    unit = 10.0 ** (math.floor(math.log10(raw)) - 1)  # the second significant digit
    assert step <= raw * (1 + 1e-12) and raw - step < unit  # rounded down, by less than one unit
    assert step / unit == pytest.approx(round(step / unit), abs=1e-9)  # two significant digits
    with pytest.raises(ValueError, match="rk44"):
        rotor.stable_step("euler")


def test_stable_step_holds_at_the_end_stop():
    spring = _rotor().arc_spring
    j1, j2 = 0.133, 0.1401
    chain = DrivelineRotor((j1, j2), (0.0,), 1, spring, starter=None, engine=None, governor=None)
    k = spring.stiffness[-1] + 100 * spring.stiffness[-1]  # beyond max_angle: last stage + end stop
    omega = math.sqrt(k * (j1 + j2) / (j1 * j2))
    assert omega * chain.stable_step("rk44") <= 2 * math.sqrt(2)


def test_dmf_static_state_inverts_the_stage_characteristic():
    spring = _rotor().arc_spring
    k, x = spring.stiffness, spring.stage_limits
    rotor = _rotor()
    # hand-written: stage 1 and stage 2
    assert rotor.dmf_static_state(0.3).angle == pytest.approx(0.3 / k[0], rel=1e-14)
    point = rotor.dmf_static_state(-5.0)  # the sign of the torque does not change the twist's size
    assert point.angle == pytest.approx(x[0] + (5.0 - k[0] * x[0]) / k[1], rel=1e-14)
    assert (point.stage, point.label, point.stiffness, point.torque) == (2, "stage 2", k[1], -5.0)
    # every stage: the spring kernel of dmf_elements carries the torque at the twist found
    for torque in np.linspace(0.01, 400.0, 97):
        point = rotor.dmf_static_state(torque)
        assert -stage_torque(NUMPY, point.angle, k, x) == pytest.approx(torque, rel=1e-12)
        bounds = (0.0,) + x + (spring.max_angle,)
        assert bounds[point.stage - 1] <= point.angle <= bounds[point.stage] + 1e-15
        assert point.stiffness == k[point.stage - 1]
    # beyond max_angle the end stop adds its stiffness
    at_stop = -stage_torque(NUMPY, spring.max_angle, k, x)
    point = rotor.dmf_static_state(at_stop + 100.0)
    stop = 100 * k[-1]  # default stop stiffness
    assert point.label == "end stop" and point.stiffness == pytest.approx(k[-1] + stop, rel=1e-15)
    assert point.angle == pytest.approx(spring.max_angle + 100.0 / (k[-1] + stop), rel=1e-14)
    total = stage_torque(NUMPY, point.angle, k, x) + end_stop_torque(NUMPY, point.angle, spring.max_angle, stop)
    assert -total == pytest.approx(at_stop + 100.0, rel=1e-12)


def test_dmf_operating_point_carries_the_drag_beyond_the_dmf():
    assert _rotor().dmf_operating_point().torque == 0.0  # nothing to ground beyond the DMF in the file
    damping = [0.0, 0.0, 0.25, 0.25, 0.25, 0.25, 0.0, 0.3, 0.2]
    point = _rotor({"rotor.ground_damping": damping}).dmf_operating_point()
    torque = 0.5 * 850.0 * RPM  # (0.3 + 0.2) N m s/rad at idle: 44.5 N m
    assert point.torque == pytest.approx(torque, rel=1e-14)
    k, x = RAW["rotor"]["arc_spring"]["stiffness"], RAW["rotor"]["arc_spring"]["stage_limits"]
    carried_2 = k[0] * x[0] + k[1] * (x[1] - x[0])  # 14.95 N m at the end of stage 2: stage 3
    assert point.stage == 3 and point.stiffness == k[2]
    assert point.angle == pytest.approx(x[1] + (torque - carried_2) / k[2], rel=1e-13)


def test_quasi_static_angles_are_the_static_equilibrium_of_the_chain():
    """On a uniform acceleration a at speed Omega, q = Omega t + a t^2/2 + angles solves
    M q'' + C q' + K q = f when K angles = f - M a - C Omega (f: the engine's mean torque, shared
    by the four cranks). The DMF carries J_secondary a = 0.28 N m, inside its first stage
    (44.1 N m/rad up to 0.577 N m), so K is the linear chain's."""
    rotor = _rotor()
    speed, rate = 850.0 * RPM, 2.0
    angles, point = rotor.quasi_static_angles(speed, rate)
    mass, _, stiff = _incidence_matrices(RAW["rotor"], 44.1)
    ground = np.array(RAW["rotor"]["ground_damping"][:7] + [sum(RAW["rotor"]["ground_damping"][7:])])
    need = np.diag(mass) * rate + ground * speed  # what each body needs: J a + c Omega
    supply = np.zeros(N_CHAIN)
    supply[2:6] = need.sum() / 4
    np.testing.assert_allclose(stiff @ angles, supply - need, rtol=0, atol=1e-9)  # ~1e-15 x K |angles|
    assert angles[2] == 0.0  # relative to cylinder 1's crank
    secondary = RAW["rotor"]["inertias"][7] + RAW["rotor"]["inertias"][8]
    assert point.torque == pytest.approx(secondary * rate, rel=1e-12) and point.stage == 1
    assert angles[7] - angles[6] == pytest.approx(-secondary * rate / 44.1, rel=1e-10)  # the secondary lags


def test_governor_feedforward_balances_the_idle_drag():
    rotor = _rotor()
    drag = sum(RAW["rotor"]["ground_damping"]) * 850.0 * RPM  # 1 N m s/rad at idle: 89 N m
    u = rotor.governor_feedforward()
    assert 0.0 < u < 1.0
    # the engine's 14400-point mean against adaptive quadrature: 4e-9 apart (measured), 1e-7 asserted
    assert _mean_gas_torque(rotor.engine, u) == pytest.approx(drag, rel=1e-7)
    assert _rotor({"rotor.governor": {"feedforward": 0.3}}).governor_feedforward() == 0.3  # given: used as is
    heavy = [0.0, 0.0, 25.0, 25.0, 25.0, 25.0, 0.0, 0.0, 0.0]  # 8.9 kN m of drag: more than full fuel
    assert _rotor({"rotor.ground_damping": heavy}).governor_feedforward() == 1.0
    assert _rotor(FREE).governor_feedforward() == 0.0


def test_run_up_fuel_supplies_drag_and_inertia_torque():
    rotor = _rotor()
    drag, inertia, carried = sum(RAW["rotor"]["ground_damping"]), sum(RAW["rotor"]["inertias"]), 0.004
    for rpm, rate in ((850.0, 0.0), (1000.0, 5.0), (1200.0, -3.0)):
        u = rotor.run_up_fuel(rpm * RPM, rate, carried)
        assert _mean_gas_torque(rotor.engine, u) == pytest.approx(
            drag * rpm * RPM + (inertia + carried) * rate, rel=1e-7)  # quadrature vs grid, as above
    with pytest.raises(ValueError, match="heat_per_cycle"):
        _rotor({"rotor.engine": {"heat_per_cycle": 0.0}}).run_up_fuel(100.0)


def test_firing_ripple_integrates_the_cycles_torque_on_the_engine_side():
    """J_e Omega d(dw)/dtheta = T(theta) - mean T, d(angle)/dtheta = dw / Omega, J_e = I1..I7;
    checked on intervals with SciPy's quadrature of the cylinders' torque (the 7200-point
    trapezoid and linear interpolation leave 4e-6 of the ripple's peak-to-peak, measured: 1e-4
    is asserted; the angle's central difference over the interpolated grid 4e-5: 5e-4)."""
    rotor = _rotor()
    engine, speed, fuel = rotor.engine, 900.0 * RPM, 0.5
    inertia = sum(RAW["rotor"]["inertias"][:7])

    def torque(theta):
        return sum(engine.cylinder_torque(PYMATH, theta - a, speed, fuel) for a in engine.firing_angles())

    mean = scipy.integrate.quad(torque, 0.0, 4 * math.pi, limit=400)[0] / (4 * math.pi)
    ripple = [rotor.firing_ripple(speed, fuel, a)[0] for a in np.linspace(0, 4 * math.pi, 41)]
    amplitude = max(ripple) - min(ripple)
    assert amplitude > 1.0  # rad/s: a real ripple, not a zero
    for a, b in ((0.2, 1.1), (1.0, 2.9), (3.0, 9.5)):
        gain = scipy.integrate.quad(lambda t: torque(t) - mean, a, b, limit=400)[0] / (inertia * speed)
        assert rotor.firing_ripple(speed, fuel, b)[0] - rotor.firing_ripple(speed, fuel, a)[0] == pytest.approx(
            gain, abs=1e-4 * amplitude)
    h = 1e-3
    for a in (0.4, 2.0, 5.0):
        slope = (rotor.firing_ripple(speed, fuel, a + h)[1] - rotor.firing_ripple(speed, fuel, a - h)[1]) / (2 * h)
        assert slope == pytest.approx(rotor.firing_ripple(speed, fuel, a)[0] / speed, abs=5e-4 * amplitude / speed)
    assert _rotor(FREE).firing_ripple(speed, fuel) == (0.0, 0.0)


# -- the built tree ----------------------------------------------------------------------------
def test_built_tree_has_one_coordinate_per_body_and_the_controllers_states():
    rotor = _rotor({"rotor.initial_speed_rpm": 100.0, "rotor.initial_crank_angle_deg": 30.0})
    tree, mount, index, states = _built(rotor)
    table = RAW["rotor"]
    # 8 bodies + the governor's integrator + the time since the first firing
    assert tree.size == N_CHAIN + 2 and list(index)[N_CHAIN:] == ["governor_integral", "since_firing"]
    lumped = [table["inertias"][i] + (table["inertias"][8] if i == 7 else 0.0) for i in range(N_CHAIN)]
    for i, link in enumerate(tree.links[:N_CHAIN]):
        assert (link.parent, link.joint, link.mass) == (-1, "revolute_z", 0.0)
        assert link.inertia == pytest.approx(lumped[i], rel=1e-15)
        assert link.damping == table["ground_damping"][i] + (table["ground_damping"][8] if i == 7 else 0.0)
        assert link.q0 == pytest.approx(math.radians(30.0), rel=1e-15)
        assert link.v0 == pytest.approx(100.0 * RPM, rel=1e-15)
    for name in ("governor_integral", "since_firing"):
        link = tree.links[index[name]]
        assert (link.inertia, link.q0, link.v0, link.damping) == (1.0, 0.0, 0.0, 0.0)
    assert mount.excited == 6 and mount.mount == 7  # DMF primary I7, secondary I8+I9
    assert tree.channels["I9"].terms == tree.channels["I8"].terms == ((7, 1.0),)
    assert tree.channels["rotor"].terms == ((7, 1.0),) and tree.channels["primary"].terms == ((6, 1.0),)
    assert tree.channels["dmf_angle"].terms == ((7, 1.0), (6, -1.0))
    assert {n: s.current for n, s in states.items()} == {
        "dmf_hysteresis_anchor": 0.0, "starter_engaged": 1.0, "ignition": 0.0}
    # without a set-point ramp no clock; a free chain has its bodies alone and no friction state
    # without hysteresis levels
    assert _built(_rotor({"rotor.governor": {"run_up_time": 0.0}}))[0].size == N_CHAIN + 1
    free = _rotor({**FREE, "rotor.arc_spring.hysteresis_torque": 0.0})
    tree, _, _, states = _built(free)
    assert tree.size == N_CHAIN and states == {}


def test_shaft_and_dmf_torques_at_a_chosen_state():
    """Shaft k: k (q_b - q_a) + c (q_b' - q_a') on a, the opposite on b; the DMF at a twist
    x = 5e-4 rad inside the stick band (|x - anchor| < w = 1e-3) of its first stage:
    -k1 x - c x' - T_h1 x / w on the secondary, the opposite on the primary."""
    table = RAW["rotor"]
    tree, _, _, _ = _built(_rotor(FREE))
    q = [0.0, 1e-4, -2e-5, 3e-5, 1e-5, -4e-5, 0.0, 5e-4]
    q_t = [1.0, 1.5, 0.7, 0.2, -0.3, 0.4, 2.0, 1.2]
    expected = np.zeros(N_CHAIN)
    for a in range(6):  # K1..K6 between I1..I7
        b = a + 1
        torque = table["shaft_stiffness"][a] * (q[b] - q[a]) + table["shaft_damping"][a] * (q_t[b] - q_t[a])
        expected[a] += torque
        expected[b] -= torque
    spring = table["arc_spring"]
    x, x_t = q[7] - q[6], q_t[7] - q_t[6]
    dmf = -spring["stiffness"][0] * x - spring["damping"] * x_t - spring["hysteresis_torque"][0] * x / 1e-3
    expected[7] += dmf
    expected[6] -= dmf
    got = np.array(tree.generalised_forces(NUMPY, 0.0, q, q_t), float)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    assert tree.diagnostics["dmf_torque"](NUMPY, 0.0, q, q_t) == pytest.approx(dmf, rel=1e-12)


def test_internal_torques_of_a_free_driveline_balance_and_only_dissipate():
    """Without starter and engine every torque is internal: they sum to zero at any state
    (angular momentum: ground damping is the joints' own, outside the kernels); a rigid rotation
    loads nothing; at zero twist their power is -sum c (relative rate)^2."""
    table = RAW["rotor"]
    tree, _, _, _ = _built(_rotor(FREE))
    rng = np.random.default_rng(7)
    q = list(rng.normal(0.0, 0.05, (N_CHAIN, 200)))
    q_t = list(rng.normal(0.0, 20.0, (N_CHAIN, 200)))
    forces = np.array(tree.generalised_forces(NUMPY, 0.0, q, q_t))
    scale = np.abs(forces).max()
    assert scale > 1e3  # N m: the shafts really are loaded
    np.testing.assert_allclose(forces.sum(axis=0), 0.0, atol=1e-12 * scale)  # round-off of N m sums
    spin = [np.full(5, 0.3)] * N_CHAIN, [np.full(5, 80.0)] * N_CHAIN
    np.testing.assert_allclose(np.array(tree.generalised_forces(NUMPY, 0.0, *spin)), 0.0, atol=1e-12)
    zero = [np.zeros(200)] * N_CHAIN
    power = (np.array(tree.generalised_forces(NUMPY, 0.0, zero, q_t)) * np.array(q_t)).sum(axis=0)
    c = list(table["shaft_damping"][:6]) + [table["arc_spring"]["damping"]]
    expected = -sum(c[a] * (q_t[a + 1] - q_t[a]) ** 2 for a in range(7))
    np.testing.assert_allclose(power, expected, rtol=1e-12, atol=1e-9)


def test_starter_torque_is_the_dc_motor_line_on_the_ring_gear():
    """T = i T_s (1 - i omega / omega_0) >= 0 on the ring gear, released for good at 500 rpm."""
    stall, ratio, no_load = 11.0, 13.5, 3300.0 * RPM  # the documented starter defaults
    for ring, body in ((None, 6), (1, 0)):
        edits = {"rotor.engine": DELETE, "rotor.governor": DELETE}
        if ring is not None:
            edits["rotor.ring_gear"] = ring
        tree, _, _, states = _built(_rotor(edits))
        for speed in (0.0, 10.0, 20.0, 30.0):  # rad/s; the line reaches zero at 25.6 rad/s (244 rpm)
            state = [0.0] * N_CHAIN, [speed] * N_CHAIN
            expected = max(ratio * stall * (1 - ratio * speed / no_load), 0.0)
            forces = tree.generalised_forces(NUMPY, 0.0, *state)
            assert forces[body] == pytest.approx(expected, rel=1e-12, abs=1e-12), (ring, speed)
            assert sum(abs(f) for i, f in enumerate(forces) if i != body) < 1e-12
            assert tree.diagnostics["starter_torque"](NUMPY, 0.0, *state) == pytest.approx(expected, abs=1e-12)
        latch = states["starter_engaged"]
        assert latch.update([0.0] * N_CHAIN, [499.99 * RPM] * N_CHAIN, 1.0) == 1.0
        assert latch.update([0.0] * N_CHAIN, [500.01 * RPM] * N_CHAIN, 1.0) == 0.0
        assert latch.update([0.0] * N_CHAIN, [0.0] * N_CHAIN, 0.0) == 0.0  # stays released
        latch.current = 0.0
        assert tree.generalised_forces(NUMPY, 0.0, [0.0] * N_CHAIN, [0.0] * N_CHAIN)[body] == 0.0


def _engine_tree(engine_table: dict, governor: dict | None = None):
    edits = {"rotor.starter": DELETE, "rotor.engine": engine_table,
             "rotor.governor": governor or {"feedforward": 0.5, "proportional_gain": 0.0, "integral_gain": 0.0}}
    return _built(_rotor(edits))


def test_one_cylinders_torque_is_the_slider_crank_at_its_firing_phase():
    """Cylinder 3 fires second in 1-3-4-2, 180 deg after cylinder 1, on its own crank I5: with
    every body at crank angle theta (no twist, so no shaft or DMF torque) the torque on I5 is
    the closed form at theta - pi. Motored (ignition off) at rest: compression resists before its
    TDC, expansion drives after it, period 720 deg; fired at 900 rpm with the governor's fuel 0.5
    the Wiebe heat and the reciprocating torque add."""
    tree, _, _, states = _engine_tree(dict(ENGINE))
    size = tree.size
    theta = np.linspace(-math.pi, 3 * math.pi, 1601)[1:] + 1e-6  # one cycle, off the stroke ends

    def on_i5(speed, t=0.0):
        q = [theta] * N_CHAIN + [np.zeros_like(theta)] * (size - N_CHAIN)
        q_t = [np.full_like(theta, speed)] * N_CHAIN + [np.zeros_like(theta)] * (size - N_CHAIN)
        return np.asarray(tree.generalised_forces(NUMPY, t, q, q_t)[4])

    motored = on_i5(0.0)
    reference = _cylinder_torque(theta - math.pi, 0.0, 0.0)
    np.testing.assert_allclose(motored, reference, rtol=1e-9, atol=1e-9 * np.abs(reference).max())
    assert motored[(theta > math.pi - 1.0) & (theta < math.pi)].max() < 0.0  # compression before TDC
    assert motored[(theta > math.pi) & (theta < math.pi + 1.0)].min() > 0.0  # expansion after it
    zeros = [np.zeros_like(theta)] * (size - N_CHAIN)
    cycle_on = np.asarray(tree.generalised_forces(NUMPY, 0.0, [theta + 4 * math.pi] * N_CHAIN + zeros,
                                                  [np.zeros_like(theta)] * size)[4])
    # period 720 deg: equal up to the round-off of sin/cos at angles 4 pi larger (~1e-15 rad)
    np.testing.assert_allclose(cycle_on, motored, rtol=1e-9, atol=1e-9 * np.abs(motored).max())
    turn_on = np.asarray(tree.generalised_forces(NUMPY, 0.0, [theta + 2 * math.pi] * N_CHAIN + zeros,
                                                 [np.zeros_like(theta)] * size)[4])
    assert np.abs(turn_on - motored).max() > 0.5 * np.abs(motored).max()  # one revolution is not a cycle

    states["ignition"].current = 1.0
    fired = on_i5(900.0 * RPM)
    reference = _cylinder_torque(theta - math.pi, 900.0 * RPM, 0.5)
    np.testing.assert_allclose(fired, reference, rtol=1e-7, atol=1e-9 * np.abs(reference).max())
    assert fired.max() > 2 * motored.max()  # the combustion shows
    state = [0.0] * size, [900.0 * RPM] * N_CHAIN + [0.0] * (size - N_CHAIN)
    assert tree.diagnostics["fuel_command"](NUMPY, 0.0, *state) == 0.5


@pytest.mark.parametrize("order, inertias", [([1, 3, 4, 2], [3, 4, 5, 6]), ([1, 5, 3, 6, 2, 4], [1, 2, 3, 4, 5, 6])])
def test_cylinders_fire_in_order_and_the_main_orders_are_multiples_of_half_the_count(order, inertias):
    """Cylinder c fires 720/n deg x its place in the firing order after cylinder 1, so its
    crank's torque is cylinder 1's shifted by that angle; the engine's total torque repeats
    every 720/n deg, so a cycle's spectrum holds only the orders n/2, n, 3n/2, ... (in
    revolutions), the main orders."""
    n = len(order)
    tree, _, _, states = _engine_tree({**ENGINE, "firing_order": order, "cylinder_inertias": inertias})
    states["ignition"].current = 1.0
    size, speed = tree.size, 900.0 * RPM
    samples = 6144  # a multiple of n: the aliases of the main orders stay on main-order bins
    theta = np.arange(samples) * 4 * math.pi / samples + 1e-6
    q = [theta] * N_CHAIN + [np.zeros(samples)] * (size - N_CHAIN)
    q_t = [np.full(samples, speed)] * N_CHAIN + [np.zeros(samples)] * (size - N_CHAIN)
    forces = np.array(tree.generalised_forces(NUMPY, 0.0, q, q_t)[:N_CHAIN])
    first = np.asarray(forces[inertias[0] - 1])
    for place, cylinder in enumerate(order):
        lag = place * 4 * math.pi / n
        reference = _cylinder_torque(theta - lag, speed, 0.5)
        np.testing.assert_allclose(forces[inertias[cylinder - 1] - 1], reference, rtol=1e-7,
                                   atol=1e-9 * np.abs(first).max())
    total = forces.sum(axis=0)
    spectrum = np.abs(np.fft.rfft(total)) / samples  # bin j: order j/2 (the cycle is two revolutions)
    main = np.arange(len(spectrum)) % n == 0  # orders j/2 with j a multiple of n: multiples of n/2
    assert spectrum[n] > 10.0  # N m: the first main order n/2 is there
    assert spectrum[~main].max() < 1e-9 * spectrum[main].max()  # round-off: nothing between the main orders


def test_governor_integrates_the_speed_error_after_the_first_firing():
    """u = u_ff + k_p e / w_i + k_i I / w_i, e = w_t(s) - w_ring, w_t falling linearly from
    1100 rpm at the first firing to 850 rpm at s = 2.5 s; dI/dt = e unless u is saturated and e
    pushes further; the clock's rate s grows at 1 once fired."""
    tree, _, index, states = _engine_tree(dict(ENGINE), {"feedforward": 0.4})
    size, idle = tree.size, 850.0 * RPM
    integral, clock = index["governor_integral"], index["since_firing"]

    def state(ring_rpm, integral_value, since):  # I (rad) and s (s): the rates of the virtual coordinates
        q_t = [ring_rpm * RPM] * N_CHAIN + [0.0] * (size - N_CHAIN)
        q_t[integral], q_t[clock] = integral_value, since
        return [0.0] * size, q_t

    q, q_t = state(950.0, 0.0, 1.0)
    assert tree.generalised_forces(PYMATH, 0.0, q, q_t)[integral] == 0.0  # not fired: no integration
    assert tree.generalised_forces(PYMATH, 0.0, q, q_t)[clock] == 0.0
    assert tree.diagnostics["fuel_command"](PYMATH, 0.0, q, q_t) == 0.0
    states["ignition"].current = 1.0
    for ring_rpm, integral_value in ((950.0, 0.0), (1100.0, 3.0), (800.0, -5.0)):
        q, q_t = state(ring_rpm, integral_value, 1.0)
        error = (1100.0 - 250.0 * 1.0 / 2.5 - ring_rpm) * RPM  # set-point 1000 rpm at s = 1 s
        fuel = 0.4 + 2.0 * error / idle + 5.0 * integral_value / idle  # the default gains 2 and 5 1/s
        assert 0.0 < fuel < 1.0
        forces = tree.generalised_forces(PYMATH, 0.0, q, q_t)
        assert forces[integral] == pytest.approx(error, rel=1e-12) and forces[clock] == 1.0
        assert tree.diagnostics["fuel_command"](PYMATH, 0.0, q, q_t) == pytest.approx(fuel, rel=1e-12)
    q, q_t = state(100.0, 0.0, 1.0)  # far too slow: full fuel, and the integrator holds
    assert tree.generalised_forces(PYMATH, 0.0, q, q_t)[integral] == 0.0
    assert tree.diagnostics["fuel_command"](PYMATH, 0.0, q, q_t) == 1.0
    q, q_t = state(850.0, 0.0, 4.0)  # after the ramp the set-point is idle: no error at idle
    assert tree.generalised_forces(PYMATH, 0.0, q, q_t)[integral] == pytest.approx(0.0, abs=1e-12)


def test_ignition_waits_for_the_firing_speed_and_the_crank_cam_sync_then_latches():
    tree, _, _, states = _engine_tree(dict(ENGINE, firing_speed_rpm=200.0, sync_revolutions=1.25))
    fires, ring = states["ignition"].update, 6
    size = tree.size
    synced = 2 * math.pi * 1.25  # rad of ring-gear angle from the start (initial crank angle 0)

    def after(angle, rpm, current=0.0):
        q, q_t = [0.0] * size, [0.0] * size
        q[ring], q_t[ring] = angle, rpm * RPM
        return fires(q, q_t, current)

    assert after(synced + 0.01, 201.0) == 1.0
    assert after(synced - 0.01, 201.0) == 0.0  # fast enough, not yet synchronised
    assert after(synced + 0.01, 199.0) == 0.0  # synchronised, too slow
    assert after(0.0, 0.0, current=1.0) == 1.0  # once fired it keeps firing


def test_hysteresis_anchor_follows_the_dmf_twist_as_a_play_operator():
    """The anchor a moves only when the twist x leaves a +- w (w = 1e-3 rad): a_new = clamp(a, x - w, x + w)."""
    tree, _, _, states = _built(_rotor(FREE))
    update = states["dmf_hysteresis_anchor"].update
    for x, anchor, expected in ((0.0005, 0.0, 0.0), (0.01, 0.0, 0.009), (-0.01, 0.0, -0.009), (0.0095, 0.009, 0.009)):
        q = [0.0] * N_CHAIN
        q[6], q[7] = 0.2, 0.2 + x  # primary and secondary: twist x
        assert update(q, [0.0] * N_CHAIN, anchor) == pytest.approx(expected, abs=1e-15)


def test_a_run_up_starts_firing_with_the_speed_filter_and_no_starter():
    """The run-up's tree: ignition on and the starter released at t = 0, no after-start clock,
    and a governor speed that low-passes the ring gear, d w_f/dt = (w - w_f) / tau with tau one
    crank revolution at the start speed."""
    rotor = _rotor({"rotor.initial_speed_rpm": 850.0})
    tree, _, index, states = _built(rotor, RunUp(850.0, 1000.0, 8.0, 1.0))
    assert tree.size == N_CHAIN + 2 and "since_firing" not in index and "governor_speed" in index
    assert (states["ignition"].current, states["starter_engaged"].current) == (1.0, 0.0)
    start = 850.0 * RPM
    filtered = tree.links[index["governor_speed"]]
    assert filtered.inertia == 1.0 and filtered.v0 == pytest.approx(start, rel=1e-15)
    assert tree.links[7].v0 == pytest.approx(start, rel=1e-15)  # the secondary at the start speed
    q, q_t = [0.0] * tree.size, [0.0] * tree.size
    q_t[6], q_t[index["governor_speed"]] = 900.0 * RPM, 880.0 * RPM
    tau = 2 * math.pi / start
    force = tree.generalised_forces(PYMATH, 0.0, q, q_t)[index["governor_speed"]]
    assert force == pytest.approx(20.0 * RPM / tau, rel=1e-12)
    with pytest.raises(ModelError) as info:  # the run must start at the driveline's initial speed
        _built(rotor, RunUp(900.0, 1000.0, 8.0))
    assert info.value.field == "run_up.start_rpm"


def test_linear_model_shares_the_engine_torque_over_the_cranks():
    chain = _rotor().linear_model()
    np.testing.assert_allclose(chain.excitation, [0, 0, 0.25, 0.25, 0.25, 0.25, 0, 0], rtol=0, atol=0)
    free = _rotor({**FREE, "rotor.ring_gear": 2}).linear_model()
    np.testing.assert_allclose(free.excitation, [0, 1, 0, 0, 0, 0, 0, 0], rtol=0, atol=0)  # on the ring gear
    assert _rotor().linear_channels() == ("I1", "I2", "I3", "I4", "I5", "I6", "I7", "I8")


def test_replace_keeps_the_checks():
    rotor = _rotor()
    with pytest.raises(ModelError) as info:
        replace(rotor, ground_damping=(0.0,) * 8)
    assert info.value.field == "ground_damping"
