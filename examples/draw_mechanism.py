"""Draw a roller-in-slot absorber in a pose: the convergent CS model of the morphology paper
(models/cirelli_morphologies/cs_conv_order1.toml, eight pendula) with every pendulum swung by
SWING rad of link rotation, in the rotor frame at true scale (mm): rotor outline, kidney slots
with their end caps (the stops) and roller-centre paths, rollers and pendulum bodies
(:func:`cpva_mbs.plots.plot_mechanism`).

Writes OUT/mechanism_cs_conv_order1.png (the README's still: ``--out docs``) and prints the
roller centres of the first pendulum.

    python examples/draw_mechanism.py [--out DIR] [--quick]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import cpva_mbs as cm  # noqa: E402
from cpva_mbs.plots.mechanism import model_shapes, plot_mechanism  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "cirelli_morphologies" / "cs_conv_order1.toml"
SWING = 0.2
"""Swing of every pendulum, rad of link A's rotation (the slots end at +-0.3 rad)."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results") / "mechanism", help="output folder")
    parser.add_argument("--quick", action="store_true", help="no effect (a drawing is quick); for the example tests")
    args = parser.parse_args(argv)
    model = cm.load_model(MODEL)
    state = {0: [SWING]}  # one swing for the group: every pendulum
    fig = plot_mechanism(model, state, title=f"{model.meta.title}: every pendulum at a swing of {SWING} rad "
                                             "(rotor frame, true scale)")
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "mechanism_cs_conv_order1.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    for shape in model_shapes(model, state):
        if shape.role == "roller" and shape.tag.startswith("roller_slot[0].0."):
            x, y = shape.centre * 1e3
            print(f"roller {shape.tag}: centre ({x:.4f}, {y:.4f}) mm, radius {shape.radius * 1e3:.3f} mm")
    print(f"written: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
