"""Spread between identical pendula: do they move in unison (docs/theory.md §11)?

Identical pendula driven by the same rotor have the same steady response (the *unison*
response) only while that response is stable against motions in which the pendula differ;
beyond a critical torque a perturbation that leaves the rotor alone (the pendula's deviations
sum to zero) can grow and the pendula split into a *non-unison* response. This module
measures it on a result: for every pendulum the complex amplitude of its swing at each
excitation order over the model's steady window, relative to the mean amplitude of the
pendula of the same design (amplitude ratio and phase difference), the largest spread, and a
flag.

Only results that simulate every pendulum can show it (a morphology that runs synchronous
pendula as one representative has one swing channel per group). Identical pendula started
identically stay identical to round-off whatever their stability: to test it, perturb the
start (separate ``count = 1`` groups at their angles with slightly different
``initial_swing``, as ``models/robust_design/pm_unison_*.toml`` do).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from cpva_mbs.run.results import Result
from cpva_mbs.core.signals import base_order, order_key, window_samples

AMPLITUDE_TOLERANCE = 0.05
"""Largest |ratio - 1| (amplitude of a pendulum over the mean amplitude of its design, at an
excitation order) of pendula in unison. A perturbation of the unison response that decays
leaves a spread far below it (1e-4 to 1e-3 after the start perturbations of the robust_design
models, 1e-15 without one); a growing one passes it within a few of its growth times and then
saturates at tens of per cent (the pendula split into a different response), so the flag does
not depend much on the value."""

PHASE_TOLERANCE_DEG = 5.0
"""Largest |phase difference| (deg) from the mean of its design of a pendulum in unison: the
phase counterpart of :data:`AMPLITUDE_TOLERANCE` (5 deg ~ 0.09 rad, a relative difference of
the complex amplitude like 5 % in size)."""

# fields of an [[absorbers]] table that place or start a pendulum without changing its design
_PLACEMENT_FIELDS = ("count", "angle_offset_deg", "initial_swing")


def _finite(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _design_keys(result: Result, labels: list[str], by: str) -> list[str]:
    """The design each pendulum belongs to (``Result.pendula``): its group's table without the
    placement fields (``by="design"``) or its morphology; a label that is no pendulum of the
    result's model (or every label, without a model) is a design of its own."""
    known = result.pendula
    keys = []
    for label in labels:
        pendulum = known.get(label)
        if pendulum is None:
            keys.append(json.dumps({"label": label}))
        elif by == "design":
            table = {k: v for k, v in pendulum.absorber.to_dict().items() if k not in _PLACEMENT_FIELDS}
            keys.append(json.dumps(table, sort_keys=True, default=str))
        else:
            keys.append(json.dumps({"morphology": pendulum.absorber.morphology}))
    return keys


def complex_lines(time: np.ndarray, signals: np.ndarray, *, speed: float, base: float, steady_from: float,
                  orders) -> tuple[np.ndarray, tuple[float, float], int]:
    """Complex amplitude ``X`` (``signal ~ |X| cos(order * speed * t + angle(X))`` on the line)
    of each column of ``signals`` at each of ``orders`` over the steady window.

    The window and the resampling are those of :func:`cpva_mbs.core.signals.line_spectrum` (whole
    base periods ending at the last sample, cubic spline onto a uniform grid at least as dense
    as the samples, mean removed), so ``abs(X)`` is its amplitude at the same line.

    Parameters
    ----------
    time : ndarray, shape (n,)
        s.
    signals : ndarray, shape (n, m)
        The signals (any unit).
    speed : float
        Nominal rotor speed, rad/s.
    base : float
        Base order: every order must be a whole multiple of it.
    steady_from : float
        Earliest window start, s.
    orders : sequence of float

    Returns
    -------
    ndarray, shape (len(orders), m), complex
    window : (float, float)
        s.
    periods : int
        Whole base periods in the window.
    """
    signals = np.asarray(signals, dtype=float).reshape(len(time), -1)
    values, (t0, t1), count = window_samples(time, signals, speed=speed, base=base, steady_from=steady_from)
    n = len(values)
    spectrum = np.fft.rfft(values, axis=0)
    lines = []
    for order in orders:
        k = order / base * count
        if abs(k - round(k)) > 1e-6:
            raise ValueError(f"order {order} is not a multiple of the base order {base}")
        if not 0 < round(k) < spectrum.shape[0]:
            raise ValueError(f"order {order} is outside the lines of the window (Nyquist order "
                             f"{(spectrum.shape[0] - 1) * base / count:.4g})")
        # the window starts at t0, not 0: refer the phase to t = 0 (angle of order * speed * t)
        shift = np.exp(-1j * order * speed * t0)
        lines.append(2.0 * spectrum[int(round(k))] / n * shift)
    return np.array(lines).reshape(len(orders), signals.shape[1]), (t0, t1), count


