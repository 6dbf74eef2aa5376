"""Engine-order amplitudes over the operating range: :class:`cpva_mbs.AmplitudeTable` and
``Excitation.load``.

References: the bilinear formula written out in the test (cell corners and weights),
:func:`numpy.interp` for the piecewise-linear speed kernel, the plain product load x amplitude
for an excitation without a table, and the model files as they were before these fields (no
``load``/``table`` key: their content hashes are unchanged)."""
from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.modelfile.paths import replace_path
from cpva_mbs.core.xmath import NUMPY
from tests.helpers.model_edits import assert_edit_refused

ROOT = Path(__file__).resolve().parents[3]
MODELS = ROOT / "models"
DMF_RUN_UP = MODELS / "operating_range" / "four_cylinder_dmf_run_up.toml"

SPEEDS = (1000.0, 1400.0, 2000.0, 3000.0)
LOADS = (0.25, 0.5, 1.0)
# two orders, values of both signs and unequal steps (so a wrong cell or weight shows)
GRID = (
    ((40.0, 100.0, 225.0), (35.0, 98.0, 230.0), (-10.0, 60.0, 208.0), (-120.0, -44.0, 113.0)),
    ((26.0, 54.0, 108.0), (28.0, 59.0, 120.0), (29.0, 62.0, 128.0), (27.0, 62.0, 131.0)),
)


def _table() -> cm.AmplitudeTable:
    return cm.AmplitudeTable(SPEEDS, LOADS, GRID)


def _bilinear(order: int, speed: float, load: float) -> float:
    """The textbook bilinear formula on the cell [s_i, s_i+1] x [l_j, l_j+1] that holds the point."""
    i = max(k for k in range(len(SPEEDS) - 1) if SPEEDS[k] <= speed)
    j = max(k for k in range(len(LOADS) - 1) if LOADS[k] <= load)
    u = (speed - SPEEDS[i]) / (SPEEDS[i + 1] - SPEEDS[i])
    v = (load - LOADS[j]) / (LOADS[j + 1] - LOADS[j])
    f = GRID[order]
    return ((1 - u) * (1 - v) * f[i][j] + u * (1 - v) * f[i + 1][j]
            + (1 - u) * v * f[i][j + 1] + u * v * f[i + 1][j + 1])


# -- the table ------------------------------------------------------------------------------
def test_at_is_bilinear_off_the_nodes_and_exact_at_them():
    table = _table()
    rng = np.random.default_rng(15)
    for speed, load in zip(rng.uniform(1000.0, 3000.0, 40), rng.uniform(0.25, 1.0, 40)):
        got = table.at(speed, load)
        want = [_bilinear(k, speed, load) for k in range(2)]
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12, err_msg=f"{speed} rpm, load {load}")
    for i, speed in enumerate(SPEEDS):
        for j, load in enumerate(LOADS):
            assert table.at(speed, load) == (GRID[0][i][j], GRID[1][i][j]), (speed, load)


def test_speed_kernel_equals_numpy_interp_and_is_constant_beyond_the_ends():
    """Dense sweep from half the first node to 1.3 x the last (rad/s): equal to np.interp of the
    load-interpolated rows (each row interpolated by hand, (1 - v) a + v b) to 1e-12 of the
    largest amplitude (the telescoping sum and np.interp round differently, ~1e-15)."""
    table = _table()
    load = 0.8
    j, v = 1, (0.8 - 0.5) / 0.5
    nodes = np.array(SPEEDS) * math.pi / 30.0
    speed = np.linspace(0.5 * nodes[0], 1.3 * nodes[-1], 20001)
    kernel = table.speed_kernel(NUMPY, speed, load)
    assert len(kernel) == 2
    for k in range(2):
        rows = np.array([(1 - v) * GRID[k][i][j] + v * GRID[k][i][j + 1] for i in range(len(SPEEDS))])
        np.testing.assert_allclose(kernel[k], np.interp(speed, nodes, rows), rtol=0, atol=1e-12 * 230.0)
        below, above = speed < nodes[0], speed > nodes[-1]
        assert below.any() and above.any()
        assert np.ptp(kernel[k][below]) == 0.0 and kernel[k][below][0] == pytest.approx(rows[0], abs=1e-12)
        assert np.ptp(kernel[k][above]) == 0.0 and kernel[k][above][0] == pytest.approx(rows[-1], abs=1e-12)


