"""The least distance of a scene with meshes: exact distances only where bounds cannot rule a pair out.

A mesh pair's distance through coal costs about half a millisecond; its lower bounds cost far
less: the distance between the two meshes' bounding boxes (the compiled core, batched over the
configurations) and between their convex hulls (coal's GJK, some microseconds). Containing shapes
are never farther apart than what they contain, so a pair whose bound is positive and not below
the best distance found so far cannot be the closest: its exact distance is skipped. The answer is
the one of computing every pair (the same coal call decides the winning pair).
"""

from __future__ import annotations

import numpy as np

from kinematics.collision.coal_pairs import HULL_SLACK, hull_gap_at, pair_distance_at

__all__ = ["advance_with_bounds", "advancement_steps", "least_with_bounds"]

# The bounds are trusted only this far: a box distance is rounded (and a mesh's extreme vertex
# lies on its box, so the two can be equal), and GJK stops within its tolerance of the hulls'
# distance, from above (HULL_SLACK, as for the hull contact test).
BOX_SLACK = 1e-9  # m


def advancement_steps(d: np.ndarray, close: np.ndarray) -> np.ndarray:
    """The path checker's safe step per configuration: ``min_k d_k / close_k`` over the pairs that
    can close (``close_k > 0``), +inf where none can.

    Parameters
    ----------
    d, close : ndarray, shape (n, p)
        Each pair's distance, and how fast it can close per unit of the path parameter.

    Returns
    -------
    ndarray, shape (n,)
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.min(np.where(close > 0, d / close, np.inf), axis=1, initial=np.inf)


def least_with_bounds(d: np.ndarray, idx: np.ndarray, W: np.ndarray, pk, Tw: np.ndarray, lower: np.ndarray) -> None:
    """Fold the coal pairs (``pk.external_rows``) into the per-configuration least distance.

    Parameters
    ----------
    d, idx, W : ndarray, shapes (n,), (n,), (n, 6)
        The least distance, its row of ``pk.pairs_list`` (-1: none) and witnesses over the other
        pairs; updated in place.
    pk : PackedScene
    Tw : ndarray, shape (n, g, 4, 4)
        Every shape's world pose per configuration.
    lower : ndarray, shape (n, len(pk.external_rows))
        A lower bound of each coal pair's distance (signed) per configuration.
    """
    rows = pk.external_rows
    lower = lower - BOX_SLACK
    for c in range(len(Tw)):
        for j in np.argsort(lower[c], kind="stable"):
            bound = lower[c, j]
            if bound > 0.0 and bound >= d[c]:
                break  # sorted: no later pair can be closer either
            gap = hull_gap_at(pk, Tw[c], rows[j])  # the hulls' distance, a tighter bound (None: no hull)
            if gap is not None:
                gap -= HULL_SLACK
                if gap > 0.0 and gap >= d[c]:
                    continue
            dj, wj = pair_distance_at(pk, Tw[c], rows[j])
            if dj < d[c] or (dj == d[c] and rows[j] < idx[c]):  # ties: the lower row, as argmin does
                d[c], idx[c], W[c] = dj, rows[j], wj


def advance_with_bounds(
    d: np.ndarray, pk, Tw: np.ndarray, lower: np.ndarray, close: np.ndarray, tol: float
) -> np.ndarray:
    """One round of the path checker's advancement where the scene has coal pairs: the step
    ``min_k d_k / close_k`` per configuration, and the coal pairs' distances where they can be
    within ``tol`` or set the step (skipped ones read +inf: at least ``tol`` and no bound on the step).

    Parameters
    ----------
    d : ndarray, shape (n, p)
        Every checked pair's distance, exact for the core's pairs; the coal pairs' columns are
        filled in place.
    pk : PackedScene
    Tw : ndarray, shape (n, g, 4, 4)
    lower : ndarray, shape (n, len(pk.external_rows))
        Lower bounds of the coal pairs' distances.
    close : ndarray, shape (n, p)
        How fast each pair can close per unit of the path parameter.
    tol : float

    Returns
    -------
    ndarray, shape (n,)
        The step of each configuration: the same value as computing every pair.
    """
    rows = pk.external_rows
    d[:, rows] = np.inf
    lower = lower - BOX_SLACK
    step = advancement_steps(d, close)
    speed = close[:, rows]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(speed > 0, lower / speed, np.inf)
    for c in range(len(Tw)):
        for j in np.argsort(ratio[c], kind="stable"):
            if not (lower[c, j] < tol or ratio[c, j] < step[c]):
                continue  # at least tol apart, and it cannot stop the step sooner
            v = speed[c, j]
            gap = hull_gap_at(pk, Tw[c], rows[j])
            if gap is not None:
                gap -= HULL_SLACK
                if gap >= tol and (v <= 0 or gap / v >= step[c]):
                    continue
            dj, _ = pair_distance_at(pk, Tw[c], rows[j])
            d[c, rows[j]] = dj
            if v > 0:
                step[c] = min(step[c], dj / v)
    return step
