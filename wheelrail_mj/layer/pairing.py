"""Two-point pairing (part of stage 3, docs/architecture.md): which wheels have a second contact
this step, as three selections over the contact search's candidates, each in a readable numpy
version and a compiled one of the same signature (chosen once by the layer):

* :func:`pair_possible_numpy` / :func:`pair_possible_compiled`: the quick test before the
  pairing (may any wheel's two least-gap minima form a pair?);
* :func:`pairs_numpy` / :func:`pairs_compiled`: ``second_contact.pair_contacts`` (the two
  least-gap minima paired, keeping identities);
* :func:`pair_tail_numpy` / :func:`pair_tail_compiled`: ``second_contact.keep_distinct_angles``
  (where the angles are given) and ``role_switched``, with the flags the layer branches on;
* :func:`pair_contacts`: the three in sequence with the contact evaluations at the paired w
  (``contact_at``, packed where the packed geometry applies), and :func:`switch_roles`, the
  contact state a role switch carries over.

The compiled kernels are the same comparisons (selections, no arithmetic but |Δw| and
|Δangle|): their outputs equal the numpy functions' exactly (tests/test_perf_glue2.py,
tests/test_perf_kernels2.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wheelrail_mj import geometry as _geometry_mod
from wheelrail_mj import second_contact as _sc
from wheelrail_mj.jit import jit as _jit
from wheelrail_mj.kernels.layout import O_ANGLE, O_NCAND, O_VALID

# Nodes of the per-wheel table of the profile's slope angle atan ρ'(w) of the quick test
SLOPE_TABLE_NODES = 4096


@dataclass(slots=True, eq=False)
class PairModel:
    """What the pairing needs of the layer: ``n`` wheels, the contact ``surfaces`` (the wheel
    profiles of the slope table), ``scratch`` an (n,) NaN placeholder of the kernels' unused
    inputs, and ``slope_table`` (angles (n, nodes) [rad], first w (n,) [m], 1 / step (n,)
    [1/m]), made on first use (None until then and after a reset)."""

    n: int
    surfaces: Any
    scratch: np.ndarray
    slope_table: tuple | None = None
    # the bound versions of the three selections (the layer's _bind_stages) and what the
    # contact evaluations at a paired w read: the geometry module, the packed buffers (None:
    # the numpy path)
    possible: Any = None
    pairs: Any = None
    tail: Any = None
    geometry: Any = None
    geo: Any = None


def slope_table(pm: PairModel) -> tuple:
    """The slope-angle table of :class:`PairModel`, made once."""
    tab = pm.slope_table
    if tab is None:
        S = pm.surfaces
        top = SLOPE_TABLE_NODES - 1
        grid = S.w_lo[:, None] + (S.w_hi - S.w_lo)[:, None] * np.linspace(0.0, 1.0,
                                                                          SLOPE_TABLE_NODES)
        tab = pm.slope_table = (
            np.ascontiguousarray(np.arctan(S.wheel_fast.eval(grid)[1])),
            np.ascontiguousarray(S.w_lo, dtype=float),
            np.ascontiguousarray(float(top) / (S.w_hi - S.w_lo), dtype=float))
    return tab


def _candidates_apart(cp: Any, eligible: np.ndarray):
    """The wheels whose two least-gap candidates are both within the window, and which of them
    are at least SECOND_CONTACT_MIN_SEPARATION apart: (idx, w0, w1, far), or None."""
    cw, cg = cp.candidate_w, cp.candidate_gap
    win = _sc.SECOND_CONTACT_WINDOW
    ok = eligible & (cg[:, 1] <= win) & (cg[:, 0] <= win)
    if not ok.any():
        return None
    idx = np.flatnonzero(ok)
    w0, w1 = cw[idx, 0], cw[idx, 1]
    far = np.abs(w1 - w0) >= _sc.SECOND_CONTACT_MIN_SEPARATION
    if not far.any():
        return None
    return idx, w0, w1, far


def pair_possible_numpy(pm: PairModel, cp: Any, eligible: np.ndarray) -> bool:
    """Quick test before the pairing: may any wheel's two least-gap minima form a pair (both
    within the window, far enough apart, contact angles different enough)? The angles from the
    slope table: the two points of one wheel share its roll, so their contact angles differ by
    the difference of the profile angles."""
    near = _candidates_apart(cp, eligible)
    if near is None:
        return False
    idx, w0, w1, far = near
    ang, lo, inv = slope_table(pm)
    top = SLOPE_TABLE_NODES - 1
    # (both candidates are finite where their gaps passed the window test)
    i0 = np.minimum(np.maximum(((w0 - lo[idx]) * inv[idx]).astype(np.intp), 0), top)
    i1 = np.minimum(np.maximum(((w1 - lo[idx]) * inv[idx]).astype(np.intp), 0), top)
    # 0.8: the table's grid (130 mm / 4096) and the contact angle's deviation from the
    # profile angle at a point off the exact root leave this much margin
    da = np.abs(ang[idx, i1] - ang[idx, i0])
    return bool((far & (da >= 0.8 * _sc.SECOND_CONTACT_MIN_ANGLE)).any())


def pair_possible_compiled(pm: PairModel, cp: Any, eligible: np.ndarray) -> bool:
    """:func:`pair_possible_numpy` as one compiled pass (:func:`pair_possible_kernel`); before
    the table exists, the numpy window and separation tests decide whether it is made."""
    if pm.slope_table is None and _candidates_apart(cp, eligible) is None:
        return False
    ang, lo, inv = slope_table(pm)
    return pair_possible_kernel(
        cp.candidate_w, cp.candidate_gap, eligible, ang, lo, inv, _sc.SECOND_CONTACT_WINDOW,
        _sc.SECOND_CONTACT_MIN_SEPARATION, 0.8 * _sc.SECOND_CONTACT_MIN_ANGLE)


def pairs_numpy(pm: PairModel, cp: Any, eligible: np.ndarray,
                prev: _sc.ContactPairs | None) -> _sc.ContactPairs:
    """:func:`second_contact.pair_contacts`."""
    return _sc.pair_contacts(cp, eligible, prev)


def pairs_compiled(pm: PairModel, cp: Any, eligible: np.ndarray,
                   prev: _sc.ContactPairs | None) -> _sc.ContactPairs:
    """:func:`second_contact.pair_contacts` as one compiled call
    (:func:`pair_contacts_kernel`)."""
    n = pm.n
    main_w, second_w = np.empty(n), np.empty(n)
    swapped = np.empty(n, dtype=np.bool_)
    nan = pm.scratch
    pair_contacts_kernel(
        cp.candidate_w, cp.candidate_gap, cp.w, eligible, prev is not None,
        nan if prev is None else prev.main_w, nan if prev is None else prev.second_w,
        _sc.SECOND_CONTACT_WINDOW, _sc.SECOND_CONTACT_MIN_SEPARATION, main_w, second_w,
        swapped)
    return _sc.ContactPairs(main_w, second_w, swapped)


def pair_tail_numpy(pm: PairModel, pairs: _sc.ContactPairs, prev: _sc.ContactPairs | None,
                    angle_m: np.ndarray | None, angle_2: np.ndarray | None,
                    w_least: np.ndarray | None) -> tuple:
    """``keep_distinct_angles`` (where ``angle_m`` is given: the main and second contact
    angles, the search's least-gap w) and ``role_switched``. Returns (pairs, switched (n,)
    bool, flags: bit 0 a second contact, 1 a switch, 2 a swap)."""
    if angle_m is not None:
        pairs = _sc.keep_distinct_angles(pairs, angle_m, np.asarray(angle_2),
                                         np.asarray(w_least))
    switched = _sc.role_switched(prev, pairs)
    flags = ((1 if pairs.has_second.any() else 0) | (2 if switched.any() else 0)
             | (4 if pairs.swapped.any() else 0))
    return pairs, switched, flags


def pair_tail_compiled(pm: PairModel, pairs: _sc.ContactPairs, prev: _sc.ContactPairs | None,
                       angle_m: np.ndarray | None, angle_2: np.ndarray | None,
                       w_least: np.ndarray | None) -> tuple:
    """:func:`pair_tail_numpy` as one compiled call (:func:`pair_tail_kernel`)."""
    n = pm.n
    nan = pm.scratch
    out = _sc.ContactPairs(np.empty(n), np.empty(n), np.empty(n, dtype=np.bool_))
    switched = np.empty(n, dtype=np.bool_)
    do = angle_m is not None
    flags = pair_tail_kernel(
        pairs.main_w, pairs.second_w, pairs.swapped, do, angle_m if do else nan,
        angle_2 if do else nan, w_least if do else nan, prev is not None,
        nan if prev is None else prev.main_w, nan if prev is None else prev.second_w,
        _sc.SECOND_CONTACT_MIN_ANGLE, out.main_w, out.second_w, out.swapped, switched)
    return out, switched, flags


def contact_at_packed(pm: PairModel, x_loc: np.ndarray, RG_loc: np.ndarray, w: np.ndarray,
                      out: tuple) -> np.ndarray:
    """geometry.contact_at (numba) into the preallocated ``out``; returns its packed rows."""
    g = pm.geo
    kd = g.kd
    g.gk.contact_at_kernel(kd.pairs, kd.WC, kd.RC, x_loc, RG_loc, w, *out)
    return out[0]


def _pair_unpacked(pm: PairModel, buf: tuple) -> Any:
    """geometry.unpack_contact of the second contacts' packed buffer (``buf``: its rows and
    candidate arrays, the same arrays every step): views made once, the two derived copies
    (n_candidates, valid) refreshed."""
    g = pm.geo
    f2 = g.f2
    if f2 is None or f2.candidate_w is not buf[1]:
        f2 = g.f2 = pm.geometry.unpack_contact(*buf)
        return f2
    object.__setattr__(f2, "n_candidates", buf[0][:, O_NCAND].astype(np.intp))
    object.__setattr__(f2, "valid", buf[0][:, O_VALID] != 0.0)
    return f2


def pair_contacts(pm: PairModel, cp: Any, x_loc: np.ndarray, RG_loc: np.ndarray,
                  eligible: np.ndarray, prev: _sc.ContactPairs | None,
                  packed: np.ndarray | None = None) -> tuple:
    """Two-point contact (:mod:`wheelrail_mj.second_contact`): pair the search's two least-gap
    minima of the ``eligible`` wheels, keeping the identities of ``prev`` (last step's pairs);
    where the main contact is not the search's least gap it is re-evaluated at its w
    (``contact_at``). ``packed``: the packed geometry's rows behind ``cp`` (its fields are
    views of them): the main contact is then rewritten in place and ``cp`` itself returned.

    Returns (cp, pairs (None: no second contact), the pairs to keep for the next step, the
    second contacts' ContactPoints (None where none was evaluated), switched (n,) bool or
    None where no role switched)."""
    if not eligible.any() or (prev is None and not pm.possible(pm, cp, eligible)):
        return cp, None, None, None, None
    pairs = pm.pairs(pm, cp, eligible, prev)
    angle_m = angle_2 = w_least = None  # the tail's angle test only where pairs exist
    rows_m = f2 = None
    if pairs.has_second.any():
        has = pairs.has_second
        w2 = np.where(has, pairs.second_w, pairs.main_w)
        if packed is not None:
            g = pm.geo
            if g.pair_bufs is None:
                g.pair_bufs = (pm.geometry.new_packed(pm.n), pm.geometry.new_packed(pm.n))
            bm, b2 = g.pair_bufs
            rows_m = contact_at_packed(pm, x_loc, RG_loc, pairs.main_w, bm)
            contact_at_packed(pm, x_loc, RG_loc, w2, b2)
            f2 = _pair_unpacked(pm, b2)
            angle_m = rows_m[:, O_ANGLE]
        else:
            fm = pm.geometry.contact_at(pm.surfaces, x_loc, RG_loc, pairs.main_w)
            f2 = pm.geometry.contact_at(pm.surfaces, x_loc, RG_loc, w2)
            angle_m = np.asarray(fm.contact_angle)
        angle_2, w_least = f2.contact_angle, cp.w
    pairs, switched, flags = pm.tail(pm, pairs, prev, angle_m, angle_2, w_least)
    sw = switched if flags & 2 else None
    if not flags & 1:
        return cp, None, None, f2, sw
    if flags & 4:
        if rows_m is not None:
            packed[pairs.swapped] = rows_m[pairs.swapped]
        else:
            cp = _geometry_mod.replace_wheels(cp, fm, pairs.swapped)
    return cp, pairs, pairs, f2, sw


def switch_roles(switched: np.ndarray, normal_prev: np.ndarray, second_prev: np.ndarray,
                 engaged: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where a pair's main contact continues last step's second one (``switched``), the two
    contacts' λ histories (the Hertz load of (1.30)) and the engaged state follow them.
    Returns (normal_prev, second_prev, engaged)."""
    sp = second_prev.copy()
    second_prev = np.where(switched, np.nan_to_num(normal_prev), sp)
    normal_prev = np.where(switched, sp, normal_prev)
    engaged = np.where(switched, sp > 0, engaged)
    return normal_prev, second_prev, engaged


