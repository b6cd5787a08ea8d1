"""TransformBuffer: frames that move in time, looked up with tf2's semantics, without ROS.

Every child frame has one edge to a parent: static (:meth:`TransformBuffer.set_static`)
or a time series of samples (:meth:`TransformBuffer.set_transform`, see
:mod:`frames.time_cache`). ``lookup(target, source, time)`` is tf2's
``lookupTransform``: ``T_target_source`` at ``time``, where ``time=None`` is the
latest time at which every dynamic edge of the path has data (static edges do not
limit it). An array of times gives ``(..., 4, 4)`` in one call: the path is walked
once for all of them (split only where an edge changes parent or runs out of data
inside the requested times).

Stamps are float seconds kept beside integer nanoseconds (:mod:`frames.stamps`: the conversion
rule, the range), so a bag's stamps come back from :meth:`TransformBuffer.to_bag` exactly.
Every insert is checked for loops over the whole time line (:mod:`frames._buffer_cycles`).

One lock guards the buffer; a condition variable wakes :meth:`wait_for` when data
arrives. Any number of reader and writer threads may share a buffer. A batched lookup holds the
lock only to copy what it needs (the compiled core then works on the copy) or, on the numpy
path, for one chunk of times at a time, so writers and :meth:`wait_for` never wait long.
"""

from __future__ import annotations

import bisect
import difflib
import math
import threading
import time as _time
from typing import Any

import numpy as np

from frames._buffer_cycles import loop_time, new_intervals
from frames._buffer_walk import BufferWalk, _matrices, _matrix, _Stop
from frames.backend import use_compiled
from frames.checks import check_rigid
from frames.errors import (
    ConnectivityError,
    CycleError,
    ExtrapolationError,
    FrameError,
    InvalidTimeError,
    InvalidTransformError,
    LookupTimeoutError,
    UnknownFrameError,
)
from frames.rotations import _matrix_to_quat, _quat_one
from frames.stamps import (
    MAX_SECONDS,
    check_ns,
    check_time,
    check_times,
    ns_to_seconds_array,
    seconds_to_ns,
    seconds_to_ns_array,
)
from frames.time_cache import EdgeCache, sample_batch

__all__ = ["TransformBuffer"]

_CHUNK = 2048  # times per walk of a batched lookup: ~16 KiB per temporary column


def _one_sample(T: Any, stamp: Any) -> tuple[float, tuple] | None:
    """``(stamp, pose tuple)`` when ``T`` is one valid rigid 4×4 and ``stamp`` one finite number, else None
    (the general, batched path then checks everything and says what is wrong)."""
    if (
        not isinstance(stamp, (float, int))
        or isinstance(stamp, bool)
        or not isinstance(T, np.ndarray)
        or T.shape != (4, 4)
        or T.dtype != np.float64
    ):
        return None
    try:
        t = float(stamp)
    except OverflowError:  # 10**400: the general path names it
        return None
    (a, b, c, x), (d, e, f, y), (g, h, i, z), last = T.tolist()
    if last != [0.0, 0.0, 0.0, 1.0] or not math.isfinite(t + x + y + z) or abs(t) > MAX_SECONDS:
        return None
    q = _quat_one(a, b, c, d, e, f, g, h, i)  # None: not a rotation (the general path says why)
    if q is None:
        return None
    return t, (x, y, z, *q)


