"""Raw pointers and calls by address, for the compiled kernels of the world.

Why raw pointers: numba counts references to an array each time it is bound
to a new name, also inside a function it inlines, and the count is an atomic
operation. A texture lookup inlined into a shading loop took its arrays as
arguments and so paid eight atomic operations per ray (~30 ns, more than the
arithmetic; measured). A kernel takes the array's data pointer once
(:func:`data_pointer`) and hands that to the inlined helpers, which index it
like an array without any counting.

A pointer is valid only while its array lives, and numba frees a local array
right after the last statement that names it: a pointer to an array the
kernel made itself dangles in the loops that follow (read freed memory, or
segfault where the allocator has given the pages back, as in Dask workers).
So pointers are taken only to a kernel's own arguments, which its caller
holds for the whole call; a kernel that needs a pointer to an array it makes
hands the array to another kernel (``tests/world/test_pointer_lifetimes.py``
checks every call site).

:func:`call3` and :func:`call4` call a C function given its address (Embree's
entry points, :mod:`bumperlab.world.embree`); the address is an argument at
run time, so the kernels that call them are cached like any other.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic


@intrinsic
def data_pointer(typingctx, arr):
    """Pointer to the first element of a C-contiguous array (compiled code
    only); take it only to an argument of the kernel (see the module)."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, sig, args):
        return context.make_array(arr)(context, builder, args[0]).data

    return types.CPointer(arr.dtype)(arr), codegen


@intrinsic
def aligned_pointer(typingctx, arr, dtype):
    """Pointer to the first 64-byte aligned byte of an array's data, as a
    pointer to ``dtype`` (e.g. ``np.uint32``; compiled code only)."""
    if not isinstance(arr, types.Array) or not isinstance(dtype, types.NumberClass):
        return None

    def codegen(context, builder, sig, args):
        data = context.make_array(arr)(context, builder, args[0]).data
        i64 = ir.IntType(64)
        p = builder.and_(builder.add(builder.ptrtoint(data, i64), i64(63)), i64(~63))
        return builder.inttoptr(p, context.get_value_type(sig.return_type))

    return types.CPointer(dtype.dtype)(arr, dtype), codegen


@intrinsic
def address(typingctx, ptr):
    """The address a pointer holds, as an integer (compiled code only)."""
    if not isinstance(ptr, types.CPointer):
        return None

    def codegen(context, builder, sig, args):
        return builder.ptrtoint(args[0], ir.IntType(64))

    return types.uint64(ptr), codegen


def _void_call(n_args):
    def typer(typingctx, fn, *args):
        if not all(isinstance(a, (types.Integer, types.CPointer)) for a in (fn, *args)):
            return None

        def codegen(context, builder, sig, llargs):
            i64 = ir.IntType(64)

            def word(value):
                if isinstance(value.type, ir.PointerType):
                    return builder.ptrtoint(value, i64)
                return builder.zext(value, i64) if value.type.width < 64 else value

            fnty = ir.FunctionType(ir.VoidType(), [i64] * n_args)
            target = builder.inttoptr(word(llargs[0]), fnty.as_pointer())
            builder.call(target, [word(a) for a in llargs[1:]])
            return context.get_dummy_value()

        return types.void(fn, *args), codegen
    return typer


@intrinsic
def call3(typingctx, fn, a, b, c):
    """Call the C function at address ``fn`` as ``void fn(a, b, c)``, each
    argument a pointer or a 64-bit integer (compiled code only)."""
    return _void_call(3)(typingctx, fn, a, b, c)


@intrinsic
def call4(typingctx, fn, a, b, c, d):
    """Call the C function at address ``fn`` as ``void fn(a, b, c, d)``."""
    return _void_call(4)(typingctx, fn, a, b, c, d)
