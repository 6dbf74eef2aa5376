"""A tree's diagnostics, recoveries and checks on a stored run (NumPy backend: the same
kernels the solver used), and where a failed check cuts the run."""
from __future__ import annotations

import numpy as np

from cpva_mbs.mechanics import TreeSystem
from cpva_mbs.core.xmath import NUMPY

__all__ = ["evaluate_diagnostics", "evaluate_run"]


def evaluate_diagnostics(tree: TreeSystem, t, q, q_t, q_tt, history: dict, skip=frozenset()) -> dict:
    """``tree``'s diagnostics and recoveries (NumPy backend) on a stored history (arrays
    ``(samples, coordinates)`` or lists of each coordinate's column; ``history``: each discrete
    state's value per sample), without its checks: ``{name: array}``; the diagnostics named
    in ``skip`` are left out (a caller that has them from elsewhere)."""
    if not len(t):
        return {}
    _set_states(tree, history, len(t))
    try:
        with np.errstate(all="ignore"):
            return _signals(tree, t, _columns(q), _columns(q_t), _columns(q_tt), skip)
    finally:
        for s in tree.states:
            s.current = s.initial


def evaluate_run(tree: TreeSystem, t, q, q_t, q_tt, history, ok, message, violation=None):
    """Diagnostics and checks of a stored run (``t``, s; ``q``, ``q_t``, ``q_tt``: samples x
    coordinates; ``history``: each discrete state's value per sample); a failed check
    truncates the run at its first violation (a motion check also fills ``violation`` with
    its details). Returns ``(diagnostics, (t, q, q_t, q_tt, history, ok, message))``."""
    if violation is None:
        violation = {}
    if not (tree.diagnostics or tree.checks or tree.recoveries) or not len(t):
        return {}, (t, q, q_t, q_tt, history, ok, message)
    _set_states(tree, history, len(t))
    cols, cols_t = _columns(q), _columns(q_t)
    with np.errstate(all="ignore"):
        diagnostics = _signals(tree, t, cols, cols_t, _columns(q_tt))
        cut, failure = _first_motion_violation(tree, t, diagnostics, violation)
        cut, failure = _first_check_violation(tree, t, cols, cols_t, cut, failure, violation)
    if failure is not None:
        ok, message = False, failure
    if cut < len(t):
        t, q, q_t, q_tt = t[:cut], q[:cut], q_t[:cut], q_tt[:cut]
        history = {k: v[:cut] for k, v in history.items()}
        diagnostics = {k: v[:cut] for k, v in diagnostics.items()}
    return diagnostics, (t, q, q_t, q_tt, history, ok, message)


def _columns(x) -> list:
    """The columns of a ``(samples, coordinates)`` array (a list of columns as it is)."""
    if isinstance(x, list):
        return x
    return [x[:, i] for i in range(x.shape[1])]


def _set_states(tree: TreeSystem, history: dict, samples: int) -> None:
    """Each discrete state's ``current``: its stored values (its initial value where none)."""
    for s in tree.states:
        s.current = history.get(s.name, np.full(samples, s.initial))


def _signals(tree: TreeSystem, t, cols, cols_t, cols_tt, skip=frozenset()) -> dict:
    """``tree``'s diagnostics (but those named in ``skip``) and recoveries on the stored
    columns: ``{name: array}``."""
    out = {name: np.broadcast_to(np.asarray(kernel(NUMPY, t, cols, cols_t), float), t.shape).copy()
           for name, kernel in tree.diagnostics.items() if name not in skip}
    for recover in tree.recoveries:
        for name, value in recover(t, cols, cols_t, cols_tt).items():
            out[name] = np.broadcast_to(np.asarray(value, float), t.shape).copy()
    return out


def _first_motion_violation(tree: TreeSystem, t, diagnostics: dict, violation: dict):
    """The first sample that breaks one of ``tree``'s motion checks and its message, or
    ``(len(t), None)``; ``violation`` then holds that check's details."""
    cut, failure = len(t), None
    for check in tree.motion_checks:
        found = check(t, diagnostics)
        if found is not None and found[0] < cut:
            cut, failure = int(found[0]), found[1]["message"]
            violation.clear()
            violation.update(found[1], time=float(t[cut]))
    return cut, failure


def _first_check_violation(tree: TreeSystem, t, cols, cols_t, cut: int, failure, violation: dict):
    """The first sample before ``cut`` where one of ``tree``'s checks is positive and its
    message, or ``(cut, failure)`` unchanged; ``violation`` is emptied when a check cuts."""
    for template, kernel in tree.checks:
        values = np.broadcast_to(np.asarray(kernel(NUMPY, t, cols, cols_t), float), t.shape)
        bad = np.flatnonzero(values > 0)
        if bad.size and bad[0] < cut:
            cut = int(bad[0])
            failure = template.format(time=t[cut], value=values[cut])
            violation.clear()
    return cut, failure
