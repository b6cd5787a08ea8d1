"""The one backend facade: which evaluator runs, the compiled core or numpy.

The compiled core is the extension ``frames._core`` (C++17, ``core/`` in the source tree), built
ahead of time when the package is installed: no process compiles or loads a JIT. Where it is
absent (a source checkout that was not installed) or ``FRAMEKIN_BACKEND=numpy`` is set, the numpy
path serves; it is also the independent check of the core (the two agree within 1e-15).

An internal module shared by the packages (documented here so that no package imports another's
private names); users read :func:`name` to see which backend runs.
"""

from __future__ import annotations

import contextlib
import functools
import os
from collections.abc import Iterator
from types import ModuleType

import numpy as np

__all__ = ["core", "use_compiled", "numpy_backend", "kernel_array", "name", "threads"]

_FORCED = [False]  # numpy_backend() in force


@functools.cache
def _loaded() -> ModuleType | None:
    if os.environ.get("FRAMEKIN_BACKEND", "").lower() == "numpy":
        return None
    try:
        from frames import _core
    except ImportError:
        return None
    return _core


def core() -> ModuleType | None:
    """The compiled core's module, or None where it is not to be used (absent,
    ``FRAMEKIN_BACKEND=numpy``, or inside :func:`numpy_backend`)."""
    return None if _FORCED[0] else _loaded()


@contextlib.contextmanager
def numpy_backend() -> Iterator[None]:
    """Run the block on the numpy path (as ``FRAMEKIN_BACKEND=numpy`` does for a whole process):
    for comparing the two backends in one process. Not thread-safe: for tests and benchmarks."""
    before = _FORCED[0]
    _FORCED[0] = True
    try:
        yield
    finally:
        _FORCED[0] = before


def use_compiled() -> bool:
    """True when the compiled core runs."""
    return core() is not None


def name() -> str:
    """``"compiled (avx2)"``, ``"compiled (base)"`` or ``"numpy"``: the backend that runs."""
    c = core()
    return "numpy" if c is None else f"compiled ({c.isa()})"


@functools.cache
def threads() -> int:
    """Threads the compiled core may use for a large batch: the cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def kernel_array(a: np.ndarray) -> np.ndarray:
    """``a`` in the one layout the compiled core takes: float64, C-contiguous, aligned (a copy only
    when it is not). Inputs only: an output of another layout is refused by its caller.

    Parameters
    ----------
    a : ndarray
        Acceleration (rad/s² in joint space, m/s² for the tool).

    Returns
    -------
    ndarray
    """
    if type(a) is np.ndarray and a.dtype == np.float64 and a.flags.c_contiguous and a.flags.aligned:
        return a  # (a subclass is copied into a plain array: numpy's C API path takes those only)
    return np.array(a, dtype=np.float64, order="C")
