"""Fused per-step contact mechanics: creepages (1.27–1.29), Hertz, Kalker (1.30) and the law.

:func:`contact_mechanics` is the one call per step the solver needs: it returns the creepages,
the Hertz ellipses and the creep forces with their secant factor ε and Kalker stiffnesses k.
``backend="numba"`` (default) runs :mod:`.mechanics_kernel`; ``backend="numpy"`` composes the
reference functions ``creepages``, ``hertz_contact`` and ``creep_forces`` of
:mod:`wheelrail_mj.mechanics`. :func:`contact_mechanics_packed` is the same without Python
objects: one (n, N_MECH) float64 array (columns ``M_*`` of :mod:`.mechanics_kernel`).

The per-function compiled twins and the kernel's tables are :mod:`.mechanics_twins`; this
module composes them with the readable functions (the reference path that names a bad input).
Importing this module does not import numba.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wheelrail_mj.kernels import mechanics_twins as tw
from wheelrail_mj.kernels import resolve_backend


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
    from wheelrail_mj.mechanics.contact_types import Creepages, CreepForces
    from wheelrail_mj.mechanics.hertz_data import HertzContact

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
    from wheelrail_mj.mechanics.contact_types import LAWS, V_MIN

    if law not in LAWS:
        raise ValueError(f"contact_mechanics: unknown law {law!r}; choose one of "
                         f"{', '.join(LAWS)}")
    tw.check_material(G, nu)
    vm = V_MIN if v_min is None else v_min
    if not vm > 0.0:
        raise ValueError(f"creepages: v_min must be > 0 (got {vm!r})")
    e_star = tw.cached_effective_modulus(float(E_wheel), float(nu_wheel), float(E_rail),
                                         float(nu_rail))
    n = np.shape(normal_force)[0] if np.ndim(normal_force) else 1
    if out is None:
        out = np.empty((n, mk.N_MECH))
    kern_law = law if law in mk.LAW_CODES else "linear"
    err = tw.run_kernel(out, normal=normal_force, v=v_material, om=omega, T=T,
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
        tw.apply_nonlinear_law(out, law, normal_force, G, nu, mu, polach_params)
    return out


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
    from wheelrail_mj.mechanics.contact_types import V_MIN

    if law not in mk.LAW_CODES:
        raise ValueError(f"mechanics_plan: law {law!r} has no kernel; choose one of "
                         f"{', '.join(mk.LAW_CODES)} (or contact_mechanics for polach)")
    tw.check_material(G, nu)
    vm = V_MIN if v_min is None else float(v_min)
    if not vm > 0.0:
        raise ValueError(f"creepages: v_min must be > 0 (got {vm!r})")
    e_star = tw.cached_effective_modulus(float(E_wheel), float(nu_wheel), float(E_rail),
                                         float(nu_rail))
    tw.compiled_kernels()
    code = mk.LAW_CODES[law]
    return MechanicsPlan(
        par=tw.kernel_parameters(vm, e_star, float(G), code, True, True, True).copy(),
        htab=tw.hertz_table(), ktab=tw.kalker_table(float(nu)),
        grid=tw.fastsim_grid_table(fastsim_params) if code == 3 else tw.Z33,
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
    from wheelrail_mj.mechanics.contact_types import V_MIN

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


