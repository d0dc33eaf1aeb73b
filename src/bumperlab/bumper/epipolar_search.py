"""A coarse 1-D search along the epipolar lines of a rectified pair.

Pyramidal Lucas–Kanade follows a shift of a few tens of pixels; a point
0.6 m in front of a 0.2 m baseline at f = 500 px has a disparity of 167 px.
:func:`line_search` finds, for each corner, the best zero-mean normalised
cross-correlation (ZNCC) of its patch along the same row (column) of the
partner on a 4x coarser image, over the whole disparity range: a starting
guess that LK then refines in 2-D (``OPTFLOW_USE_INITIAL_FLOW``), so that
the offset across the line is measured for near content too. Only the
position along the line is searched: the offset across it is what LK
measures, and a guess on the nominal line is right for a healthy rig.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

#: Pyramid level searched (each level halves the image): 2, a 4x coarser
#: image, where 167 px of disparity are 42 px and sensor noise is averaged
#: over 16 pixels.
SEARCH_LEVEL = 2
#: Half side of the compared patch at that level, pixels (5 x 5, i.e. 20 x 20
#: pixels of the full image).
SEARCH_HALF = 2


def coarse(image: np.ndarray) -> np.ndarray:
    """The image at :data:`SEARCH_LEVEL` of a Gaussian pyramid, float32."""
    for _ in range(SEARCH_LEVEL):
        image = cv2.pyrDown(image)
    return image.astype(np.float32)


def patch_variance(image_c: np.ndarray) -> np.ndarray:
    """Variance of each patch of a coarse image about its centre pixel, DN²."""
    k = (2 * SEARCH_HALF + 1,) * 2
    mu = cv2.boxFilter(image_c, -1, k, borderType=cv2.BORDER_REPLICATE)
    mu2 = cv2.sqrBoxFilter(image_c, -1, k, borderType=cv2.BORDER_REPLICATE)
    return np.maximum(mu2 - mu * mu, 0.0)


def line_search(src_c: np.ndarray, dst_c: np.ndarray, dst_var: np.ndarray, pts: np.ndarray,
                sign: int, horizontal: bool, max_shift_px: float) -> np.ndarray:
    """Each point's best match along its epipolar line, full-image pixels.

    Parameters
    ----------
    src_c, dst_c : ndarray
        :func:`coarse` images of the two cameras; ``dst_var`` is
        :func:`patch_variance` of ``dst_c``.
    pts : (n, 2) ndarray
        Points (u, v) in the full source image, pixels.
    sign : {-1, 1}
        The partner's content lies at ``pts + sign · d`` along the line, d ≥ 0
        (Right of Left: −1 along u; Up of Left: +1 along v; back: the opposite).
    horizontal : bool
        True: the lines are rows (along u); False: columns (along v).
    max_shift_px : float
        Largest shift d searched, full-image pixels.

    Returns
    -------
    (n, 2) float32 ndarray
        The guess: the point shifted along the line by the best d (a multiple
        of 2^SEARCH_LEVEL px); across the line it keeps its coordinate.
        Patches that would leave the partner image are not compared.
    """
    s = 2 ** SEARCH_LEVEL
    r = SEARCH_HALF
    k = 2 * r + 1
    pts = np.asarray(pts, np.float32).reshape(-1, 2)
    n = len(pts)
    if n == 0:
        return pts.copy()
    c = np.rint(pts / s).astype(np.int64)
    if not horizontal:                   # search along x of the transposed images
        src_c, dst_c, dst_var = (np.ascontiguousarray(a.T) for a in (src_c, dst_c, dst_var))
        c = c[:, ::-1].copy()
    h, w = src_c.shape
    nd = int(np.ceil(max_shift_px / s)) + 1
    c[:, 0] = np.clip(c[:, 0], r, w - 1 - r)
    c[:, 1] = np.clip(c[:, 1], r, h - 1 - r)
    t = sliding_window_view(src_c, (k, k))[c[:, 1] - r, c[:, 0] - r]
    t = t - t.mean(axis=(1, 2), keepdims=True)
    t_norm = np.sqrt(np.einsum("nij,nij->n", t, t))
    # candidate centres x0 .. x0 + nd − 1 on the same row; the image padded
    # with zeros (and the variance with −1: not compared) so that all fit
    pad = nd + r
    band_img = np.zeros((h + 2 * r, w + 2 * pad), np.float32)
    band_img[r:r + h, pad:pad + w] = dst_c
    var_img = np.full((h, w + 2 * nd), -1.0, np.float32)
    var_img[:, nd + r:nd + w - r] = dst_var[:, r:w - r]          # patch off the image: −1
    x0 = c[:, 0] - (nd - 1) if sign < 0 else c[:, 0]
    band = sliding_window_view(band_img, (k, nd - 1 + k))[c[:, 1], x0 + pad - r]
    var = sliding_window_view(var_img, nd, axis=1)[c[:, 1], x0 + nd]
    num = np.zeros((n, nd), np.float32)
    for dy in range(k):
        for dx in range(k):
            num += t[:, dy, dx, None] * band[:, dy, dx:dx + nd]
    z = num / (t_norm[:, None] * np.sqrt(np.maximum(var, 1e-6)) * k + 1e-6)
    z[var < 0] = -2.0
    j = z.argmax(axis=1)
    d = (nd - 1 - j) if sign < 0 else j
    guess = pts.copy()
    ax = 0 if horizontal else 1
    guess[:, ax] += sign * d * s
    return guess
