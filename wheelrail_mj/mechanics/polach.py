"""Polach's creep-force method with falling friction, batched over contacts.

O. Polach, "A fast wheel-rail forces calculation computer code", VSD 33 suppl. (2000) for the
method and its spin extension; O. Polach, "Creep forces in simulations of traction vehicles
running on adhesion limit", Wear 258 (2005) for the reduction factors kA, kS and the falling
friction. Implemented (Polach's notation: forces along the creepage, converted at the end to
forces on the wheel, F = -F_Polach, docs/conventions.md):

* effective lateral creepage with spin: s_yC = s_y + ξsp a if |s_y + ξsp a| > |s_y|, else s_y;
  s_C = sqrt(s_x² + s_yC²);
* C = (3/8)(G/a) sqrt((c11 s_x)² + (c22 s_yC)²) / s_C (Kalker's coefficients, so the initial
  slope equals Kalker's linear law in every direction);
* ε = (2/3) C π a² b s_C / (Q μ), and the resultant
  F = (2 Q μ / π) [kA ε / (1 + (kA ε)²) + arctan(kS ε)],  F_x = F s_x/s_C,  F_y = F s_y/s_C
  (kA = kS = 1: initial slope = Kalker; kS ≤ kA < 1 reduce it, 2005);
* spin: F_yS = -(9/16) a Q μ K_M [1 + 6.3 (1 - e^{-a/b})] ξsp / s_C, with
  ε_M = (8/3) G b sqrt(ab) c23 s_C / (Q μ [1 + 6.3 (1 - e^{-a/b})]),
  δ = (ε_M² - 1)/(ε_M² + 1), K_M = |ε_M| (δ³/3 - δ²/2 + 1/6) - sqrt((1 - δ²)³)/3;
  at small creepage F_yS = G (ab)^1.5 c23 ξsp, Kalker's spin-lateral term;
* falling friction (2005): μ = μ0 [(1 - A) e^{-B w} + A], w = s_C |V| the slip velocity;
  A = 1 (default) is constant friction;
* spin moment: not part of Polach's method; Mz = ρ (k23 ξy - k33 ξsp), the Kalker moment scaled
  by the force ratio ρ = |F| / |F_Kalker,linear| (stated approximation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

#: Floor of the resultant creepage s_C [-]: below it the law is linear in s (limit s -> 0).
S_FLOOR = 1.0e-14
_MU_Q_FLOOR = 1.0e-12


@dataclass(frozen=True)
class PolachParams:
    """Parameters of Polach's method (2005).

    Attributes
    ----------
    k_a, k_s : reduction factors of the initial slope in the adhesion / slip area, 0 < kS ≤ kA
        ≤ 1 (1, 1: Kalker's slope; Polach 2005 dry rail: kA ≈ 1, kS ≈ 0.4).
    A : ratio μ∞/μ0 of the falling friction (1: constant μ; Polach 2005: ≈ 0.4 dry).
    B : exponential decrease rate [s/m] (Polach 2005: ≈ 0.6 dry).
    speed : forward speed |V| [m/s], scalar or (n,), for the slip velocity w = s_C |V|;
        needed only with A < 1.
    """

    k_a: float = 1.0
    k_s: float = 1.0
    A: float = 1.0
    B: float = 0.0
    speed: Any = None

    def __post_init__(self) -> None:
        if not (0.0 < self.k_s <= 1.0 and 0.0 < self.k_a <= 1.0):
            raise ValueError("PolachParams: k_a and k_s must lie in (0, 1]")
        if not (0.0 < self.A <= 1.0) or self.B < 0.0:
            raise ValueError("PolachParams: need 0 < A ≤ 1 and B ≥ 0")
        if self.A < 1.0 and self.speed is None:
            raise ValueError("PolachParams: falling friction (A < 1) needs 'speed' [m/s]")


def polach(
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
    params: PolachParams | None = None,
    _coefficients: Any = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Creep forces by Polach's method, on the wheel in {T}.

    Parameters as for :func:`wheelrail_mj.mechanics.laws.creep_forces`; ``mu`` is μ0, the
    static (low-slip) friction coefficient. Returns fx, fy [N], mz [N m], each (n,).
    """
    p = params or PolachParams()
    sx, sy, sp = (np.asarray(v, dtype=float) for v in (xi_x, xi_y, xi_sp))
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ok = (a > 0.0) & (b > 0.0)
    a_s = np.where(ok, a, 1.0)
    b_s = np.where(ok, b, 1.0)
    if _coefficients is None:
        from wheelrail_mj.mechanics.kalker import ellipse_coefficients as coefficients

        _coefficients = coefficients(a_s, b_s, nu)
    c11, c22, c23, c33 = _coefficients
    q = np.where(ok, np.maximum(np.asarray(normal_force, dtype=float), 0.0), 0.0)

    sy_spin = sy + sp * a_s
    sy_c = np.where(np.abs(sy_spin) > np.abs(sy), sy_spin, sy)
    s_c = np.sqrt(sx * sx + sy_c * sy_c)
    s_cs = np.maximum(s_c, S_FLOOR)
    mu0 = np.broadcast_to(np.asarray(mu, dtype=float), q.shape)
    if p.A < 1.0:
        w = s_c * np.abs(np.asarray(p.speed, dtype=float))
        mu_eff = mu0 * ((1.0 - p.A) * np.exp(-p.B * w) + p.A)
    else:
        mu_eff = mu0
    mq = np.maximum(mu_eff * q, _MU_Q_FLOOR)

    # C s_C = (3/8)(G/a) sqrt((c11 sx)² + (c22 s_yC)²): no division by s_C needed
    cs = 0.375 * G / a_s * np.sqrt((c11 * sx) ** 2 + (c22 * sy_c) ** 2)
    eps = (2.0 / 3.0) * cs * np.pi * a_s * a_s * b_s / mq
    ka_e = p.k_a * eps
    f = (2.0 * mq / np.pi) * (ka_e / (1.0 + ka_e * ka_e) + np.arctan(p.k_s * eps))
    fx = f * sx / s_cs
    fy = f * sy / s_cs

    shape = 1.0 + 6.3 * (1.0 - np.exp(-a_s / b_s))
    eps_m = (8.0 / 3.0) * G * b_s * np.sqrt(a_s * b_s) * c23 * s_c / (mq * shape)
    e2 = eps_m * eps_m
    delta = (e2 - 1.0) / (e2 + 1.0)
    k_m = (eps_m * (delta**3 / 3.0 - delta * delta / 2.0 + 1.0 / 6.0)
           - np.sqrt(np.maximum(1.0 - delta * delta, 0.0) ** 3) / 3.0)
    fys = -(9.0 / 16.0) * a_s * mq * k_m * shape * sp / s_cs
    # small s_C: K_M ≈ -(2/3) ε_M, F_yS -> G (ab)^1.5 c23 ξsp (finite, s_C cancels)
    fy = fy + fys

    fx, fy = -fx, -fy  # Polach's forces act along the creepage; ours on the wheel, against it
    mq_zero = (mu_eff * q) <= _MU_Q_FLOOR
    fx = np.where(ok & ~mq_zero, fx, 0.0)
    fy = np.where(ok & ~mq_zero, fy, 0.0)
    ab = a_s * b_s
    k11, k22 = G * ab * c11, G * ab * c22
    k23, k33 = G * ab * np.sqrt(ab) * c23, G * ab * ab * c33
    fx_l = -k11 * sx
    fy_l = -k22 * sy - k23 * sp
    f_lin = np.sqrt(fx_l * fx_l + fy_l * fy_l)
    ratio = np.where(f_lin > 1e-12, np.sqrt(fx * fx + fy * fy) / np.maximum(f_lin, 1e-12), 1.0)
    mz = np.where(ok, ratio * (k23 * sy - k33 * sp), 0.0)
    return fx, fy, mz
