"""Rattle metrics: how often and how hard each pendulum strikes, per pendulum and per phase.

Builds on :mod:`cpva_mbs.analysis.contact_events`, which detects the impacts of every contact
of a run from its stored diagnostics (``Result.extra``). A contact is a roller
(``"<pendulum>.A"``, ``".B"``: outer edge and end caps) or a pendulum's end stop
(``"<pendulum>.stop"``: signals ``cap_force``, ``cap_penetration``, ``cap_penetration_rate``,
``contact_state`` 3 in contact, 0 else, read as an end-cap contact). A contact's pendulum is its
name without the last ``".<part>"`` (``"point_mass[0].0.stop"`` -> ``"point_mass[0].0"``,
the pendulum label of :mod:`cpva_mbs.model.labels`).

Definitions
-----------
Impact
    A contact interval that follows a separation: an end-cap or stop contact (kind ``"cap"``,
    ``"stop"``), or a roller landing on its outer edge after a lift-off (``"landing"``). A
    contact already present at the record's first sample follows no separation and is no
    impact. Onset ``start_s``: the first sample in contact; ``end_s``: the separation sample
    (see :mod:`~cpva_mbs.analysis.contact_events`).
Impact velocity
    The normal approach speed at onset, m/s: the penetration rate at the last sample before
    the contact (positive toward the contact).
Impulse
    ``int F dt`` over the interval, N s (a landing's interval lasts until the next lift-off,
    so it includes the load the edge carries meanwhile).
Energy lost
    ``int F * (penetration rate) dt`` over the interval, J (trapezoidal rule on the same
    samples as the impulse: from the last sample before the onset to the separation). The
    elastic part of the force returns what it stores, so this is the energy the contact
    dissipates; for a one-degree-of-freedom impact (``m_eff x'' = -F``) it equals
    ``1/2 m_eff (v_in^2 - v_out^2)``. Without a stored rate the rate is the gradient of the
    penetration; NaN when neither (or no force) is stored. Its accuracy is the trapezoidal
    rule's on an impact of some 10-20 samples (the kinks at onset and separation): for a
    nearly elastic contact law (restitution near 1) the true loss is below that error and the
    value is noise of either sign.
Peak force
    The largest contact force of an impact, N; per pendulum and phase the largest of its
    impacts' (NaN without impacts).
Lifted, sliding time
    The time, s, in which at least one of the pendulum's rollers is lifted (state 2) or
    sliding (state 1) (the union of the rollers' state intervals, clipped to the phase). NaN
    (``n/a``) for a pendulum with end stops only (no rolling contact), and where the stored
    signals do not tell (no ``contact_state`` stored: sliding is not told from rolling).
Speed band
    The lowest and highest rotor speed, rpm, at the onsets of the phase's impacts: the
    result's ``"rotor"`` channel rate (``Result.rotor_speed``) at each onset, linearly
    interpolated. NaN without impacts or without a rotor channel.
Phases
    Given as data: ``(name, start s, end s)`` triples. An impact belongs to a phase when its
    onset ``t`` is in ``[start, end)`` (``[start, end]`` for a phase that reaches the record's
    end); phases may overlap. Default: one phase ``"all"`` over the whole record.

Per pendulum and phase: impact count, largest and RMS impact velocity (over the impacts whose
velocity is known), total and largest impulse, total energy lost, peak force, lifted and
sliding time, speed band. Undefined values are NaN (printed ``n/a``, JSON ``null``): a
pendulum with no impacts in a phase has count 0 and every maximum ``n/a``. A pendulum whose
swing is stored but which has no contact diagnostics (no roller, no stop) is listed as
*unmonitored*: its impacts are not known, and it has no rows.

A compact result (``Result.compact``) holds no impacts: the analysis needs a full-history
result.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

import numpy as np

from cpva_mbs.analysis.contact_events import approach_rate, contact_events_from_arrays, roller_names
from cpva_mbs.core.units import RAD_S_TO_RPM

if TYPE_CHECKING:
    from cpva_mbs.run.results import Result

__all__ = ["ALL_PHASE", "STOP_PART", "PhaseRattle", "RattleImpact", "RattleReport", "normalise_phases",
           "pendulum_of", "rattle", "rattle_from_arrays"]

STOP_PART = "stop"
"""Last part of an end stop's contact name (``"<pendulum>.stop"``)."""

