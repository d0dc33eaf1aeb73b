"""Trinocular fusion of the Left–Right and Up–Left maps (Paper IV, eq. 2).

Both maps lie on the Left image's grid. Where both pairs found a match, with
φ the gradient orientation of the Left image (0 = horizontal gradient, i.e.
a vertical edge; the structure tensor's over a 3x3 box, as in
:func:`~bumperlab.stereo.preprocess.gradient_orientation`):

    ρ = sqrt((ρ_UL · sin φ)² + (ρ_LR · cos φ)²)

This is the thesis' D_SUM = sqrt((D_UL·cos θ)² + (D_LR·sin θ)²) with θ the
edge direction (θ = φ + π/2): a vertical edge takes the Left–Right value, a
horizontal edge the Up–Left value, a diagonal one a blend. It is computed in
**inverse depth** ρ = 1/Z = d / (f·B) rather than in pixels, so that pairs
with unequal baselines or focal lengths combine correctly (with equal ones it
is the thesis' formula exactly).

Where both found a match but disagree by more than ``consistency_px``, the
pixel is dropped (the trinocular consistency constraint: one pair matched a
repeated structure). Where only one pair found a match, the value is kept only if the edge's
orientation is valid for that pair: never a near-horizontal edge from
Left–Right (searching along an edge parallel to the search line is the
aperture problem: any shift fits), never a near-vertical edge from Up–Left.
"Near" means within ``min_edge_angle`` of the pair's search axis (default
30°, so edges steeper than 30° count for Left–Right and flatter than 60° for
Up–Left, and the 30–60° diagonals for both). This rejects the outliers of
Paper IV Fig. 4 (bit ``ORIENTATION``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from bumperlab.stereo.bits import is_number, row_numbers
from bumperlab.stereo.constants import FILTERED, ORIENTATION, SOURCE_LR, SOURCE_UL
from bumperlab.stereo.preprocess import sobel_gradients, vertical_edge_weight
from bumperlab.stereo.types import DisparityMap, FusedDepth

#: Default tolerance of the single-pair orientation rule, radians (30°).
MIN_EDGE_ANGLE = math.pi / 6
#: Largest disagreement of the two pairs where both matched, in Left–Right
#: pixels of disparity (the matchers' own left–right tolerance is 1 px).
CONSISTENCY_PX = 1.5


@njit(cache=True)
def _fuse(d_lr, d_ul, s_lr, s_ul, gx, gy, r, min_w, tol_rho, rho, src, rej):
    # Each row first lists its pixels with a value (the maps are sparse, a
    # few % of the pixels: 32 pixels per vectorised test), then fuses them:
    # two short loops keep their variables in registers where one loop
    # nest spilled them. The test is written out with unsigned 2D indices
    # rather than called on row views: numba reference-counts a view with
    # atomic operations, which cost more than the test itself.
    h, w = d_lr.shape
    bits_lr = d_lr.view(np.uint32)
    bits_ul = d_ul.view(np.uint32)
    xs = np.empty(w, np.int64)
    for y in range(h):
        n = 0
        for xb in range(0, w, 32):
            xe = min(xb + 32, w)
            c = 0
            for x in range(np.uint64(xb), np.uint64(xe)):
                c += is_number(bits_lr[y, x]) | is_number(bits_ul[y, x])
            if c:
                for x in range(xb, xe):
                    xs[n] = x
                    n += is_number(bits_lr[y, x]) | is_number(bits_ul[y, x])
        for i in range(n):
            x = xs[i]
            a = d_lr[y, x]
            b = d_ul[y, x]
            has_a = a == a
            has_b = b == b
            c2 = vertical_edge_weight(gx, gy, y, x, r)
            w_lr = c2          # weight of Left–Right: 1 on a vertical edge
            w_ul = 1.0 - c2    # weight of Up–Left: 1 on a horizontal edge
            if has_a and has_b:
                ra = a * s_lr
                rb = b * s_ul
                if abs(ra - rb) > tol_rho:
                    # the two pairs saw different depths: at least one matched
                    # a repeated structure; blending would invent a third
                    rej[y, x] = FILTERED
                    continue
                rho[y, x] = math.sqrt(w_ul * rb * rb + w_lr * ra * ra)
                src[y, x] = SOURCE_LR | SOURCE_UL
            elif has_a:
                if w_lr >= min_w:
                    rho[y, x] = a * s_lr
                    src[y, x] = SOURCE_LR
                else:
                    rej[y, x] = ORIENTATION
            else:
                if w_ul >= min_w:
                    rho[y, x] = b * s_ul
                    src[y, x] = SOURCE_UL
                else:
                    rej[y, x] = ORIENTATION


def fuse(lr: DisparityMap | None, ul: DisparityMap | None, *, left: np.ndarray | None = None,
         gradients: tuple[np.ndarray, np.ndarray] | None = None,
         min_edge_angle: float = MIN_EDGE_ANGLE, window: int = 3,
         consistency_px: float = CONSISTENCY_PX) -> FusedDepth:
    """Combine the Left–Right and Up–Left maps into one inverse-depth map.

    Parameters
    ----------
    lr, ul : DisparityMap or None
        The two pairs' maps on the Left grid, with ``focal_px`` and
        ``baseline_m``. With one of them None the other is returned as it is
        (a single pair has no orientation rule).
    left : (h, w) uint8, optional
        The (smoothed) Left image, for the gradient orientation.
    gradients : (gx, gy), optional
        Its 3x3 Sobel derivatives, instead of ``left`` (reused from edge detection).
    min_edge_angle : float
        Radians: a single-pair value is dropped when its edge lies within this
        angle of the pair's search axis.
    window : int
        Odd box over which the orientation's structure tensor is summed.
    consistency_px : float
        Where both pairs found a match, their depths must agree within this
        many Left–Right pixels of disparity, or the pixel is dropped (bit
        ``FILTERED``): the trinocular consistency constraint.

    Returns
    -------
    FusedDepth
        ``inverse_depth`` 1/m, ``source`` bits, ``rejected`` (``ORIENTATION``).
    """
    maps = [m for m in (lr, ul) if m is not None]
    if not maps:
        raise ValueError("fuse: needs at least one disparity map")
    shape = maps[0].shape
    for m in maps:
        if m.shape != shape:
            raise ValueError(f"fuse: maps of different sizes, {lr.shape} and {ul.shape}")
        if not m.focal_px or not m.baseline_m:
            raise ValueError("fuse: every map needs focal_px and baseline_m (for inverse depth)")
    if not 0 <= min_edge_angle <= math.pi / 4:
        raise ValueError(f"fuse: min_edge_angle must be in [0, π/4] radians, got {min_edge_angle}")
    if lr is None or ul is None:
        m = maps[0]
        rho = m.inverse_depth()
        src = np.where(m.valid, SOURCE_LR if m is lr else SOURCE_UL, 0).astype(np.uint8)
        return FusedDepth(rho, src, np.zeros(shape, np.uint8))
    if gradients is None:
        if left is None or left.shape != shape:
            raise ValueError("fuse: give the Left image (or its gradients) for the orientation")
        gradients = sobel_gradients(left)
    gx, gy = gradients
    rho = np.full(shape, np.nan, np.float32)
    src = np.zeros(shape, np.uint8)
    rej = np.zeros(shape, np.uint8)
    _fuse(np.ascontiguousarray(lr.disparity), np.ascontiguousarray(ul.disparity),
          1.0 / (lr.focal_px * lr.baseline_m), 1.0 / (ul.focal_px * ul.baseline_m), np.ascontiguousarray(gx), np.ascontiguousarray(gy),
          window // 2, math.sin(min_edge_angle) ** 2,
          consistency_px / (lr.focal_px * lr.baseline_m), rho, src, rej)
    return FusedDepth(rho, src, rej)


#: Default of :func:`support_filter` for sparse-edge: a fused pixel needs this
#: many pixels (itself included) of about its depth in its 9x9 neighbourhood.
MIN_SUPPORT = 10
SUPPORT_RADIUS = 4


@njit(cache=True)
def _support(rho, r, tol, min_support, rej, bit):
    # only the valid pixels are visited, and each stops counting as soon as
    # it has min_support neighbours (most do within a row or two); the drops
    # are applied after every pixel was judged on the unchanged map
    # (per row: the list of valued pixels, then their counts; 2D indices,
    # unsigned in the inner loops, and no row views: see _fuse)
    h, w = rho.shape
    drop = np.empty(h * w, np.int32)
    nd = 0
    bits = rho.view(np.uint32)
    xs = np.empty(w, np.int64)
    for y in range(h):
        n = row_numbers(bits, y, 0, w, xs)
        for i in range(n):
            x = xs[i]
            v = rho[y, x]
            x0 = np.uint64(max(0, x - r))
            x1 = np.uint64(min(w, x + r + 1))
            a = 0
            for k in range(2 * r + 1):  # rows y, y+1, y-1, y+2, ... (centre first)
                yy = y + (k + 1) // 2 if k % 2 else y - k // 2
                if yy < 0 or yy >= h:
                    continue
                for xx in range(x0, x1):
                    # branch-free; nan fails the comparison, never counted
                    a += abs(rho[yy, xx] - v) <= tol
                if a >= min_support:
                    break
            if a < min_support:
                drop[nd] = y * w + x
                nd += 1
    nan = rho.dtype.type(np.nan)
    for i in range(nd):
        y = drop[i] // w
        x = drop[i] - y * w
        rho[y, x] = nan
        rej[y, x] |= bit
    return nd


def support_filter(fused: FusedDepth, *, focal_px: float, baseline_m: float,
                   min_support: int = MIN_SUPPORT, radius: int = SUPPORT_RADIUS,
                   consistency_px: float = CONSISTENCY_PX) -> int:
    """Drop fused pixels with too little support of about the same depth, in place.

    A pixel is kept when at least ``min_support`` valid pixels (itself
    included) of its (2·radius+1)² neighbourhood lie within ``consistency_px``
    Left–Right pixels of disparity of it; the rest get ``nan`` and bit
    ``FILTERED``. A true edge matched along its length supports itself (a
    13 mm cable's two dilated edges give dozens of pixels); a wrong match of
    a repeated structure that the third view cannot refute (a tile joint
    parallel to the other pair's axis) lands as short, isolated fragments at
    scattered depths. (A line only 1 px wide has at most 2·radius+1 of its
    pixels in a window, fewer than the default ``min_support``.) Only valid
    pixels are visited, each until it has ``min_support``.

    Parameters
    ----------
    fused : FusedDepth
        Modified in place: ``inverse_depth`` (1/m) becomes nan and
        ``rejected`` gets ``FILTERED`` at the dropped pixels.
    focal_px : float
        Left–Right focal length, pixels.
    baseline_m : float
        Left–Right baseline, metres (with ``focal_px`` it turns
        ``consistency_px`` into 1/m).
    min_support : int
        Fewest pixels of about the same depth, the pixel itself included;
        <= 1 turns the filter off.
    radius : int
        Half-side of the square neighbourhood, pixels.
    consistency_px : float
        "About the same depth": within this many Left–Right pixels of
        disparity.

    Returns
    -------
    int
        The number of pixels dropped.
    """
    if min_support <= 1:
        return 0
    rho = fused.inverse_depth
    work = rho if rho.dtype == np.float32 and rho.flags.c_contiguous \
        else np.ascontiguousarray(rho, dtype=np.float32)  # the kernel's layout
    n = int(_support(work, int(radius), float(consistency_px) / (focal_px * baseline_m),
                     int(min_support), fused.rejected, np.uint8(FILTERED)))
    if work is not rho:
        rho[...] = work
    return n
