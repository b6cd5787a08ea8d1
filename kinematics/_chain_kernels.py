"""Compiled evaluation of a :class:`~kinematics.chain.Chain` (numba, extra ``fast``).

The chain is ``C0·Z1(v1)·C1 ··· Zm(vm)·Cm`` (see :mod:`kinematics.chain`), packed into one
float array so that a call passes few arguments. Batches run in blocks of configurations
in column form: the sine and cosine are a branch-free polynomial (:mod:`._sincos_kernels`)
that the compiler turns into SIMD code, where ``math.sin`` would stay one call per angle. Each constant's rotation is
split into a signed permutation, which costs nothing (the kernel renames and re-signs columns),
and at most three turns about coordinate axes; for DH arms and quarter-turn URDFs that leaves
one turn per joint. FK and the Jacobian share one batch kernel and one single-configuration
kernel, so a process compiles two. Above a threshold the blocks run on all cores. The numpy
path of :mod:`kinematics.chain` is the fallback and the cross-check (tested equal to 1e-14).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

from ._simd_store import load_transposed, store_fence, store_last_rows, store_transposed
from ._sincos_kernels import BIG, SINCOS, sincos
from ._threads import split_run

BLOCK = 128  # configurations per block: the block's columns (about 21 KiB for 6 joints) stay in L1
PARALLEL = 10_000  # below this, one thread (a parallel launch costs more than it saves)


# Outputs of more than this many bytes are written past the cache (non-temporal stores): about half
# a last-level cache, so such an output would not be read back from the cache anyway.
STREAM = 16 << 20

_ABS_BITS = 0x7FFF_FFFF_FFFF_FFFF  # a float64's bits without the sign
_INF_BITS = 0x7FF0_0000_0000_0000  # infinity's; NaN's are above


REC = 29  # floats per joint record in the packed chain (see pack)
_K = 14  # where the sine's constants start in the packed chain (after m, REC and C0's top 3×4)
_HEAD = _K + len(SINCOS)
_SNAP = 1e-15  # rotation entries this close to 0 or ±1 are taken as exact (cos(π/2) is 6e-17)


def _signed_permutation(R: np.ndarray):
    """``(p, σ)`` with column j of ``R`` equal to ``σ[j]·e_{p[j]}``, or None when R is not of that form."""
    p, sg = np.empty(3), np.empty(3)
    for j in range(3):
        big = np.abs(R[:, j]) > _SNAP
        if big.sum() != 1 or abs(abs(R[big, j][0]) - 1.0) > _SNAP:
            return None
        i = int(np.argmax(big))
        p[j], sg[j] = i, np.sign(R[i, j])
    return (p, sg) if sorted(p.tolist()) == [0.0, 1.0, 2.0] else None


def pack(ch) -> np.ndarray:
    """One float array: ``m``, ``REC``, C0's top 3×4, the constants of the batch kernel's sine
    (:data:`~._sincos_kernels.SINCOS`: read at run time they stay in registers), then per joint k
    a record of REC floats:
    revolute, index, mult, offset, whether C_{k+1}'s rotation R is ``Q`` alone, ``Q`` as p (3) and
    σ (3), C_{k+1}'s translation (3), R (9, row-major, for :func:`one`) and, when ``R = Q·R'`` with
    ``R' ≠ I``, the :func:`_zxz_factors` of ``R'`` (6)."""
    m = len(ch.revolute)
    P = np.zeros(_HEAD + REC * m)
    P[0], P[1] = m, REC
    P[2:_K] = ch.consts[0, :3, :].reshape(-1)
    P[_K:_HEAD] = SINCOS
    for k in range(m):
        o = _HEAD + REC * k
        C = ch.consts[k + 1]
        P[o : o + 4] = ch.revolute[k], ch.index[k], ch.mult[k], ch.offset[k]
        R = C[:3, :3]
        perm = _signed_permutation(R)
        if perm is None:  # R = Q·R' with Q a cyclic permutation that keeps R' clear of gimbal lock
            shift = int(np.argmin(np.abs(R[[2, 0, 1], 2])))
            p = (np.arange(3) + shift) % 3
            perm = (p.astype(float), np.ones(3))
            P[o + 23 : o + 29] = _zxz_factors(R[p, :])  # Qᵀ·R: row j of R' is row p_j of R
        else:
            P[o + 4] = 1.0
        P[o + 5 : o + 8], P[o + 8 : o + 11] = perm
        P[o + 11 : o + 14] = C[:3, 3]
        P[o + 14 : o + 23] = R.reshape(-1)
    return P


def _zxz_factors(R: np.ndarray) -> np.ndarray:
    """``(cos a, sin a, cos b, sin b, cos c, sin c)`` with ``R = Rz(a)·Rx(b)·Rz(c)``, from R's entries
    (``sin b`` is at least 0.8 here: see :func:`pack`)."""
    sb = math.hypot(R[0, 2], R[1, 2])
    return np.array([-R[1, 2] / sb, R[0, 2] / sb, R[2, 2], sb, R[2, 1] / sb, R[2, 0] / sb])


@njit(cache=True, nogil=True, fastmath={"contract"})
def _blocks(qf, qi, dof, P, of, jf, nt):
    """``q (n, dof)`` → poses ``out (n, 4, 4)`` and, when ``J (n, 6, dof)`` is not empty, geometric
    Jacobians (gathered as in :func:`one`), in blocks of ``BLOCK`` configurations, all as flat views
    (:func:`fk_blocks` makes them): ``qf`` is q (``qi`` its bits), ``of[16b + 4r + j]`` is
    ``out[b, r, j]`` and ``jf[6·dof·b + a·dof + d]`` is ``J[b, a, d]``. FK and the
    Jacobian share this one kernel, which is compiled once. Returns the first row of q that holds
    NaN or infinity, or −1: the caller raises (the kernel reads every value anyway, so the boundary
    check costs no pass of its own).

    Within a block, row ``4r + slot`` of the scratch ``T`` holds row r of one column of the running
    pose for every configuration. Column 3 stays in slot 3; columns 0–2 live in the slots
    ``col0..col2`` with signs ``g0..g2`` (the pose's column j is ``g_j`` times its slot). A constant
    whose rotation is a signed permutation (every DH ``α`` of 0 or ±90°, every URDF rpy of quarter
    turns) then costs no arithmetic: only the slots and signs change. Any other rotation is applied
    as three turns of two slots each, the same loop as a joint's. The Jacobians too are gathered in
    column form (scratch ``JT``, row ``a·dof + d`` for entry ``(a, d)``), so that every update is a
    SIMD loop; poses and Jacobians leave the block through 4×4 transposes (:mod:`._simd_store`),
    past the cache (non-temporal stores) for the poses when bit 0 of ``nt`` is set and for the
    Jacobians when bit 1 is (the caller sets them for outputs too large to stay in the cache, and
    only on 16-byte aligned ones).
    """
    # One assignment per statement and flat indices where they are cheap: numba's compile time grows
    # with its IR, and a tuple assignment or a 2-D index costs several IR statements. The caller
    # makes the flat views: the first use of reshape and view in a process compiles them (about 0.5 s
    # of the first call for view alone), and so does a slice assignment or np.empty of a new dtype.
    n = of.shape[0] // 16
    m = int(P[0])
    want_j = jf.shape[0] > 0
    nt_pose = (nt & 1) != 0
    nt_j = (nt & 2) != 0
    T = np.empty((12, BLOCK))
    c = np.empty(BLOCK)
    s = np.empty(BLOCK)
    qt = np.empty((dof, BLOCK))
    nj = 6 * dof if want_j else 0
    JT = np.empty((nj, BLOCK))  # the Jacobians in column form: row a·dof + d is J[·, a, d]
    slot = np.empty(3)  # float: np.empty of another dtype would compile its own version
    sign = np.empty(3)
    bad = -1
    for n0 in range(0, n, BLOCK):
        nb = min(n, n0 + BLOCK) - n0
        for r in range(12):
            cv = P[2 + r]
            row = T[r]
            for b in range(nb):
                row[b] = cv
        for e in range(nj):
            row = JT[e]
            for b in range(nb):
                row[b] = 0.0
        # q in column form (the angle loops below then read contiguous memory), four angles of four
        # configurations at a time through a transpose in registers; one at a time, each load
        # was ~9 instructions (numba's negative-index wrap among them)
        g4 = nb - nb % 4 if dof >= 4 else 0
        for b in range(0, g4, 4):
            for i0 in range(0, dof, 4):
                i = min(i0, dof - 4)  # the last four overlap the previous ones when 4 does not divide dof
                load_transposed(qf, (n0 + b) * dof + i, dof, qt, i, b)
        for i in range(dof):
            row = qt[i]
            for b in range(g4, nb):
                row[b] = qf[(n0 + b) * dof + i]
        # The largest |q| of the block, from the bits (|x| orders as its bits with the sign cleared;
        # NaN and infinity are above every finite value): the NaN check, and one range check per
        # block for the polynomial sine against amax, the power of two above |q|. As integers, the
        # maximum is a SIMD loop; as floats, it would be a chain of dependent comparisons.
        mbits = 0
        for j in range(n0 * dof, (n0 + nb) * dof):
            v = qi[j] & _ABS_BITS
            mbits = v if v > mbits else mbits
        amax = math.ldexp(1.0, (mbits >> 52) - 1022)  # inf for NaN and infinity
        if mbits >= _INF_BITS and bad < 0:
            for b in range(nb):
                for i in range(dof):
                    if bad < 0 and not math.isfinite(qf[(n0 + b) * dof + i]):
                        bad = n0 + b
        col0 = 0
        col1 = 1
        col2 = 2
        g0 = 1.0
        g1 = 1.0
        g2 = 1.0
        for k in range(m):
            o = _HEAD + REC * k
            idx = int(P[o + 1])
            x = qt[idx]
            mult = P[o + 2]
            off = P[o + 3]
            if want_j:  # this joint's column, from its z axis and origin before its motion (see one)
                rf = 1.0 if P[o] > 0.5 else 0.0  # revolute: −z×o linear, z angular; prismatic: z linear
                pf = 1.0 - rf
                gp = g2 * mult * pf
                gr = g2 * mult * rf
                for a in range(3):  # row a of the linear part: g·(pf·z − rf·(z × o)), and of the angular
                    u = a + 1 if a < 2 else 0
                    v = 3 - a - u
                    Za = T[4 * a + col2]
                    Zu = T[4 * u + col2]
                    Zv = T[4 * v + col2]
                    Wu = T[4 * u + 3]
                    Wv = T[4 * v + 3]
                    L = JT[a * dof + idx]  # a row a loop: rows of one array, LLVM cannot tell them apart
                    for b in range(nb):
                        L[b] += gp * Za[b] - gr * (Zu[b] * Wv[b] - Zv[b] * Wu[b])
                    L = JT[(3 + a) * dof + idx]
                    for b in range(nb):
                        L[b] += gr * Za[b]
            t0 = g0 * P[o + 11]  # C's translation, with the slots' signs folded in
            t1 = g1 * P[o + 12]
            t2 = g2 * P[o + 13]
            # Pass 0 is the joint and C's translation, then C's rotation Q·R': Q a signed permutation
            # (slots and signs only), R' (when not I) passes 1–3, Rz(a)·Rx(b)·Rz(c). A pass turns two
            # slots u, v: u' = u·c + v·(g_u·g_v·s), v' = v·c − u·(g_u·g_v·s); slot 3 gains
            # ta·u' + tb·v' + w·e.
            for ps in range(1 if P[o + 4] > 0.5 else 4):
                su = col1 if ps == 2 else col0
                sv = col2 if ps == 2 else col1
                sw = col0 if ps == 2 else col2
                h = g1 * g2 if ps == 2 else g0 * g1
                ta = t0 if ps == 0 else 0.0
                tb = t1 if ps == 0 else 0.0
                prismatic = ps == 0 and P[o] < 0.5  # no turn: a shift along the z column by x·gm + go
                gm = g2 * mult
                go = g2 * off + t2
                if prismatic:
                    pass
                elif ps > 0:
                    cf = P[o + 21 + 2 * ps]
                    sf = h * P[o + 22 + 2 * ps]
                    for b in range(nb):
                        c[b] = cf
                        s[b] = sf
                elif amax * abs(mult) + abs(off) < BIG:
                    for b in range(nb):  # branch-free body: vectorized by the compiler
                        c[b], sn = sincos(x[b] * mult + off, P, _K)
                        s[b] = h * sn
                else:
                    for b in range(nb):
                        v = x[b] * mult + off
                        c[b] = math.cos(v)
                        s[b] = h * math.sin(v)
                es = t2 if ps == 0 else 0.0  # a turn's shift along the z column: C's, for a joint
                for r in range(0, 12, 4):
                    X = T[r + su]
                    Y = T[r + sv]
                    Z = T[r + sw]
                    W = T[r + 3]
                    if prismatic:
                        for b in range(nb):
                            W[b] += X[b] * ta + Y[b] * tb + Z[b] * (x[b] * gm + go)
                    else:
                        for b in range(nb):
                            xx = X[b] * c[b] + Y[b] * s[b]
                            yy = Y[b] * c[b] - X[b] * s[b]
                            X[b] = xx
                            Y[b] = yy
                            W[b] += xx * ta + yy * tb + Z[b] * es
                if ps == 0:  # column j of C's signed permutation Q is σ_j times column p_j
                    slot[0] = col0
                    slot[1] = col1
                    slot[2] = col2
                    sign[0] = g0
                    sign[1] = g1
                    sign[2] = g2
                    p0 = int(P[o + 5])
                    p1 = int(P[o + 6])
                    p2 = int(P[o + 7])
                    col0 = int(slot[p0])
                    col1 = int(slot[p1])
                    col2 = int(slot[p2])
                    g0 = sign[p0] * P[o + 8]
                    g1 = sign[p1] * P[o + 9]
                    g2 = sign[p2] * P[o + 10]
        n4 = nb - nb % 4
        for b in range(0, n4, 4):  # four poses at a time: vector loads, a 4×4 transpose, vector stores
            i = 16 * (n0 + b)
            for r in range(0, 12, 4):
                store_transposed(T, r + col0, r + col1, r + col2, r + 3, b, of, i + r, 16, g0, g1, g2, 1.0, nt_pose)
            store_last_rows(of, i, nt_pose)
        for b in range(n4, nb):
            i = 16 * (n0 + b)
            for r in range(0, 12, 4):
                of[i + r] = g0 * T[r + col0, b]
                of[i + r + 1] = g1 * T[r + col1, b]
                of[i + r + 2] = g2 * T[r + col2, b]
                of[i + r + 3] = T[r + 3, b]
            of[i + 12] = 0.0
            of[i + 13] = 0.0
            of[i + 14] = 0.0
            of[i + 15] = 1.0
        if want_j:  # linear columns += ω × p, then out in rows of four entries of four configurations
            for d in range(dof):
                for a in range(3):
                    u = a + 1 if a < 2 else 0
                    v = 3 - a - u
                    Wu = JT[(3 + u) * dof + d]
                    Wv = JT[(3 + v) * dof + d]
                    Pu = T[4 * u + 3]
                    Pv = T[4 * v + 3]
                    L = JT[a * dof + d]
                    for b in range(nb):
                        L[b] += Wu[b] * Pv[b] - Wv[b] * Pu[b]
            e4 = nj - nj % 4
            for b in range(0, n4, 4):
                i = nj * (n0 + b)
                for e in range(0, e4, 4):
                    store_transposed(JT, e, e + 1, e + 2, e + 3, b, jf, i + e, nj, 1.0, 1.0, 1.0, 1.0, nt_j)
                for e in range(e4, nj):
                    for k in range(4):
                        jf[i + k * nj + e] = JT[e, b + k]
            for b in range(n4, nb):
                i = nj * (n0 + b)
                for e in range(nj):
                    jf[i + e] = JT[e, b]
    if nt:
        store_fence()  # non-temporal stores are weakly ordered
    return bad


def fk_blocks(q, P, out, J, nt=0):
    """``q (n, dof)`` (C-contiguous) → poses ``out (n, 4, 4)`` and, when ``J (n, 6, dof)`` is not
    empty, Jacobians, on this thread (:func:`_blocks` on flat views; ``nt`` from
    :func:`streaming`); the first row of q that holds NaN or infinity, or −1."""
    qf = q.reshape(-1)
    return _blocks(qf, qf.view(np.int64), q.shape[1], P, out.reshape(-1), J.reshape(-1), nt)


def streaming(out, J) -> int:
    """The ``nt`` bits for :func:`fk_blocks`: past the cache for an output larger than ``STREAM``
    bytes (16-byte aligned, as numpy's large arrays are; others take ordinary stores)."""
    nt = 0
    if out.nbytes > STREAM and out.ctypes.data % 16 == 0:
        nt |= 1
    if J.nbytes > STREAM and J.ctypes.data % 16 == 0:
        nt |= 2
    return nt


NO_J = np.empty((0, 0, 0))  # fk_blocks without Jacobians
NO_J1 = np.empty((0, 0))  # one without a Jacobian

# one's argument types on the latency paths: q and P (dof,) and (len,), T (4, 4), J (6, dof) or
# NO_J1, all float64, C-contiguous, aligned and writeable
ONE_TYPES = (types.float64[::1], types.float64[::1], types.float64[:, ::1], types.float64[:, ::1])


def one_entry():
    """:func:`one` compiled (or loaded from the cache) for :data:`ONE_TYPES`, as the compiled
    function itself: a call skips the dispatcher's matching of the arguments' types (about 165 ns
    of a 1.3 µs ``Robot.fk`` here), so it is only for arguments known to be of exactly these
    types. The function as it is where numba does not compile it (``NUMBA_DISABLE_JIT``)."""
    compile_for = getattr(one, "compile", None)
    entry = compile_for(ONE_TYPES) if compile_for is not None else None
    return entry if callable(entry) else one


def fk_blocks_parallel(q, P, out, J, nt=0):
    """:func:`fk_blocks` on slices of the batch, one per thread; the first bad row, or −1."""
    found = split_run(fk_blocks, len(q), lambda s, e: (q[s:e], P, out[s:e], J[s:e], nt), BLOCK)  # NO_J[s:e] is empty
    return min((s + r for s, r in found if r >= 0), default=-1)


@njit(cache=True)
def one(q, P, T, J):
    """One configuration ``q (dof,)`` → its pose ``T (4, 4)`` and, when ``J (6, dof)`` is not empty, its
    geometric Jacobian. Returns False (and computes nothing) when q holds NaN or infinity.

    The Jacobian is gathered on the way out: a revolute joint adds ``mult·z`` to its angular column
    and ``−mult·(z × o)`` to its linear one, a prismatic joint ``mult·z`` to the linear one; at the
    end every linear column gains ``ω × p`` (``z × (p − o)`` summed, with p known only then).
    """
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    m = int(P[0])
    want_j = J.shape[0] > 0
    for a in range(J.shape[0]):  # a loop: slice assignment compiles machinery of its own
        for d in range(J.shape[1]):
            J[a, d] = 0.0
    for r in range(3):  # T is the running product: rows r of C0·Z1·C1 ···
        for j in range(4):
            T[r, j] = P[2 + 4 * r + j]
    T[3, 0], T[3, 1], T[3, 2], T[3, 3] = 0.0, 0.0, 0.0, 1.0
    for k in range(m):
        o = _HEAD + REC * k
        idx, mult = int(P[o + 1]), P[o + 2]
        v = q[idx] * mult + P[o + 3]
        if P[o] > 0.5:
            if want_j:  # the joint's z is T's column 2, its origin column 3
                zx, zy, zz, ox, oy, oz = T[0, 2], T[1, 2], T[2, 2], T[0, 3], T[1, 3], T[2, 3]
                J[0, idx] -= mult * (zy * oz - zz * oy)
                J[1, idx] -= mult * (zz * ox - zx * oz)
                J[2, idx] -= mult * (zx * oy - zy * ox)
                J[3, idx] += mult * zx
                J[4, idx] += mult * zy
                J[5, idx] += mult * zz
            c, s = math.cos(v), math.sin(v)  # one angle: the library's, as fast here as the polynomial
            for r in range(3):
                x, y = T[r, 0], T[r, 1]
                T[r, 0], T[r, 1] = x * c + y * s, y * c - x * s
        else:
            for r in range(3):
                if want_j:
                    J[r, idx] += mult * T[r, 2]
                T[r, 3] += T[r, 2] * v
        for r in range(3):
            x, y, z = T[r, 0], T[r, 1], T[r, 2]
            T[r, 0] = x * P[o + 14] + y * P[o + 17] + z * P[o + 20]
            T[r, 1] = x * P[o + 15] + y * P[o + 18] + z * P[o + 21]
            T[r, 2] = x * P[o + 16] + y * P[o + 19] + z * P[o + 22]
            T[r, 3] += x * P[o + 11] + y * P[o + 12] + z * P[o + 13]
    if want_j:  # linear columns += ω × p
        px, py, pz = T[0, 3], T[1, 3], T[2, 3]
        for d in range(J.shape[1]):
            wx, wy, wz = J[3, d], J[4, d], J[5, d]
            J[0, d] += wy * pz - wz * py
            J[1, d] += wz * px - wx * pz
            J[2, d] += wx * py - wy * px
    return True
