"""numba kernel of the §1.2.1 contact search: the algorithm of :mod:`wheelrail_mj.geometry`.

Same scan, brackets, safeguarded Newton, least-gap selection, candidates and final contact
quantities as the numpy reference (``geometry.solve_contact(..., backend="numpy")``), written as
one loop over the wheels, with the profile splines evaluated by Horner on the same
per-interval coefficient tables (f, f', f'' of every piece, ``_PairSplines.DT``).

Results agree with the numpy path to rounding (a different summation order in the spline
evaluation: ~1e-16 relative per evaluation). A root is the same bracket refined by the same
iteration; only where ``|f|`` lands within rounding of ``tol`` can the two stop one Newton step
apart, so roots agree to ``tol / f'`` (≤ 1e-9 m), everything else to ~1e-13.

Packed output
-------------
The kernels write one float64 array ``out`` of shape ``(n, N_OUT)`` (columns below) and the
candidates ``cand_w``, ``cand_g`` (n, K); :func:`wheelrail_mj.geometry.unpack_contact` turns
them into a ``ContactPoint`` of views. The warm start reads the previous ``cand_w``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wheelrail_mj.kernels.layout import (  # noqa: F401 - the packed output columns
    N_OUT,
    O_ANGLE,
    O_CRL,
    O_CWL,
    O_CWR,
    O_GAP,
    O_NCAND,
    O_P,
    O_Q,
    O_R,
    O_RADIUS,
    O_T,
    O_TANA,
    O_THETA,
    O_VALID,
    O_W,
)

# per-pair parameter columns (``pair_params``)
P_WLO, P_WINVH, P_WH, P_WLAST, P_WOFF = 0, 1, 2, 3, 4
P_RLO, P_RINVH, P_RH, P_RLAST, P_ROFF, P_RHI = 5, 6, 7, 8, 9, 10
P_DLO, P_DHI, P_SIDE, P_RHOREF = 11, 12, 13, 14
P_BLO, P_BINV, P_BLAST, P_BOFF = 15, 16, 17, 18  # bins of the rail's |μ''| bound table
N_PARAMS = 19

#: Bound of |d tan α_w / dw| by |ρ''|: the ratio cos²β / cos²(β + φ) of the wheel's slope
#: derivative tilted by roll/yaw φ to ρ'' stays below 3 for β ≤ 85° and φ ≤ 0.03 rad.
WHEEL_FACTOR = 3.0
#: Bound of du2/dw (1 + ρ' sin φ + …, ≤ 1.1 for ρ' ≤ 3.7 and φ ≤ 0.03 rad), with margin.
RAIL_FACTOR = 1.5
#: Pose range (track frame) the coarse-scan bounds are made for: |X2·I3| (roll), |X2·I1| (yaw).
CONVEX_SLACK = 1e-8
RAIL_PAD = 1e-6  # [m] on the u2 range of a cell when looking up the rail bins
MAX_ROLL = 0.05
MAX_YAW = 0.06



_JIT = dict(cache=True, fastmath=False, error_model="numpy", nogil=True)
# Helpers taking arrays are inlined at numba-IR level: a real call would incref/decref every
# array argument (atomic operations, ~0.3 µs per scan point measured), not the arithmetic.
_INLINE = dict(_JIT, inline="always")


@njit(**_INLINE)
def _spline(C, lo, inv_h, h, last, off, x):
    """f, f', f'' of the clamped piecewise polynomial (same clamping as _PairSplines.eval)."""
    t = (x - lo) * inv_h
    i = min(max(math.floor(t), 0.0), last)
    d = min(max(t - i, 0.0), 1.0) * h
    row = int(i) + int(off)
    k1 = C.shape[2]
    f0 = C[row, 0, k1 - 1]
    f1 = C[row, 1, k1 - 1]
    f2 = C[row, 2, k1 - 1]
    for j in range(k1 - 2, -1, -1):
        f0 = f0 * d + C[row, 0, j]
        f1 = f1 * d + C[row, 1, j]
        f2 = f2 * d + C[row, 2, j]
    return f0, f1, f2


@njit(**_INLINE)
def _theta(rg, tb):
    """(cos ϑ, sin ϑ) of (1.9) with cos ϑ > 0 (see geometry._theta)."""
    A = rg[2, 0]
    B = rg[0, 0]
    ct = rg[1, 0] * tb
    n2 = A * A + B * B
    D = math.sqrt(max(n2 - ct * ct, 0.0))
    sb = 1.0 if B >= 0.0 else -1.0
    c = (A * ct + abs(B) * D) / n2
    s = (B * ct - sb * A * D) / n2
    return c, s


