"""Animations of a stored result: the mechanism frame by frame, with the rollers coloured by
their contact state, impacts flashed at the roller, and a strip of the rotor acceleration and
the swing with a moving cursor.

Each frame draws the mechanism through :func:`cpva_mbs.plots.mechanism.mechanism_artists`
(every morphology draws itself) at a simulated time ``t_k = start + k * speed / fps``:

- the swings are the stored swings interpolated linearly at ``t_k`` (a compact result keeps
  them at 8 samples per period of the band's top order in the steady window, 4 x coarser
  before it);
- ``frame="rotor"`` (default) draws in the rotor's frame, so the swing is what moves;
  ``"ground"`` turns the drawing by the rotor's angle (its stored coordinate, else the
  integral of its speed);
- a roller's colour is its contact state at ``t_k`` (zero-order hold of the stored states:
  ``meta["history"]["contact_state_changes"]`` of a compact result, else
  ``Result.extra["<roller>.contact_state"]`` at :attr:`~cpva_mbs.run.results.Result.diagnostics_time`);
- a star marks a roller that was in an impact (state code ``IMPACT``, or a cap force > 0)
  at any stored sample since the previous frame, so an impact shorter than a frame still
  flashes for one frame (a group simulated by one representative: every pendulum's roller
  shows the representative's state and impacts);
- the title shows the time, and for a run-up or a start-up the rotor speed in rpm.

Frames are rendered headless (Agg) and written atomically: GIF with Pillow (a matplotlib
dependency; every frame is held in memory as 1 byte per pixel until the file is written), MP4
with ``imageio-ffmpeg`` when it is installed (frames are streamed to ffmpeg).
"""
from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from cpva_mbs.contact.states import IMPACT
from cpva_mbs.core.errors import LimitError, ModelError
from cpva_mbs.core.options import NO_LIMITS_ENV, limits_enabled
from cpva_mbs.model.labels import groups, pendula, pendulum_label

if TYPE_CHECKING:
    from cpva_mbs.model.spec import Model
    from cpva_mbs.run.results import Result

MAX_FRAMES = 10_000
"""Frames of one animation (400 s of video at 25 frames/s); ``--no-limits`` (``limits=False``,
``CPVA_MBS_NO_LIMITS=1``) lifts it. A GIF holds every frame in memory until it is written
(about 0.33 MB per frame at the default size)."""
FRAMES = ("rotor", "ground")
"""Frames of reference an animation draws in."""
FORMATS = (".gif", ".mp4")
"""Output formats, by the file's suffix."""
FIGURE_SIZE_IN = (6.4, 8.0)
"""Width and height of a frame, inches (512 x 640 pixels at the default 80 dpi)."""
DEFAULT_DPI = 80
STRIP_POINTS = 2000
"""Points per curve of the strip (a min/max envelope of the stored samples)."""
IMPACT_MARKER = {"marker": "*", "markersize": 20, "color": "red", "markeredgecolor": "darkred", "zorder": 20}


