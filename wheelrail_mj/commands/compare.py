"""``wheelrail compare MODEL.xml --out DIR``: the same scenario in three contact modes.

* ``equality``: the package's wheel/rail layer, normal contact by the custom equality loop;
* ``contact``: the same layer, normal contact injected as MuJoCo condim-1 contacts;
* ``native``: the layer off; MuJoCo's own collision detection and friction on geoms generated
  from the profiles (:mod:`wheelrail_mj.native`).

Writes ``DIR/report.md`` (a table of normal load mean and scatter, lateral wavelength and
frequency, lateral amplitude, attack angle, speed loss, constraint gap, cost per step and
real-time factor; overlaid plots) and ``DIR/compare.json`` (the same numbers).

Metrics (per mode, over the records after :data:`SETTLE_TIME`):

* normal load: mean total normal force of all wheels, also divided by the model's weight mg
  (suspension preloads standing for a carbody make it exceed 1), and the largest std of a
  wheel's normal force relative to its mean (scatter);
* wavelength: of the *leading wheelset* (:func:`leading_wheels`: the wheels whose track
  distance at the start is within :data:`LEAD_TOL` of the foremost one; their mean lateral
  displacement is the wheelset centre's), twice the mean distance between its zero crossings
  counted with a hysteresis of :data:`HYSTERESIS` × its largest |y| (so that numerical noise
  of a motion damped out is not counted as an oscillation); NaN with fewer than 3 crossings.
  Frequency: from the same crossings in time. ``wavelength_spread``: the largest relative
  deviation of any single wheel's wavelength (same rule) from the leading wheelset's;
* amplitude: max |lateral displacement| of any wheel over the last half of the run, and
  ``amplitude_ratio``: max |y| of the leading wheelset over the last half / over the first
  half (< 1 damped, ≈ 1 kinematic, > 1 growing: hunting);
* attack angle: max |attack angle| of any wheel over the last half;
* speed loss: 1 − V_end / V_start of the mean wheel speed;
* gap: max |h1| (equality/contact) or the max penetration (native) over the records of wheels
  that carry load (N > 0): the constraint's error (a tread lifted in two-point contact is not);
* cost: wall time per step, real-time factor: of ``Simulation.run`` (its recording included)
  for equality/contact, of ``mj_step`` alone for native (its Python recording is not part of
  the mode's cost).

Agreement (:func:`agreement`, every mode against ``equality`` on the common time grid):
``normal_mean_diff``: max over wheels of |mean N_k − mean N_k,equality| / N_static, the
issue's "normal forces to 0.1 % of the static load" (N_static = the equality mode's mean
ΣN / n); ``normal_rms_diff``: the RMS over time and wheels of N_k − N_k,equality, / N_static;
``normal_exceed_frac``: the fraction of records where some wheel differs by more than
:data:`AGREE_NORMAL` N_static (contact jumps resolved differently within a step);
``lateral_diff``: max over time of |y − y_equality| of the leading wheelset / max |y_equality|
("lateral motion to 1 %").
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

MODES = ("equality", "contact", "native")
SETTLE_TIME = 0.05  # [s] skipped at the start: the vehicle settling onto its contacts
NATIVE_SETTLE_TIME = 0.1  # [s] native vehicle dropped onto its rails at rest before the run
DEFAULT_NATIVE_DT = 2e-4  # [s] native runs drift in energy at 1e-3 above 20 m/s (native.py)
NATIVE_INTEGRATOR = "euler"
LEAD_TOL = 0.5  # [m] wheels this close (along the track) to the foremost form the leading set
AGREE_NORMAL = 1e-3  # the normal-force agreement, fraction of the static wheel load
HYSTERESIS = 0.02  # fraction of max |y| a zero crossing must swing past to count
_INTEGRATORS = {
    "euler": 0,
    "rk4": 1,
    "implicit": 2,
    "implicitfast": 3,
}  # mjtIntegrator values




def _gap_carrying(series: dict) -> np.ndarray:
    """(k, n) where a record's gap is a constraint error: the main contact carries (the
    layer's modes, ``gap_carrying``), or the wheel carries at all (native: its penetration)."""
    if "gap_carrying" in series:
        return np.asarray(series["gap_carrying"])
    return np.asarray(series["normal_force"]) > 0

