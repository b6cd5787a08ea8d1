"""Loops in a :class:`~frames.buffer.TransformBuffer` over its whole time line.

A frame's parent is a function of time: a static edge holds for every time; a dynamic edge's
sample ``k`` gives the parent over ``[stamp_k, stamp_k+1)``, its newest sample from then on (a
later sample of the same parent only extends it), and before the first sample it has none. A new
sample of ``child`` under ``parent`` sets the parent over intervals of time; it closes a loop
when, at some time in one of them, ``child`` is an ancestor of ``parent``. The walk goes up from
``parent`` carrying the interval where the way so far holds, narrowing it at every edge.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterator

from frames.time_cache import EdgeCache

__all__ = ["new_intervals", "loop_time"]

Interval = tuple[float, float]


def new_intervals(stamps: list[float], new: list[float]) -> list[Interval]:
    """Where the parent of an edge with samples at sorted ``stamps`` becomes that of the samples
    added at sorted ``new``: each new stamp holds until the next stored one (merged, sorted)."""
    out: list[Interval] = []
    for s in new:
        k = bisect.bisect_right(stamps, s)
        if k and stamps[k - 1] == s:
            continue  # a repeated stamp is ignored when stored: it changes nothing
        end = stamps[k] if k < len(stamps) else math.inf
        if out and s <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], end))
        else:
            out.append((s, end))
    return out


def _segments(cache: EdgeCache, a: float, b: float) -> Iterator[tuple[int, float, float]]:
    """``(parent, start, end)`` of the edge's parent over ``[a, b)``, runs of one parent merged."""
    st, parents = cache.stamps, cache.parents
    if not st:
        return
    if len(cache.parent_ids) == 1:
        lo = max(a, st[0])
        if lo < b:
            yield parents[0], lo, b
        return
    k = max(0, bisect.bisect_right(st, a) - 1)
    while k < len(st) and st[k] < b:
        p, start = parents[k], st[k]
        j = k + 1
        while j < len(st) and parents[j] == p:
            j += 1
        end = st[j] if j < len(st) else math.inf
        lo, hi = max(a, start), min(b, end)
        if lo < hi:
            yield p, lo, hi
        k = j


def loop_time(
    static: dict[int, tuple[int, tuple]],
    dynamic: dict[int, EdgeCache],
    child: int,
    parent: int,
    intervals: list[Interval],
) -> float | None:
    """The earliest time at which ``child`` would be its own ancestor with ``parent`` as its parent
    over ``intervals`` (``-inf``: at every time); None when it never would."""
    todo = [(parent, a, b) for a, b in intervals]
    seen: dict[int, list[Interval]] = {}
    first: float | None = None
    while todo:
        f, a, b = todo.pop()
        if f == child:
            first = a if first is None else min(first, a)
            continue
        done = seen.setdefault(f, [])
        if any(x <= a and b <= y for x, y in done):
            continue  # this stretch of this frame was walked already
        done.append((a, b))
        s = static.get(f)
        if s is not None:
            todo.append((s[0], a, b))
            continue
        c = dynamic.get(f)
        if c is not None:
            todo.extend(_segments(c, a, b))
    return first
