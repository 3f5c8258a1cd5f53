"""Jacobian rows of points fixed to bodies (seed (1.12)-(1.15)): the readable numpy version the
constraint rows (stage 4), the flange velocities and the second contacts' rows share; the
compiled version is ``_solver_jit.point_rows_kernel``.
"""

from __future__ import annotations

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis, written out (np.cross is slow on small arrays)."""
    return np.stack(
        (
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ),
        axis=-1,
    )


def point_rows(jp: np.ndarray, jr: np.ndarray, r: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Rows ``dᵀ J_Q`` of points Q on bodies, batched.

    Parameters
    ----------
    jp, jr : (n, 3, nv)   translational Jacobian at each body's centre of mass, rotational one
    r : (n, 3) [m]        Q − centre of mass, world
    dirs : (n, k, 3)      unit directions d, world

    Returns
    -------
    (n, k, nv)            ``dᵀ Jp + ((Q − c) × d)ᵀ Jr``; its transpose maps a force d at Q to
                          the generalised force (the mapping of ``xfrc_applied``).
    """
    rxd = cross(r[:, None, :], dirs)
    return np.einsum("nkj,njv->nkv", dirs, jp) + np.einsum("nkj,njv->nkv", rxd, jr)
