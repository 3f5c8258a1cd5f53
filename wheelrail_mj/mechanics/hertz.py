"""Hertz normal contact of wheel and rail: the contact ellipse, batched over contacts.

Theory (Hertz 1882; Johnson, *Contact Mechanics*, 1985, §4.2). With the principal relative
curvatures, the wheel and rail principal planes aligned (rolling direction x, lateral y),

    A = ½ (κ_wheel,rolling + κ_rail,rolling),   B = ½ (κ_wheel,lateral + κ_rail,lateral),

(curvatures positive convex, [1/m]), the long axis of the ellipse lies in the direction of the
smaller of A, B. With the semi-major axis α, the semi-minor β, e² = m = 1 - (β/α)² and the
complete elliptic integrals K(m), E(m) (``scipy.special.ellipk/ellipe`` take m = e²):

    A_max / A_min = [E/(1-m) - K] / (K - E)                         (shape, solved for m)
    α³ = 3 N (K - E) / (2π m E* A_min),  β = α sqrt(1 - m)
    p0 = 3 N / (2π α β),   δ = p0 β K / E*,   1/E* = (1-ν1²)/E1 + (1-ν2²)/E2.

The shape equation is inverted with a precomputed smooth monotonic table of log(A_max/A_min)
against log(β/α) (4000 nodes, linear interpolation in log-log: relative error in β/α below
1e-6); (K - E)/m and K are tabulated on the same nodes from scipy's exact integrals and
interpolated alike (relative error ~1e-7), which keeps the per-step call free of special
functions.

Conformal / concave contacts
----------------------------
A wheel throat against a rail gauge corner can have a relative curvature A or B that is ≈ 0 or
negative (concave wheel radius nearly equal to the convex rail radius): Hertz theory then does
not apply. The model clamps each relative curvature to at least
``max(A, B) / CURVATURE_RATIO_MAX`` and at least ``CURVATURE_MIN``, i.e. it uses the most
elongated ellipse of the range (β/α = ``AXIS_RATIO_MIN``), or for flat-on-flat a large circle;
the ``conformal`` flag marks these contacts. Forces stay finite; a real conformal contact
needs a non-Hertzian model (not implemented).

Zero or negative normal force (wheel lifted) gives a = b = p0 = δ = 0; ``a_over_b`` still
reports the ellipse shape of the curvatures, so downstream Kalker coefficients stay finite.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wheelrail_mj.kernels import resolve_backend
from wheelrail_mj.mechanics.hertz_data import (  # noqa: F401 (public names of this module)
    AXIS_RATIO_MIN,
    CURVATURE_MIN,
    CURVATURE_RATIO_MAX,
    K_OF_M,
    KE_OVER_M,
    LOG_AXIS,
    LOG_RATIO,
    TINY_AREA,
    HertzContact,
    effective_modulus,
)


def hertz_contact(
    normal_force: np.ndarray,
    curvature_wheel_rolling: np.ndarray,
    curvature_wheel_lateral: np.ndarray,
    curvature_rail_lateral: np.ndarray,
    *,
    E_wheel: Any = 2.1e11,
    nu_wheel: Any = 0.3,
    E_rail: Any = 2.1e11,
    nu_rail: Any = 0.3,
    curvature_rail_rolling: np.ndarray | float = 0.0,
    backend: str | None = None,
) -> HertzContact:
    """Hertz contact ellipses from normal forces and principal curvatures.

    Parameters
    ----------
    normal_force : (n,) normal force N [N]; N ≤ 0 means no contact (zero ellipse).
    curvature_wheel_rolling : (n,) 1/(rolling radius) of the wheel [1/m], convex positive.
    curvature_wheel_lateral : (n,) wheel profile curvature [1/m]; positive convex, negative
        concave (a worn tread or the throat), 0 flat.
    curvature_rail_lateral : (n,) rail profile curvature [1/m] (crown 1/0.3 m on UIC60).
    E_wheel, nu_wheel, E_rail, nu_rail : Young's moduli [Pa] and Poisson ratios, scalars or
        (n,) per contact (wheels of different materials; these run on the numpy path).
    curvature_rail_rolling : (n,) or scalar, rail curvature along the track [1/m] (0: straight).
    backend : ``"numba"`` / ``"numpy"`` (None: the package default, wheelrail_mj.kernels).

    Returns
    -------
    HertzContact of (n,) arrays.

    Raises
    ------
    ValueError
        NaN/inf in any input, or invalid material constants.
    """
    uniform = all(np.ndim(x) == 0 for x in (E_wheel, nu_wheel, E_rail, nu_rail))
    if uniform and resolve_backend(backend) == "numba":
        from wheelrail_mj.kernels.mechanics_twins import cached_effective_modulus, hertz_numba

        # E* validated and cached per material set (the per-step call pays a dict lookup)
        hz = hertz_numba(normal_force, curvature_wheel_rolling, curvature_wheel_lateral,
                         curvature_rail_lateral, curvature_rail_rolling,
                         cached_effective_modulus(float(E_wheel), float(nu_wheel),
                                                  float(E_rail), float(nu_rail)))
        if hz is not None:
            return hz  # else: non-finite input, the reference below names it
    e_star = effective_modulus(E_wheel, nu_wheel, E_rail, nu_rail)
    n_force = np.atleast_1d(np.asarray(normal_force, dtype=float))
    names = ("normal_force", "curvature_wheel_rolling", "curvature_wheel_lateral",
             "curvature_rail_lateral", "curvature_rail_rolling")
    arrays = [n_force] + [
        np.asarray(x, dtype=float)
        for x in (curvature_wheel_rolling, curvature_wheel_lateral, curvature_rail_lateral,
                  curvature_rail_rolling)
    ]
    _, kwr, kwl, krl, krr = arrays
    A = 0.5 * (kwr + krr) + 0.0 * n_force  # broadcast scalars to (n,)
    B = 0.5 * (kwl + krl)
    # one reduction catches NaN/inf anywhere; the loop only names the culprit
    if not np.isfinite(A + B + n_force).all():
        for name, x in zip(names, arrays, strict=True):
            if not np.isfinite(x).all():
                raise ValueError(f"hertz_contact: argument {name!r} contains NaN or inf")
    big = np.maximum(np.maximum(A, B), CURVATURE_MIN)
    floor = np.maximum(big / CURVATURE_RATIO_MAX, CURVATURE_MIN)
    conformal = (A < floor) | (B < floor)
    A_eff = np.maximum(A, floor)
    B_eff = np.maximum(B, floor)
    a_is_major = A_eff <= B_eff  # long axis along the smaller relative curvature
    c_min = np.minimum(A_eff, B_eff)
    c_max = np.maximum(A_eff, B_eff)
    log_r = np.log(c_max / c_min)
    k = np.exp(np.interp(log_r, LOG_RATIO, LOG_AXIS))  # β/α
    load = np.maximum(n_force, 0.0)
    major = np.cbrt((3.0 / (2.0 * np.pi * e_star)) * load
                    * np.interp(log_r, LOG_RATIO, KE_OVER_M) / c_min)
    minor = major * k
    # load = 0 <=> area = 0: p0 = 3N/(2π ab) written so that 0/0 cannot occur
    area = major * minor
    p0 = (1.5 / np.pi) * load / (area + TINY_AREA)
    approach = p0 * minor * np.interp(log_r, LOG_RATIO, K_OF_M) / e_star
    a = np.where(a_is_major, major, minor)
    b = np.where(a_is_major, minor, major)
    a_over_b = np.where(a_is_major, 1.0 / k, k)
    return HertzContact(a=a, b=b, p0=p0, approach=approach, a_over_b=a_over_b,
                        conformal=conformal)
