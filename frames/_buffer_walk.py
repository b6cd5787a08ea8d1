"""How a :class:`~frames.buffer.TransformBuffer` walks its edges: the path between two frames,
lookups at one time and at many, and the latest common time (tf2's ``BufferCore`` walk).

:class:`BufferWalk` is a mixin: the buffer holds the edges (``_static``, ``_dynamic``), the frame
names and the lock, and takes the lock before it calls any of these.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from frames._quat_poses import compose7, inverse7
from frames.errors import ConnectivityError, CycleError, ExtrapolationError
from frames.time_cache import EdgeCache

MAX_DEPTH = 1000  # tf2's MAX_GRAPH_DEPTH: a walk longer than this means the data hold a loop
IDENTITY = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def _compose(a: Any, b: Any) -> Any:
    """``a ∘ b`` (:func:`frames._quat_poses.compose7`): plain tuples, or numpy columns ``(7,)`` / ``(7, n)``
    (then the result is an array): one formula for one time and for many."""
    out = compose7(a, b)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return out
    return np.stack(out)


def _inverse(a: Any) -> Any:
    if isinstance(a, tuple):
        return inverse7(a)
    x, y, z, qx, qy, qz, qw = a
    zero, one = np.zeros_like(x), np.ones_like(x)
    return _compose(np.stack([zero, zero, zero, -qx, -qy, -qz, qw]), np.stack([-x, -y, -z, zero, zero, zero, one]))


def _matrix(p: tuple) -> np.ndarray:
    x, y, z, qx, qy, qz, qw = p
    return np.array(
        [
            [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw), x],
            [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw), y],
            [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy), z],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _matrices(v: np.ndarray) -> np.ndarray:
    """Poses ``(n, 7)`` as 4×4s ``(n, 4, 4)`` (the same formulas as :func:`_matrix`)."""
    x, y, z, qx, qy, qz, qw = v.T
    T = np.zeros((len(v), 4, 4))
    T[:, 0, 0], T[:, 0, 1], T[:, 0, 2] = 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)
    T[:, 1, 0], T[:, 1, 1], T[:, 1, 2] = 2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)
    T[:, 2, 0], T[:, 2, 1], T[:, 2, 2] = 2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)
    T[:, :3, 3] = v[:, :3]
    T[:, 3, 3] = 1.0
    return T


def _up(edge: Any, base: Any, L: tuple) -> tuple[Any, tuple]:
    """One edge up a chain kept as ``L ∘ base`` (see ``_lookup_times``): a static edge joins ``L``
    (plain floats); a dynamic one takes ``L`` into the base (one column-wise composition)."""
    if isinstance(edge, tuple):
        return base, _compose(edge, L)
    return _compose(edge, _compose(L, base)), IDENTITY


def _fold(edges: list, t: float) -> tuple | None:
    """``E_top ∘ … ∘ E_bottom`` of a path's edges (listed bottom first) at ``t``; None where one has no data."""
    pose = IDENTITY
    for e in edges:
        if type(e) is not tuple:
            got = e.at(t)
            if got is None:
                return None
            e = got[1]
        pose = compose7(e, pose)
    return pose


class _Stop(Exception):
    """A walk up the tree that cannot go on (no data at that time)."""

    def __init__(self, error: ExtrapolationError) -> None:
        self.error = error


