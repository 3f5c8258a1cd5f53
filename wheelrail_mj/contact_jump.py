"""Contact jumps in time: the kick correction of a single contact point that jumps within a step.

On profiled wheels the least-gap point of §1.2.1 jumps across the profile where two gap minima
exchange order (S1002/UIC60 1:40: w jumps by ~10 mm at |y| ≈ 0.2 mm and ≈ 5 mm). The contact
forces are functions of the contact point — the rolling radius, contact angle, the Hertz
ellipse and the creepages (1.27–1.29) — so they jump with it, by several kN of longitudinal
creep force on the suspended S1002 wheelset (the rolling radius jumps by ~0.1–0.2 mm).

MuJoCo's semi-implicit Euler is a leapfrog: the force evaluated at the positions q_n is a kick
h F(q_n) that stands for ∫ F dt over [t_n − h/2, t_n + h/2]. A jump at t* = t_n + φ h inside
[t_n, t_{n+1}] is seen at q_{n+1} first; the kicks at t_n and t_{n+1} then miss the exact
integral of the force by (1/2 − φ) h ΔF together (ΔF = F_new − F_old: for φ < 1/2 the kick
at t_n should have carried part of F_new, for φ > 1/2 the kick at t_{n+1} part of F_old),
a first-order impulse error whose sign depends on where the jump falls in its step: the
limit cycle then locks its period to a whole number of steps (the module docstring of
:mod:`wheelrail_mj.solver`, "Creep in time").

The correction adds that missing impulse, (1/2 − φ) h ΔW of the wheel's contact wrench W (for
the implicit creep forces, the jump of their forcing at one velocity: :func:`kick_correction`), in
the step after the jump is seen (when W_new is known: the creep forces are implicit, solved
with the step). The impulse is then exact to first order and only displaced by one step: an
O(h²) error per jump instead of O(h). φ comes from the two gap minima's gap difference,
linear between the steps (q moves on a straight line within a step): with d_n ≥ 0 the new
point's gap above the old one's at step n and d_{n+1} ≥ 0 the old point's gap above the new
one's at step n + 1, φ = d_n / (d_n + d_{n+1}).

Only jumps of a single contact point are corrected: a wheel whose two minima are both held
(:mod:`wheelrail_mj.second_contact`) moves its load between two constraint rows, continuous.

Where it applies: the jumping wheel's creep rows are trapezoidal (θ = 1/2) on both sides of the
jump (:data:`wheelrail_mj.solver.JUMP_CORRECTION_MAX_STIFFNESS`); the correction is derived for
one θ, and where creep_theta's stiff-mode guard changes θ with the contact (the two minima's
Hertz ellipses differ: h/τ = 1.7 and 3.0 at 30 m/s, 1 ms) it was measured worse than none with
the earlier guard θ = 1 − 1/x (x > 2), the reason the guard now starts at x = 4
(:data:`wheelrail_mj.solver.CREEP_THETA_GUARD`). Measurements: :mod:`wheelrail_mj.solver`,
"Creep in time".
"""

from __future__ import annotations

import numpy as np

# A main contact point that moves by more than this on the wheel profile [m] in one step has
# jumped to another gap minimum: the smooth motion of the point is dw/dy · Δy per step, ≲ 1 mm
# at 1 ms on S1002 (dw/dy ≲ 20 next to a jump, Δy ≲ 50 µm per step of a hunting cycle), while
# the S1002/UIC60 jumps are ~10 mm (the second-contact module's zone size, 3 mm, in between).
JUMP_MIN_DW = 3e-3
# The other minimum is the same one as the step before when its w is within this [m] of it.
SAME_MINIMUM_DW = 2e-3


def jump_phase(w_prev: np.ndarray, cand_w_prev: np.ndarray, cand_gap_prev: np.ndarray,
               w_now: np.ndarray, cand_w_now: np.ndarray, cand_gap_now: np.ndarray,
               held: np.ndarray | None = None) -> np.ndarray:
    """Where in the step each wheel's single contact point jumped, as a fraction φ ∈ [0, 1].

    Parameters
    ----------
    w_prev, w_now : (n,) [m]                 main contact's w at steps n and n + 1
    cand_w_prev, cand_w_now : (n, K) [m]     gap minima's w (column 0 the contact), NaN-padded
    cand_gap_prev, cand_gap_now : (n, K) [m] their gaps h1 (1.4)
    held : (n,) bool or None                 wheels with both minima held as rows (no jump)

    Returns
    -------
    phi : (n,) NaN where the point did not jump (or a minimum is not found at both steps)
    """
    jumped = np.abs(w_now - w_prev) > JUMP_MIN_DW
    if held is not None:
        jumped &= ~held
    phi = np.full(w_now.shape, np.nan)
    if not jumped.any():
        return phi
    idx = np.flatnonzero(jumped)
    # the new point among last step's minima, the old point among this step's
    d_prev = _gap_above(cand_w_prev[idx], cand_gap_prev[idx], w_now[idx])
    d_now = _gap_above(cand_w_now[idx], cand_gap_now[idx], w_prev[idx])
    total = d_prev + d_now
    ok = np.isfinite(total) & (total > 0.0)
    phi[idx[ok]] = np.clip(d_prev[ok] / total[ok], 0.0, 1.0)
    return phi