# -- frame times -------------------------------------------------------------------------
def frame_times(result: Result, *, start: float | None = None, end: float | None = None, speed: float = 1.0,
                fps: float = 25.0, limits: bool | None = None, flags: Mapping[str, str] | None = None) -> np.ndarray:
    """Simulated times of the frames, s: ``start + k * speed / fps`` for
    ``k = 0 .. round(fps * (end - start) / speed) - 1`` (at least one frame).

    Parameters
    ----------
    start, end : float, optional
        Window, s (default: the whole run); inside the stored time axis.
    speed : float
        Simulated seconds per second of video (0.1: ten times slower than real time).
    fps : float
        Frames per second of video.
    limits : bool, optional
        ``False`` lifts :data:`MAX_FRAMES`; default: on unless ``$CPVA_MBS_NO_LIMITS`` is set.
    flags : mapping, optional
        How messages name the parameters (``{"start": "--start", ...}``).

    Raises
    ------
    ModelError
        A window outside the run or empty, a speed or frame rate not > 0
        (:class:`~cpva_mbs.core.errors.LimitError` beyond :data:`MAX_FRAMES`).
    """
    name = {"start": "start", "end": "end", "speed": "speed", "fps": "fps", "no_limits": "limits=False",
            **(flags or {})}
    t = np.asarray(result.time, float)
    if not len(t):
        raise ModelError("the result holds no samples", field=name["start"])
    t0, t1 = float(t[0]), float(t[-1])
    for key, value in (("speed", speed), ("fps", fps)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ModelError(f"expected a number > 0, got {value!r}", field=name[key])
    a = t0 if start is None else float(start)
    b = t1 if end is None else float(end)
    tol = 1e-9 * max(1.0, abs(t1))
    for key, value in (("start", a), ("end", b)):
        if not (math.isfinite(value) and t0 - tol <= value <= t1 + tol):
            raise ModelError(f"{value!r} s is outside the run ({t0:g} to {t1:g} s)", field=name[key])
    if not b > a:
        raise ModelError(f"the window {a:g} to {b:g} s is empty: expected end > start", field=name["end"])
    count = max(1, int(round(fps * (b - a) / speed)))
    if limits_enabled(limits) and count > MAX_FRAMES:
        raise LimitError(f"{count:,} frames ({b - a:g} s at speed {speed:g} and {fps:g} frames/s) exceed the limit of "
                         f"{MAX_FRAMES:,}; shorten the window, raise the speed or lower the frame rate; "
                         f"{name['no_limits']} (or {NO_LIMITS_ENV}=1) renders it anyway", field=name["start"])
    return a + np.arange(count) * (speed / fps)


# -- what each frame shows ---------------------------------------------------------------
def pose_series(result: Result, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Samples ``(time s, value)`` of channel ``name``'s value for drawing poses: the stored
    samples, and where a compact result keeps a finer track of its values (before its steady
    window, ``meta["history"]["track"]``) the track's instead."""
    t = np.asarray(result.time, float)
    x = result.channel(name, 0)
    track = result.history.get("track") or {}
    if track.get("values") and name in track.get("channels", ()):
        xx = np.asarray(track["values"], float)[:, list(track["channels"]).index(name)]
        tt = float(track["start"]) + np.arange(len(xx)) * float(track["step"])
        after = t > tt[-1]
        return np.concatenate([tt, t[after]]), np.concatenate([xx, x[after]])
    return t, x


def swings_at(result: Result, times: np.ndarray) -> np.ndarray:
    """Every pendulum's swing at ``times`` (interpolated linearly in :func:`pose_series`), rad,
    shape (frames, pendula)."""
    names = result.roles.get("swing", [])
    if not names:
        return np.zeros((len(times), 0))
    return np.column_stack([np.interp(times, *pose_series(result, name)) for name in names])


def rotor_angle_at(result: Result, times: np.ndarray) -> np.ndarray:
    """The rotor's (absorber carrier's) angle at ``times``, rad: its stored coordinate
    (:func:`pose_series`), else the integral of its speed from 0 at the first sample."""
    t = np.asarray(result.time, float)
    try:
        ts, angle = pose_series(result, "rotor")
    except (KeyError, ValueError):
        ts, angle = t, None
    if angle is None or not np.isfinite(angle).all():
        speed = result.rotor_speed
        ts, angle = t, np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    return np.interp(times, ts, angle)


def rotor_rpm_at(result: Result, times: np.ndarray) -> np.ndarray:
    """The rotor's speed at ``times``, rpm (its stored rate, else the derivative of its angle)."""
    t = np.asarray(result.time, float)
    try:
        speed = result.rotor_speed
    except (KeyError, ValueError):
        speed = None
    if speed is None or not np.isfinite(speed).all():
        speed = np.gradient(result.rotor_angle, t)
    return np.interp(times, t, speed) * 60.0 / (2.0 * math.pi)


def roller_tags(result: Result) -> list[str]:
    """The rollers whose contact state is stored (``Result.extra`` signal prefixes such as
    ``"roller_slot[0].0.A"``)."""
    found = set((result.history.get("contact_state_changes") or {}).keys())
    found.update(k[: -len(".contact_state")] for k in result.extra if k.endswith(".contact_state"))
    return sorted(found)


def contact_states_at(result: Result, times: np.ndarray) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Each roller's contact state at ``times`` and whether it was in an impact since the
    previous frame.

    Returns
    -------
    states : dict
        ``{roller: codes}`` (:mod:`cpva_mbs.contact.states` codes, int array, one per time):
        the stored state holding from its sample to the next (zero-order hold); the first
        stored state before the first sample.
    impacts : dict
        ``{roller: bool array}``: a stored sample in ``(previous time, time]`` (for the first
        frame, one frame interval before it) in state ``IMPACT`` or with a cap force > 0, or
        the state at the time itself ``IMPACT``.
    """
    times = np.asarray(times, float)
    step = float(times[1] - times[0]) if len(times) > 1 else 0.0
    before = np.concatenate([[times[0] - step], times[:-1]]) if len(times) else times
    changes = result.history.get("contact_state_changes") or {}
    extra_t = np.asarray(result.diagnostics_time, float)
    states: dict[str, np.ndarray] = {}
    impacts: dict[str, np.ndarray] = {}
    for tag in roller_tags(result):
        if tag in changes:
            ts, codes = (np.asarray(v, float) for v in changes[tag])
        else:
            ts, codes = extra_t, np.asarray(result.extra[f"{tag}.contact_state"], float)
        at = np.clip(np.searchsorted(ts, times, side="right") - 1, 0, len(ts) - 1)
        now = codes[at].astype(int)
        flags = codes == IMPACT
        hit = _any_between(ts, flags, before, times)
        cap = result.extra.get(f"{tag}.cap_force")
        if cap is not None and len(cap) == len(extra_t):
            hit |= _any_between(extra_t, np.asarray(cap, float) > 0.0, before, times)
        states[tag] = now
        impacts[tag] = hit | (now == IMPACT)
    return states, impacts


def _any_between(ts: np.ndarray, flags: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Whether any ``flags[i]`` with ``lo < ts[i] <= hi``, per interval."""
    count = np.concatenate([[0], np.cumsum(flags.astype(np.int64))])
    return (count[np.searchsorted(ts, hi, side="right")] - count[np.searchsorted(ts, lo, side="right")]) > 0


def pose(model: Model, labels: list[str], swings: np.ndarray) -> dict[int, list[float]]:
    """The drawing's state ``{group index: swing of each pendulum}`` (the group's swing
    coordinate: rad, m of arc length for roller-path pendula) from one row of swings labelled
    with pendula of ``model`` (:func:`cpva_mbs.model.labels.pendula`; other labels are left
    out); a group simulated by one representative (fewer labels than pendula) gives every
    pendulum the representative's swing."""
    known = pendula(model)
    out: dict[int, dict[int, float]] = {}
    for label, value in zip(labels, swings):
        pendulum = known.get(label)
        if pendulum is not None:
            out.setdefault(pendulum.group, {})[pendulum.index] = float(value)
    state: dict[int, list[float]] = {}
    for g, group in enumerate(model.absorbers):
        given = out.get(g, {})
        if not given:
            continue
        if len(given) < group.count and len(given) == 1:
            state[g] = [next(iter(given.values()))] * group.count
        else:
            state[g] = [given[k] for k in sorted(given)]
    return state


def replicas(model: Model, tag: str, stored) -> list[str]:
    """``tag`` and, for a roller of pendulum 0 of a group simulated by one representative
    (``"<pendulum 0's label>.<roller>"``; no other pendulum of the group among the ``stored``
    tags), the same roller of every other pendulum of the group."""
    for label, group in groups(model).items():
        first = pendulum_label(label, 0) + "."
        roller = tag[len(first):]
        if tag.startswith(first) and roller and "." not in roller:
            others = [f"{pendulum_label(label, k)}.{roller}" for k in range(1, group.absorber.count)]
            return [tag] + [o for o in others if o not in stored]
    return [tag]


def roller_codes(model: Model, states: Mapping[str, np.ndarray], index: int) -> dict[str, int]:
    """``{roller tag: state code}`` at frame ``index``; a group simulated by one representative
    gives every pendulum the representative's state (:func:`replicas`)."""
    out: dict[str, int] = {}
    for tag, codes in states.items():
        for each in replicas(model, tag, states):
            out.setdefault(each, int(codes[index]))
    out.update({tag: int(codes[index]) for tag, codes in states.items()})
    return out


def is_speed_sweep(model: Model) -> bool:
    """Whether the run is a run-up or a start-up (``Rotor.start_up``; its title shows the rotor
    speed in rpm)."""
    return model.run_up is not None or model.rotor.start_up


def _envelope(t: np.ndarray, x: np.ndarray, points: int = STRIP_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """``(t, x)`` reduced to about ``points`` samples keeping each bucket's minimum and maximum."""
    if len(t) <= points:
        return t, x
    edges = np.linspace(0, len(t), points // 2 + 1).astype(int)
    kept: list[int] = []
    for a, b in zip(edges[:-1], edges[1:]):
        if b > a:  # the bucket's minimum and maximum, in time order
            kept.extend(sorted((a + int(np.argmin(x[a:b])), a + int(np.argmax(x[a:b])))))
    return t[kept], x[kept]


def _centre(artist) -> tuple[float, float] | None:
    """Data coordinates of a roller artist's centre (a circle patch, a line or a collection)."""
    if hasattr(artist, "center"):
        x, y = artist.center
        return float(x), float(y)
    if hasattr(artist, "get_xydata"):
        xy = np.asarray(artist.get_xydata(), float)
        return (float(xy[:, 0].mean()), float(xy[:, 1].mean())) if xy.size else None
    if hasattr(artist, "get_offsets"):
        xy = np.asarray(artist.get_offsets(), float)
        return (float(xy[:, 0].mean()), float(xy[:, 1].mean())) if xy.size else None
    return None


def roller_artists(artists: list) -> dict[str, Any]:
    """The artist of each roller among ``artists`` (of
    :func:`~cpva_mbs.plots.mechanism.mechanism_artists`, whose roller artists carry the roller's
    tag as their ``gid``): ``{tag: artist}``."""
    found = {}
    for artist in artists:
        key = artist.get_gid()
        if key and key not in found:
            found[key] = artist
    return found


# -- rendering ----------------------------------------------------------------------------
class _FixedLimits:
    """The mechanism axes as :func:`~cpva_mbs.plots.mechanism.mechanism_artists` sees them: patches
    and lines are added as plain artists, without updating the data limits (fixed once by
    :func:`~cpva_mbs.plots.mechanism.setup_mechanism_axes`; the limit update of every patch
    costs more than drawing it)."""

    def __init__(self, ax):
        self._ax = ax

    def add_patch(self, patch):
        return self._ax.add_artist(patch)

    def add_line(self, line):
        return self._ax.add_artist(line)

    def __getattr__(self, name):
        return getattr(self._ax, name)


class _Renderer:
    """One figure reused for every frame: the mechanism axes above the strips. The static
    part (axes, ticks, strip curves, legend) is rendered once and restored per frame; only the
    frame's artists (the mechanism, impact stars, cursors, heading) are drawn over it."""

    def __init__(self, result: Result, model: Model, times: np.ndarray, *, frame: str, dpi: float):
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        from cpva_mbs.contact.states import CONTACT_STATES
        from cpva_mbs.plots import mechanism

        self._mechanism = mechanism
        self.result, self.model, self.times, self.frame = result, model, times, frame
        width, height = (2 * int(round(0.5 * s * dpi)) for s in FIGURE_SIZE_IN)  # even pixels (video codecs)
        self.size = (width, height)
        self.fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        grid = self.fig.add_gridspec(3, 1, height_ratios=(5.0, 1.1, 1.1), hspace=0.45,
                                     left=0.15, right=0.97, top=0.92, bottom=0.07)
        self.ax = self.fig.add_subplot(grid[0])
        acc_ax = self.fig.add_subplot(grid[1])
        swing_ax = self.fig.add_subplot(grid[2], sharex=acc_ax)
        self.swings = swings_at(result, times)
        self.angle = rotor_angle_at(result, times) if frame == "ground" else np.zeros(len(times))
        self.rpm = rotor_rpm_at(result, times) if is_speed_sweep(model) else None
        self.states, self.impacts = contact_states_at(result, times)
        self.labels = result.pendulum_labels
        self.title = str(result.meta.get("title") or model.meta.title or "")
        step = float(times[1] - times[0]) if len(times) > 1 else 1e-3
        self.decimals = max(3, int(math.ceil(-math.log10(step))) + 1)
        # the mechanism axes: limits holding the rotor in any rotation, and the state colours
        mechanism.setup_mechanism_axes(self.ax, model, frame=frame, title="", legend=False)
        self.ax.tick_params(labelsize=7)
        self.ax.xaxis.label.set_fontsize(8)
        self.ax.yaxis.label.set_fontsize(8)
        if self.states:
            handles = [Patch(edgecolor="k", facecolor=mechanism.STATE_COLOURS[c], label=CONTACT_STATES[c])
                       for c in sorted(mechanism.STATE_COLOURS)]
            handles.append(Line2D([], [], ls="none", label="impact flash", **{**IMPACT_MARKER, "markersize": 9}))
            self.ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=len(handles),
                           fontsize=7, frameon=False, handlelength=1.2, columnspacing=1.0)
        # strips: the window's rotor acceleration and swings, with a cursor
        t = np.asarray(result.time, float)
        lo = max(int(np.searchsorted(t, times[0])) - 1, 0)
        hi = min(int(np.searchsorted(t, times[-1] + step, side="right")) + 1, len(t))
        acc = result.rotor_acceleration
        acc_ax.plot(*_envelope(t[lo:hi], acc[lo:hi]), lw=0.7, color="tab:blue")
        acc_ax.set_ylabel("rotor acc.\n[rad/s²]", fontsize=8)
        for name in result.roles.get("swing", []):
            ts, xs = pose_series(result, name)
            a = max(int(np.searchsorted(ts, times[0])) - 1, 0)
            b = min(int(np.searchsorted(ts, times[-1] + step, side="right")) + 1, len(ts))
            swing_ax.plot(*_envelope(ts[a:b], np.degrees(xs[a:b])), lw=0.7)
        swing_ax.set_ylabel("swing\n[deg]", fontsize=8)
        swing_ax.set_xlabel("time [s]", fontsize=8)
        for axis in (acc_ax, swing_ax):
            axis.tick_params(labelsize=7)
            axis.set_xlim(times[0], times[-1] + (step if len(times) > 1 else 0.0))
            axis.grid(alpha=0.3)
        acc_ax.tick_params(labelbottom=False)
        self.canvas.draw()  # the static part, once
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)
        self.cursors = [axis.axvline(times[0], color="red", lw=1.0, animated=True) for axis in (acc_ax, swing_ax)]
        self.heading = self.fig.suptitle("", fontsize=9)
        self.heading.set_animated(True)
        self.drawn: list = []
        self.keep_rollers = False
        """Whether :meth:`draw` maps every roller to its artist (``self.rollers``), else only in
        frames with an impact."""

    def draw(self, k: int) -> np.ndarray:
        """Render frame ``k``; returns its RGB pixels, shape (height, width, 3)."""
        for artist in self.drawn:
            artist.remove()
        state = pose(self.model, self.labels, self.swings[k])
        codes = roller_codes(self.model, self.states, k)
        artists = list(self._mechanism.mechanism_artists(
            _FixedLimits(self.ax), self.model, state, frame=self.frame, rotor_angle=float(self.angle[k]),
            contact_states=codes or None))
        hits = [each for tag, flags in self.impacts.items() if flags[k]
                for each in replicas(self.model, tag, self.impacts)]
        self.rollers = {}
        if codes and (hits or self.keep_rollers):  # which artist draws which roller
            self.rollers = roller_artists(artists)
        for tag in hits:
            centre = _centre(self.rollers[tag]) if tag in self.rollers else None
            if centre is not None:
                artists += self.ax.plot(*centre, **IMPACT_MARKER)
        self.drawn = artists
        t = float(self.times[k])
        for cursor in self.cursors:
            cursor.set_xdata([t, t])
        text = f"t = {t:.{self.decimals}f} s"
        if self.rpm is not None:
            text += f", {self.rpm[k]:.0f} rpm"
        self.heading.set_text(f"{self.title}\n{text} ({self.frame} frame)" if self.title else f"{text} ({self.frame} frame)")
        self.canvas.restore_region(self.background)
        for artist in sorted(artists, key=lambda a: a.get_zorder()):
            self.ax.draw_artist(artist)
        for cursor in self.cursors:
            cursor.axes.draw_artist(cursor)
        self.fig.draw_artist(self.heading)
        return np.asarray(self.canvas.buffer_rgba())[:, :, :3].copy()

    def close(self) -> None:
        self.fig.clear()


def animation_frame(result: Result, model: Model | None, index: int, *, start: float | None = None,
                    end: float | None = None, speed: float = 1.0, fps: float = 25.0, frame: str = "rotor",
                    dpi: float = DEFAULT_DPI, limits: bool | None = None):
    """Frame ``index`` of the animation :func:`animate` would write with these options, drawn:
    ``(figure, rollers, time)``, where ``rollers`` maps each roller tag to its artist and ``time`` is the frame's simulated time, s."""
    if frame not in FRAMES:
        raise ModelError(f"expected one of {', '.join(FRAMES)}, got {frame!r}", field="frame")
    times = frame_times(result, start=start, end=end, speed=speed, fps=fps, limits=limits)
    renderer = _Renderer(result, _model_of(result, model), times, frame=frame, dpi=dpi)
    renderer.keep_rollers = True
    renderer.draw(int(index))
    for artist in (*renderer.cursors, renderer.heading):  # shown when the figure is saved too
        artist.set_animated(False)
    return renderer.fig, renderer.rollers, float(times[int(index)])


def _model_of(result: Result, model: Model | None) -> Model:
    """``model``, else the one the result was simulated from (``Result.model``).

    Raises
    ------
    ModelError
        When neither is given.
    """
    if model is not None:
        return model
    if result.model is None:
        raise ModelError("the result holds no model to draw (Result.model is None: a result built without one, or a "
                         "file whose stored model does not load); pass the model", field="model")
    return result.model


def check_format(path: Path) -> str:
    """The output format of ``path`` (its suffix, one of :data:`FORMATS`); a ``.mp4`` needs
    imageio-ffmpeg.

    Raises
    ------
    ModelError
        Another suffix, or ``.mp4`` without imageio-ffmpeg (naming the package)."""
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ModelError(f"{path}: expected a file name ending in {' or '.join(FORMATS)}, got {path.suffix or 'none'!r}",
                         field="path")
    if suffix == ".mp4":
        import importlib.util

        if importlib.util.find_spec("imageio_ffmpeg") is None:
            raise ModelError(f"{path}: MP4 needs the package imageio-ffmpeg (python3 -m pip install imageio-ffmpeg); "
                             "a .gif needs nothing more", field="path")
    return suffix


def animate(result: Result, model: Model | None, path: str | Path, *, start: float | None = None,
            end: float | None = None, speed: float = 1.0, fps: float = 25.0, frame: str = "rotor",
            dpi: float = DEFAULT_DPI, limits: bool | None = None, flags: Mapping[str, str] | None = None) -> Path:
    """Write an animation of ``result`` to ``path`` (``.gif``, or ``.mp4`` with imageio-ffmpeg).

    Parameters
    ----------
    result : Result
        Full or compact (what the command line and studies store).
    model : Model or None
        The model that ran (``None``: the result's own, ``Result.model``).
    path : path
        Output file; written atomically (a temporary file beside it, then a rename).
    start, end : float, optional
        Window, s (default: the whole run).
    speed : float
        Simulated seconds per second of video (0.1: slow motion, ten times slower).
    fps : float
        Frames per second; the animation has ``round(fps * (end - start) / speed)`` frames
        (:func:`frame_times`), at most :data:`MAX_FRAMES` unless ``limits=False``.
    frame : {"rotor", "ground"}
        Draw in the rotor's frame (the swing moves) or the ground's (the rotor turns too).
    dpi : float
        Pixels per inch of the :data:`FIGURE_SIZE_IN` frame.
    limits : bool, optional
        ``False`` lifts :data:`MAX_FRAMES`.
    flags : mapping, optional
        How error messages name the parameters (the command line's flags).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ModelError
        A window outside the run, an unknown frame, a format not supported (naming the
        package MP4 needs), too many frames (:class:`~cpva_mbs.core.errors.LimitError`).
    """
    name = {"frame": "frame", "dpi": "dpi", **(flags or {})}
    if frame not in FRAMES:
        raise ModelError(f"expected one of {', '.join(FRAMES)}, got {frame!r}", field=name["frame"])
    check_dpi(dpi, name["dpi"])
    path = Path(path)
    suffix = check_format(path)
    times = frame_times(result, start=start, end=end, speed=speed, fps=fps, limits=limits, flags=flags)
    renderer = _Renderer(result, _model_of(result, model), times, frame=frame, dpi=dpi)
    try:
        frames = (renderer.draw(k) for k in range(len(times)))
        if suffix == ".gif":
            _write_gif(path, frames, fps)
        else:
            _write_mp4(path, frames, fps, renderer.size)
    finally:
        renderer.close()
    return path


def check_dpi(dpi: float, field: str = "dpi") -> None:
    """Refuse a frame resolution outside 10-600 pixels per inch (a ModelError naming ``field``)."""
    if not (isinstance(dpi, (int, float)) and math.isfinite(dpi) and 10 <= dpi <= 600):
        raise ModelError(f"expected a number from 10 to 600, got {dpi!r}", field=field)


def _write_gif(path: Path, frames, fps: float) -> None:
    """Every frame (RGB arrays) as a looping GIF, atomically."""
    from PIL import Image

    from cpva_mbs.core.fileio import atomic_open

    images = [Image.fromarray(rgb).quantize(colors=128, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
              for rgb in frames]
    with atomic_open(path, "wb") as fh:
        images[0].save(fh, format="GIF", save_all=True, append_images=images[1:], duration=1000.0 / fps, loop=0,
                       optimize=False, disposal=1)


def _write_mp4(path: Path, frames, fps: float, size: tuple[int, int]) -> None:
    """Every frame streamed to ffmpeg (imageio-ffmpeg) as H.264 MP4, atomically."""
    import imageio_ffmpeg

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".mp4", dir=path.parent)
    os.close(fd)
    try:
        writer = imageio_ffmpeg.write_frames(tmp, size, fps=fps, codec="libx264", pix_fmt_in="rgb24",
                                             macro_block_size=2, quality=7)
        writer.send(None)
        try:
            for rgb in frames:
                writer.send(np.ascontiguousarray(rgb))
        finally:
            writer.close()
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
