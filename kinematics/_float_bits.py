"""A float64's bits as an int64 and back (numba intrinsics: an LLVM ``bitcast``, no memory).

numba has no scalar reinterpretation (``view`` is for arrays), and the branch-free sine and
cosine of :mod:`._sincos_kernels` read the quadrant from a float's low bits and flip signs with
an exclusive or; a bitcast stays in the SIMD register, so loops that use it still vectorize.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

__all__ = ["bits_float", "float_bits"]


@intrinsic
def float_bits(typingctx, x):
    """The bits of the float64 ``x`` as an int64 (sign in bit 63)."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def bits_float(typingctx, n):
    """The float64 whose bits are the int64 ``n``."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen
