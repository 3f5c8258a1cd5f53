"""Built-in profiles and their placement: checks against the standards and reference README.

Every expected number comes from the reference README (tests/reference/README.md), the two
definition files (s1002_sections.csv, uic60_60E1_head_arcs.csv) or geometry; tolerances are
justified where they are set.
"""

from __future__ import annotations

import importlib
import math
import time

import numpy as np
import pytest
from scipy.optimize import brentq

from wheelrail_mj.profiles import (
    ProfileError,
    cone,
    cylinder_with_flange,
    load_rail_profile,
    load_wheel_profile,
    parse_inclination,
    place_rail,
    place_wheel,
    s1002,
    uic60,
)

# The package re-exports the functions s1002 and uic60 under their modules' names.
s1002_mod = importlib.import_module("wheelrail_mj.profiles.s1002")
uic60_mod = importlib.import_module("wheelrail_mj.profiles.uic60")
builtin_mod = importlib.import_module("wheelrail_mj.profiles.builtin")

MM = 1e-3
# The spline of a built-in profile reproduces the analytic curve to 1e-7 m (the brief's target):
# quintic interpolation on the 0.04 mm grid, worst at the curvature jumps of the flank.
SPLINE_TOL = 1e-7


def _f(prof, s):
    return float(prof.eval(s)[0])


# ---------------------------------------------------------------------------------------------
# S1002


def test_s1002_spline_reproduces_analytic_definition():
    p = s1002()
    s = np.linspace(p.spline.lo, p.spline.hi, 200_001)
    err = np.abs(p.eval(s)[0] - s1002_mod.s1002_mm(s / MM) * MM)
    assert err.max() < SPLINE_TOL
    assert p.spline.lo < -0.0696 and p.spline.hi == pytest.approx(0.060, abs=1e-12)


def test_s1002_derived_dimensions_of_the_standard():
    p = s1002()
    # README: flange thickness 32.5 mm, i.e. F = 10 mm at s = -37.5 mm. The thickness comes from
    # a root of F - 10 mm on the flank (slope 2.7), so the spline's 1e-7 m error moves it < 1e-7.
    assert p.flange_thickness() == pytest.approx(0.0325, abs=SPLINE_TOL)
    assert _f(p, -0.0375) == pytest.approx(0.010, abs=SPLINE_TOL)
    # Flange height 28 mm at s = -55 mm (arc G: centre F = 16 mm, radius 12 mm).
    assert p.flange_tip_s == -0.055
    assert p.flange_height() == pytest.approx(0.028, abs=SPLINE_TOL)
    assert p.flange_back_s == -0.070
    # qR (EN 15313): lateral distance on the flank between F = h - 2 mm and F = 10 mm; the README
    # gives 10.79 mm (two decimals, so +-0.005 mm).
    s10 = brentq(lambda s: _f(p, s) - 0.010, -0.050, -0.030)
    s26 = brentq(lambda s: _f(p, s) - 0.026, -0.055, -0.040)
    assert (s10 - s26) == pytest.approx(10.79 * MM, abs=0.005 * MM)
    # Flank angle 70 deg (section E) at its middle; slope error of the spline there < 1e-6.
    s_e = 0.5 * (s1002_mod.S_DE + s1002_mod.S_EF) * MM
    assert math.degrees(math.atan(-float(p.eval(s_e)[1]))) == pytest.approx(70.0, abs=1e-4)
    # Outer tread 1:15 (section A), and dF/ds = -0.0336 at the tape circle (README, 4 digits).
    assert float(p.eval(0.050)[1]) == pytest.approx(-1 / 15, abs=1e-7)
    assert float(p.eval(0.0)[1]) == pytest.approx(-0.0336, abs=5e-5)
    assert _f(p, 0.0) == pytest.approx(0.0, abs=SPLINE_TOL)


@pytest.mark.parametrize(
    "b",
    [
        s1002_mod.S_AB,
        s1002_mod.S_BC,
        s1002_mod.S_CD,
        s1002_mod.S_DE,
        s1002_mod.S_EF,
        s1002_mod.S_FG,
        s1002_mod.S_GH,
    ],
)
def test_s1002_sections_are_c1_at_breakpoints(b):
    # One-sided limits of the analytic sections. The published coefficients (10 significant
    # digits) leave value jumps up to 1.2e-4 mm (at s = -35 mm, C/D) and slope jumps up to
    # 4e-5: the tolerances 2e-4 mm and 1e-4 bound that rounding, far below any contact effect.
    eps = 1e-6  # [mm]; one-sided difference error ~ eps * F'' < 1e-5
    f = s1002_mod.s1002_mm
    assert abs(f(b + eps) - f(b - eps)) < 2e-4
    left = (f(b - eps) - f(b - 2 * eps)) / eps
    right = (f(b + 2 * eps) - f(b + eps)) / eps
    assert abs(right - left) < 1e-4


