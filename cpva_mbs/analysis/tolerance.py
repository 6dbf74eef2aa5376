"""Tolerance studies: the spread of an absorber's performance over Monte-Carlo samples.

:class:`ToleranceStudy` holds one row per sample (its drawn inputs, its %Att and largest swing)
and gives the distribution (quantiles), the yield against a target attenuation and which
tolerance matters most: a linear regression of the output on the standardised inputs, whose
standardised regression coefficients (SRC) say how many output standard deviations one input
standard deviation moves, the inputs' signs and scales removed. For independent inputs the
squared SRCs add up to the regression's R^2, so a field's importance is the root of the sum of
its pendula's squared SRCs (the share of the output's variance that field explains, rooted).

Every ranking says how sure it is (:class:`Sensitivity`):

* the adjusted R^2, ``1 - (1 - R^2)(n - 1)/(n - p - 1)`` for n samples and p inputs, and the
  regression's F-test, ``F = (R^2 / p) / ((1 - R^2) / (n - p - 1))`` against F(p, n - p - 1):
  with no effect at all R^2 averages ``p / (n - 1)`` (0.20 for 40 inputs and 200 samples) and
  the adjusted R^2 averages 0;
* per field, a partial F-test (the fit without that field's inputs against the full fit);
* bootstrap intervals (pairs bootstrap: the samples drawn with replacement, the regression
  refitted; basic intervals, which correct the resamples' bias; ``numpy.random.default_rng(seed)``)
  of every SRC and of every field's importance, and how often each field ranks first over the
  resamples.

The ranking is *significant* when the F-test's p-value is at most ``alpha`` (0.05) and the
adjusted R^2 is above 0; otherwise the fit explains no more than noise would, and the order of
the fields says nothing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

QUANTITIES = ("percent", "max_swing_deg")
RESAMPLES = 1000
"""Bootstrap resamples of a sensitivity ranking."""
CONFIDENCE = 0.95
"""Level of the bootstrap intervals."""
ALPHA = 0.05
"""Largest F-test p-value of a significant regression (and of a field that matters)."""


@dataclass(frozen=True)
class FieldImportance:
    """One field's importance in a :class:`Sensitivity`.

    Attributes
    ----------
    field : str
    importance : float
        ``sqrt(sum SRC^2)`` over the field's inputs (dimensionless).
    interval : tuple of float
        Basic bootstrap interval (:func:`basic_interval`, cut at 0) of ``importance`` at the
        sensitivity's ``confidence`` (nan, nan without resamples). An interval that reaches 0
        says the field's effect is not told apart from none. Noise alone gives an importance
        near ``sqrt(k (1 - R^2) / (n - p - 1))`` for k inputs.
    p_value : float
        Partial F-test of the field's inputs (the fit without them against the full fit).
    first_share : float
        Fraction of the bootstrap resamples in which this field ranks first (nan without).
    inputs : int
        Number of the field's inputs in the fit.
    """

    field: str
    importance: float
    interval: tuple[float, float]
    p_value: float
    first_share: float
    inputs: int


@dataclass(frozen=True)
class Sensitivity:
    """Standardised regression coefficients of one output, with their uncertainty.

    Attributes
    ----------
    quantity : str
        ``"percent"`` (%Att) or ``"max_swing_deg"``.
    inputs : tuple of str
        The varying inputs (e.g. ``"absorbers.3.link_length"``); an input that does not vary
        over the samples is left out.
    coefficients : numpy.ndarray
        SRC per input (dimensionless).
    r_squared : float
        Of the linear fit: how much of the output's variance a linear model of the inputs
        explains (a low value says the response is not linear over the tolerance range, or
        that the inputs do not move it).
    ranking : tuple of (str, float)
        Field -> importance ``sqrt(sum SRC^2)`` over its inputs, largest first.
    samples : int
        Complete samples used.
    adjusted_r_squared : float
        ``1 - (1 - R^2)(n - 1)/(n - p - 1)``: about 0 when the inputs explain nothing.
    f_statistic, p_value : float
        The regression's F-test against "no input moves the output" (module doc).
    coefficient_intervals : numpy.ndarray, shape (inputs, 2)
        Basic bootstrap interval (:func:`basic_interval`) of every SRC.
    fields : tuple of FieldImportance
        In the order of ``ranking``.
    resamples : int
        Bootstrap resamples that gave a fit (0: no intervals).
    confidence, alpha : float
        Level of the intervals; largest p-value counted as significant.
    """

    quantity: str
    inputs: tuple[str, ...]
    coefficients: np.ndarray
    r_squared: float
    ranking: tuple[tuple[str, float], ...]
    samples: int
    adjusted_r_squared: float = float("nan")
    f_statistic: float = float("nan")
    p_value: float = float("nan")
    coefficient_intervals: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    fields: tuple[FieldImportance, ...] = ()
    resamples: int = 0
    confidence: float = CONFIDENCE
    alpha: float = ALPHA

    @property
    def significant(self) -> bool:
        """The fit explains more than noise: F-test p-value <= ``alpha`` and adjusted R^2 > 0."""
        return bool(self.p_value <= self.alpha and self.adjusted_r_squared > 0.0)

    def verdict(self) -> str:
        """One sentence: whether the ranking is significant, with the numbers that say so."""
        if not self.inputs or not math.isfinite(self.r_squared):
            return "no ranking: no input varies or the output is constant"
        stats = (f"R^2 {self.r_squared:.3f}, adjusted R^2 {self.adjusted_r_squared:.3f}, F-test p = "
                 f"{format_p(self.p_value)} ({len(self.inputs)} inputs, {self.samples} samples)")
        if not self.significant:
            return (f"not significant: {stats}; the linear fit explains no more than noise would "
                    f"(noise alone averages R^2 = {len(self.inputs) / max(self.samples - 1, 1):.2f}), "
                    "so the order of the tolerances says nothing")
        matter = [f.field for f in self.fields if f.p_value <= self.alpha]
        return (f"significant: {stats}; tolerances that matter (partial F-test p <= {self.alpha:g}): "
                + (", ".join(matter) if matter else "none on its own"))


def format_p(value: float) -> str:
    """A p-value for text: 3 significant digits, ``< 1e-12`` below that."""
    if not math.isfinite(value):
        return "n/a"
    return "< 1e-12" if value < 1e-12 else f"{value:.3g}"


def field_of(name: str) -> str:
    """The field an input belongs to: its last path component (``"absorbers.3.mass"`` -> ``"mass"``)."""
    return name.rsplit(".", 1)[-1]


def standardised_regression(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """SRC of ``y`` on the columns of ``x`` (least squares on z-scores) and the fit's R^2.

    Parameters
    ----------
    x : array, shape (n, p)
        Inputs; every column must vary.
    y : array, shape (n,)

    Returns
    -------
    (numpy.ndarray, float)
        The p coefficients (0 for a constant ``y``) and R^2 (nan for a constant ``y``).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    zx = (x - x.mean(axis=0)) / x.std(axis=0)
    sy = y.std()
    if not sy > 0:
        return np.zeros(x.shape[1]), float("nan")
    zy = (y - y.mean()) / sy
    beta, *_ = np.linalg.lstsq(zx, zy, rcond=None)
    residual = zy - zx @ beta
    return beta, float(1.0 - residual @ residual / (zy @ zy))


