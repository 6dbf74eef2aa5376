"""Drawings of the mechanism in a pose: rotor (and DMF halves), every pendulum body, links or
rollers, slots with their edges, end caps (the stops) and roller-centre paths, at true scale in
mm.

Each morphology and rotor says what it looks like
(:meth:`cpva_mbs.components.morphologies.AbsorberGroup.mechanism_shapes`,
:meth:`cpva_mbs.components.rotors.base.Rotor.mechanism_shapes`: :class:`cpva_mbs.mechanics.shapes.Shape` lists
from its own kinematics and design functions); this module only draws them, by their role.

* :func:`plot_mechanism`: one pose as a figure;
* :func:`setup_mechanism_axes` and :func:`mechanism_artists`: the axes once, then the artists
  of a pose (what an animation redraws per frame);
* :func:`pose_from_result`: the pose of a stored result at one sample;
* :func:`model_shapes`: every shape of a model in a pose (rotor frame, m).

A pose (``state``) is None (every pendulum at its central pose, swing 0) or
``{group index: sequence of swings}`` (each in the group's swing coordinate, as its
``"swing"`` channels store it: rad for point-mass, trapezoidal and roller-slot pendula, m of
arc length for roller-path pendula); a group not in it is at its central pose, and one swing
for a group of several pendula sets all of them (a group simulated as one representative
stores one swing).
"""
from __future__ import annotations

import math
import weakref
from typing import Any, Mapping, Sequence

import numpy as np

from cpva_mbs.contact.states import CONTACT_STATES, IMPACT, LIFTED, ROLLING, SLIDING
from cpva_mbs.model.labels import pendulum_label
from cpva_mbs.plots.common import new_axes
from cpva_mbs.mechanics.shapes import ROLES, Shape

__all__ = ["FRAMES", "ROLE_STYLES", "STATE_COLOURS", "mechanism_artists", "model_shapes", "plot_mechanism",
           "pose_from_result", "rotor_radius", "setup_mechanism_axes"]

STATE_COLOURS: dict[int, str] = {ROLLING: "tab:green", SLIDING: "tab:orange", LIFTED: "tab:blue", IMPACT: "tab:red"}
"""Fill of a roller per contact state (the codes of :mod:`cpva_mbs.contact.states`)."""

ROLLER_FILL = "white"
"""Fill of a roller without a contact state."""

ROLE_STYLES: dict[str, dict[str, Any]] = {
    "rotor": {"edgecolor": "0.35", "facecolor": "none", "lw": 1.2, "zorder": 1},
    "flywheel": {"edgecolor": "tab:purple", "facecolor": "none", "lw": 1.0, "zorder": 1},
    "slot": {"edgecolor": "k", "facecolor": "0.92", "lw": 0.8, "zorder": 2},
    "path": {"edgecolor": "tab:blue", "ls": "--", "lw": 0.7, "zorder": 3},
    "stop": {"edgecolor": "tab:red", "lw": 1.6, "zorder": 3},
    "body": {"edgecolor": "tab:brown", "facecolor": "#f4b76b", "lw": 1.0, "zorder": 4},
    "link": {"edgecolor": "0.2", "lw": 1.8, "zorder": 5},
    "roller": {"edgecolor": "k", "facecolor": ROLLER_FILL, "lw": 0.9, "zorder": 6},
    "pivot": {"edgecolor": "k", "facecolor": "k", "lw": 0.5, "zorder": 7},
}
"""Matplotlib style of each shape role (edge colour, fill, line width and style, drawing order)."""

ROLE_NAMES = {"rotor": "rotor", "flywheel": "DMF primary, arc springs", "slot": "slot", "path": "roller-centre path",
              "stop": "slot end (stop)", "link": "link / rod", "body": "pendulum body", "roller": "roller",
              "pivot": "joint"}
"""Legend entry of each role."""

FRAMES = ("rotor", "ground")
"""``"rotor"``: drawn in the rotor frame (the rotor fixed, the swing visible); ``"ground"``: every
shape turned by the rotor's angle."""

ROTOR_MARGIN = 1.08
"""The rotor outline's radius over the absorbers' outermost point in the central pose."""

