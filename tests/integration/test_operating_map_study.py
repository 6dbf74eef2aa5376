"""Operating maps (``[map]`` studies): the grid is the model files run at each speed and load,
every grid value equals a single run of the same point, and a point whose swing reaches the
absorber's end is reported saturated."""
from __future__ import annotations

import csv
import textwrap
from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError, SimulationError
from cpva_mbs.modelfile.paths import replace_paths
from cpva_mbs.workflows.pipeline import evaluate_case
from cpva_mbs.workflows.studies import load_study, run_study, write_report
from cpva_mbs.workflows.studies.spec import MAP_LOAD_FIELD, MAP_SPEED_FIELD

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

ROOT = Path(__file__).resolve().parents[2] / "models"
PAPER = ROOT / "cirelli_morphologies"
SHORT = {"simulation.end_time": 3.0, "analysis.steady_from": 1.5, "excitation.ramp_time": 0.5}


def _map_file(tmp_path, speeds, loads, designs=(("pm_order1", "PM"), ("cs_conv_order1", "CONV-CS")),
              amplitude=22.792, extra="") -> Path:
    cases = "".join(f'\n[[cases]]\nmodel = "{PAPER / f}.toml"\nname = "{f}"\nlabel = "{label}"\n' for f, label in designs)
    text = textwrap.dedent(f"""
        [study]
        name = "small_map"
        [study.overrides]
        "excitation.amplitudes" = [{amplitude}]
        "simulation.end_time" = 3.0
        "analysis.steady_from" = 1.5
        "excitation.ramp_time" = 0.5
        [map]
        speed_rpm = {list(speeds)}
        load = {list(loads)}
    """) + textwrap.dedent(extra) + cases
    path = tmp_path / "map.toml"
    path.write_text(text)
    return path


def test_the_shipped_map_is_five_designs_on_twelve_speeds_and_four_loads():
    study = load_study(ROOT / "operating_range" / "study_map_order1.toml")
    grid = study.operating_map
    assert len(grid.speed_rpm) == 12 and grid.load == (0.25, 0.5, 0.75, 1.0) and len(study.cases) == 240
    assert {c.group for c in study.cases} == {"PM", "CONV-T", "DIV-T", "CONV-CS", "DIV-CS"}
    for case in study.cases:
        model = case.spec
        assert model.rotor.speed_rpm == case.values[MAP_SPEED_FIELD]
        assert model.excitation.load == case.values[MAP_LOAD_FIELD]
        # the full-load amplitude scaled by the load (docs/model-files.md [excitation])
        assert model.excitation.amplitudes_at(model.rotor.speed_rpm)[0] == pytest.approx(22.792 * model.excitation.load,
                                                                                         rel=1e-12)
        # at_limit = "stop": roller slots run the rolling model only, so a slot end stops the run
        for group in model.absorbers:
            if group.morphology == "roller_slot":
                assert group.contact_model == "rolling"
    # the paper's operating point is on the grid: 25 % load at 875 rpm is the paper's torque
    paper = cm.load_model(PAPER / "pm_order1.toml").excitation.amplitudes[0]
    lowest = min(study.cases, key=lambda c: c.values[MAP_LOAD_FIELD]).spec
    assert lowest.excitation.amplitudes_at(875.0)[0] == pytest.approx(paper, rel=1e-4)


def test_map_input_errors_name_the_field(tmp_path):
    with pytest.raises(ModelError, match=r"map\.speed_rpm.*distinct"):
        load_study(_map_file(tmp_path, [700.0, 700.0], [1.0]))
    path = _map_file(tmp_path, [700.0], [1.0], extra='[sweep]\nmodel = "x.toml"\n')
    with pytest.raises(ModelError, match="not both"):
        load_study(path)
    with pytest.raises(ModelError, match=r"map\.load"):
        load_study(_map_file(tmp_path, [700.0], [-0.5]))
    run_up = ROOT / "operating_range" / "pm_order1_run_up.toml"
    path = tmp_path / "ru.toml"
    path.write_text(f'[study]\nname = "x"\n[map]\nspeed_rpm = [700.0]\nload = [1.0]\n[[cases]]\nmodel = "{run_up}"\n')
    with pytest.raises(ModelError, match=r"run_up"):
        load_study(path)


def _single_point(model_file: str, speed: float, load: float, amplitude: float = 22.792):
    """The grid point built without the study code: the model file with the same fields set
    (a roller slot on the rolling model only, as at_limit = "stop" asks)."""
    model = cm.load_model(PAPER / f"{model_file}.toml")
    changes = {**SHORT, "excitation.amplitudes": [amplitude], "rotor.speed_rpm": speed, "excitation.load": load}
    changes.update({f"absorbers.{i}.contact_model": "rolling" for i, g in enumerate(model.absorbers)
                    if g.morphology == "roller_slot"})
    return replace_paths(model, changes)


