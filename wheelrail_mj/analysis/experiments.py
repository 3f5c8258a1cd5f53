"""The seed's vehicle experiments (Samin & Fisette §1.4.3, §1.4.4) as functions.

* :func:`bouncing_run`: the front carbody of fig. 1.13 on one BAS 2000, its pivot C driven at
  constant speed along a straight track; the carbody yaw at C shows the flange-to-flange
  bouncing of fig. 1.14, whose amplitude grows with the wheel/rail clearance; with a small
  clearance the vehicle settles against one rail, on the side of the initial perturbation.
* :func:`curve_entry`: the Tramway 2000 through the curve entry of fig. 1.17; the attack angle
  (fig. 1.16) of every wheel vs distance, and the peak and steady values per bogie (fig. 1.18).

The scripts ``benchmarks/study_bas2000_bouncing.py`` and ``benchmarks/study_tramway_curving.py``
run them at full length and draw the figures; the tests run them short.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from .clearance import with_clearance

MODELS = Path(__file__).resolve().parents[2] / "models"
FRONT_CARBODY = MODELS / "bas2000" / "scene_front_carbody.xml"
TRAMWAY = MODELS / "tramway2000" / "scene.xml"
YAW_JOINT = "front_carbody_yaw"
# A wheel is "on its flange" when its flange contact carries more than this [N] (the elastic-rail
# force of 2 µm penetration at 5e7 N/m: above the noise of a grazing contact).
FLANGE_ON = 100.0
# The front wheels "bounce" when their mean lateral position sweeps more than this fraction of
# the flange-to-flange play (2 x clearance) after the transient; otherwise they have settled.
BOUNCE_SWEEP = 0.5
# Bouncing metrics use the record after this fraction of the run (the start-up transient).
TRANSIENT_FRACTION = 0.3


@dataclass(frozen=True)
class BounceResult:
    """One run of :func:`bouncing_run`.

    Attributes
    ----------
    clearance : float [m]       wheel/rail lateral clearance of the run
    yaw0 : float [rad]          initial carbody yaw perturbation at C
    time : (k,) [s]
    yaw : (k,) [rad]            carbody yaw at C relative to the track (fig. 1.14)
    lateral : (k, 4) [m]        lateral displacement of the wheels (FL, FR, RL, RR)
    flange_force : (k, 4) [N]   flange contact normal force per wheel
    wheel_names : tuple of str
    amplitude : float [rad]     half the peak-to-peak yaw after the transient
    period : float [s]          mean period of the yaw oscillation after the transient (NaN if
                                it does not cross its mean at least 3 times)
    left_contact, right_contact : float   fraction of the time after the transient with a front
                                wheel on its left / right flange
    settled_side : int          +1 left, −1 right: the side of the mean lateral position of the
                                front wheels after the transient; 0 if they bounce (their mean
                                lateral position sweeps more than BOUNCE_SWEEP of the
                                flange-to-flange play 2 c)
    stopped : str | None        why the run stopped early, if it did
    """

    clearance: float
    yaw0: float
    time: np.ndarray
    yaw: np.ndarray
    lateral: np.ndarray
    flange_force: np.ndarray
    wheel_names: tuple[str, ...]
    amplitude: float
    period: float
    left_contact: float
    right_contact: float
    settled_side: int
    stopped: str | None


def _variant(path: Path, clearance: float | None, folder: Path) -> Path:
    if clearance is None:
        return path
    out = folder / f"{path.stem}_c{1e3 * clearance:.2f}mm.xml"
    out.write_text(with_clearance(path, clearance).to_xml())
    return out


def bouncing_run(
    clearance: float | None = 0.0039,
    *,
    yaw0: float = 2e-4,
    speed: float = 10.0,
    duration: float = 8.0,
    dt: float = 1e-3,
    record_every: int = 5,
    path: str | Path = FRONT_CARBODY,
) -> BounceResult:
    """Run the §1.4.3 front-carbody experiment (fig. 1.13–1.14) once.

    Parameters
    ----------
    clearance : lateral wheel/rail clearance [m] (the seed's BAS 2000: 3.9 mm); None: the
        model's own
    yaw0 : initial carbody yaw at C [rad] (the perturbation; its sign picks the side)
    speed : speed of C [m/s]
    duration : simulated time [s]
    dt, record_every : time step [s], record every k-th step
    """
    from wheelrail_mj.simulation import Simulation

    with tempfile.TemporaryDirectory() as tmp:
        model_path = _variant(Path(path), clearance, Path(tmp))
        sim = Simulation(model_path, speed=speed, dt=dt, on_lift="release",
                         record_every=record_every, settle=True)
    m, d = sim.model, sim.data
    yaw_adr = m.jnt_qposadr[m.joint(YAW_JOINT).id]
    d.qpos[yaw_adr] += yaw0
    mujoco.mj_forward(m, d)
    sim.settle()
    res = sim.run(duration, progress=False)
    yaw = np.asarray(res.qpos)[:, yaw_adr]
    t = np.asarray(res.time)
    lat = np.asarray(res.lateral_displacement)
    ff = np.asarray(res.flange_force)
    names = tuple(res.wheel_names)
    cl = float("nan") if clearance is None else float(clearance)
    return BounceResult(clearance=cl, yaw0=float(yaw0), time=t, yaw=yaw, lateral=lat,
                        flange_force=ff, wheel_names=names,
                        **bounce_metrics(t, yaw, lat, ff, names, clearance=_model_clearance(sim)),
                        stopped=sim.stopped)


def _model_clearance(sim) -> float:
    from .clearance import flange_clearance

    m = sim.model
    d = mujoco.MjData(m)
    sim.vehicle.reset(d)
    y = abs(float(d.site_xpos[sim.vehicle.site_ids[0]][1]))
    return flange_clearance(y).clearance


def bounce_metrics(t: np.ndarray, yaw: np.ndarray, lateral: np.ndarray,
                   flange_force: np.ndarray, names: tuple[str, ...], *, clearance: float) -> dict:
    """Amplitude, period, flange-contact fractions and settled side after the transient.

    ``lateral`` (k, n) [m] and ``flange_force`` (k, n) [N] per wheel, ``clearance`` [m]."""
    k0 = int(TRANSIENT_FRACTION * len(t))
    tt, yy = t[k0:], yaw[k0:]
    amp = 0.5 * float(np.ptp(yy)) if yy.size else float("nan")
    c = yy - yy.mean()
    up = np.flatnonzero((c[:-1] < 0) & (c[1:] >= 0))
    period = float(np.mean(np.diff(tt[up]))) if up.size >= 3 else float("nan")
    front = [k for k, n in enumerate(names) if n.endswith("FL") or n.endswith("FR")]
    on = flange_force[k0:][:, front] > FLANGE_ON
    left = [i for i, k in enumerate(front) if names[k].endswith("FL")]
    right = [i for i, k in enumerate(front) if names[k].endswith("FR")]
    lc = float(np.mean(np.any(on[:, left], axis=1))) if on.size else 0.0
    rc = float(np.mean(np.any(on[:, right], axis=1))) if on.size else 0.0
    y_front = lateral[k0:][:, front].mean(axis=1)
    if y_front.size == 0 or np.ptp(y_front) > BOUNCE_SWEEP * 2.0 * clearance:
        side = 0
    else:
        side = int(np.sign(np.mean(y_front)))
    return {"amplitude": amp, "period": period, "left_contact": lc, "right_contact": rc,
            "settled_side": side}


# -- §1.4.4 ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CurvingResult:
    """One run of :func:`curve_entry`.

    Attributes
    ----------
    distance : (k,) [m]             mean arc length of the wheels
    wheel_distance : (k, n) [m]     arc length of each wheel's local track point
    attack : (k, n) [rad]           attack angle of every wheel (docs/conventions.md)
    lateral : (k, n) [m]
    wheel_names : tuple of str
    bogie : tuple of str            bogie of each wheel: 'front BAS 2000', 'B4x4', 'rear BAS 2000'
    table : dict                    per bogie: peak |attack| [rad] and steady |attack| [rad]
                                    (mean over the wheels of the bogie, in the last
                                    ``steady_length`` m of the curve)
    stopped : str | None
    wall_time : float [s]
    """

    distance: np.ndarray
    wheel_distance: np.ndarray
    attack: np.ndarray
    lateral: np.ndarray
    wheel_names: tuple[str, ...]
    bogie: tuple[str, ...]
    table: dict
    stopped: str | None
    wall_time: float


def _bogie_of(name: str) -> str:
    if name.startswith("front_"):
        return "front BAS 2000"
    if name.startswith("rear_"):
        return "rear BAS 2000"
    return "B4x4"


def curve_entry(
    *,
    layout: str | None = None,
    speed: float = 5.0,
    duration: float | None = None,
    dt: float = 1e-3,
    record_every: int = 10,
    steady_length: float = 10.0,
    path: str | Path = TRAMWAY,
    out: str | Path | None = None,
) -> CurvingResult:
    """Run the §1.4.4 curve entry of the Tramway 2000 (fig. 1.17) and tabulate attack angles.

    Parameters
    ----------
    layout : track layout (default: the scene's: 20 m straight, 15 m clothoid, R = 30 m)
    speed : [m/s]
    duration : simulated time [s]; default: until the vehicle's rear is ``steady_length`` m
        into the curve's last part (the track length minus the vehicle's half length, over V)
    steady_length : [m] of the curve, at its end, where the steady attack angle is averaged
    out : optional folder for the streamed records (records.bin + records.json) and
        summary.json
    """
    from wheelrail_mj.simulation import Simulation

    sim = Simulation(path, layout=layout, speed=speed, dt=dt, on_lift="release",
                     record_every=record_every)
    track = sim.vehicle.track
    if duration is None:
        # the middle of the tram ends 12 m before the track end: its front wheels stay on it
        duration = max(0.0, (track.length - 12.0) / speed)
    res = sim.run(duration, progress=False, out=out)
    names = tuple(res.wheel_names)
    bogie = tuple(_bogie_of(n) for n in names)
    attack = np.asarray(res.attack_angle)
    m = sim.model
    q = np.asarray(res.qpos)
    # arc length of each wheel from its recorded position
    sdist = np.empty_like(attack)
    dd = mujoco.MjData(m)
    hint = None
    for k in range(q.shape[0]):
        dd.qpos[:] = q[k]
        mujoco.mj_kinematics(m, dd)
        fr = track.local_frame(dd.site_xpos[sim.vehicle.site_ids], hint)
        hint = fr.s
        sdist[k] = fr.s
    # curve start: the end of the last non-curve segment
    seg_end = np.cumsum([s.length for s in track.segments])
    kinds = [s.kind for s in track.segments]
    curve_end = float(seg_end[-1])
    table = {}
    for b in ("front BAS 2000", "B4x4", "rear BAS 2000"):
        cols = [k for k, bb in enumerate(bogie) if bb == b]
        a = np.abs(attack[:, cols])
        s_b = sdist[:, cols]
        steady = (s_b > curve_end - steady_length - 12.0) & (s_b <= curve_end - 12.0)
        in_curve = s_b > float(seg_end[kinds.index("curve") - 1]) if "curve" in kinds else \
            np.ones_like(s_b, bool)
        table[b] = {
            "peak_rad": float(a.max()) if a.size else float("nan"),
            "steady_rad": float(a[steady].mean()) if np.any(steady) else float("nan"),
            "steady_in_curve_rad": float(a[in_curve].mean()) if np.any(in_curve)
            else float("nan"),
        }
    return CurvingResult(distance=np.asarray(res.distance), wheel_distance=sdist, attack=attack,
                         lateral=np.asarray(res.lateral_displacement), wheel_names=names,
                         bogie=bogie, table=table, stopped=sim.stopped,
                         wall_time=float(sim.wall_time))
