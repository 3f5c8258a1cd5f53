"""Forces into MuJoCo, stages 6 and 9 of the layer's step (docs/architecture.md, "Where the
forces reach MuJoCo"): every force of the layer goes through ``xfrc_applied`` (force at the
body's centre of mass, moment ``(Q − c) × F``), added to what is there.

* solved forces (stage 9, after the solve): :func:`contact_forces_numpy` /
  :func:`contact_forces_compiled` (the main contacts' λ R3 on the carrier, the creep force and
  spin moment on the wheel), :func:`second_normal_numpy` / :func:`second_normal_compiled` (the
  second contacts' λ₂ along their normal on the carrier);
* explicit forces (stage 6, before MuJoCo's acceleration pass): :func:`flange_numpy` (the
  numpy flange law's force; the compiled flange kernel adds its own), :func:`second_friction_numpy`
  / :func:`second_friction_compiled` (the second contacts' dry friction, §1.4.3).

Each pair has one signature; the layer picks one version when it is built (the compiled one
where numba is). The compiled kernels are the same sums in loops.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wheelrail_mj import second_contact as _sc
from wheelrail_mj.jit import jit as _jit


@dataclass(slots=True, eq=False)
class ForceModel:
    """The bodies the contact forces act on (fixed per layer): ``carrier`` (n,) the frozen
    wheel's body (normal forces), ``wheel`` (n,) the spinning wheel's body (creep forces)."""

    carrier: np.ndarray
    wheel: np.ndarray


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n, 3) arrays (np.cross costs ~15 µs per call)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def contact_forces_numpy(fm: ForceModel, f: Any, d: Any, lam: np.ndarray,
                         F: np.ndarray) -> None:
    """Normal force λ R3 at Q on the carrier, creep force F1 T1 + F2 T2 at Q and the spin
    moment M3 T3 on the wheel body (1.14–1.15, 1.27–1.30); ``f`` the step frame (Tw, nw, and
    the lever arms rc, rw of the numpy paths)."""
    Tw, nw = f.Tw, f.nw
    fN = lam[:, None] * nw
    ft = F[:, 0:1] * Tw[:, 0] + F[:, 1:2] * Tw[:, 1]
    mz = F[:, 2:3] * Tw[:, 2]
    xf = np.zeros((d.xfrc_applied.shape[0], 6))
    np.add.at(xf, fm.carrier, np.concatenate([fN, _cross(f.rc, fN)], axis=1))
    np.add.at(xf, fm.wheel, np.concatenate([ft, _cross(f.rw, ft) + mz], axis=1))
    d.xfrc_applied[:] += xf


def contact_forces_compiled(fm: ForceModel, f: Any, d: Any, lam: np.ndarray,
                            F: np.ndarray) -> None:
    """:func:`contact_forces_numpy` as one compiled call (lever arms from Qw and xipos)."""
    apply_contact_kernel(d.xfrc_applied, fm.carrier, fm.wheel, f.Qw, d.xipos,
                         np.ascontiguousarray(lam, dtype=float),
                         np.ascontiguousarray(F, dtype=float), f.nw, f.Tw)


def flange_numpy(fm: ForceModel, d: Any, Qf: np.ndarray, on: np.ndarray,
                 Ff: np.ndarray) -> None:
    """The flange forces Ff (n, 3) at the flange points Qf (n, 3) on the wheel bodies where
    ``on`` (§1.4.3; the compiled flange kernel adds them as it evaluates the law)."""
    if not on.any():
        return
    rw = Qf - np.asarray(d.xipos)[fm.wheel]
    xf = np.zeros((d.xfrc_applied.shape[0], 6))
    np.add.at(xf, fm.wheel, np.concatenate([Ff, _cross(rw, Ff)], axis=1))
    d.xfrc_applied[:] += xf


def second_normal_numpy(fm: ForceModel, d: Any, sec: dict, lam2: np.ndarray) -> None:
    """The second contacts' normal forces λ₂ along their normal on the carrier at Q₂."""
    fN = lam2[:, None] * sec["normal"]
    rc = sec["Q"] - np.asarray(d.xipos)[sec["carrier"]]
    xf = np.zeros((d.xfrc_applied.shape[0], 6))
    np.add.at(xf, sec["carrier"], np.concatenate([fN, _cross(rc, fN)], axis=1))
    d.xfrc_applied[:] += xf


def second_normal_compiled(fm: ForceModel, d: Any, sec: dict, lam2: np.ndarray) -> None:
    """:func:`second_normal_numpy` as one compiled call."""
    second_normal_kernel(d.xfrc_applied, sec["carrier"], sec["Q"], d.xipos,
                         np.ascontiguousarray(lam2, dtype=float), sec["normal"],
                         np.empty((lam2.size, 3)))


def second_friction_numpy(fm: ForceModel, d: Any, sec: dict, prev: np.ndarray,
                          mu: np.ndarray) -> np.ndarray:
    """The second contacts' dry friction of §1.4.3, μ λ₂ of the previous step (``prev``, (m,)
    [N]) opposite the material point's sliding velocity, on the wheel at Q₂; returns the
    forces (m, 3) world. ``mu`` (m,) their friction coefficients."""
    ft = _sc.dry_friction(sec["v_material"], sec["normal"], prev, mu)
    rw = sec["Q"] - np.asarray(d.xipos)[sec["wheel_body"]]
    xf = np.zeros((d.xfrc_applied.shape[0], 6))
    np.add.at(xf, sec["wheel_body"], np.concatenate([ft, _cross(rw, ft)], axis=1))
    d.xfrc_applied[:] += xf
    return ft


