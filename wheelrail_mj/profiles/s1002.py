"""The S1002 wheel profile (EN 13715 / UIC 510-2) from its analytic definition.

Source of the coefficients: ``tests/reference/s1002_sections.csv`` (the DLR/Netter description
of the standard: eight sections A-H, ``s`` and ``F`` in mm, ``s`` from the tape circle positive
toward the field side, ``F`` up). Copied here as module constants.

Flange-thickness variants (EN 13715 lists S1002 with flange thicknesses 32.5, 31.5, 30.5, 29.5
and 28.5 mm): the standard obtains them by moving the flange laterally with respect to the tread,
the inner face of the wheel (flange back) keeping its distance of 70 mm to the tape circle. What is
implemented here (our reading of that rule, stated so it can be checked):

* the tread (sections A, B, ``s >= -26 mm``) is unchanged;
* the flange (sections C-H, ``s < -26 mm``) is translated toward the back by ``d`` and joined to
  the tread by a straight piece tangent at ``s = -26 mm`` (so the profile stays C1); the join
  raises the translated flange by ``-F'(-26 mm) d`` (about 0.13 d);
* the back face is the inner face plane ``s = -70 mm``: whatever the translation pushes beyond it
  is cut off, so ``flange_back_s`` stays -70 mm;
* ``d`` is solved so that the flange thickness (10 mm above the tape circle, EN 15313) is exactly
  the one asked for (``d`` is close to ``32.5 mm - e``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from .spline import UniformSpline, spline_from_derivatives
from .types import FLANGE_THICKNESS_HEIGHT, ProfileError, WheelProfile

MM = 1e-3

# Section breakpoints [mm] (s1002_sections.csv), from the field side to the flange back.
S_AB = 32.15796
S_BC = -26.0
S_CD = -35.0
S_DE = -38.426669071
S_EF = -39.764473993
S_FG = -49.662510381
S_GH = -62.764705882
S_BACK = -70.0
S_TIP = -55.0
S_FIELD = 60.0

# Section A: F = AA - BA s
AA, BA = 1.364323640, 1.0 / 15.0
# Section B: F = AB - BB s + CB s^2 - DB s^3 + EB s^4 - FB s^5 + GB s^6 - HB s^7 + IB s^8
B_COEFFS = (
    0.0,
    -3.358537058e-02,
    1.565681624e-03,
    -2.810427944e-05,
    5.844240864e-08,
    -1.562379023e-08,
    5.309217349e-15,
    -5.957839843e-12,
    2.646656573e-13,
)
# Section C: F = -AC - BC s - CC s^2 - DC s^3 - EC s^4 - FC s^5 - GC s^6 - HC s^7
C_COEFFS = tuple(
    -c
    for c in (
        4.320221063e03,
        1.038384026e03,
        1.065501873e02,
        6.051367875,
        2.054332446e-01,
        4.169739389e-03,
        4.687195829e-05,
        2.252755540e-07,
    )
)
# Section D: concave arc R13: F = AD - sqrt(BD^2 - (s + CD)^2)
AD, BD, CD = 16.446, 13.0, 26.210665
# Section E: flank line, 70 deg: F = -AE - BE s
AE, BE = 93.576667419, 2.747477419
# Sections F, G, H: convex arcs F = A + sqrt(B^2 - (s + C)^2)
AF, BF, CF = 8.834924130, 20.0, 58.558326413
AG, BG, CG = 16.0, 12.0, 55.0
AH, BH, CH = 9.519259302, 20.5, 49.5

NOMINAL_FLANGE_THICKNESS = 0.0325  # [m], EN 13715 S1002 "e32.5"
FLANGE_VARIANTS = (0.0325, 0.0315, 0.0305, 0.0295, 0.0285)  # [m], EN 13715

# Uniform grid step of the spline. The quintic Hermite pieces take (F, F', F'') of the analytic
# sections at the nodes; with h = 0.04 mm they reproduce the profile to < 1e-7 m, the worst being
# the interval that straddles the D/E curvature jump (1.92 /mm): 0.01728 J h^2 = 5e-8 m
# (spline.HERMITE_JUMP_VALUE; tests/test_profiles.py, tests/test_spline.py check it).
GRID_STEP = 0.04 * MM
# The back face (arc H) becomes vertical at s = -70 mm, where F(s) has a square-root singularity
# that no polynomial spline follows. The spline domain starts where the back face is this steep;
# the back face proper (s = -70 mm) is still reported as ``flange_back_s``.
BACK_FACE_MAX_ANGLE_DEG = 80.0
# Floor of sqrt(r² - u²) [mm] in the arc derivatives, only reached outside an arc's own section.
ARC_Q_FLOOR = 1e-12


def s1002_mm(s_mm: np.ndarray) -> np.ndarray:
    """Analytic S1002 ``F(s)`` [mm] at ``s`` [mm] (any shape), sections A-H of the standard.

    Outside ``[-70, 60]`` the end sections are continued (A as a line; H clipped to its centre).
    """
    return s1002_mm_derivatives(s_mm)[0]


def _arc(s: np.ndarray, a: float, r: float, c: float, sign: float):
    """``F = a + sign sqrt(r² - (s + c)²)`` [mm] and its two derivatives (sign -1: concave)."""
    u = s + c
    q = np.sqrt(np.maximum(r * r - u * u, 0.0))
    # Beyond the arc's vertical tangent (q = 0) the section is never selected; keep it finite.
    qs = np.maximum(q, ARC_Q_FLOOR)
    return a + sign * q, -sign * u / qs, -sign * r * r / qs**3


def s1002_mm_derivatives(s_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Analytic S1002 ``F`` [mm], ``dF/ds`` [-] and ``d²F/ds²`` [1/mm] at ``s`` [mm] (any shape).

    Each point takes the derivatives of the section it lies in (``s >= breakpoint`` belongs to
    the section on the field side), so at a breakpoint they are one-sided.
    """
    s = np.asarray(s_mm, dtype=float)
    poly = np.polynomial.polynomial
    one = np.ones_like(s)
    sec_a = (AA - BA * s, -BA * one, 0.0 * one)
    sec_b = tuple(poly.polyval(s, poly.polyder(B_COEFFS, k)) for k in range(3))
    sec_c = tuple(poly.polyval(s, poly.polyder(C_COEFFS, k)) for k in range(3))
    sec_d = _arc(s, AD, BD, CD, -1.0)
    sec_e = (-AE - BE * s, -BE * one, 0.0 * one)
    sec_f = _arc(s, AF, BF, CF, 1.0)
    sec_g = _arc(s, AG, BG, CG, 1.0)
    sec_h = _arc(s, AH, BH, CH, 1.0)
    conds = [s >= S_AB, s >= S_BC, s >= S_CD, s >= S_DE, s >= S_EF, s >= S_FG, s >= S_GH]
    secs = (sec_a, sec_b, sec_c, sec_d, sec_e, sec_f, sec_g)
    return tuple(
        np.select(conds, [sec[k] for sec in secs], default=sec_h[k]) for k in range(3)
    )


