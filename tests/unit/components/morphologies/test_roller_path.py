"""The roller_path morphology's inertia functions and design against independent references:
the point mass on a Denman path (closed-form energy, :func:`path_linear_order`), the circular
roller-slot model of a parallel bifilar four-bar, and the model-file errors."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.design.path_order import path_linear_order, path_order_vs_amplitude
from cpva_mbs.design.roller_tuning import rolling_inertia_functions
from cpva_mbs.design.slots.denman import denman_path
from cpva_mbs.design.trapezoidal import TrapezoidGeometry
from cpva_mbs.core.errors import ModelError
from cpva_mbs.modelfile import model_from_dict
from cpva_mbs.components.morphologies import RollerPathGroup

M_G, I_G = 0.35875, 2.180375e-05
R, M_R = 0.005, 0.00321
I_R = 0.5 * M_R * R**2


def _group(shape="tautochrone", m_r=M_R, i_r=I_R, **kw):
    args = dict(count=8, mass=M_G, inertia=I_G, rho0=0.03, half_spacing=0.026, roller_radius=R,
                roller_mass=m_r, roller_inertia=i_r, max_travel=0.03, shape=shape, tuning_order=1.0)
    args.update(kw)
    return RollerPathGroup(**args)


@pytest.mark.parametrize("shape", ["circle", "tautochrone", "cycloid"])
def test_massless_rollers_give_the_point_mass_on_path_energy(shape):
    """m_r = I_r = 0: A = m_G |P|^2 + I_G, B = m_G P x P', C = m_G with P the path point shifted
    by the centre-of-mass offset, evaluated here from the path itself (the closed-form Denman
    curve); rounding only (1e-13 relative). The linear order is path_linear_order's."""
    d = 0.004
    g = _group(shape, m_r=0.0, i_r=0.0, mass_offset=d, tuning_order=None, vertex_radius=0.07,
               max_travel=0.02)  # the cycloid's cusp is at rho0 = 0.03 m
    path = denman_path(0.03, g.lambda_value, 0.022, vertex_radius=0.07)
    s = np.linspace(-0.02, 0.02, 41)
    p = path.point(s) - np.array([0.0, d])
    dp = path.derivative(s)
    a, b, c = g.inertia_functions()(s)
    np.testing.assert_allclose(a, M_G * (p**2).sum(-1) + I_G, rtol=1e-13)
    np.testing.assert_allclose(b, M_G * (p[:, 0] * dp[:, 1] - p[:, 1] * dp[:, 0]), rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(c, M_G, rtol=1e-13)
    n_ref = path_linear_order(path, com_offset=(0.0, -d))
    # the fit's A''(0) carries ~1e-10 relative error of A over the travel (InertiaPolynomials)
    assert g.predicted_linear_order() == pytest.approx(n_ref, rel=1e-7)
    assert g.linear_model().tuned_order == pytest.approx(n_ref, rel=1e-7)


def test_circle_reduces_to_the_roller_slot_model_of_a_parallel_bifilar():
    """A trapezoidal four-bar with link_angle = 0 is a parallel bifilar: its rollers' centres
    move on circles of radius l' about A0, B0 and the body translates. The circular roller_path
    group with rho0 = l', pivots +-a, vertex at r + l', G d toward the axis, must give the same
    A, B, C (s = l' beta: B scales by l', C by l'^2), rollers' spin included, to rounding."""
    lk, rc, d = 0.02541, 0.07243, 0.01
    geom = TrapezoidGeometry(math.radians(40.0), 0.0, d, lk, rc, M_G, I_G)
    g = _group("circle", rho0=lk, half_spacing=geom.half_chord, tuning_order=None, vertex_radius=rc + lk,
               mass_offset=d, max_travel=0.008)
    beta = np.linspace(-0.3, 0.3, 13)
    ours = g.inertia_functions()(lk * beta)
    ref = rolling_inertia_functions(geom, R, M_R, I_R)(beta)
    np.testing.assert_allclose(ours[0], ref[0], rtol=1e-13)
    np.testing.assert_allclose(ours[1] * lk, ref[1], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(ours[2] * lk**2, ref[2], rtol=1e-13)


def test_tuning_order_and_the_tautochrone_with_rollers():
    """With rollers, A = M |p - d_eff e_r|^2 + const and C = M + 2 I_r/r^2 (module notes): the
    tuned design's linear order is 1 (fit, 1e-7), the same vertex radius for circle and
    tautochrone, and the order vs amplitude is sqrt(M/C) times the point-mass one of the
    effective centre: constant for the tautochrone, softening for the circle."""
    circle, taut = _group("circle"), _group("tautochrone")
    assert circle.vertex_radius_value == taut.vertex_radius_value
    for g in (circle, taut):
        assert g.design().linear_order == pytest.approx(1.0, rel=1e-7)
    amps = np.array([0.01, 0.02, 0.03])
    m, c = M_G + 2 * M_R, M_G + 2 * M_R + 2 * I_R / R**2
    path_c = denman_path(0.03, 0.0, 0.033, vertex_radius=circle.vertex_radius_value)
    np.testing.assert_allclose(circle.order_vs_amplitude(amps),
                               math.sqrt(m / c) * path_order_vs_amplitude(path_c, amps), rtol=1e-12)
    np.testing.assert_allclose(taut.order_vs_amplitude(amps), 1.0, rtol=1e-9)
    assert circle.order_vs_amplitude([0.03])[0] < 0.95  # the circle really softens (0.938 at rho0 = 0.03 m)


@pytest.mark.parametrize("change, field", [
    ({"shape": "ellipse"}, "shape"),
    ({"lambda": 0.5}, "shape"),            # both shape and lambda
    ({"vertex_radius": 0.06}, "vertex_radius"),  # both vertex_radius and tuning_order
    ({"max_travel": 0.05}, "max_travel"),  # beyond the tautochrone's cusp (0.042 m)
    ({"contact_model": "sliding"}, "contact_model"),
    ({"roller_radius": -1.0}, "roller_radius"),
    ({"half_spacing": 0.0}, "half_spacing"),
    ({"initial_swing": 0.04}, "initial_swing"),
])
def test_model_file_errors_name_the_field(change, field):
    table = {"morphology": "roller_path", "count": 8, "mass": M_G, "inertia": I_G, "shape": "tautochrone",
             "rho0": 0.03, "tuning_order": 1.0, "half_spacing": 0.026, "roller_radius": R, "roller_mass": M_R,
             "max_travel": 0.03}
    table.update(change)
    data = {"rotor": {"type": "rigid", "inertia": 0.06, "speed_rpm": 875.0}, "absorbers": [table]}
    with pytest.raises(ModelError) as err:
        model_from_dict(data)
    assert field in str(err.value), str(err.value)


def test_round_trip_and_swing_limit():
    g = _group("circle", mass_offset=0.002)
    data = {"rotor": {"type": "rigid", "inertia": 0.06, "speed_rpm": 875.0}, "absorbers": [g.to_dict()]}
    (back,) = model_from_dict(data).absorbers
    assert back == g, "the [[absorbers]] table reads back to the same group"
    assert g.swing_limit() == 0.03, "a roller path's swing limit is max_travel (m of arc)"