_MM = 1e3


# -- shapes of a model ----------------------------------------------------------------------
def _swings(model, state) -> list[list[float]]:
    """Per group the swing of each pendulum (the group's swing coordinate) from ``state``."""
    groups = model.absorbers
    out = [[0.0] * group.count for group in groups]
    if state is None:
        return out
    if not isinstance(state, Mapping):
        raise ValueError(f"state: expected None or {{group index: swings}}, got {type(state).__name__}")
    for key, swings in state.items():
        if isinstance(key, bool) or not isinstance(key, (int, np.integer)) or not 0 <= key < len(groups):
            raise ValueError(f"state: expected group indices 0 .. {len(groups) - 1} as keys, got {key!r}")
        group = groups[int(key)]
        try:
            values = np.atleast_1d(np.asarray(swings, dtype=float)).ravel()
        except (TypeError, ValueError):
            raise ValueError(f"state: group {key}: expected numbers (the group's swing coordinate), got {swings!r}") from None
        if len(values) == 1:
            values = np.repeat(values, group.count)
        if len(values) != group.count:
            raise ValueError(f"state: group {key} ({group.morphology}, {group.count} pendula): expected "
                             f"{group.count} swings (or 1 for all), got {len(values)}")
        out[int(key)] = [float(v) for v in values]
    return out


_RADII: dict[int, tuple[Any, float | None]] = {}
"""rotor_radius per model (by id, with a weak reference that tells a reused id apart)."""


def rotor_radius(model) -> float | None:
    """Radius of the drawn rotor outline, m: :data:`ROTOR_MARGIN` times the absorbers' outermost
    point with every pendulum at its central pose; None without absorbers (computed once per
    model: every frame of an animation draws the same outline)."""
    known = _RADII.get(id(model))
    if known is not None and known[0]() is model:
        return known[1]
    radius = _rotor_radius(model)
    try:
        _RADII[id(model)] = (weakref.ref(model, lambda _, key=id(model): _RADII.pop(key, None)), radius)
    except TypeError:  # an object without weak references: not kept
        pass
    return radius


def _rotor_radius(model) -> float | None:
    extent = 0.0
    for g, group in enumerate(model.absorbers):
        label = model.group_label(g)
        for k in range(group.count):
            extent = max([extent] + [s.extent() for s in group.mechanism_shapes(0.0, k, label)])
    return ROTOR_MARGIN * extent if extent > 0.0 else None


def _group_shapes(model, state) -> list[tuple[Shape, str | None]]:
    """``(shape, fallback tag)`` of every shape in the pose (rotor frame, m): the rotor's first,
    then each group's pendula. A roller of a group simulated as one representative falls back
    on the same roller of pendulum 0 (the only one whose signals are stored)."""
    out: list[tuple[Shape, str | None]] = [(s, None) for s in model.rotor.mechanism_shapes(rotor_radius(model))]
    for g, (group, swings) in enumerate(zip(model.absorbers, _swings(model, state))):
        label = model.group_label(g)
        representative = not group.simulate_each
        for k, swing in enumerate(swings):
            prefix = pendulum_label(label, k) + "."
            for shape in group.mechanism_shapes(swing, k, label):
                fallback = None
                if representative and k > 0 and shape.tag.startswith(prefix):
                    fallback = pendulum_label(label, 0) + "." + shape.tag[len(prefix):]
                out.append((shape, fallback))
    return out


def model_shapes(model, state=None) -> list[Shape]:
    """Every :class:`~cpva_mbs.mechanics.shapes.Shape` of ``model`` in the pose ``state`` (module notes),
    rotor frame, m: the rotor's (outline of :func:`rotor_radius`), then each group's pendula."""
    return [shape for shape, _ in _group_shapes(model, state)]


# -- drawing ---------------------------------------------------------------------------------
def _check_frame(frame: str, rotor_angle: float) -> float:
    if frame not in FRAMES:
        raise ValueError(f"frame: expected one of {', '.join(FRAMES)}, got {frame!r}")
    angle = float(rotor_angle)
    if not math.isfinite(angle):
        raise ValueError(f"rotor_angle: expected a finite angle (rad), got {rotor_angle!r}")
    return angle


