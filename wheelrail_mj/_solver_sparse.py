"""Sparse (Woodbury) solve of the custom solver loop: cost linear in the number of vehicles.

The layer's system (:meth:`wheelrail_mj.solver.WheelRailSolver._solve_system`) needs MuJoCo's
response to the layer's forces, ``JG = h R K⁻¹ M H⁻¹ Fᵀ`` (R: rate rows, F: force rows, both
``(k, nv)``), with MuJoCo's constrained Hessian ``H = M + Cᵀ diag(D) C`` over its ``nc`` active
rows C and the integrator's implicit damping ``K = M + h diag(dof_damping)`` (Euler). The dense
path builds H and solves two nv × nv systems (O(nv³): 69 dofs for the Tramway 2000, 552 for a
train of eight). Here, by the Woodbury identity,

    H⁻¹ = M⁻¹ − M⁻¹Cᵀ S⁻¹ C M⁻¹,   S = D⁻¹ + C M⁻¹ Cᵀ   (nc × nc),

so ``M H⁻¹ = I − Cᵀ S⁻¹ C M⁻¹`` and

    R K⁻¹ M H⁻¹ Fᵀ = R K⁻¹ Fᵀ − (R K⁻¹ Cᵀ) S⁻¹ (C M⁻¹ Fᵀ),

with K = M without implicit damping. M⁻¹ comes from MuJoCo's own sparse factor ``M = Lᵀ D L``
(``qLD``, ``qLDiagInv``, the ``M_rownnz/M_rowadr/M_colind`` layout, computed by ``mj_factorM`` in
``mj_step1``); K has M's sparsity and is factored here the same way. Every product is of the form
``xᵀ M⁻¹ y = (L⁻ᵀx)ᵀ D⁻¹ (L⁻ᵀy)``: ``L⁻ᵀ`` of a row that lives on one body's dof chain stays on
that chain (the chain is closed under dof ancestors), so each half-solve costs chain², each
product the chain overlap, and rows of different islands (kinematic trees not coupled by an active
MuJoCo row) never meet: H, S and the (k × k) layer system are solved island by island.
"""

from __future__ import annotations

import numpy as np

from ._solver_jit import layer_solve
from .jit import AVAILABLE  # noqa: F401 - re-exported: solver checks _jit.AVAILABLE
from .jit import jit as _jit


