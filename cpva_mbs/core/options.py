"""The sets of allowed option values, each defined once as a ``Literal`` type with the tuple
of its values (for readers, CLI choices and error messages)."""
from __future__ import annotations

import os
from typing import TYPE_CHECKING, Literal, get_args

if TYPE_CHECKING:
    from cpva_mbs.components.rotors.base import Rotor

Solver = Literal["rk67", "rk44", "dopri5", "generalized_alpha"]
"""Time integrators: explicit Runge-Kutta 6(7), classical RK4, Dormand-Prince 5 (all fixed
step) and the implicit generalized-alpha (needed by constraints, e.g. the roller-slot pin)."""
SOLVERS: tuple[str, ...] = get_args(Solver)
EXPLICIT_SOLVERS: frozenset[str] = frozenset({"rk67", "rk44", "dopri5"})

Baseline = Literal["removed", "locked"]
"""Reference run for the attenuation: the rotor without its absorbers, or with the pendula
locked in their central pose (same total inertia)."""
BASELINES: tuple[str, ...] = get_args(Baseline)

Bins = Literal["harmonics", "all"]
"""Spectral lines summed by %Att: the harmonics of the base order, or every line in the band."""
BINS: tuple[str, ...] = get_args(Bins)

ContactModel = Literal["auto", "rolling", "events", "penalty"]
"""Roller-in-slot contact: ideal rolling handed over mid-run to a detailed model while contact
events last, rolling only, contact events (compliant normal contact, rolling/sliding/lifted
rollers switched at events; explicit), or penalty contact with stick-slip friction (the
reference)."""
CONTACT_MODELS: tuple[str, ...] = get_args(ContactModel)

ExcitationReference = Literal["time", "angle"]
"""What the engine orders are referred to: time at the nominal speed, ``sin(n Omega0 t)`` (the
paper's excitation, the default), or the excited rotor's own angle, ``sin(n theta)``, as a
crankshaft delivers it (the frequency follows the actual speed: run-ups)."""
EXCITATION_REFERENCES: tuple[str, ...] = get_args(ExcitationReference)

ROTOR_CLASSES: dict[str, type[Rotor]] = {}
"""``[rotor] type`` name -> rotor class: the dict of the rotor registry
(:data:`cpva_mbs.modelfile.registry.ROTORS`, filled by :func:`cpva_mbs.modelfile.registry.register_rotor`),
kept in this bottom layer so that the layers below the registry (:mod:`cpva_mbs.core.signals`,
:mod:`cpva_mbs.model.spec`) can ask a registered class what it declares."""


SPECTRAL_RADIUS = 0.9
"""Generalized-alpha's spectral radius at infinite frequency (-), the implicit solver's
default: below 1 it damps the penalty model's unresolved contact modes."""
GA_PERIOD_ERROR_FACTOR = 1.012
"""Generalized-alpha's relative period error is this times (omega h)^2/12 at
:data:`SPECTRAL_RADIUS` (measured by :func:`cpva_mbs.run.exudyn.accuracy.period_error`:
1.0123 at omega h = 0.05; 1.055 at a spectral radius of 0.8, 1.000 at 1; tests/unit/run/exudyn/test_accuracy.py
checks it). The penalty roller models' step rule rests on it."""

MAX_TEXT_CHARS = 2_000
"""Characters of a text field of a model or study file (names, labels, titles, sources,
notes); the longest shipped one has 799. Titles are drawn on every figure."""
NO_LIMITS_ENV = "CPVA_MBS_NO_LIMITS"
"""Environment variable that lifts the limits (``1``, ``true`` or ``yes``); inherited by a study's
worker processes."""


def limits_enabled(limits: bool | None = None) -> bool:
    """``limits`` if given, else False when ``$CPVA_MBS_NO_LIMITS`` is ``1``/``true``/``yes``."""
    if limits is not None:
        return bool(limits)
    return os.environ.get(NO_LIMITS_ENV, "").strip().lower() not in ("1", "true", "yes")
