"""Equivalent conicity by EN 15302 Annex B: integration of the nonlinear Δr function (Klingel).

The kinematic (creep-free) motion of a free wheelset with rolling-radius difference Δr(y) is, with
ψ = dy/dx its yaw (x along the track), ``dψ/dx = −Δr(y) / (2 e r0)`` (Klingel; 2e the distance of
the contact points, r0 the nominal rolling radius). Its first integral

    ψ² = (C − S(y)) / (e r0),   S(y) = ∫ Δr dy,

is the "energy" equation of EN 15302 Annex B, steps b) to e): the wheelset swings between the two
turning points ``y1 < y2`` where ψ = 0, i.e. ``S(y1) = S(y2) = C``, with ``y2 − y1 = 2 ŷ`` for the
amplitude ŷ (for an asymmetric Δr, y1 and y2 are not symmetric about the centre). The wavelength
is ``L = 2 ∫_{y1}^{y2} dy / ψ`` and the equivalent conicity follows from Klingel's formula
``L = 2π √(e r0 / tan γe)``:

    tan γe = (2π / L)² e r0,

which is independent of e and r0 (L scales as √(e r0)). The integrable 1/√ end singularities are
removed by the substitution ``y = ym − ŷ cos θ`` and the θ integral is done by Gauss–Legendre
quadrature on the piecewise-quadratic S(y) of the linearly interpolated Δr table (EN 15302 leaves
the numerical method free; a linearly interpolated Δr is what its 0.1 mm tables mean).

Which amplitudes a table supports: the motion of amplitude ŷ needs Δr over its whole swing
[y1, y2]. The largest ŷ is that whose lower-energy table end is a turning point: if
S(y_first) ≤ S(y_last), the swing from y_first to the y2 > centre with S(y2) = S(y_first); the
other way round otherwise. For an asymmetric Δr the swing is not centred (the steeper side is
reached first), so this can be well below half the table's span: e.g. Δr = 2λ1 y, 2λ2 y on ±6.8 mm
with λ1 = 0.1, λ2 = 0.3 supports ŷ ≤ 5.37 mm. A larger ŷ gets NaN with a note saying which end
of the table it passes and by how much (EN 15302's reference values beyond come from Δr known
further out: give the table over a wider y).

Sign orientation: the motion is stable only if Δr grows with y (a restoring Δr). A table written
in the other orientation (e.g. ``wheelrail geometry``'s ``y`` positive toward the right rail with
``Δr = r_left − r_right``) is flipped: the sign is taken from the least-squares slope of Δr(y).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy.optimize import brentq

GAUSS_POINTS = 400  # Gauss–Legendre nodes in θ: the flange wall of E1 makes S(y) stiff near y2
DEFAULT_AMPLITUDES = np.round(np.arange(1.0, 7.5 + 1e-9, 0.1), 10) * 1e-3  # [m] EN 15302 range


def _antiderivative(y: np.ndarray, dr: np.ndarray):
    """S(y) = ∫ Δr dy of the piecewise-linear Δr (exact: piecewise quadratic), vectorised."""
    seg = np.diff(y)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (dr[1:] + dr[:-1]) * seg)])
    slope = np.diff(dr) / seg

    def S(q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        i = np.clip(np.searchsorted(y, q, side="right") - 1, 0, y.size - 2)
        d = q - y[i]
        return cum[i] + dr[i] * d + 0.5 * slope[i] * d * d

    return S


@cache
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on (−1, 1), computed once per n (numpy's ``leggauss``
    solves an n × n eigenproblem: 0.1 s for n = 400, over a second on a loaded machine)."""
    nodes, weights = np.polynomial.legendre.leggauss(n)
    nodes.setflags(write=False)
    weights.setflags(write=False)
    return nodes, weights


@dataclass(frozen=True)
class ConicityResult:
    """Equivalent conicity per amplitude, with the swing it was computed from.

    Attributes (all (k,) arrays except ``max_amplitude`` and ``notes``)
    ----------
    amplitude : ŷ [m]
    tan_gamma_e : tan γe [-]; NaN where the table does not support ŷ (see ``notes``)
    y1, y2 : [m] turning points of the swing (NaN where not computed); y2 − y1 = 2ŷ
    notes : per amplitude, "" where computed, else why not, and what to do
    max_amplitude : [m] the largest amplitude the table supports
    """

    amplitude: np.ndarray
    tan_gamma_e: np.ndarray
    y1: np.ndarray
    y2: np.ndarray
    notes: tuple[str, ...]
    max_amplitude: float


