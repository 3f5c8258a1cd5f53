"""Fuzz test of the profile readers and the MJCF annotation parser (issue 13).

Seeded random damage to valid files (truncation, byte flips, NaN in place of a number, swapped
fields, swapped lines) must give either a valid result or a clear ``ValueError`` (ProfileError,
MjcfError) whose message names the file: never another exception. A few hundred cases, seconds.
"""

from __future__ import annotations

import importlib
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from wheelrail_mj.mjcf import load_vehicle
from wheelrail_mj.profiles import load_rail_profile, load_wheel_profile
from wheelrail_mj.profiles.builtin import DATA_PROFILES

s1002_mod = importlib.import_module("wheelrail_mj.profiles.s1002")
MM = 1e-3
NUM = re.compile(rb"[-+]?\d+\.?\d*(?:[eE][-+]?\d+)?")


def _wheel_csv() -> bytes:
    s = np.linspace(-70.0, 60.0, 261)
    f = s1002_mod.s1002_mm(s)
    return ("s_mm,F_mm\n" + "\n".join(f"{a:.6f},{b:.6f}" for a, b in zip(s, f, strict=True))
            + "\n").encode()


def _miniprof_wheel() -> bytes:
    s = np.linspace(-70.0, 60.0, 261)
    f = s1002_mod.s1002_mm(s)
    head = "Filename=w.whl\nXYPoints=261\nColumnDef=X,Y\n"
    return (head + "\n".join(f"{a:.7E}\t{-b:.7E}" for a, b in zip(s, f, strict=True))
            + "\n").encode()


SOURCES = {
    "wheel.csv": ("wheel", _wheel_csv),
    "wheel.whl": ("wheel", _miniprof_wheel),
    "wheel.prw": ("wheel", lambda: (DATA_PROFILES / "MBench_S1002_v3.prw").read_bytes()),
    "rail.prr": ("rail", lambda: (DATA_PROFILES / "MBench_UIC60_v3.prr").read_bytes()),
    "rail.ban": ("rail", lambda: (DATA_PROFILES / "MBench_UIC60_v3.ban").read_bytes()),
}


def _mutate(data: bytes, rng: np.random.Generator) -> tuple[str, bytes]:
    """One random damage: its name and the damaged bytes."""
    op = rng.integers(6)
    if op == 0:  # truncation
        return "truncate", data[: int(rng.integers(0, len(data)))]
    if op == 1:  # byte flips
        b = bytearray(data)
        for _ in range(int(rng.integers(1, 6))):
            b[int(rng.integers(len(b)))] = int(rng.integers(256))
        return "flip", bytes(b)
    nums = list(NUM.finditer(data))
    if op == 2 and nums:  # NaN, inf or a huge number in place of a number
        m = nums[int(rng.integers(len(nums)))]
        new = [b"nan", b"inf", b"-inf", b"1e308", b"NaN"][int(rng.integers(5))]
        return "nan", data[: m.start()] + new + data[m.end():]
    if op == 3 and len(nums) > 1:  # two numbers swapped (fields of one line or of two)
        i, j = sorted(rng.choice(len(nums), 2, replace=False))
        if rng.random() < 0.7:
            j = min(i + 1, len(nums) - 1)
        a, b = nums[i], nums[j]
        if a.start() == b.start():
            return "swap", data
        return "swap", (data[: a.start()] + data[b.start():b.end()] + data[a.end():b.start()]
                        + data[a.start():a.end()] + data[b.end():])
    lines = data.split(b"\n")
    if op == 4 and len(lines) > 2:  # two lines swapped
        i, j = rng.choice(len(lines), 2, replace=False)
        lines[i], lines[j] = lines[j], lines[i]
        return "lines", b"\n".join(lines)
    # a line deleted or duplicated
    k = int(rng.integers(len(lines)))
    if rng.random() < 0.5:
        return "delete", b"\n".join(lines[:k] + lines[k + 1:])
    return "duplicate", b"\n".join(lines[: k + 1] + lines[k:])


