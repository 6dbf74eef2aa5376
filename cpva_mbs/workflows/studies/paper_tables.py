"""The parts of a study report that set ours beside the papers': the attenuation index of the
morphology paper (its eq. 9), its CS cases beside their variants with slots sized with the
rollers, its Figs 13-18, and the start-up paper's metrics per phase (its Tables 3, 5 and 7).

Everything here reads the case summaries and curves the runner wrote; nothing recomputes
physics.
"""
from __future__ import annotations

import math
from pathlib import Path

from cpva_mbs.modelfile.loader import morphology_class
from cpva_mbs.workflows.studies.cells import fixed
from cpva_mbs.workflows.studies.render import Block, ReportFiles
from cpva_mbs.workflows.studies.spec import slug
from cpva_mbs.workflows.studies.table import StudyTable

TUNED_SUFFIX = "_tuned"
"""A case named ``X_tuned`` is the variant of case ``X`` whose slots are sized with the rollers."""

SLOT_LIMIT_KIND = "slot_end"
"""The :attr:`~cpva_mbs.components.morphologies.AbsorberGroup.limit_kind` of a group whose pendula roll in
slots (the paper's CS groups): the groups whose slot radius a tuned variant resizes."""


def _curves(cases_dir: Path, summary: dict) -> Path:
    """The runner's decimated curves of a case (``<slug>_curves.npz`` in ``cases_dir``)."""
    return cases_dir / f"{slug(summary['name'])}_curves.npz"


def plot_comparison(title: str, members: list[tuple[str, dict]], cases_dir: Path):
    """A figure in the style of the paper's Figs 13-18 from the runner's ``_curves.npz`` files
    of ``members`` (``(label, summary)``): :func:`cpva_mbs.plots.study.plot_comparison`."""
    from cpva_mbs.plots.study import plot_comparison as draw

    return draw(title, [(label, summary, _curves(cases_dir, summary)) for label, summary in members])


def plot_startup_comparison(members: list[tuple[str, dict]], cases_dir: Path, title: str | None = None):
    """Start-ups compared from the runner's ``_curves.npz`` files of ``members``
    (``(label, summary)``): :func:`cpva_mbs.plots.study.plot_startup_comparison`."""
    from cpva_mbs.plots.study import plot_startup_comparison as draw

    return draw([(label, summary, _curves(cases_dir, summary)) for label, summary in members], title)


# -- the attenuation index -----------------------------------------------------------------------
def _window_phrase(row: dict) -> str:
    """Where the index's window starts, and whether values are comparable with the paper's."""
    if not row.get("window_inside_ramp"):
        return "band; here the window starts after the ramp's transient (e.g. "
    return ("band; here (a quick run) the window starts INSIDE the excitation ramp, where the response is still a "
            "transient, so the values marked 'window inside the ramp' are not comparable with the paper's (e.g. ")


def index_text(table: StudyTable) -> str:
    """How the attenuation index is computed (the paper's eq. 9) and the window, band and bins
    of the first complete case (s, orders); ``""`` without a complete case."""
    done = [r for r in table.rows if r["status"] == "complete"]
    if not done:
        return ""
    r = done[0]
    window = r.get("window_s") or [float("nan")] * 2
    band = r.get("band_orders") or [0, float("nan")]
    return (
        "The index is the paper's eq. 9, %Att = (sum A_without - sum A_with) / sum A_without x 100, over the "
        "amplitudes of the rotor's angular acceleration spectrum. The paper states neither the window nor the "
        + _window_phrase(r)
        + f"{window[0]:.2f}-{window[1]:.2f} s for "
        f"{r['name']}) and is trimmed to whole periods of the base order, the band is orders (0, {band[1]:g}] "
        "(4 x the highest excitation order, which includes the 2nd/4th-order harmonics circular pendula "
        f"generate), and the sum runs over the {r.get('bins') or 'harmonics'} of the base order. The reference "
        "run is the rotor with the absorbers removed, same excitation and step. Differences from the paper's "
        "values come from these choices and from parameters it does not give (roller sizes), not from a "
        "changed definition.")


