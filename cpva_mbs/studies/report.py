"""The study report: Markdown and HTML (PNG figures embedded), a CSV of every case, figures.

Everything here reads the files :func:`cpva_mbs.studies.runner.run_study` wrote (the case
summaries and their decimated curves); nothing recomputes physics.
"""
from __future__ import annotations

import base64
import csv
import datetime as _dt
import functools
import html
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import jinja2
import numpy as np

from cpva_mbs.version import __version__
from cpva_mbs.analysis.attenuation import marked_percent
from cpva_mbs.fileio import atomic_open, write_text
from cpva_mbs.studies.spec import slug

TUNED_SUFFIX = "_tuned"
"""A case named ``X_tuned`` is the variant of case ``X`` whose slots are sized with the rollers."""


@dataclass
class StudyTable:
    """One row per case: what the report tabulates and plots.

    Attributes
    ----------
    rows : list of dict
        ``name, label, status, percent, paper_percent, orderwise (order -> %),
        max_swing_deg, wall_time_s, values (swept field -> value), error, note, contact``.
    swept_fields : tuple of str
    orders : list of str
        Every excitation order seen, as the order-wise columns.
    """

    rows: list[dict]
    swept_fields: tuple[str, ...] = ()
    orders: tuple[str, ...] = ()
    metrics: tuple[str, ...] = ()

    @classmethod
    def from_summaries(cls, summaries: dict[str, dict], swept_fields=()) -> "StudyTable":
        rows, orders, metrics = [], [], []
        for name, s in summaries.items():
            ow = s.get("orderwise_percent", {}) or {}
            for o in ow:
                if o not in orders:
                    orders.append(o)
            out = s.get("values_out", {}) or {}
            for k in out:
                if k not in metrics:
                    metrics.append(k)
            swing = s.get("max_swing_rad")
            if swing is None and isinstance(s.get("absorbers"), dict) and "max_swing_deg" in s["absorbers"]:
                swing = math.radians(s["absorbers"]["max_swing_deg"])
            rows.append({
                "name": name,
                "label": s.get("label", name),
                "status": s.get("status", "?"),
                "percent": s.get("attenuation_percent"),
                "paper_percent": s.get("paper_percent"),
                "window_inside_ramp": bool(s.get("window_inside_ramp")),
                "swing_warning": s.get("swing_warning"),
                "speed_warning": s.get("speed_warning"),
                "orderwise": ow,
                "max_swing_deg": math.degrees(swing) if isinstance(swing, (int, float)) else None,
                "wall_time_s": s.get("case_wall_time_s") if s.get("case_wall_time_s") is not None else s.get("wall_time_s"),
                "cached": bool(s.get("case_cached")),
                "values": s.get("values", {}) or {},
                "error": s.get("error"),
                "note": s.get("paper_note"),
                "contact": s.get("contact_summary"),
                "window_s": s.get("window_s"),
                "band_orders": s.get("band_orders"),
                "bins": s.get("bins"),
                "step_s": s.get("step_s"),
                "solver": s.get("solver"),
                "figures": s.get("figures", []),
                "metrics": out,
                "paper_values": s.get("paper_values", {}) or {},
            })
        orders.sort(key=float)
        return cls(rows, tuple(swept_fields), tuple(orders), tuple(metrics))

    def to_csv(self, path: str | Path) -> Path:
        """All rows as CSV (%, deg, s), written atomically."""
        path = Path(path)
        attenuation = any(r["percent"] is not None for r in self.rows) or not self.metrics
        paper_keys = [k for k in self.metrics if any(k in r["paper_values"] for r in self.rows)]
        header = ["name", "label", "status", *self.swept_fields]
        if attenuation:
            header += ["attenuation_percent", "paper_percent", *[f"orderwise_percent_order_{o}" for o in self.orders]]
        header += [*self.metrics, *[f"paper_{k}" for k in paper_keys], "max_swing_deg", "wall_time_s", "error"]
        buf = io.StringIO()
        writer = csv.writer(buf)
        writer.writerow(header)
        for r in self.rows:
            row = [r["name"], r["label"], r["status"], *[r["values"].get(f) for f in self.swept_fields]]
            if attenuation:
                row += [_num(r["percent"]), _num(r["paper_percent"]), *[_num(r["orderwise"].get(o)) for o in self.orders]]
            row += [*[_num(r["metrics"].get(k)) for k in self.metrics],
                    *[_num(r["paper_values"].get(k)) for k in paper_keys],
                    _num(r["max_swing_deg"]), _num(r["wall_time_s"]), r["error"] or ""]
            writer.writerow(row)
        return write_text(path, buf.getvalue())

    def plot(self, title: str | None = None):
        """Bar chart of %Att per case, ours beside the paper's where it gives one; ``title``
        names the study."""
        from cpva_mbs.plots.study import plot_study_attenuation

        return plot_study_attenuation(self, title)

    def plot_sweep(self, title: str | None = None):
        """%Att over the swept fields: a line per excitation order over one field, a heat map
        over two; ``title`` names the study. ``None`` for other sweeps."""
        from cpva_mbs.plots.study import plot_study_sweep

        return plot_study_sweep(self, title)


def _cs_orders(summary: dict) -> list[dict]:
    """The roller-slot groups of a case summary's ``absorber_design``: linear order, target and
    error (order - target)."""
    out = []
    for d in summary.get("absorber_design") or []:
        if d.get("morphology") != "roller_slot":
            continue
        n, target = d.get("linear_order"), d.get("target_order")
        error = n - target if n is not None and target is not None else None
        out.append({"linear_order": n, "target_order": target, "error": error})
    return out


