"""Linear analysis of rotors/DMFs with pendula, each check against a reference written here."""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cpva_mbs.analysis.linear import (
    antiresonances,
    campbell,
    forced_response,
    natural_frequencies,
    order_response,
    two_inertia_response,
)
from cpva_mbs.model.linear import LinearPendulum, LinearRotor, linear_matrices
from cpva_mbs.workflows.studies.seed_linear import configuration_comparison, seed_dmf, seed_pendulum, tuning_study
from tests.reference import linear_dmf as ref

RPM = math.pi / 30.0
K_SEED = 20.0 * 180.0 / math.pi  # 20 N m/deg -> N m/rad
J1, J2 = 0.2, 0.08


def domain6_matrices(J1, J2, k, m, R, L, rg, speed):
    """docs/theory.md §6, written out: one pendulum on the DMF secondary."""
    M = np.array(
        [
            [J1, 0.0, 0.0],
            [0.0, J2 + m * ((R + L) ** 2 + rg**2), m * (L**2 + rg**2 + R * L)],
            [0.0, m * (L**2 + rg**2 + R * L), m * (L**2 + rg**2)],
        ]
    )
    K = np.array([[k, -k, 0.0], [-k, k, 0.0], [0.0, 0.0, m * R * L * speed**2]])
    return M, K


# --------------------------------------------------------------------------- matrices, modes
@pytest.mark.parametrize("j1,j2,k", [(J1, J2, K_SEED), (0.133, 0.1401, 850.0), (1e-3, 2.5, 3.0e4)])
def test_dmf_without_pendula_has_omega0_and_an_exact_rigid_mode(j1, j2, k):
    system = linear_matrices(LinearRotor.dmf(j1, j2, k), [], 300 * RPM)
    modes = natural_frequencies(system)
    omega0 = math.sqrt(k * (j1 + j2) / (j1 * j2))
    assert modes.frequencies_hz[0] == 0.0
    assert modes.omegas[1] == pytest.approx(omega0, rel=1e-12)
    assert system.omega0 == pytest.approx(omega0, rel=1e-12)
    # Rigid mode: both inertias together; DMF mode: opposite, momentum-free (J1 x1 + J2 x2 = 0).
    np.testing.assert_allclose(modes.shapes[:, 0], [1.0, 1.0], rtol=1e-9)
    s = modes.shapes[:, 1]
    assert abs(j1 * s[0] + j2 * s[1]) < 1e-10 * (j1 + j2)


def test_one_pendulum_matrices_are_domain6_and_eigenvalues_match_numpy():
    m, R, L, rg, speed = 0.5, 0.1, 0.025, 0.012, 300 * RPM
    p = LinearPendulum(mass=m, pivot_radius=R, length=L, radius_of_gyration=rg)
    system = linear_matrices(LinearRotor.dmf(J1, J2, K_SEED), [p], speed)
    M, K = domain6_matrices(J1, J2, K_SEED, m, R, L, rg, speed)
    np.testing.assert_allclose(system.M, M, rtol=1e-12, atol=1e-12 * np.abs(M).max())
    np.testing.assert_allclose(system.K, K, rtol=1e-12, atol=1e-12 * np.abs(K).max())
    assert np.all(system.C == 0.0)
    assert system.dof_names == ["DMF primary", "DMF secondary", "pendulum 1 swing"]
    assert len(system.dof_descriptions) == 3 and system.dmf_pair == (0, 1)
    assert system.index("pendulum 1 swing") == 2 and system.index("secondary") == 1
    np.testing.assert_array_equal(system.excitation_vector, [1.0, 0.0, 0.0])

    lam = np.sort(np.linalg.eig(np.linalg.inv(M) @ K)[0].real)
    modes = natural_frequencies(system)
    np.testing.assert_allclose(modes.omegas**2, lam, rtol=1e-10, atol=1e-9 * lam.max())
    assert modes.frequencies_hz[0] == 0.0
    # Shapes: eigenvectors, max |entry| = 1 and largest entry positive.
    for k in range(3):
        v = modes.shapes[:, k]
        np.testing.assert_allclose(K @ v, modes.omegas[k] ** 2 * (M @ v), atol=1e-8 * np.abs(K).max())
        assert np.max(np.abs(v)) == pytest.approx(1.0) and v[np.argmax(np.abs(v))] > 0
    np.testing.assert_allclose(modes.mass_normalised.T @ M @ modes.mass_normalised, np.eye(3), atol=1e-10)


