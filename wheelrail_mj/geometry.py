"""Single-wheel contact geometry of Samin & Fisette §1.2.1, batched over wheels.

Frames and signs follow ``docs/conventions.md``: ``RG`` rows are the frozen-wheel axes X1, X2,
X3 in the track frame {I}; the wheel profile is ``ρ(w) = −r(w)`` so that ``GQ = [S]ᵀ(0, w, ρ)``
(1.3) is below G for ϑ = 0; the rail is the cylinder ``u3 = μ(u2)`` along I1.

The search (§1.2.1, p. 7). For a circle ``w`` of the wheel profile:

1. ϑ from (1.9), ``RG31 cos ϑ + RG11 sin ϑ = RG21 tan β``, the root with cos ϑ > 0;
2. the wheel-normal slope ``tan α_w`` from (1.10) and the rail slope ``μ'(u2)`` (1.8) at the
   lateral coordinate ``u2`` of Q;
3. ``f(w) = tan α_w − μ'(u2)``. Its roots are the points where the normals are parallel, i.e.
   the stationary points of the gap ``h1(w) = u3 − μ(u2)`` (1.4) along the wheel's lowest line:
   ``dh1/dw = (du/dw · R3) / cos α`` vanishes when T3 = R3. With ``du2/dw > 0`` (X2 close to I2,
   always so for a wheel on its rail) ``f`` has the sign of ``dh1/du2``, so a root where ``f``
   rises from − to + is a local *minimum* of the gap; only those can touch.

All wheels are scanned at once on a fixed grid of ``w`` (an ``(n, SCAN_POINTS)`` array), every
rising sign change is refined by a safeguarded Newton iteration on the analytic ``f'(w)``
(vectorised over all brackets of all wheels), the gap of every root is computed, and the root of
least gap is the contact; the other minima are reported as candidates (a second, flange contact).
A warm start uses the previous roots as the Newton starting points inside the new brackets; the
scan itself is repeated on every call (it costs about one Newton iteration), so a jump of the
contact to another basin is never missed: warm and cold solves see the same brackets and give the
same roots to ``tol``.

Backends: ``backend="numba"`` (the default, :mod:`wheelrail_mj.kernels`) runs the same
algorithm as one compiled loop over the wheels; ``backend="numpy"`` (or the environment variable
``WHEELRAIL_BACKEND=numpy``) runs the batched-numpy reference below. Per-step callers that want
no Python objects at all use :func:`solve_contact_packed` / :func:`unpack_contact`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from wheelrail_mj.kernels import resolve_backend
from wheelrail_mj.profiles.spline import SplineBank, UniformSpline

SCAN_POINTS = 192  # grid of the bracket scan: 0.68 mm on the 130 mm S1002 profile
SCAN_MARGIN = 6  # grid cells added on each side of the window of the scan grid above the rail
MAX_NEWTON_ITERATIONS = 60  # safeguarded Newton: bisection fallback bounds this (2^-50 of 1 mm)
MAX_CANDIDATES = 6  # local gap minima kept per wheel (S1002/UIC60 shows at most 3)
# Rescue of a missed minimum (rescue_contact): grid points over the wheel domain and golden-section
# iterations (0.618^40 of two grid cells: ~1e-8 mm, far below the search tolerance's effect)
RESCUE_POINTS = 256
RESCUE_ITERATIONS = 40
EDGE_GAP_TOL = 1e-12  # [m] a scan sample this much below the best root: the minimum is at an end
BRACKET_WIDTH_TOL = 1e-14  # [m] a bracket this narrow has converged whatever |f| says
DEFAULT_TOL = 1e-9  # on tan α, the seed's ε = 1e-8 … 1e-9 (§1.2.1 footnote 3)
SCAN_STRIDE = 4  # numba backend: coarse scan every 4th grid point, refined where a root can hide
CANDIDATE_MARGIN = 1e-4  # [m] stride > 1 reports every gap minimum below max(h1_min, 0) + this
BOUND_SAMPLES = 64  # samples per scan cell / rail bin of the tabulated |ρ''|, |μ''| bounds
BOUND_MARGIN = 1.25  # on those sampled maxima (the quartic pieces vary little between samples)
RAIL_BIN = 5e-4  # [m] bin width of the rail's |μ''| bound table
CONVEX_TOL = 1e-6  # [1/m] a rail bin with μ'' below this is convex (μ' non-increasing)


@dataclass(frozen=True)
class ContactPoint:
    """Solved contact of a batch of n wheels, all vectors in the (local straight) track frame.

    Attributes
    ----------
    w : (n,) [m]            wheel profile lateral coordinate of Q (auxiliary variable, 1.3)
    theta : (n,) [rad]      shift angle ϑ (1.1, 1.9)
    Q : (n, 3) [m]          contact point on the wheel, u = x + GQ (1.3)
    P : (n, 3) [m]          contact point on the rail surface, (Q1, Q2, μ(Q2))
    gap : (n,) [m]          h1 = u3 − μ(u2) (1.4); > 0 separated, < 0 penetrating
    T : (n, 3, 3)           rows T1, T2, T3 of the wheel contact frame {T} (1.2)
    R : (n, 3, 3)           rows R1, R2, R3 of the rail contact frame {R} (1.7)
    tan_alpha : (n,)        rail slope μ'(u2) at P (1.8)
    contact_angle : (n,) [rad]   γ, positive pushing the wheel toward the track centre
    rolling_radius : (n,) [m]    distance from Q to the wheel axis, −ρ(w)
    curvature_wheel_rolling : (n,) [1/m]   principal curvature of the wheel surface in the
                            rolling direction at Q (cos γ_w / r by Meusnier), convex > 0
    curvature_wheel_lateral : (n,) [1/m]   curvature of the wheel profile at Q, convex > 0
    curvature_rail_lateral : (n,) [1/m]    curvature of the rail profile at P, convex > 0
    n_candidates : (n,) int  number of stationary points found (roots of 1.8 = 1.10); only the
                            local minima of the gap are kept (roots where f rises), since a
                            local maximum of the gap can never touch
    candidate_w : (n, K) [m] their w, NaN-padded, sorted by gap (column 0 is the contact)
    candidate_gap : (n, K) [m] their gaps h1, NaN-padded
    valid : (n,) bool        a contact was found on both profiles' domains

    Curvature signs (all "convex > 0", i.e. the centre of curvature inside the body):

    - wheel lateral: the profile curve (w, ρ(w)) in the {S2, S3} plane has curvature
      ``ρ'' / (1 + ρ'²)^(3/2) = ρ'' cos³β``; the wheel lies above it (toward +S3, the axis), so
      ρ'' > 0 bends the tread away from the rail: convex (a ball has ρ = −√(R² − w²), ρ'' = 1/R).
      The S1002 throat (r'' > 0, ρ'' < 0) is concave.
    - rail lateral: the rail body lies below ``u3 = μ(u2)``; a crown (μ'' < 0) is convex:
      ``−μ'' / (1 + μ'²)^(3/2)``.
    - wheel rolling direction: the circle through Q has radius r = −ρ and its principal normal
      S3 (toward the axis, into the wheel); the normal section along T1 has, by Meusnier,
      curvature ``(S3 · T3) / r = cos β / r`` (β the angle of the profile tangent to the axle,
      the wheel's own contact angle γ_w), convex.
    """

    w: np.ndarray
    theta: np.ndarray
    Q: np.ndarray
    P: np.ndarray
    gap: np.ndarray
    T: np.ndarray
    R: np.ndarray
    tan_alpha: np.ndarray
    contact_angle: np.ndarray
    rolling_radius: np.ndarray
    curvature_wheel_rolling: np.ndarray
    curvature_wheel_lateral: np.ndarray
    curvature_rail_lateral: np.ndarray
    n_candidates: np.ndarray
    candidate_w: np.ndarray
    candidate_gap: np.ndarray
    valid: np.ndarray


# --------------------------------------------------------------------------------------------
# Fast batched spline evaluation


@dataclass(frozen=True)
class _PairSplines:
    """One spline per wheel/rail pair, laid out for a single gather + matmul per evaluation.

    ``DT[:, :, row] @ (1, d, d², …, d⁵)`` gives (f, f', f'') of the piece ``row`` at offset ``d``.
    """

    DT: np.ndarray  # (3, degree + 1, rows): value / f' / f'' coefficients of every piece
    lo: np.ndarray  # (n,) per pair
    inv_h: np.ndarray  # (n,)
    h: np.ndarray  # (n,)
    last: np.ndarray  # (n,) float, index of the last piece
    offset: np.ndarray  # (n,) int, first row of the pair's spline in D
    hi: np.ndarray  # (n,)

    @classmethod
    def build(cls, bank: SplineBank, index: np.ndarray) -> _PairSplines:
        c = bank.coeffs
        k1 = c.shape[1]
        D = np.zeros((c.shape[0], 3, k1))
        j = np.arange(k1, dtype=float)
        D[:, 0, :] = c
        D[:, 1, : k1 - 1] = c[:, 1:] * j[1:]
        D[:, 2, : k1 - 2] = c[:, 2:] * (j[2:] * (j[2:] - 1.0))
        return cls(
            DT=np.ascontiguousarray(D.transpose(1, 2, 0)),
            lo=bank.lo[index].astype(float),
            inv_h=1.0 / bank.h[index],
            h=bank.h[index].astype(float),
            last=(bank.n_intervals[index] - 1).astype(float),
            offset=bank.offset[index].astype(np.intp),
            hi=bank.hi[index].astype(float),
        )

    def eval(self, x: np.ndarray, pair: np.ndarray | None = None) -> np.ndarray:
        """(3, ...) stack of f, f', f'' at x; ``pair`` gives each x's pair (None: x is (n, ...)).

        x is clamped to the domain (the callers test the domain themselves).
        """
        if pair is None:
            shape = (-1,) + (1,) * (x.ndim - 1)
            lo, inv_h, h = self.lo.reshape(shape), self.inv_h.reshape(shape), self.h.reshape(shape)
            last, off = self.last.reshape(shape), self.offset.reshape(shape)
        else:
            lo, inv_h, h = self.lo[pair], self.inv_h[pair], self.h[pair]
            last, off = self.last[pair], self.offset[pair]
        t = (x - lo) * inv_h
        # ufuncs rather than np.clip, whose Python wrapper costs more than the work here
        i = np.minimum(np.maximum(np.floor(t), 0.0), last)
        d = np.minimum(np.maximum(t - i, 0.0), 1.0) * h  # clamping t in the piece = clamping x
        k1 = self.DT.shape[1]
        p = np.empty((k1,) + d.shape)
        p[0] = 1.0
        p[1] = d
        for m in range(2, k1):  # powers of d: fixed loop over the degree
            p[m] = p[m - 1] * d
        rows = i.astype(np.intp) + off
        # one gather of the (3, degree + 1) coefficients of every point, one contraction
        return np.einsum("ij...,j...->i...", self.DT[:, :, rows], p)


# --------------------------------------------------------------------------------------------
# Static description of the wheel/rail pairs


@dataclass(frozen=True)
class ContactSurfaces:
    """Static description of n wheel/rail pairs, built once by :func:`contact_surfaces`.

    Attributes
    ----------
    wheels : SplineBank        wheel profiles ρ(w) (ρ = −r, conventions.md)
    wheel_index : (n,) int     wheel spline of each pair
    rails : SplineBank         rail surfaces μ(u2) in the track frame
    rail_index : (n,) int      rail spline of each pair
    side : (n,) float          +1 left wheel, −1 right wheel
    w_lo, w_hi : (n,) [m]      search domain on the wheel
    """

    wheels: SplineBank
    wheel_index: np.ndarray
    rails: SplineBank
    rail_index: np.ndarray
    side: np.ndarray
    w_lo: np.ndarray
    w_hi: np.ndarray
    wheel_fast: _PairSplines
    rail_fast: _PairSplines
    scan_w: np.ndarray  # (n, SCAN_POINTS) the fixed scan grid on each wheel
    scan_wheel: np.ndarray  # (3, n, SCAN_POINTS) ρ, ρ', ρ'' on that grid (pose-independent)
    scan_window: int  # points of the scan grid that can lie above the rail head (≤ SCAN_POINTS)
    scan_rho_ref: np.ndarray  # (n,) mean ρ over the grid: locates the window for a pose

    @property
    def n(self) -> int:
        return int(self.side.shape[0])


def contact_surfaces(
    wheel_splines: list[UniformSpline],
    rail_splines: list[UniformSpline],
    sides: list[str],
    *,
    w_domain: list[tuple[float, float]] | None = None,
    scan_points: int = SCAN_POINTS,
) -> ContactSurfaces:
    """Build the static pair description: pair k is ``wheel_splines[k]`` on ``rail_splines[k]``.

    Parameters
    ----------
    wheel_splines : n placed wheel profiles ρ(w) [m] (identical objects are stored once)
    rail_splines : n placed rail surfaces μ(u2) [m] in the track frame
    sides : n of ``"left"`` / ``"right"``
    w_domain : optional n (w_lo, w_hi) search intervals on the wheels [m]; default: the
        splines' domains
    scan_points : bracket-scan grid size per wheel
    """
    n = len(wheel_splines)
    if len(rail_splines) != n or len(sides) != n:
        raise ValueError(
            f"contact_surfaces: got {n} wheel splines, {len(rail_splines)} rail splines and "
            f"{len(sides)} sides; give one of each per wheel"
        )
    if n == 0:
        raise ValueError("contact_surfaces: no wheels given")
    side = np.empty(n)
    for k, s in enumerate(sides):
        if s not in ("left", "right"):
            raise ValueError(f"contact_surfaces: side of wheel {k} is {s!r}; use 'left' or 'right'")
        side[k] = 1.0 if s == "left" else -1.0

    def bank_of(splines: list[UniformSpline]) -> tuple[SplineBank, np.ndarray]:
        uniq: list[UniformSpline] = []
        ids: dict[int, int] = {}
        index = np.empty(len(splines), dtype=np.intp)
        for k, s in enumerate(splines):
            if id(s) not in ids:
                ids[id(s)] = len(uniq)
                uniq.append(s)
            index[k] = ids[id(s)]
        return SplineBank.from_splines(uniq), index

    wheels, wheel_index = bank_of(wheel_splines)
    rails, rail_index = bank_of(rail_splines)
    wlo = wheels.lo[wheel_index].astype(float)
    whi = wheels.hi[wheel_index].astype(float)
    if w_domain is not None:
        if len(w_domain) != n:
            raise ValueError(f"contact_surfaces: w_domain has {len(w_domain)} entries, need {n}")
        d = np.asarray(w_domain, dtype=float)
        if np.any(d[:, 0] >= d[:, 1]) or np.any(d[:, 0] < wlo) or np.any(d[:, 1] > whi):
            raise ValueError(
                "contact_surfaces: each w_domain (lo, hi) must satisfy lo < hi inside the "
                f"wheel spline's domain; got {d.tolist()} for spline domains "
                f"{np.stack([wlo, whi], 1).tolist()}"
            )
        wlo, whi = d[:, 0].copy(), d[:, 1].copy()
    grid = np.linspace(0.0, 1.0, scan_points)
    scan_w = wlo[:, None] + (whi - wlo)[:, None] * grid[None, :]
    wheel_fast = _PairSplines.build(wheels, wheel_index)
    rail_fast = _PairSplines.build(rails, rail_index)
    dw = (whi - wlo) / (scan_points - 1)
    window = int(np.ceil(np.max((rail_fast.hi - rail_fast.lo) / dw))) + 2 * SCAN_MARGIN + 2
    scan_wheel = wheel_fast.eval(scan_w)
    return ContactSurfaces(
        wheels=wheels,
        wheel_index=wheel_index,
        rails=rails,
        rail_index=rail_index,
        side=side,
        w_lo=wlo,
        w_hi=whi,
        wheel_fast=wheel_fast,
        rail_fast=rail_fast,
        scan_w=scan_w,
        scan_wheel=scan_wheel,
        scan_window=min(window, scan_points),
        scan_rho_ref=scan_wheel[0].mean(axis=1),
    )


# --------------------------------------------------------------------------------------------
# The slope function f(w) and its derivative


def _theta(rg: np.ndarray, tb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos ϑ, sin ϑ) solving (1.9) ``A cos ϑ + B sin ϑ = C tan β`` with cos ϑ > 0.

    rg: (..., 3, 3) broadcastable to tb's shape + (3, 3). A = RG31, B = RG11, C = RG21.
    The two roots are ((A Ct ± B D), (B Ct ∓ A D)) / (A² + B²), D = √(A² + B² − Ct²); the one
    with the larger cos ϑ takes +|B| D (cos ϑ ≈ 1 for a wheel on its rail).
    """
    A = rg[..., 2, 0]
    B = rg[..., 0, 0]
    ct = rg[..., 1, 0] * tb
    n2 = A * A + B * B
    D = np.sqrt(np.maximum(n2 - ct * ct, 0.0))
    sb = np.where(B >= 0.0, 1.0, -1.0)
    c = (A * ct + np.abs(B) * D) / n2
    s = (B * ct - sb * A * D) / n2
    return c, s


def _slope(
    S: ContactSurfaces,
    x: np.ndarray,
    rg: np.ndarray,
    w: np.ndarray,
    pair: np.ndarray | None,
    derivative: bool,
    wheel: np.ndarray | None = None,
) -> tuple[np.ndarray, ...]:
    """f(w) = tan α(1.10) − μ'(u2) (1.8), the gap h1 (1.4), the rail-domain flag, [f'(w)].

    x: (..., 3), rg: (..., 3, 3) broadcast against w (...). ``pair`` as in _PairSplines.eval;
    ``wheel``: ρ, ρ', ρ'' at w if already known (the fixed scan grid).
    """
    rho, rho1, rho2 = S.wheel_fast.eval(w, pair) if wheel is None else wheel
    c, s = _theta(rg, rho1)
    g1 = rg[..., 0, :]
    g2 = rg[..., 1, :]
    g3 = rg[..., 2, :]
    # S3 = s X1 + c X3 in {I}, components 2 and 3 (I2, I3); u = x + w X2 + ρ S3 (1.3)
    e1 = s * g1[..., 1] + c * g3[..., 1]
    e2 = s * g1[..., 2] + c * g3[..., 2]
    # T3 / cos β = S3 − tan β X2; (1.10): tan α = −(T3·I2)/(T3·I3)
    n1 = e1 - rho1 * g2[..., 1]
    n2 = e2 - rho1 * g2[..., 2]
    u2 = x[..., 1] + w * g2[..., 1] + rho * e1
    u3 = x[..., 2] + w * g2[..., 2] + rho * e2
    ta_w = -n1 / n2
    mu, mu1, mu2 = S.rail_fast.eval(u2, pair)
    if pair is None:
        lo, hi = S.rail_fast.lo[:, None], S.rail_fast.hi[:, None]
    else:
        lo, hi = S.rail_fast.lo[pair], S.rail_fast.hi[pair]
    on_rail = (u2 >= lo) & (u2 <= hi)
    f = ta_w - mu1
    h1 = u3 - mu
    if not derivative:
        return f, h1, on_rail
    # dϑ/dw from differentiating (1.9): (B c − A s) ϑ' = C ρ''
    A = rg[..., 2, 0]
    B = rg[..., 0, 0]
    dth = rg[..., 1, 0] * rho2 / (B * c - A * s)
    de1 = (c * g1[..., 1] - s * g3[..., 1]) * dth
    de2 = (c * g1[..., 2] - s * g3[..., 2]) * dth
    dn1 = de1 - rho2 * g2[..., 1]
    dn2 = de2 - rho2 * g2[..., 2]
    du2 = g2[..., 1] + rho1 * e1 + rho * de1
    df = -(dn1 * n2 - n1 * dn2) / (n2 * n2) - mu2 * du2
    return f, h1, on_rail, df


# --------------------------------------------------------------------------------------------
# Public API


def contact_at(
    surfaces: ContactSurfaces,
    x: np.ndarray,
    RG: np.ndarray,
    w: np.ndarray,
    *,
    backend: str | None = None,
) -> ContactPoint:
    """All contact quantities of each wheel at a *given* circle ``w`` (ϑ from 1.9).

    Used for the chosen root of :func:`solve_contact`, for the fixed-flange second contact of
    §1.4.3 (w, ρ(w), β(w) fixed, ϑ still from 1.9) and in tests. ``tan_alpha`` is the rail's
    slope μ'(u2) at u2 = Q2 (1.8): at a root of the search it equals the wheel's (1.10); at an
    arbitrary w it does not, and T3 ≠ R3.

    Parameters
    ----------
    surfaces : the pair description
    x : (n, 3) [m] wheel centres G in the track frame
    RG : (n, 3, 3) frozen-wheel rotations, rows X1, X2, X3 in {I}
    w : (n,) [m] circles on the wheel profiles

    Returns
    -------
    ContactPoint with ``n_candidates = 1``, ``candidate_w[:, 0] = w``, ``candidate_gap[:, 0]``
    the gap and ``valid`` = w inside the wheel's search domain and Q2 inside the rail's domain.
    ``backend``: ``"numba"`` / ``"numpy"`` (None: the package default).
    """
    S = surfaces
    x = np.asarray(x, dtype=float)
    RG = np.asarray(RG, dtype=float)
    w = np.asarray(w, dtype=float)
    n = S.n
    if resolve_backend(backend) == "numba":
        from wheelrail_mj.kernels import geometry_kernel as gk

        kd = kernel_data(S)
        out, cw, cg = new_packed(n)
        gk.contact_at_kernel(kd.pairs, kd.WC, kd.RC, np.ascontiguousarray(x),
                             np.ascontiguousarray(RG), np.ascontiguousarray(w), out, cw, cg)
        return unpack_contact(out, cw, cg)
    rho, rho1, rho2 = S.wheel_fast.eval(w)
    c, s = _theta(RG, rho1)
    X1, X2, X3 = RG[:, 0, :], RG[:, 1, :], RG[:, 2, :]
    c_ = c[:, None]
    s_ = s[:, None]
    S1 = c_ * X1 - s_ * X3  # rows of R2(ϑ) RG (1.1)
    S3 = s_ * X1 + c_ * X3
    inv = 1.0 / np.sqrt(1.0 + rho1 * rho1)
    cb = inv[:, None]
    sb = (rho1 * inv)[:, None]  # β = atan ρ' (1.2), cos β > 0
    T = np.empty((n, 3, 3))
    T[:, 0, :] = S1
    T[:, 1, :] = cb * X2 + sb * S3  # rows of R1(β) R2(ϑ) RG (1.2)
    T[:, 2, :] = -sb * X2 + cb * S3
    Q = x + w[:, None] * X2 + rho[:, None] * S3  # (1.3)
    mu, mu1, mu2 = S.rail_fast.eval(Q[:, 1])
    ca = 1.0 / np.sqrt(1.0 + mu1 * mu1)
    sa = mu1 * ca
    R = np.zeros((n, 3, 3))
    R[:, 0, 0] = 1.0  # rows of R1(α) (1.7)
    R[:, 1, 1] = ca
    R[:, 1, 2] = sa
    R[:, 2, 1] = -sa
    R[:, 2, 2] = ca
    P = Q.copy()
    P[:, 2] = mu
    gap = Q[:, 2] - mu  # (1.4)
    r = -rho
    alpha = np.arctan(mu1)
    valid = (
        (w >= S.w_lo)
        & (w <= S.w_hi)
        & (Q[:, 1] >= S.rail_fast.lo)
        & (Q[:, 1] <= S.rail_fast.hi)
        & np.isfinite(gap)
    )
    cand_w = np.full((n, MAX_CANDIDATES), np.nan)
    cand_g = np.full((n, MAX_CANDIDATES), np.nan)
    cand_w[:, 0] = w
    cand_g[:, 0] = gap
    return ContactPoint(
        w=w,
        theta=np.arctan2(s, c),
        Q=Q,
        P=P,
        gap=gap,
        T=T,
        R=R,
        tan_alpha=mu1,
        contact_angle=S.side * alpha,
        rolling_radius=r,
        curvature_wheel_rolling=inv / r,  # Meusnier: cos β / r
        curvature_wheel_lateral=rho2 * inv**3,
        curvature_rail_lateral=-mu2 * ca**3,
        n_candidates=np.ones(n, dtype=np.intp),
        candidate_w=cand_w,
        candidate_gap=cand_g,
        valid=valid,
    )


def solve_contact(
    surfaces: ContactSurfaces,
    x: np.ndarray,
    RG: np.ndarray,
    *,
    warm: ContactPoint | None = None,
    tol: float = DEFAULT_TOL,
    backend: str | None = None,
) -> ContactPoint:
    """Find the contact of every wheel: the root of (1.8) = (1.10) with the least gap (1.4).

    Parameters
    ----------
    surfaces : the pair description (:func:`contact_surfaces`)
    x : (n, 3) [m] wheel centres G in the (local straight) track frame
    RG : (n, 3, 3) frozen-wheel rotations, rows X1, X2, X3 in {I} (``site_xmat.T``)
    warm : the previous step's result; its roots start the Newton iterations in the new
        brackets (the scan is repeated, so a contact jump is found as in a cold solve)
    tol : convergence on ``|tan α(1.10) − tan α(1.8)|``
    backend : ``"numba"`` (compiled, :mod:`wheelrail_mj.kernels.geometry_kernel`) or
        ``"numpy"`` (reference); None: the package default (``WHEELRAIL_BACKEND``, else numba)

    Returns
    -------
    ContactPoint; ``valid[k]`` is False where wheel k has no gap minimum inside both profile
    domains (its closest approach to the rail is at a profile end, or it is off the rail).
    """
    S = surfaces
    x = np.asarray(x, dtype=float)
    RG = np.asarray(RG, dtype=float)
    n = S.n
    if x.shape != (n, 3) or RG.shape != (n, 3, 3):
        raise ValueError(
            f"solve_contact: x must be ({n}, 3) and RG ({n}, 3, 3) for the {n} wheels of these "
            f"surfaces; got {x.shape} and {RG.shape}"
        )
    if resolve_backend(backend) == "numba":
        out, cw, cg = solve_contact_packed(
            S, x, RG, None if warm is None else warm.candidate_w, tol=tol)
        cp = unpack_contact(out, cw, cg)
    else:
        cp = _solve_contact_numpy(S, x, RG, warm, tol)
    return cp


def _solve_contact_numpy(S: ContactSurfaces, x: np.ndarray, RG: np.ndarray,
                         warm: ContactPoint | None, tol: float) -> ContactPoint:
    n = S.n
    W, f, h1, ok = _scan(S, x, RG)
    rising = (f[:, :-1] < 0.0) & (f[:, 1:] >= 0.0) & ok[:, :-1] & ok[:, 1:]
    kw, jb = np.nonzero(rising)
    a = W[kw, jb]
    b = W[kw, jb + 1]
    fa = f[kw, jb]
    fb = f[kw, jb + 1]
    # starting point: regula falsi in the bracket, or the previous root lying in it
    w0 = a - fa * (b - a) / (fb - fa)
    if warm is not None and kw.size:
        cw = warm.candidate_w[kw]
        inside = (cw > a[:, None]) & (cw < b[:, None])
        has = inside.any(axis=1)
        first = np.argmax(inside, axis=1)
        w0 = np.where(has, cw[np.arange(kw.size), first], w0)
    wr, gr = _refine(S, x, RG, kw, a, b, fa, fb, w0, tol)

    # per wheel, sort the minima by gap: candidates (n, K)
    nb = kw.size
    cand_w = np.full((n, MAX_CANDIDATES), np.nan)
    cand_g = np.full((n, MAX_CANDIDATES), np.nan)
    counts = np.bincount(kw, minlength=n)
    if nb:
        order = np.lexsort((gr, kw))
        kws = kw[order]
        start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        rank = np.arange(nb) - start[kws]
        keep = rank < MAX_CANDIDATES
        cand_w[kws[keep], rank[keep]] = wr[order][keep]
        cand_g[kws[keep], rank[keep]] = gr[order][keep]
    found = counts > 0
    best_w = np.where(found, cand_w[:, 0], 0.5 * (S.w_lo + S.w_hi))
    cp = contact_at(S, x, RG, best_w)
    # a scan sample lower than the best minimum: the closest approach is at a domain end
    h1m = np.where(ok, h1, np.inf).min(axis=1)
    best_g = np.where(found, cand_g[:, 0], np.inf)
    edge = h1m < best_g - EDGE_GAP_TOL
    return ContactPoint(
        w=cp.w,
        theta=cp.theta,
        Q=cp.Q,
        P=cp.P,
        gap=cp.gap,
        T=cp.T,
        R=cp.R,
        tan_alpha=cp.tan_alpha,
        contact_angle=cp.contact_angle,
        rolling_radius=cp.rolling_radius,
        curvature_wheel_rolling=cp.curvature_wheel_rolling,
        curvature_wheel_lateral=cp.curvature_wheel_lateral,
        curvature_rail_lateral=cp.curvature_rail_lateral,
        n_candidates=counts.astype(np.intp),
        candidate_w=cand_w,
        candidate_gap=cand_g,
        valid=cp.valid & found & ~edge,
    )


def rescue_contact(S: ContactSurfaces, x: np.ndarray, RG: np.ndarray, cp: ContactPoint,
                   bad: np.ndarray, backend: str | None = None) -> ContactPoint:
    """A second look at wheels the search reported without a valid minimum.

    The scan brackets a minimum by a sign change of the slope mismatch between two grid
    samples; where a minimum and a maximum of the gap lie within one grid cell (next to a
    fold of the gap function, which is where S1002/UIC60 contact jumps onto the flange flank)
    both sign changes cancel and the minimum is missed, and a grid sample lower than every
    bracketed root then marks the wheel invalid ("closest approach at a domain end"). Here the
    gap h1(w) (1.4, each w with ϑ from 1.9) is sampled on :data:`RESCUE_POINTS` points of the
    wheel's domain, the lowest interior sample's two cells are searched by golden section for
    the minimum of h1 (a stationary point of h1 is a root of 1.8 = 1.10), and the wheel is
    valid again if that minimum is interior and on both profiles. Only for the wheels and steps
    that need it (a contact search that finds its minimum costs nothing extra): the simulation
    calls it before it declares a wheel off its rail (solver.py), :func:`solve_contact` itself
    does not (its result stays the bracketed roots, reproducible to the bisection).
    """
    idx = np.flatnonzero(bad)
    G = RESCUE_POINTS
    t = np.linspace(0.0, 1.0, G)
    lo, hi = S.w_lo, S.w_hi
    w0 = np.asarray(cp.w, dtype=float)
    H = np.full((idx.size, G), np.inf)
    for j in range(G):  # one batched evaluation of every wheel per grid point
        w = np.where(bad, lo + t[j] * (hi - lo), w0)
        c = contact_at(S, x, RG, w, backend=backend)
        ok = np.asarray(c.valid)[idx]
        H[:, j] = np.where(ok, np.asarray(c.gap)[idx], np.inf)
    jmin = np.argmin(H, axis=1)
    usable = np.isfinite(H[np.arange(idx.size), jmin]) & (jmin > 0) & (jmin < G - 1)
    if not usable.any():
        return cp
    step = (hi - lo)[idx] / (G - 1)
    a = lo[idx] + (jmin - 1) * step
    b = lo[idx] + (jmin + 1) * step
    invphi = 0.5 * (np.sqrt(5.0) - 1.0)

    def gap_at(wsub: np.ndarray) -> np.ndarray:
        w = w0.copy()
        w[idx] = wsub
        c = contact_at(S, x, RG, w, backend=backend)
        return np.where(np.asarray(c.valid)[idx], np.asarray(c.gap)[idx], np.inf)

    c1 = b - invphi * (b - a)
    c2 = a + invphi * (b - a)
    g1, g2 = gap_at(c1), gap_at(c2)
    for _ in range(RESCUE_ITERATIONS):
        left = g1 < g2  # the minimum is in [a, c2]: drop (c2, b], else drop [a, c1)
        b = np.where(left, c2, b)
        a = np.where(left, a, c1)
        c1n = np.where(left, b - invphi * (b - a), c2)
        c2n = np.where(left, c1, a + invphi * (b - a))
        gnew = gap_at(np.where(left, c1n, c2n))  # one new evaluation per wheel
        g1, g2 = np.where(left, gnew, g2), np.where(left, g1, gnew)
        c1, c2 = c1n, c2n
    w_best = 0.5 * (a + b)
    w = w0.copy()
    w[idx] = np.where(usable, w_best, w0[idx])
    fix = np.zeros_like(bad)
    fix[idx] = usable
    c = contact_at(S, x, RG, w, backend=backend)
    fix &= np.asarray(c.valid)
    if not fix.any():
        return cp
    out = {}
    # the rescued minimum becomes candidate 0; the search's own roots follow it
    cw = np.array(cp.candidate_w)
    cg = np.array(cp.candidate_gap)
    cw[fix, 1:] = cw[fix, :-1]
    cg[fix, 1:] = cg[fix, :-1]
    cw[fix, 0] = np.asarray(c.w)[fix]
    cg[fix, 0] = np.asarray(c.gap)[fix]
    out["candidate_w"] = cw
    out["candidate_gap"] = cg
    out["n_candidates"] = np.where(fix, np.asarray(cp.n_candidates) + 1, cp.n_candidates)
    return dataclasses.replace(replace_wheels(cp, c, fix), **out)


def replace_wheels(cp: ContactPoint, other: ContactPoint, mask: np.ndarray) -> ContactPoint:
    """``cp`` with every per-wheel field taken from ``other`` on the wheels of ``mask`` (n,);
    the search's candidate lists (``candidate_w``, ``candidate_gap``) stay ``cp``'s. For a
    contact re-evaluated at another circle (``contact_at``) on some wheels."""
    out = {}
    for fld in dataclasses.fields(cp):
        a = getattr(cp, fld.name)
        b = getattr(other, fld.name, None)
        if fld.name.startswith("candidate") or b is None or np.ndim(a) == 0:
            continue
        a = np.array(a)
        a[mask] = np.asarray(b)[mask]
        out[fld.name] = a
    return dataclasses.replace(cp, **out)


def _scan(
    S: ContactSurfaces, x: np.ndarray, RG: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """f, h1 and the on-rail flag on the part of each wheel's scan grid above its rail.

    Only a window of ``scan_window`` consecutive grid points (the rail head's width plus a
    margin) is evaluated, located from the pose with the wheel's mean ρ; if the rail reaches a
    window edge that is not the end of the grid (an extreme pose), the whole grid is scanned.
    """
    m = S.scan_w.shape[1]
    nw = S.scan_window
    if nw < m:
        dw = (S.w_hi - S.w_lo) / (m - 1)
        X2y = RG[:, 1, 1]
        e1 = RG[:, 2, 1]  # S3·I2 at ϑ = 0
        wa = (S.rail_fast.lo - x[:, 1] - S.scan_rho_ref * e1) / X2y
        off = np.clip(np.floor((wa - S.w_lo) / dw) - SCAN_MARGIN, 0, m - nw).astype(np.intp)
        idx = off[:, None] + np.arange(nw)
        W = np.take_along_axis(S.scan_w, idx, axis=1)
        wheel = S.scan_wheel[:, np.arange(S.n)[:, None], idx]
        f, h1, ok = _slope(S, x[:, None, :], RG[:, None, :, :], W, None, False, wheel)
        ok &= np.isfinite(f)
        lost = (ok[:, 0] & (off > 0)) | (ok[:, -1] & (off < m - nw))
        if not lost.any():
            return W, f, h1, ok
    W = S.scan_w
    f, h1, ok = _slope(S, x[:, None, :], RG[:, None, :, :], W, None, False, S.scan_wheel)
    ok &= np.isfinite(f)
    return W, f, h1, ok


def _refine(
    S: ContactSurfaces,
    x: np.ndarray,
    RG: np.ndarray,
    kw: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    fa: np.ndarray,
    fb: np.ndarray,
    w: np.ndarray,
    tol: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Safeguarded Newton on f(w) in every bracket [a, b] (f(a) < 0 ≤ f(b)) at once.

    A Newton step that leaves the (shrinking) bracket, or meets f' ≤ 0, is replaced by the
    regula-falsi point of the bracket, halved toward the midpoint when the bracket stalls, so
    every bracket converges; a converged bracket keeps its value while the others iterate.
    Returns the roots (B,) and their gaps h1 (B,).
    """
    if kw.size == 0:
        return np.empty(0), np.empty(0)
    xb = x[kw]
    rgb = RG[kw]
    a = a.copy()
    b = b.copy()
    h1 = np.zeros_like(w)
    done = np.zeros(w.shape, dtype=bool)
    for _ in range(MAX_NEWTON_ITERATIONS):
        f, h, _, df = _slope(S, xb, rgb, w, kw, True)
        h1 = np.where(done, h1, h)
        conv = (np.abs(f) < tol) | ((b - a) < BRACKET_WIDTH_TOL)
        done |= conv
        if done.all():
            break
        neg = f < 0.0
        a = np.where(neg, w, a)
        fa = np.where(neg, f, fa)
        b = np.where(neg, b, w)
        fb = np.where(neg, fb, f)
        with np.errstate(divide="ignore", invalid="ignore"):
            wn = w - f / df
        bad = ~((wn > a) & (wn < b) & (df > 0.0))
        # safeguard: midpoint (guaranteed halving), used only when Newton misbehaves
        wn = np.where(bad, 0.5 * (a + b), wn)
        w = np.where(done, w, wn)
    return w, h1


# --------------------------------------------------------------------------------------------
# Compiled backend (numba): static data, packed entry point, unpacking


@dataclass(frozen=True)
class _KernelData:
    """The arrays of a ContactSurfaces laid out for the numba kernels (built once, cached)."""

    pairs: np.ndarray  # (n, N_PARAMS) per-pair spline and domain parameters
    WC: np.ndarray  # (wheel rows, 3, degree + 1) f, f', f'' coefficients of every piece
    RC: np.ndarray  # (rail rows, 3, degree + 1)
    scan_w: np.ndarray  # (n, SCAN_POINTS)
    scan_wheel: np.ndarray  # (3, n, SCAN_POINTS)
    RB: np.ndarray  # (bins, 2) concatenated per-rail bins: max |μ''| [1/m], convex (−1) or not
    WB: np.ndarray  # (n, SCAN_POINTS - 1) max |ρ''| over each scan cell [1/m]


def _rail_bounds(bank: SplineBank) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bins of max |μ''| of every rail of the bank: (table, bin lo, bins, offset) per rail."""
    tables, nb, off = [], [], []
    o = 0
    for i in range(bank.lo.size):
        lo, hi = float(bank.lo[i]), float(bank.hi[i])
        nbin = max(int(np.ceil((hi - lo) / RAIL_BIN)), 1)
        u = lo + (hi - lo) * np.linspace(0.0, 1.0, nbin * BOUND_SAMPLES + 1)
        d2 = bank.eval(np.full(u.size, i), u)[2]
        t = np.empty((nbin, 2))
        for c, v in enumerate((np.abs(d2), d2)):
            cells = np.maximum(v[:-1].reshape(nbin, BOUND_SAMPLES).max(axis=1),
                               v[BOUND_SAMPLES::BOUND_SAMPLES])
            t[:, c] = cells
        t[:, 0] *= BOUND_MARGIN
        # convex: μ'' ≤ CONVEX_TOL (the straight flanks have μ'' = 0 up to spline rounding)
        t[:, 1] = np.where(t[:, 1] <= CONVEX_TOL, -1.0, 1.0)
        tables.append(t)
        nb.append(nbin)
        off.append(o)
        o += nbin
    return np.concatenate(tables), bank.lo.astype(float), np.array(nb, float), np.array(off,
                                                                                        float)


def _wheel_bounds(S: ContactSurfaces) -> np.ndarray:
    """(n, m - 1) max |ρ''| over each cell of the scan grid (computed once per distinct wheel)."""
    m = S.scan_w.shape[1]
    keys = np.stack([S.wheel_index.astype(float), S.w_lo, S.w_hi], axis=1)
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    out = np.empty((uniq.shape[0], m - 1))
    t = np.linspace(0.0, 1.0, BOUND_SAMPLES + 1)
    for u, (idx, lo, hi) in enumerate(uniq):
        grid = lo + (hi - lo) * np.linspace(0.0, 1.0, m)
        w = grid[:-1, None] + (grid[1:] - grid[:-1])[:, None] * t[None, :]
        d2 = np.abs(S.wheels.eval(np.full(w.shape, int(idx)), w)[2])
        out[u] = BOUND_MARGIN * d2.max(axis=1)
    return np.ascontiguousarray(out[inverse.reshape(-1)])


_DT_CACHE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _coeff_rows(DT: np.ndarray) -> np.ndarray:
    """(rows, 3, degree + 1) contiguous copy of _PairSplines.DT, shared by identical banks."""
    hit = _DT_CACHE.get(id(DT))
    if hit is not None and hit[0] is DT:
        return hit[1]
    C = np.ascontiguousarray(DT.transpose(2, 0, 1))
    if len(_DT_CACHE) > 64:  # banks are few; bound the cache anyway
        _DT_CACHE.clear()
    _DT_CACHE[id(DT)] = (DT, C)
    return C


def kernel_data(S: ContactSurfaces) -> _KernelData:
    kd = S.__dict__.get("_kernel_data")
    if kd is not None:
        return kd
    from wheelrail_mj.kernels import geometry_kernel as gk

    wf, rf = S.wheel_fast, S.rail_fast
    pairs = np.empty((S.n, gk.N_PARAMS))
    cols = {
        gk.P_WLO: wf.lo, gk.P_WINVH: wf.inv_h, gk.P_WH: wf.h, gk.P_WLAST: wf.last,
        gk.P_WOFF: wf.offset, gk.P_RLO: rf.lo, gk.P_RINVH: rf.inv_h, gk.P_RH: rf.h,
        gk.P_RLAST: rf.last, gk.P_ROFF: rf.offset, gk.P_RHI: rf.hi, gk.P_DLO: S.w_lo,
        gk.P_DHI: S.w_hi, gk.P_SIDE: S.side, gk.P_RHOREF: S.scan_rho_ref,
    }
    RB, blo, nb, boff = _rail_bounds(S.rails)
    ri = S.rail_index
    cols.update({gk.P_BLO: blo[ri], gk.P_BINV: np.full(S.n, 1.0 / RAIL_BIN),
                 gk.P_BLAST: nb[ri] - 1.0, gk.P_BOFF: boff[ri]})
    for j, v in cols.items():
        pairs[:, j] = v
    kd = _KernelData(
        pairs=pairs,
        WC=_coeff_rows(wf.DT),
        RC=_coeff_rows(rf.DT),
        scan_w=np.ascontiguousarray(S.scan_w, dtype=float),
        scan_wheel=np.ascontiguousarray(S.scan_wheel, dtype=float),
        RB=RB,
        WB=_wheel_bounds(S),
    )
    # ContactSurfaces is frozen and its fields are static: cache the layout on the instance
    object.__setattr__(S, "_kernel_data", kd)
    return kd


def new_packed(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from wheelrail_mj.kernels.geometry_kernel import N_OUT

    return (np.empty((n, N_OUT)), np.empty((n, MAX_CANDIDATES)), np.empty((n, MAX_CANDIDATES)))


_NO_WARM = np.empty((0, MAX_CANDIDATES))
_compiled = False


def solve_contact_packed(
    surfaces: ContactSurfaces,
    x: np.ndarray,
    RG: np.ndarray,
    warm_w: np.ndarray | None = None,
    *,
    tol: float = DEFAULT_TOL,
    out: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    scan_stride: int = SCAN_STRIDE,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The numba solve of :func:`solve_contact` without Python objects: the per-step entry point.

    Parameters
    ----------
    surfaces : the pair description
    x : (n, 3) [m] wheel centres (C-contiguous float64 avoids a copy)
    RG : (n, 3, 3) frozen-wheel rotations, rows X1, X2, X3 in {I}
    warm_w : (n, K) the previous call's ``cand_w`` (NaN-padded) or None (cold)
    tol : as in :func:`solve_contact`
    out : optional preallocated ``(packed (n, N_OUT), cand_w (n, K), cand_g (n, K))``; must
        not be ``warm_w`` itself (double-buffer instead)
    scan_stride : 1 evaluates every point of the scan window, as the numpy path; > 1 a coarse
        grid refined wherever a sign change of f cannot be excluded by the tabulated curvature
        bounds (same brackets, see ``geometry_kernel._scan``)

    Returns
    -------
    (packed, cand_w, cand_g): ``packed`` columns are the ``O_*`` constants of
    :mod:`wheelrail_mj.kernels.geometry_kernel` (w, ϑ, Q, P, gap, T (9, row-major), R (9),
    tan α, contact angle, rolling radius, the three curvatures, valid (1.0/0.0), number of
    candidates); ``cand_w``/``cand_g`` are ``ContactPoint.candidate_w``/``candidate_gap``.
    :func:`unpack_contact` makes the ContactPoint.
    """
    global _compiled
    from wheelrail_mj.kernels import announce_compile
    from wheelrail_mj.kernels import geometry_kernel as gk

    S = surfaces
    kd = kernel_data(S)
    if out is None:
        out = new_packed(S.n)
    if not _compiled:
        announce_compile(gk.__file__, "contact kernels", 15)
        _compiled = True
    use_warm = warm_w is not None
    gk.solve_kernel(
        kd.pairs, kd.WC, kd.RC, kd.RB, kd.WB, kd.scan_w, kd.scan_wheel, S.scan_window,
        float(SCAN_MARGIN), int(scan_stride), CANDIDATE_MARGIN,
        np.ascontiguousarray(x, dtype=float),
        np.ascontiguousarray(RG, dtype=float),
        np.ascontiguousarray(warm_w, dtype=float) if use_warm else _NO_WARM, use_warm,
        float(tol), MAX_NEWTON_ITERATIONS, BRACKET_WIDTH_TOL, EDGE_GAP_TOL, *out,
    )
    return out


def unpack_contact(packed: np.ndarray, cand_w: np.ndarray, cand_g: np.ndarray) -> ContactPoint:
    """ContactPoint of views into the packed arrays of :func:`solve_contact_packed`."""
    from wheelrail_mj.kernels import geometry_kernel as gk

    n = packed.shape[0]
    return ContactPoint(
        w=packed[:, gk.O_W],
        theta=packed[:, gk.O_THETA],
        Q=packed[:, gk.O_Q:gk.O_Q + 3],
        P=packed[:, gk.O_P:gk.O_P + 3],
        gap=packed[:, gk.O_GAP],
        T=packed[:, gk.O_T:gk.O_T + 9].reshape(n, 3, 3),
        R=packed[:, gk.O_R:gk.O_R + 9].reshape(n, 3, 3),
        tan_alpha=packed[:, gk.O_TANA],
        contact_angle=packed[:, gk.O_ANGLE],
        rolling_radius=packed[:, gk.O_RADIUS],
        curvature_wheel_rolling=packed[:, gk.O_CWR],
        curvature_wheel_lateral=packed[:, gk.O_CWL],
        curvature_rail_lateral=packed[:, gk.O_CRL],
        n_candidates=packed[:, gk.O_NCAND].astype(np.intp),
        candidate_w=cand_w,
        candidate_gap=cand_g,
        valid=packed[:, gk.O_VALID] != 0.0,
    )



