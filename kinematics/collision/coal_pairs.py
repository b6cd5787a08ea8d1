"""Pairs with a cylinder or a mesh, answered by coal (pinocchio's collision library).

coal has no batched call, so this runs one configuration and one pair at a time; the primitives
(the compiled core) are the fast path. ``pip install "framekin[collision]"`` brings coal.
"""

from __future__ import annotations

import numpy as np

from kinematics.collision.shapes import CollisionError, Mesh, spans_volume

__all__ = ["coal_geometry", "coal_hull", "external_contacts", "external_distances", "hull_gap_at", "pair_distance_at"]

_cache: dict[int, tuple] = {}  # id(shape) -> (shape, coal geometry)


def _coal():
    try:
        import coal
    except ImportError:
        raise CollisionError('cylinders and meshes need coal: pip install "framekin[collision]"') from None
    return coal


def coal_geometry(shape):
    """The coal object for one of framekin's shapes (kept per shape object).

    Parameters
    ----------
    shape : Shape
        A collision shape.
    """
    key = id(shape)
    if key in _cache:
        return _cache[key][1]
    coal = _coal()
    kind = type(shape).__name__
    if kind == "Sphere":
        g = coal.Sphere(shape.radius)
    elif kind == "Capsule":
        g = coal.Capsule(shape.radius, shape.length)
    elif kind == "Box":
        g = coal.Box(*shape.size)
    elif kind == "Cylinder":
        g = coal.Cylinder(shape.radius, shape.length)
    elif kind == "HalfSpace":
        g = coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    elif isinstance(shape, Mesh):
        g = _load_mesh(coal, shape)
        if shape.convex:  # Mesh refuses convex=True for flat vertices when it is made
            g = _convex_hull(coal, g)
    else:
        raise CollisionError(f"no coal geometry for {shape!r}")
    _cache[key] = (shape, g)  # the shape is kept alive with its id, so the id is never reused
    return g


def coal_hull(shape):
    """The convex hull of a non-convex mesh as a coal shape (kept per shape object), or None for
    every other shape: two hulls apart prove their meshes apart, in a few microseconds where the
    meshes' own test takes tens.

    Parameters
    ----------
    shape : Shape
        A collision shape.
    """
    if not isinstance(shape, Mesh) or shape.convex:
        return None
    key = ("hull", id(shape))
    if key not in _hulls:
        mesh = coal_geometry(shape)  # the triangles coal already holds (the file is read once)
        # a flat mesh has no hull with a volume: no shortcut, the mesh itself decides
        hull = _convex_hull(_coal(), mesh) if spans_volume(np.asarray(mesh.vertices())) else None
        _hulls[key] = (shape, hull)
    return _hulls[key][1]


def _load_mesh(coal, shape):
    """coal reads the file itself, as pinocchio does: the same triangles, the same answers."""
    return coal.MeshLoader().load(str(shape.path), np.broadcast_to(np.asarray(shape.scale, dtype=float), (3,)).copy())


def _convex_hull(coal, mesh):
    """qhull's hull of a coal mesh's vertices. (coal's buildConvexRepresentation(False) keeps every
    vertex with the triangles as neighbours: on a non-convex mesh its support search stops at a
    local maximum and GJK reports shapes apart that touch.)"""
    v = np.asarray(mesh.vertices(), dtype=float)
    if not spans_volume(v):  # coal's qhull call crashes the process on such points
        raise CollisionError(f"{len(v)} vertices in one plane or on one line have no convex hull")
    points = coal.StdVec_Vec3s()
    points.extend(list(v))
    return coal.Convex.convexHull(points, False, None)


_hulls: dict[tuple, tuple] = {}  # ("hull", id(shape)) -> (shape, its convex hull in coal)
# m: what a hull test adds to the caller's margin (and a hull distance is trusted to), so that GJK's
# tolerance never hides a contact
HULL_SLACK = 1e-5


def _placed(coal, T: np.ndarray):
    """coal's placement of a 4x4 pose."""
    return coal.Transform3s(T[:3, :3], T[:3, 3])


