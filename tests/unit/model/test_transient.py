"""``[excitation.transient]``: a piecewise-linear torque over time on the excited body
(cpva_mbs.model.transient).

References: :func:`numpy.interp` (the definition: linear between the points, held at the end
values beyond them); the generalised forces of a torque on a rigid rotor or a DMF primary
(the primary's coordinate is its absolute angle, the secondary's the twist, on which a torque
on the primary does no work); the model file reader's words (tests/helpers/model_edits.py)."""
from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model.spec import first_difference
from cpva_mbs.model.transient import TransientTorque
from cpva_mbs.core.xmath import NUMPY, PYMATH
from tests.helpers.model_edits import assert_edit_refused

MODELS = Path(__file__).resolve().parents[3] / "models"
PM = MODELS / "cirelli_morphologies" / "pm_order1.toml"
DMF = MODELS / "mall_dmf_cpva" / "seed_dmf_cpva.toml"
DRIVELINE = MODELS / "zeng_dmf_startup" / "startup_baseline.toml"

TIMES = (0.5, 0.51, 0.8, 0.81)          # s: a tip-in at 0.5 s, a reversal at 0.8 s
TORQUES = (0.0, 60.0, 60.0, -40.0)      # N m
TABLE = ("\n[excitation.transient]\ntimes = [0.5, 0.51, 0.8, 0.81]     # s\n"
         "torques = [0.0, 60.0, 60.0, -40.0] # N m\n")


def _with_transient(path: Path, tmp_path: Path, table: str = TABLE) -> Path:
    """A copy of the shipped ``path`` with an ``[excitation.transient]`` table appended (every
    shipped file used here has an ``[excitation]`` table, which TOML lets a sub-table follow
    from anywhere)."""
    out = tmp_path / f"{path.stem}_transient.toml"
    out.write_text(path.read_text() + table)
    return out


# -- the kernel ------------------------------------------------------------------------------
@pytest.mark.parametrize("times, torques", [
    (TIMES, TORQUES),
    ((0.0, 0.2, 0.2000001, 1.0, 3.0), (-5.0, 12.5, -300.0, -300.0, 7.25)),  # a near-step, a flat stretch
    ((1.5,), (42.0,)),                                                       # one point: a constant
    ((0.0, 2.0), (0.0, 0.0)),                                                # nothing at all
])
def test_the_kernel_is_numpy_interp(times, torques):
    """On a dense grid from before the first time to after the last (and on the breakpoints
    themselves): to 1e-12 N m. The sum of clamped ramps adds each segment's rise as
    slope x span, which differs from the rise by ~1 ulp, so after K segments it is off by
    ~K eps max|T| ~ 1e-13 N m for |T| <= 300 N m; np.interp's own rounding is of that size."""
    transient = TransientTorque(times, torques)
    t = np.concatenate([np.linspace(-1.0, times[-1] + 1.0, 200_001), np.array(times)])
    expected = np.interp(t, times, torques)
    got = transient.torque(NUMPY, t)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    # the plain-Python backend (scalars) gives the same numbers
    for x in (-1.0, times[0], 0.5 * (times[0] + times[-1]), times[-1], times[-1] + 5.0):
        assert transient.torque(PYMATH, x) == pytest.approx(float(np.interp(x, times, torques)), rel=0, abs=1e-12)


def test_held_at_the_end_values_and_flat_segments_add_no_terms():
    transient = TransientTorque(TIMES, TORQUES)
    assert transient.torque(NUMPY, -10.0) == 0.0 and transient.torque(NUMPY, 1e6) == pytest.approx(-40.0, abs=1e-12)
    assert transient.end_time == 0.81

    class Counting:  # counts the clamps: one per segment whose torque changes
        calls = 0

        def __getattr__(self, name):
            return getattr(NUMPY, name)

        def minimum(self, a, b):
            Counting.calls += 1
            return np.minimum(a, b)

    transient.torque(Counting(), 0.3)
    assert Counting.calls == 2, "the flat 60 N m stretch between 0.51 and 0.8 s adds no term"


