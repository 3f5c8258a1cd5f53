"""One full step with the wheel/rail layer vs a bare mj_step of the same model (medians), and
the per-part cost of the Tramway 2000 step, fast path vs the straightforward (reference) path.

Models: the suspended S1002 wheelset (2 wheels), the BAS 2000 bogie (4) and the Tramway 2000
curve-entry scene (12 wheels), dt = 1 ms. ratio = layer step / bare mj_step (same model, same
run); RTF = real-time factor (simulated / wall time). The per-part table wraps each part of the
step with a timer (≈0.3 µs per wrapped call) on the same state, for both paths.
"""

from __future__ import annotations

import copy
import sys
import time
from collections import defaultdict

import _common
import mujoco

from wheelrail_mj import _solver_jit as solver_jit
from wheelrail_mj import solver as solver_mod
from wheelrail_mj import track as track_mod
from wheelrail_mj.layer import flange as flange_mod
from wheelrail_mj.layer import pairing as pairing_mod
from wheelrail_mj.layer import response as response_mod
from wheelrail_mj.layer import rows as rows_mod
from wheelrail_mj.simulation import Simulation

MODELS = ["models/wheelset/wheelset_suspended.xml", "models/bas2000/bas2000.xml",
          "models/tramway2000/scene.xml"]
STEPS, REPEATS = 200, 5
DT = 1e-3
PROFILE_STEPS = 300
WARM_STEPS = 200  # after t = 4.2 s, before the timed windows (breakdown)


