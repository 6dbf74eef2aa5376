"""Contact events of roller pendula and end stops: impacts, their speeds and impulses,
sliding and lift-off.

Reads the per-contact diagnostics a penalty-contact run stores in ``Result.extra``, one value
per sample of ``Result.diagnostics_time``. For a roller ``R`` (e.g. ``"roller_slot[0].0.A"``):

==============================  =====  ==========================================================
``R.normal_force``              N      outer-edge normal force (>= 0)
``R.penetration``               m      outer edge (<= 0: the roller has lifted off its edge)
``R.penetration_rate``          m/s
``R.cap_force``                 N      end-cap normal force (0 outside a cap)
``R.cap_penetration``           m      > 0: in contact with an end cap
``R.cap_penetration_rate``      m/s
``R.slip_velocity``             m/s
``R.contact_state``             --     0 rolling, 1 sliding, 2 lifted, 3 impact (end-cap contact)
==============================  =====  ==========================================================

A roller is any prefix ``R`` of a key ``R.<signal>`` above; any signal may be missing. A
pendulum's end stops (``"<pendulum>.stop"``, :mod:`cpva_mbs.contact.stops`) store the cap
signals and ``contact_state`` only, and are read as a roller's end cap: their strikes are cap
impacts. A contact without an outer edge's signals (``penetration``, ``penetration_rate``,
``normal_force``, ``slip_velocity``), as an end stop, has no sliding or lifted state: its
sliding and lifted times are NaN (``n/a``, JSON ``null``).

Definitions
-----------
Contact
    Outer edge: ``penetration > 0`` (without a penetration: ``normal_force > 0``). End cap:
    ``cap_penetration > 0`` (without it: ``cap_force > 0``; without both cap signals: never).
    A contact interval is a run of consecutive samples in contact.
Impact
    A contact interval that follows a separation: every end-cap contact interval
    (``kind = "cap"``), and every outer-edge contact interval that starts after a lift-off
    (penetration <= 0, then > 0: ``kind = "landing"``). A contact already present at the first
    sample of the record follows no separation and is no impact (for either kind).
Onset, end
    ``start_s``: the first sample in contact. ``end_s``: the first sample out of contact
    again (the separation), or the window's end when the contact lasts beyond it
    (``clipped``). So an impact lasts from its first contact sample to its separation sample,
    like the state intervals below.
Impact velocity
    The normal approach speed at onset, positive toward the contact: the penetration rate
    (``penetration_rate``, ``cap_penetration_rate``) at the last sample *before* the contact
    begins (free approach: inside the contact the rate changes). Without a stored rate it is
    estimated by :func:`numpy.gradient` of the penetration (a cap penetration of exactly
    :data:`CAP_OUT_OF_REACH`, the morphologies' "no cap in reach" value, is no gap and gives
    no estimate: NaN). NaN when neither is stored.
Impulse
    ``int F dt`` over the interval (``cap_force`` for a cap, ``normal_force`` for a landing),
    trapezoidal rule on the samples from the last one before the onset to the separation
    sample (the force is 0 at both, so the ramps in and out are integrated too), limited to
    samples at or before the window's end. A landing's interval is the whole contact until
    the next lift-off, so its impulse includes the load the edge carries meanwhile.
Peak force
    Per impact: the largest force sample of its interval (inside the window). Per roller: the
    largest of ``normal_force`` and ``cap_force`` over the window's samples.
States
    Every sample's state holds until the next sample (zero-order hold), so a run of samples
    in one state is the interval from its first sample to the first sample of the next
    state. Sliding time (state 1) and lifted time (state 2) are the total **lengths of these
    intervals**, clipped to the window (for a uniform step: sample count x step, the window's
    edges excepted). Without a stored ``contact_state`` the states are derived (``states_derived``):
    ``"impact"`` in end-cap contact, else ``"lifted"`` out of outer contact, else
    ``"contact"`` (rolling and sliding cannot be told apart: the sliding time is NaN).

Window
    Events are detected on the whole record, so a contact that began before the window is
    known as such; an impact belongs to the window when its onset lies in ``[start, end]``.
    States, sliding and lifted times and the roller's peak force are those inside the window.

A compact result (``Result.compact``) stores its diagnostics as per-period minima and maxima,
which hold no impacts: :func:`contact_events` needs a full-history result.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from cpva_mbs.contact.states import CONTACT_STATES

if TYPE_CHECKING:
    from cpva_mbs.run.results import Result

__all__ = ["CAP_OUT_OF_REACH", "SIGNALS", "STATES", "STATE_CODES", "ContactEvents", "Impact", "RollerEvents",
           "contact_events", "contact_events_from_arrays", "roller_names"]

SIGNALS = ("normal_force", "penetration", "penetration_rate", "cap_force", "cap_penetration",
           "cap_penetration_rate", "slip_velocity", "contact_state")
"""Per-roller diagnostics this analysis reads (keys ``"<roller>.<signal>"``)."""

STATE_CODES = CONTACT_STATES
"""``contact_state`` codes and their names (:data:`cpva_mbs.contact.states.CONTACT_STATES`)."""

STATES = ("rolling", "sliding", "lifted", "impact", "contact", "unknown")
"""Every state name an interval may carry: the codes', ``"contact"`` (derived states: in outer
contact, rolling or sliding) and ``"unknown"`` (a code outside :data:`STATE_CODES`, NaN, or
no signal to tell)."""

CAP_OUT_OF_REACH = -1.0
"""Cap penetration the roller morphologies store while no end cap is in reach (m): not a
gap, so never used to estimate a rate."""

_UNKNOWN = STATES.index("unknown")
_EDGE_SIGNALS = ("penetration", "penetration_rate", "normal_force", "slip_velocity")


@dataclass(frozen=True)
class Impact:
    """One impact of a roller (see the module docstring for the definitions).

    Attributes
    ----------
    roller : str
    kind : str
        ``"cap"`` (end-cap contact) or ``"landing"`` (outer-edge contact after a lift-off).
    start_s, end_s : float
        Onset (first contact sample) and separation (first sample out of contact; the window's
        end when ``clipped``), s.
    velocity_m_s : float
        Normal approach speed at onset, positive toward the contact, m/s (NaN: not known).
    peak_force_n : float
        Largest contact force of the interval, N (NaN without a force signal).
    impulse_n_s : float
        ``int F dt`` over the interval, N s (NaN without a force signal).
    clipped : bool
        True when the contact lasts beyond the window's (or the record's) end: ``end_s``,
        the peak force and the impulse then cover only its part inside.
    """

    roller: str
    kind: str
    start_s: float
    end_s: float
    velocity_m_s: float
    peak_force_n: float
    impulse_n_s: float
    clipped: bool = False

    @property
    def duration_s(self) -> float:
        """``end_s - start_s``, s."""
        return self.end_s - self.start_s

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN -> None)."""
        return {"kind": self.kind, "start_s": _json_number(self.start_s), "end_s": _json_number(self.end_s),
                "velocity_m_s": _json_number(self.velocity_m_s), "peak_force_n": _json_number(self.peak_force_n),
                "impulse_n_s": _json_number(self.impulse_n_s), "clipped": self.clipped}


