"""Non-unison motion of four identical point-mass pendula (docs/theory.md §11), run with Exudyn.

The reference is the averaged (first-harmonic) stability condition of §11, written here: a
deviation between pendula that leaves the rotor alone sees each pendulum as forced by the
unison motion, and is unstable where (sigma - k a^2)(sigma - 3 k a^2) < 0, with
sigma = n_t^2 - n^2 (tuning order n_t, excitation order n), k = n_t^2 / 8 (circular path) and
a the unison swing at order n. Overtuned pendula (sigma > 0) are thus unstable for
sqrt(sigma/3k) < a < sqrt(sigma/k); exactly tuned ones (sigma = 0) never, so they keep unison as
long as the unison response itself exists.

Each pendulum is its own count = 1 group with a slightly different initial swing
(models/robust_design/pm_unison_*.toml), the unison response alone is one pendulum of the
total mass (no room for the pendula to differ).
"""
from __future__ import annotations

import functools
import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.analysis.unison import unison
from cpva_mbs.workflows.pipeline import run_case

pytestmark = pytest.mark.exudyn

TORQUES = (20.0, 25.0, 30.0, 32.5, 35.0, 37.5, 40.0)  # N m, order-1 amplitude


def _model(models_dir, name, torque, *, equal_start=False):
    model = cm.load_model(models_dir / "robust_design" / f"pm_unison_{name}.toml")
    model = replace(model, excitation=replace(model.excitation, amplitudes=(float(torque),)))
    if equal_start:  # every pendulum started at the same swing: exact unison (to round-off)
        model = replace(model, absorbers=tuple(replace(g, initial_swing=0.01) for g in model.absorbers))
    return model


def _lone(model):
    """One pendulum of the four's total mass, at their mean initial swing: the unison response alone."""
    groups = model.absorbers
    lone = replace(groups[0], mass=sum(g.mass for g in groups), angle_offset=0.0,
                   initial_swing=float(np.mean([g.initial_swing for g in groups])))
    return replace(model, absorbers=(lone,))


@functools.lru_cache(maxsize=None)
def _unison_of(model):
    return unison(cm.simulate(model, progress=False))


def _unison(model):
    """The unison analysis of a run of ``model`` (models are frozen and hashable: the tests share runs)."""
    return _unison_of(model)


def _peak_steady_swing(model) -> float:
    r = cm.simulate(model, progress=False)
    return float(np.abs(r.swing[r.time >= r.meta["steady_from"]]).max())


def _threshold(models_dir, name, low, high, steps=4):
    for _ in range(steps):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if _unison(_model(models_dir, name, mid)).in_unison else (low, mid)
    return low, high


def _window(tuning_order, order=1.0):
    """Unison swing amplitudes (rad) at which the averaged theory has the deviations grow."""
    sigma, k = tuning_order**2 - order**2, tuning_order**2 / 8.0
    return math.sqrt(sigma / (3 * k)), math.sqrt(sigma / k)


def test_overtuned_pendula_split_inside_the_averaged_window_while_the_unison_response_exists(models_dir):
    flags = [_unison(_model(models_dir, "overtuned", t)).in_unison for t in TORQUES]
    first = flags.index(False)
    assert first > 0 and all(flags[:first]) and not any(flags[first:]), \
        f"in unison below one torque and not above it: {dict(zip(TORQUES, flags))}"
    low, high = _threshold(models_dir, "overtuned", TORQUES[first - 1], TORQUES[first])
    below = _unison(_model(models_dir, "overtuned", low))
    amplitude = float(abs(below.mean[0, 0]))
    n_t = cm.load_model(models_dir / "robust_design" / "pm_unison_overtuned.toml").absorbers[0].linear_order
    lo, hi = _window(n_t)
    # The averaged theory neglects the rotor's own motion (the four pendula are 25 % of the
    # locked inertia here) and terms beyond a^3, so it places the window, not the exact edge:
    # the amplitude where the spread starts to grow must lie inside it.
    assert lo < amplitude < hi, f"unison lost at a = {amplitude:.4f} rad, averaged window ({lo:.4f}, {hi:.4f})"
    # the unison response itself still exists there (bounded, far from turning over): symmetry breaking
    assert _peak_steady_swing(_lone(_model(models_dir, "overtuned", high))) < 1.5 * hi
    assert 30.0 < high < 37.5  # the simulator's threshold for this model (reported in docs/theory.md §11)
    # past the window's upper edge the unison response is stable again (the theory's second edge)
    above = _unison(_model(models_dir, "overtuned", 50.0))
    assert above.in_unison and abs(above.mean[0, 0]) > hi, (above.amplitude_spread, abs(above.mean[0, 0]), hi)


