"""The per-step wheel/rail layer (wheelrail_mj/solver.py): rows, MuJoCo coupling, statics,
contact mode, lift events."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from wr_models import MASS, R0, wheelset_vehicle

from wheelrail_mj.simulation import Simulation
from wheelrail_mj.solver import WheelRailSolver, constrained_hessian, point_rows

G = 9.81  # the test models' gravity


def test_point_rows_is_the_jacobian_of_the_point():
    """dᵀ J_Q from the COM Jacobians equals dᵀ mj_jac at Q: the same linear map (exact, so
    the tolerance is round-off)."""
    v = wheelset_vehicle()
    m, d = v.model, mujoco.MjData(v.model)
    rng = np.random.default_rng(1)
    d.qpos[3:7] = [0.99, 0.05, 0.03, 0.02]
    d.qpos[3:7] /= np.linalg.norm(d.qpos[3:7])
    d.qvel[:] = rng.normal(size=m.nv)
    mujoco.mj_forward(m, d)
    b = v.body_ids[0]
    Q = np.array([0.1, 0.7, -0.4])
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacBodyCom(m, d, jp, jr, b)
    dirs = rng.normal(size=(1, 2, 3))
    rows = point_rows(jp[None], jr[None], (Q - d.xipos[b])[None], dirs)[0]
    jq = np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jq, None, Q, b)
    np.testing.assert_allclose(rows, dirs[0] @ jq, atol=1e-12)


def test_constrained_hessian_predicts_mujoco_response():
    """With MuJoCo constraints active, an extra generalised force f changes qacc by H⁻¹ f,
    H = M + J_cᵀ D J_c over the active rows (the quadratic Newton cost; DESIGN.md). A pendulum
    closed by a connect equality; tolerance: the Newton solver's own tolerance (1e-10 rel)."""
    xml = """<mujoco><option solver="Newton" tolerance="1e-14" iterations="200"/>
    <worldbody><body name="a" pos="0 0 1"><joint type="hinge" axis="0 1 0"/>
    <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.02" mass="1"/>
    <body name="b" pos="0.5 0 0"><joint type="hinge" axis="0 1 0"/>
    <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.02" mass="1"/></body></body></worldbody>
    <equality><connect body1="b" anchor="0.5 0 0" body2="world"/></equality></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qpos[:] = [0.1, -0.2]
    mujoco.mj_forward(m, d)
    a0 = d.qacc.copy()
    H = constrained_hessian(m, d)
    f = np.array([3.0, -1.0])
    d.qfrc_applied[:] = f
    mujoco.mj_forward(m, d)
    da = d.qacc - a0
    np.testing.assert_allclose(da, np.linalg.solve(H, f), rtol=1e-8, atol=1e-10)
    # and M alone would be wrong by a lot (the reason for H)
    M = np.zeros((2, 2))
    mujoco.mj_fullM(m, d, M)
    assert np.abs(np.linalg.solve(M, f) - da).max() > 0.1 * np.abs(da).max()


@pytest.mark.parametrize("dt, gap_limit", [(2e-4, 1e-6), (1e-3, 5e-6)])
def test_statics_and_gap(dt, gap_limit):
    """Wheelset at rest on the rails: Σ of the normal forces' vertical components equals the
    weight to 1e-6 relative (the equality enforces h1 = 0 with zero velocity, so static
    equilibrium is exact up to the linear solve's round-off); then rolling at 20 m/s with a 2 mm
    lateral offset (Klingel motion, varying contact points) the gap stays under the limit of the
    issue (1 µm at 0.2 ms, 5 µm at 1 ms)."""
    v = wheelset_vehicle(dt=dt)
    sim = Simulation(v, speed=0.0, dt=dt)
    r = sim.run(0.1, progress=False)
    Nz = np.einsum("kn,kn->k", r.normal_force, _normal_z(sim, r))
    weight = MASS * G
    assert np.abs(Nz[-1] / weight - 1.0) < 1e-6
    assert np.abs(r.gap).max() < gap_limit

    v = wheelset_vehicle(dt=dt)
    sim = Simulation(v, speed=20.0, dt=dt)
    sim.data.qpos[1] = 0.002
    sim.settle()
    r = sim.run(0.3, progress=False)
    assert sim.stopped is None
    assert np.abs(r.gap).max() < gap_limit
    assert np.isfinite(r.normal_force).all()


def _normal_z(sim, r):
    # vertical component of the rail normal R3 = (0, −sin α, cos α) on straight track
    ta = np.tan(r.contact_angle * sim.vehicle.side_sign)
    return 1.0 / np.sqrt(1.0 + ta * ta)


def test_contact_mode_matches_equality():
    """The injected condim-1 contacts (MuJoCo's solver) and the custom equality give the same
    normal forces on the same run to within 0.1 % of the static wheel load (issue 4): both
    enforce h1 = 0, the contact mode softly with solimp ≈ 1."""
    dt = 2e-4
    out = {}
    for mode in ("equality", "contact"):
        sim = Simulation(wheelset_vehicle(dt=dt), speed=20.0, dt=dt, normal=mode)
        sim.data.qpos[1] = 0.002
        sim.settle()
        out[mode] = sim.run(0.1, progress=False)
    static = MASS * G / 2
    diff = np.abs(out["equality"].normal_force - out["contact"].normal_force).max()
    assert diff < 1e-3 * static
    assert np.abs(out["contact"].gap[5:]).max() < 1e-6


def test_lift_event_stops_the_run_with_results():
    """A wheelset pulled up harder than its weight needs tension: λ < 0, a 'lift' event with
    time and wheel, the run ends (policy 'stop'), the results recorded so far are finite."""
    v = wheelset_vehicle(dt=1e-3)

    def pull(sim):
        if sim.data.time > 0.02:
            sim.data.xfrc_applied[v.carrier_ids[0], 2] = 2.0 * MASS * G

    sim = Simulation(v, speed=5.0, dt=1e-3, callbacks=[pull])
    r = sim.run(0.2, progress=False)
    assert sim.stopped is not None and "lift" in sim.stopped
    assert r.events and r.events[0]["kind"] == "lift"
    assert 0.02 <= r.events[0]["time"] <= 0.03
    assert np.isfinite(r.normal_force).all() and len(r.time) >= 20


def test_release_policy_lets_the_wheelset_fly_and_reengage():
    """Policy 'release': the constraint is dropped, the wheel leaves the rail (gap > 0) and
    re-engages when it comes back down; no NaN."""
    v = wheelset_vehicle(dt=1e-3)

    def kick(sim):
        # xfrc_applied persists in MuJoCo: set it on every step
        on = 0.02 < sim.data.time < 0.03
        sim.data.xfrc_applied[v.carrier_ids[0], 2] = 3.0 * MASS * G if on else 0.0

    sim = Simulation(v, speed=5.0, dt=1e-3, on_lift="release", callbacks=[kick])
    r = sim.run(0.3, progress=False)
    kinds = [e["kind"] for e in r.events]
    assert "lift" in kinds and "reengage" in kinds
    assert r.gap.max() > 1e-5
    assert np.isfinite(r.qpos).all()


def test_two_runs_identical(tmp_path):
    """Determinism: the same input gives bit-identical results."""
    res = []
    for k in range(2):
        sim = Simulation(wheelset_vehicle(dt=1e-3), speed=15.0, dt=1e-3)
        sim.data.qpos[1] = 0.001
        sim.settle()
        res.append(sim.run(0.2, progress=False, out=tmp_path / str(k)))
    for key in ("normal_force", "creep_force", "qpos", "gap"):
        assert np.array_equal(res[0].arrays[key], res[1].arrays[key])


def test_interrupted_run_leaves_readable_results(tmp_path):
    """Ctrl-C during a run (KeyboardInterrupt from a callback) leaves records.bin, records.json
    and summary.json with the rows so far."""
    from wheelrail_mj.results import Results

    def interrupt(sim):
        if sim.data.time > 0.05:
            raise KeyboardInterrupt

    sim = Simulation(wheelset_vehicle(dt=1e-3), speed=10.0, dt=1e-3, callbacks=[interrupt])
    with pytest.raises(KeyboardInterrupt):
        sim.run(1.0, progress=False, out=tmp_path)
    r = Results.load(tmp_path)
    assert 45 <= len(r.time) <= 55
    assert r.info["stopped"] == "interrupted"
    assert np.isfinite(r.normal_force).all()


def test_rk4_is_refused():
    v = wheelset_vehicle()
    v.model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    with pytest.raises(ValueError, match="RK4"):
        WheelRailSolver(v)


def test_radius_of_the_static_contact():
    """Sanity of the frame handling: at rest on a 1:40 cone, the contact is near the tape
    circle (rolling radius r0 within the 0.2 mm the contact point lies off it)."""
    sim = Simulation(wheelset_vehicle(), speed=0.0)
    sc = sim.step()
    assert np.abs(sc.rolling_radius - R0).max() < 2e-4
