"""What happens at the start of every integration step (Exudyn's pre-step user function):
the contact-event pendula's modes and rates, the monitor that may stop the run, the
plain-Python checks, the discrete states' updates, and the progress report.

It runs every step (~70,000 per simulated second on the contact-event model): its state is
in slots, and a part the run does not use costs one test per step. The system's coordinates
and rates are read once per step (and their plain lists made once, when a check, the
monitor or a discrete state needs them); the rates are read again only after the
contact-event pendula change some.
"""
from __future__ import annotations

import math
import operator
from typing import Callable

from cpva_mbs.run.exudyn.events_stepper import EventStepper
from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.core.xmath import PYMATH

__all__ = ["PreStep"]


class PreStep:
    """The pre-step function of a run of ``tree`` on ``system_data`` (``mbs.systemData`` of
    :func:`~cpva_mbs.run.exudyn.assembly.build_system`, whose ``handles`` it reads).

    Called as ``hook(mbs, t)`` (``t``, s) at the start of every step; returns False to stop
    the run (a failed check, evaluated every 10th step, or the monitor). After the run,
    ``history`` holds the discrete states' ``(t, [values])`` rows (each in force from ``t``
    on; a row where a value changes), ``stopped`` the message of a failed check, and ``monitor_stop`` ``{"time",
    "reason"}`` when the monitor stopped the run.

    Parameters
    ----------
    step : float
        The fixed step, s.
    start_time : float
        The run's start, s (the monitor's grid starts there).
    progress : callable, optional
        ``progress(t)`` about every ``progress_interval`` simulated seconds (s).
    monitor : callable, optional
        ``monitor(t, q, q_t)`` (plain sequences of the tree's coordinates) at the start of a
        step once per ``monitor_period`` (s; default every step); a returned reason (a string)
        stops the run.
    """

    __slots__ = ("states", "symbols", "values", "history", "checks", "count", "stopped", "progress",
                 "progress_interval", "progress_next", "monitor", "period", "start_time", "monitor_due",
                 "monitor_stop", "get_q", "get_v", "get_a", "set_v", "ode2_index", "identity", "pick",
                 "stepper", "now", "forget")

    def __init__(
        self,
        tree: TreeSystem,
        system_data,
        handles: dict,
        *,
        step: float,
        start_time: float = 0.0,
        progress: Callable[[float], None] | None = None,
        progress_interval: float = 0.5,
        monitor: Callable[[float, list, list], str | None] | None = None,
        monitor_period: float | None = None,
    ):
        self.states = tree.states
        self.symbols = handles["state_symbols"]
        self.values = {s.name: float(s.initial) for s in self.states}
        self.history: list = []
        self.checks = tree.checks
        self.count = 0
        self.stopped: str | None = None
        self.progress, self.progress_interval = progress, progress_interval
        self.progress_next = 0.0 if progress is not None else math.inf
        self.monitor, self.start_time, self.monitor_stop = monitor, start_time, None
        self.period = step * max(1, int(round((monitor_period or step) / step)))
        # by the time, not by counting calls (the pre-step's t is not always a step's start,
        # and generalized-alpha shortens steps where Newton fails)
        self.monitor_due = start_time + self.period - 1e-6 * self.period if monitor is not None else math.inf
        self.ode2_index = handles["ode2_index"]
        self.get_q, self.get_v = system_data.GetODE2Coordinates, system_data.GetODE2Coordinates_t
        self.get_a, self.set_v = system_data.GetODE2Coordinates_tt, system_data.SetODE2Coordinates_t
        self.identity = self.ode2_index == list(range(len(self.ode2_index)))
        # original order from the split trees' vector
        self.pick = None if self.identity else operator.itemgetter(*self.ode2_index)
        self.stepper = EventStepper(tree, step, handles["user_function"].forget) if tree.event_bodies else None
        # a right-hand side that remembers its last call (the event model's) recomputes the
        # step's first stage when a discrete state changes at the step's start
        self.forget = handles["user_function"].forget if tree.event_bodies else None
        self.now: list = [None, None, None]  # this step's system vectors q, v and their plain lists

    @property
    def active(self) -> bool:
        """Whether the run needs a pre-step function at all."""
        return bool(self.states or self.checks or self.progress is not None or self.monitor is not None
                    or self.stepper is not None)

    def __call__(self, mbs_, t: float) -> bool:
        """The start of the step at ``t`` (s); False stops the run."""
        stepper = self.stepper
        now = self.now
        if stepper is not None:
            q_all, v_all = self.get_q(), self.get_v()
            if self.identity:
                changes = stepper(t, q_all, v_all, self.get_a())
            else:
                index = self.ode2_index
                changes = stepper(t, q_all[index], v_all[index], self.get_a()[index])
            if changes:
                self._set_rates(changes, v_all)
            now[0], now[1], now[2] = q_all, v_all, None
        else:
            now[0] = now[1] = now[2] = None
        if t >= self.monitor_due and self._monitor_stops(t):
            return False
        if self.checks:
            self.count += 1
            if self.count % 10 == 0 and self._check_fails(t):  # every 10th step
                return False
        if self.states:
            self._update_states(t)
        if t >= self.progress_next:
            self.progress_next = t + self.progress_interval
            self.progress(t)
        return True

    def _coordinates(self) -> tuple:
        """The tree's coordinates and rates now (plain sequences in the original order; made
        once per step and shared by the checks, the monitor and the discrete states, which
        only read them)."""
        now = self.now
        if now[2] is not None:
            return now[2]
        q_all, v_all = now[0], now[1]
        if q_all is None:
            q_all, v_all = self.get_q(), self.get_v()
        q, v = q_all.tolist(), v_all.tolist()
        if self.pick is not None:
            q, v = self.pick(q), self.pick(v)
        now[2] = (q, v)
        return q, v

    def _set_rates(self, changes: dict, v_all) -> None:
        """Set the rates ``{coordinate: value}`` in the system's state (``v_all``: the system's
        rates read at this step's start, updated in place)."""
        ode2_index = self.ode2_index
        for i, value in changes.items():
            v_all[ode2_index[i]] = value
        self.set_v(v_all)

    def _plain_states(self) -> None:
        """The discrete states' values for the plain-Python kernels (not their symbols)."""
        values = self.values
        for s in self.states:
            s.current = values[s.name]

    def _symbolic_states(self) -> None:
        """The discrete states' symbols back, for the recorded expressions."""
        symbols = self.symbols
        if symbols:
            for s in self.states:
                s.current = symbols[s.name]

    def _monitor_stops(self, t: float) -> bool:
        """Run the monitor (it is due at ``t``, s); True when it stops the run."""
        start, period = self.start_time, self.period
        # the next whole multiple of the period after the start (a grid the caller chose)
        monitor_next = start + (math.floor((t - start) / period + 1e-6) + 1) * period
        self.monitor_due = monitor_next - 1e-6 * period
        q_now, v_now = self._coordinates()
        self._plain_states()
        reason = self.monitor(t, q_now, v_now)
        self._symbolic_states()
        if reason:
            self.monitor_stop = {"time": float(t), "reason": reason}
            return True
        return False

    def _check_fails(self, t: float) -> bool:
        """Evaluate the checks at ``t`` (s, plain-Python kernels); True (the message in
        ``stopped``: the stored samples may end before ``t``) when one fails."""
        q_now, v_now = self._coordinates()
        self._plain_states()
        for template, kernel in self.checks:
            value = kernel(PYMATH, t, q_now, v_now)
            if value > 0:
                self.stopped = template.format(time=t, value=value)
                return True
        self._symbolic_states()
        return False

    def _update_states(self, t: float) -> None:
        """Advance every discrete state at ``t`` (s) and record the row when a value changed
        (or it is the first: rows hold from their time on)."""
        q, q_t = self._coordinates()
        values, symbols, row = self.values, self.symbols, []
        changed = False
        for s in self.states:
            value = s.update(q, q_t, values[s.name])
            changed = changed or value != values[s.name]
            values[s.name] = value
            if symbols:
                symbols[s.name].SetValue(value)
            else:
                s.current = value
            row.append(value)
        if changed or not self.history:
            self.history.append((t, row))
            if changed and self.forget is not None:
                self.forget()