def _check(path: Path, call) -> str:
    """Run ``call``; a result or a ValueError naming ``path`` passes, anything else fails."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            call()
    except ValueError as e:
        assert str(path) in str(e), f"error does not name the file: {e}"
        assert "Traceback" not in str(e)
        return "error"
    return "ok"


@pytest.mark.parametrize("name", sorted(SOURCES))
def test_profile_readers_survive_damaged_files(name, tmp_path):
    kind, make = SOURCES[name]
    original = make()
    rng = np.random.default_rng(sum(map(ord, name)))
    load = load_wheel_profile if kind == "wheel" else load_rail_profile
    outcomes = {"ok": 0, "error": 0}
    for case in range(60):
        op, data = _mutate(original, rng)
        path = tmp_path / f"{case:03d}_{op}_{name}"
        path.write_bytes(data)
        try:
            outcomes[_check(path, lambda p=path: load(p))] += 1
        except AssertionError:
            raise
        except Exception as e:  # the fuzz finding: name the case for a reproduction
            raise AssertionError(f"{path} ({op}): {type(e).__name__}: {e}") from e
    # Both outcomes occur: the damage is neither always harmless nor always fatal.
    assert outcomes["ok"] > 0 and outcomes["error"] > 0, outcomes


_VEHICLE = """<mujoco model="t">
  <worldbody>
    <body name="carrier" pos="0 0 0.42481802">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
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
""".format(texts="".join(f'<text name="wheelrail:{n}" data="{d}"/>' for n, d in (
    ("wheel:L", "site=L_site body=axle side=left profile=S1002 r0=0.425 E=2.1e11 nu=0.3 mu=0.3"),
    ("wheel:R", "site=R_site body=axle side=right profile=S1002 r0=0.425 flange=-0.045"),
    ("track", "rail=UIC60 inclination=1:40 gauge=1.435 layout='straight L=10; curve L=20 R=500'"),
    ("drive", "body=carrier mode=forward speed=10"),
)))


def _mutate_annotations(text: str, rng: np.random.Generator) -> tuple[str, str]:
    """Damage inside the wheelrail annotations only (the MJCF around them stays valid)."""
    datas = list(re.finditer(r'data="([^"]*)"', text))
    m = datas[int(rng.integers(len(datas)))]
    d = m.group(1)
    toks = d.split(" ")
    op = int(rng.integers(6))
    if op == 0:  # a value replaced by nan / inf / garbage / empty
        k = int(rng.integers(len(toks)))
        key = toks[k].split("=", 1)[0]
        toks[k] = f"{key}={['nan', 'inf', '-1', 'x', '', '1e308', '0'][int(rng.integers(7))]}"
        name = "value"
    elif op == 1:  # two values swapped between keys
        i, j = rng.choice(len(toks), 2, replace=False)
        ki, vi = (toks[i].split("=", 1) + [""])[:2]
        kj, vj = (toks[j].split("=", 1) + [""])[:2]
        toks[i], toks[j] = f"{ki}={vj}", f"{kj}={vi}"
        name = "swap"
    elif op == 2:  # a pair deleted or duplicated
        k = int(rng.integers(len(toks)))
        toks = toks[:k] + toks[k + 1:] if rng.random() < 0.5 else toks + [toks[k]]
        name = "pair"
    elif op == 3:  # truncated
        d2 = d[: int(rng.integers(len(d) + 1))]
        return "truncate", text[: m.start(1)] + d2 + text[m.end(1):]
    elif op == 4:  # characters flipped
        c = list(d)
        for _ in range(int(rng.integers(1, 4))):
            c[int(rng.integers(len(c)))] = chr(int(rng.integers(32, 127))).replace('"', "'")
        return "flip", text[: m.start(1)] + "".join(c) + text[m.end(1):]
    else:  # a key renamed to another known key
        k = int(rng.integers(len(toks)))
        val = toks[k].split("=", 1)[-1]
        other = ["site", "body", "side", "profile", "r0", "E", "nu", "mu", "flange", "rail",
                 "gauge", "inclination", "layout", "mode", "speed"][int(rng.integers(15))]
        toks[k] = f"{other}={val}"
        name = "key"
    return name, text[: m.start(1)] + " ".join(toks) + text[m.end(1):]


def test_mjcf_annotation_parser_survives_damaged_annotations(tmp_path):
    rng = np.random.default_rng(13)
    outcomes = {"ok": 0, "error": 0}
    for case in range(50):
        op, text = _mutate_annotations(_VEHICLE, rng)
        path = tmp_path / f"{case:03d}_{op}.xml"
        path.write_text(text)
        try:
            outcomes[_check(path, lambda p=path: load_vehicle(p))] += 1
        except AssertionError:
            raise
        except Exception as e:
            raise AssertionError(f"{path} ({op}): {type(e).__name__}: {e}") from e
    assert outcomes["ok"] > 0 and outcomes["error"] > 0, outcomes


def _delta_r_csv() -> bytes:
    """The EN 15302 E1 Δr table (tests/reference) in the ``y_m, delta_r_m`` columns."""
    ref = Path(__file__).resolve().parent / "reference" / "en15302_caseE1_delta_r_function.csv"
    d = np.loadtxt(ref, delimiter=",", skiprows=1) * MM
    return ("y_m,delta_r_m\n" + "\n".join(f"{a:.6e},{b:.6e}" for a, b in d) + "\n").encode()


def test_conicity_table_reader_survives_damaged_files(tmp_path, capsys):
    """``wheelrail conicity`` on damaged Δr tables: status 0 with a table, or status 2 with
    one line naming the file; never an exception out of the command."""
    from wheelrail_mj.cli import main

    original = _delta_r_csv()
    rng = np.random.default_rng(15302)
    outcomes = {0: 0, 2: 0}
    for case in range(60):
        op, data = _mutate(original, rng)
        path = tmp_path / f"{case:03d}_{op}_dr.csv"
        path.write_bytes(data)
        try:
            rc = main(["conicity", "--delta-r", str(path), "--amplitudes", "0.002", "0.003"])
        except Exception as e:
            raise AssertionError(f"{path} ({op}): {type(e).__name__}: {e}") from e
        captured = capsys.readouterr()
        assert rc in outcomes, (path, captured.err)
        if rc == 2:
            lines = captured.err.strip().splitlines()
            assert len(lines) == 1 and str(path) in lines[0], (path, captured.err)
        else:
            assert captured.out.startswith("amplitude_m,tan_gamma_e,note"), path
        outcomes[rc] += 1
    assert outcomes[0] > 0 and outcomes[2] > 0, outcomes
