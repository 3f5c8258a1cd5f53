"""The forward drive inside the step (``ConstantSpeedDrive.kick`` after ``mj_step1``, issue 7)
against the drive as a callback before the step (the reference order), and against the physics
it prescribes: the driven body's origin moves along the local track tangent at speed V at the
start of every step (§1.4.3, "the pivot C travels at constant speed along the centreline")."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from wheelrail_mj.simulation import Simulation

MODELS = Path(__file__).resolve().parents[1] / "models"
# a clothoid and a curve: the tangent turns, so the kick's direction changes every step
CURVE = "straight L=1; transition L=10 R=200; curve R=200"
STEPS = 300  # 0.3 s at dt = 1 ms: through the straight into the transition at V = 10 m/s


def _sim(fuse: bool) -> Simulation:
    sim = Simulation(MODELS / "wheelset" / "wheelset_free.xml", layout=CURVE, dt=1e-3)
    sim.fuse_drive = fuse
    return sim


def test_fused_drive_same_trajectory() -> None:
    a, b = _sim(True), _sim(False)
    for _ in range(STEPS):
        a.step()
        b.step()
    assert a.stopped is None and b.stopped is None
    # The same equations on the same state in the same order (mj_step1's position stage does
    # not read qvel; its velocity stage is recomputed after the kick): equal to round-off
    # (observed bit-identical; 1e-12 of the state's scale leaves room for BLAS reordering).
    np.testing.assert_allclose(a.data.qpos, b.data.qpos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.data.qvel, b.data.qvel, rtol=0,
                               atol=1e-12 * np.abs(b.data.qvel).max())
    assert abs(a.drive.last_force - b.drive.last_force) <= 1e-9 * abs(b.drive.last_force)


def test_fused_drive_holds_speed_along_track() -> None:
    sim = _sim(True)
    m, d = sim.model, sim.data
    bid = sim.vehicle.drive.body_id
    V = sim.drive.speed
    jacp = np.zeros((3, m.nv))
    s_start = []
    for _ in range(STEPS):
        sim.step()
        # after the step MuJoCo's kinematics are still those of the step's start (mj_Euler
        # does not recompute them): the tangent and J_B where the kick was applied
        fr = sim.vehicle.track.local_frame(d.xpos[bid][None])
        s_start.append(fr.s[0])
        t = fr.R[0, 0]
        mujoco.mj_jacBody(m, d, jacp, None, bid)
        v_along = float(t @ (jacp @ sim.solver.qvel_start))
        # the least impulsive change makes J q̇ = V exactly, up to round-off of a 6-dof solve
        # with M⁻¹ (relative 1e-12 of V; 1e-10 leaves margin)
        assert abs(v_along - V) < 1e-10 * V
    assert sim.stopped is None
    # The body's arc length advances at V on average: within a step the creep forces change
    # the speed by at most max|last_force| h / m (≈ 520 N × 1 ms / 1022 kg = 5e-4 m/s, 5e-5 of
    # V, restored by the next kick), and the centreline projection of the body's path differs
    # by the factor 1 / (1 − κ y) (κ ≤ 1/200 m⁻¹, |y| of mm: ≤ 2.5e-5): 1e-4 relative.
    mean_speed = (s_start[-1] - s_start[0]) / ((STEPS - 1) * m.opt.timestep)
    assert abs(mean_speed - V) < 1e-4 * V