def _state_code(value) -> int:
    code = float(value)
    if not (math.isfinite(code) and round(code) in CONTACT_STATES and code == round(code)):
        raise ValueError(f"contact_states: expected codes {sorted(CONTACT_STATES)} "
                         f"({', '.join(CONTACT_STATES.values())}), got {value!r}")
    return int(round(code))


def _artist(shape: Shape, style: dict, alpha: float, facecolor: str | None = None):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Polygon

    edge = style.get("edgecolor", "k")
    kwargs = {"lw": style.get("lw", 1.0), "zorder": style.get("zorder", 1), "alpha": alpha}
    if shape.kind == "polyline":
        pts = shape.points * _MM
        return Line2D(pts[:, 0], pts[:, 1], color=edge, ls=style.get("ls", "-"), **kwargs)
    face = facecolor if facecolor is not None else style.get("facecolor", "none")
    if shape.kind == "circle":
        return Circle(tuple(shape.centre * _MM), shape.radius * _MM, edgecolor=edge, facecolor=face,
                      ls=style.get("ls", "-"), **kwargs)
    return Polygon(shape.points * _MM, closed=True, edgecolor=edge, facecolor=face, ls=style.get("ls", "-"), **kwargs)


def mechanism_artists(ax: Any, model, state=None, *, frame: str = "rotor", rotor_angle: float = 0.0,
                      contact_states: Mapping[str, float] | None = None, alpha: float = 1.0) -> list:
    """Draw ``model`` in the pose ``state`` (module notes) into ``ax`` (mm); returns the
    artists added (an animation removes them, ``artist.remove()``, and draws the next frame).

    Parameters
    ----------
    ax : matplotlib Axes
        Set up once with :func:`setup_mechanism_axes` (limits, aspect, labels, legend).
    model : cpva_mbs.Model
    state : None or dict
        ``{group index: swings}`` (module notes).
    frame : str
        ``"rotor"`` (default: the rotor fixed) or ``"ground"`` (everything turned
        counter-clockwise by ``rotor_angle``).
    rotor_angle : float
        The rotor's angle, rad (the ``"rotor"`` channel); used in the ground frame only.
    contact_states : dict, optional
        ``{roller tag: state code}`` (:mod:`cpva_mbs.contact.states` codes, e.g. the stored
        ``<roller>.contact_state`` at one sample): each roller filled with its
        :data:`STATE_COLOURS` entry (a roller not in it: :data:`ROLLER_FILL`, unless its group
        runs as one representative and pendulum 0's same roller is given).
    alpha : float
        Opacity of every artist (0-1), e.g. faded poses overlaid on a central one.

    Raises
    ------
    ValueError
        A bad ``state``, ``frame``, ``rotor_angle`` or state code, or a swing the morphology
        cannot take (beyond its mechanism's range).
    """
    angle = _check_frame(frame, rotor_angle)
    states = {str(k): _state_code(v) for k, v in (contact_states or {}).items()}
    artists = []
    for shape, fallback in _group_shapes(model, state):
        if frame == "ground" and angle != 0.0:
            shape = shape.rotated(angle)
        face = None
        if shape.role == "roller":
            code = states.get(shape.tag, states.get(fallback) if fallback is not None else None)
            face = STATE_COLOURS[code] if code is not None else ROLLER_FILL
        # add_artist: the limits are setup_mechanism_axes' (add_patch's limit update of every
        # outline vertex would cost most of a frame)
        artist = _artist(shape, ROLE_STYLES[shape.role], alpha, face)
        if shape.role == "roller" and shape.tag:
            artist.set_gid(shape.tag)  # a roller's artist is found by its signal prefix (animation)
        artists.append(ax.add_artist(artist))
    return artists


def _legend_handles(roles: Sequence[str], states: Sequence[int]) -> list:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = []
    for role in ROLES:
        if role not in roles:
            continue
        style = ROLE_STYLES[role]
        if role in ("path", "stop", "link"):
            handles.append(Line2D([], [], color=style["edgecolor"], ls=style.get("ls", "-"), lw=style["lw"],
                                  label=ROLE_NAMES[role]))
        else:
            face = style.get("facecolor", "none")
            handles.append(Patch(edgecolor=style["edgecolor"], facecolor=face, lw=style["lw"], label=ROLE_NAMES[role]))
    for code in states:
        handles.append(Patch(edgecolor="k", facecolor=STATE_COLOURS[code], label=f"roller {CONTACT_STATES[code]}"))
    return handles


