"""Rattle through start and stop: the start-up driveline with 8 CS pendula on the DMF
secondary (models/zeng_dmf_startup/startup_stop_cs.toml: 8 of the morphology paper's order-2
pendula, overtuned to order 2.1), gravity on, ``contact_model =
"auto"``: rolling, handed over to the contact-event model wherever a roller slides, lifts off
or strikes.

* start: 5 s from rest (cranking, run-up, idle), no key-off;
* stop: 5 s from idle (``initial_speed_rpm`` = the idle speed, key-off at 0.5 s, the run-down
  to rest and the pendula settling under gravity).

Target: each <= 30 s wall on one core. Printed per run: the wall, the simulated time on the
event model and its wall, the hand-overs, the impacts of all pendula and the largest impact
velocity. The reference in the same process is the driveline without absorbers over the same
time (startup_stop_baseline.toml): the ratio is the cost of the pendula's contacts. The load
average is printed at the start and the end (the other core's load moves the walls; compare
the ratios). Numba compiles the event kernels once per process: a short warm-up comes first.

    python benchmarks/bench_start_stop.py [--quick]
"""
from __future__ import annotations

import dataclasses
import time

from _common import MODELS, load_avg, parser, pin_one_core

import cpva_mbs as cm
from cpva_mbs.analysis.rattle import rattle
from cpva_mbs.core.errors import SimulationError

TARGET_S = 30.0
PENDULA = 8


def scenario(model, name: str, end: float):
    """The start (no key-off) or the stop (from idle, key-off at 0.5 s) of ``model``."""
    rotor = model.rotor
    if name == "start":
        rotor = dataclasses.replace(rotor, key_off_time=None)
    else:
        rotor = dataclasses.replace(rotor, initial_speed_rpm=rotor.speed_rpm, key_off_time=min(0.5, 0.5 * end))
    model = dataclasses.replace(model, rotor=rotor)
    model = dataclasses.replace(model, analysis=dataclasses.replace(model.analysis, phases=None))
    return model.with_end_time(end)


def run(model):
    """(result, wall s); a failed run's partial result."""
    start = time.perf_counter()
    try:
        result = cm.simulate(model, progress=False)
    except SimulationError as exc:
        print(f"  failed: {exc}")
        result = exc.partial
    return result, time.perf_counter() - start


def on_events(result) -> tuple[float, float]:
    """Simulated time (s) and wall (s) spent on the event model."""
    segs = [s for s in result.meta.get("segments") or [] if any(m != "rolling" for m in s["models"].values())]
    return sum(s["end_s"] - s["start_s"] for s in segs), sum(s["wall_time_s"] for s in segs)


def main() -> int:
    args = parser(__doc__).parse_args()
    pin_one_core()
    end = 0.05 if args.quick else 5.0
    print(f"start/stop rattle benchmark, {PENDULA} CS pendula, gravity, contact events, {end:g} s each, "
          f"one core, load {load_avg()} (target <= {TARGET_S:g} s wall each)")
    cs = cm.load_model(MODELS / "zeng_dmf_startup" / "startup_stop_cs.toml")
    assert cs.absorbers[0].count == PENDULA, "the shipped file's CS group"
    bare = cm.load_model(MODELS / "zeng_dmf_startup" / "startup_stop_baseline.toml")
    run(scenario(cs, "start", 0.002))  # warm-up: Numba's event kernels compile once per process
    for name in ("start", "stop"):
        result, wall = run(scenario(cs, name, end))
        _, reference = run(scenario(bare, name, end))
        sim_t, sim_wall = on_events(result)
        report = rattle(result)
        rows = [report.row(p, report.phases[0][0]) for p in report.pendula]
        impacts = sum(r.impact_count for r in rows)
        fastest = max((r.max_impact_velocity_m_s for r in rows if r.impact_count), default=float("nan"))
        print(f"{name}: wall {wall:.2f} s for {result.time[-1]:.3f} s simulated "
              f"({'meets' if wall <= TARGET_S or args.quick else 'misses'} the target); "
              f"event model {sim_t:.3f} s simulated in {sim_wall:.2f} s; "
              f"{len(result.meta.get('handovers') or [])} hand-overs; {impacts} impacts, largest {fastest:.3f} m/s")
        print(f"{name}: wall ratio (8 CS pendula / no absorber) {wall / reference:.2f} (no absorber {reference:.2f} s)")
    print(f"load at the end {load_avg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