def test_tuned_pendula_keep_unison_until_the_unison_response_turns_over(models_dir):
    for t in TORQUES:  # the same torques: the overtuned ones split above ~34 N m
        u = _unison(_model(models_dir, "tuned", t))
        assert u.in_unison and u.amplitude_spread < 1e-3, f"T = {t}: spread {u.amplitude_spread:.3g}"
    # above ~40 N m they stop moving in unison, because the unison response itself turns over
    # (the single pendulum of the total mass goes past its pivot), not by symmetry breaking
    low, high = _threshold(models_dir, "tuned", 40.0, 42.0, steps=3)
    assert not _unison(_model(models_dir, "tuned", 42.0)).in_unison
    assert _peak_steady_swing(_lone(_model(models_dir, "tuned", 42.0))) > math.pi
    overtuned_low, _ = _threshold(models_dir, "overtuned", 32.5, 35.0, steps=2)
    assert low > overtuned_low, "overtuning lowers the torque at which unison is lost (sigma > 0 opens the window)"


def _rp_model(models_dir, name, torque):
    model = cm.load_model(models_dir / "robust_design" / f"rp_unison_{name}.toml")
    return replace(model, excitation=replace(model.excitation, amplitudes=(float(torque),)))


@pytest.mark.slow  # four 24 s runs of 4 roller pendula (~25 s)
def test_tautochronic_pendula_tuned_lose_unison_and_overtuned_keep_it(models_dir):
    """The published trend for tautochronic absorbers (Chao, Shaw & Lee; Shaw, Schmitz & Haddow):
    exactly tuned, several identical absorbers lose the symmetry of their unison response above
    a critical torque, while slightly overtuned ones keep it. Four roller pendula on a Denman
    tautochrone (models/robust_design/rp_unison_*.toml, a light rotor: the pendula hold 56 % of
    the locked inertia). The averaged reduction of docs/theory.md §11 cannot give this (a
    tautochrone does not detune with amplitude: k = 0, no window); it comes from the coupling
    through the rotor's motion, which the simulation keeps. The simulator's threshold for the
    tuned set is 15.8 N m (examples/unison_threshold.py): a bracket of 10-20 N m is asserted."""
    below = _unison(_rp_model(models_dir, "tuned", 10.0))
    assert below.in_unison and below.amplitude_spread < 5e-3, f"T = 10 N m: spread {below.amplitude_spread:.3g}"
    above = _unison(_rp_model(models_dir, "tuned", 20.0))
    # a growing deviation ends at tens of per cent (docs/theory.md §11), not near the 5 % flag
    assert not above.in_unison and above.amplitude_spread > 0.1, f"T = 20 N m: spread {above.amplitude_spread:.3g}"
    # symmetry breaking: the unison response itself (one pendulum of the total mass, rollers
    # and damping summed) is bounded there, far inside its slot
    model = _rp_model(models_dir, "tuned", 20.0)
    groups = model.absorbers
    total = {f: sum(getattr(g, f) for g in groups) for f in ("mass", "inertia", "roller_mass", "roller_inertia",
                                                             "damping")}
    lone = replace(model, absorbers=(replace(groups[0], **total, angle_offset=0.0,
                                             initial_swing=float(np.mean([g.initial_swing for g in groups]))),))
    assert _peak_steady_swing(lone) < 0.5 * groups[0].max_travel
    # 3 % overtuned: still in unison at twice that torque, with spreads of a decaying deviation
    over = _unison(_rp_model(models_dir, "overtuned", 40.0))
    assert over.in_unison and over.amplitude_spread < 1e-3, f"overtuned, 40 N m: spread {over.amplitude_spread:.3g}"


