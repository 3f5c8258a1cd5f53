"""The unilateral solve (stage 8, docs/architecture.md): the active set of the normal rows
(the LCP of (1.4), :func:`active_set`) around the linear system of λ and the implicit creep
forces F (1.14)–(1.15), (1.30), in three versions of one signature ``(sm, d, f, a0, H, P, h,
engaged, qvel, fixed_normal=None, extra=None) -> (λ (n,), F (n, 3), λ_extra (m,))``:

* :func:`solve_system_reference`: the readable linear system (:mod:`wheelrail_mj.layer.solve`);
* :func:`solve_system_sparse`: one compiled call, the Woodbury solve over MuJoCo's sparse
  factor (``_solver_sparse.solve_system_chain``; with the Euler shortcut it also gives qacc);
* :func:`solve_system_dense`: one compiled call on the dense H (``_solver_jit``), kept for
  comparison with the sparse one.

The common step of the active set (every candidate carried last step, no second contacts):
:func:`solve_common_sparse` (one compiled call that also tests for a pulling row) or
:func:`solve_common_system` (the chosen system solve and the test). The versions are chosen once,
in :func:`bind`, when the layer is built, by ``set_fast`` and where ``sparse_solve`` is set.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from wheelrail_mj import _solver_jit as sj
from wheelrail_mj import _solver_sparse as sp
from wheelrail_mj.layer import selection as _selection
from wheelrail_mj.layer import solve as _solve

# Bound of the unilateral solve (active_set): solves per candidate row.
LCP_MAX_SOLVES_PER_ROW = 3
# An inactive candidate row whose w = J v⁺ + β g / h at the current solution exceeds this [m/s]
# gets no trial solve (lcp_screen): 1 mm/s, against the 10–100 mm/s of a row that has to close
# a 10–100 µm gap in a 1 ms step.
LCP_SCREEN_SPEED = 1e-3

QUADRATIC = int(mujoco.mjtConstraintState.mjCNSTRSTATE_QUADRATIC)
NO_GAP = np.zeros(0)  # no extra rows (solve_inputs_kernel)
# λ₂ and active₂ of a step without second contacts (read-only: shared by every such step)
NO_SECOND_F = np.zeros(0)
NO_SECOND_F.setflags(write=False)
NO_SECOND_B = np.zeros(0, dtype=bool)
NO_SECOND_B.setflags(write=False)


@dataclass
class SolveModel:
    """What the unilateral solve reads: the layer's fixed arrays (filled when the layer is built)
    and its run-time settings and per-step outputs.

    Fixed: ``n`` wheels, ``options`` (SolverOptions), ``carrier_body`` (n,), ``row_body`` (6n,)
    the body of each row of ``rows`` (6n, nv) (the main rows' buffer: normal, creep, rate rows),
    ``creep_rows`` (3n,) their indices, ``no_rate`` (4n,) −1, ``chains`` the bodies' dof chains,
    ``Mlayout`` M's sparse layout, ``mj_sparse`` whether MuJoCo's Jacobian is sparse,
    ``damping`` (nv,) dof damping. Settings: ``theta_min`` θ's floor, ``euler_shortcut``,
    ``sparse_solve`` (the Woodbury solve; False: the dense kernel), ``solve_a0`` (the sparse
    solve computes a0 too, set by the response stage). Outputs: ``qacc_next`` (the shortcut's
    qacc, or None), ``creep_stiffness`` (n,) the creep modes' bounds x. ``system``/``common``:
    the versions chosen by :func:`bind`."""

    n: int = 0
    options: Any = None
    carrier_body: np.ndarray | None = None
    row_body: np.ndarray | None = None
    rows: np.ndarray | None = None
    creep_rows: np.ndarray | None = None
    no_rate: np.ndarray | None = None
    chains: tuple = ()
    Mlayout: tuple = ()
    mj_sparse: bool = False
    damping: np.ndarray | None = None
    theta_min: float = 0.5
    euler_shortcut: bool = False
    sparse_solve: bool = False
    solve_a0: bool = False
    qacc_next: np.ndarray | None = None
    creep_stiffness: np.ndarray | None = None
    system: Callable | None = None
    common: Callable | None = None
    solve_idx: dict = field(default_factory=dict)  # engaged pattern -> the index arrays


def bind(sm: SolveModel, fast: bool) -> None:
    """Choose the system and common-step versions once (module docstring)."""
    if fast:
        sm.system = solve_system_sparse if sm.sparse_solve else solve_system_dense
    else:
        sm.system = solve_system_reference
    sm.common = solve_common_sparse if fast and sm.sparse_solve else solve_common_system


def solve_system_reference(sm: SolveModel, d: mujoco.MjData, f: Any, a0, H, P, h: float,
                           engaged: np.ndarray, qvel: np.ndarray,
                           fixed_normal: np.ndarray | None = None, extra: tuple | None = None):
    """The readable linear system (:func:`wheelrail_mj.layer.solve.solve_system_numpy`)."""
    return _solve.solve_system_numpy(sm.n, sm.options, sm.theta_min, sm.creep_stiffness, f, a0,
                                     H, P, h, engaged, qvel, fixed_normal, extra)


def solve_indices(sm: SolveModel, engaged: np.ndarray) -> tuple:
    """The sparse solve's index arrays of an engaged pattern (its normal rows, the rows'
    bodies, force-row and rate-row indices), made once per pattern (it rarely changes)."""
    key = engaged.tobytes()
    ix = sm.solve_idx.get(key)
    if ix is None:
        if len(sm.solve_idx) > 64:  # bounded: a run visits a handful of patterns
            sm.solve_idx.clear()
        n = sm.n
        idx_n = np.flatnonzero(engaged)
        ix = sm.solve_idx[key] = (
            idx_n, np.concatenate([sm.carrier_body[idx_n], sm.row_body[n: 4 * n]]),
            np.concatenate([idx_n, sm.creep_rows]),
            np.concatenate([np.arange(idx_n.size), sm.no_rate[idx_n.size:]]))
    return ix


def _inputs(sm: SolveModel, f: Any, h: float, engaged: np.ndarray,
            fixed_normal: np.ndarray | None, extra: tuple | None) -> tuple:
    """The compiled solves' common inputs: the index arrays, kn, E = ε C / V (zero off
    contact) and b = −β g / h of the normal rows, in one compiled call."""
    n = sm.n
    cont = engaged if fixed_normal is None else np.zeros(n, dtype=bool)
    in_contact = engaged if fixed_normal is None else fixed_normal > 0
    ix = solve_indices(sm, cont)
    idx_n = ix[0]
    mx = 0 if extra is None else extra[2].size
    kn = idx_n.size + mx
    E = np.empty((n, 3, 3))
    b_normal = np.empty(kn)
    sj.solve_inputs_kernel(np.ascontiguousarray(in_contact), bool(sm.options.creep),
                           f.eps, f.speed, f.C, f.cp.gap,
                           f.cos_a, idx_n, NO_GAP if extra is None else extra[2],
                           float(sm.options.beta), float(h), E, b_normal)
    return ix, mx, kn, E, b_normal


def solve_system_sparse(sm: SolveModel, d: mujoco.MjData, f: Any, a0, H, P, h: float,
                        engaged: np.ndarray, qvel: np.ndarray,
                        fixed_normal: np.ndarray | None = None, extra: tuple | None = None):
    """The linear system as one compiled call: the Woodbury solve over MuJoCo's sparse factor
    (H from MuJoCo's sparse rows; ``P`` here: whether the damping map applies). Sets
    ``sm.qacc_next`` (the Euler shortcut's qacc, or None)."""
    n = sm.n
    Jn = f.Jn
    ix, mx, kn, E, b_normal = _inputs(sm, f, h, engaged, fixed_normal, extra)
    idx_n = ix[0]
    nefc = d.nefc
    rownnz, rowadr, colind, dofpar, doftree, ntree = sm.Mlayout
    row_body = ix[1]
    # the shortcut needs MuJoCo's whole response: only equality rows (no active set)
    short = sm.euler_shortcut and fixed_normal is None and d.nefc == d.ne
    # rows by index into the (6n, nv) row buffer (no copies: linear in the train)
    f_idx = ix[2]
    f_src = sm.rows
    r_src = f.Jn_rate
    r_idx = sm.no_rate if r_src is Jn else ix[3]
    if r_src is not Jn:
        r_src = np.ascontiguousarray(r_src[idx_n])
    if mx:
        # two-point pairs: their rows after the main normal rows (a copy of the buffer, only
        # on the steps that have second contacts)
        f_src = np.concatenate([sm.rows, extra[0]])
        f_idx = np.concatenate([idx_n, 6 * n + np.arange(mx), sm.creep_rows])
        row_body = np.concatenate([sm.carrier_body[idx_n], extra[3],
                                   sm.row_body[n: 4 * n]])
        if r_src is Jn and extra[1] is extra[0]:
            r_idx = np.full(kn + 3 * n, -1, dtype=np.int64)
        else:
            base = r_src if r_src is not Jn else Jn[idx_n]
            r_src = np.ascontiguousarray(np.concatenate([base, extra[1]]))
            r_idx = np.concatenate([np.arange(kn), np.full(3 * n, -1)]).astype(np.int64)
    sol, dq = sp.solve_system_chain(
        d.qLD, d.qLDiagInv, d.M, rownnz, rowadr, colind, dofpar, doftree, ntree,
        nefc, sm.mj_sparse, d.efc_J_rownnz, d.efc_J_rowadr, d.efc_J_colind, d.efc_J,
        d.efc_D, d.efc_state, QUADRATIC, sm.damping, bool(P), float(h),
        a0, qvel, f_src, f_idx, r_src, r_idx[: f_idx.size], row_body,
        *sm.chains, kn, b_normal, E,
        bool(sm.options.implicit_creep), f.Jc_qvel, sm.theta_min, short,
        d.efc_force, sm.solve_a0, d.qacc_smooth, d.efc_aref, sm.creep_stiffness)
    if sm.solve_a0:
        d.efc_state[:nefc] = QUADRATIC
    sm.qacc_next = (dq if sm.solve_a0 else a0 + dq) if short else None
    lam = np.zeros(n)
    lam[idx_n] = sol[: idx_n.size]
    return lam, sol[kn:].reshape(n, 3), sol[idx_n.size: kn]


def solve_system_dense(sm: SolveModel, d: mujoco.MjData, f: Any, a0, H, P, h: float,
                       engaged: np.ndarray, qvel: np.ndarray,
                       fixed_normal: np.ndarray | None = None, extra: tuple | None = None):
    """The linear system as one compiled call on the dense H (``H`` here: M (nv, nv), H
    assembled in the kernel from MuJoCo's rows; ``P``: whether the damping map applies)."""
    n = sm.n
    Jn, Jc = f.Jn, f.Jc
    nv = qvel.shape[0]
    ix, mx, kn, E, b_normal = _inputs(sm, f, h, engaged, fixed_normal, extra)
    idx_n = ix[0]
    Jc2 = Jc.reshape(3 * n, nv)
    Jx = np.zeros((0, nv)) if extra is None else extra[0]
    Jxr = np.zeros((0, nv)) if extra is None else extra[1]
    Jall = np.concatenate([Jn[idx_n], Jx, Jc2], axis=0)
    Jrow = np.concatenate([f.Jn_rate[idx_n], Jxr, Jc2], axis=0)
    sol = sj.solve_system_kernel(
        H.copy(), d.nefc, sm.mj_sparse, d.efc_J_rownnz, d.efc_J_rowadr, d.efc_J_colind,
        d.efc_J, d.efc_D, d.efc_state, QUADRATIC, sm.damping, bool(P),
        float(h), a0, qvel, Jall, Jrow, kn, b_normal, E,
        bool(sm.options.implicit_creep), f.Jc_qvel, sm.theta_min, sm.creep_stiffness)
    lam = np.zeros(n)
    lam[idx_n] = sol[: idx_n.size]
    return lam, sol[kn:].reshape(n, 3), sol[idx_n.size: kn]


def solve_common_sparse(sm: SolveModel, d: mujoco.MjData, f: Any, a0, H, P, h: float,
                        act: np.ndarray) -> tuple:
    """:func:`solve_system_sparse` of the common step (main rows ``act`` only, no fixed
    normal forces, no second contacts) as one compiled call (``_solver_sparse.solve_common``).
    Returns (λ (n,), F (n, 3), whether a row of ``act`` pulls)."""
    n = sm.n
    ix = solve_indices(sm, act)
    idx_n, row_body, f_idx, r_idx = ix
    Jn = f.Jn
    r_src = f.Jn_rate
    if r_src is Jn:
        r_idx = sm.no_rate
    else:
        r_src = np.ascontiguousarray(r_src[idx_n])
    # the shortcut needs MuJoCo's whole response: only equality rows (no active set)
    short = sm.euler_shortcut and d.nefc == d.ne
    rownnz, rowadr, colind, dofpar, doftree, ntree = sm.Mlayout
    lam = np.empty(n)
    F = np.empty((n, 3))
    opt = sm.options
    dq, negative = sp.solve_common(
        act, bool(opt.creep), f.eps, f.speed, f.C, f.cp.gap,
        f.cos_a, idx_n, float(opt.beta),
        d.qLD, d.qLDiagInv, d.M, rownnz, rowadr, colind, dofpar, doftree, ntree,
        d.nefc, sm.mj_sparse, d.efc_J_rownnz, d.efc_J_rowadr, d.efc_J_colind, d.efc_J,
        d.efc_D, d.efc_state, QUADRATIC, sm.damping,
        bool(P), float(h), a0, f.qvel, sm.rows,
        f_idx, r_src, r_idx[: f_idx.size], row_body, *sm.chains,
        bool(opt.implicit_creep), f.Jc_qvel, sm.theta_min, short, d.efc_force,
        sm.solve_a0, d.qacc_smooth, d.efc_aref, sm.creep_stiffness, lam, F)
    sm.qacc_next = (dq if sm.solve_a0 else a0 + dq) if short else None
    return lam, F, negative


def solve_common_system(sm: SolveModel, d: mujoco.MjData, f: Any, a0, H, P, h: float,
                        act: np.ndarray) -> tuple:
    """The common step through the chosen system solve and the test for a pulling row."""
    lam, F, _ = sm.system(sm, d, f, a0, H, P, h, act, f.qvel)
    return lam, F, (act & (lam < 0)).any()


def lcp_screen(sm: SolveModel, f: Any, sec: dict | None, rows: np.ndarray, h: float
               ) -> np.ndarray:
    """(k,) bool: inactive candidate rows (indices: main rows < n, then second rows) whose
    w = J v⁺ + β g / h at the current solution's v⁺ ≈ v + h qacc is above
    :data:`LCP_SCREEN_SPEED`: they stay inactive without a trial solve. (v⁺ leaves out the
    integrator's implicit damping, O(h² D/M qacc) ≪ the margin for a railway vehicle's
    suspension.)"""
    n = sm.n
    v_plus = f.qvel + h * sm.qacc_next
    gap = np.asarray(f.cp.gap) * f.cos_a
    w = np.empty(rows.size)
    main = rows < n
    if main.any():
        i = rows[main]
        w[main] = f.Jn_rate[i] @ v_plus + sm.options.beta * gap[i] / h
    if (~main).any():
        j = rows[~main] - n
        w[~main] = sec["J_rate"][j] @ v_plus + sm.options.beta * sec["gap"][j] / h
    return w > LCP_SCREEN_SPEED


def active_set(sm: SolveModel, d: mujoco.MjData, f: Any, a0, H, P, h: float,
               candidate: np.ndarray, engaged: np.ndarray, second_prev: np.ndarray,
               two_point_common: bool, sec: dict | None = None,
               cand2: np.ndarray | None = None) -> tuple:
    """The unilateral normal contact of (1.4): which candidate rows hold h1 = 0 this step.

    The rows (main contacts, then the second contacts of two-point pairs) satisfy the LCP
    λ ≥ 0, w = J v⁺ + β g / h ≥ 0, λ w = 0. Solved by principal pivoting with solves only
    (no Delassus matrix is formed): start from the rows that carried last step (``engaged``,
    the second contacts' ``second_prev`` > 0), drop every row with λ < 0 and re-solve; once
    all λ ≥ 0, test the inactive candidate rows one at a time, least index first (Murty's
    rule): a row whose activation gives it λ > 0 would have w < 0 inactive (for one row the
    two are equivalent: w = −S λ with its Schur complement S > 0), so it joins and the loop
    goes on. Every solve either drops rows or adds one that must carry; the loop is bounded by
    :data:`LCP_MAX_SOLVES_PER_ROW` solves per row, after which the last solution with all
    λ ≥ 0 is kept. A released wheel approaching its rail is a candidate
    (:func:`wheelrail_mj.layer.selection.contact_candidates`): it lands at g = 0 in the
    step its gap would close. ``two_point_common``: take the two-point common step (False:
    always the loop, its test's reference).

    Returns ((λ (n,), F (n, 3), active (n,) bool, λ₂ (m,), active₂ (m,) bool), the λ [N] of
    each dropped main row (n,), MuJoCo's efc_force before the solve) (m: the paired wheels
    of ``sec``).
    """
    n = sm.n
    m2 = 0 if sec is None else sec["wheel"].size
    gap = np.asarray(f.cp.gap)
    cand = candidate  # (not written below: the loop's sets are act, trial, tested)
    act = candidate & (engaged | (gap <= 0))
    if m2:
        cand = np.concatenate([cand, cand2])
        carried = second_prev[sec["wheel"]] > 0
        act = np.concatenate([act, cand2 & (carried | (sec["gap"] <= 0))])
    lift_lambda = np.zeros(n)
    # the sparse Euler shortcut updates MuJoCo's efc_force in place: restore it per pass
    f0 = d.efc_force[: d.nefc].copy()
    if m2 == 0 and not (cand & ~act).any():
        # the common step: every candidate carried last step; done if all still push
        lam, F, negative = sm.common(sm, d, f, a0, H, P, h, act)
        if not negative:
            return (lam, F, act, NO_SECOND_F, NO_SECOND_B), lift_lambda, f0
        d.efc_force[: d.nefc] = f0
    elif m2 and two_point_common and not (cand & ~act).any():
        # the two-point common step: every candidate row (main and second) carried last
        # step. The loop below would solve this set once, find nothing pending and keep
        # that solution: the same solve and test, without its bookkeeping (the loop runs
        # from here where a row pulls)
        extra = _selection.extra_rows(sec, act[n:])
        lam, F, lx = sm.system(sm, d, f, a0, H, P, h, act[:n], f.qvel, extra=extra)
        if not ((act[:n] & (lam < 0)).any() or (lx < 0).any()):
            lam2 = np.zeros(m2)
            lam2[act[n:]] = lx
            return (lam, F, act[:n], lam2, act[n:]), lift_lambda, f0
        d.efc_force[: d.nefc] = f0
    tested = np.zeros(n + m2, dtype=bool)
    best = None
    for _ in range(LCP_MAX_SOLVES_PER_ROW * (n + m2) + 2):
        extra = None if m2 == 0 else _selection.extra_rows(sec, act[n:])
        lam, F, lx = sm.system(sm, d, f, a0, H, P, h, act[:n], f.qvel, extra=extra)
        lam_all = np.zeros(n + m2)
        lam_all[:n] = lam
        if m2:
            lam_all[n:][act[n:]] = lx
        neg = act & (lam_all < 0)
        if neg.any():
            lift_lambda[neg[:n]] = lam[neg[:n]]
            act = act & ~neg
            tested[:] = False
            d.efc_force[: d.nefc] = f0
            continue
        best = (lam, F, lam_all[n:].copy(), act.copy(),
                None if sm.qacc_next is None else sm.qacc_next.copy(),
                d.efc_force[: d.nefc].copy())
        pending = np.flatnonzero(cand & ~act & ~tested)
        if pending.size and sm.qacc_next is not None:
            # screen by the solution's own velocity (the Euler shortcut knows its qacc):
            # only rows whose w = J v⁺ + β g / h comes near 0 get a trial solve
            screened = lcp_screen(sm, f, sec, pending, h)
            tested[pending[screened]] = True
            pending = pending[~screened]
        if pending.size == 0:
            break
        i = pending[0]
        trial = act.copy()
        trial[i] = True
        extra = None if m2 == 0 else _selection.extra_rows(sec, trial[n:])
        d.efc_force[: d.nefc] = f0
        lam_t, F_t, lx_t = sm.system(sm, d, f, a0, H, P, h, trial[:n], f.qvel, extra=extra)
        lam_i = lam_t[i] if i < n else lx_t[np.count_nonzero(trial[n: i])]
        if lam_i > 0:
            act = trial
            tested[:] = False
        else:
            tested[i] = True
        d.efc_force[: d.nefc] = f0
    if best is None:  # no all-nonnegative set within the bound: every row released
        act = np.zeros(n + m2, dtype=bool)
        lam, F, _ = sm.system(sm, d, f, a0, H, P, h, act[:n], f.qvel)
        best = (lam, F, np.zeros(m2), act, sm.qacc_next, d.efc_force[: d.nefc].copy())
    lam, F, lam2, act, qn, ef = best
    sm.qacc_next = qn
    d.efc_force[: d.nefc] = ef
    return (lam, F, act[:n], lam2, act[n:]), lift_lambda, f0
