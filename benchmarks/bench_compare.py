"""The three contact modes side by side on the issue-6 cases; writes docs/compare/ (full form).

Runs ``wheelrail_mj.commands.compare`` (the code of ``wheelrail compare``) on

(a) the free 1:40 coned wheelset (models/wheelset/scene_free_cone.xml), 10 m/s, 3 mm offset,
    7 s: Klingel's wavelength 2π sqrt(r0 e / λ) is the exact answer of the kinematics;
(b) the suspended S1002/UIC60 wheelset (models/wheelset/scene_suspended.xml) below its linear
    critical speed v_c (from ``wheelrail_mj.analysis.stability.critical_speed``, MuJoCo's
    linearisation of the same model): at 0.3 v_c (below the nonlinear limit speed too, ~0.43 v_c
    in tests/test_physics_limit_cycle.py: the motion decays) and at 0.55 v_c (between the two:
    a 2 mm offset runs onto the limit cycle);
(c) the same wheelset above v_c (1.15 v_c: the centred running is linearly unstable, hunting);
(d) the Tramway 2000 curve entry (models/tramway2000/scene.xml: 20 m straight, 15 m clothoid,
    R = 30 m, 5 m/s, as ``wheelrail_mj.analysis.experiments.curve_entry``), with the per-bogie
    peak and steady attack angles.

and writes ``docs/compare/README.md`` (tables, the reading of them), one figure per case
(``docs/compare/<case>.png``) and ``docs/compare/results.json``. About 4 min on the 2-core
development machine.

Usage: ``.venv/bin/python benchmarks/bench_compare.py [--out DIR] [--quick]``; on a clean
snapshot while others edit the tree: ``git archive HEAD | tar -x -C SNAP`` and, from SNAP,
``BENCH_COMMIT=$(git -C REPO rev-parse --short HEAD) PYTHONPATH=SNAP python
benchmarks/bench_compare.py --out REPO/docs/compare``
(``--quick``: short runs, for checking the script itself; the committed report is the full run).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from wheelrail_mj.commands import compare

ROOT = Path(__file__).resolve().parents[1]
WHEELSET = ROOT / "models" / "wheelset"
TRAM_SCENE = ROOT / "models" / "tramway2000" / "scene.xml"
OUT = ROOT / "docs" / "compare"

# Free 1:40 coned wheelset (models/wheelset/README.md items 3, 4, 7).
R0, E_HALF, LAMBDA = 0.425, 0.75, 1.0 / 40.0
RAIL_CROWN = 0.3  # [m] UIC60 crown radius (R300), the rail of every wheelset case
VC_BRACKET = (60.0, 160.0)  # [m/s] stable / unstable, as tests/test_physics_limit_cycle.py
VC_XTOL = 0.5  # [m/s]
F_BELOW, F_BETWEEN, F_ABOVE = 0.3, 0.55, 1.15  # fractions of v_c (see the module notes)
LATERAL = 2e-3  # [m] initial offset of the suspended wheelset below v_c
# [m] above v_c: small, so that the growth of the linearly unstable motion shows (Re s = 4.4/s
# at 1.15 v_c: 0.5 mm reaches the flanges, ~7 mm, in ~0.6 s)
LATERAL_ABOVE = 5e-4
NATIVE_DTS = (2e-4, 1e-4, 5e-5)  # [s] the native step study above v_c
NATIVE_DT_DURATION = 1.5  # [s]
TRAM_SPEED = 5.0  # [m/s] §1.4.4
STEADY_LENGTH = 10.0  # [m] curve length over which the steady attack angle is averaged


def _git(*args: str) -> str:
    try:
        return subprocess.run(
            ["git", *args], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


def critical_speed() -> float:
    from wheelrail_mj.analysis.stability import critical_speed as vc
    from wheelrail_mj.simulation import Simulation

    model = WHEELSET / "wheelset_suspended.xml"
    return vc(lambda v: Simulation(model, speed=v, dt=1e-3), *VC_BRACKET, xtol=VC_XTOL)


def _bogie(name: str) -> str:
    from wheelrail_mj.analysis.experiments import _bogie_of

    return _bogie_of(name)


def tram_attack(series: dict, names: tuple[str, ...], speed: float) -> dict[str, dict]:
    """Per bogie: peak |attack| over the run and mean |attack| over the last STEADY_LENGTH m."""
    t = np.asarray(series["time"])
    att = np.abs(np.asarray(series["attack_angle"]))
    keep = t >= t[0] + compare.SETTLE_TIME
    steady = t >= t[-1] - STEADY_LENGTH / speed
    out = {}
    for b in ("front BAS 2000", "B4x4", "rear BAS 2000"):
        cols = [k for k, n in enumerate(names) if _bogie(n) == b]
        out[b] = {
            "peak_rad": float(att[keep][:, cols].max()),
            "steady_rad": float(att[steady][:, cols].mean()),
            "max_lateral_m": float(
                np.abs(np.asarray(series["lateral_displacement"]))[keep][:, cols].max()
            ),
        }
    return out


def native_dt_check(speed: float, lateral: float) -> list[dict]:
    """Growth of the native lateral motion vs time step (is it hunting or integration error?).

    Returns, per dt of :data:`NATIVE_DTS`, the max |y| of the leading wheelset in the first and
    last quarter of :data:`NATIVE_DT_DURATION` s, and the growth rate ln(last/first) / (3/4 T).
    """
    from wheelrail_mj.mjcf import load_vehicle

    veh = load_vehicle(WHEELSET / "scene_suspended.xml")
    rows = []
    for dt in NATIVE_DTS:
        s = compare.run_native(
            veh, speed=speed, duration=NATIVE_DT_DURATION, dt=dt, lateral=lateral
        )
        y = np.asarray(s["lateral_displacement"]).mean(axis=1)
        n = y.size
        a0, a1 = float(np.abs(y[: n // 4]).max()), float(np.abs(y[3 * n // 4 :]).max())
        rows.append(
            {
                "dt": dt,
                "first_quarter_m": a0,
                "last_quarter_m": a1,
                "growth_per_s": math.log(a1 / a0) / (0.75 * NATIVE_DT_DURATION),
            }
        )
        print(f"native dt {dt:g}: {1e3 * a0:.3f} -> {1e3 * a1:.3f} mm", flush=True)
    return rows


def run_case(name: str, model: Path, out: Path, title: str, **kw) -> tuple[dict, dict]:
    t0 = time.perf_counter()
    scenario, series = compare.compare_series(model, **kw)
    rows, agree = compare.summarise(series)
    scenario["model"] = _rel(scenario["model"])
    compare.plot_series(series, out / f"{name}.png", title=title)
    wall = time.perf_counter() - t0
    print(f"[{name}] {wall:.0f} s wall", flush=True)
    print("\n".join(compare.report_lines(scenario, rows, agree, series)), flush=True)
    case = {
        "title": title,
        "scenario": scenario,
        "modes": rows,
        "agreement": agree,
        "stopped": {m: s.get("stopped") for m, s in series.items() if s.get("stopped")},
        "wall_s": wall,
    }
    return case, series


def _rel(path: str) -> str:
    """``models/...`` of a model path (also of one run from an exported snapshot)."""
    parts = Path(path).parts
    return (
        str(Path(*parts[len(parts) - 1 - parts[::-1].index("models") :]))
        if "models" in parts
        else str(path)
    )


def _fmt(x: float, spec: str) -> str:
    return format(x, spec) if isinstance(x, float) and math.isfinite(x) else "–"


def write_report(out: Path, res: dict) -> None:
    cases = res["cases"]
    cone = cases["free_cone"]
    L_k = res["klingel_m"]
    L_eq = cone["modes"]["equality"]["wavelength_m"]
    L_ct = cone["modes"]["contact"]["wavelength_m"]
    L_nat = cone["modes"]["native"]["wavelength_m"]
    vc = res["critical_speed"]
    L_g = res["native_cone"]["klingel_geometry_m"]
    lines = [
        "# Contact modes side by side: equality, injected contact, MuJoCo native",
        "",
        "Generated by `benchmarks/bench_compare.py` (the code of `wheelrail compare`), "
        f"{res['date']}, solver commit `{res['commit']}`{res['dirty']}, "
        f"{res['wall_s']:.0f} s wall on {res['machine']}.",
        "",
        "* **equality**: the package's wheel/rail layer (contact geometry, Hertz, Kalker creep), "
        "normal contact solved by the custom equality loop;",
        "* **contact**: the same layer, normal contact injected into MuJoCo's constraint solver "
        "as condim-1 contacts;",
        "* **native**: the layer off; MuJoCo's own collision detection and friction on geoms "
        "generated from the same profiles (`wheelrail_mj/native.py`, docs/native_contact.md: "
        "ellipsoid treads matched to the EN 15302 equivalent conicity, crown and gauge-corner "
        "capsule rails, flange ellipsoids; condim 3, elliptic cones), dt = "
        f"{compare.DEFAULT_NATIVE_DT:g} s.",
        "",
        "Columns (`wheelrail_mj/commands/compare.py`, module notes): ΣN = mean total normal "
        "force (ΣN/mg > 1 where suspension preloads stand for a carbody); N scatter = largest "
        "std/mean of a wheel's normal force; wavelength and frequency of the **leading "
        "wheelset's** lateral displacement (the mean of its wheels: the wheelset centre), "
        "from zero crossings counted with a 2 % hysteresis; amplitude = max |y| of any wheel "
        "over the second half; amp. 2nd/1st half of the leading wheelset (< 1 damped, ≈ 1 "
        "kinematic, > 1 growing); attack = max |attack angle| over the second half; gap = max "
        "|h1| (equality/contact) or max penetration (native) of the wheels carrying load; "
        "µs/step and real-time factor: "
        "`Simulation.run` with its recording (equality/contact, dt = 1 ms), `mj_step` alone "
        "(native, dt = 0.2 ms): compare the real-time factors. The agreement table compares "
        "each mode's time series with the equality mode's: N_static = the equality mode's "
        "mean ΣN / n.",
        "",
    ]
    for key, case in cases.items():
        sc = case["scenario"]
        lines += [
            f"## {case['title']}",
            "",
            f"`wheelrail compare {_rel(sc['model'])} --speed {sc['speed']:.4g} "
            f"--duration {sc['duration']:g} --lateral {sc['lateral']:g}"
            + (" --on-lift release" if sc["on_lift"] == "release" else "")
            + " --out DIR`",
            "",
            *compare.report_lines(sc, case["modes"], case["agreement"]),
            "",
        ]
        for m, why in case["stopped"].items():
            lines += [f"{m} stopped early: {why}", ""]
        if key == "free_cone":
            lines += [
                f"Klingel: L = 2π sqrt(r0 e / λ) = {L_k:.3f} m. Equality "
                f"{L_eq:.3f} m ({100 * (L_eq / L_k - 1):+.2f} %), contact {L_ct:.3f} m "
                f"({100 * (L_ct / L_k - 1):+.2f} %), native {L_nat:.3f} m "
                f"({100 * (L_nat / L_k - 1):+.2f} %; against the equality mode "
                f"{100 * (L_nat / L_eq - 1):+.2f} %). The native tread's own geometry: "
                f"conicity λ_native = {res['native_cone']['conicity']:.5f} (N.2 in native.py, "
                f"matched to the true pair's {res['native_cone']['true_conicity']:.5f}), "
                f"contact angle tan γ_w = {res['native_cone']['tread_slope']:.5f} instead of "
                f"the cone's {LAMBDA:.5f}. Klingel's formula is for knife-edge contacts at "
                f"e = {E_HALF} m, r0 = {R0} m; the centred contact of the true (and the native) "
                f"pair lies at e = {res['native_cone']['e_contact']:.5f} m, r_c = "
                f"{res['native_cone']['rolling_radius']:.5f} m, and the rail's crown "
                f"(R_r = {RAIL_CROWN} m) moves the rail contact point with the wheelset roll "
                "λ y / e, which raises the effective conicity to λ (1 + λ R_r / e) "
                f"({100 * res['native_cone']['roll_term']:+.2f} % on L): together "
                f"L = {res['native_cone']['klingel_geometry_m']:.3f} m "
                f"({100 * (res['native_cone']['klingel_geometry_m'] / L_k - 1):+.2f} %), "
                f"against which native is {100 * (L_nat / L_g - 1):+.2f} % "
                f"and equality {100 * (L_eq / L_g - 1):+.2f} %.",
                "",
            ]
        if key == "tram":
            lines += [
                "Attack angles per bogie [mrad] (fig. 1.18 of the seed: peak over the run,",
                f"steady = mean over the last {STEADY_LENGTH:g} m), max |y| [mm]:",
                "",
                "| bogie | "
                + " | ".join(f"{m} peak | {m} steady | {m} max y" for m in case["bogies"])
                + " |",
                "|" + "---|" * (1 + 3 * len(case["bogies"])),
            ]
            for b in ("front BAS 2000", "B4x4", "rear BAS 2000"):
                cells = []
                for m in case["bogies"]:
                    r = case["bogies"][m][b]
                    cells += [
                        _fmt(1e3 * r["peak_rad"], ".2f"),
                        _fmt(1e3 * r["steady_rad"], ".2f"),
                        _fmt(1e3 * r["max_lateral_m"], ".1f"),
                    ]
                lines.append(f"| {b} | " + " | ".join(cells) + " |")
            lines.append("")
            w = case["worst_wheel"]
            lines += [
                f"Largest equality/contact difference of a wheel's mean normal force: "
                f"{w['wheel']}, {w['equality'] / 1e3:.2f} kN (equality) vs "
                f"{w['contact'] / 1e3:.2f} kN (contact).",
                "",
            ]
        if key == "suspended_above" and res["native_dt_check"]["rows"]:
            dc = res["native_dt_check"]
            lines += [
                f"Native growth vs time step ({dc['speed']:g} m/s, "
                f"{1e3 * dc['lateral']:g} mm, {NATIVE_DT_DURATION:g} s; max |y| of the "
                "first and last quarter):",
                "",
                "| dt [s] | first [mm] | last [mm] | growth [1/s] |",
                "|---|---|---|---|",
            ]
            lines += [
                f"| {r['dt']:g} | {1e3 * r['first_quarter_m']:.3f} | "
                f"{1e3 * r['last_quarter_m']:.3f} | {r['growth_per_s']:.3f} |"
                for r in dc["rows"]
            ]
            lines.append("")
        lines += [f"![{key}]({key}.png)", ""]
    lines += [
        f"Linear critical speed of the suspended S1002 wheelset: v_c = {vc:.1f} m/s "
        "(`critical_speed` on `wheelset_suspended.xml`, dt = 1 ms, bracket "
        f"{VC_BRACKET[0]:g}–{VC_BRACKET[1]:g} m/s, xtol {VC_XTOL:g} m/s).",
        "",
    ]
    lines += (out / "reading.md").read_text().splitlines() if (out / "reading.md").is_file() else []
    (out / "README.md").write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--quick", action="store_true", help="short runs (script check only)")
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite README.md from OUT/results.json (after editing reading.md)",
    )
    args = ap.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    if args.report_only:
        write_report(out, json.loads((out / "results.json").read_text()))
        return 0
    q = 0.25 if args.quick else 1.0
    t_all = time.perf_counter()
    # The code version the run imports now (helpers may commit while it runs).
    # BENCH_COMMIT: the commit of an exported (``git archive``) snapshot run outside the repo.
    commit = os.environ.get("BENCH_COMMIT") or _git("rev-parse", "--short", "HEAD")
    dirty = (
        ""
        if os.environ.get("BENCH_COMMIT")
        else _git("status", "--porcelain", "--", "wheelrail_mj")
    )
    vc = critical_speed()
    print(f"linear critical speed v_c = {vc:.2f} m/s", flush=True)
    from wheelrail_mj.mjcf import load_vehicle
    from wheelrail_mj.native import native_model

    klingel = 2 * math.pi * math.sqrt(R0 * E_HALF / LAMBDA)
    des = native_model(load_vehicle(WHEELSET / "scene_free_cone.xml")).designs[0]
    cases: dict[str, dict] = {}
    cases["free_cone"], _ = run_case(
        "free_cone",
        WHEELSET / "scene_free_cone.xml",
        out,
        "(a) free 1:40 coned wheelset, 10 m/s, 3 mm offset",
        speed=10.0,
        duration=7.0 * q,
        lateral=3e-3,
    )
    for key, f, label, lat, lift in (
        ("suspended_below", F_BELOW, "(b) suspended S1002/UIC60 wheelset", LATERAL, "stop"),
        ("suspended_between", F_BETWEEN, "(b') suspended S1002/UIC60 wheelset", LATERAL, "stop"),
        # Above v_c the hunting cycle runs on the flanges, whose impacts unload a wheel for a
        # few ms: release (as MuJoCo's contacts do) instead of stopping the run.
        (
            "suspended_above",
            F_ABOVE,
            "(c) suspended S1002/UIC60 wheelset",
            LATERAL_ABOVE,
            "release",
        ),
    ):
        v = round(f * vc, 1)
        cases[key], _ = run_case(
            key,
            WHEELSET / "scene_suspended.xml",
            out,
            f"{label}, {v:g} m/s = {f:g} v_c, {1e3 * lat:g} mm offset",
            speed=v,
            duration=3.0 * q,
            lateral=lat,
            on_lift=lift,
        )
    from wheelrail_mj.mjcf import load_vehicle as lv

    tram = lv(TRAM_SCENE)
    duration = max(0.0, (tram.track.length - 12.0) / TRAM_SPEED) * q  # as curve_entry
    cases["tram"], tseries = run_case(
        "tram",
        TRAM_SCENE,
        out,
        "(d) Tramway 2000 curve entry, R = 30 m, 5 m/s",
        speed=TRAM_SPEED,
        duration=round(duration, 2),
        lateral=0.0,
        on_lift="release",
    )
    names = tuple(w.name for w in tram.wheels)
    cases["tram"]["bogies"] = {m: tram_attack(s, names, TRAM_SPEED) for m, s in tseries.items()}
    keep = np.asarray(tseries["equality"]["time"]) >= compare.SETTLE_TIME
    mean_n = {
        m: np.asarray(s["normal_force"])[: keep.size][keep].mean(axis=0)
        for m, s in tseries.items()
        if m != "native"
    }
    k = int(np.argmax(np.abs(mean_n["contact"] - mean_n["equality"])))
    cases["tram"]["worst_wheel"] = {
        "wheel": names[k],
        **{m: float(v[k]) for m, v in mean_n.items()},
    }
    v_above = round(F_ABOVE * vc, 1)
    dt_rows = native_dt_check(v_above, LATERAL_ABOVE) if not args.quick else []
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from run_all import machine_description

    res = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "commit": commit,
        "dirty": " (with uncommitted changes in wheelrail_mj/: "
        + ", ".join(x.split()[-1] for x in dirty.splitlines())
        + ")"
        if dirty
        else "",
        "machine": machine_description(),
        "critical_speed": vc,
        "klingel_m": klingel,
        "native_cone": {
            "conicity": float(
                des.tread_slope
                * des.tread_lateral_radius
                / (des.tread_lateral_radius + des.rail_radius)
            ),
            "true_conicity": float(des.conicity),
            "tread_slope": float(des.tread_slope),
            "roll_term": float((1 + LAMBDA * RAIL_CROWN / E_HALF) ** -0.5 - 1),
            # Klingel with the generated geometry's own nominal contact (r_c, and e = the
            # rail contact's lateral position) times the crown-roll term (native.py notes).
            "rolling_radius": float(des.rolling_radius),
            "e_contact": float(abs(des.rail_contact[0])),
            "klingel_geometry_m": float(
                2
                * math.pi
                * math.sqrt(des.rolling_radius * abs(des.rail_contact[0]) / des.conicity)
                * (1 + des.conicity * des.rail_radius / abs(des.rail_contact[0])) ** -0.5
            ),
        },
        "cases": cases,
        "native_dt_check": {"speed": v_above, "lateral": LATERAL_ABOVE, "rows": dt_rows},
        "wall_s": time.perf_counter() - t_all,
    }
    (out / "results.json").write_text(json.dumps(res, indent=1, default=str))
    write_report(out, res)
    print(f"wrote {out / 'README.md'} ({res['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
