"""``wheelrail run`` end to end: files, summary, plots."""

from __future__ import annotations

import json
from pathlib import Path

from wheelrail_mj.cli import main
from wheelrail_mj.results import Results

MODEL = Path(__file__).resolve().parents[1] / "models" / "wheelset" / "wheelset_suspended_cone.xml"


def test_wheelrail_run_writes_results(tmp_path):
    out = tmp_path / "run"
    rc = main(["run", str(MODEL), "--speed", "20", "--duration", "0.1", "--dt", "1e-3",
               "--lateral", "0.001", "--out", str(out)])
    assert rc == 0
    z = Results.load(out)
    for key in ("time", "normal_force", "flange_force", "creepage", "creep_force",
                "contact_position_wheel", "contact_point", "gap", "lateral_displacement",
                "attack_angle", "y_over_q", "t_gamma", "qpos"):
        assert key in z.arrays, key
    assert z.wheel_names == ["L", "R"]
    assert z.normal_force.shape == (100, 2)
    assert z.creepage.shape == (100, 2, 3)
    assert abs(z.lateral_displacement[0, 0] - 0.001) < 1e-4
    s = json.loads((out / "summary.json").read_text())
    for key in ("model", "options", "events", "wall_time_s", "real_time_factor"):
        assert key in s
    assert s["complete"] is True and s["status"] == "complete"
    assert s["requested_duration_s"] == 0.1 and s["incomplete_reason"] is None
    assert s["options"]["dt"] == 1e-3 and s["options"]["normal"] == "equality"
    assert (out / "lateral_attack.png").stat().st_size > 1000
    assert (out / "normal_forces.png").stat().st_size > 1000


def test_wheelrail_run_bad_model(tmp_path, capsys):
    rc = main(["run", str(tmp_path / "nope.xml"), "--out", str(tmp_path)])
    assert rc == 2
    assert "nope.xml" in capsys.readouterr().err