def add_arguments(p: argparse.ArgumentParser) -> None:
    from wheelrail_mj.cli import finite, mjcf_file, positive, speed

    p.add_argument("model", type=mjcf_file,
                   help="annotated MJCF file (docs/mjcf_annotations.md)")
    p.add_argument("--track", default=None, help="track layout overriding the model's")
    p.add_argument("--speed", type=speed, default=None, help="forward speed [m/s]")
    p.add_argument("--duration", type=positive, default=2.0, help="simulated time [s]")
    p.add_argument("--dt", type=positive, default=1e-3, help="time step of equality/contact [s]")
    p.add_argument(
        "--dt-native",
        type=positive,
        default=DEFAULT_NATIVE_DT,
        help="time step of the native mode [s]",
    )
    p.add_argument(
        "--lateral",
        type=finite,
        default=1e-3,
        help="initial lateral offset [m] of the vehicle's root (the perturbation)",
    )
    p.add_argument(
        "--on-lift",
        default="stop",
        choices=("stop", "release"),
        help="equality/contact: stop the run when a wheel lifts off, or release its contact",
    )
    p.add_argument(
        "--modes", default=",".join(MODES), help="comma-separated subset of " + ", ".join(MODES)
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--overwrite", action="store_true",
                   help="reuse an output folder of an earlier run, removing that run's files")


# -- native mode ----------------------------------------------------------------------------------


def _root_lateral_qpos(m) -> int:
    import mujoco

    for j in range(m.njnt):
        adr = m.jnt_qposadr[j]
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            return int(adr + 1)
        if (
            m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
            and abs(m.jnt_axis[j][1]) > 0.999
            and m.dof_armature[m.jnt_dofadr[j]] < 1e6
        ):
            return int(adr)
    return -1


def _native_drive(vehicle: Any, m, speed: float):
    """The vehicle's ``wheelrail:drive`` for the native model, or None.

    The native model is the vehicle's model plus geoms (:func:`wheelrail_mj.native.native_model`
    re-creates a pivot drive's driver body), so the drive's joint addresses fit it; if they do
    not, the native run rolls free (the result's ``drive`` entry is then None).
    """
    from wheelrail_mj.callbacks.constant_speed import make_drive

    spec = getattr(vehicle, "drive", None)
    vm = getattr(vehicle, "model", None)
    if spec is None or vm is None or (vm.nq, vm.nv) != (m.nq, m.nv):
        return None
    return make_drive(vehicle, speed)


