"""What happened during a run-up: where the sweep meets a limit (slot end, swing limit), a
pendulum swings beyond 90 deg or turns over its pivot, an order amplitude or a swing jumps,
and a roller lifts off or slides.

The detection works on plain arrays (:func:`limit_events`, :func:`swing_events`,
:func:`jump_events`, :func:`threshold_events`, :func:`stop_event`), given the absorber groups by
label (``absorbers``: :func:`cpva_mbs.model.labels.groups` of the result's model) where it names
a group or asks it what it is; :func:`run_up_events` only reads them from a run-up's order
tracking (:func:`cpva_mbs.analysis.run_up.run_up_orders`) and its result.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import partial
from typing import TYPE_CHECKING, Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from cpva_mbs.analysis.run_up_tracking import absorber_groups, group_of, mean_speed_at, swing_groups
from cpva_mbs.components.morphologies.base import AbsorberGroup

if TYPE_CHECKING:
    from cpva_mbs.analysis.run_up import RunUpOrders
    from cpva_mbs.model.labels import Group

__all__ = ["EVENT_KINDS", "QUARTER_TURN_RAD", "RunUpEvent", "jump_events", "limit_events", "run_up_events",
           "stop_event", "swing_events", "threshold_events"]

EVENT_KINDS = ("slot_end", "swing_limit", "past_90_deg", "turn_over", "jump", "lift_off", "slide")
"""What :func:`run_up_events` reports."""

QUARTER_TURN_RAD = math.pi / 2
"""|swing| (rad) beyond which a pendulum is past the peak of its centrifugal restoring torque
(the attenuation analysis's warning level, :data:`cpva_mbs.analysis.attenuation.SWING_LIMIT_RAD`):
a ``"past_90_deg"`` event. Past pi it has turned over its pivot: a ``"turn_over"`` event."""

_LIMIT_KINDS = ("slot_end", "swing_limit")
# the simulation's violation conditions (Result.meta["violation"]["condition"]) -> event kind
_STOP_KINDS = {"slot_travel": "slot_end", "swing_limit": "swing_limit", "normal_force": "lift_off",
               "friction_use": "slide"}
# (event kind, roller diagnostic, its threshold) of the contact events
_CONTACT_THRESHOLDS = (("lift_off", "normal_force", {"below": 0.0}), ("slide", "friction_use", {"above": 1.0}))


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


def _group_class(group: str | None, absorbers: Mapping[str, Group] | None) -> type[AbsorberGroup]:
    """The class of the group labelled ``group`` among ``absorbers`` (``"roller_slot[0]"``); the
    base :class:`AbsorberGroup`, whose declared defaults then apply, for any other label."""
    found = (absorbers or {}).get(group) if group is not None else None
    return type(found.absorber) if found is not None else AbsorberGroup


# -- limits ------------------------------------------------------------------------------------
def limit_events(time: np.ndarray, speed_rpm: np.ndarray, group_swing_max: Mapping[str, np.ndarray],
                 limits: Mapping[str, float | None], absorbers: Mapping[str, Group] | None = None) -> list[RunUpEvent]:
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
    absorbers : mapping of str to Group, optional
        The absorber groups by label (:func:`cpva_mbs.model.labels.groups` of the result's
        model, ``RunUpOrders.groups``); a group not among them has the base
        :class:`AbsorberGroup`'s declared defaults.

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
            events.append(_limit_event(group, int(hit[0]), peak, limit, time, speed_rpm, absorbers))
    return events


def _limit_event(group: str, i: int, peak: np.ndarray, limit: float, time: np.ndarray,
                 speed_rpm: np.ndarray, absorbers: Mapping[str, Group] | None) -> RunUpEvent:
    """Group ``group`` at its limit ``limit`` in window ``i`` (``peak``: its largest |swing|)."""
    cls = _group_class(group, absorbers)
    unit = cls.swing_unit
    return RunUpEvent(cls.limit_kind, float(time[i]), float(speed_rpm[i]), group, None, float(peak[i]),
                      f"{group} reaches its {cls.limit_name} (max |swing| {peak[i]:.4g} {unit} >= "
                      f"{limit:.4g} {unit}) at {speed_rpm[i]:.0f} rpm, t = {time[i]:.3f} s", "swing")


# -- a swing past 90 deg, a turn over the pivot ------------------------------------------------
@dataclass(frozen=True)
class _GroupSwing:
    """One group's |swing| (rad) over time: its columns of the swing and their names."""

    group: str
    columns: list[int]
    block: np.ndarray
    names: Sequence[str]

    def name(self, column: int) -> str:
        """The swing channel's name of ``column``, else the group's label."""
        return str(self.names[column]) if column < len(self.names) else self.group

    def first_beyond(self, level: float) -> tuple[int, str] | None:
        """(sample, pendulum) at which a pendulum of the group first swings beyond ``level``."""
        beyond = np.flatnonzero((self.block > level).any(axis=1))
        if not beyond.size:
            return None
        i = int(beyond[0])
        return i, self.name(self.columns[int(np.argmax(self.block[i] > level))])

    def peak(self) -> tuple[float, str]:
        """The group's largest |swing| (rad) and the pendulum that swings it."""
        peaks = np.nanmax(self.block, axis=0)
        worst = int(np.argmax(peaks))
        return float(peaks[worst]), self.name(self.columns[worst])


def _past_90_deg(swing: _GroupSwing, who: str, at: float, rpm: float) -> tuple[float, str]:
    """The value (the group's largest |swing|, rad) and message of a swing beyond 90 deg."""
    peak, _ = swing.peak()
    return peak, (f"{who} swings beyond 90 deg ({QUARTER_TURN_RAD:.4g} rad) at {rpm:.0f} rpm, t = {at:.3f} s "
                  f"(group's largest |swing| {peak:.4g} rad): past the peak of its restoring torque")


def _turn_over(swing: _GroupSwing, who: str, at: float, rpm: float) -> tuple[float, str]:
    """The value (the most turns of a pendulum of the group: the odd multiples of pi below its
    largest |swing|) and message of a turn over the pivot."""
    peak, most = swing.peak()
    value = float(int((peak + math.pi) // (2.0 * math.pi)))
    count = f"{value:.0f} time(s) in the run" if most == who else f"{most}: {value:.0f} time(s) in the run"
    return value, (f"{who} turns over its pivot at {rpm:.0f} rpm, t = {at:.3f} s ({count}, |swing| up to "
                   f"{peak:.4g} rad): it whirls instead of absorbing, the order amplitudes from there "
                   "describe no working absorber")


_Describe = Callable[[_GroupSwing, str, float, float], tuple[float, str]]
_CROSSINGS: tuple[tuple[str, float, _Describe], ...] = (("past_90_deg", QUARTER_TURN_RAD, _past_90_deg),
                                                       ("turn_over", math.pi, _turn_over))
"""(event kind, |swing| level in rad, its value and message) of the swing events."""


def swing_events(time: np.ndarray, swing: np.ndarray, groups: Mapping[str, Sequence[int]],
                 names: Sequence[str], *, speed_time: np.ndarray, speed_rpm: np.ndarray,
                 absorbers: Mapping[str, Group] | None = None) -> list[RunUpEvent]:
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
    absorbers : mapping of str to Group, optional
        The absorber groups by label (:func:`cpva_mbs.model.labels.groups` of the result's
        model, ``RunUpOrders.groups``); a group not among them has the base
        :class:`AbsorberGroup`'s declared defaults.

    Returns
    -------
    list of RunUpEvent
        ``value``: the largest |swing| of the group (rad) for ``"past_90_deg"``; for
        ``"turn_over"`` the most turns of any of its pendula, counted as the attenuation
        analysis does: the odd multiples of pi below its largest |swing|.
    """
    time = np.asarray(time, float)
    swing = np.abs(np.asarray(swing, float))
    if not len(time) or swing.ndim != 2:
        return []
    events = []
    for group, columns in groups.items():
        columns = list(columns)
        if columns and _group_class(group, absorbers).swing_unit == "rad":
            group_swing = _GroupSwing(group, columns, swing[:, columns], names)
            events += [e for c in _CROSSINGS if (e := _crossing_event(group_swing, *c, time, speed_time, speed_rpm))]
    return events


def _crossing_event(swing: _GroupSwing, kind: str, level: float, describe: _Describe, time: np.ndarray,
                    speed_time: np.ndarray, speed_rpm: np.ndarray) -> RunUpEvent | None:
    """The first sample at which a pendulum of the group swings beyond ``level`` (rad), as an
    event of ``kind`` whose value and message ``describe`` gives; None if none does."""
    first = swing.first_beyond(level)
    if first is None:
        return None
    i, who = first
    at = float(time[i])
    rpm = float(np.interp(at, speed_time, speed_rpm))
    value, message = describe(swing, who, at, rpm)
    return RunUpEvent(kind, at, rpm, swing.group, who, value, message, "swing")


# -- jumps -------------------------------------------------------------------------------------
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
    groups, reference = groups or {}, reference or {}
    used = time >= start
    events = []
    for name, values in series.items():
        level = _floored(np.abs(np.asarray(values, float)), used, reference.get(name), floor)
        if level is None:
            continue
        ratio, flagged = _steps(level, speed_rpm, used, jump_ratio, speed_step)
        events += [_jump_event(name, groups.get(name), level, ratio, i, j, time, speed_rpm)
                   for i, j in _runs(ratio, flagged)]
    return events


def _floored(values: np.ndarray, used: np.ndarray, top: float | None, floor: float) -> np.ndarray | None:
    """``values`` raised to ``floor`` x ``top`` (default: their largest where ``used``); None
    for fewer than two values, none used, or no positive ``top``."""
    if len(values) < 2 or not used.any():
        return None
    top = float(np.nanmax(values[used])) if top is None else float(top)
    if not top > 0:
        return None
    return np.maximum(values, floor * top)


def _steps(level: np.ndarray, speed_rpm: np.ndarray, used: np.ndarray, jump_ratio: float,
           speed_step: float) -> tuple[np.ndarray, np.ndarray]:
    """The ratio of ``level`` over each pair of adjacent windows, and whether the pair is a
    jump: a ratio beyond ``jump_ratio`` either way while the mean speed moved by less than
    ``speed_step`` (relative), both windows used."""
    ratio = level[1:] / level[:-1]
    moved = np.abs(np.diff(speed_rpm)) / np.maximum(0.5 * np.abs(speed_rpm[1:] + speed_rpm[:-1]), 1e-300)
    flagged = ((ratio > jump_ratio) | (ratio < 1.0 / jump_ratio)) & (moved < speed_step) & used[1:] & used[:-1]
    return ratio, flagged


def _runs(ratio: np.ndarray, flagged: np.ndarray) -> Iterator[tuple[int, int]]:
    """(first, last) step of each run of consecutive flagged steps that change in the same
    direction: a jump that falls inside a window spreads over two steps, one event."""
    i = 0
    while i < len(ratio):
        if not flagged[i]:
            i += 1
            continue
        up = ratio[i] > 1.0
        j = i
        while j + 1 < len(ratio) and flagged[j + 1] and (ratio[j + 1] > 1.0) == up:
            j += 1
        yield i, j
        i = j + 1


def _jump_event(name: str, group: str | None, level: np.ndarray, ratio: np.ndarray, i: int, j: int,
                time: np.ndarray, speed_rpm: np.ndarray) -> RunUpEvent:
    """The jump of series ``name`` over steps ``i`` to ``j``, at the first window of the new level."""
    up = ratio[i] > 1.0
    total = float(level[j + 1] / level[i])
    k = i + 1
    return RunUpEvent(
        "jump", float(time[k]), float(speed_rpm[k]), group, None, total,
        f"{name} jumps {'up' if up else 'down'} by x{total if up else 1.0 / total:.3g} between "
        f"{speed_rpm[i]:.0f} and {speed_rpm[j + 1]:.0f} rpm (t = {time[i]:.3f}-{time[j + 1]:.3f} s)", name)


# -- lift-off, sliding -------------------------------------------------------------------------
@dataclass(frozen=True)
class _Threshold:
    """A diagnostic's threshold: met at ``values <= below`` or at ``values >= above``."""

    kind: str
    below: float | None
    above: float | None

    @property
    def signal(self) -> str:
        """The diagnostic's name (``"normal_force"`` for a lift-off, ``"friction_use"`` for a slide)."""
        return {"lift_off": "normal_force", "slide": "friction_use"}.get(self.kind, self.kind)

    def met(self, values: np.ndarray) -> np.ndarray:
        """Whether each of ``values`` meets the threshold."""
        return (values <= self.below) if self.below is not None else (values >= self.above)

    def extreme(self, values: np.ndarray) -> float:
        """The value furthest past the threshold."""
        return float(values.min() if self.below is not None else values.max())

    def describe(self, extreme: float) -> str:
        """What a roller does whose diagnostic reaches ``extreme``."""
        if self.kind == "lift_off":
            return f"lifts off (normal force {extreme:.4g} N <= {self.below:g})"
        if self.kind == "slide":
            return f"would slide (friction use {extreme:.4g} >= {self.above:g})"
        return f"{self.signal} {extreme:.4g}"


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
    absorbers: Mapping[str, Group] | None = None,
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
    absorbers : mapping of str to Group, optional
        The absorber groups by label (:func:`cpva_mbs.model.labels.groups` of the result's
        model): an event's ``group`` is the one whose label its roller's name starts with
        (None when none does).

    Returns
    -------
    list of RunUpEvent
        Per roller and stretch: at its first sample, ``value`` the extreme over the stretch.
    """
    if (below is None) == (above is None):
        raise ValueError("threshold_events: give exactly one of below= and above=")
    sample_time = np.asarray(sample_time, float)
    threshold = _Threshold(kind, below, above)
    speed_at = partial(np.interp, xp=speed_time, fp=speed_rpm)
    events = []
    for name, raw in values.items():
        raw = np.asarray(raw, float)
        hits = np.flatnonzero(threshold.met(raw) & (sample_time > start))
        group = group_of(name, absorbers or {})
        events += [_stretch_event(threshold, name, group, raw, idx, sample_time, speed_at)
                   for idx in _stretches(hits, sample_time, merge_gap)]
    return events


def _stretches(hits: np.ndarray, sample_time: np.ndarray, merge_gap: float) -> list[np.ndarray]:
    """The sample indices ``hits`` in stretches: consecutive samples are one stretch, and so
    are stretches less than ``merge_gap`` (s) apart."""
    if not hits.size:
        return []
    breaks = np.flatnonzero((np.diff(hits) > 1) & (np.diff(sample_time[hits]) > merge_gap))
    return [hits[first:last + 1] for first, last in zip(np.r_[0, breaks + 1], np.r_[breaks, hits.size - 1])]


def _stretch_event(threshold: _Threshold, name: str, group: str | None, raw: np.ndarray, idx: np.ndarray,
                   sample_time: np.ndarray, speed_at: Callable[[float], float]) -> RunUpEvent:
    """The event of roller ``name`` (of group ``group``) over the samples ``idx`` that meet
    ``threshold`` (``speed_at``: mean speed in rpm at a time in s)."""
    t0, t1 = float(sample_time[idx[0]]), float(sample_time[idx[-1]])
    s0, s1 = (float(speed_at(x)) for x in (t0, t1))
    extreme = threshold.extreme(raw[idx])
    span = f"at {s0:.0f} rpm, t = {t0:.3f} s" if t1 == t0 else \
        f"from {s0:.0f} to {s1:.0f} rpm (t = {t0:.3f}-{t1:.3f} s)"
    return RunUpEvent(threshold.kind, t0, s0, group, name, extreme,
                      f"{name} {threshold.describe(extreme)} {span}", threshold.signal)


# -- the stop of a run -------------------------------------------------------------------------
def stop_event(violation: Mapping[str, Any] | None, time: float, speed_rpm: float,
               limits: Mapping[str, float | None] | None = None,
               absorbers: Mapping[str, Group] | None = None) -> RunUpEvent | None:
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
    absorbers : mapping of str to Group, optional
        The absorber groups by label (:func:`cpva_mbs.model.labels.groups` of the result's
        model): the event's group is the one whose label its pendulum's name starts with, a
        limit's kind the one its class declares (``AbsorberGroup.limit_kind``).
    """
    if not violation:
        return None
    condition = str(violation.get("condition"))
    pendulum = violation.get("pendulum")
    group = group_of(str(pendulum), absorbers or {}) if pendulum else None
    kind = _stop_kind(condition, group, absorbers)
    if kind is None:
        return None
    who = _stopped_who(kind, pendulum, violation.get("roller"))
    at_limit = kind in _LIMIT_KINDS
    value = float((limits or {}).get(group) or math.nan) if at_limit else math.nan
    message = f"the run stopped at {speed_rpm:.0f} rpm: {violation.get('message', kind)}"
    return RunUpEvent(kind, float(time), float(speed_rpm), group, who, value, message,
                      "swing" if at_limit else condition, stopped_run=True)


def _stopped_who(kind: str, pendulum: Any, roller: Any) -> Any:
    """The pendulum of a stop event; its roller (``"roller_slot[0].0.A"``) for a lift-off or slide."""
    if pendulum and roller and kind in ("lift_off", "slide"):
        return f"{pendulum}.{roller}"
    return pendulum


def _stop_kind(condition: str, group: str | None, absorbers: Mapping[str, Group] | None) -> str | None:
    """The event kind of a violation's ``condition``; a limit's by the group's class, as for
    :func:`limit_events`."""
    kind = _STOP_KINDS.get(condition)
    if kind in _LIMIT_KINDS and group is not None:
        return _group_class(group, absorbers).limit_kind
    return kind


# -- a run-up's events -------------------------------------------------------------------------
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
        :func:`cpva_mbs.analysis.run_up.run_up_orders` of ``result``.
    result : Result
        The run (complete, or the partial result of a run that stopped).
    jump_ratio, speed_step, floor : float
        As for :func:`jump_events`; ``floor`` is relative to the order's largest amplitude
        without absorbers (``orders.baseline``; without one, to its largest with them) and to
        a group's swing limit (without one, to its largest swing).
    stopped_at : float or None
        Time the run stopped, s (a :class:`~cpva_mbs.core.errors.SimulationError`'s ``.time``);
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
    model = getattr(result, "model", None)
    ramp = float(model.excitation.ramp_time) if model is not None else 0.0
    hold = float(model.run_up.hold) if model is not None and model.run_up is not None else 0.0
    jump_start = max(ramp, hold) if jump_start is None else jump_start
    contact_start = ramp if contact_start is None else contact_start
    absorbers = absorber_groups(result)
    events = limit_events(orders.time, orders.speed_rpm, orders.group_swing_max, orders.swing_limits, absorbers)
    events += _tracked_jumps(orders, jump_ratio=jump_ratio, speed_step=speed_step, floor=floor, start=jump_start)
    speed_time, speed = _speed_along(result, orders)
    events += _swing_crossings(result, speed_time, speed, absorbers)
    events += _contact_events(result, contact_start, speed_time, speed, _window_seconds(orders), absorbers)
    stop = _run_stop(result, orders, stopped_at, speed_time, speed, absorbers)
    if stop is not None and not _already_shown(stop, events):
        events.append(stop)
    return sorted(events, key=lambda e: e.time)


def _tracked_jumps(orders: RunUpOrders, **settings: Any) -> list[RunUpEvent]:
    """:func:`jump_events` of each tracked order (floor relative to its largest amplitude
    without absorbers) and of each group's largest swing (relative to its limit)."""
    series = {f"order {o:g}": orders.amplitude[:, k] for k, o in enumerate(orders.orders)}
    series.update({f"swing {g}": v for g, v in orders.group_swing_max.items()})
    reference = {f"swing {g}": limit for g, limit in orders.swing_limits.items() if limit is not None}
    if orders.baseline is not None:
        reference.update({f"order {o:g}": float(np.nanmax(orders.baseline.order(o))) for o in orders.orders})
    return jump_events(orders.time, orders.speed_rpm, series, reference=reference,
                       groups={f"swing {g}": g for g in orders.group_swing_max}, **settings)


def _speed_along(result: Any, orders: RunUpOrders) -> tuple[np.ndarray, np.ndarray]:
    """(time in s, mean speed in rpm): the mean speed over one revolution about each sample,
    the speed of an event at any time; the windows' for a result of one sample."""
    time = np.asarray(result.time, float)
    if len(time) > 1:
        return time, mean_speed_at(time, result.channel("rotor"), time)
    return orders.time, orders.speed_rpm


def _window_seconds(orders: RunUpOrders) -> float:
    """The longest window, s (its revolutions at the lowest mean speed); 0 without windows."""
    if not len(orders.speed_rpm):
        return 0.0
    return float(orders.revolutions * 60.0 / max(np.min(orders.speed_rpm), 1e-9))


def _swing_crossings(result: Any, speed_time: np.ndarray, speed: np.ndarray,
                     absorbers: Mapping[str, Group]) -> list[RunUpEvent]:
    """:func:`swing_events` of the result's swing (all pendula one group when the result names none)."""
    time = np.asarray(result.time, float)
    swing = np.asarray(getattr(result, "swing", np.zeros((len(time), 0))), float)
    if not (swing.ndim == 2 and swing.shape[1] and len(time) == len(swing)):
        return []
    names = list((getattr(result, "roles", None) or {}).get("swing", []))
    groups = swing_groups(result) or {"pendula": range(swing.shape[1])}
    return swing_events(time, swing, groups, names, speed_time=speed_time, speed_rpm=speed, absorbers=absorbers)


def _contact_events(result: Any, start: float, speed_time: np.ndarray, speed: np.ndarray,
                    merge_gap: float, absorbers: Mapping[str, Group]) -> list[RunUpEvent]:
    """:func:`threshold_events` of the rollers' recovered normal forces (lift-off) and friction
    use (slide) after ``start`` (s), stretches less than ``merge_gap`` (s) apart merged."""
    extra = getattr(result, "extra", None) or {}
    if not extra:
        return []
    diag_time = np.asarray(result.diagnostics_time, float)
    events = []
    for kind, signal, threshold in _CONTACT_THRESHOLDS:
        values = {k[: -len(signal) - 1]: v for k, v in extra.items() if k.endswith("." + signal)}
        if values:
            events += threshold_events(kind, diag_time, values, start=start, speed_time=speed_time,
                                       speed_rpm=speed, merge_gap=merge_gap, absorbers=absorbers, **threshold)
    return events


def _run_stop(result: Any, orders: RunUpOrders, stopped_at: float | None, speed_time: np.ndarray,
              speed: np.ndarray, absorbers: Mapping[str, Group]) -> RunUpEvent | None:
    """:func:`stop_event` of the result's violation record at ``stopped_at`` (s; default the
    record's time, else the result's end); None without a record."""
    violation = result.meta.get("violation")
    if not violation:
        return None
    if stopped_at is None:
        time = np.asarray(result.time, float)
        stopped_at = float(violation.get("time", time[-1] if len(time) else math.nan))
    return stop_event(violation, stopped_at, float(np.interp(stopped_at, speed_time, speed)), orders.swing_limits,
                      absorbers)


def _already_shown(stop: RunUpEvent, events: list[RunUpEvent]) -> bool:
    """A limit a window already showed is not reported twice; a lift-off or slide that stopped
    a rolling run is cut from its diagnostics, so it is reported only at the stop."""
    return stop.kind in _LIMIT_KINDS and any(e.kind == stop.kind and e.group == stop.group for e in events)
