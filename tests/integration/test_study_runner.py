"""The study runner: parallel cases, cache reuse, failed-case isolation, Dask, the report."""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.workflows.studies import load_study, run_study, write_report

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MODELS = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies"


def _study(tmp_path, extra: str = "") -> Path:
    """A two-case study file in tmp_path (absolute model paths), 3 s runs."""
    folder = tmp_path / "a" / "b"
    folder.mkdir(parents=True)
    models = MODELS
    text = textwrap.dedent(f"""
        [study]
        name = "quick"
        title = "quick study"
        overrides = {{ "simulation.end_time" = 3.0, "analysis.steady_from" = 1.5, "excitation.ramp_time" = 0.5 }}
        [[cases]]
        model = "{models / 'pm_order1.toml'}"
        label = "PM"
        figures = ["order 1"]
        paper_percent = 96.0
        [[cases]]
        model = "{models / 't_conv_order1.toml'}"
        label = "CONV-T"
        figures = ["order 1"]
        paper_percent = 92.0
    """) + textwrap.dedent(extra)
    path = folder / "study.toml"
    path.write_text(text)
    return path


def _direct_percent(model) -> float:
    return cm.attenuation(cm.simulate(model, progress=False), cm.simulate_baseline(model, cache=False)).percent


def test_parallel_run_matches_direct_simulation_and_rerun_is_cached(tmp_path):
    path = _study(tmp_path)
    study = load_study(path)
    run = run_study(study, tmp_path / "out", workers=2, progress=False)
    assert run.failed == [] and run.simulated == 3  # two cases, one shared baseline
    for case in study.cases:
        assert run.summaries[case.name]["attenuation_percent"] == pytest.approx(_direct_percent(case.model()), abs=1e-9)
    again = run_study(load_study(path), tmp_path / "out", workers=2, progress=False)
    assert again.simulated == 0 and all(s.get("reused") for s in again.summaries.values())
    assert {k: v["attenuation_percent"] for k, v in again.summaries.items()} == {
        k: v["attenuation_percent"] for k, v in run.summaries.items()}
    files = write_report(run)
    md = files["markdown"].read_text()
    assert "| pm_order1 | PM |" in md and "order 1" in md
    assert files["html"].read_text().count("data:image/png;base64,") == 2  # bar chart + the comparison figure
    assert files["csv"].read_text().count("\n") == 3


def test_a_failed_case_is_reported_and_does_not_stop_the_others(tmp_path):
    cs = MODELS / "cs_conv_order1.toml"
    path = _study(tmp_path, f"""
        [[cases]]
        model = "{cs}"
        name = "cs_too_strict"
        overrides = {{ "absorbers.0.max_penetration" = 1e-9, "absorbers.0.contact_model" = "penalty" }}
    """)
    run = run_study(load_study(path), tmp_path / "out", workers=2, progress=False)
    assert run.failed == ["cs_too_strict"]
    bad = run.summaries["cs_too_strict"]
    assert bad["status"] == "failed" and "penetration" in bad["error"]
    assert run.summaries["pm_order1"]["status"] == "complete"
    on_disk = json.loads((tmp_path / "out" / "cases" / "cs_too_strict.json").read_text())
    assert on_disk["status"] == "failed"
    assert "Failed cases" in write_report(run, figures=False)["markdown"].read_text()
    # The command exits 3 (not a traceback) and still writes the report.
    proc = subprocess.run([sys.executable, "-m", "cpva_mbs", "study", str(path), "--out", str(tmp_path / "cli"),
                           "--quiet", "--no-plots"], capture_output=True, text=True)
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr and "cs_too_strict" in proc.stderr
    assert (tmp_path / "cli" / "report.md").exists()


def test_sweep_writes_csv_and_a_line_plot(tmp_path):
    models = MODELS
    path = tmp_path / "sweep.toml"
    path.write_text(textwrap.dedent(f"""
        [study]
        name = "sweep"
        [sweep]
        model = "{models / 'pm_order1.toml'}"
        fields = {{ "absorbers.0.mass" = [0.7, 1.435] }}
    """))
    run = run_study(load_study(path), tmp_path / "out", workers=1, progress=False)
    files = write_report(run)
    assert "sweep" in files
    rows = files["csv"].read_text().splitlines()
    assert rows[0].split(",")[3] == "absorbers.0.mass" and len(rows) == 3
    light, heavy = run.summaries.values()
    # The paper's 40 s runs (0.3 s each). Both pendula are tuned to order 1 and cancel the same
    # torque in the steady state, so half the mass needs about twice the swing (linear theory;
    # 10 % covers the amplitude-dependent detuning at 0.1-0.2 rad).
    assert light["max_swing_rad"] / heavy["max_swing_rad"] == pytest.approx(1.435 / 0.7, rel=0.1)


