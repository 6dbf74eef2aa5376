"""Rattle in a study: each case's rattle metrics (:func:`case_rattle`, from
:func:`cpva_mbs.analysis.rattle.rattle`), their flat outputs (:func:`rattle_values`), the
report's "Rattle" section (:func:`rattle_blocks`) and the operating map's rattle figure
(:func:`plot_rattle_map`).

A case's summary holds ``"rattle"`` when its run stores contact diagnostics (a roller group's
rollers ``"<pendulum>.A"``/``".B"``, or end stops ``"<pendulum>.stop"``):

- ``"phases"``: ``[{"name", "start_s", "end_s"}]`` (an attenuation case: ``"all"``, the whole
  run, and ``"window"``, the steady window; a start-up: ``"start"``, ``"idle"`` and, after a
  key-off, ``"stop"``);
- ``"pendula"``: per pendulum and phase the metrics of
  :meth:`cpva_mbs.analysis.rattle.PhaseRattle.to_dict` (JSON ``null``: undefined);
- ``"totals"``: per phase over the pendula, ``impacts`` (sum), ``impacts_per_s`` (the sum over
  the phase's duration in the record, 1/s), ``max_impact_velocity_m_s`` and ``peak_force_n``
  (largest), ``energy_lost_j`` and ``total_impulse_n_s`` (sums);
- ``"unmonitored"``: pendula without contact diagnostics; ``"record_s"``.

A case whose stored history cannot give its impacts (a compact result stored without the
metrics) has ``"rattle": {"undefined": reason}``: every value is n/a, never 0. A case whose run
has no contact diagnostics has no ``"rattle"``.

The metrics are computed from the full history. A study that stores compact results
(:attr:`~cpva_mbs.workflows.studies.analyses.CaseAnalysis.compact_results`) computes them in
the worker before compacting and keeps them in the stored result's ``meta["rattle"]``
(:meth:`~cpva_mbs.workflows.studies.analyses.CaseAnalysis.simulate`).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

from cpva_mbs.workflows.studies.render import Block, ReportFiles

if TYPE_CHECKING:
    from cpva_mbs.analysis.operating_map import OperatingMap
    from cpva_mbs.analysis.rattle import RattleReport
    from cpva_mbs.run.results import Result
    from cpva_mbs.workflows.studies.table import StudyTable

RATTLE_META = "rattle"
"""Key of the rattle summary in a stored result's ``meta`` and in a case summary."""

FLAT_KEYS = (("impacts", "impacts_{phase}"), ("impacts_per_s", "impacts_per_s_{phase}"),
             ("max_impact_velocity_m_s", "max_impact_velocity_{phase}_m_s"),
             ("peak_force_n", "peak_force_{phase}_n"), ("energy_lost_j", "energy_lost_{phase}_j"))
"""(total, flat output name) of the rattle values a case adds to its ``values_out`` per phase."""

NO_CONTACT = "no contact diagnostics (no roller, no stop): impacts not known"
"""Why a case without contact diagnostics has no rattle values."""

NOT_STORED = ("the stored result is compact and holds no rattle metrics (simulated without them): "
              "impacts not known; rerun with a new cache or --full-history")
"""Why a compact result without ``meta["rattle"]`` gives no rattle values."""


def has_contacts(result: Result) -> bool:
    """Whether ``result`` stores contact diagnostics (rollers or end stops)."""
    from cpva_mbs.analysis.contact_events import roller_names

    return bool(roller_names(result.extra))


def window_phases(model, result: Result) -> list[tuple[str, float, float]]:
    """An attenuation case's rattle phases: ``("all", first sample, end)`` and, when the
    model's steady window starts inside the record, ``("window", steady_from, end)``, s."""
    t = np.asarray(result.diagnostics_time, float)
    start, end = float(t[0]), float(t[-1])
    out = [("all", start, end)]
    steady = float(model.steady_from())
    if start <= steady < end:
        out.append(("window", steady, end))
    return out


def rattle_summary(report: RattleReport) -> dict[str, Any]:
    """The JSON-ready rattle summary of a case (see the module docstring) from its
    :class:`~cpva_mbs.analysis.rattle.RattleReport`."""
    record = report.record
    totals = {}
    for name, a, b in report.phases:
        rows = [report.rows[(p, name)] for p in report.pendula]
        count = int(sum(r.impact_count for r in rows))
        duration = min(b, record[1]) - max(a, record[0])
        totals[name] = {
            "impacts": count if rows else None,
            "impacts_per_s": _json(count / duration) if rows and duration > 0 else None,
            "max_impact_velocity_m_s": _json(_finite_max(r.max_impact_velocity_m_s for r in rows)),
            "peak_force_n": _json(_finite_max(r.peak_force_n for r in rows)),
            "energy_lost_j": _json(sum(r.energy_lost_j for r in rows)) if rows else None,
            "total_impulse_n_s": _json(sum(r.total_impulse_n_s for r in rows)) if rows else None,
        }
    return {
        "phases": [{"name": n, "start_s": _json(a), "end_s": _json(b)} for n, a, b in report.phases],
        "pendula": {p: {n: report.rows[(p, n)].to_dict() for n, _, _ in report.phases} for p in report.pendula},
        "totals": totals,
        "unmonitored": list(report.unmonitored),
        "record_s": [_json(record[0]), _json(record[1])],
    }


