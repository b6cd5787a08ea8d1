"""Run a compiled kernel (numba, ``nogil=True``) on slices of a batch in a few threads.

Threads over numba's own ``parallel=True`` because the parallel kernels take seconds more to
compile on first use, and a kernel that releases the GIL runs as fast on a thread.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

_POOL: list[ThreadPoolExecutor] = []


def workers() -> int:
    """Threads to use: the cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def split_run(kernel: Callable, n: int, args: Callable[[int, int], tuple], align: int = 256) -> list[tuple[int, Any]]:
    """``kernel(*args(s, e))`` for consecutive slices ``[s, e)`` of ``range(n)``, one per thread;
    returns ``(s, result)`` for each slice, in order."""
    k = min(workers(), max(1, n // align))
    if k == 1:
        return [(0, kernel(*args(0, n)))]
    if not _POOL:
        _POOL.append(ThreadPoolExecutor(max_workers=workers(), thread_name_prefix="framekin-kernel"))
    cuts = [min(n, (n * i // k) // align * align) for i in range(k)] + [n]
    futures = [(s, _POOL[0].submit(kernel, *args(s, e))) for s, e in zip(cuts[:-1], cuts[1:]) if e > s]
    return [(s, f.result()) for s, f in futures]
