"""Which evaluator runs: compiled numba kernels when numba is importable (extra ``fast``), else numpy.

``FRAMEKIN_BACKEND=numpy`` forces the numpy path (the fallback and the cross-check of the kernels).
"""

from __future__ import annotations

import functools
import os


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