@njit(**_INLINE)
def _slope(pp, RC, x, rg, w, rho, rho1, rho2, derivative):
    """f(w) = tan α(1.10) − μ'(u2) (1.8), gap h1 (1.4), on-rail flag, f'(w) (or 0)."""
    c, s = _theta(rg, rho1)
    e1 = s * rg[0, 1] + c * rg[2, 1]
    e2 = s * rg[0, 2] + c * rg[2, 2]
    n1 = e1 - rho1 * rg[1, 1]
    n2 = e2 - rho1 * rg[1, 2]
    u2 = x[1] + w * rg[1, 1] + rho * e1
    u3 = x[2] + w * rg[1, 2] + rho * e2
    ta_w = -n1 / n2
    mu, mu1, mu2 = _spline(RC, pp[P_RLO], pp[P_RINVH], pp[P_RH], pp[P_RLAST], pp[P_ROFF], u2)
    on_rail = (u2 >= pp[P_RLO]) and (u2 <= pp[P_RHI])
    f = ta_w - mu1
    h1 = u3 - mu
    df = 0.0
    if derivative:
        A = rg[2, 0]
        B = rg[0, 0]
        dth = rg[1, 0] * rho2 / (B * c - A * s)
        de1 = (c * rg[0, 1] - s * rg[2, 1]) * dth
        de2 = (c * rg[0, 2] - s * rg[2, 2]) * dth
        dn1 = de1 - rho2 * rg[1, 1]
        dn2 = de2 - rho2 * rg[1, 2]
        du2 = rg[1, 1] + rho1 * e1 + rho * de1
        df = -(dn1 * n2 - n1 * dn2) / (n2 * n2) - mu2 * du2
    return f, h1, on_rail, df


@njit(**_INLINE)
def _wheel_slope(pp, WC, RC, x, rg, w, derivative):
    rho, rho1, rho2 = _spline(WC, pp[P_WLO], pp[P_WINVH], pp[P_WH], pp[P_WLAST], pp[P_WOFF], w)
    return _slope(pp, RC, x, rg, w, rho, rho1, rho2, derivative)


@njit(**_INLINE)
def _contact_at_one(pp, WC, RC, x, rg, w, o):
    """All contact quantities at circle w (geometry.contact_at) into the packed row ``o``."""
    rho, rho1, rho2 = _spline(WC, pp[P_WLO], pp[P_WINVH], pp[P_WH], pp[P_WLAST], pp[P_WOFF], w)
    c, s = _theta(rg, rho1)
    inv = 1.0 / math.sqrt(1.0 + rho1 * rho1)
    sbeta = rho1 * inv
    for j in range(3):
        S1 = c * rg[0, j] - s * rg[2, j]  # rows of R2(ϑ) RG (1.1)
        S3 = s * rg[0, j] + c * rg[2, j]
        o[O_T + j] = S1  # rows of R1(β) R2(ϑ) RG (1.2)
        o[O_T + 3 + j] = inv * rg[1, j] + sbeta * S3
        o[O_T + 6 + j] = -sbeta * rg[1, j] + inv * S3
        o[O_Q + j] = x[j] + w * rg[1, j] + rho * S3  # (1.3)
    q1 = o[O_Q + 1]
    mu, mu1, mu2 = _spline(RC, pp[P_RLO], pp[P_RINVH], pp[P_RH], pp[P_RLAST], pp[P_ROFF], q1)
    ca = 1.0 / math.sqrt(1.0 + mu1 * mu1)
    sa = mu1 * ca
    for j in range(9):
        o[O_R + j] = 0.0
    o[O_R + 0] = 1.0  # rows of R1(α) (1.7)
    o[O_R + 4] = ca
    o[O_R + 5] = sa
    o[O_R + 7] = -sa
    o[O_R + 8] = ca
    o[O_P] = o[O_Q]
    o[O_P + 1] = q1
    o[O_P + 2] = mu
    gap = o[O_Q + 2] - mu  # (1.4)
    r = -rho
    o[O_W] = w
    o[O_THETA] = math.atan2(s, c)
    o[O_GAP] = gap
    o[O_TANA] = mu1
    o[O_ANGLE] = pp[P_SIDE] * math.atan(mu1)
    o[O_RADIUS] = r
    o[O_CWR] = inv / r  # Meusnier: cos β / r
    o[O_CWL] = rho2 * (inv * inv * inv)
    o[O_CRL] = -mu2 * (ca * ca * ca)
    ok = (w >= pp[P_DLO]) and (w <= pp[P_DHI]) and (q1 >= pp[P_RLO]) and (q1 <= pp[P_RHI])
    ok = ok and math.isfinite(gap)
    o[O_VALID] = 1.0 if ok else 0.0
    return gap