def run_native(
    vehicle: Any,
    *,
    speed: float,
    duration: float,
    dt: float,
    lateral: float = 0.0,
    integrator: str | None = NATIVE_INTEGRATOR,
) -> dict[str, Any]:
    """Run ``vehicle`` in the native contact mode; per-record series like Simulation's Results.

    Returns a dict with ``time (k,)``, ``distance (k,)``, ``normal_force (k, n)``,
    ``lateral_displacement (k, n)``, ``attack_angle (k, n)``, ``speed (k,)``, ``gap (k, n)``
    (penetration, > 0 overlapping), ``weight``, ``steps``, ``wall_time_s``.

    ``integrator``: "euler" by default, as :class:`~wheelrail_mj.simulation.Simulation` uses,
    so the three modes integrate alike; None keeps the model's.
    """
    import mujoco

    from wheelrail_mj.native import native_model

    # Curved track: per-wheel rail capsules following the wheels (no chain joints, no chord
    # error); straight track: one static capsule per rail line.
    rails = "chain" if getattr(vehicle.track, "is_straight", False) else "follow"
    nm = native_model(vehicle, timestep=dt, rails=rails)
    m = nm.model
    if integrator is not None:
        m.opt.integrator = _INTEGRATORS[integrator]
    d = mujoco.MjData(m)
    key = getattr(vehicle, "home_key", -1)
    if key is not None and 0 <= key < m.nkey:
        mujoco.mj_resetDataKeyframe(m, d, key)
    sites = np.array(
        [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, w.site) for w in vehicle.wheels]
    )
    track = vehicle.track
    mujoco.mj_kinematics(m, d)
    # Lateral displacement is measured from the reference (centred, upright) pose, before the
    # offset, along the horizontal lateral of {IC}: a centred vehicle rolled with the cant keeps
    # it as its IC2-coordinate (as simulation._design_lateral_position explains)
    x_ref = np.array(d.site_xpos[sites])
    fr_ref = track.local_frame(x_ref)
    rel = x_ref - fr_ref.origin
    y_nominal = -np.sin(fr_ref.heading) * rel[:, 0] + np.cos(fr_ref.heading) * rel[:, 1]
    ql = _root_lateral_qpos(m)
    if lateral and ql >= 0:
        d.qpos[ql] += lateral
    # Settle onto the native geoms (a lateral offset lifts one tread by ~λ y; a suspension
    # preload compresses the contact): stepping with the velocities zeroed after every step
    # relaxes to the static equilibrium without the undamped suspension bounce a drop excites.
    # Coulomb stick holds the lateral offset meanwhile.
    follower = nm.follower
    for _ in range(int(NATIVE_SETTLE_TIME / dt)):
        if follower is not None:
            follower.update(d)
        mujoco.mj_step(m, d)
        d.qvel[:] = 0.0
    d.time = 0.0
    # Forward speed: every root translating along +x, wheels rolling at V / r_c.
    for j in range(m.njnt):
        if m.body_parentid[m.jnt_bodyid[j]] != 0:
            continue
        adr = m.jnt_dofadr[j]
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE or (
            m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE and m.jnt_axis[j][0] > 0.999
        ):
            d.qvel[adr] = speed
    bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, w.body) for w in vehicle.wheels]
    for k, w in enumerate(vehicle.wheels):
        jnt = [
            j
            for j in range(m.njnt)
            if m.jnt_bodyid[j] == bodies[k] and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        ]
        if jnt:
            d.qvel[m.jnt_dofadr[jnt[0]]] = (
                getattr(w, "hinge_sign", 1.0) * speed / nm.designs[k].rolling_radius
            )
    mujoco.mj_forward(m, d)
    drive = _native_drive(vehicle, m, speed)
    owner = {}
    for k in range(len(vehicle.wheels)):
        owner[int(nm.wheel_geom_ids[k])] = k
        if nm.flange_geom_ids[k] >= 0:
            owner[int(nm.flange_geom_ids[k])] = k
    fr0 = track.local_frame(np.array(d.site_xpos[sites]))
    n_steps = int(round(duration / dt))
    nw = len(sites)
    out = {
        k: np.zeros((n_steps, nw))
        for k in ("normal_force", "lateral_displacement", "attack_angle", "gap")
    }
    out["time"], out["distance"], out["speed"] = (np.zeros(n_steps) for _ in range(3))
    f6, v6 = np.zeros(6), np.zeros(6)
    s_hint = fr0.s
    wall = 0.0
    for i in range(n_steps):
        t0 = time.perf_counter()
        if drive is not None:
            drive.before_step(m, d)
        if follower is not None:
            follower.update(d)
        mujoco.mj_step(m, d)
        wall += time.perf_counter() - t0
        fn = np.zeros(nw)
        pen = np.zeros(nw)
        for c in range(d.ncon):  # a few contacts per wheel: recording only
            con = d.contact[c]
            k = owner.get(con.geom1, owner.get(con.geom2, -1))
            if k < 0:
                continue
            mujoco.mj_contactForce(m, d, c, f6)
            fn[k] += f6[0]
            pen[k] = max(pen[k], -con.dist)
        x = d.site_xpos[sites]
        fr = track.local_frame(x, s_hint)
        s_hint = fr.s
        loc = fr.to_local(x)
        xm = d.site_xmat[sites].reshape(nw, 3, 3)
        x1 = np.einsum("nij,nj->ni", fr.R, xm[:, :, 0])
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, int(sites[0]), v6, 0)
        out["time"][i] = d.time
        out["distance"][i] = float(np.mean(fr.s))
        out["speed"][i] = float(fr.R[0, 0] @ v6[3:])
        out["normal_force"][i] = fn
        out["lateral_displacement"][i] = loc[:, 1] - y_nominal
        out["attack_angle"][i] = np.arctan2(x1[:, 1], x1[:, 0])
        out["gap"][i] = pen
    out.update(
        weight=float(m.body_mass.sum() * -m.opt.gravity[2]),
        steps=n_steps,
        wall_time_s=wall,
        dt=dt,
        drive=None if drive is None else drive.spec.mode,
        rails=rails,
    )
    return out


# -- metrics and report -----------------------------------------------------------------------


def leading_wheels(vehicle: Any) -> np.ndarray:
    """Indices of the leading wheelset's wheels: those within :data:`LEAD_TOL` of the foremost.

    Measured along the track at the vehicle's initial pose (``home`` keyframe, else qpos0), so
    a rigid wheelset gives its two wheels and a bogie of independent wheels its first axle's.
    """
    import mujoco

    m = vehicle.model
    d = mujoco.MjData(m)
    vehicle.reset(d)
    x = np.array(d.site_xpos[np.asarray(vehicle.site_ids)])
    s = vehicle.track.local_frame(x).s
    return np.flatnonzero(s >= s.max() - LEAD_TOL)


def _crossings(x: np.ndarray, y: np.ndarray, hysteresis: float = HYSTERESIS) -> np.ndarray:
    """Zero crossings of y(x), (c,) in x, each one of a swing past ±hysteresis · max |y|.

    Where y leaves the band on the other side from where it last left it, the crossing is the
    last sign change before, linearly interpolated.
    """
    amp = float(np.max(np.abs(y))) if y.size else 0.0
    if not amp > 0.0:
        return np.zeros(0)
    state = np.where(y > hysteresis * amp, 1, np.where(y < -hysteresis * amp, -1, 0))
    idx = np.flatnonzero(state)
    flips = np.flatnonzero(state[idx][1:] != state[idx][:-1])
    out = np.empty(flips.size)
    sb = np.signbit(y)
    for k, f in enumerate(flips):  # once per half cycle: post-processing, not per step
        i0, i1 = idx[f], idx[f + 1]
        j = i0 + int(np.flatnonzero(sb[i0:i1] != sb[i0 + 1 : i1 + 1])[-1])
        out[k] = x[j] - y[j] * (x[j + 1] - x[j]) / (y[j + 1] - y[j])
    return out


def _period(x: np.ndarray, y: np.ndarray) -> float:
    """Twice the mean spacing of the hysteresis zero crossings (NaN with fewer than 3)."""
    c = _crossings(x, y)
    return 2.0 * float(np.mean(np.diff(c))) if c.size >= 3 else math.nan