def test_split_run_started_in_unison_gives_ratio_one_and_phase_zero(models_dir):
    u = _unison(_model(models_dir, "overtuned", 30.0, equal_start=True))
    assert np.allclose(u.ratio, 1.0, rtol=0, atol=1e-10) and np.abs(u.phase_deg).max() < 1e-8, \
        (u.ratio, u.phase_deg)
    assert u.max_deviation_rad < 1e-12


def test_pipeline_and_cli_report_the_unison(models_dir, tmp_path):
    model = _model(models_dir, "overtuned", 37.5)
    case = run_case(model, cache=False, progress=False)
    assert case.unison is not None and not case.unison.in_unison and len(case.unison.labels) == 4
    path = models_dir / "robust_design" / "pm_unison_tuned.toml"
    proc = subprocess.run([sys.executable, "-m", "cpva_mbs", "simulate", str(path), "--out", str(tmp_path), "--json",
                           "--quiet", "--no-plots", "--no-cache"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)["unison"]
    assert data["in_unison"] is True and len(data["pendula"]) == 4 and data["amplitude_spread"] < 1e-3
    proc = subprocess.run([sys.executable, "-m", "cpva_mbs", "simulate", str(path), "--out", str(tmp_path),
                           "--quiet", "--no-plots", "--no-cache"], capture_output=True, text=True)
    assert proc.returncode == 0 and "pendula in unison" in proc.stdout, proc.stdout


NUMBER = r"([-+]?\d+(?:\.\d+)?)"


def check_unison_threshold(stdout: str, figures: dict | None) -> None:
    """Content check of examples/unison_threshold.py (what it prints and, when recorded by
    tests/integration/test_examples_run.py, its figure): the overtuned pendula lose unison by
    symmetry breaking at a unison swing inside the averaged window of §11, the tuned ones only
    where their unison response turns over, at a higher torque."""
    import re

    found = {m[0]: (float(m[1]), float(m[2])) for m in re.findall(
        r"^(\w+): unison lost above T = " + NUMBER + r" N m \(mean swing at order 1 just below: " + NUMBER, stdout, flags=re.M)}
    assert set(found) == {"tuned", "overtuned"}, stdout
    assert "overtuned: unison lost" in stdout and "symmetry breaking" in stdout.split("overtuned: unison lost")[1]
    assert "turns over" in stdout.split("\ntuned: unison lost")[1].split("\n")[0]
    lo, hi = _window(1.03)
    assert lo < found["overtuned"][1] < hi and found["overtuned"][0] < found["tuned"][0]
    # the tautochronic family (--quick: 20 N m only): tuned split, overtuned in unison
    taut = dict(re.findall(r"^tautochrone (\w+) \(tuning order [\d.]+\): T = 20\.00 N m: .*, (unison|NON-UNISON)$",
                           stdout, flags=re.M))
    assert taut == {"tuned": "NON-UNISON", "overtuned": "unison"}, stdout
    if figures is not None:
        fig = figures["unison_threshold.png"]
        assert fig["xlabel"] == "order-1 torque amplitude [N m]"
        for name in ("tuned", "overtuned"):
            (line,) = [ln for ln in fig["lines"] if ln["label"].startswith(name + " ")]
            x, y = np.array(line["x"]), np.array(line["y"])
            assert x[0] == 20.0 and np.all(np.diff(x) > 0) and np.all(y > 0)
            # the printed grid rows are the plotted points
            rows = re.findall(r"^" + name + r" \(tuning order [\d.]+\): T = " + NUMBER + r" N m: amplitude spread "
                              r"([\d.e+-]+)", stdout, flags=re.M)
            assert np.allclose(x, [float(r[0]) for r in rows])
            assert np.allclose(y, [max(float(r[1]), 1e-16) for r in rows], rtol=1e-3)