def body_chains(body_dofadr: np.ndarray, body_dofnum: np.ndarray, body_parentid: np.ndarray,
                dof_parentid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The dof chain of every body: its dofs and all their ancestors, descending.

    Returns
    -------
    chain_adr, chain_len : (nbody,) int64   start and length in ``chain_dofs``
    chain_dofs : (sum,) int64               the chains, each in descending dof order (the order
                                            of ``point_rows_kernel`` and of ``L⁻ᵀ``)
    """
    nbody = body_dofadr.shape[0]
    adr = np.zeros(nbody, dtype=np.int64)
    ln = np.zeros(nbody, dtype=np.int64)
    dofs: list[int] = []
    for b0 in range(nbody):
        b = b0
        while b > 0 and body_dofnum[b] == 0:  # a welded body moves with its parent's dofs
            b = body_parentid[b]
        adr[b0] = len(dofs)
        if b > 0:
            j = int(body_dofadr[b] + body_dofnum[b] - 1)
            while j >= 0:
                dofs.append(j)
                j = int(dof_parentid[j])
        ln[b0] = len(dofs) - adr[b0]
    return adr, ln, np.asarray(dofs, dtype=np.int64)


@_jit
def factor_tree(LD, LDinv, rownnz, rowadr, colind):
    """In-place ``Lᵀ D L`` factorisation of a matrix in MuJoCo's reduced sparse layout (what
    ``mj_factorM`` does for M): ``LD`` holds the lower triangle (diagonal last in each row) and
    becomes L (unit diagonal implied) with D on the diagonal; ``LDinv`` gets 1/D."""
    nv = rownnz.shape[0]
    for k in range(nv - 1, -1, -1):
        start = rowadr[k]
        end = start + rownnz[k] - 1
        inv = 1.0 / LD[end]
        LDinv[k] = inv
        for adr in range(end - 1, start - 1, -1):
            i = colind[adr]
            s = -LD[adr] * inv
            base = rowadr[i]
            for p in range(adr - start + 1):
                LD[base + p] += s * LD[start + p]
        for adr in range(start, end):
            LD[adr] *= inv


@_jit
def solve_full(LD, LDinv, rownnz, rowadr, colind, x):
    """x ← (Lᵀ D L)⁻¹ x in place (all dofs)."""
    nv = x.shape[0]
    for i in range(nv - 1, 0, -1):
        xi = x[i]
        if xi != 0.0:
            for adr in range(rowadr[i], rowadr[i] + rownnz[i] - 1):
                x[colind[adr]] -= LD[adr] * xi
    for i in range(nv):
        x[i] *= LDinv[i]
    for i in range(1, nv):
        acc = 0.0
        for adr in range(rowadr[i], rowadr[i] + rownnz[i] - 1):
            acc += LD[adr] * x[colind[adr]]
        x[i] -= acc


@_jit
def half(LD, rownnz, rowadr, colind, w, supp, s0, s1):
    """w ← L⁻ᵀ w on the ancestor-closed support ``supp[s0:s1]`` (descending dofs)."""
    for p in range(s0, s1):
        i = supp[p]
        xi = w[i]
        if xi != 0.0:
            for adr in range(rowadr[i], rowadr[i] + rownnz[i] - 1):
                w[colind[adr]] -= LD[adr] * xi


@_jit
def halfsolve_rows(LD, rownnz, rowadr, colind, rows, idx, body, chain_adr, chain_len,
                    chain_dofs, w, out, out_adr):
    """``L⁻ᵀ`` of the dense rows ``rows[idx[r]]`` that live on their bodies' chains; compact
    result in ``out[out_adr[r] : out_adr[r] + chain_len[body[r]]]`` (chain order)."""
    for r in range(idx.shape[0]):
        b = body[r]
        a = chain_adr[b]
        n = chain_len[b]
        for p in range(n):
            j = chain_dofs[a + p]
            w[j] = rows[idx[r], j]
        half(LD, rownnz, rowadr, colind, w, chain_dofs, a, a + n)
        o = out_adr[r]
        for p in range(n):
            j = chain_dofs[a + p]
            out[o + p] = w[j]
            w[j] = 0.0


@_jit
def dot_w(u, zb, supp, s0, n):
    acc = 0.0
    for p in range(n):
        acc += u[supp[s0 + p]] * zb[p]
    return acc


@_jit
def chol_solve(S, W):
    """S⁻¹ W for a symmetric positive definite S (Cholesky, written out: S is small)."""
    n = S.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        acc = S[j, j]
        for p in range(j):
            acc -= L[j, p] * L[j, p]
        L[j, j] = np.sqrt(acc)
        for i in range(j + 1, n):
            acc = S[i, j]
            for p in range(j):
                acc -= L[i, p] * L[j, p]
            L[i, j] = acc / L[j, j]
    X = W.copy()
    m = X.shape[1]
    for i in range(n):
        for c in range(m):
            acc = X[i, c]
            for p in range(i):
                acc -= L[i, p] * X[p, c]
            X[i, c] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        for c in range(m):
            acc = X[i, c]
            for p in range(i + 1, n):
                acc -= L[p, i] * X[p, c]
            X[i, c] = acc / L[i, i]
    return X


@_jit
def free_velocity(qvel, a0, use_damping, h, Mvals, LK, LKinv, rownnz, rowadr, colind):
    """v + h K⁻¹ M a0 (Euler's update without the layer's forces; K = M + h diag(damping) where
    the integrator treats damping implicitly, else v + h a0), over MuJoCo's sparse M."""
    nv = qvel.shape[0]
    vfree = qvel.copy()
    if use_damping:
        Ma = np.zeros(nv)
        for i in range(nv):
            s = rowadr[i]
            e = s + rownnz[i] - 1
            acc = Mvals[e] * a0[i]
            for adr in range(s, e):
                c = colind[adr]
                acc += Mvals[adr] * a0[c]
                Ma[c] += Mvals[adr] * a0[i]
            Ma[i] += acc
        solve_full(LK, LKinv, rownnz, rowadr, colind, Ma)
        for i in range(nv):
            vfree[i] += h * Ma[i]
    else:
        for i in range(nv):
            vfree[i] += h * a0[i]
    return vfree


