"""Jacobian rows of points fixed to bodies (seed (1.12)-(1.15), stage 4 of docs/architecture.md):
:func:`point_rows` (numpy, from MuJoCo's body Jacobians) and :func:`point_rows_kernel`
(compiled, from ``cdof`` along the dof chains) that the constraint rows, the flange velocities
and the second contacts' rows use; and the second contacts' normal rows,
:func:`second_rows_numpy` / :func:`second_rows_compiled` (one signature, chosen once by the
layer; the compiled one where this step's second contacts were evaluated on the packed
geometry, else the numpy one).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wheelrail_mj.jit import jit as _jit
from wheelrail_mj.kernels.layout import O_GAP, O_Q, O_R, O_TANA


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


@dataclass(slots=True, eq=False)
class SecondRowsModel:
    """What the second rows need of the layer (fixed per layer): ``carrier``, ``wheel`` (n,)
    int64 body ids, ``site_ids`` (n,) the wheel sites, ``tree`` (body_rootid, body_dofadr,
    body_dofnum, body_parentid, dof_parentid) of the model, ``scratch`` an (n,) NaN placeholder
    of the kernel's unused inputs, ``geo`` the packed geometry (None where it does not apply)."""

    carrier: np.ndarray
    wheel: np.ndarray
    site_ids: np.ndarray
    tree: tuple
    scratch: np.ndarray
    geo: Any


def second_rows_numpy(rm: SecondRowsModel, d: Any, f: Any, pairs: Any, idx: np.ndarray,
                      fp: Any, droll: np.ndarray | None, frame_R: np.ndarray) -> dict:
    """The second contacts of the paired wheels ``idx`` (m,) from their contact ``fp`` (all n
    wheels, local {IC}): a dict of ``wheel`` (m,) index, ``w``, ``Q`` (m,3) world, ``normal``
    (m,3) world, ``gap`` (m,) normal distance [m] (h1 cos α), ``J``, ``J_rate`` (m, nv) normal
    rows (1.14–1.15; ``J_rate`` with the local track frame's roll rate ``droll`` dφ/ds, as the
    main rows), ``v_material`` (m,3) [m/s] the wheel's material point velocity at Q, and the
    rows' ``carrier``, ``wheel_body``."""
    R, origin = f.R[idx], f.origin[idx]
    Q_loc = np.asarray(fp.Q)[idx]
    Q = origin[:, :] + np.einsum("nj,nji->ni", Q_loc, R)
    normal = np.einsum("nj,nji->ni", np.asarray(fp.R)[idx, 2, :], R)
    tan_a = np.asarray(fp.tan_alpha)[idx]
    cos_a = 1.0 / np.sqrt(1.0 + tan_a * tan_a)
    gap = np.asarray(fp.gap)[idx] * cos_a
    m_ = idx.size
    carrier = np.asarray(rm.carrier, dtype=np.int64)[idx]
    wheel = np.asarray(rm.wheel, dtype=np.int64)[idx]
    x_site = np.asarray(d.site_xpos)[np.asarray(rm.site_ids)[idx]]
    body = np.concatenate([carrier, np.repeat(wheel, 3), carrier])
    pts = np.concatenate([Q, np.repeat(Q, 3, axis=0), x_site])
    dirs = np.concatenate([normal, np.tile(np.eye(3), (m_, 1)),
                           np.asarray(frame_R)[idx, 0, :]])
    rows = np.zeros((5 * m_, d.qvel.shape[0]))
    point_rows_kernel(d.cdof, d.subtree_com, *rm.tree, body, pts, dirs,
                      np.zeros(5 * m_, dtype=np.bool_), rows, True)
    qvel = f.qvel
    J = rows[:m_]
    J_rate = J
    if droll is not None:  # the cant ramp's roll rate at the wheel, from the rows stage
        droll = droll[idx]
        if droll.any():
            dh_ds = -droll * (Q_loc[:, 1] + tan_a * Q_loc[:, 2])
            J_rate = J + (dh_ds * cos_a)[:, None] * rows[4 * m_:]
    v_mat = (rows[m_: 4 * m_] @ qvel).reshape(m_, 3)
    return dict(wheel=idx, w=pairs.second_w[idx], Q=Q, normal=normal, gap=gap, J=J,
                J_rate=J_rate, v_material=v_mat, carrier=carrier, wheel_body=wheel)


def second_rows_compiled(rm: SecondRowsModel, d: Any, f: Any, pairs: Any, idx: np.ndarray,
                         fp: Any, droll: np.ndarray | None, frame_R: np.ndarray) -> dict:
    """:func:`second_rows_numpy` as one compiled call on the packed rows of the second contacts
    (:func:`second_rows_kernel`, same equations) where ``fp`` is the packed evaluation; else
    :func:`second_rows_numpy`."""
    g = rm.geo
    if not (g is not None and g.pair_bufs is not None and fp.w.base is g.pair_bufs[1][0]):
        return second_rows_numpy(rm, d, f, pairs, idx, fp, droll, frame_R)
    m_ = idx.size
    nv = d.qvel.shape[0]
    Q, normal = np.empty((m_, 3)), np.empty((m_, 3))
    gap, v_mat = np.empty(m_), np.empty((m_, 3))
    J, J_rate = np.empty((m_, nv)), np.empty((m_, nv))
    packed = g.pair_bufs[1][0]
    rate = second_rows_kernel(
        packed, idx, f.R, f.origin, rm.carrier, rm.wheel, g.x_site, frame_R, d.cdof,
        d.subtree_com, *rm.tree, f.qvel, rm.scratch if droll is None else droll,
        droll is not None, Q, normal, gap, J, J_rate, v_mat)
    return dict(wheel=idx, w=pairs.second_w[idx], Q=Q, normal=normal, gap=gap, J=J,
                J_rate=J_rate if rate else J, v_material=v_mat,
                carrier=rm.carrier[idx], wheel_body=rm.wheel[idx])


