"""Memory does not grow with the run length, and the streamed record format against the others.

Part 1, the run: the suspended wheelset recorded at every step (1 kHz, the densest recording)
into an output folder; RSS against simulated time and the peak. The records stream to
``records.bin`` through a buffer of ``CHUNK_ROWS`` rows (wheelrail_mj/results.py), so RSS stays
flat; the whole-run preallocation of earlier versions needed rows × row size at the start
(printed for this model and the Tramway 2000: 480 MB for its 120 s at 1 kHz).

Part 2, the formats, on synthetic rows of the Tramway 2000's width, a 120 s run at 1 kHz with a
flush every 10 s of records (what FLUSH_SECONDS does at a real-time factor of 1):

* ``npz rewrite``: the earlier form, every flush rewrites the whole run to ``results.npz``
  (a temporary file, then ``os.replace``), all rows kept in memory;
* ``raw append``: the form used, each flush appends the new rows to ``records.bin``, fsyncs and
  replaces the small ``summary.json``;
* ``hdf5``: a chunked, resizable h5py dataset extended and flushed at each flush (only if h5py
  is importable: it is not a dependency; ``PYTHONPATH=/path/to/h5py`` to include it).

For each: the mean and the last flush's wall time, peak RSS (VmHWM) of a writer process, and crash
consistency: a writer flushing continuously is SIGKILLed at random instants ``KILLS`` times and
the file read back (readable rows, or the error).

``--full``: part 1 runs 120 s (default 30 s).
"""

from __future__ import annotations

import json
import os
import random
import resource
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import _common

MODEL = _common.ROOT / "models" / "wheelset" / "scene_suspended.xml"
DT = 1e-3
CHUNK_S = 5.0  # [s] simulated per report line
RATE = 1000  # [rows/s] recording at every 1 ms step
RUN_S = 120.0  # [s] part 2's run length
FLUSH_ROWS = 10_000  # rows between flushes in part 2 (10 s of records)
KILLS = 6  # random SIGKILLs per format


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return float(line.split()[1]) / 1024.0
    return float("nan")


def part_run(total: float) -> None:
    from wheelrail_mj.results import CHUNK_ROWS, layout
    from wheelrail_mj.simulation import Simulation

    sim = Simulation(MODEL, speed=20.0, dt=DT)
    _, width = layout(sim.solver.n, sim.model.nq, sim.model.nv)
    print(f"{MODEL.name}, dt {DT * 1e3:g} ms, every step recorded; row {width * 8} B, buffer "
          f"{CHUNK_ROWS} rows ({CHUNK_ROWS * width * 8 / 2**20:.2f} MB)")
    print(f"{'simulated [s]':>14s} {'RSS [MB]':>9s}")
    with tempfile.TemporaryDirectory() as tmp:
        sim.run(0.01, progress=False, out=tmp)
        print(f"{sim.data.time:14.1f} {_rss_mb():9.1f}")
        while sim.data.time < total - 1e-9 and not sim.stopped:
            sim.run(CHUNK_S, progress=False, out=tmp)
            print(f"{sim.data.time:14.1f} {_rss_mb():9.1f}")
        size = (Path(tmp) / "records.bin").stat().st_size
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"records.bin {size / 2**20:.1f} MB on disk; peak RSS {peak:.1f} MB over "
          f"{sim.data.time:.0f} s simulated" + (f" (stopped: {sim.stopped})" if sim.stopped
                                                 else ""))
    tram = _tram_width()
    print(f"the whole-run preallocation of earlier versions needed "
          f"{total * RATE * width * 8 / 2**20:.0f} MB for this run and "
          f"{RUN_S * RATE * tram * 8 / 2**20:.0f} MB for the Tramway 2000's {RUN_S:g} s (row "
          f"{tram * 8} B); the buffer now: {CHUNK_ROWS * tram * 8 / 2**20:.1f} MB for any length")


def _tram_width() -> int:
    import mujoco

    from wheelrail_mj.mjcf import load_vehicle
    from wheelrail_mj.results import layout

    v = load_vehicle(_common.TRAM_SCENE)
    m: mujoco.MjModel = v.model
    return layout(len(v.names), m.nq, m.nv)[1]


