"""Small timing helpers shared by the benchmarks."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def median_us(fn: Callable[[], object], repeat: int = 2000) -> float:
    """Median wall time of one call in microseconds (each call timed on its own)."""
    fn()
    ts = np.empty(repeat)
    for i in range(repeat):
        s = time.perf_counter()
        fn()
        ts[i] = time.perf_counter() - s
    return float(np.median(ts) * 1e6)


def best_s(fn: Callable[[], object], repeat: int = 3) -> float:
    """Best of ``repeat`` wall times in seconds (for long batched calls)."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        s = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - s)
    return best


def row(name: str, *cells: str) -> None:
    print(f"  {name:<44}" + "".join(f"{c:>16}" for c in cells), flush=True)


def optional(module: str):
    """Import a competitor, or return None (the row then says so)."""
    try:
        return __import__(module, fromlist=["_"])
    except Exception:  # a broken competitor install must not stop the benchmark
        return None