# -- CS cases beside their variants with slots sized with the rollers --------------------------
def _in_slots(design: dict) -> bool:
    """Whether a group of a summary's ``absorber_design`` rolls in slots (its registered
    class's limit is a slot end); False for a morphology not registered."""
    cls = morphology_class(design.get("morphology"))
    return cls is not None and cls.limit_kind == SLOT_LIMIT_KIND


def _slot_groups(summary: dict) -> list[dict]:
    """The groups in slots of a case summary's ``absorber_design``: linear order, target and
    error (order - target)."""
    out = []
    for d in summary.get("absorber_design") or []:
        if not _in_slots(d):
            continue
        n, target = d.get("linear_order"), d.get("target_order")
        error = n - target if n is not None and target is not None else None
        out.append({"linear_order": n, "target_order": target, "error": error})
    return out


def _side(name: str, summary: dict) -> dict:
    """One side of a tuning pair: the case's name, status, %Att (None unless complete) and groups."""
    complete = summary.get("status") == "complete"
    return {"name": name, "status": summary.get("status", "?"),
            "percent": summary.get("attenuation_percent") if complete else None, "groups": _slot_groups(summary)}


def tuning_pairs(summaries: dict[str, dict]) -> list[dict]:
    """Paper-faithful CS cases beside their variants with slots sized with the rollers.

    A case ``X`` and a case ``X_tuned`` (:data:`TUNED_SUFFIX`) form a pair when both have
    groups in slots (:data:`SLOT_LIMIT_KIND`) in their summaries' ``absorber_design``.

    Returns
    -------
    list of dict
        In the summaries' order: ``case`` (X), and ``paper`` / ``tuned``, each with ``name``,
        ``status``, ``percent`` (%Att or None) and ``groups`` (list of ``linear_order``,
        ``target_order`` and ``error = linear_order - target_order``, one per group in slots).
    """
    pairs = []
    for name, s in summaries.items():
        tuned = summaries.get(name + TUNED_SUFFIX)
        if name.endswith(TUNED_SUFFIX) or tuned is None:
            continue
        sides = {"paper": _side(name, s), "tuned": _side(name + TUNED_SUFFIX, tuned)}
        if sides["paper"]["groups"] or sides["tuned"]["groups"]:
            pairs.append({"case": name, **sides})
    return pairs


def _orders_cell(side: dict) -> str:
    return ", ".join(fixed(g["linear_order"], 4) or "?" for g in side["groups"])


def _errors_cell(side: dict) -> str:
    return ", ".join(fixed(g["error"], 4, sign=True) or "?" for g in side["groups"])


def _percent_cell(side: dict) -> str:
    return fixed(side["percent"], 2) if side["percent"] is not None else side["status"]


def _pair_row(pair: dict) -> list[str]:
    a, b = pair["paper"], pair["tuned"]
    change = b["percent"] - a["percent"] if a["percent"] is not None and b["percent"] is not None else None
    return [pair["case"], _orders_cell(a), _errors_cell(a), _percent_cell(a), _orders_cell(b), _errors_cell(b),
            _percent_cell(b), fixed(change, 1, sign=True)]


TUNING_HEADER = ["case", "CS orders, paper's slots", "error vs target", "%Att", "CS orders, tuned slots",
                 "error vs target", "%Att", "change [%Att]"]

TUNING_NOTE = (
    "The paper's CS pendula reuse the T slots (Table 2), so the rollers' translation and spin "
    "detune them. Each paper-faithful CS case (slot path radius l' of the T row) beside its "
    f"'{TUNED_SUFFIX}' variant, whose l' is solved so that body, roller translation and spin "
    "together have the target order, every other T field kept. Orders: the linear order of each "
    "roller-slot group (rollers rolling without slip), in the model's group order; error: order "
    "minus the target, the excitation order nearest to it. Change: tuned minus paper-faithful %Att.")


def tuning_blocks(summaries: dict[str, dict]) -> list[Block]:
    """The report's table of :func:`tuning_pairs` (nothing without pairs)."""
    pairs = tuning_pairs(summaries)
    if not pairs:
        return []
    return [("h2", "Slots sized with the rollers"), ("table", TUNING_HEADER, [_pair_row(p) for p in pairs]),
            ("p", TUNING_NOTE)]


