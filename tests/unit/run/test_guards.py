"""Bounds checked before a run (cpva_mbs.run.guards) and the messages that name the field:
size estimates against hand counts and real results, limits refused before anything is
built, the Nyquist and steady-window checks, unwritable folders, strict JSON, the typo
message, the whirl flag and the reason a solver stopped."""
from __future__ import annotations

import dataclasses
import json
import math
import pickle
import textwrap
import time

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.run import guards
from cpva_mbs.analysis.attenuation import SWING_LIMIT_RAD, attenuation
from cpva_mbs.analysis.spectrum import steady_window
from cpva_mbs.core.errors import LimitError, ModelError, SimulationInterrupted
from cpva_mbs.model import AnalysisSpec, Excitation, Model, SimulationSpec
from cpva_mbs.model.reader import Section
from cpva_mbs.components.morphologies import PointMassGroup
from cpva_mbs.components.rotors import RigidRotor

MODELS = "models/cirelli_morphologies"


def pm_model(count=2, *, end_time=2.0, step=None, order=1.0, amplitude=5.698, ramp=0.5, steady_from=1.0,
             speed_rpm=875.0, output_step=None):
    """The paper's order-1 PM rotor (J = 0.06 kg m^2, r' = 36.21 mm) with ``count`` pendula."""
    return Model(
        rotor=RigidRotor(0.06, speed_rpm),
        excitation=Excitation((1.0,), (amplitude,), (), ramp),
        absorbers=(PointMassGroup(count, 1.435, 0.03621, 0.03621 / order**2),),
        simulation=SimulationSpec(end_time=end_time, step=step, output_step=output_step),
        analysis=AnalysisSpec(steady_from=steady_from),
    )


@pytest.fixture(autouse=True)
def _limits_on(monkeypatch):
    monkeypatch.delenv(guards.NO_LIMITS_ENV, raising=False)


# -- size estimate ---------------------------------------------------------------------------
@pytest.mark.exudyn  # simulates with Exudyn
def test_estimate_counts_steps_coordinates_and_bytes_of_a_real_run():
    """Steps = end / step, coordinates = rotor + one per point mass, and the result's memory
    equals the bytes of the arrays the run actually returns."""
    model = pm_model(3, end_time=1.0, step=2.5e-3)
    est = guards.estimate_run(model)
    assert est.steps == 400 and est.coordinates == 1 + 3 and est.diagnostics == 0
    run = cm.simulate(model, progress=False)
    actual = sum(a.nbytes for a in (run.time, run.q, run.q_t, run.q_tt)) + sum(v.nbytes for v in run.extra.values())
    assert est.output_samples == len(run.time)
    assert est.result_bytes == actual
    # 2 pi / (Omega * 1) / h steps per period of order 1 at 875 rpm
    assert est.steps_per_period == pytest.approx(2 * math.pi / (875 * math.pi / 30) / 2.5e-3)


def test_coordinates_of_large_groups_are_counted_without_building_them(monkeypatch):
    """Beyond MAX_COORDINATES pendula the count comes from one-pendulum trees: every point
    mass is a coordinate; a trapezoidal group is one representative unless simulate_each; a
    penalty roller slot adds the same per pendulum as the model built whole."""
    t0 = time.perf_counter()
    assert guards.coordinate_count(pm_model(10**9))[0] == 10**9 + 1
    assert time.perf_counter() - t0 < 5.0  # nothing of size 1e9 was built
    t_model = cm.load_model(f"{MODELS}/t_conv_order1.toml")
    (t,) = t_model.absorbers
    big = dataclasses.replace(t, count=5000)
    assert guards.coordinate_count(dataclasses.replace(t_model, absorbers=(big,)))[0] == 2
    each = dataclasses.replace(big, simulate_each=True)
    assert guards.coordinate_count(dataclasses.replace(t_model, absorbers=(each,)))[0] == 5001
    assert guards.coordinate_count(dataclasses.replace(t_model, absorbers=(big,)), every_pendulum=True)[0] == 5001
    # the per-pendulum route against the whole build (forced by a tiny threshold)
    cs = cm.load_model(f"{MODELS}/cs_conv_order1.toml")
    group = dataclasses.replace(cs.absorbers[0].with_contact_model("penalty"), count=3, simulate_each=True)
    small = dataclasses.replace(cs, absorbers=(group,))
    tree = build_tree(small)
    monkeypatch.setattr(guards, "MAX_COORDINATES", 1)
    assert guards.coordinate_count(small) == (tree.size, len(tree.diagnostics))


def test_shipped_models_are_within_the_limits(models_dir):
    for path in sorted(models_dir.rglob("*.toml")):
        if path.name.startswith("study"):
            continue
        model = cm.load_model(path)
        if model.rotor.type == "driveline":
            from cpva_mbs.workflows.startup import STARTUP_SOLVER, startup_step

            guards.check_run(model, step=startup_step(model, STARTUP_SOLVER), solver=STARTUP_SOLVER)
        else:
            guards.check_run(model)
            guards.check_nyquist(model)
            assert guards.check_window(model) is False, path


@pytest.mark.parametrize("change, field, words", [
    (lambda m: dataclasses.replace(m, absorbers=(dataclasses.replace(m.absorbers[0], count=10**9),)),
     "absorbers[0].count", "1e+09 pendula"),
    (lambda m: dataclasses.replace(m, absorbers=(dataclasses.replace(m.absorbers[0], length=0.03621 / 1e12),)),
     None, "swing order 1e+06"),
    (lambda m: dataclasses.replace(m, rotor=RigidRotor(0.06, 1e7)), None, "1e+07 rpm"),
    (lambda m: dataclasses.replace(m, simulation=SimulationSpec(40.0, 1e-12)), "simulation.step", "4e+13"),
])
def test_limits_refuse_before_building(change, field, words):
    model = change(pm_model(end_time=40.0))
    t0 = time.perf_counter()
    with pytest.raises(LimitError) as info:
        cm.simulate(model, progress=False)
    assert time.perf_counter() - t0 < 5.0
    message = str(info.value)
    assert words in message and "--no-limits" in message
    if field:
        assert info.value.field == field
    # the estimate that was refused, from hand arithmetic: end time / step or coordinates
    est = guards.estimate_run(model)
    assert est.steps > guards.MAX_STEPS or est.coordinates > guards.MAX_COORDINATES


def test_limits_can_be_lifted(monkeypatch):
    model = pm_model(end_time=1.0, step=0.008)  # 8.6 steps per period of order 1
    with pytest.raises(LimitError, match="steps per period"):
        guards.check_run(model)
    assert guards.check_run(model, limits=False).steps_per_period < guards.MIN_STEPS_PER_PERIOD
    monkeypatch.setenv(guards.NO_LIMITS_ENV, "1")
    assert guards.check_run(model).steps == 125


def test_memory_and_work_limits(monkeypatch):
    model = pm_model(end_time=4.0, step=2.5e-3)  # 1601 samples x (1 + 3 x 3) channels x 8 bytes
    assert guards.estimate_run(model).result_bytes == 8 * 1601 * 10
    monkeypatch.setattr(guards, "MAX_RESULT_BYTES", 8 * 1601 * 10 - 1)
    with pytest.raises(LimitError, match="GB"):
        guards.check_run(model)
    monkeypatch.setattr(guards, "MAX_RESULT_BYTES", 2**40)
    monkeypatch.setattr(guards, "MAX_WORK", 1600 * 3 - 1)
    with pytest.raises(LimitError, match="steps x 3 coordinates"):
        guards.check_run(model)


def test_linear_limits():
    with pytest.raises(LimitError, match="--speeds"):
        guards.check_linear(None, guards.MAX_SPEEDS + 1)
    with pytest.raises(LimitError, match="linearised"):
        guards.check_linear(pm_model(guards.MAX_COORDINATES + 1))
    assert guards.check_linear(pm_model(4), 50) == 5


# -- analysis checks -------------------------------------------------------------------------
def test_nyquist_limit_of_the_band():
    """Band top order 4 at 875 rpm: two samples per period need h < pi / (4 Omega)."""
    omega = 875 * math.pi / 30
    limit = math.pi / (4 * omega)
    guards.check_nyquist(pm_model(step=limit * 0.999))
    with pytest.raises(ModelError, match="Nyquist"):
        guards.check_nyquist(pm_model(step=limit * 1.001))
    with pytest.raises(ModelError, match="simulation.output_step"):  # the stored samples count
        guards.check_nyquist(pm_model(step=1e-3, output_step=limit * 1.5))


def test_window_check_follows_the_analysis_window():
    """The window is trimmed to whole base periods ending at the end time, as the spectrum
    trims it; it is refused when it starts inside the ramp unless allowed."""
    model = pm_model(end_time=4.0, ramp=5.0, steady_from=2.0)
    period = 2 * math.pi / (875 * math.pi / 30)
    t0, t1, count = steady_window(np.array([0.0, 4.0]), 2.0, period)
    assert guards.window_of(model) == pytest.approx((t0, t1, count))
    with pytest.raises(ModelError, match="inside the excitation ramp") as info:
        guards.check_window(model)
    assert "--allow-ramp-window" in str(info.value) and info.value.field == "analysis.steady_from"
    assert guards.check_window(model, allow_ramp_window=True) is True
    assert guards.check_window(pm_model(end_time=12.0, ramp=5.0, steady_from=5.0)) is False
    assert guards.check_window(pm_model(end_time=12.0, ramp=0.0, steady_from=0.0)) is False
    with pytest.raises(ModelError, match="shorter than one base period"):
        guards.check_window(pm_model(end_time=12.0, ramp=0.0, steady_from=11.99))


# -- output folders --------------------------------------------------------------------------
def test_writable_dir_names_the_path_and_the_problem(tmp_path, monkeypatch):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    with pytest.raises(ModelError, match="is a file, not a folder") as info:
        guards.writable_dir(a_file, "--out")
    assert str(a_file) in str(info.value) and info.value.field == "--out"
    with pytest.raises(ModelError, match=r"a_file is a file"):
        guards.writable_dir(a_file / "sub" / "deeper", "--cache")
    assert guards.writable_dir(tmp_path / "new" / "deep").is_dir()

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(guards.tempfile, "mkstemp", refuse)  # a read-only folder (tests may run as root)
    with pytest.raises(ModelError, match=r"cannot write in the folder .*new \(Permission denied\)"):
        guards.writable_dir(tmp_path / "new", "--out")


# -- strict JSON -----------------------------------------------------------------------------
def test_json_safe_replaces_non_finite_values_and_says_where():
    reasons: dict = {}
    clean = guards.json_safe({"a": 1.0, "b": [float("nan"), 2], "c": {"d": np.float64("inf")}, "e": np.arange(2)},
                             reasons)
    assert clean == {"a": 1.0, "b": [None, 2], "c": {"d": None}, "e": [0, 1]}
    assert set(reasons) == {"b[0]", "c.d"}
    json.dumps(clean, allow_nan=False)


@pytest.mark.exudyn  # simulates with Exudyn
def test_zero_excitation_gives_null_and_a_reason():
    model = pm_model(end_time=2.0, amplitude=0.0)
    att = attenuation(cm.simulate(model, progress=False), cm.simulate_baseline(model, cache=False, progress=False))
    assert math.isnan(att.percent) and att.percent_reason
    data = att.to_dict()
    text = json.dumps(data, allow_nan=False)  # strict: raises on NaN
    assert data["attenuation_percent"] is None and "divides by zero" in data["attenuation_percent_reason"]
    assert data["order_amplitudes"]["1"]["attenuation_percent"] is None and "reason" in data["order_amplitudes"]["1"]
    assert "NaN" not in text and "undefined" in att.table()


# -- messages --------------------------------------------------------------------------------
def test_misspelt_required_key_is_reported_as_unknown():
    sec = Section({"lenght": 0.03, "mass": 1.0}, "absorbers[0]", "m.toml")
    assert sec.number("mass") == 1.0
    with pytest.raises(ModelError) as info:
        if not (sec.has("length") or sec.has("tuning_order")):
            raise sec.error("length", "give exactly one of 'length' (m) or 'tuning_order'")
    assert str(info.value).startswith("m.toml: absorbers[0].lenght: unknown field; did you mean 'length'?")
    sec = Section({"tuning_ordr": 2.0}, "absorbers[0]", "m.toml")
    with pytest.raises(ModelError, match=r"absorbers\[0\]\.tuning_ordr: unknown field; did you mean 'tuning_order'"):
        raise sec.error("length", "give exactly one of 'length' (m) or 'tuning_order'")
    # a plain missing field, and a key already read is never blamed
    sec = Section({"stop_stiffness": 1.0}, "rotor.arc_spring", "m.toml")
    sec.number("stop_stiffness")
    with pytest.raises(ModelError, match=r"rotor\.arc_spring\.stiffness: missing required field$"):
        sec.number("stiffness")


