"""The end-of-step gap projection (wheelrail_mj/gap_projection.py, issue 12 "Accuracy").

Scenario: the suspended S1002/UIC60 wheelset (models/wheelset/scene_suspended.xml) at
1.15 v_c = 125.5 m/s (v_c = 109.16 m/s, docs/compare/results.json, the linear critical speed of
``analysis.stability.critical_speed``), 0.5 mm lateral start: the centred running is linearly
unstable and the wheelset hunts flange to flange; the first flange impacts come at t ≈ 0.15 s,
then one every ~37 ms (a half hunting cycle). The window below, 0.32 s, holds at least four.

Criterion (issue 12): every carrying main contact's gap |h1| ≤ 50 µm at every record. A
record's gap is the step's start gap: the end state of the step before.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from wheelrail_mj import gap_projection as gp
from wheelrail_mj.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "models" / "wheelset" / "scene_suspended.xml"
SPEED = 125.5  # [m/s] 1.15 v_c (module notes)
LATERAL = 5e-4  # [m] wheelset_y at the start, as docs/compare case (c)
DURATION = 0.32  # [s] at least four flange impacts (module notes)
GAP_LIMIT = 50e-6  # [m] issue 12
# [rad] a main contact this steep is on the flange flank (S1002/UIC60: tread ≤ 0.1 rad, the
# flank's 70° = 1.22 rad): that record is a flange impact
FLANK_ANGLE = 1.0
# UIC60's gauge-corner radius, its smallest (EN 13674-1: R 13 mm): the largest relative
# curvature of the pair, the flange root's concave wheel making it only smaller
KAPPA = 1.0 / 0.013  # [1/m]
FLANGE_ANGLE = 1.223  # [rad] the flank's contact angle (records of this scenario)


def _sim(normal: str, projection: bool) -> Simulation:
    sim = Simulation(SCENE, speed=SPEED, dt=1e-3, normal=normal, on_lift="release",
                     gap_projection=projection)
    sim.data.qpos[3] = LATERAL  # wheelset_y
    sim.settle()
    return sim


def _records(sim: Simulation) -> tuple[np.ndarray, int]:
    """(|h1| of the carrying main contacts, 0 elsewhere) per record, and the number of records
    on the flange flank."""
    r = sim.run(DURATION, progress=False)
    a = r.arrays
    carrying = np.asarray(a["normal_force"]) > 0.0
    gap = np.where(carrying, np.abs(np.asarray(a["gap"])), 0.0)
    flank = int(np.sum(carrying & (np.asarray(a["contact_angle"]) > FLANK_ANGLE)))
    assert not sim.stopped, sim.stopped
    return gap, flank


@pytest.mark.parametrize("normal", ["equality", "contact"])
def test_flange_impacts_keep_gaps_within_50_um(normal):
    """With the projection every carrying main contact's |h1| ≤ 50 µm at every record; the
    plain step (``gap_projection=False``, the behaviour of 1f0f79c) exceeds it in the same
    window (docs/compare: up to 0.74 mm), so the window does hold flange impacts."""
    gap_on, flank_on = _records(_sim(normal, True))
    gap_off, flank_off = _records(_sim(normal, False))
    assert flank_on >= 4 and flank_off >= 4  # impacts in both runs
    assert gap_off.max() > 2 * GAP_LIMIT
    assert gap_on.max() <= GAP_LIMIT, f"{normal}: max carrying gap {gap_on.max():.3g} m"


def _impact_state() -> Simulation:
    """The plain step run to the end of the first step that leaves a main contact > 100 µm
    inside its rail (a flange impact)."""
    sim = _sim("equality", False)
    m, d = sim.model, sim.data
    for _ in range(int(DURATION / 1e-3)):
        sim.step()
        mujoco.mj_kinematics(m, d)
        g = sim.solver.contact_gaps(m, d, rows=False).gap
        if g.min() < -1e-4:
            return sim
    raise AssertionError("no flange impact in the window")


def test_projection_leaves_a_consistent_state(monkeypatch):
    """At a flange impact's end state: one Newton iteration (the linear projection) leaves a
    residual within the linearisation's bound, the full projection brings S's gaps to the band
    ±TRIGGER to TOL, the prescribed frame does not move, and no moved carrying row separates
    faster than the next step's stabilisation asks.

    Bound: the projection solves g + J δq = target; the gap along the normal is exact to first
    order, and its second-order term is that of the contact point sliding on the profiles,
    |r| ≤ ½ κ |δp|² with κ ≤ 1/13 mm (UIC60's gauge corner) and |δp| the contact point's
    displacement; the M-metric moves the wheelset mostly sideways, so |δp| ≤ |g| / cos γ with γ
    the flank's contact angle (1.223 rad): |r| ≤ ½ κ g² / cos² γ."""
    sim = _impact_state()
    m, d = sim.model, sim.data
    qpos0, qvel0 = np.array(d.qpos), np.array(d.qvel)
    frame = np.array(sim.vehicle.drive.dofs)  # frame_x, frame_y, frame_yaw (qpos = dof here)
    monkeypatch.setattr(gp, "MAX_ITERATIONS", 1)
    p = gp.GapProjector(sim.solver, m)
    assert p.after_step(m, d)
    rep = p.last
    g0 = np.max(np.abs(rep.gap_before - rep.target))  # the correction asked for
    bound = 0.5 * KAPPA * g0**2 / np.cos(FLANGE_ANGLE) ** 2
    assert rep.iterations == 1 and g0 > 1e-4
    assert np.max(np.abs(rep.gap_after - rep.target)) <= bound, (rep.gap_after, bound)
    # the full projection from the same state: every row of S within the band ±TRIGGER
    d.qpos[:], d.qvel[:] = qpos0, qvel0
    monkeypatch.setattr(gp, "MAX_ITERATIONS", 4)
    p = gp.GapProjector(sim.solver, m)
    assert p.after_step(m, d)
    rep = p.last
    assert np.max(np.abs(rep.gap_after - rep.target)) <= gp.TOL
    assert np.max(np.abs(rep.gap_after)) <= gp.TRIGGER + gp.TOL
    assert np.array_equal(d.qpos[frame], qpos0[frame])
    assert np.array_equal(d.qvel[frame], qvel0[frame])
    # a moved carrying row separates no faster than the next step's stabilisation asks,
    # J v ≤ −β g / h (1e-9 m/s: round-off against the ~0.1 m/s the projection changes)
    mujoco.mj_comPos(m, d)
    g, J, f = sim.solver.contact_gaps(m, d).stacked()
    moved = rep.rows[rep.gap_before != rep.target]
    carrying = moved[f[moved] > 0]
    beta, h = sim.solver.options.beta, m.opt.timestep
    assert carrying.size
    assert np.all((J @ d.qvel)[carrying] <= -beta * g[carrying] / h + 1e-9)


STORED = ROOT / "benchmarks" / "data" / "accuracy_1f0f79c.npz"


def test_off_reproduces_the_commit_before():
    """``gap_projection=False`` is the plain step: the Tramway 2000 curve entry's attack
    angles over its first 0.3 s equal those stored from commit 1f0f79c to 1e-9 rad (issue 12;
    benchmarks/bench_accuracy.py compares the whole 6 s run)."""
    ref = np.load(STORED)
    sim = Simulation(ROOT / "models" / "tramway2000" / "scene.xml", dt=1e-3, on_lift="release",
                     gap_projection=False)
    n = 300
    att = np.empty((n, ref["attack"].shape[1]))
    for k in range(n):
        sim.step()
        RG = sim.solver.last.RG_local
        att[k] = np.arctan2(RG[:, 0, 1], RG[:, 0, 0])
    assert np.max(np.abs(att - ref["attack"][:n])) <= 1e-9
