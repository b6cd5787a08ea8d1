"""Which evaluator runs: compiled numba kernels when numba is importable (extra ``fast``), else numpy.

``FRAMEKIN_BACKEND=numpy`` forces the numpy path (the fallback and the cross-check of the kernels).
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import numpy as np


@functools.cache
def use_numba() -> bool:
    """True when the compiled kernels are to be used: numba importable, ``FRAMEKIN_BACKEND`` not
    ``numpy`` and ``NUMBA_DISABLE_JIT`` not set."""
    if os.environ.get("FRAMEKIN_BACKEND", "").lower() == "numpy":
        return False
    try:
        import numba
    except ImportError:
        return False
    # NUMBA_DISABLE_JIT (for debugging one's own kernels) would run framekin's as Python, and its
    # IR-emitting intrinsics cannot run as Python at all: the numpy path serves instead
    return not getattr(numba.config, "DISABLE_JIT", False)  # set from the environment at import


def kernel_array(a: np.ndarray) -> np.ndarray:
    """``a`` in the one layout the compiled kernels are compiled for: float64, C-contiguous,
    aligned and writeable (a copy only when it is not). numba compiles a specialization of its
    own, seconds on an empty cache, for every other layout it is given (read-only, Fortran order,
    strided), and gains nothing from it; ``np.ascontiguousarray`` keeps a read-only array as it is."""
    if a.dtype == np.float64 and a.flags.carray:
        return a
    return np.array(a, dtype=np.float64, order="C")


@functools.cache
def _digest(paths: tuple[Path, ...]) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(p.read_bytes())
    return h.hexdigest()


def key_caches_on_sources(namespace: dict, package: str, *extra: str) -> None:
    """Make numba's disk cache of every cached kernel defined in the module ``namespace`` (its
    ``globals()``) hold only for the present sources of the package's private modules (``_*.py``
    in the directory of the file ``package``) and of ``extra`` files there, as well as its own file.

    numba checks a cached kernel against its own source file alone, so editing a kernel it calls
    or inlines from another file (or the IR emitted by an intrinsic) left the old machine code in
    use. Reads a few dozen KiB once per package; where numba's cache is not as expected (another
    numba version, ``NUMBA_DISABLE_JIT``), nothing changes."""
    here = Path(package).parent
    digest = _digest(tuple(sorted(here.glob("_*.py"))) + tuple(here / x for x in extra))
    for obj in list(namespace.values()):
        cache_file = getattr(getattr(obj, "_cache", None), "_cache_file", None)
        own = getattr(getattr(obj, "py_func", None), "__module__", None) == namespace["__name__"]
        if own and cache_file is not None and hasattr(cache_file, "_source_stamp"):
            cache_file._source_stamp = (cache_file._source_stamp, digest)
