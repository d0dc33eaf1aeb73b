"""Window matching costs of SPEC §4 and the running-sum window kernel.

Over a (2r+1) x (2r+1) window W around a reference pixel and its candidate:

* SAD  = Σ_W |Il − Ir|
* SSD  = Σ_W (Il − Ir)²
* VNC  = mean_W[(Il − μl)(Ir − μr)] / (σl·σr), in [−1, 1], 1 = identical up
  to gain and offset (variance-normalised correlation, Paper I); as a cost the
  matchers minimise 1 − VNC.
* census: each pixel becomes a bit string, bit i = (neighbour i darker than
  the centre) over a ``census_window`` square (3x3: 8 bits, 5x5: 24 bits,
  or with ``census_pattern="sparse"`` the 8 neighbours at the corners and
  edge centres of the square: 8 bits over a 5x5 support); the cost is Σ_W of
  the Hamming distances, robust to gain, offset and gamma differences
  between the cameras.

:func:`match_rows` is the one window kernel of the package: dense SAD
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

import math
import threading

import cv2
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core.extending import intrinsic

from bumperlab.errors import InputError
from bumperlab.stereo.constants import BORDER, INF_COST, NO_EDGE, ORIENTATION
from bumperlab.stereo.constraints import decide_pixels, exclusion_window
from bumperlab.stereo.preprocess import LITTLE_ENDIAN, mask_words, pop_pixel

#: Costs the window kernel accepts, with their metric codes (:func:`feature_distance`).
KERNEL_COSTS = {"sad": 0, "census": 1, "ad-census": 2}
#: Every cost by name.
COSTS = ("sad", "ssd", "vnc", "census", "ad-census")
#: ``ad-census``: grey levels per unit of its intensity term, and the term's
#: largest value (24 levels of 11 grey levels cover 0–255).
AD_STEP = 11
AD_LEVELS = 24
#: Census neighbourhoods: every pixel of the square, or its 8 border anchors.
CENSUS_PATTERNS = ("full", "sparse")
#: "No candidate" in uint8 and int16 cost rows.
INF_COST8 = 255
INF_COST16 = 32767


@intrinsic
def _ctpop(typingctx, x):
    """LLVM's population count (vectorises to vpopcnt where the CPU has it)."""
    if not isinstance(x, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        return builder.ctpop(args[0])

    return x(x), codegen


@intrinsic
def _load8(typingctx, arr, offset):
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
def pixel_distance(a, b, metric):
    """|a − b| (metric 0, SAD on grey values) or Hamming(a, b) (metric 1, census codes).

    Parameters
    ----------
    a, b : unsigned int (uint8, uint16 or uint32)
        Grey values (0–255) or census codes of one type.
    metric : int
        0 = absolute difference, 1 = Hamming distance (population count of
        ``a ^ b``).

    Returns
    -------
    int
        Grey levels (metric 0) or differing bits (metric 1), in ``a``'s type.
    """
    if metric == 0:
        return max(a, b) - min(a, b)
    return _ctpop(a ^ b)


@njit(cache=True, inline="always")
def feature_distance(ref, tgt, yr, xr, yt, xt, metric):
    """The distance of the kernel features of pixel (yr, xr) of ``ref`` and (yt, xt) of ``tgt``.

    Parameters
    ----------
    ref, tgt : (planes, h, w) uint8 or uint32
        :func:`kernel_features` with a leading plane axis (1 plane for SAD and
        census, 2 for AD-Census).
    yr, xr, yt, xt : int
        Pixel (row, column) in ``ref`` and in ``tgt``.
    metric : int
        0: |Δ grey| (SAD); 1: Hamming of census codes; 2: AD-Census planes,
        the census plane's Hamming distance plus the grey-level plane's |Δ|
        (the Hamming distance of :func:`ad_census_transform`'s words).

    Returns
    -------
    int
        Grey levels (0), bits (1) or bits + grey steps of :data:`AD_STEP` (2).
    """
    if metric == 2:
        return (pixel_distance(ref[0, yr, xr], tgt[0, yt, xt], 1)
                + pixel_distance(ref[1, yr, xr], tgt[1, yt, xt], 0))
    return pixel_distance(ref[0, yr, xr], tgt[0, yt, xt], metric)


@njit(cache=True)
def _census(pad, r, offsets, out):
    # one neighbour at a time over whole rows (vectorises); `pad` is the
    # image with r replicated pixels on every side (2D unsigned indices, no
    # row views: see _match_rows)
    h, w = out.shape
    wu = np.uint64(w)
    ru = np.uint64(r)
    one = out.dtype.type(1)
    for y in range(h):
        for x in range(wu):
            out[y, x] = 0
    for i in range(offsets.shape[0]):
        dy = offsets[i, 0]
        dx = np.uint64(r + offsets[i, 1])
        for y in range(h):
            yn = r + y + dy
            yc = r + y
            for x in range(wu):
                out[y, x] = (out[y, x] << one) | (pad[yn, dx + x] < pad[yc, ru + x])


@njit(cache=True)
def _census_anchors(pad, r, out):
    # the 8 anchors of the square of radius r (corners and edge centres, in
    # census_offsets' order, first = most significant bit) in one pass over
    # the image: 2.5x faster than a pass per neighbour
    h, w = out.shape
    wu = np.uint64(w)
    ru = np.uint64(r)
    r2 = np.uint64(2 * r)
    b1 = np.uint8(1)
    for y in range(h):
        a = y          # row y − r of the image
        b = y + r      # row y
        c = y + 2 * r  # row y + r
        for x in range(wu):
            ce = pad[b, ru + x]
            v = np.uint8(pad[a, x] < ce)
            v = (v << b1) | np.uint8(pad[a, ru + x] < ce)
            v = (v << b1) | np.uint8(pad[a, r2 + x] < ce)
            v = (v << b1) | np.uint8(pad[b, x] < ce)
            v = (v << b1) | np.uint8(pad[b, r2 + x] < ce)
            v = (v << b1) | np.uint8(pad[c, x] < ce)
            v = (v << b1) | np.uint8(pad[c, ru + x] < ce)
            v = (v << b1) | np.uint8(pad[c, r2 + x] < ce)
            out[y, x] = v


def census_offsets(window: int, sparse: bool = False) -> np.ndarray:
    """(dy, dx) of the neighbours a census code compares with its centre.

    Parameters
    ----------
    window : {3, 5}
        Side of the square neighbourhood, pixels.
    sparse : bool
        Only the 8 neighbours on the square's border at the corners and edge
        centres (8 bits over a 5x5 support); else every neighbour (8 or 24).

    Returns
    -------
    offsets : (n, 2) int64
        Row and column offsets, pixels, row-major; the first is the code's
        most significant bit.

    Raises
    ------
    InputError
        ``window`` not 3 or 5.
    """
    if window not in (3, 5):
        raise InputError(f"census window must be 3 or 5, got {window}")
    r = window // 2
    if sparse:
        pts = [(dy, dx) for dy in (-r, 0, r) for dx in (-r, 0, r) if dy or dx]
    else:
        pts = [(dy, dx) for dy in range(-r, r + 1) for dx in range(-r, r + 1) if dy or dx]
    return np.array(pts, dtype=np.int64)


def census_transform(image: np.ndarray, *, window: int = 5, sparse: bool = False) -> np.ndarray:
    """Census codes: one bit per neighbour, set where it is darker than the centre.

    Parameters
    ----------
    image : (h, w) uint8
    window : {3, 5}
        Square neighbourhood. Borders replicate the edge pixels.
    sparse : bool
        Only the 8 neighbours at the corners and edge centres of the square
        (:func:`census_offsets`).

    Returns
    -------
    codes : (h, w) uint8 (8 bits) or uint32 (24 bits)
    """
    if not isinstance(image, np.ndarray) or image.ndim != 2 or image.dtype != np.uint8:
        raise InputError("census_transform: the image must be a 2D uint8 array")
    offsets = census_offsets(window, sparse)
    out = np.empty(image.shape, np.uint8 if len(offsets) <= 8 else np.uint32)
    _census_into(image, window, offsets, out)
    return out


def _census_into(image: np.ndarray, window: int, offsets: np.ndarray, out: np.ndarray) -> None:
    # census_transform into a given (h, w) array (e.g. a plane of ad_census_planes)
    r = window // 2
    pad = cv2.copyMakeBorder(image, r, r, r, r, cv2.BORDER_REPLICATE)
    if len(offsets) == 8:  # the square's 8 anchors (3x3, or the sparse pattern)
        _census_anchors(pad, r, out)
    else:
        _census(pad, r, offsets, out)


#: Thermometer codes of the grey level, above an 8-bit census code: the
#: Hamming distance of two codes is then |Δ level| (:func:`ad_census_transform`).
_AD_LUT = np.array([((1 << min(g // AD_STEP, AD_LEVELS)) - 1) << 8 for g in range(256)],
                   np.uint16 if AD_LEVELS <= 8 else np.uint32)


def ad_census_transform(image: np.ndarray, *, window: int = 5, sparse: bool = True
                        ) -> np.ndarray:
    """AD-Census codes: an 8-bit census code and the grey level in one word.

    After Mei et al. (2011), who add a truncated absolute difference of grey
    values to the census cost: census alone sees only the order of grey
    values, so every dark bar in front of a bright wall has the same codes
    along its edges (the test frame's front and back bars, the standards'
    cylinder and plate), and the winner among them is chance. Bits 8–31 hold
    a thermometer code of ``min(grey // AD_STEP, AD_LEVELS)`` (that many ones),
    so the Hamming distance of two codes is the census distance plus the
    difference in grey levels of 11, at most 24: one grey step of 11 weighs
    as much as one census bit.

    Parameters
    ----------
    image : (h, w) uint8
    window, sparse
        The census neighbourhood (:func:`census_transform`); it must give 8
        bits (``window=3``, or ``window=5`` with ``sparse``).

    Returns
    -------
    codes : (h, w) uint32
    """
    if len(census_offsets(window, sparse)) != 8:
        raise InputError("ad-census needs an 8-bit census: census_window 3, or 5 with "
                         "census_pattern 'sparse'")
    codes = census_transform(image, window=window, sparse=sparse)
    out = np.empty(image.shape, np.uint32)
    _ad_codes(np.ascontiguousarray(image), codes, _AD_LUT, out)
    return out


@njit(cache=True)
def _ad_codes(image, codes, lut, out):
    # a numba loop: NumPy's lut[image] gather costs ten times as much
    h, w = image.shape
    for y in range(h):
        for x in range(w):
            out[y, x] = lut[image[y, x]] | np.uint32(codes[y, x])


def ad_census_planes(image: np.ndarray, *, window: int = 5, sparse: bool = True
                     ) -> np.ndarray:
    """AD-Census features as two byte planes: what the window kernel compares.

    The same information as :func:`ad_census_transform`'s words, in the form
    the kernel reads fastest: plane 0 holds the 8-bit census code, plane 1 the
    grey level ``min(grey // AD_STEP, AD_LEVELS)``, so that the words' Hamming
    distance is ``popcount(Δ census) + |Δ level|`` (:func:`feature_distance`), on
    bytes (32 per vector, where 32-bit words take 8). A 90° rotation into a
    pair's working frame also moves a quarter of the bytes.

    Parameters
    ----------
    image : (h, w) uint8
    window, sparse
        The census neighbourhood (:func:`census_transform`); it must give 8 bits.

    Returns
    -------
    planes : (2, h, w) uint8
    """
    if len(census_offsets(window, sparse)) != 8:
        raise InputError("ad-census needs an 8-bit census: census_window 3, or 5 with "
                         "census_pattern 'sparse'")
    if not isinstance(image, np.ndarray) or image.ndim != 2 or image.dtype != np.uint8:
        raise InputError("ad_census_planes: the image must be a 2D uint8 array")
    out = np.empty((2,) + image.shape, np.uint8)
    _census_into(image, window, census_offsets(window, sparse), out[0])
    _grey_levels(np.ascontiguousarray(image), out[1])
    return out


@njit(cache=True)
def _grey_levels(image, out):
    # min(g // AD_STEP, AD_LEVELS) in 16-bit lanes (LLVM turns the division by a
    # constant into a multiply; a table lookup would not vectorise)
    h, w = image.shape
    step = np.uint16(AD_STEP)
    top = np.uint16(AD_LEVELS)
    for y in range(h):
        for x in range(np.uint64(w)):
            out[y, x] = min(np.uint16(image[y, x]) // step, top)


def census_part(codes: np.ndarray) -> np.ndarray:
    """The 8-bit census code of AD-Census features.

    Parameters
    ----------
    codes : (2, h, w) uint8 or (h, w) uint32
        :func:`ad_census_planes` or :func:`ad_census_transform` output.

    Returns
    -------
    census : (h, w) uint8
        Plane 0 of the planes (a view), or the low byte of each word (a copy).
    """
    if codes.ndim == 3:
        return codes[0]
    codes = np.ascontiguousarray(codes, np.uint32)
    if LITTLE_ENDIAN:  # the low byte of each word, as a strided view: one copy, no arithmetic
        return np.ascontiguousarray(codes.view(np.uint8)[..., ::4])
    return (codes & np.uint32(0xFF)).astype(np.uint8)


def kernel_features(image: np.ndarray, cost: str, *, census_window: int = 5,
                    census_pattern: str = "full") -> np.ndarray:
    """What the window kernel compares per pixel.

    Parameters
    ----------
    image : (h, w) uint8
        Grey image.
    cost : {"sad", "census", "ad-census"}
        A key of :data:`KERNEL_COSTS`.
    census_window : {3, 5}
        Census neighbourhood side, pixels.
    census_pattern : {"full", "sparse"}
        Every neighbour, or the 8 border anchors (:func:`census_offsets`).

    Returns
    -------
    features : (h, w) uint8 or uint32, or (2, h, w) uint8
        ``image`` itself for ``sad``; census codes (:func:`census_transform`)
        for ``census``; the byte planes of :func:`ad_census_planes` for
        ``ad-census``.

    Raises
    ------
    InputError
        Unknown cost.
    """
    if cost not in KERNEL_COSTS:
        raise InputError(f"cost must be one of {', '.join(KERNEL_COSTS)}, got {cost!r}")
    if cost == "census":
        return census_transform(image, window=census_window, sparse=census_pattern == "sparse")
    if cost == "ad-census":
        return ad_census_planes(image, window=census_window, sparse=census_pattern == "sparse")
    return image


def per_pixel_max(cost: str, census_window: int = 5, census_pattern: str = "full") -> int:
    """The largest per-pixel distance of a kernel cost.

    Parameters
    ----------
    cost : {"sad", "census", "ad-census"}
    census_window : {3, 5}
    census_pattern : {"full", "sparse"}
        The census neighbourhood (ignored for ``sad``).

    Returns
    -------
    int
        255 grey levels for SAD; the census code's bits (8 or 24); for
        AD-Census those bits plus :data:`AD_LEVELS` (24) grey steps.
    """
    if cost == "sad":
        return 255
    bits = len(census_offsets(census_window, census_pattern == "sparse"))
    return bits + (AD_LEVELS if cost == "ad-census" else 0)


def column_dtype(block_size: int, cost: str, census_window: int = 5,
                 census_pattern: str = "full"):
    """The integer type of the window kernel's column sums (of ``block_size`` pixels).

    uint8 when every column sum fits in 8 bits (AD-Census or census on a 5x5
    window: at most 160): the running sums then add and subtract in byte
    lanes, exactly, since their true value never leaves 0–255 (the wrap-around
    of the intermediate steps cancels); else :func:`cost_dtype`'s type.

    Parameters
    ----------
    block_size : int
        Window side, pixels (a column sum adds this many pixel distances).
    cost, census_window, census_pattern
        As in :func:`per_pixel_max`.

    Returns
    -------
    numpy dtype class
        ``np.uint8`` when ``block_size · per_pixel_max <= 255``, else
        :func:`cost_dtype`'s type.
    """
    if block_size * per_pixel_max(cost, census_window, census_pattern) <= 255:
        return np.uint8
    return cost_dtype(block_size, cost, census_window, census_pattern)[0]


def cost_dtype(block_size: int, cost: str, census_window: int = 5, census_pattern: str = "full"):
    """The narrowest integer type that holds every window cost, and its "inf".

    uint8 (inf 255) when the largest cost is below 255 (census 3x3 on a 5x5
    window: 200), int16 (inf 32767) up to SAD 11x11, else int32; narrower
    lanes vectorise wider.

    Parameters
    ----------
    block_size : int
        Window side, pixels.
    cost, census_window, census_pattern
        As in :func:`per_pixel_max`.

    Returns
    -------
    dtype : numpy dtype class
        ``np.uint8``, ``np.int16`` or ``np.int32``.
    inf : int
        Its "no candidate" cost: 255, 32767 or :data:`INF_COST`; above the
        largest window cost ``block_size² · per_pixel_max``.
    """
    top = block_size * block_size * per_pixel_max(cost, census_window, census_pattern)
    if top < INF_COST8:
        return np.uint8, INF_COST8
    if top < INF_COST16:
        return np.int16, INF_COST16
    return np.int32, INF_COST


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


def window_cost(a: np.ndarray, b: np.ndarray, cost: str) -> float:
    """The cost between two equal windows (direct form, for reading and tests).

    Parameters
    ----------
    a, b : (n, n) array
        Grey windows (census: codes from :func:`census_transform`).
    cost : {"sad", "ssd", "vnc", "census", "ad-census"}

    Returns
    -------
    float
        SAD, SSD, (AD-)census Hamming sum; for ``vnc`` the correlation itself
        (1 = best), ``nan`` for a flat window.
    """
    if cost not in COSTS:
        raise InputError(f"cost must be one of {', '.join(COSTS)}, got {cost!r}")
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != b.shape:
        raise InputError(f"window_cost: windows of different sizes, {a.shape} and {b.shape}")
    if cost in ("census", "ad-census"):
        x = np.bitwise_xor(a.astype(np.int64), b.astype(np.int64))
        return float(sum(bin(int(v)).count("1") for v in x.ravel()))
    fa, fb = a.astype(np.float64), b.astype(np.float64)
    if cost == "sad":
        return float(np.abs(fa - fb).sum())
    if cost == "ssd":
        return float(((fa - fb) ** 2).sum())
    sa, sb = fa.std(), fb.std()
    if sa == 0 or sb == 0:
        return float("nan")
    return float(((fa - fa.mean()) * (fb - fb.mean())).mean() / (sa * sb))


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


@njit(cache=True)
def _third_view_check(ref, tgt, disp, bits, scale, vertical, r, metric, max_cost, reject_bit,
                      row_mask):
    # row_mask != 0: uint8 census codes and 2r + 1 <= 8, so a window row is
    # one unaligned 64-bit load per image, XOR, AND row_mask (its 2r + 1
    # bytes), popcount; else pixel by pixel. max_cost is an integer. Helpers
    # that take arrays are written out here: numba gives every array
    # argument (and view) of a call in a loop an atomic reference count.
    h, w = ref.shape
    size = h * w
    nan = np.float32(np.nan)
    dbits = disp.view(np.uint32)
    xs = np.empty(w, np.int64)
    rejected = 0
    for y in range(r, h - r):
        # the row's matches (most of a row has none: 32 pixels per vector test)
        n = row_numbers(dbits, y, r, w - r, xs)
        for i in range(n):
            x = xs[i]
            s = disp[y, x] * scale  # the third pair's disparity of the same depth
            lo = int(math.floor(s))
            seen = False
            fits = False
            for k in range(lo, lo + 2):  # either integer position may fit
                if vertical:  # Up: the match of (y, x) is at (y + d, x)
                    yt, xt = y + k, x
                else:         # Right: at (y, x − d)
                    yt, xt = y, x - k
                if yt < r or yt >= h - r or xt < r or xt >= w - r:
                    continue
                seen = True
                # the window cost, stopping once it exceeds max_cost
                c = 0
                if row_mask != 0 and (max(y, yt) + r) * w + max(x, xt) - r + 8 <= size:
                    a = (y - r) * w + x - r
                    b = (yt - r) * w + xt - r
                    for _ in range(2 * r + 1):
                        c += _ctpop((_load8(ref, a) ^ _load8(tgt, b)) & row_mask)
                        if c > max_cost:
                            break
                        a += w
                        b += w
                else:
                    for dy in range(-r, r + 1):
                        for dx in range(-r, r + 1):
                            c += pixel_distance(ref[y + dy, x + dx], tgt[yt + dy, xt + dx],
                                                metric)
                        if c > max_cost:
                            break
                if c <= max_cost:
                    fits = True
                    break
            if seen and not fits:
                disp[y, x] = nan
                bits[y, x] |= reject_bit
                rejected += 1
    return rejected


def third_view_check(ref_features: np.ndarray, third_features: np.ndarray, disparity: np.ndarray,
                     invalid: np.ndarray, *, scale: float, third_axis: str, block_size: int,
                     cost: str, max_cost: float, reject_bit: int) -> int:
    """Trinocular verification of one pair's matches in the third image, in place.

    A match at disparity d of one pair predicts the other pair's disparity
    ``d · scale`` (the same inverse depth); the window cost between the
    reference pixel and the third image there (the better of the two integer
    positions around it) must be at most ``max_cost``, else the pixel becomes
    ``nan`` with ``reject_bit``. A patch that is one-dimensional along the
    third pair's search axis (an edge parallel to it) looks the same at any
    shift there, so it passes whatever its depth: the check only bites where
    the patch has structure the third view can refute. Pixels whose predicted
    window leaves the third image are kept.

    Parameters
    ----------
    ref_features, third_features : (h, w)
        :func:`kernel_features` of the Left and the third image, image grid.
    disparity, invalid : (h, w)
        The pair's map (float32, nan = none) and reason bits, modified.
    scale : float
        (f·B of the third pair) / (f·B of the checked pair).
    third_axis : {"horizontal", "vertical"}
        The third pair's axis (match at x − d, or at row y + d).
    block_size : int
        Odd window side.
    cost : {"sad", "census"}
    max_cost : float
        Largest accepted window cost.
    reject_bit : int

    Returns
    -------
    int
        The number of rejected pixels.
    """
    disp = disparity
    if disp.dtype != np.float32 or not disp.flags.c_contiguous:
        disp = np.ascontiguousarray(disparity, dtype=np.float32)  # the kernel's layout
    ref = np.ascontiguousarray(ref_features)
    third = np.ascontiguousarray(third_features)
    r = int(block_size) // 2
    row_mask = 0
    if cost == "census" and ref.dtype == third.dtype == np.uint8 and 2 * r + 1 <= 8:
        # the first 2r + 1 bytes of a 64-bit word, in the machine's byte order
        row_mask = int(np.frombuffer(bytes([255] * (2 * r + 1) + [0] * (7 - 2 * r)), np.uint64)[0])
    # window costs are integers: c <= max_cost exactly when c <= floor(max_cost),
    # and an integer comparison keeps the window loop free of conversions
    n = int(_third_view_check(ref, third, disp, invalid, float(scale),
                              third_axis == "vertical", r, KERNEL_COSTS[cost],
                              int(math.floor(max_cost)), int(reject_bit), np.uint64(row_mask)))
    if disp is not disparity:
        disparity[...] = disp
    return n
