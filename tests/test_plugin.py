"""``wheelrail_mj.attach``: the wheel/rail layer in a plain ``mujoco.mj_step`` loop through
MuJoCo's control callback, against ``Simulation.step`` (mj_step1, the layer, mj_step2 or its
mj_Euler shortcut) on the same state, and the callback's process-global bookkeeping."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

import wheelrail_mj
from wheelrail_mj.plugin import PluginError, attach, attached
from wheelrail_mj.simulation import Simulation

MODELS = Path(__file__).resolve().parents[1] / "models"
TRAMWAY = MODELS / "tramway2000" / "scene.xml"
WHEELSET = MODELS / "wheelset" / "scene.xml"  # free wheelset, forward drive
SUSPENDED = MODELS / "wheelset" / "scene_suspended.xml"  # frame drive (sets qpos)
# curve_entry's set-up (on_lift="release", 5 m/s, dt = 1 ms) on a track whose straight ends
# just ahead of the front wheels (x = 10.3 m at the start): within 2 s the front bogie runs
# through the clothoid into the R = 30 m curve, onto its flanges
CURVE = "straight L=11; transition L=4 R=30; curve L=60 R=30"


def _copy(sim: Simulation) -> mujoco.MjData:
    """A second MjData of the simulation's model in the simulation's current state."""
    m = sim.model
    d = mujoco.MjData(m)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    st = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, sim.data, st, spec)
    mujoco.mj_setState(m, d, st, spec)
    mujoco.mj_forward(m, d)
    return d


@pytest.fixture(autouse=True)
def _no_callback():
    mujoco.set_mjcb_control(None)
    yield
    mujoco.set_mjcb_control(None)


def test_attach_matches_simulation_tramway_curve_entry() -> None:
    # The same solver calls on the same state: Simulation integrates the layer's own qacc
    # (mj_Euler shortcut: the Tramway's MuJoCo rows are all equality loops), mj_step MuJoCo's
    # Newton solve of the same quadratic; the difference is round-off amplified by the
    # dynamics (~1e-13 m seen over the 2 s). 1e-9 m / rad is the bound.
    sim = Simulation(TRAMWAY, layout=CURVE, speed=5.0, dt=1e-3, on_lift="release")
    assert sim.solver.euler_shortcut
    m = sim.model
    d = _copy(sim)
    flange = 0.0
    worst = 0.0
    with attach(m, d, sim.vehicle, on_lift="release") as layer:
        for _ in range(2000):
            sc = sim.step()
            mujoco.mj_step(m, d)
            worst = max(worst, float(np.abs(sim.data.qpos - d.qpos).max()))
            flange = max(flange, float(sc.flange_normal_force.max()))
            assert layer.last is not None and layer.running
    assert sim.stopped is None and layer.stopped is None
    assert d.time == sim.data.time
    assert worst < 1e-9, worst
    assert flange > 1e3  # the run reached flange contact (the two-point path ran)
    # λ agree to the Newton solve's round-off (1e-8 of the ~1e4 N wheel loads seen)
    np.testing.assert_allclose(layer.last.normal_force, sim.solver.last.normal_force,
                               rtol=0, atol=1e-4)
    assert [e.kind for e in layer.events] == [e.kind for e in sim.solver.events]


def test_attach_contact_mode_and_frame_drive_match_simulation() -> None:
    # Contact mode: the callback runs MuJoCo's constraint stage itself to read its normal
    # forces within the step; MuJoCo's pass after the callback repeats it on the same inputs
    # and warm start. The frame drive sets qpos: under the callback the position and velocity
    # stages are recomputed after it (Simulation runs it before mj_step1). Same functions on
    # the same inputs: the trajectory is Simulation's (round-off: 1e-12 m bound, the wheel
    # loads to 1e-9 of their size).
    sim = Simulation(SUSPENDED, dt=1e-3, normal="contact")
    assert sim.drive is not None and not sim.drive.fused()
    d = _copy(sim)
    with attach(sim.model, d, sim.vehicle, normal="contact", speed=sim.speed) as layer:
        for _ in range(200):
            sim.step()
            mujoco.mj_step(sim.model, d)
    np.testing.assert_allclose(d.qpos, sim.data.qpos, rtol=0, atol=1e-12)
    N = sim.solver.last.normal_force
    assert N.min() > 1e3  # MuJoCo's normal forces were read (not the zeros before its solve)
    np.testing.assert_allclose(layer.last.normal_force, N, rtol=1e-9)


def test_second_attach_is_refused_and_names_the_attached_model() -> None:
    a = Simulation(WHEELSET, dt=1e-3)
    b = Simulation(WHEELSET, dt=1e-3)
    with attach(a.model, a.data, a.vehicle):
        with pytest.raises(PluginError) as err:
            with attach(b.model, b.data, b.vehicle):
                pass
        assert str(WHEELSET) in str(err.value) and "fix:" in str(err.value)
        assert attached() is not None
    assert attached() is None and mujoco.get_mjcb_control() is None
    with attach(b.model, b.data, b.vehicle):  # free again
        mujoco.mj_step(b.model, b.data)


def test_previous_callback_restored_after_exception_and_chained() -> None:
    calls = []

    def previous(m, d):
        calls.append(d.time)

    sim = Simulation(WHEELSET, dt=1e-3)  # before: MuJoCo's compiler cannot run under it
    mujoco.set_mjcb_control(previous)
    with pytest.raises(KeyError):
        with attach(sim.model, sim.data, sim.vehicle) as layer:
            mujoco.mj_step(sim.model, sim.data)
            raise KeyError("user code")
    assert mujoco.get_mjcb_control() is previous
    assert attached() is None
    assert len(calls) == 1 and layer.steps == 1  # the earlier callback ran, before the layer


def test_user_forces_survive_the_layer() -> None:
    sim = Simulation(WHEELSET, dt=1e-3)
    m, d = sim.model, sim.data
    body = int(sim.solver.wheel_body[0])
    user = np.array([0.0, 10.0, 0.0, 0.0, 0.0, 0.0])
    d.xfrc_applied[body] = user
    with attach(m, d, sim.vehicle) as layer:
        for _ in range(3):
            mujoco.mj_step(m, d)
        # between the steps the layer's forces are there too
        assert not np.array_equal(d.xfrc_applied[body], user)
        d.xfrc_applied[body] = 2 * user  # written between steps: the user's new force
        mujoco.mj_step(m, d)
    assert layer.steps == 4
    np.testing.assert_array_equal(d.xfrc_applied[body], 2 * user)
    assert not d.xfrc_applied[np.arange(m.nbody) != body].any()


def test_derailment_is_an_event_not_an_exception() -> None:
    sim = Simulation(WHEELSET, dt=1e-3)
    m, d = sim.model, sim.data
    with attach(m, d, sim.vehicle) as layer:
        mujoco.mj_step(m, d)
        d.qpos[1] += 0.3  # 0.3 m sideways (free joint y): no contact point on either rail
        mujoco.mj_step(m, d)  # returns: the callback raised nothing into MuJoCo
        assert not layer.running and layer.stopped.startswith("derailment")
        assert layer.events[-1].kind == "off-rail"
        steps = layer.steps
        mujoco.mj_step(m, d)  # a stopped layer adds nothing
        assert layer.steps == steps
    assert not d.xfrc_applied.any()


def test_divergence_is_an_event(tmp_path, monkeypatch) -> None:
    # a non-finite state is reset by mj_step's own check before the next callback; the layer
    # sees MuJoCo's warning and stops with a "diverged" event
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the warning to MUJOCO_LOG.TXT in the cwd
    sim = Simulation(WHEELSET, dt=1e-3)
    m, d = sim.model, sim.data
    with attach(m, d, sim.vehicle) as layer:
        mujoco.mj_step(m, d)
        d.qvel[0] = np.nan
        mujoco.mj_step(m, d)
    assert layer.stopped.startswith("diverged") and "dt" in layer.stopped
    assert layer.events[-1].kind == "diverged"


def test_error_inside_the_callback_is_raised_at_the_end_of_the_block() -> None:
    sim = Simulation(WHEELSET, dt=1e-3)
    m, d = sim.model, sim.data

    def broken(*a, **k):
        raise ZeroDivisionError("a bug in the layer")

    with pytest.raises(RuntimeError, match="failed inside MuJoCo's callback") as err:
        with attach(m, d, sim.vehicle) as layer:
            layer.solver.control = broken
            mujoco.mj_step(m, d)  # the process and the step go on
            assert not layer.running and isinstance(layer.error, ZeroDivisionError)
    assert isinstance(err.value.__cause__, ZeroDivisionError)
    assert mujoco.get_mjcb_control() is None


def test_bad_arguments_are_named() -> None:
    sim = Simulation(WHEELSET, dt=1e-3)
    m, d = sim.model, sim.data
    with pytest.raises(PluginError, match="vehicle"):
        with attach(m, d):
            pass
    with pytest.raises(PluginError, match="unknown option"):
        with attach(m, d, sim.vehicle, normall="contact"):
            pass
    other = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(PluginError, match="nq"):
        with attach(other, mujoco.MjData(other), sim.vehicle):
            pass
    assert mujoco.get_mjcb_control() is None
    assert wheelrail_mj.attach is attach
