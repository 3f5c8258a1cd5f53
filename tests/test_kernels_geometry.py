"""numba contact-search kernel vs the numpy reference of geometry.py (same algorithm, §1.2.1)."""

from __future__ import annotations

import numpy as np
import pytest

from wheelrail_mj import geometry as g
from wheelrail_mj import kernels
from wheelrail_mj.profiles import s1002, uic60
from wheelrail_mj.wheelset import _replicate, solve_wheelset, wheelset_pose, wheelset_setup

FIELDS = ("w", "theta", "Q", "P", "gap", "T", "R", "tan_alpha", "contact_angle",
          "rolling_radius", "curvature_wheel_rolling", "curvature_wheel_lateral",
          "curvature_rail_lateral", "candidate_w", "candidate_gap")


@pytest.fixture(scope="module")
def setup():
    return wheelset_setup(s1002(), uic60(), inclination="1:40", gauge=1.435, flange_back=1.360,
                          r0=0.46)


def _poses(st, rng, m):
    """m wheelsets at random lateral shifts ±9 mm (across all jumps), yaw ±30 mrad, each at its
    touching roll and height, then lifted/pressed by ±0.2 mm and rolled by ±5 mrad."""
    u2 = rng.uniform(-0.009, 0.009, m)
    yaw = rng.uniform(-0.03, 0.03, m)
    sol = solve_wheelset(st, u2, yaw)
    x, RG, _ = wheelset_pose(sol.u2, sol.z + rng.uniform(-2e-4, 2e-4, m),
                             sol.roll + rng.uniform(-5e-3, 5e-3, m), sol.yaw,
                             st.half_tape_distance)
    return x.reshape(-1, 3), RG.reshape(-1, 3, 3)


def _compare(a, b):
    # Same brackets, same iteration; the spline pieces are evaluated by Horner in the kernel and
    # by a power sum in numpy (~1e-16 relative per evaluation). Roots stop where |f| < 1e-9:
    # if rounding moves |f| across that tolerance the two stop one Newton step apart, and the
    # roots then differ by up to tol/f' (f' ≳ 1 per m here) = 1e-9 m; the quantities at the
    # root move with it (slope ~ 1 for Q, ~ curvature·1e-9 ≲ 1e-7 for angles, ~ 100 1/m per m
    # for curvatures' derivatives over the tightest S1002 radius). Tolerances: 1e-9 m on
    # positions, 1e-9·(derivative) elsewhere; observed differences are ~1e-15.
    tol = {"w": 1e-9, "theta": 1e-8, "Q": 1e-9, "P": 1e-9, "gap": 1e-12, "T": 1e-7,
           "R": 1e-7, "tan_alpha": 1e-7, "contact_angle": 1e-7, "rolling_radius": 1e-9,
           "curvature_wheel_rolling": 1e-9, "curvature_wheel_lateral": 1e-4,
           "curvature_rail_lateral": 1e-4, "candidate_w": 1e-9, "candidate_gap": 1e-12}
    for f in FIELDS:
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), atol=tol[f], rtol=0,
                                   err_msg=f)
    np.testing.assert_array_equal(a.n_candidates, b.n_candidates)
    np.testing.assert_array_equal(a.valid, b.valid)


def test_numba_matches_numpy_random_poses(setup):
    rng = np.random.default_rng(20261214)
    m = 40
    x, RG = _poses(setup, rng, m)
    S = _replicate(setup.surfaces, m)
    a = g.solve_contact(S, x, RG, backend="numba")
    b = g.solve_contact(S, x, RG, backend="numpy")
    _compare(a, b)
    assert (a.n_candidates >= 2).any()  # the set includes poses with several gap minima
    # warm-started from a perturbed previous step: same answer on both backends
    x2 = x + np.array([0.0, 2e-5, 0.0])
    _compare(g.solve_contact(S, x2, RG, warm=a, backend="numba"),
             g.solve_contact(S, x2, RG, warm=b, backend="numpy"))
    # contact_at at arbitrary circles (the flange contact of §1.4.3 uses it)
    w = a.w + rng.uniform(-3e-3, 3e-3, a.w.size)
    _compare(g.contact_at(S, x, RG, w, backend="numba"),
             g.contact_at(S, x, RG, w, backend="numpy"))


def test_packed_entry_point_and_buffers(setup):
    rng = np.random.default_rng(5)
    x, RG = _poses(setup, rng, 6)
    S = _replicate(setup.surfaces, 6)
    bufs = [g.new_packed(12), g.new_packed(12)]
    prev = g.solve_contact_packed(S, x, RG, out=bufs[0])
    cur = g.solve_contact_packed(S, x + [0.0, 1e-5, 0.0], RG, prev[1], out=bufs[1])
    assert cur[0] is bufs[1][0]
    ref = g.solve_contact(S, x + [0.0, 1e-5, 0.0], RG, backend="numpy")
    _compare(g.unpack_contact(*cur), ref)


def test_backend_selection(monkeypatch):
    with pytest.raises(ValueError, match="backend='fortran'"):
        kernels.resolve_backend("fortran")
    monkeypatch.setenv("WHEELRAIL_BACKEND", "numpy")
    assert kernels._env_default() == "numpy"
    monkeypatch.setenv("WHEELRAIL_BACKEND", "cuda")
    with pytest.raises(ValueError, match="WHEELRAIL_BACKEND='cuda'"):
        kernels._env_default()


def test_coarse_scan_finds_the_fine_scan_brackets(setup):
    """The pruned scan (stride 4) gives the fine scan's (stride 1 = numpy) contact and every
    candidate below max(h1_min, 0) + CANDIDATE_MARGIN, on random poses and along a slow sweep
    across the three contact jumps of S1002/UIC60 (whose minima sit in the nearly conformal
    tread region, where the coarse cells must be refined)."""
    rng = np.random.default_rng(11)
    m = 60
    x, RG = _poses(setup, rng, m)
    y = np.linspace(-0.0095, 0.0095, 191)
    sol = solve_wheelset(setup, -y)
    xs, RGs, _ = wheelset_pose(sol.u2, sol.z, sol.roll, sol.yaw, setup.half_tape_distance)
    x = np.concatenate([x, xs.reshape(-1, 3)])
    RG = np.concatenate([RG, RGs.reshape(-1, 3, 3)])
    S = _replicate(setup.surfaces, x.shape[0] // 2)
    fine = g.unpack_contact(*g.solve_contact_packed(S, x, RG, scan_stride=1))
    coarse = g.unpack_contact(*g.solve_contact_packed(S, x, RG, scan_stride=4))
    # same brackets refined by the same iteration: identical to rounding
    np.testing.assert_array_equal(coarse.w, fine.w)
    np.testing.assert_array_equal(coarse.valid, fine.valid)
    thr = np.maximum(np.nanmin(fine.candidate_gap, axis=1), 0.0) + g.CANDIDATE_MARGIN
    keep = fine.candidate_gap < thr[:, None]
    np.testing.assert_array_equal(np.where(keep, fine.candidate_w, 0.0),
                                  np.where(keep, coarse.candidate_w, 0.0))
    assert (np.sum(keep, axis=1) >= 2).any()  # two minima in reach: the jumps are in the set
