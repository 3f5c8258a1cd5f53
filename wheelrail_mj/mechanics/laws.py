"""Creep-force laws, one front end: ``creep_forces(..., law=...)``.

Sign convention (docs/conventions.md): forces **on the wheel** in the contact frame {T}:
Fx along T1 (rolling direction), Fy along T2 (lateral, toward +w), Mz about T3 (the normal
from the rail into the wheel). Kalker's linear law (1.30):

    Fx = -k11 ξx,   Fy = -k22 ξy - k23 ξsp,   Mz = k23 ξy - k33 ξsp,
    k11 = G ab c11, k22 = G ab c22, k23 = G (ab)^1.5 c23, k33 = G (ab)² c33.

Laws (``LAWS``):

* ``linear``: (1.30) unsaturated (ε = 1);
* ``shen-hedrick-elkins`` (default) and ``johnson-vermeulen``: see ``saturation.py``;
* ``fastsim``: Kalker's simplified theory, ``fastsim.py``;
* ``polach``: Polach's method (2005) with optional falling friction, ``polach.py``.

Every law returns ``saturation`` ε with (Fx, Fy) = ε (Fx_lin, Fy_lin) for linear/SHE/JV (exact
secant); for FASTSIM and Polach it is the equivalent ratio |F| / |F_lin| (the force direction
differs slightly from the linear one there).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wheelrail_mj.kernels import resolve_backend
from wheelrail_mj.mechanics.contact_types import DEFAULT_LAW, F_FLOOR, LAWS, CreepForces
from wheelrail_mj.mechanics.kalker import check_arguments
from wheelrail_mj.mechanics.kalker import ellipse_coefficients as _coefficients
from wheelrail_mj.mechanics.saturation import cubic_secant


def stiffnesses(
    a: np.ndarray, b: np.ndarray, *, G: float, nu: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Kalker stiffnesses (k11, k22, k23, k33) of (1.30) for ellipses a, b [m]."""
    c11, c22, c23, c33 = _coefficients(a, b, nu)
    gab = G * (a * b)
    sab = np.sqrt(a * b)
    return gab * c11, gab * c22, (gab * sab) * c23, (gab * gab * (1.0 / G)) * c33