@_jit
def pair_contacts_kernel(cw, cg, w, eligible, has_prev, prev_main, prev_second, window,
                         min_sep, main_w, second_w, swapped):
    """:func:`wheelrail_mj.second_contact.pair_contacts` written out per wheel (same rules:
    the main contact nearest last step's main w, the second nearest last step's second w or
    the least-gap other candidate; a pair needs both gaps ≤ ``window`` and ≥ ``min_sep``
    apart). Outputs main_w, second_w (NaN: unpaired), swapped (n,)."""
    n, K = cw.shape
    for i in range(n):
        im = 0
        is_ = 1
        if K < 2:
            main_w[i] = w[i]
            second_w[i] = np.nan
            swapped[i] = False
            continue
        if has_prev:
            track = eligible[i] and np.isfinite(prev_main[i])
            if track:
                best = np.inf
                im = 0
                for c in range(K):
                    dv = abs(cw[i, c] - prev_main[i]) if np.isfinite(cw[i, c]) else np.inf
                    if dv < best:
                        best = dv
                        im = c
            else:
                im = 0
            if track and np.isfinite(prev_second[i]):
                best = np.inf
                is_ = 0
                for c in range(K):
                    if c == im or not np.isfinite(cw[i, c]):
                        continue
                    dv = abs(cw[i, c] - prev_second[i])
                    if dv < best:
                        best = dv
                        is_ = c
            else:
                is_ = 1 if im == 0 else 0
        wm = cw[i, im]
        ws = cw[i, is_]
        gm = cg[i, im]
        gs = cg[i, is_]
        pair = (eligible[i] and np.isfinite(ws) and np.isfinite(gs) and np.isfinite(gm)
                and max(gm, gs) <= window and abs(ws - wm) >= min_sep)
        main_w[i] = wm if pair else w[i]
        second_w[i] = ws if pair else np.nan
        swapped[i] = pair and im != 0


