"""Small timing helpers shared by the benchmarks."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

# Rounds of the batched rows (each 0.15 s apart): this machine's speed drops by up to half for
# stretches of several rounds, so a handful of ~10 ms rounds could all fall in one (the batched
# Jacobian at N = 1e5 takes ~7 ms). The rows compared with them take the same number.
ROUNDS = 10
J_ROUNDS = 15


def median_us(fn: Callable[[], object], repeat: int = 2000, rounds: int = 5) -> float:
    """Wall time of one call in microseconds: the median of each of ``rounds`` rounds of
    ``repeat / rounds`` calls (each call timed on its own), and the lowest of those medians.

    This machine's speed switches between two levels for a second or so at a time (a plain
    ``np.empty((4, 4))`` takes 0.22 or 0.44 µs); rounds 0.15 s apart and the lowest round
    median compare libraries at the same level.
    """
    return median_us_interleaved([fn], repeat, rounds)[0]


def median_us_interleaved(fns: list[Callable[[], object]], repeat: int = 2000, rounds: int = 10) -> list[float]:
    """:func:`median_us` of each of ``fns``, their rounds taken in turn (a round of the first, of
    the second, ..., 0.15 s, again): the lowest round medians of two functions then come from
    the same speed phases, so their ratio holds where separate measurements move by 2×."""
    for fn in fns:
        fn()
    per = max(1, repeat // rounds)
    ts = np.empty(per)
    best = [float("inf")] * len(fns)
    for k in range(rounds):
        if k:
            time.sleep(0.15)
        for j, fn in enumerate(fns):
            for i in range(per):
                s = time.perf_counter()
                fn()
                ts[i] = time.perf_counter() - s
            best[j] = min(best[j], float(np.median(ts)))
    return [b * 1e6 for b in best]


def best_s(fn: Callable[[], object], repeat: int = 3) -> float:
    """Best of ``repeat`` wall times in seconds (for long batched calls), 0.15 s apart (see
    :func:`median_us`)."""
    return best_interleaved([fn], repeat)[0]


def best_interleaved(fns: list[Callable[[], object]], rounds: int = 3) -> list[float]:
    """Best wall time in seconds of each of ``fns``, run in turn in each of ``rounds`` rounds 0.15 s
    apart: a ratio of two of them compares the machine at the same speed (see :func:`median_us`)."""
    for fn in fns:
        fn()
    best = [float("inf")] * len(fns)
    for k in range(rounds):
        if k:
            time.sleep(0.15)
        for i, fn in enumerate(fns):
            s = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - s)
    return best


def warm_allocator(n: int, rounds: int = 3) -> None:
    """Allocate and fill an ``(n, 4, 4)`` array a few times before timing batched calls.

    A process's first large allocations stall in the kernel (here: about 5 M configurations/s for
    the first allocate-and-fill of 128 MB, 45 M/s from the second on: transparent huge pages being
    found or compacted), whichever code makes them; without this the first row timed pays for it.
    """
    for _ in range(rounds):
        np.empty((n, 4, 4)).fill(0.0)


def write_floors(
    n: int, fill_with: Callable[[np.ndarray], object], repeat: int = 3, fresh: bool = True
) -> tuple[float, float, float]:
    """Seconds to fill an existing ``(n, 4, 4)`` array and for ``fill_with(out)`` to fill the same
    array (their rounds interleaved), and, with ``fresh``, to allocate a new one and fill it (what
    a call without ``out=`` must pay: the first touch of every page; NaN otherwise).

    Callers take 15 rounds at N = 1e6 (about 0.5 s): this machine's speed drops by up to half for
    stretches, which slows the arithmetic-bound FK and not the memset. With 5 rounds all of them
    once fell in one such stretch (0.29x, where 20 s of interleaved pairs a few minutes later gave
    0.45-0.55x most of the time)."""
    out = np.empty((n, 4, 4))
    out.fill(0.0)
    fill, ours = best_interleaved([lambda: out.fill(1.0), lambda: fill_with(out)], repeat)
    new = best_s(lambda: np.empty((n, 4, 4)).fill(1.0), repeat) if fresh else float("nan")
    return fill, ours, new


def floor_windows(n: int, fill_with: Callable[[np.ndarray], object], seconds: float = 20.0) -> list[float]:
    """Ratios to the write floor (best fill / best ``fill_with(out)``) over consecutive windows of 15
    back-to-back pairs for ``seconds``: how the ratio holds over time. On this machine the slow
    stretches are the second vCPU being taken away (FK, on two threads, then runs at one thread's
    speed; ``fill`` is one thread anyway), and they come when the process idles between calls."""
    out = np.empty((n, 4, 4))
    out.fill(0.0)
    pairs: list[tuple[float, float]] = []
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        t0 = time.perf_counter()
        out.fill(1.0)
        t1 = time.perf_counter()
        fill_with(out)
        pairs.append((t1 - t0, time.perf_counter() - t1))
    return [
        min(f for f, _ in w) / min(k for _, k in w) for w in (pairs[i : i + 15] for i in range(0, len(pairs) - 14, 15))
    ]


def print_floor_windows(n: int, fill_with: Callable[[np.ndarray], object]) -> None:
    """Print :func:`floor_windows` over 20 s: min / median / max and the share of windows at 0.4 or more."""
    w = np.array(floor_windows(n, fill_with))
    print(
        f"  over 20 s back to back ({len(w)} windows of 15 pairs): the write-floor ratio "
        f"{w.min():.2f} / {np.median(w):.2f} / {w.max():.2f} (min / median / max), "
        f"{np.mean(w >= 0.4):.0%} of windows >= 0.4"
    )


def phase_us() -> float:
    """This machine's current speed, as the µs of ``sum(range(100))`` (best of 5 × 20,000): about
    0.75 in its fast phases and up to 1.5 in its slow ones, in which arithmetic-bound kernels slow
    down and memory-bound ones (``fill``) do not. Printed beside the ratios to the write floor."""
    import timeit

    return min(timeit.repeat("sum(range(100))", number=20_000, repeat=5)) / 20_000 * 1e6


def row(name: str, *cells: str) -> None:
    print(f"  {name:<44}" + "".join(f"{c:>16}" for c in cells), flush=True)


def optional(module: str):
    """Import a competitor, or return None (the row then says so)."""
    try:
        return __import__(module, fromlist=["_"])
    except Exception:  # a broken competitor install must not stop the benchmark
        return None
