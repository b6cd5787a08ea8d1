"""The kernels' sine and cosine (numba, extra ``fast``): branch-free, so loops over it vectorize.

fdlibm's polynomial kernels on ``[−π/4, π/4]`` after a three-part Cody–Waite reduction by
π/2, accurate to ~1 ulp for ``|x| < BIG`` (tested against numpy); ``math.sin`` would stay one
call into the C library per angle. The quadrant comes from the low bits of ``x·2/π + 1.5·2⁵²``
(adding that constant rounds to an integer, which the mantissa then holds) and picks the
result by a select and two sign flips, all in the SIMD registers (an LLVM bitcast between the
float and its bits: :func:`emit_sincos` writes the IR, for vectors in the batch chain kernel and
for one double in the :func:`sincos` intrinsic).
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from frames._backend import key_caches_on_sources

from ._ir import Emitter, array_parts

__all__ = ["BIG", "SINCOS", "emit_sincos", "sincos", "sincos_array"]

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


def _poly(e: Emitter, z, K, i: int):
    """``K[i] + K[i+1]·z + ··· + K[i+5]·z⁵`` (Horner's scheme)."""
    acc = K[i + 5]
    for j in range(i + 4, i - 1, -1):
        acc = e.fma(z, acc, K[j])
    return acc


def emit_sincos(e: Emitter, x, K):
    """``(cos x, sin x)`` for ``|x| < BIG``, lane-wise: ``x`` a double or a vector of them, ``K`` the
    constants :data:`SINCOS` as values of x's type (loaded from an array, or IR constants)."""
    b = e.b
    ity = ir.IntType(64) if isinstance(x.type, ir.DoubleType) else ir.VectorType(ir.IntType(64), x.type.count)

    def ints(v):
        return ir.Constant(ity, v) if isinstance(ity, ir.IntType) else ir.Constant(ity, [v] * ity.count)

    kr = e.fma(x, K[0], K[1])  # x·2/π rounded to an integer j, held in the low bits
    j = e.sub(kr, K[1])
    n = b.bitcast(kr, ity)
    r = e.fms(j, K[4], e.fms(j, K[3], e.fms(j, K[2], x)))  # x − j·π/2 in three parts
    z = e.mul(r, r)
    sn = e.fma(e.mul(r, z), _poly(e, z, K, 5), r)
    cs = e.fma(e.mul(z, z), _poly(e, z, K, 11), e.fms(K[18], z, K[17]))
    odd = b.icmp_unsigned("!=", b.and_(n, ints(1)), ints(0))  # quadrant j mod 4: odd ones swap the two
    s = b.select(odd, cs, sn)
    c = b.select(odd, sn, cs)
    flip_s = b.shl(b.and_(n, ints(2)), ints(62))  # sine negative in quadrants 2, 3
    flip_c = b.shl(b.and_(b.add(n, ints(1)), ints(2)), ints(62))  # cosine in 1, 2
    s = b.bitcast(b.xor(b.bitcast(s, ity), flip_s), x.type)
    c = b.bitcast(b.xor(b.bitcast(c, ity), flip_c), x.type)
    return c, s


@intrinsic
def sincos(typingctx, x, K, k):
    """``(cos x, sin x)`` for ``|x| < BIG`` (a float64), with the constants :data:`SINCOS` at
    ``K[k:]`` (the global itself, or a run-time copy in a kernel's packed array: read from an
    array, a loop keeps them in registers, where literals would be rematerialized from the
    constant pool in every iteration)."""
    sig = types.UniTuple(types.float64, 2)(types.float64, K, k)

    def codegen(context, builder, signature, args):
        xv, Kv, kv = args
        data, _ = array_parts(context, builder, signature.args[1], Kv)
        e = Emitter(builder)
        k0 = context.cast(builder, kv, signature.args[2], types.int64)
        consts = [e.load(data, builder.add(k0, e.i(i))) for i in range(len(SINCOS))]
        return context.make_tuple(builder, signature.return_type, emit_sincos(e, xv, consts))

    return sig, codegen


@njit(cache=True)
def sincos_array(v, c, s):
    """cos and sin of ``v`` into ``c`` and ``s`` (any length), the kernels' own method."""
    for i in range(len(v)):
        x = v[i]
        if abs(x) < BIG:
            c[i], s[i] = sincos(x, SINCOS, 0)
        else:
            c[i], s[i] = math.cos(x), math.sin(x)


key_caches_on_sources(globals(), __file__)  # this package's kernels call and inline each other across files