def test_general_mass_matrix_is_the_hessian_of_the_kinetic_energy():
    """Several groups, own inertia, rigid and DMF: M = d^2 T / dq'^2 at phi = 0, with T of
    docs/theory.md §2 plus 1/2 m rho_g^2 (beta' + phi')^2, by exact central differences."""
    groups = [LinearPendulum(0.3, 0.09, 0.03, 0.01, count=2), LinearPendulum(0.2, 0.07, 0.05)]
    pend = [(0.3, 0.09, 0.03, 0.01)] * 2 + [(0.2, 0.07, 0.05, 0.0)]
    speed = 123.0
    for rotor, jc in ((LinearRotor.dmf(J1, J2, K_SEED), None), (LinearRotor.rigid(0.06), 0.06)):
        system = linear_matrices(rotor, groups, speed)
        nr = 2 if rotor.is_dmf else 1

        def kinetic(qd):
            beta_d = qd[nr - 1]
            T = 0.5 * (J2 if rotor.is_dmf else jc) * beta_d**2
            if rotor.is_dmf:
                T += 0.5 * J1 * qd[0] ** 2
            for (m, R, L, g), phi_d in zip(pend, qd[nr:]):
                T += 0.5 * m * (R**2 * beta_d**2 + (L**2 + g**2) * (beta_d + phi_d) ** 2
                                + 2 * R * L * beta_d * (beta_d + phi_d) * math.cos(0.0))
            return T

        n = system.n_dof
        H = np.zeros((n, n))
        h = 1.0
        for a in range(n):
            for b in range(n):
                ea, eb = np.eye(n)[a] * h, np.eye(n)[b] * h
                H[a, b] = (kinetic(ea + eb) - kinetic(ea - eb) - kinetic(eb - ea) + kinetic(-ea - eb)) / (4 * h * h)
        np.testing.assert_allclose(system.M, H, rtol=1e-12, atol=1e-14)
        # Pendulum stiffness: d/dphi of m R L Omega^2 sin(phi) at 0 (exact pendulum equation).
        eps = 1e-6
        for (m, R, L, g), i in zip(pend, system.pendulum_indices):
            kd = m * R * L * speed**2 * (math.sin(eps) - math.sin(-eps)) / (2 * eps)
            assert system.K[i, i] == pytest.approx(kd, rel=1e-9)
            # coupled to the carrier only
            others = [j for j in system.pendulum_indices if j != i]
            assert np.all(system.M[i, others] == 0.0) and np.all(system.K[i, :i] == 0.0)
        assert system.M.shape == (nr + 3, nr + 3)


def test_damping_matrix_layout():
    rotor = LinearRotor.dmf(J1, J2, K_SEED, damping=3.0, primary_damping=0.7, secondary_damping=0.4)
    system = linear_matrices(rotor, [LinearPendulum(0.5, 0.1, 0.025, damping=0.01, count=2)], 100.0)
    C = np.zeros((4, 4))
    C[:2, :2] = 3.0 * np.array([[1, -1], [-1, 1]]) + np.diag([0.7, 0.4])
    C[2, 2] = C[3, 3] = 0.01
    np.testing.assert_array_equal(system.C, C)
    rigid = linear_matrices(LinearRotor.rigid(0.06, damping_to_ground=0.2), [seed_pendulum(2.0)], 100.0)
    np.testing.assert_array_equal(rigid.C, np.diag([0.2, 0.0]))
    assert rigid.dof_names == ["rotor", "pendulum 1 swing"]
    assert rigid.dmf_pair is None and "rigid rotor" in rigid.dof_descriptions[0]
    four = linear_matrices(rotor, [seed_pendulum(2.0), LinearPendulum(0.5, 0.1, 0.025, count=3)], 100.0)
    assert four.dof_names[2:] == [f"pendulum {k} swing" for k in range(1, 5)]  # numbered over all groups
    assert "1 of 1 in group 0" in four.dof_descriptions[2] and "3 of 3 in group 1" in four.dof_descriptions[5]


