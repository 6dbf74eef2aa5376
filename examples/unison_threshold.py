"""Non-unison motion of identical pendula (docs/theory.md §11): sweep the order-1 torque for
pendula tuned exactly to order 1 and for pendula overtuned to order 1.03, and find the torque
above which they stop moving in unison. Two families:

* ``point_mass``: four point masses on circular paths (models/robust_design/pm_unison_*.toml);
* ``tautochrone``: four bifilar roller pendula on a Denman tautochrone path, on a light rotor
  (models/robust_design/rp_unison_*.toml), the absorbers of the classical result that exactly
  tuned tautochronic pendula lose unison above a critical torque and slightly overtuned ones
  keep it.

Each pendulum is started with a slightly different swing. For each design and torque it runs
the pendula and, as the reference of the unison response alone, one pendulum with their total
mass (a motion with no room for the pendula to differ). A torque where the pendula split while
the single pendulum keeps a bounded swing is a loss of stability of the unison response
(symmetry breaking); one where the single pendulum turns over (or reaches its slot end) as
well is the end of the unison response itself.

Prints, per design, the grid torques, the spreads and the threshold (refined by bisection), and
writes OUT/unison_threshold.png (point masses) and OUT/unison_threshold_tautochrone.png:
amplitude spread vs torque for both designs of a family.

    python examples/unison_threshold.py [--out DIR] [--quick] [--family point_mass|tautochrone|both]
"""
from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cpva_mbs as cm  # noqa: E402
from cpva_mbs.analysis.unison import AMPLITUDE_TOLERANCE, unison  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FAMILIES = {
    # family: (design -> model file, torque grid (full, --quick) in N m, prefix of printed names, figure)
    "point_mass": ({"tuned": ROOT / "models" / "robust_design" / "pm_unison_tuned.toml",
                    "overtuned": ROOT / "models" / "robust_design" / "pm_unison_overtuned.toml"},
                   (np.arange(20.0, 46.0, 1.0), np.arange(20.0, 46.0, 5.0)), "",
                   "unison_threshold.png", "Four identical point-mass pendula"),
    # --quick: one torque above the tuned pendula's threshold (exercises the path, no bisection)
    "tautochrone": ({"tuned": ROOT / "models" / "robust_design" / "rp_unison_tuned.toml",
                     "overtuned": ROOT / "models" / "robust_design" / "rp_unison_overtuned.toml"},
                    (np.arange(5.0, 41.0, 2.5), np.array([20.0])), "tautochrone ",
                    "unison_threshold_tautochrone.png", "Four identical tautochronic roller pendula (light rotor)"),
}

SCALED_FIELDS = ("mass", "inertia", "roller_mass", "roller_inertia", "damping", "bearing_damping")
"""Per-pendulum fields that add up in the single pendulum of the total mass (where a design has them)."""


def at_torque(model, torque: float):
    """``model`` with its order-1 torque amplitude set to ``torque`` (N m)."""
    return replace(model, excitation=replace(model.excitation, amplitudes=(float(torque),)))


def single_pendulum(model):
    """The unison response alone: one pendulum of the group's total mass (rollers, inertia and
    damping summed as well), started at the mean initial swing."""
    groups = model.absorbers
    total = {f: sum(getattr(g, f) * g.count for g in groups) for f in SCALED_FIELDS if hasattr(groups[0], f)}
    lone = replace(groups[0], **total, initial_swing=float(np.mean([g.initial_swing for g in groups])),
                   angle_offset=0.0)
    return replace(model, absorbers=(lone,))


def spread(model, torque: float):
    """(in_unison, amplitude spread, mean amplitude at order 1, largest |swing|) at ``torque`` (swings in the
    group's swing unit: rad, or m of arc length for a roller path)."""
    result = cm.simulate(at_torque(model, torque), progress=False)
    u = unison(result)
    return u.in_unison, u.amplitude_spread, float(np.abs(u.mean[0, 0])), float(np.abs(u.swing).max())


