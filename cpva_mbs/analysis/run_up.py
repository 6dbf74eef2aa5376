"""Run-up order tracking: order amplitude of the rotor's angular acceleration against mean speed.

A run-up (``[run_up]``, :mod:`cpva_mbs.model.run_up`) sweeps the mean speed, so the analysis
resamples the rotor acceleration onto the rotor's own angle and takes each order's amplitude
over consecutive windows of whole revolutions (:func:`cpva_mbs.analysis.orders.order_track`,
shared with the start-up analysis). Each window is reported at its mean speed (rpm); the
largest pendulum swing over the same window comes with it, overall and per absorber group
beside the group's swing limit (``Result.meta["swing_limits"]``: a slot end, a four-bar's
usable range). The excitation ramp (``excitation.ramp_time``) is left out: the torque is not
yet at its amplitude there.

* :func:`run_up_orders`: the excitation orders (or given ones) per window, with the swing;
* :func:`run_up_order_map`: every order on the windows' 1/N grid up to a maximum (the order
  map, a waterfall seen from above);
* :func:`run_up_events`: where the sweep meets a limit (slot end, swing limit), a pendulum
  swings beyond 90 deg or turns over its pivot, jumps, and roller lift-off or sliding
  (:mod:`cpva_mbs.analysis.run_up_detection`, whose detectors work on plain arrays).

What the tracking reads from a result (its samples, default orders and angle resolution, the
swing per group and window) is :mod:`cpva_mbs.analysis.run_up_tracking`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from cpva_mbs.analysis.orders import OrderTrack, order_track
from cpva_mbs.analysis.run_up_detection import (EVENT_KINDS, QUARTER_TURN_RAD, RunUpEvent, jump_events,
                                                limit_events, run_up_events, stop_event, swing_events, threshold_events)
from cpva_mbs.analysis.run_up_tracking import (AnalysedSamples, absorber_groups, analysed_samples,
                                               default_samples_per_revolution, excitation_orders, mean_speed_at,
                                               swing_groups, swing_maxima)

if TYPE_CHECKING:
    from cpva_mbs.model.labels import Group
    from cpva_mbs.model.spec import Model

__all__ = ["EVENT_KINDS", "QUARTER_TURN_RAD", "RunUpEvent", "RunUpOrderMap", "RunUpOrders", "jump_events",
           "limit_events", "mean_speed_at", "run_up_events", "run_up_order_map", "run_up_orders", "stop_event",
           "swing_events", "swing_groups", "threshold_events"]

DEFAULT_REVOLUTIONS = 8.0
"""Window length, revolutions of the rotor: orders that are multiples of 1/8 are exact, and a
window spans 8 revolutions (0.4-0.8 s between 600 and 1200 rpm), short against a slow sweep."""

ORDER_MAP_SPAN = 2.5
"""Default top of the order map, x the highest excitation order: it shows the excited orders,
the harmonics a circular pendulum adds at twice them, and the gaps between."""


def _orders_to_track(model: Model | None, orders: Sequence[float] | None) -> tuple[float, ...]:
    """``orders`` as floats; by default the model's excitation orders."""
    if orders is None:
        return excitation_orders(model, "run_up_orders")
    return tuple(float(o) for o in orders)


def _track(result: Any, samples: AnalysedSamples, orders: Sequence[float], revolutions: float,
           samples_per_revolution: int) -> OrderTrack:
    """:func:`cpva_mbs.analysis.orders.order_track` of the rotor acceleration (rad/s^2) over the
    analysed samples, in consecutive windows of ``revolutions``."""
    keep = samples.keep
    return order_track(samples.time, result.channel("rotor")[keep], result.channel("rotor", 2)[keep], orders,
                       window_revolutions=revolutions, hop_revolutions=revolutions,
                       samples_per_revolution=samples_per_revolution, unit="rad/s^2")


