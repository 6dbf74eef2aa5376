"""The README's "DMF with CPVA, linear (seed paper)" numbers, each pinned twice: the README's
printed value against an independent reference (``tests/reference/linear_dmf.py``: M and K
written from the Lagrangian, numpy eig, its own Campbell sweep, veering and crossing finders
and forced response), and the package's API against that reference.

Tolerances. README values: half a unit of the last printed digit (the README's precision).
Package against reference, where both solve the same problem exactly: round-off (rtol 1e-10
on frequencies; eigenvalue round-off ~ eps * lambda_max is 1e-13 of these 3 x 3 problems);
where the package locates a minimum or interpolates, the bound of that method (stated at each
check). The model files carry k = 1145.9156 N m/rad (8 digits of 20 N m/deg): the package's
model-based numbers are compared with the reference at the file's own k, read with tomllib.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.workflows.studies.seed_linear import configuration_comparison, seed_dmf, seed_pendulum, tuning_study
from cpva_mbs.analysis.linear.whole_model import model_campbell, model_modes
from tests.reference import linear_dmf as ref

FOLDER = Path(__file__).resolve().parents[2] / "models" / "mall_dmf_cpva"
LITERAL, ORDER2 = FOLDER / "seed_dmf_cpva.toml", FOLDER / "seed_dmf_cpva_order2.toml"
SEED = ref.Dmf(0.2, 0.08, 20.0 * 180.0 / math.pi)  # the README's k = 20 N m/deg, J1, J2
M_P, R_P = 0.5, 0.1  # the seed's pendulum mass (kg) and pivot radius (m)
EXAMPLE_SPEEDS = np.linspace(0.0, 3000.0, 600)  # examples/seed_dmf_linear_studies.py's sweep


def _from_file(path: Path) -> tuple[ref.Dmf, list[ref.Pendulum], float]:
    """The reference's DMF, pendula and speed (rpm), from the model file's own numbers."""
    data = tomllib.loads(path.read_text())
    rotor = data["rotor"]
    dmf = ref.Dmf(rotor["primary_inertia"], rotor["secondary_inertia"], rotor["arc_spring"]["stiffness"])
    pendula = [ref.Pendulum(g["mass"], g["pivot_radius"], g["length"])
               for g in data["absorbers"] for _ in range(g["count"])]
    return dmf, pendula, rotor["speed_rpm"]


def _half_unit(printed: str) -> float:
    """Half a unit of the last printed digit of ``printed`` (e.g. "22.538" -> 5e-4)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** (-decimals)


def _pin(value: float, printed: str) -> None:
    """``value`` rounds to the README's ``printed`` number."""
    assert abs(value - float(printed)) <= _half_unit(printed), f"{value!r} does not round to the README's {printed}"


# --------------------------------------------------------------------------- DMF alone
def test_omega0_of_the_dmf_alone():
    """omega0 = sqrt(k (J1+J2)/(J1 J2)) = 141.61 rad/s = 22.538 Hz: the closed form, the
    reference's eigen-solve of the DMF alone, and the package (seed_dmf and the model file)."""
    _pin(SEED.omega0, "141.61")
    _pin(SEED.omega0 / (2 * math.pi), "22.538")
    assert ref.system_hz(SEED, [], 300.0)[1] == pytest.approx(SEED.omega0 / (2 * math.pi), rel=1e-12)
    assert seed_dmf().omega0 == pytest.approx(SEED.omega0, rel=1e-14)
    for path in (LITERAL, ORDER2):
        dmf, _, _ = _from_file(path)
        assert dmf.k == pytest.approx(SEED.k, rel=1e-7)  # the file's 8 digits of 20 N m/deg
        assert cm.load_model(path).rotor.omega0 == pytest.approx(dmf.omega0, rel=1e-12)


# --------------------------------------------------------------------------- modes at 300 rpm
@pytest.mark.parametrize("path,length,order,printed", [
    (LITERAL, 0.25, "0.632", ("0", "3.472", "22.662")),   # the seed's literal L: order sqrt(R/L)
    (ORDER2, 0.025, "2", ("0", "10.053", "22.730")),      # L = R/4: order 2
])
def test_natural_frequencies_at_300_rpm(path, length, order, printed):
    pendulum = ref.Pendulum(M_P, R_P, length)
    _pin(pendulum.order, order)
    ours = ref.system_hz(SEED, [pendulum], 300.0)
    for f, p in zip(ours, printed):
        _pin(f, p)
    dmf, pendula, speed = _from_file(path)
    assert speed == 300.0 and pendula == [pendulum]
    expected = ref.system_hz(dmf, pendula, speed)
    got = model_modes(cm.load_model(path)).frequencies_hz
    assert got[0] == 0.0
    np.testing.assert_allclose(got[1:], expected[1:], rtol=1e-10)  # same 3 x 3 problem: round-off


