"""Linear stability of the suspended coned wheelset (issue 4): critical speed from the
eigenvalues of MuJoCo's linearisation (mjd_transitionFD of the full step with the wheel/rail
layer) against the classical results, and time simulation below/above it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wheelrail_mj.analysis.reference_2dof import Wheelset2Dof
from wheelrail_mj.analysis.stability import critical_speed
from wheelrail_mj.simulation import Simulation

MODEL = Path(__file__).resolve().parents[1] / "models" / "wheelset" / "wheelset_suspended_cone.xml"
# models/wheelset/README.md (DTU Cooperrider wheelset and primary suspension)
M, I_YAW, R0, E_HALF, LAM = 1022.0, 678.0, 0.425, 0.75, 0.025
KY, KPSI = 3.646e6, 2.8028e6


def _make(dt):
    def make(V):
        return Simulation(MODEL, speed=V, dt=dt, creep_law="linear")
    return make


def test_linear_critical_speed_matches_wickens():
    """Reference 1: Wickens' large-creep limit V² = (r0 e/λ)(kψ + e² ky)/(I + m e²) = 222.2 m/s
    (tests/reference/README.md). Reference 2: the eigenvalues of the classical 2-DOF linear
    wheelset with this model's own finite Kalker f11, f22 (k11, k22 at the static load):
    233.7 m/s. Both to 3 % (issue): 228.5 m/s at dt = 0.1 ms (+2.8 %, −2.2 %); at 1 ms 228.3 m/s
    (with the β = 1/4 normal rows; with β = 1 it was 223.5, the Euler step's numerical damping).
    The MuJoCo model also has spin creep, gravitational stiffness and the roll/vertical
    coupling that the 2-DOF model lacks."""
    make = _make(1e-4)
    sim = make(50.0)
    sim.step()
    k11, k22 = sim.solver.last.kalker[0, :2]
    ref = Wheelset2Dof(m=M, I=I_YAW, r0=R0, e=E_HALF, lam=LAM, f11=k11, f22=k22, ky=KY,
                       kpsi=KPSI)
    v_large = ref.large_creep_critical_speed()
    v_finite = ref.critical_speed(50.0, 500.0)
    assert abs(v_large - 222.25) < 0.1  # the closed form itself
    vc = critical_speed(make, 150.0, 300.0, xtol=0.1)
    assert abs(vc / v_large - 1) < 0.03, (vc, v_large)
    assert abs(vc / v_finite - 1) < 0.03, (vc, v_finite)


def test_time_simulation_decays_below_grows_above():
    """At 190 and 257 m/s (0.83 and 1.13 times the 1 ms linear critical speed, 228.3 m/s), a
    1 mm lateral offset decays, resp. grows, over 1 s (the thresholds 0.5 and 1.2 of the first
    quarter's amplitude leave margin for the start-up transient)."""
    amps = {}
    for f in (0.85, 1.15):
        sim = Simulation(MODEL, speed=f * 223.5, dt=1e-3, creep_law="linear")
        sim.data.qpos[3] = 0.001  # wheelset_y
        sim.settle()
        r = sim.run(1.0, progress=False)
        assert sim.stopped is None
        y = r.lateral_displacement.mean(axis=1)
        n = len(y)
        amps[f] = (np.abs(y[: n // 4]).max(), np.abs(y[-n // 4:]).max())
    assert amps[0.85][1] < 0.5 * amps[0.85][0]
    assert amps[1.15][1] > 1.2 * amps[1.15][0]