@_jit
def pair_tail_kernel(main_w, second_w, swapped, do_angles, angle_m, angle_2, w_least,
                     has_prev, prev_main, prev_second, min_angle, out_main, out_second,
                     out_swapped, switched):
    """:func:`wheelrail_mj.second_contact.keep_distinct_angles` (where ``do_angles``: unpair
    the wheels whose two contact angles differ by less than ``min_angle``, they keep
    ``w_least``) then :func:`~wheelrail_mj.second_contact.role_switched` against last step's
    pairs (``has_prev``; ``prev_main``, ``prev_second`` (n,)), written out per wheel (same
    rules). Outputs (n,): the pairs' main_w, second_w (NaN: unpaired), swapped, and switched.

    Returns
    -------
    flags : int   bit 0: a wheel has a second contact, bit 1: one switched, bit 2: one swapped
    """
    n = main_w.shape[0]
    flags = 0
    for i in range(n):
        has = np.isfinite(second_w[i])
        keep = has
        if do_angles:
            keep = has and abs(angle_2[i] - angle_m[i]) >= min_angle
            out_main[i] = main_w[i] if keep else w_least[i]
            out_second[i] = second_w[i] if keep else np.nan
            out_swapped[i] = swapped[i] and keep
        else:
            out_main[i] = main_w[i]
            out_second[i] = second_w[i]
            out_swapped[i] = swapped[i]
        sw = False
        if has_prev and np.isfinite(prev_second[i]):
            sw = abs(out_main[i] - prev_second[i]) < abs(out_main[i] - prev_main[i])
        switched[i] = sw
        if keep:
            flags |= 1
        if sw:
            flags |= 2
        if out_swapped[i]:
            flags |= 4
    return flags


