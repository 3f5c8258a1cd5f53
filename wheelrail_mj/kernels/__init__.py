"""Compiled (numba) kernels of the per-step contact geometry and mechanics.

This package's ``__init__`` is light: it only chooses the backend. The numba modules
(:mod:`.geometry_kernel`, :mod:`.mechanics_kernel`) are imported, and their functions compiled
or loaded from numba's on-disk cache (``__pycache__`` next to them), on first use.

Backends
--------
``"numba"`` (default) runs the kernels; ``"numpy"`` runs the straightforward batched-numpy
reference path of :mod:`wheelrail_mj.geometry` and :mod:`wheelrail_mj.mechanics`. The default
comes from the environment variable ``WHEELRAIL_BACKEND`` (``numba`` or ``numpy``) read at import
of this package; every public entry point also takes ``backend=``. If numba cannot be imported,
the default falls back to numpy with one warning.

Per-step entry points (what a solver calls once per step, no Python objects in between)
-----------------------------------------------------------------------------------------
Geometry (§1.2.1), :mod:`wheelrail_mj.geometry`::

    packed, cand_w, cand_g = solve_contact_packed(surfaces, x, RG, warm_w, out=bufs)
    # x (n, 3), RG (n, 3, 3) float64 C-contiguous; warm_w = previous cand_w or None;
    # bufs = geometry.new_packed(n), double-buffered (out must not alias warm_w);
    # columns of packed: geometry_kernel.O_* (w, ϑ, Q, P, gap, T (9), R (9), tan α, γ, r,
    # κ_wheel_rolling, κ_wheel_lateral, κ_rail_lateral, valid, n_candidates);
    # unpack_contact(packed, cand_w, cand_g) gives the ContactPoint (views).

Mechanics (1.27–1.30 + Hertz + law), :mod:`wheelrail_mj.kernels.mechanics`::

    plan = mechanics_plan(G=G, nu=nu, law="shen-hedrick-elkins", E_wheel=E, nu_wheel=ν,
                          E_rail=E_r, nu_rail=ν_r, v_min=V_MIN)   # once
    out = plan(v_material, omega, T, v_forward, N, κ_wr, κ_wl, κ_rl, mu, out)   # per step
    # (n, 3), (n, 3), (n, 3, 3), then (n,) or length-1 float64 vectors; out (n, N_MECH):
    # columns mechanics_kernel.M_* = ξx, ξy, ξsp, speed, a, b, p0, δ, a/b, conformal,
    # fx, fy, mz, ε, k11, k22, k23, k33 (laws linear / SHE / JV / fastsim).

``contact_mechanics(...)`` is the same with dataclasses (and every law, Polach included).
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from pathlib import Path

BACKENDS = ("numba", "numpy")
_ENV = "WHEELRAIL_BACKEND"


def _env_default() -> str:
    value = os.environ.get(_ENV, "numba").strip().lower() or "numba"
    if value not in BACKENDS:
        raise ValueError(
            f"environment variable {_ENV}={value!r} is not a backend; use one of "
            f"{', '.join(BACKENDS)} (or unset it for numba)"
        )
    return value


#: Backend used when a call does not name one (``WHEELRAIL_BACKEND`` or ``"numba"``).
DEFAULT_BACKEND = _env_default()
_numba_ok: bool | None = None


def resolve_backend(backend: str | None) -> str:
    """The backend a call runs on: ``backend`` if given, else :data:`DEFAULT_BACKEND`.

    An explicit ``backend="numba"`` without numba installed raises ImportError; the default
    falls back to numpy (one warning).
    """
    global _numba_ok
    b = DEFAULT_BACKEND if backend is None else backend
    if b not in BACKENDS:
        raise ValueError(f"backend={b!r}: choose one of {', '.join(BACKENDS)}")
    if b == "numba":
        if _numba_ok is None:
            try:
                import numba  # noqa: F401

                _numba_ok = True
            except ImportError:
                _numba_ok = False
        if not _numba_ok:
            if backend == "numba":
                raise ImportError(
                    "backend='numba' needs the numba package: pip install 'numba>=0.60' "
                    "(or use backend='numpy' / WHEELRAIL_BACKEND=numpy)"
                )
            warnings.warn("wheelrail_mj: numba not importable, using the numpy backend",
                          RuntimeWarning, stacklevel=3)
            return "numpy"
    return b


_announced: set[str] = set()


def announce_compile(module_file: str | list[str], what: str, seconds: float) -> None:
    """Print one line to stderr before the first compilation of this package's kernels.

    Honest and cheap cold-cache test: numba writes an index file ``<module>.<func>-*.nbi`` in
    ``__pycache__`` next to the module, stamped with the source's mtime; if none is newer than
    the source (for any of the modules given), the kernels will be compiled (not loaded).
    Printed once per process for each ``what``.
    """
    if what in _announced:
        return
    files = [module_file] if isinstance(module_file, str) else list(module_file)
    warm = True
    for f in files:
        src = Path(f)
        cache = src.parent / "__pycache__"
        try:
            mtime = src.stat().st_mtime
            warm &= any(p.stat().st_mtime >= mtime for p in cache.glob(f"{src.stem}.*.nbi"))
        except OSError:
            warm = False
    if not warm:
        _announced.add(what)
        print(f"wheelrail_mj: compiling {what} (first run only, ~{seconds:.0f} s)",
              file=sys.stderr, flush=True)


class Stopwatch:
    """Tiny helper for the benchmarks: median wall time of a callable [µs]."""

    @staticmethod
    def median_us(fn, repeats: int, warmup: int = 20) -> float:
        for _ in range(warmup):
            fn()
        samples = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            samples.append(time.perf_counter() - t0)
        samples.sort()
        return samples[len(samples) // 2] * 1e6
