"""The LM solver's pose error and linear solve, written as LLVM IR (numba intrinsics, extra ``fast``).

The same arithmetic, operation for operation (no fused multiply-add), as the numba-compiled
Python they replace in :mod:`._ik_kernels`; as separate compiled functions numba spent about
0.4 s lowering each on first use, which was most of the first ``robot.ik``'s compile time.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ._ir import F64, Emitter, array_structs, c_float_arrays

__all__ = ["pose_error", "solve_spd"]


def _atan2(e: Emitter, y, x):
    """The C library's atan2 (as numba's ``math.atan2``)."""
    fn = cgutils.get_or_insert_function(e.b.module, ir.FunctionType(F64, [F64, F64]), "atan2")
    return e.b.call(fn, [y, x])


def _sqrt(e: Emitter, x):
    return e.call_intrinsic("llvm.sqrt", [x])


@intrinsic
def pose_error(typingctx, T, G, err):
    """``err (6,)`` = the position error ``G·o − T·o``, then the rotation vector of ``R_G·R_Tᵀ``
    (as :func:`kinematics.ik._error`; near π the axis comes from Shepperd's quaternion, where
    the one from sin θ is inaccurate). T and G are C-contiguous 4×4 float64 arrays."""
    if not c_float_arrays((T, 2), (G, 2), (err, 1)):
        return None

    def codegen(context, builder, signature, args):
        Ta, Ga, ea = array_structs(context, builder, signature, args)
        _emit_error(Emitter(builder, fuse=False), Ta, Ga, ea.data)
        return context.get_dummy_value()

    return types.void(T, G, err), codegen


def _emit_error(e: Emitter, Ta, Ga, out) -> None:
    f = e.f
    ld_t, ld_g = e.b.extract_value(Ta.shape, 1), e.b.extract_value(Ga.shape, 1)

    def at(a, ld, i, j):
        return e.load(a.data, e.iadd(e.imul(e.i(i), ld), e.i(j)))

    for i in range(3):
        e.store(e.sub(at(Ga, ld_g, i, 3), at(Ta, ld_t, i, 3)), out, e.i(i))
    d = [[None] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            g = [at(Ga, ld_g, i, k) for k in range(3)]
            t = [at(Ta, ld_t, j, k) for k in range(3)]
            d[i][j] = e.add(e.add(e.mul(g[0], t[0]), e.mul(g[1], t[1])), e.mul(g[2], t[2]))
    vx = e.mul(f(0.5), e.sub(d[2][1], d[1][2]))
    vy = e.mul(f(0.5), e.sub(d[0][2], d[2][0]))
    vz = e.mul(f(0.5), e.sub(d[1][0], d[0][1]))
    s = _sqrt(e, e.add(e.add(e.mul(vx, vx), e.mul(vy, vy)), e.mul(vz, vz)))
    tr = e.add(e.add(d[0][0], d[1][1]), d[2][2])
    c = e.mul(f(0.5), e.sub(tr, f(1.0)))
    near_pi = e.b.and_(e.lt(c, f(-0.99)), e.lt(s, f(0.1)))
    with e.either(near_pi) as (shepperd, usual):
        with shepperd:
            # the largest of tr, d00, d11, d22 picks the case (ties to the first, as the Python did)
            k1 = e.gt(d[0][0], tr)
            best = e.select(k1, d[0][0], tr)
            k2 = e.gt(d[1][1], best)
            best = e.select(k2, d[1][1], best)
            k3 = e.gt(d[2][2], best)
            case = e.select(k3, e.i(3), e.select(k2, e.i(2), e.select(k1, e.i(1), e.i(0))))
            is1, is2, is3 = (e.b.icmp_signed("==", case, e.i(n)) for n in (1, 2, 3))

            def pick(v0, v1, v2, v3):
                return e.select(is3, v3, e.select(is2, v2, e.select(is1, v1, v0)))

            d00, d11, d22 = d[0][0], d[1][1], d[2][2]
            radicand = pick(
                e.add(f(1.0), tr),
                e.sub(e.sub(e.add(f(1.0), d00), d11), d22),
                e.sub(e.add(e.sub(f(1.0), d00), d11), d22),
                e.add(e.sub(e.sub(f(1.0), d00), d11), d22),
            )
            r = e.mul(_sqrt(e, e.select(e.gt(radicand, f(0.0)), radicand, f(0.0))), f(2.0))
            q4 = e.b.fdiv(r, f(4.0))

            def over(a, b_, plus: bool):
                return e.b.fdiv(e.add(a, b_) if plus else e.sub(a, b_), r)

            x = pick(over(d[2][1], d[1][2], False), q4, over(d[0][1], d[1][0], True), over(d[0][2], d[2][0], True))
            y = pick(over(d[0][2], d[2][0], False), over(d[0][1], d[1][0], True), q4, over(d[1][2], d[2][1], True))
            z = pick(over(d[1][0], d[0][1], False), over(d[0][2], d[2][0], True), over(d[1][2], d[2][1], True), q4)
            w = pick(q4, over(d[2][1], d[1][2], False), over(d[0][2], d[2][0], False), over(d[1][0], d[0][1], False))
            neg = e.lt(w, f(0.0))
            x, y, z, w = (e.select(neg, e.b.fneg(v), v) for v in (x, y, z, w))
            n = _sqrt(e, e.add(e.add(e.mul(x, x), e.mul(y, y)), e.mul(z, z)))
            fac = e.select(e.gt(n, f(1e-300)), e.b.fdiv(e.mul(f(2.0), _atan2(e, n, w)), n), f(2.0))
            for i, v in enumerate((x, y, z)):
                e.store(e.mul(v, fac), out, e.i(3 + i))
        with usual:
            fac = e.select(e.gt(s, f(0.0)), e.b.fdiv(_atan2(e, s, c), s), f(1.0))
            for i, v in enumerate((vx, vy, vz)):
                e.store(e.mul(v, fac), out, e.i(3 + i))


@intrinsic
def solve_spd(typingctx, A, b, x):
    """``A x = b`` for a small symmetric positive definite ``A`` (Cholesky, in place of A's lower
    triangle); False, with x not to be used, when A is not positive definite. C-contiguous float64."""
    if not c_float_arrays((A, 2), (b, 1), (x, 1)):
        return None

    def codegen(context, builder, signature, args):
        Aa, ba, xa = array_structs(context, builder, signature, args)
        return _emit_cholesky(Emitter(builder, fuse=False), Aa, ba.data, xa.data)

    return types.boolean(A, b, x), codegen


def _emit_cholesky(e: Emitter, Aa, b, x):
    bd = e.b
    n = bd.extract_value(Aa.shape, 0)
    ld = bd.extract_value(Aa.shape, 1)
    A = Aa.data

    def a(i, j):
        return e.iadd(e.imul(i, ld), j)

    ok = e.var(ir.Constant(ir.IntType(1), 1))
    with e.loop(0, n) as j, e.when(e.get(ok)):
        s = e.var(e.load(A, a(j, j)))
        with e.loop(0, j) as k:
            v = e.load(A, a(j, k))
            e.set(s, e.sub(e.get(s), e.mul(v, v)))
        positive = e.gt(e.get(s), e.f(0.0))
        e.set(ok, positive)
        with e.when(positive):
            e.store(_sqrt(e, e.get(s)), A, a(j, j))
            with e.loop(e.iadd(j, e.i(1)), n) as i:
                t = e.var(e.load(A, a(i, j)))
                with e.loop(0, j) as k:
                    e.set(t, e.sub(e.get(t), e.mul(e.load(A, a(i, k)), e.load(A, a(j, k)))))
                e.store(bd.fdiv(e.get(t), e.load(A, a(j, j))), A, a(i, j))
    with e.when(e.get(ok)):
        with e.loop(0, n) as i:  # forward: L y = b
            t = e.var(e.load(b, i))
            with e.loop(0, i) as k:
                e.set(t, e.sub(e.get(t), e.mul(e.load(A, a(i, k)), e.load(x, k))))
            e.store(bd.fdiv(e.get(t), e.load(A, a(i, i))), x, i)
        with e.loop(0, n) as step:  # back: Lᵀ x = y, i from n − 1 down
            i = bd.sub(bd.sub(n, e.i(1)), step)
            t = e.var(e.load(x, i))
            with e.loop(e.iadd(i, e.i(1)), n) as k:
                e.set(t, e.sub(e.get(t), e.mul(e.load(A, a(k, i)), e.load(x, k))))
            e.store(bd.fdiv(e.get(t), e.load(A, a(i, i))), x, i)
    return e.get(ok)