def test_misspelt_key_in_a_model_file(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text(textwrap.dedent("""
        [rotor]
        inertia = 0.06
        speed_rpm = 875.0
        [[absorbers]]
        morphology = "point_mass"
        count = 2
        mass = 1.435
        pivot_radius = 0.03621
        lenght = 0.03621
    """))
    with pytest.raises(ModelError, match=r"absorbers\[0\]\.lenght: unknown field; did you mean 'length'\?"):
        cm.load_model(path)


class _FakeRun:
    def __init__(self, swing):
        self.time = np.linspace(0.0, 1.0, len(swing))
        self.pendulum_labels = ["point_mass[0].0"]
        self.swing = np.asarray(swing, float)[:, None]


@pytest.mark.parametrize("peak, turns, words", [(0.3, 0, None), (2.0, 0, "beyond"), (3.5, 1, "turned over"),
                                                 (166.0, 26, "whirls")])
def test_swing_check(peak, turns, words):
    """Turns over the pivot = how many of pi, 3 pi, 5 pi ... the largest |swing| passed."""
    from cpva_mbs.analysis.attenuation import _swing_check

    swing = peak * np.sin(np.linspace(0.0, math.pi, 101))
    got_turns, warning = _swing_check(_FakeRun(swing), _FakeRun(swing).swing)
    assert got_turns == turns == sum(1 for k in range(1, 100) if peak > (2 * k - 1) * math.pi)
    assert (warning is None) == (words is None) and (words is None or words in warning)
    if warning:
        assert "point_mass[0].0" in warning
    assert (peak > SWING_LIMIT_RAD) == (warning is not None)


@pytest.mark.exudyn  # simulates with Exudyn
def test_solver_stop_by_a_check_says_why():
    """A check that stops the solver between two stored samples: the check's own message is kept,
    not only 'the solver stopped early'."""
    from cpva_mbs.run.exudyn import solve

    tree = build_tree(pm_model())
    tree.checks.append(("swing beyond 0.02 rad at t = {time:.4g} s", lambda xm, t, q, q_t: q[1] * q[1] - 0.02**2))
    raw = solve(tree, end_time=2.0, step=2.5e-3, output_step=0.05)
    assert not raw.ok and raw.message.startswith("swing beyond 0.02 rad at t = ")
    assert "stopped early" not in raw.message


def test_interrupt_error_pickles_without_its_partial_result():
    exc = SimulationInterrupted("x: interrupted", partial=object(), time=1.5, path="p.npz")
    back = pickle.loads(pickle.dumps(exc))
    assert isinstance(back, KeyboardInterrupt) and str(back) == "x: interrupted"
    assert (back.time, back.path, back.partial) == (1.5, "p.npz", None)


def test_sweep_values_that_agree_to_six_digits_get_distinct_names(tmp_path, models_dir):
    from cpva_mbs.workflows.studies.spec import load_study

    study = tmp_path / "s.toml"
    study.write_text(textwrap.dedent(f"""
        [study]
        name = "six"
        [sweep]
        model = "{models_dir / 'cirelli_morphologies' / 'pm_order1.toml'}"
        [sweep.fields]
        "absorbers.0.mass" = [1.4350001, 1.4350002, 1.435]
    """))
    names = [c.name for c in load_study(study).cases]
    assert names == ["pm_order1__mass_1.4350001", "pm_order1__mass_1.4350002", "pm_order1__mass_1.435"]


def test_study_model_that_is_a_folder(tmp_path):
    from cpva_mbs.workflows.studies.spec import load_study

    (tmp_path / "adir").mkdir()
    study = tmp_path / "s.toml"
    study.write_text('[study]\nname = "d"\n[[cases]]\nmodel = "adir"\n')
    with pytest.raises(ModelError, match="is a folder, not a model file") as info:
        load_study(study)
    assert "not found" not in str(info.value)
    with pytest.raises(ModelError, match="is a folder, not a model file"):
        cm.load_model(tmp_path / "adir")
