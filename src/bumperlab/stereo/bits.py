"""Word-level helpers of the numba kernels: masks as 64-bit words, popcount, NaN tests.

The kernels skip the pixels they need not visit 8 or 32 at a time: a bool
mask read as 64-bit words (:func:`mask_words`, :func:`pop_pixel`), a float32
map's NaNs tested on its integer bits (:func:`is_number`,
:func:`row_numbers`). :func:`popcount` and :func:`load8` are LLVM intrinsics:
the census Hamming distance and an unaligned 8-byte load.
"""

from __future__ import annotations

import sys

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core.extending import intrinsic

#: Byte order of the 64-bit words of :func:`mask_words` (the first pixel of a
#: word is its lowest byte on a little-endian machine).
LITTLE_ENDIAN = sys.byteorder == "little"


def mask_words(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A bool mask as 64-bit words of 8 pixels, for kernels that skip empty runs.

    Parameters
    ----------
    mask : (h, w) bool

    Returns
    -------
    mask8 : (h, w8) bool
        ``mask`` (C-contiguous), padded with False to a width ``w8`` that is a
        multiple of 8 (a copy only then).
    words : (h, w8 // 8) uint64
        A view of ``mask8``: word q of row y holds pixels 8q … 8q + 7.
    """
    m = np.ascontiguousarray(mask, dtype=bool)
    w8 = -(-m.shape[1] // 8) * 8
    if w8 != m.shape[1]:
        m = np.pad(m, ((0, 0), (0, w8 - m.shape[1])))
    return m, m.view(np.uint64)


@intrinsic
def _cttz(typingctx, x):
    """LLVM's count of trailing zero bits (``x`` != 0)."""
    if not isinstance(x, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        return builder.cttz(args[0], ir.Constant(ir.IntType(1), 0))

    return x(x), codegen


@njit(cache=True, inline="always")
def pop_pixel(word):
    """A pixel set in a word of :func:`mask_words`.

    A loop ``while word:`` visits each set pixel once without a branch per
    pixel: in increasing order on a little-endian machine, else in
    decreasing order.

    Parameters
    ----------
    word : uint64
        8 mask bytes, not 0.

    Returns
    -------
    offset : int
        The pixel's offset 0–7 in the word (of its lowest non-zero byte).
    rest : uint64
        The word with that whole byte cleared.
    """
    t = _cttz(word) >> np.uint64(3)
    rest = word & ~(np.uint64(0xFF) << (t << np.uint64(3)))
    return (int(t) if LITTLE_ENDIAN else 7 - int(t)), rest


@intrinsic
def popcount(typingctx, x):
    """LLVM's population count (vectorises to vpopcnt where the CPU has it)."""
    if not isinstance(x, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        return builder.ctpop(args[0])

    return x(x), codegen


@intrinsic
def load8(typingctx, arr, offset):
    """The 8 bytes of a C-contiguous array's buffer from byte ``offset`` (unaligned), as
    one uint64: a row of up to 8 uint8 census codes in one load."""
    if not (isinstance(arr, types.Array) and isinstance(offset, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = builder.gep(builder.bitcast(ary.data, ir.IntType(8).as_pointer()), [args[1]])
        return builder.load(builder.bitcast(ptr, ir.IntType(64).as_pointer()), align=1)

    return types.uint64(arr, offset), codegen


@njit(cache=True, inline="always")
def is_number(bits):
    """Whether float32 bits (read as uint32) are not nan.

    A test of integer lanes, which vectorises: the exponent is not all ones,
    or the mantissa is 0 (so ±inf count as numbers).

    Parameters
    ----------
    bits : uint32
        The bits of one float32 (``array.view(np.uint32)``).

    Returns
    -------
    bool
        False exactly for the nan bit patterns.
    """
    return (bits & np.uint32(0x7FFFFFFF)) <= np.uint32(0x7F800000)


@njit(cache=True, inline="always")
def row_numbers(bits, y, x_start, x_end, xs):
    """Columns of row ``y`` in [x_start, x_end) whose float32 value is not nan.

    Blocks of 32 are tested at once (the maps are sparse: most blocks hold
    none).

    Parameters
    ----------
    bits : (h, w) uint32
        A float32 map viewed as uint32 (:func:`is_number`).
    y : int
        Row.
    x_start, x_end : int
        Half-open column range, pixels.
    xs : (>= x_end − x_start,) int64
        Receives the columns in increasing order (its first n entries).

    Returns
    -------
    n : int
        Number of columns written to ``xs``.
    """
    n = 0
    for xb in range(x_start, x_end, 32):
        xe = min(xb + 32, x_end)
        c = 0
        for x in range(np.uint64(xb), np.uint64(xe)):
            c += is_number(bits[y, x])
        if c:
            for x in range(xb, xe):
                xs[n] = x
                n += is_number(bits[y, x])
    return n
