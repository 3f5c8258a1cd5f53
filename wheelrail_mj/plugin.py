"""The wheel/rail layer as a MuJoCo plugin: :func:`attach` makes a plain ``mujoco.mj_step`` loop
run it, through MuJoCo's control callback (``mjcb_control``).

>>> vehicle = load_vehicle("models/tramway2000/scene.xml")
>>> model, data = vehicle.model, mujoco.MjData(vehicle.model)
>>> with attach(model, data, vehicle, speed=5.0) as layer:
...     while data.time < 2.0 and layer.running:
...         mujoco.mj_step(model, data)
>>> layer.last.normal_force, layer.events, layer.stopped

Where the layer runs. ``mj_step`` is ``mj_forward`` then the integrator, and ``mj_forward``
calls ``mjcb_control`` after the position and velocity stages, before the actuation,
acceleration and constraint stages: exactly where :meth:`WheelRailSolver.step
<wheelrail_mj.solver.WheelRailSolver.step>` runs the layer between ``mj_step1`` and
``mj_step2``. One callback is one :meth:`~wheelrail_mj.solver.WheelRailSolver.control`; the work
that follows the integrator (:meth:`~wheelrail_mj.solver.WheelRailSolver.finish`: the user's
``xfrc_applied`` back, the divergence check) runs at the start of the next callback, or when the
``with`` block ends. What MuJoCo keeps in ``mjData`` across steps decides the arrangement:
``qpos``, ``qvel``, ``xfrc_applied`` and the warning counters survive the integrator, but the
contacts and every ``efc_*`` array are rebuilt by the next position stage (before the next
callback). So in the contact mode the callback runs the constraint stage itself
(``mj_fwdActuation``, ``mj_fwdAcceleration``, ``mj_fwdConstraint``: deterministic, MuJoCo's own
pass after the callback repeats it with the same inputs and warm start) to read MuJoCo's normal
forces within the step. And a state that became non-finite is reset by ``mj_step``'s own check
(``mj_checkPos``, ``mj_checkVel``, ``mj_checkAcc``) before the next callback: the layer sees the
divergence in MuJoCo's warning counters.

Between two ``mj_step`` calls ``data.xfrc_applied`` holds the user's forces plus the layer's of
the last step. A row (body) written between the steps is taken as the user's new force on that
body; the others get the user's own values back at the next callback.

The callback is process-global (one per process, shared by every model): one layer can be
attached at a time, :func:`attach` refuses a second one with a :class:`PluginError` that names
the attached model, and the previous callback is restored when the ``with`` block ends, also on
an exception. A callback installed before :func:`attach` keeps running while attached (before the
layer, for its own model and for any other). ``mj_forward`` and ``mj_step1`` call the control
callback too: inside the ``with`` block each of them runs the layer's step computation once more.
Load and compile models before the ``with`` block: MuJoCo's compiler runs ``mj_forward`` on data
of its own, which the Python bindings cannot hand to a Python callback (while any Python
``mjcb_control`` is set, ``MjModel.from_xml_path`` and ``MjSpec.compile`` fail with "engine
error: Python exception raised", seen with MuJoCo 4.0.1).

Nothing raised inside the callback reaches MuJoCo: a derailment, a lift with
``on_lift="stop"`` or a divergence is an event (:attr:`Layer.events`) and stops the layer
(:attr:`Layer.stopped` says why, :attr:`Layer.running` is False, later steps run without the
layer's forces); any other exception stops it too and is raised again, chained, when the
``with`` block ends (:attr:`Layer.error`).
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from wheelrail_mj.solver import (
    DerailmentStop,
    DivergenceError,
    LiftEvent,
    SolverOptions,
    StepContact,
    WheelRailSolver,
)

# MuJoCo's warnings on which it resets a non-finite or huge state to qpos0: a divergence of the
# step (the layer's callback path and Simulation.run both watch these counters)
RESET_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                  mujoco.mjtWarning.mjWARN_BADQACC)


class PluginError(RuntimeError):
    """A layer cannot be attached (another one is, or the model and vehicle do not match)."""


class Layer:
    """The wheel/rail layer of one vehicle on one ``MjData``: what :func:`attach` returns and
    what :class:`wheelrail_mj.simulation.Simulation` steps.

    Parameters
    ----------
    vehicle : wheelrail_mj.mjcf.Vehicle (its ``model`` is the model stepped)
    data : mujoco.MjData of ``vehicle.model``
    normal, creep_law, implicit_creep, on_lift, flange, two_point, jump_correction, fast :
        the layer's options, as :class:`~wheelrail_mj.simulation.Simulation` takes them
    drive : apply the model's ``wheelrail:drive`` (constant speed) when it has one
    speed : the drive's speed [m/s]; None: the annotation's

    Attributes
    ----------
    solver : WheelRailSolver
    drive : ConstantSpeedDrive | None
    last : StepContact | None      the last step's contact state (per wheel)
    stopped : str | None           why the layer stopped (derailment, lift, divergence, error)
    error : BaseException | None   an unexpected exception of the callback
    steps : int                    steps the layer ran since :meth:`reset`
    """

    def __init__(
        self,
        vehicle: Any,
        data: mujoco.MjData,
        *,
        normal: str = "equality",
        creep_law: str = "shen-hedrick-elkins",
        implicit_creep: bool = True,
        on_lift: str = "stop",
        flange: bool = True,
        two_point: bool = True,
        jump_correction: bool = True,
        drive: bool = True,
        speed: float | None = None,
        fast: bool = True,
        gap_projection: bool = True,
    ) -> None:
        self.vehicle = vehicle
        self.model: mujoco.MjModel = vehicle.model
        self.data = data
        self.options = SolverOptions(normal=normal, creep_law=creep_law,
                                     implicit_creep=implicit_creep, on_lift=on_lift,
                                     flange=flange, two_point=two_point,
                                     jump_correction=jump_correction, fast=fast,
                                     gap_projection=gap_projection)
        self.solver = WheelRailSolver(vehicle, self.options)
        self.drive = None
        if drive and getattr(vehicle, "drive", None) is not None:
            from wheelrail_mj.callbacks.constant_speed import make_drive

            self.drive = make_drive(vehicle, speed)
        self._previous: Callable | None = None
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget the layer's step history (warm starts, events, the drive's reference) and a
        stop: the next step starts afresh from the state in ``data``."""
        self.solver.reset()
        if self.drive is not None:
            self.drive.reset()
        self.last: StepContact | None = None
        self.stopped: str | None = None
        self.error: BaseException | None = None
        self.steps = 0
        self._pending = False  # a callback step whose finish waits for the next callback
        self._left: np.ndarray | None = None  # xfrc_applied as that step left it
        self._user: np.ndarray | None = None  # the user's xfrc_applied of that step
        self._warnings = self._warning_count()
        self._t_last = float(self.data.time)

    @property
    def events(self) -> list[LiftEvent]:
        """Lift, re-engagement, flange-climb, off-rail and divergence events so far."""
        return self.solver.events

    @property
    def running(self) -> bool:
        """Whether the layer still runs (no stop event, no error)."""
        return self.stopped is None

    def set_speed(self, V: float) -> None:
        """Start velocities: every root body translating at ``V`` [m/s] along +x (the track's
        start direction), every wheel rolling at V / r0 about its spin hinge."""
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

    # ------------------------------------------------------------------ the step
    def step(self, velocity_hook: Any = None) -> StepContact | None:
        """One step outside any callback: ``mj_step1``, :meth:`WheelRailSolver.control`,
        ``mj_step2`` (or the layer's ``mj_Euler`` shortcut), the finish. The path of
        ``Simulation.step``, which runs the drive itself (before the step, or as
        ``velocity_hook``: see :meth:`WheelRailSolver.control`); the callback's path is
        :meth:`__call__`, the same solver calls around MuJoCo's own ``mj_step``. A derailment or
        a stop-lift sets :attr:`stopped` (None is returned for a derailment); a divergence
        raises :class:`~wheelrail_mj.solver.DivergenceError` (a run keeps what it recorded)."""
        if self.stopped:
            return None
        m, d = self.model, self.data
        mujoco.mj_step1(m, d)
        try:
            sc = self.solver.control(m, d, velocity_hook)
        except DerailmentStop as exc:
            self.stopped = f"derailment: {exc}"
            return None
        self.solver.advance(m, d)
        self.solver.finish(m, d)
        self._done(sc)
        return sc

    def _control_point(self, m: mujoco.MjModel, d: mujoco.MjData) -> StepContact:
        """The drive and :meth:`WheelRailSolver.control` at the callback point (after the
        velocity stage). The forward drive changes qvel only: its kick is the solver's
        velocity hook, as in ``Simulation.step``; the pivot and frame modes set qpos too, so
        MuJoCo's position and velocity stages are recomputed after them (the state of setting
        them before the step, as ``Simulation.step`` does)."""
        drive = self.drive
        hook = None
        if drive is not None:
            if drive.fused():
                hook = drive.kick
            else:
                drive.before_step(m, d)
                _position_and_velocity_stages(m, d)
        return self.solver.control(m, d, hook)

    def _done(self, sc: StepContact) -> None:
        self.last = sc
        self.steps += 1
        if self.solver.stop_requested:
            ev = self.solver.events[-1]
            self.stopped = f"{ev.kind} of wheel {ev.name} at t = {ev.time:.6g} s"

    # ------------------------------------------------------------------ the callback
    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """``mjcb_control``: the previous callback, the last step's finish, this step's layer.
        Nothing raised here reaches MuJoCo (module docstring)."""
        if self._previous is not None:
            self._previous(m, d)
        if d is not self.data or self.stopped:
            return
        try:
            if self._diverged(d):
                return
            self.finish_pending()
            if self.stopped:
                return
            self._user = np.array(d.xfrc_applied)
            sc = self._control_point(m, d)
            if self.options.normal == "contact":
                # MuJoCo's constraint stage now, with the layer's forces present: the
                # contacts and efc_force do not survive to the next callback
                mujoco.mj_fwdActuation(m, d)
                mujoco.mj_fwdAcceleration(m, d)
                mujoco.mj_fwdConstraint(m, d)
            self.solver.collect(m, d)
            self._left = np.array(d.xfrc_applied)
            self._t_last = float(d.time)
            self._pending = True
            self._warnings = self._warning_count()
            self._done(sc)
        except DerailmentStop as exc:
            self.stopped = f"derailment: {exc}"
            self._give_back(d)
        except Exception as exc:  # a bug must not unwind through MuJoCo's C stack
            self.error = exc
            self.stopped = f"error: {type(exc).__name__}: {exc}"
            self._give_back(d)

    def finish_pending(self) -> None:
        """The finish of the last callback step (the user's ``xfrc_applied`` back, the
        divergence check), if one waits: the next callback or the end of ``attach`` calls it."""
        if not self._pending:
            return
        self._pending = False
        m, d = self.model, self.data
        xf = d.xfrc_applied
        rows = np.flatnonzero(np.any(xf != self._left, axis=1))
        written = np.array(xf[rows])  # the user's forces set between the steps
        try:
            self.solver.finish(m, d)
        except DivergenceError as exc:
            self._stop_diverged(d, str(exc))
        if self.solver.projected:
            # the gap projection moved qpos (and qvel) after this mj_step's position and
            # velocity stages: recompute them, the state Simulation.step's next mj_step1 sees
            _position_and_velocity_stages(m, d)
        xf[rows] = written

    def _warning_count(self) -> int:
        w = self.data.warning
        return sum(int(w[k].number) for k in RESET_WARNINGS)

    def _diverged(self, d: mujoco.MjData) -> bool:
        """MuJoCo reset a non-finite state since the last callback step (its warnings)."""
        if self._warning_count() == self._warnings:
            return False
        self._pending = False
        self._give_back(d)
        self._stop_diverged(d, f"{self.vehicle.path}: MuJoCo reset a non-finite state after "
                               f"the step at t = {self._t_last:.6g} s with dt = "
                               f"{self.model.opt.timestep:g} s (its BADQPOS/BADQVEL/BADQACC "
                               "warning): the step diverged; try a smaller dt")
        return True

    def _stop_diverged(self, d: mujoco.MjData, why: str) -> None:
        self.solver.events.append(LiftEvent(float(d.time), -1, "", "diverged", float("nan")))
        self.stopped = f"diverged: {why}"

    def _give_back(self, d: mujoco.MjData) -> None:
        """The user's xfrc_applied of the step that stopped, where it is known."""
        if self._user is not None:
            d.xfrc_applied[:] = self._user
        self._pending = False


