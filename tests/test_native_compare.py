"""``wheelrail compare``: metrics on known signals, and short three-mode runs (the lighter form
of issue 6; the full form is benchmarks/bench_compare.py, its report docs/compare/)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pytest

from wheelrail_mj.commands import compare
from wheelrail_mj.mjcf import load_vehicle
from wheelrail_mj.native import native_model

REPO = Path(__file__).resolve().parents[1]
SCENE = REPO / "models" / "wheelset" / "scene.xml"
SCENE_CONE = REPO / "models" / "wheelset" / "scene_free_cone.xml"
# Free 1:40 coned wheelset (models/wheelset/README.md items 3, 4, 7): r0 = 0.425 m, e = 0.75 m.
R0, E_HALF, LAMBDA = 0.425, 0.75, 1.0 / 40.0


def _sinusoid(
    L: float = 8.0,
    A: float = 2e-3,
    V: float = 10.0,
    dt: float = 1e-3,
    decay: float = 0.0,
    noise: float = 0.0,
) -> dict:
    t = np.arange(0, 4.0, dt)
    x = V * t
    y = A * np.exp(-decay * x) * np.sin(2 * np.pi * x / L + 0.3)
    y = y + noise * np.random.default_rng(0).standard_normal(t.size)
    return {
        "time": t,
        "distance": x,
        "lateral_displacement": np.stack([y, y], axis=1),
        "attack_angle": np.zeros((t.size, 2)),
        "normal_force": np.full((t.size, 2), 5e3),
        "speed": np.full(t.size, V),
        "gap": np.zeros((t.size, 2)),
        "weight": 1e4,
        "steps": t.size,
        "wall_time_s": 1.0,
        "dt": dt,
    }


def test_metrics_of_a_known_sinusoid():
    # y = A sin(2π x / L) at speed V: wavelength L, frequency V / L, amplitude A (theory).
    L, A, V = 8.0, 2e-3, 10.0
    r = compare.metrics(_sinusoid(L, A, V))
    # Linear interpolation of the zero crossings on a 1 cm grid: error ~ (h/L)² ≪ 1e-6 of L.
    assert r["wavelength_m"] == pytest.approx(L, rel=1e-6)
    assert r["frequency_hz"] == pytest.approx(V / L, rel=1e-6)
    assert r["wavelength_spread"] == pytest.approx(0.0, abs=1e-9)  # both wheels the same y
    # Sampled peak of the last half: within A (1 - cos(π h / L)) ~ 1e-6 A of A.
    assert r["lateral_amplitude_m"] == pytest.approx(A, rel=1e-5)
    assert r["amplitude_ratio"] == pytest.approx(1.0, rel=1e-5)  # constant amplitude
    assert r["normal_load_mean"] == pytest.approx(1.0) and r["normal_load_scatter"] == 0.0
    assert r["real_time_factor"] == pytest.approx(4.0, rel=1e-3)


def test_wavelength_ignores_noise_of_a_damped_motion():
    # A damped sinusoid e^(-x/8) sin(2π x / L) crosses zero exactly every L/2 (theory); once it
    # has decayed below the noise (1e-8 A, ~ a solver tolerance), the noise's own crossings
    # must not count: the hysteresis band (2 % of max |y|) rejects them.
    L = 8.0
    r = compare.metrics(_sinusoid(L, decay=1.0 / 8.0, noise=2e-11))
    assert r["wavelength_m"] == pytest.approx(L, rel=1e-4)
    # Amplitude ratio: e^(-20 m / 8 m) over half of the 40 m run (theory), 1 % for the sampled
    # peaks and the settling window.
    assert r["amplitude_ratio"] == pytest.approx(math.exp(-20.0 / 8.0), rel=0.02)


def test_agreement_of_identical_and_shifted_series():
    a = _sinusoid()
    assert compare.agreement(a, a) == {
        "normal_mean_diff": 0.0,
        "normal_rms_diff": 0.0,
        "normal_exceed_frac": 0.0,
        "lateral_diff": 0.0,
    }
    b = dict(a, normal_force=a["normal_force"] * 1.001)
    # +0.1 % on every wheel's force is 1e-3 of the static wheel load, mean and RMS (definition).
    r = compare.agreement(b, a)
    assert r["normal_mean_diff"] == pytest.approx(1e-3) and r["normal_rms_diff"] == pytest.approx(
        1e-3
    )


def _args(tmp_path, model, speed, duration, lateral, modes="equality,contact,native"):
    return argparse.Namespace(
        model=str(model),
        track=None,
        speed=speed,
        duration=duration,
        dt=1e-3,
        dt_native=compare.DEFAULT_NATIVE_DT,
        lateral=lateral,
        on_lift="stop",
        modes=modes,
        out=str(tmp_path),
    )


def test_coned_wheelset_klingel_and_modes_agree(tmp_path):
    """Free 1:40 coned wheelset at 20 m/s, 2 mm offset, 1.6 s (32 m, 1.4 Klingel wavelengths:
    3 crossings)."""
    assert compare.run(_args(tmp_path, SCENE_CONE, 20.0, 1.6, 2e-3)) == 0
    data = json.loads((tmp_path / "compare.json").read_text())
    eq, ct, nat = (data["modes"][k] for k in ("equality", "contact", "native"))
    klingel = 2 * math.pi * math.sqrt(R0 * E_HALF / LAMBDA)  # 22.43 m (Klingel 1883)
    # Issue 6: the equality mode's wavelength within 2 % of Klingel.
    assert eq["wavelength_m"] == pytest.approx(klingel, rel=0.02)
    # Native: the ellipsoid tread is generated for the same equivalent conicity; Klingel's
    # knife-edge formula differs from it by the rail crown's roll term
    # (1 + λ R_rail / e)^(-1/2) - 1 = -0.5 % (docs/native_contact.md): 2 % bounds it.
    assert nat["wavelength_m"] == pytest.approx(klingel, rel=0.02)
    # Issue 6: equality and injected-contact modes agree, normal forces to 0.1 % of the static
    # load (mean per wheel and RMS over time) and lateral motion to 1 %.
    ag = data["agreement"]["contact"]
    assert ag["normal_mean_diff"] < 1e-3 and ag["normal_rms_diff"] < 1e-3, ag
    assert ag["lateral_diff"] < 1e-2, ag
    assert ct["wavelength_m"] == pytest.approx(eq["wavelength_m"], rel=1e-2)


def test_compare_writes_report_and_modes_agree(tmp_path):
    """Free S1002 wheelset, 10 m/s, 1 mm offset, 0.3 s: report files and agreement."""
    assert compare.run(_args(tmp_path, SCENE, 10.0, 0.3, 1e-3)) == 0
    report = (tmp_path / "report.md").read_text()
    data = json.loads((tmp_path / "compare.json").read_text())
    assert set(data["modes"]) == {"equality", "contact", "native"}
    assert "| native |" in report and (tmp_path / "compare.png").is_file()
    assert data["scenario"]["leading_wheels"] == ["L", "R"]  # one wheelset: both its wheels
    eq, ct, nat = (data["modes"][k] for k in ("equality", "contact", "native"))
    # Issue 6: equality and injected-contact agree (normal forces to 0.1 % of the static
    # load, lateral motion to 1 %). S1002 on UIC60 has contact-point jumps near 1 mm; at a jump
    # the two solvers resolve the impact within a step differently (a few records, up to
    # 0.7 %), so here the per-wheel mean force is asserted; the RMS over time is asserted on
    # the jump-free cone above.
    ag = data["agreement"]["contact"]
    assert ag["normal_mean_diff"] < 1e-3, ag
    assert ag["lateral_diff"] < 1e-2, ag
    assert abs(eq["normal_load_mean"] - ct["normal_load_mean"]) < 1e-3
    # Native: its contact normals are tilted by the tread ellipsoid's angle γ_w (native.py), so
    # statics give a summed normal force W / cos γ_w (S1002: tan γ_w ≈ 0.18, +1.6 %); 2e-3 covers
    # the lateral oscillation's gravitational-stiffness load transfer over this short run.
    tan_gw = native_model(load_vehicle(SCENE)).designs[0].tread_slope
    assert nat["normal_load_mean"] == pytest.approx(1.0 / math.cos(math.atan(tan_gw)), rel=2e-3)


SCENE_SUSPENDED = REPO / "models" / "wheelset" / "scene_suspended.xml"


def test_suspended_wheelset_modes_agree_below_critical_speed():
    """Suspended S1002 wheelset below its critical speed (0.3 v_c, v_c = 109 m/s from
    wheelrail_mj.analysis.stability.critical_speed), 2 mm offset, 1 s: issue 6's agreement of
    the equality and injected-contact modes (normal forces 0.1 % of the static load, lateral
    motion 1 %)."""
    _, series = compare.compare_series(
        SCENE_SUSPENDED,
        modes=("equality", "contact"),
        speed=32.7,
        duration=1.0,
        lateral=2e-3,
        verbose=False,
    )
    ag = compare.agreement(series["contact"], series["equality"])
    assert ag["normal_mean_diff"] < 1e-3, ag
    assert ag["lateral_diff"] < 1e-2, ag


def test_tramway_curve_entry_modes_agree():
    """Tramway 2000 entering the R = 30 m curve (an 11 m straight: the front wheels, 10.3 m
    ahead of the centre, start on it; the B4x4 bogie reaches the transition at 2 s), 3 s,
    equality against injected contact: issue 6's agreement, normal forces to 0.1 % of the static
    load (per-wheel mean over the run; the RMS over time too until the B4x4's leading outer
    wheel reaches two-point contact, after which the records of its tread-to-root transfers
    differ for a step or two) and lateral motion to 1 %. The two-point contact does engage:
    the flange-side normal force of a B4x4 wheel is positive at the end (it is part of the
    wheel's normal load in compare.py). Measured: mean 2e-5, lateral 3e-4."""
    track = "straight L=11; transition L=15 R=30; curve L=60 R=30"
    _, series = compare.compare_series(
        REPO / "models" / "tramway2000" / "scene.xml", modes=("equality", "contact"),
        track=track, duration=3.0, lateral=0.0, on_lift="release", verbose=False)
    eq, ct = series["equality"], series["contact"]
    t = np.asarray(eq["time"])
    assert t[-1] > 2.99
    names = load_vehicle(REPO / "models" / "tramway2000" / "scene.xml").names
    b4x4 = [k for k, nm in enumerate(names) if nm.startswith("middle_")]
    second = (np.asarray(eq["flange_force"])[:, b4x4] > 0).any(axis=1)
    assert second.any() and second[-1]
    t_two_point = t[np.argmax(second)] - 0.01
    single = {k: {**s, **{f: np.asarray(s[f])[t < t_two_point] for f in
                          ("time", "normal_force", "lateral_displacement")}}
              for k, s in series.items()}
    ag1 = compare.agreement(single["contact"], single["equality"])
    assert ag1["normal_mean_diff"] < 1e-3 and ag1["normal_rms_diff"] < 1e-3, ag1
    ag = compare.agreement(ct, eq)
    assert ag["normal_mean_diff"] < 1e-3, ag
    assert ag["lateral_diff"] < 1e-2, ag
