"""The operating map of a ``[map]`` study from its case summaries (:func:`map_rows`) and its
report sections (:func:`map_blocks`): per design and load the speed where the attenuation
drops below 80 % and where the absorber saturates, the contour maps, ``map.csv``; with
contact diagnostics, each point's rattle over its window and the rattle map."""
from __future__ import annotations

import math

import numpy as np

from cpva_mbs.workflows.studies.cells import fixed
from cpva_mbs.workflows.studies.rattle_report import RATTLE_META, plot_rattle_map
from cpva_mbs.workflows.studies.render import Block, ReportFiles
from cpva_mbs.workflows.studies.spec import MAP_LOAD_FIELD, MAP_SPEED_FIELD, slug
from cpva_mbs.workflows.studies.speed_warnings import capitalised, speed_warning_text, speed_warnings

THRESHOLD_PERCENT = 80.0
"""The attenuation (%) whose drop-below speed the map table gives per design and load."""

MAP_STATUSES = ("complete", "missing", "saturated")
"""The statuses a map point keeps; any other unfinished case is ``"failed"``."""


def _swing_limit(case) -> float | None:
    """The smallest swing limit of a case's absorber groups (each in its own swing unit), None
    when nothing stops them: the models know their limits; a stopped run has no summary of them."""
    found = [x for x in (g.swing_limit() for g in case.spec.absorbers) if x is not None]
    return min(found) if found else None


def _rattle_cells(s: dict) -> dict:
    """A point's rattle over its analysis window (the summary's ``"rattle"`` totals of phase
    ``"window"``): None where its history gives no impacts."""
    totals = ((s.get(RATTLE_META) or {}).get("totals") or {}).get("window") or {}
    return {key: totals.get(key) for key in ("impacts", "impacts_per_s", "max_impact_velocity_m_s")}


def _map_row(case, s: dict) -> dict:
    """The map's row of ``case`` from its summary ``s``."""
    status = s.get("status", "missing")
    status = status if status in MAP_STATUSES else "failed"
    complete = status == "complete"
    contact = s.get("contact_summary") or {}
    return {
        "group": case.group, "speed_rpm": case.values[MAP_SPEED_FIELD], "load": case.values[MAP_LOAD_FIELD],
        "percent": s.get("attenuation_percent"), "orderwise_percent": s.get("orderwise_percent") or {},
        "max_swing": s.get("max_swing_rad"), "swing_limit": _swing_limit(case), "status": status,
        "max_friction_use": contact.get("max_friction_use"),
        "min_normal_force_n": contact.get("min_normal_force_n"),
        "saturated_at_s": (s.get("violation") or {}).get("time") if status == "saturated" else None,
        **{key: s.get(field) if complete else None for key, field in (
            ("percent_reason", "attenuation_percent_reason"), ("mean_speed_rpm", "mean_speed_rpm"),
            ("speed_departure", "speed_departure"), ("orders_in", "analysis_reference"))},
        **(_rattle_cells(s) if complete else {}),
    }


def map_rows(run) -> list[dict]:
    """One row per map case (:meth:`cpva_mbs.analysis.operating_map.OperatingMap.from_rows`)
    from the case summaries; a run stopped by a slot end or a four-bar's range is
    ``"saturated"``, any other unfinished case ``"failed"``."""
    return [_map_row(case, run.summaries.get(case.name) or {"status": "missing"}) for case in run.study.cases]


def operating_map(run):
    """The :class:`~cpva_mbs.analysis.operating_map.OperatingMap` of a map study's run, its
    designs in the study's order."""
    from cpva_mbs.analysis.operating_map import OperatingMap

    grid = run.study.operating_map
    groups = tuple(dict.fromkeys(case.group for case in run.study.cases))
    return OperatingMap.from_rows(map_rows(run), title=run.study.title, groups=groups,
                                  speed_rpm=grid.speed_rpm, load=grid.load)


