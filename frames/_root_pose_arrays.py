"""Root poses of a :class:`~frames.FrameTree` in arrays, kept fresh by change stamps (the compiled core).

The numpy path of the tree caches ``T_root_frame`` in dicts and, on every edit, walks the
edited frame's subtree to drop what it cached there. This cache does no walk on an edit:
frame ``i`` has its edge ``E[i]`` (pose, times the joint's motion at the stored value) and
its parent ``par[i]``; an edit stamps ``changed[i]`` with a new clock value, and a cached
``R[i]`` stamped ``stamp[i]`` is fresh while every frame on its path to the root was changed
before it. One compiled call (``core/tree.cpp``) answers ``lookup(target, source)``: it walks
both paths, recomputes only what an edit made stale (``R[i] = R[par[i]] · E[i]``) and writes
``R_targetᵀ`` applied to the source directly (no inverse is formed). Set-pose checks the
matrix as :func:`frames.tree._check_pose` does and writes it, in one more call.

The integers live in one array ``I (5, capacity)`` (rows: parent, stamp, changed, the clock
in ``I[3, 0]``, and a scratch row for a path) and the matrices in one ``ER (2, capacity, 4, 4)``
(edges, root poses): few arguments per call.
"""

from __future__ import annotations

import numpy as np

from frames.backend import core

__all__ = ["RootCache"]

_PAR, _STAMP, _CHANGED, _CLOCK, _PATH = 0, 1, 2, 3, 4  # the rows of I


class RootCache:
    """The arrays and the frame → index map; the tree calls it under its own lock.

    Parameters
    ----------
    root : str
    """

    def __init__(self, root: str, capacity: int = 64) -> None:
        c = core()
        if c is None:  # pragma: no cover - the tree builds this cache only with the core
            raise RuntimeError("the root-pose cache needs the compiled core")
        self.lookup_kernel = c.root_lookup  # the tree's hot paths call the kernels directly
        self.set_kernel = c.root_set_checked
        self._root_pose_kernel = c.root_pose
        self.index: dict[str, int] = {root: 0}
        self._free: list[int] = []
        self._n = 1
        self.I = np.zeros((5, capacity), np.int64)
        self.I[_PAR] = -1
        self.I[_STAMP, 0] = 1
        self.I[_CLOCK, 0] = 1
        self.ER = np.zeros((2, capacity, 4, 4))
        self.ER[:, 0] = np.eye(4)
        self.ER[1, :, 3, 3] = 1.0  # the kernel writes rows 0-2 of R only
        self.edges = self._edge_views()

    def _edge_views(self) -> list[np.ndarray]:
        """Read-only views of the edges, one per slot: the tree stores a fixed frame's pose as the
        view of its edge (they are equal), so set_pose copies nothing more. After a grow the old
        views keep the values they had; a frame's next set_pose stores the new array's view."""
        views = list(self.ER[0])
        for v in views:
            v.setflags(write=False)
        return views

    def _tick(self) -> int:
        self.I[_CLOCK, 0] += 1
        return int(self.I[_CLOCK, 0])

    def _grow(self) -> None:
        old_I, old_ER = self.I, self.ER
        cap = old_I.shape[1]
        self.I = np.zeros((5, 2 * cap), np.int64)
        self.I[:, :cap] = old_I
        self.I[_PAR, cap:] = -1
        self.ER = np.zeros((2, 2 * cap, 4, 4))
        self.ER[:, :cap] = old_ER
        self.ER[1, cap:, 3, 3] = 1.0
        self.edges = self._edge_views()

    def add(self, name: str, parent: str, edge: np.ndarray) -> None:
        """A new frame under ``parent`` with edge ``edge (4, 4)``."""
        if self._free:
            i = self._free.pop()
        else:
            if self._n == self.I.shape[1]:
                self._grow()
            i = self._n
            self._n += 1
        self.index[name] = i
        self.I[_PAR, i] = self.index[parent]
        self.ER[0, i] = edge
        self.I[_STAMP, i] = 0
        self.I[_CHANGED, i] = self._tick()

    def add_many(self, names, parents, edges) -> None:
        """Frames ``names`` under ``parents`` (a parent may come earlier in ``names``), edges ``(n, 4, 4)``."""
        for name, parent, e in zip(names, parents, edges):
            self.add(name, parent, e)

    def set_edge(self, name: str, edge: np.ndarray) -> None:
        """Frame ``name``'s edge is now ``edge (4, 4)``."""
        i = self.index[name]
        self.ER[0, i] = edge
        self.I[_CHANGED, i] = self._tick()

    def reparent(self, name: str, parent: str) -> None:
        """``name`` now hangs under ``parent`` (its subtree goes stale through the stamp)."""
        i = self.index[name]
        self.I[_PAR, i] = self.index[parent]
        self.I[_CHANGED, i] = self._tick()

    def remove(self, names) -> None:
        """Frames that left the tree: their slots are reused by frames added later."""
        for n in names:
            i = self.index.pop(n)
            self.I[_PAR, i] = -1
            self._free.append(i)

    def lookup(self, target: str, source: str) -> np.ndarray:
        """``T_target_source``."""
        out = np.empty((4, 4))
        self.lookup_kernel(self.index[target], self.index[source], self.I, self.ER, out)
        return out

    def root_pose(self, name: str) -> np.ndarray:
        """``T_root_name``."""
        out = np.empty((4, 4))
        self._root_pose_kernel(self.index[name], self.I, self.ER, out)
        return out
