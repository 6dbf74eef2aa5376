"""``cpva-mbs design MODEL``: the design quantities of each absorber group, and with ``--out``
its design figures (order vs swing amplitude; roller-slot outlines and drawings; for every model
``<stem>_mechanism.png``, the mechanism at its central pose and both swing limits).

For roller-path (bifilar, Denman path) groups it also prints the path (shape, lambda, vertex
radius), the linear order and the free-swing order at 25/50/75/100 % of ``max_travel``, with the
circle and the tautochrone of the same ``rho0`` and tuning beside it; ``--out`` writes
``<stem>_group<i>_path_order.png`` (order vs arc-length amplitude of the three paths) and the two
slot outlines for a travel of ``±max_travel`` (:func:`cpva_mbs.design.slots.bifilar_slots`):
``<stem>_group<i>_slots_A.csv``/``_B.csv`` (m), ``.svg``/``.dxf`` (mm) and a ``.png`` drawing.

Every file written is printed as a ``written: <path>`` line (``--json``: ``files``). Groups are
counted from 0, as in the printed ``[i]``, the file names and the model paths
(``absorbers.<i>``), in the figure titles and legends too.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from cpva_mbs.cli.common import strict_json
from cpva_mbs.cli.exit_codes import ExitCode

NAME = "design"


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``design`` subcommand to an argparse subparser collection."""
    des = subparsers.add_parser(NAME, help="print the design quantities of each absorber group "
                                           "(roller-path groups: order vs amplitude of the path, circle "
                                           "and tautochrone)")
    des.add_argument("model", help="model file (TOML)")
    des.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    des.add_argument("--out", type=Path, default=None,
                     help="write design figures here: the mechanism at its central pose and both swing "
                          "limits (<stem>_mechanism.png); order vs swing amplitude of trapezoidal and "
                          "roller-slot groups and the CS slot outlines; for roller-path groups order vs "
                          "arc-length amplitude against circle and tautochrone, and the two slot "
                          "outlines (CSV, SVG, DXF, PNG)")
    return des


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    import cpva_mbs as cm

    model = cm.load_model(args.model)
    rows = [group.design_for(tuple(model.excitation.orders)).to_dict() for group in model.absorbers]
    curves = {i: path_order_curves(group) for i, group in enumerate(model.absorbers) if group.path_design}
    files: dict[str, str] = {}
    warnings: list[str] = []
    for i, group in enumerate(model.absorbers):  # slots of neighbouring pendula on one carrier
        gap = group.neighbour_slot_gap()
        if gap is not None:
            rows[i]["neighbour_slot_gap_m"] = gap
            if not gap > 0.0:
                warnings.append(f"[{i}] {group.morphology}: the slots of neighbouring pendula overlap by "
                                f"{-gap * 1e3:.3g} mm ({group.count} pendula 360/{group.count} deg apart): their "
                                "cut-outs merge and the carrier loses the edges between them; fewer pendula, a "
                                "shorter travel or narrower slots separate them")
    if args.out is not None:
        stem = Path(args.model).stem
        files = _design_figures(model, args.out, stem)
        files.update(_mechanism_figure(model, args.out, stem))
        path_files, path_warnings = _roller_path_outputs(model, curves, args.out, stem)
        warnings += path_warnings
        files.update(path_files)
    if args.json:
        out = {"model": str(args.model), "speed_rpm": model.rotor.speed_rpm, "absorbers": rows}
        if files:
            out["files"] = files
        if warnings:
            out["warnings"] = warnings
        print(json.dumps(strict_json(out), allow_nan=False))
        return ExitCode.OK
    print(model.meta.title)
    if not rows:
        print("(no absorber groups)")
    for i, row in enumerate(rows):
        legend = model.absorbers[i].display_name()  # the name in figure legends, when it differs
        named = row["morphology"] if legend == row["morphology"] else f"{row['morphology']} ({legend})"
        print(f"[{i}] {named} x{row['count']}: linear order {row['linear_order']:.5f} "
              f"(point mass {row['linear_order_point_mass']:.5f}); equivalent r' = {row['equivalent_pivot_radius'] * 1e3:.3f} mm, "
              f"rho = {row['equivalent_length'] * 1e3:.3f} mm, m = {row['equivalent_mass']:.4f} kg")
        if "linear_order_without_rollers" in row:
            line = f"    without rollers {row['linear_order_without_rollers']:.5f}"
            if row.get("target_order") is not None:
                line += f"; target {row['target_order']:g} ({100 * row['order_error']:+.3f} %)"
                if row.get("link_length_for_target") is not None:
                    line += (f"; slot radius l' {row['link_length'] * 1e3:.3f} mm -> "
                             f"{row['link_length_for_target'] * 1e3:.3f} mm meets it")
            print(line)
        if i in curves:
            for line in curves[i].summary_lines():
                print(f"    {line}")
    for message in warnings:
        print(f"warning: {message}")
    for path in files.values():
        print(f"written: {path}")
    return ExitCode.OK


