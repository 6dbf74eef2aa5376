"""Compaction: the compact form of a full result (:meth:`cpva_mbs.run.results.Result.compact`),
what the attenuation analysis and the figures need, a few percent of the size.

A compact result holds one column per channel (``coordinate_names`` are then the channel
names):

- the rotor's angle, speed and acceleration and every other channel's value (the pendulum
  swings) on a time axis tied to the analysis band: inside the model's steady window at
  :data:`SAMPLES_PER_TOP_ORDER` samples per period of the band's highest order (the raw
  samples when the solver's step is coarser, and always when the excitation follows the
  rotor's angle, whose orders may be read in that angle: every raw sample from the window's
  start on), before it :data:`TRANSIENT_DECIMATION` times coarser. Otherwise, in the window
  the rotor acceleration is band-limited exactly: its values are the
  spectrum's cubic-spline resampling truncated to the lines below the new Nyquist order,
  so every spectral line the analysis reads (%Att, order-wise amplitudes, harmonics) is the
  full result's to round-off; :meth:`Result.compact` checks this against the full result
  and keeps the full result when it does not hold. Every other value is the raw signal at
  the new time, except that each sample also keeps the extremes of the raw samples nearest
  it (a local maximum or minimum of the raw signal keeps its raw value, and the largest and
  smallest value before and inside the window are kept exactly), so the largest swing and
  the envelopes are those of the full result;
- the diagnostics (``extra``: contact forces, penetrations, ...) as the minimum and maximum
  of blocks of one excitation base period (cut at the ramp's end and at the window start),
  in time order, on their own axis ``extra_time`` (the first and last raw sample time of
  each block): every largest and smallest value over the whole run, after the ramp or in
  the window is the full result's;
- every roller's contact state (``<roller>.contact_state``) also exactly, as its changes
  (``meta["history"]["contact_state_changes"]``: ``{roller: [[time s, ...], [code, ...]]}``,
  each code holding until the next change; in the file, arrays beside the others), what an
  animation colours the rollers by, while all rollers together change state at most once per
  stored sample and channel (and in any case :data:`STATE_CHANGES_MIN_BUDGET` times); beyond
  that only the per-block extremes remain and ``contact_state_changes_dropped`` says so;
- before the window, where its samples are coarser, every channel's value also at
  :data:`TRACK_SAMPLES_PER_BASE_PERIOD` evenly spaced samples per base period
  (``meta["history"]["track"]``; stored in single precision), the pose an animation
  interpolates (not for a result without pendula, such as a baseline).

Channels not stored (a swing's rate and acceleration) raise a clear error when asked for.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from cpva_mbs.core.signals import base_order, line_spectrum, steady_window

if TYPE_CHECKING:
    from cpva_mbs.run.results.result import Result

SAMPLES_PER_TOP_ORDER = 8
"""Samples per period of the analysis band's highest order inside the steady window of a
compact result (32 per period of order 1 with the default band, 4 x order 1). The spectrum
is exact at any rate above Nyquist; this rate draws the curves. Runs whose solver step is
coarser (the explicit RK67 default, about 7 per period) keep their raw samples there."""

TRANSIENT_DECIMATION = 4
"""Before the steady window a compact result samples this many times more coarsely (and
at most half as many samples as the window holds, so that the window's step stays the
median step the spectrum reads)."""

EXTRA_BLOCKS_PER_PERIOD = 1
"""Min/max blocks per excitation base period for the diagnostics of a compact result."""

TRACK_SAMPLES_PER_BASE_PERIOD = 16
"""Samples per excitation base period of the track a compact result keeps of every channel's
value before its steady window (``meta["history"]["track"]``), where its own samples are
coarser: what an animation interpolates the pose in."""

STATE_CHANGES_MIN_BUDGET = 65_536
"""Contact-state changes (all rollers together) a compact result keeps in any case (9 bytes
each in its file: 0.6 MB); beyond it and beyond one per stored sample and channel they are
dropped (``meta["history"]["contact_state_changes"]``)."""

SPECTRUM_TOLERANCE = 1e-12
"""Largest difference between a compact result's spectral lines and the full result's,
relative to the largest line, that :meth:`Result.compact` accepts (otherwise the full result
is kept)."""


def compact_result(result: Result, *, samples_per_top_order: int = SAMPLES_PER_TOP_ORDER) -> Result:
    """The compact form of ``result`` (see the module docstring); ``result`` itself if it is
    compact already, too short, or if its spectrum could not be kept exact (then
    ``meta["history"]["compact_refused"]`` says why).

    Parameters
    ----------
    result : Result
        A full result (SI units).
    samples_per_top_order : int
        Samples per period of the band's highest order inside the steady window.
    """
    if result.is_compact or "compact_refused" in result.history:
        return result
    samples_per_top_order = int(samples_per_top_order)
    t = np.asarray(result.time, float)
    meta = result.meta
    speed = meta.get("speed")
    if len(t) < 16 or not speed or not speed > 0 or "rotor" not in result.channels:
        return result
    orders = [float(o) for o in meta.get("excitation_orders") or []]
    base = base_order(orders)
    band = float(meta.get("band_max_order") or 4.0 * max(orders, default=1.0))
    period = 2.0 * math.pi / (float(speed) * base)
    h = float(np.median(np.diff(t)))
    p_full = int(math.ceil(period / h - 1e-9))
    p_target = max(4, int(math.ceil(samples_per_top_order * band / base - 1e-9)))
    window = None
    if meta.get("steady_from") is not None:
        try:
            window = steady_window(t, float(meta["steady_from"]), period)
        except ValueError:  # e.g. a failed run that ended before its window
            window = None
    acc = result.channel("rotor", 2)
    # an excitation that follows the rotor's angle may be analysed in that angle (order
    # tracking over whole base periods of the angle from steady_from on): the window then
    # keeps every raw sample, angles included
    in_angle = result.model is not None and result.model.follows_angle
    if window is not None and p_target < p_full and not in_angle:
        built = _band_limited(result, t, acc, window, period, base, p_target)
        if built is not None:
            return built
    # raw samples from a little before the window (the spectrum's spline reads 4 samples
    # before it), or over the last base period when there is no window (a failed run: its end)
    if window is not None:
        start = min(window[0], float(meta["steady_from"])) if in_angle else window[0]
        first = max(int(np.searchsorted(t, start)) - 8, 0)
    else:
        first = max(int(np.searchsorted(t, t[-1] - period)), 0)
    rate = min(p_target, p_full)  # samples per base period kept at the end
    decimation = max(1, int(round(TRANSIENT_DECIMATION * (period / rate) / h)))  # raw samples per transient sample
    transient = _transient_indices(first, window_samples=len(t) - first, decimation=decimation,
                                   bounded=window is not None)
    times = np.concatenate([t[transient], t[first:]])
    plan = {"window_sampling": "raw", "samples_per_base_period": p_full, "transient_decimation":
            int(transient[1] - transient[0]) if len(transient) > 1 else 1}
    compact = _assemble(result, t, times, len(transient), first, period, window, plan, acc_window=None)
    if window is not None:
        difference = _spectrum_difference(result, compact, t, acc, base, lines=None)
        if difference is None or difference > SPECTRUM_TOLERANCE:
            return _refused(result, f"the raw-window spectrum differs by {difference!r} (relative)")
        compact.meta["history"]["spectrum_difference"] = difference
    return compact


def _band_limited(result: Result, t: np.ndarray, acc: np.ndarray, window, period: float, base: float,
                  per_period: int) -> Result | None:
    """A compact result whose steady window holds ``per_period`` samples per base period, the
    rotor acceleration band-limited (exact spectral lines below the new Nyquist order); None
    when its spectrum is not the full result's to :data:`SPECTRUM_TOLERANCE`."""
    from scipy.interpolate import CubicSpline

    t0, t1, count = window
    # the full result's spectrum grid and values, exactly as cpva_mbs.analysis.spectrum builds them
    dt = float(np.median(np.diff(t)))
    full_per_period = int(math.ceil(period / dt - 1e-9))
    n = count * full_per_period
    grid = t0 + np.arange(n) * (t1 - t0) / n
    i0 = max(int(np.searchsorted(t, t0)) - 4, 0)
    values = CubicSpline(t[i0:], acc[i0:])(grid)
    lines = np.fft.rfft(values)
    first = int(np.searchsorted(t, t0))  # first raw sample of the window
    for p in (per_period, per_period + 1, per_period + 2, per_period - 1):
        if p < 4 or p >= full_per_period:
            continue
        m = count * p
        window_times = t0 + np.arange(m) * (t1 - t0) / m  # the grid the spectrum will build
        decimation = max(1, int(round(TRANSIENT_DECIMATION * (period / p) / dt)))  # raw samples per transient sample
        transient = _transient_indices(first, window_samples=m, decimation=decimation, bounded=True)
        times = np.concatenate([t[transient], window_times, [t1]])
        if int(math.ceil(period / float(np.median(np.diff(times))) - 1e-9)) != p:
            continue  # the spectrum would build another grid: try the next rate
        keep = m // 2 if m % 2 == 0 else m // 2 + 1  # every line below the new Nyquist line
        kept = np.zeros(m // 2 + 1, complex)
        kept[:keep] = lines[:keep]
        band_limited = np.fft.irfft(kept, m) * (m / n)
        plan = {"window_sampling": "band-limited", "samples_per_base_period": p,
                "transient_decimation": int(transient[1] - transient[0]) if len(transient) > 1 else 1}
        acc_window = np.concatenate([band_limited, [acc[-1]]])
        compact = _assemble(result, t, times, len(transient), first, period, window, plan, acc_window=acc_window)
        difference = _spectrum_difference(result, compact, t, acc, base, lines=keep)
        if difference is not None and difference <= SPECTRUM_TOLERANCE:
            compact.meta["history"]["spectrum_difference"] = difference
            return compact
    return None


def _transient_indices(end: int, *, window_samples: int, decimation: int, bounded: bool) -> np.ndarray:
    """Raw indices ``0, k, 2k, ... < end`` kept before the window: every ``decimation``-th,
    and, when ``bounded``, at most half as many as the window's samples (so the window's
    step is the median step of the compact time axis)."""
    if end <= 0:
        return np.zeros(0, int)
    k = max(1, int(decimation))
    if bounded:
        k = max(k, int(math.ceil(end / max(0.5 * window_samples, 1.0))))
    return np.arange(0, end, k)


def _assemble(result: Result, t: np.ndarray, times: np.ndarray, split: int, first: int, period: float,
              window, plan: dict, acc_window: np.ndarray | None) -> Result:
    """The compact result on the time axis ``times``: samples ``[:split]`` stand for the raw
    samples ``[:first]``, the others for ``[first:]``; ``acc_window`` replaces the rotor
    acceleration on ``times[split:]`` (band-limited)."""
    names = list(result.channels)
    columns = {0: [], 1: [], 2: []}
    for name in names:
        for d in (0, 1, 2):
            if d == 0 or name == "rotor":
                if d == 2 and name == "rotor" and acc_window is not None:
                    head = _resample(t[:first], result.channel(name, 2)[:first], times[:split])
                    columns[d].append(np.concatenate([head, acc_window]))
                else:
                    columns[d].append(_resample_split(t, result.channel(name, d), times, first, split))
            else:
                columns[d].append(np.full(len(times), np.nan))
    channels = {name: {**{k: v for k, v in result.channels[name].items() if k != "terms"},
                       "terms": [[j, 1.0]], "derivatives": [0, 1, 2] if name == "rotor" else [0]}
                for j, name in enumerate(names)}
    extra_time, extra = _extrema_blocks(t, result.extra, period, window, _ramp_time(result))
    history = {
        "kind": "compact",
        "raw_samples": int(len(t)),
        "raw_step_s": float(np.median(np.diff(t))),
        "samples": int(len(times)),
        "window_s": [float(window[0]), float(window[1])] if window is not None else None,
        **plan,
        "extra_block_s": period / EXTRA_BLOCKS_PER_PERIOD,
        "extra_samples": int(len(extra_time)) if extra_time is not None else 0,
        "coordinates": list(result.coordinate_names),
    }
    changes, dropped = _state_changes(t, result.extra,
                                      budget=max(len(times) * len(names), STATE_CHANGES_MIN_BUDGET))
    if changes:
        history["contact_state_changes"] = changes
    elif dropped:
        history["contact_state_changes_dropped"] = dropped
    track = _track(result, t, first, period, times[:split], names)
    if track is not None:
        history["track"] = track
    return replace(  # every field given: a new Result, built without importing the class
        result,
        time=times,
        q=np.column_stack(columns[0]),
        q_t=np.column_stack(columns[1]),
        q_tt=np.column_stack(columns[2]),
        coordinate_names=names,
        channels=channels,
        roles={k: list(v) for k, v in result.roles.items()},
        meta={**result.meta, "history": history},
        extra=extra,
        extra_time=extra_time,
    )


def _resample_split(t: np.ndarray, x: np.ndarray, times: np.ndarray, first: int, split: int) -> np.ndarray:
    """:func:`_resample` separately before and inside the window (no sample mixes the two)."""
    return np.concatenate([_resample(t[:first], x[:first], times[:split]), _resample(t[first:], x[first:], times[split:])])


def _resample(t: np.ndarray, x: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``x`` (sampled at ``t``) at ``times``, keeping its extremes.

    Every raw sample belongs to its nearest new sample (its cell). A new sample is the raw
    signal interpolated linearly at its time and clipped to its cell's range; a cell that
    holds a local maximum (minimum) of the cell maxima (minima) keeps that raw value (the one
    farther from the interpolated value when it holds both); the largest and the smallest raw
    value are always kept (in a neighbouring cell when one cell holds both). So no new sample
    lies outside the raw values, and the largest and smallest are exact."""
    x = np.asarray(x, float)
    out = np.zeros(len(times))
    if not len(times):
        return out
    if not len(t):
        return np.full(len(times), np.nan)
    if len(times) == 1:
        out[0] = x[np.argmax(np.abs(x))] if np.isfinite(x).all() else np.nan
        return out
    starts = np.empty(len(times), int)
    starts[0] = 0
    starts[1:] = np.searchsorted(t, 0.5 * (times[:-1] + times[1:]), side="right")
    ends = np.append(starts[1:], len(t))
    filled = ends > starts
    out = np.interp(times, t, x)
    if not filled.all():  # a cell without raw samples: the nearest raw sample
        nearest = np.clip(np.searchsorted(t, times[~filled]), 0, len(t) - 1)
        out[~filled] = x[nearest]
    cells = np.flatnonzero(filled)
    upper = np.maximum.reduceat(x, starts[cells])
    lower = np.minimum.reduceat(x, starts[cells])
    values = np.clip(out[cells], lower, upper)
    before_u, after_u = np.r_[-np.inf, upper[:-1]], np.r_[upper[1:], -np.inf]
    before_l, after_l = np.r_[np.inf, lower[:-1]], np.r_[lower[1:], np.inf]
    peak = (upper >= before_u) & (upper >= after_u) & (upper > lower)
    trough = (lower <= before_l) & (lower <= after_l) & (upper > lower)
    both = peak & trough
    use_upper = peak & (~both | (upper - values >= values - lower))
    use_lower = trough & ~use_upper
    values = np.where(use_upper, upper, np.where(use_lower, lower, values))
    # the largest and smallest raw values, each in the cell that holds it; when one cell holds
    # both, the one that comes second in time goes to the next cell (the first to the previous)
    r_hi, r_lo = int(np.argmax(x)), int(np.argmin(x))
    c_hi, c_lo = np.searchsorted(starts[cells], [r_hi, r_lo], side="right") - 1
    if c_hi == c_lo and len(cells) > 1:
        later = 1 if r_lo > r_hi else -1
        c_lo = c_hi + later if 0 <= c_hi + later < len(cells) else c_hi - later
    values[c_hi], values[c_lo] = x[r_hi], x[r_lo]
    out[cells] = values
    return out


def _state_changes(t: np.ndarray, extra: dict, *, budget: int) -> tuple[dict, str | None]:
    """Every roller's contact state (``<roller>.contact_state``) as its changes:
    ``{roller: [[time s, ...], [code, ...]]}``, the first entry at the first sample, each code
    holding until the next entry (zero-order hold), so the state at any time is the full
    result's. Empty, with the reason, when the changes of all rollers together exceed
    ``budget`` (then only the per-block extremes of the diagnostics remain)."""
    out: dict[str, list[list]] = {}
    total = 0
    for name in sorted(extra):
        if not name.endswith(".contact_state"):
            continue
        x = np.asarray(extra[name], float)
        if x.shape != t.shape or not len(x):
            continue
        at = np.concatenate([[0], np.flatnonzero(np.diff(x) != 0) + 1])
        total += len(at)
        if total > budget:
            return {}, (f"{total}+ contact-state changes exceed the budget of {budget} (one per stored "
                        "sample and channel): states kept as per-block extremes only")
        out[name[: -len(".contact_state")]] = [t[at].tolist(), x[at].astype(int).tolist()]
    return out, None


def _track(result: Result, t: np.ndarray, first: int, period: float, transient: np.ndarray,
           names: list[str]) -> dict | None:
    """Every channel's value before the window (raw samples ``[:first]``) at
    :data:`TRACK_SAMPLES_PER_BASE_PERIOD` evenly spaced samples per base period (interpolated
    linearly in the raw samples): ``{"start": s, "step": s, "channels": names, "values": [k rows
    of m]}`` (sample ``i`` at ``start + i * step``); None for a result without pendula (a
    baseline) or when the compact samples there are as fine already."""
    if first < 2 or not result.roles.get("swing"):
        return None
    step = period / TRACK_SAMPLES_PER_BASE_PERIOD
    spacing = float(np.max(np.diff(np.append(transient, t[first])))) if len(transient) else np.inf
    if spacing <= 1.5 * step:
        return None
    end = float(t[first - 1])
    times = float(t[0]) + np.arange(int(math.floor((end - float(t[0])) / step)) + 1) * step
    values = np.column_stack([np.interp(times, t[:first], result.channel(name, 0)[:first]) for name in names])
    values = values.astype(np.float32).astype(float)  # as stored (single precision): a reload gives the same
    return {"start": float(t[0]), "step": step, "channels": list(names), "values": values.tolist()}


def _ramp_time(result: Result) -> float | None:
    """The excitation ramp's time of the result's model, s; None without a model."""
    return float(result.model.excitation.ramp_time) if result.model is not None else None


def _extrema_blocks(t: np.ndarray, extra: dict, period: float, window, ramp: float | None):
    """Every diagnostic as the minimum and maximum of blocks of
    ``period / EXTRA_BLOCKS_PER_PERIOD`` (aligned to the window start, cut at the ramp's end
    so that a block lies wholly at or before it or after it), in the order they occurred:
    ``(extra_time, {name: values})``, two samples per block at its first and last raw time."""
    if not extra:
        return None, {}
    n = len(t)
    block = period / EXTRA_BLOCKS_PER_PERIOD
    anchor = float(window[0]) if window is not None else float(t[-1])
    k = np.arange(math.floor((t[0] - anchor) / block), math.ceil((t[-1] - anchor) / block) + 1)
    cuts = [np.searchsorted(t, anchor + k * block, side="left")]
    if ramp is not None and t[0] <= ramp < t[-1]:
        cuts.append(np.array([np.searchsorted(t, ramp, side="right")]))  # t <= ramp | t > ramp
    starts = np.unique(np.concatenate([[0], *cuts]))
    starts = starts[(starts >= 0) & (starts < n)]
    ends = np.append(starts[1:], n)
    times = np.empty(2 * len(starts))
    times[0::2], times[1::2] = t[starts], t[ends - 1]
    index = np.arange(n)
    sizes = ends - starts
    out = {}
    for name, values in extra.items():
        x = np.asarray(values)
        if x.shape != t.shape:
            raise ValueError(f"diagnostic {name!r} has shape {x.shape}, expected {t.shape} (one value per sample)")
        upper = np.maximum.reduceat(x, starts)
        lower = np.minimum.reduceat(x, starts)
        at_upper = np.minimum.reduceat(np.where(x == np.repeat(upper, sizes), index, n), starts)
        at_lower = np.minimum.reduceat(np.where(x == np.repeat(lower, sizes), index, n), starts)
        lower_first = at_lower <= at_upper
        pairs = np.empty(2 * len(starts), dtype=x.dtype)
        pairs[0::2] = np.where(lower_first, lower, upper)
        pairs[1::2] = np.where(lower_first, upper, lower)
        out[name] = pairs
    return times, out


def _spectrum_difference(full: Result, compact: Result, t: np.ndarray, acc: np.ndarray, base: float,
                         lines: int | None) -> float | None:
    """Largest difference of the compact result's spectral lines (the first ``lines``, else
    all) from the full result's, relative to the largest line; None if they cannot be compared."""
    kw = {"speed": float(full.meta["speed"]), "base": base, "steady_from": float(full.meta["steady_from"])}
    try:
        *_, ref_amp, ref_window, ref_periods = line_spectrum(t, acc, **kw)
        *_, amp, window, periods = line_spectrum(compact.time, compact.channel("rotor", 2), **kw)
    except ValueError:
        return None
    if periods != ref_periods or window != ref_window:
        return None
    k = min(len(amp), len(ref_amp)) if lines is None else lines
    if len(amp) < k or len(ref_amp) < k:
        return None
    scale = float(np.max(ref_amp[:k])) or 1.0
    return float(np.max(np.abs(amp[:k] - ref_amp[:k]))) / scale


def _refused(result: Result, reason: str) -> Result:
    """``result`` (its arrays, not copied), its history noting why it was not compacted."""
    return replace(result, meta={**result.meta, "history": {"kind": "full", "compact_refused": reason}})
