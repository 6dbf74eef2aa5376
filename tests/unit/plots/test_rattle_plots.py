"""Rattle figures (:mod:`cpva_mbs.plots.rattle`): the impact markers ARE the report's onsets,
rotor speeds and velocities, the swing curves the result's stored channels, the stop lines the
given or the groups' ``swing_stops()``. The built record of the rattle analysis's tests, no
simulation."""
from __future__ import annotations

from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cpva_mbs.analysis.rattle import rattle  # noqa: E402
from cpva_mbs.plots.rattle import KIND_MARKERS, plot_impacts, plot_swing_stops, swing_stops  # noqa: E402
from tests.unit.analysis.test_rattle import FREE, HERTZ, ROLLER, STOP, STUCK, built_result  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _by_gid(fig, gid: str) -> list:
    return [a for ax in fig.axes for a in ax.get_children() if a.get_gid() == gid]


@pytest.fixture(scope="module")
def report():
    return rattle(built_result(), phases=[("start", 0.0, 0.5), ("stop", 0.5, 1.0)])


def test_impact_markers_are_the_reports_onsets_speeds_and_velocities(report):
    fig = plot_impacts(report)
    fastest = max(i.velocity_m_s for i in report.impacts)
    cmap = matplotlib.colormaps["viridis"]
    rows = {name: len(report.pendula) - 1 - k for k, name in enumerate(report.pendula)}
    for name in report.pendula:
        mine = report.impacts_of(name)
        for axis, value in (("time", lambda i: i.start_s), ("rpm", lambda i: i.speed_rpm)):
            colls = _by_gid(fig, f"impacts:{axis}:{name}")
            offsets = np.concatenate([c.get_offsets() for c in colls]) if colls else np.zeros((0, 2))
            assert sorted(offsets[:, 0]) == pytest.approx(sorted(value(i) for i in mine))
            # in the pendulum's row (kinds offset within it by less than half a row)
            assert np.all(np.abs(offsets[:, 1] - rows[name]) < 0.5)
    (top,) = [i for i in report.impacts if i.velocity_m_s == fastest]
    (coll,) = _by_gid(fig, f"impacts:time:{top.pendulum}")
    assert coll.get_facecolors()[np.argmax(coll.get_sizes())] == pytest.approx(cmap(1.0))
    assert _by_gid(fig, "phase:start") and _by_gid(fig, "phase:stop")
    labels = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert labels == list(report.pendula)[::-1]
    assert STUCK in labels and not _by_gid(fig, f"impacts:time:{STUCK}")  # a row without impacts
    assert set(KIND_MARKERS) >= {i.kind for i in report.impacts}


def test_swing_curves_and_stop_lines():
    result = built_result()
    result.model = SimpleNamespace(absorbers=[
        SimpleNamespace(morphology="point_mass", count=3, swing_stops=lambda: (-1.0, 1.2)),
        SimpleNamespace(morphology="trapezoidal", count=1, swing_stops=lambda: [(-0.5, 0.4)]),
        SimpleNamespace(morphology="roller_slot", count=1, swing_stops=lambda: None)])
    report = rattle(result)
    drawn = swing_stops(report, {STUCK: (None, 0.05)})
    assert drawn[STOP] == (-1.0, 1.2) and drawn[FREE] == (-1.0, 1.2)  # the group's pair
    assert drawn[HERTZ] == (-0.5, 0.4)  # one pair per pendulum
    assert drawn[STUCK] == (None, 0.05)  # the argument wins
    assert ROLLER not in drawn  # a group without swing_stops()
    fig = plot_swing_stops(report, stops={STUCK: (None, 0.05)})
    for name in (STOP, STUCK, HERTZ, ROLLER, FREE):  # monitored and unmonitored swings
        (line,) = _by_gid(fig, f"swing:{name}")
        assert np.array_equal(line.get_ydata(), result.channel(name))
        assert np.array_equal(line.get_xdata(), result.time)
    (lo,) = _by_gid(fig, f"stop:lo:{STOP}")
    (hi,) = _by_gid(fig, f"stop:hi:{STOP}")
    assert (lo.get_ydata()[0], hi.get_ydata()[0]) == (-1.0, 1.2)
    assert not _by_gid(fig, f"stop:lo:{STUCK}") and _by_gid(fig, f"stop:hi:{STUCK}")[0].get_ydata()[0] == 0.05
    assert not _by_gid(fig, f"stop:lo:{ROLLER}")
    (marks,) = _by_gid(fig, f"onsets:stop:{STOP}")
    k = np.searchsorted(result.time, [i.start_s for i in report.impacts_of(STOP)], side="right") - 1
    assert np.array_equal(marks.get_ydata(), result.channel(STOP)[k])


def test_stops_argument_must_be_pairs():
    report = rattle(built_result())
    with pytest.raises(ValueError, match=r"stops\['point_mass\[0\].0'\]: expected \(lo, hi\), got 3"):
        swing_stops(report, {STOP: 3})


def test_a_report_without_contacts_draws_its_note():
    t = np.arange(0, 1001) * 1e-3
    report = rattle(built_result(t, {}))
    assert report.pendula == () and len(report.unmonitored) == 5
    fig = plot_impacts(report)
    assert any(t.get_text() == "no pendulum with contact diagnostics" for t in fig.axes[0].texts)
    fig = plot_swing_stops(report)
    assert len(_by_gid(fig, f"swing:{FREE}")) == 1


def test_report_plot_returns_both_figures(report):
    figs = report.plot()
    assert len(figs) == 2
    assert _by_gid(figs[0], f"impacts:time:{STOP}") and _by_gid(figs[1], f"swing:{STOP}")
