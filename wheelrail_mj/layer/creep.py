"""Creep terms, stage 5 of the layer's step (docs/architecture.md): the creepages (1.27–1.29)
at the mid-step velocity, the Hertz ellipse of the previous step's normal force (§1.3.2), and
the creep law's coefficients (1.30) with its secant saturation ε, into the step frame.

:func:`creep_terms_numpy` composes the readable functions of :mod:`wheelrail_mj.mechanics`;
:func:`creep_terms_compiled` runs the fused mechanics kernel (one compiled call of
:mod:`.creep_fused`, else the plan of :func:`wheelrail_mj.kernels.mechanics.mechanics_plan`).
They have one signature, ``(creep model, step frame, λ of the previous step)``; the layer picks
one when it is built. Inputs read from the frame: ``cp``, ``Tw``, ``vQ_mid``, ``omega3_mid``,
``vG_mid`` and, on the packed path, ``creep_world``; outputs: ``xi``, ``speed``, ``C``,
``kalker``, ``eps``, ``hz``, ``semi_axes``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wheelrail_mj.jit import jit as _jit
from wheelrail_mj.kernels.layout import M_A, M_B, M_EPS, M_K11, M_K22, M_K23, M_K33, M_SPEED, M_XI_X

#: [N] the least normal force a Hertz ellipse is made for (the first step, a lifted wheel)
MIN_NORMAL_FOR_HERTZ = 1.0


@dataclass(slots=True, eq=False)
class CreepModel:
    """What the creep terms need of the layer (fixed per layer).

    n : wheels; vehicle : the loaded vehicle (its ``mu``, the track's rail E, ν and its model's
    masses are read at each call); options : the layer's SolverOptions (``creep_law``);
    mechanics : the contact-mechanics functions (``creepages``, ``hertz_contact``,
    ``creep_forces``); E, nu : the wheels' Young's modulus [Pa] and Poisson ratio (floats where
    uniform); G [Pa], nu_c : the combined shear modulus and Poisson ratio of (1.30);
    plan : the compiled mechanics plan (None: no compiled path); fused : the one-call kernel's
    module (None: the plan's separate calls); plan_consts : its constant tables; plan_mu : (n,)
    friction coefficients; mech_out : (n, N_MECH) the plan's output buffer.
    """

    n: int
    vehicle: Any
    options: Any
    mechanics: Any
    E: Any
    nu: Any
    G: Any
    nu_c: Any
    plan: Any = None
    fused: Any = None
    plan_consts: tuple | None = None
    plan_mu: np.ndarray | None = None
    mech_out: np.ndarray | None = None


def creep_model(n: int, vehicle: Any, options: Any, mechanics: Any, E: Any, nu: Any, G: Any,
                nu_c: Any, fused: Any) -> CreepModel:
    """The :class:`CreepModel` of a layer, with the fused mechanics kernel of the compiled
    path (``kernels.mechanics.mechanics_plan``) where it applies: the package's mechanics,
    uniform wheel materials, a law with a kernel, numba (else ``plan`` None: the separate
    numpy calls). ``fused``: the module :mod:`wheelrail_mj.layer.creep_fused` (it imports
    this one), or None where it cannot be imported (the plan's separate calls)."""
    from wheelrail_mj import mechanics as mech_mod

    cm = CreepModel(n=n, vehicle=vehicle, options=options, mechanics=mechanics, E=E, nu=nu, G=G,
                    nu_c=nu_c)
    default = (mechanics.creepages is mech_mod.creepages and mechanics.hertz_contact is
               mech_mod.hertz_contact and mechanics.creep_forces is mech_mod.creep_forces)
    if not (default and np.isscalar(E) and np.isscalar(nu)):
        return cm
    try:
        from wheelrail_mj.kernels import mechanics as kmech
        from wheelrail_mj.kernels import mechanics_kernel as mk

        if options.creep_law not in mk.LAW_CODES:
            return cm
        tr = vehicle.track
        plan = kmech.mechanics_plan(G=G, nu=nu_c, law=options.creep_law, E_wheel=float(E),
                                    nu_wheel=float(nu), E_rail=float(tr.rail_E),
                                    nu_rail=float(tr.rail_nu))
        cm.mech_out = np.zeros((n, mk.N_MECH))
    except ImportError:  # no numba: the separate numpy calls
        return cm
    cm.plan = plan
    cm.plan_mu = np.ascontiguousarray(np.atleast_1d(np.asarray(vehicle.mu, dtype=float)))
    if fused is not None:  # the creep terms as one compiled call
        cm.fused = fused  # the module: its kernel looked up per call
        cm.plan_consts = (plan.krr, plan.par, plan.htab, plan.ktab, plan.grid)
    return cm



@dataclass(frozen=True)
class Ellipse:
    """Hertz semi-axes a, b (n,) [m] of the compiled path (what the step records)."""

    a: np.ndarray
    b: np.ndarray


def static_guess(cm: CreepModel) -> np.ndarray:
    """Weight per wheel [N]: total mass × g / n, the Hertz seed of the very first step."""
    m = cm.vehicle.model
    g = float(np.linalg.norm(m.opt.gravity))
    return np.full(cm.n, float(np.sum(m.body_mass)) * g / max(cm.n, 1))


def hertz_load(cm: CreepModel, normal_prev: np.ndarray) -> np.ndarray:
    """Normal force (n,) [N] for this step's Hertz ellipse: the previous step's λ (seed §1.3.2;
    the extrapolation 2 λ_{n−1} − λ_{n−2} was measured worse), the static guess where none is
    known."""
    N = normal_prev
    if np.isfinite(N).all():  # every step but the first: no static guess to build
        return N
    return np.where(np.isfinite(N), N, static_guess(cm))


def _set_terms(f: Any, kal: np.ndarray, xi: np.ndarray, speed: np.ndarray, C: np.ndarray,
               eps: np.ndarray, hz: Any, semi: np.ndarray | None) -> None:
    f.kalker, f.xi, f.speed, f.C, f.eps, f.hz, f.semi_axes = kal, xi, speed, C, eps, hz, semi


def creep_terms_numpy(cm: CreepModel, f: Any, normal_prev: np.ndarray) -> None:
    """Explicit creepages (1.27–1.29), the Hertz ellipse of the previous λ and the creep
    coefficients (1.30) with the secant saturation, by the readable mechanics functions."""
    v = cm.vehicle
    cp, Tw = f.cp, f.Tw
    vQ, omega3 = f.vQ_mid, f.omega3_mid
    mch = cm.mechanics
    # the material point's velocity from its T1, T2 components (normal part dropped) and the
    # T3 part of the angular velocity: all the creepages need
    cr = mch.creepages(vQ[:, 0:1] * Tw[:, 0] + vQ[:, 1:2] * Tw[:, 1], omega3[:, None] * Tw[:, 2],
                       Tw, f.vG_mid)
    xi = np.stack([cr.xi_x, cr.xi_y, cr.xi_sp], axis=1)
    speed = np.asarray(cr.speed)
    # Hertz ellipse with the previous step's normal force (seed §1.3.2)
    N_h = np.maximum(hertz_load(cm, normal_prev), MIN_NORMAL_FOR_HERTZ)
    hz = mch.hertz_contact(
        N_h, cp.curvature_wheel_rolling, cp.curvature_wheel_lateral,
        cp.curvature_rail_lateral, E_wheel=cm.E, nu_wheel=cm.nu,
        E_rail=v.track.rail_E, nu_rail=v.track.rail_nu,
    )
    cf = mch.creep_forces(
        xi[:, 0], xi[:, 1], xi[:, 2], N_h, hz.a, hz.b, G=cm.G, nu=cm.nu_c,
        mu=v.mu, law=cm.options.creep_law,
    )
    C = np.zeros((cm.n, 3, 3))
    C[:, 0, 0] = cf.k11
    C[:, 1, 1] = cf.k22
    C[:, 1, 2] = cf.k23
    C[:, 2, 1] = -cf.k23
    C[:, 2, 2] = cf.k33
    eps = np.asarray(cf.saturation, dtype=float)
    kal = np.stack([cf.k11, cf.k22, cf.k23, cf.k33], axis=1)
    _set_terms(f, kal, xi, speed, C, eps, hz, None)


def creep_terms_compiled(cm: CreepModel, f: Any, normal_prev: np.ndarray) -> None:
    """:func:`creep_terms_numpy` by the fused mechanics kernel (creepages 1.27–1.29, Hertz and
    the creep law's coefficients and saturation, same equations): one compiled call where the
    packed path gives its world inputs and every load is finite, else the plan's calls."""
    cp, Tw = f.cp, f.Tw
    n = cm.n
    world = f.creep_world
    vG = f.vG_mid
    fused = cm.fused
    if world is not None and fused is not None:
        # one compiled call (creep_fused); the separate calls below where it declines
        v_mat, omega, curv = world
        krr, par, htab, ktab, grid = cm.plan_consts
        C = np.empty((n, 3, 3))
        kal = np.empty((n, 4))
        xi = np.empty((n, 3))
        speed = np.empty(n)
        eps = np.empty(n)
        semi = np.empty((n, 2))
        code = fused.creep_fused_kernel(
            v_mat, omega, Tw, vG, normal_prev, MIN_NORMAL_FOR_HERTZ, curv[0], curv[1],
            curv[2], krr, cm.plan_mu, par, htab, ktab, grid, cm.mech_out, C, kal, xi,
            speed, eps, semi[:, 0], semi[:, 1])
        if code == 0:
            _set_terms(f, kal, xi, speed, C, eps, Ellipse(semi[:, 0], semi[:, 1]), semi)
            return
    N_h = np.maximum(hertz_load(cm, normal_prev), MIN_NORMAL_FOR_HERTZ)
    if world is None:
        v_mat = np.empty((n, 3))
        omega = np.empty((n, 3))
        creep_inputs_kernel(f.vQ_mid, f.omega3_mid, Tw, v_mat, omega)
        kwr = np.ascontiguousarray(cp.curvature_wheel_rolling, dtype=float)
        kwl = np.ascontiguousarray(cp.curvature_wheel_lateral, dtype=float)
        krl = np.ascontiguousarray(cp.curvature_rail_lateral, dtype=float)
    else:  # (v_Q without its normal part, ω's T3 part) (n, 3) world and the curvatures
        v_mat, omega, curv = world
        kwr, kwl, krl = curv
    mo = cm.plan(v_mat, omega, Tw, np.ascontiguousarray(vG, dtype=float), N_h, kwr, kwl,
                 krl, cm.plan_mu, cm.mech_out)
    C = np.empty((n, 3, 3))
    kal = np.empty((n, 4))
    xi = np.empty((n, 3))
    speed = np.empty(n)
    eps = np.empty(n)
    semi = np.empty((n, 2))  # Hertz a, b: the record's semi_axes, the ellipse's views
    creep_outputs_kernel(mo, C, kal, xi, speed, eps, semi[:, 0], semi[:, 1])
    _set_terms(f, kal, xi, speed, C, eps, Ellipse(semi[:, 0], semi[:, 1]), semi)


@_jit
def creep_inputs_kernel(vQ, omega3, Tw, v_mat, omega):
    """Inputs of the fused mechanics kernel from the rows' velocities ``vQ`` (n, 2) = (T1·v_Q,
    T2·v_Q) and ``omega3`` (n,) = T3·ω: the material velocity without its normal part,
    ``vQ0 T1 + vQ1 T2``, and the spin part of ω, ``omega3 T3`` (n, 3) world (creepages
    1.27–1.29; :func:`creep_terms_numpy`'s two vector lines)."""
    for i in range(vQ.shape[0]):
        for c in range(3):
            v_mat[i, c] = vQ[i, 0] * Tw[i, 0, c] + vQ[i, 1] * Tw[i, 1, c]
            omega[i, c] = omega3[i] * Tw[i, 2, c]




@_jit
def creep_outputs_kernel(mo, C, kal, xi, speed, eps, a, b):
    """The creep terms the solve and the record read from the mechanics kernel's rows ``mo``
    (columns M_* of wheelrail_mj.kernels.layout): the (n, 3, 3) creep-coefficient blocks C of
    (1.30) and copies of the rest."""
    for i in range(mo.shape[0]):
        for r in range(3):
            xi[i, r] = mo[i, M_XI_X + r]
            for c in range(3):
                C[i, r, c] = 0.0
        for k in range(4):
            kal[i, k] = mo[i, M_K11 + k]
        speed[i] = mo[i, M_SPEED]
        a[i] = mo[i, M_A]
        b[i] = mo[i, M_B]
        eps[i] = mo[i, M_EPS]
        C[i, 0, 0] = mo[i, M_K11]
        C[i, 1, 1] = mo[i, M_K22]
        C[i, 1, 2] = mo[i, M_K23]
        C[i, 2, 1] = -mo[i, M_K23]
        C[i, 2, 2] = mo[i, M_K33]
