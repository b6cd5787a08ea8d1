"""Questions about a ROS bag answered in memory independent of its length (``framekin echo``,
``framekin view-frames``): the bag is streamed (:func:`frames.rosbag.iter_transforms`) and each
edge keeps only what the answer needs.

- :func:`bag_edges`: one record per edge, as :meth:`TransformBuffer.edges` gives them (sample
  count, first and last stamp, rate, parents).
- :func:`buffer_near`: a :class:`TransformBuffer` holding, per edge, its first and last samples
  and the two around one time: lookups at that time, and their extrapolation errors, are those of
  the whole bag. With ``time=None`` a first pass finds the latest common time of two frames.
- :func:`follow`: the transform at every ``1/rate`` s of bag time, as tf2_echo prints it from a
  live buffer: the messages fill a buffer that keeps 10 s, and each time is answered once the
  bag has gone a second past it (so every edge that publishes at 1 Hz or faster has data beyond it).
- :func:`bag_start`: the earliest stamp of the bag's time-stamped transforms.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from frames.rosbag import iter_transforms, pose_of
from frames.stamps import ns_to_seconds

__all__ = ["bag_edges", "bag_start", "buffer_near", "follow"]


def bag_edges(path: Any) -> list[dict]:
    """One record per edge of the bag (keys as :meth:`TransformBuffer.edges`), streamed.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    list of dict
    """
    static: dict[str, str] = {}
    seen: dict[str, dict] = {}
    for is_static, parent, child, ns, _ in iter_transforms(path):
        if is_static:
            static[child] = parent
            continue
        e = seen.get(child)
        if e is None:
            seen[child] = {"parents": {parent}, "samples": 1, "first": ns, "last": ns, "parent": parent}
            continue
        e["parents"].add(parent)
        e["samples"] += 1
        e["first"] = min(e["first"], ns)
        if ns >= e["last"]:
            e["last"], e["parent"] = ns, parent
    out: list[dict] = [
        {"child": c, "parent": p, "static": True, "samples": 1, "first": None, "last": None, "rate": None}
        for c, p in static.items()
    ]
    for c, e in seen.items():
        first, last = ns_to_seconds(e["first"]), ns_to_seconds(e["last"])
        span = last - first
        out.append(
            {
                "child": c,
                "parent": e["parent"],
                "parents": sorted(e["parents"]),
                "static": False,
                "samples": e["samples"],
                "first": first,
                "last": last,
                "rate": (e["samples"] - 1) / span if span > 0 else None,
            }
        )
    return out


def _keep(path: Any, time_ns: int | None):
    """Per child: the samples to keep (``ns -> (parent, transform)``); the statics (the last of each)."""
    kept: dict[str, dict[int, tuple[str, Any]]] = {}
    marks: dict[str, list] = {}  # child -> [first, last, ≤ t, > t, < t] as (ns, parent, tr) or None
    static: dict[str, tuple[str, int, Any]] = {}
    for is_static, parent, child, ns, tr in iter_transforms(path):
        if is_static:
            static[child] = (parent, ns, tr)
            continue
        m = marks.get(child)
        s = (ns, parent, tr)
        if m is None:
            marks[child] = [s, s, None, None, None]
            m = marks[child]
        else:
            if ns < m[0][0]:  # strict: of repeated stamps the first in the bag counts, as in read_bag
                m[0] = s
            if ns > m[1][0]:
                m[1] = s
        if time_ns is not None:  # (float lookups and nanoseconds may differ by one neighbour: both kept)
            if ns <= time_ns and (m[2] is None or ns > m[2][0]):
                m[2] = s
            if ns > time_ns and (m[3] is None or ns < m[3][0]):
                m[3] = s
            if ns < time_ns and (m[4] is None or ns > m[4][0]):
                m[4] = s
    for child, m in marks.items():
        kept[child] = {x[0]: (x[1], x[2]) for x in reversed(m) if x is not None}
    return kept, static


def buffer_near(path: Any, time: float | None = None, target: str | None = None, source: str | None = None):
    """``(buffer, time)``: a TransformBuffer of the bag's statics and, per edge, the samples that
    answer lookups at ``time`` (seconds) exactly as the whole bag would. ``time=None``: the latest
    common time of ``target`` and ``source`` (a first pass over the bag finds it).

    Memory: a few samples per edge, whatever the bag's length.

    Parameters
    ----------
    path : str or path-like
    time : float, optional
    target, source : str, optional
        Needed with ``time=None``.

    Returns
    -------
    buffer : TransformBuffer
    time : float
    """
    from frames.buffer import TransformBuffer
    from frames.stamps import check_time, seconds_to_ns

    if time is None:
        if target is None or source is None:
            raise ValueError("buffer_near with time=None needs target and source")
        ends = _build(TransformBuffer, *_keep(path, None))
        time = ends.latest_common_time(target, source)
    t = check_time(time, "lookup time")
    return _build(TransformBuffer, *_keep(path, seconds_to_ns(t))), t


def _build(cls, kept: dict, static: dict):
    b = cls(cache_time=None)
    for child, (parent, ns, tr) in static.items():
        b.set_static(parent, child, pose_of(tr), stamp_ns=ns)
    for child, samples in kept.items():
        by_parent: dict[str, list[tuple[int, Any]]] = {}
        for ns, (parent, tr) in samples.items():
            by_parent.setdefault(parent, []).append((ns, tr))
        for parent, rows in by_parent.items():
            Ts = np.array([pose_of(tr) for _, tr in rows])
            b.set_transform(parent, child, Ts, stamp_ns=np.array([ns for ns, _ in rows], dtype=np.int64))
    return b


def bag_start(path: Any) -> float:
    """The earliest stamp (s) of the bag's ``/tf`` transforms (0.0 for a bag of statics only), streamed.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    float
    """
    first = min((ns for is_static, _, _, ns, _ in iter_transforms(path) if not is_static), default=0)
    return ns_to_seconds(first)


_FOLLOW_LAG = 1.0  # s of bag time past a print time before it is answered


def follow(path: Any, target: str, source: str, rate: float = 1.0, start: float | None = None):
    """``(time, T_target_source)`` every ``1/rate`` s of bag time from ``start`` (default: the first
    time both frames are connected) to the end of the bag; memory bounded by a 10 s buffer.

    A time whose lookup fails (an edge with no data yet, a gap) is skipped, as tf2_echo waits.

    Parameters
    ----------
    path : str or path-like
    target, source : str
    rate : float
        Prints per second of bag time.
    start : float, optional

    Yields
    ------
    time : float
    T : ndarray, shape (4, 4)
    """
    from frames.buffer import TransformBuffer
    from frames.errors import FrameError

    b = TransformBuffer(cache_time=10.0)
    step = 1.0 / rate
    nxt = start
    newest = None

    def due(until: float):
        nonlocal nxt
        while nxt is not None and nxt <= until:
            try:
                T = b.lookup(target, source, nxt)
            except FrameError:
                T = None
            if T is not None:
                yield nxt, T
            nxt += step

    for is_static, parent, child, ns, tr in iter_transforms(path):
        if is_static:
            b.set_static(parent, child, pose_of(tr), stamp_ns=ns)
            continue
        b.set_transform(parent, child, pose_of(tr), stamp_ns=ns)
        t = ns_to_seconds(ns)
        newest = t if newest is None else max(newest, t)
        if nxt is None:
            try:
                nxt = b.latest_common_time(target, source)
            except FrameError:
                continue
        yield from due(newest - _FOLLOW_LAG)
    if newest is not None:
        yield from due(newest)  # the bag's end: what its data still answer
