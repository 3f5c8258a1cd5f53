"""``wheelrail geometry``: rigid-wheelset kinematic analysis (Δr, contact angles, jumps, conicity).

Writes ``DIR/geometry.csv`` (one row per lateral displacement ``y_m``, positive toward the RIGHT
rail, ``delta_r_m = r_left − r_right``; docs/conventions.md "Exception"), ``DIR/jumps.csv``,
``DIR/conicity.csv`` (EN 15302 Annex B, ``amplitude_m, tan_gamma_e, note``: NaN with a note, as
``wheelrail conicity`` writes it, where the swing of an amplitude leaves the sweep) and
``DIR/geometry.png`` (the Δr curve with the contact jumps marked, and the contact points on the
two profiles).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import numpy as np

MAX_SWEEP_POINTS = 20001  # a finer sweep than this is a typo (0.001 mm steps over ±10 mm)
MAX_Y = 0.05  # [m] no wheelset moves further than this relative to its track


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--wheel", default="S1002", help="built-in wheel profile name or file")
    p.add_argument("--rail", default="UIC60", help="built-in rail profile name or file")
    p.add_argument("--inclination", default="1:40", help="rail inclination, '1:40' or radians")
    p.add_argument("--gauge", type=float, default=1.435, help="track gauge [m]")
    p.add_argument("--flange-back", type=float, default=1.360, help="flange-back spacing [m]")
    p.add_argument("--r0", type=float, default=0.46, help="tape-circle radius [m]")
    p.add_argument("--y-max", type=float, default=0.010, help="sweep -y_max .. y_max [m]")
    p.add_argument("--y-step", type=float, default=0.0001, help="sweep step [m]")
    p.add_argument("--yaw", type=float, default=0.0, help="wheelset yaw [rad]")
    p.add_argument("--smooth", type=float, default=None,
                   help="smoothing (noise std-dev [m]) for profiles read from files")
    p.add_argument("--out", default="renders/geometry", help="output folder")


def _check(args: argparse.Namespace) -> None:
    from wheelrail_mj.cli import CommandError

    def num(name: str) -> float:
        v = getattr(args, name)
        if v is None or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise CommandError(f"--{name.replace('_', '-')} {v!r}: give a finite number")
        return float(v)

    r0, y_max, y_step, gauge, fb, yaw = (
        num(n) for n in ("r0", "y_max", "y_step", "gauge", "flange_back", "yaw")
    )
    if not 0.1 <= r0 <= 1.0:
        raise CommandError(f"--r0 {r0!r}: the tape-circle radius is in metres, 0.1 to 1.0 m "
                           "(e.g. 0.46)")
    if not 0.0 < y_max <= MAX_Y:
        raise CommandError(f"--y-max {y_max!r}: give a lateral range in metres, 0 < y_max ≤ "
                           f"{MAX_Y} (e.g. 0.010)")
    if not 0.0 < y_step <= y_max:
        raise CommandError(f"--y-step {y_step!r}: must be > 0 and ≤ --y-max ({y_max!r}) [m]")
    if 2.0 * y_max / y_step + 1 > MAX_SWEEP_POINTS:
        raise CommandError(f"--y-step {y_step!r}: {2 * y_max / y_step:.0f} steps is more than "
                           f"{MAX_SWEEP_POINTS - 1}; use a step of at least "
                           f"{2 * y_max / (MAX_SWEEP_POINTS - 1):.2g} m")
    if not 0.5 < gauge < 2.0:
        raise CommandError(f"--gauge {gauge!r}: the track gauge is in metres (e.g. 1.435)")
    if not 1.0 < fb < gauge:
        raise CommandError(f"--flange-back {fb!r}: in metres, between 1.0 and the gauge "
                           f"({gauge!r}); e.g. 1.360")
    if abs(yaw) > 0.1:
        raise CommandError(f"--yaw {yaw!r}: the wheelset yaw is in radians, |yaw| ≤ 0.1")
    if args.smooth is not None and not (math.isfinite(args.smooth) and args.smooth > 0):
        raise CommandError(f"--smooth {args.smooth!r}: a noise standard deviation > 0 [m]")
    from wheelrail_mj.results import check_folder

    check_folder(args.out)


def _load(args: argparse.Namespace):
    """The two profiles; their quality findings are printed by :func:`run`, not warned."""
    from wheelrail_mj.profiles import ProfileQualityWarning, load_rail_profile, load_wheel_profile

    def smooth_for(spec: str):
        return args.smooth if Path(str(spec)).is_file() else None

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ProfileQualityWarning)
        wheel = load_wheel_profile(args.wheel, smoothing=smooth_for(args.wheel))
        rail = load_rail_profile(args.rail, smoothing=smooth_for(args.rail))
    return wheel, rail


def _print_findings(wheel, rail) -> None:
    """One line per quality finding (spike, kink) of a profile read from a file."""
    for prof in (wheel, rail):
        for f in prof.findings:
            print(f"wheelrail geometry: profile {f.severity}: {f.message}")


def run(args: argparse.Namespace) -> int:
    from wheelrail_mj.cli import CommandError
    from wheelrail_mj.conicity import conicity_analysis
    from wheelrail_mj.wheelset import kinematic_analysis, wheelset_setup

    _check(args)
    wheel, rail = _load(args)
    _print_findings(wheel, rail)
    setup = wheelset_setup(wheel, rail, inclination=args.inclination, gauge=args.gauge,
                           flange_back=args.flange_back, r0=args.r0)
    n = int(round(args.y_max / args.y_step))
    y = np.round(np.arange(-n, n + 1) * args.y_step, 12)
    try:
        kin = kinematic_analysis(setup, y, args.yaw)
    except ValueError as exc:
        raise CommandError(str(exc)) from None
    if not kin.converged.all():
        i = int(np.argmin(kin.converged))
        raise CommandError(f"the wheelset pose at y = {y[i]:.6g} m did not converge (both "
                           "wheels touching); reduce --y-max")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cols = [
        ("y_m", kin.y), ("yaw_rad", kin.yaw), ("roll_rad", kin.roll), ("z_m", kin.z),
        ("s_left_m", kin.s_left), ("s_right_m", kin.s_right),
        ("rail_y_left_m", kin.rail_y_left), ("rail_y_right_m", kin.rail_y_right),
        ("r_left_m", kin.r_left), ("r_right_m", kin.r_right), ("delta_r_m", kin.delta_r),
        ("gamma_left_rad", kin.gamma_left), ("gamma_right_rad", kin.gamma_right),
        ("gap_left_m", kin.gap_left), ("gap_right_m", kin.gap_right),
    ]
    data = np.stack([c[1] for c in cols], axis=1)
    np.savetxt(out / "geometry.csv", data, delimiter=",", fmt="%.10e",
               header=",".join(c[0] for c in cols), comments="")
    with open(out / "jumps.csv", "w") as fh:
        fh.write("y_m,side,s_before_m,s_after_m,delta_r_before_m,delta_r_after_m\n")
        for j in kin.jumps:
            fh.write(f"{j.y:.9e},{j.side},{j.s_before:.9e},{j.s_after:.9e},"
                     f"{j.delta_r_before:.9e},{j.delta_r_after:.9e}\n")
    try:
        con = conicity_analysis(kin.y, kin.delta_r)
    except ValueError as exc:
        raise CommandError(f"equivalent conicity of the sweep: {exc}") from None
    tg = con.tan_gamma_e
    _write_conicity(out / "conicity.csv", con)
    _plot(kin, out / "geometry.png", args)
    i3 = int(np.argmin(np.abs(con.amplitude - 0.003)))
    print(f"wheelrail geometry: {wheel.name} on {rail.name} {args.inclination}, gauge "
          f"{args.gauge} m, flange-back {args.flange_back} m, r0 {args.r0} m: {y.size} poses, "
          f"{len(kin.jumps)} contact jumps at y = "
          + ", ".join(f"{j.y * 1e3:+.3f} mm ({j.side})" for j in kin.jumps)
          + f"; tan γe(3 mm) = {tg[i3]:.4f}; wrote {out}/geometry.csv, conicity.csv, jumps.csv, "
          "geometry.png")
    missing = [a for a, note in zip(con.amplitude, con.notes, strict=True) if note]
    if missing:
        print(f"wheelrail geometry: conicity.csv: {len(missing)} of {con.amplitude.size} "
              f"amplitudes (from {min(missing) * 1e3:.4g} mm) leave the sweep, which supports "
              f"amplitudes up to {con.max_amplitude * 1e3:.4g} mm: NaN there (see the note "
              "column); give a larger --y-max to compute them", file=sys.stderr)
    return 0


def _write_conicity(path: Path, con) -> None:
    """``amplitude_m, tan_gamma_e, note`` (the columns of ``wheelrail conicity``)."""
    import csv

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["amplitude_m", "tan_gamma_e", "note"])
        for a, t, note in zip(con.amplitude, con.tan_gamma_e, con.notes, strict=True):
            w.writerow([f"{a:.6g}", f"{t:.6g}", note])


def _plot(kin, path: Path, args: argparse.Namespace) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    setup = kin.setup
    fig = plt.figure(figsize=(12, 8.5))
    ax = fig.add_subplot(2, 1, 1)
    ax.plot(kin.y * 1e3, kin.delta_r * 1e3, "k.-", ms=2, lw=0.8, label="Δr = r_left − r_right")
    for j in kin.jumps:
        ax.axvline(j.y * 1e3, color="tab:red", ls=":", lw=0.8)
        ax.plot([j.y * 1e3] * 2, [j.delta_r_before * 1e3, j.delta_r_after * 1e3], "o-",
                color="tab:red", ms=3, lw=1.5)
    ax.set_xlabel("wheelset lateral displacement y [mm] (positive toward the right rail)")
    ax.set_ylabel("Δr [mm]")
    ax.set_title(f"{setup.wheel_profile.name} on {setup.rail_profile.name} "
                 f"{args.inclination}, gauge {args.gauge * 1e3:g} mm, flange-back "
                 f"{args.flange_back * 1e3:g} mm, r0 {args.r0 * 1e3:g} mm: "
                 f"{len(kin.jumps)} contact jumps (red)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    cmap = plt.get_cmap("coolwarm")
    yn = (kin.y - kin.y.min()) / max(np.ptp(kin.y), 1e-12)
    every = max(1, kin.y.size // 60)
    for k, side in enumerate(("left", "right")):
        axp = fig.add_subplot(2, 2, 3 + k)
        rail = setup.rails[k]
        sg = 1.0 if side == "left" else -1.0
        lo, hi = rail.surface.domain
        u = np.linspace(lo, hi, 400)
        rail_y = sg * (u - rail.head_centre_y)
        axp.plot(rail_y * 1e3, rail.surface(u) * 1e3, "k-", lw=1.2, label=f"{side} rail")
        # the wheel in its centred position, lifted for clarity
        lift = 0.012
        s = np.linspace(*setup.wheel_profile.domain, 400)
        off = setup.half_tape_distance - abs(rail.head_centre_y)
        F = setup.wheel_profile.eval(s)[0]
        axp.plot((s + off) * 1e3, (lift - F) * 1e3, "-", color="tab:blue", lw=1.2,
                 label=f"{side} wheel (centred, lifted {lift * 1e3:g} mm)")
        sc = getattr(kin, f"s_{side}")
        ry = getattr(kin, f"rail_y_{side}")
        Fw = setup.wheel_profile.eval(sc)[0]
        mu = rail.surface(rail.head_centre_y + sg * ry)
        for i in range(0, kin.y.size, every):
            axp.plot([(sc[i] + off) * 1e3, ry[i] * 1e3], [(lift - Fw[i]) * 1e3, mu[i] * 1e3],
                     "-", color=cmap(yn[i]), lw=0.6)
        axp.scatter((sc + off) * 1e3, (lift - Fw) * 1e3, c=yn, cmap=cmap, s=4, zorder=3)
        axp.scatter(ry * 1e3, mu * 1e3, c=yn, cmap=cmap, s=4, zorder=3)
        axp.set_xlim(-62, 42)
        axp.set_ylim(-20, 45)
        axp.set_aspect("equal")
        axp.set_xlabel(f"lateral from the {side} head centre, field side + [mm]")
        axp.set_ylabel("height [mm]")
        axp.set_title(f"{side}: contact points, blue → red = y from −y_max to +y_max")
        axp.grid(alpha=0.3)
        axp.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
