"""What a study has to run: each case's cache key, its baseline, its cost, and the checks
before anything runs (all in the calling process; nothing is simulated here).

:func:`plan_study` turns the cases into :class:`CasePlan` entries and the simulations they
need into :class:`SimulationPlan` entries, one per cache key (a baseline shared by several
cases is one simulation); :func:`run_order` sorts the simulations for submission;
:func:`check_study` refuses a study whose cases or folders cannot run.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

from cpva_mbs.core.errors import CpvaError, ModelError
from cpva_mbs.model.spec import Model
from cpva_mbs.workflows.studies.spec import Study, StudyCase


@dataclass
class CasePlan:
    """One case of a study, planned.

    Attributes
    ----------
    case : StudyCase
    key : str or None
        Cache key of the case's simulation (``None`` when the case was refused).
    baseline_key : str or None
        Cache key of its baseline (``None``: its kind of study needs none, or it was refused).
    cost : float
        Relative cost (:meth:`~cpva_mbs.workflows.studies.analyses.CaseAnalysis.estimate`), 1.
    error : str or None
        Why the case cannot run (it is then written as ``"invalid"``).
    """

    case: StudyCase
    key: str | None = None
    baseline_key: str | None = None
    cost: float = 1.0
    error: str | None = None


@dataclass
class SimulationPlan:
    """One simulation to run: a case's (``kind="case"``) or a baseline (``"baseline"``)."""

    key: str
    kind: str
    model: Model
    """The case's model (the baseline task derives the baseline from it)."""
    cost: float
    dependents: list[str] = field(default_factory=list)
    """Names of the cases that wait for it."""


def plan_study(study: Study, cache_dir: Path,
               full_history: bool = False) -> tuple[list[CasePlan], dict[str, SimulationPlan]]:
    """Cache keys, baselines (deduplicated) and cost estimates of every case (the keys of
    compact and full-history results differ); a case its kind refuses, or too large to run,
    gets its ``error`` and no simulation."""
    from cpva_mbs.run.guards import check_run
    from cpva_mbs.workflows.studies.analyses import ANALYSES

    analysis = ANALYSES[study.analysis]
    plans: list[CasePlan] = []
    sims: dict[str, SimulationPlan] = {}
    for case in study.cases:
        plan = CasePlan(case)
        plans.append(plan)
        try:
            model = case.model()
            analysis.check(model)
            check_run(model)  # refuse an oversized case before its tree is built for the estimate
            plan.key = analysis.cache_key(model, full_history)
            plan.cost = analysis.estimate(model)
            baseline = analysis.baseline(model, full_history)
            if baseline is not None:
                plan.baseline_key, base_model = baseline
                base_cost = analysis.estimate(base_model)
        except CpvaError as exc:
            plan.error = str(exc)
            continue
        sims.setdefault(plan.key, SimulationPlan(plan.key, "case", model, plan.cost)).dependents.append(case.name)
        if plan.baseline_key is None:
            continue
        if plan.baseline_key not in sims:
            sims[plan.baseline_key] = SimulationPlan(plan.baseline_key, "baseline", model, base_cost)
        sims[plan.baseline_key].dependents.append(case.name)
    return plans, sims


def run_order(sims: Iterable[SimulationPlan]) -> list[SimulationPlan]:
    """The order simulations are submitted in: baselines first (the cases wait for them), then
    cases; longest first (``cost``) within each, the planning order on a tie."""
    return sorted(sims, key=lambda s: (s.kind != "baseline", -s.cost))


def check_study(study: Study, *, out: str | Path | None = None, cache: str | Path | None = None,
                limits: bool | None = None, allow_ramp_window: bool = False) -> None:
    """Before a study runs: every case through its kind's checks
    (:meth:`~cpva_mbs.workflows.studies.analyses.CaseAnalysis.preflight`: the size limits, and for an
    attenuation case the steady window, valid and after the ramp unless ``allow_ramp_window``,
    and the samples fine enough for the band), and the output folder ``out`` and the cache
    ``cache`` (default ``out/results``) writable.

    Raises
    ------
    ModelError
        (or :class:`~cpva_mbs.core.errors.LimitError`) naming the case, its model file and the field.
    """
    from cpva_mbs.run.guards import writable_dir
    from cpva_mbs.workflows.studies.analyses import ANALYSES

    analysis = ANALYSES[study.analysis]
    for case in study.cases:
        model = case.model()
        try:
            analysis.preflight(model, limits=limits, allow_ramp_window=allow_ramp_window)
        except ModelError as exc:
            raise type(exc)(f"case {case.name!r}: {exc.reason}", source=exc.source, field=exc.field) from None
    if out is not None:
        writable_dir(out, "--out")
        writable_dir(cache if cache is not None else Path(out) / "results", "--cache" if cache is not None else "--out")
