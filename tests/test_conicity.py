"""EN 15302 equivalent conicity (Annex B method) and the ``conicity`` / ``geometry`` commands."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from wheelrail_mj.cli import main
from wheelrail_mj.conicity import equivalent_conicity


def _e1(reference_dir):
    d = np.loadtxt(reference_dir / "en15302_caseE1_delta_r_function.csv", delimiter=",",
                   skiprows=1)
    ref = np.genfromtxt(reference_dir / "en15302_caseE1_reference_conicity.csv", delimiter=",",
                        skip_header=1)
    return d[:, 0] * 1e-3, d[:, 1] * 1e-3, ref[:, 0] * 1e-3, ref[:, 1]


def test_en15302_case_e1_inside_annex_f_band(reference_dir):
    y, dr, amp, ref = _e1(reference_dir)
    tg = equivalent_conicity(y, dr, amp)
    # the E1 Δr table ends at |y| = 6.8 mm: larger amplitudes leave it and give NaN
    fits = amp <= y.max() + 1e-12
    assert np.all(np.isnan(tg[~fits]))
    band = np.minimum(0.05, 0.5 * ref[fits])  # EN 15302 Annex F
    dev = np.abs(tg[fits] - ref[fits])
    assert np.all(dev <= band)
    # the reference is printed to 3 decimals: a correct integration stays within its rounding
    # (0.0005) plus a little for the 0.1 mm table's interpolation
    assert dev.max() <= 6e-4, dev.max()
    assert tg[np.argmin(np.abs(amp - 0.003))] == pytest.approx(0.188, abs=6e-4)


def test_klingel_linear_cone():
    # Δr = 2 λ y: Klingel's wavelength L = 2π √(e r0 / λ), so tan γe = λ at every amplitude
    y = np.linspace(-0.01, 0.01, 201)
    for lam in (0.05, 0.2):
        tg = equivalent_conicity(y, 2 * lam * y, [0.001, 0.003, 0.007])
        np.testing.assert_allclose(tg, lam, rtol=1e-6)  # Gauss quadrature of a pure sine


def test_orientation_and_offset_do_not_matter(reference_dir):
    y, dr, amp, _ = _e1(reference_dir)
    a = np.array([0.002, 0.004, 0.006])
    base = equivalent_conicity(y, dr, a)
    # the other sign orientation (y toward the right rail with Δr = r_left − r_right)
    np.testing.assert_allclose(equivalent_conicity(y, -dr, a), base, rtol=1e-12)
    # a Δr shifted in y (its zero off-centre): the oscillation is about the new centre, the
    # turning points are found from S(y1) = S(y2), and the wavelength is the same
    np.testing.assert_allclose(equivalent_conicity(y + 0.0004, dr, a), base, rtol=1e-9)


def test_asymmetric_delta_r():
    # Δr = 2λ1 y (y < 0), 2λ2 y (y > 0): two half-sines with L/2 = π√(er0/λ1) /2 + ... so
    # L = π √(e r0) (1/√λ1 + 1/√λ2) and tan γe = 4 / (1/√λ1 + 1/√λ2)²
    y = np.linspace(-0.01, 0.01, 2001)
    l1, l2 = 0.1, 0.3
    dr = np.where(y < 0, 2 * l1 * y, 2 * l2 * y)
    exp = 4.0 / (1 / np.sqrt(l1) + 1 / np.sqrt(l2)) ** 2
    np.testing.assert_allclose(equivalent_conicity(y, dr, [0.002, 0.004]), exp, rtol=1e-6)


def test_bad_tables():
    y = np.linspace(-0.01, 0.01, 11)
    with pytest.raises(ValueError, match="strictly increasing"):
        equivalent_conicity(y[::-1], y, [0.003])
    with pytest.raises(ValueError, match="non-finite value at row 2"):
        equivalent_conicity(y, np.where(np.arange(11) == 2, np.nan, y), [0.003])
    with pytest.raises(ValueError, match="never changes sign"):
        equivalent_conicity(y, y + 1.0, [0.003])
    with pytest.raises(ValueError, match="amplitudes must be"):
        equivalent_conicity(y, y, [-0.003])


def test_conicity_command(reference_dir, tmp_path, capsys):
    y, dr, amp, ref = _e1(reference_dir)
    f = tmp_path / "dr.csv"
    rows = "".join(f"{a:.12g},{b:.12g}\n" for a, b in zip(y, dr, strict=True))
    f.write_text("y_m,delta_r_m\n" + rows)
    assert main(["conicity", "--delta-r", str(f)]) == 0
    rows = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    got = {round(float(r["amplitude_m"]) * 1e4): float(r["tan_gamma_e"]) for r in rows}
    assert len(rows) == 66  # 1.0 to 7.5 mm in 0.1 mm steps
    assert got[30] == pytest.approx(0.188, abs=6e-4)  # Annex E value at 3 mm
    assert main(["conicity", "--delta-r", str(f), "--amplitudes", "0.002"]) == 0
    assert "0.002," in capsys.readouterr().out


@pytest.mark.parametrize(
    "content, message",
    [
        ("y_mm,delta_r_mm\n1,2\n", "millimetres"),
        ("y_m,delta_r_m\n0.001,abc\n", "line 2"),
        ("y_m,delta_r_m\n1,2\n3,4\n5,6\n", "millimetres"),
        ("", "empty"),
    ],
)
def test_conicity_command_bad_files(tmp_path, capsys, content, message):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    assert main(["conicity", "--delta-r", str(f)]) == 2
    assert message in capsys.readouterr().err


def test_conicity_command_missing_file(tmp_path, capsys):
    assert main(["conicity", "--delta-r", str(tmp_path / "nope.csv")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_geometry_command(tmp_path, capsys):
    out = tmp_path / "geo"
    assert main(["geometry", "--y-max", "0.008", "--y-step", "0.0002", "--out", str(out)]) == 0
    with open(out / "geometry.csv") as fh:
        rows = list(csv.DictReader(fh))
    need = ["y_m", "roll_rad", "s_left_m", "s_right_m", "r_left_m", "r_right_m", "delta_r_m",
            "gamma_left_rad", "gamma_right_rad"]
    assert all(k in rows[0] for k in need)
    y = np.array([float(r["y_m"]) for r in rows])
    dr = np.array([float(r["delta_r_m"]) for r in rows])
    rl = np.array([float(r["r_left_m"]) for r in rows])
    rr = np.array([float(r["r_right_m"]) for r in rows])
    np.testing.assert_allclose(dr, rl - rr, atol=1e-15)
    assert y.size == 81 and np.all(dr[y > 0] < 0)  # y toward the right rail: r_right grows
    with open(out / "jumps.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 6  # three per wheel (seed fig. 1.9)
    with open(out / "conicity.csv") as fh:
        con = list(csv.DictReader(fh))
    assert len(con) == 66 and (out / "geometry.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--r0", "460"], "--r0"),
        (["--y-max", "10"], "--y-max"),
        (["--y-step", "0"], "--y-step"),
        (["--y-step", "1e-9"], "--y-step"),
        (["--gauge", "1435"], "--gauge"),
        (["--flange-back", "1.5"], "--flange-back"),
        (["--yaw", "3"], "--yaw"),
        (["--wheel", "no-such-wheel.prw"], "no-such-wheel.prw"),
        (["--rail", "UIC99"], "UIC99"),
        (["--inclination", "1-40"], "inclination"),
        (["--wheel", "S1002", "--smooth", "-1"], "--smooth"),
        (["--gauge", "1.9"], "finds no rail"),  # the wheels stand 80 mm inside the rails
    ],
)
def test_geometry_command_bad_arguments(tmp_path, capsys, argv, message):
    assert main(["geometry", "--out", str(tmp_path / "g"), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err, err


@pytest.mark.parametrize("lo_mm, hi_mm, l1, l2", [(-6.8, 6.8, 0.1, 0.3), (-4.0, 9.0, 0.3, 0.1),
                                                  (-9.0, 4.5, 0.1, 0.3)])
def test_asymmetric_table_every_supported_amplitude(lo_mm, hi_mm, l1, l2):
    # Δr = 2λ1 y (y < 0), 2λ2 y (y > 0): S = λ1 y², λ2 y², so the turning points of a swing of
    # amplitude ŷ are y1 = −2ŷ √λ2/(√λ1 + √λ2), y2 = 2ŷ √λ1/(√λ1 + √λ2) (equal S) and
    # tan γe = 4/(1/√λ1 + 1/√λ2)² at every amplitude (two half-sines). The table [lo, hi] then
    # supports ŷ ≤ min(−lo (√λ1+√λ2)/(2√λ2), hi (√λ1+√λ2)/(2√λ1)), in closed form.
    y = np.linspace(lo_mm, hi_mm, round((hi_mm - lo_mm) / 0.1) + 1) * 1e-3
    dr = np.where(y < 0, 2 * l1 * y, 2 * l2 * y)
    r1, r2 = np.sqrt(l1), np.sqrt(l2)
    a_max = min(-y[0] * (r1 + r2) / (2 * r2), y[-1] * (r1 + r2) / (2 * r1))
    exp = 4.0 / (1 / r1 + 1 / r2) ** 2
    from wheelrail_mj.conicity import DEFAULT_AMPLITUDES, conicity_analysis

    res = conicity_analysis(y, dr)
    # the table's y is rounded to 0.1 mm nodes, S is exact on them: 1e-9 relative
    assert res.max_amplitude == pytest.approx(a_max, rel=1e-9)
    fits = DEFAULT_AMPLITUDES <= a_max
    assert fits.sum() >= 40  # e.g. 1.0 .. 5.3 mm for the first table
    # every supported amplitude is computed, to the Gauss quadrature of the two half-sines
    np.testing.assert_allclose(res.tan_gamma_e[fits], exp, rtol=1e-6)
    np.testing.assert_allclose(res.y1[fits], -2 * DEFAULT_AMPLITUDES[fits] * r2 / (r1 + r2),
                               rtol=1e-9)
    # the others: NaN, each with a note naming the end it passes and the supported maximum
    assert np.all(np.isnan(res.tan_gamma_e[~fits]))
    end = "first row" if -y[0] / r2 < y[-1] / r1 else "last row"
    for note, ok in zip(res.notes, fits, strict=True):
        assert (note == "") == ok
        if not ok:
            assert end in note and f"up to {a_max * 1e3:.4g} mm" in note, note


def test_conicity_command_says_which_amplitudes_leave_the_table(tmp_path, capsys):
    y = np.linspace(-6.8, 6.8, 137) * 1e-3
    dr = np.where(y < 0, 0.2 * y, 0.6 * y)  # λ1 = 0.1, λ2 = 0.3: supports ŷ ≤ 5.363 mm
    f = tmp_path / "dr.csv"
    f.write_text("y_m,delta_r_m\n" + "".join(f"{a:.12g},{b:.12g}\n" for a, b in zip(y, dr,
                                                                                   strict=True)))
    assert main(["conicity", "--delta-r", str(f)]) == 0
    cap = capsys.readouterr()
    rows = list(csv.DictReader(cap.out.splitlines()))
    assert len(rows) == 66
    for r in rows:
        computed = float(r["amplitude_m"]) <= 5.363e-3
        assert np.isnan(float(r["tan_gamma_e"])) != computed
        assert (r["note"] == "") == computed
    assert "22 of 66 amplitudes (from 5.4 mm)" in cap.err and "5.363 mm" in cap.err


def test_delta_r_with_a_second_equilibrium_says_so():
    # Δr = 0.3 y − 0.002 exp(−((y − 3 mm)/0.6 mm)²) changes sign three times (a dip on one
    # side: two equilibria, S has two wells, about y = 0 and y = 3.5 mm). The centre is the
    # centred wheelset's well (y = 0). No NaN is silent: an amplitude whose every swing about
    # it passes the other equilibrium says so; the others are computed (finite, positive, and
    # below the cone's 0.15 = λ of the undisturbed Δr = 2λ y, since the dip lowers Δr: the
    # restoring force is weaker and the period longer), small ones at the cone's value (the
    # dip is out of their reach: 1e-3).
    from wheelrail_mj.conicity import conicity_analysis

    y = np.linspace(-8e-3, 8e-3, 161)
    dr = 0.3 * y - 0.002 * np.exp(-(((y - 3e-3) / 0.6e-3) ** 2))
    assert np.count_nonzero(np.diff(np.sign(dr)) != 0) == 3
    res = conicity_analysis(y, dr, np.arange(1.0, 7.6, 0.5) * 1e-3)
    for t, note in zip(res.tan_gamma_e, res.notes, strict=True):
        if np.isnan(t):
            assert "changes sign again" in note or "supports amplitudes up to" in note, note
        else:
            assert note == "" and 0.0 < t < 0.15
    assert np.isfinite(res.tan_gamma_e).sum() >= 5 and np.isnan(res.tan_gamma_e).sum() >= 1
    assert res.tan_gamma_e[0] == pytest.approx(0.15, rel=1e-3)


def test_geometry_conicity_csv_notes_what_the_sweep_cannot_support(tmp_path, capsys):
    """``wheelrail geometry``'s conicity.csv: a swing of amplitude ŷ spans y2 − y1 = 2ŷ inside
    the sweep [−y_max, y_max], so no ŷ > y_max can be computed (EN 15302 Annex B needs Δr over
    the whole swing): those rows are NaN with a note, the others a value and no note, one
    summary line on stderr; and the file agrees with ``wheelrail conicity`` on the same Δr."""
    out = tmp_path / "geo"
    y_max = 0.004
    assert main(["geometry", "--y-max", str(y_max), "--y-step", "0.0002", "--out",
                 str(out)]) == 0
    err = capsys.readouterr().err
    assert "conicity.csv" in err and "leave the sweep" in err and "--y-max" in err
    with open(out / "conicity.csv") as fh:
        rows = list(csv.DictReader(fh))
    amp = np.array([float(r["amplitude_m"]) for r in rows])
    tg = np.array([float(r["tan_gamma_e"]) for r in rows])
    notes = [r["note"] for r in rows]
    assert len(rows) == 66
    assert np.all(np.isnan(tg[amp > y_max + 1e-12]))
    assert all(bool(n) == bool(np.isnan(t)) for n, t in zip(notes, tg, strict=True))
    assert np.isfinite(tg[amp <= 0.003]).all()  # S1002/UIC60 at ±4 mm: tread contact only
    assert main(["conicity", "--delta-r", str(out / "geometry.csv")]) == 0
    direct = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    np.testing.assert_array_equal([float(r["tan_gamma_e"]) for r in direct], tg)
