"""Engine start-up analysis: phases A/B/C, the engine stop, and the start-up paper's metrics.

Phases (docs/theory.md §7): A driven by the starter (from t = 0 to the starter's disengagement),
B transition (run-up through the DMF resonance), C idle (from the time the cycle-mean speed
settles for good to the key-off, or the end of the run). Detected from the run's
``starter_engaged`` state and its speed (before the key-off), or given. A driveline with a
key-off (``[rotor.stop] key_off_time``) adds the stop phase, from the key-off to the end of the
run: A, B and C are computed on the run up to the key-off, as a run that ends there gives
them, and the stop has metrics of its own (:class:`StopMetrics`). :func:`startup_phases` gives
a result's phases as plain data: ``("start", 0, c_start)``, ``("idle", c_start, key-off or
end)`` and ``("stop", key-off, end)``, s.

Metrics per phase, primary (1: the DMF primary, I7) and secondary (2: the DMF secondary):

* A: ``a_A1max``, ``a_A2max`` -- max |angular acceleration|, rad/s^2;
* B: ``a_B1max_O2``, ``a_B2max_O2`` -- max of the 2nd-order amplitude of the angular
  acceleration (order tracking, :mod:`.orders`, windows centred in B), rad/s^2;
* C: ``a_C1ave_O2``, ``a_C2ave_O2`` -- mean of the 2nd-order amplitude over C, rad/s^2;
* ``gamma`` = (primary - secondary) / primary of the phase's metric (attenuation degree);
* ``max_dmf_angle`` -- max |relative angle| of the DMF, rad (the paper's Table 2 reads it as
  the absolute value of the relative rotation);
* ``speed_fluctuation_rpm`` (primary, secondary) -- the paper's "difference between peak
  value and valley value of the speed": within every one-revolution crank-angle window the
  peak-to-valley of the speed after removing the chord between the window's ends (the run-up's own
  speed change is not a fluctuation), maximum over the windows of the phase, rpm.

Stop (key-off to the end of the run; :func:`stop_metrics`): ``time_to_rest_s`` -- from the
key-off until the crank's speed stays within :data:`REST_SPEED_RPM` of zero (NaN if it has not
by the end); ``compression_pulses`` -- how many top dead centres (one every 720/n deg of crank
angle for n cylinders) the crank passes going forward after the key-off; ``rock_back_deg``
-- the farthest the crank swings backwards from the foremost angle it has reached (0 if it never
turns back), and ``rocks_back`` (more than :data:`ROCK_BACK_MIN_DEG`); ``rest_angle_deg`` --
the crank angle at the end of the run after the last top dead centre it passed, deg;
``max_dmf_angle`` and ``speed_fluctuation_rpm`` as for the other phases (the fluctuation over
the complete forward crank revolutions of the stop; NaN if it turns less than one).

The paper's Table 2 speed fluctuations (about 9 rpm at idle next to a 2nd-order primary
acceleration of ~1150 rad/s^2, i.e. ~124 rpm peak-to-valley on the primary) are those of the
secondary (gearbox-input) side; the report gives both.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from cpva_mbs.analysis.orders import OrderTrack, order_track, resample_to_angle, window_starts
from cpva_mbs.core.units import RAD_S_TO_RPM



REST_SPEED_RPM = 10.0
"""rpm: the crank is at rest once its speed stays within this of zero (the motored cylinders'
gas spring and the DMF leave a decaying rocking of a few rpm, which the model's viscous
dampings alone take seconds to remove)."""
ROCK_BACK_MIN_DEG = 1.0
"""deg: a backward swing of the crank smaller than this is not a rock-back (the crank train's
torsional ringing)."""


@dataclass(frozen=True)
class Phases:
    """Phase boundaries, s: A = [0, a_end), B = [a_end, c_start), C = [c_start, key_off or
    end], and with a ``key_off`` the stop = [key_off, end]."""

    a_end: float
    c_start: float
    end: float
    detected: bool = True
    key_off: float | None = None

    def __post_init__(self) -> None:
        if not 0.0 < self.a_end < self.c_start < self.end:
            raise ValueError(
                f"phases: expected 0 < a_end < c_start < end, got a_end={self.a_end}, c_start={self.c_start}, end={self.end}"
            )
        if self.key_off is not None and not self.c_start < self.key_off < self.end:
            raise ValueError(f"phases: expected c_start < key_off < end, got c_start={self.c_start}, "
                             f"key_off={self.key_off}, end={self.end}")

    @property
    def c_end(self) -> float:
        """End of phase C, s: the key-off, or the end of the run."""
        return self.end if self.key_off is None else self.key_off

    def bounds(self, name: str) -> tuple[float, float]:
        """(start, end) of phase ``name`` (``"A"``, ``"B"``, ``"C"`` or, with a key-off,
        ``"stop"``), s."""
        table = {"A": (0.0, self.a_end), "B": (self.a_end, self.c_start), "C": (self.c_start, self.c_end)}
        if self.key_off is not None:
            table["stop"] = (self.key_off, self.end)
        return table[name]

    def with_key_off(self, key_off: float | None) -> "Phases":
        """These phases with the stop from ``key_off`` (s; None or not before the end: none)."""
        if key_off is None or not key_off < self.end:
            return self if self.key_off is None else replace(self, key_off=None)
        return replace(self, key_off=float(key_off))

    def as_list(self) -> list[tuple[str, float, float]]:
        """``[("start", 0, c_start), ("idle", c_start, c_end)]`` and, with a key-off,
        ``("stop", key_off, end)``, s."""
        out = [("start", 0.0, self.c_start), ("idle", self.c_start, self.c_end)]
        if self.key_off is not None:
            out.append(("stop", self.key_off, self.end))
        return out


def detect_phases(
    time: np.ndarray,
    speed: np.ndarray,
    starter_engaged: np.ndarray,
    idle_speed: float,
    *,
    tolerance: float = 0.01,
    window: float = 0.2,
) -> Phases:
    """Phases from a run: A ends when the starter disengages; C starts when the speed's
    moving average over ``window`` (s) enters ``idle_speed`` (rad/s) +- ``tolerance``
    (relative) for the last time.

    Raises
    ------
    ValueError
        If the starter never disengages or the speed never settles.
    """
    time, speed, engaged = (np.asarray(a, float) for a in (time, speed, starter_engaged))
    off = np.flatnonzero(engaged < 0.5)
    if not len(off):
        raise ValueError("phase detection: the starter never disengaged (give the phases explicitly)")
    a_end = float(time[off[0]])
    dt = float(np.median(np.diff(time)))
    n = max(1, int(round(window / dt)))
    kernel = np.ones(n) / n
    mean = np.convolve(speed, kernel, mode="same")
    valid = np.arange(len(time))
    inside = (np.abs(mean - idle_speed) <= tolerance * idle_speed) & (valid >= n // 2) & (valid < len(time) - n // 2)
    outside = np.flatnonzero(~inside & (valid >= n // 2) & (valid < len(time) - n // 2) & (time > a_end))
    if not inside[len(time) - n // 2 - 1]:
        raise ValueError(
            f"phase detection: the speed does not settle within {tolerance:.0%} of idle "
            f"{idle_speed * RAD_S_TO_RPM:.0f} rpm by the end of the run (give the phases explicitly)"
        )
    c_start = float(time[outside[-1] + 1]) if len(outside) else a_end + dt
    c_start = max(c_start, a_end + dt)
    return Phases(a_end, c_start, float(time[-1]))


@dataclass
class PhaseMetrics:
    """Metrics of one phase (see the module docstring); accelerations rad/s^2."""

    name: str
    start: float
    end: float
    primary: float
    secondary: float
    metric: str
    gamma: float
    max_dmf_angle: float
    speed_fluctuation_rpm: tuple[float, float]


@dataclass
class StopMetrics:
    """The engine stop, from the key-off to the end of the run (module docstring).

    Attributes
    ----------
    start, end : float
        s.
    time_to_rest_s : float
        s from the key-off (NaN: not at rest by the end).
    compression_pulses : int
        Top dead centres passed forward after the key-off.
    rocks_back : bool
    rock_back_deg : float
        Largest backward swing from the foremost crank angle, deg.
    rest_angle_deg : float
        Crank angle at the end after the last top dead centre passed, deg.
    max_dmf_angle : float
        rad.
    speed_fluctuation_rpm : (float, float)
        Primary, secondary, rpm.
    """

    start: float
    end: float
    time_to_rest_s: float
    compression_pulses: int
    rocks_back: bool
    rock_back_deg: float
    rest_angle_deg: float
    max_dmf_angle: float
    speed_fluctuation_rpm: tuple[float, float]


@dataclass
class StartupReport:
    """A start-up analysed: phases, metrics and the histories the figures show."""

    phases: Phases
    metrics: dict[str, PhaseMetrics]
    time: np.ndarray
    speed_rpm: dict[str, np.ndarray]
    dmf_angle: np.ndarray
    tracks: dict[str, OrderTrack]
    order: float = 2.0
    extra: dict = field(default_factory=dict)
    title: str = ""
    """The model's title, for the figures."""
    stop: StopMetrics | None = None
    """The engine stop's metrics (None without a key-off)."""

    def paper_metrics(self) -> dict[str, float]:
        """The paper's named values (Tables 3/5/7): a_A1max, ..., gamma_A, gamma_B, gamma_C."""
        a, b, c = (self.metrics[k] for k in "ABC")
        o = f"O{self.order:g}"
        return {
            "a_A1max": a.primary, "a_A2max": a.secondary, "gamma_A": a.gamma,
            f"a_B1max_{o}": b.primary, f"a_B2max_{o}": b.secondary, "gamma_B": b.gamma,
            f"a_C1ave_{o}": c.primary, f"a_C2ave_{o}": c.secondary, "gamma_C": c.gamma,
        }

    def to_dict(self) -> dict[str, Any]:
        phases = asdict(self.phases)
        if phases["key_off"] is None:  # no stop: the start-up's three bounds
            del phases["key_off"]
        out = {
            "phases": phases,
            "phase_list": [list(p) for p in self.phases.as_list()],
            "metrics": {k: asdict(v) for k, v in self.metrics.items()},
            "paper_metrics": self.paper_metrics(),
            **self.extra,
        }
        if self.stop is not None:
            out["stop"] = asdict(self.stop)
        return out

    def stop_line(self) -> str:
        """One line of the stop's metrics (empty without a key-off)."""
        m = self.stop
        if m is None:
            return ""
        rest = (f"at rest {m.time_to_rest_s:.3f} s after the key-off" if math.isfinite(m.time_to_rest_s)
                else f"not at rest (within {REST_SPEED_RPM:g} rpm) by the end of the run")
        back = f"rocks back {m.rock_back_deg:.1f} deg" if m.rocks_back else "no rock-back"
        return (f"stop {m.start:.3f}-{m.end:.3f} s: {rest}, {m.compression_pulses} compression pulses passed, "
                f"{back}, rests {m.rest_angle_deg:.1f} deg after TDC; max DMF angle {m.max_dmf_angle:.4f} rad "
                f"({m.max_dmf_angle / math.pi:.4f}pi), speed p-p prim/sec {m.speed_fluctuation_rpm[0]:.1f} / "
                f"{m.speed_fluctuation_rpm[1]:.1f} rpm")

    def table(self) -> str:
        """Plain-text table of the metrics per phase."""
        rows = [f"{'phase':<6}{'interval [s]':>16}{'metric':>14}{'primary':>11}{'secondary':>11}{'gamma':>8}"
                f"{'max DMF angle [rad]':>22}{'speed p-p prim/sec [rpm]':>26}"]
        for m in self.metrics.values():
            rows.append(
                f"{m.name:<6}{f'{m.start:.3f}-{m.end:.3f}':>16}{m.metric:>14}{m.primary:11.1f}{m.secondary:11.1f}"
                f"{m.gamma:8.3f}{f'{m.max_dmf_angle:.4f} ({m.max_dmf_angle / math.pi:.4f}pi)':>22}"
                f"{f'{m.speed_fluctuation_rpm[0]:.1f} / {m.speed_fluctuation_rpm[1]:.1f}':>26}"
            )
        return "\n".join(rows)

    def plot(self, out_dir: str | Path | None = None, *, title: str | None = None) -> list:
        """Figures like the paper's Figs 7-17: speeds, DMF angle, order amplitude vs time (phases
        A/B/C shaded and lettered, their boundaries labelled), and the order amplitude vs speed
        (the phase boundaries marked on each curve). Each is titled with ``title`` (default: the
        model's, :attr:`title`). Returns the figures; saves PNGs to ``out_dir``."""
        from cpva_mbs.plots.startup import plot_startup  # lazy: plots/ sits above analysis/

        return plot_startup(self, out_dir, title=title)

    def save_json(self, path: str | Path) -> Path:
        from cpva_mbs.core.fileio import write_json  # atomic, strict JSON (NaN as null with a reason)

        return write_json(path, self.to_dict())


def speed_fluctuation(theta: np.ndarray, speed: np.ndarray, samples_per_revolution: int, hop: float = 0.125):
    """Per one-revolution window of a uniform angle grid: (window start index, length,
    peak-to-valley of ``speed`` after removing the chord between the window's ends). The ends
    are one revolution apart, so a ripple periodic in the revolution is untouched and a linear
    run-up trend is removed exactly (a least-squares line would distort the ripple)."""
    starts, length = window_starts(len(theta) - 1, samples_per_revolution, 1.0, hop)
    index = starts[:, None] + np.arange(length + 1)[None, :]
    block = speed[index]
    chord = block[:, :1] + (block[:, -1:] - block[:, :1]) * (np.arange(length + 1) / length)[None, :]
    block = block - chord
    return starts, length, block.max(axis=1) - block.min(axis=1)


def startup_metrics(
    time: np.ndarray,
    reference_angle: np.ndarray,
    primary: tuple[np.ndarray, np.ndarray],
    secondary: tuple[np.ndarray, np.ndarray],
    dmf_angle: np.ndarray,
    phases: Phases,
    *,
    order: float = 2.0,
    samples_per_revolution: int = 256,
    cylinders: int = 4,
) -> StartupReport:
    """The start-up metrics from plain arrays.

    Parameters
    ----------
    time : ndarray
        s.
    reference_angle : ndarray
        Crank angle for order tracking, rad.
    primary, secondary : (speed, acceleration)
        rad/s and rad/s^2 of the DMF primary and secondary.
    dmf_angle : ndarray
        Relative angle, rad.
    phases : Phases
    order : float
        Engine order tracked (2 for a four-cylinder four-stroke).
    cylinders : int
        Cylinder count (top dead centres every 720/n deg), for the stop's metrics.

    With ``phases.key_off`` the A, B and C metrics and the order tracks are those of the run up
    to the key-off, and the report's ``stop`` is :func:`stop_metrics` of the rest (the
    reference angle as the crank angle).
    """
    time = np.asarray(time, float)
    full = (time, np.asarray(reference_angle, float), tuple(np.asarray(a, float) for a in primary),
            tuple(np.asarray(a, float) for a in secondary), np.asarray(dmf_angle, float))
    stop = None
    if phases.key_off is not None:
        stop = stop_metrics(full[0], full[1], full[2][0], full[3][0], full[4], phases.key_off, cylinders=cylinders,
                            samples_per_revolution=samples_per_revolution)
        keep = time <= phases.key_off
        time, reference_angle, dmf_angle = time[keep], full[1][keep], full[4][keep]
        primary, secondary = (tuple(a[keep] for a in side) for side in (full[2], full[3]))
    tracks = {
        side: order_track(time, reference_angle, acc, (order,), samples_per_revolution=samples_per_revolution,
                          label=side, unit="rad/s^2")
        for side, (_, acc) in (("primary", primary), ("secondary", secondary))
    }
    theta, t_grid, (w1, w2) = resample_to_angle(time, reference_angle, [primary[0], secondary[0]], samples_per_revolution)
    fluct = {}
    for side, w in (("primary", w1), ("secondary", w2)):
        starts, length, pp = speed_fluctuation(theta, w, samples_per_revolution)
        fluct[side] = (t_grid[starts + length // 2], pp * RAD_S_TO_RPM)
    metrics = {}
    for name, metric in (("A", "max |accel|"), ("B", f"max O{order:g}"), ("C", f"mean O{order:g}")):
        lo, hi = phases.bounds(name)
        in_time = (time >= lo) & ((time < hi) if name != "C" else (time <= hi))
        values = []
        for side, (_, acc) in (("primary", primary), ("secondary", secondary)):
            if name == "A":
                values.append(float(np.abs(np.asarray(acc)[in_time]).max()))
            else:
                track = tracks[side]
                sel = (track.time >= lo) & (track.time <= hi)
                amp = track.order(order)[sel]
                if not len(amp):
                    raise ValueError(f"phase {name} ({lo:.3f}-{hi:.3f} s) holds no complete order-tracking window")
                values.append(float(amp.max() if name == "B" else amp.mean()))
        pp = []
        for side in ("primary", "secondary"):
            centre, values_pp = fluct[side]
            sel = (centre >= lo) & (centre <= hi)
            pp.append(float(values_pp[sel].max()) if sel.any() else float("nan"))
        gamma = (values[0] - values[1]) / values[0] if values[0] else float("nan")
        metrics[name] = PhaseMetrics(name, lo, hi, values[0], values[1], metric, gamma,
                                     float(np.abs(np.asarray(dmf_angle)[in_time]).max()), (pp[0], pp[1]))
    return StartupReport(
        phases, metrics, full[0],
        {"primary": full[2][0] * RAD_S_TO_RPM, "secondary": full[3][0] * RAD_S_TO_RPM},
        full[4], tracks, order, stop=stop,
    )


def stop_metrics(time: np.ndarray, crank_angle: np.ndarray, primary_speed: np.ndarray, secondary_speed: np.ndarray,
                 dmf_angle: np.ndarray, key_off: float, *, cylinders: int = 4,
                 samples_per_revolution: int = 256) -> StopMetrics:
    """The engine stop's metrics (module docstring) from plain arrays.

    Parameters
    ----------
    time : ndarray
        s.
    crank_angle : ndarray
        rad, 0 at cylinder 1's firing top dead centre.
    primary_speed, secondary_speed : ndarray
        rad/s; the primary's is the crank's.
    dmf_angle : ndarray
        rad.
    key_off : float
        s; the stop runs from it to the end of the arrays.
    cylinders : int
        Top dead centres every 4 pi / ``cylinders`` rad of crank angle.

    Raises
    ------
    ValueError
        Fewer than two samples from the key-off on.
    """
    time = np.asarray(time, float)
    sel = time >= key_off
    if sel.sum() < 2:
        raise ValueError(f"stop metrics: the run holds fewer than two samples from the key-off at {key_off:g} s")
    t, angle, w1, w2 = (np.asarray(a, float)[sel] for a in (time, crank_angle, primary_speed, secondary_speed))
    interval = 4.0 * math.pi / cylinders
    foremost = np.maximum.accumulate(angle)
    pulses = int(np.floor(foremost[-1] / interval + 1e-12) - np.floor(angle[0] / interval + 1e-12))
    back = math.degrees(float((foremost - angle).max()))
    moving = np.flatnonzero(np.abs(w1) > REST_SPEED_RPM / RAD_S_TO_RPM)
    if not len(moving):
        rest = 0.0
    elif moving[-1] == len(t) - 1:
        rest = float("nan")
    else:
        rest = float(t[moving[-1] + 1] - key_off)
    rest_angle = math.degrees(float(angle[-1] - interval * np.floor(foremost[-1] / interval + 1e-12)))
    pp = [float("nan"), float("nan")]
    if foremost[-1] - angle[0] > 2.0 * math.pi * (1.0 + 1.0 / samples_per_revolution):
        theta, _, speeds = resample_to_angle(t, angle, [w1, w2], samples_per_revolution)
        for k, w in enumerate(speeds):
            _, _, values = speed_fluctuation(theta, w, samples_per_revolution)
            pp[k] = float(values.max()) * RAD_S_TO_RPM if len(values) else float("nan")
    return StopMetrics(float(key_off), float(t[-1]), rest, pulses, back > ROCK_BACK_MIN_DEG, back, rest_angle,
                       float(np.abs(np.asarray(dmf_angle, float)[sel]).max()), (pp[0], pp[1]))


def result_key_off(result) -> float | None:
    """The key-off time (s) of a driveline :class:`~cpva_mbs.run.results.Result` (its model's
    ``[rotor.stop] key_off_time``), or None without one, without a model, or when the run ends
    before it."""
    key_off = result.model.rotor.key_off() if result.model is not None else None
    if key_off is None or not float(key_off) < float(result.time[-1]):
        return None
    return float(key_off)


def result_cylinders(result) -> int:
    """The cylinder count of a driveline result's engine (4 without a model or an engine)."""
    cylinders = result.model.rotor.engine_cylinders() if result.model is not None else None
    return cylinders if cylinders is not None else 4


def detect_result_phases(result, *, tolerance: float = 0.01) -> Phases:
    """:func:`detect_phases` of a start-up :class:`~cpva_mbs.run.results.Result`: the starter
    state, the DMF primary's speed and the idle target (``meta["speed"]``, rad/s), on the run
    up to the key-off (:func:`result_key_off`), which the phases then carry.

    Raises
    ------
    ValueError
        Without a starter state, or if the starter never disengages or the speed never settles
        (before the key-off).
    """
    engaged = result.extra.get("state:starter_engaged")
    if engaged is None:
        raise ValueError("phase detection needs the starter state: this run has no starter (give the phases)")
    idle = float(result.meta.get("speed", np.nan))
    key_off = result_key_off(result)
    keep = slice(None) if key_off is None else result.time <= key_off
    found = detect_phases(result.time[keep], result.channel("primary", 1)[keep], np.asarray(engaged)[keep], idle,
                          tolerance=tolerance)
    return replace(found, end=float(result.time[-1]), key_off=key_off) if key_off is not None else found


def startup_phases(result, phases: Phases | None = None) -> list[tuple[str, float, float]]:
    """The phases of a start-up result as data: ``[("start", 0, c_start), ("idle", c_start,
    c_end)]`` and, after a key-off, ``("stop", key_off, end)`` (s; :meth:`Phases.as_list`).

    ``phases`` (optional) gives the bounds; default: the model file's ``[analysis] phases``
    when the result's model has them, else detected (:func:`detect_result_phases`). The
    key-off comes from the result (:func:`result_key_off`).

    Raises
    ------
    ValueError
        When the phases are to be detected and detection fails.
    """
    return _result_phases(result, phases).as_list()


def _result_phases(result, phases: Phases | None) -> Phases:
    """``phases`` (or the model file's, or the detected ones) with the result's key-off."""
    end = float(result.time[-1])
    if phases is None:
        bounds = result.model.analysis.phases if result.model is not None else None
        if bounds is not None:
            phases = Phases(float(bounds[0]), float(bounds[1]), end, detected=False)
        else:
            phases = detect_result_phases(result)
    return phases.with_key_off(result_key_off(result))


def analyse_startup(result, *, phases: Phases | None = None, order: float = 2.0, settle_tolerance: float = 0.01) -> StartupReport:
    """:func:`startup_metrics` of a start-up :class:`~cpva_mbs.run.results.Result` of a
    ``driveline`` model (channels ``primary``, ``rotor``, ``dmf_angle``; the starter state),
    with phases detected unless given; a result with a key-off (:func:`result_key_off`) gets
    its stop phase (given phases without one gain it)."""
    time = result.time
    speed1 = result.channel("primary", 1)
    if phases is None:
        phases = detect_result_phases(result, tolerance=settle_tolerance)
    phases = phases.with_key_off(result_key_off(result)) if phases.key_off is None else phases
    report = startup_metrics(
        time, result.channel("primary"),
        (speed1, result.channel("primary", 2)),
        (result.channel("rotor", 1), result.channel("rotor", 2)),
        result.channel("dmf_angle"), phases, order=order, cylinders=result_cylinders(result),
    )
    report.title = str(result.meta.get("title", ""))
    return report
