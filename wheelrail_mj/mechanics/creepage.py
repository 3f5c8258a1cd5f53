"""Creepages of a rolling wheel, seed (1.27)-(1.29), batched over contacts.

With ``v_Q`` the velocity of the wheel's **material** point at the contact point Q, ``ω`` the
wheel's angular velocity and ``V = ẋ·R1`` the forward speed of the wheel centre
(docs/conventions.md):

* ``ξx = v_Q·T1 / V``   (1.27), dimensionless,
* ``ξy = v_Q·T2 / V``   (1.28), dimensionless,
* ``ξsp = ω·T3 / V``    (1.29), [1/m].

Regularisation at standstill
----------------------------
The seed divides by ``V``, which vanishes when a vehicle starts from rest. Here the denominator is
the regularised speed ``Ṽ = sqrt(V² + v_min²)`` (always ≥ v_min > 0): at service speeds
(V ≫ v_min) the creepages equal the seed's to a relative ``v_min²/(2V²)`` (2e-5 at 10 m/s with the
default v_min = 0.05 m/s); at V → 0 they stay finite, so the Kalker law becomes a viscous
damper ``F = -k·v_slip/v_min`` that the saturation laws cap at μN. Using ``|V|`` (not the signed
V) makes the longitudinal and lateral creep forces oppose the slip also when running backwards;
the spin-lateral coupling terms (k23) of the Kalker law assume rolling toward +T1.
"""

from __future__ import annotations

import numpy as np

from wheelrail_mj.kernels import resolve_backend
from wheelrail_mj.mechanics.contact_types import V_MIN, Creepages


def _check_finite(name: str, x: np.ndarray) -> None:
    if not np.isfinite(x).all():
        raise ValueError(
            f"creepages: argument {name!r} contains NaN or inf; the contact kinematics upstream "
            "must be finite (check the wheel state and the contact geometry)"
        )


def creepages(
    v_material: np.ndarray,
    omega: np.ndarray,
    T: np.ndarray,
    v_forward: np.ndarray,
    *,
    v_min: float = V_MIN,
    backend: str | None = None,
) -> Creepages:
    """Creepages (1.27)-(1.29) of n contacts.

    Parameters
    ----------
    v_material : (n, 3) velocity of the wheel's material point at Q, track frame [m/s].
    omega : (n, 3) angular velocity of the (material) wheel, track frame [rad/s].
    T : (n, 3, 3) contact frames; rows ``T[:, 0]``, ``T[:, 1]``, ``T[:, 2]`` are T1, T2, T3
        expressed in the track frame (docs/conventions.md).
    v_forward : (n,) forward speed ``V = ẋ·R1`` of the wheel centre [m/s].
    v_min : regularisation speed [m/s], > 0; denominator ``sqrt(V² + v_min²)``.
    backend : ``"numba"`` / ``"numpy"`` (None: the package default, wheelrail_mj.kernels).

    Returns
    -------
    Creepages with (n,) arrays.

    Raises
    ------
    ValueError
        if any input is NaN/inf or v_min ≤ 0.
    """
    if not v_min > 0.0:
        raise ValueError(f"creepages: v_min must be > 0 (got {v_min!r})")
    if resolve_backend(backend) == "numba":
        from wheelrail_mj.kernels.mechanics_twins import creepages_numba

        cr = creepages_numba(v_material, omega, T, v_forward, v_min)
        if cr is not None:
            return cr  # else: non-finite input, the reference below names it
    v = np.asarray(v_material, dtype=float)
    w = np.asarray(omega, dtype=float)
    t = np.asarray(T, dtype=float)
    vf = np.asarray(v_forward, dtype=float)
    if not v_min > 0.0:
        raise ValueError(f"creepages: v_min must be > 0 (got {v_min!r})")
    for name, x in (("v_material", v), ("omega", w), ("T", t), ("v_forward", vf)):
        _check_finite(name, x)
    # written-out dot products: cheaper than einsum on a dozen contacts
    vx = v[:, 0] * t[:, 0, 0] + v[:, 1] * t[:, 0, 1] + v[:, 2] * t[:, 0, 2]
    vy = v[:, 0] * t[:, 1, 0] + v[:, 1] * t[:, 1, 1] + v[:, 2] * t[:, 1, 2]
    wz = w[:, 0] * t[:, 2, 0] + w[:, 1] * t[:, 2, 1] + w[:, 2] * t[:, 2, 2]
    speed = np.sqrt(vf * vf + v_min * v_min)
    inv = 1.0 / speed
    return Creepages(xi_x=vx * inv, xi_y=vy * inv, xi_sp=wz * inv, speed=speed)
