"""``cpva-mbs contact`` (:mod:`cpva_mbs.cli.contact`) without Exudyn: the run is replaced by
a synthetic result of the shipped slip scenario whose one roller slides, lifts off and lands
again at chosen times, so its events are known. Checked: what reaches the run, the printed
hand-overs, ``<model>.npz``, ``<model>_events.json`` and ``<model>_events.png``, the bad
options (exit 2, one line naming the flag, nothing run) and a failed run (exit 3)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import SimulationError
from cpva_mbs.run.results import load_result

from .conftest import MODELS, PM1, one_error_line, synthetic_result

SLIP = MODELS / "contact_events" / "slip.toml"
"""Roller-in-slot model at 150 rpm (a base period of 0.4 s), end time 0.3 s, no engine orders."""
ROLLER = "roller_slot[0].0.A"
SLIDE, LIFT = (0.10, 0.12), (0.15, 0.16)
"""When the synthetic roller slides and when it is lifted off its edge, s."""
HANDOVERS = 23


def _result(model, **kwargs):
    """The slip model's run with 1e-4 s samples: ``ROLLER`` rolls on its edge (3 N) except while
    sliding (state 1) in ``SLIDE`` and lifted (penetration -1 um, no force) in ``LIFT``."""
    base = synthetic_result(model, acceleration=0.0, swing=0.0, samples_per_period=4000)
    t = base.time
    state = np.zeros_like(t)
    state[(t >= SLIDE[0] - 1e-9) & (t < SLIDE[1] - 1e-9)] = 1
    state[(t >= LIFT[0] - 1e-9) & (t < LIFT[1] - 1e-9)] = 2
    extra = {f"{ROLLER}.contact_state": state, f"{ROLLER}.penetration": np.where(state == 2, -1e-6, 1e-6),
             f"{ROLLER}.normal_force": np.where(state == 2, 0.0, 3.0)}
    handovers = [{"time_s": 0.01 * (k + 1), "from": "rolling" if k % 2 == 0 else "events",
                  "to": "events" if k % 2 == 0 else "rolling", "condition": "slip"} for k in range(HANDOVERS)]
    segments = [{"model": "rolling", "start_s": 0.0, "end_s": 0.3, "step_s": 1e-4, "wall_time_s": 0.25}]
    return synthetic_result(model, acceleration=0.0, swing=0.0, samples_per_period=4000, extra=extra,
                            handovers=handovers, segments=segments, contact_models=["rolling", "events"], **kwargs)


@pytest.fixture
def calls(monkeypatch):
    """``cm.simulate`` replaced by :func:`_result`; the list of its ``(model, kwargs)``."""
    seen = []

    def simulate(model, **kwargs):
        seen.append((model, kwargs))
        return _result(model)

    monkeypatch.setattr(cm, "simulate", simulate)
    return seen


def test_parser_defaults_and_options(tmp_path):
    args = _parser().parse_args(["contact", "m.toml"])
    assert (args.model, args.out, args.end_time, args.step, args.start) == ("m.toml", None, None, None, 0.0)
    assert not (args.no_plots or args.quiet or args.no_limits)
    args = _parser().parse_args(["contact", "m.toml", "--out", str(tmp_path), "--end-time", "0.2", "--step", "1e-5",
                                 "--from", "0.05", "--no-plots", "--quiet", "--no-limits"])
    assert (args.out, args.end_time, args.step, args.start) == (tmp_path, 0.2, 1e-5, 0.05)
    assert args.no_plots and args.quiet and args.no_limits


def test_events_json_holds_the_known_events_and_the_run_s_hand_overs(calls, run_cli, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "slip_failed.npz").write_bytes(b"an earlier failure")
    code, stdout, stderr = run_cli("contact", SLIP, "--out", out, "--from", "0.05", "--quiet", "--step", "1e-4",
                                   "--no-limits")
    assert code == ExitCode.OK, stderr
    ((model, kwargs),) = calls
    assert model.simulation.end_time == 0.3
    assert kwargs == {"step": 1e-4, "progress": False, "failed_result_path": out / "slip_failed.npz", "limits": False}
    assert not (out / "slip_failed.npz").exists()  # outdated by this complete run
    assert sorted(p.name for p in out.iterdir()) == ["slip.npz", "slip_events.json", "slip_events.png"]
    assert (out / "slip_events.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert load_result(out / "slip.npz").extra[f"{ROLLER}.contact_state"].max() == 2

    data = json.loads((out / "slip_events.json").read_text())
    assert data["model"] == str(SLIP) and data["title"] == model.meta.title
    assert data["contact_models"] == ["rolling", "events"] and len(data["handovers"]) == HANDOVERS
    assert data["segments"] == [{"model": "rolling", "start_s": 0.0, "end_s": 0.3, "step_s": 1e-4,
                                 "wall_time_s": 0.25}]
    roller = data["events"]["rollers"][ROLLER]
    t = load_result(out / "slip.npz").time
    first = {name: float(t[np.argmax(t >= edge - 1e-9)]) for name, edge in
             (("slide", SLIDE[0]), ("stick", SLIDE[1]), ("lift", LIFT[0]), ("land", LIFT[1]))}
    assert roller["sliding_time_s"] == pytest.approx(first["stick"] - first["slide"], abs=1e-12)
    assert roller["lifted_time_s"] == pytest.approx(first["land"] - first["lift"], abs=1e-12)
    (landing,) = roller["impacts"]  # the one contact after a separation
    assert landing["kind"] == "landing" and landing["start_s"] == pytest.approx(first["land"], abs=1e-12)
    # approach speed: the central difference of the penetration at the sample before the landing, 2 um / 2 h
    h = t[1] - t[0]
    assert landing["velocity_m_s"] == pytest.approx(2e-6 / (2 * h), rel=1e-9)
    assert data["events"]["window_s"] == [0.05, pytest.approx(t[-1])]

    lines = stdout.splitlines()
    assert f"contact models: rolling, events; {HANDOVERS} hand-over(s)" in lines
    shown = [line for line in lines if " -> " in line]
    assert len(shown) == 20 and shown[0] == "  0.01 s  rolling -> events  (slip)"
    assert f"  ... {HANDOVERS - 20} more in slip_events.json" in lines
    assert lines[-1] == f"wall time 0.250 s; written to {out}/"


def test_no_plots_and_the_end_time_override(calls, run_cli, tmp_path):
    code, _, stderr = run_cli("contact", SLIP, "--out", tmp_path, "--end-time", "0.2", "--no-plots")
    assert code == ExitCode.OK, stderr
    ((model, kwargs),) = calls
    assert model.simulation.end_time == 0.2 and kwargs["progress"] is None and kwargs["step"] is None
    assert not (tmp_path / "slip_events.png").exists() and (tmp_path / "slip_events.json").exists()


@pytest.mark.parametrize("extra, line", [
    (["--end-time", "0"], "cpva-mbs: error: --end-time: expected a positive number of seconds, got 0.0"),
    (["--step=-1e-4"], "cpva-mbs: error: --step: expected a positive number of seconds, got -0.0001"),
    (["--from", "-0.1"], "cpva-mbs: error: --from: expected a time >= 0 s, got -0.1"),
    (["--from", "nan"], "cpva-mbs: error: --from: expected a time >= 0 s, got nan"),
    (["--from", "inf"], "cpva-mbs: error: --from: expected a time >= 0 s, got inf"),
    (["--end-time", "0.1", "--from", "0.1"], "cpva-mbs: error: --from: 0.1 s is not before the end time 0.1 s"),
])
def test_bad_options_exit_2_in_one_line_before_the_run(calls, run_cli, tmp_path, extra, line):
    code, stdout, stderr = run_cli("contact", SLIP, "--out", tmp_path / "out", "--quiet", *extra)
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == line
    assert calls == [] and not (tmp_path / "out").exists()


def test_a_missing_model_file_exits_2_naming_it(calls, run_cli, tmp_path):
    path = tmp_path / "none.toml"
    code, _, stderr = run_cli("contact", path, "--out", tmp_path / "out")
    assert code == ExitCode.BAD_INPUT and one_error_line(stderr) == f"cpva-mbs: error: {path}: model file not found"
    assert calls == []


def test_a_failed_run_exits_3_without_results(monkeypatch, run_cli, tmp_path):
    def fail(model, **kwargs):
        partial = _result(model, status="failed")
        partial.save(kwargs["failed_result_path"])  # as simulate does with the path it is given
        raise SimulationError(f"roller through its slot at t = 0.2 s (partial result saved to "
                              f"{kwargs['failed_result_path']})", partial=partial, time=0.2)

    monkeypatch.setattr(cm, "simulate", fail)
    code, stdout, stderr = run_cli("contact", SLIP, "--out", tmp_path, "--quiet")
    assert code == ExitCode.SIMULATION_FAILED and stdout == ""
    assert one_error_line(stderr) == ("cpva-mbs: simulation failed: roller through its slot at t = 0.2 s (partial "
                                      f"result saved to {tmp_path / 'slip_failed.npz'})")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slip_failed.npz"]


def test_a_model_without_rollers_or_end_stops_exits_2_naming_it(calls, run_cli, tmp_path):
    code, stdout, stderr = run_cli("contact", PM1, "--out", tmp_path / "out", "--quiet")
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == (f"cpva-mbs: error: {PM1}: the model has no roller group (roller_slot, "
                                      "roller_path) and no end stops ([absorbers.stops]): no contact to report")
    assert calls == [] and not (tmp_path / "out").exists()


def test_a_model_with_end_stops_only_is_run(monkeypatch, run_cli, tmp_path):
    """Point masses with ``[absorbers.stops]`` and no roller: the check lets the run start (here a
    run that fails, exit 3, so that nothing but the check is involved)."""
    text = PM1.read_text()
    head, tail = text.split("[simulation]", 1)
    stopped = tmp_path / "pm_stops.toml"
    stopped.write_text(f'{head}\n[absorbers.stops]\nangles_deg = [-60.0, 60.0]\n\n[simulation]{tail}')
    seen = []

    def fail(model, **kwargs):
        seen.append(model)
        raise SimulationError("stopped here", time=0.0)

    monkeypatch.setattr(cm, "simulate", fail)
    code, _, stderr = run_cli("contact", stopped, "--out", tmp_path / "out", "--quiet")
    assert code == ExitCode.SIMULATION_FAILED
    assert one_error_line(stderr) == "cpva-mbs: simulation failed: stopped here"
    (model,) = seen
    assert [g.contact_model for g in model.absorbers] == ["stops"]
    assert model.absorbers[0].swing_stops() == (math.radians(-60.0), math.radians(60.0))