def _bare(m: mujoco.MjModel, d0: mujoco.MjData) -> float:
    """Median bare mj_step on copies of the state d0 (a fresh copy per repeat)."""
    times = []
    for _ in range(REPEATS):
        d = copy.copy(d0)
        t = time.perf_counter()
        for _ in range(STEPS):
            mujoco.mj_step(m, d)
        times.append((time.perf_counter() - t) / STEPS)
    return sorted(times)[len(times) // 2]


def step_table() -> None:
    print(f"{'model':40s} {'wheels':>6s} {'layer [µs]':>11s} {'mj_step [µs]':>13s} "
          f"{'ratio':>7s} {'RTF':>6s}   (fast path; reference path)")
    for rel in MODELS:
        path = _common.ROOT / rel
        if not path.exists():
            continue
        try:
            sim = Simulation(path, dt=DT)
        except Exception as exc:  # a model another issue has not finished yet
            print(f"{rel:40s} skipped: {exc}")
            continue
        for _ in range(20):  # compile / warm caches
            sim.step()
        d0 = copy.copy(sim.data)
        bare = _bare(sim.model, d0)
        row = []
        for fast in (True, False):
            sim.solver.set_fast(fast)
            layer = _common.median_time(sim.step, STEPS, REPEATS)
            row.append(layer)
        sim.solver.set_fast(True)
        print(f"{rel:40s} {len(sim.vehicle.names):6d} {1e6 * row[0]:11.1f} {1e6 * bare:13.1f} "
              f"{row[0] / bare:7.1f} {DT / row[0]:6.2f}   "
              f"(ref {1e6 * row[1]:.0f} µs, ratio {row[1] / bare:.1f})")
        if sim.stopped:
            print(f"  note: the run stopped: {sim.stopped}")


class _Timers:
    """Wraps named callables with wall-clock accumulators."""

    def __init__(self) -> None:
        self.t = defaultdict(float)
        self.undo = []

    def wrap(self, owner, attr: str, key: str) -> None:
        fn = getattr(owner, attr)
        acc = self.t

        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                acc[key] += time.perf_counter() - t0

        setattr(owner, attr, timed)
        self.undo.append((owner, attr, fn))

    def restore(self) -> None:
        for owner, attr, fn in reversed(self.undo):
            setattr(owner, attr, fn)
        self.undo.clear()


PARTS = ["geometry (contact search)", "mechanics (creep, Hertz, flange)", "local track frames",
         "rows / Jacobians", "MuJoCo a0 (fwdActuation..Constraint) + M", "Hessian H (+ K^-1 M)",
         "solve (4n x 4n) [fast: sparse Woodbury]", "apply xfrc", "MuJoCo mj_step1",
         "MuJoCo mj_step2 [fast: mj_Euler]",
         "drive callback", "other (glue, record)"]


def breakdown() -> None:
    """Per-part cost of the Tramway 2000 curve-entry step, fast and reference paths, then the
    floor of the design (:func:`floor`) on the next steps."""
    # on_lift="release": the scene's rear_RR wheel lifts at t = 3.96 s (a physics finding of
    # the model, the same on both paths); the benchmark keeps running through the curve entry
    sim = Simulation(_common.TRAM_SCENE, dt=DT, on_lift="release")
    # to the curve entry: 20 m of straight at 5 m/s, then the transition
    n_to = int(round(4.2 / DT))
    for _ in range(n_to):
        sim.step()
    # warm-up into the two-point regime: its kernels' first calls load their compiled
    # specialisations from numba's cache (~5 ms each), which would land in the timed window
    for _ in range(WARM_STEPS):
        sim.step()
    s = sim.solver
    if sim.stopped:
        print(f"note: the run stopped: {sim.stopped}")
    print(f"\nPer-part cost of one Tramway 2000 step (µs, mean of {PROFILE_STEPS} steps from "
          f"t = {sim.data.time:.1f} s, s = {float(s.s_hint.mean()):.1f} m: the transition of "
          "the curve entry)")
    res = {}
    for fast in (True, False):
        s.set_fast(fast)
        T = _Timers()
        g = s.geometry
        s.geometry = _GeomProxy(g, T)
        for name in ("creepages", "hertz_contact", "creep_forces", "flange_force"):
            T.wrap(s.mechanics, name, "mechanics (creep, Hertz, flange)")
        T.wrap(track_mod.Alignment, "local_frame", "local track frames")
        T.wrap(track_mod.Alignment, "roll_at", "local track frames")
        # the fast path's entry points (packed geometry, compiled frames, fused mechanics and
        # flange kernel, the drive inside the step with its velocity-stage recomputation)
        T.wrap(track_mod.Alignment, "frames_into", "local track frames")
        T.wrap(track_mod.Alignment, "roll_into", "local track frames")
        T.wrap(pairing_mod, "contact_at_packed", "geometry (contact search)")
        if s._creep_model.plan is not None:
            T.wrap(s._creep_model, "plan", "mechanics (creep, Hertz, flange)")
        if s._creep_model.fused is not None:  # the creep terms as one call
            T.wrap(s._creep_model.fused, "creep_fused_kernel",
                   "mechanics (creep, Hertz, flange)")
        T.wrap(flange_mod, "flange_kernel", "mechanics (creep, Hertz, flange)")
        T.wrap(rows_mod, "point_rows_into", "rows / Jacobians")
        T.wrap(solver_jit, "prepare_rows_kernel", "rows / Jacobians")
        T.wrap(rows_mod, "body_jacobians", "rows / Jacobians")
        T.wrap(rows_mod, "point_rows", "rows / Jacobians")
        T.wrap(solver_mod, "point_rows", "rows / Jacobians")
        T.wrap(s, "_a0_and_maps", "MuJoCo a0 (fwdActuation..Constraint) + M")
        T.wrap(response_mod, "constrained_hessian", "Hessian H (+ K^-1 M)")
        T.wrap(response_mod, "velocity_map", "Hessian H (+ K^-1 M)")
        if hasattr(s, "_solve_model"):  # the solve's bound versions (layer/active_set.py)
            T.wrap(s._solve_model, "system", "solve (4n x 4n) [fast: sparse Woodbury]")
            if s._solve_model.common.__name__ == "solve_common_sparse":  # else via system
                T.wrap(s._solve_model, "common", "solve (4n x 4n) [fast: sparse Woodbury]")
        else:
            T.wrap(s, "_solve_system", "solve (4n x 4n) [fast: sparse Woodbury]")
            if hasattr(s, "_solve_common_fast"):  # the common step's one-call solve
                T.wrap(s, "_solve_common_fast", "solve (4n x 4n) [fast: sparse Woodbury]")
        T.wrap(s, "_apply", "apply xfrc")
        T.wrap(mujoco, "mj_step1", "MuJoCo mj_step1")
        T.wrap(mujoco, "mj_step2", "MuJoCo mj_step2 [fast: mj_Euler]")
        T.wrap(mujoco, "mj_Euler", "MuJoCo mj_step2 [fast: mj_Euler]")
        T.wrap(mujoco, "mj_mulM", "MuJoCo mj_step2 [fast: mj_Euler]")
        if sim.drive is not None:
            T.wrap(sim.drive, "before_step", "drive callback")
            T.wrap(sim.drive, "kick", "drive callback")
            for fn in ("mj_fwdVelocity", "mj_sensorVel", "mj_energyVel"):
                T.wrap(mujoco, fn, "drive callback")
        t0 = time.perf_counter()
        for _ in range(PROFILE_STEPS):
            sim.step()
        total = time.perf_counter() - t0
        T.restore()
        s.geometry = g
        t = dict(T.t)
        # the Hessian runs inside _a0_and_maps on the reference path
        t["MuJoCo a0 (fwdActuation..Constraint) + M"] = t.get(
            "MuJoCo a0 (fwdActuation..Constraint) + M", 0.0) - t.get("Hessian H (+ K^-1 M)", 0.0)
        t["other (glue, record)"] = total - sum(t.values())
        res[fast] = ({k: 1e6 * t.get(k, 0.0) / PROFILE_STEPS for k in PARTS},
                     1e6 * total / PROFILE_STEPS)
    s.set_fast(True)
    print(f"{'part':44s} {'fast':>8s} {'reference':>10s}")
    for k in PARTS:
        print(f"{k:44s} {res[True][0][k]:8.0f} {res[False][0][k]:10.0f}")
    print(f"{'total step':44s} {res[True][1]:8.0f} {res[False][1]:10.0f}")
    d0 = copy.copy(sim.data)
    bare = _bare(sim.model, d0)
    print(f"{'bare mj_step (same state)':44s} {1e6 * bare:8.0f}")
    print(f"target (2x bare): {2e6 * bare:.0f} µs; reached {res[True][1] / (1e6 * bare):.1f}x")
    floor(sim, bare)


# the MuJoCo calls of one step of the layer's loop (mj_step1; the drive's Jacobian, M solve and
# velocity stage; the a0 pass; the Euler shortcut's mj_fwdAcceleration, mj_mulM, mj_Euler; or
# mj_fwdConstraint / mj_step2 where the shortcut does not apply)
MUJOCO_CALLS = ("mj_step1", "mj_step2", "mj_fwdVelocity", "mj_sensorVel", "mj_energyVel",
                "mj_jacBody", "mj_solveM", "mj_fwdActuation", "mj_fwdAcceleration",
                "mj_fwdConstraint", "mj_mulM", "mj_Euler", "mj_fullM")


def _kernel_entry_points() -> list[tuple[object, str, str]]:
    """(module, name, group) of every compiled (numba) entry point the fast path calls."""
    from wheelrail_mj import _solver_sparse
    from wheelrail_mj.kernels import geometry_kernel, mechanics_kernel
    from wheelrail_mj.layer import (
        creep,
        creep_fused,
        events,
        flange,
        forces,
        pairing,
        records,
        rows,
        tread,
    )

    groups = [(geometry_kernel, "contact search (12 wheels, warm-started)"),
              (track_mod, "local track frames (solver, drive)"),
              (mechanics_kernel, "creep, Hertz (fused kernel)"),
              (creep_fused, "creep, Hertz (fused kernel)"),
              (creep, "rows, flange, forces, two-point, inputs"),
              (solver_jit, "rows, flange, forces, two-point, inputs"),
              (forces, "rows, flange, forces, two-point, inputs"),
              (events, "rows, flange, forces, two-point, inputs"),
              (flange, "rows, flange, forces, two-point, inputs"),
              (pairing, "rows, flange, forces, two-point, inputs"),
              (records, "rows, flange, forces, two-point, inputs"),
              (rows, "rows, flange, forces, two-point, inputs"),
              (tread, "rows, flange, forces, two-point, inputs"),
              (_solver_sparse, "sparse Woodbury solve (+ a0, H⁻¹ f)")]
    out = []
    for mod, group in groups:
        for name, obj in vars(mod).items():
            if hasattr(obj, "py_func") and hasattr(obj, "signatures"):  # a numba dispatcher
                out.append((mod, name, group))
    return out


def floor(sim: Simulation, bare: float) -> None:
    """The floor of this design: what a step costs with no Python between its parts, i.e. the
    sum of the MuJoCo calls the loop needs and of the compiled kernels' own time (each wrapped
    call includes its dispatch, ≈1–3 µs, which a fused call would still pay once). The rest of
    the step is Python glue."""
    T = _Timers()
    for name in MUJOCO_CALLS:
        T.wrap(mujoco, name, f"MuJoCo {name}")
    for mod, name, group in _kernel_entry_points():
        T.wrap(mod, name, group)
    t0 = time.perf_counter()
    for _ in range(PROFILE_STEPS):
        sim.step()
    total = time.perf_counter() - t0
    T.restore()
    us = {k: 1e6 * v / PROFILE_STEPS for k, v in T.t.items()}
    mj = sum(v for k, v in us.items() if k.startswith("MuJoCo"))
    kern = sum(v for k, v in us.items() if not k.startswith("MuJoCo"))
    step = 1e6 * total / PROFILE_STEPS
    print(f"\nFloor of the design (same state, {PROFILE_STEPS} steps, µs per step, each call "
          "timed with its dispatch):")
    for k in sorted(us, key=lambda k: -us[k]):
        print(f"  {k:44s} {us[k]:8.1f}")
    print(f"floor: MuJoCo calls {mj:.0f} + compiled kernels {kern:.0f} = {mj + kern:.0f} µs "
          f"({(mj + kern) / (1e6 * bare):.1f}x bare) vs target (2x bare) {2e6 * bare:.0f} µs; "
          f"step {step:.0f} µs: Python glue {step - mj - kern:.0f} µs")


class _GeomProxy:
    """The geometry module with its contact searches timed."""

    def __init__(self, g, timers: _Timers) -> None:
        self._g = g
        self._timers = timers

    def __getattr__(self, name):
        fn = getattr(self._g, name)
        if name not in ("solve_contact", "contact_at", "solve_contact_packed"):
            return fn
        acc = self._timers.t

        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                acc["geometry (contact search)"] += time.perf_counter() - t0

        return timed


def main() -> int:
    _common.print_machine()
    step_table()
    breakdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
