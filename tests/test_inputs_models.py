"""Vehicle inputs of issue 13: two wheel annotations on one site (item 5), the profile findings
of a loaded vehicle and of ``wheelrail geometry`` (profile-quality check), every scene loading
in plain MuJoCo from any working directory (item 15)."""

from __future__ import annotations

import importlib
import os
from pathlib import Path

import mujoco
import numpy as np
import pytest

from wheelrail_mj.cli import main
from wheelrail_mj.mjcf import MjcfError, load_vehicle
from wheelrail_mj.profiles import ProfileQualityWarning

REPO = Path(__file__).resolve().parents[1]
MODELS = REPO / "models"
s1002_mod = importlib.import_module("wheelrail_mj.profiles.s1002")
uic60_mod = importlib.import_module("wheelrail_mj.profiles.uic60")

# Centred S1002 wheelset on UIC60 1:40: the contact lies 0.182 mm above the tape-circle level
# (wheelrail_mj.geometry.solve_contact), so this height puts both wheels on their rails.
Z0 = 0.425 - 0.00018198


def _vehicle_xml(wheels: list[tuple[str, str]], track: str = "") -> str:
    texts = "".join(f'<text name="wheelrail:wheel:{n}" data="{d}"/>' for n, d in wheels)
    if track:
        texts += f'<text name="wheelrail:track" data="{track}"/>'
    return f"""<mujoco model="t">
  <worldbody>
    <body name="carrier" pos="0 0 {Z0}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <joint name="roll" type="hinge" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <site name="L_site" pos="0 0.75 0"/>
      <site name="R_site" pos="0 -0.75 0"/>
      <body name="axle">
        <joint name="spin" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="1000" diaginertia="600 80 600"/>
      </body>
    </body>
  </worldbody>
  <custom>{texts}</custom>
</mujoco>
"""


def _csv(path: Path, x, z, header: str) -> Path:
    body = "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(x, z, strict=True))
    path.write_text(header + "\n" + body + "\n")
    return path


def _spiked_wheel(path: Path, s_spike: float = 40.0, height: float = 0.07) -> Path:
    # 0.07 mm: between the quality check's warning (0.05 mm) and error (0.1 mm) levels; at
    # s = 40 mm on the outer tread, away from the contact of a centred wheelset.
    s = np.linspace(-70.0, 60.0, 651)
    f = s1002_mod.s1002_mm(s)
    f[int(np.argmin(np.abs(s - s_spike)))] += height
    return _csv(path, s, f, "s_mm,F_mm")


# ---------------------------------------------------------------------------------------------
# Item 5


def test_two_wheel_annotations_on_one_site_are_an_error(tmp_path):
    # Before, the third annotation was accepted and the run recorded normal forces of 1.5e25 N.
    w = "body=axle side=left profile=S1002 r0=0.425"
    p = tmp_path / "v.xml"
    p.write_text(_vehicle_xml([
        ("L", f"site=L_site {w}"),
        ("R", "site=R_site body=axle side=right profile=S1002 r0=0.425"),
        ("L2", f"site=L_site {w}"),
    ]))
    with pytest.raises(MjcfError) as e:
        load_vehicle(p)
    msg = str(e.value)
    for frag in (str(p), "wheelrail:wheel:L2", "wheelrail:wheel:L'", "site 'L_site'", "fix:"):
        assert frag in msg, msg


# ---------------------------------------------------------------------------------------------
# Profile findings on a loaded vehicle and in wheelrail geometry


def test_vehicle_records_each_profile_finding_once(tmp_path):
    _spiked_wheel(tmp_path / "w.csv")
    y = np.linspace(-36.0, 36.0, 721)  # the 60E1 head arcs (to the head width), every 0.1 mm
    z = uic60_mod.uic60_mm(y)
    k = int(np.argmin(np.abs(y - 25.0)))
    z = z.copy()
    z[k] += 0.07  # a spike on the field side of the head (y = 25 mm), away from the contact
    _csv(tmp_path / "r.csv", y, z, "y_mm,z_mm")
    p = tmp_path / "v.xml"
    p.write_text(_vehicle_xml(
        [("L", "site=L_site body=axle side=left profile=w.csv r0=0.425"),
         ("R", "site=R_site body=axle side=right profile=w.csv r0=0.425")],
        track="rail=r.csv inclination=1:40 gauge=1.435 layout=straight",
    ))
    with pytest.warns(ProfileQualityWarning) as rec:
        v = load_vehicle(p)
    kinds = sorted((Path(f.path).name, f.kind, f.severity) for f in v.profile_findings)
    # Both wheels use w.csv: its spike is recorded once, beside the rail's.
    assert kinds == [("r.csv", "spike", "warning"), ("w.csv", "spike", "warning")]
    assert len([r for r in rec if issubclass(r.category, ProfileQualityWarning)]) == 2
    d = v.profile_findings[0].as_dict()
    assert set(d) >= {"kind", "severity", "path", "index", "line", "lateral", "size", "message"}


def test_geometry_command_prints_the_findings(tmp_path, capsys):
    w = _spiked_wheel(tmp_path / "w.csv")
    rc = main(["geometry", "--wheel", str(w), "--y-max", "0.004", "--y-step", "0.001",
               "--out", str(tmp_path / "out")])
    assert rc == 0
    out = capsys.readouterr().out
    assert f"wheelrail geometry: profile warning: {w}: spike at s = 40.000 mm" in out


# ---------------------------------------------------------------------------------------------
# Item 15


SCENES = sorted(MODELS.glob("*/scene*.xml"))


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_scene_loads_in_plain_mujoco_from_two_working_directories(scene, tmp_path):
    # Before, models/tramway2000/scene.xml failed from the repository root: MuJoCo resolved the
    # bogie model assets of the included tramway2000.xml against a doubled folder.
    here = os.getcwd()
    try:
        for cwd in (REPO, tmp_path):
            os.chdir(cwd)
            rel = os.path.relpath(scene, cwd)
            model = mujoco.MjModel.from_xml_path(rel)
            assert model.nbody > 1
    finally:
        os.chdir(here)


def test_the_vehicle_files_load_in_plain_mujoco_too(tmp_path):
    here = os.getcwd()
    try:
        os.chdir(tmp_path)
        for v in sorted(MODELS.glob("*/*.xml")):
            if v.name.endswith("_body.xml"):
                continue  # included by a vehicle and its scene, not a model on its own
            mujoco.MjModel.from_xml_path(os.path.relpath(v, tmp_path))
    finally:
        os.chdir(here)


def test_run_summary_records_the_profile_findings(tmp_path):
    from wheelrail_mj.simulation import Simulation

    _spiked_wheel(tmp_path / "w.csv")
    p = tmp_path / "v.xml"
    p.write_text(_vehicle_xml(
        [("L", "site=L_site body=axle side=left profile=w.csv r0=0.425"),
         ("R", "site=R_site body=axle side=right profile=w.csv r0=0.425")],
    ))
    with pytest.warns(ProfileQualityWarning):
        v = load_vehicle(p)
    info = Simulation(v, settle=False).info()
    # the wheel file's one spike, as the loader found it (recorded once for both wheels)
    assert [f["kind"] for f in info["profile_findings"]] == ["spike"]
    assert info["profile_findings"][0]["path"].endswith("w.csv")
