"""The start-up paper's parametric studies (dmf-startup-parametric §4, Tables 3, 5, 7), run
with the study runner: the trends the paper states, not its numbers (its starter curve and
cylinder pressure are not given; our defaults are documented assumptions, so absolute values
differ — the reports set them side by side). The README's tables of our values are regression
values (tests/regression/startup_studies.toml), checked on the runs made here.

* Inertia ratio mu = I7 / (I8 + I9) at constant total (Table 3): "the secondary flywheel
  vibration declines and the DMF performance becomes worse successively when mu varies from
  0.3 to 1.7" — gamma falls as mu rises. Physically: a heavier primary moves less under the
  same cylinder torque (a_1 falls), a lighter secondary is moved more by the same spring
  torque, so (a_1 - a_2) / a_1 falls.
* Hysteresis (Tables 4-5): more friction torque in the arc springs dissipates more of the
  resonance's energy, so the secondary's phase-A peak and phase-B order-2 maximum fall; at
  idle (phase C) the DMF runs far above its resonance, where friction, like any damping,
  passes more of the primary's order-2 motion to the secondary, so phase C's value rises.
  Checked against a first-harmonic balance of the secondary on the DMF written here.
* Stiffness plans (Tables 6-7): softer first stages lower the DMF's natural frequency and the
  transmissibility of the primary's vibration to the secondary above it, so the secondary
  vibrates less in every phase (plan 1 softest).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.workflows.studies import load_study, run_study, write_report
from tests.conftest import MODELS
from tests.regression import load

STUDIES = load("startup_studies")
# each study fixture runs 4-8 start-ups (30-50 s on two workers)
pytestmark = [pytest.mark.slow, pytest.mark.exudyn]
CASES = {"inertia_ratio": [f"mu_{m}" for m in ("0.3", "0.5", "0.7", "0.9", "1.1", "1.3", "1.5", "1.7")],
         "hysteresis": [f"scheme_{i}" for i in range(1, 6)],
         "stiffness": [f"plan_{i}" for i in range(1, 5)]}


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


def test_more_hysteresis_raises_the_secondary_at_idle(hysteresis):
    """Phase C rises with every scheme (the paper's Table 5: 55.6 to 110.7 rad/s^2). At idle
    the order-2 frequency (28 Hz) lies far above the DMF's resonance (4-7 Hz, stage 1 to the
    secant stiffness at the idle swing): the secondary nearly stands still, and the spring,
    the viscous damping and the friction pass the primary's motion to it in proportion to
    their torque. The friction's first harmonic, 4 T_h / pi, is an equivalent viscous damping
    4 T_h / (pi omega X) that grows with T_h, so more hysteresis raises a_C2."""
    c2 = [v["a_C2ave_O2"] for v in hysteresis]
    assert all(b > a for a, b in zip(c2, c2[1:])), c2  # strictly rising over schemes 1..5


# First-harmonic balance of the secondary (I8 + I9) on the DMF, driven by the primary's
# order-2 motion at idle: an independent reference for a_C2ave_O2. Inputs: the model file's
# values (the paper's plan-1 stages, Table 4 angle points, the schemes' friction levels, the
# viscous 1.0 N m s/rad) and the simulated primary amplitude a_C1ave_O2.
I2 = 0.062 + 0.0781                     # kg m^2, I8 + I9 (clutch open)
K12 = (44.1, 181.1)                     # N m/rad, plan 1 stages 1 and 2
KNEE = 0.0130900                        # rad, pi/240, stage 1 -> 2
VISCOUS = 1.0                           # N m s/rad, arc-spring damping of the model file
OMEGA_IDLE = 2 * 850.0 * math.pi / 30   # rad/s, order 2 at the 850 rpm idle
SCHEMES = [(0.25, 5.0), (1.5, 7.5), (3.0, 10.0), (4.5, 12.5), (6.0, 15.0)]  # N m, stages 1-2, Table 4


def _idle_secondary_acceleration(a_primary: float, h1: float, h2: float) -> float:
    """Order-2 amplitude of the secondary's acceleration (rad/s^2) for a primary moving at
    amplitude a_primary / omega^2 (rad). Relative angle x = X sin(omega t), X > KNEE:

    * bilinear spring, classical describing function:
      k_eq = k2 + (k1 - k2) (2/pi) (asin d + d sqrt(1 - d^2)), d = KNEE / X;
    * Coulomb friction of level h(|x|) (h1 below the knee, h2 above) against sign(x'):
      first harmonic (4/pi) mean_{[0, X]} h in quadrature, i.e. the equivalent viscous damping
      c_h = 4 mean(h) / (pi omega X) (4 T_h / (pi omega X) for one level);
    * secondary: -I2 omega^2 (P + x) = -N x  =>  x = I2 omega^2 P / (N - I2 omega^2), with
      N = k_eq + i omega (c + c_h); a_2 = |N x| / I2, solved for |x| by fixed point.
    """
    w2 = OMEGA_IDLE**2
    p = a_primary / w2
    k1, k2 = K12
    amplitude = p
    for _ in range(100):
        d = KNEE / amplitude
        k_eq = k2 + (k1 - k2) * (2 / math.pi) * (math.asin(d) + d * math.sqrt(1 - d * d))
        mean_h = (h1 * KNEE + h2 * (amplitude - KNEE)) / amplitude
        n = complex(k_eq, OMEGA_IDLE * VISCOUS + 4 * mean_h / (math.pi * amplitude))
        x = I2 * w2 * p / (n - I2 * w2)
        amplitude = 0.5 * (amplitude + abs(x))
    assert KNEE < amplitude < 0.0925025  # stages 1-2 only, as the balance assumes
    return abs(n * x) / I2


def test_idle_secondary_acceleration_follows_the_first_harmonic_balance(hysteresis):
    """a_C2ave_O2 of every scheme against the balance above, fed with the scheme's simulated
    a_C1ave_O2. Tolerance 8 %: the balance is the first harmonic of an ideal Coulomb element;
    the model's friction is a play element whose stick travel w = 1e-3 rad is ~4 % of the idle
    amplitude X ~ 0.027 rad (putting it into the same balance moves the reference by about
    6 %), and the balance leaves out the primary's other orders (4, 6, ...), the idle speed
    ripple and that phase C averages the amplitudes. Measured: -1.3 to +2.8 %. Without the
    friction the balance gives ~40 rad/s^2 for every scheme; with stage 1's level throughout,
    35-45 % too little: the check sees the friction and its stage."""
    refs = []
    for (h1, h2), values in zip(SCHEMES, hysteresis):
        ref = _idle_secondary_acceleration(values["a_C1ave_O2"], h1, h2)
        refs.append(ref)
        assert values["a_C2ave_O2"] == pytest.approx(ref, rel=0.08), (h1, h2, values["a_C2ave_O2"], ref)
    assert refs[-1] > 1.8 * refs[0]  # the reference itself doubles over the schemes: the trend's cause


@pytest.mark.parametrize("study, keys", [
    ("inertia_ratio", ("gamma_A", "gamma_B", "gamma_C")),
    ("hysteresis", ("a_A2max", "a_B2max_O2", "a_C2ave_O2")),
    ("stiffness", ("a_A2max", "a_B2max_O2", "a_C2ave_O2", "gamma_B")),
])
def test_readme_tables_are_the_studies_values(request, study, keys):
    """The README's three parametric tables (values "ours"): code-only regression values."""
    runs = request.getfixturevalue({"inertia_ratio": "inertia"}.get(study, study))
    for case, values in zip(CASES[study], runs):
        for key in keys:
            STUDIES.check(f"{study}.{case}.{key}", values[key])


@pytest.mark.parametrize("key", ["a_A2max", "a_B2max_O2", "a_C2ave_O2"])
def test_softer_plans_give_lower_secondary_vibration(stiffness, key):
    values = [v[key] for v in stiffness]  # plans 1 (softest) to 4
    assert values[0] < values[-1], values
    assert _rank_correlation(range(4), values) >= 0.8, values


# The start-up paper, Table 7: a_A2max of plans 1-4, rad/s^2.
PAPER_TABLE7_A2 = (339.8, 495.0, 704.0, 775.7)


def test_our_phase_a_varies_less_over_the_plans_than_the_papers(stiffness):
    """README: "ours varies less in phase A: our A peak comes from the starter's step, before
    the DMF twists far" -- the relative spread over the plans, ours against Table 7's."""
    ours = [v["a_A2max"] for v in stiffness]
    spread = lambda x: (max(x) - min(x)) / min(x)  # noqa: E731
    assert spread(ours) < spread(PAPER_TABLE7_A2), (ours, PAPER_TABLE7_A2)  # 3 % against 128 %
