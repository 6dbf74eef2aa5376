"""Design and tuning tools: pure functions, no simulation."""
from cpva_mbs.design.tuning import (
    cancelling_amplitude,
    point_mass_length_for_order,
    point_mass_order,
    rad_s_to_rpm,
    rpm_to_rad_s,
)

__all__ = [
    "cancelling_amplitude",
    "point_mass_length_for_order",
    "point_mass_order",
    "rad_s_to_rpm",
    "rpm_to_rad_s",
]