def compute_rattle(result: Result, phases: Sequence[tuple[str, float, float]]) -> dict[str, Any] | None:
    """The rattle summary of a full-history ``result`` over ``phases``; None without contact
    diagnostics; ``{"undefined": reason}`` where the record cannot give the metrics (e.g. a
    run that stopped after its first sample): the case goes on without them."""
    from cpva_mbs.analysis.rattle import rattle

    if not has_contacts(result):
        return None
    try:
        return rattle_summary(rattle(result, phases=list(phases)))
    except ValueError as exc:
        return {"undefined": str(exc)}


def case_rattle(result: Result, phases: Callable[[], Sequence[tuple[str, float, float]]]) -> dict[str, Any] | None:
    """A case's rattle summary: the stored result's own (``meta["rattle"]``, computed from the
    full history in the worker), else computed from its full history over ``phases()`` (called
    only then); ``{"undefined": reason}`` for a compact result without it; None without
    contact diagnostics."""
    stored = result.meta.get(RATTLE_META)
    if stored is not None:
        return stored
    if not has_contacts(result):
        return None
    if result.is_compact:
        return {"undefined": NOT_STORED}
    return compute_rattle(result, phases())


def rattle_values(rattle: dict[str, Any] | None) -> dict[str, Any]:
    """The flat outputs (``values_out``) of a case's rattle summary, per phase
    (:data:`FLAT_KEYS`; None: undefined); empty without a summary or for an undefined one."""
    if not rattle or "totals" not in rattle:
        return {}
    out = {}
    for phase, totals in rattle["totals"].items():
        for key, name in FLAT_KEYS:
            out[name.format(phase=phase)] = totals.get(key)
    return out


