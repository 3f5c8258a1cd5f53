"""Fused per-step contact mechanics: creepages (1.27–1.29), Hertz, Kalker (1.30) and the law.

:func:`contact_mechanics` is the one call per step the solver needs: it returns the creepages,
the Hertz ellipses and the creep forces with their secant factor ε and Kalker stiffnesses k.
``backend="numba"`` (default) runs :mod:`.mechanics_kernel`; ``backend="numpy"`` composes the
reference functions ``creepages``, ``hertz_contact`` and ``creep_forces`` of
:mod:`wheelrail_mj.mechanics`. :func:`contact_mechanics_packed` is the same without Python
objects: one (n, N_MECH) float64 array (columns ``M_*`` of :mod:`.mechanics_kernel`).

Importing this module does not import numba.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from wheelrail_mj.kernels import resolve_backend

_Z1 = np.zeros(1)
_Z3 = np.zeros((1, 3))
_Z33 = np.zeros((1, 3, 3))
_compiled = False


@functools.lru_cache(maxsize=16)
def _e_star(E_wheel: float, nu_wheel: float, E_rail: float, nu_rail: float) -> float:
    from wheelrail_mj.mechanics.hertz import effective_modulus

    return effective_modulus(E_wheel, nu_wheel, E_rail, nu_rail)


def _vec(x: Any) -> np.ndarray:
    """float64 C-contiguous 1-D view/copy (scalars as length 1, broadcast by the kernel)."""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1 and x.flags.c_contiguous:
        return x
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        return a.reshape(1)
    return np.ascontiguousarray(a)


def _broadcast(x: Any, n: int) -> np.ndarray:
    a = _vec(x)
    if a.shape[0] != n:
        a = np.ascontiguousarray(np.broadcast_to(a, (n,)))
    return a


def _mk():
    global _compiled
    from wheelrail_mj.kernels import mechanics_kernel as mk

    if not _compiled:
        from wheelrail_mj.kernels import announce_compile

        announce_compile(mk.__file__, "contact kernels", 15)
        _compiled = True
    return mk


_TINY_AXIS = 1.0e-30  # as kalker.TINY_AXIS
_HTAB: np.ndarray | None = None
_PAR: dict[tuple, np.ndarray] = {}


def _htab() -> np.ndarray:
    global _HTAB
    if _HTAB is None:
        from wheelrail_mj.mechanics import hertz as hz

        _HTAB = np.ascontiguousarray(
            np.stack([hz._LOG_RATIO, hz._LOG_AXIS, hz._KE_OVER_M, hz._K_OF_M]))
    return _HTAB


@functools.lru_cache(maxsize=16)
def _ktab(nu: float) -> np.ndarray:
    from wheelrail_mj.mechanics import kalker as kal

    table, diff = kal._fast_table(nu)
    return np.ascontiguousarray(np.concatenate([table, diff], axis=1))


@functools.lru_cache(maxsize=16)
def _grid(params: Any) -> np.ndarray:
    """FASTSIM grid of fastsim._grid as one (8, nx, ny) array (mechanics_kernel.G_*)."""
    from wheelrail_mj.mechanics import fastsim as fs

    p = params or fs.FastsimParams()
    g = fs._grid(p.nx, p.ny, p.bound, p.scheme, p.slip)
    shape = g.step.shape
    return np.ascontiguousarray(np.stack([
        np.broadcast_to(g.step, shape), np.broadcast_to(g.step_x, shape),
        np.broadcast_to(g.pz, shape), g.weights[..., 0], g.weights[..., 1], g.weights[..., 2],
        np.broadcast_to(g.y[None, :], shape), np.broadcast_to(g.rot, shape)]))


def _par(v_min: float, e_star: float, G: float, law: int, creep: bool, hertz: bool,
         forces: bool) -> np.ndarray:
    key = (v_min, e_star, G, law, creep, hertz, forces)
    p = _PAR.get(key)
    if p is None:
        from wheelrail_mj.kernels import mechanics_kernel as mk
        from wheelrail_mj.mechanics import fastsim as fs
        from wheelrail_mj.mechanics import hertz as hz
        from wheelrail_mj.mechanics import kalker as kal
        from wheelrail_mj.mechanics import laws
        from wheelrail_mj.mechanics import saturation as sat

        p = np.zeros(mk.N_PAR)
        p[mk.Q_VMIN], p[mk.Q_ESTAR], p[mk.Q_G] = v_min, e_star, G
        p[mk.Q_CURVMIN], p[mk.Q_RATIOMAX] = hz.CURVATURE_MIN, hz.CURVATURE_RATIO_MAX
        p[mk.Q_TINYAREA] = hz._TINY_AREA
        p[mk.Q_S0], p[mk.Q_INVDS], p[mk.Q_XMAX] = kal._S0, kal._INV_DS, kal._X_MAX
        p[mk.Q_TINYAXIS], p[mk.Q_MUNFLOOR], p[mk.Q_USAT] = (_TINY_AXIS, sat.MU_N_FLOOR,
                                                             sat.U_SATURATED)
        p[mk.Q_LAW], p[mk.Q_CREEP], p[mk.Q_HERTZ], p[mk.Q_FORCES] = law, creep, hertz, forces
        p[mk.Q_TINYTRACTION], p[mk.Q_FFLOOR] = fs._TINY_TRACTION, laws._F_FLOOR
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
    mk = _mk()
    creep = v is not None
    hertz = kwr is not None
    forces = law is not None
    code = mk.LAW_CODES[law] if forces else 0
    return mk.mechanics_kernel(
        np.ascontiguousarray(v, dtype=float) if creep else _Z3,
        np.ascontiguousarray(om, dtype=float) if creep else _Z3,
        np.ascontiguousarray(T, dtype=float) if creep else _Z33,
        _vec(vf) if creep else _Z1,
        _vec(normal),
        _vec(kwr) if hertz else _Z1,
        _vec(kwl) if hertz else _Z1,
        _vec(krl) if hertz else _Z1,
        _vec(krr),
        _vec(mu),
        _par(float(v_min), float(e_star), float(G), code, creep, hertz, forces),
        _htab(),
        _ktab(float(nu)) if forces else _Z3,
        _grid(fastsim_params) if code == 3 else _Z33,
        out,
    )


@dataclass(frozen=True)
class ContactMechanics:
    """Everything the step needs from the mechanics of n contacts.

    Attributes
    ----------
    creepages : Creepages (ξx, ξy [-], ξsp [1/m], regularised speed [m/s])
    hertz : HertzContact (a, b [m], p0 [Pa], approach [m], a/b, conformal)
    forces : CreepForces (fx, fy [N], mz [N m], ε, k11, k22 [N], k23 [N m], k33 [N m²])
    """

    creepages: Any
    hertz: Any
    forces: Any


def unpack_mechanics(packed: np.ndarray) -> ContactMechanics:
    """ContactMechanics of views into a packed (n, N_MECH) array."""
    from wheelrail_mj.kernels import mechanics_kernel as mk
    from wheelrail_mj.mechanics.creepage import Creepages
    from wheelrail_mj.mechanics.hertz import HertzContact
    from wheelrail_mj.mechanics.laws import CreepForces

    c = packed.T
    return ContactMechanics(
        creepages=Creepages(xi_x=c[mk.M_XI_X], xi_y=c[mk.M_XI_Y], xi_sp=c[mk.M_XI_SP],
                            speed=c[mk.M_SPEED]),
        hertz=HertzContact(a=c[mk.M_A], b=c[mk.M_B], p0=c[mk.M_P0], approach=c[mk.M_APPROACH],
                           a_over_b=c[mk.M_A_OVER_B], conformal=c[mk.M_CONFORMAL] != 0.0),
        forces=CreepForces(fx=c[mk.M_FX], fy=c[mk.M_FY], mz=c[mk.M_MZ], saturation=c[mk.M_EPS],
                           k11=c[mk.M_K11], k22=c[mk.M_K22], k23=c[mk.M_K23],
                           k33=c[mk.M_K33]),
    )


def _numpy_path(v_material, omega, T, v_forward, normal_force, cwr, cwl, crl, E_wheel,
                nu_wheel, E_rail, nu_rail, G, nu, mu, law, v_min, curvature_rail_rolling,
                polach_params) -> ContactMechanics:
    from wheelrail_mj.mechanics.creepage import creepages
    from wheelrail_mj.mechanics.hertz import hertz_contact
    from wheelrail_mj.mechanics.laws import creep_forces

    cr = creepages(v_material, omega, T, v_forward, v_min=v_min, backend="numpy")
    hz = hertz_contact(normal_force, cwr, cwl, crl, E_wheel=E_wheel, nu_wheel=nu_wheel,
                       E_rail=E_rail, nu_rail=nu_rail,
                       curvature_rail_rolling=curvature_rail_rolling, backend="numpy")
    cf = creep_forces(cr.xi_x, cr.xi_y, cr.xi_sp, normal_force, hz.a, hz.b, G=G, nu=nu, mu=mu,
                      law=law, polach_params=polach_params, backend="numpy")
    return ContactMechanics(cr, hz, cf)


def contact_mechanics_packed(
    v_material: np.ndarray,
    omega: np.ndarray,
    T: np.ndarray,
    v_forward: np.ndarray,
    normal_force: np.ndarray,
    curvature_wheel_rolling: np.ndarray,
    curvature_wheel_lateral: np.ndarray,
    curvature_rail_lateral: np.ndarray,
    *,
    G: float,
    nu: float,
    mu: Any,
    law: str = "shen-hedrick-elkins",
    E_wheel: float = 2.1e11,
    nu_wheel: float = 0.3,
    E_rail: float = 2.1e11,
    nu_rail: float = 0.3,
    v_min: float | None = None,
    curvature_rail_rolling: Any = 0.0,
    polach_params: Any = None,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """The numba path of :func:`contact_mechanics` into one packed (n, N_MECH) array.

    Same parameters as :func:`contact_mechanics` (``nu`` scalar). ``out``: optional
    preallocated (n, N_MECH) float64 buffer. Columns: ``mechanics_kernel.M_*`` (ξx, ξy, ξsp,
    speed, a, b, p0, approach, a/b, conformal (1/0), fx, fy, mz, ε, k11, k22, k23, k33).
    """
    from wheelrail_mj.kernels import mechanics_kernel as mk
    from wheelrail_mj.mechanics.creepage import V_MIN
    from wheelrail_mj.mechanics.laws import LAWS

    if law not in LAWS:
        raise ValueError(f"contact_mechanics: unknown law {law!r}; choose one of "
                         f"{', '.join(LAWS)}")
    _check_material(G, nu)
    vm = V_MIN if v_min is None else v_min
    if not vm > 0.0:
        raise ValueError(f"creepages: v_min must be > 0 (got {vm!r})")
    e_star = _e_star(float(E_wheel), float(nu_wheel), float(E_rail), float(nu_rail))
    n = np.shape(normal_force)[0] if np.ndim(normal_force) else 1
    if out is None:
        out = np.empty((n, mk.N_MECH))
    kern_law = law if law in mk.LAW_CODES else "linear"
    err = run_kernel(out, normal=normal_force, v=v_material, om=omega, T=T,
                     vf=v_forward, kwr=curvature_wheel_rolling, kwl=curvature_wheel_lateral,
                     krl=curvature_rail_lateral, krr=curvature_rail_rolling, mu=mu, v_min=vm,
                     e_star=e_star, G=G, nu=nu, law=kern_law, fastsim_params=polach_params)
    if err != mk.ERR_NONE:
        # the reference path names the argument and the fix
        _numpy_path(v_material, omega, T, v_forward, normal_force, curvature_wheel_rolling,
                    curvature_wheel_lateral, curvature_rail_lateral, E_wheel, nu_wheel, E_rail,
                    nu_rail, G, nu, mu, law, vm, curvature_rail_rolling, polach_params)
        raise ValueError("contact_mechanics: non-finite or negative input (see the inputs)")
    if kern_law != law:
        _nonlinear_law(out, law, normal_force, G, nu, mu, polach_params)
    return out


def _check_material(G: float, nu: Any) -> None:
    if not (math.isfinite(G) and G > 0.0):
        raise ValueError(f"creep_forces: shear modulus 'G' must be > 0 [Pa], got {G!r}")
    if np.ndim(nu) != 0 or not 0.0 <= float(nu) <= 0.5:
        raise ValueError(f"creep_forces: argument 'nu' must be a scalar in [0, 0.5] on the numba "
                         f"backend, got {nu!r} (use backend='numpy' for per-contact ν)")


def _nonlinear_law(out: np.ndarray, law: str, normal_force: Any, G: float, nu: float, mu: Any,
                   polach_params: Any) -> None:
    """Polach (numpy, polach.py) on the kernel's creepages, ellipses and k's; ε as
    laws.creep_forces defines it (|F| / |F_lin|)."""
    from wheelrail_mj.kernels import mechanics_kernel as mk
    from wheelrail_mj.mechanics import kalker as kal
    from wheelrail_mj.mechanics.laws import _F_FLOOR
    from wheelrail_mj.mechanics.polach import polach

    c = out.T
    a, b = c[mk.M_A], c[mk.M_B]
    cc = kal.kalker_coefficients_fast((a + _TINY_AXIS) / (b + _TINY_AXIS), nu)
    xi_x, xi_y, xi_sp = c[mk.M_XI_X], c[mk.M_XI_Y], c[mk.M_XI_SP]
    fx, fy, mz = polach(xi_x, xi_y, xi_sp, normal_force, a, b, G=G, nu=nu, mu=mu,
                        params=polach_params,
                        _coefficients=(cc[:, 0], cc[:, 1], cc[:, 2], cc[:, 3]))
    fx_l = -c[mk.M_K11] * xi_x
    fy_l = -c[mk.M_K22] * xi_y - c[mk.M_K23] * xi_sp
    f_lin = np.sqrt(fx_l * fx_l + fy_l * fy_l)
    eps = np.sqrt(fx * fx + fy * fy) / np.maximum(f_lin, _F_FLOOR)
    out[:, mk.M_EPS] = np.where(f_lin > _F_FLOOR, eps, 1.0)
    out[:, mk.M_FX] = fx
    out[:, mk.M_FY] = fy
    out[:, mk.M_MZ] = mz


@dataclass(frozen=True)
class MechanicsPlan:
    """Constants of :func:`mechanics_kernel.mechanics_kernel` for one vehicle (materials, law),
    so the per-step call is the kernel alone. Build with :func:`mechanics_plan`; call as
    ``plan(v_material, omega, T, v_forward, normal_force, kwr, kwl, krl, mu, out)`` with
    float64 C-contiguous arrays ((n, 3), (n, 3), (n, 3, 3), then (n,) or length-1 vectors) and
    ``out`` (n, N_MECH); returns ``out`` (columns ``mechanics_kernel.M_*``).

    Validation is the kernel's (non-finite or negative input → the reference path is run to
    raise its message); laws ``linear``, ``shen-hedrick-elkins``, ``johnson-vermeulen``,
    ``fastsim`` only (Polach: use :func:`contact_mechanics_packed`).
    """

    par: np.ndarray
    htab: np.ndarray
    ktab: np.ndarray
    grid: np.ndarray
    krr: np.ndarray
    args: tuple  # keywords of the reference path for error messages

    def __call__(self, v_material, omega, T, v_forward, normal_force, kwr, kwl, krl, mu, out):
        from wheelrail_mj.kernels import mechanics_kernel as mk

        err = mk.mechanics_kernel(v_material, omega, T, v_forward, normal_force, kwr, kwl, krl,
                                  self.krr, mu, self.par, self.htab, self.ktab, self.grid, out)
        if err != mk.ERR_NONE:
            kw = dict(self.args)
            _numpy_path(v_material, omega, T, v_forward, normal_force, kwr, kwl, krl,
                        kw["E_wheel"], kw["nu_wheel"], kw["E_rail"], kw["nu_rail"], kw["G"],
                        kw["nu"], mu, kw["law"], kw["v_min"], 0.0, kw["fastsim_params"])
            raise ValueError("contact_mechanics: non-finite or negative input")
        return out


def mechanics_plan(
    *,
    G: float,
    nu: float,
    law: str = "shen-hedrick-elkins",
    E_wheel: float = 2.1e11,
    nu_wheel: float = 0.3,
    E_rail: float = 2.1e11,
    nu_rail: float = 0.3,
    v_min: float | None = None,
    fastsim_params: Any = None,
) -> MechanicsPlan:
    """A :class:`MechanicsPlan`: the fused per-step mechanics with its constants bound."""
    from wheelrail_mj.kernels import mechanics_kernel as mk
    from wheelrail_mj.mechanics.creepage import V_MIN

    if law not in mk.LAW_CODES:
        raise ValueError(f"mechanics_plan: law {law!r} has no kernel; choose one of "
                         f"{', '.join(mk.LAW_CODES)} (or contact_mechanics for polach)")
    _check_material(G, nu)
    vm = V_MIN if v_min is None else float(v_min)
    if not vm > 0.0:
        raise ValueError(f"creepages: v_min must be > 0 (got {vm!r})")
    e_star = _e_star(float(E_wheel), float(nu_wheel), float(E_rail), float(nu_rail))
    _mk()
    code = mk.LAW_CODES[law]
    return MechanicsPlan(
        par=_par(vm, e_star, float(G), code, True, True, True).copy(), htab=_htab(),
        ktab=_ktab(float(nu)), grid=_grid(fastsim_params) if code == 3 else _Z33,
        krr=np.zeros(1),
        args=tuple(dict(E_wheel=E_wheel, nu_wheel=nu_wheel, E_rail=E_rail, nu_rail=nu_rail, G=G,
                        nu=nu, law=law, v_min=vm, fastsim_params=fastsim_params).items()),
    )


def contact_mechanics(
    v_material: np.ndarray,
    omega: np.ndarray,
    T: np.ndarray,
    v_forward: np.ndarray,
    normal_force: np.ndarray,
    curvature_wheel_rolling: np.ndarray,
    curvature_wheel_lateral: np.ndarray,
    curvature_rail_lateral: np.ndarray,
    *,
    G: float,
    nu: Any,
    mu: Any,
    law: str = "shen-hedrick-elkins",
    E_wheel: float = 2.1e11,
    nu_wheel: float = 0.3,
    E_rail: float = 2.1e11,
    nu_rail: float = 0.3,
    v_min: float | None = None,
    curvature_rail_rolling: Any = 0.0,
    polach_params: Any = None,
    backend: str | None = None,
) -> ContactMechanics:
    """Creepages (1.27–1.29), Hertz ellipses and creep forces (1.30 + law) of n contacts.

    Parameters
    ----------
    v_material : (n, 3) [m/s] velocity of the wheel's material point at Q (track/world frame)
    omega : (n, 3) [rad/s] wheel angular velocity (only its T3 part enters, 1.29)
    T : (n, 3, 3) contact frames, rows T1, T2, T3 in the same frame
    v_forward : (n,) [m/s] forward speed V of the wheel centre
    normal_force : (n,) [N] normal force for the Hertz ellipse and the friction limit
    curvature_wheel_rolling, curvature_wheel_lateral, curvature_rail_lateral : (n,) [1/m]
        principal curvatures, convex > 0 (``ContactPoint`` fields of the same names)
    G : [Pa] combined shear modulus; nu : combined Poisson ratio (scalar on numba)
    mu : friction coefficient, scalar or (n,)
    law : one of ``mechanics.LAWS`` (default Shen–Hedrick–Elkins)
    E_wheel, nu_wheel, E_rail, nu_rail : materials of the Hertz contact
    v_min : [m/s] creepage regularisation speed (default ``creepage.V_MIN``)
    curvature_rail_rolling : rail curvature along the track [1/m], scalar or (n,)
    polach_params : FASTSIM ``FastsimParams`` / Polach ``PolachParams`` as in creep_forces
    backend : ``"numba"`` / ``"numpy"`` (None: the package default)

    Returns
    -------
    ContactMechanics(creepages, hertz, forces): the same dataclasses as ``creepages``,
    ``hertz_contact`` and ``creep_forces`` return.
    """
    from wheelrail_mj.mechanics.creepage import V_MIN

    vm = V_MIN if v_min is None else v_min
    per_contact = any(np.ndim(x) != 0 for x in (nu, G, E_wheel, nu_wheel, E_rail, nu_rail))
    if resolve_backend(backend) == "numpy" or per_contact:  # per-contact materials: numpy
        return _numpy_path(v_material, omega, T, v_forward, normal_force,
                           curvature_wheel_rolling, curvature_wheel_lateral,
                           curvature_rail_lateral, E_wheel, nu_wheel, E_rail, nu_rail, G, nu,
                           mu, law, vm, curvature_rail_rolling, polach_params)
    return unpack_mechanics(contact_mechanics_packed(
        v_material, omega, T, v_forward, normal_force, curvature_wheel_rolling,
        curvature_wheel_lateral, curvature_rail_lateral, G=G, nu=nu, mu=mu, law=law,
        E_wheel=E_wheel, nu_wheel=nu_wheel, E_rail=E_rail, nu_rail=nu_rail, v_min=vm,
        curvature_rail_rolling=curvature_rail_rolling, polach_params=polach_params))


def creep_forces_numba(xi_x, xi_y, xi_sp, normal_force, a, b, *, G, nu, mu, law, polach_params):
    """laws.creep_forces on the numba backend (inputs already validated by the caller's
    cheap checks; the kernel re-checks finiteness). Returns CreepForces."""
    from wheelrail_mj.kernels import mechanics_kernel as mk
    from wheelrail_mj.mechanics.laws import CreepForces

    _check_material(G, nu)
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
        _nonlinear_law(out, law, normal_force, G, nu, mu, polach_params)
    c = out.T
    return CreepForces(fx=c[mk.M_FX], fy=c[mk.M_FY], mz=c[mk.M_MZ], saturation=c[mk.M_EPS],
                       k11=c[mk.M_K11], k22=c[mk.M_K22], k23=c[mk.M_K23], k33=c[mk.M_K33])


def hertz_numba(normal_force, kwr, kwl, krl, krr, e_star):
    """hertz.hertz_contact on the numba backend; None if an input is not finite."""
    from wheelrail_mj.kernels import mechanics_kernel as mk
    from wheelrail_mj.mechanics.hertz import HertzContact

    vecs = [_vec(x) for x in (normal_force, kwr, kwl, krl, krr)]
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
    return HertzContact(a=c[mk.M_A], b=c[mk.M_B], p0=c[mk.M_P0], approach=c[mk.M_APPROACH],
                        a_over_b=c[mk.M_A_OVER_B], conformal=c[mk.M_CONFORMAL] != 0.0)


def creepages_numba(v_material, omega, T, v_forward, v_min):
    """creepage.creepages on the numba backend; None if an input is not finite."""
    from wheelrail_mj.kernels import mechanics_kernel as mk
    from wheelrail_mj.mechanics.creepage import Creepages

    n = np.shape(v_forward)[0]
    out = np.empty((n, mk.N_MECH))
    err = run_kernel(out, normal=_Z1, v=v_material, om=omega,
                     T=T, vf=v_forward, v_min=v_min, law=None)
    if err != mk.ERR_NONE:
        return None
    c = out.T
    return Creepages(xi_x=c[mk.M_XI_X], xi_y=c[mk.M_XI_Y], xi_sp=c[mk.M_XI_SP],
                     speed=c[mk.M_SPEED])


def fastsim_numba(xi_x, xi_y, xi_sp, normal_force, a, b, c11, c22, c23, G, mu, params):
    """fastsim.fastsim's strip loop on the numba backend: (fx, fy, mz)."""
    from wheelrail_mj.mechanics import fastsim as fs

    mk = _mk()
    n = np.shape(a)[0]
    out = np.empty((n, 3))
    mk.fastsim_kernel(_vec(xi_x), _vec(xi_y), _vec(xi_sp), _vec(normal_force), _vec(a), _vec(b),
                      _vec(c11), _vec(c22), _vec(c23), float(G), _vec(mu), _grid(params),
                      fs._TINY_AXIS, fs._TINY_TRACTION, out)
    return out[:, 0], out[:, 1], out[:, 2]
