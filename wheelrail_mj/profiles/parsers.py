"""Profile file parsers: two-column CSV, SIMPACK ``.prw``/``.prr``, MiniProf ``.whl``/``.ban``.

Rule 1 of :mod:`~wheelrail_mj.profiles.readers`: each parser turns a file into
:class:`RawPoints` (metres, the file's own orientation) and, for SIMPACK and MiniProf, the
header keys; a line that is neither header, comment nor a pair of numbers is an error naming the
line. Files are read as UTF-8 with an optional byte-order mark (``utf-8-sig``: a BOM before the
first data line would otherwise make it look like a header and lose the point).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .types import ProfileError

MM = 1e-3
# SIMPACK units.len.f: user length units per metre. A factor that is none of these is a typo.
SIMPACK_UNIT_FACTORS = {"m": 1.0, "dm": 10.0, "cm": 100.0, "mm": 1000.0, "um": 1e6,
                        "in": 1.0 / 0.0254, "ft": 1.0 / 0.3048}
UNIT_FACTOR_RTOL = 1e-6  # the factors are written to at least 7 digits


@dataclass(frozen=True)
class RawPoints:
    """Points of a profile file in metres, package orientation not yet checked."""

    x: np.ndarray  # (n,) lateral [m]
    z: np.ndarray  # (n,) vertical [m]
    lines: np.ndarray  # (n,) 1-based line numbers in the file
    path: Path
    unit_flag: str  # how the unit was set, named in unit errors
    notes: tuple[str, ...] = ()  # header remarks used later (e.g. "inclined")


def file_error(path: Path, msg: str) -> ProfileError:
    """A :class:`ProfileError` whose message starts with the file."""
    return ProfileError(f"{path}: {msg}")


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_PAIR_SPLIT = re.compile(r"[,;\s]+")


def _numbers(text: str) -> list[float] | None:
    parts = [p for p in _PAIR_SPLIT.split(text.strip()) if p]
    try:
        return [float(p) for p in parts]
    except ValueError:
        return None


# --------------------------------------------------------------------------------------------
# Parsers


def parse_csv(path: Path) -> RawPoints:
    """Two columns ``lateral, vertical``; header allowed; unit from the header or the extent."""
    text = path.read_text(encoding="utf-8-sig", errors="replace").splitlines()
    xs, zs, ln = [], [], []
    unit = None
    header_seen = False
    for i, line in enumerate(text, start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            if s.startswith("#") and unit is None:
                unit = _unit_in(s)
            continue
        nums = _numbers(s)
        if nums is None or len(nums) < 2:
            if not xs and not header_seen:
                header_seen = True
                unit = _unit_in(s) or unit
                continue
            raise file_error(
                path,
                f"line {i}: {line!r} is not two numbers (lateral, vertical); fix or delete the "
                "line (only one header line is allowed, before the data)",
            )
        if len(nums) > 2:
            raise file_error(
                path, f"line {i}: {len(nums)} columns; a profile CSV has two (lateral, vertical)"
            )
        xs.append(nums[0])
        zs.append(nums[1])
        ln.append(i)
    if not xs:
        raise file_error(path, "no data lines: expected two numeric columns (lateral, vertical)")
    x = np.array(xs)
    z = np.array(zs)
    if unit is None:
        ext = np.nanmax(x) - np.nanmin(x) if np.isfinite(x).any() else 0.0
        unit = "mm" if ext > 1.0 else "m"
        flag = f"unit inferred from the extent ({unit}); state it in the header, e.g. 's_mm,F_mm'"
    else:
        flag = f"unit '{unit}' from the header"
    f = MM if unit == "mm" else 1.0
    return RawPoints(x * f, z * f, np.array(ln), path, flag)


def _unit_in(header: str) -> str | None:
    h = header.lower()
    if re.search(r"(?<![a-z])mm(?![a-z])|\[mm\]|_mm\b", h):
        return "mm"
    if re.search(r"\[m\]|_m\b|\(m\)|(?<![a-z])m(?![a-z])", h):
        return "m"
    return None


def parse_simpack(path: Path) -> tuple[RawPoints, dict[str, str]]:
    """SIMPACK ``.prw``/``.prr``: header keys and points, in metres, mirror flags applied."""
    lines = path.read_text(encoding="utf-8-sig", errors="replace").splitlines()
    keys: dict[str, str] = {}
    xs, zs, ln = [], [], []
    in_points = False
    in_header = False
    for i, line in enumerate(lines, start=1):
        body = line.split("!", 1)[0].strip()
        if not body:
            continue
        low = body.lower()
        if low == "point.begin":
            in_points = True
            continue
        if low == "point.end":
            in_points = False
            continue
        if low in ("header.begin", "header.end"):
            in_header = low == "header.begin"
            keys["header"] = "present"
            continue
        if in_points:
            nums = _numbers(body)
            if nums is None or len(nums) not in (2, 3):
                raise file_error(
                    path,
                    f"line {i}: {line.strip()!r} inside point.begin/point.end is not 'y z' or "
                    "'y z weight'; fix the numbers or comment the line out with '!'",
                )
            xs.append(nums[0])
            zs.append(nums[1])
            ln.append(i)
        elif "=" in body:
            k, v = body.split("=", 1)
            # Keys of the header block are kept as 'header.<key>': its 'type' (0 rail, 1 wheel)
            # is the profile kind, the spline block's 'type' is the original data file's type.
            k = ("header." if in_header else "") + k.strip().lower()
            keys.setdefault(k, v.strip().strip("'"))
    if not xs:
        raise file_error(path, "no points between 'point.begin' and 'point.end'")
    try:
        factor = float(keys.get("units.len.f", "1"))
    except ValueError:
        raise file_error(path, f"units.len.f = {keys['units.len.f']!r} is not a number") from None
    if not (math.isfinite(factor) and factor > 0):
        raise file_error(path, f"units.len.f = {factor!r} must be positive (1000 for millimetres)")
    if not any(abs(factor / f - 1.0) < UNIT_FACTOR_RTOL for f in SIMPACK_UNIT_FACTORS.values()):
        known = ", ".join(f"{v:g} ({k})" for k, v in SIMPACK_UNIT_FACTORS.items())
        raise file_error(
            path,
            f"units.len.f = {factor:g} is not a length unit: it is the number of user length "
            f"units per metre, one of {known}; set the factor of the unit the points are in",
        )
    x = np.array(xs) / factor
    z = np.array(zs) / factor
    if keys.get("mirror.y", "0").strip() == "1":
        x = -x
    if keys.get("mirror.z", "0").strip() == "1":
        z = -z
    notes = []
    comment = keys.get("comment", "").lower()
    if re.search(r"cant|inclin|tilt", comment):
        notes.append("inclined")
    flag = f"units.len.f = {factor:g} (user length units per metre)"
    return RawPoints(x, z, np.array(ln), path, flag, tuple(notes)), keys


def parse_miniprof(path: Path) -> tuple[RawPoints, dict[str, str]]:
    """MiniProf ``.whl``/``.ban``: ``key=value`` header, then ``X Y`` [mm] after ``ColumnDef``."""
    lines = path.read_text(encoding="utf-8-sig", errors="replace").splitlines()
    keys: dict[str, str] = {}
    xs, zs, ln = [], [], []
    in_points = False
    for i, line in enumerate(lines, start=1):
        s = line.strip()
        if not s:
            continue
        if not in_points:
            if "=" in s:
                k, v = s.split("=", 1)
                keys[k.strip().lower()] = v.strip()
                if k.strip().lower() == "columndef":
                    cols = [c.strip().upper() for c in v.split(",")]
                    if cols[:2] != ["X", "Y"]:
                        raise file_error(
                            path,
                            f"line {i}: ColumnDef={v.strip()} is not supported; "
                            "the reader expects ColumnDef=X,Y",
                        )
                    in_points = True
                continue
            raise file_error(
                path,
                f"line {i}: {s!r} is neither 'key=value' nor data; MiniProf points "
                "must follow a 'ColumnDef=X,Y' line",
            )
        nums = _numbers(s.lstrip('"'))
        if nums is None or len(nums) < 2:
            raise file_error(path, f"line {i}: {s!r} is not an 'X Y' pair; fix or delete the line")
        xs.append(nums[0])
        zs.append(nums[1])
        ln.append(i)
    if not xs:
        raise file_error(path, "no points after 'ColumnDef=X,Y'")
    x = np.array(xs) * MM
    z = np.array(zs) * MM
    notes = []
    tilt = keys.get("tilt", "").strip()
    if tilt and _numbers(tilt) and abs(_numbers(tilt)[0]) > 0:
        notes.append("inclined")
    flag = "MiniProf files are in millimetres (no unit flag)"
    return RawPoints(x, z, np.array(ln), path, flag, tuple(notes)), keys