TRAVEL_FRACTIONS = (0.25, 0.5, 0.75, 1.0)
"""Fractions of ``max_travel`` at which the text output gives the order."""

_CURVE_POINTS = 41
"""Amplitudes of the order curves, 0..max_travel inclusive; 41 puts every TRAVEL_FRACTION on
the grid (indices 10, 20, 30, 40)."""


@dataclasses.dataclass(frozen=True)
class PathOrderCurves:
    """Free-swing order vs arc-length amplitude of one roller-path group and of the circle and
    tautochrone of the same ``rho0`` and tuning (the data of the ``_path_order`` figure).

    Attributes
    ----------
    amplitude : tuple of float
        Arc-length amplitudes (m), ``0..max_travel``.
    orders : dict of str to tuple of float
        Label -> order at each amplitude (dimensionless); the group's own path first. At zero
        amplitude the linear order (the limit of the period integral, which needs an amplitude
        > 0).
    shapes : dict of str to str
        Label -> ``"this"``, ``"circle"`` or ``"tautochrone"``.
    linear_order : float
        Of the group (rollers included; the same for every member of the family).
    max_travel : float
        m of arc length.
    shape : str
        The group's shape, or ``"lambda"`` when given by ``lambda``.
    lambda_value, vertex_radius : float
        The group's ``lambda`` (dimensionless) and vertex radius ``R0`` (m).
    """

    amplitude: tuple[float, ...]
    orders: dict[str, tuple[float, ...]]
    shapes: dict[str, str]
    linear_order: float
    max_travel: float
    shape: str
    lambda_value: float
    vertex_radius: float

    def at_fractions(self, label: str) -> list[float]:
        """Order of ``label`` at :data:`TRAVEL_FRACTIONS` of ``max_travel``."""
        step = len(self.amplitude) - 1
        return [self.orders[label][round(f * step)] for f in TRAVEL_FRACTIONS]

    def summary_lines(self) -> list[str]:
        """The text output: path, linear order, order at the travel fractions (all paths)."""
        percent = "/".join(f"{100 * f:g}" for f in TRAVEL_FRACTIONS)
        own = next(iter(self.orders))
        lines = [f"path {self.shape} (lambda {self.lambda_value:.5f}), vertex radius "
                 f"{self.vertex_radius * 1e3:.3f} mm, linear order {self.linear_order:.5f}; order at "
                 f"{percent} % of max_travel {self.max_travel * 1e3:.3f} mm: "
                 + " ".join(f"{o:.5f}" for o in self.at_fractions(own))]
        others = [f"{self.shapes[k]} " + " ".join(f"{o:.5f}" for o in self.at_fractions(k))
                  for k in self.orders if k != own]
        if others:
            lines.append("same rho0 and tuning: " + "; ".join(others))
        return lines


def path_order_curves(group, points: int = _CURVE_POINTS) -> PathOrderCurves:
    """:class:`PathOrderCurves` of a roller-path group: its own path, and the circle
    (``lambda = 0``) and tautochrone of the same ``rho0``, vertex radius or tuning order and
    travel (each a copy of the group with only the shape changed; a comparison path whose
    travel the group's checks reject, e.g. past the tautochrone's cusp, is left out, as is one
    equal to the group's own path)."""
    import numpy as np

    from cpva_mbs.core.errors import ModelError

    travel = group.max_travel
    amplitude = np.linspace(0.0, travel, int(points))

    def curve(g) -> tuple[float, ...]:
        return (float(g.predicted_linear_order()),) + tuple(float(o) for o in g.order_vs_amplitude(amplitude[1:]))

    lam = group.lambda_value
    name = group.shape if group.shape is not None else "lambda"
    own = f"this path: {name} (lambda {lam:.4g})"
    orders, shapes = {own: curve(group)}, {own: "this"}
    for shape in ("circle", "tautochrone"):
        try:
            other = dataclasses.replace(group, shape=shape, lambda_=None)
        except ModelError:
            continue
        if abs(other.lambda_value - lam) <= 1e-12:
            continue
        label = f"{shape} (lambda {other.lambda_value:.4g})"
        orders[label], shapes[label] = curve(other), shape
    return PathOrderCurves(tuple(float(a) for a in amplitude), orders, shapes,
                           float(group.predicted_linear_order()), float(travel), name, float(lam),
                           float(group.vertex_radius_value))


