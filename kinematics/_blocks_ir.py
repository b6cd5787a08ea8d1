"""The batch chain kernel, written as LLVM IR (a numba intrinsic, extra ``fast``).

``q (n, dof)`` → poses ``(n, 4, 4)`` and, on request, geometric Jacobians ``(n, 6, dof)`` of a
packed chain (:mod:`._packed`), in blocks of :data:`BLOCK` configurations held in column form:
row ``4r + slot`` of the scratch holds row r of one column of the running pose for every
configuration of the block, so every update is a loop over SIMD vectors of configurations.

Column 3 stays in slot 3; columns 0–2 live in the slots ``col0..col2`` with signs ``g0..g2``
(the pose's column j is ``g_j`` times its slot). A constant whose rotation is a signed
permutation (every DH ``α`` of 0 or ±90°, every URDF rpy of quarter turns) then costs no
arithmetic: only the slots and signs change. Any other rotation is applied as three turns of two
slots each, the same loop as a joint's. A turn of slots u, v by ``(c, s)``:
``u' = u·c + v·s``, ``v' = v·c − u·s`` (s carrying the slots' signs), and slot 3 gains
``ta·u' + tb·v' + w·es`` (the constant's translation, for a joint). The Jacobians are gathered in
column form too (row ``a·dof + d`` for entry ``(a, d)``): a revolute joint adds ``mult·z`` to its
angular column and ``−mult·(z × o)`` to its linear one, a prismatic joint ``mult·z`` to the
linear one, and at the end every linear column gains ``ω × p``. Poses and Jacobians leave the
block through 4×4 transposes (:mod:`._simd_store`), past the cache for outputs too large for it.

Why IR: numba compiled the same kernel from Python in 3–4 s on first use (2.5 s of it type
inference and lowering of its IR); written out, the vectors are explicit and the whole kernel
compiles in well under a second. Angles of :data:`~._sincos_kernels.BIG` rad and more take the
C library's sine and cosine; NaN and infinity are found from the bits of the largest ``|q|``.
"""

from __future__ import annotations

from numba import types
from numba.extending import intrinsic

from ._ir import F64, INF_BITS, LANES, Emitter, array_parts
from ._packed import HEAD, K_SINCOS, REC
from ._simd_store import load_transposed, store_entries, store_last_rows, store_transposed
from ._sincos_kernels import BIG, SINCOS, emit_sincos

__all__ = ["BLOCK", "chain_blocks", "work_size"]

BLOCK = 128  # configurations per block: the block's rows (about 21 KiB for 6 joints) stay in L1
# Floats from one row of the scratch to the next: 8 more than a block, so that rows four apart are
# not exactly 4 KiB apart (a load 4 KiB from a pending store waits for it: "4K aliasing").
ROW = BLOCK + 8
_ROW_C, _ROW_S, _ROW_Q = 12, 13, 14  # rows of the scratch: the pose's 12, cos, sin, q's dof, then J's 6·dof


def work_size(dof: int, jacobian: bool) -> int:
    """Floats of scratch :func:`chain_blocks` needs."""
    return (_ROW_Q + dof + (6 * dof if jacobian else 0)) * ROW


@intrinsic
def chain_blocks(typingctx, q, dof, P, out, J, work, nt):
    """Poses ``out`` and, when ``J`` is not empty, Jacobians of the configurations ``q``, all flat
    (contiguous 1-D float64: ``q[dof·i + k]``, ``out[16i + 4r + j]``, ``J[6·dof·i + dof·a + d]``),
    with ``work`` of :func:`work_size` floats as scratch; bit 0 of ``nt`` sends the poses past the
    cache, bit 1 the Jacobians (16-byte aligned outputs only). Returns the first configuration
    that holds NaN or infinity, or −1. Nothing is checked: :mod:`._chain_kernels` calls it."""
    sig = types.int64(q, dof, P, out, J, work, nt)

    def codegen(context, builder, signature, args):
        arrays = [array_parts(context, builder, signature.args[i], args[i]) for i in (0, 2, 3, 4, 5)]
        ints = [context.cast(builder, args[i], signature.args[i], types.int64) for i in (1, 6)]
        return _Kernel(Emitter(builder), arrays, *ints).emit()

    return sig, codegen


