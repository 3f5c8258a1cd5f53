"""A run survives what a user does to it (issue 13 items 1, 2, 6, 7, 9, 10, streaming).

Interrupts (SIGINT, SIGTERM, SIGKILL) keep the records so far, marked incomplete with why;
settling keeps the initial condition asked for; non-finite states are refused or end the run as
a divergence; a time step too large for the speed is named; output folders are checked, locked
and not silently reused; the records stream to disk with a fixed buffer.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from wheelrail_mj import results as results_mod
from wheelrail_mj.cli import main
from wheelrail_mj.results import OutputError, OutputFolder, Recorder, Results

ROOT = Path(__file__).resolve().parents[1]
SUSPENDED = ROOT / "models" / "wheelset" / "scene_suspended.xml"
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _python(code: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, env=ENV, cwd=ROOT)


# ------------------------------------------------------------------ item 1: signals
def test_interrupts_at_random_instants_keep_the_records():
    """16 runs, each hit by SIGINT or SIGTERM at a random instant of its stepping: every run
    ends between steps with RunInterrupted, its folder holds the whole rows recorded up to the
    stop (one per step), summary.json says interrupted, incomplete, by which signal. Where such
    interrupts land (measured over 40 with a probe in the handler): 7 inside the compiled
    ``solve_common``'s call back into Python (numba's ``_numba_unpickle``, the path of the
    issue's SystemError), most others just after another compiled kernel or MuJoCo call; so 16
    miss that path with probability 0.83^16 = 5 %. Before the flag-only handlers, 2 of 24
    interrupts surfaced as SystemError from the compiled call and lost the run."""
    proc = _python(f"""
        import os, random, signal, threading, json, tempfile
        from wheelrail_mj.simulation import Simulation, RunInterrupted
        from wheelrail_mj.results import Results
        random.seed(13)
        sim0 = Simulation({str(SUSPENDED)!r}, speed=30.0)
        sim0.run(0.05, progress=False)  # compiled and warm
        out = []
        for k in range(16):
            sig = (signal.SIGINT, signal.SIGTERM)[k % 2]
            sim = Simulation({str(SUSPENDED)!r}, speed=30.0)
            delay = random.uniform(0.02, 0.3)
            threading.Timer(delay, os.kill, (os.getpid(), sig)).start()
            folder = tempfile.mkdtemp()
            try:
                sim.run(30.0, progress=False, out=folder)
                out.append(["not interrupted"])
                continue
            except RunInterrupted as exc:
                r = Results.load(folder)
                out.append([exc.exit_status, len(r.time), r.info["steps"], r.info["status"],
                            r.info["complete"], r.info["incomplete_reason"],
                            bool(r.normal_force.size and (r.normal_force > 0).all())])
            import shutil; shutil.rmtree(folder)
        print(json.dumps(out))
    """)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = json.loads(proc.stdout.strip().splitlines()[-1])
    assert len(rows) == 16
    for k, row in enumerate(rows):
        status, records, steps, st, complete, why, loaded = row
        name = "SIGINT" if k % 2 == 0 else "SIGTERM"
        assert status == 128 + int(getattr(signal, name)), row
        assert records == steps > 0 and loaded, row  # record_every 1: a row per step
        assert st == "interrupted" and complete is False and f"interrupted by {name}" in why


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_cli_interrupt_one_line_and_status(tmp_path, sig, status):
    """``wheelrail run`` killed by SIGINT (Ctrl-C) / SIGTERM mid-run: exit status 128 + the
    signal, one line on stderr (no traceback) naming the signal and the folder, records kept."""
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "wheelrail_mj.cli", "run", str(SUSPENDED), "--speed", "30",
           "--duration", "60", "--no-plots", "--out", str(out)]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=ENV, cwd=ROOT)
    deadline = time.time() + 90
    while not (out / results_mod.RECORDS).exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)  # stepping
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == status, err
    lines = err.strip().splitlines()
    assert "Traceback" not in err
    assert len(lines) == 1 and signal.Signals(sig).name in lines[0] and str(out) in lines[0]
    r = Results.load(out)
    assert len(r.time) > 0 and r.info["complete"] is False
    assert r.info["requested_duration_s"] == 60.0


def test_killed_run_keeps_flushed_rows_marked_incomplete(tmp_path):
    """SIGKILL (no handler can run): the rows flushed before stay readable, and summary.json,
    written at each flush, says the run was still going, not a finished run."""
    out = tmp_path / "killed"
    p = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import wheelrail_mj.simulation as s
        s.FLUSH_SECONDS = 0.2
        s.Simulation({str(SUSPENDED)!r}, speed=30.0).run(60.0, progress=False, out={str(out)!r})
    """)], env=ENV, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 90
    summary = out / results_mod.SUMMARY
    while time.time() < deadline:
        if summary.exists() and json.loads(summary.read_text())["records"] > 200:
            break
        time.sleep(0.05)
    p.kill()
    p.wait(timeout=30)
    r = Results.load(out)
    assert r.info["status"] == "running" and r.info["complete"] is False
    assert "killed" in r.info["incomplete_reason"]
    assert r.info["requested_duration_s"] == 60.0 and r.info["sim_time_s"] < 60.0
    assert len(r.time) >= r.info["records"] > 200
    assert np.all(np.diff(r.time) > 0) and np.isfinite(r.qpos).all()


