"""Built-in profiles other than S1002 and UIC60, and the name resolver of the loaders."""

from __future__ import annotations

import math
import re
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import s1002 as _s
from .spline import spline_from_derivatives
from .types import ProfileError, WheelProfile, parse_inclination

MM = 1e-3
CONE_GRID_STEP = 0.5 * MM  # a cone is a straight line: any grid reproduces it exactly
CYLINDER_GRID_STEP = _s.GRID_STEP


@lru_cache(maxsize=32)
def cone(
    conicity: float, *, half_width: float = 0.07, grid_step: float = CONE_GRID_STEP
) -> WheelProfile:
    """A pure cone without flange, ``F(s) = -conicity * s`` for ``|s| <= half_width``.

    For Klingel-motion tests: ``tan γ = conicity`` everywhere, so a wheelset on (idealised) knife
    edge rails has exactly the conicity ``λ = conicity``.

    Parameters
    ----------
    conicity : float
        Cone slope ``tan γ`` (1:40 -> 0.025), in [0, 0.5].
    half_width : float
        Half the lateral extent [m].
    """
    if not (math.isfinite(conicity) and 0.0 <= conicity <= 0.5):
        raise ProfileError(f"cone(conicity={conicity!r}): give a slope tan(gamma) in [0, 0.5]")
    if not (math.isfinite(half_width) and 0.005 <= half_width <= 0.2):
        raise ProfileError(f"cone(half_width={half_width!r}): give a half width in [0.005, 0.2] m")
    sp = spline_from_derivatives(
        lambda s: (-conicity * s, np.full_like(s, -conicity), np.zeros_like(s)),
        -half_width,
        half_width,
        grid_step,
    )
    return WheelProfile(
        name=f"cone-{conicity:g}",
        source=f"built-in: pure cone, conicity {conicity:g}",
        spline=sp,
        flange_back_s=math.nan,
        flange_tip_s=math.nan,
    )


# The S1002 throat arc D (concave R13, centre s = -26.210665 mm, F = 16.446 mm) has its lowest
# point, with zero slope, at s = -CD: the cylinder joins it there (C1).
_THROAT_S = -_s.CD
_THROAT_F = _s.AD - _s.BD


def _cylinder_mm(s_mm: np.ndarray) -> np.ndarray:
    return _cylinder_mm_derivatives(s_mm)[0]


def _cylinder_mm_derivatives(s_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(F, F', F'')`` [mm, -, 1/mm] of the cylinder: one-sided at the joins, like S1002."""
    s = np.asarray(s_mm, dtype=float)
    arc_d = _s._arc(s, _s.AD, _s.BD, _s.CD, -1.0)
    flange = _s.s1002_mm_derivatives(s)
    f, f1, f2 = (np.where(s >= _s.S_DE, arc_d[k], flange[k]) for k in range(3))
    tread = s >= _THROAT_S
    return np.where(tread, 0.0, f - _THROAT_F), np.where(tread, 0.0, f1), np.where(tread, 0.0, f2)


@lru_cache(maxsize=4)
def cylinder_with_flange(*, field_width: float = 0.060) -> WheelProfile:
    """Cylindrical tread (``F = 0``) with the S1002 flange (for the BAS 2000 guided by flanges).

    The flange is S1002's throat arc R13 (continued to its lowest point, ``s = -26.21 mm``, where
    it meets the cylinder with zero slope: C1), the 70 deg flank, the R20/R12 tip arcs and the
    back arc, all lowered by 3.446 mm (the height of the R13 arc's lowest point in S1002). So the
    flange height is 24.554 mm and the back face is at ``s = -70 mm`` as in S1002.

    Parameters
    ----------
    field_width : float
        Extent [m] of the cylindrical tread on the field side of the tape circle.
    """
    if not (math.isfinite(field_width) and 0.01 <= field_width <= 0.1):
        raise ProfileError(
            f"cylinder_with_flange(field_width={field_width!r}): give a width in [0.01, 0.1] m"
        )
    lo = _s._back_face_start_mm() * MM
    sp = spline_from_derivatives(_s._to_si(_cylinder_mm_derivatives), lo, field_width,
                                 CYLINDER_GRID_STEP)
    return WheelProfile(
        name="cylinder",
        source="built-in: cylindrical tread with the S1002 flange (lowered 3.446 mm)",
        spline=sp,
        flange_back_s=_s.S_BACK * MM,
        flange_tip_s=-_s.CG * MM,
    )


_S1002_RE = re.compile(r"^s1002(?:[-_ ]?(?:t|e)\s*(?P<e>\d+(?:\.\d+)?))?$")
_CONE_RE = re.compile(r"^cone[-_ :]?(?P<c>.+)$")


def builtin_wheel(name: str) -> WheelProfile | None:
    """The built-in wheel profile called ``name`` (case-insensitive), or None.

    Names: ``S1002``; ``S1002-t31.5`` / ``S1002-e31.5`` (flange thickness in mm); ``cone-1:40``,
    ``cone-1/20`` or ``cone-0.05`` (conicity as a ratio or a slope); ``cylinder``.
    """
    key = name.strip().lower()
    m = _S1002_RE.match(key)
    if m:
        e = m.group("e")
        return _s.s1002() if e is None else _s.s1002(float(e) * MM)
    if key in ("cylinder", "cylinder_with_flange", "cylinder-with-flange"):
        return cylinder_with_flange()
    m = _CONE_RE.match(key)
    if m:
        txt = m.group("c")
        if ":" in txt or "/" in txt:
            a, b = re.split("[:/]", txt)
            try:
                slope = float(a) / float(b)
            except (ValueError, ZeroDivisionError):
                raise ProfileError(
                    f"wheel profile {name!r}: conicity {txt!r} is not a ratio like 1:40"
                ) from None
        else:
            try:
                slope = float(txt)
            except ValueError:
                raise ProfileError(
                    f"wheel profile {name!r}: write a cone as 'cone-1:40' or 'cone-0.025'"
                ) from None
        return cone(slope)
    return None


# Measured example profiles shipped with the package (wheelrail_mj/data/profiles/README.md: the
# Manchester Contact Benchmark files, Apache-2.0): read through the file readers like a user's file.
DATA_PROFILES = Path(__file__).resolve().parents[1] / "data" / "profiles"
EXAMPLE_WHEEL_FILES = {"mbench_s1002": "MBench_S1002_v3.prw"}
EXAMPLE_RAIL_FILES = {
    "mbench_uic60": "MBench_UIC60_v3.prr",
    "mbench_uic60_ban": "MBench_UIC60_v3.ban",
}


def example_file(name: str, kind: str) -> Path | None:
    """The shipped example file called ``name`` (case-insensitive) for ``kind`` "wheel"/"rail"."""
    table = EXAMPLE_WHEEL_FILES if kind == "wheel" else EXAMPLE_RAIL_FILES
    key = name.strip().lower().replace("-", "_")
    return DATA_PROFILES / table[key] if key in table else None


BUILTIN_WHEELS = (
    "S1002",
    "S1002-t31.5",
    "S1002-t30.5",
    "S1002-t29.5",
    "S1002-t28.5",
    "cone-1:40",
    "cylinder",
    "MBench_S1002",
)
BUILTIN_RAILS = ("UIC60", "60E1", "MBench_UIC60", "MBench_UIC60_ban")
_ = parse_inclination  # re-exported through the package
