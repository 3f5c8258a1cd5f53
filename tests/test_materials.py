"""Wheels of different materials (per-wheel E, ν of the MJCF annotations): each wheel gets the
Hertz ellipse and the Kalker stiffnesses of its own material, on every path."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from wr_models import wheelset_vehicle

from wheelrail_mj.mechanics import creep_forces
from wheelrail_mj.mechanics.hertz import effective_modulus, hertz_contact
from wheelrail_mj.simulation import Simulation

# wheel L: the reference worked example's steel; wheel R: a different material
E_STEEL, NU_STEEL = 2.1e11, 0.3
E_OTHER, NU_OTHER = 1.7e11, 0.26


def test_per_contact_materials_give_each_its_own_ellipse():
    # README worked example (r = 0.46 m flat transverse, rail crown 0.30 m, N = 100 kN, steel
    # E = 210 GPa, ν = 0.3 both): a = 7.162 mm, b = 5.387 mm, p0 = 1238 MPa. Hertz (Johnson
    # §4.2) at fixed curvatures and N: a, b ∝ E*^(-1/3), p0 ∝ E*^(2/3), so the second contact's
    # ellipse follows from the first by the ratio of the contact moduli, in closed form.
    N = np.array([1.0e5, 1.0e5])
    h = hertz_contact(N, 1 / 0.46, 0.0, 1 / 0.30, E_wheel=np.array([E_STEEL, E_OTHER]),
                      nu_wheel=np.array([NU_STEEL, NU_OTHER]), E_rail=E_STEEL,
                      nu_rail=NU_STEEL)
    e1 = 1.0 / (2 * (1 - NU_STEEL**2) / E_STEEL)
    e2 = 1.0 / ((1 - NU_OTHER**2) / E_OTHER + (1 - NU_STEEL**2) / E_STEEL)
    s = (e1 / e2) ** (1.0 / 3.0)
    # the reference gives 4 significant digits: 1e-3 as in test_hertz.py
    for got, ref in ((h.a, 7.162e-3), (h.b, 5.387e-3)):
        assert got[0] == pytest.approx(ref, rel=1e-3)
        assert got[1] == pytest.approx(ref * s, rel=1e-3)
    assert h.p0[1] == pytest.approx(1238e6 / s**2, rel=1e-3)
    # the similarity itself is exact (same curvatures, same table node): to rounding
    assert h.a[1] / h.a[0] == pytest.approx(s, rel=1e-12)
    assert effective_modulus(E_OTHER, NU_OTHER, E_STEEL, NU_STEEL) == pytest.approx(e2, rel=1e-15)


def test_per_contact_shear_modulus_in_every_law():
    # Kalker (1.30): k11 = G ab c11 with each contact's own G; two contacts of the same ellipse
    # and ν but G1 ≠ G2 have k11 in the ratio G1/G2 (exact), for every law's stiffnesses.
    a, b, N = np.full(2, 6e-3), np.full(2, 4e-3), np.full(2, 7e4)
    G = np.array([8.0e10, 6.0e10])
    xi = np.full(2, 1e-4)
    for law in ("linear", "shen-hedrick-elkins", "fastsim", "polach"):
        f = creep_forces(xi, 0 * xi, 0 * xi, N, a, b, G=G, nu=0.28, mu=0.3, law=law)
        assert f.k11[0] / f.k11[1] == pytest.approx(G[0] / G[1], rel=1e-12), law
        # and each contact equals a scalar-G call with its own G (same equations)
        for i in range(2):
            fi = creep_forces(xi[i:i + 1], 0 * xi[:1], 0 * xi[:1], N[:1], a[:1], b[:1],
                              G=float(G[i]), nu=0.28, mu=0.3, law=law, backend="numpy")
            assert f.fx[i] == pytest.approx(fi.fx[0], rel=1e-12), law


def _mixed_vehicle():
    v = wheelset_vehicle()
    return dataclasses.replace(v, E=np.array([E_STEEL, E_OTHER]),
                               nu=np.array([NU_STEEL, NU_OTHER]))


@pytest.mark.parametrize("fast", [True, False])
@pytest.mark.parametrize("normal", ["equality", "contact"])
@pytest.mark.parametrize("law", ["shen-hedrick-elkins", "fastsim"])
def test_wheelset_of_two_materials_runs(fast, normal, law):
    # A centred wheelset on straight track: both wheels have the same curvatures, so by Hertz
    # similarity a_R/a_L = (E*_L N_R / (E*_R N_L))^(1/3), with N the load the ellipse is built
    # from (the previous step's normal force, seed §1.3.2).
    sim = Simulation(_mixed_vehicle(), speed=10.0, dt=1e-3, normal=normal, creep_law=law,
                     fast=fast)
    prev = None
    for _ in range(30):
        sc = sim.step()
        assert sc is not None and sim.stopped is None
        if prev is None:
            prev = sc
            continue
        N_prev = prev.normal_force
        prev = sc
    assert np.all(np.isfinite(sc.creep_force)) and np.all(N_prev > 0)
    e_l = effective_modulus(E_STEEL, NU_STEEL, E_STEEL, NU_STEEL)
    e_r = effective_modulus(E_OTHER, NU_OTHER, E_STEEL, NU_STEEL)
    ratio = (e_l * N_prev[1] / (e_r * N_prev[0])) ** (1.0 / 3.0)
    # same curvature on both sides to the wheelset's symmetry: the contact positions agree to
    # 1e-6 m, which changes the curvatures by far less than the 1e-4 allowed here
    assert abs(abs(sc.w[0]) - abs(sc.w[1])) < 1e-6
    assert sc.semi_axes[1, 0] / sc.semi_axes[0, 0] == pytest.approx(ratio, rel=1e-4)
    assert sc.semi_axes[1, 1] / sc.semi_axes[0, 1] == pytest.approx(ratio, rel=1e-4)


def test_fused_contact_mechanics_per_contact_materials():
    # the one-call mechanics with per-contact E, ν (the numpy composition): each contact as a
    # call with its own scalar material. The ellipse: same equations, to rounding; the forces:
    # a scalar ν reads Kalker's coefficients from the cached fast table, a per-contact ν
    # interpolates them directly, which agree to 2e-4 (tests/test_kalker.py)
    from wheelrail_mj.kernels.mechanics import contact_mechanics

    n = 2
    v = np.array([[20.0, 0.01, 0.0], [20.0, -0.02, 0.0]])
    om = np.array([[0.0, -20.0 / 0.46, 0.05], [0.0, -20.01 / 0.46, -0.05]])
    T = np.tile(np.eye(3), (n, 1, 1))
    vf, N = np.full(n, 20.0), np.full(n, 6e4)
    curv = (np.full(n, 1 / 0.46), np.zeros(n), np.full(n, 1 / 0.3))
    E, nu = np.array([E_STEEL, E_OTHER]), np.array([NU_STEEL, NU_OTHER])
    G = E / (2 * (1 + nu))  # any per-contact G: here each wheel's own
    cm = contact_mechanics(v, om, T, vf, N, *curv, G=G, nu=nu, mu=0.3, law="fastsim",
                           E_wheel=E, nu_wheel=nu)
    for i in range(n):
        s = slice(i, i + 1)
        ci = contact_mechanics(v[s], om[s], T[s], vf[s], N[s], *(c[s] for c in curv),
                               G=float(G[i]), nu=float(nu[i]), mu=0.3, law="fastsim",
                               E_wheel=float(E[i]), nu_wheel=float(nu[i]), backend="numpy")
        assert cm.hertz.a[i] == pytest.approx(ci.hertz.a[0], rel=1e-12)
        assert cm.forces.fy[i] == pytest.approx(ci.forces.fy[0], rel=2e-4)
