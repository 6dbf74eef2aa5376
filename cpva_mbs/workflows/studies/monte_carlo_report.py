"""What a Monte-Carlo tolerance study found, from its case summaries: the
:class:`~cpva_mbs.analysis.tolerance.ToleranceStudy` of its samples (:func:`monte_carlo_study`),
its report sections (:func:`monte_carlo_blocks`) and the lines ``cpva-mbs study`` prints
(:func:`monte_carlo_text`)."""
from __future__ import annotations

import csv
import io
import math

from cpva_mbs.workflows.studies.cells import csv_number, fixed
from cpva_mbs.workflows.studies.render import Block, ReportFiles
from cpva_mbs.workflows.studies.speed_warnings import capitalised, speed_warning_text, speed_warnings
from cpva_mbs.workflows.studies.table import StudyTable

SENSITIVITY_OUTPUTS = (("percent", "%Att"), ("max_swing_deg", "largest swing"))
"""(quantity, label) of the outputs ranked against the tolerances."""

QUANTITY_LABELS = (("percent", "%Att [%]"), ("max_swing_deg", "largest swing [deg]"))
"""(quantity, label with unit) of the outputs whose distribution is given."""

SENSITIVITY_HEADER = ["output", "rank", "tolerance", "importance sqrt(sum SRC^2)", "95 % interval",
                      "partial F-test p", "ranked first in"]
"""Columns of the ranking table (the interval at :data:`cpva_mbs.analysis.tolerance.CONFIDENCE`)."""


def _sample_row(r: dict, k: int) -> dict:
    from cpva_mbs.workflows.studies.monte_carlo import SAMPLE_FIELD

    inputs = {n: v for n, v in r["values"].items() if n != SAMPLE_FIELD}
    return {"sample": k, "name": r["name"], "inputs": inputs, "status": r["status"],
            "percent": r["percent"], "max_swing_deg": r["max_swing_deg"]}


def monte_carlo_study(run, table: "StudyTable | None" = None):
    """The :class:`~cpva_mbs.analysis.tolerance.ToleranceStudy` of a Monte-Carlo study's run
    (its samples in sample order, the nominal run apart), and the nominal row and the sample
    rows it was built from; ``(None, nominal, [])`` when no sample has a summary.

    Returns
    -------
    (ToleranceStudy or None, dict, list of dict)
        Rows hold ``sample``, ``name``, ``inputs``, ``status``, ``percent`` (%) and
        ``max_swing_deg`` (deg); the nominal row is ``{}`` unless it completed.
    """
    from cpva_mbs.analysis.tolerance import ToleranceStudy
    from cpva_mbs.workflows.studies.monte_carlo import SAMPLE_FIELD

    table = table if table is not None else StudyTable.from_summaries(run.summaries, run.study.swept_fields)
    rows, nominal = [], {}
    for r in table.rows:
        k = r["values"].get(SAMPLE_FIELD)
        if k is None:
            continue
        if k < 0:
            nominal = _sample_row(r, k) if r["status"] == "complete" else {}
        else:
            rows.append(_sample_row(r, k))
    rows.sort(key=lambda row: row["sample"])
    if not rows:
        return None, nominal, rows
    return ToleranceStudy.from_rows(rows, nominal=nominal, title=run.study.title), nominal, rows


def monte_carlo_speed_text(run, nominal: dict, rows: list[dict]) -> str:
    """The speed-warning line of a Monte-Carlo study (:func:`speed_warning_text` over its
    samples, ``rows`` of :func:`monte_carlo_study`), and whether the nominal run warned."""
    text = speed_warning_text(speed_warnings([(r["name"], run.summaries.get(r["name"])) for r in rows]), "samples")
    if nominal and (run.summaries.get(nominal["name"]) or {}).get("speed_warning"):
        s = run.summaries[nominal["name"]]
        text += f"; the nominal run warned too (departure {100 * float(s.get('speed_departure') or math.nan):.3g} %)"
    return text


# -- rankings ----------------------------------------------------------------------------------
def _ranked_row(label: str, rank: int, f, resamples: int) -> list:
    """A ranked field's cells: output, rank, tolerance, importance, its bootstrap interval,
    partial F-test p-value, share of resamples ranking it first."""
    from cpva_mbs.analysis.tolerance import format_p

    interval = f"[{fixed(f.interval[0], 3)}, {fixed(f.interval[1], 3)}]" if resamples else ""
    return [label, rank, f.field, fixed(f.importance, 3), interval, format_p(f.p_value),
            f"{100 * f.first_share:.0f} %" if resamples else ""]


