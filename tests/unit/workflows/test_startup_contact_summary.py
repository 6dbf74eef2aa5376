"""The start-up summary's contact line: a penetration's summary is its deepest value (its
negative values are gaps to the contact, not depths), the other signals' their largest |value|."""
from __future__ import annotations

from cpva_mbs.workflows.startup import _largest


def test_a_penetration_reports_its_depth_not_its_largest_gap():
    # a pendulum 21 mm clear of one stop and 0.64 mm into the other
    assert _largest("point_mass[0].0.stop.cap_penetration", [-0.0209, -0.001, 0.00064]) == 0.00064
    assert _largest("point_mass[0].0.stop.cap_penetration", [-0.0209, -0.001]) == 0.0  # never in contact


def test_forces_and_rates_report_their_largest_magnitude():
    assert _largest("point_mass[0].0.stop.cap_force", [0.0, 576.0, 12.0]) == 576.0
    assert _largest("point_mass[0].0.stop.cap_penetration_rate", [-1.93, 0.5]) == 1.93
