"""A few words of LLVM IR for the kernels written as numba intrinsics (extra ``fast``).

The batch chain kernel (:mod:`._blocks_ir`) is emitted as IR directly rather than compiled from
Python by numba: numba's type inference and lowering of a kernel that size took 2–3 s on first
use, the IR takes a fraction of that, and its SIMD code is written out instead of left to the
loop vectorizer. :class:`Emitter` wraps an ``llvmlite`` builder with what that code needs: float
arithmetic that may fuse a multiply and an add (as numba's ``fastmath={"contract"}``, and nothing
else), vectors of :data:`LANES` doubles, variables, counted loops and branches.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from llvmlite import ir
from numba import types
from numba.core import cgutils

__all__ = [
    "ABS_BITS",
    "F64",
    "I64",
    "INF_BITS",
    "LANES",
    "V",
    "VI",
    "Emitter",
    "array_parts",
    "array_structs",
    "c_float_arrays",
]

F64 = ir.DoubleType()
I64 = ir.IntType(64)
I32 = ir.IntType(32)
LANES = 4  # doubles per vector: AVX2's width; LLVM splits or joins them for other targets
V = ir.VectorType(F64, LANES)
VI = ir.VectorType(I64, LANES)
_FAST = ("contract",)  # a·b + c may be one fused multiply-add; no other reassociation
ABS_BITS = 0x7FFF_FFFF_FFFF_FFFF  # a float64's bits without the sign
INF_BITS = 0x7FF0_0000_0000_0000  # infinity's; NaN's are above: |x| as bits orders as |x| does


def c_float_arrays(*typed) -> bool:
    """Whether each ``(numba type, ndim)`` given is a C-contiguous float64 array of that many
    dimensions (what the intrinsics accept)."""
    return all(
        isinstance(a, types.Array) and a.dtype == types.float64 and a.layout == "C" and a.ndim == nd for a, nd in typed
    )


def array_structs(context, builder, signature, args) -> list:
    """The numba array structs (``.data``, ``.nitems``, ``.shape``) of an intrinsic's arguments."""
    return [cgutils.create_struct_proxy(t)(context, builder, value=v) for t, v in zip(signature.args, args)]


def array_parts(context, builder, arrty, value):
    """``(data pointer, number of items)`` of a numba array argument."""
    a = cgutils.create_struct_proxy(arrty)(context, builder, value=value)
    return a.data, a.nitems


