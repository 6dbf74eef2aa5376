"""``[monte_carlo]`` study files: the pendula split out, the draws reproducible from the seed
and distributed as the file says, every sample's model its nominal model shifted by its draws."""
from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError
from cpva_mbs.workflows.studies import load_study
from cpva_mbs.workflows.studies.monte_carlo import SAMPLE_FIELD, Tolerance, split_groups

MODELS = Path(__file__).resolve().parents[4] / "models"
CS = MODELS / "cirelli_morphologies" / "cs_conv_order1.toml"
PM = MODELS / "cirelli_morphologies" / "pm_order1.toml"

FIELDS = """
[monte_carlo.fields.link_length]
distribution = "truncated_normal"
sd = 1.0e-5
limits = [-2.0e-5, 2.0e-5]
[monte_carlo.fields.roller_radius]
distribution = "uniform"
limits = [-1.0e-5, 0.0]
[monte_carlo.fields.mass]
distribution = "normal"
sd = 0.003
relative = true
[monte_carlo.fields.angle_offset_deg]
distribution = "normal"
sd = 0.02
"""


def _study(tmp_path, *, seed=7, samples=5, model=CS, fields=FIELDS, extra="", name="mc.toml"):
    text = textwrap.dedent(f"""
        [study]
        name = "mc"
        [study.overrides]
        "simulation.end_time" = 3.0
        "analysis.steady_from" = 1.5
        "excitation.ramp_time" = 0.5
        {extra}
        [monte_carlo]
        model = "{model}"
        samples = {samples}
        seed = {seed}
        target_percent = 85.0
    """) + textwrap.dedent(fields)
    path = tmp_path / name
    path.write_text(text)
    return load_study(path)


def test_the_shipped_study_is_200_samples_of_all_8_pendula():
    study = load_study(MODELS / "robust_design" / "study_mc_cs_conv_order1.toml")
    assert cm.load_model(CS).absorbers[0].count == 8
    assert len(study.cases) == 201, "the nominal case and 200 samples"
    for case in study.cases[:3]:
        groups = case.spec.absorbers
        assert len(groups) == 8 and all(g.count == 1 and g.simulate_each for g in groups)
        assert all(g.contact_model == "rolling" for g in groups), "the study runs the rolling model"
    assert study.monte_carlo.target_percent == 85.0 and study.monte_carlo.samples == 200


def test_splitting_puts_each_pendulum_at_its_own_angle(tmp_path):
    model = cm.load_model(CS)
    tables = split_groups(model)
    group = model.absorbers[0]
    assert len(tables) == group.count
    for k, t in enumerate(tables):
        # the k-th pendulum of an evenly spaced group sits at angle_offset + 2 pi k / count
        assert t["angle_offset_deg"] == pytest.approx(math.degrees(group.angle_offset) + 360.0 * k / group.count,
                                                      abs=1e-12)
        assert t["count"] == 1 and t["simulate_each"] is True
    nominal = _study(tmp_path).cases[0]
    assert nominal.values[SAMPLE_FIELD] == -1
    # every pendulum of the nominal case has the file's values
    for g in nominal.spec.absorbers:
        assert (g.geometry.link_length, g.roller_radius, g.geometry.mass) == (
            group.geometry.link_length, group.roller_radius, group.geometry.mass)


def test_each_sample_is_the_nominal_shifted_by_its_draws(tmp_path):
    study = _study(tmp_path)
    nominal = cm.load_model(CS).absorbers[0]
    for case in study.cases[1:]:
        for p, g in enumerate(case.spec.absorbers):
            v = case.values
            assert g.geometry.link_length == pytest.approx(v[f"absorbers.{p}.link_length"], rel=1e-15)
            assert g.roller_radius == pytest.approx(v[f"absorbers.{p}.roller_radius"], rel=1e-15)
            assert g.geometry.mass == pytest.approx(v[f"absorbers.{p}.mass"], rel=1e-15)
            assert math.degrees(g.angle_offset) == pytest.approx(v[f"absorbers.{p}.angle_offset_deg"], abs=1e-12)
            # within the distributions' limits (truncated normal +-20 um, wear 0..10 um)
            assert abs(g.geometry.link_length - nominal.geometry.link_length) <= 2e-5 + 1e-18
            assert -1e-5 - 1e-18 <= g.roller_radius - nominal.roller_radius <= 1e-18
            assert g.geometry.mass != nominal.geometry.mass, "a continuous draw is never exactly 0"


def test_the_same_seed_gives_the_same_samples_and_another_seed_others(tmp_path):
    a = _study(tmp_path, seed=7, name="a.toml")
    b = _study(tmp_path, seed=7, name="b.toml")
    c = _study(tmp_path, seed=8, name="c.toml")
    assert [x.values for x in a.cases] == [x.values for x in b.cases]
    assert [x.spec for x in a.cases] == [x.spec for x in b.cases]
    assert a.cases[0].spec == c.cases[0].spec, "the nominal case does not depend on the seed"
    for x, y in zip(a.cases[1:], c.cases[1:]):
        assert x.values != y.values and x.spec != y.spec


