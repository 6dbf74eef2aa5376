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
  swings beyond 90 deg or turns over its pivot, jumps, and roller lift-off or sliding. The
  detection works on plain arrays (:func:`limit_events`, :func:`swing_events`,
  :func:`jump_events`, :func:`threshold_events`, :func:`stop_event`); :func:`run_up_events`
  only reads them from the analysis and the result.
"""
from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from cpva_mbs.analysis.orders import order_track, resample_to_angle, window_starts
from cpva_mbs.model.loader import morphology_class, rotor_class
from cpva_mbs.morphologies.base import AbsorberGroup
from cpva_mbs.rotors.base import Rotor
from cpva_mbs.units import RAD_S_TO_RPM

__all__ = ["EVENT_KINDS", "QUARTER_TURN_RAD", "RunUpEvent", "RunUpOrderMap", "RunUpOrders", "jump_events",
           "limit_events", "mean_speed_at", "run_up_events", "run_up_order_map", "run_up_orders", "stop_event",
           "swing_events", "threshold_events"]

DEFAULT_REVOLUTIONS = 8.0
"""Window length, revolutions of the rotor: orders that are multiples of 1/8 are exact, and a
window spans 8 revolutions (0.4-0.8 s between 600 and 1200 rpm), short against a slow sweep."""

ORDER_MAP_SPAN = 2.5
"""Default top of the order map, x the highest excitation order: it shows the excited orders,
the harmonics a circular pendulum adds at twice them, and the gaps between."""

EVENT_KINDS = ("slot_end", "swing_limit", "past_90_deg", "turn_over", "jump", "lift_off", "slide")
"""What :func:`run_up_events` reports."""

QUARTER_TURN_RAD = math.pi / 2
"""|swing| (rad) beyond which a pendulum is past the peak of its centrifugal restoring torque
(the attenuation analysis's warning level, :data:`cpva_mbs.analysis.attenuation.SWING_LIMIT_RAD`):
a ``"past_90_deg"`` event. Past pi it has turned over its pivot: a ``"turn_over"`` event."""

_GROUP = re.compile(r"^(?P<group>[A-Za-z_]+\[\d+\])(?:\.|$)")
# the simulation's violation conditions (Result.meta["violation"]["condition"]) -> event kind
_STOP_KINDS = {"slot_travel": "slot_end", "swing_limit": "swing_limit", "normal_force": "lift_off",
               "friction_use": "slide"}


def _prepare(result: Any, start: float | None, what: str) -> tuple[dict, float, np.ndarray, np.ndarray]:
    """The model fields, the analysis start (s) and the kept time and angle samples."""
    history = result.meta.get("history", {}) or {}
    if history.get("kind", "full") != "full":
        raise ValueError(f"{what} needs a full-history result (simulate(..., full_history=True))")
    model = result.meta.get("model") or {}
    if start is None:  # a rotor's own engine (a driveline's) fires from t = 0: no excitation ramp to skip
        own_engine = _rotor_class(model).own_engine
        start = 0.0 if own_engine else float(model.get("excitation", {}).get("ramp_time", 0.0))
    time = np.asarray(result.time, float)
    keep = time >= start
    if keep.sum() < 2:
        raise ValueError(f"{what}: no samples after start = {start:g} s")
    return model, float(start), keep, time[keep]


def _rotor_class(model: Mapping[str, Any]) -> type[Rotor]:
    """The registered class of the model's stored rotor table; the base :class:`Rotor`, whose
    declared defaults then apply, when none is registered under its type."""
    return rotor_class(model.get("rotor", {})) or Rotor


def _group_class(group: str) -> type[AbsorberGroup]:
    """The registered class of a group label's morphology (``"roller_slot[0]"``); the base
    :class:`AbsorberGroup`, whose declared defaults then apply, for any other label."""
    return morphology_class(group) or AbsorberGroup


def _default_samples(model: Mapping[str, Any], highest: float) -> int:
    """16 x the highest order, at least the rotor's ``run_up_samples_per_revolution`` (64; 256
    on a driveline)."""
    floor = _rotor_class(model).run_up_samples_per_revolution
    return max(floor, int(np.ceil(16 * highest)))


def _excitation_orders(model: Mapping[str, Any], what: str) -> tuple[float, ...]:
    engine = model.get("rotor", {}).get("engine") if _rotor_class(model).own_engine else None
    if engine:  # a four-stroke fires n_cyl / 2 times per revolution: that order and its double
        firing = len(engine.get("firing_order", ())) / 2.0
        return (firing, 2.0 * firing)
    orders = tuple(float(o) for o in model.get("excitation", {}).get("orders", ()))
    if not orders:
        raise ValueError(f"{what}: the model has no excitation orders; pass orders=")
    return orders


def swing_groups(result: Any) -> dict[str, list[int]]:
    """Columns of ``result.swing`` per absorber group, by the group's label
    (``"<morphology>[<index>]"``: the keys of ``meta["swing_limits"]``, else the prefixes of
    the swing channel names)."""
    names = list((getattr(result, "roles", None) or {}).get("swing", []))
    labels = list((result.meta.get("swing_limits") or {}).keys())
    if not labels:
        labels = list(dict.fromkeys(m.group("group") for n in names if (m := _GROUP.match(n))))
    return {label: [k for k, n in enumerate(names) if n == label or n.startswith(label + ".")] for label in labels}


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


def _window_max(t: np.ndarray, theta: np.ndarray, values: np.ndarray, samples_per_revolution: int,
                revolutions: float) -> np.ndarray:
    """Largest of ``values`` (sampled at ``t``) in each crank-angle window of order_track."""
    _, _, (peak,) = resample_to_angle(t, theta, [values], samples_per_revolution)
    begins, length = window_starts(len(peak), samples_per_revolution, revolutions, revolutions)
    return peak[begins[:, None] + np.arange(length)[None, :]].max(axis=1)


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
        A full-history result (:func:`cpva_mbs.simulate`) of a run-up model (any run with the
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
    model, start, keep, t = _prepare(result, start, "run_up_orders")
    orders = _excitation_orders(model, "run_up_orders") if orders is None else tuple(float(o) for o in orders)
    if samples_per_revolution is None:
        samples_per_revolution = _default_samples(model, max(orders))
    theta = result.channel("rotor")[keep]
    track = order_track(t, theta, result.channel("rotor", 2)[keep], orders, window_revolutions=revolutions,
                        hop_revolutions=revolutions, samples_per_revolution=samples_per_revolution,
                        unit="rad/s^2")
    swing = np.abs(result.swing[keep])
    groups = swing_groups(result)
    group_max = {}
    for label, columns in groups.items():
        # the same angle grid and windows as order_track: the largest swing in each window
        group_max[label] = (_window_max(t, theta, swing[:, columns].max(axis=1), samples_per_revolution, revolutions)
                            if columns else np.zeros(len(track.time)))
    if swing.shape[1]:
        swing_max = _window_max(t, theta, swing.max(axis=1), samples_per_revolution, revolutions)
    else:
        swing_max = np.zeros(len(track.time))
    limits = dict(result.meta.get("swing_limits") or {label: None for label in groups})
    base = None
    if baseline is not None:
        base = run_up_orders(baseline, orders, revolutions, start=start, samples_per_revolution=samples_per_revolution)
    title = str(result.meta.get("title") or "")
    return RunUpOrders(track.speed_rpm, track.time, orders, track.amplitude, swing_max, float(revolutions), title, base,
                       group_max, limits)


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
    model, start, keep, t = _prepare(result, start, "run_up_order_map")
    try:
        excitation = _excitation_orders(model, "run_up_order_map")
    except ValueError:  # nothing to mark on the map
        excitation = ()
    if max_order is None:
        if not excitation:
            raise ValueError("run_up_order_map: the model has no excitation orders; pass max_order=")
        max_order = ORDER_MAP_SPAN * max(excitation)
    if not (math.isfinite(revolutions) and revolutions > 0):
        raise ValueError(f"run_up_order_map: revolutions must be > 0, got {revolutions!r}")
    count = int(math.floor(max_order * revolutions + 1e-9))
    if count < 1:
        raise ValueError(f"run_up_order_map: max_order = {max_order:g} is below the grid's first order "
                         f"1/{revolutions:g}")
    grid = np.arange(1, count + 1) / revolutions
    if samples_per_revolution is None:
        samples_per_revolution = _default_samples(model, grid[-1])
    track = order_track(t, result.channel("rotor")[keep], result.channel("rotor", 2)[keep], tuple(grid),
                        window_revolutions=revolutions, hop_revolutions=revolutions,
                        samples_per_revolution=samples_per_revolution, unit="rad/s^2")
    return RunUpOrderMap(track.speed_rpm, track.time, grid, track.amplitude, float(revolutions), excitation,
                         str(result.meta.get("title") or ""))


# -- events ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunUpEvent:
    """Something that happened at one speed of a run-up.

    Attributes
    ----------
    kind : str
        ``"slot_end"`` (a roller-in-slot group's swing reached its slot end), ``"swing_limit"``
        (another group's swing reached its limit, e.g. a four-bar's usable range),
        ``"past_90_deg"`` (a pendulum swung beyond pi/2), ``"turn_over"`` (a pendulum turned
        over its pivot, |swing| past pi), ``"jump"``
        (an order amplitude or a swing changed abruptly between adjacent windows),
        ``"lift_off"`` (a roller's recovered normal force <= 0), ``"slide"`` (a roller's
        friction use >= 1).
    time : float
        When, s (a window's centre, or the first sample that met the condition).
    speed_rpm : float
        Mean rotor speed there, rpm.
    group : str or None
        Absorber group label (``"roller_slot[0]"``), if the event belongs to one.
    pendulum : str or None
        Pendulum or roller (``"roller_slot[0].0.A"``), if the event belongs to one.
    value : float
        The swing max (rad) for a limit or a swing past 90 deg, the number of turns for a
        turn-over, the amplitude ratio after/before for a jump, the
        smallest normal force (N) for a lift-off, the largest friction use for a slide.
    message : str
        One line saying what happened.
    quantity : str
        What jumped (``"order 1"``, ``"swing roller_slot[0]"``) or which signal met its
        threshold (``"normal_force"``, ``"friction_use"``, ``"swing"``).
    stopped_run : bool
        The simulation stopped at this event (a partial result).
    """

    kind: str
    time: float
    speed_rpm: float
    group: str | None
    pendulum: str | None
    value: float
    message: str
    quantity: str = ""
    stopped_run: bool = False

    def __post_init__(self) -> None:
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"RunUpEvent.kind: expected one of {EVENT_KINDS}, got {self.kind!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON types."""
        return {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in asdict(self).items()}


def _limit_kind(group: str) -> str:
    """The event kind of group ``group`` reaching its limit (its class's ``limit_kind``)."""
    return _group_class(group).limit_kind


def limit_events(time: np.ndarray, speed_rpm: np.ndarray, group_swing_max: Mapping[str, np.ndarray],
                 limits: Mapping[str, float | None]) -> list[RunUpEvent]:
    """The first window in which each group's largest |swing| reaches its limit.

    Parameters
    ----------
    time, speed_rpm : ndarray, shape (windows,)
        Window centre (s) and mean speed (rpm).
    group_swing_max : mapping of str to ndarray
        Largest |swing| per window by group label, in the group's swing unit (rad; m of arc for
        a roller path: ``AbsorberGroup.swing_unit``).
    limits : mapping of str to float or None
        Swing limit by group label, same unit (None or missing: no limit, no event).

    Returns
    -------
    list of RunUpEvent
        Of the kind the group's class declares (``AbsorberGroup.limit_kind``): ``"slot_end"``
        for roller-in-slot groups, ``"swing_limit"`` for the others.
    """
    events = []
    for group, peak in group_swing_max.items():
        limit = limits.get(group)
        if limit is None:
            continue
        hit = np.flatnonzero(np.asarray(peak, float) >= limit)
        if hit.size:
            i = int(hit[0])
            cls = _group_class(group)
            unit = cls.swing_unit
            events.append(RunUpEvent(cls.limit_kind, float(time[i]), float(speed_rpm[i]), group, None, float(peak[i]),
                                     f"{group} reaches its {cls.limit_name} (max |swing| {peak[i]:.4g} {unit} >= "
                                     f"{limit:.4g} {unit}) at {speed_rpm[i]:.0f} rpm, t = {time[i]:.3f} s", "swing"))
    return events


def swing_events(time: np.ndarray, swing: np.ndarray, groups: Mapping[str, Sequence[int]],
                 names: Sequence[str], *, speed_time: np.ndarray, speed_rpm: np.ndarray) -> list[RunUpEvent]:
    """Per absorber group whose swing is an angle: the first sample at which one of its
    pendula swings beyond :data:`QUARTER_TURN_RAD` (``"past_90_deg"``) and the first at which
    one turns over its pivot, |swing| past pi (``"turn_over"``).

    Parameters
    ----------
    time : ndarray, shape (n,)
        Sample times, s.
    swing : ndarray, shape (n, pendula)
        Swing coordinates (``Result.swing``), rad; unwrapped (a pendulum that whirls keeps
        counting).
    groups : mapping of str to sequence of int
        Columns of ``swing`` per group label (``"point_mass[0]"``, :func:`swing_groups`);
        groups whose swing is no angle (``AbsorberGroup.swing_unit`` not ``"rad"``: a roller
        path's arc length, which stops at its own ``max_travel``) are skipped.
    names : sequence of str
        Name of each column (the swing channels, ``"point_mass[0].1"``).
    speed_time, speed_rpm : ndarray
        Mean speed (rpm) against time (s), interpolated at each event.

    Returns
    -------
    list of RunUpEvent
        ``value``: the largest |swing| of the group (rad) for ``"past_90_deg"``; for
        ``"turn_over"`` the most turns of any of its pendula, counted as the attenuation
        analysis does: the odd multiples of pi below its largest |swing|.
    """
    time = np.asarray(time, float)
    swing = np.abs(np.asarray(swing, float))
    events = []
    if not len(time) or swing.ndim != 2:
        return events
    for group, columns in groups.items():
        columns = list(columns)
        if not columns or _group_class(group).swing_unit != "rad":
            continue
        block = swing[:, columns]
        peaks = np.nanmax(block, axis=0)
        worst = int(np.argmax(peaks))
        peak = float(peaks[worst])
        for kind, level in (("past_90_deg", QUARTER_TURN_RAD), ("turn_over", math.pi)):
            beyond = np.flatnonzero((block > level).any(axis=1))
            if not beyond.size:
                continue
            i = int(beyond[0])
            col = columns[int(np.argmax(block[i] > level))]
            who = str(names[col]) if col < len(names) else group
            at = float(time[i])
            rpm = float(np.interp(at, speed_time, speed_rpm))
            if kind == "past_90_deg":
                value = peak
                message = (f"{who} swings beyond 90 deg ({level:.4g} rad) at {rpm:.0f} rpm, t = {at:.3f} s "
                           f"(group's largest |swing| {peak:.4g} rad): past the peak of its restoring torque")
            else:
                value = float(int((peak + math.pi) // (2.0 * math.pi)))
                most = str(names[columns[worst]]) if columns[worst] < len(names) else group
                count = f"{value:.0f} time(s) in the run" if most == who else f"{most}: {value:.0f} time(s) in the run"
                message = (f"{who} turns over its pivot at {rpm:.0f} rpm, t = {at:.3f} s ({count}, |swing| up to "
                           f"{peak:.4g} rad): it whirls instead of absorbing, the order amplitudes from there "
                           "describe no working absorber")
            events.append(RunUpEvent(kind, at, rpm, group, who, value, message, "swing"))
    return events


def jump_events(
    time: np.ndarray,
    speed_rpm: np.ndarray,
    series: Mapping[str, np.ndarray],
    *,
    jump_ratio: float = 1.3,
    speed_step: float = 0.05,
    floor: float = 0.05,
    start: float = -math.inf,
    reference: Mapping[str, float] | None = None,
    groups: Mapping[str, str] | None = None,
) -> list[RunUpEvent]:
    """Abrupt changes between adjacent windows: a value that grows or falls by more than
    ``jump_ratio`` while the mean speed moved by less than ``speed_step`` (relative).

    Why these defaults: a response that varies smoothly with speed as a power law w^p changes
    between windows by (1 + dw/w)^p. The rotor's order amplitude under a fixed torque does not
    vary with speed (p = 0), a tuned pendulum's swing falls as w^-2; over a 5 % speed step
    such laws change by at most 1.05^2 = 1.10. A change by 1.3 within 5 % is as steep as w^5.4:
    the response has left its branch (a jump of the nonlinear pendulum, an absorber
    saturating) or crosses a lightly damped resonance. The shipped run-ups move 3.2 % or
    less between 8-revolution windows (480 x rate / rpm^2: 24 rpm/s at 600 rpm, 30 rpm/s at
    700 rpm); a faster sweep, whose windows are further apart, is not judged. The tracked
    amplitudes' own window-to-window error is below 1 % (leakage of a slowly changing
    amplitude, :mod:`cpva_mbs.analysis.orders`), far under 1.3.

    Small values are not judged by their ratio: near exact tuning an order's residual is a
    small difference of the rotor's and the pendula's torques, and a 1 % shift of the
    pendula's amplitude-dependent order moves it by a good part of itself (the shipped CS
    run-up: x1.5 between 702 and 721 rpm at 1.6-2.5 % of the bare rotor's amplitude, where
    steady runs at 700 rpm beat by +-25 %). Values below ``floor`` x ``reference`` (default
    5 % of the amplitude without absorbers, or of a swing's limit) count as that level: a
    pendulum that jumps off its branch or saturates gives back a good part of the bare
    amplitude, far above it.

    Parameters
    ----------
    time, speed_rpm : ndarray, shape (windows,)
        Window centre (s) and mean speed (rpm).
    series : mapping of str to ndarray
        Per-window values by name (e.g. ``"order 1"``: rad/s^2; ``"swing roller_slot[0]"``:
        rad).
    jump_ratio : float
        Smallest change (factor, either way) that is a jump (> 1).
    speed_step : float
        Largest relative change of mean speed between the two windows, |dw| / w.
    floor : float
        Values below ``floor`` x the series' reference are raised to it before the ratio is
        taken: an amplitude passing near zero (an anti-resonance, an exactly tuned residual)
        is not a jump.
    start : float
        Only windows centred at or after this time, s (the hold's start transient beats).
    reference : mapping of str to float, optional
        The level ``floor`` is relative to, per series (e.g. the order's amplitude without
        absorbers, a swing's limit); default: the series' largest value after ``start``.
    groups : mapping of str to str, optional
        Group label of a series (for the event's ``group``).

    Returns
    -------
    list of RunUpEvent
        One per jump: at the first window of the new level, ``value`` the ratio over the
        consecutive windows that changed in the same direction.
    """
    if not jump_ratio > 1.0:
        raise ValueError(f"jump_events: jump_ratio must be > 1, got {jump_ratio!r}")
    time, speed_rpm = np.asarray(time, float), np.asarray(speed_rpm, float)
    groups = groups or {}
    events = []
    used = time >= start
    for name, values in series.items():
        values = np.abs(np.asarray(values, float))
        if len(values) < 2 or not used.any():
            continue
        top = (reference or {}).get(name)
        top = float(np.nanmax(values[used])) if top is None else float(top)
        if not top > 0:
            continue
        level = np.maximum(values, floor * top)
        ratio = level[1:] / level[:-1]
        moved = np.abs(np.diff(speed_rpm)) / np.maximum(0.5 * np.abs(speed_rpm[1:] + speed_rpm[:-1]), 1e-300)
        flagged = ((ratio > jump_ratio) | (ratio < 1.0 / jump_ratio)) & (moved < speed_step) & used[1:] & used[:-1]
        i = 0
        while i < len(ratio):
            if not flagged[i]:
                i += 1
                continue
            up = ratio[i] > 1.0
            j = i
            # a jump that falls inside a window spreads over two steps: one event
            while j + 1 < len(ratio) and flagged[j + 1] and (ratio[j + 1] > 1.0) == up:
                j += 1
            total = float(level[j + 1] / level[i])
            k = i + 1
            events.append(RunUpEvent(
                "jump", float(time[k]), float(speed_rpm[k]), groups.get(name), None, total,
                f"{name} jumps {'up' if up else 'down'} by x{total if up else 1.0 / total:.3g} between "
                f"{speed_rpm[i]:.0f} and {speed_rpm[j + 1]:.0f} rpm (t = {time[i]:.3f}-{time[j + 1]:.3f} s)", name))
            i = j + 1
    return events


def threshold_events(
    kind: str,
    sample_time: np.ndarray,
    values: Mapping[str, np.ndarray],
    *,
    below: float | None = None,
    above: float | None = None,
    start: float = -math.inf,
    speed_time: np.ndarray,
    speed_rpm: np.ndarray,
    merge_gap: float = 0.0,
) -> list[RunUpEvent]:
    """Stretches in which a sampled diagnostic meets a threshold: ``values <= below`` or
    ``values >= above``, after ``start``.

    Parameters
    ----------
    kind : str
        Event kind (``"lift_off"`` for a normal force <= 0, ``"slide"`` for a friction use >= 1).
    sample_time : ndarray, shape (n,)
        Sample times of the diagnostics, s.
    values : mapping of str to ndarray
        Diagnostic per roller (key: the roller, ``"roller_slot[0].0.A"``).
    below, above : float, optional
        The threshold (exactly one).
    start : float
        Only samples after this time, s (the excitation ramp).
    speed_time, speed_rpm : ndarray
        Mean speed (rpm) against time (s), interpolated at each event.
    merge_gap : float
        Consecutive samples that meet the threshold are one event, and so are stretches less
        than this apart (s; e.g. one window: a roller that lifts off once per revolution over
        a speed range is one event).

    Returns
    -------
    list of RunUpEvent
        Per roller and stretch: at its first sample, ``value`` the extreme over the stretch.
    """
    if (below is None) == (above is None):
        raise ValueError("threshold_events: give exactly one of below= and above=")
    sample_time = np.asarray(sample_time, float)
    signal = "normal_force" if kind == "lift_off" else "friction_use" if kind == "slide" else kind
    events = []
    for name, raw in values.items():
        raw = np.asarray(raw, float)
        met = (raw <= below) if below is not None else (raw >= above)
        hits = np.flatnonzero(met & (sample_time > start))
        if not hits.size:
            continue
        # consecutive samples are one stretch; so are stretches less than merge_gap apart
        breaks = np.flatnonzero((np.diff(hits) > 1) & (np.diff(sample_time[hits]) > merge_gap))
        for first, last in zip(np.r_[0, breaks + 1], np.r_[breaks, hits.size - 1]):
            idx = hits[first:last + 1]
            t0, t1 = float(sample_time[idx[0]]), float(sample_time[idx[-1]])
            s0, s1 = (float(np.interp(x, speed_time, speed_rpm)) for x in (t0, t1))
            extreme = float(raw[idx].min() if below is not None else raw[idx].max())
            what = (f"lifts off (normal force {extreme:.4g} N <= {below:g})" if kind == "lift_off" else
                    f"would slide (friction use {extreme:.4g} >= {above:g})" if kind == "slide" else
                    f"{signal} {extreme:.4g}")
            span = f"at {s0:.0f} rpm, t = {t0:.3f} s" if t1 == t0 else \
                f"from {s0:.0f} to {s1:.0f} rpm (t = {t0:.3f}-{t1:.3f} s)"
            group = m.group("group") if (m := _GROUP.match(name)) else None
            events.append(RunUpEvent(kind, t0, s0, group, name, extreme, f"{name} {what} {span}", signal))
    return events


def stop_event(violation: Mapping[str, Any] | None, time: float, speed_rpm: float,
               limits: Mapping[str, float | None] | None = None) -> RunUpEvent | None:
    """The event at which a simulation stopped, from its violation record
    (``Result.meta["violation"]``: ``condition``, ``pendulum``, ``roller``, ``message``), or
    None when the run did not stop at one (a solver failure, a complete run).

    Parameters
    ----------
    violation : mapping or None
    time : float
        When the run stopped, s.
    speed_rpm : float
        Mean speed there, rpm.
    limits : mapping, optional
        Swing limit by group (the value of a limit event).
    """
    if not violation:
        return None
    kind = _STOP_KINDS.get(str(violation.get("condition")))
    if kind is None:
        return None
    pendulum = violation.get("pendulum")
    group = m.group("group") if pendulum and (m := _GROUP.match(str(pendulum))) else None
    if kind in ("slot_end", "swing_limit") and group is not None:
        kind = _limit_kind(group)  # by the group, as for limit_events
    roller = violation.get("roller")
    who = f"{pendulum}.{roller}" if pendulum and roller and kind in ("lift_off", "slide") else pendulum
    value = float((limits or {}).get(group) or math.nan) if kind in ("slot_end", "swing_limit") else math.nan
    message = f"the run stopped at {speed_rpm:.0f} rpm: {violation.get('message', kind)}"
    return RunUpEvent(kind, float(time), float(speed_rpm), group, who, value, message,
                      {"slot_end": "swing", "swing_limit": "swing"}.get(kind, str(violation.get("condition"))),
                      stopped_run=True)


def mean_speed_at(time: np.ndarray, angle: np.ndarray, at: np.ndarray | float) -> np.ndarray:
    """Mean speed (rpm) over the revolution centred at each time ``at`` (s), from the angle
    ``angle`` (rad, made non-decreasing) sampled at ``time``; near the record's ends the
    whole revolution nearest inside it (at its end: the last revolution, centred half a
    revolution earlier); the whole record when it is shorter than a revolution."""
    time, angle = np.asarray(time, float), np.maximum.accumulate(np.asarray(angle, float))
    keep = np.concatenate(([True], np.diff(angle) > 0))  # strictly increasing support
    angle, time = angle[keep], time[keep]
    centre = np.interp(at, time, angle)
    lo = np.clip(centre - math.pi, angle[0], max(angle[-1] - 2.0 * math.pi, angle[0]))
    hi = np.minimum(lo + 2.0 * math.pi, angle[-1])
    span = np.interp(hi, angle, time) - np.interp(lo, angle, time)
    return (hi - lo) / np.maximum(span, 1e-300) * RAD_S_TO_RPM


def run_up_events(
    orders: RunUpOrders,
    result: Any,
    *,
    jump_ratio: float = 1.3,
    speed_step: float = 0.05,
    floor: float = 0.05,
    stopped_at: float | None = None,
    jump_start: float | None = None,
    contact_start: float | None = None,
) -> list[RunUpEvent]:
    """What happened during a run-up: limits reached, jumps, roller lift-off and sliding.

    * ``"slot_end"`` / ``"swing_limit"``: the first window in which a group's largest |swing|
      reaches its limit (:func:`limit_events`), and the limit at which the run stopped;
    * ``"past_90_deg"`` / ``"turn_over"``: the first sample at which a pendulum of a group
      swings beyond 90 deg, or turns over its pivot (|swing| past pi), over the whole run, for
      every morphology whose swing is an angle (:func:`swing_events`);
    * ``"jump"``: an order amplitude (with absorbers) or a group's swing changing by more than
      ``jump_ratio`` between adjacent windows while the speed moved by less than
      ``speed_step`` (:func:`jump_events`, which explains the defaults);
    * ``"lift_off"``: a roller's recovered normal force <= 0 after the excitation ramp;
    * ``"slide"``: a roller's friction use |F_t| / (mu_s F_n) >= 1 (rolling contact model)
      (:func:`threshold_events`, one event per stretch closer than one window).

    Parameters
    ----------
    orders : RunUpOrders
        :func:`run_up_orders` of ``result``.
    result : Result
        The run (complete, or the partial result of a run that stopped).
    jump_ratio, speed_step, floor : float
        As for :func:`jump_events`; ``floor`` is relative to the order's largest amplitude
        without absorbers (``orders.baseline``; without one, to its largest with them) and to
        a group's swing limit (without one, to its largest swing).
    stopped_at : float or None
        Time the run stopped, s (a :class:`~cpva_mbs.errors.SimulationError`'s ``.time``);
        default: the end of a failed result. With the result's violation record
        (``meta["violation"]``) the stop is an event of its own (a roller past its slot end,
        a four-bar at its range, a roller lifting off or sliding) unless a window already
        showed the same kind for the same group.
    jump_start : float or None
        Look for jumps from this time, s (default: the end of the run-up's hold, else of the
        excitation ramp: in a constant-speed hold the pendula's start transient beats with
        the forced swing).
    contact_start : float or None
        Look for lift-off and sliding after this time, s (default: the end of the excitation
        ramp).

    Returns
    -------
    list of RunUpEvent
        Sorted by time.
    """
    model = result.meta.get("model") or {}
    ramp = float(model.get("excitation", {}).get("ramp_time", 0.0))
    hold = float((model.get("run_up") or {}).get("hold", 0.0))
    jump_start = max(ramp, hold) if jump_start is None else jump_start
    contact_start = ramp if contact_start is None else contact_start
    events = limit_events(orders.time, orders.speed_rpm, orders.group_swing_max, orders.swing_limits)
    series = {f"order {o:g}": orders.amplitude[:, k] for k, o in enumerate(orders.orders)}
    series.update({f"swing {g}": v for g, v in orders.group_swing_max.items()})
    reference = {f"swing {g}": limit for g, limit in orders.swing_limits.items() if limit is not None}
    if orders.baseline is not None:
        reference.update({f"order {o:g}": float(np.nanmax(orders.baseline.order(o))) for o in orders.orders})
    events += jump_events(orders.time, orders.speed_rpm, series, jump_ratio=jump_ratio, speed_step=speed_step,
                          floor=floor, start=jump_start, reference=reference,
                          groups={f"swing {g}": g for g in orders.group_swing_max})
    time = np.asarray(result.time, float)
    # the mean speed over one revolution about each sample: the speed of an event at any time
    speed_time, speed = (time, mean_speed_at(time, result.channel("rotor"), time)) if len(time) > 1 else \
        (orders.time, orders.speed_rpm)
    window = float(orders.revolutions * 60.0 / max(np.min(orders.speed_rpm), 1e-9)) if len(orders.speed_rpm) else 0.0
    swing = np.asarray(getattr(result, "swing", np.zeros((len(time), 0))), float)
    if swing.ndim == 2 and swing.shape[1] and len(time) == len(swing):
        names = list((getattr(result, "roles", None) or {}).get("swing", []))
        events += swing_events(time, swing, swing_groups(result) or {"pendula": range(swing.shape[1])}, names,
                               speed_time=speed_time, speed_rpm=speed)
    extra = getattr(result, "extra", None) or {}
    diag_time = np.asarray(result.diagnostics_time, float) if extra else np.zeros(0)
    for kind, signal, threshold in (("lift_off", "normal_force", {"below": 0.0}), ("slide", "friction_use",
                                                                                 {"above": 1.0})):
        values = {k[: -len(signal) - 1]: v for k, v in extra.items() if k.endswith("." + signal)}
        if values:
            events += threshold_events(kind, diag_time, values, start=contact_start, speed_time=speed_time,
                                       speed_rpm=speed, merge_gap=window, **threshold)
    violation = result.meta.get("violation")
    if stopped_at is None and violation:
        stopped_at = float(violation.get("time", time[-1] if len(time) else math.nan))
    if stopped_at is not None and violation:
        stop = stop_event(violation, stopped_at, float(np.interp(stopped_at, speed_time, speed)), orders.swing_limits)
        # a limit a window already showed is not reported twice; a lift-off or slide that
        # stopped a rolling run is cut from its diagnostics, so it is reported only here
        if stop is not None and not (stop.kind in ("slot_end", "swing_limit")
                                     and any(e.kind == stop.kind and e.group == stop.group for e in events)):
            events.append(stop)
    return sorted(events, key=lambda e: e.time)
