"""Arctangent and arccosine that the compiler can vectorize (numba, extra ``fast``).

``math.atan2`` and ``math.acos`` are calls into the C library, one value at a time, which
keeps a loop that uses them scalar. These are fdlibm's arctangent (the same reduction
intervals, constants and polynomial) written without branches: each interval's reduction
``t = (p·a + q)/(r·a + p)`` and the arctangent of its anchor are picked by comparisons turned
into 0.0 or 1.0 (a product with them is exact), which compile to SIMD blends. Accurate to
about an ulp, as the C library's; the closed-form UR IK (:mod:`kinematics._ur_ik_kernels`)
uses them on blocks of poses. No ``if`` either: numba's compile time grows with the branches
of a function, and these are inlined many times over.
"""

from __future__ import annotations

import math

from numba import njit

from frames._backend import key_caches_on_sources

_PI = 3.14159265358979311600e00
_PI_LO = 1.2246467991473531772e-16  # π − _PI
# atan of the anchors 0.5, 1, 1.5 and ∞ in two parts, fdlibm's atanhi and atanlo
_H0, _L0 = 4.63647609000806093515e-01, 2.26987774529616870924e-17
_H1, _L1 = 7.85398163397448278999e-01, 3.06161699786838301793e-17
_H2, _L2 = 9.82793723247329054082e-01, 1.39033110312309984516e-17
_H3, _L3 = 1.57079632679489655800e00, 6.12323399573676603587e-17
_A0, _A1, _A2 = 3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01
_A3, _A4, _A5 = -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02
_A6, _A7, _A8 = 6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02
_A9, _A10 = -3.65315727442169155270e-02, 1.62858201153657823623e-02


@njit(cache=True, inline="always")
def atan_nonnegative(a):
    """atan(a) for finite ``a ≥ 0``."""
    # fdlibm's intervals: [0, 7/16) as is (t = a), then the anchors 0.5 (t = (2a − 1)/(2 + a)),
    # 1 (t = (a − 1)/(a + 1)), 1.5 (t = (a − 1.5)/(1 + 1.5a)) and ∞ (t = −1/a)
    f1 = 1.0 * (a >= 0.4375)
    f2 = 1.0 * (a >= 0.6875)
    f3 = 1.0 * (a >= 1.1875)
    f4 = 1.0 * (a >= 2.4375)
    p = 1.0 + f1 - f2 - f4
    q = 0.5 * (f4 - f3) - f1
    r = f1 + 0.5 * (f3 - f4)
    hi = _H0 * (f1 - f2) + _H1 * (f2 - f3) + _H2 * (f3 - f4) + _H3 * f4  # one term is not 0
    lo = _L0 * (f1 - f2) + _L1 * (f2 - f3) + _L2 * (f3 - f4) + _L3 * f4
    t = (p * a + q) / (r * a + p)
    z = t * t
    w = z * z
    s1 = z * (_A0 + w * (_A2 + w * (_A4 + w * (_A6 + w * (_A8 + w * _A10)))))
    s2 = w * (_A1 + w * (_A3 + w * (_A5 + w * (_A7 + w * _A9))))
    return hi - ((t * (s1 + s2) - lo) - t)  # below 7/16: hi = lo = 0, and this is t − t·(s1 + s2)


@njit(cache=True, inline="always")
def atan2(y, x):
    """``math.atan2(y, x)`` for finite y and x (``atan2(±0, 0)`` is ±0)."""
    ay = abs(y)
    a = min(ay / (abs(x) + 1.0 * (ay == 0.0)), 1e300)  # y = 0: 0 (for x = 0 too); x = 0: inf, capped
    z = atan_nonnegative(a)
    fx = 1.0 * (x < 0.0)
    z = fx * (_PI - (z - _PI_LO)) + (1.0 - fx) * z
    return math.copysign(z, y)


@njit(cache=True, inline="always")
def acos(c):
    """``math.acos(c)`` for ``−1 ≤ c ≤ 1``: ``atan2(√((1 − c)(1 + c)), c)`` (one of the factors is
    exact near ±1, where ``1 − c²`` would lose the digits)."""
    return atan2(math.sqrt((1.0 - c) * (1.0 + c)), c)


@njit(cache=True, error_model="numpy")
def atan2_array(y, x, out):
    """:func:`atan2` of ``y`` and ``x`` into ``out`` (any length)."""
    for i in range(len(y)):
        out[i] = atan2(y[i], x[i])


@njit(cache=True, error_model="numpy")
def acos_array(c, out):
    """:func:`acos` of ``c`` into ``out`` (any length)."""
    for i in range(len(c)):
        out[i] = acos(c[i])


key_caches_on_sources(globals(), __file__)  # this package's kernels call and inline each other across files
