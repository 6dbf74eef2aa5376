"""DMF rotor in simulation and the linear analysis of whole models, against independent
references: docs/theory.md §6 matrices written out here, Exudyn's own linearisation of the built
model, the Coulomb-damped oscillator's closed-form decay, and the linear forced response."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from cpva_mbs.run.assembly import build_tree
import cpva_mbs as cm
from cpva_mbs.analysis.linear.whole_model import exudyn_linearization, linear_system, model_modes
from cpva_mbs.run.exudyn import solve
from cpva_mbs.model import AnalysisSpec, Excitation, Meta, Model, SimulationSpec
from cpva_mbs.components.morphologies import PointMassGroup
from cpva_mbs.components.rotors import ArcSpring, DMFRotor
from tests.reference import linear_dmf as ref

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

K_SEED = 20.0 * 180.0 / math.pi  # N m/rad (20 N m/deg)
J1, J2 = 0.2, 0.08


def test_dmf_without_absorbers_has_omega0(models_dir):
    rotor = DMFRotor(J1, J2, 300.0, ArcSpring((K_SEED,)))
    model = Model(rotor)
    f = model_modes(model).frequencies_hz
    assert f[0] == 0.0
    assert f[1] == pytest.approx(math.sqrt(K_SEED * (J1 + J2) / (J1 * J2)) / (2 * math.pi), rel=1e-12)


def test_seed_matrices_and_eigenvalues_match_domain_section_6(models_dir):
    model = cm.load_model(models_dir / "mall_dmf_cpva" / "seed_dmf_cpva.toml")
    m, R, L, rg, omega = 0.5, 0.1, 0.25, 0.0, 300 * math.pi / 30
    M = np.array([[J1, 0, 0], [0, J2 + m * ((R + L) ** 2 + rg**2), m * (L**2 + rg**2 + R * L)],
                  [0, m * (L**2 + rg**2 + R * L), m * (L**2 + rg**2)]])
    K = np.array([[K_SEED, -K_SEED, 0], [-K_SEED, K_SEED, 0], [0, 0, m * R * L * omega**2]])
    system = linear_system(model)
    np.testing.assert_allclose(system.M, M, rtol=1e-7)  # the model file's k has 8 digits
    np.testing.assert_allclose(system.K, K, rtol=1e-7)
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    expected = np.sqrt(np.clip(lam, 0, None)) / (2 * math.pi)
    np.testing.assert_allclose(model_modes(model).frequencies_hz, expected, rtol=1e-7, atol=1e-6)  # eig's rigid mode ~2e-7 Hz


@pytest.mark.parametrize(
    "path",
    ["mall_dmf_cpva/seed_dmf_cpva_order2.toml", "cirelli_morphologies/pm_orders12.toml",
     "cirelli_morphologies/t_conv_order1.toml", "zeng_dmf_startup/dmf_plan1_cpva.toml"],
)
def test_exudyn_linearisation_matches_analytic(models_dir, path):
    """Exudyn's ComputeLinearizedSystem of the built multibody model (numerical derivatives
    of its assembled equations, mapped from relative to absolute coordinates) equals the
    analytic M, K. Tolerance 1e-7: Exudyn's finite-difference jacobian and, for the T, the
    8192-interval mass table (< 1e-8)."""
    model = cm.load_model(models_dir / path)
    analytic = linear_system(model)
    exu = exudyn_linearization(model)
    expected_k = analytic.K.copy()
    spring = getattr(model.rotor, "arc_spring", None)
    if spring is not None and any(spring.levels):
        # About x = 0 the hysteresis element sticks: it adds its stick stiffness T_h1/w
        # between the flywheels, which the analytic model (slip friction = nonlinear) omits.
        k_stick = spring.levels[0] / spring.hysteresis_width
        expected_k[:2, :2] += k_stick * np.array([[1.0, -1.0], [-1.0, 1.0]])
    np.testing.assert_allclose(exu.M, analytic.M, rtol=0, atol=1e-7 * np.abs(analytic.M).max())
    np.testing.assert_allclose(exu.K, expected_k, rtol=0, atol=1e-7 * np.abs(expected_k).max())
    np.testing.assert_allclose(exu.D, analytic.C, rtol=0, atol=1e-7 * max(np.abs(analytic.C).max(), 1.0))


def test_small_amplitude_dmf_cpva_simulation_matches_linear_forced_response():
    """DMF + damped, detuned point-mass CPVA, small order-2 torque: the simulated steady
    secondary and primary acceleration amplitudes at order 2 equal the linear forced response
    within 2 % (the nonlinearity at 1e-3 rad swing is ~1e-6 and both
    transients decay by exp(-6) before the window)."""
    omega = 300 * math.pi / 30
    n, zeta = 2.3, 0.05
    m, R = 0.5, 0.1
    L = R / n**2
    c_p = 2 * zeta * m * L**2 * n * omega
    rotor = DMFRotor(J1, J2, 300.0, ArcSpring((K_SEED,), damping=0.8))
    group = PointMassGroup(count=2, mass=m, pivot_radius=R, length=L, bearing_damping=c_p)
    torque = 0.5
    model = Model(rotor, Excitation((2.0,), (torque,), (), 1.0), (group,), SimulationSpec(end_time=10.0),
                  AnalysisSpec(steady_from=5.0), Meta(title="small DMF"))
    run = cm.simulate(model)
    w = 2 * omega
    system = linear_system(model)
    X = np.linalg.solve(system.K - w**2 * system.M + 1j * w * system.C, torque * system.excitation_vector)
    secondary = cm.spectrum(run).amplitude_at_order(2.0)
    primary = cm.spectrum(run, channel="primary").amplitude_at_order(2.0)
    assert secondary == pytest.approx(w**2 * abs(X[1]), rel=0.02)
    assert primary == pytest.approx(w**2 * abs(X[0]), rel=0.02)
    swing = cm.spectrum(run, channel=run.pendulum_labels[0], derivative=0).amplitude_at_order(2.0)
    assert swing == pytest.approx(abs(X[2]), rel=0.02)


def test_hysteresis_decay_is_the_coulomb_oscillator():
    """Free oscillation of the two flywheels on a linear spring with hysteresis only, a
    Coulomb-damped oscillator in the relative angle: over each half cycle from a peak a to the
    opposite peak b the spring energy lost equals the slip work, k(a^2 - b^2)/2 = T_h (a + b - 2w)
    (the stick phase of travel 2w stores and returns its energy), i.e. about 2 T_h/k per half
    cycle. Peaks within 0.5 % of that recursion (the solver's step error is far smaller)."""
    t_h, width = 2.0, 1e-3
    rotor = DMFRotor(J1, J2, 300.0, ArcSpring((K_SEED,), hysteresis_torque=(t_h,), hysteresis_width=width))
    tree = build_tree(Model(rotor))
    x0 = 0.1
    tree.links[1].q0 = x0
    raw = solve(tree, end_time=0.5, step=2e-4)
    assert raw.ok, raw.message
    x = raw.q[:, 1]
    peaks = [i for i in range(1, len(x) - 1) if x[i] > x[i - 1] and x[i] >= x[i + 1] and x[i] > 0]
    amplitudes = x[peaks]
    assert len(amplitudes) >= 5
    def half_cycle(a):
        k = K_SEED
        # (k/2) b^2 + T_h b + T_h (a - 2w) - (k/2) a^2 = 0, positive root
        c = t_h * (a - 2 * width) - 0.5 * k * a * a
        return (-t_h + math.sqrt(t_h * t_h - 2 * k * c)) / k

    predicted = [x0]
    while len(predicted) < 7:
        predicted.append(half_cycle(half_cycle(predicted[-1])))
    start = 1 if abs(amplitudes[0] - x0) > 1e-6 else 0  # the initial sample is a peak or not
    np.testing.assert_allclose(amplitudes[:5], predicted[start:start + 5], rtol=0.005)
    # the decrement really is hysteretic: about 4 T_h/k per cycle
    assert np.diff(amplitudes[:5]).mean() == pytest.approx(-4 * t_h / K_SEED, rel=0.05)


def test_cli_linear_json(models_dir, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "cpva_mbs", "linear", str(models_dir / "mall_dmf_cpva" / "seed_dmf_cpva_order2.toml"),
         "--speeds", "0:3000:50", "--json", "--out", str(tmp_path)],
        capture_output=True, text=True,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["speed_rpm"] == 300.0
    # against the independent reference (tests/reference/linear_dmf.py) at the file's k
    dmf, pendula = ref.Dmf(J1, J2, 1145.9156), [ref.Pendulum(0.5, 0.1, 0.025)]
    f = data["natural_frequencies_hz"]
    assert f == sorted(f) and f[0] == 0.0 and len(f) == 3
    np.testing.assert_allclose(f[1:], ref.system_hz(dmf, pendula, 300.0)[1:], rtol=1e-10)  # round-off
    camp = data["campbell"]
    assert len(camp["speeds_rpm"]) == 50 and len(camp["frequencies_hz"][0]) == 3
    (veer,) = camp["veering"]
    expected = ref.veering(dmf, pendula)
    # refined by scipy's bounded Brent (stops within ~sqrt(eps) x = 1e-5 rpm) from the
    # coarse sweep's bracket; the reference by golden section on a 1 rpm grid: 1e-4 rpm
    assert veer["lower_mode"] == 1 and veer["speed_rpm"] == pytest.approx(expected.speed_rpm, abs=1e-4)
    assert veer["gap_hz"] == pytest.approx(expected.gap_hz, abs=1e-9)  # stationary at the minimum
    assert veer["frequency_hz"] == pytest.approx(expected.mean_hz, abs=1e-5)
    # the order-2 resonance, linearly interpolated between the 61 rpm samples: the reference's
    # interpolation between the same samples (frequencies agree to 1e-10: 1e-6 rpm), and
    # within that method's error bound of the reference's bisected crossing (361.41 rpm)
    (cross,) = camp["crossings"]["2"]

    def d(s):
        return ref.system_hz(dmf, pendula, s)[1] - 2.0 * s / 60.0

    (sampled,) = ref.interpolated_crossings(d, camp["speeds_rpm"])
    (expected_cross,) = ref.order_crossings(dmf, pendula, 1, 2.0)
    bound = ref.interpolation_error_bound(d, expected_cross, camp["speeds_rpm"][1] - camp["speeds_rpm"][0])
    assert cross["mode"] == 1 and cross["speed_rpm"] == pytest.approx(sampled, abs=1e-6)
    assert abs(cross["speed_rpm"] - expected_cross) <= bound
    bad = subprocess.run([sys.executable, "-m", "cpva_mbs", "linear", str(models_dir / "mall_dmf_cpva" / "seed_dmf_cpva.toml"),
                          "--speeds", "3000:0:5"], capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "--speeds" in bad.stderr