@dataclass
class Unison:
    """How far the pendula of each design are from moving in unison.

    Attributes
    ----------
    orders : list of float
        Excitation orders analysed.
    labels : list of str
        Pendula compared (``"<morphology>[<group>].<k>"``), in model order.
    designs : list of int
        Design set of each pendulum (index into :attr:`sets`).
    sets : list of list of str
        Labels of each design set (pendula compared with each other; two or more).
    amplitude : ndarray, shape (orders, pendula), complex
        Swing of each pendulum at each order (rad; ``|X| cos(order * speed * t + angle(X))``).
    mean : ndarray, shape (orders, pendula), complex
        Mean complex amplitude of the pendulum's design set, rad.
    ratio : ndarray, shape (orders, pendula)
        ``|X| / |mean|`` (inf when the set's mean is zero to round-off: the pendula cancel).
    phase_deg : ndarray, shape (orders, pendula)
        ``angle(X / mean)``, deg in (-180, 180].
    amplitude_spread : float
        Largest ``|ratio - 1|``.
    phase_spread_deg : float
        Largest ``|phase_deg|``.
    max_deviation_rad : float
        Largest difference over the window between a pendulum's swing and the mean swing of
        its set (all orders, transients included), rad.
    amplitude_tolerance, phase_tolerance_deg : float
        The thresholds of :attr:`in_unison`.
    window : (float, float)
        Steady window, s.
    time, swing : ndarray
        Time (s) and swing (rad, shape (n, pendula)) over the window, for the figure.
    title : str
    """

    orders: list[float]
    labels: list[str]
    designs: list[int]
    sets: list[list[str]]
    amplitude: np.ndarray
    mean: np.ndarray
    ratio: np.ndarray
    phase_deg: np.ndarray
    amplitude_spread: float
    phase_spread_deg: float
    max_deviation_rad: float
    amplitude_tolerance: float
    phase_tolerance_deg: float
    window: tuple[float, float]
    time: np.ndarray = field(repr=False)
    swing: np.ndarray = field(repr=False)
    title: str = ""

    @property
    def in_unison(self) -> bool:
        """True when every pendulum's amplitude is within :attr:`amplitude_tolerance` of its
        set's mean and its phase within :attr:`phase_tolerance_deg` (non-unison otherwise)."""
        return bool(self.amplitude_spread <= self.amplitude_tolerance
                    and self.phase_spread_deg <= self.phase_tolerance_deg)

    def to_dict(self) -> dict:
        """JSON-ready: the flag, the spreads and per pendulum its ratio and phase by order
        (None where a set's mean amplitude is zero: the pendula cancel)."""
        return {
            "in_unison": self.in_unison,
            "amplitude_spread": _finite(self.amplitude_spread),
            "phase_spread_deg": float(self.phase_spread_deg),
            "max_deviation_rad": float(self.max_deviation_rad),
            "amplitude_tolerance": self.amplitude_tolerance,
            "phase_tolerance_deg": self.phase_tolerance_deg,
            "window_s": [float(w) for w in self.window],
            "sets": self.sets,
            "pendula": {
                label: {order_key(o): {"amplitude_rad": float(abs(self.amplitude[i, j])),
                                       "ratio": _finite(self.ratio[i, j]),
                                       "phase_deg": _finite(self.phase_deg[i, j])}
                        for i, o in enumerate(self.orders)}
                for j, label in enumerate(self.labels)
            },
        }

    def line(self) -> str:
        """One line for reports: the flag and the spreads."""
        word = "in unison" if self.in_unison else "NOT in unison"
        return (f"pendula {word}: amplitude spread {100 * self.amplitude_spread:.3g} % "
                f"(tolerance {100 * self.amplitude_tolerance:g} %), phase spread {self.phase_spread_deg:.3g} deg "
                f"(tolerance {self.phase_tolerance_deg:g} deg), {len(self.labels)} pendula in "
                f"{len(self.sets)} design set{'s' if len(self.sets) != 1 else ''}")

    def plot(self, fig=None):
        """Per-pendulum amplitude ratio and phase bars and the swings over the window
        (:func:`cpva_mbs.plots.unison.plot_unison`). Returns the figure."""
        from cpva_mbs.plots.unison import plot_unison  # lazy: plots/ sits above analysis/

        return plot_unison(self, fig)


