"""``wheelrail conicity``: EN 15302 equivalent conicity of a Δr table (Annex B method).

Reads a CSV with columns ``y_m, delta_r_m`` (a header line, SI metres; either sign orientation of
Δr) and prints the CSV ``amplitude_m, tan_gamma_e, note`` for the amplitudes 1 to 7.5 mm in 0.1 mm
steps, or those given with ``--amplitudes`` (metres). An amplitude whose swing leaves the table
gets NaN, a note saying which end it passes and the largest amplitude the table supports, and
one summary line on stderr.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def add_arguments(p: argparse.ArgumentParser) -> None:
    from wheelrail_mj.cli import bounded

    p.add_argument("--delta-r", required=True, help="CSV with columns y_m, delta_r_m [m]")
    p.add_argument(
        "--amplitudes", type=bounded(1e-6, 0.05, "m"), nargs="+", default=None,
        help="amplitudes [m] (default 0.001 to 0.0075 in 0.0001 steps)",
    )


def read_delta_r(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The ``y_m, delta_r_m`` columns of a CSV file [m]; errors name the file, line and fix."""
    from wheelrail_mj.cli import CommandError

    p = Path(path)
    if not p.is_file():
        raise CommandError(f"--delta-r {str(path)!r}: no such file")
    try:
        lines = p.read_text(encoding="utf-8-sig").splitlines()  # a byte-order mark is text
    except UnicodeDecodeError as exc:
        raise CommandError(f"{p}: not a text CSV (byte {exc.start} is not UTF-8, a binary "
                           "file?); fix: give a text file with the columns y_m, delta_r_m"
                           ) from None
    if not lines:
        raise CommandError(f"{p}: the file is empty; expected a header 'y_m,delta_r_m' and rows")
    header = [h.strip() for h in lines[0].split(",")]
    if "y_m" not in header or "delta_r_m" not in header:
        hint = ""
        if "y_mm" in header or "delta_r_mm" in header:
            hint = " (the table is in millimetres: convert to metres and rename the columns)"
        raise CommandError(
            f"{p}, line 1: header {lines[0]!r} lacks the columns 'y_m' and 'delta_r_m'{hint}"
        )
    iy, id_ = header.index("y_m"), header.index("delta_r_m")
    ys, ds = [], []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        parts = line.split(",")
        try:
            ys.append(float(parts[iy]))
            ds.append(float(parts[id_]))
        except (ValueError, IndexError):
            raise CommandError(
                f"{p}, line {n}: {line!r} is not two numbers in the columns y_m, delta_r_m"
            ) from None
    y, d = np.array(ys), np.array(ds)
    bad = np.flatnonzero(~(np.isfinite(y) & np.isfinite(d)))
    if bad.size:
        raise CommandError(f"{p}: row {int(bad[0]) + 1} holds a non-finite value "
                           f"({y[bad[0]]}, {d[bad[0]]}); fix: give finite numbers in metres")
    if y.size < 3:
        raise CommandError(f"{p}: {y.size} data rows; need at least 3")
    if np.nanmax(np.abs(y)) > 0.1:
        raise CommandError(
            f"{p}: |y| reaches {np.nanmax(np.abs(y)):g} m; a wheelset moves a few centimetres "
            "at most: is the file in millimetres? Give y_m and delta_r_m in metres"
        )
    return y, d


def run(args: argparse.Namespace) -> int:
    import csv

    from wheelrail_mj.cli import CommandError
    from wheelrail_mj.conicity import conicity_analysis

    y, d = read_delta_r(args.delta_r)
    amp = None if args.amplitudes is None else np.asarray(args.amplitudes, dtype=float)
    try:
        res = conicity_analysis(y, d, amp)
    except ValueError as exc:
        raise CommandError(f"{args.delta_r}: {exc}") from None
    w = csv.writer(sys.stdout, lineterminator="\n")
    w.writerow(["amplitude_m", "tan_gamma_e", "note"])
    for a, t, note in zip(res.amplitude, res.tan_gamma_e, res.notes, strict=True):
        w.writerow([f"{a:.6g}", f"{t:.6f}", note])
    missing = [a for a, note in zip(res.amplitude, res.notes, strict=True) if note]
    if missing:
        print(f"wheelrail conicity: {args.delta_r}: {len(missing)} of {res.amplitude.size} "
              f"amplitudes (from {min(missing) * 1e3:.4g} mm) leave the table, which supports "
              f"amplitudes up to {res.max_amplitude * 1e3:.4g} mm: NaN there (see the note "
              "column); give Δr over a wider y to compute them", file=sys.stderr)
    return 0