class BufferWalk:
    """The walking half of :class:`~frames.buffer.TransformBuffer` (see the module docstring)."""

    _names: list[str]
    _static: dict[int, tuple[int, tuple]]  # child -> (parent, pose)
    _dynamic: dict[int, EdgeCache]
    _structure: int  # bumped whenever an edge or a parent is new: cached paths then expire
    _paths: dict[tuple[int, int], tuple[int, list, list] | None]
    _kernel_paths: dict[tuple[int, int], list]
    _data: int

    def _parent_at(self, f: int, t: float | None) -> int | None:
        s = self._static.get(f)
        if s is not None:
            return s[0]
        c = self._dynamic.get(f)
        if c is None or not c.stamps:
            return None
        if t is None:
            return next(iter(c.parent_ids)) if len(c.parent_ids) == 1 else c.parents[-1]
        return c.parent_at(t)

    def _edge(self, f: int, t: float) -> tuple[int, tuple] | None:
        """``(parent, T_parent_f)`` at ``t``; None for a root; _Stop where the edge has no data."""
        s = self._static.get(f)
        if s is not None:
            return s
        c = self._dynamic.get(f)
        if c is None:
            return None
        got = c.at(t)
        if got is None:
            parent = self._names[c.parents[-1]] if c.parents else "?"
            raise _Stop(c._extrapolation(t, parent))
        return got

    def _path(self, target: int, source: int) -> tuple[list, list] | None:
        """The edges from the source and from the target up to their common ancestor (statics as pose
        tuples, dynamic edges as caches), cached until the structure changes; None where a dynamic edge
        of the way has had more than one parent (its path depends on the time)."""
        got = self._paths.get((target, source))
        if got is not None and got[0] == self._structure:
            return got[1], got[2]

        def up(f: int):
            st = self._static.get(f)
            if st is not None:
                return st
            c = self._dynamic.get(f)
            if c is None or not c.parents:
                return None
            return (c.parents[0], c) if len(c.parent_ids) == 1 else False

        src: list[Any] = []
        pos, f = {source: 0}, source
        for _ in range(MAX_DEPTH):
            e = up(f)
            if e is False:
                return None
            if e is None:
                break
            src.append(e[1])
            f = e[0]
            if f in pos:
                return None
            pos[f] = len(src)
        tgt: list[Any] = []
        g = target
        for _ in range(MAX_DEPTH):
            if g in pos:
                self._paths[(target, source)] = (self._structure, src[: pos[g]], tgt)
                return src[: pos[g]], tgt
            e = up(g)
            if not e:
                return None
            tgt.append(e[1])
            g = e[0]
        return None

    def _lookup_fast(self, target: int, source: int, t: float) -> tuple | None:
        """:meth:`_lookup_one` along a cached path; None where an edge has no data at ``t`` (the full walk
        then says what is missing)."""
        path = self._path(target, source)
        if path is None:
            return None
        pose, up = _fold(path[0], t), _fold(path[1], t)
        if pose is None or up is None:
            return None
        return compose7(inverse7(up), pose) if path[1] else pose

    def _lookup_compiled(self, target: int, source: int, t: float) -> np.ndarray | None:
        """``T_target_source`` at one time through the compiled core along the cached path (the same
        formula as :meth:`_lookup_one`, the same bits); None where the core is off, the path depends
        on the time, an edge keeps changing (see ``EdgeCache.kernel_view``) or has no data at ``t``."""
        from frames.backend import core

        c = core()
        if c is None:
            return None
        kp = self._kernel_paths.get((target, source))  # [structure, src, tgt, data, sides]
        if kp is not None and kp[3] == self._data and kp[0] == self._structure:
            return c.buffer_lookup_one(t, kp[4][0], kp[4][1])  # nothing changed since: the same views
        if kp is None or kp[0] != self._structure:
            path = self._path(target, source)
            if path is None:
                return None
            src, tgt = ([np.array(e, dtype=np.float64) if type(e) is tuple else e for e in side] for side in path)
            kp = self._kernel_paths[(target, source)] = [self._structure, src, tgt, -1, None]
        sides = []
        for side in (kp[1], kp[2]):
            ops = []
            for e in side:
                if type(e) is np.ndarray:
                    ops.append(e)
                else:
                    view = e.kernel_view()
                    if view is None:
                        return None
                    ops.append(view)
            sides.append(tuple(ops))
        kp[3], kp[4] = self._data, sides
        return c.buffer_lookup_one(t, sides[0], sides[1])

    def _lookup_one(self, target: int, source: int, t: float) -> tuple:
        if target == source:
            return IDENTITY
        fast = self._lookup_fast(target, source, t)
        if fast is not None:
            return fast
        acc = {source: IDENTITY}  # frame -> T_frame_source, up the source's chain
        f, pose, stop = source, IDENTITY, None
        for _ in range(MAX_DEPTH):
            try:
                e = self._edge(f, t)
            except _Stop as s:
                stop = s.error
                break
            if e is None:
                break
            f, pose = e[0], _compose(e[1], pose)
            if f == target:
                return pose
            acc[f] = pose
        else:
            raise CycleError(f"the transforms at time {t} form a loop through {self._names[f]!r}")
        g, up = target, IDENTITY  # T_g_target, up the target's chain
        for _ in range(MAX_DEPTH):
            if g in acc:
                return _compose(_inverse(up), acc[g])
            try:
                e = self._edge(g, t)
            except _Stop as s:
                raise s.error from None
            if e is None:
                break
            g, up = e[0], _compose(e[1], up)
        if stop is not None:
            raise stop
        raise ConnectivityError(
            f"frames {self._names[target]!r} and {self._names[source]!r} are not connected "
            f"at time {t:.6f}: they belong to different trees"
        )

    def _lookup_times(self, target: int, source: int, t: np.ndarray, out: np.ndarray, idx: np.ndarray) -> None:
        """Fill the columns ``out[:, idx]`` with ``T_target_source`` at the sorted times ``t[idx]``: one
        walk for all of them, composed with the formulas of :meth:`_lookup_one`, column-wise.

        A pose up a chain is kept as ``L ∘ base``: ``base`` holds the time-varying part (columns
        ``(7, n)``, or a tuple while there is none), ``L`` the static edges above it (a tuple). Runs
        of static edges so cost plain-float work only, and the columns are composed once per
        dynamic edge.
        """
        tt = t[idx]
        if target == source:
            out[:, idx] = np.array(IDENTITY)[:, None]
            return
        acc: dict[int, tuple[Any, tuple]] = {source: (IDENTITY, IDENTITY)}
        stop: ExtrapolationError | None = None
        f, base, L = source, IDENTITY, IDENTITY
        for _ in range(MAX_DEPTH):
            e = self._edge_times(f, tt)
            if e is None:
                break
            if e[0] == "split":
                self._split(target, source, t, out, idx, e[1])
                return
            if e[0] == "stop":
                stop = e[1]
                break
            f = e[0]
            base, L = _up(e[1], base, L)
            if f == target:
                self._put(out, idx, _compose(L, base))
                return
            acc[f] = (base, L)
        g, up_base, up_L = target, IDENTITY, IDENTITY
        for _ in range(MAX_DEPTH):
            if g in acc:
                base, L = acc[g]
                M = _compose(_inverse(up_L), L)  # plain floats
                self._put(out, idx, _compose(_inverse(up_base), _compose(M, base)))
                return
            e = self._edge_times(g, tt)
            if e is None:
                break
            if e[0] == "split":
                self._split(target, source, t, out, idx, e[1])
                return
            if e[0] == "stop":
                raise e[1]
            g = e[0]
            up_base, up_L = _up(e[1], up_base, up_L)
        if stop is not None:
            raise stop
        raise ConnectivityError(
            f"frames {self._names[target]!r} and {self._names[source]!r} are not connected "
            "at the requested times: they belong to different trees"
        )

    @staticmethod
    def _put(out: np.ndarray, idx: np.ndarray, pose: Any) -> None:
        out[:, idx] = np.asarray(pose)[:, None] if isinstance(pose, tuple) else pose

    def _compiled_call(self, target: int, source: int, ts: np.ndarray) -> tuple | None:
        """The arguments of the compiled core's sorted lookup (``core/tree.cpp``) after the times and
        their order, where one walk serves every time (each dynamic edge of the path has one parent
        and data over the whole span); copies of the samples, so the call needs no lock. None leaves
        the call to the numpy path (and its error messages)."""
        plan = self._plan(target, source, float(ts[0]), float(ts[-1]))
        if plan is None:
            return None
        from frames.backend import kernel_array

        src_ops, tgt_ops = plan
        kinds: list[int] = []
        args: list[int] = []
        statics: list[tuple] = []
        caches: list[EdgeCache] = []
        for op in src_ops + tgt_ops:
            if isinstance(op, EdgeCache):
                kinds.append(1)
                args.append(len(caches))
                caches.append(op)
            else:
                kinds.append(0)
                args.append(len(statics))
                statics.append(op)
        rows = [c.rows() for c in caches]
        offsets = np.cumsum([0] + [len(r) for r in rows])
        stamps = np.concatenate([c.arrays()[0] for c in caches]) if caches else np.zeros(1)
        values = np.concatenate(rows) if caches else np.zeros((1, 7))
        return (
            np.array(kinds, np.int64),
            np.array(args, np.int64),
            np.array(statics).reshape(-1, 7) if statics else np.zeros((1, 7)),
            kernel_array(stamps),
            kernel_array(values),
            offsets.astype(np.int64),
            len(src_ops),
        )

    def _plan(self, target: int, source: int, t0: float, t1: float) -> tuple[list, list] | None:
        """The cached path (:meth:`_path`) when every dynamic edge on it has data over ``[t0, t1]``; None
        otherwise (the numpy path then splits the times or reports what is missing)."""
        path = self._path(target, source)
        if path is None:
            return None
        for e in path[0] + path[1]:
            if type(e) is not tuple and (not e.stamps or t0 < e.earliest or t1 > e.latest):
                return None
        return path

    def _split(
        self, target: int, source: int, t: np.ndarray, out: np.ndarray, idx: np.ndarray, key: np.ndarray
    ) -> None:
        for k in np.unique(key):  # each group is uniform on the edge that split it
            self._lookup_times(target, source, t, out, idx[key == k])

    def _edge_times(self, f: int, tt: np.ndarray) -> Any:
        """``(parent, pose columns)`` of the edge into ``f`` at times ``tt``; ``("split", key)`` where the
        times need different walks; ``("stop", error)`` where none has data; None for a root."""
        s = self._static.get(f)
        if s is not None:
            return s
        c = self._dynamic.get(f)
        if c is None:
            return None
        ok, parents, values = c.at_times(tt)
        key = np.where(ok, parents, -1)
        if key.min() != key.max():
            return ("split", key)  # some times lack data, or the parent changes: one walk per group
        if not ok[0]:
            return ("stop", c._extrapolation(float(tt[0]), self._names[c.parents[-1]] if c.parents else "?"))
        return int(parents[0]), values

    def _latest_common(self, target: int, source: int) -> float:
        if target == source:
            c = self._dynamic.get(source)
            return c.latest if c is not None and c.stamps else 0.0
        chain: dict[int, float] = {}  # frame -> min latest stamp from the source up to it
        f, latest = source, math.inf
        for _ in range(MAX_DEPTH):
            chain[f] = latest
            p = self._latest_parent(f)
            if p is None:
                break
            f, latest = p[0], min(latest, p[1])
        g, latest_t = target, math.inf
        for _ in range(MAX_DEPTH):
            if g in chain:
                common = min(latest_t, chain[g])
                return 0.0 if common == math.inf else common
            p = self._latest_parent(g)
            if p is None:
                break
            g, latest_t = p[0], min(latest_t, p[1])
        raise ConnectivityError(
            f"frames {self._names[target]!r} and {self._names[source]!r} are not connected: "
            "they belong to different trees"
        )

    def _latest_parent(self, f: int) -> tuple[int, float] | None:
        s = self._static.get(f)
        if s is not None:
            return s[0], math.inf
        c = self._dynamic.get(f)
        if c is None or not c.stamps:
            return None
        return c.parents[-1], c.latest
