"""Linear stability of a vehicle running with the wheel/rail layer: MuJoCo's finite-difference
linearisation of one full step (``mujoco.mjd_transitionFD``) and its eigenvalues.

The simulation's layer is attached (:func:`wheelrail_mj.plugin.attach`: MuJoCo's ``mj_step``
runs it in its control callback, after the velocity stage, exactly where ``Simulation.step``
runs it between ``mj_step1`` and ``mj_step2``) for the linearisation only; the callback is
process-global and restored when it ends, also on an exception. The previous step's normal
forces (the Hertz ellipse, §1.3.2) and the engaged set are frozen during the perturbations, so A
is the Jacobian of the step map at the current state, the drive included (as in
``Simulation.step``: the states it prescribes have z = 0; the hunting eigenvalue of the
suspended wheelset is that of the linearisation without the drive to 1e-9).

Discrete eigenvalues z of A map to continuous ones s = log(z) / dt; the *hunting* mode is the
oscillatory one (frequency in a band) of largest real part; the linear critical speed is where
its real part crosses zero.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import brentq

from wheelrail_mj.plugin import attach

FD_EPS = 1e-6  # perturbation of mjd_transitionFD (state units: m, rad, m/s)
HUNTING_BAND_HZ = (0.3, 30.0)  # lateral/yaw oscillation of a wheelset


@dataclass(frozen=True)
class Linearisation:
    """A (2nv+na, 2nv+na) discrete transition matrix and its continuous eigenvalues s [1/s]."""

    A: np.ndarray
    eigenvalues: np.ndarray
    dt: float


def linearise(sim, eps: float = FD_EPS) -> Linearisation:
    """Linearise one step of ``sim`` (a :class:`wheelrail_mj.simulation.Simulation`) at its
    current state. The state, the layer's events, last step and stop are unchanged on
    return."""
    m, d = sim.model, sim.data
    layer = sim.layer
    solver = layer.solver
    base = np.array(d.xfrc_applied)
    n_events = len(solver.events)
    nx = 2 * m.nv + m.na
    A = np.zeros((nx, nx))
    state = _get_state(m, d)
    kept = layer.stopped, layer.steps, layer.last, solver.last
    solver.frozen = True
    try:
        with attach(m, d, layer=layer):
            mujoco.mjd_transitionFD(m, d, eps, True, A, None, None, None)
    finally:
        solver.frozen = False
        del solver.events[n_events:]
        solver.stop_requested = False
        layer.stopped, layer.steps, layer.last, solver.last = kept
        _set_state(m, d, state)
        d.xfrc_applied[:] = base
    z = np.linalg.eigvals(A)
    # z = 0 for the states the drive prescribes (pivot, frame): s = -inf, no mode
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.log(z.astype(complex)) / m.opt.timestep
    return Linearisation(A, s, m.opt.timestep)


def _get_state(m, d) -> np.ndarray:
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    st = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, st, spec)
    return st


def _set_state(m, d, st) -> None:
    mujoco.mj_setState(m, d, st, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    mujoco.mj_forward(m, d)


def hunting_eigenvalue(s: np.ndarray, band_hz: tuple[float, float] = HUNTING_BAND_HZ) -> complex:
    """The eigenvalue with 2π f_lo < Im s < 2π f_hi of largest real part."""
    s = np.asarray(s)
    f = np.abs(s.imag) / (2 * np.pi)
    ok = np.isfinite(s) & (f > band_hz[0]) & (f < band_hz[1])
    if not ok.any():
        raise ValueError(f"no oscillatory eigenvalue between {band_hz[0]} and {band_hz[1]} Hz")
    cand = s[ok]
    return complex(cand[np.argmax(cand.real)])


def growth_rate(make_sim: Callable[[float], object], speed: float, settle_steps: int = 20
                ) -> complex:
    """Hunting eigenvalue of ``make_sim(speed)`` after ``settle_steps`` steps at that speed."""
    sim = make_sim(speed)
    for _ in range(settle_steps):
        sim.step()
    return hunting_eigenvalue(linearise(sim).eigenvalues)


def critical_speed(make_sim: Callable[[float], object], v_lo: float, v_hi: float,
                   *, xtol: float = 0.05) -> float:
    """Linear critical speed [m/s]: root of Re s_hunting(V) between v_lo (stable) and v_hi."""
    return float(brentq(lambda v: growth_rate(make_sim, v).real, v_lo, v_hi, xtol=xtol))
