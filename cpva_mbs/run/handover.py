"""Mid-run hand-over between contact models (``contact_model = "auto"``).

A roller group with ``"auto"`` runs on the cheap ideal-rolling model (one coordinate per
pendulum, explicit RK67 at the swing's step) for as long as rolling holds. At the first sample
where it would not (a roller lifting off, sliding or reaching its slot end: the rolling
model's own motion checks), the run continues *from the state at that sample* on the
penalty model (rollers on penalty contact with stick-slip friction, generalized-alpha at its
own step): the group maps the state, each roller pressed in by the static deflection of its
recovered normal force and its stiction creep carrying the recovered friction force, the
four-bar's pin closed exactly (:meth:`RollerSlotGroup.to_penalty_state`). While the penalty
model runs, every roller's ``rolling_margin`` is watched; once every roller of the group has
been back on its outer edge, sticking, with friction to spare and clear of the caps for
:data:`HANDBACK_DWELL` s, the group hands back to rolling at the next output sample
(:meth:`to_rolling_state`). Slip, lift-off and impacts therefore cost the penalty model's
price only while they last.

The result has the layout of the penalty model (every coordinate of every roller): the rolling
stretches are expanded into it (:meth:`expand_rolling`: the rollers at their static
deflection, rolling, with the recovered forces), so the contact signals run through the whole
history. Rolling stretches are sampled at the output step, penalty stretches at the penalty
step (analyses resample by spline). ``meta["handovers"]`` lists every switch (time, group,
pendulum, roller, from, to, reason) and ``meta["segments"]`` every stretch with its model,
step and wall time.
"""
from __future__ import annotations

import dataclasses
import logging
import math
import numpy as np

from cpva_mbs.core.collection import paused_collection
from cpva_mbs.core.errors import ModelError
from cpva_mbs.run.assembly import build_tree
from cpva_mbs.run.exudyn import RawSolution, evaluate_diagnostics, solve
from cpva_mbs.run.stepping import default_step, model_solver

logger = logging.getLogger(__name__)

HANDBACK_DWELL = 0.005
"""s for which every roller of a group must satisfy its rolling conditions before the group
hands back to rolling: several periods of the contact's normal and tangential modes
(0.1-1 ms), so that an impact's ringing and the stiction's re-sticking have settled."""
MAX_DWELL = 0.5
"""s: the longest dwell a group reaches after hand-backs that failed at once (each doubles it)."""
FIRST_CHUNK = 0.1
"""s of rolling run first after a hand-back (then doubling): a violation found after the run
wastes at most the rest of its chunk."""
MONITOR_STEPS = 5
"""Penalty steps between two evaluations of the rolling conditions."""


EVENT_SOLVER = "rk44"
"""The explicit solver of the event model's stretches (its step resolves the normal contact
mode; RK44 is stable to about 2.8 / omega, above the 12 kHz rocking mode at that step)."""


@dataclasses.dataclass
class _Segment:
    time: np.ndarray
    columns: tuple  # (q, q_t, q_tt) in the canonical layout, each a list of per-coordinate columns
    states: dict  # canonical state name -> array
    diagnostics: dict