def test_damped_eigenvalues_of_the_dmf_are_the_roots_of_its_characteristic_polynomial():
    c = 4.0
    system = linear_matrices(LinearRotor.dmf(J1, J2, K_SEED, damping=c), [], 0.0)
    modes = natural_frequencies(system)
    # det(s^2 M + s C + K) = s^2 (J1 J2 s^2 + c (J1 + J2) s + k (J1 + J2))
    roots = np.roots([J1 * J2, c * (J1 + J2), K_SEED * (J1 + J2)])
    ref = roots[roots.imag > 0][0]
    s = modes.damped_eigenvalues
    osc = s[np.abs(s) > 1e-6]
    assert len(osc) == 1 and osc[0] == pytest.approx(ref, rel=1e-10)
    assert np.all(np.abs(s[np.abs(s) <= 1e-6]) == 0.0)
    zeta = c * (J1 + J2) / (2 * math.sqrt(K_SEED * (J1 + J2) * J1 * J2))
    assert modes.damping_ratios[np.abs(s) > 1e-6][0] == pytest.approx(zeta, rel=1e-10)
    assert natural_frequencies(linear_matrices(seed_dmf(), [], 0.0)).damped_eigenvalues is None


def test_identical_pendula_give_count_minus_one_modes_at_exactly_n_omega():
    """Antisymmetric combinations leave the carrier at rest: phi'' d + m R L Omega^2 phi = 0,
    so count - 1 modes sit at n Omega, n^2 = R L / (L^2 + rho_g^2); the symmetric modes are
    those of ONE pendulum with count times the mass."""
    count, speed = 3, 2000 * RPM
    p = LinearPendulum(0.4, 0.1, 0.026, radius_of_gyration=0.008, count=count)
    n = math.sqrt(0.1 * 0.026 / (0.026**2 + 0.008**2))
    assert p.tuned_order == pytest.approx(n, rel=1e-14)
    modes = natural_frequencies(linear_matrices(seed_dmf(), [p], speed))
    w = modes.omegas
    at_n = np.flatnonzero(np.abs(w - n * speed) <= 1e-9 * n * speed)
    assert len(at_n) == count - 1
    # These modes do not move the flywheels, and the pendula sum to zero.
    for k in at_n:
        v = modes.shapes[:, k]
        assert abs(v[0]) < 1e-9 and abs(v[1]) < 1e-9 and abs(v[2:].sum()) < 1e-9
    lumped = LinearPendulum(count * 0.4, 0.1, 0.026, radius_of_gyration=0.008)
    w_lumped = natural_frequencies(linear_matrices(seed_dmf(), [lumped], speed)).omegas
    rest = np.delete(w, at_n)
    np.testing.assert_allclose(rest, w_lumped, rtol=1e-10, atol=1e-9)


# --------------------------------------------------------------------------- forced response
def _domain2_acceleration(J, Ja, n, nu, zeta, T):
    """docs/theory.md §2: |psi''| = T / |J + J_a (n^2 + 2 i zeta n nu) / (n^2 - nu^2 + 2 i zeta n nu)|."""
    d = 2j * zeta * n * nu
    return T / np.abs(J + Ja * (n**2 + d) / (n**2 - nu**2 + d))


def test_rigid_rotor_antiresonance_at_the_tuned_order_and_domain2_response():
    J, m, R, L, N, T = 0.06, 0.2085, 65.57e-3, 16.39e-3, 2, 1.695
    speed = 875 * RPM
    n = math.sqrt(R / L)
    rotor = LinearRotor.rigid(J)
    p = LinearPendulum(m, R, L, count=N)
    nu = np.linspace(0.4, 1.8 * n, 1501)
    resp = order_response(rotor, [p], speed, nu, torque=T)
    anti = antiresonances(resp, "rotor") / speed
    assert len(anti) == 1 and anti[0] == pytest.approx(n, rel=1e-7)
    Ja = N * m * (R + L) ** 2
    np.testing.assert_allclose(resp.carrier_acceleration, _domain2_acceleration(J, Ja, n, nu, 0.0, T), rtol=1e-10)

    zeta = 0.05
    c = 2 * zeta * n * m * L**2 * speed  # bearing damping of each pendulum for ratio zeta
    damped = order_response(rotor, [LinearPendulum(m, R, L, damping=c, count=N)], speed, nu, torque=T)
    np.testing.assert_allclose(damped.carrier_acceleration, _domain2_acceleration(J, Ja, n, nu, zeta, T), rtol=1e-10)
    assert damped.primary is not None and np.array_equal(damped.primary, damped.secondary)


def _damped_seed_system():
    rotor = LinearRotor.dmf(J1, J2, K_SEED, damping=3.0, primary_damping=1.0, secondary_damping=0.5)
    p = LinearPendulum(0.5, 0.1, 0.025, radius_of_gyration=0.01, damping=4.5e-3)
    speed = 300 * RPM
    M, K = domain6_matrices(J1, J2, K_SEED, 0.5, 0.1, 0.025, 0.01, speed)
    C = np.array([[3.0 + 1.0, -3.0, 0.0], [-3.0, 3.0 + 0.5, 0.0], [0.0, 0.0, 4.5e-3]])
    return linear_matrices(rotor, [p], speed), M, C, K


