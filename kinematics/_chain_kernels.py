"""Compiled evaluation of a :class:`~kinematics.chain.Chain` (numba, extra ``fast``).

The chain is ``C0·Z1(v1)·C1 ··· Zm(vm)·Cm`` (see :mod:`kinematics.chain`), packed into one
float array (:mod:`._packed`) so that a call passes few arguments. FK and the Jacobian share
two kernels, so a process compiles two: :func:`fk_blocks` for batches, in blocks of
configurations in column form on SIMD vectors (LLVM IR written out by :mod:`._blocks_ir`, run
on all cores above :data:`PARALLEL`), and :func:`one` for a single configuration (IR written
out by :mod:`._single_ir`, also the step of the compiled LM solver and of :mod:`._frames_kernels`). The numpy path
of :mod:`kinematics.chain` is the fallback and the cross-check (tested equal to 1e-14).
"""

from __future__ import annotations

import threading

import numpy as np
from numba import njit, types

from frames._backend import key_caches_on_sources

from ._blocks_ir import BLOCK, chain_blocks, work_size
from ._packed import pack  # noqa: F401 (the kernels' input, made by Chain.packed)
from ._single_ir import chain_one
from ._threads import split_run

PARALLEL = 10_000  # below this, one thread (a parallel launch costs more than it saves)


# Outputs of more than this many bytes are written past the cache (non-temporal stores): about half
# a last-level cache, so such an output would not be read back from the cache anyway.
STREAM = 16 << 20

_LOCAL = threading.local()  # each thread's scratch for the batch kernel


def _scratch(size: int) -> np.ndarray:
    """This thread's scratch of at least ``size`` floats, 64-byte aligned: numpy's 16-byte alignment
    leaves half the kernel's 32-byte vector loads straddling two cache lines (FK 5–10% slower)."""
    work = getattr(_LOCAL, "work", None)
    if work is None or work.shape[0] < size:
        buf = np.empty(size + 8)
        start = (-buf.ctypes.data % 64) // 8
        work = _LOCAL.work = buf[start : start + size]
    return work


@njit(cache=True, nogil=True)
def _blocks(q, dof, P, out, J, work, nt):
    """:func:`~._blocks_ir.chain_blocks` (the batch kernel, emitted as IR) as a compiled function."""
    return chain_blocks(q, dof, P, out, J, work, nt)


def fk_blocks(q, P, out, J, nt=0):
    """``q (n, dof)`` (C-contiguous) → poses ``out (n, 4, 4)`` and, when ``J (n, 6, dof)`` is not
    empty, Jacobians, on this thread (``nt`` from :func:`streaming`); the first row of q that
    holds NaN or infinity, or −1."""
    dof = q.shape[1]
    work = _scratch(work_size(dof, J.size > 0))
    return _blocks(q.reshape(-1), dof, P, out.reshape(-1), J.reshape(-1), work, nt)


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
    geometric Jacobian (:func:`~._single_ir.chain_one`, emitted as IR, as a compiled function).
    Returns False (and computes nothing) when q holds NaN or infinity."""
    return chain_one(q, P, T, J)


key_caches_on_sources(globals(), __file__)  # this package's kernels call and inline each other across files
