"""Trapezoidal (T) CPVA speed and step convergence on the paper's cases.

Targets: a 40 s T paper case in <= 2 s wall on one core;
halving the step changes %Att by < 0.3 points. For scale, the same convergent order-1 case is
also run as the independent redundant constrained model of the test suite
(tests/reference/t_constraint_model.py: open chain + distance constraint, generalized-alpha,
spectral radius 0.9: at 1.0 the 40 s forced run fails or its index-3 accelerations are
polluted), at steps halved until %Att moves by < 0.3 points; its wall time at that step is
compared with cpva_mbs' at the default step.

    python benchmarks/bench_trapezoidal.py [--quick]
"""
from __future__ import annotations

from dataclasses import replace

from _common import MODELS, parser, pin_one_core, timed

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.analysis import spectrum_of
from tests.reference.t_constraint_model import TPendulum, simulate_constraint_model

CASES = ("t_conv_order1", "t_conv_order2", "t_dive_order1", "t_dive_order2", "t_conv_orders12", "t_dive_orders12")
TARGET_WALL = 2.0  # s, for a 40 s T paper case
TARGET_WALL_CASE = {"t_conv_order2": 1.0, "t_dive_order2": 1.0}  # s: the order-2 cases
TARGET_DELTA = 0.3  # %Att points when the step is halved


def _load(name: str, end: float, steady: float):
    model = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml").with_end_time(end)
    return replace(model, analysis=replace(model.analysis, steady_from=steady))


def _constraint_attenuation(model, sol, base):
    """%Att and order-wise attenuation of a constraint-model run, defined as cm.attenuation
    does (harmonics of the base order up to 4x the highest excitation order)."""
    kw = dict(speed=model.speed, base=1.0, steady_from=model.steady_from())
    s_with = spectrum_of(sol.time, sol.rotor_acceleration, **kw)
    s_without = spectrum_of(base.time, base.rotor_acceleration, **kw)
    band = 4.0 * max(model.excitation.orders)
    _, a_with = s_with.harmonics(band)
    _, a_without = s_without.harmonics(band)
    percent = 100.0 * (a_without.sum() - a_with.sum()) / a_without.sum()
    orders = [100.0 * (1.0 - s_with.amplitude_at_order(o) / s_without.amplitude_at_order(o))
              for o in model.excitation.orders]
    return percent, orders, s_with.amplitude_at_order(model.excitation.orders[0])


