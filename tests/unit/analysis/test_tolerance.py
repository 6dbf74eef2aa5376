"""ToleranceStudy: quantiles, yield, standardised regression coefficients and how sure their
ranking is (adjusted R^2, F-tests, bootstrap intervals) against closed forms and a separate
least-squares implementation."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.analysis.tolerance import ToleranceStudy, basic_interval, regression_test, standardised_regression


def _rows(x: np.ndarray, names, percent, swing, status=None):
    status = status or ["complete"] * len(percent)
    return [{"inputs": dict(zip(names, xi)), "status": s, "percent": p if s == "complete" else None,
             "max_swing_deg": w if s == "complete" else None} for xi, p, w, s in zip(x, percent, swing, status)]


def test_src_of_a_known_linear_model():
    # y = sum b_i x_i + noise with independent inputs: SRC_i = b_i sd_i / sd_y, where
    # sd_y^2 = sum (b_i sd_i)^2 + sd_noise^2 (closed form of the population values)
    rng = np.random.default_rng(0)
    n, b, sd, noise = 20000, np.array([2.0, -0.5, 0.0]), np.array([1.0, 3.0, 0.2]), 0.5
    x = rng.normal(0.0, sd, (n, 3))
    y = x @ b + rng.normal(0.0, noise, n)
    beta, r2 = standardised_regression(x, y)
    sd_y = math.sqrt(float(np.sum((b * sd) ** 2)) + noise**2)
    # the estimates' standard error is ~ 1/sqrt(n) = 0.007: 0.03 is 4 of them
    assert beta == pytest.approx(b * sd / sd_y, abs=0.03)
    assert r2 == pytest.approx(1.0 - noise**2 / sd_y**2, abs=0.01)


def test_ranking_per_field_and_quantiles_and_yield():
    rng = np.random.default_rng(1)
    n = 400
    names = [f"absorbers.{p}.{f}" for p in range(3) for f in ("link_length", "mass")]
    x = np.column_stack([rng.normal(0.025, 1e-5, n) if n_.endswith("link_length") else rng.normal(0.36, 1e-3, n)
                         for n_ in names])
    # %Att falls with every slot radius (1 point per um) and rises a little with the masses
    percent = 90.0 - 1e6 * (x[:, 0] + x[:, 2] + x[:, 4] - 3 * 0.025) + 20.0 * (x[:, 1] + x[:, 3] + x[:, 5] - 3 * 0.36)
    swing = 10.0 + 0.1 * rng.normal(size=n)
    status = ["complete"] * n
    status[5] = "failed"
    mc = ToleranceStudy.from_rows(_rows(x, names, percent, swing, status))
    sens = mc.sensitivity("percent")
    assert [f for f, _ in sens.ranking] == ["link_length", "mass"]
    # exact linear data: each field's sum of SRC^2 is its share of the variance, which is
    # 3 (1e6 * 1e-5)^2 : 3 (20 * 1e-3)^2 = 300 : 0.0012
    share = 300.0 / (300.0 + 0.0012)
    assert sens.ranking[0][1] == pytest.approx(math.sqrt(share), rel=0.02)
    assert sens.r_squared == pytest.approx(1.0, abs=1e-9)
    assert sens.samples == n - 1, "the failed sample is left out of the fit"
    done = np.delete(percent, 5)
    ordered = np.sort(done)
    # 399 values: the median is the 200th smallest, the quartile at 0.25 * 398 = 99.5 between two
    q = mc.quantiles((0.25, 0.5))
    assert q[0.5] == ordered[199]
    assert q[0.25] == pytest.approx(0.5 * (ordered[99] + ordered[100]), rel=1e-14)
    target = float(np.median(done))
    # the failed sample counts against the yield
    assert mc.yield_fraction(target) == np.count_nonzero(done >= target) / n
    assert mc.yield_fraction(-1e9) == (n - 1) / n


def test_a_constant_input_is_left_out_and_too_few_samples_refused():
    x = np.column_stack([np.arange(6.0), np.full(6, 2.0)])
    mc = ToleranceStudy.from_rows(_rows(x, ["a.0.f", "a.0.g"], 3.0 * np.arange(6.0), np.ones(6)))
    sens = mc.sensitivity()
    assert sens.inputs == ("a.0.f",) and sens.coefficients == pytest.approx([1.0])
    few = ToleranceStudy.from_rows(_rows(np.eye(3), ["a", "b", "c"], [1.0, 2.0, 3.0], [1.0] * 3))
    with pytest.raises(ValueError, match="need at least 5"):
        few.sensitivity()


def test_plot_draws_the_histograms_target_and_bars():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(50, 2))
    mc = ToleranceStudy.from_rows(_rows(x, ["a.0.link_length", "a.0.mass"], 90 + 3 * x[:, 0], 5 + x[:, 1]),
                                  nominal={"percent": 90.0, "max_swing_deg": 5.0})
    fig = mc.plot(88.0)
    gids = {a.get_gid() for ax in fig.axes for a in [*ax.patches, *ax.lines]}
    assert {"percent-histogram", "target", "nominal", "swing-histogram", "sensitivity"} <= gids
    heights = sum(p.get_height() for p in fig.axes[0].patches if p.get_gid() == "percent-histogram")
    assert heights == 50, "every sample in the %Att histogram"
    # the bars carry their bootstrap intervals; %Att = 90 + 3 x0 exactly: a significant ranking
    gids = {a.get_gid() for a in fig.axes[2].get_children()}
    assert "sensitivity-interval" in gids
    assert fig.axes[2].get_title().startswith("significant")
    # %Att independent of the inputs: the title says the ranking is not significant
    noise = ToleranceStudy.from_rows(_rows(x, ["a.0.link_length", "a.0.mass"], 90 + rng.normal(size=50), 5 + x[:, 1]))
    assert noise.sensitivity().p_value > 0.05
    assert noise.plot(88.0).axes[2].get_title().startswith("NOT significant")


# -- how sure a ranking is ---------------------------------------------------------------------
def _fields_rows(rng, n, fields, pendula, coef, noise):
    """Inputs ``absorbers.<p>.<field>`` ~ N(0, 1) and y = sum coef[field] x + N(0, noise^2)."""
    names = [f"absorbers.{p}.{f}" for p in range(pendula) for f in fields]
    x = rng.normal(size=(n, len(names)))
    b = np.array([coef[n_.rsplit(".", 1)[1]] for n_ in names])
    y = x @ b + rng.normal(0.0, noise, n)
    return names, x, y, b


def test_pure_noise_gives_the_closed_form_r2_and_is_not_significant():
    # y independent of 40 inputs, 200 samples. Under no effect (Gaussian noise) R^2 ~ Beta(p/2,
    # (n-p-1)/2): mean p/(n-1) = 40/199, sd 0.04; the adjusted R^2 has mean 0; the F-test's
    # p-value is uniform, so 5 % of the data sets fall at or below 0.05. Over 60 data sets the
    # means' standard errors are 0.005: 0.02 is 4 of them; a 15 % rejection rate is 3.6 sd above 5 %.
    rng = np.random.default_rng(11)
    n, p, sets = 200, 40, 60
    r2, adjusted, rejected = [], [], 0
    for _ in range(sets):
        x, y = rng.normal(size=(n, p)), rng.normal(size=n)
        r = standardised_regression(x, y)[1]
        adj, _, pv = regression_test(r, n, p)
        r2.append(r)
        adjusted.append(adj)
        rejected += pv <= 0.05
    assert np.mean(r2) == pytest.approx(p / (n - 1), abs=0.02)
    assert np.mean(adjusted) == pytest.approx(0.0, abs=0.02)
    assert rejected / sets <= 0.15
    # one such study through ToleranceStudy: the report's verdict says so
    names, x, y, _ = _fields_rows(rng, n, ("link_length", "mass", "inertia", "angle_offset_deg", "roller_radius"),
                                  8, dict.fromkeys(("link_length", "mass", "inertia", "angle_offset_deg",
                                                    "roller_radius"), 0.0), 1.0)
    sens = ToleranceStudy.from_rows(_rows(x, names, 90.0 + y, 5.0 + y)).sensitivity()
    assert len(sens.inputs) == 40 and sens.samples == 200
    assert sens.p_value > 0.05 and not sens.significant, sens.verdict()
    assert sens.verdict().startswith("not significant") and "says nothing" in sens.verdict()


def test_f_tests_equal_the_classical_nested_fit():
    # an independent implementation: least squares with an intercept on the raw inputs, the
    # F statistics from the residual sums of squares of the full and the reduced fits
    from scipy.stats import f as f_dist

    rng = np.random.default_rng(12)
    n = 120
    names, x, y, _ = _fields_rows(rng, n, ("a", "b", "c"), 3, {"a": 0.3, "b": 0.1, "c": 0.0}, 1.0)
    x = x * np.array([1e-5, 3.0, 0.2] * 3) + 7.0  # scales and offsets of real fields

    def rss(cols):
        design = np.column_stack([np.ones(n), x[:, cols]])
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        r = y - design @ coef
        return float(r @ r)

    p = x.shape[1]
    tss = float(((y - y.mean()) ** 2).sum())
    full = rss(list(range(p)))
    f_full = ((tss - full) / p) / (full / (n - p - 1))
    sens = ToleranceStudy.from_rows(_rows(x, names, y, y)).sensitivity(resamples=0)
    assert sens.r_squared == pytest.approx(1.0 - full / tss, rel=1e-10)
    assert sens.adjusted_r_squared == pytest.approx(1.0 - (full / (n - p - 1)) / (tss / (n - 1)), rel=1e-10)
    assert sens.f_statistic == pytest.approx(f_full, rel=1e-9)
    assert sens.p_value == pytest.approx(float(f_dist.sf(f_full, p, n - p - 1)), rel=1e-9)
    for field in sens.fields:
        cols = [j for j, name in enumerate(names) if not name.endswith("." + field.field)]
        f_part = ((rss(cols) - full) / 3) / (full / (n - p - 1))
        assert field.p_value == pytest.approx(float(f_dist.sf(f_part, 3, n - p - 1)), rel=1e-8), field.field
    assert sens.resamples == 0 and np.isnan(sens.fields[0].interval[0]), "no resamples: no intervals"


def test_a_known_linear_model_is_significant_in_the_right_order():
    rng = np.random.default_rng(13)
    coef = {"link_length": 1.0, "mass": 0.4, "roller_radius": 0.0}
    names, x, y, b = _fields_rows(rng, 200, tuple(coef), 4, coef, 2.0)
    sens = ToleranceStudy.from_rows(_rows(x, names, y, y)).sensitivity()
    # population R^2 = explained / total variance = 4 (1 + 0.16) / (4 (1 + 0.16) + 2^2)
    assert sens.significant and sens.p_value < 1e-12, sens.verdict()
    assert sens.adjusted_r_squared == pytest.approx(4.64 / 8.64, abs=0.1)
    assert [f.field for f in sens.fields] == ["link_length", "mass", "roller_radius"]
    by_field = {f.field: f for f in sens.fields}
    assert by_field["link_length"].p_value < 1e-12 and by_field["mass"].p_value < 1e-3
    assert by_field["link_length"].first_share == 1.0, "first in every resample"
    assert by_field["link_length"].interval[0] > by_field["mass"].interval[1], "the first two told apart"
    assert "link_length" in sens.verdict() and sens.verdict().startswith("significant")
    # every SRC of an acting field has an interval clear of zero
    for name, (low, high) in zip(sens.inputs, sens.coefficient_intervals):
        if not name.endswith("roller_radius"):
            assert low > 0.0, (name, low, high)


def test_bootstrap_intervals_cover_the_true_coefficients_at_their_level():
    # population SRC of y = x b + e with independent N(0, 1) inputs: b_i / sd_y with
    # sd_y^2 = sum b^2 + sd_e^2 (closed form). 95 % intervals over 40 data sets x 3
    # coefficients: ~114 of 120 cover; the binomial sd is 2.4 points, 85 % is 4 sd below.
    rng = np.random.default_rng(14)
    b, noise, n = np.array([1.0, -0.5, 0.0]), 1.0, 150
    truth = b / math.sqrt(float(b @ b) + noise**2)
    covered = total = 0
    for _ in range(40):
        x = rng.normal(size=(n, 3))
        y = x @ b + rng.normal(0.0, noise, n)
        names = ["absorbers.0.a", "absorbers.0.b", "absorbers.0.c"]
        sens = ToleranceStudy.from_rows(_rows(x, names, y, y)).sensitivity(resamples=400,
                                                                             seed=int(rng.integers(1 << 30)))
        low, high = sens.coefficient_intervals.T
        covered += int(np.sum((low <= truth) & (truth <= high)))
        total += 3
    assert 0.85 <= covered / total <= 1.0, covered / total


def test_basic_interval_is_the_reflected_percentile_interval():
    replicates = np.arange(1.0, 101.0)[:, None]  # quantiles at 2.5 % and 97.5 %: 3.475 and 97.525
    interval = basic_interval(np.array([50.0]), replicates, 0.95)
    assert interval[0] == pytest.approx([100.0 - 97.525, 100.0 - 3.475])


def test_a_spread_effect_is_missed_per_pendulum_and_found_by_the_field_moments():
    # y grows with how much 8 pendula's slot radii differ (their sd over the pendula), whatever
    # the signs: no linear effect of any one pendulum's value, which the per-pendulum fit
    # cannot tell from noise; the field-level fit's spread input carries it
    rng = np.random.default_rng(15)
    n, pendula = 200, 8
    fields = ("link_length", "mass")
    names = [f"absorbers.{p}.{f}" for p in range(pendula) for f in fields]
    nominal = np.array([0.025 if f == "link_length" else 0.36 for _ in range(pendula) for f in fields])
    dev = rng.normal(size=(n, len(names))) * np.array([1e-5 if f == "link_length" else 1e-3
                                                       for _ in range(pendula) for f in fields])
    x = nominal + dev
    link = [j for j, name in enumerate(names) if name.endswith("link_length")]
    centred = x - x.mean(axis=0)
    spread = centred[:, link].std(axis=1)
    y = 90.0 + 2e4 * spread + rng.normal(0.0, 0.02, n)
    mc = ToleranceStudy.from_rows(_rows(x, names, y, y))
    moments = mc.moments()
    assert moments.inputs == ("mean.link_length", "spread.link_length", "mean.mass", "spread.mass")
    assert moments.x[:, 0] == pytest.approx(centred[:, link].mean(axis=1), abs=1e-18)
    assert moments.x[:, 1] == pytest.approx(spread, rel=1e-12)
    per_pendulum = mc.sensitivity(resamples=0)
    assert not per_pendulum.significant, per_pendulum.verdict()
    level = moments.sensitivity(resamples=200)
    assert level.significant and [f.field for f in level.fields][0] == "link_length", level.verdict()
    src = dict(zip(level.inputs, level.coefficient_intervals))
    assert src["spread.link_length"][0] > 0.5, "the spread's interval far from 0"
    assert src["mean.link_length"][0] < 0.0 < src["mean.link_length"][1], "no effect of the mean"
