"""Tolerance studies by Monte-Carlo: ``[monte_carlo]`` in a study file.

Every pendulum of the model gets its own manufacturing deviations: a group of ``count``
pendula is split into ``count`` groups of one pendulum each at its own angular position
(``angle_offset + 2 pi k / count``, :func:`split_groups`), and each of these single groups has
the fields named in ``[monte_carlo.fields]`` shifted by values drawn from the field's
distribution. Every sample is one :class:`~cpva_mbs.workflows.studies.spec.StudyCase` with all pendula,
run by the ordinary study runner (in parallel, cached by content). The draws come from
``numpy.random.default_rng(seed)`` in a fixed order (:func:`draw_deviations`), so a study file
and its seed give the same samples on any machine.

A field's deviation is added to the nominal value (``relative = false``, in the field's unit)
or multiplies it by ``1 + deviation`` (``relative = true``). Distributions:

* ``normal``: ``mean`` (default 0) and ``sd``;
* ``uniform``: ``limits = [low, high]``;
* ``truncated_normal``: ``mean``, ``sd`` and ``limits``: a normal restricted to the limits
  (drawn by inverting the normal CDF over the limits' probability range, one uniform draw
  per value, so the number of draws never depends on the values).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

from cpva_mbs.core.errors import ModelError
from cpva_mbs.model import checks
from cpva_mbs.model.reader import Section, read_toml
from cpva_mbs.model.spec import Model

DISTRIBUTIONS = ("normal", "uniform", "truncated_normal")
NOMINAL_NAME = "nominal"
SAMPLE_FIELD = "monte_carlo.sample"
"""Key of a Monte-Carlo case's ``values`` holding its sample number (-1 for the nominal case)."""


