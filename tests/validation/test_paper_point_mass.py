"""The paper's point-mass cases (Cirelli et al., Table 2, 40 s, 875 rpm).

The paper reports %Att = 96 % for PM at order 1 and order 2 (Adams, its own window and band).
The issue's criterion is the order-wise attenuation >= 95 %: linear theory (docs/physics.md §2) puts
the tuned pendulum's anti-resonance exactly at the excitation order, so only the pendula's
amplitude-dependent detuning (~Phi^2/16 = 5e-4 at Phi = 0.09 rad) leaves a residual, which
is far below 5 %. %Att is reported; its value depends on the band (see README).
"""
from __future__ import annotations

import pytest

import cpva_mbs as cm


@pytest.mark.parametrize(
    "name, orders",
    [("pm_order1", [1.0]), ("pm_order2", [2.0]), ("pm_orders12", [1.0, 2.0])],
)
def test_paper_pm_case_attenuates_every_excited_order(models_dir, name, orders, record_property):
    model = cm.load_model(models_dir / "cirelli_morphologies" / f"{name}.toml")
    run = cm.simulate(model)
    base = cm.simulate_baseline(model)
    att = cm.attenuation(run, base)
    record_property("attenuation_percent", att.percent)
    assert [o.order for o in att.orders] == orders
    for o in att.orders:
        assert o.percent >= 95.0, f"order {o.order}: {o.percent:.2f} %"
    # The bare rotor's response is T/J at each order (rigid body, no absorber): 94.97 and
    # 28.25 rad/s^2, the paper's "about 95" and "up to 25" peaks.
    for o, amplitude in zip(att.orders, model.excitation.amplitudes):
        assert o.without_absorbers == pytest.approx(amplitude / model.rotor.inertia, rel=2e-3)
    # Circular pendula add the second harmonic of their own order (paper §5).
    top = max(orders)
    extra = [w for h, w, wo in zip(att.harmonic_orders, att.harmonic_with, att.harmonic_without) if h == 2 * top]
    assert extra and extra[0] > 0.1
    assert 85.0 < att.percent < 100.0