def regression_test(r_squared: float, samples: int, inputs: int) -> tuple[float, float, float]:
    """Adjusted R^2, F statistic and p-value of a least-squares fit with an intercept.

    Parameters
    ----------
    r_squared : float
        Of the fit (dimensionless).
    samples, inputs : int
        n and p; ``n > p + 1``.

    Returns
    -------
    (float, float, float)
        ``1 - (1 - R^2)(n - 1)/(n - p - 1)``, ``F = (R^2 / p) / ((1 - R^2)/(n - p - 1))`` and
        ``P(F(p, n - p - 1) >= F)`` (0 for an exact fit; nan for a nan R^2).
    """
    from scipy.stats import f as f_dist

    n, p = int(samples), int(inputs)
    dof = n - p - 1
    if dof < 1 or p < 1:
        raise ValueError(f"{n} samples for {p} inputs: need at least {p + 2}")
    if not math.isfinite(r_squared):
        return float("nan"), float("nan"), float("nan")
    adjusted = 1.0 - (1.0 - r_squared) * (n - 1) / dof
    if r_squared >= 1.0:
        return adjusted, float("inf"), 0.0
    f_stat = (r_squared / p) / ((1.0 - r_squared) / dof)
    return float(adjusted), float(f_stat), float(f_dist.sf(f_stat, p, dof))