def test_forced_response_equals_a_direct_complex_solve():
    system, M, C, K = _damped_seed_system()
    w = np.array([5.0, 40.0, 62.83, 70.0, 141.0, 400.0])
    resp = forced_response(system, w, torque=40.0)
    for wi, X in zip(w, resp.X):
        ref = np.linalg.solve(K - wi**2 * M + 1j * wi * C, np.array([40.0, 0.0, 0.0]))
        np.testing.assert_allclose(X, ref, rtol=1e-12)
    np.testing.assert_allclose(resp.secondary, np.abs(resp.X[:, 1]))
    np.testing.assert_allclose(resp.pendula[:, 0], np.abs(resp.X[:, 2]))
    np.testing.assert_allclose(resp.sigma, w / math.sqrt(K_SEED * (J1 + J2) / (J1 * J2)))


def test_forced_response_matches_time_integration():
    system, M, C, K = _damped_seed_system()
    w, T = 50.0, 40.0
    Minv = np.linalg.inv(M)
    F = np.array([T, 0.0, 0.0])

    def rhs(t, y):
        q, qd = y[:3], y[3:]
        return np.concatenate([qd, Minv @ (F * math.sin(w * t) - C @ qd - K @ q)])

    period = 2 * math.pi / w
    t_end = 32 * period
    t = np.linspace(t_end - 8 * period, t_end, 801)
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(6), method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t)
    assert sol.success
    basis = np.column_stack([np.ones_like(t), np.sin(w * t), np.cos(w * t)])
    coef = np.linalg.lstsq(basis, sol.y[:3].T, rcond=None)[0]
    amp_time = np.hypot(coef[1], coef[2])
    amp = np.abs(forced_response(system, [w], torque=T).X[0])
    np.testing.assert_allclose(amp, amp_time, rtol=1e-3)


def test_two_inertia_closed_form_matches_the_general_code():
    w = np.linspace(3.0, 500.0, 97)
    for c in (0.0, 2.5):
        ref = forced_response(linear_matrices(LinearRotor.dmf(J1, J2, K_SEED, damping=c), [], 0.0), w, torque=40.0)
        cf = two_inertia_response(J1, J2, K_SEED, 40.0, w, damping=c)
        np.testing.assert_allclose(cf.primary, ref.X[:, 0], rtol=1e-12)
        np.testing.assert_allclose(cf.secondary, ref.X[:, 1], rtol=1e-12)
        np.testing.assert_allclose(cf.ratio, ref.X[:, 1] / ref.X[:, 0], rtol=1e-12)
    cf = two_inertia_response(J1, J2, K_SEED, 40.0, w)
    np.testing.assert_allclose(cf.ratio, K_SEED / (K_SEED - J2 * w**2), rtol=1e-12)
    np.testing.assert_allclose(cf.natural_frequencies, [0.0, math.sqrt(K_SEED * (J1 + J2) / (J1 * J2))], rtol=1e-12)
    # With a secondary-to-ground stiffness (start-up paper's K_s): direct 2x2 solve.
    ks, c = 5.0e3, 1.5
    cf = two_inertia_response(J1, J2, K_SEED, 40.0, w, damping=c, secondary_stiffness=ks)
    for wi, x1, x2 in zip(w, cf.primary, cf.secondary):
        z = K_SEED + 1j * wi * c
        A = np.array([[z - J1 * wi**2, -z], [-z, z + ks - J2 * wi**2]])
        np.testing.assert_allclose([x1, x2], np.linalg.solve(A, [40.0, 0.0]), rtol=1e-12)
    lam = np.sort(np.linalg.eigvals(np.linalg.inv(np.diag([J1, J2])) @ np.array([[K_SEED, -K_SEED], [-K_SEED, K_SEED + ks]])).real)
    np.testing.assert_allclose(cf.natural_frequencies, np.sqrt(lam), rtol=1e-12)


