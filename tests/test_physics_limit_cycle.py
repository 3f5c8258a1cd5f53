"""Limit cycle of the suspended S1002/UIC60 1:40 wheelset (§1.4.2, fig. 1.10) and the
independent 2-DOF reference (issue 4, "What it must show").

Theory (Samin & Fisette §1.4.2; Wickens ch. 2; True 1999): with real profiles the equivalent
conicity depends on the amplitude, so above a *nonlinear limit speed* a large enough
perturbation ends on a stable limit cycle (bounded, periodic) while the centred running is
still linearly stable: the limit speed lies below the linear critical speed (a subcritical
Hopf bifurcation). Longer versions: ``make studies`` (benchmarks/studies.py, bifurcation.png).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wheelrail_mj.analysis.limit_cycle import cycles
from wheelrail_mj.analysis.stability import critical_speed, growth_rate
from wheelrail_mj.simulation import Simulation

MODEL = Path(__file__).resolve().parents[1] / "models" / "wheelset" / "wheelset_suspended.xml"
Y0 = 0.006  # m, large initial offset: near flange contact (flangeway clearance ~7 mm)
DT = 1e-3
# Fractions of the linear critical speed v_c (computed below). The coarse study
# (benchmarks/studies.py, measured once: cycles at 48 m/s and above, decay at 40 m/s; v_c ≈ 109
# at 1 ms with the trapezoidal creep rows, 110.5 at 0.2 ms; backward Euler gave 104 / 109)
# puts the limit speed near 0.45 v_c; 0.6 v_c is well above it and well below v_c, 0.35 v_c
# well below it.
F_ABOVE, F_BELOW = 0.6, 0.35


def _make(V: float) -> Simulation:
    return Simulation(MODEL, speed=V, dt=DT)


@pytest.fixture(scope="module")
def v_crit() -> float:
    """Linear critical speed of the centred running, from MuJoCo's linearisation."""
    return critical_speed(_make, 60.0, 160.0, xtol=0.5)


def _run(V: float, duration: float, **kw):
    sim = Simulation(MODEL, speed=V, dt=DT, on_lift="stop", **kw)
    sim.data.qpos[3] = Y0  # wheelset_y
    sim.settle()
    r = sim.run(duration, progress=False)
    return sim, r


def test_limit_cycle_below_linear_critical_speed(v_crit):
    """At V = 0.6 v_c the linearisation is stable (Re s < 0: a small perturbation decays),
    yet the 6 mm perturbation ends on a bounded, periodic cycle: the last 5 cycles' amplitudes
    agree to 1 % (a linear mode with |Re s| ≥ 1/s would change e^{Re s T} ≈ 10 % per cycle of
    T ≈ 0.1 s), the amplitude is neither zero (> 0.1 mm, a decaying motion is 0 after 2 s at
    the measured decay rates) nor at the flange (< 5 mm), no wheel lifts or derails. So the
    nonlinear limit speed is below 0.6 v_c < v_c."""
    V = F_ABOVE * v_crit
    assert growth_rate(_make, V).real < 0.0
    sim, r = _run(V, 3.0)
    assert sim.stopped is None, sim.stopped
    assert np.isfinite(r.qpos).all()
    c = cycles(r.time, r.lateral_displacement.mean(axis=1))
    assert c.stationary(5, rtol=0.01), c.amplitude[-6:]
    amp, _ = c.last(5)
    assert 1e-4 < amp < 5e-3, amp


def test_large_perturbation_decays_below_limit_speed(v_crit):
    """At V = 0.35 v_c the same 6 mm perturbation dies out: over the last 0.5 s of 2 s the
    wheelset stays within 1 % of it (no cycle exists below the limit speed)."""
    sim, r = _run(F_BELOW * v_crit, 2.0)
    assert sim.stopped is None
    y = r.lateral_displacement.mean(axis=1)
    assert np.abs(y[r.time > 1.5]).max() < 0.01 * Y0


def test_two_dof_reference_matches_limit_cycle():
    """Independent reference: the 2-DOF wheelset (lateral, yaw; solve_ivp) with the same
    S1002/UIC60 geometry (Δr, γ, roll and height vs y from the kinematic analysis), the same
    Kalker coefficients (linear creep law, Hertz at each contact point) and spin creep gives
    the MuJoCo model's limit-cycle amplitude and frequency to 5 % (issue) at three speeds.
    Both with the linear creep law (the issue's 'linear creep'), MuJoCo at the production step
    of 1 ms (trapezoidal creep rows, contact jumps corrected to second order: 1 ms agrees with
    0.1 ms to 0.4 % here, test_physics_timestep.py). Speeds 55–65 m/s: above the 2-DOF's limit
    speed and below the speed where its cycle leaves the tread (at 70 m/s it grows past the
    8 mm table, the 2-DOF has no flange; MuJoCo stays at 1.46 mm). Measured: amplitude +1.8,
    +1.4, +1.0 %, frequency −0.7, −0.5, −0.3 % at 55, 60, 65 m/s; the difference is mainly the
    normal-load variation the 2-DOF leaves out (Hertz at the static load there, at λ in MuJoCo).
    """
    from wheelrail_mj.analysis.reference_2dof import Wheelset2Dof, wheelset_tables
    from wheelrail_mj.profiles import load_rail_profile, load_wheel_profile
    from wheelrail_mj.wheelset import wheelset_setup

    # models/wheelset/README.md: m, I, r0, e, ky, kψ; wheel load (123180 N + m g) / 2
    m, I_yaw, r0, e = 1022.0, 678.0, 0.425, 0.75
    Q = (123180.0 + m * 9.81) / 2
    setup = wheelset_setup(load_wheel_profile("S1002"), load_rail_profile("UIC60"), r0=r0)
    tab = wheelset_tables(setup, np.linspace(-0.008, 0.008, 1601), Q)
    ref = Wheelset2Dof(m=m, I=I_yaw, r0=r0, e=e, lam=0.0, f11=0.0, f22=0.0, ky=3.646e6,
                       kpsi=2.8028e6)
    # both settle on their cycles within 1 s from 6 mm (successive amplitudes then agree to
    # 0.1 %): 1.2 s leaves three settled cycles
    for V in (55.0, 60.0, 65.0):
        sol = ref.simulate(V, Y0, 1.2, tables=tab, roll_inertia=I_yaw, max_step=1e-3,
                           rtol=1e-7)
        a_ref, f_ref = cycles(sol.t, sol.y[0]).last(3)
        sim = Simulation(MODEL, speed=V, dt=DT, creep_law="linear")
        sim.data.qpos[3] = Y0
        sim.settle()
        r = sim.run(1.2, progress=False)
        assert sim.stopped is None, sim.stopped
        a_mj, f_mj = cycles(r.time, r.lateral_displacement.mean(axis=1)).last(3)
        assert abs(a_mj / a_ref - 1) < 0.05, (V, a_mj, a_ref)
        assert abs(f_mj / f_ref - 1) < 0.05, (V, f_mj, f_ref)
