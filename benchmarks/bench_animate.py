"""Animation speed: a 10 s excerpt of the paper's convergent CS order-1 case (8 roller-slot
pendula) at 25 frames/s (250 frames, GIF, rotor frame, the default 512 x 640 pixels),
rendered from the compact result the command line stores.

Target: <= 30 s wall on one core. The reference in the same process is
the same excerpt at half the frame rate: the wall ratio (25 / 12.5 frames/s, ideal 2) shows
that the cost is per frame, not a fixed overhead. The load average is printed at the start
and the end (the other core's load moves the absolute walls). ``--quick``: a 1 s excerpt.

    python benchmarks/bench_animate.py [--quick]
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from _common import MODELS, load_avg, parser, pin_one_core, timed

import cpva_mbs as cm
from cpva_mbs.plots.animation import animate



def main() -> int:
    args = parser(__doc__).parse_args()
    pin_one_core()
    excerpt = 1.0 if args.quick else 10.0
    fps = 25.0
    model = cm.load_model(MODELS / "cirelli_morphologies" / "cs_conv_order1.toml").with_end_time(excerpt + 0.5)
    result = cm.simulate(model, progress=False, full_history=False)
    start, end = 0.5, 0.5 + excerpt
    print(f"animation benchmark: {excerpt:g} s excerpt of {model.meta.title!r} at {fps:g} frames/s, one core "
          f"(target <= 30 s wall for 10 s); load average {load_avg()}")
    walls = {}
    with tempfile.TemporaryDirectory() as folder:
        for rate in (fps, fps / 2):
            path = Path(folder) / f"bench_{rate:g}.gif"
            _, wall = timed(animate, result, model, path, start=start, end=end, fps=rate)
            frames = int(round(rate * excerpt))
            walls[rate] = wall
            print(f"{rate:5.1f} frames/s: {frames} frames in wall {wall:.2f} s ({1e3 * wall / frames:.1f} ms per frame), "
                  f"{path.stat().st_size / 1e6:.2f} MB")
    print(f"wall ratio (full / half frame rate): {walls[fps] / walls[fps / 2]:.3f} (ideal 2)")
    print(f"load average at the end {load_avg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
