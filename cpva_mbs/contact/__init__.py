"""Contact kernels: normal force (Choi et al.), stick-slip friction (after Pennestrì et al.)
and Hertz line contact with its power-law fit. SI units; kernels take a math backend ``xm``
(:mod:`cpva_mbs.core.xmath`) so they run on NumPy and record as Exudyn symbolic expressions."""
from cpva_mbs.contact.friction import (
    FrictionParameters,
    coulomb_force,
    creep_rate,
    friction_force,
    regularized_sign,
)
from cpva_mbs.contact.hertz import (
    STEEL_E,
    STEEL_NU,
    HertzFit,
    contact_length_for_stiffness,
    fit_hertz_contact,
    fit_power_law,
    line_contact_approach,
    line_contact_width,
    local_exponent,
)
from cpva_mbs.contact.impact import ImpactResponse, impact_response, undamped_impact
from cpva_mbs.contact.normal import (
    ContactParameters,
    linearized_stiffness,
    normal_force,
    static_penetration,
)

__all__ = [
    "ContactParameters",
    "normal_force",
    "static_penetration",
    "linearized_stiffness",
    "ImpactResponse",
    "impact_response",
    "undamped_impact",
    "FrictionParameters",
    "friction_force",
    "creep_rate",
    "coulomb_force",
    "regularized_sign",
    "HertzFit",
    "line_contact_width",
    "line_contact_approach",
    "local_exponent",
    "fit_power_law",
    "fit_hertz_contact",
    "contact_length_for_stiffness",
    "STEEL_E",
    "STEEL_NU",
]