@dataclass(frozen=True)
class RollerEvents:
    """Contact-event statistics of one roller over the window.

    Attributes
    ----------
    roller : str
    impacts : tuple of Impact
        In order of onset.
    impact_count : int
    max_impact_velocity_m_s : float
        Largest impact velocity, m/s; NaN when there is no impact (or no velocity is known).
    peak_force_n : float
        Largest of ``normal_force`` and ``cap_force`` over the window, N (NaN: no force stored).
    sliding_time_s, lifted_time_s : float
        Total length of the sliding and lifted state intervals, s (NaN: not told by the
        stored signals, or no outer edge, as for an end stop).
    states : tuple of (str, float, float)
        ``(state name, start s, end s)`` intervals in time order, clipped to the window.
    states_derived : bool
        True when the states come from the penetrations (no ``contact_state`` stored).
    """

    roller: str
    impacts: tuple[Impact, ...]
    impact_count: int
    max_impact_velocity_m_s: float
    peak_force_n: float
    sliding_time_s: float
    lifted_time_s: float
    states: tuple[tuple[str, float, float], ...]
    states_derived: bool = False

    def time_in(self, state: str) -> float:
        """Total length of the intervals in ``state`` (a name of :data:`STATES`), s."""
        return float(sum(e - s for name, s, e in self.states if name == state))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN -> None)."""
        return {"impact_count": self.impact_count, "max_impact_velocity_m_s": _json_number(self.max_impact_velocity_m_s),
                "peak_force_n": _json_number(self.peak_force_n), "sliding_time_s": _json_number(self.sliding_time_s),
                "lifted_time_s": _json_number(self.lifted_time_s), "states_derived": self.states_derived,
                "impacts": [i.to_dict() for i in self.impacts],
                "states": [[name, _json_number(s), _json_number(e)] for name, s, e in self.states]}


@dataclass(frozen=True)
class ContactEvents:
    """Contact events of every roller of a run over a time window.

    Attributes
    ----------
    rollers : dict of str to RollerEvents
        By roller name, sorted.
    window : (float, float)
        Analysed time window, s (the requested one, limited to the record).
    title : str
        The model's title, for the table and the figure.
    """

    rollers: dict[str, RollerEvents]
    window: tuple[float, float]
    title: str = ""

    @property
    def impacts(self) -> tuple[Impact, ...]:
        """Every roller's impacts, in order of onset."""
        return tuple(sorted((i for r in self.rollers.values() for i in r.impacts), key=lambda i: (i.start_s, i.roller)))

    @property
    def impact_count(self) -> int:
        return sum(r.impact_count for r in self.rollers.values())

    @property
    def max_impact_velocity_m_s(self) -> float:
        """Largest impact velocity of any roller, m/s (NaN without impacts)."""
        return _finite_max([r.max_impact_velocity_m_s for r in self.rollers.values()])

    @property
    def peak_force_n(self) -> float:
        """Largest contact force of any roller, N (NaN: no force stored)."""
        return _finite_max([r.peak_force_n for r in self.rollers.values()])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: strict JSON, an undefined value (NaN) is None."""
        return {"window_s": [_json_number(self.window[0]), _json_number(self.window[1])], "impact_count": self.impact_count,
                "max_impact_velocity_m_s": _json_number(self.max_impact_velocity_m_s), "peak_force_n": _json_number(self.peak_force_n),
                "rollers": {name: r.to_dict() for name, r in self.rollers.items()}}

    def table(self) -> str:
        """A text table, one row per contact (a roller or a pendulum's end stops): impacts, max
        impact velocity [m/s], peak force [N], sliding [s], lifted [s] (``n/a``: undefined,
        e.g. no impact, or the sliding and lifted time of an end stop)."""
        width = max([len("contact")] + [len(n) for n in self.rollers])
        head = (f"{'contact':<{width}} {'impacts':>7} {'max impact velocity [m/s]':>25} {'peak force [N]':>14} "
                f"{'sliding [s]':>11} {'lifted [s]':>10}")
        title = f"{self.title}: " if self.title else ""
        lines = [f"{title}contact events, {self.window[0]:.6g}-{self.window[1]:.6g} s", head]
        for name, r in self.rollers.items():
            lines.append(f"{name:<{width}} {r.impact_count:>7d} {_format_or_na(r.max_impact_velocity_m_s, '.4g'):>25} "
                         f"{_format_or_na(r.peak_force_n, '.4g'):>14} {_format_or_na(r.sliding_time_s, '.4g'):>11} "
                         f"{_format_or_na(r.lifted_time_s, '.4g'):>10}")
        if not self.rollers:
            lines.append("(no contacts)")
        derived = [n for n, r in self.rollers.items() if r.states_derived]
        if derived:
            lines.append(f"note: no contact_state stored for {len(derived)} roller(s): states derived from the "
                         "penetrations, sliding not told from rolling")
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """Timeline: one row per roller, coloured bars per state (rolling, sliding, lifted,
        impact), impact onsets marked; see
        :func:`cpva_mbs.plots.contact_events.plot_contact_events`. Returns the figure."""
        from cpva_mbs.plots.contact_events import plot_contact_events  # lazy: plots/ sits above analysis/

        return plot_contact_events(self, ax)


# -- entry points ----------------------------------------------------------------------------
def roller_names(keys: Any) -> list[str]:
    """Sorted roller names ``R`` of the keys ``"R.<signal>"`` (``signal`` in :data:`SIGNALS`)."""
    names = set()
    for key in keys:
        for signal in SIGNALS:
            if key.endswith("." + signal):
                names.add(key[: -len(signal) - 1])
    return sorted(names)


def contact_events(result: Result, *, start: float = 0.0, end: float | None = None) -> ContactEvents | None:
    """Per-roller contact events of a stored run (see the module docstring); None when the
    run has no rollers.

    Parameters
    ----------
    result : Result
        A full-history result (its ``extra`` on ``diagnostics_time``).
    start, end : float
        Analysis window, s (default: the whole record).

    Raises
    ------
    ValueError
        For a compact result (its diagnostics are per-period extremes: no impacts in them),
        or an empty window.
    """
    if not roller_names(result.extra):
        return None
    if result.is_compact:
        raise ValueError("contact events need a full-history result: a compact result keeps only per-period "
                         "extremes of the contact diagnostics (simulate with full_history=True, --full-history)")
    return contact_events_from_arrays(result.diagnostics_time, result.extra, start=start, end=end,
                                      title=str(result.meta.get("title") or ""))


def contact_events_from_arrays(time: np.ndarray, signals: Mapping[str, np.ndarray], *, start: float = 0.0,
                               end: float | None = None, title: str = "") -> ContactEvents:
    """Per-roller contact events on plain arrays (the core of :func:`contact_events`).

    Parameters
    ----------
    time : ndarray, shape (n,)
        Strictly increasing sample times, s (n >= 2).
    signals : mapping of str to ndarray, shape (n,)
        ``"<roller>.<signal>"`` arrays (units in the module docstring); other keys are ignored.
    start, end : float
        Analysis window, s (``end=None``: the last sample); limited to the record.
    title : str

    Returns
    -------
    ContactEvents
        With no rollers when ``signals`` holds none.
    """
    t = np.asarray(time, float)
    if t.ndim != 1 or len(t) < 2:
        raise ValueError(f"contact events: time must be 1-D with at least two samples, got shape {t.shape}")
    if not (np.isfinite(t).all() and (np.diff(t) > 0).all()):
        raise ValueError("contact events: time must be finite and strictly increasing")
    a = max(float(start), float(t[0]))
    b = float(t[-1]) if end is None else min(float(end), float(t[-1]))
    if not a < b:
        raise ValueError(f"contact events: empty window [{start!r}, {end!r}] for a record of {t[0]:g}-{t[-1]:g} s")
    rollers = {}
    for name in roller_names(signals):
        own = {}
        for signal in SIGNALS:
            key = f"{name}.{signal}"
            if key in signals:
                x = np.asarray(signals[key], float)
                if x.shape != t.shape:
                    raise ValueError(f"contact events: {key!r} has shape {x.shape}, expected {t.shape}")
                own[signal] = x
        rollers[name] = _roller_events(name, t, own, a, b)
    return ContactEvents(rollers, (a, b), title)


def _peak(t: np.ndarray, force: np.ndarray, k0: int, k1: int) -> float:
    """The largest force over samples ``k0..k1``, refined by the parabola through the largest
    sample and its two neighbours (on uneven spacing too) when that sample is a strict local
    maximum inside the record: an impact lasts only some 8-20 steps, where the sampled maximum
    alone misses its peak by up to (pi h / duration)^2 / 2 (3 % at 12 steps per contact mode
    period); the vertex is exact for a quadratic peak and within O(h^4) for a smooth one."""
    segment = force[k0:k1 + 1]
    if not segment.size or not np.isfinite(segment).any():
        return float("nan")
    i = k0 + int(np.nanargmax(segment))
    best = float(force[i])
    if 0 < i < len(force) - 1 and force[i - 1] < best and force[i + 1] < best:
        (x0, x1, x2), (y0, y1, y2) = t[i - 1:i + 2] - t[i], force[i - 1:i + 2]
        # Lagrange parabola through the three samples, its vertex
        d01, d12, d02 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1), x2 - x0
        curvature = (d12 - d01) / d02
        if curvature < 0.0:
            slope_at_1 = d01 + curvature * (x1 - x0)
            best = y1 - slope_at_1 ** 2 / (4.0 * curvature)
    return best


# -- one roller ------------------------------------------------------------------------------
def _roller_events(name: str, t: np.ndarray, sig: dict[str, np.ndarray], a: float, b: float) -> RollerEvents:
    outer = _contact(sig, "penetration", "normal_force")
    cap = _contact(sig, "cap_penetration", "cap_force")
    impacts = []
    for kind, mask, gap, force in (("cap", cap, "cap_penetration", "cap_force"),
                                   ("landing", outer, "penetration", "normal_force")):
        if mask is not None:
            impacts += _impacts(name, kind, t, mask, approach_rate(t, sig, gap), sig.get(force), a, b)
    impacts.sort(key=lambda i: (i.start_s, i.kind))
    codes, derived = _sample_states(sig, outer, cap)
    edge = any(k in sig for k in _EDGE_SIGNALS)  # none: an end stop, no edge to slide on or lift off
    states = _state_intervals(t, codes, a, b)
    length = {s: 0.0 for s in STATES}
    for state, s, e in states:
        length[state] += e - s
    inside = np.flatnonzero((t >= a) & (t <= b))
    forces = [np.array([_peak(t, sig[k], int(inside[0]), int(inside[-1]))]) for k in ("normal_force", "cap_force")
              if k in sig and inside.size]
    return RollerEvents(
        roller=name,
        impacts=tuple(impacts),
        impact_count=len(impacts),
        max_impact_velocity_m_s=_finite_max([i.velocity_m_s for i in impacts]),
        peak_force_n=_finite_max(np.concatenate(forces)) if forces else float("nan"),
        sliding_time_s=float("nan") if derived or not edge else length["sliding"],
        lifted_time_s=float("nan") if (derived and outer is None) or not edge else length["lifted"],
        states=tuple(states),
        states_derived=derived,
    )


def _contact(sig: dict[str, np.ndarray], gap: str, force: str) -> np.ndarray | None:
    """Samples in contact (bool): ``gap > 0``, else ``force > 0``; None when neither is stored."""
    if gap in sig:
        return sig[gap] > 0.0
    if force in sig:
        return sig[force] > 0.0
    return None


def approach_rate(t: np.ndarray, sig: dict[str, np.ndarray], gap: str) -> np.ndarray | None:
    """Penetration rate (m/s): stored, else the gradient of the penetration, else None."""
    if f"{gap}_rate" in sig:
        return sig[f"{gap}_rate"]
    if gap not in sig:
        return None
    x = sig[gap].copy()
    if gap == "cap_penetration":
        x[x == CAP_OUT_OF_REACH] = np.nan  # "no cap in reach" is no gap: no rate across it
    return np.gradient(x, t)


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last index of every run of True samples."""
    step = np.diff(mask.astype(np.int8), prepend=0, append=0)
    return np.flatnonzero(step == 1), np.flatnonzero(step == -1) - 1


def _impacts(name: str, kind: str, t: np.ndarray, mask: np.ndarray, rate: np.ndarray | None,
             force: np.ndarray | None, a: float, b: float) -> list[Impact]:
    last = int(np.searchsorted(t, b, side="right")) - 1  # last sample in the window
    out = []
    for k0, k1 in zip(*_runs(mask)):
        if k0 == 0 or not a <= t[k0] <= b:  # no separation before the record's first sample; outside the window
            continue
        velocity = float(rate[k0 - 1]) if rate is not None else float("nan")
        separation = k1 + 1
        clipped = bool(separation > last)
        stop = min(separation, last)
        if force is None:
            peak = impulse = float("nan")
        else:
            peak = _peak(t, force, k0, min(k1, last))
            f, s = force[k0 - 1:stop + 1], t[k0 - 1:stop + 1]  # from the last free sample to the separation
            impulse = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(s)))
        out.append(Impact(name, kind, float(t[k0]), b if clipped else float(t[separation]), velocity, peak,
                          impulse, clipped))
    return out