def setup_mechanism_axes(ax: Any, model, *, frame: str = "rotor", title: str | None = None,
                         contact_states: Mapping[str, float] | None = None, legend: bool = True) -> None:
    """Set up ``ax`` for drawings of ``model``: equal aspect, true scale in mm, limits holding the
    whole rotor in any rotation (a square about the axis), axis labels, a title (default: the
    model's title and the frame) and a legend of the roles drawn, with the contact-state colours
    of :data:`STATE_COLOURS` when ``contact_states`` is given (also an empty dict: an
    animation's first frame) and the model has rollers."""
    _check_frame(frame, 0.0)
    shapes = model_shapes(model)
    reach = max([s.extent() for s in shapes] + [1e-3]) * 1.05 * _MM
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.grid(True, alpha=0.25)
    where = "rotor frame" if frame == "rotor" else "ground frame"
    ax.set_title(title if title is not None else f"{model.meta.title}\nmechanism ({where})", fontsize=10)
    if legend:
        roles = {s.role for s in shapes}
        states = list(STATE_COLOURS) if contact_states is not None and "roller" in roles else []
        ax.legend(handles=_legend_handles(sorted(roles), states), loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  fontsize="small", frameon=False)


def plot_mechanism(model, state=None, *, ax: Any = None, frame: str = "rotor", rotor_angle: float = 0.0,
                   contact_states: Mapping[str, float] | None = None, title: str | None = None) -> Any:
    """Draw ``model`` in one pose; returns the matplotlib Figure (axes in mm, equal aspect, true
    scale, a legend of roles and contact states).

    Parameters
    ----------
    model : cpva_mbs.Model
    state : None or dict
        None: every pendulum at its central pose (swing 0); ``{group index: swings}`` (module
        notes; e.g. :func:`pose_from_result`).
    ax : matplotlib Axes, optional
        Drawn into; default a new figure.
    frame, rotor_angle, contact_states :
        As :func:`mechanism_artists`.
    title : str, optional
        Default: the model's title and the frame.
    """
    _check_frame(frame, rotor_angle)
    ax = new_axes(ax, (8.5, 6.5), layout="constrained")
    setup_mechanism_axes(ax, model, frame=frame, title=title, contact_states=contact_states)
    mechanism_artists(ax, model, state, frame=frame, rotor_angle=rotor_angle, contact_states=contact_states)
    return ax.figure


def pose_from_result(result, index: int) -> dict[int, list[float]]:
    """The pose of a stored result at sample ``index`` of ``result.time``:
    ``{group index: [swing of each stored pendulum]}`` from its ``"swing"`` channels, each a
    pendulum of the result's model (``Result.pendula``), in the group's swing coordinate. A
    group simulated as one representative stores one swing, which :func:`plot_mechanism` gives
    all its pendula.

    Raises
    ------
    ValueError
        ``index`` not a sample of the result, or a swing channel that is no pendulum of the
        result's model (or a result without a model).
    """
    n = len(result.time)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not -n <= index < n:
        raise ValueError(f"index: expected a sample index -{n} .. {n - 1} of the result, got {index!r}")
    known = result.pendula
    out: dict[int, dict[int, float]] = {}
    for name in result.roles.get("swing", []):
        pendulum = known.get(name)
        if pendulum is None:
            whose = "the result's model" if result.model is not None else "a result without a model (Result.model None)"
            raise ValueError(f"result: swing channel {name!r} is no pendulum of {whose}")
        terms = result.channels[name]["terms"]  # the channel's value at this sample only
        value = float(sum(float(c) * result.q[int(index), int(i)] for i, c in terms))
        out.setdefault(pendulum.group, {})[pendulum.index] = value
    return {g: [swings[k] for k in sorted(swings)] for g, swings in sorted(out.items())}
