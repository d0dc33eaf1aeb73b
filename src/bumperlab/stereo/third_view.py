"""Trinocular verification: a match of one pair must fit the third image.

:func:`third_view_check` is the kernel, :func:`verify_third_view` its use
by sparse-edge on both pairs of a trinocular set.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from bumperlab.stereo.bits import load8, popcount, row_numbers
from bumperlab.stereo.census import census_part
from bumperlab.stereo.constants import FILTERED
from bumperlab.stereo.costs import KERNEL_COSTS, kernel_features, per_pixel_max, pixel_distance
from bumperlab.stereo.types import DisparityMap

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
                        c += popcount((load8(ref, a) ^ load8(tgt, b)) & row_mask)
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


def max_window_cost(block_size: int, cost: str, census_window: int, census_pattern: str) -> int:
    """The largest window cost of a cost type.

    Parameters
    ----------
    block_size : int
        Window side, pixels.
    cost, census_window, census_pattern
        As in :func:`~bumperlab.stereo.costs.per_pixel_max`.

    Returns
    -------
    int
        ``block_size² · per_pixel_max``: SAD 255 grey levels per pixel,
        census its bits per pixel (AD-Census also its 24 grey steps).
    """
    return int(block_size) ** 2 * per_pixel_max(cost, census_window, census_pattern)


def verify_third_view(d_lr: DisparityMap, d_ul: DisparityMap, left: np.ndarray,
                      right: np.ndarray, up: np.ndarray, *, max_fraction: float,
                      left_grid=None, right_grid=None, up_grid=None, **m) -> tuple[int, int]:
    """Trinocular verification: every match of one pair must fit the third image.

    A Left–Right match at disparity d puts the point at inverse depth
    ρ = d/(f·B_LR); the Up image must then show Left's window at row
    y + ρ·f·B_UL (and an Up–Left match must fit Right at x − ρ·f·B_LR).
    Where the window cost there exceeds ``max_fraction`` of the largest
    window cost (:func:`max_window_cost`) the match is dropped (bit
    ``FILTERED``, :func:`third_view_check`). This is
    what rejects the single-pair matches of repeated structure (shelf
    uprights, tile joints, bench tops) and of view-dependent highlights on
    glossy floors at a wrong disparity, which no two-view constraint can
    tell from a true match; an edge parallel to the third pair's axis passes
    at any depth (the check cannot refute it, the orientation rule of fusion
    already trusts the pair that can). In place; returns the rejected counts.

    Parameters
    ----------
    d_lr, d_ul : DisparityMap
    left, right, up : (h, w) uint8
        The smoothed images the maps were matched on.
    max_fraction : float
        In (0, 1].
    left_grid, right_grid, up_grid : array, optional
        Their :func:`kernel_features` (image grid), to reuse.
    **m
        The match options (``block_size``, ``cost``, ``census_window``,
        ``census_pattern``; others ignored).

    Returns
    -------
    n_lr, n_ul : int
        Matches rejected in ``d_lr`` (checked in Up) and in ``d_ul``
        (checked in Right).
    """
    if not 0 < max_fraction <= 1:
        raise ValueError(f"sparse-edge: third_view_max must be in (0, 1], got {max_fraction}")
    kw = dict(census_window=m["census_window"], census_pattern=m["census_pattern"])
    lf = kernel_features(left, m["cost"], **kw) if left_grid is None else left_grid
    rf = kernel_features(right, m["cost"], **kw) if right_grid is None else right_grid
    uf = kernel_features(up, m["cost"], **kw) if up_grid is None else up_grid
    cost = m["cost"]
    if cost == "ad-census":
        # the third view judges structure only: a grey-level term would let a
        # wrong window through on brightness alone (and a glossy floor's
        # brightness depends on the view)
        lf, rf, uf = (census_part(f) for f in (lf, rf, uf))
        cost = "census"
    max_cost = max_fraction * max_window_cost(m["block_size"], cost, **kw)
    fb_lr = d_lr.focal_px * d_lr.baseline_m
    fb_ul = d_ul.focal_px * d_ul.baseline_m
    n_lr = third_view_check(lf, uf, d_lr.disparity, d_lr.invalid, scale=fb_ul / fb_lr,
                            third_axis="vertical", block_size=m["block_size"], cost=cost,
                            max_cost=max_cost, reject_bit=FILTERED)
    n_ul = third_view_check(lf, rf, d_ul.disparity, d_ul.invalid, scale=fb_lr / fb_ul,
                            third_axis="horizontal", block_size=m["block_size"], cost=cost,
                            max_cost=max_cost, reject_bit=FILTERED)
    return n_lr, n_ul
