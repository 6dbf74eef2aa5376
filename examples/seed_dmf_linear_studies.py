"""The seed paper's linear studies of a DMF with a CPVA on its secondary (docs/theory.md §6).

Writes three figures to OUT (default results/seed_linear/):
  * campbell.png      natural frequencies vs speed with the order-2 line (eigenvalue veering)
  * tuning.png        secondary amplitude vs sigma = omega/omega0 for pendula tuned around order 2
                      (the seed's Fig. 3)
  * comparison.png    equal total inertia: torsional absorber only, DMF only, CPVA only,
                      DMF + CPVA (the seed's Fig. 5)
and prints the numbers that describe them.

    python examples/seed_dmf_linear_studies.py [--out DIR] [--quick]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cpva_mbs as cm  # noqa: E402
from cpva_mbs.workflows.studies.seed_linear import configuration_comparison, seed_dmf, seed_pendulum, tuning_study  # noqa: E402
from cpva_mbs.analysis.linear.whole_model import model_campbell  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("results") / "seed_linear")
    parser.add_argument("--quick", action="store_true", help="coarser sweeps (used by the tests)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    points = 60 if args.quick else 600

    model = cm.load_model(ROOT / "models" / "mall_dmf_cpva" / "seed_dmf_cpva_order2.toml")
    rotor = model.rotor
    print(f"DMF alone: omega0 = sqrt(k (J1+J2)/(J1 J2)) = {rotor.omega0:.3f} rad/s = {rotor.omega0 / (2 * np.pi):.3f} Hz")
    camp = model_campbell(model, np.linspace(0.0, 3000.0, points))
    for v in camp.veering():
        print(f"veering at {v.speed_rpm:.1f} rpm: gap {v.gap_hz:.3f} Hz around {v.frequency_hz:.3f} Hz")
    for c in camp.crossings(2.0):
        print(f"order-2 resonance at {c.speed_rpm:.1f} rpm ({c.frequency_hz:.3f} Hz)")
    ax = camp.plot()
    ax.figure.savefig(args.out / "campbell.png", dpi=120)
    plt.close(ax.figure)

    study = tuning_study(rotor=seed_dmf(), pendulum=seed_pendulum(2.0), sigma=np.linspace(0.05, 1.6, points * 4))
    ax = study.plot()
    ax.figure.savefig(args.out / "tuning.png", dpi=120)
    plt.close(ax.figure)
    for n, zeros in zip(study.tuned_orders, study.antiresonance_sigma):
        print(f"tuning study at 300 rpm, pendulum tuned to order {n:.2f}: secondary minima at sigma = "
              + ", ".join(f"{z:.4f}" for z in np.atleast_1d(zeros)))

    comparison = configuration_comparison(rotor=seed_dmf(), pendulum=seed_pendulum(2.1))
    ax = comparison.plot()
    ax.figure.savefig(args.out / "comparison.png", dpi=120)
    plt.close(ax.figure)
    print(f"figures written to {args.out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
