"""A chain of frames compiled once into fixed matrices and joint axes, then evaluated in batches.

Every joint edge ``P·J(v)`` is rewritten with the seed's 7.2.2 idea: turn the
joint axis onto z (``A_V``), so ``J(v) = B·Z(v)·B⁻¹`` with ``Z`` a rotation
about z (revolute) or a shift along z (prismatic), and ``B = T(point)·A_Vᵀ``.
Consecutive fixed matrices are multiplied out, so the path from one frame to
another becomes ``C0·Z1(v1)·C1 ··· Zm(vm)·Cm``. Going *up* an edge uses its
inverse ``B·Z(−v)·B⁻¹·P⁻¹``, so any two frames of a tree give one chain.

Joint values are ``v = multiplier·q[index] + offset`` (mimic joints share an index).
Batches are evaluated in structure-of-arrays form (column, row, configuration
of the top 3×4 block) on chunks small enough to stay in cache; a handful of
configurations takes whole 4×4 products instead, which costs fewer numpy calls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frames._backend import kernel_array, use_numba
from frames._checks import first_nonfinite_row
from frames.transforms import align_z, rigid_inverse

from .joints import Prismatic, Revolute
from .trig import half_angle_cos_sin

CHUNK = 2048  # configurations per chunk: ~12·2048 doubles per temporary, well inside L2
JCHUNK = 16384  # configurations per compiled Jacobian chunk without pose_out (2 MiB of scratch poses)
_KERNELS: list = []


def _kernels():
    """The compiled kernels module, imported once (numba compiles or loads its cache then)."""
    if not _KERNELS:
        from . import _chain_kernels

        _KERNELS.append(_chain_kernels)
    return _KERNELS[0]


SMALL = 32  # up to this many configurations, evaluate whole 4×4 products instead


def _axis_frame(joint) -> np.ndarray:
    """``B``: a frame on the joint axis whose z is the axis (7.2.2's ``A_V`` transposed)."""
    B = np.eye(4)
    B[:3, :3] = align_z(joint.axis)[:3, :3].T
    if isinstance(joint, Revolute):
        # Put the origin at the foot of the perpendicular from 0: any point on the axis works.
        p = joint.point
        B[:3, 3] = p - np.dot(p, joint.axis) * joint.axis
    return B


_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[0, 1, 2] = _LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = 1.0
_LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[1, 0, 2] = -1.0


@dataclass
class Chain:
    """Compiled ``C0·Z1·C1 ··· Zm·Cm``; see the module docstring."""

    consts: np.ndarray  # (m+1, 4, 4)
    revolute: np.ndarray  # (m,) bool; False means prismatic
    index: np.ndarray  # (m,) int: which entry of q drives each joint
    mult: np.ndarray  # (m,)
    offset: np.ndarray  # (m,)
    dof: int

    # ------------------------------------------------------------- building
    @classmethod
    def from_edges(cls, items: list, dof: int) -> Chain:
        """``items``: ``("const", 4×4)`` and ``("joint", joint, index, mult, offset)`` in order."""
        consts, rev, idx, mult, off = [], [], [], [], []
        C = np.eye(4)
        for it in items:
            if it[0] == "const":
                C = C @ it[1]
                continue
            _, joint, i, m, o = it
            B = _axis_frame(joint)
            consts.append(C @ B)
            C = rigid_inverse(B)
            rev.append(isinstance(joint, Revolute))
            idx.append(i)
            mult.append(m)
            off.append(o)
        consts.append(C)
        ch = cls(
            np.array(consts), np.array(rev, bool), np.array(idx, int), np.array(mult, float), np.array(off, float), dof
        )
        ch._prepare_single()
        return ch

    def _prepare_single(self) -> None:
        # For one configuration: Zk(v)·Ck = K0 + a·Ka + b·Kb with (a, b) = (cos v, sin v) or (v, 0).
        m = len(self.revolute)
        C = self.consts[1:]
        K0, Ka, Kb = C.copy(), np.zeros((m, 4, 4)), np.zeros((m, 4, 4))
        r = self.revolute
        K0[r, 0:2] = 0.0
        Ka[r, 0], Ka[r, 1] = C[r, 0], C[r, 1]
        Kb[r, 0], Kb[r, 1] = -C[r, 1], C[r, 0]
        p = ~r
        Ka[p, 2] = C[p, 3]  # Tz(v)·C adds v·(row 3 of C) to row 2
        self._K = (K0, Ka, Kb)
        self._Kflat = np.stack([K0.reshape(m, 16), Ka.reshape(m, 16), Kb.reshape(m, 16)], 1)  # (m, 3, 16)
        self._unique = len(set(self.index.tolist())) == len(self.index)
        self._all_revolute = bool(self.revolute.all())
        self._identity_map = (
            m == self.dof
            and np.array_equal(self.index, np.arange(m))
            and np.all(self.mult == 1)
            and np.all(self.offset == 0)
        )

    @property
    def size(self) -> int:
        """Number of joints on the chain (mimic joints count; fixed edges do not)."""
        return len(self.revolute)

    def reach(self) -> float:
        """How far the end can be from the origin of ``C0`` (the base constant), at most: the
        joints' motions are pure rotations, so the end is ``t(C0)`` plus rotated copies of
        ``t(C1) … t(Cm)``, never farther than the sum of their lengths (the triangle inequality).
        Infinite when a joint slides."""
        if not self._all_revolute:
            return math.inf
        return float(np.linalg.norm(self.consts[1:, :3, 3], axis=1).sum())

    def values(self, q: np.ndarray) -> np.ndarray:
        """Chain joint values ``(..., m)`` from robot joint values ``(..., dof)``."""
        return q[..., self.index] * self.mult + self.offset

    # ----------------------------------------------------------- evaluation
    def fk_single(self, q: np.ndarray) -> np.ndarray:
        """One configuration ``(dof,)`` → ``(4, 4)``: the compiled kernel, or few numpy calls."""
        if use_numba():
            out = np.empty((4, 4))
            _kernels().one(kernel_array(q), self.packed, out, _kernels().NO_J1)
            return out
        return self.fk_single_numpy(q)

    def fk_single_numpy(self, q: np.ndarray) -> np.ndarray:
        """:meth:`fk_single` on the numpy path (the latency path without numba)."""
        v = q[self.index] * self.mult + self.offset
        coef = np.empty((len(v), 3))  # local: fk_single may run in several threads at once
        coef[:, 0] = 1.0
        if self._all_revolute:
            coef[:, 1] = np.cos(v)
            coef[:, 2] = np.sin(v)
        else:
            coef[:, 1] = np.where(self.revolute, np.cos(v), v)
            coef[:, 2] = np.where(self.revolute, np.sin(v), 0.0)
        L = np.matmul(coef[:, None, :], self._Kflat)[:, 0].reshape(-1, 4, 4)  # Σ coef·K, all joints at once
        T = self.consts[0]
        m = len(L)
        if m >= 2:  # pair neighbours in one batched product: fewer small numpy calls
            P = L[0 : m - 1 : 2] @ L[1:m:2]
            for k in range(len(P)):
                T = T @ P[k]
            return T @ L[-1] if m % 2 else T
        return T @ L[0] if m else T.copy()

    def _local(self, q: np.ndarray) -> np.ndarray:
        """``Zk(vk)·Ck`` for all joints of a small batch: ``(n, m, 4, 4)``."""
        v = q[:, self.index] * self.mult + self.offset
        a = np.where(self.revolute, np.cos(v), v)[..., None, None]
        b = np.where(self.revolute, np.sin(v), 0.0)[..., None, None]
        K0, Ka, Kb = self._K
        return K0 + a * Ka + b * Kb

    def _small(self, q: np.ndarray, want_jacobian: bool):
        # Few configurations: whole 4×4 products beat the chunked SoA loop's call overhead.
        L = self._local(q)
        n, m = len(q), self.size
        Ts = np.empty((m + 1, n, 4, 4))  # Ts[k]: the frame of joint k (its z is the axis)
        Ts[0] = self.consts[0]
        for k in range(m):
            np.matmul(Ts[k], L[:, k], out=Ts[k + 1])
        T = Ts[m]
        if not want_jacobian:
            return T, None
        z = Ts[:m, :, :3, 2]  # (m, n, 3)
        d = T[None, :, :3, 3] - Ts[:m, :, :3, 3]
        J = np.empty((n, 6, self.dof)) if self._unique and m == self.dof else np.zeros((n, 6, self.dof))
        lin = np.einsum("ijk,mnj,mnk->nim", _LEVI_CIVITA, z, d)  # z × (p − o), (n, 3, m)
        ang = z.transpose(1, 2, 0)
        if not self._all_revolute:
            p = ~self.revolute
            lin[:, :, p] = ang[:, :, p]
            ang = np.where(self.revolute, ang, 0.0)
        if self._identity_map:
            J[:, :3], J[:, 3:] = lin, ang
        else:
            cols = np.concatenate([lin, ang], 1) * self.mult
            if self._unique:
                J[:, :, self.index] = cols
            else:
                for k in range(m):
                    J[:, :, self.index[k]] += cols[:, :, k]
        return T, J

    # ------------------------------------------------------ compiled kernels
    @property
    def packed(self) -> np.ndarray:
        """The chain as one float array for the compiled kernels (:mod:`kinematics._chain_kernels`)."""
        P = self.__dict__.get("_packed")
        if P is None:
            P = self._packed = _kernels().pack(self)
        return P

    def fk_compiled(self, q: np.ndarray, out: np.ndarray) -> int:
        """:meth:`fk` into ``out`` through the compiled kernel (serial below ``PARALLEL``
        configurations); returns the first row of ``q`` that holds NaN or infinity, or −1."""
        k = _kernels()
        q = kernel_array(q)
        run = k.fk_blocks_parallel if len(q) >= k.PARALLEL else k.fk_blocks
        return run(q, self.packed, out, k.NO_J, k.streaming(out, k.NO_J))

    def jacobian_compiled(self, q: np.ndarray, out: np.ndarray, pose_out: np.ndarray | None = None) -> int:
        """:meth:`jacobian` into ``out`` through the compiled kernel; returns the first row of ``q``
        that holds NaN or infinity, or −1."""
        k = _kernels()
        q = kernel_array(q)
        n = len(q)
        run = k.fk_blocks_parallel if n >= k.PARALLEL else k.fk_blocks
        if pose_out is not None:
            return run(q, self.packed, pose_out, out, k.streaming(pose_out, out))
        T = np.empty((min(n, JCHUNK), 4, 4))  # the poses are scratch here: a chunk's worth, reused
        nt = k.streaming(T, out)
        for s in range(0, n, JCHUNK):
            e = min(n, s + JCHUNK)
            bad = run(q[s:e], self.packed, T[: e - s], out[s:e], nt)
            if bad >= 0:
                return s + bad
        return -1

    def fk(self, q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Batched forward kinematics: ``q (n, dof)`` → ``(n, 4, 4)`` (NaN in, NaN out: the checks
        are the caller's, see :meth:`fk_checked`)."""
        if use_numba():
            if out is None:
                out = np.empty((q.shape[0], 4, 4))
            self.fk_compiled(q, out)
            return out
        return self.fk_numpy(q, out)

    def fk_checked(self, q: np.ndarray, out: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """:meth:`fk`, and the first row of ``q`` that holds NaN or infinity (−1: none). The compiled
        kernel finds it while it reads q; the numpy path scans q first and then skips the work.
        When there is one, the poses are not to be used (with ``out=``, some rows are written)."""
        if use_numba():
            if out is None:
                out = np.empty((q.shape[0], 4, 4))
            return out, self.fk_compiled(q, out)
        bad = first_nonfinite_row(q)
        if bad >= 0:
            return (np.empty((q.shape[0], 4, 4)) if out is None else out), bad
        return self.fk_numpy(q, out), -1

    def fk_numpy(self, q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """:meth:`fk` on the numpy path (the fallback, and the check of the kernels)."""
        n = q.shape[0]
        if n <= SMALL and out is None:
            return self._small(q, False)[0]
        if out is None:
            out = np.empty((n, 4, 4))
        for s in range(0, n, CHUNK):
            e = min(n, s + CHUNK)
            acc = self._run(q[s:e], None)
            out[s:e, :3, :] = acc.transpose(2, 1, 0)
            out[s:e, 3, :3] = 0.0
            out[s:e, 3, 3] = 1.0
        return out

    def residual(self, q: np.ndarray, target: np.ndarray, repeat: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Position error (m) and rotation angle (rad) between FK of ``q (n, dof)`` and
        ``target``, without building the 4×4 results.

        ``target`` is ``(n // repeat, 4, 4)``: each target serves ``repeat`` consecutive
        configurations (the 8 IK branches of one pose). The angle is
        ``2·asin(‖R − R*‖_F / √8)``: exact, and accurate for tiny angles (unlike the
        trace formula, which loses half the digits there).
        """
        return self.residual_joint_major(np.ascontiguousarray(q.T), target, repeat)

    def residual_joint_major(
        self, qT: np.ndarray, target: np.ndarray, repeat: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`residual` for joint-major values ``qT (dof, n)``."""
        n = qT.shape[1]
        dp, dr = np.empty(n), np.empty(n)
        step = CHUNK - CHUNK % repeat
        for s in range(0, n, step):
            e = min(n, s + step)
            d4 = self._run_joint_major(qT[:, s:e], None).reshape(4, 3, -1, repeat)
            d4 -= target[s // repeat : e // repeat, :3, :].transpose(2, 1, 0)[..., None]
            d = d4.reshape(4, 3, -1)
            dp[s:e] = np.sqrt(np.einsum("in,in->n", d[3], d[3]))
            dr[s:e] = np.sqrt(np.einsum("jin,jin->n", d[:3], d[:3]))
        return dp, 2.0 * np.arcsin(np.minimum(dr / np.sqrt(8.0), 1.0))

    def jacobian(self, q: np.ndarray, out: np.ndarray | None = None, pose_out: np.ndarray | None = None):
        """Geometric Jacobian ``(n, 6, dof)`` (linear rows first) in the chain's first frame (NaN in,
        NaN out; see :meth:`jacobian_checked`)."""
        if use_numba():
            if out is None:
                out = np.empty((len(q), 6, self.dof))
            self.jacobian_compiled(q, out, pose_out)
            return out
        return self.jacobian_numpy(q, out, pose_out)

    def jacobian_checked(
        self, q: np.ndarray, out: np.ndarray | None = None, pose_out: np.ndarray | None = None
    ) -> tuple[np.ndarray, int]:
        """:meth:`jacobian`, and the first row of ``q`` that holds NaN or infinity (−1: none)."""
        if use_numba():
            if out is None:
                out = np.empty((len(q), 6, self.dof))
            return out, self.jacobian_compiled(q, out, pose_out)
        bad = first_nonfinite_row(q)
        if bad >= 0:
            return (np.empty((len(q), 6, self.dof)) if out is None else out), bad
        return self.jacobian_numpy(q, out, pose_out), -1

    def jacobian_numpy(self, q: np.ndarray, out: np.ndarray | None = None, pose_out: np.ndarray | None = None):
        """:meth:`jacobian` on the numpy path."""
        n = q.shape[0]
        if n <= SMALL and out is None:
            T, J = self._small(q, True)
            if pose_out is not None:
                pose_out[...] = T
            return J
        if out is None:
            out = np.empty((n, 6, self.dof))
        m = self.size
        for s in range(0, n, CHUNK):
            e = min(n, s + CHUNK)
            axes = np.empty((m, 2, 3, e - s))  # per joint: z axis and origin, in SoA form
            acc = self._run(q[s:e], axes)
            p = acc[3]
            z, o = axes[:, 0], axes[:, 1]
            lin = np.where(self.revolute[:, None, None], np.cross(z, p[None] - o, axis=1), z)
            ang = np.where(self.revolute[:, None, None], z, 0.0)
            cols = np.concatenate([lin, ang], axis=1) * self.mult[:, None, None]  # (m, 6, nc)
            if self._unique:
                out[s:e] = 0.0
                out[s:e, :, self.index] = cols.transpose(2, 1, 0)
            else:
                J = np.zeros((self.dof, 6, e - s))
                np.add.at(J, self.index, cols)  # mimic joints add into their source column
                out[s:e] = J.transpose(2, 1, 0)
            if pose_out is not None:
                pose_out[s:e, :3, :] = acc.transpose(2, 1, 0)
                pose_out[s:e, 3] = (0.0, 0.0, 0.0, 1.0)
        return out

    def _run(self, q: np.ndarray, axes: np.ndarray | None) -> np.ndarray:
        """Evaluate one chunk; returns rows 0..2 of the result as ``(4, 3, nc)``: column, row, config.

        Columns first makes each column a contiguous block, so the rotation about z
        mixes two blocks and the product with a fixed matrix is one BLAS call
        ``(4×4)·(4 × 3nc)``.
        """
        return self._run_joint_major(np.ascontiguousarray(q.T), axes)

    def _run_joint_major(self, qT: np.ndarray, axes: np.ndarray | None) -> np.ndarray:
        """:meth:`_run` for joint-major values ``qT (dof, nc)``."""
        nc = qT.shape[1]
        v = qT if self._identity_map else qT[self.index] * self.mult[:, None] + self.offset[:, None]
        rev = self.revolute
        empty = np.empty((0, nc))
        cos, sin = half_angle_cos_sin(v if self._all_revolute else v[rev]) if rev.any() else (empty, empty)
        acc = np.empty((4, 3, nc))
        C0 = self.consts[0][:3, :].T  # its columns, (4, 3)
        acc[...] = C0[:, :, None]
        buf = np.empty_like(acc)
        t1 = np.empty((3, nc))
        t2 = np.empty((3, nc))
        r = 0
        for k in range(self.size):
            if axes is not None:
                axes[k, 0] = acc[2]
                axes[k, 1] = acc[3]
            x, y = acc[0], acc[1]
            if k == 0 and rev[0]:
                # The first rotation acts on constant columns: outer products, no read of acc.
                c, s = cos[0], sin[0]
                r = 1
                np.multiply.outer(C0[0], c, out=x)
                x += np.multiply.outer(C0[1], s, out=t1)
                np.multiply.outer(C0[1], c, out=y)
                y -= np.multiply.outer(C0[0], s, out=t2)
            elif rev[k]:
                c, s = cos[r], sin[r]
                r += 1
                np.multiply(x, c, out=t1)
                np.multiply(y, s, out=t2)
                t1 += t2
                np.multiply(y, c, out=y)
                np.multiply(x, s, out=t2)
                y -= t2
                x[...] = t1
            else:
                acc[3] += acc[2] * v[k]
            np.matmul(self.consts[k + 1].T, acc.reshape(4, 3 * nc), out=buf.reshape(4, 3 * nc))
            acc, buf = buf, acc
        return acc


def chain_items(tree, source: str, target: str, index_of) -> list:
    """Edges from ``source`` to ``target`` as items for :meth:`Chain.from_edges`.

    ``index_of(joint)`` returns ``(index, multiplier, offset)`` for a joint.

    Parameters
    ----------
    tree : FrameTree
    source, target : str
        The chain runs from ``source`` to ``target`` (it evaluates ``T_source_target``).
    index_of : callable

    Returns
    -------
    list of items
    """
    up, down = tree._split_path(source, target)
    items: list = []
    for name in up[:-1]:  # going up: inverse edges, source first
        P, j = tree._pose[name], tree._joint[name]
        if j is not None and j.dof > 0:
            i, m, o = index_of(j)
            items.append(("joint", j, i, -m, -o))
        items.append(("const", rigid_inverse(P)))
    for name in reversed(down[:-1]):  # going down from the common ancestor
        P, j = tree._pose[name], tree._joint[name]
        items.append(("const", P))
        if j is not None and j.dof > 0:
            i, m, o = index_of(j)
            items.append(("joint", j, i, m, o))
    return items


__all__ = ["Chain", "chain_items", "CHUNK", "Prismatic", "Revolute"]
