"""How does a slot leave the program? Outlines as SVG and DXF R12 drawings (mm), written
atomically, and a Matplotlib drawing handed off to :func:`cpva_mbs.plots.design.plot_slots`.

Both are plain text written here, not by ezdxf: ezdxf leaves ``$INSUNITS`` out of an R12 file
(its R2000 file is 3.4 times the size) and writes no SVG, and it reads these DXF files in mm.
"""
from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Sequence
from xml.sax.saxutils import escape

import numpy as np
from numpy.typing import NDArray

from cpva_mbs.design.slots._vectors import _finite

if TYPE_CHECKING:  # the Slot class imports this module (its to_svg/to_dxf)
    from cpva_mbs.design.slots.synthesis import Slot
    from cpva_mbs.design.trapezoidal import TrapezoidGeometry

__all__ = ["DXF_INSUNITS_MM", "export_dxf", "export_svg", "plot_slots"]

DXF_INSUNITS_MM = 4
"""The DXF header's ``$INSUNITS`` code of the drawings :func:`export_dxf` writes: 4 = millimetres."""

_FloatArray = NDArray[np.float64]


def _atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same directory + os.replace."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                               dir=target.parent if str(target.parent) else ".")
    try:
        from cpva_mbs.core.fileio import current_umask

        try:  # the permissions of a plain open (0o666 less the umask), not mkstemp's 0o600
            os.fchmod(fd, 0o666 & ~current_umask())
        except OSError:
            pass
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return target


def _copies(slots: Iterable[Slot], copies: int) -> list[tuple[str, _FloatArray, _FloatArray]]:
    """(label, outline, centre path) of each slot, rotated into ``copies`` evenly spaced seats."""
    if int(copies) != copies or copies < 1:
        raise ValueError(f"copies must be an integer >= 1, got {copies!r}")
    out = []
    for k in range(int(copies)):
        ang = 2.0 * math.pi * k / copies
        rot = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
        for i, sl in enumerate(slots):
            centre = sl.path.point(np.linspace(sl.s_min, sl.s_max, len(sl.outer_edge)))
            label = f"{sl.name or i}-{k}" if copies > 1 else f"{sl.name or i}"
            out.append((label, sl.outline() @ rot.T, centre @ rot.T))
    return out


def export_svg(slots: Iterable[Slot], path: str | os.PathLike[str], *,
               rotor_radius: float | None = None, scale: float = 1.0, copies: int = 1,
               show_paths: bool = True, margin: float = 0.005) -> Path:
    """Write a standalone SVG of the rotor disc and the slots (drawing units mm).

    Parameters
    ----------
    slots : iterable of Slot
        E.g. a :class:`SlotPair`.
    path : path-like
        Output file, written atomically (temporary file + ``os.replace``).
    rotor_radius : float, optional
        Rotor outline radius (m), drawn as a circle about the origin (the rotor axis).
    scale : float
        Print scale: ``width``/``height`` are ``scale`` times the true size in mm (1 = 1:1).
    copies : int
        Pendulum seats evenly spaced about the axis (e.g. 2 for a symmetric pair); each gets a
        rotated copy of ``slots``.
    show_paths : bool
        Also draw the roller-centre paths (dashed polylines).
    margin : float
        Border around the drawing (m).

    Returns
    -------
    Path

    Notes
    -----
    ``viewBox`` is in mm with SVG's y axis down, so ``y_svg = −y_mm``. Each slot is a
    ``<polygon id="slot-…">`` whose points are :meth:`Slot.outline` without the repeated
    closing point (a polygon closes itself).
    """
    if not (scale > 0 and math.isfinite(scale)):
        raise ValueError(f"scale must be > 0, got {scale!r}")
    items = _copies(list(slots), copies)
    pts = [o for _, o, _ in items]
    if rotor_radius is not None:
        R = _finite("rotor_radius", rotor_radius, "m")
        pts.append(np.array([[-R, -R], [R, R]]))
    if not pts:
        raise ValueError("nothing to draw: no slots and no rotor_radius")
    allp = np.concatenate(pts) * 1e3
    x0, y0 = allp.min(axis=0) - margin * 1e3
    x1, y1 = allp.max(axis=0) + margin * 1e3
    w, h = x1 - x0, y1 - y0

    def fmt(a: _FloatArray) -> str:
        return " ".join(f"{x * 1e3:.6f},{-y * 1e3:.6f}" for x, y in a)

    body = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{w * scale:.6f}mm" '
        f'height="{h * scale:.6f}mm" viewBox="{x0:.6f} {-y1:.6f} {w:.6f} {h:.6f}">',
        "<title>CS-CPVA rotor slots (mm, rotor frame, y up)</title>",
        '<g fill="none" stroke="black" stroke-width="0.1">',
    ]
    if rotor_radius is not None:
        body.append(f'<circle id="rotor" cx="0" cy="0" r="{rotor_radius * 1e3:.6f}"/>')
    body.append('<path id="axis" d="M -2 0 L 2 0 M 0 -2 L 0 2" stroke="gray"/>')
    for label, outline, centre in items:
        lab = escape(label, {'"': "&quot;"})
        body.append(f'<polygon id="slot-{lab}" points="{fmt(outline[:-1])}"/>')
        if show_paths:
            body.append(f'<polyline id="path-{lab}" stroke="blue" stroke-dasharray="1 0.5" '
                        f'stroke-width="0.05" points="{fmt(centre)}"/>')
    body += ["</g>", "</svg>"]
    return _atomic_write_text(path, "\n".join(body) + "\n")


