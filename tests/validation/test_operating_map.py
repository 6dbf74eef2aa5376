"""The shipped operating map's numbers the README quotes (docs/results.md "Operating map"), on
the speeds 700, 800, 900, 1000, 1200, 1400, 3000 rpm x loads 25 %, 100 % of it (70 of its 240
points, which hold every bracket of the crossings quoted):
where each design saturates, where %Att drops below 80 %, the high-speed plateau; and the
swing's T / Omega^2 law at small swing as a physics check of the whole grid."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cpva_mbs.analysis.operating_map import OperatingMap
from cpva_mbs.workflows.studies import load_study, run_study
from cpva_mbs.workflows.studies.map_report import map_rows

from tests.regression import load

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

MAP = Path(__file__).resolve().parents[2] / "models" / "operating_range" / "study_map_order1.toml"
SPEEDS, LOADS = (700.0, 800.0, 900.0, 1000.0, 1200.0, 1400.0, 3000.0), (0.25, 1.0)


@pytest.fixture(scope="module")
def omap(tmp_path_factory) -> OperatingMap:
    study = load_study(MAP).map_subset(speed_rpm=SPEEDS, load=LOADS)
    run = run_study(study, tmp_path_factory.mktemp("map"), workers=2, progress=False)
    assert run.failed == [], run.failed
    return OperatingMap.from_rows(map_rows(run), groups=("PM", "CONV-T", "DIV-T", "CONV-CS", "DIV-CS"))


def _at(omap: OperatingMap, group: str, speed: float, load: float, what: str = "percent") -> float:
    """The map's ``what`` of ``group`` at a grid point."""
    g, j, k = omap.group_index(group), list(omap.load).index(load), list(omap.speed_rpm).index(speed)
    return float(omap.quantity(what)[g, j, k])


def _status(omap, group, speed, load) -> str:
    g, j, k = omap.group_index(group), list(omap.load).index(load), list(omap.speed_rpm).index(speed)
    return str(omap.status[g, j, k])


def test_where_each_design_saturates_at_full_load(omap):
    # the README: CONV-T and CONV-CS up to 1000 rpm, DIV-CS up to 900 rpm, DIV-T and PM never
    for group, last in (("CONV-T", 1000.0), ("CONV-CS", 1000.0), ("DIV-CS", 900.0)):
        assert omap.saturation_speed(group)[1] == last, group
        above = [s for s in SPEEDS if s > last]
        assert all(_status(omap, group, s, 1.0) == "complete" for s in above), group
    for group in ("PM", "DIV-T"):
        assert np.all(omap.status[omap.group_index(group)] == "complete"), group
    # at 25 % load (the paper's torque) nothing saturates
    assert np.all(omap.status[:, 0, :] == "complete")


def test_readme_values(omap):
    reg = load("operating_map")
    rows = {q: omap.quantity(q) for q in ("percent", "order:1", "swing_ratio")}
    for key, expected in reg.values.items():
        group, rest = key.split(".", 1)
        g = omap.group_index(group)
        name = rest.rsplit(".", 1)[1]
        if name in ("drop_below_80_rpm", "order1_drop_below_80_rpm", "saturated_up_to_rpm"):
            j = list(omap.load).index(float(rest.rsplit(".", 1)[0]))
            if name == "saturated_up_to_rpm":
                value = float(omap.saturation_speed(group)[j])
            else:
                value = float(omap.drop_below(group, 80.0, "percent" if name.startswith("drop") else "order:1")[j])
        else:  # group.speed.load.what (the load may hold a decimal point)
            parts = key.split(".")
            k, j = list(omap.speed_rpm).index(float(parts[1])), list(omap.load).index(float(".".join(parts[2:-1])))
            if name == "saturated":
                value = float(omap.status[g, j, k] == "saturated")
            else:
                quantity = {"attenuation_percent": "percent", "order1_percent": "order:1", "swing_ratio": "swing_ratio"}[name]
                value = float(rows[quantity][g, j, k])
        if np.isnan(expected):  # never below 80 % / never saturated on this row
            assert np.isnan(value), (key, value)
        else:
            reg.check(key, value)


def test_small_swings_follow_the_linear_law(omap):
    """Linear absorber: the steady swing that cancels T is proportional to T / Omega^2
    (docs/theory.md §10). Between 1200 and 3000 rpm at 25 % load (swing <= 0.18 of the limit
    for the T and CS designs, <= 0.05 rad for PM) the ratio is (3000/1200)^2 = 6.25, and 100 %
    load swings 4 x the 25 % one at 3000 rpm; the amplitude-dependent order shift and the
    harmonics keep it within 4 % there."""
    for group in omap.groups:
        swing = lambda s, l: _at(omap, group, s, l, "max_swing")  # noqa: E731
        assert swing(1200.0, 0.25) / swing(3000.0, 0.25) == pytest.approx(6.25, rel=0.04), group
        assert swing(3000.0, 1.0) / swing(3000.0, 0.25) == pytest.approx(4.0, rel=0.04), group


def test_complete_points_stay_inside_the_limit_and_saturated_ones_swing_more(omap):
    """Every complete full-load point of a limited design swings inside the design's limit; at
    a saturated speed the 25 % run already swings more than at any complete full-load speed /
    4 (the swing grows with T and falls with speed: a saturated point sits where the 25 % swing
    is largest). The linear x 4 extrapolation is not a bound: CONV-T softens (its swing at
    1000 rpm, 25 % load, x 4 is 0.35 rad, yet full load reaches the 0.43 rad limit)."""
    for group in ("CONV-T", "CONV-CS", "DIV-CS", "DIV-T"):
        g = omap.group_index(group)
        limit = float(omap.swing_limit[g])
        done = omap.status[g, 1] == "complete"
        assert np.all(omap.max_swing[g, 1, done] < limit), group
        if (~done).any():
            assert omap.max_swing[g, 0, ~done].min() > omap.max_swing[g, 0, done].max(), group
