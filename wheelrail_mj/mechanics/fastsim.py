"""FASTSIM: Kalker's simplified theory of rolling contact, batched over contacts.

Kalker (1982), "A fast algorithm for the simplified theory of rolling contact", VSD 11.
The surface displacement is u = L p with three flexibilities (Kalker's choice, which makes the
small-creepage limit equal to his linear theory):

    L1 = 8a / (3 G c11),   L2 = 8a / (3 G c22),   L3 = π a sqrt(a/b) / (4 G c23).

In steady rolling toward +T1 the material enters the ellipse at the leading edge x = a(y) and
leaves at x = -a(y). In adhesion the traction on the wheel grows along each strip y as

    ∂px/∂(-x) = -(ξx/L1 - ξsp y / L3),     ∂py/∂(-x) = -(ξy/L2 + ξsp x / L3),

from p = 0 at the leading edge, and wherever |p| would exceed the traction bound μ pz it stays
on the bound (slip). pz is the parabolic bound 2N/(πab)(1 - x²/a² - y²/b²) (Kalker's FASTSIM,
default) or the Hertzian elliptic one 3N/(2πab) sqrt(1 - x²/a² - y²/b²); the discrete pressure
is normalised so that it sums to N exactly, so full sliding gives |F| = μN on any grid. Forces
on the wheel in {T}: Fx, Fy and the spin moment Mz about the centre.

The slip zone (``FastsimParams.slip``). The march's continuum limit there keeps |p| = g = μ pz
and turns the direction e toward the rigid-slip increment v per unit length: e' = v⊥/g.

* ``"rotation"`` (default): over a step that starts and ends in slip, with v taken at the step's
  midpoint, that law is integrated exactly: the angle ψ from v to e obeys ψ' = −|v| sin ψ/g,
  so tan(ψ/2) decays by exp(−|v| ∫dx/g), the integral of the bound's reciprocal taken exactly
  over the step (:func:`_rotated`); and each element's bound is its exact mean over the
  element. The force then converges at second order in the element size (Mz too), where the
  projection converges at first order.
* ``"projection"``: Kalker's and CONTACT's update, the trial traction p + v h scaled back onto
  the bound, the bound at the element centre. Its first-order error rotates the slip-zone
  traction too little per step (the rotation is v⊥ h/|p + v h| instead of v⊥ h/g at the step's
  middle).

Both converge to the same FASTSIM solution. On the CONTACT check case (a = 8, b = 4 mm,
η = −6.25e-4, φ = 0.625 /m, parabolic bound) |Fy|/μFn is 0.6472 converged (2000 × 800 elements,
both updates); CONTACT's projection gives 0.6118 on 40 × 40 elements and 0.6359 on 200 × 200 (a
first-order sequence toward it: the 0.612 of Kalker's coarse grid is its discretisation
error, not the theory's value; the exact theory of the case is 0.6074). The default 12 × 10
strips give 0.6454 with the rotation, 0.6537 with the projection; over 126 contacts of
benchmarks/bench_fastsim.py (a/b 0.5 to 2, creepage and spin combinations, 0.2 to 4 μN) the
largest error of |F| falls from 22 % to 4.5 % (mean 1.3 % to 0.4 %); the compiled kernel costs
2 to 3.6 times as much (benchmarks/RESULTS.md), a whole step of a vehicle not measurably more.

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
  converges more slowly at the leading edge; it is kept for comparison with CONTACT (with
  ``slip="projection"`` it is CONTACT's algorithm).

The strip loop runs nx vector steps over (2, n, ny) arrays: the per-call cost grows with nx,
not with the number of contacts.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wheelrail_mj.kernels import resolve_backend
from wheelrail_mj.mechanics.fastsim_grid import (
    TINY_AXIS,
    TINY_TRACTION,
    FastsimParams,
)
from wheelrail_mj.mechanics.fastsim_grid import grid as scaled_grid

#: |t| ≥ (1 − this) g at the previous element: it was slipping (projection leaves |t| = g to
#: rounding, adhesion below it)
_ON_BOUND = 1.0e-9
#: increments |d| ≤ this |p| turn the traction by less than this: it keeps its direction (the
#: rotation formula needs d's direction)
_SMALL_TURN = 1.0e-12
#: cap of the slip-zone decay exponent (exp(300) is finite; beyond, the turn is complete)
_Z_MAX = 300.0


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
    G: Any,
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
    G : shear modulus [Pa] and nu : Poisson ratio, scalars or (n,) (per-contact G: numpy path);
        mu : (n,) or scalar.
    params : grid and bound; None: ``FastsimParams()``.
    _coefficients : Kalker's (c11, c22, c23, c33) if already computed (internal).
    backend : ``"numba"`` (one compiled loop over contacts, strips and elements) or
        ``"numpy"`` (the vectorised strip loop below); None: the package default.

    Returns
    -------
    fx, fy [N], mz [N m], each (n,), on the wheel in {T}.
    """
    p = params or FastsimParams()
    grid = scaled_grid(p.nx, p.ny, p.bound, p.scheme, p.slip)
    # a vanished ellipse (a = b = 0) gets 1e-30 m axes: its forces scale with ab and vanish
    a_s = np.asarray(a, dtype=float) + TINY_AXIS
    b_s = np.asarray(b, dtype=float) + TINY_AXIS
    if _coefficients is None:
        from wheelrail_mj.mechanics.kalker import ellipse_coefficients as coefficients

        _coefficients = coefficients(a_s, b_s, nu)
    c11, c22, c23 = _coefficients[0], _coefficients[1], _coefficients[2]
    if np.ndim(G) == 0 and resolve_backend(backend) == "numba":
        from wheelrail_mj.kernels.mechanics_twins import fastsim_numba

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
    rotate = p.slip == "rotation" and p.nx > 1
    if rotate:
        # per element, before the march: |d| of the rigid-slip increment d = −inc and the
        # decay exp(z), z = |d| ∫dx/g / step, of cot(ψ/2) (see _rotated)
        dn = np.hypot(inc[:, 0], inc[:, 1])
        rot = np.maximum(grid.rot, 0.0)[:, None, :]  # −1 (no turn there): any finite value
        z = dn * (rot * (1.0 / (load + TINY_TRACTION))[None, :, None])
        decay = np.exp(np.minimum(z, _Z_MAX))
        can_turn = (grid.rot >= 0.0)[:, None, :]
        on_bound_g = (1.0 - _ON_BOUND) * g
        pn = np.empty((n, p.ny))
    for i in range(p.nx):  # sequential by nature: slip at i depends on the traction at i-1
        turn = rotate and i > 0
        if turn:
            np.hypot(t0, t1, out=pn)
            t_prev = t.copy()
        np.subtract(t, inc[i], out=t)
        np.hypot(t0, t1, out=m)
        m += TINY_TRACTION
        if turn:
            # slipping here and at the previous element: the exact slip-zone direction
            use = (m > g[i]) & (pn >= on_bound_g[i - 1]) & can_turn[i] & (
                dn[i] > _SMALL_TURN * pn)
        np.divide(g[i], m, out=m)
        np.minimum(m, 1.0, out=m)
        np.multiply(t, m, out=t)
        if turn and use.any():
            n0, n1 = _rotated(t_prev[0], t_prev[1], pn, -inc[i, 0], -inc[i, 1], dn[i],
                              decay[i], g[i])
            np.copyto(t0, n0, where=use)
            np.copyto(t1, n1, where=use)
        hist[i] = t
    r = np.tensordot(hist, grid.weights, axes=([0, 3], [0, 1]))             # (2, n, 3)
    area = a_s * b_s
    return r[0, :, 0] * area, r[1, :, 0] * area, (r[1, :, 1] * a_s - r[0, :, 2] * b_s) * area


