"""Plug-ins from outside the package (docs/extending.md): a toy morphology and a toy rotor type,
each one class in this module and one registry call, no package file touched.

The toy morphology is a point-mass pendulum under a name of its own, with a legend name, a stop
and the words for it; the toy rotor is the rigid rotor under a type name of its own. So the
shipped point mass and rigid rotor are the independent reference: the same run to 1e-9 %Att,
while the names, the limit and its words in the outputs are the toy's declarations. The morphology
goes through ``simulate`` + ``attenuation``, ``cpva-mbs design`` (in-process, as a plug-in's own
script runs it) and a ``[sweep]`` study on local worker processes with every start method the
platform offers: forked workers inherit the registry, spawned ones do not and need not (they get
each case's model object, whose class they import from this module by name)."""
from __future__ import annotations

import csv
import json
import math
import multiprocessing as mp
import re
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.components.morphologies import PointMassGroup
from cpva_mbs.components.rotors.rigid import RigidRotor
from cpva_mbs.modelfile.registry import MORPHOLOGIES, ROTORS, register_morphology, register_rotor

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

TOY = "toy_bob"
TOY_ROTOR = "toy_rigid"
BOB_STOP = 0.5  # rad: the toy's declared stop
PIVOT, LENGTH = 0.03621, 0.0155  # m: order sqrt(r'/rho) = 1.528, just above the excited order 1.5
SPEEDS_RPM = (875.0, 1050.0)  # the study's sweep


@dataclass(frozen=True)
class ToyBobGroup(PointMassGroup):
    """A point-mass pendulum under a name of its own, with a stop at BOB_STOP rad."""

    morphology: ClassVar[str] = TOY
    short_name: ClassVar[str | None] = "BOB"
    swing_unit: ClassVar[str] = "rad"
    limit_kind: ClassVar[str] = "slot_end"
    limit_name: ClassVar[str] = "bob stop"

    def swing_limit(self) -> float:
        """BOB_STOP, rad."""
        return BOB_STOP


@dataclass(frozen=True)
class ToyRigidRotor(RigidRotor):
    """The rigid rotor under a type name of its own."""

    type: ClassVar[str] = TOY_ROTOR


@pytest.fixture
def toy():
    """The toy morphology registered (the one registry line), and unregistered afterwards."""
    assert TOY not in MORPHOLOGIES
    register_morphology(ToyBobGroup)
    yield ToyBobGroup
    MORPHOLOGIES.pop(TOY)


@pytest.fixture
def toy_rotor():
    """The toy rotor type registered, and unregistered afterwards."""
    assert TOY_ROTOR not in ROTORS
    register_rotor(ToyRigidRotor)
    yield ToyRigidRotor
    ROTORS.pop(TOY_ROTOR)


def _model_file(folder: Path, stem: str, morphology: str, rotor_type: str = "rigid") -> Path:
    """A model file of two pendula of ``morphology`` on a rotor of ``rotor_type``, 2 s runs."""
    path = folder / f"{stem}.toml"
    path.write_text(textwrap.dedent(f"""
        [meta]
        title = "{stem}"
        [rotor]
        type = "{rotor_type}"
        inertia = 0.06          # kg m^2
        speed_rpm = {SPEEDS_RPM[0]}
        [excitation]
        orders = [1.5]
        amplitudes = [5.0]      # N m
        ramp_time = 0.5         # s
        [[absorbers]]
        morphology = "{morphology}"
        count = 2
        mass = 0.5              # kg each
        pivot_radius = {PIVOT}  # m
        length = {LENGTH}       # m
        [simulation]
        end_time = 2.0          # s
        [analysis]
        steady_from = 1.0       # s
    """))
    return path


def _direct(model):
    """The run of ``model`` and its attenuation against its baseline, the two called directly."""
    run = cm.simulate(model, progress=False)
    return run, cm.attenuation(run, cm.simulate_baseline(model, cache=False, progress=False))


