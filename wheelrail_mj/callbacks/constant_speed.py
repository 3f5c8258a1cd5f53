"""Constant-speed drive along the track centreline (Samin & Fisette §1.4.3: "the pivot C travels
at constant speed along the track centreline").

Three modes, chosen by the model's ``wheelrail:drive`` annotation (docs/mjcf_annotations.md):

``pivot`` (``site=C``)
    :func:`wheelrail_mj.mjcf.load_vehicle` adds a driver body with two world slides (x, y) and a
    ``connect`` equality between the vehicle's site C and the driver. Each step this callback
    prescribes the driver's qpos and qvel so that its anchor follows ``C(s0 + V t)``; MuJoCo's own
    constraint solver keeps the connect closed (the vehicle is pulled along, free to yaw and
    roll about C). The driver dofs carry an armature of 1e12 kg: the rest of the train, of
    practically infinite inertia, so the connect's reaction does not change their velocity
    within a step. Unlike a mocap body, the driver has a real velocity, so the equality sees
    no spurious relative velocity and there is no lag.
``frame`` (``body=F``)
    The model's top-level frame body F has slides along world x, y and a hinge about world z;
    they are prescribed along the centreline (position, heading and their rates) every step.
    The suspended wheelset's frame is driven this way; its joints should carry a large armature
    for the same reason.
``forward`` (``body=B``)
    Constant forward speed of a free body (the Klingel test's free wheelset): before each step
    the velocity of B's origin along the local track direction is set to V by the least
    impulsive change, ``Δq̇ = M⁻¹ Jᵀ (V − J q̇) / (J M⁻¹ Jᵀ)`` with ``J = t·J_B`` (one row);
    lateral, yaw and all other motions stay free. The impulse is recorded
    (:attr:`ConstantSpeedDrive.last_force` = impulse / dt, the traction force).

Call signature: ``drive.before_step(model, data)`` before every ``mj_step`` (or before the
solver's step); a :class:`ConstantSpeedDrive` is also a callable ``drive(sim)`` for
``Simulation(callbacks=[drive])``, which calls ``before_step(sim.model, sim.data)``.
Time is ``data.time``; ``s(t) = s0 + V (t − t0)``, with ``t0`` and ``s0`` taken at the first
call (or after :meth:`ConstantSpeedDrive.reset`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np


@dataclass
class ConstantSpeedDrive:
    """The drive of a vehicle (see the module docstring).

    Parameters
    ----------
    vehicle : wheelrail_mj.mjcf.Vehicle     with ``vehicle.drive`` set
    speed : float | None                    [m/s]; None: the annotation's speed
    """

    vehicle: Any
    speed: float | None = None
    last_force: float = 0.0  # [N] forward mode: traction impulse of the last step / dt
    _t0: float | None = field(default=None, repr=False)
    _s0: float = field(default=0.0, repr=False)
    _offset: np.ndarray = field(default_factory=lambda: np.zeros(3), repr=False)
    _q0: np.ndarray = field(default_factory=lambda: np.zeros(3), repr=False)
    _h0: float = field(default=0.0, repr=False)
    _s_hint: np.ndarray | None = field(default=None, repr=False)
    _s_prev: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        spec = self.vehicle.drive
        if spec is None:
            raise ValueError(
                f"{self.vehicle.path}: no wheelrail:drive annotation. fix: add "
                '<text name="wheelrail:drive" data="site=C speed=10"/> (docs/mjcf_annotations.md)'
            )
        if self.speed is None:
            self.speed = float(spec.speed)
        self.spec = spec

    # -- public ----------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget the reference (the next call takes t0, s0 from the current state)."""
        self._t0 = None
        self._s_hint = None
        self._s_prev = None

    def __call__(self, sim: Any) -> None:
        self.before_step(sim.model, sim.data)

    def before_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Prescribe the driven joints (pivot, frame) or the forward speed at ``data.time``."""
        if self.spec.mode == "forward":
            self._forward(model, data)
            return
        if self._t0 is None:
            self._reference(model, data)
        s = self._s0 + self.speed * (data.time - self._t0)
        self.apply(model, data, s)

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, s: float) -> None:
        """Set the driven joints to the centreline pose at arc length ``s`` [m] and speed V."""
        track = self.vehicle.track
        alignment = getattr(track, "alignment", None)
        cb = self.__dict__.get("_cbuf")
        if cb is None:  # scratch of the per-step centreline (s, position, heading, κ, roll)
            cb = self._cbuf = (np.zeros(1), np.zeros((1, 3)), np.zeros(1), np.zeros(1),
                               np.zeros(1))
        cb[0][0] = s
        if hasattr(alignment, "centre_into") and alignment.centre_into(*cb):
            _, pos, th, kap, _ = cb
        else:
            pos, th, kap, _ = track.centreline(np.array([s]))
        c, sn = math.cos(th[0]), math.sin(th[0])
        k = float(kap[0])
        lon, lat = self._offset[0], self._offset[1]
        # Reference point = C(s) + lon t + lat n (horizontal), n = (−sin, cos); d/ds: t' = κ n,
        # n' = −κ t.
        px = pos[0, 0] + lon * c - lat * sn
        py = pos[0, 1] + lon * sn + lat * c
        vx = self.speed * ((1.0 - k * lat) * c - k * lon * sn)
        vy = self.speed * ((1.0 - k * lat) * sn + k * lon * c)
        dx, dy, dyaw = self.spec.dofs
        ax, ay, ayaw = self.spec.qpos_adr
        data.qpos[ax] = px - self._base[0]
        data.qvel[dx] = vx
        if ay >= 0:
            data.qpos[ay] = py - self._base[1]
            data.qvel[dy] = vy
        if ayaw >= 0:
            data.qpos[ayaw] = self._q0[2] + (float(th[0]) - self._h0)
            data.qvel[dyaw] = self.speed * k

    # -- internals -------------------------------------------------------------------------

    def _reference(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """t0, s0 and the driven point's offset from the centreline, from the current qpos."""
        ax, ay, ayaw = self.spec.qpos_adr
        bid = self.spec.body_id
        q = np.array([data.qpos[ax], data.qpos[ay] if ay >= 0 else 0.0,
                      data.qpos[ayaw] if ayaw >= 0 else 0.0])
        # Root body with world-axis slides: origin = body_pos + (qx, qy, 0).
        self._base = np.array(model.body_pos[bid], dtype=float)
        p = self._base + np.array([q[0], q[1], 0.0])
        fr = self.vehicle.track.local_frame(p[None, :])
        self._s0 = float(fr.s[0])
        c, sn = float(np.cos(fr.heading[0])), float(np.sin(fr.heading[0]))
        d = p - fr.origin[0]
        self._offset = np.array([d[0] * c + d[1] * sn, -d[0] * sn + d[1] * c, d[2]])
        self._q0 = q
        self._h0 = float(fr.heading[0])
        self._t0 = float(data.time)

    def _forward(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        # Fresh kinematics and mass matrix at the current qpos (mj_step has integrated since the
        # last mj_forward).
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_crb(model, data)
        mujoco.mj_factorM(model, data)
        self.kick(model, data)

    def kick(self, model: mujoco.MjModel, data: mujoco.MjData) -> bool:
        """The forward mode's velocity change on the position stage already in ``data``
        (``xpos``, ``qLD`` at the current qpos: after ``mj_fwdPosition`` or ``mj_step1``).

        The least impulsive change ``Δq̇ = M⁻¹ Jᵀ (V − J q̇) / (J M⁻¹ Jᵀ)`` of the module
        docstring, with ``J = t·J_B``. :class:`wheelrail_mj.simulation.Simulation` calls it
        inside the step, after ``mj_step1`` (whose position stage is the same, qvel-independent
        one this method would otherwise recompute), and then recomputes MuJoCo's velocity stage
        with the new qvel. Returns whether qvel changed.
        """
        buf = self.__dict__.get("_buf")
        if buf is None or buf[0] is not model:
            buf = self._buf = self._kick_buffers(model)
        _, bid, frames, jacp, J, minv_jt, px, py, origin, R, kap, roll, th, jit_kernels = buf
        p = data.xpos[bid]
        s = None
        if self._s_hint is not None and frames is not None:
            px[0] = p[0]
            py[0] = p[1]
            # warm start 2 s − s_prev (the body moves ~V h per step: one Newton evaluation
            # fewer, the same root to the track's NEWTON_TOL)
            prev = self._s_prev
            s = (2.0 * self._s_hint - prev if prev is not None
                 else np.array(self._s_hint, dtype=float))
            if not frames.frames_into(px, py, s, origin, R, kap, roll, th):
                s = None
        if s is not None:
            self._s_prev = self._s_hint
            self._s_hint = s
            t = R[0, 0]
        else:
            fr = self.vehicle.track.local_frame(p[None, :], self._s_hint)
            self._s_prev = None
            self._s_hint = fr.s
            t = fr.R[0, 0]
        mujoco.mj_jacBody(model, data, jacp, None, bid)
        if jit_kernels is not None:  # the same arithmetic, two compiled calls
            jit_kernels.drive_kick_kernel(jacp, R if s is not None else fr.R, J)
            mujoco.mj_solveM(model, data, minv_jt, J)
            lam = jit_kernels.drive_apply_kernel(J, minv_jt, data.qvel, float(self.speed))
            if not math.isfinite(lam):
                return False
        else:
            Jr = J[0]
            np.dot(t, jacp, out=Jr)
            mujoco.mj_solveM(model, data, minv_jt, J)
            mj = minv_jt[0]
            a = Jr @ mj
            if a <= 0.0:
                return False
            qvel = data.qvel
            lam = (self.speed - Jr @ qvel) / a
            mj *= lam
            qvel += mj
        self.last_force = float(lam) / model.opt.timestep
        return True

    def _kick_buffers(self, model: mujoco.MjModel) -> tuple:
        """Scratch of :meth:`kick` for this model: the drive body, the track's compiled frame
        entry point (None: the LocalTrackFrame path), J_B (3, nv), the row J and M⁻¹Jᵀ (1, nv),
        the one point's local frame, the compiled kick kernels (None without numba)."""
        nv = model.nv
        alignment = getattr(self.vehicle.track, "alignment", None)
        frames = alignment if hasattr(alignment, "frames_into") else None
        from wheelrail_mj.callbacks import drive_kernels

        return (model, int(self.spec.body_id), frames, np.zeros((3, nv)), np.zeros((1, nv)),
                np.zeros((1, nv)), np.zeros(1), np.zeros(1), np.zeros((1, 3)),
                np.zeros((1, 3, 3)), np.zeros(1), np.zeros(1), np.zeros(1),
                drive_kernels if drive_kernels.AVAILABLE else None)

    def fused(self) -> bool:
        """Whether :meth:`kick` can run inside the step (forward mode: only qvel is set; the
        pivot and frame modes set qpos too, so they stay before the step)."""
        return self.spec.mode == "forward"


def make_drive(vehicle: Any, speed: float | None = None) -> ConstantSpeedDrive | None:
    """The vehicle's drive, or None if the model has no ``wheelrail:drive`` annotation."""
    if getattr(vehicle, "drive", None) is None:
        return None
    return ConstantSpeedDrive(vehicle, speed)
