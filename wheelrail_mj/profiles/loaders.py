"""``load_wheel_profile`` / ``load_rail_profile``: a built-in name or a profile file."""

from __future__ import annotations

from pathlib import Path

from .builtin import BUILTIN_RAILS, BUILTIN_WHEELS, builtin_wheel, example_file
from .types import ProfileError, RailProfile, WheelProfile
from .uic60 import uic60

WHEEL_SUFFIXES = (".csv", ".prw", ".whl", ".txt")
RAIL_SUFFIXES = (".csv", ".prr", ".ban", ".txt")
ANALYTIC_RAILS = ("UIC60", "60E1")  # the built-in rails that are uic60(), not a shipped file


def _resolve(spec: str | Path, base_dir: str | Path | None, kind: str, builtins) -> Path:
    p = Path(spec)
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    if not p.is_file():
        raise ProfileError(
            f"{kind} profile {str(spec)!r}: neither a built-in name ({', '.join(builtins)}) nor an "
            f"existing file (looked for {p}); check the spelling or the path"
            + (f" (relative to base_dir={str(base_dir)!r})" if base_dir is not None else "")
        )
    return p


def load_wheel_profile(
    spec: str | Path, *, smoothing: float | None = None, base_dir: str | Path | None = None
) -> WheelProfile:
    """A wheel profile from a built-in name or a file.

    Parameters
    ----------
    spec : str or Path
        Built-in name (``"S1002"``, ``"S1002-t31.5"``, ``"cone-1:40"``, ``"cylinder"``; see
        :func:`~wheelrail_mj.profiles.builtin.builtin_wheel`), the shipped measured example
        ``"MBench_S1002"`` (wheelrail_mj/data/profiles/) or a file: ``.csv`` (two columns
        ``s, F``), ``.prw`` (SIMPACK), ``.whl`` (MiniProf).
    smoothing : float, optional
        Standard deviation [m] of the measurement noise; if given, a smoothing spline is fitted
        instead of an interpolating one (see :mod:`~wheelrail_mj.profiles.readers`).
    base_dir : str or Path, optional
        Folder that a relative file path is taken from (e.g. the MJCF file's folder).
    """
    if isinstance(spec, str):
        prof = builtin_wheel(spec)
        if prof is not None:
            if smoothing is not None:
                raise ProfileError(f"wheel profile {spec!r} is built in and exact: drop smoothing")
            return prof
    example = example_file(spec, "wheel") if isinstance(spec, str) else None
    path = example or _resolve(spec, base_dir, "wheel", BUILTIN_WHEELS)
    from .readers import read_wheel_file

    return read_wheel_file(path, smoothing=smoothing)


def load_rail_profile(
    spec: str | Path, *, smoothing: float | None = None, base_dir: str | Path | None = None
) -> RailProfile:
    """A rail profile from a built-in name (``"UIC60"``, ``"60E1"``), a shipped measured example
    (``"MBench_UIC60"``, ``"MBench_UIC60_ban"``: wheelrail_mj/data/profiles/) or a file.

    Files: ``.csv`` (two columns ``y, z``), ``.prr`` (SIMPACK), ``.ban`` (MiniProf). A file whose
    rail is already inclined (the Manchester benchmark rail is inclined 1:40) is rotated back to
    upright and the angle recorded in ``RailProfile.inclination_removed``, so that
    :func:`~wheelrail_mj.profiles.place_rail` applies the track's inclination once.
    """
    if isinstance(spec, str) and spec.strip().upper() in ANALYTIC_RAILS:
        if smoothing is not None:
            raise ProfileError(f"rail profile {spec!r} is built in and exact: drop smoothing")
        return uic60()
    example = example_file(spec, "rail") if isinstance(spec, str) else None
    path = example or _resolve(spec, base_dir, "rail", BUILTIN_RAILS)
    from .readers import read_rail_file

    return read_rail_file(path, smoothing=smoothing)