def metrics(series: dict[str, Any]) -> dict[str, float]:
    """The comparison table's numbers for one mode (see the module notes).

    ``series``: per-record arrays ``time (k,)``, ``distance (k,)``, ``normal_force (k, n)``,
    ``lateral_displacement (k, n)``, ``attack_angle (k, n)``, ``speed (k,)`` or ``(k, n)``,
    ``gap (k, n)``; scalars ``weight`` [N], ``steps``, ``wall_time_s``, ``dt``; optional
    ``lead`` (indices of the leading wheelset, default all wheels).
    """
    t = np.asarray(series["time"])
    keep = t >= t[0] + SETTLE_TIME
    fn = np.asarray(series["normal_force"])[keep]
    y = np.asarray(series["lateral_displacement"])[keep]
    att = np.asarray(series["attack_angle"])[keep]
    x = np.asarray(series["distance"])[keep]
    tk = t[keep]
    v = np.asarray(series["speed"])
    v = v.mean(axis=1) if v.ndim == 2 else v
    lead = np.asarray(series.get("lead", np.arange(y.shape[1])))
    half = y.shape[0] // 2
    y_lead = y[:, lead].mean(axis=1)
    wl = _period(x, y_lead)
    period = _period(tk, y_lead)
    wl_each = np.array([_period(x, y[:, k]) for k in range(y.shape[1])])
    spread = (
        float(np.nanmax(np.abs(wl_each / wl - 1.0)))
        if math.isfinite(wl) and np.isfinite(wl_each).any()
        else math.nan
    )
    a0 = float(np.max(np.abs(y_lead[:half]))) if half else math.nan
    a1 = float(np.max(np.abs(y_lead[half:])))
    steps = int(series["steps"])
    wall = float(series["wall_time_s"])
    sim_time = steps * float(series["dt"])
    mean_w = np.mean(fn, axis=0)
    return {
        "normal_load_total_n": float(np.sum(mean_w)),
        "normal_load_mean": float(np.sum(mean_w) / series["weight"]),
        "normal_load_scatter": float(np.max(np.std(fn, axis=0) / np.abs(mean_w))),
        "wavelength_m": wl,
        "wavelength_spread": spread,
        "frequency_hz": 1.0 / period if math.isfinite(period) else math.nan,
        "lateral_amplitude_m": float(np.max(np.abs(y[half:]))),
        "amplitude_ratio": a1 / a0 if a0 > 0 else math.nan,
        "attack_angle_rad": float(np.max(np.abs(att[half:]))),
        "speed_loss": float(1.0 - v[-1] / v[keep][0]),
        "gap_m": float(np.nanmax(np.where(_gap_carrying(series)[keep],
                                          np.abs(np.asarray(series["gap"])[keep]), np.nan),
                                 initial=0.0)),
        "us_per_step": 1e6 * wall / max(steps, 1),
        "real_time_factor": sim_time / wall if wall > 0 else math.nan,
    }


def agreement(series: dict[str, Any], reference: dict[str, Any]) -> dict[str, float]:
    """How far ``series`` is from ``reference`` (both as in :func:`metrics`), see module notes.

    ``series`` is interpolated onto the reference's record times after :data:`SETTLE_TIME`
    (within the common span), so modes run with different time steps compare too.
    """
    tr = np.asarray(reference["time"])
    ts = np.asarray(series["time"])
    keep = (tr >= tr[0] + SETTLE_TIME) & (tr <= ts[-1])
    t = tr[keep]

    def on_grid(a: np.ndarray) -> np.ndarray:
        a = np.asarray(a)
        return np.stack([np.interp(t, ts, a[:, k]) for k in range(a.shape[1])], axis=1)

    n_ref = np.asarray(reference["normal_force"])[keep]
    n_s = on_grid(series["normal_force"])
    # The static wheel load is the reference's mean ΣN / n, not mg / n: suspension preloads
    # standing for a carbody carry most of a suspended wheelset's load.
    static = float(np.mean(n_ref.sum(axis=1))) / n_ref.shape[1]
    lead = np.asarray(reference.get("lead", np.arange(n_ref.shape[1])))
    y_ref = np.asarray(reference["lateral_displacement"])[keep][:, lead].mean(axis=1)
    y_s = on_grid(series["lateral_displacement"])[:, lead].mean(axis=1)
    y_max = float(np.max(np.abs(y_ref)))
    return {
        "normal_mean_diff": float(np.max(np.abs(n_s.mean(axis=0) - n_ref.mean(axis=0))) / static),
        "normal_rms_diff": float(np.sqrt(np.mean((n_s - n_ref) ** 2))) / static,
        "normal_exceed_frac": float(
            np.mean(np.max(np.abs(n_s - n_ref), axis=1) > AGREE_NORMAL * static)
        ),
        "lateral_diff": float(np.max(np.abs(y_s - y_ref))) / y_max if y_max > 0 else math.nan,
    }