@njit(**_JIT)
def contact_at_kernel(pairs, WC, RC, x, RG, w, out, cand_w, cand_g):
    """Packed contact_at for every wheel (n_candidates = 1, candidate 0 = w)."""
    n = x.shape[0]
    for k in range(n):
        o = out[k]
        gap = _contact_at_one(pairs[k], WC, RC, x[k], RG[k], w[k], o)
        o[O_NCAND] = 1.0
        cand_w[k, :] = np.nan
        cand_g[k, :] = np.nan
        cand_w[k, 0] = w[k]
        cand_g[k, 0] = gap


@njit(**_JIT)
def _eval_points(pp, RC, scan_w, scan_wheel, k, x, rg, idx, nidx, fs, hs, oks, us, ms, ev):
    """f, h1, ok, u2, μ' at the scan points idx[:nidx] (ρ, ρ', ρ'' from the pose-independent
    grid). One loop with the slope of _slope written out: a helper taking arrays per point
    costs ~4x the arithmetic in numba's reference counting."""
    r_lo = pp[P_RLO]
    r_hi = pp[P_RHI]
    r_inv_h = pp[P_RINVH]
    r_h = pp[P_RH]
    r_last = pp[P_RLAST]
    r_off = pp[P_ROFF]
    A = rg[2, 0]
    B = rg[0, 0]
    C = rg[1, 0]
    n2_ = A * A + B * B
    inv_n2 = 1.0 / n2_  # one division per wheel: (1.9)'s roots differ from _theta by an ulp
    sb = 1.0 if B >= 0.0 else -1.0
    absB = abs(B)
    g11, g12, g21, g22, g31, g32 = rg[0, 1], rg[0, 2], rg[1, 1], rg[1, 2], rg[2, 1], rg[2, 2]
    x1 = x[1]
    x2 = x[2]
    for q in range(nidx):
        j = idx[q]
        w = scan_w[k, j]
        rho = scan_wheel[0, k, j]
        rho1 = scan_wheel[1, k, j]
        ct = C * rho1  # ϑ from (1.9), the root with cos ϑ > 0 (see _theta)
        D = math.sqrt(max(n2_ - ct * ct, 0.0))
        c = (A * ct + absB * D) * inv_n2
        s = (B * ct - sb * A * D) * inv_n2
        e1 = s * g11 + c * g31
        e2 = s * g12 + c * g32
        n1 = e1 - rho1 * g21
        n2 = e2 - rho1 * g22
        u2 = x1 + w * g21 + rho * e1
        u3 = x2 + w * g22 + rho * e2
        mu, mu1, _ = _spline(RC, r_lo, r_inv_h, r_h, r_last, r_off, u2)
        f = -n1 / n2 - mu1
        fs[j] = f
        hs[j] = u3 - mu
        oks[j] = (u2 >= r_lo) and (u2 <= r_hi) and math.isfinite(f)
        us[j] = u2
        ms[j] = mu1
        ev[j] = True


