"""The one window kernel of the package: running-sum window costs and the constraints.

:func:`match_rows` is the kernel of every window method: dense SAD
(:mod:`~bumperlab.stereo.dense`) runs it on every pixel, sparse edge stereo
(:mod:`~bumperlab.stereo.sparse_edge`) on edge pixels only. It keeps the
window's column sums per (column, disparity) as running sums down the rows
(add the entering row, subtract the leaving one, wherever the column was
needed on the row above too, else sum it afresh), and forms each window as
the sum of its 2r + 1 column sums. So a candidate costs two pixel distances
and 2r + 1 additions whatever the window's height, and columns that no
evaluated pixel's window touches are never computed. The disparity axis is
the contiguous inner loop, in descending disparity order (see
:mod:`~bumperlab.stereo.constraints`), padded to a multiple of 64 slots that
hold ``inf`` (as do the candidates whose target window leaves the image), so
that every reduction of the constraints runs over whole vectors; with 8-bit
features and 8- or 16-bit costs it vectorises (numba/LLVM). A row's pixels
are then decided by :func:`~bumperlab.stereo.constraints.decide_pixels`.

Writing numba kernels that vectorise here takes three habits (each sped up
the loops it concerns by a factor of 2 or more): unsigned (uint64) indices in the
hot loops (numba adds a negative-index correction to signed ones, which
stops LLVM's vectoriser), 2D indexing rather than per-pixel row views or
calls with array arguments in a loop (numba reference-counts each with
atomic operations), and reductions kept in the arrays' own narrow type
(numba widens ``uint8 + uint8`` to 64 bits; storing to the array, or
``min``/``max`` of two narrow values, keeps 8-bit lanes).
"""

from __future__ import annotations

import threading

import numpy as np
from numba import njit

from bumperlab.stereo.bits import LITTLE_ENDIAN, mask_words, pop_pixel
from bumperlab.stereo.constants import BORDER, NO_EDGE, ORIENTATION
from bumperlab.stereo.constraints import decide_pixels, exclusion_window
from bumperlab.stereo.costs import KERNEL_COSTS, column_dtype, cost_dtype, feature_distance

#: The window kernel's cost rows are padded to a multiple of this many
#: disparity slots (the padding holds ``inf``): LLVM's vector loops over the
#: slots then run without a scalar remainder (112 slots took ~2.5x as long as 128).
SLOT_MULTIPLE = 64


