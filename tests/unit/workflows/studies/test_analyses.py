"""What each kind of study answers the planner and the run loop (cpva_mbs.workflows.studies.analyses):
the cache key of a case, its baseline, the status of a case whose simulation stopped, and the
line of a finished case. No simulation runs here."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from cpva_mbs.analysis.attenuation import RAMP_MARK
from cpva_mbs.run.cache import cache_key
from cpva_mbs.modelfile.loader import load_model
from cpva_mbs.run.simulate import baseline_plan, history_key
from cpva_mbs.workflows.studies.analyses import ANALYSES

MODELS = Path(__file__).resolve().parents[4] / "models"
ATTENUATION, STARTUP = ANALYSES["attenuation"], ANALYSES["startup"]


def test_an_attenuation_case_has_the_key_of_the_plain_simulation_and_a_startup_case_its_kind_in_its_key():
    pm = load_model(MODELS / "cirelli_morphologies" / "pm_order1.toml")
    startup = load_model(MODELS / "zeng_dmf_startup" / "startup_cpva.toml")
    # the key every other command stores the same compact (or full) run under
    assert ATTENUATION.cache_key(pm) == cache_key(pm, history=history_key(pm, False))
    assert ATTENUATION.cache_key(pm, True) == cache_key(pm, history=history_key(pm, True))
    assert ATTENUATION.cache_key(pm) != ATTENUATION.cache_key(pm, True)
    # a start-up keeps its full history, so the flag changes nothing; its kind is in the key
    full = cache_key(startup, analysis="startup", history=history_key(startup, True))
    assert STARTUP.cache_key(startup) == STARTUP.cache_key(startup, True) == full
    assert full != ATTENUATION.cache_key(startup, True)


def test_only_an_attenuation_case_has_a_baseline_and_it_runs_to_the_case_end_time():
    pm = load_model(MODELS / "cirelli_morphologies" / "pm_order1.toml").with_end_time(3.0)
    key, base = ATTENUATION.baseline(pm)
    assert key == baseline_plan(pm)[2]
    assert ATTENUATION.baseline(pm, True)[0] == baseline_plan(pm, full_history=True)[2] != key
    assert base.simulation.end_time == 3.0
    assert not base.absorbers  # removed (the model file's baseline) -- not the case itself
    assert pm.absorbers
    assert STARTUP.baseline(load_model(MODELS / "zeng_dmf_startup" / "startup_cpva.toml")) is None


def test_a_map_point_stopped_at_the_swing_limit_is_saturated_and_every_other_stop_keeps_its_status():
    on_map, sweep = SimpleNamespace(operating_map=object()), SimpleNamespace(operating_map=None)
    for condition in ("slot_travel", "swing_limit"):
        stop = {"status": "failed", "violation": {"condition": condition}}
        assert ATTENUATION.failure_status(stop, on_map) == "saturated"
        assert ATTENUATION.failure_status(stop, sweep) == "failed"
    assert ATTENUATION.failure_status({"status": "failed", "violation": {"condition": "penetration"}},
                                      on_map) == "failed"
    assert ATTENUATION.failure_status({"status": "failed", "violation": None}, on_map) == "failed"
    assert ATTENUATION.failure_status({"status": "invalid"}, on_map) == "invalid"
    assert ATTENUATION.failure_status({"status": "error", "error": "worker died"}, on_map) == "error"


def test_a_finished_case_line_gives_the_percent_as_the_tables_do():
    assert ATTENUATION.headline({"attenuation_percent": 86.8}) == "%Att 86.80 %"
    assert ATTENUATION.headline({"attenuation_percent": 86.8, "window_inside_ramp": True}) == \
        f"%Att 86.80 % ({RAMP_MARK})"
    assert ATTENUATION.headline({"attenuation_percent": None}) == "%Att undefined"
    assert ATTENUATION.headline({"status": "complete"}) == "complete"
    assert STARTUP.headline({"status": "complete", "values_out": {}}) == "complete"


def test_a_reused_attenuation_summary_gains_the_design_orders_it_lacks_and_keeps_those_it_has():
    model = load_model(MODELS / "cirelli_morphologies" / "pm_order1.toml")
    case = SimpleNamespace(model=lambda: model)
    summary = {"status": "complete"}
    ATTENUATION.complete_reused(summary, case)
    (group,) = summary["absorber_design"]
    assert group["morphology"] == model.absorbers[0].morphology and group["count"] == model.absorbers[0].count
    assert group["target_order"] == 1.0
    assert abs(group["linear_order"] - 1.0) < 0.05  # the paper's order-1 design
    kept = {"status": "complete", "absorber_design": ["as written"]}
    ATTENUATION.complete_reused(kept, SimpleNamespace(model=lambda: (_ for _ in ()).throw(AssertionError)))
    assert kept["absorber_design"] == ["as written"]
    untouched = {"status": "complete"}
    STARTUP.complete_reused(untouched, case)
    assert untouched == {"status": "complete"}