@pytest.mark.parametrize("e", [0.0315, 0.0305, 0.0295, 0.0285])
def test_s1002_flange_thickness_variants(e):
    p = s1002(e)
    nominal = s1002()
    assert p.flange_thickness() == pytest.approx(e, abs=SPLINE_TOL)
    assert p.flange_back_s == -0.070
    # The tread (sections A, B, s >= -26 mm) is the nominal one.
    s = np.linspace(-0.026, 0.0599, 2001)
    assert np.max(np.abs(p.eval(s)[0] - nominal.eval(s)[0])) < 2 * SPLINE_TOL
    # The flank keeps its 70 deg: the flange is translated, not deformed.
    d = nominal.flange_tip_s - p.flange_tip_s
    s_e = 0.5 * (s1002_mod.S_DE + s1002_mod.S_EF) * MM - d
    assert math.degrees(math.atan(-float(p.eval(s_e)[1]))) == pytest.approx(70.0, abs=1e-4)
    # The flange tip stays a tip: zero slope there.
    assert float(p.eval(p.flange_tip_s)[1]) == pytest.approx(0.0, abs=1e-6)


def test_s1002_bad_flange_thickness():
    with pytest.raises(ProfileError, match="flange_thickness"):
        s1002(0.040)


def test_builds_are_fast():
    # Brief: < 50 ms per profile (the lru_cache is bypassed).
    for build in (s1002_mod.s1002.__wrapped__, uic60_mod.uic60.__wrapped__):
        t = time.perf_counter()
        build()
        assert time.perf_counter() - t < 0.05


# ---------------------------------------------------------------------------------------------
# UIC60


def test_uic60_arcs_tangent_and_breakpoints():
    f = uic60_mod.uic60_mm
    # z at the ends of each arc and the tangent angle there, from uic60_60E1_head_arcs.csv. The
    # centres are given to 6 decimals (+-5e-7 mm); at the R13 end (slope 20) that rounding moves
    # z by up to 20 * 5e-7 = 1e-5 mm, hence 2e-5 mm.
    ends = [
        (10.2280, 0.174404, 1.953783),
        (26.02650, 2.302524, 13.389792),
        (36.0, 14.303753, 87.154340),
    ]
    eps = 1e-7
    for y, z_end, ang in ends:
        for sign in (1.0, -1.0):
            assert -f(sign * y) == pytest.approx(z_end, abs=2e-5)
            slope = (f(sign * y - eps) - f(sign * y - 2 * eps)) / eps
            assert math.degrees(math.atan(abs(slope))) == pytest.approx(ang, abs=5e-4)
        if y < 36.0:  # tangency: the slopes of both arcs agree at the breakpoint
            left = (f(y - eps) - f(y - 2 * eps)) / eps
            right = (f(y + 2 * eps) - f(y + eps)) / eps
            assert abs(right - left) < 1e-5


def test_uic60_spline_gauge_point_and_width():
    r = uic60()
    assert r.spline.domain == pytest.approx((-0.036, 0.036), abs=1e-12)  # head width 72 mm
    assert _f(r, 0.0) == 0.0 or abs(_f(r, 0.0)) < 1e-12
    # README: the gauge point 14 mm below the top lies at |y| = 35.981 mm (3 decimals).
    for sign in (-1.0, 1.0):
        y_gp = brentq(lambda y: _f(r, y) + 0.014, sign * 0.030, sign * 0.036)
        assert abs(y_gp) == pytest.approx(0.035981, abs=0.6e-6)
    y = np.linspace(-0.0355, 0.0355, 5001)
    err = np.abs(r.eval(y)[0] - uic60_mod.uic60_mm(y / MM) * MM)
    assert err.max() < SPLINE_TOL


# ---------------------------------------------------------------------------------------------
# Placement


def test_place_wheel_is_the_seed_rho_convention():
    p = s1002()
    r0 = 0.46
    s = np.array([-0.05, -0.02, 0.0, 0.03])
    fl, f1, _ = p.eval(s)
    left = place_wheel(p, r0, "left").eval(s)  # w = +s
    right = place_wheel(p, r0, "right").eval(-s)  # w = -s
    np.testing.assert_allclose(left[0], -(r0 + fl), atol=1e-15)
    np.testing.assert_allclose(left[1], -f1, atol=1e-12)
    np.testing.assert_allclose(right[0], -(r0 + fl), atol=1e-12)
    np.testing.assert_allclose(right[1], f1, atol=1e-9)
    with pytest.raises(ProfileError, match="side"):
        place_wheel(p, r0, "middle")


