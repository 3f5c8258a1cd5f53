"""Profile-quality check of the points read from a profile file: spikes and kinks.

Every profile read from a file (:mod:`~wheelrail_mj.profiles.readers`) goes through
:func:`check_points` on its final points (package conventions, metres, the part kept as a
function of the lateral coordinate). Vertical steps are found earlier, where the readers cut the
profile to its function part (rule 4 of :mod:`.readers`): a step inside the profile is an error
there. What this module finds:

* **Spike**: one point off the curve its neighbours describe. The signed distance ``r_k`` of
  point ``k`` from the chord of its neighbours ``k-1, k+1`` is, for a point displaced by ``e``
  (perpendicular to the curve) from a smooth curve, ``r_k = e + c`` with ``c ≈ κ h² / 2`` the
  sagitta of the curve's own curvature; ``r_{k±2}`` (chords ``k±1, k±3``) do not involve point
  ``k`` and carry the same sagitta, so ``e = r_k - (r_{k-2} + r_{k+2}) / 2``, exactly for any
  ``e`` on a curve of constant curvature. The neighbours ``k±1`` lean the other way
  (``r_{k±1} ≈ -e/2``: the displaced point is one end of their chords). A spike is a point
  whose ``|e|`` exceeds :data:`SPIKE_WARN` *and* whose two neighbours lean back by at least a
  quarter of ``|r_k|``; a kink (``r_k`` large, its neighbours near 0) is not taken for a spike.
* **Kink**: a corner. At each point the direction of the chord from the point ``KINK_BASE``
  back along the polyline to the point, and of the chord from it to the point ``KINK_BASE``
  further on, differ by ``Δθ ≈ κ KINK_BASE`` on a smooth curve; a corner gives ``Δθ`` of the
  corner's angle. A run of points whose ``|Δθ|`` exceeds :data:`KINK_ANGLE` is one kink, reported
  at its largest ``|Δθ|``. Measured along the polyline, so steep parts (flange flank, back face,
  rail gauge face) are treated like flat ones.

Thresholds (what a measured profile's noise is vs what a real defect is):

* The noise of a wheel/rail profilometer (a MiniProf-type contact follower or a laser) is of
  order 0.01 mm (standard deviation; the value the smoothing test of
  tests/test_profiles_readers.py assumes for "a good laser profilometer"). On such noise the
  spike estimate ``e`` has a standard deviation of ``sqrt(1.75) σ = 1.32 σ`` (coefficients 1,
  -1/4, -1/4, -1/2, -1/2, 1/4, 1/4 of seven independent points), 0.013 mm.
  :data:`SPIKE_WARN` = 0.05 mm is 3.8 of those and 5 σ of the noise: a warning.
  :data:`SPIKE_ERROR` = 0.1 mm is 7.6 standard deviations and 10 % of the rolling-radius
  difference a wheelset of conicity 0.18 makes at 3 mm (2 × 0.18 × 3 mm ≈ 1.1 mm), the
  amplitude of EN 15302's tan γe(3 mm): a defect that corrupts the conicity, an error. The
  analytic S1002 / 60E1 files shipped with the package (MBench) give ``|e|`` ≤ 0.009 mm
  (measured: the curvature changes over the 7 points that the estimate does not cancel, at the
  sections' joins, and the files' 8-digit rounding), none with the neighbours' lean of a spike.
* :data:`KINK_ANGLE` = 0.2 rad (11.5 deg) over :data:`KINK_BASE` = 1 mm is the turn of an arc of
  5 mm radius: smaller than every radius of the standard profiles (S1002 flange tip R12, 60E1
  gauge corner R13: 5.0 and 4.6 deg over 1 mm, measured on the MBench files) and than the
  semi-axes of a wheel/rail contact (about 5 mm), so Hertz's smooth-surface assumption fails
  there; 0.01 mm noise turns the chords by about 2 × 0.01 / 1 = 0.02 rad. A kink is a warning:
  the spline rounds it over one grid interval and the profile stays usable, but contact there
  jumps.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

MM = 1e-3
SPIKE_WARN = 0.05 * MM  # [m] spike height that is reported (5 σ of a 0.01 mm noise)
SPIKE_ERROR = 0.1 * MM  # [m] spike height that stops the read (7 σ of the spike estimate)
SPIKE_NEIGHBOUR_RATIO = 0.25  # neighbours of a spike lean back by ~1/2 of it; a kink's by ~0
KINK_BASE = 1.0 * MM  # [m] chord length on each side of a point
KINK_ANGLE = 0.2  # [rad] turn over KINK_BASE of a 5 mm radius: sharper than any standard arc


class ProfileQualityWarning(UserWarning):
    """A profile read from a file has a spike or a kink (see :mod:`.quality`).

    ``finding`` is the :class:`ProfileFinding` (so a caller that records the warnings, like
    :func:`wheelrail_mj.mjcf.load_vehicle`, keeps the position and the size).
    """

    def __init__(self, message: str, finding: ProfileFinding | None = None) -> None:
        super().__init__(message)
        self.finding = finding


@dataclass(frozen=True)
class ProfileFinding:
    """One quality finding on a profile read from a file.

    Attributes
    ----------
    kind : {"spike", "kink"}
    severity : {"warning", "error"}
    path : str
        The profile file.
    index : int
        0-based index of the point in the file's point order.
    line : int
        1-based line of the point in the file.
    lateral : float
        Lateral coordinate [m] of the point in the package convention (wheel ``s`` from the
        tape circle, rail ``y`` from the head centre, docs/conventions.md).
    size : float
        Spike height [m] (signed, + away from the material) or kink angle [rad].
    message : str
        The sentence shown to the user (names the file, the point, the line, the position).
    """

    kind: str
    severity: str
    path: str
    index: int
    line: int
    lateral: float
    size: float
    message: str

    def as_dict(self) -> dict:
        return asdict(self)


def _chord_residuals(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Signed distance [m] of points 1..n-2 from the chord of their two neighbours."""
    cx, cz = x[2:] - x[:-2], z[2:] - z[:-2]
    px, pz = x[1:-1] - x[:-2], z[1:-1] - z[:-2]
    length = np.hypot(cx, cz)
    return (cx * pz - cz * px) / np.where(length > 0, length, 1.0)


