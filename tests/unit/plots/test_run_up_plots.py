"""Run-up figures: the order lines, the order map's cells and the swing lines with their
limits ARE the analysis objects' arrays (nothing recomputed), with the axes labelled in the
objects' units. Synthetic objects, no simulation."""
from __future__ import annotations

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

from cpva_mbs.analysis.run_up import RunUpOrderMap, RunUpOrders  # noqa: E402
from cpva_mbs.model.labels import groups  # noqa: E402
from cpva_mbs.plots.run_up import plot_run_up_order_map, plot_run_up_swing  # noqa: E402
from tests.helpers.group_models import group_model  # noqa: E402

SPEED = np.linspace(700.0, 1500.0, 12)  # rpm
TIME = np.linspace(2.5, 29.5, 12)  # s


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _orders(baseline: bool = True) -> RunUpOrders:
    amplitude = np.column_stack([2.0 + SPEED / 500.0, 7.0 * (700.0 / SPEED) ** 2])
    base = None
    if baseline:
        base = RunUpOrders(SPEED, TIME, (1.0, 2.0), np.full((12, 2), 94.0), np.zeros(12), 8.0)
    swings = {"roller_slot[0]": 0.17 * (700.0 / SPEED) ** 2, "point_mass[1]": 0.05 * (700.0 / SPEED) ** 2,
              "trapezoidal[2]": 0.3 * (700.0 / SPEED) ** 2}
    return RunUpOrders(SPEED, TIME, (1.0, 2.0), amplitude, swings["trapezoidal[2]"], 8.0, "a run-up", base, swings,
                       {"roller_slot[0]": 0.3, "point_mass[1]": None, "trapezoidal[2]": 0.25},
                       groups(group_model("roller_slot", "point_mass", "trapezoidal")))


def test_order_lines_are_the_amplitudes_with_and_without_absorbers():
    orders = _orders()
    ax = orders.plot()
    assert ax.get_xlabel() == "mean speed [rpm]" and "rad/s$^2$" in ax.get_ylabel()
    assert ax.get_yscale() == "log" and ax.get_title() == "a run-up"
    lines = {line.get_label(): line for line in ax.lines}
    for k, order in enumerate((1.0, 2.0)):
        np.testing.assert_array_equal(lines[f"order {order:g}"].get_xdata(), SPEED)
        np.testing.assert_array_equal(lines[f"order {order:g}"].get_ydata(), orders.amplitude[:, k])
        np.testing.assert_array_equal(lines[f"order {order:g}, without absorbers"].get_ydata(), np.full(12, 94.0))


def test_order_map_cells_are_the_maps_amplitudes_on_a_log_scale():
    orders = np.arange(1, 21) / 8.0
    amplitude = np.outer(SPEED / 1000.0, np.exp(-orders))
    amplitude[:, 7] = 5.0  # order 1
    order_map = RunUpOrderMap(SPEED, TIME, orders, amplitude, 8.0, (1.0,), "map")
    ax = order_map.plot()
    (mesh,) = [c for c in ax.collections if c.get_gid() == "order-map"]
    # one cell per (order, window), in pcolormesh's row-major order: rows = orders
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(20, 12), amplitude.T)
    assert isinstance(mesh.norm, LogNorm) and mesh.norm.vmax == pytest.approx(5.0)
    assert mesh.norm.vmin == pytest.approx(5.0e-4)  # default dynamic range 1e4
    corners = mesh.get_coordinates()  # (orders + 1, windows + 1, 2): cell edges
    centres_x = 0.5 * (corners[0, 1:, 0] + corners[0, :-1, 0])
    centres_y = 0.5 * (corners[1:, 0, 1] + corners[:-1, 0, 1])
    np.testing.assert_allclose(centres_x, SPEED)  # evenly spaced speeds: cells centred on them
    np.testing.assert_allclose(centres_y, orders)
    assert ax.get_xlabel() == "mean speed [rpm]" and ax.get_ylabel() == "order" and ax.get_title() == "map"
    assert len(ax.figure.axes) == 2  # the colour bar
    assert "rad/s$^2$" in ax.figure.axes[1].get_ylabel()
    ax2 = plot_run_up_order_map(order_map, colorbar=False, dynamic_range=10.0)
    assert len(ax2.figure.axes) == 1 and ax2.collections[0].norm.vmin == pytest.approx(0.5)


def test_swing_lines_and_limits_per_group():
    orders = _orders()
    ax = orders.plot_swing()
    assert ax.get_xlabel() == "mean speed [rpm]" and "[rad]" in ax.get_ylabel()
    by_gid = {line.get_gid(): line for line in ax.lines}
    for group, peak in orders.group_swing_max.items():
        np.testing.assert_array_equal(by_gid[f"swing:{group}"].get_xdata(), SPEED)
        np.testing.assert_array_equal(by_gid[f"swing:{group}"].get_ydata(), peak)
    # limits: horizontal lines at the groups' limits, in their colours; none for a point mass
    for group in ("roller_slot[0]", "trapezoidal[2]"):
        limit = by_gid[f"limit:{group}"]
        assert set(np.asarray(limit.get_ydata(), float)) == {orders.swing_limits[group]}
        assert limit.get_color() == by_gid[f"swing:{group}"].get_color()
    assert "limit:point_mass[1]" not in by_gid
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "CS group 0: slot end 0.3 rad" in labels and "T group 2: swing limit 0.25 rad" in labels


def test_swing_figure_without_groups_falls_back_to_the_overall_maximum():
    orders = RunUpOrders(SPEED, TIME, (1.0,), np.ones((12, 1)), 0.1 * np.ones(12), 8.0)
    ax = plot_run_up_swing(orders)
    (line,) = ax.lines
    np.testing.assert_array_equal(line.get_ydata(), orders.swing_max)


def test_a_roller_path_limit_is_labelled_in_metres_of_arc():
    """A roller path's swing coordinate is the arc length s (m) and its limit is
    ``max_travel`` in m (RollerPathGroup.swing_limit): its dashed line is labelled in m, an
    angle group's beside it in rad."""
    travel = 0.004 * (700.0 / SPEED) ** 2  # m of arc
    swings = {"roller_path[0]": travel, "trapezoidal[1]": 0.3 * (700.0 / SPEED) ** 2}
    orders = RunUpOrders(SPEED, TIME, (1.0,), np.ones((12, 1)), swings["trapezoidal[1]"], 8.0, "a run-up", None,
                         swings, {"roller_path[0]": 0.012, "trapezoidal[1]": 0.25},
                         groups(group_model("roller_path", "trapezoidal")))
    ax = plot_run_up_swing(orders)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "roller_path[0]: swing limit 0.012 m" in labels and "T group 1: swing limit 0.25 rad" in labels
    limit = {line.get_gid(): line for line in ax.lines}["limit:roller_path[0]"]
    assert set(np.asarray(limit.get_ydata(), float)) == {0.012}