ALL_PHASE = "all"
"""Name of the default phase: the whole record."""

_SIGNALS = {"cap": ("cap_force", "cap_penetration"), "landing": ("normal_force", "penetration")}
"""Force and penetration signal of each impact kind of :mod:`contact_events`."""


def pendulum_of(contact: str) -> str:
    """The pendulum label of a contact name: the name without its last ``".<part>"``
    (``"roller_slot[0].0.A"`` -> ``"roller_slot[0].0"``)."""
    head, _, _ = str(contact).rpartition(".")
    return head or str(contact)


@dataclass(frozen=True)
class RattleImpact:
    """One impact of a pendulum (see the module docstring for the definitions).

    Attributes
    ----------
    pendulum : str
        Pendulum label.
    contact : str
        The contact's name (``"<pendulum>.A"``, ``"<pendulum>.stop"``).
    kind : str
        ``"cap"`` (roller on an end cap), ``"landing"`` (roller on its edge after a lift-off)
        or ``"stop"`` (pendulum on an end stop).
    start_s, end_s : float
        Onset and separation, s.
    velocity_m_s : float
        Impact velocity, m/s (NaN: not known).
    impulse_n_s : float
        N s (NaN without a force signal).
    energy_j : float
        Energy lost, J (NaN without a force or a rate).
    peak_force_n : float
        N (NaN without a force signal).
    speed_rpm : float
        Rotor speed at onset, rpm (NaN without a rotor channel).
    clipped : bool
        The contact lasts beyond the record's end: impulse, energy and peak cover its part inside.
    """

    pendulum: str
    contact: str
    kind: str
    start_s: float
    end_s: float
    velocity_m_s: float
    impulse_n_s: float
    energy_j: float
    peak_force_n: float
    speed_rpm: float
    clipped: bool = False

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN -> None)."""
        return {"pendulum": self.pendulum, "contact": self.contact, "kind": self.kind,
                "start_s": _json(self.start_s), "end_s": _json(self.end_s),
                "velocity_m_s": _json(self.velocity_m_s), "impulse_n_s": _json(self.impulse_n_s),
                "energy_j": _json(self.energy_j), "peak_force_n": _json(self.peak_force_n),
                "speed_rpm": _json(self.speed_rpm), "clipped": self.clipped}


@dataclass(frozen=True)
class PhaseRattle:
    """Rattle metrics of one pendulum in one phase (NaN: undefined, e.g. no impact).

    Attributes
    ----------
    pendulum, phase : str
    impact_count : int
    max_impact_velocity_m_s, rms_impact_velocity_m_s : float
        Over the impacts whose velocity is known, m/s.
    total_impulse_n_s, max_impulse_n_s : float
        Sum (0 without impacts; NaN when one is not known) and largest (NaN without impacts), N s.
    energy_lost_j : float
        Sum over the impacts, J (0 without impacts; NaN when one of them is not known).
    peak_force_n : float
        Largest impact peak force, N.
    lifted_time_s, sliding_time_s : float
        s; NaN for a pendulum with stops only, or when the signals do not tell.
    speed_band_rpm : (float, float)
        Lowest and highest rotor speed at the impacts' onsets, rpm.
    """

    pendulum: str
    phase: str
    impact_count: int
    max_impact_velocity_m_s: float
    rms_impact_velocity_m_s: float
    total_impulse_n_s: float
    max_impulse_n_s: float
    energy_lost_j: float
    peak_force_n: float
    lifted_time_s: float
    sliding_time_s: float
    speed_band_rpm: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN -> None)."""
        return {"impact_count": self.impact_count, "max_impact_velocity_m_s": _json(self.max_impact_velocity_m_s),
                "rms_impact_velocity_m_s": _json(self.rms_impact_velocity_m_s),
                "total_impulse_n_s": _json(self.total_impulse_n_s), "max_impulse_n_s": _json(self.max_impulse_n_s),
                "energy_lost_j": _json(self.energy_lost_j), "peak_force_n": _json(self.peak_force_n),
                "lifted_time_s": _json(self.lifted_time_s), "sliding_time_s": _json(self.sliding_time_s),
                "speed_band_rpm": [_json(self.speed_band_rpm[0]), _json(self.speed_band_rpm[1])]}


