"""The default fixed step: per-period resolution, bounded by stiff rotors' stability limit."""
from __future__ import annotations

import math

import cpva_mbs as cm
from cpva_mbs.run.simulate import STEPS_PER_PERIOD, model_solver


def test_point_mass_step_resolves_the_period(models_dir):
    model = cm.load_model(models_dir / "cirelli_morphologies" / "pm_order1.toml")
    period = 2 * math.pi / model.speed  # order 1 at 875 rpm: 68.6 ms
    step = cm.default_step(model)
    assert period / STEPS_PER_PERIOD / 1.6 < step <= period / STEPS_PER_PERIOD  # nice rounding loses < 1.6x


def test_driveline_step_respects_the_explicit_stability_limit(models_dir):
    # The crank shafts ring at kHz: an order-based step (2e-3 s at idle) would diverge.
    model = cm.load_model(models_dir / "zeng_dmf_startup" / "startup_baseline.toml")
    step = cm.default_step(model)
    assert step <= model.rotor.stable_step(model_solver(model))
    omega_max = 2 * math.pi * max(model.rotor.natural_frequencies_hz())
    assert omega_max * step < 2 * math.sqrt(2)  # RK44's bound on the imaginary axis
