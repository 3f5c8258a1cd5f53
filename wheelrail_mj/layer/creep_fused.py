"""The fast path's creep terms as one compiled call: the Hertz load of the previous step's λ,
the fused mechanics kernel (:mod:`wheelrail_mj.kernels.mechanics_kernel`) and the solver's
creep outputs.

Imported only where numba is (``kernels.mechanics_kernel`` needs it): the solver falls back to
its separate calls otherwise, and wherever this kernel reports a non-finite load or an input
error (the separate calls then build the static guess or raise the reference path's message).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wheelrail_mj.kernels import mechanics_kernel as mk
from wheelrail_mj.layer.creep import creep_outputs_kernel


@njit(cache=True, nogil=True)
def creep_fused_kernel(v, om, T, vf, N_prev, min_N, kwr, kwl, krl, krr, mu, par, htab, ktab,
                       grid, mo, C, kal, xi, speed, eps, a, b):
    """:func:`wheelrail_mj.layer.creep.creep_terms_compiled` in one call.

    N_h = max(N_prev, min_N) (n,) [N] (the Hertz load, seed §1.3.2), then
    :func:`mechanics_kernel.mechanics_kernel` (creepages 1.27–1.29, Hertz, Kalker 1.30, the
    saturation law) into ``mo`` (n, N_MECH) and
    :func:`wheelrail_mj.layer.creep.creep_outputs_kernel` into C (n, 3, 3), kal (n, 4),
    xi (n, 3), speed, eps, a, b (n,).

    Returns
    -------
    code : int   0: done; -1: a load is not finite (nothing written: the caller's static
                 guess applies); else the mechanics kernel's error code
    """
    n = N_prev.shape[0]
    N_h = np.empty(n)
    for i in range(n):
        x = N_prev[i]
        if not np.isfinite(x):
            return -1
        N_h[i] = x if x > min_N else min_N
    err = mk.mechanics_kernel(v, om, T, vf, N_h, kwr, kwl, krl, krr, mu, par, htab, ktab, grid,
                              mo)
    if err != mk.ERR_NONE:
        return err
    creep_outputs_kernel(mo, C, kal, xi, speed, eps, a, b)
    return 0