# -- the report's section --------------------------------------------------------------------
def _cell(value: Any, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    if isinstance(value, int):
        return str(value)
    return format(float(value), f".{digits}g")


def _band(rattle: dict[str, Any], phase: str) -> str:
    lows, highs = [], []
    for rows in rattle["pendula"].values():
        lo, hi = rows[phase]["speed_band_rpm"]
        if lo is not None and hi is not None:
            lows.append(lo)
            highs.append(hi)
    return f"{min(lows):.0f}-{max(highs):.0f}" if lows else "n/a"


RATTLE_HEADER = ["case", "phase", "impacts", "impacts / s", "largest impact velocity [m/s]", "peak force [N]",
                 "energy lost [J]", "speed band [rpm]"]

RATTLE_NOTE = (
    "Per case and phase, over its pendula (the per-pendulum values are in cases/<name>.json, "
    "\"rattle\"): impacts: end-cap and end-stop strikes and roller landings after a lift-off "
    "(cpva_mbs.analysis.rattle); impacts / s over the phase; the largest approach speed at an "
    "impact's onset; the largest contact force of an impact; the energy the contacts dissipate "
    "(summed); the rotor speeds at the impacts' onsets. n/a: undefined (no impact, or the "
    "stored history cannot give the impacts). summary.csv has the same values per phase "
    "(impacts_<phase>, impacts_per_s_<phase>, max_impact_velocity_<phase>_m_s, "
    "peak_force_<phase>_n, energy_lost_<phase>_j).")


def rattle_rows(table: StudyTable, summaries: dict[str, dict]) -> tuple[list[list[str]], list[str]]:
    """The Rattle table's rows (one per case and phase; a case without metrics one row, its
    values ``n/a``) and the notes of the cases whose values are undefined."""
    rows, notes = [], []
    for r in table.rows:
        name = r["name"]
        if r["status"] != "complete":
            rows.append([name, r["status"], *["n/a"] * (len(RATTLE_HEADER) - 2)])
            continue
        rattle = (summaries.get(name) or {}).get(RATTLE_META)
        if not rattle or "totals" not in rattle:
            reason = (rattle or {}).get("undefined") or NO_CONTACT
            rows.append([name, "n/a", *["n/a"] * (len(RATTLE_HEADER) - 2)])
            notes.append(f"{name}: {reason}.")
            continue
        for phase, totals in rattle["totals"].items():
            rows.append([name, phase, _cell(totals.get("impacts")), _cell(totals.get("impacts_per_s"), 4),
                         _cell(totals.get("max_impact_velocity_m_s"), 3), _cell(totals.get("peak_force_n"), 4),
                         _cell(totals.get("energy_lost_j"), 3), _band(rattle, phase)])
        if rattle.get("unmonitored"):
            notes.append(f"{name}: no contact diagnostics for {', '.join(rattle['unmonitored'])}: their impacts "
                         "are not known.")
    return rows, notes


def rattle_blocks(run, table: StudyTable, files: ReportFiles) -> list[Block]:
    """The report's "Rattle" section: the table of :func:`rattle_rows` and its note; nothing
    when no case has rattle metrics (no run stores contact diagnostics)."""
    if not any(RATTLE_META in (s or {}) for s in run.summaries.values()):
        return []
    rows, notes = rattle_rows(table, run.summaries)
    blocks: list[Block] = [("h2", "Rattle"), ("table", RATTLE_HEADER, rows), ("p", RATTLE_NOTE)]
    if notes:
        blocks.append(("list", notes))
    return blocks


# -- the operating map's rattle figure -------------------------------------------------------
RATTLE_QUANTITY = "max_impact_velocity"
"""The map quantity the rattle figure colours (:meth:`OperatingMap.quantity`), m/s."""


def plot_rattle_map(omap: OperatingMap):
    """The map of the largest impact velocity over the analysis window (m/s, colour) of every
    point: :meth:`OperatingMap.plot` (filled contours, saturated points a red x, undefined
    points, whose history cannot give impacts, a grey square), with every point that has
    impacts drawn as a dot of its band's colour (also where its swing reaches the slot end)
    and the points without impacts as open green circles (gid ``"no-impacts:<group>"``).
    Returns the Figure."""
    fig = omap.plot(RATTLE_QUANTITY, threshold=None)
    mappable = next((c for ax in fig.axes for c in ax.collections if str(c.get_gid() or "").startswith("map:")),
                    None)
    values, impacts = omap.quantity(RATTLE_QUANTITY), omap.quantity("impacts")
    x, y = np.meshgrid(omap.speed_rpm, 100.0 * omap.load)
    one_d = len(omap.load) == 1 or len(omap.speed_rpm) == 1
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"][:len(omap.groups)]
    for g, (ax, group) in enumerate(zip(panels, omap.groups)):
        quiet = (omap.status[g] == "complete") & (impacts[g] == 0)
        if quiet.any() and one_d:  # a line over speed (or load): the marks along the bottom edge
            along = x[quiet] if len(omap.load) == 1 else y[quiet]
            ax.plot(along, np.full(len(along), 0.08), ls="none", marker="o", ms=7, mfc="white", mec="green",
                    mew=1.4, transform=ax.get_xaxis_transform(), gid=f"no-impacts:{group}")
        elif quiet.any():
            ax.plot(x[quiet], y[quiet], ls="none", marker="o", ms=7, mfc="white", mec="green", mew=1.4,
                    gid=f"no-impacts:{group}")
        # plot() draws the dots off the saturated points only; a complete run that reached the limit struck
        struck = np.isfinite(values[g]) & omap.saturated[g] & (omap.status[g] == "complete")
        if struck.any() and mappable is not None:
            levels = np.asarray(mappable.levels, float)
            band = np.clip(np.searchsorted(levels, values[g][struck], side="right") - 1, 0, len(levels) - 2)
            colours = mappable.cmap(mappable.norm(0.5 * (levels[band] + levels[band + 1])))
            dots = ax.scatter(x[struck], y[struck], c=colours, s=22, edgecolors="k", linewidths=0.4, zorder=3)
            dots.set_gid(f"struck:{group}")
    quiet_any = ((omap.status == "complete") & (impacts == 0)).any()
    if quiet_any and fig.legends:  # the figure's legend, with the points without impacts
        from matplotlib.lines import Line2D

        old = fig.legends[0]
        handles = [*old.legend_handles, Line2D([], [], ls="none", marker="o", mfc="white", mec="green", mew=1.4,
                                               label="no impacts")]
        labels = [t.get_text() for t in old.get_texts()] + ["no impacts"]
        old.remove()
        fig.legend(handles=handles, labels=labels, loc="outside lower center",
                   ncols=len(handles) if len(panels) > 1 else 3, fontsize=8, frameon=False)
    if fig.get_suptitle():  # two lines: a one-panel figure is narrow
        fig.suptitle(f"{omap.title + chr(10) if omap.title else ''}largest impact velocity [m/s] over speed and load",
                     fontsize=10)
    return fig


def _finite_max(values: Any) -> float:
    v = np.asarray(list(values), float)
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else float("nan")


def _json(value: float) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None
