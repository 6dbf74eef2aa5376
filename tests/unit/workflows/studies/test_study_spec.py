"""Study files: cases, overrides, sweeps and their error messages."""
from __future__ import annotations

import pickle
import textwrap

import pytest

import cpva_mbs.workflows.studies.spec as study_spec
from cpva_mbs.core.errors import ModelError
from cpva_mbs.model import Model
from cpva_mbs.workflows.studies import StudyTable, load_study
from tests.conftest import MODELS

PM = (MODELS / "cirelli_morphologies" / "pm_order1.toml").read_text()  # 1.435 kg, 875 rpm, 40 s


def _write(tmp_path, study: str, model: str = PM):
    (tmp_path / "pm.toml").write_text(model)
    path = tmp_path / "study.toml"
    path.write_text(textwrap.dedent(study))
    return path


def test_cases_overrides_and_paper_values(tmp_path):
    path = _write(tmp_path, """
        [study]
        name = "s"
        overrides = { "simulation.end_time" = 4.0, analysis = { steady_from = 2.0 } }
        [[cases]]
        model = "pm.toml"
        name = "a"
        label = "PM"
        figures = "Fig. 13"
        paper_percent = 96.0
        paper_note = "window differs"
        [[cases]]
        model = "pm.toml"
        name = "b"
        overrides = { "absorbers.0.mass" = 1.0 }
    """)
    study = load_study(path)
    a, b = study.models()
    assert (a.simulation.end_time, a.analysis.steady_from) == (4.0, 2.0)
    assert a.absorbers[0].mass == 1.435 and b.absorbers[0].mass == 1.0
    assert study.cases[0].figures == ("Fig. 13",)
    assert study.cases[0].paper.percent == 96.0 and study.cases[0].paper.note == "window differs"
    # The command line's overrides win over the file's.
    quick = load_study(path, overrides={"simulation.end_time": 3.0})
    assert quick.models()[1].simulation.end_time == 3.0


def test_grid_and_zip_sweeps_enumerate_the_values(tmp_path):
    grid = _write(tmp_path, """
        [study]
        name = "g"
        [sweep]
        model = "pm.toml"
        [sweep.fields]
        "absorbers.0.mass" = [1.0, 1.2, 1.4]
        "rotor.speed_rpm" = [800.0, 900.0]
    """)
    study = load_study(grid)
    assert study.swept_fields == ("absorbers.0.mass", "rotor.speed_rpm")
    pairs = {(m.absorbers[0].mass, m.rotor.speed_rpm) for m in study.models()}
    assert pairs == {(m, s) for m in (1.0, 1.2, 1.4) for s in (800.0, 900.0)}
    assert len({c.name for c in study.cases}) == 6
    zipped = _write(tmp_path, """
        [study]
        name = "z"
        [sweep]
        model = "pm.toml"
        mode = "zip"
        fields = { "absorbers.0.mass" = [1.0, 1.2], "rotor.speed_rpm" = [800.0, 900.0] }
    """)
    assert [(m.absorbers[0].mass, m.rotor.speed_rpm) for m in load_study(zipped).models()] == [(1.0, 800.0), (1.2, 900.0)]


def test_replace_swaps_a_whole_table(tmp_path):
    path = _write(tmp_path, """
        [study]
        name = "d"
        [study.replace.rotor]
        type = "dmf"
        primary_inertia = 0.133
        secondary_inertia = 0.06
        speed_rpm = 875.0
        [study.replace.rotor.arc_spring]
        stiffness = 44.1
        [[cases]]
        model = "pm.toml"
    """)
    model = load_study(path).models()[0]
    assert model.rotor.type == "dmf" and model.rotor.secondary_inertia == 0.06


@pytest.mark.parametrize(
    "body, expected",
    [
        ('[study]\nname = "x"\n', "nothing to run"),
        ('[study]\nname = "x"\n[[cases]]\nmodel = "missing.toml"\n', "cases[0].model: model file"),
        ('[study]\nname = "x"\n[[cases]]\nmodel = "pm.toml"\nlabl = "PM"\n', "cases[0].labl: unknown field; did you mean 'label'?"),
        ('[study]\nname = "x"\n[[cases]]\nmodel = "pm.toml"\n[[cases]]\nmodel = "pm.toml"\n', "duplicate case name 'pm'"),
        ('[study]\nname = "x"\n[[cases]]\nmodel = "pm.toml"\noverrides = { "rotr.inertia" = 1 }\n', "rotr: no such table"),
        ('[study]\nname = "x"\n[[cases]]\nmodel = "pm.toml"\noverrides = { "absorbers.3.mass" = 1 }\n',
         "cases[0].overrides: cannot set 'absorbers.3.mass': absorbers.3: no entry 3"),
        ('[study]\nname = "x"\n[[cases]]\nmodel = "pm.toml"\noverrides = { "rotor.speed_rpm.x" = 1 }\n',
         "cannot set 'rotor.speed_rpm.x': the parent is not a table"),
        ('[study]\nname = "x"\n[sweep]\nmodel = "pm.toml"\n[sweep.fields]\n"rotr.mass" = [1.0]\n',
         "sweep.fields: cannot set 'rotr.mass': rotr: no such table"),
        ('[study]\nname = "x"\n[study.options]\nphases = [0.4, 3.0]\n[[cases]]\nmodel = "pm.toml"\n',
         "study.options.phases: unknown option for analysis 'attenuation'"),
        ('[study]\nname = "x"\nanalysis = "startup"\n[study.options]\nphases = [3.0, 0.4]\n[[cases]]\nmodel = "pm.toml"\n',
         "a_end < c_start"),
        ('[study]\nname = "x"\n[sweep]\nmodel = "pm.toml"\nmode = "zip"\n[sweep.fields]\n"rotor.inertia" = [1.0]\n"rotor.speed_rpm" = [1.0, 2.0]\n',
         "equal length"),
    ],
)
def test_bad_study_files_name_the_file_and_field(tmp_path, body, expected):
    path = _write(tmp_path, body)
    with pytest.raises(ModelError) as err:
        load_study(path)
    assert str(path) in str(err.value) and expected in str(err.value)


