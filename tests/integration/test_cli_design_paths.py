"""``cpva-mbs design`` on a roller-path (bifilar, Denman path) model: the printed order vs
amplitude and the slot outlines, against an independent tautochrone (Cesàro equation integrated
by quadrature) and the closed-form order of a circular pendulum (complete elliptic integral).
No Exudyn: design needs only the model and the design formulas."""
from __future__ import annotations

import math
import re
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar
from scipy.special import ellipk

from tests.conftest import MODELS

DEFAULT_CLEARANCE = 2e-5  # m: a roller-path group's slot clearance when the file gives none

_RUN = ("import sys\n"
        "from cpva_mbs.cli import main\n"
        "rc = main(sys.argv[1:])\n"
        "print('EXUDYN_LOADED', 'exudyn' in sys.modules, file=sys.stderr)\n"
        "sys.exit(rc)\n")


@pytest.fixture(scope="module")
def design_run(tmp_path_factory):
    model = MODELS / "robust_design" / "rp_tautochrone_order1.toml"
    out = tmp_path_factory.mktemp("design_paths")
    proc = subprocess.run([sys.executable, "-c", _RUN, "design", str(model), "--out", str(out)],
                          capture_output=True, text=True)
    with open(model, "rb") as fh:
        group = tomllib.load(fh)["absorbers"][0]
    return proc, out, group


class _Tautochrone:
    """Mid-point path of the rollers from the model's numbers alone: vertex radius from the
    tuning (R0 = rho0 (1 + n^2 C/M), no mass offset), lambda^2 = nu^2/(1 + nu^2) with
    nu^2 = R0/rho0 - 1, and the path from its tangent angle psi(s) = asin(lambda s/rho0)/lambda
    integrated by quadrature; rotor frame with the radial line +y and e_t = (-1, 0)."""

    def __init__(self, g: dict):
        m_r, r = g["roller_mass"], g["roller_radius"]
        big_m = g["mass"] + 2 * m_r
        big_c = big_m + 2 * (0.5 * m_r * r ** 2) / r ** 2  # solid-disc rollers (the file's default)
        self.rho0 = g["rho0"]
        self.r0 = self.rho0 * (1 + g["tuning_order"] ** 2 * big_c / big_m)
        nu2 = self.r0 / self.rho0 - 1
        self.lam = math.sqrt(nu2 / (1 + nu2))

    def psi(self, s: float) -> float:
        return math.asin(self.lam * s / self.rho0) / self.lam

    def point(self, s: float) -> np.ndarray:
        x = quad(lambda u: math.cos(self.psi(u)), 0.0, s, epsabs=1e-15, epsrel=1e-13)[0]
        y = quad(lambda u: math.sin(self.psi(u)), 0.0, s, epsabs=1e-15, epsrel=1e-13)[0]
        return np.array([-x, self.r0 - y])

    def outward_normal(self, s: float) -> np.ndarray:
        p = self.psi(s)
        return np.array([-math.sin(p), math.cos(p)])


def _printed_orders(stdout: str) -> tuple[float, list[float], list[float]]:
    own = re.search(r"path tautochrone .*linear order ([0-9.]+); order at 25/50/75/100 % of max_travel "
                    r"[0-9.]+ mm: ([0-9. ]+)", stdout)
    circle = re.search(r"same rho0 and tuning: .*circle ([0-9. ]+)", stdout)
    assert own and circle, f"roller-path lines missing from the output:\n{stdout}"
    return (float(own.group(1)), [float(v) for v in own.group(2).split()],
            [float(v) for v in circle.group(1).split()[:4]])


def test_files_written_without_exudyn(design_run):
    proc, out, _ = design_run
    assert proc.returncode == 0, proc.stderr
    assert "EXUDYN_LOADED False" in proc.stderr, f"design imported exudyn: {proc.stderr}"
    stem = "rp_tautochrone_order1_group0"
    for name in ("_path_order.png", "_slots_A.csv", "_slots_B.csv", "_slots.svg", "_slots.dxf",
                 "_slots.png"):
        assert (out / f"{stem}{name}").stat().st_size > 0, f"{stem}{name} missing or empty"


