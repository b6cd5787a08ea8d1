"""Collision queries of a scene, batched over configurations ``q (..., dof)``.

The compiled core answers every pair of primitives (one call for the whole batch, threads over
configurations, bounding spheres first); without it numpy runs the same formulas
(:mod:`kinematics.collision.primitives`), vectorized over the batch. Pairs with a cylinder or a
mesh go through coal, one configuration at a time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frames.backend import core, kernel_array, threads
from kinematics.collision.packed import bounding_boxes
from kinematics.collision.primitives import pair_distance
from kinematics.collision.shapes import CollisionError

CHUNK = 8192  # configurations per pass: their link poses (a few MB) stay in the last-level cache
PARALLEL_FROM = 64  # configurations from which the pair kernels run on threads (a thread costs ~20 µs)

__all__ = [
    "DistanceResult",
    "collision_free",
    "colliding_pairs",
    "distance",
    "in_collision",
    "pair_distances",
    "world_poses",
]


@dataclass
class DistanceResult:
    """The least signed distance over the checked pairs, per configuration.

    Attributes
    ----------
    distance : ndarray (...)
        Positive apart, minus the deepest penetration when something overlaps; ``inf`` when the
        scene checks no pair.
    index : ndarray (...) of int
        The pair's row in ``pairs`` (-1 with no pair).
    pairs : list of (str, str)
        The names of every checked pair.
    points : ndarray (..., 2, 3)
        Witness points in the world, on the first and the second shape of the pair.

    Attributes
    ----------
    distance, index : ndarray
    pairs : list
    points : ndarray
    """

    distance: np.ndarray
    index: np.ndarray
    pairs: list
    points: np.ndarray

    @property
    def pair(self):
        """The closest pair's names: a tuple for one configuration, an object array for a batch."""
        if self.index.ndim == 0:
            return self.pairs[int(self.index)] if self.index >= 0 else None
        out = np.empty(self.index.shape, dtype=object)
        for k, i in np.ndenumerate(self.index):
            out[k] = self.pairs[i] if i >= 0 else None
        return out


