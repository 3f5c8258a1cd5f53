"""Small wheelset models for the solver/simulation/physics tests, built in code.

The models of ``models/`` are loaded through ``wheelrail_mj.mjcf.load_vehicle``; these are the
same kind of vehicle, written here with their parameters next to the tests that use them so a
test's expectation (mass, inertia, stiffness) is readable in one place. Values: wheelset mass
1022 kg, yaw/roll inertia 678 kg m², spin inertia 80 kg m² (DTU Cooperrider wheelset,
tests/reference/vehicle_parameters.csv); r0 = 0.46 m; tape circles 1.5 m apart (e = 0.75).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from wheelrail_mj.profiles import load_wheel_profile, place_wheel
from wheelrail_mj.track import make_track

MASS = 1022.0  # kg
I_ROLL_YAW = 678.0  # kg m²
I_SPIN = 80.0  # kg m²
R0 = 0.46  # m
E_HALF = 0.75  # m, half the tape-circle distance


@dataclass
class WheelStub:
    name: str
    side: str
    flange: float | None = None


@dataclass
class VehicleStub:
    """The fields of wheelrail_mj.mjcf.Vehicle that the solver uses."""

    path: str
    model: mujoco.MjModel
    wheels: list
    track: Any
    site_ids: np.ndarray
    body_ids: np.ndarray
    carrier_ids: np.ndarray
    side_sign: np.ndarray
    r0: np.ndarray
    mu: float
    E: float
    nu: float
    wheel_splines: list
    names: list
    drive: Any = None
    extra: dict = field(default_factory=dict)


def wheelset_xml(*, suspended: bool = False, ky: float = 0.0, kpsi: float = 0.0,
                 dt: float = 1e-3, z0: float = R0, frame_mass: float = 1.0) -> str:
    """A rigid wheelset: a non-spinning frame (the carrier, with the frozen-wheel sites) on a
    free joint, the axle spinning on a hinge about y. ``suspended``: lateral and yaw springs
    ky [N/m], kpsi [N m/rad] to the world (the frame driven at constant speed is the world
    moving with the wheelset: here the forward motion is free and the springs act on y, yaw
    through slide/hinge joints)."""
    body_mass = MASS - frame_mass
    if suspended:
        joints = (
            '<joint name="x" type="slide" axis="1 0 0"/>'
            f'<joint name="y" type="slide" axis="0 1 0" stiffness="{ky}"/>'
            '<joint name="z" type="slide" axis="0 0 1"/>'
            '<joint name="roll" type="hinge" axis="1 0 0"/>'
            f'<joint name="yaw" type="hinge" axis="0 0 1" stiffness="{kpsi}"/>'
        )
    else:
        joints = '<freejoint name="root"/>'
    return f"""
<mujoco model="wheelset">
  <option timestep="{dt}" integrator="Euler" gravity="0 0 -9.81"/>
  <worldbody>
    <geom name="rail_ref" type="box" size="0.1 0.1 0.01" pos="0 0 -1" contype="0" conaffinity="0"/>
    <body name="frame" pos="0 0 {z0}">
      {joints}
      <inertial pos="0 0 0" mass="{frame_mass}" diaginertia="0.1 0.1 0.1"/>
      <site name="L_frozen" pos="0 {E_HALF} 0"/>
      <site name="R_frozen" pos="0 {-E_HALF} 0"/>
      <geom name="frame_geom" type="sphere" size="0.05" contype="0" conaffinity="0" mass="0"/>
      <body name="axle">
        <joint name="spin" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="{body_mass}" diaginertia="{I_ROLL_YAW} {I_SPIN} {I_ROLL_YAW}"/>
        <geom type="cylinder" size="{R0} 0.02" pos="0 {E_HALF} 0" euler="90 0 0" contype="0"
              conaffinity="0" mass="0"/>
        <geom type="cylinder" size="{R0} 0.02" pos="0 {-E_HALF} 0" euler="90 0 0" contype="0"
              conaffinity="0" mass="0"/>
      </body>
    </body>
  </worldbody>
</mujoco>"""


def wheelset_vehicle(*, profile: str = "cone-1:40", layout: str = "straight L=2000",
                     mu: float = 0.3, **kw) -> VehicleStub:
    """Build the wheelset model and its wheel/rail description."""
    xml = wheelset_xml(**kw)
    model = mujoco.MjModel.from_xml_string(xml)
    wp = load_wheel_profile(profile)
    sides = ["left", "right"]
    splines = [place_wheel(wp, R0, s) for s in sides]
    track = make_track(rail="UIC60", inclination="1:40", gauge=1.435, layout=layout)
    sid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n) for n in ("L_frozen", "R_frozen")]
    axle = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "axle")
    frame = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "frame")
    return VehicleStub(
        path=str(Path("<wheelset>")), model=model,
        wheels=[WheelStub("L", "left"), WheelStub("R", "right")], track=track,
        site_ids=np.array(sid), body_ids=np.array([axle, axle]),
        carrier_ids=np.array([frame, frame]), side_sign=np.array([1.0, -1.0]),
        r0=np.array([R0, R0]), mu=mu, E=2.1e11, nu=0.3, wheel_splines=splines,
        names=["L", "R"],
    )