def test_values_are_held_as_float_tuples():
    transient = TransientTorque([0, 1], np.array([2, 3]))
    assert transient.times == (0.0, 1.0) and transient.torques == (2.0, 3.0)
    assert all(isinstance(v, float) for v in transient.times + transient.torques)
    assert transient.to_dict() == {"times": [0.0, 1.0], "torques": [2.0, 3.0]}


@pytest.mark.parametrize("times, torques, field, words", [
    ((0.5, 0.4), (1.0, 2.0), "times", "expected strictly increasing times (s), got [0.5, 0.4]"),
    ((0.5, 0.5), (1.0, 2.0), "times", "expected strictly increasing times"),
    ((0.1, 0.2), (1.0,), "torques", "expected 2 value(s)"),
    ((0.1,), (1.0, 2.0), "torques", "expected 1 value(s)"),
    ((), (), "times", "expected a non-empty list of numbers"),
    ((0.1, math.nan), (1.0, 2.0), "times", "expected a finite number s at position 1"),
    ((0.1, 0.2), (1.0, math.inf), "torques", "expected a finite number N m at position 1"),
    ((-0.1, 0.2), (1.0, 2.0), "times", "expected a number >= 0 s at position 0"),
    ((0.1, "0.2"), (1.0, 2.0), "times", "expected a number s at position 1"),
    (0.1, (1.0,), "times", "expected a list of numbers"),
])
def test_bad_values_are_refused_naming_the_field(times, torques, field, words):
    with pytest.raises(ModelError) as info:
        TransientTorque(times, torques)
    assert info.value.field == field and words in info.value.reason, (info.value.field, info.value.reason)


def test_an_excitation_takes_only_a_transient_torque():
    with pytest.raises(ModelError) as info:
        cm.Excitation(transient={"times": [0.0], "torques": [1.0]})
    assert info.value.field == "transient" and "expected a TransientTorque" in info.value.reason, info.value


# -- in a model ------------------------------------------------------------------------------
def _rigid(transient: TransientTorque | None, orders=(1.0,)) -> cm.Model:
    excitation = cm.Excitation(orders=orders, amplitudes=(5.0,) * len(orders), ramp_time=2.0, load=0.5,
                               transient=transient)
    return cm.Model(cm.RigidRotor(inertia=0.06, speed_rpm=875.0), excitation)


def test_the_torque_adds_on_the_rigid_rotor_unramped_and_unscaled():
    """The difference of the generalised forces with and without the transient is T_tr(t) on
    the rotor, during the ramp too (t < 2 s) and at load 0.5: neither ramp(t) nor the load
    multiplies it. To 1e-13 N m (the sum of the order torque and T_tr rounds once more)."""
    transient = TransientTorque(TIMES, TORQUES)
    for orders in ((1.0,), ()):
        with_it, without = build_tree(_rigid(transient, orders)), build_tree(_rigid(None, orders))
        for t in (0.0, 0.3, 0.505, 0.6, 0.805, 1.5, 3.0):
            got = (np.array(with_it.generalised_forces(NUMPY, t, [0.2], [91.0]))
                   - np.array(without.generalised_forces(NUMPY, t, [0.2], [91.0])))
            np.testing.assert_allclose(got, [np.interp(t, TIMES, TORQUES)], rtol=0, atol=1e-13,
                                       err_msg=f"t = {t}, orders {orders}")


