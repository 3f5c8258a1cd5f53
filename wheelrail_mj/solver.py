"""The per-step wheel/rail layer: normal contact as an equality solved in a custom loop coupled
to MuJoCo's constraint solver, linearly implicit creep, flange forces (Samin & Fisette §1.2–1.4).

The stages of the step, the step frame and where each equation of the seed lives:
docs/architecture.md. One step of :class:`WheelRailSolver`:

1. **Geometry** (§1.2.1, §1.2.2). The frozen-wheel poses (``site_xpos``, ``site_xmat``) are
   expressed in each wheel's local straight track {IC} (tangent at the point C of the curve,
   §1.2.2) and the batched contact search of :mod:`wheelrail_mj.geometry` gives Q, P, {T}, {R},
   the gap h1 (1.4) and the rolling radius, warm-started from the previous step.
2. **Rows.** Per wheel the constraint row ``J_n = R3ᵀ J_Q`` of the point of the *frozen* wheel
   (the carrier body) at Q (1.14–1.15), and the creep rows of the *material* wheel (the spinning
   body): ``T1ᵀ J_Q``, ``T2ᵀ J_Q`` (1.27–1.28) and the spin row ``T3ᵀ J_ω`` (1.29). A row of a
   point Q on a body with centre of mass c is ``dᵀ Jp(c) + ((Q − c) × d)ᵀ Jr``: exactly the
   generalised force MuJoCo makes of a force ``d`` at Q in ``xfrc_applied``.
3. **MuJoCo's response.** After ``mj_step1`` the acceleration ``a0`` with MuJoCo's own
   constraints (loops, limits, native contacts) is computed (``mj_fwdActuation``,
   ``mj_fwdAcceleration``, ``mj_fwdConstraint``). An extra generalised force f changes it by
   ``H⁻¹ f`` with ``H = M + J_cᵀ diag(efc_D) J_c`` over MuJoCo's *active* rows (``efc_state``
   quadratic): the Newton/CG cost is quadratic on the active set, so this is exact as long as the
   active set does not change within the step (M alone gave 170 µm gaps: docs/architecture.md,
   "Coupling to MuJoCo").
   The integrator's own implicit damping is included: Euler integrates ``dof_damping`` implicitly,
   ``v⁺ = v + h K⁻¹ M qacc`` with ``K = M + h diag(dof_damping)``.
4. **One linear system** for the normal multipliers λ (one per wheel) and the creep forces
   ``F = (Fx, Fy, Mz)`` of every wheel, at the end-of-step velocity v⁺:

   - ``J_n v⁺ = −β g / h``: velocity-level stabilisation of h1 = 0 (a semi-implicit Euler
     position update then closes the gap in one step to first order; no J̇q̇ term is needed,
     which avoids the spinning-wheel centripetal term of a generic jacDot,
     docs/architecture.md "Coupling to MuJoCo");
   - ``F = −ε C J_t (θ v⁺ + (1 − θ) v) / V`` (1.30, linearly implicit creep, θ-method, see
     "Creep in time" below): C holds Kalker's k11, k22, k23, k33 with the Hertz ellipse of the
     previous step's λ, as the seed does; ε the secant saturation factor of the creep law
     evaluated at the current (explicit) creepages. ``implicit_creep=False`` uses the
     explicit ``F = ε C J_t v / V`` instead.

   With ``v⁺ = v_free + G [λ; F]``, ``G = h K⁻¹ M H⁻¹ [J_nᵀ J_tᵀ]``, it is (4n × 4n).
5. **Apply** λ R3 at Q on the carrier, the creep force ``Fx T1 + Fy T2`` at Q and the spin
   moment ``Mz T3`` on the wheel body, the flange force at the flange point, all through
   ``xfrc_applied`` (force at the centre of mass, moment ``(Q − c) × F``), then ``mj_step2``
   re-solves MuJoCo's own constraints with these forces present. Fast path
   (:mod:`wheelrail_mj._solver_sparse`, ``euler_shortcut``): where all of MuJoCo's rows are
   equality rows (loops, joints: no active set to change, Newton's cost is quadratic and one
   exact step), a0 = a_smooth − M⁻¹Cᵀ S⁻¹ (C a_smooth − aref) and the total a0 + H⁻¹ f are
   computed by the Woodbury solve over MuJoCo's sparse factor instead of ``mj_fwdConstraint``
   and ``mj_step2``; ``qfrc_constraint``, ``efc_force`` are set to that solution and the step
   ends with ``mj_Euler`` (the same trajectory to round-off, tests/test_perf_paths.py).
6. **Record** λ as the normal force. λ < 0 on a wheel means it would need tension to stay on its
   rail: it is *lifting*. The run's policy decides: ``"stop"`` ends the run (event recorded) or
   ``"release"`` drops that wheel's constraint. With release the normal rows are unilateral,
   solved as a small LCP each step (:meth:`WheelRailSolver._active_set`): drop the wheels
   with λ < 0, re-solve until all λ ≥ 0; a released wheel that approaches its rail is a
   candidate again and re-engages in the step its gap would close (it lands at g = 0).

Creep in time. MuJoCo's semi-implicit Euler (``v⁺ = v + h a(q_n, v)``, ``q_{n+1} = q_n + h v⁺``)
is a leapfrog: positions at whole steps, velocities at half steps (v = v_{n−1/2}, v⁺ =
v_{n+1/2}); a force of the positions at q_n is then second order, and so is the normal
constraint (its gap closes at q_{n+1}, position level, like SHAKE). A force of the velocity is
second order when it uses v_n = (v + v⁺)/2: θ = 1/2 (:data:`CREEP_THETA_MIN`, the default
``creep_scheme="trapezoidal"``). θ = 1 (backward Euler, the seed's linearly implicit creep) is
first order: on the suspended S1002/UIC60 wheelset at 60 m/s (linear creep, 6 mm start) its
limit cycle is 1.157 mm / 9.52 Hz at 1 ms, 0.969 mm / 10.14 Hz at 0.2 ms; the trapezoidal rows
give 0.930 mm / 10.31 Hz at 1 ms (0.922 mm / 10.33 Hz with the contact-jump correction
below), 0.921 mm / 10.33 Hz at 0.2 ms, 0.9215 mm / 10.33 Hz at 0.1 ms (2-DOF reference,
analysis/reference_2dof.py: 0.910 mm / 10.38 Hz). A plain trapezoidal rule rings on a creep
mode stiffer than h/τ = 2 (amplification (1 − x/2)/(1 + x/2) < 0; the
longitudinal/spin mode has τ ≈ m_eff V / k11, m_eff ≈ 443 kg, i.e. x ≈ 30 at 1 m/s, 1 ms):
:func:`creep_theta` raises θ of such a wheel to 1 − 2/x (x its Gershgorin bound of h/τ) where
x > 4, which keeps every mode's amplification in (−1/3, 1) and leaves θ = 1/2 wherever x ≤ 4
(60 m/s: x ≈ 0.5; :data:`CREEP_THETA_GUARD`). The saturation secant ε of a nonlinear law takes
its creepages at the extrapolated mid-step velocity ``1.5 v − 0.5 v_prev``
(:data:`SECANT_EXTRAPOLATION`; with the start velocity it is first order: Shen–Hedrick–Elkins
law, 60 m/s, 0.2 vs 0.1 ms amplitudes 0.6 % apart, 0.2 % with it). Left first order, with
computed sizes: the Hertz ellipse from the previous step's λ (λ varies by ±3 % over a 0.1 s
cycle: the 1 ms lag changes k ∝ N^(2/3) by ~0.1 %).

Contact jumps in time. The least-gap point of S1002/UIC60 jumps (w by ~10 mm at |y| ≈ 0.2 mm,
four times per hunting cycle), and with it the creep forces (the rolling radius jumps by
~0.1–0.2 mm: kN of longitudinal creep) and the normal's direction. A plain step sees the new
point at the step end: an O(h) event error whose sign depends on where the jump falls in the
step, and the cycle's period locks to a whole number of steps (1 ms, 60 m/s: 96 steps at
59.8–59.9 m/s, 97 at 60.1–60.2 m/s, the amplitude jumping 4 % between them; at 1, 0.8, 0.7,
0.6, 0.5 ms amplitudes 0.930, 0.923, 0.937, 0.918, 0.908 mm about the converged 0.9215 mm;
55 m/s: 3.9 % at 1 ms). Sub-stepping the jump steps (an experiment) did not help: switching a
leapfrog's step size shifts its half-step velocities by a h/2. :mod:`wheelrail_mj.contact_jump`
(``jump_correction``, default) adds the impulse the kicks around the jump missed, (1/2 − φ) h
of the normal force's jump and of the creep rows' forcing jump at one velocity (φ: where in the
step, from the two minima's gap difference), in the next step. Measured (suspended S1002
wheelset, linear law, 1 ms vs 0.1 ms, amplitude / frequency): 45 m/s 0.31 / 0.02 %, 50 0.71 /
0.10, 55 0.41 / 0.11, 60 0.23 / 0.02, 65 0.31 / 0.04, 70 0.30 / 0.04 %; at 60 m/s 0.7, 0.5,
0.3 ms within 0.2 % (tests/test_physics_timestep.py, tests/test_contact_jump.py). With the
Shen–Hedrick–Elkins law 1.0 % at 60 m/s and 1.3 % at 55 m/s, converging at second order (55
m/s: 0.9 % at 0.8 ms, 0.3 % at 0.5 ms, 0.08 % at 0.2 ms). 1 mm transients at 1 ms, largest
deviation from 0.1 ms over 0.5 s in % of the largest value, without → with the correction and
the stiff-mode guard of 1 − 2/x: 30 m/s SHE 3.3 → 1.0 (2.8 with the earlier guard 1 − 1/x, which
made θ jump with the contact and the correction worse than none there), linear 3.8 → 0.8; 45
m/s linear 2.8 → 1.4; 60 m/s SHE 8.5 → 2.0; 20 m/s SHE 0.9 → 1.3 (3.4 with the earlier
guard).

MuJoCo's solver tolerance is rescaled to the armature-free inertia
(:func:`armature_free_tolerance`): a driven frame's 1e12 armature otherwise stops Newton before
it starts.

Normal mode ``"contact"``: the same contacts are injected as MuJoCo condim-1 contacts
(``mj_addContact`` after MuJoCo's collision, then ``mj_makeConstraint``, ``mj_island``,
``mj_projectConstraint``, ``mj_referenceConstraint``) and MuJoCo's solver finds the normal
forces (unilateral, soft with ``solref = (2 h, 1)``, ``solimp ≈ 0.9999``). The implicit creep
forces need the end-of-step velocity, i.e. which contacts carry. Where MuJoCo's pre-creep solve
has the same contacts carrying as this loop's joint (LCP) solve of the same rows, the creep
solve uses MuJoCo's rows in H (exact for MuJoCo's final solve with that set); where it does not
(a flange that only the lateral creep presses is inactive before the creep: the creep solve then
missed that constraint by 5–13 mm/s of creep velocity on the B4x4 in a 30 m curve), the joint
solve's creep forces are used. MuJoCo's solver then finds the normal forces with them present.

Flange contact (§1.4.3). Where the wheel annotation gives ``flange=``, the seed's second
contact: the *fixed* flange position w (contact_at with w fixed, ϑ from 1.9), a laterally
elastic rail (stiffness and damping of the track); the force is explicit (the rail's lateral
mode, sqrt(k/m) h ≈ 0.2 at 1 ms, is well inside explicit stability), its friction μ F_N
opposite the material-point velocity. That is the model for treads that cannot guide (the
cylindrical wheels of §1.4.3). On a profiled wheel without ``flange=`` the flange is part of the
contact search: its global gap minimum moves onto the flange root and flank when the flange
comes closest (S1002/UIC60 in a 1000 m curve: w = −28.6 mm, 17°), held at h1 = 0 like any tread
point. Where the search finds two minima within SECOND_CONTACT_WINDOW of the rail (tread or
flange root and flank together: two-point contact, :mod:`wheelrail_mj.second_contact`) both are
normal rows of the same unilateral solve, their identities kept by continuity; the second one
carries the seed's dry friction. (A single held point per wheel flips between the two from step
to step there, its normal force jumping with the contact angle; and an elastic-rail force at the
second minimum, tried earlier, pushed 90–140 N at every contact jump of the hunting S1002
wheelset from the equality's µm residual × 5e7 N/m.)

Everything is batched over wheels; the only Python loop is one ``mj_jacBodyCom`` call per
distinct body (a C call, ~1 µs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from wheelrail_mj import _solver_jit as _jit
from wheelrail_mj import _solver_sparse as _sp
from wheelrail_mj import gap_projection as _gp
from wheelrail_mj import second_contact as _sc
from wheelrail_mj.layer import active_set as _active
from wheelrail_mj.layer import contact_mode as _contact_mode
from wheelrail_mj.layer import contact_search as _search
from wheelrail_mj.layer import creep as _creep
from wheelrail_mj.layer import events as _events
from wheelrail_mj.layer import flange as _flange
from wheelrail_mj.layer import forces as _forces
from wheelrail_mj.layer import integrate as _integrate
from wheelrail_mj.layer import jump as _jump
from wheelrail_mj.layer import pairing as _pairing
from wheelrail_mj.layer import records as _records
from wheelrail_mj.layer import response as _response
from wheelrail_mj.layer import rows as _rows
from wheelrail_mj.layer import selection as _selection
from wheelrail_mj.layer import tread as _tread
from wheelrail_mj.layer.active_set import (  # noqa: F401 - public here
    LCP_MAX_SOLVES_PER_ROW,
    LCP_SCREEN_SPEED,
)
from wheelrail_mj.layer.contact_mode import (  # noqa: F401 - public here
    CONTACT_SOLIMP,
    CONTACT_SOLREF_STEPS,
)
from wheelrail_mj.layer.events import LIFT_DERAIL_GAP, LiftEvent  # noqa: F401 - public here
from wheelrail_mj.layer.frame import PackedGeometry, StepFrame, packed_geometry
from wheelrail_mj.layer.records import StepContact  # noqa: F401 - public here
from wheelrail_mj.layer.response import (  # noqa: F401 - public here
    constrained_hessian,
    dense_constraint_jacobian,
    velocity_map,
    velocity_map_used,
)
from wheelrail_mj.layer.rows import point_rows
from wheelrail_mj.layer.selection import CANDIDATE_GAP_G  # noqa: F401 - public here
from wheelrail_mj.layer.solve import (  # noqa: F401 - public here
    creep_stiffness,
    creep_theta,
    creep_theta_of,
)
from wheelrail_mj.layer.tread import FLANGE_ZONE_FRACTION  # noqa: F401 - public here

# Velocity-level stabilisation gain β of h1 (1.4): the step's normal rows hold
# J_n v⁺ = −β g / h. That is MuJoCo's reference acceleration J a = −b J v − k g integrated by
# the step (J v⁺ = (1 − h b) J v − h k g) with b = 1/h, k = β/h²; in MuJoCo's solref terms
# (b = 2/τ, k = 1/(τ ζ)²) β = 1/4 is τ = 2h, ζ = 1: the shortest critically damped time
# constant MuJoCo allows, and exactly what the contact mode's solref = (2h, 1) gives its rows,
# so both modes resolve a contact-point jump the same way. β = 1 (τ = 2h, ζ = 1/2) closes a
# gap in one step but leaves the closing velocity g/h in the body: after a jump the wheel then
# needs tension in the next step and bounces (suspended S1002 wheelset, 32.7 m/s: the modes
# parted by 3 % of the lateral motion after one jump with β = 1, 1e-6 with β = 1/4).
BAUMGARTE_BETA = 0.25
# Forward speed below which creepages are regularised (m/s); the implicit creep then acts as a
# stiff damper instead of dividing by a vanishing speed.
SPEED_EPS = 0.05
# Arc-length step (m) of the central difference of the track roll (cant ramps, §1.2.2).
FRAME_RATE_DS = 0.05
# Creepages of the saturation secant ε at the mid-step velocity v_n = 1.5 v_{n−1/2} − 0.5
# v_{n−3/2} (1.5: linear extrapolation by half a step; 1.0 would be the start velocity, first
# order: 60 m/s, SHE law, 1 ms vs 0.1 ms amplitude 3.0 % apart with it, see module docstring).
SECANT_EXTRAPOLATION = 1.5

# θ of the creep rows F = −E J_t (θ v⁺ + (1 − θ) v) (module docstring, "Creep in time"): 1/2 is
# the mid-step velocity of the leapfrog view (second order); creep_theta raises it to
# 1 − CREEP_THETA_GUARD/x on a creep mode stiffer than x = h/τ = 2 CREEP_THETA_GUARD, where the
# trapezoidal rule's amplification (1 − x/2)/(1 + x/2) passes −1/3: beyond, the mode's
# amplification is −(g − 1)/(x + 1 − g), in (−1/3, 0) for g = 2 (it rings, damped 3× per step
# at least, and vanishes as x grows). g = 1 (θ = 1 − 1/x, amplification 0, the earlier
# guard) made θ jump with the contact at S1002 tread jumps where x crosses 2 (30 m/s at
# 1 ms: x = 1.7 on one minimum, 3.0 on the other) and measured worse: 20 m/s, 1 ms, SHE law,
# 1 mm transient 3.4 % of its amplitude from 0.1 ms, 0.9 % with g = 2.
CREEP_THETA_MIN = 0.5
CREEP_THETA_GUARD = _jit.THETA_GUARD
# The contact-jump kick correction (contact_jump.py) is applied where the jumping wheel's creep
# rows are trapezoidal (θ = 1/2) on both sides of the jump, i.e. where creep_theta leaves them
# (x ≤ 2 CREEP_THETA_GUARD): the correction is derived for one θ.
JUMP_CORRECTION_MAX_STIFFNESS = 2.0 * CREEP_THETA_GUARD
_CREEP_THETA = {"trapezoidal": CREEP_THETA_MIN, "backward-euler": 1.0}



class DivergenceError(RuntimeError):
    """The step diverged (non-finite state); the message names the time step."""


class DerailmentStop(RuntimeError):
    """A wheel has no contact with its rail any more (off the rail profile): the run ends
    before the step that would need it, with the state untouched and an event recorded."""


@dataclass
class SolverOptions:
    """Options of the per-step layer (see :class:`WheelRailSolver`)."""

    normal: str = "equality"  # "equality" | "contact"
    creep_law: str = "shen-hedrick-elkins"
    implicit_creep: bool = True
    # "trapezoidal": creep at the mid-step velocity (second order, θ = CREEP_THETA_MIN with the
    # stiff-mode guard of creep_theta); "backward-euler": creep at v⁺ (first order, θ = 1)
    creep_scheme: str = "trapezoidal"
    on_lift: str = "stop"  # "stop" | "release"
    creep: bool = True
    flange: bool = True
    # two-point contact: a wheel's second gap minimum within SECOND_CONTACT_WINDOW as a second
    # unilateral normal row (wheelrail_mj/second_contact.py); False: one point per wheel
    two_point: bool = True
    # kick correction of single-point contact jumps within a step (wheelrail_mj/contact_jump.py):
    # the impulse a jump within a step misses, so the event error is second order
    jump_correction: bool = True
    beta: float = BAUMGARTE_BETA
    # fast=True: the compiled kernels of wheelrail_mj._solver_jit (same equations, round-off
    # differences); fast=False: the straightforward numpy path, kept as the reference.
    fast: bool = True
    # position-level projection of the carrying rows' gaps at the end of the step
    # (wheelrail_mj/gap_projection.py); False: the plain step
    gap_projection: bool = True


# What a contact search (_geometry, _pair_contacts) changes on the solver beyond its result:
# restored after WheelRailSolver.contact_gaps
_LOOK_STATE = ("s_hint", "_s_prev", "_frame_R", "warm", "_packed_now", "_pairs", "_pairs_prev",
               "_second_fp", "normal_prev", "second_prev", "engaged")


@dataclass
class _Mechanics:
    """The mechanics functions and material data the step uses (pluggable for tests)."""

    creepages: Any
    hertz_contact: Any
    creep_forces: Any
    flange_force: Any


def _default_mechanics() -> _Mechanics:
    from wheelrail_mj import mechanics

    return _Mechanics(
        creepages=mechanics.creepages,
        hertz_contact=mechanics.hertz_contact,
        creep_forces=mechanics.creep_forces,
        flange_force=mechanics.flange_force,
    )


# ----------------------------------------------------------------------------- the solver
@dataclass
class WheelRailSolver:
    """The wheel/rail layer of one vehicle: call :meth:`step` instead of ``mj_step``, or
    :meth:`control` at MuJoCo's control-callback point and :meth:`finish` after the integrator
    (:mod:`wheelrail_mj.plugin`).

    Parameters
    ----------
    vehicle : wheelrail_mj.mjcf.Vehicle
        loaded vehicle (model, wheel site/body/carrier ids, materials, track, surfaces)
    options : SolverOptions
    geometry : object with ``solve_contact(surfaces, x, RG, warm=)`` and ``contact_at``
        (default :mod:`wheelrail_mj.geometry`)
    mechanics : _Mechanics (default :mod:`wheelrail_mj.mechanics`)
    """

    vehicle: Any
    options: SolverOptions = field(default_factory=SolverOptions)
    geometry: Any = None
    mechanics: Any = None
    surfaces: Any = None
    # the two-point common step of _active_set (every candidate row carried last step: one
    # solve, the loop only where a row pulls); False: always the loop (its test's reference)
    _two_point_common = True

    def __post_init__(self) -> None:
        # the unilateral solve's arrays, settings and outputs (stage 8; filled by _setup_fast)
        self._solve_model = _active.SolveModel()
        if self.options.normal not in ("equality", "contact"):
            raise ValueError(
                f"normal={self.options.normal!r}: choose 'equality' or 'contact'"
            )
        if self.options.creep_scheme not in _CREEP_THETA:
            raise ValueError(f"creep_scheme={self.options.creep_scheme!r}: choose one of "
                             f"{', '.join(_CREEP_THETA)}")
        self._theta_min = _CREEP_THETA[self.options.creep_scheme]
        if self.options.on_lift not in ("stop", "release"):
            raise ValueError(f"on_lift={self.options.on_lift!r}: choose 'stop' or 'release'")
        if self.geometry is None:
            from wheelrail_mj import geometry

            self.geometry = geometry
        if self.mechanics is None:
            self.mechanics = _default_mechanics()
        v = self.vehicle
        m = v.model
        if m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4:
            raise ValueError(
                f"{v.path}: <option integrator='RK4'> calls the force stage four times per step; "
                "the wheel/rail layer needs Euler, implicitfast or implicit (Euler is exact)"
            )
        # MuJoCo's solve must converge for H over its active set to be exact (step 3)
        self.solver_tolerance = armature_free_tolerance(m)
        m.opt.tolerance = self.solver_tolerance
        if self.surfaces is None:
            self.surfaces = getattr(v, "surfaces", None)
        if self.surfaces is None:
            sides = ["left" if sg > 0 else "right" for sg in np.asarray(v.side_sign)]
            rails = [r.surface for r in v.track.rail_for_side(v.side_sign)]
            self.surfaces = self.geometry.contact_surfaces(v.wheel_splines, rails, sides)
        self.n = len(v.site_ids)
        self.site_ids = np.asarray(v.site_ids, dtype=int)
        self.wheel_body = np.asarray(v.body_ids, dtype=int)
        self.carrier_body = np.asarray(v.carrier_ids, dtype=int)
        bodies = np.unique(np.concatenate([self.wheel_body, self.carrier_body]))
        self._bodies = bodies
        self._wheel_slot = np.searchsorted(bodies, self.wheel_body)
        self._carrier_slot = np.searchsorted(bodies, self.carrier_body)
        self._E = _scalar_if_uniform(v.E)
        self._nu = _scalar_if_uniform(v.nu)
        self._G, self._nu_c = _combined_material(v.E, v.nu, v.track.rail_E, v.track.rail_nu)
        self._fast = bool(self.options.fast and _jit.AVAILABLE)
        if self._fast:
            from wheelrail_mj.kernels import announce_compile
            from wheelrail_mj.layer import creep_fused

            # measured on a fresh clone: ~20 s in the first step, a few more where two-point
            # contact first occurs
            announce_compile([_jit.__file__, _sp.__file__, creep_fused.__file__],
                             "solver kernels", 25)
        self._setup_fast(m)
        self._straight = bool(getattr(v.track, "is_straight", False))
        if self._straight:
            fr = v.track.local_frame(np.array([[1.0, 0.2, 0.3]]))
            if not (np.allclose(fr.R[0], np.eye(3)) and np.allclose(fr.origin[0], [1, 0, 0])):
                self._straight = False  # a straight track placed elsewhere: use the frames
        tip = [_flange_tip(wh) for wh in v.wheels]
        # flange tip as w along X2 (NaN: no flange known): beyond it the wheel has climbed
        self.flange_tip_w = np.asarray(
            [np.nan if t is None else (t if sg > 0 else -t) for t, sg in zip(tip, v.side_sign,
                                                                          strict=True)],
            dtype=float,
        )
        self.flange_w_fixed = np.asarray(
            [_flange_w(wh, sg) for wh, sg in zip(v.wheels, v.side_sign, strict=True)], dtype=float
        )
        # the creep terms' model with the compiled mechanics plan where it applies (stage 5)
        try:  # the creep terms as one compiled call (needs numba)
            from wheelrail_mj.layer import creep_fused
        except ImportError:  # pragma: no cover - the plan's separate calls
            creep_fused = None
        self._creep_model = _creep.creep_model(self.n, v, self.options, self.mechanics, self._E,
                                               self._nu, self._G, self._nu_c, creep_fused)
        self._event_model = _events.event_model(v.names, v.side_sign, self.flange_tip_w)
        self._force_model = _forces.ForceModel(self.carrier_body, self.wheel_body)
        self._flange_model = _flange.FlangeModel(
            n=self.n, options=self.options, w_fixed=self.flange_w_fixed,
            geometry=self.geometry, surfaces=self.surfaces, law=self.mechanics.flange_force,
            track=v.track, mu=v.mu, wheel=self.wheel_body, carrier=self.carrier_body,
            point_rows=self._point_rows_fast, rows_body=self._fl_body, rows_dir=self._fl_dir,
            rows_rot=self._fl_rot, rows_out=self._fl_rows, geo=None)
        self._pair_model = _pairing.PairModel(n=self.n, surfaces=self.surfaces,
                                              scratch=self._no_droll, geometry=self.geometry)
        self._tread_model = _tread.TreadModel(
            n=self.n, w_fixed=self.flange_w_fixed, side_sign=v.side_sign,
            geometry=self.geometry, surfaces=self.surfaces, geo=None)
        self._second_rows_model = _rows.SecondRowsModel(
            carrier=self.carrier_body, wheel=self.wheel_body, site_ids=self.site_ids,
            tree=self._tree, scratch=self._no_droll, geo=None)
        self._search_model = _search.SearchModel(
            n=self.n, site_ids=self.site_ids, straight=self._straight, track=v.track,
            geometry=self.geometry, surfaces=self.surfaces)
        self._main_rows_model = _rows.MainRowsModel(
            n=self.n, carrier=self.carrier_body, wheel=self.wheel_body, bodies=self._bodies,
            carrier_slot=self._carrier_slot, wheel_slot=self._wheel_slot,
            site_ids=self.site_ids, straight=self._straight, track=v.track, ds=FRAME_RATE_DS,
            tree=self._tree, row_body=self._row_body, row_rot=self._row_rot,
            row_pt=self._row_pt, row_dir=self._row_dir, rows=self._rows,
            row_chains=self._row_chains, frame=self._step_frame)
        self._bind_stages()
        self.reset()

    # the unilateral solve's settings and outputs live in its model (layer/active_set.py)
    @property
    def sparse_solve(self) -> bool:
        """The Woodbury solve over MuJoCo's sparse factor (False: the dense-H kernel, kept for
        comparison); setting it rebinds the solve's versions."""
        return self._solve_model.sparse_solve

    @sparse_solve.setter
    def sparse_solve(self, value: bool) -> None:
        sm = self._solve_model
        sm.sparse_solve = bool(value)
        if sm.system is not None:
            _active.bind(sm, self._fast)

    @property
    def euler_shortcut(self) -> bool:
        return self._solve_model.euler_shortcut

    @euler_shortcut.setter
    def euler_shortcut(self, value: bool) -> None:
        self._solve_model.euler_shortcut = bool(value)

    @property
    def _qacc_next(self) -> np.ndarray | None:
        return self._solve_model.qacc_next

    @_qacc_next.setter
    def _qacc_next(self, value: np.ndarray | None) -> None:
        self._solve_model.qacc_next = value

    @property
    def _solve_a0(self) -> bool:
        return self._solve_model.solve_a0

    @_solve_a0.setter
    def _solve_a0(self, value: bool) -> None:
        self._solve_model.solve_a0 = value

    @property
    def _theta_min(self) -> float:
        return self._solve_model.theta_min

    @_theta_min.setter
    def _theta_min(self, value: float) -> None:
        self._solve_model.theta_min = value

    @property
    def _creep_stiffness(self) -> np.ndarray:
        return self._solve_model.creep_stiffness

    @_creep_stiffness.setter
    def _creep_stiffness(self, value: np.ndarray) -> None:
        self._solve_model.creep_stiffness = value

    # ------------------------------------------------------------------ state
    def set_fast(self, fast: bool) -> None:
        """Switch between the compiled fast path and the straightforward numpy path (same
        equations; for benchmarks and accuracy checks on one state). Without numba the numpy
        path runs either way."""
        self.options.fast = bool(fast)
        self._fast = bool(fast and _jit.AVAILABLE)
        self._bind_stages()

    def _bind_stages(self) -> None:
        """Each moved stage's compiled or numpy version (same signature), chosen here once."""
        fast = self._fast
        # the packed geometry path where it applies (its buffers are made here, once)
        self._geometry = self._geometry_fast if fast and self._geo_ready() else self._geometry_numpy
        self._rows_stage = _rows.main_rows_compiled if fast else _rows.main_rows_numpy
        self._derail_events = (_events.derail_events_compiled if fast
                               else _events.derail_events_numpy)
        self._contact_forces = (_forces.contact_forces_compiled if fast
                                else _forces.contact_forces_numpy)
        self._second_normal = (_forces.second_normal_compiled if fast
                               else _forces.second_normal_numpy)
        self._second_friction = (_forces.second_friction_compiled if fast
                                 else _forces.second_friction_numpy)
        self._response = _response.response_compiled if fast else _response.response_numpy
        self._records_stage = (_records.second_records_compiled if fast
                               else _records.second_records_numpy)
        packed = fast and self._geo_ready()
        self._flange_model.geo = self._geo if packed else None
        self._flange_stage = (_flange.flange_compiled if packed and self._geo.fl_fused
                              else _flange.flange_numpy_compiled_rows if fast
                              else _flange.flange_numpy)
        self._pair_possible = (_pairing.pair_possible_compiled if fast
                               else _pairing.pair_possible_numpy)
        self._pairs_stage = _pairing.pairs_compiled if fast else _pairing.pairs_numpy
        self._pair_tail = _pairing.pair_tail_compiled if fast else _pairing.pair_tail_numpy
        pm = self._pair_model
        pm.possible, pm.pairs, pm.tail = self._pair_possible, self._pairs_stage, self._pair_tail
        pm.geo, pm.geometry = self._flange_model.geo, self.geometry
        self._second_rows_model.geo = self._flange_model.geo
        self._main_rows_model.geo = self._flange_model.geo
        self._search_model.geo = self._flange_model.geo
        self._search_model.fast = fast
        self._tread_model.geo = self._flange_model.geo
        self._second_rows_stage = _rows.second_rows_compiled if fast else _rows.second_rows_numpy
        self._creep_stage = (_creep.creep_terms_compiled
                             if fast and self._creep_model.plan is not None
                             else _creep.creep_terms_numpy)
        self._advance_stage = _integrate.advance_compiled if fast else _integrate.advance_numpy
        _active.bind(self._solve_model, fast)

    def set_creep_scheme(self, scheme: str) -> None:
        """Switch the creep rows' time discretisation: ``"trapezoidal"`` (default, second
        order) or ``"backward-euler"`` (first order; for time-step studies)."""
        if scheme not in _CREEP_THETA:
            raise ValueError(f"creep_scheme={scheme!r}: choose one of {', '.join(_CREEP_THETA)}")
        self.options.creep_scheme = scheme
        self._theta_min = _CREEP_THETA[scheme]

    def reset(self) -> None:
        """Forget warm starts, previous normal forces, released wheels and events."""
        n = self.n
        self.warm: Any = None
        self.s_hint: np.ndarray | None = None
        self._s_prev: np.ndarray | None = None  # the step before's s (fast path's warm start)
        self.normal_prev = np.full(n, np.nan)
        self.engaged = np.ones(n, dtype=bool)
        self.in_contact = np.ones(n, dtype=bool)  # main or second contact active
        self.second_prev = np.zeros(n)  # second contact's normal force of the last step [N]
        self._pairs: _sc.ContactPairs | None = None
        self._pairs_prev: _sc.ContactPairs | None = None
        self._pair_eligible: np.ndarray | None = None
        self._pair_model.slope_table = None
        self.events: list[LiftEvent] = []
        self.stop_requested = False
        self.last: StepContact | None = None
        self.projected = False  # whether the last finish() moved the state (gap projection)
        self._user_xfrc: np.ndarray | None = None
        # linearisation (analysis/stability.py): keep λ_prev (Hertz) and the engaged set fixed
        self.frozen = False
        self._qvel_prev: np.ndarray | None = None
        self._jumps = _jump.JumpTracker(n, self.wheel_body, JUMP_CORRECTION_MAX_STIFFNESS,
                                        CREEP_THETA_MIN)  # stage 10: what the last step kept
        # h/τ of each wheel's stiffest creep mode in the last solve (creep_theta's Gershgorin
        # bound x; the jump correction's validity)
        self._creep_stiffness = np.zeros(n)
        self.gap_projector: _gp.GapProjector | None = None

    def _mid_velocity(self, qvel: np.ndarray) -> np.ndarray:
        """``v_n ≈ 1.5 v_{n−1/2} − 0.5 v_{n−3/2}``: the velocity at the step's position time,
        extrapolated from this and the previous step's start velocities (second order; the
        start velocity itself when there is no previous step, or the solver is frozen for a
        linearisation). Only for the creepages of the saturation secant ε."""
        prev = self._qvel_prev
        if prev is None or self.frozen or prev.shape != qvel.shape:
            return qvel
        return SECANT_EXTRAPOLATION * qvel + (1.0 - SECANT_EXTRAPOLATION) * prev

    # ------------------------------------------------------------------ geometry
    def _geometry_numpy(self, d: mujoco.MjData):
        """Track frames, contact search (stages 1–2, :mod:`wheelrail_mj.layer.contact_search`),
        tread choice and pairing (stage 3) by the readable functions; returns (cp, R, origin,
        x_loc, RG_loc)."""
        gm = self._search_model
        R, origin, x_loc, RG_loc, self.s_hint, self._s_prev = _search.frames_numpy(
            gm, d, self.s_hint, self._s_prev)
        self._frame_R = R
        cp = _search.search_numpy(gm, x_loc, RG_loc, self.warm)
        valid = np.asarray(cp.valid)
        if not valid.all():
            self._derail_off_rail(d, valid)
        self.warm = cp
        cp = _tread.tread_contact_numpy(self._tread_model, cp, x_loc, RG_loc)
        cp = self._pair_contacts(cp, x_loc, RG_loc)
        return cp, R, origin, x_loc, RG_loc

    def _geo_ready(self) -> bool:
        """Whether the packed (allocation-free) geometry path applies: the package's geometry
        with its numba backend, the package's flange law (set up on first use)."""
        g = self._geo
        if g is None:
            g = self._geo = self._geo_setup()
        return g is not False

    def _geo_setup(self) -> Any:
        """The packed path's buffers and constants, or False where it does not apply
        (:func:`wheelrail_mj.layer.frame.packed_geometry`)."""
        return packed_geometry(self.geometry, self.surfaces, self.vehicle, self.n,
                               self.flange_w_fixed, self.site_ids,
                               self.mechanics.flange_force)

    def _geometry_fast(self, d: mujoco.MjData):
        """:meth:`_geometry_numpy` on the packed arrays of the contact kernels (one compiled
        call each for the frames, the local coordinates, the search, the tread choice): same
        equations, no per-step Python objects but the ContactPoint views."""
        gm = self._search_model
        R, origin, x_loc, RG_loc, self.s_hint, self._s_prev = _search.frames_compiled(
            gm, d, self.s_hint, self._s_prev)
        self._frame_R = R
        packed, cw, cg, second, cp = _search.search_packed(gm, x_loc, RG_loc, self.warm)
        if cp is not None:  # rescued: this step takes the unpacked path
            if not np.asarray(cp.valid).all():
                self._derail_off_rail(d, np.asarray(cp.valid))
            self.warm = cp
            cp = _tread.tread_contact_numpy(self._tread_model, cp, x_loc, RG_loc)
            cp = self._pair_contacts(cp, x_loc, RG_loc)
            self._packed_now = None
            return cp, R, origin, x_loc, RG_loc
        if self._geo.any_wf:
            _tread.tread_contact_packed(self._tread_model, packed, cw, cg, x_loc, RG_loc)
        cp = _search.unpacked(gm, packed, cw, cg, second)
        self.warm = cp  # its candidate_w (the search's) is the next warm start
        self._packed_now = (cp, packed)
        # two-point pairs (a re-evaluated main contact is written into the packed rows)
        cp = self._pair_contacts(cp, x_loc, RG_loc, packed)
        return cp, R, origin, x_loc, RG_loc

    def _derail_off_rail(self, d: mujoco.MjData, valid: np.ndarray) -> None:
        v = self.vehicle
        bad = np.flatnonzero(~valid)
        for i in bad:
            self.events.append(LiftEvent(d.time, int(i), v.names[i], "off-rail", np.nan))
        raise DerailmentStop(
            f"wheel(s) {', '.join(v.names[i] for i in bad)} left the rail profile at "
            f"t = {d.time:.6g} s (no contact point on both profiles)"
        )

    def _pair_contacts(self, cp: Any, x_loc: np.ndarray, RG_loc: np.ndarray,
                       packed: np.ndarray | None = None) -> Any:
        """Two-point pairing (stage 3, :func:`wheelrail_mj.layer.pairing.pair_contacts`) and
        the pairing state it keeps: the pairs, the second contacts' points, the λ histories
        and engaged set a role switch carries over."""
        self._pairs = None
        if not self.options.two_point or self.frozen:
            self._pairs_prev = None
            return cp
        eligible = self._pair_eligible
        if eligible is None:
            eligible = self._pair_eligible = ~np.isfinite(self.flange_w_fixed)
        cp, self._pairs, self._pairs_prev, f2, switched = _pairing.pair_contacts(
            self._pair_model, cp, x_loc, RG_loc, eligible, self._pairs_prev, packed)
        if f2 is not None:
            self._second_fp = f2
        if switched is not None:
            self.normal_prev, self.second_prev, self.engaged = _pairing.switch_roles(
                switched, self.normal_prev, self.second_prev, self.engaged)
        return cp

    def _second_rows(self, m: mujoco.MjModel, d: mujoco.MjData, pre: StepFrame) -> dict | None:
        """The second contacts of this step's pairs: points, normals, gaps and rows.

        Returns None, or a dict of arrays over the m paired wheels: ``wheel`` (m,) index,
        ``w``, ``Q`` (m,3) world, ``normal`` (m,3) world, ``gap`` (m,) normal distance [m]
        (h1 cos α), ``J``, ``J_rate`` (m, nv) normal rows (1.14–1.15; ``J_rate`` with the local
        track frame's roll rate, as the main rows), ``v_material`` (m,3) [m/s] the wheel's
        material point velocity at Q."""
        pairs = self._pairs
        if pairs is None:
            return None
        has = pairs.has_second
        idx = np.flatnonzero(has)
        fp = self._second_fp  # evaluated by _pair_contacts at this step's pose
        return self._second_rows_stage(self._second_rows_model, d, pre, pairs, idx, fp,
                                       self._droll, self._frame_R)

    @staticmethod
    def _to_world_vec(R: np.ndarray, v_loc: np.ndarray) -> np.ndarray:
        """Local {IC} components (…,3) → world (:func:`wheelrail_mj.layer.rows.to_world`)."""
        return _rows.to_world(R, v_loc)

    # ------------------------------------------------------------------ the step
    def step(self, m: mujoco.MjModel, d: mujoco.MjData, velocity_hook: Any = None
             ) -> StepContact:
        """Advance one time step with the wheel/rail layer: ``mj_step1``, :meth:`control`,
        :meth:`advance` (``mj_step2``), :meth:`finish`.

        ``velocity_hook(m, d) -> bool``: see :meth:`control`."""
        mujoco.mj_step1(m, d)
        self.control(m, d, velocity_hook)
        self.advance(m, d)
        return self.finish(m, d)

    def control(self, m: mujoco.MjModel, d: mujoco.MjData, velocity_hook: Any = None
                ) -> StepContact:
        """The layer at MuJoCo's control-callback point: after ``mj_step1`` (the position and
        velocity stages of this step's start state), before ``mj_step2``. Writes the layer's
        forces into ``xfrc_applied`` (the user's values are kept for :meth:`finish`) and
        returns the step's contact state; in the contact mode its normal forces are MuJoCo's
        and are filled in by :meth:`collect` after MuJoCo's constraint solve.

        ``velocity_hook(m, d) -> bool``: called first, on ``mj_step1``'s position stage; it
        may change qvel only (the forward drive, ConstantSpeedDrive.kick) and returns whether it
        did, in which case MuJoCo's velocity stage is recomputed (``mj_fwdVelocity``,
        ``mj_sensorVel``, ``mj_energyVel``: what mj_step1 computes after the position stage;
        none of them reads what it wrote before): the same state as setting qvel before
        mj_step1. :attr:`qvel_start` is the step's start velocity (after the hook)."""
        if velocity_hook is not None and velocity_hook(m, d):
            mujoco.mj_fwdVelocity(m, d)
            mujoco.mj_sensorVel(m, d)
            mujoco.mj_energyVel(m, d)
        self.qvel_start = np.array(d.qvel)
        self._data = d
        self._user_xfrc = np.array(d.xfrc_applied)
        self._qacc_next = None
        self._collected = False
        if self.options.normal == "contact":
            sc = self._inner_contact_mode(m, d)
        else:
            sc = self._inner_equality(m, d)
        self._step_contact = sc
        return sc

    def advance(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """MuJoCo's part of the step after :meth:`control`: ``mj_step2``, or, where the layer's
        solve already is MuJoCo's (``euler_shortcut``), ``mj_Euler`` on the layer's qacc."""
        self._advance_stage(self._solve_model, m, d, self._Mq)

    def collect(self, m: mujoco.MjModel, d: mujoco.MjData) -> StepContact:
        """The step's contact state once MuJoCo's constraint solve of this step has run
        (``mj_step2``, or ``mj_fwdConstraint`` after :meth:`control`; ``efc_force`` is what it
        reads): the contact mode's normal forces are MuJoCo's, with this step's creep forces
        present. Nothing to do in the equality mode. Once per step."""
        sc = self._step_contact
        if self._collected:
            return sc
        self._collected = True
        if self.options.normal == "contact":
            N_all = self._contact_normal_forces(d, self._contact_first)
            sc.normal_force = N_all[: self.n]
            self.normal_prev = sc.normal_force.copy()
            sec, inj2, ft2, flange = self._contact_second
            lam2 = None
            if sec is not None:
                lam2 = np.zeros(sec["wheel"].size)
                lam2[inj2] = N_all[self.n:]
            sc.flange_force, sc.flange_normal_force, sc.flange_w = self._second_records(
                sec, lam2, ft2, *flange)
            self._track_jumps(d, self._contact_jump_pre, sc.normal_force, sec)
        return sc

    def finish(self, m: mujoco.MjModel, d: mujoco.MjData) -> StepContact:
        """After the integrator: :meth:`collect` (if not done), the user's ``xfrc_applied``
        back, the start velocity kept for the next step's mid-step extrapolation, and the
        divergence check (:class:`DivergenceError`). Returns the step's contact state."""
        sc = self.collect(m, d)
        d.xfrc_applied[:] = self._user_xfrc  # what the user put there stays theirs
        if not self.frozen:
            self._qvel_prev = self.qvel_start
        # one sum each: NaN or ±inf anywhere makes it non-finite (a finite sum overflowing to
        # inf needs |q| ~ 1e308: diverged as well)
        if not (math.isfinite(d.qpos.sum()) and math.isfinite(d.qvel.sum())):
            raise DivergenceError(
                f"{self.vehicle.path}: the state became non-finite at t = {d.time:.6g} s with "
                f"dt = {m.opt.timestep:g} s: the step diverged; try a smaller --dt "
                "(or implicit creep)"
            )
        self.projected = False
        if self.options.gap_projection and not self.frozen:
            try:
                self.projected = _gp.after_step(self, m, d, sc)
            except DerailmentStop:
                # a wheel off its rail at the end of the step: nothing to project; the next
                # step's contact search finds it again and makes it the derailment event
                self.projected = False
        self.last = sc
        return sc

    def contact_gaps(self, m: mujoco.MjModel, d: mujoco.MjData, rows: bool = True
                     ) -> _gp.ContactGaps:
        """The normal rows at the current kinematics, as the next step will see them: gaps
        along the normal (h1 cos α, the measure whose rate J v is) and rows of the main
        contacts and of the two-point pairs' second contacts (1.14–1.15), with the last step's
        normal forces in the same identities (after a role switch of a pair). Needs
        mj_kinematics, and mj_comPos for ``rows``. A look, not a step: the contact search's
        warm starts, hints and pairing state are left as they were (the next step's search
        then runs as without it)."""
        saved = [getattr(self, k, None) for k in _LOOK_STATE]
        try:
            cp, R, origin, _, _ = self._geometry(d)
            gap = np.asarray(cp.gap) / np.sqrt(1.0 + np.asarray(cp.tan_alpha) ** 2)
            pairs = self._pairs
            idx = (np.zeros(0, dtype=np.intp) if pairs is None
                   else np.flatnonzero(pairs.has_second))
            Jn = J2 = None
            if rows:
                Qw = origin + self._to_world_vec(R, np.asarray(cp.Q))
                nw = self._to_world_vec(R, np.asarray(cp.R)[:, 2, :])
                jp, jr = self._jacobians(m, d)
                rc = Qw - np.asarray(d.xipos)[self.carrier_body]
                Jn = point_rows(jp[self._carrier_slot], jr[self._carrier_slot], rc,
                                nw[:, None, :])[:, 0, :]
            if idx.size and rows:
                sec = self._second_rows(m, d, StepFrame(R=R, origin=origin, qvel=d.qvel))
                gap2, J2 = np.array(sec["gap"]), np.array(sec["J"])
            elif idx.size:
                fp = self._second_fp
                gap2 = (np.asarray(fp.gap)[idx]
                        / np.sqrt(1.0 + np.asarray(fp.tan_alpha)[idx] ** 2))
            else:
                gap2 = np.zeros(0)
            return _gp.ContactGaps(gap=gap, rows=Jn, force=np.nan_to_num(self.normal_prev),
                                   second_wheel=idx, second_gap=gap2, second_rows=J2,
                                   second_force=np.array(self.second_prev[idx]))
        finally:
            for k, v in zip(_LOOK_STATE, saved, strict=True):
                setattr(self, k, v)

    def gap_rows(self, m: mujoco.MjModel, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Gaps h1 (n,) and constraint rows J_n (n, nv) at the current kinematics (needs
        mj_kinematics and mj_comPos): for placing a vehicle on its rails."""
        cp, R, origin, _, _ = self._geometry(d)
        Qw = origin + self._to_world_vec(R, np.asarray(cp.Q))
        nw = self._to_world_vec(R, np.asarray(cp.R)[:, 2, :])
        jp, jr = self._jacobians(m, d)
        rc = Qw - np.asarray(d.xipos)[self.carrier_body]
        Jn = point_rows(jp[self._carrier_slot], jr[self._carrier_slot], rc, nw[:, None, :])
        return np.asarray(cp.gap), Jn[:, 0, :]

    def _jacobians(self, m: mujoco.MjModel, d: mujoco.MjData):
        return _rows.body_jacobians(m, d, self._bodies)

    def _setup_fast(self, m: mujoco.MjModel) -> None:
        """Preallocated buffers and model constants of the fast path."""
        n, nv = self.n, m.nv
        self._nrows = 6 * n
        self._row_body = np.concatenate([
            self.carrier_body, np.repeat(self.wheel_body, 3), self.carrier_body,
            self.carrier_body]).astype(np.int64)
        self._row_rot = np.zeros(6 * n, dtype=np.bool_)
        self._row_rot[n + 2: 4 * n: 3] = True  # the spin row T3ᵀ J_ω of each wheel
        self._row_pt = np.zeros((6 * n, 3))
        self._row_dir = np.zeros((6 * n, 3))
        self._rows = np.zeros((6 * n, nv))
        self._fl_body = np.concatenate([np.repeat(self.wheel_body, 3),
                                        np.repeat(self.carrier_body, 3)]).astype(np.int64)
        self._fl_rot = np.zeros(6 * n, dtype=np.bool_)
        self._fl_dir = np.tile(np.eye(3), (2 * n, 1))
        self._fl_rows = np.zeros((6 * n, nv))
        self._Mbuf = np.zeros((nv, nv))
        self._tree = (np.asarray(m.body_rootid, dtype=np.int64),
                      np.asarray(m.body_dofadr, dtype=np.int64),
                      np.asarray(m.body_dofnum, dtype=np.int64),
                      np.asarray(m.body_parentid, dtype=np.int64),
                      np.asarray(m.dof_parentid, dtype=np.int64))
        self._xfrc = None
        # the packed geometry path's buffers (_geo_setup, first use; False: the path does not
        # apply)
        self._geo: PackedGeometry | bool | None = None
        self._step_frame = StepFrame()  # the step's geometry, rows and creep terms
        self._packed_now: tuple | None = None
        self._vmap_cache: tuple | None = None
        self._sparse = bool(mujoco.mj_isSparse(m))
        self._damping = np.asarray(m.dof_damping, dtype=float)
        # Woodbury solve over MuJoCo's sparse factor (_solver_sparse; cost linear in the number
        # of vehicles); False: the dense-H kernel of _solver_jit (kept for comparison)
        self.sparse_solve = _sp.AVAILABLE
        # mj_step2 re-solves MuJoCo's constraints with the layer's forces present; where its
        # active set cannot change (only equality rows: Newton's cost is quadratic, one exact
        # step) its qacc is a0 + H⁻¹ f, which the sparse solve gives: the step then ends with
        # mj_Euler on that qacc. Only for what mj_step2 would add nothing to (Euler, Newton,
        # no noslip, no acceleration-stage sensors, no plugins).
        self.euler_shortcut = bool(
            self.options.normal == "equality"
            and m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
            and m.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
            and m.opt.noslip_iterations == 0 and m.nplugin == 0
            and not np.any(np.asarray(m.sensor_needstage) == int(mujoco.mjtStage.mjSTAGE_ACC)))
        self._qacc_next: np.ndarray | None = None
        self._solve_a0 = False
        self._Mq = np.zeros(m.nv)
        self._creep_rows = np.arange(n, 4 * n, dtype=np.int64)  # J_t, spin rows in self._rows
        self._no_rate = np.full(4 * n, -1, dtype=np.int64)
        self._no_droll = np.full(n, np.nan)  # a float placeholder of the kernels' unused inputs
        self._chains = _sp.body_chains(self._tree[1], self._tree[2], self._tree[3],
                                       self._tree[4])
        self._Mlayout = (np.asarray(m.M_rownnz, dtype=np.int64),
                         np.asarray(m.M_rowadr, dtype=np.int64),
                         np.asarray(m.M_colind, dtype=np.int64),
                         np.asarray(m.dof_parentid, dtype=np.int64),
                         np.asarray(m.dof_treeid, dtype=np.int64), int(m.ntree))
        self.carrier_body = self.carrier_body.astype(np.int64)
        self.wheel_body = self.wheel_body.astype(np.int64)
        sm = self._solve_model
        sm.n, sm.options, sm.carrier_body, sm.row_body = n, self.options, self.carrier_body, \
            self._row_body
        sm.rows, sm.creep_rows, sm.no_rate = self._rows, self._creep_rows, self._no_rate
        sm.chains, sm.Mlayout = self._chains, self._Mlayout
        sm.mj_sparse, sm.damping = self._sparse, self._damping
        # each row's dof chain (CSR) for the products rows · qvel of prepare_rows_kernel
        self._row_chains = _jit.row_chains(self._row_body, self._tree[1], self._tree[2],
                                           self._tree[3], self._tree[4])

    def _point_rows_fast(self, d: mujoco.MjData, body, point, dirs, rot, out) -> np.ndarray:
        return _rows.point_rows_into(self._main_rows_model, d, body, point, dirs, rot, out)

    def _prepare(self, m: mujoco.MjModel, d: mujoco.MjData) -> StepFrame:
        """Geometry, rows, explicit creepages and creep coefficients of all wheels (stages 1–5)
        into the step frame; each stage's version bound in :meth:`_bind_stages`."""
        cp, R, origin, x_loc, RG_loc = self._geometry(d)
        # dφ/ds at each wheel (n,), None where not evaluated
        out, self._droll = self._rows_stage(self._main_rows_model, m, d, cp, R, origin, x_loc,
                                            RG_loc, self._mid_velocity, self.s_hint,
                                            self._frame_R, self._packed_now)
        self._creep_stage(self._creep_model, out, self.normal_prev)
        return out

    def _velocity_map_used(self, m: mujoco.MjModel) -> bool:
        """:func:`velocity_map_used`, cached on what it reads (integrator, disable flags,
        whether any dof is damped): the enum look-ups cost more than the test."""
        opt = m.opt
        key = (opt.integrator, opt.disableflags, bool(m.dof_damping.any()))
        c = self._vmap_cache
        if c is None or c[0] != key:
            c = self._vmap_cache = (key, velocity_map_used(m))
        return c[1]

    def _a0_and_maps(self, m: mujoco.MjModel, d: mujoco.MjData, h: float,
                     injected_from: int | None = None):
        """MuJoCo's acceleration without this layer's forces, H and the velocity map (stage 7,
        :mod:`wheelrail_mj.layer.response`)."""
        a0, H, P, self._solve_a0 = self._response(m, d, h, injected_from, self.sparse_solve,
                                                  self.euler_shortcut, self._Mbuf,
                                                  self._velocity_map_used)
        return a0, H, P

    def _flange(self, d: mujoco.MjData, pre: StepFrame
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Flange (second-contact) forces of §1.4.3, explicit (:mod:`wheelrail_mj.layer.flange`).
        Returns force (n,3) world, normal force (n,), the flange point's w (n,) (NaN: none)."""
        F, FN, wf, self._flange_apply = self._flange_stage(self._flange_model, d, pre)
        return F, FN, wf

    def _solve_system(self, pre: StepFrame, a0, H, P, h: float, engaged: np.ndarray,
                      qvel: np.ndarray, fixed_normal: np.ndarray | None = None,
                      extra: tuple | None = None):
        """Solve for λ (engaged wheels) and F of all wheels (stage 8, the version bound in
        :mod:`wheelrail_mj.layer.active_set`).

        ``extra``: more normal rows held at h1 = 0 (the second contacts of two-point pairs):
        (J (m, nv), J_rate (m, nv), gap (m,) normal distance [m], body (m,) int) of the rows
        taking part. Returns (λ (n,), F (n,3), λ_extra (m,)).
        """
        sm = self._solve_model
        return sm.system(sm, self._data, pre, a0, H, P, h, engaged, qvel, fixed_normal, extra)

    def _inner_equality(self, m: mujoco.MjModel, d: mujoco.MjData) -> StepContact:
        """The equality normal mode's step: the fixed sequence of the stages
        (docs/architecture.md, "The stages of one step")."""
        h = m.opt.timestep
        self._flange_apply = None
        pre = self._prepare(m, d)  # stages 1–5: frames, search, selection, rows, creep terms
        cp = pre.cp
        gap = np.asarray(cp.gap)
        sec = self._second_rows(m, d, pre)  # stages 3–4: the two-point pairs' second rows
        # stages 6–8: explicit forces, MuJoCo's response, the unilateral solve
        (Ff, FNf, wf), ft2, maps, solved = self._joint_solve(m, d, pre, sec, h)
        # stage 11 (lifts, landings) and the on_lift policy
        (lam, F, active, lam2, active2), lifting = self._lift_policy(d, pre, sec, maps, h,
                                                                     solved, gap)
        self._check_derail(d, gap, _events.climb_check_w(cp.w, sec, active2))  # stage 11
        # stage 9: the solved forces into MuJoCo, the records
        Ff, FNf, wf = self._solved_forces(d, pre, lam, F, sec, lam2, ft2, Ff, FNf, wf)
        # λ of the carrying rows: the jump tracking's reference and the next Hertz load (one
        # array, neither writes into it)
        lam_on = np.where(active, lam, 0.0)
        self._track_jumps(d, pre, lam_on, sec)  # stage 10
        if not self.frozen:
            self.normal_prev = lam_on
        return self._record(pre, lam, F, Ff, FNf, wf, lifting, gap)

    def _lift_policy(self, d: mujoco.MjData, pre: StepFrame, sec: dict | None, maps: tuple,
                     h: float, solved: tuple, gap: np.ndarray) -> tuple:
        """The wheels that lift or land this step (their events), the run's ``on_lift`` policy
        (``"stop"``: keep the lifting wheels' tension solution for this last step and end the
        run), the engaged set and ``in_contact`` for the next step; ``gap`` (n,) [m] the main
        contacts' gaps h1 of this step (the landing events' value). Returns ((λ, F, active, λ2,
        active2), lifting (n,) bool)."""
        lam, F, active, lam2, active2 = solved
        touching, lifting = _events.contact_transitions(active, sec, active2, self.in_contact)
        was = self.in_contact
        any_lift = bool(lifting.any())
        if any_lift and self.options.on_lift == "stop":
            # keep the wheel's (tension) solution for this last step and end the run
            a0, H, P = maps
            active = active | lifting
            d.efc_force[: d.nefc] = self._efc_force0
            extra = None if sec is None else _selection.extra_rows(sec, active2)
            lam, F, lam2_a = self._solve_system(pre, a0, H, P, h, active, pre.qvel,
                                                extra=extra)
            if sec is not None:
                lam2 = np.zeros(sec["wheel"].size)
                lam2[active2] = lam2_a
            touching |= lifting
            self.stop_requested = True
        if any_lift or (touching != was).any():  # the common step: nothing lifts or lands
            self.events += _events.contact_events(self.vehicle.names, d.time, lifting,
                                                  touching & ~was, self._lift_lambda, gap)
        self.engaged = active
        self.in_contact = touching
        return (lam, F, active, lam2, active2), lifting

    def _joint_solve(self, m: mujoco.MjModel, d: mujoco.MjData, pre: StepFrame, sec: dict | None,
                     h: float) -> tuple:
        """Both normal modes' joint solve: the forces known before it applied (the flange law,
        the second contacts' dry friction, a contact jump's kick), MuJoCo's a0 and maps, then
        the LCP of the normal rows (main and second contacts) with the creep rows.

        Returns ((Ff, FNf, wf), ft2, (a0, H, P), (λ, F, active, λ2, active2))."""
        (Ff, FNf, wf), ft2 = self._explicit_forces(d, pre, sec)
        a0, H, P = self._a0_and_maps(m, d, h)
        beta = self.options.beta
        candidate = _selection.contact_candidates(self.engaged, pre, np.asarray(pre.cp.gap),
                                                  beta, h)
        cand2 = None if sec is None else _selection.second_candidates(sec, pre.qvel, beta, h)
        return (Ff, FNf, wf), ft2, (a0, H, P), self._active_set(d, pre, a0, H, P, h, candidate,
                                                                 sec, cand2)

    def _explicit_forces(self, d: mujoco.MjData, pre: StepFrame, sec: dict | None) -> tuple:
        """Stage 6, the first of the two places where the layer's forces reach MuJoCo
        (docs/architecture.md): the forces known before the solve, into ``xfrc_applied`` before
        MuJoCo's acceleration pass: the flange force of §1.4.3 (on the compiled path its kernel
        adds it), the second contacts' dry friction, the contact-jump kick. Returns the flange
        records (force (n, 3), normal force (n,), w (n,)) and the friction forces (m, 3) or
        None."""
        Ff, FNf, wf = self._flange(d, pre)
        self._apply_flange(d, Ff)
        ft2 = self._apply_second_friction(d, sec)
        self._apply_jump_kick(d)
        return (Ff, FNf, wf), ft2

    def _solved_forces(self, d: mujoco.MjData, pre: StepFrame, lam: np.ndarray, F: np.ndarray,
                       sec: dict | None, lam2: np.ndarray | None, ft2: np.ndarray | None,
                       Ff: np.ndarray, FNf: np.ndarray, wf: np.ndarray) -> tuple:
        """Stage 9, the second place forces reach MuJoCo: the solution's λ and F of the main
        contacts, then λ₂ of the second contacts, into ``xfrc_applied``. Returns the flange
        records with the second contacts added."""
        self._apply(d, pre, lam, F)
        return self._apply_second(d, sec, lam2, ft2, Ff, FNf, wf)

    def _apply_jump_kick(self, d: mujoco.MjData) -> None:
        """Add the impulse the kicks around last step's contact jumps missed
        (:mod:`wheelrail_mj.layer.jump`) as this step's force on those wheels."""
        self._jumps.apply_kick(d, not self.frozen and self.options.jump_correction)

    def _track_jumps(self, d: mujoco.MjData, pre: StepFrame, lam: np.ndarray,
                     sec: dict | None) -> None:
        """Find the wheels whose single contact point jumped since the last step, and the
        kick correction of the next step (stage 10, :mod:`wheelrail_mj.layer.jump`)."""
        if self.frozen or not self.options.jump_correction:
            return
        self._jumps.track(d, pre, lam, sec, self._creep_stiffness, self.options.implicit_creep)

    def _active_set(self, d: mujoco.MjData, pre: StepFrame, a0, H, P, h: float,
                    candidate: np.ndarray, sec: dict | None = None,
                    cand2: np.ndarray | None = None):
        """The unilateral normal contact of (1.4) (stage 8,
        :func:`wheelrail_mj.layer.active_set.active_set`). Returns (λ (n,), F (n, 3), active
        (n,) bool, λ₂ (m,), active₂ (m,) bool) (m: the paired wheels of ``sec``);
        ``self._lift_lambda`` keeps each dropped main row's λ [N]."""
        out, self._lift_lambda, self._efc_force0 = _active.active_set(
            self._solve_model, d, pre, a0, H, P, h, candidate, self.engaged, self.second_prev,
            self._two_point_common, sec, cand2)
        return out

    def _qacc_next_or_none(self) -> np.ndarray | None:
        return getattr(self, "_qacc_next", None)

    def _apply_second_friction(self, d: mujoco.MjData, sec: dict | None) -> np.ndarray | None:
        """The second contacts' dry friction of §1.4.3, μ λ₂ (previous step: explicit, like the
        Hertz ellipse of the main contact) opposite the material point's sliding velocity, on
        the wheel at Q₂. Applied before MuJoCo's a0 (like the elastic flange), so it is part
        of every solve path. Returns the forces (m, 3) world, or None."""
        if sec is None:
            return None
        idx = sec["wheel"]
        prev = self.second_prev[idx]
        if not np.any(prev > 0):
            return np.zeros((idx.size, 3))
        return self._second_friction(self._force_model, d, sec, prev, self._mu_per_wheel()[idx])

    def _mu_per_wheel(self) -> np.ndarray:
        """The vehicle's friction coefficient per wheel (n,), cached on its value (a scalar or
        an array, compared by content: np.broadcast_to costs more than the friction law)."""
        mu = self.vehicle.mu
        key = float(mu) if np.ndim(mu) == 0 else np.asarray(mu, dtype=float).tobytes()
        c = self.__dict__.get("_mu_cache")
        if c is None or c[0] != key:
            arr = np.ascontiguousarray(np.broadcast_to(np.asarray(mu, dtype=float),
                                                       (self.n,)))
            c = self._mu_cache = (key, arr)
        return c[1]

    def _apply_second(self, d: mujoco.MjData, sec: dict | None, lam2: np.ndarray,
                      ft: np.ndarray | None, Ff: np.ndarray, FNf: np.ndarray, wf: np.ndarray):
        """Apply the second contacts' normal forces λ₂ along their normal on the carrier at Q₂
        (as the main contact's); returns the flange records (force (n,3) world with the
        friction, normal force (n,), w (n,)) with the second contacts added."""
        if sec is None:
            return self._second_records(None, None, None, Ff, FNf, wf)
        self._second_normal(self._force_model, d, sec, lam2)
        return self._second_records(sec, lam2, ft, Ff, FNf, wf)

    def _second_records(self, sec: dict | None, lam2, ft, Ff, FNf, wf):
        """The second contacts in the flange records (:mod:`wheelrail_mj.layer.records`);
        keeps λ₂ for the next step's friction."""
        if sec is None:
            self.second_point = np.full((self.n, 3), np.nan)
            if not self.frozen:
                self.second_prev = np.zeros(self.n)
            return Ff, FNf, wf
        Ff, FNf, wf, self.second_point, prev = self._records_stage(
            self.n, sec, lam2, ft, Ff, FNf, wf, not self.frozen, self._no_droll)
        if prev is not None:
            self.second_prev = prev
        return Ff, FNf, wf

    def _check_derail(self, d: mujoco.MjData, gap: np.ndarray, w: np.ndarray) -> None:
        """Derailment (stage 11, :mod:`wheelrail_mj.layer.events`): a released wheel lifted
        beyond LIFT_DERAIL_GAP, or a contact point past the flange tip (flange climb, §1.4.3);
        either ends the run."""
        new = self._derail_events(self._event_model, d.time, self.engaged, gap, w)
        if new:
            self.events += new
            self.stop_requested = True

    def _apply(self, d: mujoco.MjData, pre: StepFrame, lam: np.ndarray, F: np.ndarray) -> None:
        """Normal force on the carrier at Q, creep force and spin moment on the wheel body
        (stage 9, :mod:`wheelrail_mj.layer.forces`)."""
        self._contact_forces(self._force_model, pre, d, lam, F)

    def _apply_flange(self, d: mujoco.MjData, Ff: np.ndarray) -> None:
        """The flange force of the numpy flange law at its point (the compiled flange kernel
        adds its own)."""
        if self._flange_apply is None:
            return
        _forces.flange_numpy(self._force_model, d, *self._flange_apply, Ff)

    def _record(self, pre, lam, F, Ff, FNf, wf, lifting, gap) -> StepContact:
        return _records.step_record(pre, lam, F, Ff, FNf, wf, lifting, gap, self.engaged)

    # ------------------------------------------------------------------ contact mode
    def _contact_geoms(self, m: mujoco.MjModel) -> tuple[int, np.ndarray]:
        if not hasattr(self, "_cgeoms"):
            v = self.vehicle
            self._cgeoms = _contact_mode.contact_geoms(m, v.path, v.names, self.carrier_body,
                                                       self.wheel_body)
        return self._cgeoms

    def _inner_contact_mode(self, m: mujoco.MjModel, d: mujoco.MjData) -> StepContact:
        h = m.opt.timestep
        self._flange_apply = None
        pre = self._prepare(m, d)
        cp = pre.cp
        gap = np.asarray(cp.gap)
        g_world, g_wheel = self._contact_geoms(m)
        cosa = 1.0 / np.sqrt(1.0 + np.asarray(cp.tan_alpha) ** 2)
        sec = self._second_rows(m, d, pre)
        # the second contacts of two-point pairs are injected too (MuJoCo decides whether they
        # carry); only those the candidate rule lets in (the equality mode's rows)
        inj2 = (np.zeros(0, dtype=bool) if sec is None
                else _selection.second_candidates(sec, pre.qvel, self.options.beta, h))
        # The creep forces are implicit: they need the end-of-step velocity, which depends on
        # which contacts carry and how much. MuJoCo's own solve can only say that after the
        # creep forces are known (its pre-creep solve leaves a flange that only the lateral
        # creep pushes against its rail inactive: the creep solve then misses that constraint,
        # 5–13 mm/s of creep velocity on the B4x4 in the 30 m curve). So the creep forces come
        # from the equality mode's joint solve of the same rows (before the contacts are
        # injected), and MuJoCo's solver then finds the normal forces with them present.
        (Ff, FNf, wf), ft2, _maps, (_lam, F_joint, active, _lam2, act2) = self._joint_solve(
            m, d, pre, sec, h)
        self.engaged = active
        first = _contact_mode.inject_contacts(m, d, pre, sec, inj2, gap * cosa, g_world,
                                              g_wheel, h)
        _contact_mode.frame_rate_aref(d, pre, first, sec, inj2, self._straight)
        F = self._contact_mode_creep(m, d, pre, sec, inj2, first, active, act2, F_joint, h)
        self._apply(d, pre, np.zeros(self.n), F)  # stage 9: F only (MuJoCo's own normals)
        N_now = np.zeros(self.n)  # MuJoCo's normal forces are read after mj_step2 (step)
        self._contact_first = first
        # the second contacts' records are completed after mj_step2 (step), with MuJoCo's
        # normal forces of the final solve, like the main contacts'
        self._contact_second = (sec, inj2, ft2, (Ff, FNf, wf))
        self._contact_jump_pre = pre  # the jump tracking needs MuJoCo's normal forces (step)
        # the normal force is MuJoCo's solution with the creep forces present: read after step2
        return self._record(pre, N_now, F, Ff, FNf, wf, np.zeros(self.n, dtype=bool), gap)

    def _contact_mode_creep(self, m: mujoco.MjModel, d: mujoco.MjData, pre: StepFrame,
                            sec: dict | None, inj2: np.ndarray, first: int,
                            active: np.ndarray, act2: np.ndarray, F_joint: np.ndarray,
                            h: float) -> np.ndarray:
        """The contact normal mode's creep forces F (n, 3) of its final contact set (stages
        7–8 again, with the contacts injected from MuJoCo's contact ``first`` on).

        Where MuJoCo's own pre-creep solve has the same contacts carrying as the joint solve,
        its rows in H predict its own final solve exactly: the creep comes from that (a
        contact jump then resolves as MuJoCo resolves it; the joint solve's hard rows differ
        there by Euler's damping map, 3 % of the lateral motion at 0.3 v_c). Where the sets
        differ (a flange only the creep presses), the joint solve's creep forces ``F_joint``
        are used."""
        a0, H, P = self._a0_and_maps(m, d, h, injected_from=first)
        N_all = self._contact_normal_forces(d, first)
        joint = active if sec is None else np.concatenate([active, act2[inj2]])
        if np.array_equal(N_all > 0, joint):
            _l, F, _ = self._solve_system(pre, a0, H, P, h, np.zeros(self.n, dtype=bool),
                                          pre.qvel, fixed_normal=np.maximum(N_all[: self.n],
                                                                               1e-9))
            return F
        return F_joint

    @staticmethod
    def _contact_normal_forces(d: mujoco.MjData, first: int) -> np.ndarray:
        return _contact_mode.contact_normal_forces(d, first)


def armature_free_tolerance(m: mujoco.MjModel) -> float:
    """MuJoCo's solver tolerance with its scale taken from the inertia without armature.

    Newton/CG stop when the cost improvement or gradient, scaled by 1 / (meaninertia · nv),
    falls below ``opt.tolerance``. A kinematic driver's armature (1e12 on the driven frame of
    models/wheelset/wheelset_suspended.xml: meaninertia 3.75e11 instead of ~435 kg) makes
    that scale ~1e-9 of the wheelset's, and Newton then stops at 0 iterations (measured: 270
    of 2000 steps at 60 m/s), leaving the contact mode's normal forces at the warm start
    (scatter 0.32 instead of 0.015, mean ΣN 2.9 % high) and this layer's H (step 3) off its
    active set. The returned tolerance, ``opt.tolerance × meaninertia_free / meaninertia``
    (``meaninertia_free = meaninertia − mean(dof_armature)``, the exact armature part of the
    mean diagonal of M at qpos0), restores the intended relative accuracy; Newton then takes 1
    to 2 iterations. Unchanged (``opt.tolerance``) for models without armature.
    """
    tol = float(m.opt.tolerance)
    mi = float(m.stat.meaninertia)
    free = mi - float(np.mean(m.dof_armature)) if m.nv else mi
    if not (mi > 0 and free > 0) or free >= mi:
        return tol
    return tol * free / mi




def _combined_shear(E_w, nu_w, E_r, nu_r) -> np.ndarray:
    """Combined shear modulus of wheel and rail, G = 2 / (1/G_w + 1/G_r), G = E / (2(1+ν))."""
    Gw = np.asarray(E_w, dtype=float) / (2.0 * (1.0 + np.asarray(nu_w, dtype=float)))
    Gr = E_r / (2.0 * (1.0 + nu_r))
    return 2.0 / (1.0 / Gw + 1.0 / Gr)


def _flange_w(wheel: Any, side_sign: float) -> float:
    """The fixed flange position of a wheel annotation as w along X2 (NaN: use the search).

    The annotation gives the field-side-positive s (negative); w = s on a left wheel, −s on a
    right wheel (docs/conventions.md)."""
    s = getattr(wheel, "flange_s", getattr(wheel, "flange", None))
    if s is None or not np.isfinite(s):
        return np.nan
    return float(s) if side_sign > 0 else -float(s)


def _flange_tip(wheel: Any) -> float | None:
    """s of the wheel's flange tip (field-side-positive, negative), None if unknown/no flange."""
    prof = getattr(wheel, "profile", None)
    t = getattr(prof, "flange_tip_s", None)
    if t is None or not np.isfinite(t):
        return None
    return float(t)


def _scalar_if_uniform(x: Any) -> Any:
    """A float where every wheel has the same value, else the (n,) per-wheel array."""
    a = np.atleast_1d(np.asarray(x, dtype=float))
    return float(a[0]) if np.all(a == a[0]) else a


def _combined_material(E_w: Any, nu_w: Any, E_r: float, nu_r: float) -> tuple[Any, Any]:
    """Combined shear modulus G [Pa] and Poisson ratio ν of each wheel with its rail, as
    Kalker's coefficients (1.30) take them: floats where all wheels share one material, else
    (n,) per-wheel arrays (wheels of different E or ν each get their own)."""
    E_a = np.atleast_1d(np.asarray(E_w, dtype=float))
    nu_a = np.atleast_1d(np.asarray(nu_w, dtype=float))
    if np.all(E_a == E_a[0]) and np.all(nu_a == nu_a[0]):
        return (float(np.mean(_combined_shear(E_w, nu_w, E_r, nu_r))),
                float(0.5 * (np.mean(nu_w) + nu_r)))
    n = max(E_a.shape[0], nu_a.shape[0])
    E_a, nu_a = np.broadcast_to(E_a, (n,)), np.broadcast_to(nu_a, (n,))
    return _combined_shear(E_a, nu_a, E_r, nu_r), 0.5 * (nu_a + nu_r)
