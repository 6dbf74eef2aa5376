"""Monte-Carlo tolerance studies run end to end: the split pendula behave as the group they came
from, zero tolerances reproduce the nominal run, the regression finds the tolerance that
detunes, and the report's yield is the share of samples reaching the target."""
from __future__ import annotations

import csv
import re
import textwrap
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.modelfile.paths import replace_paths
from cpva_mbs.workflows.pipeline import run_case
from cpva_mbs.workflows.studies import load_study, run_study, write_report
from cpva_mbs.workflows.studies.monte_carlo import SAMPLE_FIELD, split_groups

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

PAPER = Path(__file__).resolve().parents[2] / "models" / "cirelli_morphologies"
SHORT = {"simulation.end_time": 3.0, "analysis.steady_from": 1.5, "excitation.ramp_time": 0.5}


def _file(tmp_path, model, fields, *, samples, seed=5, target=None, overrides="") -> Path:
    text = textwrap.dedent(f"""
        [study]
        name = "mc_test"
        [study.overrides]
        "simulation.end_time" = 3.0
        "analysis.steady_from" = 1.5
        "excitation.ramp_time" = 0.5
        {overrides}
        [monte_carlo]
        model = "{model}"
        samples = {samples}
        seed = {seed}
    """) + (f"target_percent = {target}\n" if target is not None else "") + textwrap.dedent(fields)
    path = tmp_path / "mc.toml"
    path.write_text(text)
    return path


def test_split_pendula_give_the_attenuation_of_the_group_simulated_each(tmp_path):
    # 8 CS pendula as one group (each on its own coordinate) and as 8 groups of one at the same
    # angles are the same equations: %Att to 1e-6 points (only the summation order differs)
    model = replace_paths(cm.load_model(PAPER / "cs_conv_order1.toml"),
                          {**SHORT, "absorbers.0.contact_model": "rolling", "absorbers.0.simulate_each": True})
    split = replace_paths(model, {"absorbers": split_groups(model)})
    assert len(split.absorbers) == 8
    whole = run_case(model, cache=False, progress=False).attenuation.percent
    parts = run_case(split, cache=False, progress=False).attenuation.percent
    assert abs(parts - whole) <= 1e-6, (parts, whole)


def test_zero_tolerances_reproduce_the_nominal_run(tmp_path):
    fields = """
    [monte_carlo.fields.link_length]
    distribution = "truncated_normal"
    sd = 0.0
    limits = [0.0, 0.0]
    [monte_carlo.fields.mass]
    distribution = "normal"
    sd = 0.0
    relative = true
    [monte_carlo.fields.angle_offset_deg]
    distribution = "uniform"
    limits = [0.0, 0.0]
    """
    study = load_study(_file(tmp_path, PAPER / "cs_conv_order1.toml", fields, samples=2,
                             overrides='"absorbers.0.contact_model" = "rolling"'))
    run = run_study(study, tmp_path / "out", workers=1, progress=False)
    nominal = run.summaries["mc__nominal"]["attenuation_percent"]
    for name, s in run.summaries.items():
        assert s["status"] == "complete", name
        assert abs(s["attenuation_percent"] - nominal) <= 1e-9, name


# +-2 % on the pendulum length, +-0.2 % on its mass (relative, uniform)
DETUNING_FIELDS = """
[monte_carlo.fields.length]
distribution = "uniform"
limits = [-0.02, 0.02]
relative = true
[monte_carlo.fields.mass]
distribution = "uniform"
limits = [-0.002, 0.002]
relative = true
"""