def _sample_states(sig: dict[str, np.ndarray], outer: np.ndarray | None,
                   cap: np.ndarray | None) -> tuple[np.ndarray, bool]:
    """Index into :data:`STATES` of every sample, and whether it was derived (no contact_state)."""
    if "contact_state" in sig:
        raw = sig["contact_state"]
        codes = np.full(raw.shape, _UNKNOWN)
        for code, state in STATE_CODES.items():
            codes[raw == code] = STATES.index(state)
        return codes, False
    n = len(cap) if cap is not None else len(outer) if outer is not None else 0
    if outer is None:
        codes = np.full(n, _UNKNOWN)
    else:
        codes = np.where(outer, STATES.index("contact"), STATES.index("lifted"))
    if cap is not None:
        codes[cap] = STATES.index("impact")
    return codes, True


def _state_intervals(t: np.ndarray, codes: np.ndarray, a: float, b: float) -> list[tuple[str, float, float]]:
    """Runs of equal states under a zero-order hold, clipped to ``[a, b]``."""
    if not len(codes):  # no signal at all: the whole window unknown
        return [("unknown", a, b)]
    first = np.r_[0, np.flatnonzero(np.diff(codes)) + 1]
    until = np.r_[first[1:], len(t) - 1]  # a run lasts until the next run's first sample
    out = []
    for k0, k1 in zip(first, until):
        lo, hi = max(float(t[k0]), a), min(float(t[k1]), b)
        if hi > lo:
            out.append((STATES[int(codes[k0])], lo, hi))
    return out


# -- small helpers ---------------------------------------------------------------------------
def _finite_max(values: Any) -> float:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return float(np.max(values)) if values.size else float("nan")


def _json_number(value: float) -> float | None:
    """``value`` as a JSON number, None (null) when not finite."""
    return float(value) if math.isfinite(value) else None


def _format_or_na(value: float, spec: str) -> str:
    """``value`` formatted by ``spec``, ``"n/a"`` when not finite."""
    return format(value, spec) if math.isfinite(value) else "n/a"