class _Kernel:
    """The IR of one call; methods emit its parts (see the module's docstring)."""

    def __init__(self, e: Emitter, arrays, dof, nt):
        (self.q, _), (self.P, _), (self.out, n_out), (self.J, n_j), (self.work, _) = arrays
        self.e, self.dof = e, dof
        b = e.b
        self.n = b.sdiv(n_out, e.i(16))
        self.want_j = b.icmp_signed(">", n_j, e.i(0))
        self.nj = e.select(self.want_j, e.imul(dof, e.i(6)), e.i(0))
        self.nt_pose = b.icmp_signed("!=", b.and_(nt, e.i(1)), e.i(0))
        self.nt_j = b.icmp_signed("!=", b.and_(nt, e.i(2)), e.i(0))
        self.nt = nt
        # the sine's constants, from the packed chain: as IR constants, LLVM would rematerialize them
        # from the constant pool inside the loop (they are more than the vector registers)
        self.K = [e.splat(e.load(self.P, e.i(K_SINCOS + i))) for i in range(len(SINCOS))]

    # ----------------------------------------------------------------- helpers
    def row(self, r):
        """Pointer to row ``r`` (an int or an int64 value) of the scratch."""
        e = self.e
        return e.at(self.work, e.i(r * ROW) if isinstance(r, int) else e.imul(r, e.i(ROW)))

    def jrow(self, r):
        """Row ``r`` of the Jacobians' part of the scratch."""
        e = self.e
        return self.row(e.iadd(e.iadd(r, self.dof), e.i(_ROW_Q)))

    def param(self, o, j: int):
        return self.e.load(self.P, self.e.iadd(o, self.e.i(j)))

    # -------------------------------------------------------------------- body
    def emit(self):
        e, b = self.e, self.e.b
        self.bad = e.var(e.i(-1))
        with e.loop(0, self.n, BLOCK) as n0:
            nb = e.imin(b.sub(self.n, n0), e.i(BLOCK))
            nbv = b.and_(b.add(nb, e.i(LANES - 1)), e.i(-LANES))  # the vector loops' end: lanes past nb are scratch
            self.start_block(nbv)
            self.read_q(n0, nb)
            amax = self.largest_angle(n0, nb)
            self.cols = [e.var(e.i(j)) for j in range(3)]
            self.signs = [e.var(e.f(1.0)) for _ in range(3)]
            with e.loop(0, e.to_int(e.load(self.P, e.i(0)))) as k:
                self.joint(e.iadd(e.i(HEAD), e.imul(k, e.i(REC))), nbv, amax)
            self.write_poses(n0, nb)
            with e.when(self.want_j):
                self.write_jacobians(n0, nb, nbv)
        with e.when(b.icmp_signed("!=", self.nt, e.i(0))):
            b.fence("seq_cst")  # non-temporal stores are weakly ordered
        return e.get(self.bad)

    def start_block(self, nbv) -> None:
        """The running pose is C0 (its top 3×4 at ``P[2:14]``); the Jacobians are 0."""
        e = self.e
        c0 = [e.splat(e.load(self.P, e.i(2 + r))) for r in range(12)]
        with e.lanes(nbv) as i:
            for r in range(12):
                e.vstore(c0[r], self.row(r), i)
        with e.when(self.want_j), e.loop(0, self.nj) as r:
            jr = self.jrow(r)
            with e.lanes(nbv) as i:
                e.vstore(e.vconst(0.0), jr, i)

    def read_q(self, n0, nb) -> None:
        """q's rows of the block into column form, four angles of four configurations at a time
        through a transpose in registers (the last four overlap the previous ones when 4 does not
        divide dof)."""
        e, b, dof = self.e, self.e.b, self.dof
        g4 = e.select(b.icmp_signed(">=", dof, e.i(4)), b.and_(nb, e.i(-4)), e.i(0))
        with e.loop(0, g4, 4) as i:
            first = e.imul(e.iadd(n0, i), dof)
            with e.loop(0, dof, 4) as a0:
                a = e.imin(a0, b.sub(dof, e.i(4)))
                rows = [self.row(e.iadd(a, e.i(_ROW_Q + j))) for j in range(4)]
                load_transposed(e, self.q, e.iadd(first, a), dof, rows, i)
        with e.loop(0, dof) as a:
            qrow = self.row(e.iadd(a, e.i(_ROW_Q)))
            with e.loop(g4, nb) as i:
                e.store(e.load(self.q, e.iadd(e.imul(e.iadd(n0, i), dof), a)), qrow, i)

    def largest_angle(self, n0, nb):
        """The power of two above the block's largest ``|q|`` (infinity when q holds NaN or
        infinity), from q's bits (the block's rows, contiguous): ``|x|`` orders as its bits with the
        sign cleared, NaN and infinity above every finite value, and as integers the maximum is a
        SIMD loop. Records the first bad configuration."""
        e, b = self.e, self.e.b
        lo = e.imul(n0, self.dof)
        count = e.imul(nb, self.dof)
        accs = [e.var(e.splat(e.i(0))) for _ in range(4)]  # four, so that the maxima do not wait on each other
        with e.loop(0, b.and_(count, e.i(-4 * LANES)), 4 * LANES) as j:
            at = e.iadd(lo, j)
            for u, acc in enumerate(accs):
                bits = e.abs_bits(e.vload(self.q, e.iadd(at, e.i(LANES * u))))
                cur = e.get(acc)
                e.set(acc, e.select(b.icmp_signed(">", bits, cur), bits, cur))
        vec = e.get(accs[0])
        for acc in accs[1:]:
            x = e.get(acc)
            vec = e.select(b.icmp_signed(">", x, vec), x, vec)
        top = e.var(b.extract_element(vec, e.i(0)))
        for j in range(1, LANES):
            x, cur = b.extract_element(vec, e.i(j)), e.get(top)
            e.set(top, e.select(b.icmp_signed(">", x, cur), x, cur))
        with e.loop(b.and_(count, e.i(-4 * LANES)), count) as j:
            x = e.abs_bits(e.load(self.q, e.iadd(lo, j)))
            cur = e.get(top)
            e.set(top, e.select(b.icmp_signed(">", x, cur), x, cur))
        top = e.get(top)
        first_bad = b.and_(b.icmp_signed(">=", top, e.i(INF_BITS)), b.icmp_signed("<", e.get(self.bad), e.i(0)))
        with e.when(first_bad), e.loop(0, nb) as i:
            first = e.imul(e.iadd(n0, i), self.dof)
            with e.loop(0, self.dof) as a:
                bits = e.abs_bits(e.load(self.q, e.iadd(first, a)))
                found = b.and_(b.icmp_signed(">=", bits, e.i(INF_BITS)), b.icmp_signed("<", e.get(self.bad), e.i(0)))
                with e.when(found):
                    e.set(self.bad, e.iadd(n0, i))
        exponent = e.imin(b.add(b.lshr(top, e.i(52)), e.i(1)), e.i(2047))
        return b.bitcast(b.shl(exponent, e.i(52)), F64)

    def joint(self, o, nbv, amax) -> None:
        """Joint record ``o``: its Jacobian columns, its motion with the next constant's translation,
        the constant's signed permutation and, when the rotation is more than that, its three turns."""
        e, b = self.e, self.e.b
        revolute = e.gt(self.param(o, 0), e.f(0.5))
        idx = e.to_int(self.param(o, 1))
        mult, off = self.param(o, 2), self.param(o, 3)
        x = self.row(e.iadd(idx, e.i(_ROW_Q)))
        col = [e.get(c) for c in self.cols]
        g = [e.get(s) for s in self.signs]
        with e.when(self.want_j):
            self.jacobian_columns(revolute, idx, e.mul(g[2], mult), col[2], nbv)
        t = [e.mul(g[j], self.param(o, 11 + j)) for j in range(3)]  # C's translation, signs folded in
        with e.either(revolute) as (turn, slide):
            with turn:
                h = e.mul(g[0], g[1])
                small = e.lt(e.add(e.mul(amax, _fabs(e, mult)), _fabs(e, off)), e.f(BIG))
                with e.either(small) as (poly, libm):
                    with poly:
                        self.angles(x, mult, off, h, nbv)
                    with libm:
                        self.angles_libm(x, mult, off, h, nbv)
                self.turn(col[0], col[1], col[2], self.from_rows(), t, nbv)
            with slide:  # a shift along the z column by x·gm + go, and C's translation
                gm = e.splat(e.mul(g[2], mult))
                go = e.splat(e.fma(g[2], off, t[2]))
                ta, tb = e.splat(t[0]), e.splat(t[1])
                for r in range(0, 12, 4):
                    X, Y, Z, W = (self.row(e.iadd(c, e.i(r))) for c in (col[0], col[1], col[2], e.i(3)))
                    with e.lanes(nbv) as i:
                        along = e.fma(e.vload(x, i), gm, go)
                        d = e.fma(e.vload(Z, i), along, e.fma(e.vload(Y, i), tb, e.mul(e.vload(X, i), ta)))
                        e.vstore(e.add(e.vload(W, i), d), W, i)
        # column j of C's signed permutation Q is σ_j times column p_j
        for j in range(3):
            p = e.to_int(self.param(o, 5 + j))
            is0, is1 = b.icmp_signed("==", p, e.i(0)), b.icmp_signed("==", p, e.i(1))
            e.set(self.cols[j], e.select(is0, col[0], e.select(is1, col[1], col[2])))
            e.set(self.signs[j], e.mul(e.select(is0, g[0], e.select(is1, g[1], g[2])), self.param(o, 8 + j)))
        with e.when(b.not_(e.gt(self.param(o, 4), e.f(0.5)))):  # R = Q·R', R' = Rz(a)·Rx(b)·Rz(c)
            col = [e.get(c) for c in self.cols]
            g = [e.get(s) for s in self.signs]
            with e.loop(1, 4) as ps:
                second = b.icmp_signed("==", ps, e.i(2))  # Rx turns slots 1, 2; the Rz turn 0, 1
                h = e.select(second, e.mul(g[1], g[2]), e.mul(g[0], g[1]))
                at = e.iadd(o, e.imul(ps, e.i(2)))
                cs = (e.splat(self.param(at, 21)), e.splat(e.mul(h, self.param(at, 22))))
                su, sv = e.select(second, col[1], col[0]), e.select(second, col[2], col[1])
                self.turn(su, sv, None, lambda i: cs, None, nbv)

    def angles(self, x, mult, off, h, nbv) -> None:
        """Rows cos and sin (times h) of ``x·mult + off``, by the polynomial."""
        e = self.e
        mv, ov, hv = e.splat(mult), e.splat(off), e.splat(h)
        C, S = self.row(_ROW_C), self.row(_ROW_S)
        with e.lanes(nbv) as i:
            c, s = emit_sincos(e, e.fma(e.vload(x, i), mv, ov), self.K)
            e.vstore(c, C, i)
            e.vstore(e.mul(hv, s), S, i)

    def angles_libm(self, x, mult, off, h, nbv) -> None:
        """The same by the C library's cos and sin (angles too large for the polynomial)."""
        e = self.e
        C, S = self.row(_ROW_C), self.row(_ROW_S)
        with e.loop(0, nbv) as i:
            v = e.fma(e.load(x, i), mult, off)
            e.store(e.call_intrinsic("llvm.cos", [v]), C, i)
            e.store(e.mul(h, e.call_intrinsic("llvm.sin", [v])), S, i)

    def from_rows(self):
        """``cs_at`` for :meth:`turn`: the scratch rows cos and sin."""
        e = self.e
        C, S = self.row(_ROW_C), self.row(_ROW_S)
        return lambda i: (e.vload(C, i), e.vload(S, i))

    def turn(self, su, sv, sw, cs_at, t, nbv) -> None:
        """Turn slots su, sv of every row by ``cs_at(i)`` (the cosines and sines of lanes i..);
        with the translation ``t`` (a joint), slot 3 gains ``t0·u' + t1·v' + t2·w``."""
        e = self.e
        if t is not None:
            ta, tb, es = (e.splat(v) for v in t)
        rows = []
        for r in range(0, 12, 4):
            X, Y = self.row(e.iadd(su, e.i(r))), self.row(e.iadd(sv, e.i(r)))
            Z, W = (self.row(e.iadd(sw, e.i(r))), self.row(r + 3)) if t is not None else (None, None)
            rows.append((X, Y, Z, W))
        with e.lanes(nbv) as i:  # the three rows in one loop: c and s read once (with the angles too, it spilled)
            c, s = cs_at(i)
            for X, Y, Z, W in rows:
                xv, yv = e.vload(X, i), e.vload(Y, i)
                xx = e.fma(xv, c, e.mul(yv, s))
                yy = e.fms(xv, s, e.mul(yv, c))
                e.vstore(xx, X, i)
                e.vstore(yy, Y, i)
                if t is not None:
                    w = e.fma(xx, ta, e.fma(yy, tb, e.fma(e.vload(Z, i), es, e.vload(W, i))))
                    e.vstore(w, W, i)

    def jacobian_columns(self, revolute, idx, gm, c2, nbv) -> None:
        """Joint ``idx``'s columns from its z axis (slot c2 times g2) and origin, before its motion:
        revolute, ``−z × o`` linear and ``z`` angular; prismatic, ``z`` linear."""
        e = self.e
        gr = e.splat(e.select(revolute, gm, e.f(0.0)))
        gp = e.splat(e.select(revolute, e.f(0.0), gm))
        Z = [self.row(e.iadd(c2, e.i(4 * a))) for a in range(3)]
        W = [self.row(4 * a + 3) for a in range(3)]
        L = [self.jrow(e.iadd(e.imul(e.i(a), self.dof), idx)) for a in range(6)]
        with e.lanes(nbv) as i:
            z = [e.vload(r, i) for r in Z]
            w = [e.vload(r, i) for r in W]
            for a in range(3):
                u, v = (a + 1) % 3, (a + 2) % 3
                cross = e.fms(z[v], w[u], e.mul(z[u], w[v]))
                e.vstore(e.add(e.vload(L[a], i), e.fms(gr, cross, e.mul(gp, z[a]))), L[a], i)
                e.vstore(e.fma(gr, z[a], e.vload(L[3 + a], i)), L[3 + a], i)

    def write_poses(self, n0, nb) -> None:
        """The block's poses into ``out``: four at a time through transposes, the rest one by one."""
        e, b = self.e, self.e.b
        col = [e.get(c) for c in self.cols]
        g = [e.get(s) for s in self.signs]
        G = e.splat(e.f(1.0))
        for j in range(3):
            G = b.insert_element(G, g[j], e.i(j))
        n4 = b.and_(nb, e.i(-4))
        with e.loop(0, n4, 4) as i:
            at = e.imul(e.iadd(n0, i), e.i(16))
            for r in range(0, 12, 4):
                rows = [self.row(e.iadd(c, e.i(r))) for c in (*col, e.i(3))]
                store_transposed(e, rows, i, self.out, e.iadd(at, e.i(r)), e.i(16), G, self.nt_pose)
            store_last_rows(e, self.out, at, self.nt_pose)
        with e.loop(n4, nb) as i:
            at = e.imul(e.iadd(n0, i), e.i(16))
            for r in range(0, 12, 4):
                for j, c in enumerate((*col, e.i(3))):
                    v = e.load(self.row(e.iadd(c, e.i(r))), i)
                    e.store(v if j == 3 else e.mul(g[j], v), self.out, e.iadd(at, e.i(r + j)))
            for j in range(4):
                e.store(e.f(1.0 if j == 3 else 0.0), self.out, e.iadd(at, e.i(12 + j)))

    def write_jacobians(self, n0, nb, nbv) -> None:
        """Linear columns += ω × p, then the block's Jacobians into ``J`` in rows of four entries of
        four configurations."""
        e, b, dof, nj = self.e, self.e.b, self.dof, self.nj
        with e.loop(0, dof) as d:
            Wr = [self.jrow(e.iadd(e.imul(e.i(3 + a), dof), d)) for a in range(3)]
            Pr = [self.row(4 * a + 3) for a in range(3)]
            L = [self.jrow(e.iadd(e.imul(e.i(a), dof), d)) for a in range(3)]
            with e.lanes(nbv) as i:
                w = [e.vload(r, i) for r in Wr]
                p = [e.vload(r, i) for r in Pr]
                for a in range(3):
                    u, v = (a + 1) % 3, (a + 2) % 3
                    e.vstore(e.add(e.vload(L[a], i), e.fms(w[v], p[u], e.mul(w[u], p[v]))), L[a], i)
        n4 = b.and_(nb, e.i(-4))
        e4 = b.and_(nj, e.i(-4))
        with e.loop(0, n4, 4) as i:
            at = e.imul(e.iadd(n0, i), nj)
            with e.loop(0, e4, 4) as r:
                rows = [self.jrow(e.iadd(r, e.i(j))) for j in range(4)]
                store_transposed(e, rows, i, self.J, e.iadd(at, r), nj, None, self.nt_j)
            with e.loop(e4, nj) as r:
                src = self.jrow(r)
                pairs = [(e.iadd(e.iadd(at, e.imul(e.i(k), nj)), r), e.load(src, e.iadd(i, e.i(k)))) for k in range(4)]
                store_entries(e, self.J, pairs, self.nt_j)
        with e.loop(n4, nb) as i:
            at = e.imul(e.iadd(n0, i), nj)
            with e.loop(0, nj) as r:
                e.store(e.load(self.jrow(r), i), self.J, e.iadd(at, r))


def _fabs(e: Emitter, x):
    return e.call_intrinsic("llvm.fabs", [x])