def external_distances(pk, Tw: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distances ``(n, len(rows))`` and witnesses ``(n, len(rows), 6)`` through coal.

    Parameters
    ----------
    pk : object
    Tw, rows : ndarray

    Returns
    -------
    tuple[ndarray, ndarray]
    """
    n = len(Tw)
    d = np.empty((n, len(rows)))
    W = np.empty((n, len(rows), 6))
    for j, row in enumerate(rows):
        for c in range(n):
            d[c, j], W[c, j] = pair_distance_at(pk, Tw[c], row)
    return d, W


def pair_distance_at(pk, T: np.ndarray, row: int) -> tuple[float, np.ndarray]:
    """coal's signed distance of the pair in row ``row`` of ``pk.pairs_list`` at one configuration
    (``T (g, 4, 4)``, every shape's world pose) and its witness points ``(6,)``.

    Parameters
    ----------
    pk : PackedScene
    T : ndarray, shape (g, 4, 4)
    row : int

    Returns
    -------
    tuple[float, ndarray]
    """
    coal = _coal()
    a, b = pk.pairs_list[row]
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    res = coal.DistanceResult()
    d = coal.distance(
        coal_geometry(pk.shapes[a]), _placed(coal, T[a]), coal_geometry(pk.shapes[b]), _placed(coal, T[b]), req, res
    )
    return d, np.concatenate([res.getNearestPoint1(), res.getNearestPoint2()])


def hull_gap_at(pk, T: np.ndarray, row: int) -> float | None:
    """The distance between the convex hulls of the pair in row ``row`` at one configuration (a lower
    bound of the meshes' distance when positive), or None when neither shape is a non-convex mesh.

    Parameters
    ----------
    pk : PackedScene
    T : ndarray, shape (g, 4, 4)
    row : int

    Returns
    -------
    float or None
    """
    a, b = pk.pairs_list[row]
    hulls = _hull_pair(pk, a, b)
    if hulls is None:
        return None
    coal = _coal()
    return coal.distance(
        hulls[0], _placed(coal, T[a]), hulls[1], _placed(coal, T[b]), coal.DistanceRequest(), coal.DistanceResult()
    )


def _hull_pair(pk, a: int, b: int) -> tuple | None:
    """The two shapes as coal sees them with each non-convex mesh replaced by its hull, or None
    when neither has a hull (then the hulls would decide nothing the shapes do not)."""
    ha, hb = coal_hull(pk.shapes[a]), coal_hull(pk.shapes[b])
    if ha is None and hb is None:
        return None
    return (coal_geometry(pk.shapes[a]) if ha is None else ha, coal_geometry(pk.shapes[b]) if hb is None else hb)


def sphere_gaps(pk, Tw: np.ndarray, rows) -> np.ndarray:
    """The bounding spheres' gaps ``(n, len(rows))`` of the pairs in ``rows`` of ``pk.pairs_list``: a
    lower bound of each pair's distance (``-inf`` with a half-space, whose bound is infinite).

    Parameters
    ----------
    pk : PackedScene
    Tw : ndarray, shape (n, g, 4, 4)
        Every shape's world pose in each configuration.
    rows : array_like of int

    Returns
    -------
    ndarray
    """
    a, b = np.asarray([pk.pairs_list[r] for r in rows], dtype=np.int64).reshape(-1, 2).T
    centres = Tw[..., :3, 3]  # (n, g, 3)
    return np.linalg.norm(centres[:, b] - centres[:, a], axis=-1) - pk.bound[a] - pk.bound[b]


def external_contacts(pk, Tw: np.ndarray, rows: np.ndarray, margin: float, near=None, any_pair: bool = False):
    """Whether each pair of ``rows`` is within ``margin`` of contact, bool ``(n, len(rows))``; with
    ``any_pair``, whether any of them is, bool ``(n,)`` (a configuration stops at its first contact).

    coal's ``collide`` (cheaper than a distance) runs only where a cheaper bound cannot rule the
    pair out: ``near (n, len(rows))`` (the bounding boxes within the margin), else the bounding
    spheres.

    Parameters
    ----------
    pk : PackedScene
    Tw : ndarray, shape (n, g, 4, 4)
        Every shape's world pose in each configuration.
    rows : ndarray
        Rows of ``pk.pairs_list`` answered here.
    margin : float
        A clearance that counts as contact (m).
    near : ndarray of bool, shape (n, len(rows)), optional
    any_pair : bool

    Returns
    -------
    ndarray of bool, shape (n, len(rows)) or (n,)
    """
    coal = _coal()
    n = len(Tw)
    done = np.zeros(n, dtype=bool) if any_pair else None
    hit = np.zeros((n, len(rows)), dtype=bool)
    req = coal.CollisionRequest()
    req.security_margin = float(margin)
    req.enable_contact = False  # a yes or no: no contact points to compute
    hull_req = coal.CollisionRequest()
    hull_req.security_margin = float(margin) + HULL_SLACK
    hull_req.enable_contact = False
    # (a half-space's infinite bound: always near)
    maybe = ~(sphere_gaps(pk, Tw, rows) > margin) if near is None else near
    for j, row in enumerate(rows):
        a, b = pk.pairs_list[row]
        idx = np.flatnonzero(maybe[:, j] if done is None else maybe[:, j] & ~done)
        if len(idx) == 0:
            continue
        ga, gb = coal_geometry(pk.shapes[a]), coal_geometry(pk.shapes[b])
        hulls = _hull_pair(pk, a, b)
        for c in idx:
            Pa, Pb = _placed(coal, Tw[c, a]), _placed(coal, Tw[c, b])
            if hulls is not None and not coal.collide(hulls[0], Pa, hulls[1], Pb, hull_req, coal.CollisionResult()):
                continue  # the hulls (with a slack) are apart: so are the meshes
            hit[c, j] = coal.collide(ga, Pa, gb, Pb, req, coal.CollisionResult()) > 0
        if done is not None:
            done |= hit[:, j]
    return done if done is not None else hit
