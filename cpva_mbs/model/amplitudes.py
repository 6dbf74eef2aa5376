"""Engine-order torque amplitudes over the operating range: a table over mean speed and load.

An engine's order torques depend on where it runs: the gas-pressure harmonics grow about in
proportion to the load (the indicated mean torque), the reciprocating-mass inertia torque with
the square of the speed and not with the load, and the two add with their signs. An
:class:`AmplitudeTable` holds T_i at the nodes of a speed x load grid; between the nodes it is
interpolated linearly in each axis (bilinear), and it is not extrapolated.

The simulation needs it as a kernel of the :mod:`cpva_mbs.core.xmath` namespace
(:meth:`AmplitudeTable.speed_kernel`): the load is a number of the model and is interpolated
first, the speed (e.g. a run-up's reference speed, an expression) then enters a
piecewise-linear sum built from ``minimum``/``maximum`` alone.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cpva_mbs.core.errors import ModelError
from cpva_mbs.model import checks
from cpva_mbs.core.units import rpm_to_rad_s

AXIS_TOLERANCE = 1e-9
"""Relative slack at an axis end: a query this close beyond the first or last node (the
rounding of an rpm converted to rad/s and back) is taken at the node, not refused."""


@dataclass(frozen=True)
class AmplitudeTable:
    """Order torque amplitudes T_i(speed, load) on a grid, N m.

    Parameters
    ----------
    speed_rpm : tuple of float
        Mean-speed nodes, rpm: strictly increasing, > 0, at least two.
    load : tuple of float
        Load nodes, fraction of full load (1 = full load): strictly increasing, > 0; a single
        value is a table for that load only.
    amplitudes : tuple of tuple of tuple of float
        ``amplitudes[i][j][k]``: T_i (N m, signed) of order i at ``speed_rpm[j]`` and
        ``load[k]``; shape (orders, speeds, loads). A sign change is a phase change of pi.
    """

    speed_rpm: tuple[float, ...]
    load: tuple[float, ...]
    amplitudes: tuple[tuple[tuple[float, ...], ...], ...]

    def __post_init__(self) -> None:
        speeds = _axis(self.speed_rpm, "speed_rpm", "rpm", minimum_length=2)
        loads = _axis(self.load, "load", "", minimum_length=1)
        checks.assign(self, "speed_rpm", speeds)
        checks.assign(self, "load", loads)
        checks.assign(self, "amplitudes", _grid(self.amplitudes, len(speeds), len(loads)))

    @property
    def order_count(self) -> int:
        """Number of orders (the table's first axis)."""
        return len(self.amplitudes)

    def at(self, speed_rpm: float, load: float) -> tuple[float, ...]:
        """T_i at ``speed_rpm`` (rpm) and ``load`` (fraction of full load), N m: bilinear
        interpolation in the cell that holds the point.

        Raises
        ------
        ValueError
            For a speed or load outside the table's axes (the message names the range).
        """
        speed = _inside(float(speed_rpm), self.speed_rpm, "speed", "rpm")
        rows = self._rows_at_load(load)
        return tuple(float(np.interp(speed, self.speed_rpm, row)) for row in rows)

    def speed_kernel(self, xm, speed, load: float) -> list:
        """T_i as a kernel of the mean speed ``speed`` (rad/s, an ``xm`` expression) at the
        fixed ``load``, N m, one per order.

        The load axis is interpolated numerically; the speed dependence is the
        piecewise-linear ``T(w) = T_0 + sum_j s_j (clip(w, w_j, w_j+1) - w_j)`` with the
        slopes ``s_j`` between the nodes ``w_j`` (rad/s), i.e. :func:`numpy.interp`, built
        from ``xm.minimum``/``xm.maximum`` only: constant beyond the first and last node (a
        run-up's reference speed stays inside; :meth:`at` refuses a point outside).

        Raises
        ------
        ValueError
            For a load outside the load axis.
        """
        nodes = [rpm_to_rad_s(s) for s in self.speed_rpm]
        out = []
        for row in self._rows_at_load(load):
            total = xm.real(float(row[0]))
            for j in range(len(nodes) - 1):
                slope = (float(row[j + 1]) - float(row[j])) / (nodes[j + 1] - nodes[j])
                if slope == 0.0:  # a flat segment adds nothing: keep the expression short
                    continue
                clipped = xm.minimum(xm.maximum(speed, xm.real(nodes[j])), xm.real(nodes[j + 1]))
                total = total + slope * (clipped - nodes[j])
            out.append(total)
        return out

    def _rows_at_load(self, load: float) -> list[np.ndarray]:
        """Per order, the amplitudes at every speed node interpolated to ``load``.

        :func:`numpy.interp` and not scipy's ``RegularGridInterpolator``: :meth:`speed_kernel`
        needs the rows at the speed nodes anyway (its speed axis is an expression), and the grid
        interpolator gives the same values (within 4e-16) in twice the time (54 vs 28 us a call).
        """
        value = _inside(float(load), self.load, "load", "")
        grid = np.asarray(self.amplitudes, float)  # (orders, speeds, loads)
        if len(self.load) == 1:
            return [grid[i, :, 0] for i in range(grid.shape[0])]
        return [np.array([np.interp(value, self.load, grid[i, j]) for j in range(grid.shape[1])])
                for i in range(grid.shape[0])]

    def to_dict(self) -> dict[str, Any]:
        """The ``[excitation.table]`` table."""
        return {"speed_rpm": list(self.speed_rpm), "load": list(self.load),
                "amplitudes": [[list(row) for row in order] for order in self.amplitudes]}


def _axis(value: Any, field: str, unit: str, *, minimum_length: int) -> tuple[float, ...]:
    """A strictly increasing axis of positive numbers."""
    axis = checks.numbers(value, field, positive=True, unit=unit)
    if len(axis) < minimum_length:
        raise ModelError(f"expected at least {minimum_length} values (the table interpolates between them), "
                         f"got {list(axis)}", field=field)
    if any(b <= a for a, b in zip(axis, axis[1:])):
        raise ModelError(f"expected strictly increasing values, got {list(axis)}", field=field)
    return axis


def _grid(value: Any, speeds: int, loads: int) -> tuple[tuple[tuple[float, ...], ...], ...]:
    """``amplitudes`` checked to the shape (orders >= 1, speeds, loads), as nested tuples."""
    shape = f"per order a {speeds} x {loads} array (one row per speed_rpm entry, one value per load entry)"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or not value:
        raise ModelError(f"expected a non-empty list holding, {shape}, got {value!r}", field="amplitudes")
    orders = []
    for i, order in enumerate(value):
        if not isinstance(order, (list, tuple)) or len(order) != speeds:
            got = f"{len(order)} rows" if isinstance(order, (list, tuple)) else repr(order)
            raise ModelError(f"expected {speeds} rows, one per speed_rpm entry, got {got}",
                             field=f"amplitudes[{i}]")
        rows = []
        for j, row in enumerate(order):
            where = f"amplitudes[{i}][{j}]"
            if not isinstance(row, (list, tuple)) or len(row) != loads:
                got = f"{len(row)} values" if isinstance(row, (list, tuple)) else repr(row)
                raise ModelError(f"expected {loads} value(s), one per load entry, N m, got {got}", field=where)
            rows.append(checks.numbers(row, where, unit="N m"))
        orders.append(tuple(rows))
    return tuple(orders)


def _inside(value: float, axis: tuple[float, ...], what: str, unit: str) -> float:
    """``value`` within ``[axis[0], axis[-1]]`` (up to :data:`AXIS_TOLERANCE`), clipped."""
    low, high = axis[0], axis[-1]
    slack = AXIS_TOLERANCE * max(abs(low), abs(high))
    if not (low - slack <= value <= high + slack):
        u = f" {unit}" if unit else ""
        span = f"[{low:g}, {high:g}]{u}" if high > low else f"{low:g}{u} (the table's only {what})"
        raise ValueError(f"{what} {value:g}{u} is outside the amplitude table's {what} range {span}")
    return min(max(value, low), high)
