"""Signed distances between primitive shapes, batched: the numpy path and the core's check.

Each shape sits centred at the origin of its pose ``T (..., 4, 4)`` (world coordinates):

- ``SPHERE`` (code 0), ``params = (radius, 0, 0)``;
- ``CAPSULE`` (1), ``params = (radius, half_length, 0)``: the points within ``radius`` of the
  segment ``±half_length`` along the pose's z axis (a sphere is a capsule of zero length);
- ``BOX`` (2), ``params = half extents (hx, hy, hz)``;
- ``HALFSPACE`` (3): the solid ``z ≤ 0`` of its pose (the outward normal is +z), no params.

:func:`pair_distance` returns the signed distance (positive apart, minus the penetration depth
when they overlap) and a witness point on each shape. Every formula is exact:

- capsule–capsule: the closest points of two segments (Ericson's clamped solution), less both radii;
- capsule–box: the squared distance from the segment to the box is convex and piecewise quadratic
  in the segment parameter (it changes piece only where a coordinate crosses a face plane), so its
  minimum is the least of each piece's vertex, found in closed form; when the segment touches the
  box, the depth is the least overlap over the separating axes (the box's three face normals and
  the segment direction crossed with each), the minimum translation distance of convex polytopes;
- box–box: apart, the distance is reached on an edge of one of them (a face-interior closest
  pair can slide to an edge at the same distance), so it is the least of the 24 edge–box
  distances; overlapping, the separating axis test's least overlap over 15 axes;
- half-space: the lowest point of the other shape (an end of the capsule's segment, a corner).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["SPHERE", "CAPSULE", "BOX", "HALFSPACE", "pair_distance", "segment_box_distance"]

SPHERE, CAPSULE, BOX, HALFSPACE = 0, 1, 2, 3
_TINY = 1e-12


def _dot(a, b):
    return (a * b).sum(-1)


def segment_segment(p1, d1, p2, d2):
    """Closest parameters ``s, t ∈ [0, 1]`` of segments ``p1 + s·d1`` and ``p2 + t·d2`` (batched)."""
    r = p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > _TINY * a * e, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        s = np.where(a <= _TINY, 0.0, s)
        t = np.where(e <= _TINY, 0.0, (b * s + f) / e)
        # t outside [0, 1]: clamp it and recompute s for the clamped t
        t_c = np.clip(t, 0.0, 1.0)
        s = np.where((t != t_c) & (a > _TINY), np.clip((b * t_c - c) / a, 0.0, 1.0), s)
        t = np.where(e <= _TINY, 0.0, t_c)
        s = np.where((a > _TINY) & (e <= _TINY), np.clip(-c / a, 0.0, 1.0), s)
    return s, t


def segment_box_distance(a, d, h):
    """Distance from segments ``a + t·d`` (box coordinates) to boxes ``[-h, h]``: ``(dist, t)``.

    Parameters
    ----------
    a : object
        Acceleration (rad/s² in joint space, m/s² for the tool).
    d, h : object
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        cuts = np.concatenate([(h - a) / d, (-h - a) / d], axis=-1)
    cuts = np.where(np.isfinite(cuts) & (cuts > 0.0) & (cuts < 1.0), cuts, 1.0)
    ts = np.sort(np.concatenate([np.zeros_like(cuts[..., :1]), cuts, np.ones_like(cuts[..., :1])], -1), -1)
    lo, hi = ts[..., :-1], ts[..., 1:]
    mid = 0.5 * (lo + hi)
    x = a[..., None, :] + mid[..., None] * d[..., None, :]
    # on each piece, the coordinates beyond a face plane contribute (a_i ∓ h_i + t·d_i)²
    off = np.where(x > h[..., None, :], a[..., None, :] - h[..., None, :], a[..., None, :] + h[..., None, :])
    on = np.abs(x) > h[..., None, :]
    dd = np.where(on, d[..., None, :] ** 2, 0.0).sum(-1)
    cd = np.where(on, off * d[..., None, :], 0.0).sum(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dd > 0.0, np.clip(-cd / dd, lo, hi), lo)
    x = a[..., None, :] + t[..., None] * d[..., None, :]
    f = (np.maximum(np.abs(x) - h[..., None, :], 0.0) ** 2).sum(-1)
    k = np.argmin(f, axis=-1)[..., None]
    return np.sqrt(np.take_along_axis(f, k, -1)[..., 0]), np.take_along_axis(t, k, -1)[..., 0]


