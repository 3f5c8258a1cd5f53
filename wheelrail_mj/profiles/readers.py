"""Profile file readers: two-column CSV, SIMPACK ``.prw``/``.prr``, MiniProf ``.whl``/``.ban``.

Every reader turns the file into points in the field-side-positive conventions of
docs/conventions.md (wheel ``(s, F)``, rail ``(y, z)`` with ``z`` up), in metres, and then one
common pipeline checks them and fits the spline. The rules, in order:

1. **Parse** (:mod:`~wheelrail_mj.profiles.parsers`). A line that is neither header, comment
   nor a pair of numbers is an error naming the line; a UTF-8 byte-order mark is dropped.
   SIMPACK: points between ``point.begin`` and ``point.end`` (``!`` starts a comment), unit
   factor ``units.len.f`` (user length per metre: 1000 = mm; a factor that is no length unit is
   an error), ``mirror.y``/``mirror.z`` applied (value negated), ``inversion`` ignored (the order
   is normalised below); the profile kind is the ``type`` of the ``header`` block (0 rail, 1
   wheel), or the suffix (``.prw`` wheel, ``.prr`` rail) in a file without a header block.
   MiniProf: ``key=value`` header, points after ``ColumnDef=X,Y``, millimetres; a leading ``"``
   (a point inside the same segment) is dropped. CSV: comma, semicolon, tab or blank separated;
   a header line is allowed; the unit is taken from the header (``mm`` or ``m``, e.g.
   ``s_mm,F_mm``) or, without one, from the extent (more than 1: millimetres).
2. **Orientation.** Format conventions: SIMPACK wheel ``(y, z)`` = ``(s, F)`` after its mirror
   flags; SIMPACK rail ``y`` toward the field side, ``z`` down; MiniProf rail ``X`` toward the
   gauge side, ``Y`` down; MiniProf wheel ``X`` toward the field side, ``Y`` down; CSV as the
   package convention. Then the shape decides, and a flip is recorded in ``source``: a wheel's
   flange (the extreme of ``F`` farthest from the median) must be a maximum and lie at ``s < 0``;
   a rail's head must be a maximum (its middle above its ends).
3. **Checks.** NaN or inf: error naming the point; so is a point more than 1 m from the median
   height (a broken number). Two consecutive identical points: error naming both. Units: a
   lateral extent over 1 m (a millimetre file read as metres) or under 1 mm (a metre file read
   as millimetres) is an error naming the unit flag; so is one under the 40 mm of a wheel's
   flange and tread or the 30 mm of a rail head (or the file holds only part of a profile).
4. **Function part.** The lateral coordinate must increase along the profile where the profile is
   not steep. From the flattest point outward, the first point where the lateral coordinate stops
   increasing ends the profile on that side *if* the profile is steeper than 60 deg there (a
   vertical or overhanging flange back face or rail flank) and what lies beyond is that face
   going on down (within 30 deg of the vertical) or under the kept profile: the rest of that
   side is dropped. A vertical step with the profile going on beyond it is an error naming the
   two points (cutting there would lose the tread beyond); elsewhere (tread, rail top) a
   reversal is an error naming the point.
5. **Reference.** Wheel: ``F`` is shifted so ``F(0) = 0`` at the tape circle; if the data do not
   contain ``s = 0`` (origin elsewhere), the tape circle is put 70 mm from the flange back face
   (EN 13715). Rail: an inclined rail (the Manchester benchmark rail is drawn inclined 1:40) is
   rotated upright (see :func:`estimate_inclination`); ``z`` is shifted so the top is at 0 and
   ``y`` so that the head centre (midway between the two sides 14 mm below the top) is at 0.
6. **Quality** (:mod:`~wheelrail_mj.profiles.quality`): spikes over 0.1 mm are errors; spikes
   over 0.05 mm and kinks (over 11.5 deg within 1 mm) are :class:`ProfileQualityWarning` s,
   kept on the profile as ``findings``.
7. **Spline.** Interpolating (cubic through the points, resampled on the uniform grid) or, with
   ``smoothing = σ`` [m], a quintic smoothing spline ``scipy.interpolate.UnivariateSpline`` with
   the smoothing condition ``Σ (y_i - f(x_i))² <= n σ²`` (the choice its documentation gives for
   noise of standard deviation σ).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.interpolate import UnivariateSpline
from scipy.optimize import brentq, minimize_scalar

from .parsers import RawPoints, parse_csv, parse_miniprof, parse_simpack
from .parsers import file_error as _err
from .quality import check_points
from .spline import fit_uniform_spline, hermite_uniform_spline
from .types import ProfileError, RailProfile, WheelProfile

MM = 1e-3
FILE_GRID_STEP = 0.05 * MM  # uniform grid of file profiles [m]
STEEP_ANGLE = math.radians(60.0)  # reversals steeper than this are a back face, not an error
MAX_EXTENT_M = 1.0  # lateral extent above this [m]: a millimetre file read as metres
MIN_EXTENT_M = 1.0 * MM  # below this [m]: a metre file read as millimetres
TAPE_CIRCLE_FROM_BACK = 0.070  # [m], EN 13715 / UIC 510-2
BACK_FACE_STEEP = math.radians(60.0)  # end points this steep are on the back arc
BACK_FACE_MAX_EXTRAPOLATION = 1.0 * MM  # [m]
MIN_FLANGE_HEIGHT = 0.010  # [m] a wheel profile whose highest point is lower has no flange
GAUGE_DEPTH = 0.014  # [m] depth of the gauge point below the top of rail
# Standard inclinations a measured/drawn inclined rail is snapped to, and the snap tolerance:
# the symmetry estimate of a new 60E1 head is good to ~1e-4 rad; worn heads are worse.
STANDARD_INCLINATIONS = (math.atan(1 / 40), math.atan(1 / 30), math.atan(1 / 20))
INCLINATION_SNAP_TOL = 2e-3  # [rad]
MAX_INCLINATION = 0.1  # [rad] search range of the estimate
# Smallest lateral extent of a profile that has what the pipeline needs: a wheel's flange and
# tread (the flange alone is ~40 mm wide in S1002: back face -70 mm to the flange root -26 mm),
# a rail head down both faces (60E1 head: 72 mm). Narrower data are a unit factor off.
MIN_WHEEL_EXTENT = 0.040  # [m]
MIN_RAIL_EXTENT = 0.030  # [m]
# A point cut off under the kept profile may lie this much above it (measurement noise ~0.01 mm).
OCCLUDED_TOL = 0.01 * MM  # [m]


# --------------------------------------------------------------------------------------------
# Common checks


def _check_finite_and_units(p: RawPoints) -> None:
    bad = np.flatnonzero(~(np.isfinite(p.x) & np.isfinite(p.z)))
    if bad.size:
        k = int(bad[0])
        raise _err(
            p.path,
            f"point {k} (line {int(p.lines[k])}) is ({float(p.x[k])!r}, {float(p.z[k])!r}): NaN or "
            f"infinite coordinates ({bad.size} such point(s)); remove or repair them",
        )
    ext = float(p.x.max() - p.x.min())
    if ext > MAX_EXTENT_M:
        raise _err(
            p.path,
            f"lateral extent {ext:g} m is over {MAX_EXTENT_M:g} m: the file looks like millimetres "
            f"read as metres ({p.unit_flag}); set the unit to millimetres",
        )
    if ext < MIN_EXTENT_M:
        raise _err(
            p.path,
            f"lateral extent {ext:g} m is under 1 mm: the file looks like metres read as "
            f"millimetres ({p.unit_flag}); set the unit to metres",
        )
    dev = np.abs(p.z - np.median(p.z))
    if float(dev.max()) > MAX_EXTENT_M:
        k = int(np.argmax(dev))
        raise _err(
            p.path,
            f"point {k} (line {int(p.lines[k])}) at ({float(p.x[k]):.6g}, {float(p.z[k]):.6g}) m "
            f"is {dev[k]:.4g} m from the profile's median height, more than {MAX_EXTENT_M:g} m: a "
            f"broken number or a unit mix-up ({p.unit_flag}); repair the point",
        )
    same = np.flatnonzero((np.diff(p.x) == 0) & (np.diff(p.z) == 0))
    if same.size:
        k = int(same[0])
        raise _err(
            p.path,
            f"points {k} and {k + 1} (lines {int(p.lines[k])}, {int(p.lines[k + 1])}) are the "
            f"same point ({p.x[k] / MM:.6g}, {p.z[k] / MM:.6g}) mm ({same.size} duplicate(s)); "
            "delete the duplicates",
        )


def _check_min_extent(p: RawPoints, minimum: float, what: str) -> None:
    ext = float(p.x.max() - p.x.min())
    if ext < minimum:
        raise _err(
            p.path,
            f"lateral extent {ext / MM:.4g} mm is under the {minimum / MM:g} mm of a {what}: "
            f"the file holds only part of the profile, or its unit is wrong ({p.unit_flag}); "
            "give the whole profile, in the unit the file states",
        )


def _function_part(x: np.ndarray, z: np.ndarray, lines: np.ndarray, path: Path) -> np.ndarray:
    """Indices of the part of the polyline that is a function of x (rule 4 of the module).

    ``x`` is oriented to increase overall. Returns a slice index array ``[i0, i1]`` inclusive.
    """
    dx = np.diff(x)
    dz = np.diff(z)
    ang = np.arctan2(np.abs(dz), np.abs(dx))  # segment steepness, 0 .. pi/2
    k0 = int(np.argmin(ang))  # flattest segment: the start of the walk
    i0, i1 = 0, x.size - 1
    # Walk right from segment k0.
    for k in range(k0, dx.size):
        if dx[k] <= 0:
            if ang[k] >= STEEP_ANGLE or (k > 0 and ang[k - 1] >= STEEP_ANGLE):
                i1 = k
                break
            raise _err(path, _reversal_msg(k, x, z, lines))
    for k in range(k0 - 1, -1, -1):
        if dx[k] <= 0:
            if ang[k] >= STEEP_ANGLE or (k + 1 < dx.size and ang[k + 1] >= STEEP_ANGLE):
                i0 = k + 1
                break
            raise _err(path, _reversal_msg(k, x, z, lines))
    _check_dropped(x, z, lines, path, i0, i1)
    return np.arange(i0, i1 + 1)


def _check_dropped(
    x: np.ndarray, z: np.ndarray, lines: np.ndarray, path: Path, i0: int, i1: int
) -> None:
    """The points cut off beyond a steep reversal must be a face, not the rest of the profile.

    A back face (or a rail's gauge face) that turns vertical or overhangs is cut where the
    lateral coordinate stops increasing; what lies beyond is the face going on down (within a
    cone of STEEP_ANGLE about the vertical through the cut point) or the underside of the head
    (within the kept lateral range and below the kept profile: no wheel or rail can touch it).
    Anything else is a step inside the profile (two points with the same lateral coordinate
    on a tread): cutting there would drop the profile beyond without a word, so it is an error.
    """
    kept_x, kept_z = x[i0 : i1 + 1], z[i0 : i1 + 1]
    cone = 1.0 / math.tan(STEEP_ANGLE)
    for cut, dropped, seg in ((i1, range(i1 + 1, x.size), i1), (i0, range(i0 - 1, -1, -1), i0 - 1)):
        for j in dropped:
            if kept_x[0] <= x[j] <= kept_x[-1]:
                ok = z[j] <= np.interp(x[j], kept_x, kept_z) + OCCLUDED_TOL
            else:
                ok = abs(x[j] - x[cut]) <= cone * abs(z[j] - z[cut])
            if not ok:
                raise _err(path, _step_msg(seg, j, x, z, lines))


def _step_msg(k: int, j: int, x, z, lines) -> str:
    order = np.sort(lines)
    idx = [int(np.searchsorted(order, lines[m])) for m in (k, k + 1)]
    what = "a vertical step" if x[k + 1] == x[k] else "an overhang (the lateral coordinate returns)"
    return (
        f"{what} at lateral coordinate {x[k] / MM:.4g} mm (points {idx[0]} and {idx[1]}, lines "
        f"{int(lines[k])}, {int(lines[k + 1])}): height {z[k] / MM:.6g} mm then "
        f"{z[k + 1] / MM:.6g} mm, and the profile goes on beyond it (point on line "
        f"{int(lines[j])} at {x[j] / MM:.4g} mm), which a profile that must be a function of the "
        "lateral coordinate would lose; repair the step (delete the stray points, or re-measure)"
    )


def _reversal_msg(k: int, x, z, lines) -> str:
    return (
        f"the lateral coordinate is not monotonic at points {k} and {k + 1} (lines "
        f"{int(lines[k])}, {int(lines[k + 1])}): ({x[k] / MM:.6g}, {z[k] / MM:.6g}) mm then "
        f"({x[k + 1] / MM:.6g}, {z[k + 1] / MM:.6g}) mm, on a part of the profile flatter than "
        f"{math.degrees(STEEP_ANGLE):.0f} deg where it must be a function; sort the points or "
        "remove the stray ones"
    )


def _spline(x: np.ndarray, z: np.ndarray, smoothing: float | None, path: Path):
    if smoothing is not None:
        if not (math.isfinite(smoothing) and smoothing >= 0):
            raise _err(path, f"smoothing={smoothing!r} must be a noise level >= 0 [m]")
        us = UnivariateSpline(x, z, k=5, s=x.size * smoothing**2)
        n = max(int(math.ceil((x[-1] - x[0]) / FILE_GRID_STEP)), 8)
        xs = np.linspace(x[0], x[-1], n + 1)
        return hermite_uniform_spline(x[0], (x[-1] - x[0]) / n, us(xs), us(xs, 1), us(xs, 2))
    try:
        return fit_uniform_spline(x, z, h=FILE_GRID_STEP)
    except ValueError as e:  # the checks before should leave nothing: name the file regardless
        raise _err(path, f"the points do not make a spline ({e}); check the points") from None


def _orient(p: RawPoints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x, z, ln = p.x, p.z, p.lines
    if x[-1] < x[0]:
        x, z, ln = x[::-1], z[::-1], ln[::-1]
    return x, z, ln


# --------------------------------------------------------------------------------------------
# Wheels


def wheel_from_points(
    p: RawPoints, *, smoothing: float | None = None, name: str | None = None, source_extra: str = ""
) -> WheelProfile:
    """The wheel-profile pipeline (rules 2-7 of the module) on points ``(s, F)`` in metres."""
    _check_finite_and_units(p)
    _check_min_extent(p, MIN_WHEEL_EXTENT, "wheel profile (flange and tread)")
    notes = []
    x, z = p.x.copy(), p.z.copy()
    med = float(np.median(z))
    if med - z.min() > z.max() - med:  # the flange, the far extreme, is a minimum: z was down
        z = -z
        notes.append("vertical axis flipped (flange found as a minimum)")
    if x[int(np.argmax(z))] > np.median(x):
        x = -x
        notes.append("lateral axis flipped (flange found on the positive side)")
    q = RawPoints(x, z, p.lines, p.path, p.unit_flag, p.notes)
    x, z, ln = _orient(q)
    keep = _function_part(x, z, ln, p.path)
    back_s = _back_face(x, z)
    x, z, ln = x[keep], z[keep], ln[keep]
    k_tip = int(np.argmax(z))
    if k_tip <= 1 or not np.any(z[:k_tip] < z[k_tip] - 2 * MM):
        raise _err(
            p.path,
            f"the profile is too short to contain the flange: it ends on the flange side at "
            f"s = {x[0] / MM:.3f} mm (line {int(ln[0])}) while F is still rising; give the whole "
            "flange, down its back face",
        )
    if not (x[0] <= 0.0 <= x[-1]):
        shift = back_s + TAPE_CIRCLE_FROM_BACK
        x = x - shift
        back_s -= shift
        notes.append(f"tape circle put {TAPE_CIRCLE_FROM_BACK * 1e3:g} mm from the flange back")
    z = z - float(np.interp(0.0, x, z))
    if z[k_tip] < MIN_FLANGE_HEIGHT:
        raise _err(
            p.path,
            f"the flange is only {z[k_tip] / MM:.2f} mm above the tape circle (under "
            f"{MIN_FLANGE_HEIGHT / MM:g} mm): not a flanged wheel profile, or the tape circle "
            "(s = 0) is misplaced",
        )
    findings = _quality(x, z, ln, p, "s")
    sp = _spline(x, z, smoothing, p.path)
    tip_s = _spline_max(sp, float(x[max(k_tip - 1, 0)]), float(x[min(k_tip + 1, x.size - 1)]))
    src = str(p.path) + (f" ({'; '.join(notes)})" if notes else "") + source_extra
    return WheelProfile(
        name=name or p.path.stem,
        source=src,
        spline=sp,
        flange_back_s=back_s,
        flange_tip_s=tip_s,
        findings=findings,
    )


def _quality(x: np.ndarray, z: np.ndarray, ln: np.ndarray, p: RawPoints, coord: str):
    """The quality findings of the final points (warnings); errors raised together."""
    findings = check_points(x, z, ln, np.sort(p.lines), p.path, coord)
    errors = [f.message for f in findings if f.severity == "error"]
    if errors:
        more = f" ({len(errors) - 1} more such point(s): " + "; ".join(errors[1:4]) + ")" \
            if len(errors) > 1 else ""
        raise ProfileError(errors[0] + more)
    return tuple(findings)


def _spline_max(sp, a: float, b: float) -> float:
    """Lateral position [m] of the spline's maximum in [a, b] (the flange tip)."""
    xs = np.linspace(a, b, 401)
    f, f1, _ = sp.eval(xs)
    k = int(np.argmax(f))
    sign = np.sign(f1)
    # Refine on the sign change of F' next to the sampled maximum.
    for j in (k - 1, k):
        if 0 <= j < xs.size - 1 and sign[j] > 0 >= sign[j + 1]:
            return float(brentq(lambda s: float(sp.eval(s)[1]), xs[j], xs[j + 1], xtol=1e-14))
    return float(xs[k])


def _back_face(x: np.ndarray, z: np.ndarray) -> float:
    """``s`` [m] of the flange back face: where the back side of the flange turns vertical.

    If the three flange-side end points are steeper than BACK_FACE_STEEP, the circle through
    them (the back arc of the profile) gives the vertical tangent, i.e. the back-face plane
    (the Manchester S1002 file leaves out its last point, s = -70 mm, which this recovers);
    otherwise (a vertical back face drawn as points) the most flange-side point.
    """
    s_min = float(x.min())
    k = int(np.argmin(x))
    idx = [k, k + 1, k + 2] if k + 2 < x.size else [k - 2, k - 1, k]
    p = np.stack([x[idx], z[idx]], axis=1)
    seg = np.diff(p, axis=0)
    steep = np.all(np.abs(seg[:, 1]) > np.tan(BACK_FACE_STEEP) * np.abs(seg[:, 0]))
    if not steep:
        return s_min
    # Circumcentre of the three points.
    (ax, ay), (bx, by), (cx, cy) = p
    d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    if abs(d) < 1e-18:
        return s_min
    ux = (
        (ax**2 + ay**2) * (by - cy) + (bx**2 + by**2) * (cy - ay) + (cx**2 + cy**2) * (ay - by)
    ) / d
    uy = (
        (ax**2 + ay**2) * (cx - bx) + (bx**2 + by**2) * (ax - cx) + (cx**2 + cy**2) * (bx - ax)
    ) / d
    r = math.hypot(ax - ux, ay - uy)
    s_face = ux - r
    # Only an extrapolation by a little (the gap to a left-out end point) is trusted.
    return s_face if s_min - BACK_FACE_MAX_EXTRAPOLATION <= s_face <= s_min else s_min


# --------------------------------------------------------------------------------------------
# Rails


def _rotate(y: np.ndarray, z: np.ndarray, theta: float) -> tuple[np.ndarray, np.ndarray]:
    c, s = math.cos(theta), math.sin(theta)
    return y * c - z * s, y * s + z * c


def _depth_crossings(y: np.ndarray, z: np.ndarray, depth: float) -> tuple[float, float] | None:
    """Lateral positions where the head is ``depth`` below its top, gauge and field side."""
    k = int(np.argmax(z))
    level = z[k] - depth
    left = np.flatnonzero(z[: k + 1] < level)
    right = np.flatnonzero(z[k:] < level)
    if left.size == 0 or right.size == 0:
        return None
    a = int(left[-1])
    b = k + int(right[0])
    ya = np.interp(level, [z[a], z[a + 1]], [y[a], y[a + 1]])
    yb = np.interp(level, [z[b], z[b - 1]], [y[b], y[b - 1]])
    return float(ya), float(yb)


def estimate_inclination(y: np.ndarray, z: np.ndarray) -> float:
    """Inclination [rad] of a symmetric rail head drawn inclined: the tilt that makes it symmetric.

    The head is rotated back by ``θ`` (field side, ``+y``, down) and its asymmetry about the
    midpoint of the two sides 14 mm below the top is measured over the upper head; ``θ``
    minimises it. Positive: the field side is higher, the top normal tilts toward ``-y``.
    """

    def asym(theta: float) -> float:
        yr, zr = _rotate(y, z, -theta)
        cr = _depth_crossings(yr, zr, GAUGE_DEPTH)
        if cr is None:
            return 1.0
        c = 0.5 * (cr[0] + cr[1])
        half = 0.5 * (cr[1] - cr[0])
        t = np.linspace(0.0, 0.95 * half, 200)
        return float(np.mean((np.interp(c + t, yr, zr) - np.interp(c - t, yr, zr)) ** 2))

    res = minimize_scalar(
        asym, bounds=(-MAX_INCLINATION, MAX_INCLINATION), method="bounded", options={"xatol": 1e-7}
    )
    return float(res.x)


def rail_from_points(
    p: RawPoints, *, smoothing: float | None = None, name: str | None = None
) -> RailProfile:
    """The rail-profile pipeline (rules 2-7 of the module) on points ``(y, z)`` in metres."""
    _check_finite_and_units(p)
    _check_min_extent(p, MIN_RAIL_EXTENT, "rail head")
    notes = []
    x, z, ln = _orient(p)
    n = x.size
    mid = z[n // 3 : 2 * n // 3 + 1].mean() if n >= 3 else z.mean()
    if 0.5 * (z[0] + z[-1]) > mid:  # head found as a minimum: z was down
        z = -z
        notes.append("vertical axis flipped (head found as a minimum)")
    keep = _function_part(x, z, ln, p.path)
    x, z, ln = x[keep], z[keep], ln[keep]
    theta = estimate_inclination(x, z)
    removed = 0.0
    snapped = [t for t in STANDARD_INCLINATIONS if abs(abs(theta) - t) < INCLINATION_SNAP_TOL]
    if snapped:
        removed = math.copysign(snapped[0], theta)
    elif "inclined" in p.notes and abs(theta) > INCLINATION_SNAP_TOL:
        removed = theta
    if removed != 0.0:
        x, z = _rotate(x, z, -removed)
        notes.append(f"drawn inclined by {removed:.6f} rad: rotated upright")
        if removed < 0:  # field side was the lower one: the lateral axis pointed to the gauge
            x, z, ln = x[::-1] * -1.0, z[::-1], ln[::-1]
            removed = -removed
            notes.append("lateral axis flipped (the field side is the higher one once inclined)")
        if np.any(np.diff(x) <= 0):
            keep = _function_part(x, z, ln, p.path)
            x, z, ln = x[keep], z[keep], ln[keep]
    cr = _depth_crossings(x, z, GAUGE_DEPTH)
    if cr is None:
        raise _err(
            p.path,
            f"the rail profile is too short to contain the gauge point: it does not reach "
            f"{GAUGE_DEPTH / MM:g} mm below the top on both sides of the head (it spans "
            f"y = {x[0] / MM:.3f} .. {x[-1] / MM:.3f} mm, depth {(z.max() - z[0]) / MM:.2f} mm "
            f"and {(z.max() - z[-1]) / MM:.2f} mm at its ends); give the head down its faces",
        )
    x = x - 0.5 * (cr[0] + cr[1])
    z = z - z.max()
    findings = _quality(x, z, ln, p, "y")
    sp = _spline(x, z, smoothing, p.path)
    # The grid top may miss the true top by O(h^2 z''): put the spline's own maximum at z = 0.
    yy = np.linspace(sp.lo, sp.hi, 20 * sp.coeffs.shape[0] + 1)
    top = float(sp.eval(yy)[0].max())
    c = sp.coeffs.copy()
    c[:, 0] -= top
    sp = type(sp)(lo=sp.lo, h=sp.h, coeffs=c)
    src = str(p.path) + (f" ({'; '.join(notes)})" if notes else "")
    return RailProfile(name=name or p.path.stem, source=src, spline=sp, inclination_removed=removed,
                       findings=findings)


# --------------------------------------------------------------------------------------------
# Dispatch


def _read_points(path: Path, kind: str) -> RawPoints:
    suf = path.suffix.lower()
    if suf in (".csv", ".txt"):
        return parse_csv(path)
    if suf in (".prw", ".prr"):
        raw, keys = parse_simpack(path)
        t = keys.get("header.type", "").strip()
        want = "1" if kind == "wheel" else "0"
        if "header" not in keys:
            # No header block: the suffix is all there is to say what the profile is.
            other = "wheel" if suf == ".prw" else "rail"
            if other != kind:
                raise _err(
                    path,
                    f"the file has no header block (header.begin ... header.end with 'type = "
                    f"0' rail or '1' wheel) and its suffix {suf} is that of a {other} profile; "
                    f"it was given as a {kind} profile: give a {kind} profile file",
                )
        elif t in ("0", "1") and t != want:
            other = "wheel" if t == "1" else "rail"
            raise _err(
                path,
                f"header 'type = {t}' says this is a {other} profile; it was "
                f"given as a {kind} profile",
            )
        if kind == "rail":  # SIMPACK rail: z down
            raw = RawPoints(raw.x, -raw.z, raw.lines, raw.path, raw.unit_flag, raw.notes)
        return raw
    if suf in (".whl", ".ban"):
        raw, _ = parse_miniprof(path)
        if kind == "rail":  # MiniProf rail: X toward the gauge side, Y down
            return RawPoints(-raw.x, -raw.z, raw.lines, raw.path, raw.unit_flag, raw.notes)
        return RawPoints(raw.x, -raw.z, raw.lines, raw.path, raw.unit_flag, raw.notes)
    raise _err(
        path,
        f"unknown profile file type {suf!r}; use .csv, .prw/.prr (SIMPACK) or .whl/.ban (MiniProf)",
    )


def read_wheel_file(path: str | Path, *, smoothing: float | None = None) -> WheelProfile:
    """Read a wheel profile file (``.csv``, ``.prw``, ``.whl``); see the module docstring."""
    path = Path(path)
    return wheel_from_points(_read_points(path, "wheel"), smoothing=smoothing)


def read_rail_file(path: str | Path, *, smoothing: float | None = None) -> RailProfile:
    """Read a rail profile file (``.csv``, ``.prr``, ``.ban``); see the module docstring."""
    path = Path(path)
    return rail_from_points(_read_points(path, "rail"), smoothing=smoothing)
