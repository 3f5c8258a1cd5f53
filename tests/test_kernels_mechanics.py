"""numba mechanics kernels vs the numpy reference (creepages, Hertz, Kalker, laws, FASTSIM)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from wheelrail_mj.kernels.mechanics import contact_mechanics, contact_mechanics_packed
from wheelrail_mj.mechanics import LAWS, creep_forces, creepages, hertz_contact
from wheelrail_mj.mechanics.fastsim import FastsimParams, fastsim

G, NU = 8.1e10, 0.3
# Same formulas operation by operation (tables, interpolation, Horner-free closed forms), so the
# two backends agree to rounding: 1e-12 relative leaves three orders of magnitude to the ~1e-15
# observed. FASTSIM sums its strips in another order (per strip inside the kernel, over all
# elements at once in numpy); its forces are compared to 1e-12 of μN, their natural scale.
RTOL = 1e-12


def _inputs(n=64, seed=20261214):
    rng = np.random.default_rng(seed)
    N = 6e4 + 3e4 * rng.standard_normal(n)
    N[:4] = [0.0, -1e3, 1.0, 2e5]  # lifted, pulled, nearly unloaded, heavy
    kw_lat = rng.uniform(-3.0, 3.0, n)
    kw_lat[4:8] = [-1 / 0.3 + 1e-6, -1 / 0.3, -40.0, 0.0]  # conformal / concave: clamped
    kr_lat = np.full(n, 1 / 0.3)
    kr_lat[8:10] = [80.0, 1 / 0.013]  # gauge corner: slender ellipses beyond the Kalker table
    xi = 2e-3 * rng.standard_normal((n, 3))
    xi[:, 2] *= 100.0  # spin [1/m]
    xi[10:14] = [[0, 0, 0], [1e-9, 0, 0], [0.05, -0.05, 5.0], [-0.3, 0.2, -20.0]]
    v = rng.standard_normal((n, 3))
    w = 10.0 * rng.standard_normal((n, 3))
    T = np.linalg.qr(rng.standard_normal((n, 3, 3)))[0]
    V = 30.0 * rng.standard_normal(n)
    V[14:16] = [0.0, 1e-4]  # standstill: the regularisation
    mu = rng.uniform(0.1, 0.5, n)
    return N, kw_lat, kr_lat, xi, v, w, T, V, mu


def _close(a, b, scale=None, err_msg=""):
    a, b = np.asarray(a, float), np.asarray(b, float)
    atol = 0.0 if scale is None else RTOL * np.asarray(scale, float)
    bad = ~(np.abs(a - b) <= RTOL * np.abs(b) + atol)
    assert not bad.any(), (err_msg, np.flatnonzero(bad), a[bad], b[bad])


def test_creepages_and_hertz_agree():
    N, kw_lat, kr_lat, xi, v, w, T, V, mu = _inputs()
    a = creepages(v, w, T, V, backend="numba")
    b = creepages(v, w, T, V, backend="numpy")
    for f in ("xi_x", "xi_y", "xi_sp", "speed"):
        _close(getattr(a, f), getattr(b, f), err_msg=f)
    a = hertz_contact(N, 1 / 0.46, kw_lat, kr_lat, backend="numba")
    b = hertz_contact(N, 1 / 0.46, kw_lat, kr_lat, backend="numpy")
    for f in ("a", "b", "p0", "approach", "a_over_b"):
        _close(getattr(a, f), getattr(b, f), err_msg=f)
    np.testing.assert_array_equal(a.conformal, b.conformal)
    assert a.conformal[4:7].all() and a.a[0] == 0.0 and np.isfinite(a.a_over_b).all()


@pytest.mark.parametrize("law", LAWS)
def test_creep_forces_agree_every_law(law):
    N, kw_lat, kr_lat, xi, *_ , mu = _inputs()
    h = hertz_contact(N, 1 / 0.46, kw_lat, kr_lat, backend="numpy")
    args = (xi[:, 0], xi[:, 1], xi[:, 2], N, h.a, h.b)
    a = creep_forces(*args, G=G, nu=NU, mu=mu, law=law, backend="numba")
    b = creep_forces(*args, G=G, nu=NU, mu=mu, law=law, backend="numpy")
    mu_n = mu * np.maximum(N, 0.0)
    for f in ("fx", "fy", "mz"):
        _close(getattr(a, f), getattr(b, f), scale=mu_n * (0.01 if f == "mz" else 1.0),
               err_msg=f)
    for f in ("saturation", "k11", "k22", "k23", "k33"):
        _close(getattr(a, f), getattr(b, f), scale=1e-9 if f == "saturation" else None,
               err_msg=f)


@pytest.mark.parametrize("law", LAWS)
def test_fused_call_equals_the_three_reference_functions(law):
    N, kw_lat, kr_lat, xi, v, w, T, V, mu = _inputs(seed=3)
    N = np.abs(N)
    args = (v, w, T, V, N, np.full(N.size, 1 / 0.46), kw_lat, kr_lat)
    a = contact_mechanics(*args, G=G, nu=NU, mu=mu, law=law, backend="numba")
    b = contact_mechanics(*args, G=G, nu=NU, mu=mu, law=law, backend="numpy")
    for part in ("creepages", "hertz", "forces"):
        pa, pb = getattr(a, part), getattr(b, part)
        for f in pb.__dataclass_fields__:
            if f == "conformal":
                np.testing.assert_array_equal(pa.conformal, pb.conformal)
                continue
            scale = mu * N if f in ("fx", "fy", "mz") else None
            _close(getattr(pa, f), getattr(pb, f), scale=scale, err_msg=f"{part}.{f}")
    # the packed buffer is reused in place
    out = np.empty((N.size, 18))
    assert contact_mechanics_packed(*args, G=G, nu=NU, mu=mu, law=law, out=out) is out


def test_reference_cases_on_the_kernel(reference_dir):
    # Hertz worked example of tests/reference/README.md (wheel r = 0.46 m flat, rail crown
    # 0.30 m, N = 100 kN, E = 210 GPa, ν = 0.3): a = 7.162 mm, b = 5.387 mm, p0 = 1238 MPa,
    # to the 0.1 %.
    h = hertz_contact(np.array([1.0e5]), 1 / 0.46, 0.0, 1 / 0.30, backend="numba")
    assert h.a[0] == pytest.approx(7.162e-3, rel=1e-3)
    assert h.b[0] == pytest.approx(5.387e-3, rel=1e-3)
    assert h.p0[0] == pytest.approx(1238e6, rel=1e-3)
    # CONTACT's FASTSIM check case (elliptic bound on CONTACT's 40 x 40 grid):
    # Fy/(μFn) = -0.6016 to the 2 %, and the same number as the numpy path.
    with open(reference_dir / "tangential_contact_check_values_CONTACT.csv") as f:
        row = {r["source"].split()[-1]: r for r in csv.DictReader(f)
               if r["source"].startswith("fastsim.inp")}["case3"]
    one = lambda s: np.array([float(s)])  # noqa: E731
    args = (one(row["cksi"]), one(row["ceta"]), one(row["cphi_per_mm"]) * 1e3, one(row["Fn_N"]),
            one(row["a_mm"]) * 1e-3, one(row["b_mm"]) * 1e-3)
    kw = dict(G=float(row["G_N_per_mm2"]) * 1e6, nu=float(row["nu"]), mu=float(row["mu"]),
              params=FastsimParams(40, 40, "elliptic", "grid", "projection"))
    fy_n = fastsim(*args, **kw, backend="numba")[1][0]
    fy_p = fastsim(*args, **kw, backend="numpy")[1][0]
    mu_fn = float(row["mu"]) * float(row["Fn_N"])
    assert fy_n / mu_fn == pytest.approx(float(row["F_over_muFn"]), rel=0.02)
    assert fy_n == pytest.approx(fy_p, rel=RTOL)


def test_bad_input_gives_the_reference_errors():
    N, kw_lat, kr_lat, xi, v, w, T, V, mu = (x[20:24] for x in _inputs())
    v = v.copy()
    v[2, 1] = np.nan
    with pytest.raises(ValueError, match="'v_material' contains NaN"):
        creepages(v, w, T, V, backend="numba")
    with pytest.raises(ValueError, match="'curvature_wheel_lateral' contains NaN"):
        hertz_contact(N, 1 / 0.46, np.array([0.0, np.nan, 0.0, 0.0]), kr_lat, backend="numba")
    h = hertz_contact(np.abs(N), 1 / 0.46, kw_lat, kr_lat)
    with pytest.raises(ValueError, match="'mu' must be ≥ 0"):
        creep_forces(xi[:, 0], xi[:, 1], xi[:, 2], N, h.a, h.b, G=G, nu=NU, mu=-mu,
                     backend="numba")
    with pytest.raises(ValueError, match="'v_material' contains NaN"):
        contact_mechanics(v, w, T, V, np.abs(N), np.full(4, 2.0), kw_lat, kr_lat, G=G, nu=NU,
                          mu=mu)