# --------------------------------------------------------------------------- Campbell
def test_campbell_veering_and_crossing_against_the_reference():
    """Veering and order-2 crossing of the seed DMF with an order-2 pendulum against the
    independent reference (tests/reference/linear_dmf.py: its own eigen-solves, golden-section
    minimum of the gap on a 1 rpm grid, bisected crossing)."""
    p = seed_pendulum(2.0)  # R = 0.1 m, L = 0.025 m: n = 2
    rotor = seed_dmf()
    speeds = np.linspace(0.0, 3000.0, 301)
    c = campbell(rotor, [p], speeds, orders=(2.0,))
    assert c.frequencies_hz.shape == (301, 3) and np.all(c.frequencies_hz[:, 0] == 0.0)
    dmf = ref.Dmf(J1, J2, K_SEED)
    pendula = [ref.Pendulum(0.5, 0.1, 0.025)]
    np.testing.assert_allclose(c.frequencies_hz[1:, 1:], ref.campbell(dmf, pendula, speeds[1:])[:, 1:], rtol=1e-10)
    (v,) = c.veering()
    expected = ref.veering(dmf, pendula)
    # scipy's bounded Brent stops within ~sqrt(eps) x = 1e-5 rpm, the reference's golden
    # section within 1e-7 rpm; the flat gap's round-off adds ~1e-5 rpm: 1e-4 rpm
    assert v.lower_mode == 1 and v.speed_rpm == pytest.approx(expected.speed_rpm, abs=1e-4)
    assert v.gap_hz == pytest.approx(expected.gap_hz, abs=1e-9)  # stationary at the minimum
    assert v.frequency_hz == pytest.approx(expected.mean_hz, abs=1e-5)  # < 0.02 Hz/rpm x 1e-4 rpm
    gap = c.frequencies_hz[:, 2] - c.frequencies_hz[:, 1]
    assert v.gap_hz <= gap.min() + 1e-12 and v.gap_hz < 0.5 * min(gap[0], gap[-1])
    # The order-2 line crosses the coupled lower branch once, below the veering; the package
    # interpolates linearly between the 10 rpm samples: within that method's error bound.
    # The reference interpolating the same samples agrees to 1e-6 rpm (frequencies to 1e-10).
    def d(s):
        return ref.system_hz(dmf, pendula, s)[1] - 2.0 * s / 60.0

    (expected_cross,) = ref.order_crossings(dmf, pendula, 1, 2.0)
    (sampled,) = ref.interpolated_crossings(d, speeds)
    bound = ref.interpolation_error_bound(d, expected_cross, speeds[1] - speeds[0])
    cr = c.crossings(2.0)
    assert len(cr) == 1 and cr[0].mode == 1 and 0.0 < cr[0].speed_rpm < v.speed_rpm
    assert cr[0].speed_rpm == pytest.approx(sampled, abs=1e-6)
    assert abs(cr[0].speed_rpm - expected_cross) <= bound < 0.5
    assert cr[0].frequency_hz == pytest.approx(2.0 * cr[0].speed_rpm / 60.0, rel=1e-14)
    f_at = c._freqs_at(expected_cross)[1]
    assert f_at == pytest.approx(2.0 * expected_cross / 60.0, rel=1e-10)


