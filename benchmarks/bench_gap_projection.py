"""What the end-of-step gap projection costs, and what sub-steps at a flange impact would cost.

Case (c) of docs/compare (bench_compare.py): the suspended S1002/UIC60 wheelset at 1.15 v_c
= 125.5 m/s, 0.5 mm lateral start, ``on_lift="release"``, dt = 1 ms, both normal modes, over
DURATION (the first flange impact at ~0.15 s, then one every ~37 ms).

1. Per step, in one run: the layer step (``Simulation.step``) and a bare ``mj_step`` of a copy
   of the same start state; the ratio's median over the steps, with the projection off
   (the plain step) and on, and the ratio's median over the steps the projection corrected.
   The gap: max |h1| of the carrying main contacts over the records (issue 12: ≤ 50 µm).
2. Sub-steps instead: the plain step's max carrying gap at dt / N (the whole run at the
   smaller step: the gap an impact leaves shrinks with the step), so N_50, the least N of
   SUBSTEPS with max gap ≤ 50 µm. Sub-stepping only the impact steps costs per step at least
   off (1 + f (N_50 − 1)) (f: the fraction of steps the projection corrected, those a
   sub-stepper must take in N_50 parts; an oracle that knows them beforehand: a real one also
   needs the end-of-step check, and redoes a step it finds bad); the ratio printed is that
   lower bound over the bare mj_step.
3. The Tramway 2000 curve entry (bench_accuracy's case, 6 s): the ratio's median with the
   projection off and on, over the straight (t < 4 s: one-point contact) and the transition
   (t ≥ 4 s: two-point contact, a lifted wheel), and the fraction of steps checked/corrected.

Usage: ``PYTHONPATH=. .venv/bin/python benchmarks/bench_gap_projection.py [--out FILE]``
(default: print only; ``--out benchmarks/gap_projection.md`` writes the table). ~2 min.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import _common
import mujoco
import numpy as np

from wheelrail_mj.simulation import Simulation

SCENE = _common.ROOT / "models" / "wheelset" / "scene_suspended.xml"
SPEED = 125.5  # [m/s] 1.15 v_c, v_c = 109.16 m/s (docs/compare/results.json)
LATERAL = 5e-4  # [m]
DT = 1e-3
DURATION = 0.6  # [s] about 12 flange impacts
SUBSTEPS = (1, 2, 4, 8, 16, 32)
GAP_LIMIT = 50e-6  # [m]
CHECK_NOTE = (
    'A checked step costs one contact search at the end-of-step positions (the '
    "Tramway's transition: the B4x4's flange-root contact, angle > 0.15 rad, keeps most"
    " of its steps at risk). Where nothing is corrected the next step's own search "
    'runs at the same positions and repeats it: handing the end-of-step search to the'
    " next step (the redesign's contact-search stage) would make the check free.")


def _sim(normal: str, projection: bool, dt: float = DT) -> Simulation:
    sim = Simulation(SCENE, speed=SPEED, dt=dt, normal=normal, on_lift="release",
                     gap_projection=projection)
    sim.data.qpos[3] = LATERAL
    sim.settle()
    return sim


def _max_gap(sim: Simulation) -> float:
    a = sim.results.arrays
    carrying = np.asarray(a["normal_force"]) > 0.0
    return float(np.max(np.where(carrying, np.abs(np.asarray(a["gap"])), 0.0)))


def timed_run(normal: str, projection: bool) -> dict:
    """Per-step layer/bare ratios over DURATION; which steps the projection corrected."""
    sim = _sim(normal, projection)
    m, d = sim.model, sim.data
    bare = mujoco.MjData(m)
    sim.run(0.0, progress=False)  # the recorder
    ratios, corrected = [], []
    n = int(round(DURATION / DT))
    for _ in range(n):
        mujoco.mj_copyData(bare, m, d)
        t0 = time.perf_counter()
        mujoco.mj_step(m, bare)
        t_bare = time.perf_counter() - t0
        p = sim.solver.gap_projector
        c0 = 0 if p is None else p.corrected_steps
        t0 = time.perf_counter()
        sim.step()
        t_layer = time.perf_counter() - t0
        p = sim.solver.gap_projector
        corrected.append(p is not None and p.corrected_steps > c0)
        ratios.append(t_layer / t_bare)
        if sim.stopped:
            break
    r = np.array(ratios)
    c = np.array(corrected)
    return {
        "ratio": statistics.median(r),
        "ratio_corrected": statistics.median(r[c]) if c.any() else float("nan"),
        "ratio_uncorrected": statistics.median(r[~c]),
        "fraction": float(c.mean()),
        "gap": _max_gap(sim),
        "stopped": sim.stopped,
    }


def tram_run(projection: bool) -> dict[str, dict]:
    """Tramway 2000 curve entry: per part, the median ratio and the checked/corrected
    fractions (checked: the step was at risk, the end-of-step search ran)."""
    sim = Simulation(_common.TRAM_SCENE, dt=DT, on_lift="release", gap_projection=projection)
    m, d = sim.model, sim.data
    bare = mujoco.MjData(m)
    rows: dict[str, list] = {"straight": [], "transition": []}
    for _ in range(6000):
        mujoco.mj_copyData(bare, m, d)
        t0 = time.perf_counter()
        mujoco.mj_step(m, bare)
        t_bare = time.perf_counter() - t0
        p = sim.solver.gap_projector
        c0 = 0 if p is None else p.corrected_steps
        t0 = time.perf_counter()
        sc = sim.step()
        t_layer = time.perf_counter() - t0
        if sc is None:
            break
        p = sim.solver.gap_projector
        risk = p is not None and p.at_risk(sc)
        part = "straight" if d.time < 4.0 else "transition"
        rows[part].append((t_layer / t_bare, risk, p is not None and p.corrected_steps > c0))
    out = {}
    for part, r in rows.items():
        a = np.array(r, dtype=float)
        out[part] = {"ratio": statistics.median(a[:, 0]), "checked": float(a[:, 1].mean()),
                     "corrected": float(a[:, 2].mean())}
    return out


def substep_gaps(normal: str) -> list[tuple[int, float]]:
    out = []
    for k in SUBSTEPS:
        sim = _sim(normal, False, DT / k)
        sim.run(DURATION, progress=False)
        out.append((k, _max_gap(sim)))
        print(f"  {normal} plain step at dt/{k}: max carrying gap {1e6 * out[-1][1]:.1f} µm",
              flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    _common.print_machine()
    lines = [
        "# Gap projection vs sub-steps at flange impacts (issue 12)",
        "",
        f"`benchmarks/bench_gap_projection.py`: suspended S1002 wheelset, {SPEED} m/s "
        f"(1.15 v_c), dt = {DT * 1e3:g} ms, {DURATION} s; ratios = layer step / bare `mj_step` "
        "of the same state, medians over the steps of one run.",
        "",
        "| mode | max gap off [µm] | max gap on [µm] | ratio off | ratio on | ratio on, "
        "corrected steps | corrected steps | N for ≤ 50 µm by sub-steps | ratio sub-steps "
        "(lower bound) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    notes = [""]
    for normal in ("equality", "contact"):
        off = timed_run(normal, False)
        on = timed_run(normal, True)
        subs = substep_gaps(normal)
        ok = [k for k, g in subs if g <= GAP_LIMIT]
        n50 = ok[0] if ok else None
        sub_ratio = (off["ratio"] * (1.0 + on["fraction"] * (n50 - 1))
                     if n50 else float("nan"))
        n50_txt = str(n50) if n50 else f"> {SUBSTEPS[-1]}"
        lines.append(
            f"| {normal} | {1e6 * off['gap']:.0f} | {1e6 * on['gap']:.1f} | {off['ratio']:.2f} | "
            f"{on['ratio']:.2f} | {on['ratio_corrected']:.2f} | {100 * on['fraction']:.1f} % | "
            f"{n50_txt} | {sub_ratio:.2f} |")
        print(lines[-1], flush=True)
        notes.append(f"{normal}: the plain step's max carrying gap at dt/N: " + ", ".join(
            f"N = {k}: {1e6 * g:.0f} µm" for k, g in subs) + ". The projection costs "
            f"{on['ratio'] / off['ratio']:.2f}× the plain step (median), "
            f"{on['ratio_corrected'] / off['ratio']:.1f}× on a corrected step; sub-steps "
            f"at least {sub_ratio / off['ratio']:.1f}×"
            + (": the projection is the cheaper." if sub_ratio > on["ratio"] else "."))
        notes.append("")
        for r in (off, on):
            if r["stopped"]:
                notes += [f"{normal}: stopped: {r['stopped']}", ""]
    lines += notes
    lines += ["Tramway 2000 curve entry (dt = 1 ms, 6 s), layer step / bare `mj_step`, medians:",
              "", "| part | ratio off | ratio on | checked steps | corrected steps |",
              "|---|---|---|---|---|"]
    tram = {on: tram_run(on) for on in (False, True)}
    for part in ("straight", "transition"):
        off_r, on_r = tram[False][part], tram[True][part]
        lines.append(f"| {part} | {off_r['ratio']:.2f} | {on_r['ratio']:.2f} | "
                     f"{100 * on_r['checked']:.1f} % | {100 * on_r['corrected']:.1f} % |")
        print(lines[-1], flush=True)
    lines += ["", CHECK_NOTE, ""]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