def equivalent_conicity(
    y: np.ndarray, delta_r: np.ndarray, amplitudes: np.ndarray | None = None
) -> np.ndarray:
    """EN 15302 Annex B equivalent conicity tan γe for each amplitude ŷ.

    Parameters
    ----------
    y : (m,) [m] lateral displacements of the wheelset, strictly increasing
    delta_r : (m,) [m] rolling-radius difference Δr(y) (either sign orientation, see module doc)
    amplitudes : (k,) [m] amplitudes ŷ (half the peak-to-peak lateral motion); default 1 to 7.5 mm

    Returns
    -------
    (k,) tan γe; NaN where the swing of that amplitude leaves the table (the reason per amplitude:
    :func:`conicity_analysis`).

    Raises
    ------
    ValueError
        Non-finite or non-increasing y, mismatched shapes, fewer than 3 points, an amplitude ≤ 0, or
        a Δr that is not restoring in either orientation (it never changes sign).
    """
    return conicity_analysis(y, delta_r, amplitudes).tan_gamma_e


def _check_table(y: np.ndarray, dr: np.ndarray, amp: np.ndarray) -> None:
    if y.ndim != 1 or y.shape != dr.shape or y.size < 3:
        raise ValueError(
            f"equivalent_conicity: y and delta_r must be 1-D of the same length ≥ 3; got shapes "
            f"{y.shape} and {dr.shape}"
        )
    bad = ~(np.isfinite(y) & np.isfinite(dr))
    if bad.any():
        raise ValueError(
            f"equivalent_conicity: non-finite value at row {int(np.argmax(bad))} "
            f"(y = {y[bad][0]!r}, delta_r = {dr[bad][0]!r}); remove or fix that row"
        )
    if np.any(np.diff(y) <= 0):
        i = int(np.argmax(np.diff(y) <= 0))
        raise ValueError(
            f"equivalent_conicity: y must be strictly increasing; row {i + 1} (y = {y[i + 1]!r}) "
            f"follows y = {y[i]!r}; sort the table and remove duplicates"
        )
    if np.any(amp <= 0) or not np.all(np.isfinite(amp)):
        raise ValueError(f"equivalent_conicity: amplitudes must be finite and > 0; got {amp!r}")


def _first_crossing(S, level: float, start: float, stop: float) -> float:
    """The first q from ``start`` toward ``stop`` with S(q) = level (S(start) < level)."""
    q = np.linspace(start, stop, 400)
    above = np.flatnonzero(S(q) >= level)
    if above.size == 0:
        return stop
    i = int(above[0])
    if i == 0:
        return start
    return brentq(lambda v: float(S(v)) - level, q[i - 1], q[i], xtol=1e-15, rtol=1e-14)


def _max_amplitude(y: np.ndarray, S, y_min: float) -> tuple[float, str]:
    """The largest supported ŷ and the table end that limits it ("first"/"last"): the swing
    from the lower-energy end to the first point beyond the centre at the same S."""
    lo, hi = float(y[0]), float(y[-1])
    s_lo, s_hi = float(S(lo)), float(S(hi))
    if s_lo <= s_hi:
        return 0.5 * (_first_crossing(S, s_lo, y_min, hi) - lo), "first"
    return 0.5 * (hi - _first_crossing(S, s_hi, y_min, lo)), "last"


