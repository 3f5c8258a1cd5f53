"""FASTSIM's default grid: per-call cost against accuracy (issue 13 item 13).

Cost: median of repeated batches (the candidates interleaved) of the fused per-step call a run
makes (``mechanics_plan``: creepages, Hertz, Kalker and FASTSIM in one kernel) and of one
``fastsim`` call on its numba and numpy backends, 12 contacts (the inputs of
bench_mechanics.py: N ≈ 60 kN, random creepages and spin), for the former default (12 × 10
strips, Kalker's projection of the slip-zone traction) and the candidates. Accuracy: the
largest and the mean relative error of |F| and the largest error of Mz (relative to the largest
|Mz|) over 126 contacts (a/b = 2, 1, 0.5; pure ξx, pure ξy, ξy or ξx with spin, pure spin,
mixed, opposed spin; linear force 0.2 to 4 μN), against the same theory on a 2000 × 800 grid;
and the CONTACT check case (|Fy|/μFn, Mz).

Run: ``PYTHONPATH=$PWD python benchmarks/bench_fastsim.py`` (a few minutes on a loaded machine,
most of it the numpy timings).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from wheelrail_mj.kernels.mechanics import mechanics_plan
from wheelrail_mj.mechanics.fastsim import FastsimParams, fastsim
from wheelrail_mj.mechanics.laws import stiffnesses

REPEATS = 15
BATCH = 200
G, NU, MU = 82e9, 0.28, 0.3
CANDIDATES = [
    ("former default 12x10 projection", FastsimParams(12, 10, slip="projection")),
    ("12x10 rotation (new default)", FastsimParams(12, 10, slip="rotation")),
    ("16x10 rotation", FastsimParams(16, 10, slip="rotation")),
    ("16x12 rotation", FastsimParams(16, 12, slip="rotation")),
    ("20x12 rotation", FastsimParams(20, 12, slip="rotation")),
    ("24x16 projection", FastsimParams(24, 16, slip="projection")),
    ("40x30 projection", FastsimParams(40, 30, slip="projection")),
]


def _medians_us(fns: list) -> list[float]:
    """Median µs per call of each fn, the candidates interleaved within every repeat so that
    a load change on a shared machine hits them alike."""
    times: list[list[float]] = [[] for _ in fns]
    for fn in fns:  # warm-up (compilation, caches)
        fn()
    for _ in range(REPEATS):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            for _ in range(BATCH):
                fn()
            times[k].append((time.perf_counter() - t0) / BATCH * 1e6)
    return [statistics.median(t) for t in times]


def _sweep():
    rows = []
    for ab in (2.0, 1.0, 0.5):
        b = 4e-3
        for cx, cy, cs in ((0, 1, 0), (1, 0, 0), (0, 1, 1), (1, 0, 1), (0, 0, 1),
                           (0.7, 0.7, 0.5), (0, 1, -1)):
            for lev in (0.2, 0.5, 0.8, 1.2, 2.0, 4.0):
                rows.append((ab * b, b, cx, cy, cs, lev))
    r = np.array(rows)
    a, b, cx, cy, cs, lev = r.T
    n_force = np.full(a.size, 82e3)
    k11, k22, k23, _ = stiffnesses(a, b, G=G, nu=NU)
    lin = np.hypot(k11 * cx, k22 * cy + k23 * cs / np.sqrt(a * b))
    s = lev * MU * n_force / lin
    return s * cx, s * cy, s * cs / np.sqrt(a * b), n_force, a, b


def main() -> None:
    rng = np.random.default_rng(0)
    n = 12
    N = 6e4 + 1e4 * rng.standard_normal(n)
    a, b = np.full(n, 6e-3), np.full(n, 4e-3)
    xi_x = 1e-3 * rng.standard_normal(n)
    xi_y = 1e-3 * rng.standard_normal(n)
    xi_sp = 0.2 * rng.standard_normal(n)
    sw = _sweep()
    ref = {}
    for bound in ("parabolic",):
        fx, fy, mz = fastsim(*sw, G=G, nu=NU, mu=MU, params=FastsimParams(2000, 800, bound),
                             backend="numba")
        ref[bound] = (np.hypot(fx, fy), mz)
    one = lambda v: np.array([float(v)])  # noqa: E731
    case = (one(0), one(-6.25e-4), one(0.625), one(82e3), one(8e-3), one(4e-3))
    print(f"{'FASTSIM grid':34s} {'step µs':>8s} {'ratio':>6s} {'numba µs':>9s} {'ratio':>6s} "
          f"{'numpy µs':>9s} "
          f"{'ratio':>6s} {'max|F|':>7s} {'mean|F|':>7s} {'maxMz':>6s} {'Fy/μN':>8s} "
          f"{'Mz N m':>7s}")
    args = (xi_x, xi_y, xi_sp, N, a, b)
    v = np.tile([20.0, 0.0, 0.0], (n, 1)) + 0.02 * rng.standard_normal((n, 3))
    om = np.tile([0.0, -20.0 / 0.46, 0.0], (n, 1)) + 0.1 * rng.standard_normal((n, 3))
    T = np.ascontiguousarray(np.tile(np.eye(3), (n, 1, 1)))
    vf = np.full(n, 20.0)
    kwr, kwl, krl = np.full(n, 1 / 0.46), rng.uniform(-2.0, 2.0, n), np.full(n, 1 / 0.3)
    mu_v = np.full(n, MU)
    out = np.empty((n, 18))
    plans = [mechanics_plan(G=G, nu=NU, law="fastsim", fastsim_params=p) for _, p in CANDIDATES]
    t_step = _medians_us([lambda pl=pl: pl(v, om, T, vf, N, kwr, kwl, krl, mu_v, out)
                          for pl in plans])
    t_nb = _medians_us([lambda p=p: fastsim(*args, G=G, nu=NU, mu=MU, params=p,
                                            backend="numba") for _, p in CANDIDATES])
    t_np = _medians_us([lambda p=p: fastsim(*args, G=G, nu=NU, mu=MU, params=p,
                                            backend="numpy") for _, p in CANDIDATES])
    for (name, p), us_st, us_nb, us_np in zip(CANDIDATES, t_step, t_nb, t_np, strict=True):
        fx, fy, mz = fastsim(*sw, G=G, nu=NU, mu=MU, params=p, backend="numba")
        f_ref, m_ref = ref[p.bound]
        e = np.abs(np.hypot(fx, fy) / f_ref - 1.0)
        em = np.abs(mz - m_ref).max() / np.abs(m_ref).max()
        _, fyc, mzc = fastsim(*case, G=G, nu=NU, mu=MU, params=p, backend="numba")
        print(f"{name:34s} {us_st:8.2f} {us_st / t_step[0]:6.2f} "
              f"{us_nb:9.2f} {us_nb / t_nb[0]:6.2f} {us_np:9.1f} "
              f"{us_np / t_np[0]:6.2f} {e.max():7.4f} {e.mean():7.4f} {em:6.4f} "
              f"{fyc[0] / (MU * 82e3):8.4f} {mzc[0]:7.2f}")


if __name__ == "__main__":
    main()
