"""The ``cpva-mbs`` command.

Exit codes: 0 success, 2 bad input (model file, arguments, a run beyond the size limits of
:mod:`cpva_mbs.guards`, an output or cache folder that cannot be written), 3 simulation failed
(the partial result is saved), 130 interrupted (Ctrl-C; the partial result is saved and
named). Errors are one line on stderr, never a traceback.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
from pathlib import Path

from cpva_mbs.errors import CpvaError, ModelError, SimulationError, SimulationInterrupted
from cpva_mbs.fileio import write_json

EXIT_BAD_INPUT = 2
EXIT_SIMULATION_FAILED = 3
EXIT_INTERRUPTED = 130
FULL_HISTORY_HELP = ("store every solver step of every coordinate and diagnostic (default: compact results, "
                     "exact for %%Att, amplitudes, swing and contact extremes)")

NO_LIMITS_HELP = ("run even beyond the size limits (steps, coordinates, result memory, steps per period; "
                  "docs/model-files.md, 'Limits')")
RAMP_WINDOW_HELP = ("accept a steady window that starts inside the excitation ramp (a quick run); "
                    "the %%Att is then marked 'window inside the ramp'")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse exits 2 with usage; keep it to one line + usage
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"cpva-mbs: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cpva-mbs", description="Simulate and design centrifugal pendulum vibration absorbers.")
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sim = sub.add_parser("simulate", help="run a model and its baseline; print the attenuation")
    sim.add_argument("model", help="model file (TOML)")
    sim.add_argument("--out", type=Path, default=None, help="output folder (default: results/<model name>)")
    sim.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the table")
    sim.add_argument("--baseline", choices=("removed", "locked"), default=None,
                     help="reference run: absorbers removed (default) or pendula locked (same inertia)")
    sim.add_argument("--end-time", type=float, default=None, help="override simulation.end_time, s")
    sim.add_argument("--step", type=float, default=None, help="override the fixed time step, s")
    sim.add_argument("--steady-from", type=float, default=None, help="override analysis.steady_from, s")
    sim.add_argument("--cache", type=Path, default=None, help="baseline cache folder (default: ~/.cache/cpva_mbs)")
    sim.add_argument("--no-cache", action="store_true", help="always rerun the baseline")
    sim.add_argument("--no-plots", action="store_true", help="skip the figures")
    sim.add_argument("--quiet", action="store_true", help="no progress bar")
    sim.add_argument("--full-history", action="store_true", help=FULL_HISTORY_HELP)
    sim.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)
    sim.add_argument("--allow-ramp-window", action="store_true", help=RAMP_WINDOW_HELP)

    lin = sub.add_parser("linear", help="linear analysis: natural frequencies, Campbell diagram, forced response")
    lin.add_argument("model", help="model file (TOML)")
    lin.add_argument("--speeds", default=None, metavar="A:B:N",
                     help="Campbell sweep from A to B rpm in N speeds (e.g. 0:3000:50)")
    lin.add_argument("--out", type=Path, default=None, help="output folder for figures (default: results/<model>_linear)")
    lin.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    lin.add_argument("--no-plots", action="store_true", help="skip the figures")
    lin.add_argument("--no-limits", action="store_true", help=NO_LIMITS_HELP)

    des = sub.add_parser("design", help="print the design quantities of each absorber group")
    des.add_argument("model", help="model file (TOML)")
    des.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    des.add_argument("--out", type=Path, default=None,
                     help="write design figures here (order vs swing amplitude of trapezoidal groups)")
    from cpva_mbs import cli_startup, cli_study

    cli_study.add_parser(sub)
    cli_startup.add_parser(sub)
    return parser


def _version() -> str:
    from cpva_mbs import __version__

    return f"cpva-mbs {__version__}"


@contextlib.contextmanager
def _limits_env(lift: bool):
    """``--no-limits``: set ``$CPVA_MBS_NO_LIMITS`` for this command (and the worker processes
    it starts), then restore it."""
    from cpva_mbs.guards import NO_LIMITS_ENV

    before = os.environ.get(NO_LIMITS_ENV)
    if lift:
        os.environ[NO_LIMITS_ENV] = "1"
    try:
        yield
    finally:
        if lift:
            if before is None:
                os.environ.pop(NO_LIMITS_ENV, None)
            else:
                os.environ[NO_LIMITS_ENV] = before


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Python warnings (e.g. a coarse step under ``--no-limits``) as one line, no source."""
    print(f"cpva-mbs: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    import warnings

    args = _parser().parse_args(argv)
    with _limits_env(bool(getattr(args, "no_limits", False))), warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return _dispatch(args)


def _dispatch(args) -> int:
    try:
        if args.command == "simulate":
            return _simulate(args)
        if args.command == "design":
            return _design(args)
        if args.command == "linear":
            return _linear(args)
        if args.command == "study":
            from cpva_mbs import cli_study

            return cli_study.run(args)
        if args.command == "startup":
            from cpva_mbs import cli_startup

            return cli_startup.run(args)
    except ModelError as exc:
        print(f"cpva-mbs: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationError as exc:
        print(f"cpva-mbs: simulation failed: {exc}", file=sys.stderr)
        return EXIT_SIMULATION_FAILED
    except CpvaError as exc:
        print(f"cpva-mbs: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as exc:  # e.g. an analysis window that the options make impossible
        print(f"cpva-mbs: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # an output, cache or input path the system refused
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"cpva-mbs: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationInterrupted as exc:
        print(f"cpva-mbs: interrupted: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        print("cpva-mbs: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_BAD_INPUT


def _strict(data: dict) -> dict:
    """``data`` for strict JSON: NaN/inf become null, listed under ``"undefined"`` with why."""
    from cpva_mbs.guards import json_safe

    reasons: dict[str, str] = {}
    data = json_safe(data, reasons)
    if reasons:
        data["undefined"] = reasons
    return data


def _check_positive(name: str, value: float | None) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise ModelError(f"expected a positive number of seconds, got {value!r}", field=name)


def _simulate(args) -> int:
    from dataclasses import replace

    import cpva_mbs as cm
    from cpva_mbs.guards import check_nyquist, check_run, check_window, json_safe, writable_dir

    _check_positive("--end-time", args.end_time)
    _check_positive("--step", args.step)
    model = cm.load_model(args.model)
    if args.baseline:
        model = replace(model, analysis=replace(model.analysis, baseline=args.baseline))
    if not model.absorbers:
        raise ModelError("the model has no [[absorbers]]: nothing to compare against its baseline", source=args.model)
    if not model.excitation.orders:
        raise ModelError("the model has no [excitation]: attenuation is undefined", source=args.model)
    if args.steady_from is not None:
        if not (math.isfinite(args.steady_from) and args.steady_from >= 0):
            raise ModelError(f"expected a time >= 0 s, got {args.steady_from!r}", field="--steady-from")
        model = replace(model, analysis=replace(model.analysis, steady_from=args.steady_from))
    if args.end_time is not None:
        model = model.with_end_time(args.end_time)
        if model.steady_from() >= args.end_time:
            if args.steady_from is not None:
                raise ModelError(f"--steady-from {args.steady_from} s is not before --end-time {args.end_time} s")
            # A shortened run keeps the default window rule rather than an explicit start
            # that now lies past its end.
            model = replace(model, analysis=replace(model.analysis, steady_from=None))
            print(f"cpva-mbs: note: steady window now starts at {model.steady_from():g} s", file=sys.stderr)
    # Everything that can be refused is refused now, before a step is simulated.
    limits = not args.no_limits
    check_window(model, allow_ramp_window=args.allow_ramp_window)
    check_nyquist(model, step=args.step)
    check_run(model, step=args.step, limits=limits)
    stem = Path(args.model).stem
    out = writable_dir(args.out if args.out is not None else Path("results") / stem, "--out")
    cache = False if args.no_cache else args.cache
    if cache is not False:
        from cpva_mbs.studies.cache import default_cache_dir

        cache = writable_dir(cache if cache is not None else default_cache_dir(),
                             "--cache" if cache is not None else "cache folder (--cache, $CPVA_MBS_CACHE or --no-cache)")
    progress = False if args.quiet else None
    run_path = out / f"{stem}.npz"
    failed_path = out / f"{stem}_failed.npz"
    try:
        result = cm.simulate(model, step=args.step, progress=progress, failed_result_path=failed_path,
                             limits=limits, full_history=args.full_history)
    except (SimulationError, SimulationInterrupted):
        # the earlier complete result of this model no longer belongs to this run's output
        for stale in (run_path, out / f"{stem}_baseline.npz", out / f"{stem}_summary.json"):
            stale.unlink(missing_ok=True)
        raise
    failed_path.unlink(missing_ok=True)  # an older failure of this model is outdated now
    result.save(run_path)
    try:
        baseline = cm.simulate_baseline(model, cache=cache, step=args.step, progress=progress,
                                        full_history=args.full_history)
    except SimulationInterrupted as exc:
        partial = out / f"{stem}_baseline_failed.npz"
        if exc.partial is not None:
            exc.partial.save(partial)
        raise SimulationInterrupted(
            f"{exc}; the run with absorbers is complete in {run_path}"
            + (f", the baseline up to the interrupt in {partial}" if exc.partial is not None else ""),
            time=exc.time, path=str(partial)) from None
    base_path = baseline.save(out / f"{stem}_baseline.npz")
    att = cm.attenuation(result, baseline)
    files = {"result": str(run_path), "baseline": str(base_path)}
    if not args.no_plots:
        files.update(_figures(att, result, out, stem))
    from cpva_mbs.analysis.contact import contact_summary

    contact = contact_summary(result, model.excitation.ramp_time)
    summary = {
        "model": str(args.model),
        "title": model.meta.title,
        **att.to_dict(),
        "wall_time_s": result.wall_time,
        "baseline_wall_time_s": baseline.wall_time,
        "baseline_cached": bool(baseline.meta.get("cached")),
        "baseline_kind": model.analysis.baseline,
        "step_s": result.meta["step"],
        "solver": result.meta["solver"],
        "end_time_s": float(result.time[-1]),
        "formulation": result.meta.get("formulation"),
        "numerical_detuning": result.meta.get("numerical_detuning"),
        "files": files,
    }
    if contact is not None:
        summary["contact_summary"] = contact
    undefined: dict[str, str] = {}
    summary = json_safe(summary, undefined)  # strict JSON: no NaN; say why a value is null
    if undefined:
        summary["undefined"] = undefined
    write_json(out / f"{stem}_summary.json", summary)
    if att.swing_warning and args.json:  # the table prints it itself
        print(f"cpva-mbs: warning: {att.swing_warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(summary, indent=None, allow_nan=False))
    else:
        print(att.table())
        if contact is not None:
            used = contact.get("model_used")
            line = (f"contact ({', '.join(used) if isinstance(used, list) else used} model): "
                    f"normal force {contact['min_normal_force_n']:.4g} N min, max penetration "
                    f"{contact['max_penetration_m'] * 1e6:.3f} um, max slip {contact['max_slip_velocity_m_s']:.3g} m/s, "
                    f"lift-off: {'yes' if contact['lift_off'] else 'no'}")
            if "max_friction_use" in contact:
                line += (f", friction use {contact['max_friction_use']:.3g}, "
                         f"slot travel {contact['max_slot_travel']:.3g}")
            print(line)
            if contact.get("handover"):
                print(f"hand-over to penalty contact: {contact['handover']['reason']}")
        print(
            f"solver {summary['solver']} step {summary['step_s']:g} s (numerical detuning "
            f"{', '.join(f'{d:.2g}' for d in summary['numerical_detuning'] or [])}); wall time {result.wall_time:.3f} s "
            f"(baseline {baseline.wall_time:.3f} s{', cached' if summary['baseline_cached'] else ''})"
        )
        print(f"written to {out}/")
    return 0


def _figures(att, result, out: Path, stem: str) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cpva_mbs.plots import plot_swing

    files = {}
    fig = att.plot()
    path = out / f"{stem}_attenuation.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    files["attenuation_figure"] = str(path)
    fig = plot_swing(result, window=att.spectrum_with.window)
    path = out / f"{stem}_swing.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    files["swing_figure"] = str(path)
    return files


def _parse_speeds(text: str) -> "list[float]":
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
    from cpva_mbs.guards import check_linear

    check_linear(None, n)  # N is refused before the speeds are even allocated
    return list(np.linspace(a, b, n))


def _linear(args) -> int:
    import numpy as np

    import cpva_mbs as cm
    from cpva_mbs.analysis.linear import LinearChain, natural_frequencies
    from cpva_mbs.analysis.linearize import linear_system, model_campbell, model_forced_response

    model = cm.load_model(args.model)
    speeds = _parse_speeds(args.speeds) if args.speeds else None
    from cpva_mbs.guards import check_linear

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
    if getattr(model.rotor, "omega0", None) is not None:
        out["dmf_omega0_hz"] = model.rotor.omega0 / (2 * math.pi)
    if hasattr(model.rotor, "dmf_operating_point"):
        point = model.rotor.dmf_operating_point()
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
        folder = args.out if args.out is not None else Path("results") / f"{stem}_linear"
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
        print(json.dumps(_strict(out), allow_nan=False))
        return 0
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
    return 0


def _design(args) -> int:
    import cpva_mbs as cm

    model = cm.load_model(args.model)
    rows = [group.design_for(tuple(model.excitation.orders)).to_dict() for group in model.absorbers]
    files = _design_figures(model, args.out, Path(args.model).stem) if args.out is not None else {}
    if args.json:
        out = {"model": str(args.model), "speed_rpm": model.rotor.speed_rpm, "absorbers": rows}
        if files:
            out["files"] = files
        print(json.dumps(_strict(out), allow_nan=False))
        return 0
    print(model.meta.title)
    if not rows:
        print("(no absorber groups)")
    for i, row in enumerate(rows):
        print(f"[{i}] {row['morphology']} x{row['count']}: linear order {row['linear_order']:.5f} "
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
    for path in files.values():
        print(f"figure: {path}")
    return 0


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

    from cpva_mbs.design.slots import export_dxf, export_svg, plot_slots
    from cpva_mbs.design.trapezoidal import compare_order_vs_amplitude

    short = {"trapezoidal": "T", "roller_slot": "CS"}
    geoms, kinds = {}, []
    for i, group in enumerate(model.absorbers):
        if not hasattr(group, "geometry"):
            continue
        design = group.design()
        config = design.extra.get("configuration", "")
        kind = short.get(group.morphology, group.morphology)
        kinds.append(kind)
        if group.morphology == "roller_slot":
            label = (f"group {i + 1}: {config} CS slot path, rollers excluded (n = "
                     f"{design.extra['linear_order_without_rollers']:.4g}; with rollers {design.linear_order:.4g})")
        else:
            label = f"group {i + 1}: {config} T (n = {design.linear_order:.4g})"
        geoms[label] = group.geometry
    if not geoms:
        return {}
    out.mkdir(parents=True, exist_ok=True)
    what = {"T": "T-CPVA", "CS": "CS-CPVA slot path (four-bar, rollers excluded)"}
    paths = " and ".join(what[k] for k in ("T", "CS") if k in kinds)
    comparison = compare_order_vs_amplitude(geoms, np.linspace(0.0, 0.4, 41))
    ax = comparison.plot(title=f"{model.meta.title}\norder vs amplitude: {paths} vs circular path")
    ax.legend(fontsize=7)
    ax.figure.set_layout_engine("constrained")
    path = out / f"{stem}_order_vs_amplitude.png"
    ax.figure.savefig(path, dpi=120)
    plt.close(ax.figure)
    files = {"order_vs_amplitude_figure": str(path)}
    for i, group in enumerate(model.absorbers):
        if not hasattr(group, "slots"):
            continue
        slots = group.slots()
        base = out / f"{stem}_group{i}_slots"
        for slot in slots:
            slot.to_csv(f"{base}_{slot.name[-1]}.csv")
        export_svg(slots, f"{base}.svg")
        export_dxf(slots, f"{base}.dxf")
        ax = plot_slots(slots, geom=group.geometry, pendulum_pose_betas=list(group.swing_range()) + [0.0],
                        title=f"{model.meta.title}\nCS group {i + 1}: slots, rollers and pendulum (rotor frame)")
        ax.figure.set_layout_engine("constrained")
        ax.figure.savefig(f"{base}.png", dpi=120)
        plt.close(ax.figure)
        files[f"group{i}_slots"] = str(base) + ".{csv,svg,dxf,png}"
    return files


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
