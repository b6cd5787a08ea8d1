"""Transposing stores for the batch kernel of :mod:`kinematics._chain_kernels` (numba intrinsics).

The kernel keeps a block of poses in column form (one row of the scratch per matrix entry, one
column per configuration) and must write them as ``(n, 4, 4)``: a 4×4 transpose per four
configurations. Written as scalar code, LLVM stores each entry on its own (16 stores a pose);
numba has no SIMD types, so these two intrinsics emit the LLVM vector code directly: four
vector loads, eight shuffles and four vector stores per matrix row of four poses. About 6% of
the kernel's time in cache (UR5, AVX2). Plain LLVM IR: any target LLVM knows lowers it.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["store_rows_transposed", "store_last_rows"]

_F64 = ir.DoubleType()
_V4 = ir.VectorType(_F64, 4)
_I32 = ir.IntType(32)
_I64 = ir.IntType(64)


def _vec_ptr(builder, data, index):
    """A ``<4 x double>*`` at element ``index`` of ``data`` (a GEP, so alias analysis keeps the array)."""
    return builder.bitcast(builder.gep(data, [index], inbounds=True), _V4.as_pointer())


def _shuffle(builder, x, y, lanes):
    return builder.shuffle_vector(x, y, ir.Constant(ir.VectorType(_I32, 4), lanes))


@intrinsic
def store_rows_transposed(typingctx, T, ra, rb, rc, b, of, i, g0, g1, g2):
    """``of[i + 16k + j] = g_j · T[r_j, b + k]`` for k < 4, with ``(r_0, r_1, r_2) = (ra, rb, rc)``,
    ``g_3 = 1`` and ``r_3 = ra | 3`` (the translation slot of ra's group of four rows).

    ``T`` is a C-contiguous 2-D float array, ``of`` a contiguous 1-D one; nothing is checked.
    """
    sig = types.void(T, ra, rb, rc, b, of, i, g0, g1, g2)

    def codegen(context, builder, signature, args):
        Tv, rav, rbv, rcv, bv, ofv, iv, g0v, g1v, g2v = args
        Ta = cgutils.create_struct_proxy(signature.args[0])(context, builder, value=Tv)
        Oa = cgutils.create_struct_proxy(signature.args[5])(context, builder, value=ofv)
        width = builder.extract_value(Ta.shape, 1)
        rdv = builder.or_(rav, ir.Constant(_I64, 3))
        A, B, C, D = (
            builder.load(_vec_ptr(builder, Ta.data, builder.add(builder.mul(r, width), bv)), align=8)
            for r in (rav, rbv, rcv, rdv)
        )
        t0, t1 = _shuffle(builder, A, B, [0, 4, 2, 6]), _shuffle(builder, A, B, [1, 5, 3, 7])
        t2, t3 = _shuffle(builder, C, D, [0, 4, 2, 6]), _shuffle(builder, C, D, [1, 5, 3, 7])
        rows = (
            _shuffle(builder, t0, t2, [0, 1, 4, 5]),  # (A[b], B[b], C[b], D[b])
            _shuffle(builder, t1, t3, [0, 1, 4, 5]),
            _shuffle(builder, t0, t2, [2, 3, 6, 7]),
            _shuffle(builder, t1, t3, [2, 3, 6, 7]),
        )
        G = ir.Constant(_V4, ir.Undefined)
        for lane, g in enumerate((g0v, g1v, g2v, ir.Constant(_F64, 1.0))):
            G = builder.insert_element(G, g, ir.Constant(_I32, lane))
        for k in range(4):
            idx = builder.add(iv, ir.Constant(_I64, 16 * k))
            builder.store(builder.fmul(rows[k], G), _vec_ptr(builder, Oa.data, idx), align=8)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def store_last_rows(typingctx, of, i):
    """``of[i + 16k + 12 : i + 16k + 16] = 0, 0, 0, 1`` for k < 4: the last rows of four poses."""
    sig = types.void(of, i)

    def codegen(context, builder, signature, args):
        ofv, iv = args
        Oa = cgutils.create_struct_proxy(signature.args[0])(context, builder, value=ofv)
        row = ir.Constant(_V4, [0.0, 0.0, 0.0, 1.0])
        for k in range(4):
            idx = builder.add(iv, ir.Constant(_I64, 12 + 16 * k))
            builder.store(row, _vec_ptr(builder, Oa.data, idx), align=8)
        return context.get_dummy_value()

    return sig, codegen