# ------------------------------------------------------------------ attach
_attached: Layer | None = None


@contextlib.contextmanager
def attach(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    vehicle: Any = None,
    *,
    layer: Layer | None = None,
    speed: float | None = None,
    **options: Any,
) -> Iterator[Layer]:
    """Run the wheel/rail layer inside every ``mujoco.mj_step(model, data)`` of the ``with``
    block (MuJoCo's ``mjcb_control``: process-global, see the module docstring).

    Parameters
    ----------
    model, data : the model stepped and its data
    vehicle : the annotated vehicle: a ``wheelrail_mj.mjcf.Vehicle`` or the path of its MJCF
        (``load_vehicle``); its model must be ``model`` or have the same bodies, joints and sites
        (a pivot drive adds a driver body: use ``vehicle.model`` then)
    layer : an existing :class:`Layer` of ``model`` and ``data`` to attach instead (a
        ``Simulation``'s ``sim.layer``); no other option then
    speed : start velocities [m/s] (:meth:`Layer.set_speed`: roots along +x, wheels rolling)
        and the drive's speed; None: the state's velocities stay, the drive keeps the
        annotation's speed
    options : ``normal``, ``creep_law``, ``implicit_creep``, ``on_lift``, ``flange``,
        ``two_point``, ``jump_correction``, ``drive``, ``fast`` (as ``Simulation``)

    The layer sets ``model.opt.tolerance`` (MuJoCo's solve must converge for its response
    to be exact, :func:`wheelrail_mj.solver.armature_free_tolerance`) and refuses the RK4
    integrator (it calls the callback four times per step).

    Yields the :class:`Layer`: ``layer.last`` (the last step's StepContact), ``layer.events``,
    ``layer.stopped``, ``layer.running``, ``layer.solver``.

    Raises
    ------
    PluginError
        when a layer is attached already (naming its model), or ``vehicle`` is missing or
        does not match ``model``, or ``data`` is not ``model``'s.
    """
    global _attached
    if _attached is not None:
        raise PluginError(
            f"attach: the wheel/rail layer of {_attached.vehicle.path} is attached already, and "
            "MuJoCo's control callback is one per process. fix: step this model after that "
            "'with attach(...)' block ends (or attach it in another process)")
    if layer is None:
        layer = _new_layer(model, data, vehicle, speed, options)
    else:
        if options or vehicle is not None or speed is not None:
            raise PluginError("attach(layer=...): the layer has its vehicle and options; "
                              f"fix: pass no others (got {sorted(options) or 'vehicle/speed'})")
        if layer.model is not model or layer.data is not data:
            raise PluginError("attach(layer=...): the layer belongs to another model or data; "
                              "fix: pass the layer's own model and data")
    previous = mujoco.get_mjcb_control()
    layer._previous = previous
    layer._warnings = layer._warning_count()
    _attached = layer
    mujoco.set_mjcb_control(layer)
    try:
        yield layer
    finally:
        mujoco.set_mjcb_control(previous)
        _attached = None
        layer._previous = None
        try:
            layer.finish_pending()
        except Exception as exc:  # the finish of the last step: stop, keep the first error
            layer.error = layer.error or exc
            layer.stopped = layer.stopped or f"error: {type(exc).__name__}: {exc}"
    if layer.error is not None:
        raise RuntimeError(f"the wheel/rail layer failed inside MuJoCo's callback "
                           f"({layer.stopped}); the state in data is that of the failing "
                           "step") from layer.error