_COLUMNS = [
    ("normal_load_total_n", "ΣN [kN]", "{:.3f}", 1e-3),
    ("normal_load_mean", "ΣN / mg", "{:.5f}"),
    ("normal_load_scatter", "N scatter", "{:.2e}"),
    ("wavelength_m", "wavelength [m]", "{:.3f}"),
    ("frequency_hz", "frequency [Hz]", "{:.3f}"),
    ("lateral_amplitude_m", "amplitude [mm]", "{:.3f}", 1e3),
    ("amplitude_ratio", "amp. 2nd/1st half", "{:.3g}"),
    ("attack_angle_rad", "attack [mrad]", "{:.3f}", 1e3),
    ("speed_loss", "speed loss [%]", "{:.4f}", 1e2),
    ("gap_m", "gap [µm]", "{:.3f}", 1e6),
    ("us_per_step", "µs/step", "{:.0f}"),
    ("real_time_factor", "real-time ×", "{:.2f}"),
]

_AGREEMENT_COLUMNS = [
    ("normal_mean_diff", "max_k Δ mean N_k / N_static", "{:.2e}"),
    ("normal_rms_diff", "RMS ΔN_k / N_static", "{:.2e}"),
    ("normal_exceed_frac", "records with ΔN > 0.1 %", "{:.2%}"),
    ("lateral_diff", "max Δy / max y", "{:.2e}"),
]


def _table(
    rows: dict[str, dict[str, float]], columns: list | None = None, first: str = "mode"
) -> list[str]:
    columns = _COLUMNS if columns is None else columns
    head = f"| {first} | " + " | ".join(c[1] for c in columns) + " |"
    lines = [head, "|" + "---|" * (len(columns) + 1)]
    for mode, r in rows.items():
        cells = []
        for col in columns:
            val = r.get(col[0], math.nan) * (col[3] if len(col) > 3 else 1.0)
            cells.append(col[2].format(val) if math.isfinite(val) else "–")
        lines.append(f"| {mode} | " + " | ".join(cells) + " |")
    return lines


PLOT_DPI = 66  # with PLOT_POINTS, keeps a five-panel figure under ~150 kB (committed reports)
PLOT_POINTS = 3000  # per line: ~5 per pixel column of the 8-inch figure


