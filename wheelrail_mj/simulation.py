"""``Simulation``: load an annotated MJCF vehicle, choose track, speed, step and modes; step, run,
record.

>>> sim = Simulation("models/wheelset/wheelset_s1002.xml", speed=20.0, dt=1e-3)
>>> res = sim.run(2.0)
>>> res.normal_force.shape        # (records, wheels)

Per step the wheel/rail layer of :mod:`wheelrail_mj.solver` runs between ``mj_step1`` and
``mj_step2`` (no MuJoCo callback is installed: they are process-global). Recording is at every
``record_every``-th step into preallocated arrays (:mod:`wheelrail_mj.results`); with an output
folder the rows so far are written every :data:`~wheelrail_mj.results.FLUSH_SECONDS` and when the
run ends, also by Ctrl-C or SIGTERM, so an interrupted run leaves readable results.
"""

from __future__ import annotations

import dataclasses
import math
import signal
import sys
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from wheelrail_mj.results import FLUSH_SECONDS, Recorder, Results
from wheelrail_mj.solver import (
    DerailmentStop,
    DivergenceError,
    SolverOptions,
    StepContact,
    WheelRailSolver,
)

PROGRESS_AFTER_S = 3.0  # wall seconds before a progress bar appears (short runs stay quiet)
PROGRESS_EVERY_S = 0.5
SETTLE_ITERATIONS = 4  # vertical placement of the vehicle on its rails at the start
_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
}


