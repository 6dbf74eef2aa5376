"""Roller sizing of the CS (roller-in-slot) models: the contact length for which the project's
Hertz fit gives the paper's contact law, F = 240000 N/mm^1.08 * δ^1.08.

For every roller group of the six CS models: the roller (radius r from ``RADII``; diameter 2r)
in the slot's outer edge (groove diameter 2(l' + r)), steel (E 210 GPa, ν 0.3, 7850 kg/m^3),
fitted at twice its static load at the model's speed (875 rpm), as
``RollerSlotGroup.hertz_contact`` does. The length comes from
``cpva_mbs.contact.contact_length_for_stiffness`` (criterion "fixed_exponent": the fit with its
exponent fixed at 1.08 gives k = 240000 N/mm^1.08; the "fit_load" criterion, where the free
fit crosses the paper law at the fit load, is printed for comparison). The static load includes
the rollers' own centrifugal load, so length, mass (7850 π r² L, a solid cylinder whose whole
length carries) and load are iterated to a fixed point.

The convergent and divergent rows of an order share one roller: its length is the geometric mean
of the two rows' lengths (k is nearly proportional to L, so the two rows then deviate equally
in log), rounded to 0.1 mm. Printed per row: static load, the row's own fitted length, the
shared length, the mass, the k it gives (fixed exponent 1.08, and the free fit's k and exponent),
the linear order with and without the rollers, and whether the model file holds this roller.

    python benchmarks/bench_roller_sizing.py [--quick]

``--quick`` is accepted for the benchmark runner and changes nothing (the script takes < 1 s).
"""
from __future__ import annotations

import math
from dataclasses import replace

from _common import MODELS, parser, timed

import cpva_mbs as cm
from cpva_mbs.contact import contact_length_for_stiffness, fit_hertz_contact
from cpva_mbs.contact.normal import MM_PER_M

CASES = ("cs_conv_order1", "cs_dive_order1", "cs_conv_order2", "cs_dive_order2", "cs_conv_orders12", "cs_dive_orders12")
PAPER_K_MM = 2.4e5  # N/mm^1.08
PAPER_M = 1.08
PAPER_K = PAPER_K_MM * MM_PER_M**PAPER_M  # N/m^1.08
DENSITY = 7850.0  # kg/m^3, steel
E, NU = 210e9, 0.3
RADII = {1: 5e-3, 2: 4e-3}  # m, per tuned order; kept from the original models (well below l')
ROUND = 1e-4  # m: shared lengths rounded to 0.1 mm


def _order(group) -> int:
    """Tuned order of a group: its trapezoidal order without rollers, rounded (1 or 2)."""
    return round(group.t_group().design().linear_order)


def with_roller(group, radius: float, length: float):
    """The group with a solid steel roller of ``radius`` x ``length`` (m): mass, ½ m r²."""
    mass = DENSITY * math.pi * radius**2 * length
    return replace(group, roller_radius=radius, roller_mass=mass, roller_inertia=0.5 * mass * radius**2)


def diameters(group) -> tuple[float, float]:
    """Groove (outer slot edge) and roller diameters, m."""
    r = group.roller_radius
    return 2.0 * (group.geometry.link_length + r), 2.0 * r


def row_length(group, speed: float, criterion: str = "fixed_exponent", iterations: int = 20) -> tuple[float, float]:
    """Self-consistent length (m) and static load (N) of one row: L -> mass -> load -> L."""
    radius = RADII[_order(group)]
    length = 2.0 * radius
    for _ in range(iterations):
        g = with_roller(group, radius, length)
        _, load = g.static_loads(speed)
        new = contact_length_for_stiffness(PAPER_K, PAPER_M, *diameters(g), E, NU, static_load=load, criterion=criterion)
        if abs(new / length - 1.0) < 1e-12:
            break
        length = new
    return new, load


