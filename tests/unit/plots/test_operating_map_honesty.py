"""An operating map never hides a failure: the attenuation colour scale ends at 100 %, every
point with a value is drawn in its own colour even where the contours leave its cell blank
(next to a saturated point), saturated points carry their own mark, an undefined value (a
complete run whose %Att is NaN, e.g. zero excitation) is marked and reported as undefined with
its reason and never as passing, the lowest value says what it leaves out, and five designs
are laid out in rows of two (A4 width). Synthetic rows, no simulation."""
from __future__ import annotations

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cpva_mbs.analysis.operating_map import OperatingMap  # noqa: E402
from cpva_mbs.plots.operating_map import COLUMNS  # noqa: E402

SPEEDS = np.arange(600.0, 3001.0, 200.0)  # rpm
LOADS = np.array([0.25, 0.5, 0.75, 1.0])
DESIGNS = ("PM", "CONV-T", "DIV-T", "CONV-CS", "DIV-CS")
A4_WIDTH_IN = 8.27
REASON = "zero excitation: the index divides by zero"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def percent(speed, load):
    """99.6 - 30 L (700/rpm)^2 %: up to 99.5 % at 3000 rpm, never above 100."""
    return 99.6 - 30.0 * load * (700.0 / speed) ** 2


def build(designs=DESIGNS, zero=()):
    """Each design but PM has a limit 0.3 + 0.05 g rad that its swing 0.5 L (700/rpm)^2 (1 + 0.2 g)
    reaches at low speed and high load: those runs stop, "saturated", without %Att. Designs in
    ``zero`` run without excitation: complete, %Att undefined (NaN) with its reason."""
    rows = []
    for g, design in enumerate(designs):
        limit = None if design == "PM" else 0.3 + 0.05 * g
        for s in SPEEDS:
            for load in LOADS:
                swing = 0.5 * load * (700.0 / s) ** 2 * (1 + 0.2 * g)
                sat = limit is not None and swing >= limit and design not in zero
                value = None if sat or design in zero else percent(s, load)
                rows.append({"group": design, "speed_rpm": s, "load": load, "percent": value,
                             "orderwise_percent": {"1": value}, "swing_limit": limit,
                             "max_swing": 0.0 if design in zero else (limit if sat else swing),
                             "status": "saturated" if sat else "complete",
                             "percent_reason": REASON if design in zero else None})
    return OperatingMap.from_rows(rows, title="synthetic")


def panels(fig, designs=DESIGNS):
    return [ax for ax in fig.axes if ax.get_title() in designs]


def by_gid(ax, gid):
    found = [a for a in [*ax.lines, *ax.collections] if a.get_gid() == gid]
    assert len(found) == 1, (gid, [a.get_gid() for a in [*ax.lines, *ax.collections]])
    return found[0]


def test_the_attenuation_colour_scale_ends_at_100_percent():
    m = build()
    assert np.nanmax(m.percent) < 100.0
    fig = m.plot()
    for ax, design in zip(panels(fig), DESIGNS):
        filled = by_gid(ax, f"map:{design}")
        assert filled.levels[-1] == 100.0 and filled.norm.vmax == 100.0, filled.levels
        assert filled.levels[0] <= np.nanmin(m.percent)
    (bar,) = [ax for ax in fig.axes if ax.get_ylabel() == "%Att [%]"]
    assert bar.get_ylim()[1] == pytest.approx(100.0)
    # a quantity that is no attenuation keeps the nice step above its largest value
    swing = m.plot("max_swing", threshold=None)
    top = by_gid(panels(swing)[1], "map:CONV-T").levels[-1]
    assert top >= np.nanmax(m.max_swing)