def sensitivity_rows(mc) -> tuple[list[list[str]], list[str]]:
    """The ranking table's rows (output, rank, tolerance, importance, its bootstrap interval,
    partial F-test p-value, share of resamples ranking it first) and one verdict per output
    (:meth:`~cpva_mbs.analysis.tolerance.Sensitivity.verdict`) of a tolerance study ``mc``."""
    rows, verdicts = [], []
    for name, label in SENSITIVITY_OUTPUTS:
        try:
            sens = mc.sensitivity(name)
        except ValueError as exc:
            verdicts.append(f"No sensitivity of {label}: {exc}.")
            continue
        verdicts.append(f"{label} ranking {sens.verdict()}.")
        rows += [_ranked_row(label, rank, f, sens.resamples) for rank, f in enumerate(sens.fields, 1)]
    return rows, verdicts


def _src_cell(src: dict, key: str, resamples: int) -> str:
    """The SRC of input ``key`` (signed), with its bootstrap interval when resampled; ``""``
    for an input the fit does not have."""
    if key not in src:
        return ""
    b, (lo, hi) = src[key]
    if not resamples:
        return fixed(float(b), 3, sign=True)
    return f"{fixed(float(b), 3, sign=True)} [{fixed(float(lo), 3, sign=True)}, {fixed(float(hi), 3, sign=True)}]"


def moments_rows(mc) -> tuple[list[list[str]], list[str]]:
    """The field-level ranking of a tolerance study ``mc``: the fit on each field's mean and
    spread over the pendula (:meth:`~cpva_mbs.analysis.tolerance.ToleranceStudy.moments`).
    Rows as :func:`sensitivity_rows` plus the SRC of the field's mean and of its spread, each
    with its bootstrap interval; one verdict per output."""
    rows, verdicts = [], []
    for name, label in SENSITIVITY_OUTPUTS:
        try:
            sens = mc.moments().sensitivity(name)
        except ValueError as exc:
            verdicts.append(f"No field-level fit of {label}: {exc}.")
            continue
        verdicts.append(f"{label}, field-level fit: {sens.verdict()}.")
        src = {n: (b, c) for n, b, c in zip(sens.inputs, sens.coefficients, sens.coefficient_intervals)}
        rows += [_ranked_row(label, rank, f, sens.resamples) + [_src_cell(src, f"{part}.{f.field}", sens.resamples)
                                                                for part in ("mean", "spread")]
                 for rank, f in enumerate(sens.fields, 1)]
    return rows, verdicts


def _ranking_blocks(title: str, header: list, rows: list, verdicts: list, note: str) -> list[Block]:
    """A ranking's report blocks: its heading, table, verdicts and the note on its method (none
    without rows or verdicts)."""
    blocks: list[Block] = [("h3", title)] if rows or verdicts else []
    if rows:
        blocks.append(("table", header, rows))
    blocks += [("p", v) for v in verdicts]
    if rows:
        blocks.append(("p", note))
    return blocks


def _sensitivity_note() -> str:
    from cpva_mbs.analysis.tolerance import RESAMPLES

    return ("A linear regression of the output on the standardised inputs (every pendulum's value "
            "of every field): a standardised regression coefficient (SRC) is the output's change, in "
            "standard deviations, per standard deviation of one input. A field's importance is the "
            "root of the sum of its pendula's squared SRCs. Its interval is a basic bootstrap "
            f"interval over {RESAMPLES} resamples of the samples (seed 0); 'partial F-test p' tests whether the "
            "field's inputs add anything to the fit of all the others; 'ranked first in' is the share of the "
            "resamples in which it comes first. The ranking is significant when the regression's "
            "F-test gives p <= 0.05 and the adjusted R^2 is above 0; otherwise the fit explains no "
            "more than noise would (with p inputs and n samples, noise alone averages "
            "R^2 = p / (n - 1)) and the order of the tolerances says nothing.")


