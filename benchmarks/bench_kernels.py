"""numba kernels vs the numpy reference: contact geometry and mechanics of 12 wheels per step.

Side by side in one run, interleaved round by round (so a shared, noisy machine slows every
row alike): the bare ``mj_step`` of the 12-wheel vehicle of ``bench_geometry.py`` (six
free-jointed wheelsets, twelve wheel hinges, joint equalities; no collision geometry), and per
call on 12 wheels, both backends:

* the §1.2.1 contact search (``geometry.solve_contact``), cold and warm-started (previous step
  after a 10 µm lateral move of every wheelset), and the numba packed entry point
  (``solve_contact_packed``, no ContactPoint objects), S1002 on UIC60 1:40;
* the mechanics of the step: creepages, Hertz, creep forces per law, and the fused
  ``contact_mechanics`` (creepages + Hertz + Kalker + SHE law, what the solver needs per step)
  with its packed variant.

Printed: medians over rounds of the mean of a batch [µs], the ratio to the bare mj_step, and the
numpy/numba speed-up.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_geometry import vehicle_mjcf  # noqa: E402

from wheelrail_mj import geometry as geo  # noqa: E402
from wheelrail_mj.kernels.mechanics import (  # noqa: E402
    contact_mechanics,
    contact_mechanics_packed,
    mechanics_plan,
)
from wheelrail_mj.mechanics import LAWS, creep_forces, creepages, hertz_contact  # noqa: E402
from wheelrail_mj.profiles import s1002, uic60  # noqa: E402
from wheelrail_mj.wheelset import _replicate, solve_wheelset, wheelset_pose, wheelset_setup  # noqa: E402

ROUNDS = 15
BATCH = 100
N_WHEELSETS = 6
G, NU = 8.1e10, 0.3


def _poses(st, du: float):
    u2 = np.linspace(-0.006, 0.006, N_WHEELSETS) + du
    yaw = np.linspace(-0.005, 0.005, N_WHEELSETS)
    sol = solve_wheelset(st, u2, yaw)
    x, RG, _ = wheelset_pose(sol.u2, sol.z, sol.roll, sol.yaw, st.half_tape_distance)
    return np.ascontiguousarray(x.reshape(-1, 3)), np.ascontiguousarray(RG.reshape(-1, 3, 3))


def _interleaved(rows: dict) -> dict:
    for fn in rows.values():  # warm-up (and numba compilation / cache load)
        for _ in range(20):
            fn()
    samples: dict = {k: [] for k in rows}
    for _ in range(ROUNDS):
        for k, fn in rows.items():
            t0 = time.perf_counter()
            for _ in range(BATCH):
                fn()
            samples[k].append((time.perf_counter() - t0) / BATCH * 1e6)
    return {k: statistics.median(v) for k, v in samples.items()}


def main() -> None:
    model = mujoco.MjModel.from_xml_string(vehicle_mjcf())
    data = mujoco.MjData(model)

    st = wheelset_setup(s1002(), uic60(), inclination="1:40", gauge=1.435, flange_back=1.360,
                        r0=0.46)
    S = _replicate(st.surfaces, N_WHEELSETS)
    x0, RG0 = _poses(st, 0.0)
    x1, RG1 = _poses(st, 1e-5)
    prev = {b: geo.solve_contact(S, x0, RG0, backend=b) for b in ("numpy", "numba")}
    packed_prev = geo.solve_contact_packed(S, x0, RG0)
    bufs = geo.new_packed(S.n)
    cp = prev["numpy"]
    n = S.n
    # per-step mechanics inputs from the solved contacts (plausible kinematics at 20 m/s)
    rng = np.random.default_rng(0)
    vq = np.column_stack([20.0 * 1e-3 * rng.standard_normal(n), 20.0 * 1e-3 *
                          rng.standard_normal(n), np.zeros(n)])
    om = np.column_stack([np.zeros(n), np.full(n, 20.0 / 0.46), 0.1 * rng.standard_normal(n)])
    T = np.ascontiguousarray(cp.T)
    V = np.full(n, 20.0)
    N = 6e4 + 5e3 * rng.standard_normal(n)
    mu = np.full(n, 0.3)
    curv = (np.ascontiguousarray(cp.curvature_wheel_rolling),
            np.ascontiguousarray(cp.curvature_wheel_lateral),
            np.ascontiguousarray(cp.curvature_rail_lateral))
    cr = creepages(vq, om, T, V, backend="numpy")
    hz = hertz_contact(N, *curv, backend="numpy")
    mech_out = np.empty((n, 18))

    rows = {"bare mj_step": lambda: mujoco.mj_step(model, data)}
    for b in ("numpy", "numba"):
        rows[f"geometry cold [{b}]"] = lambda b=b: geo.solve_contact(S, x1, RG1, backend=b)
        rows[f"geometry warm [{b}]"] = lambda b=b: geo.solve_contact(S, x1, RG1, warm=prev[b],
                                                                    backend=b)
    rows["geometry warm, packed [numba]"] = lambda: geo.solve_contact_packed(
        S, x1, RG1, packed_prev[1], out=bufs)
    rows["geometry warm, packed, fine scan [numba]"] = lambda: geo.solve_contact_packed(
        S, x1, RG1, packed_prev[1], out=bufs, scan_stride=1)
    for b in ("numpy", "numba"):
        rows[f"creepages [{b}]"] = lambda b=b: creepages(vq, om, T, V, backend=b)
        rows[f"hertz_contact [{b}]"] = lambda b=b: hertz_contact(N, *curv, backend=b)
        for law in LAWS:
            rows[f"creep_forces {law} [{b}]"] = lambda b=b, law=law: creep_forces(
                cr.xi_x, cr.xi_y, cr.xi_sp, N, hz.a, hz.b, G=G, nu=NU, mu=mu, law=law,
                backend=b)
        rows[f"contact_mechanics SHE (fused) [{b}]"] = lambda b=b: contact_mechanics(
            vq, om, T, V, N, *curv, G=G, nu=NU, mu=mu, backend=b)
    rows["contact_mechanics SHE, packed [numba]"] = lambda: contact_mechanics_packed(
        vq, om, T, V, N, *curv, G=G, nu=NU, mu=mu, out=mech_out)
    plan = mechanics_plan(G=G, nu=NU)
    plan_fs = mechanics_plan(G=G, nu=NU, law="fastsim")
    rows["mechanics_plan SHE (per-step call) [numba]"] = lambda: plan(vq, om, T, V, N, *curv, mu,
                                                                      mech_out)
    rows["mechanics_plan FASTSIM (per-step call) [numba]"] = lambda: plan_fs(
        vq, om, T, V, N, *curv, mu, mech_out)
    rows["contact_mechanics FASTSIM, packed [numba]"] = lambda: contact_mechanics_packed(
        vq, om, T, V, N, *curv, G=G, nu=NU, mu=mu, law="fastsim", out=mech_out)

    t = _interleaved(rows)
    step = t["bare mj_step"]
    print(f"bare mj_step, 12-wheel model ({model.nbody - 1} bodies, nv = {model.nv}): "
          f"{step:.1f} µs (median of {ROUNDS} rounds x {BATCH} calls, interleaved)")
    print(f"{'call, 12 wheels':48s} {'µs':>8s} {'/ mj_step':>10s} {'numpy/numba':>12s}")
    for k, us in t.items():
        if k == "bare mj_step":
            continue
        speed = ""
        if k.endswith("[numba]"):
            ref = k.replace("[numba]", "[numpy]")
            if ref in t:
                speed = f"{t[ref] / us:11.1f}x"
        print(f"{k:48s} {us:8.1f} {us / step:10.2f} {speed:>12s}")
    print("targets: warm geometry ≤ 1 mj_step (issue 2); linear + saturation ≤ 0.2, "
          "FASTSIM ≤ 1 mj_step (issue 3)")


if __name__ == "__main__":
    main()
