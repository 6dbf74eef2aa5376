"""The study report: what goes into it (:func:`write_report`), as Markdown and HTML (PNG
figures embedded), with a CSV of every case and the figures.

Everything here reads the files :func:`cpva_mbs.workflows.studies.runner.run_study` wrote (the case
summaries and their decimated curves); nothing recomputes physics. The sections of each kind
of study are in :mod:`~cpva_mbs.workflows.studies.attenuation_report`,
:mod:`~cpva_mbs.workflows.studies.map_report`, :mod:`~cpva_mbs.workflows.studies.monte_carlo_report` and
:mod:`~cpva_mbs.workflows.studies.paper_tables` (start-up); every kind's "Rattle" section is
:mod:`~cpva_mbs.workflows.studies.rattle_report`; :mod:`~cpva_mbs.workflows.studies.render` writes
the blocks as files.
"""
from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path

from cpva_mbs.workflows.studies.attenuation_report import attenuation_blocks
from cpva_mbs.workflows.studies.cells import percent_of_one
from cpva_mbs.workflows.studies.map_report import map_blocks
from cpva_mbs.workflows.studies.monte_carlo_report import monte_carlo_blocks
from cpva_mbs.workflows.studies.paper_tables import startup_blocks
from cpva_mbs.workflows.studies.rattle_report import rattle_blocks
from cpva_mbs.workflows.studies.render import Block, ReportFiles, html_page, markdown
from cpva_mbs.workflows.studies.table import StudyTable
from cpva_mbs.core.version import __version__


def _work_text(run) -> str:
    """What the run cost: wall time, simulations run and their time, parallel efficiency."""
    if not run.simulated:
        return f"every simulation from the cache of an earlier run ({run.wall_time_s:.1f} s to collect)"
    return (f"{run.wall_time_s:.1f} s wall, {run.simulated} simulation(s) run (the rest from the cache), "
            f"{run.cpu_time_s:.1f} s of simulation time, parallel efficiency {percent_of_one(run.parallel_efficiency)}")


def _header(run, table: StudyTable) -> list[Block]:
    """The title, source and description, and how, where and when the study ran."""
    study = run.study
    blocks: list[Block] = [("h1", study.title)]
    if study.source:
        blocks.append(("p", f"Source: {study.source}"))
    if study.description:
        blocks.append(("p", study.description))
    n_ok = sum(1 for r in table.rows if r["status"] == "complete")
    blocks.append(("p", (
        f"{len(table.rows)} cases, {n_ok} complete. Run on {os.cpu_count()} CPU(s) with {run.workers} worker(s): "
        f"{_work_text(run)}. cpva_mbs {__version__}, "
        f"{_dt.datetime.now(_dt.timezone.utc).isoformat(timespec='seconds')}.")))
    return blocks


def _kind_sections(study):
    """The sections function of the study's kind: ``(run, table, files) -> blocks``."""
    if study.analysis == "startup":
        return startup_blocks
    if study.operating_map is not None:
        return map_blocks
    if getattr(study, "monte_carlo", None) is not None:
        return monte_carlo_blocks
    return attenuation_blocks


def _sweep_blocks(run, table: StudyTable, files: ReportFiles) -> list[Block]:
    """The swept fields and the %Att over them (a map's grid is its own section)."""
    study = run.study
    if not study.swept_fields or study.operating_map is not None:
        return []
    blocks: list[Block] = [("h2", "Sweep"),
                           ("p", f"Swept: {', '.join(study.swept_fields)}; every case is in summary.csv.")]
    fig = table.plot_sweep(title=study.title) if files.figures else None
    if fig is not None:
        blocks.append(files.figure("sweep", fig, "sweep", "%Att over the swept fields"))
    return blocks


def _trouble_blocks(run, table: StudyTable) -> list[Block]:
    """The cases that did not finish, and the damaged files the runner found and replaced
    (:mod:`cpva_mbs.workflows.studies.runner`)."""
    blocks: list[Block] = []
    failed = [f"{r['name']} ({r['status']}): {r['error']}" for r in table.rows
              if r["status"] not in ("complete", "saturated")]
    if failed:
        blocks += [("h2", "Failed cases"), ("list", failed)]
    repaired = [f"{n}: {line}" for n, s in run.summaries.items() for line in s.get("repairs", [])]
    if repaired:
        blocks += [("h2", "Repaired files"), ("list", repaired)]
    return blocks


def write_report(run, *, figures: bool = True) -> dict[str, Path]:
    """Write ``report.md``, ``report.html``, ``summary.csv`` and the figures into ``run.out``.

    ``run`` is the :class:`cpva_mbs.workflows.studies.runner.StudyRun`. Returns name -> path.
    """
    import matplotlib

    matplotlib.use("Agg")

    files = ReportFiles(Path(run.out), figures)
    files.figure_dir.mkdir(parents=True, exist_ok=True)
    table = StudyTable.from_summaries(run.summaries, run.study.swept_fields)
    files.add("csv", table.to_csv(files.out / "summary.csv"))
    blocks = _header(run, table)
    blocks += _kind_sections(run.study)(run, table, files)
    blocks += rattle_blocks(run, table, files)
    blocks += _sweep_blocks(run, table, files)
    blocks += _trouble_blocks(run, table)
    files.text("markdown", "report.md", markdown(blocks, files.out))
    files.text("html", "report.html", html_page(blocks, run.study.title))
    return files.written
