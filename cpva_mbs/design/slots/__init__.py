"""Slot synthesis for the constructive roller-in-slot CPVA (CS-CPVA): geometry, contact, export.

Pure NumPy/SciPy geometry; no Exudyn, no physics. SI units inside (m, rad); the SVG and DXF
exports are in mm. One module per question, all names re-exported here:

* :mod:`~cpva_mbs.design.slots.paths`: where the roller centre goes (centre paths);
* :mod:`~cpva_mbs.design.slots.denman`: Denman's path family and paths through user points;
* :mod:`~cpva_mbs.design.slots.contact`: how far a roller penetrates (edges and caps);
* :mod:`~cpva_mbs.design.slots.synthesis`: which slot keeps the roller on its path;
* :mod:`~cpva_mbs.design.slots.four_bar`: the two slots of a trapezoidal four-bar;
* :mod:`~cpva_mbs.design.slots.export`: SVG and DXF files, and the drawing (by
  :mod:`cpva_mbs.plots.design`).

Background (docs/theory.md §4, paper §2.2)
------------------------------------
Each link of the trapezoidal four-bar (:mod:`cpva_mbs.design.trapezoidal`) is replaced by a
roller whose centre is joined to the pendulum at A (or B). The roller rolls in a kidney-shaped
slot cut in the rotor whose load-bearing edge makes the roller centre follow the joint's path:
for the four-bar a circle of radius ``l'`` about A0 (or B0). The code is written for *any*
smooth centre path (:class:`CentrePath`), so epicycloidal or tautochronic paths can be added
later; :class:`CircularPath` is the exact, analytic case the four-bar needs.

Slot convention
---------------
With ``n(s)`` the unit path normal pointing to the load-bearing side, ``r`` the roller radius
and ``c >= 0`` the clearance:

* **outer (load-bearing) edge** ``p(s) + r n(s)``: the link was in tension under centrifugal
  load, so the roller presses away from the centre of curvature of its path (away from A0).
  A roller whose centre is on the path touches it with zero penetration;
* **inner edge** ``p(s) − (r + c) n(s)``: a roller on the path clears it by ``c``;
* **end caps**: semicircles of radius ``R_c = r + c/2`` centred on the slot's mid-line
  ``m(s) = p(s) − (c/2) n(s)`` at the end parameters ``s_min``, ``s_max``. The slot is then
  exactly the tube of radius ``R_c`` about the mid-line segment — the shape an end mill of
  diameter ``2r + c`` cuts — with a tangent-continuous outline, so the contact normal turns
  continuously from the edges onto the caps. A roller whose centre is on the path (pressed on
  the outer edge) or touching the inner edge touches the cap exactly when its centre reaches
  the end parameter; past it, the cap penetration grows (as ``t²/c`` for a tangential overshoot
  ``t << c``, then linearly): the ends stop the roller centre at ``s_min``/``s_max`` to within
  ``c/2`` along the path.

Contact quantities (``penetration > 0`` means overlap) follow from the tube picture: the roller
centre ``q`` is free inside the tube of radius ``c/2`` about the mid-line, and the penetration
is ``dist(q, mid-line segment) − c/2`` (:meth:`Slot.contact`). For a circular path of radius
``l'`` about A0 and ``ρ = |q − A0|`` this is ``δ_outer = (ρ + r) − (l' + r) = ρ − l'`` and
``δ_inner = (l' − r − c) − (ρ − r) = l' − c − ρ`` (:func:`circular_slot_gap`).
"""
from cpva_mbs.design.slots.bifilar import (TranslatedPath, bifilar_slots, neighbour_separation, slot_separation,
                                           translated_path)
from cpva_mbs.design.slots.contact import (
    CapGap,
    EdgeGap,
    SlotContact,
    SlotFeature,
    circular_cap_gap,
    circular_slot_gap,
    path_gap,
)
from cpva_mbs.design.slots.denman import (
    DENMAN_SHAPES,
    DenmanPath,
    denman_lambda,
    denman_path,
    points_path,
)
from cpva_mbs.design.slots.export import export_dxf, export_svg, plot_slots
from cpva_mbs.design.slots.four_bar import SlotPair, slots_for_trapezoid
from cpva_mbs.design.slots.paths import CentrePath, CircularPath, ParametricPath
from cpva_mbs.design.slots.synthesis import Slot, synthesize_slot

__all__ = [
    "CentrePath",
    "CircularPath",
    "ParametricPath",
    "TranslatedPath",
    "DenmanPath",
    "DENMAN_SHAPES",
    "denman_lambda",
    "denman_path",
    "points_path",
    "Slot",
    "SlotPair",
    "SlotFeature",
    "SlotContact",
    "EdgeGap",
    "CapGap",
    "synthesize_slot",
    "circular_slot_gap",
    "circular_cap_gap",
    "path_gap",
    "slots_for_trapezoid",
    "bifilar_slots",
    "neighbour_separation",
    "slot_separation",
    "translated_path",
    "export_svg",
    "export_dxf",
    "plot_slots",
]
