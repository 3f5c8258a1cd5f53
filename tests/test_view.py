"""``wheelrail view``'s scene decoration, headless: the track and the layer's contact points
drawn into an ``MjvScene`` on a real Tramway 2000 state, and the followed body."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

from wheelrail_mj.commands.view import VIEW_TRACK_WINDOW, Decorator, decorate, follow_body
from wheelrail_mj.render import RAIL_SEGMENT, SLEEPER_SPACING, TRACK_WINDOW
from wheelrail_mj.simulation import Simulation

TRAMWAY = Path(__file__).resolve().parents[1] / "models" / "tramway2000" / "scene.xml"


def test_decorated_scene_holds_track_and_contact_points() -> None:
    sim = Simulation(TRAMWAY, speed=5.0, dt=1e-3, on_lift="release")
    for _ in range(5):
        sim.step()
    m, d = sim.model, sim.data
    body = follow_body(m, d)
    # the leading carbody: the front one, the farthest along the track (x = 8.5..10.3 m wheels)
    assert m.body(body).name == "front_carbody"
    sc = sim.solver.last
    scn = mujoco.MjvScene(m, maxgeom=5000)
    decorate(scn, sim.vehicle.track, d, body, sc)
    # expected count from the track drawing's rules: the window s ± 80 m clipped to one
    # TRACK_WINDOW beyond the track's ends, rails as chords of at most RAIL_SEGMENT (two rails),
    # a sleeper every SLEEPER_SPACING; one sphere and one force arrow per loaded wheel
    track = sim.vehicle.track
    s = float(track.local_frame(d.xipos[body][None, :]).s[0])
    lo = max(-TRACK_WINDOW, s - VIEW_TRACK_WINDOW)
    hi = min(track.length + TRACK_WINDOW, s + VIEW_TRACK_WINDOW)
    chords = max(2, math.ceil((hi - lo) / RAIL_SEGMENT) + 1) - 1
    sleepers = len(np.arange(math.ceil(lo / SLEEPER_SPACING) * SLEEPER_SPACING, hi,
                             SLEEPER_SPACING))
    n = sim.solver.n
    assert (sc.normal_force > 0).all()
    assert scn.ngeom == 2 * chords + sleepers + 2 * n
    geoms = [scn.geoms[k] for k in range(scn.ngeom)]
    spheres = np.array([g.pos for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE])
    arrows = [g for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_ARROW]
    boxes = [g for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_BOX]
    assert spheres.shape == (n, 3) and len(arrows) == n and len(boxes) == 2 * chords + sleepers
    # the markers sit at the layer's contact points Q. MjvGeom.pos is float32: Q rounds to
    # the nearest float32, an error of at most half an ulp, 2^-24 |Q| (0.6 µm at 10 m); the
    # 1e-9 m of a float64 comparison cannot be represented in the scene
    Q = np.asarray(sc.Q)
    np.testing.assert_allclose(spheres, Q.astype(np.float32), rtol=0, atol=0)
    assert np.abs(spheres - Q).max() <= 2.0 ** -24 * np.abs(Q).max()
    # every geom is decoration (not pickable model geometry)
    assert all(g.category == mujoco.mjtCatBit.mjCAT_DECOR for g in geoms)


def test_decorator_redraws_without_piling_up() -> None:
    sim = Simulation(TRAMWAY, speed=5.0, dt=1e-3, on_lift="release")
    sim.step()
    m, d = sim.model, sim.data
    deco = Decorator(sim.vehicle.track, follow_body(m, d))
    scn = mujoco.MjvScene(m, maxgeom=5000)
    deco(scn, d, sim.solver.last)
    first = scn.ngeom
    sim.step()
    deco(scn, d, sim.solver.last)  # each frame replaces the last frame's geoms
    assert scn.ngeom == first
    deco(scn, d, None)  # no step yet: the track alone
    assert scn.ngeom == first - 2 * sim.solver.n