@_jit
def _chol_factor(S, n, L, off):
    """Lower Cholesky factor of the (n, n) block ``S[:n, :n]`` into ``L[off : off + n²]`` (row
    major); reads the lower triangle of S only."""
    for j in range(n):
        acc = S[j, j]
        for p in range(j):
            acc -= L[off + j * n + p] * L[off + j * n + p]
        L[off + j * n + j] = np.sqrt(acc)
        for i in range(j + 1, n):
            acc = S[i, j]
            for p in range(j):
                acc -= L[off + i * n + p] * L[off + j * n + p]
            L[off + i * n + j] = acc / L[off + j * n + j]
        for i in range(j):
            L[off + i * n + j] = 0.0


@_jit
def _chol_apply(L, off, n, X, m):
    """X[:n, :m] ← (L Lᵀ)⁻¹ X[:n, :m] in place, L from :func:`_chol_factor`."""
    for i in range(n):
        for c in range(m):
            acc = X[i, c]
            for p in range(i):
                acc -= L[off + i * n + p] * X[p, c]
            X[i, c] = acc / L[off + i * n + i]
    for i in range(n - 1, -1, -1):
        for c in range(m):
            acc = X[i, c]
            for p in range(i + 1, n):
                acc -= L[off + p * n + i] * X[p, c]
            X[i, c] = acc / L[off + i * n + i]


RUN_MAX = 8  # rows of one body half-solved together (a wheel's creep rows; a wheelset's six)


@_jit
def _halfsolve_rows_pair(LD, LK, rownnz, rowadr, colind, rows, idx, body, chain_adr, chain_len,
                         chain_dofs, wm, wk, out_m, out_k, out_adr):
    """:func:`halfsolve_rows` with two factors (M's and K's) in one pass, the consecutive rows
    of one body (up to ``RUN_MAX``) together: one walk of the chain's factor entries serves all
    of them. ``wm``, ``wk``: (nv, RUN_MAX) zeroed workspaces, left zeroed."""
    k = idx.shape[0]
    r0 = 0
    while r0 < k:
        b = body[r0]
        r1 = r0 + 1
        while r1 < k and r1 - r0 < RUN_MAX and body[r1] == b:
            r1 += 1
        m = r1 - r0
        a = chain_adr[b]
        n = chain_len[b]
        for p in range(n):
            j = chain_dofs[a + p]
            for t in range(m):
                v = rows[idx[r0 + t], j]
                wm[j, t] = v
                wk[j, t] = v
        for p in range(n):
            i = chain_dofs[a + p]
            for adr in range(rowadr[i], rowadr[i] + rownnz[i] - 1):
                c = colind[adr]
                lm = LD[adr]
                lk = LK[adr]
                for t in range(m):
                    wm[c, t] -= lm * wm[i, t]
                    wk[c, t] -= lk * wk[i, t]
        for t in range(m):
            o = out_adr[r0 + t]
            for p in range(n):
                j = chain_dofs[a + p]
                out_m[o + p] = wm[j, t]
                out_k[o + p] = wk[j, t]
        for p in range(n):
            j = chain_dofs[a + p]
            for t in range(m):
                wm[j, t] = 0.0
                wk[j, t] = 0.0
        r0 = r1