def test_an_unregistered_toy_is_refused_in_the_words_of_the_reader(tmp_path, capsys):
    toy_file = _model_file(tmp_path, TOY, TOY)
    rotor_file = _model_file(tmp_path, "toy_rotor", "point_mass", TOY_ROTOR)
    with pytest.raises(cm.ModelError) as err:
        cm.load_model(toy_file)
    expected = ", ".join(repr(k) for k in sorted(MORPHOLOGIES))
    assert str(err.value) == f"{toy_file}: absorbers[0].morphology: expected one of {expected}, got {TOY!r}"
    with pytest.raises(cm.ModelError) as err:
        cm.load_model(rotor_file)
    assert str(err.value).startswith(f"{rotor_file}: rotor.type: ") and f"got {TOY_ROTOR!r}" in str(err.value)
    from cpva_mbs.cli import main

    assert main(["design", str(toy_file)]) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err == f"cpva-mbs: error: {toy_file}: absorbers[0].morphology: expected one of " \
                                        f"{expected}, got {TOY!r}\n"


def test_the_toy_morphology_runs_as_the_point_mass_and_speaks_its_own_words(toy, tmp_path):
    import matplotlib.pyplot as plt

    from cpva_mbs.plots import plot_swing

    model = cm.load_model(_model_file(tmp_path, TOY, TOY))
    reference = cm.load_model(_model_file(tmp_path, "pm", "point_mass"))
    (group,) = model.absorbers
    assert type(group) is toy and model.group_label(0) == f"{TOY}[0]"
    assert cm.model_from_dict(model.to_dict()) == model
    run, att = _direct(model)
    ref_run, ref_att = _direct(reference)
    assert run.ok and ref_run.ok
    # the same equations: the same run, the same %Att (an over-tuned absorber: it attenuates)
    assert math.isfinite(att.percent) and att.percent > 0.0
    assert att.percent == pytest.approx(ref_att.percent, abs=1e-9)
    np.testing.assert_allclose(run.swing, ref_run.swing, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(run.rotor_acceleration, ref_run.rotor_acceleration, rtol=1e-12, atol=1e-9)
    # under the toy's names, with its stop
    assert run.pendulum_labels == [f"{TOY}[0].0", f"{TOY}[0].1"]
    assert run.meta["swing_limits"] == att.swing_limits == {f"{TOY}[0]": BOB_STOP}
    assert ref_att.swing_limits == {"point_mass[0]": None}
    assert 0.0 < att.max_swing_rad < BOB_STOP
    fig = plot_swing(run)
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    plt.close(fig)
    order = math.sqrt(PIVOT / LENGTH)
    assert f"{toy.short_name} group 0: {toy.limit_name} ±{BOB_STOP:g} {toy.swing_unit}" in labels
    assert any(label.startswith(f"pendulum 1 ({toy.short_name}, order {order:.4g})") for label in labels)


def test_the_design_command_runs_on_the_toy(toy, tmp_path, capsys, monkeypatch):
    from matplotlib.figure import Figure

    from cpva_mbs.cli import main

    toy_file = _model_file(tmp_path, TOY, TOY)
    titles: list[str] = []
    original = Figure.savefig

    def record(fig, path, *args, **kwargs):
        titles.extend(ax.get_title() for ax in fig.axes)
        return original(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", record)
    out = tmp_path / "design"
    assert main(["design", str(toy_file), "--out", str(out)]) == 0
    stdout = capsys.readouterr().out.splitlines()
    order = math.sqrt(PIVOT / LENGTH)  # a point mass: sqrt(r'/rho)
    figure = out / f"{TOY}_mechanism.png"
    assert stdout[0] == TOY
    assert stdout[1].startswith(f"[0] {TOY} ({toy.short_name}) x2: linear order {order:.5f} (point mass {order:.5f}); "
                                f"equivalent r' = {PIVOT * 1e3:.3f} mm, rho = {LENGTH * 1e3:.3f} mm")
    assert stdout[2:] == [f"written: {figure}"]
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the mechanism drawn at the toy's declared stop too
    assert titles == [f"{TOY}\nmechanism, rotor frame: central pose and both swing limits (faded)"]

    assert main(["design", str(toy_file), "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)["absorbers"]
    assert row["morphology"] == TOY and row["count"] == 2
    assert row["linear_order"] == pytest.approx(order, rel=1e-12)


def _registered(name: str) -> bool:
    """Whether this process's registry holds ``name`` (run on a pool worker)."""
    return name in MORPHOLOGIES


@pytest.fixture(params=mp.get_all_start_methods())
def start_method(request):
    """Every start method the platform offers as the default one, restored afterwards."""
    before = mp.get_start_method(allow_none=True)
    mp.set_start_method(request.param, force=True)
    yield request.param
    mp.set_start_method(before, force=True)


def test_a_study_of_the_toy_runs_on_worker_processes_and_reports_it(toy, start_method, tmp_path):
    from cpva_mbs.workflows.studies.pool import LocalPool

    _model_file(tmp_path, TOY, TOY)
    study_file = tmp_path / "study.toml"
    study_file.write_text(textwrap.dedent(f"""
        [study]
        name = "toy_sweep"
        title = "toy pendulum over speed"
        [sweep]
        model = "{TOY}.toml"
        [sweep.fields]
        "rotor.speed_rpm" = [{SPEEDS_RPM[0]}, {SPEEDS_RPM[1]}]
    """))
    study = cm.load_study(study_file)
    assert sorted(c.model().rotor.speed_rpm for c in study.cases) == list(SPEEDS_RPM)
    assert all(type(g) is toy for c in study.cases for g in c.model().absorbers)

    pool = LocalPool(1)  # what a worker of this start method knows of the registration
    try:
        inherited = pool.submit(_registered, TOY).result(timeout=60)
    finally:
        pool.shutdown()
    assert inherited == (start_method == "fork")

    run = cm.run_study(study, tmp_path / "out", workers=2, progress=False)
    assert run.failed == [] and sorted(run.summaries) == sorted(c.name for c in study.cases)
    direct = {c.name: _direct(c.model())[1].percent for c in study.cases}
    for name, percent in direct.items():
        summary = run.summaries[name]
        assert summary["status"] == "complete" and math.isfinite(summary["attenuation_percent"])
        assert summary["attenuation_percent"] == pytest.approx(percent, abs=1e-9)
        assert [d["morphology"] for d in summary["absorber_design"]] == [TOY]

    files = cm.write_report(run)
    lines = files["markdown"].read_text().splitlines()
    (header,) = [line for line in lines if line.startswith("| case |")]
    columns = [c.strip() for c in header.strip("|").split("|")]
    for name, percent in direct.items():
        (row,) = [line for line in lines if line.startswith(f"| {name} |")]
        cells = dict(zip(columns, (c.strip() for c in row.strip("|").split("|"))))
        assert cells["%Att"] == f"{percent:.2f}"
        assert cells["swing limit [deg]"] == f"{math.degrees(BOB_STOP):.2f}"  # the toy's stop
    with files["csv"].open(newline="") as handle:
        table = {r["name"]: r for r in csv.DictReader(handle)}
    assert sorted(table) == sorted(direct)
    for name, percent in direct.items():
        assert float(table[name]["attenuation_percent"]) == pytest.approx(percent, rel=1e-5)
        assert float(table[name]["rotor.speed_rpm"]) in SPEEDS_RPM
    assert re.search(r"^2 cases, 2 complete\.", "\n".join(lines), flags=re.M)


def test_a_toy_rotor_type_runs_as_the_rigid_rotor(toy_rotor, tmp_path):
    model = cm.load_model(_model_file(tmp_path, "toy_rotor", "point_mass", TOY_ROTOR))
    reference = cm.load_model(_model_file(tmp_path, "rigid", "point_mass"))
    assert type(model.rotor) is toy_rotor and model.to_dict()["rotor"]["type"] == TOY_ROTOR
    assert cm.model_from_dict(model.to_dict()) == model
    assert type(model.with_locked_absorbers().rotor) is toy_rotor  # the locked baseline keeps the type
    run, att = _direct(model)
    ref_run, ref_att = _direct(reference)
    assert run.ok and math.isfinite(att.percent) and att.percent > 0.0
    assert att.percent == pytest.approx(ref_att.percent, abs=1e-9)
    np.testing.assert_allclose(run.rotor_speed, ref_run.rotor_speed, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(run.swing, ref_run.swing, rtol=0.0, atol=1e-12)
    assert run.meta["model"]["rotor"]["type"] == TOY_ROTOR