def test_the_report_ranks_the_detuning_tolerance_first_and_gives_the_yield(tmp_path):
    # point-mass pendula tuned above the order (rho = 34.5 mm against r' = 36.21 mm: order 1.024),
    # so a length change moves the tuning, and %Att, to first order; +-2 % on the length shifts the
    # order by +-1 %, while +-0.2 % on the mass changes the absorber's inertia by as little
    fields = DETUNING_FIELDS
    path = _file(tmp_path, PAPER / "pm_order1.toml", fields, samples=16, target=79.5,
                 overrides='"absorbers.0.length" = 0.0345')
    study = load_study(path)
    run = run_study(study, tmp_path / "out", workers=2, progress=False)
    files = write_report(run)
    text = files["markdown"].read_text()
    samples = [s for s in run.summaries.values() if s["values"][SAMPLE_FIELD] >= 0]
    assert len(samples) == 16
    share = sum(1 for s in samples if s["status"] == "complete" and s["attenuation_percent"] >= 79.5) / 16
    assert 0.0 < share < 1.0, "a target inside the spread, so the yield says something"
    match = re.search(r"Yield: ([0-9.]+) % of the samples \((\d+) of 16\)", text)
    assert match, text
    assert float(match.group(1)) == pytest.approx(100 * share, abs=0.05) and int(match.group(2)) == round(16 * share)
    per_pendulum, field_level = text.split("### Sensitivity ranking", 1)[1].split("### Field-level ranking", 1)
    ranking = re.findall(r"\| %Att \| (\d) \| (\w+) \|", per_pendulum)
    assert ranking == [("1", "length"), ("2", "mass")], ranking
    assert re.findall(r"\| %Att \| (\d) \| (\w+) \|", field_level)[0] == ("1", "length")
    # a dominant tolerance: the ranking is significant and says so, with its interval
    assert "%Att ranking significant" in text and "length" in text.split("%Att ranking significant")[1].split("\n")[0]
    assert re.search(r"\| %Att \| 1 \| length \| [0-9.]+ \| \[[0-9.]+, [0-9.]+\] \|", text), text
    assert "Field-level ranking" in text and "%Att, field-level fit: significant" in text, text
    # the CSV: one row per sample and the nominal, the values each ran with
    with open(files["monte_carlo_csv"], newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 17
    for row in rows:
        summary = run.summaries[row["name"]]
        assert float(row["attenuation_percent"]) == pytest.approx(summary["attenuation_percent"], rel=1e-5)
        assert float(row["absorbers.1.length"]) == pytest.approx(summary["values"]["absorbers.1.length"], rel=1e-5)
    q50 = float(np.median([s["attenuation_percent"] for s in samples]))
    assert "| %Att [%] |" in text and f"{q50:.3f}" in text, "the median in the quantile table"
    assert files["monte_carlo"].exists()


def test_baseline_first_cases_reported_as_they_finish_kept_on_interrupt_and_summarised(tmp_path, capsys):
    """One worker, a shared baseline and 9 cases (the nominal and 8 samples): the baseline runs
    first, so the first case is reported while most simulations are still to run (with the
    baseline last, no case could finish before every simulation had). An interrupt then keeps
    that case, a rerun reuses it, and the command prints the yield, the quantiles and the
    ranking instead of a line per sample."""
    import json

    from cpva_mbs.cli import main
    from cpva_mbs.cli.exit_codes import ExitCode

    fields = DETUNING_FIELDS
    path = _file(tmp_path, PAPER / "pm_order1.toml", fields, samples=8, target=79.5,
                 overrides='"absorbers.0.length" = 0.0345')
    out = tmp_path / "out"
    cache = out / "results"
    lines: list[tuple[str, int]] = []

    def stop_at_first_case(line: str) -> None:
        lines.append((line, len(list(cache.glob("*.npz")))))
        if re.match(r"mc__\w+: %Att", line):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(load_study(path), out, workers=1, progress=False, log=stop_at_first_case)
    first, stored = lines[-1]
    assert stored < 10, f"{stored} of the 10 simulations stored when the first case was reported"
    name = first.split(":")[0]
    kept = json.loads((out / "cases" / f"{name}.json").read_text())
    assert kept["status"] == "complete"

    again: list[str] = []
    run = run_study(load_study(path), out, workers=1, progress=False, log=again.append)
    assert run.summaries[name].get("reused") is True and not any(l.startswith(f"{name}:") for l in again)
    assert len(again) == 8, again  # the other 8 cases, one line each

    capsys.readouterr()
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--no-plots", "--quiet"]) == ExitCode.OK
    printed = capsys.readouterr().out
    samples = [s["attenuation_percent"] for s in run.summaries.values() if s["values"][SAMPLE_FIELD] >= 0]
    share = sum(1 for v in samples if v >= 79.5) / 8
    assert f"yield: {100 * share:.1f} % ({round(8 * share)} of 8)" in printed, printed
    assert f"50 % {np.quantile(samples, 0.5):.3f}" in printed and f"min {min(samples):.3f}" in printed
    assert re.search(r"%Att\s+1\s+length", printed) and "%Att ranking" in printed, printed
    assert "mc__sample_0003" not in printed, "no line per sample"