def speed_cell(value: float | None) -> str:
    """A drop-below or saturation speed for the map table, rpm (OperatingMap conventions: NaN
    never, an infinity at the top speed)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "never"
    if math.isinf(value):
        return "top speed"
    return f"{value:.0f}"


def lowest_cell(info: dict, mark: str = "") -> str:
    """The 'lowest %Att' cell of a map row (:meth:`OperatingMap.lowest`): the value and what
    it leaves out (``mark``: the note that gives the reason of undefined points)."""
    value = info["value"]
    text = fixed(value, 1) if math.isfinite(value) else ("undefined" if info["undefined"] else "none")
    left = []
    if info["saturated"]:
        left.append(f"{info['saturated']} saturated point(s) not included: no %Att")
    if info["undefined"]:
        left.append(f"{info['undefined']} undefined point(s) {mark}".rstrip())
    return text + (f" ({'; '.join(left)})" if left else "")


class _Notes:
    """The reasons of undefined values, numbered in the order first referred to ([k] in the
    cells)."""

    def __init__(self) -> None:
        self.texts: list[str] = []

    def ref(self, reasons: list[str]) -> str:
        text = "; ".join(reasons) or "the value is not a number"
        if text not in self.texts:
            self.texts.append(text)
        return f"[{self.texts.index(text) + 1}]"

    def blocks(self) -> list[Block]:
        if not self.texts:
            return []
        return [("p", "Undefined values: " + " ".join(f"[{k}] {text}." for k, text in enumerate(self.texts, 1)))]


def _quantities(omap) -> list[str]:
    """The map's %Att and its order-wise attenuations, as :meth:`OperatingMap.drop_below` names them."""
    return ["percent", *[f"order:{o}" for o in sorted(omap.orderwise, key=float)]]


def _design_rows(omap, g: int, notes: _Notes) -> list[list[str]]:
    """The table's rows of design ``g``, one per load."""
    group = omap.groups[g]
    quantities = _quantities(omap)
    drops = {q: omap.drop_below(group, THRESHOLD_PERCENT, q) for q in quantities}
    undefined = {q: omap.row_undefined(group, q) for q in quantities}
    saturation = omap.saturation_speed(group)
    lowest = omap.lowest(group)
    rows = []
    for j, load in enumerate(omap.load):
        ratio = omap.swing_ratio[g, j][omap.status[g, j] == "complete"]  # saturated runs reached 1
        cells = [f"undefined {notes.ref(lowest[j]['reasons'])}" if undefined[q][j] else speed_cell(drops[q][j])
                 for q in quantities]
        mark = notes.ref(lowest[j]["reasons"]) if lowest[j]["undefined"] else ""
        rows.append([group, f"{100 * load:g} %", *cells, speed_cell(saturation[j]), lowest_cell(lowest[j], mark),
                     fixed(np.nanmax(ratio), 2) if np.isfinite(ratio).any() else ""])
    return rows


def _map_table(omap) -> list[Block]:
    """The table of drop-below and saturation speeds per design and load, and its notes."""
    header = ["design", "load", "%Att < 80 % below [rpm]",
              *[f"order {o} < 80 % below [rpm]" for o in sorted(omap.orderwise, key=float)],
              "saturated up to [rpm]", "lowest %Att (complete runs)", "largest swing / limit (complete runs)"]
    notes = _Notes()
    rows = [row for g in range(len(omap.groups)) for row in _design_rows(omap, g, notes)]
    return [("table", header, rows), *notes.blocks()]


def _intro(omap, stop_at_limit: bool) -> str:
    """The grid in words."""
    return (
        f"{len(omap.groups)} designs x {len(omap.speed_rpm)} speeds ({omap.speed_rpm[0]:g}-{omap.speed_rpm[-1]:g} rpm) "
        f"x {len(omap.load)} loads ({', '.join(f'{100 * x:g} %' for x in omap.load)}), one steady run each. "
        + ("A swing that reaches a slot end or a four-bar's usable range stops the run there: the point is "
           "saturated (no %Att). " if stop_at_limit else "")
        + "Every point's numbers are in map.csv.")


