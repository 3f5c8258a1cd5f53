"""Accuracy is not traded: the Tramway 2000 curve-entry run against a stored trajectory.

The stored trajectory (``benchmarks/data/accuracy_1f0f79c.npz``, see benchmarks/data/README.md)
is the run of commit 1f0f79c, the commit before the layer redesign of issue 12: the attack angle
of every wheel at every step, t, the mean arc length s, and qpos at a few instants. The current
code runs the same case (``Simulation(TRAM_SCENE, dt=1e-3, on_lift="release")``, 6 s: 20 m of
straight at 5 m/s, then 10 m into the 15 m transition) and prints the largest difference.

Targets: the restructuring changes no trajectory, max |Δ attack angle| ≤ 1e-9 rad over the whole
run (issue 12) with the gap projection off (``gap_projection=False``, the behaviour of 1f0f79c);
with it on (``wheelrail_mj/gap_projection.py``) the difference it makes is printed separately.

Usage: ``python benchmarks/bench_accuracy.py`` (compare), ``--record`` (rewrite the stored file:
only at the commit it is named after), ``--paths`` (also the numpy reference path against the
compiled one, target ≤ 1e-6 rad until the first wheel event, issue 7).
"""

from __future__ import annotations

import argparse
import inspect
import sys
import time
from pathlib import Path

import _common
import numpy as np

from wheelrail_mj.simulation import Simulation

DURATION = 6.0  # [s] 20 m of straight at 5 m/s, then 10 m into the 15 m transition
DT = 1e-3
STORED = Path(__file__).resolve().parent / "data" / "accuracy_1f0f79c.npz"
QPOS_TIMES = (1.0, 3.0, 3.96, 5.0, 6.0)  # [s] instants whose qpos is stored (3.96: rear_RR lifts)
TARGET_STORED = 1e-9  # [rad] issue 12: the restructuring alone changes no trajectory
TARGET_PATHS = 1e-6  # [rad] issue 7: compiled vs numpy path, round-off carried by the dynamics


def _attack(sim: Simulation) -> np.ndarray:
    RG = sim.solver.last.RG_local
    return np.arctan2(RG[:, 0, 1], RG[:, 0, 0])


def _sim(**kw) -> Simulation:
    # on_lift="release": the scene's rear_RR wheel lifts at t = 3.96 s
    if "gap_projection" in kw and "gap_projection" not in inspect.signature(Simulation).parameters:
        raise SystemExit("this code has no gap_projection option")
    return Simulation(_common.TRAM_SCENE, dt=DT, on_lift="release", **kw)


def run(sim: Simulation) -> dict[str, np.ndarray]:
    """The curve entry, per step: time, mean s, attack angles; qpos at :data:`QPOS_TIMES`."""
    n = int(round(DURATION / DT))
    k_q = {int(round(t / DT)) - 1: t for t in QPOS_TIMES}
    t, s, att, qpos, t_q = [], [], [], [], []
    t0 = time.perf_counter()
    for k in range(n):
        sim.step()
        if sim.stopped:
            break
        t.append(sim.data.time)
        s.append(float(np.mean(sim.solver.s_hint)))
        att.append(_attack(sim))
        if k in k_q:
            qpos.append(np.array(sim.data.qpos))
            t_q.append(sim.data.time)
    return {"t": np.array(t), "s": np.array(s), "attack": np.array(att),
            "qpos": np.array(qpos), "t_qpos": np.array(t_q),
            "wall_per_step": np.array((time.perf_counter() - t0) / max(len(t), 1)),
            "stopped": np.array(sim.stopped or "")}


def compare(a: dict, ref: dict) -> dict[str, float]:
    """Largest differences of ``a`` from ``ref`` over the common records."""
    n = min(a["t"].size, ref["t"].size)
    nq = min(a["qpos"].shape[0], ref["qpos"].shape[0])
    return {
        "records": float(n),
        "time [s]": float(np.abs(a["t"][:n] - ref["t"][:n]).max()),
        "attack angle [rad]": float(np.abs(a["attack"][:n] - ref["attack"][:n]).max()),
        "s [m]": float(np.abs(a["s"][:n] - ref["s"][:n]).max()),
        "qpos at stored instants": float(np.abs(a["qpos"][:nq] - ref["qpos"][:nq]).max())
        if nq else float("nan"),
    }


def record() -> int:
    res = run(_sim())
    STORED.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(STORED, **res)
    print(f"wrote {STORED} ({STORED.stat().st_size / 1e3:.0f} kB): {res['t'].size} records, "
          f"{res['attack'].shape[1]} wheels, qpos at t = {res['t_qpos']}")
    return 0


def paths() -> bool:
    """Compiled vs numpy path side by side (issue 7); True when the target is met."""
    sims = [_sim(fast=f) for f in (True, False)]
    n = int(round(DURATION / DT))
    worst = 0.0
    worst_before = None
    for _ in range(n):
        for s in sims:
            s.step()
        if any(s.stopped for s in sims):
            break
        if worst_before is None and any(s.solver.events for s in sims):
            worst_before = worst
        worst = max(worst, float(np.abs(_attack(sims[0]) - _attack(sims[1])).max()))
    before = worst if worst_before is None else worst_before
    print(f"compiled vs numpy path: max |Δ attack angle| until the first wheel event "
          f"{before:.3e} rad, whole run {worst:.3e} rad (after a lift/release event the engaged "
          "sets may differ by round-off); target <= "
          f"{TARGET_PATHS:g} rad until the event: {'met' if before <= TARGET_PATHS else 'NOT met'}")
    return before <= TARGET_PATHS


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--record", action="store_true", help="rewrite the stored trajectory")
    ap.add_argument("--paths", action="store_true", help="also compiled vs numpy path")
    args = ap.parse_args(argv)
    _common.print_machine()
    if args.record:
        return record()
    if not STORED.is_file():
        print(f"{STORED} is missing: make it with --record at commit 1f0f79c")
        return 1
    ref = dict(np.load(STORED))
    off = run(_sim(gap_projection=False))
    d_off = compare(off, ref)
    peak = float(np.abs(ref["attack"]).max())
    print(f"Tramway 2000 curve entry, dt = {DT * 1e3:g} ms, {ref['t'][-1]:.2f} s simulated (to "
          f"s = {ref['s'][-1]:.1f} m), largest |attack angle| {peak:.2e} rad; stored: "
          f"{STORED.name}")
    print(f"gap projection off, against the stored run ({int(d_off['records'])} records of "
          f"{ref['t'].size}):")
    for k, v in d_off.items():
        if k != "records":
            print(f"  max |current - stored| {k:24s} {v:.3e}")
    ok = d_off["records"] == ref["t"].size and d_off["attack angle [rad]"] <= TARGET_STORED
    print(f"target attack angle difference <= {TARGET_STORED:g} rad over the whole run: "
          f"{'met' if ok else 'NOT met'}")
    on = run(_sim(gap_projection=True))
    d_on = compare(on, ref)
    print("gap projection on (its effect, not a target):")
    for k, v in d_on.items():
        if k != "records":
            print(f"  max |current - stored| {k:24s} {v:.3e}")
    # (the stored run's wall_per_step is that machine's, with the first run's compilation)
    print(f"wall per step: projection off {1e3 * float(off['wall_per_step']):.2f} ms, on "
          f"{1e3 * float(on['wall_per_step']):.2f} ms")
    for name, r in (("stored", ref), ("off", off), ("on", on)):
        if str(r["stopped"]):
            print(f"note: {name} run stopped: {r['stopped']}")
    if args.paths:
        ok = paths() and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