# ------------------------------------------------------------------ item 2: settling
def test_lateral_offset_keeps_the_driven_frame_and_decays():
    """--lateral on the suspended wheelset: settling moves neither the driven frame (its three
    prescribed coordinates unchanged to 1e-12) nor the offset itself (exactly 3 mm). The
    unperturbed equilibrium of a symmetric wheelset on a centred frame on straight track is
    y = 0 and 20 m/s is below its critical speed, so the offset must decay toward 0: after 2 s
    below 1 % of it (measured 3e-5 of it; the old settle left the frame 1.2 mm off and the
    wheelset at it), with no flange contact."""
    from wheelrail_mj.commands.run import offset_lateral
    from wheelrail_mj.simulation import Simulation

    sim = Simulation(SUSPENDED, speed=20.0)
    q0 = sim.data.qpos.copy()
    held = sim.prescribed_dofs()
    assert held == [0, 1, 2]  # frame_x, frame_y, frame_yaw (slides and hinge: qpos = dof)
    offset_lateral(sim, 0.003)
    dq = sim.data.qpos - q0
    assert np.abs(dq[held]).max() <= 1e-12
    assert abs(dq[3] - 0.003) <= 1e-12  # wheelset_y
    r = sim.run(2.0, progress=False)
    y = r.lateral_displacement.mean(axis=1)
    assert abs(y[0] - 0.003) < 1e-9
    assert sim.stopped is None and abs(y[-1]) < 0.01 * 0.003
    assert r.flange_force[-500:].max() == 0.0


# ------------------------------------------------------------------ item 6: non-finite
def test_nan_initial_state_is_refused_before_work():
    from wheelrail_mj.simulation import Simulation

    sim = Simulation(SUSPENDED, speed=20.0)
    sim.data.qpos[3] = np.nan
    with pytest.raises(ValueError, match="qpos is not finite at index 3"):
        sim.run(0.1, progress=False)
    assert sim.info()["steps"] == 0


def test_mujoco_reset_is_a_divergence(tmp_path, monkeypatch):
    """A huge (finite) coordinate makes MuJoCo reset the state to qpos0 (mjWARN_BADQPOS) and
    carry on; the run must end there as a divergence naming dt, its rows kept."""
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to MUJOCO_LOG.TXT in the cwd
    from wheelrail_mj.simulation import Simulation
    from wheelrail_mj.solver import DivergenceError

    def blow_up(sim):
        if sim.data.time > 0.02:
            sim.data.qpos[3] = 1e20

    sim = Simulation(SUSPENDED, speed=20.0, callbacks=[blow_up])
    with pytest.raises(DivergenceError, match=r"reset the state \(dt = 0.001 s\)"):
        sim.run(0.2, progress=False, out=tmp_path / "run")
    r = Results.load(tmp_path / "run")
    assert r.info["status"] == "diverged" and not r.info["complete"]
    assert 20 <= len(r.time) <= 23


# ------------------------------------------------------------------ item 7: time step
def test_time_step_too_large_is_named():
    """Criterion of Simulation.time_step_check: V dt against 1/8 of the kinematic wavelength
    2π √(r0 e / 0.3) (r0 = 0.46 m, e = 0.75 m: 6.74 m, so 0.84 m per step). 60 m/s × 0.02 s =
    1.2 m is too large (that run lifts a wheel), 40 m/s × 0.02 s = 0.8 m and the default
    1 ms are not; the summary of such a run names it, and the stop reason of a failing run.
    With the end-of-step gap projection the wheels are held on their rails through the flange
    impacts of this run, so it completes (its summary still carries the warning); without it
    the run lifts a wheel, the stop the time step must be named in."""
    from wheelrail_mj.commands.run import offset_lateral
    from wheelrail_mj.simulation import Simulation

    assert Simulation(SUSPENDED, speed=40.0, dt=0.02).time_step_check() is None
    assert Simulation(SUSPENDED, speed=60.0, dt=1e-3).time_step_check() is None
    sim = Simulation(SUSPENDED, speed=60.0, dt=0.02)
    why = sim.time_step_check()
    assert why and "dt = 0.02 s" in why and "1.2 m per step" in why
    assert sim.info()["time_step_check"] == why
    sim = Simulation(SUSPENDED, speed=60.0, dt=0.02, gap_projection=False)
    offset_lateral(sim, 0.003)
    sim.run(2.0, progress=False)
    assert sim.stopped and "dt = 0.02 s is too large" in sim.stopped


