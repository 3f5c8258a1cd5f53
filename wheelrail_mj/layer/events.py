"""Stage 11 of the layer's step, events (docs/architecture.md, "The stages of one step"): a
wheel that lifts (needs tension, λ < 0) or lands again, and the derailment tests, a contact
point past the flange tip (flange climb, §1.4.3) or a released wheel lifted off its rail.

:func:`derail_events_numpy` and :func:`derail_events_compiled` have one signature and give the
same events; the layer picks one when it is built (the compiled one where numba is).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheelrail_mj.jit import jit as _jit

#: [m] a released wheel whose gap exceeds this has derailed (lifted off its rail by more than
#: its flange needs to stay guided); below it the wheel is still "in the air".
LIFT_DERAIL_GAP = 0.03


@dataclass(frozen=True)
class LiftEvent:
    """A wheel that needed tension (λ < 0) or left its rail."""

    time: float
    wheel: int
    name: str
    kind: str  # "lift" | "derail-lift" | "flange-climb" | "reengage" | "off-rail"
    value: float


@dataclass(slots=True, eq=False)
class EventModel:
    """What the derailment tests need of the vehicle (fixed per layer).

    names : wheel names; side : (n,) +1 left, −1 right wheel; flange_tip_w : (n,) [m] the
    flange tip as w along X2 (NaN: no flange known); climbed, lifted : (n,) bool scratch of the
    compiled test.
    """

    names: tuple
    side: np.ndarray
    flange_tip_w: np.ndarray
    climbed: np.ndarray
    lifted: np.ndarray


def event_model(names, side_sign, flange_tip_w: np.ndarray) -> EventModel:
    n = len(names)
    return EventModel(tuple(names), np.ascontiguousarray(np.asarray(side_sign, dtype=float)),
                      flange_tip_w, np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_))


def contact_events(names, time: float, lifting: np.ndarray, landing: np.ndarray,
                   lift_lambda: np.ndarray, gap: np.ndarray) -> list[LiftEvent]:
    """The lift events (value: the dropped row's λ [N]) and the re-engage events (value: the
    gap [m]) of one step, lifts first."""
    out = [LiftEvent(time, int(i), names[i], "lift", float(lift_lambda[i]))
           for i in np.flatnonzero(lifting)]
    out += [LiftEvent(time, int(i), names[i], "reengage", float(gap[i]))
            for i in np.flatnonzero(landing)]
    return out


def derail_events_numpy(em: EventModel, time: float, engaged: np.ndarray, gap: np.ndarray,
                        w: np.ndarray) -> list[LiftEvent]:
    """Derailment: flange climb (the contact's w past the flange tip, §1.4.3; the flange is at
    w·side < 0, past the tip: w·side < tip·side) then a released wheel lifted beyond
    :data:`LIFT_DERAIL_GAP`. Each event ends the run."""
    tip = em.flange_tip_w
    side = em.side
    climbed = np.isfinite(tip) & (w * side < tip * side)
    out = []
    for i in np.flatnonzero(climbed) if climbed.any() else ():
        out.append(LiftEvent(time, int(i), em.names[i], "flange-climb", float(w[i])))
    lifted = ~engaged & (gap > LIFT_DERAIL_GAP)
    for i in np.flatnonzero(lifted) if lifted.any() else ():
        out.append(LiftEvent(time, int(i), em.names[i], "derail-lift", float(gap[i])))
    return out


def derail_events_compiled(em: EventModel, time: float, engaged: np.ndarray, gap: np.ndarray,
                           w: np.ndarray) -> list[LiftEvent]:
    """:func:`derail_events_numpy` with the tests as one compiled pass: nothing more when all
    is well (the events themselves are then made as there)."""
    if not derail_flags_kernel(w, gap, em.side, em.flange_tip_w, engaged, LIFT_DERAIL_GAP,
                               em.climbed, em.lifted):
        return []
    return derail_events_numpy(em, time, engaged, gap, w)


@_jit
def derail_flags_kernel(w, gap, side, tip, engaged, lift_gap, climbed, lifted):
    """The derailment tests of :func:`derail_events_numpy` in one pass: ``climbed`` = contact
    past the flange tip (``w·side < tip·side``, tip known), ``lifted`` = released wheel with
    gap > lift_gap; returns how many wheels have either."""
    count = 0
    for i in range(w.shape[0]):
        c = np.isfinite(tip[i]) and w[i] * side[i] < tip[i] * side[i]
        lf = (not engaged[i]) and gap[i] > lift_gap
        climbed[i] = c
        lifted[i] = lf
        if c or lf:
            count += 1
    return count


def contact_transitions(active: np.ndarray, sec: dict | None, active2: np.ndarray,
                        in_contact: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(touching, lifting) (n,) bool of one step: a wheel touches where its main row carries
    (``active``) or its second contact of a two-point pair does (``sec["wheel"][active2]``);
    it lifts where it was in contact (``in_contact``) and neither of its contacts carries (a
    tread released while its flange carries is a one-point contact, not a lift)."""
    touching = active.copy()
    if sec is not None:
        touching[sec["wheel"][active2]] = True
    return touching, in_contact & ~touching


def climb_check_w(w: np.ndarray, sec: dict | None, active2: np.ndarray) -> np.ndarray:
    """The contact point's w (n,) [m] that the flange-climb test judges: the flange-side point
    where a wheel's second contact carries, else the main contact's."""
    w_check = np.asarray(w)
    if sec is not None:
        w_check = w_check.copy()
        w_check[sec["wheel"][active2]] = sec["w"][active2]
    return w_check
