"""lateral_displacement on canted track: the centred wheelset reads 0, a displaced one its y."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from wr_models import E_HALF, R0, wheelset_vehicle

from wheelrail_mj.simulation import Simulation


@pytest.mark.parametrize("layout", ["curve L=2000 R=500 cant=0.1",
                                    "curve L=2000 R=-300 cant=0.15",
                                    "curve L=2000 R=100000 cant=0.1",  # a canted 'straight'
                                    "straight L=2000"])
@pytest.mark.parametrize("y0", [0.0, 0.003, -0.005])
def test_lateral_displacement_in_the_canted_frame(layout, y0):
    # Geometry (§1.2.2): on canted track {IC} is rolled by the cant about IC1. A wheelset
    # whose frame is {IC} itself, shifted by y0 along IC2 (wheel centres at y0 ± e, height r0
    # along IC3), has lateral displacement y0 at both wheels. Before the fix the upright design
    # pose was read in the canted frame: an offset of about r0 sin φ (30 mm at cant 0.1 m).
    v = wheelset_vehicle(layout=layout)
    fr = v.track.frame_at(np.array([0.0]))
    R = fr.R[0]
    sim = Simulation(v, speed=0.0, dt=1e-3, settle=False, on_lift="release")
    d = sim.data
    d.qpos[:3] = fr.origin[0] + y0 * R[1] + R0 * R[2]
    mujoco.mju_mat2Quat(d.qpos[3:7], R.T.copy().ravel())
    mujoco.mj_forward(sim.model, d)
    sim.solver.reset()
    # the wheel centres sit where the pose puts them: ± e along IC2 about the shifted centre
    x = d.site_xpos[v.site_ids]
    np.testing.assert_allclose((x - fr.origin[0]) @ R[1], [y0 + E_HALF, y0 - E_HALF], atol=1e-12)
    res = sim.run(0.002, progress=False)
    # the first row is the posed start state: exact to rounding (1e-12 m)
    np.testing.assert_allclose(np.asarray(res.lateral_displacement)[0], [y0, y0], atol=1e-12)
