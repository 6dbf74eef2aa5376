"""Shared figure helpers: new figures and axes, envelopes of long histories, a zoom on the last
periods, the engine-order axis with Hz on top, human names for pendula, titles.

Every figure of the package starts from :func:`new_axes` or :func:`new_figure` (pyplot
figures: ``plt.show()`` and ``plt.close()`` know them; the caller picks the backend, e.g. Agg
for files). Nothing here recomputes physics: envelopes are minima and maxima of the samples,
pendulum names come from the model a result was simulated from (``Result.model``; the tuning
order from the design functions). All helpers draw into given Matplotlib axes and work headless (Agg).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from cpva_mbs.modelfile.loader import morphology_class
from cpva_mbs.core.units import RAD_S_TO_RPM
from cpva_mbs.model.labels import pendula

if TYPE_CHECKING:
    from cpva_mbs.components.morphologies.base import AbsorberGroup
    from cpva_mbs.model.spec import Model

ZOOM_PERIODS = 4
"""Excitation base periods shown in the zoom panel of a long history."""


# -- figures and axes ------------------------------------------------------------------------
def new_figure(figsize: tuple[float, float], **figure_kw: Any) -> Any:
    """A new pyplot figure of ``figsize`` (width, height in inches); ``figure_kw`` go to
    ``plt.figure`` (e.g. ``layout="constrained"``). Matplotlib is imported only here, when a
    figure is drawn."""
    import matplotlib.pyplot as plt

    return plt.figure(figsize=figsize, **figure_kw)


def new_axes(ax: Any = None, figsize: tuple[float, float] = (7.0, 4.0), **figure_kw: Any) -> Any:
    """The given Axes, or the single Axes of a :func:`new_figure` of ``figsize`` (inches)."""
    if ax is not None:
        return ax
    return new_figure(figsize, **figure_kw).subplots()


# -- titles and units ------------------------------------------------------------------------
def model_title(meta: Mapping[str, Any]) -> str:
    """The model's title (``meta["title"]``), else its file's stem, else ``"model"``."""
    title = meta.get("title")
    if title:
        return str(title)
    path = meta.get("model_path")
    return Path(str(path)).stem if path else "model"


def unit_label(unit: str) -> str:
    """A unit for an axis label: ``"rad/s^2"`` -> ``"rad/s$^2$"`` (mathtext superscript)."""
    return re.sub(r"\^(-?\d+)", r"$^{\1}$", unit)


def base_period(speed: float, base_order: float) -> float:
    """Period of the excitation's base order at the nominal speed ``speed`` (rad/s), s."""
    if not (speed > 0 and base_order > 0):
        raise ValueError(f"base period needs speed > 0 and base order > 0, got {speed!r}, {base_order!r}")
    return 2.0 * math.pi / (speed * base_order)


# -- envelope and zoom -----------------------------------------------------------------------
@dataclass(frozen=True)
class Envelope:
    """Per-period minimum and maximum of a sampled signal.

    Attributes
    ----------
    left, right : ndarray, shape (k,)
        Start and end of each period bin that holds samples, s (the last bin ends at the last
        sample: it holds the incomplete last period as well, and is 1 to 2 periods long).
    lower, upper : ndarray, shape (k,)
        Smallest and largest sample in each bin, signal units.
    period : float
        Bin width, s.
    """

    left: np.ndarray
    right: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    period: float


def envelope(time: np.ndarray, signal: np.ndarray, period: float) -> Envelope:
    """Minimum and maximum of ``signal`` in consecutive bins of width ``period`` (s) from
    ``time[0]``; every sample lies inside the bounds of its bin.

    The run's incomplete last period (from the last whole period's end to the last sample)
    joins the bin before it: a bin shorter than a period need not hold a whole cycle, and its
    bounds would fall short of a constant amplitude at the run's end. Every bin therefore
    spans at least one period (the record's only bin when it is shorter than one period).

    Parameters
    ----------
    time : ndarray, shape (n,)
        Increasing sample times, s.
    signal : ndarray, shape (n,)
    period : float
        Bin width, s (e.g. one excitation period).
    """
    time = np.asarray(time, float)
    signal = np.asarray(signal, float)
    if time.ndim != 1 or signal.shape != time.shape or not len(time):
        raise ValueError("envelope: time and signal must be 1-D arrays of the same non-zero length")
    if not (math.isfinite(period) and period > 0):
        raise ValueError(f"envelope: period must be a positive number of seconds, got {period!r}")
    index = np.floor((time - time[0]) / period + 1e-9).astype(np.int64)
    last = int(index[-1])
    if last > 0:
        index[index == last] = last - 1  # the incomplete last period joins the one before it
    starts = np.flatnonzero(np.diff(index, prepend=-1) != 0)
    lower = np.minimum.reduceat(signal, starts)
    upper = np.maximum.reduceat(signal, starts)
    left = time[0] + index[starts] * period
    right = np.minimum(left + period, time[-1])
    right[-1] = time[-1]
    return Envelope(left, right, lower, upper, float(period))