def find_spikes(x: np.ndarray, z: np.ndarray) -> list[tuple[int, float]]:
    """``(k, e)`` for every spike: point ``k`` (3 .. n-4) displaced by ``e`` [m]."""
    if x.size < 7:
        return []
    r = _chord_residuals(x, z)  # r[j] belongs to point j + 1
    rk = r[2:-2]  # points 3 .. n-4
    e = rk - 0.5 * (r[:-4] + r[4:])
    rl, rr = r[1:-3], r[3:-1]
    lean = SPIKE_NEIGHBOUR_RATIO * np.abs(rk)
    back = (np.sign(rl) == -np.sign(rk)) & (np.sign(rr) == -np.sign(rk))
    hit = (np.abs(e) > SPIKE_WARN) & back & (np.abs(rl) >= lean) & (np.abs(rr) >= lean)
    return [(int(j) + 3, float(e[j])) for j in np.flatnonzero(hit)]


def find_kinks(x: np.ndarray, z: np.ndarray) -> list[tuple[int, float]]:
    """``(k, Δθ)`` for every kink: the point ``k`` of largest turn [rad] of each run."""
    t = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(z)))])
    inside = (t - KINK_BASE >= 0.0) & (t + KINK_BASE <= t[-1])
    if not inside.any():
        return []
    ax, az = np.interp(t - KINK_BASE, t, x), np.interp(t - KINK_BASE, t, z)
    bx, bz = np.interp(t + KINK_BASE, t, x), np.interp(t + KINK_BASE, t, z)
    turn = np.arctan2(bz - z, bx - x) - np.arctan2(z - az, x - ax)
    turn = (turn + math.pi) % (2.0 * math.pi) - math.pi
    hit = inside & (np.abs(turn) > KINK_ANGLE)
    out = []
    idx = np.flatnonzero(hit)
    if idx.size:
        runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
        for run in runs:
            k = int(run[np.argmax(np.abs(turn[run]))])
            out.append((k, float(turn[k])))
    return out


def check_points(
    x: np.ndarray,
    z: np.ndarray,
    lines: np.ndarray,
    file_lines: np.ndarray,
    path: Path,
    coord: str,
) -> list[ProfileFinding]:
    """Spikes and kinks of the final points ``(x, z)`` [m] of a profile read from ``path``.

    ``lines`` are the file lines of the points, ``file_lines`` those of every point in file
    order (for the point index), ``coord`` the name of the lateral coordinate ("s" or "y").
    Every finding is also issued as a :class:`ProfileQualityWarning`; the caller raises on
    those of severity "error".
    """
    findings: list[ProfileFinding] = []

    def add(kind: str, k: int, size: float, what: str, fix: str, severe: bool) -> None:
        line = int(lines[k])
        index = int(np.searchsorted(file_lines, line))
        msg = (
            f"{path}: {kind} at {coord} = {x[k] / MM:.3f} mm (point {index}, line {line}): "
            f"{what}; {fix}"
        )
        findings.append(ProfileFinding(kind, "error" if severe else "warning", str(path), index,
                                       line, float(x[k]), float(size), msg))

    spikes = find_spikes(x, z)
    for k, e in spikes:
        severe = abs(e) > SPIKE_ERROR
        add("spike", k, e,
            f"the point lies {abs(e) / MM:.3f} mm off the curve through its neighbours (over "
            f"{(SPIKE_ERROR if severe else SPIKE_WARN) / MM:g} mm; measurement noise is about "
            "0.01 mm)",
            "delete or re-measure the point" + ("" if severe else
                                               ", or pass a smoothing noise level"), severe)
    near_spike = np.array([x[k] for k, _ in spikes])
    for k, turn in find_kinks(x, z):
        if near_spike.size and np.min(np.abs(near_spike - x[k])) < 2.0 * KINK_BASE:
            continue  # the chords through a spike turn too: already reported as the spike
        add("kink", k, turn,
            f"the profile turns by {math.degrees(abs(turn)):.1f} deg within "
            f"{KINK_BASE / MM:g} mm on each side (a corner sharper than a "
            f"{KINK_BASE / KINK_ANGLE / MM:g} mm radius; standard profiles turn at most about 5 "
            "deg there)",
            "check the measurement there (a stitch or a stray segment); contact on a corner "
            "jumps", False)
    for f in findings:
        if f.severity == "warning":  # stacklevel 6: the caller of load_wheel/rail_profile
            warnings.warn(ProfileQualityWarning(f.message, f), stacklevel=6)
    return findings
