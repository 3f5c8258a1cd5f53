"""``wheelrail render MODEL.xml --out renders/NAME.mp4``: simulate and film a vehicle offscreen.

The run is the wheel/rail simulation of ``wheelrail run`` (its results go to ``renders/NAME/``:
records.bin, summary.json); every ``1 / (fps dt)`` steps a frame is rendered with a camera
following the vehicle along the track, the track drawn from its layout, and (``--overlays``) the
contact points and the wheel/rail forces. ``--kinematic`` skips the dynamics and moves the
vehicle rigidly along the track (a preview). Without OpenGL the run still writes its results,
then the command says which packages bring EGL or OSMesa, and exits with status 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np


def add_arguments(p: argparse.ArgumentParser) -> None:
    from wheelrail_mj.cli import mjcf_file, positive, positive_int, speed

    p.add_argument("model", type=mjcf_file,
                   help="annotated MJCF file (docs/mjcf_annotations.md)")
    p.add_argument("--track", default=None, help="track layout overriding the model's")
    p.add_argument("--speed", type=speed, default=None, help="forward speed [m/s]")
    p.add_argument("--duration", type=positive, default=3.0, help="simulated time [s]")
    p.add_argument("--dt", type=positive, default=1e-3, help="time step [s]")
    p.add_argument("--fps", type=positive, default=30.0, help="video frame rate [1/s]")
    p.add_argument("--width", type=positive_int, default=640, help="[pixels]")
    p.add_argument("--height", type=positive_int, default=480, help="[pixels]")
    p.add_argument("--camera", default=None,
                   help="a camera of the model (default: one following the vehicle)")
    p.add_argument("--follow", default=None,
                   help="body whose subtree the camera follows (default: the whole vehicle)")
    p.add_argument("--overlays", action="store_true",
                   help="draw contact points and force arrows")
    p.add_argument("--kinematic", action="store_true",
                   help="no dynamics: move the vehicle rigidly along the track (preview)")
    p.add_argument("--on-lift", choices=("stop", "release"), default="release")
    p.add_argument("--out", required=True, help="video file (.mp4, .gif, or .png: last frame); "
                   "the run's results go to the folder of the same name without the suffix")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing video and an earlier run's results folder")


def _world_forces(sc) -> np.ndarray:
    """Total wheel/rail force on each wheel, world frame (n, 3) [N]."""
    return (sc.normal_force[:, None] * sc.normal + sc.creep_force[:, 0:1] * sc.T[:, 0]
            + sc.creep_force[:, 1:2] * sc.T[:, 1] + sc.flange_force)


def run(args: argparse.Namespace) -> int:
    from wheelrail_mj.cli import CommandError
    from wheelrail_mj.render import RenderError, RenderUnavailable

    path = Path(args.model)
    out = Path(args.out)
    if out.suffix.lower() not in (".mp4", ".gif", ".png"):
        raise CommandError(f"--out {out}: give a .mp4, .gif or .png file")
    if out.is_dir():
        raise CommandError(f"--out {out}: is a folder; fix: give a video file path")
    overwrite = bool(getattr(args, "overwrite", False))
    if out.exists() and not overwrite:
        raise CommandError(f"--out {out}: the file exists; fix: give another path or add "
                           "--overwrite")

    if args.kinematic:
        from wheelrail_mj.mjcf import load_vehicle
        from wheelrail_mj.render import kinematic_qpos, render_trajectory

        v = load_vehicle(path, layout=args.track)
        speed = args.speed if args.speed is not None else (
            v.drive.speed if v.drive is not None else 10.0)
        t = np.arange(0.0, args.duration + 1e-12, 1.0 / args.fps)
        q = kinematic_qpos(v, t, speed)
        try:
            render_trajectory(v.model, q, out, track=v.track, width=args.width,
                              height=args.height, camera=args.camera, fps=args.fps,
                              follow_body=args.follow)
        except (RenderError, RenderUnavailable) as exc:
            raise CommandError(str(exc)) from exc
        print(f"{out}: {len(t)} frames, kinematic preview at {speed:g} m/s")
        return 0

    from wheelrail_mj.results import OutputFolder

    with OutputFolder(out.with_suffix(""), overwrite=overwrite) as folder:
        return _simulate(args, path, out, folder)


def _simulate(args: argparse.Namespace, path: Path, out: Path, folder) -> int:
    from wheelrail_mj.cli import CommandError, RunFailed
    from wheelrail_mj.render import Overlay, RenderError, RenderUnavailable, VideoRecorder
    from wheelrail_mj.simulation import Simulation
    from wheelrail_mj.solver import DivergenceError

    sim = Simulation(path, layout=args.track, speed=args.speed, dt=args.dt,
                     on_lift=args.on_lift)
    every = max(1, int(round(1.0 / (args.fps * args.dt))))
    rec = None
    video_error: str | None = None
    try:
        rec = VideoRecorder(sim.model, width=args.width, height=args.height,
                            camera=args.camera, track=sim.vehicle.track,
                            follow_body=args.follow, fps=1.0 / (every * args.dt))
    except RenderError as exc:
        raise CommandError(str(exc)) from exc
    except RenderUnavailable as exc:
        video_error = str(exc)

    step = {"k": 0}

    def grab(s) -> None:
        if rec is None or step["k"] % every:
            step["k"] += 1
            return
        step["k"] += 1
        ov = None
        sc = s.solver.last
        if args.overlays and sc is not None:
            ov = Overlay(points=sc.Q, forces=_world_forces(sc))
        rec.add_frame(s.data, ov)

    sim.callbacks.append(grab)
    results_dir = folder.path
    try:
        res = sim.run(args.duration, progress=True, out=folder)
    except DivergenceError as exc:
        raise RunFailed(f"the run diverged: {exc}; the results so far, marked incomplete, "
                        f"are in {results_dir}") from exc
    finally:
        if rec is not None and rec.frames:
            rec.write(out)
        if rec is not None:
            rec.close()
    info = res.info
    print(f"{path}: {info['sim_time_s']:.3f} s simulated in {info['wall_time_s']:.1f} s; "
          f"results in {results_dir}")
    if sim.stopped:
        print(f"run stopped: {sim.stopped}", file=sys.stderr)
    if video_error is not None:
        print(f"wheelrail render: no video: {video_error}", file=sys.stderr)
        return 2
    n = len(rec.frames) if rec is not None else 0
    print(f"{out}: {n} frames at {1.0 / (every * args.dt):.3g} fps "
          f"({math.ceil(args.width)}x{args.height})")
    return 0
