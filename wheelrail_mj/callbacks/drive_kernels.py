"""Compiled kernels of the constant-speed drive's forward kick
(:meth:`wheelrail_mj.callbacks.constant_speed.ConstantSpeedDrive.kick`): the same arithmetic
as its numpy lines, two calls instead of ~6 small numpy calls. Without numba :data:`AVAILABLE`
is False and the drive runs its numpy lines.
"""

from __future__ import annotations

import numpy as np

from wheelrail_mj.jit import AVAILABLE  # noqa: F401 - the drive checks it
from wheelrail_mj.jit import jit as _jit


@_jit
def drive_kick_kernel(jacp, R, minv_solve_rhs):
    """The forward drive's row J = t · J_B (ConstantSpeedDrive.kick): ``t`` the tangent IC1 =
    R[0, 0] of the drive body's local frame, J_B (3, nv) its point Jacobian; written into
    ``minv_solve_rhs`` (1, nv), the right-hand side of mj_solveM."""
    for j in range(jacp.shape[1]):
        minv_solve_rhs[0, j] = (R[0, 0, 0] * jacp[0, j] + R[0, 0, 1] * jacp[1, j]
                                + R[0, 0, 2] * jacp[2, j])


@_jit
def drive_apply_kernel(J, minv_jt, qvel, speed):
    """The least impulsive change ``Δq̇ = M⁻¹Jᵀ (V − J q̇) / (J M⁻¹ Jᵀ)`` applied to qvel in place
    (J, M⁻¹Jᵀ (1, nv)); returns the impulse λ [N s], NaN where J M⁻¹ Jᵀ ≤ 0 (nothing done)."""
    a = 0.0
    jq = 0.0
    for j in range(J.shape[1]):
        a += J[0, j] * minv_jt[0, j]
        jq += J[0, j] * qvel[j]
    if not a > 0.0:
        return np.nan
    lam = (speed - jq) / a
    for j in range(J.shape[1]):
        qvel[j] += minv_jt[0, j] * lam
    return lam