def _rotated(p0: np.ndarray, p1: np.ndarray, pn: np.ndarray, d0: np.ndarray, d1: np.ndarray,
             dn: np.ndarray, decay: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Traction at the end of a step travelled in slip: magnitude g, the direction of the
    previous traction p (|p| = pn) turned toward the rigid-slip increment d (|d| = dn).

    In the slip zone the march's continuum limit is e' = v⊥/g with v the rigid-slip increment
    per unit length (the traction stays on the bound g and turns toward v); for v constant over
    the step (taken at the step's midpoint) the angle ψ from d to e obeys ψ' = −|v| sin ψ / g,
    so tan(ψ/2) decays by 1/``decay``, decay = exp(z), z = |v| ∫ dx/g over the step (∫ exact,
    fastsim_grid.grid; z capped at _Z_MAX, where the direction has long reached d's). With
    q = tan(ψ₁/2) the new direction is d̂ (1 + iq)²/(1 + q²) in complex form;
    tan(ψ/2) = (d × p)/(|d||p| + d·p) where d·p ≥ 0, else k = cot(ψ/2) = (d × p)/(|d||p| − d·p)
    is carried (d̂ (k + i)²/(1 + k²)): |q|, |k| ≤ 1, nothing overflows
    and ψ = π stays π. Two divisions and one exp per element."""
    dot = d0 * p0 + d1 * p1
    cross = d0 * p1 - d1 * p0
    norm = dn * pn
    front = dot >= 0.0
    k = cross * decay / np.where(front, 1.0, norm - dot + TINY_TRACTION)
    q = np.where(front, cross / ((norm + dot + TINY_TRACTION) * decay),
                 np.where(np.abs(k) >= 1.0, 1.0 / np.where(k == 0.0, 1.0, k), 0.0))
    h_form = front | (np.abs(k) >= 1.0)
    u = np.where(h_form, q, k)
    uu = u * u
    w0 = np.where(h_form, 1.0 - uu, uu - 1.0)
    w1 = 2.0 * u
    sc = g / ((dn + TINY_TRACTION) * (1.0 + uu))
    return sc * (d0 * w0 - d1 * w1), sc * (d1 * w0 + d0 * w1)