def tuning_pairs(summaries: dict[str, dict]) -> list[dict]:
    """Paper-faithful CS cases beside their variants with slots sized with the rollers.

    A case ``X`` and a case ``X_tuned`` (:data:`TUNED_SUFFIX`) form a pair when both have
    roller-slot groups in their summaries' ``absorber_design``.

    Returns
    -------
    list of dict
        In the summaries' order: ``case`` (X), and ``paper`` / ``tuned``, each with ``name``,
        ``status``, ``percent`` (%Att or None) and ``groups`` (list of ``linear_order``,
        ``target_order`` and ``error = linear_order - target_order``, one per roller-slot group).
    """
    pairs = []
    for name, s in summaries.items():
        tuned = summaries.get(name + TUNED_SUFFIX)
        if name.endswith(TUNED_SUFFIX) or tuned is None:
            continue
        sides = {}
        for key, summary, case in (("paper", s, name), ("tuned", tuned, name + TUNED_SUFFIX)):
            sides[key] = {"name": case, "status": summary.get("status", "?"),
                          "percent": summary.get("attenuation_percent") if summary.get("status") == "complete" else None,
                          "groups": _cs_orders(summary)}
        if not (sides["paper"]["groups"] or sides["tuned"]["groups"]):
            continue
        pairs.append({"case": name, **sides})
    return pairs


def _tuning_blocks(summaries: dict[str, dict]) -> list[tuple]:
    """The report's table of :func:`tuning_pairs` (nothing without pairs)."""
    pairs = tuning_pairs(summaries)
    if not pairs:
        return []

    def orders(side):
        return ", ".join(_f(g["linear_order"], 4) or "?" for g in side["groups"])

    def errors(side):
        return ", ".join(_f(g["error"], 4, sign=True) or "?" for g in side["groups"])

    def percent(side):
        return _f(side["percent"], 2) if side["percent"] is not None else side["status"]

    rows = []
    for p in pairs:
        a, b = p["paper"], p["tuned"]
        change = b["percent"] - a["percent"] if a["percent"] is not None and b["percent"] is not None else None
        rows.append([p["case"], orders(a), errors(a), percent(a), orders(b), errors(b), percent(b),
                     _f(change, 1, sign=True)])
    header = ["case", "CS orders, paper's slots", "error vs target", "%Att", "CS orders, tuned slots",
              "error vs target", "%Att", "change [%Att]"]
    return [
        ("h2", "Slots sized with the rollers"),
        ("table", header, rows),
        ("p", "The paper's CS pendula reuse the T slots (Table 2), so the rollers' translation and spin "
              "detune them. Each paper-faithful CS case (slot path radius l' of the T row) beside its "
              f"'{TUNED_SUFFIX}' variant, whose l' is solved so that body, roller translation and spin "
              "together have the target order, every other T field kept. Orders: the linear order of each "
              "roller-slot group (rollers rolling without slip), in the model's group order; error: order "
              "minus the target, the excitation order nearest to it. Change: tuned minus paper-faithful %Att."),
    ]


def _num(value) -> str:
    return "" if value is None or (isinstance(value, float) and not math.isfinite(value)) else f"{value:.6g}"


def plot_comparison(title: str, members: list[tuple[str, dict]], cases_dir: Path):
    """A figure in the style of the paper's Figs 13-18 from the runner's ``_curves.npz`` files
    of ``members`` (``(label, summary)``): :func:`cpva_mbs.plots.study.plot_comparison`."""
    from cpva_mbs.plots.study import plot_comparison as draw

    return draw(title, [(label, summary, cases_dir / f"{slug(summary['name'])}_curves.npz")
                        for label, summary in members])