def second_friction_compiled(fm: ForceModel, d: Any, sec: dict, prev: np.ndarray,
                             mu: np.ndarray) -> np.ndarray:
    """:func:`second_friction_numpy` as one compiled call (the same law and sums)."""
    ft = np.empty((prev.size, 3))
    second_friction_kernel(d.xfrc_applied, sec["wheel_body"], sec["Q"], d.xipos,
                           sec["v_material"], sec["normal"], np.ascontiguousarray(prev),
                           np.ascontiguousarray(mu), _sc.FRICTION_SPEED_EPS, ft)
    return ft


@_jit
def apply_contact_kernel(xfrc, carrier, wheel, Qw, xipos, lam, F, nw, Tw):
    """:func:`contact_forces_numpy` in one pass: normal force ``λ R3`` at Q on the carrier,
    creep force ``F1 T1 + F2 T2`` at Q and spin moment ``M3 T3`` on the wheel (1.14–1.15,
    1.27–1.30), lever arms from the bodies' centres of mass ``xipos``."""
    for i in range(carrier.shape[0]):
        c = carrier[i]
        w = wheel[i]
        fn0 = lam[i] * nw[i, 0]
        fn1 = lam[i] * nw[i, 1]
        fn2 = lam[i] * nw[i, 2]
        rc0 = Qw[i, 0] - xipos[c, 0]
        rc1 = Qw[i, 1] - xipos[c, 1]
        rc2 = Qw[i, 2] - xipos[c, 2]
        xfrc[c, 0] += fn0
        xfrc[c, 1] += fn1
        xfrc[c, 2] += fn2
        xfrc[c, 3] += rc1 * fn2 - rc2 * fn1
        xfrc[c, 4] += rc2 * fn0 - rc0 * fn2
        xfrc[c, 5] += rc0 * fn1 - rc1 * fn0
        ft0 = F[i, 0] * Tw[i, 0, 0] + F[i, 1] * Tw[i, 1, 0]
        ft1 = F[i, 0] * Tw[i, 0, 1] + F[i, 1] * Tw[i, 1, 1]
        ft2 = F[i, 0] * Tw[i, 0, 2] + F[i, 1] * Tw[i, 1, 2]
        rw0 = Qw[i, 0] - xipos[w, 0]
        rw1 = Qw[i, 1] - xipos[w, 1]
        rw2 = Qw[i, 2] - xipos[w, 2]
        xfrc[w, 0] += ft0
        xfrc[w, 1] += ft1
        xfrc[w, 2] += ft2
        xfrc[w, 3] += rw1 * ft2 - rw2 * ft1 + F[i, 2] * Tw[i, 2, 0]
        xfrc[w, 4] += rw2 * ft0 - rw0 * ft2 + F[i, 2] * Tw[i, 2, 1]
        xfrc[w, 5] += rw0 * ft1 - rw1 * ft0 + F[i, 2] * Tw[i, 2, 2]


@_jit
def second_friction_kernel(xfrc, wheel_body, Q, xipos, v_mat, normal, prev, mu, eps, ft):
    """The second contacts' dry friction (:func:`wheelrail_mj.mechanics.flange.dry_friction`,
    §1.4.3): ft (m, 3) = −μ N_prev v_t / sqrt(|v_t|² + eps²), added at Q on the wheel bodies to
    ``xfrc_applied``. Returns whether any N_prev > 0 (else nothing is added, ft is zero)."""
    m = prev.shape[0]
    anyp = False
    for k in range(m):
        if prev[k] > 0.0:
            anyp = True
    if not anyp:
        for k in range(m):
            for c in range(3):
                ft[k, c] = 0.0
        return False
    for k in range(m):
        vn = v_mat[k, 0] * normal[k, 0] + v_mat[k, 1] * normal[k, 1] + v_mat[k, 2] * normal[k, 2]
        tx = v_mat[k, 0] - vn * normal[k, 0]
        ty = v_mat[k, 1] - vn * normal[k, 1]
        tz = v_mat[k, 2] - vn * normal[k, 2]
        s = -mu[k] * prev[k] / np.sqrt(tx * tx + ty * ty + tz * tz + eps * eps)
        ft[k, 0] = s * tx
        ft[k, 1] = s * ty
        ft[k, 2] = s * tz
    add_point_forces(xfrc, wheel_body, Q, xipos, ft)
    return True


@_jit
def add_point_forces(xfrc, body, Q, xipos, F):
    """Forces F (m, 3) at the points Q (m, 3) on the bodies ``body`` (m,), added to
    ``xfrc_applied`` (force at the centre of mass, moment (Q − c) × F)."""
    for k in range(body.shape[0]):
        b = body[k]
        rx = Q[k, 0] - xipos[b, 0]
        ry = Q[k, 1] - xipos[b, 1]
        rz = Q[k, 2] - xipos[b, 2]
        xfrc[b, 0] += F[k, 0]
        xfrc[b, 1] += F[k, 1]
        xfrc[b, 2] += F[k, 2]
        xfrc[b, 3] += ry * F[k, 2] - rz * F[k, 1]
        xfrc[b, 4] += rz * F[k, 0] - rx * F[k, 2]
        xfrc[b, 5] += rx * F[k, 1] - ry * F[k, 0]


@_jit
def second_normal_kernel(xfrc, carrier, Q, xipos, lam, normal, fN):
    """The second contacts' normal forces fN = λ₂ n (m, 3) at Q on the carriers, added to
    ``xfrc_applied``."""
    for k in range(lam.shape[0]):
        for c in range(3):
            fN[k, c] = lam[k] * normal[k, c]
    add_point_forces(xfrc, carrier, Q, xipos, fN)
