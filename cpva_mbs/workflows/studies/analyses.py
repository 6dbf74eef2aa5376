"""What a study computes per case: one entry per kind of study, behind one interface.

``attenuation`` (the default): each case against its baseline (absorbers removed or
locked), %Att and order-wise attenuation, swing, roller contact -- the stages of
:func:`cpva_mbs.workflows.pipeline.run_case`. ``startup``: a driveline start-up, its phases and the
start-up paper's metrics, no baseline -- the stages of :func:`cpva_mbs.workflows.startup.simulate_startup`.

The study's planner, workers and run loop (:mod:`cpva_mbs.workflows.studies.plan`,
:mod:`~cpva_mbs.workflows.studies.tasks`, :mod:`~cpva_mbs.workflows.studies.runner`) only call the methods of
:class:`CaseAnalysis` (:meth:`~CaseAnalysis.check`, :meth:`~CaseAnalysis.cache_key`,
:meth:`~CaseAnalysis.estimate`, :meth:`~CaseAnalysis.baseline`, :meth:`~CaseAnalysis.simulate`,
:meth:`~CaseAnalysis.summarise`, :meth:`~CaseAnalysis.failure_status`,
:meth:`~CaseAnalysis.complete_reused`, :meth:`~CaseAnalysis.headline`), so they never ask
which kind of study they run.

Both kinds add the rattle metrics (:mod:`cpva_mbs.workflows.studies.rattle_report`) of a run
that stores contact diagnostics: an attenuation case over the whole run and its steady window,
a start-up per phase (start, idle, stop). They are computed from the full history, in the
worker: a kind that stores compact results computes them before compacting
(:meth:`CaseAnalysis.simulate`).
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from cpva_mbs.core.fileio import atomic_savez
from cpva_mbs.run.assembly import build_tree
from cpva_mbs.workflows.pipeline import check_model, evaluate_case, preflight
from cpva_mbs.workflows.startup import check_startup_model, startup_report, startup_settings
from cpva_mbs.workflows.studies.rattle_report import RATTLE_META, case_rattle, compute_rattle, rattle_values
from cpva_mbs.workflows.studies.spec import SATURATING_CONDITIONS

if TYPE_CHECKING:
    from cpva_mbs.model.spec import Model
    from cpva_mbs.workflows.studies.spec import Study, StudyCase

CURVE_POINTS = 12000
"""Samples kept per history for the report's figures (decimated evenly)."""