def _gap_above(cand_w: np.ndarray, cand_gap: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Gap of the minimum at w (within SAME_MINIMUM_DW) above the least gap (column 0);
    NaN where there is no such minimum. (m, K) arrays, (m,) w."""
    dist = np.abs(cand_w - w[:, None])
    dist = np.where(np.isfinite(dist), dist, np.inf)
    k = np.argmin(dist, axis=1)
    rows = np.arange(w.size)
    above = cand_gap[rows, k] - cand_gap[:, 0]
    return np.where(dist[rows, k] <= SAME_MINIMUM_DW, np.maximum(above, 0.0), np.nan)


def contact_wrenches(normal_force: np.ndarray, creep_force: np.ndarray, normal: np.ndarray,
                     T: np.ndarray, Q: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The main contact's normal and creep wrenches on its wheel, about the wheel's centre of
    mass, world axes.

    Parameters
    ----------
    normal_force : (n,) [N]     λ
    creep_force : (n, 3)        Fx, Fy [N] along T1, T2 and the spin moment Mz [N m] about T3
    normal : (n, 3)             rail normal R3 (world), the direction of λ on the wheel
    T : (n, 3, 3)               rows T1, T2, T3 (world)
    Q : (n, 3) [m]              contact point (world)
    centre : (n, 3) [m]         the wheel body's centre of mass (world)

    Returns
    -------
    (2, n, 6): [normal, creep], each force [N] and moment [N m]
    """
    out = np.empty((2, normal_force.shape[0], 6))
    out[0, :, :3] = normal_force[:, None] * normal
    out[1, :, :3] = creep_force[:, 0:1] * T[:, 0] + creep_force[:, 1:2] * T[:, 1]
    r = Q - centre
    F = out[:, :, :3]
    out[:, :, 3] = r[:, 1] * F[..., 2] - r[:, 2] * F[..., 1]
    out[:, :, 4] = r[:, 2] * F[..., 0] - r[:, 0] * F[..., 2]
    out[:, :, 5] = r[:, 0] * F[..., 1] - r[:, 1] * F[..., 0]
    out[1, :, 3:] += creep_force[:, 2:3] * T[:, 2]
    return out


def kick_correction(phi: np.ndarray, theta: np.ndarray, normal_jump: np.ndarray,
                    creep_forcing_jump: np.ndarray) -> np.ndarray | None:
    """The force (n, 6) that, applied for one step, adds the impulse the steps around each
    wheel's contact jump missed; None when no wheel jumped (φ all NaN).

    The normal force, a force of the positions, missed (1/2 − φ) h ΔW (module docstring). A
    creep force F = −E J_t (θ v⁺ + (1 − θ) v) relaxes the creep velocity: where the contact
    jumps, its rows J_t (rolling radius, contact angle, point) and gains E = ε C / V (the
    Hertz ellipse of the other minimum) jump, and so does the forcing −E J_t v at a given
    velocity v; the θ-method's response to that is the exact one displaced by (φ − θ) h in the
    long run, whatever the mode's stiffness h/τ (for v̇ = −a (v − u) with u jumping by Δu at
    t_n + φ h, the sum of the steps' velocity deficits is −Δu (1/(a h) − (1 − θ)) against the
    exact −Δu (1/(a h) − (1 − φ))): the creep part takes (θ − φ) h of its forcing jump.

    Parameters
    ----------
    phi : (n,)                      jump_phase, NaN where no jump
    theta : (n,)                    θ of each wheel's creep rows (solver.creep_theta)
    normal_jump : (n, 6)            ΔW of the normal force (contact_wrenches [0]: after − before)
    creep_forcing_jump : (n, 6)     the wrench of −E J_t v of the new contact minus the old
                                    one's, at one velocity v (contact_wrenches [1])
    """
    jumped = np.isfinite(phi)
    if not jumped.any():
        return None
    p = np.where(jumped, phi, 0.0)
    cn = np.where(jumped, 0.5 - p, 0.0)
    cc = np.where(jumped, theta - p, 0.0)
    return cn[:, None] * normal_jump + cc[:, None] * creep_forcing_jump
