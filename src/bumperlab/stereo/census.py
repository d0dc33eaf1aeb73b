"""Census and AD-Census codes: what the window kernel compares instead of grey values.

A census code has one bit per neighbour of a pixel, set where the neighbour
is darker than the centre, over a ``census_window`` square (3x3: 8 bits,
5x5: 24 bits, or with ``census_pattern="sparse"`` the 8 neighbours at the
corners and edge centres: 8 bits over a 5x5 support). Its Hamming distance
is robust to gain, offset and gamma differences between the cameras.
AD-Census adds the grey level in steps of :data:`AD_STEP`
(:func:`ad_census_transform`, :func:`ad_census_planes`).
"""

from __future__ import annotations

import cv2
import numpy as np
from numba import njit

from bumperlab.stereo.bits import LITTLE_ENDIAN

#: ``ad-census``: grey levels per unit of its intensity term, and the term's
#: largest value (24 levels of 11 grey levels cover 0–255).
AD_STEP = 11
AD_LEVELS = 24
#: Census neighbourhoods: every pixel of the square, or its 8 border anchors.
CENSUS_PATTERNS = ("full", "sparse")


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
    ValueError
        ``window`` not 3 or 5.
    """
    if window not in (3, 5):
        raise ValueError(f"census window must be 3 or 5, got {window}")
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
        raise TypeError("census_transform: the image must be a 2D uint8 array")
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
        raise ValueError("ad-census needs an 8-bit census: census_window 3, or 5 with "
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
        raise ValueError("ad-census needs an 8-bit census: census_window 3, or 5 with "
                         "census_pattern 'sparse'")
    if not isinstance(image, np.ndarray) or image.ndim != 2 or image.dtype != np.uint8:
        raise TypeError("ad_census_planes: the image must be a 2D uint8 array")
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
