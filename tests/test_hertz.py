"""Hertz ellipse: worked example of tests/reference/README.md, circular limit, N^(1/3)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ellipe, ellipk

from wheelrail_mj.mechanics.hertz import AXIS_RATIO_MIN, hertz_contact


def test_reference_worked_example():
    # README: wheel r = 0.46 m flat transverse, rail crown 0.30 m, N = 100 kN, E = 210 GPa,
    # ν = 0.3 -> a = 7.162 mm (rolling), b = 5.387 mm, p0 = 1238 MPa, δ = 0.104 mm.
    h = hertz_contact(np.array([1.0e5]), 1 / 0.46, 0.0, 1 / 0.30)
    # 0.1 % is the tolerance; the reference gives 4 significant digits (δ only 3, so
    # it is checked to the half-unit of its last digit, 0.5 %).
    assert h.a[0] == pytest.approx(7.162e-3, rel=1e-3)
    assert h.b[0] == pytest.approx(5.387e-3, rel=1e-3)
    assert h.p0[0] == pytest.approx(1238e6, rel=1e-3)
    assert h.approach[0] == pytest.approx(0.104e-3, rel=5e-3)
    assert h.a_over_b[0] == pytest.approx(7.162 / 5.387, rel=1e-3)
    assert not h.conformal[0]
    # θ: cos θ = |B - A|/(A + B) = 77.85° is an input-only identity; the ellipse must be
    # elongated along the rolling direction because A (rolling) < B (lateral).
    A, B = 0.5 / 0.46, 0.5 / 0.30
    assert np.degrees(np.arccos(abs(B - A) / (A + B))) == pytest.approx(77.85, abs=0.01)
    assert h.a[0] > h.b[0]


def test_circular_limit_closed_form():
    # Equal relative curvatures: sphere-on-plane Hertz, a = (3 N R / (4 E*))^(1/3) with
    # 1/R = 2A, p0 = 3N/(2πa²), δ = a²/R (Johnson 1985, eq. 4.22-4.23).
    N, E, nu, r = 5.0e4, 2.1e11, 0.3, 0.5
    e_star = 1.0 / (2.0 * (1.0 - nu**2) / E)
    h = hertz_contact(np.array([N]), 1 / r, 1 / r, 0.0, E_wheel=E, E_rail=E)
    R = r  # A = B = 1/(2r) -> R = r
    a_ref = (3.0 * N * R / (4.0 * e_star)) ** (1.0 / 3.0)
    # near m = 0 the shape inversion is exact to the table's 1e-6 and the series, so 1e-6
    assert h.a[0] == pytest.approx(a_ref, rel=1e-6)
    assert h.b[0] == pytest.approx(a_ref, rel=1e-6)
    assert h.p0[0] == pytest.approx(3 * N / (2 * np.pi * a_ref**2), rel=1e-5)
    assert h.approach[0] == pytest.approx(a_ref**2 / R, rel=1e-5)


def test_cube_root_scaling_and_lateral_major_axis():
    # a, b ∝ N^(1/3), p0 ∝ N^(1/3), δ ∝ N^(2/3): Hertz similarity (exact, to rounding).
    N = np.array([1.0e4, 8.0e4, 6.4e5])
    h = hertz_contact(N, 1 / 0.46, 0.0, 1 / 0.30)
    np.testing.assert_allclose(h.a[1:] / h.a[:-1], 2.0, rtol=1e-12)
    np.testing.assert_allclose(h.b[1:] / h.b[:-1], 2.0, rtol=1e-12)
    np.testing.assert_allclose(h.approach[1:] / h.approach[:-1], 4.0, rtol=1e-12)
    # Swapping the curvature roles swaps the axes (long axis along the smaller curvature).
    hs = hertz_contact(np.array([1.0e5]), 1 / 0.30, 1 / 0.46, 0.0)
    assert hs.b[0] == pytest.approx(7.162e-3, rel=1e-3)
    assert hs.a[0] == pytest.approx(5.387e-3, rel=1e-3)


def test_shape_equation_satisfied():
    # The solved eccentricity satisfies the Hertz shape equation to 1e-6 (Johnson eq. 4.37).
    kwl = np.array([0.0, 1 / 0.3, 5.0, 20.0, 60.0])
    h = hertz_contact(np.full(5, 1e5), 1 / 0.46, kwl, 1 / 0.3)
    A = 0.5 / 0.46
    B = 0.5 * (kwl + 1 / 0.3)
    k = np.minimum(h.a, h.b) / np.maximum(h.a, h.b)
    m = 1 - k**2
    ratio = (ellipe(m) / (1 - m) - ellipk(m)) / (ellipk(m) - ellipe(m))
    np.testing.assert_allclose(ratio, np.maximum(A, B) / np.minimum(A, B), rtol=1e-6)


def test_conformal_and_zero_load_are_finite():
    # Concave wheel throat (-1/0.0135) on the rail corner (1/0.013): B > 0 but small, a
    # valid slender Hertz ellipse; concave -1/0.3 on the 1/0.3 crown: B = 0, conformal,
    # clamped to the most slender ellipse of the model; zero / negative load -> zero ellipse.
    N = np.array([1e5, 0.0, -5e3, 1e5])
    kwl = np.array([-1 / 0.0135, 0.0, 0.0, -1 / 0.3])
    krl = np.array([1 / 0.013, 1 / 0.3, 1 / 0.3, 1 / 0.3])
    h = hertz_contact(N, 1 / 0.46, kwl, krl)
    for x in (h.a, h.b, h.p0, h.approach, h.a_over_b):
        assert np.isfinite(x).all()
    assert h.conformal.tolist() == [False, False, False, True]
    assert h.a[1] == h.b[1] == h.p0[1] == 0.0 and h.a[2] == 0.0
    assert h.a_over_b[3] == pytest.approx(AXIS_RATIO_MIN, rel=1e-6)
    # flat on flat: both curvatures zero -> still finite, flagged
    hf = hertz_contact(np.array([1e5]), 0.0, 0.0, 0.0)
    assert hf.conformal[0] and np.isfinite(hf.a[0]) and hf.a[0] > 0


def test_bad_input_raises():
    with pytest.raises(ValueError, match="normal_force"):
        hertz_contact(np.array([np.nan]), 1 / 0.46, 0.0, 1 / 0.3)
    with pytest.raises(ValueError, match="curvature_rail_lateral"):
        hertz_contact(np.array([1e5]), 1 / 0.46, 0.0, np.inf)
    with pytest.raises(ValueError, match="nu_wheel"):
        hertz_contact(np.array([1e5]), 1 / 0.46, 0.0, 1 / 0.3, nu_wheel=0.7)