def test_speed_kernel_needs_only_minimum_and_maximum():
    """The kernel runs inside Exudyn: a namespace with nothing but minimum, maximum and real
    (no where, no comparisons on expressions) is enough."""
    bare = SimpleNamespace(minimum=np.minimum, maximum=np.maximum, real=float)
    speed = 1700.0 * math.pi / 30.0
    got = _table().speed_kernel(bare, speed, 0.5)
    assert got == pytest.approx([_bilinear(0, 1700.0, 0.5), _bilinear(1, 1700.0, 0.5)], rel=1e-12)


def test_single_load_table_and_queries_outside_the_axes():
    table = cm.AmplitudeTable((1000.0, 2000.0), (1.0,), (((10.0,), (30.0,)),))
    assert table.at(1500.0, 1.0) == (20.0,)
    with pytest.raises(ValueError, match=r"load 0.5 is outside .* 1 \(the table's only load\)"):
        table.at(1500.0, 0.5)
    with pytest.raises(ValueError, match=r"speed 3000 rpm is outside .* \[1000, 2000\] rpm"):
        table.at(3000.0, 1.0)
    with pytest.raises(ValueError, match=r"\[0.25, 1\]"):
        _table().speed_kernel(NUMPY, 150.0, 1.2)
    # an rpm converted to rad/s and back is taken at the node, not refused
    assert _table().at(1000.0 * (1 - 1e-13), 1.0) == _table().at(1000.0, 1.0)


BAD_TABLES = [
    # (speed_rpm, load, amplitudes, field, words)
    (SPEEDS, LOADS, GRID[:1] + (GRID[1][:3],), "amplitudes[1]", "4 rows"),
    (SPEEDS, LOADS, (GRID[0], GRID[1][:2] + ((29.0, 62.0),) + GRID[1][3:]), "amplitudes[1][2]", "3 value(s)"),
    (SPEEDS, LOADS, ((("x", 1.0, 2.0),) + GRID[0][1:], GRID[1]), "amplitudes[0][0]", "number"),
    (SPEEDS, LOADS, (), "amplitudes", "non-empty"),
    ((1000.0, 1400.0, 1400.0, 3000.0), LOADS, GRID, "speed_rpm", "strictly increasing"),
    ((1000.0,), LOADS, GRID, "speed_rpm", "at least 2"),
    (SPEEDS, (0.5, 0.25, 1.0), GRID, "load", "strictly increasing"),
    (SPEEDS, (0.0, 0.5, 1.0), GRID, "load", "> 0"),
    ((-1000.0, 1400.0, 2000.0, 3000.0), LOADS, GRID, "speed_rpm", "> 0"),
]


@pytest.mark.parametrize("speeds, loads, grid, field, words", BAD_TABLES)
def test_bad_tables_name_their_field(speeds, loads, grid, field, words):
    with pytest.raises(ModelError) as info:
        cm.AmplitudeTable(speeds, loads, grid)
    assert info.value.field == field, str(info.value)
    assert words in str(info.value), str(info.value)