@dataclass(frozen=True)
class RattleReport:
    """Rattle metrics of a run: per pendulum and phase, and every impact.

    Attributes
    ----------
    rows : dict of (str, str) to PhaseRattle
        By ``(pendulum, phase)``, pendula in model order, phases in the given order.
    impacts : tuple of RattleImpact
        Every impact of the record, in order of onset.
    phases : tuple of (str, float, float)
        ``(name, start s, end s)``.
    pendula : tuple of str
        The monitored pendula (with contact diagnostics), in model order.
    contacts : dict of str to tuple of str
        Each monitored pendulum's contact names.
    unmonitored : tuple of str
        Pendula whose swing is stored but which have no contact diagnostics.
    record : (float, float)
        First and last diagnostics sample, s.
    speed_known : bool
        Whether the result has a rotor channel (the speed band is NaN without it).
    title : str
    result : Result or None
        The analysed result, for the figures (which draw its swing channels); not compared.
    """

    rows: dict[tuple[str, str], PhaseRattle]
    impacts: tuple[RattleImpact, ...]
    phases: tuple[tuple[str, float, float], ...]
    pendula: tuple[str, ...]
    contacts: dict[str, tuple[str, ...]]
    unmonitored: tuple[str, ...] = ()
    record: tuple[float, float] = (float("nan"), float("nan"))
    speed_known: bool = True
    title: str = ""
    result: Any = field(default=None, repr=False, compare=False)

    def row(self, pendulum: str, phase: str = ALL_PHASE) -> PhaseRattle:
        """The metrics of ``pendulum`` in ``phase``.

        Raises
        ------
        KeyError
            Naming the known pendula or phases.
        """
        try:
            return self.rows[(pendulum, phase)]
        except KeyError:
            raise KeyError(f"no rattle row for pendulum {pendulum!r} in phase {phase!r}; pendula: "
                           f"{', '.join(self.pendula) or 'none'}; phases: {', '.join(p[0] for p in self.phases)}") from None

    def impacts_of(self, pendulum: str, phase: str | None = None) -> tuple[RattleImpact, ...]:
        """The impacts of ``pendulum`` (in ``phase``, by the onset rule of the module docstring)."""
        found = [i for i in self.impacts if i.pendulum == pendulum]
        if phase is None:
            return tuple(found)
        bounds = {name: (a, b) for name, a, b in self.phases}
        if phase not in bounds:
            raise KeyError(f"no phase {phase!r}; phases: {', '.join(bounds)}")
        return tuple(i for i in found if _in_phase(i.start_s, *bounds[phase], self.record[1]))

    def to_dict(self, *, impacts: bool = True) -> dict[str, Any]:
        """JSON-ready (strict JSON: NaN -> None): the phases, per pendulum its contacts and
        its metrics per phase, the unmonitored pendula, and (``impacts=True``) every impact."""
        out: dict[str, Any] = {
            "title": self.title, "record_s": [_json(self.record[0]), _json(self.record[1])],
            "speed_known": self.speed_known,
            "phases": [{"name": n, "start_s": _json(a), "end_s": _json(b)} for n, a, b in self.phases],
            "pendula": {p: {"contacts": list(self.contacts.get(p, ())),
                            "phases": {n: self.rows[(p, n)].to_dict() for n, _, _ in self.phases}}
                        for p in self.pendula},
            "unmonitored": list(self.unmonitored),
            "impact_count": len(self.impacts)}
        if impacts:
            out["impacts"] = [i.to_dict() for i in self.impacts]
        return out

    def table(self) -> str:
        """A text table per phase, one row per pendulum (``n/a``: undefined)."""
        width = max([len("pendulum")] + [len(p) for p in self.pendula])
        head = (f"{'pendulum':<{width}} {'impacts':>7} {'v max':>9} {'v rms':>9} {'J total':>9} {'J max':>9} "
                f"{'E lost':>9} {'F peak':>9} {'lifted':>8} {'sliding':>8} {'speed band':>17}")
        units = (f"{'':<{width}} {'':>7} {'[m/s]':>9} {'[m/s]':>9} {'[N s]':>9} {'[N s]':>9} "
                 f"{'[J]':>9} {'[N]':>9} {'[s]':>8} {'[s]':>8} {'[rpm]':>17}")
        title = f"{self.title}: " if self.title else ""
        lines = [f"{title}rattle metrics, record {self.record[0]:.6g}-{self.record[1]:.6g} s"]
        for name, a, b in self.phases:
            lines += ["", f"phase {name}: {a:.6g}-{b:.6g} s", head, units]
            for p in self.pendula:
                r = self.rows[(p, name)]
                lo, hi = r.speed_band_rpm
                band = "n/a" if not (math.isfinite(lo) and math.isfinite(hi)) else f"{lo:.0f}-{hi:.0f}"
                lines.append(f"{p:<{width}} {r.impact_count:>7d} {_fmt(r.max_impact_velocity_m_s):>9} "
                             f"{_fmt(r.rms_impact_velocity_m_s):>9} {_fmt(r.total_impulse_n_s):>9} "
                             f"{_fmt(r.max_impulse_n_s):>9} {_fmt(r.energy_lost_j):>9} {_fmt(r.peak_force_n):>9} "
                             f"{_fmt(r.lifted_time_s):>8} {_fmt(r.sliding_time_s):>8} {band:>17}")
            if not self.pendula:
                lines.append("(no pendulum with contact diagnostics)")
        if self.unmonitored:
            lines += ["", f"note: no contact diagnostics (no roller, no stop) for {', '.join(self.unmonitored)}: "
                          "their impacts are not known"]
        if not self.speed_known:
            lines.append("note: no rotor channel: speed band n/a")
        return "\n".join(lines)

    def plot(self, *, stops: Mapping[str, tuple[float | None, float | None]] | None = None) -> list[Any]:
        """The figures of :func:`cpva_mbs.plots.rattle.plot_rattle`: impacts against time and
        rotor speed, and the swing with the stops drawn (``stops``: ``{pendulum: (lo, hi)}`` in
        the swing channel's unit; default the groups' ``swing_stops()``). Returns the figures."""
        from cpva_mbs.plots.rattle import plot_rattle  # lazy: plots/ sits above analysis/

        return plot_rattle(self, stops=stops)


