"""Arctangent and arccosine that the compiler can vectorize (numba, extra ``fast``).

``math.atan2`` and ``math.acos`` are calls into the C library, one value at a time, which
keeps a loop that uses them scalar. These are fdlibm's arctangent (the same reduction
intervals, constants and polynomial) written without branches: each interval's reduction
``t = (p·a + q)/(r·a + p)`` and the arctangent of its anchor are picked by comparisons turned
into 0.0 or 1.0 (a product with them is exact), which compile to SIMD blends. Accurate to
about an ulp, as the C library's; the closed-form UR IK (:mod:`kinematics._ur_ik_kernels`)
uses them on blocks of poses. No ``if`` either, and the arctangent is emitted as LLVM IR (a
numba intrinsic): numba's compile time grows with the statements and branches of a function,
and the arctangent is used many times over.
"""

from __future__ import annotations

import math

from numba import njit, types
from numba.extending import intrinsic

from frames._backend import key_caches_on_sources

from ._ir import Emitter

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


def _atan_nonnegative(e: Emitter, a):
    """atan(a) for finite ``a ≥ 0``."""
    f = e.f
    # fdlibm's intervals: [0, 7/16) as is (t = a), then the anchors 0.5 (t = (2a − 1)/(2 + a)),
    # 1 (t = (a − 1)/(a + 1)), 1.5 (t = (a − 1.5)/(1 + 1.5a)) and ∞ (t = −1/a)
    f1, f2, f3, f4 = (
        e.select(e.b.fcmp_ordered(">=", a, f(c)), f(1.0), f(0.0)) for c in (0.4375, 0.6875, 1.1875, 2.4375)
    )
    d01, d12, d23 = e.sub(f1, f2), e.sub(f2, f3), e.sub(f3, f4)
    p = e.sub(e.sub(e.add(f(1.0), f1), f2), f4)
    q = e.sub(e.mul(f(0.5), e.sub(f4, f3)), f1)
    r = e.add(f1, e.mul(f(0.5), d23))
    hi = e.fma(f(_H3), f4, e.fma(f(_H2), d23, e.fma(f(_H1), d12, e.mul(f(_H0), d01))))  # one term is not 0
    lo = e.fma(f(_L3), f4, e.fma(f(_L2), d23, e.fma(f(_L1), d12, e.mul(f(_L0), d01))))
    t = e.b.fdiv(e.fma(p, a, q), e.fma(r, a, p), flags=("contract",))
    z = e.mul(t, t)
    w = e.mul(z, z)
    s1 = z
    acc = f(_A10)
    for c in (_A8, _A6, _A4, _A2, _A0):
        acc = e.fma(w, acc, f(c))
    s1 = e.mul(z, acc)
    acc = f(_A9)
    for c in (_A7, _A5, _A3, _A1):
        acc = e.fma(w, acc, f(c))
    s2 = e.mul(w, acc)
    return e.sub(hi, e.sub(e.sub(e.mul(t, e.add(s1, s2)), lo), t))  # below 7/16: hi = lo = 0: t − t·(s1 + s2)


def emit_atan2(e: Emitter, y, x):
    """``atan2(y, x)`` for finite doubles y and x (``atan2(±0, 0)`` is ±0), without branches."""
    f = e.f
    ay = e.call_intrinsic("llvm.fabs", [y])
    zero_y = e.select(e.b.fcmp_ordered("==", ay, f(0.0)), f(1.0), f(0.0))
    a = e.b.fdiv(ay, e.add(e.call_intrinsic("llvm.fabs", [x]), zero_y), flags=("contract",))
    a = e.select(e.lt(a, f(1e300)), a, f(1e300))  # y = 0: 0 (for x = 0 too); x = 0: inf, capped
    z = _atan_nonnegative(e, a)
    fx = e.select(e.lt(x, f(0.0)), f(1.0), f(0.0))
    z = e.fma(fx, e.sub(f(_PI), e.sub(z, f(_PI_LO))), e.mul(e.sub(f(1.0), fx), z))
    return e.call_intrinsic("llvm.copysign", [z, y])


@intrinsic
def atan2(typingctx, y, x):
    """``math.atan2(y, x)`` for finite float64 y and x (``atan2(±0, 0)`` is ±0): the IR of
    :func:`emit_atan2`, a few instructions for numba to type where the same arithmetic as Python
    was some fifty statements at each of the UR IK kernel's eight call sites."""

    def codegen(context, builder, signature, args):
        return emit_atan2(Emitter(builder), *args)

    return types.float64(types.float64, types.float64), codegen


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