def _roller_path_outputs(model, curves: dict[int, PathOrderCurves], out: Path,
                         stem: str) -> tuple[dict[str, str], list[str]]:
    """Per roller-path group: the order figure and the slot outlines (CSV per slot, SVG, DXF,
    PNG drawing) for a travel of ``±max_travel``; returns (files, warnings). A warning says
    when the two slots overlap (their cut-outs merge and the load-bearing edges are lost where
    they cross), with the travel up to which they stay apart."""
    if not curves:
        return {}, []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cpva_mbs.design.slots import bifilar_slots, plot_slots, slot_separation
    from cpva_mbs.plots.design import plot_path_order_comparison

    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    warnings: list[str] = []
    for i, data in curves.items():
        group = model.absorbers[i]
        ax = plot_path_order_comparison(
            data.amplitude, data.orders, linear_order=data.linear_order,
            title=f"{model.meta.title}\ngroup {i}: {data.shape} path vs circle and tautochrone, rollers included")
        ax.figure.set_layout_engine("constrained")
        path = out / f"{stem}_group{i}_path_order.png"
        ax.figure.savefig(path, dpi=120)
        plt.close(ax.figure)
        files[f"group{i}_path_order_figure"] = str(path)

        clearance = group.slot_clearance
        centre = group.path()

        def slots_for(travel: float):
            return bifilar_slots(centre, group.half_spacing, group.roller_radius, clearance, -travel, travel,
                                 allow_overlap=True)

        try:
            slots = slots_for(group.max_travel)
        except ValueError as exc:
            raise ValueError(f"absorbers[{i}] ({group.morphology}): cannot cut its slots: {exc}") from None
        gap = slot_separation(*slots)
        if not gap > 0.0:
            warnings.append(f"[{i}] {group.morphology}: {_overlap_message(slots_for, gap, group)}")
        ax = plot_slots(slots, title=f"{model.meta.title}\ngroup {i}: slots A (+h e_t) and B (rotor frame)")
        files.update(_slot_files(slots, ax.figure, out / f"{stem}_group{i}_slots", f"group{i}_slots"))
        plt.close(ax.figure)
    return files, warnings


def _slot_files(slots, figure, base: Path, key: str) -> dict[str, str]:
    """Write a group's slot outlines: one CSV per slot (``<base>_A.csv``, ``<base>_B.csv``, m),
    the SVG and DXF drawings (mm) and ``figure`` as PNG; returns each file's path by name
    (``<key>_A_csv``, ``<key>_B_csv``, ``<key>_svg``, ``<key>_dxf``, ``<key>_png``)."""
    from cpva_mbs.design.slots import export_dxf, export_svg

    files: dict[str, str] = {}
    for slot in slots:
        tag = slot.name[-1]
        path = Path(f"{base}_{tag}.csv")
        slot.to_csv(path)
        files[f"{key}_{tag}_csv"] = str(path)
    files[f"{key}_svg"] = str(export_svg(slots, f"{base}.svg"))
    files[f"{key}_dxf"] = str(export_dxf(slots, f"{base}.dxf"))
    figure.set_layout_engine("constrained")
    figure.savefig(f"{base}.png", dpi=120)
    files[f"{key}_png"] = f"{base}.png"
    return files


def _overlap_message(slots_for, gap: float, group) -> str:
    """Why the slots overlap, with the travel up to which they stay apart (bisection, 0.1 %)."""
    from cpva_mbs.design.slots import slot_separation

    lo, hi = 0.0, group.max_travel
    while hi - lo > 1e-3 * group.max_travel:
        mid = 0.5 * (lo + hi)
        if slot_separation(*slots_for(mid)) > 0.0:
            lo = mid
        else:
            hi = mid
    return (f"its two slots overlap by {-gap * 1e3:.3f} mm (half_spacing {group.half_spacing * 1e3:.3f} mm is too "
            f"small for max_travel {group.max_travel * 1e3:.3f} mm): the cut-outs merge and each roller loses its "
            f"load-bearing edge where the other slot crosses it; they stay apart up to a travel of "
            f"{lo * 1e3:.3f} mm")


