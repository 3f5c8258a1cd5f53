"""Wheel and rail profiles: built-ins (S1002, UIC60, cones), readers, placement on the track.

Every profile ends as a :class:`~wheelrail_mj.profiles.spline.UniformSpline` in SI units, in the
field-side-positive conventions of docs/conventions.md ("Profiles"):

* wheel: ``F(s)``, ``s`` from the tape circle toward the field side, ``r = r0 + F(s)``;
* rail: ``z(y)`` of the upright head, ``y`` from the centreline toward the field side, ``z`` up.

:func:`place_wheel` gives the seed's ``ρ(w)`` (1.3) and :func:`place_rail` the rail surface
``μ(u2)`` (1.8) in the track frame, inclined and gauged.
"""

from __future__ import annotations

from .builtin import BUILTIN_RAILS, BUILTIN_WHEELS, cone, cylinder_with_flange
from .loaders import load_rail_profile, load_wheel_profile
from .placement import place_rail, place_wheel
from .quality import ProfileFinding, ProfileQualityWarning
from .s1002 import s1002
from .spline import SplineBank, UniformSpline, fit_uniform_spline, spline_from_function
from .types import PlacedRail, ProfileError, RailProfile, WheelProfile, parse_inclination
from .uic60 import uic60

__all__ = [
    "BUILTIN_RAILS",
    "BUILTIN_WHEELS",
    "PlacedRail",
    "ProfileError",
    "ProfileFinding",
    "ProfileQualityWarning",
    "RailProfile",
    "SplineBank",
    "UniformSpline",
    "WheelProfile",
    "cone",
    "cylinder_with_flange",
    "fit_uniform_spline",
    "load_rail_profile",
    "load_wheel_profile",
    "parse_inclination",
    "place_rail",
    "place_wheel",
    "s1002",
    "spline_from_function",
    "uic60",
]
