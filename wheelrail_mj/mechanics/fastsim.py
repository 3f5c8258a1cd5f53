"""FASTSIM: Kalker's simplified theory of rolling contact, batched over contacts.

Kalker (1982), "A fast algorithm for the simplified theory of rolling contact", VSD 11.
The surface displacement is u = L p with three flexibilities (Kalker's choice, which makes the
small-creepage limit equal to his linear theory):

    L1 = 8a / (3 G c11),   L2 = 8a / (3 G c22),   L3 = π a sqrt(a/b) / (4 G c23).

In steady rolling toward +T1 the material enters the ellipse at the leading edge x = a(y) and
leaves at x = -a(y). In adhesion the traction on the wheel grows along each strip y as

    ∂px/∂(-x) = -(ξx/L1 - ξsp y / L3),     ∂py/∂(-x) = -(ξy/L2 + ξsp x / L3),

from p = 0 at the leading edge, and wherever |p| exceeds the traction bound μ pz it is scaled
back onto it (slip, direction kept). pz is the parabolic bound 2N/(πab)(1 - x²/a² - y²/b²)
(Kalker's FASTSIM, default) or the Hertzian elliptic one 3N/(2πab) sqrt(1 - x²/a² - y²/b²); the
discrete pressure is normalised so that it sums to N exactly, so full sliding gives |F| = μN
on any grid. Forces on the wheel in {T}: Fx, Fy and the spin moment Mz about the centre.

Discretisations (``FastsimParams.scheme``), both in coordinates scaled by a and b, so one grid
serves every contact:

* ``"strips"`` (default, Kalker's): ny strips, each divided into nx equal elements between its
  own edges ±a(y); the traction is evaluated at element centres (marching from the leading edge
  half an element, then whole elements, with the spin term at the step midpoint: exact for
  adhesion). Strip weights are the exact integrals of a(y)² over each strip, so at small
  creepage Fx = -G ab c11 ξx and Fy = -G ab c22 ξy hold to rounding.
* ``"grid"``: CONTACT's uniform rectangular grid (nx × ny element centres over the bounding
  box, elements whose centre lies inside the ellipse, upwind step of one element starting
  from zero outside, rigid slip at the element centre; Vollebregt's implementation). It
  converges more slowly at the leading edge; it is kept for comparison with CONTACT.

The strip loop runs nx vector steps over (2, n, ny) arrays: the per-call cost grows with nx,
not with the number of contacts.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from wheelrail_mj.kernels import resolve_backend

#: Default elements per strip (nx) and strips (ny): within 2 % of the converged FASTSIM force
#: for the CONTACT check case (see tests/test_fastsim.py) at a cost of nx vector steps.
NX_DEFAULT = 12
NY_DEFAULT = 10
BOUNDS = ("parabolic", "elliptic")
SCHEMES = ("strips", "grid")
_TINY_TRACTION = 1.0e-30  # [Pa]: keeps g/|p| finite where p = 0
_TINY_AXIS = 1.0e-30  # [m]


@dataclass(frozen=True)
class FastsimParams:
    """Grid and traction bound of FASTSIM.

    Attributes
    ----------
    nx : elements per strip (strips) or along x (grid), ≥ 1.
    ny : number of strips, ≥ 1.
    bound : ``"parabolic"`` (Kalker's FASTSIM) or ``"elliptic"`` (Hertzian pressure).
    scheme : ``"strips"`` or ``"grid"`` (see module docstring).
    """

    nx: int = NX_DEFAULT
    ny: int = NY_DEFAULT
    bound: str = "parabolic"
    scheme: str = "strips"

    def __post_init__(self) -> None:
        if self.nx < 1 or self.ny < 1:
            raise ValueError(f"FastsimParams: nx, ny must be ≥ 1 (got {self.nx}, {self.ny})")
        if self.bound not in BOUNDS:
            raise ValueError(f"FastsimParams: bound must be one of {BOUNDS}, got {self.bound!r}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"FastsimParams: scheme must be one of {SCHEMES}, "
                             f"got {self.scheme!r}")


@dataclass(frozen=True)
class _Grid:
    """Scaled grid (x̂ = x/a, ŷ = y/b), arrays (nx, ny) in marching order."""

    x: np.ndarray        # element centres
    y: np.ndarray        # (ny,) strip centres
    step: np.ndarray     # marching step from the previous point, in units of a
    step_x: np.ndarray   # step × x̂ where the spin slip is evaluated for the step
    pz: np.ndarray       # normalised pressure: sum(pz * w) = 1; physical pz = N/(ab) * this
    weights: np.ndarray  # (nx, ny, 3): area weights w, w x̂, w ŷ (units of a b)


@functools.lru_cache(maxsize=32)
def _grid(nx: int, ny: int, bound: str, scheme: str) -> _Grid:
    y = -1.0 + (np.arange(ny) + 0.5) * (2.0 / ny)
    i = np.arange(nx)[:, None]
    if scheme == "strips":
        half = np.sqrt(1.0 - y * y)[None, :]           # â(ŷ)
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
    pz = shape / np.sum(shape * w)
    weights = np.stack([w, w * x, w * y[None, :]], axis=-1)
    return _Grid(x=x, y=y, step=step, step_x=step * x_mid, pz=pz, weights=weights)


def flexibilities(a: np.ndarray, b: np.ndarray, G: float, c11: np.ndarray, c22: np.ndarray,
                  c23: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kalker's flexibilities L1, L2, L3 [m/Pa] (a, b > 0)."""
    return (8.0 * a / (3.0 * G * c11), 8.0 * a / (3.0 * G * c22),
            np.pi * a * np.sqrt(a / b) / (4.0 * G * c23))


def fastsim(
    xi_x: np.ndarray,
    xi_y: np.ndarray,
    xi_sp: np.ndarray,
    normal_force: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    *,
    G: float,
    nu: Any,
    mu: Any,
    params: FastsimParams | None = None,
    _coefficients: Any = None,
    backend: str | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Creep forces by FASTSIM, n contacts at once.

    Parameters
    ----------
    xi_x, xi_y : (n,) creepages [-]; xi_sp : (n,) spin creepage [1/m].
    normal_force : (n,) N [N] (≤ 0: no force).
    a, b : (n,) semi-axes [m] (a along T1); zero: no contact.
    G : shear modulus [Pa]; nu : Poisson ratio (scalar or (n,)); mu : (n,) or scalar.
    params : grid and bound; None: ``FastsimParams()``.
    _coefficients : Kalker's (c11, c22, c23, c33) if already computed (internal).
    backend : ``"numba"`` (one compiled loop over contacts, strips and elements) or
        ``"numpy"`` (the vectorised strip loop below); None: the package default.

    Returns
    -------
    fx, fy [N], mz [N m], each (n,), on the wheel in {T}.
    """
    p = params or FastsimParams()
    grid = _grid(p.nx, p.ny, p.bound, p.scheme)
    # a vanished ellipse (a = b = 0) gets 1e-30 m axes: its forces scale with ab and vanish
    a_s = np.asarray(a, dtype=float) + _TINY_AXIS
    b_s = np.asarray(b, dtype=float) + _TINY_AXIS
    if _coefficients is None:
        from wheelrail_mj.mechanics.kalker import ellipse_coefficients as coefficients

        _coefficients = coefficients(a_s, b_s, nu)
    c11, c22, c23 = _coefficients[0], _coefficients[1], _coefficients[2]
    if resolve_backend(backend) == "numba":
        from wheelrail_mj.kernels.mechanics import fastsim_numba

        return fastsim_numba(xi_x, xi_y, xi_sp, normal_force, a, b, c11, c22, c23, G, mu, p)
    xi_x, xi_y, xi_sp, normal_force = (np.asarray(v, dtype=float)
                                       for v in (xi_x, xi_y, xi_sp, normal_force))
    n = a_s.shape[0]
    sab = np.sqrt(a_s * b_s)
    # traction increments per unit of scaled step (step × a), written with the flexibilities
    # folded in: a/L1 = 3 G c11 / 8, a/L2 = 3 G c22 / 8, a²/L3 = 4 G c23 sqrt(ab) / π;
    # rigid-slip terms: x: ξx/L1 - ξsp y/L3 (y = b ŷ), y: ξy/L2 + ξsp x/L3 (x = a x̂)
    kx = (0.375 * G) * c11 * xi_x
    ky = (0.375 * G) * c22 * xi_y
    ks = (4.0 * G / np.pi) * c23 * sab * xi_sp
    sx = kx[:, None] - (ks * (b_s / a_s))[:, None] * grid.y[None, :]        # (n, ny)
    inc = np.empty((p.nx, 2, n, p.ny))
    np.multiply(grid.step[:, None, :], sx[None], out=inc[:, 0])
    np.multiply(grid.step[:, None, :], ky[None, :, None], out=inc[:, 1])
    inc[:, 1] += grid.step_x[:, None, :] * ks[None, :, None]
    load = np.maximum(normal_force, 0.0) * mu / (a_s * b_s)
    g = grid.pz[:, None, :] * load[None, :, None]                           # (nx, n, ny)
    hist = np.empty((p.nx, 2, n, p.ny))
    t = np.zeros((2, n, p.ny))
    t0, t1 = t[0], t[1]
    m = np.empty((n, p.ny))
    for i in range(p.nx):  # sequential by nature: slip at i depends on the traction at i-1
        np.subtract(t, inc[i], out=t)
        np.hypot(t0, t1, out=m)
        m += _TINY_TRACTION
        np.divide(g[i], m, out=m)
        np.minimum(m, 1.0, out=m)
        np.multiply(t, m, out=t)
        hist[i] = t
    r = np.tensordot(hist, grid.weights, axes=([0, 3], [0, 1]))             # (2, n, 3)
    area = a_s * b_s
    return r[0, :, 0] * area, r[1, :, 0] * area, (r[1, :, 1] * a_s - r[0, :, 2] * b_s) * area