def unison_sets(result: Result, *, by: str = "design") -> list[list[str]]:
    """Swing channels of ``result`` grouped into sets of pendula that should move alike: two
    or more pendula of the same design (``by="design"``: the same ``[[absorbers]]`` table but
    for ``count``, ``angle_offset_deg`` and ``initial_swing``) or of the same morphology
    (``by="morphology"``), as the result's model (``Result.model``) has them; a result without
    a model has no sets. Sets of one pendulum are left out."""
    if by not in ("design", "morphology"):
        raise ValueError(f"by must be 'design' or 'morphology', got {by!r}")
    labels = result.pendulum_labels
    keys = _design_keys(result, labels, by)
    sets: dict[str, list[str]] = {}
    for label, key in zip(labels, keys):
        sets.setdefault(key, []).append(label)
    return [members for members in sets.values() if len(members) >= 2]


def unison(result: Result, orders=None, *, by: str = "design", steady_from: float | None = None,
           amplitude_tolerance: float = AMPLITUDE_TOLERANCE,
           phase_tolerance_deg: float = PHASE_TOLERANCE_DEG) -> Unison:
    """Amplitude and phase of each pendulum's swing relative to the mean of its design set.

    Parameters
    ----------
    result : Result
        A run that simulates every pendulum (two or more swing channels of one design).
    orders : sequence of float, optional
        Orders to compare (default: the model's excitation orders).
    by : {"design", "morphology"}
        How pendula are grouped (:func:`unison_sets`).
    steady_from : float, optional
        Window start, s (default: the model's ``steady_from``).
    amplitude_tolerance, phase_tolerance_deg : float
        Thresholds of :attr:`Unison.in_unison` (:data:`AMPLITUDE_TOLERANCE`,
        :data:`PHASE_TOLERANCE_DEG`).

    Raises
    ------
    ValueError
        Without two pendula of one design, or without an order to compare.
    """
    sets = unison_sets(result, by=by)
    if not sets:
        raise ValueError(f"no two pendula of one design among the swing channels {result.pendulum_labels}: "
                         "nothing to compare (a morphology that simulates one representative per group has one "
                         "swing channel per group)")
    meta = result.meta
    orders = [float(o) for o in (orders if orders is not None else meta.get("excitation_orders", []))]
    if not orders:
        raise ValueError("no excitation orders to compare the pendula at (pass orders=...)")
    start = steady_from if steady_from is not None else meta["steady_from"]
    base = base_order(orders + [float(o) for o in meta.get("excitation_orders", [])])
    labels = [label for members in sets for label in members]
    designs = [i for i, members in enumerate(sets) for _ in members]
    swing = np.column_stack([result.channel(label) for label in labels])
    amplitude, window, _ = complex_lines(result.time, swing, speed=meta["speed"], base=base, steady_from=start,
                                         orders=orders)
    mean = np.empty_like(amplitude)
    for i, members in enumerate(sets):
        columns = [j for j, d in enumerate(designs) if d == i]
        mean[:, columns] = amplitude[:, columns].mean(axis=1, keepdims=True)
    # a mean that is zero to round-off (pendula cancelling each other) has no phase to refer to
    scale = np.abs(amplitude).max(axis=1, keepdims=True)
    degenerate = np.abs(mean) <= 1e-12 * np.maximum(scale, np.finfo(float).tiny)
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(degenerate, np.nan, amplitude / np.where(degenerate, 1.0, mean))
    ratio = np.where(degenerate, np.inf, np.abs(relative))
    phase = np.where(degenerate, 180.0, np.degrees(np.angle(relative)))
    inside = (result.time >= window[0] - 1e-12) & (result.time <= window[1] + 1e-12)
    deviation = 0.0
    for i in range(len(sets)):
        columns = [j for j, d in enumerate(designs) if d == i]
        part = swing[inside][:, columns]
        deviation = max(deviation, float(np.abs(part - part.mean(axis=1, keepdims=True)).max()))
    return Unison(
        orders=orders, labels=labels, designs=designs, sets=sets, amplitude=amplitude, mean=mean, ratio=ratio,
        phase_deg=phase, amplitude_spread=float(np.max(np.abs(ratio - 1.0))),
        phase_spread_deg=float(np.max(np.abs(phase))), max_deviation_rad=deviation,
        amplitude_tolerance=float(amplitude_tolerance), phase_tolerance_deg=float(phase_tolerance_deg),
        window=window, time=result.time[inside], swing=swing[inside], title=meta.get("title", ""),
    )


def unison_if_any(result: Result, **kwargs) -> Unison | None:
    """:func:`unison` when ``result`` has two or more pendula of one design and excitation
    orders, else None."""
    if not result.meta.get("excitation_orders") or not unison_sets(result, by=kwargs.get("by", "design")):
        return None
    return unison(result, **kwargs)
