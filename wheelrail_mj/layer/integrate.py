"""MuJoCo's part of the step after the layer (docs/architecture.md, "The stages of one step"):
``mj_step2``, or on the compiled path, where the layer's sparse solve already is MuJoCo's
constraint solve (the solve model's ``euler_shortcut``: only equality rows, Newton's cost
quadratic, one exact step), ``mj_Euler`` on the layer's qacc. Both versions have one signature:

    advance(sm, m, d, Mq) -> None

``sm``: the unilateral solve's :class:`~wheelrail_mj.layer.active_set.SolveModel` (its
``qacc_next``: the shortcut's qacc, or None; consumed here); ``Mq`` (nv,) a buffer for M qacc.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np


def advance_numpy(sm: Any, m: mujoco.MjModel, d: mujoco.MjData, Mq: np.ndarray) -> None:
    """``mj_step2``: MuJoCo's constraint solve with the layer's forces present, then its
    integrator (the numpy path never takes the shortcut)."""
    sm.qacc_next = None
    mujoco.mj_step2(m, d)


def advance_compiled(sm: Any, m: mujoco.MjModel, d: mujoco.MjData, Mq: np.ndarray) -> None:
    """``mj_Euler`` on the layer's qacc where the sparse solve gave one (``sm.qacc_next``: what
    mj_step2's constraint solve would return), else ``mj_step2``."""
    qn = sm.qacc_next
    if qn is None:
        mujoco.mj_step2(m, d)
        return
    # mj_Euler integrates K⁻¹ (qfrc_smooth + qfrc_constraint): both are brought to the new
    # qacc (efc_force too, in the sparse solve)
    mujoco.mj_fwdAcceleration(m, d)
    d.qacc[:] = qn
    sm.qacc_next = None
    mujoco.mj_mulM(m, d, Mq, d.qacc)
    d.qfrc_constraint[:] = Mq - d.qfrc_smooth
    mujoco.mj_Euler(m, d)
