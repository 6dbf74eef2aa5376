"""``cpva-mbs startup MODEL [--out DIR] [--json]``: simulate an engine start-up of a
``driveline`` model (:func:`cpva_mbs.workflows.startup.simulate_startup`), print the phase metrics (the
start-up paper's a_A1max ... gamma, max DMF angle, speed fluctuation) and write the figures
(speeds, DMF angle, 2nd-order acceleration vs time and vs speed, like the paper's Figs 7-17).
A model with a key-off (``[rotor.stop]``) adds the stop phase and prints its line: time to rest,
compression pulses passed, rock-back, max DMF angle and speed fluctuation. A run with end stops
or roller contacts prints the rattle metrics per pendulum and phase (start, idle, stop), writes
them to the JSON (``"rattle"``) and adds the impact raster and the swing-with-stops figures; a
run whose pendula have no contact diagnostics says so in one line (``"rattle_note"``).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from cpva_mbs.cli.common import default_out_dir, strict_json
from cpva_mbs.cli.exit_codes import ExitCode

NAME = "startup"


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``startup`` subcommand to an argparse subparser collection."""
    from cpva_mbs.modelfile.registry import ROTORS

    types = " or ".join(f'"{name}"' for name, cls in ROTORS.items() if cls.start_up)  # Rotor.start_up
    p = subparsers.add_parser(NAME, help="engine start-up of a driveline model: phases A/B/C (and the stop after a key-off) and their metrics")
    p.add_argument("model", help=f"model file (TOML) with [rotor] type = {types}")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: results/<model name>_startup)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the table")
    p.add_argument("--end-time", type=float, default=None, help="override simulation.end_time, s")
    p.add_argument("--step", type=float, default=None, help="override the fixed time step, s")
    p.add_argument("--phases", default=None, metavar="A_END:C_START",
                   help="phase boundaries in s (e.g. 0.4:3), or 'detect' to detect them; default: the model "
                        "file's [analysis] phases, else detected")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _phases(text: str | None, end_time: float):
    """``--phases``: None (the model file's, else detected), ``"detect"`` or a Phases."""
    from cpva_mbs.analysis.startup import Phases
    from cpva_mbs.workflows.startup import DETECT

    if text is None:
        return None
    if text.strip().lower() == DETECT:
        return DETECT
    try:
        a_end, c_start = (float(v) for v in text.split(":"))
        return Phases(a_end, c_start, end_time, detected=False)
    except ValueError as exc:
        raise ValueError(f"--phases: expected A_END:C_START in s with 0 < A_END < C_START < end time, or "
                         f"'detect' ({exc})") from None


def _phase_line(report) -> str:
    """Which phase bounds the metrics use, and what detection found."""
    p = report.phases
    source = report.extra.get("phases_source", "detected" if p.detected else "given")
    how = {"model file": "from the model file's [analysis] phases", "given": "from --phases",
           "detected": "detected"}.get(source, source)
    line = f"phases ({how}): A 0-{p.a_end:.3g} s, B {p.a_end:.3g}-{p.c_start:.3g} s, C {p.c_start:.3g}-{p.c_end:.3g} s"
    if p.key_off is not None:
        line += f", stop {p.key_off:.3g}-{p.end:.3g} s (key-off)"
    found = report.extra.get("detected_phases") or {}
    if source != "detected" and "a_end" in found:
        line += (f"; detected: starter released at {found['a_end']:.3f} s, idle settled within 1 % from "
                 f"{found['c_start']:.3f} s")
    elif source != "detected" and "error" in found:
        line += f"; not detectable: {found['error']}"
    return line


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (errors propagate to :func:`cpva_mbs.cli.main`)."""
    import cpva_mbs as cm
    from cpva_mbs.workflows.startup import simulate_startup

    for name in ("end_time", "step"):
        value = getattr(args, name, None)
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"--{name.replace('_', '-')}: expected a number > 0, got {value}")
    model = cm.load_model(args.model)
    end_time = args.end_time or model.simulation.end_time
    phases = _phases(args.phases, end_time)
    key_off = getattr(model.rotor, "key_off_time", None)
    if not isinstance(phases, (str, type(None))) and key_off is not None and key_off < end_time \
            and not phases.c_start < key_off:
        raise ValueError(f"--phases: phase C starts at {phases.c_start:g} s, not before the key-off "
                         f"(rotor.stop.key_off_time = {key_off:g} s)")
    from cpva_mbs.run.guards import writable_dir

    out = writable_dir(args.out or default_out_dir(args.model, "startup"), "--out")  # before the run
    failed = out / f"{Path(args.model).stem}_failed.npz"  # the run up to a failure or Ctrl-C
    failed.unlink(missing_ok=True)
    result, report = simulate_startup(model, end_time=args.end_time, step=args.step, phases=phases,
                                      progress=False if args.quiet or args.json else None, failed_result_path=failed)
    result.save(out / "result.npz")
    report.save_json(out / "startup.json")
    figures = []
    if not args.no_plots:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        for fig in report.plot(out):
            figures.append(str(out / f"{fig.get_label()}.png"))
            plt.close(fig)
        figures.sort()
    if args.json:
        print(json.dumps(strict_json({**report.to_dict(), "out": str(out), "figures": figures}), allow_nan=False))
    else:
        print(model.meta.title)
        print(_phase_line(report))
        print(report.table())
        if report.stop is not None:
            print(report.stop_line())
        print("paper metrics: " + ", ".join(f"{k} = {v:.4g}" for k, v in report.paper_metrics().items()))
        swing = report.extra.get("absorbers") or {}
        if swing:
            print("pendula max |swing| per phase [rad]: "
                  + ", ".join(f"{k}: {max(v):.3f}" for k, v in swing["max_swing_rad"].items())
                  + "; turns over the pivot: "
                  + ", ".join(f"{k}: {max(v)}" for k, v in swing["turns_over_pivot"].items()))
            contact = swing.get("contact_max")
            print("end stop / contact: " + (", ".join(f"{k} max {v:.3g}" for k, v in contact.items()) if contact
                                            else "none (the morphology has no swing limit)"))
        rattle = report.rattle_table()
        if rattle:
            print(rattle)
        print(f"written to {out}/")
    return ExitCode.OK
