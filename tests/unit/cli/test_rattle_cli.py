"""``cpva-mbs rattle`` (:mod:`cpva_mbs.cli.rattle`): a stored result of the built record with
known impacts (the rattle analysis's tests) through the command, its JSON and figures; the
start-up phases of a run with a starter; a short real run of the shipped lift-off scenario
against the contact-event analysis of the same run; and bad input (exit 2, one line naming
the file or flag, nothing written) and a failed run (exit 3)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.analysis import startup
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import SimulationError
from tests.unit.analysis.test_rattle import IMPACTS, ROLLER, STOP, STUCK, built_result, onset, rpm

from .conftest import MODELS, PM1, one_error_line, parse_error_line, synthetic_result

LIFT_OFF = MODELS / "contact_events" / "lift_off.toml"
"""CS roller pendula at 20 rpm, a torque reversal at 0.05 s throws the rollers off their edges."""
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """The built record as a result file."""
    path = tmp_path_factory.mktemp("rattle") / "built.npz"
    built_result().save(path)
    return path


def test_parser_defaults():
    args = _parser().parse_args(["rattle", "r.npz"])
    assert (args.source, args.json_path, args.plot_path, args.phases, args.end_time, args.step) == \
        ("r.npz", None, None, "auto", None, None)


def test_a_stored_result_reports_its_known_impacts_per_phase(stored, run_cli, tmp_path):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("rattle", stored, "--json", out / "r.json", "--plot", out / "r.png",
                                   "--phases", "start=0:0.5, stop=0.5:1")
    assert code == ExitCode.OK, stderr
    data = json.loads((out / "r.json").read_text())
    assert data["source"] == str(stored)
    assert [p["name"] for p in data["phases"]] == ["start", "stop"]
    for phase, (t0, m, v, e, T) in zip(("start", "stop"), IMPACTS):
        row = data["pendula"][STOP]["phases"][phase]
        assert row["impact_count"] == 1
        assert row["max_impact_velocity_m_s"] == pytest.approx(v)
        assert row["total_impulse_n_s"] == pytest.approx(m * v * (1 + e), rel=2e-4)
        assert row["energy_lost_j"] == pytest.approx(0.5 * m * v ** 2 * (1 - e ** 2), rel=2e-4)
        assert row["speed_band_rpm"] == pytest.approx([rpm(onset(t0))] * 2)
    stuck = data["pendula"][STUCK]["phases"]["start"]
    assert stuck["impact_count"] == 0 and stuck["max_impact_velocity_m_s"] is None  # no impact is no pass
    assert len(data["impacts"]) == data["impact_count"] == 4
    assert (out / "r.png").read_bytes()[:8] == PNG and (out / "r_swing.png").read_bytes()[:8] == PNG
    assert sorted(p.name for p in out.iterdir()) == ["r.json", "r.png", "r_swing.png"]  # no temporary left
    lines = stdout.splitlines()
    assert "phase start: 0-0.5 s" in lines and "phase stop: 0.5-1 s" in lines
    assert lines[-3:] == [f"written {out / 'r.json'}", f"written {out / 'r.png'}", f"written {out / 'r_swing.png'}"]


def test_auto_phases_are_the_start_up_phases_of_a_run_with_a_starter(monkeypatch, run_cli, tmp_path):
    result = built_result()
    result.extra["state:starter_engaged"] = (result.time < 0.1).astype(float)
    path = tmp_path / "start.npz"
    result.save(path)
    seen = []

    def phases(res):
        seen.append(res)
        return [("start", 0.0, 0.3), ("idle", 0.3, 0.7), ("stop", 0.7, 1.0)]

    monkeypatch.setattr(startup, "startup_phases", phases, raising=False)
    code, stdout, stderr = run_cli("rattle", path, "--json", tmp_path / "r.json")
    assert code == ExitCode.OK, stderr
    assert len(seen) == 1
    data = json.loads((tmp_path / "r.json").read_text())
    assert [p["name"] for p in data["phases"]] == ["start", "idle", "stop"]
    counts = [data["pendula"][STOP]["phases"][n]["impact_count"] for n in ("start", "idle", "stop")]
    assert counts == [1, 0, 1]  # onsets at 0.2 and 0.8 s
    # without a starter state, or with --phases all: one phase over the whole record
    code, _, stderr = run_cli("rattle", path, "--phases", "all", "--json", tmp_path / "a.json")
    assert code == ExitCode.OK, stderr
    assert [p["name"] for p in json.loads((tmp_path / "a.json").read_text())["phases"]] == ["all"]
    assert len(seen) == 1


def test_auto_phases_with_the_model_file_s_phases_and_a_key_off(run_cli, tmp_path):
    """:func:`cpva_mbs.analysis.startup.startup_phases` itself: [analysis] phases = [0.1, 0.6] s
    and a key-off at 0.7 s give start 0-0.6, idle 0.6-0.7 and stop 0.7-1 s."""
    import dataclasses

    result = built_result()
    model = cm.load_model(MODELS / "zeng_dmf_startup" / "startup_stop_baseline.toml")
    model = dataclasses.replace(model, rotor=dataclasses.replace(model.rotor, key_off_time=0.7),
                                analysis=dataclasses.replace(model.analysis, phases=(0.1, 0.6)))
    result.meta["model"] = model.to_dict()
    path = tmp_path / "keyoff.npz"
    result.save(path)
    code, _, stderr = run_cli("rattle", path, "--json", tmp_path / "r.json")
    assert code == ExitCode.OK, stderr
    data = json.loads((tmp_path / "r.json").read_text())
    assert [(p["name"], p["start_s"], p["end_s"]) for p in data["phases"]] == \
        [("start", 0.0, 0.6), ("idle", 0.6, 0.7), ("stop", 0.7, pytest.approx(1.0))]
    counts = [data["pendula"][STOP]["phases"][n]["impact_count"] for n in ("start", "idle", "stop")]
    assert counts == [1, 0, 1]


@pytest.mark.exudyn  # simulates with Exudyn
def test_a_short_real_run_matches_the_contact_events_of_the_same_run(run_cli, tmp_path):
    """lift_off.toml to 0.07 s: the rollers are thrown off at 0.05 s and land again and again."""
    code, stdout, stderr = run_cli("rattle", LIFT_OFF, "--end-time", "0.07", "--quiet", "--json", tmp_path / "r.json")
    assert code == ExitCode.OK, stderr
    data = json.loads((tmp_path / "r.json").read_text())
    from cpva_mbs.analysis.contact_events import contact_events

    result = cm.simulate(cm.load_model(LIFT_OFF).with_end_time(0.07), progress=False)
    events = contact_events(result)
    pendulum = "roller_slot[0].0"
    row = data["pendula"][pendulum]["phases"]["all"]
    rollers = [events.rollers[f"{pendulum}.{r}"] for r in "AB"]
    assert row["impact_count"] == sum(r.impact_count for r in rollers) > 0
    assert row["max_impact_velocity_m_s"] == pytest.approx(max(r.max_impact_velocity_m_s for r in rollers))
    total = sum(i.impulse_n_s for r in rollers for i in r.impacts)
    assert row["total_impulse_n_s"] == pytest.approx(total)
    assert all(i["kind"] == "landing" and i["start_s"] >= 0.05 for i in data["impacts"])  # after the reversal
    lo, hi = row["speed_band_rpm"]
    speed = result.rotor_speed * 60 / (2 * math.pi)
    assert speed.min() <= lo <= hi <= speed.max() and abs(lo - 20.0) < 2.0
    assert row["lifted_time_s"] > 0


# -- bad input ----------------------------------------------------------------------------------
@pytest.fixture
def no_run(monkeypatch):
    """``cm.simulate`` that fails the test if called."""
    def simulate(model, **kwargs):
        raise AssertionError("simulated despite bad input")

    monkeypatch.setattr(cm, "simulate", simulate)


@pytest.mark.parametrize("extra, line", [
    (["--phases", "start=0:x"], "cpva-mbs: error: --phases: expected 'auto', 'all' or NAME=START:END[,...] in s "
                                "with START < END, got 'start=0:x'"),
    (["--phases", "a=1:0.5"], "cpva-mbs: error: --phases: expected 'auto', 'all' or NAME=START:END[,...] in s "
                              "with START < END, got 'a=1:0.5'"),
    (["--phases", "a=0:1,a=1:2"], "cpva-mbs: error: --phases: phase 'a' given twice"),
    (["--phases", "0:1"], "cpva-mbs: error: --phases: expected 'auto', 'all' or NAME=START:END[,...] in s "
                          "with START < END, got '0:1'"),
    (["--end-time", "0"], "cpva-mbs: error: --end-time: expected a positive number of seconds, got 0.0"),
    (["--step", "nan"], "cpva-mbs: error: --step: expected a positive number of seconds, got nan"),
])
def test_bad_options_exit_2_in_one_line_before_the_run(no_run, run_cli, tmp_path, extra, line):
    code, stdout, stderr = run_cli("rattle", LIFT_OFF, "--json", tmp_path / "out" / "r.json", *extra)
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == line
    assert not (tmp_path / "out").exists()


def test_a_figure_format_matplotlib_cannot_write_exits_2(no_run, run_cli, tmp_path):
    code, stdout, stderr = run_cli("rattle", LIFT_OFF, "--plot", tmp_path / "r.foo")
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr).startswith(f"cpva-mbs: error: --plot: {tmp_path / 'r.foo'}: expected a figure "
                                             "file ending in one of ")


def test_missing_foreign_and_damaged_inputs_exit_2(no_run, run_cli, tmp_path):
    missing = tmp_path / "none.npz"
    code, _, stderr = run_cli("rattle", missing)
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr) == (f"cpva-mbs: error: MODEL_OR_RESULT: {missing}: no such file "
                                      "(expected a result .npz or a model .toml)")
    foreign = tmp_path / "r.csv"
    foreign.write_text("t,x\n")
    code, _, stderr = run_cli("rattle", foreign)
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr) == (f"cpva-mbs: error: MODEL_OR_RESULT: {foreign}: expected a result file (.npz) "
                                      "or a model file (.toml)")
    damaged = tmp_path / "r.npz"
    damaged.write_bytes(b"not a zip")
    code, _, stderr = run_cli("rattle", damaged)
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr).startswith(f"cpva-mbs: error: {damaged}: not a readable result file (")
    missing_model = tmp_path / "none.toml"
    code, _, stderr = run_cli("rattle", missing_model)
    assert code == ExitCode.BAD_INPUT and "no such file" in one_error_line(stderr)


def test_a_compact_result_exits_2(run_cli, tmp_path):
    compact = built_result()
    compact.meta["history"] = {"kind": "compact"}
    path = tmp_path / "c.npz"
    compact.save(path)
    code, stdout, stderr = run_cli("rattle", path)
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == (f"cpva-mbs: error: {path}: a compact result keeps only per-period extremes "
                                      "of the contact diagnostics, no impacts (simulate with --full-history, or "
                                      "give the model file)")


def test_a_run_without_contact_diagnostics_exits_2(monkeypatch, run_cli, tmp_path):
    monkeypatch.setattr(cm, "simulate", lambda model, **kw: synthetic_result(model, acceleration=1.0, swing=0.01))
    code, stdout, stderr = run_cli("rattle", PM1, "--json", tmp_path / "r.json")
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == (f"cpva-mbs: error: {PM1}: the run stores no contact diagnostics (no roller "
                                      "group, no end stops): no impacts to report")
    assert not (tmp_path / "r.json").exists()


def test_a_failed_run_exits_3(monkeypatch, run_cli, tmp_path):
    def fail(model, **kwargs):
        raise SimulationError("roller through its slot at t = 0.06 s", time=0.06)

    monkeypatch.setattr(cm, "simulate", fail)
    code, stdout, stderr = run_cli("rattle", LIFT_OFF, "--quiet", "--json", tmp_path / "r.json")
    assert code == ExitCode.SIMULATION_FAILED and stdout == ""
    assert one_error_line(stderr) == "cpva-mbs: simulation failed: roller through its slot at t = 0.06 s"
    assert not (tmp_path / "r.json").exists()


def test_an_unknown_option_is_a_usage_error(run_cli):
    code, _, stderr = run_cli("rattle", LIFT_OFF, "--from", "0.1")
    assert code == ExitCode.BAD_INPUT
    assert parse_error_line(stderr) == "cpva-mbs: error: unrecognized arguments: --from 0.1"


def test_the_roller_pendulum_of_the_built_record_through_the_command(stored, run_cli, tmp_path):
    code, _, stderr = run_cli("rattle", stored, "--json", tmp_path / "r.json")
    assert code == ExitCode.OK, stderr
    row = json.loads((tmp_path / "r.json").read_text())["pendula"][ROLLER]["phases"]["all"]
    assert row["impact_count"] == 1 and row["sliding_time_s"] == pytest.approx(0.1, abs=1e-9)
    assert np.isfinite(row["lifted_time_s"])