# -- the excitation -------------------------------------------------------------------------
def test_load_scales_the_amplitudes_without_a_table():
    """T_i = load x amplitudes_i at every speed; the kernel is the same sum with halved terms."""
    full = cm.Excitation(orders=(2.0, 4.0), amplitudes=(80.0, -30.0), phases=(0.0, 0.4), ramp_time=0.0,
                         reference="angle")
    half = replace(full, load=0.5)
    assert half.amplitudes_at(1000.0) == half.amplitudes_at(5000.0) == (40.0, -15.0)
    assert full.amplitudes_at(1234.0) == (80.0, -30.0)
    angle = np.linspace(0.0, 4 * math.pi, 101)
    want = 40.0 * np.sin(2 * angle) - 15.0 * np.sin(4 * angle + 0.4)
    np.testing.assert_allclose(half.torque(NUMPY, 1.0, 100.0, angle), want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(half.torque(NUMPY, 1.0, 100.0, angle), 0.5 * full.torque(NUMPY, 1.0, 100.0, angle),
                               rtol=0, atol=1e-12)


def test_torque_follows_the_table_at_the_nominal_speed_or_at_speed_now():
    exc = cm.Excitation(orders=(2.0, 4.0), phases=(0.0, 0.3), ramp_time=0.0, reference="angle", load=0.7,
                        table=_table())
    angle = np.linspace(0.0, 2 * math.pi, 37)
    nominal = 1300.0 * math.pi / 30
    a2, a4 = _bilinear(0, 1300.0, 0.7), _bilinear(1, 1300.0, 0.7)
    assert exc.amplitudes_at(1300.0) == pytest.approx((a2, a4), rel=1e-12)
    np.testing.assert_allclose(exc.torque(NUMPY, 2.0, nominal, angle),
                               a2 * np.sin(2 * angle) + a4 * np.sin(4 * angle + 0.3), rtol=0, atol=1e-10)
    now = 2600.0 * math.pi / 30  # a run-up's reference speed: the amplitudes follow it, not the nominal
    b2, b4 = _bilinear(0, 2600.0, 0.7), _bilinear(1, 2600.0, 0.7)
    np.testing.assert_allclose(exc.torque(NUMPY, 2.0, nominal, angle, speed_now=now),
                               b2 * np.sin(2 * angle) + b4 * np.sin(4 * angle + 0.3), rtol=0, atol=1e-10)


def _model(**excitation) -> cm.Model:
    exc = cm.Excitation(**{"orders": (2.0, 4.0), "ramp_time": 1.0, "reference": "angle", "table": _table(),
                           **excitation})
    return cm.Model(cm.RigidRotor(inertia=0.2, speed_rpm=1500.0), exc)


def test_excitation_and_model_errors_name_their_field():
    with pytest.raises(ModelError) as info:
        cm.Excitation(orders=(2.0, 4.0), amplitudes=(1.0, 2.0), table=_table())
    assert info.value.field == "amplitudes" and "not both" in str(info.value)
    with pytest.raises(ModelError) as info:
        cm.Excitation(orders=(2.0,), table=_table())
    assert info.value.field == "table.amplitudes" and "1 orders" in str(info.value), str(info.value)
    with pytest.raises(ModelError) as info:
        cm.Excitation(orders=(2.0,), amplitudes=(1.0,), load=0.0)
    assert info.value.field == "load"
    cases = [
        (_model(), {"rotor": cm.RigidRotor(inertia=0.2, speed_rpm=900.0)}, "rotor.speed_rpm", "[1000, 3000] rpm"),
        (_model(), {"excitation": replace(_model().excitation, load=0.2)}, "excitation.load", "[0.25, 1]"),
    ]
    run_up = cm.RunUp(start_rpm=1500.0, end_rpm=3500.0, duration=5.0, hold=1.0)
    cases.append((_model(), {"run_up": run_up, "simulation": cm.SimulationSpec(end_time=6.0)}, "run_up.end_rpm",
                  "got 3500"))
    for model, change, field, words in cases:
        with pytest.raises(ModelError) as info:
            replace(model, **change).validate()
        assert info.value.field == field, str(info.value)
        assert words in str(info.value), str(info.value)
    # inside: valid
    replace(_model(), run_up=replace(run_up, end_rpm=3000.0), simulation=cm.SimulationSpec(end_time=6.0)).validate()


def test_round_trip_and_replace_path(tmp_path):
    model = _model(load=0.6, phases=(0.0, 0.2))
    data = model.to_dict()
    assert "amplitudes" not in data["excitation"] and data["excitation"]["load"] == 0.6
    assert data["excitation"]["table"] == {"speed_rpm": list(SPEEDS), "load": list(LOADS),
                                           "amplitudes": [[list(r) for r in o] for o in GRID]}
    assert cm.model_from_dict(data) == model
    assert cm.load_model(cm.save_model(model, tmp_path / "m.toml")) == model
    half = replace_path(model, "excitation.load", 0.5)
    assert half.excitation.load == 0.5 and half.excitation.table == model.excitation.table
    assert half.content_hash() != model.content_hash()
    plain = cm.Model(model.rotor, cm.Excitation(orders=(2.0,), amplitudes=(50.0,)))
    assert replace_path(plain, "excitation.load", 0.5).excitation.amplitudes_at(1500.0) == (25.0,)
    with pytest.raises(ModelError) as info:
        replace_path(model, "excitation.load", 1.5)
    assert info.value.field == "excitation.load"


# -- model files ----------------------------------------------------------------------------
def _shipped_models() -> list[Path]:
    out = []
    for path in sorted(MODELS.rglob("*.toml")):
        data = tomllib.loads(path.read_text())
        if "rotor" in data:  # a model, not a study
            out.append(path)
    return out


def test_shipped_models_without_a_table_write_no_load_or_table():
    """Their dicts, and so their content hashes, are what they were before these fields: no
    ``load`` or ``table`` key unless the file gives a table or a load other than 1. A file
    that spells out the default ``load = 1.0`` has the hash of the same file without it."""
    paths = _shipped_models()
    assert len(paths) >= 27
    for path in paths:
        model = cm.load_model(path)
        excitation = model.to_dict()["excitation"]
        if model.excitation.table is None and model.excitation.load == 1.0:
            assert "load" not in excitation and "table" not in excitation, path
    text = (MODELS / "mall_dmf_cpva" / "seed_dmf_cpva_order2.toml").read_text()
    plain = cm.model_from_dict(tomllib.loads(text))
    spelt = cm.model_from_dict(tomllib.loads(text.replace("[excitation]\n", "[excitation]\nload = 1.0\n")))
    assert spelt == plain and spelt.content_hash() == plain.content_hash()


def test_shipped_dmf_run_up_reads_its_table():
    model = cm.load_model(DMF_RUN_UP)
    exc = model.excitation
    assert exc.orders == (2.0, 4.0) and exc.amplitudes == () and exc.load == 1.0
    table = exc.table
    assert table.speed_rpm[0] == model.run_up.start_rpm and table.speed_rpm[-1] == model.run_up.end_rpm
    # the file's numbers follow its stated model: T_2 = 1.65 L T_full(n) - 2 m_osc r^2 Omega^2 (0.1 N m rounding)
    for i, n in enumerate(table.speed_rpm):
        full = 190.0 - 40.0 * ((3000.0 - n) / 2000.0) ** 2
        for j, load in enumerate(table.load):
            want = 1.65 * load * full - 2 * 0.55 * 0.043**2 * (n * math.pi / 30) ** 2
            assert table.amplitudes[0][i][j] == pytest.approx(want, abs=0.051), (n, load)


BAD_FILE = [
    # (replace this, with that, field named, words in the message)
    ("    [3.6, 75.6, 147.5, 219.4],", "    [3.6, 75.6, 147.5],", "excitation.table.amplitudes[0][3]", "4 value(s)"),
    ("    [27.3, 61.7, 96.3, 131.0],       # 3000 rpm\n", "", "excitation.table.amplitudes[1]", "9 rows"),
    ("load = [0.25, 0.5, 0.75, 1.0]", "load = [0.25, 0.75, 0.5, 1.0]", "excitation.table.load", "increasing"),
    ("2750.0, 3000.0]", "2750.0, 2750.0]", "excitation.table.speed_rpm", "increasing"),
    ("orders = [2.0, 4.0]\nphases = [0.0, -0.5934]", "orders = [2.0]\nphases = [0.0]", "excitation.table.amplitudes",
     "1 orders"),
    ("orders = [2.0, 4.0]", "orders = [2.0, 4.0]\namplitudes = [1.0, 2.0]", "excitation.amplitudes", "not both"),
    ("load = 1.0 ", "load = 0.1 ", "excitation.load", "[0.25, 1]"),
    ("end_rpm = 3000.0", "end_rpm = 3200.0", "run_up.end_rpm", "[1000, 3000] rpm"),
    ("speed_rpm = [1000.0,", "speed_rmp = [1000.0,", "excitation.table.speed_rmp", "did you mean 'speed_rpm'"),
]


@pytest.mark.parametrize("old, new, field, words", BAD_FILE)
def test_model_file_errors_name_the_file_and_field(tmp_path, old, new, field, words):
    error = assert_edit_refused(DMF_RUN_UP, tmp_path, old, new, field, words)
    assert str(tmp_path / "bad.toml") in str(error), str(error)
