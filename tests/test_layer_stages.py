"""The moved stages' two versions (wheelrail_mj/layer/): the compiled one against the numpy one
(the readable reference), and the forces against statics: the layer's xfrc_applied entries
(force at each body's centre of mass c, moment about c) must add up to the same resultant force
and moment about the world origin as the contact forces themselves (Σ f_i, Σ Q_i × f_i + m_i)."""

from __future__ import annotations

import numpy as np
import pytest

from wheelrail_mj.jit import AVAILABLE
from wheelrail_mj.layer import events, forces
from wheelrail_mj.layer.frame import StepFrame


class _Data:
    """The two MjData fields the force stages read and write."""

    def __init__(self, xipos: np.ndarray) -> None:
        self.xipos = xipos
        self.xfrc_applied = np.zeros((xipos.shape[0], 6))


def _frames(rng, n: int) -> np.ndarray:
    """n random right-handed orthonormal frames (rows T1, T2, T3)."""
    q, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    q[np.linalg.det(q) < 0, 2] *= -1.0
    return q


def _resultant(d: _Data) -> tuple[np.ndarray, np.ndarray]:
    f = d.xfrc_applied[:, :3]
    return f.sum(axis=0), (d.xfrc_applied[:, 3:] + np.cross(d.xipos, f)).sum(axis=0)


@pytest.mark.parametrize("seed", range(3))
def test_contact_forces_match_statics_and_each_other(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, nbody = 8, 6
    # wheels share bodies (a wheelset: both wheels on one body), as in the models
    fm = forces.ForceModel(carrier=rng.integers(1, nbody, n), wheel=rng.integers(1, nbody, n))
    xipos = rng.normal(0.0, 2.0, (nbody, 3))
    f = StepFrame()
    f.Tw = _frames(rng, n)
    f.nw = f.Tw[:, 2].copy()
    f.Qw = rng.normal(0.0, 2.0, (n, 3))
    f.rc = f.Qw - xipos[fm.carrier]
    f.rw = f.Qw - xipos[fm.wheel]
    lam = rng.uniform(0.0, 5e4, n)
    F = rng.normal(0.0, 1e4, (n, 3))
    # statics: normal λ n and creep F1 T1 + F2 T2 at Q, spin moment M3 T3
    fi = lam[:, None] * f.nw + F[:, 0:1] * f.Tw[:, 0] + F[:, 1:2] * f.Tw[:, 1]
    want_f = fi.sum(axis=0)
    want_m = (np.cross(f.Qw, fi) + F[:, 2:3] * f.Tw[:, 2]).sum(axis=0)
    versions = [forces.contact_forces_numpy] + ([forces.contact_forces_compiled]
                                                if AVAILABLE else [])
    got = []
    for fn in versions:
        d = _Data(xipos)
        fn(fm, f, d, lam, F)
        got_f, got_m = _resultant(d)
        # sums of ~16 terms of ≤ 1e5 N (× ≤ 10 m): 1e-9 relative is ~1e4 ulp of margin
        np.testing.assert_allclose(got_f, want_f, rtol=0, atol=1e-9 * 5e4 * n)
        np.testing.assert_allclose(got_m, want_m, rtol=0, atol=1e-9 * 5e5 * n)
        got.append(d.xfrc_applied)
    if len(got) == 2:
        # the same sums per body in another order: round-off of a few terms
        np.testing.assert_allclose(got[1], got[0], rtol=0, atol=1e-10 * 5e5)


@pytest.mark.skipif(not AVAILABLE, reason="numba not installed")
def test_second_contact_forces_versions_agree() -> None:
    rng = np.random.default_rng(7)
    m, nbody = 5, 4
    fm = forces.ForceModel(carrier=np.zeros(0, dtype=int), wheel=np.zeros(0, dtype=int))
    xipos = rng.normal(0.0, 2.0, (nbody, 3))
    normal = _frames(rng, m)[:, 2]
    sec = {"carrier": rng.integers(1, nbody, m), "wheel_body": rng.integers(1, nbody, m),
           "Q": rng.normal(0.0, 2.0, (m, 3)), "normal": np.ascontiguousarray(normal),
           "v_material": rng.normal(0.0, 0.5, (m, 3))}
    lam2 = rng.uniform(0.0, 2e4, m)
    prev = rng.uniform(0.0, 2e4, m)
    mu = rng.uniform(0.1, 0.4, m)
    out = []
    for normal_fn, friction_fn in ((forces.second_normal_numpy, forces.second_friction_numpy),
                                   (forces.second_normal_compiled,
                                    forces.second_friction_compiled)):
        d = _Data(xipos)
        normal_fn(fm, d, sec, lam2)
        ft = friction_fn(fm, d, sec, prev, mu)
        out.append((d.xfrc_applied.copy(), ft))
    # friction: μ N opposite the sliding velocity's tangential part (§1.4.3), both versions
    vt = sec["v_material"] - np.sum(sec["v_material"] * normal, axis=1)[:, None] * normal
    for _, ft in out:
        np.testing.assert_allclose(np.sum(ft * normal, axis=1), 0.0, atol=1e-9)
        np.testing.assert_array_less(np.sum(ft * vt, axis=1), 0.0)
    np.testing.assert_allclose(out[1][1], out[0][1], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out[1][0], out[0][0], rtol=0, atol=1e-10 * 1e5)


@pytest.mark.skipif(not AVAILABLE, reason="numba not installed")
def test_derail_event_versions_agree() -> None:
    rng = np.random.default_rng(3)
    n = 10
    side = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    tip = -side * 0.06  # the flange tip at w·side = −60 mm
    tip[3] = np.nan  # no flange known: never a climb
    em = events.event_model([f"w{i}" for i in range(n)], side, tip)
    for _ in range(20):
        w = -side * rng.uniform(0.0, 0.08, n)  # some past the tip
        gap = rng.uniform(-1e-4, 2 * events.LIFT_DERAIL_GAP, n)
        engaged = rng.random(n) < 0.5
        a = events.derail_events_numpy(em, 1.0, engaged, gap, w)
        b = events.derail_events_compiled(em, 1.0, engaged, gap, w)
        assert a == b
        climbed = {e.wheel for e in a if e.kind == "flange-climb"}
        assert climbed == {i for i in range(n) if np.isfinite(tip[i]) and abs(w[i]) > 0.06}
        lifted = {e.wheel for e in a if e.kind == "derail-lift"}
        assert lifted == {i for i in range(n)
                          if not engaged[i] and gap[i] > events.LIFT_DERAIL_GAP}
