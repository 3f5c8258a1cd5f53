"""Bit-identity check of a restructuring: the final state of a set of short runs, stored once at a
reference commit and compared after every move.

Runs (each in ``normal="equality"`` and ``normal="contact"``, ``fast=True`` and ``fast=False``):

* ``tram_straight``: the Tramway 2000 scene (curve entry), dt 1 ms, the first 0.5 s (one-point
  contact on the straight);
* ``tram_curve``: the same scene from a state saved at t = 4.2 s (the R = 30 m curve, flanges in
  two-point contact), 0.4 s;
* ``bas2000``: the BAS 2000 scene, 0.5 s;
* ``s1002_60``: the suspended S1002 wheelset at 60 m/s, 0.5 s.

Stored per run: final qpos, qvel, the last step's normal forces, the number of wheel events, and
a SHA-256 of their bytes.

    python benchmarks/capture_reference.py store  REF.npz   # at the reference commit
    python benchmarks/capture_reference.py check  REF.npz   # after a change: differences must be 0

``benchmarks/data/capture_1f0f79c.npz`` (with its ``.state.npz``) is the store made at commit
1f0f79c, the commit before the layer redesign of issue 12 (fast and numpy paths on the same
machine; a check on another machine or library build may differ by round-off).

The curve state (``REF.npz`` + ``.state.npz``) is made by the ``store`` call: the fast equality
run from t = 0 to 4.2 s; the restart puts qpos, qvel and time into a fresh ``Simulation`` (no
settling) and resets the layer and the drive, the same way at every commit.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from wheelrail_mj.simulation import Simulation  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TRAM = ROOT / "models" / "tramway2000" / "scene.xml"
BAS = ROOT / "models" / "bas2000" / "scene.xml"
S1002 = ROOT / "models" / "wheelset" / "scene_suspended.xml"
CURVE_T0 = 4.2  # [s] the tram's front bogie in the R = 30 m curve, flanges carrying
DT = 1e-3


def _make_state(path: Path) -> None:
    sim = Simulation(TRAM, dt=DT, on_lift="release")
    for _ in range(int(round(CURVE_T0 / DT))):
        sim.step()
        if sim.stopped:
            raise SystemExit(f"curve state: run stopped: {sim.stopped}")
    d = sim.data
    np.savez(path, qpos=d.qpos, qvel=d.qvel, time=d.time)


def _restart(sim: Simulation, state) -> None:
    d = sim.data
    d.qpos[:] = state["qpos"]
    d.qvel[:] = state["qvel"]
    d.time = float(state["time"])
    mujoco.mj_forward(sim.model, d)
    sim.solver.reset()
    if sim.drive is not None:
        sim.drive.reset()


def _run(case: str, normal: str, fast: bool, state) -> dict[str, np.ndarray]:
    if case == "tram_straight":
        sim, T = Simulation(TRAM, dt=DT, normal=normal, fast=fast, on_lift="release"), 0.5
    elif case == "tram_curve":
        sim = Simulation(TRAM, dt=DT, normal=normal, fast=fast, on_lift="release", settle=False)
        _restart(sim, state)
        T = 0.4
    elif case == "bas2000":
        sim, T = Simulation(BAS, dt=DT, normal=normal, fast=fast, on_lift="release"), 0.5
    elif case == "s1002_60":
        sim = Simulation(S1002, dt=DT, normal=normal, fast=fast, speed=60.0, on_lift="release")
        T = 0.5
    else:
        raise ValueError(case)
    sc = None
    two_point = 0
    for _ in range(int(round(T / DT))):
        sc = sim.step()
        if sim.stopped:
            break
        two_point += bool(np.any(sim.solver.second_prev > 0))
    out = {
        "qpos": np.array(sim.data.qpos),
        "qvel": np.array(sim.data.qvel),
        "normal_force": np.array(sc.normal_force if sc is not None else []),
        "events": np.array([len(sim.solver.events)]),
        "time": np.array([sim.data.time]),
    }
    h = hashlib.sha256()
    for v in out.values():
        h.update(np.ascontiguousarray(v).tobytes())
    out["hash"] = np.frombuffer(h.digest(), dtype=np.uint8)
    out["two_point_steps"] = np.array([two_point])
    return out


def _all(state) -> dict[str, np.ndarray]:
    res = {}
    for case in ("tram_straight", "tram_curve", "bas2000", "s1002_60"):
        for normal in ("equality", "contact"):
            for fast in (True, False):
                key = f"{case}/{normal}/{'fast' if fast else 'numpy'}"
                r = _run(case, normal, fast, state)
                for k, v in r.items():
                    res[f"{key}/{k}"] = v
                print(f"{key}: t = {r['time'][0]:.3f} s, events {r['events'][0]}, "
                      f"steps in two-point contact {r['two_point_steps'][0]}, "
                      f"hash {bytes(r['hash']).hex()[:16]}", flush=True)
    return res


def main(argv: list[str]) -> int:
    if len(argv) != 2 or argv[0] not in ("store", "check"):
        print(__doc__)
        return 2
    ref = Path(argv[1])
    state_path = ref.with_suffix(".state.npz")
    if argv[0] == "store":
        if not state_path.exists():
            _make_state(state_path)
        state = np.load(state_path)
        np.savez(ref, **_all(state))
        print(f"stored {ref}")
        return 0
    state = np.load(state_path)
    want = np.load(ref)
    got = _all(state)
    worst = 0.0
    bad = []
    for k, v in got.items():
        if k.endswith("/hash"):
            continue
        w = want[k]
        if w.shape != v.shape:
            bad.append(f"{k}: shape {v.shape} vs {w.shape}")
            continue
        diff = float(np.max(np.abs(v - w))) if v.size else 0.0
        worst = max(worst, diff)
        if diff != 0.0:
            bad.append(f"{k}: max |difference| {diff:.3e}")
    for line in bad:
        print("DIFF", line)
    print(f"largest difference {worst:.3e}: {'IDENTICAL' if not bad else 'DIFFERENT'}")
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
