"""The compiled twins of the readable contact mechanics (``mechanics/creepage.py``,
``hertz.py``, ``laws.py``, ``fastsim.py``): each wraps :mod:`.mechanics_kernel` and returns the
readable function's result type, or None where an input is not finite (the caller then runs
its reference path, which names the argument). Also the kernel's parameter vector and tables,
built from the data modules both sides share (``mechanics/hertz_data.py``, ``fastsim_grid.py``,
``contact_types.py``, ``kalker.py``), which :mod:`.mechanics` (the fused per-step entry points)
reads too.

This module imports the data modules, never the readable functions that call it. Importing it
does not import numba.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from wheelrail_mj.mechanics import contact_types as ct
from wheelrail_mj.mechanics import fastsim_grid as fg
from wheelrail_mj.mechanics import hertz_data as hz
from wheelrail_mj.mechanics import kalker as kal
from wheelrail_mj.mechanics import saturation as sat
from wheelrail_mj.mechanics.kalker import TINY_AXIS

Z1 = np.zeros(1)
Z3 = np.zeros((1, 3))
Z33 = np.zeros((1, 3, 3))
_compiled = False


@functools.lru_cache(maxsize=16)
def cached_effective_modulus(E_wheel: float, nu_wheel: float, E_rail: float,
                             nu_rail: float) -> float:
    """E* of hertz_data.effective_modulus (validated there), cached per material set: the
    per-step call pays a dict lookup."""
    return hz.effective_modulus(E_wheel, nu_wheel, E_rail, nu_rail)


def as_vector(x: Any) -> np.ndarray:
    """float64 C-contiguous 1-D view/copy (scalars as length 1, broadcast by the kernel)."""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1 and x.flags.c_contiguous:
        return x
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        return a.reshape(1)
    return np.ascontiguousarray(a)


def compiled_kernels():
    """The compiled module, announcing its first compilation."""
    global _compiled
    from wheelrail_mj.kernels import mechanics_kernel as mk

    if not _compiled:
        from wheelrail_mj.kernels import announce_compile

        announce_compile(mk.__file__, "contact kernels", 15)
        _compiled = True
    return mk


_HTAB: np.ndarray | None = None
_PAR: dict[tuple, np.ndarray] = {}


def hertz_table() -> np.ndarray:
    """hertz_data's four shape tables as one (4, m) array (the kernel's ``htab``)."""
    global _HTAB
    if _HTAB is None:
        _HTAB = np.ascontiguousarray(
            np.stack([hz.LOG_RATIO, hz.LOG_AXIS, hz.KE_OVER_M, hz.K_OF_M]))
    return _HTAB


@functools.lru_cache(maxsize=16)
def kalker_table(nu: float) -> np.ndarray:
    """kalker.fast_table(ν): values and differences as one (nodes, 8) array (``ktab``)."""
    table, diff = kal.fast_table(nu)
    return np.ascontiguousarray(np.concatenate([table, diff], axis=1))


@functools.lru_cache(maxsize=16)
def fastsim_grid_table(params: Any) -> np.ndarray:
    """FASTSIM grid of fastsim_grid.grid as one (8, nx, ny) array (mechanics_kernel.G_*)."""
    p = params or fg.FastsimParams()
    g = fg.grid(p.nx, p.ny, p.bound, p.scheme, p.slip)
    shape = g.step.shape
    return np.ascontiguousarray(np.stack([
        np.broadcast_to(g.step, shape), np.broadcast_to(g.step_x, shape),
        np.broadcast_to(g.pz, shape), g.weights[..., 0], g.weights[..., 1], g.weights[..., 2],
        np.broadcast_to(g.y[None, :], shape), np.broadcast_to(g.rot, shape)]))


def kernel_parameters(v_min: float, e_star: float, G: float, law: int, creep: bool,
                      hertz: bool, forces: bool) -> np.ndarray:
    """The kernel's parameter vector (mechanics_kernel.Q_*), cached per key."""
    key = (v_min, e_star, G, law, creep, hertz, forces)
    p = _PAR.get(key)
    if p is None:
        from wheelrail_mj.kernels import mechanics_kernel as mk

        p = np.zeros(mk.N_PAR)
        p[mk.Q_VMIN], p[mk.Q_ESTAR], p[mk.Q_G] = v_min, e_star, G
        p[mk.Q_CURVMIN], p[mk.Q_RATIOMAX] = hz.CURVATURE_MIN, hz.CURVATURE_RATIO_MAX
        p[mk.Q_TINYAREA] = hz.TINY_AREA
        p[mk.Q_S0], p[mk.Q_INVDS], p[mk.Q_XMAX] = kal.FAST_S0, kal.FAST_INV_DS, kal.FAST_X_MAX
        p[mk.Q_TINYAXIS], p[mk.Q_MUNFLOOR], p[mk.Q_USAT] = (TINY_AXIS, sat.MU_N_FLOOR,
                                                             sat.U_SATURATED)
        p[mk.Q_LAW], p[mk.Q_CREEP], p[mk.Q_HERTZ], p[mk.Q_FORCES] = law, creep, hertz, forces
        p[mk.Q_TINYTRACTION], p[mk.Q_FFLOOR] = fg.TINY_TRACTION, ct.F_FLOOR
        if len(_PAR) > 256:
            _PAR.clear()
        _PAR[key] = p
    return p


