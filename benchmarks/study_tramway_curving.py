"""Seed §1.4.4, fig. 1.17–1.18: attack angles of the Tramway 2000 wheels in a curve entry.

The Tramway 2000 (models/tramway2000/scene.xml: 20 m straight, 15 m clothoid, R = 30 m curve, at
5 m/s) runs through the curve entry; the attack angle (fig. 1.16) of each of its 12 wheels is
recorded against distance. Writes under ``--out`` (default renders/tramway_curving):
``attack_angles.png`` (fig. 1.18 analogue: BAS 2000 wheels against B4x4 wheels),
``attack_angles.csv`` (peak and steady |attack angle| per bogie and the B4x4 / BAS 2000 ratios),
``records.bin`` + ``records.json`` / ``summary.json`` of the run, and prints the table.

    .venv/bin/python benchmarks/study_tramway_curving.py [--radius 30] [--speed 5] [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wheelrail_mj.analysis.experiments import curve_entry

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radius", type=float, default=30.0, help="curve radius [m]")
    ap.add_argument("--speed", type=float, default=5.0, help="[m/s]")
    ap.add_argument("--curve-length", type=float, default=60.0, help="[m]")
    ap.add_argument("--out", default="renders/tramway_curving")
    a = ap.parse_args()
    out = Path(a.out)
    layout = (f"straight L=20; transition L=15 R={a.radius:g}; "
              f"curve L={a.curve_length:g} R={a.radius:g}")
    r = curve_entry(layout=layout, speed=a.speed, out=out)
    fig, ax = plt.subplots(figsize=(10, 5))
    styles = {"front BAS 2000": "-", "rear BAS 2000": ":", "B4x4": "--"}
    for k, name in enumerate(r.wheel_names):
        ax.plot(r.wheel_distance[:, k], 1e3 * r.attack[:, k], styles[r.bogie[k]],
                label=f"{name} ({r.bogie[k]})")
    ax.axvline(20.0, color="k", lw=0.5)
    ax.axvline(35.0, color="k", lw=0.5)
    ax.set_xlabel("distance of the wheel along the track [m]")
    ax.set_ylabel("attack angle [mrad]")
    ax.set_title(f"Tramway 2000 curve entry, R = {a.radius:g} m, {a.speed:g} m/s "
                 "(cf. seed fig. 1.18)")
    ax.legend(fontsize="x-small", ncol=3)
    fig.tight_layout()
    fig.savefig(out / "attack_angles.png", dpi=110)
    plt.close(fig)
    t = r.table
    bas_peak = max(t["front BAS 2000"]["peak_rad"], t["rear BAS 2000"]["peak_rad"])
    bas_steady = max(t["front BAS 2000"]["steady_rad"], t["rear BAS 2000"]["steady_rad"])
    with open(out / "attack_angles.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["bogie", "peak_mrad", "steady_mrad"])
        for b, v in t.items():
            w.writerow([b, f"{1e3 * v['peak_rad']:.3f}", f"{1e3 * v['steady_rad']:.3f}"])
        w.writerow(["ratio B4x4 / BAS 2000", f"{t['B4x4']['peak_rad'] / bas_peak:.2f}",
                    f"{t['B4x4']['steady_rad'] / bas_steady:.2f}"])
    print((out / "attack_angles.csv").read_text())
    print(f"wall time {r.wall_time:.0f} s; stopped: {r.stopped}; "
          f"max |attack| {1e3 * np.abs(r.attack).max():.2f} mrad")


if __name__ == "__main__":
    main()
