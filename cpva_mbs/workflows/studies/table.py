"""The case table of a study: one row per case, read from the case summaries the runner wrote
(:func:`cpva_mbs.workflows.studies.runner.run_study`), as ``summary.csv`` and the report's bar chart and
sweep figure."""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

from cpva_mbs.core.fileio import write_text
from cpva_mbs.workflows.studies.cells import csv_number


def _first_seen(keys) -> list:
    """``keys`` without repeats, in the order first seen."""
    return list(dict.fromkeys(keys))


def _swing_rad(summary: dict) -> float | None:
    """The case's largest swing, rad (a start-up summary gives it in degrees, as its
    ``absorbers.max_swing_deg``)."""
    swing = summary.get("max_swing_rad")
    absorbers = summary.get("absorbers")
    if swing is None and isinstance(absorbers, dict) and "max_swing_deg" in absorbers:
        swing = math.radians(absorbers["max_swing_deg"])
    return swing


def _wall_time(summary: dict) -> float | None:
    """The case's own solver time, s (its baseline not included), else the run's."""
    own = summary.get("case_wall_time_s")
    return own if own is not None else summary.get("wall_time_s")


def case_row(name: str, s: dict) -> dict:
    """The table's row of case ``name`` from its summary ``s`` (keys: :class:`StudyTable`)."""
    swing = _swing_rad(s)
    return {
        "name": name,
        "label": s.get("label", name),
        "status": s.get("status", "?"),
        "percent": s.get("attenuation_percent"),
        "paper_percent": s.get("paper_percent"),
        "window_inside_ramp": bool(s.get("window_inside_ramp")),
        "swing_warning": s.get("swing_warning"),
        "speed_warning": s.get("speed_warning"),
        "orderwise": s.get("orderwise_percent", {}) or {},
        "max_swing_deg": math.degrees(swing) if isinstance(swing, (int, float)) else None,
        "wall_time_s": _wall_time(s),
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
        "metrics": s.get("values_out", {}) or {},
        "paper_values": s.get("paper_values", {}) or {},
    }


@dataclass
class StudyTable:
    """One row per case: what the report tabulates and plots.

    Attributes
    ----------
    rows : list of dict
        ``name, label, status, percent, paper_percent, orderwise (order -> %),
        max_swing_deg, wall_time_s, values (swept field -> value), error, note, contact``,
        ``metrics`` (output -> value) and ``paper_values`` (output -> the paper's value).
    swept_fields : tuple of str
    orders : tuple of str
        Every excitation order seen, as the order-wise columns.
    metrics : tuple of str
        Every output seen (a start-up study's metrics), in the order first seen.
    """

    rows: list[dict]
    swept_fields: tuple[str, ...] = ()
    orders: tuple[str, ...] = ()
    metrics: tuple[str, ...] = ()

    @classmethod
    def from_summaries(cls, summaries: dict[str, dict], swept_fields=()) -> "StudyTable":
        """The table of the case summaries (name -> summary), in their order."""
        rows = [case_row(name, s) for name, s in summaries.items()]
        orders = sorted(_first_seen(o for r in rows for o in r["orderwise"]), key=float)
        metrics = _first_seen(k for r in rows for k in r["metrics"])
        return cls(rows, tuple(swept_fields), tuple(orders), tuple(metrics))

    def _has_attenuation(self) -> bool:
        return any(r["percent"] is not None for r in self.rows) or not self.metrics

    def _paper_metrics(self) -> list[str]:
        return [k for k in self.metrics if any(k in r["paper_values"] for r in self.rows)]

    def _csv_header(self) -> list[str]:
        header = ["name", "label", "status", *self.swept_fields]
        if self._has_attenuation():
            header += ["attenuation_percent", "paper_percent", *[f"orderwise_percent_order_{o}" for o in self.orders]]
        return header + [*self.metrics, *[f"paper_{k}" for k in self._paper_metrics()], "max_swing_deg",
                         "wall_time_s", "error"]

    def _csv_row(self, r: dict) -> list:
        row = [r["name"], r["label"], r["status"], *[r["values"].get(f) for f in self.swept_fields]]
        if self._has_attenuation():
            row += [csv_number(r["percent"]), csv_number(r["paper_percent"]),
                    *[csv_number(r["orderwise"].get(o)) for o in self.orders]]
        return row + [*[csv_number(r["metrics"].get(k)) for k in self.metrics],
                      *[csv_number(r["paper_values"].get(k)) for k in self._paper_metrics()],
                      csv_number(r["max_swing_deg"]), csv_number(r["wall_time_s"]), r["error"] or ""]

    def to_csv(self, path: str | Path) -> Path:
        """All rows as CSV (%, deg, s), written atomically."""
        buf = io.StringIO()
        writer = csv.writer(buf)
        writer.writerow(self._csv_header())
        writer.writerows(self._csv_row(r) for r in self.rows)
        return write_text(Path(path), buf.getvalue())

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
