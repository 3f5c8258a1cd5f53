"""Kalker's creepage coefficients c11, c22, c23, c33 over a/b and ν (linear theory, (1.30)).

Data: Kalker (1990) Table E.3 (``kalker_table.py``), a/b = 0.1 … 10, ν = 0, 0.25, 0.5.

Interpolation
-------------
* in ν: on 1/c, the quadratic through ν = 0, 0.25, 0.5 (as recommended with the table,
  ``tests/reference/README.md``);
* in a/b: a not-a-knot cubic spline of log c against log(a/b) through the 19 table rows, so the
  nodes are reproduced exactly and the curve is C² between them.

Outside the table (slender ellipses) the coefficient at the table edge is continued with the
shape of Kalker's slender-ellipse asymptotes (Kalker 1967 thesis; 1990, App. E), scaled so that
it is continuous at the edge (the asymptotes themselves are only reached slowly, through log
terms):

* a/b → 0 (g = a/b): c11 → π²/(4(1-ν)), c22 → π²/4 (constants), c23 ∝ √g, c33 ∝ 1/g
  (c33 → π²/(16(1-ν) g): independent strips, see below);
* b/a → 0 (g = b/a, Λ = ln(16/g²)): c11 ∝ [1 + (3 - ln 4)/(Λ - 2ν)] / (g (Λ - 2ν)),
  c22 ∝ [1 + (1-ν)(3 - ln 4)/D] / (g D) with D = (1-ν)Λ + 2ν,
  c23 ∝ 1 / (g^{3/2} [(1-ν)(Λ - 2) + 2ν]), c33 → a finite limit (held at the edge value).

The ratio is clamped to [A_OVER_B_MIN, A_OVER_B_MAX]; non-positive or non-finite a/b and ν
outside [0, 0.5] raise ValueError.

Verification of c33 (the reference file marks it an unverified transcription)
---------------------------------------------------------------------------------
1. Strip theory for a/b → 0: a thin strip at lateral y, of half-length a(y) = a sqrt(1-y²/b²),
   carries the longitudinal force q = κ G a(y) ξ per unit length with κ = 2 c11/π (so that
   ∫q dy = G a b c11 ξ). Spin φ gives the strip creepage -φ y, hence
   Mz = -∫ y q dy = -κ G a φ π b³/8, i.e. c33 = π²/(16 (1-ν)) · b/a. The table's a/b = 0.1 row
   (6.42, 8.28, 11.7) is within 4 %, 1 %, 5 % of that (6.17, 8.22, 12.3) and its a/b = 0.2 row
   within 12 %: the expected slow approach; the 1/(a/b) trend holds over the whole left half.
2. Circular contact: c33(a/b = 1) = 1.21, 1.19, 1.16 for ν = 0, 0.25, 0.5; the value 1.19 at
   ν = 0.25 is the one usually quoted with Kalker's circle (e.g. Kalker 1967, Garg & Dukkipati
   1984 tables). c33 at a/b = 1 is the only row where c33 is nearly independent of ν, as it is
   in Kalker's circular values.
3. Monotonic: c33 decreases with a/b for every ν, smoothly in log-log (no transcription jump:
   the second differences in log c33 are all small, checked in tests/test_kalker.py).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from wheelrail_mj.mechanics import kalker_table as _tab

#: Range of a/b represented; more slender ellipses are clamped to it.
A_OVER_B_MIN = 1.0e-3
A_OVER_B_MAX = 1.0e3
#: Nodes of the fast lookup table (uniform in log(a/b) over the clamped range).
_FAST_NODES = 8001

_NU = np.asarray(_tab.NU_NODES)
_G = np.asarray(_tab.A_OVER_B, dtype=float)
_LOG_G = np.log(_G)
# (row, ν column, coefficient)
_C = np.stack([np.asarray(c, dtype=float) for c in (_tab.C11, _tab.C22, _tab.C23, _tab.C33)],
              axis=-1)
# one spline per ν column: log c (4 coefficients) against log(a/b)
_SPLINES = [CubicSpline(_LOG_G, np.log(_C[:, j, :]), axis=0) for j in range(_NU.size)]
_LN4 = np.log(4.0)


def _lagrange_nu(nu: np.ndarray) -> np.ndarray:
    """(..., 3) weights of the quadratic through ν = 0, 0.25, 0.5."""
    x0, x1, x2 = _NU
    nu = nu[..., None]
    w0 = (nu - x1) * (nu - x2) / ((x0 - x1) * (x0 - x2))
    w1 = (nu - x0) * (nu - x2) / ((x1 - x0) * (x1 - x2))
    w2 = (nu - x0) * (nu - x1) / ((x2 - x0) * (x2 - x1))
    return np.concatenate([w0, w1, w2], axis=-1)


def _asymptotic_shape(g: np.ndarray, nu: np.ndarray, slender_lateral: bool) -> np.ndarray:
    """(n, 4) functional shape of the slender asymptotes (only ratios of it are used).

    ``slender_lateral``: False for a/b → 0 with g = a/b; True for b/a → 0 with g = b/a.
    """
    one = np.ones_like(g)
    if not slender_lateral:
        return np.stack([one, one, np.sqrt(g), 1.0 / g], axis=-1)
    lam = np.log(16.0 / (g * g))
    d11 = lam - 2.0 * nu
    d22 = (1.0 - nu) * lam + 2.0 * nu
    d23 = (1.0 - nu) * (lam - 2.0) + 2.0 * nu
    c11 = (1.0 + (3.0 - _LN4) / d11) / (g * d11)
    c22 = (1.0 + (1.0 - nu) * (3.0 - _LN4) / d22) / (g * d22)
    c23 = 1.0 / (g**1.5 * d23)
    return np.stack([c11, c22, c23, one], axis=-1)


def check_arguments(a_over_b: np.ndarray, nu: np.ndarray) -> None:
    """Raise ValueError naming the argument where a/b is not finite and > 0 or ν not in
    [0, 0.5]."""
    if not (np.isfinite(a_over_b).all() and (a_over_b > 0).all()):
        raise ValueError("kalker_coefficients: argument 'a_over_b' must be finite and > 0 "
                         f"(got min {np.min(a_over_b)!r}); a zero or NaN semi-axis ratio means "
                         "the Hertz ellipse upstream was not computed")
    if not (np.isfinite(nu).all() and (nu >= 0).all() and (nu <= 0.5).all()):
        raise ValueError("kalker_coefficients: argument 'nu' (Poisson ratio) must lie in "
                         "[0, 0.5]")


def _exact(a_over_b: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """(n, 4) coefficients, evaluated through the splines (reference path)."""
    g = np.clip(a_over_b, A_OVER_B_MIN, A_OVER_B_MAX)
    s = np.clip(np.log(g), _LOG_G[0], _LOG_G[-1])
    inv = np.stack([np.exp(-sp(s)) for sp in _SPLINES], axis=-1)  # (n, 4, 3) of 1/c
    c = 1.0 / np.einsum("nkj,nj->nk", inv, _lagrange_nu(nu))
    low = g < _G[0]
    high = g > _G[-1]
    if low.any():
        ratio = _asymptotic_shape(g, nu, False) / _asymptotic_shape(
            np.full_like(g, _G[0]), nu, False)
        c = np.where(low[:, None], c * ratio, c)
    if high.any():
        ratio = _asymptotic_shape(1.0 / g, nu, True) / _asymptotic_shape(
            np.full_like(g, 1.0 / _G[-1]), nu, True)
        c = np.where(high[:, None], c * ratio, c)
    return c


def kalker_coefficients(
    a_over_b: np.ndarray | float, nu: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Kalker's creepage coefficients c11, c22, c23, c33 [-].

    Parameters
    ----------
    a_over_b : (n,) semi-axis ratio, a along the rolling direction (T1), b lateral (T2).
    nu : scalar or (n,) Poisson ratio in [0, 0.5] (the combined one for dissimilar bodies).

    Returns
    -------
    (c11, c22, c23, c33), each (n,).
    """
    g = np.atleast_1d(np.asarray(a_over_b, dtype=float))
    nu_arr = np.broadcast_to(np.asarray(nu, dtype=float), g.shape)
    check_arguments(g, nu_arr)
    c = _exact(g, nu_arr)
    return c[:, 0], c[:, 1], c[:, 2], c[:, 3]