def run_hybrid(model, *, end_time: float, step: float | None, progress=None):
    """Run ``model``, whose roller groups with ``contact_model = "auto"`` switch between their
    rolling model and their ``event_model`` mid-run (module docstring), and whose groups with
    ``contact_model = "events"`` run on the event model throughout. Returns ``(model_run,
    tree, raw, log)``: the model and tree of the result's layout (every such group on the
    penalty model's coordinates; or, when rolling held throughout, the rolling model itself),
    a :class:`RawSolution` on that layout and ``{"handovers": [...], "segments": [...]}``."""
    managed = [g for g, group in enumerate(model.absorbers)
               if group.contact_model in ("auto", "events")]
    auto = [g for g in managed if model.absorbers[g].contact_model == "auto"]
    detailed = {g: (model.absorbers[g].event_model if g in auto else "events") for g in managed}
    for g in managed:
        if detailed[g] == "events" and not model.rotor.contact_events:
            which = "event_model" if g in auto else "contact_model"
            raise ModelError(f"the contact-event model runs with the rotor in one explicit ODE, on a rotor whose "
                             f"links all turn about its axis (rigid, DMF, driveline), not on a {model.rotor.type!r} "
                             f"rotor: give {which} = 'penalty'",
                             source=model.path, field=f"absorbers[{g}].{which}")
    variant = {g: {m: model.absorbers[g].with_contact_model(m) for m in {"rolling", "penalty", detailed[g]}}
               for g in managed}
    mode = {g: ("rolling" if g in auto else "events") for g in managed}

    def model_for(modes):
        groups = list(model.absorbers)
        for g in managed:
            groups[g] = variant[g][modes[g]]
        return dataclasses.replace(model, absorbers=tuple(groups))

    canonical = model_for({g: "penalty" for g in managed})
    canon_tree = build_tree(canonical)
    names = [link.name for link in canon_tree.links]
    grid = step if step is not None else (model.simulation.step or default_step(model_for({g: "rolling" for g in managed})))
    # the detailed stretches resolve the contact's normal mode (impacts, lift-off, landings),
    # with a whole number of steps per output sample
    raw_detail = min([model.absorbers[g].event_step(model.speed) for g in managed] + [grid])
    per_sample = math.ceil(grid / raw_detail - 1e-9)
    detail_step = grid / per_sample
    # the monitor runs every few steps, and on every output sample
    monitor_every = max(d for d in range(1, MONITOR_STEPS + 1) if per_sample % d == 0)
    labels = {g: model.group_label(g) for g in managed}
    pendula = {g: model.absorbers[g].pendulum_names(labels[g]) for g in managed}

    # the state carried from segment to segment: {link name: (q, v)}, {state name: value}
    links_now: dict = {}
    states_now: dict = {}
    memo: dict = {}  # per-roller slip coordinates kept across hand-overs
    dwell = {g: HANDBACK_DWELL for g in managed}
    handed_back_at = {g: None for g in managed}
    before_handback: dict = {}  # group -> the detailed state it last handed back from
    handovers, segments, pieces = [], [], []
    t_now, chunk = 0.0, math.inf  # the first rolling run goes to the end unless rolling fails
    failure = None
    while t_now < end_time - 1e-9 * max(end_time, 1.0):
        current = model_for(mode)
        tree = build_tree(current)
        for link in tree.links:  # the state reached so far (initial values at t = 0)
            if link.name in links_now:
                link.q0, link.v0 = links_now[link.name]
        for state in tree.states:
            if state.name in states_now:
                state.initial = states_now[state.name]
        on_detail = [g for g in managed if mode[g] != "rolling"]
        kinds = {mode[g] for g in on_detail}
        if len(kinds) > 1:
            raise ValueError("groups on the event model and on the penalty model cannot run side by side (explicit "
                             "and implicit solvers): give every roller group the same event_model")
        if on_detail:
            if end_time - t_now < 0.5 * detail_step:  # what is left is less than half a step
                break
            seg_step, seg_end = detail_step, end_time
            solver = "generalized_alpha" if kinds == {"penalty"} else EVENT_SOLVER
        else:
            solver = model_solver(current)
            seg_end = min(end_time, t_now + chunk) if auto else end_time
            if end_time - seg_end < 0.5 * grid:
                seg_end = end_time
            # a hand-back may leave the output grid: whole steps of at most the grid's to the end
            seg_step = (seg_end - t_now) / max(1, math.ceil((seg_end - t_now) / grid - 1e-9))
        watched = {g: pendula[g] for g in on_detail if g in auto}
        monitor = _monitor(tree, watched, dwell, t_now, grid, seg_step) if watched else None
        raw = solve(tree, start_time=t_now, end_time=seg_end, step=seg_step, solver=solver, progress=progress,
                    output_step=grid if not on_detail else None, monitor=monitor,
                    monitor_period=monitor_every * seg_step if monitor else None)
        violation = raw.info.get("violation") if not raw.ok else None
        rolling_violation = violation is not None and violation.get("kind") == "rolling" and bool(auto)
        segments.append({"start_s": t_now, "end_s": float(raw.time[-1]) if len(raw.time) else t_now,
                         "models": {labels[g]: mode[g] for g in managed}, "step_s": seg_step, "solver": solver,
                         "wall_time_s": raw.wall_time})
        if not raw.ok and not rolling_violation:
            failure = raw
        if not handovers and (raw.ok or failure is not None) and not on_detail and t_now == 0.0:
            # rolling held throughout (or failed for another reason): the plain rolling result
            return current, tree, raw, {"handovers": [], "segments": segments}
        if len(raw.time):
            pieces.append(_to_canonical(raw, tree, canon_tree, names, managed, mode, pendula, memo, variant))
        if failure is not None:
            break
        # the state at the last kept sample, named as in this segment's tree
        if len(raw.time):
            links_now = {link.name: (float(raw.q[-1, i]), float(raw.q_t[-1, i])) for i, link in enumerate(tree.links)}
            states_now = {name: float(values[-1]) for name, values in raw.states.items()}
            last = {name: float(values[-1]) for name, values in raw.diagnostics.items()}
            t_now = float(raw.time[-1])
        else:
            links_now = {link.name: (link.q0, link.v0) for link in tree.links}
            states_now = {state.name: float(state.initial) for state in tree.states}
            last = {}
        if rolling_violation:
            g = _group_of(violation.get("pendulum"), labels)
            if g is None or mode[g] != "rolling":
                failure = raw
                break
            if handed_back_at[g] is not None and t_now - handed_back_at[g] <= 2.0 * grid:
                dwell[g] = min(2.0 * dwell[g], MAX_DWELL)  # rolling failed at once: wait longer next time
            target = detailed[g]
            if len(raw.time):
                for name in pendula[g]:
                    swing = links_now[name]
                    new_links, new_states = variant[g]["penalty"].to_penalty_state(name, swing[0], swing[1], last, memo)
                    if target == "events":
                        new_links, new_states = variant[g]["events"].penalty_to_events(name, new_links), {}
                    links_now.update(new_links)
                    states_now.update(new_states)
            elif g in before_handback:  # rolling failed at its first sample: the state it came from
                links_now.update(before_handback[g][0])
                states_now.update(before_handback[g][1])
            # else: at t = 0 the detailed model starts from its own initial state
            mode[g] = target
            handovers.append({"time_s": t_now, "group": labels[g], "pendulum": violation.get("pendulum"),
                              "roller": violation.get("roller"), "from": "rolling", "to": target,
                              "condition": violation.get("condition"), "reason": violation.get("message")})
            logger.info("%s: hand-over at %.6g s from rolling to %s: %s", labels[g], t_now, target,
                        violation.get("message") or violation.get("condition"))
            continue
        stop = raw.info.get("monitor_stop")
        if stop is not None:
            for g in monitor.groups:
                mine = tuple(label + "." for label in pendula[g])
                before_handback[g] = ({k: v for k, v in links_now.items() if k.startswith(mine)},
                                      {k: v for k, v in states_now.items() if k.startswith(mine)})
                source = mode[g]
                for name in pendula[g]:
                    own = {k: v for k, v in links_now.items() if k.startswith(name + ".")}
                    if source == "events":
                        columns = {k: (q, v, 0.0) for k, (q, v) in own.items()}
                        own = {k: (float(c[0]), float(c[1]))
                               for k, c in variant[g]["events"].events_to_penalty(name, columns).items()}
                    new_links, new_memo = variant[g]["penalty"].to_rolling_state(name, own, states_now)
                    links_now.update(new_links)
                    memo.update(new_memo)
                mode[g] = "rolling"
                handed_back_at[g] = t_now
                handovers.append({"time_s": t_now, "group": labels[g], "pendulum": None, "roller": None,
                                  "from": source, "to": "rolling", "condition": "rolling_holds",
                                  "reason": stop["reason"]})
                logger.info("%s: hand-back at %.6g s from %s to rolling: %s", labels[g], t_now, source, stop["reason"])
            chunk = FIRST_CHUNK
        else:
            chunk *= 2.0
    with paused_collection():  # many arrays and dict entries, no cycles
        raw = _join(pieces, canon_tree, names, failure, segments)
    return canonical, canon_tree, raw, {"handovers": handovers, "segments": segments}