class Emitter:
    """Emit into ``builder``: ``e.add(x, y)``, ``e.vload(p, i)``, ``with e.loop(0, n) as i: ...``.
    Arithmetic works lane-wise on doubles and on vectors of them alike."""

    def __init__(self, builder: ir.IRBuilder, fuse: bool = True):
        self.b = builder
        self.flags = _FAST if fuse else ()  # fuse=False: every operation rounded on its own

    # ---------------------------------------------------------------- constants
    @staticmethod
    def f(x: float) -> ir.Constant:
        return ir.Constant(F64, float(x))

    @staticmethod
    def i(x: int) -> ir.Constant:
        return ir.Constant(I64, int(x))

    @staticmethod
    def vconst(x: float) -> ir.Constant:
        return ir.Constant(V, [float(x)] * LANES)

    def splat(self, x):
        """A vector of ``x`` (a double or an int64) in every lane."""
        one = self.b.insert_element(ir.Constant(ir.VectorType(x.type, LANES), ir.Undefined), x, ir.Constant(I32, 0))
        return self.b.shuffle_vector(one, one, ir.Constant(ir.VectorType(I32, LANES), [0] * LANES))

    def abs_bits(self, x):
        """The bits of ``|x|`` (a double, or a vector of them) as int64: compared as integers they
        order as the values do, NaN and infinity (at :data:`INF_BITS` and above) over every finite one."""
        ity = VI if isinstance(x.type, ir.VectorType) else I64
        mask = self.splat(self.i(ABS_BITS)) if ity is VI else self.i(ABS_BITS)
        return self.b.and_(self.b.bitcast(x, ity), mask)

    # --------------------------------------------------------------- arithmetic
    def add(self, x, y):
        return self.b.fadd(x, y, flags=self.flags)

    def sub(self, x, y):
        return self.b.fsub(x, y, flags=self.flags)

    def mul(self, x, y):
        return self.b.fmul(x, y, flags=self.flags)

    def fma(self, x, y, z):
        """``x·y + z`` (one rounding where the target fuses them)."""
        return self.add(self.mul(x, y), z)

    def fms(self, x, y, z):
        """``z − x·y``."""
        return self.sub(z, self.mul(x, y))

    def gt(self, x, y):
        return self.b.fcmp_ordered(">", x, y)

    def lt(self, x, y):
        return self.b.fcmp_ordered("<", x, y)

    def select(self, cond, x, y):
        return self.b.select(cond, x, y)

    def imin(self, x, y):
        return self.b.select(self.b.icmp_signed("<", x, y), x, y)

    def iadd(self, x, y):
        return self.b.add(x, y)

    def imul(self, x, y):
        return self.b.mul(x, y)

    def to_int(self, x):
        """A float that holds an integer (an index in a packed array) as int64."""
        return self.b.fptosi(x, I64)

    # ------------------------------------------------------------------- memory
    def at(self, ptr, index):
        return self.b.gep(ptr, [index], inbounds=True)

    def load(self, ptr, index):
        return self.b.load(self.at(ptr, index), align=8)

    def store(self, value, ptr, index) -> None:
        self.b.store(value, self.at(ptr, index), align=8)

    def vload(self, ptr, index):
        """``ptr[index : index + LANES]`` as a vector."""
        return self.b.load(self.b.bitcast(self.at(ptr, index), V.as_pointer()), align=8)

    def vstore(self, value, ptr, index) -> None:
        self.b.store(value, self.b.bitcast(self.at(ptr, index), V.as_pointer()), align=8)

    def var(self, init):
        """A mutable variable (a stack slot: LLVM keeps it in a register), set to ``init``."""
        slot = cgutils.alloca_once(self.b, init.type)
        self.b.store(init, slot)
        return slot

    def get(self, slot):
        return self.b.load(slot)

    def set(self, slot, value) -> None:
        self.b.store(value, slot)

    # ------------------------------------------------------------ control flow
    @contextmanager
    def loop(self, start, stop, step: int = 1) -> Iterator[ir.Value]:
        """``for i in range(start, stop, step)`` (int64, ``step`` > 0 a constant): the body is
        what is emitted inside the ``with``."""
        b = self.b
        head = b.append_basic_block("loop")
        body = b.append_basic_block("loop.body")
        end = b.append_basic_block("loop.end")
        start = start if isinstance(start, ir.Value) else self.i(start)
        stop = stop if isinstance(stop, ir.Value) else self.i(stop)
        pre = b.block
        b.branch(head)
        b.position_at_end(head)
        i = b.phi(I64)
        i.add_incoming(start, pre)
        b.cbranch(b.icmp_signed("<", i, stop), body, end)
        b.position_at_end(body)
        yield i
        i.add_incoming(b.add(i, self.i(step)), b.block)
        b.branch(head)
        b.position_at_end(end)

    @contextmanager
    def lanes(self, stop) -> Iterator[ir.Value]:
        """A loop over ``[0, stop)`` in steps of ``LANES`` (``stop`` a multiple of it), with the
        first lane's index."""
        with self.loop(0, stop, LANES) as i:
            yield i

    def when(self, cond):
        """``with e.when(cond): ...``: the body runs only where ``cond`` (an i1) holds."""
        return self.b.if_then(cond)

    def either(self, cond):
        """``with e.either(cond) as (then, otherwise): with then: ... with otherwise: ...``."""
        return self.b.if_else(cond)

    def call_intrinsic(self, name: str, args: Sequence[ir.Value]):
        """An LLVM intrinsic such as ``llvm.cos`` on ``args``, overloaded on their type and returning
        it (``llvm.cos``, ``llvm.fabs``, ``llvm.copysign``)."""
        ty = args[0].type
        fn = self.b.module.declare_intrinsic(name, [ty], ir.FunctionType(ty, [a.type for a in args]))
        return self.b.call(fn, list(args))
