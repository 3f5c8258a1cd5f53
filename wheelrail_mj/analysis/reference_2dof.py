"""The classical two-degree-of-freedom wheelset (lateral y, yaw ψ), an independent reference.

Linear equations (Wickens, *Fundamentals of Rail Vehicle Dynamics*, 2003, ch. 2; Garg &
Dukkipati 1984, ch. 5), per wheel creep coefficients f11, f22 (Kalker, 1.30), conicity λ, half
contact distance e, nominal radius r0, lateral and yaw suspension stiffness ky, kψ to a frame
moving at speed V, no spin creep and no gravitational stiffness:

    m ÿ + 2 f22 (ẏ / V − ψ) + ky y = 0
    I ψ̈ + 2 f11 e (e ψ̇ / V + λ y / r0) + kψ ψ = 0

The nonlinear version replaces λ y by Δr(y)/2 (the rolling-radius difference of the kinematic
analysis, wheelrail_mj.wheelset) and saturates the creep forces with a secant factor ε of the
combined force (``saturation(F_lin, μN)``, e.g. the cubic Shen–Hedrick–Elkins law), integrated by
``scipy.integrate.solve_ivp``.

Large-creep limit of the linear critical speed (f11, f22 → ∞):
``V² = (r0 e / λ) (kψ + e² ky) / (I + m e²)`` (tests/reference/README.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq


@dataclass(frozen=True)
class Wheelset2Dof:
    """Parameters (SI): m [kg], I [kg m²] yaw, r0, e [m], lam [-], f11, f22 [N] per wheel,
    ky [N/m], kpsi [N m/rad]."""

    m: float
    I: float
    r0: float
    e: float
    lam: float
    f11: float
    f22: float
    ky: float
    kpsi: float

    def matrix(self, V: float) -> np.ndarray:
        """State matrix of x = (y, ψ, ẏ, ψ̇)."""
        m, I, e, r0 = self.m, self.I, self.e, self.r0
        A = np.zeros((4, 4))
        A[0, 2] = A[1, 3] = 1.0
        A[2] = [-self.ky / m, 2 * self.f22 / m, -2 * self.f22 / (m * V), 0.0]
        A[3] = [-2 * self.f11 * e * self.lam / (r0 * I), -self.kpsi / I, 0.0,
                -2 * self.f11 * e * e / (V * I)]
        return A

    def eigenvalues(self, V: float) -> np.ndarray:
        return np.linalg.eigvals(self.matrix(V))

    def critical_speed(self, v_lo: float, v_hi: float) -> float:
        return float(brentq(lambda v: self.eigenvalues(v).real.max(), v_lo, v_hi, xtol=1e-6))

    def large_creep_critical_speed(self) -> float:
        return float(np.sqrt(self.r0 * self.e / self.lam * (self.kpsi + self.e ** 2 * self.ky)
                             / (self.I + self.m * self.e ** 2)))

    def simulate(self, V: float, y0: float, duration: float, *,
                 tables: WheelsetTables | None = None,
                 delta_r: Callable[[np.ndarray], np.ndarray] | None = None,
                 saturation: Callable[[np.ndarray, float], np.ndarray] | None = None,
                 normal_force: float = 0.0, mu: float = 0.0, max_step: float = 2e-3,
                 rtol: float = 1e-8, roll_inertia: float | None = None):
        """Nonlinear time history (``solve_ivp``, RK45) from y(0) = y0 [m], at rest otherwise.

        Per wheel (left L at +e, right R at −e; y positive to the left, conventions.md) with the
        axle spinning at V / r̄ (its spin follows the mean rolling radius within ~5 ms, so the
        longitudinal creepages are antisymmetric), the creepages (1.27–1.29) of a wheel rolling
        on a contact of angle γ and radius r are

            ξx = ∓ e ψ̇ / V − (r_L − r_R) / (r_L + r_R),   ξy = ẏ / V − ψ,
            ξsp = ψ̇ / V ∓ sin γ / r0     (upper sign: left wheel),

        the creep forces Kalker's linear law (1.30), Fx = −k11 ξx, Fy = −k22 ξy − k23 ξsp, and the
        normal forces of the two wheels add the lateral *gravitational stiffness*
        −Q (tan γ_L − tan γ_R) (Q the vertical wheel load; the normals lean by γ toward the
        track centre). With ``tables`` (:func:`wheelset_tables`) r_L − r_R, γ_L, γ_R and the
        Kalker coefficients of each wheel follow the contact point with y (the same profile
        pair and Hertz ellipses as the MuJoCo model); without, Δr = ``delta_r(y)`` (default
        2 λ y), γ = 0 and the constant f11, f22 of the dataclass (the classical 2-DOF model).
        ``roll_inertia`` [kg m²] (with ``tables``): the wheelset's roll φ(y) and height z(y)
        follow y kinematically (both wheels on their rails): y is then a constrained coordinate
        with the mass m + I_x φ'² + m z'², the lateral velocity of each contact point is
        (1 + r0 φ') ẏ (the creepage ξy and the creep force's generalised force both carry that
        lever) and the normal forces, doing no work along the constraint, are replaced by the
        potential 2 Q z(y) (gravitational stiffness −2 Q z').
        ``saturation(F_lin, μN)`` optionally scales each wheel's creep force by a secant factor.

        Returns the solve_ivp solution (t, y rows: y, ψ, ẏ, ψ̇).
        """
        m, I, e, r0 = self.m, self.I, self.e, self.r0
        dr = delta_r or (lambda y: 2 * self.lam * y)
        Q = tables.wheel_load if tables is not None else 0.0

        def rhs(t, x):
            y, psi, yd, psid = x
            m_eff, lever = m, np.ones(2)
            if tables is not None:
                d_r, tgl, tgr, sgl, sgr, kl, kr = tables.at(y)
                k11 = np.array([kl[0], kr[0]])
                k22 = np.array([kl[1], kr[1]])
                k23 = np.array([kl[2], kr[2]])
                f_grav = -Q * (tgl - tgr)
                sin_g = np.array([sgl, -sgr])  # sin α of the left and right contacts
                if roll_inertia is not None:
                    dphi, dz = tables.slopes(y)
                    m_eff = m + roll_inertia * dphi * dphi + m * dz * dz
                    lever = 1.0 + r0 * dphi * np.ones(2)
                    f_grav = -2 * Q * dz
            else:
                d_r = float(dr(np.asarray(y)))
                k11 = np.full(2, self.f11)
                k22 = np.full(2, self.f22)
                k23 = np.zeros(2)
                f_grav = 0.0
                sin_g = np.zeros(2)
            sign = np.array([1.0, -1.0])
            xi_x = -sign * e * psid / V - sign * d_r / (2 * r0)
            xi_y = lever * yd / V - psi
            xi_sp = psid / V - sin_g / r0
            fx = -k11 * xi_x
            fy = -k22 * xi_y - k23 * xi_sp
            if saturation is not None:
                flin = np.sqrt(fx * fx + fy * fy)
                eps = saturation(flin, mu * normal_force)
                fx, fy = eps * fx, eps * fy
            ydd = ((lever * fy).sum() + f_grav - self.ky * y) / m_eff
            psidd = (-e * (fx[0] - fx[1]) - self.kpsi * psi) / I
            return [yd, psid, ydd, psidd]

        return solve_ivp(rhs, (0.0, duration), [y0, 0.0, 0.0, 0.0], max_step=max_step,
                         rtol=rtol, atol=1e-11)


@dataclass(frozen=True)
class WheelsetTables:
    """Contact quantities of a rigid wheelset vs its lateral position (y positive left, [m]),
    from the kinematic analysis (§1.2.1, :func:`wheelrail_mj.wheelset.solve_wheelset`) of a
    profile pair, for :meth:`Wheelset2Dof.simulate`.

    y : (k,) [m]; delta_r : (k,) r_L − r_R [m]; tan_gamma, sin_gamma : (k, 2) of the left and
    right contact angles γ (conventions.md: positive pushing the wheel toward the track
    centre); kalker : (k, 2, 3) k11, k22 [N], k23 [N m] per wheel (1.30, Hertz at
    ``wheel_load``); wheel_load : [N] vertical load per wheel.
    """

    y: np.ndarray
    delta_r: np.ndarray
    tan_gamma: np.ndarray
    sin_gamma: np.ndarray
    kalker: np.ndarray
    wheel_load: float
    roll: np.ndarray | None = None
    z: np.ndarray | None = None

    def slopes(self, y: float) -> tuple[float, float]:
        """dφ/dy [rad/m] and dz/dy [-] at y (central differences of the table)."""
        i = int(np.clip(np.searchsorted(self.y, y), 1, self.y.size - 1))
        dy = self.y[i] - self.y[i - 1]
        return ((self.roll[i] - self.roll[i - 1]) / dy, (self.z[i] - self.z[i - 1]) / dy)

    def at(self, y: float):
        """(Δr, tan γ_L, tan γ_R, sin γ_L, sin γ_R, (k11, k22, k23)_L, (…)_R) at y, linear
        interpolation (the tables are fine: a contact jump spans one interval)."""
        yy = self.y
        i = int(np.clip(np.searchsorted(yy, y), 1, yy.size - 1))
        w = float(np.clip((y - yy[i - 1]) / (yy[i] - yy[i - 1]), 0.0, 1.0))
        tg = (1 - w) * self.tan_gamma[i - 1] + w * self.tan_gamma[i]
        sg = (1 - w) * self.sin_gamma[i - 1] + w * self.sin_gamma[i]
        k = (1 - w) * self.kalker[i - 1] + w * self.kalker[i]
        dr = (1 - w) * self.delta_r[i - 1] + w * self.delta_r[i]
        return [float(dr), tg[0], tg[1], sg[0], sg[1], k[0], k[1]]


def wheelset_tables(setup, y: np.ndarray, wheel_load: float, *, E: float = 2.1e11,
                    nu: float = 0.3, kalker_load: bool = True) -> WheelsetTables:
    """Tabulate :class:`WheelsetTables` for ``setup`` (:func:`wheelrail_mj.wheelset.
    wheelset_setup`) at track lateral positions ``y`` (positive left, increasing) [m].

    The Hertz ellipse (§1.3.2) of each contact uses its curvatures and the normal force
    ``wheel_load / cos γ``; Kalker's k11, k22, k23 (1.30) are those of
    :func:`wheelrail_mj.mechanics.creep_forces` with the linear law, i.e. exactly what the
    MuJoCo layer uses for the same contact. ``kalker_load=False`` keeps them at their y = 0
    values (the classical constant-coefficient model).
    """
    from wheelrail_mj.mechanics import creep_forces, hertz_contact
    from wheelrail_mj.wheelset import solve_wheelset

    y = np.asarray(y, dtype=float)
    sol = solve_wheelset(setup, y)
    if not sol.converged.all():
        bad = y[~sol.converged]
        raise ValueError(f"wheelset_tables: no two-wheel contact at y = {bad[:3]} m; reduce the "
                         "range of y")
    cp = sol.contact
    k = y.size
    r = cp.rolling_radius.reshape(k, 2)
    gam = cp.contact_angle.reshape(k, 2)
    N = wheel_load / np.cos(gam.ravel())
    hz = hertz_contact(N, cp.curvature_wheel_rolling, cp.curvature_wheel_lateral,
                       cp.curvature_rail_lateral, E_wheel=E, nu_wheel=nu, E_rail=E, nu_rail=nu)
    z = np.zeros(2 * k)
    G = E / (2 * (1 + nu))
    cf = creep_forces(z, z, z, N, hz.a, hz.b, G=G, nu=nu, mu=1.0, law="linear")
    kal = np.stack([cf.k11, cf.k22, cf.k23], axis=1).reshape(k, 2, 3)
    if not kalker_load:
        kal = np.broadcast_to(kal[np.argmin(np.abs(y))], kal.shape).copy()
    return WheelsetTables(y=y, delta_r=r[:, 0] - r[:, 1], tan_gamma=np.tan(gam),
                          sin_gamma=np.sin(gam), kalker=kal, wheel_load=float(wheel_load),
                          roll=np.asarray(sol.roll), z=np.asarray(sol.z))