def main() -> int:
    args = parser(__doc__).parse_args()
    pin_one_core()
    end = 6.0 if args.quick else 40.0  # --quick: a smoke run for the test that keeps this script alive
    steady = 4.0 if args.quick else 20.0
    repeat = 1 if args.quick else 3
    print(f"trapezoidal benchmark, {end:g} s simulated, one core")
    print(f"{'case':<18} {'step [s]':>9} {'wall [s]':>9} {'%Att':>8} {'order-wise [%]':>16}")
    summary = {}
    for name in CASES:
        model = _load(name, end, steady)
        h = cm.default_step(model)
        rows = {}
        for step, rep in ((h, repeat), (h / 2, 1)):
            run, wall = timed(cm.simulate, model, step=step, progress=False, repeat=rep)
            base = cm.simulate_baseline(model, cache=False, step=step, progress=False)
            att = cm.attenuation(run, base)
            orders = " ".join(f"{o.percent:.3f}" for o in att.orders)
            print(f"{name:<18} {step:9.3e} {wall:9.3f} {att.percent:8.3f} {orders:>16}")
            rows[step] = (wall, att.percent, [o.percent for o in att.orders])
        # reference in the same process: the kinematic tree with the Python mass-matrix
        # callback (the engine's path before the eliminated ODE), same model and step
        from cpva_mbs.run.exudyn import solve

        tree = build_tree(model)
        ref_raw, _ = timed(solve, tree, end_time=end, step=h, solver="rk67", eliminate=False, repeat=1)
        elim_raw, _ = timed(solve, tree, end_time=end, step=h, solver="rk67", eliminate=True, repeat=1)
        print(f"{'':<18} solver wall: eliminated ODE {elim_raw.wall_time:.3f} s vs kinematic tree + Python mass "
              f"matrix {ref_raw.wall_time:.3f} s: ratio {ref_raw.wall_time / elim_raw.wall_time:.2f}x; max |rotor "
              f"acceleration difference| {abs(elim_raw.q_tt[:, 0] - ref_raw.q_tt[:, 0]).max():.2e} rad/s^2")
        delta = abs(rows[h][1] - rows[h / 2][1])
        print(f"{'':<18} step halved: %Att changes by {delta:.4f} points "
              f"(target < {TARGET_DELTA}: {'met' if delta < TARGET_DELTA else 'NOT met'})")
        summary[name] = (h, rows[h][0], rows[h][1], rows[h][2], delta)

    # The independent constraint model, convergent order-1 case, same simulated time.
    name = "t_conv_order1"
    model = _load(name, end, steady)
    group = model.absorbers[0]
    pendula = [TPendulum.from_geometry(group.geometry, angle=a, beta0=group.initial_swing, damping=group.bearing_damping)
               for a in group.pendulum_angles()]
    h = cm.default_step(model)
    base = cm.simulate_baseline(model, cache=False, step=h, progress=False)
    cpva_run = cm.simulate(model, step=h, progress=False)
    cpva_residual = cm.attenuation(cpva_run, base).orders[0].with_absorbers
    exc = model.excitation
    steps = (5e-4, 2.5e-4) if args.quick else (5e-4, 2.5e-4, 1.25e-4)
    print(f"\nconstraint model (generalized-alpha, spectral radius 0.9), {name}, {end:g} s simulated")
    print(f"{'step [s]':>9} {'wall [s]':>9} {'%Att':>8} {'order-wise [%]':>15} {'order-1 residual':>17}")
    ref = []
    for step in steps:
        sol = simulate_constraint_model(model.rotor.inertia, model.speed, pendula, exc.orders, exc.amplitudes,
                                        exc.ramp_time, end, step, spectral_radius=0.9, output_step=h)
        if not sol.ok:
            print(f"{step:9.3e} {sol.wall_time:9.3f}   failed")
            continue
        percent, orders, residual = _constraint_attenuation(model, sol, base)
        print(f"{step:9.3e} {sol.wall_time:9.3f} {percent:8.3f} {' '.join(f'{o:.3f}' for o in orders):>15} "
              f"{residual:11.4f} rad/s^2")
        ref.append((step, sol.wall_time, percent, residual))
    converged = next((a for a, b in zip(ref, ref[1:]) if abs(a[2] - b[2]) < TARGET_DELTA), None)
    wall_cpva = summary[name][1]
    print(f"cpva_mbs at {summary[name][0]:.3e} s: order-1 residual {cpva_residual:.4f} rad/s^2, "
          f"%Att {summary[name][2]:.3f}, wall {wall_cpva:.3f} s")
    if converged is not None:
        step, wall_ref, percent, residual = converged
        print(f"constraint model converged (halving moves %Att by < {TARGET_DELTA}) at {step:.3e} s: "
              f"wall {wall_ref:.3f} s vs cpva_mbs {wall_cpva:.3f} s: ratio {wall_ref / wall_cpva:.1f}x")
    if ref:
        step, wall_ref, percent, residual = ref[-1]
        print(f"finest constraint run ({step:.3e} s): wall {wall_ref:.3f} s, ratio {wall_ref / wall_cpva:.1f}x; "
              f"order-1 residual {residual:.4f} vs cpva_mbs {cpva_residual:.4f} rad/s^2 "
              f"({100 * (cpva_residual / residual - 1):+.2f} %)")
    if len(ref) >= 2:
        # generalized-alpha is second order: Richardson (4 r(h/2) - r(h))/3 removes the h^2 term.
        extrapolated = (4 * ref[-1][3] - ref[-2][3]) / 3
        print(f"order-1 residual, Richardson from the two finest constraint runs: {extrapolated:.4f} rad/s^2 "
              f"vs cpva_mbs {cpva_residual:.4f} ({100 * (cpva_residual / extrapolated - 1):+.2f} %)")

    print(f"\nsummary ({end:g} s simulated, default step, one core)")
    print(f"{'case':<18} {'step [s]':>9} {'wall [s]':>9} {'%Att':>8} {'order-wise [%]':>16} {'d%Att h/2':>10}")
    for name, (h, wall, percent, orders, delta) in summary.items():
        print(f"{name:<18} {h:9.3e} {wall:9.3f} {percent:8.3f} {' '.join(f'{o:.3f}' for o in orders):>16} {delta:10.4f}")
    if not args.quick:
        for name, (h, wall, *_rest) in summary.items():
            limit = TARGET_WALL_CASE.get(name, TARGET_WALL)
            print(f"target: {name} wall {wall:.3f} s <= {limit:g} s: {'met' if wall <= limit else 'NOT met'}")
    met = all(s[4] < TARGET_DELTA for s in summary.values())
    print(f"target: step halving moves %Att by < {TARGET_DELTA} points in every case: {'met' if met else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
