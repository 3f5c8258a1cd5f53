"""The one optional-numba decorator of the compiled per-step helpers (track, solver rows, solves).

numba is a dependency, but the package keeps working without it: :data:`AVAILABLE` is False and
:func:`jit` returns the plain Python function, so callers take their numpy reference paths.
"""

from __future__ import annotations

try:
    import numba as _nb
except ImportError:  # pragma: no cover - installs without numba use the numpy paths
    _nb = None

AVAILABLE = _nb is not None


def jit(fn):
    """``numba.njit(cache=True, nogil=True)`` when numba is installed, else ``fn`` itself."""
    return fn if _nb is None else _nb.njit(cache=True, nogil=True)(fn)