def test_campbell_with_identical_pendula_skips_true_crossings():
    p2 = LinearPendulum(0.25, 0.1, 0.025, count=2)
    lumped = LinearPendulum(0.5, 0.1, 0.025)
    speeds = np.linspace(0.0, 3000.0, 301)
    c2 = campbell(seed_dmf(), [p2], speeds, orders=(2.0,))
    c1 = campbell(seed_dmf(), [lumped], speeds, orders=(2.0,))
    # At every speed exactly count - 1 = 1 frequency sits on n Omega = 2 Omega.
    n_on = np.sum(np.isclose(c2.frequencies_hz[1:], (2 * speeds[1:] / 60)[:, None], rtol=1e-9), axis=1)
    assert np.all(n_on == 1)
    assert c2.frequencies_hz.shape == (301, 4) and c2.pendulum_hz.shape == (301, 1)
    np.testing.assert_allclose(c2.pendulum_hz[:, 0], 2 * speeds / 60, rtol=1e-12)
    np.testing.assert_allclose(c2.coupled_hz, c1.coupled_hz, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(np.sort(np.hstack([c2.coupled_hz, c2.pendulum_hz]), axis=1), c2.frequencies_hz,
                               rtol=1e-9, atol=1e-9)
    v2, v1 = c2.veering(), c1.veering()
    assert len(v2) == len(v1) == 1
    assert v2[0].speed_rpm == pytest.approx(v1[0].speed_rpm, rel=1e-6)
    assert v2[0].gap_hz == pytest.approx(v1[0].gap_hz, rel=1e-6)


# --------------------------------------------------------------------------- studies, plots
def test_tuning_study_antiresonance_at_tuned_order_times_speed():
    st = tuning_study(tuned_orders=(1.9, 2.0, 2.2))
    omega0 = math.sqrt(K_SEED * (J1 + J2) / (J1 * J2))
    for n, L, anti in zip(st.tuned_orders, st.lengths, st.antiresonance_sigma):
        assert L == pytest.approx(0.1 / n**2, rel=1e-12)
        assert np.min(np.abs(anti - n * 300 * RPM / omega0)) < 1e-7
    # Exactly tuned + engine-order sweep: the secondary does not move at any speed.
    sp = tuning_study(tuned_orders=(2.0,), sweep="speed", sigma=np.linspace(0.05, 2.0, 50))
    assert np.max(sp.secondary[0]) < 1e-12 * np.max(sp.without_cpva)
    assert len(sp.antiresonance_sigma[0]) == 0


def test_configuration_comparison_has_equal_locked_inertia_and_tuned_absorber():
    cmp_ = configuration_comparison()
    assert set(cmp_.amplitudes) == {"torsional absorber", "DMF", "CPVA", "DMF + CPVA"}
    for rotor, pend, _ in cmp_.systems.values():
        system = linear_matrices(rotor, pend, 300 * RPM)
        u = np.zeros(system.n_dof)
        u[: 2 if rotor.is_dmf else 1] = 1.0  # rigid-body rotation, pendula locked
        assert u @ system.M @ u == pytest.approx(J1 + J2, rel=1e-12)
    rotor, _, _ = cmp_.systems["torsional absorber"]
    wa = cmp_.absorber_tuning
    n_t = cmp_.systems["CPVA"][1][0].tuned_order
    assert n_t == pytest.approx(2.1) and wa == pytest.approx(n_t * 300 * RPM)
    x = forced_response(linear_matrices(rotor, [], 0.0), [wa]).X[0]
    assert abs(x[0]) < 1e-12 * abs(x[1])  # rotor at rest at the tuning frequency
    # At a fixed speed a point-mass CPVA is exactly that torsional absorber; by order it is not.
    fixed = configuration_comparison(np.linspace(5.0, 300.0, 59), sweep="frequency")
    np.testing.assert_allclose(fixed.amplitudes["CPVA"], fixed.amplitudes["torsional absorber"], rtol=1e-9)
    by_order = configuration_comparison(np.linspace(5.0, 300.0, 59))
    assert not np.allclose(by_order.amplitudes["CPVA"], by_order.amplitudes["torsional absorber"], rtol=1e-3)


def test_plots_run_headless_and_save(tmp_path):
    import matplotlib.pyplot as plt

    p = seed_pendulum(2.0)
    system = linear_matrices(seed_dmf(), [p], 300 * RPM)
    objs = {
        "campbell": campbell(seed_dmf(), [p], np.linspace(0, 3000, 61), orders=(2.0, 4.0)),
        "response": forced_response(system, np.linspace(5, 300, 200)),
        "orders": order_response(seed_dmf(), [p], 300 * RPM, np.linspace(0.5, 5, 100)),
        "modes": natural_frequencies(system),
        "two_inertia": two_inertia_response(J1, J2, K_SEED, 40.0, np.linspace(5, 300, 100)),
        "fig3": tuning_study(sigma=np.linspace(0.05, 2.0, 100)),
        "fig5": configuration_comparison(np.linspace(5, 300, 100)),
        "fig5_frequency": configuration_comparison(np.linspace(5, 300, 100), sweep="frequency"),
    }
    for name, obj in objs.items():
        ax = obj.plot()
        path = tmp_path / f"{name}.png"
        ax.figure.savefig(path, dpi=60)
        plt.close(ax.figure)
        assert path.stat().st_size > 1000


def test_parameter_validation():
    with pytest.raises(ValueError):
        LinearPendulum(mass=-1.0, pivot_radius=0.1, length=0.02)
    with pytest.raises(ValueError):
        LinearPendulum(mass=1.0, pivot_radius=0.1, length=0.02, count=0)
    with pytest.raises(ValueError):
        LinearRotor()
    with pytest.raises(ValueError):
        LinearRotor(inertia=0.1, primary_inertia=0.1, secondary_inertia=0.1, stiffness=1.0)
    assert LinearRotor.rigid(0.06).omega0 != LinearRotor.rigid(0.06).omega0  # NaN
    assert seed_pendulum().tuned_order == pytest.approx(math.sqrt(0.4))