# -- entry point -----------------------------------------------------------------------------
def rattle(result: Result, phases: Iterable[Any] | Mapping[str, Sequence[float]] | None = None) -> RattleReport:
    """Rattle metrics of a stored run (see the module docstring).

    Parameters
    ----------
    result : Result
        A full-history result (its contact diagnostics in ``extra`` on ``diagnostics_time``).
    phases : sequence of (str, float, float), mapping of str to (float, float), or None
        ``(name, start s, end s)`` triples (or objects with ``name``, ``start``, ``end``;
        or ``{name: (start, end)}``); default one phase ``"all"`` over the whole record.

    Returns
    -------
    RattleReport

    Raises
    ------
    ValueError
        For a compact result, fewer than two samples, or a malformed phase (named in the message).
    """
    if result.is_compact and roller_names(result.extra):
        raise ValueError("rattle metrics need a full-history result: a compact result keeps only per-period "
                         "extremes of the contact diagnostics (simulate with full_history=True, --full-history)")
    t = np.asarray(result.diagnostics_time, float)
    if t.ndim != 1 or len(t) < 2:
        raise ValueError(f"rattle metrics: the record needs at least two samples, got {len(np.atleast_1d(t))}")
    phase_list = normalise_phases(phases, (float(t[0]), float(t[-1])))
    try:
        speed = np.asarray(result.rotor_speed, float)
        speed_time = np.asarray(result.time, float)
        speed_known = speed.shape == speed_time.shape and len(speed) > 0
    except (KeyError, ValueError):  # no rotor channel, or its rate not stored
        speed, speed_time, speed_known = None, None, False
    swing = [str(p) for p in result.pendulum_labels]
    return rattle_from_arrays(t, result.extra, phases=phase_list, speed_time=speed_time if speed_known else None,
                              speed=speed if speed_known else None, swing_labels=swing,
                              title=str(result.meta.get("title") or ""), result=result)