def test_zero_widths_give_the_nominal_model_in_every_sample(tmp_path):
    zero = """
    [monte_carlo.fields.link_length]
    distribution = "truncated_normal"
    sd = 0.0
    limits = [0.0, 0.0]
    [monte_carlo.fields.roller_radius]
    distribution = "uniform"
    limits = [0.0, 0.0]
    [monte_carlo.fields.mass]
    distribution = "normal"
    sd = 0.0
    relative = true
    """
    study = _study(tmp_path, fields=zero)
    assert all(case.spec == study.cases[0].spec for case in study.cases[1:])


N = 40000


def _moments_agree(x, mean, sd, kurtosis_excess, what):
    # the sample mean's standard error is sd / sqrt(n); the sample sd's is
    # sqrt((mu4 - sd^4) / (4 sd^2 n)) with mu4 = (kurtosis_excess + 3) sd^4: 4 standard errors
    n = x.size
    se_mean = sd / math.sqrt(n)
    se_sd = math.sqrt((kurtosis_excess + 2.0) * sd**4 / (4.0 * sd**2 * n))
    assert abs(x.mean() - mean) <= 4 * se_mean, f"{what}: mean {x.mean()} vs {mean} (se {se_mean})"
    assert abs(x.std(ddof=1) - sd) <= 4 * se_sd, f"{what}: sd {x.std(ddof=1)} vs {sd} (se {se_sd})"


def test_draws_follow_their_distributions():
    rng = np.random.default_rng(123)
    x = Tolerance("mass", "normal", mean=0.001, sd=0.004).draw(rng, (N,))
    _moments_agree(x, 0.001, 0.004, 0.0, "normal")
    x = Tolerance("roller_radius", "uniform", limits=(-1e-5, 0.0)).draw(rng, (N,))
    # uniform on [a, b]: mean (a + b)/2, sd (b - a)/sqrt(12), excess kurtosis -6/5
    _moments_agree(x, -0.5e-5, 1e-5 / math.sqrt(12.0), -1.2, "uniform")
    assert x.min() >= -1e-5 and x.max() <= 0.0
    tol = Tolerance("link_length", "truncated_normal", mean=2e-6, sd=1e-5, limits=(-1.5e-5, 2e-5))
    x = tol.draw(rng, (N,))
    assert x.min() >= -1.5e-5 and x.max() <= 2e-5, "inside its limits"
    ref = stats.truncnorm((-1.5e-5 - 2e-6) / 1e-5, (2e-5 - 2e-6) / 1e-5, loc=2e-6, scale=1e-5)
    m, v, _, k = ref.stats(moments="mvsk")  # scipy's truncated normal, an independent implementation
    _moments_agree(x, float(m), math.sqrt(float(v)), float(k), "truncated normal")
    # and its shape: a Kolmogorov-Smirnov test against scipy's CDF
    assert stats.kstest(x, ref.cdf).pvalue > 1e-3


def test_the_drawn_sample_values_have_the_distributions(tmp_path):
    study = _study(tmp_path, samples=60)
    nominal = cm.load_model(CS).absorbers[0]
    d = np.array([[c.values[f"absorbers.{p}.mass"] / nominal.geometry.mass - 1.0 for p in range(8)]
                  for c in study.cases[1:]]).ravel()
    _moments_agree(d, 0.0, 0.003, 0.0, "relative mass")
    a = np.array([[c.values[f"absorbers.{p}.angle_offset_deg"] - 45.0 * p for p in range(8)]
                  for c in study.cases[1:]]).ravel()
    _moments_agree(a, 0.0, 0.02, 0.0, "angle")


@pytest.mark.parametrize("extra_text, message", [
    ('[sweep]\nmodel = "x.toml"\n[sweep.fields]\n"rotor.speed_rpm" = [1.0]\n', "no [[cases]], [sweep] or [map]"),
    ('[[cases]]\nmodel = "x.toml"\n', "no [[cases]], [sweep] or [map]"),
])
def test_a_monte_carlo_study_refuses_other_cases(tmp_path, extra_text, message):
    path = tmp_path / "bad.toml"
    path.write_text(f'[study]\nname = "bad"\n[monte_carlo]\nmodel = "{CS}"\nsamples = 2\nseed = 1\n'
                    f'[monte_carlo.fields.mass]\ndistribution = "normal"\nsd = 0.01\n' + extra_text)
    with pytest.raises(ModelError, match=re.escape(message)):
        load_study(path)


@pytest.mark.parametrize("fields, field_name", [
    ('[monte_carlo.fields.roller_radius]\ndistribution = "normal"\nsd = 1e-6\n', "monte_carlo.fields.roller_radius"),
    ('[monte_carlo.fields.length]\ndistribution = "truncated_normal"\nsd = 1e-6\nmean = 1.0\nlimits = [-1e-6, 1e-6]\n',
     "monte_carlo.fields.length.mean"),
    ('[monte_carlo.fields.length]\ndistribution = "uniform"\n', "limits"),
    ('[monte_carlo.fields.length]\ndistribution = "lognormal"\nsd = 1.0\n', "distribution"),
])
def test_invalid_tolerances_are_refused_naming_the_field(tmp_path, fields, field_name):
    with pytest.raises(ModelError) as info:
        _study(tmp_path, model=PM, fields=fields)
    assert field_name in str(info.value), str(info.value)



