"""The start-up paper's parametric studies (dmf-startup-parametric §4, Tables 3, 5, 7), run
with the study runner: the trends the paper states, not its numbers (its starter curve and
cylinder pressure are not given; our defaults are documented assumptions, so absolute values
differ — the reports set them side by side).

* Inertia ratio mu = I7 / (I8 + I9) at constant total (Table 3): "the secondary flywheel
  vibration declines and the DMF performance becomes worse successively when mu varies from
  0.3 to 1.7" — gamma falls as mu rises. Physically: a heavier primary moves less under the
  same cylinder torque (a_1 falls), a lighter secondary is moved more by the same spring
  torque, so (a_1 - a_2) / a_1 falls.
* Hysteresis (Tables 4-5): more friction torque in the arc springs dissipates more of the
  resonance's energy, so the secondary's phase-A peak and phase-B order-2 maximum fall.
* Stiffness plans (Tables 6-7): softer first stages lower the DMF's natural frequency and the
  transmissibility of the primary's vibration to the secondary above it, so the secondary
  vibrates less in every phase (plan 1 softest).
"""
from __future__ import annotations

import numpy as np
import pytest

from cpva_mbs.studies import load_study, run_study, write_report
from tests.conftest import MODELS


def _run(tmp_path_factory, name: str):
    study = load_study(MODELS / "zeng_dmf_startup" / f"study_{name}.toml")
    run = run_study(study, tmp_path_factory.mktemp(name), workers=2, progress=False)
    assert run.failed == [], {n: s.get("error") for n, s in run.summaries.items() if s.get("status") != "complete"}
    write_report(run, figures=False)
    return [run.summaries[c.name]["values_out"] for c in study.cases]


def _rank_correlation(x, y) -> float:
    rx, ry = np.argsort(np.argsort(x)), np.argsort(np.argsort(y))
    return float(np.corrcoef(rx, ry)[0, 1])


@pytest.fixture(scope="module")
def inertia(tmp_path_factory):
    return _run(tmp_path_factory, "inertia_ratio")


@pytest.fixture(scope="module")
def hysteresis(tmp_path_factory):
    return _run(tmp_path_factory, "hysteresis")


@pytest.fixture(scope="module")
def stiffness(tmp_path_factory):
    return _run(tmp_path_factory, "stiffness")


@pytest.mark.parametrize("phase", ["A", "B", "C"])
def test_gamma_falls_as_the_inertia_ratio_rises(inertia, phase):
    mu = [0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.7]
    gamma = [v[f"gamma_{phase}"] for v in inertia]
    # Rank correlation rather than strict monotony: neighbouring mu differ by a few per cent
    # in gamma, the size of the phase-detection scatter. The paper's Table 3 ranks perfectly.
    assert _rank_correlation(mu, gamma) <= -0.8, gamma
    assert gamma[-1] < gamma[0]


def test_more_hysteresis_lowers_the_secondary_in_phases_a_and_b(hysteresis):
    a2 = [v["a_A2max"] for v in hysteresis]
    b2 = [v["a_B2max_O2"] for v in hysteresis]
    assert a2[-1] < a2[0] and b2[-1] < b2[0], (a2, b2)
    assert _rank_correlation(range(5), b2) <= -0.8, b2


@pytest.mark.parametrize("key", ["a_A2max", "a_B2max_O2", "a_C2ave_O2"])
def test_softer_plans_give_lower_secondary_vibration(stiffness, key):
    values = [v[key] for v in stiffness]  # plans 1 (softest) to 4
    assert values[0] < values[-1], values
    assert _rank_correlation(range(4), values) >= 0.8, values