def run_kernel(out: np.ndarray, *, normal: Any, v: Any = None, om: Any = None, T: Any = None,
               vf: Any = None, kwr: Any = None, kwl: Any = None, krl: Any = None,
               krr: Any = 0.0, mu: Any = 1.0, v_min: float = 0.05, e_star: float = 1.0,
               G: float = 1.0, nu: float = 0.3, law: str | None = "linear",
               fastsim_params: Any = None) -> int:
    """Call :func:`.mechanics_kernel.mechanics_kernel`; the stages run whose inputs are given
    (creepages: v; Hertz: kwr; forces: law not None). Returns its error code."""
    mk = compiled_kernels()
    creep = v is not None
    hertz = kwr is not None
    forces = law is not None
    code = mk.LAW_CODES[law] if forces else 0
    return mk.mechanics_kernel(
        np.ascontiguousarray(v, dtype=float) if creep else Z3,
        np.ascontiguousarray(om, dtype=float) if creep else Z3,
        np.ascontiguousarray(T, dtype=float) if creep else Z33,
        as_vector(vf) if creep else Z1,
        as_vector(normal),
        as_vector(kwr) if hertz else Z1,
        as_vector(kwl) if hertz else Z1,
        as_vector(krl) if hertz else Z1,
        as_vector(krr),
        as_vector(mu),
        kernel_parameters(float(v_min), float(e_star), float(G), code, creep, hertz, forces),
        hertz_table(),
        kalker_table(float(nu)) if forces else Z3,
        fastsim_grid_table(fastsim_params) if code == 3 else Z33,
        out,
    )


def check_material(G: float, nu: Any) -> None:
    """Raise ValueError naming G or ν where the numba path cannot take them."""
    if not (math.isfinite(G) and G > 0.0):
        raise ValueError(f"creep_forces: shear modulus 'G' must be > 0 [Pa], got {G!r}")
    if np.ndim(nu) != 0 or not 0.0 <= float(nu) <= 0.5:
        raise ValueError(f"creep_forces: argument 'nu' must be a scalar in [0, 0.5] on the numba "
                         f"backend, got {nu!r} (use backend='numpy' for per-contact ν)")


def apply_nonlinear_law(out: np.ndarray, law: str, normal_force: Any, G: float, nu: float, mu: Any,
                   polach_params: Any) -> None:
    """Polach (numpy, polach.py) on the kernel's creepages, ellipses and k's; ε as
    laws.creep_forces defines it (|F| / |F_lin|)."""
    from wheelrail_mj.kernels import mechanics_kernel as mk
    from wheelrail_mj.mechanics.polach import polach

    c = out.T
    a, b = c[mk.M_A], c[mk.M_B]
    cc = kal.kalker_coefficients_fast((a + TINY_AXIS) / (b + TINY_AXIS), nu)
    xi_x, xi_y, xi_sp = c[mk.M_XI_X], c[mk.M_XI_Y], c[mk.M_XI_SP]
    fx, fy, mz = polach(xi_x, xi_y, xi_sp, normal_force, a, b, G=G, nu=nu, mu=mu,
                        params=polach_params,
                        _coefficients=(cc[:, 0], cc[:, 1], cc[:, 2], cc[:, 3]))
    fx_l = -c[mk.M_K11] * xi_x
    fy_l = -c[mk.M_K22] * xi_y - c[mk.M_K23] * xi_sp
    f_lin = np.sqrt(fx_l * fx_l + fy_l * fy_l)
    eps = np.sqrt(fx * fx + fy * fy) / np.maximum(f_lin, ct.F_FLOOR)
    out[:, mk.M_EPS] = np.where(f_lin > ct.F_FLOOR, eps, 1.0)
    out[:, mk.M_FX] = fx
    out[:, mk.M_FY] = fy
    out[:, mk.M_MZ] = mz


