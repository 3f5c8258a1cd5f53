"""MuJoCo's response to the layer's forces, stage 7 of the step (docs/architecture.md,
"Coupling to MuJoCo"): after ``mj_step1``, MuJoCo's acceleration a0 with its own constraints
and no layer force, its constrained Hessian ``H = M + J_cᵀ diag(efc_D) J_c`` over the active
rows (an extra generalised force f changes qacc by ``H⁻¹ f`` while the active set holds), and
the integrator's velocity map ``K⁻¹ M`` (Euler's implicit dof damping).

:func:`response_numpy` forms H and the map as dense arrays; :func:`response_compiled` leaves
them to the sparse solve (``_solver_sparse``: M's factor, MuJoCo's sparse rows) and, where all
of MuJoCo's rows are equality rows, lets that solve compute a0 itself (``solve_a0``: no
``mj_fwdConstraint``; the step then ends with ``mj_Euler``). Both have one signature:

    response(m, d, h, injected_from, sparse, shortcut, Mbuf, vmap_used) -> (a0, H, P, solve_a0)

``injected_from``: the contact mode's first injected contact; those MuJoCo's solve leaves without
force are marked satisfied before H is formed (MuJoCo's soft contact counts a row at a positive
distance as quadratic while it carries nothing: left in H it would hold the creep solve at a
point not touching; mj_step2 sets its own states). ``sparse``, ``shortcut``: the layer's
``sparse_solve``, ``euler_shortcut``; ``Mbuf`` (nv, nv) the dense kernel's M buffer;
``vmap_used(m)`` whether a velocity map applies.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

_QUADRATIC = int(mujoco.mjtConstraintState.mjCNSTRSTATE_QUADRATIC)
_SATISFIED = int(mujoco.mjtConstraintState.mjCNSTRSTATE_SATISFIED)


def dense_constraint_jacobian(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """``efc_J`` as a dense (nefc, nv) array, whether MuJoCo stores it sparse or dense."""
    nefc, nv = d.nefc, m.nv
    if nefc == 0:
        return np.zeros((0, nv))
    if mujoco.mj_isSparse(m):
        rownnz = np.asarray(d.efc_J_rownnz[:nefc])
        rowadr = np.asarray(d.efc_J_rowadr[:nefc])
        rows = np.repeat(np.arange(nefc), rownnz)
        idx = np.concatenate([np.arange(a, a + k) for a, k in zip(rowadr, rownnz, strict=True)])
        J = np.zeros((nefc, nv))
        J[rows, np.asarray(d.efc_J_colind)[idx]] = np.asarray(d.efc_J)[idx]
        return J
    return np.asarray(d.efc_J[: nefc * nv]).reshape(nefc, nv).copy()


def constrained_hessian(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """MuJoCo's constrained Hessian ``H = M + J_cᵀ diag(efc_D) J_c`` over its active rows.

    Valid after the constraint stage (``efc_state``, ``efc_D`` of the current solve). Rows in a
    cone state (elliptic friction cones of native contacts) are left out: their Hessian block is
    not diagonal; pyramidal cones (MuJoCo's default) are exact.
    """
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    nefc = d.nefc
    if nefc:
        active = np.asarray(d.efc_state[:nefc]) == _QUADRATIC
        if active.any():
            J = dense_constraint_jacobian(m, d)[active]
            D = np.asarray(d.efc_D[:nefc])[active]
            M += J.T @ (D[:, None] * J)
    return M


def velocity_map(m: mujoco.MjModel, d: mujoco.MjData, M: np.ndarray, h: float) -> np.ndarray | None:
    """``K⁻¹ M`` of the integrator's velocity update ``v⁺ = v + h K⁻¹ M qacc``, or None for K = M.

    Euler treats ``dof_damping`` implicitly (unless ``eulerdamp`` is disabled); implicitfast and
    implicit also treat damping implicitly: the ``dof_damping`` part is included here (tendon and
    actuator damping under the implicit integrators are not; use Euler for exactness).
    """
    damping = np.asarray(m.dof_damping)
    if not damping.any():
        return None
    if m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and (
        m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_EULERDAMP
    ):
        return None
    K = M + h * np.diag(damping)
    return np.linalg.solve(K, M)


def velocity_map_used(m: mujoco.MjModel) -> bool:
    """Whether :func:`velocity_map` is not None for this model (implicit dof damping)."""
    if not np.asarray(m.dof_damping).any():
        return False
    return not (m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and (
        m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_EULERDAMP))


def full_M(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """MuJoCo's mass matrix M as a dense (nv, nv) array."""
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return M


def _mark_unloaded(d: mujoco.MjData, injected_from: int | None) -> None:
    if injected_from is not None:
        for k in range(injected_from, d.ncon):  # a few contacts: C-struct access per item
            adr = d.contact[k].efc_address
            if adr >= 0 and d.efc_force[adr] <= 0.0:
                d.efc_state[adr] = _SATISFIED


def response_numpy(m: mujoco.MjModel, d: mujoco.MjData, h: float, injected_from: int | None,
                   sparse: bool, shortcut: bool, Mbuf: np.ndarray, vmap_used: Any) -> tuple:
    """a0, the dense H and the velocity map (None for K = M); never ``solve_a0``."""
    mujoco.mj_fwdActuation(m, d)
    mujoco.mj_fwdAcceleration(m, d)
    mujoco.mj_fwdConstraint(m, d)
    _mark_unloaded(d, injected_from)
    a0 = np.array(d.qacc)
    H = constrained_hessian(m, d)
    P = velocity_map(m, d, full_M(m, d), h)
    return a0, H, P, False


def response_compiled(m: mujoco.MjModel, d: mujoco.MjData, h: float,
                      injected_from: int | None, sparse: bool, shortcut: bool,
                      Mbuf: np.ndarray, vmap_used: Any) -> tuple:
    """a0 (or qacc_smooth where the sparse solve computes a0 itself), the M buffer (the dense
    kernel's M; the sparse solve reads MuJoCo's qLD and M) and the velocity-map flag."""
    mujoco.mj_fwdActuation(m, d)
    mujoco.mj_fwdAcceleration(m, d)
    # only equality rows: MuJoCo's solve is one exact Newton step on a quadratic; the sparse
    # solve computes that a0 itself (solve_a0) and the step ends with mj_Euler
    solve_a0 = bool(sparse and shortcut and d.nefc == d.ne)
    if solve_a0:
        return np.array(d.qacc_smooth), Mbuf, vmap_used(m), True
    mujoco.mj_fwdConstraint(m, d)
    _mark_unloaded(d, injected_from)
    a0 = np.array(d.qacc)
    # H is assembled inside the kernel from MuJoCo's sparse rows; P is a flag here
    if not sparse:
        mujoco.mj_fullM(m, d, Mbuf)
    return a0, Mbuf, vmap_used(m), False
