"""One case against its baseline: model -> checks -> run -> baseline -> attenuation -> contact summary.

:func:`run_case` runs the whole chain in one process (``cpva-mbs simulate``). A study
(:mod:`cpva_mbs.workflows.studies`) runs the same stages, split over worker tasks so that a baseline
shared by several cases runs once: :func:`check_model` when it plans the cases,
:func:`~cpva_mbs.run.simulate.simulate` and :func:`~cpva_mbs.run.simulate.simulate_baseline` in its
simulation tasks, and :func:`evaluate_case` in its analysis task. The start-up chain is
:func:`cpva_mbs.workflows.startup.simulate_startup`, split the same way.

Layering: this module sits above :mod:`cpva_mbs.run.simulate`, :mod:`cpva_mbs.run.guards` and
:mod:`cpva_mbs.analysis`, and below :mod:`cpva_mbs.cli` and :mod:`cpva_mbs.workflows.studies`.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from cpva_mbs.analysis.attenuation import Attenuation, attenuation
from cpva_mbs.analysis.contact import contact_summary
from cpva_mbs.analysis.unison import Unison, unison_if_any
from cpva_mbs.run.cache import ResultCache
from cpva_mbs.core.errors import ModelError
from cpva_mbs.run.guards import check_nyquist, check_run, check_window
from cpva_mbs.model.spec import Model
from cpva_mbs.run.results import Result
from cpva_mbs.run.simulate import simulate, simulate_baseline


@dataclass(frozen=True)
class CaseOutcome:
    """A case run and evaluated against its baseline.

    Attributes
    ----------
    model : Model
        The model as run.
    result, baseline : Result
        The run with absorbers and its reference run (absorbers removed or locked).
    attenuation : Attenuation
        %Att (the paper's eq. 9), order-wise attenuation and swing.
    contact : dict or None
        Roller contact summary (:func:`cpva_mbs.analysis.contact.contact_summary`); None
        without rollers.
    unison : Unison or None
        Spread between pendula of one design (:func:`cpva_mbs.analysis.unison.unison`,
        docs/theory.md §11) when the run has two or more of them; None otherwise.
    """

    model: Model
    result: Result
    baseline: Result
    attenuation: Attenuation
    contact: dict[str, Any] | None
    unison: Unison | None = None


def check_model(model: Model, *, source: str | None = None) -> None:
    """Refuse a model that has nothing to compare against a baseline.

    Parameters
    ----------
    source : str, optional
        The file named in the message (default: ``model.path``).

    Raises
    ------
    ModelError
        Without absorber groups, or without excitation orders (%Att is then undefined).
    """
    where = source if source is not None else model.path
    if not model.absorbers:
        raise ModelError("the model has no [[absorbers]]: nothing to compare against its baseline", source=where)
    if not model.excitation.orders:
        raise ModelError("the model has no [excitation]: attenuation is undefined", source=where)


def preflight(model: Model, *, step: float | None = None, limits: bool | None = None,
              allow_ramp_window: bool = False, step_flag: str = "--step") -> bool:
    """Everything that can refuse a run of ``model``, checked before a step is simulated: the
    steady window (:func:`~cpva_mbs.run.guards.check_window`), the sampling against the band's
    Nyquist limit (:func:`~cpva_mbs.run.guards.check_nyquist`) and the size limits
    (:func:`~cpva_mbs.run.guards.check_run`).

    Parameters
    ----------
    step : float, optional
        Fixed step override, s.
    limits : bool, optional
        As for :func:`~cpva_mbs.run.guards.check_run`.
    allow_ramp_window : bool
        Accept a steady window that starts inside the excitation ramp.
    step_flag : str
        How the caller names an explicit step in messages.

    Returns
    -------
    bool
        True when the window starts inside the ramp (the result is then marked).
    """
    inside = check_window(model, allow_ramp_window=allow_ramp_window)
    check_nyquist(model, step=step, step_flag=step_flag)
    check_run(model, step=step, limits=limits, step_flag=step_flag)
    return inside


def evaluate_case(model: Model, result: Result, baseline: Result) -> CaseOutcome:
    """The attenuation of ``result`` against ``baseline``, the roller contact summary and, with
    two or more pendula of one design, the spread between them."""
    return CaseOutcome(model=model, result=result, baseline=baseline, attenuation=attenuation(result, baseline),
                       contact=contact_summary(result, model.excitation.ramp_time), unison=unison_if_any(result))


def run_case(
    model: Model,
    *,
    step: float | None = None,
    cache: ResultCache | str | Path | None | bool = None,
    progress: bool | None = None,
    failed_result_path: str | Path | None = None,
    limits: bool | None = None,
    full_history: bool = False,
    allow_ramp_window: bool = False,
    before_run: Callable[[], Any] | None = None,
    on_run: Callable[[Result], Any] | None = None,
) -> CaseOutcome:
    """Check ``model``, run it and its baseline, and evaluate them.

    Parameters
    ----------
    step : float, optional
        Fixed step override, s (both runs share it).
    cache : ResultCache, path, False or None
        Baseline cache, as for :func:`~cpva_mbs.run.simulate.simulate_baseline`.
    progress : bool, optional
        Progress bars on stderr (``None``: when stderr is a terminal).
    failed_result_path : path, optional
        Where the run with absorbers saves its partial result if it fails.
    limits : bool, optional
        Size limits on or off (default: on unless ``$CPVA_MBS_NO_LIMITS`` is set).
    full_history : bool
        Keep every solver step (default: compact results, exact for %Att, amplitudes, swing
        and contact extremes).
    allow_ramp_window : bool
        Accept a steady window inside the excitation ramp (the %Att is then marked).
    before_run : callable, optional
        Called once the checks have passed, before the first step (e.g. to create output
        folders, which a refused run must not leave behind).
    on_run : callable, optional
        Called with the run's result before the baseline starts (e.g. to save it, so that it
        survives an interrupted baseline).

    Raises
    ------
    ModelError, LimitError
        Before anything runs (:func:`check_model`, :func:`preflight`).
    SimulationError, SimulationInterrupted
        From either run; when ``on_run`` has been called, it came from the baseline.
    """
    check_model(model)
    preflight(model, step=step, limits=limits, allow_ramp_window=allow_ramp_window)
    if before_run is not None:
        before_run()
    result = simulate(model, step=step, progress=progress, failed_result_path=failed_result_path, limits=limits,
                      full_history=full_history)
    if on_run is not None:
        on_run(result)
    baseline = simulate_baseline(model, cache=cache, step=step, progress=progress, full_history=full_history)
    return evaluate_case(model, result, baseline)