MOMENTS_NOTE = (
    "The same regression on two inputs per field: the mean over the pendula of their "
    "deviations (each pendulum's value minus its mean over the samples) and their standard "
    "deviation over the pendula (the spread). The spread carries an effect of how much the "
    "pendula differ from each other, whatever the sign of each deviation (a mistuning "
    "spread), which a linear fit on every pendulum's own value cannot see; and 2 inputs per "
    "field instead of one per pendulum leave the fit far more samples per input. Intervals "
    "and tests as above.")


def _rankings(mc) -> list[Block]:
    """Both rankings: by every pendulum's value, and by each field's mean and spread."""
    srows, verdicts = sensitivity_rows(mc)
    mrows, mverdicts = moments_rows(mc)
    return (_ranking_blocks("Sensitivity ranking", SENSITIVITY_HEADER, srows, verdicts, _sensitivity_note())
            + _ranking_blocks("Field-level ranking: each field's mean and spread over the pendula",
                              SENSITIVITY_HEADER + ["SRC of the mean", "SRC of the spread"], mrows, mverdicts,
                              MOMENTS_NOTE))


# -- the report's sections ---------------------------------------------------------------------
def _samples_csv(mc, nominal: dict, rows: list[dict]) -> str:
    """``monte_carlo.csv``: the nominal row (when complete) and every sample, with its inputs."""
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["sample", "name", "status", "attenuation_percent", "max_swing_deg", *mc.inputs])
    for row in ([nominal] if nominal else []) + rows:
        writer.writerow([row["sample"], row["name"], row["status"], csv_number(row["percent"]),
                         csv_number(row["max_swing_deg"]), *[csv_number(row["inputs"].get(n)) for n in mc.inputs]])
    return buf.getvalue()


def _tolerance_text(t) -> str:
    """One tolerance in words: its field, distribution, sd, limits and whether it is relative."""
    return (f"{t.field}: {t.distribution}" + (f" sd {t.sd:g}" if t.distribution != "uniform" else "")
            + (f" in [{t.limits[0]:g}, {t.limits[1]:g}]" if t.limits else "") + (" (relative)" if t.relative else ""))


def _samples_text(mc, spec, nominal: dict) -> str:
    """The samples, the pendula and their tolerances, and the nominal run's %Att and swing."""
    pendula = len({n.split(".")[1] for n in mc.inputs if n.count(".") >= 2})
    tolerances = "; ".join(_tolerance_text(t) for t in spec.tolerances)
    return (
        f"{mc.samples} samples (seed {spec.seed}), {int(mc.complete.sum())} complete, of {pendula} pendula each with "
        f"its own deviations ({tolerances}). Nominal run (every pendulum split out, no deviation): "
        + (f"%Att {fixed(nominal['percent'], 2)}, largest swing {fixed(nominal['max_swing_deg'], 2)} deg. "
           if nominal else "not complete. ")
        + "Every sample's values are in monte_carlo.csv.")


TABLE_QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def _distribution_cells(v, quantiles: dict) -> list[str]:
    """min, the quantiles, max, mean and sd of the complete samples' values ``v``."""
    if not v.size:
        return [""] * (len(TABLE_QUANTILES) + 4)
    return [fixed(float(v.min()), 3), *[fixed(quantiles[p], 3) for p in TABLE_QUANTILES], fixed(float(v.max()), 3),
            fixed(float(v.mean()), 3), fixed(float(v.std(ddof=1)), 3) if v.size > 1 else ""]


def _quantile_table(mc) -> Block:
    quant = {name: mc.quantiles(TABLE_QUANTILES, name) for name, _ in QUANTITY_LABELS}
    header = ["quantity", "min", *[f"{100 * p:g} %" for p in TABLE_QUANTILES], "max", "mean", "sd"]
    return ("table", header, [[label, *_distribution_cells(mc.values(name), quant[name])]
                              for name, label in QUANTITY_LABELS])


def _yield_blocks(mc, target_percent: float | None) -> list[Block]:
    if target_percent is None:
        return []
    y = mc.yield_fraction(target_percent)
    return [("p", f"Yield: {100 * y:.1f} % of the samples ({int(round(y * mc.samples))} of {mc.samples}) reach "
                  f"%Att >= {target_percent:g} % (a sample that did not complete fails).")]


