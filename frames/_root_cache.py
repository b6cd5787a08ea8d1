"""Root poses of a :class:`~frames.FrameTree` in arrays, kept fresh by change stamps (numba, extra ``fast``).

The numpy path of the tree caches ``T_root_frame`` in dicts and, on every edit, walks the
edited frame's subtree to drop what it cached there. This cache does no walk on an edit:
frame ``i`` has its edge ``E[i]`` (pose, times the joint's motion at the stored value) and
its parent ``par[i]``; an edit stamps ``changed[i]`` with a new clock value, and a cached
``R[i]`` stamped ``stamp[i]`` is fresh while every frame on its path to the root was changed
before it. One compiled call answers ``lookup(target, source)``: it walks both paths,
recomputes only what an edit made stale (``R[i] = R[par[i]] · E[i]``) and writes
``R_targetᵀ`` applied to the source directly (no inverse is formed). Set-pose checks the
matrix as :func:`frames.tree._check_pose` does and writes it, in one more call.

The integers live in one array ``I (5, capacity)`` (rows: parent, stamp, changed, the clock
in ``I[3, 0]``, and a scratch row for a path) and the matrices in one ``ER (2, capacity, 4, 4)`` (edges, root poses):
each array argument costs numba's dispatcher a type check, which for these microsecond calls
was a quarter of the time. The signatures are declared, so an argument of another layout (a
transposed or read-only pose) raises TypeError instead of compiling a new specialization.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._backend import key_caches_on_sources
from ._checks import orthonormal_columns

__all__ = ["RootCache"]

_orthonormal = njit(cache=True, inline="always")(orthonormal_columns)  # the tree's own test, compiled


_I = "int64[:, ::1]"
_ER = "float64[:, :, :, ::1]"
_PAR, _STAMP, _CHANGED, _CLOCK, _PATH = 0, 1, 2, 3, 4  # the rows of I


@njit(cache=True)
def _fresh(i, par, stamp, changed):
    """Whether ``R[i]`` is fresh: stamped after every change on its path to the root."""
    s = stamp[i]
    a = i
    while a > 0:
        if changed[a] >= s:
            return False
        a = par[a]
    return True


@njit(cache=True)
def _root(i, I, ER):
    """Make ``R[i]`` fresh, recomputing the stale part of its path from the root down."""
    par, stamp, changed = I[_PAR], I[_STAMP], I[_CHANGED]
    if i == 0 or _fresh(i, par, stamp, changed):
        return
    path = I[_PATH]  # scratch: a path has fewer frames than the tree has slots
    d = 0
    a = i
    while a > 0:
        path[d] = a
        d += 1
        a = par[a]
    E, R = ER[0], ER[1]
    m = 0
    for k in range(d - 1, -1, -1):
        n = path[k]
        if changed[n] > m:
            m = changed[n]
        if stamp[n] > m:
            continue  # fresh: every change on its path came before it
        P, Q, O = R[par[n]], E[n], R[n]
        for r in range(3):
            x0, x1, x2, x3 = P[r, 0], P[r, 1], P[r, 2], P[r, 3]
            O[r, 0] = x0 * Q[0, 0] + x1 * Q[1, 0] + x2 * Q[2, 0]
            O[r, 1] = x0 * Q[0, 1] + x1 * Q[1, 1] + x2 * Q[2, 1]
            O[r, 2] = x0 * Q[0, 2] + x1 * Q[1, 2] + x2 * Q[2, 2]
            O[r, 3] = x0 * Q[0, 3] + x1 * Q[1, 3] + x2 * Q[2, 3] + x3
        I[_CLOCK, 0] += 1
        stamp[n] = m = I[_CLOCK, 0]  # the children below see this frame as changed no later than now


@njit(f"void(int64, int64, {_I}, {_ER}, float64[:, ::1])", cache=True)
def lookup(t, s, I, ER, out):
    """``out = R[t]⁻¹ · R[s]`` (``T_target_source``), both made fresh first."""
    _root(t, I, ER)
    _root(s, I, ER)
    A, B = ER[1, t], ER[1, s]
    for r in range(3):
        for c in range(3):
            out[r, c] = A[0, r] * B[0, c] + A[1, r] * B[1, c] + A[2, r] * B[2, c]
        out[r, 3] = A[0, r] * (B[0, 3] - A[0, 3]) + A[1, r] * (B[1, 3] - A[1, 3]) + A[2, r] * (B[2, 3] - A[2, 3])
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(f"void(int64, {_I}, {_ER}, float64[:, ::1])", cache=True)
def root_pose(i, I, ER, out):
    """``out = R[i]`` (``T_root_i``), made fresh first."""
    _root(i, I, ER)
    for r in range(4):
        for c in range(4):
            out[r, c] = ER[1, i, r, c]


@njit(f"boolean(int64, float64[:, ::1], {_I}, {_ER}, float64)", cache=True)
def set_checked(i, P, I, ER, tol):
    """Write the rigid ``P`` as frame ``i``'s edge and stamp it; False (nothing written) if it is not
    one rigid 4×4.

    The test of :func:`frames.tree._check_pose`: orthonormal columns within ``tol`` (a NaN fails
    every comparison), a finite translation, a last row of exactly 0 0 0 1.
    """
    if P.shape[0] != 4 or P.shape[1] != 4:
        return False
    if not _orthonormal(P[0, 0], P[1, 0], P[2, 0], P[0, 1], P[1, 1], P[2, 1], P[0, 2], P[1, 2], P[2, 2], tol):
        return False
    for r in range(3):
        if not math.isfinite(P[r, 3]):
            return False
    if P[3, 0] != 0.0 or P[3, 1] != 0.0 or P[3, 2] != 0.0 or P[3, 3] != 1.0:
        return False
    for r in range(4):
        for c in range(4):
            ER[0, i, r, c] = P[r, c]
    I[_CLOCK, 0] += 1
    I[_CHANGED, i] = I[_CLOCK, 0]
    return True


class RootCache:
    """The arrays and the frame → index map; the tree calls it under its own lock.

    Parameters
    ----------
    root : str
    """

    lookup_kernel = staticmethod(lookup)  # the tree's hot paths call the kernels directly
    set_kernel = staticmethod(set_checked)

    def __init__(self, root: str, capacity: int = 64) -> None:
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
        lookup(self.index[target], self.index[source], self.I, self.ER, out)
        return out

    def root_pose(self, name: str) -> np.ndarray:
        """``T_root_name``."""
        out = np.empty((4, 4))
        root_pose(self.index[name], self.I, self.ER, out)
        return out


key_caches_on_sources(globals(), __file__, "time_cache.py")  # kernels here call others across files
