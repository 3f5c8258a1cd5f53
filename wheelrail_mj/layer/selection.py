"""Contact selection of the unilateral solve (stage 3's rule for the normal rows,
docs/architecture.md): which normal rows, main and second contacts, may carry at the end of the
step, and the second contacts' rows the solve holds.

A row holds ``J v⁺ ≥ −β g / h`` (g > 0: the approach it allows, (1.4) with velocity-level
stabilisation β), so a released row can need force this step only if
``β g + h J v ≤ CANDIDATE_GAP_G g h²`` (any acceleration a step can reach); engaged rows are
candidates as they are. A released wheel that passes lands at g = 0 in the step its gap would
close.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: A released row is a candidate when β g + h J v ≤ CANDIDATE_GAP_G g h²: 10 g bounds the normal
#: acceleration a step of a railway vehicle reaches short of an impact (the unilateral solve
#: then decides; a larger value only costs extra solves while a wheel flies).
CANDIDATE_GAP_G = 10.0
_G = 9.81  # [m/s²] the g of CANDIDATE_GAP_G


def may_carry(beta: float, gap_n: np.ndarray, rate: np.ndarray, h: float) -> np.ndarray:
    """The candidate rule of released rows: normal gaps [m], their rates [m/s], step h [s]."""
    return beta * gap_n + h * rate <= CANDIDATE_GAP_G * _G * h * h


def contact_candidates(engaged: np.ndarray, f: Any, gap: np.ndarray, beta: float,
                       h: float) -> np.ndarray:
    """(n,) bool: the main rows that may be active at the end of this step, the engaged ones
    and the released ones the rule lets in; ``f`` the step frame (cos α, the gap-rate rows,
    qvel), ``gap`` the gaps h1 (n,) [m]."""
    candidate = engaged.copy()
    if candidate.all():  # every wheel carried last step: no released row to screen
        return candidate
    released = np.flatnonzero(~engaged)
    if released.size:
        candidate[released] = may_carry(beta, gap[released] * f.cos_a[released],
                                        f.Jn_rate[released] @ f.qvel, h)
    return candidate


def second_candidates(sec: dict, qvel: np.ndarray, beta: float, h: float) -> np.ndarray:
    """(m,) bool: the second contacts whose row may be active at the end of the step (the rule
    of :func:`contact_candidates`, every second row tested)."""
    return may_carry(beta, sec["gap"], sec["J_rate"] @ qvel, h)


def extra_rows(sec: dict, active2: np.ndarray) -> tuple | None:
    """The active second contacts' rows for the solve: (J, its gap-rate rows, gaps, carrier
    bodies), or None where none is active."""
    if not active2.any():
        return None
    J = sec["J"][active2]
    Jr = J if sec["J_rate"] is sec["J"] else sec["J_rate"][active2]
    return (J, Jr, sec["gap"][active2], sec["carrier"][active2])
