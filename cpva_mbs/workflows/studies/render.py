"""How a study report's blocks and figures become files: ``report.md``, ``report.html`` (the
template ``templates/report.html.j2``, figures embedded) and the PNG figures.

A block is a tuple whose first item is its kind:

* ``("h1" | "h2" | "h3", text)``: a heading;
* ``("p", text)``: a paragraph (none when ``text`` is empty);
* ``("list", items)``: a bulleted list of strings;
* ``("table", header, rows)``: a table, ``rows`` a list of lists of cells;
* ``("img", path, caption)``: a PNG figure written by :meth:`ReportFiles.figure`.
"""
from __future__ import annotations

import base64
import functools
import html
import os
from dataclasses import dataclass, field
from pathlib import Path

import jinja2

from cpva_mbs.core.fileio import atomic_open, write_text

Block = tuple
"""One piece of a report (the module docstring lists the kinds)."""

FIGURE_DPI = 110
"""Resolution of the report's PNG figures, dots per inch."""


@dataclass
class ReportFiles:
    """The files a report writes into its folder ``out``, by name (what
    :func:`cpva_mbs.workflows.studies.report.write_report` returns).

    Attributes
    ----------
    out : Path
        The study's output folder; figures go to ``out/figures``.
    figures : bool
        Whether the report draws its figures.
    written : dict
        Name -> path of every file written so far, in the order written.
    """

    out: Path
    figures: bool
    written: dict[str, Path] = field(default_factory=dict)

    @property
    def figure_dir(self) -> Path:
        return self.out / "figures"

    def add(self, name: str, path: Path) -> Path:
        """Record ``path``, a file written into the folder, under ``name``."""
        self.written[name] = path
        return path

    def text(self, name: str, filename: str, text: str) -> Path:
        """Write ``text`` to ``out/filename`` (atomically) and record it under ``name``."""
        return self.add(name, write_text(self.out / filename, text))

    def figure(self, name: str, fig, stem: str, caption: str) -> Block:
        """Save the matplotlib figure ``fig`` as ``figures/<stem>.png``, close it, record it
        under ``name`` and return its ``"img"`` block."""
        import matplotlib.pyplot as plt

        path = self.figure_dir / f"{stem}.png"
        with atomic_open(path, "wb") as fh:
            fig.savefig(fh, dpi=FIGURE_DPI, format="png")
        plt.close(fig)
        return ("img", self.add(name, path), caption)


def _heading(block: Block, out: Path) -> list[str]:
    return ["#" * int(block[0][1]) + " " + block[1], ""]


def _paragraph(block: Block, out: Path) -> list[str]:
    return [block[1], ""] if block[1] else []


def _bullets(block: Block, out: Path) -> list[str]:
    return [f"- {item}" for item in block[1]] + [""]


def _table(block: Block, out: Path) -> list[str]:
    header, rows = block[1], block[2]
    return ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|",
            *["| " + " | ".join(str(c) for c in row) + " |" for row in rows], ""]


def _image(block: Block, out: Path) -> list[str]:
    return [f"![{block[2]}]({os.path.relpath(block[1], out)})", ""]


_MARKDOWN = {"h1": _heading, "h2": _heading, "h3": _heading, "p": _paragraph, "list": _bullets, "table": _table,
             "img": _image}
"""Block kind -> its Markdown lines."""


def markdown(blocks: list[Block], out: Path) -> str:
    """The blocks as Markdown, figures linked relative to the report's folder ``out``."""
    lines: list[str] = []
    for block in blocks:
        lines += _MARKDOWN[block[0]](block, out)
    return "\n".join(lines)


def html_page(blocks: list[Block], title: str) -> str:
    """The blocks as one HTML page titled ``title`` (``templates/report.html.j2``), the
    figures embedded as base64 PNG."""
    embedded = [("img", base64.b64encode(Path(b[1]).read_bytes()).decode("ascii"), b[2]) if b[0] == "img" else b
                for b in blocks]
    return _templates().get_template("report.html.j2").render(blocks=embedded, title=title)


@functools.cache
def _templates() -> jinja2.Environment:
    """The package's report templates; every value a template writes goes through
    :func:`html.escape` (``finalize``), so a template holds no unescaped text."""
    return jinja2.Environment(loader=jinja2.PackageLoader("cpva_mbs.workflows.studies", "templates"), autoescape=False,
                              finalize=lambda value: html.escape(str(value)), trim_blocks=True, lstrip_blocks=True,
                              undefined=jinja2.StrictUndefined)
