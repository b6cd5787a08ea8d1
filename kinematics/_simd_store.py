"""Transposing loads and stores of the batch chain kernel (:mod:`._blocks_ir`): LLVM IR emitters.

The kernel keeps a block of angles, poses and Jacobians in column form (one row of the scratch
per matrix entry, one column per configuration), reads q as ``(n, dof)`` and must write
``(n, 4, 4)`` and ``(n, 6, dof)``: a 4×4 transpose per four entries of four configurations,
as four vector loads, eight shuffles and four vector stores (written as scalar code, LLVM moves
each entry on its own: 16 stores a pose). For FK about 6% of the kernel's time in cache for
the stores, 4–5% for the loads (UR5, AVX2). Where the kernel's ``nt`` flag is set they store
past the cache (non-temporal), for outputs too large to stay in it: the line is not read first.
Plain LLVM IR: any target LLVM knows lowers it.
"""

from __future__ import annotations

from llvmlite import ir

from ._ir import Emitter

__all__ = ["load_transposed", "store_entries", "store_last_rows", "store_transposed"]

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


def store_transposed(e: Emitter, rows, b, out, i, stride, signs, nt) -> None:
    """``out[i + k·stride + j] = signs[j] · rows[j][b + k]`` for k, j < 4: four entries of four
    configurations, from rows (pointers) of the column-form scratch into ``out``, one
    configuration every ``stride`` floats; ``signs`` a vector, or None for all +1; past the
    cache where ``nt`` (an i1) holds (``out`` then 16-byte aligned, ``stride`` even)."""
    cols = _transpose4(e.b, *(e.vload(r, b) for r in rows))  # (rows[0][b], .., rows[3][b]), ...
    pairs, idx = [], i
    for k in range(4):
        pairs.append((idx, cols[k] if signs is None else e.mul(cols[k], signs)))
        idx = e.iadd(idx, stride)
    _stores(e.b, out, pairs, nt)


def store_last_rows(e: Emitter, out, i, nt) -> None:
    """``out[i + 16k + 12 : i + 16k + 16] = 0, 0, 0, 1`` for k < 4: the last rows of four poses."""
    row = ir.Constant(_V4, [0.0, 0.0, 0.0, 1.0])
    _stores(e.b, out, [(e.iadd(i, e.i(12 + 16 * k)), row) for k in range(4)], nt)


def load_transposed(e: Emitter, src, i, stride, rows, b) -> None:
    """``rows[j][b + k] = src[i + k·stride + j]`` for j, k < 4: four entries of four configurations
    (one every ``stride`` floats of ``src``) into rows (pointers) of the column-form scratch."""
    loaded, idx = [], i
    for _ in range(4):
        loaded.append(e.vload(src, idx))
        idx = e.iadd(idx, stride)
    for row, col in zip(rows, _transpose4(e.b, *loaded)):
        e.vstore(col, row, b)


def store_entries(e: Emitter, out, pairs, nt) -> None:
    """``out[index] = v`` for each ``(index, v)`` of ``pairs``, one float each; past the cache where
    ``nt`` holds, like the vector stores around them (a line written partly past the cache and
    partly through it is flushed half-full: Jacobians of 7 joints, whose rows of 42 entries end
    in two such, wrote 5x slower)."""
    md = e.b.module.add_metadata([ir.Constant(_I32, 1)])
    with e.either(nt) as (past_cache, ordinary):
        with past_cache:
            for index, v in pairs:  # as an int64: x86-64 has a non-temporal store of one (movnti) on every CPU
                bits, at = e.b.bitcast(v, _I64), e.b.bitcast(e.at(out, index), _I64.as_pointer())
                e.b.store(bits, at, align=8).set_metadata("nontemporal", md)
        with ordinary:
            for index, v in pairs:
                e.store(v, out, index)