@pytest.mark.requires("distributed")
def test_dask_local_cluster_gives_the_same_results(tmp_path):
    """The cluster path (``--executor dask --scheduler ADDRESS``) on a LocalCluster of two
    single-threaded worker processes: the same numbers as local processes."""
    import distributed
    path = _study(tmp_path)
    local = run_study(load_study(path), tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        dask = run_study(load_study(path), tmp_path / "dask", executor="dask", scheduler=cluster.scheduler_address,
                         progress=False)
    assert dask.workers == 2
    assert dask.failed == [] and dask.simulated == 3
    for name, s in local.summaries.items():
        assert dask.summaries[name]["attenuation_percent"] == pytest.approx(s["attenuation_percent"], abs=1e-12)


def test_cli_study_json(tmp_path):
    path = _study(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "cpva_mbs", "study", str(path), "--out", str(tmp_path / "o"),
                           "--json", "--no-plots", "--workers", "1"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert set(data["cases"]) == {"pm_order1", "t_conv_order1"}
    assert data["cases"]["pm_order1"]["status"] == "complete"
    bad = subprocess.run([sys.executable, "-m", "cpva_mbs", "study", str(path), "--set", "nonsense"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "FIELD=VALUE" in bad.stderr and "Traceback" not in bad.stderr


def test_shipped_sweep_swing_scales_as_one_over_mass_speed_squared(tmp_path):
    """models/.../study_pm_sweep.toml, 9 cases of 40 s (about 0.3 s each).

    A tuned pendulum cancels the excitation torque T with its reaction, which for a point mass
    is linear in m Omega^2 Phi (docs/theory.md §2), so the steady swing amplitude Phi scales as
    1 / (m Omega^2) at fixed T. The amplitude-dependent detuning (Phi^2/16, at most 0.4 rad
    here: 1 %) and the 2nd harmonic bend that by a few per cent; 10 % is allowed."""
    study = load_study(MODELS / "study_pm_sweep.toml")
    assert len(study.cases) == 9 and study.swept_fields == ("absorbers.0.mass", "rotor.speed_rpm")
    run = run_study(study, tmp_path / "out", workers=2, progress=False)
    assert run.failed == []
    ref = next(s for s in run.summaries.values() if s["values"] == {"absorbers.0.mass": 1.435, "rotor.speed_rpm": 875.0})
    for s in run.summaries.values():
        m, rpm = s["values"]["absorbers.0.mass"], s["values"]["rotor.speed_rpm"]
        expected = ref["max_swing_rad"] * (1.435 / m) * (875.0 / rpm) ** 2
        assert s["max_swing_rad"] == pytest.approx(expected, rel=0.10), s["name"]
    files = write_report(run)
    assert "sweep" in files and files["csv"].read_text().count("\n") == 10


def test_a_truncated_result_is_recomputed_and_stray_temp_files_are_ignored(tmp_path):
    """What an interrupt can leave behind: temporary files (writes go to a temporary file and
    are renamed) and, from a foreign writer, a truncated result. Neither may be taken as a
    finished simulation."""
    path = _study(tmp_path)
    first = run_study(load_study(path), tmp_path / "out", workers=1, progress=False)
    results = tmp_path / "out" / "results"
    key = first.summaries["pm_order1"]["case_key"]
    (results / f"{key}.npz").write_bytes((results / f"{key}.npz").read_bytes()[:200])
    (results / f".{key}.npz.abc.tmp").write_bytes(b"partial")
    (tmp_path / "out" / "cases" / "pm_order1.json").unlink()  # the case did not finish
    again = run_study(load_study(path), tmp_path / "out", workers=1, progress=False)
    assert again.simulated == 1 and again.failed == []
    assert again.summaries["pm_order1"]["attenuation_percent"] == first.summaries["pm_order1"]["attenuation_percent"]
    assert again.summaries["t_conv_order1"].get("reused")