def _attenuation_blocks(run, table: "StudyTable", out: Path, fig_dir: Path, files: dict, figures: bool, plt) -> list:
    """Report sections of an attenuation study."""
    blocks: list[tuple] = []
    n_ok = sum(1 for r in table.rows if r["status"] == "complete")
    blocks.append(("p", _index_text(table)))

    blocks.append(("h2", "Attenuation"))
    header = ["case", "model", "%Att", "paper %Att", "difference", *[f"order {o}" for o in table.orders],
              "max swing [deg]", "swing limit [deg]", "wall [s]"]
    rows = []
    limits = {}  # each case's own limit, from its model (a summary written by older code may hold another)
    for case in run.study.cases:
        found = [g.swing_limit() for g in case.spec.absorbers if g.morphology != "roller_path"]
        found = [x for x in found if x is not None]
        limits[case.name] = math.degrees(min(found)) if found else None
    for r in table.rows:
        if r["status"] != "complete":
            rows.append([r["name"], r["label"], r["status"], _f(r["paper_percent"], 0), "", *[""] * len(table.orders),
                         "", "", ""])
            continue
        diff = r["percent"] - r["paper_percent"] if None not in (r["paper_percent"], r["percent"]) else None
        rows.append([r["name"], r["label"], marked_percent(r["percent"], r["window_inside_ramp"], unit=""),
                     _f(r["paper_percent"], 0), _f(diff, 1, sign=True),
                     *[_f(r["orderwise"].get(o), 2) for o in table.orders], _f(r["max_swing_deg"], 2),
                     _f(limits[r["name"]], 2) if limits.get(r["name"]) is not None else "none",
                     "cached" if r["cached"] else _f(r["wall_time_s"], 1)])
    blocks.append(("table", header, rows))
    blocks.append(("p", "Order columns: order-wise attenuation 100 (1 - A_with / A_without) of the rotor "
                        "acceleration at each excitation order, %. Max swing: the largest pendulum swing "
                        "over the steady window. Swing limit: the smallest of the case's absorber groups' own "
                        "limits (a four-bar's usable range, a slot end; 'none': nothing stops a point mass). Wall: the case's solver time (its baseline not included)."))
    warned = [(r["name"], r["swing_warning"]) for r in table.rows if r.get("swing_warning")]
    if warned:  # a whirling pendulum's %Att describes no absorber: never a silent number
        blocks.append(("h3", "Swing warnings"))
        blocks.append(("list", [f"{n}: {t}." for n, t in warned]))
    speeds = [(r["name"], r["speed_warning"]) for r in table.rows if r.get("speed_warning")]
    if speeds:  # a run off its nominal speed is not at the operating point its model names
        blocks.append(("h3", "Speed warnings"))
        blocks.append(("list", [f"{n}: {t}." for n, t in speeds]))
    notes = [(r["name"], r["note"]) for r in table.rows if r["note"]]
    if notes:
        blocks.append(("h3", "Where ours and the paper's differ"))
        blocks.append(("list", [f"{n}: {t}." for n, t in notes]))
    blocks += _tuning_blocks(run.summaries)
    if figures and n_ok:
        fig = table.plot(title=run.study.title)
        files["attenuation_bars"] = _save(fig, fig_dir / "attenuation.png", plt)
        blocks.append(("img", files["attenuation_bars"], "%Att per case, ours beside the paper's."))

    contact_rows = []
    for r in table.rows:
        c = r["contact"]
        if c:
            per = list(c.get("rollers", {}).values())
            used = c.get("model_used")
            used = ", ".join(used) if isinstance(used, list) else (used or "")
            if c.get("handover"):
                used += f" (handed over at {c['handover'].get('time_s', float('nan')):.3g} s: {c['handover'].get('condition')})"
            contact_rows.append([r["name"], used, _f(c["max_penetration_m"] * 1e6, 3),
                                 _f(min(p.get("min_normal_force_n", float("nan")) for p in per), 1) if per else "",
                                 _f(max(p["max_normal_force_n"] for p in per), 1) if per else "",
                                 _f(c.get("max_friction_use", float("nan")), 4),
                                 _f(c.get("max_slot_travel", float("nan")), 3),
                                 _f(c["max_slip_velocity_m_s"] * 1e3, 3), "yes" if c["lift_off"] else "no"])
    if contact_rows:
        blocks.append(("h2", "Roller contact"))
        blocks.append(("table", ["case", "contact model", "max penetration [um]", "min normal force [N]",
                                 "max normal force [N]", "max friction use", "max slot travel",
                                 "max slip speed after ramp [mm/s]", "lift-off"], contact_rows))
        blocks.append(("p", "Per roller of one real pendulum. Rolling model: forces recovered from the motion "
                            "(penetration = the contact law's deflection under that force, slip 0 by "
                            "construction); friction use = max |F_t| / (mu_s F_n), slot travel = the largest "
                            "fraction of the way to a slot end (1 = at the end cap). Penalty model: the Choi "
                            "law's penetration into the outer edge; a normal force <= 0 after the excitation "
                            "ramp is a lift-off."))

    groups: dict[str, list[tuple[str, dict]]] = {}
    for name, s in run.summaries.items():
        if s.get("status") != "complete":
            continue
        for title in s.get("figures", []) or []:
            groups.setdefault(title, []).append((s.get("label", name), s))
    if figures and groups:
        blocks.append(("h2", "Time histories and spectra"))
        for title, members in groups.items():
            fig = plot_comparison(title, members, out / "cases")
            path = _save(fig, fig_dir / f"{slug(title)}.png", plt)
            files[f"figure:{title}"] = path
            blocks.append(("img", path, title))

    return blocks


def map_rows(run) -> list[dict]:
    """One row per map case (:meth:`cpva_mbs.analysis.operating_map.OperatingMap.from_rows`)
    from the case summaries; a run stopped by a slot end or a four-bar's range is
    ``"saturated"``, any other unfinished case ``"failed"``."""
    from cpva_mbs.studies.spec import MAP_LOAD_FIELD, MAP_SPEED_FIELD

    limits = {}
    for case in run.study.cases:  # the models know their limits; a stopped run has no summary of them
        found = [g.swing_limit() for g in case.spec.absorbers]
        found = [x for x in found if x is not None]
        limits[case.name] = min(found) if found else None
    rows = []
    for case in run.study.cases:
        s = run.summaries.get(case.name) or {"status": "missing"}
        status = s.get("status", "missing")
        if status not in ("complete", "missing", "saturated"):
            status = "failed"
        contact = s.get("contact_summary") or {}
        rows.append({
            "group": case.group, "speed_rpm": case.values[MAP_SPEED_FIELD], "load": case.values[MAP_LOAD_FIELD],
            "percent": s.get("attenuation_percent"), "orderwise_percent": s.get("orderwise_percent") or {},
            "max_swing": s.get("max_swing_rad"), "swing_limit": limits[case.name], "status": status,
            "max_friction_use": contact.get("max_friction_use"),
            "min_normal_force_n": contact.get("min_normal_force_n"),
            "saturated_at_s": (s.get("violation") or {}).get("time") if status == "saturated" else None,
            "percent_reason": s.get("attenuation_percent_reason") if status == "complete" else None,
            "mean_speed_rpm": s.get("mean_speed_rpm") if status == "complete" else None,
            "speed_departure": s.get("speed_departure") if status == "complete" else None,
            "orders_in": s.get("analysis_reference") if status == "complete" else None,
        })
    return rows


def speed_warnings(summaries: list[tuple[str, dict]]) -> dict:
    """The speed warnings of a set of runs (:attr:`Attenuation.speed_warning`): how many of
    the complete runs warned and the one whose speed departed most.

    Parameters
    ----------
    summaries : list of (name, summary)
        The runs' case summaries.

    Returns
    -------
    dict
        ``"complete"`` (runs with an attenuation analysis), ``"warned"`` (of them, those with a
        speed warning), ``"worst"`` (the warned run with the largest ``speed_departure``:
        ``(name, departure [-], mean speed rpm, nominal speed rpm)``, or None) and
        ``"largest"`` (the largest departure of any complete run [-], NaN when none has one).
    """
    done = [(n, s) for n, s in summaries if s and s.get("status") == "complete"]
    warned = [(n, s) for n, s in done if s.get("speed_warning")]

    def departure(s: dict) -> float:
        value = s.get("speed_departure")
        return float(value) if isinstance(value, (int, float)) else math.nan

    worst = None
    if warned:
        name, s = max(warned, key=lambda item: (np.nan_to_num(departure(item[1]), nan=-1.0)))
        worst = (name, departure(s), s.get("mean_speed_rpm"), s.get("speed_nominal_rpm"))
    known = [departure(s) for _, s in done if math.isfinite(departure(s))]
    return {"complete": len(done), "warned": len(warned), "worst": worst,
            "largest": max(known) if known else math.nan}