def _speed_blocks(run) -> list[Block]:
    """The points whose speed warning fired (how many, the worst departure)."""
    speeds = speed_warnings([(c.name, run.summaries.get(c.name)) for c in run.study.cases])
    heading = [("h3", "Speed warnings")] if speeds["warned"] else []  # a point off its grid speed
    text = capitalised(speed_warning_text(speeds, "points"))
    return heading + [("p", text + ". A point's mean speed over its window, its departure "
                            "from the grid speed and whether its orders were read in time or in the rotor's angle "
                            "are in map.csv (mean_speed_rpm, speed_departure, orders_in).")]


MAP_NOTE = (
    "'< 80 % below': the speed under which the attenuation is below 80 % on that load "
    "(interpolated between grid speeds; 'never': 80 % or more at every speed, 'top speed': "
    "below even at the highest grid speed; a saturated point counts as below, and so does an "
    "undefined one: a %Att that is not a number, e.g. over zero excitation (0/0), is shown "
    "as undefined with its reason and never counts as passing). 'Saturated up to': the highest "
    "grid speed at which the swing reached the design's limit. 'Lowest %Att' is over the "
    "complete runs with a value; it says how many saturated points (stopped at the limit, no "
    "%Att) and undefined points it leaves out. A saturated run's swing (up to its stop) is in "
    "map.csv.")


def _figures(omap, files: ReportFiles) -> list[Block]:
    """The contour maps of %Att, of each order's attenuation and of the swing ratio (when any
    point has one)."""
    plots = [("percent", "map_percent", "%Att (eq. 9) over speed and load"),
             *[(f"order:{o}", f"map_order_{slug(o)}", f"order-{o} attenuation over speed and load")
               for o in sorted(omap.orderwise, key=float)]]
    if np.isfinite(omap.swing_ratio).any():
        plots.append(("swing_ratio", "map_swing", "largest swing / the design's swing limit"))
    return [files.figure(name, omap.plot(quantity, threshold=None if quantity == "swing_ratio" else THRESHOLD_PERCENT),
                         name, caption) for quantity, name, caption in plots]


RATTLE_MAP_NOTE = (
    "Rattle map: the largest impact velocity of the design's pendula over each point's analysis "
    "window (colour, m/s; impacts: end-cap and end-stop strikes and roller landings after a "
    "lift-off). Open green circles: complete points without impacts; grey squares: points whose "
    "history gives no impacts (no contact diagnostics); red x: the swing reached the design's "
    "limit (with at_limit = \"simulate\" a roller slot runs on into its end caps, and the point "
    "keeps its colour). The impact count and impacts per second are in map.csv (impacts, "
    "impacts_per_s, max_impact_velocity_m_s).")


def _rattle_figure(omap, files: ReportFiles) -> list[Block]:
    """``figures/map_rattle.png`` (:func:`~cpva_mbs.workflows.studies.rattle_report.plot_rattle_map`)
    and its note, when some point's rattle is known."""
    if not omap.has_rattle:
        return []
    blocks: list[Block] = [("p", RATTLE_MAP_NOTE)]
    if files.figures:
        blocks.append(files.figure("map_rattle", plot_rattle_map(omap), "map_rattle",
                                   "largest impact velocity over speed and load (rattle)"))
    return blocks


def map_blocks(run, table, files: ReportFiles) -> list[Block]:
    """Report sections of an operating map: per design the speed where the attenuation drops
    below 80 % and where the absorber saturates, the points whose speed warning fired (how many,
    the worst departure), the contour maps side by side, ``map.csv``. ``table`` (the study's
    :class:`~cpva_mbs.workflows.studies.table.StudyTable`) is not needed."""
    omap = operating_map(run)
    files.add("map_csv", omap.to_csv(files.out / "map.csv"))
    blocks: list[Block] = [("h2", "Operating map"), ("p", _intro(omap, run.study.operating_map.at_limit == "stop"))]
    blocks += _map_table(omap)
    blocks += _speed_blocks(run)
    blocks.append(("p", MAP_NOTE))
    if files.figures:
        blocks += _figures(omap, files)
    blocks += _rattle_figure(omap, files)
    return blocks
