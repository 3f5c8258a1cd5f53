"""Two-point contact (wheelrail_mj/second_contact.py): tread and flange of one wheel on the
rail at the same time, each held by its own unilateral normal row.

A rigid wheelset with cylindrical treads and the S1002 flange (profile ``cylinder``, no fixed
flange point) at rest under its weight W and a lateral push P at the axle, creep off
(frictionless statics, as in test_physics_flange.py) and a lateral damper to reach rest. The
flanging wheel touches the rail on its tread and on its flange flank: three contacts hold the
wheelset's vertical, lateral and roll freedoms, and Newton's statics of the three frictionless
forces λ_k n_k at Q_k (lateral force, vertical force, roll moment about the centre of mass)
determine the three λ_k uniquely. A single contact per wheel cannot satisfy them (its two
forces would have to meet the roll moment too). Tolerances: the run ends at rest (|qvel| <
1e-6 asserted, the damper's last c·v is in the balance): statics to 1e-6 W; the equality
rows' gaps under the issue's 5 µm at 1 ms; the injected-contact mode (MuJoCo's soft contact,
solimp 0.9999: a 1e-4 relative regularisation) gives the same forces to 1e-3 of W.
"""

from __future__ import annotations

import numpy as np
import pytest
from wr_models import MASS, wheelset_vehicle

from wheelrail_mj.simulation import Simulation

G = 9.81
W = MASS * G
P = 3000.0  # [N] to −y (right): 0.3 W, inside the flange's Nadal limit
C_DAMP = 2e4  # [N s/m] (test_physics_flange.py)


def _push(normal: str, two_point: bool = True):
    v = wheelset_vehicle(profile="cylinder", dt=1e-3)
    axle = v.body_ids[0]

    def load(sim):
        d = sim.data
        d.xfrc_applied[axle, 1] = -P
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[1] = -C_DAMP * d.qvel[1]

    sim = Simulation(v, speed=0.0, dt=1e-3, on_lift="release", callbacks=[load],
                     normal=normal)
    sim.solver.options.creep = False
    sim.solver.options.two_point = two_point
    r = sim.run(2.5, progress=False)
    return sim, r, axle


@pytest.fixture(scope="module")
def equality_run():
    return _push("equality")


def test_tread_and_flange_both_carry_and_statics_hold(equality_run):
    sim, r, axle = equality_run
    assert sim.stopped is None, sim.stopped
    assert np.abs(sim.data.qvel).max() < 1e-6  # at rest
    sc = sim.solver.last
    # the flanging (right) wheel: tread and flange both loaded; the left wheel: tread only
    assert sc.normal_force[1] > 0.05 * W and sc.flange_normal_force[1] > 0.05 * W
    assert sc.flange_normal_force[0] == 0.0
    # flange contact angle: the S1002 flank, well above the tread's (~0 on a cylinder)
    n2 = sc.flange_force[1] / np.linalg.norm(sc.flange_force[1])
    assert np.degrees(np.arccos(abs(n2[2]))) > 50.0
    # Newton: the forces on the wheelset balance weight, push and damper
    f = sc.normal_force[:, None] * sc.normal + sc.flange_force
    damper = C_DAMP * sim.data.qvel[1]
    np.testing.assert_allclose(f[:, 1].sum(), P + damper, rtol=1e-6)
    np.testing.assert_allclose(f[:, 2].sum(), W, rtol=1e-6)
    # the statics of the three frictionless contacts, solved here: [F_y; F_z; M_x] = loads
    c = sim.data.xipos[axle]
    pts = np.stack([sc.Q[0], sc.Q[1], sim.solver.second_point[1]])
    nrm = np.stack([sc.normal[0], sc.normal[1], n2])
    A = np.stack([nrm[:, 1], nrm[:, 2],
                  (pts[:, 1] - c[1]) * nrm[:, 2] - (pts[:, 2] - c[2]) * nrm[:, 1]])
    lam = np.linalg.solve(A, np.array([P + damper, W, 0.0]))
    got = np.array([sc.normal_force[0], sc.normal_force[1], sc.flange_normal_force[1]])
    np.testing.assert_allclose(got, lam, atol=1e-6 * W)
    assert np.abs(r.gap[-1]).max() < 5e-6


def test_one_point_per_wheel_cannot_hold_it():
    """With the second rows off, the same push does not come to rest on two contacts: the
    flanging wheel's one contact flips between tread and flange (the failure this module
    exists for), or the run ends without statics."""
    sim, r, _ = _push("equality", two_point=False)
    w = r.arrays["contact_position_wheel"][:, 1]
    flips = int((np.abs(np.diff(w[len(w) // 2:])) > 0.01).sum())
    at_rest = sim.stopped is None and np.abs(sim.data.qvel).max() < 1e-6
    assert flips > 0 or not at_rest


def test_contact_mode_gives_the_same_forces(equality_run):
    sim_e, _, _ = equality_run
    sim_c, _, _ = _push("contact")
    assert sim_c.stopped is None, sim_c.stopped
    a, b = sim_e.solver.last, sim_c.solver.last
    np.testing.assert_allclose(b.normal_force, a.normal_force, atol=1e-3 * W)
    np.testing.assert_allclose(b.flange_normal_force, a.flange_normal_force, atol=1e-3 * W)


def test_solve_paths_agree_with_a_second_row():
    """The three solve paths (numpy reference, compiled dense, sparse Woodbury) with a second
    row in the system: the same λ, λ₂ after 300 steps of the push (round-off amplified by the
    conditioning of H, 1e-9 relative as in test_perf_paths.py)."""
    out = {}
    for name, fast, sparse in (("ref", False, False), ("dense", True, False),
                               ("sparse", True, True)):
        v = wheelset_vehicle(profile="cylinder", dt=1e-3)
        axle = v.body_ids[0]

        def load(sim, axle=axle):
            d = sim.data
            d.xfrc_applied[axle, 1] = -P
            d.qfrc_applied[:] = 0.0
            d.qfrc_applied[1] = -C_DAMP * d.qvel[1]

        sim = Simulation(v, speed=0.0, dt=1e-3, on_lift="release", callbacks=[load])
        sim.solver.options.creep = False
        sim.solver.set_fast(fast)
        if fast:
            sim.solver.sparse_solve = sparse
        sim.run(0.3, progress=False)
        sc = sim.solver.last
        assert sc.flange_normal_force[1] > 0.05 * W  # the second row carries
        out[name] = np.concatenate([sc.normal_force, sc.flange_normal_force])
    for name in ("dense", "sparse"):
        np.testing.assert_allclose(out[name], out["ref"], rtol=1e-9, atol=1e-9 * W)