def rattle_from_arrays(time: np.ndarray, signals: Mapping[str, np.ndarray], *,
                       phases: Iterable[Any] | Mapping[str, Sequence[float]] | None = None,
                       speed_time: np.ndarray | None = None, speed: np.ndarray | None = None,
                       swing_labels: Sequence[str] = (), title: str = "", result: Any = None) -> RattleReport:
    """Rattle metrics on plain arrays (the core of :func:`rattle`).

    Parameters
    ----------
    time : ndarray, shape (n,)
        Strictly increasing diagnostics sample times, s.
    signals : mapping of str to ndarray, shape (n,)
        ``"<contact>.<signal>"`` arrays (:data:`cpva_mbs.analysis.contact_events.SIGNALS`).
    phases
        As for :func:`rattle`.
    speed_time, speed : ndarray or None
        The rotor speed's sample times (s) and values (rad/s); None: no speed band.
    swing_labels : sequence of str
        Every pendulum whose swing is stored (those without contacts are listed as unmonitored).
    title : str
    result : Result or None
        Kept on the report for the figures.
    """
    t = np.asarray(time, float)
    record = (float(t[0]), float(t[-1]))
    phase_list = normalise_phases(phases, record)
    events = contact_events_from_arrays(t, signals, title=title)
    by_pendulum: dict[str, list[str]] = {}
    for contact in events.rollers:
        by_pendulum.setdefault(pendulum_of(contact), []).append(contact)
    order = {p: k for k, p in enumerate(swing_labels)}
    pendula = tuple(sorted(by_pendulum, key=lambda p: (order.get(p, len(order)), p)))
    contacts = {p: tuple(by_pendulum[p]) for p in pendula}
    known_speed = speed is not None and speed_time is not None
    impacts = []
    for contact, roller in events.rollers.items():
        stop = contact.rpartition(".")[2] == STOP_PART
        for i in roller.impacts:
            energy = _energy(t, signals, contact, i.kind, i.start_s, i.end_s, i.clipped)
            rpm = float(np.interp(i.start_s, speed_time, speed)) * RAD_S_TO_RPM if known_speed else float("nan")
            impacts.append(RattleImpact(pendulum_of(contact), contact, "stop" if stop else i.kind, i.start_s,
                                        i.end_s, i.velocity_m_s, i.impulse_n_s, energy, i.peak_force_n, rpm,
                                        i.clipped))
    impacts.sort(key=lambda i: (i.start_s, i.contact))
    rows = {}
    for p in pendula:
        rollers = [events.rollers[c] for c in contacts[p] if c.rpartition(".")[2] != STOP_PART]
        mine = [i for i in impacts if i.pendulum == p]
        for name, a, b in phase_list:
            inside = [i for i in mine if _in_phase(i.start_s, a, b, record[1])]
            rows[(p, name)] = _phase_row(p, name, inside, rollers, a, b)
    unmonitored = tuple(s for s in swing_labels if s not in by_pendulum)
    return RattleReport(rows, tuple(impacts), tuple(phase_list), pendula, contacts, unmonitored, record,
                        known_speed, title, result)


def normalise_phases(phases: Iterable[Any] | Mapping[str, Sequence[float]] | None,
                     record: tuple[float, float]) -> list[tuple[str, float, float]]:
    """Phases as ``(name, start s, end s)`` triples; None gives ``[("all", *record)]``.

    Accepts triples, objects with ``name``, ``start`` and ``end`` attributes, or a mapping
    ``{name: (start, end)}``.

    Raises
    ------
    ValueError
        For an empty list, an unnamed or repeated phase, or bounds that are not finite with
        start < end (the message names the phase).
    """
    if phases is None:
        return [(ALL_PHASE, float(record[0]), float(record[1]))]
    if isinstance(phases, Mapping):
        items = [(name, *bounds) if isinstance(bounds, Sequence) else (name, bounds) for name, bounds in phases.items()]
    else:
        items = [(p.name, p.start, p.end) if all(hasattr(p, a) for a in ("name", "start", "end")) else p for p in phases]
    out: list[tuple[str, float, float]] = []
    for k, item in enumerate(items):
        try:
            name, start, end = item
            start, end = float(start), float(end)
        except (TypeError, ValueError):
            raise ValueError(f"phase {k}: expected (name, start s, end s), got {item!r}") from None
        if not isinstance(name, str) or not name.strip():
            raise ValueError(f"phase {k}: expected a non-empty name, got {name!r}")
        if not (math.isfinite(start) and math.isfinite(end) and start < end):
            raise ValueError(f"phase {name!r}: expected finite start < end in s, got {start!r}, {end!r}")
        if any(name == o[0] for o in out):
            raise ValueError(f"phase {name!r}: given twice")
        out.append((name, start, end))
    if not out:
        raise ValueError("phases: expected at least one (name, start s, end s), got none")
    return out