def padded_slots(num_disparities: int) -> int:
    """The slot count of the window kernel's cost rows.

    Parameters
    ----------
    num_disparities : int
        Disparities searched, D >= 1.

    Returns
    -------
    int
        D rounded up to a multiple of :data:`SLOT_MULTIPLE` (64).
    """
    return -(-int(num_disparities) // SLOT_MULTIPLE) * SLOT_MULTIPLE


@njit(cache=True)
def initial_reasons(mask, edge_mask, r, out_disp, out_bits):
    """The reasons known before matching, and no disparity yet (in place).

    Parameters
    ----------
    mask : (h, w) bool
        Pixels to be matched.
    edge_mask : (h, w) bool
        A superset of ``mask`` (the full dilated edge map; ``mask`` itself
        when there is no gate).
    r : int
        Window radius, pixels.
    out_disp : (h, w) float32
        Set to nan everywhere. Any layout (e.g. a working-frame view of an
        image-grid array).
    out_bits : (h, w) uint8
        Set to ``NO_EDGE`` off ``edge_mask``, ``ORIENTATION`` on
        ``edge_mask`` but off ``mask``, 0 on ``mask``; ``BORDER`` OR-ed in
        within ``r`` pixels of any side (so the same in the image grid and in
        a working frame rotated from it). Any layout.
    """
    h, w = mask.shape
    nan = np.float32(np.nan)
    for y in range(h):
        border = BORDER if (y < r or y >= h - r) else 0
        for x in range(w):
            out_disp[y, x] = nan
            b = 0 if mask[y, x] else (ORIENTATION if edge_mask[y, x] else NO_EDGE)
            out_bits[y, x] = b | border
        for x in range(min(r, w)):
            out_bits[y, x] |= BORDER
        for x in range(max(w - r, 0), w):
            out_bits[y, x] |= BORDER


@njit(cache=True)
def _match_rows(ref, tgtp, mask, words, dmin, D, r, metric, ratio, lr_tol, subpixel, inf,
                colbuf, C, kidx, pad, excl, rbest, best, out_disp, out_bits, out_alt):
    # Indices of the hot loops are uint64 and arrays are indexed in 2D, never
    # through per-pixel views: numba corrects signed indices for negative
    # values (LLVM then does not vectorise) and reference-counts every view
    # with atomic operations (more than the vector loops cost).
    h, w = ref.shape[1], ref.shape[2]   # (planes, h, w): kernel_features
    one = np.uint64(1)
    Dc = np.uint64(C.shape[1])   # slots, D rounded up (padded_slots)
    ru = np.uint64(r)
    top = dmin + D - 1 + r       # slot j of pixel x exists when j >= top - x
    last = np.full(w, -2, np.int64)  # colbuf[x] holds the window column of row last[x]
    computed = np.zeros(w, np.bool_)
    xs = np.empty(w, np.uint64)
    for y in range(r, h - r):
        # the row's evaluated pixels, in increasing order (8 at a time: most
        # of a row is off the mask)
        n = 0
        for q in range(words.shape[1]):
            v = words[y, q]
            if v == 0:
                continue
            if LITTLE_ENDIAN:  # the set pixels in increasing order, no branch per pixel
                while v:
                    t, v = pop_pixel(v)
                    x = 8 * q + t
                    xs[n] = x
                    n += r <= x < w - r
            else:
                for x in range(max(8 * q, r), min(8 * q + 8, w - r)):
                    xs[n] = x
                    n += mask[y, x]
        if n == 0:
            continue
        # window columns the row's pixels need (each once, left to right):
        # running sums down the rows where the column was needed on the row
        # above too, else summed afresh. Slot j of column x compares with
        # target column x − dmin − D + 1 + j, which is column x + j of the
        # left-padded target `tgtp` (slots on the padding hold junk that is
        # replaced by inf below).
        yn = y + r
        yo = y - r - 1
        nxt = np.uint64(0)
        for i in range(n):
            x = xs[i]
            for xp in range(max(nxt, x - ru), x + ru + one):
                if last[xp] == y - 1:
                    for j in range(Dc):
                        colbuf[xp, j] += (feature_distance(ref, tgtp, yn, xp, yn, xp + j, metric)
                                          - feature_distance(ref, tgtp, yo, xp, yo, xp + j,
                                                             metric))
                else:
                    for j in range(Dc):
                        colbuf[xp, j] = 0
                    for yy in range(y - r, y + r + 1):
                        for j in range(Dc):
                            colbuf[xp, j] += feature_distance(ref, tgtp, yy, xp, yy, xp + j,
                                                              metric)
                last[xp] = y
            nxt = x + ru + one
        # windows: the sum of 2r + 1 window columns; slots that are no
        # candidate (padding, target window off the image) become inf, so
        # the constraints reduce over all Dc slots; and each pixel's best cost
        for i in range(n):
            x = xs[i]
            computed[x] = True
            x0 = x - ru
            if r == 2:  # the sparse-edge default (5x5), one pass
                for j in range(Dc):
                    C[x, j] = (colbuf[x0, j] + colbuf[x0 + one, j] + colbuf[x0 + np.uint64(2), j]
                               + colbuf[x0 + np.uint64(3), j] + colbuf[x0 + np.uint64(4), j])
            else:
                for j in range(Dc):
                    C[x, j] = colbuf[x0, j]
                for k in range(one, np.uint64(2 * r + 1)):
                    for j in range(Dc):
                        C[x, j] += colbuf[x0 + k, j]
            j0 = top - int(x)
            if j0 > 0:
                for j in range(np.uint64(min(j0, D))):
                    C[x, j] = inf
            c = pad[Dc]  # inf in the costs' own type (a min in 64-bit lanes would not vectorise)
            for j in range(Dc):
                v = max(C[x, j], pad[j])
                C[x, j] = v
                c = min(c, v)
            best[x] = c
        if lr_tol >= 0:
            # every target slot's best cost over the row's pixels (a scatter-min
            # along each pixel's diagonal: rbest[x + j] is target pixel
            # x − dmin − D + 1 + j), in its own loop (fused with the above it
            # does not vectorise as well)
            rbest[:] = inf
            for i in range(n):
                x = xs[i]
                for j in range(Dc):
                    rbest[x + j] = min(rbest[x + j], C[x, j])
        decide_pixels(C, computed, xs, n, D, dmin, r, True, ratio, lr_tol, subpixel, inf, kidx,
                      excl, rbest, best, out_disp[y], out_bits[y], out_alt[y])
        for i in range(n):
            computed[xs[i]] = False


_SCRATCH = threading.local()


#: Work arrays kept per name and thread by :func:`scratch`: one per pair orientation.
SCRATCH_SHAPES = 2


def scratch(name: str, shape: tuple, dtype) -> np.ndarray:
    """A work array of this thread, kept from call to call (uninitialised).

    Parameters
    ----------
    name : str
        The caller's name for the buffer.
    shape : tuple of int
    dtype : numpy dtype

    Returns
    -------
    numpy.ndarray
        Of that shape and type, contents undefined; the same array again on
        the next call with the same name, shape and type in this thread.

    Notes
    -----
    For the kernels' large temporaries (never for what a function returns):
    a fresh array of a megabyte costs ~250 page faults whenever the C heap has
    returned its memory to the system, ~0.1 ms in all, more than the work that
    fills it. Per ``name`` and thread the arrays of the last
    :data:`SCRATCH_SHAPES` shapes and types are kept: the two pairs of a
    trinocular frame work in frames of transposed shapes (640x480 and
    480x640), and a single array per name was replaced on every call.
    """
    pool = getattr(_SCRATCH, "pool", None)
    if pool is None:
        pool = _SCRATCH.pool = {}
    dtype = np.dtype(dtype)
    shape = tuple(shape)
    kept = pool.setdefault(name, [])
    for i, a in enumerate(kept):
        if a.shape == shape and a.dtype == dtype:
            if i:  # most recently used first
                kept.insert(0, kept.pop(i))
            return a
    a = np.empty(shape, dtype)
    kept.insert(0, a)
    del kept[SCRATCH_SHAPES:]
    return a


def match_rows(ref_features: np.ndarray, tgt_features: np.ndarray, ref_mask: np.ndarray, *,
               min_disparity: int, num_disparities: int, block_size: int, cost: str,
               census_window: int, census_pattern: str, uniqueness_ratio: float,
               lr_tolerance: int, subpixel: bool, out_disp: np.ndarray,
               out_bits: np.ndarray, edge_mask: np.ndarray | None = None,
               initialise: bool = True, out_candidates: np.ndarray | None = None) -> None:
    """Window costs + constraints for the masked pixels of a working-frame pair.

    Parameters
    ----------
    ref_features, tgt_features : (h, w) uint8 or uint32, or (2, h, w) uint8
        :func:`kernel_features` of the reference and target in the working
        frame (the target's match of x is at x − d).
    ref_mask : (h, w) bool
        Reference pixels to evaluate.
    min_disparity, num_disparities, block_size, cost, census_window,
    census_pattern, uniqueness_ratio, lr_tolerance, subpixel
        As in :func:`bumperlab.stereo.sparse_edge.match_edges`.
    out_disp : (h, w) float32
        Receives the disparities (nan where none). Any layout: a working-frame
        view of an image-grid array is written in place.
    out_bits : (h, w) uint8
        Receives the reason bits (``NO_EDGE`` off the mask, ``BORDER`` where
        the window does not fit, then the constraints'). Any layout.
    edge_mask : (h, w) bool, optional
        A superset of ``ref_mask``: its pixels outside ``ref_mask`` get
        ``ORIENTATION`` instead of ``NO_EDGE`` (left out by sparse-edge's
        orientation gate).
    out_candidates : (h, w, 2) float32, optional
        Receives, for the pixels rejected by uniqueness, their two candidate
        disparities (:func:`~bumperlab.stereo.constraints.decide_pixels`);
        other pixels are left untouched. Any layout, like ``out_disp``.
    initialise : bool
        Fill ``out_disp`` and ``out_bits`` with :func:`initial_reasons` first;
        False when the caller already did (e.g. on the image grid).
    """
    dtype, inf = cost_dtype(block_size, cost, census_window, census_pattern)
    fr, ft = np.ascontiguousarray(ref_features), tgt_features
    if fr.ndim == 2:  # the kernel takes (planes, h, w)
        fr, ft = fr[None], ft[None]
    _, h, w = fr.shape
    r = block_size // 2
    D = int(num_disparities)
    Dc = padded_slots(D)
    off = int(min_disparity) + D - 1
    # the target left-padded by `off` (slot j of column x reads column x + j)
    # and right-padded for the padding slots
    tgtp = scratch("match_rows.target", (fr.shape[0], h, w + off + Dc - D), ft.dtype)
    tgtp[:, :, :off] = 0
    tgtp[:, :, off:off + w] = ft
    tgtp[:, :, off + w:] = 0
    # each column is written before it is read
    colbuf = scratch("match_rows.columns", (w, Dc),
                     column_dtype(block_size, cost, census_window, census_pattern))
    C = scratch("match_rows.costs", (w, Dc), dtype)
    kidx = np.zeros(Dc, np.int16)
    kidx[:D] = np.arange(D - 1, -1, -1)
    pad = np.zeros(Dc + 1, dtype)  # inf on the padding slots, and one more inf
    pad[D:] = inf
    mask = np.ascontiguousarray(ref_mask, dtype=bool)
    if initialise:
        edges = mask if edge_mask is None else np.ascontiguousarray(edge_mask, dtype=bool)
        initial_reasons(mask, edges, r, out_disp, out_bits)
    mask8, words = mask_words(mask)
    _match_rows(fr, tgtp, mask8, words, int(min_disparity), D, r,
                KERNEL_COSTS[cost], float(uniqueness_ratio), int(lr_tolerance), bool(subpixel),
                inf, colbuf, C, kidx, pad, exclusion_window(Dc, dtype, inf),
                np.empty(w + Dc, dtype), np.empty(w, dtype), out_disp, out_bits,
                np.empty((h, 0, 2), np.float32) if out_candidates is None else out_candidates)