def _flat(scene, q) -> tuple[np.ndarray, tuple[int, ...]]:
    dof = scene.dof
    try:
        a = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise CollisionError(f"q must be numbers (..., {dof}) in the order {scene.joint_names}, got {q!r}") from None
    if a.ndim == 0 or a.shape[-1] != dof:
        raise CollisionError(f"q must be shaped (..., {dof}) (joints {scene.joint_names}), got shape {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        where = np.argwhere(bad)[0]
        raise CollisionError(
            f"q{list(where[:-1]) if a.ndim > 1 else ''}: joint {scene.joint_names[where[-1]]!r} is {a[tuple(where)]!r};"
            " joint values must be finite"
        )
    lead = a.shape[:-1]
    return np.ascontiguousarray(a.reshape(math.prod(lead), dof)), lead


def _frames(pk, flat: np.ndarray) -> np.ndarray:
    """Each row's edge (a link from its parent row, or from the robot's base): ``(rows, n, 4, 4)``."""
    F = np.empty((pk.n_frames, len(flat), 4, 4))
    for r, edges, start in pk.robots:
        if edges:  # q was checked by _flat: the robot's own report of a bad row is not needed
            r.robot.chain_poses(
                np.ascontiguousarray(flat[:, r.start : r.stop]),
                edges,
                F[start : start + len(edges)],
                parallel_from=2048,
            )
    return F


def _compose(pk, F: np.ndarray) -> np.ndarray:
    """Link poses in their robots' bases from the edges (numpy; the core does this per configuration)."""
    L = F.copy()
    for row, parent in enumerate(pk.frame_parent):
        if parent >= 0:
            L[row] = L[parent] @ F[row]
    return L


def world_poses(scene, q) -> np.ndarray:
    """Every shape's world pose, ``(..., g, 4, 4)``.

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.
    q : array_like, shape (..., dof)
        Joint values (rad; m for a prismatic joint).

    Returns
    -------
    ndarray
    """
    pk = scene.compiled()
    flat, lead = _flat(scene, q)
    return _world(pk, _frames(pk, flat), len(flat)).reshape(lead + (len(pk.kinds), 4, 4))


def _world(pk, F: np.ndarray, n: int) -> np.ndarray:
    W = np.broadcast_to(pk.right, (n,) + pk.right.shape).copy()
    moving = pk.frame_of >= 0
    if moving.any():
        Fg = _compose(pk, F)[pk.frame_of[moving]]  # (gm, n, 4, 4)
        W[:, moving] = np.swapaxes((pk.left[moving, None] @ Fg) @ pk.right[moving, None], 0, 1)
    return W


def _chains(pk) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The robots' packed chains of every row's edge, one after another, where each starts and
    which columns of q it reads (``(first, count)`` per row), for the core's ``*_q`` kernels."""
    if pk.chains is None:
        packs, offsets, cols = [], [0], []
        for r, edges, _start in pk.robots:
            if edges:
                P, off = r.robot._chains_plan(tuple(edges))
                packs.append(P)
                offsets.extend(offsets[-1] + off[1:])
                cols.extend([(r.start, r.stop - r.start)] * len(edges))
        pk.chains = (
            np.concatenate(packs) if packs else np.zeros(0),
            np.array(offsets, dtype=np.int64),
            np.array(cols, dtype=np.int64).reshape(-1, 2),
        )
    return pk.chains


def _q_args(pk, flat: np.ndarray) -> tuple:
    """The arguments of the core's ``*_q`` kernels: joint values in, edges computed block by block."""
    return (kernel_array(flat), *_chains(pk), *_args(pk, None, len(flat))[1:-1])


def _args(pk, F, n):
    return (
        None if F is None else kernel_array(F.reshape(pk.n_frames, n, 16)),
        pk.frame_parent,
        pk.frame_of,
        pk.left,
        pk.right,
        pk.kinds,
        pk.params,
        pk.bound,
        pk.pairs,
        n,
    )


def pair_distances(scene, q, witnesses: bool = False):
    """Every checked pair's signed distance, ``(..., p)`` (and witness points ``(..., p, 2, 3)``).

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.
    q : array_like, shape (..., dof)
        Joint values (rad; m for a prismatic joint).
    witnesses : bool, optional
    """
    pk = scene.compiled()
    flat, lead = _flat(scene, q)
    d, W = _pair_distances(pk, flat, witnesses)
    P = len(pk.pairs_list)
    return (d.reshape(lead + (P,)), W.reshape(lead + (P, 2, 3))) if witnesses else d.reshape(lead + (P,))


def _pair_distances(pk, flat: np.ndarray, witnesses: bool, external: bool = True, F=None):
    n, P = len(flat), len(pk.pairs_list)
    c = core()
    if F is None and (c is None or len(pk.external_rows)):  # the core's *_q kernels make their own
        F = _frames(pk, flat)
    d = np.empty((n, P))
    W = np.empty((n, P, 6)) if witnesses else None
    if c is not None and len(pk.pairs):
        dc = np.empty((n, len(pk.pairs)))
        Wc = np.empty((n, len(pk.pairs), 6)) if witnesses else None
        if F is None:
            c.collision_distances_q(*_q_args(pk, flat), dc, Wc, threads() if n >= PARALLEL_FROM else 1)
        else:
            c.collision_distances(*_args(pk, F, n), dc, Wc, threads() if n >= PARALLEL_FROM else 1)
        d[:, pk.core_rows] = dc
        if W is not None:
            W[:, pk.core_rows] = Wc
    Tw = None  # world poses, computed once for whichever path needs them
    if c is None and len(pk.pairs):
        Tw = _world(pk, F, n)
        for k, (a, b) in zip(pk.core_rows, pk.pairs):
            dk, wa, wb = pair_distance(pk.kinds[a], Tw[:, a], pk.params[a], pk.kinds[b], Tw[:, b], pk.params[b])
            d[:, k] = dk
            if W is not None:
                W[:, k, :3], W[:, k, 3:] = wa, wb
    if external and len(pk.external_rows):
        from kinematics.collision.coal_pairs import external_distances

        Tw = _world(pk, F, n) if Tw is None else Tw
        de, We = external_distances(pk, Tw, pk.external_rows)
        d[:, pk.external_rows] = de
        if W is not None:
            W[:, pk.external_rows] = We
    return d, W


def in_collision(scene, q, margin: float = 0.0) -> np.ndarray:
    """Whether any checked pair is within ``margin`` of contact, bool ``(...)``.

    Parameters
    ----------
    scene : Scene
        The cell.
    q : (..., dof) array_like
        The scene's joint values (robots in the order added).
    margin : float
        A clearance that counts as contact (0: touching or overlapping).
    """
    pk = scene.compiled()
    flat, lead = _flat(scene, q)
    if core() is not None and not len(pk.external_rows):  # the core blocks the batch itself
        return _any_contact(pk, flat, float(margin)).reshape(lead)
    out = np.empty(len(flat), dtype=bool)
    for s in range(0, len(flat), CHUNK):  # the link poses of a chunk stay in cache
        out[s : s + CHUNK] = _any_contact(pk, flat[s : s + CHUNK], float(margin))
    return out.reshape(lead)


def _any_contact(pk, flat: np.ndarray, margin: float) -> np.ndarray:
    """Whether any checked pair is within ``margin``, bool ``(n,)``: the core's early exit where
    every pair is primitive, the table of :func:`_pair_contacts` otherwise."""
    c = core()
    if c is None:
        return np.asarray(_pair_contacts(pk, flat, margin).any(-1))
    n = len(flat)
    hit = np.zeros(n, dtype=bool)
    if not len(pk.external_rows):  # primitives alone: the edges never leave the core's cache
        if len(pk.pairs):
            c.collision_any_q(*_q_args(pk, flat), margin, hit, threads() if n >= PARALLEL_FROM else 1)
        return hit
    F = _frames(pk, flat)
    if len(pk.pairs):
        c.collision_any(*_args(pk, F, n), margin, hit, threads() if n >= PARALLEL_FROM else 1)
    # coal only where the bounding boxes meet, and only until a contact is found
    from kinematics.collision.coal_pairs import external_contacts

    near = _external_candidates(c, pk, F, n, margin)
    todo = np.flatnonzero(near.any(1) & ~hit)  # world poses only where coal has work
    if len(todo):
        Tw = _world(pk, F[:, todo], len(todo))
        hit[todo] |= external_contacts(pk, Tw, pk.external_rows, margin, near[todo], any_pair=True)
    return hit


def _external_candidates(c, pk, F: np.ndarray, n: int, margin: float) -> np.ndarray:
    """Per configuration and coal pair, whether the pair's bounding boxes are within ``margin``
    (the core ``c``'s box test; without the core the bounding spheres decide)."""
    boxed = bounding_boxes(pk)
    args = list(_args(boxed, F, n))
    near = np.zeros((n, len(boxed.pairs)), dtype=bool)
    hit = np.zeros(n, dtype=bool)
    for j in range(len(boxed.pairs)):  # a pair at a time: the boolean kernel (separating axes), not distances
        args[8] = boxed.pairs[j : j + 1]
        hit[:] = False
        c.collision_any(*args, margin, hit, threads() if n >= PARALLEL_FROM else 1)
        near[:, j] = hit
    return near


def _pair_contacts(pk, flat: np.ndarray, margin: float) -> np.ndarray:
    """Per configuration and checked pair: within ``margin`` of contact, bool ``(n, p)`` (primitives
    by their distances, cylinders and meshes by coal's ``collide`` after bounding spheres)."""
    n = len(flat)
    F = _frames(pk, flat)
    hit = np.zeros((n, len(pk.pairs_list)), dtype=bool)
    if len(pk.pairs):
        d, _ = _pair_distances(pk, flat, False, external=False, F=F)
        hit[:, pk.core_rows] = d[:, pk.core_rows] <= margin
    if len(pk.external_rows):
        from kinematics.collision.coal_pairs import external_contacts

        c = core()
        near = None if c is None else _external_candidates(c, pk, F, n, margin)
        hit[:, pk.external_rows] = external_contacts(pk, _world(pk, F, n), pk.external_rows, margin, near)
    return hit


def colliding_pairs(scene, q, margin: float = 0.0) -> set[tuple[str, str]]:
    """The names of the pairs within ``margin`` of contact at one configuration ``q (dof,)``.

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.
    q : array_like, shape (..., dof)
        Joint values (rad; m for a prismatic joint).
    margin : float, optional
        A clearance that counts as contact (m).

    Returns
    -------
    set[tuple[str, str]]
    """
    pk = scene.compiled()
    flat, lead = _flat(scene, q)
    if lead != ():
        raise CollisionError(
            f"colliding_pairs takes one configuration ({scene.dof} values), got shape {lead + (scene.dof,)}"
        )
    hit = _pair_contacts(pk, flat, float(margin))[0]
    return {pk.names[k] for k in np.flatnonzero(hit)}


def distance(scene, q) -> DistanceResult:
    """The least signed distance over the checked pairs, its pair and witness points (batched).

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.
    q : array_like, shape (..., dof)
        Joint values (rad; m for a prismatic joint).

    Returns
    -------
    DistanceResult
    """
    pk = scene.compiled()
    flat, lead = _flat(scene, q)
    n = len(flat)
    c = core()
    if c is not None and len(pk.external_rows) == 0:
        d = np.full(n, np.inf)
        idx = np.full(n, -1, dtype=np.int64)
        W = np.full((n, 6), np.nan)
        if len(pk.pairs):
            c.collision_least_q(*_q_args(pk, flat), d, idx, W, threads() if n >= PARALLEL_FROM else 1)
            idx = np.where(idx >= 0, pk.core_rows[np.maximum(idx, 0)], -1)
    else:
        d, idx, W = _least_with_coal(c, pk, flat)
    return DistanceResult(d.reshape(lead), idx.reshape(lead), list(pk.names), W.reshape(lead + (2, 3)))


def _least_with_coal(c, pk, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`distance` of a scene with coal pairs: the primitives exactly, then the coal pairs in the
    order of their lower bounds (bounding boxes through the core, else bounding spheres), each only
    where its bounds cannot rule it out (:mod:`kinematics.collision.least`)."""
    from kinematics.collision.least import least_with_bounds

    n = len(flat)
    F = _frames(pk, flat)
    d, idx, W = np.full(n, np.inf), np.full(n, -1, dtype=np.int64), np.full((n, 6), np.nan)
    if len(pk.core_rows):
        D, Wall = _pair_distances(pk, flat, True, external=False, F=F)
        k = pk.core_rows[D[:, pk.core_rows].argmin(1)]
        d, idx, W = D[np.arange(n), k], k.astype(np.int64), Wall[np.arange(n), k]
    if not len(pk.external_rows):  # the numpy path of a primitive scene
        return d, idx, W
    Tw = _world(pk, F, n)
    least_with_bounds(d, idx, W, pk, Tw, _lower(c, pk, F, Tw))
    return d, idx, W


def _lower(c, pk, F: np.ndarray, Tw: np.ndarray) -> np.ndarray:
    """Lower bounds of the coal pairs' signed distances ``(n, len(pk.external_rows))``: their bounding
    boxes' distances through the core ``c``, else their bounding spheres'."""
    n = len(Tw)
    if c is not None:
        boxed = bounding_boxes(pk)
        lower = np.empty((n, len(boxed.pairs)))
        c.collision_distances(*_args(boxed, F, n), lower, None, threads() if n >= PARALLEL_FROM else 1)
        return lower
    from kinematics.collision.coal_pairs import sphere_gaps

    return sphere_gaps(pk, Tw, pk.external_rows)


def _coal_lower_bounds(pk, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the path checker: every pair's distance with the core's pairs exact (the coal pairs'
    columns to be filled), the shapes' world poses and the coal pairs' lower bounds."""
    F = _frames(pk, flat)
    d, _ = _pair_distances(pk, flat, False, external=False, F=F)
    Tw = _world(pk, F, len(flat))
    return d, Tw, _lower(core(), pk, F, Tw)


def collision_free(scene, q, robot=None) -> np.ndarray:
    """``~in_collision(q)`` for the IK helpers: ``q (..., dof)`` of a scene holding ``robot`` alone.

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.
    q : array_like, shape (..., dof)
        Joint values (rad; m for a prismatic joint).
    robot : Robot, optional
        The model (built once).

    Returns
    -------
    ndarray
    """
    if robot is not None and (len(scene.robots) != 1 or scene.robots[0].robot.dof != robot.dof):
        raise CollisionError(
            f"scene= for IK must hold this robot alone ({robot.dof} joints); it holds "
            f"{len(scene.robots)} robot(s) with {scene.dof} joints"
        )
    return ~in_collision(scene, q)