def _group_of(pendulum: str | None, labels: dict) -> int | None:
    if pendulum is None:
        return None
    for g, label in labels.items():
        if pendulum == label or pendulum.startswith(label + "."):
            return g
    return None


def _monitor(tree, pendula: dict, dwell: dict, t_start: float, grid: float, step: float):
    """The detailed segment's monitor: stops at the first output sample (a whole number of
    ``grid`` s after ``t_start``, to within half the segment's ``step``) at which every roller
    of a group has met its rolling conditions for the group's dwell; ``monitor.groups`` then
    names the groups."""
    from cpva_mbs.core.xmath import PYMATH

    kernels = {g: [k for name in names for k in tree.handback.get(name, [])] for g, names in pendula.items()}
    since = {g: None for g in pendula}

    def monitor(t, q, q_t):
        ready = []
        for g, group_kernels in kernels.items():
            if group_kernels and all(k(PYMATH, t, q, q_t) > 0.0 for k in group_kernels):
                since[g] = t if since[g] is None else since[g]
                if t - since[g] >= dwell[g] - 1e-12:
                    ready.append(g)
            else:
                since[g] = None
        # resume rolling on the output grid (within half a detailed step: generalized-alpha may
        # have shortened a step), so that the result's samples stay on it
        phase = (t - t_start) / grid
        if not ready or abs(phase - round(phase)) * grid > 0.5 * step:
            return None
        monitor.groups = ready
        return (f"every roller rolling again (on its edge, sticking, friction use below its hand-back limit, clear "
                f"of the caps) for {min(dwell[g] for g in ready) * 1e3:.3g} ms")

    monitor.groups = []
    return monitor