# -- helpers ---------------------------------------------------------------------------------
def _in_phase(onset: float, start: float, end: float, record_end: float) -> bool:
    """Onset rule: ``[start, end)``, or ``[start, end]`` when the phase reaches the record's end."""
    return start <= onset < end or (end >= record_end and onset == end)


def _energy(t: np.ndarray, signals: Mapping[str, np.ndarray], contact: str, kind: str, start: float, end: float,
            clipped: bool) -> float:
    """``int F * rate dt`` of one impact, trapezoidal from the last sample before the onset to
    the separation (the impulse's samples), J; NaN without force or rate."""
    force_key, gap_key = _SIGNALS[kind]
    force = signals.get(f"{contact}.{force_key}")
    own = {s: np.asarray(signals[f"{contact}.{s}"], float) for s in (gap_key, f"{gap_key}_rate")
           if f"{contact}.{s}" in signals}
    rate = approach_rate(t, own, gap_key)
    if force is None or rate is None:
        return float("nan")
    k0 = int(np.searchsorted(t, start))
    k_end = len(t) - 1 if clipped else int(np.searchsorted(t, end))
    f = np.asarray(force, float)[k0 - 1:k_end + 1]
    power = f * rate[k0 - 1:k_end + 1]
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t[k0 - 1:k_end + 1])))


def _phase_row(pendulum: str, phase: str, impacts: list[RattleImpact], rollers: list[Any], a: float,
               b: float) -> PhaseRattle:
    v = np.array([i.velocity_m_s for i in impacts], float)
    v = v[np.isfinite(v)]
    impulse = np.array([i.impulse_n_s for i in impacts], float)
    energy = np.array([i.energy_j for i in impacts], float)
    rpm = np.array([i.speed_rpm for i in impacts], float)
    rpm = rpm[np.isfinite(rpm)]
    if rollers:
        lifted = (float("nan") if any(not math.isfinite(r.lifted_time_s) for r in rollers)
                  else _union_length([iv for r in rollers for iv in r.states if iv[0] == "lifted"], a, b))
        sliding = (float("nan") if any(not math.isfinite(r.sliding_time_s) for r in rollers)
                   else _union_length([iv for r in rollers for iv in r.states if iv[0] == "sliding"], a, b))
    else:  # stops only: no rolling contact to lift off or slide
        lifted = sliding = float("nan")
    return PhaseRattle(
        pendulum=pendulum, phase=phase, impact_count=len(impacts),
        max_impact_velocity_m_s=float(v.max()) if v.size else float("nan"),
        rms_impact_velocity_m_s=float(np.sqrt(np.mean(v ** 2))) if v.size else float("nan"),
        total_impulse_n_s=float(impulse.sum()),
        max_impulse_n_s=_finite_max(impulse),
        energy_lost_j=float(energy.sum()),
        peak_force_n=_finite_max([i.peak_force_n for i in impacts]),
        lifted_time_s=lifted, sliding_time_s=sliding,
        speed_band_rpm=(float(rpm.min()), float(rpm.max())) if rpm.size else (float("nan"), float("nan")))


def _union_length(intervals: list[tuple[str, float, float]], a: float, b: float) -> float:
    """Total length of the union of ``(name, start, end)`` intervals clipped to ``[a, b]``, s."""
    spans = sorted((max(s, a), min(e, b)) for _, s, e in intervals if min(e, b) > max(s, a))
    total, until = 0.0, -math.inf
    for s, e in spans:
        if e > until:
            total += e - max(s, until)
            until = e
    return float(total)


def _finite_max(values: Any) -> float:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else float("nan")


def _json(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _fmt(value: float) -> str:
    return format(value, ".4g") if math.isfinite(value) else "n/a"
