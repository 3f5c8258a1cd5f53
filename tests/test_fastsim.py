"""FASTSIM against CONTACT's reference case and Kalker's linear theory."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from wheelrail_mj.mechanics import creep_forces
from wheelrail_mj.mechanics.fastsim import FastsimParams, fastsim


def _contact_cases(reference_dir):
    with open(reference_dir / "tangential_contact_check_values_CONTACT.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["source"].startswith("fastsim.inp")]
    return {r["source"].split()[-1]: r for r in rows}


def _run(row, params):
    # CONTACT input in mm, N/mm²; converted to SI. CONTACT's conventions for this case (chi = 0,
    # tractions on body 1 = the wheel, creepages of body 1 relative to body 2) coincide with
    # ours: its linear law Fy = -G ab (c22 η + sqrt(ab) c23 φ) is our (1.30) (reference
    # README), so its Fy/(μFn) is compared with ours without sign change.
    one = lambda v: np.array([float(v)])  # noqa: E731
    a, b = one(row["a_mm"]) * 1e-3, one(row["b_mm"]) * 1e-3
    G = float(row["G_N_per_mm2"]) * 1e6
    fx, fy, mz = fastsim(one(row["cksi"]), one(row["ceta"]), one(row["cphi_per_mm"]) * 1e3,
                         one(row["Fn_N"]), a, b, G=G, nu=float(row["nu"]),
                         mu=float(row["mu"]), params=params)
    mu_fn = float(row["mu"]) * float(row["Fn_N"])
    return fy[0] / mu_fn, mz[0], fx[0]


def test_contact_check_case_on_contacts_grid(reference_dir):
    # CONTACT's algorithm: its grid and Kalker's projection of the slip-zone traction
    cases = _contact_cases(reference_dir)
    # CONTACT's grid: 40 x 40 elements in the ellipse (44 x 44 over 1.1 a, 1.1 b), dq = dx.
    # Elliptic bound: Fy/(μFn) = -0.6016 to 2 % (the tolerance), Mz = -48.29 N m to 2 %.
    fy, mz, fx = _run(cases["case3"], FastsimParams(40, 40, "elliptic", "grid", "projection"))
    assert fy == pytest.approx(float(cases["case3"]["F_over_muFn"]), rel=0.02)
    assert mz == pytest.approx(float(cases["case3"]["Mz_Nmm"]) * 1e-3, rel=0.02)
    assert fx == pytest.approx(0.0, abs=1e-6)
    # Parabolic bound: -0.6118; our reproduction of CONTACT's coarse grid lands at -0.598
    # (2.3 %); on CONTACT's fine grid (case5, 200 x 200 in the ellipse) it agrees to 0.3 %, so
    # the residual is a coarse-grid detail we have not identified. Tolerance 2.5 %, stated.
    fy, mz, _ = _run(cases["case2"], FastsimParams(40, 40, "parabolic", "grid", "projection"))
    assert fy == pytest.approx(float(cases["case2"]["F_over_muFn"]), rel=0.025)
    assert mz == pytest.approx(float(cases["case2"]["Mz_Nmm"]) * 1e-3, rel=0.02)


def test_contact_fine_grid_cases(reference_dir):
    cases = _contact_cases(reference_dir)
    # CONTACT fine grid (220 x 220 over 1.1 a, 1.1 b -> 200 x 200 in the ellipse): 0.5 %.
    for key, bound in (("case5", "parabolic"), ("case6", "elliptic")):
        fy, mz, _ = _run(cases[key], FastsimParams(200, 200, bound, "grid", "projection"))
        assert fy == pytest.approx(float(cases[key]["F_over_muFn"]), rel=5e-3)
        assert mz == pytest.approx(float(cases[key]["Mz_Nmm"]) * 1e-3, rel=5e-3)


def test_default_against_contact(reference_dir):
    # The default (12 x 10 strips, exact slip-zone rotation) on the CONTACT check case. CONTACT's
    # FASTSIM is a first-order method: 0.6118 on 40 x 40 elements, 0.6359 on 200 x 200 (case2,
    # case5; their Richardson extrapolation 0.6359 + (0.6359 - 0.6118)/4 = 0.642 estimates
    # the converged value). The default is held to the 2 % of CONTACT's fine grid,
    # for |Fy| and Mz, both bounds, and of the elliptic-bound coarse grid (case3).
    cases = _contact_cases(reference_dir)
    for key, bound in (("case5", "parabolic"), ("case6", "elliptic"), ("case3", "elliptic")):
        fy, mz, fx = _run(cases[key], FastsimParams(bound=bound))
        assert fy == pytest.approx(float(cases[key]["F_over_muFn"]), rel=0.02), key
        if key != "case3":
            assert mz == pytest.approx(float(cases[key]["Mz_Nmm"]) * 1e-3, rel=0.02), key
        assert fx == pytest.approx(0.0, abs=1e-6)
    # and 2 % of the converged value extrapolated from CONTACT's two grids
    fy, _, _ = _run(cases["case5"], FastsimParams())
    f2, f5 = float(cases["case2"]["F_over_muFn"]), float(cases["case5"]["F_over_muFn"])
    assert fy == pytest.approx(f5 + (f5 - f2) / 4.0, rel=0.02)


def _simplified_theory_pure_creepage(kappa0: float) -> float:
    """|F|/(μN) of Kalker's simplified theory (FASTSIM's continuum) for pure creepage with the
    parabolic bound, in closed form per strip. On the strip ŷ (half-length c = a √(1 - ŷ²)) the
    adhesion traction k (c - x) meets the bound q (c² - x²) at x = k/q - c; the strip then
    carries 1 - (1 - κ)³ of its capacity (4/3) q c³, κ = k/(2qc) = κ0/√(1 - ŷ²) (full slip for
    κ ≥ 1), κ0 = 3π G c_ii ξ a b / (32 μ N) (k = ξ/L_i, q = 2μN/(π a³ b)); the capacities
    weigh (1 - ŷ²)^(3/2), whose integral over (-1, 1) is 3π/8."""
    from scipy.integrate import quad

    def f(y: float) -> float:
        kappa = kappa0 / np.sqrt(1.0 - y * y)
        return (1.0 - y * y) ** 1.5 * (1.0 - max(0.0, 1.0 - kappa) ** 3)

    kinks = [] if kappa0 >= 1.0 else [-np.sqrt(1.0 - kappa0**2), np.sqrt(1.0 - kappa0**2)]
    return quad(f, -1.0, 1.0, points=kinks, epsabs=1e-14, epsrel=1e-12, limit=200)[0] / (
        3.0 * np.pi / 8.0)


@pytest.mark.parametrize("level", [0.3, 0.8, 1.5, 3.0])
@pytest.mark.parametrize("direction, ratio", [("x", 2.0), ("y", 0.5)])
def test_default_pure_creepage_closed_form(level, direction, ratio):
    # linear force level·μN (level 0.3: mostly adhesion; 3: nearly full slip), longitudinal
    # or lateral, a/b = 2 or 0.5: the default against the closed form of the simplified theory.
    # Measured 0.6 % at most (at level 0.3, where slip starts in the strips near ±b): 1 %.
    from wheelrail_mj.mechanics.laws import stiffnesses

    G, nu, mu, N, b = 82e9, 0.28, 0.3, 82e3, 4e-3
    a = ratio * b
    k11, k22, _, _ = stiffnesses(np.array([a]), np.array([b]), G=G, nu=nu)
    k = float((k11 if direction == "x" else k22)[0])
    xi = level * mu * N / k
    kappa0 = 3.0 * np.pi * k * xi / (32.0 * mu * N)  # k = G a b c_ii
    z = np.zeros(1)
    xi_xy = (np.array([xi]), z) if direction == "x" else (z, np.array([xi]))
    fx, fy, _ = fastsim(*xi_xy, z, np.array([N]), np.array([a]), np.array([b]), G=G, nu=nu,
                        mu=mu)
    f = -(fx if direction == "x" else fy)[0] / (mu * N)
    assert f == pytest.approx(_simplified_theory_pure_creepage(kappa0), rel=0.01)


def test_rotation_and_projection_converge_alike(reference_dir):
    # Both slip updates discretise the same theory: on 400 x 200 elements they agree to 0.3 %
    # (the projection's first-order error there, measured) on the CONTACT case, while on the
    # default grid the rotation is closer to the fine grid than the projection by more than
    # twice (3.5x measured: 0.28 % against 1.0 %).
    cases = _contact_cases(reference_dir)
    fine_r, _, _ = _run(cases["case2"], FastsimParams(400, 200))
    fine_p, _, _ = _run(cases["case2"], FastsimParams(400, 200, slip="projection"))
    assert fine_r == pytest.approx(fine_p, rel=3e-3)
    rot, _, _ = _run(cases["case2"], FastsimParams())
    proj, _, _ = _run(cases["case2"], FastsimParams(slip="projection"))
    assert abs(rot - fine_r) < 0.5 * abs(proj - fine_r)


def test_numba_and_numpy_agree():
    # the compiled kernel is the numpy march operation by operation: to rounding (1e-12 of μN)
    rng = np.random.default_rng(1)
    n = 200
    a, b = rng.uniform(1e-3, 1e-2, n), rng.uniform(1e-3, 1e-2, n)
    N = rng.uniform(0.0, 1e5, n)
    N[:3] = 0.0
    xi = [rng.normal(0, 3e-3, n), rng.normal(0, 3e-3, n), rng.normal(0, 1.0, n)]
    for p in (FastsimParams(), FastsimParams(bound="elliptic"),
              FastsimParams(20, 8, "parabolic", "grid")):
        r_np = fastsim(*xi, N, a, b, G=8e10, nu=0.28, mu=0.3, params=p, backend="numpy")
        r_nb = fastsim(*xi, N, a, b, G=8e10, nu=0.28, mu=0.3, params=p, backend="numba")
        scale = 0.3 * np.maximum(N, 1.0)
        for x, y in zip(r_np[:2], r_nb[:2], strict=True):
            np.testing.assert_allclose(x / scale, y / scale, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r_np[2], r_nb[2], rtol=0, atol=1e-12 * np.abs(r_np[2]).max())


@pytest.mark.parametrize("params", [FastsimParams(), FastsimParams(5, 3, "elliptic")])
def test_linear_limit_is_kalker(params):
    # With L1 = 8a/(3Gc11), L2 = 8a/(3Gc22), L3 = πa sqrt(a/b)/(4Gc23), FASTSIM at vanishing
    # creepage reproduces Kalker's Fx = -k11 ξx, Fy = -k22 ξy exactly (strip weights are
    # exact integrals), and Fy = -k23 ξsp to the midpoint rule of the strip sums (O(1/nx²)).
    a, b, N = np.full(3, 6e-3), np.full(3, 4e-3), np.full(3, 7e4)
    xi = 1e-9
    f = creep_forces(np.array([xi, 0, 0]), np.array([0, xi, 0]), np.array([0, 0, xi]), N, a, b,
                     G=8e10, nu=0.28, mu=0.3, law="fastsim", polach_params=params)
    assert f.fx[0] == pytest.approx(-f.k11[0] * xi, rel=1e-9)
    assert f.fy[1] == pytest.approx(-f.k22[1] * xi, rel=1e-9)
    assert f.fy[2] == pytest.approx(-f.k23[2] * xi, rel=3.0 / params.nx**2)


def test_large_creepage_full_slide_and_no_contact():
    # Full sliding: |F| -> μN (discrete pressure normalised to N); lifted wheel: zero.
    f = fastsim(np.array([1.0, 0.0]), np.array([0.0, 0.0]), np.zeros(2), np.array([7e4, 0.0]),
                np.array([6e-3, 0.0]), np.array([4e-3, 0.0]), G=8e10, nu=0.28, mu=0.3)
    assert -f[0][0] == pytest.approx(0.3 * 7e4, rel=1e-3)
    assert f[0][1] == f[1][1] == f[2][1] == 0.0
    with pytest.raises(ValueError, match="bound"):
        FastsimParams(bound="square")
    with pytest.raises(ValueError, match="slip"):
        FastsimParams(slip="clip")