@dataclass
class RunUpOrders:
    """Order amplitudes of the rotor acceleration per crank-angle window of a run-up.

    Attributes
    ----------
    speed_rpm : ndarray
        Mean rotor speed over each window, rpm.
    time : ndarray
        Window centre, s.
    orders : tuple of float
    amplitude : ndarray, shape (windows, orders)
        Single-sided amplitude of each order of the rotor angular acceleration, rad/s^2.
    swing_max : ndarray
        Largest |swing| of any pendulum over each window, rad (zeros without absorbers).
    revolutions : float
        Window length, revolutions.
    title : str
    baseline : RunUpOrders or None
        The same analysis of the run without absorbers, when one was given.
    group_swing_max : dict of str to ndarray
        Largest |swing| of each absorber group's pendula over each window, rad, by the group's
        label (``"roller_slot[0]"``, the prefix of its swing channels).
    swing_limits : dict of str to float or None
        Each group's swing limit, rad (``Result.meta["swing_limits"]``: the slot end of a
        roller-in-slot group, the usable range of a trapezoidal one; None: unbounded).
    groups : dict of str to Group
        Each absorber group of the result's model by its label
        (:class:`cpva_mbs.model.labels.Group`: its index and the group; empty without a model).
    """

    speed_rpm: np.ndarray
    time: np.ndarray
    orders: tuple[float, ...]
    amplitude: np.ndarray
    swing_max: np.ndarray
    revolutions: float
    title: str = ""
    baseline: "RunUpOrders | None" = None
    group_swing_max: dict[str, np.ndarray] = field(default_factory=dict)
    swing_limits: dict[str, float | None] = field(default_factory=dict)
    groups: dict[str, Group] = field(default_factory=dict)

    def order(self, order: float) -> np.ndarray:
        """Amplitude of ``order`` per window, rad/s^2."""
        for k, o in enumerate(self.orders):
            if abs(o - order) < 1e-9:
                return self.amplitude[:, k]
        raise KeyError(f"order {order} was not tracked; tracked: {list(self.orders)}")

    def at_speed(self, order: float, speed_rpm: float) -> float:
        """Amplitude of ``order`` interpolated at mean speed ``speed_rpm`` (rpm), rad/s^2."""
        speed, values = self.speed_rpm, self.order(order)
        sort = np.argsort(speed)
        return float(np.interp(speed_rpm, speed[sort], values[sort]))

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Amplitude vs rpm, one line per order (dashed: without absorbers); see
        :func:`cpva_mbs.plots.run_up.plot_run_up_orders`. Returns the Axes."""
        from cpva_mbs.plots.run_up import plot_run_up_orders  # lazy: plots/ sits above analysis/

        return plot_run_up_orders(self, ax, **kwargs)

    def plot_swing(self, ax: Any = None, **kwargs: Any) -> Any:
        """Largest |swing| per group vs rpm with each group's limit as a horizontal line; see
        :func:`cpva_mbs.plots.run_up.plot_run_up_swing`. Returns the Axes."""
        from cpva_mbs.plots.run_up import plot_run_up_swing  # lazy: plots/ sits above analysis/

        return plot_run_up_swing(self, ax, **kwargs)


def run_up_orders(
    result: Any,
    orders: Sequence[float] | None = None,
    revolutions: float = DEFAULT_REVOLUTIONS,
    *,
    baseline: Any = None,
    start: float | None = None,
    samples_per_revolution: int | None = None,
) -> RunUpOrders:
    """Order-track a run-up's rotor acceleration against its mean speed.

    Parameters
    ----------
    result : Result
        A full-history result (:func:`cpva_mbs.run.simulate`) of a run-up model (any run with the
        ``"rotor"`` channel works; a failed run's partial result is analysed up to its end).
    orders : sequence of float or None
        Orders to track (default: the excitation orders of the result's model; on a driveline
        the engine's firing order n_cyl / 2 and its double).
    revolutions : float
        Window length in revolutions of the rotor (consecutive, not overlapping); orders that
        are multiples of 1 / revolutions are tracked without leakage.
    baseline : Result or None
        The same run without absorbers: analysed the same way and attached as ``.baseline``.
    start : float or None
        Analyse from this time, s (default: the end of the excitation ramp; 0 on a driveline).
    samples_per_revolution : int or None
        Angle resolution (default: 16 x the highest order, at least 64; 256 on a driveline).

    Returns
    -------
    RunUpOrders
    """
    samples = analysed_samples(result, start, "run_up_orders")
    orders = _orders_to_track(samples.model, orders)
    if samples_per_revolution is None:
        samples_per_revolution = default_samples_per_revolution(samples.model, max(orders))
    track = _track(result, samples, orders, revolutions, samples_per_revolution)
    swing_max, group_max = swing_maxima(result, samples, samples_per_revolution, revolutions, len(track.time))
    limits = dict(result.meta.get("swing_limits") or {label: None for label in group_max})
    base = None
    if baseline is not None:
        base = run_up_orders(baseline, orders, revolutions, start=samples.start,
                             samples_per_revolution=samples_per_revolution)
    title = str(result.meta.get("title") or "")
    return RunUpOrders(track.speed_rpm, track.time, orders, track.amplitude, swing_max, float(revolutions), title, base,
                       group_max, limits, absorber_groups(result))


# -- order map ---------------------------------------------------------------------------------
@dataclass
class RunUpOrderMap:
    """Every order on the windows' 1/revolutions grid, per crank-angle window of a run-up.

    Attributes
    ----------
    speed_rpm : ndarray, shape (windows,)
        Mean rotor speed over each window, rpm.
    time : ndarray, shape (windows,)
        Window centre, s.
    orders : ndarray, shape (orders,)
        k / revolutions for k = 1 ... up to the map's top order.
    amplitude : ndarray, shape (windows, orders)
        Single-sided amplitude of the rotor angular acceleration, rad/s^2.
    revolutions : float
        Window length, revolutions.
    excitation_orders : tuple of float
        The model's excitation orders (marked on the map).
    title : str
    """

    speed_rpm: np.ndarray
    time: np.ndarray
    orders: np.ndarray
    amplitude: np.ndarray
    revolutions: float
    excitation_orders: tuple[float, ...] = ()
    title: str = ""

    def order(self, order: float) -> np.ndarray:
        """Amplitude of ``order`` (a multiple of 1 / revolutions) per window, rad/s^2."""
        k = int(np.argmin(np.abs(self.orders - order)))
        if abs(self.orders[k] - order) > 1e-9:
            raise KeyError(f"order {order} is not on the map's grid (multiples of 1/{self.revolutions:g} "
                           f"up to {self.orders[-1]:g})")
        return self.amplitude[:, k]

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Order map: x mean speed (rpm), y order, colour amplitude (log scale); see
        :func:`cpva_mbs.plots.run_up.plot_run_up_order_map`. Returns the Axes."""
        from cpva_mbs.plots.run_up import plot_run_up_order_map  # lazy: plots/ sits above analysis/

        return plot_run_up_order_map(self, ax, **kwargs)


def run_up_order_map(
    result: Any,
    revolutions: float = DEFAULT_REVOLUTIONS,
    max_order: float | None = None,
    *,
    start: float | None = None,
    samples_per_revolution: int | None = None,
) -> RunUpOrderMap:
    """Order map of a run-up: the rotor acceleration's amplitude at every order k/revolutions
    (k = 1, 2, ...) up to ``max_order``, per crank-angle window, against mean speed.

    Parameters
    ----------
    result : Result
        A full-history result, as for :func:`run_up_orders`.
    revolutions : float
        Window length in revolutions (the order resolution is 1 / revolutions).
    max_order : float or None
        Top of the map (default: :data:`ORDER_MAP_SPAN` x the highest excitation order).
    start : float or None
        Analyse from this time, s (default: the end of the excitation ramp).
    samples_per_revolution : int or None
        Angle resolution (default: 16 x max_order, at least 64; 256 on a driveline).

    Returns
    -------
    RunUpOrderMap
    """
    samples = analysed_samples(result, start, "run_up_order_map")
    excitation = _marked_orders(samples.model)
    grid = _order_grid(_map_top(max_order, excitation), revolutions)
    if samples_per_revolution is None:
        samples_per_revolution = default_samples_per_revolution(samples.model, grid[-1])
    track = _track(result, samples, tuple(grid), revolutions, samples_per_revolution)
    return RunUpOrderMap(track.speed_rpm, track.time, grid, track.amplitude, float(revolutions), excitation,
                         str(result.meta.get("title") or ""))


def _marked_orders(model: Model | None) -> tuple[float, ...]:
    """The excitation orders to mark on the map; none when the model has none."""
    try:
        return excitation_orders(model, "run_up_order_map")
    except ValueError:  # nothing to mark on the map
        return ()


def _map_top(max_order: float | None, excitation: tuple[float, ...]) -> float:
    """``max_order``, by default :data:`ORDER_MAP_SPAN` x the highest excitation order."""
    if max_order is not None:
        return max_order
    if not excitation:
        raise ValueError("run_up_order_map: the model has no excitation orders; pass max_order=")
    return ORDER_MAP_SPAN * max(excitation)


def _order_grid(max_order: float, revolutions: float) -> np.ndarray:
    """k / revolutions for k = 1 ... up to ``max_order``.

    Raises
    ------
    ValueError
        For ``revolutions`` not > 0, or ``max_order`` below the first order of the grid.
    """
    if not (math.isfinite(revolutions) and revolutions > 0):
        raise ValueError(f"run_up_order_map: revolutions must be > 0, got {revolutions!r}")
    count = int(math.floor(max_order * revolutions + 1e-9))
    if count < 1:
        raise ValueError(f"run_up_order_map: max_order = {max_order:g} is below the grid's first order "
                         f"1/{revolutions:g}")
    return np.arange(1, count + 1) / revolutions
