"""The report sections of an attenuation study: %Att per case beside the paper's, the warnings,
the roller contact and the comparison figures (:func:`attenuation_blocks`)."""
from __future__ import annotations

import math

from cpva_mbs.analysis.attenuation import marked_percent
from cpva_mbs.workflows.studies.cells import fixed
from cpva_mbs.workflows.studies.paper_tables import index_text, plot_comparison, tuning_blocks
from cpva_mbs.workflows.studies.render import Block, ReportFiles
from cpva_mbs.workflows.studies.spec import slug
from cpva_mbs.workflows.studies.table import StudyTable


def swing_limits_deg(run) -> dict[str, float | None]:
    """Case name -> the smallest swing limit of its absorber groups whose swing is an angle
    (``swing_unit == "rad"``), deg; None when nothing stops them. Each case's own limit, from
    its model (a summary written by another version of the package may hold another)."""
    limits = {}
    for case in run.study.cases:
        found = [g.swing_limit() for g in case.spec.absorbers if g.swing_unit == "rad"]
        found = [x for x in found if x is not None]
        limits[case.name] = math.degrees(min(found)) if found else None
    return limits


def _attenuation_row(r: dict, orders: tuple[str, ...], limit_deg: float | None) -> list[str]:
    """A case's row of the attenuation table (an unfinished case: its status only)."""
    if r["status"] != "complete":
        return [r["name"], r["label"], r["status"], fixed(r["paper_percent"], 0), "", *[""] * len(orders), "", "", ""]
    diff = r["percent"] - r["paper_percent"] if None not in (r["paper_percent"], r["percent"]) else None
    return [r["name"], r["label"], marked_percent(r["percent"], r["window_inside_ramp"], unit=""),
            fixed(r["paper_percent"], 0), fixed(diff, 1, sign=True), *[fixed(r["orderwise"].get(o), 2) for o in orders],
            fixed(r["max_swing_deg"], 2), fixed(limit_deg, 2) if limit_deg is not None else "none",
            "cached" if r["cached"] else fixed(r["wall_time_s"], 1)]


ATTENUATION_NOTE = (
    "Order columns: order-wise attenuation 100 (1 - A_with / A_without) of the rotor "
    "acceleration at each excitation order, %. Max swing: the largest pendulum swing "
    "over the steady window. Swing limit: the smallest of the case's absorber groups' own "
    "limits (a four-bar's usable range, a slot end; 'none': nothing stops a point mass). Wall: the case's "
    "solver time (its baseline not included).")


def _attenuation_table(run, table: StudyTable) -> list[Block]:
    header = ["case", "model", "%Att", "paper %Att", "difference", *[f"order {o}" for o in table.orders],
              "max swing [deg]", "swing limit [deg]", "wall [s]"]
    limits = swing_limits_deg(run)
    rows = [_attenuation_row(r, table.orders, limits.get(r["name"])) for r in table.rows]
    return [("h2", "Attenuation"), ("table", header, rows), ("p", ATTENUATION_NOTE)]


NOTED = (("Swing warnings", "swing_warning"),  # a whirling pendulum's %Att describes no absorber
         ("Speed warnings", "speed_warning"),  # a run off its nominal speed is not at its operating point
         ("Where ours and the paper's differ", "note"))
"""(heading, row key) of the notes listed per case under the table, never a silent number."""


def _notes(table: StudyTable) -> list[Block]:
    blocks: list[Block] = []
    for title, key in NOTED:
        noted = [f"{r['name']}: {r[key]}." for r in table.rows if r.get(key)]
        if noted:
            blocks += [("h3", title), ("list", noted)]
    return blocks


def _handover_text(contact: dict) -> str:
    """The contact model(s) a case ran with, and when and why it was handed over."""
    used = contact.get("model_used")
    used = ", ".join(used) if isinstance(used, list) else (used or "")
    handover = contact.get("handover")
    if handover:
        used += f" (handed over at {handover.get('time_s', float('nan')):.3g} s: {handover.get('condition')})"
    return used


def _contact_row(name: str, c: dict) -> list[str]:
    """A case's roller-contact row (um, N, -, mm/s) from its ``contact_summary``."""
    per = list(c.get("rollers", {}).values())
    return [name, _handover_text(c), fixed(c["max_penetration_m"] * 1e6, 3),
            fixed(min(p.get("min_normal_force_n", float("nan")) for p in per), 1) if per else "",
            fixed(max(p["max_normal_force_n"] for p in per), 1) if per else "",
            fixed(c.get("max_friction_use", float("nan")), 4), fixed(c.get("max_slot_travel", float("nan")), 3),
            fixed(c["max_slip_velocity_m_s"] * 1e3, 3), "yes" if c["lift_off"] else "no"]


CONTACT_HEADER = ["case", "contact model", "max penetration [um]", "min normal force [N]", "max normal force [N]",
                  "max friction use", "max slot travel", "max slip speed after ramp [mm/s]", "lift-off"]

CONTACT_NOTE = (
    "Per roller of one real pendulum. Rolling model: forces recovered from the motion "
    "(penetration = the contact law's deflection under that force, slip 0 by "
    "construction); friction use = max |F_t| / (mu_s F_n), slot travel = the largest "
    "fraction of the way to a slot end (1 = at the end cap). Penalty model: the Choi "
    "law's penetration into the outer edge; a normal force <= 0 after the excitation "
    "ramp is a lift-off.")


def _contact_blocks(table: StudyTable) -> list[Block]:
    """The roller-contact table of the cases with a contact summary (nothing without)."""
    rows = [_contact_row(r["name"], r["contact"]) for r in table.rows if r["contact"]]
    if not rows:
        return []
    return [("h2", "Roller contact"), ("table", CONTACT_HEADER, rows), ("p", CONTACT_NOTE)]


def _comparison_blocks(run, files: ReportFiles) -> list[Block]:
    """One figure per comparison title the complete cases name (nothing without figures)."""
    groups: dict[str, list[tuple[str, dict]]] = {}
    for name, s in run.summaries.items():
        if s.get("status") != "complete":
            continue
        for title in s.get("figures", []) or []:
            groups.setdefault(title, []).append((s.get("label", name), s))
    if not (files.figures and groups):
        return []
    blocks: list[Block] = [("h2", "Time histories and spectra")]
    for title, members in groups.items():
        fig = plot_comparison(title, members, files.out / "cases")
        blocks.append(files.figure(f"figure:{title}", fig, slug(title), title))
    return blocks


def attenuation_blocks(run, table: StudyTable, files: ReportFiles) -> list[Block]:
    """Report sections of an attenuation study: how the index is computed, the attenuation
    table, the cases' warnings and notes, the paper's CS cases beside their tuned variants,
    the bar chart, the roller contact and the comparison figures."""
    blocks: list[Block] = [("p", index_text(table))]
    blocks += _attenuation_table(run, table)
    blocks += _notes(table)
    blocks += tuning_blocks(run.summaries)
    if files.figures and any(r["status"] == "complete" for r in table.rows):
        blocks.append(files.figure("attenuation_bars", table.plot(title=run.study.title), "attenuation",
                                   "%Att per case, ours beside the paper's."))
    blocks += _contact_blocks(table)
    blocks += _comparison_blocks(run, files)
    return blocks
