"""The single-configuration chain kernel, written as LLVM IR (a numba intrinsic, extra ``fast``).

One configuration ``q (dof,)`` of a packed chain (:mod:`._packed`) → its pose ``T (4, 4)`` and,
when ``J (6, dof)`` is not empty, its geometric Jacobian. The running pose's top 3×4 is twelve
values in registers, written to ``T`` once at the end. The Jacobian is gathered on the way out:
a revolute joint adds ``mult·z`` to its angular column and ``−mult·(z × o)`` to its linear one,
a prismatic joint ``mult·z`` to the linear one; at the end every linear column gains ``ω × p``
(``z × (p − o)`` summed, with p known only then). The sine and cosine are the C library's (for
one angle as fast as the polynomial), and every operation rounds on its own, as numba's Python
did. Why IR: numba took 0.75 s to compile the same kernel from Python on first use.
"""

from __future__ import annotations

from numba import types
from numba.extending import intrinsic

from ._ir import INF_BITS, Emitter, array_structs, c_float_arrays
from ._packed import HEAD, REC

__all__ = ["chain_one"]


@intrinsic
def chain_one(typingctx, q, P, T, J):
    """Pose ``T`` and, when ``J`` has rows, Jacobian ``J`` of the one configuration ``q``, all
    C-contiguous float64 (q and the packed chain P 1-D, T and J 2-D). Returns False, having
    written nothing, when q holds NaN or infinity. Nothing else is checked."""
    if not c_float_arrays((q, 1), (P, 1), (T, 2), (J, 2)):
        return None
    sig = types.boolean(q, P, T, J)

    def codegen(context, builder, signature, args):
        return _emit(Emitter(builder, fuse=False), *array_structs(context, builder, signature, args))

    return sig, codegen


def _emit(e: Emitter, qa, Pa, Ta, Ja):
    b = e.b
    q, P, Tout, J = qa.data, Pa.data, Ta.data, Ja.data
    t_ld = b.extract_value(Ta.shape, 1)
    j_rows, j_ld = b.extract_value(Ja.shape, 0), b.extract_value(Ja.shape, 1)
    want_j = b.icmp_signed(">", j_rows, e.i(0))

    def par(o, j):
        return e.load(P, e.iadd(o, e.i(j)))

    def jat(a, d):  # index of J[a, d]
        return e.iadd(e.imul(e.i(a) if isinstance(a, int) else a, j_ld), d)

    worst = e.var(e.i(0))  # the largest |q| as bits: infinity's or above when q holds NaN or infinity
    with e.loop(0, qa.nitems) as i:
        bits = e.abs_bits(e.load(q, i))
        cur = e.get(worst)
        e.set(worst, e.select(b.icmp_signed(">", bits, cur), bits, cur))
    finite = b.icmp_signed("<", e.get(worst), e.i(INF_BITS))
    with e.when(finite):
        with e.loop(0, Ja.nitems) as i:
            e.store(e.f(0.0), J, i)
        T = [[e.var(par(e.i(0), 2 + 4 * r + c)) for c in range(4)] for r in range(3)]  # C0's top 3×4
        with e.loop(0, e.to_int(e.load(P, e.i(0)))) as k:
            _joint(e, e.iadd(e.i(HEAD), e.imul(k, e.i(REC))), q, T, J, want_j, par, jat)
        with e.when(want_j), e.loop(0, j_ld) as d:  # linear columns += ω × p
            w = [e.load(J, jat(3 + a, d)) for a in range(3)]
            p = [e.get(T[a][3]) for a in range(3)]
            for a in range(3):
                u, v = (a + 1) % 3, (a + 2) % 3
                e.store(e.add(e.load(J, jat(a, d)), e.sub(e.mul(w[u], p[v]), e.mul(w[v], p[u]))), J, jat(a, d))
        for r in range(4):
            for c in range(4):
                v = e.get(T[r][c]) if r < 3 else e.f(1.0 if c == 3 else 0.0)
                e.store(v, Tout, e.iadd(e.imul(e.i(r), t_ld), e.i(c)))
    return finite


def _joint(e: Emitter, o, q, T, J, want_j, par, jat) -> None:
    """Joint record ``o``: its Jacobian columns (from z = T's column 2 and o = column 3 before its
    motion), its motion, then the next constant ``T ← T·C`` (C's rotation at o + 14, row-major,
    its translation at o + 11)."""
    idx = e.to_int(par(o, 1))
    mult = par(o, 2)
    v = e.add(e.mul(e.load(q, idx), mult), par(o, 3))
    with e.either(e.gt(par(o, 0), e.f(0.5))) as (revolute, prismatic):
        with revolute:
            with e.when(want_j):
                z = [e.get(T[r][2]) for r in range(3)]
                w = [e.get(T[r][3]) for r in range(3)]
                for a in range(3):
                    u, x = (a + 1) % 3, (a + 2) % 3
                    cross = e.sub(e.mul(z[u], w[x]), e.mul(z[x], w[u]))
                    e.store(e.sub(e.load(J, jat(a, idx)), e.mul(mult, cross)), J, jat(a, idx))
                    e.store(e.add(e.load(J, jat(3 + a, idx)), e.mul(mult, z[a])), J, jat(3 + a, idx))
            c, s = e.call_intrinsic("llvm.cos", [v]), e.call_intrinsic("llvm.sin", [v])
            for r in range(3):
                x, y = e.get(T[r][0]), e.get(T[r][1])
                e.set(T[r][0], e.add(e.mul(x, c), e.mul(y, s)))
                e.set(T[r][1], e.sub(e.mul(y, c), e.mul(x, s)))
        with prismatic:
            for r in range(3):
                z = e.get(T[r][2])
                with e.when(want_j):
                    e.store(e.add(e.load(J, jat(r, idx)), e.mul(mult, z)), J, jat(r, idx))
                e.set(T[r][3], e.add(e.get(T[r][3]), e.mul(z, v)))
    R = [[par(o, 14 + 3 * i + j) for j in range(3)] for i in range(3)]
    t = [par(o, 11 + i) for i in range(3)]
    for r in range(3):
        x, y, z = (e.get(T[r][c]) for c in range(3))
        for c in range(3):
            e.set(T[r][c], e.add(e.add(e.mul(x, R[0][c]), e.mul(y, R[1][c])), e.mul(z, R[2][c])))
        e.set(T[r][3], e.add(e.get(T[r][3]), e.add(e.add(e.mul(x, t[0]), e.mul(y, t[1])), e.mul(z, t[2]))))
