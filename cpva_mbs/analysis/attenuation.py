"""Attenuation of the rotor's angular acceleration by the absorbers (the paper's eq. 9)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cpva_mbs.analysis.spectrum import Spectrum, order_key, spectrum
from cpva_mbs.run.results import Result
from cpva_mbs.core.options import BINS
from cpva_mbs.core.signals import (LEAKAGE_TOLERANCE, SPEED_WARNING_FRACTION, angle_window_samples,
                              leakage_bound, reference_channel)
from cpva_mbs.core.units import RAD_S_TO_RPM

SWING_LIMIT_RAD = math.pi / 2
"""Largest swing (rad) the attenuation analysis accepts without a warning: beyond +-90 deg a
pendulum is past the peak of its centrifugal restoring torque (a point mass: m r' rho Omega^2
sin(phi)) and close to turning over its pivot; a pendulum beyond +-180 deg has turned over
(it whirls), and its %Att and swing describe no absorber. Real CPVAs stop far earlier on their
end stops (trapezoidal and roller-slot runs fail when a pendulum leaves its swing range)."""
RAMP_MARK = "window inside the ramp"
"""How a %Att whose steady window starts inside the excitation ramp is marked."""


def _follows_angle(result: Result) -> bool:
    """Whether the excitation of ``result``'s model follows the excited rotor's angle
    (:attr:`Model.follows_angle`); False for a result without a model."""
    return result.model is not None and result.model.follows_angle


def marked_percent(value, window_inside_ramp=False, *, digits: int = 2, unit: str = " %") -> str:
    """A %Att as every table and report shows it: ``"86.80 % (window inside the ramp)"`` when
    the window started inside the ramp, ``"undefined"`` for None or NaN (zero excitation)."""
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        return "undefined"
    return f"{value:.{digits}f}{unit}" + (f" ({RAMP_MARK})" if window_inside_ramp else "")


@dataclass
class OrderAttenuation:
    """Rotor acceleration amplitude at one excitation order with and without absorbers
    (rad/s^2) and the order-wise attenuation ``100 (1 - with/without)`` (%)."""

    order: float
    with_absorbers: float
    without_absorbers: float

    @property
    def percent(self) -> float:
        """%; NaN when the amplitude without absorbers is 0 (see :attr:`reason`)."""
        if not self.without_absorbers > 0:
            return float("nan")
        return 100.0 * (1.0 - self.with_absorbers / self.without_absorbers)

    @property
    def reason(self) -> str | None:
        """Why :attr:`percent` is undefined (None when it is defined)."""
        if self.without_absorbers > 0:
            return None
        return (f"the rotor acceleration without absorbers is {self.without_absorbers:g} rad/s^2 at order "
                f"{order_key(self.order)}: the attenuation divides by zero (no excitation at this order?)")


@dataclass
class Attenuation:
    """How much the absorbers reduce the rotor's angular acceleration.

    Attributes
    ----------
    percent : float
        The paper's index %Att = (sum A_without - sum A_with) / sum A_without * 100 over the
        band, %.
    band : (float, float)
        Orders included: (0, band_max_order].
    bins : str
        ``"harmonics"``: only the multiples of the base order; ``"all"``: every line.
    orders : list of OrderAttenuation
        One entry per excitation order.
    harmonic_orders, harmonic_with, harmonic_without : ndarray
        All multiples of the base order in the band and their amplitudes (rad/s^2).
    spectrum_with, spectrum_without : Spectrum
    time, acceleration_with, acceleration_without : ndarray
        Rotor acceleration histories (s, rad/s^2), kept for the time-history plot.
    max_swing_rad : float
        Largest |swing| of any pendulum over the steady window, rad.
    max_swing_total_rad : float
        Largest |swing| over the whole run (ramp included), rad.
    percent_reason : str or None
        Why ``percent`` is undefined (NaN): the band holds no acceleration without absorbers
        (zero excitation); None when it is defined.
    ramp_time : float or None
        The excitation ramp's duration, s (None when the result does not say).
    window_inside_ramp : bool or None
        True when the steady window starts inside the ramp, where the response is still a
        transient: ``percent`` is then marked (:data:`RAMP_MARK`) wherever it is shown.
    turns_over_pivot : int
        Largest number of times any pendulum turned over its pivot (|swing| past pi, 3 pi, ...).
    swing_warning : str or None
        Set when a pendulum turned over or swung beyond :data:`SWING_LIMIT_RAD`: ``percent``
        then describes no working absorber.
    reference : {"time", "angle"}
        Where the lines were read: ``"time"``, at the nominal speed's frequencies; ``"angle"``,
        in the rotor's own angle (order tracking), chosen when the excitation follows the
        angle and the window's speed departs from the nominal by more than
        ``leakage_bound``.
    speed_nominal_rpm, mean_speed_rpm, speed_drift_rpm : float
        The nominal speed, the analysed window's mean speed of the run with absorbers and
        its change over the window, rpm.
    baseline_mean_speed_rpm, baseline_speed_drift_rpm : float
        The same for the baseline, rpm.
    speed_departure : float
        Largest relative departure of the speed from the nominal over the nominal-time
        window of either run, ``|mean / nominal - 1| + |drift| / (2 nominal)``.
    leakage_bound : float
        The departure below which the nominal lines are within
        :data:`~cpva_mbs.core.signals.LEAKAGE_TOLERANCE` (:func:`cpva_mbs.core.signals.leakage_bound`).
    speed_warning : str or None
        Set when either run's mean speed departs from the nominal by more than
        :data:`~cpva_mbs.core.signals.SPEED_WARNING_FRACTION`.
    swing_limits : dict of str to float or None
        Each absorber group's own swing limit by its label (``"trapezoidal[0]"``:
        ``Result.meta["swing_limits"]``, :meth:`AbsorberGroup.swing_limit`): rad, m of arc
        length for roller-path groups; None where nothing stops the swing.
    swing_units : dict of str to str
        Each absorber group's swing unit by its label (``AbsorberGroup.swing_unit``: ``"rad"``,
        ``"m"`` for the arc length of a roller path), from the result's model.
    """

    percent: float
    band: tuple[float, float]
    bins: str
    orders: list[OrderAttenuation]
    harmonic_orders: np.ndarray
    harmonic_with: np.ndarray
    harmonic_without: np.ndarray
    spectrum_with: Spectrum
    spectrum_without: Spectrum
    time: np.ndarray = field(repr=False)
    acceleration_with: np.ndarray = field(repr=False)
    time_without: np.ndarray = field(repr=False)
    acceleration_without: np.ndarray = field(repr=False)
    max_swing_rad: float = float("nan")
    max_swing_total_rad: float = float("nan")
    title: str = ""
    percent_reason: str | None = None
    ramp_time: float | None = None
    window_inside_ramp: bool | None = None
    turns_over_pivot: int = 0
    swing_warning: str | None = None
    reference: str = "time"
    speed_nominal_rpm: float = float("nan")
    mean_speed_rpm: float = float("nan")
    speed_drift_rpm: float = float("nan")
    baseline_mean_speed_rpm: float = float("nan")
    baseline_speed_drift_rpm: float = float("nan")
    speed_departure: float = float("nan")
    leakage_bound: float = float("nan")
    speed_warning: str | None = None
    swing_limits: dict = field(default_factory=dict)
    swing_units: dict = field(default_factory=dict)

    def _arc_length(self, group: str) -> bool:
        """Whether group ``group``'s swing coordinate is an arc length (m), not an angle (a
        roller path, whose limit ``max_travel`` is no ``swing_limit_rad``)."""
        return self.swing_units.get(group) == "m"

    @property
    def swing_limit(self) -> float | None:
        """The smallest of the groups' own swing limits whose swing is an angle, rad
        (:attr:`swing_limits`); None when none has one (a point mass has no end stop)."""
        found = [float(v) for k, v in self.swing_limits.items()
                 if v is not None and not self._arc_length(k)]
        return min(found) if found else None

    def percent_text(self, digits: int = 2) -> str:
        """%Att as shown in tables and titles: ``"86.80 % (window inside the ramp)"``, or
        ``"undefined"`` (see :attr:`percent_reason`)."""
        return marked_percent(self.percent, self.window_inside_ramp, digits=digits)

    def order_amplitudes(self) -> dict[str, dict[str, float]]:
        """``{"1": {"with": .., "without": .., "attenuation_percent": ..}, ...}`` (rad/s^2, %)."""
        out = {}
        for o in self.orders:
            entry = {"with": o.with_absorbers, "without": o.without_absorbers,
                     "attenuation_percent": o.percent if math.isfinite(o.percent) else None}
            if o.reason is not None:
                entry["reason"] = o.reason
            out[order_key(o.order)] = entry
        return out

    def to_dict(self) -> dict:
        """JSON-ready summary (strict JSON: an undefined value is null with a ``reason``)."""
        t0, t1 = self.spectrum_with.window
        defined = math.isfinite(self.percent)
        out = {
            "attenuation_percent": self.percent if defined else None,
            "order_amplitudes": self.order_amplitudes(),
            "band_orders": list(self.band),
            "bins": self.bins,
            "window_s": [t0, t1],
            "window_periods": self.spectrum_with.periods,
            "harmonics": {
                order_key(o): {"with": float(w), "without": float(wo)}
                for o, w, wo in zip(self.harmonic_orders, self.harmonic_with, self.harmonic_without)
            },
            "max_swing_rad": self.max_swing_rad,
            "max_swing_total_rad": self.max_swing_total_rad,
            "window_inside_ramp": self.window_inside_ramp,
            "ramp_time_s": self.ramp_time,
            "swing_limit_rad": self.swing_limit,
            "swing_limits_rad": {k: v for k, v in self.swing_limits.items() if not self._arc_length(k)},
            "swing_warning_level_rad": SWING_LIMIT_RAD,
            "turns_over_pivot": self.turns_over_pivot,
            "swing_warning": self.swing_warning,
            "analysis_reference": self.reference,
            "speed_nominal_rpm": self.speed_nominal_rpm,
            "mean_speed_rpm": self.mean_speed_rpm,
            "speed_drift_rpm": self.speed_drift_rpm,
            "baseline_mean_speed_rpm": self.baseline_mean_speed_rpm,
            "baseline_speed_drift_rpm": self.baseline_speed_drift_rpm,
            "speed_departure": self.speed_departure,
            "leakage_bound": self.leakage_bound,
            "speed_warning": self.speed_warning,
        }
        if not defined:
            out["attenuation_percent_reason"] = self.percent_reason or "undefined"
        if self.swing_limit is None:
            out["swing_limit_reason"] = ("no absorber group has a swing limit (a point mass has no end stop); "
                                         "a swing beyond swing_warning_level_rad is warned about")
        arc = {k: v for k, v in self.swing_limits.items() if self._arc_length(k)}
        if arc:
            out["swing_limits_m"] = arc  # roller-path groups: the swing is an arc length
        return out

    def table(self) -> str:
        """A readable text table: every harmonic of the base order in the band (the lines
        eq. 9 sums), the excitation orders with their order-wise attenuation."""
        t0, t1 = self.spectrum_with.window
        where = "of the rotor's angle (order tracking)" if self.reference == "angle" else "at the nominal speed"
        lines = [
            f"{self.title}",
            f"steady window {t0:.3f}-{t1:.3f} s ({self.spectrum_with.periods} base periods {where}), "
            f"band orders (0, {self.band[1]:g}], bins: {self.bins}, mean speed {self.mean_speed_rpm:.2f} rpm "
            f"(nominal {self.speed_nominal_rpm:.2f}, drift {self.speed_drift_rpm:+.3g} rpm over the window; baseline "
            f"{self.baseline_mean_speed_rpm:.2f} rpm, drift {self.baseline_speed_drift_rpm:+.3g} rpm)",
            f"{'order':>7} {'without [rad/s^2]':>18} {'with [rad/s^2]':>15} {'attenuation':>12}",
        ]
        rows = {round(float(o), 9): (float(o), float(wo), float(w), None)
                for o, w, wo in zip(self.harmonic_orders, self.harmonic_with, self.harmonic_without)}
        for o in self.orders:
            rows[round(o.order, 9)] = (o.order, o.without_absorbers, o.with_absorbers, o.percent)
        for _, (order, without, with_, percent) in sorted(rows.items()):
            tail = ("   (harmonic)" if percent is None else
                    f"{percent:11.2f}%" if math.isfinite(percent) else "   undefined")
            lines.append(f"{order_key(order):>7} {without:18.4f} {with_:15.4f} {tail}")
        limit = self.swing_limit
        margin = (f" (swing limit {limit:.4f} rad: {100.0 * self.max_swing_rad / limit:.0f} % of it)"
                  if limit is not None and limit > 0 else "")
        lines.append(f"%Att (eq. 9) = {self.percent_text()}   max swing (steady) = {self.max_swing_rad:.4f} rad{margin}")
        if self.percent_reason and not math.isfinite(self.percent):
            lines.append(f"%Att undefined: {self.percent_reason}")
        if self.window_inside_ramp:
            lines.append(f"note: the steady window starts at {t0:.3f} s, inside the excitation ramp (0-{self.ramp_time:g} s): "
                         "the response is still a transient and %Att is not comparable with a steady-state value")
        if self.swing_warning:
            lines.append(f"warning: {self.swing_warning}")
        if self.speed_warning:
            lines.append(f"warning: {self.speed_warning}")
        return "\n".join(lines)

    def plot(self, *, max_order: float | None = None, zoom_periods: int | None = None):
        """Figure in the style of the paper's Figs 13-18, with and without absorbers: the rotor
        acceleration's per-period envelope over the whole run (steady window shaded, end of
        the excitation ramp marked), the
        actual curves over the last ``zoom_periods`` excitation base periods (default 4), and
        the spectrum over the window against engine order (Hz on top; markers: the band's
        harmonics that eq. 9 sums). Returns the matplotlib figure."""
        from cpva_mbs.plots.attenuation import plot_attenuation  # lazy: plots/ sits above analysis/

        return plot_attenuation(self, max_order=max_order, zoom_periods=zoom_periods)


def attenuation(
    with_absorbers: Result,
    without_absorbers: Result,
    *,
    steady_from: float | None = None,
    band_max_order: float | None = None,
    bins: str | None = None,
    reference: str | None = None,
) -> Attenuation:
    """Compare the rotor acceleration of a run with absorbers against its baseline.

    Both results must come from the same excitation; the window (``steady_from``, s), band
    and bins default to the with-absorbers model's analysis settings.

    Where the lines are read (``reference``; None: chosen as follows). The spectrum is taken
    over whole base periods at the nominal speed Omega0 (``"time"``) unless the excitation
    follows the rotor's angle (``[excitation] reference = "angle"``, a driveline's engine)
    and the speed over that window departs from Omega0 by more than the leakage bound: then
    both runs are resampled onto the angle of the excited body and their lines read over
    the same number of whole base periods of that angle (``"angle"``, order tracking). The
    departure is ``|Omega_mean / Omega0 - 1| + |drift| / (2 Omega0)`` (the largest of a
    linear trend), of either run; the bound is :func:`cpva_mbs.core.signals.leakage_bound` for
    the band's top order and the window's revolutions: an order-n line is ``n eps N`` bins
    off after N revolutions at the relative departure eps, and the rectangular window then
    reads it with the gain ``sinc(n eps N) = 1 - (pi n eps N)^2 / 6``; the bound keeps this
    within :data:`~cpva_mbs.core.signals.LEAKAGE_TOLERANCE` (1e-3): ``eps <= sqrt(6e-3) / (pi n
    N)``; with ``bins = "all"`` the sum over all lines collects the side lobes too,
    ``eps <= 1e-3 / (2 (ln lines + 1) n N)``. A time-referenced excitation stays at the
    nominal frequencies whatever the speed does, so its lines are those of ``"time"``.
    """
    meta = with_absorbers.meta
    if [float(o) for o in meta.get("excitation_orders", [])] != [
        float(o) for o in without_absorbers.meta.get("excitation_orders", [])
    ]:
        raise ValueError("the two results have different excitation orders; they cannot be compared")
    orders = [float(o) for o in meta.get("excitation_orders", [])]
    if not orders:
        raise ValueError("the model has no excitation: attenuation is undefined")
    start = steady_from if steady_from is not None else meta["steady_from"]
    band = band_max_order if band_max_order is not None else meta["band_max_order"]
    bins = bins or meta.get("bins", "harmonics")
    if bins not in BINS:
        raise ValueError(f"bins must be {' or '.join(map(repr, BINS))}, got {bins!r}")
    s_with = spectrum(with_absorbers, steady_from=start, label="with absorbers")
    s_without = spectrum(without_absorbers, steady_from=start, label="without absorbers")
    if s_with.periods != s_without.periods or not np.isclose(s_with.window[1], s_without.window[1]):
        raise ValueError("the two results have different end times; simulate both for the same time")
    nominal = float(meta["speed"])
    departure = max(abs(s.mean_speed / nominal - 1.0) + abs(s.speed_drift) / (2.0 * nominal)
                    for s in (s_with, s_without))
    lines = int(np.count_nonzero((s_with.order > 0) & (s_with.order <= band + 1e-9))) if bins == "all" else None
    bound = leakage_bound(band, s_with.periods / s_with.base_order, lines=lines, tolerance=LEAKAGE_TOLERANCE)
    if reference is None:
        reference = "angle" if _follows_angle(with_absorbers) and departure > bound else "time"
    if reference == "angle":
        periods = min(_angle_periods(r, start, s_with.base_order) for r in (with_absorbers, without_absorbers))
        s_with = spectrum(with_absorbers, steady_from=start, label="with absorbers", reference="angle",
                          periods=periods)
        s_without = spectrum(without_absorbers, steady_from=start, label="without absorbers", reference="angle",
                             periods=periods)
    elif reference != "time":
        raise ValueError(f"reference must be 'time' or 'angle', got {reference!r}")
    h_orders, h_with = s_with.harmonics(band)
    _, h_without = s_without.harmonics(band)
    if bins == "harmonics":
        total_with, total_without = h_with.sum(), h_without.sum()
    else:
        mask = (s_with.order > 0) & (s_with.order <= band + 1e-9)
        total_with, total_without = s_with.amplitude[mask].sum(), s_without.amplitude[mask].sum()
    reason = None
    if total_without > 0:
        percent = 100.0 * (total_without - total_with) / total_without
    else:  # no acceleration without absorbers in the band (zero excitation): 0/0
        percent = float("nan")
        reason = (f"the rotor acceleration without absorbers sums to {total_without:g} rad/s^2 over the band (0, "
                  f"{band:g}]: the index divides by zero (zero excitation torque?)")
    per_order = [
        OrderAttenuation(o, s_with.amplitude_at_order(o), s_without.amplitude_at_order(o)) for o in orders
    ]
    swing = with_absorbers.swing
    steady = with_absorbers.time >= s_with.window[0]
    max_swing = float(np.abs(swing[steady]).max()) if swing.size else 0.0
    max_total = float(np.abs(swing).max()) if swing.size else 0.0
    turns, warning = _swing_check(with_absorbers, swing)
    model = with_absorbers.model
    ramp = float(model.excitation.ramp_time) if model is not None else None
    return Attenuation(
        percent=float(percent),
        band=(0.0, float(band)),
        bins=bins,
        orders=per_order,
        harmonic_orders=h_orders,
        harmonic_with=h_with,
        harmonic_without=h_without,
        spectrum_with=s_with,
        spectrum_without=s_without,
        time=with_absorbers.time,
        acceleration_with=with_absorbers.rotor_acceleration,
        time_without=without_absorbers.time,
        acceleration_without=without_absorbers.rotor_acceleration,
        max_swing_rad=max_swing,
        max_swing_total_rad=max_total,
        title=meta.get("title", ""),
        percent_reason=reason,
        ramp_time=ramp,
        window_inside_ramp=None if ramp is None else bool(ramp > 0 and s_with.window[0] < ramp - 1e-9),
        turns_over_pivot=turns,
        swing_warning=warning,
        reference=reference,
        speed_nominal_rpm=nominal * RAD_S_TO_RPM,
        mean_speed_rpm=s_with.mean_speed * RAD_S_TO_RPM,
        speed_drift_rpm=s_with.speed_drift * RAD_S_TO_RPM,
        baseline_mean_speed_rpm=s_without.mean_speed * RAD_S_TO_RPM,
        baseline_speed_drift_rpm=s_without.speed_drift * RAD_S_TO_RPM,
        speed_departure=float(departure),
        leakage_bound=float(bound),
        speed_warning=_speed_warning(with_absorbers, nominal, s_with, s_without, reference),
        swing_limits=dict(meta.get("swing_limits") or {}),
        swing_units=_swing_units(with_absorbers),
    )


def _swing_units(result: Result) -> dict[str, str]:
    """The swing unit of each absorber group of ``result``'s model, by its label; empty
    without a model."""
    model = result.model
    if model is None:
        return {}
    return {model.group_label(g): group.swing_unit for g, group in enumerate(model.absorbers)}


def _angle_periods(result: Result, start: float, base: float) -> int:
    """Whole base periods of the excited body's angle from ``start`` (s) to the run's end."""
    _, _, count, _ = angle_window_samples(result.time, result.channel(reference_channel(result.channels), 0),
                                          result.time, speed=float(result.meta["speed"]), base=base,
                                          steady_from=start)
    return count


def _speed_warning(result: Result, nominal: float, s_with: Spectrum, s_without: Spectrum,
                   reference: str) -> str | None:
    """A warning when either run's mean speed over its window departs from the nominal one by
    more than :data:`~cpva_mbs.core.signals.SPEED_WARNING_FRACTION`, saying how the lines were read
    and what would hold the speed; None otherwise."""
    runs = [(name, s.mean_speed) for name, s in (("with absorbers", s_with), ("baseline", s_without))]
    off = [(name, mean) for name, mean in runs if abs(mean / nominal - 1.0) > SPEED_WARNING_FRACTION]
    if not off:
        return None
    rpm = RAD_S_TO_RPM
    told = ", ".join(f"{mean * rpm:.2f} rpm {name} ({100.0 * (mean / nominal - 1.0):+.2f} %)" for name, mean in off)
    head = (f"the mean speed over the window departs from the nominal {nominal * rpm:.2f} rpm by more than "
            f"{100.0 * SPEED_WARNING_FRACTION:g} %: {told}")
    model = result.model
    if reference == "angle":
        how = ("the orders were read in the rotor's angle (order tracking), so they are the response at the mean "
               "speed, not at the nominal one")
    elif _follows_angle(result):
        how = "the nominal lines are still within the leakage bound"
    else:
        how = ("the time-referenced excitation stays at the nominal frequencies, so the absorbers see the orders "
               "shifted by the speed's departure (tuned in orders, they are detuned by it)")
    if model is not None and (model.drive is not None or model.run_up is not None):
        fix = ("the [drive] or [run_up] in this model sets the mean speed: choose its balance speed (mean_torque / "
               "drag) or its held rpm at the nominal one to analyse that operating point")
    else:
        fix = ("a free rotor has no speed control (damping and an angle-referenced torque, which does no net work "
               "over a revolution, move its mean speed): a [drive] whose mean torque balances the losses at the "
               "nominal speed (mean_torque = drag x nominal speed when its drag is the only loss) holds the mean "
               "speed there after its time constant J / drag, and a held speed ([run_up] with start_rpm = end_rpm) "
               "holds it at once (docs/model-files.md)")
    return f"{head}; {how}; {fix}"


def _swing_check(result: Result, swing: np.ndarray) -> tuple[int, str | None]:
    """``(turns over the pivot, warning)`` of the pendula of ``result``: the most turns of any
    pendulum (|swing| past pi, 3 pi, ...) and a warning when one turned over or swung beyond
    :data:`SWING_LIMIT_RAD` (None otherwise), naming the pendulum, the swing and the time."""
    if not swing.size:
        return 0, None
    peaks = np.abs(swing).max(axis=0)
    k = int(np.argmax(peaks))
    peak = float(peaks[k])
    names = result.pendulum_labels
    name = names[k] if k < len(names) else f"pendulum {k}"
    when = float(result.time[int(np.argmax(np.abs(swing[:, k])))])
    turns = int((peak + math.pi) // (2.0 * math.pi)) if math.isfinite(peak) else 0
    if turns > 0:
        return turns, (f"pendulum {name} turned over its pivot {turns} time(s) (|swing| up to {peak:.4g} rad, at "
                       f"t = {when:.4g} s): it whirls instead of absorbing, so %Att and the swing describe no working "
                       "absorber (too much torque for its mass, or mistuned)")
    if peak > SWING_LIMIT_RAD:
        return 0, (f"pendulum {name} swung to {peak:.4g} rad at t = {when:.4g} s, beyond the +-{SWING_LIMIT_RAD:.4g} rad "
                   "(90 deg) limit of this analysis: near turning over, far outside any real absorber's travel")
    return 0, None