@njit(**_JIT)
def _scan(pp, RC, RB, WB, scan_w, scan_wheel, k, x, rg, j0, j1, stride, cand_margin, fs, hs,
          oks, us, ms, ev, idx):
    """Evaluate the scan grid j0 … j1-1: every point (stride 1, the numpy path's scan) or a
    coarse grid of the given stride, refined in every cell that may hold a bracket of a gap
    minimum lower than ``max(least coarse h1, 0) + cand_margin``.

    A coarse cell is skipped when (i) f keeps one strict sign through it for any f with
    |f'| ≤ L, or (ii) h1 stays above that threshold for any h1 with |h1''| ≤ K. L and K bound
    |f'| and |h1''| by the tabulated max |ρ''| of the cell's wheel profile and max |μ''| of the
    rail over the cell's u2, times the factors WHEEL_FACTOR, RAIL_FACTOR (a wheel whose pose
    leaves their range, |roll| > MAX_ROLL or |yaw| > MAX_YAW in the track frame, is scanned at
    stride 1). The brackets found are those of the fine scan, except those of gap minima above
    the threshold, which cannot be the contact (the least gap is ≤ the least coarse sample) and
    are not reported as candidates.
    """
    for j in range(j0, j1):
        ev[j] = False
    n = 0
    if stride <= 1 or abs(rg[1, 2]) > MAX_ROLL or abs(rg[1, 0]) > MAX_YAW:
        for j in range(j0, j1):
            idx[n] = j
            n += 1
        _eval_points(pp, RC, scan_w, scan_wheel, k, x, rg, idx, n, fs, hs, oks, us, ms, ev)
        return
    j = j0
    while True:
        idx[n] = j
        n += 1
        if j == j1 - 1:
            break
        j = min(j + stride, j1 - 1)
    _eval_points(pp, RC, scan_w, scan_wheel, k, x, rg, idx, n, fs, hs, oks, us, ms, ev)
    hc = np.inf
    for q in range(n):
        j = idx[q]
        if oks[j] and hs[j] < hc:
            hc = hs[j]
    threshold = max(hc, 0.0) + cand_margin
    # the cell tests, written out (helpers taking arrays cost more than the tests here)
    b_lo = pp[P_BLO]
    b_inv = pp[P_BINV]
    b_last = pp[P_BLAST]
    b_off = int(pp[P_BOFF])
    yaw = abs(rg[1, 0])
    n = 0
    ja = j0
    while ja < j1 - 1:
        jb = min(ja + stride, j1 - 1)
        need = True
        if oks[ja] != oks[jb]:
            need = True  # the rail edge lies inside: its last on-rail sample matters
        elif not oks[ja]:
            need = False  # off the rail at both ends: the rail head is far wider than a cell
        elif (fs[ja] < 0.0) == (fs[jb] < 0.0):
            fa = fs[ja]
            fb = fs[jb]
            wb = 0.0
            for j in range(ja, jb):
                wb = max(wb, WB[k, j])
            # rail bins over [u2a, u2b] (u2 is monotonic in w between two samples)
            u_lo = min(us[ja], us[jb]) - RAIL_PAD
            u_hi = max(us[ja], us[jb]) + RAIL_PAD
            i0 = int(min(max(math.floor((u_lo - b_lo) * b_inv), 0.0), b_last))
            i1 = int(min(max(math.floor((u_hi - b_lo) * b_inv), 0.0), b_last))
            rb = 0.0
            convex = True
            for i in range(i0, i1 + 1):
                rb = max(rb, RB[b_off + i, 0])
                convex = convex and RB[b_off + i, 1] <= 0.0
            dw = scan_w[k, jb] - scan_w[k, ja]
            # (i) f keeps its strict sign through the cell if |f'| ≤ L
            L = WHEEL_FACTOR * wb + RAIL_FACTOR * rb
            if abs(fa) + abs(fb) - L * dw > 0.0:
                need = False
            elif convex:
                # μ' is non-increasing on a convex rail and u2 increases with w (X2 ≈ I2):
                # through the cell μ' ∈ [μ'(u2b), μ'(u2a)] and only tan α_w needs a Lipschitz
                # bound; CONVEX_SLACK covers μ'' ≤ CONVEX_TOL instead of ≤ 0
                ta = fa + ms[ja]
                tb = fb + ms[jb]
                lw = WHEEL_FACTOR * wb * dw
                if fa >= 0.0 and 0.5 * (ta + tb - lw) - ms[ja] > CONVEX_SLACK:
                    need = False
                elif fa < 0.0 and 0.5 * (ta + tb + lw) - ms[jb] < -CONVEX_SLACK:
                    need = False
            if need:
                # (ii) h1 ≥ min(h1a, h1b) − K Δw²/8 with |h1''| ≤ K stays above the threshold
                yw = yaw * wb
                K = WHEEL_FACTOR * wb + RAIL_FACTOR * RAIL_FACTOR * rb + yw * yw
                need = min(hs[ja], hs[jb]) - 0.125 * K * dw * dw <= threshold
        if need:
            for j in range(ja + 1, jb):
                idx[n] = j
                n += 1
        ja = jb
    _eval_points(pp, RC, scan_w, scan_wheel, k, x, rg, idx, n, fs, hs, oks, us, ms, ev)


