"""The path-shape comparison of docs/results.md ("Path shape: tautochrone against circle"): the
bifilar roller pendulum of models/robust_design/rp_*_order1.toml on a circle, on the tautochrone
and on the Denman path lambda = 0.32 between them, at the map's low-speed, full-load corner
(700 rpm, 22.792 N m) and at a small swing (1200 rpm, 25 % load).

References: the low-speed corner's numbers are the code's own (no paper runs these paths;
tests/regression/path_shape.toml); the physics check is that at a small swing the three paths,
which share their vertex curvature and linear order and differ only at O(s^2) in curvature,
give the same attenuation and the same swing."""
from __future__ import annotations

from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.modelfile.paths import replace_paths

from tests.regression import load

pytestmark = [pytest.mark.exudyn, pytest.mark.slow]  # 6 runs of 10 s simulated (and 2 baselines), ~20-40 s

MODELS = Path(__file__).resolve().parents[2] / "models" / "robust_design"
FULL_LOAD = 22.792  # N m, 4 x the paper's 5.698 (as study_map_tautochrone.toml)
RUN = {"excitation.ramp_time": 2.0, "simulation.end_time": 10.0, "analysis.steady_from": 5.0}


def _model(path: str):
    if path == "circle":
        return cm.load_model(MODELS / "rp_circle_order1.toml")
    if path == "tautochrone":
        return cm.load_model(MODELS / "rp_tautochrone_order1.toml")
    return replace_paths(cm.load_model(MODELS / "rp_circle_order1.toml"), {"absorbers.0.lambda": float(path)})


def _run(path: str, speed_rpm: float, load: float) -> tuple[float, float, float]:
    """%Att, order-1 attenuation (%) and largest swing (m of arc) of one steady run."""
    model = replace_paths(_model(path), {**RUN, "rotor.speed_rpm": speed_rpm,
                                         "excitation.amplitudes": [load * FULL_LOAD]})
    result = cm.simulate(model)
    att = cm.attenuation(result, cm.simulate_baseline(model))
    (first,) = [o for o in att.orders if o.order == 1.0]
    return att.percent, 100.0 * (1.0 - first.with_absorbers / first.without_absorbers), float(abs(result.swing).max())


@pytest.fixture(scope="module")
def runs():
    return {(path, rpm, load): _run(path, rpm, load)
            for path in ("circle", "0.32", "tautochrone") for rpm, load in ((700.0, 1.0), (1200.0, 0.25))}


def test_low_speed_full_load_values(runs):
    reg = load("path_shape")
    for path in ("circle", "0.32", "tautochrone"):
        percent, order1, swing = runs[(path, 700.0, 1.0)]
        reg.check(f"{path}.attenuation_percent", percent)
        reg.check(f"{path}.order1_percent", order1)
        reg.check(f"{path}.swing_mm", 1e3 * swing)


def test_the_intermediate_path_beats_both_at_the_corner(runs):
    """The documented ranking at 700 rpm and full load (margins of 1 point and more, far above the
    regression tolerance): lambda = 0.32 > tautochrone > circle in %Att, and the tautochrone's
    order-1 attenuation below the circle's."""
    circle, mid, tauto = (runs[(p, 700.0, 1.0)] for p in ("circle", "0.32", "tautochrone"))
    assert mid[0] > tauto[0] + 0.5 > circle[0] + 1.0, (circle, mid, tauto)
    assert tauto[1] < circle[1] - 2.0, (circle, tauto)


def test_paths_agree_at_small_swing(runs):
    """At 1200 rpm and 25 % load the swing is 1.5 mm (5 % of the travel): the paths' order differs
    from 1 by < 1e-4 there (circle: 1 - s^2/(16 rho0^2) ~ 9e-5, by the elliptic series), so %Att
    and swing must agree to ~1e-3 relative; 0.05 points and 1 % are that with margin."""
    ref = runs[("circle", 1200.0, 0.25)]
    assert ref[2] < 0.002, ref
    for path in ("0.32", "tautochrone"):
        other = runs[(path, 1200.0, 0.25)]
        assert other[0] == pytest.approx(ref[0], abs=0.05), (path, other, ref)
        assert other[2] == pytest.approx(ref[2], rel=0.01), (path, other, ref)