def test_printed_orders_tautochrone_isochronous_circle_softens(design_run):
    proc, _, g = design_run
    linear, own, circle = _printed_orders(proc.stdout)
    assert linear == pytest.approx(g["tuning_order"], abs=1e-5), "linear order = the file's tuning_order"
    # the tautochrone is isochronous: the order at the slot end equals the linear order (printed
    # to 5 decimals; 1e-3 as the brief, far above the rounding 5e-6)
    assert own[-1] == pytest.approx(linear, abs=1e-3), f"tautochrone order at full travel {own[-1]}"
    # circle of the same rho0 and R0: exactly phi'' + n0^2 sin(phi) = 0 (the rollers' offsets
    # cancel in A, C is constant), so n(phi_a) = n0 pi / (2 K(sin^2(phi_a/2))), phi_a = s/rho0;
    # 2e-5 covers the printed rounding (5e-6) with margin
    for frac, printed in zip((0.25, 0.5, 0.75, 1.0), circle):
        phi_a = frac * g["max_travel"] / g["rho0"]
        ref = linear * math.pi / (2 * ellipk(math.sin(phi_a / 2) ** 2))
        assert printed == pytest.approx(ref, abs=2e-5), f"circle order at {frac:.0%} travel"
    assert circle[-1] < linear - 0.01, f"the circle softens: {circle[-1]} vs {linear}"


@pytest.mark.parametrize("tag, sign", [("A", 1.0), ("B", -1.0)])
def test_csv_outer_edge_is_roller_radius_from_the_roller_centre_path(design_run, tag, sign):
    proc, out, g = design_run
    assert proc.returncode == 0, proc.stderr
    path = _Tautochrone(g)
    travel, r, h = g["max_travel"], g["roller_radius"], g["half_spacing"]
    shift = sign * h * np.array([-1.0, 0.0])  # slot A at +h e_t, e_t = (-1, 0)
    grid = np.linspace(-travel, travel, 121)
    pts = np.array([path.point(s) for s in grid]) + shift
    rows = np.loadtxt(out / f"rp_tautochrone_order1_group0_slots_{tag}.csv", delimiter=",", skiprows=1)
    counts = {"outer": 0, "inner": 0}
    for q in rows[::7]:
        k = int(np.argmin(np.hypot(*(pts - q).T)))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
        res = minimize_scalar(lambda s: float(np.sum((path.point(s) + shift - q) ** 2)), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-12})
        if abs(res.x) > travel - 1e-6:
            continue  # an end cap: its nearest path point is the slot end
        side = float(np.dot(q - (path.point(res.x) + shift), path.outward_normal(res.x)))
        dist = math.sqrt(res.fun)
        # quadrature to 1e-13, s to 1e-12 m at a stationary distance, CSV to 17 digits: the
        # distance is exact to ~1e-12 m; 1e-9 m is far below the clearance 2e-5 m that separates
        # the edges
        if side > 0:
            assert dist == pytest.approx(r, abs=1e-9), f"slot {tag} outer edge {dist:.12g} m from the path"
            counts["outer"] += 1
        else:
            c = g.get("slot_clearance", DEFAULT_CLEARANCE)
            assert dist == pytest.approx(r + c, abs=1e-9), f"slot {tag} inner edge {dist:.12g} m from the path"
            counts["inner"] += 1
    assert counts["outer"] >= 30 and counts["inner"] >= 30, f"too few edge points checked: {counts}"


def test_overlap_warning_matches_an_independent_check(design_run):
    proc, _, g = design_run
    path = _Tautochrone(g)
    grid = np.linspace(-g["max_travel"], g["max_travel"], 201)
    mid = np.array([path.point(s) for s in grid])
    shift = g["half_spacing"] * np.array([-1.0, 0.0])
    gap = np.min(np.hypot(*((mid + shift)[:, None, :] - (mid - shift)[None, :, :]).transpose(2, 0, 1)))
    # the cut-outs (width 2r + c) meet when the roller-centre paths come closer than 2r + c;
    # the sampled gap is within 0.3 mm of the true one, and this model is far from the boundary
    width = 2 * g["roller_radius"] + g.get("slot_clearance", DEFAULT_CLEARANCE)
    overlap = gap < width
    assert abs(gap - width) > 1e-3, "model too close to the overlap limit"
    assert ("slots overlap" in proc.stdout) == overlap, f"overlap {overlap} (gap {gap:.4g} m):\n{proc.stdout}"