def _back_face_start_mm() -> float:
    """``s`` [mm] on arc H where the slope reaches BACK_FACE_MAX_ANGLE_DEG."""
    ang = np.radians(BACK_FACE_MAX_ANGLE_DEG)
    return -CH - BH * np.sin(ang)


def _variant_mm(shift_mm: float):
    """``F(s)`` [mm] of S1002 with the flange moved toward the back by ``shift_mm`` (see module)."""
    f3 = _variant_mm_derivatives(shift_mm)
    return lambda s_mm: f3(s_mm)[0]


def _variant_mm_derivatives(shift_mm: float):
    """``(F, F', F'')`` [mm, -, 1/mm] of the variant of :func:`_variant_mm` (one-sided at joins)."""
    poly = np.polynomial.polynomial
    slope_bc = float(poly.polyval(S_BC, poly.polyder(B_COEFFS)))
    f_bc = float(s1002_mm(S_BC))

    def f3(s_mm: np.ndarray):
        s = np.asarray(s_mm, dtype=float)
        tread = s1002_mm_derivatives(s)
        flange = s1002_mm_derivatives(s + shift_mm)
        bridge = (f_bc + slope_bc * (s - S_BC), slope_bc + 0.0 * s, 0.0 * s)
        flange = (flange[0] - slope_bc * shift_mm, flange[1], flange[2])
        return tuple(
            np.where(s >= S_BC, tread[k], np.where(s >= S_BC - shift_mm, bridge[k], flange[k]))
            for k in range(3)
        )

    return f3


