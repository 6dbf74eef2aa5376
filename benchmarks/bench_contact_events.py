"""Contact events: the three scenario files of models/contact_events (saturation, slip,
lift-off) and the paper's convergent CS order-1 case, each run with

* ``auto``: rolling, handed over mid-run to the contact-event model while events last (the
  default), and
* the reference: the same hand-over to the penalty model (``event_model = "penalty"``),

in the same process, one after the other. Printed per run: the wall time, the time spent on
the detailed model and its wall per simulated second, the per-roller contact events (impacts,
largest impact speed, peak force, sliding and lifted time) and %Att against the baseline.
Ratios: the reference's wall / the new formulation's, and the new formulation's wall per
simulated second / the rolling model's (the rolling model of the same file, run until it
breaks down or ends).

Targets: each scenario <= 10 x the rolling model's cost; a saturated
point <= 2 s per simulated second; the 40 s roller-slot case <= 10 s. The load average is
printed at the start and the end (the other core's load moves the absolute walls; compare
the ratios). Numba compiles the event kernels once per process: a warm-up run comes first.

    python benchmarks/bench_contact_events.py [--quick]
"""
from __future__ import annotations

import time
from dataclasses import replace

from _common import MODELS, load_avg, parser, pin_one_core

import cpva_mbs as cm
from cpva_mbs.analysis.contact_events import contact_events
from cpva_mbs.core.errors import SimulationError

SCENARIOS = ("saturation", "slip", "lift_off")



def with_groups(model, **fields):
    return replace(model, absorbers=tuple(replace(g, **fields) for g in model.absorbers))


def run(model):
    """(result, wall s); a failed run's partial result."""
    start = time.perf_counter()
    try:
        result = cm.simulate(model, progress=False)
    except SimulationError as exc:
        result = exc.partial
    return result, time.perf_counter() - start


def detailed(result) -> tuple[float, float]:
    """Simulated time (s) and wall (s) spent off the rolling model."""
    segs = [s for s in result.meta.get("segments") or [] if any(m != "rolling" for m in s["models"].values())]
    return sum(s["end_s"] - s["start_s"] for s in segs), sum(s["wall_time_s"] for s in segs)


def report(label: str, result, wall: float, base) -> None:
    sim_t, sim_wall = detailed(result)
    per = sim_wall / sim_t if sim_t > 0 else float("nan")
    try:
        att = f"{cm.attenuation(result, base).percent:.2f}"
    except (ValueError, KeyError):
        att = "n/a"
    print(f"  {label:<9} wall {wall:8.2f} s   detailed {sim_t:7.4f} s in {sim_wall:7.2f} s ({per:6.2f} s/s)   "
          f"hand-overs {len(result.meta.get('handovers') or [])}   %Att {att}")
    events = contact_events(result)
    if events is not None:
        for name, r in events.rollers.items():
            caps = sum(1 for i in r.impacts if i.kind == "cap")
            print(f"    {name.rsplit('.', 1)[-1]}: cap impacts {caps:4d}  landings {r.impact_count - caps:5d}  "
                  f"max impact {r.max_impact_velocity_m_s:8.4f} m/s  peak {r.peak_force_n:9.1f} N  "
                  f"sliding {r.sliding_time_s:.5f} s  lifted {r.lifted_time_s:.5f} s")


def main() -> int:
    args = parser(__doc__).parse_args()
    pin_one_core()
    print(f"load average at start: {load_avg()}")
    files = {name: MODELS / "contact_events" / f"{name}.toml" for name in SCENARIOS}
    files["cs_conv_order1"] = MODELS / "cirelli_morphologies" / "cs_conv_order1.toml"
    warm = cm.load_model(files["slip"])
    cm.simulate(with_groups(warm, contact_model="events").with_end_time(0.001), progress=False)  # compile
    for name, path in files.items():
        model = cm.load_model(path)
        if args.quick:
            model = model.with_end_time(min(model.simulation.end_time, 0.35 if name == "saturation" else 0.08))
            model = replace(model, analysis=replace(model.analysis, steady_from=0.5 * model.simulation.end_time))
            if name == "saturation":  # reach the slot ends within the short run
                model = replace(model, excitation=replace(model.excitation, ramp_time=0.05))
        end = model.simulation.end_time
        base = cm.simulate_baseline(model, cache=False)
        print(f"{name} ({end:g} s simulated)")
        rolling, w_roll = run(with_groups(model, contact_model="rolling"))
        reach = float(rolling.time[-1]) if len(rolling.time) else 0.0
        roll_per = w_roll / reach if reach > 0 else float("nan")
        print(f"  rolling   wall {w_roll:8.2f} s   up to {reach:.4f} s ({roll_per:.4f} s/s)")
        new, w_new = run(model)
        report("auto", new, w_new, base)
        ref, w_ref = run(with_groups(model, event_model="penalty"))
        report("reference", ref, w_ref, base)
        per_new = w_new / end
        print(f"  ratio reference / auto {w_ref / w_new:.3f}   auto / rolling per simulated s {per_new / roll_per:.2f}")
    print(f"load average at end: {load_avg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
