"""Paths checked before they run: straight joint-space segments, by conservative advancement.

Along a segment ``q(s) = q0 + s·(q1 − q0)``, no point of shape ``i`` moves farther than
``Σ_j rate[i, j]·|q1_j − q0_j|`` per unit of ``s`` (:mod:`kinematics.collision.packed`). So
where a pair is ``d`` apart, it cannot touch before ``s + d / (that bound for both shapes)``: the
checker steps there, every segment of the path at once, and nothing between samples is missed.
A pair closer than ``tol`` counts as contact; ``first`` is reported in waypoint units (2.37: 37%
along the third segment).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinematics.collision.queries import _flat, _pair_distances
from kinematics.collision.shapes import CollisionError

__all__ = ["PathCheck", "check_path"]


@dataclass
class PathCheck:
    """The answer of :func:`check_path`.

    Attributes
    ----------
    ok : bool
        No checked pair comes within ``tol`` anywhere along the path.
    first : float or None
        The first contact as a path parameter in waypoint units (``k + s``: the fraction ``s``
        along segment ``k``), None when ``ok``.
    pair : tuple of str or None
        The names of the pair in contact there.
    queries : int
        Configurations whose distances were computed (the cost).

    Attributes
    ----------
    ok : bool
    first : float, optional
    pair : tuple[str, str], optional
    queries : int
    """

    ok: bool
    first: float | None
    pair: tuple[str, str] | None
    queries: int

    def __bool__(self) -> bool:
        return self.ok


def _round(pk, qs: np.ndarray, close: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """One advancement round at the configurations ``qs``: every pair's distance (coal pairs that
    can neither touch nor set the step read +inf) and each configuration's step."""
    from kinematics.collision.least import advance_with_bounds, advancement_steps

    if not len(pk.external_rows):
        d, _ = _pair_distances(pk, qs, False)
        return d, advancement_steps(d, close)
    from kinematics.collision.queries import _coal_lower_bounds

    d, Tw, lower = _coal_lower_bounds(pk, qs)
    return d, advance_with_bounds(d, pk, Tw, lower, close, tol)


def check_path(scene, waypoints, tol: float = 1e-4, max_steps: int = 100_000) -> PathCheck:
    """Check the straight joint-space segments between ``waypoints (k, dof)``.

    Parameters
    ----------
    scene : Scene
        The cell.
    waypoints : (k, dof) array_like, or a ``kinematics.trajectory`` result (its ``.q``)
    tol : float
        A clearance below this counts as contact (metres); the steps shrink towards it near contact.
    max_steps : int
        A bound on the advancement rounds (each round checks every unfinished segment once).
    """
    q = getattr(waypoints, "q", waypoints)
    flat, lead = _flat(scene, q)
    if len(lead) != 1 or len(flat) < 1:
        raise CollisionError(f"check_path takes waypoints shaped (k, {scene.dof}), got shape {np.shape(q)}")
    if not (np.isfinite(tol) and tol > 0):
        raise CollisionError(f"check_path: tol must be a positive clearance in metres, got {tol!r}")
    pk = scene.compiled()
    if pk.rate is None:
        raise CollisionError(
            "check_path: a prismatic joint in the scene has no motion bound yet; sample the path instead"
        )
    P = len(pk.pairs_list)
    if P == 0:
        return PathCheck(True, None, None, 0)
    if len(flat) == 1:
        flat = np.vstack([flat, flat])
    q0, dq = flat[:-1], np.diff(flat, axis=0)
    a, b = np.array(pk.pairs_list).T
    # per segment and pair: how fast the pair can close per unit of s
    speed = np.abs(dq) @ pk.rate.T  # (segments, shapes)
    close = speed[:, a] + speed[:, b]  # (segments, pairs)
    s = np.zeros(len(q0))
    todo = np.arange(len(q0))
    hit_s = np.full(len(q0), np.inf)
    hit_pair = np.full(len(q0), -1)
    queries = 0
    for _ in range(max_steps):
        if len(todo) == 0:
            break
        d, step = _round(pk, q0[todo] + s[todo, None] * dq[todo], close[todo], tol)
        queries += len(todo)
        k = d.argmin(1)
        dmin = d[np.arange(len(todo)), k]
        touching = dmin < tol
        hit_s[todo[touching]], hit_pair[todo[touching]] = s[todo[touching]], k[touching]
        s[todo] = s[todo] + step
        todo = todo[~touching & (s[todo] < 1.0)]
    else:
        raise CollisionError(f"check_path: not settled after {max_steps} rounds (a pair grazing within tol={tol}?)")
    if not np.isfinite(hit_s).any():
        return PathCheck(True, None, None, queries)
    seg = int(np.argmax(np.isfinite(hit_s)))
    return PathCheck(False, seg + float(hit_s[seg]), pk.names[hit_pair[seg]], queries)