def creep_forces(
    xi_x: np.ndarray,
    xi_y: np.ndarray,
    xi_sp: np.ndarray,
    normal_force: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    *,
    G: float,
    nu: Any,
    mu: Any,
    law: str = DEFAULT_LAW,
    polach_params: Any = None,
    backend: str | None = None,
) -> CreepForces:
    """Creep forces and spin moment on the wheel, n contacts at once.

    Parameters
    ----------
    xi_x, xi_y : (n,) longitudinal / lateral creepage [-] (1.27), (1.28).
    xi_sp : (n,) spin creepage [1/m] (1.29).
    normal_force : (n,) normal force N [N]; N ≤ 0 gives zero forces.
    a, b : (n,) Hertz semi-axes [m], a along T1; a = b = 0 means no contact.
    G : combined shear modulus [Pa] (2 G1 G2/(G1 + G2) for dissimilar bodies), scalar or (n,)
        (per contact: numpy path).
    nu : combined Poisson ratio, scalar (fast path) or (n,).
    mu : friction coefficient, scalar or (n,) (per contact).
    law : one of ``LAWS``.
    polach_params : ``polach.PolachParams`` for ``law="polach"`` (None: constant μ, kA = kS
        = 1); the FASTSIM grid through ``fastsim.FastsimParams`` (None: defaults).
    backend : ``"numba"`` / ``"numpy"`` (None: the package default, wheelrail_mj.kernels); the
        numba path needs a scalar ν (per-contact ν runs on numpy).

    Returns
    -------
    CreepForces.

    Raises
    ------
    ValueError
        unknown law, NaN/inf input, negative semi-axes or μ, invalid G or ν.
    """
    if law not in LAWS:
        raise ValueError(f"creep_forces: unknown law {law!r}; choose one of {', '.join(LAWS)}")
    if np.ndim(nu) == 0 and np.ndim(G) == 0 and resolve_backend(backend) == "numba":
        from wheelrail_mj.kernels.mechanics_twins import creep_forces_numba

        cf = creep_forces_numba(xi_x, xi_y, xi_sp, normal_force, a, b, G=G, nu=nu, mu=mu,
                                law=law, polach_params=polach_params)
        if cf is not None:
            return cf  # else: bad input, the reference below names it
    xi_x = np.asarray(xi_x, dtype=float)
    xi_y = np.asarray(xi_y, dtype=float)
    xi_sp = np.asarray(xi_sp, dtype=float)
    n_force = np.asarray(normal_force, dtype=float)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    mu = np.asarray(mu, dtype=float)
    # one reduction catches NaN/inf anywhere (inf - inf is NaN as well)
    if not np.isfinite(xi_x + xi_y + xi_sp + n_force + a + b + mu).all():
        for name, x in (("xi_x", xi_x), ("xi_y", xi_y), ("xi_sp", xi_sp),
                        ("normal_force", n_force), ("a", a), ("b", b), ("mu", mu)):
            if not np.isfinite(x).all():
                raise ValueError(f"creep_forces: argument {name!r} contains NaN or inf")
    if np.minimum(np.minimum(a, b).min(), mu.min()) < 0.0:
        if (mu < 0.0).any():
            raise ValueError("creep_forces: friction coefficient 'mu' must be ≥ 0")
        raise ValueError("creep_forces: semi-axes 'a' and 'b' must be ≥ 0 (0: no contact)")
    G_a = np.asarray(G, dtype=float)  # scalar, or (n,) for wheels of different materials
    if not (np.isfinite(G_a).all() and (G_a > 0.0).all()):
        raise ValueError(f"creep_forces: shear modulus 'G' must be > 0 [Pa], got {G!r}")
    if not isinstance(nu, float | int) and np.ndim(nu) != 0:
        check_arguments(np.ones_like(a), np.asarray(nu, dtype=float))

    c = _coefficients(a, b, nu)
    gab = G * (a * b)
    sab = np.sqrt(a * b)
    k11 = gab * c[0]
    k22 = gab * c[1]
    k23 = (gab * sab) * c[2]
    k33 = (gab * gab * (1.0 / G)) * c[3]

    if law == "fastsim" or law == "polach":
        if law == "fastsim":
            from wheelrail_mj.mechanics.fastsim import fastsim

            fx, fy, mz = fastsim(xi_x, xi_y, xi_sp, n_force, a, b, G=G, nu=nu, mu=mu,
                                 params=polach_params, _coefficients=c, backend="numpy")
        else:
            from wheelrail_mj.mechanics.polach import polach

            fx, fy, mz = polach(xi_x, xi_y, xi_sp, n_force, a, b, G=G, nu=nu, mu=mu,
                                params=polach_params, _coefficients=c)
        fx_l = -k11 * xi_x
        fy_l = -k22 * xi_y - k23 * xi_sp
        f_lin = np.sqrt(fx_l * fx_l + fy_l * fy_l)
        eps = np.sqrt(fx * fx + fy * fy) / np.maximum(f_lin, F_FLOOR)
        eps = np.where(f_lin > F_FLOOR, eps, 1.0)
        return CreepForces(fx, fy, mz, eps, k11, k22, k23, k33)

    if law == "johnson-vermeulen":
        k23 = np.zeros_like(k23)
        k33 = np.zeros_like(k33)
        fx_l = -k11 * xi_x
        fy_l = -k22 * xi_y
        mz_l = np.zeros_like(fx_l)
    else:
        fx_l = -k11 * xi_x
        fy_l = -k22 * xi_y - k23 * xi_sp
        mz_l = k23 * xi_y - k33 * xi_sp
    if law == "linear":
        eps = np.ones_like(fx_l)
        return CreepForces(fx_l, fy_l, mz_l, eps, k11, k22, k23, k33)
    eps = cubic_secant(np.sqrt(fx_l * fx_l + fy_l * fy_l), mu * np.maximum(n_force, 0.0))
    return CreepForces(eps * fx_l, eps * fy_l, eps * mz_l, eps, k11, k22, k23, k33)


def friction_work(
    fx: np.ndarray,
    fy: np.ndarray,
    mz: np.ndarray,
    xi_x: np.ndarray,
    xi_y: np.ndarray,
    xi_sp: np.ndarray,
    *,
    include_spin: bool = False,
) -> np.ndarray:
    """Friction work Tγ [N], the wear number: |Fx ξx + Fy ξy| (+ Mz ξsp if ``include_spin``).

    Tγ is the friction power per unit rolling distance. The railway wear number (e.g. the
    Tγ of Pearce & Sherratt, BRR) uses the force terms only, the default here; the spin term
    (Mz ξsp, [N m · 1/m] = [N]) is added inside the absolute value on request. ``mz``,
    ``xi_sp`` are ignored unless ``include_spin``.
    """
    w = fx * xi_x + fy * xi_y
    if include_spin:
        w = w + mz * xi_sp
    return np.abs(w)