class Simulation:
    """A vehicle on its track with the wheel/rail layer.

    Parameters
    ----------
    vehicle : path of an annotated MJCF file, or a loaded ``wheelrail_mj.mjcf.Vehicle``
    layout : track layout string overriding the model's (``wheelrail:track`` layout)
    speed : initial forward speed [m/s] (bodies moving along the track, wheels rolling at
        V / r0); None: the drive's speed if the model has one, else 0
    dt : time step [s]
    normal : ``"equality"`` (custom solver loop, default) or ``"contact"`` (injected MuJoCo
        condim-1 contacts)
    creep_law : a law of :data:`wheelrail_mj.mechanics.LAWS`
    implicit_creep : linearly implicit creep forces (default); False: explicit
    on_lift : ``"stop"`` (end the run at a lifting wheel) or ``"release"`` (the wheel flies and
        lands again: the normal rows are unilateral)
    two_point : hold a wheel's second gap minimum too where it touches together with the first
        (tread and flange root/flank, ``wheelrail_mj.second_contact``); False: one contact point
        per wheel
    jump_correction : add the impulse a single contact point's jump within a step misses
        (``wheelrail_mj.contact_jump``, default): the event error of the S1002/UIC60 tread jumps
        becomes second order in dt; False: the plain step (the contact jumps at step ends)
    record_every : record every k-th step
    integrator : ``"euler"`` (default: the layer is exact for it), ``"implicitfast"``,
        ``"implicit"`` or None for the model's own
    settle : place the vehicle on its rails at the start (moves a free root vertically)
    callbacks : callables ``f(sim)`` run before every step (controllers, drives)
    drive : apply the model's ``wheelrail:drive`` (constant speed, wheelrail_mj.callbacks) when
        it has one
    fast : the compiled per-step path (default); False: the straightforward numpy reference
        (same equations, round-off differences; ``benchmarks/bench_accuracy.py``)
    gap_projection : bring the carrying contacts' gaps back within 10 µm at the end of a step
        that leaves them beyond (a flange impact; ``wheelrail_mj.gap_projection``, default);
        False: the plain step
    """

    def __init__(
        self,
        vehicle: Any,
        *,
        layout: str | None = None,
        speed: float | None = None,
        dt: float = 1e-3,
        normal: str = "equality",
        creep_law: str = "shen-hedrick-elkins",
        implicit_creep: bool = True,
        on_lift: str = "stop",
        record_every: int = 1,
        integrator: str | None = "euler",
        settle: bool = True,
        flange: bool = True,
        two_point: bool = True,
        jump_correction: bool = True,
        callbacks: list | None = None,
        drive: bool = True,
        fast: bool = True,
        gap_projection: bool = True,
    ) -> None:
        if isinstance(vehicle, (str, Path)):
            from wheelrail_mj.mjcf import load_vehicle

            vehicle = load_vehicle(vehicle, layout=layout)
        elif layout is not None:
            raise ValueError(
                "Simulation(layout=...) needs a model path (the layout is applied when loading)"
            )
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"Simulation(dt={dt!r}): the time step must be a positive number [s]")
        if int(record_every) < 1:
            raise ValueError(f"Simulation(record_every={record_every!r}) must be >= 1")
        self.vehicle = vehicle
        self.model: mujoco.MjModel = vehicle.model
        self.model.opt.timestep = float(dt)
        if integrator is not None:
            key = integrator.lower()
            if key not in _INTEGRATORS:
                raise ValueError(
                    f"Simulation(integrator={integrator!r}): choose one of "
                    f"{', '.join(_INTEGRATORS)}"
                )
            self.model.opt.integrator = _INTEGRATORS[key]
        self.options = SolverOptions(normal=normal, creep_law=creep_law,
                                     implicit_creep=implicit_creep, on_lift=on_lift, flange=flange,
                                     two_point=two_point, jump_correction=jump_correction,
                                     fast=fast, gap_projection=gap_projection)
        self.solver = WheelRailSolver(vehicle, self.options)
        self.data = mujoco.MjData(self.model)
        self.record_every = int(record_every)
        self.callbacks = list(callbacks or [])
        spec = getattr(vehicle, "drive", None)
        self.speed = float(speed) if speed is not None else (
            float(spec.speed) if spec is not None else 0.0)
        self.drive = None
        # False: the drive runs as a callback before the step (the reference order, tests)
        self.fuse_drive = True
        if drive and spec is not None:
            from wheelrail_mj.callbacks.constant_speed import make_drive

            self.drive = make_drive(vehicle, self.speed)
            if self.drive is not None:
                self.callbacks.insert(0, self.drive)
        self._steps = 0
        self._recorder: Recorder | None = None
        self.stopped: str | None = None
        self.wall_time = 0.0
        self._out: Path | None = None
        self._nominal_y = _design_lateral_position(self.model, vehicle.track,
                                                   self.solver.site_ids)
        self.reset(settle=settle)

    # ------------------------------------------------------------------ set-up
    def reset(self, *, settle: bool = True) -> None:
        """Initial pose (``home`` keyframe or qpos0), initial speed, settle on the rails."""
        m, d = self.model, self.data
        if hasattr(self.vehicle, "reset"):
            self.vehicle.reset(d)
        else:
            mujoco.mj_resetData(m, d)
            mujoco.mj_forward(m, d)
        self.solver.reset()
        if settle:
            self._settle()
        self._set_speed(self.speed)
        mujoco.mj_forward(m, d)
        self.solver.reset()
        if getattr(self, "drive", None) is not None:
            self.drive.reset()
        self._steps = 0
        self.stopped = None

    def settle(self) -> None:
        """Place the vehicle on its rails: Gauss-Newton on qpos, minimal-norm corrections
        ``dq = −J_nᵀ (J_n J_nᵀ)⁻¹ h1`` with the constraint rows of (1.14-1.15), so the gaps
        (1.4) vanish (a lateral offset set by the user is kept up to the normals' lateral part).
        Velocities are untouched."""
        m, d = self.model, self.data
        for _ in range(SETTLE_ITERATIONS):
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            try:
                gap, Jn = self.solver.gap_rows(m, d)
            except DerailmentStop:
                self.solver.events.clear()
                return
            A = Jn @ Jn.T + 1e-12 * np.eye(Jn.shape[0])
            dq = -Jn.T @ np.linalg.solve(A, gap)
            mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
        mujoco.mj_forward(m, d)
        self.solver.reset()

    def _settle(self) -> None:
        self.settle()

    def _set_speed(self, V: float) -> None:
        """Every root translating at V along +x (the track start), wheels rolling at V/r0."""
        if V == 0.0:
            return
        m, d = self.model, self.data
        for j in range(m.njnt):
            b = m.jnt_bodyid[j]
            if m.body_parentid[b] != 0:
                continue
            adr = m.jnt_dofadr[j]
            if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                d.qvel[adr] = V
            elif m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE and m.jnt_axis[j][0] > 0.999:
                d.qvel[adr] = V
        hinge = getattr(self.vehicle, "hinge_dofs", None)
        signs = [getattr(w, "hinge_sign", 1.0) for w in self.vehicle.wheels]
        if hinge is None:
            hinge = [_hinge_dof(m, b) for b in self.solver.wheel_body]
        for dof, sg, r0 in zip(hinge, signs, np.asarray(self.vehicle.r0), strict=True):
            d.qvel[dof] = sg * V / r0

    # ------------------------------------------------------------------ stepping
    def step(self) -> StepContact | None:
        """One time step; returns the step's contact state (None once the run has stopped)."""
        if self.stopped:
            return None
        drive = self.drive
        # the forward drive alone sets only qvel: it runs inside the step on mj_step1's
        # position stage (one kinematics and M factorisation per step instead of two; same
        # equations, see ConstantSpeedDrive.kick); with other callbacks the order is kept
        hook = None
        if (self.fuse_drive and drive is not None and len(self.callbacks) == 1
                and self.callbacks[0] is drive and drive.fused()):
            hook = drive.kick
        else:
            for cb in self.callbacks:
                cb(self)
        d = self.data
        t0 = d.time
        # the start-of-step state is copied only for a step that is recorded (qvel: the
        # solver's copy after the drive)
        rec = self._recorder is not None and self._steps % self.record_every == 0
        if rec:
            qpos0 = np.array(d.qpos)
        try:
            sc = self.solver.step(self.model, d, velocity_hook=hook)
        except DerailmentStop as exc:
            self.stopped = f"derailment: {exc}"
            return None
        self._steps += 1
        if rec:
            self._recorder.append(self._row(t0, qpos0, self.solver.qvel_start, sc))
        if self.solver.stop_requested:
            ev = self.solver.events[-1]
            self.stopped = f"{ev.kind} of wheel {ev.name} at t = {ev.time:.6g} s"
        return sc

    def _row(self, t: float, qpos: np.ndarray, qvel: np.ndarray, sc: StepContact) -> dict:
        from wheelrail_mj.mechanics import friction_work, y_over_q

        side = np.asarray(self.vehicle.side_sign)
        R = sc.frame_R
        f_world = (sc.normal_force[:, None] * sc.normal + sc.creep_force[:, 0:1] * sc.T[:, 0]
                   + sc.creep_force[:, 1:2] * sc.T[:, 1] + sc.flange_force)
        f_loc = np.einsum("nij,nj->ni", R, f_world)
        yq = y_over_q(-side * f_loc[:, 1], f_loc[:, 2])
        F = sc.creep_force
        tg = friction_work(F[:, 0], F[:, 1], F[:, 2], sc.creepage[:, 0], sc.creepage[:, 1],
                           sc.creepage[:, 2])
        RGl = sc.RG_local
        return {
            "time": t,
            "distance": float(np.mean(self.solver.s_hint)),
            "qpos": qpos,
            "qvel": qvel,
            "normal_force": sc.normal_force,
            "flange_force": sc.flange_normal_force,
            "flange_force_vector": sc.flange_force,
            "creepage": sc.creepage,
            "creep_force": sc.creep_force,
            "saturation": sc.saturation,
            "contact_position_wheel": sc.w * side,
            "contact_point": sc.Q,
            "contact_angle": sc.contact_angle,
            "rolling_radius": sc.rolling_radius,
            "gap": sc.gap,
            "lateral_displacement": sc.x_local[:, 1] - self._nominal_y,
            "attack_angle": np.arctan2(RGl[:, 0, 1], RGl[:, 0, 0]),
            "y_over_q": yq,
            "t_gamma": tg,
            "speed": sc.speed,
        }

    def info(self) -> dict[str, Any]:
        """What summary.json says about the run."""
        o = dataclasses.asdict(self.options)
        sim_time = float(self.data.time)
        return {
            "model": str(getattr(self.vehicle, "path", "")),
            "wheels": list(self.vehicle.names),
            "options": {**o, "dt": self.model.opt.timestep, "speed": self.speed,
                        "record_every": self.record_every,
                        "integrator": int(self.model.opt.integrator)},
            "steps": self._steps,
            "sim_time_s": sim_time,
            "wall_time_s": self.wall_time,
            "real_time_factor": sim_time / self.wall_time if self.wall_time > 0 else None,
            "stopped": self.stopped,
        }

    def events(self) -> list[dict[str, Any]]:
        return [dataclasses.asdict(e) for e in self.solver.events]

    @property
    def results(self) -> Results | None:
        if self._recorder is None:
            return None
        return self._recorder.results(self.events(), self.info())

    def run(self, duration: float, *, progress: bool = True, out: str | Path | None = None
            ) -> Results:
        """Run for ``duration`` [s] of simulated time (or until a stop event).

        With ``out`` the results are written to ``out/results.npz`` and ``out/summary.json``
        periodically and at the end, also on Ctrl-C / SIGTERM (then re-raised). A diverging step
        raises :class:`~wheelrail_mj.solver.DivergenceError` (naming dt) after the results so far
        are written.
        """
        if not (duration >= 0 and math.isfinite(duration)):
            raise ValueError(f"run(duration={duration!r}): give a duration >= 0 in seconds")
        h = self.model.opt.timestep
        n_steps = int(round(duration / h))
        if self._recorder is None:
            self._recorder = Recorder(self.solver.n, self.model.nq, self.model.nv,
                                      list(self.vehicle.names),
                                      n_steps // self.record_every + 2)
        self._out = Path(out) if out is not None else None
        old_term = None
        if self._out is not None:
            def _on_term(signum, frame):  # noqa: ARG001
                raise KeyboardInterrupt("SIGTERM")
            try:
                old_term = signal.signal(signal.SIGTERM, _on_term)
            except ValueError:  # not the main thread
                old_term = None
        start = time.perf_counter()
        wall0 = self.wall_time
        last_flush = last_print = start
        shown = False
        try:
            for k in range(n_steps):
                self.step()
                if self.stopped:
                    break
                now = time.perf_counter()
                if self._out is not None and now - last_flush > FLUSH_SECONDS:
                    self.wall_time = wall0 + now - start
                    self._flush()
                    last_flush = now
                if progress and now - start > PROGRESS_AFTER_S and now - last_print > \
                        PROGRESS_EVERY_S:
                    _progress(k + 1, n_steps, now - start)
                    last_print = now
                    shown = True
        except DivergenceError:
            self.wall_time = wall0 + time.perf_counter() - start
            self.stopped = "diverged"
            self._flush()
            raise
        except KeyboardInterrupt:
            self.wall_time = wall0 + time.perf_counter() - start
            self.stopped = "interrupted"
            self._flush()
            raise
        finally:
            if old_term is not None:
                signal.signal(signal.SIGTERM, old_term)
        self.wall_time = wall0 + time.perf_counter() - start
        if shown:
            _progress(n_steps, n_steps, self.wall_time - wall0)
            print(file=sys.stderr)
        self._flush()
        return self.results

    def _flush(self) -> None:
        if self._out is not None and self._recorder is not None:
            self._recorder.flush(self._out, self.events(), self.info())


def _progress(k: int, n: int, elapsed: float) -> None:
    frac = k / max(n, 1)
    width = 30
    bar = "#" * int(width * frac)
    eta = elapsed / frac - elapsed if frac > 0 else float("nan")
    sys.stderr.write(f"\r[{bar:<{width}}] {100 * frac:5.1f}%  {elapsed:6.1f}s  eta {eta:6.1f}s")
    sys.stderr.flush()


def _design_lateral_position(m: mujoco.MjModel, track: Any, site_ids: np.ndarray
                             ) -> np.ndarray:
    """(n,) [m] lateral coordinate of every wheel centre G in its local track frame in the
    model's reference configuration (``qpos0``: the vehicle as designed, centred on its track;
    not the keyframe, not the run's start), so that ``lateral_displacement`` is the absolute
    lateral position of the wheel (wheelset) centre in the track frame, positive to the left
    (docs/conventions.md), measured from the wheel's design position (± half the tape-circle
    distance): the mean over the two wheels of a wheelset is the y of the wheelset centre."""
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    x = np.asarray(d.site_xpos)[np.asarray(site_ids)]
    fr = track.local_frame(x)
    return np.einsum("nij,nj->ni", np.asarray(fr.R), x - np.asarray(fr.origin))[:, 1].copy()


def _hinge_dof(m: mujoco.MjModel, body: int) -> int:
    for j in range(m.njnt):
        if m.jnt_bodyid[j] == body and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            return int(m.jnt_dofadr[j])
    raise ValueError(f"body {body} has no hinge: it cannot be a spinning wheel")
