"""``wheelrail demo`` (the main job, wheelrail_mj/commands/demo.py), run with ``--quick``.

The quick run is a short Tramway 2000 curve entry (1.6 s simulated, ~7 s wall here): these tests
check that the whole chain writes its files and that the attack-angle table covers the three
bogies of seed §1.4.4; the physics of the comparison is tested in tests/test_tramway_curving.py.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wheelrail_mj import render
from wheelrail_mj.commands import demo

BOGIES = {"front BAS 2000", "B4x4", "rear BAS 2000"}  # seed §1.4.4: the Tramway 2000's bogies
OUTPUTS = ("records.bin", "records.json", "summary.json", "attack_angles.png", "attack_angles.csv",
           "attack_angles.md", "lateral_attack.png", "normal_forces.png")


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("demo")
    script = Path(sys.executable).with_name("wheelrail")  # the console script of the install
    cmd = [str(script)] if script.is_file() else [sys.executable, "-m", "wheelrail_mj.cli"]
    proc = subprocess.run(
        [*cmd, "demo", "--quick", "--out", str(out)],
        capture_output=True, text=True, timeout=120,
    )
    return out, proc


def test_quick_demo_writes_every_file(quick):
    out, proc = quick
    assert proc.returncode == 0, proc.stderr
    for name in OUTPUTS:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["demo"]["quick"] is True
    # 1.6 s at dt = 1 ms: 1600 steps, every 10th recorded (+ the first)
    assert summary["steps"] == 1600
    try:
        render.gl_backend()
    except render.RenderUnavailable:
        assert summary["demo"]["video"] is None and summary["demo"]["video_error"]
    else:
        assert (out / demo.VIDEO_NAME).stat().st_size > 0


def test_attack_table_has_the_three_bogies(quick):
    out, _ = quick
    with open(out / "attack_angles.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert {r["bogie"] for r in rows} == BOGIES
    for r in rows:
        # |attack angle| is non-negative and, on a 30 m curve, far below 0.1 rad (the B4x4's
        # rigid-wheelbase geometry gives 0.9 m / 30 m = 30 mrad)
        assert 0.0 <= float(r["peak_mrad"]) < 100.0
    md = (out / "attack_angles.md").read_text()
    assert all(f"| {b} |" in md for b in BOGIES)


def test_without_gl_the_video_is_skipped_with_the_packages_named(quick, monkeypatch, tmp_path):
    """No libEGL and no libOSMesa: write_video returns no file and a reason naming the Debian
    packages (render.EGL_PACKAGES), so the demo can still finish with its results."""
    from wheelrail_mj.results import Results

    out, _ = quick
    res = Results.load(out)
    monkeypatch.setattr(render, "_BACKEND", None)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    monkeypatch.setattr(render.ctypes.util, "find_library", lambda name: None)
    layout, _ = demo.layout_for(quick=True, radius=demo.DEFAULT_RADIUS)
    path, why = demo.write_video(res, layout, tmp_path, quick=True)
    assert path is None
    assert render.EGL_PACKAGES in why and render.OSMESA_PACKAGES in why
    assert not list(tmp_path.glob("*.mp4"))
    assert np.isfinite(res.attack_angle).all()


def test_run_video_writes_run_mp4(tmp_path):
    """``wheelrail run … --video``: 0.1 s at dt = 1 ms and 20 fps is one frame every 50 steps,
    frames at steps 0 and 50: two frames in OUT/run.mp4, next to the usual results."""
    try:
        render.gl_backend()
    except render.RenderUnavailable as exc:
        pytest.skip(f"no OpenGL for offscreen rendering: {exc}")
    from wheelrail_mj.cli import main

    models = Path(__file__).resolve().parents[1] / "models"
    rc = main(["run", str(models / "wheelset" / "scene.xml"), "--duration", "0.1", "--video",
               "--fps", "20", "--no-plots", "--out", str(tmp_path)])
    assert rc == 0
    assert (tmp_path / "records.bin").is_file()
    assert (tmp_path / "run.mp4").stat().st_size > 0
