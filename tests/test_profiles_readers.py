"""Profile file readers: the Manchester benchmark files, synthetic files, bad input, smoothing.

The strongest checks are the benchmark files against the analytic built-ins: the reference README
says the analytic S1002 matches MBench_S1002_v3.prw to 1.6e-6 mm and the 60E1 arcs match the
(1:40 inclined) benchmark rail to 0.013 mm median.
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import numpy as np
import pytest

from wheelrail_mj.profiles import (
    ProfileError,
    load_rail_profile,
    load_wheel_profile,
    place_rail,
    s1002,
    uic60,
)

s1002_mod = importlib.import_module("wheelrail_mj.profiles.s1002")
uic60_mod = importlib.import_module("wheelrail_mj.profiles.uic60")
readers = importlib.import_module("wheelrail_mj.profiles.readers")

MM = 1e-3


def _simpack_points(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.strip() == "point.begin")
    j = next(k for k, ln in enumerate(lines) if ln.strip() == "point.end")
    pts = [ln.split() for ln in lines[i + 1 : j] if ln.strip() and not ln.strip().startswith("!")]
    return np.array(pts, dtype=float)


def _s1002_points_mm(lo=-70.0, hi=60.0, n=651) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(lo, hi, n)
    return s, s1002_mod.s1002_mm(s)


def _write_csv(path: Path, x, z, header="s_mm,F_mm") -> Path:
    body = "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(x, z, strict=True))
    path.write_text((header + "\n" if header else "") + body + "\n")
    return path


# ---------------------------------------------------------------------------------------------
# Manchester benchmark files


def test_mbench_s1002_points_match_the_analytic_definition(profiles_dir):
    # File convention: y = -s, z = F in mm (mirror.y = 1 turns it into s). README: 1.6e-6 mm.
    pts = _simpack_points(profiles_dir / "MBench_S1002_v3.prw")
    s, f = -pts[:, 0], pts[:, 1]
    assert np.max(np.abs(s1002_mod.s1002_mm(s) - f)) < 2e-6


def test_mbench_s1002_file_reads_as_analytic_s1002(profiles_dir):
    w = load_wheel_profile("MBench_S1002_v3.prw", base_dir=profiles_dir)
    ref = s1002()
    s = np.linspace(-0.0625, 0.060, 20001)
    # Through the points (0.33..0.39 mm apart): a cubic through exact points of S1002 misses the
    # curve by ~ spacing^4 F''''/384, which is < 1e-6 m everywhere but on the back arc.
    assert np.max(np.abs(w.eval(s)[0] - ref.eval(s)[0])) < 1e-6
    # Back arc H (s < -62.76 mm) turns vertical at -70 mm: there the same cubic misses F by up
    # to 1.1e-5 m (measured along F; across the steep surface it is 5x smaller).
    s_back = np.linspace(w.spline.lo, -0.0625, 2001)
    assert np.max(np.abs(w.eval(s_back)[0] - s1002_mod.s1002_mm(s_back / MM) * MM)) < 2e-5
    # The file leaves out its s = -70 mm point; the back face is recovered from the back arc.
    assert w.flange_back_s == pytest.approx(-0.070, abs=1e-6)
    # The tip is a flat maximum (R12): an F error of 1e-7 moves it by sqrt(2 R dF) = 5e-5 m.
    assert w.flange_tip_s == pytest.approx(-0.055, abs=5e-5)
    assert w.flange_height() == pytest.approx(0.028, abs=1e-6)
    # Thickness: the flank is steep (slope 2.7), so F's 1e-6 error moves it < 1e-6 m.
    assert w.flange_thickness() == pytest.approx(0.0325, abs=1e-6)


@pytest.mark.parametrize("name", ["MBench_UIC60_v3.prr", "MBench_UIC60_v3.ban"])
def test_mbench_uic60_rail_is_uninclined_and_matches_60e1(profiles_dir, name):
    r = load_rail_profile(profiles_dir / name)
    # The file is drawn inclined 1:40 (README; the .prr says "already canted", the .ban says
    # nothing): the shape gives it and the reader rotates it upright.
    assert r.inclination_removed == pytest.approx(math.atan(1 / 40), abs=1e-12)
    ref = uic60()
    # Crown R300 (|y| < 10 mm): the benchmark and the 60E1 arcs agree to 1.2e-8 m there (at
    # |y| = 10 mm, symmetric: 7e-5 of the crown drop y^2 / 2R), so this checks the
    # un-inclination and the centring to that level: a tilt error of 1e-6 rad alone would give
    # 1e-8 m at the crown's ends.
    y = np.linspace(-0.010, 0.010, 2001)
    assert np.max(np.abs(r.eval(y)[0] - ref.eval(y)[0])) < 3e-8
    # Placed 1:40 both ways, the surfaces agree to the README's 0.013 mm median. Our median is
    # over a uniform u2 grid, normal to the surface (0.016 mm): the benchmark's R80/R13 region
    # lies up to 0.041 mm (symmetric on both sides) from the 60E1 arcs, so 0.02 mm.
    a = place_rail(r, "left", inclination="1:40")
    b = place_rail(ref, "left", inclination="1:40")
    u = np.linspace(max(a.surface.lo, b.surface.lo), min(a.surface.hi, b.surface.hi), 4001)
    za, za1, _ = a.eval(u)
    dn = np.abs(za - b.eval(u)[0]) / np.sqrt(1.0 + za1**2)
    assert np.median(dn) < 0.02 * MM
    assert dn.max() < 0.05 * MM


def test_mbench_prr_and_ban_agree(profiles_dir):
    a = load_rail_profile(profiles_dir / "MBench_UIC60_v3.prr")
    b = load_rail_profile(profiles_dir / "MBench_UIC60_v3.ban")
    y = np.linspace(-0.036, 0.036, 1001)
    np.testing.assert_allclose(a.eval(y)[0], b.eval(y)[0], atol=1e-12)


# ---------------------------------------------------------------------------------------------
# Synthetic files in every format


def test_csv_mm_with_header_and_m_without(tmp_path):
    s, f = _s1002_points_mm(n=1301)
    a = load_wheel_profile(_write_csv(tmp_path / "a.csv", s, f))
    b = load_wheel_profile(_write_csv(tmp_path / "b.csv", s * MM, f * MM, header=""))
    ref = s1002()
    x = np.linspace(-0.062, 0.0599, 5001)
    # Points 0.1 mm apart: a cubic through them misses S1002 by up to ~ dk h^2 / 16 = 1.2e-6 m
    # at the flank's curvature jumps (dk = 1/13 mm across a 70 deg slope: 1900 1/m); measured
    # 4.5e-7 m.
    for p in (a, b):
        assert np.max(np.abs(p.eval(x)[0] - ref.eval(x)[0])) < 1e-6
        assert p.flange_thickness() == pytest.approx(0.0325, abs=1e-6)


def test_miniprof_wheel_with_vertical_and_overhanging_back_face(tmp_path):
    # MiniProf wheel file: X toward the field side, Y down, mm. The back face is drawn as a
    # vertical line at s = -70 mm and an overhang: not a function of s, it must be dropped.
    s, f = _s1002_points_mm(lo=-70.0, hi=60.0, n=1301)
    back = [(-70.0, 9.0), (-70.0, 7.0), (-70.2, 5.0), (-70.5, 3.0)]
    pts = back[::-1] + list(zip(s, f, strict=True))
    lines = ["Filename=test.whl", f"XYPoints={len(pts)}", "ColumnDef=X,Y"]
    lines += [f"{'' if k % 3 else chr(34)}{x:.7E}\t{-z:.7E}" for k, (x, z) in enumerate(pts)]
    path = tmp_path / "w.whl"
    path.write_text("\n".join(lines) + "\n")
    w = load_wheel_profile(path)
    assert w.spline.lo == pytest.approx(-0.070, abs=1e-9)
    # The back face is the most flange-side point: the overhang's -70.5 mm.
    assert w.flange_back_s == pytest.approx(-0.0705, abs=1e-9)
    x = np.linspace(-0.062, 0.0599, 3001)
    # 0.1 mm points, as in the CSV test: 1e-6 m.
    assert np.max(np.abs(w.eval(x)[0] - s1002().eval(x)[0])) < 1e-6


def test_simpack_rail_upright_and_rail_csv(tmp_path, profiles_dir):
    # An upright UIC60 written as SIMPACK .prr (y field side, z down, mm) and as CSV in m.
    y = np.linspace(-36.0, 36.0, 721)
    z = uic60_mod.uic60_mm(y)
    src = (profiles_dir / "MBench_UIC60_v3.prr").read_text().splitlines()
    i = next(k for k, ln in enumerate(src) if ln.strip() == "point.begin")
    j = next(k for k, ln in enumerate(src) if ln.strip() == "point.end")
    body = [f"{a:.9E}\t{-b:.9E}" for a, b in zip(y, z, strict=True)]
    text = "\n".join(src[: i + 1] + body + src[j:])
    text = text.replace("already canted; ", "")
    (tmp_path / "r.prr").write_text(text)
    a = load_rail_profile(tmp_path / "r.prr")
    b = load_rail_profile(_write_csv(tmp_path / "r.csv", y * MM, z * MM, header="y_m,z_m"))
    yy = np.linspace(-0.0355, 0.0355, 2001)
    for r in (a, b):
        assert r.inclination_removed == 0.0
        # 0.1 mm point spacing: cubic resampling within 1e-7 m of the arcs inside the corners.
        assert np.max(np.abs(r.eval(yy)[0] - uic60().eval(yy)[0])) < 1e-6


# ---------------------------------------------------------------------------------------------
# Bad input: each error names the file, the line or point, and the fix


def test_unparseable_line(tmp_path):
    s, f = _s1002_points_mm(n=200)
    p = _write_csv(tmp_path / "bad.csv", s, f)
    lines = p.read_text().splitlines()
    lines[10] = "12.5, twelve"
    p.write_text("\n".join(lines))
    with pytest.raises(ProfileError, match=r"bad\.csv: line 11: .*not two numbers"):
        load_wheel_profile(p)


def test_unparseable_simpack_point(tmp_path, profiles_dir):
    text = (profiles_dir / "MBench_S1002_v3.prw").read_text().splitlines()
    text[60] = "6.0E+01  abc"
    (tmp_path / "x.prw").write_text("\n".join(text))
    with pytest.raises(ProfileError, match=r"x\.prw: line 61: .*comment the line out"):
        load_wheel_profile(tmp_path / "x.prw")


def test_nan(tmp_path):
    s, f = _s1002_points_mm(n=200)
    f[50] = np.nan
    with pytest.raises(ProfileError, match=r"point 50 \(line 52\).*NaN"):
        load_wheel_profile(_write_csv(tmp_path / "n.csv", s, f))


def test_duplicated_points(tmp_path):
    s, f = _s1002_points_mm(n=200)
    s = np.insert(s, 100, s[100])
    f = np.insert(f, 100, f[100])
    with pytest.raises(ProfileError, match=r"points 100 and 101 .* same point"):
        load_wheel_profile(_write_csv(tmp_path / "d.csv", s, f))


def test_non_monotonic_on_the_tread(tmp_path):
    s, f = _s1002_points_mm(n=200)
    k = 150  # on the tread, s > 0
    s[k], s[k + 1] = s[k + 1], s[k]
    f[k], f[k + 1] = f[k + 1], f[k]
    with pytest.raises(ProfileError, match=r"not monotonic at points \d+ and \d+ .*sort"):
        load_wheel_profile(_write_csv(tmp_path / "m.csv", s, f))


def test_wheel_too_short_for_the_flange(tmp_path):
    s, f = _s1002_points_mm(lo=-40.0, hi=60.0, n=300)
    with pytest.raises(ProfileError, match="too short to contain the flange"):
        load_wheel_profile(_write_csv(tmp_path / "short.csv", s, f))


def test_rail_too_short_for_the_gauge_point(tmp_path):
    y = np.linspace(-30.0, 30.0, 301)
    p = _write_csv(tmp_path / "rs.csv", y, uic60_mod.uic60_mm(y), header="y_mm,z_mm")
    with pytest.raises(ProfileError, match="too short to contain the gauge point"):
        load_rail_profile(p)


def test_wrong_units(tmp_path, profiles_dir):
    # A millimetre SIMPACK file that claims metres (units.len.f = 1): extent 130 "m".
    text = (profiles_dir / "MBench_S1002_v3.prw").read_text()
    text = text.replace("units.len.f    = +1.000000000000000e+03", "units.len.f    = 1")
    (tmp_path / "u.prw").write_text(text)
    with pytest.raises(ProfileError, match=r"millimetres read as metres \(units\.len\.f"):
        load_wheel_profile(tmp_path / "u.prw")
    # A metre CSV whose header says mm: extent 0.13 mm.
    s, f = _s1002_points_mm(n=200)
    p = _write_csv(tmp_path / "u.csv", s * MM, f * MM, header="s_mm,F_mm")
    with pytest.raises(ProfileError, match=r"metres read as millimetres \(unit 'mm' from"):
        load_wheel_profile(p)


def test_wrong_kind_unknown_type_and_missing_file(tmp_path, profiles_dir):
    with pytest.raises(ProfileError, match="rail profile; it was given as a wheel"):
        load_wheel_profile(profiles_dir / "MBench_UIC60_v3.prr")
    (tmp_path / "p.xyz").write_text("1 2\n")
    with pytest.raises(ProfileError, match="unknown profile file type"):
        load_wheel_profile(tmp_path / "p.xyz")
    with pytest.raises(ProfileError, match="nor an existing file"):
        load_wheel_profile(tmp_path / "missing.csv")


# ---------------------------------------------------------------------------------------------
# Smoothing


def test_smoothing_recovers_s1002_within_the_noise(tmp_path):
    sigma = 0.01 * MM  # 10 um: a good laser profilometer
    rng = np.random.default_rng(2)
    s, f = _s1002_points_mm(lo=-62.0, hi=60.0, n=1221)  # 0.1 mm spacing, flange and tread
    noisy = f + rng.normal(0.0, sigma / MM, s.size)
    p = _write_csv(tmp_path / "noisy.csv", s, noisy)
    raw = load_wheel_profile(p)
    smooth = load_wheel_profile(p, smoothing=sigma)
    x = np.linspace(-0.060, 0.058, 4001)  # leave 2 mm at each end (end effects of the fit)
    err_raw = raw.eval(x)[0] - s1002().eval(x)[0]
    err = smooth.eval(x)[0] - s1002().eval(x)[0]
    # Interpolating noise gives an error of the noise's size; the smoothing spline averages it
    # down (the condition sum r^2 <= n sigma^2 keeps about half of it on 0.1 mm points with the
    # flange's curvature): RMS well below sigma, no point off by more than 3 sigma.
    assert np.sqrt(np.mean(err_raw**2)) > 0.8 * sigma  # measured 1.04 sigma
    assert np.sqrt(np.mean(err**2)) < 0.7 * sigma  # measured 0.49 sigma (seed 2)
    assert np.max(np.abs(err)) < 3 * sigma