def speed_warning_text(info: dict, what: str) -> str:
    """One line on :func:`speed_warnings`' ``info``, the runs called ``what`` (``"points"``,
    ``"samples"``): how many warned and the worst departure, or that none did."""
    from cpva_mbs.signals import SPEED_WARNING_FRACTION

    largest = info["largest"]
    if not info["warned"]:
        tail = f" (largest departure {100 * largest:.3g} %)" if math.isfinite(largest) else ""
        return f"no speed warnings{tail}"
    name, dep, mean, nominal = info["worst"]
    at = (f": {mean:.2f} rpm with absorbers, nominal {nominal:.2f} rpm"
          if isinstance(mean, (int, float)) and isinstance(nominal, (int, float)) else "")
    return (f"speed warnings: {info['warned']} of {info['complete']} complete {what} ran with a mean speed more than "
            f"{100 * SPEED_WARNING_FRACTION:g} % off the nominal; the worst departure {100 * dep:.3g} % of either "
            f"run, with absorbers or baseline ({name}{at})")


def _lowest_text(info: dict, mark: str = "") -> str:
    """The 'lowest %Att' cell of a map row (:meth:`OperatingMap.lowest`): the value and what
    it leaves out (``mark``: the note that gives the reason of undefined points)."""
    value = info["value"]
    text = _f(value, 1) if math.isfinite(value) else ("undefined" if info["undefined"] else "none")
    left = []
    if info["saturated"]:
        left.append(f"{info['saturated']} saturated point(s) not included: no %Att")
    if info["undefined"]:
        left.append(f"{info['undefined']} undefined point(s) {mark}".rstrip())
    return text + (f" ({'; '.join(left)})" if left else "")


