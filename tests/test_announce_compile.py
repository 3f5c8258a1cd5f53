"""Issue 7: the first run on a fresh install says what it compiles (kernels.announce_compile)."""

from __future__ import annotations

import os

from wheelrail_mj import kernels


def test_announces_cold_caches_once_per_kind(tmp_path, capsys, monkeypatch):
    """A module without a numba index file newer than its source is cold: one line per kind
    and process; a module whose index is newer is warm: nothing."""
    monkeypatch.setattr(kernels, "_announced", set())
    cold = tmp_path / "cold_mod.py"
    cold.write_text("x = 1\n")
    warm = tmp_path / "warm_mod.py"
    warm.write_text("x = 1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    idx = cache / "warm_mod.f-1.py311.nbi"
    idx.write_text("")
    t = warm.stat().st_mtime + 10
    os.utime(idx, (t, t))
    kernels.announce_compile(str(warm), "warm kind", 5)
    assert capsys.readouterr().err == ""
    kernels.announce_compile([str(warm), str(cold)], "solver kernels", 25)
    kernels.announce_compile([str(cold)], "solver kernels", 25)  # once per kind
    kernels.announce_compile(str(cold), "contact kernels", 15)
    err = capsys.readouterr().err.splitlines()
    assert err == ["wheelrail_mj: compiling solver kernels (first run only, ~25 s)",
                   "wheelrail_mj: compiling contact kernels (first run only, ~15 s)"]
