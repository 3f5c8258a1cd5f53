"""Profile input faults of issue 13 (item 4, item 11's .prw and units.len.f messages, item 14's
built-in measured profiles) and the profile-quality check (wheelrail_mj/profiles/quality.py).

The synthetic files are the analytic S1002 (tests/reference/s1002_sections.csv, as
wheelrail_mj/profiles/s1002.py implements it) sampled every 0.2 mm with one fault put in; what
each test expects follows from the fault put in (its height, its angle, its point index).
"""

from __future__ import annotations

import importlib
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from wheelrail_mj.profiles import (
    ProfileError,
    ProfileQualityWarning,
    load_rail_profile,
    load_wheel_profile,
)
from wheelrail_mj.profiles.quality import KINK_ANGLE, SPIKE_ERROR, SPIKE_WARN

s1002_mod = importlib.import_module("wheelrail_mj.profiles.s1002")
MM = 1e-3
N = 651  # S1002 from -70 to 60 mm every 0.2 mm


def _points() -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(-70.0, 60.0, N)
    return s, s1002_mod.s1002_mm(s)


def _csv(path: Path, s, f, header: str | None = "s_mm,F_mm", prefix: str = "") -> Path:
    body = "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(s, f, strict=True))
    path.write_text(prefix + (header + "\n" if header else "") + body + "\n", encoding="utf-8")
    return path


