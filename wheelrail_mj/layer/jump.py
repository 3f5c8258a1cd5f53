"""Contact-jump correction, stage 10 of the layer's step (docs/architecture.md): find the wheels
whose single contact point jumped since the last step and add, in the next step, the impulse
the kicks around the jump missed (:mod:`wheelrail_mj.contact_jump`: (1/2 − φ) h of the normal
force's jump and of the creep rows' forcing jump at one velocity, φ where in the step the jump
fell).

:class:`JumpTracker` holds what a jump in the next step needs (the points' w and the gap minima,
the creep rows, references to this step's λ, frames, points and creep gains) and the pending
kick. One per layer; a new one at every reset. numpy only: it runs on jump steps.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wheelrail_mj import contact_jump as _cj


class JumpTracker:
    """The contact-jump tracking of one layer.

    n : wheels; wheel_body : (n,) the wheels' bodies (where the kick acts); max_stiffness : the
    creep rows' h/τ bound below which they are trapezoidal (the correction is derived for θ);
    theta : their θ.
    """

    __slots__ = ("n", "wheel_body", "max_stiffness", "theta", "kick", "_w", "_cw", "_cg", "_x",
                 "_Jc", "_ref")

    def __init__(self, n: int, wheel_body: np.ndarray, max_stiffness: float,
                 theta: float) -> None:
        self.n = n
        self.wheel_body = wheel_body
        self.max_stiffness = max_stiffness
        self.theta = theta
        self.kick: np.ndarray | None = None  # (n, 6) the next step's kick, or None
        self._Jc: np.ndarray | None = None
        self._ref: tuple | None = None

    def apply_kick(self, d: Any, enabled: bool) -> None:
        """Add the pending kick to ``xfrc_applied`` on the wheel bodies (where enabled) and
        clear it."""
        kick = self.kick
        self.kick = None
        if kick is None or not enabled:
            return
        np.add.at(d.xfrc_applied, self.wheel_body, kick)

    def track(self, d: Any, f: Any, lam: np.ndarray, sec: dict | None, stiffness: np.ndarray,
              implicit_creep: bool) -> None:
        """Compare this step's contact points (step frame ``f``, λ of the carrying rows) with
        the last step's, set the next step's kick where one jumped, and keep this step's
        state. ``stiffness`` (n,): h/τ of each wheel's stiffest creep mode in this solve."""
        cp = f.cp
        Jc = f.Jc
        if (self._Jc is None or self._Jc.shape != Jc.shape
                or self._cw.shape != np.shape(cp.candidate_w)):
            self._w = np.empty(self.n)
            self._cw = np.empty(np.shape(cp.candidate_w))
            self._cg = np.empty(np.shape(cp.candidate_gap))
            self._x = np.empty(self.n)
            self._Jc = np.empty(Jc.shape)
            self._ref = None
        wheel_com = np.asarray(d.xipos)[self.wheel_body]
        if self._ref is not None:
            moved = np.abs(cp.w - self._w) > _cj.JUMP_MIN_DW
            if moved.any():
                self.kick = self._kick_of(f, lam, sec, wheel_com, stiffness, implicit_creep)
        np.copyto(self._w, cp.w)
        np.copyto(self._cw, cp.candidate_w)
        np.copyto(self._cg, cp.candidate_gap)
        np.copyto(self._x, stiffness)
        np.copyto(self._Jc, Jc)
        self._ref = (lam, f.nw, f.Qw, wheel_com, f.Tw, f.C, f.eps, f.speed,
                     None if sec is None else sec["wheel"])

    def _kick_of(self, f: Any, lam: np.ndarray, sec: dict | None, wheel_com: np.ndarray,
                 stiffness: np.ndarray, implicit_creep: bool) -> np.ndarray | None:
        """The kick correction of this step's jumps against the last step's state."""
        cp = f.cp
        lam0, nw0, Qw0, com0, Tw0, C0, eps0, speed0, sec0 = self._ref
        held = np.zeros(self.n, dtype=bool)
        for wheels in (sec0, None if sec is None else sec["wheel"]):
            if wheels is not None:
                held[wheels] = True
        phi = _cj.jump_phase(self._w, self._cw, self._cg, cp.w, cp.candidate_w,
                             cp.candidate_gap, held=held)
        # only where the creep rows are trapezoidal on both sides (max_stiffness)
        stiff = np.maximum(stiffness, self._x)
        ok = np.isfinite(phi) & (lam > 0) & (stiff <= self.max_stiffness)
        j = np.flatnonzero(ok) if implicit_creep else np.zeros(0, dtype=int)
        if j.size == 0:
            return None
        zero = np.zeros(j.size)
        nothing = np.zeros((j.size, 3))
        normal_jump = (
            _cj.contact_wrenches(lam[j], nothing, f.nw[j], f.Tw[j], f.Qw[j],
                                 wheel_com[j])[0]
            - _cj.contact_wrenches(lam0[j], nothing, nw0[j], Tw0[j], Qw0[j], com0[j])[0])
        # the creep rows' forcing jump at one velocity v: the creep force −E J_t v of the new
        # contact (its rows, gains E = ε C / V, point and frame) minus the old contact's
        qvel = f.qvel
        f_new = -np.einsum("nij,nj->ni", (f.eps[j] / f.speed[j])[:, None, None]
                           * f.C[j], np.einsum("nkv,v->nk", f.Jc[j], qvel))
        f_old = -np.einsum("nij,nj->ni", (eps0[j] / speed0[j])[:, None, None] * C0[j],
                           np.einsum("nkv,v->nk", self._Jc[j], qvel))
        creep_jump = (
            _cj.contact_wrenches(zero, f_new, f.nw[j], f.Tw[j], f.Qw[j],
                                 wheel_com[j])[1]
            - _cj.contact_wrenches(zero, f_old, nw0[j], Tw0[j], Qw0[j], com0[j])[1])
        kick = np.zeros((self.n, 6))
        kick[j] = _cj.kick_correction(phi[j], np.full(j.size, self.theta), normal_jump,
                                      creep_jump)
        return kick