def test_valid_points_are_drawn_next_to_saturated_ones_and_saturated_points_marked():
    m = build()
    fig = m.plot()
    hidden = 0
    for g, (ax, design) in enumerate(zip(panels(fig), DESIGNS)):
        dots = by_gid(ax, f"values:{design}")
        drawn = {(round(x, 6), round(y, 6)) for x, y in dots.get_offsets()}
        valid = {(round(s, 6), round(100 * x, 6)) for i, x in enumerate(LOADS) for j, s in enumerate(SPEEDS)
                 if np.isfinite(m.percent[g, i, j]) and not m.saturated[g, i, j]}
        assert drawn == valid, design
        # each dot in the colour of its own value's band, as the filled contours and the colour bar
        filled = by_gid(ax, f"map:{design}")
        for (x, y), colour in zip(dots.get_offsets(), dots.get_facecolors()):
            j, i = int(np.argmin(abs(SPEEDS - x))), int(np.argmin(abs(100 * LOADS - y)))
            band = int(np.searchsorted(filled.levels, m.percent[g, i, j], side="right")) - 1
            np.testing.assert_allclose(colour, filled.to_rgba(filled.layers[band]), atol=1e-12)
        saturated = {(round(float(x), 6), round(float(y), 6)) for x, y in
                     zip(*by_gid(ax, f"saturated:{design}").get_data())}
        assert saturated == {(round(s, 6), round(100 * x, 6)) for i, x in enumerate(LOADS)
                             for j, s in enumerate(SPEEDS) if m.saturated[g, i, j]}
        assert not saturated & drawn
        # valid points whose cell the contours leave blank (a saturated neighbour has no value)
        paths = [p for p in filled.get_paths() if len(p.vertices)]
        hidden += sum(1 for point in valid if not any(p.contains_point(point, radius=-1e-6) for p in paths))
    assert hidden > 0, "the case the dots are for: contours alone would hide valid points"


def test_five_designs_are_laid_out_in_rows_of_two_at_a4_width():
    fig = build().plot()
    axes = panels(fig)
    assert len(axes) == 5 and COLUMNS == 2
    assert fig.get_size_inches()[0] <= A4_WIDTH_IN
    rows = {}
    for ax in axes:
        spec = ax.get_subplotspec()
        rows.setdefault(spec.rowspan.start, []).append(spec.colspan.start)
    assert sorted(len(v) for v in rows.values()) == [1, 2, 2]
    assert all(ax.get_xlabel() == "speed [rpm]" for ax in axes)
    assert all(ax.get_ylabel() == "load [% of full]" for ax in axes if ax.get_subplotspec().is_first_col())
    bars = [ax for ax in fig.axes if ax not in axes]
    assert len(bars) == 1, "the unused grid cell is removed; one colour bar"


def test_an_undefined_value_is_shown_as_undefined_and_never_passes():
    m = build(designs=("PM", "CONV-T"), zero=("PM",))
    undefined = m.undefined()
    assert undefined[0].all() and not undefined[1].any()
    assert m.row_undefined("PM").all() and not m.row_undefined("CONV-T").any()
    assert np.isnan(m.drop_below("PM")).all()  # no value to cross: told apart by row_undefined
    table = m.summary_table(80.0)
    pm_rows = [line for line in table.splitlines() if line.startswith("| PM |")]
    assert len(pm_rows) == len(LOADS)
    assert all(f"undefined ({REASON})" in line and "never" not in line for line in pm_rows), pm_rows
    (low,) = m.lowest("PM")[:1]
    assert np.isnan(low["value"]) and low["undefined"] == len(SPEEDS) and low["reasons"] == [REASON]
    fig = m.plot()
    pm = panels(fig, ("PM", "CONV-T"))[0]
    marked = by_gid(pm, "undefined:PM")
    assert len(marked.get_xdata()) == len(SPEEDS) * len(LOADS)
    assert [t.get_text() for t in pm.texts] == [f"undefined at {len(SPEEDS) * len(LOADS)} point(s)\n(see the report)"]


def test_the_lowest_value_says_how_many_saturated_points_it_leaves_out():
    m = build(designs=("CONV-T",))
    for i, low in enumerate(m.lowest("CONV-T")):
        complete = (m.status[0, i] == "complete") & np.isfinite(m.percent[0, i])
        assert low["value"] == np.min(m.percent[0, i][complete])
        assert low["saturated"] == int(m.saturated[0, i].sum()) and low["undefined"] == 0
    assert m.lowest("CONV-T")[-1]["saturated"] > 0, "the full-load row holds saturated points"