def sizing():
    """Rows (one per group of each case) and the shared roller per order."""
    rows = []
    for name in CASES:
        model = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml")
        for index, group in enumerate(model.absorbers):
            length, load = row_length(group, model.speed)
            length_f, _ = row_length(group, model.speed, "fit_load")
            rows.append(dict(case=name, index=index, order=_order(group), group=group, speed=model.speed,
                             rpm=model.speed * 30.0 / math.pi, length=length, length_fit_load=length_f, load=load))
    shared = {}
    for order in sorted(RADII):
        # the distinct geometries of this order (the orders12 files repeat the single-order rows)
        lengths = {round(r["group"].geometry.link_length, 9): r["length"] for r in rows if r["order"] == order}
        mean = math.exp(sum(math.log(v) for v in lengths.values()) / len(lengths))
        shared[order] = ROUND * round(mean / ROUND)
    for r in rows:
        g = with_roller(r["group"], RADII[r["order"]], shared[r["order"]])
        _, load = g.static_loads(r["speed"])
        D1, D2 = diameters(g)
        fixed = fit_hertz_contact(D1, D2, shared[r["order"]], E, NU, static_load=load, exponent=PAPER_M)
        free = fit_hertz_contact(D1, D2, shared[r["order"]], E, NU, static_load=load)
        file_group = r["group"]
        r.update(
            shared=shared[r["order"]], sized=g, shared_load=load, k_mm=fixed.stiffness_mm,
            free_k_mm=free.stiffness_mm, free_m=free.exponent, fit_error=free.max_relative_error,
            order_without=g.t_group().design().linear_order, order_with=g.predicted_linear_order(),
            in_file=(math.isclose(file_group.roller_radius, g.roller_radius, rel_tol=1e-9)
                     and math.isclose(file_group.roller_mass, g.roller_mass, rel_tol=5e-3)
                     and math.isclose(file_group.roller_inertia, g.roller_inertia, rel_tol=1e-2)),
        )
    return rows, shared


def main() -> int:
    p = parser(__doc__)
    p.parse_args()
    (rows, shared), wall = timed(sizing)
    print(f"CS roller sizing: Hertz fit at 2 x static load, target k = {PAPER_K_MM:.0f} N/mm^{PAPER_M} "
          f"({PAPER_K:.4g} N/m^{PAPER_M}), steel E = {E / 1e9:.0f} GPa, nu = {NU}, {DENSITY:.0f} kg/m^3")
    print(f"{'case':<17} {'grp':>3} {'ord':>3} {'rpm':>5} {'l_ mm':>6} {'r mm':>5} {'F_s N':>7} {'L_row mm':>8} "
          f"{'(fit load)':>10} {'L mm':>5} {'m g':>5} {'k N/mm^1.08':>11} {'dev':>6} {'free k N/mm^m1':>14} "
          f"{'m1':>6} {'err':>6} {'order -/+ rollers':>17} {'file':>4}")
    for r in rows:
        g = r["sized"]
        print(f"{r['case']:<17} {r['index']:>3} {r['order']:>3} {r['rpm']:5.0f} {g.geometry.link_length * 1e3:6.2f} "
              f"{g.roller_radius * 1e3:5.1f} {r['shared_load']:7.2f} {r['length'] * 1e3:8.3f} "
              f"{r['length_fit_load'] * 1e3:10.3f} {r['shared'] * 1e3:5.1f} {g.roller_mass * 1e3:5.2f} "
              f"{r['k_mm']:11.4g} {r['k_mm'] / PAPER_K_MM - 1:+6.1%} {r['free_k_mm']:14.4g} {r['free_m']:6.4f} "
              f"{r['fit_error']:6.2%} {r['order_without']:8.4f} {r['order_with']:8.4f} "
              f"{'yes' if r['in_file'] else 'NO':>4}")
    for order, length in shared.items():
        radius = RADII[order]
        mass = DENSITY * math.pi * radius**2 * length
        devs = [r["k_mm"] / PAPER_K_MM - 1 for r in rows if r["order"] == order]
        print(f"order {order} roller: r = {radius * 1e3:g} mm, L = {length * 1e3:.1f} mm, m = {mass * 1e3:.2f} g, "
              f"I = {0.5 * mass * radius**2:.4g} kg m^2; k within {min(devs):+.1%} .. {max(devs):+.1%} of the paper's")
    print(f"wall {wall:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
