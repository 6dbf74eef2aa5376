"""What a run-up's order tracking reads from a result: the samples it analyses, its default
orders and angle resolution (from the result's model, ``Result.model``), the swing channels per
absorber group and their largest swing in each crank-angle window, and the mean speed at any
time.

The tracking itself (resampling onto the rotor's angle, order amplitudes per window) is
:mod:`cpva_mbs.analysis.orders`; :mod:`cpva_mbs.analysis.run_up` returns its results and
:mod:`cpva_mbs.analysis.run_up_detection` finds the events in them.
"""
from __future__ import annotations

import math
from functools import partial
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from cpva_mbs.analysis.orders import resample_to_angle, window_starts
from cpva_mbs.components.rotors.base import Rotor
from cpva_mbs.core.units import RAD_S_TO_RPM
from cpva_mbs.model.labels import Group, groups

if TYPE_CHECKING:
    from cpva_mbs.model.spec import Model

__all__ = ["AnalysedSamples", "absorber_groups", "analysed_samples", "default_samples_per_revolution",
           "excitation_orders", "group_of", "mean_speed_at", "swing_groups", "swing_maxima", "window_max"]


def group_of(name: str, labels) -> str | None:
    """The label among the group labels ``labels`` (``"roller_slot[0]"``) that a channel,
    pendulum or roller name (``"roller_slot[0].0.A"``) is or starts with; None for any other
    name."""
    text = str(name)
    return next((label for label in labels if text == label or text.startswith(label + ".")), None)


def absorber_groups(result: Any) -> dict[str, Group]:
    """Every absorber group of the result's model (``Result.model``) by its label
    (``"roller_slot[0]"``, :func:`cpva_mbs.model.labels.groups`), in model order; empty for a
    result without a model."""
    model = getattr(result, "model", None)
    return groups(model) if model is not None else {}


def _rotor(model: Model | None) -> Any:
    """The model's rotor; the base :class:`Rotor` class, whose declared defaults then apply,
    without a model."""
    return model.rotor if model is not None else Rotor


class AnalysedSamples(NamedTuple):
    """The samples a run-up analysis reads.

    Attributes
    ----------
    model : Model or None
        The result's model (``Result.model``).
    start : float
        Analysis start, s.
    keep : ndarray of bool
        Which of the result's samples are analysed (at or after ``start``).
    time : ndarray
        Their times, s.
    """

    model: Model | None
    start: float
    keep: np.ndarray
    time: np.ndarray


def _analysis_start(model: Model | None, start: float | None) -> float:
    """``start`` (s), by default the end of the excitation ramp (0 without a model); 0 when the
    rotor fires its own engine (a driveline's, from t = 0: no excitation ramp to skip)."""
    if start is not None:
        return start
    if model is None or model.rotor.own_engine:
        return 0.0
    return float(model.excitation.ramp_time)


def analysed_samples(result: Any, start: float | None, what: str) -> AnalysedSamples:
    """The model, the analysis start (s) and the kept samples of a full-history result.

    Raises
    ------
    ValueError
        For a result without full history, or with fewer than two samples after the start
        (the message starts with ``what``).
    """
    history = result.meta.get("history", {}) or {}
    if history.get("kind", "full") != "full":
        raise ValueError(f"{what} needs a full-history result (simulate(..., full_history=True))")
    model = getattr(result, "model", None)
    start = _analysis_start(model, start)
    time = np.asarray(result.time, float)
    keep = time >= start
    if keep.sum() < 2:
        raise ValueError(f"{what}: no samples after start = {start:g} s")
    return AnalysedSamples(model, float(start), keep, time[keep])


def default_samples_per_revolution(model: Model | None, highest: float) -> int:
    """16 x the highest order, at least the rotor's ``run_up_samples_per_revolution`` (64; 256
    on a driveline)."""
    floor = _rotor(model).run_up_samples_per_revolution
    return max(floor, int(np.ceil(16 * highest)))


def excitation_orders(model: Model | None, what: str) -> tuple[float, ...]:
    """The model's excitation orders; for a rotor that fires its own engine the main orders of
    that engine (:meth:`Rotor.engine_orders`: a four-stroke's n_cyl / 2 and its double).

    Raises
    ------
    ValueError
        When the model has none (the message starts with ``what``).
    """
    engine = model.rotor.engine_orders() if model is not None and model.rotor.own_engine else None
    if engine:
        return tuple(engine)
    orders = tuple(float(o) for o in model.excitation.orders) if model is not None else ()
    if not orders:
        raise ValueError(f"{what}: the model has no excitation orders; pass orders=")
    return orders


def _group_labels(result: Any) -> list[str]:
    """The labels of the result's absorber groups (:func:`absorber_groups`), else the keys of
    ``meta["swing_limits"]``."""
    labels = list(absorber_groups(result))
    return labels or list((result.meta.get("swing_limits") or {}).keys())


def swing_groups(result: Any) -> dict[str, list[int]]:
    """Columns of ``result.swing`` per absorber group, by the group's label
    (``"<morphology>[<index>]"``: the groups of the result's model, else the keys of
    ``meta["swing_limits"]``)."""
    names = list((getattr(result, "roles", None) or {}).get("swing", []))
    return {label: [k for k, n in enumerate(names) if group_of(n, (label,))]
            for label in _group_labels(result)}


def window_max(t: np.ndarray, theta: np.ndarray, values: np.ndarray, samples_per_revolution: int,
               revolutions: float) -> np.ndarray:
    """Largest of ``values`` (sampled at ``t``, s) in each crank-angle window of
    :func:`cpva_mbs.analysis.orders.order_track` (``theta``: rotor angle, rad)."""
    _, _, (peak,) = resample_to_angle(t, theta, [values], samples_per_revolution)
    begins, length = window_starts(len(peak), samples_per_revolution, revolutions, revolutions)
    return peak[begins[:, None] + np.arange(length)[None, :]].max(axis=1)


def swing_maxima(result: Any, samples: AnalysedSamples, samples_per_revolution: int, revolutions: float,
                 windows: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The largest |swing| of any pendulum and of each group's pendula over each window, on the
    angle grid and windows of the order track, in the swing's unit (rad; m of arc on a roller
    path); zeros for no pendula.

    Parameters
    ----------
    result : Result
    samples : AnalysedSamples
        The analysed samples (:func:`analysed_samples`).
    samples_per_revolution : int
    revolutions : float
        Window length, revolutions.
    windows : int
        Number of windows of the order track.

    Returns
    -------
    ndarray, dict of str to ndarray
        Over all pendula; by group label (:func:`swing_groups`).
    """
    swing = np.abs(result.swing[samples.keep])
    theta = result.channel("rotor")[samples.keep]
    peak = partial(window_max, samples.time, theta, samples_per_revolution=samples_per_revolution,
                   revolutions=revolutions)
    groups = {label: peak(swing[:, columns].max(axis=1)) if columns else np.zeros(windows)
              for label, columns in swing_groups(result).items()}
    overall = peak(swing.max(axis=1)) if swing.shape[1] else np.zeros(windows)
    return overall, groups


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