def test_the_torque_acts_on_a_dmf_primary_only():
    """Coordinates (theta_1, x = theta_2 - theta_1): a torque on the primary does the virtual
    work T dtheta_1, so Q = (T_tr, 0); the absorbers ride on the secondary and feel none."""
    model = cm.load_model(DMF)
    transient = TransientTorque(TIMES, TORQUES)
    with_it = build_tree(replace(model, excitation=replace(model.excitation, transient=transient)))
    without = build_tree(model)
    q, q_t = [0.1] * with_it.size, [95.0] + [0.3] * (with_it.size - 1)
    for t in (0.2, 0.505, 0.7, 2.0):
        got = (np.array(with_it.generalised_forces(NUMPY, t, q, q_t))
               - np.array(without.generalised_forces(NUMPY, t, q, q_t)))
        expected = np.zeros(with_it.size)
        expected[0] = np.interp(t, TIMES, TORQUES)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12, err_msg=f"t = {t}")


def test_a_driveline_refuses_a_transient(tmp_path):
    driveline = cm.load_model(DRIVELINE)
    bad = replace(driveline, excitation=replace(driveline.excitation, transient=TransientTorque(TIMES, TORQUES)))
    for attempt in (bad.validate, lambda: build_tree(bad)):
        with pytest.raises(ModelError) as info:
            attempt()
        assert info.value.field == "excitation.transient" and "own engine" in info.value.reason, info.value
    with pytest.raises(ModelError) as info:
        cm.load_model(_with_transient(DRIVELINE, tmp_path, "\n[excitation]" + TABLE))
    assert info.value.field == "excitation.transient" and str(tmp_path) in str(info.value), str(info.value)
    with pytest.raises(ModelError) as info:
        cm.replace_path(driveline, "excitation.transient", {"times": [0.1], "torques": [5.0]})
    assert info.value.field == "excitation.transient", info.value


@pytest.mark.parametrize("old, new, field, words", [
    ("times = [0.5, 0.51, 0.8, 0.81]", "times = [0.5, 0.8, 0.51, 0.81]", "excitation.transient.times",
     "expected strictly increasing times (s), got [0.5, 0.8, 0.51, 0.81]"),
    ("times = [0.5, 0.51, 0.8, 0.81]", "times = [0.5, 0.51, 0.8]", "excitation.transient.torques",
     "expected 3 value(s)"),
    ("torques = [0.0, 60.0, 60.0, -40.0]", "torques = [0.0, 60.0, nan, -40.0]", "excitation.transient.torques",
     "expected a finite number N m at position 2"),
    ("times = [0.5, 0.51, 0.8, 0.81]", "times = [0.5, inf, 0.8, 0.81]", "excitation.transient.times",
     "expected a finite number s at position 1"),
    ("times = [0.5, 0.51, 0.8, 0.81]", "times = []", "excitation.transient.times", "expected a non-empty list"),
    ("times = [0.5, 0.51, 0.8, 0.81]", "times = 0.5", "excitation.transient.times", "expected a list of numbers"),
    ("times = [0.5, 0.51, 0.8, 0.81]", "timess = [0.5, 0.51, 0.8, 0.81]", "excitation.transient.timess",
     "unknown field; did you mean 'times'"),
    ("torques = [0.0, 60.0, 60.0, -40.0]", "torques = [0.0, 60.0, 60.0, -40.0]\nload = 1.0",
     "excitation.transient.load", "unknown field"),
])
def test_model_file_errors_name_the_file_and_field(tmp_path, old, new, field, words):
    error = assert_edit_refused(_with_transient(PM, tmp_path), tmp_path, old, new, field, words)
    assert str(tmp_path / "bad.toml") in str(error), str(error)


