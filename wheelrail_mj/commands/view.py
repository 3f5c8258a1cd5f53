"""``wheelrail view MODEL.xml``: MuJoCo's interactive viewer with the wheel/rail layer running.

A plain ``mujoco.mj_step`` loop under :func:`wheelrail_mj.attach` (the layer of a
:class:`~wheelrail_mj.simulation.Simulation`, which places the vehicle on its rails and sets its
speed) inside ``mujoco.viewer.launch_passive``, in real time or as fast as it can. The camera
tracks the leading carbody (the wheelset of a wheelset model); the track (rails and sleepers, as
:mod:`wheelrail_mj.render` draws them for the videos) and the layer's contact points and contact
forces are drawn into the viewer's user scene by :func:`decorate`. Needs a display: on a headless
machine the command says so and points to ``wheelrail render``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

VIEW_TRACK_WINDOW = 80.0  # [m] of track drawn ahead of and behind the followed body
TRACK_REDRAW = 10.0  # [m] the followed body moves before the track geoms are recomputed
FRAME_PERIOD = 1.0 / 30.0  # [s] wall time between viewer syncs (30 frames per second)
FOLLOW_AZIMUTH = 60.0  # [deg] from the track's start direction (+x): side-front view
FOLLOW_ELEVATION = -20.0  # [deg]
FOLLOW_DISTANCE = 8.0  # [m] at least; 0.6 model extents for a long vehicle (its leading part)
POINT_RADIUS = 0.08  # [m] contact markers: half hidden in wheel and rail, seen from 8-15 m
LEADING_MASS = 0.5  # a body of this fraction of the heaviest one's mass can lead


def add_arguments(p: argparse.ArgumentParser) -> None:
    from wheelrail_mj.cli import mjcf_file, positive, positive_or_inf, speed

    p.add_argument("model", type=mjcf_file,
                   help="annotated MJCF file (docs/mjcf_annotations.md)")
    p.add_argument("--track", default=None, help="track layout overriding the model's")
    p.add_argument("--speed", type=speed, default=None, help="forward speed [m/s]")
    p.add_argument("--dt", type=positive, default=1e-3, help="time step [s]")
    p.add_argument("--duration", type=positive_or_inf, default=float("inf"),
                   help="simulated time [s]")
    p.add_argument("--on-lift", choices=("stop", "release"), default="release")


def has_display() -> bool:
    """Whether an interactive window can open (X11 or Wayland on Linux; always elsewhere)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def follow_body(model: mujoco.MjModel, data: mujoco.MjData) -> int:
    """The body the camera tracks: of the bodies with at least LEADING_MASS of the heaviest
    body's own mass (the carbodies of a tram, the wheelset of a wheelset model; not the
    wheels, frames or a generated driver), the one farthest along +x (the track's start
    direction) in ``data``'s pose."""
    mass = np.asarray(model.body_mass)
    heavy = np.flatnonzero(mass >= LEADING_MASS * mass[1:].max())
    heavy = heavy[heavy > 0]
    return int(heavy[np.argmax(np.asarray(data.xipos)[heavy, 0])])


def contact_overlay(sc: Any) -> Any:
    """The layer's contact points Q (world) and the total contact force on each wheel there
    (normal, creep and flange forces), for :func:`wheelrail_mj.render.add_overlay`."""
    from wheelrail_mj.render import Overlay

    if sc is None:
        return None
    f = (sc.normal_force[:, None] * sc.normal + sc.creep_force[:, 0:1] * sc.T[:, 0]
         + sc.creep_force[:, 1:2] * sc.T[:, 1] + sc.flange_force)
    ok = np.all(np.isfinite(sc.Q), axis=1) & np.all(np.isfinite(f), axis=1)
    return Overlay(points=np.asarray(sc.Q)[ok], forces=f[ok])


class Decorator:
    """Draws the track around the followed body and the layer's contacts into a scene."""

    def __init__(self, track: Any, body: int, window: float = VIEW_TRACK_WINDOW) -> None:
        self.track = track
        self.body = body
        self.window = float(window)
        self._geoms: list = []
        self._s_drawn = math.nan
        self._hint: np.ndarray | None = None

    def __call__(self, scn: mujoco.MjvScene, data: mujoco.MjData, sc: Any) -> None:
        """Replace ``scn``'s geoms by the track within ``window`` of the followed body and
        the contact points and forces of ``sc`` (a StepContact, or None)."""
        from wheelrail_mj.render import add_geoms, add_overlay, track_geoms

        fr = self.track.local_frame(np.asarray(data.xipos[self.body])[None, :], self._hint)
        self._hint = np.asarray(fr.s)
        s = float(self._hint[0])
        if not abs(s - self._s_drawn) < TRACK_REDRAW:
            self._geoms = track_geoms(self.track, s - self.window, s + self.window)
            self._s_drawn = s
        scn.ngeom = 0
        add_geoms(scn, self._geoms)
        ov = contact_overlay(sc)
        if ov is not None:
            add_overlay(scn, ov, POINT_RADIUS)


def decorate(scn: mujoco.MjvScene, track: Any, data: mujoco.MjData, body: int, sc: Any,
             window: float = VIEW_TRACK_WINDOW) -> None:
    """One-off :class:`Decorator`: ``scn`` holds the track within ``window`` [m] of ``body``
    and the contact points and forces of ``sc``."""
    Decorator(track, body, window)(scn, data, sc)


def place_camera(cam: mujoco.MjvCamera, model: mujoco.MjModel, body: int) -> None:
    """A tracking camera on ``body`` (side-front view; the mouse still turns and zooms it)."""
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = body
    cam.distance = max(FOLLOW_DISTANCE, 0.6 * float(model.stat.extent))
    cam.azimuth = FOLLOW_AZIMUTH
    cam.elevation = FOLLOW_ELEVATION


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
    from wheelrail_mj.plugin import attach
    from wheelrail_mj.simulation import Simulation

    sim = Simulation(path, layout=args.track, speed=args.speed, dt=args.dt,
                     on_lift=args.on_lift)
    m, d = sim.model, sim.data
    body = follow_body(m, d)
    deco = Decorator(sim.vehicle.track, body)
    # the viewer first: launch_passive calls mj_forward, which would run the layer's callback
    with mujoco.viewer.launch_passive(m, d) as viewer, \
            attach(m, d, layer=sim.layer) as layer:
        place_camera(viewer.cam, m, body)
        t_wall0 = time.perf_counter()
        t_sim0 = d.time
        while viewer.is_running() and d.time < args.duration and layer.running:
            frame_end = time.perf_counter() + FRAME_PERIOD
            with viewer.lock():
                while time.perf_counter() < frame_end and d.time < args.duration:
                    mujoco.mj_step(m, d)
                    if not layer.running:
                        break
                deco(viewer.user_scn, d, layer.last)
            viewer.sync()
            lag = (d.time - t_sim0) - (time.perf_counter() - t_wall0)
            if lag > 0:  # no faster than real time
                time.sleep(lag)
    if layer.stopped:
        print(f"run stopped: {layer.stopped}", file=sys.stderr)
    return 0
