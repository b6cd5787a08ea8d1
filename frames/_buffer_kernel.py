"""The compiled kernel of :meth:`frames.TransformBuffer.lookup` for many times (numba, extra ``fast``).

The same arithmetic as the plain-float path of :mod:`frames.buffer` and :mod:`frames.time_cache`
(lerp, shortest-path slerp with a normalized-lerp cut-off, quaternion composition), per time, in
one pass over sorted times: each dynamic edge keeps a pointer into its samples.
"""

from __future__ import annotations

from numba import njit

from ._backend import key_caches_on_sources
from ._pose7 import compose7, inverse7
from .time_cache import slerp_floats

_compose = njit(cache=True, inline="always")(compose7)  # the plain-float formula, compiled
_inverse = njit(cache=True, inline="always")(inverse7)
_slerp = njit(cache=True, inline="always")(slerp_floats)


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
                    x, y, z, w = _slerp((a3, a4, a5, a6), (b3, b4, b5, b6), u)
                    e = (a0 + u * (b0 - a0), a1 + u * (b1 - a1), a2 + u * (b2 - a2), x, y, z, w)
            if k < n_source:
                src = _compose(e, src)
            else:
                tgt = _compose(e, tgt)
        x, y, z, qx, qy, qz, qw = _compose(_inverse(tgt), src)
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


key_caches_on_sources(globals(), __file__, "time_cache.py")  # kernels here call others across files