@dataclass(frozen=True)
class Tolerance:
    """The distribution of one field's deviation from its nominal value.

    Attributes
    ----------
    field : str
        The ``[[absorbers]]`` field of every pendulum it shifts (e.g. ``"link_length"``, m;
        ``"angle_offset_deg"``, deg).
    distribution : {"normal", "uniform", "truncated_normal"}
    mean, sd : float
        Of the (untruncated) normal, in the field's unit (or as a fraction with ``relative``).
    limits : tuple of float or None
        ``(low, high)`` of a uniform or truncated normal.
    relative : bool
        The deviation is a fraction of the nominal value (value = nominal (1 + d)).
    """

    field: str
    distribution: str
    mean: float = 0.0
    sd: float = 0.0
    limits: tuple[float, float] | None = None
    relative: bool = False

    def __post_init__(self):
        where = f"monte_carlo.fields.{self.field}"
        checks.string(self.distribution, f"{where}.distribution", choices=DISTRIBUTIONS)
        checks.number(self.mean, f"{where}.mean")
        checks.number(self.sd, f"{where}.sd", nonnegative=True)
        if self.distribution == "normal" and self.limits is not None:
            raise ModelError("a normal has no limits (use 'truncated_normal')", field=f"{where}.limits")
        if self.distribution != "normal":
            if self.limits is None:
                raise ModelError(f"a {self.distribution} needs limits = [low, high]", field=f"{where}.limits")
            low, high = self.limits
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ModelError(f"expected finite limits with low <= high, got {list(self.limits)}",
                                 field=f"{where}.limits")
            if self.distribution == "truncated_normal" and not low <= self.mean <= high:
                raise ModelError(f"the mean {self.mean:g} must lie inside the limits {list(self.limits)}",
                                 field=f"{where}.mean")

    def draw(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        """Deviations of this distribution, ``shape`` of them: one call on ``rng``
        (``normal`` or ``uniform``), whatever the values."""
        if self.distribution == "normal":
            return rng.normal(self.mean, self.sd, shape)
        low, high = self.limits  # type: ignore[misc]
        if self.distribution == "uniform":
            return rng.uniform(low, high, shape)
        u = rng.uniform(0.0, 1.0, shape)
        if self.sd == 0.0:
            return np.full(shape, self.mean)
        # not scipy's truncnorm.ppf: it agrees only to 2e-15 sd, so every seed's samples and cached runs would change
        dist = NormalDist()
        a, b = dist.cdf((low - self.mean) / self.sd), dist.cdf((high - self.mean) / self.sd)
        p = a + u * (b - a)
        # keep clear of 0 and 1, where the inverse is infinite (limits far in the tails)
        p = np.clip(p, 1e-300, 1.0 - 1e-16)
        z = np.vectorize(dist.inv_cdf, otypes=[float])(p)
        return np.clip(self.mean + self.sd * z, low, high)


@dataclass(frozen=True)
class MonteCarloSpec:
    """``[monte_carlo]``: samples of a model whose every pendulum has its own deviations.

    Attributes
    ----------
    model : str
        The model file (resolved path).
    samples : int
    seed : int
        Of ``numpy.random.default_rng``.
    tolerances : tuple of Tolerance
        In the file's order (the order of the draws).
    target_percent : float or None
        %Att a sample must reach to count in the yield.
    name : str
        Prefix of the case names.
    """

    model: str
    samples: int
    seed: int
    tolerances: tuple[Tolerance, ...]
    target_percent: float | None = None
    name: str = "mc"

    @property
    def fields(self) -> tuple[str, ...]:
        return tuple(t.field for t in self.tolerances)


def read_monte_carlo(sec: Section, model_path: str) -> MonteCarloSpec:
    """The spec from the ``[monte_carlo]`` section (``model_path``: its ``model`` resolved)."""
    samples = sec.integer("samples", minimum=1)
    seed = sec.integer("seed", minimum=0)
    target = sec.number("target_percent", None, minimum=-1e9, maximum=100.0, unit="%")
    name = sec.string("name", "mc")
    fields_sec = sec.section("fields")
    tolerances = []
    for key in list(fields_sec.data):
        fs = fields_sec.section(key)
        dist = fs.string("distribution", choices=DISTRIBUTIONS)
        limits = fs.numbers("limits", length=2) if dist != "normal" else None
        sd = fs.number("sd", nonnegative=True) if dist != "uniform" else 0.0
        mean = fs.number("mean", 0.0) if dist != "uniform" else 0.0
        relative = fs.boolean("relative", False)
        fs.done()
        try:
            tolerances.append(Tolerance(key, dist, float(mean), float(sd),
                                        tuple(float(v) for v in limits) if limits is not None else None, relative))
        except ModelError as exc:
            raise ModelError(exc.reason, source=sec.source, field=exc.field) from None
    if not tolerances:
        raise fields_sec.error(None, "expected at least one field with its distribution")
    sec.done()
    return MonteCarloSpec(model_path, samples, seed, tuple(tolerances), target, name)


def load_tolerances(path) -> MonteCarloSpec:
    """The ``[monte_carlo]`` spec of a tolerance study file, without building its samples'
    models (for a yield constraint: the units are drawn around each searched design). The
    spec's ``model`` is resolved relative to the file and not read.

    Raises
    ------
    ModelError
        Naming the file, for an unreadable file, a missing ``[monte_carlo]`` or a bad entry.
    """
    from pathlib import Path

    path = Path(path)
    source = str(path)
    data = read_toml(path, "study file")
    sec = Section(data, "", source).section("monte_carlo", required=False)
    if sec is None:
        raise ModelError("expected a [monte_carlo] section (the tolerances)", source=source, field="monte_carlo")
    model = (path.parent / sec.string("model")).resolve()
    return read_monte_carlo(sec, str(model))


# -- the pendula ------------------------------------------------------------------------------
def split_groups(model: Model) -> list[dict]:
    """Every pendulum of ``model`` as its own ``[[absorbers]]`` table: ``count = 1`` at its
    angular position (degrees), simulated on its own coordinate; in the groups' order, then
    the pendula's (``angle_offset + 2 pi k / count``)."""
    out = []
    for group in model.absorbers:
        table = group.to_dict()
        solved = group.solved_length()
        if "tuning_order" in table and solved is not None:  # a length solved for an order: the nominal to shift
            del table["tuning_order"]
            table[solved[0]] = float(solved[1])
        for angle in group.pendulum_angles():
            single = copy.deepcopy(table)
            single["count"] = 1
            single["angle_offset_deg"] = math.degrees(angle)
            if "simulate_each" in single:
                single["simulate_each"] = True
            out.append(single)
    return out


def _check_field(tables: list[dict], name: str, source: str) -> None:
    """Refuse a tolerance on a field that some pendulum does not have as a number."""
    for table in tables:
        nominal = table.get(name)
        if not isinstance(nominal, (int, float)) or isinstance(nominal, bool):
            raise ModelError(f"no numeric field {name!r} in the {table.get('morphology')} pendula "
                             "(a [[absorbers]] field such as link_length, roller_radius, mass, inertia, "
                             "angle_offset_deg)", source=source, field=f"monte_carlo.fields.{name}")


def draw_deviations(spec: MonteCarloSpec, pendula: int) -> dict[str, np.ndarray]:
    """Field -> deviations, shape ``(samples, pendula)``: one draw per field in the spec's
    order from ``numpy.random.default_rng(seed)``."""
    rng = np.random.default_rng(spec.seed)
    return {t.field: t.draw(rng, (spec.samples, pendula)) for t in spec.tolerances}


def perturbed_tables(tables: list[dict], spec: MonteCarloSpec, deviations: dict[str, np.ndarray],
                     sample: int, source: str) -> list[dict]:
    """The single-pendulum ``tables`` with sample ``sample``'s deviations applied."""
    out = []
    for p, table in enumerate(tables):
        table = copy.deepcopy(table)
        for tol in spec.tolerances:
            nominal = table[tol.field]
            d = float(deviations[tol.field][sample, p])
            table[tol.field] = float(nominal) * (1.0 + d) if tol.relative else float(nominal) + d
        out.append(table)
    return out


def monte_carlo_cases(base: Model, spec: MonteCarloSpec, common: dict, source: str) -> list:
    """The nominal case (every pendulum split, no deviation) and one case per sample.

    ``base`` is the model file's model with ``[study.replace]`` applied; ``common`` the
    study's overrides, applied before the pendula are split (so ``"absorbers.0.contact_model"``
    names the file's group). A case's ``values`` hold :data:`SAMPLE_FIELD` and, per pendulum
    ``p`` and field ``f``, ``"absorbers.<p>.<f>"``: the value it runs with. More samples (or
    samples x pendula) than the limits allow (:func:`cpva_mbs.run.guards.check_monte_carlo`) raise
    a :class:`~cpva_mbs.core.errors.LimitError` before anything is drawn.
    """
    from cpva_mbs.run.guards import check_monte_carlo
    from cpva_mbs.workflows.studies.spec import PaperValue, StudyCase, _case_model, vary

    check_monte_carlo(spec.samples, sum(g.count for g in base.absorbers), field="monte_carlo.samples",
                      source=source)
    nominal = vary(base, common, study_source=source, field_name="study.overrides", model_source=spec.model) \
        if common else base
    tables = split_groups(nominal)
    for tol in spec.tolerances:
        _check_field(tables, tol.field, source)
    deviations = draw_deviations(spec, len(tables))
    cases = []
    for k in range(-1, spec.samples):
        changed = tables if k < 0 else perturbed_tables(tables, spec, deviations, k, source)
        label = NOMINAL_NAME if k < 0 else f"sample_{k:04d}"
        described = f"{spec.model} (monte carlo: {label}, seed {spec.seed})"
        model = _case_model(nominal, {"absorbers": changed}, described, source, "monte_carlo.fields")
        values = {SAMPLE_FIELD: k}
        for p, table in enumerate(changed):
            for tol in spec.tolerances:
                values[f"absorbers.{p}.{tol.field}"] = table[tol.field]
        cases.append(StudyCase(f"{spec.name}__{label}", model, described, label, (), PaperValue(), values,
                               spec.name))
    return cases


def nominal_values(study) -> dict[str, float]:
    """The nominal case's values of a Monte-Carlo ``study`` (pendulum field -> value)."""
    for case in study.cases:
        if case.values.get(SAMPLE_FIELD) == -1:
            return {k: v for k, v in case.values.items() if k != SAMPLE_FIELD}
    return {}