def _thickness_mm(f) -> float:
    s10 = brentq(lambda s: float(f(s)) - FLANGE_THICKNESS_HEIGHT / MM, S_TIP - 10.0, S_BC)
    return s10 - S_BACK


@lru_cache(maxsize=16)
def s1002(flange_thickness: float = NOMINAL_FLANGE_THICKNESS) -> WheelProfile:
    """The S1002 wheel profile as a :class:`WheelProfile` (SI), optionally a thinner-flange variant.

    Parameters
    ----------
    flange_thickness : float
        Flange thickness [m] measured 10 mm above the tape circle; 0.0325 is the nominal S1002.
        EN 13715 variants: 0.0315, 0.0305, 0.0295, 0.0285; any value in [0.0280, 0.0325] is built
        by the rule of the module docstring.

    Returns
    -------
    WheelProfile
        ``F(s)`` on ``s`` in about [-0.0697, 0.060] m (the back face beyond 80 deg is left out),
        ``flange_back_s = -0.070``, ``flange_tip_s`` = -0.055 for the nominal profile.
    """
    e_mm = float(flange_thickness) / MM
    if not 28.0 - 1e-9 <= e_mm <= 32.5 + 1e-9:
        raise ProfileError(
            f"s1002(flange_thickness={flange_thickness!r}): the S1002 variants of EN 13715 have "
            "flange thicknesses from 0.0285 to 0.0325 m; pass a value in [0.028, 0.0325] m"
        )
    if abs(e_mm - 32.5) < 1e-9:
        shift = 0.0
        f3_mm = s1002_mm_derivatives
        name = "S1002"
    else:
        shift = brentq(lambda d: _thickness_mm(_variant_mm(d)) - e_mm, 0.0, 8.0, xtol=1e-12)
        f3_mm = _variant_mm_derivatives(shift)
        name = f"S1002-t{e_mm:g}"
    lo_mm = _back_face_start_mm() if shift < BH * (1 - np.sin(np.radians(80.0))) else S_BACK
    spline = spline_from_derivatives(_to_si(f3_mm), lo_mm * MM, S_FIELD * MM, GRID_STEP)
    return WheelProfile(
        name=name,
        source=f"built-in: EN 13715 S1002 (analytic sections A-H), flange thickness {e_mm:g} mm",
        spline=spline,
        flange_back_s=S_BACK * MM,
        flange_tip_s=(S_TIP - shift) * MM,
    )


def _to_si(f3_mm):
    """``(F, F', F'')`` of an mm-based definition as a function of ``s`` [m] in SI units."""

    def f3(s: np.ndarray):
        f, f1, f2 = f3_mm(np.asarray(s) / MM)
        return f * MM, f1, f2 / MM

    return f3


def s1002_spline_error(profile: WheelProfile, n: int = 20001) -> float:
    """Max |spline - analytic| [m] of a nominal S1002 profile on a fine grid (for tests, docs)."""
    sp: UniformSpline = profile.spline
    s = np.linspace(sp.lo, sp.hi, n)
    return float(np.max(np.abs(sp.eval(s)[0] - s1002_mm(s / MM) * MM)))
