"""Test oracle of the sparse solve: ``solve_system_sparse``, the Woodbury solve over MuJoCo's
sparse factor one right-hand side at a time (the form the chain solve
:func:`wheelrail_mj._solver_sparse.solve_system_chain` replaced). Production runs the chain solve;
this kernel stays only to check it (tests/test_perf_solve_chain.py): the same equations written
the plain way, the same results to round-off.
"""

from __future__ import annotations

import numpy as np

from wheelrail_mj._solver_sparse import (
    chol_solve,
    factor_tree,
    free_velocity,
    half,
    halfsolve_rows,
    layer_solve,
    solve_full,
)
from wheelrail_mj.jit import jit as _jit


@_jit
def solve_system_sparse(LD, LDinv, Mvals, rownnz, rowadr, colind, dof_parent, dof_tree, ntree,
                        nefc, sparse, efc_rownnz, efc_rowadr, efc_colind, efc_J, efc_D,
                        efc_state, quadratic, damping, use_damping, h, a0, qvel, Fsrc, f_idx,
                        Rsrc, r_idx,
                        row_body, chain_adr, chain_len, chain_dofs, kn, b_normal, E, implicit,
                        Jc_qvel, theta_min, want_dqacc, efc_force, solve_a0, qacc_smooth,
                        efc_aref, stiffness_out):
    """[λ (kn); F (3n)]: the equations of ``solve_system_kernel`` (:mod:`_solver_jit`) with the
    Woodbury form of H⁻¹ over MuJoCo's sparse factor (module docstring).

    Parameters
    ----------
    LD, LDinv : (nC,), (nv,)   MuJoCo's ``qLD``, ``qLDiagInv`` (factor of M, current step)
    Mvals : (nC,)              MuJoCo's sparse ``M`` (same layout), for K and M a0
    rownnz, rowadr, colind     ``M_rownnz``, ``M_rowadr``, ``M_colind``
    dof_parent, dof_tree : (nv,) int;  ntree : int
    nefc, sparse, efc_*        MuJoCo's constraint rows; active: ``efc_state == quadratic``
    damping : (nv,)            ``dof_damping``; use_damping: K = M + h diag(damping)
    h : float [s];  a0, qvel : (nv,)
    Fsrc, f_idx                force rows: row r is ``Fsrc[f_idx[r]]`` (no copies of the
                               (6n, nv) row buffer; first kn: normal, then 3 per wheel)
    Rsrc, r_idx                rate rows: ``Rsrc[r_idx[r]]``, or the force row where r_idx < 0
    row_body : (k,) int        the body whose dof chain carries each row
    chain_adr, chain_len, chain_dofs : :func:`body_chains`
    kn, b_normal (kn,), E (n, 3, 3), implicit, Jc_qvel (3n,), theta_min : as in
                               ``solve_system_kernel`` (θ-method creep rows, θ per wheel from
                               the Gershgorin bound of its island's creep block: the other
                               islands' entries are exactly zero)
    want_dqacc : bool          also return ``H⁻¹ Fᵀ [λ; F]``, the change of MuJoCo's qacc by
                               the layer's forces (for the integrator shortcut of the solver);
                               then ``efc_force`` (nefc,) of the active rows is updated in place
                               by ``−D C dqacc`` (MuJoCo's quadratic-row force at the new qacc)
    solve_a0 : bool            MuJoCo's constraint solve is not run: all rows are equality rows
                               (quadratic), a0 is computed here from ``qacc_smooth`` (nv,) and
                               ``efc_aref`` (nefc,) (the a0 argument is ignored), dqacc is then
                               the whole qacc (a0 + H⁻¹ Fᵀ sol) and efc_force is written whole

    Returns
    -------
    sol : (k,)                 [λ (kn); F (3n)]
    dqacc : (nv,)              ``H⁻¹ Fᵀ sol`` (zeros unless want_dqacc)
    """
    nv = qvel.shape[0]
    k = f_idx.shape[0]
    # --- factor of K (M with the integrator's implicit damping), else K = M
    if use_damping:
        LK = Mvals.copy()
        LKinv = np.empty(nv)
        for i in range(nv):
            LK[rowadr[i] + rownnz[i] - 1] += h * damping[i]
        factor_tree(LK, LKinv, rownnz, rowadr, colind)
    else:
        LK = LD
        LKinv = LDinv
    # --- islands: trees joined by active MuJoCo rows (union-find)
    parent = np.arange(ntree)
    act = np.zeros(nefc, dtype=np.int64)
    nc = 0
    for r in range(nefc):
        if not solve_a0 and efc_state[r] != quadratic:
            continue
        act[nc] = r
        nc += 1
        t0 = -1
        if sparse:
            for p in range(efc_rowadr[r], efc_rowadr[r] + efc_rownnz[r]):
                t = dof_tree[efc_colind[p]]
                while parent[t] != t:
                    t = parent[t]
                if t0 < 0:
                    t0 = t
                elif t != t0:
                    parent[t] = t0
        else:
            for c in range(nv):
                if efc_J[r * nv + c] == 0.0:
                    continue
                t = dof_tree[c]
                while parent[t] != t:
                    t = parent[t]
                if t0 < 0:
                    t0 = t
                elif t != t0:
                    parent[t] = t0
    for t in range(ntree):
        root = t
        while parent[root] != root:
            root = parent[root]
        parent[t] = root
    # --- active rows C: ancestor-closed supports, L⁻ᵀ with M's and K's factors
    mark = np.zeros(nv, dtype=np.bool_)
    c_sadr = np.zeros(nc + 1, dtype=np.int64)
    c_supp = np.empty(max(nc * nv, 1), dtype=np.int64)
    c_tree = np.zeros(nc, dtype=np.int64)
    w = np.zeros(nv)
    wk = np.zeros(nv)
    zc_m = np.empty(max(nc * nv, 1))
    zc_k = np.empty(max(nc * nv, 1))
    for q in range(nc):
        r = act[q]
        s0 = c_sadr[q]
        cnt = 0
        if sparse:
            p0 = efc_rowadr[r]
            for p in range(p0, p0 + efc_rownnz[r]):
                j = efc_colind[p]
                w[j] += efc_J[p]
                while j >= 0 and not mark[j]:
                    mark[j] = True
                    c_supp[s0 + cnt] = j
                    cnt += 1
                    j = dof_parent[j]
        else:
            for c in range(nv):
                v = efc_J[r * nv + c]
                if v == 0.0:
                    continue
                w[c] = v
                j = c
                while j >= 0 and not mark[j]:
                    mark[j] = True
                    c_supp[s0 + cnt] = j
                    cnt += 1
                    j = dof_parent[j]
        seg = np.sort(c_supp[s0: s0 + cnt])[::-1]
        for p in range(cnt):
            j = seg[p]
            c_supp[s0 + p] = j
            mark[j] = False
            wk[j] = w[j]
        c_sadr[q + 1] = s0 + cnt
        c_tree[q] = parent[dof_tree[seg[0]]] if cnt > 0 else 0
        half(LD, rownnz, rowadr, colind, w, c_supp, s0, s0 + cnt)
        half(LK, rownnz, rowadr, colind, wk, c_supp, s0, s0 + cnt)
        for p in range(cnt):
            j = c_supp[s0 + p]
            zc_m[s0 + p] = w[j]
            zc_k[s0 + p] = wk[j]
            w[j] = 0.0
            wk[j] = 0.0
    # --- MuJoCo's own solve without the layer's forces (solve_a0): with equality rows only,
    # Newton's cost is quadratic and its minimiser is a0 = a_smooth − M⁻¹Cᵀ S⁻¹ (C a_smooth −
    # aref), MuJoCo's efc_force = −S⁻¹ (C a_smooth − aref)
    lam0 = np.zeros(nc)
    if solve_a0:
        a0 = qacc_smooth.copy()
        if nc:
            loc0 = np.zeros(nv, dtype=np.int64)
            wv0 = np.zeros(nv)
            for t in range(ntree):
                if parent[t] != t:
                    continue
                ci0 = np.empty(nc, dtype=np.int64)
                ncg = 0
                for q in range(nc):
                    if c_tree[q] == t:
                        ci0[ncg] = q
                        ncg += 1
                if ncg == 0:
                    continue
                ng = 0
                for j in range(nv):
                    if parent[dof_tree[j]] == t:
                        loc0[j] = ng
                        ng += 1
                Z0 = np.zeros((ncg, ng))
                Z1 = np.zeros((ncg, ng))
                for a_ in range(ncg):
                    q = ci0[a_]
                    for p in range(c_sadr[q], c_sadr[q + 1]):
                        j = c_supp[p]
                        Z0[a_, loc0[j]] = zc_m[p]
                        Z1[a_, loc0[j]] = zc_m[p] * LDinv[j]
                S0 = Z1 @ Z0.T
                y0 = np.empty((ncg, 1))
                for a_ in range(ncg):
                    r = act[ci0[a_]]
                    S0[a_, a_] += 1.0 / efc_D[r]
                    acc = 0.0
                    if sparse:
                        for p in range(efc_rowadr[r], efc_rowadr[r] + efc_rownnz[r]):
                            acc += efc_J[p] * qacc_smooth[efc_colind[p]]
                    else:
                        for c in range(nv):
                            acc += efc_J[r * nv + c] * qacc_smooth[c]
                    y0[a_, 0] = acc - efc_aref[r]
                l0 = chol_solve(S0, y0)
                for a_ in range(ncg):
                    q = ci0[a_]
                    r = act[q]
                    lam0[q] = l0[a_, 0]
                    if sparse:
                        for p in range(efc_rowadr[r], efc_rowadr[r] + efc_rownnz[r]):
                            wv0[efc_colind[p]] += efc_J[p] * l0[a_, 0]
                    else:
                        for c in range(nv):
                            wv0[c] += efc_J[r * nv + c] * l0[a_, 0]
            solve_full(LD, LDinv, rownnz, rowadr, colind, wv0)
            for j in range(nv):
                a0[j] -= wv0[j]
    # --- free velocity v + h K⁻¹ M a0 (Euler's update without the layer's forces)
    vfree = free_velocity(qvel, a0, use_damping, h, Mvals, LK, LKinv, rownnz, rowadr, colind)
    # --- layer rows on their chains: L⁻ᵀ of F (M and K factors) and of R (K factor)
    r_adr = np.zeros(k + 1, dtype=np.int64)
    for r in range(k):
        r_adr[r + 1] = r_adr[r] + chain_len[row_body[r]]
    zf_m = np.empty(r_adr[k])
    zf_k = np.empty(r_adr[k])
    zr_k = np.empty(r_adr[k])
    halfsolve_rows(LD, rownnz, rowadr, colind, Fsrc, f_idx, row_body, chain_adr, chain_len,
                    chain_dofs, w, zf_m, r_adr)
    halfsolve_rows(LK, rownnz, rowadr, colind, Fsrc, f_idx, row_body, chain_adr, chain_len,
                    chain_dofs, w, zf_k, r_adr)
    # rate rows equal to their force rows (all creep rows; normal rows off cant ramps) share
    # the half-solve
    for r in range(k):
        b = row_body[r]
        a = chain_adr[b]
        n = chain_len[b]
        o = r_adr[r]
        ri_ = r_idx[r]
        fi_ = f_idx[r]
        same = True
        if ri_ >= 0:
            for p in range(n):
                j = chain_dofs[a + p]
                if Rsrc[ri_, j] != Fsrc[fi_, j]:
                    same = False
                    break
        if same:
            for p in range(n):
                zr_k[o + p] = zf_k[o + p]
            continue
        for p in range(n):
            j = chain_dofs[a + p]
            w[j] = Rsrc[ri_, j]
        half(LK, rownnz, rowadr, colind, w, chain_dofs, a, a + n)
        for p in range(n):
            j = chain_dofs[a + p]
            zr_k[o + p] = w[j]
            w[j] = 0.0
    r_tree = np.empty(k, dtype=np.int64)
    for r in range(k):
        b = row_body[r]
        r_tree[r] = parent[dof_tree[chain_dofs[chain_adr[b]]]] if chain_len[b] > 0 else -1
    # rate rows times the free velocity
    Jv = np.zeros(k)
    for r in range(k):
        b = row_body[r]
        a = chain_adr[b]
        acc = 0.0
        for p in range(chain_len[b]):
            j = chain_dofs[a + p]
            acc += (Rsrc[r_idx[r], j] if r_idx[r] >= 0 else Fsrc[f_idx[r], j]) * vfree[j]
        Jv[r] = acc
    # --- island by island: JG, the layer system and its solution
    sol = np.zeros(k)
    loc = np.zeros(nv, dtype=np.int64)
    # S of every island, kept for dqacc: blocks in S_flat, the island's rows in isl_ci
    S_flat = np.zeros(max(nc * nc, 1))
    isl_ci = np.empty(max(nc, 1), dtype=np.int64)
    isl_n = np.zeros(ntree, dtype=np.int64)
    isl_off = np.zeros(ntree, dtype=np.int64)
    isl_cadr = np.zeros(ntree, dtype=np.int64)
    s_used = 0
    c_used = 0
    done = np.zeros(ntree, dtype=np.bool_)
    for t in range(ntree):
        g = parent[t]
        if done[g]:
            continue
        done[g] = True
        ri = np.empty(k, dtype=np.int64)
        kg = 0
        for r in range(k):
            if r_tree[r] == g:
                ri[kg] = r
                kg += 1
        if kg == 0:
            continue
        ci = np.empty(max(nc, 1), dtype=np.int64)
        ncg = 0
        for q in range(nc):
            if c_tree[q] == g:
                ci[ncg] = q
                ncg += 1
        # the island's dofs, local index loc (dense island-local products run through BLAS)
        ng = 0
        for j in range(nv):
            if parent[dof_tree[j]] == g:
                loc[j] = ng
                ng += 1
        dinv_k = np.empty(ng)
        dinv_m = np.empty(ng)
        for j in range(nv):
            if parent[dof_tree[j]] == g:
                dinv_k[loc[j]] = LKinv[j]
                dinv_m[loc[j]] = LDinv[j]
        ZR = np.zeros((kg, ng))  # (L_K⁻ᵀ Rᵀ)ᵀ D_K⁻¹
        ZF = np.zeros((kg, ng))  # (L_K⁻ᵀ Fᵀ)ᵀ
        ZFm = np.zeros((kg, ng))  # (L_M⁻ᵀ Fᵀ)ᵀ
        for a_ in range(kg):
            r = ri[a_]
            b = row_body[r]
            ca = chain_adr[b]
            o = r_adr[r]
            for p in range(chain_len[b]):
                c = loc[chain_dofs[ca + p]]
                ZR[a_, c] = zr_k[o + p] * dinv_k[c]
                ZF[a_, c] = zf_k[o + p]
                ZFm[a_, c] = zf_m[o + p]
        # JG/h = R K⁻¹ Fᵀ − (R K⁻¹ Cᵀ) S⁻¹ (C M⁻¹ Fᵀ)
        JG = ZR @ ZF.T
        if ncg:
            ZCm = np.zeros((ncg, ng))  # (L_M⁻ᵀ Cᵀ)ᵀ D_M⁻¹
            ZCm0 = np.zeros((ncg, ng))  # (L_M⁻ᵀ Cᵀ)ᵀ
            ZCk = np.zeros((ncg, ng))  # (L_K⁻ᵀ Cᵀ)ᵀ
            for a_ in range(ncg):
                q = ci[a_]
                for p in range(c_sadr[q], c_sadr[q + 1]):
                    c = loc[c_supp[p]]
                    ZCm0[a_, c] = zc_m[p]
                    ZCm[a_, c] = zc_m[p] * dinv_m[c]
                    ZCk[a_, c] = zc_k[p]
            S = ZCm @ ZCm0.T
            for a_ in range(ncg):
                S[a_, a_] += 1.0 / efc_D[act[ci[a_]]]
            isl_n[g] = ncg
            isl_off[g] = s_used
            isl_cadr[g] = c_used
            for a_ in range(ncg):
                isl_ci[c_used + a_] = ci[a_]
                for b_ in range(ncg):
                    S_flat[s_used + a_ * ncg + b_] = S[a_, b_]
            s_used += ncg * ncg
            c_used += ncg
            W = ZCm @ ZFm.T
            B = ZR @ ZCk.T
            JG -= B @ chol_solve(S, W)
        JG *= h
        x = layer_solve(JG, ri, kg, kn, E, theta_min, stiffness_out, b_normal, Jv,
                                implicit, Jc_qvel)
        for a_ in range(kg):
            sol[ri[a_]] = x[a_]
    dq = np.zeros(nv)
    if not want_dqacc:
        return sol, dq
    # dqacc = H⁻¹ g = M⁻¹ g − M⁻¹ Cᵀ S⁻¹ C M⁻¹ g, g = Fᵀ sol
    for r in range(k):
        b = row_body[r]
        a = chain_adr[b]
        for p in range(chain_len[b]):
            j = chain_dofs[a + p]
            dq[j] += sol[r] * Fsrc[f_idx[r], j]
    solve_full(LD, LDinv, rownnz, rowadr, colind, dq)
    if nc:
        y = np.zeros(nc)
        for q in range(nc):
            r = act[q]
            acc = 0.0
            if sparse:
                for p in range(efc_rowadr[r], efc_rowadr[r] + efc_rownnz[r]):
                    acc += efc_J[p] * dq[efc_colind[p]]
            else:
                for c in range(nv):
                    acc += efc_J[r * nv + c] * dq[c]
            y[q] = acc
        wv = np.zeros(nv)
        zall = np.zeros(nc)
        for t in range(ntree):
            ncg = isl_n[t]
            if ncg == 0:
                continue
            S = S_flat[isl_off[t]: isl_off[t] + ncg * ncg].copy().reshape((ncg, ncg))
            yg = np.empty((ncg, 1))
            for a_ in range(ncg):
                yg[a_, 0] = y[isl_ci[isl_cadr[t] + a_]]
            zg = chol_solve(S, yg)
            for a_ in range(ncg):
                r = act[isl_ci[isl_cadr[t] + a_]]
                z = zg[a_, 0]
                zall[isl_ci[isl_cadr[t] + a_]] = z
                if sparse:
                    for p in range(efc_rowadr[r], efc_rowadr[r] + efc_rownnz[r]):
                        wv[efc_colind[p]] += efc_J[p] * z
                else:
                    for c in range(nv):
                        wv[c] += efc_J[r * nv + c] * z
        solve_full(LD, LDinv, rownnz, rowadr, colind, wv)
        for j in range(nv):
            dq[j] -= wv[j]
        # C dq = y − C M⁻¹ Cᵀ z = y − (S − D⁻¹) z = D⁻¹ z (S z = y): efc_force −= D C dq = z
        for q in range(nc):
            if solve_a0:
                efc_force[act[q]] = -lam0[q] - zall[q]
            else:
                efc_force[act[q]] -= zall[q]
    if solve_a0:
        for j in range(nv):
            dq[j] += a0[j]
    return sol, dq
