"""Flange contact against an elastically restrained rail (seed §1.4.3), batched over contacts.

The flange contact is not a constraint: the wheel may "penetrate" the rail by δ, which stands
for the lateral deflection of the elastically restrained rail (stiffness k, damping c, model
parameters). Normal force on the wheel, along the unit normal n (from the rail into the wheel):

    FN = max(0, k δ + c δ̇)   for δ > 0,   FN = 0 otherwise,

no tension and no pull while separating fast (k δ + c δ̇ < 0 gives 0). The tangent force is dry
friction opposite to the tangential part of the material-point velocity v_t = v - (v·n) n,

    FT = -μ FN v_t / sqrt(|v_t|² + v_reg²),

regularised near zero slip so that it is continuous (|FT| = μ FN for |v_t| ≫ v_reg). In the
flange the slip is large and has a large vertical component (the flange slides down or up the
rail corner), so FT loads or unloads the wheel vertically: this is the effect that makes flange
climbing possible. Forces are returned in the track frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Default slip-velocity regularisation [m/s] of the flange friction.
V_SLIP_REG = 0.01
#: Floor of the vertical wheel load [N] in Y/Q (a lifted wheel gives a large, finite ratio).
Q_FLOOR = 1.0


@dataclass(frozen=True)
class FlangeForce:
    """Flange forces of n contacts, on the wheel, track frame.

    Attributes
    ----------
    force : (n, 3) total force FN n + FT [N].
    normal_force : (n,) FN ≥ 0 [N].
    tangent_force : (n, 3) friction force FT [N], ⟂ n.
    """

    force: np.ndarray
    normal_force: np.ndarray
    tangent_force: np.ndarray


def flange_force(
    penetration: np.ndarray,
    penetration_rate: np.ndarray,
    normal: np.ndarray,
    v_material: np.ndarray,
    *,
    k_rail: float,
    c_rail: float,
    mu: np.ndarray | float,
    v_slip_reg: float = V_SLIP_REG,
) -> FlangeForce:
    """Flange contact force (§1.4.3).

    Parameters
    ----------
    penetration : (n,) δ [m], > 0 when the flange presses into the (deflected) rail.
    penetration_rate : (n,) dδ/dt [m/s].
    normal : (n, 3) unit normal n on the wheel, from the rail into the wheel, track frame.
    v_material : (n, 3) velocity of the wheel's material point at the flange contact [m/s].
    k_rail : lateral rail stiffness k [N/m], ≥ 0.
    c_rail : rail damping c [N s/m], ≥ 0.
    mu : friction coefficient, scalar or (n,).
    v_slip_reg : slip regularisation v_reg [m/s], > 0.

    Returns
    -------
    FlangeForce.

    Raises
    ------
    ValueError
        NaN/inf input, negative k, c or μ, v_slip_reg ≤ 0.
    """
    d = np.asarray(penetration, dtype=float)
    dd = np.asarray(penetration_rate, dtype=float)
    n = np.asarray(normal, dtype=float)
    v = np.asarray(v_material, dtype=float)
    mu = np.asarray(mu, dtype=float)
    for name, x in (("penetration", d), ("penetration_rate", dd), ("normal", n),
                    ("v_material", v), ("mu", mu)):
        if not np.isfinite(x).all():
            raise ValueError(f"flange_force: argument {name!r} contains NaN or inf")
    for name, val in (("k_rail", k_rail), ("c_rail", c_rail)):
        if not (np.isfinite(val) and val >= 0.0):
            raise ValueError(f"flange_force: {name} must be finite and ≥ 0, got {val!r}")
    if not v_slip_reg > 0.0:
        raise ValueError(f"flange_force: v_slip_reg must be > 0 [m/s], got {v_slip_reg!r}")
    if (mu < 0.0).any():
        raise ValueError("flange_force: friction coefficient 'mu' must be ≥ 0")
    fn = np.where(d > 0.0, np.maximum(k_rail * d + c_rail * dd, 0.0), 0.0)
    ft = dry_friction(v, n, fn, mu, v_slip_reg)
    return FlangeForce(force=fn[:, None] * n + ft, normal_force=fn, tangent_force=ft)


def dry_friction(v_material: np.ndarray, normal: np.ndarray, normal_force: np.ndarray,
                 mu: np.ndarray | float, v_slip_reg: float = V_SLIP_REG) -> np.ndarray:
    """The flange contact's tangent force of §1.4.3, FT = −μ FN v_t / sqrt(|v_t|² + v_reg²).

    v_material (m, 3) [m/s], normal (m, 3) unit, normal_force (m,) [N] ≥ 0, mu scalar or (m,);
    returns (m, 3) [N] (no input checks: :func:`flange_force` and the solver check theirs)."""
    v, n = v_material, normal
    vn = v[:, 0] * n[:, 0] + v[:, 1] * n[:, 1] + v[:, 2] * n[:, 2]
    vt = v - vn[:, None] * n
    vt2 = vt[:, 0] ** 2 + vt[:, 1] ** 2 + vt[:, 2] ** 2
    scale = -np.asarray(mu) * normal_force / np.sqrt(vt2 + v_slip_reg * v_slip_reg)
    return scale[:, None] * vt


def y_over_q(lateral_force: np.ndarray, vertical_force: np.ndarray) -> np.ndarray:
    """Y/Q ratio of each wheel (docs/conventions.md for the sign of Y).

    Parameters
    ----------
    lateral_force : (n,) Y [N], sum over the wheel's contacts, toward the track centre positive.
    vertical_force : (n,) Q [N], the vertical wheel load.

    Returns
    -------
    (n,) Y / max(Q, Q_FLOOR): finite also for a lifted wheel (Q ≤ 0), where it is large when Y
    is not zero and 0 when Y is.
    """
    y = np.asarray(lateral_force, dtype=float)
    q = np.asarray(vertical_force, dtype=float)
    if not (np.isfinite(y).all() and np.isfinite(q).all()):
        raise ValueError("y_over_q: 'lateral_force' and 'vertical_force' must be finite")
    return y / np.maximum(q, Q_FLOOR)