def plot_series(series: dict[str, dict[str, Any]], path: Path, title: str = "") -> Path:
    """Overlaid plots of the table's quantities vs distance, one line per mode (PNG).

    After :data:`SETTLE_TIME`, decimated to :data:`PLOT_POINTS` per line. Leading wheelset's
    lateral displacement and attack angle, wheel 0's normal force (its scatter), forward speed,
    constraint gap (|h1| or native penetration, max over wheels carrying load).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(5, 1, figsize=(8, 9), sharex=True)
    for mode, s in series.items():
        t = np.asarray(s["time"])
        keep = t >= t[0] + SETTLE_TIME  # as the metrics: no settling transient
        # At most PLOT_POINTS per line: the figure cannot show more, and the PNG stays small.
        keep = np.flatnonzero(keep)[:: max(1, -(-int(keep.sum()) // PLOT_POINTS))]
        s = {
            k: (np.asarray(v)[keep] if np.ndim(v) and len(v) == t.size else v) for k, v in s.items()
        }
        x = np.asarray(s["distance"])
        lead = np.asarray(s.get("lead", [0]))
        lw = 1.0 if mode != "native" else 0.8
        y = np.asarray(s["lateral_displacement"])[:, lead].mean(axis=1)
        ax[0].plot(x, 1e3 * y, label=mode, lw=lw)
        ax[1].plot(x, 1e3 * np.asarray(s["attack_angle"])[:, lead].mean(axis=1), lw=lw)
        ax[2].plot(x, np.asarray(s["normal_force"])[:, 0] / 1e3, lw=lw)
        v = np.asarray(s["speed"])
        ax[3].plot(x, v.mean(axis=1) if v.ndim == 2 else v, lw=lw)
        carrying = np.where(_gap_carrying(s), np.abs(np.asarray(s["gap"])), 0.0)
        ax[4].plot(x, 1e6 * np.nanmax(carrying, axis=1), lw=lw)
    ax[0].set_ylabel("lateral y,\nleading ws [mm]")
    ax[1].set_ylabel("attack angle,\nleading ws [mrad]")
    ax[2].set_ylabel("normal force,\nwheel 0 [kN]")
    ax[3].set_ylabel("speed [m/s]")
    ax[4].set_ylabel("gap [µm]")
    ax[4].set_xlabel("distance [m]")
    ax[0].legend(loc="upper right", fontsize=8)
    if title:
        ax[0].set_title(title, fontsize=10)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=PLOT_DPI)
    plt.close(fig)
    return path


def _simulation_series(path: Path, mode: str, args: argparse.Namespace) -> dict[str, Any]:
    from wheelrail_mj.commands.run import offset_lateral
    from wheelrail_mj.simulation import Simulation

    sim = Simulation(
        path,
        layout=args.track,
        speed=args.speed,
        dt=args.dt,
        normal=mode,
        on_lift=getattr(args, "on_lift", "stop"),
    )
    if args.lateral:
        offset_lateral(sim, args.lateral)
    res = sim.run(args.duration, progress=False)
    info = res.info
    m = sim.model
    # the wheel's normal load: its main contact and its second (flange or two-point) contact,
    # as the native mode's sum over a wheel's tread and flange geoms
    arrays = dict(res.arrays)
    # h1 is the main contact's gap: its constraint error only where that contact carries
    carrying = np.asarray(arrays["normal_force"]) > 0
    arrays["normal_force"] = np.asarray(arrays["normal_force"]) + np.asarray(
        arrays["flange_force"])
    s = {
        k: arrays[k]
        for k in (
            "time",
            "distance",
            "normal_force",
            "flange_force",
            "lateral_displacement",
            "attack_angle",
            "speed",
            "gap",
        )
    }
    s.update(
        gap_carrying=carrying,
        weight=float(m.body_mass.sum() * -m.opt.gravity[2]),
        steps=int(info["steps"]),
        wall_time_s=float(info["wall_time_s"]),
        dt=float(m.opt.timestep),
        stopped=None if info.get("stopped") is None else str(info.get("stopped")),
        wheel_names=tuple(res.wheel_names),
    )
    return s


def compare_series(
    path: str | Path,
    *,
    modes: tuple[str, ...] | list[str] = MODES,
    track: str | None = None,
    speed: float | None = None,
    duration: float = 2.0,
    dt: float = 1e-3,
    dt_native: float = DEFAULT_NATIVE_DT,
    lateral: float = 1e-3,
    on_lift: str = "stop",
    verbose: bool = True,
) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """Run the scenario in each of ``modes``; (scenario dict, {mode: series}).

    Every series carries ``lead`` (:func:`leading_wheels`). Raises ValueError for an unknown
    mode or a missing file.
    """
    from wheelrail_mj.mjcf import load_vehicle

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such MJCF file")
    bad = [x for x in modes if x not in MODES]
    if bad:
        raise ValueError(f"modes: unknown {', '.join(bad)}; choose from {', '.join(MODES)}")
    vehicle = load_vehicle(path, layout=track)
    if speed is None:
        speed = float(vehicle.drive.speed) if vehicle.drive is not None else 10.0
    lead = leading_wheels(vehicle)
    args = argparse.Namespace(
        track=track, speed=speed, duration=duration, dt=dt, lateral=lateral, on_lift=on_lift
    )
    series: dict[str, dict[str, Any]] = {}
    for mode in modes:
        if mode == "native":
            series[mode] = run_native(
                vehicle, speed=speed, duration=duration, dt=dt_native, lateral=lateral
            )
        else:
            series[mode] = _simulation_series(path, mode, args)
        series[mode]["lead"] = lead
        if verbose:
            s = series[mode]
            stop = f" (stopped: {s['stopped']})" if s.get("stopped") else ""
            print(f"{mode}: {s['steps']} steps in {s['wall_time_s']:.1f} s{stop}", flush=True)
    scenario = {
        "model": str(path),
        "track": track,
        "speed": speed,
        "duration": duration,
        "dt": dt,
        "dt_native": dt_native,
        "lateral": lateral,
        "on_lift": on_lift,
        "leading_wheels": [vehicle.wheels[k].name for k in lead],
    }
    return scenario, series


def summarise(series: dict[str, dict[str, Any]]) -> tuple[dict, dict]:
    """({mode: metrics}, {mode: agreement with equality}) of :func:`compare_series`' output."""
    rows = {mode: metrics(s) for mode, s in series.items()}
    agree = (
        {m: agreement(s, series["equality"]) for m, s in series.items() if m != "equality"}
        if "equality" in series
        else {}
    )
    return rows, agree