def creep_forces_numba(xi_x, xi_y, xi_sp, normal_force, a, b, *, G, nu, mu, law, polach_params):
    """laws.creep_forces on the numba backend (inputs already validated by the caller's
    cheap checks; the kernel re-checks finiteness). Returns CreepForces."""
    from wheelrail_mj.kernels import mechanics_kernel as mk

    check_material(G, nu)
    n = np.shape(normal_force)[0]
    out = np.empty((n, mk.N_MECH))
    out[:, mk.M_XI_X] = xi_x
    out[:, mk.M_XI_Y] = xi_y
    out[:, mk.M_XI_SP] = xi_sp
    out[:, mk.M_A] = a
    out[:, mk.M_B] = b
    kern_law = law if law in mk.LAW_CODES else "linear"
    err = run_kernel(out, normal=normal_force, mu=mu, G=G, nu=nu, law=kern_law,
                     fastsim_params=polach_params)
    if err != mk.ERR_NONE:
        return None  # the caller reruns the reference path, which names the bad argument
    if kern_law != law:
        apply_nonlinear_law(out, law, normal_force, G, nu, mu, polach_params)
    c = out.T
    return ct.CreepForces(fx=c[mk.M_FX], fy=c[mk.M_FY], mz=c[mk.M_MZ], saturation=c[mk.M_EPS],
                       k11=c[mk.M_K11], k22=c[mk.M_K22], k23=c[mk.M_K23], k33=c[mk.M_K33])


def hertz_numba(normal_force, kwr, kwl, krl, krr, e_star):
    """hertz.hertz_contact on the numba backend; None if an input is not finite."""
    from wheelrail_mj.kernels import mechanics_kernel as mk

    vecs = [as_vector(x) for x in (normal_force, kwr, kwl, krl, krr)]
    n = max(x.shape[0] for x in vecs)
    out = np.empty((n, mk.N_MECH))
    # length-1 inputs are broadcast by the kernel; other lengths must be n (as numpy's rules)
    for x in vecs:
        if x.shape[0] not in (1, n):
            raise ValueError(f"hertz_contact: inputs of lengths {x.shape[0]} and {n} do not "
                             "broadcast; give (n,) arrays or scalars")
    err = run_kernel(out, normal=vecs[0], kwr=vecs[1], kwl=vecs[2], krl=vecs[3], krr=vecs[4],
                     e_star=e_star, law=None)
    if err != mk.ERR_NONE:
        return None
    c = out.T
    return hz.HertzContact(a=c[mk.M_A], b=c[mk.M_B], p0=c[mk.M_P0], approach=c[mk.M_APPROACH],
                        a_over_b=c[mk.M_A_OVER_B], conformal=c[mk.M_CONFORMAL] != 0.0)


def creepages_numba(v_material, omega, T, v_forward, v_min):
    """creepage.creepages on the numba backend; None if an input is not finite."""
    from wheelrail_mj.kernels import mechanics_kernel as mk

    n = np.shape(v_forward)[0]
    out = np.empty((n, mk.N_MECH))
    err = run_kernel(out, normal=Z1, v=v_material, om=omega,
                     T=T, vf=v_forward, v_min=v_min, law=None)
    if err != mk.ERR_NONE:
        return None
    c = out.T
    return ct.Creepages(xi_x=c[mk.M_XI_X], xi_y=c[mk.M_XI_Y], xi_sp=c[mk.M_XI_SP],
                     speed=c[mk.M_SPEED])


def fastsim_numba(xi_x, xi_y, xi_sp, normal_force, a, b, c11, c22, c23, G, mu, params):
    """fastsim.fastsim's strip loop on the numba backend: (fx, fy, mz)."""
    mk = compiled_kernels()
    n = np.shape(a)[0]
    out = np.empty((n, 3))
    v = as_vector
    mk.fastsim_kernel(v(xi_x), v(xi_y), v(xi_sp), v(normal_force), v(a), v(b), v(c11), v(c22),
                      v(c23), float(G), v(mu), fastsim_grid_table(params), fg.TINY_AXIS,
                      fg.TINY_TRACTION, out)
    return out[:, 0], out[:, 1], out[:, 2]
