"""The UIC60 (60E1, EN 13674-1) rail head from its arcs, upright.

Source: ``tests/reference/uic60_60E1_head_arcs.csv`` (EN 13674-1 drawing values): crown R300,
then R80 and the R13 gauge corner, each tangent to the next, symmetric about the head centreline;
breakpoints at |y| = 10.228, 26.0265 and 36.0 mm (head width 72 mm). The values are copied here.

The profile stored is the head proper, ``|y| <= 36 mm``: the R13 corners end 14.30 mm below the
top, below the gauge point (14 mm, |y| = 35.981 mm), with slope 20 (87.15 deg). The 1:20 flanks
below them are left out: the R13 arc turns vertical 0.016 mm beyond its end, so the flank joins
it with a slope jump that a smooth spline could only follow by ringing, and no wheel touches it
(the S1002 flank is 70 deg; a flange contact sits on R13 above the gauge point).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .spline import spline_from_derivatives
from .types import RailProfile

MM = 1e-3

# Arc radii and centres [mm], centre z measured *down* from the top of rail (the CSV's sign).
R_CROWN, ZC_CROWN = 300.0, 300.0
R_80, YC_80, ZC_80 = 80.0, 7.500533, 80.127896
R_13, YC_13, ZC_13 = 13.0, 23.016030, 14.949147
Y_CROWN_END = 10.2280  # [mm] breakpoint crown / R80
Y_80_END = 26.02650  # [mm] breakpoint R80 / R13
HEAD_HALF_WIDTH = 36.0  # [mm]
GAUGE_POINT_ABS_Y = 35.981  # [mm], 14 mm below the top (reference README)

# Grid step of the spline [m]: the R13 corner (slope up to 20, curvature of z(y) up to 6e5 1/m
# near the ends) needs a finer grid than the wheel.
GRID_STEP = 0.02 * MM
ARC_Q_FLOOR = 1e-9  # [mm] floor of sqrt(r² - u²), only reached outside an arc's own section


def _si(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    z, z1, z2 = uic60_mm_derivatives(np.asarray(y) / MM)
    return z * MM, z1, z2 / MM


def uic60_mm(y_mm: np.ndarray) -> np.ndarray:
    """Upright UIC60 head height ``z(y)`` [mm] (z up, 0 at the top) at ``y`` [mm], |y| <= 36."""
    return uic60_mm_derivatives(y_mm)[0]


def uic60_mm_derivatives(y_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``z`` [mm], ``dz/dy`` [-] and ``d²z/dy²`` [1/mm] of the upright head at ``y`` [mm].

    Each arc ``z = -zc + sqrt(r² - (|y| - yc)²)`` gives ``dz/dy = -sign(y) (|y| - yc) / q`` and
    ``d²z/dy² = -r² / q³`` (``q`` the square root); at an arc joint the derivatives are those of
    the arc the point lies in (``|y| <= breakpoint`` belongs to the inner arc).
    """
    y = np.asarray(y_mm, dtype=float)
    a = np.abs(y)
    sgn = np.where(y < 0, -1.0, 1.0)
    out = []
    for r, yc, zc in ((R_CROWN, 0.0, ZC_CROWN), (R_80, YC_80, ZC_80), (R_13, YC_13, ZC_13)):
        u = a - yc
        # R13 ends 0.016 mm before its vertical tangent: q stays >= 0.6 mm on the domain.
        q = np.sqrt(np.maximum(r * r - u * u, ARC_Q_FLOOR**2))
        out.append((-zc + q, -sgn * u / q, -r * r / q**3))
    conds = [a <= Y_CROWN_END, a <= Y_80_END]
    return tuple(
        np.select(conds, [out[0][k], out[1][k]], default=out[2][k]) for k in range(3)
    )


@lru_cache(maxsize=1)
def uic60() -> RailProfile:
    """The upright UIC60 / 60E1 head, ``z(y)`` [m] for ``|y| <= 0.036`` m (see module docstring)."""
    spline = spline_from_derivatives(_si, -HEAD_HALF_WIDTH * MM, HEAD_HALF_WIDTH * MM, GRID_STEP)
    return RailProfile(
        name="UIC60",
        source="built-in: EN 13674-1 60E1 (UIC60) head arcs R300/R80/R13",
        spline=spline,
    )
