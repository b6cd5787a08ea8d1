"""Which evaluator runs: compiled numba kernels when numba is importable (extra ``fast``), else numpy.

``FRAMEKIN_BACKEND=numpy`` forces the numpy path (the fallback and the cross-check of the kernels).
"""

from __future__ import annotations

import functools
import os

import numpy as np


@functools.cache
def use_numba() -> bool:
    """True when the compiled kernels are to be used."""
    if os.environ.get("FRAMEKIN_BACKEND", "").lower() == "numpy":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def kernel_array(a: np.ndarray) -> np.ndarray:
    """``a`` in the one layout the compiled kernels are compiled for: float64, C-contiguous,
    aligned and writeable (a copy only when it is not). numba compiles a specialization of its
    own, seconds on an empty cache, for every other layout it is given (read-only, Fortran order,
    strided), and gains nothing from it; ``np.ascontiguousarray`` keeps a read-only array as it is."""
    if a.dtype == np.float64 and a.flags.carray:
        return a
    return np.array(a, dtype=np.float64, order="C")
