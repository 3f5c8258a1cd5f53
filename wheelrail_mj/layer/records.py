"""The step's records (docs/architecture.md, "The stages of one step", the records): the
:class:`StepContact` a step returns, and the second contacts' part of the flange records.

:func:`second_records_numpy` / :func:`second_records_compiled` (one signature, chosen once by
the layer) add the second contacts' λ₂ (and their friction) to the flange records, give the
second point Q₂ where λ₂ > 0 and the λ₂ kept for the next step's friction; the compiled one is
the same sums in one loop (equal to the last bit: the two additions run in the same order).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wheelrail_mj.jit import jit as _jit


@dataclass
class StepContact:
    """What one step computed, per wheel (n wheels; world frame unless said).

    normal_force : (n,) [N]   λ (equality) or MuJoCo's contact force (contact mode)
    gap : (n,) [m]            h1 before the step (1.4)
    Q, P : (n, 3) [m]         contact points on wheel and rail
    T : (n, 3, 3)             rows T1, T2, T3 of {T}
    normal : (n, 3)           R3, rail normal (into the wheel)
    creepage : (n, 3)         ξx, ξy [-], ξsp [1/m] (1.27–1.29), explicit, at the step's
                              extrapolated mid-step velocity (those of the saturation secant)
    creep_force : (n, 3)      Fx, Fy [N], Mz [N m] applied (implicit, end of step)
    saturation : (n,)         ε secant factor of the creep law
    flange_force : (n, 3) [N] flange contact force on the wheel (world), zero if none
    flange_normal_force : (n,) [N]
    flange_w : (n,) [m]       w of the flange point, NaN if none
    semi_axes : (n, 2) [m]    Hertz a, b
    speed : (n,) [m/s]        forward speed V of the wheel centre (1.27)
    contact_angle, rolling_radius, w : (n,)
    lifting : (n,) bool       λ < 0 (wheel needed tension)
    engaged : (n,) bool       constraint active this step
    """

    normal_force: np.ndarray
    gap: np.ndarray
    Q: np.ndarray
    P: np.ndarray
    T: np.ndarray
    normal: np.ndarray
    creepage: np.ndarray
    creep_force: np.ndarray
    saturation: np.ndarray
    flange_force: np.ndarray
    flange_normal_force: np.ndarray
    flange_w: np.ndarray
    semi_axes: np.ndarray
    speed: np.ndarray
    contact_angle: np.ndarray
    rolling_radius: np.ndarray
    w: np.ndarray
    lifting: np.ndarray
    engaged: np.ndarray
    frame_R: np.ndarray
    frame_origin: np.ndarray
    kalker: np.ndarray  # (n, 4) k11, k22 [N], k23 [N m], k33 [N m²] of (1.30) used this step
    x_local: np.ndarray
    RG_local: np.ndarray


def step_record(f: Any, lam: np.ndarray, F: np.ndarray, Ff: np.ndarray, FNf: np.ndarray,
                wf: np.ndarray, lifting: np.ndarray, gap: np.ndarray,
                engaged: np.ndarray) -> StepContact:
    """The :class:`StepContact` of a step from its frame ``f`` (:class:`~.frame.StepFrame`), the
    solved λ and F, the flange records, the lifting flags, the gap h1 and the engaged set."""
    cp = f.cp
    hz = f.hz
    # the contact's arrays are views of the geometry's reused buffers on the fast path: the
    # StepContact owns copies
    return StepContact(
        normal_force=lam, gap=np.array(gap), Q=f.Qw, P=f.Pw, T=f.Tw,
        normal=f.nw, creepage=f.xi, creep_force=F, saturation=f.eps,
        flange_force=Ff, flange_normal_force=FNf, flange_w=wf,
        semi_axes=(f.semi_axes if f.semi_axes is not None else
                   np.stack([np.asarray(hz.a), np.asarray(hz.b)], axis=1)),
        speed=f.speed, contact_angle=np.array(cp.contact_angle),
        rolling_radius=np.array(cp.rolling_radius), w=np.array(cp.w),
        lifting=lifting, engaged=engaged.copy(), frame_R=f.R,
        frame_origin=f.origin, kalker=f.kalker, x_local=f.x_loc,
        RG_local=f.RG_loc,
    )


def second_records_numpy(n: int, sec: dict, lam2: np.ndarray, ft: np.ndarray | None,
                         Ff: np.ndarray, FNf: np.ndarray, wf: np.ndarray, keep: bool,
                         scratch: np.ndarray) -> tuple:
    """The second contacts ``sec`` (wheel, normal, Q, w of the m rows) in the flange records
    ``Ff`` (n, 3), ``FNf`` (n,), ``wf`` (n,): returns (Ff, FNf, wf) with λ₂ n₂ + ft, λ₂ and the
    second point's w (where λ₂ > 0) added, the second point Q₂ (n, 3) (NaN where λ₂ ≤ 0), and,
    where ``keep``, max(λ₂, 0) per wheel (the next step's friction load), else None.
    ``scratch``: an (n,) placeholder the compiled version writes when not ``keep``."""
    idx = sec["wheel"]
    fN = lam2[:, None] * sec["normal"]
    if ft is None:
        ft = np.zeros_like(fN)
    on = lam2 > 0
    second_point = np.full((n, 3), np.nan)
    second_point[idx[on]] = sec["Q"][on]
    Ff = np.array(Ff)
    FNf = np.array(FNf)
    wf = np.array(wf)
    Ff[idx] += fN + ft
    FNf[idx] += lam2
    wf[idx] = np.where(on, sec["w"], wf[idx])
    prev = None
    if keep:
        prev = np.zeros(n)
        prev[idx] = np.maximum(lam2, 0.0)
    return Ff, FNf, wf, second_point, prev


def second_records_compiled(n: int, sec: dict, lam2: np.ndarray, ft: np.ndarray | None,
                            Ff: np.ndarray, FNf: np.ndarray, wf: np.ndarray, keep: bool,
                            scratch: np.ndarray) -> tuple:
    """:func:`second_records_numpy` as one compiled call (:func:`second_records_kernel`)."""
    sp = np.empty((n, 3))
    Ff2, FNf2, wf2 = np.empty((n, 3)), np.empty(n), np.empty(n)
    prev = np.empty(n) if keep else scratch
    second_records_kernel(
        sec["wheel"], np.ascontiguousarray(lam2, dtype=float), sec["normal"],
        sec["normal"] if ft is None else ft, ft is not None, sec["Q"], sec["w"],
        np.asarray(Ff, dtype=float), np.asarray(FNf, dtype=float),
        np.asarray(wf, dtype=float), sp, Ff2, FNf2, wf2, prev, keep)
    return Ff2, FNf2, wf2, sp, (prev if keep else None)


@_jit
def second_records_kernel(idx, lam2, normal, ft, has_ft, Q, w2, Ff, FNf, wf, second_point,
                          Ff_out, FNf_out, wf_out, second_prev, write_prev):
    """The second contacts in the flange records (:func:`second_records_numpy`, the same sums):
    ``Ff_out = Ff`` plus λ₂ n₂ (+ the friction ``ft`` where ``has_ft``) on the paired wheels
    ``idx`` (m,), ``FNf_out = FNf + λ₂``, ``wf_out`` the second point's w where λ₂ > 0;
    ``second_point`` (n, 3) its Q where λ₂ > 0 (NaN elsewhere); ``second_prev`` (n,) max(λ₂, 0)
    (zero elsewhere) where ``write_prev``."""
    n = Ff.shape[0]
    for i in range(n):
        FNf_out[i] = FNf[i]
        wf_out[i] = wf[i]
        for a in range(3):
            Ff_out[i, a] = Ff[i, a]
            second_point[i, a] = np.nan
        if write_prev:
            second_prev[i] = 0.0
    for r in range(idx.shape[0]):
        i = idx[r]
        lam = lam2[r]
        for a in range(3):
            f = lam * normal[r, a]
            if has_ft:
                f += ft[r, a]
            Ff_out[i, a] += f
        FNf_out[i] += lam
        if lam > 0:
            wf_out[i] = w2[r]
            for a in range(3):
                second_point[i, a] = Q[r, a]
        if write_prev:
            second_prev[i] = 0.0 if lam < 0.0 else lam  # np.maximum(λ, 0), NaN kept