@pytest.mark.parametrize("path", [PM, DMF], ids=lambda p: p.stem)
def test_transient_round_trips_through_dict_and_file(path, tmp_path):
    model = cm.load_model(_with_transient(path, tmp_path))
    assert model.excitation.transient == TransientTorque(TIMES, TORQUES)
    data = model.to_dict()
    assert data["excitation"]["transient"] == {"times": list(TIMES), "torques": list(TORQUES)}
    back = cm.model_from_dict(data)
    assert first_difference(model, back) is None and back == model
    saved = cm.save_model(model, tmp_path / "saved.toml")
    again = cm.load_model(saved)
    written = tomllib.loads(saved.read_text())["excitation"]["transient"]
    assert again == model and written == data["excitation"]["transient"]
    assert "[excitation.transient]" in saved.read_text()
    plain = cm.load_model(path)
    assert "transient" not in plain.to_dict()["excitation"], "a model without one writes none (its hash stays)"
    assert plain.content_hash() != model.content_hash()
    no_transient = replace(model, excitation=replace(model.excitation, transient=None))
    assert no_transient == plain and no_transient.content_hash() == plain.content_hash()
    # the baseline keeps the same excitation, hence the same transient
    assert model.without_absorbers().excitation == model.excitation
    assert model.with_locked_absorbers().excitation == model.excitation


def test_a_transient_alone_needs_no_orders(tmp_path):
    """``[excitation.transient]`` by itself: no engine orders, the default ramp time; written
    back with ``orders = []``, ``amplitudes = []`` (how a model without orders is written)."""
    path = tmp_path / "bare.toml"
    path.write_text('[rotor]\ntype = "rigid"\ninertia = 0.06\nspeed_rpm = 875.0\n' + TABLE)
    model = cm.load_model(path)
    assert model.excitation == cm.Excitation(transient=TransientTorque(TIMES, TORQUES))
    assert model.excitation.orders == () and model.excitation.ramp_time == 5.0
    assert cm.load_model(cm.save_model(model, tmp_path / "saved.toml")) == model
    # orders given without amplitudes is still the reader's error
    path.write_text('[rotor]\ntype = "rigid"\ninertia = 0.06\nspeed_rpm = 875.0\n[excitation]\norders = [1.0]\n'
                    + TABLE)
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert info.value.field == "excitation.amplitudes" and "missing required field" in info.value.reason


def test_replace_path_sets_transient_fields(tmp_path):
    model = cm.load_model(_with_transient(PM, tmp_path))
    varied = cm.replace_path(model, "excitation.transient.torques", [0.0, 30.0, 30.0, -20.0])
    assert varied.excitation.transient == TransientTorque(TIMES, (0.0, 30.0, 30.0, -20.0))
    assert varied.absorbers is model.absorbers
    plain = cm.load_model(PM)
    added = cm.replace_path(plain, "excitation.transient", {"times": [1.0, 1.01], "torques": [0.0, 10.0]})
    assert added.excitation == replace(plain.excitation, transient=TransientTorque((1.0, 1.01), (0.0, 10.0)))
    with pytest.raises(ModelError) as info:
        cm.replace_path(model, "excitation.transient.times", [0.5, 0.4, 0.8, 0.81])
    assert info.value.field == "excitation.transient.times" and "strictly increasing" in info.value.reason


def test_the_default_steady_window_starts_after_the_transient():
    """The transient's last time stands for the ramp's end when later: the default window
    starts at max(t_last + 5 s, end / 2) (short runs: midway between t_last and the end), and
    is the ramp's rule as before when the transient ends inside the ramp."""
    base = _rigid(None).with_end_time(40.0)
    assert base.steady_from() == 20.0  # max(2 + 5, 20)
    late = replace(base, excitation=replace(base.excitation, transient=TransientTorque((10.0, 18.0), (0.0, 5.0))))
    assert late.excitation.settle_time == 18.0 and late.steady_from() == 23.0
    early = replace(late, excitation=replace(late.excitation, transient=TransientTorque(TIMES, TORQUES)))
    assert early.excitation.settle_time == 2.0 and early.steady_from() == base.steady_from()
    short = late.with_end_time(20.0)
    assert short.steady_from() == 19.0  # midway between 18 s and the 20 s end
    assert late.without_absorbers().steady_from() == late.steady_from()
    explicit = replace(late, analysis=cm.AnalysisSpec(steady_from=12.0))
    assert explicit.steady_from() == 12.0