def plot_envelope(ax: Any, time: np.ndarray, signal: np.ndarray, period: float, *, color: Any = None,
                  label: str | None = None, alpha: float = 0.35) -> Envelope:
    """Draw the per-period envelope of ``signal`` as a filled band (drawn as steps over each
    bin, so it contains every sample) and return it. The band and its two edge lines carry
    the gids ``"envelope:<label>"``, ``"envelope-lower:<label>"``, ``"envelope-upper:<label>"``
    (x: the bin edges, y: each bin's bound, repeated at the last edge)."""
    env = envelope(time, signal, period)
    x = np.append(env.left, env.right[-1])
    lo = np.append(env.lower, env.lower[-1])
    hi = np.append(env.upper, env.upper[-1])
    band = ax.fill_between(x, lo, hi, step="post", color=color, alpha=alpha, lw=0, label=label)
    band.set_gid(f"envelope:{label}")
    edge = band.get_facecolor()[0][:3]
    for name, bound in (("lower", lo), ("upper", hi)):
        (line,) = ax.step(x, bound, where="post", color=edge, lw=0.7)
        line.set_gid(f"envelope-{name}:{label}")
    return env


def headroom(ax: Any, fraction: float = 0.3) -> None:
    """Raise the top of the y range by ``fraction`` of its span (room for a legend)."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + fraction * (hi - lo))


def zoom_start(time: np.ndarray, period: float, periods: int = ZOOM_PERIODS) -> float:
    """Start of the last ``periods`` periods of ``time`` (s), not before its first sample."""
    return max(float(time[0]), float(time[-1]) - periods * period)


def plot_zoom(ax: Any, time: np.ndarray, signal: np.ndarray, start: float, **kwargs: Any) -> Any:
    """Plot the samples of ``signal`` at or after ``start`` (s); returns the Line2D."""
    time = np.asarray(time, float)
    keep = time >= start - 1e-12
    (line,) = ax.plot(time[keep], np.asarray(signal, float)[keep], **kwargs)
    return line


def mark_window(ax: Any, window: Sequence[float], label: str = "steady window (analysed)") -> None:
    """Shade the analysis window ``(t0, t1)`` (s)."""
    ax.axvspan(float(window[0]), float(window[1]), color="gold", alpha=0.12, lw=0, label=label)


# -- engine-order axis -----------------------------------------------------------------------
def order_axis_label(speed: float) -> str:
    """x label of an order axis at nominal speed ``speed`` (rad/s)."""
    return f"engine order [-] (multiples of {speed * RAD_S_TO_RPM:.4g} rpm)"


def add_hz_axis(ax: Any, speed: float) -> Any:
    """A secondary x axis on top in Hz for an axis in engine orders at the nominal speed
    ``speed`` (rad/s): f = order * speed / (2 pi). Added once per axes; returns it."""
    existing = getattr(ax, "_cpva_hz_axis", None)
    if existing is not None:
        return existing
    hz_per_order = speed / (2.0 * math.pi)
    sec = ax.secondary_xaxis("top", functions=(lambda o: o * hz_per_order, lambda f: f / hz_per_order))
    sec.set_xlabel("frequency [Hz]", fontsize=8)
    sec.tick_params(labelsize=8)
    ax._cpva_hz_axis = sec
    return sec


# -- pendulum names --------------------------------------------------------------------------
def short_name(morphology: str) -> str:
    """The name figures give a morphology (or a group label's, ``"roller_slot[0]"``): its
    class's :meth:`~cpva_mbs.components.morphologies.AbsorberGroup.display_name` (``"PM"``, ``"T"``,
    ``"CS"`` as in the paper), else ``morphology`` itself (no class registered under it)."""
    cls = morphology_class(morphology)
    return cls.display_name() if cls is not None else morphology


def swing_unit(morphology: str) -> str:
    """Unit of a morphology's (or a group label's) swing coordinate: its class's
    ``swing_unit`` (``"m"`` for a roller path's arc length), else ``"rad"``."""
    cls = morphology_class(morphology)
    return cls.swing_unit if cls is not None else "rad"


def limit_name(morphology: str) -> str:
    """What a morphology's (or a group label's) swing limit is, in words: its class's
    ``limit_name`` (``"slot end"``, ``"swing limit"``), else ``"swing limit"``."""
    cls = morphology_class(morphology)
    return cls.limit_name if cls is not None else "swing limit"


@dataclass(frozen=True)
class PendulumTrace:
    """One curve of a swing plot: the pendula it stands for and their human name.

    Attributes
    ----------
    label : str
        E.g. ``"pendulum 1 (PM, order 1)"`` or ``"T group 1 representative (pendula 3–4, order 0.9987)"``:
        groups counted from 0 (as in the model file's ``absorbers.<i>``, the result's
        ``"<morphology>[<i>]"`` labels and the file names), pendula from 1 across all groups.
    columns : tuple of int
        Columns of ``Result.swing`` it stands for (identical motion); ``columns[0]`` is drawn.
    note : str
        Why one curve stands for several pendula (empty for one pendulum).
    group : int
        Absorber group index (0-based, as in the model file).
    """

    label: str
    columns: tuple[int, ...]
    note: str = ""
    group: int = -1

    @property
    def legend(self) -> str:
        """The legend entry: the label, and the note on a second line."""
        return f"{self.label}\n{self.note}" if self.note else self.label


def group_order(group: AbsorberGroup) -> float | None:
    """Small-swing tuning order of ``group`` as its class gives figure legends
    (:meth:`~cpva_mbs.components.morphologies.AbsorberGroup.legend_order` of its table: PM
    sqrt(pivot_radius/length), T the four-bar's linear order, ``None`` with link mass, CS the
    rolling pendulum's, rollers included); ``None`` when it cannot be computed."""
    try:
        return type(group).legend_order(group.to_dict())
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        return None


def _numbers(values: Sequence[int]) -> str:
    """1-based pendulum numbers: ``[1, 2, 3]`` -> ``"1–3"``, ``[1, 3]`` -> ``"1, 3"``."""
    values = sorted(values)
    if len(values) > 1 and values == list(range(values[0], values[-1] + 1)):
        return f"{values[0]}–{values[-1]}"
    return ", ".join(str(v) for v in values)


def pendulum_traces(labels: Sequence[str], swing: np.ndarray, model: Model | None = None,
                    *, rtol: float = 1e-6) -> list[PendulumTrace]:
    """The curves of a swing plot: identical pendula (same group, motion equal within ``rtol``
    of the group's largest swing) drawn once, a group simulated as one representative named
    so, every name human.

    Parameters
    ----------
    labels : sequence of str
        ``Result.pendulum_labels`` (``"<morphology>[<group>].<k>"``).
    swing : ndarray, shape (n, len(labels))
        Swing angles, rad.
    model : Model or None
        The model the labels are of (``Result.model``): each label's group and index
        (:func:`cpva_mbs.model.labels.pendula`), its count and design. A label it does not
        have (or every label, without a model) is a curve of its own, named by the label.
    rtol : float
        Relative tolerance of "identical".
    """
    swing = np.asarray(swing, float)
    known = pendula(model) if model is not None else {}
    found = [known.get(str(name)) for name in labels]
    groups: dict[int, list[int]] = {}
    traces: list[PendulumTrace] = []
    for col, pendulum in enumerate(found):
        if pendulum is None:
            traces.append(PendulumTrace(str(labels[col]), (col,)))
        else:
            groups.setdefault(pendulum.group, []).append(col)
    absorbers = model.absorbers if model is not None else ()
    several_groups = len(groups) > 1 or len(absorbers) > 1
    for g in sorted(groups):
        cols = groups[g]
        group = absorbers[g]
        short = type(group).display_name()
        count = group.count
        first = sum(a.count for a in absorbers[:g])  # pendula before this group
        order = group_order(group)
        order_text = f", order {order:.4g}" if order is not None else ""
        where = f"{short} group {g}" if several_groups else short
        if len(cols) == 1 and count > 1:
            traces.append(PendulumTrace(
                f"{short} group {g} representative (pendula {_numbers(range(first + 1, first + count + 1))}"
                f"{order_text})", tuple(cols),
                f"{count} identical pendula simulated as one, drawn once", g))
            continue
        scale = float(np.abs(swing[:, cols]).max()) if swing.size else 0.0
        tol = rtol * scale + 1e-12
        classes: list[list[int]] = []
        for col in cols:
            for cls in classes:
                if np.abs(swing[:, col] - swing[:, cls[0]]).max() <= tol:
                    cls.append(col)
                    break
            else:
                classes.append([col])
        for cls in classes:
            numbers = [first + found[c].index + 1 for c in cls]
            note = f"{len(cls)} identical pendula ({_numbers(numbers)}), drawn once" if len(cls) > 1 else ""
            traces.append(PendulumTrace(f"pendulum {numbers[0]} ({where}{order_text})", tuple(cls), note, g))
    return traces
