"""A scene packed for the queries: shape codes, poses relative to link frames, checked pairs.

Shape ``i``'s world pose in a configuration is ``left[i] @ F[frame_of[i]] @ right[i]``, where ``F``
is the link pose its robot's FK gives in the robot's base, ``left`` the robot's mount in the world
and ``right`` the shape's pose in that link frame; a static shape (``frame_of = -1``) has its
world pose in ``right``. ``rate[i, j]`` bounds how far any point of shape ``i`` moves per radian
of the scene's joint ``j`` (the path checker's conservative advancement).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from kinematics.collision.primitives import BOX
from kinematics.collision.shapes import EXTERNAL, CollisionError, Cylinder
from kinematics.joints import Prismatic

__all__ = ["PackedScene", "pack_scene", "bounding_boxes"]


@dataclass
class PackedScene:
    """A scene in the arrays the queries read (see the module's docstring for the pose rule).

    Attributes
    ----------
    version : int
        The scene tree's version it was packed from (a later edit repacks).
    dof : int
    robots : list of tuple
        Per mounted robot: the robot, its edges ``((frame, from), ...)`` and its first row in ``F``.
    n_frames : int
    frame_parent : ndarray, shape (rows,)
        The row each row's edge starts from (-1: the robot's base).
    kinds, params, bound : ndarray
        Per shape: its code, its size parameters and its bounding-sphere radius.
    frame_of : ndarray
        Per shape: its row in ``F`` (-1: static).
    left, right : ndarray, shape (g, 4, 4)
        Per shape: the mount of its robot in the world and its pose in its link frame.
    pairs_list : list of (int, int)
        Every checked pair of shapes.
    names : list of (str, str)
        Per checked pair, the two bodies' names.
    pairs : ndarray, shape (p, 2)
        The pairs the core answers (both shapes primitive); ``core_rows`` their rows in ``pairs_list``.
    core_rows, external_rows : ndarray
        The rows answered by the core and through coal.
    rate : ndarray, shape (g, dof), or None
        How far any point of a shape moves per unit of each joint; None where a prismatic joint
        makes the bound unknown.
    shapes : list
    boxed : PackedScene or None
        The stand-in of :func:`bounding_boxes`, made on first use.
    chains : tuple or None
        The rows' packed chains for the core's joint-value kernels, made on first use.
    """

    version: int  # the scene tree's version it was packed from
    dof: int
    robots: list[tuple]  # (mounted robot, its edges ((frame, from), ...), its first row in F)
    n_frames: int
    frame_parent: np.ndarray  # (rows,) the row each row's edge starts from, -1: the robot's base
    kinds: np.ndarray
    params: np.ndarray
    bound: np.ndarray
    frame_of: np.ndarray
    left: np.ndarray
    right: np.ndarray
    pairs_list: list[tuple[int, int]]
    names: list[tuple[str, str]]  # per checked pair
    pairs: np.ndarray  # (p, 2) int64, the pairs the core answers (both shapes primitive)
    core_rows: np.ndarray  # their rows in pairs_list
    external_rows: np.ndarray  # rows answered through coal
    rate: np.ndarray | None  # (g, dof), None where a prismatic joint makes the bound unknown
    shapes: list[Any] = field(default_factory=list)
    boxed: Any = None  # the bounding-box stand-in of the coal pairs (bounding_boxes), made on first use
    chains: Any = None  # the rows' packed chains for the core's *_q kernels (queries._chains), made on first use


def _static_below(tree, anchor: str, frame: str) -> bool:
    """No joint on the edges from ``anchor`` down to ``frame`` (an ancestor-or-self of it)."""
    f = frame
    while f != anchor:
        if tree.joint(f) is not None:
            return False
        f = tree.parent(f)
    return True


def pack_scene(scene) -> PackedScene:
    """Pack ``scene`` (its robots, geometry and pair rules) for the queries.

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.

    Returns
    -------
    PackedScene
    """
    tree = scene.tree
    robots: list[tuple[Any, list[str], int]] = []
    frame_rows: dict[tuple[int, str], int] = {}
    G = len(scene.geometry)
    kinds = np.empty(G, dtype=np.int64)
    params = np.zeros((G, 3))
    bound = np.empty(G)
    frame_of = np.full(G, -1, dtype=np.int64)
    left = np.tile(np.eye(4), (G, 1, 1))
    right = np.tile(np.eye(4), (G, 1, 1))
    anchors: list[tuple[int, str] | None] = []
    mounts = {}
    for ri, r in enumerate(scene.robots):
        base = r.prefix + r.robot.base
        mounts[ri] = tree.lookup(scene.root, base)
        robots.append((r, [], 0))
    owner = [(scene._robot_of(g.frame), scene.body(g.frame)) for g in scene.geometry]  # once a shape, not a pair
    for i, g in enumerate(scene.geometry):
        kinds[i], params[i], bound[i] = g.shape.kind, g.shape.params, g.shape.bound
        r = owner[i][0]
        if r is None:
            right[i] = tree.lookup(scene.root, g.frame) @ g.pose
            anchors.append(None)
            continue
        ri = scene.robots.index(r)
        anchor = next(
            a for a in tree.ancestors(g.frame) if a.startswith(r.prefix) and a[len(r.prefix) :] in r.robot.tree
        )
        if not _static_below(tree, anchor, g.frame):
            raise CollisionError(
                f"shape on {g.frame!r}: a joint between it and the robot's link {anchor!r} is not supported"
            )
        local = anchor[len(r.prefix) :]
        key = (ri, local)
        if key not in frame_rows:
            frame_rows[key] = len(frame_rows)
            robots[ri][1].append(local)
        left[i] = mounts[ri]
        right[i] = tree.lookup(anchor, g.frame) @ g.pose
        anchors.append(key)
    # frame rows grouped per robot, robots one after another, each robot's parents first: row k is
    # the edge from its nearest used ancestor (or the robot's base) to its frame, so a link's pose
    # is its parent row's pose times its own edge (one joint of FK per row, not a chain per frame)
    offset = 0
    packed_robots = []
    frame_parent: list[int] = []
    for ri, (r, used, _) in enumerate(robots):
        rt = r.robot.tree
        depth = {f: len(rt.ancestors(f)) for f in used}
        order = sorted(used, key=lambda f: depth[f])
        edges = []
        for k, f in enumerate(order):
            frame_rows[(ri, f)] = offset + k
            up = next((a for a in rt.ancestors(f)[1:] if a in depth), None)
            edges.append((f, r.robot.base if up is None else up))
            frame_parent.append(-1 if up is None else frame_rows[(ri, up)])
        packed_robots.append((r, tuple(edges), offset))
        offset += len(order)
    for i, anchor_key in enumerate(anchors):
        if anchor_key is not None:
            frame_of[i] = frame_rows[anchor_key]
    geo = scene.geometry
    pairs_list = [
        (a, b) for a in range(G) for b in range(a + 1, G) if scene._pair_checked(geo[a], *owner[a], geo[b], *owner[b])
    ]
    names = [(scene.geometry[a].name, scene.geometry[b].name) for a, b in pairs_list]
    prim = np.array([kinds[a] != EXTERNAL and kinds[b] != EXTERNAL for a, b in pairs_list], dtype=bool)
    rows = np.arange(len(pairs_list))
    pairs = np.array([pairs_list[k] for k in rows[prim]], dtype=np.int64).reshape(-1, 2)
    return PackedScene(
        tree.version,
        scene.dof,
        packed_robots,
        offset,
        np.array(frame_parent, dtype=np.int64),
        kinds,
        params,
        bound,
        frame_of,
        np.ascontiguousarray(left),
        np.ascontiguousarray(right),
        pairs_list,
        names,
        pairs,
        rows[prim],
        rows[~prim],
        _rates(scene, anchors, right, bound),
        [g.shape for g in scene.geometry],
    )


def _rates(scene, anchors, right, bound) -> np.ndarray | None:
    """``rate[i, j]``: a bound on the speed of any point of shape i per unit speed of joint j.

    A revolute joint moves a point at |ω|·(its distance from the axis); that distance is at most
    the chain of distances between consecutive axis points down to the link (each fixed within
    one body) plus the shape's centre from the last axis point plus the shape's bounding radius.
    """
    rate = np.zeros((len(scene.geometry), scene.dof))
    for ri, r in enumerate(scene.robots):
        robot = r.robot
        T0 = robot.fk_all(np.zeros(robot.dof))
        index = {n: k for k, n in enumerate(robot.joint_names)}
        for i, key in enumerate(anchors):
            if key is None or key[0] != ri:
                continue
            chain = [a for a in robot.tree.ancestors(key[1])[::-1] if robot.tree.joint(a) is not None]
            points, cols = [], []
            for f in chain:
                j = robot.tree.joint(f)
                if j.dof == 0:
                    continue
                if isinstance(j, Prismatic):
                    return None
                src, mult = (j.mimic[0], abs(j.mimic[1])) if j.mimic else (j.name, 1.0)
                points.append((T0[f] @ np.append(getattr(j, "point", np.zeros(3)), 1.0))[:3])
                cols.append((r.start + index[src], mult))
            if not points:
                continue
            centre = (T0[key[1]] @ right[i] @ [0, 0, 0, 1.0])[:3]
            links = [np.linalg.norm(points[k + 1] - points[k]) for k in range(len(points) - 1)]
            tail = np.linalg.norm(centre - points[-1]) + (bound[i] if np.isfinite(bound[i]) else 0.0)
            reach = np.cumsum([tail, *links[::-1]])[::-1]  # from joint k to the shape's far side
            for (col, mult), R in zip(cols, reach):
                rate[i, col] += mult * R
    return rate


def _local_box(shape) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half extents of a coal shape's box in its own frame (a mesh's vertices' bounds)."""
    if isinstance(shape, Cylinder):
        return np.zeros(3), np.array([shape.radius, shape.radius, 0.5 * shape.length])
    v = np.asarray(shape.vertices, dtype=float)
    if len(v) == 0:
        return np.zeros(3), np.zeros(3)
    lo, hi = v.min(0), v.max(0)
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def bounding_boxes(pk: PackedScene) -> PackedScene:
    """``pk`` with each coal shape (mesh, cylinder) replaced by its box in its own frame, and the coal
    pairs as the pairs: the core's distance between the stand-ins bounds the true one from below, so
    a pair whose boxes are apart by more than a margin cannot be within it (kept in ``pk.boxed``).

    Parameters
    ----------
    pk : PackedScene

    Returns
    -------
    PackedScene
    """
    if pk.boxed is not None:
        return pk.boxed
    kinds, params, bound, right = pk.kinds.copy(), pk.params.copy(), pk.bound.copy(), pk.right.copy()
    for i in np.flatnonzero(kinds == EXTERNAL):
        c, h = _local_box(pk.shapes[i])
        kinds[i], params[i] = BOX, h
        centre = np.eye(4)
        centre[:3, 3] = c
        right[i] = right[i] @ centre
        bound[i] = float(np.linalg.norm(h))  # about the box's centre, the stand-in's origin
    pairs = np.array([pk.pairs_list[k] for k in pk.external_rows], dtype=np.int64).reshape(-1, 2)
    pk.boxed = replace(pk, kinds=kinds, params=params, bound=bound, right=right, pairs=pairs, boxed=None)
    return pk.boxed