def conicity_analysis(
    y: np.ndarray, delta_r: np.ndarray, amplitudes: np.ndarray | None = None
) -> ConicityResult:
    """:func:`equivalent_conicity` with the turning points, the largest amplitude the table
    supports and, per amplitude not computed, a note saying why (same parameters, same errors).
    """
    y = np.asarray(y, dtype=float)
    dr = np.asarray(delta_r, dtype=float)
    amp = DEFAULT_AMPLITUDES if amplitudes is None else np.atleast_1d(np.asarray(amplitudes, float))
    _check_table(y, dr, amp)
    # restoring orientation: Δr increasing with y
    slope = np.polyfit(y, dr, 1)[0]
    if slope < 0:
        dr = -dr
    if not (dr.min() < 0.0 < dr.max()):
        raise ValueError(
            "equivalent_conicity: Δr never changes sign over the table, so the wheelset has no "
            "centred position to oscillate about; give Δr on both sides of its zero"
        )
    S = _antiderivative(y, dr)
    lo, hi = float(y[0]), float(y[-1])
    # the centre of the motion: the minimum of S (Δr from − to +) nearest to y = 0, the
    # centred wheelset (a measured Δr can cross zero again: another equilibrium)
    fine = np.linspace(lo, hi, 20 * y.size)
    s_fine = S(fine)
    wells = np.flatnonzero((s_fine[1:-1] <= s_fine[:-2]) & (s_fine[1:-1] < s_fine[2:])) + 1
    y_min = float(fine[wells[np.argmin(np.abs(fine[wells]))]] if wells.size
                  else fine[np.argmin(s_fine)])
    a_max, end = _max_amplitude(y, S, y_min)
    nodes, weights = _gauss_legendre(GAUSS_POINTS)
    theta = 0.5 * np.pi * (nodes + 1.0)  # θ in (0, π)
    wt = 0.5 * np.pi * weights
    out = np.full(amp.shape, np.nan)
    y1s = np.full(amp.shape, np.nan)
    notes = []
    scale = float(np.abs(S(y)).max())
    for k, a in enumerate(amp):  # loop over amplitudes (a table study, not per-step code)
        roots = _turning_point_candidates(S, lo, hi, a, y_min, scale)
        # the swing between y1 and y1 + 2ŷ needs C − S > 0 inside (ψ² > 0): the first
        # candidate for which it holds (a non-monotonic Δr can give others)
        y1 = next((r for r in roots if _swing_is_open(S, r, a)), None)
        if y1 is None:
            notes.append(_why_not(a, a_max, end, y, S) if not roots else
                         f"amplitude {a * 1e3:.4g} mm: every swing of this amplitude about "
                         f"the centre y = {y_min * 1e3:.3g} mm passes a point where Δr changes "
                         "sign again (another equilibrium), so the motion is not one "
                         "oscillation; check the table")
            continue
        ym = y1 + a
        C = float(S(y1))
        q = ym - a * np.cos(theta)
        # dy/ψ with ψ = √((C − S)/(e r0)); e r0 cancels in tan γe, so set e r0 = 1
        integrand = a * np.sin(theta) / np.sqrt(np.maximum(C - S(q), 1e-300))
        L = 2.0 * float(np.dot(wt, integrand))
        out[k] = (2.0 * np.pi / L) ** 2
        y1s[k] = y1
        notes.append("")
    return ConicityResult(amplitude=amp, tan_gamma_e=out, y1=y1s, y2=y1s + 2.0 * amp,
                          notes=tuple(notes), max_amplitude=a_max)


def _swing_is_open(S, y1: float, a: float) -> bool:
    """C − S(y) ≥ 0 on the swing (y1, y1 + 2ŷ), C = S(y1) (to 1e-12 of C's scale)."""
    q = np.linspace(y1, y1 + 2.0 * a, 201)[1:-1]
    C = float(S(y1))
    return bool(np.all(S(q) <= C + 1e-12 * max(abs(C), 1e-30)))


def _turning_point_candidates(S, lo: float, hi: float, a: float, y_min: float,
                              scale: float) -> list[float]:
    """The y1 with S(y1) = S(y1 + 2ŷ) and y1 < centre < y1 + 2ŷ inside the table, in order.

    g(y1) = S(y1 + 2ŷ) − S(y1) increases with y1 where Δr does; a measured Δr need not be
    monotonic, so the roots are bracketed on a scan of the admissible y1 rather than only at
    the ends."""
    room = hi - lo - 2.0 * a
    if room < -1e-12 * (hi - lo):
        return []

    def g(y1: float) -> float:
        return float(S(y1 + 2.0 * a) - S(y1))

    if room <= 1e-12 * (hi - lo):  # the amplitude spans the whole table
        return [lo] if abs(g(lo)) <= 1e-9 * scale else []
    # the swing must contain the centre: y_min − 2ŷ < y1 < y_min
    left, right = max(lo, y_min - 2.0 * a), min(hi - 2.0 * a, y_min)
    if not left < right:
        return []
    grid = np.linspace(left, right, 64)
    gv = np.array([g(v) for v in grid])
    roots = []
    for i in range(grid.size - 1):
        if gv[i] == 0.0:
            roots.append(float(grid[i]))
        elif gv[i] * gv[i + 1] < 0.0:
            roots.append(brentq(g, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-14))
    if gv[-1] == 0.0:
        roots.append(float(grid[-1]))
    return roots


def _why_not(a: float, a_max: float, end: str, y: np.ndarray, S) -> str:
    """The note for an amplitude the table does not support."""
    lo, hi = float(y[0]), float(y[-1])
    if end == "first":
        where = f"below the table's first row y = {lo * 1e3:.3g} mm"
    else:
        where = f"beyond the table's last row y = {hi * 1e3:.3g} mm"
    return (f"amplitude {a * 1e3:.4g} mm: the swing would reach {where} (this table supports "
            f"amplitudes up to {a_max * 1e3:.4g} mm); give Δr over a wider y to compute it")