def _to_canonical(raw: RawSolution, tree, canon_tree, names, managed, mode, pendula, memo, variant) -> _Segment:
    """One segment's samples in the canonical (penalty) layout, with its diagnostics: the
    canonical tree's kernels on them, overridden by the segment's own where it has them (the
    event model's friction and states)."""
    index = {link.name: i for i, link in enumerate(tree.links)}
    columns = {name: (raw.q[:, i], raw.q_t[:, i], raw.q_tt[:, i]) for name, i in index.items()}
    states = dict(raw.states)
    for g in managed:
        penalty = variant[g]["penalty"]
        for name in pendula[g]:
            if mode[g] == "rolling":
                i = index[name]
                links, anchors = penalty.expand_rolling(name, raw.q[:, i], raw.q_t[:, i], raw.q_tt[:, i],
                                                        raw.diagnostics, memo)
            elif mode[g] == "events":
                links = variant[g]["events"].events_to_penalty(name, columns)
                # no stiction spring in the event model: its anchors sit at zero creep
                anchors = {f"{name}.{x}.stiction_anchor": penalty.slip_coordinate(links[f"{name}.phi{x}"][0],
                                                                                  links[f"{name}.roller{x}"][0])
                           for x in "AB"}
            else:
                continue
            columns.update(links)
            states.update(anchors)
    t = raw.time
    # columns, not stacked arrays: _join writes them once into the joined run's arrays
    q, q_t, q_tt = ([np.broadcast_to(columns[n][k], t.shape) for n in names] for k in range(3))
    history = {s.name: np.asarray(states.get(s.name, np.full(len(t), s.initial)), float) for s in canon_tree.states}
    own = [key for key in raw.diagnostics if key in canon_tree.diagnostics]
    diagnostics = evaluate_diagnostics(canon_tree, t, q, q_t, q_tt, history, skip=frozenset(own))
    for key, value in raw.diagnostics.items():
        if key in diagnostics or key in own:
            diagnostics[key] = value
    return _Segment(t, (q, q_t, q_tt), history, diagnostics)


def _join(pieces, canon_tree, names, failure, segments) -> RawSolution:
    """The segments joined into one raw solution of the canonical tree (a segment's first
    sample repeats the previous one's last: dropped)."""
    keep = []
    last = -math.inf
    for piece in pieces:
        repeat = len(piece.time) and piece.time[0] <= last + 1e-12
        cut = slice(1, None) if repeat else slice(None)
        if len(piece.time):
            last = max(last, float(piece.time[-1]))
        keep.append((piece.time[cut], [[c[cut] for c in x] for x in piece.columns],
                     {n: v[cut] for n, v in piece.states.items()}, {n: v[cut] for n, v in piece.diagnostics.items()}))
    n = len(names)
    if keep:
        t = np.concatenate([k[0] for k in keep])
        q, q_t, q_tt = (np.empty((len(t), n)) for _ in range(3))
        row = 0
        for k in keep:  # each piece's columns written once into the joined arrays
            for joined, columns in zip((q, q_t, q_tt), k[1]):
                for i, column in enumerate(columns):
                    joined[row:row + len(k[0]), i] = column
            row += len(k[0])
        history = {s.name: np.concatenate([k[2][s.name] for k in keep]) for s in canon_tree.states}
        keys = set(keep[0][3])
        for k in keep[1:]:
            keys &= set(k[3])
        diagnostics = {key: np.concatenate([k[3][key] for k in keep]) for key in sorted(keys)}
    else:
        t, q, q_t, q_tt, history, diagnostics = np.zeros(0), np.zeros((0, n)), np.zeros((0, n)), np.zeros((0, n)), {}, {}
    wall = sum(s["wall_time_s"] for s in segments)
    if failure is not None:
        ok, message, info = False, failure.message, dict(failure.info)
    else:
        ok, message, info = True, "", {}
    info.pop("monitor_stop", None)
    info.update({"solver": "+".join(dict.fromkeys(s["solver"] for s in segments)),
                 "step": segments[0]["step_s"] if segments else None, "formulation": "hybrid"})
    return RawSolution(t, q, q_t, q_tt, ok, message, wall, info, history, diagnostics)
