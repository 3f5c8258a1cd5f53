"""``wheelrail contact-patch``: Hertz ellipse and creep forces of one contact patch.

Like CONTACT's single-patch mode: the normal force and either the principal radii or the
semi-axes, the materials, the creepages, μ and the law in; one JSON object out (or a CSV with
``--sweep``). SI units throughout.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys

import numpy as np

SIGNS = """\
sign convention (docs/conventions.md): creepages of the wheel relative to the rail, xi = v_Q.T1/V,
eta = v_Q.T2/V [-], phi = omega.T3/V [1/m]; forces ON THE WHEEL in the contact frame {T}:
fx_N along T1 (rolling direction), fy_N along T2 (lateral), mz_Nm about T3 (normal from the rail
into the wheel). Linear law: fx = -G ab c11 xi, fy = -G ab (c22 eta + sqrt(ab) c23 phi),
mz = G (ab)^1.5 (c23 eta - sqrt(ab) c33 phi). Radii: 'inf' for flat, negative for concave;
a is the semi-axis in the rolling direction."""


FN_MAX = 1e7  # [N] 50 times the heaviest wheel load (25 t axle: 123 kN): beyond is a unit slip
R_WHEEL_MIN, R_WHEEL_MAX = 0.05, 5.0  # [m] rolling radius: a wheel is convex along the track
MU_MAX = 2.0  # wheel/rail friction is 0.1-0.6; above 2 is no rail contact
SWEEP_MAX = 100_000  # points of --sweep


def add_arguments(p: argparse.ArgumentParser) -> None:
    from wheelrail_mj.cli import bounded, finite, number, positive
    from wheelrail_mj.mechanics.laws import DEFAULT_LAW, LAWS

    radius = number("a non-zero radius", lambda v: v != 0 and not math.isnan(v),
                    "a radius in metres, negative for concave, 'inf' for flat")
    poisson = number("a Poisson ratio in [0, 0.5)", lambda v: 0 <= v < 0.5,
                     "a number from 0 to below 0.5 (steel 0.3)")

    p.formatter_class = argparse.RawDescriptionHelpFormatter
    # let negative numbers in scientific notation (-6.25e-4) through as values, not options
    p._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-inf$")
    p.epilog = SIGNS
    p.add_argument("--fn", type=bounded(0.0, FN_MAX, "N"), required=True,
                   help="normal force N [N], ≥ 0")
    p.add_argument("--r-wheel", type=bounded(R_WHEEL_MIN, R_WHEEL_MAX, "m"),
                   help="wheel rolling radius [m]")
    p.add_argument("--r-wheel-transverse", type=radius, default=math.inf,
                   help="wheel profile radius [m] (inf: flat; negative: concave)")
    p.add_argument("--r-rail-transverse", type=radius,
                   help="rail profile radius [m] (UIC60 crown 0.3)")
    p.add_argument("--r-rail-rolling", type=radius, default=math.inf,
                   help="rail radius along the track [m] (inf: straight)")
    p.add_argument("--a", type=positive, help="semi-axis along the rolling direction [m] "
                   "(with --b, instead of the radii)")
    p.add_argument("--b", type=positive, help="lateral semi-axis [m]")
    p.add_argument("--E", type=positive, help="Young's modulus of both bodies [Pa] (2.1e11)")
    p.add_argument("--G", type=positive,
                   help="shear modulus of both bodies [Pa] (instead of --E)")
    p.add_argument("--nu", type=poisson, default=None,
                   help="Poisson ratio of both bodies (0.3)")
    p.add_argument("--E-wheel", type=positive)
    p.add_argument("--E-rail", type=positive)
    p.add_argument("--nu-wheel", type=poisson)
    p.add_argument("--nu-rail", type=poisson)
    p.add_argument("--creepage", type=finite, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("XI", "ETA", "PHI"), help="ξx [-], ξy [-], ξsp [1/m]")
    p.add_argument("--mu", type=bounded(0.0, MU_MAX), default=0.3, help="friction coefficient")
    p.add_argument("--law", choices=LAWS, default=DEFAULT_LAW)
    p.add_argument("--fastsim-bound", choices=("parabolic", "elliptic"), default="parabolic")
    p.add_argument("--sweep", nargs=4, metavar=("{xi,eta,phi}", "START", "STOP", "N"),
                   help="sweep one creepage, print CSV")


def _materials(args: argparse.Namespace) -> tuple[float, float, float, float]:
    from wheelrail_mj.cli import CommandError

    nu_both = 0.3 if args.nu is None else args.nu
    nu_w = args.nu_wheel if args.nu_wheel is not None else nu_both
    nu_r = args.nu_rail if args.nu_rail is not None else nu_both
    if args.E is not None and args.G is not None:
        raise CommandError("give --E or --G, not both")
    if args.G is not None:
        e_both = 2.0 * args.G * (1.0 + nu_both)
    else:
        e_both = 2.1e11 if args.E is None else args.E
    e_w = args.E_wheel if args.E_wheel is not None else e_both
    e_r = args.E_rail if args.E_rail is not None else e_both
    for name, v in (("E-wheel", e_w), ("E-rail", e_r)):
        if not (math.isfinite(v) and v > 0):
            raise CommandError(f"--{name} must be a positive modulus [Pa], got {v}")
    for name, v in (("nu-wheel", nu_w), ("nu-rail", nu_r)):
        if not 0.0 <= v <= 0.5:
            raise CommandError(f"--{name} must lie in [0, 0.5], got {v}")
    return e_w, nu_w, e_r, nu_r


def _curv(r: float | None, flag: str) -> float:
    from wheelrail_mj.cli import CommandError

    if r is None:
        raise CommandError(f"{flag} is required unless --a and --b are given")
    if r == 0.0 or math.isnan(r):
        raise CommandError(f"{flag} must be a non-zero radius [m] ('inf' for flat), got {r}")
    return 0.0 if math.isinf(r) else 1.0 / r


def evaluate(args: argparse.Namespace, creepage: np.ndarray) -> dict:
    """Ellipse and forces for creepages (k, 3); returns a dict of arrays/scalars."""
    from scipy.special import ellipk

    from wheelrail_mj.cli import CommandError
    from wheelrail_mj.mechanics import creep_forces, friction_work, hertz_contact
    from wheelrail_mj.mechanics.fastsim import FastsimParams
    from wheelrail_mj.mechanics.hertz import effective_modulus
    from wheelrail_mj.mechanics.kalker import kalker_coefficients

    if not math.isfinite(args.fn) or args.fn < 0:
        raise CommandError(f"--fn must be a finite normal force ≥ 0 [N], got {args.fn}")
    if not (math.isfinite(args.mu) and args.mu >= 0):
        raise CommandError(f"--mu must be ≥ 0, got {args.mu}")
    e_w, nu_w, e_r, nu_r = _materials(args)
    g_w, g_r = e_w / (2 * (1 + nu_w)), e_r / (2 * (1 + nu_r))
    G = 2 * g_w * g_r / (g_w + g_r)               # Kalker's combined constants
    nu = 0.5 * G * (nu_w / g_w + nu_r / g_r)
    e_star = effective_modulus(e_w, nu_w, e_r, nu_r)
    fn = np.array([args.fn])
    out: dict = {}
    if args.a is not None or args.b is not None:
        if args.a is None or args.b is None or not (args.a > 0 and args.b > 0):
            raise CommandError("--a and --b must both be given, > 0 [m]")
        a, b = np.array([args.a]), np.array([args.b])
        ratio = args.a / args.b
        if not 1e-3 <= ratio <= 1e3:
            raise CommandError(f"--a/--b ratio {ratio:g} is outside [1e-3, 1e3]")
        k = min(args.a, args.b) / max(args.a, args.b)
        p0 = 1.5 * args.fn / (math.pi * args.a * args.b)
        out.update(p0_Pa=p0, approach_m=p0 * min(args.a, args.b) * float(ellipk(1 - k * k))
                   / e_star, conformal=False)
    else:
        h = hertz_contact(fn, _curv(args.r_wheel, "--r-wheel"),
                          _curv(args.r_wheel_transverse, "--r-wheel-transverse"),
                          _curv(args.r_rail_transverse, "--r-rail-transverse"),
                          E_wheel=e_w, nu_wheel=nu_w, E_rail=e_r, nu_rail=nu_r,
                          curvature_rail_rolling=_curv(args.r_rail_rolling, "--r-rail-rolling"))
        a, b = h.a, h.b
        ratio = float(h.a_over_b[0])
        out.update(p0_Pa=float(h.p0[0]), approach_m=float(h.approach[0]),
                   conformal=bool(h.conformal[0]))
    c11, c22, c23, c33 = (float(c[0]) for c in kalker_coefficients(np.array([ratio]), nu))
    n = creepage.shape[0]
    params = FastsimParams(bound=args.fastsim_bound) if args.law == "fastsim" else None
    f = creep_forces(creepage[:, 0], creepage[:, 1], creepage[:, 2], np.full(n, args.fn),
                     np.full(n, a[0]), np.full(n, b[0]), G=G, nu=nu, mu=args.mu, law=args.law,
                     polach_params=params)
    tg = friction_work(f.fx, f.fy, f.mz, creepage[:, 0], creepage[:, 1], creepage[:, 2])
    out.update(a_m=float(a[0]), b_m=float(b[0]), a_over_b=ratio, c11=c11, c22=c22, c23=c23,
               c33=c33, G_Pa=G, nu=nu, E_star_Pa=e_star, mu=args.mu, law=args.law,
               fn_N=args.fn, fx=f.fx, fy=f.fy, mz=f.mz, saturation=f.saturation, tgamma=tg)
    return out


def run(args: argparse.Namespace) -> int:
    from wheelrail_mj.cli import CommandError

    if args.sweep:
        which, start, stop, count = args.sweep
        names = ("xi", "eta", "phi")
        if which not in names:
            raise CommandError(f"--sweep: first value must be one of {names}, got {which!r}")
        try:
            start_f, stop_f, count_i = float(start), float(stop), int(count)
        except ValueError as exc:
            raise CommandError(f"--sweep {which} {start} {stop} {count}: {exc}; fix: give "
                               "two numbers and a whole number of points") from exc
        if not (math.isfinite(start_f) and math.isfinite(stop_f)):
            raise CommandError(f"--sweep START STOP {start} {stop}: give finite creepages")
        if not 1 <= count_i <= SWEEP_MAX:
            raise CommandError(f"--sweep N {count_i}: give 1 to {SWEEP_MAX} points")
        values = np.linspace(start_f, stop_f, count_i)
        cr = np.tile(np.asarray(args.creepage, dtype=float), (count_i, 1))
        cr[:, names.index(which)] = values
        r = evaluate(args, cr)
        w = sys.stdout
        w.write(f"{which},fx_N,fy_N,mz_Nm,saturation,tgamma_N\n")
        for i in range(count_i):
            w.write(f"{values[i]:.9g},{r['fx'][i]:.9g},{r['fy'][i]:.9g},{r['mz'][i]:.9g},"
                    f"{r['saturation'][i]:.9g},{r['tgamma'][i]:.9g}\n")
        return 0
    cr = np.asarray(args.creepage, dtype=float)[None, :]
    r = evaluate(args, cr)
    res = {k: v for k, v in r.items() if not isinstance(v, np.ndarray)}
    res.update(xi=cr[0, 0], eta=cr[0, 1], phi_per_m=cr[0, 2], fx_N=float(r["fx"][0]),
               fy_N=float(r["fy"][0]), mz_Nm=float(r["mz"][0]),
               saturation=float(r["saturation"][0]), tgamma_N=float(r["tgamma"][0]))
    print(json.dumps(res, indent=1))
    return 0
