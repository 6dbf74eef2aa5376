"""The step rule's assumption about generalized-alpha, checked where it is set: at the default
spectral radius (:data:`cpva_mbs.core.options.SPECTRAL_RADIUS`) the measured period error is
:data:`~cpva_mbs.core.options.GA_PERIOD_ERROR_FACTOR` times (omega h)^2/12."""
from __future__ import annotations

import pytest

from cpva_mbs.run.exudyn.accuracy import period_error
from cpva_mbs.core.options import GA_PERIOD_ERROR_FACTOR, SPECTRAL_RADIUS

pytestmark = pytest.mark.exudyn


@pytest.mark.parametrize("omega_h", [0.02, 0.05, 0.1])
def test_period_error_factor_holds_at_the_default_spectral_radius(omega_h):
    """Measured 1.0124, 1.0123, 1.0118 (the (omega h)^4 term lowers it at 0.1): within 0.1 %
    of the factor, which is what the penalty step's budget (1e-6 to 2e-6) can afford."""
    assert period_error("generalized_alpha", omega_h, SPECTRAL_RADIUS) / (omega_h**2 / 12.0) == pytest.approx(
        GA_PERIOD_ERROR_FACTOR, rel=1e-3)


def test_the_factor_depends_on_the_spectral_radius():
    """The assumption matters: at 0.8 the factor is 1.055 (4 % off), so changing the default
    radius without the factor would break the step rule."""
    factor = period_error("generalized_alpha", 0.05, 0.8) / (0.05**2 / 12.0)
    assert abs(factor / GA_PERIOD_ERROR_FACTOR - 1.0) > 0.03
