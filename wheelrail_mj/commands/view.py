"""``wheelrail view MODEL.xml``: MuJoCo's interactive viewer with the wheel/rail layer running.

The simulation of ``wheelrail run`` steps in real time (or as fast as it can) inside
``mujoco.viewer.launch_passive``; the track is drawn into the viewer's user scene from the model's
layout, around the vehicle. Needs a display: on a headless machine the command says so and
points to ``wheelrail render``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

VIEW_TRACK_WINDOW = 80.0  # [m] of track drawn around the vehicle
TRACK_REFRESH = 0.5  # [s] wall time between redraws of the track geoms


def add_arguments(p: argparse.ArgumentParser) -> None:
    from wheelrail_mj.cli import existing_file, finite, positive, positive_or_inf

    p.add_argument("model", type=existing_file,
                   help="annotated MJCF file (docs/mjcf_annotations.md)")
    p.add_argument("--track", default=None, help="track layout overriding the model's")
    p.add_argument("--speed", type=finite, default=None, help="forward speed [m/s]")
    p.add_argument("--dt", type=positive, default=1e-3, help="time step [s]")
    p.add_argument("--duration", type=positive_or_inf, default=float("inf"),
                   help="simulated time [s]")
    p.add_argument("--on-lift", choices=("stop", "release"), default="release")


def has_display() -> bool:
    """Whether an interactive window can open (X11 or Wayland on Linux; always elsewhere)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def run(args: argparse.Namespace) -> int:
    from wheelrail_mj.cli import CommandError

    path = Path(args.model)
    if not path.is_file():
        raise CommandError(f"{path}: no such MJCF file")
    if not has_display():
        raise CommandError(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset): the interactive viewer needs "
            f"one. fix: run it on a desktop, or film the run offscreen: wheelrail render {path} "
            "--out renders/view.mp4"
        )
    try:
        import mujoco.viewer
    except Exception as exc:  # glfw missing or broken
        raise CommandError(f"mujoco.viewer cannot start: {exc}. fix: pip install glfw, or use "
                           "wheelrail render") from exc
    from wheelrail_mj.render import track_geoms
    from wheelrail_mj.simulation import Simulation

    sim = Simulation(path, layout=args.track, speed=args.speed, dt=args.dt,
                     on_lift=args.on_lift)
    m, d = sim.model, sim.data
    track = sim.vehicle.track
    with mujoco.viewer.launch_passive(m, d) as viewer:
        last_track = -1e9
        t_wall0 = time.perf_counter()
        while viewer.is_running() and d.time < args.duration and not sim.stopped:
            sim.step()
            now = time.perf_counter()
            if now - last_track > TRACK_REFRESH:
                s = float(sim.vehicle.track.local_frame(d.subtree_com[0][None, :]).s[0])
                scn = viewer.user_scn
                scn.ngeom = 0
                for typ, size, pos, mat, rgba in track_geoms(
                        track, s - VIEW_TRACK_WINDOW, s + VIEW_TRACK_WINDOW):
                    if scn.ngeom >= scn.maxgeom:
                        break
                    mujoco.mjv_initGeom(scn.geoms[scn.ngeom], typ, size, pos, mat.reshape(9),
                                        np.asarray(rgba, np.float32))
                    scn.ngeom += 1
                last_track = now
            viewer.sync()
            lag = d.time - (time.perf_counter() - t_wall0)
            if lag > 0:  # no faster than real time
                time.sleep(lag)
    if sim.stopped:
        print(f"run stopped: {sim.stopped}", file=sys.stderr)
    return 0