def _speed(value: float) -> str:
    """A drop-below or saturation speed for the map table (OperatingMap conventions)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "never"
    if math.isinf(value):
        return "top speed"
    return f"{value:.0f}"


def _map_blocks(run, out: Path, fig_dir: Path, files: dict, figures: bool, plt) -> list:
    """Report sections of an operating map: per design the speed where the attenuation drops
    below 80 % and where the absorber saturates, the points whose speed warning fired (how many,
    the worst departure), the contour maps side by side, ``map.csv``."""
    from cpva_mbs.analysis.operating_map import OperatingMap

    grid = run.study.operating_map
    groups = tuple(dict.fromkeys(case.group for case in run.study.cases))
    omap = OperatingMap.from_rows(map_rows(run), title=run.study.title, groups=groups,
                                  speed_rpm=grid.speed_rpm, load=grid.load)
    files["map_csv"] = omap.to_csv(out / "map.csv")
    blocks: list[tuple] = [("h2", "Operating map")]
    blocks.append(("p", (
        f"{len(omap.groups)} designs x {len(omap.speed_rpm)} speeds ({omap.speed_rpm[0]:g}-{omap.speed_rpm[-1]:g} rpm) "
        f"x {len(omap.load)} loads ({', '.join(f'{100 * x:g} %' for x in omap.load)}), one steady run each. "
        + ("A swing that reaches a slot end or a four-bar's usable range stops the run there: the point is "
           "saturated (no %Att). " if grid.at_limit == "stop" else "")
        + "Every point's numbers are in map.csv.")))
    header = ["design", "load", "%Att < 80 % below [rpm]", *[f"order {o} < 80 % below [rpm]" for o in
                                                            sorted(omap.orderwise, key=float)],
              "saturated up to [rpm]", "lowest %Att (complete runs)", "largest swing / limit (complete runs)"]
    rows = []
    notes: list[str] = []  # the reasons of undefined values, referred to as [k] in the cells

    def note(reasons: list[str]) -> str:
        text = "; ".join(reasons) or "the value is not a number"
        if text not in notes:
            notes.append(text)
        return f"[{notes.index(text) + 1}]"

    quantities = ["percent", *[f"order:{o}" for o in sorted(omap.orderwise, key=float)]]
    for g, group in enumerate(omap.groups):
        drops = {q: omap.drop_below(group, 80.0, q) for q in quantities}
        undefined = {q: omap.row_undefined(group, q) for q in quantities}
        saturation = omap.saturation_speed(group)
        lowest = omap.lowest(group)
        for j, load in enumerate(omap.load):
            ratio = omap.swing_ratio[g, j][omap.status[g, j] == "complete"]  # saturated runs reached 1
            cells = [f"undefined {note(lowest[j]['reasons'])}" if undefined[q][j] else _speed(drops[q][j])
                     for q in quantities]
            rows.append([group, f"{100 * load:g} %", *cells, _speed(saturation[j]),
                         _lowest_text(lowest[j], note(lowest[j]["reasons"]) if lowest[j]["undefined"] else ""),
                         _f(np.nanmax(ratio), 2) if np.isfinite(ratio).any() else ""])
    blocks.append(("table", header, rows))
    if notes:
        blocks.append(("p", "Undefined values: " + " ".join(f"[{k}] {text}." for k, text in enumerate(notes, 1))))
    speeds = speed_warnings([(c.name, run.summaries.get(c.name)) for c in run.study.cases])
    if speeds["warned"]:  # a point off its grid speed is not at the operating point it names
        blocks.append(("h3", "Speed warnings"))
    text = speed_warning_text(speeds, "points")
    blocks.append(("p", text[:1].upper() + text[1:] + ". A point's mean speed over its window, its departure "
                        "from the grid speed and whether its orders were read in time or in the rotor's angle "
                        "are in map.csv (mean_speed_rpm, speed_departure, orders_in)."))
    blocks.append(("p", "'< 80 % below': the speed under which the attenuation is below 80 % on that load "
                        "(interpolated between grid speeds; 'never': 80 % or more at every speed, 'top speed': "
                        "below even at the highest grid speed; a saturated point counts as below, and so does an "
                        "undefined one: a %Att that is not a number, e.g. over zero excitation (0/0), is shown "
                        "as undefined with its reason and never counts as passing). 'Saturated up to': the highest "
                        "grid speed at which the swing reached the design's limit. 'Lowest %Att' is over the "
                        "complete runs with a value; it says how many saturated points (stopped at the limit, no "
                        "%Att) and undefined points it leaves out. A saturated run's swing (up to its stop) is in "
                        "map.csv."))
    if figures:
        orders = sorted(omap.orderwise, key=float)
        for quantity, name, caption in [("percent", "map_percent", "%Att (eq. 9) over speed and load"),
                                        *[(f"order:{o}", f"map_order_{slug(o)}", f"order-{o} attenuation over speed and load")
                                          for o in orders],
                                        ("swing_ratio", "map_swing", "largest swing / the design's swing limit")]:
            if quantity == "swing_ratio" and not np.isfinite(omap.swing_ratio).any():
                continue
            fig = omap.plot(quantity, threshold=None if quantity == "swing_ratio" else 80.0)
            files[name] = _save(fig, fig_dir / f"{name}.png", plt)
            blocks.append(("img", files[name], caption))
    return blocks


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
    from cpva_mbs.studies.monte_carlo import SAMPLE_FIELD

    table = table if table is not None else StudyTable.from_summaries(run.summaries, run.study.swept_fields)
    rows, nominal = [], {}
    for r in table.rows:
        k = r["values"].get(SAMPLE_FIELD)
        if k is None:
            continue
        inputs = {n: v for n, v in r["values"].items() if n != SAMPLE_FIELD}
        row = {"sample": k, "name": r["name"], "inputs": inputs, "status": r["status"],
               "percent": r["percent"], "max_swing_deg": r["max_swing_deg"]}
        if k < 0:
            nominal = row if r["status"] == "complete" else {}
        else:
            rows.append(row)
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


SENSITIVITY_OUTPUTS = (("percent", "%Att"), ("max_swing_deg", "largest swing"))


def sensitivity_rows(mc) -> tuple[list[list[str]], list[str]]:
    """The ranking table's rows (output, rank, tolerance, importance, its bootstrap interval,
    partial F-test p-value, share of resamples ranking it first) and one verdict per output
    (:meth:`~cpva_mbs.analysis.tolerance.Sensitivity.verdict`) of a tolerance study ``mc``."""
    from cpva_mbs.analysis.tolerance import format_p

    rows, verdicts = [], []
    for name, label in SENSITIVITY_OUTPUTS:
        try:
            sens = mc.sensitivity(name)
        except ValueError as exc:
            verdicts.append(f"No sensitivity of {label}: {exc}.")
            continue
        verdicts.append(f"{label} ranking {sens.verdict()}.")
        for rank, f in enumerate(sens.fields, 1):
            interval = f"[{_f(f.interval[0], 3)}, {_f(f.interval[1], 3)}]" if sens.resamples else ""
            rows.append([label, rank, f.field, _f(f.importance, 3), interval, format_p(f.p_value),
                         f"{100 * f.first_share:.0f} %" if sens.resamples else ""])
    return rows, verdicts


def moments_rows(mc) -> tuple[list[list[str]], list[str]]:
    """The field-level ranking of a tolerance study ``mc``: the fit on each field's mean and
    spread over the pendula (:meth:`~cpva_mbs.analysis.tolerance.ToleranceStudy.moments`).
    Rows as :func:`sensitivity_rows` plus the SRC of the field's mean and of its spread, each
    with its bootstrap interval; one verdict per output."""
    from cpva_mbs.analysis.tolerance import format_p

    rows, verdicts = [], []
    for name, label in SENSITIVITY_OUTPUTS:
        try:
            sens = mc.moments().sensitivity(name)
        except ValueError as exc:
            verdicts.append(f"No field-level fit of {label}: {exc}.")
            continue
        verdicts.append(f"{label}, field-level fit: {sens.verdict()}.")
        src = {n: (b, c) for n, b, c in zip(sens.inputs, sens.coefficients, sens.coefficient_intervals)}

        def cell(key: str) -> str:
            if key not in src:
                return ""
            b, (lo, hi) = src[key]
            return f"{_f(float(b), 3, sign=True)} [{_f(float(lo), 3, sign=True)}, {_f(float(hi), 3, sign=True)}]" \
                if sens.resamples else _f(float(b), 3, sign=True)

        for rank, f in enumerate(sens.fields, 1):
            interval = f"[{_f(f.interval[0], 3)}, {_f(f.interval[1], 3)}]" if sens.resamples else ""
            rows.append([label, rank, f.field, _f(f.importance, 3), interval, format_p(f.p_value),
                         f"{100 * f.first_share:.0f} %" if sens.resamples else "",
                         cell(f"mean.{f.field}"), cell(f"spread.{f.field}")])
    return rows, verdicts


SENSITIVITY_HEADER = ["output", "rank", "tolerance", "importance sqrt(sum SRC^2)", "95 % interval",
                      "partial F-test p", "ranked first in"]
"""Columns of the ranking table (the interval at :data:`cpva_mbs.analysis.tolerance.CONFIDENCE`)."""


def _monte_carlo_blocks(run, table: "StudyTable", out: Path, fig_dir: Path, files: dict, figures: bool, plt) -> list:
    """Report sections of a Monte-Carlo tolerance study: the nominal run, the distribution of
    %Att and of the largest swing (quantiles), the yield against the target, the samples' speed
    warnings (how many, the worst departure), the tolerances ranked by their standardised
    regression coefficients with their intervals and tests, ``monte_carlo.csv`` and the figure."""
    from cpva_mbs.analysis.tolerance import RESAMPLES

    spec = run.study.monte_carlo
    blocks: list[tuple] = [("h2", "Tolerances by Monte-Carlo")]
    mc, nominal, rows = monte_carlo_study(run, table)
    if mc is None:
        return blocks + [("p", "No sample was run.")]
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["sample", "name", "status", "attenuation_percent", "max_swing_deg", *mc.inputs])
    for row in ([nominal] if nominal else []) + rows:
        writer.writerow([row["sample"], row["name"], row["status"], _num(row["percent"]), _num(row["max_swing_deg"]),
                         *[_num(row["inputs"].get(n)) for n in mc.inputs]])
    files["monte_carlo_csv"] = write_text(out / "monte_carlo.csv", buf.getvalue())
    n_ok = int(mc.complete.sum())
    pendula = len({n.split(".")[1] for n in mc.inputs if n.count(".") >= 2})
    tolerances = "; ".join(
        f"{t.field}: {t.distribution}" + (f" sd {t.sd:g}" if t.distribution != "uniform" else "")
        + (f" in [{t.limits[0]:g}, {t.limits[1]:g}]" if t.limits else "") + (" (relative)" if t.relative else "")
        for t in spec.tolerances)
    blocks.append(("p", (
        f"{mc.samples} samples (seed {spec.seed}), {n_ok} complete, of {pendula} pendula each with its own "
        f"deviations ({tolerances}). Nominal run (every pendulum split out, no deviation): "
        + (f"%Att {_f(nominal['percent'], 2)}, largest swing {_f(nominal['max_swing_deg'], 2)} deg. "
           if nominal else "not complete. ")
        + "Every sample's values are in monte_carlo.csv.")))
    q = (0.05, 0.25, 0.5, 0.75, 0.95)
    quant = {name: mc.quantiles(q, name) for name in ("percent", "max_swing_deg")}
    header = ["quantity", "min", *[f"{100 * p:g} %" for p in q], "max", "mean", "sd"]
    qrows = []
    for name, label in (("percent", "%Att [%]"), ("max_swing_deg", "largest swing [deg]")):
        v = mc.values(name)
        stats = [_f(float(v.min()), 3), *[_f(quant[name][p], 3) for p in q], _f(float(v.max()), 3),
                 _f(float(v.mean()), 3), _f(float(v.std(ddof=1)), 3) if v.size > 1 else ""] if v.size else [""] * (len(q) + 4)
        qrows.append([label, *stats])
    blocks.append(("table", header, qrows))
    if spec.target_percent is not None:
        y = mc.yield_fraction(spec.target_percent)
        passed = int(round(y * mc.samples))
        blocks.append(("p", f"Yield: {100 * y:.1f} % of the samples ({passed} of {mc.samples}) reach "
                            f"%Att >= {spec.target_percent:g} % (a sample that did not complete fails)."))
    text = monte_carlo_speed_text(run, nominal, rows)
    blocks.append(("p", text[:1].upper() + text[1:] + "."))
    srows, verdicts = sensitivity_rows(mc)
    blocks += _ranking_blocks("Sensitivity ranking", SENSITIVITY_HEADER, srows, verdicts,
                              "A linear regression of the output on the standardised inputs (every pendulum's value "
                              "of every field): a standardised regression coefficient (SRC) is the output's change, in "
                              "standard deviations, per standard deviation of one input. A field's importance is the "
                              "root of the sum of its pendula's squared SRCs. Its interval is a basic bootstrap "
                              f"interval over {RESAMPLES} resamples of the samples (seed 0); 'partial F-test p' tests whether the field's inputs "
                              "add anything to the fit of all the others; 'ranked first in' is the share of the "
                              "resamples in which it comes first. The ranking is significant when the regression's "
                              "F-test gives p <= 0.05 and the adjusted R^2 is above 0; otherwise the fit explains no "
                              "more than noise would (with p inputs and n samples, noise alone averages "
                              "R^2 = p / (n - 1)) and the order of the tolerances says nothing.")
    mrows, mverdicts = moments_rows(mc)
    blocks += _ranking_blocks("Field-level ranking: each field's mean and spread over the pendula",
                              SENSITIVITY_HEADER + ["SRC of the mean", "SRC of the spread"], mrows, mverdicts,
                              "The same regression on two inputs per field: the mean over the pendula of their "
                              "deviations (each pendulum's value minus its mean over the samples) and their standard "
                              "deviation over the pendula (the spread). The spread carries an effect of how much the "
                              "pendula differ from each other, whatever the sign of each deviation (a mistuning "
                              "spread), which a linear fit on every pendulum's own value cannot see; and 2 inputs per "
                              "field instead of one per pendulum leave the fit far more samples per input. Intervals "
                              "and tests as above.")
    if figures and n_ok:
        files["monte_carlo"] = _save(mc.plot(spec.target_percent), fig_dir / "monte_carlo.png", plt)
        blocks.append(("img", files["monte_carlo"], "%Att and largest swing over the samples; tolerances ranked"))
    return blocks


def _ranking_blocks(title: str, header: list, rows: list, verdicts: list, note: str) -> list:
    """A ranking's report blocks: its heading, table, verdicts and the note on its method (none
    without rows or verdicts)."""
    blocks: list = []
    if rows or verdicts:
        blocks.append(("h3", title))
    if rows:
        blocks.append(("table", header, rows))
    blocks += [("p", v) for v in verdicts]
    if rows:
        blocks.append(("p", note))
    return blocks


def monte_carlo_text(run) -> str:
    """What ``cpva-mbs study`` prints for a Monte-Carlo study: the samples, the nominal run, the
    yield, the samples' speed warnings (:func:`speed_warning_text`), the quantiles of %Att and of the largest swing, and each output's rankings (by every
    pendulum's value, and by each field's mean and spread over the pendula) with their
    intervals and verdicts (the report has every sample; ``monte_carlo.csv`` their values)."""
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
    q = (0.05, 0.5, 0.95)
    for name, label in (("percent", "%Att [%]"), ("max_swing_deg", "largest swing [deg]")):
        v = mc.values(name)
        if not v.size:
            lines.append(f"{label}: no complete sample")
            continue
        quant = mc.quantiles(q, name)
        lines.append(f"{label}: min {v.min():.3f}, " + ", ".join(f"{100 * p:g} % {quant[p]:.3f}" for p in q)
                     + f", max {v.max():.3f}")
    srows, verdicts = sensitivity_rows(mc)
    head = (f"{'output':<14} {'rank':>4}  {'tolerance':<18} {'importance':>10}  {'95 % interval':<17} "
            f"{'p':>8} {'first':>6}")
    if srows:
        lines.append("ranking by every pendulum's value:")
        lines.append(head)
        lines += [f"{r[0]:<14} {r[1]:>4}  {r[2]:<18} {r[3]:>10}  {r[4]:<17} {r[5]:>8} {r[6]:>6}" for r in srows]
    lines += verdicts
    mrows, mverdicts = moments_rows(mc)
    if mrows:
        lines.append("ranking by each field's mean and spread over the pendula (SRC [95 % interval]):")
        lines.append(head + f"  {'mean':<24} spread")
        lines += [f"{r[0]:<14} {r[1]:>4}  {r[2]:<18} {r[3]:>10}  {r[4]:<17} {r[5]:>8} {r[6]:>6}  {r[7]:<24} {r[8]}"
                  for r in mrows]
    lines += mverdicts
    return "\n".join(lines)


STARTUP_METRICS = ("a_A1max", "a_A2max", "gamma_A", "a_B1max_O2", "a_B2max_O2", "gamma_B", "a_C1ave_O2",
                   "a_C2ave_O2", "gamma_C")
STARTUP_EXTREMES = tuple(f"max_dmf_angle_{p}_pi" for p in "ABC") + tuple(
    f"speed_pp_{w}_{p}_rpm" for w in ("primary", "secondary") for p in "ABC")


def _startup_blocks(run, table: "StudyTable", out: Path, fig_dir: Path, files: dict, figures: bool, plt) -> list:
    """Report sections of a start-up study: the paper's metrics and extremes per phase, ours
    beside the paper's where the study file gives them, and overlaid histories."""
    bounds = run.study.options.get("phases")
    phase_text = (f"Phases (given): A 0-{bounds[0]:g} s, B {bounds[0]:g}-{bounds[1]:g} s, C after {bounds[1]:g} s. "
                  if bounds else "Phases (detected): A from the start to the starter's disengagement, B until the "
                  "idle speed settles (within 1 %), C the idle after it. ")
    blocks: list[tuple] = [("p", (
        phase_text + "a_*1 primary, a_*2 secondary flywheel angular acceleration "
        "[rad/s^2]: A the maximum, B the maximum of the 2nd-order amplitude, C its average; "
        "gamma = (primary - secondary) / primary (attenuation degree). DMF angle in units of pi rad; speed fluctuation peak-to-valley, rpm."))]
    for title, keys in (("Start-up metrics", STARTUP_METRICS), ("DMF angle and speed fluctuation", STARTUP_EXTREMES)):
        keys = [k for k in keys if k in table.metrics]
        if not keys:
            continue
        rows = []
        for r in table.rows:
            if r["status"] != "complete":
                rows.append([r["name"], r["status"], *[""] * len(keys)])
                continue
            cells = []
            for k in keys:
                ours, paper = r["metrics"].get(k), r["paper_values"].get(k)
                digits = 3 if ("gamma" in k or k.endswith("_pi")) else 1
                cells.append(_f(ours, digits) + (f" ({_f(paper, digits)})" if paper is not None else ""))
            rows.append([r["name"], "complete", *cells])
        blocks.append(("h2", title))
        blocks.append(("table", ["case", "status", *keys], rows))
    blocks.append(("p", "In parentheses: the paper's value, where the study file gives it."))
    swings = [(r["name"], run.summaries[r["name"]].get("absorbers") or {}) for r in table.rows if r["status"] == "complete"]
    swings = [(n, a) for n, a in swings if a.get("max_swing_rad")]
    if swings:
        blocks.append(("h2", "Pendula during the start-up"))
        blocks.append(("table", ["case", "max swing A [deg]", "max swing B [deg]", "max swing C [deg]"],
                       [[n, *[_f(math.degrees(max(a["max_swing_rad"][p])), 2) for p in "ABC"]] for n, a in swings]))
    done = [(r["label"], run.summaries[r["name"]]) for r in table.rows if r["status"] == "complete"]
    if figures and done:
        fig = plot_startup_comparison(done, out / "cases", title=run.study.title)
        files["startup_figure"] = _save(fig, fig_dir / "startup.png", plt)
        blocks.append(("img", files["startup_figure"], "Speeds, DMF angle and 2nd-order secondary acceleration"))
    return blocks


