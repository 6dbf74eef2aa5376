"""The paper's 15-case comparison (Cirelli et al. §4-5, Figs 13-18) run as one study.

Criteria (issue 6), each with its physical reason:

* PM, order-wise >= 95 % at orders 1 and 2: the tuned point mass's anti-resonance lies
  exactly at the excitation order; only the amplitude detuning ~Phi^2/16 (5e-4 at 0.09 rad)
  leaves a residual (tests/validation/test_paper_point_mass.py).
* T, order-wise >= 90 % in the single-order cases (convergent and divergent, orders 1 and 2):
  Table 2 tunes the T rows 0.10-0.13 % below the order and the swing detunes them further;
  docs/physics.md §2's linear formula at the amplitude-dependent order predicts 90.8-98.5 %
  (tests/integration/test_trapezoidal_sim.py checks each value to 1 point). In the combined
  convergent case the order-1 pair's negative inertia at order 2 lowers the prediction to
  89.2 %, so the 90 % bound is not applied there.
* CS ranking as the paper reports it: convergent >= divergent for every excitation, and the
  divergent CS the worst of the order-2 cases (roller inertia weighs most where the pendulum's
  own inertia is smallest, paper §5).
* Combined excitation: every morphology attenuates both orders (order-wise > 0: the rotor
  moves less at that order than without absorbers).
"""
from __future__ import annotations

import pytest

from cpva_mbs.studies import load_study, run_study, write_report

STUDY = "cirelli_morphologies/study_15_cases.toml"


@pytest.fixture(scope="module")
def study_run(tmp_path_factory):
    from tests.conftest import MODELS

    out = tmp_path_factory.mktemp("study15")
    run = run_study(load_study(MODELS / STUDY), out, workers=2, progress=False)
    return run, write_report(run)


def _ow(run, name: str, order: str) -> float:
    return run.summaries[name]["orderwise_percent"][order]


def test_every_case_completes(study_run, record_property):
    run, _ = study_run
    assert run.failed == []
    for name, s in run.summaries.items():
        record_property(name, round(s["attenuation_percent"], 2))


@pytest.mark.parametrize("name, order", [("pm_order1", "1"), ("pm_order2", "2")])
def test_point_mass_orderwise_at_least_95(study_run, name, order):
    assert _ow(study_run[0], name, order) >= 95.0


@pytest.mark.parametrize("config", ["conv", "dive"])
@pytest.mark.parametrize("order", ["1", "2"])
def test_trapezoidal_orderwise_at_least_90(study_run, config, order):
    assert _ow(study_run[0], f"t_{config}_order{order}", order) >= 90.0


@pytest.mark.parametrize("excitation", ["order1", "order2", "orders12"])
def test_convergent_cs_at_least_as_good_as_divergent(study_run, excitation):
    s = study_run[0].summaries
    assert s[f"cs_conv_{excitation}"]["attenuation_percent"] >= s[f"cs_dive_{excitation}"]["attenuation_percent"]


def test_divergent_cs_is_the_worst_order2_case(study_run):
    s = study_run[0].summaries
    order2 = {n: v["attenuation_percent"] for n, v in s.items() if n.endswith("_order2")}
    assert len(order2) == 5
    assert min(order2, key=order2.get) == "cs_dive_order2"


@pytest.mark.parametrize("name", ["pm_orders12", "t_conv_orders12", "t_dive_orders12", "cs_conv_orders12",
                                  "cs_dive_orders12"])
def test_combined_excitation_attenuates_both_orders(study_run, name):
    run = study_run[0]
    assert _ow(run, name, "1") > 0.0 and _ow(run, name, "2") > 0.0


def test_report_sets_ours_beside_the_paper(study_run):
    run, files = study_run
    md = files["markdown"].read_text()
    for name, s in run.summaries.items():
        line = next(row for row in md.splitlines() if row.startswith(f"| {name} |"))
        assert f"{s['attenuation_percent']:.2f}" in line
        if s["paper_percent"] is not None:
            assert f"| {s['paper_percent']:.0f} |" in line
    html = files["html"].read_text()
    assert html.count("data:image/png;base64,") == 7  # the bar chart and Figs 13-18
