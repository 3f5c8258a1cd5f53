"""Profile dataclasses, the profile error type and the inclination parser.

Conventions (docs/conventions.md, "Profiles"): a wheel profile is ``F(s)`` [m], the radial height
above the tape-circle radius versus the lateral coordinate ``s`` [m] from the tape circle, positive
toward the field side (the flange is at ``s < 0``), so the rolling radius is ``r = r0 + F(s)``.
A rail profile is ``z(y)`` [m], the height up from the top of the *upright* rail versus ``y`` [m]
from the head centreline, positive toward the field side (the gauge corner is at ``y < 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .quality import ProfileFinding
from .spline import UniformSpline

# Flange thickness is measured this far above the tape circle (EN 15313, UIC 510-2).
FLANGE_THICKNESS_HEIGHT = 0.010  # [m]


class ProfileError(ValueError):
    """Bad profile input: the message names the file, the line or point, what is wrong, the fix."""


@dataclass(frozen=True)
class WheelProfile:
    """A wheel profile ``F(s)`` in the field-side-positive convention.

    Attributes
    ----------
    name : str
        Short name ("S1002", "S1002-t31.5", "cone-1:40", a file stem).
    source : str
        The file path, or ``"built-in: <standard>"``.
    spline : UniformSpline
        ``F(s)`` [m] versus ``s`` [m]; rolling radius ``r = r0 + F(s)``.
    flange_back_s : float
        ``s`` [m] of the back face of the flange (S1002: -0.070). NaN for a profile without flange.
    flange_tip_s : float
        ``s`` [m] of the flange tip (S1002: -0.055); flange height = ``F(flange_tip_s)``. NaN for a
        profile without flange.
    findings : tuple of ProfileFinding
        Quality warnings (spikes, kinks) of a profile read from a file
        (:mod:`~wheelrail_mj.profiles.quality`); empty for built-ins and clean files.
    """

    name: str
    source: str
    spline: UniformSpline
    flange_back_s: float
    flange_tip_s: float
    findings: tuple[ProfileFinding, ...] = ()

    def eval(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``F, F', F''`` at ``s`` [m] (any shape); clamped to the spline domain."""
        return self.spline.eval(s)

    @property
    def domain(self) -> tuple[float, float]:
        return self.spline.domain

    @property
    def has_flange(self) -> bool:
        return math.isfinite(self.flange_tip_s)

    def flange_height(self) -> float:
        """``F`` at the flange tip [m] (S1002: 0.028)."""
        if not self.has_flange:
            raise ProfileError(f"wheel profile {self.name!r} ({self.source}) has no flange")
        return float(self.spline.eval(self.flange_tip_s)[0])

    def flange_thickness(self) -> float:
        """Flange thickness [m]: flange back face to flank, 10 mm above the tape circle.

        EN 15313 / UIC 510-2 measure it at ``F = 10 mm`` on the flank (between the flange tip and
        the tape circle), from the back face ``flange_back_s``. S1002: 0.0325.
        """
        if not self.has_flange:
            raise ProfileError(f"wheel profile {self.name!r} ({self.source}) has no flange")
        lo, hi = self.flange_tip_s, min(0.0, self.spline.hi)

        def g(s: float) -> float:
            return float(self.spline.eval(s)[0]) - FLANGE_THICKNESS_HEIGHT

        if g(lo) * g(hi) > 0:
            raise ProfileError(
                f"wheel profile {self.name!r} ({self.source}): F never reaches 10 mm on the flank "
                f"between the flange tip (s = {lo * 1e3:.3f} mm) and the tape circle; the flange "
                "is lower than 10 mm, so the flange thickness of EN 15313 is undefined"
            )
        s10 = brentq(g, lo, hi, xtol=1e-13)
        return float(s10 - self.flange_back_s)


@dataclass(frozen=True)
class RailProfile:
    """A rail profile ``z(y)`` of the upright rail, field-side-positive ``y``, ``z`` up, ``z(0)=0``.

    Attributes
    ----------
    name, source : str
        As for :class:`WheelProfile`.
    spline : UniformSpline
        ``z(y)`` [m] versus ``y`` [m].
    inclination_removed : float
        Inclination [rad] that was found in the source data (a rail file measured or drawn
        already inclined) and rotated out so the stored profile is upright. 0 for built-ins.
    findings : tuple of ProfileFinding
        As for :class:`WheelProfile`.
    """

    name: str
    source: str
    spline: UniformSpline
    inclination_removed: float = 0.0
    findings: tuple[ProfileFinding, ...] = ()

    def eval(self, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``z, z', z''`` at ``y`` [m] (any shape); clamped to the spline domain."""
        return self.spline.eval(y)

    @property
    def domain(self) -> tuple[float, float]:
        return self.spline.domain


@dataclass(frozen=True)
class PlacedRail:
    """A rail profile inclined and placed in the track frame {I} (docs/conventions.md).

    Attributes
    ----------
    surface : UniformSpline
        ``μ(u2)`` [m]: rail-surface height in {I} (y left, z up) versus the track lateral
        coordinate ``u2`` [m]; the highest point of the inclined head is at ``z = 0``.
        ``tan α = μ'(u2)`` (1.8).
    side : str
        "left" (``u2 > 0``) or "right".
    gauge_point_y : float
        ``u2`` [m] of the gauge point (``±gauge/2``).
    head_centre_y : float
        ``u2`` [m] of the head centreline point at the top of the upright profile's origin,
        i.e. where the profile's ``y = 0`` lands after inclination.
    inclination : float
        Inclination [rad]; the top normal tilts toward the track centre by this angle.
    """

    surface: UniformSpline
    side: str
    gauge_point_y: float
    head_centre_y: float
    inclination: float

    def eval(self, u2: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``μ, μ', μ''`` at ``u2`` [m]."""
        return self.surface.eval(u2)


def parse_inclination(text: str | float) -> float:
    """Rail inclination as an angle [rad].

    ``"1:40"`` or ``"1/40"`` -> ``atan(1/40)``; a bare number (``0.025`` or ``"0.025"``) is taken
    as radians; ``"0"`` is upright.

    Raises
    ------
    ProfileError
        If the text is none of these forms or the angle is not in [0, 0.2] rad.
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        t = str(text).strip()
        sep = ":" if ":" in t else ("/" if "/" in t else None)
        try:
            if sep is not None:
                a, b = (float(p) for p in t.split(sep))
                if b == 0:
                    raise ZeroDivisionError
                value = math.atan(a / b)
            else:
                value = float(t)
        except (ValueError, ZeroDivisionError):
            raise ProfileError(
                f"inclination {text!r} is not understood: write it as '1:40', '1/40', or an "
                "angle in radians such as '0.025'"
            ) from None
    if not math.isfinite(value) or not 0.0 <= value <= 0.2:
        raise ProfileError(
            f"inclination {text!r} = {value!r} rad is out of range [0, 0.2] rad; railway rails are "
            "inclined 0 (upright), 1:40 or 1:20 toward the track centre"
        )
    return value