def test_invalid_value_in_a_case_is_reported_with_the_model_field(tmp_path):
    path = _write(tmp_path, '[study]\nname = "x"\n[[cases]]\nmodel = "pm.toml"\noverrides = { "absorbers.0.mass" = -1.0 }\n')
    with pytest.raises(ModelError, match=r"pm.toml.*absorbers\[0\]\.mass"):
        load_study(path)


def test_invalid_value_in_a_replaced_table_names_the_model_file_and_field(tmp_path):
    path = _write(tmp_path, '[study]\nname = "x"\n[study.replace.rotor]\ntype = "rigid"\ninertia = -1.0\n'
                            'speed_rpm = 875.0\n[[cases]]\nmodel = "pm.toml"\n')
    with pytest.raises(ModelError, match=r"pm.toml: rotor\.inertia: expected a number > 0"):
        load_study(path)


def test_overrides_apply_together_whatever_their_order(tmp_path):
    """Each override is a validated step; one the model refuses only until a later one is made
    (the window start beyond the current end time) is made after it."""
    path = _write(tmp_path, """
        [study]
        name = "s"
        [[cases]]
        model = "pm.toml"
        name = "longer"
        overrides = { "analysis.steady_from" = 50.0, "simulation.end_time" = 60.0 }
        [[cases]]
        model = "pm.toml"
        name = "shorter"
        overrides = { "simulation.end_time" = 4.0, "analysis.steady_from" = 2.0 }
    """)
    longer, shorter = load_study(path).models()
    assert (longer.simulation.end_time, longer.analysis.steady_from) == (60.0, 50.0)
    assert (shorter.simulation.end_time, shorter.analysis.steady_from) == (4.0, 2.0)
    bad = _write(tmp_path, '[study]\nname = "x"\n[[cases]]\nmodel = "pm.toml"\n'
                           'overrides = { "simulation.end_time" = 10.0 }\n')
    with pytest.raises(ModelError, match=r"pm.toml \(with simulation.end_time=10.0\): analysis.steady_from: "
                                         r"expected a time before simulation.end_time = 10.0 s"):
        load_study(bad)


def test_cases_hold_models_read_once_per_file(tmp_path, monkeypatch):
    """Each model file is parsed once; a case carries its Model (which pickles to an equal
    model with the same content hash), named by its file and overrides."""
    reads = []
    real = study_spec.model_from_dict
    monkeypatch.setattr(study_spec, "model_from_dict", lambda data, **kw: reads.append(kw) or real(data, **kw))
    path = _write(tmp_path, """
        [study]
        name = "s"
        [[cases]]
        model = "pm.toml"
        name = "a"
        [[cases]]
        model = "pm.toml"
        name = "b"
        overrides = { "absorbers.0.mass" = 1.0 }
        [sweep]
        model = "pm.toml"
        fields = { "rotor.speed_rpm" = [800.0, 900.0] }
    """)
    study = load_study(path)
    assert len(reads) == 1 and len(study.cases) == 4
    a, b = study.cases[:2]
    assert isinstance(a.spec, Model) and a.model() is a.spec
    assert a.spec.path == a.source == str(tmp_path / "pm.toml")
    assert b.spec.path == b.source == f"{tmp_path / 'pm.toml'} (with absorbers.0.mass=1.0)"
    back = pickle.loads(pickle.dumps(b.spec))
    assert back == b.spec and back.content_hash(include_analysis=True) == b.spec.content_hash(include_analysis=True)


def test_study_table_csv_has_swept_columns(tmp_path):
    summaries = {
        "a": {"status": "complete", "attenuation_percent": 90.0, "orderwise_percent": {"1": 99.0},
              "values": {"rotor.speed_rpm": 800.0}, "max_swing_rad": 0.1, "case_wall_time_s": 1.5},
        "b": {"status": "failed", "error": "diverged", "values": {"rotor.speed_rpm": 900.0}},
    }
    table = StudyTable.from_summaries(summaries, ("rotor.speed_rpm",))
    text = table.to_csv(tmp_path / "s.csv").read_text().splitlines()
    assert text[0].split(",")[:4] == ["name", "label", "status", "rotor.speed_rpm"]
    assert text[1].startswith("a,a,complete,800.0,90,") and "5.72958" in text[1]  # 0.1 rad in degrees
    assert text[2].endswith("diverged")
