"""The kernels' sine and cosine (numba, extra ``fast``): branch-free, so loops over it vectorize.

fdlibm's polynomial kernels on ``[−π/4, π/4]`` after a three-part Cody–Waite reduction by
π/2, accurate to ~1 ulp for ``|x| < BIG`` (tested against numpy); ``math.sin`` would stay one
call into the C library per angle. The quadrant comes from the low bits of ``x·2/π + 1.5·2⁵²``
(adding that constant rounds to an integer, which the mantissa then holds) and picks the
result by a select and two sign flips, all in the SIMD registers (:mod:`._float_bits`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._float_bits import bits_float, float_bits

__all__ = ["BIG", "SINCOS", "sincos", "sincos_array"]

BIG = 1e5  # beyond this the reduction loses digits: callers take math.sin/cos for such angles

# The constants, read as K[k + i] (see sincos). A batch kernel passes them in a run-time array:
# as literals LLVM rematerializes each one from the constant pool in every iteration of a loop
# that has more constants than registers (a `movabs` and a broadcast each: a third of the loop's
# instructions on AVX2); values read from an array are loaded once, before the loop.
SINCOS = np.array(
    [
        0.63661977236758134308,  # 0: 2/π
        6755399441055744.0,  # 1: 1.5·2⁵²
        1.57079632673412561417e00,  # 2-4: π/2 in three parts (fdlibm): the products with k are exact
        6.07710050630396597660e-11,
        2.02226624879595063154e-21,
        -1.66666666666666324348e-01,  # 5-10: the sine's polynomial (fdlibm's S1..S6)
        8.33333333332248946124e-03,
        -1.98412698298579493134e-04,
        2.75573137070700676789e-06,
        -2.50507602534068634195e-08,
        1.58969099521155010221e-10,
        4.16666666666666019037e-02,  # 11-16: the cosine's (C1..C6)
        -1.38888888888741095749e-03,
        2.48015872894767294178e-05,
        -2.75573143513906633035e-07,
        2.08757232129817482790e-09,
        -1.13596475577881948265e-11,
        1.0,  # 17, 18: the cosine's first terms
        0.5,
    ]
)
SINCOS.setflags(write=False)


@njit(cache=True, inline="always")
def _poly(z, K, i):
    """``K[i] + K[i+1]·z + ··· + K[i+5]·z⁵`` (Horner's scheme)."""
    return K[i] + z * (K[i + 1] + z * (K[i + 2] + z * (K[i + 3] + z * (K[i + 4] + z * K[i + 5]))))


@njit(cache=True, inline="always")
def sincos(x, K, k):
    """``(cos x, sin x)`` for ``|x| < BIG``, with the constants :data:`SINCOS` at ``K[k:]`` (the
    global itself, or a run-time copy in a batch kernel's packed array)."""
    two_over_pi = K[k]
    magic = K[k + 1]
    kr = x * two_over_pi + magic  # rounded to an integer j, held in the low bits
    j = kr - magic
    n = float_bits(kr)
    r = ((x - j * K[k + 2]) - j * K[k + 3]) - j * K[k + 4]
    z = r * r
    sn = r + r * z * _poly(z, K, k + 5)
    cs = K[k + 17] - K[k + 18] * z + z * z * _poly(z, K, k + 11)
    odd = (n & 1) != 0  # quadrant j mod 4: odd ones swap sine and cosine
    s = cs if odd else sn
    c = sn if odd else cs
    s = bits_float(float_bits(s) ^ ((n & 2) << 62))  # sine negative in quadrants 2, 3
    c = bits_float(float_bits(c) ^ (((n + 1) & 2) << 62))  # cosine in 1, 2
    return c, s


@njit(cache=True)
def sincos_array(v, c, s):
    """cos and sin of ``v`` into ``c`` and ``s`` (any length), the kernels' own method."""
    for i in range(len(v)):
        x = v[i]
        if abs(x) < BIG:
            c[i], s[i] = sincos(x, SINCOS, 0)
        else:
            c[i], s[i] = math.cos(x), math.sin(x)