def _read_clean(path: Path, kind: str = "wheel"):
    """Read a file that must give no quality warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", ProfileQualityWarning)
        return (load_wheel_profile if kind == "wheel" else load_rail_profile)(path)


# ---------------------------------------------------------------------------------------------
# Item 4: vertical step, spike, byte-order mark


def test_vertical_step_in_the_tread_is_an_error_not_a_cut(tmp_path):
    # Two points with the same s = 20 mm, the second 1 mm higher, the tread beyond lifted by
    # 1 mm: before, the profile was cut at the step and ended at s = 20 mm without a word.
    s, f = _points()
    k = int(np.argmin(np.abs(s - 20.0)))
    s2 = np.insert(s, k + 1, s[k])
    f2 = np.insert(f, k + 1, f[k] + 1.0)
    f2[k + 2 :] += 1.0
    p = _csv(tmp_path / "step.csv", s2, f2)
    with pytest.raises(ProfileError, match=rf"step\.csv: a vertical step at lateral coordinate "
                       rf"20 mm \(points {k} and {k + 1}, lines {k + 2}, {k + 3}\)"):
        load_wheel_profile(p)


def test_vertical_step_toward_the_flange_is_an_error(tmp_path):
    # The same on the flange side of the flattest segment (s = -10 mm, on the tread's inner part).
    s, f = _points()
    k = int(np.argmin(np.abs(s + 10.0)))
    s2 = np.insert(s, k + 1, s[k])
    f2 = np.insert(f, k + 1, f[k] - 1.0)
    f2[k + 2 :] -= 1.0
    with pytest.raises(ProfileError, match=r"vertical step at lateral coordinate -10 mm"):
        load_wheel_profile(_csv(tmp_path / "step2.csv", s2, f2))


def test_a_vertical_back_face_is_still_cut_silently(tmp_path):
    # A back face drawn down past s = -70 mm (vertical, then overhanging inward by 0.5 mm) is
    # not a step: what is cut lies under the flange back, within 30 deg of the vertical.
    s, f = _points()
    back_s = np.array([-70.5, -70.2, -70.0, -70.0])
    back_f = np.array([3.0, 5.0, 7.0, 9.0])
    w = _read_clean(_csv(tmp_path / "back.csv", np.r_[back_s, s], np.r_[back_f, f]))
    assert w.spline.lo == pytest.approx(-0.070, abs=1e-12)  # the face is cut at -70 mm exactly


@pytest.mark.parametrize("height_mm", [0.2, -0.2])
def test_spike_of_0_2_mm_in_the_tread_is_an_error(tmp_path, height_mm):
    s, f = _points()
    k = int(np.argmin(np.abs(s - 3.0)))
    f[k] += height_mm
    with pytest.raises(ProfileError, match=rf"spike\.csv: spike at s = 3\.000 mm \(point {k}, "
                       rf"line {k + 2}\): the point lies 0\.(199|200) mm off"):
        load_wheel_profile(_csv(tmp_path / "spike.csv", s, f))


def test_spike_between_the_thresholds_is_a_warning_kept_on_the_profile(tmp_path):
    # 0.07 mm, between SPIKE_WARN and SPIKE_ERROR. Expected height: the perpendicular distance
    # of the moved point from the tread, 0.07 mm * cos(atan F'(3 mm)) (F' = -0.04 there:
    # cos = 0.9992). Tolerance 1e-3 mm: the estimate cancels the tread's own sagitta
    # (|F''| h^2 / 2 < 1e-4 mm for h = 0.2 mm) up to its change over 0.8 mm.
    assert SPIKE_WARN < 0.07 * MM < SPIKE_ERROR
    s, f = _points()
    k = int(np.argmin(np.abs(s - 3.0)))
    f[k] += 0.07
    with pytest.warns(ProfileQualityWarning, match=rf"sp\.csv: spike at s = 3\.000 mm "
                      rf"\(point {k}, line {k + 2}\)"):
        w = load_wheel_profile(_csv(tmp_path / "sp.csv", s, f))
    (fd,) = w.findings
    slope = (s1002_mod.s1002_mm(np.array([3.01])) - s1002_mod.s1002_mm(np.array([2.99])))[0] / 0.02
    assert (fd.kind, fd.severity, fd.index, fd.line) == ("spike", "warning", k, k + 2)
    assert fd.lateral == pytest.approx(3.0 * MM, abs=1e-12)
    assert abs(fd.size) == pytest.approx(0.07 * MM * math.cos(math.atan(slope)), abs=1e-6 * MM)
    assert fd.path == str(tmp_path / "sp.csv")


def test_kink_is_a_warning_with_its_angle(tmp_path):
    # A corner at s = 20 mm: beyond it the slope drops by tan 15 deg. Expected turn: the
    # difference of the two tangent angles, atan(F') - atan(F' - tan 15 deg) at 20 mm.
    # Tolerance 0.01 rad: the tread's own turn over the 2 mm of chords (|F''| 2 mm < 0.006 rad).
    s, f = _points()
    f = f - np.maximum(s - 20.0, 0.0) * math.tan(math.radians(15.0))
    d = 0.01
    fp = (s1002_mod.s1002_mm(np.array([20.0 - d])) - s1002_mod.s1002_mm(np.array([20.0 - 2 * d])))
    slope = float(fp[0]) / d
    expect = math.atan(slope) - math.atan(slope - math.tan(math.radians(15.0)))
    assert expect > KINK_ANGLE
    with pytest.warns(ProfileQualityWarning, match=r"kink\.csv: kink at s = 20\.000 mm"):
        w = load_wheel_profile(_csv(tmp_path / "kink.csv", s, f))
    (fd,) = w.findings
    assert fd.kind == "kink" and fd.severity == "warning"
    assert abs(fd.size) == pytest.approx(expect, abs=0.01)


def test_byte_order_mark_keeps_the_first_point(tmp_path):
    # Without a header the first line is data; a BOM before it made it look like a header.
    s, f = _points()
    for header in (None, "s_mm,F_mm"):
        p = _csv(tmp_path / "bom.csv", s, f, header=header, prefix="\ufeff")
        w = _read_clean(p)
        assert w.spline.lo == pytest.approx(-0.070, abs=1e-12)
        assert w.flange_back_s == pytest.approx(-0.070, abs=1e-12)


def test_byte_order_mark_in_simpack_and_miniprof(tmp_path, profiles_dir):
    for name, kind in (("MBench_S1002_v3.prw", "wheel"), ("MBench_UIC60_v3.ban", "rail")):
        src = profiles_dir / name
        p = tmp_path / name
        p.write_bytes(b"\xef\xbb\xbf" + src.read_bytes())
        a, b = _read_clean(src, kind), _read_clean(p, kind)
        assert np.array_equal(a.spline.coeffs, b.spline.coeffs)


# ---------------------------------------------------------------------------------------------
# Item 11: .prw without its header, units.len.f


def _without_header(text: str) -> str:
    i, j = text.index("header.begin"), text.index("header.end") + len("header.end")
    return text[:i] + text[j:]


def test_prw_without_header_reads_as_a_wheel(tmp_path, profiles_dir):
    # Before, the spline block's 'type = 0' (the original data file's type) was taken for the
    # profile kind: "type = 0 says this is a rail profile".
    src = profiles_dir / "MBench_S1002_v3.prw"
    p = tmp_path / "nohead.prw"
    p.write_text(_without_header(src.read_text()))
    assert np.array_equal(_read_clean(p).spline.coeffs, _read_clean(src).spline.coeffs)


def test_prr_without_header_given_as_wheel_names_the_suffix(tmp_path, profiles_dir):
    p = tmp_path / "nohead.prr"
    p.write_text(_without_header((profiles_dir / "MBench_UIC60_v3.prr").read_text()))
    with pytest.raises(ProfileError, match=r"nohead\.prr: the file has no header block .*suffix "
                       r"\.prr is that of a rail profile; it was given as a wheel"):
        load_wheel_profile(p)


@pytest.mark.parametrize("factor", ["1e4", "2000", "0.5"])
def test_unit_factor_that_is_no_unit_is_named(tmp_path, profiles_dir, factor):
    # 1e4 made the profile 13 mm wide and the reader blamed a missing flange.
    text = (profiles_dir / "MBench_S1002_v3.prw").read_text()
    text = text.replace("units.len.f    = +1.000000000000000e+03", f"units.len.f    = {factor}")
    (tmp_path / "f.prw").write_text(text)
    with pytest.raises(ProfileError, match=r"f\.prw: units\.len\.f = .* is not a length unit"):
        load_wheel_profile(tmp_path / "f.prw")


def test_a_narrow_csv_names_the_unit(tmp_path):
    # A millimetre file written in centimetres (values / 10) with an 'mm' header: 13 mm wide.
    s, f = _points()
    with pytest.raises(ProfileError, match=r"under the 40 mm of a wheel profile .*unit 'mm' from"):
        load_wheel_profile(_csv(tmp_path / "cm.csv", s / 10.0, f / 10.0))


# ---------------------------------------------------------------------------------------------
# Item 14: the measured profiles shipped as built-in examples; they pass the quality check


def test_measured_examples_load_by_name_and_are_clean(profiles_dir):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ProfileQualityWarning)
        w = load_wheel_profile("MBench_S1002")
        r = load_rail_profile("MBench_UIC60")
        r2 = load_rail_profile("mbench_uic60_ban")
    assert w.source.startswith(str(profiles_dir / "MBench_S1002_v3.prw"))
    assert r.source.startswith(str(profiles_dir / "MBench_UIC60_v3.prr"))
    assert r2.source.startswith(str(profiles_dir / "MBench_UIC60_v3.ban"))
    assert w.findings == r.findings == r2.findings == ()
    # README of wheelrail_mj/data/profiles: S1002's flange thickness 32.5 mm (EN 13715).
    # Tolerance 1e-5 m: the file's points are the analytic S1002 to 2e-6 mm, the spline
    # through 0.35 mm points is within ~1e-6 m of it on the flank.
    assert w.flange_thickness() == pytest.approx(0.0325, abs=1e-5)
    assert r.inclination_removed == pytest.approx(math.atan(1 / 40), abs=1e-12)


def test_licence_and_notice_ship_with_the_profiles(profiles_dir):
    for name in ("NOTICE", "LICENSE-Apache-2.0.md", "README.md"):
        assert (profiles_dir / name).is_file()
    assert "Apache" in (profiles_dir / "NOTICE").read_text()


def test_nothing_reads_the_shared_folder_outside_the_repository():
    # A bare clone has no shared folder beside it: no code, test or benchmark may name it as a
    # path. The needles are built so that this file does not name it either.
    repo = Path(__file__).resolve().parents[1]
    folder_name = "sha" + "red"
    needles = ("../" + folder_name, f'"{folder_name}"', f"'{folder_name}'")
    hits = []
    for folder in ("wheelrail_mj", "tests", "benchmarks", "callbacks"):
        for p in (repo / folder).rglob("*.py"):
            text = p.read_text()
            if any(n in text for n in needles):
                hits.append(str(p.relative_to(repo)))
    assert not hits, f"files that name the shared folder: {hits}"


def test_no_tracked_file_over_2_mb():
    repo = Path(__file__).resolve().parents[1]
    for folder in ("wheelrail_mj/data", "tests/reference"):
        for p in (repo / folder).rglob("*"):
            if p.is_file():
                assert p.stat().st_size < 2_000_000, p


def test_vertical_step_on_a_rail_top_is_an_error(tmp_path):
    # The same fault on a rail: the 60E1 head every 0.1 mm with a 0.5 mm step at y = 15 mm.
    uic60_mod = importlib.import_module("wheelrail_mj.profiles.uic60")
    y = np.linspace(-36.0, 36.0, 721)
    z = uic60_mod.uic60_mm(y)
    k = int(np.argmin(np.abs(y - 15.0)))
    y2 = np.insert(y, k + 1, y[k])
    z2 = np.insert(z, k + 1, z[k] + 0.5)
    z2[k + 2 :] += 0.5
    p = _csv(tmp_path / "rstep.csv", y2, z2, header="y_mm,z_mm")
    with pytest.raises(ProfileError, match=r"rstep\.csv: a vertical step at lateral coordinate "
                       r"-?15 mm"):
        load_rail_profile(p)