@pytest.mark.parametrize("incl", ["1:40", "1:20", "0"])
def test_place_rail_gauge_points_top_and_tilt(incl):
    theta = parse_inclination(incl)
    gauge = 1.435
    rails = {
        side: place_rail(uic60(), side, gauge=gauge, inclination=incl) for side in ("left", "right")
    }
    left, right = rails["left"], rails["right"]
    assert left.gauge_point_y == pytest.approx(gauge / 2, abs=1e-15)
    assert right.gauge_point_y == pytest.approx(-gauge / 2, abs=1e-15)
    for pr, inward in ((left, -1.0), (right, 1.0)):
        sp = pr.surface
        u = np.linspace(sp.lo, sp.hi, 40_001)
        z = sp.eval(u)[0]
        # Highest point at z = 0 (sampled: the crown is flat, so sampling misses < 1e-10 m).
        assert z.max() == pytest.approx(0.0, abs=1e-9)
        # Gauge point 14 mm below the top: the spline is steep there (slope 20..57), its
        # 1e-7-level z error is what the tolerance allows.
        assert float(sp.eval(pr.gauge_point_y)[0]) == pytest.approx(-0.014, abs=1e-7)
        # ... and it is the innermost head point at that depth.
        inner = (u - pr.gauge_point_y) * inward > 1e-6
        assert np.all(z[inner] < -0.014)
        # Top normal tilts toward the track centre by the inclination: at the head centreline
        # point (the upright top), tan(alpha) = mu' = tan(theta) * (-inward).
        slope = float(sp.eval(pr.head_centre_y)[1])
        assert slope == pytest.approx(-inward * math.tan(theta), abs=1e-9)
        assert pr.inclination == theta
    # Mirror symmetry of the two rails.
    u = np.linspace(left.surface.lo, left.surface.hi, 1001)
    np.testing.assert_allclose(right.eval(-u)[0], left.eval(u)[0], atol=1e-12)


def test_place_rail_upright_head_centre():
    # Upright: the gauge point is 35.981 mm from the head centre (README).
    pr = place_rail(uic60(), "left", inclination=0.0)
    assert pr.head_centre_y - pr.gauge_point_y == pytest.approx(0.035981, abs=0.6e-6)


def test_place_rail_bad_arguments():
    with pytest.raises(ProfileError, match="side"):
        place_rail(uic60(), "up")
    with pytest.raises(ProfileError, match="gauge"):
        place_rail(uic60(), "left", gauge=1435.0)
    with pytest.raises(ProfileError, match="inclination"):
        place_rail(uic60(), "left", inclination="steep")


def test_parse_inclination():
    assert parse_inclination("1:40") == math.atan(1 / 40)
    assert parse_inclination("1/20") == math.atan(1 / 20)
    assert parse_inclination("0.025") == 0.025
    assert parse_inclination(0.05) == 0.05
    for bad in ("one in forty", "1:0", "-0.1", "1:2"):
        with pytest.raises(ProfileError):
            parse_inclination(bad)


# ---------------------------------------------------------------------------------------------
# Other built-ins and names


def test_cone_and_cylinder():
    c = cone(0.025)
    s = np.linspace(-0.07, 0.07, 101)
    f, f1, f2 = c.eval(s)
    np.testing.assert_allclose(f, -0.025 * s, atol=1e-15)
    np.testing.assert_allclose(f1, -0.025, atol=1e-12)
    assert not c.has_flange
    cyl = cylinder_with_flange()
    s = np.linspace(-0.026, 0.06, 101)
    # Exact zero away from the join; next to it the quintic rings on the curvature jump of the
    # R13 throat (1/13 mm) by ~(h^2 / 13 mm) / 100 ~ 1e-10 m.
    assert np.max(np.abs(cyl.eval(s)[0])) < 1e-10
    # Flange: S1002's, lowered by the height of its R13 throat bottom, 16.446 - 13 = 3.446 mm.
    assert cyl.flange_height() == pytest.approx(0.028 - 0.003446, abs=SPLINE_TOL)
    # C1 at the join with the cylinder (the R13 arc's lowest point has zero slope): one-sided
    # differences of the analytic curve [mm], error ~ eps / 13 mm.
    f = builtin_mod._cylinder_mm
    b, eps = builtin_mod._THROAT_S, 1e-6
    assert abs(f(b + eps) - f(b - eps)) < 1e-9
    assert abs((f(b - eps) - f(b - 2 * eps)) / eps) < 1e-6


def test_builtin_names():
    assert load_wheel_profile("S1002") is s1002()
    assert load_wheel_profile("s1002-t31.5").flange_thickness() == pytest.approx(0.0315, abs=1e-7)
    assert load_wheel_profile("cone-1:40").eval(0.01)[1] == pytest.approx(-0.025)
    assert load_wheel_profile("cylinder").name == "cylinder"
    assert load_rail_profile("60E1") is uic60()
    assert load_rail_profile("uic60") is uic60()
    with pytest.raises(ProfileError, match="neither a built-in name"):
        load_wheel_profile("S1003")
    with pytest.raises(ProfileError, match="neither a built-in name"):
        load_rail_profile("UIC54")