def partial_f_test(x: np.ndarray, y: np.ndarray, columns, r_squared: float) -> float:
    """p-value of the partial F-test of ``columns`` of ``x``: does the fit on every column
    (R^2 ``r_squared``) explain more than the fit without them?"""
    from scipy.stats import f as f_dist

    n, p = x.shape
    columns = list(columns)
    q, dof = len(columns), n - p - 1
    if r_squared >= 1.0:
        return 0.0
    rest = [j for j in range(p) if j not in set(columns)]
    reduced = standardised_regression(x[:, rest], y)[1] if rest else 0.0
    f_stat = max(r_squared - reduced, 0.0) / q / ((1.0 - r_squared) / dof)
    return float(f_dist.sf(f_stat, q, dof))


def basic_interval(estimate: np.ndarray, replicates: np.ndarray, confidence: float = CONFIDENCE) -> np.ndarray:
    """Basic (reverse percentile) bootstrap interval ``(2 t - q_high, 2 t - q_low)`` of each
    ``estimate`` t, with ``q`` the replicates' quantiles at ``(1 -/+ confidence) / 2``: it
    corrects the bias of the resamples (a sum of squared coefficients grows with noise), where
    the plain percentile interval would repeat it.

    Parameters
    ----------
    estimate : array, shape (m,)
    replicates : array, shape (k, m)
    confidence : float

    Returns
    -------
    numpy.ndarray, shape (m, 2)
    """
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(np.asarray(replicates, dtype=float), [tail, 100.0 - tail], axis=0)
    t = np.asarray(estimate, dtype=float)
    return np.column_stack([2.0 * t - high, 2.0 * t - low])


