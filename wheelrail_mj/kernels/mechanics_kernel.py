"""numba kernels of the per-step contact mechanics: the formulas of :mod:`wheelrail_mj.mechanics`.

* :func:`mechanics_kernel`: creepages (1.27–1.29), the Hertz ellipse (hertz.py: same tables of
  log(A/B) → log(b/a), (K − E)/m and K, same linear interpolation as ``np.interp``), Kalker's
  coefficients (kalker.py: the same cached per-ν lookup table, ``fast_table``) and the linear
  (1.30), Shen–Hedrick–Elkins or Johnson–Vermeulen law (saturation.py), one loop over contacts;
* :func:`fastsim_kernel`: Kalker's FASTSIM on the grids of fastsim.py.

The arithmetic follows the numpy expressions operation by operation, so results agree to
rounding (FASTSIM sums its strips in another order and takes |t| as sqrt(t0² + t1²) instead of
hypot: ~1e-15 relative).

Packed output of :func:`mechanics_kernel`: columns ``M_*`` below, one row per contact.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wheelrail_mj.kernels.layout import (  # noqa: F401 - the packed mechanics columns
    M_A,
    M_A_OVER_B,
    M_APPROACH,
    M_B,
    M_CONFORMAL,
    M_EPS,
    M_FX,
    M_FY,
    M_K11,
    M_K22,
    M_K23,
    M_K33,
    M_MZ,
    M_P0,
    M_SPEED,
    M_XI_SP,
    M_XI_X,
    M_XI_Y,
    N_MECH,
)

LAW_CODES = {"linear": 0, "shen-hedrick-elkins": 1, "johnson-vermeulen": 2, "fastsim": 3}
#: error codes: which input was not finite (the numpy path is rerun to raise its message)
ERR_NONE, ERR_NONFINITE, ERR_NEGATIVE = 0, 1, 2

_JIT = dict(cache=True, fastmath=False, error_model="numpy", nogil=True)


@njit(**_JIT)
def _interp(x, xp, fp):
    """np.interp for increasing xp (same formula slope·(x − xp[j]) + fp[j])."""
    n = xp.shape[0]
    if x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:  # xp[lo] <= x < xp[hi]
        mid = (lo + hi) >> 1
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    if xp[lo] == x:
        return fp[lo]
    slope = (fp[lo + 1] - fp[lo]) / (xp[lo + 1] - xp[lo])
    return slope * (x - xp[lo]) + fp[lo]


@njit(**_JIT)
def _hertz_row(o, N, kwr, kwl, krl, krr, hz_c, e_star, log_ratio, log_axis, ke_over_m, k_of_m,
               curv_min, ratio_max, tiny_area):
    """Hertz ellipse of one contact (hertz.hertz_contact) into row o; False if an input is
    not finite."""
    A = 0.5 * (kwr + krr) + 0.0 * N
    B = 0.5 * (kwl + krl)
    if not math.isfinite(A + B + N):
        return False
    big = max(max(A, B), curv_min)
    floor = max(big / ratio_max, curv_min)
    o[M_CONFORMAL] = 1.0 if (A < floor or B < floor) else 0.0
    A_eff = max(A, floor)
    B_eff = max(B, floor)
    a_is_major = A_eff <= B_eff  # long axis along the smaller relative curvature
    c_min = min(A_eff, B_eff)
    c_max = max(A_eff, B_eff)
    log_r = math.log(c_max / c_min)
    kk = math.exp(_interp(log_r, log_ratio, log_axis))
    load = max(N, 0.0)
    major = np.cbrt(hz_c * load * _interp(log_r, log_ratio, ke_over_m) / c_min)
    minor = major * kk
    area = major * minor
    p0 = (1.5 / np.pi) * load / (area + tiny_area)
    o[M_P0] = p0
    o[M_APPROACH] = p0 * minor * _interp(log_r, log_ratio, k_of_m) / e_star
    if a_is_major:
        o[M_A] = major
        o[M_B] = minor
        o[M_A_OVER_B] = 1.0 / kk
    else:
        o[M_A] = minor
        o[M_B] = major
        o[M_A_OVER_B] = kk
    return True


# parameter vector ``par`` of mechanics_kernel
(Q_VMIN, Q_ESTAR, Q_G, Q_CURVMIN, Q_RATIOMAX, Q_TINYAREA, Q_S0, Q_INVDS, Q_XMAX, Q_TINYAXIS,
 Q_MUNFLOOR, Q_USAT, Q_LAW, Q_CREEP, Q_HERTZ, Q_FORCES, Q_TINYTRACTION, Q_FFLOOR) = range(18)
N_PAR = 18
# rows of the FASTSIM grid array (8, nx, ny): fastsim_grid.Grid step, step_x, pz, weights, ŷ, rot
G_STEP, G_STEPX, G_PZ, G_W, G_WX, G_WY, G_Y, G_ROT = range(8)
#: as fastsim._ON_BOUND: |t| ≥ (1 − this) g at the previous element means it was slipping
_ON_BOUND = 1.0e-9
#: as fastsim._SMALL_TURN: smaller increments keep the traction's direction
_SMALL_TURN = 1.0e-12
#: as fastsim._Z_MAX: cap of the slip-zone decay exponent
_Z_MAX = 300.0


@njit(**_JIT)
def _rotated(p0, p1, pn, d0, d1, dn, decay, g, tiny):
    """fastsim._rotated for one element: the slip-zone traction of magnitude g, the direction
    of p (|p| = pn) turned exactly toward the rigid-slip increment d (|d| = dn)."""
    dot = d0 * p0 + d1 * p1
    cross = d0 * p1 - d1 * p0
    norm = dn * pn
    if dot >= 0.0:
        u = cross / ((norm + dot + tiny) * decay)
        h_form = True
    else:
        u = cross * decay / (norm - dot + tiny)
        h_form = abs(u) >= 1.0
        if h_form:
            u = 1.0 / u
    uu = u * u
    w0 = (1.0 - uu) if h_form else (uu - 1.0)
    w1 = 2.0 * u
    sc = g / ((dn + tiny) * (1.0 + uu))
    return sc * (d0 * w0 - d1 * w1), sc * (d1 * w0 + d0 * w1)


@njit(**_JIT)
def _fastsim_one(xi_x, xi_y, xi_sp, N, a, b, c11, c22, c23, G, mu, grid, tiny_axis,
                 tiny_traction, t0, t1):
    """FASTSIM (fastsim.fastsim) of one contact: (fx, fy, mz) on the wheel.

    t0, t1: (ny,) work arrays. The march goes element row by element row over all strips at
    once (as the numpy loop does), so the strips' independent recurrences overlap in the CPU.
    """
    nx = grid.shape[1]
    ny = grid.shape[2]
    a_s = a + tiny_axis
    b_s = b + tiny_axis
    sab = math.sqrt(a_s * b_s)
    kx = (0.375 * G) * c11 * xi_x
    ky = (0.375 * G) * c22 * xi_y
    ks = (4.0 * G / np.pi) * c23 * sab * xi_sp
    kb = ks * (b_s / a_s)
    load = max(N, 0.0) * mu / (a_s * b_s)
    r0 = 0.0
    r1 = 0.0
    r1x = 0.0
    r0y = 0.0
    for j in range(ny):
        t0[j] = 0.0
        t1[j] = 0.0
    inv_load = 1.0 / (load + tiny_traction)
    for i in range(nx):  # from the leading edge: the slip at i needs the traction at i-1
        for j in range(ny):
            sx = kx - kb * grid[G_Y, 0, j]
            d0 = -grid[G_STEP, i, j] * sx
            d1 = -(grid[G_STEP, i, j] * ky + grid[G_STEPX, i, j] * ks)
            p0 = t0[j]
            p1 = t1[j]
            u0 = p0 + d0
            u1 = p1 + d1
            # |t| written out (np.hypot in numpy: the same to an ulp, a third of the cost)
            m = math.sqrt(u0 * u0 + u1 * u1) + tiny_traction
            g = grid[G_PZ, i, j] * load
            rot = grid[G_ROT, i, j]
            turned = False
            if m > g and rot >= 0.0 and i > 0:  # slipping at i: and at i - 1?
                pn = math.sqrt(p0 * p0 + p1 * p1)
                dn = math.sqrt(d0 * d0 + d1 * d1)
                if pn >= (1.0 - _ON_BOUND) * (grid[G_PZ, i - 1, j] * load) and \
                        dn > _SMALL_TURN * pn:
                    z = dn * (rot * inv_load)
                    u0, u1 = _rotated(p0, p1, pn, d0, d1, dn, math.exp(min(z, _Z_MAX)), g,
                                      tiny_traction)
                    turned = True
            if not turned:
                m = min(g / m, 1.0)
                u0 = u0 * m
                u1 = u1 * m
            t0[j] = u0
            t1[j] = u1
            r0 += u0 * grid[G_W, i, j]
            r1 += u1 * grid[G_W, i, j]
            r1x += u1 * grid[G_WX, i, j]
            r0y += u0 * grid[G_WY, i, j]
    area = a_s * b_s
    return r0 * area, r1 * area, (r1x * a_s - r0y * b_s) * area


@njit(**_JIT)
def mechanics_kernel(v, om, T, vf, normal, kwr, kwl, krl, krr, mu, par, htab, ktab, grid, out):
    """Creepages, Hertz, Kalker and the law of every contact into ``out`` (n, N_MECH).

    n = out.shape[0]; every 1-D input (vf, normal, curvatures, mu) has length n or 1
    (broadcast). ``par`` (N_PAR,): constants and the
    stage flags: creep (creepages from v, om, T, vf), hertz (the ellipse from the curvatures
    and the normal force), forces (Kalker + law Q_LAW: 0 linear, 1 SHE, 2 JV, 3 FASTSIM on
    ``grid``); a stage switched off reads its inputs from ``out`` (given by the caller).
    ``htab`` (4, m): hertz_data.LOG_RATIO, LOG_AXIS, KE_OVER_M, K_OF_M; ``ktab`` (nodes, 8):
    kalker.fast_table(ν) values and differences. Returns an ERR_* code (the checks of the
    numpy functions; nothing is raised here).
    """
    n = out.shape[0]
    lvf = vf.shape[0] - 1
    ln = normal.shape[0] - 1
    lwr = kwr.shape[0] - 1
    lwl = kwl.shape[0] - 1
    lrl = krl.shape[0] - 1
    lrr = krr.shape[0] - 1
    lmu = mu.shape[0] - 1
    v_min = par[Q_VMIN]
    e_star = par[Q_ESTAR]
    G = par[Q_G]
    law = int(par[Q_LAW])
    creep = par[Q_CREEP] != 0.0
    hertz = par[Q_HERTZ] != 0.0
    forces = par[Q_FORCES] != 0.0
    third = 1.0 / 3.0
    c27 = 1.0 / 27.0
    hz_c = 3.0 / (2.0 * np.pi * e_star)
    inv_G = 1.0 / G
    t0 = np.empty(grid.shape[2])
    t1 = np.empty(grid.shape[2])
    for k in range(n):
        o = out[k]
        if creep:
            vx = v[k, 0] * T[k, 0, 0] + v[k, 1] * T[k, 0, 1] + v[k, 2] * T[k, 0, 2]
            vy = v[k, 0] * T[k, 1, 0] + v[k, 1] * T[k, 1, 1] + v[k, 2] * T[k, 1, 2]
            wz = om[k, 0] * T[k, 2, 0] + om[k, 1] * T[k, 2, 1] + om[k, 2] * T[k, 2, 2]
            vfk = vf[min(k, lvf)]
            if not (math.isfinite(vx + vy + wz) and math.isfinite(vfk)):
                return ERR_NONFINITE
            speed = math.sqrt(vfk * vfk + v_min * v_min)
            inv = 1.0 / speed
            o[M_XI_X] = vx * inv
            o[M_XI_Y] = vy * inv
            o[M_XI_SP] = wz * inv
            o[M_SPEED] = speed
        N = normal[min(k, ln)]
        if hertz:
            if not _hertz_row(o, N, kwr[min(k, lwr)], kwl[min(k, lwl)], krl[min(k, lrl)],
                              krr[min(k, lrr)], hz_c, e_star,
                              htab[0], htab[1], htab[2], htab[3], par[Q_CURVMIN],
                              par[Q_RATIOMAX], par[Q_TINYAREA]):
                return ERR_NONFINITE
        if not forces:
            continue
        a = o[M_A]
        b = o[M_B]
        xi_x = o[M_XI_X]
        xi_y = o[M_XI_Y]
        xi_sp = o[M_XI_SP]
        muk = mu[min(k, lmu)]
        if not math.isfinite(xi_x + xi_y + xi_sp + N + a + b + muk):
            return ERR_NONFINITE
        if min(min(a, b), muk) < 0.0:
            return ERR_NEGATIVE
        # --- Kalker coefficients (kalker.kalker_coefficients_fast) and stiffnesses (laws.py)
        x = math.log((a + par[Q_TINYAXIS]) / (b + par[Q_TINYAXIS]))
        x -= par[Q_S0]
        x *= par[Q_INVDS]
        x = min(max(x, 0.0), par[Q_XMAX])
        i = int(x)
        x -= i
        c11 = ktab[i, 0] + ktab[i, 4] * x
        c22 = ktab[i, 1] + ktab[i, 5] * x
        c23 = ktab[i, 2] + ktab[i, 6] * x
        c33 = ktab[i, 3] + ktab[i, 7] * x
        gab = G * (a * b)
        sab = math.sqrt(a * b)
        k11 = gab * c11
        k22 = gab * c22
        k23 = (gab * sab) * c23
        k33 = (gab * gab * inv_G) * c33
        # --- the law (laws.creep_forces, saturation.cubic_secant, fastsim.fastsim)
        fx = -k11 * xi_x
        if law == 2:  # Johnson–Vermeulen: no spin
            k23 = 0.0
            k33 = 0.0
            fy = -k22 * xi_y
            mz = 0.0
        else:
            fy = -k22 * xi_y - k23 * xi_sp
            mz = k23 * xi_y - k33 * xi_sp
        eps = 1.0
        if law == 3:
            f_lin = math.sqrt(fx * fx + fy * fy)
            fx, fy, mz = _fastsim_one(xi_x, xi_y, xi_sp, N, a, b, c11, c22, c23, G, muk, grid,
                                      par[Q_TINYAXIS], par[Q_TINYTRACTION], t0, t1)
            if f_lin > par[Q_FFLOOR]:
                eps = math.sqrt(fx * fx + fy * fy) / max(f_lin, par[Q_FFLOOR])
        elif law != 0:
            u = math.sqrt(fx * fx + fy * fy) / max(muk * max(N, 0.0), par[Q_MUNFLOOR])
            if u < par[Q_USAT]:
                eps = 1.0 - u * third + u * u * c27
            else:
                eps = 1.0 / max(u, par[Q_USAT])
            fx = eps * fx
            fy = eps * fy
            mz = eps * mz
        o[M_FX] = fx
        o[M_FY] = fy
        o[M_MZ] = mz
        o[M_EPS] = eps
        o[M_K11] = k11
        o[M_K22] = k22
        o[M_K23] = k23
        o[M_K33] = k33
    return ERR_NONE


@njit(**_JIT)
def fastsim_kernel(xi_x, xi_y, xi_sp, normal, a, b, c11, c22, c23, G, mu, grid, tiny_axis,
                   tiny_traction, out):
    """FASTSIM (fastsim.fastsim) of every contact: out (n, 3) = fx, fy, mz on the wheel.
    ``mu`` has length n or 1; ``grid`` as in mechanics_kernel."""
    nmu = mu.shape[0]
    nn = normal.shape[0]
    t0 = np.empty(grid.shape[2])
    t1 = np.empty(grid.shape[2])
    for k in range(a.shape[0]):
        fx, fy, mz = _fastsim_one(xi_x[k], xi_y[k], xi_sp[k], normal[min(k, nn - 1)], a[k],
                                  b[k], c11[k], c22[k], c23[k], G, mu[min(k, nmu - 1)], grid,
                                  tiny_axis, tiny_traction, t0, t1)
        out[k, 0] = fx
        out[k, 1] = fy
        out[k, 2] = mz