# --------------------------------------------------------------------------- Campbell
@pytest.fixture(scope="module")
def literal_campbell():
    return model_campbell(cm.load_model(LITERAL), EXAMPLE_SPEEDS)


@pytest.fixture(scope="module")
def order2_campbell():
    return model_campbell(cm.load_model(ORDER2), EXAMPLE_SPEEDS)


def _check_veering(package_veering, reference):
    """The package refines the gap's minimum by scipy's bounded Brent search, which stops
    within ~sqrt(eps) x (1e-5 rpm at 624 rpm, 2e-5 at 1337), the reference by golden section
    to 1e-7 rpm; the flat (quadratic) gap's round-off adds ~1e-5 rpm: 1e-4 rpm. The gap is
    stationary there (1e-9 Hz); the mean frequency moves at < 0.02 Hz/rpm (1e-5 Hz)."""
    assert package_veering.lower_mode == 1
    assert package_veering.speed_rpm == pytest.approx(reference.speed_rpm, abs=1e-4)
    assert package_veering.gap_hz == pytest.approx(reference.gap_hz, abs=1e-9)
    assert package_veering.frequency_hz == pytest.approx(reference.mean_hz, abs=1e-5)


def test_literal_pendulum_veers_at_1337_rpm(literal_campbell):
    """The seed's literal pendulum (order 0.632): veering at 1337 rpm, gap 12.5 Hz."""
    veer = ref.veering(SEED, [ref.Pendulum(M_P, R_P, 0.25)])
    _pin(veer.speed_rpm, "1337")
    _pin(veer.gap_hz, "12.5")
    dmf, pendula, _ = _from_file(LITERAL)
    (got,) = literal_campbell.veering()
    _check_veering(got, ref.veering(dmf, pendula))


def test_order2_pendulum_crossing_and_veering(order2_campbell):
    """Order 2: the order-2 line meets the lower branch at 361 rpm (12.05 Hz); the branches
    veer at 624.5 rpm, closest gap 5.68 Hz at 22.0 Hz (mean of the two branches)."""
    pendulum = [ref.Pendulum(M_P, R_P, 0.025)]
    veer = ref.veering(SEED, pendulum)
    _pin(veer.speed_rpm, "624.5")
    _pin(veer.gap_hz, "5.68")
    _pin(veer.mean_hz, "22.0")
    (cross,) = ref.order_crossings(SEED, pendulum, 1, 2.0)
    assert ref.order_crossings(SEED, pendulum, 2, 2.0) == []  # the upper branch stays above the line
    _pin(cross, "361")
    _pin(2.0 * cross / 60.0, "12.05")

    dmf, pendula, _ = _from_file(ORDER2)
    (got,) = order2_campbell.veering()
    _check_veering(got, ref.veering(dmf, pendula))
    (ref_cross,) = ref.order_crossings(dmf, pendula, 1, 2.0)
    (got_cross,) = order2_campbell.crossings(2.0)
    assert got_cross.mode == 1
    # The package interpolates linearly between the sweep's speeds: its error is within
    # that method's bound (0.04 rpm on the example's 5 rpm grid, below the README's 0.5).
    # The reference interpolating the same samples agrees to 1e-6 rpm (frequencies to 1e-10).
    def d(s):
        return ref.system_hz(dmf, pendula, s)[1] - 2.0 * s / 60.0

    bound = ref.interpolation_error_bound(d, ref_cross, EXAMPLE_SPEEDS[1] - EXAMPLE_SPEEDS[0])
    assert bound < 0.1
    assert abs(got_cross.speed_rpm - ref_cross) <= bound
    (sampled,) = ref.interpolated_crossings(d, EXAMPLE_SPEEDS)
    assert got_cross.speed_rpm == pytest.approx(sampled, abs=1e-6)
    assert got_cross.frequency_hz == pytest.approx(2.0 * got_cross.speed_rpm / 60.0, rel=1e-14)
    _pin(got_cross.speed_rpm, "361")
    _pin(got_cross.frequency_hz, "12.05")