def report_lines(scenario: dict, rows: dict, agree: dict, series: dict | None = None) -> list[str]:
    """The markdown table lines of one scenario (modes table, then agreement with equality)."""
    lines = _table(rows)
    stops = {m: s.get("stopped") for m, s in (series or {}).items() if s.get("stopped")}
    for m, why in stops.items():
        lines += ["", f"{m}: stopped early: {why}"]
    if agree:
        lines += ["", "Against the equality mode:", ""]
        lines += _table(agree, _AGREEMENT_COLUMNS, first="mode vs equality")
    return lines


def run(args: argparse.Namespace) -> int:
    from wheelrail_mj.results import OutputFolder

    with OutputFolder(args.out, overwrite=getattr(args, "overwrite", False)) as folder:
        return _run(args, folder)


def _run(args: argparse.Namespace, folder) -> int:
    from wheelrail_mj.cli import CommandError

    path = Path(args.model)
    modes = [x.strip() for x in args.modes.split(",") if x.strip()]
    out = folder.path
    try:
        scenario, series = compare_series(
            path,
            modes=modes,
            track=args.track,
            speed=args.speed,
            duration=args.duration,
            dt=args.dt,
            dt_native=args.dt_native,
            lateral=args.lateral,
            on_lift=getattr(args, "on_lift", "stop"),
        )
    except ValueError as e:
        raise CommandError(str(e)) from e
    out.mkdir(parents=True, exist_ok=True)
    rows, agree = summarise(series)
    fig = plot_series(series, out / "compare.png", title=path.name)
    (out / "compare.json").write_text(
        json.dumps({"scenario": scenario, "modes": rows, "agreement": agree}, indent=1)
    )
    speed = scenario["speed"]
    lines = [
        f"# Contact modes compared: {path.name}",
        "",
        f"Scenario: speed {speed:g} m/s, {args.duration:g} s, initial lateral offset "
        f"{1e3 * args.lateral:g} mm, track `{args.track or 'as in the model'}`, dt "
        f"{args.dt:g} s (native {args.dt_native:g} s). Wavelength, amplitude ratio and plots: "
        f"the leading wheelset ({', '.join(scenario['leading_wheels'])}).",
        "",
        *report_lines(scenario, rows, agree, series),
        "",
        f"![{fig.name}]({fig.name})",
    ]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    folder.register(fig, out / "compare.json", out / "report.md")
    print("\n".join(report_lines(scenario, rows, agree, series)))
    return 0
