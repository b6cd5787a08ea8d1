"""The compiled kernel of :meth:`frames.TransformBuffer.lookup` for many times (numba, extra ``fast``).

The same arithmetic as the plain-float path of :mod:`frames.buffer` and :mod:`frames.time_cache`
(lerp, shortest-path slerp with a normalized-lerp cut-off, quaternion composition), per time, in
one pass over sorted times: each dynamic edge keeps a pointer into its samples.
"""

from __future__ import annotations

import math

from numba import njit

_LERP_DOT = 0.9995


@njit(cache=True, inline="always")
def _compose(a, b):
    ax, ay, az, qx, qy, qz, qw = a
    bx, by, bz, rx, ry, rz, rw = b
    cx, cy, cz = qy * bz - qz * by, qz * bx - qx * bz, qx * by - qy * bx
    cx, cy, cz = cx * 2.0, cy * 2.0, cz * 2.0
    dx, dy, dz = qy * cz - qz * cy, qz * cx - qx * cz, qx * cy - qy * cx
    return (
        ax + bx + qw * cx + dx,
        ay + by + qw * cy + dy,
        az + bz + qw * cz + dz,
        qw * rx + qx * rw + qy * rz - qz * ry,
        qw * ry - qx * rz + qy * rw + qz * rx,
        qw * rz + qx * ry - qy * rx + qz * rw,
        qw * rw - qx * rx - qy * ry - qz * rz,
    )


@njit(cache=True)
def lookup_sorted(times, order, kinds, args, statics, stamps, values, offsets, n_source, out):
    """Fill ``out[order[m]] (4, 4)`` for the sorted ``times[m]``.

    ``kinds[k]`` 0 (static: ``statics[args[k]]``) or 1 (dynamic edge ``args[k]``: samples
    ``stamps/values[offsets[e]:offsets[e+1]]``); the first ``n_source`` ops lead from the source up to
    the common ancestor, the rest from the target up to it, each bottom first.
    """
    n_ops = len(kinds)
    ptr = offsets[:-1].copy()
    for m in range(len(times)):
        t = times[m]
        src = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        tgt = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        for k in range(n_ops):
            if kinds[k] == 0:
                r = args[k]
                e = (
                    statics[r, 0],
                    statics[r, 1],
                    statics[r, 2],
                    statics[r, 3],
                    statics[r, 4],
                    statics[r, 5],
                    statics[r, 6],
                )
            else:
                d = args[k]
                lo, hi = offsets[d], offsets[d + 1]
                i = ptr[d]
                while i + 1 < hi and stamps[i + 1] <= t:
                    i += 1
                ptr[d] = i
                a0, a1, a2, a3, a4, a5, a6 = (
                    values[i, 0],
                    values[i, 1],
                    values[i, 2],
                    values[i, 3],
                    values[i, 4],
                    values[i, 5],
                    values[i, 6],
                )
                if stamps[i] == t or i + 1 >= hi or i < lo:
                    e = (a0, a1, a2, a3, a4, a5, a6)
                else:
                    j = i + 1
                    b0, b1, b2, b3, b4, b5, b6 = (
                        values[j, 0],
                        values[j, 1],
                        values[j, 2],
                        values[j, 3],
                        values[j, 4],
                        values[j, 5],
                        values[j, 6],
                    )
                    u = (t - stamps[i]) / (stamps[j] - stamps[i])
                    dot = a3 * b3 + a4 * b4 + a5 * b5 + a6 * b6
                    s1 = 1.0
                    if dot < 0.0:
                        dot, s1 = -dot, -1.0
                    if dot > _LERP_DOT:
                        w0, w1 = 1.0 - u, u * s1
                    else:
                        th = math.acos(dot)
                        sn = math.sin(th)
                        w0, w1 = math.sin((1.0 - u) * th) / sn, math.sin(u * th) / sn * s1
                    x = w0 * a3 + w1 * b3
                    y = w0 * a4 + w1 * b4
                    z = w0 * a5 + w1 * b5
                    w = w0 * a6 + w1 * b6
                    nn = math.sqrt(x * x + y * y + z * z + w * w)
                    e = (a0 + u * (b0 - a0), a1 + u * (b1 - a1), a2 + u * (b2 - a2), x / nn, y / nn, z / nn, w / nn)
            if k < n_source:
                src = _compose(e, src)
            else:
                tgt = _compose(e, tgt)
        x, y, z, qx, qy, qz, qw = tgt
        inv = _compose((0.0, 0.0, 0.0, -qx, -qy, -qz, qw), (-x, -y, -z, 0.0, 0.0, 0.0, 1.0))
        x, y, z, qx, qy, qz, qw = _compose(inv, src)
        o = order[m]
        out[o, 0, 0] = 1 - 2 * (qy * qy + qz * qz)
        out[o, 0, 1] = 2 * (qx * qy - qz * qw)
        out[o, 0, 2] = 2 * (qx * qz + qy * qw)
        out[o, 0, 3] = x
        out[o, 1, 0] = 2 * (qx * qy + qz * qw)
        out[o, 1, 1] = 1 - 2 * (qx * qx + qz * qz)
        out[o, 1, 2] = 2 * (qy * qz - qx * qw)
        out[o, 1, 3] = y
        out[o, 2, 0] = 2 * (qx * qz - qy * qw)
        out[o, 2, 1] = 2 * (qy * qz + qx * qw)
        out[o, 2, 2] = 1 - 2 * (qx * qx + qy * qy)
        out[o, 2, 3] = z
        out[o, 3, 0] = 0.0
        out[o, 3, 1] = 0.0
        out[o, 3, 2] = 0.0
        out[o, 3, 3] = 1.0
