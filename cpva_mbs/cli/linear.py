"""``cpva-mbs linear MODEL``: the linearised model at its speed -- natural frequencies, mode
shapes, optionally a Campbell sweep -- and the forced-response and Campbell figures."""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from cpva_mbs.cli.common import NO_LIMITS_HELP, default_out_dir, strict_json
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.core.errors import ModelError

NAME = "linear"


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``linear`` subcommand to an argparse subparser collection."""
    lin = subparsers.add_parser(NAME, help="linear analysis: natural frequencies, Campbell diagram, forced response")
    lin.add_argument("model", help="model file (TOML)")
    lin.add_argument("--speeds", default=None, metavar="A:B:N",
                     help="Campbell sweep from A to B rpm in N speeds (e.g. 0:3000:50)")
    lin.add_argument("--out", type=Path, default=None, help="output folder for figures (default: results/<model>_linear)")
    lin.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    lin.add_argument("--no-plots", action="store_true", help="skip the figures")
    lin.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)
    return lin


def _parse_speeds(text: str) -> list[float]:
    """``--speeds A:B:N``: N speeds from A to B rpm."""
    import numpy as np

    parts = text.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ModelError(f"expected A:B:N (rpm, rpm, count), got {text!r}", field="--speeds") from None
    if not (0 <= a < b and n >= 2 and math.isfinite(b)):
        raise ModelError(f"expected 0 <= A < B and N >= 2, got {text!r}", field="--speeds")
    from cpva_mbs.run.guards import check_linear

    check_linear(None, n)  # N is refused before the speeds are even allocated
    return list(np.linspace(a, b, n))


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    import numpy as np

    import cpva_mbs as cm
    from cpva_mbs.analysis.linear import LinearChain, natural_frequencies
    from cpva_mbs.analysis.linear.whole_model import linear_system, model_campbell, model_forced_response

    model = cm.load_model(args.model)
    speeds = _parse_speeds(args.speeds) if args.speeds else None
    from cpva_mbs.run.guards import check_linear

    check_linear(model)  # every pendulum becomes a coordinate: refuse a huge model before building it
    system = linear_system(model)
    modes = natural_frequencies(system)
    freqs = [float(f) for f in modes.frequencies_hz]
    names = list(system.dof_names)
    dominant = ["rigid-body rotation" if f == 0.0 else names[int(np.argmax(np.abs(modes.shapes[:, i])))]
                for i, f in enumerate(freqs)]
    out: dict = {
        "model": str(args.model),
        "speed_rpm": model.rotor.speed_rpm,
        "natural_frequencies_hz": freqs,
        "dof_names": names,
        "dof_descriptions": list(system.dof_descriptions),
        "dominant_coordinates": dominant,
        "mode_shapes": [[float(v) for v in modes.shapes[:, i]] for i in range(len(freqs))],
        "linear_model_notes": list(system.notes),
    }
    if system.dmf_pair is not None:
        primary, secondary = system.dmf_pair
        twists = [float(modes.shapes[secondary, i] - modes.shapes[primary, i]) for i in range(len(freqs))]
        # round-off (~1e-11 in the rigid-body mode, ~1e-19 in antisymmetric pendulum modes) is 0
        out["dmf_relative_angle"] = [0.0 if f == 0.0 or abs(t) < 1e-9 else t for f, t in zip(freqs, twists)]
    if model.rotor.omega0 is not None:
        out["dmf_omega0_hz"] = model.rotor.omega0 / (2 * math.pi)
    point = model.rotor.dmf_operating_point()
    if point is not None:
        out["dmf_operating_point"] = {"mean_torque_n_m": point.torque, "angle_rad": point.angle,
                                      "stage": point.label, "stiffness_n_m_per_rad": point.stiffness}
    camp = None
    if speeds is not None:
        # The rigid-body mode needs speed > 0 only for the pendulum stiffness; 0 rpm is fine.
        camp = model_campbell(model, speeds)
        out["campbell"] = {
            "speeds_rpm": [float(x) for x in camp.speeds_rpm],
            "frequencies_hz": camp.frequencies_hz.tolist(),
            "orders": list(camp.orders),
            "veering": [
                {"speed_rpm": v.speed_rpm, "gap_hz": v.gap_hz, "frequency_hz": v.frequency_hz, "lower_mode": v.lower_mode}
                for v in camp.veering()
            ],
            "crossings": {
                f"{o:g}": [{"speed_rpm": c.speed_rpm, "frequency_hz": c.frequency_hz, "mode": c.mode}
                           for c in camp.crossings(o)]
                for o in camp.orders
            },
        }
    if not args.no_plots:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        stem = Path(args.model).stem
        folder = args.out if args.out is not None else default_out_dir(args.model, "linear")
        folder.mkdir(parents=True, exist_ok=True)
        chain = isinstance(model.rotor.linear_model(), LinearChain)
        if chain:
            # every chain mode, from below the lowest to above the highest, on a log axis
            lowest = min(f for f in freqs if f > 0) if any(f > 0 for f in freqs) else 1.0
            omega = 2 * math.pi * np.geomspace(lowest / 5.0, 1.25 * max(freqs), 4000)
        else:
            top = max(list(model.excitation.orders) + [2.0]) * 2.5 * model.speed
            omega = np.linspace(top / 2000, top, 2000)
        response = model_forced_response(model, omega)
        ax = response.plot(x="hz" if chain else "auto")
        if chain:
            ax.set_xscale("log")
            ax.set_title(f"{model.meta.title}\nforced response at {model.rotor.speed_rpm:g} rpm, engine torque "
                         "shared by the cranks", fontsize=9)
        else:
            ax.set_title(f"{model.meta.title}\nforced response at {model.rotor.speed_rpm:g} rpm", fontsize=9)
        path = folder / f"{stem}_forced_response.png"
        ax.figure.tight_layout()
        ax.figure.savefig(path, dpi=120)
        plt.close(ax.figure)
        out["files"] = {"forced_response_figure": str(path)}
        if camp is not None:
            ax = camp.plot()
            ax.set_title(f"{model.meta.title}\nCampbell diagram (o: resonance, x: veering)", fontsize=9)
            ax.figure.tight_layout()
            path = folder / f"{stem}_campbell.png"
            ax.figure.savefig(path, dpi=120)
            plt.close(ax.figure)
            out["files"]["campbell_figure"] = str(path)
    if args.json:
        print(json.dumps(strict_json(out), allow_nan=False))
        return ExitCode.OK
    print(f"{model.meta.title}: linearised at {model.rotor.speed_rpm:g} rpm, {len(names)} coordinates "
          "(angles about the steady rotation, rad):")
    width = max(len(n) for n in names)
    for name, text in zip(names, system.dof_descriptions):
        print(f"  {name:<{width}}  {text.split(': ', 1)[-1]}")
    for note in system.notes:
        print(f"note: {note}")
    twist = out.get("dmf_relative_angle")
    header = f"{'mode':>5} {'frequency [Hz]':>15}  {'dominant coordinate':<{max(width, 19)}}"
    print(header + "  DMF relative angle" if twist is not None else header.rstrip())
    for i, f in enumerate(freqs):
        row = f"{i:>5} {f:15.4f}  {dominant[i]:<{max(width, 19)}}"
        print(row + f"  {twist[i]:+.3g}" if twist is not None else row.rstrip())
    if twist is not None:
        print("(mode shapes scaled to 1 at the dominant coordinate; DMF relative angle = secondary - primary in that "
              "scale)")
    if camp is not None:
        for v in out["campbell"]["veering"]:
            print(f"veering near {v['speed_rpm']:.1f} rpm: gap {v['gap_hz']:.3f} Hz at {v['frequency_hz']:.3f} Hz")
        for order, crossings in out["campbell"]["crossings"].items():
            for c in crossings:
                print(f"order {order} line crosses mode {c['mode']} at {c['speed_rpm']:.1f} rpm "
                      f"({c['frequency_hz']:.3f} Hz)")
    if "files" in out:
        print("figures: " + ", ".join(out["files"].values()))
    return ExitCode.OK