@_jit
def solve_system_chain(LD, LDinv, Mvals, rownnz, rowadr, colind, dof_parent, dof_tree, ntree,
                       nefc, sparse, efc_rownnz, efc_rowadr, efc_colind, efc_J, efc_D,
                       efc_state, quadratic, damping, use_damping, h, a0, qvel, Fsrc, f_idx,
                       Rsrc, r_idx,
                       row_body, chain_adr, chain_len, chain_dofs, kn, b_normal, E, implicit,
                       Jc_qvel, theta_min, want_dqacc, efc_force, solve_a0, qacc_smooth,
                       efc_aref, stiffness_out):
    """The Woodbury solve of the module docstring (the plain form, one right-hand side at a time,
    is the test oracle ``solve_system_sparse`` of tests/sparse_oracle.py: same arguments, same
    equations, same results to round-off) with less work per call.

    - S = D⁻¹ + C M⁻¹ Cᵀ of each island is formed once (over each MuJoCo row's support) and
      factored once; the factor serves the a0 solve (solve_a0, where the same S appears), the
      island's correction term and dqacc (three Cholesky factorisations before).
    - The correction ``(R K⁻¹ Cᵀ) S⁻¹ (C M⁻¹ Fᵀ)`` as ``(L⁻¹ B)ᵀ (L⁻¹ W)`` with L⁻¹ of S's
      factor (nc × nc) and BLAS products, instead of two triangular solves over the k columns.
    - The rows' half-solves with M's and K's factors in one pass, the rows of one body together
      (:func:`_halfsolve_rows_pair`); MuJoCo's rows' descending supports from a scan of the
      marked dofs (no per-row sort and its allocation).
    - Rows and MuJoCo rows grouped by island by counting sorts (no per-island scan of all rows
      and dofs: linear in the number of vehicles of a train).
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
    act = np.zeros(max(nefc, 1), dtype=np.int64)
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
    # --- the islands' dofs by a local index (dense island-local blocks run through BLAS)
    loc = np.empty(nv, dtype=np.int64)
    gcount = np.zeros(ntree + 1, dtype=np.int64)
    for j in range(nv):
        g = parent[dof_tree[j]]
        loc[j] = gcount[g + 1]
        gcount[g + 1] += 1
    ngmax = 0
    for t in range(ntree):
        if gcount[t + 1] > ngmax:
            ngmax = gcount[t + 1]
    # --- active rows C: descending supports (a row's support lies in its island: at most
    # ngmax dofs), L⁻ᵀ with M's and K's factors, compact per support entry
    mark = np.zeros(nv, dtype=np.bool_)
    c_sadr = np.zeros(nc + 1, dtype=np.int64)
    c_supp = np.empty(max(nc * ngmax, 1), dtype=np.int64)
    c_tree = np.zeros(nc, dtype=np.int64)
    w = np.zeros(nv)
    wk = np.zeros(nv)
    zc_m = np.empty(max(nc * ngmax, 1))
    zc_k = np.empty(max(nc * ngmax, 1))
    for q in range(nc):
        r = act[q]
        s0 = c_sadr[q]
        if sparse:
            p0 = efc_rowadr[r]
            for p in range(p0, p0 + efc_rownnz[r]):
                j = efc_colind[p]
                w[j] += efc_J[p]
                while j >= 0 and not mark[j]:
                    mark[j] = True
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
                    j = dof_parent[j]
        cnt = 0
        for j in range(nv - 1, -1, -1):
            if mark[j]:
                mark[j] = False
                c_supp[s0 + cnt] = j
                cnt += 1
                wk[j] = w[j]
        c_sadr[q + 1] = s0 + cnt
        c_tree[q] = parent[dof_tree[c_supp[s0]]] if cnt > 0 else 0
        half(LD, rownnz, rowadr, colind, w, c_supp, s0, s0 + cnt)
        half(LK, rownnz, rowadr, colind, wk, c_supp, s0, s0 + cnt)
        for p in range(s0, s0 + cnt):
            j = c_supp[p]
            zc_m[p] = w[j]
            zc_k[p] = wk[j]
            w[j] = 0.0
            wk[j] = 0.0
    # --- the islands' MuJoCo rows (counting sort by island), their dense island-local blocks
    # (ZCm: (L_M⁻ᵀ Cᵀ)ᵀ D_M⁻¹, ZC0: (L_M⁻ᵀ Cᵀ)ᵀ, ZCk: (L_K⁻ᵀ Cᵀ)ᵀ; flat, island after
    # island) and S = D⁻¹ + C M⁻¹ Cᵀ, factored once
    isl_n = np.zeros(ntree, dtype=np.int64)
    for q in range(nc):
        isl_n[c_tree[q]] += 1
    isl_cadr = np.zeros(ntree + 1, dtype=np.int64)
    isl_off = np.zeros(ntree + 1, dtype=np.int64)
    blk_off = np.zeros(ntree + 1, dtype=np.int64)
    for t in range(ntree):
        isl_cadr[t + 1] = isl_cadr[t] + isl_n[t]
        isl_off[t + 1] = isl_off[t] + isl_n[t] * isl_n[t]
        blk_off[t + 1] = blk_off[t] + isl_n[t] * gcount[t + 1]
    isl_ci = np.empty(max(nc, 1), dtype=np.int64)
    fill = isl_cadr[:ntree].copy()
    for q in range(nc):
        t = c_tree[q]
        isl_ci[fill[t]] = q
        fill[t] += 1
    Lf = np.empty(max(isl_off[ntree], 1))
    ncmax = 0
    for t in range(ntree):
        if isl_n[t] > ncmax:
            ncmax = isl_n[t]
    BM = np.zeros(max(blk_off[ntree], 1))
    B0 = np.zeros(max(blk_off[ntree], 1))
    BK = np.zeros(max(blk_off[ntree], 1))
    for t in range(ntree):
        ncg = isl_n[t]
        if ncg == 0:
            continue
        ng = gcount[t + 1]
        ca = isl_cadr[t]
        o = blk_off[t]
        for a_ in range(ncg):
            q = isl_ci[ca + a_]
            for p in range(c_sadr[q], c_sadr[q + 1]):
                j = c_supp[p]
                e = o + a_ * ng + loc[j]
                B0[e] = zc_m[p]
                BM[e] = zc_m[p] * LDinv[j]
                BK[e] = zc_k[p]
        Sg = BM[o: o + ncg * ng].reshape((ncg, ng)) @ B0[o: o + ncg * ng].reshape((ncg, ng)).T
        for a_ in range(ncg):
            Sg[a_, a_] += 1.0 / efc_D[act[isl_ci[ca + a_]]]
        _chol_factor(Sg, ncg, Lf, isl_off[t])
    # --- MuJoCo's own solve without the layer's forces (solve_a0): with equality rows only,
    # Newton's cost is quadratic and its minimiser is a0 = a_smooth − M⁻¹Cᵀ S⁻¹ (C a_smooth −
    # aref), MuJoCo's efc_force = −S⁻¹ (C a_smooth − aref)
    lam0 = np.zeros(nc)
    if solve_a0:
        a0 = qacc_smooth.copy()
        if nc:
            wv0 = np.zeros(nv)
            y0 = np.empty((max(ncmax, 1), 1))
            for t in range(ntree):
                ncg = isl_n[t]
                if ncg == 0:
                    continue
                ca = isl_cadr[t]
                for a_ in range(ncg):
                    r = act[isl_ci[ca + a_]]
                    acc = 0.0
                    if sparse:
                        for p in range(efc_rowadr[r], efc_rowadr[r] + efc_rownnz[r]):
                            acc += efc_J[p] * qacc_smooth[efc_colind[p]]
                    else:
                        for c in range(nv):
                            acc += efc_J[r * nv + c] * qacc_smooth[c]
                    y0[a_, 0] = acc - efc_aref[r]
                _chol_apply(Lf, isl_off[t], ncg, y0, 1)
                for a_ in range(ncg):
                    q = isl_ci[ca + a_]
                    r = act[q]
                    lam0[q] = y0[a_, 0]
                    if sparse:
                        for p in range(efc_rowadr[r], efc_rowadr[r] + efc_rownnz[r]):
                            wv0[efc_colind[p]] += efc_J[p] * y0[a_, 0]
                    else:
                        for c in range(nv):
                            wv0[c] += efc_J[r * nv + c] * y0[a_, 0]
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
    wm2 = np.zeros((nv, RUN_MAX))
    wk2 = np.zeros((nv, RUN_MAX))
    _halfsolve_rows_pair(LD, LK, rownnz, rowadr, colind, Fsrc, f_idx, row_body, chain_adr,
                         chain_len, chain_dofs, wm2, wk2, zf_m, zf_k, r_adr)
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
    # the island of each layer row (counting sort: rows stay in ascending order per island)
    r_tree = np.empty(k, dtype=np.int64)
    rcount = np.zeros(ntree + 1, dtype=np.int64)
    for r in range(k):
        b = row_body[r]
        g = parent[dof_tree[chain_dofs[chain_adr[b]]]] if chain_len[b] > 0 else -1
        r_tree[r] = g
        if g >= 0:
            rcount[g + 1] += 1
    for t in range(ntree):
        rcount[t + 1] += rcount[t]
    r_ord = np.empty(max(k, 1), dtype=np.int64)
    rfill = rcount[:ntree].copy()
    for r in range(k):
        g = r_tree[r]
        if g >= 0:
            r_ord[rfill[g]] = r
            rfill[g] += 1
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
    for g in range(ntree):
        kg = rcount[g + 1] - rcount[g]
        if kg == 0:
            continue
        ri = r_ord[rcount[g]: rcount[g + 1]]
        ng = gcount[g + 1]
        # contiguous blocks: numba's @ calls BLAS on C-contiguous operands only
        ZR = np.zeros((kg, ng))  # (L_K⁻ᵀ Rᵀ)ᵀ D_K⁻¹
        ZF = np.zeros((kg, ng))  # (L_K⁻ᵀ Fᵀ)ᵀ
        ZFm = np.zeros((kg, ng))  # (L_M⁻ᵀ Fᵀ)ᵀ
        for a_ in range(kg):
            r = ri[a_]
            b = row_body[r]
            ca = chain_adr[b]
            o = r_adr[r]
            for p in range(chain_len[b]):
                j = chain_dofs[ca + p]
                c = loc[j]
                ZR[a_, c] = zr_k[o + p] * LKinv[j]
                ZF[a_, c] = zf_k[o + p]
                ZFm[a_, c] = zf_m[o + p]
        # JG/h = R K⁻¹ Fᵀ − (R K⁻¹ Cᵀ) S⁻¹ (C M⁻¹ Fᵀ), S⁻¹ = L⁻ᵀ L⁻¹ from S's factor
        JG = ZR @ ZF.T
        ncg = isl_n[g]
        if ncg:
            o = blk_off[g]
            ZCm_ = BM[o: o + ncg * ng].reshape((ncg, ng))  # (L_M⁻ᵀ Cᵀ)ᵀ D_M⁻¹
            ZCk_ = BK[o: o + ncg * ng].reshape((ncg, ng))  # (L_K⁻ᵀ Cᵀ)ᵀ
            Li = np.zeros((ncg, ncg))  # L⁻¹ (lower), by forward substitution on I
            off = isl_off[g]
            for c in range(ncg):
                for i in range(c, ncg):
                    acc = 1.0 if i == c else 0.0
                    for p in range(c, i):
                        acc -= Lf[off + i * ncg + p] * Li[p, c]
                    Li[i, c] = acc / Lf[off + i * ncg + i]
            T = Li @ (ZCm_ @ ZFm.T)  # L⁻¹ W
            Ut = np.ascontiguousarray((Li @ (ZCk_ @ ZR.T)).T)  # (L⁻¹ Bᵀ)ᵀ
            JG -= Ut @ T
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
        wv = np.zeros(nv)
        zall = np.zeros(nc)
        yg = np.empty((max(ncmax, 1), 1))
        for t in range(ntree):
            ncg = isl_n[t]
            if ncg == 0:
                continue
            ca = isl_cadr[t]
            for a_ in range(ncg):
                r = act[isl_ci[ca + a_]]
                acc = 0.0
                if sparse:
                    for p in range(efc_rowadr[r], efc_rowadr[r] + efc_rownnz[r]):
                        acc += efc_J[p] * dq[efc_colind[p]]
                else:
                    for c in range(nv):
                        acc += efc_J[r * nv + c] * dq[c]
                yg[a_, 0] = acc
            _chol_apply(Lf, isl_off[t], ncg, yg, 1)
            for a_ in range(ncg):
                q = isl_ci[ca + a_]
                r = act[q]
                z = yg[a_, 0]
                zall[q] = z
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


@_jit
def solve_common(in_contact, creep, eps, speed, C, gap, cos_a, idx_n, beta,
                 LD, LDinv, Mvals, rownnz, rowadr, colind, dof_parent, dof_tree, ntree,
                 nefc, sparse, efc_rownnz, efc_rowadr, efc_colind, efc_J, efc_D,
                 efc_state, quadratic, damping, use_damping, h, a0, qvel, Fsrc, f_idx,
                 Rsrc, r_idx, row_body, chain_adr, chain_len, chain_dofs, implicit,
                 Jc_qvel, theta_min, want_dqacc, efc_force, solve_a0, qacc_smooth,
                 efc_aref, stiffness_out, lam, F):
    """The common step's solve as one call: the inputs of ``_solver_jit.solve_inputs_kernel``
    (E = ε C / V on the rows in contact, b = −β g cos α / h on the main normal rows
    ``idx_n``), :func:`solve_system_chain`, the solution scattered into ``lam`` (n,) (zero off
    ``idx_n``) and ``F`` (n, 3), and MuJoCo's rows marked quadratic where a0 was solved here
    (``solve_a0``: the state mj_step2 would leave).

    Returns
    -------
    dq : (nv,)        as :func:`solve_system_chain`
    negative : bool   whether a main row of ``idx_n`` pulls (λ < 0): the active set changes
    """
    n = eps.shape[0]
    kn = idx_n.shape[0]
    E = np.empty((n, 3, 3))
    for i in range(n):
        g = eps[i] / speed[i] if (in_contact[i] and creep) else 0.0
        for a in range(3):
            for b in range(3):
                E[i, a, b] = C[i, a, b] * g
    b_normal = np.empty(kn)
    for r in range(kn):
        i = idx_n[r]
        b_normal[r] = -beta * (gap[i] * cos_a[i]) / h
    sol, dq = solve_system_chain(
        LD, LDinv, Mvals, rownnz, rowadr, colind, dof_parent, dof_tree, ntree, nefc, sparse,
        efc_rownnz, efc_rowadr, efc_colind, efc_J, efc_D, efc_state, quadratic, damping,
        use_damping, h, a0, qvel, Fsrc, f_idx, Rsrc, r_idx, row_body, chain_adr, chain_len,
        chain_dofs, kn, b_normal, E, implicit, Jc_qvel, theta_min, want_dqacc, efc_force,
        solve_a0, qacc_smooth, efc_aref, stiffness_out)
    if solve_a0:
        for r in range(nefc):
            efc_state[r] = quadratic
    negative = False
    for i in range(n):
        lam[i] = 0.0
    for r in range(kn):
        lam[idx_n[r]] = sol[r]
        if sol[r] < 0.0:
            negative = True
    for i in range(n):
        for a in range(3):
            F[i, a] = sol[kn + 3 * i + a]
    return dq, negative