def bootstrap_src(x: np.ndarray, y: np.ndarray, resamples: int = RESAMPLES, seed: int = 0) -> np.ndarray:
    """SRCs of ``resamples`` pairs-bootstrap resamples (rows of ``x`` and ``y`` drawn with
    replacement by ``numpy.random.default_rng(seed)``, the regression refitted on each).

    Returns
    -------
    numpy.ndarray, shape (k, p)
        One row per resample that has every input and the output varying (``k <= resamples``).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    rng = np.random.default_rng(seed)
    n = y.size
    out = []
    for _ in range(int(resamples)):
        idx = rng.integers(0, n, n)
        xs, ys = x[idx], y[idx]
        if not (np.all(xs.std(axis=0) > 0) and ys.std() > 0):
            continue
        out.append(standardised_regression(xs, ys)[0])
    return np.array(out, dtype=float).reshape(len(out), x.shape[1])


@dataclass
class ToleranceStudy:
    """Per-sample results of a Monte-Carlo tolerance study.

    Attributes
    ----------
    inputs : tuple of str
        Input names (``"absorbers.<pendulum>.<field>"``), the columns of :attr:`x`.
    x : numpy.ndarray, shape (samples, inputs)
        The values each sample ran with (the field's unit).
    percent : numpy.ndarray
        %Att per sample; nan for a sample that did not complete.
    max_swing_deg : numpy.ndarray
        Largest swing per sample over the steady window, deg; nan if not complete.
    status : tuple of str
    nominal : dict
        ``percent`` and ``max_swing_deg`` of the nominal run (no deviation), if known.
    title : str
    """

    inputs: tuple[str, ...]
    x: np.ndarray
    percent: np.ndarray
    max_swing_deg: np.ndarray
    status: tuple[str, ...]
    nominal: dict = field(default_factory=dict)
    title: str = ""

    @classmethod
    def from_rows(cls, rows: list[dict], *, nominal: dict | None = None, title: str = "") -> "ToleranceStudy":
        """From one dict per sample: ``inputs`` (name -> value), ``status``, ``percent`` (%)
        and ``max_swing_deg`` (deg; None when not complete). Every row must name the same
        inputs."""
        if not rows:
            raise ValueError("a tolerance study needs at least one sample")
        names = tuple(rows[0]["inputs"])
        for i, r in enumerate(rows):
            if tuple(r["inputs"]) != names:
                raise ValueError(f"sample {i} names other inputs than sample 0")
        x = np.array([[float(r["inputs"][n]) for n in names] for r in rows], dtype=float).reshape(len(rows), len(names))

        def column(key):
            return np.array([np.nan if r.get(key) is None or r.get("status") != "complete" else float(r[key])
                             for r in rows])

        return cls(names, x, column("percent"), column("max_swing_deg"), tuple(r.get("status", "?") for r in rows),
                   dict(nominal or {}), title)

    @property
    def samples(self) -> int:
        return len(self.status)

    @property
    def complete(self) -> np.ndarray:
        """Mask of the samples that completed."""
        return np.array([s == "complete" for s in self.status]) & np.isfinite(self.percent)

    def values(self, quantity: str = "percent") -> np.ndarray:
        """The complete samples' ``quantity`` (:data:`QUANTITIES`)."""
        if quantity not in QUANTITIES:
            raise ValueError(f"quantity must be one of {QUANTITIES}, got {quantity!r}")
        data = getattr(self, quantity)
        return data[self.complete & np.isfinite(data)]

    def quantiles(self, q=(0.05, 0.25, 0.5, 0.75, 0.95), quantity: str = "percent") -> dict[float, float]:
        """Quantiles (linear interpolation, numpy's default) of the complete samples."""
        v = self.values(quantity)
        if not v.size:
            return {float(p): float("nan") for p in q}
        return {float(p): float(np.quantile(v, p)) for p in q}

    def yield_fraction(self, target_percent: float) -> float:
        """Fraction of ALL samples whose %Att is at least ``target_percent`` (a sample that did
        not complete fails)."""
        ok = np.nan_to_num(self.percent, nan=-np.inf) >= target_percent
        return float(np.count_nonzero(ok & self.complete) / self.samples)

    def sensitivity(self, quantity: str = "percent", *, resamples: int = RESAMPLES, seed: int = 0,
                    confidence: float = CONFIDENCE, alpha: float = ALPHA) -> Sensitivity:
        """Standardised regression coefficients of ``quantity`` on the varying inputs, the
        fields ranked by ``sqrt(sum SRC^2)`` over their inputs, and how sure that is: adjusted
        R^2, F-test, per-field partial F-tests and bootstrap intervals (module doc).

        Parameters
        ----------
        resamples : int
            Bootstrap resamples (0: no intervals).
        seed : int
            Of the resampling's ``numpy.random.default_rng``.
        confidence : float
            Level of the intervals, in (0, 1).
        alpha : float
            Largest p-value counted as significant.

        Raises
        ------
        ValueError
            With fewer complete samples than varying inputs + 2 (the fit would be exact).
        """
        if not 0.0 < confidence < 1.0:
            raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")
        data = getattr(self, quantity)
        keep = self.complete & np.isfinite(data)
        x, y = self.x[keep], data[keep]
        varying = [j for j in range(x.shape[1]) if x.shape[0] > 1 and np.ptp(x[:, j]) > 0]
        names = tuple(self.inputs[j] for j in varying)
        if not varying:
            return Sensitivity(quantity, (), np.zeros(0), float("nan"), (), int(keep.sum()),
                               confidence=confidence, alpha=alpha)
        if x.shape[0] < len(varying) + 2:
            raise ValueError(f"{x.shape[0]} complete samples for {len(varying)} varying inputs; "
                             f"need at least {len(varying) + 2}")
        x = x[:, varying]
        beta, r2 = standardised_regression(x, y)
        adjusted, f_stat, p_value = regression_test(r2, x.shape[0], x.shape[1])
        groups: dict[str, list[int]] = {}
        for j, name in enumerate(names):
            groups.setdefault(field_of(name), []).append(j)

        def importance(b: np.ndarray) -> np.ndarray:
            """Per field (``groups``' order) the root sum of squared SRCs; b: (..., inputs)."""
            return np.stack([np.sqrt(np.sum(b[..., cols] ** 2, axis=-1)) for cols in groups.values()], axis=-1)

        boot = bootstrap_src(x, y, resamples, seed) if resamples > 0 and math.isfinite(r2) else np.zeros((0, len(names)))
        nan2 = (float("nan"), float("nan"))
        imp = importance(beta)
        if boot.shape[0]:
            c_int = basic_interval(beta, boot, confidence)
            boot_imp = importance(boot)
            f_int = np.clip(basic_interval(imp, boot_imp, confidence), 0.0, None)
            first = np.bincount(np.argmax(boot_imp, axis=1), minlength=len(groups)) / boot.shape[0]
        else:
            c_int = np.full((len(names), 2), np.nan)
            f_int = np.full((len(groups), 2), np.nan)
            first = np.full(len(groups), np.nan)
        fields = []
        for g, (fname, cols) in enumerate(groups.items()):
            p_field = partial_f_test(x, y, cols, r2) if math.isfinite(r2) else float("nan")
            interval = (float(f_int[g, 0]), float(f_int[g, 1])) if boot.shape[0] else nan2
            fields.append(FieldImportance(fname, float(imp[g]), interval, p_field, float(first[g]), len(cols)))
        fields.sort(key=lambda f: -f.importance)
        ranking = tuple((f.field, f.importance) for f in fields)
        return Sensitivity(quantity, names, beta, r2, ranking, int(keep.sum()), adjusted, f_stat, p_value,
                           c_int, tuple(fields), int(boot.shape[0]), float(confidence), float(alpha))

    def moments(self) -> "ToleranceStudy":
        """The same samples with each field's inputs summed up over the pendula: two inputs per
        field, ``"mean.<field>"`` and ``"spread.<field>"``, the mean and the standard deviation
        (ddof 0) over the pendula of the deviations from each input's mean over the samples
        (the field's unit). A regression on these sees what the per-pendulum fit cannot: an
        effect of how much the pendula differ from each other, whatever its sign (a mistuning
        spread), with 2 inputs per field instead of one per pendulum. Inputs without a field
        path (``"a.b"``) count as their own pendulum of the field ``field_of(name)``."""
        groups: dict[str, list[int]] = {}
        for j, name in enumerate(self.inputs):
            groups.setdefault(field_of(name), []).append(j)
        centred = self.x - self.x.mean(axis=0) if self.x.shape[0] else self.x
        names, columns = [], []
        for fname, cols in groups.items():
            d = centred[:, cols]
            names += [f"mean.{fname}", f"spread.{fname}"]
            columns += [d.mean(axis=1), d.std(axis=1)]
        x = np.column_stack(columns) if columns else np.zeros((self.x.shape[0], 0))
        return ToleranceStudy(tuple(names), x, self.percent, self.max_swing_deg, self.status, dict(self.nominal),
                              self.title)

    def plot(self, target_percent: float | None = None):
        """Histograms of %Att (with the target) and of the largest swing, and the sensitivity
        bars: :func:`cpva_mbs.plots.tolerance.plot_tolerance`."""
        from cpva_mbs.plots.tolerance import plot_tolerance

        return plot_tolerance(self, target_percent)