def attached() -> Layer | None:
    """The layer attached in this process, if any."""
    return _attached


def _new_layer(model: mujoco.MjModel, data: mujoco.MjData, vehicle: Any,
               speed: float | None, options: dict) -> Layer:
    if vehicle is None:
        raise PluginError("attach(model, data): the layer needs the vehicle's annotations. fix: "
                          "attach(model, data, vehicle) with vehicle = "
                          "wheelrail_mj.load_vehicle('scene.xml') (or its path)")
    if isinstance(vehicle, (str, Path)):
        from wheelrail_mj.mjcf import load_vehicle

        vehicle = load_vehicle(vehicle)
    if vehicle.model is not model:
        vm = vehicle.model
        sizes = ("nq", "nv", "nbody", "njnt", "nsite", "neq", "ngeom")
        bad = [f"{k} {getattr(model, k)} vs {getattr(vm, k)}" for k in sizes
               if getattr(model, k) != getattr(vm, k)]
        if bad:
            raise PluginError(
                f"attach: the model is not that of {vehicle.path} ({', '.join(bad)}). fix: "
                "step vehicle.model (load_vehicle may add the drive's driver body)")
        vehicle = dataclasses.replace(vehicle, model=model)
    if data.qpos.shape[0] != model.nq or data.qvel.shape[0] != model.nv:
        raise PluginError(f"attach: data (nq {data.qpos.shape[0]}) is not the model's "
                          f"(nq {model.nq}). fix: data = mujoco.MjData(model)")
    known = ("normal", "creep_law", "implicit_creep", "on_lift", "flange", "two_point",
             "jump_correction", "drive", "fast")
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise PluginError(f"attach: unknown option(s) {', '.join(unknown)}; fix: use "
                          f"{', '.join(known)}")
    layer = Layer(vehicle, data, speed=speed, **options)
    if speed is not None:
        layer.set_speed(float(speed))
        mujoco.mj_forward(model, data)
    return layer


def _position_and_velocity_stages(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    """What ``mj_step1`` computes from qpos and qvel (without its callback): after a change of
    both within the callback."""
    mujoco.mj_fwdPosition(m, d)
    mujoco.mj_sensorPos(m, d)
    mujoco.mj_energyPos(m, d)
    mujoco.mj_fwdVelocity(m, d)
    mujoco.mj_sensorVel(m, d)
    mujoco.mj_energyVel(m, d)


def _hinge_dof(m: mujoco.MjModel, body: int) -> int:
    for j in range(m.njnt):
        if m.jnt_bodyid[j] == body and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            return int(m.jnt_dofadr[j])
    raise ValueError(f"body {body} has no hinge: it cannot be a spinning wheel")
