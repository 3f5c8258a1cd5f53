"""The result types of the contact mechanics and their constants, shared by the readable
model (``creepage.py``, ``laws.py``) and the compiled kernels (``kernels/``): creepages
(1.27)-(1.29) and creep forces (1.30 and the saturated laws).

Importing this module imports neither numba nor the kernels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Default regularisation speed [m/s] of the creepage denominator sqrt(V² + v_min²).
V_MIN = 0.05


@dataclass(frozen=True)
class Creepages:
    """Creepages of n contacts.

    Attributes
    ----------
    xi_x, xi_y : (n,) longitudinal and lateral creepage [-] (1.27), (1.28).
    xi_sp : (n,) spin creepage [1/m] (1.29).
    speed : (n,) the regularised speed sqrt(V² + v_min²) used as denominator [m/s].
    """

    xi_x: np.ndarray
    xi_y: np.ndarray
    xi_sp: np.ndarray
    speed: np.ndarray


LAWS = ("linear", "shen-hedrick-elkins", "johnson-vermeulen", "fastsim", "polach")
DEFAULT_LAW = "shen-hedrick-elkins"
#: Floor [N] of |F_lin| in the equivalent saturation ratio |F|/|F_lin| of FASTSIM/Polach.
F_FLOOR = 1.0e-12


@dataclass(frozen=True)
class CreepForces:
    """Creep forces of n contacts, on the wheel, in {T} (all (n,) arrays).

    Attributes
    ----------
    fx, fy : longitudinal (T1) and lateral (T2) creep force [N].
    mz : spin moment about T3 [N m].
    saturation : ε, (fx, fy) ≈ ε (fx_lin, fy_lin) [-] (exact for linear/SHE/JV).
    k11, k22, k23, k33 : Kalker stiffnesses [N], [N], [N m], [N m²] of (1.30) as used by the law
        (JV: k23 = k33 = 0).
    """

    fx: np.ndarray
    fy: np.ndarray
    mz: np.ndarray
    saturation: np.ndarray
    k11: np.ndarray
    k22: np.ndarray
    k23: np.ndarray
    k33: np.ndarray