def plot_startup_comparison(members: list[tuple[str, dict]], cases_dir: Path, title: str | None = None):
    """Start-ups compared from the runner's ``_curves.npz`` files of ``members``
    (``(label, summary)``): :func:`cpva_mbs.plots.study.plot_startup_comparison`."""
    from cpva_mbs.plots.study import plot_startup_comparison as draw

    return draw([(label, summary, cases_dir / f"{slug(summary['name'])}_curves.npz") for label, summary in members],
                title)


# -- writing ---------------------------------------------------------------------------------
def write_report(run, *, figures: bool = True) -> dict[str, Path]:
    """Write ``report.md``, ``report.html``, ``summary.csv`` and the figures into ``run.out``.

    ``run`` is the :class:`cpva_mbs.studies.runner.StudyRun`. Returns name -> path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(run.out)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    study = run.study
    table = StudyTable.from_summaries(run.summaries, study.swept_fields)
    files: dict[str, Path] = {"csv": table.to_csv(out / "summary.csv")}
    blocks: list[tuple] = []
    blocks.append(("h1", study.title))
    if study.source:
        blocks.append(("p", f"Source: {study.source}"))
    if study.description:
        blocks.append(("p", study.description))
    n_ok = sum(1 for r in table.rows if r["status"] == "complete")
    if run.simulated:
        work = (f"{run.wall_time_s:.1f} s wall, {run.simulated} simulation(s) run (the rest from the cache), "
                f"{run.cpu_time_s:.1f} s of simulation time, parallel efficiency {_pct(run.parallel_efficiency)}")
    else:
        work = f"every simulation from the cache of an earlier run ({run.wall_time_s:.1f} s to collect)"
    blocks.append(("p", (
        f"{len(table.rows)} cases, {n_ok} complete. Run on {os.cpu_count()} CPU(s) with {run.workers} worker(s): "
        f"{work}. cpva_mbs {__version__}, "
        f"{_dt.datetime.now(_dt.timezone.utc).isoformat(timespec='seconds')}.")))
    if study.analysis == "startup":
        blocks += _startup_blocks(run, table, out, fig_dir, files, figures, plt)
    elif study.operating_map is not None:
        blocks += _map_blocks(run, out, fig_dir, files, figures, plt)
    elif getattr(study, "monte_carlo", None) is not None:
        blocks += _monte_carlo_blocks(run, table, out, fig_dir, files, figures, plt)
    else:
        blocks += _attenuation_blocks(run, table, out, fig_dir, files, figures, plt)

    if study.swept_fields and study.operating_map is None:
        blocks.append(("h2", "Sweep"))
        blocks.append(("p", f"Swept: {', '.join(study.swept_fields)}; every case is in summary.csv."))
        fig = table.plot_sweep(title=study.title) if figures else None
        if fig is not None:
            files["sweep"] = _save(fig, fig_dir / "sweep.png", plt)
            blocks.append(("img", files["sweep"], "%Att over the swept fields"))

    failed = [r for r in table.rows if r["status"] not in ("complete", "saturated")]
    if failed:
        blocks.append(("h2", "Failed cases"))
        blocks.append(("list", [f"{r['name']} ({r['status']}): {r['error']}" for r in failed]))
    repaired = [f"{n}: {line}" for n, s in run.summaries.items() for line in s.get("repairs", [])]
    if repaired:  # damaged files the runner found and replaced (cpva_mbs.studies.runner)
        blocks.append(("h2", "Repaired files"))
        blocks.append(("list", repaired))

    files["markdown"] = write_text(out / "report.md", _markdown(blocks, out))
    files["html"] = write_text(out / "report.html", _html(blocks, study.title))
    return files


def _index_text(table: StudyTable) -> str:
    done = [r for r in table.rows if r["status"] == "complete"]
    if not done:
        return ""
    r = done[0]
    window = r.get("window_s") or [float("nan")] * 2
    band = r.get("band_orders") or [0, float("nan")]
    return (
        "The index is the paper's eq. 9, %Att = (sum A_without - sum A_with) / sum A_without x 100, over the "
        "amplitudes of the rotor's angular acceleration spectrum. The paper states neither the window nor the "
        + ("band; here the window starts after the ramp's transient (e.g. " if not r.get("window_inside_ramp") else
           "band; here (a quick run) the window starts INSIDE the excitation ramp, where the response is still a "
           "transient, so the values marked 'window inside the ramp' are not comparable with the paper's (e.g. ")
        + f"{window[0]:.2f}-{window[1]:.2f} s for "
        f"{r['name']}) and is trimmed to whole periods of the base order, the band is orders (0, {band[1]:g}] "
        "(4 x the highest excitation order, which includes the 2nd/4th-order harmonics circular pendula "
        f"generate), and the sum runs over the {r.get('bins') or 'harmonics'} of the base order. The reference "
        "run is the rotor with the absorbers removed, same excitation and step. Differences from the paper's "
        "values come from these choices and from parameters it does not give (roller sizes), not from a "
        "changed definition.")


def _f(value, digits: int, sign: bool = False) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return f"{value:+.{digits}f}" if sign else f"{value:.{digits}f}"


def _pct(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{100 * value:.0f} %"


def _save(fig, path: Path, plt) -> Path:
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, dpi=110, format="png")
    plt.close(fig)
    return path


def _markdown(blocks: list[tuple], out: Path) -> str:
    lines: list[str] = []
    for b in blocks:
        kind = b[0]
        if kind in ("h1", "h2", "h3"):
            lines += ["#" * int(kind[1]) + " " + b[1], ""]
        elif kind == "p":
            lines += [b[1], ""] if b[1] else []
        elif kind == "list":
            lines += [f"- {item}" for item in b[1]] + [""]
        elif kind == "table":
            header, rows = b[1], b[2]
            lines.append("| " + " | ".join(header) + " |")
            lines.append("|" + "|".join("---" for _ in header) + "|")
            lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
            lines.append("")
        elif kind == "img":
            rel = os.path.relpath(b[1], out)
            lines += [f"![{b[2]}]({rel})", ""]
    return "\n".join(lines)


def _html(blocks: list[tuple], title: str) -> str:
    """The report's blocks as one HTML page (``templates/report.html.j2``), the figures
    embedded as base64 PNG."""
    embedded = [("img", base64.b64encode(Path(b[1]).read_bytes()).decode("ascii"), b[2]) if b[0] == "img" else b
                for b in blocks]
    return _templates().get_template("report.html.j2").render(blocks=embedded, title=title)


@functools.cache
def _templates() -> jinja2.Environment:
    """The package's report templates; every value a template writes goes through
    :func:`html.escape` (``finalize``), so a template holds no unescaped text."""
    return jinja2.Environment(loader=jinja2.PackageLoader("cpva_mbs.studies", "templates"), autoescape=False,
                              finalize=lambda value: html.escape(str(value)), trim_blocks=True, lstrip_blocks=True,
                              undefined=jinja2.StrictUndefined)