def threshold(model, low: float, high: float, steps: int) -> float:
    """Bisection between a torque in unison (``low``) and one that is not (``high``), N m."""
    for _ in range(steps):
        mid = 0.5 * (low + high)
        if spread(model, mid)[0]:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)


def lone_peak(model, torque: float) -> tuple[float, bool]:
    """Largest steady |swing| of the single pendulum of the total mass at ``torque`` and whether
    its response still exists (bounded below a quarter turn, or inside its slot)."""
    try:
        lone = cm.simulate(at_torque(single_pendulum(model), torque), progress=False)
    except cm.SimulationError:  # a roller pendulum that reaches its slot end
        return float("nan"), False
    peak = float(np.abs(lone.swing[lone.time >= lone.meta["steady_from"]]).max())
    limit = model.absorbers[0].swing_limit() if hasattr(model.absorbers[0], "swing_limit") else None
    return peak, peak < (limit if limit is not None else math.pi / 2)


def sweep_family(family: str, quick: bool, out: Path) -> None:
    """Sweep both designs of ``family``, print the rows and thresholds, write its figure."""
    models, grids, prefix, figure, title = FAMILIES[family]
    torques = grids[1] if quick else grids[0]
    steps = 3 if quick else 8
    fig, ax = plt.subplots(figsize=(7.5, 4.8), layout="constrained")
    for design, path in models.items():
        name = prefix + design
        model = cm.load_model(path)
        group = model.absorbers[0]
        order = group.linear_order if hasattr(group, "linear_order") else group.predicted_linear_order()
        unit = "m" if group.morphology == "roller_path" else "rad"  # arc length or angle
        rows = [(t, *spread(model, t)) for t in torques]
        for t, ok, s, a, peak in rows:
            print(f"{name} (tuning order {order:.3f}): T = {t:.2f} N m: amplitude spread {s:.3e}, "
                  f"mean swing at order 1 {a:.4f} {unit}, max |swing| {peak:.3g} {unit}, {'unison' if ok else 'NON-UNISON'}")
        ax.semilogy([r[0] for r in rows], [max(r[2], 1e-16) for r in rows], "o-", label=f"{design} (n = {order:.2f})")
        lost = [k for k, r in enumerate(rows) if not r[1]]
        if not lost:
            print(f"{name}: in unison at every torque of {torques[0]:.1f}-{torques[-1]:.1f} N m")
            continue
        if lost[0] == 0:
            print(f"{name}: not in unison already at the lowest torque, {torques[0]:.1f} N m (no bracket to refine)")
            continue
        k = lost[0]
        found = threshold(model, rows[k - 1][0], rows[k][0], steps)
        below = spread(model, found - 0.5 * (rows[k][0] - rows[k - 1][0]) / 2 ** steps)
        peak, exists = lone_peak(model, found)
        mechanism = ("the unison response is still bounded there: symmetry breaking" if exists
                     else "the unison response itself turns over there")
        print(f"{name}: unison lost above T = {found:.2f} N m (mean swing at order 1 just below: {below[2]:.4f} {unit}); "
              f"single pendulum of the total mass at that torque: max |swing| {peak:.3g} {unit} ({mechanism})")
    ax.axhline(AMPLITUDE_TOLERANCE, color="0.4", ls="--", lw=0.8, label="tolerance")
    ax.set_xlabel("order-1 torque amplitude [N m]")
    ax.set_ylabel("amplitude spread max |ratio - 1| [-]")
    ax.set_title(f"{title}: spread between pendula vs torque")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.savefig(out / figure, dpi=120)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("results") / "unison_threshold")
    parser.add_argument("--quick", action="store_true", help="coarser sweep and bisection (used by the tests)")
    parser.add_argument("--family", choices=(*FAMILIES, "both"), default="both",
                        help="point masses on circles, tautochronic roller pendula, or both (default)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for family in (FAMILIES if args.family == "both" else (args.family,)):
        sweep_family(family, args.quick, args.out)
    print(f"figures written to {args.out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