@_jit
def point_rows_kernel(cdof, subtree_com, body_rootid, body_dofadr, body_dofnum, body_parentid,
                      dof_parentid, body, point, dirs, rotational, out, clear=True):
    """Rows ``dᵀ Jp(point)`` (translational) or ``dᵀ Jr`` (rotational) of points on bodies.

    Parameters
    ----------
    cdof : (nv, 6)        MuJoCo's ``cdof`` (rotation, translation) about the subtree centres
    subtree_com : (nbody, 3) [m]
    body_rootid, body_dofadr, body_dofnum, body_parentid : (nbody,) int
    dof_parentid : (nv,) int
    body : (m,) int       body of each row
    point : (m, 3) [m]    world point of each row (ignored for rotational rows)
    dirs : (m, 3)         direction d of each row, world
    rotational : (m,) bool
    out : (m, nv)         written: the rows (zero outside each body's dof chain)
    clear : bool          zero each row first; False only for a buffer that is zero off the
                          chains and keeps the same body per row (the solver's row buffers:
                          then O(chain) per row instead of O(nv), linear in a train)
    """
    m = body.shape[0]
    for r in range(m):
        if clear:
            for j in range(out.shape[1]):
                out[r, j] = 0.0
        b = body[r]
        while b > 0 and body_dofnum[b] == 0:  # a welded body moves with its parent's dofs
            b = body_parentid[b]
        if b <= 0:
            continue
        root = body_rootid[b]
        ox = point[r, 0] - subtree_com[root, 0]
        oy = point[r, 1] - subtree_com[root, 1]
        oz = point[r, 2] - subtree_com[root, 2]
        dx, dy, dz = dirs[r, 0], dirs[r, 1], dirs[r, 2]
        j = body_dofadr[b] + body_dofnum[b] - 1
        while j >= 0:
            wx, wy, wz = cdof[j, 0], cdof[j, 1], cdof[j, 2]
            if rotational[r]:
                out[r, j] = dx * wx + dy * wy + dz * wz
            else:
                vx = cdof[j, 3] + wy * oz - wz * oy
                vy = cdof[j, 4] + wz * ox - wx * oz
                vz = cdof[j, 5] + wx * oy - wy * ox
                out[r, j] = dx * vx + dy * vy + dz * vz
            j = dof_parentid[j]


@_jit
def second_rows_kernel(fp, idx, R, origin, carrier, wheel, x_site, frame_R, cdof, subtree_com,
                       body_rootid, body_dofadr, body_dofnum, body_parentid, dof_parentid, qvel,
                       droll, use_droll, Q, normal, gap, J, J_rate, v_mat):
    """:func:`second_rows_numpy` on the packed rows ``fp`` (n, N_OUT) of the second
    contacts (contact_at at their w): for the m paired wheels ``idx`` the world point Q (m, 3),
    normal (m, 3), normal gap h1 cos α (m,), the normal rows J (m, nv) (1.14–1.15), J_rate (m,
    nv) with the track frame's roll rate (``droll`` (n,) dφ/ds, where ``use_droll``) and the
    wheel's material point velocity v_mat (m, 3) at Q. Returns whether J_rate differs from J
    (else J_rate is left unwritten)."""
    m = idx.shape[0]
    nv = qvel.shape[0]
    body = np.empty(5 * m, dtype=np.int64)
    pts = np.empty((5 * m, 3))
    dirs = np.zeros((5 * m, 3))
    rot = np.zeros(5 * m, dtype=np.bool_)
    coef = np.zeros(m)
    any_rate = False
    for k in range(m):
        i = idx[k]
        for c in range(3):
            q = origin[i, c]
            nn = 0.0
            for j in range(3):
                q += fp[i, O_Q + j] * R[i, j, c]
                nn += fp[i, O_R + 6 + j] * R[i, j, c]
            Q[k, c] = q
            normal[k, c] = nn
        ta = fp[i, O_TANA]
        ca = 1.0 / np.sqrt(1.0 + ta * ta)
        gap[k] = fp[i, O_GAP] * ca
        body[k] = carrier[i]
        body[4 * m + k] = carrier[i]
        for c in range(3):
            pts[k, c] = Q[k, c]
            dirs[k, c] = normal[k, c]
            pts[4 * m + k, c] = x_site[i, c]
            dirs[4 * m + k, c] = frame_R[i, 0, c]
        for a in range(3):
            r = m + 3 * k + a
            body[r] = wheel[i]
            for c in range(3):
                pts[r, c] = Q[k, c]
            dirs[r, a] = 1.0
        if use_droll and droll[i] != 0.0:
            any_rate = True
            coef[k] = -droll[i] * (fp[i, O_Q + 1] + ta * fp[i, O_Q + 2]) * ca
    rows = np.zeros((5 * m, nv))
    point_rows_kernel(cdof, subtree_com, body_rootid, body_dofadr, body_dofnum, body_parentid,
                      dof_parentid, body, pts, dirs, rot, rows, False)
    for k in range(m):
        for j in range(nv):
            J[k, j] = rows[k, j]
        if any_rate:
            for j in range(nv):
                J_rate[k, j] = rows[k, j] + coef[k] * rows[4 * m + k, j]
        for a in range(3):
            acc = 0.0
            for j in range(nv):
                acc += rows[m + 3 * k + a, j] * qvel[j]
            v_mat[k, a] = acc
    return any_rate