WRITER = """
import json, os, sys, time
import numpy as np
fmt, folder, width, rows, flush_rows, loop = (sys.argv[1], sys.argv[2], int(sys.argv[3]),
                                             int(sys.argv[4]), int(sys.argv[5]), sys.argv[6])
rng = np.random.default_rng(0)
block = rng.normal(size=(flush_rows, width))
times = []
def summary(k):
    tmp = os.path.join(folder, "summary.json.tmp")
    with open(tmp, "w") as f:
        f.write(json.dumps({"records": k})); f.flush(); os.fsync(f.fileno())
    os.replace(tmp, os.path.join(folder, "summary.json"))
k = 0
if fmt == "npz rewrite":
    allrows = np.full((rows, width), np.nan)
    def flush():
        tmp = os.path.join(folder, "results.npz.tmp.npz")
        np.savez(tmp, records=allrows[:k]); os.replace(tmp, os.path.join(folder, "results.npz"))
        summary(k)
elif fmt == "raw append":
    f = open(os.path.join(folder, "records.bin"), "wb", buffering=0)
    pending = []
    def flush():
        f.write(np.concatenate(pending).tobytes()); pending.clear(); os.fsync(f.fileno())
        summary(k)
else:
    import h5py
    h = h5py.File(os.path.join(folder, "records.h5"), "w")
    ds = h.create_dataset("records", shape=(0, width), maxshape=(None, width),
                          chunks=(1024, width), dtype="f8")
    pending = []
    def flush():
        blk = np.concatenate(pending); pending.clear()
        ds.resize(k, axis=0); ds[k - len(blk):k] = blk; h.flush()
        os.fsync(h.id.get_vfd_handle())  # as raw append: durable, not only flushed
        summary(k)
while True:
    while k < rows:
        if fmt == "npz rewrite":
            allrows[k:k + flush_rows] = block
        else:
            pending.append(block.copy())
        k += flush_rows
        t = time.perf_counter(); flush(); times.append(time.perf_counter() - t)
    if loop == "once":
        break
    k = 0
    if fmt == "npz rewrite":
        allrows[:] = np.nan
hwm = [ln for ln in open("/proc/self/status") if ln.startswith("VmHWM:")][0]
print(json.dumps({"times": times, "peak_mb": float(hwm.split()[1]) / 1024}))
"""


def _read_back(fmt: str, folder: Path, width: int) -> str:
    import numpy as np

    try:
        if fmt == "npz rewrite":
            with np.load(folder / "results.npz") as z:
                return f"{z['records'].shape[0]} rows"
        if fmt == "raw append":
            return f"{(folder / 'records.bin').stat().st_size // (8 * width)} rows"
        import h5py

        with h5py.File(folder / "records.h5", "r") as h:
            return f"{h['records'].shape[0]} rows"
    except FileNotFoundError:
        return "no file yet"
    except Exception as exc:  # what a reader meets after the kill is the measurement
        return f"UNREADABLE ({type(exc).__name__})"


def part_formats(width: int) -> None:
    rows = int(RUN_S * RATE)
    try:
        import h5py  # noqa: F401

        formats = ["npz rewrite", "raw append", "hdf5"]
    except ImportError:
        formats = ["npz rewrite", "raw append"]
        print("(h5py not importable: hdf5 not measured)")
    print(f"\nformats: {rows} rows of {width * 8} B ({rows * width * 8 / 2**20:.0f} MB), a flush "
          f"every {FLUSH_ROWS} rows, {KILLS} random SIGKILLs each")
    print(f"{'format':>12s} {'mean flush [ms]':>16s} {'last flush [ms]':>16s} "
          f"{'peak RSS [MB]':>14s}  after SIGKILL")
    env = dict(os.environ)
    for fmt in formats:
        with tempfile.TemporaryDirectory() as tmp:
            p = subprocess.run([sys.executable, "-c", textwrap.dedent(WRITER), fmt, tmp,
                                str(width), str(rows), str(FLUSH_ROWS), "once"],
                               capture_output=True, text=True, env=env, check=True)
            r = json.loads(p.stdout.strip().splitlines()[-1])
        reads = []
        rng = random.Random(13)
        for _ in range(KILLS):
            with tempfile.TemporaryDirectory() as tmp:
                w = subprocess.Popen([sys.executable, "-c", textwrap.dedent(WRITER), fmt, tmp,
                                      str(width), str(rows), str(FLUSH_ROWS), "loop"], env=env)
                time.sleep(1.0 + rng.uniform(0.0, 3.0))
                w.send_signal(signal.SIGKILL)
                w.wait()
                reads.append(_read_back(fmt, Path(tmp), width))
        t = r["times"]
        bad = sum("UNREADABLE" in x for x in reads)
        print(f"{fmt:>12s} {1e3 * sum(t) / len(t):16.1f} {1e3 * t[-1]:16.1f} "
              f"{r['peak_mb']:14.1f}  {KILLS - bad}/{KILLS} readable ({', '.join(reads)})")


def main() -> int:
    _common.print_machine()
    part_run(RUN_S if "--full" in sys.argv else 30.0)
    part_formats(_tram_width())
    return 0


if __name__ == "__main__":
    sys.exit(main())