def _segment_box_depth(a, d, h):
    """Least overlap (≥ 0) of segments touching boxes, over the separating axes; and its axis."""
    eye = np.broadcast_to(np.eye(3), a.shape[:-1] + (3, 3))
    cross = np.cross(d[..., None, :], eye)
    norm = np.linalg.norm(cross, axis=-1, keepdims=True)
    cross = np.where(norm > _TINY, cross / np.where(norm > _TINY, norm, 1.0), eye)
    axes = np.concatenate([eye, cross], axis=-2)  # (..., 6, 3)
    rb = (np.abs(axes) * h[..., None, :]).sum(-1)
    sa, sb = _dot(axes, a[..., None, :]), _dot(axes, (a + d)[..., None, :])
    up, down = rb - np.minimum(sa, sb), np.maximum(sa, sb) + rb
    over = np.minimum(up, down)
    k = np.argmin(over, axis=-1)[..., None]
    n = np.take_along_axis(axes, k[..., None], -2)[..., 0, :]
    sign = np.where(np.take_along_axis(up, k, -1) <= np.take_along_axis(down, k, -1), 1.0, -1.0)
    return np.take_along_axis(over, k, -1)[..., 0], n * sign


def _capsule_parts(T, params):
    c, z = T[..., :3, 3], T[..., :3, 2]
    hl = params[..., 1:2]
    return c - hl * z, 2.0 * hl * z, params[..., 0]


def _capsule_capsule(Ta, pa, Tb, pb):
    a0, da, ra = _capsule_parts(Ta, pa)
    b0, db, rb = _capsule_parts(Tb, pb)
    s, t = segment_segment(a0, da, b0, db)
    x, y = a0 + s[..., None] * da, b0 + t[..., None] * db
    v = y - x
    n = np.linalg.norm(v, axis=-1)
    u = np.where(n[..., None] > _TINY, v / np.where(n > _TINY, n, 1.0)[..., None], [0.0, 0.0, 1.0])
    return n - ra - rb, x + ra[..., None] * u, y - rb[..., None] * u


def _to_local(T, x):
    return np.einsum("...ji,...j->...i", T[..., :3, :3], x - T[..., :3, 3])


def _to_world(T, x):
    return np.einsum("...ij,...j->...i", T[..., :3, :3], x) + T[..., :3, 3]


def _capsule_box(Ta, pa, Tb, pb):
    a0, da, ra = _capsule_parts(Ta, pa)
    h = pb
    la = _to_local(Tb, a0)
    ld = np.einsum("...ji,...j->...i", Tb[..., :3, :3], da)
    dist, t = segment_box_distance(la, ld, h)
    x = la + t[..., None] * ld
    y = np.clip(x, -h, h)
    depth, n = _segment_box_depth(la, ld, h)
    inside = depth > 0.0  # the separating axis test: the segment enters the box (dist is then ~1e-17)
    # apart: towards the box's closest point; touching: the deepest end pushed out along the axis
    v = np.where(inside[..., None], -n, y - x)
    nv = np.linalg.norm(v, axis=-1)
    u = np.where(nv[..., None] > _TINY, v / np.where(nv > _TINY, nv, 1.0)[..., None], [0.0, 0.0, 1.0])
    ends = np.stack([la, la + ld], -2)
    deep = np.take_along_axis(ends, np.argmin(_dot(ends, n[..., None, :]), -1)[..., None, None], -2)[..., 0, :]
    xs = np.where(inside[..., None], deep, x)
    ys = np.where(inside[..., None], deep + depth[..., None] * n, y)
    signed = np.where(inside, -depth, dist) - ra
    return signed, _to_world(Tb, xs + ra[..., None] * u), _to_world(Tb, ys)


def _box_edges(T, h):
    """The 12 edges of boxes as segments ``(start, direction)`` in world coordinates."""
    signs = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]], dtype=float)
    starts, dirs = [], []
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        for sj, sk in signs:
            p = np.zeros(h.shape)
            p[..., i], p[..., j], p[..., k] = -h[..., i], sj * h[..., j], sk * h[..., k]
            dv = np.zeros(h.shape)
            dv[..., i] = 2.0 * h[..., i]
            starts.append(_to_world(T, p))
            dirs.append(np.einsum("...ij,...j->...i", T[..., :3, :3], dv))
    return np.stack(starts, -2), np.stack(dirs, -2)