# -- the start-up paper's metrics --------------------------------------------------------------
STARTUP_METRICS = ("a_A1max", "a_A2max", "gamma_A", "a_B1max_O2", "a_B2max_O2", "gamma_B", "a_C1ave_O2",
                   "a_C2ave_O2", "gamma_C")
STARTUP_EXTREMES = tuple(f"max_dmf_angle_{p}_pi" for p in "ABC") + tuple(
    f"speed_pp_{w}_{p}_rpm" for w in ("primary", "secondary") for p in "ABC")


def _phase_text(bounds) -> str:
    """How the phases were set: the study's ``phases`` option (s), else detected."""
    if bounds:
        return (f"Phases (given): A 0-{bounds[0]:g} s, B {bounds[0]:g}-{bounds[1]:g} s, "
                f"C after {bounds[1]:g} s. ")
    return ("Phases (detected): A from the start to the starter's disengagement, B until the "
            "idle speed settles (within 1 %), C the idle after it. ")


def _metric_cell(key: str, ours, paper) -> str:
    """Our value of a start-up metric, the paper's in parentheses where given (3 decimals for
    a ratio gamma and an angle in pi rad, else 1)."""
    digits = 3 if ("gamma" in key or key.endswith("_pi")) else 1
    return fixed(ours, digits) + (f" ({fixed(paper, digits)})" if paper is not None else "")


def _metric_row(r: dict, keys: list[str]) -> list[str]:
    if r["status"] != "complete":
        return [r["name"], r["status"], *[""] * len(keys)]
    return [r["name"], "complete", *[_metric_cell(k, r["metrics"].get(k), r["paper_values"].get(k)) for k in keys]]


def _metric_tables(table: StudyTable) -> list[Block]:
    """A table per group of metrics (the paper's metrics, its extremes) that the runs give."""
    blocks: list[Block] = []
    for title, keys in (("Start-up metrics", STARTUP_METRICS), ("DMF angle and speed fluctuation", STARTUP_EXTREMES)):
        keys = [k for k in keys if k in table.metrics]
        if keys:
            blocks += [("h2", title), ("table", ["case", "status", *keys], [_metric_row(r, keys) for r in table.rows])]
    return blocks


def _swing_table(run, table: StudyTable) -> list[Block]:
    """The largest pendulum swing per phase (deg) of each complete case with pendula."""
    found = [(r["name"], run.summaries[r["name"]].get("absorbers") or {}) for r in table.rows
             if r["status"] == "complete"]
    found = [(n, a) for n, a in found if a.get("max_swing_rad")]
    if not found:
        return []
    rows = [[n, *[fixed(math.degrees(max(a["max_swing_rad"][p])), 2) for p in "ABC"]] for n, a in found]
    return [("h2", "Pendula during the start-up"),
            ("table", ["case", "max swing A [deg]", "max swing B [deg]", "max swing C [deg]"], rows)]


STARTUP_INTRO = (
    "a_*1 primary, a_*2 secondary flywheel angular acceleration "
    "[rad/s^2]: A the maximum, B the maximum of the 2nd-order amplitude, C its average; "
    "gamma = (primary - secondary) / primary (attenuation degree). DMF angle in units of pi rad; speed "
    "fluctuation peak-to-valley, rpm.")


def startup_blocks(run, table: StudyTable, files: ReportFiles) -> list[Block]:
    """Report sections of a start-up study: the paper's metrics and extremes per phase, ours
    beside the paper's where the study file gives them, and overlaid histories."""
    blocks: list[Block] = [("p", _phase_text(run.study.options.get("phases")) + STARTUP_INTRO)]
    blocks += _metric_tables(table)
    blocks.append(("p", "In parentheses: the paper's value, where the study file gives it."))
    blocks += _swing_table(run, table)
    done = [(r["label"], run.summaries[r["name"]]) for r in table.rows if r["status"] == "complete"]
    if files.figures and done:
        fig = plot_startup_comparison(done, files.out / "cases", title=run.study.title)
        blocks.append(files.figure("startup_figure", fig, "startup",
                                   "Speeds, DMF angle and 2nd-order secondary acceleration"))
    return blocks
