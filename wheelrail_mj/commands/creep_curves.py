"""``wheelrail creep-curves``: pure-creepage ramps of every creep-force law in one figure.

Three ramps (pure longitudinal ξx, pure lateral ξy, pure spin ξsp) for one Hertz patch, each law
of ``wheelrail_mj.mechanics.LAWS`` plus Polach with falling friction; writes
``creep_curves.png`` (matplotlib, Agg) and ``creep_curves.csv`` to ``--out``.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

FN_MAX = 1e7  # [N] 50 times the heaviest wheel load (25 t axle: 123 kN): beyond is a unit slip
POINTS_MAX = 100_000  # per ramp: more says nothing the figure can show


def add_arguments(p: argparse.ArgumentParser) -> None:
    from wheelrail_mj.cli import bounded, forward_speed, positive_int, positive_or_inf

    p.add_argument("--out", default="renders/creep_curves", help="output folder")
    p.add_argument("--fn", type=bounded(1e-9, FN_MAX, "N"), default=8.0e4,
                   help="normal force [N]")
    p.add_argument("--r-wheel", type=bounded(0.05, 5.0, "m"), default=0.46,
                   help="wheel rolling radius [m]")
    p.add_argument("--r-rail-transverse", type=positive_or_inf, default=0.30,
                   help="rail crown [m]")
    p.add_argument("--mu", type=bounded(1e-6, 2.0), default=0.3)
    p.add_argument("--speed", type=forward_speed, default=30.0,
                   help="forward speed [m/s] for Polach's falling friction")
    p.add_argument("--xi-max", type=bounded(1e-9, 1.0), default=0.01,
                   help="end of the ξx and ξy ramps")
    p.add_argument("--phi-max", type=bounded(1e-9, 1e3, "1/m"), default=3.0,
                   help="end of the spin ramp [1/m]")
    p.add_argument("--points", type=positive_int, default=201)


def curves(args: argparse.Namespace) -> tuple[dict, list[dict]]:
    """Return the patch data and rows (law, ramp, creepage, fx, fy, mz)."""
    from wheelrail_mj.cli import CommandError
    from wheelrail_mj.mechanics import LAWS, creep_forces, hertz_contact
    from wheelrail_mj.mechanics.polach import PolachParams

    if not (2 <= args.points <= POINTS_MAX):
        raise CommandError(f"--points {args.points}: give 2 to {POINTS_MAX} points per ramp")
    E, nu = 2.1e11, 0.3
    G = E / (2 * (1 + nu))
    h = hertz_contact(np.array([args.fn]), 1 / args.r_wheel, 0.0, 1 / args.r_rail_transverse,
                      E_wheel=E, E_rail=E, nu_wheel=nu, nu_rail=nu)
    n = args.points
    s = np.linspace(0.0, args.xi_max, n)
    phi = np.linspace(0.0, args.phi_max, n)
    z = np.zeros(n)
    ramps = {"longitudinal": (s, z, z), "lateral": (z, s, z), "spin": (z, z, phi)}
    variants = [(law, law, None) for law in LAWS]
    variants.append(("polach (falling μ)", "polach",
                     PolachParams(A=0.4, B=0.6, speed=args.speed)))
    rows = []
    for label, law, params in variants:
        for ramp, (xx, xy, xs) in ramps.items():
            f = creep_forces(xx, xy, xs, np.full(n, args.fn), np.full(n, h.a[0]),
                             np.full(n, h.b[0]), G=G, nu=nu, mu=args.mu, law=law,
                             polach_params=params)
            cre = {"longitudinal": xx, "lateral": xy, "spin": xs}[ramp]
            for i in range(n):
                rows.append({"law": label, "ramp": ramp, "creepage": cre[i], "fx_N": f.fx[i],
                             "fy_N": f.fy[i], "mz_Nm": f.mz[i]})
    patch = {"a_m": float(h.a[0]), "b_m": float(h.b[0]), "fn_N": args.fn, "mu": args.mu}
    return patch, rows


def run(args: argparse.Namespace) -> int:
    from wheelrail_mj.results import check_folder

    check_folder(args.out)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    patch, rows = curves(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "creep_curves.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    mu_n = patch["mu"] * patch["fn_N"]
    fig, ax = plt.subplots(1, 4, figsize=(18, 4.5))
    panels = [("longitudinal", "fx_N", "ξx [-]", "-Fx / μN"),
              ("lateral", "fy_N", "ξy [-]", "-Fy / μN"),
              ("spin", "fy_N", "ξsp [1/m]", "-Fy / μN (pure spin)"),
              ("spin", "mz_Nm", "ξsp [1/m]", "-Mz [N m] (pure spin)")]
    labels = list(dict.fromkeys(r["law"] for r in rows))
    for k, (ramp, col, xl, yl) in enumerate(panels):
        for label in labels:
            sel = [r for r in rows if r["law"] == label and r["ramp"] == ramp]
            x = np.array([r["creepage"] for r in sel])
            y = -np.array([r[col] for r in sel]) / (1.0 if col == "mz_Nm" else mu_n)
            ax[k].plot(x, y, label=label, ls="--" if label == "linear" else "-")
        ax[k].set_xlabel(xl)
        ax[k].set_ylabel(yl)
        ax[k].grid(alpha=0.3)
        if col != "mz_Nm":
            ax[k].set_ylim(0, 1.3)
    ax[0].legend(fontsize=8)
    fig.suptitle(f"creep force laws: N = {patch['fn_N']:.0f} N, a = {patch['a_m']*1e3:.2f} mm, "
                 f"b = {patch['b_m']*1e3:.2f} mm, μ = {patch['mu']}")
    fig.tight_layout()
    fig.savefig(out / "creep_curves.png", dpi=110)
    plt.close(fig)
    print(f"wrote {out / 'creep_curves.png'} and {out / 'creep_curves.csv'}")
    return 0