@functools.lru_cache(maxsize=16)
def fast_table(nu: float) -> tuple[np.ndarray, np.ndarray]:
    """Node values (_FAST_NODES, 4) on a uniform grid of log(a/b) for one ν, and the
    forward differences (same shape; last row repeated) for linear interpolation."""
    s = np.linspace(np.log(A_OVER_B_MIN), np.log(A_OVER_B_MAX), _FAST_NODES)
    table = _exact(np.exp(s), np.full(s.shape, nu))
    diff = np.empty_like(table)
    diff[:-1] = table[1:] - table[:-1]
    diff[-1] = diff[-2]
    return table, diff


#: The fast table's grid: node x = (log(a/b) − FAST_S0) · FAST_INV_DS, clamped to
#: [0, FAST_X_MAX] (the compiled kernel reads the same three constants).
FAST_S0 = float(np.log(A_OVER_B_MIN))
FAST_INV_DS = (_FAST_NODES - 1) / (float(np.log(A_OVER_B_MAX)) - FAST_S0)
FAST_X_MAX = _FAST_NODES - 1.000001


def kalker_coefficients_fast(a_over_b: np.ndarray, nu: float) -> np.ndarray:
    """(n, 4) c11, c22, c23, c33 by linear lookup in a cached per-ν table (per-step path).

    Same model as :func:`kalker_coefficients`; the lookup in 8001 nodes uniform in log(a/b)
    agrees with it to 1e-4 relative (the largest error sits at the kinks of the asymptote
    joins, a/b = 0.1 and 10; elsewhere ~1e-7). ``nu`` must be a scalar; ``a_over_b`` must be
    > 0 and is clamped to the range (the callers validate it).
    """
    table, diff = fast_table(float(nu))
    x = np.log(a_over_b)
    x -= FAST_S0
    x *= FAST_INV_DS
    np.maximum(x, 0.0, out=x)
    np.minimum(x, FAST_X_MAX, out=x)
    i = x.astype(np.intp)
    x -= i
    return table.take(i, axis=0) + diff.take(i, axis=0) * x[:, None]


#: [m] added to both semi-axes in :func:`ellipse_coefficients`: a/b of a vanished ellipse
#: (a = b = 0) is taken as 1; its stiffnesses k = G ab c vanish there anyway.
TINY_AXIS = 1.0e-30


def ellipse_coefficients(a: np.ndarray, b: np.ndarray, nu: Any) -> tuple[np.ndarray, ...]:
    """Kalker's c11, c22, c23, c33 for semi-axes a, b ≥ 0 (scalar ν: cached fast lookup); the
    creep laws' (1.30) and FASTSIM's and Polach's coefficients."""
    ratio = (a + TINY_AXIS) / (b + TINY_AXIS)
    if isinstance(nu, float | int) or np.ndim(nu) == 0:
        if not 0.0 <= nu <= 0.5:
            raise ValueError(f"creep_forces: argument 'nu' must lie in [0, 0.5], got {nu!r}")
        c = kalker_coefficients_fast(ratio, nu)
        return c[:, 0], c[:, 1], c[:, 2], c[:, 3]
    return kalker_coefficients(ratio, nu)