@njit(**_JIT)
def solve_kernel(pairs, WC, RC, RB, WB, scan_w, scan_wheel, scan_window, scan_margin, stride,
                 cand_margin, x, RG, warm_w, use_warm, tol, max_iter, width_tol, edge_tol, out,
                 cand_w, cand_g):
    """The §1.2.1 search of every wheel into ``out`` (n, N_OUT), ``cand_w``, ``cand_g`` (n, K).

    ``warm_w`` (n, K') holds the previous candidates (NaN-padded); they start the Newton
    iterations in the brackets that contain them. Read only if ``use_warm``. ``stride`` > 1
    scans a coarse grid and refines it only where a root can hide (see ``_scan``); RB, WB are
    the rail |μ''| bins and the per-cell wheel |ρ''| bounds (n, m − 1).
    """
    n = x.shape[0]
    m = scan_w.shape[1]
    fs = np.empty(m)
    hs = np.empty(m)
    oks = np.zeros(m, dtype=np.bool_)
    us = np.empty(m)
    ms = np.empty(m)
    idx = np.empty(m, dtype=np.int64)
    ev = np.zeros(m, dtype=np.bool_)
    roots = np.empty(m)
    gaps = np.empty(m)
    k_cand = cand_w.shape[1]
    prev = np.empty(max(warm_w.shape[1], 1))
    for k in range(n):
        pp = pairs[k]
        xk = x[k]
        rg = RG[k]
        nprev = 0
        if use_warm:
            for j in range(warm_w.shape[1]):
                v = warm_w[k, j]
                if v == v:
                    prev[nprev] = v
                    nprev += 1
        # --- scan: the window of the grid above the rail, or the whole grid
        j0 = 0
        j1 = m
        if scan_window < m:
            dw = (pp[P_DHI] - pp[P_DLO]) / (m - 1)
            wa = (pp[P_RLO] - xk[1] - pp[P_RHOREF] * rg[2, 1]) / rg[1, 1]
            off = math.floor((wa - pp[P_DLO]) / dw) - scan_margin
            off = min(max(off, 0.0), float(m - scan_window))
            j0 = int(off)
            j1 = j0 + scan_window
        while True:  # one call site: the window, then (rail at a window edge) the whole grid
            _scan(pp, RC, RB, WB, scan_w, scan_wheel, k, xk, rg, j0, j1, stride, cand_margin, fs,
                  hs, oks, us, ms, ev, idx)
            lost = (oks[j0] and j0 > 0) or (oks[j1 - 1] and j1 < m)
            if not lost:
                break
            j0 = 0
            j1 = m
        # --- brackets of rising sign changes, refined by safeguarded Newton
        nb = 0
        h1m = np.inf
        for j in range(j0, j1):
            if ev[j] and oks[j] and hs[j] < h1m:
                h1m = hs[j]
        for j in range(j0, j1 - 1):
            if not (ev[j] and ev[j + 1]):
                continue
            if not (fs[j] < 0.0 and fs[j + 1] >= 0.0 and oks[j] and oks[j + 1]):
                continue
            a = scan_w[k, j]
            b = scan_w[k, j + 1]
            fa = fs[j]
            fb = fs[j + 1]
            w = a - fa * (b - a) / (fb - fa)  # regula falsi
            for i in range(nprev):
                if prev[i] > a and prev[i] < b:
                    w = prev[i]
                    break
            h1 = 0.0
            for _ in range(max_iter):
                f, h, _on, df = _wheel_slope(pp, WC, RC, xk, rg, w, True)
                h1 = h
                if abs(f) < tol or (b - a) < width_tol:
                    break
                if f < 0.0:
                    a = w
                    fa = f
                else:
                    b = w
                    fb = f
                wn = w - f / df
                if not ((wn > a) and (wn < b) and (df > 0.0)):
                    wn = 0.5 * (a + b)  # safeguard: guaranteed halving
                w = wn
            # insertion by gap, stable (ties keep scan order, as np.lexsort)
            i = nb
            while i > 0 and gaps[i - 1] > h1:
                gaps[i] = gaps[i - 1]
                roots[i] = roots[i - 1]
                i -= 1
            gaps[i] = h1
            roots[i] = w
            nb += 1
        o = out[k]
        if nb > 0:
            best_w = roots[0]
            best_g = gaps[0]
        else:
            best_w = 0.5 * (pp[P_DLO] + pp[P_DHI])
            best_g = np.inf
        _contact_at_one(pp, WC, RC, xk, rg, best_w, o)
        edge = h1m < best_g - edge_tol  # a scan sample below the best minimum: domain end
        if nb == 0 or edge:
            o[O_VALID] = 0.0
        o[O_NCAND] = nb
        for j in range(k_cand):
            if j < nb:
                cand_w[k, j] = roots[j]
                cand_g[k, j] = gaps[j]
            else:
                cand_w[k, j] = np.nan
                cand_g[k, j] = np.nan