def monte_carlo_blocks(run, table: StudyTable, files: ReportFiles) -> list[Block]:
    """Report sections of a Monte-Carlo tolerance study: the nominal run, the distribution of
    %Att and of the largest swing (quantiles), the yield against the target, the samples' speed
    warnings (how many, the worst departure), the tolerances ranked by their standardised
    regression coefficients with their intervals and tests, ``monte_carlo.csv`` and the figure."""
    spec = run.study.monte_carlo
    blocks: list[Block] = [("h2", "Tolerances by Monte-Carlo")]
    mc, nominal, rows = monte_carlo_study(run, table)
    if mc is None:
        return blocks + [("p", "No sample was run.")]
    files.text("monte_carlo_csv", "monte_carlo.csv", _samples_csv(mc, nominal, rows))
    blocks += [("p", _samples_text(mc, spec, nominal)), _quantile_table(mc), *_yield_blocks(mc, spec.target_percent),
               ("p", capitalised(monte_carlo_speed_text(run, nominal, rows)) + ".")]
    blocks += _rankings(mc)
    if files.figures and int(mc.complete.sum()):
        blocks.append(files.figure("monte_carlo", mc.plot(spec.target_percent), "monte_carlo",
                                   "%Att and largest swing over the samples; tolerances ranked"))
    return blocks


# -- the command's lines -----------------------------------------------------------------------
TEXT_QUANTILES = (0.05, 0.5, 0.95)


def _quantile_lines(mc) -> list[str]:
    lines = []
    for name, label in QUANTITY_LABELS:
        v = mc.values(name)
        if not v.size:
            lines.append(f"{label}: no complete sample")
            continue
        quant = mc.quantiles(TEXT_QUANTILES, name)
        middle = ", ".join(f"{100 * p:g} % {quant[p]:.3f}" for p in TEXT_QUANTILES)
        lines.append(f"{label}: min {v.min():.3f}, {middle}, max {v.max():.3f}")
    return lines


RANKING_HEAD = (f"{'output':<14} {'rank':>4}  {'tolerance':<18} {'importance':>10}  {'95 % interval':<17} "
                f"{'p':>8} {'first':>6}")


def _ranking_line(r: list) -> str:
    return f"{r[0]:<14} {r[1]:>4}  {r[2]:<18} {r[3]:>10}  {r[4]:<17} {r[5]:>8} {r[6]:>6}"


def _ranking_lines(mc) -> list[str]:
    """Both rankings as aligned columns, each followed by its verdicts."""
    srows, verdicts = sensitivity_rows(mc)
    lines = ["ranking by every pendulum's value:", RANKING_HEAD, *map(_ranking_line, srows)] if srows else []
    lines += verdicts
    mrows, mverdicts = moments_rows(mc)
    if mrows:
        lines += ["ranking by each field's mean and spread over the pendula (SRC [95 % interval]):",
                  RANKING_HEAD + f"  {'mean':<24} spread", *[_ranking_line(r) + f"  {r[7]:<24} {r[8]}" for r in mrows]]
    return lines + mverdicts


def monte_carlo_text(run) -> str:
    """What ``cpva-mbs study`` prints for a Monte-Carlo study: the samples, the nominal run, the
    yield, the samples' speed warnings (:func:`speed_warning_text`), the quantiles of %Att and
    of the largest swing, and each output's rankings (by every pendulum's value, and by each
    field's mean and spread over the pendula) with their intervals and verdicts (the report
    has every sample; ``monte_carlo.csv`` their values)."""
    spec = run.study.monte_carlo
    mc, nominal, rows = monte_carlo_study(run)
    if mc is None:
        return "no Monte-Carlo sample was run"
    n_ok = int(mc.complete.sum())
    lines = [f"{mc.samples} samples (seed {spec.seed}), {n_ok} complete, {mc.samples - n_ok} not; nominal %Att "
             + (f"{nominal['percent']:.2f} %" if nominal and nominal.get("percent") is not None else "not complete")]
    if spec.target_percent is not None:
        y = mc.yield_fraction(spec.target_percent)
        lines.append(f"yield: {100 * y:.1f} % ({int(round(y * mc.samples))} of {mc.samples}) reach %Att >= "
                     f"{spec.target_percent:g} % (a sample that did not complete fails)")
    lines.append(monte_carlo_speed_text(run, nominal, rows))
    return "\n".join(lines + _quantile_lines(mc) + _ranking_lines(mc))