# ------------------------------------------------------------------ item 9: output folders
def test_output_folder_checks(tmp_path):
    f = tmp_path / "a_file"
    f.write_text("x")
    with pytest.raises(OutputError, match="exists and is not a folder"):
        OutputFolder(f)
    with pytest.raises(OutputError, match="is a file, not a folder"):
        OutputFolder(f / "sub")
    with OutputFolder(tmp_path / "run"):
        # a second run into the same folder while the first holds it (another process is
        # the same: flock is per open file)
        with pytest.raises(OutputError, match="another run .* is writing this folder"):
            OutputFolder(tmp_path / "run")
    OutputFolder(tmp_path / "run").close()  # released


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(OutputError, match="cannot"):
            OutputFolder(ro / "run")
    finally:
        ro.chmod(0o700)


def test_read_only_file_system_is_refused_before_work(tmp_path, monkeypatch, capsys):
    """The read-only case for any user, root included (root writes through permissions, so the
    test above skips there): writes failing with EROFS, as on a read-only mount, are one line
    naming the folder, the reason and the fix, status 2, before the model is loaded."""
    import errno

    def read_only(self, data):  # noqa: ARG001
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(self))

    monkeypatch.setattr(Path, "write_bytes", read_only)
    out = tmp_path / "ro"
    with pytest.raises(OutputError, match=r"ro: cannot create or write the folder \(Read-only"):
        OutputFolder(out)
    rc = main(["run", str(SUSPENDED), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "Read-only file system" in err[0] and "fix" in err[0]


def test_second_run_into_a_used_folder(tmp_path, capsys):
    """Refused unless --overwrite, which clears the first run's files (its plots too)."""
    out = tmp_path / "run"
    argv = ["run", str(SUSPENDED), "--speed", "20", "--duration", "0.02", "--out", str(out)]
    assert main(argv) == 0
    assert (out / "lateral_attack.png").exists()
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "earlier run" in err and "--overwrite" in err and len(err.strip().splitlines()) == 1
    assert main([*argv[:-2], "--no-plots", "--out", str(out), "--overwrite"]) == 0
    assert not (out / "lateral_attack.png").exists()
    assert Results.load(out).info["complete"] is True


def test_full_disk_leaves_no_temporary_file(tmp_path, monkeypatch):
    """ENOSPC while the summary is written: the error comes out, no summary.json.tmp is left
    and the records written before stay readable."""
    rec = Recorder(2, 3, 3, ["L", "R"], tmp_path, chunk_rows=4)
    for k in range(6):
        rec.append({"time": k * 0.1})
    rec.flush([], {"status": "running"})

    def full(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(results_mod.os, "fsync", full)
    rec.append({"time": 0.6})
    with pytest.raises(OSError, match="No space"):
        rec.flush([], {"status": "running"})
    assert not list(tmp_path.glob("*.tmp"))
    r = Results.load(tmp_path)
    assert len(r.time) == 7 and r.info["records"] == 6


def test_disk_full_during_a_run_is_one_line_and_keeps_the_rows(tmp_path, monkeypatch, capsys):
    """The disk fills up at the second flush of ``wheelrail run``: the run stops, the command
    says so in one line (status 1, no traceback), the rows flushed before stay readable."""
    import wheelrail_mj.simulation as simulation

    monkeypatch.setattr(simulation, "FLUSH_SECONDS", 0.0)  # a flush after every step
    real, calls = os.fsync, {"n": 0}

    def fsync(fd):
        calls["n"] += 1
        if calls["n"] > 4:  # records.json, one flush (records, summary), records: then full
            raise OSError(28, "No space left on device")
        real(fd)

    monkeypatch.setattr(results_mod.os, "fsync", fsync)
    out = tmp_path / "run"
    rc = main(["run", str(SUSPENDED), "--duration", "0.5", "--no-plots", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and "No space left" in err
    r = Results.load(out)
    assert len(r.time) >= 2 and r.info["complete"] is False
    assert not list(out.glob("*.tmp"))


# ------------------------------------------------------------------ streaming
def test_records_stream_through_a_fixed_buffer(tmp_path):
    """Rows round-trip exactly across chunk boundaries; the buffer does not grow with the
    run; a row torn by a kill (a partial write) is ignored by the reader."""
    n, nq, nv = 2, 8, 8
    rec = Recorder(n, nq, nv, ["L", "R"], tmp_path, chunk_rows=7)
    rec.flush([], {})  # before the first record (a run stopped at t = 0): empty series
    assert Results.load(tmp_path).creepage.shape == (0, n, 3)
    assert Recorder(n, nq, nv, ["L", "R"]).results([], {}).qpos.shape == (0, nq)
    rng = np.random.default_rng(13)
    rows = []
    for k in range(50):
        row = {"time": 1e-3 * k, "qpos": rng.normal(size=nq), "creepage": rng.normal(size=(n, 3)),
               "normal_force": rng.normal(size=n)}
        rec.append(row)
        rows.append(row)
        assert rec.views["time"].shape[0] == 7  # the buffer, not the run
    rec.flush([], {})
    r = Results.load(tmp_path)
    assert len(r.time) == 50
    np.testing.assert_array_equal(r.time, [x["time"] for x in rows])
    np.testing.assert_array_equal(r.qpos, [x["qpos"] for x in rows])
    np.testing.assert_array_equal(r.creepage, [x["creepage"] for x in rows])
    assert np.isnan(r.gap).all()  # not given: NaN, as before
    with open(tmp_path / results_mod.RECORDS, "ab") as f:
        f.write(b"\0" * 100)  # a torn row
    assert len(Results.load(tmp_path).time) == 50


def test_legacy_npz_still_loads(tmp_path):
    np.savez(tmp_path / "results.npz", time=np.arange(3.0), normal_force=np.ones((3, 2)),
             wheel_names=np.asarray(["L", "R"]))
    (tmp_path / "summary.json").write_text(json.dumps({"events": [], "stopped": None}))
    r = Results.load(tmp_path)
    assert r.wheel_names == ["L", "R"] and r.normal_force.shape == (3, 2)


# ------------------------------------------------------------------ exit status of a divergence
def test_cli_divergence_is_one_line_with_status_1(tmp_path, monkeypatch, capsys):
    """``wheelrail run`` whose step diverges (MuJoCo resets a state made huge at t = 0.02 s, the
    path of test_mujoco_reset_is_a_divergence): exit status 1 (a run that failed, not argparse's
    usage status 2), one line naming the divergence, dt and the folder, the rows kept."""
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to MUJOCO_LOG.TXT in the cwd
    from wheelrail_mj.commands import run as run_cmd

    offset = run_cmd.offset_lateral

    def offset_then_blow_up(sim, dy):
        offset(sim, dy)
        sim.callbacks.append(lambda s: s.data.time > 0.02 and s.data.qpos.__setitem__(3, 1e20))

    monkeypatch.setattr(run_cmd, "offset_lateral", offset_then_blow_up)
    out = tmp_path / "run"
    rc = main(["run", str(SUSPENDED), "--speed", "20", "--duration", "0.2", "--lateral",
               "0.001", "--no-plots", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1, err
    lines = err.strip().splitlines()
    assert "Traceback" not in err and len(lines) == 1, err
    assert "diverged" in lines[0] and "dt = 0.001 s" in lines[0] and str(out) in lines[0]
    r = Results.load(out)
    assert r.info["status"] == "diverged" and not r.info["complete"] and len(r.time) >= 20


def test_divergence_in_any_command_is_status_1(monkeypatch, capsys):
    """A DivergenceError out of a command that does not catch it itself (demo, compare) is the
    same one line and status 1."""
    from wheelrail_mj.commands import demo
    from wheelrail_mj.solver import DivergenceError

    def diverge(args):
        raise DivergenceError("normal forces not finite at t = 0.5 s")

    monkeypatch.setattr(demo, "run", diverge)
    assert main(["demo", "--quick"]) == 1
    err = capsys.readouterr().err
    assert err.strip() == ("wheelrail demo: the run diverged: normal forces not finite at "
                           "t = 0.5 s")


def test_a_finished_run_holds_no_file_open(tmp_path):
    """After ``run(out=...)`` returns (and after a continuation into the same folder), no file
    descriptor of the process points at records.bin: a script running many simulations does
    not run out of descriptors, and the rows are all on disk."""
    from wheelrail_mj.simulation import Simulation

    records = os.path.realpath(tmp_path / "run" / results_mod.RECORDS)

    def open_records() -> int:
        # this run's file only (the Results a run returns memory-maps it, which holds a
        # descriptor while those Results live: dropped here at once)
        fds = Path("/proc/self/fd")
        return sum(1 for fd in fds.iterdir() if os.path.realpath(fd) == records)

    sim = Simulation(SUSPENDED, speed=20.0)
    sim.run(0.05, progress=False, out=tmp_path / "run")
    assert open_records() == 0
    sim.run(0.05, progress=False, out=tmp_path / "run")  # continued: appended, closed again
    assert open_records() == 0
    r = Results.load(tmp_path / "run")
    assert len(r.time) == 100 and np.all(np.diff(r.time) > 0)