def _decimate(n: int) -> int:
    return max(1, n // CURVE_POINTS)


def design_summary(model) -> list[dict[str, Any]]:
    """Per absorber group, from the model alone (no simulation): ``morphology``, ``count``,
    ``linear_order`` (``group.design().linear_order``: every inertia of the morphology, the
    rollers' translation and spin for roller-slot groups) and ``target_order``, the excitation
    order nearest to it (``None`` without excitation orders, or both ``None`` where the design
    cannot be computed)."""
    orders = tuple(model.excitation.orders or ())
    out = []
    for group in model.absorbers:
        # design(), not design_for(): the slot radius design_for() solves for is not reported
        # here, and it costs a root search per pendulum (8 per Monte-Carlo unit)
        try:
            n: float | None = float(group.design().linear_order)
            target = group.target_order(orders)
        except (ValueError, ArithmeticError):
            n, target = None, None
        out.append({"morphology": group.morphology, "count": group.count, "linear_order": n,
                    "target_order": target})
    return out


class CaseAnalysis:
    """Interface of a kind of study (subclasses are stateless)."""

    kind: ClassVar[str]
    options: ClassVar[dict[str, str]] = {}
    """The ``[study.options]`` this kind reads, with their meaning."""
    compact_results: ClassVar[bool] = False
    """Whether its results are stored compact (:meth:`cpva_mbs.run.results.Result.compact`)
    unless a full history is asked for."""

    def check(self, model) -> None:
        """Raise :class:`ModelError` if ``model`` cannot be analysed this way."""

    def preflight(self, model, *, limits: bool | None = None, allow_ramp_window: bool = False) -> None:
        """Refuse a case before the study starts: by default its size
        (:func:`cpva_mbs.run.guards.check_run`, with the kind's step and solver)."""
        from cpva_mbs.run.guards import check_run

        step, solver = self.settings(model)
        # a kind with its own step rule (a start-up's stable step) passes it explicitly
        explicit = step if model.simulation.step is None else None
        check_run(model, step=explicit, solver=solver, limits=limits, step_flag="simulation.step")

    def settings(self, model) -> tuple[float, str | None]:
        """The fixed step (s) and solver (``None``: the model's rule) of a case's run."""
        from cpva_mbs.run.simulate import default_step

        return model.simulation.step or default_step(model), None

    def history_key(self, model, full_history: bool = False) -> str | None:
        """How the case's stored result is sampled, for its cache key
        (:func:`cpva_mbs.run.simulate.history_key`; ``None``: full history)."""
        from cpva_mbs.run.simulate import history_key

        return history_key(model, full_history or not self.compact_results)

    def cache_key(self, model, full_history: bool = False) -> str:
        """The key the case's result is cached under (:func:`cpva_mbs.run.cache.cache_key`): the
        model's content, how the result is sampled (:meth:`history_key`) and this kind's name."""
        from cpva_mbs.run.cache import cache_key

        return cache_key(model, analysis=self.kind, history=self.history_key(model, full_history))

    def baseline(self, model, full_history: bool = False) -> tuple[str, Model] | None:
        """``(cache key, model)`` of the baseline the case is compared with, the model with the
        case's end time (for :meth:`estimate`); ``None``: this kind needs none."""
        return None

    def rattle_phases(self, model, result) -> list[tuple[str, float, float]]:
        """The phases (``(name, start s, end s)``) of the case's rattle metrics: the whole
        run (``"all"``) and its steady window (``"window"``,
        :func:`~cpva_mbs.workflows.studies.rattle_report.window_phases`)."""
        from cpva_mbs.workflows.studies.rattle_report import window_phases

        return window_phases(model, result)

    def simulate(self, model, failed_path: Path, full_history: bool = False):
        """Run the case (compact unless ``full_history`` or the kind keeps full results); a
        failure raises :class:`cpva_mbs.SimulationError`.

        A compact result is compacted here from the full run, after its rattle metrics
        (:meth:`rattle_phases`; only for a run with contact diagnostics) are stored in its
        ``meta["rattle"]``: the compact history holds no impacts. A failure's partial result
        is saved compact, as :func:`cpva_mbs.run.simulate.simulate` saves it."""
        from cpva_mbs.core.errors import SimulationError, SimulationInterrupted
        from cpva_mbs.run.simulate import simulate

        step, solver = self.settings(model)
        full = full_history or not self.compact_results
        if full:
            return simulate(model, step=step, solver=solver, progress=False, failed_result_path=failed_path,
                            full_history=True)
        try:
            result = simulate(model, step=step, solver=solver, progress=False, full_history=True)
        except (SimulationError, SimulationInterrupted) as exc:
            partial = exc.partial.compact() if exc.partial is not None else None
            where = ""
            if partial is not None:
                partial.save(failed_path)
                where = f" (partial result saved to {failed_path})"
            if isinstance(exc, SimulationInterrupted):
                raise SimulationInterrupted(f"{exc}{where}", partial=partial, time=exc.time,
                                            path=str(failed_path) if partial is not None else None) from None
            raise SimulationError(f"{exc}{where}", partial=partial, time=exc.time, violation=exc.violation) from None
        rattle = compute_rattle(result, self.rattle_phases(model, result))
        if rattle is not None:
            result.meta[RATTLE_META] = rattle
        return result.compact()

    def estimate(self, model) -> float:
        """Relative cost: steps x coordinates, x5 for the implicit solver (Newton iterations;
        measured ~20 us per step and coordinate for the roller-slot model against ~4 us for
        RK67)."""
        from cpva_mbs.run.simulate import model_solver

        step, solver = self.settings(model)
        solver = solver or model_solver(model)
        return model.simulation.end_time / step * build_tree(model).size * (5.0 if solver == "generalized_alpha" else 1.0)

    def summarise(self, model, result, baseline, curves_path: Path, options: dict | None = None) -> dict[str, Any]:
        """The case's summary (JSON-ready) and its curves file for the report; ``options``
        from the study file's ``[study.options]``."""
        raise NotImplementedError

    def failure_status(self, failure: dict[str, Any], study: Study) -> str:
        """The status of a case whose own simulation did not complete (``failure``: the
        simulation task's answer, :func:`cpva_mbs.workflows.studies.tasks.simulate_task`): its
        ``"status"``, or ``"saturated"`` for a point of an operating map
        (``study.operating_map``) stopped on one of :data:`SATURATING_CONDITIONS` (the swing
        reached the design's end: a map result, not a failure)."""
        if (study.operating_map is not None
                and (failure.get("violation") or {}).get("condition") in SATURATING_CONDITIONS):
            return "saturated"
        return failure["status"]

    def complete_reused(self, summary: dict[str, Any], case: StudyCase) -> None:
        """Add to ``summary``, a complete case's summary reused from an earlier run, the
        entries this kind's summaries hold that it lacks (in place, from the case's model
        alone: nothing is simulated)."""

    def headline(self, summary: dict[str, Any]) -> str:
        """What the line of a complete case says after its name (e.g. its %Att)."""
        return "complete"

    @staticmethod
    def _common(model, result) -> dict[str, Any]:
        return {
            "status": "complete",
            "title": model.meta.title,
            "wall_time_s": result.wall_time,
            "step_s": result.meta.get("step"),
            "solver": result.meta.get("solver"),
            "end_time_s": float(result.time[-1]),
            "coordinates": len(result.history.get("coordinates") or result.coordinate_names),
            "morphologies": [g.morphology for g in model.absorbers],
        }


class AttenuationAnalysis(CaseAnalysis):
    """Each case against its baseline: the paper's %Att (eq. 9) and order-wise attenuation."""

    kind = "attenuation"
    compact_results = True

    def check(self, model) -> None:
        check_model(model)

    def cache_key(self, model, full_history: bool = False) -> str:
        """The key of :meth:`CaseAnalysis.cache_key` without the kind's name: a plain
        simulation's key."""
        from cpva_mbs.run.cache import cache_key

        return cache_key(model, history=self.history_key(model, full_history))

    def baseline(self, model, full_history: bool = False) -> tuple[str, Model]:
        """The baseline of :func:`cpva_mbs.run.simulate.baseline_plan` (absorbers removed or
        locked, ``[analysis] baseline``), its key and its model with the case's end time."""
        from cpva_mbs.run.simulate import baseline_plan

        base, _, key = baseline_plan(model, full_history=full_history)
        return key, base.with_end_time(model.simulation.end_time)

    def complete_reused(self, summary: dict[str, Any], case: StudyCase) -> None:
        """The groups' design orders (``"absorber_design"``, :func:`design_summary`) when the
        summary has none; left out where the model cannot give them (the report then leaves
        the orders blank)."""
        if "absorber_design" in summary:
            return
        try:
            summary["absorber_design"] = design_summary(case.model())
        except Exception:  # the report then leaves the orders blank
            pass

    def headline(self, summary: dict[str, Any]) -> str:
        """``"%Att 86.80 %"`` (:func:`cpva_mbs.analysis.attenuation.marked_percent`), or
        ``"complete"`` for a summary without a %Att."""
        from cpva_mbs.analysis.attenuation import marked_percent

        if "attenuation_percent" not in summary:
            return "complete"
        return f"%Att {marked_percent(summary['attenuation_percent'], summary.get('window_inside_ramp'))}"

    def preflight(self, model, *, limits: bool | None = None, allow_ramp_window: bool = False) -> None:
        """The checks of ``cpva-mbs simulate`` (:func:`cpva_mbs.workflows.pipeline.preflight`); a case
        without absorbers or excitation only by size (:meth:`check` refuses it when the study
        is planned, without stopping the others)."""
        if not (model.absorbers and model.excitation.orders):
            from cpva_mbs.run.guards import check_run

            check_run(model, limits=limits, step_flag="simulation.step")
            return
        preflight(model, limits=limits, allow_ramp_window=allow_ramp_window, step_flag="simulation.step")

    def summarise(self, model, result, baseline, curves_path: Path, options: dict | None = None) -> dict[str, Any]:
        outcome = evaluate_case(model, result, baseline)
        att = outcome.attenuation
        summary = {**att.to_dict(), **self._common(model, result)}
        summary["orderwise_percent"] = {f"{o.order:g}": o.percent for o in att.orders}
        summary["baseline_wall_time_s"] = baseline.wall_time
        summary["absorber_design"] = design_summary(model)
        if outcome.contact is not None:
            summary["contact_summary"] = outcome.contact
        if outcome.unison is not None:
            summary["unison"] = outcome.unison.to_dict()
        rattle = case_rattle(result, lambda: self.rattle_phases(model, result))
        if rattle is not None:
            summary[RATTLE_META] = rattle
            summary["values_out"] = rattle_values(rattle)
        step, step0 = _decimate(len(att.time)), _decimate(len(att.time_without))
        top = att.band[1] * 1.25
        sw, so = att.spectrum_with, att.spectrum_without
        keep_w, keep_o = sw.order <= top, so.order <= top
        swing = result.swing
        atomic_savez(
            curves_path,
            time=att.time[::step],
            acceleration=att.acceleration_with[::step],
            time_without=att.time_without[::step0],
            acceleration_without=att.acceleration_without[::step0],
            spectrum_order=sw.order[keep_w],
            spectrum_frequency=sw.frequency[keep_w],
            spectrum_amplitude=sw.amplitude[keep_w],
            spectrum_order_without=so.order[keep_o],
            spectrum_amplitude_without=so.amplitude[keep_o],
            swing=swing[::step] if swing.size else np.zeros((0, 0)),
            window=np.asarray(sw.window, dtype=float),
        )
        return summary


class StartupAnalysis(CaseAnalysis):
    """A driveline start-up: phases A/B/C and the start-up paper's metrics per phase."""

    kind = "startup"
    options = {"phases": "[a_end, c_start] in s: fixed phase bounds instead of detected ones"}

    def check(self, model) -> None:
        check_startup_model(model, what="a start-up study")

    def settings(self, model) -> tuple[float, str | None]:
        return startup_settings(model)

    def estimate(self, model) -> float:
        step, _ = self.settings(model)
        return model.simulation.end_time / step * build_tree(model).size

    def rattle_phases(self, model, result, phases=None) -> list[tuple[str, float, float]]:
        """The start-up's phases as data (s): ``"start"``, ``"idle"`` and, after a key-off,
        ``"stop"`` (:func:`cpva_mbs.analysis.startup.startup_phases`; ``phases``: the
        :class:`~cpva_mbs.analysis.startup.Phases` the summary uses)."""
        from cpva_mbs.analysis.startup import startup_phases

        return startup_phases(result, phases)

    def summarise(self, model, result, baseline, curves_path: Path, options: dict | None = None) -> dict[str, Any]:
        """``options["phases"] = [a_end, c_start]`` (s) fixes the phase bounds (the paper's
        "about 0-0.4 s", "0.4-3 s", "after 3 s"); default: the model file's ``[analysis]
        phases``, else detected from the starter's disengagement and the idle settling."""
        from cpva_mbs.analysis.startup import Phases

        bounds = (options or {}).get("phases")  # the study's; else the model file's, else detected
        phases = Phases(float(bounds[0]), float(bounds[1]), float(result.time[-1]), detected=False) if bounds else None
        report = startup_report(model, result, phases=phases, rattle=False)
        summary = {**report.to_dict(), **self._common(model, result)}
        flat = dict(report.paper_metrics())
        for name, m in report.metrics.items():
            flat[f"max_dmf_angle_{name}_pi"] = m.max_dmf_angle / np.pi
            flat[f"speed_pp_primary_{name}_rpm"] = m.speed_fluctuation_rpm[0]
            flat[f"speed_pp_secondary_{name}_rpm"] = m.speed_fluctuation_rpm[1]
        rattle = case_rattle(result, lambda: self.rattle_phases(model, result, report.phases))
        if rattle is not None:
            summary[RATTLE_META] = rattle
            flat.update(rattle_values(rattle))
        summary["values_out"] = flat
        step = _decimate(len(report.time))
        arrays = {"time": report.time[::step], "dmf_angle": report.dmf_angle[::step],
                  "phases": np.array([report.phases.a_end, report.phases.c_start, report.phases.end])}
        for name, values in report.speed_rpm.items():
            arrays[f"speed_rpm__{name}"] = np.asarray(values)[::step]
        for name, track in report.tracks.items():
            arrays[f"track_time__{name}"] = track.time
            arrays[f"track_speed__{name}"] = track.speed_rpm
            arrays[f"track_amplitude__{name}"] = track.order(report.order)
        atomic_savez(curves_path, **arrays)
        return summary


ANALYSES: dict[str, CaseAnalysis] = {a.kind: a for a in (AttenuationAnalysis(), StartupAnalysis())}
"""Study kind (``[study] analysis``) -> its analysis."""
