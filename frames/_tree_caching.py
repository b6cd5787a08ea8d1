"""How a :class:`~frames.FrameTree` caches root poses: the edge of a frame, the numpy path's dict
cache with subtree invalidation, and the hand-over to the compiled cache of
:mod:`frames._root_pose_arrays` (with the compiled core), which serves from a tree's first use so that
an answer never depends on which cache gave it.

A mixin of :class:`frames.tree.FrameTree` (its methods use the tree's attributes), kept apart so
that each file holds one idea: the tree's structure and lookups there, its caches here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from frames.errors import FrameError

_EYE4 = np.eye(4)
_EYE4.flags.writeable = False


def _rigid_inverse_4x4(T: np.ndarray) -> np.ndarray:
    """``[Rᵀ, −Rᵀt]`` of one 4×4 in plain floats (numpy's calls cost more than the arithmetic here)."""
    (a0, b0, c0, x), (a1, b1, c1, y), (a2, b2, c2, z), _ = T.tolist()
    return np.array(
        [
            [a0, a1, a2, -(a0 * x + a1 * y + a2 * z)],
            [b0, b1, b2, -(b0 * x + b1 * y + b2 * z)],
            [c0, c1, c2, -(c0 * x + c1 * y + c2 * z)],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


class TreeCaches:
    """The caching half of :class:`frames.tree.FrameTree`."""

    # the tree's attributes these methods use (set by FrameTree.__init__)
    root: str
    _parent: dict
    _children: dict
    _pose: dict
    _joint: dict
    _values: dict
    _cache: dict
    _cache_inv: dict
    _fast: Any
    _pending: set
    _uses: int

    HOT = 1  # uses of the dict cache after which a tree builds the compiled one: at once (same bits)

    parent_first: Callable[[], list[str]]  # FrameTree's

    def _count_use(self) -> None:
        """One more lookup or set_pose: a tree in use builds the compiled cache (with the core)."""
        self._uses += 1
        if self._uses == self.HOT and self._fast is None:
            self._build_fast()

    def _build_fast(self) -> bool:
        """Build the compiled cache from the tree as it is; False without the compiled core."""
        from frames.backend import use_compiled

        if not use_compiled():
            return False
        from frames._root_pose_arrays import RootCache

        fast = RootCache(self.root)
        order = self.parent_first()
        fast.add_many(order, [self._parent[n] for n in order], [self._pose[n] for n in order])
        self._fast = fast
        self._pending = {n for n in order if self._joint[n] is not None}
        self._cache = {self.root: _EYE4}  # the compiled cache is in charge now
        self._cache_inv = {self.root: _EYE4}
        return True

    def _parent_of(self, name: str) -> str:
        p = self._parent[name]
        if p is None:  # pragma: no cover - callers exclude the root
            raise FrameError(f"the root frame {name!r} has no parent")
        return p

    def _fast_add(self, name: str) -> None:
        """Give a new frame to the compiled cache; a joint frame's edge is computed when first needed."""
        if self._fast is None:
            return
        self._fast.add(name, self._parent_of(name), self._pose[name])
        if self._joint[name] is not None:
            self._pending.add(name)

    def _drop_fast(self) -> None:
        # stored joint values became batched: the dict cache (empty but for the root) takes over,
        # and the compiled one is tried again after as many uses as at the start
        self._fast = None
        self._pending = set()
        self._uses = 0
        self._cache = {self.root: _EYE4}
        self._cache_inv = {self.root: _EYE4}

    def _changed(self, name: str) -> None:
        """``name``'s edge changed (pose or joint value): tell whichever cache is in use."""
        if self._fast is None:
            self._invalidate(name)
        elif self._joint[name] is None:
            self._fast.set_edge(name, self._pose[name])
        else:
            self._pending.add(name)

    def _fast_ready(self) -> bool:
        """Compute the pending joint edges; False (and the dict cache in charge) if one is batched."""
        if self._fast is None:
            return False
        while self._pending:
            name = self._pending.pop()
            e = self._edge(name, self._values)
            if e.shape != (4, 4):
                self._drop_fast()
                return False
            self._fast.set_edge(name, e)
        return True

    def _invalidate(self, name: str) -> None:
        # A cached frame has all its ancestors cached, so descent stops at uncached frames.
        # (The compiled cache needs no walk; the dict cache then holds only the root.)
        stack = [name]
        cache, inv, children = self._cache, self._cache_inv, self._children
        while stack:
            n = stack.pop()
            if cache.pop(n, None) is not None:
                inv.pop(n, None)
                stack.extend(children[n])

    def _joint_transform(self, joint: Any, values: Mapping[str, Any]) -> np.ndarray:
        mimic = joint.mimic
        if mimic is not None:
            src, mult, off = mimic
            q = mult * np.asarray(values.get(src, self._values.get(src, 0.0))) + off
        else:
            q = values.get(joint.name, self._values.get(joint.name, 0.0))
        return joint.transform(q)

    def _edge(self, name: str, values: Mapping[str, Any]) -> np.ndarray:
        j = self._joint[name]
        if j is None:
            return self._pose[name]
        return self._pose[name] @ self._joint_transform(j, values)

    def _root_pose(self, name: str, inverse: bool = False) -> np.ndarray:
        """Cached ``T_root_name`` (or its inverse), filling the cache along the way."""
        if self._fast_ready():
            T = self._fast.root_pose(name)
            return _rigid_inverse_4x4(T) if inverse else T
        cache = self._cache
        T = cache.get(name)
        if T is None:
            chain = []
            a = name
            while a not in cache:  # the root is always cached, so a never becomes None here
                chain.append(a)
                a = self._parent[a]
            T = cache[a]
            for n in reversed(chain):
                T = T @ self._edge(n, self._values)
                if T.ndim != 2:
                    raise FrameError(
                        f"stored joint values are batched (shape {T.shape[:-2]}); "
                        "pass batched values through lookup(joints=...) instead"
                    )
                T.setflags(write=False)
                cache[n] = T
        if not inverse:
            return T
        Ti = self._cache_inv.get(name)
        if Ti is None:
            Ti = _rigid_inverse_4x4(T)
            Ti.setflags(write=False)
            self._cache_inv[name] = Ti
        return Ti

    def _chain(self, frames_up: list[str], values: Mapping[str, Any]) -> np.ndarray:
        # frames_up: a frame .. the ancestor below which to multiply (exclusive).
        T: np.ndarray = _EYE4
        for n in reversed(frames_up[:-1]):
            T = T @ self._edge(n, values)
        return T
