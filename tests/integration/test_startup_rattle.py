"""The rattle metrics of a real start-up and stop (``startup_stop_cpva.toml``: two point masses
with elastomer end stops, shortened to 1 s with the key-off at 0.8 s): the start-up report's,
the printed table's and the JSON's metrics are :func:`cpva_mbs.analysis.rattle.rattle` of the
same run over :func:`cpva_mbs.analysis.startup.startup_phases`, the impacts are the run's
stop-contact onsets counted here from the stored contact state, the figures draw the report's
impacts and the stored swing (nothing recomputed), and a run of pendula without stops
(``startup_cpva.toml``) gets the note and no rattle."""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

import cpva_mbs as cm
import cpva_mbs.analysis.rattle as rattle_module
import cpva_mbs.workflows.startup as startup_workflow
from cpva_mbs.analysis.rattle import rattle
from cpva_mbs.analysis.startup import startup_phases
from cpva_mbs.cli import main as cli_main
from cpva_mbs.cli.common import strict_json

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODELS = Path(__file__).resolve().parents[2] / "models" / "zeng_dmf_startup"
STOP_CPVA = MODELS / "startup_stop_cpva.toml"
NO_STOPS = MODELS / "startup_cpva.toml"
EDITS = (("key_off_time = 5.0 ", "key_off_time = 0.8 "), ("end_time = 7.5 ", "end_time = 1.0 "),
         ("phases = [0.4, 3.0]", "phases = [0.3, 0.6]"))
"""The shortened scenario: A 0-0.3 s, B 0.3-0.6 s, C 0.6-0.8 s, stop 0.8-1 s."""


@pytest.fixture(scope="module")
def stop_run(tmp_path_factory):
    """The shortened stop scenario, simulated once (about 1 s wall): (result, report)."""
    text = STOP_CPVA.read_text()
    for old, new in EDITS:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = tmp_path_factory.mktemp("stop") / "startup_stop_cpva_short.toml"
    path.write_text(text)
    return startup_workflow.simulate_startup(cm.load_model(path), progress=False)


def _cli(monkeypatch, run, *argv) -> str:
    """``cpva-mbs startup`` on ``run`` (simulate_startup returns it), its stdout."""
    import io
    from contextlib import redirect_stdout

    monkeypatch.setattr(startup_workflow, "simulate_startup", lambda model, **kwargs: run)
    buffer = io.StringIO()
    with redirect_stdout(buffer):
        assert cli_main(["startup", str(STOP_CPVA), *argv]) == 0
    return buffer.getvalue()


def test_the_report_holds_the_rattle_of_the_run_per_start_idle_and_stop(stop_run):
    result, report = stop_run
    phases = startup_phases(result)
    assert phases == [("start", 0.0, 0.6), ("idle", 0.6, 0.8), ("stop", 0.8, pytest.approx(float(result.time[-1])))]
    reference = rattle(result, phases)
    assert report.rattle.to_dict() == reference.to_dict() and report.rattle_note == ""
    assert report.to_dict()["rattle"] == reference.to_dict()
    # independent: each impact is a rise of the stored contact state from 0 to 3 (the stop's
    # contact) after the first sample, in the phase that holds its onset
    t = np.asarray(result.diagnostics_time)
    for p in result.pendulum_labels:
        state = np.asarray(result.extra[f"{p}.stop.contact_state"])
        onsets = t[1:][(state[1:] == 3) & (state[:-1] == 0)]
        for name, a, b in phases:
            inside = int(((onsets >= a) & ((onsets < b) if name != "stop" else (onsets <= b))).sum())
            assert report.rattle.rows[(p, name)].impact_count == inside, (p, name)
    assert report.rattle.rows[(result.pendulum_labels[0], "start")].impact_count > 0  # the start strikes the stops


def test_the_command_prints_and_writes_that_rattle(stop_run, monkeypatch, tmp_path):
    result, report = stop_run
    reference = rattle(result, startup_phases(result))
    out = _cli(monkeypatch, stop_run, "--out", str(tmp_path / "json"), "--json", "--quiet", "--no-plots")
    data = json.loads(out)
    expected = strict_json(reference.to_dict())
    assert data["rattle"] == expected
    assert json.loads((tmp_path / "json" / "startup.json").read_text())["rattle"] == expected
    text = _cli(monkeypatch, stop_run, "--out", str(tmp_path / "text"), "--quiet", "--no-plots").splitlines()
    k = text.index("rattle per pendulum and phase (end stops and roller contacts; n/a: undefined):")
    assert text[k - 1].startswith("end stop / contact: ")  # after the pendulum summary
    rows = [line.split() for line in text[k + 2:] if line.startswith("point_mass")]
    assert [(r[0], r[1]) for r in rows] == [(p, n) for p in reference.pendula for n, _, _ in reference.phases]
    for r in rows:
        m = reference.rows[(r[0], r[1])]
        assert int(r[2]) == m.impact_count
        for cell, value in zip(r[3:8], (m.max_impact_velocity_m_s, m.rms_impact_velocity_m_s, m.total_impulse_n_s,
                                        m.energy_lost_j, m.peak_force_n)):
            assert cell == "n/a" if not np.isfinite(value) else float(cell) == pytest.approx(value, rel=5e-4)


def test_the_figures_draw_the_reports_impacts_and_the_stored_swing(stop_run, monkeypatch, tmp_path):
    result, report = stop_run

    def no_recompute(*args, **kwargs):
        raise AssertionError("the figures recomputed the rattle metrics")

    monkeypatch.setattr(rattle_module, "rattle", no_recompute)
    monkeypatch.setattr(startup_workflow, "startup_rattle", no_recompute)
    figures = {fig.get_label(): fig for fig in report.plot(tmp_path)}
    assert {"startup_impacts", "startup_swing_stops", "startup_speed"} <= set(figures)
    assert all((tmp_path / f"{name}.png").is_file() for name in figures)
    axes = figures["startup_impacts"].axes
    for p in report.rattle.pendula:
        onsets = [i.start_s for i in report.rattle.impacts_of(p)]
        speeds = [i.speed_rpm for i in report.rattle.impacts_of(p)]
        for axis, values in (("time", onsets), ("rpm", speeds)):
            drawn = np.concatenate([c.get_offsets()[:, 0] for ax in axes for c in ax.collections
                                    if c.get_gid() == f"impacts:{axis}:{p}"])
            assert sorted(drawn) == pytest.approx(sorted(values), rel=1e-12)
        (swing,) = [ln for ax in figures["startup_swing_stops"].axes for ln in ax.lines if ln.get_gid() == f"swing:{p}"]
        assert np.array_equal(swing.get_ydata(), result.channel(p, 0))
        stops = sorted(ln.get_ydata()[0] for ax in figures["startup_swing_stops"].axes for ln in ax.lines
                       if str(ln.get_gid()).startswith("stop:") and ln.get_gid().endswith(p))
        assert stops == pytest.approx(np.radians([-60.0, 60.0]), rel=1e-9)  # the model's angles_deg


def test_pendula_without_stops_get_the_note_and_no_rattle(tmp_path, capsys):
    assert cli_main(["startup", str(NO_STOPS), "--end-time", "0.6", "--phases", "0.2:0.4", "--out", str(tmp_path),
                     "--json", "--quiet"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert "rattle" not in data and data["rattle_note"] == "no end stops or roller contacts: impacts not monitored"
    assert data["absorbers"]["turns_over_pivot"]["A"] == [1, 1]  # the turnover report stays
    assert not (tmp_path / "startup_impacts.png").exists() and (tmp_path / "startup_speed.png").exists()