FADED = 0.3
"""Opacity of the swing-limit poses in the mechanism figure (the central pose: 1)."""


def _mechanism_figure(model, out: Path, stem: str) -> dict[str, str]:
    """``<stem>_mechanism.png``: the model drawn at true scale in the rotor frame (mm,
    :mod:`cpva_mbs.plots.mechanism`), every pendulum at its central pose and, faded, at both
    swing limits of its group (:meth:`~cpva_mbs.components.morphologies.AbsorberGroup.swing_limit`: a slot
    end, a four-bar's usable range, a roller path's travel; a group without one, e.g. a point
    mass without stops, at its central pose only)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cpva_mbs.plots.common import new_axes
    from cpva_mbs.plots.mechanism import mechanism_artists, setup_mechanism_axes

    out.mkdir(parents=True, exist_ok=True)
    limits = {i: group.swing_limit() for i, group in enumerate(model.absorbers)}
    limits = {i: float(v) for i, v in limits.items() if v is not None}
    ax = new_axes(None, (8.5, 6.5), layout="constrained")
    what = "central pose and both swing limits (faded)" if limits else "central pose"
    setup_mechanism_axes(ax, model, title=f"{model.meta.title}\nmechanism, rotor frame: {what}")
    for sign in (-1.0, 1.0):
        if limits:
            mechanism_artists(ax, model, {i: [sign * v] for i, v in limits.items()}, alpha=FADED)
    mechanism_artists(ax, model, None)
    path = out / f"{stem}_mechanism.png"
    ax.figure.savefig(path, dpi=120)
    plt.close(ax.figure)
    return {"mechanism_figure": str(path)}


def _design_figures(model, out: Path, stem: str) -> dict[str, str]:
    """Order vs equivalent swing amplitude of every trapezoidal (T) group and of the slot path
    of every roller-slot (CS) group against the circle of the same linear order (the exact
    energy integral of the design module; for CS the four-bar without the rollers, whose
    linear order with rollers is given in the legend); for CS groups also the slot outlines
    (CSV, SVG, DXF) and a drawing of rotor, slots, rollers and pendulum. Titles name the model
    and the morphology."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from cpva_mbs.design.slots import plot_slots
    from cpva_mbs.design.trapezoidal import compare_order_vs_amplitude

    geoms, kinds = {}, {}
    for i, group in enumerate(model.absorbers):
        geometry = group.four_bar_geometry()
        if geometry is None:  # no four-bar (a roller path: _roller_path_outputs)
            continue
        design = group.design()
        config = design.extra.get("configuration", "")
        kind = group.display_name()
        slot_path = "linear_order_without_rollers" in design.extra  # rollers: the four-bar is their slot path
        if slot_path:
            label = (f"group {i}: {config} {kind} slot path, rollers excluded (n = "
                     f"{design.extra['linear_order_without_rollers']:.4g}; with rollers {design.linear_order:.4g})")
            kinds.setdefault(f"{kind}-CPVA slot path (four-bar, rollers excluded)", slot_path)
        else:
            label = f"group {i}: {config} {kind} (n = {design.linear_order:.4g})"
            kinds.setdefault(f"{kind}-CPVA", slot_path)
        geoms[label] = geometry
    if not geoms:
        return {}
    out.mkdir(parents=True, exist_ok=True)
    paths = " and ".join(sorted(kinds, key=kinds.get))  # four-bar paths first, then slot paths
    comparison = compare_order_vs_amplitude(geoms, np.linspace(0.0, 0.4, 41))
    ax = comparison.plot(title=f"{model.meta.title}\norder vs amplitude: {paths} vs circular path")
    ax.legend(fontsize=7)
    ax.figure.set_layout_engine("constrained")
    path = out / f"{stem}_order_vs_amplitude.png"
    ax.figure.savefig(path, dpi=120)
    plt.close(ax.figure)
    files = {"order_vs_amplitude_figure": str(path)}
    for i, group in enumerate(model.absorbers):
        geometry = group.four_bar_geometry()
        slots = group.slots() if geometry is not None else None
        if slots is None:  # the slots cut along a four-bar's path (CS)
            continue
        ax = plot_slots(slots, geom=geometry, pendulum_pose_betas=list(group.swing_range()) + [0.0],
                        title=f"{model.meta.title}\n{group.display_name()} group {i}: slots, rollers and pendulum "
                              "(rotor frame)")
        files.update(_slot_files(slots, ax.figure, out / f"{stem}_group{i}_slots", f"group{i}_slots"))
        plt.close(ax.figure)
    return files
