"""Hertz contact data shared by the readable model (``hertz.py``) and the compiled kernels
(``kernels/``): the ellipse type, the contact modulus E*, the clamping constants and the shape
tables of the ellipse (the theory and the tables' accuracy: ``hertz.py``'s docstring).

Importing this module imports neither numba nor the kernels.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.special import ellipe, ellipk

#: Smallest axis ratio β/α the model represents (more slender ellipses are clamped): 1:50,
#: beyond which a wheel/rail patch is no longer a Hertz ellipse but a conformal band.
AXIS_RATIO_MIN = 0.02
#: Smallest relative curvature [1/m] (A or B); 1e-4 1/m ↔ a 5 km radius: a flat-on-flat limit.
CURVATURE_MIN = 1.0e-4
#: Below this m = e² the (K - E)/m cancellation is replaced by its series π/4 (1 + 3m/8).
M_SERIES = 1.0e-5
TABLE_NODES = 4000
TINY_AREA = 1.0e-300  # [m²]; real Hertz areas are > 1e-12 m²


def k_minus_e_over_m(m: np.ndarray) -> np.ndarray:
    """(K(m) - E(m)) / m, without cancellation near m = 0."""
    small = m < M_SERIES
    ms = np.where(small, 1.0, m)
    exact = (ellipk(ms) - ellipe(ms)) / ms
    return np.where(small, 0.25 * np.pi * (1.0 + 0.375 * m), exact)


def build_shape_table() -> tuple[np.ndarray, ...]:
    """Tables over log(A_max/A_min), increasing: log(β/α), (K-E)/m and K at the node's m."""
    log_k = np.linspace(np.log(AXIS_RATIO_MIN), -1.0e-4, TABLE_NODES)
    k = np.exp(log_k)
    m = 1.0 - k * k
    kk, ee = ellipk(m), ellipe(m)
    ratio = (ee / (1.0 - m) - kk) / (kk - ee)
    log_r = np.concatenate([[0.0], np.log(ratio)[::-1]])
    log_k = np.concatenate([[0.0], log_k[::-1]])
    if not np.all(np.diff(log_r) > 0):  # pragma: no cover - a property of the integrals
        raise RuntimeError("hertz: shape table is not monotonic")
    m_nodes = 1.0 - np.exp(2.0 * log_k)
    return log_r, log_k, k_minus_e_over_m(m_nodes), ellipk(m_nodes)


#: The shape tables (build_shape_table): log(A_max/A_min) (increasing), log(β/α), (K-E)/m, K.
LOG_RATIO, LOG_AXIS, KE_OVER_M, K_OF_M = build_shape_table()
#: Largest curvature ratio A_max/A_min represented (that of β/α = AXIS_RATIO_MIN).
CURVATURE_RATIO_MAX = float(np.exp(LOG_RATIO[-1]))


@dataclass(frozen=True)
class HertzContact:
    """Hertz ellipses of n contacts (all (n,) arrays, SI).

    Attributes
    ----------
    a : semi-axis in the rolling direction (T1) [m].
    b : semi-axis in the lateral direction (T2) [m].
    p0 : peak pressure [Pa].
    approach : normal approach of distant points δ [m].
    a_over_b : shape ratio a/b [-] (also defined for zero load).
    conformal : True where the curvatures were clamped (concave/conformal or too slender).
    """

    a: np.ndarray
    b: np.ndarray
    p0: np.ndarray
    approach: np.ndarray
    a_over_b: np.ndarray
    conformal: np.ndarray


def effective_modulus(E_wheel: Any, nu_wheel: Any, E_rail: Any, nu_rail: Any) -> Any:
    """Contact modulus E* [Pa]: 1/E* = (1-ν1²)/E1 + (1-ν2²)/E2 (Johnson §4.2).

    Scalars give a float; any (n,) argument (per-wheel materials) gives an (n,) array."""
    for name, val in (("E_wheel", E_wheel), ("E_rail", E_rail)):
        v = np.asarray(val, dtype=float)
        if not (np.isfinite(v).all() and (v > 0).all()):
            raise ValueError(f"hertz: {name} must be a positive finite modulus [Pa], got {val!r}")
    for name, val in (("nu_wheel", nu_wheel), ("nu_rail", nu_rail)):
        v = np.asarray(val, dtype=float)
        if not (np.isfinite(v).all() and (v >= 0.0).all() and (v <= 0.5).all()):
            raise ValueError(f"hertz: {name} must lie in [0, 0.5], got {val!r}")
    if all(np.ndim(x) == 0 for x in (E_wheel, nu_wheel, E_rail, nu_rail)):
        return 1.0 / ((1.0 - nu_wheel**2) / E_wheel + (1.0 - nu_rail**2) / E_rail)
    E_w, nu_w, E_r, nu_r = (np.asarray(x, dtype=float)
                            for x in (E_wheel, nu_wheel, E_rail, nu_rail))
    return 1.0 / ((1.0 - nu_w**2) / E_w + (1.0 - nu_r**2) / E_r)