# --------------------------------------------------------------------------- Fig. 3
def test_fig3_antiresonances_at_the_tuned_order():
    """Fixed 300 rpm: the secondary's anti-resonance at sigma = n Omega / omega0 = 0.399,
    0.422, 0.444, 0.466, 0.488 for pendula tuned to orders 1.8 ... 2.2. Reference: the zeros
    of the secondary's Cramer numerator (the only one in the sweep) and the closed form: the
    numerator is k (m R L Omega^2 - m L^2 w^2), zero at w = sqrt(R/L) Omega = n Omega."""
    printed = ("0.399", "0.422", "0.444", "0.466", "0.488")
    orders = (1.8, 1.9, 2.0, 2.1, 2.2)
    speed = 300.0 * ref.RPM
    sigma = np.linspace(0.05, 1.6, 2400)  # the example's sweep
    study = tuning_study(rotor=seed_dmf(), pendulum=seed_pendulum(2.0), sigma=sigma)
    np.testing.assert_allclose(study.tuned_orders, orders, rtol=1e-12)
    for n, p, got in zip(orders, printed, study.antiresonance_sigma):
        M, K = ref.matrices(SEED, [ref.Pendulum(M_P, R_P, R_P / n**2)], speed)
        (zero,) = ref.antiresonances(M, K, sigma[0] * SEED.omega0, sigma[-1] * SEED.omega0)
        sigma_ref = zero / SEED.omega0
        assert sigma_ref == pytest.approx(n * speed / SEED.omega0, rel=1e-10)  # bisection to 1e-12
        _pin(sigma_ref, p)
        # The package's first minimum is this zero, refined by scipy's bounded Brent search
        # of |X|, which stops within ~sqrt(eps) w (7e-9 in sigma): 2e-8. Its later minimum
        # (sigma ~ 0.71, between the two resonances) is not a zero: the reference has none.
        assert got[0] == pytest.approx(sigma_ref, abs=2e-8)
        _pin(got[0], p)


# --------------------------------------------------------------------------- Fig. 5
NU = 2.0  # the engine order of the Fig. 5 sweep: w = 2 Omega, the speed varies


def _fig5_reference(w: np.ndarray, n_t: float = 2.1) -> dict[str, np.ndarray]:
    """Output amplitudes (rad per 40 N m) of the four set-ups at equal total inertia
    J = J1 + J2, pendula tuned to n_t (J_a their locked inertia), along w = 2 Omega:
    torsional absorber (rotor J - J_a with J_a on a spring tuned to n_t x 300 rpm), the DMF
    alone (secondary), the CPVA on a rigid rotor J - J_a, and the DMF with J2 - J_a plus the
    CPVA (secondary)."""
    J = SEED.J1 + SEED.J2
    p = ref.Pendulum(M_P, R_P, R_P / n_t**2)
    Ja = p.mass * (p.pivot_radius + p.length) ** 2
    ka = Ja * (n_t * 300.0 * ref.RPM) ** 2
    dmf_cpva = ref.Dmf(SEED.J1, SEED.J2 - Ja, SEED.k)
    M_ta, K_ta = np.diag([J - Ja, Ja]), ka * np.array([[1.0, -1.0], [-1.0, 1.0]])
    M_dmf, K_dmf = ref.matrices(SEED, [], 0.0)
    M_c, _ = ref.rigid_matrices(J - Ja, [p], 0.0)
    M_dc, _ = ref.matrices(dmf_cpva, [p], 0.0)
    T = 40.0
    return {
        "torsional absorber": np.abs(ref.response(M_ta, K_ta, w, T)[:, 0]),
        "DMF": np.abs(ref.response(M_dmf, K_dmf, w, T)[:, 1]),
        "CPVA": np.abs(ref.response(M_c, None, w, T, lambda x: ref.rigid_matrices(J - Ja, [p], x / NU)[1])[:, 0]),
        "DMF + CPVA": np.abs(ref.response(M_dc, None, w, T, lambda x: ref.matrices(dmf_cpva, [p], x / NU)[1])[:, 1]),
    }