def test_grid_values_equal_single_runs_and_the_csv_holds_them(tmp_path):
    run = run_study(load_study(_map_file(tmp_path, [900.0, 2000.0], [0.25, 0.5])), tmp_path / "out", workers=2,
                    progress=False)
    assert run.failed == []
    # 2 designs x 4 points, and their baselines: shared where two designs ask for the same one
    baselines = {s["baseline_key"] for s in run.summaries.values()}
    assert 4 <= len(baselines) <= 8 and run.simulated == 8 + len(baselines)
    write_report(run, figures=False)
    rows = {(r["group"], float(r["speed_rpm"]), float(r["load"])): r
            for r in csv.DictReader(open(tmp_path / "out" / "map.csv", encoding="utf-8"))}
    assert len(rows) == 8
    for design, label in (("pm_order1", "PM"), ("cs_conv_order1", "CONV-CS")):
        for speed in (900.0, 2000.0):
            for load in (0.25, 0.5):
                model = _single_point(design, speed, load)
                result = cm.simulate(model, progress=False, full_history=False)
                baseline = cm.simulate(model.baseline(), progress=False, full_history=False)
                att = evaluate_case(model, result, baseline).attenuation
                row = rows[(label, speed, load)]
                # the same equations on the same step: equal to round-off of the CSV's digits
                assert float(row["percent"]) == pytest.approx(att.percent, abs=1e-6), (label, speed, load)
                assert float(row["order_1_percent"]) == pytest.approx(att.orders[0].percent, abs=1e-6)
                assert float(row["max_swing_rad"]) == pytest.approx(att.max_swing_rad, rel=1e-6)
                assert row["status"] == "complete"


def test_a_point_that_reaches_the_slot_end_is_saturated(tmp_path):
    """CONV-CS at 700 rpm, built to reach the slot end: the steady swing grows in proportion to
    the torque (linear absorber), so the swing measured at 1/4 load (the paper's torque) times 4
    predicts the full-load swing; at 700 rpm that is beyond the 0.3 rad slot end, at 3000 rpm
    (swing / (3000/700)^2) far inside it."""
    run = run_study(load_study(_map_file(tmp_path, [700.0, 3000.0], [0.25, 1.0], designs=(("cs_conv_order1", "CONV-CS"),))),
                    tmp_path / "out", workers=2, progress=False)
    write_report(run)
    assert (tmp_path / "out" / "figures" / "map_percent.png").stat().st_size > 10_000
    rows = {(float(r["speed_rpm"]), float(r["load"])): r
            for r in csv.DictReader(open(tmp_path / "out" / "map.csv", encoding="utf-8"))}
    limit = cm.load_model(PAPER / "cs_conv_order1.toml").absorbers[0].swing_limit()
    assert limit == pytest.approx(0.3)  # the slot end (roller_slot max_swing default)
    assert 4.0 * float(rows[(700.0, 0.25)]["max_swing_rad"]) > 1.05 * limit  # built to reach it
    assert 4.0 * float(rows[(3000.0, 0.25)]["max_swing_rad"]) < 0.2 * limit
    assert rows[(700.0, 1.0)]["status"] == "saturated"
    for point in ((700.0, 0.25), (3000.0, 0.25), (3000.0, 1.0)):
        assert rows[point]["status"] == "complete" and float(rows[point]["max_swing_rad"]) < limit, point
    # the single run stops where the swing first reaches the slot end: the partial result
    # stays inside it, and its last sample moving at its own rate reaches it within one output
    # step (a first-order extrapolation; its error ~ swing'' dt^2 / 2 < 0.01 rad here)
    with pytest.raises(SimulationError) as stopped:
        cm.simulate(_single_point("cs_conv_order1", 700.0, 1.0), progress=False, full_history=True)
    assert stopped.value.violation["condition"] == "slot_travel"
    partial = stopped.value.partial
    dt = partial.time[-1] - partial.time[-2]
    reach = abs(partial.swing[-1, 0] + partial.swing_rate[-1, 0] * dt)
    assert abs(partial.swing).max() < limit and reach == pytest.approx(limit, abs=0.02), reach
    report = (tmp_path / "out" / "report.md").read_text()
    assert "saturated up to [rpm]" in report and "| CONV-CS | 100 % |" in report


@pytest.mark.requires("distributed")
def test_a_map_on_a_dmf_runs_on_dask_as_on_local_processes(tmp_path):
    """The same pendula on a DMF secondary ([study.replace.rotor], as study_15_cases_dmf.toml
    does), 2 speeds x 1 load: a Dask LocalCluster gives the local processes' numbers."""
    import distributed

    extra = """
        [study.replace.rotor]
        type = "dmf"
        primary_inertia = 0.133
        secondary_inertia = 0.06
        speed_rpm = 875.0
        [study.replace.rotor.arc_spring]
        stiffness = 44.1
        damping = 0.5
    """
    path = _map_file(tmp_path, [1000.0, 2000.0], [0.5], designs=(("pm_order1", "PM"),), extra=extra)
    study = load_study(path)
    assert all(c.spec.rotor.type == "dmf" for c in study.cases)
    local = run_study(study, tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        dask = run_study(load_study(path), tmp_path / "dask", executor="dask", scheduler=cluster.scheduler_address,
                         progress=False)
    assert local.failed == [] and dask.failed == []
    for name, s in local.summaries.items():
        assert dask.summaries[name]["attenuation_percent"] == pytest.approx(s["attenuation_percent"], abs=1e-12)
    write_report(dask, figures=False)
    rows = list(csv.DictReader(open(tmp_path / "dask" / "map.csv", encoding="utf-8")))
    assert [float(r["speed_rpm"]) for r in rows] == [1000.0, 2000.0]