def _box_box(Ta, ha, Tb, hb):
    # apart: the least of the edge-against-box distances, both ways
    best: Any = None
    for (T1, h1), (T2, h2), flip in (((Ta, ha), (Tb, hb), False), ((Tb, hb), (Ta, ha), True)):
        s, d = _box_edges(T1, h1)
        T2e, h2e = T2[..., None, :, :], h2[..., None, :]
        dist, t = segment_box_distance(_to_local(T2e, s), np.einsum("...ji,...j->...i", T2e[..., :3, :3], d), h2e)
        k = np.argmin(dist, -1)
        dist_k = np.take_along_axis(dist, k[..., None], -1)[..., 0]
        x = np.take_along_axis(s + t[..., None] * d, k[..., None, None], -2)[..., 0, :]
        y = _to_world(T2, np.clip(_to_local(T2, x), -h2, h2))
        pa, pb = (y, x) if flip else (x, y)
        best = (
            (dist_k, pa, pb)
            if best is None
            else tuple(
                np.where((dist_k < best[0])[..., None] if i else dist_k < best[0], new, old)
                for i, (new, old) in enumerate(zip((dist_k, pa, pb), best))
            )
        )
    # overlapping: the separating axis test's least overlap
    A, B = Ta[..., :3, :3], Tb[..., :3, :3]
    ca, cb = _cols(A), _cols(B)
    cross = np.cross(ca[..., :, None, :], cb[..., None, :, :]).reshape(A.shape[:-2] + (9, 3))
    norm = np.linalg.norm(cross, axis=-1, keepdims=True)
    # parallel edge pairs give no axis of their own: a face normal stands in (already tested)
    unit = np.where(norm > 1e-9, cross / np.where(norm > 1e-9, norm, 1.0), ca[..., :1, :])
    axes = np.concatenate([ca, cb, unit], -2)
    ra = np.abs(np.einsum("...ki,...ij->...kj", axes, A)) @ ha[..., :, None]
    rb = np.abs(np.einsum("...ki,...ij->...kj", axes, B)) @ hb[..., :, None]
    gap = np.abs(_dot(axes, (Tb[..., :3, 3] - Ta[..., :3, 3])[..., None, :]))
    overlap = (ra[..., 0] + rb[..., 0]) - gap
    depth = overlap.min(-1)
    inside = depth >= 0.0
    signed = np.where(inside, -depth, best[0])
    return signed, best[1], best[2]


def _cols(R):
    return np.swapaxes(R, -1, -2)


def _halfspace(T, p, kind, H):
    n, o = H[..., :3, 2], H[..., :3, 3]
    if kind == BOX:
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        pts = _to_world(T[..., None, :, :], corners * p[..., None, :])
        r = np.zeros(p.shape[:-1])
    else:
        a0, d, r = _capsule_parts(T, p)
        pts = np.stack([a0, a0 + d], -2)
    height = _dot(pts - o[..., None, :], n[..., None, :])
    k = np.argmin(height, -1)
    low = np.take_along_axis(pts, k[..., None, None], -2)[..., 0, :]
    hk = np.take_along_axis(height, k[..., None], -1)[..., 0]
    return hk - r, low - r[..., None] * n, low - hk[..., None] * n


def pair_distance(kind_a: int, Ta, pa, kind_b: int, Tb, pb):
    """Signed distance between shapes of codes ``kind_a``, ``kind_b`` at poses ``Ta``, ``Tb``.

    Parameters
    ----------
    kind_a, kind_b : int
        Shape codes (:data:`SPHERE`, :data:`CAPSULE`, :data:`BOX`, :data:`HALFSPACE`).
    Ta, Tb : (..., 4, 4) array_like
        World poses of the shapes' centres.
    pa, pb : (..., 3) array_like
        Shape parameters (see the module's docstring).

    Returns
    -------
    distance : (...) ndarray
        Positive apart, minus the penetration depth when they overlap.
    point_a, point_b : (..., 3) ndarray
        A witness point on each shape.
    """
    Ta, Tb, pa, pb = (np.asarray(x, dtype=float) for x in (Ta, Tb, pa, pb))
    shape = np.broadcast_shapes(Ta.shape[:-2], Tb.shape[:-2], pa.shape[:-1], pb.shape[:-1])
    Ta, Tb = np.broadcast_to(Ta, shape + (4, 4)), np.broadcast_to(Tb, shape + (4, 4))
    pa, pb = np.broadcast_to(pa, shape + (3,)), np.broadcast_to(pb, shape + (3,))
    order = {SPHERE: 0, CAPSULE: 0, BOX: 1, HALFSPACE: 2}
    if order[kind_a] > order[kind_b]:
        d, wb, wa = pair_distance(kind_b, Tb, pb, kind_a, Ta, pa)
        return d, wa, wb
    a, b = order[kind_a], order[kind_b]
    if b == 2:
        if a == 2:
            raise ValueError("two half-spaces have no distance")
        return _halfspace(Ta, pa, kind_a, Tb)
    if a == 0 and b == 0:
        return _capsule_capsule(Ta, pa, Tb, pb)
    if a == 0:
        return _capsule_box(Ta, pa, Tb, pb)
    return _box_box(Ta, pa, Tb, pb)