def test_fig5_resonance_moves_from_22_5_to_18_3_hz():
    """Equal total inertia 0.28 kg m^2: the DMF resonance at 22.5 Hz moves to 18.3 Hz with
    the CPVA. Reference: the root of det(K(w/2) - w^2 M) of the DMF + CPVA, checked against
    the closed form in which the pendula act on the secondary as the inertia
    J_a n^2/(n^2 - nu^2) (docs/theory.md §2 at zero damping); the DMF alone resonates at
    omega0. The package's curves equal the reference's forced response at every frequency."""
    n_t = 2.1  # the example's Fig. 5 pendulum (order 2 overtuned 5 %)
    p = ref.Pendulum(M_P, R_P, R_P / n_t**2)
    Ja = p.mass * (p.pivot_radius + p.length) ** 2
    dmf_cpva = ref.Dmf(SEED.J1, SEED.J2 - Ja, SEED.k)
    M, _ = ref.matrices(dmf_cpva, [p], 0.0)
    (w_res,) = ref.determinant_roots(lambda w: np.linalg.det(ref.matrices(dmf_cpva, [p], w / NU)[1] - w * w * M),
                                     1.0, 10.0 * SEED.omega0)
    J2_eff = SEED.J2 - Ja + Ja * n_t**2 / (n_t**2 - NU**2)
    assert w_res == pytest.approx(ref.Dmf(SEED.J1, J2_eff, SEED.k).omega0, rel=1e-9)  # bisection to 1e-12
    _pin(SEED.omega0 / (2 * math.pi), "22.5")
    _pin(w_res / (2 * math.pi), "18.3")

    cmp_ = configuration_comparison(rotor=seed_dmf(), pendulum=seed_pendulum(n_t))  # as the example
    assert cmp_.total_inertia == pytest.approx(0.28, rel=1e-14)
    assert cmp_.absorber_inertia == pytest.approx(Ja, rel=1e-12)
    reference = _fig5_reference(cmp_.omega, n_t)
    for name, amp in reference.items():
        # same linear solves; near a pole the conditioning costs a few digits (1e-8)
        np.testing.assert_allclose(cmp_.amplitudes[name], amp, rtol=1e-8)
    # the package's sampled peaks sit on the reference's resonances, to its grid step
    step = cmp_.omega[1] - cmp_.omega[0]
    for name, w_peak in (("DMF", SEED.omega0), ("DMF + CPVA", w_res)):
        y = cmp_.amplitudes[name]
        peaks = [i for i in range(1, len(y) - 1) if y[i] > y[i - 1] and y[i] >= y[i + 1]]
        assert len(peaks) == 1 and abs(cmp_.omega[peaks[0]] - w_peak) <= step


def test_fig5_dmf_cpva_curve_is_the_lowest_above_its_crossing_with_the_cpva():
    """"whose curve is the lowest above it": by the reference, the DMF + CPVA output is the
    lowest of the four from f_x = 25.86 Hz on (up to 300 Hz, 13 omega0: beyond, every curve
    falls as w^-2 or w^-4 and the order cannot change); between its own resonance (18.3 Hz)
    and f_x the CPVA on a rigid rotor is lower. f_x is the root of DMF + CPVA minus CPVA,
    refined by bisection; the package's curves obey the same ordering on its grid."""
    names = ("torsional absorber", "DMF", "CPVA", "DMF + CPVA")

    def lead(f_hz: float) -> float:
        a = _fig5_reference(np.array([2 * math.pi * f_hz]))
        return float(np.log(a["DMF + CPVA"][0] / a["CPVA"][0]))

    f_x = ref.bisect_root(lead, 22.6, 40.0, 1e-9)
    assert 18.3 < f_x < 26.0 and f_x == pytest.approx(25.86, abs=0.005)
    f = np.linspace(18.4, 300.0, 6000)
    a = _fig5_reference(2 * math.pi * f)
    lowest = np.array([min(names, key=lambda k: a[k][i]) for i in range(len(f))])
    assert np.all(lowest[f > f_x + 1e-6] == "DMF + CPVA")
    assert np.all(lowest[(f > 18.4) & (f < f_x - 1e-6)] != "DMF + CPVA")
    cmp_ = configuration_comparison(rotor=seed_dmf(), pendulum=seed_pendulum(2.1))
    above = cmp_.frequency_hz > f_x
    best = np.min([cmp_.amplitudes[k][above] for k in names if k != "DMF + CPVA"], axis=0)
    assert np.all(cmp_.amplitudes["DMF + CPVA"][above] < best)
