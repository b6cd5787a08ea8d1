"""A chain of frames compiled once into fixed matrices and joint axes, then evaluated in batches.

Every joint edge ``P·J(v)`` is rewritten with the seed's 7.2.2 idea: turn the
joint axis onto z (``A_V``), so ``J(v) = B·Z(v)·B⁻¹`` with ``Z`` a rotation
about z (revolute) or a shift along z (prismatic), and ``B = T(point)·A_Vᵀ``.
Consecutive fixed matrices are multiplied out, so the path from one frame to
another becomes ``C0·Z1(v1)·C1 ··· Zm(vm)·Cm``. Going *up* an edge uses its
inverse ``B·Z(−v)·B⁻¹·P⁻¹``, so any two frames of a tree give one chain.

Joint values are ``v = multiplier·q[index] + offset`` (mimic joints share an index).
Two evaluators, each one formula for every batch size (same question, same bits): the compiled
core (``core/chain_kernel.hpp``, through :mod:`frames.backend`) and the numpy path here, which
holds the top 3×4 block in structure-of-arrays form (column, row, configuration) on chunks small
enough to stay in cache and uses only elementwise operations (no BLAS, whose results may depend
on where an element sits in a batch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frames.backend import core, kernel_array, threads
from frames.checks import first_nonfinite_row
from frames.transforms import align_z, rigid_inverse
from kinematics._packed import pack
from kinematics.errors import JointValueError
from kinematics.joints import Prismatic, Revolute

CHUNK = 2048  # configurations per numpy chunk: ~12·2048 doubles per temporary, well inside L2
PARALLEL = 10_000  # from this many configurations the compiled core runs on every core
# Outputs of more than this many bytes are written past the cache (non-temporal stores): about half
# a last-level cache, so such an output would not be read back from the cache anyway.
STREAM = 16 << 20


def _axis_frame(joint) -> np.ndarray:
    """``B``: a frame on the joint axis whose z is the axis (7.2.2's ``A_V`` transposed)."""
    B = np.eye(4)
    B[:3, :3] = align_z(joint.axis)[:3, :3].T
    if isinstance(joint, Revolute):
        # Put the origin at the foot of the perpendicular from 0: any point on the axis works.
        p = joint.point
        B[:3, 3] = p - np.dot(p, joint.axis) * joint.axis
    return B


def check_out(out, shape: tuple, what: str = "out") -> np.ndarray:
    """``out`` if it is a writeable, aligned, C-contiguous float64 ndarray of ``shape``; otherwise
    :class:`JointValueError` saying what it is (an output of another layout is never ignored).

    Parameters
    ----------
    out : ndarray
        An array to write the result into (C-contiguous float64 of the result's shape).
    shape : tuple
        A collision shape.
    what : str, optional

    Returns
    -------
    ndarray
    """
    if (
        isinstance(out, np.ndarray)
        and out.shape == shape
        and out.dtype == np.float64
        and out.flags.c_contiguous
        and out.flags.writeable
        and out.flags.aligned
    ):
        return out
    got = (
        f"{out.dtype} {out.shape}{'' if out.flags.writeable else ', read-only'}"
        f"{'' if out.flags.c_contiguous else ', not C-contiguous'}"
        if isinstance(out, np.ndarray)
        else type(out).__name__
    )
    raise JointValueError(f"{what} must be a writeable C-contiguous float64 array of shape {shape}, got {got}")


def streaming(*outs: np.ndarray | None) -> int:
    """The compiled core's ``nt`` bits: bit k set sends output k past the cache (larger than
    :data:`STREAM` bytes and 16-byte aligned, as numpy's large arrays are).

    Parameters
    ----------
    *outs : ndarray, optional

    Returns
    -------
    int
    """
    nt = 0
    for k, a in enumerate(outs):
        if a is not None and a.nbytes > STREAM and a.ctypes.data % 16 == 0:
            nt |= 1 << k
    return nt


@dataclass
class Chain:
    """Compiled ``C0·Z1·C1 ··· Zm·Cm``; see the module docstring.

    Attributes
    ----------
    consts : ndarray
        (m+1, 4, 4)
    revolute : ndarray
        (m,) bool; False means prismatic
    index : ndarray
        (m,) int: which entry of q drives each joint
    mult : ndarray
        (m,)
    offset : ndarray
        (m,)
    dof : int
    """

    consts: np.ndarray  # (m+1, 4, 4)
    revolute: np.ndarray  # (m,) bool; False means prismatic
    index: np.ndarray  # (m,) int: which entry of q drives each joint
    mult: np.ndarray  # (m,)
    offset: np.ndarray  # (m,)
    dof: int

    # ------------------------------------------------------------- building
    @classmethod
    def from_edges(cls, items: list, dof: int) -> Chain:
        """``items``: ``("const", 4×4)`` and ``("joint", joint, index, mult, offset)`` in order.

        Parameters
        ----------
        items : list
        dof : int

        Returns
        -------
        Chain
        """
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
        return cls(
            np.array(consts), np.array(rev, bool), np.array(idx, int), np.array(mult, float), np.array(off, float), dof
        )

    def __post_init__(self) -> None:
        m = len(self.revolute)
        self._unique = len(set(self.index.tolist())) == len(self.index)
        self._all_revolute = bool(self.revolute.all())
        self._identity_map = (
            m == self.dof
            and np.array_equal(self.index, np.arange(m))
            and np.all(self.mult == 1)
            and np.all(self.offset == 0)
        )
        self.packed = pack(self)  # the compiled core's input
        self._consts_list = self.consts[1:, :3, :].tolist()  # for _fk_floats
        self._rev_list = self.revolute.tolist()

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
        """Chain joint values ``(..., m)`` from robot joint values ``(..., dof)``.

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        ndarray
        """
        return q[..., self.index] * self.mult + self.offset

    # ----------------------------------------------------------- evaluation
    def fk_single(self, q: np.ndarray) -> np.ndarray:
        """One configuration ``(dof,)`` → ``(4, 4)`` (the same bits as any row of :meth:`fk`).

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        ndarray
        """
        c = core()
        if c is not None:
            T = c.fk_one(kernel_array(q), self.packed)  # None for NaN in q: NaN out, as fk gives
            return np.full((4, 4), np.nan) if T is None else T
        return self._fk_floats(q)

    def _fk_floats(self, q: np.ndarray) -> np.ndarray:
        """:meth:`fk_numpy` of one configuration in plain floats (the numpy calls would cost ten
        times more than the arithmetic): the same operations in the same order, so the same bits
        as the configuration's row of a batch (the cosines and sines from one numpy call each)."""
        v = q[self.index] * self.mult + self.offset if not self._identity_map else q
        cos, sin = np.cos(v).tolist(), np.sin(v).tolist()
        vals = v.tolist()
        C0 = self.consts[0].tolist()
        T = [C0[0], C0[1], C0[2]]  # rows of the running top 3×4
        consts = self._consts_list
        rev = self._rev_list
        for k in range(len(rev)):
            if rev[k]:
                c, s = cos[k], sin[k]
                T = [[x * c + y * s, y * c - x * s, z, o] for x, y, z, o in T]
            else:
                w = vals[k]
                T = [[x, y, z, o + z * w] for x, y, z, o in T]
            (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3) = consts[k]
            T = [
                [
                    (x * a0 + y * b0) + z * c0,
                    (x * a1 + y * b1) + z * c1,
                    (x * a2 + y * b2) + z * c2,
                    o + ((x * a3 + y * b3) + z * c3),
                ]
                for x, y, z, o in T
            ]
        return np.array(T + [[0.0, 0.0, 0.0, 1.0]])

    def fk(self, q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Batched forward kinematics: ``q (n, dof)`` → ``(n, 4, 4)`` (NaN in, NaN out: the checks
        are the caller's, see :meth:`fk_checked`).

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).

        Returns
        -------
        ndarray
        """
        return self.fk_checked(q, out)[0]

    def fk_checked(self, q: np.ndarray, out: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """:meth:`fk`, and the first row of ``q`` that holds NaN or infinity (−1: none). The compiled
        core finds it while it reads q; the numpy path scans q first and then skips the work.
        When there is one, the poses are not to be used (with ``out=``, some rows are written).

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).

        Returns
        -------
        tuple[ndarray, int]
        """
        n = q.shape[0]
        out = np.empty((n, 4, 4)) if out is None else check_out(out, (n, 4, 4))
        c = core()
        if c is not None:
            par = threads() if n >= PARALLEL else 1
            return out, c.fk_batch(kernel_array(q), self.packed, out, None, streaming(out), par)
        bad = first_nonfinite_row(q)
        if bad >= 0:
            return out, bad
        return self.fk_numpy(q, out), -1

    def fk_numpy(self, q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """:meth:`fk` on the numpy path (the fallback, and the check of the compiled core).

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).

        Returns
        -------
        ndarray
        """
        n = q.shape[0]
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

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).
        target : ndarray
            The frame the result is expressed in.
        repeat : int, optional

        Returns
        -------
        tuple[ndarray, ndarray]
        """
        return self.residual_joint_major(np.ascontiguousarray(q.T), target, repeat)

    def residual_joint_major(
        self, qT: np.ndarray, target: np.ndarray, repeat: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`residual` for joint-major values ``qT (dof, n)``.

        Parameters
        ----------
        qT : ndarray
        target : ndarray
            The frame the result is expressed in.
        repeat : int, optional

        Returns
        -------
        tuple[ndarray, ndarray]
        """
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
        NaN out; see :meth:`jacobian_checked`).

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).
        pose_out : ndarray, optional
        """
        return self.jacobian_checked(q, out, pose_out)[0]

    def jacobian_checked(
        self, q: np.ndarray, out: np.ndarray | None = None, pose_out: np.ndarray | None = None
    ) -> tuple[np.ndarray, int]:
        """:meth:`jacobian`, and the first row of ``q`` that holds NaN or infinity (−1: none).

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).
        pose_out : ndarray, optional

        Returns
        -------
        tuple[ndarray, int]
        """
        n = len(q)
        out = np.empty((n, 6, self.dof)) if out is None else check_out(out, (n, 6, self.dof))
        if pose_out is not None:
            check_out(pose_out, (n, 4, 4), "pose_out")
        c = core()
        if c is not None:
            q = kernel_array(q)
            par = threads() if n >= PARALLEL else 1
            if pose_out is not None:
                return out, c.fk_batch(q, self.packed, pose_out, out, streaming(pose_out, out), par)
            return out, c.fk_batch(q, self.packed, None, out, streaming(None, out), par)  # no poses written
        bad = first_nonfinite_row(q)
        if bad >= 0:
            return out, bad
        return self.jacobian_numpy(q, out, pose_out), -1

    def jacobian_numpy(self, q: np.ndarray, out: np.ndarray | None = None, pose_out: np.ndarray | None = None):
        """:meth:`jacobian` on the numpy path: ``z × (p − o)`` per joint (an independent check of
        the core's ``Σ z × o`` then ``ω × p``).

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).
        pose_out : ndarray, optional
        """
        n = q.shape[0]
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
        """Evaluate one chunk; returns rows 0..2 of the result as ``(4, 3, nc)``: column, row, config."""
        return self._run_joint_major(np.ascontiguousarray(q.T), axes)

    def _run_joint_major(self, qT: np.ndarray, axes: np.ndarray | None) -> np.ndarray:
        """:meth:`_run` for joint-major values ``qT (dof, nc)``: elementwise operations only, so a
        configuration's bits do not depend on the chunk it is in."""
        nc = qT.shape[1]
        v = qT if self._identity_map else qT[self.index] * self.mult[:, None] + self.offset[:, None]
        acc = np.empty((4, 3, nc))
        acc[...] = self.consts[0][:3, :].T[:, :, None]
        new = np.empty((3, 3, nc))
        t = np.empty((3, nc))
        for k in range(self.size):
            if axes is not None:
                axes[k, 0] = acc[2]
                axes[k, 1] = acc[3]
            if self.revolute[k]:
                c, s = np.cos(v[k]), np.sin(v[k])
                x, y = acc[0].copy(), acc[1]
                acc[0] *= c
                acc[0] += np.multiply(y, s, out=t)
                y *= c
                y -= np.multiply(x, s, out=t)
            else:
                acc[3] += acc[2] * v[k]
            C = self.consts[k + 1]
            for j in range(3):  # new column j: x·R0j + y·R1j + z·R2j
                np.multiply(acc[0], C[0, j], out=new[j])
                new[j] += np.multiply(acc[1], C[1, j], out=t)
                new[j] += np.multiply(acc[2], C[2, j], out=t)
            tr = np.multiply(acc[0], C[0, 3])
            tr += np.multiply(acc[1], C[1, 3], out=t)
            tr += np.multiply(acc[2], C[2, 3], out=t)
            acc[3] += tr
            acc[:3] = new
        return acc


def chain_items(tree, source: str, target: str, index_of) -> list:
    """Edges from ``source`` to ``target`` as items for :meth:`Chain.from_edges`.

    ``index_of(joint)`` returns ``(index, multiplier, offset)`` for a joint.

    Parameters
    ----------
    tree : FrameTree
        A frame tree.
    source, target : str
        The chain runs from ``source`` to ``target`` (it evaluates ``T_source_target``).
    index_of : callable

    Returns
    -------
    list of items
    """
    up, down = tree.split_path(source, target)
    items: list = []
    for name in up[:-1]:  # going up: inverse edges, source first
        P, j = tree.pose(name), tree.joint(name)
        if j is not None and j.dof > 0:
            i, m, o = index_of(j)
            items.append(("joint", j, i, -m, -o))
        items.append(("const", rigid_inverse(P)))
    for name in reversed(down[:-1]):  # going down from the common ancestor
        P, j = tree.pose(name), tree.joint(name)
        items.append(("const", P))
        if j is not None and j.dof > 0:
            i, m, o = index_of(j)
            items.append(("joint", j, i, m, o))
    return items


__all__ = ["Chain", "chain_items", "check_out", "streaming", "CHUNK", "PARALLEL", "Prismatic", "Revolute"]