@_jit
def pair_possible_kernel(cw, cg, eligible, ang, lo, inv, window, min_sep, min_angle):
    """:func:`pair_possible_numpy` in one pass: may any eligible wheel's two
    least-gap candidates form a pair (both gaps ≤ ``window`` [m], ≥ ``min_sep`` [m] apart,
    profile slope angles from the table ``ang`` (n, nt) [rad] differing by ≥ ``min_angle``)?

    cw, cg : (n, K) candidate w [m] and gaps [m], sorted by gap; eligible : (n,) bool;
    lo, inv : (n,) the table's first w [m] and 1 / its step [1/m]."""
    n = cw.shape[0]
    if cw.shape[1] < 2:
        return False
    top = ang.shape[1] - 1
    for i in range(n):
        if not (eligible[i] and cg[i, 1] <= window and cg[i, 0] <= window):
            continue
        w0 = cw[i, 0]
        w1 = cw[i, 1]
        if not abs(w1 - w0) >= min_sep:
            continue
        # int() truncates toward zero like numpy's astype(intp)
        i0 = min(max(int((w0 - lo[i]) * inv[i]), 0), top)
        i1 = min(max(int((w1 - lo[i]) * inv[i]), 0), top)
        if abs(ang[i, i1] - ang[i, i0]) >= min_angle:
            return True
    return False