def export_dxf(slots: Iterable[Slot], path: str | os.PathLike[str], *,
               rotor_radius: float | None = None, copies: int = 1) -> Path:
    """Write the slots (and rotor circle) as a minimal ASCII DXF R12 file, in mm.

    Each slot outline is a closed ``POLYLINE`` (flag 70 = 1) of ``VERTEX`` entities followed by
    ``SEQEND`` on layer ``SLOTS`` — R12 has no ``LWPOLYLINE`` (R14+), and every DXF reader
    takes this form. The rotor is a ``CIRCLE`` on layer ``ROTOR``. Written atomically. The
    numbers are mm, and the header says so: ``$INSUNITS`` = :data:`DXF_INSUNITS_MM` (4,
    millimetres; the drawing-units variable of AutoCAD 2000 and later, which R12 readers skip
    and later readers, e.g. ezdxf and LibreCAD, apply) and ``$MEASUREMENT`` = 1 (metric).
    ``copies`` as :func:`export_svg`.
    """
    rows: list[str] = ["0", "SECTION", "2", "HEADER", "9", "$ACADVER", "1", "AC1009",
                       "9", "$INSUNITS", "70", str(DXF_INSUNITS_MM), "9", "$MEASUREMENT", "70", "1",
                       "0", "ENDSEC", "0", "SECTION", "2", "ENTITIES"]
    for _, outline, _ in _copies(list(slots), copies):
        rows += ["0", "POLYLINE", "8", "SLOTS", "66", "1", "70", "1",
                 "10", "0.0", "20", "0.0", "30", "0.0"]
        for x, y in outline[:-1] * 1e3:
            rows += ["0", "VERTEX", "8", "SLOTS", "10", f"{x:.6f}", "20", f"{y:.6f}",
                     "30", "0.0"]
        rows += ["0", "SEQEND", "8", "SLOTS"]
    if rotor_radius is not None:
        R = _finite("rotor_radius", rotor_radius, "m")
        rows += ["0", "CIRCLE", "8", "ROTOR", "10", "0.0", "20", "0.0", "30", "0.0",
                 "40", f"{R * 1e3:.6f}"]
    rows += ["0", "ENDSEC", "0", "EOF"]
    return _atomic_write_text(path, "\n".join(rows) + "\n")


def plot_slots(slots: Iterable[Slot], *, geom: TrapezoidGeometry | None = None,
               rotor_radius: float | None = None,
               pendulum_pose_betas: Sequence[float] | None = None, ax: Any = None,
               show_paths: bool = True, title: str | None = None) -> Any:
    """Draw the rotor outline, slots, centre paths, rollers and (with ``geom``) the pendulum;
    returns the Axes (mm, equal aspect). See :func:`cpva_mbs.plots.design.plot_slots`."""
    from cpva_mbs.plots.design import plot_slots as draw  # lazy: plots/ sits above design/

    return draw(slots, geom=geom, rotor_radius=rotor_radius, pendulum_pose_betas=pendulum_pose_betas,
                ax=ax, show_paths=show_paths, title=title)
