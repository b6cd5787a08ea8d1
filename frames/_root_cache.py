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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._checks import orthonormal_columns

__all__ = ["RootCache"]

_orthonormal = njit(cache=True, inline="always")(orthonormal_columns)  # the tree's own test, compiled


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
def _root(i, par, E, R, stamp, changed, clock):
    """Make ``R[i]`` fresh, recomputing the stale part of its path from the root down."""
    if i == 0 or _fresh(i, par, stamp, changed):
        return
    d = 0
    a = i
    while a > 0:
        d += 1
        a = par[a]
    path = np.empty(d, np.int64)
    a = i
    for k in range(d):
        path[k] = a
        a = par[a]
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
        clock[0] += 1
        stamp[n] = clock[0]
        m = clock[0]  # the children below see this frame as changed no later than now


@njit(cache=True)
def lookup(t, s, par, E, R, stamp, changed, clock, out):
    """``out = R[t]⁻¹ · R[s]`` (``T_target_source``), both made fresh first."""
    _root(t, par, E, R, stamp, changed, clock)
    _root(s, par, E, R, stamp, changed, clock)
    A, B = R[t], R[s]
    for r in range(3):
        for c in range(3):
            out[r, c] = A[0, r] * B[0, c] + A[1, r] * B[1, c] + A[2, r] * B[2, c]
        out[r, 3] = A[0, r] * (B[0, 3] - A[0, 3]) + A[1, r] * (B[1, 3] - A[1, 3]) + A[2, r] * (B[2, 3] - A[2, 3])
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(cache=True)
def root_pose(i, par, E, R, stamp, changed, clock, out):
    """``out = R[i]`` (``T_root_i``), made fresh first."""
    _root(i, par, E, R, stamp, changed, clock)
    for r in range(4):
        for c in range(4):
            out[r, c] = R[i, r, c]


@njit(cache=True)
def set_checked(i, P, E, changed, clock, tol):
    """Write the rigid ``P`` as frame ``i``'s edge and stamp it; False (nothing written) if it is not rigid.

    The test of :func:`frames.tree._check_pose`: orthonormal columns within ``tol`` (a NaN fails
    every comparison), a finite translation, a last row of exactly 0 0 0 1.
    """
    if not _orthonormal(P[0, 0], P[1, 0], P[2, 0], P[0, 1], P[1, 1], P[2, 1], P[0, 2], P[1, 2], P[2, 2], tol):
        return False
    for r in range(3):
        if not math.isfinite(P[r, 3]):
            return False
    if P[3, 0] != 0.0 or P[3, 1] != 0.0 or P[3, 2] != 0.0 or P[3, 3] != 1.0:
        return False
    for r in range(4):
        for c in range(4):
            E[i, r, c] = P[r, c]
    clock[0] += 1
    changed[i] = clock[0]
    return True


class RootCache:
    """The arrays and the frame → index map; the tree calls it under its own lock.

    Parameters
    ----------
    root : str
    """

    def __init__(self, root: str, capacity: int = 64) -> None:
        self.index: dict[str, int] = {root: 0}
        self._free: list[int] = []
        self._n = 1
        self.par = np.full(capacity, -1, np.int64)
        self.E = np.zeros((capacity, 4, 4))
        self.R = np.zeros((capacity, 4, 4))
        self.E[0] = self.R[0] = np.eye(4)
        self.R[:, 3, 3] = 1.0  # the kernel writes rows 0-2 of R only
        self.stamp = np.zeros(capacity, np.int64)
        self.changed = np.zeros(capacity, np.int64)
        self.stamp[0] = 1
        self.clock = np.ones(1, np.int64)

    def _tick(self) -> int:
        self.clock[0] += 1
        return int(self.clock[0])

    def _grow(self) -> None:
        cap = 2 * len(self.par)
        for name in ("par", "E", "R", "stamp", "changed"):
            old = getattr(self, name)
            new = np.zeros((cap,) + old.shape[1:], old.dtype)
            new[: len(old)] = old
            if name == "R":
                new[len(old) :, 3, 3] = 1.0
            setattr(self, name, new)

    def add(self, name: str, parent: str, edge: np.ndarray) -> None:
        """A new frame under ``parent`` with edge ``edge (4, 4)``."""
        if self._free:
            i = self._free.pop()
        else:
            if self._n == len(self.par):
                self._grow()
            i = self._n
            self._n += 1
        self.index[name] = i
        self.par[i] = self.index[parent]
        self.E[i] = edge
        self.stamp[i] = 0
        self.changed[i] = self._tick()

    def add_many(self, names, parents, edges) -> None:
        """Frames ``names`` under ``parents`` (a parent may come earlier in ``names``), edges ``(n, 4, 4)``."""
        for name, parent, e in zip(names, parents, edges):
            self.add(name, parent, e)

    def set_edge(self, name: str, edge: np.ndarray) -> None:
        """Frame ``name``'s edge is now ``edge (4, 4)``."""
        i = self.index[name]
        self.E[i] = edge
        self.changed[i] = self._tick()

    def set_pose(self, i: int, pose: np.ndarray, tol: float) -> bool:
        """Check and write a fixed frame's pose; False when it is not rigid (nothing written)."""
        return bool(set_checked(i, pose, self.E, self.changed, self.clock, tol))

    def reparent(self, name: str, parent: str) -> None:
        """``name`` now hangs under ``parent`` (its subtree goes stale through the stamp)."""
        i = self.index[name]
        self.par[i] = self.index[parent]
        self.changed[i] = self._tick()

    def remove(self, names) -> None:
        """Frames that left the tree: their slots are reused by frames added later."""
        for n in names:
            i = self.index.pop(n)
            self.par[i] = -1
            self._free.append(i)

    def lookup(self, target: str, source: str) -> np.ndarray:
        """``T_target_source``."""
        out = np.empty((4, 4))
        lookup(
            self.index[target], self.index[source], self.par, self.E, self.R, self.stamp, self.changed, self.clock, out
        )
        return out

    def root_pose(self, name: str) -> np.ndarray:
        """``T_root_name``."""
        out = np.empty((4, 4))
        root_pose(self.index[name], self.par, self.E, self.R, self.stamp, self.changed, self.clock, out)
        return out
