"""Design and tuning tools: pure functions, no simulation."""
from cpva_mbs.design.roller_tuning import (
    link_length_for_order,
    rolling_inertia_functions,
    rolling_linear_order,
    tune_roller_slot_geometry,
)
from cpva_mbs.design.tuning import (
    cancelling_amplitude,
    point_mass_length_for_order,
    point_mass_order,
    rad_s_to_rpm,
    rpm_to_rad_s,
)

__all__ = [
    "cancelling_amplitude",
    "link_length_for_order",
    "point_mass_length_for_order",
    "point_mass_order",
    "rad_s_to_rpm",
    "rolling_inertia_functions",
    "rolling_linear_order",
    "rpm_to_rad_s",
    "tune_roller_slot_geometry",
]
