"""Transposing loads and stores for the batch kernel of :mod:`kinematics._chain_kernels` (numba intrinsics).

The kernel keeps a block of angles, poses and Jacobians in column form (one row of the scratch
per matrix entry, one column per configuration), reads q as ``(n, dof)`` and must write
``(n, 4, 4)`` and ``(n, 6, dof)``: a 4×4 transpose per four entries of four configurations.
Written as scalar code, LLVM moves each entry on its own (16 stores a pose); numba has no SIMD
types, so these intrinsics emit the LLVM vector code directly: four vector loads, eight
shuffles and four vector stores. For FK about 6% of the kernel's time in cache for the stores,
4-5% for the loads (UR5, AVX2). With their ``nt`` flag
set they store past the cache (non-temporal), for outputs too large to stay in it: the line is
not read first. Plain LLVM IR: any target LLVM knows lowers it.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["load_transposed", "store_fence", "store_last_rows", "store_transposed"]

_F64 = ir.DoubleType()
_V4 = ir.VectorType(_F64, 4)
_V2 = ir.VectorType(_F64, 2)
_I32 = ir.IntType(32)
_I64 = ir.IntType(64)


def _vec_ptr(builder, data, index):
    """A ``<4 x double>*`` at element ``index`` of ``data`` (a GEP, so alias analysis keeps the array)."""
    return builder.bitcast(builder.gep(data, [index], inbounds=True), _V4.as_pointer())


def _shuffle(builder, x, y, lanes):
    return builder.shuffle_vector(x, y, ir.Constant(ir.VectorType(_I32, 4), lanes))


def _transpose4(builder, A, B, C, D):
    """The columns of the 4×4 matrix with rows A, B, C, D (eight shuffles)."""
    t0, t1 = _shuffle(builder, A, B, [0, 4, 2, 6]), _shuffle(builder, A, B, [1, 5, 3, 7])
    t2, t3 = _shuffle(builder, C, D, [0, 4, 2, 6]), _shuffle(builder, C, D, [1, 5, 3, 7])
    return (
        _shuffle(builder, t0, t2, [0, 1, 4, 5]),
        _shuffle(builder, t1, t3, [0, 1, 4, 5]),
        _shuffle(builder, t0, t2, [2, 3, 6, 7]),
        _shuffle(builder, t1, t3, [2, 3, 6, 7]),
    )


def _stores(builder, data, pairs, nt) -> None:
    """``data[index : index + 4] = v`` for each ``(index, v)`` of ``pairs``; where the run-time flag
    ``nt`` is set, as two 16-byte non-temporal stores each (``data`` then 16-byte aligned: numpy's
    large arrays are, at 16 mod 32), which bypass the cache. The flag is the same for a whole call
    of the kernel, so the branch is taken the same way every time."""
    md = builder.module.add_metadata([ir.Constant(_I32, 1)])
    with builder.if_else(nt) as (past_cache, ordinary):
        with past_cache:
            for index, v in pairs:
                for h in range(2):
                    half = builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(_I32, 2), [2 * h, 2 * h + 1]))
                    at = builder.gep(data, [builder.add(index, ir.Constant(_I64, 2 * h))], inbounds=True)
                    builder.store(half, builder.bitcast(at, _V2.as_pointer()), align=16).set_metadata("nontemporal", md)
        with ordinary:
            for index, v in pairs:
                builder.store(v, _vec_ptr(builder, data, index), align=8)


@intrinsic
def store_transposed(typingctx, S, ra, rb, rc, rd, b, of, i, stride, g0, g1, g2, g3, nt):
    """``of[i + k·stride + j] = g_j · S[r_j, b + k]`` for k, j < 4, with ``(r_0, .., r_3) = (ra, .., rd)``:
    four entries of four configurations, from rows of the column-form scratch ``S`` (a C-contiguous
    2-D float array) into ``of`` (contiguous 1-D, one configuration every ``stride`` floats); past
    the cache when ``nt`` is true (``of`` then 16-byte aligned, ``stride`` even). Nothing is checked.
    """
    sig = types.void(S, ra, rb, rc, rd, b, of, i, stride, g0, g1, g2, g3, nt)

    def codegen(context, builder, signature, args):
        Sv, rav, rbv, rcv, rdv, bv, ofv, iv, stv, g0v, g1v, g2v, g3v, ntv = args
        Sa = cgutils.create_struct_proxy(signature.args[0])(context, builder, value=Sv)
        Oa = cgutils.create_struct_proxy(signature.args[6])(context, builder, value=ofv)
        width = builder.extract_value(Sa.shape, 1)
        A, B, C, D = (
            builder.load(_vec_ptr(builder, Sa.data, builder.add(builder.mul(r, width), bv)), align=8)
            for r in (rav, rbv, rcv, rdv)
        )
        rows = _transpose4(builder, A, B, C, D)  # (A[b], B[b], C[b], D[b]), ...
        G = ir.Constant(_V4, ir.Undefined)
        for lane, g in enumerate((g0v, g1v, g2v, g3v)):
            G = builder.insert_element(G, g, ir.Constant(_I32, lane))
        pairs, idx = [], iv
        for k in range(4):
            pairs.append((idx, builder.fmul(rows[k], G)))
            idx = builder.add(idx, stv)
        _stores(builder, Oa.data, pairs, context.cast(builder, ntv, signature.args[13], types.boolean))
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def store_last_rows(typingctx, of, i, nt):
    """``of[i + 16k + 12 : i + 16k + 16] = 0, 0, 0, 1`` for k < 4: the last rows of four poses (past the
    cache when ``nt`` is true)."""
    sig = types.void(of, i, nt)

    def codegen(context, builder, signature, args):
        ofv, iv, ntv = args
        Oa = cgutils.create_struct_proxy(signature.args[0])(context, builder, value=ofv)
        row = ir.Constant(_V4, [0.0, 0.0, 0.0, 1.0])
        pairs = [(builder.add(iv, ir.Constant(_I64, 12 + 16 * k)), row) for k in range(4)]
        _stores(builder, Oa.data, pairs, context.cast(builder, ntv, signature.args[2], types.boolean))
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def store_fence(typingctx):
    """A full fence: the non-temporal stores before it are visible to every thread after it (they
    are weakly ordered)."""

    def codegen(context, builder, signature, args):
        builder.fence("seq_cst")
        return context.get_dummy_value()

    return types.void(), codegen


@intrinsic
def load_transposed(typingctx, src, i, stride, S, r, b):
    """``S[r + j, b + k] = src[i + k·stride + j]`` for j, k < 4: four entries of four configurations
    (one every ``stride`` floats of the contiguous 1-D ``src``) into rows of the column-form scratch
    ``S`` (C-contiguous 2-D). Nothing is checked."""
    sig = types.void(src, i, stride, S, r, b)

    def codegen(context, builder, signature, args):
        srcv, iv, stv, Sv, rv, bv = args
        Qa = cgutils.create_struct_proxy(signature.args[0])(context, builder, value=srcv)
        Sa = cgutils.create_struct_proxy(signature.args[3])(context, builder, value=Sv)
        width = builder.extract_value(Sa.shape, 1)
        rows, idx = [], iv
        for _ in range(4):
            rows.append(builder.load(_vec_ptr(builder, Qa.data, idx), align=8))
            idx = builder.add(idx, stv)
        at = builder.add(builder.mul(rv, width), bv)
        for col in _transpose4(builder, *rows):
            builder.store(col, _vec_ptr(builder, Sa.data, at), align=8)
            at = builder.add(at, width)
        return context.get_dummy_value()

    return sig, codegen
