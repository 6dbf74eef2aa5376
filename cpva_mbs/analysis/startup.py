"""Engine start-up analysis: phases A/B/C and the start-up paper's metrics.

Phases (docs/theory.md §7): A driven by the starter (from t = 0 to the starter's disengagement),
B transition (run-up through the DMF resonance), C idle (from the time the cycle-mean speed
settles for good). Detected from the run's ``starter_engaged`` state and its speed, or given.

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

The paper's Table 2 speed fluctuations (about 9 rpm at idle next to a 2nd-order primary
acceleration of ~1150 rad/s^2, i.e. ~124 rpm peak-to-valley on the primary) are those of the
secondary (gearbox-input) side; the report gives both.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cpva_mbs.analysis.orders import OrderTrack, order_track, resample_to_angle, window_starts
from cpva_mbs.core.units import RAD_S_TO_RPM



@dataclass(frozen=True)
class Phases:
    """Phase boundaries, s: A = [0, a_end), B = [a_end, c_start), C = [c_start, end]."""

    a_end: float
    c_start: float
    end: float
    detected: bool = True

    def __post_init__(self) -> None:
        if not 0.0 < self.a_end < self.c_start < self.end:
            raise ValueError(
                f"phases: expected 0 < a_end < c_start < end, got a_end={self.a_end}, c_start={self.c_start}, end={self.end}"
            )

    def bounds(self, name: str) -> tuple[float, float]:
        return {"A": (0.0, self.a_end), "B": (self.a_end, self.c_start), "C": (self.c_start, self.end)}[name]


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
        return {
            "phases": asdict(self.phases),
            "metrics": {k: asdict(v) for k, v in self.metrics.items()},
            "paper_metrics": self.paper_metrics(),
            **self.extra,
        }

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
    """
    time = np.asarray(time, float)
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
        phases, metrics, time,
        {"primary": np.asarray(primary[0]) * RAD_S_TO_RPM, "secondary": np.asarray(secondary[0]) * RAD_S_TO_RPM},
        np.asarray(dmf_angle, float), tracks, order,
    )


def detect_result_phases(result, *, tolerance: float = 0.01) -> Phases:
    """:func:`detect_phases` of a start-up :class:`~cpva_mbs.run.results.Result`: the starter
    state, the DMF primary's speed and the idle target (``meta["speed"]``, rad/s).

    Raises
    ------
    ValueError
        Without a starter state, or if the starter never disengages or the speed never settles.
    """
    engaged = result.extra.get("state:starter_engaged")
    if engaged is None:
        raise ValueError("phase detection needs the starter state: this run has no starter (give the phases)")
    idle = float(result.meta.get("speed", np.nan))
    return detect_phases(result.time, result.channel("primary", 1), engaged, idle, tolerance=tolerance)


def analyse_startup(result, *, phases: Phases | None = None, order: float = 2.0, settle_tolerance: float = 0.01) -> StartupReport:
    """:func:`startup_metrics` of a start-up :class:`~cpva_mbs.run.results.Result` of a
    ``driveline`` model (channels ``primary``, ``rotor``, ``dmf_angle``; the starter state),
    with phases detected unless given."""
    time = result.time
    speed1 = result.channel("primary", 1)
    if phases is None:
        phases = detect_result_phases(result, tolerance=settle_tolerance)
    report = startup_metrics(
        time, result.channel("primary"),
        (speed1, result.channel("primary", 2)),
        (result.channel("rotor", 1), result.channel("rotor", 2)),
        result.channel("dmf_angle"), phases, order=order,
    )
    report.title = str(result.meta.get("title", ""))
    return report
