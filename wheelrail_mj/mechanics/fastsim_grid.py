"""FASTSIM's grid and parameters, shared by the readable model (``fastsim.py``) and the
compiled kernels (``kernels/``): the grid of Kalker's strips in scaled coordinates, its
pressure, area weights and slip-rotation integrals (the theory: ``fastsim.py``'s docstring).

Importing this module imports neither numba nor the kernels.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

#: Default elements per strip (nx) and strips (ny), with the "rotation" slip update: 0.3 % from
#: the converged FASTSIM force of the CONTACT check case and within 2 % of CONTACT's values and
#: the closed form (tests/test_fastsim.py); benchmarks/bench_fastsim.py weighs other grids.
NX_DEFAULT = 12
NY_DEFAULT = 10
BOUNDS = ("parabolic", "elliptic")
SCHEMES = ("strips", "grid")
SLIP_UPDATES = ("rotation", "projection")
TINY_TRACTION = 1.0e-30  # [Pa]: keeps g/|p| finite where p = 0
TINY_AXIS = 1.0e-30  # [m]




@dataclass(frozen=True)
class FastsimParams:
    """Grid and traction bound of FASTSIM.

    Attributes
    ----------
    nx : elements per strip (strips) or along x (grid), ≥ 1.
    ny : number of strips, ≥ 1.
    bound : ``"parabolic"`` (Kalker's FASTSIM) or ``"elliptic"`` (Hertzian pressure).
    scheme : ``"strips"`` or ``"grid"`` (see module docstring).
    slip : ``"rotation"`` (the exact direction update in the slip zone and element-mean
        bounds, default) or ``"projection"`` (Kalker's and CONTACT's scaling of the trial
        traction, centre bounds); see the module docstring.
    """

    nx: int = NX_DEFAULT
    ny: int = NY_DEFAULT
    bound: str = "parabolic"
    scheme: str = "strips"
    slip: str = "rotation"

    def __post_init__(self) -> None:
        if self.nx < 1 or self.ny < 1:
            raise ValueError(f"FastsimParams: nx, ny must be ≥ 1 (got {self.nx}, {self.ny})")
        if self.bound not in BOUNDS:
            raise ValueError(f"FastsimParams: bound must be one of {BOUNDS}, got {self.bound!r}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"FastsimParams: scheme must be one of {SCHEMES}, "
                             f"got {self.scheme!r}")
        if self.slip not in SLIP_UPDATES:
            raise ValueError(f"FastsimParams: slip must be one of {SLIP_UPDATES}, "
                             f"got {self.slip!r}")


@dataclass(frozen=True)
class Grid:
    """Scaled grid (x̂ = x/a, ŷ = y/b), arrays (nx, ny) in marching order."""

    x: np.ndarray        # element centres
    y: np.ndarray        # (ny,) strip centres
    step: np.ndarray     # marching step from the previous point, in units of a
    step_x: np.ndarray   # step × x̂ where the spin slip is evaluated for the step
    pz: np.ndarray       # normalised pressure: sum(pz * w) = 1; physical pz = N/(ab) * this
    weights: np.ndarray  # (nx, ny, 3): area weights w, w x̂, w ŷ (units of a b)
    rot: np.ndarray      # ∫ dx̂ / pz over the step, divided by the step; −1: no rotation


@functools.lru_cache(maxsize=32)
def grid(nx: int, ny: int, bound: str, scheme: str, slip: str = "rotation") -> Grid:
    y = -1.0 + (np.arange(ny) + 0.5) * (2.0 / ny)
    i = np.arange(nx)[:, None]
    half = np.sqrt(1.0 - y * y)[None, :]               # â(ŷ)
    if scheme == "strips":
        dx = 2.0 * half / nx
        x = half - (i + 0.5) * dx
        step = np.where(i == 0, 0.5 * dx, dx)
        x_mid = x + 0.5 * step
        # exact ∫ over the strip of (1 - ŷ²) dŷ, divided by its midpoint value
        y0, y1 = y - 1.0 / ny, y + 1.0 / ny
        exact = (y1 - y1**3 / 3.0) - (y0 - y0**3 / 3.0)
        w = np.broadcast_to(dx * (exact / (1.0 - y * y))[None, :], (nx, ny))
    else:
        dx = 2.0 / nx
        x = np.broadcast_to(1.0 - (i + 0.5) * dx, (nx, ny)).copy()
        step = np.full((nx, ny), dx)
        x_mid = x
        w = np.full((nx, ny), dx * 2.0 / ny)
    r2 = x * x + (y * y)[None, :]
    inside = np.maximum(1.0 - r2, 0.0)
    shape = inside if bound == "parabolic" else np.sqrt(inside)
    if scheme == "strips" and slip == "rotation":
        # the bound of each element is its exact mean over the element, not its centre value:
        # the elliptic bound's √ edges are then held to second order as well ("projection"
        # keeps Kalker's centre values)
        top, bottom = x + 0.5 * dx, x - 0.5 * dx
        shape = (shape_integral(top, half, bound) - shape_integral(bottom, half, bound)) / dx
    norm = np.sum(shape * w)
    pz = shape / norm
    weights = np.stack([w, w * x, w * y[None, :]], axis=-1)
    rot = np.full((nx, ny), -1.0)
    if slip == "rotation":
        # exact ∫ dx̂/shape from this element's point to the previous one (ĉ = â(ŷ)):
        # parabolic 1/(ĉ² − x̂²) → atanh(x̂/ĉ)/ĉ, elliptic 1/sqrt(ĉ² − x̂²) → asin(x̂/ĉ); only
        # between two points inside the ellipse (the first has no previous traction)
        prev = x + step
        ok = (np.abs(prev) < half) & (np.abs(x) < half) & (np.arange(nx)[:, None] > 0)
        u1 = np.clip(prev / half, -1.0, 1.0)
        u0 = np.clip(x / half, -1.0, 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            if bound == "parabolic":
                integral = (np.arctanh(u1) - np.arctanh(u0)) / half
            else:
                integral = np.arcsin(u1) - np.arcsin(u0)
            rot = np.where(ok, norm * integral / step, -1.0)
    return Grid(x=x, y=y, step=step, step_x=step * x_mid, pz=pz, weights=weights, rot=rot)


def shape_integral(x: np.ndarray, c: np.ndarray, bound: str) -> np.ndarray:
    """∫₀ˣ of the bound's shape along a strip of half-length ĉ: ĉ² − x̂² (parabolic) or
    √(ĉ² − x̂²) (elliptic), for |x̂| ≤ ĉ."""
    if bound == "parabolic":
        return c * c * x - x**3 / 3.0
    u = np.clip(x / c, -1.0, 1.0)
    return 0.5 * (x * np.sqrt(np.maximum(c * c - x * x, 0.0)) + c * c * np.arcsin(u))