class TransformBuffer(BufferWalk):
    """Time-stamped frames with tf2's lookup semantics.

    Parameters
    ----------
    cache_time : float or None
        Seconds of history kept behind each edge's newest sample (tf2's cache time,
        10 s by default). ``None`` keeps everything.
    """

    def __init__(self, cache_time: float | None = 10.0) -> None:
        if cache_time is not None and not (
            isinstance(cache_time, (int, float))
            and not isinstance(cache_time, bool)
            and 0 < cache_time <= 2 * MAX_SECONDS  # the span of every stamp there can be
        ):
            raise FrameError(f"cache_time must be a positive number of seconds or None, got {cache_time!r}")
        self.cache_time = None if cache_time is None else float(cache_time)
        self._ids: dict[str, int] = {}
        self._names: list[str] = []
        self._static: dict[int, tuple[int, tuple]] = {}  # child -> (parent, pose)
        self._static_ns: dict[int, int] = {}  # child -> the static edge's stamp (a bag's /tf_static)
        self._dynamic: dict[int, EdgeCache] = {}
        self._ever_parents: dict[int, set[int]] = {}
        self._lock = threading.RLock()
        self._changed = threading.Condition(self._lock)
        self._robots: dict[int, Any] = {}
        self._structure = 0  # bumped whenever an edge or a parent is new: cached paths then expire
        self._paths: dict[tuple[int, int], tuple[int, list, list] | None] = {}
        self._kernel_paths: dict[tuple[int, int], list] = {}
        self._data = 0  # bumped by every insert
        self._reach: tuple[int, dict[tuple[int, int], bool]] = (-1, {})  # (structure, (parent, child) -> may loop)

    # ------------------------------------------------------------------ frames
    def _id(self, name: str) -> int:
        i = self._ids.get(name)
        if i is None:
            i = self._ids[name] = len(self._names)
            self._names.append(name)
        return i

    def _known(self, name: str) -> int:
        if not isinstance(name, str):
            raise FrameError(f"frame names are strings, got {name!r}")
        i = self._ids.get(name)
        if i is None:
            close = difflib.get_close_matches(name, self._names, n=3, cutoff=0.5)
            raise UnknownFrameError(name, close or self._names)
        return i

    @property
    def frames(self) -> list[str]:
        """Every frame name the buffer has heard of."""
        with self._lock:
            return list(self._names)

    def __contains__(self, name: object) -> bool:
        return name in self._ids

    def __repr__(self) -> str:
        return (
            f"TransformBuffer(frames={len(self._names)}, static={len(self._static)}, "
            f"dynamic={len(self._dynamic)}, cache_time={self.cache_time})"
        )

    # ----------------------------------------------------------------- writing
    @staticmethod
    def _check_names(parent: str, child: str) -> None:
        for what, n in (("parent", parent), ("child", child)):
            if not isinstance(n, str) or not n:
                raise FrameError(f"{what} frame must be a non-empty string, got {n!r}")
        if parent == child:
            raise CycleError(f"frame {child!r} cannot be its own parent")

    @staticmethod
    def _poses(T: Any, what: str) -> np.ndarray:
        """``(n, 7)`` translations and quaternions of rigid, right-handed ``T (n, 4, 4)``."""
        T = check_rigid(T, what, allow_reflection=False)
        flat = T.reshape(-1, 4, 4)
        return np.concatenate([flat[:, :3, 3], _matrix_to_quat(flat[:, :3, :3])], axis=1)

    def set_transform(self, parent: str, child: str, T: Any, stamp: Any = None, *, stamp_ns: Any = None) -> int:
        """Store ``T_parent_child`` at ``stamp`` (tf2's ``setTransform``).

        Parameters
        ----------
        parent, child : str
        T : array_like, shape (4, 4) or (n, 4, 4)
            Rigid, right-handed poses of ``child`` in ``parent``.
        stamp : float or array_like, shape (n,)
            Seconds; finite, within ±9.2e9 s (:mod:`frames.stamps`).
        stamp_ns : int or array_like of int, shape (n,), optional
            The stamps in integer nanoseconds instead (exact: a bag's ``sec·10⁹ + nanosec``).

        Returns
        -------
        int
            Samples stored (repeated stamps and samples older than the cache are not).

        Raises
        ------
        InvalidTransformError, InvalidTimeError, CycleError, FrameError
            Nothing is stored when any sample is bad.
        """
        self._check_names(parent, child)
        if (stamp is None) == (stamp_ns is None):
            raise InvalidTimeError(f"transform {parent!r} -> {child!r}: give stamp (seconds) or stamp_ns, not both")
        if stamp_ns is None:
            one = _one_sample(T, stamp)
            if one is not None:
                return self._insert_one(parent, child, one[0], one[1])
        v = self._poses(T, f"transform {parent!r} -> {child!r}")
        what = f"stamp of {parent!r} -> {child!r}"
        if stamp_ns is None:
            stamps = check_times(stamp, what).reshape(-1)
            ns = seconds_to_ns_array(stamps)
        else:
            ns = check_ns(stamp_ns, what).reshape(-1)
            stamps = ns_to_seconds_array(ns)
        if len(stamps) != len(v):
            raise InvalidTransformError(f"transform {parent!r} -> {child!r}: {len(v)} poses but {len(stamps)} stamps")
        order = np.argsort(ns, kind="stable")
        batch = sample_batch(stamps[order], ns[order], v[order])  # the plain lists, made unlocked
        with self._changed:
            c, p = self._id(child), self._id(parent)
            if c in self._static:
                raise FrameError(
                    f"frame {child!r} has a static parent {self._names[self._static[c][0]]!r}; "
                    "it cannot also have time-stamped samples"
                )
            self._check_no_cycle(p, c, batch.stamps)
            cache = self._dynamic.get(c)
            if cache is None:
                cache = self._dynamic[c] = EdgeCache(child, self.cache_time)
            first = 0
            if self.cache_time is not None and cache.stamps:  # tf2 drops data older than the cache window
                first = bisect.bisect_left(batch.stamps, cache.latest - self.cache_time)
            kept = cache.insert(batch, p, first)
            if p not in self._ever_parents.setdefault(c, set()):
                self._ever_parents[c].add(p)
                self._structure += 1
            self._data += 1  # any sample or edge: the compiled one-time paths read their views again
            self._changed.notify_all()
            return kept

    def _insert_one(self, parent: str, child: str, t: float, value: tuple) -> int:
        # The latency path of a live publisher: one checked sample, plain floats, no numpy.
        with self._changed:
            c, p = self._id(child), self._id(parent)
            cache = self._dynamic.get(c)
            if cache is None or p not in cache.parent_ids:  # a new edge or a new parent: the full checks
                if c in self._static:
                    raise FrameError(
                        f"frame {child!r} has a static parent {self._names[self._static[c][0]]!r}; "
                        "it cannot also have time-stamped samples"
                    )
                self._check_no_cycle(p, c, [t])
                if cache is None:
                    cache = self._dynamic[c] = EdgeCache(child, self.cache_time)
                self._ever_parents.setdefault(c, set()).add(p)
                self._structure += 1
            elif self._may_loop(p, c):  # a known parent, but it can still close a loop at another time
                self._check_no_cycle(p, c, [t])
            if self.cache_time is not None and cache.stamps and t < cache.stamps[-1] - self.cache_time:
                return 0
            kept = cache.insert_one(t, seconds_to_ns(t), p, value)
            self._data += 1  # any sample or edge: the compiled one-time paths read their views again
            self._changed.notify_all()
            return kept

    def set_static(self, parent: str, child: str, T: Any, *, stamp_ns: int = 0) -> None:
        """Store ``T_parent_child`` for every time (tf2's static transforms).

        ``stamp_ns`` is only kept (a bag's ``/tf_static`` header stamp, written back by :meth:`to_bag`);
        the edge holds at every time whatever it is.

        Parameters
        ----------
        parent, child : str
        T : array_like, shape (4, 4)
            A rigid, right-handed pose of ``child`` in ``parent``.
        stamp_ns : int
            The header stamp to keep (nanoseconds).

        Raises
        ------
        InvalidTransformError, InvalidTimeError, CycleError, FrameError
        """
        self._check_names(parent, child)
        ns = int(check_ns(stamp_ns, f"stamp of static {parent!r} -> {child!r}").reshape(-1)[0])
        v = self._poses(T, f"static transform {parent!r} -> {child!r}")
        if len(v) != 1:
            raise InvalidTransformError(f"static transform {parent!r} -> {child!r}: expected one 4×4")
        with self._changed:
            c, p = self._id(child), self._id(parent)
            if c in self._dynamic:
                raise FrameError(f"frame {child!r} has time-stamped samples; it cannot also be static")
            self._check_no_cycle(p, c, None)
            self._static[c] = (p, tuple(v[0].tolist()))
            self._static_ns[c] = ns
            self._ever_parents[c] = {p}
            self._structure += 1
            self._data += 1  # any sample or edge: the compiled one-time paths read their views again
            self._changed.notify_all()

    def _may_loop(self, parent: int, child: int) -> bool:
        """Whether ``child`` can be reached upwards from ``parent`` through any parent ever recorded
        (only then can an edge between them close a loop at some time); cached per structure."""
        if self._reach[0] != self._structure:
            self._reach = (self._structure, {})
        memo = self._reach[1]
        got = memo.get((parent, child))
        if got is None:
            seen, todo = set(), [parent]
            got = False
            while todo:
                x = todo.pop()
                if x == child:
                    got = True
                    break
                if x not in seen:
                    seen.add(x)
                    todo.extend(self._ever_parents.get(x, ()))
            memo[(parent, child)] = got
        return got

    def _check_no_cycle(self, parent: int, child: int, stamps: list[float] | None) -> None:
        """Refuse ``child`` under ``parent`` at ``stamps`` (None: static) when it closes a loop at any
        time: that of the new samples, or later or earlier, when it changes which parent holds."""
        if not self._may_loop(parent, child):
            return
        if stamps is None:
            spans = [(-math.inf, math.inf)]
        else:
            cache = self._dynamic.get(child)
            spans = new_intervals(cache.stamps if cache is not None else [], sorted(stamps))
        t = loop_time(self._static, self._dynamic, child, parent, spans)
        if t is not None:
            when = "at every time" if t == -math.inf else f"at time {t:.9f}"
            raise CycleError(
                f"{self._names[child]!r} would be its own ancestor {when} "
                f"(under {self._names[parent]!r}): sample refused"
            )

    # ----------------------------------------------------------------- lookups
    def lookup(
        self, target: str, source: str, time: Any = None, *, source_time: Any = None, fixed: str | None = None
    ) -> np.ndarray:
        """``T_target_source`` at ``time`` (tf2's ``lookupTransform``).

        Parameters
        ----------
        target, source : str
            ``p_target = lookup(target, source) @ p_source`` (tf2's argument order).
        time : float or array_like, optional
            Seconds. ``None``: the latest time every dynamic edge of the path has data.
            An array of times ``(...)`` gives ``(..., 4, 4)``.
        source_time : float or array_like, optional
            With ``fixed``: tf2's time travel, ``T_target_fixed(time) @ T_fixed_source(source_time)``.
        fixed : str, optional
            A frame that does not move between the two times (e.g. ``"odom"``, ``"world"``).

        Returns
        -------
        ndarray, shape (4, 4) or (..., 4, 4)

        Raises
        ------
        UnknownFrameError, ConnectivityError, ExtrapolationError
        """
        if (source_time is None) != (fixed is None):
            raise FrameError("time travel needs both source_time and fixed")
        if fixed is not None:
            with self._lock:  # both halves from one state of the buffer
                return self.lookup(target, fixed, time) @ self.lookup(fixed, source, source_time)
        scalar = time is None or (isinstance(time, (int, float)) and not isinstance(time, bool))
        t = None if scalar else check_times(time, "lookup time")
        if t is not None and t.ndim:  # sorted times: one pass through each edge's samples (sorted unlocked)
            flat = t.reshape(-1)
            order = np.argsort(flat, kind="stable")
            ts = flat[order]
        with self._lock:
            tid, sid = self._known(target), self._known(source)
            if time is None:
                time = self._latest_common(tid, sid)
            if scalar or t.ndim == 0:  # type: ignore[union-attr]
                tt = check_time(time, "lookup time") if scalar else float(t)  # type: ignore[arg-type]
                T = self._lookup_compiled(tid, sid, tt) if scalar else None
                if T is not None:
                    return T
                return _matrix(self._lookup_one(tid, sid, tt))
            call = self._compiled_call(tid, sid, ts) if len(flat) and use_compiled() else None
        out = np.empty((len(flat), 4, 4))
        if call is not None:  # outside the lock: the call works on copies of the samples
            from frames.backend import core, kernel_array

            core().buffer_lookup_sorted(  # type: ignore[union-attr]
                kernel_array(ts), np.ascontiguousarray(order, np.int64), *call, out
            )
            return out.reshape(t.shape + (4, 4))  # type: ignore[union-attr]
        cols = np.empty((7, min(len(flat), _CHUNK)))
        for s in range(0, len(flat), _CHUNK):  # chunks keep the temporaries in cache and the lock short
            e = min(len(flat), s + _CHUNK)
            with self._lock:
                self._lookup_times(tid, sid, ts[s:e], cols, np.arange(e - s))
            out[order[s:e]] = _matrices(cols[:, : e - s].T)
            if e < len(flat):
                _time.sleep(0)  # let a waiting writer or wait_for take the lock before the next chunk
        return out.reshape(t.shape + (4, 4))  # type: ignore[union-attr]

    def can_transform(
        self, target: str, source: str, time: Any = None, *, source_time: Any = None, fixed: str | None = None
    ) -> bool:
        """True when :meth:`lookup` with the same arguments would succeed.

        Parameters
        ----------
        target, source : str
        time, source_time : float or array_like, optional
        fixed : str, optional
            As :meth:`lookup`.

        Returns
        -------
        bool
        """
        try:
            self.lookup(target, source, time, source_time=source_time, fixed=fixed)
        except (UnknownFrameError, ConnectivityError, ExtrapolationError, CycleError):
            return False
        return True

    def latest_common_time(self, target: str, source: str) -> float:
        """The latest time at which every dynamic edge between the frames has data (tf2's ``time 0``).

        A path of static edges only gives 0.0 (they hold at every time).

        Parameters
        ----------
        target, source : str

        Returns
        -------
        float
            Seconds.
        """
        with self._lock:
            return self._latest_common(self._known(target), self._known(source))

    def wait_for(self, target: str, source: str, time: Any = None, timeout: float = 1.0) -> np.ndarray:
        """Block until ``lookup(target, source, time)`` can be answered, then return it.

        Wakes on every new sample (a condition variable, no polling). Returns or raises within
        ``timeout`` plus a few milliseconds whatever other threads do (long lookups hold the lock
        only briefly).

        Raises
        ------
        LookupTimeoutError
            After ``timeout`` seconds without an answer; says why the last try failed.
        ValueError
            A timeout that is not a finite number of seconds ≥ 0 (:class:`InvalidTimeError`).

        Parameters
        ----------
        target, source : str
        time : float or array_like, optional
            As :meth:`lookup`.
        timeout : float
            Seconds, finite and ≥ 0.

        Returns
        -------
        ndarray, shape (4, 4) or (..., 4, 4)
        """
        if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not 0 <= timeout < 1e9:
            raise InvalidTimeError(f"wait_for timeout must be finite seconds ≥ 0, got {timeout!r}")
        deadline = _time.monotonic() + timeout
        last: Exception | None = None
        if not self._lock.acquire(timeout=timeout):
            raise LookupTimeoutError(f"no transform {target!r} <- {source!r} at time {time} within {timeout} s")
        try:
            while True:
                try:
                    return self.lookup(target, source, time)
                except (UnknownFrameError, ConnectivityError, ExtrapolationError) as exc:
                    last = exc
                left = deadline - _time.monotonic()
                if left <= 0:
                    raise LookupTimeoutError(
                        f"no transform {target!r} <- {source!r} at time {time} within {timeout} s (last: {last})"
                    ) from None
                self._changed.wait(left)
        finally:
            self._lock.release()

    # --------------------------------------------------------- trees and robots
    def add_tree(self, tree: Any, parent: str | None = None) -> None:
        """Add a :class:`~frames.FrameTree`'s edges (at its stored joint values) as static ones.

        With ``parent``, the tree's root hangs under that frame (identity pose).

        Parameters
        ----------
        tree : FrameTree
            A frame tree.
        parent : str, optional
            The parent frame's name.
        """
        with self._lock:
            if parent is not None and parent != tree.root:
                self.set_static(parent, tree.root, np.eye(4))
            for name in tree.parent_first():
                p = tree.parent(name)
                self.set_static(p, name, tree.lookup(p, name))

    def add_robot(self, robot: Any, parent: str | None = None, pose: Any = None) -> None:
        """Publish a robot's frames (ROS's robot_state_publisher): fixed edges static, joint edges
        from :meth:`set_joints`. With ``parent`` the robot's root frame hangs under it at ``pose``.

        Parameters
        ----------
        robot : kinematics.Robot
            The model (built once).
        parent : str, optional
            The parent frame's name.
        pose : array_like, shape (4, 4), optional
            ``T_parent_root`` (identity by default).
        """
        tree = robot.tree
        with self._lock:
            if parent is not None:
                self.set_static(parent, tree.root, np.eye(4) if pose is None else pose)
            moving = []
            for name in tree.parent_first():
                j = tree.joint(name)
                if j is None or j.dof == 0:
                    self.set_static(tree.parent(name), name, tree.pose(name))
                else:
                    moving.append((name, tree.parent(name), tree.pose(name), j, robot._index_of(j)))
            self._robots[id(robot)] = moving

    def set_joints(self, robot: Any, q: Any, stamp: Any) -> None:
        """Store every moving link frame of ``robot`` (added with :meth:`add_robot`) at joint values
        ``q (dof,)`` or ``(n, dof)`` and stamps ``(n,)``.

        Parameters
        ----------
        robot : kinematics.Robot
            A robot added with :meth:`add_robot`.
        q : array_like, shape (dof,) or (n, dof)
            Joint values (rad; m for a prismatic joint).
        stamp : float or array_like, shape (n,)
            Seconds.
        """
        moving = self._robots.get(id(robot))
        if moving is None:
            raise FrameError(f"robot {getattr(robot, 'name', robot)!r} was not added: call add_robot first")
        qq = robot.check_q(q).reshape(-1, robot.dof)
        stamps = check_times(stamp, "stamp").reshape(-1)
        if len(stamps) != len(qq):
            raise InvalidTransformError(f"{len(qq)} joint vectors but {len(stamps)} stamps")
        with self._lock:
            for name, parent, P, joint, (i, mult, off) in moving:
                self.set_transform(parent, name, P @ joint.transform(qq[:, i] * mult + off), stamps)

    def snapshot(self, time: float | None = None, root: str | None = None):
        """A :class:`~frames.FrameTree` of every frame that has data at ``time`` (default: the newest).

        ``root`` picks the tree when the buffer holds several.

        Parameters
        ----------
        time : float, optional
            Seconds.
        root : str, optional

        Returns
        -------
        FrameTree
        """
        from frames.tree import FrameTree

        with self._lock:
            if time is None:
                stamps = [c.latest for c in self._dynamic.values() if c.stamps]
                time = min(stamps) if stamps else 0.0
            parent_of: dict[int, tuple[int, tuple]] = {}
            for f in range(len(self._names)):
                try:
                    e = self._edge(f, float(time))
                except _Stop:
                    continue
                if e is not None:
                    parent_of[f] = e
            roots = sorted({p for p, _ in parent_of.values() if p not in parent_of})
            if root is None:
                if len(roots) != 1:
                    raise FrameError(
                        f"the buffer holds {len(roots)} trees at time {time} (roots "
                        f"{[self._names[r] for r in roots]}); pass root="
                    )
                r = roots[0]
            else:
                r = self._known(root)
            tree = FrameTree(self._names[r])
            children: dict[int, list[int]] = {}
            for c, (p, _) in parent_of.items():
                children.setdefault(p, []).append(c)
            todo = [r]
            while todo:
                p = todo.pop()
                for c in children.get(p, []):
                    tree.add_frame(self._names[c], self._names[p], _matrix(parent_of[c][1]))
                    todo.append(c)
            return tree

    # ------------------------------------------------------------- inspection
    def edges(self) -> list[dict]:
        """One record per edge: child, parent(s), static or not, sample count, time span and rate (Hz).

        A list made under the lock (a snapshot: the buffer may change while you read it)."""
        out: list[dict] = []
        with self._lock:
            for c, (p, _) in self._static.items():
                out.append(
                    {
                        "child": self._names[c],
                        "parent": self._names[p],
                        "static": True,
                        "samples": 1,
                        "first": None,
                        "last": None,
                        "rate": None,
                    }
                )
            for c, cache in self._dynamic.items():
                n = len(cache.stamps)
                span = cache.latest - cache.earliest if n else 0.0
                out.append(
                    {
                        "child": self._names[c],
                        "parent": self._names[cache.parents[-1]] if n else None,
                        "parents": sorted(self._names[p] for p in cache.parent_ids),
                        "static": False,
                        "samples": n,
                        "first": cache.earliest if n else None,
                        "last": cache.latest if n else None,
                        "rate": (n - 1) / span if span > 0 else None,
                    }
                )
        return out

    def samples(self, child: str, *, ns: bool = False) -> tuple[np.ndarray, list[str], np.ndarray]:
        """The stored samples of a dynamic edge: stamps ``(n,)`` (float seconds, or int64 nanoseconds
        with ``ns=True``), parent names, poses ``(n, 4, 4)``.

        Parameters
        ----------
        child : str
        ns : bool
            Stamps as int64 nanoseconds instead of float seconds.

        Returns
        -------
        stamps : ndarray, shape (n,)
        parents : list of str
        poses : ndarray, shape (n, 4, 4)
        """
        with self._lock:
            c = self._dynamic.get(self._known(child))
            if c is None:
                raise FrameError(f"frame {child!r} has no time-stamped samples")
            stamps, parents, values = c.arrays()
            st = np.array(c.ns, dtype=np.int64) if ns else stamps.copy()
            return st, [self._names[p] for p in parents.tolist()], _matrices(values.T)

    def statics(self, *, ns: bool = False) -> list[tuple]:
        """``(parent, child, T_parent_child)`` of every static edge; with ``ns=True`` each also has its
        stamp in nanoseconds (``set_static``'s ``stamp_ns``, a bag's ``/tf_static`` header).

        Parameters
        ----------
        ns : bool
            Also each edge's stamp (int nanoseconds).

        Returns
        -------
        list of tuple
            ``(parent, child, T)`` or ``(parent, child, T, stamp_ns)``.
        """
        with self._lock:
            if ns:
                return [
                    (self._names[p], self._names[c], _matrix(v), self._static_ns.get(c, 0))
                    for c, (p, v) in self._static.items()
                ]
            return [(self._names[p], self._names[c], _matrix(v)) for c, (p, v) in self._static.items()]

    # ------------------------------------------------------------------ bags
    @classmethod
    def from_bag(cls, path: Any, cache_time: float | None = None) -> TransformBuffer:
        """Read ``/tf`` and ``/tf_static`` of a ROS 2 (MCAP, sqlite3) or ROS 1 bag (extra ``ros``).

        Parameters
        ----------
        path : Any
            A file name.
        cache_time : float, optional

        Returns
        -------
        TransformBuffer
        """
        from frames.rosbag import read_bag

        return read_bag(path, cls(cache_time))

    def to_bag(self, path: Any, storage: str = "mcap") -> None:
        """Write the buffer as ``/tf`` and ``/tf_static``; ``storage``: ``mcap``, ``sqlite3`` or ``ros1``.

        Parameters
        ----------
        path : str or path-like
            A new bag (it must not exist).
        storage : str
            ``"mcap"``, ``"sqlite3"`` or ``"ros1"``.

        Raises
        ------
        FrameFileError
            A stamp the format cannot hold, or the bag exists; nothing is written.
        """
        from frames.rosbag import write_bag

        write_bag(self, path, storage)
