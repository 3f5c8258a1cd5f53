"""The two normal-contact modes give the same normal forces on the same run (issue 4: "to
within 0.1 % of the static load"): the equality of the custom loop and the same contacts
injected as MuJoCo condim-1 contacts, on a hunting run and on a curve entry.

Both modes solve the same contact (h1 = 0, 1.4) with the same creep; they differ in how fast a
velocity error is removed: the equality closes it in one step (its rows ask J_n v⁺ = −g/h), the
injected contact with MuJoCo's critically damped impedance of time constant 2 h
(solver.CONTACT_SOLREF_STEPS). Where the velocity is continuous they agree; at a contact jump
of S1002/UIC60 (the contact point moves ~10 mm across the tread in one step, the constraint's
normal velocity jumps) the equality takes the impulse in one step and the contact mode over a
few: those few steps differ by up to a few % of the load while carrying the same impulse. So
the comparison is (a) the mean normal force of each wheel over the run, jumps included, and
(b) every step outside the jump windows, both to 0.1 % of the static wheel load.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wheelrail_mj.simulation import Simulation

SCENE = Path(__file__).resolve().parents[1] / "models" / "wheelset" / "scene_suspended.xml"
# models/wheelset/README.md: static axle load of the vehicle 123180 N plus the wheelset 1022 kg
N_STATIC = (123180.0 + 1022.0 * 9.81) / 2
TOL = 1e-3  # the 0.1 % of the static load
# Steps after an event (a contact jump, or a joint of the track layout where the cant rate or
# curvature changes abruptly: the rail's velocity under the wheel jumps) left out of the
# step-by-step comparison: the contact mode's impedance removes a velocity error with time
# constant τ = 2 h, critically damped, i.e. as e^(−t/τ)(1 + t/τ): 5e-4 of it after 20 steps
# (10 τ), so even the 20 % spike measured at the cant ramp's start is below 1e-4 then. One step
# before covers the step of the event. Slow passages through a jump chatter between the two
# minima; each step of the chatter is an event, so the window also covers those runs.
JUMP_BEFORE, JUMP_AFTER = 1, 20
JUMP_W = 2e-3  # [m] a contact-point move this large in one step is a jump (tread drift: µm)


def _pair(**kw):
    out = {}
    for mode in ("equality", "contact"):
        sim = Simulation(SCENE, dt=1e-3, normal=mode, on_lift="stop", **kw.get("sim", {}))
        if "y0" in kw:
            sim.data.qpos[3] = kw["y0"]  # wheelset_y
            sim.settle()
        r = sim.run(kw["duration"], progress=False)
        assert sim.stopped is None, (mode, sim.stopped)
        out[mode] = r.arrays
    return out["equality"], out["contact"]


def _check(a, b, joints=()):
    n = min(len(a["time"]), len(b["time"]))
    Na, Nb = a["normal_force"][:n], b["normal_force"][:n]
    # both modes see the same jumps (same motion); mask the windows of either
    jump = np.zeros(n, dtype=bool)
    x = a["distance"][:n]
    for s_j in joints:  # joints of the track layout [m]
        k = int(np.searchsorted(x, s_j))
        jump[max(0, k - JUMP_BEFORE): k + JUMP_AFTER] = True
    for arr in (a, b):
        w = arr["contact_position_wheel"][:n]
        for j in np.flatnonzero(np.any(np.abs(np.diff(w, axis=0)) > JUMP_W, axis=1)):
            jump[max(0, j + 1 - JUMP_BEFORE): j + 1 + JUMP_AFTER] = True
    mean_diff = np.abs(Nb.mean(axis=0) - Na.mean(axis=0)) / N_STATIC
    step_diff = np.abs(Nb[~jump] - Na[~jump]) / N_STATIC
    return mean_diff, step_diff.max(), int(jump.sum()), n


@pytest.fixture(scope="module")
def hunting():
    # 60 m/s: above the limit speed (test_physics_limit_cycle): a 2 mm start hunts on the tread
    # with four contact jumps per cycle
    return _pair(sim={"speed": 60.0}, y0=0.002, duration=1.0)


def test_contact_mode_normal_forces_hunting(hunting):
    a, b = hunting
    y = a["lateral_displacement"].mean(axis=1)
    assert np.abs(y[len(y) // 2:]).max() > 5e-4  # it does hunt (cycle ~0.9 mm)
    mean_diff, step_diff, masked, n = _check(a, b)
    # four jumps per 0.1 s cycle, 21 steps each: ~55 % of the steps are in a window
    assert masked < 0.7 * n
    assert (mean_diff < TOL).all(), mean_diff
    assert step_diff < TOL, step_diff


def test_contact_mode_normal_forces_curve():
    """Curve entry: 20 m/s into a 1000 m curve with 60 mm cant (balanced: V²/(R g) 1.5 m =
    61 mm) through a 20 m transition; the suspended wheelset runs out toward its flange root
    (the yaw spring resists the radial position, lateral creep pushes it out). The cant ramp
    turns the rail under the wheel: the contact mode needs the frame's rate in its reference
    acceleration (layer.contact_mode.frame_rate_aref) like the equality rows; without it the
    soft contact lagged ~0.1 mm into the rail. The run stops at 1 s (y ≈ 4.4 mm), before the
    wheelset reaches the flange-root jump (w −17.7 → −28.6 mm at y ≈ 5.0 mm), where its
    equilibrium sits on the jump itself and it chatters between the two minima differently in
    each mode."""
    a, b = _pair(sim={"speed": 20.0, "layout": "straight L=5; transition L=20 R=1000 "
                      "cant=0.06; curve L=200 R=1000 cant=0.06"}, duration=1.0)
    assert np.abs(a["lateral_displacement"]).max() > 4e-3  # well out toward the flange
    mean_diff, step_diff, masked, n = _check(a, b, joints=(5.0, 25.0))
    assert masked < 0.5 * n  # most steps are compared
    assert (mean_diff < TOL).all(), mean_diff
    assert step_diff < TOL, step_diff
