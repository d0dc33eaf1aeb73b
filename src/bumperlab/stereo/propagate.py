"""Edge propagation: an undecided edge pixel takes the disparity its edge already has.

Uniqueness (thesis eq. 2.5) rejects a pixel whose best and second-best window
costs are close. Along a straight edge that happens whenever another edge of
the same kind lies on the search line: the standing cylinder B and the plate
C of the test rig are both dark bars on the same bright floor, so along the
rows they share, C's left edge matches B's left edge in the other image
about as well as its own (measured on the rendered workshop at 5 m: cost 57 at
B's edge against 69 at C's own, whose edge falls between two pixels in the
other view). Such a pixel is not wrong, it is undecided between two
candidates; and a few rows up or down the same edge, where B ends or the
sampling phase is kinder, the match is unique.

:func:`propagate_along_edges` lets the decided pixels of an edge choose for
the undecided ones between them *along* the edge (across the search axis:
rows above and below for the Left–Right pair, columns left and right for
Up–Left). A pixel rejected by uniqueness takes the one of its two candidates
(:attr:`~bumperlab.stereo.types.DisparityMap.candidates`: the winner and the
best cost outside ±1 of it) that agrees with its seeds, when

* of the decided pixels ("seeds") within ``reach`` pixels along the edge
  (and ±1 pixel across it), at least ``min_seeds`` and a share ``agreement``
  lie within ``tolerance`` px of the candidate (of the two, the one more
  seeds agree with);
* those agreeing seeds lie on both sides of the pixel along the edge: a gap
  in an edge is closed, but a fragment never grows past its ends (a wrong
  unique match of a repeated pattern, the tile joints of a floor, is mostly
  such a fragment: extending fragments made 3 phantom obstacles in 12 empty
  rendered scenes).

Each of ``passes`` passes reads the decisions of the one before, so a gap
closes from its middle outwards (with the defaults, gaps of up to 7 pixels
close in two passes; longer ones, an overlap of the two bars over many rows,
stay open); the both-sides rule holds in every pass, so nothing is
extrapolated. The left–right check is not repeated (it would ask
the target pixel's best match, which is the ambiguity itself); the
third-view check of :func:`~bumperlab.stereo.third_view.verify_third_view`
and the support filter run afterwards on all matches alike.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from bumperlab.stereo.constants import UNIQUENESS

#: Defaults of :func:`propagate_along_edges` (sparse-edge's).
DEFAULTS = dict(reach=6, min_seeds=4, tolerance=1.0, agreement=0.75, passes=2)


@njit(cache=True, inline="always")
def _vote(v, c0, c1, tol):
    # (seed?, agrees with candidate 0?, with candidate 1?), branch-free: nan
    # agrees with nothing
    return v == v, abs(v - c0) <= tol, abs(v - c1) <= tol


@njit(cache=True)
def _undecided(bits):
    """Flat indices of the pixels whose reason bits are exactly UNIQUENESS, increasing.

    ``np.flatnonzero(bits == UNIQUENESS)`` in one pass without a mask: 8 pixels
    are tested at once as one 64-bit word (about 2 % of the pixels are
    undecided, most words hold none). ``bits`` must be C-contiguous.
    """
    flat = bits.ravel()
    size = flat.size
    out = np.empty(size, np.int64)
    n = 0
    words = flat[:size - size % 8].view(np.uint64)
    ones = np.uint64(0x0101010101010101)
    highs = np.uint64(0x8080808080808080)
    key = ones * np.uint64(UNIQUENESS)
    for j in range(words.size):
        v = words[j] ^ key          # a zero byte where a pixel is UNIQUENESS
        if (v - ones) & ~v & highs:  # nonzero exactly when some byte is zero
            for i in range(8 * j, 8 * j + 8):
                out[n] = i
                n += flat[i] == UNIQUENESS
    for i in range(size - size % 8, size):
        out[n] = i
        n += flat[i] == UNIQUENESS
    return out[:n]


@njit(cache=True)
def _propagate(disp, bits, cand, pixels, vertical, reach, min_seeds, agree, tol):
    # `pixels`: flat indices of the undecided pixels. Seeds along the edge run
    # down a column (Left–Right: vertical edges) or along a row (Up–Left); per
    # candidate the agreeing seeds before and after the pixel are counted in
    # separate loops (no per-seed side test). The decisions are written after
    # the pass, so every pixel is judged on the seeds before it. Returns the
    # number accepted and keeps, at the front of `pixels`, the undecided ones
    # that saw any seed (the only ones a next pass can decide).
    h, w = disp.shape
    tol = np.float32(tol)
    done = np.empty(len(pixels), np.int64)
    value = np.empty(len(pixels), np.float32)
    accepted = 0
    kept = 0
    for i in range(len(pixels)):
        p = pixels[i]
        y = p // w
        x = p - y * w
        if y < 1 or y >= h - 1 or x < 1 or x >= w - 1:
            continue
        c0 = cand[y, x, 0]
        c1 = cand[y, x, 1]
        n = a0 = b0 = a1 = b1 = 0
        if vertical:
            for k in range(3):
                yy = y - 1 + k
                for xx in range(max(0, x - reach), x):
                    s, g0, g1 = _vote(disp[yy, xx], c0, c1, tol)
                    n += s
                    a0 += g0
                    a1 += g1
                for xx in range(x + 1, min(w, x + reach + 1)):
                    s, g0, g1 = _vote(disp[yy, xx], c0, c1, tol)
                    n += s
                    b0 += g0
                    b1 += g1
                n += disp[yy, x] == disp[yy, x]
        else:
            for yy in range(max(0, y - reach), y):
                for k in range(3):
                    s, g0, g1 = _vote(disp[yy, x - 1 + k], c0, c1, tol)
                    n += s
                    a0 += g0
                    a1 += g1
            for yy in range(y + 1, min(h, y + reach + 1)):
                for k in range(3):
                    s, g0, g1 = _vote(disp[yy, x - 1 + k], c0, c1, tol)
                    n += s
                    b0 += g0
                    b1 += g1
            for k in range(3):
                n += disp[y, x - 1 + k] == disp[y, x - 1 + k]
        # the candidate with more agreeing seeds, if they are enough, a large
        # enough share of all seeds (a wrong unique match among them, e.g.
        # onto the other bar, is outvoted) and on both sides
        if a1 + b1 > a0 + b0:
            m, ok, v = a1 + b1, a1 > 0 and b1 > 0, c1
        else:
            m, ok, v = a0 + b0, a0 > 0 and b0 > 0, c0
        if ok and m >= min_seeds and m >= agree * n:
            done[accepted] = p
            value[accepted] = v
            accepted += 1
        elif n > 0:
            pixels[kept] = p
            kept += 1
    for i in range(accepted):
        y = done[i] // w
        x = done[i] - y * w
        disp[y, x] = value[i]
        bits[y, x] = 0
    return accepted, kept


def propagate_along_edges(disparity: np.ndarray, invalid: np.ndarray, candidates: np.ndarray, *,
                          axis: str, reach: int = DEFAULTS["reach"],
                          min_seeds: int = DEFAULTS["min_seeds"],
                          tolerance: float = DEFAULTS["tolerance"],
                          agreement: float = DEFAULTS["agreement"],
                          passes: int = DEFAULTS["passes"]) -> int:
    """Give pixels rejected by uniqueness the candidate their edge agrees with, in place.

    Parameters
    ----------
    disparity : (h, w) float32
        One pair's map on the Left grid (``nan`` = none), modified.
    invalid : (h, w) uint8
        Its reason bits, modified (0 where a pixel is accepted).
    candidates : (h, w, 2) float32
        The two candidates of each pixel rejected by uniqueness
        (:attr:`~bumperlab.stereo.types.DisparityMap.candidates`).
    axis : {"horizontal", "vertical"}
        The pair's search axis; seeds are looked for across it.
    reach : int
        Seeds are looked for up to this many pixels along the edge, ±1 across.
    min_seeds, agreement : int, float
        Fewest agreeing seeds: a count, and a share of all seeds there.
    tolerance : float
        Seeds within this many pixels of a candidate agree with it.
    passes : int
        Passes; each reads the decisions of the one before.

    Returns
    -------
    int
        The number of pixels accepted.

    Examples
    --------
    A vertical edge at 8 px but for three rows undecided between 30 and 8.2:

    >>> d = np.full((12, 3), np.nan, np.float32); d[:, 1] = 8.0
    >>> bits = np.zeros((12, 3), np.uint8); bits[:, [0, 2]] = 1
    >>> d[5:8, 1] = np.nan; bits[5:8, 1] = UNIQUENESS
    >>> cand = np.zeros((12, 3, 2), np.float32); cand[5:8, 1] = (30.0, 8.2)
    >>> propagate_along_edges(d, bits, cand, axis="horizontal")
    3
    >>> d[5:8, 1].tolist()
    [8.199999809265137, 8.199999809265137, 8.199999809265137]
    """
    if axis not in ("horizontal", "vertical"):
        raise ValueError(f"propagate_along_edges: axis must be horizontal or vertical, got "
                         f"{axis!r}")
    if reach < 1 or min_seeds < 1 or not tolerance >= 0 or not 0 <= agreement <= 1 or passes < 0:
        raise ValueError("propagate_along_edges: need reach >= 1, min_seeds >= 1, "
                         "tolerance >= 0, 0 <= agreement <= 1, passes >= 0")
    if disparity.dtype != np.float32 or not disparity.flags.c_contiguous:
        raise TypeError("propagate_along_edges: disparity must be a C-contiguous float32 array")
    if candidates.shape != disparity.shape + (2,) or invalid.shape != disparity.shape:
        raise ValueError("propagate_along_edges: candidates must be (h, w, 2) and invalid (h, w) "
                         f"for a map of {disparity.shape}")
    pixels = _undecided(np.ascontiguousarray(invalid))
    n = 0
    for _ in range(int(passes)):
        n_pass, kept = _propagate(disparity, invalid, candidates, pixels, axis == "vertical",
                                  int(reach), int(min_seeds), float(agreement), float(tolerance))
        n += int(n_pass)
        pixels = pixels[:kept]
        if n_pass == 0:
            break
    return n
